//! The items of argument and data lists (spec 6.1.4): numbers, strings, names, calls and
//! groups; how they are written (numbers in at most [`MAX_DIGITS`] digits, text as the wire
//! may carry it) and how a data line's items are looked up by key ([`DataItems`]).

use std::fmt;

/// Most digits a number may have (spec 6.1.4.2, `Number`).
pub const MAX_DIGITS: usize = 16;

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

/// Items separated by `, `, as every list on the wire is written.
pub(super) fn write_list(f: &mut fmt::Formatter<'_>, items: &[Item]) -> fmt::Result {
    for (i, a) in items.iter().enumerate() {
        if i > 0 {
            f.write_str(", ")?;
        }
        write!(f, "{a}")?;
    }
    Ok(())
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
