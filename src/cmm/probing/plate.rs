//! A plate's features from its touched points ([`plate_features`], [`PlateResult`]): the
//! plane's points as they are, each hole's centre as the least-squares circle of its wall,
//! the flatness and the holes' diameters checked.

use nalgebra::Vector3;

use super::circle::{FittedCircle, fit_circle};
use super::error::PlateError;
use super::program::PlateProgram;
use super::setup::ProbeSetup;
use crate::cmm::{Feature, FittedPlane, Geometry, fit_plane};

/// A hole whose measured diameter differs from the nominal one by more than this fraction
/// is not the hole the prediction points at (docs/FORMATS.md: "a diameter 10 % off").
pub const DIAMETER_TOLERANCE: f64 = 0.10;

/// A plate's features from its touched points (in the program's order): the plane's points,
/// and each hole as a circle feature with the plane's normal and its diameter. The holes'
/// diameters are checked against the set-up's.
pub fn plate_features(
    program: &PlateProgram,
    touched: &[Vec<Vector3<f64>>; 3],
    pose: Option<&str>,
    setup: &ProbeSetup,
) -> Result<PlateResult, PlateError> {
    let roles = program.plate.roles();
    let source = |what: &str| match pose {
        Some(p) => format!("pose {p}, {what}"),
        None => format!("base, {what}"),
    };
    let plane_features: Vec<Feature> = touched[0]
        .iter()
        .enumerate()
        .map(|(i, p)| Feature {
            label: roles[0].name().into(),
            pose: pose.map(str::to_string),
            geometry: Geometry::Point(*p),
            source: source(&format!("{} point {}", roles[0].name(), i + 1)),
        })
        .collect();
    let refs: Vec<&Feature> = plane_features.iter().collect();
    let mut plane = fit_plane(roles[0], &refs)?;
    if plane.normal.dot(&program.normal) < 0.0 {
        plane.normal = -plane.normal;
    }
    if plane.flatness_max_mm > setup.max_flatness_mm {
        return Err(PlateError::Flatness {
            role: roles[0].name(),
            flatness_mm: plane.flatness_max_mm,
            limit_mm: setup.max_flatness_mm,
        });
    }
    let expected = setup.reported_hole_diameter_mm();
    let mut circles = Vec::with_capacity(2);
    for (k, role) in [roles[1], roles[2]].into_iter().enumerate() {
        let c = fit_circle(role, &touched[k + 1], &plane)?;
        let off = (c.diameter_mm - expected).abs() / expected;
        if off > DIAMETER_TOLERANCE {
            return Err(PlateError::Diameter {
                role: role.name(),
                measured_mm: c.diameter_mm,
                expected_mm: expected,
                percent: DIAMETER_TOLERANCE * 100.0,
            });
        }
        circles.push((role, c));
    }
    let mut features = plane_features;
    for (role, c) in &circles {
        features.push(Feature {
            label: role.name().into(),
            pose: pose.map(str::to_string),
            geometry: Geometry::Circle {
                center: c.center,
                normal: Some(plane.normal),
                diameter: Some(c.diameter_mm),
            },
            source: source(role.name()),
        });
    }
    Ok(PlateResult {
        features,
        plane,
        circles: [circles[0].1, circles[1].1],
    })
}

/// A plate's features and the fits they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateResult {
    /// Plane points, then the centre and marker circles (the features CSV's rows).
    pub features: Vec<Feature>,
    pub plane: FittedPlane,
    /// Centre hole, marker hole.
    pub circles: [FittedCircle; 2],
}
