//! End-to-end smoke test of the real window: `hexcal --identify --screenshot OUT.png`
//! opens the workbench with the built-in demo, runs identification, writes a PNG of the
//! whole window and exits 0. Needs an X display (CI starts Xvfb); without one it is
//! skipped, except under CI, where that is a failure.
// The window and the renderer come with the `gui` feature.
#![cfg(feature = "gui")]

use std::process::Command;

fn display_available() -> Result<(), String> {
    match std::env::var("DISPLAY") {
        Ok(d) if !d.is_empty() => Ok(()),
        _ => Err("no DISPLAY (start Xvfb, see .ci/run)".into()),
    }
}

#[test]
fn the_window_opens_identifies_and_writes_a_screenshot() {
    if let Err(why) = display_available() {
        if std::env::var_os("CI").is_some() {
            panic!("CI must run the window test: {why}");
        }
        eprintln!("skipped: {why}");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("shot.png");
    let runtime = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_hexcal"))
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
