//! An I++ DME 1.4 client on a std TCP stream: one transaction at a time (spec 6.2.3: send,
//! read lines until the transaction's `%`), tags that wrap from 99999 to 00001, event tags
//! for the fast-queue commands, a deadline per transaction, the server's unsolicited `E0000`
//! lines (an error of severity 2 or more, or the emergency stop, stops the transaction at
//! once), and `AbortE()` from another thread through an [`AbortHandle`].
//!
//! What the server sends is hostile until checked: every line is printable ASCII of at most
//! [`MAX_LINE`] characters, a transaction brings at most a few data lines (one `PtMeas`,
//! [`MAX_PT_MEAS_DATA`]) and [`MAX_TRANSACTION_LINES`] lines in all, so nothing it sends
//! grows memory without bound. After a fault the link may still stand: [`Client::end_after_fault`]
//! ends the session as far as it does (`AbortE()` while a command is pending, then
//! `ClearAllErrors()` and `EndSession()`, each waiting at most [`CLOSE_WAIT`]).
//!
//! Every failure is a [`ClientError`] that names the command line it happened on and, when
//! the server said something, the server's words; the caller decides what to clear and end.

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU16, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use nalgebra::Vector3;

use super::protocol::{
    Command, DataItems, Item, MAX_LINE, Response, ResponseKind, ServerError, SyntaxError, Tag,
    parse_response,
};

/// How many lines of the conversation the client keeps for messages and the window.
const TRANSCRIPT_LINES: usize = 400;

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
const UNSOLICITED_KEPT: usize = 64;
/// The longest wait of each command sent to end a session after a fault.
pub const CLOSE_WAIT: Duration = Duration::from_secs(2);
/// "Emergency stop" (spec 8.2): a stop whatever severity the server gives it.
pub const EMERGENCY_STOP: u16 = 500;

/// Why a command did not give its answer.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error("cannot reach the CMM server at {addr}: {reason}")]
    Connect { addr: String, reason: String },
    #[error("{command}: no answer from the server within {seconds} s")]
    Timeout { command: String, seconds: f64 },
    #[error(
        "{command}: the reply did not end within {seconds} s ({lines} line(s) received, no '%')"
    )]
    Incomplete {
        command: String,
        seconds: f64,
        lines: usize,
    },
    #[error("{command}: the server closed the connection")]
    Closed { command: String },
    #[error("{command}: {error}")]
    Io {
        command: String,
        error: std::io::Error,
    },
    #[error("{command}: the server sent a malformed line ({error}): {line}")]
    Malformed {
        command: String,
        line: String,
        error: SyntaxError,
    },
    #[error("{command}: the server sent a line of more than {MAX_LINE} characters")]
    LineTooLong { command: String },
    #[error("{command}: the server answered with another transaction's tag {got}: {line}")]
    WrongTag {
        command: String,
        got: String,
        line: String,
    },
    #[error("{command}: the server sent {what}; the transaction is given up")]
    TooMuch { command: String, what: String },
    #[error("{command}: the server reports {error}")]
    Server { command: String, error: ServerError },
    /// An unsolicited error event (severity 2 or more, or the emergency stop) while the
    /// command ran: whatever it was doing is not to be trusted.
    #[error("{command}: the server stopped: {error}")]
    Stopped { command: String, error: ServerError },
    #[error("{command}: the reply has no {key}: {line}")]
    MissingData {
        command: String,
        key: String,
        line: String,
    },
    /// The reply came whole but its data cannot be taken as they are.
    #[error("{command}: {reason}: {line}")]
    BadData {
        command: String,
        reason: String,
        line: String,
    },
    #[error("{command}: aborted (AbortE)")]
    Aborted { command: String },
}

impl ClientError {
    /// The server's error, when the failure is one the server reported.
    pub fn server_error(&self) -> Option<&ServerError> {
        match self {
            ClientError::Server { error, .. } | ClientError::Stopped { error, .. } => Some(error),
            _ => None,
        }
    }

    /// Whether the conversation is in a known state and may go on after `ClearAllErrors()`;
    /// after a timeout, garbage on the line or a flood it may not (the session is ended,
    /// see [`ClientError::link_stands`]).
    pub fn connection_usable(&self) -> bool {
        matches!(
            self,
            ClientError::Server { .. }
                | ClientError::Stopped { .. }
                | ClientError::MissingData { .. }
                | ClientError::BadData { .. }
                | ClientError::Aborted { .. }
        )
    }

    /// Whether the connection may still carry the commands that end the session; only a
    /// connection that is refused, closed or broken does not.
    pub fn link_stands(&self) -> bool {
        !matches!(
            self,
            ClientError::Connect { .. } | ClientError::Closed { .. } | ClientError::Io { .. }
        )
    }
}

/// What a completed transaction returned.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Reply {
    /// The data lines (`#`), in order.
    pub data: Vec<Vec<Item>>,
    /// Errors of severity 0 and 1: the transaction completed all the same.
    pub warnings: Vec<ServerError>,
}

impl Reply {
    /// Every item of every data line.
    pub fn items(&self) -> impl Iterator<Item = &Item> {
        self.data.iter().flatten()
    }
}

struct Shared {
    next_event: AtomicU16,
    /// The tag of an `AbortE()` sent and not yet complete.
    pending_abort: Mutex<Option<Tag>>,
    abort_requested: AtomicBool,
}

impl Shared {
    fn event_tag(&self) -> Tag {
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

/// Sends `AbortE()` from any thread while the client waits for a reply.
#[derive(Clone)]
pub struct AbortHandle {
    writer: Arc<Mutex<TcpStream>>,
    shared: Arc<Shared>,
}

impl AbortHandle {
    /// Asks the server to stop all motion and pending transactions (spec 6.3.1.5). The
    /// transaction in flight then fails with [`ClientError::Aborted`].
    pub fn abort(&self) -> std::io::Result<()> {
        self.shared.abort_requested.store(true, Ordering::SeqCst);
        let tag = self.shared.event_tag();
        if let Ok(mut pending) = self.shared.pending_abort.lock() {
            *pending = Some(tag);
        }
        let line = format!("{} AbortE()\r\n", tag);
        let mut w = self
            .writer
            .lock()
            .map_err(|_| std::io::Error::other("the client's writer is poisoned"))?;
        w.write_all(line.as_bytes())
    }
}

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

fn shorten(line: &str) -> String {
    const MAX: usize = 200;
    if line.len() <= MAX {
        line.to_string()
    } else {
        let mut end = MAX;
        while !line.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}… ({} characters)", &line[..end], line.len())
    }
}

/// Where a line that is not the transaction's own arrived.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Before the transaction's `&`: a severe unsolicited error is the command's refusal.
    BeforeAck,
    /// After it: a severe unsolicited error stops the command.
    Running,
    /// Waiting for an `AbortE()` to complete: only the emergency stop stops.
    Aborting,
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
            .map_err(|e| fail(format!("{e} (expected HOST:PORT, e.g. 127.0.0.1:1294)")))?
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

    /// Reads one line within the deadline: printable ASCII (spec 6.1.1), at most
    /// [`MAX_LINE`] characters; the rest of an overlong line is skipped.
    fn read_line(&mut self, command: &str, deadline: Instant) -> Result<String, ClientError> {
        loop {
            let newline = self.buf.iter().position(|&b| b == b'\n');
            if self.skipping {
                match newline {
                    Some(end) => {
                        self.buf.drain(..=end);
                        self.skipping = false;
                        continue;
                    }
                    None => self.buf.clear(),
                }
            } else if let Some(end) = newline {
                let mut line: Vec<u8> = self.buf.drain(..=end).collect();
                line.pop();
                // The spec's terminator is CR LF; a bare LF is tolerated.
                if line.last() == Some(&b'\r') {
                    line.pop();
                }
                self.received += 1;
                self.last_length = line.len();
                if line.len() > MAX_LINE {
                    return Err(ClientError::LineTooLong {
                        command: command.to_string(),
                    });
                }
                return self.checked_text(command, line);
            } else if self.buf.len() > MAX_LINE + 2 {
                self.buf.clear();
                self.skipping = true;
                self.received += 1;
                return Err(ClientError::LineTooLong {
                    command: command.to_string(),
                });
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(self.timeout_error(command));
            }
            self.reader
                .set_read_timeout(Some(deadline - now))
                .map_err(|error| ClientError::Io {
                    command: command.to_string(),
                    error,
                })?;
            let mut chunk = [0u8; 8192];
            match self.reader.read(&mut chunk) {
                Ok(0) => {
                    return Err(ClientError::Closed {
                        command: command.to_string(),
                    });
                }
                Ok(n) => self.buf.extend_from_slice(&chunk[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    return Err(self.timeout_error(command));
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::ConnectionReset
                            | std::io::ErrorKind::ConnectionAborted
                            | std::io::ErrorKind::BrokenPipe
                    ) =>
                {
                    return Err(ClientError::Closed {
                        command: command.to_string(),
                    });
                }
                Err(error) => {
                    return Err(ClientError::Io {
                        command: command.to_string(),
                        error,
                    });
                }
            }
        }
    }

    /// The line as text, refused with the first byte that is not printable ASCII named as
    /// it came (a 0xFF is 0xFF, not the replacement character's first byte).
    fn checked_text(&mut self, command: &str, line: Vec<u8>) -> Result<String, ClientError> {
        let bad = line
            .iter()
            .position(|b| !(32..=126).contains(b))
            .map(|i| (i, line[i]));
        let Some((i, byte)) = bad else {
            // Printable ASCII is UTF-8 as it is.
            let text = String::from_utf8_lossy(&line).into_owned();
            self.note(format!("< {}", shorten(&text)));
            return Ok(text);
        };
        // Shown with each byte that is not printable ASCII written \xHH, as it came.
        let text: String = line
            .iter()
            .map(|&b| {
                if (32..=126).contains(&b) {
                    char::from(b).to_string()
                } else {
                    format!("\\x{b:02X}")
                }
            })
            .collect();
        self.note(format!("< {}", shorten(&text)));
        Err(ClientError::Malformed {
            command: command.to_string(),
            line: shorten(&text),
            error: SyntaxError {
                column: i + 1,
                reason: format!("character 0x{byte:02X} is not printable ASCII"),
            },
        })
    }

    fn timeout_error(&self, command: &str) -> ClientError {
        let seconds = self.timeout.as_secs_f64();
        if self.received == 0 {
            ClientError::Timeout {
                command: command.to_string(),
                seconds,
            }
        } else {
            ClientError::Incomplete {
                command: command.to_string(),
                seconds,
                lines: self.received,
            }
        }
    }

    fn read_response(&mut self, command: &str, deadline: Instant) -> Result<Response, ClientError> {
        let line = self.read_line(command, deadline)?;
        parse_response(&line).map_err(|error| ClientError::Malformed {
            command: command.to_string(),
            line: shorten(&line),
            error,
        })
    }

    /// Reads the next response line; while the session is ended after a fault, lines that
    /// cannot be read are skipped.
    fn next_response(&mut self, command: &str, deadline: Instant) -> Result<Response, ClientError> {
        loop {
            if self.received >= MAX_TRANSACTION_LINES {
                return Err(
                    self.too_much(command, format!("more than {MAX_TRANSACTION_LINES} lines"))
                );
            }
            match self.read_response(command, deadline) {
                Err(ClientError::Malformed { .. } | ClientError::LineTooLong { .. })
                    if self.closing => {}
                other => return other,
            }
        }
    }

    fn too_much(&self, command: &str, what: String) -> ClientError {
        ClientError::TooMuch {
            command: command.to_string(),
            what,
        }
    }

    /// Handles a line that is not the current transaction's; `Ok(true)` when it was the
    /// completion of a pending `AbortE()`.
    fn side_line(
        &mut self,
        r: Response,
        command: &str,
        line: &str,
        phase: Phase,
    ) -> Result<bool, ClientError> {
        let pending = self.shared.pending_abort.lock().ok().and_then(|p| *p);
        match r.tag {
            Tag::Unsolicited => {
                if let ResponseKind::Error(error) = r.kind {
                    let stop = error.code == EMERGENCY_STOP
                        || (phase == Phase::Running && error.needs_clear());
                    if stop && !self.closing {
                        return Err(ClientError::Stopped {
                            command: command.to_string(),
                            error,
                        });
                    }
                    // A refusal before the Ack (an illegal tag, two commands in one read)
                    // comes as an unsolicited error and no transaction follows.
                    if phase == Phase::BeforeAck && error.needs_clear() && !self.closing {
                        return Err(ClientError::Server {
                            command: command.to_string(),
                            error,
                        });
                    }
                    if self.unsolicited.len() == UNSOLICITED_KEPT {
                        self.unsolicited.pop_front();
                    }
                    self.unsolicited.push_back(error);
                }
                Ok(false)
            }
            t if Some(t) == pending => {
                if r.kind == ResponseKind::Complete {
                    if let Ok(mut p) = self.shared.pending_abort.lock() {
                        *p = None;
                    }
                    return Ok(true);
                }
                Ok(false)
            }
            // Daemons (OnMoveReportE and the like) report with their event tags.
            Tag::Event(_) => Ok(false),
            t if Some(t) == self.stale => {
                if r.kind == ResponseKind::Complete {
                    self.stale = None;
                }
                Ok(false)
            }
            _ if self.closing => Ok(false),
            t => Err(ClientError::WrongTag {
                command: command.to_string(),
                got: t.to_string(),
                line: shorten(line),
            }),
        }
    }

    /// Sends one command and reads its transaction to the end. An error of severity 2 or
    /// more fails it with [`ClientError::Server`]; lesser ones are warnings in the reply.
    /// An unsolicited error of severity 2 or more after the `&` (or an emergency stop at any
    /// time) fails it at once with [`ClientError::Stopped`].
    pub fn transact(&mut self, command: &Command) -> Result<Reply, ClientError> {
        let tag = if command.is_event() {
            self.shared.event_tag()
        } else {
            self.command_tag()
        };
        let line = command.line(tag);
        let deadline = Instant::now() + self.timeout;
        self.received = 0;
        // After an AbortE the server takes nothing before its completion (spec 6.3.1.5).
        if self.abort_pending() {
            self.finish_abort(&line, deadline)?;
        }
        if self.abort_requested() && command.name != "ClearAllErrors" {
            return Err(ClientError::Aborted { command: line });
        }
        self.note(format!("> {}", shorten(&line)));
        self.send(&line)?;
        self.received = 0;
        let result = self.read_transaction(command, tag, &line, deadline);
        // Given up before its '%' (a refusal is complete): the server may still carry it out.
        if let Err(e) = &result
            && !matches!(e, ClientError::Server { .. })
        {
            self.unfinished = Some(tag);
            self.stale = Some(tag);
        }
        // An AbortE() sent meanwhile ends the transaction, whether the server answered it
        // with "Transaction aborted" or let it finish.
        let complete = matches!(result, Ok(_) | Err(ClientError::Server { .. }));
        if complete && self.abort_requested() && command.name != "ClearAllErrors" {
            return Err(ClientError::Aborted { command: line });
        }
        result
    }

    fn send(&mut self, line: &str) -> Result<(), ClientError> {
        let mut w = self.writer.lock().map_err(|_| ClientError::Io {
            command: line.to_string(),
            error: std::io::Error::other("the client's writer is poisoned"),
        })?;
        let mut bytes = line.as_bytes().to_vec();
        bytes.extend_from_slice(b"\r\n");
        w.write_all(&bytes).map_err(|error| match error.kind() {
            std::io::ErrorKind::BrokenPipe
            | std::io::ErrorKind::ConnectionReset
            | std::io::ErrorKind::ConnectionAborted => ClientError::Closed {
                command: line.to_string(),
            },
            _ => ClientError::Io {
                command: line.to_string(),
                error,
            },
        })
    }

    /// Reads the lines of the transaction `tag` to its `%`, within the limits.
    fn read_transaction(
        &mut self,
        command: &Command,
        tag: Tag,
        line: &str,
        deadline: Instant,
    ) -> Result<Reply, ClientError> {
        let max_data = if command.name == "PtMeas" {
            MAX_PT_MEAS_DATA
        } else {
            MAX_DATA_LINES
        };
        let mut reply = Reply::default();
        let mut failure: Option<ServerError> = None;
        let mut acked = false;
        let mut data_bytes = 0;
        loop {
            let r = self.next_response(line, deadline)?;
            if r.tag != tag {
                let text = self.last_received();
                let phase = if acked {
                    Phase::Running
                } else {
                    Phase::BeforeAck
                };
                self.side_line(r, line, &text, phase)?;
                continue;
            }
            match r.kind {
                ResponseKind::Ack => acked = true,
                ResponseKind::Data(items) => {
                    data_bytes += self.last_length;
                    if reply.data.len() >= max_data {
                        return Err(self.too_much(line, format!("more than {max_data} data lines")));
                    }
                    if data_bytes > MAX_DATA_BYTES {
                        return Err(self
                            .too_much(line, format!("more than {MAX_DATA_BYTES} bytes of data")));
                    }
                    reply.data.push(items);
                }
                ResponseKind::Error(e) => {
                    if e.needs_clear() {
                        failure.get_or_insert(e);
                    } else {
                        reply.warnings.push(e);
                    }
                }
                ResponseKind::Complete => break,
            }
        }
        match failure {
            Some(error) => Err(ClientError::Server {
                command: line.to_string(),
                error,
            }),
            None => Ok(reply),
        }
    }

    /// Reads until the pending `AbortE()` is complete.
    fn finish_abort(&mut self, command: &str, deadline: Instant) -> Result<(), ClientError> {
        loop {
            let r = self.next_response(command, deadline)?;
            let text = self.last_received();
            // Lines of the aborted transaction may still arrive: they are over.
            if matches!(r.tag, Tag::Command(_)) {
                continue;
            }
            if self.side_line(r, command, &text, Phase::Aborting)? {
                // Whatever was pending is stopped now.
                self.unfinished = None;
                return Ok(());
            }
        }
    }

    fn one_line<'a>(
        &self,
        reply: &'a Reply,
        command: &str,
        key: &str,
    ) -> Result<&'a [Item], ClientError> {
        reply
            .data
            .first()
            .map(Vec::as_slice)
            .ok_or_else(|| ClientError::MissingData {
                command: command.to_string(),
                key: format!("{key}(..)"),
                line: "(no data line)".into(),
            })
    }

    fn missing(&self, command: &str, key: &str, items: &[Item]) -> ClientError {
        let line = items
            .iter()
            .map(Item::to_string)
            .collect::<Vec<_>>()
            .join(", ");
        ClientError::MissingData {
            command: command.to_string(),
            key: format!("{key}(..)"),
            line: shorten(&line),
        }
    }

    /// The last line received, as the server sent it (shortened).
    fn last_received(&self) -> String {
        let last = self.transcript.back().map_or("", String::as_str);
        last.strip_prefix("< ").unwrap_or(last).to_string()
    }

    fn last_command(&self) -> String {
        self.transcript
            .iter()
            .rev()
            .find_map(|l| l.strip_prefix("> "))
            .unwrap_or("")
            .to_string()
    }

    fn simple(&mut self, name: &str) -> Result<Reply, ClientError> {
        self.transact(&Command::new(name))
    }

    pub fn start_session(&mut self) -> Result<(), ClientError> {
        self.simple("StartSession").map(drop)
    }

    pub fn end_session(&mut self) -> Result<(), ClientError> {
        self.simple("EndSession").map(drop)
    }

    /// `GetDMEVersion()`: the version string, as `DMEVersion("1.4")`.
    pub fn dme_version(&mut self) -> Result<String, ClientError> {
        let reply = self.simple("GetDMEVersion")?;
        let cmd = self.last_command();
        let items = self.one_line(&reply, &cmd, "DMEVersion")?;
        items
            .text("DMEVersion")
            .map(str::to_string)
            .ok_or_else(|| self.missing(&cmd, "DMEVersion", items))
    }

    /// `GetMachineClass()`: `CartCMM` or `CartCMMWithRotaryTable`.
    pub fn machine_class(&mut self) -> Result<String, ClientError> {
        let reply = self.simple("GetMachineClass")?;
        let cmd = self.last_command();
        let items = self.one_line(&reply, &cmd, "GetMachineClass")?;
        items
            .text("GetMachineClass")
            .map(str::to_string)
            .ok_or_else(|| self.missing(&cmd, "GetMachineClass", items))
    }

    pub fn home(&mut self) -> Result<(), ClientError> {
        self.simple("Home").map(drop)
    }

    pub fn is_homed(&mut self) -> Result<bool, ClientError> {
        let reply = self.simple("IsHomed")?;
        let cmd = self.last_command();
        let items = self.one_line(&reply, &cmd, "IsHomed")?;
        items
            .number("IsHomed")
            .map(|x| x != 0.0)
            .ok_or_else(|| self.missing(&cmd, "IsHomed", items))
    }

    /// `EnumTools()`: one name a data line.
    pub fn enum_tools(&mut self) -> Result<Vec<String>, ClientError> {
        let reply = self.simple("EnumTools")?;
        Ok(reply
            .data
            .iter()
            .filter_map(|items| items.first().and_then(Item::as_text).map(str::to_string))
            .collect())
    }

    pub fn change_tool(&mut self, name: &str) -> Result<(), ClientError> {
        self.transact(&Command::with("ChangeTool", vec![Item::Str(name.into())]))
            .map(drop)
    }

    /// `OnPtMeasReport(key(), …)`.
    pub fn on_pt_meas_report(&mut self, keys: &[&str]) -> Result<(), ClientError> {
        let args = keys.iter().map(|k| Item::empty_call(k)).collect();
        self.transact(&Command::with("OnPtMeasReport", args))
            .map(drop)
    }

    /// `SetProp(path(value))`, e.g. `Tool.GoToPar.Speed`.
    pub fn set_prop(&mut self, path: &str, value: f64) -> Result<(), ClientError> {
        self.transact(&Command::with("SetProp", vec![Item::num_call(path, value)]))
            .map(drop)
    }

    fn xyz(p: &Vector3<f64>) -> Vec<Item> {
        vec![
            Item::num_call("X", p.x),
            Item::num_call("Y", p.y),
            Item::num_call("Z", p.z),
        ]
    }

    /// The point `X(..)`, `Y(..)`, `Z(..)` of a reply's data: each a number (a `X(nan)` is
    /// named as what it is, not as missing).
    fn point_of(&self, items: &[Item], cmd: &str) -> Result<Vector3<f64>, ClientError> {
        let get = |k: &str| match items.args_of(k) {
            None => Err(self.missing(cmd, k, items)),
            Some([Item::Number(x)]) => Ok(*x),
            Some(args) => Err(ClientError::BadData {
                command: cmd.to_string(),
                reason: format!(
                    "{k}({}) is not a number",
                    args.iter()
                        .map(Item::to_string)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                line: shorten(
                    &items
                        .iter()
                        .map(Item::to_string)
                        .collect::<Vec<_>>()
                        .join(", "),
                ),
            }),
        };
        Ok(Vector3::new(get("X")?, get("Y")?, get("Z")?))
    }

    /// `PtMeas(X, Y, Z, IJK)`: the reported point (after `OnPtMeasReport(X(), Y(), Z(), …)`).
    /// A reply of more than one data line is refused ([`ClientError::BadData`]): which of
    /// them is the touch cannot be told.
    pub fn pt_meas(
        &mut self,
        target: &Vector3<f64>,
        ijk: &Vector3<f64>,
    ) -> Result<Vector3<f64>, ClientError> {
        let mut args = Self::xyz(target);
        args.push(Item::call(
            "IJK",
            vec![
                Item::Number(ijk.x),
                Item::Number(ijk.y),
                Item::Number(ijk.z),
            ],
        ));
        let reply = self.transact(&Command::with("PtMeas", args))?;
        let cmd = self.last_command();
        if reply.data.len() > 1 {
            return Err(ClientError::BadData {
                command: cmd,
                reason: format!(
                    "{} data lines for one touch (the spec gives one)",
                    reply.data.len()
                ),
                line: shorten(
                    &reply
                        .data
                        .iter()
                        .map(|l| l.iter().map(Item::to_string).collect::<Vec<_>>().join(", "))
                        .collect::<Vec<_>>()
                        .join(" | "),
                ),
            });
        }
        let items = self.one_line(&reply, &cmd, "X")?;
        self.point_of(items, &cmd)
    }

    /// `GoTo(X, Y, Z)`.
    pub fn goto(&mut self, target: &Vector3<f64>) -> Result<(), ClientError> {
        self.transact(&Command::with("GoTo", Self::xyz(target)))
            .map(drop)
    }

    /// `Get(X(), Y(), Z())`: the active tool's position.
    pub fn position(&mut self) -> Result<Vector3<f64>, ClientError> {
        let args = ["X", "Y", "Z"].map(Item::empty_call).to_vec();
        let reply = self.transact(&Command::with("Get", args))?;
        let cmd = self.last_command();
        let items: Vec<Item> = reply.items().cloned().collect();
        self.point_of(&items, &cmd)
    }

    /// `GetErrStatusE()`: whether the server is in an error state.
    pub fn err_status(&mut self) -> Result<bool, ClientError> {
        let reply = self.simple("GetErrStatusE")?;
        let cmd = self.last_command();
        let items = self.one_line(&reply, &cmd, "ErrStatus")?;
        items
            .number("ErrStatus")
            .map(|x| x != 0.0)
            .ok_or_else(|| self.missing(&cmd, "ErrStatus", items))
    }

    /// `ClearAllErrors()`; also ends the client's own aborted state. A command given up
    /// before its end is stopped first with `AbortE()`, so that nothing the server may still
    /// be doing goes on after the errors are cleared.
    pub fn clear_all_errors(&mut self) -> Result<(), ClientError> {
        if self.unfinished.is_some() && !self.abort_pending() {
            self.abort()?;
        }
        let r = self.simple("ClearAllErrors").map(drop);
        if r.is_ok() {
            self.shared.abort_requested.store(false, Ordering::SeqCst);
        }
        r
    }

    fn abort_pending(&self) -> bool {
        self.shared
            .pending_abort
            .lock()
            .ok()
            .and_then(|p| *p)
            .is_some()
    }

    /// Sends `AbortE()` and waits for its completion (for callers on this thread).
    pub fn abort(&mut self) -> Result<(), ClientError> {
        let handle = self.abort_handle();
        handle.abort().map_err(|error| ClientError::Io {
            command: "AbortE()".into(),
            error,
        })?;
        let deadline = Instant::now() + self.timeout;
        self.received = 0;
        self.finish_abort("AbortE()", deadline)
    }

    /// Ends the session after a fault, as far as the link allows: `AbortE()` when a command
    /// is pending, then `ClearAllErrors()` and `EndSession()`, each waiting at most
    /// [`CLOSE_WAIT`] (or the timeout, when shorter), lines that cannot be read skipped
    /// meanwhile. Each is sent whatever became of the one before: the session is over.
    pub fn end_after_fault(&mut self) {
        let timeout = self.timeout;
        self.timeout = timeout.min(CLOSE_WAIT);
        self.closing = true;
        if self.unfinished.is_some() || self.abort_pending() {
            let _ = self.abort();
        }
        // An abort that never completed must not hold the next commands back.
        if let Ok(mut p) = self.shared.pending_abort.lock() {
            *p = None;
        }
        self.unfinished = None;
        self.shared.abort_requested.store(false, Ordering::SeqCst);
        let _ = self.simple("ClearAllErrors");
        self.shared.abort_requested.store(false, Ordering::SeqCst);
        let _ = self.end_session();
        self.closing = false;
        self.timeout = timeout;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair() -> Client {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let stream = TcpStream::connect(listener.local_addr().unwrap()).unwrap();
        Client::from_stream(stream, Duration::from_secs(1)).unwrap()
    }

    #[test]
    fn command_tags_wrap_from_99999_to_00001_and_event_tags_from_e9999_to_e0001() {
        let mut c = pair();
        assert_eq!(c.command_tag(), Tag::Command(1));
        c.next_tag = 99_998;
        assert_eq!(c.command_tag(), Tag::Command(99_999));
        assert_eq!(c.command_tag(), Tag::Command(1));
        assert_eq!(c.shared.event_tag(), Tag::Event(1));
        c.shared.next_event.store(9_998, Ordering::SeqCst);
        assert_eq!(c.shared.event_tag(), Tag::Event(9_999));
        assert_eq!(c.shared.event_tag(), Tag::Event(1));
    }
}
