//! What a long sweep tells the user on stderr: one-line notes, and the progress bar that the
//! command line (and the Python package) passes to the sweep as its observer
//! ([`SweepOptions::progress`](crate::sweep::SweepOptions::progress)). The sweep itself only
//! reports to the observer.

use std::io::Write;
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use railmodal_numeric::{Observer, Progress};

/// Write one diagnostic line to stderr, ignoring a failure to write it.
pub fn note(line: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// A sweep's progress bar on stderr: `LABEL [elapsed] bar pos/len cases, ETA`, the label
/// saying how many cases were resumed; no bar for a sweep with nothing to do.
pub struct SweepBar {
    bar: Mutex<Option<ProgressBar>>,
}

impl SweepBar {
    /// The bar as a sweep's observer, or none when not `show`.
    pub fn observer(show: bool) -> Observer {
        if !show {
            return Observer::none();
        }
        Observer::new(SweepBar {
            bar: Mutex::new(None),
        })
    }

    fn bar(&self) -> std::sync::MutexGuard<'_, Option<ProgressBar>> {
        self.bar.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Progress for SweepBar {
    fn start(&self, total: u64, done: u64, what: &str) {
        *self.bar() = Some(progress_bar(total, done, what));
    }

    fn advance(&self, n: u64) {
        self.bar().iter().for_each(|b| b.inc(n));
    }

    fn finish(&self) {
        self.bar().take().iter().for_each(|b| b.finish_and_clear());
    }
}

/// A progress bar over `len` cases on stderr, `already` of them done before (resumed).
fn progress_bar(len: u64, already: u64, label: &str) -> ProgressBar {
    if len == 0 {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} cases, ETA {eta}",
        )
        .expect("constant template is valid"),
    );
    if already > 0 {
        bar.set_prefix(format!("{label} ({already} resumed)"));
    } else {
        bar.set_prefix(label.to_string());
    }
    bar
}
