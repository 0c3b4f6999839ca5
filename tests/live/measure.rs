//! A calibration measured live: `hexcal measure` against the simulated CMM
//! (`hexcal simulate --serve-ippdme`) pose by pose, identified, and compared with the same
//! true robot measured through exported files; a server killed in the middle of a run and
//! `--resume`; and the client's faults against scripted servers (refused, silent, dropped,
//! malformed, overlong, another tag), each one message naming what happened.

use crate::common;
use crate::common::fixtures::sspm_path;
use std::io::{BufRead as _, BufReader, Write as _};
use std::net::TcpListener;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::Duration;

use hexcal::ippdme::{Client, ClientError};
use proptest::prelude::*;

/// `hexcal simulate --serve-ippdme 0`, with the port it printed.
pub(super) struct SimulatedCmm {
    child: Child,
    pub(super) address: String,
}

impl Drop for SimulatedCmm {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub(super) fn serve(dir: &Path, state: &Path, seed: u64) -> SimulatedCmm {
    serve_with(dir, state, seed, &[])
}

/// [`serve`] with more of `simulate`'s options for the true robot.
pub(super) fn serve_with(dir: &Path, state: &Path, seed: u64, options: &[&str]) -> SimulatedCmm {
    let mut child = common::cli::command()
        .args([
            "simulate",
            "--serve-ippdme",
            "0",
            "--seed",
            &seed.to_string(),
        ])
        .args(options)
        .arg("--robot")
        .arg(sspm_path())
        .arg("--robot-state")
        .arg(state)
        .arg("--out-dir")
        .arg(dir)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let mut lines = BufReader::new(stderr).lines();
    let address = loop {
        let line = lines
            .next()
            .expect("the server printed no address")
            .unwrap();
        if let Some(a) = line
            .split_whitespace()
            .find(|w| w.starts_with("127.0.0.1:"))
        {
            break a.to_string();
        }
    };
    // The rest of its stderr is not read: it prints nothing more while it serves.
    SimulatedCmm { child, address }
}

fn identify_validation_rms(measurements: &Path, validation: &Path, json: &Path) -> f64 {
    let out = common::cli::command()
        .arg("identify")
        .arg("--robot")
        .arg(sspm_path())
        .arg("--measurements")
        .arg(measurements)
        .arg("--validate")
        .arg(validation)
        .arg("--json")
        .arg(json)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    v["validation_after"]["rms_position_mm"].as_f64().unwrap()
}

fn measure(
    address: &str,
    plan: &Path,
    out: &Path,
    features: &Path,
    move_command: &str,
    resume: bool,
) -> std::process::Output {
    let mut c = common::cli::command();
    c.arg("measure")
        .arg("--robot")
        .arg(sspm_path())
        .arg("--plan")
        .arg(plan)
        .args(["--cmm", address, "--timeout", "20"])
        .arg("--out")
        .arg(out)
        .arg("--features")
        .arg(features)
        .args(["--move-command", move_command]);
    if resume {
        c.arg("--resume");
    }
    c.stdin(Stdio::null()).output().unwrap()
}

pub(super) fn move_to_state(state: &Path) -> String {
    format!(
        "echo {{l1}},{{l2}},{{l3}},{{l4}},{{l5}},{{l6}} > '{}'",
        state.display()
    )
}

#[test]
fn a_live_calibration_is_as_accurate_as_one_through_files() {
    let dir = tempfile::tempdir().unwrap();
    let files = dir.path().join("files");
    let live = dir.path().join("live");
    let run = common::cli::command()
        .args(["simulate", "--seed", "5"])
        .arg("--robot")
        .arg(sspm_path())
        .arg("--out-dir")
        .arg(&files)
        .output()
        .unwrap();
    assert!(run.status.success());
    let state = dir.path().join("state");
    let cmm = serve(&live, &state, 5);
    assert_eq!(
        std::fs::read_to_string(files.join("truth.toml")).unwrap(),
        std::fs::read_to_string(live.join("truth.toml")).unwrap(),
        "the same seed is the same true robot"
    );
    // The same 13 commanded poses as the exported experiment (its file is a plan).
    let plan = files.join("measurements.csv");
    let out = dir.path().join("M.csv");
    let features = dir.path().join("F.csv");
    let run = measure(
        &cmm.address,
        &plan,
        &out,
        &features,
        &move_to_state(&state),
        false,
    );
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert_eq!(
        stderr.matches("from the prediction").count(),
        13,
        "{stderr}"
    );
    let validation = files.join("validation.csv");
    let through_files = identify_validation_rms(&plan, &validation, &dir.path().join("a.json"));
    let measured_live = identify_validation_rms(&out, &validation, &dir.path().join("b.json"));
    eprintln!(
        "validation rms after calibration: {:.2} µm through files, {:.2} µm live",
        through_files * 1e3,
        measured_live * 1e3
    );
    assert!(
        measured_live < 1.5 * through_files + 0.002,
        "live {measured_live} mm against files {through_files} mm"
    );
    // Identification recovers the robot far below the nominal model's error.
    assert!(measured_live < 0.01, "{measured_live} mm");
}

#[test]
fn a_server_killed_at_pose_4_leaves_3_poses_and_resume_finishes() {
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("state");
    let files = dir.path().join("files");
    let run = common::cli::command()
        .args(["simulate", "--seed", "2"])
        .arg("--robot")
        .arg(sspm_path())
        .arg("--out-dir")
        .arg(&files)
        .output()
        .unwrap();
    assert!(run.status.success());
    let plan = files.join("measurements.csv");
    let cmm = serve(&dir.path().join("a"), &state, 2);
    let pid = cmm.child.id();
    let out = dir.path().join("M.csv");
    let features = dir.path().join("F.csv");
    // The move to pose 4 kills the CMM: the connection drops in the middle of the run.
    let kill_at_4 = format!(
        "if [ {{pose}} = 4 ]; then kill {pid}; sleep 0.2; fi; {}",
        move_to_state(&state)
    );
    let run = measure(&cmm.address, &plan, &out, &features, &kill_at_4, false);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "{stderr}");
    let error = stderr.lines().last().unwrap_or("");
    assert!(error.starts_with("error: "), "{stderr}");
    assert!(error.contains("pose 4"), "{error}");
    assert!(error.contains("3 of 13 poses measured and kept"), "{error}");
    let robot_model = hexcal::io::read_robot(&sspm_path()).unwrap().robot;
    let kept = hexcal::io::read_measurements(&out, &robot_model)
        .unwrap()
        .measurements;
    assert_eq!(kept.len(), 3);
    drop(cmm);
    // Without --resume nothing already measured is overwritten.
    let again = measure("127.0.0.1:1", &plan, &out, &features, "true", false);
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    assert_eq!(
        hexcal::io::read_measurements(&out, &robot_model)
            .unwrap()
            .measurements
            .len(),
        3
    );
    // The same CMM again: --resume measures poses 4 to 13 on the base it already has.
    let cmm = serve(&dir.path().join("b"), &state, 2);
    let run = measure(
        &cmm.address,
        &plan,
        &out,
        &features,
        &move_to_state(&state),
        true,
    );
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(stderr.contains("3 of 13 poses in"), "{stderr}");
    assert!(
        !stderr.contains("base: plane"),
        "the base is not probed again: {stderr}"
    );
    let all = hexcal::io::read_measurements(&out, &robot_model)
        .unwrap()
        .measurements;
    assert_eq!(all.len(), 13);
    assert_eq!(
        all[..3],
        kept[..],
        "the first three poses are kept as they were"
    );
    let f = hexcal::io::features::read_features(&features).unwrap();
    assert_eq!(f.features.len(), 6 * 14);
}

/// A scripted server: answers each received line with `reply(line)`, raw bytes.
fn scripted(reply: impl Fn(&str) -> Option<Vec<u8>> + Send + 'static) -> String {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    std::thread::spawn(move || {
        let Ok((stream, _)) = listener.accept() else {
            return;
        };
        let mut w = stream.try_clone().unwrap();
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { return };
            match reply(line.trim_end()) {
                Some(bytes) => {
                    if w.write_all(&bytes).is_err() {
                        return;
                    }
                }
                None => return, // drop the connection
            }
        }
    });
    address
}

fn ok(line: &str) -> Vec<u8> {
    format!("{0} &\r\n{0} %\r\n", &line[..5]).into_bytes()
}

fn client(address: &str) -> Client {
    Client::connect(address, Duration::from_millis(500)).unwrap()
}

#[test]
fn each_fault_is_one_message_naming_the_command_and_what_happened() {
    // Nothing listens.
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let e = Client::connect(&format!("127.0.0.1:{port}"), Duration::from_secs(1))
        .err()
        .unwrap();
    assert!(e.to_string().contains("connection refused"), "{e}");
    let e = Client::connect("no-colon", Duration::from_secs(1))
        .err()
        .unwrap();
    assert!(e.to_string().contains("HOST:PORT"), "{e}");

    // Silent: acknowledges nothing.
    let mut c = client(&scripted(|_| Some(Vec::new())));
    let e = c.start_session().unwrap_err();
    assert!(matches!(e, ClientError::Timeout { .. }), "{e}");
    assert!(e.to_string().contains("00001 StartSession()"), "{e}");

    // Dropped in the middle of a transaction.
    let mut c = client(&scripted(|l| {
        if l.contains("PtMeas") {
            None
        } else {
            Some(ok(l))
        }
    }));
    c.start_session().unwrap();
    let e = c
        .pt_meas(&nalgebra::Vector3::zeros(), &nalgebra::Vector3::z())
        .unwrap_err();
    assert!(matches!(e, ClientError::Closed { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("PtMeas(X(0), Y(0), Z(0), IJK(0, 0, 1))"),
        "{e}"
    );

    // An error reply: severity, code and the server's text.
    let mut c = client(&scripted(|l| {
        Some(
            format!(
                "{0} &\r\n{0} ! Error(3, 1006, \"PtMeas\", \"Surface not found\")\r\n{0} %\r\n",
                &l[..5]
            )
            .into_bytes(),
        )
    }));
    let e = c
        .pt_meas(&nalgebra::Vector3::zeros(), &nalgebra::Vector3::z())
        .unwrap_err();
    assert_eq!(e.server_error().map(|s| s.code), Some(1006));
    assert!(e.to_string().contains("Surface not found"), "{e}");

    // Malformed, overlong, another transaction's tag.
    for (reply, kind) in [
        (b"00001 & junk\r\n".to_vec(), "malformed"),
        (
            [
                b"00001 # X(".to_vec(),
                vec![b'1'; 70_000],
                b")\r\n".to_vec(),
            ]
            .concat(),
            "more than 65536",
        ),
        (b"00007 &\r\n".to_vec(), "another transaction's tag 00007"),
    ] {
        let mut c = client(&scripted(move |_| Some(reply.clone())));
        let e = c.start_session().unwrap_err();
        assert!(e.to_string().contains(kind), "{kind}: {e}");
        assert!(!e.connection_usable());
    }

    // A warning (severity 1) does not fail the transaction.
    let mut c = client(&scripted(|l| {
        Some(
            format!(
                "{0} &\r\n{0} ! Error(1, 0504, \"SetProp\", \"Argument out of range\")\r\n{0} %\r\n",
                &l[..5]
            )
            .into_bytes(),
        )
    }));
    c.set_prop("Tool.GoToPar.Speed", 1e6).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    /// The reply parser never panics, on printable lines that look like replies and on
    /// arbitrary bytes.
    #[test]
    fn the_reply_parser_never_panics(
        tag in "[0-9E]{0,6}",
        kind in "[&%#! ?]{0,2}",
        body in "[ -~]{0,120}",
        raw in proptest::collection::vec(any::<u8>(), 0..200),
    ) {
        let line = format!("{tag} {kind} {body}");
        let _ = hexcal::ippdme::protocol::parse_response(&line);
        let _ = hexcal::ippdme::protocol::parse_command(&line);
        let text = String::from_utf8_lossy(&raw);
        let _ = hexcal::ippdme::protocol::parse_response(&text);
    }
}
