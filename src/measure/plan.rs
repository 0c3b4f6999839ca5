//! The plan of a live measurement, checked whole before the robot is moved once
//! (docs/FORMATS.md, "Live measurement", "Move commands take values, never code"). A plan is
//! data and may come from someone else: a row whose legs leave the stroke, whose pose the
//! model cannot reach by forward kinematics, or whose probe path leaves the CMM's work volume
//! would be found only after the robot or the probe had been sent there. [`check_plan`] finds
//! every such row at once and says each in one line, so that `hexcal measure` and the
//! window's Measure tab refuse the same plans in the same words.
//!
//! A move command given the target pose (`{x}` … `{c}`) hands the path to the controller,
//! and LinuxCNC's `G0` in world mode, like the pose controllers of hexapod vendors, goes
//! along the straight line in pose space. Between two poses inside the stroke that line can
//! leave it (the reachable poses are no convex set): [`check_straight_moves`] follows it from
//! home through the plan, so that hexcal says so before the controller stops the machine.

use nalgebra::{Matrix4, Vector3};

use crate::cmm::probing::{Plate, PlateProgram, ProbeSetup, homogeneous, plate_targets};
use crate::io::{Commanded, PlanRow};
use crate::measurement::PoseId;
use crate::model::{LEGS, Pose, Robot};

use super::moves::MoveValues;

/// How many bad rows one message lists before it counts the rest.
const LISTED: usize = 20;

/// The steps a straight move is followed in: at most this far apart in position (mm) and
/// in each angle (rad), so that a leg's excursion between steps is far below a micrometre's
/// worth of stroke margin lost; and at most [`MAX_STEPS`] of them.
const STEP_MM: f64 = 0.25;
const STEP_RAD: f64 = 0.0025;
const MAX_STEPS: usize = 20_000;

/// One pose of a plan: its id, where it came from and what the robot is commanded.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPose {
    pub id: PoseId,
    /// The plan file's line (1-based), for a plan read from a file.
    pub line: Option<usize>,
    /// The commanded legs (mm).
    pub legs: [f64; LEGS],
    /// The target pose, for a plan of target poses (`cmd_x … cmd_gamma`).
    pub target: Option<Pose>,
}

impl PlannedPose {
    /// A pose of a plan file; a target pose's legs are those `robot` commands for it.
    pub fn from_row(row: PlanRow, robot: &Robot) -> PlannedPose {
        let (legs, target) = match row.commanded {
            Commanded::Legs(l) => (l, None),
            Commanded::Pose(p) => (robot.commanded_legs(&p), Some(p)),
            Commanded::Target { legs, target } => (legs, Some(target)),
        };
        PlannedPose {
            id: row.id,
            line: Some(row.line),
            legs,
            target,
        }
    }

    /// A target pose of a plan made in the program (the Analysis planner's).
    pub fn of_target(id: PoseId, target: Pose, robot: &Robot) -> PlannedPose {
        PlannedPose {
            id,
            line: None,
            legs: robot.commanded_legs(&target),
            target: Some(target),
        }
    }

    /// What the move command is given for this pose.
    pub fn move_values(&self) -> MoveValues {
        MoveValues {
            id: self.id.clone(),
            legs: self.legs,
            target: self.target,
        }
    }

    /// "line 4 (pose 3)", or "pose 3" for a plan made in the program.
    fn place(&self) -> String {
        match self.line {
            Some(l) => format!("line {l} (pose {})", self.id),
            None => format!("pose {}", self.id),
        }
    }
}

/// Reads a plan file into poses, target poses made legs by `robot`.
pub fn plan_of_rows(rows: Vec<PlanRow>, robot: &Robot) -> Vec<PlannedPose> {
    rows.into_iter()
        .map(|r| PlannedPose::from_row(r, robot))
        .collect()
}

/// A plan that cannot be measured as it is: every bad row, one line each.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{plan}: the plan cannot be measured as it is, nothing was moved: {}{}",
    problems.join("; "),
    if *count > problems.len() { format!("; … and {} more", count - problems.len()) } else { String::new() }
)]
pub struct PlanError {
    /// The plan's name (its file).
    pub plan: String,
    /// The first [`LISTED`] problems, each "line N (pose P): what".
    pub problems: Vec<String>,
    /// How many problems there are in all (the base's among them).
    pub count: usize,
}

impl PlanError {
    /// `Ok` when there are no problems, else the error that lists the first of them.
    fn unless_empty(source: &str, problems: Vec<String>) -> Result<(), PlanError> {
        if problems.is_empty() {
            return Ok(());
        }
        Err(PlanError {
            plan: source.to_string(),
            count: problems.len(),
            problems: problems.into_iter().take(LISTED).collect(),
        })
    }
}

/// Why the robot or the probe cannot be sent to `pose`, or `None` when both can: the legs
/// inside the stroke, forward kinematics converging, and (with a work volume in the set-up)
/// every point of the platform's probe path inside it, the robot standing where the set-up
/// puts it.
pub fn pose_problem(pose: &PlannedPose, robot: &Robot, setup: &ProbeSetup) -> Option<String> {
    if pose.id.to_string().chars().any(char::is_control) {
        return Some("the pose id has a control character".into());
    }
    if let Some(k) = pose.legs.iter().position(|l| !l.is_finite()) {
        return Some(format!(
            "leg {} has no commanded length (the target is out of the model's reach)",
            k + 1
        ));
    }
    let real = robot.geometric_from_commanded(&pose.legs);
    let outside = robot.legs_outside_stroke(&real);
    if !outside.is_empty() {
        return Some(
            outside
                .iter()
                .map(|&i| robot.outside_stroke(i, real[i]))
                .collect::<Vec<_>>()
                .join(", "),
        );
    }
    let fk = robot.forward_kinematics_commanded(&pose.legs);
    if !fk.converged {
        return Some(
            "the robot model's forward kinematics does not converge for these legs".into(),
        );
    }
    let mcs_from_platform =
        setup.mcs_from_base() * homogeneous(&fk.pose.rotation(), &fk.pose.position);
    path_problem(Plate::Platform, &mcs_from_platform, setup)
}

/// The first point of a plate's probe path outside the set-up's work volume, said as a
/// problem; `None` without a work volume or when the whole path is inside.
pub fn path_problem(
    plate: Plate,
    mcs_from_plate: &Matrix4<f64>,
    setup: &ProbeSetup,
) -> Option<String> {
    program_problem(&plate_targets(plate, mcs_from_plate, setup), setup)
}

/// The first point of a plate program's path outside the set-up's work volume, said as a
/// problem: `crate::measure` asks it of every plate before it sends the first command.
pub fn program_problem(program: &PlateProgram, setup: &ProbeSetup) -> Option<String> {
    let path = program.path(setup);
    let p = path.iter().find(|p| !setup.in_work_volume(p))?;
    Some(format!(
        "the probe would go to {} mm, outside the work volume {}",
        xyz(p),
        setup
            .work_volume_mm
            .map(|[lo, hi]| format!("{} – {} mm", xyz(&lo), xyz(&hi)))
            .unwrap_or_default()
    ))
}

fn xyz(p: &Vector3<f64>) -> String {
    format!("({:.3}, {:.3}, {:.3})", p.x, p.y, p.z)
}

/// Why the straight move in pose space from `from` to `to` cannot be made, or `None`: the
/// leg that goes farthest out of the stroke on the way, at its farthest.
pub fn straight_move_problem(from: &Pose, to: &Pose, robot: &Robot) -> Option<String> {
    let (a, b) = (from.to_array(), to.to_array());
    let position = (to.position - from.position).norm() / STEP_MM;
    let angle = (3..6).map(|k| (b[k] - a[k]).abs()).fold(0.0, f64::max) / STEP_RAD;
    let steps = (position.max(angle).ceil() as usize).clamp(1, MAX_STEPS);
    // (how far out, leg, length) of the worst point.
    let mut worst: Option<(f64, usize, f64)> = None;
    for s in 0..=steps {
        let t = s as f64 / steps as f64;
        let p = Pose::from_array(std::array::from_fn(|k| a[k] + t * (b[k] - a[k])));
        let legs = robot.inverse_kinematics(&p);
        for (i, l) in legs.iter().enumerate() {
            let out = (robot.leg_min - l).max(l - robot.leg_max);
            if out > 0.0 && worst.is_none_or(|(w, _, _)| out > w) {
                worst = Some((out, i, *l));
            }
        }
    }
    worst.map(|(_, i, l)| {
        format!(
            "leg {} reaches {l:.3} mm on the straight move in pose space, outside the stroke {}–{} mm",
            i + 1,
            robot.leg_min,
            robot.leg_max
        )
    })
}

/// For a move command given the target pose: every straight move of the plan in pose space,
/// from home to the first target and from each to the next, inside the stroke; `source`
/// names the plan in the message. Rows without a target (legs) are moved to by legs, which
/// a controller interpolates inside the stroke; the move after one starts from it.
pub fn check_straight_moves(
    source: &str,
    plan: &[PlannedPose],
    robot: &Robot,
) -> Result<(), PlanError> {
    let mut from = (robot.home, "home".to_string());
    let mut problems = Vec::new();
    for p in plan {
        let here = match p.target {
            Some(t) => t,
            None => {
                let fk = robot.forward_kinematics_commanded(&p.legs);
                if !fk.converged {
                    // pose_problem says so; the next move starts from nowhere known.
                    continue;
                }
                fk.pose
            }
        };
        if p.target.is_some()
            && let Some(why) = straight_move_problem(&from.0, &here, robot)
        {
            problems.push(format!("{}: from {}, {why}", p.place(), from.1));
        }
        from = (here, format!("pose {}", p.id));
    }
    PlanError::unless_empty(source, problems)
}

/// Checks the whole plan (and the base's probe path) before anything moves; `source` names
/// the plan in the message.
pub fn check_plan(
    source: &str,
    plan: &[PlannedPose],
    robot: &Robot,
    setup: &ProbeSetup,
) -> Result<(), PlanError> {
    let base = path_problem(Plate::Base, &setup.mcs_from_base(), setup)
        .map(|why| format!("the base: {why}"));
    let problems: Vec<String> = base
        .into_iter()
        .chain(plan.iter().filter_map(|p| {
            pose_problem(p, robot, setup).map(|why| format!("{}: {why}", p.place()))
        }))
        .collect();
    PlanError::unless_empty(source, problems)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(id: usize, legs: [f64; LEGS]) -> PlannedPose {
        PlannedPose {
            id: PoseId::from(id),
            line: Some(id + 1),
            legs,
            target: None,
        }
    }

    #[test]
    fn every_bad_row_is_named_with_its_line_and_leg() {
        let robot = crate::sspm_robot();
        let home = robot.commanded_legs(&robot.home);
        let mut long = home;
        long[0] = robot.leg_max + 50.0;
        let mut nan = home;
        nan[3] = f64::NAN;
        let plan = [pose(1, home), pose(2, long), pose(3, home), pose(4, nan)];
        let e = check_plan("p.csv", &plan, &robot, &ProbeSetup::default()).unwrap_err();
        assert_eq!(e.count, 2, "{e}");
        let text = e.to_string();
        assert!(
            text.starts_with("p.csv: the plan cannot be measured"),
            "{text}"
        );
        assert!(text.contains("line 3 (pose 2): leg 1 at "), "{text}");
        assert!(text.contains("outside the stroke"), "{text}");
        assert!(
            text.contains("line 5 (pose 4): leg 4 has no commanded length"),
            "{text}"
        );
        assert!(check_plan("p.csv", &plan[..1], &robot, &ProbeSetup::default()).is_ok());
    }

    #[test]
    fn a_work_volume_the_probe_path_leaves_refuses_the_plan() {
        let robot = crate::sspm_robot();
        let plan = [pose(1, robot.commanded_legs(&robot.home))];
        let mut setup = ProbeSetup::default();
        let o = setup.mcs_from_base().fixed_view::<3, 1>(0, 3).into_owned();
        // A volume around the base only: the platform above it is out of reach.
        setup.work_volume_mm = Some([
            o - Vector3::new(1e4, 1e4, 1e3),
            o + Vector3::new(1e4, 1e4, 1.0),
        ]);
        let e = check_plan("p.csv", &plan, &robot, &setup).unwrap_err();
        assert!(
            e.problems
                .iter()
                .any(|p| p.contains("outside the work volume")),
            "{e}"
        );
    }

    fn target(id: usize, p: [f64; 6], robot: &Robot) -> PlannedPose {
        PlannedPose::of_target(PoseId::from(id), Pose::from_array(p), robot)
    }

    /// A pose of `hexcal plan` at the edge of the workspace, inside the stroke at both ends
    /// of the move from home, which LinuxCNC refused half-way ("Exceeded NEGATIVE soft limit
    /// on joint 2"): hexcal names the same leg before anything moves.
    #[test]
    fn a_straight_move_that_leaves_the_stroke_between_good_poses_is_named() {
        let robot = crate::sspm_robot();
        let edge = [
            35.491577609791435,
            34.10063579976742,
            78.87121384924627,
            -0.09598020803727053,
            -0.33969652888500024,
            -0.7959850972466086,
        ];
        let near = [2.0, -3.0, 104.0, 0.02, -0.01, 0.03];
        let plan = [target(1, near, &robot), target(2, edge, &robot)];
        assert!(check_plan("p.csv", &plan, &robot, &ProbeSetup::default()).is_ok());
        let e = check_straight_moves("p.csv", &plan, &robot).unwrap_err();
        assert_eq!(e.count, 1, "{e}");
        let text = &e.problems[0];
        assert!(
            text.starts_with("pose 2: from pose 1, leg 3 reaches 8")
                && text.contains("outside the stroke 85–130 mm"),
            "{text}"
        );
        assert!(check_straight_moves("p.csv", &plan[..1], &robot).is_ok());
        // Legs alone are moved to by legs: no straight line in pose space to follow.
        let legs = [pose(1, robot.commanded_legs(&Pose::from_array(edge)))];
        assert!(check_straight_moves("p.csv", &legs, &robot).is_ok());
    }
}
