//! `hexcal plan`: calibration poses chosen D-optimally from random candidates inside the
//! leg limits, written as targets (and legs), with the predicted quality of the design next
//! to a random one of the same size so the gain of planning is visible.
//!
//! `--instrument`, `--sessions`, `--model`, `--tool` and `--noise` plan for any instrument
//! (docs/FORMATS.md, "Planning for any instrument"); without them the plan is the paper's CMM
//! set-up and everything written is as it always was.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;

use hexcal::analysis::plan::{
    CandidateBox, Instrument, Plan, PlanOptions, PlanSetup, instrument_noise, plan,
};
use hexcal::calib::ModelParts;
use hexcal::io::analysis::{PlanJson, write_json};
use hexcal::io::{self};
use hexcal::measurement::PoseId;
use hexcal::model::{LEGS, Pose, Robot, Tool};
use hexcal::present::analyses;

use super::common::{fixed_table, print_stdout, read_robot};
use super::values::{ToolRule, parse_tool};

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
    /// Targets CSV to write (pose,x,y,z,alpha,beta,gamma, and session with --sessions 2 or
    /// more).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the commanded legs of the targets (pose,l1..l6) for the robot's controller.
    #[arg(long, value_name = "LEGS.csv")]
    pub legs_out: Option<PathBuf>,
    /// Number of candidate poses drawn from the workspace box.
    #[arg(long, default_value_t = 10_000, value_name = "N")]
    pub candidates: usize,
    /// The box around home the candidates are drawn from: half-widths in x and y, in z
    /// (mm), the largest tilt |α|, |β| and yaw |γ| (degrees). Default 40,40,26,46, cut to
    /// the stroke; a smaller box for a controller given poses, whose straight moves between
    /// far poses can leave the stroke.
    #[arg(long = "box", value_name = "XY,Z,TILT,YAW", value_parser = parse_box)]
    pub region: Option<CandidateBox>,
    /// Write the plan and its predicted quality as JSON.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// What measures the poses: cmm (platform frames in the base frame, the paper's set-up),
    /// points (a laser tracker's reflector) or frames (motion capture), the last two each
    /// in the instrument's own frame.
    #[arg(long, default_value = "cmm", value_name = "cmm|points|frames", value_parser = parse_instrument)]
    pub instrument: Instrument,
    /// Placements of the instrument, each with its own frame (points or frames only); pose
    /// k is measured in session k mod N. Default 1.
    #[arg(long, value_name = "N")]
    pub sessions: Option<usize>,
    /// The parts to be identified, as identify's --model: joints[,scale][,quadratic]
    /// [,base-frame][,tool]. Default joints, and joints,base-frame,tool for points and
    /// frames.
    #[arg(long, value_name = "PARTS")]
    pub model: Option<String>,
    /// Where the measured target sits on the platform, x,y,z (mm; for frames also
    /// x,y,z,alpha,beta,gamma with rad). Default: the robot file's tool for points and
    /// frames, else the platform frame's origin.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub tool: Option<String>,
    #[arg(
        long,
        visible_alias = "cmm-noise",
        value_name = "MM",
        allow_hyphen_values = true,
        help = noise_help()
    )]
    pub noise: Option<f64>,
}

/// `--noise`'s help, with the defaults the library chooses.
fn noise_help() -> String {
    format!(
        "The instrument's noise, σ per axis (mm), as identify's --cmm-noise. Default {} for cmm, {} otherwise",
        Instrument::Cmm.default_noise_mm(),
        Instrument::Points.default_noise_mm()
    )
}

/// `--box`: four non-negative numbers, mm and degrees.
fn parse_box(s: &str) -> Result<CandidateBox> {
    let v: Vec<f64> = s
        .split(',')
        .map(|w| w.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow!("expected XY,Z,TILT,YAW (mm, mm, °, °), found '{s}'"))?;
    let [xy, z, tilt, yaw] = v[..] else {
        bail!(
            "expected four numbers XY,Z,TILT,YAW (mm, mm, °, °), found {} in '{s}'",
            v.len()
        );
    };
    if let Some(bad) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
        bail!("each half-width must be a finite, non-negative number, found {bad}");
    }
    Ok(CandidateBox {
        xy_mm: xy,
        z_mm: z,
        tilt_rad: tilt.to_radians(),
        yaw_rad: yaw.to_radians(),
        ..CandidateBox::default()
    })
}

fn parse_instrument(s: &str) -> Result<Instrument> {
    Instrument::parse(s).ok_or_else(|| anyhow!("expected cmm, points or frames, found '{s}'"))
}

/// `--tool`: three numbers, or six for an instrument that measures frames.
fn tool(s: &str, instrument: Instrument) -> Result<Tool> {
    let rule = ToolRule {
        expected: "x,y,z (mm)",
        no_frame: (instrument != Instrument::Frames).then_some(
            "six numbers give a frame, which only --instrument frames measures; expected x,y,z (mm), found '{s}'",
        ),
    };
    parse_tool(s, &rule)
}

/// The set-up the flags describe, checked flag by flag.
fn setup_from(a: &PlanArgs, robot: &Robot) -> Result<PlanSetup> {
    let instrument = a.instrument;
    let own_frame = instrument.has_own_frame();
    let sessions = match a.sessions {
        None => 1,
        Some(_) if !own_frame => bail!(
            "--sessions: a CMM measures in the base frame; sessions are for --instrument points or frames"
        ),
        Some(0) => bail!("--sessions: at least 1 (one placement of the instrument)"),
        Some(n) => n,
    };
    let parts = match &a.model {
        None => instrument.default_parts(),
        Some(s) => ModelParts::parse(s).map_err(|e| anyhow::anyhow!("--model: {e}"))?,
    };
    if parts.base_frame && !own_frame {
        bail!(
            "--model: base-frame needs --instrument points or frames (a CMM measures in the base frame)"
        );
    }
    let tool = match &a.tool {
        Some(s) => Some(tool(s, instrument)?),
        // The paper's CMM measures the platform frame itself, whatever the robot file says.
        None if own_frame => robot.tool,
        None => None,
    };
    Ok(PlanSetup {
        instrument,
        sessions,
        parts,
        tool,
    })
}

/// The table of the design's quality, as it always was, and for any other set-up a line on
/// the set-up before it and the other parts' σ after it.
fn summary(p: &Plan, check_poses: usize) -> String {
    let mut out = String::new();
    let paper = p.setup.is_paper();
    if !paper {
        let _ = writeln!(out, "{}", analyses::plan_setup(p));
    }
    let quality =
        analyses::plan_quality(p).only(&["log det F", "max σ", "predicted worst", "predicted rms"]);
    fixed_table(&mut out, &quality.short_names(), &[10, 12, 16, 18], false);
    if paper {
        return out;
    }
    if let Some(parts) = analyses::plan_parts(p) {
        fixed_table(&mut out, &parts, &[34, 12], false);
    }
    let _ = writeln!(
        out,
        "max σ: of the 42 joint parameters; pred.: 1σ of the target's position as the identified model predicts it {}, over {check_poses} other poses",
        if p.setup.parts.base_frame {
            "in the session's frame"
        } else {
            "in the base frame"
        }
    );
    out
}

pub fn run(a: PlanArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let robot = doc.robot;
    let setup = setup_from(&a, &robot)?;
    let noise_mm = a.noise.unwrap_or_else(|| a.instrument.default_noise_mm());
    if !(noise_mm.is_finite() && noise_mm > 0.0) {
        bail!(
            "--noise: the instrument's σ per axis must be a positive number of mm, found {noise_mm}"
        );
    }
    let options = PlanOptions {
        poses: a.poses,
        candidates: a.candidates,
        seed: a.seed,
        noise: instrument_noise(a.instrument, noise_mm, &robot),
        setup,
        region: a.region.unwrap_or_default(),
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
    print_stdout(&summary(&p, options.check_poses));
    let targets: Vec<(PoseId, Pose)> = p
        .targets
        .iter()
        .enumerate()
        .map(|(i, t)| (PoseId::from(i + 1), *t))
        .collect();
    if setup.sessions > 1 {
        let rows: Vec<(PoseId, Pose, String)> = targets
            .iter()
            .zip(&p.sessions)
            .map(|((id, t), s)| (id.clone(), *t, s.clone()))
            .collect();
        io::write_session_targets(&a.out, &rows)?;
    } else {
        io::write_targets(&a.out, &targets)?;
    }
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
