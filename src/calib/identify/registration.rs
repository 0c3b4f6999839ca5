//! Registration of the instruments (ARCHITECTURE.md, "Frames and tool"): each session's
//! frame and the tool fitted with the joints and legs held, from a Kabsch guess per session
//! (docs/FORMATS.md: with `base-frame` or `tool`, "before" is the nominal joints with only the
//! frames and tool fitted). Also how a set measured in sessions the calibration did not see
//! gets its frames.

use nalgebra::{DMatrix, Vector3};

use super::options::{CalibError, IdentifyOptions, Method};
use super::problem::Problem;
use super::solver::Solver;
use crate::calib::params::PARAMETERS;
use crate::calib::setup::{Layout, ModelParts, Param, SessionFrames, machine_size, rigid_fit};
use crate::measurement::Measurement;
use crate::model::Robot;

/// Fits only the frames of `data`'s sessions (and nothing else) to `robot`: how a set
/// measured in sessions the calibration did not see is compared with a model.
pub fn register_frames(
    robot: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
) -> Result<SessionFrames, CalibError> {
    let parts = ModelParts {
        base_frame: true,
        ..Default::default()
    };
    let layout = Layout::new(parts, crate::measurement::sessions(data), 0);
    let frames = first_frames(robot, data);
    let options = IdentifyOptions {
        method: Method::FkLoop,
        ..*options
    };
    Ok(register(data, &layout, (robot, &frames), true, &options)?.1)
}

/// Fits only the frame and tool columns of `layout`, the joints and legs held: the
/// registration of the instruments to a model.
pub(super) fn register(
    data: &[Measurement],
    layout: &Layout,
    (robot, frames): (&Robot, &SessionFrames),
    use_frames: bool,
    options: &IdentifyOptions,
) -> Result<(Robot, SessionFrames), CalibError> {
    let mut problem = Problem::new(
        data,
        options.method,
        layout,
        (robot, frames),
        use_frames,
        options.fk,
    );
    let x0 = layout.solver_vector(robot, frames);
    problem.set_weights(&x0, options)?;
    let (basis, scale) = (registration_basis(layout), layout.solver_scale(robot));
    let threshold = options.max_relative_std * machine_size(robot);
    let fit = Solver::new(Some(&basis), &scale, threshold, options).fit(
        &mut problem,
        x0,
        &mut |_, _| true,
    )?;
    Ok(problem.model(&fit.x))
}

/// Columns selecting the frame and tool parameters: the registration fit moves only them.
fn registration_basis(layout: &Layout) -> DMatrix<f64> {
    let cols: Vec<usize> = (PARAMETERS..layout.len())
        .filter(|&k| matches!(layout.params()[k], Param::Frame(..) | Param::Tool(_)))
        .collect();
    let mut b = DMatrix::zeros(layout.len(), cols.len());
    for (c, &k) in cols.iter().enumerate() {
        b[(k, c)] = 1.0;
    }
    b
}

/// A first guess of each session's frame: the rigid motion that best carries the nominal
/// model's targets onto the measured positions (identity when a session has too few).
pub(super) fn first_frames(robot: &Robot, data: &[Measurement]) -> SessionFrames {
    let tool_position = robot.tool.map_or(Vector3::zeros(), |t| t.position());
    let mut frames = SessionFrames::identity_for(data);
    for (session, frame) in frames.frames.iter_mut() {
        let (model, measured): (Vec<_>, Vec<_>) = data
            .iter()
            .filter(|m| m.session == *session)
            .filter_map(|m| {
                let fk = robot.forward_kinematics_commanded(&m.commanded_legs);
                fk.converged.then(|| {
                    (
                        fk.pose.position + fk.pose.rotation() * tool_position,
                        m.measured.position,
                    )
                })
            })
            .unzip();
        if let Some(fit) = rigid_fit(&model, &measured) {
            *frame = fit;
        }
    }
    frames
}
