//! What a plan is asked for and what it gives, for every set-up: the candidate box and the
//! candidates drawn from it, the options, a design's predicted quality, the plan, and the
//! groups the parameters beyond the 42 are shown in.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::setup::PlanSetup;
use crate::analysis::AnalysisError;
use crate::calib::PARAMETERS;
use crate::calib::identify::NoiseModel;
use crate::calib::setup::Layout;
use crate::model::{LEGS, Pose, Robot};

/// The most candidates a plan draws (each holds a 6 × 42 block: 20 MB per 10,000).
pub const MAX_CANDIDATES: usize = 1_000_000;

/// The box around home that candidates are drawn from, and the limits they must meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CandidateBox {
    pub xy_mm: f64,
    pub z_mm: f64,
    pub tilt_rad: f64,
    pub yaw_rad: f64,
    /// Commanded legs stay this far inside the stroke (mm).
    pub margin_mm: f64,
    /// Poses whose Jacobian condition number exceeds this are not candidates.
    pub max_condition: f64,
}

impl Default for CandidateBox {
    /// The box forward kinematics was swept over (docs/SETUPS.md): ±40 mm, ±26° tilt, ±46° yaw,
    /// cut to the stroke.
    fn default() -> Self {
        Self {
            xy_mm: 40.0,
            z_mm: 40.0,
            tilt_rad: 26f64.to_radians(),
            yaw_rad: 46f64.to_radians(),
            margin_mm: 0.5,
            max_condition: 100.0,
        }
    }
}

/// Settings of [`super::plan`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    pub poses: usize,
    pub candidates: usize,
    pub seed: u64,
    pub region: CandidateBox,
    /// The legs' and the instrument's noise ([`super::instrument_noise`] for an instrument's).
    pub noise: NoiseModel,
    /// The instrument, sessions, model parts and tool (the paper's by default).
    pub setup: PlanSetup,
    /// Most exchange sweeps over the design.
    pub max_sweeps: usize,
    /// Poses the predicted post-calibration error is evaluated on.
    pub check_poses: usize,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            poses: 13,
            candidates: 10_000,
            seed: 1,
            region: CandidateBox::default(),
            noise: NoiseModel::default(),
            setup: PlanSetup::default(),
            max_sweeps: 30,
            check_poses: 200,
        }
    }
}

/// How well a design determines the parameters, before any measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignQuality {
    /// `log det F` (natural log; larger is better).
    pub log_det: f64,
    /// Predicted standard deviation of each of the 42 joint parameters (mm), `sqrt(diag F⁻¹)`.
    pub std_dev: Vec<f64>,
    /// The same for the layout's parameters after the 42 (leg scales, quadratic terms,
    /// session frames, tool; [`Plan::layout`] names them), each in its own unit: empty for
    /// the paper's set-up.
    pub parts_std_dev: Vec<f64>,
    /// Singular values of the stacked whitened rows (in the solver's gauge-free
    /// coordinates beyond the paper's set-up).
    pub singular_values: Vec<f64>,
    /// Noise amplification index `σ_min² / σ_max` (larger is better).
    pub noise_amplification: f64,
    /// Predicted position error the identified model leaves (1σ, from `F⁻¹`) at the check
    /// poses: largest and rms (mm). For an instrument in its own frame, the error of the
    /// target's position the model predicts in the session's frame, the frame identified
    /// with it (the platform's origin for a CMM without a tool).
    pub worst_position_mm: f64,
    pub rms_position_mm: f64,
}

/// A planned design, with the random design it is compared against.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub targets: Vec<Pose>,
    pub quality: DesignQuality,
    pub random_targets: Vec<Pose>,
    pub random_quality: DesignQuality,
    /// `log det F` after each sweep.
    pub history: Vec<f64>,
    pub exchanges: usize,
    pub candidates: usize,
    /// The session of each target (and of the random design's target at the same place):
    /// target k in session k mod N.
    pub sessions: Vec<String>,
    /// The parameters identification will fit, and how many of them the gauge takes.
    pub layout: Layout,
    pub gauge: usize,
    /// What the plan was made for, and the noise it assumed.
    pub setup: PlanSetup,
    pub noise: NoiseModel,
}

/// Up to `n` candidate poses from the box: inside the stroke by the margin, condition number
/// within the limit, and with an invertible identification block.
pub fn candidates(
    robot: &Robot,
    region: &CandidateBox,
    n: usize,
    seed: u64,
) -> Result<Vec<Pose>, AnalysisError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let home = robot.home.to_array();
    let half = [
        region.xy_mm,
        region.xy_mm,
        region.z_mm,
        region.tilt_rad,
        region.tilt_rad,
        region.yaw_rad,
    ];
    for (name, v) in [
        ("xy half-width", region.xy_mm),
        ("z half-height", region.z_mm),
        ("tilt", region.tilt_rad),
        ("yaw", region.yaw_rad),
        ("stroke margin", region.margin_mm),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(AnalysisError::Negative {
                what: name.into(),
                value: v,
            });
        }
    }
    let n = n.min(MAX_CANDIDATES);
    let mut out = Vec::with_capacity(n);
    let tries = 200 * n.max(1);
    for _ in 0..tries {
        if out.len() == n {
            break;
        }
        let p = Pose::from_array(std::array::from_fn(|k| {
            home[k]
                + if half[k] > 0.0 {
                    rng.random_range(-half[k]..half[k])
                } else {
                    0.0
                }
        }));
        // The stroke limits the joint-to-joint lengths (docs/FORMATS.md).
        let legs = robot.inverse_kinematics(&p);
        let inside = legs.iter().all(|l| {
            *l >= robot.leg_min + region.margin_mm && *l <= robot.leg_max - region.margin_mm
        });
        if inside && robot.condition_number(&p) <= region.max_condition {
            out.push(p);
        }
    }
    Ok(out)
}

/// The candidate count against its limit and the poses asked for.
pub(super) fn check_counts(options: &PlanOptions) -> Result<(), AnalysisError> {
    let n = options.poses;
    if options.candidates > MAX_CANDIDATES {
        return Err(AnalysisError::Plan(format!(
            "{} candidates asked for, at most {MAX_CANDIDATES} are drawn",
            options.candidates
        )));
    }
    if n > options.candidates {
        return Err(AnalysisError::Plan(format!(
            "{n} poses were asked for, but only {} candidates are drawn: lower the number of poses or raise the candidates",
            options.candidates
        )));
    }
    Ok(())
}

pub(super) fn too_few_candidates(n: usize, found: usize, options: &PlanOptions) -> AnalysisError {
    AnalysisError::Plan(format!(
        "{n} poses were asked for, but only {found} candidate poses inside the stroke (margin {} mm) and with condition number ≤ {} were found among {} draws: lower the number of poses or widen the box",
        options.region.margin_mm, options.region.max_condition, options.candidates
    ))
}

/// The commanded legs of each target on `robot` (for the robot's controller).
pub fn commanded_legs(robot: &Robot, targets: &[Pose]) -> Vec<[f64; LEGS]> {
    targets.iter().map(|t| robot.commanded_legs(t)).collect()
}

/// Parameters after the 42 shown together (a table row, a bar group), with the unit they are
/// shown in.
#[derive(Debug, Clone, PartialEq)]
pub struct PartGroup {
    pub name: &'static str,
    pub unit: &'static str,
    /// Shown units per unit of the parameter (1000 µm per mm).
    pub per_unit: f64,
    /// Indices into [`DesignQuality::parts_std_dev`].
    pub columns: Vec<usize>,
}

impl PartGroup {
    /// The largest σ of the group in its shown unit.
    pub fn max(&self, q: &DesignQuality) -> f64 {
        self.columns
            .iter()
            .filter_map(|&c| q.parts_std_dev.get(c))
            .fold(0.0f64, |m, v| m.max(*v))
            * self.per_unit
    }
}

/// The groups of `layout`'s parameters after the 42: leg scales (ppm), quadratic terms
/// (ppm/mm), the session frames' positions (µm) and rotations (µrad), the tool's likewise.
pub fn part_groups(layout: &Layout) -> Vec<PartGroup> {
    use crate::calib::setup::Param;
    let mut groups: Vec<PartGroup> = Vec::new();
    for (c, p) in layout.params().iter().skip(PARAMETERS).enumerate() {
        let (name, unit, per_unit) = match p {
            Param::Joint(_) => continue,
            Param::Scale(_) => ("leg scale", "ppm", 1e6),
            Param::Quadratic(_) => ("leg quadratic", "ppm/mm", 1e6),
            Param::Frame(_, k) if *k < 3 => ("session frames, position", "µm", 1e3),
            Param::Frame(..) => ("session frames, rotation", "µrad", 1e6),
            Param::Tool(k) if *k < 3 => ("tool, position", "µm", 1e3),
            Param::Tool(_) => ("tool, rotation", "µrad", 1e6),
        };
        match groups.iter_mut().find(|g| g.name == name) {
            Some(g) => g.columns.push(c),
            None => groups.push(PartGroup {
                name,
                unit,
                per_unit,
                columns: vec![c],
            }),
        }
    }
    groups
}
