//! `hexcal measure`: a calibration measured live on a CMM over I++ DME (docs/FORMATS.md,
//! "Live measurement"). A thin loop over `hexcal::measure`: the move before each pose (a
//! command, or a prompt and Enter), one progress line per pose, and both files written after
//! each pose, so an interrupted run keeps every pose it finished and `--resume` goes on.

use std::io::BufRead as _;
use std::path::PathBuf;

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;

use hexcal::cmm::probing::ProbeSetup;
use hexcal::io;
use hexcal::measure::moves::MoveTemplate;
use hexcal::measure::plan::{PlannedPose, check_plan, check_straight_moves, plan_of_rows};
use hexcal::measure::record::{LiveRecord, RecordedPose};
use hexcal::measure::{
    DEFAULT_TIMEOUT_S, LiveEvent, LiveSession, PoseOutcome, not_probes_words, reply_timeout,
};

use super::common::read_robot;

#[derive(Args, Debug)]
pub struct MeasureArgs {
    /// Robot file: predicts where the platform is (nominal, or a calibrated robot).
    #[arg(long)]
    pub robot: PathBuf,
    /// Plan CSV: pose and l1..l6 (or cmd_x..cmd_gamma), as for `frames`.
    #[arg(long)]
    pub plan: PathBuf,
    /// The CMM's I++ DME server.
    #[arg(long, value_name = "HOST:PORT")]
    pub cmm: String,
    /// Measurement CSV to write, pose by pose.
    #[arg(long, value_name = "M.csv")]
    pub out: PathBuf,
    /// Features CSV to write beside it (the base with pose = base, then each pose's).
    #[arg(long, value_name = "F.csv")]
    pub features: Option<PathBuf>,
    /// Probe set-up (TOML): where the robot stands and how the plates are probed.
    #[arg(long, value_name = "S.toml")]
    pub setup: Option<PathBuf>,
    // The help is made from the code's list of the tools the default probe skips.
    #[arg(long, value_name = "NAME", help = tool_help())]
    pub tool: Option<String>,
    /// Run before each pose through `sh -c`, with {pose} and {l1} … {l6} (and for a plan of
    /// target poses {x} {y} {z} mm, {a} {b} {c} degrees) each replaced by one quoted word,
    /// and the same values in HEXCAL_POSE, HEXCAL_L1 … ; without it, a prompt asks you to
    /// move the robot and press Enter.
    #[arg(long, value_name = "CMD")]
    pub move_command: Option<String>,
    /// Keep M and F and measure the poses of the plan not yet in M.
    #[arg(long)]
    pub resume: bool,
    /// Longest wait for one command's reply (s, at most a day).
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_TIMEOUT_S)]
    pub timeout: f64,
}

/// `--tool`'s help, with the tools the default probe skips as the code has them.
fn tool_help() -> String {
    format!(
        "Tool to probe with (default: the first that EnumTools lists other than {})",
        not_probes_words()
    )
}

fn move_robot(template: Option<&MoveTemplate>, pose: &PlannedPose) -> Result<()> {
    let id = &pose.id;
    match template {
        Some(template) => {
            template
                .run(&pose.move_values(), &|| false)
                .map_err(|e| anyhow!("pose {id}: {e}"))?;
        }
        None => {
            eprint!(
                "move the robot to pose {id} (legs {} mm) and press Enter: ",
                pose.legs.map(|l| format!("{l:.3}")).join(", ")
            );
            let mut answer = String::new();
            let n = std::io::stdin()
                .lock()
                .read_line(&mut answer)
                .with_context(|| format!("pose {id}: reading Enter from the terminal"))?;
            if n == 0 {
                bail!(
                    "pose {id}: standard input is closed; the poses measured so far are kept (give --move-command to move the robot by a command)"
                );
            }
        }
    }
    Ok(())
}

pub fn run(a: MeasureArgs) -> Result<()> {
    let timeout = reply_timeout(a.timeout).map_err(|e| anyhow!("--timeout: {e}"))?;
    let doc = read_robot(&a.robot)?;
    let robot = doc.robot;
    let plan = plan_of_rows(io::read_plan_rows(&a.plan)?, &robot);
    let setup = match &a.setup {
        Some(p) => io::live::read_probe_setup(p)?,
        None => ProbeSetup::default(),
    };
    // Nothing moves before the whole plan and the command that moves it are checked.
    let targets = plan.iter().any(|p| p.target.is_some());
    let template = a
        .move_command
        .as_deref()
        .map(|t| MoveTemplate::parse(t, targets))
        .transpose()?;
    check_plan(&a.plan.display().to_string(), &plan, &robot, &setup)?;
    if template.as_ref().is_some_and(MoveTemplate::commands_pose) {
        check_straight_moves(&a.plan.display().to_string(), &plan, &robot)?;
    }
    // Nothing already saved is overwritten without --resume.
    if !a.resume {
        for p in std::iter::once(&a.out).chain(a.features.iter()) {
            if p.exists() {
                bail!(
                    "{}: exists; --resume measures the poses it lacks, or choose another file",
                    p.display()
                );
            }
        }
    }
    let up = setup.mcs_from_base().fixed_view::<3, 1>(0, 2).into_owned();
    let mut record = if a.resume {
        LiveRecord::resume(&a.out, a.features.as_deref(), &robot, &up)?
    } else {
        LiveRecord::default()
    };
    let todo: Vec<&PlannedPose> = plan.iter().filter(|p| !record.is_done(&p.id)).collect();
    if a.resume {
        eprintln!(
            "resuming: {} of {} poses in {}, {} to measure{}",
            record.poses.len(),
            plan.len(),
            a.out.display(),
            todo.len(),
            if record.base.is_some() {
                ", the base from the features file"
            } else {
                ""
            }
        );
    }
    let comment = format!(
        "Measured live by hexcal {} on {} (I++ DME)",
        env!("CARGO_PKG_VERSION"),
        a.cmm
    );
    let mut session = LiveSession::open(&a.cmm, a.tool.as_deref(), setup, timeout)?;
    eprintln!("connected to {}", session.info.describe());
    let outcome = measure_all(
        &a,
        template.as_ref(),
        &mut session,
        &mut record,
        &todo,
        &robot,
        &comment,
    );
    match outcome {
        Ok(left_out) => {
            session.close().context("ending the session")?;
            eprintln!(
                "measured {} of {} poses into {}",
                record.poses.len(),
                plan.len(),
                a.out.display()
            );
            if !left_out.is_empty() {
                bail!(
                    "{} left out ({}); --resume measures them again",
                    if left_out.len() == 1 {
                        "1 pose was".to_string()
                    } else {
                        format!("{} poses were", left_out.len())
                    },
                    left_out.join("; ")
                );
            }
            Ok(())
        }
        Err(e) => {
            if let Some(live) = e.downcast_ref::<hexcal::measure::LiveError>() {
                session.close_after(live);
            } else {
                let _ = session.close();
            }
            Err(e.context(format!(
                "{} of {} poses measured and kept in {}",
                record.poses.len(),
                plan.len(),
                a.out.display()
            )))
        }
    }
}

fn measure_all(
    a: &MeasureArgs,
    template: Option<&MoveTemplate>,
    session: &mut LiveSession,
    record: &mut LiveRecord,
    todo: &[&PlannedPose],
    robot: &hexcal::model::Robot,
    comment: &str,
) -> Result<Vec<String>> {
    let mut on_event = |e: &LiveEvent| {
        if let Some(line) = e.describe() {
            eprintln!("{line}");
        }
    };
    match record.base.clone() {
        Some(base) => session.set_base(base),
        None => {
            let base = session.measure_base(&mut on_event)?;
            eprintln!("base: {}", base.describe());
            record.base = Some(base.clone());
            record.write(&a.out, a.features.as_deref(), comment)?;
        }
    }
    let mut left_out = Vec::new();
    let total = todo.len();
    for (k, pose) in todo.iter().enumerate() {
        let id = &pose.id;
        move_robot(template, pose)?;
        let outcome = session.measure_pose(id, &pose.legs, robot, &mut on_event)?;
        match &outcome {
            PoseOutcome::Measured(p) => {
                record.poses.push(RecordedPose {
                    target: pose.target,
                    ..RecordedPose::from(p.as_ref())
                });
                record
                    .write(&a.out, a.features.as_deref(), comment)
                    .map_err(|e| anyhow!(e))
                    .with_context(|| format!("pose {id}: writing the measured pose"))?;
            }
            PoseOutcome::LeftOut { id, reason } => left_out.push(format!("pose {id}: {reason}")),
        }
        eprintln!("pose {id} ({} of {total}): {}", k + 1, outcome.describe());
    }
    Ok(left_out)
}
