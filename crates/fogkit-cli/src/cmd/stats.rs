//! `fogkit stats`: mean, variance, min, max and bias stability.

use crate::error::{CliError, CliResult};
use crate::input::{InputArgs, Opened};
use fogkit::report::{stats_json, WindowStat};
use fogkit::stats::{window_len, BiasStabilityStream, Summary};
use serde_json::Value;

const AFTER_HELP: &str = "\
Bias stability is GJB 2426-style: the standard deviation (n - 1) of the means of
consecutive, non-overlapping W-second windows (a partial last window is not used).
Figures are in input units and, when the unit is known (--unit deg/s|deg/h|rad/s,
or lsb with --scale), in deg/h. The record is read once, in chunks, and never held
whole: memory does not grow with its length.

Examples:
  fogkit stats static.csv --scale 34000
  fogkit stats rec.f64 --format f64le --sample-rate 1000 --unit deg/s --window 1,10,100 --json";

/// Arguments of `fogkit stats`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[command(flatten)]
    pub input: InputArgs,
    /// Bias-stability windows, seconds (comma-separated).
    #[arg(
        long,
        value_name = "S,S,...",
        value_delimiter = ',',
        default_value = "10,100"
    )]
    pub window: Vec<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Run `fogkit stats`.
pub fn run(args: Args) -> CliResult {
    for &w in &args.window {
        if !(w.is_finite() && w > 0.0) {
            return Err(CliError::input(format!(
                "--window: expected positive seconds, found {w}"
            )));
        }
    }
    let unit = args.input.rate_unit()?;
    let k = unit.to_deg_h();
    // one pass, no whole-record buffer: the summary chunk by chunk, and per
    // window only its running sum and the window means' summary
    let mut opened = Opened::open(&args.input, args.quiet)?;
    let mut s = Summary::default();
    let mut count: u64 = 0;
    let (mut v, mut t) = (Vec::new(), Vec::new());
    // the streams, made with the sample rate known at the first chunk
    // (given, or the time column's so far); `None` for a window that is
    // shorter than one sample
    let mut streams: Option<Vec<(usize, BiasStabilityStream)>> = None;
    let mut first = true;
    while opened.read_chunk(&mut v, &mut t)? > 0 {
        s.merge(&Summary::of(&v));
        count += v.len() as u64;
        if first {
            streams = opened.sample_rate().map(|fs| {
                args.window
                    .iter()
                    .map(|&w| {
                        let n = window_len(w, fs);
                        (n, BiasStabilityStream::new(n))
                    })
                    .collect()
            });
            first = false;
        }
        for (_, b) in streams.iter_mut().flatten() {
            b.push(&v);
        }
    }
    let notes = opened.finish();
    if count == 0 {
        return Err(CliError::input(format!("{}: no samples", opened.name())));
    }
    let fs = opened.sample_rate();
    // a time column's rate is final only at the end of the input: where it
    // changed a window's length, the windows are read again (a file), or
    // not given (standard input)
    let mut streams = streams.unwrap_or_default();
    let stale: Vec<usize> = match fs {
        Some(fs) => (0..args.window.len())
            .filter(|&i| {
                streams
                    .get(i)
                    .is_none_or(|(n, _)| *n != window_len(args.window[i], fs))
            })
            .collect(),
        None => Vec::new(),
    };
    let mut reread = false;
    if let (Some(fs), false) = (fs, stale.is_empty()) {
        if args.input.path() != "-" {
            streams = args
                .window
                .iter()
                .map(|&w| {
                    let n = window_len(w, fs);
                    (n, BiasStabilityStream::new(n))
                })
                .collect();
            let mut again = Opened::open(&args.input, true)?;
            while again.read_chunk(&mut v, &mut t)? > 0 {
                for &i in &stale {
                    streams[i].1.push(&v);
                }
            }
        } else {
            reread = true;
        }
    }
    let mut windows = Vec::new();
    for (i, &w) in args.window.iter().enumerate() {
        let (bs, reason) = match fs {
            None => (
                None,
                Some("no sample rate: give --sample-rate HZ or a time column"),
            ),
            Some(_) if reread && stale.contains(&i) => (
                None,
                Some(
                    "the time column's sample rate, known only at the end of standard \
                     input, changed the window's length: give --sample-rate HZ",
                ),
            ),
            Some(_) => {
                let (n, b) = &streams[i];
                if *n == 0 {
                    (None, Some("window shorter than one sample"))
                } else {
                    match b.value() {
                        Some(v) => (Some(v), None),
                        None => (None, Some("fewer than two whole windows in the record")),
                    }
                }
            }
        };
        windows.push(WindowStat {
            window_s: w,
            bias_stability: bs,
            unsupported: reason,
        });
    }
    debug_assert_eq!(s.count(), count);
    let v = stats_json(&opened.name(), unit, fs, &s, &windows, notes);
    let text = if args.json {
        let mut t = serde_json::to_string_pretty(&v).expect("serialises");
        t.push('\n');
        t
    } else {
        table(&v, k.is_some())
    };
    crate::output::print_stdout(&text)?;
    Ok(())
}

fn table(v: &Value, deg_h: bool) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let unit = v["unit"].as_str().unwrap_or("");
    let num = |x: &Value| x.as_f64().map_or("-".to_string(), |f| format!("{f:.6}"));
    let _ = writeln!(
        o,
        "{}: {} samples, {} Hz",
        v["input"].as_str().unwrap_or(""),
        v["samples"],
        num(&v["sample_rate_hz"])
    );
    let _ = writeln!(
        o,
        "  mean      {} {unit}{}",
        num(&v["mean"]),
        if deg_h {
            format!("  ({} deg/h)", num(&v["mean_deg_h"]))
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        o,
        "  variance  {} {unit}^2 (unbiased){}",
        num(&v["variance"]),
        if deg_h {
            format!("  ({} (deg/h)^2)", num(&v["variance_deg_h2"]))
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        o,
        "  std       {} {unit}{}",
        num(&v["std"]),
        if deg_h {
            format!("  ({} deg/h)", num(&v["std_deg_h"]))
        } else {
            String::new()
        }
    );
    let min_max_deg_h = if deg_h {
        format!(
            "  ({}, {} deg/h)",
            num(&v["min_deg_h"]),
            num(&v["max_deg_h"])
        )
    } else {
        String::new()
    };
    let _ = writeln!(
        o,
        "  min, max  {}, {} {unit}{min_max_deg_h}",
        num(&v["min"]),
        num(&v["max"])
    );
    for w in v["bias_stability"].as_array().into_iter().flatten() {
        let label = format!(
            "bias stability ({} s means)",
            num(&w["window_s"])
                .trim_end_matches('0')
                .trim_end_matches('.')
        );
        match w["unsupported"].as_str() {
            Some(r) => {
                let _ = writeln!(o, "  {label}: n/a ({r})");
            }
            None => {
                let _ = writeln!(
                    o,
                    "  {label}: {} {unit}{}",
                    num(&w["bias_stability"]),
                    if deg_h {
                        format!("  ({} deg/h)", num(&w["bias_stability_deg_h"]))
                    } else {
                        String::new()
                    }
                );
            }
        }
    }
    o
}
