//! The probing program's unit tests: exact touches give the plate frame back, tip centres
//! need the tip radius, bad set-ups name their key, the circle fit is exact on a circle.

use nalgebra::Vector3;

use super::*;
use crate::cmm::{FittedPlane, Role};

fn touched_exactly(program: &PlateProgram, offset_along_ijk: f64) -> [Vec<Vector3<f64>>; 3] {
    program.features.clone().map(|f| {
        f.iter()
            .map(|t| t.point + t.ijk * offset_along_ijk)
            .collect()
    })
}

#[test]
fn exact_touches_give_the_plate_frame_back() {
    let setup = ProbeSetup::default();
    setup.validate().unwrap();
    let m = setup.mcs_from_base();
    let program = plate_targets(Plate::Base, &m, &setup);
    assert_eq!(program.features[0].len(), 4);
    // The first plane point on +x of the plate.
    let x_axis = m.fixed_view::<3, 1>(0, 0).into_owned();
    let first = program.features[0][0].point - setup.base_pose.position;
    assert!((first - x_axis * 70.0).norm() < 1e-12);
    let result = plate_features(&program, &touched_exactly(&program, 0.0), None, &setup).unwrap();
    assert!((result.circles[0].diameter_mm - 10.0).abs() < 1e-9);
    assert!((result.circles[0].center - setup.base_pose.position).norm() < 1e-9);
    assert!(result.plane.flatness_max_mm < 1e-9);
    assert_eq!(result.features.len(), 6);
}

#[test]
fn a_server_reporting_tip_centres_needs_the_tip_radius() {
    let mut setup = ProbeSetup::default();
    let program = plate_targets(Plate::Platform, &setup.mcs_from_base(), &setup);
    let touched = touched_exactly(&program, 3.0);
    let e = plate_features(&program, &touched, Some("7"), &setup).unwrap_err();
    assert!(
        matches!(e, PlateError::Diameter { measured_mm, .. } if (measured_mm - 4.0).abs() < 1e-9),
        "{e}"
    );
    setup.tip_radius_mm = 3.0;
    let r = plate_features(&program, &touched, Some("7"), &setup).unwrap();
    // The hole centres stay on the axis; the plane moves by the radius.
    let n = program.normal;
    assert!((r.circles[0].center - (setup.base_pose.position + n * 3.0)).norm() < 1e-9);
}

#[test]
fn bad_set_ups_name_their_key() {
    let s = ProbeSetup {
        points_per_plane: 2,
        ..Default::default()
    };
    assert_eq!(s.validate().unwrap_err().key, "points_per_plane");
    let s = ProbeSetup {
        platform_points_radius_mm: 25.0,
        ..Default::default()
    };
    assert_eq!(s.validate().unwrap_err().key, "platform_points_radius_mm");
    let s = ProbeSetup {
        hole_depth_mm: -1.0,
        ..Default::default()
    };
    assert_eq!(s.validate().unwrap_err().key, "hole_depth_mm");
}

#[test]
fn circle_fit_is_exact_on_a_circle_and_reports_roundness() {
    let plane = FittedPlane {
        point: Vector3::new(1.0, 2.0, 3.0),
        normal: Vector3::new(0.0, 0.0, 1.0),
        flatness_rms_mm: 0.0,
        flatness_max_mm: 0.0,
        points: 3,
    };
    let c = Vector3::new(5.0, -4.0, 3.0);
    let pts: Vec<_> = (0..5)
        .map(|k| {
            let a = 0.3 + k as f64;
            c + Vector3::new(a.cos(), a.sin(), 0.0) * 4.5 - Vector3::z() * 2.0
        })
        .collect();
    let f = fit_circle(Role::BaseCenter, &pts, &plane).unwrap();
    assert!((f.center - c).norm() < 1e-10);
    assert!((f.diameter_mm - 9.0).abs() < 1e-10);
    assert!(f.roundness_mm < 1e-10);
    let line: Vec<_> = (0..4).map(|k| Vector3::new(k as f64, 0.0, 3.0)).collect();
    assert!(fit_circle(Role::BaseCenter, &line, &plane).is_err());
}
