//! Reading probed CMM features (docs/FORMATS.md, "CMM features"): the one entry point for a file
//! in any supported format, [`read_features`], and the format detection it rests on. The
//! readers live in a module per format (`csv`, `dmis`, `calypso`, `qif`), the label map in
//! `label_map`, the types they share in `file`; every public item is re-exported here, so
//! `hexcal::io::features::…` names all of them. Every error names the file and line; nothing
//! panics on user data. Lengths are converted to mm on the way in.

mod calypso;
mod csv;
mod dmis;
mod file;
mod label_map;
pub mod qif;

use std::path::Path;

use crate::io::error::FileError;
use crate::io::text::{TextLines, open_text};

pub use self::csv::{
    FEATURES_HEADER, features_to_csv, parse_features_csv, write_feature_rows, write_features_csv,
};
pub use calypso::{parse_calypso, pose_from_file_name};
pub use dmis::parse_dmis;
pub use file::{FeatureFile, FeatureFormat};
pub use label_map::{label_map_to_toml, parse_label_map, read_label_map, write_label_map};

use self::csv::csv_from_lines;
use calypso::calypso_from_lines;
use dmis::dmis_from_lines;
use file::Line;

/// Guesses the format from the content, not the name: a CALYPSO table starts with a
/// tab-separated header naming `planid` or `featureid`; DMIS has `FEAT/` statements or
/// `FILNAM/`, `UNITS/`, `DMISMN/` headers; anything else is read as a features CSV.
pub fn detect_format(text: &str) -> FeatureFormat {
    if qif::looks_like_xml(text.as_bytes()) {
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

const WHAT: &str = "a CMM features file (features CSV, DMIS, CALYPSO table or QIF)";

/// Reads a features file in any supported format, streaming: only the features and the
/// current line are held, whatever the file's size.
pub fn read_features(path: &Path) -> Result<FeatureFile, FileError> {
    use std::io::BufRead as _;
    let mut reader = open_text(path, WHAT)?;
    // XML is told from its first bytes; it is read as a stream of elements, not of lines.
    let xml = qif::looks_like_xml(
        reader
            .fill_buf()
            .map_err(|e| FileError::new(path, format!("cannot read the file: {e}")))?,
    );
    if xml {
        return qif::read_qif(path);
    }
    features_from_lines(TextLines::new(reader, path, WHAT), path)
}

pub fn parse_features(text: &str, path: &Path) -> Result<FeatureFile, FileError> {
    if qif::looks_like_xml(text.as_bytes()) {
        return qif::parse_qif(text, path);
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

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::cmm::Geometry;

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
    fn the_nist_fixture_reads() {
        let text = include_str!("../../../tests/fixtures/cmm/nist-ipp-simple-output.dms");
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
}
