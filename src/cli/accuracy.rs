//! `hexcal accuracy`: ISO 9283 pose accuracy after deployment, from a measurement CSV of
//! poses commanded as targets (docs/FORMATS.md, "Accuracy after deployment"): per target AP
//! and its parts, RP where a target was cycled, mean and worst.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use hexcal::analysis::AnalysisError;
use hexcal::analysis::accuracy::accuracy;
use hexcal::io::accuracy::read_commanded_poses;
use hexcal::io::analysis::{AccuracyJson, write_json};
use hexcal::present::analyses;

use super::common::{fixed_table, print_stdout};

#[derive(Args, Debug)]
pub struct AccuracyArgs {
    /// Measurement CSV of poses commanded as targets: pose, cmd_x … cmd_gamma and the measured
    /// x, y, z (with r11..r33, alpha, beta, gamma or qw, qx, qy, qz for a frame), as `hexcal
    /// measure` writes.
    #[arg(long, value_name = "M.csv")]
    pub measurements: PathBuf,
    /// Write the results as JSON.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
}

pub fn run(a: AccuracyArgs) -> Result<()> {
    let file = read_commanded_poses(&a.measurements)?;
    for w in &file.warnings {
        eprintln!("warning: {w}");
    }
    let rows = file.rows;
    let result = accuracy(&rows).map_err(|e| {
        // Point at the target's first row.
        let line = match &e {
            AnalysisError::TooFewCycles { pose, .. } | AnalysisError::Overflow { pose } => rows
                .iter()
                .find(|r| r.id.to_string() == *pose)
                .map(|r| format!(":{}", r.line)),
            _ => None,
        };
        anyhow::anyhow!(
            "{}{}: {e}",
            a.measurements.display(),
            line.unwrap_or_default()
        )
    })?;
    eprintln!(
        "read {} rows of {} targets from {}",
        result.rows,
        result.poses.len(),
        a.measurements.display()
    );
    // A point's angles are blank (docs/FORMATS.md), their columns kept, so that a script
    // finds RP in the same column for points and frames.
    let mut out = String::new();
    fixed_table(
        &mut out,
        &analyses::accuracy(&result).only(&analyses::ACCURACY_FIGURES),
        &[8, 5, 11],
        true,
    );
    let _ = writeln!(out, "{}", analyses::accuracy_summary(&result));
    print_stdout(&out);
    if let Some(path) = &a.json {
        write_json(path, &AccuracyJson::new(&result))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
