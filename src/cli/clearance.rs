//! `hexcal clearance`: how the legs' clearance reaches the platform at one pose (J⁻¹
//! bounds, the 64 corners, leg angles), optionally with Monte Carlo samples. The pose must
//! keep the legs in their stroke: outside it the linearisation describes no real robot.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use hexcal::analysis::clearance::{
    ClearanceModel, PAPER_BACKLASH_MM, PAPER_JOINT_CLEARANCE_MM, clearance_at, monte_carlo,
};
use hexcal::io::analysis::{ClearanceJson, write_json};
use hexcal::present::analyses;

use super::common::{fixed_table, print_stdout, read_robot};
use super::values::{parse_pose, parse_range, range_text};

#[derive(Args, Debug)]
pub struct ClearanceArgs {
    /// Robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// The pose, x,y,z,alpha,beta,gamma (mm, rad); the robot's home by default.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "x,y,z,alpha,beta,gamma"
    )]
    pub pose: Option<String>,
    /// Ball-screw backlash ΔB per leg (mm).
    #[arg(
        long,
        default_value_t = PAPER_BACKLASH_MM,
        value_name = "MM",
        allow_hyphen_values = true
    )]
    pub backlash: f64,
    /// Clearance ΔU of one joint (mm): MIN:MAX uses the upper end, one number is exact.
    #[arg(
        long,
        default_value = range_text(PAPER_JOINT_CLEARANCE_MM),
        value_name = "MIN:MAX",
        allow_hyphen_values = true
    )]
    pub joint_clearance: String,
    /// Also draw N Monte Carlo samples (uniform within each leg's band).
    #[arg(long, value_name = "N")]
    pub monte_carlo: Option<usize>,
    /// Write the results as JSON.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
}

/// The most Monte Carlo samples (each 48 bytes).
const MAX_SAMPLES: usize = 50_000_000;

pub fn run(a: ClearanceArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let robot = doc.robot;
    let pose = match &a.pose {
        Some(s) => parse_pose("--pose", s)?,
        None => robot.home,
    };
    // The band's upper end: the worst joint (docs/FORMATS.md).
    let (_, hi) = parse_range("--joint-clearance", &a.joint_clearance)?;
    if !(a.backlash.is_finite() && a.backlash >= 0.0) {
        bail!(
            "--backlash: expected a non-negative number of mm, found {}",
            a.backlash
        );
    }
    let model = ClearanceModel::uniform(a.backlash, hi);
    let legs = robot.inverse_kinematics(&pose);
    let outside = robot.legs_outside_stroke(&legs);
    if !outside.is_empty() {
        bail!(
            "--pose: legs {} would leave the stroke {}–{} mm at this pose",
            outside
                .iter()
                .map(|i| (i + 1).to_string())
                .collect::<Vec<_>>()
                .join(", "),
            robot.leg_min,
            robot.leg_max
        );
    }
    let at =
        clearance_at(&robot, &pose, &model).with_context(|| format!("{}", a.robot.display()))?;
    if let Some(n) = a.monte_carlo
        && !(1..=MAX_SAMPLES).contains(&n)
    {
        bail!("--monte-carlo: expected 1 to {MAX_SAMPLES} samples, found {n}");
    }
    let mc = a.monte_carlo.map(|n| monte_carlo(&at, n, 1));
    let mut out = String::new();
    let _ = writeln!(out, "clearance of '{}' at {}", robot.name, pose.describe(3));
    fixed_table(
        &mut out,
        &analyses::clearance_legs(&at),
        &[6, 16, 14, 16],
        false,
    );
    let _ = writeln!(out, "{}", at.axes_text());
    let _ = writeln!(out, "{}", at.corners_text());
    if let Some(mc) = &mc {
        let _ = writeln!(out, "Monte Carlo, {}", mc.text());
    }
    print_stdout(&out);
    if let Some(path) = &a.json {
        write_json(path, &ClearanceJson::new(&at, mc.as_ref()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
