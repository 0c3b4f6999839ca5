//! An I++ DME 1.4 server on std TCP over any [`Machine`]: the simulated CMM of
//! `hexcal simulate --serve-ippdme` (`crate::sim::cmm_world`), and a server the client's
//! tests run in-process ([`spawn`]). It answers as the spec says: every command line gets
//! its Ack (`&`), then its data (`#`) or errors (`!`), then Transaction complete (`%`); a
//! line that is no command line at all (a malformed tag, a bare LF, a character outside
//! 32..126, more than 65,536 characters) gets one unsolicited `E0000 !` error and no
//! transaction. An error of severity 2 or more puts the session in an error state in which
//! everything but `ClearAllErrors()` (and the status queries the spec allows there) is
//! refused with 0514 until it comes; `AbortE()` does the same (spec 6.3.1.5).
//!
//! One client at a time; after a disconnect the next is accepted, with the machine's state
//! (homed, active tool, its parameters) kept and the session ended. Commands run to the end
//! before the next line is read, so a transaction never overlaps another. Error codes,
//! severities and texts come from the spec's list (section 8.2); the third field names the
//! method and what was wrong. Where the spec names no code, NIST's server's choice is taken
//! (0507 for a command out of context: no session, not homed, a tool that cannot measure).
//! The conversation can be logged line by line ([`Server::with_log`], [`MemoryLog`]), as
//! NIST's server logs it.
//!
//! This file has the server, its state and the TCP loop; `commands` runs each command,
//! `tools` holds the tool changer's table and parameters, `machine` the trait a machine
//! implements, `errors` the errors it sends (their numbers are `ippdme::codes`).

use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

use nalgebra::Vector3;

use super::protocol::{
    Command, Item, MAX_LINE, Response, ResponseKind, ServerError, Tag, parse_command,
};

mod commands;
mod errors;
mod machine;
mod tools;

pub use super::codes;
pub use super::codes::spec_error;
use super::codes::*;
pub use errors::error;
pub use machine::{Machine, MachineError, Probing};
use tools::{
    DEFAULT_PARAMS, DEFAULT_REPORT, RESERVED_TOOLS, ReportKey, Sub, TOOLS, ToolParams, ToolSpec,
    reset_params,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Readiness {
    Ready,
    /// After an error of severity 2 or more.
    Erred,
    /// After `AbortE()`.
    Aborted,
}

/// The protocol state besides the machine.
#[derive(Debug, Clone)]
struct State {
    in_session: bool,
    readiness: Readiness,
    homed: bool,
    tool: usize,
    params: [ToolParams; TOOLS.len()],
    report: Vec<ReportKey>,
    user_enabled: bool,
}

impl Default for State {
    fn default() -> Self {
        State {
            in_session: false,
            readiness: Readiness::Ready,
            homed: false,
            tool: 0,
            params: [DEFAULT_PARAMS; TOOLS.len()],
            report: DEFAULT_REPORT.to_vec(),
            user_enabled: false,
        }
    }
}

/// An I++ DME server over a machine. [`Server::answer`] is the protocol on one line;
/// [`Server::serve`] the TCP loop around it.
pub struct Server<M> {
    machine: M,
    state: State,
    log: Option<Box<dyn Write + Send>>,
}

/// A command's answer between its Ack and its Transaction complete.
type Lines = Vec<ResponseKind>;

impl<M: Machine> Server<M> {
    pub fn new(machine: M) -> Server<M> {
        Server {
            machine,
            state: State::default(),
            log: None,
        }
    }

    /// Logs every line received (`received: …`) and sent (`sent: …`), and each connection
    /// (`connected: ADDR`, `disconnected`), a line each, as NIST's server log does.
    pub fn with_log(mut self, log: Box<dyn Write + Send>) -> Server<M> {
        self.log = Some(log);
        self
    }

    pub fn machine(&self) -> &M {
        &self.machine
    }

    pub fn machine_mut(&mut self) -> &mut M {
        &mut self.machine
    }

    pub fn into_machine(self) -> M {
        self.machine
    }

    fn log_line(&mut self, what: &str, text: &str) {
        if let Some(log) = self.log.as_mut() {
            // A log that cannot be written must not stop the machine.
            let _ = writeln!(log, "{what}: {text}");
        }
    }

    fn flush_log(&mut self) {
        if let Some(log) = self.log.as_mut() {
            let _ = log.flush();
        }
    }

    /// The answer to one received line (without its CR LF): Ack, data or errors, Transaction
    /// complete; or a single unsolicited error when the line is no command line.
    pub fn answer(&mut self, line: &[u8]) -> Vec<Response> {
        if let Some(i) = line.iter().position(|b| !(32..=126).contains(b)) {
            return self.refuse(error(
                ILLEGAL_CHARACTER,
                format!(
                    "character 0x{:02X} at column {}: only ASCII 32-126 may be sent, and CR LF only at the end",
                    line[i],
                    i + 1
                ),
            ));
        }
        // Only ASCII is left, so this never fails.
        let text = String::from_utf8_lossy(line);
        let head = text.get(..5).unwrap_or(&text);
        let tag = match Tag::parse(head) {
            Some(t) if t != Tag::Unsolicited => t,
            _ => {
                return self.refuse(error(
                    ILLEGAL_TAG,
                    format!("{text} : '{head}' is not a tag (00001-99999, E0001-E9999)"),
                ));
            }
        };
        if text.as_bytes().get(5) != Some(&b' ') {
            return self.refuse(error(
                NO_SPACE_AT_POS_6,
                format!("{text} : column 6 must be a space"),
            ));
        }
        let mut lines = Lines::new();
        // The tag is read already; the rest is parsed behind a neutral command tag so that
        // an event tag on a command that is no event command is told apart from bad syntax.
        match parse_command(&format!("00001{}", &text[5..])) {
            Err(e) => lines.push(ResponseKind::Error(error(
                PROTOCOL_ERROR,
                format!("{e} : {text}"),
            ))),
            Ok((_, command)) => {
                if matches!(tag, Tag::Event(_)) && !command.is_event() {
                    lines.push(ResponseKind::Error(error(
                        PROTOCOL_ERROR,
                        format!(
                            "{text} : only event commands (names ending in E) may have an event tag"
                        ),
                    )));
                } else {
                    self.execute(&command, &mut lines);
                }
            }
        }
        let erred = lines
            .iter()
            .any(|k| matches!(k, ResponseKind::Error(e) if e.needs_clear()));
        if erred && self.state.in_session && self.state.readiness == Readiness::Ready {
            self.state.readiness = Readiness::Erred;
        }
        let mut out = Vec::with_capacity(lines.len() + 2);
        out.push(Response {
            tag,
            kind: ResponseKind::Ack,
        });
        out.extend(lines.into_iter().map(|kind| Response { tag, kind }));
        out.push(Response {
            tag,
            kind: ResponseKind::Complete,
        });
        out
    }

    /// An unsolicited error for a line that started no transaction.
    fn refuse(&mut self, e: ServerError) -> Vec<Response> {
        if e.needs_clear() && self.state.in_session && self.state.readiness == Readiness::Ready {
            self.state.readiness = Readiness::Erred;
        }
        vec![Response {
            tag: Tag::Unsolicited,
            kind: ResponseKind::Error(e),
        }]
    }

    fn execute(&mut self, c: &Command, out: &mut Lines) {
        let name = c.name.as_str();
        if !self.state.in_session && !matches!(name, "StartSession" | "EndSession") {
            out.push(ResponseKind::Error(error(
                ILLEGAL_COMMAND,
                format!("{name}: no session is active; only StartSession() and EndSession() are accepted"),
            )));
            return;
        }
        if self.state.readiness != Readiness::Ready
            && !matches!(
                name,
                "ClearAllErrors" | "GetErrStatusE" | "GetXtdErrStatus" | "AbortE"
            )
        {
            let why = match self.state.readiness {
                Readiness::Aborted => "AbortE() was sent",
                _ => "an error of severity 2 or more occurred",
            };
            out.push(ResponseKind::Error(error(
                USE_CLEAR_ALL_ERRORS,
                format!("{name}: {why}; only ClearAllErrors() continues"),
            )));
            return;
        }
        if let Err(e) = self.run(c, out) {
            out.push(ResponseKind::Error(e));
        }
    }

    /// Writes a transaction's lines in one piece (one small TCP segment, no Nagle delay).
    fn send(&mut self, w: &mut impl Write, responses: &[Response]) -> io::Result<()> {
        let mut bytes = String::new();
        for r in responses {
            let line = r.to_string();
            self.log_line("sent", &line);
            bytes.push_str(&line);
            bytes.push_str("\r\n");
        }
        self.flush_log();
        w.write_all(bytes.as_bytes())?;
        w.flush()
    }

    /// Serves one connection until the client closes it (or it fails). The session ends
    /// with the connection.
    pub fn serve_connection(&mut self, stream: TcpStream) -> io::Result<()> {
        let result = self.converse(stream);
        self.state.in_session = false;
        self.state.readiness = Readiness::Ready;
        result
    }

    fn converse(&mut self, stream: TcpStream) -> io::Result<()> {
        stream.set_nodelay(true)?;
        let mut reader = stream.try_clone()?;
        let mut writer = stream;
        let mut buf: Vec<u8> = Vec::with_capacity(4096);
        let mut chunk = vec![0u8; 16 * 1024];
        // Skipping the rest of an overlong line up to its LF.
        let mut discarding = false;
        loop {
            while let Some(end) = buf.iter().position(|&b| b == b'\n') {
                let mut line: Vec<u8> = buf.drain(..=end).collect();
                line.pop();
                if discarding {
                    discarding = false;
                    continue;
                }
                if line.len() > MAX_LINE + usize::from(line.last() == Some(&b'\r')) {
                    let responses = self.overlong(&line);
                    self.send(&mut writer, &responses)?;
                    continue;
                }
                let responses = if line.last() == Some(&b'\r') {
                    line.pop();
                    self.log_line("received", &printable(&line));
                    self.answer(&line)
                } else {
                    self.log_line("received", &format!("{}<LF>", printable(&line)));
                    self.refuse(error(
                        ILLEGAL_CHARACTER,
                        format!(
                            "{} : the line ends in LF without CR; lines end in CR LF",
                            printable(&line)
                        ),
                    ))
                };
                self.send(&mut writer, &responses)?;
            }
            if discarding {
                buf.clear();
            } else if buf.len() > MAX_LINE + 1 {
                // No LF within the limit: answered now, the rest skipped as it comes.
                let responses = self.overlong(&buf);
                self.send(&mut writer, &responses)?;
                buf.clear();
                discarding = true;
            }
            let n = match reader.read(&mut chunk) {
                Ok(0) => return Ok(()),
                Ok(n) => n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            buf.extend_from_slice(&chunk[..n]);
        }
    }

    /// The answer to a line of more than [`MAX_LINE`] characters: dropped, and said so.
    fn overlong(&mut self, bytes: &[u8]) -> Vec<Response> {
        let head = printable(&bytes[..bytes.len().min(60)]);
        self.log_line(
            "received",
            &format!("{head}... (more than {MAX_LINE} characters)"),
        );
        // Severity 2, not the list's 0: the command is lost, and the client must hear that
        // it will get no answer.
        let mut e = error(
            BUFFER_FULL,
            format!("a line of more than {MAX_LINE} characters is dropped : {head}..."),
        );
        e.severity = 2;
        self.refuse(e)
    }

    /// Accepts clients one after another, forever (until accepting fails).
    pub fn serve(&mut self, listener: &TcpListener) -> io::Result<()> {
        self.serve_until(listener, &StopSignal::default())
    }

    fn serve_until(&mut self, listener: &TcpListener, stop: &StopSignal) -> io::Result<()> {
        loop {
            let (stream, peer) = match listener.accept() {
                Ok(s) => s,
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::ConnectionAborted
                            | io::ErrorKind::ConnectionReset
                            | io::ErrorKind::Interrupted
                    ) =>
                {
                    continue;
                }
                Err(e) => return Err(e),
            };
            {
                // Under the lock, so that a stop either sees this client or is seen here.
                let mut current = stop.current.lock().unwrap_or_else(PoisonError::into_inner);
                if stop.stopping.load(Ordering::SeqCst) {
                    return Ok(());
                }
                *current = stream.try_clone().ok();
            }
            self.log_line("connected", &peer.to_string());
            let result = self.serve_connection(stream);
            match result {
                Ok(()) => self.log_line("disconnected", &peer.to_string()),
                Err(e) => self.log_line("disconnected", &format!("{peer}: {e}")),
            }
            self.flush_log();
            *stop.current.lock().unwrap_or_else(PoisonError::into_inner) = None;
            if stop.stopping.load(Ordering::SeqCst) {
                return Ok(());
            }
        }
    }
}

/// A received line for the log: non-printable bytes as `<0x..>`.
fn printable(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len());
    for &b in bytes {
        if (32..=126).contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("<0x{b:02X}>"));
        }
    }
    s
}

/// Tells a server thread to stop, and wakes it.
#[derive(Default)]
struct StopSignal {
    stopping: AtomicBool,
    /// The connected client's stream, shut down to end a blocking read.
    current: Mutex<Option<TcpStream>>,
}

/// A server running on its own thread on 127.0.0.1 (an ephemeral port); stopped by
/// [`RunningServer::stop`] or when dropped.
pub struct RunningServer<M: Machine + 'static> {
    addr: SocketAddr,
    stop: Arc<StopSignal>,
    thread: Option<JoinHandle<(Server<M>, io::Result<()>)>>,
}

/// Serves `machine` on 127.0.0.1 on an ephemeral port, on a thread of its own.
pub fn spawn<M: Machine + 'static>(machine: M) -> io::Result<RunningServer<M>> {
    spawn_server(Server::new(machine))
}

/// Serves a configured server (e.g. [`Server::with_log`]) as [`spawn`] does.
pub fn spawn_server<M: Machine + 'static>(server: Server<M>) -> io::Result<RunningServer<M>> {
    let listener = TcpListener::bind(("127.0.0.1", 0))?;
    let addr = listener.local_addr()?;
    let stop = Arc::new(StopSignal::default());
    let signal = Arc::clone(&stop);
    let thread = std::thread::Builder::new()
        .name("ippdme-server".into())
        .spawn(move || {
            let mut server = server;
            let result = server.serve_until(&listener, &signal);
            (server, result)
        })?;
    Ok(RunningServer {
        addr,
        stop,
        thread: Some(thread),
    })
}

impl<M: Machine + 'static> RunningServer<M> {
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// `127.0.0.1:PORT`, as [`super::Client::connect`] takes it.
    pub fn address(&self) -> String {
        self.addr.to_string()
    }

    /// Stops the server (a connected client is disconnected) and returns it, with its
    /// machine, and how its accept loop ended.
    pub fn stop(mut self) -> io::Result<Server<M>> {
        match self.halt() {
            Some((server, Ok(()))) => Ok(server),
            Some((_, Err(e))) => Err(e),
            None => Err(io::Error::other("the server thread panicked")),
        }
    }

    fn halt(&mut self) -> Option<(Server<M>, io::Result<()>)> {
        let thread = self.thread.take()?;
        {
            let current = self
                .stop
                .current
                .lock()
                .unwrap_or_else(PoisonError::into_inner);
            self.stop.stopping.store(true, Ordering::SeqCst);
            if let Some(s) = current.as_ref() {
                let _ = s.shutdown(Shutdown::Both);
            }
        }
        // Wakes a blocking accept; it sees the flag and returns. Fails harmlessly when the
        // thread is not accepting.
        let _ = TcpStream::connect_timeout(&self.addr, Duration::from_secs(1));
        thread.join().ok()
    }
}

impl<M: Machine + 'static> Drop for RunningServer<M> {
    fn drop(&mut self) {
        self.halt();
    }
}

/// A log in memory that tests read while the server runs (clones share it).
#[derive(Debug, Clone, Default)]
pub struct MemoryLog(Arc<Mutex<Vec<u8>>>);

impl MemoryLog {
    pub fn new() -> MemoryLog {
        MemoryLog::default()
    }

    pub fn text(&self) -> String {
        let bytes = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        String::from_utf8_lossy(&bytes).into_owned()
    }

    pub fn lines(&self) -> Vec<String> {
        self.text().lines().map(str::to_string).collect()
    }

    /// The error lines the server sent (`sent: TAG ! Error(…)`).
    pub fn error_lines(&self) -> Vec<String> {
        self.lines()
            .into_iter()
            .filter(|l| {
                l.strip_prefix("sent: ")
                    .is_some_and(|s| s.as_bytes().get(6) == Some(&b'!'))
            })
            .collect()
    }
}

impl Write for MemoryLog {
    fn write(&mut self, data: &[u8]) -> io::Result<usize> {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .extend_from_slice(data);
        Ok(data.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests;
