//! Probing with a [`LiveSession`]: the base once, where the set-up puts it, then each pose's
//! platform where the robot model puts it for the commanded legs; every touch checked against
//! its target, a plate that disagrees with the prediction (no surface, a touch far off, not
//! flat, a hole of the wrong size) probed once more, then left out.

use nalgebra::{Matrix4, Vector3};

use super::{
    BaseMeasurement, Disagreement, LiveError, LiveEvent, LiveSession, PoseMeasured, PoseOutcome,
    PoseQuality, Stage, TouchError, plan,
};
use crate::cmm::probing::{
    Plate, PlateProgram, PlateResult, homogeneous, plate_features, plate_targets,
};
use crate::cmm::{Feature, FrameError, MeasuredPose, PlateFeatures, Role, measure_pose};
use crate::ippdme::ClientError;
use crate::ippdme::codes::SURFACE_NOT_FOUND;
use crate::measurement::PoseId;
use crate::model::{LEGS, Pose, Robot};

fn matrix_of(p: &Pose) -> Matrix4<f64> {
    homogeneous(&p.rotation(), &p.position)
}

impl LiveSession {
    /// Probes the base plate at the set-up's `base_pose`; its frame is the real
    /// `mcs_from_base` from then on.
    pub fn measure_base(
        &mut self,
        on_event: &mut dyn FnMut(&LiveEvent),
    ) -> Result<&BaseMeasurement, LiveError> {
        let stage = Stage::Base;
        let program = plate_targets(Plate::Base, &self.setup.mcs_from_base(), &self.setup);
        let result = self.probe_and_fit(&program, &stage, None, on_event)?;
        let result = match result {
            Ok(r) => r,
            Err(reason) => {
                return Err(LiveError::Measurement {
                    stage,
                    message: format!("the base plate is not where the set-up puts it: {reason}"),
                });
            }
        };
        let base =
            BaseMeasurement::from_features(result.features, &program.normal).map_err(|e| {
                LiveError::Measurement {
                    stage: Stage::Base,
                    message: e.to_string(),
                }
            })?;
        Ok(self.base.insert(base))
    }

    /// Where the platform's plate frame is predicted in the machine for `legs`.
    pub fn predict(&self, robot: &Robot, legs: &[f64; LEGS]) -> Option<(Pose, Matrix4<f64>)> {
        let base = self.base.as_ref()?;
        let fk = robot.forward_kinematics_commanded(legs);
        fk.converged
            .then(|| (fk.pose, base.frame.mcs_from_plate * matrix_of(&fk.pose)))
    }

    /// Probes one pose's platform where `robot` puts it for the commanded `legs` in the
    /// measured base frame; probes once more when it disagrees with the prediction.
    pub fn measure_pose(
        &mut self,
        id: &PoseId,
        legs: &[f64; LEGS],
        robot: &Robot,
        on_event: &mut dyn FnMut(&LiveEvent),
    ) -> Result<PoseOutcome, LiveError> {
        let stage = Stage::Pose(id.clone());
        let Some(base) = self.base.clone() else {
            return Err(LiveError::Measurement {
                stage,
                message: "the base is not measured yet".into(),
            });
        };
        let (predicted, mcs_from_platform) =
            self.predict(robot, legs)
                .ok_or_else(|| LiveError::Measurement {
                    stage: stage.clone(),
                    message:
                        "the robot model's forward kinematics does not converge for these legs"
                            .into(),
                })?;
        let program = plate_targets(Plate::Platform, &mcs_from_platform, &self.setup);
        let pose_name = id.to_string();
        let mut reason = String::new();
        for attempt in 1..=2 {
            if attempt == 2 {
                on_event(&LiveEvent::Retrying {
                    stage: stage.clone(),
                    reason: reason.clone(),
                });
            }
            let platform = match self.probe_and_fit(&program, &stage, Some(&pose_name), on_event)? {
                Ok(p) => p,
                Err(why) => {
                    reason = why.to_string();
                    continue;
                }
            };
            match self.frame_of(&base, &platform) {
                Ok(measured) => {
                    let quality = PoseQuality {
                        plane: platform.plane,
                        diameters_mm: platform.circles.map(|c| c.diameter_mm),
                        expected_diameter_mm: self.setup.reported_hole_diameter_mm(),
                        from_prediction_mm: (measured.pose.position - predicted.position).norm(),
                        attempts: attempt,
                    };
                    return Ok(PoseOutcome::Measured(Box::new(PoseMeasured {
                        id: id.clone(),
                        commanded_legs: *legs,
                        predicted,
                        measured,
                        features: platform.features,
                        quality,
                    })));
                }
                Err(e) => reason = e.to_string(),
            }
        }
        Ok(PoseOutcome::LeftOut {
            id: id.clone(),
            reason,
        })
    }

    fn frame_of(
        &self,
        base: &BaseMeasurement,
        platform: &PlateResult,
    ) -> Result<MeasuredPose, FrameError> {
        let (bp, bc, bm) = split(&base.features, Plate::Base.roles());
        let (pp, pc, pm) = split(&platform.features, Plate::Platform.roles());
        let missing = |role: Role| FrameError::TooFewPlanePoints {
            role: role.name(),
            found: 0,
            sources: "no such feature".into(),
        };
        let base_features = PlateFeatures {
            plane: &bp,
            center: bc.ok_or_else(|| missing(Role::BaseCenter))?,
            marker: bm.ok_or_else(|| missing(Role::BaseMarker))?,
        };
        let platform_features = PlateFeatures {
            plane: &pp,
            center: pc.ok_or_else(|| missing(Role::PlatformCenter))?,
            marker: pm.ok_or_else(|| missing(Role::PlatformMarker))?,
        };
        measure_pose(base_features, platform_features)
    }

    /// Probes a plate's program. `Ok(Err(disagreement))` when the plate disagrees with the
    /// prediction (no surface where expected, a touch far from its target or not a point,
    /// a plane not flat, a hole of the wrong size): the caller may probe again. A path that
    /// leaves the set-up's work volume is refused before anything is sent; other server
    /// errors stop the measurement.
    fn probe_and_fit(
        &mut self,
        program: &PlateProgram,
        stage: &Stage,
        pose: Option<&str>,
        on_event: &mut dyn FnMut(&LiveEvent),
    ) -> Result<Result<PlateResult, Disagreement>, LiveError> {
        if let Some(why) = plan::program_problem(program, &self.setup) {
            return Err(LiveError::Measurement {
                stage: stage.clone(),
                message: format!("{why}; nothing was sent to the CMM for it"),
            });
        }
        match self.probe_plate(program, stage, on_event) {
            Ok(Ok(touched)) => Ok(
                plate_features(program, &touched, pose, &self.setup).map_err(Disagreement::from)
            ),
            Ok(Err(why)) => Ok(Err(why)),
            Err(ClientError::Server { command, error }) if error.code == SURFACE_NOT_FOUND => {
                // The server is in its error state until cleared; the pose may be retried.
                self.client
                    .clear_all_errors()
                    .map_err(|e| LiveError::client(stage, e))?;
                Ok(Err(Disagreement::NoSurface { command, error }))
            }
            Err(e) => Err(LiveError::client(stage, e)),
        }
    }

    /// Probes every point of a plate, or stops at the first touch that fails its check
    /// (`Ok(Err(why))`, the probe taken back out the way it came).
    fn probe_plate(
        &mut self,
        program: &PlateProgram,
        stage: &Stage,
        on_event: &mut dyn FnMut(&LiveEvent),
    ) -> Result<Result<Touched, Disagreement>, ClientError> {
        let n = program.normal;
        let clearance = self.setup.clearance_mm;
        let tolerance = self.setup.point_tolerance();
        // A server that reports the tip's centre reports each touch this far along IJK.
        let tip = self.setup.tip_radius_mm;
        let of = program.features.iter().map(Vec::len).sum();
        let mut index = 0;
        let mut touched: Touched = Default::default();
        let c = &mut self.client;
        for (k, feature) in program.features.iter().enumerate() {
            if k > 0 {
                // Into the hole along its axis, from above the face.
                c.goto(&program.safe_points[k])?;
                c.goto(&program.hole_bottoms[k - 1])?;
            }
            for t in feature {
                if k == 0 {
                    c.goto(&(t.point + n * clearance))?;
                }
                let checked = match c.pt_meas(&t.point, &t.ijk) {
                    Ok(p) => check_touch(&p, &(t.point + t.ijk * tip), tolerance).map(|()| p),
                    // A whole reply whose data cannot be taken: the touch failed, the
                    // conversation did not.
                    Err(e @ ClientError::BadData { .. }) => Err(TouchError::BadData(e)),
                    Err(e) => return Err(e),
                };
                let p = match checked {
                    Ok(p) => p,
                    Err(why) => {
                        if k == 0 {
                            c.goto(&(t.point + n * clearance))?;
                        } else {
                            c.goto(&program.hole_bottoms[k - 1])?;
                            c.goto(&program.safe_points[k])?;
                        }
                        return Ok(Err(Disagreement::Touch {
                            role: t.role.name(),
                            index: touched[k].len() + 1,
                            why,
                        }));
                    }
                };
                index += 1;
                on_event(&LiveEvent::Touched {
                    stage: stage.clone(),
                    role: t.role,
                    point: p,
                    index,
                    of,
                });
                touched[k].push(p);
                if k == 0 {
                    c.goto(&(t.point + n * clearance))?;
                }
            }
            if k > 0 {
                // Out of the hole the way it came in.
                c.goto(&program.hole_bottoms[k - 1])?;
                c.goto(&program.safe_points[k])?;
            }
        }
        if let Some(park) = &self.setup.park_mm {
            c.goto(park)?;
        }
        Ok(Ok(touched))
    }
}

/// The points touched on a plate: its plane, its centre hole's wall, its marker hole's.
type Touched = [Vec<Vector3<f64>>; 3];

/// Whether a touched point is where it was sent, within `tolerance` (mm): a point farther
/// off is another surface, or no touch at all, and is never built into a feature.
fn check_touch(p: &Vector3<f64>, target: &Vector3<f64>, tolerance: f64) -> Result<(), TouchError> {
    let off = (p - target).norm();
    if !off.is_finite() {
        return Err(TouchError::NotFinite);
    }
    if off > tolerance {
        return Err(TouchError::FarOff {
            point: *p,
            off_mm: off,
            tolerance_mm: tolerance,
        });
    }
    Ok(())
}

/// A plate's plane points, centre and marker among `features`, by role name.
fn split(
    features: &[Feature],
    roles: [Role; 3],
) -> (Vec<&Feature>, Option<&Feature>, Option<&Feature>) {
    let plane = features
        .iter()
        .filter(|f| f.label == roles[0].name())
        .collect();
    let find = |r: Role| features.iter().find(|f| f.label == r.name());
    (plane, find(roles[1]), find(roles[2]))
}
