//! The I++ DME 1.4 line grammar (spec 6.1.4 and 6.2), in both directions: tags, command lines
//! and response lines parsed into typed values, and command lines formatted so that every
//! number obeys the spec's 16-digit limit. The client reads replies with it and the simulated
//! CMM reads commands with it, so the two can never disagree about the grammar.
//!
//! Data are read by key name (`X(..)`, `IsHomed(..)`), never by position: the spec asks a
//! server to keep the order the client asked for, and NIST's server does not.
//!
//! The parser is lenient where servers differ from the spec and the meaning is plain: a
//! data line of bare strings (`# "Probe1"`, as `EnumTools()` answers), a parenthesised
//! number list (`# (0.6, 0, 0.8)`), an error whose third field is a name instead of a string
//! (the spec's own examples), an error of three fields without its location
//! (`Error(2, 1009, "text")`), and spaces anywhere between items.
//!
//! The file is over 700 lines with its unit tests, which stay beside the private items they
//! check; the code itself is under.

use std::fmt;

/// Longest line either side may send, without its CR LF (spec 6.2).
pub const MAX_LINE: usize = 65_536;

/// Most digits a number may have (spec 6.1.4.2, `Number`).
pub const MAX_DIGITS: usize = 16;

/// A transaction's tag (spec 6.2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Tag {
    /// `00001`–`99999`: a command of the normal queue.
    Command(u32),
    /// `E0001`–`E9999`: an event command (fast queue; the method's name ends in `E`).
    Event(u16),
    /// `E0000`: the server's own, unsolicited lines.
    Unsolicited,
}

impl Tag {
    /// Reads the five characters of a tag.
    pub fn parse(s: &str) -> Option<Tag> {
        let b = s.as_bytes();
        if b.len() != 5 {
            return None;
        }
        if b[0] == b'E' {
            if !b[1..].iter().all(u8::is_ascii_digit) {
                return None;
            }
            let n: u16 = s[1..].parse().ok()?;
            return Some(if n == 0 {
                Tag::Unsolicited
            } else {
                Tag::Event(n)
            });
        }
        if !b.iter().all(u8::is_ascii_digit) {
            return None;
        }
        let n: u32 = s.parse().ok()?;
        (n > 0).then_some(Tag::Command(n))
    }
}

impl fmt::Display for Tag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Tag::Command(n) => write!(f, "{n:05}"),
            Tag::Event(n) => write!(f, "E{n:04}"),
            Tag::Unsolicited => f.write_str("E0000"),
        }
    }
}

/// One item of an argument or data list: the spec's `Argument`, `Property`, `Method` and the
/// elements of `NumData` and `PropData`.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    Number(f64),
    Str(String),
    /// A bare name: `MachineCsy`, `OBB`, an event tag given as an argument (`E0006`).
    Name(String),
    /// `Name(args)`: a property (`X(1.5)`, `Tool.Name("Probe1")`) or a method.
    Call {
        name: String,
        args: Vec<Item>,
    },
    /// `(a, b, c)` without a name, as some servers send vectors.
    Group(Vec<Item>),
}

impl Item {
    /// `name(args)`.
    pub fn call(name: &str, args: Vec<Item>) -> Item {
        Item::Call {
            name: name.to_string(),
            args,
        }
    }

    /// `name(x)` with one number.
    pub fn num_call(name: &str, x: f64) -> Item {
        Item::call(name, vec![Item::Number(x)])
    }

    /// `name()`.
    pub fn empty_call(name: &str) -> Item {
        Item::call(name, Vec::new())
    }

    pub fn as_number(&self) -> Option<f64> {
        match self {
            Item::Number(x) => Some(*x),
            _ => None,
        }
    }

    /// A string, or a bare name (`GetMachineClass(CartCMM)` in the spec,
    /// `GetMachineClass("CartCMM")` on NIST's server).
    pub fn as_text(&self) -> Option<&str> {
        match self {
            Item::Str(s) | Item::Name(s) => Some(s),
            _ => None,
        }
    }
}

/// Formats a number in at most [`MAX_DIGITS`] digits: six decimals (a nanometre) trimmed of
/// trailing zeros, fewer decimals for numbers so large that six would pass the limit.
pub fn format_number(x: f64) -> String {
    if !x.is_finite() {
        // Never sent: callers check their numbers; a 0 keeps the line well-formed.
        return "0".into();
    }
    let int_digits = if x.abs() < 1.0 {
        1
    } else {
        (x.abs().log10().floor() as usize) + 1
    };
    let decimals = MAX_DIGITS.saturating_sub(int_digits).min(6);
    let mut s = format!("{x:.decimals$}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

impl fmt::Display for Item {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Item::Number(x) => f.write_str(&format_number(*x)),
            Item::Str(s) => write!(f, "\"{}\"", wire_text(s)),
            Item::Name(s) => f.write_str(s),
            Item::Call { name, args } => {
                write!(f, "{name}(")?;
                write_list(f, args)?;
                f.write_str(")")
            }
            Item::Group(items) => {
                f.write_str("(")?;
                write_list(f, items)?;
                f.write_str(")")
            }
        }
    }
}

/// A text as a string item may carry it on the wire (spec 6.1.1: printable ASCII, no `"`
/// inside): a quote becomes `'`, "µ" becomes "u" so "µm" still reads, and any other character
/// outside printable ASCII becomes `?`, so a message of ours never makes the line unreadable.
pub fn wire_text(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '"' => '\'',
            'µ' | 'μ' => 'u',
            ' '..='~' => c,
            _ => '?',
        })
        .collect()
}

fn write_list(f: &mut fmt::Formatter<'_>, items: &[Item]) -> fmt::Result {
    for (i, a) in items.iter().enumerate() {
        if i > 0 {
            f.write_str(", ")?;
        }
        write!(f, "{a}")?;
    }
    Ok(())
}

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

/// Why a line could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{reason} at column {column}")]
pub struct SyntaxError {
    /// 1-based column of the problem.
    pub column: usize,
    pub reason: String,
}

fn syntax(column: usize, reason: impl Into<String>) -> SyntaxError {
    SyntaxError {
        column: column + 1,
        reason: reason.into(),
    }
}

/// Checks the characters of a line (spec 6.1.1: printable ASCII, no CR or LF inside).
fn check_chars(line: &str) -> Result<(), SyntaxError> {
    if line.len() > MAX_LINE {
        return Err(syntax(
            MAX_LINE,
            format!(
                "the line has {} characters, more than the {MAX_LINE} allowed",
                line.len()
            ),
        ));
    }
    match line.bytes().position(|b| !(32..=126).contains(&b)) {
        Some(i) => Err(syntax(
            i,
            format!(
                "character 0x{:02X} is not printable ASCII",
                line.as_bytes()[i]
            ),
        )),
        None => Ok(()),
    }
}

fn read_tag(line: &str) -> Result<Tag, SyntaxError> {
    let head = line.get(..5).unwrap_or(line);
    let tag = Tag::parse(head).ok_or_else(|| {
        syntax(
            0,
            format!("'{head}' is not a tag (00001-99999, E0000-E9999)"),
        )
    })?;
    if line.as_bytes().get(5) != Some(&b' ') {
        return Err(syntax(5, "expected a space after the tag"));
    }
    Ok(tag)
}

/// Reads one response line (without its CR LF).
pub fn parse_response(line: &str) -> Result<Response, SyntaxError> {
    check_chars(line)?;
    let tag = read_tag(line)?;
    let kind_char = line.as_bytes().get(6).copied();
    let rest = line.get(7..).unwrap_or("");
    if !rest.is_empty() && !rest.starts_with(' ') {
        return Err(syntax(7, "expected a space after the response kind"));
    }
    let body = rest.trim_start_matches(' ');
    let body_start = line.len() - body.len();
    let kind = match kind_char {
        Some(b'&') | Some(b'%') if !body.trim().is_empty() => {
            return Err(syntax(body_start, "nothing may follow '&' or '%'"));
        }
        Some(b'&') => ResponseKind::Ack,
        Some(b'%') => ResponseKind::Complete,
        Some(b'#') => {
            let items = Parser::new(line, body_start).list_to_end()?;
            if items.is_empty() {
                return Err(syntax(body_start, "a data line ('#') carries no data"));
            }
            ResponseKind::Data(items)
        }
        Some(b'!') => ResponseKind::Error(parse_error(line, body_start)?),
        _ => {
            return Err(syntax(
                6,
                "expected '&', '%', '#' or '!' after the tag".to_string(),
            ));
        }
    };
    Ok(Response { tag, kind })
}

fn parse_error(line: &str, start: usize) -> Result<ServerError, SyntaxError> {
    let items = Parser::new(line, start).list_to_end()?;
    let args = match items.as_slice() {
        [Item::Call { name, args }] if name == "Error" => args,
        _ => return Err(syntax(start, "expected Error(severity, code, where, text)")),
    };
    let number = |i: usize, what: &str| -> Result<f64, SyntaxError> {
        args.get(i)
            .and_then(Item::as_number)
            .ok_or_else(|| syntax(start, format!("Error(..): the {what} is not a number")))
    };
    let severity = number(0, "severity")?;
    let code = number(1, "error number")?;
    let refuse = || {
        syntax(
            start,
            "expected Error(severity 0-9, code 0000-9999, where, text)",
        )
    };
    if !(0.0..=9.0).contains(&severity) || !(0.0..=9999.0).contains(&code) {
        return Err(refuse());
    }
    let text_of = |item: &Item| -> String {
        match item {
            Item::Str(s) | Item::Name(s) => s.clone(),
            other => other.to_string(),
        }
    };
    // The spec has four fields; some servers leave out the third (where), and the meaning
    // of `Error(2, 1009, "text")` is as plain: it is read with no location.
    let (location, text) = match args.as_slice() {
        [_, _, text] => (String::new(), text_of(text)),
        [_, _, location, text] => (text_of(location), text_of(text)),
        _ => return Err(refuse()),
    };
    Ok(ServerError {
        severity: severity as u8,
        code: code as u16,
        location,
        text,
    })
}

/// Reads one command line (without its CR LF): its tag and its method call.
pub fn parse_command(line: &str) -> Result<(Tag, Command), SyntaxError> {
    check_chars(line)?;
    let tag = read_tag(line)?;
    let items = Parser::new(line, 6).list_to_end()?;
    match items.into_iter().collect::<Vec<_>>().as_slice() {
        [Item::Call { name, args }] if !name.contains('.') => {
            let command = Command::with(name, args.clone());
            match tag {
                Tag::Unsolicited => Err(syntax(0, "E0000 is the server's tag")),
                Tag::Event(_) if !command.is_event() => Err(syntax(
                    0,
                    format!("an event tag is only for event commands, not {name}"),
                )),
                _ => Ok((tag, command)),
            }
        }
        _ => Err(syntax(6, "expected one method call after the tag")),
    }
}

/// Items of a data line looked up by key name.
pub trait DataItems {
    /// The arguments of the first `key(..)` item.
    fn args_of(&self, key: &str) -> Option<&[Item]>;
    /// The single number of `key(x)`.
    fn number(&self, key: &str) -> Option<f64>;
    /// The single text of `key("text")` or `key(Name)`.
    fn text(&self, key: &str) -> Option<&str>;
}

impl DataItems for [Item] {
    fn args_of(&self, key: &str) -> Option<&[Item]> {
        self.iter().find_map(|i| match i {
            Item::Call { name, args } if name == key => Some(args.as_slice()),
            _ => None,
        })
    }

    fn number(&self, key: &str) -> Option<f64> {
        match self.args_of(key)? {
            [x] => x.as_number(),
            _ => None,
        }
    }

    fn text(&self, key: &str) -> Option<&str> {
        match self.args_of(key)? {
            [x] => x.as_text(),
            _ => None,
        }
    }
}

/// A recursive-descent reader of comma-separated items.
struct Parser<'a> {
    s: &'a [u8],
    line: &'a str,
    i: usize,
    depth: usize,
}

/// Nesting deeper than this is no I++ DME line; the limit keeps hostile input from
/// exhausting the stack.
const MAX_DEPTH: usize = 16;

impl<'a> Parser<'a> {
    fn new(line: &'a str, start: usize) -> Self {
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

    fn list_to_end(mut self) -> Result<Vec<Item>, SyntaxError> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_server_line_stays_printable_ascii_whatever_its_text() {
        let r = Response {
            tag: Tag::Command(4),
            kind: ResponseKind::Error(ServerError {
                severity: 2,
                code: 1006,
                location: "PtMeas \"X\"".into(),
                text: "surface not found 12 µm off, 5° tilted".into(),
            }),
        };
        let line = r.to_string();
        assert!(line.chars().all(|c| (' '..='~').contains(&c)), "{line}");
        let back = parse_response(&line).unwrap();
        let ResponseKind::Error(e) = back.kind else {
            panic!("{line}")
        };
        assert_eq!(e.text, "surface not found 12 um off, 5? tilted");
        assert_eq!(e.location, "PtMeas 'X'");
    }

    #[test]
    fn tags_round_trip_and_refuse_what_the_spec_refuses() {
        for s in ["00001", "99999", "04711", "E0001", "E9999", "E0000"] {
            let t = Tag::parse(s).unwrap();
            assert_eq!(t.to_string(), s);
        }
        for s in ["00000", "20", "A4711", "E20", "0001a", "E00001"] {
            assert_eq!(Tag::parse(s), None, "{s}");
        }
    }

    #[test]
    fn numbers_have_at_most_sixteen_digits_and_read_back() {
        for x in [
            0.0,
            -0.0,
            1.5,
            -26.0,
            0.1 + 0.2,
            123_456_789.123_456_78,
            1e-9,
            -1_234.000_000_4,
            9.87654321e14,
        ] {
            let s = format_number(x);
            let digits = s.bytes().filter(u8::is_ascii_digit).count();
            assert!(digits <= MAX_DIGITS, "{s}");
            let back: f64 = s.parse().unwrap();
            assert!((back - x).abs() <= 5e-7 * x.abs().max(1.0), "{x} -> {s}");
        }
        assert_eq!(format_number(0.1 + 0.2), "0.3");
        assert_eq!(format_number(-0.0000001), "0");
    }

    #[test]
    fn replies_of_nist_server_are_read_by_key() {
        let r = parse_response(
            "00080 # IJK(0.00000,0.00000,1.00000), X(3.06205), Y(-24.26795), Z(32.73005)",
        )
        .unwrap();
        assert_eq!(r.tag, Tag::Command(80));
        let ResponseKind::Data(items) = r.kind else {
            panic!("data expected")
        };
        assert_eq!(items.number("X"), Some(3.06205));
        assert_eq!(items.number("Z"), Some(32.73005));
        assert_eq!(items.args_of("IJK").map(<[Item]>::len), Some(3));
        let r = parse_response(
            "00001 ! Error(3, 1502, \"00001 ChangeTool(#X#) : UNKNOWN TOOL\", \"Tool not found\")",
        )
        .unwrap();
        assert_eq!(
            r.kind,
            ResponseKind::Error(ServerError {
                severity: 3,
                code: 1502,
                location: "00001 ChangeTool(#X#) : UNKNOWN TOOL".into(),
                text: "Tool not found".into()
            })
        );
        let r = parse_response("00003 ! Error(3, 2500, GoTo, \"Machine limit\")").unwrap();
        assert!(matches!(r.kind, ResponseKind::Error(ref e) if e.location == "GoTo"));
        let r = parse_response("00010 # \"Probe1\"").unwrap();
        assert_eq!(r.kind, ResponseKind::Data(vec![Item::Str("Probe1".into())]));
        let r = parse_response("00002 # GetMachineClass(\"CartCMMWithRotaryTable\")").unwrap();
        let ResponseKind::Data(items) = r.kind else {
            panic!()
        };
        assert_eq!(
            items.text("GetMachineClass"),
            Some("CartCMMWithRotaryTable")
        );
        assert_eq!(parse_response("E0000 %").unwrap().tag, Tag::Unsolicited);
    }

    #[test]
    fn malformed_replies_name_the_column() {
        for (line, column) in [
            ("0001 &", 1),
            ("00001&", 6),
            ("00001 ?", 7),
            ("00001 & x", 9),
            ("00001 # X(1", 12),
            ("00001 # X(12345678901234567)", 11),
            ("00001 # \"open", 9),
            ("00001 ! Error(3)", 9),
            ("00001 # X(1)\u{7f}", 13),
        ] {
            let e = parse_response(line).unwrap_err();
            assert_eq!(e.column, column, "{line}: {e}");
        }
        let deep = format!("00001 # {}1{}", "(".repeat(40), ")".repeat(40));
        assert!(parse_response(&deep).is_err());
        assert!(parse_response(&"0".repeat(MAX_LINE + 1)).is_err());
    }

    #[test]
    fn an_error_without_its_location_field_is_read_with_none() {
        let r = parse_response("00003 ! Error(2, 1009, \"Air pressure out of range\")").unwrap();
        let ResponseKind::Error(e) = r.kind else {
            panic!("{r:?}")
        };
        assert_eq!((e.severity, e.code), (2, 1009));
        assert_eq!(e.text, "Air pressure out of range");
        assert!(e.location.is_empty());
        assert!(parse_response("00003 ! Error(2, 1009)").is_err());
        assert!(parse_response("00003 ! Error(2, 1009, a, b, c)").is_err());
    }

    #[test]
    fn commands_format_and_parse_back() {
        let c = Command::with(
            "PtMeas",
            vec![
                Item::num_call("X", 1.33),
                Item::num_call("Y", -26.0),
                Item::num_call("Z", 30.998),
                Item::call(
                    "IJK",
                    vec![Item::Number(0.0), Item::Number(0.0), Item::Number(1.0)],
                ),
            ],
        );
        let line = c.line(Tag::Command(80));
        assert_eq!(
            line,
            "00080 PtMeas(X(1.33), Y(-26), Z(30.998), IJK(0, 0, 1))"
        );
        assert_eq!(parse_command(&line).unwrap(), (Tag::Command(80), c));
        let (tag, c) = parse_command("E0011 OnMoveReportE(Time(0.5), X(), Y(), Z())").unwrap();
        assert_eq!(tag, Tag::Event(11));
        assert!(c.is_event());
        assert_eq!(
            parse_command("00007 ChangeTool(\"Probe1\")")
                .unwrap()
                .1
                .args,
            vec![Item::Str("Probe1".into())]
        );
        assert!(parse_command("E0001 Home()").is_err());
        assert!(parse_command("00001 Home() Home()").is_err());
        assert!(parse_command("00001 Tool.Name()").is_err());
    }
}
