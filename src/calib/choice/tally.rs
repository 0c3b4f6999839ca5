//! The progress of the model choice's fits ([`Tally`]): how many of how many are done, the
//! fits run on rayon's threads while the caller's thread reports each as it ends, and
//! cancelling.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

use rayon::prelude::*;

/// Progress of the fits: how many of how many are done, and whether to stop.
pub(super) struct Tally<'p> {
    pub(super) done: usize,
    pub(super) total: usize,
    pub(super) progress: &'p mut dyn FnMut(usize, usize) -> bool,
    pub(super) cancel: AtomicBool,
}

impl Tally<'_> {
    /// Counts `n` fits that need not run, and reports.
    pub(super) fn skip(&mut self, n: usize) {
        self.done += n;
        if !self.cancelled() && !(self.progress)(self.done, self.total) {
            self.cancel.store(true, Ordering::Relaxed);
        }
    }

    pub(super) fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// `work` of each of `jobs` on rayon's threads, in order, while this thread reports each
    /// as it ends: `progress` belongs to the caller's thread (a window's job, a terminal) and
    /// need not be Sync.
    pub(super) fn run<J: Sync, T: Send>(
        &mut self,
        jobs: &[J],
        work: impl Fn(&J, &AtomicBool) -> T + Sync,
    ) -> Vec<T> {
        let (tx, rx) = mpsc::channel::<()>();
        let cancel = &self.cancel;
        std::thread::scope(|scope| {
            let work = &work;
            let worker = scope.spawn(move || {
                let tx = tx;
                jobs.par_iter()
                    .map(|j| {
                        let r = work(j, cancel);
                        // The receiver only goes away once every job has ended.
                        let _ = tx.send(());
                        r
                    })
                    .collect::<Vec<_>>()
            });
            while rx.recv().is_ok() {
                self.done += 1;
                if !cancel.load(Ordering::Relaxed) && !(self.progress)(self.done, self.total) {
                    cancel.store(true, Ordering::Relaxed);
                }
            }
            worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        })
    }
}
