//! QIF results (ISO 23952) read as a user's CMM software writes them: the real QIF 2 export
//! in `tests/fixtures/cmm/` with every feature's values as its file has them, DATUMA's plane
//! fitted from its probed points against the file's own fit, units converted, and each kind
//! of bad input one message naming the file, the line and the element.

use std::path::Path;

use hexcal::cmm::{Feature, Geometry};
use hexcal::io::features::{FeatureFormat, parse_features, read_features};

const SAMPLE: &str = "tests/fixtures/cmm/qif-community-pts-sample.qif";

fn sample() -> String {
    std::fs::read_to_string(SAMPLE).unwrap()
}

fn labelled<'a>(features: &'a [Feature], label: &str) -> Vec<&'a Feature> {
    features.iter().filter(|f| f.label == label).collect()
}

#[test]
fn the_real_export_reads_with_every_feature_as_in_its_file() {
    let file = read_features(Path::new(SAMPLE)).unwrap();
    assert_eq!(file.format, FeatureFormat::Qif);
    let f = &file.features;
    // DATUMA: the file's fit and its 8 probed points.
    let a = labelled(f, "DATUMA");
    assert_eq!(a.len(), 9);
    let Geometry::Plane { point, normal } = a[0].geometry else {
        panic!("DATUMA's fit first: {:?}", a[0]);
    };
    assert_eq!(
        [point.x, point.y, point.z],
        [-13.5827292211362, 25.6040660831925, 2.5028252343603]
    );
    assert_eq!(normal.z, 0.999999999856649);
    let Geometry::Point(p1) = a[1].geometry else {
        panic!("{:?}", a[1])
    };
    assert_eq!(
        [p1.x, p1.y, p1.z],
        [-43.73170020597, 49.51823501394, 2.50038872433]
    );
    assert!(a[1].source.ends_with(":956"), "{}", a[1].source);
    // Its plane, fitted from the points, agrees with the file's own fit.
    let refs: Vec<&Feature> = a.to_vec();
    let fit = hexcal::cmm::fit_plane(hexcal::cmm::Role::BasePlane, &refs).unwrap();
    assert_eq!(
        fit.points, 8,
        "fitted from the probed points, not the file's fit"
    );
    let angle = fit.normal.angle(&normal);
    assert!(angle < 1e-3, "normal {angle} rad from the file's");
    // The file's fit sits 3 µm off the least-squares plane of its points (another fit
    // criterion); the normals agree to 0.2 mrad.
    let offset = (fit.point - point).dot(&normal).abs();
    assert!(offset < 0.005, "planes {offset} mm apart");
    // The circles with their diameters, the cylinder by its axis point, the points.
    let Geometry::Circle {
        center, diameter, ..
    } = labelled(f, "DATUMB")[0].geometry
    else {
        panic!()
    };
    assert_eq!(center.z, -1.8349785989251);
    assert_eq!(diameter, Some(12.091594352525));
    let circles = f
        .iter()
        .filter(|f| matches!(f.geometry, Geometry::Circle { .. }))
        .count();
    assert_eq!(circles, 4, "three circles and the cylinder");
    let Geometry::Point(p) = labelled(f, "POINT1")[0].geometry else {
        panic!()
    };
    assert_eq!(p.x, -51.726518705386);
    // CPLANE is a fit only, no points.
    assert_eq!(labelled(f, "CPLANE").len(), 1);
    // The lines and the characteristics are counted, with their lines.
    assert_eq!(
        file.skipped
            .iter()
            .filter(|(_, s)| s == "LineFeatureActual")
            .count(),
        2
    );
    assert!(
        file.skipped
            .iter()
            .any(|(l, s)| *l == 4506 && s == "FlatnessCharacteristicActual")
    );
}

/// The sample with its length unit replaced.
fn with_unit(unit: &str, factor: Option<&str>) -> String {
    let s = sample();
    let old = "<UnitName>mm</UnitName>\n        <UnitConversion>\n          <Factor>0.001</Factor>\n        </UnitConversion>";
    assert!(s.contains(old));
    let new = match factor {
        Some(f) => format!(
            "<UnitName>{unit}</UnitName>\n        <UnitConversion>\n          <Factor>{f}</Factor>\n        </UnitConversion>"
        ),
        None => format!("<UnitName>{unit}</UnitName>"),
    };
    s.replace(old, &new)
}

fn location(text: &str, label: &str) -> nalgebra::Vector3<f64> {
    let file = parse_features(text, Path::new("x.qif")).unwrap();
    labelled(&file.features, label)[0].geometry.location()
}

#[test]
fn lengths_are_converted_from_the_file_units() {
    let mm = location(&sample(), "POINT1");
    let inch = location(&with_unit("inch", Some("0.0254")), "POINT1");
    assert!((inch - mm * 25.4).amax() < 1e-12);
    // A unit known only by its factor to metres.
    let odd = location(&with_unit("tenth", Some("0.0001")), "POINT1");
    assert!((odd - mm * 0.1).amax() < 1e-12);
    let err = parse_features(&with_unit("furlong", None), Path::new("x.qif")).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.starts_with("x.qif:49:") && msg.contains("furlong"),
        "{msg}"
    );
}

fn error(text: &str) -> String {
    parse_features(text, Path::new("bad.qif"))
        .unwrap_err()
        .to_string()
}

/// `bad.qif:LINE: …`: the file and a line number first.
fn at_a_line(m: &str) -> bool {
    m.strip_prefix("bad.qif:")
        .and_then(|r| r.split(':').next())
        .is_some_and(|n| n.parse::<usize>().is_ok())
}

#[test]
fn bad_input_is_one_message_with_the_file_line_and_element() {
    let s = sample();
    // Cut short.
    let cut = &s[..s.len() / 2];
    let m = error(cut);
    assert!(at_a_line(&m) && m.contains("cut short"), "{m}");
    // Malformed: a tag closed by another.
    let m = error(&s.replacen("</Location>", "</Locaton>", 1));
    assert!(at_a_line(&m) && m.contains("XML"), "{m}");
    // An actual whose item is not in the file.
    let m = error(&s.replacen(
        "<FeatureItemId>9</FeatureItemId>",
        "<FeatureItemId>999</FeatureItemId>",
        1,
    ));
    assert!(m.contains("PlaneFeatureActual") && m.contains("999"), "{m}");
    assert!(m.starts_with("bad.qif:953:"), "the actual's line: {m}");
    // A plane with fewer than 3 points and no fit.
    let start = s.find("<PlaneFeatureActual id=\"833\">").unwrap();
    let end = s[start..].find("</PlaneFeatureActual>").unwrap() + start;
    let bare = format!(
        "{}<PlaneFeatureActual id=\"833\"><FeatureItemId>832</FeatureItemId>{}",
        &s[..start],
        &s[end..]
    );
    let m = error(&bare);
    assert!(
        at_a_line(&m) && m.contains("PlaneFeatureActual") && m.contains("3 or more"),
        "{m}"
    );
    // A number that is not one.
    let m = error(&s.replacen(
        "<Diameter>12.091594352525</Diameter>",
        "<Diameter>twelve</Diameter>",
        1,
    ));
    assert!(
        at_a_line(&m) && m.contains("Diameter") && m.contains("twelve"),
        "{m}"
    );
    // Another XML document.
    let m = error("<?xml version=\"1.0\"?><svg></svg>");
    assert!(m.contains("QIFDocument"), "{m}");
}

#[test]
fn the_fuzz_sample_reads() {
    // The small QIF 3 file the fuzzer mutates must itself be valid, or the fuzzing only
    // tries error paths.
    let text = include_str!("fuzz_parsers.rs");
    let start = text.find("r#\"<?xml").unwrap() + 3;
    let end = text[start..].find("\"#;").unwrap() + start;
    let file = parse_features(&text[start..end], Path::new("f.qif")).unwrap();
    assert_eq!(file.features.len(), 1 + 3 + 1 + 1 + 1);
    assert!(
        labelled(&file.features, "PL1_MITTE & A").len() == 1,
        "entities resolved"
    );
    let Geometry::Circle { diameter, .. } = labelled(&file.features, "C")[0].geometry else {
        panic!()
    };
    assert!((diameter.unwrap() - 25.4).abs() < 1e-12, "inches");
    assert_eq!(file.skipped.len(), 1);
}

/// The numbers of every `<tag>` inside the file's feature actuals of the kinds read.
fn actual_values(text: &str, tag: &str) -> Vec<[f64; 3]> {
    let open = format!("<{tag}>");
    let close = format!("</{tag}>");
    let start = text.find("<FeatureActuals").unwrap();
    let end = text.find("</FeatureActuals>").unwrap();
    let mut out = Vec::new();
    let mut rest = &text[start..end];
    let mut kind = "";
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        for k in [
            "PlaneFeatureActual",
            "CircleFeatureActual",
            "PointFeatureActual",
            "CylinderFeatureActual",
            "LineFeatureActual",
        ] {
            if rest.starts_with(k) {
                kind = k;
            }
        }
        if rest.starts_with(&open[1..]) && kind != "LineFeatureActual" {
            let v = &rest[open.len() - 1..rest.find(&close).unwrap()];
            let n: Vec<f64> = v.split_whitespace().map(|x| x.parse().unwrap()).collect();
            out.push([n[0], n[1], n[2]]);
        }
    }
    out
}

#[test]
fn every_location_and_probed_point_of_the_file_is_read() {
    let text = sample();
    let file = parse_features(&text, Path::new("s.qif")).unwrap();
    let read: Vec<[f64; 3]> = file
        .features
        .iter()
        .map(|f| {
            let p = f.geometry.location();
            [p.x, p.y, p.z]
        })
        .collect();
    let mut want = actual_values(&text, "Location");
    want.extend(actual_values(&text, "AxisPoint"));
    // Probed points of planes only (circles' points are not features of their own).
    let planes: Vec<&str> = text.split("<PlaneFeatureActual").skip(1).collect();
    for p in &planes {
        let body = &p[..p.find("</PlaneFeatureActual>").unwrap()];
        for chunk in body.split("<Point>").skip(1) {
            let v = &chunk[..chunk.find("</Point>").unwrap()];
            let n: Vec<f64> = v.split_whitespace().map(|x| x.parse().unwrap()).collect();
            want.push([n[0], n[1], n[2]]);
        }
    }
    assert_eq!(want.len(), read.len(), "one feature per value in the file");
    for w in &want {
        assert!(
            read.contains(w),
            "{w:?} is in the file but was not read exactly"
        );
    }
}

#[test]
fn the_command_line_prints_a_qif_file_and_names_a_bad_one() {
    let exe = env!("CARGO_BIN_EXE_hexcal");
    let out = std::process::Command::new(exe)
        .args(["features", SAMPLE])
        .output()
        .unwrap();
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(stdout.lines().filter(|l| l.contains(",DATUMA,")).count(), 9);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("read 20 features") && stderr.contains("25 other statements skipped"),
        "{stderr}"
    );

    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.qif");
    std::fs::write(
        &bad,
        sample().replacen(
            "<FeatureItemId>26</FeatureItemId>",
            "<FeatureItemId>2600</FeatureItemId>",
            1,
        ),
    )
    .unwrap();
    let out = std::process::Command::new(exe)
        .arg("features")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(
        errors[0].contains("bad.qif:1000:") && errors[0].contains("2600"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty(), "nothing printed before the error");
}
