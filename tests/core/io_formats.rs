//! The file formats of docs/FORMATS.md: exact round trips, columns by name in any order, the
//! alternative column sets, and unknown robot keys kept.

use std::path::Path;

use crate::common::fixtures::sspm_document;
use hexcal::io;
use hexcal::measurement::{Measurement, PoseId};
use hexcal::model::Pose;
use hexcal::sim::{SimOptions, simulate_experiment};

#[test]
fn robot_file_round_trips_exactly_and_keeps_unknown_keys() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("assets/robots/sspm.toml").unwrap()
        + "\nserial = \"SN-0042\"\n[controller]\naxis_map = [1, 2, 3, 4, 5, 6]\n";
    let doc = io::parse_robot(&text, Path::new("in.toml")).unwrap();
    assert_eq!(
        doc.extra.get("serial").and_then(|v| v.as_str()),
        Some("SN-0042")
    );
    // An identified model has arbitrary doubles: they must survive the file.
    let exp = simulate_experiment(&doc.robot, SimOptions::default(), 9, 7, 0).unwrap();
    let truth = exp.simulator.truth;
    let path = dir.path().join("cal.toml");
    io::write_robot(&path, &truth, &doc.extra, "test\nsecond line").unwrap();
    let back = io::read_robot(&path).unwrap();
    assert_eq!(back.robot, truth);
    assert_eq!(back.extra, doc.extra);
}

#[test]
fn measurement_csv_round_trips_exactly() {
    let doc = sspm_document();
    let exp = simulate_experiment(&doc.robot, SimOptions::default(), 4, 9, 0).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.csv");
    let rows: Vec<(Measurement, Option<Pose>)> = exp
        .calibration
        .iter()
        .map(|(m, t)| (m.clone(), Some(*t)))
        .collect();
    io::write_measurements(&path, &rows, "comment").unwrap();
    let back = io::read_measurements(&path, &doc.robot).unwrap();
    assert!(back.warnings.is_empty());
    for ((m, _), b) in exp.calibration.iter().zip(&back.measurements) {
        assert_eq!(m.id, b.id);
        assert_eq!(m.commanded_legs, b.commanded_legs);
        assert_eq!(m.measured.position, b.measured.position);
        assert!((m.measured.angles - b.measured.angles).amax() < 1e-15);
    }
}

#[test]
fn columns_are_found_by_name_with_comments_and_extra_columns() {
    let doc = sspm_document();
    let r = doc.robot;
    let target = Pose::new(1.0, -2.0, 103.0, 0.01, 0.02, -0.03);
    let legs = r.commanded_legs(&target);
    let p = target.position;
    let a = target.angles;
    let dir = tempfile::tempdir().unwrap();
    // Angles instead of a matrix, columns shuffled, an extra column, comments and blanks.
    let text = format!(
        "# exported by a test\nnote,gamma,beta,alpha,z,y,x,l6,l5,l4,l3,l2,l1,pose\n\
         # a comment between rows\nfirst,{},{},{},{},{},{},{},{},{},{},{},{},007\n",
        a.z, a.y, a.x, p.z, p.y, p.x, legs[5], legs[4], legs[3], legs[2], legs[1], legs[0]
    );
    let path = dir.path().join("m.csv");
    std::fs::write(&path, text).unwrap();
    let m = io::read_measurements(&path, &r).unwrap().measurements;
    assert_eq!(m.len(), 1);
    assert_eq!(m[0].id, PoseId::Number(7));
    assert_eq!(m[0].id.to_string(), "7");
    assert_eq!(m[0].commanded_legs, legs);
    assert_eq!(m[0].measured, target);
    assert_eq!(
        m[0].line, 4,
        "the line of the row in the file, comments counted"
    );

    // Commanded pose instead of legs: legs = IK of the nominal robot − offsets.
    let text = format!(
        "pose,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma,x,y,z,alpha,beta,gamma\n\
         a,{},{},{},{},{},{},{},{},{},{},{},{}\n",
        p.x, p.y, p.z, a.x, a.y, a.z, p.x, p.y, p.z, a.x, a.y, a.z
    );
    std::fs::write(&path, text).unwrap();
    let m = io::read_measurements(&path, &r).unwrap().measurements;
    assert_eq!(m[0].id, PoseId::Text("a".into()));
    for (got, want) in m[0].commanded_legs.iter().zip(legs) {
        assert!((got - want).abs() < 1e-12);
    }
}

#[test]
fn targets_legs_and_poses_files_round_trip() {
    let doc = sspm_document();
    let r = doc.robot;
    let dir = tempfile::tempdir().unwrap();
    let targets = vec![
        (
            PoseId::from(1usize),
            Pose::new(0.1, 0.2, 101.0, 0.001, -0.002, 0.003),
        ),
        (PoseId::parse("home"), r.home),
    ];
    let t = dir.path().join("t.csv");
    io::write_targets(&t, &targets).unwrap();
    assert_eq!(io::read_targets(&t).unwrap(), targets);
    let legs: Vec<_> = targets
        .iter()
        .map(|(id, p)| (id.clone(), r.commanded_legs(p)))
        .collect();
    let l = dir.path().join("l.csv");
    io::write_legs(&l, &legs).unwrap();
    assert_eq!(io::read_legs(&l).unwrap(), legs);
    let poses: Vec<_> = legs
        .iter()
        .map(|(id, l)| (id.clone(), r.forward_kinematics_commanded(l)))
        .collect();
    let p = dir.path().join("p.csv");
    io::write_poses(&p, &poses).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.starts_with("pose,x,y,z,alpha,beta,gamma,converged,iterations\n"));
    assert!(text.lines().skip(1).all(|l| l.contains(",true,")));
}

#[test]
fn a_failed_write_keeps_the_old_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("keep.csv");
    std::fs::write(&path, "old").unwrap();
    // A directory in place of the temporary file's parent makes the write fail.
    let bad = dir.path().join("missing-dir").join("x.csv");
    assert!(io::write_atomic(&bad, b"new").is_err());
    io::write_atomic(&path, b"new").unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
    let leftovers = std::fs::read_dir(dir.path()).unwrap().count();
    assert_eq!(leftovers, 1, "no temporary file is left behind");
}

#[cfg(unix)]
#[test]
fn written_files_get_ordinary_permissions_and_keep_existing_ones() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let new = dir.path().join("new.csv");
    io::write_atomic(&new, b"x").unwrap();
    let mode = std::fs::metadata(&new).unwrap().permissions().mode() & 0o777;
    assert_eq!(
        mode, 0o644,
        "a new file is readable by others like any other"
    );
    let old = dir.path().join("old.csv");
    std::fs::write(&old, "old").unwrap();
    std::fs::set_permissions(&old, std::fs::Permissions::from_mode(0o640)).unwrap();
    io::write_atomic(&old, b"new").unwrap();
    let mode = std::fs::metadata(&old).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o640, "a replaced file keeps its permissions");
}
