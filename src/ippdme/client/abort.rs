//! Stopping what the server does: [`AbortHandle`] sends `AbortE()` from any thread while
//! the client waits, the client's own `AbortE()` and its completion, and the end of a session
//! after a fault.

use std::io::Write;
use std::net::TcpStream;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use super::super::protocol::Tag;
use super::connection::{Client, Shared};
use super::error::ClientError;
use super::limits::CLOSE_WAIT;
use super::transaction::Phase;

/// Sends `AbortE()` from any thread while the client waits for a reply.
#[derive(Clone)]
pub struct AbortHandle {
    pub(super) writer: Arc<Mutex<TcpStream>>,
    pub(super) shared: Arc<Shared>,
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

impl Client {
    pub fn abort_handle(&self) -> AbortHandle {
        AbortHandle {
            writer: Arc::clone(&self.writer),
            shared: Arc::clone(&self.shared),
        }
    }

    pub(super) fn abort_pending(&self) -> bool {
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

    /// Reads until the pending `AbortE()` is complete.
    pub(super) fn finish_abort(
        &mut self,
        command: &str,
        deadline: Instant,
    ) -> Result<(), ClientError> {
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
