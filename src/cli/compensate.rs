//! `hexcal compensate`: the commanded legs that put the calibrated robot on each target.
//! The same computation as `ik` (see `legs`); the subcommand exists so that scripts say
//! which robot file they mean.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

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

pub fn run(a: CompensateArgs) -> Result<()> {
    super::legs::write_legs_for_targets(&a.robot, &a.targets, &a.out)
}
