//! QIF results files (ISO 23952, QIF 2 and QIF 3; docs/FORMATS.md, "CMM features"): the feature
//! actuals a hexapod's frames are built from. Read as a stream of XML events (quick-xml), so a
//! results file of any size is never held whole: only the feature items' names, the actuals
//! and the element being read are kept.
//!
//! What is read: `PlaneFeatureActual` (its `MeasurePoint`s as probed points, and the file's
//! fitted location and normal), `CircleFeatureActual` (centre, normal, diameter),
//! `PointFeatureActual`, and the axis point of `CylinderFeatureActual` and the centre of
//! `SphereFeatureActual`; each labelled by the `FeatureName` of the `FeatureItem` its
//! `FeatureItemId` points to; lengths converted from `FileUnits` (a known unit name, or the
//! unit's `UnitConversion` factor to metres). Namespaces are ignored, so QIF 2 and QIF 3 read
//! alike. Other feature and characteristic actuals are counted, with their lines.

use std::collections::HashMap;
use std::io::BufRead;
use std::path::Path;

use nalgebra::Vector3;
use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};

use super::file::{FeatureFile, FeatureFormat};
use crate::cmm::{Feature, Geometry};
use crate::io::error::FileError;
use crate::io::text::open_text;

const WHAT: &str = "a QIF results file (XML)";

/// Whether `head` (the first bytes of a file) looks like XML: QIF is the one XML format
/// hexcal reads.
pub fn looks_like_xml(head: &[u8]) -> bool {
    let head = head.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(head);
    let start = head.iter().position(|b| !b.is_ascii_whitespace());
    start.is_some_and(|i| head[i] == b'<')
}

/// Reads a QIF results file, streaming.
pub fn read_qif(path: &Path) -> Result<FeatureFile, FileError> {
    qif_from_reader(open_text(path, WHAT)?, path)
}

/// [`read_qif`] on text in memory; `path` names it in messages.
pub fn parse_qif(text: &str, path: &Path) -> Result<FeatureFile, FileError> {
    qif_from_reader(text.as_bytes(), path)
}

/// The feature kinds read, by the local name of their actual.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Plane,
    Circle,
    Point,
    Cylinder,
    Sphere,
}

impl Kind {
    fn of_actual(name: &[u8]) -> Option<Kind> {
        Some(match name {
            b"PlaneFeatureActual" => Kind::Plane,
            b"CircleFeatureActual" => Kind::Circle,
            b"PointFeatureActual" => Kind::Point,
            b"CylinderFeatureActual" => Kind::Cylinder,
            b"SphereFeatureActual" => Kind::Sphere,
            _ => return None,
        })
    }

    fn element(self) -> &'static str {
        match self {
            Kind::Plane => "PlaneFeatureActual",
            Kind::Circle => "CircleFeatureActual",
            Kind::Point => "PointFeatureActual",
            Kind::Cylinder => "CylinderFeatureActual",
            Kind::Sphere => "SphereFeatureActual",
        }
    }
}

/// An actual as read, in the file's length unit.
#[derive(Debug)]
struct Actual {
    kind: Kind,
    id: String,
    line: usize,
    item: Option<String>,
    location: Option<Vector3<f64>>,
    normal: Option<Vector3<f64>>,
    diameter: Option<f64>,
    points: Vec<(usize, Vector3<f64>)>,
}

/// The leaf elements whose text is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Leaf {
    FeatureName,
    FeatureItemId,
    Location,
    Normal,
    Diameter,
    AxisPoint,
    Direction,
    MeasuredPoint,
    UnitName,
    Factor,
}

impl Leaf {
    fn name(self) -> &'static str {
        match self {
            Leaf::FeatureName => "FeatureName",
            Leaf::FeatureItemId => "FeatureItemId",
            Leaf::Location => "Location",
            Leaf::Normal => "Normal",
            Leaf::Diameter => "Diameter",
            Leaf::AxisPoint => "AxisPoint",
            Leaf::Direction => "Direction",
            Leaf::MeasuredPoint => "Point",
            Leaf::UnitName => "UnitName",
            Leaf::Factor => "Factor",
        }
    }
}

/// mm per unit of a length unit named in `FileUnits`, when the name is enough.
fn known_unit(name: &str) -> Option<f64> {
    Some(match name.trim().to_ascii_lowercase().as_str() {
        "mm" | "millimeter" | "millimetre" | "millimeters" | "millimetres" => 1.0,
        "inch" | "in" | "inches" => 25.4,
        "m" | "meter" | "metre" | "meters" | "metres" => 1000.0,
        "cm" | "centimeter" | "centimetre" => 10.0,
        "µm" | "um" | "micron" | "microns" | "micrometer" | "micrometre" => 1e-3,
        "ft" | "foot" | "feet" => 304.8,
        _ => return None,
    })
}

/// The file read in four steps: the events scanned into items, actuals and units
/// ([`Scan`]), the length unit settled, the actuals turned into features in mm, and each
/// feature checked finite.
fn qif_from_reader<R: BufRead>(input: R, path: &Path) -> Result<FeatureFile, FileError> {
    let scan = Scan::read(input, path)?;
    let scale = length_scale(&scan.unit_name, scan.unit_factor, path)?;
    let features = features_of(scan.actuals, &scan.items, scale, path)?;
    check_finite(&features, path)?;
    if features.is_empty() {
        return Err(FileError::new(
            path,
            "no plane, circle, point, cylinder or sphere feature actuals in this QIF file",
        ));
    }
    Ok(FeatureFile {
        format: FeatureFormat::Qif,
        features,
        skipped: scan.skipped,
    })
}

/// What the event stream leaves: the feature items' names by id, the actuals in the file's
/// length unit, the actuals not read (with their lines) and the length unit as given; while
/// reading, the open elements and the leaf whose text is being gathered.
struct Scan<'p> {
    path: &'p Path,
    stack: Vec<Vec<u8>>,
    root_seen: bool,
    items: HashMap<String, String>,
    item: OpenItem,
    actual: Option<Actual>,
    actuals: Vec<Actual>,
    skipped: Vec<(usize, String)>,
    leaf: Option<(Leaf, usize)>,
    text: String,
    unit_name: UnitNameRead,
    unit_factor: UnitFactorRead,
}

impl<'p> Scan<'p> {
    fn err(&self, line: usize, m: String) -> FileError {
        FileError::new(self.path, m).at_line(line)
    }

    /// Every event of `input`, then the checks that the document was one and is whole.
    fn read<R: BufRead>(input: R, path: &'p Path) -> Result<Self, FileError> {
        let mut s = Scan {
            path,
            stack: Vec::new(),
            root_seen: false,
            items: HashMap::new(),
            item: None,
            actual: None,
            actuals: Vec::new(),
            skipped: Vec::new(),
            leaf: None,
            text: String::new(),
            unit_name: None,
            unit_factor: None,
        };
        let mut reader = Reader::from_reader(input);
        let mut buf = Vec::new();
        // Line of the next event: the newlines of every event so far (white space between
        // tags is a text event, so all bytes pass through one).
        let mut line = 1usize;
        loop {
            let event = reader
                .read_event_into(&mut buf)
                .map_err(|e| s.err(line, format!("not well-formed XML ({e}), expected {WHAT}")))?;
            let at = line;
            line += event.iter().filter(|&&b| b == b'\n').count();
            match event {
                Event::Start(ref e) => s.start(e, false, at)?,
                Event::Empty(ref e) => s.start(e, true, at)?,
                Event::Text(ref t) if s.leaf.is_some() => {
                    let t = t
                        .decode()
                        .map_err(|e| s.err(at, format!("text that is not UTF-8 ({e})")))?;
                    s.text.push_str(&t);
                }
                Event::CData(ref t) if s.leaf.is_some() => {
                    s.text.push_str(&String::from_utf8_lossy(t));
                }
                Event::GeneralRef(ref r) if s.leaf.is_some() => {
                    let name = String::from_utf8_lossy(r).into_owned();
                    let resolved = resolve_entity(&name)
                        .ok_or_else(|| s.err(at, format!("unknown entity '&{name};'")))?;
                    s.text.push_str(&resolved);
                }
                Event::End(ref e) => s.end(e.local_name().as_ref(), at)?,
                Event::Eof => break,
                _ => {}
            }
            buf.clear();
        }
        if !s.root_seen {
            return Err(s.err(1, format!("the file has no XML element, expected {WHAT}")));
        }
        if let Some(open) = s.stack.last() {
            return Err(s.err(
                line,
                format!(
                    "the file ends inside <{}>: it is cut short",
                    String::from_utf8_lossy(open)
                ),
            ));
        }
        Ok(s)
    }

    /// An element opens (or, `empty`, opens and closes): an item, an actual, a skipped
    /// actual or a leaf whose text is read.
    fn start(&mut self, e: &BytesStart<'_>, empty: bool, at: usize) -> Result<(), FileError> {
        let name = e.local_name().as_ref().to_vec();
        if !self.root_seen {
            if name != b"QIFDocument" {
                return Err(self.err(
                    at,
                    format!(
                        "the root element is <{}>, expected <QIFDocument> of {WHAT}",
                        String::from_utf8_lossy(&name)
                    ),
                ));
            }
            self.root_seen = true;
        }
        let id = || {
            e.try_get_attribute("id").ok().flatten().and_then(|a| {
                a.normalized_value(quick_xml::XmlVersion::Implicit1_0)
                    .ok()
                    .map(|v| v.trim().to_string())
            })
        };
        if name.ends_with(b"FeatureItem") && self.actual.is_none() {
            if let Some(id) = id() {
                self.item = Some((id, None));
            }
        } else if let Some(kind) = Kind::of_actual(&name) {
            self.actual = Some(Actual {
                kind,
                id: id().unwrap_or_default(),
                line: at,
                item: None,
                location: None,
                normal: None,
                diameter: None,
                points: Vec::new(),
            });
        } else if (name.ends_with(b"FeatureActual") || name.ends_with(b"CharacteristicActual"))
            && self.actual.is_none()
        {
            self.skipped
                .push((at, String::from_utf8_lossy(&name).into_owned()));
        }
        self.leaf = self.leaf_of(&name).map(|l| (l, at));
        self.text.clear();
        if empty {
            // An empty leaf has no text: read as such at once.
            self.finish_leaf("")?;
            self.close(&name);
        } else {
            self.stack.push(name);
        }
        Ok(())
    }

    /// Which leaf an element opening here is, if its text is read.
    fn leaf_of(&self, name: &[u8]) -> Option<Leaf> {
        let parent = self.stack.last().map(Vec::as_slice);
        let in_actual = self.actual.is_some();
        let in_linear_unit = self.stack.iter().any(|n| n.as_slice() == b"FileUnits")
            && self.stack.iter().any(|n| n.as_slice() == b"LinearUnit");
        match name {
            b"FeatureName" if self.item.is_some() => Some(Leaf::FeatureName),
            b"FeatureItemId" if in_actual => Some(Leaf::FeatureItemId),
            b"Location" if in_actual => Some(Leaf::Location),
            b"Normal" if in_actual => Some(Leaf::Normal),
            b"Diameter" if in_actual => Some(Leaf::Diameter),
            b"AxisPoint" if in_actual => Some(Leaf::AxisPoint),
            b"Direction" if in_actual && parent == Some(b"Axis") => Some(Leaf::Direction),
            b"Point" if in_actual && parent == Some(b"MeasurePoint") => Some(Leaf::MeasuredPoint),
            b"UnitName" if in_linear_unit => Some(Leaf::UnitName),
            b"Factor" if in_linear_unit => Some(Leaf::Factor),
            _ => None,
        }
    }

    /// An element closes: it must be the open one; its leaf's text is read.
    fn end(&mut self, name: &[u8], at: usize) -> Result<(), FileError> {
        if self.stack.last().map(Vec::as_slice) != Some(name) {
            return Err(self.err(
                at,
                format!(
                    "</{}> closes an element that is not open",
                    String::from_utf8_lossy(name)
                ),
            ));
        }
        let text = std::mem::take(&mut self.text);
        self.finish_leaf(&text)?;
        self.text = text;
        self.stack.pop();
        self.close(name);
        Ok(())
    }

    /// The open leaf, if any, read from `text`.
    fn finish_leaf(&mut self, text: &str) -> Result<(), FileError> {
        match self.leaf.take() {
            Some((l, at)) => finish_leaf(
                l,
                at,
                text,
                (&mut self.item, &mut self.actual),
                (&mut self.unit_name, &mut self.unit_factor),
                self.path,
            ),
            None => Ok(()),
        }
    }

    /// The end of an element: an item's name or an actual is complete.
    fn close(&mut self, name: &[u8]) {
        let item = if name.ends_with(b"FeatureItem") && self.actual.is_none() {
            self.item.take()
        } else {
            None
        };
        if let Some((id, label)) = item {
            let label = label.unwrap_or_else(|| format!("{} {id}", String::from_utf8_lossy(name)));
            self.items.insert(id, label);
        } else if Kind::of_actual(name).is_some()
            && let Some(a) = self.actual.take()
        {
            self.actuals.push(a);
        }
    }
}

/// mm per unit of the file's length unit: a known `UnitName`, else the `UnitConversion`
/// factor to metres, else QIF's default, the millimetre.
fn length_scale(
    unit_name: &UnitNameRead,
    unit_factor: UnitFactorRead,
    path: &Path,
) -> Result<f64, FileError> {
    let err = |line: usize, m: String| FileError::new(path, m).at_line(line);
    Ok(match (unit_name, unit_factor) {
        (Some((n, _)), _) if known_unit(n).is_some() => known_unit(n).unwrap_or(1.0),
        (_, Some((f, at))) => {
            if !(f > 0.0 && f.is_finite()) {
                return Err(err(
                    at,
                    format!(
                        "the length unit's UnitConversion Factor is {f}, expected a positive number of metres"
                    ),
                ));
            }
            f * 1000.0
        }
        (Some((n, at)), None) => {
            return Err(err(
                *at,
                format!(
                    "unknown length unit '{n}' in FileUnits and no UnitConversion Factor to convert it, expected mm, inch, m, cm or µm"
                ),
            ));
        }
        // QIF's default length unit is the millimetre.
        (None, None) => 1.0,
    })
}

/// The actuals as features in mm, each labelled by its feature item's name.
fn features_of(
    actuals: Vec<Actual>,
    items: &HashMap<String, String>,
    scale: f64,
    path: &Path,
) -> Result<Vec<Feature>, FileError> {
    let err = |line: usize, m: String| FileError::new(path, m).at_line(line);
    let mut features = Vec::new();
    for a in actuals {
        let element = a.kind.element();
        let at = |what: &str| format!("<{element} id=\"{}\">{what}", a.id);
        let Some(item_id) = &a.item else {
            return Err(err(
                a.line,
                format!("{}: no FeatureItemId, so no name for it", at("")),
            ));
        };
        let Some(label) = items.get(item_id) else {
            return Err(err(
                a.line,
                format!(
                    "{}: its FeatureItemId {item_id} names no feature item in the file",
                    at("")
                ),
            ));
        };
        let source = |line: usize| format!("{}:{line}", path.display());
        let need = |v: Option<Vector3<f64>>, what: &str| {
            v.ok_or_else(|| err(a.line, format!("{}: no {what}", at(""))))
        };
        let mm = |v: Vector3<f64>| v * scale;
        match a.kind {
            Kind::Plane => {
                // The probed points and the file's own fit: frames fit the points when there
                // are 3 or more, else take the fit.
                match (a.location, a.normal) {
                    (Some(p), Some(n)) => features.push(Feature {
                        label: label.clone(),
                        pose: None,
                        geometry: Geometry::Plane {
                            point: mm(p),
                            normal: n,
                        },
                        source: source(a.line),
                    }),
                    _ if a.points.len() >= 3 => {}
                    _ => {
                        return Err(err(
                            a.line,
                            format!(
                                "{}: a plane needs 3 or more MeasurePoints or a fitted Location and Normal, found {} point(s) and no fit",
                                at(""),
                                a.points.len()
                            ),
                        ));
                    }
                }
                for (l, p) in &a.points {
                    features.push(Feature {
                        label: label.clone(),
                        pose: None,
                        geometry: Geometry::Point(mm(*p)),
                        source: source(*l),
                    });
                }
            }
            Kind::Circle | Kind::Cylinder | Kind::Sphere => {
                let what = if a.kind == Kind::Cylinder {
                    "Axis/AxisPoint"
                } else {
                    "Location"
                };
                features.push(Feature {
                    label: label.clone(),
                    pose: None,
                    geometry: Geometry::Circle {
                        center: mm(need(a.location, what)?),
                        normal: a.normal,
                        diameter: a.diameter.map(|d| d * scale),
                    },
                    source: source(a.line),
                });
            }
            Kind::Point => features.push(Feature {
                label: label.clone(),
                pose: None,
                geometry: Geometry::Point(mm(need(a.location, "Location")?)),
                source: source(a.line),
            }),
        }
    }
    Ok(features)
}

/// Refuses a feature a unit conversion took out of range, naming it.
fn check_finite(features: &[Feature], path: &Path) -> Result<(), FileError> {
    for f in features {
        let ok = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        let finite = match &f.geometry {
            Geometry::Point(p) => ok(p),
            Geometry::Plane { point, normal } => ok(point) && ok(normal),
            Geometry::Circle {
                center, diameter, ..
            } => ok(center) && diameter.is_none_or(f64::is_finite),
        };
        if !finite {
            return Err(FileError::new(
                path,
                format!(
                    "feature '{}' ({}) is out of range once converted to mm",
                    f.label, f.source
                ),
            ));
        }
    }
    Ok(())
}

/// A feature item being read: its id and, once read, its name.
type OpenItem = Option<(String, Option<String>)>;
/// The length unit's name as read, with its line.
type UnitNameRead = Option<(String, usize)>;
/// The length unit's conversion factor to metres as read, with its line.
type UnitFactorRead = Option<(f64, usize)>;

/// Reads the text of a finished leaf into the item, the actual or the units.
fn finish_leaf(
    leaf: Leaf,
    at: usize,
    text: &str,
    (item, actual): (&mut OpenItem, &mut Option<Actual>),
    (unit_name, unit_factor): (&mut UnitNameRead, &mut UnitFactorRead),
    path: &Path,
) -> Result<(), FileError> {
    let err = |m: String| FileError::new(path, m).at_line(at);
    let numbers = |n: usize| -> Result<Vec<f64>, FileError> {
        let v: Vec<&str> = text.split_whitespace().collect();
        if v.len() != n {
            return Err(err(format!(
                "<{}>: expected {n} number(s), found '{}'",
                leaf.name(),
                text.trim()
            )));
        }
        v.iter()
            .map(|s| {
                s.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        err(format!(
                            "<{}>: expected a finite number, found '{s}'",
                            leaf.name()
                        ))
                    })
            })
            .collect()
    };
    let vec3 = || numbers(3).map(|v| Vector3::new(v[0], v[1], v[2]));
    match leaf {
        Leaf::FeatureName => {
            if let Some((_, name)) = item {
                *name = Some(text.trim().to_string());
            }
        }
        Leaf::UnitName => *unit_name = Some((text.trim().to_string(), at)),
        Leaf::Factor => *unit_factor = Some((numbers(1)?[0], at)),
        _ => {
            let Some(a) = actual else { return Ok(()) };
            match leaf {
                Leaf::FeatureItemId => a.item = Some(text.trim().to_string()),
                Leaf::Location | Leaf::AxisPoint => a.location = Some(vec3()?),
                Leaf::Normal | Leaf::Direction => a.normal = Some(vec3()?),
                Leaf::Diameter => a.diameter = Some(numbers(1)?[0]),
                Leaf::MeasuredPoint => a.points.push((at, vec3()?)),
                Leaf::FeatureName | Leaf::UnitName | Leaf::Factor => {}
            }
        }
    }
    Ok(())
}

/// The five predefined XML entities and character references.
fn resolve_entity(name: &str) -> Option<String> {
    Some(match name {
        "amp" => "&".into(),
        "lt" => "<".into(),
        "gt" => ">".into(),
        "quot" => "\"".into(),
        "apos" => "'".into(),
        _ => {
            let code = if let Some(hex) = name.strip_prefix("#x") {
                u32::from_str_radix(hex, 16).ok()?
            } else {
                name.strip_prefix('#')?.parse().ok()?
            };
            char::from_u32(code)?.to_string()
        }
    })
}
