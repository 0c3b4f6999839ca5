//! `hexcal measure` with a hostile CMM: a proxy (std only) between it and the simulated CMM
//! (`hexcal simulate --serve-ippdme`) forwards both ways and injects one fault into the
//! replies of chosen `PtMeas` commands: an emergency-stop event, a wild point, a doubled
//! data line, a non-finite value, a flood of data lines, garbage on the line, silence. For
//! each: the exit code and the message, the rows written before kept byte for byte, what
//! the client sent after the fault (the session ended), and `--resume` completing the plan.

use std::io::BufReader;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

use hexcal::cmm::probing::ProbeSetup;

use crate::common::proxy::{Fault, proxy};

use super::measure::{SimulatedCmm, move_to_state, serve};
use crate::common;
use crate::common::fixtures::sspm_path;

/// The points one plate is probed at (the default set-up).
fn per_plate() -> usize {
    let s = ProbeSetup::default();
    s.points_per_plane + 2 * s.points_per_circle
}

/// The `PtMeas` that is pose `k`'s first touch (1-based; the base is probed first).
fn first_touch_of_pose(k: usize) -> usize {
    per_plate() * k + 1
}

struct Bench {
    dir: tempfile::TempDir,
    state: PathBuf,
    plan: PathBuf,
    out: PathBuf,
    features: PathBuf,
}

/// A plan of the first `n` poses of a simulated calibration.
fn bench(n: usize) -> Bench {
    let dir = tempfile::tempdir().unwrap();
    let files = dir.path().join("files");
    let run = common::cli::command()
        .args(["simulate", "--seed", "3"])
        .arg("--robot")
        .arg(sspm_path())
        .arg("--out-dir")
        .arg(&files)
        .output()
        .unwrap();
    assert!(run.status.success());
    let all = std::fs::read_to_string(files.join("measurements.csv")).unwrap();
    let mut rows = all.lines().filter(|l| !l.starts_with('#'));
    let mut plan = String::new();
    for l in rows.by_ref().take(n + 1) {
        plan.push_str(l);
        plan.push('\n');
    }
    let plan_path = dir.path().join("plan.csv");
    std::fs::write(&plan_path, plan).unwrap();
    Bench {
        state: dir.path().join("state"),
        plan: plan_path,
        out: dir.path().join("M.csv"),
        features: dir.path().join("F.csv"),
        dir,
    }
}

impl Bench {
    fn cmm(&self, name: &str) -> SimulatedCmm {
        serve(&self.dir.path().join(name), &self.state, 3)
    }

    fn measure(&self, address: &str, resume: bool) -> Run {
        let mut c = common::cli::command();
        c.arg("measure")
            .arg("--robot")
            .arg(sspm_path())
            .arg("--plan")
            .arg(&self.plan)
            .args(["--cmm", address, "--timeout", "3"])
            .arg("--out")
            .arg(&self.out)
            .arg("--features")
            .arg(&self.features)
            .args(["--move-command", &move_to_state(&self.state)]);
        if resume {
            c.arg("--resume");
        }
        run(c)
    }

    fn rows(&self) -> usize {
        std::fs::read_to_string(&self.out)
            .map(|t| {
                t.lines()
                    .filter(|l| !l.starts_with('#'))
                    .count()
                    .saturating_sub(1)
            })
            .unwrap_or(0)
    }
}

struct Run {
    code: Option<i32>,
    stderr: String,
    /// The largest resident memory seen while it ran (kB).
    peak_kb: u64,
}

/// Runs `c`, watching its resident memory.
fn run(mut c: Command) -> Run {
    let mut child = c
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut BufReader::new(stderr), &mut s);
        s
    });
    let status_path = format!("/proc/{}/status", child.id());
    let mut peak_kb = 0;
    let status = loop {
        if let Ok(s) = std::fs::read_to_string(&status_path)
            && let Some(kb) = s
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        {
            peak_kb = peak_kb.max(kb);
        }
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Run {
        code: status.code(),
        stderr: reader.join().unwrap(),
        peak_kb,
    }
}

fn error_line(r: &Run) -> &str {
    r.stderr
        .lines()
        .rev()
        .find(|l| l.starts_with("error: "))
        .unwrap_or("")
}

/// What a run with a fault left: the run, the files, and what the client sent after it.
struct Outcome {
    run: Run,
    m: String,
    f: String,
    after_fault: Vec<String>,
}

/// Runs the plan of 3 poses through a proxy that injects `fault` into pose 2's touches
/// (`touches`, counted from its first).
fn with_fault(b: &Bench, fault: Fault, touches: &[usize]) -> Outcome {
    let cmm = b.cmm(&format!("{fault:?}"));
    let first = first_touch_of_pose(2);
    let touches: Vec<usize> = touches.iter().map(|k| first + k).collect();
    let p = proxy(&cmm.address, fault, &touches);
    let run = b.measure(&p.address, false);
    // The proxy's log is complete once the client has gone.
    std::thread::sleep(Duration::from_millis(100));
    let sent = p.sent();
    let at = sent
        .iter()
        .filter(|l| l.contains("PtMeas("))
        .nth(first_touch_of_pose(2) - 1)
        .cloned();
    let after_fault = match at {
        Some(at) => {
            let k = sent.iter().position(|l| *l == at).unwrap();
            sent[k + 1..].to_vec()
        }
        None => Vec::new(),
    };
    Outcome {
        m: std::fs::read_to_string(&b.out).unwrap_or_default(),
        f: std::fs::read_to_string(&b.features).unwrap_or_default(),
        run,
        after_fault,
    }
}

/// `--resume` finishes the plan with the rows already written kept byte for byte.
fn resume_completes(b: &Bench, before: &Outcome) {
    let cmm = b.cmm("resume");
    let again = b.measure(&cmm.address, true);
    assert_eq!(again.code, Some(0), "{}", again.stderr);
    let m = std::fs::read_to_string(&b.out).unwrap();
    let f = std::fs::read_to_string(&b.features).unwrap();
    assert!(
        m.starts_with(&before.m),
        "M rewritten:\n{}\nthen\n{m}",
        before.m
    );
    assert!(f.starts_with(&before.f), "F rewritten");
    assert_eq!(b.rows(), 3, "{m}");
}

fn sends_end_session(o: &Outcome) {
    assert!(
        o.after_fault.iter().any(|l| l.ends_with("EndSession()")),
        "no EndSession after the fault: {:?}",
        o.after_fault
    );
}

#[test]
fn a_stop_or_a_broken_reply_ends_the_run_with_nothing_of_the_pose_written() {
    for (fault, says) in [
        (Fault::EmergencyStop, "the server stopped: error 0500"),
        (Fault::ErrorEvent, "the server stopped: error 0006"),
        (Fault::Malformed, "malformed line"),
        (Fault::OtherTag, "another transaction's tag"),
        (Fault::Overlong, "more than 65536 characters"),
        (Fault::Nul, "0x00"),
        (Fault::ByteFf, "0xFF"),
        (Fault::Silent, "no answer from the server within 3 s"),
        (Fault::Trickle, "did not end within 3 s (2 line(s) received"),
    ] {
        let b = bench(3);
        let o = with_fault(&b, fault, &[0]);
        let error = error_line(&o.run);
        eprintln!("{fault:?}: {error}\n  sent after it: {:?}", o.after_fault);
        assert_eq!(o.run.code, Some(1), "{fault:?}: {}", o.run.stderr);
        assert!(error.contains(says), "{fault:?}: {error}");
        assert!(error.contains("pose 2"), "{fault:?}: {error}");
        assert!(
            error.contains("1 of 3 poses measured and kept"),
            "{fault:?}: {error}"
        );
        assert_eq!(b.rows(), 1, "{fault:?}: nothing of pose 2 written");
        assert!(!o.run.stderr.contains("panicked"), "{}", o.run.stderr);
        sends_end_session(&o);
        resume_completes(&b, &o);
    }
}

#[test]
fn a_bad_point_fails_the_touch_and_is_never_written_as_good() {
    // A touch that fails its check ends the probing at once, so the second probing's first
    // touch is the next; a plane's flatness is judged when the plate is done.
    for (fault, says, both) in [
        (
            Fault::WildPoint,
            "from its target (the set-up allows",
            [0, 1],
        ),
        (Fault::DoubledData, "2 data lines for one touch", [0, 1]),
        (Fault::NotFinite, "X(nan) is not a number", [0, 1]),
        (
            Fault::OffPlane,
            "above the set-up's limit of 100.0 µm",
            [0, per_plate()],
        ),
    ] {
        // Once: the pose is probed again and measured on the second probing.
        let b = bench(3);
        let o = with_fault(&b, fault, &[0]);
        assert_eq!(o.run.code, Some(0), "{fault:?}: {}", o.run.stderr);
        let again = o
            .run
            .stderr
            .lines()
            .find(|l| l.starts_with("pose 2: probing again"))
            .unwrap_or_else(|| panic!("{fault:?}: {}", o.run.stderr));
        eprintln!("{fault:?}: {again}");
        assert!(again.contains(says), "{fault:?}: {again}");
        assert!(
            o.run.stderr.contains("on the second probing"),
            "{}",
            o.run.stderr
        );
        assert_eq!(b.rows(), 3);
        // On both probings: left out and reported, the others written.
        let b = bench(3);
        let o = with_fault(&b, fault, &both);
        assert_eq!(o.run.code, Some(1), "{fault:?}: {}", o.run.stderr);
        let error = error_line(&o.run);
        assert!(
            error.contains("1 pose was left out (pose 2:"),
            "{fault:?}: {error}"
        );
        assert!(error.contains(says), "{fault:?}: {error}");
        assert_eq!(b.rows(), 2, "{fault:?}");
        assert!(!o.m.lines().any(|l| l.starts_with("2,")), "{}", o.m);
        resume_completes(&b, &o);
    }
}

#[test]
fn a_flood_of_data_lines_leaves_the_client_small_with_one_message() {
    let b = bench(3);
    let o = with_fault(&b, Fault::Flood(3_000_000), &[0]);
    assert_eq!(o.run.code, Some(1), "{}", o.run.stderr);
    let error = error_line(&o.run);
    assert!(error.contains("the transaction is given up"), "{error}");
    assert_eq!(
        o.run
            .stderr
            .lines()
            .filter(|l| l.starts_with("error: "))
            .count(),
        1,
        "{}",
        o.run.stderr
    );
    eprintln!(
        "flood: {error}\n  peak resident {} kB; sent after it: {:?}",
        o.run.peak_kb, o.after_fault
    );
    assert!(
        o.run.peak_kb > 0 && o.run.peak_kb < 300_000,
        "{} kB",
        o.run.peak_kb
    );
    assert_eq!(b.rows(), 1);
    sends_end_session(&o);
}

#[test]
fn plan_path_and_stroke_are_checked_before_the_first_move() {
    let b = bench(3);
    let text = std::fs::read_to_string(&b.plan).unwrap();
    // Leg 1 of the second pose at 300 mm.
    let bad: String = text
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 2 {
                let mut cells: Vec<String> = l.split(',').map(str::to_string).collect();
                cells[1] = "300".into();
                cells.join(",") + "\n"
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    std::fs::write(&b.plan, bad).unwrap();
    let moved = b.dir.path().join("moved");
    let mut c = common::cli::command();
    c.arg("measure")
        .arg("--robot")
        .arg(sspm_path())
        .arg("--plan")
        .arg(&b.plan)
        .args(["--cmm", "127.0.0.1:1"])
        .arg("--out")
        .arg(&b.out)
        .args(["--move-command", &format!("touch '{}'", moved.display())]);
    let r = run(c);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr
            .contains("the plan cannot be measured as it is, nothing was moved"),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("line 3 (pose"), "{}", r.stderr);
    assert!(r.stderr.contains("leg 1 at 300"), "{}", r.stderr);
    assert!(!moved.exists(), "the move command ran");
    assert!(!b.out.exists());
}

/// A plan of target poses from `hexcal plan`'s default box, each inside the stroke, and a
/// move command given the pose (as LinuxCNC's `G0` takes it): the straight move from home to
/// the first leaves the stroke on the way, so nothing runs and the leg is named; with the legs
/// (which a controller interpolates inside the stroke) the same plan is not refused for it.
#[test]
fn a_straight_move_in_pose_space_that_leaves_the_stroke_is_refused_before_the_first_move() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.csv");
    std::fs::write(
        &plan,
        "pose,x,y,z,alpha,beta,gamma\n1,35.491577609791435,34.10063579976742,78.87121384924627,-0.09598020803727053,-0.33969652888500024,-0.7959850972466086\n",
    )
    .unwrap();
    let moved = dir.path().join("moved");
    let measure = |command: &str| {
        let mut c = common::cli::command();
        c.arg("measure")
            .arg("--robot")
            .arg(sspm_path())
            .arg("--plan")
            .arg(&plan)
            .args(["--cmm", "127.0.0.1:1"])
            .arg("--out")
            .arg(dir.path().join("m.csv"))
            .args(["--move-command", command]);
        run(c)
    };
    let r = measure(&format!("touch '{}' X{{x}} C{{c}}", moved.display()));
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(
        r.stderr.contains("nothing was moved")
            && r.stderr
                .contains("line 2 (pose 1): from home, leg 3 reaches 8")
            && r.stderr.contains("on the straight move in pose space"),
        "{}",
        r.stderr
    );
    assert!(!moved.exists(), "the move command ran");
    // Given the legs, the move is the controller's in leg space: the plan goes on to connect
    // (and fails there, with nothing listening).
    let r = measure(&format!("touch '{}' {{l1}}", moved.display()));
    assert!(!r.stderr.contains("straight move"), "{}", r.stderr);
}

#[test]
fn shell_code_in_a_pose_id_runs_nothing() {
    let ids = ["1;touch X", "$(touch X)", "`touch X`", "1|touch X", "a b>X"];
    let b = bench(ids.len());
    let text = std::fs::read_to_string(&b.plan).unwrap();
    let mut lines = text.lines();
    let mut plan = format!("{}\n", lines.next().unwrap());
    for (id, l) in ids.iter().zip(lines) {
        let rest = &l[l.find(',').unwrap()..];
        plan.push_str(&format!("\"{id}\"{rest}\n"));
    }
    std::fs::write(&b.plan, plan).unwrap();
    let log = b.dir.path().join("ids.log");
    let cmm = b.cmm("ids");
    let mut c = common::cli::command();
    c.current_dir(b.dir.path())
        .arg("measure")
        .arg("--robot")
        .arg(sspm_path())
        .arg("--plan")
        .arg(&b.plan)
        .args(["--cmm", &cmm.address, "--timeout", "5"])
        .arg("--out")
        .arg(&b.out)
        .args([
            "--move-command",
            &format!(
                "printf '%s|%s\\n' {{pose}} \"$HEXCAL_POSE\" >> '{}'; {}",
                log.display(),
                move_to_state(&b.state)
            ),
        ]);
    let r = run(c);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(!b.dir.path().join("X").exists(), "a pose id ran as code");
    let got = std::fs::read_to_string(&log).unwrap();
    let want: String = ids.iter().map(|id| format!("{id}|{id}\n")).collect();
    assert_eq!(got, want);
    assert_eq!(b.rows(), ids.len());
}
