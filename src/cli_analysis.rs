//! The analysis subcommands of the `hexcal` binary (FORMATS.md, "Analysis commands"):
//! `repeatability`, `clearance` and `plan`. Summaries go to stdout in µm, mrad and degrees;
//! JSON and CSV files are written atomically by `io`.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};
use clap::Args;

use hexcal::analysis::clearance::{ClearanceModel, clearance_at, monte_carlo};
use hexcal::analysis::plan::{PlanOptions, plan};
use hexcal::analysis::repeatability::repeatability_by_pose;
use hexcal::analysis::table::GridAxis;
use hexcal::io::analysis::{ClearanceJson, PlanJson, RepeatabilityJson, write_json};
use hexcal::io::{self};
use hexcal::measurement::PoseId;
use hexcal::model::{LEGS, Pose};

use crate::cli::{parse_range, print_stdout, read_robot};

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
        default_value_t = 0.003,
        value_name = "MM",
        allow_hyphen_values = true
    )]
    pub backlash: f64,
    /// Clearance ΔU of one joint (mm): MIN:MAX uses the upper end, one number is exact.
    #[arg(
        long,
        default_value = "0.00265:0.00345",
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

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Number of calibration poses.
    #[arg(long, default_value_t = 13)]
    pub poses: usize,
    /// Random seed of the candidate poses.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Targets CSV to write (pose,x,y,z,alpha,beta,gamma).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the commanded legs of the targets (pose,l1..l6) for the robot's controller.
    #[arg(long, value_name = "LEGS.csv")]
    pub legs_out: Option<PathBuf>,
    /// Number of candidate poses drawn from the workspace box.
    #[arg(long, default_value_t = 10_000, value_name = "N")]
    pub candidates: usize,
    /// Write the plan and its predicted quality as JSON.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
}

pub fn repeatability(a: RepeatabilityArgs) -> Result<()> {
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
    let _ = writeln!(
        out,
        "{:<8}{:>7}{:>12}{:>12}{:>12}{:>12}{:>12}{:>12}",
        "pose", "n", "RP", "3σ x", "3σ y", "3σ z", "l̄", "S_l"
    );
    let _ = writeln!(
        out,
        "{:<8}{:>7}{:>12}{:>12}{:>12}{:>12}{:>12}{:>12}",
        "", "", "(µm)", "(µm)", "(µm)", "(µm)", "(µm)", "(µm)"
    );
    for r in &results {
        let _ = writeln!(
            out,
            "{:<8}{:>7}{:>12.3}{:>12.3}{:>12.3}{:>12.3}{:>12.3}{:>12.3}",
            r.pose
                .as_ref()
                .map_or_else(|| "–".into(), |p| p.to_string()),
            r.n,
            r.rp_mm * 1e3,
            r.axis_mm[0] * 1e3,
            r.axis_mm[1] * 1e3,
            r.axis_mm[2] * 1e3,
            r.mean_distance_mm * 1e3,
            r.std_distance_mm * 1e3
        );
    }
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

fn parse_pose(s: &str) -> Result<Pose> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 6 {
        bail!(
            "--pose: expected six numbers x,y,z,alpha,beta,gamma (mm, rad), found {} in '{s}'",
            parts.len()
        );
    }
    let mut v = [0.0; 6];
    for (k, p) in parts.iter().enumerate() {
        v[k] = match p.parse::<f64>() {
            Ok(x) if x.is_finite() => x,
            _ => bail!(
                "--pose: value {} ('{p}') is not a finite number; expected x,y,z,alpha,beta,gamma (mm, rad)",
                k + 1
            ),
        };
    }
    Ok(Pose::from_array(v))
}

/// The most Monte Carlo samples (each 48 bytes).
const MAX_SAMPLES: usize = 50_000_000;

pub fn clearance(a: ClearanceArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let robot = doc.robot;
    let pose = match &a.pose {
        Some(s) => parse_pose(s)?,
        None => robot.home,
    };
    // The band's upper end: the worst joint (FORMATS.md).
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
    let _ = writeln!(
        out,
        "{:<6}{:>16}{:>14}{:>16}",
        "leg", "δ = ΔB+2ΔU (µm)", "φ (deg)", "δ·|sin φ| (µm)"
    );
    for i in 0..LEGS {
        let _ = writeln!(
            out,
            "{:<6}{:>16.3}{:>14.2}{:>16.3}",
            i + 1,
            at.leg_clearance_mm[i] * 1e3,
            at.leg_angles_rad[i].to_degrees(),
            at.vertical_mm[i] * 1e3
        );
    }
    let _ = writeln!(out, "{}", at.axes_text());
    let _ = writeln!(out, "{}", at.corners_text());
    if let Some(mc) = &mc {
        let _ = writeln!(
            out,
            "Monte Carlo, {} samples: largest x {:.3} y {:.3} z {:.3} µm, |δp| {:.3} µm; σ x {:.3} y {:.3} z {:.3} µm",
            mc.samples.len(),
            mc.max_axis_mm[0] * 1e3,
            mc.max_axis_mm[1] * 1e3,
            mc.max_axis_mm[2] * 1e3,
            mc.max_position_mm * 1e3,
            mc.std_axis_mm[0] * 1e3,
            mc.std_axis_mm[1] * 1e3,
            mc.std_axis_mm[2] * 1e3
        );
    }
    print_stdout(&out);
    if let Some(path) = &a.json {
        write_json(path, &ClearanceJson::new(&at, mc.as_ref()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

pub fn plan_poses(a: PlanArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let robot = doc.robot;
    let options = PlanOptions {
        poses: a.poses,
        candidates: a.candidates,
        seed: a.seed,
        ..PlanOptions::default()
    };
    let started = std::time::Instant::now();
    let p = plan(&robot, &options, &AtomicBool::new(false), &|sweep, ld| {
        eprintln!("sweep {sweep}: log det {ld:.3}");
    })
    .with_context(|| format!("{}: planning {} poses", a.robot.display(), a.poses))?;
    eprintln!(
        "planned {} poses from {} candidates in {:.2} s ({} exchanges)",
        p.targets.len(),
        p.candidates,
        started.elapsed().as_secs_f64(),
        p.exchanges
    );
    let mut out = String::new();
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let _ = writeln!(
        out,
        "{:<10}{:>12}{:>16}{:>18}{:>18}",
        "design", "log det", "max σ (µm)", "pred. worst (µm)", "pred. rms (µm)"
    );
    for (name, q) in [("planned", &p.quality), ("random", &p.random_quality)] {
        let _ = writeln!(
            out,
            "{:<10}{:>12.2}{:>16.3}{:>18.3}{:>18.3}",
            name,
            q.log_det,
            max(&q.std_dev) * 1e3,
            q.worst_position_mm * 1e3,
            q.rms_position_mm * 1e3
        );
    }
    print_stdout(&out);
    let targets: Vec<(PoseId, Pose)> = p
        .targets
        .iter()
        .enumerate()
        .map(|(i, t)| (PoseId::from(i + 1), *t))
        .collect();
    io::write_targets(&a.out, &targets)?;
    eprintln!("wrote {} targets to {}", targets.len(), a.out.display());
    if let Some(path) = &a.legs_out {
        let legs: Vec<(PoseId, [f64; LEGS])> = targets
            .iter()
            .map(|(id, t)| (id.clone(), robot.commanded_legs(t)))
            .collect();
        io::write_legs(path, &legs)?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(path) = &a.json {
        write_json(path, &PlanJson::new(&p))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Nominal robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Measurement CSV to identify from.
    #[arg(long)]
    pub measurements: PathBuf,
    /// Validation measurement CSV (evaluated, not identified on).
    #[arg(long)]
    pub validate: Option<PathBuf>,
    /// Repeatability points CSV (cycle,x,y,z[,pose]).
    #[arg(long)]
    pub points: Option<PathBuf>,
    /// Also plan the next calibration (13 poses from 10,000 candidates).
    #[arg(long)]
    pub plan: bool,
    /// The HTML file to write.
    #[arg(long)]
    pub out: PathBuf,
}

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
    #[arg(long, allow_hyphen_values = true)]
    pub y: Option<String>,
    #[arg(long, allow_hyphen_values = true)]
    pub z: Option<String>,
    /// Grid along α, β, γ, MIN:MAX:STEP (rad); default the home orientation.
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<String>,
    #[arg(long, allow_hyphen_values = true)]
    pub beta: Option<String>,
    #[arg(long, allow_hyphen_values = true)]
    pub gamma: Option<String>,
    /// The table CSV to write.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn report(a: ReportArgs) -> Result<()> {
    use hexcal::analysis::clearance::{MapValue, Slice, clearance_map};
    use hexcal::calib::{CalibrationRun, IdentifyOptions, NamedData};
    use hexcal::report::{ReportInput, html};
    use std::sync::atomic::AtomicUsize;

    let doc = read_robot(&a.robot)?;
    let robot = &doc.robot;
    let data = crate::cli::read_measurements(&a.measurements, robot)?;
    let validation = match &a.validate {
        Some(p) => Some((
            p.display().to_string(),
            crate::cli::read_measurements(p, robot)?,
        )),
        None => None,
    };
    let points = match &a.points {
        Some(p) => {
            let rows = io::read_points(p)?;
            let grouped: Vec<(Option<PoseId>, nalgebra::Vector3<f64>)> =
                rows.iter().map(|r| (r.pose.clone(), r.point)).collect();
            Some((
                p.display().to_string(),
                repeatability_by_pose(&grouped).with_context(|| format!("{}", p.display()))?,
            ))
        }
        None => None,
    };
    let measurements = a.measurements.display().to_string();
    let run = CalibrationRun::run(
        robot,
        &a.robot.display().to_string(),
        NamedData {
            source: &measurements,
            measurements: &data,
        },
        validation.as_ref().map(|(source, v)| NamedData {
            source,
            measurements: v,
        }),
        &IdentifyOptions::default(),
        &mut |_, _| true,
    )?;
    if let Some(w) = run.validation_warning() {
        eprintln!("warning: {w}");
    }
    let model = ClearanceModel::default();
    let at = clearance_at(robot, &robot.home, &model)
        .with_context(|| format!("{}: clearance at home", a.robot.display()))?;
    let map = clearance_map(
        robot,
        &model,
        Slice::Height {
            z_mm: robot.home.position.z,
            half_mm: 40.0,
        },
        MapValue::WorstPosition,
        80,
        &AtomicUsize::new(0),
        &AtomicBool::new(false),
    )
    .with_context(|| format!("{}: clearance map", a.robot.display()))?;
    let planned = if a.plan {
        Some(
            plan(
                robot,
                &PlanOptions::default(),
                &AtomicBool::new(false),
                &|_, _| {},
            )
            .with_context(|| format!("{}: planning", a.robot.display()))?,
        )
    } else {
        None
    };
    let input = ReportInput {
        title: format!("Calibration of '{}'", robot.name),
        robot,
        robot_source: run.robot_source.clone(),
        measurements_source: run.calibration.source.clone(),
        before: &run.calibration.before,
        identification: Some(&run.identification),
        after: Some(&run.calibration.after),
        validation_source: run.validation.as_ref().map(|v| v.source.clone()),
        validation_before: run.validation.as_ref().map(|v| v.before.as_slice()),
        validation_after: run.validation.as_ref().map(|v| v.after.as_slice()),
        repeatability: points.as_ref().map(|(n, r)| (n.clone(), r.as_slice())),
        clearance: Some(&at),
        map: Some(&map),
        plan: planned.as_ref(),
    };
    io::write_atomic(&a.out, html(&input).as_bytes())?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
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

pub fn table(a: TableArgs) -> Result<()> {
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
        "wrote {} grid poses to {}{}",
        rows.len(),
        a.out.display(),
        if skipped > 0 {
            format!(" ({skipped} outside the stroke left out)")
        } else {
            String::new()
        }
    );
    Ok(())
}
