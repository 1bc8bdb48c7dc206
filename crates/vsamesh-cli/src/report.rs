//! Human-readable summaries, progress bars and atomic text output.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;
use std::time::Duration;

/// The bar of a stage with a known number of steps.
fn bar_style() -> ProgressStyle {
    ProgressStyle::with_template("{msg:>14} [{bar:30}] {pos}/{len} {elapsed}")
        .map(|s| s.progress_chars("=> "))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
}

/// Progress and log lines of one command on stderr: a bar through every stage (load, repair,
/// seeding, iterations or the error-target search, meshing, writing) on a terminal, and with
/// `-v` log lines whether or not stderr is a terminal (printed above the bar when it is
/// drawn). `-q` silences both.
pub struct Reporter {
    bar: ProgressBar,
    verbose: bool,
    quiet: bool,
}

impl Reporter {
    /// A reporter whose bar starts at stage `what`, with no length yet (a spinner).
    pub fn new(quiet: bool, verbose: bool, what: &str) -> Self {
        // hidden when stderr is not a terminal or with `-q`
        let target = if quiet || !std::io::stderr().is_terminal() {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        };
        let r = Self {
            bar: ProgressBar::with_draw_target(Some(0), target),
            verbose: verbose && !quiet,
            quiet,
        };
        r.stage(what);
        r.bar.enable_steady_tick(Duration::from_millis(200));
        r
    }

    /// Enters a stage without a known length (a spinner).
    pub fn stage(&self, what: &str) {
        if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} {elapsed}") {
            self.bar.set_style(style);
        }
        self.bar.set_length(0);
        self.bar.set_position(0);
        self.bar.set_message(what.to_string());
    }

    /// Enters a stage of `len` steps.
    pub fn steps(&self, what: &str, len: u64) {
        self.bar.set_style(bar_style());
        self.bar.set_length(len);
        self.bar.set_position(0);
        self.bar.set_message(what.to_string());
    }

    /// Moves the bar to step `pos` of the current stage (and its message, when given).
    pub fn advance(&self, pos: u64, message: Option<String>) {
        self.bar.set_position(pos);
        if let Some(m) = message {
            self.bar.set_message(m);
        }
    }

    /// A log line (`-v` only).
    pub fn log(&self, line: &str) {
        if self.verbose {
            self.note(line);
        }
    }

    /// A line shown unless `-q` (warnings, notes).
    pub fn note(&self, line: &str) {
        if self.quiet {
            return;
        }
        if self.bar.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.suspend(|| eprintln!("{line}"));
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Drop for Reporter {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// Writes `text` to `path` atomically: a temporary file in the same folder, then a rename, so
/// the destination is never left half-written.
pub fn write_text_atomic(path: &Path, text: &str) -> std::io::Result<()> {
    write_bytes_atomic(path, text.as_bytes())
}

/// [`write_text_atomic`] for bytes.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
