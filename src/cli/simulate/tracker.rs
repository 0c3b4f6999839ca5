//! The tracker experiment `hexcal simulate` writes when any tracker option is given
//! (`sim::tracker`): sessions with their own instrument frames, a point or frame target,
//! leg scale and quadratic errors and gross errors, with truth.toml holding what an
//! identification of every part is judged against and gross.csv the errors thrown.

use anyhow::{Context, Result};

use hexcal::calib::NoiseModel;
use hexcal::io;
use hexcal::measurement::{MeasuredKind, Measurement, PoseId};
use hexcal::model::Pose;
use hexcal::sim::tracker::{ToolChoice, TrackerExperiment, TrackerOptions};
use hexcal::sim::{self, SimOptions};

use super::super::values::{ToolRule, non_negative, parse_tool};
use super::flags::{SimulateArgs, leg_errors};

fn floats(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect())
}

/// `hexcal simulate` with any tracker option: [`hexcal::sim::tracker`].
pub(super) fn run(a: &SimulateArgs, doc: &io::RobotDocument, base: SimOptions) -> Result<()> {
    let points = a.tracker;
    let defaults = TrackerOptions::default();
    let position_noise = non_negative("--position-noise", a.position_noise.unwrap_or(a.cmm_noise))?;
    let angle_noise = match a.angle_noise {
        Some(r) => non_negative("--angle-noise", r)?,
        None => NoiseModel::default_angle_rad(&doc.robot, position_noise),
    };
    let mut sim = SimOptions {
        position_noise_mm: position_noise,
        angle_noise_rad: angle_noise,
        ..base
    };
    if a.noise_free {
        sim = sim.noise_free();
    }
    let (scale_error, quadratic_error) = leg_errors(a)?;
    let options = TrackerOptions {
        sim,
        target: if points {
            MeasuredKind::Point
        } else {
            MeasuredKind::Frame
        },
        sessions: a.sessions.unwrap_or(defaults.sessions),
        instrument_distance_mm: non_negative(
            "--instrument-distance",
            a.instrument_distance
                .unwrap_or(defaults.instrument_distance_mm),
        )?,
        tool: match &a.tool {
            None => ToolChoice::None,
            Some(t) => tool_choice(t, !points)?,
        },
        scale_error,
        quadratic_error,
        gross: a.gross.unwrap_or(0),
        gross_mm: non_negative("--gross-size", a.gross_size.unwrap_or(defaults.gross_mm))?,
    };
    let exp = sim::tracker::simulate_tracker_experiment(
        &doc.robot,
        options,
        a.seed,
        a.poses,
        a.validation_poses,
    )
    .with_context(|| format!("{}: simulation failed", a.robot.display()))?;
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("{}: cannot create the directory", a.out_dir.display()))?;
    let header = tracker_header(a, &exp);
    let m = a.out_dir.join("measurements.csv");
    let v = a.out_dir.join("validation.csv");
    let t = a.out_dir.join("truth.toml");
    let g = a.out_dir.join("gross.csv");
    let rows = |set: &[(Measurement, Pose)]| -> Vec<(Measurement, Option<Pose>)> {
        set.iter().map(|(m, p)| (m.clone(), Some(*p))).collect()
    };
    io::write_measurements(&m, &rows(&exp.calibration), &header)?;
    io::write_measurements(&v, &rows(&exp.validation), &header)?;

    let extra = truth_extra(doc, &exp, points);
    io::write_robot(&t, &exp.simulator.truth, &extra, &header)?;
    write_gross(&g, &exp)?;
    eprintln!(
        "wrote {} calibration poses ({} with gross errors) to {}, {} validation poses to {}, the true robot, frames and gross poses to {} and {}",
        exp.calibration.len(),
        exp.gross.len(),
        m.display(),
        exp.validation.len(),
        v.display(),
        t.display(),
        g.display()
    );
    Ok(())
}

/// What truth.toml holds besides the true robot: the clearance, the instrument's noise, the
/// gross poses and each session's true frame, for an identification to be judged against.
fn truth_extra(doc: &io::RobotDocument, exp: &TrackerExperiment, points: bool) -> toml::Table {
    let s = &exp.simulator;
    let mut extra = doc.extra.clone();
    extra.insert("simulated_leg_clearance_mm".into(), floats(&s.clearance));
    extra.insert(
        "simulated_instrument_noise_mm".into(),
        toml::Value::Float(exp.options.sim.position_noise_mm),
    );
    if !points {
        extra.insert(
            "simulated_instrument_angle_noise_rad".into(),
            toml::Value::Float(exp.options.sim.angle_noise_rad),
        );
    }
    extra.insert(
        "simulated_gross_poses".into(),
        toml::Value::Array(
            exp.gross
                .iter()
                .map(|e| match &e.id {
                    PoseId::Number(n) => toml::Value::Integer(*n),
                    PoseId::Text(t) => toml::Value::String(t.clone()),
                })
                .collect(),
        ),
    );
    if !exp.frames.is_empty() {
        let frames: toml::Table = exp
            .frames
            .frames
            .iter()
            .map(|(name, f)| (name.clone(), floats(&f.to_array())))
            .collect();
        extra.insert(
            "simulated_meas_from_base".into(),
            toml::Value::Table(frames),
        );
    }
    extra
}

/// gross.csv: the gross error added to each such pose, in the instrument's frame.
fn write_gross(g: &std::path::Path, exp: &TrackerExperiment) -> Result<()> {
    let mut csv = String::from(
        "# gross errors added to the measured positions, in the instrument's frame (mm)\npose,session,dx,dy,dz\n",
    );
    for e in &exp.gross {
        csv.push_str(&format!(
            "{},{},{},{},{}\n",
            e.id, e.session, e.offset.x, e.offset.y, e.offset.z
        ));
    }
    io::write_atomic(g, csv.as_bytes())?;
    Ok(())
}

/// `--tool` of a tracker experiment: a point, a frame where frames are measured, or
/// `random`.
fn tool_choice(s: &str, frames: bool) -> Result<ToolChoice> {
    if s.trim() == "random" {
        return Ok(ToolChoice::Random);
    }
    let rule = ToolRule {
        expected: "x,y,z (mm), x,y,z,alpha,beta,gamma (mm, rad) or random",
        no_frame: (!frames).then_some(
            "a point target (--tracker) has no orientation; expected x,y,z, found six numbers in '{s}'",
        ),
    };
    Ok(ToolChoice::Given(parse_tool(s, &rule)?))
}

/// The comment at the head of each file a tracker experiment writes.
fn tracker_header(a: &SimulateArgs, exp: &TrackerExperiment) -> String {
    let o = exp.options;
    let s = &exp.simulator;
    let clearance: Vec<String> = s
        .clearance
        .iter()
        .map(|c| format!("{:.2}", c * 1e3))
        .collect();
    let instrument = match o.sessions {
        0 => "measured in the base frame".to_string(),
        1 => format!(
            "one session, the instrument {} mm away in its own frame",
            o.instrument_distance_mm
        ),
        n => format!(
            "{n} sessions (session column), each with the instrument {} mm away in its own frame",
            o.instrument_distance_mm
        ),
    };
    let tool = match &s.truth.tool {
        None => "the platform origin".to_string(),
        Some(t) => format!(
            "tool [{}] in the platform frame",
            t.to_vec()
                .iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let (target, seen) = match o.target {
        MeasuredKind::Point => (
            format!(
                "a point target at {tool}, position noise σ {} mm",
                o.sim.position_noise_mm
            ),
            "x, y, z the measured point",
        ),
        MeasuredKind::Frame => (
            format!(
                "a frame target at {tool}, position noise σ {} mm, angle noise σ {} rad",
                o.sim.position_noise_mm, o.sim.angle_noise_rad
            ),
            "x..r33 the measured frame",
        ),
    };
    let mut h = format!(
        "Simulated by hexcal {} from {} with seed {}: a tracker experiment\n\
         joint errors σ {} mm (no rigid motion of base or platform joints), leg offset errors σ {} mm, \
         leg scale errors σ {}, leg quadratic errors σ {} 1/mm, leg clearance δ {} µm\n\
         {instrument}; {target}\n",
        env!("CARGO_PKG_VERSION"),
        a.robot.display(),
        a.seed,
        o.sim.joint_error_mm,
        o.sim.offset_error_mm,
        o.scale_error,
        o.quadratic_error,
        clearance.join(" / "),
    );
    if o.gross > 0 {
        h.push_str(&format!(
            "{} calibration poses have gross position errors of {} mm (which: gross.csv, truth.toml)\n",
            o.gross, o.gross_mm
        ));
    }
    h.push_str(&format!(
        "units: mm and rad; l1..l6 are the commanded leg lengths, {seen} in the instrument's frame; \
         truth.toml holds the true robot, each session's meas_from_base and the gross poses"
    ));
    h
}
