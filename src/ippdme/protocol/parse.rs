//! Reading a whole line (spec 6.2): its characters, its tag, then a response's kind and data
//! or error, or a command's method call; the items within are read by `parser`.

use super::item::Item;
use super::message::{Command, Response, ResponseKind, ServerError};
use super::parser::{Parser, SyntaxError, syntax};
use super::tag::Tag;

/// Longest line either side may send, without its CR LF (spec 6.2).
pub const MAX_LINE: usize = 65_536;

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
