//! Live measurement (issue 15; docs/FORMATS.md, "Live measurement"): a CMM driven over
//! I++ DME, plate by plate and pose by pose. [`LiveSession`] opens the session (version,
//! machine class, tools, homing, the probe), probes the base once, which gives the real
//! `mcs_from_base`, then probes each pose's platform where the robot model puts it for the
//! commanded legs, builds the frame as the CMM import builds it and checks it; a pose whose
//! features disagree with the prediction is probed once more, then left out.
//!
//! Front ends (`hexcal measure`, the window's Measure panel) own the files and the moves;
//! this module owns the order of commands, the checks and the wording of what went wrong.

pub mod moves;
pub mod plan;
pub mod record;

use std::time::Duration;

use nalgebra::{Matrix4, Vector3};

use crate::cmm::probing::{
    Plate, PlateError, PlateProgram, PlateResult, ProbeSetup, homogeneous, plate_features,
    plate_targets,
};
use crate::cmm::{
    Feature, FrameError, Geometry, MeasuredPose, PlateFeatures, PlateFrame, Role, fit_plane,
    measure_pose, plate_frame,
};
use crate::ippdme::{AbortHandle, Client, ClientError};
use crate::measurement::PoseId;
use crate::model::{LEGS, Pose, Robot};

/// The longest wait for one command's reply unless told otherwise (s).
pub const DEFAULT_TIMEOUT_S: f64 = 60.0;
/// The longest wait a user may ask for (s): a reply later than a day is no reply.
pub const MAX_TIMEOUT_S: f64 = 86_400.0;

/// The wait for one reply from a number of seconds: positive and at most a day.
pub fn reply_timeout(seconds: f64) -> Result<Duration, String> {
    if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_TIMEOUT_S {
        Ok(Duration::from_secs_f64(seconds))
    } else {
        Err(format!(
            "expected a positive number of seconds, at most {MAX_TIMEOUT_S} (a day), found {seconds}"
        ))
    }
}

/// The error code of "Surface not found" (spec 8.2): the plate is not where the model
/// puts it, a reason to probe the pose again rather than to stop.
pub const SURFACE_NOT_FOUND: u16 = 1006;

/// Tools a measurement never uses (spec 6.3.2.14: `NoTool` cannot measure, `RefTool` is the
/// server's reference).
const NOT_PROBES: [&str; 3] = ["NoTool", "RefTool", "UnDefTool"];

/// What the server said about itself when the session opened.
#[derive(Debug, Clone, PartialEq)]
pub struct ServerInfo {
    pub address: String,
    pub dme_version: String,
    pub machine_class: String,
    pub tools: Vec<String>,
    /// The tool in use.
    pub tool: String,
    /// Whether `Home()` was sent (the machine was not homed).
    pub homed_now: bool,
}

impl ServerInfo {
    /// One line for the status bar and stderr.
    pub fn describe(&self) -> String {
        format!(
            "{}: I++ DME {}, {}, tools {}; probing with {}{}",
            self.address,
            self.dme_version,
            self.machine_class,
            self.tools.join(", "),
            self.tool,
            if self.homed_now { " (homed now)" } else { "" }
        )
    }
}

/// Where a failure happened.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stage {
    Session,
    Base,
    Pose(PoseId),
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stage::Session => f.write_str("session"),
            Stage::Base => f.write_str("base"),
            Stage::Pose(p) => write!(f, "pose {p}"),
        }
    }
}

/// Why a live measurement stopped.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    // The client's error is part of the message, not a source: the binary joins a chain
    // of sources, and the window shows one string.
    #[error("{stage}: {error}")]
    Client { stage: Stage, error: ClientError },
    #[error("{stage}: {message}")]
    Measurement { stage: Stage, message: String },
    #[error("the server has no tool '{asked}'; it lists {}", tools.join(", "))]
    NoSuchTool { asked: String, tools: Vec<String> },
    #[error("the server lists no probe (only {}): choose one with --tool", tools.join(", "))]
    NoProbe { tools: Vec<String> },
    #[error("the probe set-up: {0}")]
    Setup(crate::cmm::probing::SetupError),
}

impl From<crate::cmm::probing::SetupError> for LiveError {
    fn from(e: crate::cmm::probing::SetupError) -> Self {
        LiveError::Setup(e)
    }
}

impl LiveError {
    fn client(stage: &Stage, error: ClientError) -> Self {
        LiveError::Client {
            stage: stage.clone(),
            error,
        }
    }

    /// Whether it was an abort the user asked for.
    pub fn is_abort(&self) -> bool {
        matches!(
            self,
            LiveError::Client {
                error: ClientError::Aborted { .. },
                ..
            }
        )
    }
}

/// What the session reports as it goes, for progress lines and the 3D view.
#[derive(Debug, Clone, PartialEq)]
pub enum LiveEvent {
    /// A point was touched (machine coordinates).
    Touched {
        stage: Stage,
        role: Role,
        point: Vector3<f64>,
        /// 1-based count of points of this plate, and how many it has.
        index: usize,
        of: usize,
    },
    /// The pose disagreed with the prediction and is probed again.
    Retrying { stage: Stage, reason: String },
}

/// The base, measured once: its features and its frame (`mcs_from_base`).
#[derive(Debug, Clone, PartialEq)]
pub struct BaseMeasurement {
    pub features: Vec<Feature>,
    pub frame: PlateFrame,
}

impl BaseMeasurement {
    /// The base frame from its features (as measured earlier, read back from a features
    /// file): plane points or a fitted plane, the centre and the marker hole. `up` orients
    /// the normal (the set-up's face normal).
    pub fn from_features(features: Vec<Feature>, up: &Vector3<f64>) -> Result<Self, FrameError> {
        let plane: Vec<&Feature> = features
            .iter()
            .filter(|f| f.label == Role::BasePlane.name())
            .collect();
        let find = |role: Role| {
            features
                .iter()
                .find(|f| f.label == role.name())
                .ok_or_else(|| FrameError::TooFewPlanePoints {
                    role: role.name(),
                    found: 0,
                    sources: "no such feature".into(),
                })
        };
        let fitted = fit_plane(Role::BasePlane, &plane)?;
        let frame = plate_frame(
            Role::BasePlane,
            fitted,
            find(Role::BaseCenter)?,
            find(Role::BaseMarker)?,
            up,
        )?;
        Ok(BaseMeasurement { features, frame })
    }
}

/// How well a measured pose agrees with itself and with the prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseQuality {
    pub flatness_max_mm: f64,
    /// Measured diameters of the centre and the marker hole (mm).
    pub diameters_mm: [f64; 2],
    /// The diameter the server should report (nominal, less the tip when it reports tip
    /// centres).
    pub expected_diameter_mm: f64,
    /// Distance of the measured platform origin from the predicted one (mm).
    pub from_prediction_mm: f64,
    /// 1 when the first probing passed, 2 when it took the second.
    pub attempts: usize,
}

impl PoseQuality {
    /// The progress line's text: flatness in µm, diameters and distance to the prediction.
    pub fn describe(&self) -> String {
        format!(
            "plane flatness {:.1} µm, holes {:.3} / {:.3} mm (expected {:.3} mm), {:.3} mm from the prediction{}",
            self.flatness_max_mm * 1e3,
            self.diameters_mm[0],
            self.diameters_mm[1],
            self.expected_diameter_mm,
            self.from_prediction_mm,
            if self.attempts > 1 {
                ", on the second probing"
            } else {
                ""
            }
        )
    }
}

/// A measured pose.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseMeasured {
    pub id: PoseId,
    pub commanded_legs: [f64; LEGS],
    /// `base_from_platform` as the model predicted it.
    pub predicted: Pose,
    pub measured: MeasuredPose,
    /// The platform's features (plane points, centre and marker circles), pose-labelled.
    pub features: Vec<Feature>,
    pub quality: PoseQuality,
}

/// What became of a pose.
#[derive(Debug, Clone, PartialEq)]
pub enum PoseOutcome {
    Measured(Box<PoseMeasured>),
    /// Probed twice, disagreeing with the prediction both times: not written as good.
    LeftOut {
        id: PoseId,
        reason: String,
    },
}

/// An open I++ DME session on a CMM, with the probe chosen.
pub struct LiveSession {
    client: Client,
    pub info: ServerInfo,
    pub setup: ProbeSetup,
    base: Option<BaseMeasurement>,
}

fn matrix_of(p: &Pose) -> Matrix4<f64> {
    homogeneous(&p.rotation(), &p.position)
}

impl LiveSession {
    /// Connects and opens the session: `StartSession()`, `GetDMEVersion()`,
    /// `GetMachineClass()`, `Home()` unless `IsHomed()`, `EnumTools()`, `ChangeTool(..)`
    /// (`tool`, or the first tool that can measure), `OnPtMeasReport(X(), Y(), Z(), IJK())`,
    /// and the set-up's speeds. A failure after the connection ends the session properly.
    pub fn open(
        address: &str,
        tool: Option<&str>,
        setup: ProbeSetup,
        timeout: Duration,
    ) -> Result<LiveSession, LiveError> {
        setup.validate()?;
        let stage = Stage::Session;
        let client = Client::connect(address, timeout).map_err(|e| LiveError::client(&stage, e))?;
        let mut session = LiveSession {
            client,
            info: ServerInfo {
                address: address.to_string(),
                dme_version: String::new(),
                machine_class: String::new(),
                tools: Vec::new(),
                tool: String::new(),
                homed_now: false,
            },
            setup,
            base: None,
        };
        match session.start(tool) {
            Ok(()) => Ok(session),
            Err(e) => {
                session.close_after(&e);
                Err(e)
            }
        }
    }

    fn start(&mut self, tool: Option<&str>) -> Result<(), LiveError> {
        let stage = Stage::Session;
        let c = &mut self.client;
        let err = |e| LiveError::client(&stage, e);
        c.start_session().map_err(err)?;
        self.info.dme_version = c.dme_version().map_err(err)?;
        self.info.machine_class = c.machine_class().map_err(err)?;
        if !c.is_homed().map_err(err)? {
            c.home().map_err(err)?;
            self.info.homed_now = true;
        }
        self.info.tools = c.enum_tools().map_err(err)?;
        let chosen = match tool {
            Some(t) if self.info.tools.iter().any(|x| x == t) => t.to_string(),
            Some(t) => {
                return Err(LiveError::NoSuchTool {
                    asked: t.into(),
                    tools: self.info.tools.clone(),
                });
            }
            None => self
                .info
                .tools
                .iter()
                .find(|t| !NOT_PROBES.contains(&t.as_str()))
                .cloned()
                .ok_or_else(|| LiveError::NoProbe {
                    tools: self.info.tools.clone(),
                })?,
        };
        c.change_tool(&chosen).map_err(err)?;
        self.info.tool = chosen;
        c.on_pt_meas_report(&["X", "Y", "Z", "IJK"]).map_err(err)?;
        let s = self.setup;
        for (path, value) in [
            ("Tool.GoToPar.Speed", s.move_speed_mm_s),
            ("Tool.GoToPar.Accel", s.move_accel_mm_s2),
            ("Tool.PtMeasPar.Speed", s.probe_speed_mm_s),
            ("Tool.PtMeasPar.Accel", s.probe_accel_mm_s2),
        ] {
            if let Some(v) = value {
                c.set_prop(path, v).map_err(err)?;
            }
        }
        // Always: a server's own approach may not fit the holes (see `ProbeSetup::approach`).
        for path in ["Tool.PtMeasPar.Approach", "Tool.PtMeasPar.Retract"] {
            c.set_prop(path, s.approach()).map_err(err)?;
        }
        Ok(())
    }

    /// Sends `AbortE()` from another thread (the window's Abort button).
    pub fn abort_handle(&self) -> AbortHandle {
        self.client.abort_handle()
    }

    pub fn base(&self) -> Option<&BaseMeasurement> {
        self.base.as_ref()
    }

    /// Uses a base measured earlier (`--resume` with the features file's base rows).
    pub fn set_base(&mut self, base: BaseMeasurement) {
        self.base = Some(base);
    }

    /// The last lines of the conversation, for a message or the window's log.
    pub fn transcript(&self) -> Vec<String> {
        self.client.transcript().map(str::to_string).collect()
    }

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
                    reason = why;
                    continue;
                }
            };
            match self.frame_of(&base, &platform) {
                Ok(measured) => {
                    let quality = PoseQuality {
                        flatness_max_mm: platform.plane.flatness_max_mm,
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

    /// Probes a plate's program. `Ok(Err(reason))` when the plate disagrees with the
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
    ) -> Result<Result<PlateResult, String>, LiveError> {
        if let Some(why) = plan::program_problem(program, &self.setup) {
            return Err(LiveError::Measurement {
                stage: stage.clone(),
                message: format!("{why}; nothing was sent to the CMM for it"),
            });
        }
        match self.probe_plate(program, stage, on_event) {
            Ok(Ok(touched)) => Ok(plate_features(program, &touched, pose, &self.setup)
                .map_err(|e: PlateError| e.to_string())),
            Ok(Err(why)) => Ok(Err(why)),
            Err(ClientError::Server { command, error }) if error.code == SURFACE_NOT_FOUND => {
                // The server is in its error state until cleared; the pose may be retried.
                self.client
                    .clear_all_errors()
                    .map_err(|e| LiveError::client(stage, e))?;
                Ok(Err(format!("no surface found: {command}: {error}")))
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
    ) -> Result<Result<Touched, String>, ClientError> {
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
                    Err(e @ ClientError::BadData { .. }) => Err(e.to_string()),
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
                        return Ok(Err(format!(
                            "{} point {}: {why}",
                            t.role.name(),
                            touched[k].len() + 1
                        )));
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

    /// `ClearAllErrors()`: leaves the server's error state (after an error reply or an
    /// `AbortE()`) so that the session goes on, the base kept (the window's "Clear errors").
    pub fn clear_errors(&mut self) -> Result<(), LiveError> {
        self.client
            .clear_all_errors()
            .map_err(|e| LiveError::client(&Stage::Session, e))
    }

    /// Ends the session (`EndSession()`), after `ClearAllErrors()` when the server is in
    /// its error state.
    pub fn close(mut self) -> Result<(), LiveError> {
        let stage = Stage::Session;
        let in_error = self
            .client
            .err_status()
            .map_err(|e| LiveError::client(&stage, e))?;
        if in_error || self.client.abort_requested() {
            self.client
                .clear_all_errors()
                .map_err(|e| LiveError::client(&stage, e))?;
        }
        self.client
            .end_session()
            .map_err(|e| LiveError::client(&stage, e))
    }

    /// Ends the session after `error`, as far as the link still stands: `AbortE()` when a
    /// command is pending, then `ClearAllErrors()` and `EndSession()`, each with a short
    /// wait ([`Client::end_after_fault`]); a connection that is gone is left.
    pub fn close_after(&mut self, error: &LiveError) {
        let stands = match error {
            LiveError::Client { error, .. } => error.link_stands(),
            _ => true,
        };
        if stands {
            self.client.end_after_fault();
        }
    }
}

/// The points touched on a plate: its plane, its centre hole's wall, its marker hole's.
type Touched = [Vec<Vector3<f64>>; 3];

/// Whether a touched point is where it was sent, within `tolerance` (mm): a point farther
/// off is another surface, or no touch at all, and is never built into a feature.
fn check_touch(p: &Vector3<f64>, target: &Vector3<f64>, tolerance: f64) -> Result<(), String> {
    let off = (p - target).norm();
    if !off.is_finite() {
        return Err("the server reported a point that is not finite".into());
    }
    if off > tolerance {
        return Err(format!(
            "the probe reported ({:.3}, {:.3}, {:.3}) mm, {off:.3} mm from its target (the set-up allows {tolerance:.3} mm)",
            p.x, p.y, p.z
        ));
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

/// The features file's base rows and platform rows of a measured pose, in the features
/// CSV's convention (`pose` = `base` for the base).
pub fn features_of_base(base: &BaseMeasurement) -> Vec<Feature> {
    base.features
        .iter()
        .map(|f| Feature {
            pose: Some("base".into()),
            ..f.clone()
        })
        .collect()
}

/// A plate's geometry for the 3D view: where each of its points was touched.
pub fn touched_points(features: &[Feature]) -> Vec<Vector3<f64>> {
    features
        .iter()
        .filter_map(|f| match f.geometry {
            Geometry::Point(p) => Some(p),
            _ => None,
        })
        .collect()
}
