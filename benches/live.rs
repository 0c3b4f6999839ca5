//! Live measurement over I++ DME on localhost (issue 15): one `PtMeas` round trip through the
//! client against the simulated CMM, the server's own answer to the same line (so the
//! client's and the wire's share is the difference), and a whole 13-pose session (open,
//! base, 13 platforms of 12 points, end) as `hexcal measure` runs it, files aside.

use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hexcal::cmm::probing::ProbeSetup;
use hexcal::ippdme::Client;
use hexcal::ippdme::server::{Server, spawn};
use hexcal::measure::{LiveSession, PoseOutcome};
use hexcal::measurement::PoseId;
use hexcal::sim::cmm_world::CmmWorld;
use hexcal::sim::{SimOptions, Simulator};
use nalgebra::Vector3;

type Legs = Arc<Mutex<Option<[f64; 6]>>>;

/// The simulated CMM with its robot at the legs in `legs` (what a move command sets).
fn world(legs: Legs) -> CmmWorld {
    let robot = hexcal::io::read_robot(Path::new("assets/robots/sspm.toml"))
        .expect("robot")
        .robot;
    let sim = Simulator::new(&robot, SimOptions::default(), 1).expect("sim");
    CmmWorld::new(
        sim,
        &ProbeSetup::default(),
        move || Ok::<_, String>(legs.lock().map_err(|e| e.to_string())?.to_owned()),
        1,
    )
}

fn bench(c: &mut Criterion) {
    let setup = ProbeSetup::default();
    // A point on the base plate's face, probed along its normal.
    let m = setup.mcs_from_base();
    let n = m.fixed_view::<3, 1>(0, 2).into_owned();
    let target = setup.base_pose.position + m.fixed_view::<3, 1>(0, 0).into_owned() * 60.0;

    let legs_now: Legs = Arc::new(Mutex::new(None));
    let server = spawn(world(legs_now.clone())).expect("server");
    let mut client = Client::connect(&server.address(), Duration::from_secs(10)).expect("connect");
    client.start_session().expect("session");
    client.home().expect("home");
    client.change_tool("Probe1").expect("tool");
    client
        .on_pt_meas_report(&["X", "Y", "Z", "IJK"])
        .expect("report");
    c.bench_function("ptmeas_round_trip_localhost", |b| {
        b.iter(|| client.pt_meas(&target, &n).expect("ptmeas"))
    });
    // The server takes one client at a time: this one leaves before the sessions come.
    client.end_session().expect("end");
    drop(client);

    let mut direct = Server::new(world(Arc::new(Mutex::new(None))));
    for line in [
        "00001 StartSession()",
        "00002 Home()",
        "00003 ChangeTool(\"Probe1\")",
        "00004 OnPtMeasReport(X(), Y(), Z(), IJK())",
    ] {
        direct.answer(format!("{line}\r\n").as_bytes());
    }
    let line = format!(
        "00005 PtMeas(X({}), Y({}), Z({}), IJK({}, {}, {}))\r\n",
        target.x, target.y, target.z, n.x, n.y, n.z
    );
    c.bench_function("ptmeas_server_answer_only", |b| {
        b.iter(|| direct.answer(line.as_bytes()))
    });

    let robot = hexcal::io::read_robot(Path::new("assets/robots/sspm.toml"))
        .expect("robot")
        .robot;
    let legs: Vec<[f64; 6]> = (0..13)
        .map(|k| {
            let mut p = robot.home;
            p.position += Vector3::new(
                (k as f64 * 0.7).sin() * 8.0,
                (k as f64 * 1.3).cos() * 8.0,
                (k as f64 * 0.5).sin() * 5.0,
            );
            robot.commanded_legs(&p)
        })
        .collect();
    let mut group = c.benchmark_group("live_session");
    group.sample_size(10);
    group.bench_function("thirteen_poses_localhost", |b| {
        b.iter(|| {
            let mut s = LiveSession::open(
                &server.address(),
                None,
                ProbeSetup::default(),
                Duration::from_secs(10),
            )
            .expect("open");
            s.measure_base(&mut |_| {}).expect("base");
            for (k, l) in legs.iter().enumerate() {
                *legs_now.lock().expect("legs") = Some(*l);
                let outcome = s
                    .measure_pose(&PoseId::from(k), l, &robot, &mut |_| {})
                    .expect("pose");
                assert!(matches!(outcome, PoseOutcome::Measured(_)), "{outcome:?}");
            }
            *legs_now.lock().expect("legs") = None;
            s.close().expect("close");
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
