//! `hexcal fk`: forward kinematics of commanded legs to platform poses, from the robot's
//! home, from a given `--start`, or along a path (`--track`: each row from the previous
//! row's solution, as a controller following a path does). A pose that does not converge
//! is an error unless `--allow-unconverged`, because a poses file with silent nan rows would
//! mislead whoever reads it next.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use hexcal::io;
use hexcal::measurement::PoseId;
use hexcal::model::FkOptions;

use super::common::read_robot;
use super::values::parse_pose;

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
    /// Start forward kinematics at this pose instead of the robot's home:
    /// x,y,z,alpha,beta,gamma (mm, rad; `--start=-1,…` when the first value is negative).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "x,y,z,alpha,beta,gamma"
    )]
    pub start: Option<String>,
    /// Start each row at the previous row's solution (the first at `--start` or home).
    #[arg(long)]
    pub track: bool,
}

pub fn run(a: FkArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let robot = &doc.robot;
    let start = match &a.start {
        Some(s) => parse_pose("--start", s)?,
        None => robot.home,
    };
    let legs = io::read_legs(&a.legs)?;
    let mut from = start;
    let poses: Vec<(PoseId, hexcal::model::FkResult)> = legs
        .iter()
        .map(|(id, l)| {
            let fk = robot.forward_kinematics_from(
                &robot.geometric_from_commanded(l),
                &from,
                &FkOptions::default(),
            );
            // A row that failed leaves the next one where the path last was.
            if a.track && fk.converged {
                from = fk.pose;
            }
            (id.clone(), fk)
        })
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
