//! The measured orientation of docs/FORMATS.md's measurement CSV given as a quaternion
//! (`qw, qx, qy, qz`, Hamilton, active, base_from_platform, normalised on read): a
//! motion-capture export written with quaternions identifies the same robot as the same data
//! with `r11..r33`; a norm far from 1 warns, a zero one is refused; orientation columns partly
//! there, or of a kind not read, are refused naming them instead of being read as points.

use std::path::Path;

use hexcal::calib::{IdentifySettings, identify, params::to_vector};
use hexcal::io::{self, FileError, MeasurementFile};
use hexcal::measurement::MeasuredKind;
use hexcal::model::Robot;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

use crate::common::fixtures::jugglebot;

fn robot() -> Robot {
    io::read_robot(&jugglebot("robot.toml")).unwrap().robot
}

/// The Jugglebot's recording as header names and rows of cells (comments dropped).
fn jugglebot_rows() -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(jugglebot("measurements.csv")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let split = |l: &str| l.split(',').map(str::to_string).collect::<Vec<_>>();
    let header = split(lines.next().unwrap());
    (header, lines.map(split).collect())
}

/// The Jugglebot's recording as a motion-capture system would export it: each rotation matrix
/// as its quaternion, the columns shuffled; `q` may change each row's `[w, x, y, z]`.
fn quaternion_export(q: impl Fn(usize, [f64; 4]) -> [f64; 4]) -> String {
    let (header, rows) = jugglebot_rows();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let order = [
        "qx", "z", "pose", "l4", "qz", "l1", "x", "l6", "qw", "l2", "y", "l5", "qy", "l3",
    ];
    let mut s = String::from("# a motion-capture export, orientation as quaternions\n");
    s.push_str(&order.join(","));
    s.push('\n');
    for (i, row) in rows.iter().enumerate() {
        let r: Vec<f64> = [
            "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33",
        ]
        .iter()
        .map(|c| row[col(c)].parse().unwrap())
        .collect();
        let m = Matrix3::from_row_slice(&r);
        let u = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
        let [w, x, y, z] = q(i, [u.w, u.i, u.j, u.k]);
        let cells: Vec<String> = order
            .iter()
            .map(|c| match *c {
                "qw" => format!("{w}"),
                "qx" => format!("{x}"),
                "qy" => format!("{y}"),
                "qz" => format!("{z}"),
                other => row[col(other)].clone(),
            })
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

fn parse(text: &str) -> Result<MeasurementFile, FileError> {
    io::parse_measurements(text, Path::new("mocap.csv"), &robot())
}

/// 1-based line of data row `row` (0-based) in [`quaternion_export`]'s text.
fn line_of(row: usize) -> usize {
    row + 3
}

#[test]
fn a_quaternion_export_identifies_the_same_robot_as_its_rotation_matrices() {
    let robot = robot();
    let matrices = io::read_measurements(&jugglebot("measurements.csv"), &robot).unwrap();
    let quaternions = parse(&quaternion_export(|_, q| q)).unwrap();
    assert!(
        quaternions.warnings.is_empty(),
        "{:?}",
        quaternions.warnings
    );
    assert_eq!(quaternions.measurements.len(), matrices.measurements.len());
    for (a, b) in matrices.measurements.iter().zip(&quaternions.measurements) {
        assert_eq!((&a.id, a.kind), (&b.id, MeasuredKind::Frame));
        assert_eq!(a.commanded_legs, b.commanded_legs);
        assert_eq!(a.measured.position, b.measured.position);
        let d = (a.measured.rotation() - b.measured.rotation()).amax();
        assert!(d < 1e-12, "pose {}: rotations differ by {d:e}", a.id);
    }
    let options = IdentifySettings::default().to_options(&robot).unwrap();
    let a = identify(&robot, &matrices.measurements, &options).unwrap();
    let b = identify(&robot, &quaternions.measurements, &options).unwrap();
    let d = (to_vector(&a.robot) - to_vector(&b.robot)).amax();
    assert!(d < 1e-9, "parameters differ by {d:e} mm");
}

#[test]
fn a_quaternion_far_from_unit_norm_warns_naming_the_line_and_is_normalised() {
    let exact = parse(&quaternion_export(|_, q| q)).unwrap();
    // Row 2 twice too long; row 4 off by rounding only, under the 1e-3 threshold.
    let scaled = parse(&quaternion_export(|i, q| match i {
        2 => q.map(|c| 2.0 * c),
        4 => q.map(|c| (1.0 + 1e-4) * c),
        _ => q,
    }))
    .unwrap();
    assert_eq!(scaled.warnings.len(), 1, "{:?}", scaled.warnings);
    let w = &scaled.warnings[0];
    for needle in [
        "mocap.csv",
        &format!("line {} (‖q‖ = 2.000000)", line_of(2)),
        "normalised",
        "1e-3",
    ] {
        assert!(w.contains(needle), "{w} lacks {needle}");
    }
    assert!(!w.contains(&format!("line {}", line_of(4))), "{w}");
    for (a, b) in exact.measurements.iter().zip(&scaled.measurements) {
        assert!((a.measured.angles - b.measured.angles).amax() < 1e-12);
    }
}

#[test]
fn a_zero_or_non_finite_quaternion_is_refused_naming_line_and_column() {
    let e = parse(&quaternion_export(|i, q| if i == 5 { [0.0; 4] } else { q })).unwrap_err();
    assert_eq!(e.line, Some(line_of(5)));
    assert_eq!(
        e.field.as_deref(),
        Some("columns 'qw', 'qx', 'qy', 'qz'"),
        "{e}"
    );
    assert!(e.to_string().contains("norm 0"), "{e}");
    let e = parse(&quaternion_export(|i, q| {
        if i == 7 {
            [q[0], f64::NAN, q[2], q[3]]
        } else {
            q
        }
    }))
    .unwrap_err();
    assert_eq!(
        (e.line, e.field.as_deref()),
        (Some(line_of(7)), Some("column 'qx'"))
    );
    // Finite cells whose norm overflows are no rotation either.
    let e = parse(&quaternion_export(
        |i, q| if i == 1 { [1e200; 4] } else { q },
    ))
    .unwrap_err();
    assert_eq!(e.line, Some(line_of(1)));
    assert!(e.to_string().contains("norm inf"), "{e}");
}

/// The Jugglebot's file with its header's columns renamed or dropped by `edit`.
fn with_header(edit: impl Fn(&str) -> Option<String>) -> String {
    let (header, rows) = jugglebot_rows();
    let keep: Vec<Option<String>> = header.iter().map(|h| edit(h)).collect();
    let mut s = String::new();
    for line in std::iter::once(&header).chain(&rows) {
        let cells: Vec<&str> = line
            .iter()
            .zip(&keep)
            .filter(|(_, k)| k.is_some())
            .map(|(c, _)| c.as_str())
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    let names: Vec<&str> = keep.iter().flatten().map(String::as_str).collect();
    let first = s.find('\n').unwrap();
    format!("{}{}", names.join(","), &s[first..])
}

#[test]
fn orientation_columns_partly_there_or_of_an_unknown_kind_are_refused_naming_them() {
    let e = parse(&with_header(|h| (h != "r22").then(|| h.to_string()))).unwrap_err();
    assert_eq!(e.line, Some(1));
    assert!(
        e.field
            .as_deref()
            .unwrap()
            .starts_with("columns 'r11', 'r12'"),
        "{e}"
    );
    for needle in ["partly", "missing column 'r22'", "qw, qx, qy, qz", "point"] {
        assert!(e.message.contains(needle), "{e} lacks {needle}");
    }

    // Three of the four quaternion columns: refused, not read as points.
    let e = parse(&quaternion_export(|_, q| q).replace("qy", "other")).unwrap_err();
    assert_eq!(e.line, Some(2));
    assert_eq!(e.field.as_deref(), Some("columns 'qw', 'qx', 'qz'"), "{e}");
    assert!(e.message.contains("missing column 'qy'"), "{e}");

    let renamed = |h: &str| {
        Some(match h {
            "r11" => "roll".into(),
            "r12" => "pitch".into(),
            "r13" => "yaw".into(),
            h if h.starts_with('r') => format!("extra_{h}"),
            h => h.into(),
        })
    };
    let e = parse(&with_header(renamed)).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("columns 'roll', 'pitch', 'yaw'"));
    assert!(e.message.contains("kind hexcal does not read"), "{e}");
}

#[test]
fn files_read_before_quaternions_read_the_same() {
    let robot = robot();
    let matrices = io::read_measurements(&jugglebot("measurements.csv"), &robot).unwrap();
    // A full matrix wins over other orientation columns, complete or not, as before.
    let plain = with_header(|h| Some(h.to_string()));
    let mut lines = plain.lines();
    let mut extra = format!("{},qw,roll\n", lines.next().unwrap());
    for l in lines {
        extra.push_str(&format!("{l},1,0\n"));
    }
    let back = parse(&extra).unwrap();
    for (a, b) in matrices.measurements.iter().zip(&back.measurements) {
        assert_eq!(a.measured, b.measured);
    }
    // Position alone stays a point measurement.
    let points = parse(&with_header(|h| {
        (!h.starts_with('r')).then(|| h.to_string())
    }))
    .unwrap();
    assert!(
        points
            .measurements
            .iter()
            .all(|m| m.kind == MeasuredKind::Point)
    );
}

#[test]
fn the_accuracy_reader_takes_quaternions_and_warns() {
    let head = "pose,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma,x,y,z";
    let gamma: f64 = 0.3;
    let (s, c) = (gamma / 2.0).sin_cos();
    let text = format!(
        "{head},qz,qw,qx,qy\n1,0,0,100,0,0,0.3,0,0,100,{s},{c},0,0\n2,0,0,100,0,0,0.3,0,0,100,{},{},0,0\n",
        3.0 * s,
        3.0 * c
    );
    let file = io::accuracy::parse_commanded_poses(&text, Path::new("acc.csv")).unwrap();
    for r in &file.rows {
        assert_eq!(r.kind, MeasuredKind::Frame);
        assert!(
            (r.measured.angles.z - gamma).abs() < 1e-15,
            "{:?}",
            r.measured
        );
    }
    assert_eq!(file.warnings.len(), 1);
    assert!(
        file.warnings[0].contains("acc.csv: ")
            && file.warnings[0].contains("line 3 (‖q‖ = 3.000000)"),
        "{:?}",
        file.warnings
    );
}
