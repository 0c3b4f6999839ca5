//! `hexcal identify`: the paper's 42 parameters from measured poses (and, with `--model`, the
//! parts real set-ups add), through the calibration run every front end shares
//! (`calib::CalibrationRun`), so the figures printed here are the ones the window and the
//! report show, laid out from the same `present::Presentation`. The summary on stdout is
//! part of the contract (docs/FORMATS.md); the validation warning goes to stderr for that
//! reason, and what only the new options produce is printed only when they are used. As in
//! the window, a set that does not fit the robot is refused before any fit, and a run its
//! noise model cannot explain is followed by the model comparison, whose advice ends the
//! summary.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use hexcal::calib::CalibrationRun;
use hexcal::io::report::IdentifyJson;
use hexcal::io::{self};
use hexcal::model::Robot;
use hexcal::present::Presentation;

use super::common::{
    calibrate, check_model, fixed_table, model_hint, print_stdout, read_fitting_measurements,
    read_robot,
};
use super::options::{IdentificationArgs, InputArgs};

#[derive(Args, Debug)]
pub struct IdentifyArgs {
    #[command(flatten)]
    pub input: InputArgs,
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
    let doc = read_robot(&a.input.robot)?;
    let nominal = &doc.robot;
    let data = read_fitting_measurements(&a.input.measurements, nominal)?;
    let validation = match &a.input.validate {
        Some(p) => Some((
            p.display().to_string(),
            read_fitting_measurements(p, nominal)?,
        )),
        None => None,
    };
    let options = a
        .identification
        .options(nominal, data.len(), &a.input.measurements)?;

    eprintln!(
        "identification started: {} poses, method {}, {} weighting",
        data.len(),
        options.method.name(),
        options.weighting.name()
    );
    let run = calibrate(
        nominal,
        &a.input.robot,
        &a.input.measurements,
        &data,
        validation.as_ref(),
        &options,
        a.identification.chooses_model()?,
    )?;
    eprintln!(
        "identification finished in {} iterations ({:.1} ms)",
        run.identification.iterations, run.elapsed_ms
    );

    let mut summary = identification_summary(nominal, &run);
    if let Some(choice) = check_model(&run, nominal, &data) {
        summary.push('\n');
        summary.push_str(&model_hint(&choice));
    }
    print_stdout(&summary);
    if let Some(w) = run.validation_warning() {
        eprintln!("warning: {w}");
    }

    if let Some(path) = &a.json {
        IdentifyJson::from_run(&run).write(path)?;
        eprintln!("wrote results to {}", path.display());
    }
    if let Some(path) = &a.out_robot {
        let extra = io::naming_nominal(&doc.extra, &a.input.robot, path);
        io::write_robot(path, run.robot(), &extra, &run.robot_file_comment())?;
        eprintln!("wrote calibrated robot to {}", path.display());
    }
    Ok(())
}

/// The stdout summary (docs/FORMATS.md): the run, the error table, per-pose errors, the
/// singular values and the parameters, laid out in fixed-width columns from the run's
/// presentation (the report and the window show the same figures and sentences).
fn identification_summary(nominal: &Robot, run: &CalibrationRun) -> String {
    let p = Presentation::new(run, nominal);
    let mut out = String::new();
    let _ = writeln!(out, "{}", p.identification_line());
    let _ = writeln!(out, "{}", p.cost_line());
    let _ = writeln!(out);
    fixed_table(&mut out, &p.errors(), &[22, 16], true);
    let _ = writeln!(out);
    fixed_table(&mut out, &p.per_pose(), &[10, 18], true);
    let _ = writeln!(out);
    let _ = writeln!(out, "{}", p.rank_line());
    for line in p.undetermined_lines() {
        let _ = writeln!(out, "warning: {line}");
    }
    let _ = writeln!(out);
    let t = p.parameters();
    let c = &t.columns;
    // "identified" has the unit of "nominal" beside it: the column is too narrow for both.
    let _ = writeln!(
        out,
        "{:<8}{:>14}{:>14}{:>14}{:>12}",
        c[0].short_name(),
        c[1].heading(),
        c[2].name,
        c[3].heading(),
        c[4].heading()
    );
    for r in &t.rows {
        let _ = writeln!(
            out,
            "{:<8}{:>14}{:>14}{:>14}{:>12}",
            r.label,
            r.cells[0].text(),
            r.cells[1].text(),
            r.cells[2]
                .number()
                .map_or_else(String::new, |n| n.unsigned_text()),
            r.cells[3].text()
        );
    }
    extended_summary(&mut out, &p);
    out
}

/// What only `--model`, `--robust` and `--cross-validate` add, and the outliers: nothing
/// for the paper's model on data it explains, so that old runs print what they did.
fn extended_summary(out: &mut String, p: &Presentation<'_>) {
    if let (Some(choice), Some(line)) = (&p.run.model_choice, p.choice_line()) {
        let _ = writeln!(out);
        let _ = writeln!(out, "{line}");
        model_choice(out, choice);
    }
    if let Some(model) = p.model_line() {
        let _ = writeln!(out);
        let _ = writeln!(out, "{model}");
        if let Some(g) = p.gauge() {
            let _ = writeln!(out, "gauge: {}", g.sentence());
        }
        if let Some(b) = p.registered_before() {
            let _ = writeln!(out, "{}", b.line);
        }
    }
    if let Some(t) = p.extra_parameters() {
        let c = &t.columns;
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "{:<22}{:>16}{:>16}{:>14}  unit",
            c[0].short_name(),
            c[1].name,
            c[2].name,
            c[3].name
        );
        for r in &t.rows {
            let unit = r.cells[1].number().map_or("", |n| n.unit.symbol);
            let _ = writeln!(
                out,
                "{:<22}{:>16}{:>16}{:>14}  {unit}",
                r.label,
                r.cells[0].text(),
                r.cells[1].text(),
                r.cells[2].text()
            );
        }
    }
    if let Some(line) = p.outliers_line() {
        let _ = writeln!(out);
        let _ = writeln!(out, "{line}");
        // With most poses outliers the noise model is the finding, not the list (the JSON
        // still lists each).
        if !p.noise_too_small() {
            let t = p.outliers();
            let c = &t.columns;
            let _ = writeln!(
                out,
                "{:<10}{:>24}{:>10}",
                c[0].short_name(),
                c[1].short_name(),
                c[2].short_name()
            );
            for r in &t.rows {
                let _ = writeln!(
                    out,
                    "{:<10}{:>24}{:>10}",
                    r.label,
                    r.cells[0].text(),
                    r.cells[1].text()
                );
            }
        }
    }
    if let Some(line) = p.cross_validation_line() {
        let _ = writeln!(out);
        let _ = writeln!(out, "{line}");
    }
    for n in p.notes() {
        let _ = writeln!(out, "note: {n}");
    }
}

/// The candidates of `--model auto` and the sentence on the choice: the model's name left,
/// figures right, each column as wide as its widest cell.
fn model_choice(out: &mut String, choice: &hexcal::calib::ModelChoice) {
    let table = choice.table();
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
