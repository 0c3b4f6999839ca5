//! The features CSV (`pose,feature,x,y,z[,i,j,k][,d]`): its reader, streaming over
//! numbered lines so that every row's error names its line in the file, and its writers,
//! which `hexcal features` and the simulator print with.

use std::path::Path;

use nalgebra::Vector3;

use super::file::{FeatureFile, FeatureFormat, Line, source};
use crate::cmm::{Feature, Geometry};
use crate::io::error::FileError;
use crate::io::text::{TextLines, parse_finite};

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

pub(super) fn csv_from_lines(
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
    let columns = Columns::of_header(&header, file_line(1), path)?;
    let mut features = Vec::new();
    let mut rec = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut rec) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(fail(e, "row")),
        }
        let line = rec.position().map_or(0, |p| file_line(p.line()));
        features.push(columns.feature(&rec, line, path)?);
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

/// The columns of a features CSV, by index: `pose,feature,x,y,z` and the optional normal
/// `i,j,k` and diameter `d`.
struct Columns {
    pose: usize,
    feature: usize,
    xyz: [usize; 3],
    ijk: [Option<usize>; 3],
    d: Option<usize>,
}

impl Columns {
    /// The header's columns (any case, any order), the required ones checked.
    fn of_header(
        header: &csv::StringRecord,
        header_line: usize,
        path: &Path,
    ) -> Result<Columns, FileError> {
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
        Ok(Columns {
            pose: need("pose")?,
            feature: need("feature")?,
            xyz: [need("x")?, need("y")?, need("z")?],
            ijk: [col("i"), col("j"), col("k")],
            d: col("d"),
        })
    }

    /// A row as a feature: a point, a plane when it has a normal, a circle when it has a
    /// diameter.
    fn feature(
        &self,
        rec: &csv::StringRecord,
        line: usize,
        path: &Path,
    ) -> Result<Feature, FileError> {
        let cell = |c: usize| rec.get(c).unwrap_or("");
        let num = |c: usize, name: &str| {
            parse_finite(cell(c)).map_err(|m| {
                FileError::new(path, m.to_string())
                    .field(format!("column '{name}'"))
                    .at_line(line)
            })
        };
        let label = cell(self.feature).to_string();
        if label.is_empty() {
            return Err(
                FileError::new(path, "expected a feature label, found an empty cell")
                    .field("column 'feature'")
                    .at_line(line),
            );
        }
        let [cx, cy, cz] = self.xyz;
        let p = Vector3::new(num(cx, "x")?, num(cy, "y")?, num(cz, "z")?);
        let present = |c: Option<usize>| c.is_some_and(|c| !cell(c).is_empty());
        let [ci, cj, ck] = self.ijk;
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
        let diameter = match self.d {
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
        let pose = cell(self.pose).to_string();
        Ok(Feature {
            label,
            pose: (!pose.is_empty()).then_some(pose),
            geometry,
            source: source(path, line),
        })
    }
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
    out.write_all(FEATURES_HEADER.as_bytes())?;
    out.write_all(b"\n")?;
    write_feature_rows(out, features)
}

/// The header line of a features CSV as hexcal writes it (no line end).
pub const FEATURES_HEADER: &str = "pose,feature,x,y,z,i,j,k,d";

/// The rows of [`write_features_csv`], without the header (what `--resume` appends).
pub fn write_feature_rows(
    out: &mut impl std::io::Write,
    features: &[Feature],
) -> std::io::Result<()> {
    for f in features {
        let pose = csv_text(f.pose.as_deref().unwrap_or(""));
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
    crate::io::csv_files::table::csv_field(s)
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
