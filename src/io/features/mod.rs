//! Readers of probed CMM features (FORMATS.md, "CMM features"): the features CSV, DMIS
//! output, and the label-map TOML. Every error names the file and line; nothing panics on
//! user data. Lengths are converted to mm on the way in.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::Vector3;

use super::FileError;
use super::text::{TextLines, line_of_offset, open_text, parse_finite, read_text};
use crate::cmm::assemble::LabelMap;
use crate::cmm::{Feature, Geometry, Role};

/// The formats a features file can be in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeatureFormat {
    Csv,
    Dmis,
    /// ZEISS CALYPSO table file (`*_chr.txt`).
    Calypso,
    /// QIF results (ISO 23952, XML), read by `io::qif`.
    Qif,
}

impl FeatureFormat {
    /// The name people know the format by.
    pub fn name(self) -> &'static str {
        match self {
            FeatureFormat::Csv => "features CSV",
            FeatureFormat::Dmis => "DMIS",
            FeatureFormat::Calypso => "CALYPSO",
            FeatureFormat::Qif => "QIF",
        }
    }
}

/// Guesses the format from the content, not the name: a CALYPSO table starts with a
/// tab-separated header naming `planid` or `featureid`; DMIS has `FEAT/` statements or
/// `FILNAM/`, `UNITS/`, `DMISMN/` headers; anything else is read as a features CSV.
pub fn detect_format(text: &str) -> FeatureFormat {
    if super::qif::looks_like_xml(text.as_bytes()) {
        return FeatureFormat::Qif;
    }
    detect_format_lines(text.lines().take(SNIFF_LINES))
}

/// Lines looked at to tell the format.
const SNIFF_LINES: usize = 50;

fn detect_format_lines<'a>(lines: impl Iterator<Item = &'a str>) -> FeatureFormat {
    let mut lines = lines.filter(|l| !l.trim().is_empty()).peekable();
    let first = lines.peek().copied().unwrap_or("");
    let first_lower = first.to_ascii_lowercase();
    if first.contains('\t') && (first_lower.contains("planid") || first_lower.contains("featureid"))
    {
        return FeatureFormat::Calypso;
    }
    let dmis = lines.take(SNIFF_LINES).any(|l| {
        let u = l.to_ascii_uppercase();
        u.contains("FEAT/")
            || u.contains("FILNAM/")
            || u.contains("UNITS/")
            || u.contains("DMISMN/")
    });
    if dmis {
        FeatureFormat::Dmis
    } else {
        FeatureFormat::Csv
    }
}

/// Features read from one file.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureFile {
    pub format: FeatureFormat,
    pub features: Vec<Feature>,
    /// Statements that are not feature actuals, skipped: `(line, first word)`.
    pub skipped: Vec<(usize, String)>,
}

/// A numbered line of text, or why the stream ended.
type Line = Result<(usize, String), FileError>;

const WHAT: &str = "a CMM features file (features CSV, DMIS, CALYPSO table or QIF)";

/// Reads a features file in any supported format, streaming: only the features and the
/// current line are held, whatever the file's size.
pub fn read_features(path: &Path) -> Result<FeatureFile, FileError> {
    use std::io::BufRead as _;
    let mut reader = open_text(path, WHAT)?;
    // XML is told from its first bytes; it is read as a stream of elements, not of lines.
    let xml = super::qif::looks_like_xml(
        reader
            .fill_buf()
            .map_err(|e| FileError::new(path, format!("cannot read the file: {e}")))?,
    );
    if xml {
        return super::qif::read_qif(path);
    }
    features_from_lines(TextLines::new(reader, path, WHAT), path)
}

pub fn parse_features(text: &str, path: &Path) -> Result<FeatureFile, FileError> {
    if super::qif::looks_like_xml(text.as_bytes()) {
        return super::qif::parse_qif(text, path);
    }
    features_from_lines(TextLines::new(text.as_bytes(), path, WHAT), path)
}

fn features_from_lines(
    mut lines: impl Iterator<Item = Line>,
    path: &Path,
) -> Result<FeatureFile, FileError> {
    // The head decides the format; it is then read again from memory with the rest.
    let mut head = Vec::new();
    let mut text_lines = 0;
    for l in lines.by_ref() {
        let l = l?;
        text_lines += usize::from(!l.1.trim().is_empty());
        head.push(l);
        if text_lines >= SNIFF_LINES {
            break;
        }
    }
    if text_lines == 0 {
        return Err(FileError::new(
            path,
            format!("the file is empty, expected {WHAT}"),
        ));
    }
    let format = detect_format_lines(head.iter().map(|(_, l)| l.as_str()));
    let all = head.into_iter().map(Ok).chain(lines);
    match format {
        FeatureFormat::Csv => csv_from_lines(all, path),
        FeatureFormat::Dmis => dmis_from_lines(all, path),
        FeatureFormat::Calypso => calypso_from_lines(all, path),
        // Told apart before lines are read.
        FeatureFormat::Qif => Err(FileError::new(
            path,
            "an XML file read as lines: open it with read_features",
        )),
    }
}

/// The pose number in a file name: the last run of digits (`pose_07_chr.txt` → `07`).
pub fn pose_from_file_name(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_string_lossy().into_owned();
    let stem = name.strip_suffix("_chr.txt").unwrap_or(&name);
    let mut runs = Vec::new();
    let mut cur = String::new();
    for c in stem.chars() {
        if c.is_ascii_digit() {
            cur.push(c);
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs.pop()
}

/// ZEISS CALYPSO table file: tab-separated, a header row, one row per characteristic,
/// ending with a line `END`. Columns are found by name; a feature's position is the
/// `actual` of its `xValue`, `yValue` and `zValue` characteristics, grouped by
/// `featureid`. The pose is the number in the file name (a label map's `{pose}` wins).
pub fn parse_calypso(text: &str, path: &Path) -> Result<FeatureFile, FileError> {
    calypso_from_lines(
        TextLines::new(text.as_bytes(), path, "a CALYPSO table"),
        path,
    )
}

fn calypso_from_lines(
    lines: impl Iterator<Item = Line>,
    path: &Path,
) -> Result<FeatureFile, FileError> {
    let mut lines = lines.filter(|l| l.as_ref().map_or(true, |(_, l)| !l.trim().is_empty()));
    let Some((h, header)) = lines.next().transpose()? else {
        return Err(FileError::new(
            path,
            "the file is empty, expected a CALYPSO table",
        ));
    };
    let cols: Vec<String> = header
        .split('\t')
        .map(|c| c.trim().to_ascii_lowercase())
        .collect();
    let col = |name: &str| cols.iter().position(|c| c == name);
    let need = |name: &str| {
        col(name).ok_or_else(|| {
            FileError::new(path, "missing from the CALYPSO header")
                .field(format!("column '{name}'"))
                .at_line(h)
        })
    };
    let (c_actual, c_feature) = (need("actual")?, need("featureid")?);
    // The characteristic's kind: `type` in most versions, `idsymbol` in some.
    let kind_cols: Vec<usize> = ["type", "idsymbol", "id"]
        .iter()
        .filter_map(|n| col(n))
        .collect();
    if kind_cols.is_empty() {
        return Err(FileError::new(path, "missing from the CALYPSO header")
            .field("column 'type'")
            .at_line(h));
    }
    let c_unit = col("unit");
    let pose = pose_from_file_name(path);
    // featureid → (first line, [x, y, z])
    let mut order: Vec<String> = Vec::new();
    let mut found: std::collections::HashMap<String, (usize, [Option<f64>; 3])> =
        Default::default();
    let mut ended = false;
    for l in lines {
        let (n, line) = l?;
        if line.trim() == "END" {
            ended = true;
            break;
        }
        let cells: Vec<&str> = line.split('\t').collect();
        let cell = |c: usize| cells.get(c).map_or("", |s| s.trim());
        let axis = kind_cols.iter().find_map(|&c| {
            let k = cell(c).to_ascii_lowercase();
            if k.ends_with("xvalue") {
                Some(0)
            } else if k.ends_with("yvalue") {
                Some(1)
            } else if k.ends_with("zvalue") {
                Some(2)
            } else {
                None
            }
        });
        let Some(axis) = axis else { continue };
        let feature = cell(c_feature).to_string();
        if feature.is_empty() {
            return Err(
                FileError::new(path, "expected a feature id, found an empty cell")
                    .field("column 'featureid'")
                    .at_line(n),
            );
        }
        let scale = match c_unit.map(|c| cell(c).to_ascii_lowercase()) {
            None => 1.0,
            Some(u) if u.is_empty() || u == "mm" => 1.0,
            Some(u) if u == "inch" || u == "in" => 25.4,
            Some(u) => {
                return Err(FileError::new(
                    path,
                    format!("unknown unit '{u}', expected mm or inch"),
                )
                .field("column 'unit'")
                .at_line(n));
            }
        };
        let v = parse_finite(cell(c_actual))
            .map_err(|m| FileError::new(path, m).field("column 'actual'").at_line(n))?
            * scale;
        if !v.is_finite() {
            return Err(
                FileError::new(path, "the value is out of range once converted to mm")
                    .field("column 'actual'")
                    .at_line(n),
            );
        }
        let entry = found.entry(feature.clone()).or_insert_with(|| {
            order.push(feature.clone());
            (n, [None; 3])
        });
        if entry.1[axis].is_some() {
            return Err(FileError::new(
                path,
                format!(
                    "feature '{feature}' has a second {} value",
                    ["x", "y", "z"][axis]
                ),
            )
            .at_line(n));
        }
        entry.1[axis] = Some(v);
    }
    if !ended {
        return Err(FileError::new(
            path,
            "the table does not end with a line END (a truncated file?)",
        ));
    }
    let mut features = Vec::with_capacity(order.len());
    for id in order {
        let (line, xyz) = found[&id];
        let [Some(x), Some(y), Some(z)] = xyz else {
            return Err(FileError::new(
                path,
                format!("feature '{id}' lacks one of its xValue, yValue, zValue characteristics"),
            )
            .at_line(line));
        };
        features.push(Feature {
            label: id,
            pose: pose.clone(),
            geometry: Geometry::Point(Vector3::new(x, y, z)),
            source: source(path, line),
        });
    }
    if features.is_empty() {
        return Err(FileError::new(
            path,
            "no xValue/yValue/zValue characteristics in this CALYPSO table",
        ));
    }
    Ok(FeatureFile {
        format: FeatureFormat::Calypso,
        features,
        skipped: Vec::new(),
    })
}

fn source(path: &Path, line: usize) -> String {
    format!("{}:{line}", path.display())
}

/// Features CSV: `pose,feature,x,y,z` with optional `i,j,k` (normal) and `d` (diameter).
/// A row with a diameter is a hole; one with a normal and no diameter a fitted plane; any
/// other row a probed point. Base rows carry `pose` = `base` or nothing.
pub fn parse_features_csv(text: &str, path: &Path) -> Result<FeatureFile, FileError> {
    csv_from_lines(
        TextLines::new(text.as_bytes(), path, "a features CSV"),
        path,
    )
}

/// Feeds the csv reader the lines that are not blank or `#` comments, remembering the file
/// line of each line it feeds, so a record's csv line maps back to its file line.
struct CsvFeed<I> {
    lines: I,
    pending: Vec<u8>,
    at: usize,
    fed: usize,
    /// (csv line, file line) of the lines fed and not yet looked up.
    lines_fed: std::rc::Rc<std::cell::RefCell<std::collections::VecDeque<(u64, usize)>>>,
    /// The error that ended the stream (binary, not UTF-8), for the caller.
    error: std::rc::Rc<std::cell::RefCell<Option<FileError>>>,
}

impl<I: Iterator<Item = Line>> std::io::Read for CsvFeed<I> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        while self.at >= self.pending.len() {
            match self.lines.next() {
                None => return Ok(0),
                Some(Err(e)) => {
                    *self.error.borrow_mut() = Some(e);
                    return Err(std::io::Error::other("the text stream ended in an error"));
                }
                Some(Ok((n, l))) => {
                    if l.trim().is_empty() || l.starts_with('#') {
                        continue;
                    }
                    self.fed += 1;
                    self.lines_fed.borrow_mut().push_back((self.fed as u64, n));
                    self.pending = l.into_bytes();
                    self.pending.push(b'\n');
                    self.at = 0;
                }
            }
        }
        let n = out.len().min(self.pending.len() - self.at);
        out[..n].copy_from_slice(&self.pending[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

fn csv_from_lines(
    lines: impl Iterator<Item = Line>,
    path: &Path,
) -> Result<FeatureFile, FileError> {
    let lines_fed = std::rc::Rc::new(std::cell::RefCell::new(std::collections::VecDeque::new()));
    let stream_error = std::rc::Rc::new(std::cell::RefCell::new(None));
    let feed = CsvFeed {
        lines,
        pending: Vec::new(),
        at: 0,
        fed: 0,
        lines_fed: lines_fed.clone(),
        error: stream_error.clone(),
    };
    // csv line → file line; lines before it are no longer needed.
    let file_line = |csv_line: u64| -> usize {
        let mut q = lines_fed.borrow_mut();
        while q.len() > 1 && q.front().is_some_and(|(c, _)| *c < csv_line) {
            q.pop_front();
        }
        q.front().map_or(0, |(_, n)| *n)
    };
    let fail = |e: csv::Error, what: &str| -> FileError {
        if let Some(err) = stream_error.borrow_mut().take() {
            return err;
        }
        let line = e.position().map(|p| file_line(p.line()));
        FileError::new(path, format!("cannot read the {what}: {e}")).at_line_opt(line)
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .has_headers(true)
        .from_reader(feed);
    let header = match reader.headers() {
        Ok(h) => h.clone(),
        Err(e) => return Err(fail(e, "header")),
    };
    let header_line = file_line(1);
    let col = |name: &str| header.iter().position(|h| h.eq_ignore_ascii_case(name));
    let need = |name: &str| {
        col(name).ok_or_else(|| {
            FileError::new(
                path,
                "missing from the header; expected pose,feature,x,y,z[,i,j,k][,d]",
            )
            .field(format!("column '{name}'"))
            .at_line(header_line)
        })
    };
    let (cp, cf, cx, cy, cz) = (
        need("pose")?,
        need("feature")?,
        need("x")?,
        need("y")?,
        need("z")?,
    );
    let (ci, cj, ck, cd) = (col("i"), col("j"), col("k"), col("d"));
    let mut features = Vec::new();
    let mut rec = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut rec) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(fail(e, "row")),
        }
        let line = rec.position().map_or(0, |p| file_line(p.line()));
        let cell = |c: usize| rec.get(c).unwrap_or("");
        let num = |c: usize, name: &str| {
            parse_finite(cell(c)).map_err(|m| {
                FileError::new(path, m)
                    .field(format!("column '{name}'"))
                    .at_line(line)
            })
        };
        let label = cell(cf).to_string();
        if label.is_empty() {
            return Err(
                FileError::new(path, "expected a feature label, found an empty cell")
                    .field("column 'feature'")
                    .at_line(line),
            );
        }
        let p = Vector3::new(num(cx, "x")?, num(cy, "y")?, num(cz, "z")?);
        let present = |c: Option<usize>| c.is_some_and(|c| !cell(c).is_empty());
        let normal = if present(ci) || present(cj) || present(ck) {
            match (ci, cj, ck) {
                (Some(i), Some(j), Some(k)) => {
                    Some(Vector3::new(num(i, "i")?, num(j, "j")?, num(k, "k")?))
                }
                _ => {
                    return Err(FileError::new(path, "a normal needs all of i, j, k")
                        .field("columns 'i','j','k'")
                        .at_line(line));
                }
            }
        } else {
            None
        };
        let diameter = match cd {
            Some(c) if !cell(c).is_empty() => Some(num(c, "d")?),
            _ => None,
        };
        let geometry = match (normal, diameter) {
            (_, Some(d)) => Geometry::Circle {
                center: p,
                normal,
                diameter: Some(d),
            },
            (Some(n), None) => Geometry::Plane {
                point: p,
                normal: n,
            },
            (None, None) => Geometry::Point(p),
        };
        let pose = cell(cp).to_string();
        features.push(Feature {
            label,
            pose: (!pose.is_empty()).then_some(pose),
            geometry,
            source: source(path, line),
        });
    }
    if features.is_empty() {
        return Err(FileError::new(
            path,
            "no feature rows, expected pose,feature,x,y,z rows",
        ));
    }
    Ok(FeatureFile {
        format: FeatureFormat::Csv,
        features,
        skipped: Vec::new(),
    })
}

/// One DMIS statement with continuations joined and comments removed.
struct Statement {
    line: usize,
    text: String,
}

/// Splits DMIS text into statements: `$$` starts a comment, a trailing `$` continues the
/// statement on the next line.
fn statements(
    lines: impl Iterator<Item = Line>,
    path: &Path,
    mut each: impl FnMut(Statement) -> Result<(), FileError>,
) -> Result<(), FileError> {
    let mut current: Option<Statement> = None;
    let mut last_line = 0;
    for l in lines {
        let (n, raw) = l?;
        last_line = n;
        let code = match raw.find("$$") {
            Some(c) => &raw[..c],
            None => raw.as_str(),
        };
        let code = code.trim();
        let (body, continues) = match code.strip_suffix('$') {
            Some(b) => (b.trim_end(), true),
            None => (code, false),
        };
        match &mut current {
            Some(s) => {
                s.text.push(' ');
                s.text.push_str(body);
            }
            None if body.is_empty() && !continues => continue,
            None => {
                current = Some(Statement {
                    line: n,
                    text: body.to_string(),
                })
            }
        }
        if !continues && let Some(s) = current.take() {
            each(s)?;
        }
    }
    if let Some(s) = current {
        return Err(FileError::new(
            path,
            format!("the statement continues ($) past the end of the file (at line {last_line})"),
        )
        .at_line(s.line));
    }
    Ok(())
}

/// DMIS output: `FA(label) = FEAT/PLANE|CIRCLE|POINT|CYLNDR, …` actuals in `CART` or `POL`
/// coordinates; `UNITS/MM|INCH` honoured (inches become mm; other units are refused).
pub fn parse_dmis(text: &str, path: &Path) -> Result<FeatureFile, FileError> {
    dmis_from_lines(TextLines::new(text.as_bytes(), path, "a DMIS file"), path)
}

fn dmis_from_lines(
    lines: impl Iterator<Item = Line>,
    path: &Path,
) -> Result<FeatureFile, FileError> {
    let mut scale = 1.0;
    let mut degrees = true;
    let mut features = Vec::new();
    let mut skipped = Vec::new();
    statements(lines, path, |st| {
        let line = st.line;
        let err = |m: String| FileError::new(path, m).at_line(line);
        let upper = st.text.to_ascii_uppercase();
        if let Some(rest) = upper.strip_prefix("UNITS/") {
            let parts: Vec<&str> = rest.split(',').map(str::trim).collect();
            scale = match parts.first().copied() {
                Some("MM") => 1.0,
                Some("INCH") => 25.4,
                Some(u) => {
                    return Err(err(format!(
                        "unknown length unit '{u}' in UNITS/, expected MM or INCH"
                    )));
                }
                None => return Err(err("UNITS/ names no unit, expected MM or INCH".into())),
            };
            if let Some(a) = parts.get(1) {
                degrees = match *a {
                    "ANGDEC" => true,
                    "ANGRAD" => false,
                    other => {
                        return Err(err(format!(
                            "angle unit '{other}' is not supported, expected ANGDEC or ANGRAD"
                        )));
                    }
                };
            }
            return Ok(());
        }
        let Some((lhs, rhs)) = st.text.split_once('=') else {
            skipped.push((line, first_word(&st.text)));
            return Ok(());
        };
        let lhs = lhs.trim();
        let rhs = rhs.trim();
        let is_actual = lhs.len() > 3
            && lhs.get(..3).is_some_and(|p| p.eq_ignore_ascii_case("FA("))
            && lhs.ends_with(')');
        if !is_actual || !rhs.to_ascii_uppercase().starts_with("FEAT/") {
            skipped.push((line, first_word(&st.text)));
            return Ok(());
        }
        let label = lhs[3..lhs.len() - 1].trim().to_string();
        if label.is_empty() {
            return Err(err("FA() has an empty label".into()));
        }
        let args: Vec<&str> = rhs[5..].split(',').map(str::trim).collect();
        let kind = args[0].to_ascii_uppercase();
        let mut rest: Vec<&str> = args[1..].to_vec();
        // INNER/OUTER of circles and cylinders says which side was probed; the centre is the same.
        if matches!(kind.as_str(), "CIRCLE" | "CYLNDR")
            && rest
                .first()
                .is_some_and(|a| a.eq_ignore_ascii_case("INNER") || a.eq_ignore_ascii_case("OUTER"))
        {
            rest.remove(0);
        }
        let coords = match rest.first().map(|s| s.to_ascii_uppercase()) {
            Some(c) if c == "CART" || c == "POL" => c,
            other => {
                return Err(err(format!(
                    "FA({label}) = FEAT/{kind}: expected CART or POL, found '{}'",
                    other.unwrap_or_default()
                )));
            }
        };
        let nums: Vec<f64> = rest[1..]
            .iter()
            .enumerate()
            .map(|(k, s)| {
                parse_finite(s)
                    .map_err(|m| err(format!("FA({label}) = FEAT/{kind}, value {}: {m}", k + 1)))
            })
            .collect::<Result<_, _>>()?;
        let need = |n: usize| -> Result<(), FileError> {
            if nums.len() < n {
                Err(err(format!(
                    "FA({label}) = FEAT/{kind}: expected at least {n} numbers after {coords}, found {}",
                    nums.len()
                )))
            } else {
                Ok(())
            }
        };
        let position = |nums: &[f64]| {
            let (a, b, c) = (nums[0], nums[1], nums[2]);
            let p = if coords == "POL" {
                let ang = if degrees { b.to_radians() } else { b };
                Vector3::new(a * ang.cos(), a * ang.sin(), c)
            } else {
                Vector3::new(a, b, c)
            };
            p * scale
        };
        let geometry = match kind.as_str() {
            "POINT" => {
                need(3)?;
                Geometry::Point(position(&nums))
            }
            "PLANE" => {
                need(6)?;
                Geometry::Plane {
                    point: position(&nums),
                    normal: Vector3::new(nums[3], nums[4], nums[5]),
                }
            }
            "CIRCLE" | "CYLNDR" => {
                need(7)?;
                Geometry::Circle {
                    center: position(&nums),
                    normal: Some(Vector3::new(nums[3], nums[4], nums[5])),
                    diameter: Some(nums[6] * scale),
                }
            }
            other => {
                skipped.push((line, format!("FEAT/{other}")));
                return Ok(());
            }
        };
        finite_in_mm(&geometry).map_err(|what| {
            err(format!(
                "FA({label}) = FEAT/{kind}: the {what} is out of range once converted to mm"
            ))
        })?;
        features.push(Feature {
            label,
            pose: None,
            geometry,
            source: source(path, line),
        });
        Ok(())
    })?;
    if features.is_empty() {
        return Err(FileError::new(
            path,
            "no feature actuals (FA(label) = FEAT/…) in this DMIS file",
        ));
    }
    Ok(FeatureFile {
        format: FeatureFormat::Dmis,
        features,
        skipped,
    })
}

/// Which part of a converted geometry is not finite, if any: a finite number in inches
/// can overflow in mm.
fn finite_in_mm(g: &Geometry) -> Result<(), &'static str> {
    let ok = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
    match g {
        Geometry::Point(p) if !ok(p) => Err("position"),
        Geometry::Plane { point, .. } if !ok(point) => Err("position"),
        Geometry::Circle { center, .. } if !ok(center) => Err("centre"),
        Geometry::Circle {
            diameter: Some(d), ..
        } if !d.is_finite() => Err("diameter"),
        _ => Ok(()),
    }
}

fn first_word(s: &str) -> String {
    s.split(['/', '(', ' ', '='])
        .next()
        .unwrap_or("")
        .to_ascii_uppercase()
}

/// The features as a features CSV (mm), as `hexcal features` prints them.
pub fn features_to_csv(features: &[Feature]) -> String {
    let mut out = Vec::new();
    // Writing to memory cannot fail.
    let _ = write_features_csv(&mut out, features);
    String::from_utf8_lossy(&out).into_owned()
}

/// Writes the features as a features CSV (mm) row by row, for output larger than memory
/// should hold twice.
pub fn write_features_csv(
    out: &mut impl std::io::Write,
    features: &[Feature],
) -> std::io::Result<()> {
    out.write_all(b"pose,feature,x,y,z,i,j,k,d\n")?;
    for f in features {
        let pose = f.pose.as_deref().unwrap_or("");
        let p = f.geometry.location();
        let (n, d) = match f.geometry {
            Geometry::Point(_) => (None, None),
            Geometry::Plane { normal, .. } => (Some(normal), None),
            Geometry::Circle {
                normal, diameter, ..
            } => (normal, diameter),
        };
        write!(out, "{pose},{},{},{},{}", csv_text(&f.label), p.x, p.y, p.z)?;
        match n {
            Some(n) => write!(out, ",{},{},{}", n.x, n.y, n.z)?,
            None => out.write_all(b",,,")?,
        }
        match d {
            Some(d) => writeln!(out, ",{d}")?,
            None => out.write_all(b",\n")?,
        }
    }
    Ok(())
}

fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A label map as TOML, in role order, that [`parse_label_map`] reads back.
pub fn label_map_to_toml(map: &LabelMap, comment: &str) -> String {
    let mut s = String::new();
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
    for (role, pattern) in &map.patterns {
        let _ = writeln!(
            s,
            "{} = {}",
            role.name(),
            toml::Value::String(pattern.clone())
        );
    }
    s
}

/// Writes a label map atomically.
pub fn write_label_map(path: &Path, map: &LabelMap, comment: &str) -> Result<(), FileError> {
    super::write_atomic(path, label_map_to_toml(map, comment).as_bytes())
}

/// Reads a label map (TOML: role = "pattern"). Roles not given keep their default (the
/// role name); an unknown key is an error naming it.
pub fn read_label_map(path: &Path) -> Result<LabelMap, FileError> {
    let text = read_text(path, "a label map (TOML)")?;
    parse_label_map(&text, path)
}

pub fn parse_label_map(text: &str, path: &Path) -> Result<LabelMap, FileError> {
    let table: toml::Table = toml::from_str(text).map_err(|e| {
        let line = e.span().map(|s| line_of_offset(text, s.start));
        FileError::new(
            path,
            format!("not a valid TOML label map: {}", e.message().trim()),
        )
        .at_line_opt(line)
    })?;
    let mut map = LabelMap::default();
    for (key, value) in &table {
        let line = text
            .lines()
            .position(|l| l.trim_start().starts_with(key.as_str()))
            .map(|i| i + 1);
        let Some(role) = Role::parse(key) else {
            let roles: Vec<&str> = Role::ALL.iter().map(|r| r.name()).collect();
            return Err(FileError::new(
                path,
                format!("unknown role, expected one of {}", roles.join(", ")),
            )
            .field(format!("key '{key}'"))
            .at_line_opt(line));
        };
        let Some(pattern) = value.as_str() else {
            return Err(FileError::new(
                path,
                format!(
                    "expected a label pattern in quotes, found {}",
                    value.type_str()
                ),
            )
            .field(format!("key '{key}'"))
            .at_line_opt(line));
        };
        if pattern.trim().is_empty() {
            return Err(FileError::new(path, "the pattern is empty")
                .field(format!("key '{key}'"))
                .at_line_opt(line));
        }
        map.patterns.insert(role, pattern.to_string());
    }
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dmis_statements_continuations_comments_and_units() {
        let text = "FILNAM/'x'\nUNITS/INCH, ANGDEC\n$$ a comment\nFA(C1) = FEAT/CIRCLE, INNER, CART, $\n  1.0 , 2.0, 3.0, 0, 0, 1, 0.5 $$ hole\nF(N) = FEAT/POINT, CART, 1, 2, 3\nFA(P) = FEAT/POINT, POL, 2.0, 90, 1.0, 0, 0, 1\nENDFIL\n";
        let f = parse_dmis(text, Path::new("t.dmo")).unwrap();
        assert_eq!(f.features.len(), 2);
        let Geometry::Circle {
            center, diameter, ..
        } = f.features[0].geometry
        else {
            panic!("a circle")
        };
        assert!((center - Vector3::new(25.4, 50.8, 76.2)).norm() < 1e-12);
        assert_eq!(diameter, Some(12.7));
        assert_eq!(f.features[0].source, "t.dmo:4");
        let p = f.features[1].geometry.location();
        assert!((p - Vector3::new(0.0, 50.8, 25.4)).norm() < 1e-9);
        assert_eq!(
            f.skipped.len(),
            3,
            "FILNAM, F(N) and ENDFIL: {:?}",
            f.skipped
        );
    }

    #[test]
    fn features_csv_lines_count_comments_blanks_and_crlf() {
        let text = "# exported\r\npose,feature,x,y,z\r\n\r\n# base\r\n,base_plane,1,2,3\r\n  \r\n1,platform_center,1,x,3\r\n";
        let e = parse_features_csv(text, Path::new("c.csv")).unwrap_err();
        assert!(e.to_string().starts_with("c.csv:7:"), "{e}");
        let ok = parse_features_csv(&text.replace(",1,x,3", ",1,2,3"), Path::new("c.csv")).unwrap();
        assert_eq!(ok.features[0].source, "c.csv:5");
        assert_eq!(ok.features[1].source, "c.csv:7");
        let e = parse_features_csv("# c\n\nfeature,x,y,z\n", Path::new("h.csv")).unwrap_err();
        assert!(
            e.to_string().starts_with("h.csv:3:") && e.to_string().contains("pose"),
            "{e}"
        );
    }

    #[test]
    fn a_binary_tail_is_refused_at_its_line() {
        let mut bytes = b"pose,feature,x,y,z\n,base_plane,1,2,3\n".to_vec();
        bytes.extend_from_slice(&[0x89, b'P', b'N', b'G', 0, 1, 2]);
        for name in ["b.csv", "b.dmo"] {
            let e = features_from_lines(
                TextLines::new(bytes.as_slice(), Path::new(name), WHAT),
                Path::new(name),
            )
            .unwrap_err();
            assert!(e.to_string().starts_with(&format!("{name}:3:")), "{e}");
            assert!(e.to_string().contains("binary"), "{e}");
        }
        let e = parse_features("\n  \n\n", Path::new("e.csv")).unwrap_err();
        assert!(e.to_string().contains("empty"), "{e}");
    }

    #[test]
    fn dmis_errors_name_the_line() {
        let e = parse_dmis(
            "UNITS/CM\nFA(A)=FEAT/POINT,CART,1,2,3\n",
            Path::new("u.dmo"),
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("u.dmo:1:"), "{e}");
        assert!(e.to_string().contains("CM"), "{e}");
        let e = parse_dmis("FA(A)=FEAT/POINT,CART,1,2,$\n", Path::new("t.dmo")).unwrap_err();
        assert!(e.to_string().contains("past the end"), "{e}");
        let e = parse_dmis(
            "FA(A)=FEAT/CIRCLE,INNER,CART,1,2,3,0,0,1\n",
            Path::new("s.dmo"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("at least 7 numbers"), "{e}");
        let e = parse_dmis("FA(A)=FEAT/POINT,CART,1,NaN,3\n", Path::new("n.dmo")).unwrap_err();
        assert!(
            e.to_string().starts_with("n.dmo:1:") && e.to_string().contains("NaN"),
            "{e}"
        );
    }

    #[test]
    fn the_nist_fixture_reads() {
        let text = include_str!("../../tests/fixtures/cmm/nist-ipp-simple-output.dms");
        let f = parse_features(text, Path::new("nist.dms")).unwrap();
        assert_eq!(f.format, FeatureFormat::Dmis);
        assert_eq!(f.features.len(), 1);
        assert_eq!(f.features[0].label, "A_CIRCLE");
        let Geometry::Circle {
            center,
            normal,
            diameter,
        } = f.features[0].geometry
        else {
            panic!("a circle")
        };
        assert_eq!(center, Vector3::new(50.0, 50.0, 40.0));
        assert_eq!(normal, Some(Vector3::new(0.0, 0.0, 1.0)));
        assert_eq!(diameter, Some(50.0));
    }

    #[test]
    fn features_csv_round_trips_through_the_printer() {
        let text = "pose,feature,x,y,z,i,j,k,d\nbase,base_plane,1,2,3,,,,\n,base_center,0,0,0,,,,4\n7,platform_plane,1,2,3,0,0,1,\n";
        let f = parse_features_csv(text, Path::new("f.csv")).unwrap();
        assert_eq!(f.features.len(), 3);
        assert!(matches!(f.features[0].geometry, Geometry::Point(_)));
        assert!(matches!(f.features[1].geometry, Geometry::Circle { .. }));
        assert!(matches!(f.features[2].geometry, Geometry::Plane { .. }));
        let again = parse_features_csv(&features_to_csv(&f.features), Path::new("f.csv")).unwrap();
        for (a, b) in f.features.iter().zip(&again.features) {
            assert_eq!(a.label, b.label);
            assert_eq!(a.geometry, b.geometry);
        }
    }

    #[test]
    fn calypso_tables_group_values_by_feature_and_take_the_pose_from_the_name() {
        let text = "planid\tpartnb\tid\ttype\tidsymbol\tactual\tnominal\tuppertol\tlowertol\tdeviation\tfeatureid\tfeaturePosX\tfeaturePosY\tfeaturePosZ\n\
                    p\t1\tPL_MITTE.X\txValue\t\t1.5\t1.5\t0.1\t-0.1\t0\tPL_MITTE\t0\t0\t0\n\
                    p\t1\tPL_MITTE.Y\tyValue\t\t2.5\t2.5\t0.1\t-0.1\t0\tPL_MITTE\t0\t0\t0\n\
                    p\t1\tD\tdiameter\t\t4.0\t4.0\t0.1\t-0.1\t0\tPL_MITTE\t0\t0\t0\n\
                    p\t1\tPL_MITTE.Z\tzValue\t\t3.5\t3.5\t0.1\t-0.1\t0\tPL_MITTE\t0\t0\t0\n\
                    END\n";
        let path = Path::new("run/pose_07_chr.txt");
        assert_eq!(detect_format(text), FeatureFormat::Calypso);
        let f = parse_features(text, path).unwrap();
        assert_eq!(f.features.len(), 1);
        assert_eq!(f.features[0].label, "PL_MITTE");
        assert_eq!(f.features[0].pose.as_deref(), Some("07"));
        assert_eq!(
            f.features[0].geometry.location(),
            Vector3::new(1.5, 2.5, 3.5)
        );
        let truncated = text.replace("END\n", "");
        let e = parse_calypso(&truncated, path).unwrap_err();
        assert!(e.to_string().contains("END"), "{e}");
        let bad = text.replace("\t2.5\t2.5", "\tNaN\t2.5");
        let e = parse_calypso(&bad, path).unwrap_err();
        assert!(
            e.to_string().contains(":3:") && e.to_string().contains("column 'actual'"),
            "{e}"
        );
    }

    #[test]
    fn label_maps_name_unknown_roles() {
        let m = parse_label_map(
            "base_plane = \"GRUND_EBENE*\"\nplatform_center = \"PL{pose}_MITTE\"\n",
            Path::new("m.toml"),
        )
        .unwrap();
        assert_eq!(m.patterns[&Role::BasePlane], "GRUND_EBENE*");
        assert_eq!(m.patterns[&Role::BaseCenter], "base_center");
        let e = parse_label_map("base_plan = \"X\"\n", Path::new("m.toml")).unwrap_err();
        assert!(
            e.to_string().contains("key 'base_plan'") && e.to_string().starts_with("m.toml:1:"),
            "{e}"
        );
    }
}
