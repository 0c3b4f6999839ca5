//! Loading a text file with the checks every reader shares: missing, empty, binary; whole
//! (small files: robots, measurements) or as a stream of numbered lines (CMM exports, which
//! run to hundreds of megabytes and are never held in memory whole); and the `#` comment
//! block every file hexcal writes opens with, which every reader skips.

use std::io::BufRead;
use std::path::Path;

use super::error::FileError;

fn cannot_read(path: &Path, what: &str, e: &std::io::Error) -> FileError {
    let why = match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        _ => e.to_string(),
    };
    FileError::new(path, format!("cannot read {what}: {why}"))
}

/// Reads `path` as UTF-8 text; `what` names the expected content for messages
/// (e.g. "a measurement CSV").
pub fn read_text(path: &Path, what: &str) -> Result<String, FileError> {
    let bytes = std::fs::read(path).map_err(|e| cannot_read(path, what, &e))?;
    text_from_bytes(path, bytes, what)
}

/// Opens `path` for [`TextLines`], buffered.
pub fn open_text(path: &Path, what: &str) -> Result<std::io::BufReader<std::fs::File>, FileError> {
    let file = std::fs::File::open(path).map_err(|e| cannot_read(path, what, &e))?;
    Ok(std::io::BufReader::with_capacity(1 << 16, file))
}

/// The lines of a text stream, numbered from 1, with `\n` or `\r\n` removed (as
/// `str::lines`), and the checks of [`read_text`] made line by line: a NUL byte or bytes
/// that are not UTF-8 end the stream with an error at their line. Only one line is held
/// at a time.
pub struct TextLines<'a, R> {
    reader: R,
    path: &'a Path,
    what: &'a str,
    line: usize,
    done: bool,
    /// Whether any line had more than white space.
    pub saw_text: bool,
}

impl<'a, R: BufRead> TextLines<'a, R> {
    pub fn new(reader: R, path: &'a Path, what: &'a str) -> Self {
        Self {
            reader,
            path,
            what,
            line: 0,
            done: false,
            saw_text: false,
        }
    }
}

impl<R: BufRead> Iterator for TextLines<'_, R> {
    type Item = Result<(usize, String), FileError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let mut buf = Vec::new();
        match self.reader.read_until(b'\n', &mut buf) {
            Ok(0) => {
                self.done = true;
                None
            }
            Err(e) => {
                self.done = true;
                Some(Err(
                    cannot_read(self.path, self.what, &e).at_line(self.line + 1)
                ))
            }
            Ok(_) => {
                self.line += 1;
                if buf.last() == Some(&b'\n') {
                    buf.pop();
                    if buf.last() == Some(&b'\r') {
                        buf.pop();
                    }
                }
                if buf.contains(&0) {
                    self.done = true;
                    return Some(Err(FileError::new(
                        self.path,
                        format!(
                            "this is a binary file (a NUL byte), expected {} as text",
                            self.what
                        ),
                    )
                    .at_line(self.line)));
                }
                match String::from_utf8(buf) {
                    Ok(s) => {
                        self.saw_text |= !s.trim().is_empty();
                        Some(Ok((self.line, s)))
                    }
                    Err(_) => {
                        self.done = true;
                        Some(Err(FileError::new(
                            self.path,
                            format!("not UTF-8 text (a binary file?), expected {}", self.what),
                        )
                        .at_line(self.line)))
                    }
                }
            }
        }
    }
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

/// Line of top-level key `key` in `text`: flat TOML files (robot, set-up), so the key starts a line.
pub(crate) fn key_line(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            t.strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|i| i + 1)
}

/// 1-based line of byte offset `pos` in `text`.
pub fn line_of_offset(text: &str, pos: usize) -> usize {
    1 + text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// Why a cell is not a number: what was found. The reader places it (file, line, column).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CellError {
    #[error("expected a number, found an empty cell")]
    Empty,
    #[error("expected a finite number, found '{0}'")]
    NotFinite(String),
    #[error("expected a number, found '{0}'")]
    NotANumber(String),
}

/// Parses a number cell: finite `f64` or what was found instead.
pub fn parse_finite(cell: &str) -> Result<f64, CellError> {
    let t = cell.trim();
    if t.is_empty() {
        return Err(CellError::Empty);
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(CellError::NotFinite(t.to_string())),
        Err(_) => Err(CellError::NotANumber(t.to_string())),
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

/// `comment` as the `#` lines that open a written file, one per line of it.
pub fn comment_block(comment: &str) -> String {
    comment.lines().map(|line| format!("# {line}\n")).collect()
}
