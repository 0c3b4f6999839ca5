//! Planning for any instrument (docs/FORMATS.md, "Planning for any instrument"): a CMM in the
//! base frame, or a tracker seeing a point or an instrument measuring a frame, either of
//! these in its own frame per session, with the model parts to be identified and the
//! target's place on the platform.
//!
//! A candidate's rows are the identification's own: `calib::identify`'s residual rows of a
//! measurement at that pose (fk-loop, whitened by the same noise model), scaled to the
//! solver's coordinates (each parameter's effect in mm) and multiplied by the basis of the
//! complement of the gauge (`Layout::gauge_free_basis`), exactly as the solver sees them. So
//! the information the design maximises is the one identification will have, with the
//! rigid motions the frames and the tool absorb removed as identification removes them.
//!
//! Sessions get the poses in turn (pose k in session k mod N). The instruments' frames are
//! not known before they are measured; they do not matter either: a frame rotates the
//! residual and its own columns by one rotation, which the noise (the same on every axis)
//! and `log det` do not see, so every session is planned at the identity frame. A
//! candidate's rows then differ between sessions only in where its six frame columns sit,
//! so they are kept once, split into the columns of all other parameters (already in the
//! gauge-free basis) and the frame's six, which the session's rows of the basis map.

use std::sync::atomic::AtomicBool;

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

use super::design::{
    DesignQuality, Plan, PlanOptions, candidates, check_counts, too_few_candidates,
};
use super::exchange::{Design, Exchanged, exchange, ridge};
use super::setup::PlanSetup;
use crate::analysis::AnalysisError;
use crate::calib::PARAMETERS;
use crate::calib::identify::{
    IdentifyOptions, MIN_POSES, Method, NoiseModel, Problem, solver_jacobian,
};
use crate::calib::setup::{Layout, SessionFrames, target_pose};
use crate::measurement::{MeasuredKind, Measurement, PoseId};
use crate::model::{FkOptions, Pose, Robot};

/// One candidate's rows in the solver's coordinates (see the module's doc): `common` the
/// columns of every parameter but the session frame's, already in the gauge-free basis
/// (d × free), and `frame` the frame's six columns (d × 6) when frames are fitted.
struct Block {
    pose: Pose,
    common: DMatrix<f64>,
    frame: Option<DMatrix<f64>>,
}

/// The identification problem of a set-up, asked for one pose at a time.
struct Rows {
    layout: Layout,
    /// The nominal robot with the tool the measurements see.
    robot: Robot,
    frames: SessionFrames,
    session: String,
    kind: MeasuredKind,
    x0: DVector<f64>,
    scale: DVector<f64>,
    basis: DMatrix<f64>,
    /// Per session, the rows of the basis at its frame's columns (6 × free).
    session_basis: Vec<DMatrix<f64>>,
    identify: IdentifyOptions,
}

impl Rows {
    fn new(robot: &Robot, setup: &PlanSetup, noise: NoiseModel) -> Self {
        let layout = setup.layout();
        let mut model = robot.clone();
        model.tool = setup.tool_for_kind();
        let frames = if setup.parts.base_frame {
            SessionFrames {
                frames: layout
                    .sessions
                    .iter()
                    .map(|s| (s.clone(), Pose::default()))
                    .collect(),
            }
        } else {
            SessionFrames::none()
        };
        let n = layout.len();
        // Gauge and scale from the robot as given, as identify takes them from its start.
        let basis = layout
            .gauge_free_basis(robot)
            .unwrap_or_else(|| DMatrix::identity(n, n));
        let scale = layout.solver_scale(robot);
        let session_basis = (0..layout.sessions.len())
            .filter_map(|s| layout.frame_index(s))
            .map(|k| basis.rows(k, 6).into_owned())
            .collect();
        let x0 = layout.solver_vector(&model, &frames);
        Self {
            session: setup.session_names()[0].clone(),
            kind: setup.instrument.kind(),
            identify: IdentifyOptions {
                noise,
                parts: setup.parts,
                ..IdentifyOptions::default()
            },
            layout,
            robot: model,
            frames,
            x0,
            scale,
            basis,
            session_basis,
        }
    }

    /// Parameters the design has to determine: the layout less the gauge.
    fn free(&self) -> usize {
        self.basis.ncols()
    }

    /// The identification's rows of a measurement of `pose` in the first session, whitened
    /// when `weighted` (else as the model predicts the target), scaled to the solver's
    /// coordinates. `None` where identification could not use the pose.
    fn block(&self, pose: &Pose, weighted: bool) -> Option<Block> {
        let frame = self.frames.get(&self.session);
        let measured = target_pose(frame, pose, self.robot.tool.as_ref());
        let mut m = Measurement::frame(
            PoseId::from(1),
            self.robot.commanded_legs(pose),
            measured,
            0,
        );
        m.kind = self.kind;
        m.session = self.session.clone();
        let data = [m];
        let mut problem = Problem::new(
            &data,
            Method::FkLoop,
            &self.layout,
            (&self.robot, &self.frames),
            self.layout.parts.base_frame,
            FkOptions::default(),
        );
        if weighted {
            problem.set_weights(&self.x0, &self.identify).ok()?;
        }
        let (_, a) = problem.evaluate(&self.x0, true).ok()?;
        let mut a = solver_jacobian(a?, &self.scale, None);
        if !a.iter().all(|v| v.is_finite()) {
            return None;
        }
        let frame = self.layout.frame_index(0).map(|k| {
            let f = a.columns(k, 6).into_owned();
            a.columns_mut(k, 6).fill(0.0);
            f
        });
        Some(Block {
            pose: *pose,
            common: a * &self.basis,
            frame,
        })
    }

    /// The rows of `b` measured in session `s` (d × free).
    fn at(&self, b: &Block, s: usize) -> DMatrix<f64> {
        match (&b.frame, self.session_basis.get(s)) {
            (Some(f), Some(bs)) => &b.common + f * bs,
            _ => b.common.clone(),
        }
    }
}

fn information(rows: &[DMatrix<f64>], free: usize) -> DMatrix<f64> {
    let mut f = DMatrix::zeros(free, free);
    for a in rows {
        f += a.transpose() * a;
    }
    f
}

fn log_det(f: &DMatrix<f64>) -> f64 {
    match f.clone().cholesky() {
        Some(c) => 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::NEG_INFINITY,
    }
}

/// `log det(I + a F⁻¹ aᵀ)` with `l` the Cholesky factor of `F`: what adding `a` gains.
fn gain(l: &DMatrix<f64>, a: &DMatrix<f64>) -> f64 {
    let Some(b) = l.solve_lower_triangular(&a.transpose()) else {
        return f64::NEG_INFINITY;
    };
    let g = DMatrix::identity(a.nrows(), a.nrows()) + b.transpose() * b;
    match g.cholesky() {
        Some(c) => 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::NEG_INFINITY,
    }
}

/// The quality of the design `rows` (solver coordinates), its compensated error predicted
/// from the position rows `check` (unweighted, solver coordinates) of other poses.
fn quality(g: &Rows, rows: &[DMatrix<f64>], check: &[DMatrix<f64>]) -> DesignQuality {
    let free = g.free();
    let f = information(rows, free);
    let stacked_rows: usize = rows.iter().map(|a| a.nrows()).sum();
    let mut stacked = DMatrix::zeros(stacked_rows, free);
    let mut off = 0;
    for a in rows {
        stacked.view_mut((off, 0), (a.nrows(), free)).copy_from(a);
        off += a.nrows();
    }
    let mut sv: Vec<f64> = stacked.singular_values().iter().copied().collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    let (smax, smin) = (
        sv.first().copied().unwrap_or(0.0),
        sv.last().copied().unwrap_or(0.0),
    );
    let cov = f.clone().try_inverse();
    let n = g.layout.len();
    // The parameters' covariance is D B F⁻¹ Bᵀ D (the solver's step is D B z).
    let variances: Vec<f64> = match &cov {
        Some(c) => {
            let bc = &g.basis * c;
            (0..n)
                .map(|k| {
                    let v = bc.row(k).dot(&g.basis.row(k)) * g.scale[k] * g.scale[k];
                    v.max(0.0)
                })
                .collect()
        }
        None => vec![f64::INFINITY; n],
    };
    let sd: Vec<f64> = variances.iter().map(|v| v.sqrt()).collect();
    let (mut worst, mut ss) = (0.0f64, 0.0);
    if let Some(c) = &cov {
        for p in check {
            let var = (p * c * p.transpose()).trace().max(0.0);
            worst = worst.max(var.sqrt());
            ss += var;
        }
    }
    DesignQuality {
        log_det: log_det(&f),
        std_dev: sd[..PARAMETERS].to_vec(),
        parts_std_dev: sd[PARAMETERS..].to_vec(),
        noise_amplification: if smax > 0.0 { smin * smin / smax } else { 0.0 },
        singular_values: sv,
        worst_position_mm: if cov.is_some() { worst } else { f64::INFINITY },
        rms_position_mm: if cov.is_some() && !check.is_empty() {
            (ss / check.len() as f64).sqrt()
        } else {
            f64::INFINITY
        },
    }
}

/// Fewest poses for `setup` with `free` parameters to determine: as many rows as free
/// parameters and the paper's minimum; with frames fitted, also enough in each session to
/// fix its frame (3 points, or 1 frame), which is the larger only for many sessions.
/// Returns that count and whether the sessions set it.
pub fn poses_needed(setup: &PlanSetup, free: usize) -> (usize, bool) {
    let kind = setup.instrument.kind();
    let per_session = match (setup.parts.base_frame, kind) {
        (false, _) => 0,
        (true, MeasuredKind::Point) => 3,
        (true, MeasuredKind::Frame) => 1,
    };
    let rows = free.div_ceil(kind.rows()).max(MIN_POSES);
    let sessions = per_session * setup.sessions;
    (rows.max(sessions), sessions > rows)
}

/// [`super::plan`] for any set-up (the paper's too, though `plan` gives that to
/// `paper::plan_paper`).
pub(super) fn plan_for_setup(
    robot: &Robot,
    options: &PlanOptions,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Plan, AnalysisError> {
    let setup = options.setup;
    setup.check()?;
    let n = options.poses;
    check_counts(options)?;
    let g = Rows::new(robot, &setup, options.noise);
    let free = g.free();
    check_enough_poses(&setup, n, &g)?;
    let poses = candidates(robot, &options.region, options.candidates, options.seed)?;
    let blocks: Vec<Block> = poses.par_iter().filter_map(|p| g.block(p, true)).collect();
    if blocks.len() < n {
        return Err(too_few_candidates(n, blocks.len(), options));
    }
    let sessions = setup.sessions;
    // The check poses are measured in the sessions in turn too; their position rows are
    // the target as the identified model predicts it in that session's frame.
    let check_blocks: Vec<Block> = candidates(
        robot,
        &options.region,
        options.check_poses,
        options.seed.wrapping_add(0x5eed),
    )?
    .par_iter()
    .filter_map(|p| g.block(p, false))
    .collect();
    let check: Vec<DMatrix<f64>> = check_blocks
        .iter()
        .enumerate()
        .map(|(k, b)| g.at(b, k % sessions).rows(0, 3).into_owned())
        .collect();
    let d = SetupRows {
        g: &g,
        blocks: &blocks,
        sessions,
    };
    // The random design: the first n candidates, which are in random order.
    let random: Vec<usize> = (0..n).collect();
    let random_quality = quality(&g, &d.rows_of(&random), &check);
    let Exchanged {
        design,
        history,
        exchanges,
    } = exchange(
        &d,
        n,
        random_quality.log_det,
        options.max_sweeps,
        cancel,
        progress,
    )?;
    let quality = quality(&g, &d.rows_of(&design), &check);
    let names = setup.session_names();
    Ok(Plan {
        targets: design.iter().map(|&i| blocks[i].pose).collect(),
        quality,
        random_targets: (0..n).map(|i| blocks[i].pose).collect(),
        random_quality,
        history,
        exchanges,
        candidates: blocks.len(),
        sessions: (0..n).map(|k| names[k % sessions].clone()).collect(),
        gauge: g.layout.len() - free,
        layout: g.layout.clone(),
        setup,
        noise: options.noise,
    })
}

/// Refuses `n` poses too few for the set-up ([`poses_needed`]), saying whether the
/// sessions or the parameters need more.
fn check_enough_poses(setup: &PlanSetup, n: usize, g: &Rows) -> Result<(), AnalysisError> {
    let free = g.free();
    let (needed, by_sessions) = poses_needed(setup, free);
    if n >= needed {
        return Ok(());
    }
    let kind = setup.instrument.kind();
    let what = if kind == MeasuredKind::Point {
        "point"
    } else {
        "frame"
    };
    Err(AnalysisError::Plan(if by_sessions {
        format!(
            "{n} poses over {} sessions leave a session fewer than the {} {what}s that fix its frame: plan at least {needed}",
            setup.sessions,
            needed / setup.sessions
        )
    } else {
        format!(
            "{n} poses give {} equations ({} per {what}) for the {free} parameters of {} that the measurements determine ({} more are in the gauge): plan at least {needed}",
            n * kind.rows(),
            kind.rows(),
            setup.parts.names().join(","),
            g.layout.len() - free,
        )
    }))
}

/// A set-up's candidates for the exchange: slot `k` is measured in session `k mod N`.
struct SetupRows<'a> {
    g: &'a Rows,
    blocks: &'a [Block],
    sessions: usize,
}

impl SetupRows<'_> {
    /// The rows of a design, each slot in its session.
    fn rows_of(&self, design: &[usize]) -> Vec<DMatrix<f64>> {
        design
            .iter()
            .enumerate()
            .map(|(k, &i)| self.g.at(&self.blocks[i], k % self.sessions))
            .collect()
    }
}

impl Design for SetupRows<'_> {
    /// The Cholesky factor `L` of the other slots' information.
    type Slot = DMatrix<f64>;

    fn candidates(&self) -> usize {
        self.blocks.len()
    }

    fn without(&self, design: &[usize], slot: usize) -> Option<DMatrix<f64>> {
        let others: Vec<DMatrix<f64>> = design
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != slot)
            .map(|(k, &i)| self.g.at(&self.blocks[i], k % self.sessions))
            .collect();
        let mut f = information(&others, self.g.free());
        ridge(&mut f);
        Some(f.cholesky()?.l())
    }

    fn gain(&self, l: &DMatrix<f64>, candidate: usize, slot: usize) -> f64 {
        gain(l, &self.g.at(&self.blocks[candidate], slot % self.sessions))
    }

    fn log_det(&self, design: &[usize]) -> f64 {
        log_det(&information(&self.rows_of(design), self.g.free()))
    }
}
