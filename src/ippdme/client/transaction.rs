//! One transaction (spec 6.2.3): the command sent with its tag, then its lines read to the
//! `%` within the deadline and the limits, the lines of other tags handled on the way
//! (unsolicited errors that refuse or stop it, the completion of an `AbortE()`, daemons'
//! events, the late lines of a transaction given up), and the [`Reply`] it returned.

use std::io::Write;
use std::time::Instant;

use super::super::codes::EMERGENCY_STOP;
use super::super::protocol::{Command, Item, Response, ResponseKind, ServerError, Tag};
use super::connection::Client;
use super::error::ClientError;
use super::limits::{MAX_DATA_BYTES, MAX_DATA_LINES, MAX_PT_MEAS_DATA, UNSOLICITED_KEPT};
use super::lines::shorten;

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

/// Where a line that is not the transaction's own arrived.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Phase {
    /// Before the transaction's `&`: a severe unsolicited error is the command's refusal.
    BeforeAck,
    /// After it: a severe unsolicited error stops the command.
    Running,
    /// Waiting for an `AbortE()` to complete: only the emergency stop stops.
    Aborting,
}

impl Client {
    /// Handles a line that is not the current transaction's; `Ok(true)` when it was the
    /// completion of a pending `AbortE()`.
    pub(super) fn side_line(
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
}
