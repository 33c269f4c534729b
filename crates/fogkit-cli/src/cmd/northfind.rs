//! `fogkit northfind`: the heading from multi-position or continuous-
//! rotation measurements (the numerics are `fogkit::north`).

use crate::error::{CliError, CliResult};
use crate::input::{InputArgs, Opened};
use fogkit::io::Format;
use fogkit::north::{self, Method, NorthConfig};
use serde_json::Value;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Model (theta measured like a heading, clockwise seen from above):
  w(theta) = w0 + D*w_ie*cos(L)*cos(phi + theta); phi = heading of the position-0 axis.
Methods: two (theta, theta+180: needs latitude and scale factor, reports both
candidates +-phi), four (0/90/180/270: latitude and scale factor cancel), multi
(least squares over >= 3 positions, or per sample for continuous rotation);
auto picks from the positions present. A revisited position (0,90,180,270,0)
adds a linear bias-drift term. Position means are taken from the despiked dwell
(Hampel defaults), samples while turning (empty pos) are ignored; sigma_deg is
propagated from the scatter of 10 sub-means of each dwell.

Without a pos column, --positions lists the angles in the order visited and the
dwells are found from the rate (a turn is a rate far above the Earth rate); the
first --settle seconds after each turn are skipped. The unit must be known
(--scale for lsb input).

Examples:
  fogkit simulate --preset paper --heading 37 --positions 0,90,180,270 --dwell 60 --turn 5 -o r.csv
  fogkit northfind r.csv --lat 30.25 --scale 34000
  fogkit northfind r.csv --lat 30.25 --scale 34000 --json --plot north.png
  fogkit northfind log.csv --lat 30.25 --unit deg/h --sample-rate 100 --positions 0,90,180,270,0";

/// Arguments of `fogkit northfind`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[command(flatten)]
    pub input: InputArgs,
    /// Site latitude, degrees (within ±89).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub lat: f64,
    /// The turntable-angle column (degrees; empty while turning).
    #[arg(long, value_name = "NAME", default_value = "pos")]
    pub pos_column: String,
    /// Method: auto, two, four or multi.
    #[arg(long, value_name = "auto|two|four|multi", default_value = "auto")]
    pub method: Method,
    /// Turntable angles in the order visited, degrees (logs without a pos column):
    /// the dwells are found from the rate.
    #[arg(long, value_name = "A,B,...", allow_hyphen_values = true)]
    pub positions: Option<String>,
    /// Seconds skipped after each detected turn (with --positions).
    #[arg(long, value_name = "S", default_value_t = north::DEFAULT_SETTLE_S, allow_negative_numbers = true)]
    pub settle: f64,
    /// Print JSON instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Figure of the position means against theta with the fitted cosine (.png or .svg).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

impl Args {
    /// Everything checkable before reading: latitude, unit, positions, settle.
    pub fn validate(&self) -> CliResult<(NorthConfig, Option<Vec<f64>>)> {
        fogkit::report::north_lat(self.lat).map_err(CliError::input)?;
        let unit = self.input.rate_unit()?;
        fogkit::report::north_setup(
            &self.input.path(),
            self.lat,
            unit,
            self.method,
            self.settle,
            self.positions.as_deref(),
        )
        .map_err(CliError::input)
    }
}

/// Run `fogkit northfind`.
pub fn run(args: Args) -> CliResult {
    let (cfg, positions) = args.validate()?;
    let mut plot_out = args
        .plot
        .as_deref()
        .map(crate::plot::PlotTarget::new)
        .transpose()?;
    let mut opened = Opened::open(&args.input, args.quiet)?;
    let name = opened.name();
    let has_pos = opened.columns().contains(&args.pos_column)
        && !matches!(opened.format(), Format::Binary(_));
    // the sparse position column is read in the same pass as the rate
    let want_pos = positions.is_none() && has_pos;
    if want_pos {
        opened.add_column(&args.pos_column)?;
    }
    let read = opened.read_all();
    let (mut rate, times) = read?;
    // a negative scale factor (an inverted axis): the fit runs on −rate,
    // and the bias and means are given back in input units
    let flip = args.input.rate_unit()?.to_deg_h().is_some_and(|k| k < 0.0);
    if flip {
        for v in &mut rate {
            *v = -*v;
        }
    }
    let notes = opened.finish();
    if rate.is_empty() {
        return Err(CliError::input(format!("{name}: no samples")));
    }
    let fs = opened.sample_rate();
    let t: Vec<f64> = match (times, fs) {
        (Some(t), _) => t,
        (None, Some(fs)) => (0..rate.len()).map(|i| i as f64 / fs).collect(),
        (None, None) => (0..rate.len()).map(|i| i as f64).collect(),
    };
    let pos = match positions {
        Some(_) => None,
        None => {
            if !has_pos {
                return Err(CliError::input(format!(
                    "{name}: no '{}' column (columns: {}) and no --positions A,B,...: the turntable angles are needed",
                    fogkit::io::escape_input(&args.pos_column),
                    fogkit::io::list_columns(opened.columns())
                )));
            }
            // NaN (an empty cell) while turning
            let pos: Vec<f64> = opened.take_columns().swap_remove(0);
            if pos.len() != rate.len() {
                return Err(CliError::input(format!(
                    "{name}: {} values of '{}' for {} rate samples",
                    pos.len(),
                    args.pos_column,
                    rate.len()
                )));
            }
            Some(pos)
        }
    };
    let (h, detected) = fogkit::report::north_heading(
        &name,
        &rate,
        &t,
        pos.as_deref(),
        positions.as_deref(),
        fs,
        &cfg,
        args.settle,
        flip,
    )
    .map_err(CliError::input)?;
    let unit = opened.unit_label();
    let k = cfg.deg_h_per_unit;
    let v = fogkit::report::north_json(
        &name,
        rate.len(),
        &unit,
        k,
        cfg.lat_deg,
        &h,
        detected.as_deref(),
        &t,
        notes,
    );
    if let Some(p) = plot_out.as_mut() {
        crate::plot::north_plot(p, &h, &unit)?;
    }
    let mut pending = crate::output::Pending::default();
    if let Some(p) = plot_out {
        pending.add(p.finish()?);
    }
    pending.commit()?;
    for w in &h.warnings {
        eprintln!("warning: {name}: {w}");
    }
    let text = if args.json {
        let mut s = serde_json::to_string_pretty(&v).expect("serialises");
        s.push('\n');
        s
    } else {
        summary(&v)
    };
    crate::output::print_stdout(&text)
}

fn summary(v: &Value) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let num = |x: &Value, d: usize| x.as_f64().map_or("-".to_string(), |f| format!("{f:.d$}"));
    let unit = v["unit"].as_str().unwrap_or("");
    let cands = v["candidates_deg"].as_array().cloned().unwrap_or_default();
    let _ = writeln!(
        o,
        "{}: heading {} ± {} deg (method {}{}, {} positions)",
        v["input"].as_str().unwrap_or(""),
        num(&v["heading_deg"], 3),
        num(&v["sigma_deg"], 3),
        v["method"].as_str().unwrap_or(""),
        if v["continuous"].as_bool() == Some(true) {
            ", continuous rotation"
        } else {
            ""
        },
        v["positions"].as_array().map_or(0, Vec::len)
    );
    if cands.len() == 2 {
        let _ = writeln!(
            o,
            "  two-position: either {} or {} deg (cannot tell phi from -phi)",
            num(&cands[0], 3),
            num(&cands[1], 3)
        );
    }
    let _ = writeln!(
        o,
        "  bias {} {unit} ({} deg/h); horizontal Earth rate {} ± {} {unit} (expected {} at {} deg latitude)",
        num(&v["bias"], 4),
        num(&v["bias_deg_h"], 3),
        num(&v["earth_rate_h"], 4),
        num(&v["earth_rate_h_sigma"], 4),
        num(&v["expected_earth_rate_h"], 4),
        num(&v["lat_deg"], 4),
    );
    if !v["drift_per_s"].is_null() {
        let _ = writeln!(
            o,
            "  bias drift {} {unit}/s ({} deg/h per h)",
            num(&v["drift_per_s"], 6),
            num(&v["drift_deg_h_per_h"], 4)
        );
    }
    if let Some(d) = v["dwells_found"].as_array() {
        let list: Vec<String> = d
            .iter()
            .map(|w| format!("{}–{} s", num(&w["start_s"], 1), num(&w["end_s"], 1)))
            .collect();
        let _ = writeln!(o, "  dwells found: {}", list.join(", "));
    }
    let ps = v["positions"].as_array().cloned().unwrap_or_default();
    if !ps.is_empty() {
        let _ = writeln!(
            o,
            "  {:>10} {:>8} {:>14} {:>12} {:>12}",
            "angle", "samples", "mean", "std", "sigma_mean"
        );
        for p in &ps {
            let _ = writeln!(
                o,
                "  {:>10} {:>8} {:>14} {:>12} {:>12}",
                num(&p["angle"], 2),
                p["samples"],
                num(&p["mean"], 4),
                num(&p["std"], 4),
                num(&p["sigma_mean"], 4)
            );
        }
    }
    for w in v["warnings"].as_array().into_iter().flatten() {
        let _ = writeln!(o, "  warning: {}", w.as_str().unwrap_or(""));
    }
    o
}
