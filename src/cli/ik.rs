//! `hexcal ik`: inverse kinematics of target poses to commanded leg lengths, through the
//! code `compensate` uses too (see `legs`). It takes `--start` as `fk` does (docs/FORMATS.md), so
//! a script can pass both the same flags; inverse kinematics and the leg model's inverse are
//! closed forms, so the start is checked but changes nothing.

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
    /// A start pose x,y,z,alpha,beta,gamma, as `fk --start`: accepted and checked; the
    /// inverse is closed-form, so it does not change the legs.
    #[arg(long, value_name = "POSE", allow_hyphen_values = true)]
    pub start: Option<String>,
}

pub fn run(a: IkArgs) -> Result<()> {
    if let Some(s) = &a.start {
        super::common::parse_pose("--start", s)?;
    }
    super::legs::write_legs_for_targets(&a.robot, &a.targets, &a.out)
}
