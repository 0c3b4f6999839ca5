//! Calibration pose planning: which N poses to measure so that identification determines
//! the 42 parameters best. Each candidate pose contributes the six whitened rows `A_c` of
//! the fk-loop identification (`calib::whitened_sensitivity`); a design's information
//! matrix is `F = Σ A_cᵀ A_c` and its parameter covariance `F⁻¹`. The design maximises
//! `log det F` (D-optimality) by exchange (Fedorov): each chosen pose in turn is replaced by
//! the candidate that adds most information to the others, `log det(I + A_c F₋ᵢ⁻¹ A_cᵀ)`,
//! until no exchange helps. A random choice of the same size from the same candidates is
//! kept for comparison.
//!
//! That is the paper's set-up, a CMM in the base frame ([`paper`], the fixed-size
//! 42-parameter code, so its plans stay what they were to the last digit); [`instrument`]
//! plans for any instrument, sessions, model parts and tool ([`setup`]) on the
//! identification's own rows. [`design`] holds what both take and give; the exchange itself
//! (`exchange`) is one, over either planner's rows.

pub mod design;
mod exchange;
pub mod instrument;
pub mod paper;
pub mod setup;

use std::sync::atomic::AtomicBool;

use crate::analysis::AnalysisError;
use crate::model::Robot;

pub use design::{
    CandidateBox, DesignQuality, MAX_CANDIDATES, PartGroup, Plan, PlanOptions, candidates,
    commanded_legs, part_groups,
};
pub use instrument::poses_needed;
pub use paper::quality;
pub use setup::{Instrument, PlanSetup, instrument_noise};

/// Plans `options.poses` calibration poses for `options.setup`. `progress(sweep, log_det)`
/// is called after each sweep; `cancel` stops the search.
pub fn plan(
    robot: &Robot,
    options: &PlanOptions,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Plan, AnalysisError> {
    if options.setup.is_paper() {
        paper::plan_paper(robot, options, cancel, progress)
    } else {
        instrument::plan_for_setup(robot, options, cancel, progress)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sspm() -> Robot {
        crate::sspm_robot()
    }

    #[test]
    fn the_plan_determines_the_parameters_better_than_a_random_choice() {
        let r = sspm();
        let o = PlanOptions {
            candidates: 1500,
            check_poses: 50,
            ..PlanOptions::default()
        };
        let p = plan(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap();
        assert_eq!(p.targets.len(), 13);
        assert!(p.quality.log_det > p.random_quality.log_det);
        // log det never decreases over the sweeps.
        for w in p.history.windows(2) {
            assert!(w[1] >= w[0] - 1e-6, "{:?}", p.history);
        }
        assert!(p.quality.worst_position_mm < p.random_quality.worst_position_mm);
        for t in &p.targets {
            assert!(r.legs_outside_stroke(&r.inverse_kinematics(t)).is_empty());
        }
    }

    #[test]
    fn the_general_rows_plan_the_papers_set_up_as_the_42_parameter_code_does() {
        // The identification's rows through a Layout, scaled and in a basis, against the
        // fixed-size code: the same information, so the same design.
        let r = sspm();
        let o = PlanOptions {
            candidates: 600,
            check_poses: 40,
            ..PlanOptions::default()
        };
        let fast = plan(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap();
        let general =
            instrument::plan_for_setup(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap();
        assert_eq!(fast.targets, general.targets);
        assert_eq!(fast.random_targets, general.random_targets);
        for (a, b) in [
            (&fast.quality, &general.quality),
            (&fast.random_quality, &general.random_quality),
        ] {
            assert!(
                (a.log_det - b.log_det).abs() < 1e-6 * a.log_det.abs(),
                "{} {}",
                a.log_det,
                b.log_det
            );
            assert!((a.worst_position_mm / b.worst_position_mm - 1.0).abs() < 1e-6);
            for (x, y) in a.std_dev.iter().zip(&b.std_dev) {
                assert!((x / y - 1.0).abs() < 1e-6, "{x} {y}");
            }
            assert!(b.parts_std_dev.is_empty());
        }
        assert_eq!(general.gauge, 0);
    }

    #[test]
    fn a_tracker_plan_puts_sessions_in_turn_and_beats_random() {
        let r = sspm();
        let setup = PlanSetup {
            sessions: 2,
            tool: Some(crate::model::Tool::Point(nalgebra::Vector3::new(
                30.0, -20.0, 15.0,
            ))),
            ..PlanSetup::for_instrument(Instrument::Points)
        };
        let o = PlanOptions {
            poses: 20,
            candidates: 600,
            check_poses: 40,
            noise: instrument_noise(Instrument::Points, 0.005, &r),
            setup,
            ..PlanOptions::default()
        };
        let t = std::time::Instant::now();
        let p = plan(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap();
        eprintln!("tracker plan in {:.2} s", t.elapsed().as_secs_f64());
        assert_eq!(p.targets.len(), 20);
        assert_eq!(p.sessions.len(), 20);
        for (k, s) in p.sessions.iter().enumerate() {
            assert_eq!(s, &format!("session-{}", k % 2 + 1));
        }
        // 42 joints, two frames, a point tool; 12 rigid motions in the gauge.
        assert_eq!(p.layout.len(), 42 + 12 + 3);
        assert_eq!(p.gauge, 12);
        assert_eq!(p.quality.parts_std_dev.len(), 15);
        assert!(p.quality.log_det > p.random_quality.log_det);
        for w in p.history.windows(2) {
            assert!(w[1] >= w[0] - 1e-6, "{:?}", p.history);
        }
        assert!(p.quality.worst_position_mm < p.random_quality.worst_position_mm);
        assert!(p.quality.worst_position_mm.is_finite() && p.quality.worst_position_mm > 0.0);
    }

    #[test]
    fn set_ups_an_instrument_cannot_measure_are_refused() {
        let r = sspm();
        let run = |setup: PlanSetup, poses: usize| {
            let o = PlanOptions {
                poses,
                candidates: 200,
                setup,
                ..PlanOptions::default()
            };
            plan(&r, &o, &AtomicBool::new(false), &|_, _| {})
                .unwrap_err()
                .to_string()
        };
        let cmm = PlanSetup::default();
        let e = run(PlanSetup { sessions: 2, ..cmm }, 13);
        assert!(e.contains("a CMM measures in the base frame"), "{e}");
        let e = run(
            PlanSetup {
                parts: crate::calib::ModelParts {
                    base_frame: true,
                    ..Default::default()
                },
                ..cmm
            },
            13,
        );
        assert!(e.contains("base-frame"), "{e}");
        let points = PlanSetup {
            sessions: 2,
            ..PlanSetup::for_instrument(Instrument::Points)
        };
        // 45 free parameters over 3 rows a point: 15 poses.
        let e = run(points, 14);
        assert!(e.contains("plan at least 15"), "{e}");
        let e = run(
            PlanSetup {
                sessions: 0,
                ..points
            },
            20,
        );
        assert!(e.contains("at least one session"), "{e}");
        // Six frames: 69 free parameters, 23 points.
        let e = run(
            PlanSetup {
                sessions: 6,
                ..points
            },
            22,
        );
        assert!(e.contains("plan at least 23"), "{e}");
        // Fifteen frames: 36 + 90 free over 3 rows gives 42 points, but 3 per session are 45.
        let e = run(
            PlanSetup {
                sessions: 15,
                ..points
            },
            44,
        );
        assert!(
            e.contains("plan at least 45") && e.contains("15 sessions"),
            "{e}"
        );
    }

    #[test]
    fn too_many_or_too_few_poses_are_refused() {
        let r = sspm();
        let o = PlanOptions {
            poses: 6,
            ..PlanOptions::default()
        };
        let e = plan(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap_err();
        assert!(e.to_string().contains("at least 7"), "{e}");
        let o = PlanOptions {
            poses: 50,
            candidates: 20,
            ..PlanOptions::default()
        };
        let e = plan(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap_err();
        assert!(e.to_string().contains("50 poses were asked for"), "{e}");
    }
}
