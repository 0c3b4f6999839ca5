//! The LinuxCNC config's reader, the robot read back and the copy, against configs written
//! here.

use std::fmt::Write as _;
use std::path::Path;

use super::config::pins;
use super::*;
use crate::controller::linuxcnc::{Genhex, LinearUnits, deploy};
use crate::model::{LEGS, Robot};

fn config(dir: &Path, ini: &str, hal: &str) -> LinuxCncConfig {
    std::fs::write(dir.join("m.ini"), ini).unwrap();
    std::fs::write(dir.join("k.hal"), hal).unwrap();
    read_linuxcnc_config(&dir.join("m.ini")).unwrap()
}

fn hal_of(r: &Robot, units: &LinearUnits, reference_first: bool) -> String {
    let g = Genhex::of_robot(r, units.clone());
    let mut s = String::from("loadrt foo\n");
    for (gi, n, a, pin) in pins() {
        let v = if gi == 0 {
            g.base_joints[n][a]
        } else {
            g.platform_joints[n][a]
        };
        if reference_first && gi == 0 && n == 0 && a == 0 {
            let _ = writeln!(s, "setp {pin} [KINS]B0X  # from the INI");
        } else {
            let _ = writeln!(s, "setp   {pin}\t{}", units.write(v * units.mm_per_unit));
        }
    }
    s
}

#[test]
fn a_config_reads_back_the_robot_it_was_written_from() {
    let dir = tempfile::tempdir().unwrap();
    let r = crate::sspm_robot();
    let inch = LinearUnits::inch();
    let b0x = inch.write(r.base_joints[0].x);
    let ini = format!(
        "[EMC]\nMACHINE = test hexapod\n[KINS]\nKINEMATICS = genhexkins\nB0X = {b0x}\n[TRAJ]\nLINEAR_UNITS = inch\nHOME = 0 0 {}\n[HAL]\nHALFILE = LIB:basic_sim.tcl\nHALFILE = k.hal\n",
        inch.write(r.home.position.z)
    );
    let c = config(dir.path(), &ini, &hal_of(&r, &inch, true));
    let (back, notes) = c.robot(Some((r.leg_min, r.leg_max))).unwrap();
    assert!(notes.is_empty(), "{notes:?}");
    assert_eq!(c.not_read, ["LIB:basic_sim.tcl"]);
    assert_eq!(back.name, "test hexapod");
    for i in 0..LEGS {
        assert!((back.base_joints[i] - r.base_joints[i]).norm() < 1e-12);
        assert!((back.platform_joints[i] - r.platform_joints[i]).norm() < 1e-12);
    }
    assert!((back.home.position - r.home.position).norm() < 1e-12);
}

#[test]
fn the_copy_changes_only_the_owned_values() {
    let dir = tempfile::tempdir().unwrap();
    let r = crate::sspm_robot();
    let mm = LinearUnits::mm();
    let ini = "# my machine\r\n[KINS]\r\nKINEMATICS = trivkins\r\nJOINTS = 6\r\n\r\n[TRAJ]\r\nLINEAR_UNITS = mm\r\nHOME = 0 0 100 0 0 0\r\n[JOINT_0]\r\nHOME_OFFSET = 1.0\r\nFERROR = 0.5   \r\n[HAL]\r\nHALFILE = k.hal\r\n";
    let c = config(dir.path(), ini, &hal_of(&r, &mm, false));
    let mut cal = r.clone();
    cal.base_joints[1].y += 0.125;
    let h = r.commanded_legs(&r.home);
    let d = deploy(&cal, h, mm).unwrap();
    let files = c.updated(&d);
    let new_ini = &files[0].1;
    assert!(new_ini.contains("KINEMATICS = genhexkins\r\n"), "{new_ini}");
    assert!(
        new_ini.contains("HOME = 0 0 100 0 0 0\r\n"),
        "kept as written"
    );
    assert!(new_ini.contains("FERROR = 0.5   \r\n"));
    assert!(new_ini.contains("[JOINT_5]\r\nHOME_OFFSET = "), "{new_ini}");
    assert!(new_ini.starts_with("# my machine\r\n[KINS]\r\n"));
    let old_hal: Vec<&str> = c.hal[0].text.lines().collect();
    let new_hal: Vec<&str> = files[1].1.lines().collect();
    let changed: Vec<(&&str, &&str)> = old_hal
        .iter()
        .zip(&new_hal)
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(changed.len(), 1, "{changed:?}");
    assert!(changed[0].1.starts_with("setp   genhexkins.base.1.y\t"));
    // Read back, the copy is the calibrated robot.
    for (name, text) in &files {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    let again = read_linuxcnc_config(&dir.path().join("m.ini")).unwrap();
    let g = again.genhex().unwrap();
    assert_eq!(g.base_joints[1][1], cal.base_joints[1].y);
    assert_eq!(
        again.home_offsets_mm().unwrap().unwrap()[0],
        d.joints[0].home
    );
}

#[test]
fn a_config_without_its_numbers_is_refused_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let r = crate::sspm_robot();
    let mm = LinearUnits::mm();
    let hal: String = hal_of(&r, &mm, false)
        .lines()
        .filter(|l| !l.contains("platform.4.z"))
        .map(|l| format!("{l}\n"))
        .collect();
    let ini = "[TRAJ]\nLINEAR_UNITS = mm\nHOME = 0 0 100\n[HAL]\nHALFILE = k.hal\n";
    let e = config(dir.path(), ini, &hal)
        .genhex()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("m.ini") && e.contains("genhexkins.platform.4.z") && e.contains("1 of the 36"),
        "{e}"
    );
    let e = config(
        dir.path(),
        &ini.replace("= mm", "= furlong"),
        &hal_of(&r, &mm, false),
    )
    .genhex()
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("m.ini:2") && e.contains("[TRAJ]LINEAR_UNITS") && e.contains("furlong"),
        "{e}"
    );
    let limits = "[JOINT_0]\nMIN_LIMIT = -1000\nMAX_LIMIT = 1000\n";
    let c = config(
        dir.path(),
        &format!("{ini}{limits}"),
        &hal_of(&r, &mm, false),
    );
    let e = c.robot(None).unwrap_err().to_string();
    assert!(
        e.contains("m.ini:7") && e.contains("[JOINT_0]MIN_LIMIT") && e.contains("--stroke"),
        "{e}"
    );
}
