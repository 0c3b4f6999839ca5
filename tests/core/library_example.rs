//! README.md's library example ("Without the window") gives exactly what `hexcal identify`
//! gives, on a robot of any size: run as the README writes it on the real Jugglebot (its
//! platform joints on a 219 mm radius, the demo's on 40 mm, so its orientation noise is not
//! the paper's default) and on the demo, its JSON is the command line's, byte for byte.
//! (`IdentifyOptions::default()`, the example before, missed both: even the demo's radius
//! is 39.999998 mm, not the paper's 40.)

use std::error::Error;
use std::path::{Path, PathBuf};

use hexcal::calib::{CalibrationRun, IdentifyOptions, IdentifySettings, NamedData};
use hexcal::io::report::IdentifyJson;

use crate::common::cli::{Sandbox, assert_success};

fn root(rel: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(rel)
        .display()
        .to_string()
}

/// The README's example, with its file names as arguments.
fn library_example(robot: &str, m: &str) -> Result<CalibrationRun, Box<dyn Error>> {
    let doc = hexcal::io::read_robot(Path::new(robot))?;
    let data = hexcal::io::read_measurements(Path::new(m), &doc.robot)?.measurements;
    // identify's flags and their defaults; the noise that depends on the robot is set for it
    let options = IdentifySettings::default().to_options(&doc.robot)?;
    let run = CalibrationRun::run(
        &doc.robot,
        robot,
        NamedData {
            source: m,
            measurements: &data,
        },
        None,
        &options,
        &mut |_iteration, _cost| true, // false cancels
    )?;
    Ok(run)
}

/// The library's run and `hexcal identify`'s on the same files, written as JSON by the
/// same writer: compared as bytes, so every number is compared to its last digit.
fn check(robot: &str, m: &str) {
    let (robot, m) = (root(robot), root(m));
    let run = library_example(&robot, &m).expect("the README's example runs");
    let s = Sandbox::new();
    IdentifyJson::from_run(&run)
        .write(&s.path("library.json"))
        .unwrap();
    let out = s.run(&[
        "identify",
        "--robot",
        &robot,
        "--measurements",
        &m,
        "--json",
        "identify.json",
    ]);
    assert_success(&out);
    assert!(
        s.read_string("library.json") == s.read_string("identify.json"),
        "{robot}: the library's JSON differs from identify's"
    );
}

#[test]
fn the_readme_example_is_identify_on_the_jugglebot() {
    let robot = root("assets/datasets/jugglebot/robot.toml");
    let doc = hexcal::io::read_robot(Path::new(&robot)).unwrap();
    // The case the example is for: the paper's defaults are not identify's on this robot.
    let options = IdentifySettings::default().to_options(&doc.robot).unwrap();
    assert_ne!(
        options.noise.angle_noise_rad,
        IdentifyOptions::default().noise.angle_noise_rad
    );
    check(
        "assets/datasets/jugglebot/robot.toml",
        "assets/datasets/jugglebot/measurements.csv",
    );
}

#[test]
fn the_readme_example_is_identify_on_the_demo() {
    check(
        "assets/robots/sspm.toml",
        "assets/datasets/sspm-demo/measurements.csv",
    );
}

/// The README shows the code this file runs.
#[test]
fn the_readme_shows_this_example() {
    let readme = std::fs::read_to_string(root("README.md")).unwrap();
    for line in [
        "use hexcal::calib::{CalibrationRun, IdentifySettings, NamedData};",
        "let options = IdentifySettings::default().to_options(&doc.robot)?;",
        "    &options,",
    ] {
        assert!(readme.contains(line), "README.md lacks `{line}`");
    }
}
