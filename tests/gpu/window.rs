//! End-to-end smoke test of the real window: `hexcal --identify --screenshot OUT.png`
//! opens the workbench with the built-in demo, runs identification, writes a PNG of the
//! whole window and exits 0. Needs an X display (CI starts Xvfb); without one it is
//! skipped, except under CI, where that is a failure.
// The window and the renderer come with the `gui` feature.
#![cfg(feature = "gui")]

use crate::common;

fn display_available() -> Result<(), String> {
    match std::env::var("DISPLAY") {
        Ok(d) if !d.is_empty() => Ok(()),
        _ => Err("no DISPLAY (start Xvfb, see .ci/run)".into()),
    }
}

/// Whether there is a display to open windows on (`common::skip`: a failure under CI).
fn display_or_skip() -> bool {
    match display_available() {
        Ok(()) => true,
        Err(why) => {
            common::skip::skip("the window test", &why);
            false
        }
    }
}

#[test]
fn the_window_opens_identifies_and_writes_a_screenshot() {
    if !display_or_skip() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("shot.png");
    let runtime = tempfile::tempdir().unwrap();
    let out = common::cli::command()
        .args(["--identify", "--screenshot"])
        .arg(&shot)
        .env("XDG_RUNTIME_DIR", runtime.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}\n{stderr}", out.status);
    assert!(stderr.contains("imported 13 poses from"), "{stderr}");
    assert!(stderr.contains("identification finished in"), "{stderr}");
    let img = image::open(&shot).unwrap().to_rgba8();
    assert_eq!((img.width(), img.height()), (1440, 900));
    // The 3D view is not empty: the middle of the window has many distinct colours
    // (robot, grid, background), not a flat fill.
    let mut colours = std::collections::HashSet::new();
    for y in (300..600).step_by(7) {
        for x in (600..1200).step_by(7) {
            colours.insert(img.get_pixel(x, y).0);
        }
    }
    assert!(
        colours.len() > 50,
        "only {} colours in the 3D view",
        colours.len()
    );
}

/// Kills a real window after it has loaded the user's robot and data, and checks that the
/// next start finds the recovery file and offers it.
#[test]
fn a_killed_window_leaves_a_recovery_file_that_the_next_start_offers() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    if !display_or_skip() {
        return;
    }
    let state = tempfile::tempdir().unwrap();
    let runtime = tempfile::tempdir().unwrap();
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/datasets/jugglebot");
    let window = |args: &[&std::ffi::OsStr]| {
        common::cli::command()
            .args(args)
            .env("HEXCAL_RECOVERY_DIR", state.path())
            .env("XDG_DATA_HOME", state.path())
            .env("XDG_RUNTIME_DIR", runtime.path())
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .unwrap()
    };
    let file = state.path().join("recovery.hexcal.json");
    let robot = data.join("robot.toml");
    let measurements = data.join("measurements.csv");
    let mut first = window(&[
        "--robot".as_ref(),
        robot.as_os_str(),
        "--measurements".as_ref(),
        measurements.as_os_str(),
    ]);
    let deadline = Instant::now() + Duration::from_secs(60);
    while !std::fs::read_to_string(&file).is_ok_and(|t| t.contains("jugglebot")) {
        assert!(
            Instant::now() < deadline,
            "no recovery file with the robot after 60 s"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    first.kill().unwrap(); // SIGKILL: no clean exit, the file stays.
    let _ = first.wait();
    assert!(file.exists());

    let mut second = window(&[]);
    let stderr = second.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if line.contains("found the recovery file") {
                let _ = tx.send(line);
                return;
            }
        }
    });
    let offered = rx.recv_timeout(Duration::from_secs(60));
    second.kill().unwrap();
    let _ = second.wait();
    let offered = offered.expect("the second start offers the recovery file within 60 s");
    assert!(offered.contains("robot.toml"), "{offered}");
    assert!(offered.contains("measurements.csv"), "{offered}");
}

/// The real window opened on another robot and its own data (the Jugglebot, four times the
/// demo's size) identifies with no error on the way and draws the calibrated scene.
#[test]
fn the_window_calibrates_another_robot_from_its_files_without_an_error() {
    if !display_or_skip() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("jugglebot.png");
    let runtime = tempfile::tempdir().unwrap();
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/datasets/jugglebot");
    let out = common::cli::command()
        .arg("--robot")
        .arg(data.join("robot.toml"))
        .arg("--measurements")
        .arg(data.join("measurements.csv"))
        .args(["--identify", "--screenshot"])
        .arg(&shot)
        .env("XDG_RUNTIME_DIR", runtime.path())
        .env("XDG_DATA_HOME", dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}\n{stderr}", out.status);
    assert!(stderr.contains("loaded robot 'jugglebot'"), "{stderr}");
    assert!(stderr.contains("imported 108 poses from"), "{stderr}");
    assert!(stderr.contains("identification finished in"), "{stderr}");
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("error:") && !l.contains("cannot determine"))
        .collect();
    assert!(errors.is_empty(), "{errors:?}");
    let img = image::open(&shot).unwrap().to_rgba8();
    assert_eq!((img.width(), img.height()), (1440, 900));
}
