//! The lines either side sends, as values: a [`Command`] to send, a [`Response`] line of one
//! of the four kinds and the [`ServerError`] an error line carries; each written as the text
//! that goes on the wire.

use std::fmt;

use super::item::{Item, wire_text, write_list};
use super::tag::Tag;

/// A method call to send: `PtMeas(X(1), Y(2), Z(3), IJK(0, 0, 1))`.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    pub name: String,
    pub args: Vec<Item>,
}

impl Command {
    pub fn new(name: &str) -> Command {
        Command {
            name: name.to_string(),
            args: Vec::new(),
        }
    }

    pub fn with(name: &str, args: Vec<Item>) -> Command {
        Command {
            name: name.to_string(),
            args,
        }
    }

    /// Event commands (fast queue) are the ones whose name ends in `E` (spec 6.2.1).
    pub fn is_event(&self) -> bool {
        self.name.ends_with('E')
    }

    /// The whole line without CR LF.
    pub fn line(&self, tag: Tag) -> String {
        format!("{tag} {self}")
    }
}

impl fmt::Display for Command {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}(", self.name)?;
        write_list(f, &self.args)?;
        f.write_str(")")
    }
}

/// An `Error(F1, F2, F3, Text)` response (spec 6.2.5, 8).
#[derive(Debug, Clone, PartialEq)]
pub struct ServerError {
    /// 0 and 1: a warning; 2 and more: the server is in an error state until
    /// `ClearAllErrors()` (spec 8.1).
    pub severity: u8,
    /// The four-digit error number (`0507`, `1006`).
    pub code: u16,
    /// Where the server found it (the method, or the offending line with details).
    pub location: String,
    pub text: String,
}

impl ServerError {
    /// Whether the server now refuses everything but `ClearAllErrors()`.
    pub fn needs_clear(&self) -> bool {
        self.severity >= 2
    }
}

impl fmt::Display for ServerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "error {:04} (severity {}): {}",
            self.code, self.severity, self.text
        )?;
        if !self.location.is_empty() {
            write!(f, " [{}]", self.location)?;
        }
        Ok(())
    }
}

/// What a response line says (its seventh column).
#[derive(Debug, Clone, PartialEq)]
pub enum ResponseKind {
    /// `&`: the command is accepted.
    Ack,
    /// `%`: the transaction is complete.
    Complete,
    /// `#`: data.
    Data(Vec<Item>),
    /// `!`: an error.
    Error(ServerError),
}

/// One response line.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    pub tag: Tag,
    pub kind: ResponseKind,
}

impl fmt::Display for Response {
    /// The line a server sends, without CR LF: `00004 ! Error(3, 0507, "…", "Illegal command")`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            ResponseKind::Ack => write!(f, "{} &", self.tag),
            ResponseKind::Complete => write!(f, "{} %", self.tag),
            ResponseKind::Data(items) => {
                write!(f, "{} # ", self.tag)?;
                write_list(f, items)
            }
            ResponseKind::Error(e) => write!(
                f,
                "{} ! Error({}, {:04}, \"{}\", \"{}\")",
                self.tag,
                e.severity,
                e.code,
                wire_text(&e.location),
                wire_text(&e.text)
            ),
        }
    }
}
