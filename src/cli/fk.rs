//! `hexcal fk`: forward kinematics of commanded legs to platform poses. A pose that does
//! not converge is an error unless `--allow-unconverged`, because a poses file with silent
//! nan rows would mislead whoever reads it next.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;

use hexcal::io;
use hexcal::measurement::PoseId;

use super::common::read_robot;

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

pub fn run(a: FkArgs) -> Result<()> {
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
