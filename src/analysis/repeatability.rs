//! Positional repeatability after ISO 9283 (docs/MODEL.md, "Published results"): the repeated
//! positions of one commanded pose, their barycentre, the distances `l_j` from it, and
//! `RP = l̄ + 3·S_l`; per axis, 3 × the sample standard deviation, the paper's table.

use std::collections::BTreeMap;

use nalgebra::Vector3;

use super::AnalysisError;
use crate::measurement::PoseId;

/// The repeatability of one commanded pose (mm).
#[derive(Debug, Clone, PartialEq)]
pub struct Repeatability {
    pub pose: Option<PoseId>,
    /// Number of cycles.
    pub n: usize,
    pub barycentre: Vector3<f64>,
    /// l̄ and S_l: mean and sample standard deviation of the distances from the barycentre.
    pub mean_distance_mm: f64,
    pub std_distance_mm: f64,
    /// `RP = l̄ + 3·S_l`.
    pub rp_mm: f64,
    /// 3 × the sample standard deviation of x, y and z.
    pub axis_mm: [f64; 3],
    /// The largest distance from the barycentre.
    pub max_distance_mm: f64,
    /// Each point minus the barycentre, in cycle order (for clouds and histograms).
    pub deviations: Vec<Vector3<f64>>,
}

fn sample_std(values: impl Iterator<Item = f64> + Clone, n: usize) -> f64 {
    let mean = values.clone().sum::<f64>() / n as f64;
    let ss: f64 = values.map(|v| (v - mean).powi(2)).sum();
    (ss / (n - 1) as f64).sqrt()
}

/// ISO 9283 repeatability of `points`, the positions reached by repeating one pose.
pub fn repeatability(
    pose: Option<PoseId>,
    points: &[Vector3<f64>],
) -> Result<Repeatability, AnalysisError> {
    let n = points.len();
    if n < 3 {
        return Err(AnalysisError::TooFewCycles {
            pose: pose.map_or_else(|| "–".into(), |p| p.to_string()),
            n,
        });
    }
    let barycentre = points.iter().sum::<Vector3<f64>>() / n as f64;
    let deviations: Vec<Vector3<f64>> = points.iter().map(|p| p - barycentre).collect();
    let l = deviations.iter().map(|d| d.norm());
    let mean_distance_mm = l.clone().sum::<f64>() / n as f64;
    let std_distance_mm = sample_std(l.clone(), n);
    let axis_mm: [f64; 3] =
        std::array::from_fn(|k| 3.0 * sample_std(deviations.iter().map(move |d| d[k]), n));
    let rp_mm = mean_distance_mm + 3.0 * std_distance_mm;
    if !(rp_mm.is_finite()
        && axis_mm.iter().all(|v| v.is_finite())
        && barycentre.iter().all(|v| v.is_finite()))
    {
        return Err(AnalysisError::Overflow {
            pose: pose.map_or_else(|| "–".into(), |p| p.to_string()),
        });
    }
    Ok(Repeatability {
        pose,
        n,
        barycentre,
        mean_distance_mm,
        std_distance_mm,
        rp_mm,
        axis_mm,
        max_distance_mm: l.fold(0.0, f64::max),
        deviations,
    })
}

/// Repeatability of every pose of a points file: rows `(pose, point)` in file order,
/// grouped by pose id (in id order).
pub fn repeatability_by_pose(
    rows: &[(Option<PoseId>, Vector3<f64>)],
) -> Result<Vec<Repeatability>, AnalysisError> {
    let mut groups: BTreeMap<Option<PoseId>, Vec<Vector3<f64>>> = BTreeMap::new();
    for (pose, p) in rows {
        groups.entry(pose.clone()).or_default().push(*p);
    }
    groups
        .into_iter()
        .map(|(pose, pts)| repeatability(pose, &pts))
        .collect()
}

/// How much the structure shrinks the legs' clearance: RP over the mean leg clearance
/// band. Below 1, the platform repeats better than any one leg (the paper: 4.8 µm against
/// 8.3–9.9 µm).
pub fn shrink_ratio(rp_mm: f64, leg_clearance_mm: &[f64]) -> Option<f64> {
    let mean = leg_clearance_mm.iter().sum::<f64>() / leg_clearance_mm.len().max(1) as f64;
    (mean > 0.0).then(|| rp_mm / mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_points_by_hand() {
        // A square of side 2 around (1, 1, 0): every point is √2 from the barycentre.
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(2.0, 2.0, 0.0),
            Vector3::new(0.0, 2.0, 0.0),
        ];
        let r = repeatability(None, &pts).unwrap();
        assert_eq!(r.barycentre, Vector3::new(1.0, 1.0, 0.0));
        assert!((r.mean_distance_mm - 2f64.sqrt()).abs() < 1e-12);
        assert!(r.std_distance_mm.abs() < 1e-12);
        assert!((r.rp_mm - 2f64.sqrt()).abs() < 1e-12);
        // x takes 0, 2, 2, 0: sample variance 4/3.
        assert!((r.axis_mm[0] - 3.0 * (4.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(r.axis_mm[2], 0.0);
    }

    #[test]
    fn three_points_on_a_line() {
        let pts = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.0, 0.0, 5.0),
        ];
        let r = repeatability(Some(PoseId::parse("7")), &pts).unwrap();
        // Barycentre z = 2; distances 2, 1, 3: mean 2, sample std 1; RP = 5.
        assert!((r.mean_distance_mm - 2.0).abs() < 1e-12);
        assert!((r.std_distance_mm - 1.0).abs() < 1e-12);
        assert!((r.rp_mm - 5.0).abs() < 1e-12);
        assert_eq!(r.max_distance_mm, 3.0);
    }

    #[test]
    fn fewer_than_three_cycles_name_the_pose() {
        let e = repeatability(Some(PoseId::parse("4")), &[Vector3::zeros(); 2]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "pose 4: 2 cycles, ISO 9283 repeatability needs at least 3"
        );
        let rows = vec![
            (Some(PoseId::parse("1")), Vector3::zeros()),
            (Some(PoseId::parse("1")), Vector3::x()),
            (Some(PoseId::parse("1")), Vector3::y()),
            (Some(PoseId::parse("2")), Vector3::y()),
        ];
        assert!(
            repeatability_by_pose(&rows)
                .unwrap_err()
                .to_string()
                .starts_with("pose 2:")
        );
    }
}
