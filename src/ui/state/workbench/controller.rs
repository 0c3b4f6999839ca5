//! Giving the calibration to a controller from the window (docs/FORMATS.md, "Controllers"):
//! a robot imported from a LinuxCNC config, the calibration deployed to LinuxCNC into a
//! folder (with a copy of that config when the robot came from one), and the poses to
//! command to a controller that runs the nominal kinematics. The same library calls and
//! files as `hexcal import linuxcnc`, `deploy linuxcnc` and `compensate --poses`.

use std::path::Path;

use crate::controller::linuxcnc::{LinearUnits, deploy, home_readings};
use crate::controller::poses::pose_to_command;
use crate::io::{self, linuxcnc};
use crate::ui::format::capitalised;
use crate::ui::state::error::WorkbenchError;

use super::Workbench;

/// Around the strut lengths at home, the stroke of a robot whose config gives none (as
/// LinuxCNC's own sample, whose limits are ±1000): the window has no `--stroke`, so it says
/// what it took and the user sets the real one in the robot file.
const FALLBACK_STROKE: (f64, f64) = (0.8, 1.2);

impl Workbench {
    /// Opens the robot of a LinuxCNC config (`hexcal import linuxcnc`).
    pub fn import_linuxcnc(&mut self, ini: &Path) -> Result<(), WorkbenchError> {
        let config = linuxcnc::read_linuxcnc_config(ini)?;
        let (robot, notes, stroke_note) = match config.robot(None) {
            Ok((r, n)) => (r, n, None),
            Err(why) => {
                // Only the stroke can be missing once the geometry reads; anything else is
                // the config's error.
                let genhex = config.genhex()?;
                let nominal = genhex.robot("", (0.0, 1.0));
                let struts = nominal.inverse_kinematics(&nominal.home);
                let shortest = struts.iter().copied().fold(f64::INFINITY, f64::min);
                let longest = struts.iter().copied().fold(0.0, f64::max);
                let stroke = (FALLBACK_STROKE.0 * shortest, FALLBACK_STROKE.1 * longest);
                let (r, n) = config.robot(Some(stroke))?;
                // The command line's advice (--stroke) is not the window's.
                let reason = why
                    .message
                    .split("; give --stroke")
                    .next()
                    .unwrap_or_default();
                let key = why.field.map(|f| format!("{f}: ")).unwrap_or_default();
                let note = format!(
                    "{key}{reason}; the stroke was set to {:.3}–{:.3} mm around the strut lengths at home: set leg_min and leg_max in the robot file",
                    stroke.0, stroke.1
                );
                (r, n, Some(note))
            }
        };
        robot.validate().map_err(|e| {
            WorkbenchError::needs(format!("{}: the config gives no robot: {e}", ini.display()))
        })?;
        let comment = format!(
            "Imported by hexcal {} from the LinuxCNC config {}",
            env!("CARGO_PKG_VERSION"),
            ini.display()
        );
        let text = io::robot_to_toml(&robot, &toml::Table::new(), &comment);
        self.load_robot_text(text, ini.display().to_string())?;
        self.linuxcnc_config = Some(ini.to_path_buf());
        for n in notes.into_iter().chain(stroke_note) {
            self.notes.warning(format!("{}: {n}", ini.display()));
        }
        Ok(())
    }

    /// Writes the calibration into `dir` as LinuxCNC's genhexkins takes it (`hexcal deploy
    /// linuxcnc`), with a copy of the imported config when the robot came from one. The home
    /// readings are that config's home offsets, else the nominal legs at the home pose.
    pub fn deploy_linuxcnc(&mut self, dir: &Path) -> Result<(), WorkbenchError> {
        let run = self.run()?;
        let calibrated = run.robot().clone();
        let source = self
            .doc
            .robot
            .as_ref()
            .map_or_else(String::new, |e| e.source.clone());
        let config = self
            .linuxcnc_config
            .as_deref()
            .map(linuxcnc::read_linuxcnc_config)
            .transpose()?;
        let (units, offsets) = match &config {
            Some(c) => (c.units()?, c.home_offsets_mm()?),
            None => (LinearUnits::mm(), None),
        };
        let (h, from) = home_readings(None, offsets, self.robot(), &calibrated)
            .ok_or_else(|| WorkbenchError::needs("open a robot first"))?;
        let d = deploy(&calibrated, h, units)
            .map_err(|e| WorkbenchError::needs(format!("cannot deploy the calibration: {e}")))?;
        let name = format!("the calibration of {source}");
        let files = linuxcnc::deployment_files(&d, &name, config.as_ref())?;
        let written = linuxcnc::write_files(dir, &files)?;
        let summary = d.summary(written.len(), &dir.display().to_string(), from);
        eprintln!("{summary}");
        self.notes.info(capitalised(&summary));
        Ok(())
    }

    /// Writes, for each target of `targets`, the pose to command to a controller running the
    /// nominal robot's kinematics so that the calibrated robot arrives there (`hexcal
    /// compensate --poses`).
    pub fn export_compensated_poses(
        &mut self,
        targets: &Path,
        out: &Path,
    ) -> Result<(), WorkbenchError> {
        let run = self.run()?;
        let nominal = self
            .robot()
            .ok_or_else(|| WorkbenchError::needs("open a robot first"))?;
        let list = io::read_targets(targets)?;
        let mut poses = Vec::with_capacity(list.len());
        for (id, target) in &list {
            let (pose, _) = pose_to_command(run.robot(), nominal, target).map_err(|e| {
                WorkbenchError::needs(format!("{}: target {id}: {e}", targets.display()))
            })?;
            poses.push((id.clone(), pose));
        }
        io::write_targets(out, &poses)?;
        self.wrote(out);
        Ok(())
    }
}
