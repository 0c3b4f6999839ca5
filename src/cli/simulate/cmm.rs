//! The CMM experiment `hexcal simulate` writes without tracker options: measurements.csv,
//! validation.csv and truth.toml, and on request the probed features (`--features`) and a
//! repeatability run (`--repeatability`).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use hexcal::cmm::probing::ProbeSetup;
use hexcal::io;
use hexcal::measurement::{Measurement, PoseId};
use hexcal::model::{LEGS, Pose};
use hexcal::sim::{self, Experiment, SimOptions, Simulator};

use super::flags::SimulateArgs;

/// The experiment and the files the flags ask for, in `--out-dir`.
pub(super) fn run(a: &SimulateArgs, doc: &io::RobotDocument, options: SimOptions) -> Result<()> {
    let exp = sim::simulate_experiment(&doc.robot, options, a.seed, a.poses, a.validation_poses)
        .with_context(|| format!("{}: simulation failed", a.robot.display()))?;
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("{}: cannot create the directory", a.out_dir.display()))?;
    let header = cmm_header(a, &exp.simulator, &options);
    let m = a.out_dir.join("measurements.csv");
    let v = a.out_dir.join("validation.csv");
    let rows = |set: &[(Measurement, Pose)]| -> Vec<(Measurement, Option<Pose>)> {
        set.iter().map(|(m, p)| (m.clone(), Some(*p))).collect()
    };
    io::write_measurements(&m, &rows(&exp.calibration), &header)?;
    io::write_measurements(&v, &rows(&exp.validation), &header)?;
    let t = write_truth(a, doc, &exp.simulator, &header)?;
    if let Some(cycles) = a.repeatability {
        write_repeatability(a, doc, &exp, cycles)?;
    }
    if a.features {
        write_features(a, &exp)?;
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

/// `--repeatability`: `cycles` repeated moves to home and to the first two calibration
/// targets, measured on the CMM, in repeatability.csv.
fn write_repeatability(
    a: &SimulateArgs,
    doc: &io::RobotDocument,
    exp: &Experiment,
    cycles: usize,
) -> Result<()> {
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
    Ok(())
}

/// `--features`: the calibration poses probed as features (CSV, DMIS, QIF), the label map
/// and the plan of commanded legs.
fn write_features(a: &SimulateArgs, exp: &Experiment) -> Result<()> {
    use hexcal::sim::features as sf;
    let data = exp.calibration_measurements();
    let probed = sf::probe(&data, &ProbeSetup::default());
    let f = a.out_dir.join("features.csv");
    let d = a.out_dir.join("features.dmo");
    let q = a.out_dir.join("features.qif");
    let l = a.out_dir.join("labels.toml");
    let p = a.out_dir.join("plan.csv");
    io::write_atomic(&f, io::features::features_to_csv(&probed).as_bytes())?;
    io::write_atomic(&d, sf::to_dmis(&probed, a.inch).as_bytes())?;
    io::write_atomic(&q, sf::to_qif(&probed, a.inch).as_bytes())?;
    io::write_atomic(&l, sf::SITE_LABEL_MAP.as_bytes())?;
    let plan: Vec<(PoseId, [f64; LEGS])> = data
        .iter()
        .map(|m| (m.id.clone(), m.commanded_legs))
        .collect();
    io::write_legs(&p, &plan)?;
    eprintln!(
        "wrote {} probed features to {}, {} and {} ({}), the label map {} and the plan {}",
        probed.len(),
        f.display(),
        d.display(),
        q.display(),
        if a.inch { "inch" } else { "mm" },
        l.display(),
        p.display()
    );
    Ok(())
}

/// The comment at the head of each file a CMM experiment writes.
pub(super) fn cmm_header(a: &SimulateArgs, s: &Simulator, options: &SimOptions) -> String {
    let clearance: Vec<String> = s
        .clearance
        .iter()
        .map(|c| format!("{:.2}", c * 1e3))
        .collect();
    format!(
        "Simulated by hexcal {} from {} with seed {}\n\
         joint errors σ {} mm, leg offset errors σ {} mm, leg clearance δ {} µm, CMM noise σ {} mm\n\
         units: mm and rad; l1..l6 are the commanded leg lengths, x..r33 the measured platform frame",
        env!("CARGO_PKG_VERSION"),
        a.robot.display(),
        a.seed,
        options.joint_error_mm,
        options.offset_error_mm,
        clearance.join(" / "),
        options.position_noise_mm,
    )
}

/// truth.toml: the true robot with the clearance it was simulated with.
pub(super) fn write_truth(
    a: &SimulateArgs,
    doc: &io::RobotDocument,
    s: &Simulator,
    header: &str,
) -> Result<PathBuf> {
    let t = a.out_dir.join("truth.toml");
    let mut extra = doc.extra.clone();
    extra.insert(
        "simulated_leg_clearance_mm".into(),
        toml::Value::Array(s.clearance.iter().map(|c| toml::Value::Float(*c)).collect()),
    );
    io::write_robot(&t, &s.truth, &extra, header)?;
    Ok(t)
}
