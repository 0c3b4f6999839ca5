//! The proptest strategies more than one test may draw from, as nalgebra's tests share
//! theirs: poses the demo robot reaches, valid files with random edits, and the number of
//! cases `PROPTEST_CASES` asks for.

use hexcal::model::Pose;
use proptest::prelude::*;

use super::fixtures::sspm;

/// `PROPTEST_CASES` if set, else `n`.
pub fn cases(n: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(n)
}

/// Poses in a box around home larger than the simulator's (±25 mm, ±12°), kept when the
/// legs are inside the stroke: "anywhere in the reachable workspace".
pub fn reachable_pose() -> impl Strategy<Value = Pose> {
    let r = sspm();
    (
        -25.0..25.0f64,
        -25.0..25.0f64,
        -22.0..22.0f64,
        -0.21..0.21f64,
        -0.21..0.21f64,
        -0.21..0.21f64,
    )
        .prop_map(|(x, y, z, a, b, g)| Pose::new(x, y, 100.0 + z, a, b, g))
        .prop_filter("legs inside the stroke", move |p| {
            r.legs_outside_stroke(&r.inverse_kinematics(p)).is_empty()
        })
}

/// A valid file with a few random edits: a character replaced, inserted or deleted.
pub fn mutated(base: &'static str) -> impl Strategy<Value = String> {
    let len = base.len();
    prop::collection::vec((0..len.max(1), 0u8..3, any::<char>()), 1..6).prop_map(move |edits| {
        let mut chars: Vec<char> = base.chars().collect();
        for (at, op, c) in edits {
            let i = at.min(chars.len().saturating_sub(1));
            match op {
                0 if !chars.is_empty() => chars[i] = c,
                1 => chars.insert(i, c),
                _ if !chars.is_empty() => {
                    chars.remove(i);
                }
                _ => {}
            }
        }
        chars.into_iter().collect()
    })
}
