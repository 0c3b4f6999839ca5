//! `hexcal report`: a self-contained HTML report of a calibration: the same calibration
//! run as `identify` (with the same identification options, parsed by `options`), with
//! repeatability, clearance at home, a worst-case map and, on request, the plan of the next
//! calibration. The page itself is `report::html`, made from the run. As `identify` does, it
//! refuses a set that does not fit the robot before any fit, and after a run its noise model
//! cannot explain it prints the model comparison's advice on stdout.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize};

use anyhow::{Context, Result};
use clap::Args;

use hexcal::analysis::accuracy::accuracy;
use hexcal::analysis::clearance::{ClearanceModel, MapValue, Slice, clearance_at, clearance_map};
use hexcal::analysis::plan::{PlanOptions, plan};
use hexcal::analysis::repeatability::repeatability_by_pose;
use hexcal::io::accuracy::read_commanded_poses;
use hexcal::io::{self};
use hexcal::measurement::PoseId;
use hexcal::report::{Analyses, Calibration, html};

use super::common::{
    calibrate, check_model, model_hint, print_stdout, read_fitting_measurements, read_robot,
};
use super::options::{IdentificationArgs, InputArgs};

#[derive(Args, Debug)]
pub struct ReportArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Repeatability points CSV (cycle,x,y,z[,pose]).
    #[arg(long)]
    pub points: Option<PathBuf>,
    /// Measurement CSV of poses commanded as targets (cmd_x … cmd_gamma), for ISO 9283 pose
    /// accuracy after deployment.
    #[arg(long, value_name = "M.csv")]
    pub accuracy: Option<PathBuf>,
    /// Also plan the next calibration (13 poses from 10,000 candidates).
    #[arg(long)]
    pub plan: bool,
    /// The HTML file to write.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub identification: IdentificationArgs,
}

pub fn run(a: ReportArgs) -> Result<()> {
    let doc = read_robot(&a.input.robot)?;
    let robot = &doc.robot;
    let data = read_fitting_measurements(&a.input.measurements, robot)?;
    let options = a
        .identification
        .options(robot, data.len(), &a.input.measurements)?;
    let validation = match &a.input.validate {
        Some(p) => Some((
            p.display().to_string(),
            read_fitting_measurements(p, robot)?,
        )),
        None => None,
    };
    let points = match &a.points {
        Some(p) => {
            let rows = io::read_points(p)?;
            let grouped: Vec<(Option<PoseId>, nalgebra::Vector3<f64>)> =
                rows.iter().map(|r| (r.pose.clone(), r.point)).collect();
            Some((
                p.display().to_string(),
                repeatability_by_pose(&grouped).with_context(|| format!("{}", p.display()))?,
            ))
        }
        None => None,
    };
    let deployed = match &a.accuracy {
        Some(p) => {
            let file = read_commanded_poses(p)?;
            for w in &file.warnings {
                eprintln!("warning: {w}");
            }
            let rows = file.rows;
            Some((
                p.display().to_string(),
                accuracy(&rows).with_context(|| format!("{}", p.display()))?,
            ))
        }
        None => None,
    };
    let run = calibrate(
        robot,
        &a.input.robot,
        &a.input.measurements,
        &data,
        validation.as_ref(),
        &options,
        a.identification.chooses_model()?,
    )?;
    if let Some(w) = run.validation_warning() {
        eprintln!("warning: {w}");
    }
    let advice = check_model(&run, robot, &data);
    let model = ClearanceModel::default();
    let at = clearance_at(robot, &robot.home, &model)
        .with_context(|| format!("{}: clearance at home", a.input.robot.display()))?;
    let map = clearance_map(
        robot,
        &model,
        Slice::Height {
            z_mm: robot.home.position.z,
            half_mm: 40.0,
        },
        MapValue::WorstPosition,
        80,
        &AtomicUsize::new(0),
        &AtomicBool::new(false),
    )
    .with_context(|| format!("{}: clearance map", a.input.robot.display()))?;
    let planned = if a.plan {
        Some(
            plan(
                robot,
                &PlanOptions::default(),
                &AtomicBool::new(false),
                &|_, _| {},
            )
            .with_context(|| format!("{}: planning", a.input.robot.display()))?,
        )
    } else {
        None
    };
    let analyses = Analyses {
        repeatability: points.as_ref().map(|(n, r)| (n.as_str(), r.as_slice())),
        accuracy: deployed.as_ref().map(|(n, r)| (n.as_str(), r)),
        clearance: Some(&at),
        map: Some(&map),
        plan: planned.as_ref(),
    };
    io::write_atomic(
        &a.out,
        html(robot, Calibration::Run(&run), &analyses).as_bytes(),
    )?;
    eprintln!("wrote {}", a.out.display());
    if let Some(choice) = advice {
        print_stdout(&model_hint(&choice));
    }
    Ok(())
}
