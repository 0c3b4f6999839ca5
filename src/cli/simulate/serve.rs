//! `hexcal simulate --serve-ippdme PORT`: the true robot as a simulated CMM, an I++ DME 1.4
//! server over `sim::cmm_world` until the process is killed.

use std::net::TcpListener;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use hexcal::cmm::probing::ProbeSetup;
use hexcal::io;
use hexcal::ippdme::server::Server;
use hexcal::model::LEGS;
use hexcal::sim::cmm_world::CmmWorld;
use hexcal::sim::{SimOptions, Simulator};

use super::cmm::{cmm_header, write_truth};
use super::flags::{SimulateArgs, leg_errors};

/// `--serve-ippdme`: truth.toml as without it (the true robot is drawn first, from the
/// same seed and options), then the simulated CMM until the process is killed.
pub(super) fn run(
    a: &SimulateArgs,
    doc: &io::RobotDocument,
    options: SimOptions,
    port: u16,
) -> Result<()> {
    let Some(state) = a.robot_state.clone() else {
        bail!("--serve-ippdme needs --robot-state FILE (the legs a move command writes)");
    };
    let setup = match &a.setup {
        Some(p) => io::live::read_probe_setup(p)?,
        None => ProbeSetup::default(),
    };
    // A state file that is there already must be readable now, not at the first PtMeas.
    if state.exists() {
        io::live::read_robot_state(&state)?;
    }
    let mut simulator = Simulator::new(&doc.robot, options, a.seed)
        .with_context(|| format!("{}: simulation failed", a.robot.display()))?;
    let (scale, quadratic) = leg_errors(a)?;
    simulator
        .draw_leg_errors(scale, quadratic)
        .with_context(|| format!("{}: simulation failed", a.robot.display()))?;
    std::fs::create_dir_all(&a.out_dir)
        .with_context(|| format!("{}: cannot create the directory", a.out_dir.display()))?;
    let header = cmm_header(a, &simulator, &options);
    let t = write_truth(a, doc, &simulator, &header)?;
    let listener = TcpListener::bind(("127.0.0.1", port))
        .with_context(|| format!("--serve-ippdme: cannot listen on 127.0.0.1:{port}"))?;
    let addr = listener
        .local_addr()
        .context("--serve-ippdme: the listening socket has no address")?;
    let world = CmmWorld::new(simulator, &setup, state_reader(state.clone()), a.seed);
    eprintln!(
        "simulated CMM listening on {addr} (I++ DME 1.4; robot state {}; true robot in {}); stop it with Ctrl-C",
        state.display(),
        t.display()
    );
    Server::new(world)
        .serve(&listener)
        .with_context(|| format!("--serve-ippdme: accepting on {addr} failed"))?;
    Ok(())
}

/// The commanded legs from the robot-state file, read at each call: none while the file
/// does not exist (the robot stands at home), the reader's message when it is bad.
fn state_reader(
    path: PathBuf,
) -> impl FnMut() -> std::result::Result<Option<[f64; LEGS]>, io::FileError> + Send {
    move || {
        if !Path::new(&path).exists() {
            return Ok(None);
        }
        io::live::read_robot_state(&path).map(Some)
    }
}
