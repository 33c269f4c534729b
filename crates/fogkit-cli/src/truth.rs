//! `--truth TRUTH.csv`: the simulator's truth file (`fogkit simulate
//! --truth`), columns `t,true_rate,bias,trend,noise,spike` in output units,
//! one row per sample. Read whole before the run; its length is checked
//! against the input's once that is known.

use crate::error::{CliError, CliResult};
use std::path::Path;

/// The true signal of a recording: per sample, `true_rate + bias + trend`
/// (the columns present; `trend` is required) — what a fitted trend
/// line, which keeps each segment's mean, estimates.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// The true signal, one value per sample.
    pub signal: Vec<f64>,
}

/// Read `path` as a truth file. Errors (exit 2, one line naming the file):
/// unreadable, no header, no `trend` column, a value that is not a number.
pub fn read_truth(path: &Path) -> CliResult<Truth> {
    let name = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::input(format!(
            "{name}: --truth: cannot read: {}",
            crate::output::io_message(&e)
        ))
    })?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(CliError::input(format!(
            "{name}: --truth: empty; expected the simulator's truth file (t,true_rate,bias,trend,noise,spike)"
        )));
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |c: &str| cols.iter().position(|h| *h == c);
    let Some(trend) = find("trend") else {
        let shown: String = header.chars().take(80).collect();
        return Err(CliError::input(format!(
            "{name}:1: --truth: no column 'trend' (found {shown:?}); expected the simulator's truth file (t,true_rate,bias,trend,noise,spike)"
        )));
    };
    let parts: Vec<(usize, &str)> = [Some(trend), find("true_rate"), find("bias")]
        .into_iter()
        .flatten()
        .map(|i| (i, cols[i]))
        .collect();
    let mut signal = Vec::new();
    for (ln, line) in lines {
        let fields: Vec<&str> = line.split(',').collect();
        let mut v = 0.0;
        for &(i, col) in &parts {
            let f = fields.get(i).map_or("", |f| f.trim());
            let x: f64 = f
                .parse()
                .ok()
                .filter(|x: &f64| x.is_finite())
                .ok_or_else(|| {
                    let shown: String = f.chars().take(40).collect();
                    CliError::input(format!(
                    "{name}:{}: --truth: column '{col}': expected a finite number, found {shown:?}",
                    ln + 1
                ))
                })?;
            v += x;
        }
        signal.push(v);
    }
    Ok(Truth { signal })
}

impl Truth {
    /// Check that the truth has one row per sample of `input` (`samples`).
    pub fn check_len(&self, path: &Path, samples: u64, input: &str) -> CliResult {
        if self.signal.len() as u64 == samples {
            return Ok(());
        }
        Err(CliError::input(format!(
            "{}: --truth: {} rows, but {input} has {samples} samples; expected the truth file of this recording (one row per sample)",
            path.display(),
            self.signal.len()
        )))
    }
}
