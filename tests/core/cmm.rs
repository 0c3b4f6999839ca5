//! From probed features to identified parameters: the simulator's features (robot on its
//! side in machine coordinates) read back as frames, in a features CSV and in DMIS in mm
//! and inch with site-specific labels, and every bad input of the import.

use std::path::Path;

use hexcal::cmm::assemble::{AssembleError, LabelMap, assemble};
use hexcal::cmm::probing::ProbeSetup;
use hexcal::cmm::{Feature, Geometry};
use hexcal::io::features::{features_to_csv, parse_features, parse_label_map};
use hexcal::measurement::{Measurement, PoseId};
use hexcal::sim::features::{SITE_LABEL_MAP, probe, to_dmis};
use hexcal::sim::{SimOptions, simulate_experiment};

fn experiment() -> (hexcal::model::Robot, Vec<Measurement>) {
    let robot = hexcal::io::read_robot(Path::new("assets/robots/sspm.toml"))
        .unwrap()
        .robot;
    let exp = simulate_experiment(&robot, SimOptions::default(), 4, 13, 0).unwrap();
    let data = exp.calibration_measurements();
    (robot, data)
}

fn ids(data: &[Measurement]) -> Vec<PoseId> {
    data.iter().map(|m| m.id.clone()).collect()
}

#[test]
fn frames_from_features_equal_the_simulated_poses_in_mm_and_inch() {
    let (_, data) = experiment();
    let features = probe(&data, &ProbeSetup::default());
    let csv = parse_features(&features_to_csv(&features), Path::new("f.csv")).unwrap();
    let site = parse_label_map(SITE_LABEL_MAP, Path::new("labels.toml")).unwrap();
    let from_csv = assemble(&csv.features, &LabelMap::default(), &ids(&data)).unwrap();
    for inch in [false, true] {
        let dmis = parse_features(&to_dmis(&features, inch), Path::new("f.dmo")).unwrap();
        let from_dmis = assemble(&dmis.features, &site, &ids(&data)).unwrap();
        for ((m, (_, a)), (_, b)) in data.iter().zip(&from_csv).zip(&from_dmis) {
            let dp = (a.pose.position - m.measured.position).amax();
            let da = (a.pose.angles - m.measured.angles).amax();
            assert!(
                dp < 1e-6 && da < 1e-9,
                "pose {}: {dp:e} mm, {da:e} rad",
                m.id
            );
            let d = (a.pose.position - b.pose.position).amax();
            assert!(
                d < 1e-9,
                "inch {inch}: DMIS and CSV frames differ by {d:e} mm"
            );
            assert!((a.pose.angles - b.pose.angles).amax() < 1e-12);
        }
    }
}

#[test]
fn identification_runs_on_frames_built_from_features() {
    let (robot, data) = experiment();
    let features = probe(&data, &ProbeSetup::default());
    let frames = assemble(&features, &LabelMap::default(), &ids(&data)).unwrap();
    let rebuilt: Vec<Measurement> = data
        .iter()
        .zip(&frames)
        .map(|(m, (_, f))| Measurement {
            measured: f.pose,
            ..m.clone()
        })
        .collect();
    let a = hexcal::calib::identify(&robot, &data, &Default::default()).unwrap();
    let b = hexcal::calib::identify(&robot, &rebuilt, &Default::default()).unwrap();
    let d = hexcal::calib::params::to_vector(&a.robot) - hexcal::calib::params::to_vector(&b.robot);
    assert!(d.amax() < 1e-6, "parameters differ by {:e} mm", d.amax());
}

fn without(features: &[Feature], label: &str, pose: &str) -> Vec<Feature> {
    features
        .iter()
        .filter(|f| !(f.label == label && f.pose.as_deref() == Some(pose)))
        .cloned()
        .collect()
}

#[test]
fn a_missing_role_names_the_pose_and_the_role() {
    let (_, data) = experiment();
    let features = without(
        &probe(&data, &ProbeSetup::default()),
        "platform_marker",
        "5",
    );
    let e = assemble(&features, &LabelMap::default(), &ids(&data)).unwrap_err();
    assert!(
        matches!(&e, AssembleError::MissingRole { pose, role: "platform_marker", .. } if pose == "5"),
        "{e}"
    );
    assert!(e.to_string().contains("pose 5") && e.to_string().contains("platform_marker"));
}

#[test]
fn plan_and_features_must_cover_the_same_poses() {
    let (_, data) = experiment();
    let features = probe(&data, &ProbeSetup::default());
    let mut plan = ids(&data);
    plan.push(PoseId::Number(99));
    let e = assemble(&features, &LabelMap::default(), &plan).unwrap_err();
    assert_eq!(e, AssembleError::PlanWithoutFeatures("99".into()));
    let short: Vec<PoseId> = ids(&data)
        .into_iter()
        .filter(|p| *p != PoseId::Number(3))
        .collect();
    let e = assemble(&features, &LabelMap::default(), &short).unwrap_err();
    assert_eq!(e, AssembleError::FeaturesWithoutPlan("3".into()));
}

#[test]
fn duplicate_hole_labels_are_refused() {
    let (_, data) = experiment();
    let mut features = probe(&data, &ProbeSetup::default());
    let dup = features
        .iter()
        .find(|f| f.label == "platform_center" && f.pose.as_deref() == Some("2"))
        .cloned()
        .unwrap();
    features.push(Feature {
        source: "second:1".into(),
        ..dup
    });
    let e = assemble(&features, &LabelMap::default(), &ids(&data)).unwrap_err();
    assert!(matches!(e, AssembleError::Duplicate { .. }), "{e}");
    assert!(e.to_string().contains("second:1"), "{e}");
}

#[test]
fn a_hole_off_its_plane_and_a_degenerate_plane_are_refused() {
    let (_, data) = experiment();
    let mut features = probe(&data, &ProbeSetup::default());
    for f in features.iter_mut() {
        if f.label == "platform_center"
            && f.pose.as_deref() == Some("4")
            && let Geometry::Circle { center, .. } = &mut f.geometry
        {
            center.x += 5.0;
            center.y += 5.0;
            center.z += 5.0;
        }
    }
    let e = assemble(&features, &LabelMap::default(), &ids(&data)).unwrap_err();
    assert!(
        e.to_string().contains("pose 4") && e.to_string().contains("from its plane"),
        "{e}"
    );

    let mut features = probe(&data, &ProbeSetup::default());
    let first = features
        .iter()
        .find(|f| f.label == "base_plane")
        .map(|f| f.geometry)
        .unwrap();
    for f in features.iter_mut().filter(|f| f.label == "base_plane") {
        f.geometry = first;
    }
    let e = assemble(&features, &LabelMap::default(), &ids(&data)).unwrap_err();
    assert!(e.to_string().contains("collinear or coincident"), "{e}");
}

#[test]
fn the_cli_builds_frames_that_identify_like_the_direct_measurements() {
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_hexcal");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(exe)
            .args(args)
            .current_dir(dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let robot = std::fs::canonicalize("assets/robots/sspm.toml").unwrap();
    let robot = robot.to_str().unwrap();
    run(&[
        "simulate",
        "--robot",
        robot,
        "--poses",
        "13",
        "--seed",
        "2",
        "--out-dir",
        "s",
        "--features",
        "--inch",
    ]);
    run(&[
        "frames",
        "--features",
        "s/features.dmo",
        "--labels",
        "s/labels.toml",
        "--plan",
        "s/plan.csv",
        "--out",
        "m.csv",
    ]);
    let printed = run(&["features", "s/features.dmo"]);
    assert!(printed.starts_with("pose,feature,x,y,z,i,j,k,d\n"));
    assert_eq!(printed.lines().count(), 1 + 6 + 13 * 6);
    let a = run(&["identify", "--robot", robot, "--measurements", "m.csv"]);
    let b = run(&[
        "identify",
        "--robot",
        robot,
        "--measurements",
        "s/measurements.csv",
    ]);
    let table = |s: &str| s.lines().skip(3).take(4).collect::<Vec<_>>().join("\n");
    assert_eq!(table(&a), table(&b));
}
