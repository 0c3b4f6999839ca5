//! `hexcal plan`: calibration poses chosen D-optimally from random candidates inside the
//! leg limits, written as targets (and legs), with the predicted quality of the design next
//! to a random one of the same size so the gain of planning is visible.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result};
use clap::Args;

use hexcal::analysis::plan::{PlanOptions, plan};
use hexcal::io::analysis::{PlanJson, write_json};
use hexcal::io::{self};
use hexcal::measurement::PoseId;
use hexcal::model::{LEGS, Pose};

use super::common::{print_stdout, read_robot};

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

pub fn run(a: PlanArgs) -> Result<()> {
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
