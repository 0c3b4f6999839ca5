//! `hexcal simulate`: a synthetic robot with joint errors and a CMM experiment on it
//! (measurements.csv, validation.csv, truth.toml), and on request the probed features and a
//! repeatability run, so every other subcommand can be tried without a machine. The true
//! robot is written with the clearance it was simulated with, to judge an identification.
//!
//! Any of the tracker options makes a tracker experiment instead (`sim::tracker`): sessions
//! with their own instrument frames, a point or frame target on the platform, leg scale and
//! quadratic errors, gross errors. Its truth.toml also holds each session's true frame and
//! the gross poses, and gross.csv says how far each was thrown, so that an identification
//! of every part can be judged. Without those options nothing written changes.
//!
//! `--serve-ippdme PORT` makes the same true robot a simulated CMM instead (docs/FORMATS.md,
//! "Live measurement"): truth.toml is written as without it, then an I++ DME 1.4 server
//! (`ippdme::server`) answers on 127.0.0.1:PORT over `sim::cmm_world`, the plates standing
//! where the true robot puts them for the legs in the `--robot-state` file, read at every
//! `PtMeas`.

use std::net::TcpListener;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;

use hexcal::calib::NoiseModel;
use hexcal::cmm::probing::ProbeSetup;
use hexcal::io;
use hexcal::ippdme::server::Server;
use hexcal::measurement::MeasuredKind;
use hexcal::measurement::{Measurement, PoseId};
use hexcal::model::Tool;
use hexcal::model::{LEGS, Pose};
use hexcal::sim::cmm_world::CmmWorld;
use hexcal::sim::tracker::{ToolChoice, TrackerExperiment, TrackerOptions};
use hexcal::sim::{self, SimOptions, Simulator};

use super::common::{parse_range, read_robot};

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
    #[arg(long, default_value_t = SimOptions::default().cmm_position_mm, value_name = "MM")]
    pub cmm_noise: f64,
    /// No clearance and no CMM noise.
    #[arg(long)]
    pub noise_free: bool,
    /// Also write the probed features (features.csv, features.dmo and features.qif with site labels and
    /// labels.toml), with the robot on its side in machine coordinates, and plan.csv.
    #[arg(long, conflicts_with_all = TRACKER_FLAGS)]
    pub features: bool,
    /// With --features: write the DMIS and QIF files in inches.
    #[arg(long, requires = "features")]
    pub inch: bool,
    /// Also write repeatability.csv: CYCLES repeated moves to home and to the first two
    /// calibration targets, measured on the CMM (the paper ran 475).
    #[arg(long, value_name = "CYCLES", conflicts_with_all = TRACKER_FLAGS)]
    pub repeatability: Option<usize>,
    /// Tracker experiment: the instrument sees one point on the platform (a reflector or
    /// marker), written as x, y, z only. Without it a tracker experiment measures frames.
    #[arg(long)]
    pub tracker: bool,
    /// Tracker experiment: N placements of the instrument (a session column when N > 1),
    /// each with its own random frame; 0 measures in the base frame. Default 1.
    #[arg(long, value_name = "N")]
    pub sessions: Option<usize>,
    /// Tracker experiment: distance of the instrument from the base origin (mm).
    #[arg(long, value_name = "MM")]
    pub instrument_distance: Option<f64>,
    /// Tracker experiment: the target in the platform frame, x,y,z (or
    /// x,y,z,alpha,beta,gamma for frames), or `random`. Default: the platform origin.
    #[arg(long, value_name = "X,Y,Z|random", allow_hyphen_values = true)]
    pub tool: Option<String>,
    /// Tracker experiment or --serve-ippdme: standard deviation of each leg's scale error,
    /// a fraction (0.0005) or in ppm (500ppm).
    #[arg(long, value_name = "S")]
    pub scale_error: Option<String>,
    /// Tracker experiment or --serve-ippdme: standard deviation of each leg's quadratic
    /// error (1/mm).
    #[arg(long, value_name = "Q")]
    pub quadratic_error: Option<f64>,
    /// Tracker experiment: N calibration poses with a gross position error (an occluded
    /// marker), listed in gross.csv and truth.toml.
    #[arg(long, value_name = "N")]
    pub gross: Option<usize>,
    /// Tracker experiment: size of each gross error (mm). Default 2.
    #[arg(long, value_name = "MM")]
    pub gross_size: Option<f64>,
    /// Tracker experiment: the instrument's position noise, standard deviation per axis
    /// (mm). Default: --cmm-noise.
    #[arg(long, value_name = "MM")]
    pub position_noise: Option<f64>,
    /// Tracker experiment measuring frames: the instrument's orientation noise per axis
    /// (rad). Default: the position noise over the platform joint radius.
    #[arg(long, value_name = "RAD")]
    pub angle_noise: Option<f64>,
    /// Write truth.toml, then serve a simulated CMM over I++ DME 1.4 on 127.0.0.1:PORT
    /// (0: a free port, printed) until killed: PtMeas touches the true plates where the
    /// true robot stands for the legs in --robot-state, with the CMM noise.
    #[arg(
        long,
        value_name = "PORT",
        requires = "robot_state",
        conflicts_with_all = SERVE_CONFLICTS
    )]
    pub serve_ippdme: Option<u16>,
    /// With --serve-ippdme: the robot-state file, one line l1,l2,l3,l4,l5,l6 (mm) that a
    /// move command writes, read at every PtMeas; home legs while it does not exist.
    #[arg(long, value_name = "FILE", requires = "serve_ippdme")]
    pub robot_state: Option<PathBuf>,
    /// With --serve-ippdme: the probe set-up TOML (where the base stands in the machine,
    /// the plates' holes and radii); the defaults without it.
    #[arg(long, value_name = "S.toml", requires = "serve_ippdme")]
    pub setup: Option<PathBuf>,
}

/// What --serve-ippdme leaves no room for: a tracker experiment, and the files of a CMM
/// experiment besides truth.toml.
const SERVE_CONFLICTS: [&str; 10] = [
    "tracker",
    "sessions",
    "instrument_distance",
    "tool",
    "gross",
    "gross_size",
    "position_noise",
    "angle_noise",
    "features",
    "repeatability",
];

/// The options that make a tracker experiment.
const TRACKER_FLAGS: [&str; 10] = [
    "tracker",
    "sessions",
    "instrument_distance",
    "tool",
    "scale_error",
    "quadratic_error",
    "gross",
    "gross_size",
    "position_noise",
    "angle_noise",
];

impl SimulateArgs {
    fn is_tracker(&self) -> bool {
        self.tracker
            || self.sessions.is_some()
            || self.instrument_distance.is_some()
            || self.tool.is_some()
            // A served CMM takes leg errors too; only without it do they make a tracker.
            || (self.serve_ippdme.is_none()
                && (self.scale_error.is_some() || self.quadratic_error.is_some()))
            || self.gross.is_some()
            || self.gross_size.is_some()
            || self.position_noise.is_some()
            || self.angle_noise.is_some()
    }
}

pub fn run(a: SimulateArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let mut options = SimOptions {
        joint_error_mm: a.joint_error,
        offset_error_mm: a.offset_error,
        clearance_mm: parse_range("--clearance", &a.clearance)?,
        cmm_position_mm: a.cmm_noise,
        cmm_angle_rad: NoiseModel::default_angle_rad(&doc.robot, a.cmm_noise),
        ..Default::default()
    };
    if a.is_tracker() {
        return run_tracker(&a, &doc, options);
    }
    if a.noise_free {
        options = options.noise_free();
    }
    if let Some(port) = a.serve_ippdme {
        return serve_ippdme(&a, &doc, options, port);
    }
    let exp = sim::simulate_experiment(&doc.robot, options, a.seed, a.poses, a.validation_poses)
        .with_context(|| format!("{}: simulation failed", a.robot.display()))?;
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("{}: cannot create the directory", a.out_dir.display()))?;
    let header = cmm_header(&a, &exp.simulator, &options);
    let m = a.out_dir.join("measurements.csv");
    let v = a.out_dir.join("validation.csv");
    let rows = |set: &[(Measurement, Pose)]| -> Vec<(Measurement, Option<Pose>)> {
        set.iter().map(|(m, p)| (m.clone(), Some(*p))).collect()
    };
    io::write_measurements(&m, &rows(&exp.calibration), &header)?;
    io::write_measurements(&v, &rows(&exp.validation), &header)?;
    let t = write_truth(&a, &doc, &exp.simulator, &header)?;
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
        let probed = sf::probe(&data, &ProbeSetup::default());
        let f = a.out_dir.join("features.csv");
        let d = a.out_dir.join("features.dmo");
        let q = a.out_dir.join("features.qif");
        let l = a.out_dir.join("labels.toml");
        let p = a.out_dir.join("plan.csv");
        io::write_atomic(&f, io::features::features_to_csv(&probed).as_bytes())?;
        io::write_atomic(&d, sf::to_dmis(&probed, a.inch).as_bytes())?;
        io::write_atomic(&q, sf::to_qif(&probed, a.inch).as_bytes())?;
        io::write_atomic(&l, sf::SITE_LABEL_MAP.as_bytes())?;
        let plan: Vec<(PoseId, [f64; LEGS])> = data
            .iter()
            .map(|m| (m.id.clone(), m.commanded_legs))
            .collect();
        io::write_legs(&p, &plan)?;
        eprintln!(
            "wrote {} probed features to {}, {} and {} ({}), the label map {} and the plan {}",
            probed.len(),
            f.display(),
            d.display(),
            q.display(),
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

/// The comment at the head of each file a CMM experiment writes.
fn cmm_header(a: &SimulateArgs, s: &Simulator, options: &SimOptions) -> String {
    let clearance: Vec<String> = s
        .clearance
        .iter()
        .map(|c| format!("{:.2}", c * 1e3))
        .collect();
    format!(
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
    )
}

/// truth.toml: the true robot with the clearance it was simulated with.
fn write_truth(
    a: &SimulateArgs,
    doc: &io::RobotDocument,
    s: &Simulator,
    header: &str,
) -> Result<PathBuf> {
    let t = a.out_dir.join("truth.toml");
    let mut extra = doc.extra.clone();
    extra.insert(
        "simulated_leg_clearance_mm".into(),
        toml::Value::Array(s.clearance.iter().map(|c| toml::Value::Float(*c)).collect()),
    );
    io::write_robot(&t, &s.truth, &extra, header)?;
    Ok(t)
}

/// `--serve-ippdme`: truth.toml as without it (the true robot is drawn first, from the
/// same seed and options), then the simulated CMM until the process is killed.
fn serve_ippdme(
    a: &SimulateArgs,
    doc: &io::RobotDocument,
    options: SimOptions,
    port: u16,
) -> Result<()> {
    let Some(state) = a.robot_state.clone() else {
        bail!("--serve-ippdme needs --robot-state FILE (the legs a move command writes)");
    };
    let setup = match &a.setup {
        Some(p) => io::live::read_probe_setup(p)?,
        None => ProbeSetup::default(),
    };
    // A state file that is there already must be readable now, not at the first PtMeas.
    if state.exists() {
        io::live::read_robot_state(&state)?;
    }
    let mut simulator = Simulator::new(&doc.robot, options, a.seed)
        .with_context(|| format!("{}: simulation failed", a.robot.display()))?;
    let (scale, quadratic) = leg_errors(a)?;
    simulator
        .draw_leg_errors(scale, quadratic)
        .with_context(|| format!("{}: simulation failed", a.robot.display()))?;
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("{}: cannot create the directory", a.out_dir.display()))?;
    let header = cmm_header(a, &simulator, &options);
    let t = write_truth(a, doc, &simulator, &header)?;
    let listener = TcpListener::bind(("127.0.0.1", port))
        .with_context(|| format!("--serve-ippdme: cannot listen on 127.0.0.1:{port}"))?;
    let addr = listener
        .local_addr()
        .context("--serve-ippdme: the listening socket has no address")?;
    let world = CmmWorld::new(simulator, &setup, state_reader(state.clone()), a.seed);
    eprintln!(
        "simulated CMM listening on {addr} (I++ DME 1.4; robot state {}; true robot in {}); stop it with Ctrl-C",
        state.display(),
        t.display()
    );
    Server::new(world)
        .serve(&listener)
        .with_context(|| format!("--serve-ippdme: accepting on {addr} failed"))?;
    Ok(())
}

/// `--scale-error` and `--quadratic-error` (none given: 0).
fn leg_errors(a: &SimulateArgs) -> Result<(f64, f64)> {
    let scale = match &a.scale_error {
        None => 0.0,
        Some(s) => parse_scale(s)?,
    };
    let quadratic = non_negative("--quadratic-error", a.quadratic_error.unwrap_or(0.0))?;
    Ok((scale, quadratic))
}

/// The commanded legs from the robot-state file, read at each call: none while the file
/// does not exist (the robot stands at home), the reader's message when it is bad.
fn state_reader(
    path: PathBuf,
) -> impl FnMut() -> std::result::Result<Option<[f64; LEGS]>, String> + Send {
    move || {
        if !Path::new(&path).exists() {
            return Ok(None);
        }
        io::live::read_robot_state(&path)
            .map(Some)
            .map_err(|e| e.to_string())
    }
}

fn non_negative(flag: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v >= 0.0) {
        bail!("{flag}: expected a finite, non-negative number, found {v}");
    }
    Ok(v)
}

/// A fraction (`0.0005`) or parts per million (`500ppm`).
fn parse_scale(s: &str) -> Result<f64> {
    let t = s.trim();
    let (number, factor) = match t.strip_suffix("ppm") {
        Some(n) => (n.trim(), 1e-6),
        None => (t, 1.0),
    };
    match number.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v * factor),
        _ => bail!(
            "--scale-error: expected a non-negative fraction (0.0005) or ppm (500ppm), found '{s}'"
        ),
    }
}

/// `x,y,z`, `x,y,z,alpha,beta,gamma` (frames only) or `random`.
fn parse_tool(s: &str, frames: bool) -> Result<ToolChoice> {
    if s.trim() == "random" {
        return Ok(ToolChoice::Random);
    }
    let mut v = Vec::new();
    for (k, p) in s.split(',').map(str::trim).enumerate() {
        match p.parse::<f64>() {
            Ok(x) if x.is_finite() => v.push(x),
            _ => bail!(
                "--tool: value {} ('{p}') is not a finite number; expected x,y,z, x,y,z,alpha,beta,gamma (mm, rad) or random",
                k + 1
            ),
        }
    }
    match v.len() {
        3 => Ok(ToolChoice::Given(Tool::Point(nalgebra::Vector3::new(
            v[0], v[1], v[2],
        )))),
        6 if frames => Ok(ToolChoice::Given(Tool::Frame(Pose::from_array(
            std::array::from_fn(|i| v[i]),
        )))),
        6 => bail!(
            "--tool: a point target (--tracker) has no orientation; expected x,y,z, found six numbers in '{s}'"
        ),
        n => bail!(
            "--tool: expected x,y,z (mm), x,y,z,alpha,beta,gamma (mm, rad) or random, found {n} numbers in '{s}'"
        ),
    }
}

fn floats(v: &[f64]) -> toml::Value {
    toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect())
}

/// `hexcal simulate` with any tracker option: [`hexcal::sim::tracker`].
fn run_tracker(a: &SimulateArgs, doc: &io::RobotDocument, base: SimOptions) -> Result<()> {
    let points = a.tracker;
    let defaults = TrackerOptions::default();
    let position_noise = non_negative("--position-noise", a.position_noise.unwrap_or(a.cmm_noise))?;
    let angle_noise = match a.angle_noise {
        Some(r) => non_negative("--angle-noise", r)?,
        None => NoiseModel::default_angle_rad(&doc.robot, position_noise),
    };
    let mut sim = SimOptions {
        cmm_position_mm: position_noise,
        cmm_angle_rad: angle_noise,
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
            Some(t) => parse_tool(t, !points)?,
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

    let s = &exp.simulator;
    let mut extra = doc.extra.clone();
    extra.insert("simulated_leg_clearance_mm".into(), floats(&s.clearance));
    extra.insert(
        "simulated_instrument_noise_mm".into(),
        toml::Value::Float(options.sim.cmm_position_mm),
    );
    if !points {
        extra.insert(
            "simulated_instrument_angle_noise_rad".into(),
            toml::Value::Float(options.sim.cmm_angle_rad),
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
    io::write_robot(&t, &s.truth, &extra, &header)?;

    let mut csv = String::from(
        "# gross errors added to the measured positions, in the instrument's frame (mm)\npose,session,dx,dy,dz\n",
    );
    for e in &exp.gross {
        csv.push_str(&format!(
            "{},{},{},{},{}\n",
            e.id, e.session, e.offset.x, e.offset.y, e.offset.z
        ));
    }
    io::write_atomic(&g, csv.as_bytes())?;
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
                o.sim.cmm_position_mm
            ),
            "x, y, z the measured point",
        ),
        MeasuredKind::Frame => (
            format!(
                "a frame target at {tool}, position noise σ {} mm, angle noise σ {} rad",
                o.sim.cmm_position_mm, o.sim.cmm_angle_rad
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
