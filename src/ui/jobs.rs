//! Long work off the UI thread: a [`Job`] runs a closure on a helper thread with a progress
//! counter and a cancel flag, and hands its result back through a channel that the UI
//! polls each frame. Identification has its own richer worker in `workbench`; maps, Monte
//! Carlo draws and planning use this one.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::Instant;

/// A computation running on a helper thread.
pub struct Job<T> {
    rx: Receiver<Result<T, String>>,
    cancel: Arc<AtomicBool>,
    pub progress: Arc<AtomicUsize>,
    /// What `progress` counts up to (0: unknown).
    pub total: usize,
    pub started: Instant,
    /// What it is doing, for the progress line and the log.
    pub what: String,
}

impl<T: Send + 'static> Job<T> {
    /// Starts `work(progress, cancel)` on a new thread; `wake` is called when it ends so the
    /// UI can repaint.
    pub fn spawn(
        what: impl Into<String>,
        total: usize,
        wake: impl Fn() + Send + 'static,
        work: impl FnOnce(&AtomicUsize, &AtomicBool) -> Result<T, String> + Send + 'static,
    ) -> Self {
        let (tx, rx) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let progress = Arc::new(AtomicUsize::new(0));
        let (c, p) = (cancel.clone(), progress.clone());
        let what = what.into();
        eprintln!("{what} started");
        std::thread::spawn(move || {
            let _ = tx.send(work(&p, &c));
            wake();
        });
        Self {
            rx,
            cancel,
            progress,
            total,
            started: Instant::now(),
            what,
        }
    }

    /// The result, once there is one.
    pub fn poll(&self) -> Option<Result<T, String>> {
        match self.rx.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                Some(Err(format!("{}: the worker stopped", self.what)))
            }
        }
    }

    /// Asks the work to stop; it ends with an error saying so.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Done so far, 0 to 1 (0 when the total is unknown).
    pub fn fraction(&self) -> f32 {
        if self.total == 0 {
            0.0
        } else {
            (self.progress.load(Ordering::Relaxed) as f32 / self.total as f32).min(1.0)
        }
    }

    /// Waits for the result (tests and scripted runs).
    pub fn wait(self) -> Result<T, String> {
        self.rx
            .recv()
            .unwrap_or_else(|_| Err(format!("{}: the worker stopped", self.what)))
    }
}
