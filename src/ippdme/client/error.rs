//! [`ClientError`]: why a command did not give its answer, named with the command line it
//! happened on and, when the server said something, the server's words; and what the
//! caller may still do with the connection after it.

use super::super::protocol::{MAX_LINE, ServerError, SyntaxError};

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
