//! The `hexcal` command line (FORMATS.md, "Command line"): argument parsing and the
//! subcommands that tie the library's readers, model and writers together. Messages for
//! people go to stderr and summaries to stdout; files are written atomically by `io`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};

use hexcal::calib::{self, CalibrationRun, IdentifyOptions, Method, NamedData, Weighting};
use hexcal::io::report::IdentifyJson;
use hexcal::io::{self, RobotDocument};
use hexcal::measurement::{Measurement, PoseId};
use hexcal::model::{LEGS, Pose};
use hexcal::sim::{self, SimOptions};

#[derive(Parser, Debug)]
#[cfg_attr(
    not(feature = "gui"),
    command(
        after_help = "This build has no window (built without the `gui` feature): \
                          every use is through a subcommand."
    )
)]
#[command(
    name = "hexcal",
    version,
    about = "Calibrate a 6-SPS precision hexapod from CMM measurements (Zhang & Du, 2013)",
    long_about = "Calibrate a 6-SPS precision hexapod from CMM measurements, after Zhang & Du \
                  (2013). Units are mm and rad in every file; summaries show µm and mrad."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[cfg(feature = "gui")]
    #[command(flatten)]
    pub window: WindowArgs,
}

/// Flags of the workbench window (no subcommand).
#[cfg(feature = "gui")]
#[derive(Args, Debug, Default)]
pub struct WindowArgs {
    /// Robot file to open instead of the built-in demo robot.
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Measurement CSV to import instead of the built-in demo data.
    #[arg(long)]
    pub measurements: Option<PathBuf>,
    /// Run identification once the data is loaded.
    #[arg(long)]
    pub identify: bool,
    /// Write a PNG of the whole window once the scene (and identification) is complete, then exit.
    #[arg(long, value_name = "OUT.png")]
    pub screenshot: Option<PathBuf>,
    /// Open a 1280×800 window, render N frames with the camera orbiting, print
    /// `frames N median X ms p95 Y ms` and exit.
    #[arg(long, value_name = "N")]
    pub bench_frames: Option<usize>,
    /// With --bench-frames: the same window with an empty central panel (the floor).
    #[arg(long, requires = "bench_frames")]
    pub bench_baseline: bool,
    /// 4× multisampling of the 3D view: auto is on for a GPU, off for a software renderer.
    #[arg(long, value_enum, default_value = "auto")]
    pub msaa: MsaaArg,
    /// Open the CMM features import wizard with these feature files.
    #[arg(long, value_name = "FILE", num_args = 1..)]
    pub import_features: Vec<PathBuf>,
    /// With --import-features: the label map (TOML) to start from.
    #[arg(long, value_name = "MAP.toml", requires = "import_features")]
    pub import_labels: Option<PathBuf>,
    /// With --import-features: the plan CSV (pose and l1..l6 or cmd_x..cmd_gamma).
    #[arg(long, value_name = "PLAN.csv", requires = "import_features")]
    pub import_plan: Option<PathBuf>,
}

#[cfg(feature = "gui")]
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum MsaaArg {
    /// On for a GPU, off for a software rasteriser (or as last chosen in the View menu).
    #[default]
    Auto,
    On,
    Off,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Identify the 42 parameters from measured poses and report errors before and after.
    Identify(IdentifyArgs),
    /// Commanded legs that put the calibrated robot on each target: IK(target) − leg_offsets.
    Compensate(CompensateArgs),
    /// Forward kinematics: platform poses for commanded leg lengths.
    Fk(FkArgs),
    /// Inverse kinematics: commanded leg lengths for target poses.
    Ik(IkArgs),
    /// Simulate a robot with joint errors and a CMM experiment on it.
    Simulate(SimulateArgs),
    /// Print the probed features of a CMM export (features CSV or DMIS) as a features CSV (mm).
    Features(FeaturesArgs),
    /// Build one platform frame per pose from probed features and write a measurement CSV.
    Frames(FramesArgs),
    /// ISO 9283 positional repeatability of repeated positions (points CSV).
    Repeatability(crate::cli_analysis::RepeatabilityArgs),
    /// How the legs' clearance reaches the platform at a pose.
    Clearance(crate::cli_analysis::ClearanceArgs),
    /// Choose calibration poses that determine the 42 parameters best (D-optimal).
    Plan(crate::cli_analysis::PlanArgs),
    /// Write a self-contained HTML report of a calibration.
    Report(crate::cli_analysis::ReportArgs),
    /// A correction table of commanded legs over a grid of poses, for controllers without the model.
    Table(crate::cli_analysis::TableArgs),
}

#[derive(Args, Debug)]
pub struct FeaturesArgs {
    /// A features CSV or DMIS output file (the format is found from the content).
    pub file: PathBuf,
    /// Also list the statements that were skipped (DMIS), on stderr.
    #[arg(long)]
    pub list_skipped: bool,
}

#[derive(Args, Debug)]
pub struct FramesArgs {
    /// Features files (features CSV or DMIS); base features may be in any of them.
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

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The paper's loop: forward kinematics from the recorded commanded legs.
    FkLoop,
    /// Inverse-kinematics residual at the measured poses.
    IkResidual,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum WeightingArg {
    /// Inverse square root of each pose's residual covariance (leg clearance + CMM noise).
    Covariance,
    /// Angle rows scaled by the platform joint radius.
    Radius,
}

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
    #[arg(long, value_enum, default_value = "fk-loop")]
    pub method: MethodArg,
    /// Row weighting of the least-squares problem.
    #[arg(long, value_enum, default_value = "covariance")]
    pub weighting: WeightingArg,
    /// Leg clearance band assumed by the covariance weighting (mm, full width).
    #[arg(long, default_value_t = 0.0091, value_name = "MM")]
    pub leg_clearance: f64,
    /// CMM position noise assumed by the weighting (mm, standard deviation per axis).
    #[arg(long, default_value_t = 0.0006, value_name = "MM")]
    pub cmm_noise: f64,
    /// Write the identification results as JSON.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// Write the identified (calibrated) robot file.
    #[arg(long, value_name = "CAL.toml")]
    pub out_robot: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct CompensateArgs {
    /// Calibrated robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Targets CSV: pose,x,y,z,alpha,beta,gamma.
    #[arg(long)]
    pub targets: PathBuf,
    /// Legs CSV to write: pose,l1..l6.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct FkArgs {
    /// Robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Legs CSV of commanded lengths: pose,l1..l6.
    #[arg(long)]
    pub legs: PathBuf,
    /// Poses CSV to write: pose,x,y,z,alpha,beta,gamma,converged,iterations.
    #[arg(long)]
    pub out: PathBuf,
    /// Write the file even if some poses do not converge (their rows get converged = false
    /// and nan) and exit 0; without it such input is an error and nothing is written.
    #[arg(long)]
    pub allow_unconverged: bool,
}

#[derive(Args, Debug)]
pub struct IkArgs {
    /// Robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Targets CSV: pose,x,y,z,alpha,beta,gamma.
    #[arg(long)]
    pub targets: PathBuf,
    /// Legs CSV to write: pose,l1..l6 (commanded: IK − leg_offsets).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Nominal robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Number of calibration poses.
    #[arg(long, default_value_t = 13)]
    pub poses: usize,
    /// Number of validation poses.
    #[arg(long, default_value_t = 20)]
    pub validation_poses: usize,
    /// Random seed: the same seed gives the same robot and data.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directory for measurements.csv, validation.csv and truth.toml.
    #[arg(long)]
    pub out_dir: PathBuf,
    /// Standard deviation of each joint coordinate error (mm).
    #[arg(long, default_value_t = SimOptions::default().joint_error_mm, value_name = "MM")]
    pub joint_error: f64,
    /// Standard deviation of each leg offset error (mm).
    #[arg(long, default_value_t = SimOptions::default().offset_error_mm, value_name = "MM")]
    pub offset_error: f64,
    /// Range of the per-leg clearance band δ_i (mm), MIN:MAX or one number.
    #[arg(long, default_value = "0.0083:0.0099", value_name = "MIN:MAX")]
    pub clearance: String,
    /// CMM position noise, standard deviation per axis (mm).
    #[arg(long, default_value_t = 0.0006, value_name = "MM")]
    pub cmm_noise: f64,
    /// No clearance and no CMM noise.
    #[arg(long)]
    pub noise_free: bool,
    /// Also write the probed features (features.csv, features.dmo with site labels and
    /// labels.toml), with the robot on its side in machine coordinates, and plan.csv.
    #[arg(long)]
    pub features: bool,
    /// With --features: write the DMIS file in inches.
    #[arg(long, requires = "features")]
    pub inch: bool,
    /// Also write repeatability.csv: CYCLES repeated moves to home and to the first two
    /// calibration targets, measured on the CMM (the paper ran 475).
    #[arg(long, value_name = "CYCLES")]
    pub repeatability: Option<usize>,
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Identify(a)) => identify(a),
        Some(Command::Compensate(a)) => legs_for_targets(&a.robot, &a.targets, &a.out),
        Some(Command::Ik(a)) => legs_for_targets(&a.robot, &a.targets, &a.out),
        Some(Command::Fk(a)) => fk(a),
        Some(Command::Simulate(a)) => simulate(a),
        Some(Command::Features(a)) => features(a),
        Some(Command::Frames(a)) => frames(a),
        Some(Command::Repeatability(a)) => crate::cli_analysis::repeatability(a),
        Some(Command::Clearance(a)) => crate::cli_analysis::clearance(a),
        Some(Command::Plan(a)) => crate::cli_analysis::plan_poses(a),
        Some(Command::Report(a)) => crate::cli_analysis::report(a),
        Some(Command::Table(a)) => crate::cli_analysis::table(a),
        #[cfg(not(feature = "gui"))]
        None => Err(NoWindow.into()),
        #[cfg(feature = "gui")]
        None => {
            let w = cli.window;
            for p in w
                .robot
                .iter()
                .chain(w.measurements.iter())
                .chain(w.import_features.iter())
                .chain(w.import_labels.iter())
                .chain(w.import_plan.iter())
            {
                if !p.exists() {
                    bail!("{}: no such file", p.display());
                }
            }
            hexcal::ui::run(hexcal::ui::LaunchOptions {
                robot: w.robot,
                measurements: w.measurements,
                identify: w.identify,
                screenshot: w.screenshot,
                bench_frames: w.bench_frames,
                bench_baseline: w.bench_baseline,
                import_features: w.import_features,
                import_labels: w.import_labels,
                import_plan: w.import_plan,
                msaa: match w.msaa {
                    MsaaArg::Auto => None,
                    MsaaArg::On => Some(true),
                    MsaaArg::Off => Some(false),
                },
            })
            .map_err(|e| anyhow::anyhow!("the window could not be opened: {e}"))
        }
    }
}

/// Asked for the window in a build without one: a usage error (exit status 2, as for
/// clap's), not a failure of the work.
#[derive(Debug, thiserror::Error)]
#[error(
    "this build of hexcal has no window (it was built without the `gui` feature); use a subcommand (see `hexcal --help`)"
)]
pub struct NoWindow;

/// The exit status for an error: 2 for a usage error, 1 for everything else.
pub fn exit_code(e: &anyhow::Error) -> std::process::ExitCode {
    if e.is::<NoWindow>() {
        std::process::ExitCode::from(2)
    } else {
        std::process::ExitCode::FAILURE
    }
}

pub fn read_robot(path: &Path) -> Result<RobotDocument> {
    let doc = io::read_robot(path)?;
    eprintln!("loaded robot '{}' from {}", doc.robot.name, path.display());
    Ok(doc)
}

pub fn read_measurements(path: &Path, robot: &hexcal::model::Robot) -> Result<Vec<Measurement>> {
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

fn identify(a: IdentifyArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let nominal = &doc.robot;
    let data = read_measurements(&a.measurements, nominal)?;
    let validation = match &a.validate {
        Some(p) => Some((p.display().to_string(), read_measurements(p, nominal)?)),
        None => None,
    };
    if !(a.leg_clearance > 0.0 && a.leg_clearance.is_finite()) {
        bail!(
            "--leg-clearance: expected a positive number of mm, found {}",
            a.leg_clearance
        );
    }
    if !(a.cmm_noise >= 0.0 && a.cmm_noise.is_finite()) {
        bail!(
            "--cmm-noise: expected a non-negative number of mm, found {}",
            a.cmm_noise
        );
    }
    let mut options = IdentifyOptions {
        method: match a.method {
            MethodArg::FkLoop => Method::FkLoop,
            MethodArg::IkResidual => Method::IkResidual,
        },
        weighting: match a.weighting {
            WeightingArg::Covariance => Weighting::Covariance,
            WeightingArg::Radius => Weighting::Radius,
        },
        ..Default::default()
    };
    options.noise.leg_mm = a.leg_clearance / 12f64.sqrt();
    options.noise.cmm_position_mm = a.cmm_noise;
    options.noise.cmm_angle_rad = a.cmm_noise / nominal.platform_radius().max(1.0);

    eprintln!(
        "identification started: {} poses, method {}, {} weighting",
        data.len(),
        options.method.name(),
        options.weighting.name()
    );
    let measurements = a.measurements.display().to_string();
    let run = CalibrationRun::run(
        nominal,
        &a.robot.display().to_string(),
        NamedData {
            source: &measurements,
            measurements: &data,
        },
        validation.as_ref().map(|(source, v)| NamedData {
            source,
            measurements: v,
        }),
        &options,
        // Nothing cancels a command-line run but the user's Ctrl+C.
        &mut |_, _| true,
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
fn identification_summary(nominal: &hexcal::model::Robot, run: &CalibrationRun) -> String {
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
            "{:<22}{:>16.2}{:>16.2}{:>16.4}{:>16.4}",
            name,
            s.max_position_mm * 1e3,
            s.rms_position_mm * 1e3,
            s.max_angle_rad * 1e3,
            s.rms_angle_rad * 1e3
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
            "{:<10}{:>18.2}{:>18.2}{:>18.4}{:>18.4}",
            b.id.to_string(),
            b.position_mm * 1e3,
            a.position_mm * 1e3,
            b.angle_rad * 1e3,
            a.angle_rad * 1e3
        );
    }
    let _ = writeln!(out);
    let sv = &id.singular_values;
    let _ = writeln!(
        out,
        "rank {}/{}, condition number {:.4e}, singular values {:.4e} … {:.4e}, variance factor {:.3}",
        id.rank,
        calib::PARAMETERS,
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
    out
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

fn legs_for_targets(robot: &Path, targets: &Path, out: &Path) -> Result<()> {
    let doc = read_robot(robot)?;
    let r = &doc.robot;
    let targets = io::read_targets(targets)?;
    let mut outside = Vec::new();
    let legs: Vec<(PoseId, [f64; LEGS])> = targets
        .iter()
        .map(|(id, t)| {
            let geometric = r.inverse_kinematics(t);
            if !r.legs_outside_stroke(&geometric).is_empty() {
                outside.push(id.to_string());
            }
            (id.clone(), r.commanded_from_geometric(&geometric))
        })
        .collect();
    if !outside.is_empty() {
        eprintln!(
            "warning: legs outside the stroke {}–{} mm for pose {}",
            r.leg_min,
            r.leg_max,
            outside.join(", ")
        );
    }
    io::write_legs(out, &legs)?;
    eprintln!("wrote {} leg sets to {}", legs.len(), out.display());
    Ok(())
}

fn fk(a: FkArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let legs = io::read_legs(&a.legs)?;
    let poses: Vec<(PoseId, hexcal::model::FkResult)> = legs
        .iter()
        .map(|(id, l)| (id.clone(), doc.robot.forward_kinematics_commanded(l)))
        .collect();
    let failed: Vec<String> = poses
        .iter()
        .filter(|(_, fk)| !fk.converged)
        .map(|(id, fk)| {
            let why = fk.failure.map(|f| f.to_string()).unwrap_or_default();
            format!("{id} ({why})")
        })
        .collect();
    if !failed.is_empty() {
        let msg = format!(
            "{}: forward kinematics did not converge for pose {}",
            a.legs.display(),
            failed.join(", ")
        );
        if !a.allow_unconverged {
            bail!("{msg}; nothing written (--allow-unconverged writes them as converged = false)");
        }
        eprintln!("warning: {msg}; written with converged = false and nan");
    }
    io::write_poses(&a.out, &poses)?;
    eprintln!("wrote {} poses to {}", poses.len(), a.out.display());
    Ok(())
}

pub fn parse_range(flag: &str, s: &str) -> Result<(f64, f64)> {
    let parse = |t: &str| -> Result<f64> {
        let v: f64 = t
            .trim()
            .parse()
            .with_context(|| format!("{flag}: expected MIN:MAX in mm, found '{s}'"))?;
        if !(v.is_finite() && v >= 0.0) {
            bail!("{flag}: expected non-negative numbers of mm, found '{s}'");
        }
        Ok(v)
    };
    match s.split_once(':') {
        Some((a, b)) => {
            let (lo, hi) = (parse(a)?, parse(b)?);
            if lo > hi {
                bail!("{flag}: MIN must not exceed MAX, found '{s}'");
            }
            Ok((lo, hi))
        }
        None => {
            let v = parse(s)?;
            Ok((v, v))
        }
    }
}

fn simulate(a: SimulateArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let mut options = SimOptions {
        joint_error_mm: a.joint_error,
        offset_error_mm: a.offset_error,
        clearance_mm: parse_range("--clearance", &a.clearance)?,
        cmm_position_mm: a.cmm_noise,
        cmm_angle_rad: a.cmm_noise / doc.robot.platform_radius().max(1.0),
        ..Default::default()
    };
    if a.noise_free {
        options = options.noise_free();
    }
    let exp = sim::simulate_experiment(&doc.robot, options, a.seed, a.poses, a.validation_poses)
        .with_context(|| format!("{}: simulation failed", a.robot.display()))?;
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("{}: cannot create the directory", a.out_dir.display()))?;
    let s = &exp.simulator;
    let clearance: Vec<String> = s
        .clearance
        .iter()
        .map(|c| format!("{:.2}", c * 1e3))
        .collect();
    let header = format!(
        "Simulated by hexcal {} from {} with seed {}\n\
         joint errors σ {} mm, leg offset errors σ {} mm, leg clearance δ {} µm, CMM noise σ {} mm\n\
         units: mm and rad; l1..l6 are the commanded leg lengths, x..r33 the measured platform frame",
        env!("CARGO_PKG_VERSION"),
        a.robot.display(),
        a.seed,
        options.joint_error_mm,
        options.offset_error_mm,
        clearance.join(" / "),
        options.cmm_position_mm,
    );
    let m = a.out_dir.join("measurements.csv");
    let v = a.out_dir.join("validation.csv");
    let t = a.out_dir.join("truth.toml");
    let rows = |set: &[(Measurement, Pose)]| -> Vec<(Measurement, Option<Pose>)> {
        set.iter().map(|(m, p)| (m.clone(), Some(*p))).collect()
    };
    io::write_measurements(&m, &rows(&exp.calibration), &header)?;
    io::write_measurements(&v, &rows(&exp.validation), &header)?;
    let mut extra = doc.extra.clone();
    extra.insert(
        "simulated_leg_clearance_mm".into(),
        toml::Value::Array(s.clearance.iter().map(|c| toml::Value::Float(*c)).collect()),
    );
    io::write_robot(&t, &s.truth, &extra, &header)?;
    if let Some(cycles) = a.repeatability {
        if cycles < 3 {
            bail!("--repeatability: ISO 9283 needs at least 3 cycles, found {cycles}");
        }
        let mut sim = exp.simulator.clone();
        let mut targets = vec![doc.robot.home];
        targets.extend(exp.calibration.iter().take(2).map(|(_, t)| *t));
        let mut rows = Vec::with_capacity(cycles * targets.len());
        for (k, target) in targets.iter().enumerate() {
            let measured = sim
                .measure(&vec![*target; cycles], 1)
                .with_context(|| format!("{}: repeatability run failed", a.robot.display()))?;
            for (c, (m, _)) in measured.iter().enumerate() {
                rows.push((PoseId::from(k + 1), c + 1, m.measured.position));
            }
        }
        let r = a.out_dir.join("repeatability.csv");
        io::write_points(&r, &rows)?;
        eprintln!(
            "wrote {cycles} cycles at {} poses (home and calibration targets 1 and 2) to {}",
            targets.len(),
            r.display()
        );
    }
    if a.features {
        use hexcal::sim::features as sf;
        let data = exp.calibration_measurements();
        let probed = sf::probe(&data, &sf::ProbeSetup::default(), a.seed);
        let f = a.out_dir.join("features.csv");
        let d = a.out_dir.join("features.dmo");
        let l = a.out_dir.join("labels.toml");
        let p = a.out_dir.join("plan.csv");
        io::write_atomic(&f, io::features::features_to_csv(&probed).as_bytes())?;
        io::write_atomic(&d, sf::to_dmis(&probed, a.inch).as_bytes())?;
        io::write_atomic(&l, sf::SITE_LABEL_MAP.as_bytes())?;
        let plan: Vec<(PoseId, [f64; LEGS])> = data
            .iter()
            .map(|m| (m.id.clone(), m.commanded_legs))
            .collect();
        io::write_legs(&p, &plan)?;
        eprintln!(
            "wrote {} probed features to {} and {} ({}), the label map {} and the plan {}",
            probed.len(),
            f.display(),
            d.display(),
            if a.inch { "inch" } else { "mm" },
            l.display(),
            p.display()
        );
    }
    eprintln!(
        "wrote {} calibration poses to {}, {} validation poses to {}, the true robot to {}",
        exp.calibration.len(),
        m.display(),
        exp.validation.len(),
        v.display(),
        t.display()
    );
    Ok(())
}

/// Prints to stdout; a closed pipe (`hexcal identify … | head`) is not an error.
pub fn print_stdout(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}

fn features(a: FeaturesArgs) -> Result<()> {
    let file = io::features::read_features(&a.file)?;
    let skipped = if file.format == io::features::FeatureFormat::Dmis {
        format!(", {} other statements skipped", file.skipped.len())
    } else {
        String::new()
    };
    eprintln!(
        "read {} features from {} ({:?}{skipped})",
        file.features.len(),
        a.file.display(),
        file.format,
    );
    if a.list_skipped {
        for (line, what) in &file.skipped {
            eprintln!("skipped {}:{line}: {what}", a.file.display());
        }
    }
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let written =
        io::features::write_features_csv(&mut out, &file.features).and_then(|()| out.flush());
    match written {
        // A closed pipe (`hexcal features f.dmo | head`) is not an error.
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            bail!("cannot write the features to stdout: {e}")
        }
        _ => Ok(()),
    }
}

fn frames(a: FramesArgs) -> Result<()> {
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
            "{:<8}{:>16.3}{:>16.3}{:>16.3}{:>16.3}{:>14}  {}",
            c.pose.to_string(),
            c.platform_flatness_max_mm * 1e3,
            c.platform_center_offset_mm * 1e3,
            c.platform_marker_offset_mm * 1e3,
            c.marker_distance_deviation_mm * 1e3,
            c.base_drift_mm
                .map_or_else(|| "–".into(), |d| format!("{:.3} µm", d * 1e3)),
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
