//! What a long sweep tells the user on stderr: one-line notes and the progress bar.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;

/// Write one diagnostic line to stderr, ignoring a failure to write it.
pub fn note(line: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// A progress bar over `len` cases on stderr, `already` of them done before (resumed);
/// hidden unless `show`.
pub(crate) fn progress_bar(len: u64, already: u64, label: &str, show: bool) -> ProgressBar {
    if !show || len == 0 {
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
