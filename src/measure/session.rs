//! [`LiveSession`]: an open I++ DME session with the probe chosen. Opening it (version,
//! machine class, homing, the tools and the probe, the report's keys, the set-up's speeds and
//! approach), what the server said of itself ([`ServerInfo`]), and its end: after
//! `ClearAllErrors()` when the server is in its error state, or as far as the link stands
//! after a fault.

use std::time::Duration;

use super::{BaseMeasurement, LiveError, Stage};
use crate::cmm::probing::ProbeSetup;
use crate::ippdme::{AbortHandle, Client};

/// Tools the default probe is never (spec 6.3.2.14: `NoTool` cannot measure, `RefTool` is
/// the server's reference, `UnDefTool` what a failed tool change leaves). The one list:
/// `hexcal measure --tool`'s help says it with [`not_probes_words`], and docs/FORMATS.md
/// names the same tools (a unit test reads it).
pub const NOT_PROBES: [&str; 3] = ["NoTool", "RefTool", "UnDefTool"];

/// The probe a session takes when none is asked for: the first tool the server lists
/// (`EnumTools()`) that is none of [`NOT_PROBES`].
pub fn default_probe(tools: &[String]) -> Option<&str> {
    tools
        .iter()
        .map(String::as_str)
        .find(|t| !NOT_PROBES.contains(t))
}

/// [`NOT_PROBES`] as a sentence says them: `NoTool, RefTool and UnDefTool`.
pub fn not_probes_words() -> String {
    match NOT_PROBES.split_last() {
        Some((last, [])) => last.to_string(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// What the server said about itself when the session opened.
#[derive(Debug, Clone, PartialEq)]
pub struct ServerInfo {
    pub address: String,
    pub dme_version: String,
    pub machine_class: String,
    pub tools: Vec<String>,
    /// The tool in use.
    pub tool: String,
    /// Whether `Home()` was sent (the machine was not homed).
    pub homed_now: bool,
}

impl ServerInfo {
    /// One line for the status bar and stderr.
    pub fn describe(&self) -> String {
        format!(
            "{}: I++ DME {}, {}, tools {}; probing with {}{}",
            self.address,
            self.dme_version,
            self.machine_class,
            self.tools.join(", "),
            self.tool,
            if self.homed_now { " (homed now)" } else { "" }
        )
    }
}

/// An open I++ DME session on a CMM, with the probe chosen.
pub struct LiveSession {
    pub(super) client: Client,
    pub info: ServerInfo,
    pub setup: ProbeSetup,
    pub(super) base: Option<BaseMeasurement>,
}

impl LiveSession {
    /// Connects and opens the session: `StartSession()`, `GetDMEVersion()`,
    /// `GetMachineClass()`, `Home()` unless `IsHomed()`, `EnumTools()`, `ChangeTool(..)`
    /// (`tool`, or the first tool that can measure), `OnPtMeasReport(X(), Y(), Z(), IJK())`,
    /// and the set-up's speeds. A failure after the connection ends the session properly.
    pub fn open(
        address: &str,
        tool: Option<&str>,
        setup: ProbeSetup,
        timeout: Duration,
    ) -> Result<LiveSession, LiveError> {
        setup.validate()?;
        let stage = Stage::Session;
        let client = Client::connect(address, timeout).map_err(|e| LiveError::client(&stage, e))?;
        let mut session = LiveSession {
            client,
            info: ServerInfo {
                address: address.to_string(),
                dme_version: String::new(),
                machine_class: String::new(),
                tools: Vec::new(),
                tool: String::new(),
                homed_now: false,
            },
            setup,
            base: None,
        };
        match session.start(tool) {
            Ok(()) => Ok(session),
            Err(e) => {
                session.close_after(&e);
                Err(e)
            }
        }
    }

    fn start(&mut self, tool: Option<&str>) -> Result<(), LiveError> {
        let stage = Stage::Session;
        let c = &mut self.client;
        let err = |e| LiveError::client(&stage, e);
        c.start_session().map_err(err)?;
        self.info.dme_version = c.dme_version().map_err(err)?;
        self.info.machine_class = c.machine_class().map_err(err)?;
        if !c.is_homed().map_err(err)? {
            c.home().map_err(err)?;
            self.info.homed_now = true;
        }
        self.info.tools = c.enum_tools().map_err(err)?;
        let chosen = match tool {
            Some(t) if self.info.tools.iter().any(|x| x == t) => t.to_string(),
            Some(t) => {
                return Err(LiveError::NoSuchTool {
                    asked: t.into(),
                    tools: self.info.tools.clone(),
                });
            }
            None => default_probe(&self.info.tools)
                .map(str::to_string)
                .ok_or_else(|| LiveError::NoProbe {
                    tools: self.info.tools.clone(),
                })?,
        };
        c.change_tool(&chosen).map_err(err)?;
        self.info.tool = chosen;
        c.on_pt_meas_report(&["X", "Y", "Z", "IJK"]).map_err(err)?;
        let s = self.setup;
        for (path, value) in [
            ("Tool.GoToPar.Speed", s.move_speed_mm_s),
            ("Tool.GoToPar.Accel", s.move_accel_mm_s2),
            ("Tool.PtMeasPar.Speed", s.probe_speed_mm_s),
            ("Tool.PtMeasPar.Accel", s.probe_accel_mm_s2),
        ] {
            if let Some(v) = value {
                c.set_prop(path, v).map_err(err)?;
            }
        }
        // Always: a server's own approach may not fit the holes (see `ProbeSetup::approach`).
        for path in ["Tool.PtMeasPar.Approach", "Tool.PtMeasPar.Retract"] {
            c.set_prop(path, s.approach()).map_err(err)?;
        }
        Ok(())
    }

    /// Sends `AbortE()` from another thread (the window's Abort button).
    pub fn abort_handle(&self) -> AbortHandle {
        self.client.abort_handle()
    }

    pub fn base(&self) -> Option<&BaseMeasurement> {
        self.base.as_ref()
    }

    /// Uses a base measured earlier (`--resume` with the features file's base rows).
    pub fn set_base(&mut self, base: BaseMeasurement) {
        self.base = Some(base);
    }

    /// The last lines of the conversation, for a message or the window's log.
    pub fn transcript(&self) -> Vec<String> {
        self.client.transcript().map(str::to_string).collect()
    }

    /// `ClearAllErrors()`: leaves the server's error state (after an error reply or an
    /// `AbortE()`) so that the session goes on, the base kept (the window's "Clear errors").
    pub fn clear_errors(&mut self) -> Result<(), LiveError> {
        self.client
            .clear_all_errors()
            .map_err(|e| LiveError::client(&Stage::Session, e))
    }

    /// Ends the session (`EndSession()`), after `ClearAllErrors()` when the server is in
    /// its error state.
    pub fn close(mut self) -> Result<(), LiveError> {
        let stage = Stage::Session;
        let in_error = self
            .client
            .err_status()
            .map_err(|e| LiveError::client(&stage, e))?;
        if in_error || self.client.abort_requested() {
            self.client
                .clear_all_errors()
                .map_err(|e| LiveError::client(&stage, e))?;
        }
        self.client
            .end_session()
            .map_err(|e| LiveError::client(&stage, e))
    }

    /// Ends the session after `error`, as far as the link still stands: `AbortE()` when a
    /// command is pending, then `ClearAllErrors()` and `EndSession()`, each with a short
    /// wait ([`Client::end_after_fault`]); a connection that is gone is left.
    pub fn close_after(&mut self, error: &LiveError) {
        let stands = match error {
            LiveError::Client { error, .. } => error.link_stands(),
            _ => true,
        };
        if stands {
            self.client.end_after_fault();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_probe_skips_the_tools_that_cannot_measure() {
        let tools = |names: &[&str]| names.iter().map(|n| n.to_string()).collect::<Vec<_>>();
        let listed = tools(&["NoTool", "RefTool", "UnDefTool", "Probe1", "Probe2"]);
        assert_eq!(default_probe(&listed), Some("Probe1"));
        assert_eq!(default_probe(&tools(&["NoTool", "UnDefTool"])), None);
        assert_eq!(not_probes_words(), "NoTool, RefTool and UnDefTool");
    }

    #[test]
    fn formats_md_names_the_tools_the_default_probe_skips() {
        let docs = include_str!("../../docs/FORMATS.md");
        let quoted: Vec<String> = NOT_PROBES.iter().map(|t| format!("`{t}`")).collect();
        let (last, rest) = quoted.split_last().unwrap();
        let words = format!("other than {} and {last}", rest.join(", "));
        assert!(
            docs.split_whitespace()
                .collect::<Vec<_>>()
                .join(" ")
                .contains(&words),
            "docs/FORMATS.md should say the default probe is the first tool {words}"
        );
    }
}
