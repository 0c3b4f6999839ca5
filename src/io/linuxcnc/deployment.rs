//! The files of a deployment (docs/FORMATS.md, "Deploy to LinuxCNC"): genhexkins.hal,
//! hexcal.ini, a compensation table per joint and README.txt, with the config's updated copy
//! when there is one, and their writing into a folder.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::config::{LinuxCncConfig, pins};
use crate::controller::linuxcnc::{DeployedJoint, Deployment, LinearUnits};
use crate::io::atomic::write_atomic;
use crate::io::error::FileError;
use crate::model::LEGS;

/// The INI keys a deployment sets, in the order they are written: (section, key, value).
pub(super) fn deployed_keys(d: &Deployment) -> Vec<(String, String, String)> {
    let u = &d.genhex.units;
    let k = u.mm_per_unit;
    let mut out = vec![
        ("KINS".into(), "KINEMATICS".into(), "genhexkins".into()),
        ("KINS".into(), "JOINTS".into(), LEGS.to_string()),
    ];
    let h = d.genhex.home;
    let home: Vec<String> = h[..3]
        .iter()
        .map(|x| u.write(x * k))
        .chain(h[3..].iter().map(|a| format!("{a}")))
        .collect();
    out.push(("TRAJ".into(), "HOME".into(), home.join(" ")));
    for (i, j) in d.joints.iter().enumerate() {
        let s = format!("JOINT_{i}");
        let w = |x: f64| u.write(x * k);
        out.push((s.clone(), "HOME_OFFSET".into(), w(j.home)));
        out.push((s.clone(), "HOME".into(), w(j.home)));
        out.push((s.clone(), "MIN_LIMIT".into(), w(j.min_limit)));
        out.push((s.clone(), "MAX_LIMIT".into(), w(j.max_limit)));
        out.push((s.clone(), "COMP_FILE".into(), comp_file_name(i)));
        out.push((s, "COMP_FILE_TYPE".into(), "1".into()));
    }
    out
}

/// The compensation file of joint `i`.
pub fn comp_file_name(i: usize) -> String {
    format!("joint-{i}.comp")
}

/// The 36 `setp` values of a deployment, in [`pins`]' order.
pub(super) fn setp_values(d: &Deployment) -> Vec<String> {
    let u = &d.genhex.units;
    let k = u.mm_per_unit;
    pins()
        .iter()
        .map(|(g, n, a, _)| {
            let joints = if *g == 0 {
                &d.genhex.base_joints
            } else {
                &d.genhex.platform_joints
            };
            u.write(joints[*n][*a] * k)
        })
        .collect()
}

/// `DIR/genhexkins.hal`: the 36 `setp` lines, nothing that loads a module.
pub fn genhexkins_hal(d: &Deployment, source: &str) -> String {
    let mut s = format!(
        "# genhexkins geometry ({}), written by hexcal {} from {source}.\n# Load it after the HAL file that loads [KINS]KINEMATICS.\n",
        d.genhex.units.name,
        env!("CARGO_PKG_VERSION")
    );
    for ((_, n, a, pin), value) in pins().iter().zip(setp_values(d)) {
        if *a == 0 && *n == 0 {
            s.push('\n');
        }
        let _ = writeln!(s, "setp {pin} {value}");
    }
    s
}

/// `DIR/hexcal.ini`: the INI keys hexcal sets, by section.
pub fn hexcal_ini(d: &Deployment, source: &str) -> String {
    let mut s = format!(
        "# The INI keys of a genhexkins config that hexcal {} sets, from {source}\n# ({}; angles in degrees). Merge them into the machine's INI.\n",
        env!("CARGO_PKG_VERSION"),
        d.genhex.units.name
    );
    let mut section = String::new();
    for (sec, key, value) in deployed_keys(d) {
        if sec != section {
            let _ = write!(s, "\n[{sec}]\n");
            section = sec;
        }
        let _ = writeln!(s, "{key} = {value}");
    }
    s
}

/// `DIR/joint-n.comp`: `position forward_trim reverse_trim`, ascending, no header (LinuxCNC
/// stops reading at the first line that is not three numbers).
pub fn comp_file(j: &DeployedJoint, units: &LinearUnits) -> String {
    let k = units.mm_per_unit;
    let mut s = String::with_capacity(j.comp.len() * 48);
    for (l, t) in &j.comp {
        let (l, t) = (units.write(l * k), units.write(t * k));
        let _ = writeln!(s, "{l} {t} {t}");
    }
    s
}

/// `DIR/README.txt`: what each file is, where it goes, and what genhexkins cannot take.
pub fn readme(d: &Deployment, source: &str, copied: Option<&str>) -> String {
    let mut s = format!(
        "hexcal {} deployed {source} to LinuxCNC's genhexkins ({} units).\n\n",
        env!("CARGO_PKG_VERSION"),
        d.genhex.units.name
    );
    s.push_str(
        "genhexkins.hal  the 36 setp lines of the calibrated joints. Put them in place of the\n                genhexkins.base/platform setp lines of your HAL file (after the file that\n                loads [KINS]KINEMATICS).\n\
         hexcal.ini      [KINS], [TRAJ]HOME and each [JOINT_n] HOME_OFFSET, HOME, MIN_LIMIT,\n                MAX_LIMIT, COMP_FILE, COMP_FILE_TYPE. Merge them into your INI.\n\
         joint-n.comp    per joint, a type-1 compensation table (strut length, trim, trim): the\n                trim LinuxCNC adds to the motor command so that the motor goes to the\n                reading the calibrated leg model (offset, scale, quadratic term) needs.\n                Keep them beside the INI (COMP_FILE is relative to it).\n\n",
    );
    if let Some(ini) = copied {
        let _ = writeln!(
            s,
            "{ini} and its HAL files: a copy of your config with only those values changed; every\nother line is as it was. Run it from this folder.\n"
        );
    }
    let _ = writeln!(
        s,
        "The home switch: each joint is given its calibrated strut length when the actuator reads\nits home value (mm): {}.\nThe table's interpolation error is {:.3e} mm at most.\n",
        d.home_readings.map(|h| format!("{h}")).join(", "),
        d.interpolation_error_mm
    );
    s.push_str("What genhexkins cannot take:\n");
    for n in &d.not_taken {
        let _ = writeln!(s, "- {n}");
    }
    s
}

/// The files of a deployment: the four kinds of docs/FORMATS.md, and with `config` its
/// updated copy. Names are relative to the output folder.
pub fn deployment_files(
    d: &Deployment,
    source: &str,
    config: Option<&LinuxCncConfig>,
) -> Result<Vec<(PathBuf, String)>, FileError> {
    let mut files = vec![
        (PathBuf::from("genhexkins.hal"), genhexkins_hal(d, source)),
        (PathBuf::from("hexcal.ini"), hexcal_ini(d, source)),
    ];
    for (i, j) in d.joints.iter().enumerate() {
        files.push((
            PathBuf::from(comp_file_name(i)),
            comp_file(j, &d.genhex.units),
        ));
    }
    let copied = config.map(|c| c.ini.name.display().to_string());
    files.push((
        PathBuf::from("README.txt"),
        readme(d, source, copied.as_deref()),
    ));
    if let Some(c) = config {
        let ours: Vec<PathBuf> = files.iter().map(|(n, _)| n.clone()).collect();
        for (name, text) in c.updated(d) {
            if ours.contains(&name) {
                let path = if name == c.ini.name {
                    c.ini.path.clone()
                } else {
                    c.hal
                        .iter()
                        .find(|f| f.name == name)
                        .map_or_else(|| name.clone(), |f| f.path.clone())
                };
                return Err(FileError::new(
                    &path,
                    format!(
                        "has the name of a file hexcal writes beside it ({}); rename it in the config",
                        name.display()
                    ),
                ));
            }
            files.push((name, text));
        }
    }
    Ok(files)
}

/// Writes `files` into `dir` (made if missing), each atomically; returns their paths.
pub fn write_files(dir: &Path, files: &[(PathBuf, String)]) -> Result<Vec<PathBuf>, FileError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| FileError::new(dir, format!("cannot make the folder: {e}")))?;
    let mut out = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| FileError::new(parent, format!("cannot make the folder: {e}")))?;
        }
        write_atomic(&path, text.as_bytes())?;
        out.push(path);
    }
    Ok(out)
}
