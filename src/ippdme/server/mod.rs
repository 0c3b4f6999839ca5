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

/// The error numbers this server sends (spec 8.2).
pub mod codes {
    pub const BUFFER_FULL: u16 = 0;
    pub const ILLEGAL_TAG: u16 = 1;
    pub const NO_SPACE_AT_POS_6: u16 = 2;
    pub const ILLEGAL_CHARACTER: u16 = 7;
    pub const PROTOCOL_ERROR: u16 = 8;
    pub const UNSUPPORTED_COMMAND: u16 = 501;
    pub const INCORRECT_ARGUMENTS: u16 = 502;
    pub const ARGUMENT_OUT_OF_RANGE: u16 = 504;
    pub const ARGUMENT_NOT_RECOGNIZED: u16 = 505;
    pub const ARGUMENT_NOT_SUPPORTED: u16 = 506;
    pub const ILLEGAL_COMMAND: u16 = 507;
    pub const BAD_ARGUMENT: u16 = 509;
    pub const BAD_PROPERTY: u16 = 510;
    pub const ERROR_PROCESSING_METHOD: u16 = 511;
    pub const NO_DAEMONS_ARE_ACTIVE: u16 = 512;
    pub const DAEMON_DOES_NOT_EXIST: u16 = 513;
    pub const USE_CLEAR_ALL_ERRORS: u16 = 514;
    pub const ILLEGAL_TOUCH: u16 = 1001;
    pub const ERROR_DURING_HOME: u16 = 1005;
    pub const SURFACE_NOT_FOUND: u16 = 1006;
    pub const OUT_OF_MACHINE_VOLUME: u16 = 1008;
    pub const VECTOR_HAS_NO_NORM: u16 = 1010;
    pub const TOOL_NOT_FOUND: u16 = 1502;
    pub const TOOL_NOT_DEFINED: u16 = 1503;
}

use codes::*;

/// The spec's predefined errors (section 8.2): number, default severity, text.
const SPEC_ERRORS: &[(u16, u8, &str)] = &[
    (0, 0, "Buffer full"),
    (1, 2, "Illegal tag"),
    (2, 2, "No space at pos. 6"),
    (3, 2, "Reserved"),
    (4, 2, "Reserved"),
    (5, 2, "Reserved"),
    (6, 2, "Transaction aborted (Use ClearAllErrors To Continue)"),
    (7, 3, "Illegal character"),
    (8, 3, "Protocol error"),
    (500, 3, "Emergency stop"),
    (501, 3, "Unsupported command"),
    (502, 3, "Incorrect arguments"),
    (503, 9, "Controller communications failure"),
    (504, 1, "Argument out of range"),
    (505, 3, "Argument not recognized"),
    (506, 3, "Argument not supported"),
    (507, 3, "Illegal command"),
    (508, 3, "Bad context"),
    (509, 3, "Bad argument"),
    (510, 3, "Bad property"),
    (511, 3, "Error processing method"),
    (512, 1, "No daemons are active"),
    (513, 2, "Daemon does not exist"),
    (514, 2, "Use ClearAllErrors to continue"),
    (515, 2, "Daemon already exists"),
    (1000, 3, "Machine in error state"),
    (1001, 2, "Illegal touch"),
    (1002, 9, "Axis does not exist"),
    (1003, 2, "No touch"),
    (1004, 9, "Number of angles not supported on current device"),
    (1005, 3, "Error during home"),
    (1006, 2, "Surface not found"),
    (1007, 3, "Theta out of range"),
    (1008, 3, "Target position out of machine volume"),
    (1009, 3, "Air pressure out of range"),
    (1010, 2, "Vector has no norm"),
    (1011, 2, "Unable to move"),
    (1012, 2, "Bad lock combinations"),
    (1500, 3, "Failed to re-seat head"),
    (1501, 3, "Probe not armed"),
    (1502, 3, "Tool not found"),
    (1503, 3, "Tool not defined"),
    (2000, 3, "Tool not calibrated"),
    (2001, 2, "Head error excessive force"),
    (2002, 3, "Type of probe does not allow this operation"),
    (2500, 3, "Machine limit encountered [Move Out Of Limits]"),
    (2501, 3, "Axis not active"),
    (2502, 3, "Axis position error"),
    (2503, 9, "Scale read head failure"),
    (2504, 3, "Collision"),
    (2505, 2, "Specified angle out of range"),
    (2506, 2, "Part not aligned"),
];

/// The default severity and the text of a predefined error (spec 8.2).
pub fn spec_error(code: u16) -> Option<(u8, &'static str)> {
    SPEC_ERRORS
        .iter()
        .find(|(c, _, _)| *c == code)
        .map(|(_, s, t)| (*s, *t))
}

/// Longest third field of an error: what was wrong is said in a line or two, and a
/// message quoting a whole overlong line must not itself pass the line limit.
const MAX_LOCATION: usize = 2_000;

/// Printable ASCII without double quotes (spec 6.1.1 and the `String` of 6.1.4.2), for
/// text that comes from elsewhere (file names, messages of the machine).
fn protocol_text(s: &str, max: usize) -> String {
    let mut out = String::with_capacity(s.len().min(max));
    for c in s.chars() {
        match c {
            '"' => out.push('\''),
            ' '..='~' => out.push(c),
            '…' => out.push_str("..."),
            '–' | '—' | '−' => out.push('-'),
            'µ' | 'μ' => out.push('u'),
            '\t' | '\n' | '\r' => out.push(' '),
            _ => out.push('?'),
        }
        if out.len() >= max {
            out.truncate(max);
            out.push_str("...");
            break;
        }
    }
    out
}

/// A predefined error with its default severity, and where and why in the third field.
pub fn error(code: u16, location: impl AsRef<str>) -> ServerError {
    let (severity, text) = spec_error(code).unwrap_or((3, "Error"));
    ServerError {
        severity,
        code,
        location: protocol_text(location.as_ref(), MAX_LOCATION),
        text: text.to_string(),
    }
}

/// Why a move or a probing did not happen.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MachineError {
    /// Nothing was touched between the approach point and the end of the search (1006).
    #[error("no surface between the approach point and the end of the search")]
    SurfaceNotFound,
    /// The probe is in contact where it should move freely: the approach point lies inside
    /// material (1001).
    #[error("the probe touches material at the approach point")]
    IllegalTouch,
    /// A point outside the machine's volume (1008).
    #[error("({:.3}, {:.3}, {:.3}) mm lies outside the machine's volume", point.x, point.y, point.z)]
    OutOfVolume { point: Vector3<f64> },
    /// Anything else, in words (0511; 1005 during `Home()`).
    #[error("{0}")]
    Failed(String),
}

/// One point measurement (spec 6.3.2.13), in machine coordinates (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probing {
    /// The nominal surface point.
    pub target: Vector3<f64>,
    /// The unit direction the probe comes from (away from the surface).
    pub ijk: Vector3<f64>,
    /// The probe starts this far from the target along `ijk` (`Tool.PtMeasPar.Approach`) …
    pub approach_mm: f64,
    /// … and searches up to this far beyond it along `−ijk` (`Tool.PtMeasPar.Search`).
    pub search_mm: f64,
    /// After a touch it moves this far back along `ijk` from the touched point, or to the
    /// approach point when negative (`Tool.PtMeasPar.Retract`).
    pub retract_mm: f64,
}

impl Probing {
    pub fn approach_point(&self) -> Vector3<f64> {
        self.target + self.ijk * self.approach_mm
    }

    pub fn search_end(&self) -> Vector3<f64> {
        self.target - self.ijk * self.search_mm
    }

    /// Where the probe stands after touching `touched`.
    pub fn retracted(&self, touched: &Vector3<f64>) -> Vector3<f64> {
        if self.retract_mm >= 0.0 {
            touched + self.ijk * self.retract_mm
        } else {
            self.approach_point()
        }
    }
}

/// The machine a [`Server`] drives: positions in machine coordinates (mm) of the active
/// tool's centre.
pub trait Machine: Send {
    /// Where the tool is now.
    fn position(&self) -> Vector3<f64>;
    /// Moves to the machine's home position.
    fn home(&mut self) -> Result<(), MachineError>;
    /// Moves to `target` (a `GoTo`).
    fn move_to(&mut self, target: &Vector3<f64>) -> Result<(), MachineError>;
    /// Moves to the approach point, probes along `−ijk` and returns the touched surface
    /// point (the tip radius corrected, as a spec server reports it), standing at the
    /// retract point afterwards.
    fn probe(&mut self, probing: &Probing) -> Result<Vector3<f64>, MachineError>;
}

impl<M: Machine + ?Sized> Machine for Box<M> {
    fn position(&self) -> Vector3<f64> {
        (**self).position()
    }
    fn home(&mut self) -> Result<(), MachineError> {
        (**self).home()
    }
    fn move_to(&mut self, target: &Vector3<f64>) -> Result<(), MachineError> {
        (**self).move_to(target)
    }
    fn probe(&mut self, probing: &Probing) -> Result<Vector3<f64>, MachineError> {
        (**self).probe(probing)
    }
}

/// A tool the tool changer holds (spec 6.3.2.14): `NoTool` moves but cannot measure.
struct ToolSpec {
    name: &'static str,
    measures: bool,
    /// Reported as `ER()`: the touched points are the surface's (corrected) whatever it is.
    radius_mm: f64,
}

/// What `EnumTools()` lists, in NIST's order.
const TOOLS: [ToolSpec; 3] = [
    ToolSpec {
        name: "NoTool",
        measures: false,
        radius_mm: 0.0,
    },
    ToolSpec {
        name: "RefTool",
        measures: true,
        radius_mm: 1.5,
    },
    ToolSpec {
        name: "Probe1",
        measures: true,
        radius_mm: 1.5,
    },
];

/// Names the spec reserves and that `ChangeTool` refuses (6.3.2.14: `BaseTool` is a static
/// base class, `UnDefTool` the result of a failed tool change).
const RESERVED_TOOLS: [&str; 2] = ["BaseTool", "UnDefTool"];

/// A tool parameter (spec 6.3.6–6.3.7): the client sets `Act` within `[Min, Max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Param {
    min: f64,
    max: f64,
    def: f64,
    act: f64,
}

impl Param {
    const fn new(min: f64, max: f64, def: f64) -> Param {
        Param {
            min,
            max,
            def,
            act: def,
        }
    }
}

/// The GoToPar and PtMeasPar blocks of one tool.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ToolParams {
    goto_speed: Param,
    goto_accel: Param,
    meas_speed: Param,
    meas_accel: Param,
    approach: Param,
    search: Param,
    retract: Param,
}

/// Approach and search of 3 mm: enough for a plate a few tenths of a millimetre from where
/// an uncalibrated model puts it, and short enough that a probe going into a 10 mm hole
/// toward its axis starts inside the hole rather than at its far wall.
const DEFAULT_PARAMS: ToolParams = ToolParams {
    goto_speed: Param::new(0.1, 500.0, 100.0),
    goto_accel: Param::new(1.0, 2000.0, 200.0),
    meas_speed: Param::new(0.1, 50.0, 5.0),
    meas_accel: Param::new(1.0, 500.0, 50.0),
    approach: Param::new(0.1, 50.0, 3.0),
    search: Param::new(0.1, 50.0, 3.0),
    retract: Param::new(-1.0, 50.0, 3.0),
};

impl ToolParams {
    /// The parameter a property path names, `Tool.PtMeasPar.Search` or
    /// `Tool.PtMeasPar.Search.Act` (Min, Max, Def), and which value of it.
    fn lookup(&mut self, path: &str) -> Option<(&mut Param, Sub)> {
        let parts: Vec<&str> = path.split('.').collect();
        let (block, name, sub) = match parts.as_slice() {
            ["Tool", block, name] => (*block, *name, Sub::Act),
            ["Tool", block, name, sub] => (
                *block,
                *name,
                match *sub {
                    "Act" => Sub::Act,
                    "Min" => Sub::Min,
                    "Max" => Sub::Max,
                    "Def" => Sub::Def,
                    _ => return None,
                },
            ),
            _ => return None,
        };
        let p = match (block, name) {
            ("GoToPar", "Speed") => &mut self.goto_speed,
            ("GoToPar", "Accel") => &mut self.goto_accel,
            ("PtMeasPar", "Speed") => &mut self.meas_speed,
            ("PtMeasPar", "Accel") => &mut self.meas_accel,
            ("PtMeasPar", "Approach") => &mut self.approach,
            ("PtMeasPar", "Search") => &mut self.search,
            ("PtMeasPar", "Retract") => &mut self.retract,
            _ => return None,
        };
        Some((p, sub))
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sub {
    Act,
    Min,
    Max,
    Def,
}

/// What `OnPtMeasReport` may ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ReportKey {
    X,
    Y,
    Z,
    Ijk,
    Er,
    Q,
    ToolA,
    ToolB,
    ToolC,
}

impl ReportKey {
    fn parse(name: &str) -> Option<ReportKey> {
        Some(match name {
            "X" => ReportKey::X,
            "Y" => ReportKey::Y,
            "Z" => ReportKey::Z,
            "IJK" => ReportKey::Ijk,
            "ER" => ReportKey::Er,
            "Q" => ReportKey::Q,
            "Tool.A" => ReportKey::ToolA,
            "Tool.B" => ReportKey::ToolB,
            "Tool.C" => ReportKey::ToolC,
            _ => return None,
        })
    }

    fn name(self) -> &'static str {
        match self {
            ReportKey::X => "X",
            ReportKey::Y => "Y",
            ReportKey::Z => "Z",
            ReportKey::Ijk => "IJK",
            ReportKey::Er => "ER",
            ReportKey::Q => "Q",
            ReportKey::ToolA => "Tool.A",
            ReportKey::ToolB => "Tool.B",
            ReportKey::ToolC => "Tool.C",
        }
    }
}

/// StartSession's default report (spec 6.3.1.1).
const DEFAULT_REPORT: [ReportKey; 3] = [ReportKey::X, ReportKey::Y, ReportKey::Z];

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

    fn run(&mut self, c: &Command, out: &mut Lines) -> Result<(), ServerError> {
        let data = |out: &mut Lines, items: Vec<Item>| out.push(ResponseKind::Data(items));
        let flag = |b: bool| Item::Number(if b { 1.0 } else { 0.0 });
        match c.name.as_str() {
            "StartSession" => {
                no_args(c)?;
                if self.state.in_session {
                    return Err(error(
                        PROTOCOL_ERROR,
                        "StartSession: a session is active (EndSession() first)",
                    ));
                }
                // Implicitly ClearAllErrors, and the default report (spec 6.3.1.1); the tool
                // and its parameters are the last session's.
                self.state.in_session = true;
                self.state.readiness = Readiness::Ready;
                self.state.report = DEFAULT_REPORT.to_vec();
            }
            "EndSession" => {
                no_args(c)?;
                self.state.in_session = false;
            }
            "GetDMEVersion" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call("DMEVersion", vec![Item::Str("1.4".into())])],
                );
            }
            "GetMachineClass" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call(
                        "GetMachineClass",
                        vec![Item::Name("CartCMM".into())],
                    )],
                );
            }
            "Home" => {
                no_args(c)?;
                self.state.user_enabled = false;
                self.machine
                    .home()
                    .map_err(|e| error(ERROR_DURING_HOME, format!("Home: {e}")))?;
                self.state.homed = true;
            }
            "IsHomed" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call("IsHomed", vec![flag(self.state.homed)])],
                );
            }
            "EnableUser" | "DisableUser" => {
                no_args(c)?;
                self.state.user_enabled = c.name == "EnableUser";
            }
            "IsUserEnabled" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call(
                        "IsUserEnabled",
                        vec![flag(self.state.user_enabled)],
                    )],
                );
            }
            "EnumTools" => {
                no_args(c)?;
                for t in &TOOLS {
                    data(out, vec![Item::Str(t.name.into())]);
                }
            }
            "ChangeTool" => self.change_tool(c)?,
            "OnPtMeasReport" => self.on_pt_meas_report(c)?,
            "PtMeas" => {
                let items = self.pt_meas(c)?;
                data(out, items);
            }
            "GoTo" => self.goto(c)?,
            "Get" => {
                let items = self.get(c)?;
                data(out, items);
            }
            "GetErrStatusE" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call(
                        "ErrStatus",
                        vec![flag(self.state.readiness != Readiness::Ready)],
                    )],
                );
            }
            "GetXtdErrStatus" => {
                no_args(c)?;
                data(
                    out,
                    vec![Item::call(
                        "IsUserEnabled",
                        vec![flag(self.state.user_enabled)],
                    )],
                );
                data(
                    out,
                    vec![Item::call("IsHomed", vec![flag(self.state.homed)])],
                );
            }
            "ClearAllErrors" => {
                no_args(c)?;
                self.state.readiness = Readiness::Ready;
            }
            "AbortE" => {
                no_args(c)?;
                // Every command runs to its end before the next line is read, so nothing is
                // pending to abort; the server still waits for ClearAllErrors (6.3.1.5).
                self.state.readiness = Readiness::Aborted;
            }
            "SetProp" => self.set_prop(c, out)?,
            "GetProp" | "GetPropE" => {
                let items = self.get_prop(c)?;
                data(out, items);
            }
            "GetErrorInfo" => {
                let code = match c.args.as_slice() {
                    [Item::Number(n)] if n.fract() == 0.0 && (0.0..=9999.0).contains(n) => {
                        *n as u16
                    }
                    _ => {
                        return Err(error(
                            INCORRECT_ARGUMENTS,
                            "GetErrorInfo: expected one error number, e.g. GetErrorInfo(1006)",
                        ));
                    }
                };
                let text = spec_error(code).map(|(_, t)| t).ok_or_else(|| {
                    error(
                        ARGUMENT_OUT_OF_RANGE,
                        format!("GetErrorInfo: {code:04} is no predefined error"),
                    )
                })?;
                data(out, vec![Item::Str(text.into())]);
            }
            "StopAllDaemons" => {
                no_args(c)?;
                out.push(ResponseKind::Error(error(
                    NO_DAEMONS_ARE_ACTIVE,
                    "StopAllDaemons: this server starts no daemons",
                )));
            }
            "StopDaemon" => {
                return Err(error(
                    DAEMON_DOES_NOT_EXIST,
                    "StopDaemon: this server starts no daemons",
                ));
            }
            other => {
                return Err(error(
                    UNSUPPORTED_COMMAND,
                    format!("{other}: not supported by this server"),
                ));
            }
        }
        Ok(())
    }

    fn tool(&self) -> &'static ToolSpec {
        &TOOLS[self.state.tool]
    }

    fn change_tool(&mut self, c: &Command) -> Result<(), ServerError> {
        let name = match c.args.as_slice() {
            [Item::Str(s)] => s.as_str(),
            _ => {
                return Err(error(
                    BAD_ARGUMENT,
                    "ChangeTool: expected one tool name in quotes, e.g. ChangeTool(\"Probe1\")",
                ));
            }
        };
        if RESERVED_TOOLS.contains(&name) {
            return Err(error(
                TOOL_NOT_DEFINED,
                format!("ChangeTool: {name} is reserved and cannot be made active"),
            ));
        }
        let k = TOOLS.iter().position(|t| t.name == name).ok_or_else(|| {
            error(
                TOOL_NOT_FOUND,
                format!(
                    "ChangeTool: no tool '{name}' (tools: {})",
                    TOOLS.map(|t| t.name).join(", ")
                ),
            )
        })?;
        self.state.user_enabled = false;
        // The new tool's actual values are its defaults (spec 6.3.6).
        reset_params(&mut self.state.params[k]);
        self.state.tool = k;
        Ok(())
    }

    fn on_pt_meas_report(&mut self, c: &Command) -> Result<(), ServerError> {
        if c.args.is_empty() {
            return Err(error(
                BAD_PROPERTY,
                "OnPtMeasReport: the enumeration may not be empty",
            ));
        }
        let mut keys = Vec::with_capacity(c.args.len());
        for a in &c.args {
            let key = match a {
                Item::Call { name, args } if args.is_empty() => ReportKey::parse(name),
                _ => None,
            }
            .ok_or_else(|| {
                error(
                    BAD_PROPERTY,
                    format!(
                        "OnPtMeasReport: {a} is no report item (X(), Y(), Z(), IJK(), ER(), Q(), Tool.A(), Tool.B(), Tool.C())"
                    ),
                )
            })?;
            if keys.contains(&key) {
                return Err(error(
                    BAD_PROPERTY,
                    format!("OnPtMeasReport: {a} is asked for twice"),
                ));
            }
            keys.push(key);
        }
        self.state.report = keys;
        Ok(())
    }

    fn require_homed(&self, method: &str) -> Result<(), ServerError> {
        if self.state.homed {
            Ok(())
        } else {
            Err(error(
                ILLEGAL_COMMAND,
                format!("{method}: the machine is not homed (Home() first)"),
            ))
        }
    }

    fn pt_meas(&mut self, c: &Command) -> Result<Vec<Item>, ServerError> {
        self.require_homed("PtMeas")?;
        let tool = self.tool();
        if !tool.measures {
            return Err(error(
                ILLEGAL_COMMAND,
                format!(
                    "PtMeas: {} cannot measure (ChangeTool(\"Probe1\") first)",
                    tool.name
                ),
            ));
        }
        let args = axis_args(c, true)?;
        if args.xyz.iter().all(Option::is_none) {
            return Err(error(
                INCORRECT_ARGUMENTS,
                "PtMeas: at least one of X(..), Y(..), Z(..) is needed",
            ));
        }
        let here = self.machine.position();
        let target = Vector3::from_fn(|i, _| args.xyz[i].unwrap_or(here[i]));
        // Without IJK the probe comes from where it stands (spec 6.3.2.13).
        let direction = args.ijk.unwrap_or(here - target);
        let norm = direction.norm();
        if !(norm.is_finite() && norm > 1e-12) {
            return Err(error(
                VECTOR_HAS_NO_NORM,
                match args.ijk {
                    Some(_) => "PtMeas: IJK(0, 0, 0) gives no direction".to_string(),
                    None => "PtMeas: without IJK(..) the direction is from the target to the \
                             probe, which stands on the target"
                        .to_string(),
                },
            ));
        }
        let ijk = direction / norm;
        let p = &self.state.params[self.state.tool];
        let probing = Probing {
            target,
            ijk,
            approach_mm: p.approach.act,
            search_mm: p.search.act,
            retract_mm: p.retract.act,
        };
        self.state.user_enabled = false;
        let touched = self
            .machine
            .probe(&probing)
            .map_err(|e| machine_error("PtMeas", &probing, e))?;
        Ok(self
            .state
            .report
            .iter()
            .map(|k| {
                let v = match k {
                    ReportKey::X => vec![Item::Number(touched.x)],
                    ReportKey::Y => vec![Item::Number(touched.y)],
                    ReportKey::Z => vec![Item::Number(touched.z)],
                    ReportKey::Ijk => ijk.iter().map(|x| Item::Number(*x)).collect(),
                    ReportKey::Er => vec![Item::Number(tool.radius_mm)],
                    ReportKey::Q | ReportKey::ToolA | ReportKey::ToolB | ReportKey::ToolC => {
                        vec![Item::Number(0.0)]
                    }
                };
                Item::call(k.name(), v)
            })
            .collect())
    }

    fn goto(&mut self, c: &Command) -> Result<(), ServerError> {
        self.require_homed("GoTo")?;
        let args = axis_args(c, false)?;
        if args.xyz.iter().all(Option::is_none) {
            return Err(error(
                INCORRECT_ARGUMENTS,
                "GoTo: at least one of X(..), Y(..), Z(..) is needed",
            ));
        }
        // The axes not named keep their value (spec 6.3.2.12).
        let here = self.machine.position();
        let target = Vector3::from_fn(|i, _| args.xyz[i].unwrap_or(here[i]));
        self.state.user_enabled = false;
        self.machine.move_to(&target).map_err(|e| match e {
            MachineError::OutOfVolume { .. } => error(OUT_OF_MACHINE_VOLUME, format!("GoTo: {e}")),
            MachineError::SurfaceNotFound | MachineError::IllegalTouch => {
                error(ILLEGAL_TOUCH, format!("GoTo: {e}"))
            }
            MachineError::Failed(m) => error(ERROR_PROCESSING_METHOD, format!("GoTo: {m}")),
        })
    }

    fn get(&mut self, c: &Command) -> Result<Vec<Item>, ServerError> {
        if c.args.is_empty() {
            return Err(error(
                INCORRECT_ARGUMENTS,
                "Get: expected one or more of X(), Y(), Z(), Tool.A(), Tool.B(), Tool.C()",
            ));
        }
        let here = self.machine.position();
        let mut items = Vec::with_capacity(c.args.len());
        let mut seen = Vec::new();
        for a in &c.args {
            let name = match a {
                Item::Call { name, args } if args.is_empty() => name.as_str(),
                _ => "",
            };
            let v = match name {
                "X" => here.x,
                "Y" => here.y,
                "Z" => here.z,
                // A fixed probe: no head angles.
                "Tool.A" | "Tool.B" | "Tool.C" => 0.0,
                _ => {
                    return Err(error(
                        BAD_PROPERTY,
                        format!(
                            "Get: {a} is not available (X(), Y(), Z(), Tool.A(), Tool.B(), Tool.C())"
                        ),
                    ));
                }
            };
            if seen.contains(&name) {
                return Err(error(BAD_PROPERTY, format!("Get: {a} is asked for twice")));
            }
            seen.push(name);
            items.push(Item::num_call(name, v));
        }
        Ok(items)
    }

    fn set_prop(&mut self, c: &Command, out: &mut Lines) -> Result<(), ServerError> {
        if c.args.is_empty() {
            return Err(error(
                INCORRECT_ARGUMENTS,
                "SetProp: expected one or more properties, e.g. SetProp(Tool.GoToPar.Speed(50))",
            ));
        }
        // Every property is checked before any is set, so that a refused SetProp sets none.
        let mut sets = Vec::with_capacity(c.args.len());
        for a in &c.args {
            let (path, value) = match a {
                Item::Call { name, args } => match args.as_slice() {
                    [Item::Number(v)] => (name.as_str(), *v),
                    _ => {
                        return Err(error(
                            BAD_ARGUMENT,
                            format!("SetProp: {a} needs one number"),
                        ));
                    }
                },
                _ => return Err(error(BAD_PROPERTY, format!("SetProp: {a} is no property"))),
            };
            let mut params = self.state.params[self.state.tool];
            match params.lookup(path) {
                Some((_, Sub::Act)) => sets.push((path, value, a)),
                Some(_) => {
                    return Err(error(
                        BAD_PROPERTY,
                        format!("SetProp: {path} cannot be set; only the actual value (Act) can"),
                    ));
                }
                None => return Err(error(BAD_PROPERTY, format!("SetProp: no property {path}"))),
            }
        }
        let params = &mut self.state.params[self.state.tool];
        for (path, value, a) in sets {
            if let Some((p, _)) = params.lookup(path) {
                // Out of range: set to the nearer limit and warn (spec 6.3.6).
                let v = value.clamp(p.min, p.max);
                if v != value {
                    out.push(ResponseKind::Error(error(
                        ARGUMENT_OUT_OF_RANGE,
                        format!("SetProp: {a} is outside [{}, {}]; set to {v}", p.min, p.max),
                    )));
                }
                p.act = v;
            }
        }
        Ok(())
    }

    fn get_prop(&mut self, c: &Command) -> Result<Vec<Item>, ServerError> {
        if c.args.is_empty() {
            return Err(error(
                INCORRECT_ARGUMENTS,
                format!(
                    "{}: expected one or more properties, e.g. {}(Tool.PtMeasPar.Speed())",
                    c.name, c.name
                ),
            ));
        }
        let mut params = self.state.params[self.state.tool];
        let mut items = Vec::with_capacity(c.args.len());
        for a in &c.args {
            let found = match a {
                Item::Call { name, args } if args.is_empty() => {
                    params.lookup(name).map(|(p, sub)| (name.as_str(), *p, sub))
                }
                _ => None,
            };
            let Some((name, p, sub)) = found else {
                return Err(error(BAD_PROPERTY, format!("{}: no property {a}", c.name)));
            };
            let v = match sub {
                Sub::Act => p.act,
                Sub::Min => p.min,
                Sub::Max => p.max,
                Sub::Def => p.def,
            };
            items.push(Item::num_call(name, v));
        }
        Ok(items)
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

/// The parameter paths that `ChangeTool` resets to their defaults.
const PARAM_PATHS: [&str; 7] = [
    "Tool.GoToPar.Speed",
    "Tool.GoToPar.Accel",
    "Tool.PtMeasPar.Speed",
    "Tool.PtMeasPar.Accel",
    "Tool.PtMeasPar.Approach",
    "Tool.PtMeasPar.Search",
    "Tool.PtMeasPar.Retract",
];

fn reset_params(params: &mut ToolParams) {
    for path in PARAM_PATHS {
        if let Some((p, _)) = params.lookup(path) {
            p.act = p.def;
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

fn no_args(c: &Command) -> Result<(), ServerError> {
    if c.args.is_empty() {
        Ok(())
    } else {
        Err(error(
            INCORRECT_ARGUMENTS,
            format!("{}: takes no arguments", c.name),
        ))
    }
}

/// The arguments of `GoTo` and `PtMeas`.
struct AxisArgs {
    xyz: [Option<f64>; 3],
    ijk: Option<Vector3<f64>>,
}

fn axis_args(c: &Command, ijk_allowed: bool) -> Result<AxisArgs, ServerError> {
    let method = c.name.as_str();
    let mut out = AxisArgs {
        xyz: [None; 3],
        ijk: None,
    };
    for a in &c.args {
        let (name, args) = match a {
            Item::Call { name, args } => (name.as_str(), args.as_slice()),
            _ => {
                return Err(error(
                    ARGUMENT_NOT_RECOGNIZED,
                    format!("{method}: {a} is no axis argument"),
                ));
            }
        };
        let twice = || {
            error(
                INCORRECT_ARGUMENTS,
                format!("{method}: {name} is given twice"),
            )
        };
        match name {
            "X" | "Y" | "Z" => {
                let i = match name {
                    "X" => 0,
                    "Y" => 1,
                    _ => 2,
                };
                let [Item::Number(v)] = args else {
                    return Err(error(
                        BAD_ARGUMENT,
                        format!("{method}: {a} needs one number (mm)"),
                    ));
                };
                if out.xyz[i].replace(*v).is_some() {
                    return Err(twice());
                }
            }
            "IJK" if ijk_allowed => {
                let v = match args {
                    [Item::Number(i), Item::Number(j), Item::Number(k)] => Vector3::new(*i, *j, *k),
                    _ => {
                        return Err(error(
                            BAD_ARGUMENT,
                            format!("{method}: {a} needs three numbers"),
                        ));
                    }
                };
                if out.ijk.replace(v).is_some() {
                    return Err(twice());
                }
            }
            "Tool.A" | "Tool.B" | "Tool.C" | "R" => {
                return Err(error(
                    ARGUMENT_NOT_SUPPORTED,
                    format!("{method}: {a}: this machine has a fixed probe and no rotary table"),
                ));
            }
            _ => {
                return Err(error(
                    ARGUMENT_NOT_RECOGNIZED,
                    format!(
                        "{method}: {a} is not one of X(..), Y(..), Z(..){}",
                        if ijk_allowed { ", IJK(..)" } else { "" }
                    ),
                ));
            }
        }
    }
    Ok(out)
}

fn machine_error(method: &str, p: &Probing, e: MachineError) -> ServerError {
    let at = |v: &Vector3<f64>| format!("({:.3}, {:.3}, {:.3})", v.x, v.y, v.z);
    match e {
        MachineError::SurfaceNotFound => error(
            SURFACE_NOT_FOUND,
            format!(
                "{method}: nothing touched from {} to {} (target {}, approach {} mm, search {} mm)",
                at(&p.approach_point()),
                at(&p.search_end()),
                at(&p.target),
                p.approach_mm,
                p.search_mm
            ),
        ),
        MachineError::IllegalTouch => error(
            ILLEGAL_TOUCH,
            format!(
                "{method}: the approach point {} lies inside material",
                at(&p.approach_point())
            ),
        ),
        MachineError::OutOfVolume { .. } => error(OUT_OF_MACHINE_VOLUME, format!("{method}: {e}")),
        MachineError::Failed(m) => error(ERROR_PROCESSING_METHOD, format!("{method}: {m}")),
    }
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
mod tests {
    use super::*;

    /// A flat table: the plane z = 0 under |x|, |y| ≤ 100, material below it.
    struct Table {
        at: Vector3<f64>,
        fail: Option<String>,
    }

    impl Machine for Table {
        fn position(&self) -> Vector3<f64> {
            self.at
        }
        fn home(&mut self) -> Result<(), MachineError> {
            self.at = Vector3::new(0.0, 0.0, 100.0);
            Ok(())
        }
        fn move_to(&mut self, target: &Vector3<f64>) -> Result<(), MachineError> {
            if target.amax() > 1000.0 {
                return Err(MachineError::OutOfVolume { point: *target });
            }
            self.at = *target;
            Ok(())
        }
        fn probe(&mut self, p: &Probing) -> Result<Vector3<f64>, MachineError> {
            if let Some(m) = &self.fail {
                return Err(MachineError::Failed(m.clone()));
            }
            let (a, e) = (p.approach_point(), p.search_end());
            if a.z < 0.0 {
                return Err(MachineError::IllegalTouch);
            }
            if e.z > 0.0 || a.z == e.z {
                return Err(MachineError::SurfaceNotFound);
            }
            let s = a.z / (a.z - e.z);
            let hit = a + (e - a) * s;
            self.at = p.retracted(&hit);
            Ok(hit)
        }
    }

    fn server() -> Server<Table> {
        Server::new(Table {
            at: Vector3::zeros(),
            fail: None,
        })
    }

    fn say(s: &mut Server<Table>, line: &str) -> Vec<String> {
        s.answer(line.as_bytes())
            .iter()
            .map(Response::to_string)
            .collect()
    }

    /// The kinds of the answer, e.g. "&#%".
    fn kinds(s: &mut Server<Table>, line: &str) -> String {
        say(s, line)
            .iter()
            .map(|l| l.as_bytes()[6] as char)
            .collect()
    }

    fn code_of(lines: &[String]) -> Option<u16> {
        lines.iter().find_map(|l| {
            let r = super::super::protocol::parse_response(l).ok()?;
            match r.kind {
                ResponseKind::Error(e) => Some(e.code),
                _ => None,
            }
        })
    }

    fn session() -> Server<Table> {
        let mut s = server();
        for c in [
            "00001 StartSession()",
            "00002 Home()",
            "00003 ChangeTool(\"Probe1\")",
        ] {
            assert_eq!(kinds(&mut s, c), "&%", "{c}");
        }
        s
    }

    #[test]
    fn lines_that_are_no_command_lines_get_one_unsolicited_error() {
        let mut s = server();
        for (line, code) in [
            ("0001 StartSession()", ILLEGAL_TAG),
            ("E0000 AbortE()", ILLEGAL_TAG),
            ("A4711 Home()", ILLEGAL_TAG),
            ("00001StartSession()", NO_SPACE_AT_POS_6),
            ("00001", NO_SPACE_AT_POS_6),
            ("00001 StartSession()\u{7f}", ILLEGAL_CHARACTER),
            ("00001 Start\rSession()", ILLEGAL_CHARACTER),
        ] {
            let out = say(&mut s, line);
            assert_eq!(out.len(), 1, "{line}: {out:?}");
            assert!(out[0].starts_with("E0000 ! Error("), "{out:?}");
            assert_eq!(code_of(&out), Some(code), "{line}");
        }
        let out = say(&mut s, "x");
        assert_eq!(
            out,
            [
                "E0000 ! Error(2, 0001, \"x : 'x' is not a tag (00001-99999, E0001-E9999)\", \"Illegal tag\")"
            ]
        );
        // Bad syntax after a good tag: a transaction with the error.
        let out = say(&mut s, "00001 Home(");
        assert_eq!(out.len(), 3, "{out:?}");
        assert_eq!(code_of(&out), Some(PROTOCOL_ERROR));
        // An event tag on a command that is no event command.
        assert_eq!(
            code_of(&say(&mut s, "E0001 StartSession()")),
            Some(PROTOCOL_ERROR)
        );
    }

    #[test]
    fn outside_a_session_only_start_and_end_are_accepted() {
        let mut s = server();
        assert_eq!(kinds(&mut s, "00001 EndSession()"), "&%");
        let out = say(&mut s, "00002 GetDMEVersion()");
        assert_eq!(code_of(&out), Some(ILLEGAL_COMMAND));
        assert_eq!(kinds(&mut s, "00003 StartSession()"), "&%");
        assert_eq!(
            say(&mut s, "00004 GetDMEVersion()"),
            ["00004 &", "00004 # DMEVersion(\"1.4\")", "00004 %"]
        );
        assert_eq!(
            say(&mut s, "00005 GetMachineClass()")[1],
            "00005 # GetMachineClass(CartCMM)"
        );
        // A second StartSession is a protocol error, and the error state follows.
        assert_eq!(
            code_of(&say(&mut s, "00006 StartSession()")),
            Some(PROTOCOL_ERROR)
        );
        assert_eq!(
            say(&mut s, "E0007 GetErrStatusE()")[1],
            "E0007 # ErrStatus(1)"
        );
        for c in ["00008 IsHomed()", "00009 EndSession()"] {
            assert_eq!(code_of(&say(&mut s, c)), Some(USE_CLEAR_ALL_ERRORS), "{c}");
        }
        assert_eq!(kinds(&mut s, "00010 ClearAllErrors()"), "&%");
        assert_eq!(
            say(&mut s, "E0011 GetErrStatusE()")[1],
            "E0011 # ErrStatus(0)"
        );
        assert_eq!(say(&mut s, "00012 IsHomed()")[1], "00012 # IsHomed(0)");
        assert_eq!(kinds(&mut s, "00013 EndSession()"), "&%");
    }

    #[test]
    fn pt_meas_needs_home_and_a_probe_and_reports_in_the_order_asked() {
        let mut s = server();
        kinds(&mut s, "00001 StartSession()");
        let out = say(&mut s, "00002 PtMeas(X(1), Y(2), Z(0), IJK(0, 0, 1))");
        assert_eq!(code_of(&out), Some(ILLEGAL_COMMAND));
        assert!(out[1].contains("not homed"), "{out:?}");
        kinds(&mut s, "00003 ClearAllErrors()");
        kinds(&mut s, "00004 Home()");
        let out = say(&mut s, "00005 PtMeas(X(1), Y(2), Z(0), IJK(0, 0, 1))");
        assert!(out[1].contains("NoTool cannot measure"), "{out:?}");
        kinds(&mut s, "00006 ClearAllErrors()");
        assert_eq!(
            code_of(&say(&mut s, "00007 ChangeTool(\"Probe2\")")),
            Some(TOOL_NOT_FOUND)
        );
        kinds(&mut s, "00008 ClearAllErrors()");
        assert_eq!(
            code_of(&say(&mut s, "00009 ChangeTool(\"BaseTool\")")),
            Some(TOOL_NOT_DEFINED)
        );
        kinds(&mut s, "00010 ClearAllErrors()");
        assert_eq!(kinds(&mut s, "00011 ChangeTool(\"Probe1\")"), "&%");
        // The default report.
        assert_eq!(
            say(&mut s, "00012 PtMeas(X(1.5), Y(2), Z(0), IJK(0, 0, 1))")[1],
            "00012 # X(1.5), Y(2), Z(0)"
        );
        assert_eq!(
            kinds(&mut s, "00013 OnPtMeasReport(IJK(), Z(), ER(), X())"),
            "&%"
        );
        // IJK normalised; a missing axis keeps the probe's (it stands 3 mm above (1.5, 2, 0)).
        assert_eq!(
            say(&mut s, "00014 PtMeas(Z(0), IJK(0, 0, 2))")[1],
            "00014 # IJK(0, 0, 1), Z(0), ER(1.5), X(1.5)"
        );
        // Without IJK: from the target toward the probe.
        kinds(&mut s, "00015 GoTo(X(7), Y(6), Z(4))");
        assert_eq!(
            say(&mut s, "00015 PtMeas(X(4), Y(6), Z(0))")[1],
            "00015 # IJK(0.6, 0, 0.8), Z(0), ER(1.5), X(4)"
        );
        assert_eq!(kinds(&mut s, "00016 OnPtMeasReport(X(), X())"), "&!%");
        kinds(&mut s, "00017 ClearAllErrors()");
        // A new session resets the report.
        kinds(&mut s, "00018 EndSession()");
        kinds(&mut s, "00019 StartSession()");
        assert_eq!(
            say(&mut s, "00020 PtMeas(X(1), Y(2), Z(0), IJK(0, 0, 1))")[1],
            "00020 # X(1), Y(2), Z(0)"
        );
    }

    #[test]
    fn machine_errors_have_the_spec_codes() {
        let mut s = session();
        for (line, code) in [
            (
                "00004 PtMeas(X(1), Y(2), Z(10), IJK(0, 0, 1))",
                SURFACE_NOT_FOUND,
            ),
            (
                "00006 PtMeas(X(1), Y(2), Z(-10), IJK(0, 0, 1))",
                ILLEGAL_TOUCH,
            ),
            (
                "00008 PtMeas(X(1), Y(2), Z(0), IJK(0, 0, 0))",
                VECTOR_HAS_NO_NORM,
            ),
            ("00010 PtMeas(IJK(0, 0, 1))", INCORRECT_ARGUMENTS),
            ("00012 PtMeas(X(1), X(2))", INCORRECT_ARGUMENTS),
            ("00014 PtMeas(X(\"a\"))", BAD_ARGUMENT),
            ("00016 PtMeas(X(1), R(3))", ARGUMENT_NOT_SUPPORTED),
            ("00018 GoTo(W(1))", ARGUMENT_NOT_RECOGNIZED),
            ("00020 GoTo(X(10000000))", OUT_OF_MACHINE_VOLUME),
            ("00022 Get(R())", BAD_PROPERTY),
            ("00024 FindTool(\"Probe1\")", UNSUPPORTED_COMMAND),
            ("00026 StopDaemon(E0011)", DAEMON_DOES_NOT_EXIST),
            ("E0028 OnMoveReportE(Time(0.5), X())", UNSUPPORTED_COMMAND),
        ] {
            let out = say(&mut s, line);
            assert_eq!(code_of(&out), Some(code), "{line}: {out:?}");
            assert_eq!(out.len(), 3, "{out:?}");
            let tag = &line[..5];
            let clear = format!(
                "{:05} ClearAllErrors()",
                tag.trim_start_matches('E').parse::<u32>().unwrap() + 1
            );
            assert_eq!(kinds(&mut s, &clear), "&%");
        }
        // A warning leaves no error state.
        assert_eq!(kinds(&mut s, "00030 StopAllDaemons()"), "&!%");
        assert_eq!(
            say(&mut s, "E0031 GetErrStatusE()")[1],
            "E0031 # ErrStatus(0)"
        );
        // What a machine says is sent as printable ASCII without quotes.
        s.machine_mut().fail = Some("state \"file\": l1,…,l6 in µm".into());
        let out = say(&mut s, "00032 PtMeas(X(1), Y(2), Z(0), IJK(0, 0, 1))");
        assert_eq!(
            out[1],
            "00032 ! Error(3, 0511, \"PtMeas: state 'file': l1,...,l6 in um\", \"Error processing method\")"
        );
    }

    #[test]
    fn goto_get_and_properties() {
        let mut s = session();
        assert_eq!(kinds(&mut s, "00004 GoTo(X(10), Y(11), Z(12))"), "&%");
        assert_eq!(kinds(&mut s, "00005 GoTo(Y(-3))"), "&%");
        assert_eq!(
            say(&mut s, "00006 Get(Z(), X(), Y())")[1],
            "00006 # Z(12), X(10), Y(-3)"
        );
        assert_eq!(
            kinds(
                &mut s,
                "00007 SetProp(Tool.PtMeasPar.Search(2.5), Tool.GoToPar.Speed(50))"
            ),
            "&%"
        );
        assert_eq!(
            say(
                &mut s,
                "00008 GetProp(Tool.PtMeasPar.Search(), Tool.GoToPar.Speed.Act(), Tool.PtMeasPar.Approach.Def())"
            )[1],
            "00008 # Tool.PtMeasPar.Search(2.5), Tool.GoToPar.Speed.Act(50), Tool.PtMeasPar.Approach.Def(3)"
        );
        // Out of range: the nearer limit and a warning (severity 1), no error state.
        let out = say(&mut s, "00009 SetProp(Tool.PtMeasPar.Approach(1000))");
        assert_eq!(code_of(&out), Some(ARGUMENT_OUT_OF_RANGE));
        assert!(out[1].starts_with("00009 ! Error(1, 0504"), "{out:?}");
        assert_eq!(
            say(&mut s, "00010 GetProp(Tool.PtMeasPar.Approach())")[1],
            "00010 # Tool.PtMeasPar.Approach(50)"
        );
        // Unknown and read-only properties set nothing.
        assert_eq!(
            code_of(&say(
                &mut s,
                "00011 SetProp(Tool.GoToPar.Speed(7), Tool.Foo(1))"
            )),
            Some(BAD_PROPERTY)
        );
        kinds(&mut s, "00012 ClearAllErrors()");
        assert_eq!(
            code_of(&say(&mut s, "00013 SetProp(Tool.GoToPar.Speed.Max(7))")),
            Some(BAD_PROPERTY)
        );
        kinds(&mut s, "00014 ClearAllErrors()");
        assert_eq!(
            say(&mut s, "00015 GetProp(Tool.GoToPar.Speed())")[1],
            "00015 # Tool.GoToPar.Speed(50)"
        );
        // A tool change resets the actual values to the defaults.
        kinds(&mut s, "00016 ChangeTool(\"Probe1\")");
        assert_eq!(
            say(&mut s, "00017 GetProp(Tool.GoToPar.Speed())")[1],
            "00017 # Tool.GoToPar.Speed(100)"
        );
        assert_eq!(
            say(&mut s, "00018 GetErrorInfo(1006)")[1],
            "00018 # \"Surface not found\""
        );
        let out = say(&mut s, "00019 EnumTools()");
        assert_eq!(
            out[1..4],
            [
                "00019 # \"NoTool\"",
                "00019 # \"RefTool\"",
                "00019 # \"Probe1\""
            ]
        );
    }

    #[test]
    fn abort_waits_for_clear_all_errors() {
        let mut s = session();
        assert_eq!(say(&mut s, "E0005 AbortE()"), ["E0005 &", "E0005 %"]);
        let out = say(&mut s, "00006 GoTo(X(1))");
        assert_eq!(code_of(&out), Some(USE_CLEAR_ALL_ERRORS));
        assert!(out[1].contains("AbortE"), "{out:?}");
        assert_eq!(
            say(&mut s, "E0007 GetErrStatusE()")[1],
            "E0007 # ErrStatus(1)"
        );
        assert_eq!(kinds(&mut s, "00008 ClearAllErrors()"), "&%");
        assert_eq!(kinds(&mut s, "00009 GoTo(X(1))"), "&%");
    }

    #[test]
    fn every_spec_error_has_its_text() {
        assert_eq!(spec_error(1006), Some((2, "Surface not found")));
        assert_eq!(spec_error(514), Some((2, "Use ClearAllErrors to continue")));
        assert_eq!(spec_error(4711), None);
        assert_eq!(protocol_text(&"x".repeat(5000), 10).len(), 13);
    }
}
