//! The bounds of the dynamic checks of one service instance: how many run
//! at once and how many more may wait.

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use tokio::sync::Semaphore;

/// The bounds shared by every check of one service instance.
pub struct DynamicRunner {
    pub(super) slots: Semaphore,
    /// Checks admitted and not finished (running or waiting).
    admitted: AtomicUsize,
    pub(super) capacity: usize,
}

impl DynamicRunner {
    pub fn new(concurrency: usize, queue: usize) -> Self {
        Self {
            slots: Semaphore::new(concurrency),
            admitted: AtomicUsize::new(0),
            capacity: concurrency + queue,
        }
    }

    /// Admit one more check unless the runner is full.
    pub(super) fn admit(self: &Arc<Self>) -> Option<Admission> {
        let before = self.admitted.fetch_add(1, Ordering::SeqCst);
        if before >= self.capacity {
            self.admitted.fetch_sub(1, Ordering::SeqCst);
            return None;
        }
        Some(Admission(self.clone()))
    }
}

/// A place in the runner, given back when the check ends.
pub(super) struct Admission(Arc<DynamicRunner>);

impl Drop for Admission {
    fn drop(&mut self) {
        self.0.admitted.fetch_sub(1, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_runner_admits_concurrency_plus_queue_and_frees_places() {
        let runner = Arc::new(DynamicRunner::new(1, 2));
        let held: Vec<Admission> = (0..3).map(|_| runner.admit().expect("room")).collect();
        assert!(runner.admit().is_none(), "a fourth check is refused");
        drop(held);
        assert!(runner.admit().is_some(), "places come back when checks end");
    }
}
