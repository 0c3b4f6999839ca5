//! A tracker or motion-capture experiment on the simulated machine (docs/MODEL.md, "Beyond the
//! paper"): the instrument stands metres away, rotated anyhow, and is moved between sessions,
//! so each session measures in its own frame `meas_from_base`; it sees a reflector or marker
//! (a point) or a frame fixed to the platform somewhere (the tool); the legs have scale and
//! quadratic errors; and a few poses are gross errors, as when a marker was occluded and
//! another one taken for it. Everything identify can fit is drawn here, so every part of the
//! model can be judged against a known truth.
//!
//! The true robot's joint errors are drawn as the CMM experiment draws them and then freed of
//! any rigid motion of all base joints together and of all platform joints together. Such a
//! motion is no error of the machine a tracker can see: the frames and the tool absorb it,
//! and identify fixes it by keeping those components at the nominal robot (docs/FORMATS.md, the
//! gauge). Left out, the truth is in the datum identify uses, and the written truth compares
//! with an identified robot file number by number.

use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{SimError, SimOptions, Simulator, gaussian};
use crate::calib::params::{PARAMETERS, to_vector, with_vector};
use crate::calib::setup::{Layout, ModelParts, SessionFrames, platform_from_measured, target_pose};
use crate::measurement::{MeasuredKind, Measurement, PoseId};
use crate::model::{LEGS, Pose, Robot, Tool};

/// The target on the platform the instrument sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ToolChoice {
    /// The platform frame's origin itself: no tool in the true robot.
    None,
    /// This tool; a point tool is taken as a frame with no rotation when frames are measured.
    Given(Tool),
    /// Drawn at random: within a platform radius across the platform and up to half of one
    /// above it, and for a measured frame rotated by up to 0.3 rad about each axis.
    Random,
}

/// What the experiment draws and how it is measured; the joint and offset errors, the
/// clearance, the workspace and the instrument's noise (`position_noise_mm`,
/// `angle_noise_rad`) are those of `sim`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerOptions {
    pub sim: SimOptions,
    /// Points (a tracker reflector: x, y, z only) or frames (motion capture of a rigid body).
    pub target: MeasuredKind,
    /// Placements of the instrument, each with its own random frame; 0 measures in the base
    /// frame, as a CMM registered to the base plate does.
    pub sessions: usize,
    /// How far the instrument stands from the base origin (mm).
    pub instrument_distance_mm: f64,
    pub tool: ToolChoice,
    /// Standard deviation of each leg's scale error `s_i` (dimensionless).
    pub scale_error: f64,
    /// Standard deviation of each leg's quadratic error `q_i` (1/mm).
    pub quadratic_error: f64,
    /// Calibration poses given a gross position error.
    pub gross: usize,
    /// Size of each gross error (mm), in a random direction.
    pub gross_mm: f64,
}

impl Default for TrackerOptions {
    /// A point target on one session two metres away, no tool, ideal legs, no gross errors.
    fn default() -> Self {
        Self {
            sim: SimOptions::default(),
            target: MeasuredKind::Point,
            sessions: 1,
            instrument_distance_mm: 2000.0,
            tool: ToolChoice::None,
            scale_error: 0.0,
            quadratic_error: 0.0,
            gross: 0,
            gross_mm: 2.0,
        }
    }
}

/// A pose given a gross error: which, and by how much (instrument frame, mm).
#[derive(Debug, Clone, PartialEq)]
pub struct GrossError {
    pub id: PoseId,
    pub session: String,
    pub offset: Vector3<f64>,
}

/// A complete simulated tracker experiment.
#[derive(Debug, Clone)]
pub struct TrackerExperiment {
    /// The machine; `simulator.truth` holds the leg scale and quadratic errors and the tool.
    pub simulator: Simulator,
    /// Each session's true `meas_from_base` (empty when measured in the base frame).
    pub frames: SessionFrames,
    /// Calibration poses with their targets (ids 1..=n), gross errors included.
    pub calibration: Vec<(Measurement, Pose)>,
    /// Validation poses with their targets (ids following the calibration ones), all good.
    pub validation: Vec<(Measurement, Pose)>,
    /// The calibration poses with a gross error, in pose order.
    pub gross: Vec<GrossError>,
    pub options: TrackerOptions,
}

impl TrackerExperiment {
    pub fn calibration_measurements(&self) -> Vec<Measurement> {
        self.calibration.iter().map(|(m, _)| m.clone()).collect()
    }

    pub fn validation_measurements(&self) -> Vec<Measurement> {
        self.validation.iter().map(|(m, _)| m.clone()).collect()
    }

    pub fn gross_ids(&self) -> Vec<PoseId> {
        self.gross.iter().map(|g| g.id.clone()).collect()
    }

    /// The session names in order (`default` for one session or none).
    pub fn sessions(&self) -> Vec<String> {
        session_names(self.options.sessions)
    }

    /// Measures `targets` on this experiment's machine, each in its session (one of
    /// [`Self::sessions`]), as the calibration poses were measured (the nominal controller,
    /// clearance, the instrument's noise; no gross errors), with ids from `first_id`: how a
    /// set of poses chosen elsewhere, a plan, is measured on the same truth.
    pub fn measure_targets(
        &mut self,
        targets: &[(Pose, String)],
        first_id: usize,
    ) -> Result<Vec<(Measurement, Pose)>, SimError> {
        let names = self.sessions();
        if let Some((_, s)) = targets.iter().find(|(_, s)| !names.contains(s)) {
            return Err(SimError::UnknownSession {
                session: s.clone(),
                known: names.join(", "),
            });
        }
        let (poses, sessions): (Vec<Pose>, Vec<String>) = targets.iter().cloned().unzip();
        let options = self.options;
        Run {
            simulator: &mut self.simulator,
            frames: &self.frames,
            options: &options,
        }
        .measure(&poses, &sessions, first_id)
    }

    /// The position error (mm), as the instrument of `session` sees it, of the platform's
    /// target when the true robot is driven, with the clearance errors `clearance[k]`, by
    /// the legs `model` (and its `frames`) commands to show the target where it would be
    /// with the true platform at `targets[k]`. This is how a tracker user places a robot:
    /// in the instrument's frame, the only one the measurements realise. A base frame moved
    /// together with the instrument's frame, which the measurements hardly tell apart in a
    /// small workspace, then moves nothing. NaN where forward kinematics fails.
    pub fn tracking_errors(
        &self,
        model: &Robot,
        frames: &SessionFrames,
        session: &str,
        targets: &[Pose],
        clearance: &[[f64; LEGS]],
    ) -> Vec<f64> {
        let truth = &self.simulator.truth;
        let (true_frame, model_frame) = (self.frames.get(session), frames.get(session));
        targets
            .iter()
            .zip(clearance)
            .map(|(t, e)| {
                let wanted = target_pose(true_frame, t, truth.tool.as_ref());
                let platform = platform_from_measured(model_frame, &wanted, model.tool.as_ref());
                self.simulator
                    .reach(&model.commanded_legs(&platform), e, t)
                    .map_or(f64::NAN, |x| {
                        let seen = target_pose(true_frame, &x, truth.tool.as_ref());
                        (seen.position - wanted.position).norm()
                    })
            })
            .collect()
    }
}

fn session_names(sessions: usize) -> Vec<String> {
    crate::measurement::numbered_sessions(sessions)
}

/// `robot` with the rigid motion of its base joints and of its platform joints (relative to
/// `nominal`, linearised there exactly as identify's gauge is) removed from its joint errors.
/// Leg offsets and everything else are kept.
pub fn without_rigid_motion(nominal: &Robot, robot: &Robot) -> Robot {
    let layout = Layout::new(ModelParts::ALL, vec![String::new()], 3);
    let dirs: Vec<DVector<f64>> = layout
        .gauge_directions(nominal)
        .iter()
        .map(|d| d.rows(0, PARAMETERS).into_owned())
        .collect();
    let g = DMatrix::from_columns(&dirs);
    let start = to_vector(nominal);
    let d = to_vector(robot) - &start;
    // A nominal robot whose joints are all on one line has dependent directions: nothing
    // sensible to remove then, and the errors are kept as drawn.
    let Some(c) = (g.transpose() * &g).cholesky() else {
        return robot.clone();
    };
    let free = &d - &g * c.solve(&(g.transpose() * &d));
    with_vector(robot, &(start + free))
}

fn unit_vector(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::from_fn(|_, _| gaussian(rng, 1.0));
        let n = v.norm();
        if n > 1e-6 {
            return v / n;
        }
    }
}

/// A rotation uniform over all rotations (a normalised Gaussian quaternion).
fn random_rotation(rng: &mut ChaCha8Rng) -> nalgebra::Matrix3<f64> {
    loop {
        let q = Quaternion::new(
            gaussian(rng, 1.0),
            gaussian(rng, 1.0),
            gaussian(rng, 1.0),
            gaussian(rng, 1.0),
        );
        if q.norm() > 1e-6 {
            return UnitQuaternion::from_quaternion(q)
                .to_rotation_matrix()
                .into_inner();
        }
    }
}

fn check(options: &TrackerOptions, poses: usize) -> Result<(), SimError> {
    for (name, v) in [
        ("gross error size", options.gross_mm),
        ("instrument distance", options.instrument_distance_mm),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(SimError::BadSize(name));
        }
    }
    if options.gross > poses {
        return Err(SimError::TooManyGross {
            gross: options.gross,
            poses,
        });
    }
    if let ToolChoice::Given(t) = options.tool {
        if !t.is_finite() {
            return Err(SimError::BadSize("tool"));
        }
        if options.target == MeasuredKind::Point && matches!(t, Tool::Frame(_)) {
            return Err(SimError::FrameToolOnPoint);
        }
    }
    Ok(())
}

/// Simulates a tracker experiment of `poses` calibration and `validation` validation poses
/// from `seed`. The poses are measured session after session (the instrument is moved once
/// between them), in equal blocks; the gross errors are on calibration poses only.
pub fn simulate_tracker_experiment(
    nominal: &Robot,
    options: TrackerOptions,
    seed: u64,
    poses: usize,
    validation: usize,
) -> Result<TrackerExperiment, SimError> {
    check(&options, poses)?;
    let mut simulator = Simulator::new(nominal, options.sim, seed)?;
    simulator.truth = without_rigid_motion(nominal, &simulator.truth);
    simulator.draw_leg_errors(options.scale_error, options.quadratic_error)?;
    let rng = &mut simulator.rng;
    let frame_target = options.target == MeasuredKind::Frame;
    simulator.truth.tool = match options.tool {
        ToolChoice::None => None,
        ToolChoice::Given(Tool::Point(p)) if frame_target => Some(Tool::Frame(Pose::from_array([
            p.x, p.y, p.z, 0.0, 0.0, 0.0,
        ]))),
        ToolChoice::Given(t) => Some(t),
        ToolChoice::Random => {
            let r = nominal.platform_radius().max(1.0);
            let p = Vector3::new(
                rng.random_range(-r..r),
                rng.random_range(-r..r),
                rng.random_range(0.0..0.5 * r),
            );
            Some(if frame_target {
                let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-0.3..0.3));
                Tool::Frame(Pose::from_array([p.x, p.y, p.z, a[0], a[1], a[2]]))
            } else {
                Tool::Point(p)
            })
        }
    };
    let names = session_names(options.sessions);
    let frames = if options.sessions == 0 {
        SessionFrames::none()
    } else {
        SessionFrames {
            frames: names
                .iter()
                .map(|s| {
                    let rotation = random_rotation(rng);
                    let position = unit_vector(rng) * options.instrument_distance_mm;
                    (s.clone(), Pose::from_position_rotation(position, &rotation))
                })
                .collect(),
        }
    };

    let targets = simulator.sample_targets(poses)?;
    let vtargets = simulator.sample_targets(validation)?;
    // Drawn apart from the measurement noise, so that the same seed with and without gross
    // errors measures the same poses.
    let mut gross_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6772_6f73_735f_6572);
    let mut chosen: Vec<usize> =
        rand::seq::index::sample(&mut gross_rng, poses, options.gross).into_vec();
    chosen.sort_unstable();
    let offsets: Vec<Vector3<f64>> = chosen
        .iter()
        .map(|_| unit_vector(&mut gross_rng) * options.gross_mm)
        .collect();

    let mut run = Run {
        simulator: &mut simulator,
        frames: &frames,
        options: &options,
    };
    let mut calibration = run.measure(&targets, &in_blocks(&names, poses), 1)?;
    let validation = run.measure(&vtargets, &in_blocks(&names, validation), poses + 1)?;
    let mut gross = Vec::with_capacity(chosen.len());
    for (k, offset) in chosen.into_iter().zip(offsets) {
        let m = &mut calibration[k].0;
        m.measured = Pose {
            position: m.measured.position + offset,
            ..m.measured
        };
        gross.push(GrossError {
            id: m.id.clone(),
            session: m.session.clone(),
            offset,
        });
    }
    Ok(TrackerExperiment {
        simulator,
        frames,
        calibration,
        validation,
        gross,
        options,
    })
}

/// The session of each of `n` poses measured session after session in equal blocks (the
/// instrument moved once between them).
fn in_blocks(names: &[String], n: usize) -> Vec<String> {
    (0..n)
        .map(|k| names[(k * names.len()) / n.max(1)].clone())
        .collect()
}

/// The measuring of one experiment: the machine, where the instrument stood, and how.
struct Run<'a> {
    simulator: &'a mut Simulator,
    frames: &'a SessionFrames,
    options: &'a TrackerOptions,
}

impl Run<'_> {
    /// Drives the true robot to each target with the nominal controller and measures its
    /// target in its session's frame (`sessions[k]` for `targets[k]`), with the
    /// instrument's noise.
    fn measure(
        &mut self,
        targets: &[Pose],
        sessions: &[String],
        first_id: usize,
    ) -> Result<Vec<(Measurement, Pose)>, SimError> {
        let n = targets.len();
        let mut out = Vec::with_capacity(n);
        for (k, (target, session)) in targets.iter().zip(sessions).enumerate() {
            let s = &mut *self.simulator;
            let commanded = s.nominal.commanded_legs(target);
            let clearance = s.draw_clearance();
            let platform = s
                .reach(&commanded, &clearance, target)
                .ok_or(SimError::ForwardKinematics { pose: first_id + k })?;
            let seen = target_pose(self.frames.get(session), &platform, s.truth.tool.as_ref());
            let o = self.options.sim;
            let dp = Vector3::from_fn(|_, _| gaussian(&mut s.rng, o.position_noise_mm));
            let (measured, kind) = match self.options.target {
                MeasuredKind::Point => {
                    let p = seen.position + dp;
                    (Pose::new(p.x, p.y, p.z, 0.0, 0.0, 0.0), MeasuredKind::Point)
                }
                MeasuredKind::Frame => {
                    let dw = Vector3::from_fn(|_, _| gaussian(&mut s.rng, o.angle_noise_rad));
                    let rotation = nalgebra::Rotation3::new(dw).matrix() * seen.rotation();
                    (
                        Pose::from_position_rotation(seen.position + dp, &rotation),
                        MeasuredKind::Frame,
                    )
                }
            };
            let mut m = Measurement::frame(PoseId::from(first_id + k), commanded, measured, 0);
            m.kind = kind;
            m.session = session.clone();
            out.push((m, *target));
        }
        Ok(out)
    }
}
