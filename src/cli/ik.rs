//! `hexcal ik`: inverse kinematics of target poses to commanded leg lengths, through the
//! code `compensate` uses too (see `legs`). It takes `--start` as `fk` does (docs/FORMATS.md), so
//! a script can pass both the same flags; inverse kinematics and the leg model's inverse are
//! closed forms, so the start is checked but changes nothing. With `--pivot x,y,z` the
//! targets are poses of the pivot frame (the pivot's position and the platform's
//! orientation in the base frame), as a controller with a pivot (PI's `SPI`) takes them.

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
    /// A pivot point x,y,z in the platform frame (mm): each target row is then the pose of
    /// the pivot frame (the pivot's position and the platform's orientation in the base
    /// frame), and the platform pose is target · platform_from_pivot⁻¹.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub pivot: Option<String>,
}

pub fn run(a: IkArgs) -> Result<()> {
    if let Some(s) = &a.start {
        super::values::parse_pose("--start", s)?;
    }
    let pivot = match &a.pivot {
        Some(s) => Some(super::values::parse_point("--pivot", s)?),
        None => None,
    };
    super::legs::write_legs_for_targets(&a.robot, &a.targets, &a.out, pivot.as_ref())
}
