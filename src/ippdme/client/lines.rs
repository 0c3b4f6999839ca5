//! Reading one line of the server's within the deadline: printable ASCII (spec 6.1.1) of at
//! most `MAX_LINE` characters, the rest of an overlong line skipped, each line kept in the
//! transcript; then parsed, and while a session is ended after a fault, unreadable lines
//! skipped. The timeout's error says whether anything came at all.

use std::io::Read;
use std::time::Instant;

use super::super::protocol::{MAX_LINE, Response, SyntaxError, parse_response};
use super::connection::Client;
use super::error::ClientError;
use super::limits::MAX_TRANSACTION_LINES;

/// A line as a message shows it: at most 200 bytes, then its length.
pub(super) fn shorten(line: &str) -> String {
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

impl Client {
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
    pub(super) fn next_response(
        &mut self,
        command: &str,
        deadline: Instant,
    ) -> Result<Response, ClientError> {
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

    pub(super) fn too_much(&self, command: &str, what: String) -> ClientError {
        ClientError::TooMuch {
            command: command.to_string(),
            what,
        }
    }

    /// The last line received, as the server sent it (shortened).
    pub(super) fn last_received(&self) -> String {
        let last = self.transcript.back().map_or("", String::as_str);
        last.strip_prefix("< ").unwrap_or(last).to_string()
    }

    pub(super) fn last_command(&self) -> String {
        self.transcript
            .iter()
            .rev()
            .find_map(|l| l.strip_prefix("> "))
            .unwrap_or("")
            .to_string()
    }
}
