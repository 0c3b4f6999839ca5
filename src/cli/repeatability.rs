//! `hexcal repeatability`: ISO 9283 positional repeatability of repeated positions, per
//! commanded pose, optionally against the legs' clearance band (the shrink ratio).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use hexcal::analysis::repeatability::repeatability_by_pose;
use hexcal::io::analysis::{RepeatabilityJson, write_json};
use hexcal::io::{self};
use hexcal::measurement::PoseId;
use hexcal::present::analyses;

use super::common::{fixed_table, print_stdout};
use super::values::parse_range;

#[derive(Args, Debug)]
pub struct RepeatabilityArgs {
    /// Points CSV: cycle,x,y,z (mm), optional pose for several commanded poses.
    #[arg(long)]
    pub points: PathBuf,
    /// Write the results as JSON.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// Leg clearance band (mm) to compare RP with (the shrink ratio), MIN:MAX or one number.
    #[arg(long, value_name = "MIN:MAX")]
    pub leg_clearance: Option<String>,
}

pub fn run(a: RepeatabilityArgs) -> Result<()> {
    let rows = io::read_points(&a.points)?;
    let grouped: Vec<(Option<PoseId>, nalgebra::Vector3<f64>)> =
        rows.iter().map(|r| (r.pose.clone(), r.point)).collect();
    let results = repeatability_by_pose(&grouped).map_err(|e| {
        // Point at the pose's first row.
        let line = match &e {
            hexcal::analysis::AnalysisError::TooFewCycles { pose, .. }
            | hexcal::analysis::AnalysisError::Overflow { pose } => rows
                .iter()
                .find(|r| {
                    r.pose
                        .as_ref()
                        .map_or_else(|| "–".into(), |p| p.to_string())
                        == *pose
                })
                .map(|r| format!(":{}", r.line)),
            _ => None,
        };
        anyhow::anyhow!("{}{}: {e}", a.points.display(), line.unwrap_or_default())
    })?;
    let clearance = a
        .leg_clearance
        .as_deref()
        .map(|s| parse_range("--leg-clearance", s))
        .transpose()?;
    eprintln!(
        "read {} points of {} poses from {}",
        rows.len(),
        results.len(),
        a.points.display()
    );
    let mut out = String::new();
    let table = analyses::repeatability(&results);
    let shown = table.only(&["n", "RP", "3σ x", "3σ y", "3σ z", "l̄", "S_l"]);
    fixed_table(&mut out, &shown, &[8, 7, 12], true);
    if let Some((lo, hi)) = clearance {
        let worst = results.iter().map(|r| r.rp_mm).fold(0.0, f64::max);
        let mid = 0.5 * (lo + hi);
        if mid > 0.0 {
            let _ = writeln!(
                out,
                "worst RP {:.3} µm against the legs' clearance {:.1}–{:.1} µm: ratio {:.2}",
                worst * 1e3,
                lo * 1e3,
                hi * 1e3,
                worst / mid
            );
        }
    }
    print_stdout(&out);
    if let Some(path) = &a.json {
        write_json(path, &RepeatabilityJson::new(&results))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
