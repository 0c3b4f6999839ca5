//! I++ DME 1.4, the TCP text protocol through which a program drives a CMM (port 1294):
//! the line grammar ([`protocol`]), a client ([`client`]) that the live measurement
//! (`crate::measure`) drives the probe with, a server ([`server`]) over a simulated machine,
//! the spec's error numbers that all three share ([`codes`]) and where a server listens
//! (`address`). NIST's own server to test against, with its recorded sessions, is in
//! `tests/fixtures/ippdme-sim/` (its README says what a client meets there); docs/FORMATS.md,
//! "Live measurement", says which commands hexcal sends and in what order.

mod address;
pub mod client;
pub mod codes;
pub mod protocol;
pub mod server;

pub use address::{DEFAULT_ADDRESS, PORT};
pub use client::{AbortHandle, Client, ClientError, Reply};
pub use protocol::{Command, DataItems, Item, Response, ResponseKind, ServerError, Tag};
