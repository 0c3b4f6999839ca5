//! `hexcal identify`: the 42 parameters from measured poses (and, with `--model`, the parts
//! real set-ups add), through the calibration run every front end shares
//! (`calib::CalibrationRun`), so the figures printed here are the ones the window and the
//! report show. The summary on stdout is part of the contract (FORMATS.md); the validation
//! warning goes to stderr for that reason, and what only the new options produce is printed
//! only when they are used.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use hexcal::calib::setup::Unit;
use hexcal::calib::{self, CalibrationRun};
use hexcal::io::report::IdentifyJson;
use hexcal::io::{self};
use hexcal::model::Robot;

use super::common::{calibrate, print_stdout, read_measurements, read_robot};
use super::options::IdentificationArgs;

#[derive(Args, Debug)]
pub struct IdentifyArgs {
    /// Nominal robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Measurement CSV: commanded legs and measured platform frames.
    #[arg(long)]
    pub measurements: PathBuf,
    /// Validation measurement CSV, evaluated before and after but not used to identify.
    #[arg(long)]
    pub validate: Option<PathBuf>,
    #[command(flatten)]
    pub identification: IdentificationArgs,
    /// Write the identification results as JSON.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// Write the identified (calibrated) robot file.
    #[arg(long, value_name = "CAL.toml")]
    pub out_robot: Option<PathBuf>,
}

pub fn run(a: IdentifyArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let nominal = &doc.robot;
    let data = read_measurements(&a.measurements, nominal)?;
    let validation = match &a.validate {
        Some(p) => Some((p.display().to_string(), read_measurements(p, nominal)?)),
        None => None,
    };
    let options = a
        .identification
        .options(nominal, data.len(), &a.measurements)?;

    eprintln!(
        "identification started: {} poses, method {}, {} weighting",
        data.len(),
        options.method.name(),
        options.weighting.name()
    );
    let run = calibrate(
        nominal,
        &a.robot,
        &a.measurements,
        &data,
        validation.as_ref(),
        &options,
        a.identification.chooses_model()?,
    )?;
    eprintln!(
        "identification finished in {} iterations ({:.1} ms)",
        run.identification.iterations, run.elapsed_ms
    );

    print_stdout(&identification_summary(nominal, &run));
    if let Some(w) = run.validation_warning() {
        eprintln!("warning: {w}");
    }

    if let Some(path) = &a.json {
        IdentifyJson::from_run(&run).write(path)?;
        eprintln!("wrote results to {}", path.display());
    }
    if let Some(path) = &a.out_robot {
        io::write_robot(path, run.robot(), &doc.extra, &run.robot_file_comment())?;
        eprintln!("wrote calibrated robot to {}", path.display());
    }
    Ok(())
}

/// The stdout summary (FORMATS.md): the run, the error table, per-pose errors, the
/// singular values and the parameters.
fn identification_summary(nominal: &Robot, run: &CalibrationRun) -> String {
    let id = &run.identification;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Identification: {} poses, method {}, {} weighting, {} in {} iterations",
        id.poses,
        id.method.name(),
        id.weighting.name(),
        if id.converged {
            "converged"
        } else {
            "NOT converged"
        },
        id.iterations
    );
    let costs: Vec<String> = id.cost_history.iter().map(|c| format!("{c:.4e}")).collect();
    let _ = writeln!(out, "cost per iteration: {}", costs.join(" → "));
    let _ = writeln!(out);
    table_header(
        &mut out,
        (22, 16),
        ["", "max position", "rms position", "max angle", "rms angle"],
    );
    for (name, s) in run.summary_rows() {
        let _ = writeln!(
            out,
            "{:<22}{:>16.2}{:>16.2}{}{}",
            name,
            s.max_position_mm * 1e3,
            s.rms_position_mm * 1e3,
            mrad_cell(s.max_angle_rad, 16),
            mrad_cell(s.rms_angle_rad, 16)
        );
    }
    let _ = writeln!(out);
    table_header(
        &mut out,
        (10, 18),
        [
            "pose",
            "position before",
            "position after",
            "angle before",
            "angle after",
        ],
    );
    let set = &run.calibration;
    for (b, a) in set.before.iter().zip(&set.after) {
        let _ = writeln!(
            out,
            "{:<10}{:>18.2}{:>18.2}{}{}",
            b.id.to_string(),
            b.position_mm * 1e3,
            a.position_mm * 1e3,
            mrad_cell(b.angle_rad, 18),
            mrad_cell(a.angle_rad, 18)
        );
    }
    let _ = writeln!(out);
    let sv = &id.singular_values;
    let _ = writeln!(
        out,
        "rank {}/{}, condition number {:.4e}, singular values {:.4e} … {:.4e}, variance factor {:.3}",
        id.rank,
        sv.len(),
        id.condition_number,
        sv.first().copied().unwrap_or(0.0),
        sv.last().copied().unwrap_or(0.0),
        id.variance_factor
    );
    for c in &id.undetermined {
        let _ = writeln!(
            out,
            "warning: the data cannot determine {} (predicted σ {}); it is left at its nominal value",
            c.describe(),
            if c.std_mm.is_finite() {
                format!("{:.3e} mm", c.std_mm)
            } else {
                "infinite".into()
            }
        );
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{:<8}{:>14}{:>14}{:>14}{:>12}",
        "param", "nominal (mm)", "identified", "change (µm)", "σ (µm)"
    );
    let old = calib::params::to_vector(nominal);
    let new = calib::params::to_vector(&id.robot);
    for k in 0..calib::PARAMETERS {
        let _ = writeln!(
            out,
            "{:<8}{:>14.4}{:>14.4}{:>14.2}{:>12.2}",
            calib::params::parameter_name(k),
            old[k],
            new[k],
            (new[k] - old[k]) * 1e3,
            id.std_dev[k] * 1e3
        );
    }
    extended_summary(&mut out, nominal, run);
    out
}

/// What only `--model`, `--robust` and `--cross-validate` add, and the outliers: nothing
/// for the paper's model on data it explains, so that old runs print what they did.
fn extended_summary(out: &mut String, nominal: &Robot, run: &CalibrationRun) {
    let id = &run.identification;
    let layout = &id.layout;
    if let Some(choice) = &run.model_choice {
        model_choice(out, choice);
    }
    if !layout.parts.is_joints_only() || run.options.robust {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "model: {}{}",
            layout.parts.names().join(", "),
            if run.options.robust {
                " (robust: Huber weights, k = 2)"
            } else {
                ""
            }
        );
        if id.gauge > 0 {
            let _ = writeln!(
                out,
                "gauge: the {} rigid motions of the {} that the {} absorb are kept at the nominal joints (not undetermined: no measurement can tell them apart)",
                id.gauge,
                match (layout.parts.base_frame, layout.parts.tool) {
                    (true, true) => "base and platform joints",
                    (true, false) => "base joints",
                    _ => "platform joints",
                },
                match (layout.parts.base_frame, layout.parts.tool) {
                    (true, true) => "session frames and the tool",
                    (true, false) => "session frames",
                    _ => "tool",
                },
            );
        }
        if id.registered.is_some() {
            let _ = writeln!(
                out,
                "before: the nominal joints and legs with only the frames and tool fitted"
            );
        }
    }
    if layout.len() > calib::PARAMETERS {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "{:<22}{:>16}{:>16}{:>14}  unit",
            "param", "nominal", "identified", "σ"
        );
        let old = layout.to_vector(nominal, &calib::SessionFrames::none());
        let new = layout.to_vector(&id.robot, &id.frames);
        for k in calib::PARAMETERS..layout.len() {
            let (factor, unit) = match layout.unit(k) {
                Unit::Mm => (1.0, "mm"),
                Unit::Rad => (180.0 / std::f64::consts::PI, "°"),
                Unit::Ratio => (100.0, "%"),
                Unit::PerMm => (1e6, "ppm/mm"),
            };
            let nominal_value = if matches!(layout.params()[k], calib::setup::Param::Frame(..)) {
                "-".to_string()
            } else {
                format!("{:.6}", old[k] * factor)
            };
            let _ = writeln!(
                out,
                "{:<22}{:>16}{:>16.6}{:>14.6}  {}",
                layout.name(k),
                nominal_value,
                new[k] * factor,
                id.std_dev[k] * factor,
                unit
            );
        }
    }
    if id.outliers.len() * 2 > id.poses && id.variance_factor > 9.0 {
        // Most poses beyond 3σ: the noise model is wrong, not the poses; the JSON still
        // lists each.
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "{} of {} poses have residuals beyond 3 standard deviations of the noise model: the variance factor is {:.1}, the residuals {:.1}× what --cmm-noise, --angle-noise and --leg-clearance explain; is the instrument's noise nearer {:.4} mm?",
            id.outliers.len(),
            id.poses,
            id.variance_factor,
            id.variance_factor.sqrt(),
            run.options.noise.cmm_position_mm * id.variance_factor.sqrt()
        );
    } else if !id.outliers.is_empty() {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "{} poses have residuals beyond 3 standard deviations of the noise model ({}):",
            id.outliers.len(),
            if run.options.robust {
                "down-weighted"
            } else {
                "use --robust to down-weight them, or re-measure them"
            }
        );
        let _ = writeln!(
            out,
            "{:<10}{:>24}{:>10}",
            "pose", "standardized residual", "weight"
        );
        for o in &id.outliers {
            let _ = writeln!(
                out,
                "{:<10}{:>24.2}{:>10.3}",
                o.id.to_string(),
                o.standardized_residual,
                o.weight
            );
        }
    }
    if let Some(cv) = &run.cross_validation {
        let _ = writeln!(out);
        let s = cv.summary();
        let _ = writeln!(
            out,
            "cross-validation ({} folds): held-out poses {:.2} µm rms, {:.2} µm max position error",
            cv.folds,
            s.rms_position_mm * 1e3,
            s.max_position_mm * 1e3
        );
    }
    for n in &run.notes {
        let _ = writeln!(out, "note: {n}");
    }
}

/// The candidates of `--model auto` and the sentence on the choice: the model's name left,
/// figures right, each column as wide as its widest cell.
fn model_choice(out: &mut String, choice: &calib::ModelChoice) {
    let table = choice.table();
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "model choice (--model auto, {} folds): the fewest parameters within one standard error of the lowest cross-validated rms",
        choice.folds
    );
    let cells = std::iter::once(&table.head).chain(&table.rows);
    let width: Vec<usize> = (0..table.head.len())
        .map(|k| {
            cells
                .clone()
                .map(|r| r.get(k).map_or(0, |c| c.chars().count()))
                .max()
                .unwrap_or(0)
        })
        .collect();
    for row in std::iter::once(&table.head).chain(&table.rows) {
        let mut line = String::new();
        for (k, cell) in row.iter().enumerate() {
            let w = width[k];
            match k {
                0 => line.push_str(&format!("{cell:<w$}")),
                _ if k + 1 == row.len() => line.push_str(&format!("  {cell}")),
                _ => line.push_str(&format!("  {cell:>w$}")),
            }
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
    let _ = writeln!(out, "{}", choice.sentence());
}

/// An angle cell in mrad, blank for a point measurement (FORMATS.md).
fn mrad_cell(rad: Option<f64>, width: usize) -> String {
    match rad {
        Some(r) => format!("{:>width$.4}", r * 1e3),
        None => " ".repeat(width),
    }
}

/// Two header lines of an error table: the names, then the units (µm, µm, mrad, mrad).
fn table_header(out: &mut String, (first, col): (usize, usize), names: [&str; 5]) {
    let _ = write!(out, "{:<first$}", names[0]);
    for n in &names[1..] {
        let _ = write!(out, "{n:>col$}");
    }
    let _ = write!(out, "\n{:<first$}", "");
    for u in ["(µm)", "(µm)", "(mrad)", "(mrad)"] {
        let _ = write!(out, "{u:>col$}");
    }
    out.push('\n');
}
