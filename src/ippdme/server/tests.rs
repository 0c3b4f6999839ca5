use super::errors::protocol_text;
use super::*;

/// A flat table: the plane z = 0 under |x|, |y| ≤ 100, material below it.
struct Table {
    at: Vector3<f64>,
    fail: Option<String>,
}

impl Machine for Table {
    fn position(&self) -> Vector3<f64> {
        self.at
    }
    fn home(&mut self) -> Result<(), MachineError> {
        self.at = Vector3::new(0.0, 0.0, 100.0);
        Ok(())
    }
    fn move_to(&mut self, target: &Vector3<f64>) -> Result<(), MachineError> {
        if target.amax() > 1000.0 {
            return Err(MachineError::OutOfVolume { point: *target });
        }
        self.at = *target;
        Ok(())
    }
    fn probe(&mut self, p: &Probing) -> Result<Vector3<f64>, MachineError> {
        if let Some(m) = &self.fail {
            return Err(MachineError::Failed(m.clone()));
        }
        let (a, e) = (p.approach_point(), p.search_end());
        if a.z < 0.0 {
            return Err(MachineError::IllegalTouch);
        }
        if e.z > 0.0 || a.z == e.z {
            return Err(MachineError::SurfaceNotFound);
        }
        let s = a.z / (a.z - e.z);
        let hit = a + (e - a) * s;
        self.at = p.retracted(&hit);
        Ok(hit)
    }
}

fn server() -> Server<Table> {
    Server::new(Table {
        at: Vector3::zeros(),
        fail: None,
    })
}

fn say(s: &mut Server<Table>, line: &str) -> Vec<String> {
    s.answer(line.as_bytes())
        .iter()
        .map(Response::to_string)
        .collect()
}

/// The kinds of the answer, e.g. "&#%".
fn kinds(s: &mut Server<Table>, line: &str) -> String {
    say(s, line)
        .iter()
        .map(|l| l.as_bytes()[6] as char)
        .collect()
}

fn code_of(lines: &[String]) -> Option<u16> {
    lines.iter().find_map(|l| {
        let r = super::super::protocol::parse_response(l).ok()?;
        match r.kind {
            ResponseKind::Error(e) => Some(e.code),
            _ => None,
        }
    })
}

fn session() -> Server<Table> {
    let mut s = server();
    for c in [
        "00001 StartSession()",
        "00002 Home()",
        "00003 ChangeTool(\"Probe1\")",
    ] {
        assert_eq!(kinds(&mut s, c), "&%", "{c}");
    }
    s
}

#[test]
fn lines_that_are_no_command_lines_get_one_unsolicited_error() {
    let mut s = server();
    for (line, code) in [
        ("0001 StartSession()", ILLEGAL_TAG),
        ("E0000 AbortE()", ILLEGAL_TAG),
        ("A4711 Home()", ILLEGAL_TAG),
        ("00001StartSession()", NO_SPACE_AT_POS_6),
        ("00001", NO_SPACE_AT_POS_6),
        ("00001 StartSession()\u{7f}", ILLEGAL_CHARACTER),
        ("00001 Start\rSession()", ILLEGAL_CHARACTER),
    ] {
        let out = say(&mut s, line);
        assert_eq!(out.len(), 1, "{line}: {out:?}");
        assert!(out[0].starts_with("E0000 ! Error("), "{out:?}");
        assert_eq!(code_of(&out), Some(code), "{line}");
    }
    let out = say(&mut s, "x");
    assert_eq!(
        out,
        [
            "E0000 ! Error(2, 0001, \"x : 'x' is not a tag (00001-99999, E0001-E9999)\", \"Illegal tag\")"
        ]
    );
    // Bad syntax after a good tag: a transaction with the error.
    let out = say(&mut s, "00001 Home(");
    assert_eq!(out.len(), 3, "{out:?}");
    assert_eq!(code_of(&out), Some(PROTOCOL_ERROR));
    // An event tag on a command that is no event command.
    assert_eq!(
        code_of(&say(&mut s, "E0001 StartSession()")),
        Some(PROTOCOL_ERROR)
    );
}

#[test]
fn outside_a_session_only_start_and_end_are_accepted() {
    let mut s = server();
    assert_eq!(kinds(&mut s, "00001 EndSession()"), "&%");
    let out = say(&mut s, "00002 GetDMEVersion()");
    assert_eq!(code_of(&out), Some(ILLEGAL_COMMAND));
    assert_eq!(kinds(&mut s, "00003 StartSession()"), "&%");
    assert_eq!(
        say(&mut s, "00004 GetDMEVersion()"),
        ["00004 &", "00004 # DMEVersion(\"1.4\")", "00004 %"]
    );
    assert_eq!(
        say(&mut s, "00005 GetMachineClass()")[1],
        "00005 # GetMachineClass(CartCMM)"
    );
    // A second StartSession is a protocol error, and the error state follows.
    assert_eq!(
        code_of(&say(&mut s, "00006 StartSession()")),
        Some(PROTOCOL_ERROR)
    );
    assert_eq!(
        say(&mut s, "E0007 GetErrStatusE()")[1],
        "E0007 # ErrStatus(1)"
    );
    for c in ["00008 IsHomed()", "00009 EndSession()"] {
        assert_eq!(code_of(&say(&mut s, c)), Some(USE_CLEAR_ALL_ERRORS), "{c}");
    }
    assert_eq!(kinds(&mut s, "00010 ClearAllErrors()"), "&%");
    assert_eq!(
        say(&mut s, "E0011 GetErrStatusE()")[1],
        "E0011 # ErrStatus(0)"
    );
    assert_eq!(say(&mut s, "00012 IsHomed()")[1], "00012 # IsHomed(0)");
    assert_eq!(kinds(&mut s, "00013 EndSession()"), "&%");
}

#[test]
fn pt_meas_needs_home_and_a_probe_and_reports_in_the_order_asked() {
    let mut s = server();
    kinds(&mut s, "00001 StartSession()");
    let out = say(&mut s, "00002 PtMeas(X(1), Y(2), Z(0), IJK(0, 0, 1))");
    assert_eq!(code_of(&out), Some(ILLEGAL_COMMAND));
    assert!(out[1].contains("not homed"), "{out:?}");
    kinds(&mut s, "00003 ClearAllErrors()");
    kinds(&mut s, "00004 Home()");
    let out = say(&mut s, "00005 PtMeas(X(1), Y(2), Z(0), IJK(0, 0, 1))");
    assert!(out[1].contains("NoTool cannot measure"), "{out:?}");
    kinds(&mut s, "00006 ClearAllErrors()");
    assert_eq!(
        code_of(&say(&mut s, "00007 ChangeTool(\"Probe2\")")),
        Some(TOOL_NOT_FOUND)
    );
    kinds(&mut s, "00008 ClearAllErrors()");
    assert_eq!(
        code_of(&say(&mut s, "00009 ChangeTool(\"BaseTool\")")),
        Some(TOOL_NOT_DEFINED)
    );
    kinds(&mut s, "00010 ClearAllErrors()");
    assert_eq!(kinds(&mut s, "00011 ChangeTool(\"Probe1\")"), "&%");
    // The default report.
    assert_eq!(
        say(&mut s, "00012 PtMeas(X(1.5), Y(2), Z(0), IJK(0, 0, 1))")[1],
        "00012 # X(1.5), Y(2), Z(0)"
    );
    assert_eq!(
        kinds(&mut s, "00013 OnPtMeasReport(IJK(), Z(), ER(), X())"),
        "&%"
    );
    // IJK normalised; a missing axis keeps the probe's (it stands 3 mm above (1.5, 2, 0)).
    assert_eq!(
        say(&mut s, "00014 PtMeas(Z(0), IJK(0, 0, 2))")[1],
        "00014 # IJK(0, 0, 1), Z(0), ER(1.5), X(1.5)"
    );
    // Without IJK: from the target toward the probe.
    kinds(&mut s, "00015 GoTo(X(7), Y(6), Z(4))");
    assert_eq!(
        say(&mut s, "00015 PtMeas(X(4), Y(6), Z(0))")[1],
        "00015 # IJK(0.6, 0, 0.8), Z(0), ER(1.5), X(4)"
    );
    assert_eq!(kinds(&mut s, "00016 OnPtMeasReport(X(), X())"), "&!%");
    kinds(&mut s, "00017 ClearAllErrors()");
    // A new session resets the report.
    kinds(&mut s, "00018 EndSession()");
    kinds(&mut s, "00019 StartSession()");
    assert_eq!(
        say(&mut s, "00020 PtMeas(X(1), Y(2), Z(0), IJK(0, 0, 1))")[1],
        "00020 # X(1), Y(2), Z(0)"
    );
}

#[test]
fn machine_errors_have_the_spec_codes() {
    let mut s = session();
    for (line, code) in [
        (
            "00004 PtMeas(X(1), Y(2), Z(10), IJK(0, 0, 1))",
            SURFACE_NOT_FOUND,
        ),
        (
            "00006 PtMeas(X(1), Y(2), Z(-10), IJK(0, 0, 1))",
            ILLEGAL_TOUCH,
        ),
        (
            "00008 PtMeas(X(1), Y(2), Z(0), IJK(0, 0, 0))",
            VECTOR_HAS_NO_NORM,
        ),
        ("00010 PtMeas(IJK(0, 0, 1))", INCORRECT_ARGUMENTS),
        ("00012 PtMeas(X(1), X(2))", INCORRECT_ARGUMENTS),
        ("00014 PtMeas(X(\"a\"))", BAD_ARGUMENT),
        ("00016 PtMeas(X(1), R(3))", ARGUMENT_NOT_SUPPORTED),
        ("00018 GoTo(W(1))", ARGUMENT_NOT_RECOGNIZED),
        ("00020 GoTo(X(10000000))", OUT_OF_MACHINE_VOLUME),
        ("00022 Get(R())", BAD_PROPERTY),
        ("00024 FindTool(\"Probe1\")", UNSUPPORTED_COMMAND),
        ("00026 StopDaemon(E0011)", DAEMON_DOES_NOT_EXIST),
        ("E0028 OnMoveReportE(Time(0.5), X())", UNSUPPORTED_COMMAND),
    ] {
        let out = say(&mut s, line);
        assert_eq!(code_of(&out), Some(code), "{line}: {out:?}");
        assert_eq!(out.len(), 3, "{out:?}");
        let tag = &line[..5];
        let clear = format!(
            "{:05} ClearAllErrors()",
            tag.trim_start_matches('E').parse::<u32>().unwrap() + 1
        );
        assert_eq!(kinds(&mut s, &clear), "&%");
    }
    // A warning leaves no error state.
    assert_eq!(kinds(&mut s, "00030 StopAllDaemons()"), "&!%");
    assert_eq!(
        say(&mut s, "E0031 GetErrStatusE()")[1],
        "E0031 # ErrStatus(0)"
    );
    // What a machine says is sent as printable ASCII without quotes.
    s.machine_mut().fail = Some("state \"file\": l1,…,l6 in µm".into());
    let out = say(&mut s, "00032 PtMeas(X(1), Y(2), Z(0), IJK(0, 0, 1))");
    assert_eq!(
        out[1],
        "00032 ! Error(3, 0511, \"PtMeas: state 'file': l1,...,l6 in um\", \"Error processing method\")"
    );
}

#[test]
fn goto_get_and_properties() {
    let mut s = session();
    assert_eq!(kinds(&mut s, "00004 GoTo(X(10), Y(11), Z(12))"), "&%");
    assert_eq!(kinds(&mut s, "00005 GoTo(Y(-3))"), "&%");
    assert_eq!(
        say(&mut s, "00006 Get(Z(), X(), Y())")[1],
        "00006 # Z(12), X(10), Y(-3)"
    );
    assert_eq!(
        kinds(
            &mut s,
            "00007 SetProp(Tool.PtMeasPar.Search(2.5), Tool.GoToPar.Speed(50))"
        ),
        "&%"
    );
    assert_eq!(
        say(
            &mut s,
            "00008 GetProp(Tool.PtMeasPar.Search(), Tool.GoToPar.Speed.Act(), Tool.PtMeasPar.Approach.Def())"
        )[1],
        "00008 # Tool.PtMeasPar.Search(2.5), Tool.GoToPar.Speed.Act(50), Tool.PtMeasPar.Approach.Def(3)"
    );
    // Out of range: the nearer limit and a warning (severity 1), no error state.
    let out = say(&mut s, "00009 SetProp(Tool.PtMeasPar.Approach(1000))");
    assert_eq!(code_of(&out), Some(ARGUMENT_OUT_OF_RANGE));
    assert!(out[1].starts_with("00009 ! Error(1, 0504"), "{out:?}");
    assert_eq!(
        say(&mut s, "00010 GetProp(Tool.PtMeasPar.Approach())")[1],
        "00010 # Tool.PtMeasPar.Approach(50)"
    );
    // Unknown and read-only properties set nothing.
    assert_eq!(
        code_of(&say(
            &mut s,
            "00011 SetProp(Tool.GoToPar.Speed(7), Tool.Foo(1))"
        )),
        Some(BAD_PROPERTY)
    );
    kinds(&mut s, "00012 ClearAllErrors()");
    assert_eq!(
        code_of(&say(&mut s, "00013 SetProp(Tool.GoToPar.Speed.Max(7))")),
        Some(BAD_PROPERTY)
    );
    kinds(&mut s, "00014 ClearAllErrors()");
    assert_eq!(
        say(&mut s, "00015 GetProp(Tool.GoToPar.Speed())")[1],
        "00015 # Tool.GoToPar.Speed(50)"
    );
    // A tool change resets the actual values to the defaults.
    kinds(&mut s, "00016 ChangeTool(\"Probe1\")");
    assert_eq!(
        say(&mut s, "00017 GetProp(Tool.GoToPar.Speed())")[1],
        "00017 # Tool.GoToPar.Speed(100)"
    );
    assert_eq!(
        say(&mut s, "00018 GetErrorInfo(1006)")[1],
        "00018 # \"Surface not found\""
    );
    let out = say(&mut s, "00019 EnumTools()");
    assert_eq!(
        out[1..4],
        [
            "00019 # \"NoTool\"",
            "00019 # \"RefTool\"",
            "00019 # \"Probe1\""
        ]
    );
}

#[test]
fn abort_waits_for_clear_all_errors() {
    let mut s = session();
    assert_eq!(say(&mut s, "E0005 AbortE()"), ["E0005 &", "E0005 %"]);
    let out = say(&mut s, "00006 GoTo(X(1))");
    assert_eq!(code_of(&out), Some(USE_CLEAR_ALL_ERRORS));
    assert!(out[1].contains("AbortE"), "{out:?}");
    assert_eq!(
        say(&mut s, "E0007 GetErrStatusE()")[1],
        "E0007 # ErrStatus(1)"
    );
    assert_eq!(kinds(&mut s, "00008 ClearAllErrors()"), "&%");
    assert_eq!(kinds(&mut s, "00009 GoTo(X(1))"), "&%");
}

#[test]
fn every_spec_error_has_its_text() {
    assert_eq!(spec_error(1006), Some((2, "Surface not found")));
    assert_eq!(spec_error(514), Some((2, "Use ClearAllErrors to continue")));
    assert_eq!(spec_error(4711), None);
    assert_eq!(protocol_text(&"x".repeat(5000), 10).len(), 13);
}
