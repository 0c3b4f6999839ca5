//! The machine a server drives, as the protocol sees it: where the tool is, home, a move,
//! and a point measurement with its approach, search and retract.

use nalgebra::Vector3;

/// Why a move or a probing did not happen.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MachineError {
    /// Nothing was touched between the approach point and the end of the search (1006).
    #[error("no surface between the approach point and the end of the search")]
    SurfaceNotFound,
    /// The probe is in contact where it should move freely: the approach point lies inside
    /// material (1001).
    #[error("the probe touches material at the approach point")]
    IllegalTouch,
    /// A point outside the machine's volume (1008).
    #[error("({:.3}, {:.3}, {:.3}) mm lies outside the machine's volume", point.x, point.y, point.z)]
    OutOfVolume { point: Vector3<f64> },
    /// Anything else, in words (0511; 1005 during `Home()`).
    #[error("{0}")]
    Failed(String),
}

/// One point measurement (spec 6.3.2.13), in machine coordinates (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probing {
    /// The nominal surface point.
    pub target: Vector3<f64>,
    /// The unit direction the probe comes from (away from the surface).
    pub ijk: Vector3<f64>,
    /// The probe starts this far from the target along `ijk` (`Tool.PtMeasPar.Approach`) …
    pub approach_mm: f64,
    /// … and searches up to this far beyond it along `−ijk` (`Tool.PtMeasPar.Search`).
    pub search_mm: f64,
    /// After a touch it moves this far back along `ijk` from the touched point, or to the
    /// approach point when negative (`Tool.PtMeasPar.Retract`).
    pub retract_mm: f64,
}

impl Probing {
    pub fn approach_point(&self) -> Vector3<f64> {
        self.target + self.ijk * self.approach_mm
    }

    pub fn search_end(&self) -> Vector3<f64> {
        self.target - self.ijk * self.search_mm
    }

    /// Where the probe stands after touching `touched`.
    pub fn retracted(&self, touched: &Vector3<f64>) -> Vector3<f64> {
        if self.retract_mm >= 0.0 {
            touched + self.ijk * self.retract_mm
        } else {
            self.approach_point()
        }
    }
}

/// The machine a [`Server`] drives: positions in machine coordinates (mm) of the active
/// tool's centre.
pub trait Machine: Send {
    /// Where the tool is now.
    fn position(&self) -> Vector3<f64>;
    /// Moves to the machine's home position.
    fn home(&mut self) -> Result<(), MachineError>;
    /// Moves to `target` (a `GoTo`).
    fn move_to(&mut self, target: &Vector3<f64>) -> Result<(), MachineError>;
    /// Moves to the approach point, probes along `−ijk` and returns the touched surface
    /// point (the tip radius corrected, as a spec server reports it), standing at the
    /// retract point afterwards.
    fn probe(&mut self, probing: &Probing) -> Result<Vector3<f64>, MachineError>;
}

impl<M: Machine + ?Sized> Machine for Box<M> {
    fn position(&self) -> Vector3<f64> {
        (**self).position()
    }
    fn home(&mut self) -> Result<(), MachineError> {
        (**self).home()
    }
    fn move_to(&mut self, target: &Vector3<f64>) -> Result<(), MachineError> {
        (**self).move_to(target)
    }
    fn probe(&mut self, probing: &Probing) -> Result<Vector3<f64>, MachineError> {
        (**self).probe(probing)
    }
}
