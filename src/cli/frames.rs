//! `hexcal frames`: one platform frame per pose from probed CMM features, checked, and
//! written as a measurement CSV joined to the plan's commanded legs. A pose that fails the
//! checks stops the write unless `--keep-flagged`: a bad frame would pull the identification.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;

use hexcal::io;
use hexcal::measurement::PoseId;
use hexcal::model::Pose;
use hexcal::present::analyses::check_figure;

use super::common::print_stdout;

#[derive(Args, Debug)]
pub struct FramesArgs {
    /// Features files (features CSV, DMIS, CALYPSO table or QIF); base features may be in any
    /// of them.
    #[arg(long, required = true, num_args = 1..)]
    pub features: Vec<PathBuf>,
    /// Label map (TOML): role = "label pattern" with {pose} and *.
    #[arg(long, value_name = "MAP.toml")]
    pub labels: Option<PathBuf>,
    /// Plan CSV: pose and l1..l6 (or cmd_x..cmd_gamma), joined to the features by pose id.
    #[arg(long)]
    pub plan: PathBuf,
    /// Measurement CSV to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Write the frames even if some poses fail the checks (they are listed either way).
    #[arg(long)]
    pub keep_flagged: bool,
}

pub fn run(a: FramesArgs) -> Result<()> {
    use hexcal::cmm::assemble::{LabelMap, assemble};
    use hexcal::cmm::{CheckLimits, check_poses};
    // Writing the output over an input would lose it.
    let same = |p: &Path| match (p.canonicalize(), a.out.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    };
    if let Some(p) = a
        .features
        .iter()
        .chain(a.labels.iter())
        .chain(std::iter::once(&a.plan))
        .find(|p| same(p))
    {
        bail!(
            "{}: --out is one of the inputs; choose another file for the measurement CSV",
            p.display()
        );
    }
    let map = match &a.labels {
        Some(p) => io::features::read_label_map(p)?,
        None => LabelMap::default(),
    };
    let mut all = Vec::new();
    for path in &a.features {
        let f = io::features::read_features(path)?;
        eprintln!(
            "read {} features from {} ({:?})",
            f.features.len(),
            path.display(),
            f.format
        );
        all.extend(f.features);
    }
    let plan = io::read_plan(&a.plan)?;
    let ids: Vec<PoseId> = plan.iter().map(|(id, _)| id.clone()).collect();
    let measured = assemble(&all, &map, &ids).with_context(|| {
        format!(
            "{} with plan {}{}: building frames from the features",
            a.features
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            a.plan.display(),
            a.labels
                .as_ref()
                .map_or_else(String::new, |m| format!(" and label map {}", m.display()))
        )
    })?;
    let checks = check_poses(&measured, &CheckLimits::default());
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<8}{:>16}{:>16}{:>16}{:>16}{:>14}  checks",
        "pose",
        "flatness (µm)",
        "centre off (µm)",
        "marker off (µm)",
        "marker Δ (µm)",
        "base drift"
    );
    let mut flagged = Vec::new();
    for c in &checks {
        let _ = writeln!(
            out,
            "{:<8}{:>16}{:>16}{:>16}{:>16}{:>14}  {}",
            c.pose.to_string(),
            check_figure(c.platform_flatness_max_mm).text(),
            check_figure(c.platform_center_offset_mm).text(),
            check_figure(c.platform_marker_offset_mm).text(),
            check_figure(c.marker_distance_deviation_mm).text(),
            c.base_drift_mm
                .map_or_else(|| "–".into(), |d| check_figure(d).with_unit()),
            if c.flags.is_empty() {
                "ok".to_string()
            } else {
                c.flags.join("; ")
            }
        );
        if !c.flags.is_empty() {
            flagged.push(c.pose.to_string());
        }
    }
    print_stdout(&out);
    if !flagged.is_empty() && !a.keep_flagged {
        let (noun, verb) = if flagged.len() == 1 {
            ("pose", "fails")
        } else {
            ("poses", "fail")
        };
        bail!(
            "{}: {noun} {} {verb} the checks (listed above); nothing written (--keep-flagged writes them anyway)",
            a.features
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            flagged.join(", ")
        );
    }
    let rows: Vec<(PoseId, io::Commanded, Pose)> = plan
        .iter()
        .zip(&measured)
        .map(|((id, c), (_, m))| (id.clone(), *c, m.pose))
        .collect();
    let comment = format!(
        "Frames built by hexcal {} from {}",
        env!("CARGO_PKG_VERSION"),
        a.features
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    io::write_measured_plan(&a.out, &rows, &comment)?;
    eprintln!("wrote {} poses to {}", rows.len(), a.out.display());
    Ok(())
}
