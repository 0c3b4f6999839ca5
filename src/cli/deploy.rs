//! `hexcal deploy linuxcnc`: a calibrated robot as LinuxCNC's genhexkins takes it (the
//! `setp` lines, the INI keys, a compensation table per joint, a README), alone or as a copy
//! of the machine's own config with only those values changed (docs/FORMATS.md, "Deploy to
//! LinuxCNC").

use std::path::PathBuf;

use anyhow::{Context, Result, anyhow, bail};
use clap::{Args, Subcommand};

use hexcal::controller::linuxcnc::{LinearUnits, deploy, home_readings};
use hexcal::io::{self, linuxcnc};
use hexcal::model::LEGS;

use super::common::read_robot;

#[derive(Args, Debug)]
pub struct DeployArgs {
    #[command(subcommand)]
    pub target: DeployTarget,
}

#[derive(Subcommand, Debug)]
pub enum DeployTarget {
    /// LinuxCNC's genhexkins: HAL setp lines, INI keys and compensation tables.
    Linuxcnc(LinuxcncArgs),
}

#[derive(Args, Debug)]
pub struct LinuxcncArgs {
    /// Calibrated robot file (from identify --out-robot).
    #[arg(long)]
    pub robot: PathBuf,
    /// Folder to write the files into (made if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// The machine's LinuxCNC INI: a copy of it and its HAL files, only hexcal's values changed.
    #[arg(long, value_name = "MACHINE.ini")]
    pub config: Option<PathBuf>,
    /// The actuators' readings at their home switches, l1,...,l6 (mm); default the config's
    /// HOME_OFFSET, else the nominal legs at the home pose.
    #[arg(long, value_name = "L1,...,L6")]
    pub home_legs: Option<String>,
    /// Machine units: mm, inch, cm, m or mm per unit; default the config's LINEAR_UNITS, else mm.
    #[arg(long)]
    pub units: Option<String>,
}

pub fn run(a: DeployArgs) -> Result<()> {
    match a.target {
        DeployTarget::Linuxcnc(a) => run_linuxcnc(a),
    }
}

fn parse_home_legs(s: &str) -> Result<[f64; LEGS]> {
    let values: Vec<&str> = s.split(',').map(str::trim).collect();
    if values.len() != LEGS {
        bail!(
            "--home-legs: expected {LEGS} lengths l1,...,l6 in mm, found {} in '{s}'",
            values.len()
        );
    }
    let mut out = [0.0; LEGS];
    for (o, v) in out.iter_mut().zip(&values) {
        *o = match v.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => x,
            _ => bail!("--home-legs: '{v}' is not a positive length in mm"),
        };
    }
    Ok(out)
}

fn run_linuxcnc(a: LinuxcncArgs) -> Result<()> {
    let given = a.home_legs.as_deref().map(parse_home_legs).transpose()?;
    let doc = read_robot(&a.robot)?;
    let config = a
        .config
        .as_deref()
        .map(linuxcnc::read_linuxcnc_config)
        .transpose()?;
    let units = match (&a.units, &config) {
        (Some(u), _) => LinearUnits::parse(u).ok_or_else(|| {
            anyhow!(
                "--units: unknown unit '{u}'; expected mm, inch, cm, m or a number of mm per unit"
            )
        })?,
        (None, Some(c)) => c.units()?,
        (None, None) => LinearUnits::mm(),
    };
    let offsets = match &config {
        Some(c) => c.home_offsets_mm()?,
        None => None,
    };
    let nominal = match doc.calibrated_from(&a.robot) {
        Some(path) if given.is_none() && offsets.is_none() => Some(
            io::read_robot(&path)
                .with_context(|| format!("the robot {} was calibrated from", a.robot.display()))?
                .robot,
        ),
        _ => None,
    };
    let (h, from) = home_readings(given, offsets, nominal.as_ref(), &doc.robot).ok_or_else(|| {
        anyhow!(
            "{}: the actuators' home readings are unknown (the file names no robot it was calibrated from); give --home-legs l1,...,l6 (mm) or --config MACHINE.ini",
            a.robot.display()
        )
    })?;
    let d = deploy(&doc.robot, h, units).map_err(|e| anyhow!("{}: {e}", a.robot.display()))?;
    let source = a.robot.display().to_string();
    let files = linuxcnc::deployment_files(&d, &source, config.as_ref())?;
    let written = linuxcnc::write_files(&a.out, &files)?;
    eprintln!(
        "{}",
        d.summary(written.len(), &a.out.display().to_string(), from)
    );
    for n in &d.not_taken {
        eprintln!("note: genhexkins cannot take {n}");
    }
    if let Some(c) = &config
        && !c.not_read.is_empty()
    {
        eprintln!(
            "note: not copied (not in {}'s folder): {}",
            c.ini.name.display(),
            c.not_read.join(", ")
        );
    }
    Ok(())
}
