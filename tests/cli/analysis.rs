//! The analysis commands of docs/FORMATS.md ("Analysis commands") run against the real binary:
//! `hexcal repeatability --points P.csv [--json OUT.json]`, `hexcal clearance --robot R.toml
//! [--pose ...] [--backlash MM] [--joint-clearance MIN:MAX] [--monte-carlo N] [--json OUT.json]`
//! and `hexcal plan --robot R.toml --poses N [--candidates N] --out T.csv [--legs-out L.csv]
//! [--json P.json]`.
//!
//! Good runs check every key of the contract and the numbers against what the test computes
//! itself: ISO 9283 repeatability from the points (by hand for a small file, by an independent
//! implementation for a simulated run of 475 cycles at 3 poses), the leg clearance band
//! `δ = ΔB + 2ΔU`, the leg angles from the robot file and the bounds that hold between the
//! worst cases, and for a plan the stroke and `hexcal ik` on the planned targets.
//!
//! Bad input must give a non-zero exit and exactly one `error:` line on stderr, the last one,
//! after informational lines only, naming the file (and `file:line` and the column where
//! there is one) or the flag, and what was expected; no panic; nothing on stdout; and nothing
//! written: every failing case runs twice, once without the output files (none may appear,
//! nor any temporary file of the atomic writer) and once over previous outputs (their bytes
//! must stay).

use std::collections::BTreeMap;
use std::process::Output;
use std::sync::OnceLock;

use serde_json::Value;

use crate::common;
use crate::common::cli::{Sandbox, assert_success, hexcal, text};
use crate::common::fixtures::{binary_bytes, sspm_path};

/// Lines that may precede the one `error:` line on stderr.
const INFORMATIONAL: [&str; 5] = ["read ", "loaded robot ", "sweep ", "planned ", "warning: "];

fn robot_arg() -> String {
    sspm_path().to_str().expect("UTF-8 path").to_string()
}

/// The robot file as TOML.
fn robot_toml() -> toml::Table {
    let text = std::fs::read_to_string(sspm_path()).expect("read the robot file");
    text.parse::<toml::Table>().expect("the robot file is TOML")
}

fn toml_f64(v: &toml::Value) -> f64 {
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .unwrap_or_else(|| panic!("not a number in the robot file: {v}"))
}

fn toml_rows(t: &toml::Table, key: &str) -> Vec<[f64; 3]> {
    t[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} is not an array"))
        .iter()
        .map(|row| {
            let r = row.as_array().expect("a row of three numbers");
            assert_eq!(r.len(), 3, "{key}: {row}");
            [toml_f64(&r[0]), toml_f64(&r[1]), toml_f64(&r[2])]
        })
        .collect()
}

/// Checks the failure contract ([`common::cli::assert_one_error`]) with this file's
/// informational lines and returns the `error:` line.
fn assert_one_error(out: &Output, needles: &[&str]) -> String {
    common::cli::assert_one_error(out, &INFORMATIONAL, needles)
}

/// What a previous run left in `name`, distinct per file.
fn previous(name: &str) -> Vec<u8> {
    format!("previous good output of {name}\n1,2,3\n").into_bytes()
}

/// `hexcal ARGS` fails with one error holding every needle, prints nothing on stdout,
/// writes none of `outputs` and leaves previous `outputs` byte for byte as they were.
/// Returns the error line.
fn fails_writing_nothing(s: &Sandbox, args: &[&str], outputs: &[&str], needles: &[&str]) -> String {
    for o in outputs {
        if s.exists(o) {
            std::fs::remove_file(s.path(o)).expect("remove an output");
        }
    }
    let out = s.run(args);
    let error = assert_one_error(&out, needles);
    assert!(
        out.stdout.is_empty(),
        "{args:?} failed but printed:\n{}",
        text(&out.stdout)
    );
    for o in outputs {
        assert!(!s.exists(o), "{o} was written although {args:?} failed");
    }
    s.assert_no_temporary_files();

    for o in outputs {
        s.write(o, previous(o));
    }
    let out = s.run(args);
    let again = assert_one_error(&out, needles);
    assert_eq!(error, again, "the same input gave another error");
    assert!(out.stdout.is_empty(), "{args:?} failed but printed output");
    for o in outputs {
        assert!(
            s.read(o) == previous(o),
            "{args:?} failed but changed the previous {o}"
        );
        std::fs::remove_file(s.path(o)).expect("remove an output");
    }
    s.assert_no_temporary_files();
    error
}

fn json(s: &Sandbox, name: &str) -> Value {
    serde_json::from_str(&s.read_string(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn num(v: &Value, what: &str) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("{what}: expected a number, found {v}"))
}

/// `v[key]`, an array of `n` numbers.
fn nums(v: &Value, key: &str, n: usize) -> Vec<f64> {
    let a = v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key}: expected an array, found {}", v[key]));
    assert_eq!(a.len(), n, "{key}: {a:?}");
    a.iter()
        .enumerate()
        .map(|(i, x)| num(x, &format!("{key}[{i}]")))
        .collect()
}

fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
    assert!(
        (a - b).abs() <= tol * b.abs().max(1.0),
        "{what}: {a} against {b} (tolerance {tol})"
    );
}

/// A CSV written by hexcal (no quoting): the header and the rows as cells.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn parse(s: &str) -> Self {
        let mut lines = s
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
        let split = |l: &str| l.split(',').map(|c| c.trim().to_string()).collect();
        let header = split(lines.next().expect("a header"));
        let rows: Vec<Vec<String>> = lines.map(split).collect();
        for r in &rows {
            assert_eq!(r.len(), header.len(), "row {r:?} against {header:?}");
        }
        Self { header, rows }
    }

    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }

    fn number(&self, row: usize, name: &str) -> f64 {
        let cell = &self.rows[row][self.col(name)];
        cell.parse()
            .unwrap_or_else(|e| panic!("row {row} column {name}: {cell:?}: {e}"))
    }
}

// ---------------------------------------------------------------------------------------
// repeatability

const POINTS: &str = "points.csv";
const REP_JSON: &str = "repeatability.json";

/// `hexcal simulate --repeatability 475` once: the bytes of its repeatability.csv.
fn simulated_points() -> &'static [u8] {
    static POINTS: OnceLock<Vec<u8>> = OnceLock::new();
    POINTS.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temporary directory");
        let robot = robot_arg();
        let args = [
            "simulate",
            "--robot",
            &robot,
            "--out-dir",
            "sim",
            "--repeatability",
            "475",
        ];
        assert_success(&hexcal(dir.path(), &args));
        std::fs::read(dir.path().join("sim/repeatability.csv")).expect("repeatability.csv")
    })
}

/// `hexcal repeatability --points POINTS` with `contents` as the points file fails.
fn repeatability_fails(contents: impl AsRef<[u8]>, needles: &[&str]) -> String {
    let s = Sandbox::new();
    s.write(POINTS, contents);
    fails_writing_nothing(
        &s,
        &["repeatability", "--points", POINTS, "--json", REP_JSON],
        &[REP_JSON],
        needles,
    )
}

/// Sample standard deviation (n − 1).
fn sample_std(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

/// ISO 9283 of one pose's points, written here independently of the binary:
/// (barycentre, RP, 3σ per axis).
fn iso9283(points: &[[f64; 3]]) -> ([f64; 3], f64, [f64; 3]) {
    let n = points.len() as f64;
    let bary: [f64; 3] = std::array::from_fn(|k| points.iter().map(|p| p[k]).sum::<f64>() / n);
    let l: Vec<f64> = points
        .iter()
        .map(|p| (0..3).map(|k| (p[k] - bary[k]).powi(2)).sum::<f64>().sqrt())
        .collect();
    let mean_l = l.iter().sum::<f64>() / n;
    let rp = mean_l + 3.0 * sample_std(&l);
    let axis = std::array::from_fn(|k| {
        let c: Vec<f64> = points.iter().map(|p| p[k]).collect();
        3.0 * sample_std(&c)
    });
    (bary, rp, axis)
}

/// The poses of a repeatability JSON by id, each checked for every key of docs/FORMATS.md.
fn repeatability_poses(doc: &Value) -> BTreeMap<String, Value> {
    let poses = doc["poses"].as_array().expect("poses: an array");
    let mut out = BTreeMap::new();
    for p in poses {
        for key in ["pose", "n", "rp_mm", "x_mm", "y_mm", "z_mm", "barycentre"] {
            assert!(p.get(key).is_some(), "key {key} missing in {p}");
        }
        for key in ["rp_mm", "x_mm", "y_mm", "z_mm"] {
            let v = num(&p[key], key);
            assert!(v.is_finite() && v >= 0.0, "{key} = {v}");
        }
        nums(p, "barycentre", 3);
        let id = p["pose"].as_str().expect("a pose id").to_string();
        assert!(
            out.insert(id.clone(), p.clone()).is_none(),
            "pose {id} twice"
        );
    }
    let worst = num(&doc["worst_rp_mm"], "worst_rp_mm");
    let max = poses
        .iter()
        .map(|p| num(&p["rp_mm"], "rp_mm"))
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(worst, max, "worst_rp_mm is the largest rp_mm");
    out
}

#[test]
fn repeatability_of_a_simulated_run_of_475_cycles_at_3_poses() {
    let s = Sandbox::new();
    s.write(POINTS, simulated_points());
    let out = s.run(&["repeatability", "--points", POINTS, "--json", REP_JSON]);
    assert_success(&out);
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("read 1425 points of 3 poses from points.csv"),
        "{stderr}"
    );
    assert!(stderr.contains("wrote repeatability.json"), "{stderr}");
    let stdout = text(&out.stdout);
    assert!(stdout.contains("RP"), "{stdout}");

    // The test's own ISO 9283 from the points file.
    let csv = Csv::parse(std::str::from_utf8(simulated_points()).expect("UTF-8"));
    let mut by_pose: BTreeMap<String, Vec<[f64; 3]>> = BTreeMap::new();
    for (i, r) in csv.rows.iter().enumerate() {
        by_pose
            .entry(r[csv.col("pose")].clone())
            .or_default()
            .push([csv.number(i, "x"), csv.number(i, "y"), csv.number(i, "z")]);
    }
    assert_eq!(by_pose.len(), 3);

    let doc = json(&s, REP_JSON);
    let poses = repeatability_poses(&doc);
    assert_eq!(
        poses.keys().collect::<Vec<_>>(),
        ["1", "2", "3"],
        "three poses"
    );
    for (id, p) in &poses {
        assert_eq!(p["n"].as_u64(), Some(475), "pose {id}: n");
        let (bary, rp, axis) = iso9283(&by_pose[id]);
        assert_close(
            num(&p["rp_mm"], "rp_mm"),
            rp,
            1e-9,
            &format!("pose {id} rp_mm"),
        );
        for (k, key) in ["x_mm", "y_mm", "z_mm"].iter().enumerate() {
            assert_close(
                num(&p[key], key),
                axis[k],
                1e-9,
                &format!("pose {id} {key}"),
            );
        }
        let b = nums(p, "barycentre", 3);
        for k in 0..3 {
            assert_close(b[k], bary[k], 1e-12, &format!("pose {id} barycentre[{k}]"));
        }
        // A precision robot: micrometres, not millimetres, and not zero.
        let rp = num(&p["rp_mm"], "rp_mm");
        assert!(rp > 1e-4 && rp < 0.1, "pose {id}: RP {rp} mm");
    }
}

#[test]
fn repeatability_by_hand_a_square_and_three_points_on_a_line() {
    // Pose 7: a square of side 2 in z = 0 around (1, 1, 0), cycles interleaved with pose 3.
    // Pose 3: three points on a line parallel to z at x = 10, z = 0, 1, 5.
    // Columns in another order, an extra column and a comment: found by name.
    let s = Sandbox::new();
    s.write(
        POINTS,
        "# two poses by hand\n\
         z,cycle,pose,x,note,y\n\
         0,1,7,0,a,0\n\
         0,1,3,10,b,0\n\
         0,2,7,2,c,0\n\
         1,2,3,10,d,0\n\
         0,3,7,2,e,2\n\
         5,3,3,10,f,0\n\
         0,4,7,0,g,2\n",
    );
    let out = s.run(&["repeatability", "--points", POINTS, "--json", REP_JSON]);
    assert_success(&out);
    assert!(
        text(&out.stderr).contains("read 7 points of 2 poses"),
        "{}",
        text(&out.stderr)
    );
    let doc = json(&s, REP_JSON);
    let poses = repeatability_poses(&doc);
    assert_eq!(poses.len(), 2);

    // The square: barycentre (1, 1, 0); every l_j = √2, so l̄ = √2, S_l = 0, RP = √2.
    // x takes 0, 2, 2, 0: mean 1, squares 4 × 1, sample variance 4/3, 3σ = 3·√(4/3) = 2√3;
    // y the same; z is 0 throughout.
    let sq = &poses["7"];
    assert_eq!(sq["n"].as_u64(), Some(4));
    assert_eq!(nums(sq, "barycentre", 3), [1.0, 1.0, 0.0]);
    assert_close(num(&sq["rp_mm"], "rp_mm"), 2f64.sqrt(), 1e-12, "square RP");
    assert_close(
        num(&sq["x_mm"], "x_mm"),
        2.0 * 3f64.sqrt(),
        1e-12,
        "square x",
    );
    assert_close(
        num(&sq["y_mm"], "y_mm"),
        2.0 * 3f64.sqrt(),
        1e-12,
        "square y",
    );
    assert_eq!(num(&sq["z_mm"], "z_mm"), 0.0);

    // The line: barycentre (10, 0, 2); l_j = 2, 1, 3: l̄ = 2, S_l = √((0+1+1)/2) = 1,
    // RP = 2 + 3·1 = 5. z deviations −2, −1, 3: squares 14, sample variance 7, 3σ = 3√7.
    let line = &poses["3"];
    assert_eq!(line["n"].as_u64(), Some(3));
    assert_eq!(nums(line, "barycentre", 3), [10.0, 0.0, 2.0]);
    assert_close(num(&line["rp_mm"], "rp_mm"), 5.0, 1e-12, "line RP");
    assert_eq!(num(&line["x_mm"], "x_mm"), 0.0);
    assert_eq!(num(&line["y_mm"], "y_mm"), 0.0);
    assert_close(
        num(&line["z_mm"], "z_mm"),
        3.0 * 7f64.sqrt(),
        1e-12,
        "line z",
    );

    assert_close(
        num(&doc["worst_rp_mm"], "worst_rp_mm"),
        5.0,
        1e-12,
        "worst RP",
    );
}

#[test]
fn repeatability_of_a_pose_with_fewer_than_3_cycles_names_the_pose() {
    let error = repeatability_fails(
        "pose,cycle,x,y,z\n1,1,0,0,0\n1,2,1,0,0\n1,3,0,1,0\n2,1,0,0,0\n2,2,1,0,0\n",
        &[POINTS, "pose 2", "at least 3"],
    );
    assert!(!error.contains("pose 1"), "{error}");
}

#[test]
fn repeatability_refuses_nan_inf_and_text_in_a_coordinate_at_file_line_and_column() {
    let good = "1,1,0,0,0\n1,2,1,0,0\n1,3,0,1,0\n";
    for (bad, column, found) in [
        ("1,4,nan,0,0", "column 'x'", "nan"),
        ("1,4,0,inf,0", "column 'y'", "inf"),
        ("1,4,0,-inf,0", "column 'y'", "-inf"),
        ("1,4,0,0,NaN", "column 'z'", "NaN"),
        ("1,4,0,0,abc", "column 'z'", "abc"),
        ("1,4,0,1.2.3,0", "column 'y'", "1.2.3"),
        ("1,4,,0,0", "column 'x'", "empty"),
    ] {
        // The bad row is on line 5: the header, three good rows, then it.
        let contents = format!("pose,cycle,x,y,z\n{good}{bad}\n1,5,0,0,1\n");
        repeatability_fails(&contents, &["points.csv:5", column, found]);
    }
    // Behind a comment line the line number still counts it.
    repeatability_fails(
        "pose,cycle,x,y,z\n1,1,0,0,0\n# a comment\n1,2,nan,0,0\n1,3,0,1,0\n",
        &["points.csv:4", "column 'x'", "nan"],
    );
}

#[test]
fn repeatability_refuses_a_missing_column_at_the_header_line() {
    for missing in ["cycle", "x", "y", "z"] {
        let header: Vec<&str> = ["pose", "cycle", "x", "y", "z"]
            .into_iter()
            .filter(|c| *c != missing)
            .collect();
        let row = vec!["1"; header.len()].join(",");
        let contents = format!(
            "# exported by hand\n{}\n{row}\n{row}\n{row}\n",
            header.join(",")
        );
        let column = format!("column '{missing}'");
        repeatability_fails(&contents, &["points.csv:2", &column, "missing"]);
    }
}

#[test]
fn repeatability_refuses_an_empty_file() {
    repeatability_fails("", &[POINTS, "empty"]);
    repeatability_fails("\n  \n\n", &[POINTS, "empty"]);
}

#[test]
fn repeatability_refuses_a_binary_file_at_the_line_of_the_nul() {
    let bytes = binary_bytes();
    let nul = bytes.iter().position(|&b| b == 0).expect("a NUL byte");
    let line = 1 + bytes[..nul].iter().filter(|&&b| b == b'\n').count();
    let here = format!("{POINTS}:{line}");
    repeatability_fails(&bytes, &[&here, "binary"]);
    // Not UTF-8 but no NUL.
    repeatability_fails(b"cycle,x,y,z\n1,0,0,\xff\xfe\n", &[POINTS, "UTF-8"]);
}

#[test]
fn repeatability_refuses_a_header_without_rows() {
    repeatability_fails("pose,cycle,x,y,z\n", &[POINTS, "no data rows"]);
    repeatability_fails("cycle,x,y,z\n# only a comment\n", &[POINTS, "no data rows"]);
}

#[test]
fn repeatability_refuses_an_empty_pose_cell_when_the_pose_column_exists() {
    repeatability_fails(
        "pose,cycle,x,y,z\n1,1,0,0,0\n1,2,1,0,0\n,3,0,1,0\n1,4,0,0,1\n",
        &["points.csv:4", "column 'pose'", "empty"],
    );
}

#[test]
fn repeatability_refuses_a_row_with_too_few_fields_and_a_missing_file() {
    repeatability_fails(
        "pose,cycle,x,y,z\n1,1,0,0,0\n1,2,1,0\n1,3,0,1,0\n",
        &["points.csv:3", "fields"],
    );
    let s = Sandbox::new();
    fails_writing_nothing(
        &s,
        &[
            "repeatability",
            "--points",
            "nosuch.csv",
            "--json",
            REP_JSON,
        ],
        &[REP_JSON],
        &["nosuch.csv", "no such file"],
    );
}

#[test]
fn repeatability_of_huge_coordinates_is_refused_or_finite() {
    let s = Sandbox::new();
    s.write(POINTS, "cycle,x,y,z\n1,1e200,0,0\n2,-1e200,0,0\n3,0,0,0\n");
    let out = s.run(&["repeatability", "--points", POINTS, "--json", REP_JSON]);
    if out.status.success() {
        let doc = json(&s, REP_JSON);
        let p = &doc["poses"][0];
        for key in ["rp_mm", "x_mm", "y_mm", "z_mm"] {
            let v = num(&p[key], key);
            assert!(v.is_finite(), "{key} = {v}");
        }
        let worst = num(&doc["worst_rp_mm"], "worst_rp_mm");
        assert_eq!(worst, num(&p["rp_mm"], "rp_mm"));
    } else {
        assert_one_error(&out, &[POINTS]);
        assert!(!s.exists(REP_JSON));
    }
}

// ---------------------------------------------------------------------------------------
// clearance

const CLR_JSON: &str = "clearance.json";

/// `hexcal clearance --robot sspm.toml EXTRA --json CLR_JSON` succeeds: the JSON, checked for
/// every key of docs/FORMATS.md and the relations between them.
fn clearance_json(s: &Sandbox, extra: &[&str]) -> Value {
    let robot = robot_arg();
    let mut args = vec!["clearance", "--robot", robot.as_str()];
    args.extend(extra);
    args.extend(["--json", CLR_JSON]);
    let out = s.run(&args);
    assert_success(&out);
    assert!(
        text(&out.stdout).contains("clearance of 'sspm'"),
        "{}",
        text(&out.stdout)
    );
    let doc = json(s, CLR_JSON);
    let delta = nums(&doc, "leg_clearance_mm", 6);
    let axis = nums(&doc, "worst_case_axis_mm", 3);
    let angle = nums(&doc, "worst_case_angle_rad", 3);
    let position = num(&doc["worst_case_position_mm"], "worst_case_position_mm");
    let phi = nums(&doc, "leg_angles_rad", 6);
    let vertical = nums(&doc, "vertical_mm", 6);
    for v in axis.iter().chain(&angle).chain(&delta) {
        assert!(v.is_finite() && *v >= 0.0, "{doc}");
    }
    // The corner of the box that has the signs of row k of J⁻¹ reaches the axis bound k, and
    // no corner exceeds any axis bound: max(axis) ≤ position ≤ |axis|.
    let largest = axis.iter().copied().fold(0.0, f64::max);
    let norm = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
    assert!(
        position >= largest * (1.0 - 1e-12),
        "worst_case_position_mm {position} < the largest axis bound {largest}"
    );
    assert!(
        position <= norm * (1.0 + 1e-12),
        "worst_case_position_mm {position} > |worst_case_axis_mm| {norm}"
    );
    for i in 0..6 {
        assert!(
            phi[i] > 0.0 && phi[i] <= std::f64::consts::FRAC_PI_2,
            "leg {}: φ = {}",
            i + 1,
            phi[i]
        );
        assert_close(
            vertical[i],
            delta[i] * phi[i].sin().abs(),
            1e-12,
            &format!("vertical_mm[{i}] = δ·|sin φ|"),
        );
    }
    doc
}

/// `hexcal clearance --robot ROBOT ARGS --json CLR_JSON` fails writing nothing.
fn clearance_fails(robot: &str, extra: &[&str], needles: &[&str]) -> String {
    let s = Sandbox::new();
    let mut args = vec!["clearance", "--robot", robot];
    args.extend(extra);
    args.extend(["--json", CLR_JSON]);
    fails_writing_nothing(&s, &args, &[CLR_JSON], needles)
}

#[test]
fn clearance_at_home_has_every_key_and_the_paper_band() {
    let s = Sandbox::new();
    let doc = clearance_json(&s, &[]);
    // δ = ΔB + 2ΔU with the defaults 0.003 mm and the upper end 0.00345 mm: 9.9 µm.
    for (i, d) in nums(&doc, "leg_clearance_mm", 6).iter().enumerate() {
        assert_close(
            *d,
            0.003 + 2.0 * 0.00345,
            1e-12,
            &format!("δ of leg {}", i + 1),
        );
    }
    assert!(
        doc.get("monte_carlo").is_none(),
        "no Monte Carlo unless asked"
    );

    // φ_i from the robot file: at home (no rotation) leg i is p + a_i − b_i; φ is its angle
    // against the platform plane z = const.
    let t = robot_toml();
    let home: Vec<f64> = t["home"].as_array().unwrap().iter().map(toml_f64).collect();
    assert_eq!(
        home[3..],
        [0.0, 0.0, 0.0],
        "this check assumes a level home"
    );
    let (b, a) = (
        toml_rows(&t, "base_joints"),
        toml_rows(&t, "platform_joints"),
    );
    let phi = nums(&doc, "leg_angles_rad", 6);
    for i in 0..6 {
        let u: [f64; 3] = std::array::from_fn(|k| home[k] + a[i][k] - b[i][k]);
        let len = u.iter().map(|c| c * c).sum::<f64>().sqrt();
        assert_close(
            phi[i],
            (u[2].abs() / len).asin(),
            1e-9,
            &format!("φ of leg {}", i + 1),
        );
    }

    // The symmetric robot at its symmetric home: a worst case in every direction.
    for v in
        nums(&doc, "worst_case_axis_mm", 3)
            .iter()
            .chain(&nums(&doc, "worst_case_angle_rad", 3))
    {
        assert!(*v > 0.0, "{doc}");
    }
}

#[test]
fn clearance_with_one_joint_clearance_is_exact_and_the_bounds_scale_with_it() {
    let s = Sandbox::new();
    let default = clearance_json(&s, &[]);
    let exact = clearance_json(&s, &["--joint-clearance", "0.003"]);
    for d in nums(&exact, "leg_clearance_mm", 6) {
        assert_close(d, 0.003 + 2.0 * 0.003, 1e-12, "δ with ΔU = 0.003");
    }
    // A range uses its upper end: 0 + 2·0.004.
    let range = clearance_json(&s, &["--backlash", "0", "--joint-clearance", "0.001:0.004"]);
    for d in nums(&range, "leg_clearance_mm", 6) {
        assert_close(d, 0.008, 1e-12, "δ with ΔB = 0, ΔU = 0.001:0.004");
    }
    // Everything is linear in a common δ: 9 µm against 9.9 µm.
    let ratio = 0.009 / 0.0099;
    for key in ["worst_case_axis_mm", "worst_case_angle_rad"] {
        let (e, d) = (nums(&exact, key, 3), nums(&default, key, 3));
        for k in 0..3 {
            assert_close(e[k], d[k] * ratio, 1e-9, &format!("{key}[{k}]"));
        }
    }
    assert_close(
        num(&exact["worst_case_position_mm"], "position"),
        num(&default["worst_case_position_mm"], "position") * ratio,
        1e-9,
        "worst_case_position_mm",
    );
    // The geometry does not depend on the clearance.
    assert_eq!(exact["leg_angles_rad"], default["leg_angles_rad"]);
}

#[test]
fn clearance_at_another_pose_inside_the_stroke() {
    let s = Sandbox::new();
    let home = clearance_json(&s, &[]);
    let moved = clearance_json(&s, &["--pose", "-5,3,105,0.05,-0.04,0.1"]);
    assert_ne!(home["worst_case_axis_mm"], moved["worst_case_axis_mm"]);
    assert_ne!(home["leg_angles_rad"], moved["leg_angles_rad"]);
}

#[test]
fn clearance_with_monte_carlo_stays_inside_the_worst_case() {
    let s = Sandbox::new();
    let plain = clearance_json(&s, &[]);
    let doc = clearance_json(&s, &["--monte-carlo", "20000"]);
    let mc = doc
        .get("monte_carlo")
        .unwrap_or_else(|| panic!("no monte_carlo in {doc}"));
    assert_eq!(mc["samples"].as_u64(), Some(20000));
    let bound = nums(&doc, "worst_case_axis_mm", 3);
    let max = nums(mc, "max_axis_mm", 3);
    for k in 0..3 {
        assert!(
            max[k] <= bound[k] * (1.0 + 1e-12),
            "axis {k}: Monte Carlo {} > the worst case {}",
            max[k],
            bound[k]
        );
        // 20000 draws get well into the box.
        assert!(
            max[k] > 0.5 * bound[k],
            "axis {k}: {} of {}",
            max[k],
            bound[k]
        );
    }
    let position = num(&mc["max_position_mm"], "max_position_mm");
    assert!(position <= num(&doc["worst_case_position_mm"], "position") * (1.0 + 1e-12));
    // The draw only adds a key.
    for key in [
        "leg_clearance_mm",
        "worst_case_axis_mm",
        "worst_case_angle_rad",
        "worst_case_position_mm",
        "leg_angles_rad",
        "vertical_mm",
    ] {
        assert_eq!(doc[key], plain[key], "{key}");
    }
    assert!(
        text(
            &s.run(&[
                "clearance",
                "--robot",
                &robot_arg(),
                "--monte-carlo",
                "2000"
            ])
            .stdout
        )
        .contains("Monte Carlo, 2000 samples")
    );
}

#[test]
fn clearance_refuses_negative_or_garbled_sizes() {
    let robot = robot_arg();
    clearance_fails(
        &robot,
        &["--backlash=-0.001"],
        &["--backlash", "-0.001", "non-negative"],
    );
    clearance_fails(
        &robot,
        &["--backlash", "nan"],
        &["--backlash", "non-negative"],
    );
    clearance_fails(&robot, &["--backlash", "inf"], &["--backlash"]);
    clearance_fails(
        &robot,
        &["--joint-clearance=-0.003"],
        &["--joint-clearance", "-0.003", "non-negative"],
    );
    clearance_fails(
        &robot,
        &["--joint-clearance=0.001:-0.003"],
        &["--joint-clearance", "0.001:-0.003"],
    );
    for garbled in ["abc", "0.003:", ":", "0.001:0.002:0.003", "3µm"] {
        clearance_fails(
            &robot,
            &["--joint-clearance", garbled],
            &["--joint-clearance", garbled, "MIN:MAX"],
        );
    }
    clearance_fails(
        &robot,
        &["--joint-clearance", "0.004:0.003"],
        &["--joint-clearance", "0.004:0.003", "MIN", "MAX"],
    );
}

#[test]
fn clearance_refuses_a_negative_size_written_after_a_space_clearly() {
    let robot = robot_arg();
    clearance_fails(&robot, &["--backlash", "-0.001"], &["--backlash", "-0.001"]);
    clearance_fails(
        &robot,
        &["--joint-clearance", "-0.003"],
        &["--joint-clearance", "-0.003"],
    );
}

#[test]
fn clearance_refuses_a_bad_pose() {
    let robot = robot_arg();
    clearance_fails(&robot, &["--pose", "0,0,100,0,0"], &["--pose", "six", "5"]);
    clearance_fails(
        &robot,
        &["--pose", "0,0,100,0,0,0,0"],
        &["--pose", "six", "7"],
    );
    clearance_fails(
        &robot,
        &["--pose", "0,0,nan,0,0,0"],
        &["--pose", "nan", "finite"],
    );
    clearance_fails(
        &robot,
        &["--pose", "0,0,100,0,0,inf"],
        &["--pose", "inf", "finite"],
    );
    clearance_fails(&robot, &["--pose", "0,0,z,0,0,0"], &["--pose", "'z'"]);
    clearance_fails(&robot, &["--pose", "0,0,1000,0,0,0"], &["--pose", "stroke"]);
    clearance_fails(&robot, &["--pose", "0,0,10,0,0,0"], &["--pose", "stroke"]);
}

#[test]
fn clearance_refuses_a_missing_robot_file() {
    clearance_fails("nosuch.toml", &[], &["nosuch.toml", "no such file"]);
}

#[test]
fn clearance_refuses_an_impossible_monte_carlo_count() {
    clearance_fails(
        &robot_arg(),
        &["--monte-carlo", "18446744073709551615"],
        &["--monte-carlo"],
    );
}

/// The robot file with every `leg_offsets` entry set to `offset` (mm).
fn robot_with_offsets(s: &Sandbox, name: &str, offset: f64) -> String {
    let text = std::fs::read_to_string(sspm_path()).expect("robot file");
    let line = format!(
        "leg_offsets = [{offset:?}, {offset:?}, {offset:?}, {offset:?}, {offset:?}, {offset:?}]"
    );
    let edited: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with("leg_offsets") {
                line.clone()
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(
        edited.contains(&line),
        "no leg_offsets line in the robot file"
    );
    s.write(name, edited.join("\n") + "\n");
    name.to_string()
}

#[test]
fn clearance_checks_the_joint_to_joint_legs_against_the_stroke() {
    let s = Sandbox::new();
    let robot = robot_with_offsets(&s, "offsets.toml", 25.0);
    s.write("home.csv", "pose,x,y,z,alpha,beta,gamma\n1,0,0,100,0,0,0\n");
    let ik = s.run(&[
        "ik",
        "--robot",
        &robot,
        "--targets",
        "home.csv",
        "--out",
        "legs.csv",
    ]);
    assert_success(&ik);
    assert!(
        !text(&ik.stderr).contains("outside the stroke"),
        "ik: home is inside the stroke"
    );
    assert_success(&s.run(&["clearance", "--robot", &robot]));
}

// ---------------------------------------------------------------------------------------
// plan

const TARGETS: &str = "targets.csv";
const LEGS: &str = "legs.csv";
const PLAN_JSON: &str = "plan.json";

fn plan_args<'a>(robot: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["plan", "--robot", robot];
    args.extend(extra);
    args.extend(["--out", TARGETS, "--legs-out", LEGS, "--json", PLAN_JSON]);
    args
}

#[test]
fn plan_13_poses_inside_the_stroke_that_ik_agrees_with() {
    let s = Sandbox::new();
    let robot = robot_arg();
    let out = s.run(&plan_args(
        &robot,
        &["--poses", "13", "--candidates", "2000"],
    ));
    assert_success(&out);
    let stderr = text(&out.stderr);
    for w in [
        "wrote 13 targets to targets.csv",
        "wrote legs.csv",
        "wrote plan.json",
    ] {
        assert!(stderr.contains(w), "{w:?} missing:\n{stderr}");
    }

    let targets = Csv::parse(&s.read_string(TARGETS));
    assert_eq!(
        targets.header,
        ["pose", "x", "y", "z", "alpha", "beta", "gamma"]
    );
    assert_eq!(targets.rows.len(), 13);
    let legs = Csv::parse(&s.read_string(LEGS));
    assert_eq!(legs.header, ["pose", "l1", "l2", "l3", "l4", "l5", "l6"]);
    assert_eq!(legs.rows.len(), 13);
    let ids = |c: &Csv| c.rows.iter().map(|r| r[0].clone()).collect::<Vec<_>>();
    assert_eq!(ids(&targets), ids(&legs), "the same pose ids in both files");
    let mut unique = ids(&targets);
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), 13, "pose ids are unique");

    let t = robot_toml();
    let (min, max) = (toml_f64(&t["leg_min"]), toml_f64(&t["leg_max"]));
    let cols = ["l1", "l2", "l3", "l4", "l5", "l6"];
    for r in 0..13 {
        for c in cols {
            let l = legs.number(r, c);
            assert!(
                (min..=max).contains(&l),
                "pose {}: {c} = {l} outside the stroke {min}–{max}",
                legs.rows[r][0]
            );
        }
        for c in ["x", "y", "z", "alpha", "beta", "gamma"] {
            assert!(targets.number(r, c).is_finite());
        }
    }

    // hexcal ik on the targets gives the legs the plan wrote.
    let ik = s.run(&[
        "ik",
        "--robot",
        &robot,
        "--targets",
        TARGETS,
        "--out",
        "ik.csv",
    ]);
    assert_success(&ik);
    assert!(
        !text(&ik.stderr).contains("outside the stroke"),
        "{}",
        text(&ik.stderr)
    );
    let again = Csv::parse(&s.read_string("ik.csv"));
    assert_eq!(again.header, legs.header);
    assert_eq!(ids(&again), ids(&legs));
    for r in 0..13 {
        for c in cols {
            assert_close(
                again.number(r, c),
                legs.number(r, c),
                1e-12,
                &format!("row {r} {c}"),
            );
        }
    }

    let doc = json(&s, PLAN_JSON);
    let planned = num(&doc["planned"]["log_det"], "planned.log_det");
    let random = num(&doc["random"]["log_det"], "random.log_det");
    assert!(planned.is_finite() && random.is_finite(), "{doc}");
    assert!(
        planned > random,
        "planned log det {planned} not above random {random}"
    );
    assert_eq!(doc["poses"].as_u64(), Some(13));
}

#[test]
fn plan_refuses_fewer_than_7_poses() {
    let s = Sandbox::new();
    let robot = robot_arg();
    fails_writing_nothing(
        &s,
        &plan_args(&robot, &["--poses", "6"]),
        &[TARGETS, LEGS, PLAN_JSON],
        &["6 poses", "at least 7"],
    );
    fails_writing_nothing(
        &s,
        &plan_args(&robot, &["--poses", "0"]),
        &[TARGETS, LEGS, PLAN_JSON],
        &["at least 7"],
    );
}

#[test]
fn plan_refuses_more_poses_than_candidates_naming_both_numbers() {
    let s = Sandbox::new();
    let robot = robot_arg();
    fails_writing_nothing(
        &s,
        &plan_args(&robot, &["--poses", "40", "--candidates", "30"]),
        &[TARGETS, LEGS, PLAN_JSON],
        &["40 poses", "30"],
    );
}

#[test]
fn plan_refuses_a_missing_robot_file() {
    let s = Sandbox::new();
    fails_writing_nothing(
        &s,
        &plan_args("nosuch.toml", &[]),
        &[TARGETS, LEGS, PLAN_JSON],
        &["nosuch.toml", "no such file"],
    );
}

#[test]
fn plan_refuses_impossible_counts_without_a_panic() {
    let s = Sandbox::new();
    let robot = robot_arg();
    fails_writing_nothing(
        &s,
        &plan_args(&robot, &["--poses", "3074457345618258603"]),
        &[TARGETS, LEGS, PLAN_JSON],
        &["3074457345618258603"],
    );
    fails_writing_nothing(
        &s,
        &plan_args(&robot, &["--candidates", "18446744073709551615"]),
        &[TARGETS, LEGS, PLAN_JSON],
        &["18446744073709551615"],
    );
}

#[test]
fn plan_on_a_robot_with_leg_offsets_stays_inside_the_joint_to_joint_stroke() {
    let s = Sandbox::new();
    let robot = robot_with_offsets(&s, "offsets.toml", 2.0);
    assert_success(&s.run(&plan_args(
        &robot,
        &["--poses", "13", "--candidates", "2000"],
    )));
    let ik = s.run(&[
        "ik",
        "--robot",
        &robot,
        "--targets",
        TARGETS,
        "--out",
        "ik.csv",
    ]);
    assert_success(&ik);
    assert!(
        !text(&ik.stderr).contains("outside the stroke"),
        "{}",
        text(&ik.stderr)
    );
}
