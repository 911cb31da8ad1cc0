//! What a long computation reports to, and what can stop it: progress by part, a deadline, a
//! cancellation flag. A study hands its observer's [`Watch`] to the continuation engine (in
//! [`crate::cont::Settings::watch`]), so a stop takes effect inside a branch, between two of
//! its points, not only between the study's parts.

use crate::cont::Watch;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;

/// Receives progress from a study and says when it must stop.
pub trait Observer: Sync {
    /// `part` has `done` of `total` steps done (`done = 0` when it starts).
    fn progress(&self, _part: &str, _done: usize, _total: usize) {}

    /// The deadline and cancellation flag the study and its continuations check.
    fn watch(&self) -> Watch {
        Watch::default()
    }
}

/// An observer that neither reports nor stops.
pub struct Quiet;

impl Observer for Quiet {}

/// Stops a study at a deadline, or when its flag is raised (from another thread, say).
#[derive(Debug, Clone, Default)]
pub struct Deadline(pub Watch);

impl Deadline {
    /// Stops at `at`.
    pub fn at(at: Instant) -> Self {
        Deadline(Watch {
            deadline: Some(at),
            cancel: None,
        })
    }

    /// Stops when `flag` is raised.
    pub fn on(flag: Arc<AtomicBool>) -> Self {
        Deadline(Watch {
            deadline: None,
            cancel: Some(flag),
        })
    }
}

impl Observer for Deadline {
    fn watch(&self) -> Watch {
        self.0.clone()
    }
}
