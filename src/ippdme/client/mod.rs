//! An I++ DME 1.4 client on a std TCP stream: one transaction at a time (spec 6.2.3: send,
//! read lines until the transaction's `%`), tags that wrap from 99999 to 00001, event tags
//! for the fast-queue commands, a deadline per transaction, the server's unsolicited `E0000`
//! lines (an error of severity 2 or more, or the emergency stop, stops the transaction at
//! once), and `AbortE()` from another thread through an [`AbortHandle`].
//!
//! What the server sends is hostile until checked: every line is printable ASCII of at most
//! [`MAX_LINE`](super::protocol::MAX_LINE) characters, a transaction brings at most a few
//! data lines (one `PtMeas`, [`MAX_PT_MEAS_DATA`]) and [`MAX_TRANSACTION_LINES`] lines in
//! all, so nothing it sends grows memory without bound. After a fault the link may still stand: [`Client::end_after_fault`]
//! ends the session as far as it does (`AbortE()` while a command is pending, then
//! `ClearAllErrors()` and `EndSession()`, each waiting at most [`CLOSE_WAIT`]).
//!
//! Every failure is a [`ClientError`] that names the command line it happened on and, when
//! the server said something, the server's words; the caller decides what to clear and end.
//!
//! One thing a file: `connection` the [`Client`] and its state; `limits` what is accepted of a
//! server, `error` the [`ClientError`], `lines` reading one checked line within the deadline,
//! `transaction` sending a command and reading its transaction to the `%`, `commands` the
//! typed commands, `abort` the [`AbortHandle`], `AbortE()` and the end after a fault.

mod abort;
mod commands;
mod connection;
mod error;
mod limits;
mod lines;
mod transaction;

pub use super::codes::EMERGENCY_STOP;
pub use abort::AbortHandle;
pub use connection::Client;
pub use error::ClientError;
pub use limits::{
    CLOSE_WAIT, MAX_DATA_BYTES, MAX_DATA_LINES, MAX_PT_MEAS_DATA, MAX_TRANSACTION_LINES,
};
pub use transaction::Reply;

#[cfg(test)]
mod tests;
