//! Long work off the UI thread: a [`Job`] runs a closure on a helper thread with a progress
//! counter, a one-line status and a cancel flag, and hands its result back through a
//! channel that the UI polls each frame (and that a test or a scripted run can wait on).
//! Identification, maps, Monte Carlo draws and planning all use it.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use super::error::WorkbenchError;

/// What the work sees of its job: where to report progress, and whether to stop.
pub struct Progress {
    done: Arc<AtomicUsize>,
    status: Arc<Mutex<String>>,
    cancel: Arc<AtomicBool>,
    wake: Box<dyn Fn() + Send + Sync>,
}

impl Progress {
    /// Steps done so far (out of the job's `total`).
    pub fn set(&self, done: usize) {
        self.done.store(done, Ordering::Relaxed);
        (self.wake)();
    }

    /// A short line on what it is doing now, e.g. `iteration 3, cost 1.9e1`.
    pub fn status(&self, text: String) {
        if let Ok(mut s) = self.status.lock() {
            *s = text;
        }
        (self.wake)();
    }

    pub fn counter(&self) -> &AtomicUsize {
        &self.done
    }

    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    pub fn cancel_flag(&self) -> &AtomicBool {
        &self.cancel
    }
}

/// A computation running on a helper thread.
pub struct Job<T> {
    rx: Receiver<Result<T, WorkbenchError>>,
    cancel: Arc<AtomicBool>,
    done: Arc<AtomicUsize>,
    status: Arc<Mutex<String>>,
    /// What `progress` counts up to (0: unknown).
    pub total: usize,
    pub started: Instant,
    /// What it is doing, for the progress line and the log.
    pub what: String,
}

impl<T: Send + 'static> Job<T> {
    /// Starts `work(progress)` on a new thread; `wake` is called on every report and when
    /// it ends so the UI can repaint.
    pub fn spawn(
        what: impl Into<String>,
        total: usize,
        wake: impl Fn() + Send + Sync + 'static,
        work: impl FnOnce(&Progress) -> Result<T, WorkbenchError> + Send + 'static,
    ) -> Self {
        let (tx, rx) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicUsize::new(0));
        let status = Arc::new(Mutex::new(String::new()));
        let what = what.into();
        eprintln!("{what} started");
        let progress = Progress {
            done: done.clone(),
            status: status.clone(),
            cancel: cancel.clone(),
            wake: Box::new(wake),
        };
        std::thread::spawn(move || {
            let result = work(&progress);
            let _ = tx.send(result);
            (progress.wake)();
        });
        Self {
            rx,
            cancel,
            done,
            status,
            total,
            started: Instant::now(),
            what,
        }
    }

    /// The result, once there is one.
    pub fn poll(&self) -> Option<Result<T, WorkbenchError>> {
        match self.rx.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err(WorkbenchError::WorkerStopped {
                what: self.what.clone(),
            })),
        }
    }

    /// Asks the work to stop; it ends with [`WorkbenchError::Cancelled`].
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }

    pub fn status(&self) -> String {
        self.status.lock().map(|s| s.clone()).unwrap_or_default()
    }

    /// Done so far, 0 to 1 (`None` when the total is unknown).
    pub fn fraction(&self) -> Option<f32> {
        (self.total > 0).then(|| (self.done() as f32 / self.total as f32).min(1.0))
    }

    /// Blocks until the result arrives (tests and scripted runs).
    pub fn wait(self) -> Result<T, WorkbenchError> {
        self.rx
            .recv()
            .unwrap_or_else(|_| Err(WorkbenchError::WorkerStopped { what: self.what }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_reports_progress_and_its_result() {
        let job = Job::spawn(
            "count",
            10,
            || {},
            |p| {
                for i in 1..=10 {
                    p.set(i);
                }
                p.status("counted".into());
                Ok(42)
            },
        );
        assert_eq!(job.wait().unwrap(), 42);
    }

    #[test]
    fn a_cancelled_job_says_so() {
        let (go_tx, go_rx) = channel::<()>();
        let job: Job<()> = Job::spawn(
            "wait",
            0,
            || {},
            move |p| {
                let _ = go_rx.recv();
                if p.cancelled() {
                    Err(WorkbenchError::Cancelled {
                        what: "wait".into(),
                    })
                } else {
                    Ok(())
                }
            },
        );
        job.cancel();
        let _ = go_tx.send(());
        assert!(job.wait().unwrap_err().is_cancelled());
    }
}
