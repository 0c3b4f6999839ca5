//! [`PlateError`]: why a plate's touched points give no features (a plane that cannot be
//! fitted or is not flat, a hole with too few wall points, on no circle or of the wrong
//! size); a leaf, so that the circle fit and the plate's features both use it.

use crate::cmm::FrameError;

/// Why a plate's touched points give no features.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlateError {
    #[error(transparent)]
    Plane(#[from] FrameError),
    #[error("{role}: {found} wall point(s), a circle needs 3")]
    TooFewWallPoints { role: &'static str, found: usize },
    #[error("{role}: the wall points lie on no circle (collinear)")]
    DegenerateCircle { role: &'static str },
    #[error(
        "{role}: plane flatness {:.1} µm, above the set-up's limit of {:.1} µm (max_flatness_mm): a point is not on the face",
        flatness_mm * 1e3,
        limit_mm * 1e3
    )]
    Flatness {
        role: &'static str,
        flatness_mm: f64,
        limit_mm: f64,
    },
    #[error(
        "{role}: diameter {measured_mm:.3} mm, expected {expected_mm:.3} mm (more than {percent:.0} % off): not the hole the prediction points at"
    )]
    Diameter {
        role: &'static str,
        measured_mm: f64,
        expected_mm: f64,
        percent: f64,
    },
}
