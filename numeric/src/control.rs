//! How a caller watches and stops a long run (a simulation, a contact sweep, a study): a
//! progress observer and a cancellation token, passed in the run's options, as argmin's
//! executor takes its observers and its Ctrl-C flag.
//!
//! The libraries only report to a [`Progress`] and poll a [`CancellationToken`]; they draw no
//! bars and install no signal handlers. A program draws the bars (its implementation of
//! [`Progress`]) and sets the token from its signal handler; the Python bindings set theirs
//! when Python reports a `KeyboardInterrupt`.

use std::fmt;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// A flag that asks a run to stop: cloned into the run's options, set by whoever watches
/// (a signal handler, another thread). A run polls it at its natural breaks (an output
/// sample, a case, a run of a study) and stops there, keeping what it computed. Once set it
/// stays set; a new run takes a new token.
#[derive(Clone, Debug, Default)]
pub struct CancellationToken(Arc<AtomicBool>);

impl CancellationToken {
    /// A token that is not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// Ask every run holding a clone of this token to stop. Returns whether it had been
    /// cancelled before (a second Ctrl-C, which a program may take as "stop at once").
    pub fn cancel(&self) -> bool {
        self.0.swap(true, Ordering::Relaxed)
    }

    /// Whether [`cancel`](Self::cancel) has been called on this token or a clone of it.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// What a long run tells its observer: it starts a task of `total` units (of which `done`
/// were done before, e.g. resumed from a checkpoint), advances, and finishes. Called from the
/// run's worker threads, hence `Send + Sync`. The run decides the unit (cases, runs,
/// microseconds of simulated time); the observer decides how to show it.
pub trait Progress: Send + Sync {
    /// A task of `total` units starts, `done` of them done already; `what` names it
    /// (`"sweep"`, `"shard 2/4"`, `"runs"`).
    fn start(&self, total: u64, done: u64, what: &str);
    /// `n` more units are done.
    fn advance(&self, n: u64);
    /// The task ended (finished, failed or cancelled).
    fn finish(&self);
}

/// The progress observer of a run's options: shared (a clone reports to the same observer),
/// or none (the default), which reports nowhere.
#[derive(Clone, Default)]
pub struct Observer(Option<Arc<dyn Progress>>);

impl Observer {
    /// Report to `progress`.
    pub fn new(progress: impl Progress + 'static) -> Self {
        Observer(Some(Arc::new(progress)))
    }

    /// Report nowhere.
    pub fn none() -> Self {
        Observer(None)
    }

    /// Whether there is an observer to report to.
    pub fn is_some(&self) -> bool {
        self.0.is_some()
    }

    /// [`Progress::start`] on the observer, if there is one.
    pub fn start(&self, total: u64, done: u64, what: &str) {
        if let Some(p) = &self.0 {
            p.start(total, done, what);
        }
    }

    /// [`Progress::advance`] on the observer, if there is one.
    pub fn advance(&self, n: u64) {
        if let Some(p) = &self.0 {
            p.advance(n);
        }
    }

    /// [`Progress::finish`] on the observer, if there is one.
    pub fn finish(&self) {
        if let Some(p) = &self.0 {
            p.finish();
        }
    }
}

impl fmt::Debug for Observer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.0.is_some() {
            "Observer(Some(..))"
        } else {
            "Observer(None)"
        })
    }
}

/// A [`Progress`] that tallies what it is told, for a caller that polls a run (from another
/// thread, a GUI) instead of drawing a bar, and for tests of what a run reports. Clones share
/// the tally.
#[derive(Clone, Debug, Default)]
pub struct ProgressTally(Arc<Tally>);

#[derive(Debug, Default)]
struct Tally {
    started: Mutex<Vec<(u64, u64, String)>>,
    advanced: AtomicU64,
    finished: AtomicUsize,
}

impl ProgressTally {
    /// Every [`Progress::start`] so far: (total, done, what).
    pub fn starts(&self) -> Vec<(u64, u64, String)> {
        self.0
            .started
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// The sum of every [`Progress::advance`] so far.
    pub fn advanced(&self) -> u64 {
        self.0.advanced.load(Ordering::Relaxed)
    }

    /// How many times [`Progress::finish`] was called.
    pub fn finished(&self) -> usize {
        self.0.finished.load(Ordering::Relaxed)
    }
}

impl Progress for ProgressTally {
    fn start(&self, total: u64, done: u64, what: &str) {
        self.0
            .started
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((total, done, what.into()));
    }
    fn advance(&self, n: u64) {
        self.0.advanced.fetch_add(n, Ordering::Relaxed);
    }
    fn finish(&self) {
        self.0.finished.fetch_add(1, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cancelled_token_is_cancelled_in_every_clone_and_says_so_the_second_time() {
        let token = CancellationToken::new();
        let clone = token.clone();
        assert!(!clone.is_cancelled());
        assert!(!token.cancel(), "the first cancel finds it not cancelled");
        assert!(clone.is_cancelled());
        assert!(clone.cancel(), "the second cancel finds it cancelled");
        assert!(
            !CancellationToken::new().is_cancelled(),
            "a new token is independent"
        );
    }

    /// Records the calls it gets.
    #[derive(Default)]
    struct Log(Mutex<Vec<String>>);

    impl Progress for Arc<Log> {
        fn start(&self, total: u64, done: u64, what: &str) {
            self.0
                .lock()
                .unwrap()
                .push(format!("start {total} {done} {what}"));
        }
        fn advance(&self, n: u64) {
            self.0.lock().unwrap().push(format!("advance {n}"));
        }
        fn finish(&self) {
            self.0.lock().unwrap().push("finish".into());
        }
    }

    #[test]
    fn an_observer_and_its_clones_forward_every_call_in_order_and_none_forwards_nothing() {
        let log = Arc::new(Log::default());
        let observer = Observer::new(log.clone());
        let clone = observer.clone();
        observer.start(3, 1, "cases");
        clone.advance(2);
        observer.finish();
        assert_eq!(
            *log.0.lock().unwrap(),
            ["start 3 1 cases", "advance 2", "finish"]
        );
        assert!(observer.is_some());
        let none = Observer::none();
        none.start(1, 0, "x");
        none.advance(1);
        none.finish();
        assert!(!none.is_some());
        assert_eq!(format!("{none:?}"), "Observer(None)");
    }
}
