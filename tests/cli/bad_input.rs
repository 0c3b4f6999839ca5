//! The command-line contract of docs/FORMATS.md on bad input, run against the real binary.
//!
//! Every case starts from the good demo files (`assets/robots/sspm.toml`,
//! `assets/datasets/sspm-demo/measurements.csv`), copies them into a fresh temporary
//! directory, makes one minimal corruption and runs `hexcal` there with relative paths, so
//! messages name the files as the user typed them. A bad input must give a non-zero exit,
//! exactly one `error:` line on stderr (after informational lines such as `loaded robot …`)
//! naming the file, the line, the column or key and what was expected, no panic, and no
//! output file (or a pre-existing good output left byte-for-byte unchanged).
//!
//! A few positive tests (identify, ik/fk round trip, compensate, simulate, `--help`) pin
//! the good path the bad cases are measured against.

use std::path::Path;
use std::process::Output;

use serde_json::Value;

use crate::common;
use crate::common::cli::at;
use crate::common::cli::{Sandbox, assert_success, text};

const ROBOT: &str = "assets/robots/sspm.toml";
const MEASUREMENTS: &str = "assets/datasets/sspm-demo/measurements.csv";
const VALIDATION: &str = "assets/datasets/sspm-demo/validation.csv";
const TRUTH: &str = "assets/datasets/sspm-demo/truth.toml";

/// Lines that may precede the one `error:` line on stderr.
const INFORMATIONAL: [&str; 5] = [
    "loaded robot ",
    "imported ",
    "warning: ",
    "identification started",
    "identification finished",
];

fn asset(rel: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

impl Sandbox {
    /// Sandbox with the good robot file as `robot.toml`.
    fn with_robot() -> Self {
        let s = Self::new();
        s.write("robot.toml", asset(ROBOT));
        s
    }

    /// `hexcal identify` on `robot.toml` and `m.csv`, asking for both outputs.
    fn identify(&self) -> Output {
        self.run(&[
            "identify",
            "--robot",
            "robot.toml",
            "--measurements",
            "m.csv",
            "--json",
            "out.json",
            "--out-robot",
            "cal.toml",
        ])
    }

    /// Neither `names` nor any temporary file of the atomic writer exists.
    fn assert_not_written(&self, names: &[&str]) {
        for n in names {
            assert!(!self.exists(n), "{n} was written although the run failed");
        }
        self.assert_no_temporary_files();
    }
}

/// Checks the failure contract ([`common::cli::assert_one_error`]) with this file's
/// informational lines and returns the `error:` line. Every needle must occur in that line.
fn assert_one_error(out: &Output, needles: &[&str]) -> String {
    common::cli::assert_one_error(out, &INFORMATIONAL, needles)
}

/// A CSV file as lines, with the header found after the `#` comment lines.
#[derive(Clone)]
struct Csv {
    lines: Vec<String>,
    header: usize,
}

impl Csv {
    fn parse(s: &str) -> Self {
        let lines: Vec<String> = s.lines().map(str::to_string).collect();
        let header = lines
            .iter()
            .position(|l| !l.starts_with('#'))
            .expect("a header line");
        Self { lines, header }
    }

    fn demo() -> Self {
        Self::parse(&asset(MEASUREMENTS))
    }

    fn columns(&self) -> Vec<String> {
        self.lines[self.header]
            .split(',')
            .map(str::to_string)
            .collect()
    }

    fn col(&self, name: &str) -> usize {
        self.columns()
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    /// 1-based line in the file of the header.
    fn header_line(&self) -> usize {
        self.header + 1
    }

    /// 1-based line in the file of data row `row` (1-based).
    fn line_of(&self, row: usize) -> usize {
        self.header + 1 + row
    }

    fn rows(&self) -> usize {
        self.lines.len() - self.header - 1
    }

    fn get(&self, row: usize, col: &str) -> String {
        let c = self.col(col);
        self.lines[self.header + row]
            .split(',')
            .nth(c)
            .unwrap()
            .into()
    }

    fn set(&mut self, row: usize, col: &str, value: &str) -> &mut Self {
        let c = self.col(col);
        let line = &mut self.lines[self.header + row];
        let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
        cells[c] = value.to_string();
        *line = cells.join(",");
        self
    }

    /// Removes column `name` from the header and every row.
    fn drop_column(&mut self, name: &str) -> &mut Self {
        let c = self.col(name);
        for line in &mut self.lines[self.header..] {
            let cells: Vec<&str> = line.split(',').collect();
            let kept: Vec<&str> = cells
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != c)
                .map(|(_, s)| *s)
                .collect();
            *line = kept.join(",");
        }
        self
    }

    fn keep_rows(&mut self, n: usize) -> &mut Self {
        self.lines.truncate(self.header + 1 + n);
        self
    }

    fn row_line(&self, row: usize) -> &str {
        &self.lines[self.header + row]
    }

    fn text(&self) -> String {
        let mut s = self.lines.join("\n");
        s.push('\n');
        s
    }
}

/// Renames header columns `(from, to)`, the cells kept.
fn rename_columns(m: &mut Csv, names: &[(&str, &str)]) {
    let header: Vec<String> = m
        .columns()
        .into_iter()
        .map(|c| match names.iter().find(|(from, _)| *from == c) {
            Some((_, to)) => to.to_string(),
            None => c,
        })
        .collect();
    m.lines[m.header] = header.join(",");
}

/// Runs identify on the demo robot and `m.csv` and checks the failure contract.
fn identify_fails(m: impl AsRef<[u8]>, needles: &[&str]) -> String {
    let s = Sandbox::with_robot();
    s.write("m.csv", m);
    let out = s.identify();
    let e = assert_one_error(&out, needles);
    s.assert_not_written(&["out.json", "cal.toml"]);
    e
}

// ---------------------------------------------------------------------------------------
// Measurement CSV
// ---------------------------------------------------------------------------------------

/// A corruption of the demo's measurement CSV and what the one `error:` line must contain.
type CsvCase = (&'static str, fn(&mut Csv) -> Vec<String>);

/// Every corruption of a good measurement CSV that `identify` must refuse, naming the file,
/// the line, the column and what was expected.
const MEASUREMENT_CASES: &[CsvCase] = &[
    (
        "a rotation column missing (named at the header, after the comments)",
        |m| {
            m.drop_column("r22");
            needles(&[
                &at("m.csv", m.header_line()),
                "column 'r22'",
                "missing",
                "expected",
            ])
        },
    ),
    // Read as point measurements before quaternions were read, the orientation dropped.
    ("three of the four quaternion columns", |m| {
        for c in ["r21", "r22", "r23", "r31", "r32", "r33"] {
            m.drop_column(c);
        }
        rename_columns(m, &[("r11", "qw"), ("r12", "qx"), ("r13", "qy")]);
        needles(&[
            &at("m.csv", m.header_line()),
            "columns 'qw', 'qx', 'qy'",
            "partly there",
            "missing column 'qz'",
            "expected all of r11..r33",
        ])
    }),
    ("orientation columns of a kind not read", |m| {
        for c in ["r21", "r22", "r23", "r31", "r32", "r33"] {
            m.drop_column(c);
        }
        rename_columns(m, &[("r11", "roll"), ("r12", "pitch"), ("r13", "yaw")]);
        needles(&[
            &at("m.csv", m.header_line()),
            "columns 'roll', 'pitch', 'yaw'",
            "does not read",
            "expected",
        ])
    }),
    ("a leg column missing, without a commanded pose", |m| {
        for c in [
            "cmd_x",
            "cmd_y",
            "cmd_z",
            "cmd_alpha",
            "cmd_beta",
            "cmd_gamma",
        ] {
            m.drop_column(c);
        }
        m.drop_column("l3");
        needles(&[
            &at("m.csv", m.header_line()),
            "column 'l3'",
            "missing",
            "expected",
        ])
    }),
    // Five recorded leg columns with cmd_* present: the file is damaged, and must be refused
    // rather than answered from the commanded pose through the nominal model.
    ("a leg column missing, with a commanded pose", |m| {
        m.drop_column("l3");
        needles(&["m.csv:", "column 'l3'", "missing", "expected"])
    }),
    ("a duplicate pose id (both lines named)", |m| {
        m.set(2, "pose", "1");
        let first = format!("line {}", m.line_of(1));
        needles(&[
            &at("m.csv", m.line_of(2)),
            "column 'pose'",
            "duplicate pose id",
            "unique",
            &first,
        ])
    }),
    // Integers compare as integers: 007 is pose 7.
    ("a duplicate pose id with leading zeros", |m| {
        assert_eq!(m.get(7, "pose"), "7");
        m.set(8, "pose", "007");
        let first = format!("line {}", m.line_of(7));
        needles(&[
            &at("m.csv", m.line_of(8)),
            "column 'pose'",
            "duplicate pose id '007'",
            &first,
        ])
    }),
    ("fewer than seven poses", |m| {
        m.keep_rows(6);
        needles(&["m.csv", "at least 7 poses", "found 6"])
    }),
    ("a rotation that is not orthonormal", |m| {
        let r11: f64 = m.get(6, "r11").parse().unwrap();
        m.set(6, "r11", &format!("{}", r11 + 1e-3));
        needles(&[
            &at("m.csv", m.line_of(6)),
            "columns 'r11'..'r33'",
            "not a rotation",
        ])
    }),
    ("the header only", |m| {
        m.keep_rows(0);
        needles(&["m.csv", "no data rows", "expected"])
    }),
    ("a row with a field too few", |m| {
        let fields = m.columns().len();
        let line = &mut m.lines[m.header + 3];
        let cut = line.rfind(',').unwrap();
        line.truncate(cut);
        needles(&[
            &at("m.csv", m.line_of(3)),
            &format!("expected {fields} fields"),
            &format!("found {}", fields - 1),
        ])
    }),
];

/// One cell of the demo's measurement CSV replaced: (row, column, text) and what the error
/// must say besides the file, the row's line and the column.
const BAD_CELLS: &[(usize, &str, &str, &str, &str)] = &[
    (3, "x", "NaN", "expected a finite number", "NaN"),
    (2, "l4", "inf", "expected a finite number", "inf"),
    (5, "z", "abc", "expected a number", "'abc'"),
    (4, "r23", "", "expected a number", "empty cell"),
];

/// Files that are no measurement CSV at all, and what the error must contain.
const NOT_A_CSV: &[(&str, &[u8], &[&str])] = &[
    (
        "an empty file",
        b"",
        &["m.csv", "empty", "expected a measurement CSV"],
    ),
    (
        "white space only",
        b" \n\t\n  \r\n",
        &["m.csv", "empty", "expected a measurement CSV"],
    ),
    (
        "a binary file",
        b"pose,l1\x00\x01\x02\xff\xfe\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0",
        &["m.csv:1:", "binary", "expected a measurement CSV"],
    ),
];

fn needles(items: &[&str]) -> Vec<String> {
    items.iter().map(|s| s.to_string()).collect()
}

/// Runs every case, each in its own sandbox, and fails once naming every case that failed
/// (a case's own assertion message follows its name).
fn run_cases<T>(cases: &[T], name: impl Fn(&T) -> &str, run: impl Fn(&T)) {
    let failed: Vec<String> = cases
        .iter()
        .filter_map(|case| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(case)))
                .err()
                .map(|e| {
                    let why = e
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    format!("{}: {why}", name(case))
                })
        })
        .collect();
    assert!(
        failed.is_empty(),
        "{} case(s) failed:\n{}",
        failed.len(),
        failed.join("\n\n")
    );
}

#[test]
fn bad_measurement_csvs_are_refused_naming_file_line_and_column() {
    run_cases(
        MEASUREMENT_CASES,
        |c| c.0,
        |(_, corrupt)| {
            let mut m = Csv::demo();
            let want = corrupt(&mut m);
            let want: Vec<&str> = want.iter().map(String::as_str).collect();
            identify_fails(m.text(), &want);
        },
    );
    run_cases(
        BAD_CELLS,
        |c| c.1,
        |&(row, column, value, expected, shown)| {
            let mut m = Csv::demo();
            m.set(row, column, value);
            let here = at("m.csv", m.line_of(row));
            let column = format!("column '{column}'");
            identify_fails(m.text(), &[&here, &column, expected, shown]);
        },
    );
    run_cases(
        NOT_A_CSV,
        |c| c.0,
        |(_, bytes, want)| {
            identify_fails(bytes, want);
        },
    );
}

#[test]
fn measurements_missing_file() {
    let s = Sandbox::with_robot();
    let out = s.identify();
    assert_one_error(&out, &["m.csv", "no such file", "measurement CSV"]);
    s.assert_not_written(&["out.json", "cal.toml"]);
}

#[test]
fn measurements_row_with_wrong_number_of_fields() {
    let mut m = Csv::demo();
    let fields = m.columns().len();
    let line = &mut m.lines[m.header + 3];
    let cut = line.rfind(',').unwrap();
    line.truncate(cut);
    identify_fails(
        m.text(),
        &[
            &at("m.csv", m.line_of(3)),
            &format!("expected {fields} fields"),
            &format!("found {}", fields - 1),
        ],
    );
}

#[test]
fn identify_keeps_an_existing_json_when_the_measurements_are_bad() {
    let s = Sandbox::with_robot();
    s.write("m.csv", asset(MEASUREMENTS));
    assert_success(&s.identify());
    let json = s.read("out.json");
    let cal = s.read("cal.toml");

    let mut m = Csv::demo();
    m.set(3, "x", "NaN");
    s.write("m.csv", m.text());
    assert_one_error(&s.identify(), &[&at("m.csv", m.line_of(3)), "column 'x'"]);
    assert_eq!(s.read("out.json"), json, "out.json was changed");
    assert_eq!(s.read("cal.toml"), cal, "cal.toml was changed");
    s.assert_not_written(&[]);

    // The same for a measurement file that fails only in identification.
    m = Csv::demo();
    m.keep_rows(6);
    s.write("m.csv", m.text());
    assert_one_error(&s.identify(), &["at least 7 poses"]);
    assert_eq!(s.read("out.json"), json, "out.json was changed");
    assert_eq!(s.read("cal.toml"), cal, "cal.toml was changed");
}

// ---------------------------------------------------------------------------------------
// Robot file
// ---------------------------------------------------------------------------------------

/// 1-based line of the first line of the demo robot file that starts with `prefix`.
fn robot_line(prefix: &str) -> usize {
    asset(ROBOT)
        .lines()
        .position(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line starting with {prefix}"))
        + 1
}

/// Runs identify with `robot` as the robot file and good measurements.
fn robot_fails(robot: &str, needles: &[&str]) -> String {
    let s = Sandbox::new();
    s.write("robot.toml", robot);
    s.write("m.csv", asset(MEASUREMENTS));
    let e = assert_one_error(&s.identify(), needles);
    s.assert_not_written(&["out.json", "cal.toml"]);
    e
}

/// A corruption of the demo robot file (from its text) and what the error must contain.
type RobotCase = (&'static str, fn(&str) -> (String, Vec<String>));

/// Replaces `from` by `to` once in `good`, which must contain it.
fn replaced(good: &str, from: &str, to: &str) -> String {
    let bad = good.replacen(from, to, 1);
    assert_ne!(bad, good, "{from:?} is not in the demo robot file");
    bad
}

/// Every corruption of the good robot file that `identify` must refuse, naming the file,
/// the key's line, the key and what was expected.
const ROBOT_CASES: &[RobotCase] = &[
    ("a truncated TOML", |good| {
        let cut = good.find("base_joints = [").unwrap();
        let bad = format!("{}base_joints = [[1,2", &good[..cut]);
        (
            bad,
            needles(&[
                &at("robot.toml", robot_line("base_joints")),
                "not a valid TOML",
            ]),
        )
    }),
    ("plain text", |_| {
        let bad = "This is the hexapod in lab 3, ask Anna for the drawings.\n".to_string();
        (bad, needles(&["robot.toml:1:", "not a valid TOML"]))
    }),
    ("five base joints", |good| {
        let bad = replaced(good, "  [-20.5212, 56.3816, 0.0],\n", "");
        let at = at("robot.toml", robot_line("base_joints"));
        (
            bad,
            needles(&[&at, "key 'base_joints'", "expected 6 joints", "found 5"]),
        )
    }),
    // The line named is the key's line (the row itself is a few lines below).
    ("a joint row of two numbers", |good| {
        let bad = replaced(good, "[13.6808, 37.5877, 0.0]", "[13.6808, 37.5877]");
        let at = at("robot.toml", robot_line("platform_joints"));
        (
            bad,
            needles(&[
                &at,
                "key 'platform_joints'",
                "joint 2",
                "expected 3 numbers, found 2",
            ]),
        )
    }),
    ("leg_max missing", |good| {
        let bad = replaced(good, "leg_max = 130.0\n", "");
        (bad, needles(&["robot.toml", "key 'leg_max'", "missing"]))
    }),
    ("units in inches", |good| {
        let bad = replaced(good, "units = \"mm\"", "units = \"inch\"");
        let at = at("robot.toml", robot_line("units"));
        (bad, needles(&[&at, "key 'units'", "only \"mm\"", "inch"]))
    }),
    ("a string for a number", |good| {
        let bad = replaced(good, "leg_min = 85.0", "leg_min = \"85\"");
        let at = at("robot.toml", robot_line("leg_min"));
        (
            bad,
            needles(&[&at, "key 'leg_min'", "expected a number", "string"]),
        )
    }),
    ("a string for a joint coordinate", |good| {
        let bad = replaced(
            good,
            "[59.0885, 10.4189, 0.0]",
            "[59.0885, \"10.4189\", 0.0]",
        );
        let at = at("robot.toml", robot_line("base_joints"));
        (
            bad,
            needles(&[&at, "key 'base_joints'", "joint 1", "expected a number"]),
        )
    }),
];

#[test]
fn bad_robot_files_are_refused_naming_file_line_and_key() {
    let good = asset(ROBOT);
    run_cases(
        ROBOT_CASES,
        |c| c.0,
        |(_, corrupt)| {
            let (bad, want) = corrupt(&good);
            let want: Vec<&str> = want.iter().map(String::as_str).collect();
            robot_fails(&bad, &want);
        },
    );
}

// ---------------------------------------------------------------------------------------
// Stroke, forward kinematics, identifiability
// ---------------------------------------------------------------------------------------

#[test]
fn commanded_legs_outside_the_stroke_warn_naming_the_pose() {
    let mut m = Csv::demo();
    m.set(4, "l1", "200.0");
    let s = Sandbox::with_robot();
    s.write("m.csv", m.text());
    let out = s.identify();
    let stderr = text(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let warning = stderr
        .lines()
        .find(|l| l.starts_with("warning:") && l.contains("stroke"))
        .unwrap_or_else(|| panic!("no stroke warning:\n{stderr}"));
    assert!(warning.contains("m.csv"), "{warning}");
    assert!(warning.contains("pose 4"), "{warning}");
    assert!(
        warning.contains(&format!("line {}", m.line_of(4))),
        "{warning}"
    );
    // Current behaviour: forward kinematics of the nominal model cannot reach l1 = 200
    // with the other legs unchanged, so the run then fails cleanly naming pose 4. A
    // successful run would be fine too.
    if !out.status.success() {
        assert_one_error(&out, &["m.csv", "pose 4"]);
        s.assert_not_written(&["out.json", "cal.toml"]);
    }
}

#[test]
fn fk_allow_unconverged_writes_every_row() {
    // Without the flag such a row is refused (BAD_LEGS); with it every row is written, with
    // `converged = false` and `nan` for those that did not converge.
    let s = Sandbox::with_robot();
    s.write(
        "legs.csv",
        "pose,l1,l2,l3,l4,l5,l6\n1,10,10,10,300,300,300\n2,100,100,100,100,100,100\n",
    );
    let mut fk = FK.to_vec();
    fk.push("--allow-unconverged");
    let out = s.run(&fk);
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("warning:") && stderr.contains("pose 1"),
        "{stderr}"
    );
    // Never a bogus pose for a row that did not converge.
    let poses = Csv::parse(&s.read_string("P.csv"));
    assert_eq!(poses.rows(), 2);
    assert_eq!(poses.get(1, "converged"), "false");
    for c in ["x", "y", "z", "alpha", "beta", "gamma"] {
        assert_eq!(poses.get(1, c), "nan", "{c}");
    }
    assert_eq!(poses.get(2, "converged"), "true");
}

#[test]
fn identical_poses_cannot_determine_all_parameters() {
    let demo = Csv::demo();
    let mut m = demo.clone();
    m.keep_rows(0);
    let row = demo.row_line(1);
    let rest = &row[row.find(',').unwrap()..];
    for k in 1..=13 {
        m.lines.push(format!("{k}{rest}"));
    }
    let s = Sandbox::with_robot();
    s.write("m.csv", m.text());
    let out = s.identify();
    let stdout = text(&out.stdout);
    let stderr = text(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    if !out.status.success() {
        // Acceptable only if the message says the data cannot determine the parameters.
        assert_one_error(&out, &["m.csv", "cannot determine"]);
        return;
    }
    let all = format!("{stdout}{stderr}");
    assert!(all.contains("cannot determine"), "{all}");
    let rank_line = stdout
        .lines()
        .find(|l| l.starts_with("rank "))
        .unwrap_or_else(|| panic!("no rank line:\n{stdout}"));
    let rank: usize = rank_line[5..rank_line.find('/').unwrap()].parse().unwrap();
    assert!(rank < 42, "{rank_line}");

    let json: Value = serde_json::from_str(&s.read_string("out.json")).unwrap();
    let jrank = json["rank"].as_u64().expect("rank");
    assert!(jrank < 42, "rank {jrank}");
    assert_eq!(jrank as usize, rank);
    let und = json["undetermined"].as_array().expect("undetermined");
    assert!(!und.is_empty());
    assert_eq!(und.len(), 42 - rank);
    // Undetermined combinations are left at nominal: the identified geometry is not noise.
    let nominal = hexcal::io::read_robot(&s.path("robot.toml")).unwrap().robot;
    let cal = hexcal::io::read_robot(&s.path("cal.toml")).unwrap().robot;
    for i in 0..6 {
        let d = (cal.base_joints[i] - nominal.base_joints[i]).norm()
            + (cal.platform_joints[i] - nominal.platform_joints[i]).norm()
            + (cal.leg_offsets[i] - nominal.leg_offsets[i]).abs();
        assert!(d < 5.0, "joint {} moved by {d} mm", i + 1);
    }
}

// ---------------------------------------------------------------------------------------
// Targets and legs files, simulate options
// ---------------------------------------------------------------------------------------

const TARGETS: &str = "# four targets near home\n\
                       pose,x,y,z,alpha,beta,gamma\n\
                       1,0,0,100,0,0,0\n\
                       2,1.5,-2.25,104,0.01,-0.02,0.03\n\
                       3,-5,3,110,0,0.05,-0.04\n\
                       4,2,1,95,-0.03,0,0.1\n";

fn drop_gamma(targets: &str) -> String {
    let mut t = Csv::parse(targets);
    t.drop_column("gamma");
    t.text()
}

#[test]
fn targets_missing_gamma_are_refused_by_compensate_and_ik() {
    run_cases(
        &["compensate", "ik"],
        |c| c,
        |command| {
            let s = Sandbox::with_robot();
            s.write("targets.csv", drop_gamma(TARGETS));
            let out = s.run(&[
                command,
                "--robot",
                "robot.toml",
                "--targets",
                "targets.csv",
                "--out",
                "legs.csv",
            ]);
            assert_one_error(
                &out,
                &["targets.csv:2:", "column 'gamma'", "missing", "expected"],
            );
            s.assert_not_written(&["legs.csv"]);
        },
    );
}

/// The fk command every bad-legs case runs.
const FK: [&str; 7] = [
    "fk",
    "--robot",
    "robot.toml",
    "--legs",
    "legs.csv",
    "--out",
    "P.csv",
];

/// `fk --legs` files that are refused, and what their one error must contain.
const BAD_LEGS: &[(&str, &str, &[&str])] = &[
    (
        "a negative leg length",
        "pose,l1,l2,l3,l4,l5,l6\n1,110,110,110,110,110,110\n2,110,-110,110,110,110,110\n",
        &["legs.csv:3:", "column 'l2'", "positive"],
    ),
    (
        "a negative leg length in the first row",
        "pose,l1,l2,l3,l4,l5,l6\n1,110,110,-110,110,110,110\n",
        &["legs.csv:2:", "positive"],
    ),
    (
        "a row that does not converge",
        "pose,l1,l2,l3,l4,l5,l6\n1,10,10,10,300,300,300\n2,100,100,100,100,100,100\n",
        &["legs.csv", "did not converge", "pose 1"],
    ),
];

#[test]
fn bad_fk_legs_are_refused_keeping_an_existing_output() {
    run_cases(
        BAD_LEGS,
        |c| c.0,
        |(_, legs, want)| {
            let s = Sandbox::with_robot();
            s.write(
                "legs.csv",
                "pose,l1,l2,l3,l4,l5,l6\n1,110,110,110,110,110,110\n",
            );
            assert_success(&s.run(&FK));
            let good = s.read("P.csv");
            s.write("legs.csv", legs);
            let error = assert_one_error(&s.run(&FK), want);
            assert!(!error.contains("pose 2"), "{error}");
            assert_eq!(s.read("P.csv"), good, "P.csv was changed");
        },
    );
}

/// `simulate --clearance` values that are refused, and what the error must contain.
const BAD_CLEARANCES: &[(&str, &[&str])] = &[
    ("5:1", &["--clearance", "MIN must not exceed MAX", "5:1"]),
    ("abc", &["--clearance", "expected MIN:MAX", "abc"]),
];

#[test]
fn bad_simulate_clearances_are_refused() {
    run_cases(
        BAD_CLEARANCES,
        |c| c.0,
        |(clearance, want)| {
            let s = Sandbox::with_robot();
            let out = s.run(&[
                "simulate",
                "--robot",
                "robot.toml",
                "--seed",
                "3",
                "--clearance",
                clearance,
                "--out-dir",
                "sim",
            ]);
            assert_one_error(&out, want);
            s.assert_not_written(&["sim"]);
        },
    );
}

// ---------------------------------------------------------------------------------------
// Good input
// ---------------------------------------------------------------------------------------

fn assert_summary(v: &Value, what: &str) {
    for k in [
        "max_position_mm",
        "rms_position_mm",
        "max_angle_rad",
        "rms_angle_rad",
    ] {
        let x = v[k]
            .as_f64()
            .unwrap_or_else(|| panic!("{what}.{k} missing: {v}"));
        assert!(x.is_finite() && x >= 0.0, "{what}.{k} = {x}");
    }
}

fn assert_parameter_set(v: &Value, what: &str) {
    let offsets = v["leg_offsets"].as_array().expect("leg_offsets");
    assert_eq!(offsets.len(), 6, "{what}.leg_offsets");
    assert!(offsets.iter().all(|x| x.as_f64().is_some()), "{what}");
    for key in ["base_joints", "platform_joints"] {
        let rows = v[key].as_array().unwrap_or_else(|| panic!("{what}.{key}"));
        assert_eq!(rows.len(), 6, "{what}.{key}");
        for r in rows {
            let r = r.as_array().expect("row");
            assert_eq!(r.len(), 3, "{what}.{key}");
            assert!(r.iter().all(|x| x.as_f64().is_some()), "{what}.{key}");
        }
    }
}

#[test]
fn identify_good_demo() {
    let s = Sandbox::with_robot();
    s.write("m.csv", asset(MEASUREMENTS));
    s.write("v.csv", asset(VALIDATION));
    let out = s.run(&[
        "identify",
        "--robot",
        "robot.toml",
        "--measurements",
        "m.csv",
        "--validate",
        "v.csv",
        "--json",
        "out.json",
        "--out-robot",
        "cal.toml",
    ]);
    assert_success(&out);
    let j: Value = serde_json::from_str(&s.read_string("out.json")).unwrap();
    assert_eq!(j["method"], "fk-loop");
    assert_eq!(j["converged"], true);
    assert!(j["iterations"].as_u64().unwrap() >= 1);
    assert_eq!(j["poses"], 13);
    for k in ["before", "after", "validation_before", "validation_after"] {
        assert_summary(&j[k], k);
    }
    assert!(
        j["after"]["rms_position_mm"].as_f64().unwrap()
            < j["before"]["rms_position_mm"].as_f64().unwrap()
    );
    assert_parameter_set(&j["parameters"], "parameters");
    assert_parameter_set(&j["std_dev"], "std_dev");
    let sv = j["singular_values"].as_array().expect("singular_values");
    assert_eq!(sv.len(), 42);
    assert!(j["condition_number"].as_f64().unwrap() >= 1.0);
    // The calibrated robot file loads wherever a robot file is taken.
    let cal = hexcal::io::read_robot(&s.path("cal.toml")).expect("cal.toml reads back");
    let p = &j["parameters"]["leg_offsets"];
    for i in 0..6 {
        assert_eq!(cal.robot.leg_offsets[i], p[i].as_f64().unwrap());
    }

    // Without --validate there are no validation keys.
    let out = s.run(&[
        "identify",
        "--robot",
        "robot.toml",
        "--measurements",
        "m.csv",
        "--json",
        "plain.json",
    ]);
    assert_success(&out);
    let j: Value = serde_json::from_str(&s.read_string("plain.json")).unwrap();
    assert!(j.get("validation_before").is_none());
    assert!(j.get("validation_after").is_none());
}

/// A validation set from another machine (simulated with seed 4; the demo is seed 1) gets
/// worse after calibration: `identify` says so on stderr, naming the file, and stdout (the
/// contract) is the same table as always, without the warning.
#[test]
fn identify_warns_when_the_validation_set_gets_worse() {
    let s = Sandbox::with_robot();
    s.write("m.csv", asset(MEASUREMENTS));
    let sim = s.run(&[
        "simulate",
        "--robot",
        "robot.toml",
        "--seed",
        "4",
        "--out-dir",
        "other",
    ]);
    assert_success(&sim);
    let out = s.run(&[
        "identify",
        "--robot",
        "robot.toml",
        "--measurements",
        "m.csv",
        "--validate",
        "other/validation.csv",
    ]);
    assert_success(&out);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    let warning = stderr
        .lines()
        .find(|l| l.starts_with("warning: the validation set"))
        .unwrap_or_else(|| panic!("no validation warning on stderr:\n{stderr}"));
    assert!(warning.contains("other/validation.csv"), "{warning}");
    assert!(warning.contains("worse after calibration"), "{warning}");
    assert!(!stdout.contains("warning"), "{stdout}");
    assert!(stdout.contains("validation after"), "{stdout}");

    // The demo's own validation set improves: no warning.
    s.write("v.csv", asset(VALIDATION));
    let out = s.run(&[
        "identify",
        "--robot",
        "robot.toml",
        "--measurements",
        "m.csv",
        "--validate",
        "v.csv",
    ]);
    assert_success(&out);
    assert!(!text(&out.stderr).contains("warning: the validation set"));
}

/// Rows of a targets or poses CSV as (pose, [x y z α β γ]).
fn read_poses(text: &str) -> Vec<(String, [f64; 6])> {
    let t = Csv::parse(text);
    (1..=t.rows())
        .map(|r| {
            let p = ["x", "y", "z", "alpha", "beta", "gamma"].map(|c| t.get(r, c).parse().unwrap());
            (t.get(r, "pose"), p)
        })
        .collect()
}

fn assert_same_poses(got: &[(String, [f64; 6])], want: &[(String, [f64; 6])]) {
    assert_eq!(got.len(), want.len());
    for ((gid, g), (wid, w)) in got.iter().zip(want) {
        assert_eq!(gid, wid);
        for k in 0..6 {
            assert!(
                (g[k] - w[k]).abs() < 1e-9,
                "pose {gid} coordinate {k}: {} vs {}",
                g[k],
                w[k]
            );
        }
    }
}

#[test]
fn ik_then_fk_round_trip() {
    let s = Sandbox::with_robot();
    s.write("targets.csv", TARGETS);
    assert_success(&s.run(&[
        "ik",
        "--robot",
        "robot.toml",
        "--targets",
        "targets.csv",
        "--out",
        "legs.csv",
    ]));
    assert_success(&s.run(&[
        "fk",
        "--robot",
        "robot.toml",
        "--legs",
        "legs.csv",
        "--out",
        "P.csv",
    ]));
    let poses = s.read_string("P.csv");
    let p = Csv::parse(&poses);
    for r in 1..=p.rows() {
        assert_eq!(p.get(r, "converged"), "true");
    }
    assert_same_poses(&read_poses(&poses), &read_poses(TARGETS));
}

/// `fk --track` follows a path as a controller does (each row from the last solution) and
/// `fk --start` starts where it is told: both find the same poses as from home, the path in
/// fewer Newton steps; a bad `--start` names the flag.
#[test]
fn fk_along_a_path_and_from_a_start() {
    let s = Sandbox::with_robot();
    let mut path = String::from("pose,x,y,z,alpha,beta,gamma\n");
    for k in 0..40 {
        let t = f64::from(k) / 39.0;
        path.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            k + 1,
            12.0 * t,
            -8.0 * t,
            100.0 + 15.0 * t,
            0.05 * t,
            -0.04 * t,
            0.3 * t
        ));
    }
    s.write("path.csv", &path);
    assert_success(&s.run(&[
        "ik",
        "--robot",
        "robot.toml",
        "--targets",
        "path.csv",
        "--out",
        "legs.csv",
    ]));
    let fk = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "fk",
            "--robot",
            "robot.toml",
            "--legs",
            "legs.csv",
            "--out",
            out,
        ];
        args.extend_from_slice(extra);
        assert_success(&s.run(&args));
        let text = s.read_string(out);
        let t = Csv::parse(&text);
        let steps: usize = (1..=t.rows())
            .map(|r| t.get(r, "iterations").parse::<usize>().unwrap())
            .sum();
        (read_poses(&text), steps)
    };
    let (home, home_steps) = fk("home.csv", &[]);
    let (tracked, tracked_steps) = fk("track.csv", &["--track"]);
    let (started, _) = fk("start.csv", &["--start=12,-8,115,0.05,-0.04,0.3"]);
    let want = read_poses(&path);
    assert_same_poses(&home, &want);
    assert_same_poses(&tracked, &want);
    assert_same_poses(&started, &want);
    assert!(
        tracked_steps < home_steps,
        "tracking took {tracked_steps} Newton steps, from home {home_steps}"
    );
    let out = s.run(&[
        "fk",
        "--robot",
        "robot.toml",
        "--legs",
        "legs.csv",
        "--out",
        "bad.csv",
        "--start",
        "1,2,3",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--start: expected six numbers"), "{err}");
    assert!(!s.path("bad.csv").exists(), "nothing written");

    // `ik` takes the same flag (docs/FORMATS.md): checked, and the closed-form legs unchanged.
    let ik = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "ik",
            "--robot",
            "robot.toml",
            "--targets",
            "path.csv",
            "--out",
            out,
        ];
        args.extend_from_slice(extra);
        s.run(&args)
    };
    assert_success(&ik("ik-start.csv", &["--start", "-1,0,110,0,0,0.1"]));
    assert_eq!(s.read_string("ik-start.csv"), s.read_string("legs.csv"));
    let out = ik("ik-bad.csv", &["--start", "1,2"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--start: expected six numbers"), "{err}");
    assert!(!s.path("ik-bad.csv").exists(), "nothing written");
}

#[test]
fn compensate_good() {
    // With the true robot of the demo (non-zero leg offsets) the compensated commands put
    // that robot on the targets, and they equal `ik` (both are IK − leg_offsets).
    let s = Sandbox::new();
    s.write("truth.toml", asset(TRUTH));
    s.write("targets.csv", TARGETS);
    let out = s.run(&[
        "compensate",
        "--robot",
        "truth.toml",
        "--targets",
        "targets.csv",
        "--out",
        "comp.csv",
    ]);
    assert_success(&out);
    let comp = s.read_string("comp.csv");
    assert!(comp.starts_with("pose,l1,l2,l3,l4,l5,l6\n"), "{comp}");
    assert_eq!(Csv::parse(&comp).rows(), 4);

    let robot = hexcal::io::read_robot(&s.path("truth.toml")).unwrap().robot;
    assert!(robot.leg_offsets.iter().any(|d| *d != 0.0));
    let legs = hexcal::io::read_legs(&s.path("comp.csv")).unwrap();
    let targets = read_poses(TARGETS);
    for ((_, l), (_, t)) in legs.iter().zip(&targets) {
        let geometric = robot.inverse_kinematics(&hexcal::model::Pose::from_array(*t));
        for i in 0..6 {
            let want = geometric[i] - robot.leg_offsets[i];
            assert!(
                (l[i] - want).abs() < 1e-9,
                "leg {}: {} vs {want}",
                i + 1,
                l[i]
            );
        }
    }

    assert_success(&s.run(&[
        "fk",
        "--robot",
        "truth.toml",
        "--legs",
        "comp.csv",
        "--out",
        "P.csv",
    ]));
    assert_same_poses(&read_poses(&s.read_string("P.csv")), &targets);
}

#[test]
fn simulate_good_and_reproducible() {
    let s = Sandbox::with_robot();
    let sim = |dir: &str, seed: &str| {
        s.run(&[
            "simulate",
            "--robot",
            "robot.toml",
            "--poses",
            "13",
            "--seed",
            seed,
            "--out-dir",
            dir,
        ])
    };
    assert_success(&sim("a", "5"));
    assert_success(&sim("b", "5"));
    assert_success(&sim("c", "6"));
    let files = ["measurements.csv", "validation.csv", "truth.toml"];
    for f in files {
        let a = s.read(&format!("a/{f}"));
        assert_eq!(
            a,
            s.read(&format!("b/{f}")),
            "{f} differs for the same seed"
        );
        assert_ne!(a, s.read(&format!("c/{f}")), "{f} equal for another seed");
    }
    let nominal = hexcal::io::read_robot(&s.path("robot.toml")).unwrap().robot;
    let truth = hexcal::io::read_robot(&s.path("a/truth.toml")).expect("truth.toml reads back");
    assert_ne!(truth.robot, nominal);
    let m = hexcal::io::read_measurements(&s.path("a/measurements.csv"), &nominal)
        .expect("measurements.csv reads back");
    assert_eq!(m.measurements.len(), 13);
    let v = hexcal::io::read_measurements(&s.path("a/validation.csv"), &nominal)
        .expect("validation.csv reads back");
    assert!(!v.measurements.is_empty());

    // The simulated data identify.
    assert_success(&s.run(&[
        "identify",
        "--robot",
        "robot.toml",
        "--measurements",
        "a/measurements.csv",
        "--validate",
        "a/validation.csv",
    ]));
}

#[test]
fn every_subcommand_has_help() {
    let s = Sandbox::new();
    let out = s.run(&["--help"]);
    assert_success(&out);
    let top = text(&out.stdout);
    for sub in ["identify", "compensate", "fk", "ik", "simulate"] {
        assert!(top.contains(sub), "top-level help does not list {sub}");
        let out = s.run(&[sub, "--help"]);
        assert_success(&out);
        let help = text(&out.stdout);
        assert!(help.contains("Usage"), "{sub} --help:\n{help}");
        assert!(help.contains("--robot"), "{sub} --help:\n{help}");
    }
}

// ---------------------------------------------------------------------------------------
// Identification settings: one verdict for every front end (calib::IdentifySettings)
// ---------------------------------------------------------------------------------------

/// A zero instrument noise is refused by `identify` and `report`, as the window refuses it
/// (the window's flags in `window_flags_refuse_a_zero_noise`), and nothing is written.
#[test]
fn a_zero_instrument_noise_is_refused() {
    let s = Sandbox::with_robot();
    s.write("m.csv", asset(MEASUREMENTS));
    for flags in [
        &["--cmm-noise", "0"][..],
        &["--weighting", "radius", "--cmm-noise", "0"],
        &["--angle-noise", "0"],
    ] {
        let mut args = vec![
            "identify",
            "--robot",
            "robot.toml",
            "--measurements",
            "m.csv",
            "--json",
            "out.json",
        ];
        args.extend_from_slice(flags);
        let e = assert_one_error(&s.run(&args), &[flags[flags.len() - 2], "positive"]);
        assert!(e.contains("found 0"), "{e}");
        args[0] = "report";
        args[5] = "--out";
        args[6] = "r.html";
        assert_one_error(&s.run(&args), &[flags[flags.len() - 2], "positive"]);
        s.assert_not_written(&["out.json", "r.html"]);
    }
}

#[cfg(feature = "gui")]
#[test]
fn window_flags_refuse_a_zero_noise() {
    let s = Sandbox::new();
    let out = s.run(&["--cmm-noise", "0"]);
    assert_one_error(&out, &["--cmm-noise", "positive", "found 0"]);
}

// ---------------------------------------------------------------------------------------
// Live measurement: refused before anything connects or moves
// ---------------------------------------------------------------------------------------

/// A plan, a move command, a flag or a set-up that `hexcal measure` must refuse before it
/// connects or runs the move command once.
struct MeasureCase {
    name: &'static str,
    /// Cells of the demo's measurement CSV (used as the plan) replaced: (row, column, text).
    plan: &'static [(usize, &'static str, &'static str)],
    move_command: &'static str,
    flags: &'static [&'static str],
    setup: Option<&'static str>,
    needles: Vec<String>,
}

#[test]
fn measure_refuses_a_bad_plan_command_or_setup_before_it_moves_anything() {
    let demo = Csv::demo();
    let line = |row: usize| {
        format!(
            "line {} (pose {})",
            demo.line_of(row),
            demo.get(row, "pose")
        )
    };
    let move_cmd = "touch moved; echo {l1},{l2}";
    let cases = [
        MeasureCase {
            name: "a leg outside the stroke",
            plan: &[(2, "l1", "300")],
            move_command: move_cmd,
            flags: &[],
            setup: None,
            needles: needles(&[
                "m.csv",
                "nothing was moved",
                "leg 1 at 300.000 mm is outside the stroke",
            ])
            .into_iter()
            .chain([line(2)])
            .collect(),
        },
        MeasureCase {
            name: "two bad rows, each named",
            plan: &[(2, "l1", "300"), (5, "l3", "20")],
            move_command: move_cmd,
            flags: &[],
            setup: None,
            needles: vec![line(2), line(5), "leg 3 at 20.000 mm".into()],
        },
        MeasureCase {
            name: "a placeholder inside quotes",
            plan: &[],
            move_command: "echo '{pose}'",
            flags: &[],
            setup: None,
            needles: needles(&["{pose} at column 7 stands inside quotes"]),
        },
        MeasureCase {
            name: "a target's placeholder on a plan of legs",
            plan: &[],
            move_command: "echo {x}",
            flags: &[],
            setup: None,
            needles: needles(&["{x}", "target pose's value"]),
        },
        MeasureCase {
            name: "an open quote",
            plan: &[],
            move_command: "echo {pose} 'a",
            flags: &[],
            setup: None,
            needles: needles(&["quotes are not closed"]),
        },
        MeasureCase {
            name: "a timeout of 1e30 s",
            plan: &[],
            move_command: move_cmd,
            flags: &["--timeout", "1e30"],
            setup: None,
            needles: needles(&["--timeout", "at most 86400"]),
        },
        MeasureCase {
            name: "a negative timeout",
            plan: &[],
            move_command: move_cmd,
            flags: &["--timeout=-1"],
            setup: None,
            needles: needles(&["--timeout", "positive"]),
        },
        MeasureCase {
            name: "a work volume the base is outside of",
            plan: &[],
            move_command: move_cmd,
            flags: &[],
            setup: Some("work_volume_mm = [[0, 0, 0], [10, 10, 10]]\n"),
            needles: needles(&["the base: the probe would go to", "outside the work volume"]),
        },
        MeasureCase {
            name: "a negative flatness limit",
            plan: &[],
            move_command: move_cmd,
            flags: &[],
            setup: Some("max_flatness_mm = -1\n"),
            needles: needles(&["s.toml", "max_flatness_mm"]),
        },
        MeasureCase {
            name: "a zero point tolerance",
            plan: &[],
            move_command: move_cmd,
            flags: &[],
            setup: Some("point_tolerance_mm = 0\n"),
            needles: needles(&["s.toml", "point_tolerance_mm"]),
        },
    ];
    run_cases(
        &cases,
        |c| c.name,
        |c| {
            let s = Sandbox::with_robot();
            let mut plan = demo.clone();
            for (row, col, value) in c.plan {
                plan.set(*row, col, value);
            }
            s.write("m.csv", plan.text());
            let mut args = vec![
                "measure",
                "--robot",
                "robot.toml",
                "--plan",
                "m.csv",
                "--cmm",
                "127.0.0.1:1",
                "--out",
                "out.csv",
                "--move-command",
                c.move_command,
            ];
            args.extend_from_slice(c.flags);
            if let Some(setup) = c.setup {
                s.write("s.toml", setup);
                args.extend_from_slice(&["--setup", "s.toml"]);
            }
            let needles: Vec<&str> = c.needles.iter().map(String::as_str).collect();
            assert_one_error(&s.run(&args), &needles);
            assert!(!s.exists("moved"), "the move command ran");
            s.assert_not_written(&["out.csv"]);
        },
    );
}
