//! Probed CMM features of simulated poses: what a CMM program would report for the base and
//! platform plates of a robot mounted on its side, so the whole chain from features to
//! identified parameters can be tested against a known truth.

use std::fmt::Write as _;

use nalgebra::{Matrix4, Vector3, Vector4};

use crate::cmm::probing::ProbeSetup;
use crate::cmm::{Feature, Geometry, Role};
use crate::measurement::Measurement;

fn transform(m: &Matrix4<f64>, p: Vector3<f64>) -> Vector3<f64> {
    (m * Vector4::new(p.x, p.y, p.z, 1.0)).xyz()
}

/// Features of the base (once, `pose` = None) and of every measurement's platform, labelled
/// with the role names (the features CSV convention), as the CMM program of `setup` would
/// report them: the same plates, radii and holes that `hexcal measure` probes live. The
/// features are exact; the measurements carry the CMM's noise already.
pub fn probe(data: &[Measurement], setup: &ProbeSetup) -> Vec<Feature> {
    let mut out = Vec::new();
    let plate = |out: &mut Vec<Feature>,
                 mcs_from_plate: &Matrix4<f64>,
                 pose: Option<String>,
                 roles: [Role; 3],
                 radius: f64,
                 marker: f64| {
        for k in 0..4 {
            let a = std::f64::consts::TAU * (k as f64 + 0.125) / 4.0;
            let p = transform(
                mcs_from_plate,
                Vector3::new(radius * a.cos(), radius * a.sin(), 0.0),
            );
            out.push(Feature {
                label: roles[0].name().into(),
                pose: pose.clone(),
                geometry: Geometry::Point(p),
                source: "simulated".into(),
            });
        }
        let axis = (mcs_from_plate.fixed_view::<3, 1>(0, 2)).into_owned();
        for (role, at) in [
            (roles[1], Vector3::zeros()),
            (roles[2], Vector3::new(0.0, marker, 0.0)),
        ] {
            out.push(Feature {
                label: role.name().into(),
                pose: pose.clone(),
                geometry: Geometry::Circle {
                    center: transform(mcs_from_plate, at),
                    normal: Some(axis),
                    diameter: Some(setup.hole_diameter_mm),
                },
                source: "simulated".into(),
            });
        }
    };
    let mcs_from_base = setup.mcs_from_base();
    plate(
        &mut out,
        &mcs_from_base,
        None,
        [Role::BasePlane, Role::BaseCenter, Role::BaseMarker],
        setup.base_points_radius_mm,
        setup.base_marker_mm,
    );
    for m in data {
        let mut bp = Matrix4::identity();
        bp.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&m.measured.rotation());
        bp.fixed_view_mut::<3, 1>(0, 3)
            .copy_from(&m.measured.position);
        plate(
            &mut out,
            &(mcs_from_base * bp),
            Some(m.id.to_string()),
            [
                Role::PlatformPlane,
                Role::PlatformCenter,
                Role::PlatformMarker,
            ],
            setup.platform_points_radius_mm,
            setup.platform_marker_mm,
        );
    }
    out
}

/// Site-specific labels for the DMIS export, and the label map that reads them back.
pub fn site_label(f: &Feature, index_in_role: usize) -> String {
    let pose = f.pose.as_deref().unwrap_or("");
    match Role::parse(&f.label) {
        Some(Role::BasePlane) => format!("GRUND_EBENE_P{}", index_in_role + 1),
        Some(Role::BaseCenter) => "GRUND_MITTE".into(),
        Some(Role::BaseMarker) => "GRUND_MARKE".into(),
        Some(Role::PlatformPlane) => format!("PL{pose}_EBENE_P{}", index_in_role + 1),
        Some(Role::PlatformCenter) => format!("PL{pose}_MITTE"),
        Some(Role::PlatformMarker) => format!("PL{pose}_MARKE"),
        None => f.label.clone(),
    }
}

pub const SITE_LABEL_MAP: &str =
    "# Labels of the simulated DMIS export (hexcal simulate --features)
base_plane = \"GRUND_EBENE_P*\"
base_center = \"GRUND_MITTE\"
base_marker = \"GRUND_MARKE\"
platform_plane = \"PL{pose}_EBENE_P*\"
platform_center = \"PL{pose}_MITTE\"
platform_marker = \"PL{pose}_MARKE\"
";

/// DMIS output of `features` in mm or inch, with site-specific labels.
pub fn to_dmis(features: &[Feature], inch: bool) -> String {
    let scale = if inch { 1.0 / 25.4 } else { 1.0 };
    let mut s = String::new();
    let _ = writeln!(s, "$$ simulated by hexcal {}", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(s, "FILNAM/'HEXCAL SIMULATED CMM OUTPUT'");
    let _ = writeln!(s, "UNITS/{}, ANGDEC", if inch { "INCH" } else { "MM" });
    let _ = writeln!(s, "D(MCS) = DATSET/MCS");
    let mut counts: std::collections::HashMap<(String, Option<String>), usize> = Default::default();
    for f in features {
        let c = counts.entry((f.label.clone(), f.pose.clone())).or_default();
        let label = site_label(f, *c);
        *c += 1;
        let p = f.geometry.location() * scale;
        match f.geometry {
            Geometry::Point(_) => {
                let _ = writeln!(
                    s,
                    "FA({label}) = FEAT/POINT, CART, {}, {}, {}, 0, 0, 1",
                    p.x, p.y, p.z
                );
            }
            Geometry::Plane { normal, .. } => {
                let _ = writeln!(
                    s,
                    "FA({label}) = FEAT/PLANE, CART, {}, {}, {}, {}, {}, {}",
                    p.x, p.y, p.z, normal.x, normal.y, normal.z
                );
            }
            Geometry::Circle {
                normal, diameter, ..
            } => {
                let n = normal.unwrap_or_else(Vector3::z);
                // Split over two lines, as CMM software does with long statements.
                let _ = writeln!(
                    s,
                    "FA({label}) = FEAT/CIRCLE, INNER, CART, {}, {}, {}, $\n    {}, {}, {}, {}",
                    p.x,
                    p.y,
                    p.z,
                    n.x,
                    n.y,
                    n.z,
                    diameter.unwrap_or(4.0) * scale
                );
            }
        }
    }
    s.push_str("ENDFIL\n");
    s
}

/// QIF 3 results (ISO 23952) of `features` in mm or inch, with the same site labels as
/// [`to_dmis`]: one feature item and one actual per probed feature, so that the two exports
/// of one run give the same frames. Numbers are written to round-trip.
pub fn to_qif(features: &[Feature], inch: bool) -> String {
    let scale = if inch { 1.0 / 25.4 } else { 1.0 };
    let (unit, factor) = if inch {
        ("inch", "0.0254")
    } else {
        ("mm", "0.001")
    };
    let mut counts: std::collections::HashMap<(String, Option<String>), usize> = Default::default();
    let labels: Vec<String> = features
        .iter()
        .map(|f| {
            let c = counts.entry((f.label.clone(), f.pose.clone())).or_default();
            let label = site_label(f, *c);
            *c += 1;
            label
        })
        .collect();
    let kind = |g: &Geometry| match g {
        Geometry::Point(_) => "Point",
        Geometry::Plane { .. } => "Plane",
        Geometry::Circle { .. } => "Circle",
    };
    let v3 = |v: &Vector3<f64>| format!("{} {} {}", v.x, v.y, v.z);
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<QIFDocument xmlns=\"http://qifstandards.org/xsd/qif3\" versionQIF=\"3.0.0\" idMax=\"{}\">",
        2 * features.len()
    );
    let _ = writeln!(
        s,
        "  <Header><Application><Name>hexcal {} (simulated CMM output)</Name></Application></Header>",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        s,
        "  <FileUnits><PrimaryUnits><LinearUnit><SIUnitName>meter</SIUnitName><UnitName>{unit}</UnitName><UnitConversion><Factor>{factor}</Factor></UnitConversion></LinearUnit></PrimaryUnits></FileUnits>"
    );
    s.push_str("  <Features>\n    <FeatureItems N=\"");
    let _ = writeln!(s, "{}\">", features.len());
    for (k, (f, label)) in features.iter().zip(&labels).enumerate() {
        let kind = kind(&f.geometry);
        let _ = writeln!(
            s,
            "      <{kind}FeatureItem id=\"{}\"><FeatureName>{}</FeatureName></{kind}FeatureItem>",
            k + 1,
            xml_escape(label)
        );
    }
    s.push_str("    </FeatureItems>\n  </Features>\n");
    s.push_str("  <MeasurementsResults><MeasurementResultsSet><MeasurementResults id=\"0\"><MeasuredFeatures>\n");
    let _ = writeln!(s, "    <FeatureActuals N=\"{}\">", features.len());
    for (k, f) in features.iter().enumerate() {
        let kind = kind(&f.geometry);
        let id = features.len() + k + 1;
        let p = f.geometry.location() * scale;
        let body = match &f.geometry {
            Geometry::Point(_) => format!("<Location>{}</Location>", v3(&p)),
            Geometry::Plane { normal, .. } => format!(
                "<Location>{}</Location><Normal>{}</Normal>",
                v3(&p),
                v3(normal)
            ),
            Geometry::Circle {
                normal, diameter, ..
            } => format!(
                "<Location>{}</Location><Normal>{}</Normal><Diameter>{}</Diameter>",
                v3(&p),
                v3(&normal.unwrap_or_else(Vector3::z)),
                diameter.unwrap_or(4.0) * scale
            ),
        };
        let _ = writeln!(
            s,
            "      <{kind}FeatureActual id=\"{id}\"><FeatureItemId>{}</FeatureItemId>{body}</{kind}FeatureActual>",
            k + 1
        );
    }
    s.push_str("    </FeatureActuals>\n  </MeasuredFeatures></MeasurementResults></MeasurementResultsSet></MeasurementsResults>\n</QIFDocument>\n");
    s
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
