//! `hexcal import linuxcnc`: a robot file from a LinuxCNC genhexkins config (docs/FORMATS.md,
//! "Deploy to LinuxCNC"), so a LinuxCNC user starts from the machine they have.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args, Subcommand};

use hexcal::io::{self, linuxcnc};

use super::values::parse_range;

#[derive(Args, Debug)]
pub struct ImportArgs {
    #[command(subcommand)]
    pub source: ImportSource,
}

#[derive(Subcommand, Debug)]
pub enum ImportSource {
    /// A LinuxCNC config with genhexkins: its INI and the HAL files it names.
    Linuxcnc(LinuxcncArgs),
}

#[derive(Args, Debug)]
pub struct LinuxcncArgs {
    /// The machine's LinuxCNC INI file.
    #[arg(long, value_name = "MACHINE.ini")]
    pub ini: PathBuf,
    /// The robot file to write (TOML, mm).
    #[arg(long)]
    pub out: PathBuf,
    /// The legs' stroke MIN:MAX (mm, joint to joint), when the joints' limits are none.
    #[arg(long, value_name = "MIN:MAX")]
    pub stroke: Option<String>,
}

pub fn run(a: ImportArgs) -> Result<()> {
    match a.source {
        ImportSource::Linuxcnc(a) => run_linuxcnc(a),
    }
}

fn run_linuxcnc(a: LinuxcncArgs) -> Result<()> {
    let stroke = match a.stroke.as_deref() {
        Some(s) => {
            let (lo, hi) = parse_range("--stroke", s)?;
            if !(lo > 0.0 && lo < hi) {
                bail!("--stroke: expected MIN:MAX with 0 < MIN < MAX (mm), found '{s}'");
            }
            Some((lo, hi))
        }
        None => None,
    };
    let config = linuxcnc::read_linuxcnc_config(&a.ini)?;
    let (robot, notes) = config.robot(stroke)?;
    if let Err(e) = robot.validate() {
        bail!("{}: the config gives no robot: {e}", a.ini.display());
    }
    for n in &notes {
        eprintln!("warning: {}: {n}", a.ini.display());
    }
    let comment = format!(
        "Imported by hexcal {} from the LinuxCNC config {} ({})",
        env!("CARGO_PKG_VERSION"),
        a.ini.display(),
        config.units()?.name
    );
    io::write_robot(&a.out, &robot, &toml::Table::new(), &comment)?;
    eprintln!(
        "wrote robot '{}' to {} (stroke {}–{} mm)",
        robot.name,
        a.out.display(),
        robot.leg_min,
        robot.leg_max
    );
    Ok(())
}
