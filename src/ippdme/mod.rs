//! I++ DME 1.4, the TCP text protocol through which a program drives a CMM (port 1294):
//! the line grammar ([`protocol`]) and a client ([`client`]) that the live measurement
//! (`crate::measure`) drives the probe with. The spec's text and NIST's own server to test
//! against are in the shared tools (`tools/ippdme-sim/`); docs/FORMATS.md, "Live
//! measurement", says which commands hexcal sends and in what order.

mod address;
pub mod client;
pub mod codes;
pub mod protocol;
pub mod server;

pub use address::{DEFAULT_ADDRESS, PORT};
pub use client::{AbortHandle, Client, ClientError, Reply};
pub use protocol::{Command, DataItems, Item, Response, ResponseKind, ServerError, Tag};
