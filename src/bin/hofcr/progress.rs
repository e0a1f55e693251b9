//! Progress bars for the command-line tool (and the heap peak it reports, from
//! [`hofcr::heap`]).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// A progress bar on stderr, hidden when stderr is not a terminal.
pub fn progress(len: u64, what: &str) -> ProgressBar {
    let target = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(len), target);
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{what} [{{elapsed_precise}}] {{bar:40}} {{pos}}/{{len}} (eta {{eta}})"
    )) {
        bar.set_style(style);
    }
    bar
}

pub use hofcr::heap::peak_heap_bytes;

/// Prints a line above the bar, or to stderr when the bar is hidden (where indicatif's own
/// `println` prints nothing), so logs of non-interactive runs keep every line.
pub fn say(bar: &ProgressBar, line: impl AsRef<str>) {
    if bar.is_hidden() {
        eprintln!("{}", line.as_ref());
    } else {
        bar.println(line);
    }
}
