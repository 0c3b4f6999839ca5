//! Loading a text file with the checks every reader shares: missing, empty, binary.

use std::path::Path;

use super::FileError;

/// Reads `path` as UTF-8 text; `what` names the expected content for messages
/// (e.g. "a measurement CSV").
pub fn read_text(path: &Path, what: &str) -> Result<String, FileError> {
    let bytes = std::fs::read(path).map_err(|e| {
        let why = match e.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            _ => e.to_string(),
        };
        FileError::new(path, format!("cannot read {what}: {why}"))
    })?;
    text_from_bytes(path, bytes, what)
}

/// The checks of [`read_text`] on bytes already in memory.
pub fn text_from_bytes(path: &Path, bytes: Vec<u8>, what: &str) -> Result<String, FileError> {
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(FileError::new(
            path,
            format!("the file is empty, expected {what}"),
        ));
    }
    if let Some(pos) = bytes.iter().position(|&b| b == 0) {
        let line = 1 + bytes[..pos].iter().filter(|&&b| b == b'\n').count();
        return Err(FileError::new(
            path,
            format!("this is a binary file (a NUL byte), expected {what} as text"),
        )
        .at_line(line));
    }
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
        FileError::new(
            path,
            format!("not UTF-8 text (a binary file?), expected {what}"),
        )
        .at_line(line)
    })
}

/// 1-based line of byte offset `pos` in `text`.
pub fn line_of_offset(text: &str, pos: usize) -> usize {
    1 + text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// Parses a number cell: finite `f64` or an error message saying what was found.
pub fn parse_finite(cell: &str) -> Result<f64, String> {
    let t = cell.trim();
    if t.is_empty() {
        return Err("expected a number, found an empty cell".into());
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("expected a finite number, found '{t}'")),
        Err(_) => Err(format!("expected a number, found '{t}'")),
    }
}

/// Line numbers of increasing byte offsets in one pass: counting from the start for every
/// record would make reading a large file quadratic.
pub struct LineCursor<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
}

impl<'a> LineCursor<'a> {
    pub fn new(text: &'a str) -> Self {
        Self {
            text,
            pos: 0,
            line: 1,
        }
    }

    /// 1-based line of `offset`; offsets must not decrease between calls (a smaller one
    /// restarts from the beginning).
    pub fn line_of(&mut self, offset: usize) -> usize {
        let offset = offset.min(self.text.len());
        if offset < self.pos {
            self.pos = 0;
            self.line = 1;
        }
        self.line += self.text.as_bytes()[self.pos..offset]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.pos = offset;
        self.line
    }

    /// Line of the first line at or after `offset` that is neither blank nor a `#` comment:
    /// csv reports a record where its reading began, before the comments it skipped.
    pub fn record_line(&mut self, offset: usize) -> usize {
        let mut line = self.line_of(offset);
        let start = self.text[..offset.min(self.text.len())]
            .rfind('\n')
            .map_or(0, |i| i + 1);
        for l in self.text[start..].lines() {
            if l.trim().is_empty() || l.starts_with('#') {
                line += 1;
            } else {
                break;
            }
        }
        line
    }
}
