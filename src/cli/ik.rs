//! `hexcal ik`: inverse kinematics of target poses to commanded leg lengths, through the
//! code `compensate` uses too (see `legs`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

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

pub fn run(a: IkArgs) -> Result<()> {
    super::legs::write_legs_for_targets(&a.robot, &a.targets, &a.out)
}
