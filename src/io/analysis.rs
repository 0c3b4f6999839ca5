//! The JSON documents of the analysis commands (docs/FORMATS.md, "Analysis commands"): the keys
//! of the contract first, extensions after them that other tools may ignore.

use std::path::Path;

use serde::Serialize;

use super::atomic::write_atomic;
use super::error::FileError;
use crate::analysis::accuracy::Accuracy;
use crate::analysis::clearance::{ClearanceAtPose, MonteCarlo};
use crate::analysis::plan::{DesignQuality, Plan};
use crate::analysis::repeatability::Repeatability;
use crate::calib::setup::Unit;

fn unit_name(u: Unit) -> &'static str {
    match u {
        Unit::Mm => "mm",
        Unit::Rad => "rad",
        Unit::Ratio => "1",
        Unit::PerMm => "1/mm",
    }
}

/// Writes any of these documents atomically, pretty-printed.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<(), FileError> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| FileError::new(path, format!("cannot encode the JSON: {e}")))?;
    write_atomic(path, (text + "\n").as_bytes())
}

#[derive(Debug, Serialize)]
pub struct RepeatabilityPoseJson {
    pub pose: Option<String>,
    pub n: usize,
    pub rp_mm: f64,
    pub x_mm: f64,
    pub y_mm: f64,
    pub z_mm: f64,
    pub barycentre: [f64; 3],
    /// Extensions: l̄, S_l and the largest distance from the barycentre.
    pub mean_distance_mm: f64,
    pub std_distance_mm: f64,
    pub max_distance_mm: f64,
}

#[derive(Debug, Serialize)]
pub struct RepeatabilityJson {
    pub poses: Vec<RepeatabilityPoseJson>,
    pub worst_rp_mm: f64,
}

impl RepeatabilityJson {
    pub fn new(results: &[Repeatability]) -> Self {
        let poses: Vec<RepeatabilityPoseJson> = results
            .iter()
            .map(|r| RepeatabilityPoseJson {
                pose: r.pose.as_ref().map(|p| p.to_string()),
                n: r.n,
                rp_mm: r.rp_mm,
                x_mm: r.axis_mm[0],
                y_mm: r.axis_mm[1],
                z_mm: r.axis_mm[2],
                barycentre: [r.barycentre.x, r.barycentre.y, r.barycentre.z],
                mean_distance_mm: r.mean_distance_mm,
                std_distance_mm: r.std_distance_mm,
                max_distance_mm: r.max_distance_mm,
            })
            .collect();
        let worst_rp_mm = poses.iter().map(|p| p.rp_mm).fold(0.0, f64::max);
        Self { poses, worst_rp_mm }
    }
}

#[derive(Debug, Serialize)]
pub struct MonteCarloJson {
    pub samples: usize,
    pub max_axis_mm: [f64; 3],
    pub max_position_mm: f64,
    pub std_axis_mm: [f64; 3],
}

#[derive(Debug, Serialize)]
pub struct ClearanceJson {
    pub pose: [f64; 6],
    pub leg_clearance_mm: [f64; 6],
    pub worst_case_axis_mm: [f64; 3],
    pub worst_case_angle_rad: [f64; 3],
    pub worst_case_position_mm: f64,
    pub leg_angles_rad: [f64; 6],
    pub vertical_mm: [f64; 6],
    /// Extensions: the corner of the worst position (signs of δl) and a Monte Carlo draw.
    pub worst_corner: [i8; 6],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub monte_carlo: Option<MonteCarloJson>,
}

impl ClearanceJson {
    pub fn new(at: &ClearanceAtPose, mc: Option<&MonteCarlo>) -> Self {
        Self {
            pose: at.pose.to_array(),
            leg_clearance_mm: at.leg_clearance_mm,
            worst_case_axis_mm: at.worst_case_axis_mm,
            worst_case_angle_rad: at.worst_case_angle_rad,
            worst_case_position_mm: at.worst_case_position_mm,
            leg_angles_rad: at.leg_angles_rad,
            vertical_mm: at.vertical_mm,
            worst_corner: at.worst_corner,
            monte_carlo: mc.map(|m| MonteCarloJson {
                samples: m.samples.len(),
                max_axis_mm: m.max_axis_mm,
                max_position_mm: m.max_position_mm,
                std_axis_mm: m.std_axis_mm,
            }),
        }
    }
}

#[derive(Debug, Serialize)]
pub struct DesignJson {
    pub log_det: f64,
    pub noise_amplification: f64,
    pub predicted_worst_position_mm: f64,
    pub predicted_rms_position_mm: f64,
    pub max_std_dev_mm: f64,
    pub std_dev_mm: Vec<f64>,
    /// The σ of the parameters after the 42 (named by the plan's `setup.part_names`), each
    /// in its unit (`setup.part_units`); absent for the paper's set-up.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub parts_std_dev: Vec<f64>,
}

impl From<&DesignQuality> for DesignJson {
    fn from(q: &DesignQuality) -> Self {
        Self {
            log_det: q.log_det,
            noise_amplification: q.noise_amplification,
            predicted_worst_position_mm: q.worst_position_mm,
            predicted_rms_position_mm: q.rms_position_mm,
            max_std_dev_mm: q.std_dev.iter().copied().fold(0.0, f64::max),
            std_dev_mm: q.std_dev.clone(),
            parts_std_dev: q.parts_std_dev.clone(),
        }
    }
}

#[derive(Debug, Serialize)]
pub struct PlanJson {
    pub poses: usize,
    pub candidates: usize,
    pub exchanges: usize,
    pub planned: DesignJson,
    pub random: DesignJson,
    pub targets: Vec<[f64; 6]>,
    /// What the plan was made for, when it is not the paper's set-up.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub setup: Option<PlanSetupJson>,
    /// Each target's session, when there are several.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sessions: Option<Vec<String>>,
}

/// A plan's instrument, sessions, model and tool.
#[derive(Debug, Serialize)]
pub struct PlanSetupJson {
    pub instrument: &'static str,
    pub sessions: usize,
    pub model: Vec<&'static str>,
    /// The target on the platform (mm, and rad for a frame); null at the platform's origin.
    pub tool: Option<Vec<f64>>,
    pub noise_mm: f64,
    /// Parameters in the model, and how many of them the gauge takes.
    pub parameters: usize,
    pub gauge: usize,
    /// Names and units of the parameters after the 42 (`parts_std_dev`).
    pub part_names: Vec<String>,
    pub part_units: Vec<&'static str>,
}

impl PlanJson {
    pub fn new(p: &Plan) -> Self {
        Self {
            poses: p.targets.len(),
            candidates: p.candidates,
            exchanges: p.exchanges,
            planned: (&p.quality).into(),
            random: (&p.random_quality).into(),
            targets: p.targets.iter().map(|t| t.to_array()).collect(),
            setup: (!p.setup.is_paper()).then(|| {
                let after = crate::calib::PARAMETERS..p.layout.len();
                PlanSetupJson {
                    instrument: p.setup.instrument.name(),
                    sessions: p.setup.sessions,
                    model: p.setup.parts.names(),
                    tool: p.setup.tool.map(|t| t.to_vec()),
                    noise_mm: p.noise.position_noise_mm,
                    parameters: p.layout.len(),
                    gauge: p.gauge,
                    part_names: after.clone().map(|k| p.layout.name(k)).collect(),
                    part_units: after.map(|k| unit_name(p.layout.unit(k))).collect(),
                }
            }),
            sessions: (p.setup.sessions > 1).then(|| p.sessions.clone()),
        }
    }
}

/// One target of `hexcal accuracy --json` (docs/FORMATS.md, "Accuracy after deployment"):
/// the contract's keys, the angles null for a point measurement and `rp_mm` null below
/// three cycles, then the extensions.
#[derive(Debug, Serialize)]
pub struct AccuracyPoseJson {
    pub pose: String,
    pub n: usize,
    pub ap_mm: f64,
    pub apx_mm: f64,
    pub apy_mm: f64,
    pub apz_mm: f64,
    pub apa_rad: Option<f64>,
    pub apb_rad: Option<f64>,
    pub apc_rad: Option<f64>,
    pub rp_mm: Option<f64>,
    /// Extensions: the commanded pose (x, y, z, α, β, γ) and the barycentre of the measured
    /// positions.
    pub commanded: [f64; 6],
    pub barycentre: [f64; 3],
}

/// `hexcal accuracy --json`: every target in the order of its first row, mean and worst AP.
#[derive(Debug, Serialize)]
pub struct AccuracyJson {
    pub poses: Vec<AccuracyPoseJson>,
    pub mean_ap_mm: f64,
    pub worst_ap_mm: f64,
}

impl AccuracyJson {
    pub fn new(a: &Accuracy) -> Self {
        let poses = a
            .poses
            .iter()
            .map(|p| {
                let angle = |k: usize| p.ap_angle_rad.map(|v| v[k]);
                AccuracyPoseJson {
                    pose: p.pose.to_string(),
                    n: p.n,
                    ap_mm: p.ap_mm,
                    apx_mm: p.ap_axis_mm[0],
                    apy_mm: p.ap_axis_mm[1],
                    apz_mm: p.ap_axis_mm[2],
                    apa_rad: angle(0),
                    apb_rad: angle(1),
                    apc_rad: angle(2),
                    rp_mm: p.rp_mm,
                    commanded: p.commanded.to_array(),
                    barycentre: [p.barycentre.x, p.barycentre.y, p.barycentre.z],
                }
            })
            .collect();
        Self {
            poses,
            mean_ap_mm: a.mean_ap_mm,
            worst_ap_mm: a.worst_ap_mm,
        }
    }
}
