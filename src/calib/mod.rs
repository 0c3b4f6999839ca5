//! Calibration: the 42-parameter error model (Eq. 7–12), identification by the paper's loop
//! or the inverse-kinematics residual (Sec. 1.3, Eq. 13–14), the settings every front end
//! identifies with ([`IdentifySettings`]), and the error measures that compare a model with
//! measurements. Pure nalgebra f64; no I/O.

pub mod choice;
pub mod cross;
pub mod error_model;
pub mod fit;
pub mod identify;
pub mod metrics;
pub mod params;
pub mod run;
pub mod settings;
pub mod setup;

pub use choice::{CandidateScore, ModelChoice, ModelRequest, ModelRequestError, choose_model};
pub use cross::{CrossValidation, cross_validate};
pub use fit::{NotFit, check_fit};
pub use identify::{
    CalibError, Combination, Identification, IdentifyOptions, MIN_POSES, Method, NoiseModel,
    Outlier, Registered, Weighting, identify, identify_with_progress, register_frames,
};
pub use metrics::{
    ErrorSummary, PoseError, compensation_errors, pose_errors, pose_errors_in, summarize,
};
pub use params::{PARAMETERS, ParameterSet};
pub use run::{
    CalibrationRun, MODEL_CHECK_STARTED, ModelCheck, NamedData, RunError, SetErrors,
    UNEXPLAINED_VARIANCE,
};
pub use settings::{IdentifySettings, SettingsError};
pub use setup::{Layout, ModelParts, ModelPartsError, SessionFrames};
