//! [`Client`]: one connection to an I++ DME server and the state of its conversation (tags,
//! the buffer, the transaction under way, a transaction given up, the transcript), and the
//! state it shares with its abort handles; connecting, and what the caller reads of it.

use std::collections::VecDeque;
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU16, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use super::super::address::DEFAULT_ADDRESS;
use super::super::protocol::{ServerError, Tag};
use super::error::ClientError;
use super::limits::TRANSCRIPT_LINES;

/// One connection to an I++ DME server.
pub struct Client {
    pub(super) reader: TcpStream,
    pub(super) writer: Arc<Mutex<TcpStream>>,
    pub(super) shared: Arc<Shared>,
    pub(super) buf: Vec<u8>,
    /// The rest of an overlong line is being thrown away, up to its LF.
    pub(super) skipping: bool,
    pub(super) next_tag: u32,
    pub(super) timeout: Duration,
    /// Lines read for the transaction under way (for the timeout's message and the limit).
    pub(super) received: usize,
    /// The length of the last line read (bytes), for the data limit.
    pub(super) last_length: usize,
    /// A command sent whose transaction was given up before its `%`: the server may still
    /// carry it out, so `AbortE()` goes first when the session is cleared or ended.
    pub(super) unfinished: Option<Tag>,
    /// The tag of a transaction given up: its late lines are skipped until its `%`.
    pub(super) stale: Option<Tag>,
    /// Ending the session after a fault: garbage and other tags are skipped, not failed on.
    pub(super) closing: bool,
    pub(super) unsolicited: VecDeque<ServerError>,
    pub(super) transcript: VecDeque<String>,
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

    pub(super) fn note(&mut self, line: String) {
        if self.transcript.len() == TRANSCRIPT_LINES {
            self.transcript.pop_front();
        }
        self.transcript.push_back(line);
    }

    pub(super) fn command_tag(&mut self) -> Tag {
        self.next_tag = if self.next_tag >= 99_999 {
            1
        } else {
            self.next_tag + 1
        };
        Tag::Command(self.next_tag)
    }
}

/// What the client and its abort handles share: the next event tag and the abort under way.
pub(super) struct Shared {
    pub(super) next_event: AtomicU16,
    /// The tag of an `AbortE()` sent and not yet complete.
    pub(super) pending_abort: Mutex<Option<Tag>>,
    pub(super) abort_requested: AtomicBool,
}

impl Shared {
    pub(super) fn event_tag(&self) -> Tag {
        // E0001..E9999, wrapping; E0000 is the server's.
        let step = |n: u16| if n >= 9999 { 1 } else { n + 1 };
        let previous = self
            .next_event
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| Some(step(n)))
            .unwrap_or(0);
        let n = step(previous);
        Tag::Event(n)
    }
}
