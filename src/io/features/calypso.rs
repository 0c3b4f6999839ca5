//! The ZEISS CALYPSO table reader (`*_chr.txt`): characteristics grouped into points by
//! their feature id, the pose taken from the file's name.

use std::path::Path;

use nalgebra::Vector3;

use super::file::{FeatureFile, FeatureFormat, Line, source};
use crate::cmm::{Feature, Geometry};
use crate::io::error::FileError;
use crate::io::text::{TextLines, parse_finite};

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

pub(super) fn calypso_from_lines(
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
    let columns = Columns::of_header(h, &header, path)?;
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
        let Some((feature, axis, v)) = columns.value(n, &line, path)? else {
            continue;
        };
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

/// The columns of a CALYPSO table that are read, by index.
struct Columns {
    actual: usize,
    feature: usize,
    /// The characteristic's kind: `type` in most versions, `idsymbol` in some.
    kind: Vec<usize>,
    unit: Option<usize>,
}

impl Columns {
    /// The header's columns (tab-separated, any case), the required ones checked.
    fn of_header(h: usize, header: &str, path: &Path) -> Result<Columns, FileError> {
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
        let (actual, feature) = (need("actual")?, need("featureid")?);
        let kind: Vec<usize> = ["type", "idsymbol", "id"]
            .iter()
            .filter_map(|n| col(n))
            .collect();
        if kind.is_empty() {
            return Err(FileError::new(path, "missing from the CALYPSO header")
                .field("column 'type'")
                .at_line(h));
        }
        Ok(Columns {
            actual,
            feature,
            kind,
            unit: col("unit"),
        })
    }

    /// Row `n`'s coordinate: its feature id, axis (0 x, 1 y, 2 z) and value in mm; `None`
    /// for a characteristic that is no x, y or z value.
    fn value(
        &self,
        n: usize,
        line: &str,
        path: &Path,
    ) -> Result<Option<(String, usize, f64)>, FileError> {
        let cells: Vec<&str> = line.split('\t').collect();
        let cell = |c: usize| cells.get(c).map_or("", |s| s.trim());
        let axis = self.kind.iter().find_map(|&c| {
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
        let Some(axis) = axis else { return Ok(None) };
        let feature = cell(self.feature).to_string();
        if feature.is_empty() {
            return Err(
                FileError::new(path, "expected a feature id, found an empty cell")
                    .field("column 'featureid'")
                    .at_line(n),
            );
        }
        let scale = match self.unit.map(|c| cell(c).to_ascii_lowercase()) {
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
        let v = parse_finite(cell(self.actual)).map_err(|m| {
            FileError::new(path, m.to_string())
                .field("column 'actual'")
                .at_line(n)
        })? * scale;
        if !v.is_finite() {
            return Err(
                FileError::new(path, "the value is out of range once converted to mm")
                    .field("column 'actual'")
                    .at_line(n),
            );
        }
        Ok(Some((feature, axis, v)))
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use nalgebra::Vector3;

    use super::super::{detect_format, parse_features};
    use super::*;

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
}
