//! A synthetic robot and CMM that stand in for the real ones, so every part of the chain can
//! be checked against a known truth.
//!
//! The true robot is the nominal one plus random joint-coordinate and leg-offset errors. A
//! move to a target commands the nominal model's legs (`IK_nominal(target) − δl_nominal`);
//! the real legs are those plus the true offsets plus a clearance error drawn uniformly in
//! `±δ_i/2` for each move (ball-screw backlash plus two joint clearances, docs/MODEL.md); the CMM
//! then sees the true robot's forward kinematics of those legs with its own noise.
//! [`tracker`] measures the same machine as a tracker or motion-capture system does: in
//! each session's own frame, a target on the platform, with non-ideal legs and gross errors.
//! [`cmm_world`] puts the true robot's plates on a CMM that is probed live, point by point
//! (the machine of the simulated I++ DME server).

pub mod cmm_world;
pub mod features;
pub mod tracker;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::calib::identify::{PAPER_CMM_NOISE_MM, PAPER_PLATE_MM};
use crate::measurement::{Measurement, PoseId};
use crate::model::{LEGS, Pose, Robot};

/// The box around `home` that calibration poses are drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// Half-width in x and y (mm).
    pub xy_mm: f64,
    /// Half-height in z (mm).
    pub z_mm: f64,
    /// Largest |α| and |β| (rad).
    pub tilt_rad: f64,
    /// Largest |γ| (rad).
    pub yaw_rad: f64,
    /// Commanded legs stay this far inside the stroke (mm).
    pub margin_mm: f64,
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            xy_mm: 15.0,
            z_mm: 15.0,
            tilt_rad: 8f64.to_radians(),
            yaw_rad: 10f64.to_radians(),
            margin_mm: 0.5,
        }
    }
}

/// Sizes of the simulated errors and noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// Standard deviation of each joint coordinate error (mm).
    pub joint_error_mm: f64,
    /// Standard deviation of each leg offset error (mm).
    pub offset_error_mm: f64,
    /// Range the per-leg clearance band `δ_i` is drawn from (mm); `(0, 0)` for none.
    pub clearance_mm: (f64, f64),
    /// CMM position noise per axis, standard deviation (mm).
    pub position_noise_mm: f64,
    /// CMM orientation noise per axis, standard deviation (rad).
    pub angle_noise_rad: f64,
    pub workspace: Workspace,
}

impl Default for SimOptions {
    /// Errors at the paper's scale: about 0.35 mm worst uncalibrated position error on the
    /// SSPM robot, the paper's clearance band and a 0.6 µm CMM.
    fn default() -> Self {
        Self {
            joint_error_mm: 0.08,
            offset_error_mm: 0.1,
            clearance_mm: (0.0083, 0.0099),
            position_noise_mm: PAPER_CMM_NOISE_MM,
            angle_noise_rad: PAPER_CMM_NOISE_MM / PAPER_PLATE_MM,
            workspace: Workspace::default(),
        }
    }
}

impl SimOptions {
    /// No clearance and no CMM noise: the measurements are the true robot's exact poses.
    pub fn noise_free(self) -> Self {
        Self {
            clearance_mm: (0.0, 0.0),
            position_noise_mm: 0.0,
            angle_noise_rad: 0.0,
            ..self
        }
    }
}

/// The simulated machine: the true robot and its legs' clearance bands.
#[derive(Debug, Clone)]
pub struct Simulator {
    pub nominal: Robot,
    pub truth: Robot,
    /// `δ_i`: full clearance band of each leg (mm).
    pub clearance: [f64; LEGS],
    pub options: SimOptions,
    rng: ChaCha8Rng,
}

/// Why a simulation could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(
        "no pose inside the leg limits was found in {tries} tries (is the workspace box inside the stroke {min}–{max} mm?)"
    )]
    NoReachablePose { tries: usize, min: f64, max: f64 },
    #[error("the true robot's forward kinematics did not converge for target {pose}")]
    ForwardKinematics { pose: usize },
    #[error("{0} must be a finite, non-negative number")]
    BadSize(&'static str),
    #[error("{gross} gross errors were asked for among only {poses} calibration poses")]
    TooManyGross { gross: usize, poses: usize },
    #[error("a point target has no orientation: give the tool as x, y, z (or measure frames)")]
    FrameToolOnPoint,
    #[error("session '{session}' is not one of the experiment's ({known})")]
    UnknownSession { session: String, known: String },
}

fn gaussian(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    if sigma > 0.0 {
        Normal::new(0.0, sigma).map_or(0.0, |n| n.sample(rng))
    } else {
        0.0
    }
}

impl Simulator {
    /// A true robot drawn from `seed`: nominal plus random errors.
    pub fn new(nominal: &Robot, options: SimOptions, seed: u64) -> Result<Self, SimError> {
        for (name, v) in [
            ("joint error", options.joint_error_mm),
            ("offset error", options.offset_error_mm),
            ("clearance", options.clearance_mm.0),
            ("clearance", options.clearance_mm.1),
            ("CMM position noise", options.position_noise_mm),
            ("CMM angle noise", options.angle_noise_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::BadSize(name));
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut truth = nominal.clone();
        let s = options.joint_error_mm;
        for i in 0..LEGS {
            for k in 0..3 {
                truth.base_joints[i][k] += gaussian(&mut rng, s);
                truth.platform_joints[i][k] += gaussian(&mut rng, s);
            }
            truth.leg_offsets[i] += gaussian(&mut rng, options.offset_error_mm);
        }
        truth.name = format!("{} (simulated truth, seed {seed})", nominal.name);
        let (lo, hi) = options.clearance_mm;
        let clearance = std::array::from_fn(|_| {
            if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            }
        });
        Ok(Self {
            nominal: nominal.clone(),
            truth,
            clearance,
            options,
            rng,
        })
    }

    /// Gives each true leg a scale and a quadratic error (docs/MODEL.md, non-ideal legs),
    /// drawn with standard deviations `scale` (a fraction) and `quadratic` (1/mm) from the
    /// simulator's own random stream, so the same seed and sizes give the same legs.
    pub fn draw_leg_errors(&mut self, scale: f64, quadratic: f64) -> Result<(), SimError> {
        for (name, v) in [("scale error", scale), ("quadratic error", quadratic)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::BadSize(name));
            }
        }
        for i in 0..LEGS {
            self.truth.leg_scale[i] = gaussian(&mut self.rng, scale);
        }
        for i in 0..LEGS {
            self.truth.leg_quadratic[i] = gaussian(&mut self.rng, quadratic);
        }
        Ok(())
    }

    /// `n` target poses drawn uniformly from the workspace box whose nominal commanded legs
    /// lie inside the stroke (less the margin).
    pub fn sample_targets(&mut self, n: usize) -> Result<Vec<Pose>, SimError> {
        let w = self.options.workspace;
        let home = self.nominal.home;
        let mut out = Vec::with_capacity(n);
        let max_tries = 1000 * n.max(1);
        let mut tries = 0;
        let sym = |rng: &mut ChaCha8Rng, half: f64| {
            if half > 0.0 {
                rng.random_range(-half..half)
            } else {
                0.0
            }
        };
        while out.len() < n {
            tries += 1;
            if tries > max_tries {
                return Err(SimError::NoReachablePose {
                    tries: max_tries,
                    min: self.nominal.leg_min,
                    max: self.nominal.leg_max,
                });
            }
            let offset = [
                sym(&mut self.rng, w.xy_mm),
                sym(&mut self.rng, w.xy_mm),
                sym(&mut self.rng, w.z_mm),
                sym(&mut self.rng, w.tilt_rad),
                sym(&mut self.rng, w.tilt_rad),
                sym(&mut self.rng, w.yaw_rad),
            ];
            let h = home.to_array();
            let target = Pose::from_array(std::array::from_fn(|i| h[i] + offset[i]));
            let legs = self.nominal.inverse_kinematics(&target);
            let inside = legs.iter().all(|l| {
                *l >= self.nominal.leg_min + w.margin_mm && *l <= self.nominal.leg_max - w.margin_mm
            });
            if inside {
                out.push(target);
            }
        }
        Ok(out)
    }

    /// One move's clearance error of each real leg, uniform in `±δ_i/2` (zero for a leg
    /// without clearance, and then no random number is drawn, as before clearance existed).
    pub fn draw_clearance(&mut self) -> [f64; LEGS] {
        let mut out = [0.0; LEGS];
        for (i, l) in out.iter_mut().enumerate() {
            let half = self.clearance[i] / 2.0;
            if half > 0.0 {
                *l = self.rng.random_range(-half..half);
            }
        }
        out
    }

    /// Where the true robot's platform goes (base frame) when `commanded` is commanded and
    /// the clearance moves its real legs by `clearance`; forward kinematics starts at `near`
    /// (the target), which keeps the assembly mode. `None` when it does not converge.
    pub fn reach(
        &self,
        commanded: &[f64; LEGS],
        clearance: &[f64; LEGS],
        near: &Pose,
    ) -> Option<Pose> {
        let mut real = self.truth.geometric_from_commanded(commanded);
        for (l, e) in real.iter_mut().zip(clearance) {
            *l += e;
        }
        let fk = self
            .truth
            .forward_kinematics_from(&real, near, &Default::default());
        fk.converged.then_some(fk.pose)
    }

    /// The position error (mm) of the point `at` (platform frame) left at each target when
    /// the true robot is driven by the legs `model` commands for it (`hexcal compensate`)
    /// and moved by the clearance errors `clearance[k]`: the same realisation can then be
    /// given to another model, so that two models are compared on the same noise. `at` is
    /// the platform origin (zero) or, for a tracker, the target it measured. NaN where
    /// forward kinematics fails.
    pub fn compensation_errors(
        &self,
        model: &Robot,
        targets: &[Pose],
        clearance: &[[f64; LEGS]],
        at: &Vector3<f64>,
    ) -> Vec<f64> {
        targets
            .iter()
            .zip(clearance)
            .map(|(t, e)| {
                self.reach(&model.commanded_legs(t), e, t)
                    .map_or(f64::NAN, |p| {
                        (p.position + p.rotation() * at - t.position - t.rotation() * at).norm()
                    })
            })
            .collect()
    }

    /// Drives the true robot to each target with the nominal controller and measures it.
    /// Returns the measurements (ids numbered from `first_id`) with their targets.
    pub fn measure(
        &mut self,
        targets: &[Pose],
        first_id: usize,
    ) -> Result<Vec<(Measurement, Pose)>, SimError> {
        let mut out = Vec::with_capacity(targets.len());
        for (k, target) in targets.iter().enumerate() {
            let commanded = self.nominal.commanded_legs(target);
            let clearance = self.draw_clearance();
            let platform = self
                .reach(&commanded, &clearance, target)
                .ok_or(SimError::ForwardKinematics { pose: first_id + k })?;
            let o = self.options;
            let dp = Vector3::from_fn(|_, _| gaussian(&mut self.rng, o.position_noise_mm));
            let dw = Vector3::from_fn(|_, _| gaussian(&mut self.rng, o.angle_noise_rad));
            let rotation = nalgebra::Rotation3::new(dw).matrix() * platform.rotation();
            let measured = Pose::from_position_rotation(platform.position + dp, &rotation);
            out.push((
                Measurement::frame(PoseId::from(first_id + k), commanded, measured, 0),
                *target,
            ));
        }
        Ok(out)
    }
}

/// A complete simulated CMM experiment.
#[derive(Debug, Clone)]
pub struct Experiment {
    pub simulator: Simulator,
    /// Calibration poses with their targets (ids 1..=n).
    pub calibration: Vec<(Measurement, Pose)>,
    /// Validation poses with their targets (ids following the calibration ones).
    pub validation: Vec<(Measurement, Pose)>,
}

impl Experiment {
    pub fn calibration_measurements(&self) -> Vec<Measurement> {
        self.calibration.iter().map(|(m, _)| m.clone()).collect()
    }

    pub fn validation_measurements(&self) -> Vec<Measurement> {
        self.validation.iter().map(|(m, _)| m.clone()).collect()
    }
}

/// Simulates `poses` calibration and `validation` validation measurements from `seed`.
pub fn simulate_experiment(
    nominal: &Robot,
    options: SimOptions,
    seed: u64,
    poses: usize,
    validation: usize,
) -> Result<Experiment, SimError> {
    let mut simulator = Simulator::new(nominal, options, seed)?;
    let targets = simulator.sample_targets(poses)?;
    let calibration = simulator.measure(&targets, 1)?;
    let vtargets = simulator.sample_targets(validation)?;
    let validation = simulator.measure(&vtargets, poses + 1)?;
    Ok(Experiment {
        simulator,
        calibration,
        validation,
    })
}
