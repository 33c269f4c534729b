//! Progress bars on standard error: only when it is a terminal and not
//! `--quiet` (CLI.md), and only for jobs that take more than about a second.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::Duration;

fn make(total: Option<u64>, tmpl: &str, hidden: bool) -> ProgressBar {
    if hidden || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::with_draw_target(total, ProgressDrawTarget::stderr_with_hz(4));
    if let Ok(style) = ProgressStyle::with_template(tmpl) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.enable_steady_tick(Duration::from_millis(250));
    pb
}

/// A bar over bytes (reading an input).
pub fn bytes_bar(total: Option<u64>, what: &str, hidden: bool) -> ProgressBar {
    let tmpl = match total {
        Some(_) => format!("{what} [{{bar:40}}] {{percent:>3}}% {{binary_bytes}}/{{binary_total_bytes}} eta {{eta}}"),
        None => format!("{what} {{spinner}} {{binary_bytes}} {{elapsed}}"),
    };
    make(total, &tmpl, hidden)
}

/// A bar over items (samples, taus).
pub fn items_bar(total: u64, what: &str, hidden: bool) -> ProgressBar {
    make(
        Some(total),
        &format!("{what} [{{bar:40}}] {{percent:>3}}% {{human_pos}}/{{human_len}} eta {{eta}}"),
        hidden,
    )
}

/// A spinner for work without a known size.
pub fn spinner(what: &str, hidden: bool) -> ProgressBar {
    make(None, &format!("{what} {{spinner}} {{elapsed}}"), hidden)
}

/// A status line for a job that runs until it is stopped (`fogkit
/// record`): a spinner and the message set on it, redrawn about 4 times a
/// second; hidden when standard error is not a terminal or with `hidden`.
pub fn status_line(hidden: bool) -> ProgressBar {
    if hidden || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr_with_hz(4));
    if let Ok(style) = ProgressStyle::with_template("{spinner} {elapsed} {wide_msg}") {
        pb.set_style(style);
    }
    pb.enable_steady_tick(Duration::from_millis(250));
    pb
}
