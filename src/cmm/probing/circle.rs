//! A hole's least-squares circle from its wall points, in the plate's plane
//! ([`fit_circle`], [`FittedCircle`]): an algebraic (Kåsa) fit, then Gauss–Newton on the
//! geometric distances, with its roundness.

use nalgebra::{Matrix3, Vector3};

use super::error::PlateError;
use crate::cmm::{FittedPlane, Role};

/// A hole's least-squares circle: centre (projected onto the plate's plane), diameter and
/// the largest distance of a wall point from the circle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedCircle {
    pub center: Vector3<f64>,
    pub diameter_mm: f64,
    pub roundness_mm: f64,
}

/// The least-squares circle (algebraic fit, then Gauss–Newton on the distances) of points
/// projected onto the plane.
pub fn fit_circle(
    role: Role,
    points: &[Vector3<f64>],
    plane: &FittedPlane,
) -> Result<FittedCircle, PlateError> {
    if points.len() < 3 {
        return Err(PlateError::TooFewWallPoints {
            role: role.name(),
            found: points.len(),
        });
    }
    let n = plane.normal.normalize();
    // An orthonormal basis of the plane.
    let seed = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = n.cross(&seed).normalize();
    let v = n.cross(&u);
    let origin = plane.point;
    let local: Vec<(f64, f64)> = points
        .iter()
        .map(|p| {
            let d = p - origin;
            (d.dot(&u), d.dot(&v))
        })
        .collect();
    // Kåsa: x² + y² + D x + E y + F = 0, linear in D, E, F; shifted to the mean for
    // conditioning.
    let (mx, my) = local
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (mx / local.len() as f64, my / local.len() as f64);
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for (x, y) in &local {
        let (x, y) = (x - mx, y - my);
        let row = Vector3::new(x, y, 1.0);
        ata += row * row.transpose();
        atb += row * -(x * x + y * y);
    }
    let sol = ata
        .lu()
        .solve(&atb)
        .filter(|s| s.iter().all(|x| x.is_finite()))
        .ok_or(PlateError::DegenerateCircle { role: role.name() })?;
    let (mut cx, mut cy) = (-0.5 * sol.x, -0.5 * sol.y);
    let r2 = cx * cx + cy * cy - sol.z;
    if r2.is_nan() || r2 <= 0.0 {
        return Err(PlateError::DegenerateCircle { role: role.name() });
    }
    let mut r = r2.sqrt();
    // Gauss–Newton on the geometric distances |p − c| − r.
    for _ in 0..20 {
        let mut jtj = Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for (x, y) in &local {
            let (dx, dy) = (x - mx - cx, y - my - cy);
            let d = (dx * dx + dy * dy).sqrt().max(1e-12);
            let row = Vector3::new(-dx / d, -dy / d, -1.0);
            let res = d - r;
            jtj += row * row.transpose();
            jtr += row * res;
        }
        let Some(step) = jtj.lu().solve(&(-jtr)) else {
            break;
        };
        cx += step.x;
        cy += step.y;
        r += step.z;
        if step.norm() < 1e-13 {
            break;
        }
    }
    if !(r.is_finite() && r > 0.0) {
        return Err(PlateError::DegenerateCircle { role: role.name() });
    }
    let roundness_mm = local
        .iter()
        .map(|(x, y)| (((x - mx - cx).powi(2) + (y - my - cy).powi(2)).sqrt() - r).abs())
        .fold(0.0, f64::max);
    Ok(FittedCircle {
        center: origin + u * (cx + mx) + v * (cy + my),
        diameter_mm: 2.0 * r,
        roundness_mm,
    })
}
