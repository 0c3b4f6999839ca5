//! The QIF reader under the path it was first published at, `hexcal::io::qif`; the reader
//! itself is `io::features::qif`, beside the other features readers. A module of its own
//! rather than a `pub use` in `io`, so that `io` (whose children use its `FileError`) does
//! not depend on the reader that uses `FileError` too, which would close a cycle.

pub use super::features::qif::{looks_like_xml, parse_qif, read_qif};
