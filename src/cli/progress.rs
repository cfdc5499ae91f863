//! What the commands tell a person while they work, on stderr: the steps of
//! `run`, warnings, and a progress bar over each pass over a scan (hidden
//! when stderr is not a terminal or with --quiet).

use std::io::IsTerminal;
use std::path::Path;
use std::sync::Mutex;
use tunnelscan::pipeline::Observer;

/// A progress bar on stderr over the scan's points, hidden when stderr is not
/// a terminal or with --quiet.
pub(super) fn progress_bar(scan: &Path, quiet: bool) -> anyhow::Result<indicatif::ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return Ok(indicatif::ProgressBar::hidden());
    }
    let total = tunnelscan::scan::Source::open(scan)?.header().number_of_points();
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} points {per_sec} eta {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    Ok(bar)
}

/// The [`Observer`] of the command line: steps (unless quiet) and warnings
/// (always) on stderr prefixed `tunnelscan:`, a bar over each pass.
pub(super) struct Terminal {
    quiet: bool,
    bar: Mutex<Option<indicatif::ProgressBar>>,
}

impl Terminal {
    pub(super) fn new(quiet: bool) -> Terminal {
        Terminal { quiet, bar: Mutex::new(None) }
    }

    /// Says `message` on stderr unless quiet.
    pub(super) fn say(&self, message: &str) {
        if !self.quiet {
            eprintln!("tunnelscan: {message}");
        }
    }
}

impl Observer for Terminal {
    fn step(&self, step: usize, steps: usize, what: &str) {
        self.say(&format!("[{step}/{steps}] {what}"));
    }

    fn warn(&self, message: &str) {
        eprintln!("tunnelscan: warning: {message}");
    }

    fn pass_begin(&self, scan: &Path) {
        // A scan whose header cannot be read fails in the pass itself, with its message.
        let bar = progress_bar(scan, self.quiet).unwrap_or_else(|_| indicatif::ProgressBar::hidden());
        *self.bar.lock().unwrap_or_else(|e| e.into_inner()) = Some(bar);
    }

    fn pass_progress(&self, points: u64) {
        if let Some(bar) = self.bar.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
            bar.set_position(points);
        }
    }

    fn pass_end(&self) {
        if let Some(bar) = self.bar.lock().unwrap_or_else(|e| e.into_inner()).take() {
            bar.finish_and_clear();
        }
    }
}
