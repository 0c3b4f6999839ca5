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
//! One thing a file: this one the connection and its state; `limits` what is accepted of a
//! server, `error` the [`ClientError`], `lines` reading one checked line within the deadline,
//! `transaction` sending a command and reading its transaction to the `%`, `commands` the
//! typed commands, `abort` the [`AbortHandle`], `AbortE()` and the end after a fault.

use std::collections::VecDeque;
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU16, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use super::address::DEFAULT_ADDRESS;
use super::protocol::{ServerError, Tag};

mod abort;
mod commands;
mod error;
mod limits;
mod lines;
mod transaction;

pub use super::codes::EMERGENCY_STOP;
pub use abort::AbortHandle;
use abort::Shared;
pub use error::ClientError;
use limits::TRANSCRIPT_LINES;
pub use limits::{
    CLOSE_WAIT, MAX_DATA_BYTES, MAX_DATA_LINES, MAX_PT_MEAS_DATA, MAX_TRANSACTION_LINES,
};
pub use transaction::Reply;

#[cfg(test)]
mod tests;

/// One connection to an I++ DME server.
pub struct Client {
    reader: TcpStream,
    writer: Arc<Mutex<TcpStream>>,
    shared: Arc<Shared>,
    buf: Vec<u8>,
    /// The rest of an overlong line is being thrown away, up to its LF.
    skipping: bool,
    next_tag: u32,
    timeout: Duration,
    /// Lines read for the transaction under way (for the timeout's message and the limit).
    received: usize,
    /// The length of the last line read (bytes), for the data limit.
    last_length: usize,
    /// A command sent whose transaction was given up before its `%`: the server may still
    /// carry it out, so `AbortE()` goes first when the session is cleared or ended.
    unfinished: Option<Tag>,
    /// The tag of a transaction given up: its late lines are skipped until its `%`.
    stale: Option<Tag>,
    /// Ending the session after a fault: garbage and other tags are skipped, not failed on.
    closing: bool,
    unsolicited: VecDeque<ServerError>,
    transcript: VecDeque<String>,
}

impl Client {
    /// Connects to `host:port`; `timeout` bounds the connection and each transaction.
    pub fn connect(addr: &str, timeout: Duration) -> Result<Client, ClientError> {
        let fail = |reason: String| ClientError::Connect {
            addr: addr.to_string(),
            reason,
        };
        let addrs: Vec<_> = addr
            .to_socket_addrs()
            .map_err(|e| fail(format!("{e} (expected HOST:PORT, e.g. {DEFAULT_ADDRESS})")))?
            .collect();
        let mut last = fail("the address resolves to nothing".into());
        for a in addrs {
            match TcpStream::connect_timeout(&a, timeout) {
                Ok(stream) => {
                    return Self::from_stream(stream, timeout).map_err(|e| fail(e.to_string()));
                }
                Err(e) => last = fail(match e.kind() {
                    std::io::ErrorKind::ConnectionRefused => {
                        "connection refused: no server listens there (is the CMM server running?)"
                            .into()
                    }
                    std::io::ErrorKind::TimedOut | std::io::ErrorKind::WouldBlock => {
                        format!("no answer within {} s", timeout.as_secs_f64())
                    }
                    _ => e.to_string(),
                }),
            }
        }
        Err(last)
    }

    /// A client over a connected stream.
    pub fn from_stream(stream: TcpStream, timeout: Duration) -> std::io::Result<Client> {
        // One small line each way per transaction: Nagle's delay would cost ~40 ms each.
        stream.set_nodelay(true)?;
        let writer = stream.try_clone()?;
        Ok(Client {
            reader: stream,
            writer: Arc::new(Mutex::new(writer)),
            shared: Arc::new(Shared {
                next_event: AtomicU16::new(0),
                pending_abort: Mutex::new(None),
                abort_requested: AtomicBool::new(false),
            }),
            buf: Vec::with_capacity(4096),
            skipping: false,
            next_tag: 0,
            timeout,
            received: 0,
            last_length: 0,
            unfinished: None,
            stale: None,
            closing: false,
            unsolicited: VecDeque::new(),
            transcript: VecDeque::new(),
        })
    }

    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    pub fn abort_handle(&self) -> AbortHandle {
        AbortHandle {
            writer: Arc::clone(&self.writer),
            shared: Arc::clone(&self.shared),
        }
    }

    /// Whether `AbortE()` was sent since the last `ClearAllErrors()`.
    pub fn abort_requested(&self) -> bool {
        self.shared.abort_requested.load(Ordering::SeqCst)
    }

    /// Whether a command was given up before its transaction ended (the server may still
    /// be carrying it out).
    pub fn command_pending(&self) -> bool {
        self.unfinished.is_some()
    }

    /// The server's last unsolicited warnings (`E0000 ! …` of severity 0 or 1).
    pub fn unsolicited(&self) -> impl Iterator<Item = &ServerError> {
        self.unsolicited.iter()
    }

    /// The last lines sent (`> `) and received (`< `).
    pub fn transcript(&self) -> impl Iterator<Item = &str> {
        self.transcript.iter().map(String::as_str)
    }

    fn note(&mut self, line: String) {
        if self.transcript.len() == TRANSCRIPT_LINES {
            self.transcript.pop_front();
        }
        self.transcript.push_back(line);
    }

    fn command_tag(&mut self) -> Tag {
        self.next_tag = if self.next_tag >= 99_999 {
            1
        } else {
            self.next_tag + 1
        };
        Tag::Command(self.next_tag)
    }
}
