//! `hexcal simulate`: a synthetic robot with joint errors and a CMM experiment on it
//! (measurements.csv, validation.csv, truth.toml), and on request the probed features and a
//! repeatability run, so every other subcommand can be tried without a machine. The true
//! robot is written with the clearance it was simulated with, to judge an identification.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use hexcal::io;
use hexcal::measurement::{Measurement, PoseId};
use hexcal::model::{LEGS, Pose};
use hexcal::sim::{self, SimOptions};

use super::common::{parse_range, read_robot};

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Nominal robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Number of calibration poses.
    #[arg(long, default_value_t = 13)]
    pub poses: usize,
    /// Number of validation poses.
    #[arg(long, default_value_t = 20)]
    pub validation_poses: usize,
    /// Random seed: the same seed gives the same robot and data.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directory for measurements.csv, validation.csv and truth.toml.
    #[arg(long)]
    pub out_dir: PathBuf,
    /// Standard deviation of each joint coordinate error (mm).
    #[arg(long, default_value_t = SimOptions::default().joint_error_mm, value_name = "MM")]
    pub joint_error: f64,
    /// Standard deviation of each leg offset error (mm).
    #[arg(long, default_value_t = SimOptions::default().offset_error_mm, value_name = "MM")]
    pub offset_error: f64,
    /// Range of the per-leg clearance band δ_i (mm), MIN:MAX or one number.
    #[arg(long, default_value = "0.0083:0.0099", value_name = "MIN:MAX")]
    pub clearance: String,
    /// CMM position noise, standard deviation per axis (mm).
    #[arg(long, default_value_t = 0.0006, value_name = "MM")]
    pub cmm_noise: f64,
    /// No clearance and no CMM noise.
    #[arg(long)]
    pub noise_free: bool,
    /// Also write the probed features (features.csv, features.dmo with site labels and
    /// labels.toml), with the robot on its side in machine coordinates, and plan.csv.
    #[arg(long)]
    pub features: bool,
    /// With --features: write the DMIS file in inches.
    #[arg(long, requires = "features")]
    pub inch: bool,
    /// Also write repeatability.csv: CYCLES repeated moves to home and to the first two
    /// calibration targets, measured on the CMM (the paper ran 475).
    #[arg(long, value_name = "CYCLES")]
    pub repeatability: Option<usize>,
}

pub fn run(a: SimulateArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let mut options = SimOptions {
        joint_error_mm: a.joint_error,
        offset_error_mm: a.offset_error,
        clearance_mm: parse_range("--clearance", &a.clearance)?,
        cmm_position_mm: a.cmm_noise,
        cmm_angle_rad: a.cmm_noise / doc.robot.platform_radius().max(1.0),
        ..Default::default()
    };
    if a.noise_free {
        options = options.noise_free();
    }
    let exp = sim::simulate_experiment(&doc.robot, options, a.seed, a.poses, a.validation_poses)
        .with_context(|| format!("{}: simulation failed", a.robot.display()))?;
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("{}: cannot create the directory", a.out_dir.display()))?;
    let s = &exp.simulator;
    let clearance: Vec<String> = s
        .clearance
        .iter()
        .map(|c| format!("{:.2}", c * 1e3))
        .collect();
    let header = format!(
        "Simulated by hexcal {} from {} with seed {}\n\
         joint errors σ {} mm, leg offset errors σ {} mm, leg clearance δ {} µm, CMM noise σ {} mm\n\
         units: mm and rad; l1..l6 are the commanded leg lengths, x..r33 the measured platform frame",
        env!("CARGO_PKG_VERSION"),
        a.robot.display(),
        a.seed,
        options.joint_error_mm,
        options.offset_error_mm,
        clearance.join(" / "),
        options.cmm_position_mm,
    );
    let m = a.out_dir.join("measurements.csv");
    let v = a.out_dir.join("validation.csv");
    let t = a.out_dir.join("truth.toml");
    let rows = |set: &[(Measurement, Pose)]| -> Vec<(Measurement, Option<Pose>)> {
        set.iter().map(|(m, p)| (m.clone(), Some(*p))).collect()
    };
    io::write_measurements(&m, &rows(&exp.calibration), &header)?;
    io::write_measurements(&v, &rows(&exp.validation), &header)?;
    let mut extra = doc.extra.clone();
    extra.insert(
        "simulated_leg_clearance_mm".into(),
        toml::Value::Array(s.clearance.iter().map(|c| toml::Value::Float(*c)).collect()),
    );
    io::write_robot(&t, &s.truth, &extra, &header)?;
    if let Some(cycles) = a.repeatability {
        if cycles < 3 {
            bail!("--repeatability: ISO 9283 needs at least 3 cycles, found {cycles}");
        }
        let mut sim = exp.simulator.clone();
        let mut targets = vec![doc.robot.home];
        targets.extend(exp.calibration.iter().take(2).map(|(_, t)| *t));
        let mut rows = Vec::with_capacity(cycles * targets.len());
        for (k, target) in targets.iter().enumerate() {
            let measured = sim
                .measure(&vec![*target; cycles], 1)
                .with_context(|| format!("{}: repeatability run failed", a.robot.display()))?;
            for (c, (m, _)) in measured.iter().enumerate() {
                rows.push((PoseId::from(k + 1), c + 1, m.measured.position));
            }
        }
        let r = a.out_dir.join("repeatability.csv");
        io::write_points(&r, &rows)?;
        eprintln!(
            "wrote {cycles} cycles at {} poses (home and calibration targets 1 and 2) to {}",
            targets.len(),
            r.display()
        );
    }
    if a.features {
        use hexcal::sim::features as sf;
        let data = exp.calibration_measurements();
        let probed = sf::probe(&data, &sf::ProbeSetup::default(), a.seed);
        let f = a.out_dir.join("features.csv");
        let d = a.out_dir.join("features.dmo");
        let l = a.out_dir.join("labels.toml");
        let p = a.out_dir.join("plan.csv");
        io::write_atomic(&f, io::features::features_to_csv(&probed).as_bytes())?;
        io::write_atomic(&d, sf::to_dmis(&probed, a.inch).as_bytes())?;
        io::write_atomic(&l, sf::SITE_LABEL_MAP.as_bytes())?;
        let plan: Vec<(PoseId, [f64; LEGS])> = data
            .iter()
            .map(|m| (m.id.clone(), m.commanded_legs))
            .collect();
        io::write_legs(&p, &plan)?;
        eprintln!(
            "wrote {} probed features to {} and {} ({}), the label map {} and the plan {}",
            probed.len(),
            f.display(),
            d.display(),
            if a.inch { "inch" } else { "mm" },
            l.display(),
            p.display()
        );
    }
    eprintln!(
        "wrote {} calibration poses to {}, {} validation poses to {}, the true robot to {}",
        exp.calibration.len(),
        m.display(),
        exp.validation.len(),
        v.display(),
        t.display()
    );
    Ok(())
}
