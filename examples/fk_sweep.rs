//! Sweeps forward kinematics from home over random reachable poses of a large box and
//! counts failures, iterations and the worst error: the evidence behind "converges from
//! home anywhere in the reachable workspace". `cargo run --release --example fk_sweep [N]`.

use std::path::Path;

use hexcal::model::Pose;
use rand::{Rng, SeedableRng};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let robot = hexcal::io::read_robot(Path::new("assets/robots/sspm.toml"))?.robot;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut tried, mut failed, mut worst, mut max_iter, mut total_iter) =
        (0usize, 0usize, 0f64, 0, 0);
    while tried < n {
        let p = Pose::new(
            rng.random_range(-40.0..40.0),
            rng.random_range(-40.0..40.0),
            rng.random_range(70.0..130.0),
            rng.random_range(-0.45..0.45),
            rng.random_range(-0.45..0.45),
            rng.random_range(-0.8..0.8),
        );
        let legs = robot.inverse_kinematics(&p);
        if !robot.legs_outside_stroke(&legs).is_empty() || robot.condition_number(&p) > 100.0 {
            continue;
        }
        tried += 1;
        let fk = robot.forward_kinematics(&legs);
        if !fk.converged {
            failed += 1;
            if failed <= 5 {
                eprintln!("failed at {:?}: {:?}", p.to_array(), fk.failure);
            }
            continue;
        }
        let e = (fk.pose.position - p.position)
            .amax()
            .max((fk.pose.angles - p.angles).amax());
        if e > 1e-6 {
            failed += 1;
            if failed <= 5 {
                eprintln!(
                    "wrong branch at {:?}: got {:?}",
                    p.to_array(),
                    fk.pose.to_array()
                );
            }
        }
        worst = worst.max(e);
        max_iter = max_iter.max(fk.iterations);
        total_iter += fk.iterations;
    }
    println!(
        "{tried} reachable poses (condition number ≤ 100), {failed} failures, worst error {worst:.2e}, iterations mean {:.2} max {max_iter}",
        total_iter as f64 / tried as f64
    );
    Ok(())
}
