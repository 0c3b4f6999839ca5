//! `hexcal table`: a correction table of commanded legs over a grid of poses, for
//! controllers that cannot run the calibrated model themselves: each row's legs under the
//! calibrated model and their change from the nominal one.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use hexcal::analysis::table::{Grid, GridAxis, pose_table};
use hexcal::io::{self};
use hexcal::model::Robot;

use super::common::read_robot;

#[derive(Args, Debug)]
pub struct TableArgs {
    /// Nominal robot file: what the controller would command without the table.
    #[arg(long)]
    pub nominal: PathBuf,
    /// Calibrated robot file (from identify --out-robot).
    #[arg(long)]
    pub calibrated: PathBuf,
    /// Grid along x, MIN:MAX:STEP (mm); default home ±15 mm in 5 mm steps.
    #[arg(long, allow_hyphen_values = true)]
    pub x: Option<String>,
    /// Grid along y, MIN:MAX:STEP (mm); default home ±15 mm in 5 mm steps.
    #[arg(long, allow_hyphen_values = true)]
    pub y: Option<String>,
    /// Grid along z, MIN:MAX:STEP (mm); default home ±15 mm in 5 mm steps.
    #[arg(long, allow_hyphen_values = true)]
    pub z: Option<String>,
    /// Grid along α, MIN:MAX:STEP (rad); default the home orientation's.
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<String>,
    /// Grid along β, MIN:MAX:STEP (rad); default the home orientation's.
    #[arg(long, allow_hyphen_values = true)]
    pub beta: Option<String>,
    /// Grid along γ, MIN:MAX:STEP (rad); default the home orientation's.
    #[arg(long, allow_hyphen_values = true)]
    pub gamma: Option<String>,
    /// The table CSV to write.
    #[arg(long)]
    pub out: PathBuf,
    /// For a controller that takes poses (running --nominal's kinematics): each target's pose
    /// to command (cmd_x … cmd_gamma) instead of legs.
    #[arg(long)]
    pub poses: bool,
}

fn parse_axis(flag: &str, s: Option<&str>, default: GridAxis) -> Result<GridAxis> {
    let Some(s) = s else { return Ok(default) };
    let parts: Vec<&str> = s.split(':').map(str::trim).collect();
    let num = |t: &str| -> Result<f64> {
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => {
                bail!("--{flag}: '{t}' is not a finite number; expected MIN:MAX:STEP or one value")
            }
        }
    };
    match parts.as_slice() {
        [v] => Ok(GridAxis::fixed(num(v)?)),
        [a, b, c] => {
            let (min, max, step) = (num(a)?, num(b)?, num(c)?);
            if max < min {
                bail!("--{flag}: MIN must not exceed MAX, found '{s}'");
            }
            if step <= 0.0 && max > min {
                bail!("--{flag}: the STEP must be positive, found '{s}'");
            }
            if max > min && (max - min) / step > 10_000.0 {
                bail!("--{flag}: more than 10,000 steps in '{s}'");
            }
            Ok(GridAxis { min, max, step })
        }
        _ => bail!("--{flag}: expected MIN:MAX:STEP or one value, found '{s}'"),
    }
}

pub fn run(a: TableArgs) -> Result<()> {
    use hexcal::analysis::table::correction_table;
    let nominal = read_robot(&a.nominal)?.robot;
    let calibrated = read_robot(&a.calibrated)?.robot;
    let h = nominal.home.to_array();
    let around = |c: f64| GridAxis {
        min: c - 15.0,
        max: c + 15.0,
        step: 5.0,
    };
    let grid = [
        parse_axis("x", a.x.as_deref(), around(h[0]))?,
        parse_axis("y", a.y.as_deref(), around(h[1]))?,
        parse_axis("z", a.z.as_deref(), around(h[2]))?,
        parse_axis("alpha", a.alpha.as_deref(), GridAxis::fixed(h[3]))?,
        parse_axis("beta", a.beta.as_deref(), GridAxis::fixed(h[4]))?,
        parse_axis("gamma", a.gamma.as_deref(), GridAxis::fixed(h[5]))?,
    ];
    let count: usize = grid.iter().map(|g| g.values().len()).product();
    if count > 5_000_000 {
        bail!("the grid has {count} poses; at most 5,000,000");
    }
    if a.poses {
        return write_pose_table(&a, &nominal, &calibrated, &grid);
    }
    let (rows, skipped) = correction_table(&nominal, &calibrated, &grid);
    if rows.is_empty() {
        bail!(
            "{}: no grid pose is inside the stroke {}–{} mm; choose the grid around home",
            a.calibrated.display(),
            calibrated.leg_min,
            calibrated.leg_max
        );
    }
    let comment = format!(
        "Correction table by hexcal {}: commanded legs of {} (l1..l6) and their change from {} (dl1..dl6), mm and rad",
        env!("CARGO_PKG_VERSION"),
        a.calibrated.display(),
        a.nominal.display()
    );
    io::write_correction_table(&a.out, &rows, &comment)?;
    eprintln!(
        "{}",
        wrote(rows.len(), &a.out, skipped, "outside the stroke")
    );
    Ok(())
}

fn wrote(rows: usize, out: &std::path::Path, skipped: usize, why: &str) -> String {
    format!(
        "wrote {rows} grid poses to {}{}",
        out.display(),
        if skipped > 0 {
            format!(" ({skipped} {why} left out)")
        } else {
            String::new()
        }
    )
}

fn write_pose_table(a: &TableArgs, nominal: &Robot, calibrated: &Robot, grid: &Grid) -> Result<()> {
    let (rows, skipped) = pose_table(nominal, calibrated, grid);
    if rows.is_empty() {
        bail!(
            "{}: no grid pose is inside the stroke and reachable by {}'s forward kinematics; choose the grid around home",
            a.calibrated.display(),
            a.nominal.display()
        );
    }
    let comment = format!(
        "Pose table by hexcal {}: for each target (x..gamma) the pose to command (cmd_x..cmd_gamma) to a controller running {} so that {} arrives there, mm and rad",
        env!("CARGO_PKG_VERSION"),
        a.nominal.display(),
        a.calibrated.display()
    );
    io::write_pose_table(&a.out, &rows, &comment)?;
    eprintln!(
        "{}",
        wrote(
            rows.len(),
            &a.out,
            skipped,
            "outside the stroke or unreachable"
        )
    );
    Ok(())
}
