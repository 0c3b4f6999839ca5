//! A recursive-descent reader of the comma-separated items of one line, and [`SyntaxError`],
//! why a line could not be read (with its column). Nesting is bounded so that hostile input
//! cannot exhaust the stack.

use super::item::{Item, MAX_DIGITS};

/// Why a line could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{reason} at column {column}")]
pub struct SyntaxError {
    /// 1-based column of the problem.
    pub column: usize,
    pub reason: String,
}

pub(super) fn syntax(column: usize, reason: impl Into<String>) -> SyntaxError {
    SyntaxError {
        column: column + 1,
        reason: reason.into(),
    }
}

/// A recursive-descent reader of comma-separated items.
pub(super) struct Parser<'a> {
    s: &'a [u8],
    line: &'a str,
    i: usize,
    depth: usize,
}

/// Nesting deeper than this is no I++ DME line; the limit keeps hostile input from
/// exhausting the stack.
const MAX_DEPTH: usize = 16;

impl<'a> Parser<'a> {
    pub(super) fn new(line: &'a str, start: usize) -> Self {
        Parser {
            s: line.as_bytes(),
            line,
            i: start,
            depth: 0,
        }
    }

    fn spaces(&mut self) {
        while self.s.get(self.i) == Some(&b' ') {
            self.i += 1;
        }
    }

    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    pub(super) fn list_to_end(mut self) -> Result<Vec<Item>, SyntaxError> {
        let items = self.list(None)?;
        self.spaces();
        if self.i < self.s.len() {
            return Err(syntax(self.i, "unexpected text after the last item"));
        }
        Ok(items)
    }

    /// Items separated by commas, up to `close` (not consumed) or the end of the line.
    fn list(&mut self, close: Option<u8>) -> Result<Vec<Item>, SyntaxError> {
        let mut items = Vec::new();
        self.spaces();
        if self.peek() == close || self.peek().is_none() {
            return Ok(items);
        }
        loop {
            items.push(self.item()?);
            self.spaces();
            match self.peek() {
                Some(b',') => {
                    self.i += 1;
                    self.spaces();
                }
                c if c == close => return Ok(items),
                None => {
                    return Err(syntax(self.i, "the line ends inside parentheses"));
                }
                Some(c) => {
                    return Err(syntax(
                        self.i,
                        format!("expected ',' or ')', found '{}'", c as char),
                    ));
                }
            }
        }
    }

    fn group(&mut self) -> Result<Vec<Item>, SyntaxError> {
        // At '('.
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(syntax(self.i, "parentheses nested too deeply"));
        }
        self.i += 1;
        let items = self.list(Some(b')'))?;
        if self.peek() != Some(b')') {
            return Err(syntax(self.i, "expected ')'"));
        }
        self.i += 1;
        self.depth -= 1;
        Ok(items)
    }

    fn item(&mut self) -> Result<Item, SyntaxError> {
        match self.peek() {
            Some(b'"') => {
                let start = self.i + 1;
                let end = self.line[start..]
                    .find('"')
                    .map(|k| start + k)
                    .ok_or_else(|| syntax(self.i, "a string is not closed"))?;
                self.i = end + 1;
                Ok(Item::Str(self.line[start..end].to_string()))
            }
            Some(b'(') => Ok(Item::Group(self.group()?)),
            Some(c) if c.is_ascii_alphabetic() => {
                let start = self.i;
                while let Some(c) = self.peek() {
                    if c.is_ascii_alphanumeric() || c == b'.' {
                        self.i += 1;
                    } else {
                        break;
                    }
                }
                let name = &self.line[start..self.i];
                if name.ends_with('.') || name.contains("..") {
                    return Err(syntax(start, format!("'{name}' is not a name")));
                }
                self.spaces();
                if self.peek() == Some(b'(') {
                    let args = self.group()?;
                    Ok(Item::Call {
                        name: name.to_string(),
                        args,
                    })
                } else {
                    Ok(Item::Name(name.to_string()))
                }
            }
            Some(c) if c == b'+' || c == b'-' || c == b'.' || c.is_ascii_digit() => {
                self.number().map(Item::Number)
            }
            Some(c) => Err(syntax(
                self.i,
                format!(
                    "expected a number, a string or a name, found '{}'",
                    c as char
                ),
            )),
            None => Err(syntax(self.i, "expected an item, the line ends")),
        }
    }

    fn number(&mut self) -> Result<f64, SyntaxError> {
        let start = self.i;
        if matches!(self.peek(), Some(b'+') | Some(b'-')) {
            self.i += 1;
        }
        let mut digits = 0;
        let mut dot = false;
        while let Some(c) = self.peek() {
            if c.is_ascii_digit() {
                digits += 1;
            } else if c == b'.' && !dot {
                dot = true;
            } else {
                break;
            }
            self.i += 1;
        }
        if digits == 0 {
            return Err(syntax(start, "a number needs at least one digit"));
        }
        if digits > MAX_DIGITS {
            return Err(syntax(
                start,
                format!("a number has {digits} digits, more than the {MAX_DIGITS} allowed"),
            ));
        }
        if matches!(self.peek(), Some(b'E') | Some(b'e')) {
            self.i += 1;
            if matches!(self.peek(), Some(b'+') | Some(b'-')) {
                self.i += 1;
            }
            let exp_start = self.i;
            while self.peek().is_some_and(|c| c.is_ascii_digit()) {
                self.i += 1;
            }
            let n = self.i - exp_start;
            if !(1..=3).contains(&n) {
                return Err(syntax(exp_start, "an exponent has one to three digits"));
            }
        }
        let text = &self.line[start..self.i];
        text.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| syntax(start, format!("'{text}' is not a number")))
    }
}
