//! Per-call cost of the kinematic model on the SSPM robot (`assets/robots/sspm.toml`).
//!
//! Every benchmark in the group `kinematics_per_pose` times ONE call: each iteration takes
//! the next pose of a fixed set of 1000 reachable poses (drawn by the simulator from a fixed
//! seed), cycling through the set, so the reported time is the mean time per pose and the
//! whole workspace is covered rather than one lucky pose.
//!
//! - `inverse_kinematics`: `robot.inverse_kinematics(&pose)` (Eq. 1).
//! - `forward_kinematics_home`: `robot.forward_kinematics(&legs)`, Newton from `home`.
//! - `forward_kinematics_warm`: `robot.forward_kinematics_from(&legs, &start, ..)` with the
//!   start 0.1 mm and 0.001 rad away from the answer, as when jogging.
//! - `jacobian`, `condition_number`: Eq. 4–5 and its scaled 2-norm condition number.
//!
//! Before timing, a non-timing check runs forward kinematics from home on every pose and
//! prints (stderr) how many failed to converge or converged to a pose other than the target;
//! both counts should be 0.
//!
//! Run with `cargo bench --bench kinematics`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use hexcal::model::{FkOptions, LEGS, Pose, Robot};
use hexcal::sim::{SimOptions, Simulator};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Size of the pose set.
const POSES: usize = 1000;
/// Seed of the simulator that draws the poses.
const SEED: u64 = 2013;
/// Jog step of the warm start: translation (mm) and rotation (rad).
const JOG_MM: f64 = 0.1;
const JOG_RAD: f64 = 0.001;

struct Case {
    target: Pose,
    /// Real (geometric) leg lengths of `target`: `IK(target)`.
    legs: [f64; LEGS],
    /// `target` moved by one jog step: the warm start of forward kinematics.
    start: Pose,
}

fn robot() -> Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/robots/sspm.toml");
    hexcal::io::read_robot(&path)
        .unwrap_or_else(|e| panic!("{e}"))
        .robot
}

/// A unit vector in a random direction.
fn direction(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            return v / n;
        }
    }
}

fn cases(robot: &Robot) -> Vec<Case> {
    let targets = Simulator::new(robot, SimOptions::default(), SEED)
        .and_then(|mut s| s.sample_targets(POSES))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    targets
        .into_iter()
        .map(|target| {
            // Step the position by JOG_MM in a random direction and the rotation by JOG_RAD
            // about a random axis (multiplicatively, so the step is a true 0.001 rad).
            let dp = direction(&mut rng) * JOG_MM;
            let dw = direction(&mut rng) * JOG_RAD;
            let r = nalgebra::Rotation3::new(dw).matrix() * target.rotation();
            let start = Pose::from_position_rotation(target.position + dp, &r);
            Case {
                target,
                legs: robot.inverse_kinematics(&target),
                start,
            }
        })
        .collect()
}

/// Non-timing check: forward kinematics from home on every pose of the set.
fn check_home_convergence(robot: &Robot, cases: &[Case]) {
    let mut not_converged = 0;
    let mut wrong_pose = 0;
    let mut max_iterations = 0;
    let mut total_iterations = 0;
    for c in cases {
        let fk = robot.forward_kinematics(&c.legs);
        if !fk.converged {
            not_converged += 1;
            continue;
        }
        max_iterations = max_iterations.max(fk.iterations);
        total_iterations += fk.iterations;
        let dp = (fk.pose.position - c.target.position).norm();
        let dw =
            hexcal::model::pose::rotation_angle_between(&fk.pose.rotation(), &c.target.rotation());
        if dp > 1e-6 || dw > 1e-8 {
            wrong_pose += 1;
        }
    }
    let converged = cases.len() - not_converged;
    let warm: Vec<_> = cases
        .iter()
        .map(|c| robot.forward_kinematics_from(&c.legs, &c.start, &FkOptions::default()))
        .collect();
    let warm_failed = warm.iter().filter(|fk| !fk.converged).count();
    let warm_iterations = warm.iter().map(|fk| fk.iterations).sum::<usize>();
    eprintln!(
        "kinematics check: forward kinematics from home failed to converge on {not_converged} of {} poses, \
         converged to a pose other than the target on {wrong_pose} \
         (iterations: mean {:.1}, max {max_iterations})",
        cases.len(),
        total_iterations as f64 / converged.max(1) as f64,
    );
    eprintln!(
        "kinematics check: warm-started forward kinematics ({JOG_MM} mm, {JOG_RAD} rad away) \
         failed on {warm_failed} of {} poses (iterations: mean {:.1})",
        cases.len(),
        warm_iterations as f64 / cases.len() as f64,
    );
}

fn bench_kinematics(c: &mut Criterion) {
    let robot = robot();
    let cases = cases(&robot);
    check_home_convergence(&robot, &cases);
    let n = cases.len();
    let options = FkOptions::default();

    let mut group = c.benchmark_group("kinematics_per_pose");

    group.bench_function("inverse_kinematics", |b| {
        let mut k = 0;
        b.iter(|| {
            let c = &cases[k];
            k = (k + 1) % n;
            robot.inverse_kinematics(black_box(&c.target))
        })
    });

    group.bench_function("forward_kinematics_home", |b| {
        let mut k = 0;
        b.iter(|| {
            let c = &cases[k];
            k = (k + 1) % n;
            robot.forward_kinematics(black_box(&c.legs))
        })
    });

    group.bench_function("forward_kinematics_warm", |b| {
        let mut k = 0;
        b.iter(|| {
            let c = &cases[k];
            k = (k + 1) % n;
            robot.forward_kinematics_from(black_box(&c.legs), black_box(&c.start), &options)
        })
    });

    group.bench_function("jacobian", |b| {
        let mut k = 0;
        b.iter(|| {
            let c = &cases[k];
            k = (k + 1) % n;
            robot.jacobian(black_box(&c.target))
        })
    });

    group.bench_function("condition_number", |b| {
        let mut k = 0;
        b.iter(|| {
            let c = &cases[k];
            k = (k + 1) % n;
            robot.condition_number(black_box(&c.target))
        })
    });

    group.finish();
}

criterion_group!(benches, bench_kinematics);
criterion_main!(benches);
