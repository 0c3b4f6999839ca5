//! `hexcal ik --pivot`: targets given as poses of a pivot frame (docs/FORMATS.md). A zero
//! pivot changes nothing, bit for bit; a pivot target is the platform target composed with
//! the pivot offset, computed here by hand from the convention; a pivot that is not three
//! numbers is refused with one error line and nothing written.

use hexcal::io;
use hexcal::model::Pose;
use nalgebra::Vector3;

use crate::common::cli::{Sandbox, assert_one_error, assert_success};
use crate::common::fixtures::{about, sspm, sspm_path, write_targets};

/// Platform targets about the demo's home: moves, tilts and turns.
fn platform_targets() -> Vec<Pose> {
    about(
        &sspm().home,
        &[
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [1.5, -2.25, 4.0, 0.01, -0.02, 0.03],
            [-5.0, 3.0, 10.0, 0.0, 0.05, -0.04],
            [2.0, 1.0, -5.0, -0.03, 0.0, 0.1],
        ],
    )
}

fn ik(s: &Sandbox, targets: &str, out: &str, extra: &[&str]) {
    let robot = sspm_path().display().to_string();
    let mut args = vec!["ik", "--robot", &robot, "--targets", targets, "--out", out];
    args.extend(extra);
    assert_success(&s.run(&args));
}

#[test]
fn ik_with_a_zero_pivot_writes_the_same_legs_as_without() {
    let s = Sandbox::new();
    write_targets(&s.path("t.csv"), "t", &platform_targets());
    ik(&s, "t.csv", "plain.csv", &[]);
    ik(&s, "t.csv", "zero.csv", &["--pivot", "0,0,0"]);
    assert_eq!(s.read("plain.csv"), s.read("zero.csv"));
}

#[test]
fn ik_pivot_targets_are_the_platform_targets_composed_with_the_offset() {
    let pivot = Vector3::new(-10.0, 5.0, 20.0);
    let s = Sandbox::new();
    let platform = platform_targets();
    // base_from_pivot = base_from_platform · translation(pivot), by hand: p + R·c, same angles.
    let pivot_frames: Vec<Pose> = platform
        .iter()
        .map(|p| Pose {
            position: p.position + p.rotation() * pivot,
            angles: p.angles,
        })
        .collect();
    write_targets(&s.path("platform.csv"), "t", &platform);
    write_targets(&s.path("pivot.csv"), "t", &pivot_frames);
    ik(&s, "platform.csv", "platform-legs.csv", &[]);
    // A negative first value after a space, as the help says it may be given.
    ik(&s, "pivot.csv", "pivot-legs.csv", &["--pivot", "-10,5,20"]);
    let read = |name: &str| io::read_legs(&s.path(name)).expect("legs written");
    let (a, b) = (read("platform-legs.csv"), read("pivot-legs.csv"));
    assert_eq!(a.len(), 4);
    let mut worst: f64 = 0.0;
    for ((ia, la), (ib, lb)) in a.iter().zip(&b) {
        assert_eq!(ia, ib);
        for k in 0..6 {
            worst = worst.max((la[k] - lb[k]).abs());
        }
    }
    eprintln!("ik --pivot against the composed platform targets: legs agree to {worst:.1e} mm");
    assert!(worst < 1e-9, "legs differ by {worst} mm");
    // And the pivot matters: the same file read without it is another set of legs.
    ik(&s, "pivot.csv", "unpivoted-legs.csv", &[]);
    let c = read("unpivoted-legs.csv");
    assert!((c[1].1[0] - b[1].1[0]).abs() > 1e-3);
}

#[test]
fn ik_refuses_a_pivot_that_is_not_three_numbers() {
    let s = Sandbox::new();
    write_targets(&s.path("t.csv"), "t", &platform_targets());
    let robot = sspm_path().display().to_string();
    for (pivot, needles) in [
        (
            "1,2",
            &["--pivot", "three numbers x,y,z", "found 2 in '1,2'"][..],
        ),
        (
            "1,2,3,4",
            &["--pivot", "three numbers x,y,z", "found 4"][..],
        ),
        (
            "1,x,3",
            &["--pivot", "value 2 ('x')", "not a finite number"][..],
        ),
        (
            "1,inf,3",
            &["--pivot", "value 2", "not a finite number"][..],
        ),
    ] {
        let out = s.run(&[
            "ik",
            "--robot",
            &robot,
            "--targets",
            "t.csv",
            "--out",
            "legs.csv",
            "--pivot",
            pivot,
        ]);
        assert_one_error(&out, &[], needles);
        assert!(!s.exists("legs.csv"), "--pivot {pivot}: legs written");
    }
}
