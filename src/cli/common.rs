//! What several subcommands share and that knows no subcommand: reading the robot and the
//! measurements with their stderr lines (and, for identification, refusing a set that does
//! not fit the robot before any fit), the calibration run and the model comparison behind
//! it, and printing to stdout (tables too). A leaf, so that subcommand modules depend
//! on it and never on each other.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use anyhow::{Result, bail};

use hexcal::calib::{
    CalibrationRun, IdentifyOptions, MODEL_CHECK_STARTED, ModelChoice, NamedData, check_fit, choice,
};
use hexcal::io::{self, RobotDocument};
use hexcal::measurement::Measurement;
use hexcal::model::Robot;
use hexcal::present::{Column, Table};

pub fn read_robot(path: &Path) -> Result<RobotDocument> {
    let doc = io::read_robot(path)?;
    eprintln!("loaded robot '{}' from {}", doc.robot.name, path.display());
    Ok(doc)
}

fn read_measurements(path: &Path, robot: &Robot) -> Result<Vec<Measurement>> {
    let file = io::read_measurements(path, robot)?;
    for w in &file.warnings {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "imported {} poses from {}",
        file.measurements.len(),
        path.display()
    );
    Ok(file.measurements)
}

/// The measurements of `path` read against `robot` for identification, refused with the
/// window's words when they do not fit it (legs outside the stroke, forward kinematics unable
/// to place them: "is this the robot they were measured on?"), before anything is fitted.
pub fn read_fitting_measurements(path: &Path, robot: &Robot) -> Result<Vec<Measurement>> {
    let data = read_measurements(path, robot)?;
    if let Err(why) = check_fit(robot, &data) {
        bail!("{}: {why}", path.display());
    }
    Ok(data)
}

/// Prints to stdout; a closed pipe (`hexcal identify … | head`) is not an error.
pub fn print_stdout(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}

/// One calibration run from the files' poses, as every front end makes it: `validation`
/// is the validation file's name and poses; with `choose` (`--model auto`) the parts are
/// chosen first by cross-validation with `options.folds` folds. Nothing cancels a
/// command-line run but the user's Ctrl+C.
pub fn calibrate(
    robot: &Robot,
    robot_path: &Path,
    measurements_path: &Path,
    data: &[Measurement],
    validation: Option<&(String, Vec<Measurement>)>,
    options: &IdentifyOptions,
    choose: bool,
) -> Result<CalibrationRun> {
    let measurements = measurements_path.display().to_string();
    let calibration = NamedData {
        source: &measurements,
        measurements: data,
    };
    let validation = validation.map(|(source, v)| NamedData {
        source,
        measurements: v,
    });
    if !choose {
        return Ok(CalibrationRun::run(
            robot,
            &robot_path.display().to_string(),
            calibration,
            validation,
            options,
            &mut |_, _| true,
        )?);
    }
    let folds = options
        .folds
        .unwrap_or_else(|| choice::default_folds(data.len()));
    let started = std::time::Instant::now();
    let candidates = choice::candidates(data).len();
    eprintln!(
        "choosing the model: {candidates} candidates, each fitted to all poses and in {folds} folds"
    );
    let chosen = choice::choose_model(robot, data, options, folds, &mut |_, _| true)
        .map_err(|e| anyhow::anyhow!("{measurements}: {e}"))?;
    eprintln!(
        "model chosen in {:.1} s: {}",
        started.elapsed().as_secs_f64(),
        chosen.parts().names().join(", ")
    );
    Ok(CalibrationRun::run_with_choice(
        robot,
        &robot_path.display().to_string(),
        calibration,
        validation,
        options,
        chosen,
        &mut |_, _| true,
    )?)
}

/// The model comparison behind a plain run its noise model cannot explain
/// ([`CalibrationRun::model_check`], as the window runs it after the same run), with its
/// start and end on stderr: the choice when it advises other parts than the run's. A
/// comparison that cannot be made (too few poses for its folds) is said on stderr and is
/// no failure of the run.
pub fn check_model(
    run: &CalibrationRun,
    robot: &Robot,
    data: &[Measurement],
) -> Option<ModelChoice> {
    let check = run.model_check()?;
    let started = std::time::Instant::now();
    eprintln!(
        "{MODEL_CHECK_STARTED} (variance factor {:.1}): {} candidates, each fitted to all poses and in {} folds",
        run.identification.variance_factor,
        choice::candidates(data).len(),
        check.folds
    );
    match check.run(robot, data, &mut |_, _| true) {
        Ok(advice) => {
            eprintln!(
                "model parts compared in {:.1} s: {}",
                started.elapsed().as_secs_f64(),
                advice.as_ref().map_or_else(
                    || "the run's parts are the comparison's too".to_string(),
                    |c| c.parts().names().join(", ")
                )
            );
            advice
        }
        Err(e) => {
            eprintln!("note: the model parts could not be compared: {e}");
            None
        }
    }
}

/// The comparison's advice as the summary ends with it: its one sentence, and this very
/// command line again with the chosen parts as `--model` (any `--model` given replaced).
pub fn model_hint(choice: &ModelChoice) -> String {
    // Lossy, not `env::args`: a path that is not UTF-8 must not panic here.
    let args: Vec<String> = std::env::args_os()
        .skip(1)
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    format!(
        "{}\nto identify with them: {}\n",
        choice.hint(),
        with_model(&args, &choice.model_flag())
    )
}

/// `hexcal ARGS` with `--model …` (`flag`, as [`ModelChoice::model_flag`] gives it) in place
/// of the `--model` in `args`, or after them; each word quoted for a POSIX shell when it
/// needs it.
fn with_model(args: &[String], flag: &str) -> String {
    let mut words = vec!["hexcal".to_string()];
    let mut replaced = false;
    let mut skip = false;
    for a in args {
        if skip {
            skip = false;
        } else if a == "--model" || a.starts_with("--model=") {
            skip = a == "--model";
            if !replaced {
                words.push(flag.to_string());
                replaced = true;
            }
        } else {
            words.push(shell_word(a));
        }
    }
    if !replaced {
        words.push(flag.to_string());
    }
    words.join(" ")
}

/// `word` as a POSIX shell reads it back: as it is when it is plain, else in single quotes.
fn shell_word(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./,:=@%+".contains(c));
    if plain {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// A table in fixed-width columns: the label left in `widths[0]` characters and each cell
/// right in the next width (the last one repeats). With `units_line` the names come first and
/// the units under them (`(µm)`), else each heading carries its unit. A blank cell (a point
/// measurement's angle) is spaces: docs/FORMATS.md.
pub fn fixed_table(out: &mut String, t: &Table, widths: &[usize], units_line: bool) {
    let width = |k: usize| widths[k.min(widths.len() - 1)];
    let heading = |c: &Column| {
        if units_line {
            c.name.clone()
        } else {
            c.heading()
        }
    };
    for (k, c) in t.columns.iter().enumerate() {
        let w = width(k);
        let _ = if k == 0 {
            write!(out, "{:<w$}", heading(c))
        } else {
            write!(out, "{:>w$}", heading(c))
        };
    }
    if units_line {
        let _ = write!(out, "\n{:<w$}", "", w = width(0));
        for (k, c) in t.columns.iter().enumerate().skip(1) {
            let w = width(k);
            let _ = write!(out, "{:>w$}", c.unit_heading());
        }
    }
    out.push('\n');
    for r in &t.rows {
        let _ = write!(out, "{:<w$}", r.label, w = width(0));
        for (k, cell) in r.cells.iter().enumerate() {
            let w = width(k + 1);
            let _ = write!(out, "{:>w$}", cell.text());
        }
        out.push('\n');
    }
}
