//! The `ServerError` this server sends: a predefined error (`crate::ippdme::codes`) with its
//! spec text and default severity, and a location that fits the protocol.

use super::super::codes::spec_error;
use super::super::protocol::ServerError;

/// Longest third field of an error: what was wrong is said in a line or two, and a
/// message quoting a whole overlong line must not itself pass the line limit.
const MAX_LOCATION: usize = 2_000;

/// Printable ASCII without double quotes (spec 6.1.1 and the `String` of 6.1.4.2), for
/// text that comes from elsewhere (file names, messages of the machine).
pub(super) fn protocol_text(s: &str, max: usize) -> String {
    let mut out = String::with_capacity(s.len().min(max));
    for c in s.chars() {
        match c {
            '"' => out.push('\''),
            ' '..='~' => out.push(c),
            '…' => out.push_str("..."),
            '–' | '—' | '−' => out.push('-'),
            'µ' | 'μ' => out.push('u'),
            '\t' | '\n' | '\r' => out.push(' '),
            _ => out.push('?'),
        }
        if out.len() >= max {
            out.truncate(max);
            out.push_str("...");
            break;
        }
    }
    out
}

/// A predefined error with its default severity, and where and why in the third field.
pub fn error(code: u16, location: impl AsRef<str>) -> ServerError {
    let (severity, text) = spec_error(code).unwrap_or((3, "Error"));
    ServerError {
        severity,
        code,
        location: protocol_text(location.as_ref(), MAX_LOCATION),
        text: text.to_string(),
    }
}
