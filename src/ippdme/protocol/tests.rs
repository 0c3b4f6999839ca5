//! The grammar's unit tests: lines of NIST's server and of the spec read, numbers and tags
//! round-tripped, malformed lines refused with their column.

use super::*;

#[test]
fn a_server_line_stays_printable_ascii_whatever_its_text() {
    let r = Response {
        tag: Tag::Command(4),
        kind: ResponseKind::Error(ServerError {
            severity: 2,
            code: 1006,
            location: "PtMeas \"X\"".into(),
            text: "surface not found 12 µm off, 5° tilted".into(),
        }),
    };
    let line = r.to_string();
    assert!(line.chars().all(|c| (' '..='~').contains(&c)), "{line}");
    let back = parse_response(&line).unwrap();
    let ResponseKind::Error(e) = back.kind else {
        panic!("{line}")
    };
    assert_eq!(e.text, "surface not found 12 um off, 5? tilted");
    assert_eq!(e.location, "PtMeas 'X'");
}

#[test]
fn tags_round_trip_and_refuse_what_the_spec_refuses() {
    for s in ["00001", "99999", "04711", "E0001", "E9999", "E0000"] {
        let t = Tag::parse(s).unwrap();
        assert_eq!(t.to_string(), s);
    }
    for s in ["00000", "20", "A4711", "E20", "0001a", "E00001"] {
        assert_eq!(Tag::parse(s), None, "{s}");
    }
}

#[test]
fn numbers_have_at_most_sixteen_digits_and_read_back() {
    for x in [
        0.0,
        -0.0,
        1.5,
        -26.0,
        0.1 + 0.2,
        123_456_789.123_456_78,
        1e-9,
        -1_234.000_000_4,
        9.87654321e14,
    ] {
        let s = format_number(x);
        let digits = s.bytes().filter(u8::is_ascii_digit).count();
        assert!(digits <= MAX_DIGITS, "{s}");
        let back: f64 = s.parse().unwrap();
        assert!((back - x).abs() <= 5e-7 * x.abs().max(1.0), "{x} -> {s}");
    }
    assert_eq!(format_number(0.1 + 0.2), "0.3");
    assert_eq!(format_number(-0.0000001), "0");
}

#[test]
fn replies_of_nist_server_are_read_by_key() {
    let r = parse_response(
        "00080 # IJK(0.00000,0.00000,1.00000), X(3.06205), Y(-24.26795), Z(32.73005)",
    )
    .unwrap();
    assert_eq!(r.tag, Tag::Command(80));
    let ResponseKind::Data(items) = r.kind else {
        panic!("data expected")
    };
    assert_eq!(items.number("X"), Some(3.06205));
    assert_eq!(items.number("Z"), Some(32.73005));
    assert_eq!(items.args_of("IJK").map(<[Item]>::len), Some(3));
    let r = parse_response(
        "00001 ! Error(3, 1502, \"00001 ChangeTool(#X#) : UNKNOWN TOOL\", \"Tool not found\")",
    )
    .unwrap();
    assert_eq!(
        r.kind,
        ResponseKind::Error(ServerError {
            severity: 3,
            code: 1502,
            location: "00001 ChangeTool(#X#) : UNKNOWN TOOL".into(),
            text: "Tool not found".into()
        })
    );
    let r = parse_response("00003 ! Error(3, 2500, GoTo, \"Machine limit\")").unwrap();
    assert!(matches!(r.kind, ResponseKind::Error(ref e) if e.location == "GoTo"));
    let r = parse_response("00010 # \"Probe1\"").unwrap();
    assert_eq!(r.kind, ResponseKind::Data(vec![Item::Str("Probe1".into())]));
    let r = parse_response("00002 # GetMachineClass(\"CartCMMWithRotaryTable\")").unwrap();
    let ResponseKind::Data(items) = r.kind else {
        panic!()
    };
    assert_eq!(
        items.text("GetMachineClass"),
        Some("CartCMMWithRotaryTable")
    );
    assert_eq!(parse_response("E0000 %").unwrap().tag, Tag::Unsolicited);
}

#[test]
fn malformed_replies_name_the_column() {
    for (line, column) in [
        ("0001 &", 1),
        ("00001&", 6),
        ("00001 ?", 7),
        ("00001 & x", 9),
        ("00001 # X(1", 12),
        ("00001 # X(12345678901234567)", 11),
        ("00001 # \"open", 9),
        ("00001 ! Error(3)", 9),
        ("00001 # X(1)\u{7f}", 13),
    ] {
        let e = parse_response(line).unwrap_err();
        assert_eq!(e.column, column, "{line}: {e}");
    }
    let deep = format!("00001 # {}1{}", "(".repeat(40), ")".repeat(40));
    assert!(parse_response(&deep).is_err());
    assert!(parse_response(&"0".repeat(MAX_LINE + 1)).is_err());
}

#[test]
fn an_error_without_its_location_field_is_read_with_none() {
    let r = parse_response("00003 ! Error(2, 1009, \"Air pressure out of range\")").unwrap();
    let ResponseKind::Error(e) = r.kind else {
        panic!("{r:?}")
    };
    assert_eq!((e.severity, e.code), (2, 1009));
    assert_eq!(e.text, "Air pressure out of range");
    assert!(e.location.is_empty());
    assert!(parse_response("00003 ! Error(2, 1009)").is_err());
    assert!(parse_response("00003 ! Error(2, 1009, a, b, c)").is_err());
}

#[test]
fn commands_format_and_parse_back() {
    let c = Command::with(
        "PtMeas",
        vec![
            Item::num_call("X", 1.33),
            Item::num_call("Y", -26.0),
            Item::num_call("Z", 30.998),
            Item::call(
                "IJK",
                vec![Item::Number(0.0), Item::Number(0.0), Item::Number(1.0)],
            ),
        ],
    );
    let line = c.line(Tag::Command(80));
    assert_eq!(
        line,
        "00080 PtMeas(X(1.33), Y(-26), Z(30.998), IJK(0, 0, 1))"
    );
    assert_eq!(parse_command(&line).unwrap(), (Tag::Command(80), c));
    let (tag, c) = parse_command("E0011 OnMoveReportE(Time(0.5), X(), Y(), Z())").unwrap();
    assert_eq!(tag, Tag::Event(11));
    assert!(c.is_event());
    assert_eq!(
        parse_command("00007 ChangeTool(\"Probe1\")")
            .unwrap()
            .1
            .args,
        vec![Item::Str("Probe1".into())]
    );
    assert!(parse_command("E0001 Home()").is_err());
    assert!(parse_command("00001 Home() Home()").is_err());
    assert!(parse_command("00001 Tool.Name()").is_err());
}
