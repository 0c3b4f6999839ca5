//! The window giving the calibration to a controller: File > Import LinuxCNC config…, Deploy
//! to LinuxCNC… and Export compensated poses… are greyed until there is a calibration where
//! they need one, write the files the command line writes, and say in the status bar where
//! they went.

use egui_kittest::kittest::{NodeT as _, Queryable};
use hexcal::ui::request::Dialog;

use crate::common::cli::Sandbox;
use crate::common::ui::{click, demo_app, harness, notes};

#[test]
fn deploy_and_compensated_poses_write_what_the_command_line_writes() {
    let s = Sandbox::new();
    let mut h = harness(demo_app());
    h.run();
    click(&mut h, "File");
    for item in ["Deploy to LinuxCNC…", "Export compensated poses…"] {
        assert!(
            h.get_by_label(item).accesskit_node().is_disabled(),
            "{item}: no calibration yet"
        );
    }
    assert!(
        !h.get_by_label("Import LinuxCNC config…")
            .accesskit_node()
            .is_disabled()
    );
    h.state_mut().wb.identify_blocking().unwrap();
    h.run();

    let dir = s.path("deployed");
    h.state_mut()
        .dialog_chosen(Dialog::DeployLinuxCnc, std::slice::from_ref(&dir));
    h.run();
    let last = notes(&h).last().cloned().unwrap_or_default();
    assert!(
        last.starts_with("Deployed to LinuxCNC (mm): 9 files in") && last.contains("deployed"),
        "{:?}",
        notes(&h)
    );
    let hal = s.read_string("deployed/genhexkins.hal");
    assert_eq!(hal.matches("\nsetp genhexkins.").count(), 36, "{hal}");
    let cal = h.state().wb.calibrated().unwrap().clone();
    assert!(hal.contains(&format!(
        "setp genhexkins.base.0.x {}\n",
        cal.base_joints[0].x
    )));
    assert_eq!(s.read_string("deployed/joint-3.comp").lines().count(), 256);

    // The poses to command, against the command line's.
    let home = cal.home.to_array();
    s.write(
        "targets.csv",
        format!(
            "pose,x,y,z,alpha,beta,gamma\n1,{},{},{},0,0,0\n",
            home[0] + 2.0,
            home[1],
            home[2] + 3.0
        ),
    );
    let targets = s.path("targets.csv");
    let out = s.path("poses.csv");
    h.state_mut()
        .dialog_chosen(Dialog::ExportPosesOut(targets), &[out]);
    h.run();
    let window = s.read_string("poses.csv");
    hexcal::io::write_robot(&s.path("cal.toml"), &cal, &toml::Table::new(), "window's").unwrap();
    std::fs::copy(crate::common::fixtures::sspm_path(), s.path("nominal.toml")).unwrap();
    let o = s.run(&[
        "compensate",
        "--robot",
        "cal.toml",
        "--targets",
        "targets.csv",
        "--poses",
        "--controller",
        "nominal.toml",
        "--out",
        "cli.csv",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(window, s.read_string("cli.csv"));
}

#[test]
fn a_linuxcnc_config_opens_as_the_robot_and_deploys_back_into_a_copy() {
    let s = Sandbox::new();
    let r = crate::common::fixtures::sspm();
    let mut hal = String::new();
    for (group, joints) in [("base", &r.base_joints), ("platform", &r.platform_joints)] {
        for (n, j) in joints.iter().enumerate() {
            for (axis, v) in ["x", "y", "z"].iter().zip(j.iter()) {
                hal.push_str(&format!(
                    "setp genhexkins.{group}.{n}.{axis} {}\n",
                    v / 25.4
                ));
            }
        }
    }
    s.write("k.hal", hal);
    s.write(
        "m.ini",
        format!(
            "[EMC]\nMACHINE = my hexapod\n[TRAJ]\nLINEAR_UNITS = inch\nHOME = 0 0 {}\n[HAL]\nHALFILE = k.hal\n",
            r.home.position.z / 25.4
        ),
    );
    let mut h = harness(demo_app());
    h.run();
    h.state_mut()
        .dialog_chosen(Dialog::ImportLinuxCnc, &[s.path("m.ini")]);
    h.run();
    let robot = h.state().wb.robot().unwrap().clone();
    assert_eq!(robot.name, "my hexapod");
    assert!((robot.base_joints[2] - r.base_joints[2]).norm() < 1e-9);
    let warned = notes(&h);
    assert!(
        warned
            .iter()
            .any(|n| n.contains("MIN_LIMIT") && n.contains("the stroke was set to")),
        "{warned:?}"
    );
    // With the joints' limits the stroke is the config's, and the demo's measurements fit
    // it (the same geometry): identify, deploy, and the copy of the config is in inches with
    // only hexcal's values changed.
    let mut ini = s.read_string("m.ini");
    for j in 0..6 {
        ini.push_str(&format!(
            "[JOINT_{j}]\nMIN_LIMIT = {}\nMAX_LIMIT = {}\n",
            85.0 / 25.4,
            130.0 / 25.4
        ));
    }
    s.write("m.ini", ini);
    let before = notes(&h).len();
    h.state_mut()
        .dialog_chosen(Dialog::ImportLinuxCnc, &[s.path("m.ini")]);
    h.run();
    assert!(
        !notes(&h)[before..]
            .iter()
            .any(|n| n.contains("stroke was set")),
        "{:?}",
        notes(&h)
    );
    h.state_mut().wb.identify_blocking().unwrap();
    h.state_mut()
        .dialog_chosen(Dialog::DeployLinuxCnc, &[s.path("out")]);
    h.run();
    assert!(
        notes(&h)
            .last()
            .unwrap()
            .starts_with("Deployed to LinuxCNC (inch): 11 files"),
        "{:?}",
        notes(&h)
    );
    let ini = s.read_string("out/m.ini");
    assert!(
        ini.starts_with("[EMC]\nMACHINE = my hexapod\n[TRAJ]\nLINEAR_UNITS = inch\n"),
        "{ini}"
    );
    assert!(ini.contains("[JOINT_5]\nMIN_LIMIT = "), "{ini}");
    assert!(
        ini.contains("COMP_FILE = joint-5.comp\nCOMP_FILE_TYPE = 1\n"),
        "{ini}"
    );
}
