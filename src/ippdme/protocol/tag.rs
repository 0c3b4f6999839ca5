//! A transaction's tag (spec 6.2.1): the five characters that open every line, read and
//! written.

use std::fmt;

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
