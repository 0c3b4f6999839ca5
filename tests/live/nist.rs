//! The I++ DME client against what NIST made: the reply parser on every reply line of
//! NIST's recorded sessions, and the client and `hexcal measure` against NIST's own server
//! (built from `tests/fixtures/ippdme-sim/` with g++; SKIPPED without a C++ compiler, a
//! failure on CI), whose machine has no part: each point is the target moved by the 3 mm
//! tip along IJK, so every frame is the predicted one moved 3 mm along the platform's z.

use crate::common;

use std::io::Read as _;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use hexcal::ippdme::protocol::{ResponseKind, parse_response};
use hexcal::ippdme::{Client, ClientError};
use nalgebra::Vector3;

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/ippdme-sim")
        .join(rel)
}

/// The `Received:` lines of a NIST client log.
fn received_lines(path: &Path) -> Vec<String> {
    let bytes = std::fs::read(path).unwrap();
    String::from_utf8_lossy(&bytes)
        .replace('\r', "")
        .lines()
        .filter_map(|l| l.split_once(" Received: ").map(|(_, r)| r.to_string()))
        .collect()
}

#[test]
fn every_reply_line_nist_recorded_is_read() {
    let dir = fixture("nist-recorded-sessions");
    let mut lines = 0;
    let mut kinds = [0usize; 4];
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if !path.to_string_lossy().contains("Client") {
            continue;
        }
        for line in received_lines(&path) {
            let r =
                parse_response(&line).unwrap_or_else(|e| panic!("{}: {line}: {e}", path.display()));
            kinds[match r.kind {
                ResponseKind::Ack => 0,
                ResponseKind::Complete => 1,
                ResponseKind::Data(_) => 2,
                ResponseKind::Error(_) => 3,
            }] += 1;
            // What was read formats back to a line that reads the same.
            assert_eq!(parse_response(&r.to_string()).unwrap(), r, "{line}");
            lines += 1;
        }
    }
    assert!(lines > 1500, "only {lines} reply lines found");
    assert!(kinds.iter().all(|&k| k > 20), "{kinds:?}");
}

/// NIST's server built once into the target directory; None (SKIPPED) without g++.
fn nist_server() -> Option<PathBuf> {
    static BUILT: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("nist-ippdme");
            let bin = out.join("nist_ippserver");
            if bin.exists() {
                return Some(bin);
            }
            let have_gxx = Command::new("g++")
                .arg("--version")
                .stdout(Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            if !have_gxx {
                common::skip::skip(
                    "the tests against NIST's I++ DME server",
                    "there is no g++ to build it (.ci/run installs it)",
                );
                return None;
            }
            let status = Command::new("sh")
                .arg(fixture("build.sh"))
                .arg(&out)
                .stdout(Stdio::null())
                .status()
                .unwrap();
            assert!(status.success(), "building NIST's server failed");
            Some(bin)
        })
        .clone()
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// NIST's server, behind a recording proxy: the server buffers its log file and is only
/// ever killed, so what it sent is taken from the wire.
struct Running {
    child: Child,
    /// Where clients connect (the proxy).
    port: u16,
    /// Every line the server sent, as the proxy saw it.
    sent: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

fn proxy(server_port: u16) -> (u16, std::sync::Arc<std::sync::Mutex<Vec<String>>>) {
    use std::io::Write as _;
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let sent = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let record = sent.clone();
    std::thread::spawn(move || {
        for client in listener.incoming() {
            let Ok(mut client) = client else { return };
            let Ok(mut server) = std::net::TcpStream::connect(("127.0.0.1", server_port)) else {
                return;
            };
            let (mut c2, mut s2) = (client.try_clone().unwrap(), server.try_clone().unwrap());
            let up = std::thread::spawn(move || {
                let _ = std::io::copy(&mut c2, &mut s2);
                let _ = s2.shutdown(std::net::Shutdown::Write);
            });
            let mut buf = [0u8; 8192];
            let mut pending = Vec::new();
            while let Ok(n) = server.read(&mut buf) {
                if n == 0 || client.write_all(&buf[..n]).is_err() {
                    break;
                }
                pending.extend_from_slice(&buf[..n]);
                while let Some(i) = pending.windows(2).position(|w| w == b"\r\n") {
                    let line: Vec<u8> = pending.drain(..i + 2).collect();
                    let text = String::from_utf8_lossy(&line[..i]).into_owned();
                    record.lock().unwrap().push(text);
                }
            }
            let _ = client.shutdown(std::net::Shutdown::Both);
            let _ = up.join();
        }
    });
    (port, sent)
}

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start_nist(dir: &Path) -> Option<Running> {
    let bin = nist_server()?;
    let port = free_port();
    let log = dir.join("server.log");
    let child = Command::new(bin)
        .arg(port.to_string())
        .arg(&log)
        .arg("1")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // It listens once it has started; a connect that is refused is tried again.
    let until = Instant::now() + Duration::from_secs(10);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(Instant::now() < until, "NIST's server did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    // That probe connection counted as a client; the server takes the next one.
    std::thread::sleep(Duration::from_millis(600));
    let (port, sent) = proxy(port);
    Some(Running { child, port, sent })
}

impl Running {
    /// What the server sent, once nothing more has come for a moment.
    fn settled(&self) -> Vec<String> {
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut seen = usize::MAX;
        loop {
            let lines = self.sent.lock().unwrap().clone();
            if lines.len() == seen || Instant::now() > deadline {
                return lines;
            }
            seen = lines.len();
            std::thread::sleep(Duration::from_millis(300));
        }
    }
}

#[test]
fn the_client_speaks_to_nists_server() {
    let dir = tempfile::tempdir().unwrap();
    let Some(server) = start_nist(dir.path()) else {
        return;
    };
    let mut c = Client::connect(
        &format!("127.0.0.1:{}", server.port),
        Duration::from_secs(60),
    )
    .unwrap();
    c.start_session().unwrap();
    assert_eq!(c.dme_version().unwrap(), "1.4");
    assert_eq!(c.machine_class().unwrap(), "CartCMMWithRotaryTable");
    assert!(!c.is_homed().unwrap());
    // Measuring before homing and choosing a tool is an error of severity ≥ 2: the server
    // refuses everything but ClearAllErrors until it is sent.
    let e = c
        .pt_meas(&Vector3::new(1.0, 2.0, 3.0), &Vector3::z())
        .unwrap_err();
    let err = e.server_error().expect("a server error").clone();
    assert!(err.severity >= 2, "{e}");
    assert!(c.err_status().unwrap());
    assert!(c.home().is_err(), "the error state refuses Home()");
    c.clear_all_errors().unwrap();
    assert!(!c.err_status().unwrap());
    c.home().unwrap();
    assert!(c.is_homed().unwrap());
    assert_eq!(c.enum_tools().unwrap(), ["NoTool", "RefTool", "Probe1"]);
    let e = c.change_tool("Probe9").unwrap_err();
    assert_eq!(e.server_error().map(|e| e.code), Some(1502), "{e}");
    c.clear_all_errors().unwrap();
    c.change_tool("Probe1").unwrap();
    c.on_pt_meas_report(&["X", "Y", "Z", "IJK"]).unwrap();
    c.set_prop("Tool.GoToPar.Speed", 500.0).unwrap();
    c.set_prop("Tool.PtMeasPar.Speed", 500.0).unwrap();
    let target = Vector3::new(10.0, 20.0, 30.0);
    let ijk = Vector3::new(1.0, 1.0, 1.0);
    let p = c.pt_meas(&target, &ijk).unwrap();
    // No part: the target moved by the 3 mm tip along the normalised IJK.
    assert!((p - (target + ijk.normalize() * 3.0)).norm() < 2e-5, "{p}");
    c.goto(&Vector3::new(-5.0, 6.0, 7.0)).unwrap();
    assert!((c.position().unwrap() - Vector3::new(-5.0, 6.0, 7.0)).norm() < 1e-4);
    // AbortE during a long move ends it with "Transaction aborted"; ClearAllErrors
    // continues.
    c.set_prop("Tool.GoToPar.Speed", 5.0).unwrap();
    let abort = c.abort_handle();
    let t = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(400));
        abort.abort().unwrap();
    });
    let e = c.goto(&Vector3::new(400.0, 400.0, 400.0)).unwrap_err();
    t.join().unwrap();
    assert!(matches!(e, ClientError::Aborted { .. }), "{e}");
    assert!(
        c.position().is_err(),
        "nothing but ClearAllErrors after AbortE"
    );
    c.clear_all_errors().unwrap();
    c.position().unwrap();
    c.end_session().unwrap();
    drop(c);
    let sent = server.settled();
    let errors: Vec<&String> = sent.iter().filter(|l| l.contains(" ! ")).collect();
    // The three refusals asked for above and the aborted move.
    assert_eq!(errors.len(), 4, "{errors:#?}");
    for code in ["1502", "0006"] {
        assert!(
            errors.iter().any(|l| l.contains(code)),
            "{code}: {errors:#?}"
        );
    }
}

#[test]
fn a_thirteen_pose_measure_run_gives_the_predicted_frames_moved_by_the_tip() {
    let dir = tempfile::tempdir().unwrap();
    let Some(server) = start_nist(dir.path()) else {
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot_path = root.join("assets/robots/sspm.toml");
    let plan = dir.path().join("plan.csv");
    // The first 13 poses of the demo's calibration set, by their commanded legs.
    let demo =
        std::fs::read_to_string(root.join("assets/datasets/sspm-demo/measurements.csv")).unwrap();
    let mut text = String::from("pose,l1,l2,l3,l4,l5,l6\n");
    for line in demo
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .take(13)
    {
        let cells: Vec<&str> = line.split(',').take(7).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    std::fs::write(&plan, text).unwrap();
    let out = dir.path().join("M.csv");
    let features = dir.path().join("F.csv");
    let run = common::cli::command()
        .arg("measure")
        .arg("--robot")
        .arg(&robot_path)
        .arg("--plan")
        .arg(&plan)
        .arg("--cmm")
        .arg(format!("127.0.0.1:{}", server.port))
        .arg("--out")
        .arg(&out)
        .arg("--features")
        .arg(&features)
        .arg("--setup")
        .arg(root.join("tests/fixtures/live/nist-setup.toml"))
        .arg("--move-command")
        .arg("true")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert_eq!(
        stderr.matches("from the prediction").count(),
        13,
        "{stderr}"
    );
    let sent = server.settled();
    let errors: Vec<&String> = sent.iter().filter(|l| l.contains(" ! ")).collect();
    assert!(errors.is_empty(), "the server sent errors: {errors:#?}");
    // Session, base, 13 poses, end: each transaction acknowledged and completed.
    let acks = sent.iter().filter(|l| l.ends_with(" &")).count();
    let done = sent.iter().filter(|l| l.ends_with(" %")).count();
    assert_eq!(acks, done);
    assert!(done > 14 * 28, "{done} transactions");
    let robot = hexcal::io::read_robot(&robot_path).unwrap().robot;
    let measured = hexcal::io::read_measurements(&out, &robot)
        .unwrap()
        .measurements;
    assert_eq!(measured.len(), 13);
    for m in &measured {
        let predicted = robot.forward_kinematics_commanded(&m.commanded_legs);
        assert!(predicted.converged);
        let r = predicted.pose.rotation();
        let expected = predicted.pose.position + r * Vector3::z() * 3.0;
        let dp = (m.measured.position - expected).norm();
        let dr = (m.measured.rotation() - r).norm();
        assert!(dp < 1e-4, "pose {}: {dp} mm from p + 3 R z", m.id);
        assert!(dr < 1e-6, "pose {}: rotation off by {dr}", m.id);
    }
    // The features file: the base once, then 4 plane points and 2 holes per pose.
    let f = hexcal::io::features::read_features(&features).unwrap();
    assert_eq!(f.features.len(), 6 + 13 * 6);
}
