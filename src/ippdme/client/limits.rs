//! What the client accepts of a server, so that nothing it sends grows memory without bound,
//! and how long it waits while ending a session after a fault.

use std::time::Duration;

/// How many lines of the conversation the client keeps for messages and the window.
pub(super) const TRANSCRIPT_LINES: usize = 400;

/// Data lines one `PtMeas` may bring before the transaction is given up (the spec gives
/// one; a second one fails the touch, see [`Client::pt_meas`]).
pub const MAX_PT_MEAS_DATA: usize = 8;
/// Data lines any other transaction may bring (`EnumTools()`, `EnumAllProp()`).
pub const MAX_DATA_LINES: usize = 1024;
/// Lines of every kind read for one transaction: its own, events, warnings.
pub const MAX_TRANSACTION_LINES: usize = 4096;
/// Bytes of data lines kept for one transaction.
pub const MAX_DATA_BYTES: usize = 1 << 20;
/// Unsolicited warnings kept (the oldest are dropped).
pub(super) const UNSOLICITED_KEPT: usize = 64;
/// The longest wait of each command sent to end a session after a fault.
pub const CLOSE_WAIT: Duration = Duration::from_secs(2);
