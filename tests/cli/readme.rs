//! The README's recipes run as written: each ```sh block under "Where to start" is run by
//! bash, stopping at the first failing command, in a fresh directory that holds the
//! repository's `assets/` as a fresh clone does, with the binary under test first on the
//! `PATH`. The figures the README quotes from a recipe's run are checked against that run.

use std::path::Path;
use std::process::Command;

use crate::common::cli::text;
use crate::common::fixtures::root;

/// The ```sh blocks of the README's "Where to start" section, in order.
fn recipes() -> Vec<String> {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let start = readme
        .find("## Where to start")
        .expect("a Where to start section");
    let end = readme[start + 3..]
        .find("\n## ")
        .map_or(readme.len(), |e| start + 3 + e);
    readme[start..end]
        .split("```sh\n")
        .skip(1)
        .filter_map(|b| b.split_once("```").map(|(code, _)| code.to_string()))
        .collect()
}

/// Runs one recipe in a fresh directory; its stdout.
fn run(recipe: &str) -> String {
    let dir = tempfile::tempdir().expect("temporary directory");
    std::os::unix::fs::symlink(root().join("assets"), dir.path().join("assets"))
        .expect("link assets");
    let bin = Path::new(env!("CARGO_BIN_EXE_hexcal"))
        .parent()
        .expect("the binary's directory");
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    // A server the recipe started in the background is stopped however the recipe ends, so
    // that no stale one holds its port for the next run.
    let script = format!("trap 'kill $(jobs -p) 2>/dev/null || true' EXIT\n{recipe}");
    let out = Command::new("bash")
        .args(["-e", "-c", &script])
        .current_dir(dir.path())
        .env("PATH", path)
        .output()
        .expect("run bash");
    assert!(
        out.status.success(),
        "the recipe failed:\n{recipe}\n--- stderr:\n{}",
        text(&out.stderr)
    );
    text(&out.stdout)
}

/// The `mean AP X µm` figures `hexcal accuracy` printed, in order.
fn mean_ap_um(stdout: &str) -> Vec<f64> {
    stdout
        .lines()
        .filter_map(|l| l.strip_prefix("mean AP "))
        .filter_map(|l| l.split_once(" µm"))
        .filter_map(|(v, _)| v.parse().ok())
        .collect()
}

#[test]
fn the_readme_has_a_recipe_for_each_reader() {
    let r = recipes();
    assert_eq!(r.len(), 2, "the CMM and the tracker recipes: {r:?}");
    assert!(r[0].contains("hexcal measure") && r[0].contains("hexcal deploy linuxcnc"));
    assert!(r[1].contains("jugglebot"));
}

#[test]
fn the_cmm_recipe_runs_and_improves_the_pose_accuracy_as_the_readme_says() {
    let stdout = run(&recipes()[0]);
    let ap = mean_ap_um(&stdout);
    assert_eq!(ap.len(), 2, "before and after:\n{stdout}");
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let said = format!("from {:.0} µm to {:.2} µm", ap[0], ap[1]);
    let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains(&said), "the README should say `{said}`");
    assert!(ap[1] < ap[0] / 10.0, "{ap:?}");
}

#[test]
fn the_tracker_recipe_runs_on_the_jugglebot_as_the_readme_says() {
    let stdout = run(&recipes()[1]);
    // The summary of step 1: before and after in mm, as the README quotes them.
    let row = |name: &str| -> Vec<String> {
        stdout
            .lines()
            .find(|l| l.starts_with(name))
            .map(|l| l.split_whitespace().map(String::from).collect())
            .unwrap_or_default()
    };
    let (before, after) = (row("before"), row("after"));
    assert!(before.len() >= 3 && after.len() >= 3, "{stdout}");
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    let said = format!("{} mm rms before, {} mm after", before[2], after[2]);
    assert!(flat.contains(&said), "the README should say `{said}`");
}
