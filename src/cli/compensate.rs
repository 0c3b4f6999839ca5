//! `hexcal compensate`: the commanded legs that put the calibrated robot on each target (the
//! same computation as `ik`, see `legs`; the subcommand exists so that scripts say which robot
//! file they mean), or with `--poses` the pose to command to a controller that runs its own
//! nominal kinematics (docs/FORMATS.md, "Controllers that take poses").

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;

use hexcal::controller::poses::pose_to_command;
use hexcal::io::{self, RobotDocument};
use hexcal::model::Robot;

use super::common::read_robot;

#[derive(Args, Debug)]
pub struct CompensateArgs {
    /// Calibrated robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Targets CSV: pose,x,y,z,alpha,beta,gamma.
    #[arg(long)]
    pub targets: PathBuf,
    /// Legs CSV to write: pose,l1..l6; with --poses a targets CSV of the poses to command.
    #[arg(long)]
    pub out: PathBuf,
    /// Write the pose to command to a controller that takes poses, not the legs.
    #[arg(long)]
    pub poses: bool,
    /// With --poses: the controller's robot file (its nominal kinematics); default the robot
    /// the calibrated file names as calibrated_from.
    #[arg(long, value_name = "NOMINAL.toml")]
    pub controller: Option<PathBuf>,
}

pub fn run(a: CompensateArgs) -> Result<()> {
    if !a.poses {
        if a.controller.is_some() {
            bail!("--controller: only with --poses (the legs need no controller's kinematics)");
        }
        return super::legs::write_legs_for_targets(&a.robot, &a.targets, &a.out, None);
    }
    let doc = read_robot(&a.robot)?;
    let controller = controller_robot(&doc, &a.robot, a.controller.as_deref())?;
    let targets = io::read_targets(&a.targets)?;
    let mut poses = Vec::with_capacity(targets.len());
    for (id, target) in &targets {
        let (pose, _) = pose_to_command(&doc.robot, &controller, target)
            .map_err(|e| anyhow!("{}: target {id}: {e}", a.targets.display()))?;
        poses.push((id.clone(), pose));
    }
    io::write_targets(&a.out, &poses)?;
    eprintln!(
        "wrote {} poses to command to a controller running '{}' to {}",
        poses.len(),
        controller.name,
        a.out.display()
    );
    Ok(())
}

/// The controller's robot: `--controller`, else the one the calibrated file names.
fn controller_robot(doc: &RobotDocument, path: &Path, given: Option<&Path>) -> Result<Robot> {
    let named = doc.calibrated_from(path);
    let file = given.map(Path::to_path_buf).or(named).ok_or_else(|| {
        anyhow!(
            "{}: names no robot it was calibrated from; give --controller NOMINAL.toml (the controller's own kinematics)",
            path.display()
        )
    })?;
    Ok(read_robot(&file)
        .with_context(|| format!("the controller's robot for {}", path.display()))?
        .robot)
}
