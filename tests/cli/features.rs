//! The command-line contract of docs/FORMATS.md ("CMM features") on bad input to
//! `hexcal features FILE` and `hexcal frames --features FILE... [--labels MAP] --plan PLAN
//! --out M.csv`, run against the real binary.
//!
//! The good inputs come from `hexcal simulate --features --noise-free` (run once, kept in
//! memory): the features CSV, the DMIS file in inch and in mm with site labels, the label map
//! and the plan. Every case copies them into a fresh temporary directory, makes one
//! corruption and runs `hexcal` there with relative paths, so messages name the files as the
//! user typed them. A bad input must give a non-zero exit and exactly one `error:` line on
//! stderr, the last one, after informational lines only, naming the file (and `file:line`
//! where there is a line), the pose and role where one is wrong, and what was expected; no
//! panic; and nothing written: every failing `frames` runs twice, once without an output
//! file (it must not appear, nor any temporary file of the atomic writer) and once over a
//! previous output (its bytes must stay), and a failing `features` prints nothing on stdout.
//!
//! The good path pins what the bad cases are measured against: frames from the inch DMIS
//! with site labels, from the mm DMIS and from the features CSV agree to 1e-9, match the
//! simulated poses, and `hexcal identify` recovers the simulated robot from them.

use std::collections::BTreeMap;
use std::process::Output;
use std::sync::OnceLock;

use serde_json::Value;

use crate::common;
use crate::common::cli::place;
use crate::common::cli::{Sandbox, assert_success, hexcal, text};
use crate::common::fixtures::{binary_bytes, sspm_path};

/// Lines that may precede the one `error:` line on stderr.
const INFORMATIONAL: [&str; 7] = [
    "read ",
    "skipped ",
    "wrote ",
    "loaded robot ",
    "imported ",
    "identification ",
    "warning: ",
];

/// The output of `frames` in every case.
const OUT: &str = "out.csv";

/// The good inputs, simulated once: file name in a sandbox → bytes.
fn inputs() -> &'static BTreeMap<&'static str, Vec<u8>> {
    static INPUTS: OnceLock<BTreeMap<&'static str, Vec<u8>>> = OnceLock::new();
    INPUTS.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temporary directory");
        let robot = sspm_path();
        let robot = robot.to_str().expect("UTF-8 path");
        for (sub, inch) in [("mm", false), ("inch", true)] {
            let mut args = vec![
                "simulate",
                "--robot",
                robot,
                "--out-dir",
                sub,
                "--features",
                "--noise-free",
            ];
            if inch {
                args.push("--inch");
            }
            assert_success(&hexcal(dir.path(), &args));
        }
        let read = |p: &str| {
            let path = dir.path().join(p);
            std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        };
        assert_eq!(read("mm/features.csv"), read("inch/features.csv"));
        assert_eq!(read("mm/plan.csv"), read("inch/plan.csv"));
        assert_ne!(read("mm/features.dmo"), read("inch/features.dmo"));
        assert_ne!(read("mm/features.qif"), read("inch/features.qif"));
        BTreeMap::from([
            ("features.csv", read("mm/features.csv")),
            ("features.dmo", read("inch/features.dmo")),
            ("features_mm.dmo", read("mm/features.dmo")),
            ("features.qif", read("inch/features.qif")),
            ("features_mm.qif", read("mm/features.qif")),
            ("labels.toml", read("inch/labels.toml")),
            ("plan.csv", read("inch/plan.csv")),
            ("measurements.csv", read("inch/measurements.csv")),
        ])
    })
}

fn input(name: &str) -> String {
    String::from_utf8(inputs()[name].clone()).expect("UTF-8 input")
}

impl Sandbox {
    /// A fresh sandbox with the good inputs.
    fn with_inputs() -> Self {
        let s = Self::new();
        for (name, bytes) in inputs() {
            s.write(name, bytes);
        }
        s
    }
}

/// A text file as lines, for minimal edits; `no` is the 1-based line number of an index.
#[derive(Clone)]
struct Lines(Vec<String>);

impl Lines {
    fn of(s: &str) -> Self {
        Self(s.lines().map(str::to_string).collect())
    }

    /// Index of the first line that starts with `prefix`.
    fn find(&self, prefix: &str) -> usize {
        self.0
            .iter()
            .position(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no line starting with {prefix:?}"))
    }

    /// Indices of every line that starts with `prefix`.
    fn find_all(&self, prefix: &str) -> Vec<usize> {
        let found: Vec<usize> = (0..self.0.len())
            .filter(|&i| self.0[i].starts_with(prefix))
            .collect();
        assert!(!found.is_empty(), "no line starting with {prefix:?}");
        found
    }

    fn remove(&mut self, indices: &[usize]) -> &mut Self {
        for &i in indices.iter().rev() {
            self.0.remove(i);
        }
        self
    }

    fn text(&self) -> String {
        let mut s = self.0.join("\n");
        s.push('\n');
        s
    }
}

fn no(index: usize) -> usize {
    index + 1
}

/// Cells of a features CSV row (`pose,feature,x,y,z,i,j,k,d`; no quoting in these files).
fn cells(line: &str) -> Vec<String> {
    line.split(',').map(str::to_string).collect()
}

fn number(cell: &str) -> f64 {
    cell.parse()
        .unwrap_or_else(|e| panic!("not a number {cell:?}: {e}"))
}

/// Checks the failure contract ([`common::cli::assert_one_error`]) with this file's
/// informational lines and returns the `error:` line. Every needle must occur in that line.
fn assert_one_error(out: &Output, needles: &[&str]) -> String {
    common::cli::assert_one_error(out, &INFORMATIONAL, needles)
}

/// `hexcal features FILE` fails with one error holding every needle and prints nothing.
fn features_fails(s: &Sandbox, file: &str, needles: &[&str]) -> String {
    let out = s.run(&["features", file]);
    let error = assert_one_error(&out, needles);
    assert!(
        out.stdout.is_empty(),
        "features printed output although it failed:\n{}",
        text(&out.stdout)
    );
    error
}

/// The `frames` arguments for these features, label map and plan, writing [`OUT`].
fn frames_args<'a>(features: &[&'a str], labels: Option<&'a str>, plan: &'a str) -> Vec<&'a str> {
    let mut args = vec!["frames", "--features"];
    args.extend(features);
    if let Some(l) = labels {
        args.extend(["--labels", l]);
    }
    args.extend(["--plan", plan, "--out", OUT]);
    args
}

/// `frames` fails with one error holding every needle, writes no output file and leaves a
/// previous output byte for byte as it was. Returns the error line.
fn frames_fails(
    s: &Sandbox,
    features: &[&str],
    labels: Option<&str>,
    plan: &str,
    needles: &[&str],
) -> String {
    let args = frames_args(features, labels, plan);
    if s.exists(OUT) {
        std::fs::remove_file(s.path(OUT)).expect("remove the output");
    }
    let error = assert_one_error(&s.run(&args), needles);
    assert!(!s.exists(OUT), "{OUT} was written although {args:?} failed");
    s.assert_no_temporary_files();

    let previous = inputs()["measurements.csv"].clone();
    s.write(OUT, &previous);
    let again = assert_one_error(&s.run(&args), needles);
    assert_eq!(error, again, "the same input gave another error");
    assert!(
        s.read(OUT) == previous,
        "{args:?} failed but changed the previous {OUT}"
    );
    s.assert_no_temporary_files();
    std::fs::remove_file(s.path(OUT)).expect("remove the output");
    error
}

/// `frames` on the features CSV (no label map) and `plan.csv` fails.
fn csv_frames_fail(s: &Sandbox, file: &str, needles: &[&str]) -> String {
    frames_fails(s, &[file], None, "plan.csv", needles)
}

/// `frames` on a DMIS file with the site label map and `plan.csv` fails.
fn dmis_frames_fail(s: &Sandbox, file: &str, needles: &[&str]) -> String {
    frames_fails(s, &[file], Some("labels.toml"), "plan.csv", needles)
}

// ---------------------------------------------------------------------------------------
// Files that are not features at all

#[test]
fn a_binary_file_given_as_features_names_the_file_and_the_line_of_the_nul() {
    let s = Sandbox::with_inputs();
    let bytes = binary_bytes();
    let nul = bytes.iter().position(|&b| b == 0).expect("a NUL byte");
    let line = 1 + bytes[..nul].iter().filter(|&&b| b == b'\n').count();
    s.write("export.dmo", &bytes);
    let here = format!("export.dmo:{line}");
    let needles = [here.as_str(), "binary", "features"];
    features_fails(&s, "export.dmo", &needles);
    dmis_frames_fail(&s, "export.dmo", &needles);
    // Also as the second of two features files.
    frames_fails(
        &s,
        &["features.dmo", "export.dmo"],
        Some("labels.toml"),
        "plan.csv",
        &needles,
    );
}

#[test]
fn a_missing_an_empty_and_a_header_only_features_file() {
    let s = Sandbox::with_inputs();
    let needles = ["missing.csv", "no such file", "features"];
    features_fails(&s, "missing.csv", &needles);
    csv_frames_fail(&s, "missing.csv", &needles);
    s.write("empty.csv", "");
    features_fails(&s, "empty.csv", &["empty.csv", "empty"]);
    csv_frames_fail(&s, "empty.csv", &["empty.csv", "empty"]);
    let header = Lines::of(&input("features.csv")).0[0].clone() + "\n";
    s.write("header.csv", header);
    features_fails(&s, "header.csv", &["header.csv", "no feature rows"]);
    csv_frames_fail(&s, "header.csv", &["header.csv", "no feature rows"]);
}

#[test]
fn a_features_csv_without_a_coordinate_column_names_the_header() {
    let s = Sandbox::with_inputs();
    let cut: String = input("features.csv")
        .lines()
        .map(|l| cells(l)[..4].join(",") + "\n")
        .collect();
    s.write("noz.csv", cut);
    let needles = ["noz.csv:1", "'z'", "header"];
    features_fails(&s, "noz.csv", &needles);
    csv_frames_fail(&s, "noz.csv", &needles);
}

// ---------------------------------------------------------------------------------------
// DMIS syntax

#[test]
fn a_dmis_file_cut_after_a_continuation_mark_names_the_statement_line() {
    let s = Sandbox::with_inputs();
    let lines = Lines::of(&input("features.dmo"));
    let first = lines
        .0
        .iter()
        .position(|l| l.trim_end().ends_with('$') && !l.starts_with("$$"))
        .expect("a continued statement");
    let mut cut = lines.clone();
    cut.0.truncate(first + 1);
    s.write("cut.dmo", cut.text());
    let here = place("cut.dmo", no(first));
    let needles = [here.as_str(), "$", "end of the file"];
    features_fails(&s, "cut.dmo", &needles);
    dmis_frames_fail(&s, "cut.dmo", &needles);

    // The same without the final newline.
    let mut bare = cut.text();
    bare.pop();
    s.write("bare.dmo", bare);
    let here = place("bare.dmo", no(first));
    features_fails(&s, "bare.dmo", &[here.as_str(), "end of the file"]);

    // The continuation line itself continues past the end.
    let mut twice = lines.clone();
    twice.0.truncate(first + 2);
    let last = twice.0.last_mut().unwrap();
    last.push_str(", $");
    s.write("twice.dmo", twice.text());
    let here = place("twice.dmo", no(first));
    features_fails(&s, "twice.dmo", &[here.as_str(), "end of the file"]);
    dmis_frames_fail(&s, "twice.dmo", &[here.as_str(), "end of the file"]);
}

#[test]
fn a_dmis_file_cut_inside_a_continuation_line_names_the_statement_and_the_count() {
    let s = Sandbox::with_inputs();
    let lines = Lines::of(&input("features.dmo"));
    let first = lines
        .0
        .iter()
        .position(|l| l.trim_end().ends_with('$') && !l.starts_with("$$"))
        .expect("a continued statement");
    let mut cut = lines.clone();
    cut.0.truncate(first + 2);
    let last = cut.0.last_mut().unwrap();
    let keep = last.find(',').expect("numbers on the continuation line") + 4;
    last.truncate(keep);
    let mut text = cut.text();
    text.pop(); // the file ends in the middle of a number
    s.write("cut.dmo", text);
    let here = place("cut.dmo", no(first));
    let needles = [here.as_str(), "FEAT/CIRCLE", "expected at least", "numbers"];
    features_fails(&s, "cut.dmo", &needles);
    dmis_frames_fail(&s, "cut.dmo", &needles);
}

#[test]
fn an_unknown_unit_names_the_line_and_the_unit() {
    let s = Sandbox::with_inputs();
    let mut lines = Lines::of(&input("features.dmo"));
    let i = lines.find("UNITS/INCH");
    lines.0[i] = lines.0[i].replace("UNITS/INCH", "UNITS/CM");
    s.write("cm.dmo", lines.text());
    let here = place("cm.dmo", no(i));
    let needles = [here.as_str(), "'CM'", "MM or INCH"];
    features_fails(&s, "cm.dmo", &needles);
    dmis_frames_fail(&s, "cm.dmo", &needles);
}

// ---------------------------------------------------------------------------------------
// Numbers

#[test]
fn nan_and_inf_in_the_features_csv_name_the_line_and_column() {
    let s = Sandbox::with_inputs();
    let lines = Lines::of(&input("features.csv"));
    let i = lines.find("3,platform_plane,");
    for (col, value, expected) in [
        (2, "NaN", "expected a finite number, found 'NaN'"),
        (3, "inf", "expected a finite number, found 'inf'"),
        (4, "-inf", "expected a finite number, found '-inf'"),
        (2, "", "expected a number, found an empty cell"),
    ] {
        let mut bad = lines.clone();
        let mut c = cells(&bad.0[i]);
        c[col] = value.to_string();
        bad.0[i] = c.join(",");
        s.write("bad.csv", bad.text());
        let here = place("bad.csv", no(i));
        let column = format!("'{}'", ["x", "y", "z"][col - 2]);
        let needles = [here.as_str(), column.as_str(), expected];
        features_fails(&s, "bad.csv", &needles);
        csv_frames_fail(&s, "bad.csv", &needles);
    }
}

#[test]
fn nan_in_a_dmis_coordinate_names_the_statement_line() {
    let s = Sandbox::with_inputs();
    let lines = Lines::of(&input("features.dmo"));
    // A one-line statement: the first coordinate of a plane point of pose 2.
    let i = lines.find("FA(PL2_EBENE_P1)");
    let mut bad = lines.clone();
    let (head, tail) = bad.0[i].split_once("CART, ").expect("CART");
    let rest = tail.split_once(',').expect("a second number").1;
    bad.0[i] = format!("{head}CART, NaN,{rest}");
    s.write("nan.dmo", bad.text());
    let here = place("nan.dmo", no(i));
    let needles = [here.as_str(), "FA(PL2_EBENE_P1)", "finite number", "'NaN'"];
    features_fails(&s, "nan.dmo", &needles);
    dmis_frames_fail(&s, "nan.dmo", &needles);

    // The normal of a circle, on the continuation line of its statement.
    let j = lines.find("FA(PL3_MITTE)");
    let mut bad = lines.clone();
    let c = &mut bad.0[j + 1];
    let (first, rest) = c.split_once(',').expect("numbers");
    *c = format!("{first}, nan,{}", rest.split_once(',').expect("more").1);
    s.write("nan2.dmo", bad.text());
    let out = s.run(&["features", "nan2.dmo"]);
    let error = assert_one_error(&out, &["FA(PL3_MITTE)", "finite number", "'nan'"]);
    let statement = place("nan2.dmo", no(j));
    let physical = place("nan2.dmo", no(j + 1));
    assert!(
        error.contains(&format!("{statement}:")) || error.contains(&format!("{physical}:")),
        "neither the statement's line nor the continuation line is named:\n{error}"
    );
    dmis_frames_fail(&s, "nan2.dmo", &["nan2.dmo:", "FA(PL3_MITTE)", "'nan'"]);
}

/// BUG (ignored until fixed): a finite inch value that overflows when converted to mm is
/// accepted; `features` prints `inf` (which its own CSV reader refuses) and `frames` reports
/// the plane of that pose as "collinear or coincident".
#[test]
fn an_inch_value_that_overflows_in_mm_is_refused() {
    let s = Sandbox::with_inputs();
    let mut lines = Lines::of(&input("features.dmo"));
    let i = lines.find("FA(PL2_EBENE_P1)");
    let (head, tail) = lines.0[i].split_once("CART, ").expect("CART");
    let rest = tail.split_once(',').expect("a second number").1;
    lines.0[i] = format!("{head}CART, 1e307,{rest}");
    s.write("big.dmo", lines.text());
    let here = place("big.dmo", no(i));
    features_fails(&s, "big.dmo", &[here.as_str()]);
    dmis_frames_fail(&s, "big.dmo", &[here.as_str()]);
}

// ---------------------------------------------------------------------------------------
// Geometry

#[test]
fn a_platform_plane_with_two_points_names_the_pose_the_role_and_the_lines() {
    let s = Sandbox::with_inputs();
    let mut csv = Lines::of(&input("features.csv"));
    let points = csv.find_all("3,platform_plane,");
    assert!(points.len() > 2);
    csv.remove(&points[2..]);
    s.write("two.csv", csv.text());
    let first = place("two.csv", no(points[0]));
    let second = place("two.csv", no(points[1]));
    csv_frames_fail(
        &s,
        "two.csv",
        &[
            "two.csv",
            "pose 3",
            "platform_plane",
            "at least 3 points",
            "found 2",
            first.as_str(),
            second.as_str(),
        ],
    );

    let mut dmis = Lines::of(&input("features.dmo"));
    let points = dmis.find_all("FA(PL3_EBENE_P");
    assert!(points.len() > 2);
    dmis.remove(&points[2..]);
    s.write("two.dmo", dmis.text());
    let first = place("two.dmo", no(points[0]));
    dmis_frames_fail(
        &s,
        "two.dmo",
        &["pose 3", "platform_plane", "found 2", first.as_str()],
    );
}

#[test]
fn collinear_or_coincident_plane_points_are_refused() {
    let s = Sandbox::with_inputs();
    // Platform plane of pose 3 in the CSV: points 3 and 4 on the line through 1 and 2.
    let mut csv = Lines::of(&input("features.csv"));
    let points = csv.find_all("3,platform_plane,");
    let xyz = |line: &str| -> [f64; 3] {
        let c = cells(line);
        [number(&c[2]), number(&c[3]), number(&c[4])]
    };
    let p1 = xyz(&csv.0[points[0]]);
    let p2 = xyz(&csv.0[points[1]]);
    for (k, t) in [(2, 2.0), (3, -1.0)] {
        let mut c = cells(&csv.0[points[k]]);
        for a in 0..3 {
            c[2 + a] = format!("{}", p1[a] + t * (p2[a] - p1[a]));
        }
        csv.0[points[k]] = c.join(",");
    }
    s.write("line.csv", csv.text());
    let first = place("line.csv", no(points[0]));
    csv_frames_fail(
        &s,
        "line.csv",
        &["pose 3", "platform_plane", "collinear", first.as_str()],
    );

    // Base plane in the DMIS: every point where the first one is.
    let mut dmis = Lines::of(&input("features.dmo"));
    let points = dmis.find_all("FA(GRUND_EBENE_P");
    let geometry = dmis.0[points[0]]
        .split_once(" = ")
        .expect("a statement")
        .1
        .to_string();
    for &i in &points[1..] {
        let label = dmis.0[i]
            .split_once(" = ")
            .expect("a statement")
            .0
            .to_string();
        dmis.0[i] = format!("{label} = {geometry}");
    }
    s.write("point.dmo", dmis.text());
    let first = place("point.dmo", no(points[0]));
    dmis_frames_fail(
        &s,
        "point.dmo",
        &["base_plane", "coincident", first.as_str()],
    );
}

#[test]
fn a_hole_far_off_its_plane_names_the_pose_the_hole_and_the_plane() {
    let s = Sandbox::with_inputs();
    // 5 mm along the plate normal, which the features CSV gives as the circle's i,j,k.
    let mut csv = Lines::of(&input("features.csv"));
    let i = csv.find("4,platform_center,");
    let mut c = cells(&csv.0[i]);
    let n = [number(&c[5]), number(&c[6]), number(&c[7])];
    for a in 0..3 {
        c[2 + a] = format!("{}", number(&c[2 + a]) + 5.0 * n[a]);
    }
    csv.0[i] = c.join(",");
    s.write("off.csv", csv.text());
    let here = place("off.csv", no(i));
    csv_frames_fail(
        &s,
        "off.csv",
        &[
            "pose 4",
            "platform_center",
            "5.000 mm",
            "from its plane",
            here.as_str(),
        ],
    );

    // 50 mm along x in the inch DMIS.
    let mut dmis = Lines::of(&input("features.dmo"));
    let i = dmis.find("FA(PL4_MITTE)");
    let (head, tail) = dmis.0[i].split_once("CART, ").expect("CART");
    let (x, rest) = tail.split_once(',').expect("a second number");
    let x = number(x.trim()) + 50.0 / 25.4;
    dmis.0[i] = format!("{head}CART, {x},{rest}");
    s.write("off.dmo", dmis.text());
    let here = place("off.dmo", no(i));
    dmis_frames_fail(
        &s,
        "off.dmo",
        &["pose 4", "platform_center", "from its plane", here.as_str()],
    );
}

#[test]
fn a_plane_that_is_not_flat_fails_the_checks_unless_flagged_poses_are_kept() {
    let s = Sandbox::with_inputs();
    // One plane point of pose 4, 0.2 mm along the plate normal: 0.05 mm flatness.
    let mut csv = Lines::of(&input("features.csv"));
    let normal = cells(&csv.0[csv.find("4,platform_center,")]);
    let n = [number(&normal[5]), number(&normal[6]), number(&normal[7])];
    let i = csv.find("4,platform_plane,");
    let mut c = cells(&csv.0[i]);
    for a in 0..3 {
        c[2 + a] = format!("{}", number(&c[2 + a]) + 0.2 * n[a]);
    }
    csv.0[i] = c.join(",");
    s.write("bent.csv", csv.text());
    let error = csv_frames_fail(
        &s,
        "bent.csv",
        &["pose 4 fails", "checks", "nothing written"],
    );
    assert!(!error.contains("poses 4,"), "only pose 4 is bent: {error}");
    let out = s.run(&[
        "frames",
        "--features",
        "bent.csv",
        "--plan",
        "plan.csv",
        "--out",
        OUT,
        "--keep-flagged",
    ]);
    assert_success(&out);
    let table = text(&out.stdout);
    assert!(
        table
            .lines()
            .any(|l| l.starts_with("4 ") && l.contains("flatness")),
        "pose 4 is not flagged:\n{table}"
    );
    assert_eq!(measurement_rows(&s, OUT).len(), 13);
}

// ---------------------------------------------------------------------------------------
// Roles, labels and poses

#[test]
fn a_missing_platform_marker_names_pose_3_and_the_role() {
    let s = Sandbox::with_inputs();
    let mut csv = Lines::of(&input("features.csv"));
    let i = csv.find("3,platform_marker,");
    csv.remove(&[i]);
    s.write("nomarker.csv", csv.text());
    csv_frames_fail(
        &s,
        "nomarker.csv",
        &["nomarker.csv", "pose 3", "platform_marker"],
    );

    // The DMIS statement with its continuation line.
    let mut dmis = Lines::of(&input("features.dmo"));
    let i = dmis.find("FA(PL3_MARKE)");
    assert!(dmis.0[i].trim_end().ends_with('$'));
    dmis.remove(&[i, i + 1]);
    s.write("nomarker.dmo", dmis.text());
    dmis_frames_fail(
        &s,
        "nomarker.dmo",
        &[
            "nomarker.dmo",
            "pose 3",
            "platform_marker",
            "PL{pose}_MARKE",
        ],
    );
}

#[test]
fn a_missing_base_marker_names_the_role() {
    let s = Sandbox::with_inputs();
    let mut csv = Lines::of(&input("features.csv"));
    let i = csv.find(",base_marker,");
    csv.remove(&[i]);
    s.write("nobase.csv", csv.text());
    csv_frames_fail(&s, "nobase.csv", &["nobase.csv", "base_marker"]);
}

#[test]
fn a_repeated_hole_is_a_duplicate_label_naming_both_lines() {
    let s = Sandbox::with_inputs();
    let mut csv = Lines::of(&input("features.csv"));
    let i = csv.find("2,platform_center,");
    let row = csv.0[i].clone();
    csv.0.push(row);
    let last = csv.0.len() - 1;
    s.write("dup.csv", csv.text());
    let first = place("dup.csv", no(i));
    let second = place("dup.csv", no(last));
    csv_frames_fail(
        &s,
        "dup.csv",
        &[
            "duplicate",
            "'platform_center'",
            "pose 2",
            first.as_str(),
            second.as_str(),
        ],
    );

    let mut dmis = Lines::of(&input("features.dmo"));
    let i = dmis.find("FA(PL2_MITTE)");
    let statement = [dmis.0[i].clone(), dmis.0[i + 1].clone()];
    let end = dmis.find("ENDFIL");
    dmis.0.splice(end..end, statement);
    s.write("dup.dmo", dmis.text());
    let first = place("dup.dmo", no(i));
    let second = place("dup.dmo", no(end));
    dmis_frames_fail(
        &s,
        "dup.dmo",
        &[
            "duplicate",
            "'PL2_MITTE'",
            "pose 2",
            first.as_str(),
            second.as_str(),
        ],
    );

    // The same file twice repeats the base holes.
    frames_fails(
        &s,
        &["features.csv", "features.csv"],
        None,
        "plan.csv",
        &["duplicate", "base_center", "features.csv:"],
    );
}

#[test]
fn a_plan_pose_without_features_and_features_without_a_plan_row_list_the_ids() {
    let s = Sandbox::with_inputs();
    let plan = Lines::of(&input("plan.csv"));
    let last = plan.0.last().unwrap().clone();
    let (_, legs) = last.split_once(',').expect("pose,legs");
    let mut more = plan.clone();
    more.0.push(format!("99,{legs}"));
    more.0.push(format!("42,{legs}"));
    s.write("more.csv", more.text());
    let needles = ["plan without features", "42, 99"];
    frames_fails(&s, &["features.csv"], None, "more.csv", &needles);
    frames_fails(
        &s,
        &["features.dmo"],
        Some("labels.toml"),
        "more.csv",
        &needles,
    );

    let mut fewer = plan.clone();
    let gone = [plan.find("3,"), plan.find("7,")];
    fewer.remove(&gone);
    s.write("fewer.csv", fewer.text());
    let needles = ["not in the plan", "3, 7"];
    frames_fails(&s, &["features.csv"], None, "fewer.csv", &needles);
    frames_fails(
        &s,
        &["features.dmo"],
        Some("labels.toml"),
        "fewer.csv",
        &needles,
    );
}

#[test]
fn bad_plans_name_the_plan_file_and_line() {
    let s = Sandbox::with_inputs();
    let plan = Lines::of(&input("plan.csv"));
    let features = ["features.csv"];

    frames_fails(&s, &features, None, "missing.csv", &["missing.csv", "plan"]);

    let mut nan = plan.clone();
    let row = nan.find("2,");
    nan.0[row] = format!("{},NaN", nan.0[row].rsplit_once(',').unwrap().0);
    s.write("nan.csv", nan.text());
    let here = place("nan.csv", no(row));
    frames_fails(
        &s,
        &features,
        None,
        "nan.csv",
        &[here.as_str(), "'l6'", "finite number"],
    );

    let mut dup = plan.clone();
    dup.0.push(plan.0[1].clone());
    s.write("dup.csv", dup.text());
    let here = place("dup.csv", no(dup.0.len()) - 1);
    frames_fails(
        &s,
        &features,
        None,
        "dup.csv",
        &[here.as_str(), "duplicate pose id"],
    );

    let narrow: String = plan
        .0
        .iter()
        .map(|l| l.split(',').take(3).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    s.write("narrow.csv", narrow);
    frames_fails(
        &s,
        &features,
        None,
        "narrow.csv",
        &["narrow.csv:1", "'l3'", "l1..l6"],
    );

    // A features file given as the plan.
    frames_fails(
        &s,
        &features,
        None,
        "features.csv",
        &["features.csv:2", "'pose'"],
    );

    s.write("binary.csv", binary_bytes());
    frames_fails(
        &s,
        &features,
        None,
        "binary.csv",
        &["binary.csv:", "binary", "plan"],
    );
}

#[test]
fn a_label_map_with_an_unknown_role_names_the_line_and_the_key() {
    let s = Sandbox::with_inputs();
    let mut map = Lines::of(&input("labels.toml"));
    map.0.push("platform_hole = \"PL{pose}_LOCH\"".into());
    let line = map.0.len() - 1;
    s.write("unknown.toml", map.text());
    let here = place("unknown.toml", no(line));
    frames_fails(
        &s,
        &["features.dmo"],
        Some("unknown.toml"),
        "plan.csv",
        &[
            here.as_str(),
            "'platform_hole'",
            "unknown role",
            "platform_marker",
        ],
    );
}

#[test]
fn a_label_map_whose_patterns_match_nothing_is_refused() {
    let s = Sandbox::with_inputs();
    // No pattern matches any label: the message says so and names the map.
    let none = input("labels.toml")
        .replace("GRUND", "BODEN")
        .replace("\"PL{pose}", "\"Q{pose}");
    s.write("none.toml", &none);
    for file in ["features.dmo", "features.csv"] {
        frames_fails(
            &s,
            &[file],
            Some("none.toml"),
            "plan.csv",
            &["none.toml", "none of the", "matches a label map pattern"],
        );
    }

    // One pattern matches nothing: that role is missing, with the pattern.
    let one = input("labels.toml").replace("PL{pose}_MARKE", "PLATTE{pose}_MARKE");
    s.write("one.toml", &one);
    frames_fails(
        &s,
        &["features.dmo"],
        Some("one.toml"),
        "plan.csv",
        &["pose 1", "platform_marker", "PLATTE{pose}_MARKE"],
    );
}

#[test]
fn label_maps_that_are_not_label_maps() {
    let s = Sandbox::with_inputs();
    let cases: [(&str, &[u8], &[&str]); 4] = [
        (
            "number.toml",
            b"base_plane = 3\n",
            &["number.toml:1", "'base_plane'", "quotes"],
        ),
        (
            "broken.toml",
            b"base_plane = \n",
            &["broken.toml:1", "TOML"],
        ),
        (
            "binary.toml",
            b"base_plane = \"A\0\"\n",
            &["binary.toml:1", "binary"],
        ),
        ("missing.toml", b"", &["missing.toml", "no such file"]),
    ];
    for (name, contents, needles) in cases {
        if name != "missing.toml" {
            s.write(name, contents);
        }
        frames_fails(&s, &["features.dmo"], Some(name), "plan.csv", needles);
    }
}

/// BUG (ignored until fixed): a platform feature whose `pose` cell is empty (or `base`) is
/// dropped without a word; here pose 3 keeps three plane points, so the frame is built and
/// the file written as if the row were not there.
#[test]
fn a_platform_row_without_a_pose_is_refused() {
    let s = Sandbox::with_inputs();
    let mut csv = Lines::of(&input("features.csv"));
    let i = csv.find("3,platform_plane,");
    csv.0[i] = csv.0[i].replacen("3,", ",", 1);
    s.write("nopose.csv", csv.text());
    let here = place("nopose.csv", no(i));
    csv_frames_fail(&s, "nopose.csv", &[here.as_str(), "platform_plane"]);
}

// ---------------------------------------------------------------------------------------
// The output

#[test]
fn a_good_output_survives_every_later_failure_byte_for_byte() {
    let s = Sandbox::with_inputs();
    assert_success(&s.run(&frames_args(
        &["features.dmo"],
        Some("labels.toml"),
        "plan.csv",
    )));
    let good = s.read(OUT);
    assert!(good.starts_with(b"# Frames built by hexcal"));

    let mut csv = Lines::of(&input("features.csv"));
    csv.remove(&[csv.find("3,platform_marker,")]);
    s.write("nomarker.csv", csv.text());
    s.write("binary.dmo", binary_bytes());
    let mut dmis = Lines::of(&input("features.dmo"));
    let u = dmis.find("UNITS/");
    dmis.0[u] = "UNITS/CM, ANGDEC".into();
    s.write("cm.dmo", dmis.text());
    let failures: [(&[&str], Option<&str>, &str); 5] = [
        (&["nomarker.csv"], None, "plan.csv"),
        (&["binary.dmo"], Some("labels.toml"), "plan.csv"),
        (&["cm.dmo"], Some("labels.toml"), "plan.csv"),
        (&["features.dmo"], Some("missing.toml"), "plan.csv"),
        (&["features.csv"], None, "features.csv"),
    ];
    for (features, labels, plan) in failures {
        let args = frames_args(features, labels, plan);
        assert_one_error(&s.run(&args), &[]);
        assert!(s.read(OUT) == good, "{args:?} changed the good {OUT}");
        s.assert_no_temporary_files();
    }
}

#[test]
fn an_output_that_cannot_be_written_is_named() {
    let s = Sandbox::with_inputs();
    let out = s.run(&[
        "frames",
        "--features",
        "features.csv",
        "--plan",
        "plan.csv",
        "--out",
        "nowhere/m.csv",
    ]);
    assert_one_error(&out, &["nowhere/m.csv"]);
    assert!(!s.exists("nowhere"));

    std::fs::create_dir(s.path("adir")).unwrap();
    let out = s.run(&[
        "frames",
        "--features",
        "features.csv",
        "--plan",
        "plan.csv",
        "--out",
        "adir",
    ]);
    assert_one_error(&out, &["adir"]);
    assert!(s.path("adir").is_dir());
    assert_eq!(std::fs::read_dir(s.path("adir")).unwrap().count(), 0);
    s.assert_no_temporary_files();
}

// ---------------------------------------------------------------------------------------
// The good path

/// The rows of a measurement CSV: pose id → every number by column name.
fn measurement_rows(s: &Sandbox, name: &str) -> BTreeMap<String, BTreeMap<String, f64>> {
    let text = String::from_utf8(s.read(name)).expect("UTF-8");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    assert_eq!(header[0], "pose");
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c.len(), header.len(), "{name}: {l}");
            let numbers = header[1..]
                .iter()
                .zip(&c[1..])
                .map(|(h, v)| (h.to_string(), number(v)))
                .collect();
            (c[0].to_string(), numbers)
        })
        .collect()
}

/// Largest difference over the columns `a` and `b` share; both have the same poses and
/// the frame columns.
fn max_difference(
    a: &BTreeMap<String, BTreeMap<String, f64>>,
    b: &BTreeMap<String, BTreeMap<String, f64>>,
) -> f64 {
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "other poses"
    );
    let mut worst: f64 = 0.0;
    for (pose, ra) in a {
        let rb = &b[pose];
        for col in [
            "l1", "l2", "l3", "l4", "l5", "l6", "x", "y", "z", "r11", "r12", "r13", "r21", "r22",
            "r23", "r31", "r32", "r33",
        ] {
            let (va, vb) = (ra[col], rb[col]);
            assert!(va.is_finite() && vb.is_finite(), "pose {pose} {col}");
            worst = worst.max((va - vb).abs());
        }
    }
    worst
}

fn identify_json(s: &Sandbox, measurements: &str, json: &str) -> Value {
    let robot = sspm_path();
    let out = s.run(&[
        "identify",
        "--robot",
        robot.to_str().unwrap(),
        "--measurements",
        measurements,
        "--json",
        json,
    ]);
    assert_success(&out);
    serde_json::from_slice(&s.read(json)).expect("identify JSON")
}

fn parameters(v: &Value) -> Vec<f64> {
    let p = &v["parameters"];
    let mut all: Vec<f64> = p["leg_offsets"]
        .as_array()
        .expect("leg_offsets")
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    for key in ["base_joints", "platform_joints"] {
        for row in p[key].as_array().expect(key) {
            all.extend(row.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()));
        }
    }
    assert_eq!(all.len(), 42);
    all
}

#[test]
fn frames_from_inch_dmis_mm_dmis_and_csv_agree_and_identify() {
    let s = Sandbox::with_inputs();
    let runs: [(&str, &[&str], Option<&str>); 5] = [
        ("from_dmis.csv", &["features.dmo"], Some("labels.toml")),
        (
            "from_dmis_mm.csv",
            &["features_mm.dmo"],
            Some("labels.toml"),
        ),
        ("from_csv.csv", &["features.csv"], None),
        ("from_qif.csv", &["features.qif"], Some("labels.toml")),
        ("from_qif_mm.csv", &["features_mm.qif"], Some("labels.toml")),
    ];
    for (out, features, labels) in runs {
        let mut args = vec!["frames", "--features"];
        args.extend(features);
        if let Some(l) = labels {
            args.extend(["--labels", l]);
        }
        args.extend(["--plan", "plan.csv", "--out", out]);
        let run = s.run(&args);
        assert_success(&run);
        let stderr = text(&run.stderr);
        assert!(
            stderr.contains(&format!("wrote 13 poses to {out}")),
            "{stderr}"
        );
        let table = text(&run.stdout);
        assert_eq!(
            table.lines().filter(|l| l.ends_with("  ok")).count(),
            13,
            "every pose passes the checks:\n{table}"
        );
    }
    let dmis = measurement_rows(&s, "from_dmis.csv");
    let dmis_mm = measurement_rows(&s, "from_dmis_mm.csv");
    let csv = measurement_rows(&s, "from_csv.csv");
    assert_eq!(csv.len(), 13);
    let d = max_difference(&dmis, &csv);
    assert!(d < 1e-9, "inch DMIS and CSV frames differ by {d:e}");
    let d = max_difference(&dmis_mm, &csv);
    assert!(d < 1e-9, "mm DMIS and CSV frames differ by {d:e}");
    // The same run exported as QIF 3 (in inches and in mm) gives the same frames as DMIS.
    let qif = measurement_rows(&s, "from_qif.csv");
    let d = max_difference(&qif, &dmis);
    assert!(d < 1e-9, "inch QIF and inch DMIS frames differ by {d:e}");
    let d = max_difference(&measurement_rows(&s, "from_qif_mm.csv"), &dmis_mm);
    assert!(d < 1e-9, "mm QIF and mm DMIS frames differ by {d:e}");
    // Noise-free: the frames are the simulated poses.
    let truth = measurement_rows(&s, "measurements.csv");
    let d = max_difference(&csv, &truth);
    assert!(d < 1e-6, "frames differ from the simulated poses by {d:e}");

    // `features` prints the DMIS in mm, as a features CSV that reads back the same.
    let printed = s.run(&["features", "features.dmo"]);
    assert_success(&printed);
    let printed = text(&printed.stdout);
    assert!(printed.starts_with("pose,feature,x,y,z,i,j,k,d\n"));
    assert_eq!(printed.lines().count(), 1 + 6 + 13 * 6);
    s.write("printed.csv", &printed);
    let again = s.run(&["features", "printed.csv"]);
    assert_success(&again);
    assert_eq!(text(&again.stdout), printed);

    // Identification on the frames recovers the robot as on the simulated measurements.
    let a = identify_json(&s, "from_dmis.csv", "a.json");
    let b = identify_json(&s, "measurements.csv", "b.json");
    assert_eq!(a["poses"], 13);
    assert_eq!(a["converged"], true);
    let after = a["after"]["max_position_mm"].as_f64().unwrap();
    assert!(after < 1e-6, "residual {after:e} mm after identification");
    let d = parameters(&a)
        .iter()
        .zip(parameters(&b))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-6, "identified parameters differ by {d:e} mm");
}
