//! The simulated CMM's I++ DME server (`hexcal::ippdme::server` over
//! `hexcal::sim::cmm_world`) against the project's own client, against NIST's recorded
//! client sessions (the reply kinds line for line), on the wire (framing, line limit,
//! disconnects, stop), and as `hexcal simulate --serve-ippdme` (the same truth.toml, a
//! point measured through the binary, bad files named).

use crate::common;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::common::fixtures::sspm;
use hexcal::cmm::probing::{Plate, ProbeSetup, plate_targets};
use hexcal::ippdme::protocol::{Command as IppCommand, DataItems, Item};
use hexcal::ippdme::server::{self, MemoryLog, RunningServer, Server, codes};
use hexcal::ippdme::{Client, ClientError};
use hexcal::model::{LEGS, Pose, Robot};
use hexcal::sim::cmm_world::CmmWorld;
use hexcal::sim::{SimOptions, Simulator};
use nalgebra::{Matrix4, Vector3};

const TIMEOUT: Duration = Duration::from_secs(10);

fn manifest(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

type Legs = Arc<Mutex<Result<Option<[f64; LEGS]>, String>>>;

/// A simulated CMM serving in-process, its log, the legs it reads and its true robot.
struct Cmm {
    server: RunningServer<CmmWorld>,
    log: MemoryLog,
    legs: Legs,
    truth: Robot,
}

fn cmm(options: SimOptions) -> Cmm {
    let simulator = Simulator::new(&sspm(), options, 11).unwrap();
    let truth = simulator.truth.clone();
    let legs: Legs = Arc::new(Mutex::new(Ok(None)));
    let source = Arc::clone(&legs);
    let world = CmmWorld::new(
        simulator,
        &ProbeSetup::default(),
        move || source.lock().unwrap().clone(),
        11,
    );
    let log = MemoryLog::new();
    let server = server::spawn_server(Server::new(world).with_log(Box::new(log.clone()))).unwrap();
    Cmm {
        server,
        log,
        legs,
        truth,
    }
}

fn connect(c: &Cmm) -> Client {
    Client::connect(&c.server.address(), TIMEOUT).unwrap()
}

fn server_code(e: &ClientError) -> u16 {
    e.server_error()
        .unwrap_or_else(|| panic!("not a server error: {e}"))
        .code
}

fn homogeneous(p: &Pose) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&p.rotation());
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&p.position);
    m
}

#[test]
fn a_session_measures_the_true_plates_within_the_noise() {
    let c = cmm(SimOptions::default());
    let sigma = SimOptions::default().position_noise_mm;
    let mut client = connect(&c);
    client.start_session().unwrap();
    assert_eq!(client.dme_version().unwrap(), "1.4");
    assert_eq!(client.machine_class().unwrap(), "CartCMM");
    assert!(!client.is_homed().unwrap());
    client.home().unwrap();
    assert!(client.is_homed().unwrap());
    assert_eq!(
        client.enum_tools().unwrap(),
        ["NoTool", "RefTool", "Probe1"]
    );
    client.change_tool("Probe1").unwrap();
    client.on_pt_meas_report(&["X", "Y", "Z", "IJK"]).unwrap();

    // The base plate's face, where the set-up says it is.
    let setup = ProbeSetup::default();
    let base = plate_targets(Plate::Base, &setup.mcs_from_base(), &setup);
    let normal = base.normal;
    for t in &base.features[0] {
        let p = client.pt_meas(&t.point, &t.ijk).unwrap();
        let off = p - t.point;
        assert!(normal.dot(&off).abs() < 5.0 * sigma, "{off}");
        assert!(off.norm() < 5.0 * 3f64.sqrt() * sigma, "{off}");
    }
    // IJK is reported normalised, in the order asked.
    let t = base.features[0][1];
    let mut args: Vec<Item> = ["X", "Y", "Z"]
        .iter()
        .zip(t.point.iter())
        .map(|(k, v)| Item::num_call(k, *v))
        .collect();
    let ijk = t.ijk * 2.5;
    args.push(Item::call(
        "IJK",
        ijk.iter().map(|x| Item::Number(*x)).collect(),
    ));
    let reply = client.transact(&IppCommand::with("PtMeas", args)).unwrap();
    let items = &reply.data[0];
    let keys: Vec<&str> = items
        .iter()
        .map(|i| match i {
            Item::Call { name, .. } => name.as_str(),
            _ => "",
        })
        .collect();
    assert_eq!(keys, ["X", "Y", "Z", "IJK"]);
    let got: Vec<f64> = items
        .args_of("IJK")
        .unwrap()
        .iter()
        .map(|x| x.as_number().unwrap())
        .collect();
    assert!((Vector3::from_vec(got) - t.ijk).norm() < 1e-5);

    // The platform where the true robot stands for the legs of the state.
    let nominal = sspm();
    let target = Pose::new(4.0, -3.0, 104.0, 0.03, -0.02, 0.08);
    let legs = nominal.commanded_legs(&target);
    *c.legs.lock().unwrap() = Ok(Some(legs));
    let fk = c.truth.forward_kinematics_commanded(&legs);
    assert!(fk.converged);
    let mcs_from_platform = setup.mcs_from_base() * homogeneous(&fk.pose);
    let platform = plate_targets(Plate::Platform, &mcs_from_platform, &setup);
    for t in platform.features.iter().flatten() {
        let p = client.pt_meas(&t.point, &t.ijk).unwrap();
        // The clearance of the legs (a few µm) and the CMM noise.
        assert!((p - t.point).norm() < 0.02, "{:?}: {}", t.role, p - t.point);
    }

    let at = Vector3::new(500.0, 250.0, 400.0);
    client.goto(&at).unwrap();
    assert!((client.position().unwrap() - at).norm() < 1e-6);
    assert!(!client.err_status().unwrap());
    client.end_session().unwrap();
    assert_eq!(c.log.error_lines(), Vec::<String>::new());
    assert!(c.log.lines().iter().any(|l| l.starts_with("received: ")));
}

#[test]
fn errors_hold_the_session_until_clear_all_errors() {
    let c = cmm(SimOptions::default().noise_free());
    let mut client = connect(&c);
    client.start_session().unwrap();
    client.home().unwrap();
    let setup = ProbeSetup::default();
    let base = plate_targets(Plate::Base, &setup.mcs_from_base(), &setup);
    let t = base.features[0][0];
    // No tool that measures yet.
    let e = client.pt_meas(&t.point, &t.ijk).unwrap_err();
    assert_eq!(server_code(&e), codes::ILLEGAL_COMMAND, "{e}");
    assert!(e.to_string().contains("NoTool"), "{e}");
    for r in [
        client.change_tool("Probe1").map(drop),
        client.is_homed().map(drop),
        client.end_session(),
    ] {
        assert_eq!(server_code(&r.unwrap_err()), codes::USE_CLEAR_ALL_ERRORS);
    }
    assert!(client.err_status().unwrap());
    client.clear_all_errors().unwrap();
    assert!(!client.err_status().unwrap());
    client.change_tool("Probe1").unwrap();
    assert!(client.pt_meas(&t.point, &t.ijk).is_ok());
    // Into empty space.
    let far = t.point + t.ijk * 200.0;
    let e = client.pt_meas(&far, &t.ijk).unwrap_err();
    assert_eq!(server_code(&e), codes::SURFACE_NOT_FOUND, "{e}");
    assert_eq!(e.server_error().unwrap().severity, 2);
    client.clear_all_errors().unwrap();
    // An unknown tool, a second StartSession.
    assert_eq!(
        server_code(&client.change_tool("Probe9").unwrap_err()),
        codes::TOOL_NOT_FOUND
    );
    client.clear_all_errors().unwrap();
    assert_eq!(
        server_code(&client.start_session().unwrap_err()),
        codes::PROTOCOL_ERROR
    );
    client.clear_all_errors().unwrap();
    // AbortE, then (and only then, 6.3.1.5) ClearAllErrors.
    client.abort().unwrap();
    client.clear_all_errors().unwrap();
    assert!(!client.err_status().unwrap());
    assert!(client.pt_meas(&t.point, &t.ijk).is_ok());
    // A state file that cannot be read: the error names it, the server lives on.
    *c.legs.lock().unwrap() = Err("/tmp/state.txt:1: l3: expected a number".into());
    let e = client.pt_meas(&t.point, &t.ijk).unwrap_err();
    assert_eq!(server_code(&e), codes::ERROR_PROCESSING_METHOD);
    assert!(e.to_string().contains("/tmp/state.txt:1: l3"), "{e}");
    client.clear_all_errors().unwrap();
    *c.legs.lock().unwrap() = Ok(None);
    client.end_session().unwrap();
}

#[test]
fn the_client_refuses_nothing_the_server_allows() {
    let c = cmm(SimOptions::default());
    let mut client = connect(&c);
    client.start_session().unwrap();
    client.dme_version().unwrap();
    client.machine_class().unwrap();
    if !client.is_homed().unwrap() {
        client.home().unwrap();
    }
    let tools = client.enum_tools().unwrap();
    client.change_tool(&tools[2]).unwrap();
    for (path, v) in [
        ("Tool.GoToPar.Speed", 250.0),
        ("Tool.GoToPar.Accel", 800.0),
        ("Tool.PtMeasPar.Speed", 8.0),
        ("Tool.PtMeasPar.Accel", 40.0),
    ] {
        client.set_prop(path, v).unwrap();
    }
    client.on_pt_meas_report(&["X", "Y", "Z", "IJK"]).unwrap();
    let setup = ProbeSetup::default();
    let base = plate_targets(Plate::Base, &setup.mcs_from_base(), &setup);
    for (k, feature) in base.features.iter().enumerate() {
        client.goto(&base.safe_points[k]).unwrap();
        if k > 0 {
            client.goto(&base.hole_bottoms[k - 1]).unwrap();
        }
        for t in feature {
            client.pt_meas(&t.point, &t.ijk).unwrap();
        }
    }
    client.position().unwrap();
    assert!(!client.err_status().unwrap());
    let handle = client.abort_handle();
    std::thread::spawn(move || handle.abort().unwrap())
        .join()
        .unwrap();
    // The client holds back everything but ClearAllErrors after its AbortE.
    assert!(matches!(
        client.is_homed(),
        Err(ClientError::Aborted { .. })
    ));
    client.clear_all_errors().unwrap();
    client.end_session().unwrap();
    drop(client);
    assert_eq!(c.log.error_lines(), Vec::<String>::new());
    // Each line sent is one the client's own parser reads back.
    for l in c.log.lines() {
        if let Some(s) = l.strip_prefix("sent: ") {
            hexcal::ippdme::protocol::parse_response(s).unwrap();
        }
    }
}

/// The `Sent:` and `Received:` lines of a NIST client log.
fn nist_session(name: &str) -> (Vec<String>, Vec<String>) {
    let path = manifest("tests/fixtures/ippdme-sim/nist-recorded-sessions")
        .join(format!("{name}_Client.log"));
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let text = String::from_utf8_lossy(&bytes).replace('\r', "");
    let (mut sent, mut received) = (Vec::new(), Vec::new());
    for l in text.lines() {
        if let Some((_, s)) = l.split_once(" Sent: ") {
            sent.push(s.to_string());
        } else if let Some((_, r)) = l.split_once(" Received: ") {
            received.push(r.to_string());
        }
    }
    (sent, received)
}

/// Sends each command and reads up to its Transaction complete, as NIST's `replay.py`.
fn replay(addr: &str, commands: &[String]) -> Vec<String> {
    let stream = TcpStream::connect(addr).unwrap();
    stream.set_read_timeout(Some(TIMEOUT)).unwrap();
    let mut writer = stream.try_clone().unwrap();
    let mut reader = BufReader::new(stream);
    let mut got = Vec::new();
    for c in commands {
        writer.write_all(format!("{c}\r\n").as_bytes()).unwrap();
        let done = format!("{} %", &c[..5]);
        loop {
            let mut line = String::new();
            assert!(reader.read_line(&mut line).unwrap() > 0, "closed after {c}");
            let line = line.trim_end_matches(['\r', '\n']).to_string();
            let end = line == done;
            got.push(line);
            if end {
                break;
            }
        }
    }
    got
}

/// Tag and kind (`&`, `#`, `%`, `!`) of each line.
fn kinds(lines: &[String]) -> Vec<String> {
    lines.iter().map(|l| l.chars().take(7).collect()).collect()
}

#[test]
fn nist_recorded_sessions_get_the_same_kinds_of_reply_line_for_line() {
    for name in [
        "StartSession",
        "EndSession",
        "GetDMEVersion",
        "Home",
        "IsHomed",
        "EnumTools",
        "ChangeTool",
        "ClearAllErrors",
        "GetErrStatusE",
    ] {
        let (sent, recorded) = nist_session(name);
        assert!(!sent.is_empty(), "{name}");
        // A fresh machine for each session, as NIST's recordings start with one.
        let c = cmm(SimOptions::default());
        let got = replay(&c.server.address(), &sent);
        let mut expected = kinds(&recorded);
        if name == "ChangeTool" {
            // NIST's server makes BaseTool active; the spec's table (6.3.2.14) says
            // ChangeTool on BaseTool "generates error", and EndSession is then refused
            // until ClearAllErrors (6.2.5).
            assert_eq!(sent[1], "00010 ChangeTool(\"BaseTool\")");
            expected = vec![
                "00001 &", "00001 %", "00010 &", "00010 !", "00010 %", "09999 &", "09999 !",
                "09999 %",
            ]
            .into_iter()
            .map(String::from)
            .collect();
        }
        assert_eq!(kinds(&got), expected, "{name}: {got:#?}");
        // The data a machine does not change are NIST's to the character.
        for (g, r) in got.iter().zip(&recorded) {
            if r.contains("DMEVersion") || r.contains("IsHomed") || r.contains("ErrStatus") {
                assert_eq!(g, r, "{name}");
            }
            if name == "EnumTools" && r.contains('#') {
                assert_eq!(g, r);
            }
        }
        if name != "ChangeTool" {
            assert_eq!(c.log.error_lines(), Vec::<String>::new(), "{name}");
        }
    }
}

/// Reads what the server sends within a short while.
fn read_for(stream: &mut TcpStream, lines: usize) -> Vec<String> {
    stream.set_read_timeout(Some(TIMEOUT)).unwrap();
    let mut buf = Vec::new();
    let mut chunk = [0u8; 4096];
    while buf.iter().filter(|&&b| b == b'\n').count() < lines {
        let n = stream.read(&mut chunk).unwrap();
        assert!(n > 0, "closed: {}", String::from_utf8_lossy(&buf));
        buf.extend_from_slice(&chunk[..n]);
    }
    let text = String::from_utf8(buf).unwrap();
    assert!(text.ends_with("\r\n"), "{text:?}");
    text.split("\r\n")
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect()
}

#[test]
fn lines_are_cr_lf_printable_and_at_most_65536_characters() {
    let c = cmm(SimOptions::default());
    let mut s = TcpStream::connect(c.server.addr()).unwrap();
    // A bare LF, a character outside 32..126: one unsolicited error, no transaction.
    s.write_all(b"00001 StartSession()\n").unwrap();
    let out = read_for(&mut s, 1);
    assert_eq!(out.len(), 1);
    assert!(out[0].starts_with("E0000 ! Error(3, 0007,"), "{out:?}");
    s.write_all("00002 StartSession()\u{e9}\r\n".as_bytes())
        .unwrap();
    let out = read_for(&mut s, 1);
    assert!(out[0].starts_with("E0000 ! Error(3, 0007,"), "{out:?}");
    // Two commands in one write are answered in order.
    s.write_all(b"00003 StartSession()\r\n00004 GetDMEVersion()\r\n")
        .unwrap();
    assert_eq!(
        read_for(&mut s, 5),
        [
            "00003 &",
            "00003 %",
            "00004 &",
            "00004 # DMEVersion(\"1.4\")",
            "00004 %"
        ]
    );
    // The longest line allowed is read; one more character is not.
    let mut longest = String::from("00005 GetProp(Tool.GoToPar.Speed()");
    longest.push_str(&" ".repeat(65_536 - longest.len() - 1));
    longest.push(')');
    assert_eq!(longest.len(), 65_536);
    s.write_all(format!("{longest}\r\n").as_bytes()).unwrap();
    let out = read_for(&mut s, 3);
    assert_eq!(out[1], "00005 # Tool.GoToPar.Speed(100)");
    let too_long = format!("{longest} \r\n");
    s.write_all(too_long.as_bytes()).unwrap();
    let out = read_for(&mut s, 1);
    assert!(out[0].starts_with("E0000 ! Error(2, 0000,"), "{out:?}");
    assert!(out[0].len() < 4096, "{}", out[0].len());
    // The rest of that line is dropped; the session goes on after ClearAllErrors.
    s.write_all(b"00006 ClearAllErrors()\r\n00007 IsHomed()\r\n")
        .unwrap();
    assert_eq!(
        read_for(&mut s, 5),
        [
            "00006 &",
            "00006 %",
            "00007 &",
            "00007 # IsHomed(0)",
            "00007 %"
        ]
    );
}

#[test]
fn one_client_at_a_time_and_the_next_after_a_disconnect() {
    let c = cmm(SimOptions::default());
    let mut a = connect(&c);
    a.start_session().unwrap();
    a.home().unwrap();
    a.change_tool("Probe1").unwrap();
    // A second client waits until the first has gone.
    let addr = c.server.address();
    let second = std::thread::spawn(move || {
        let mut b = Client::connect(&addr, TIMEOUT).unwrap();
        // The first session ended with its connection; the machine stays homed.
        b.start_session().unwrap();
        let homed = b.is_homed().unwrap();
        b.end_session().unwrap();
        homed
    });
    std::thread::sleep(Duration::from_millis(100));
    assert!(!second.is_finished());
    a.transact(&IppCommand::new("GetDMEVersion")).unwrap();
    drop(a);
    assert!(second.join().unwrap());
    // Stopping disconnects a client that is still connected.
    let mut d = connect(&c);
    d.start_session().unwrap();
    let server = c.server.stop().unwrap();
    assert!(matches!(
        d.is_homed(),
        Err(ClientError::Closed { .. }) | Err(ClientError::Io { .. })
    ));
    let lines = c.log.lines();
    assert_eq!(
        lines
            .iter()
            .filter(|l| l.starts_with("connected: "))
            .count(),
        3,
        "{lines:#?}"
    );
    // The machine comes back with the server.
    assert!(server.machine().platform_plate().radius_mm > 0.0);
}

/// `hexcal simulate …` with its stderr read until the server says where it listens;
/// killed and waited for when dropped.
struct Served {
    child: Child,
    addr: String,
    /// Kept open: the server may still write to it.
    _stderr: Option<BufReader<std::process::ChildStderr>>,
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn hexcal() -> Command {
    common::cli::command()
}

fn serve(args: &[&str]) -> Served {
    let child = hexcal()
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut served = Served {
        child,
        addr: String::new(),
        _stderr: None,
    };
    let mut stderr = BufReader::new(served.child.stderr.take().unwrap());
    let mut seen = String::new();
    loop {
        let mut line = String::new();
        if stderr.read_line(&mut line).unwrap() == 0 {
            panic!("hexcal ended before listening:\n{seen}");
        }
        seen.push_str(&line);
        if let Some((_, rest)) = line.split_once("listening on ") {
            served.addr = rest
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == ':')
                .collect();
            served._stderr = Some(stderr);
            return served;
        }
    }
}

#[test]
fn simulate_serve_ippdme_writes_the_same_truth_and_measures_through_the_state_file() {
    let dir = tempfile::tempdir().unwrap();
    let robot = manifest("assets/robots/sspm.toml");
    let robot = robot.to_str().unwrap();
    let files = dir.path().join("files");
    let live = dir.path().join("live");
    let state = dir.path().join("state.txt");
    let status = hexcal()
        .args(["simulate", "--robot", robot, "--seed", "5", "--out-dir"])
        .arg(&files)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let served = serve(&[
        "simulate",
        "--robot",
        robot,
        "--seed",
        "5",
        "--serve-ippdme",
        "0",
        "--robot-state",
        state.to_str().unwrap(),
        "--out-dir",
        live.to_str().unwrap(),
    ]);
    let truth_bytes = std::fs::read(live.join("truth.toml")).unwrap();
    assert_eq!(
        truth_bytes,
        std::fs::read(files.join("truth.toml")).unwrap()
    );
    assert!(!live.join("measurements.csv").exists());
    assert!(served.addr.starts_with("127.0.0.1:"), "{}", served.addr);
    assert!(!served.addr.ends_with(":0"));

    let mut client = Client::connect(&served.addr, TIMEOUT).unwrap();
    client.start_session().unwrap();
    client.home().unwrap();
    client.change_tool("Probe1").unwrap();
    let setup = ProbeSetup::default();
    let base = plate_targets(Plate::Base, &setup.mcs_from_base(), &setup);
    let t = base.features[0][2];
    let p = client.pt_meas(&t.point, &t.ijk).unwrap();
    assert!((p - t.point).norm() < 0.005, "{}", p - t.point);

    // The platform follows the state file: where truth.toml's robot puts it.
    let truth = hexcal::io::read_robot(&live.join("truth.toml"))
        .unwrap()
        .robot;
    let nominal = sspm();
    let legs = nominal.commanded_legs(&Pose::new(-3.0, 2.0, 97.0, -0.02, 0.04, -0.1));
    std::fs::write(&state, hexcal::io::live::robot_state_line(&legs)).unwrap();
    let fk = truth.forward_kinematics_commanded(&legs);
    let mcs_from_platform = setup.mcs_from_base() * homogeneous(&fk.pose);
    let platform = plate_targets(Plate::Platform, &mcs_from_platform, &setup);
    for t in &platform.features[0] {
        let p = client.pt_meas(&t.point, &t.ijk).unwrap();
        assert!((p - t.point).norm() < 0.02, "{}", p - t.point);
    }
    // A state file gone bad: the PtMeas says which file, line and leg.
    std::fs::write(&state, "1,2,x,4,5,6\n").unwrap();
    let e = client.pt_meas(&t.point, &t.ijk).unwrap_err();
    assert_eq!(server_code(&e), codes::ERROR_PROCESSING_METHOD);
    let text = e.to_string();
    assert!(
        text.contains("state.txt:1") && text.contains("l3"),
        "{text}"
    );
    client.clear_all_errors().unwrap();
    client.end_session().unwrap();
}

#[test]
fn simulate_serve_ippdme_names_a_bad_setup_or_state_file() {
    let dir = tempfile::tempdir().unwrap();
    let robot = manifest("assets/robots/sspm.toml");
    let setup = dir.path().join("setup.toml");
    std::fs::write(&setup, "clearance_mm = 20\nhole_dept_mm = 2\n").unwrap();
    let state = dir.path().join("state.txt");
    let run = |extra: &[&Path]| {
        let mut cmd = hexcal();
        cmd.arg("simulate")
            .arg("--robot")
            .arg(&robot)
            .args(["--serve-ippdme", "0", "--robot-state"])
            .arg(&state)
            .arg("--out-dir")
            .arg(dir.path().join("out"));
        if let Some(s) = extra.first() {
            cmd.arg("--setup").arg(s);
        }
        let out = cmd.stdin(Stdio::null()).output().unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8(out.stderr).unwrap();
        let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
        assert_eq!(errors.len(), 1, "{err}");
        errors[0].to_string()
    };
    let e = run(&[&setup]);
    assert!(
        e.contains("setup.toml:2") && e.contains("hole_dept_mm"),
        "{e}"
    );
    std::fs::write(&state, "1,2,3\n").unwrap();
    let e = run(&[]);
    assert!(
        e.contains("state.txt:1") && e.contains("6 leg lengths"),
        "{e}"
    );
    // --robot-state belongs to --serve-ippdme.
    let out = hexcal()
        .arg("simulate")
        .arg("--robot")
        .arg(&robot)
        .args(["--serve-ippdme", "0", "--out-dir"])
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert!(!out.status.success());
}

#[test]
fn the_probe_parks_after_each_plate_and_its_approach_fits_the_holes() {
    use hexcal::measure::{LiveSession, PoseOutcome};
    let c = cmm(SimOptions::default());
    let setup = ProbeSetup {
        park_mm: Some(Vector3::new(0.0, -100.0, 400.0)),
        ..ProbeSetup::default()
    };
    let mut session = LiveSession::open(&c.server.address(), None, setup, TIMEOUT).unwrap();
    session.measure_base(&mut |_| {}).unwrap();
    let nominal = sspm();
    let legs = nominal.commanded_legs(&Pose::new(4.0, -3.0, 104.0, 0.03, -0.02, 0.08));
    *c.legs.lock().unwrap() = Ok(Some(legs));
    let outcome = session
        .measure_pose(
            &hexcal::measurement::PoseId::parse("1"),
            &legs,
            &nominal,
            &mut |_| {},
        )
        .unwrap();
    assert!(matches!(outcome, PoseOutcome::Measured(_)));
    session.close().unwrap();

    let received: Vec<String> = c
        .log
        .lines()
        .into_iter()
        .filter_map(|l| l.strip_prefix("received: ").map(|s| s[6..].to_string()))
        .collect();
    // Half the room between the tip (0 here) and the wall of a 10 mm hole, set before the
    // first touch, in and out alike.
    let first_touch = received
        .iter()
        .position(|l| l.starts_with("PtMeas"))
        .unwrap();
    for prop in ["Approach", "Retract"] {
        let at = received
            .iter()
            .position(|l| *l == format!("SetProp(Tool.PtMeasPar.{prop}(2.5))"))
            .unwrap_or_else(|| panic!("no {prop}: {received:#?}"));
        assert!(at < first_touch);
    }
    // The park point after the base and after the pose; from there the next plate starts
    // at a safe point above its face, not with a touch.
    let park = "GoTo(X(0), Y(-100), Z(400))";
    let parks: Vec<usize> = (0..received.len())
        .filter(|&i| received[i] == park)
        .collect();
    assert_eq!(parks.len(), 2, "{received:#?}");
    let last_touch = received
        .iter()
        .rposition(|l| l.starts_with("PtMeas"))
        .unwrap();
    assert!(parks[1] > last_touch);
    assert!(received[parks[0] - 1].starts_with("GoTo"));
    assert!(received[parks[0] + 1].starts_with("GoTo"));
}
