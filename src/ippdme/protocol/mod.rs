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
//! One thing a file: `tag` the transaction tags, `item` the items of argument and data
//! lists (their 16-digit numbers, their wire text, reading them by key), `message` the
//! command and response lines as values and as the text they are sent as, `parse` reading a
//! whole line and `parser` the items within it; the unit tests are in `tests.rs`.

mod item;
mod message;
mod parse;
mod parser;
mod tag;

pub use item::{DataItems, Item, MAX_DIGITS, format_number, wire_text};
pub use message::{Command, Response, ResponseKind, ServerError};
pub use parse::{MAX_LINE, parse_command, parse_response};
pub use parser::SyntaxError;
pub use tag::Tag;

#[cfg(test)]
mod tests;
