//! What every features reader yields, and the little they share: a [`FeatureFile`] of one
//! [`FeatureFormat`], the numbered `Line`s the line-based readers take, and a feature's
//! `file:line` source. A leaf of `io::features`: the readers and the dispatcher use it, it
//! uses none of them, so the QIF reader can build a `FeatureFile` without reaching back into
//! the dispatcher that calls it.

use std::path::Path;

use crate::cmm::Feature;
use crate::io::error::FileError;

/// The formats a features file can be in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FeatureFormat {
    Csv,
    Dmis,
    /// ZEISS CALYPSO table file (`*_chr.txt`).
    Calypso,
    /// QIF results (ISO 23952, XML), read by `io::features::qif`.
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

/// Features read from one file.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureFile {
    pub format: FeatureFormat,
    pub features: Vec<Feature>,
    /// Statements that are not feature actuals, skipped: `(line, first word)`.
    pub skipped: Vec<(usize, String)>,
}

/// A numbered line of text, or why the stream ended.
pub(super) type Line = Result<(usize, String), FileError>;

/// Where a feature was read, as messages and the import wizard show it.
pub(super) fn source(path: &Path, line: usize) -> String {
    format!("{}:{line}", path.display())
}
