//! The best rigid motion between two point sets (Kabsch, [`rigid_fit`]): the first guess of a
//! session's frame from positions alone, before identification refines it.

use nalgebra::{Matrix3, Vector3};

use crate::model::Pose;

/// The best rigid motion `(R, t)` with `R a_j + t ≈ b_j` (Kabsch): the first guess of a
/// session's frame from positions alone. `None` for fewer than 3 points or collinear ones.
pub fn rigid_fit(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> Option<Pose> {
    if a.len() < 3 || a.len() != b.len() {
        return None;
    }
    let n = a.len() as f64;
    let ca = a.iter().sum::<Vector3<f64>>() / n;
    let cb = b.iter().sum::<Vector3<f64>>() / n;
    let mut h = Matrix3::zeros();
    for (p, q) in a.iter().zip(b) {
        h += (p - ca) * (q - cb).transpose();
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    // Collinear points leave a rotation about their line free.
    let sv = svd.singular_values;
    if sv.iter().filter(|s| **s > 1e-9 * sv.max()).count() < 2 {
        return None;
    }
    let mut d = Matrix3::identity();
    if (vt.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = vt.transpose() * d * u.transpose();
    let t = cb - r * ca;
    Some(Pose::from_position_rotation(t, &r))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rigid_fit_recovers_a_motion() {
        let g = Pose::new(30.0, -20.0, 5.0, 0.3, -0.1, 2.0);
        let a: Vec<Vector3<f64>> = (0..6)
            .map(|i| Vector3::new(i as f64 * 10.0, (i * i) as f64, (i % 3) as f64 * 7.0))
            .collect();
        let b: Vec<Vector3<f64>> = a.iter().map(|p| g.position + g.rotation() * p).collect();
        let fit = rigid_fit(&a, &b).unwrap();
        assert_relative_eq!(fit.position, g.position, epsilon = 1e-9);
        assert_relative_eq!(fit.rotation(), g.rotation(), epsilon = 1e-12);
    }
}
