//! `fogkit report`: a one-page HTML test report of a static recording, as
//! a gyro acceptance test lists it: the record, the paper's Table 1 before
//! and after compensation, the outliers, bias and bias stability, the Allan
//! curve with its IEEE-952 noise terms, the figures, and the command.
//!
//! Nothing here computes anything new: the record is read as every command
//! reads it ([`Opened`]), compensated by the library's [`Pipeline`] with
//! `compensate`'s defaults (so Table 1 is `compensate --report`'s), and
//! characterised as `allan --json` does it (oadev on the octave grid,
//! bounds at 68.3 %, the noise terms from [`fit_record`], the record
//! checks). The page is self-contained: the figures are inline SVG, the
//! style is inline CSS, there is no script and no reference to anything
//! outside the file, so it opens offline and prints on A4.

use crate::cmd::compensate::DetrendKind;
use crate::cmd::fit::FitOut;
use crate::error::{CliError, CliResult};
use crate::input::{InputArgs, Opened, CHUNK};
use crate::output::{Output, Pending};
use crate::plot::{fmt_sig, AllanFigure, CompensateContext, CompensatePlots};
use fogkit::allan::checks::RecordChecks;
use fogkit::allan::curve::{allan_curve, fit_record, BoundedPoint};
use fogkit::allan::dev::try_rate_to_phase;
use fogkit::allan::fit::TermKind;
use fogkit::allan::{DataKind, DevKind, TauGrid};
use fogkit::despike::HampelConfig;
use fogkit::detrend::Segment;
use fogkit::io::write::fmt_f64;
use fogkit::pipeline::{CompensateTally, Pipeline, PipelineConfig};
use fogkit::report::{non_finite_error, summary_deg_h as stats_in, summary_json as stats_json};
use fogkit::savgol::SavGol;
use fogkit::stats::Summary;
use fogkit::units::RateUnit;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
The page: the record (file, size, samples, duration, sample rate and where it came from,
gaps, missing samples, unit and scale factor); Table 1 before and after compensation
(mean, std, variance, min, max, in input units and in deg/h when the unit is known) with
the variance reduction; the outliers (count, by sign, the first few); bias and GJB bias
stability (std of 10 s and 100 s means) in deg/h, and with --lat the Earth-rate components
for reference; the overlapping Allan deviation (octave grid, bounds at 68.3 %) with the
IEEE-952 noise terms and their 95 % bounds, the fit's goodness and the record's warnings;
the figures of `compensate --plot` and `allan --plot` as inline SVG; the command, the
fogkit version and the date (UTC).

The pipeline is compensate's default (Hampel 15/4.5, segmented detrending of 1500
samples, sg5); --detrend and --segment change the detrender as in compensate. The noise
terms are those of `allan --json` on the same input (the raw record). Without a known
unit (--scale for lsb input) the page is in input units and says so.

The file is self-contained: no script, no external style, font or image; it opens offline
and prints on A4.

Examples:
  fogkit report rec.csv --scale 34000 --lat 39.9 -o report.html
  fogkit report rec.f64 --format f64le --sample-rate 1000 --unit deg/s -o report.html
  fogkit report rec.csv --scale 34000 --detrend classic -o report.html";

/// The Earth's rotation rate ω_ie, °/h (WGS-84: 7.292115·10⁻⁵ rad/s).
pub const EARTH_RATE_DEG_H: f64 = 15.041067;

/// Confidence level of the Allan bounds (Stable32's convention).
const LEVEL: f64 = 0.683;

/// Outliers listed in the table (the count covers them all).
const OUTLIERS_LISTED: usize = 10;

/// Arguments of `fogkit report`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[command(flatten)]
    pub input: InputArgs,
    /// The HTML report (`-`: standard output).
    #[arg(short, long, value_name = "REPORT.html")]
    pub output: PathBuf,
    /// Detrending method of the compensation (as in compensate).
    #[arg(long, value_enum, default_value = "segmented")]
    pub detrend: DetrendKind,
    /// Segment length for segmented and lsq detrending, samples (at least 4).
    #[arg(long, value_name = "N", default_value_t = 1500)]
    pub segment: usize,
    /// Latitude of the test site, degrees (-90 to 90): the page lists the
    /// Earth-rate components w_ie sin L and w_ie cos L for reference.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub lat: Option<f64>,
    /// No progress bar and no summary line on standard error.
    #[arg(short, long)]
    pub quiet: bool,
}

impl Args {
    /// The validated pipeline: compensate's defaults with this detrender.
    pub fn pipeline(&self) -> CliResult<PipelineConfig> {
        default_pipeline(self.detrend, self.segment)
    }

    /// The latitude, checked.
    pub fn latitude(&self) -> CliResult<Option<f64>> {
        match self.lat {
            Some(l) if !(l.is_finite() && l.abs() <= 90.0) => Err(CliError::input(format!(
                "--lat: expected a latitude in degrees from -90 to 90, found {l}"
            ))),
            l => Ok(l),
        }
    }
}

/// Compensate's default pipeline with `detrend` and `segment`, validated
/// (the report's and the batch's).
pub(crate) fn default_pipeline(detrend: DetrendKind, segment: usize) -> CliResult<PipelineConfig> {
    let cfg = PipelineConfig {
        despike: Some((
            HampelConfig::default(),
            fogkit::pipeline::DEFAULT_DESPIKE_PASSES,
        )),
        detrend: detrend.method(segment),
        smooth: Some(("sg5".parse::<SavGol>().map_err(CliError::input)?, 1)),
    };
    Pipeline::new(&cfg).map_err(|e| CliError::input(format!("--segment: {e}")))?;
    Ok(cfg)
}

/// The fewest samples the report runs on: the Hampel window (the
/// pipeline's longest look-ahead on a short record) and more than the two
/// rate samples of the shortest Allan curve.
fn min_samples() -> usize {
    HampelConfig::default().window.max(3)
}

/// Run `fogkit report`.
pub fn run(args: Args) -> CliResult {
    let lat = args.latitude()?;
    let cfg = args.pipeline()?;
    let command = command_line();
    let mut opened = Opened::open(&args.input, args.quiet)?;
    if args.input.sample_rate.is_none() && !opened.has_time() {
        return Err(CliError::input(format!(
            "{}: no sample rate: give --sample-rate HZ or a time column (--time-column NAME)",
            opened.name()
        )));
    }
    let mut out = Output::create(&args.output)?;
    let (values, times) = opened.read_all()?;
    let read = opened.finish();
    let name = opened.name();
    let n = values.len();
    if n == 0 {
        return Err(CliError::input(format!("{name}: no samples")));
    }
    if n < min_samples() {
        return Err(CliError::input(format!(
            "{name}: {n} samples: too short for a test report: the pipeline's Hampel window \
             and the Allan curve need at least {} samples",
            min_samples()
        )));
    }
    let fs = opened
        .sample_rate()
        .ok_or_else(|| CliError::input(format!("{name}: cannot tell the sample rate")))?;
    let unit = opened.unit();
    let comp = compensate(&cfg, &values, times.as_deref(), fs, &name)?;
    let allan = characterise(&values, &comp.compensated, fs, unit, &name)?;

    // the figures, as compensate --plot and allan --plot draw them
    let unit_label = opened.unit_label();
    let ctx = CompensateContext {
        file: &name,
        unit: &unit_label,
        to_deg_h: unit.to_deg_h(),
        sample_rate_hz: Some(fs),
        x_is_time: true,
        segments: &comp.segments,
        detrend: cfg.detrend,
        stages: &comp.labels,
    };
    let mut figures = Vec::new();
    for f in crate::plot::compensate::compensate_figures(&comp.plots, &ctx) {
        figures.push((
            f.name.to_string(),
            f.figure.title.clone(),
            f.figure.svg_string()?,
        ));
    }
    let allan_fig = if allan.rows.iter().any(crate::plot::plottable) {
        let fig = AllanFigure {
            kind: DevKind::Oadev,
            rows: &allan.rows,
            fit: Some(&allan.fit),
            unit: &unit_label,
            to_deg_h: unit.to_deg_h(),
            level: LEVEL,
            file: &name,
            samples: n,
            sample_rate_hz: fs,
        };
        Ok(crate::plot::allan_svg(&fig)?)
    } else if allan.rows.iter().all(|r| r.point.dev == 0.0) {
        Err("the deviation is zero at every tau (constant input): nothing to draw on log axes")
    } else {
        Err("no tau has a positive finite deviation: nothing to draw on log axes")
    };

    let size = if args.input.path() == "-" {
        None
    } else {
        std::fs::metadata(&args.input.input).ok().map(|m| m.len())
    };
    let page = Page {
        name: &name,
        size,
        samples: n,
        fs,
        rate_given: args.input.sample_rate.is_some(),
        has_time: times.is_some(),
        times: times.as_deref(),
        read: &read,
        unit,
        unit_label: &unit_label,
        comp: &comp,
        allan: &allan,
        detrend: args.detrend,
        lat,
        figures: &figures,
        allan_fig: &allan_fig,
        command: &command,
        date: utc_now(),
    };
    out.write_all(page.html().as_bytes())?;
    let mut pending = Pending::default();
    pending.finish(out)?;
    pending.commit()?;
    if !args.quiet {
        eprintln!(
            "fogkit report: {name}: {n} samples, {} outliers, variance {}x lower, {} noise terms; wrote {}",
            comp.outliers,
            fmt_sig(comp.raw.variance() / comp.comp.variance(), 3),
            allan.supported(),
            if args.output.as_os_str() == "-" {
                "standard output".to_string()
            } else {
                args.output.display().to_string()
            }
        );
    }
    Ok(())
}

/// What the pipeline did to the record.
struct Compensated {
    raw: Summary,
    comp: Summary,
    outliers: u64,
    /// outliers above the replacing median
    outliers_up: u64,
    /// the first outliers: index, time (s), raw, replacement
    listed: Vec<(u64, f64, f64, f64)>,
    segments: Vec<Segment>,
    labels: Vec<String>,
    plots: CompensatePlots,
    compensated: Vec<f64>,
}

impl Compensated {
    /// The report JSON keys of `compensate --report` that the page shows.
    fn json(&self, to_deg_h: Option<f64>) -> Value {
        json!({
            "raw": stats_json(&self.raw),
            "compensated": stats_json(&self.comp),
            "raw_deg_h": to_deg_h.map(|k| stats_in(&self.raw, k)),
            "compensated_deg_h": to_deg_h.map(|k| stats_in(&self.comp, k)),
            "variance_reduction": crate::cmd::finite(self.raw.variance() / self.comp.variance()),
            "outliers": self.outliers,
            "outliers_positive": self.outliers_up,
            "outliers_negative": self.outliers - self.outliers_up,
        })
    }
}

/// Run the pipeline over the record, as `compensate` streams it.
fn compensate(
    cfg: &PipelineConfig,
    values: &[f64],
    times: Option<&[f64]>,
    fs: f64,
    name: &str,
) -> CliResult<Compensated> {
    let mut pipeline = Pipeline::new(cfg).map_err(CliError::input)?;
    let mut c = Compensated {
        raw: Summary::default(),
        comp: Summary::default(),
        outliers: 0,
        outliers_up: 0,
        listed: Vec::new(),
        segments: Vec::new(),
        labels: pipeline.labels(),
        plots: CompensatePlots::new(true, Some(fs), None),
        compensated: Vec::new(),
    };
    c.compensated.try_reserve_exact(values.len()).map_err(|_| {
        CliError::input(format!(
            "{name}: not enough memory for the compensated record of {} samples",
            values.len()
        ))
    })?;
    let mut tally = CompensateTally::default();
    pipeline.run_pieces(values, CHUNK, |cols| {
        if let Some(e) = non_finite_error(name, cols) {
            return Err(CliError::input(e));
        }
        tally.add_columns(cols);
        for r in cols.rows() {
            let t = match times {
                Some(t) => t[r.index as usize],
                None => r.index as f64 / fs,
            };
            if r.outlier && c.listed.len() < OUTLIERS_LISTED {
                c.listed.push((r.index, t, r.raw, r.despiked));
            }
            c.plots.push(t, &r);
        }
        c.compensated.extend_from_slice(&cols.compensated);
        Ok(())
    })?;
    // the figures of `compensate --report` (the same tally)
    c.raw = tally.raw();
    c.comp = tally.compensated();
    c.outliers = tally.outliers;
    c.outliers_up = tally.outliers_up;
    c.segments = pipeline.segments().to_vec();
    Ok(c)
}

/// The Allan curve, the noise terms and the bias figures.
struct Characterised {
    rows: Vec<BoundedPoint>,
    fit: FitOut,
    /// bias figures of the raw record (FIT.json's keys)
    bias: Value,
    /// the same of the compensated record
    bias_comp: Value,
}

impl Characterised {
    /// How many noise terms the curve supports.
    fn supported(&self) -> usize {
        self.fit.terms.as_ref().map_or(0, |t| {
            TermKind::ALL
                .iter()
                .filter(|k| t.term(**k).value().is_some())
                .count()
        })
    }
}

/// As `allan --json --plot` on the raw record: oadev on the octave grid
/// with bounds at 68.3 %, the noise terms on the fit's own grid, the
/// record checks and the fit's warnings, the bias figures.
fn characterise(
    rate: &[f64],
    compensated: &[f64],
    fs: f64,
    unit: RateUnit,
    name: &str,
) -> CliResult<Characterised> {
    let tau0 = 1.0 / fs;
    let to_deg_h = unit.to_deg_h();
    let n = rate.len();
    let ms = TauGrid::Octave
        .factors(DevKind::Oadev, n, DataKind::Rate, tau0)
        .map_err(|e| CliError::input(format!("{name}: too short for an Allan curve: {e}")))?;
    let phase = try_rate_to_phase(rate, tau0).map_err(|_| {
        CliError::input(format!(
            "{name}: not enough memory for the integrated angle of {n} samples"
        ))
    })?;
    if let Some(i) = phase.iter().position(|v| !v.is_finite()) {
        return Err(CliError::input(format!(
            "{name}: the integrated angle overflows f64 at sample {}: the sum of rate × sample \
             period ({} s) exceeds about 1.8e308; expected a larger sample rate or smaller values",
            i.saturating_sub(1),
            fmt_f64(tau0)
        )));
    }
    let rows = allan_curve(DevKind::Oadev, &phase, tau0, &ms, LEVEL)
        .map_err(|e| CliError::input(format!("{name}: {e}")))?;
    let fitted = fit_record(&phase, tau0)
        .map(|f| f.terms)
        .map_err(|e| e.to_string());
    drop(phase);
    let mut fit = crate::cmd::fit::fit(fitted, to_deg_h);
    let mut warnings = RecordChecks::of(rate).warnings();
    if let Some(t) = &fit.terms {
        warnings.extend(t.warnings.iter().cloned());
    }
    fit.warnings = warnings;
    Ok(Characterised {
        rows,
        fit,
        bias: fogkit::report::bias_figures(rate, fs, to_deg_h),
        bias_comp: fogkit::report::bias_figures(compensated, fs, to_deg_h),
    })
}

/// `argv`, shell-quoted, as one line.
fn command_line() -> String {
    std::env::args_os()
        .map(|a| shell_quote(&a.to_string_lossy()))
        .collect::<Vec<_>>()
        .join(" ")
}

/// `s` as a POSIX shell word: as is when it has nothing special, else in
/// single quotes (`'` written `'\''`).
fn shell_quote(s: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_./=:,+@%^".contains(c);
    if !s.is_empty() && s.chars().all(plain) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// Now, `YYYY-MM-DD HH:MM:SS UTC`.
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc_text(secs)
}

/// `secs` after the Unix epoch as `YYYY-MM-DD HH:MM:SS UTC`.
fn utc_text(secs: u64) -> String {
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    let s = secs % 86_400;
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        s / 3600,
        s / 60 % 60,
        s % 60
    )
}

/// The proleptic Gregorian date of day `z` after 1970-01-01 (H. Hinnant,
/// "chrono-compatible low-level date algorithms", `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// `s` escaped for HTML text and attribute values.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A number for the page: 6 significant digits, `—` when absent.
fn num(v: Option<f64>) -> String {
    match v {
        Some(v) if v.is_finite() => fmt_sig(v, 6),
        _ => "—".to_string(),
    }
}

/// A table cell with a number, its exact value in `data-value` and where
/// it comes from in `data-key` (the JSON key path of compensate --report
/// or allan --json), so the page can be checked against those outputs.
fn cell(key: &str, v: &Value) -> String {
    match v.as_f64() {
        Some(x) if x.is_finite() => format!(
            "<td class=\"n\" data-key=\"{}\" data-value=\"{}\">{}</td>",
            esc(key),
            fmt_f64(x),
            esc(&fmt_sig(x, 6))
        ),
        _ => format!(
            "<td class=\"n\" data-key=\"{}\" data-value=\"null\">—</td>",
            esc(key)
        ),
    }
}

/// An SVG document for inlining: no XML declaration, no namespace
/// attribute (the HTML parser puts `<svg>` in the SVG namespace, and the
/// page then holds no URL at all), labelled for screen readers.
fn inline_svg(svg: &str, label: &str) -> String {
    let mut s = svg.trim_start();
    if s.starts_with("<?xml") {
        s = s.split_once("?>").map_or(s, |(_, rest)| rest.trim_start());
    }
    s.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1)
        .replacen(
            "<svg ",
            &format!("<svg role=\"img\" aria-label=\"{}\" ", esc(label)),
            1,
        )
}

/// A byte count for people: `1.23 MB (1234567 bytes)`.
fn bytes_text(b: u64) -> String {
    for (unit, size) in [("GB", 1e9), ("MB", 1e6), ("kB", 1e3)] {
        if b as f64 >= size {
            return format!("{} {unit} ({b} bytes)", fmt_sig(b as f64 / size, 3));
        }
    }
    format!("{b} bytes")
}

/// The symbol, gyro unit and input-unit form of a noise term.
fn term_symbol(k: TermKind) -> (&'static str, &'static str, &'static str) {
    match k {
        TermKind::Quantization => ("Q", "°", "·s"),
        TermKind::Arw => ("N", "°/√h", "·√s"),
        TermKind::BiasInstability => ("B", "°/h", ""),
        TermKind::Rrw => ("K", "°/h/√h", "/√s"),
        TermKind::RateRamp => ("R", "°/h²", "/s"),
    }
}

const CSS: &str = "\
@page { size: A4; margin: 14mm 12mm; }
* { box-sizing: border-box; }
body { font-family: system-ui, -apple-system, 'Segoe UI', Roboto, 'Helvetica Neue', Arial, sans-serif;
  color: #1a1a1a; background: #fff; line-height: 1.45; max-width: 62rem; margin: 1.5rem auto;
  padding: 0 1.25rem; font-size: 15px; }
h1 { font-size: 1.6rem; margin: 0 0 .2rem; }
h2 { font-size: 1.2rem; margin: 1.8rem 0 .5rem; padding-bottom: .2rem; border-bottom: 2px solid #0072b2; }
h3 { font-size: 1rem; margin: 1.2rem 0 .4rem; }
p { margin: .4rem 0; }
.sub { color: #555; margin: 0 0 1rem; }
table { border-collapse: collapse; margin: .4rem 0 .8rem; font-variant-numeric: tabular-nums; }
th, td { padding: .22rem .7rem .22rem 0; border-bottom: 1px solid #ddd; text-align: left; vertical-align: top; }
thead th { border-bottom: 1.5px solid #888; font-weight: 600; }
td.n, th.n { text-align: right; white-space: nowrap; }
table.kv th { font-weight: 600; width: 13rem; white-space: nowrap; }
td.nw { white-space: nowrap; }
.key { background: #eef6fb; border-left: 4px solid #0072b2; padding: .45rem .8rem; margin: .6rem 0 1rem; }
td.why { color: #555; font-size: .9em; }
.warn { background: #fff6e6; border-left: 4px solid #e69f00; padding: .35rem .7rem; margin: .4rem 0; }
.note { color: #555; font-size: .92em; }
.alert { color: #8a4b00; font-weight: 600; }
ul.warnings { padding-left: 0; list-style: none; }
figure { margin: 1rem 0 1.4rem; break-inside: avoid; page-break-inside: avoid; }
figure svg { display: block; width: 100%; max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { color: #555; font-size: .9em; margin-top: .3rem; }
code, pre { font-family: ui-monospace, 'SFMono-Regular', Menlo, Consolas, 'Liberation Mono', monospace; font-size: .9em; }
pre.cmd { white-space: pre-wrap; word-break: break-all; background: #f5f5f5; padding: .5rem .7rem; margin: .3rem 0; }
footer { margin-top: 2rem; padding-top: .6rem; border-top: 1px solid #ccc; color: #444; font-size: .92em; }
details summary { cursor: pointer; color: #0072b2; }
@media print {
  body { max-width: none; margin: 0; padding: 0; font-size: 10.5pt; }
  h2 { break-after: avoid; page-break-after: avoid; }
  table, .warn { break-inside: avoid; page-break-inside: avoid; }
  figure svg { border: none; }
  details > summary { display: none; }
}
";

/// Everything the page shows.
struct Page<'a> {
    name: &'a str,
    size: Option<u64>,
    samples: usize,
    fs: f64,
    rate_given: bool,
    has_time: bool,
    times: Option<&'a [f64]>,
    read: &'a Value,
    unit: RateUnit,
    unit_label: &'a str,
    comp: &'a Compensated,
    allan: &'a Characterised,
    detrend: DetrendKind,
    lat: Option<f64>,
    /// (name, title, SVG) of fig1 … fig4
    figures: &'a [(String, String, String)],
    allan_fig: &'a Result<String, &'static str>,
    command: &'a str,
    date: String,
}

impl Page<'_> {
    fn html(&self) -> String {
        let mut h = String::with_capacity(2 << 20);
        let title = format!("FOG test report: {}", self.name);
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <meta name=\"generator\" content=\"fogkit {}\">\n<title>{}</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n",
            env!("CARGO_PKG_VERSION"),
            esc(&title)
        );
        let _ = write!(
            h,
            "<header>\n<h1>FOG test report</h1>\n<p class=\"sub\"><b>{}</b> · {} s at {} Hz · {} samples · {} · {} · fogkit {}</p>\n</header>\n",
            esc(self.name),
            num(Some(self.samples as f64 / self.fs)),
            num(Some(self.fs)),
            self.samples,
            esc(&self.unit_text()),
            esc(&self.date),
            env!("CARGO_PKG_VERSION")
        );
        self.key_results(&mut h);
        self.record(&mut h);
        self.table1(&mut h);
        self.outliers(&mut h);
        self.bias(&mut h);
        self.allan(&mut h);
        self.figures(&mut h);
        let _ = write!(
            h,
            "<footer id=\"footer\">\n<p>Made by <b>fogkit {}</b> on {} with:</p>\n<pre class=\"cmd\"><code>{}</code></pre>\n</footer>\n</body>\n</html>\n",
            env!("CARGO_PKG_VERSION"),
            esc(&self.date),
            esc(self.command)
        );
        h
    }

    /// The figures an acceptance test looks at first, in one box.
    fn key_results(&self, h: &mut String) {
        let c = self.comp;
        let a = self.allan;
        let mut items: Vec<String> = Vec::new();
        let deg = |v: &Value, unit: &str| v.as_f64().map(|x| format!("{} {unit}", fmt_sig(x, 4)));
        if self.to_deg_h().is_some() {
            if let Some(b) = deg(&a.bias["bias_deg_h"], "°/h") {
                items.push(format!("bias {b}"));
            }
            if let Some(b) = deg(&a.bias["bias_stability_deg_h"], "°/h") {
                items.push(format!("bias stability (10 s) {b}"));
            }
            if let Some(n) = deg(&a.fit.json["arw_deg_sqrt_h"], "°/√h") {
                items.push(format!("ARW {n}"));
            }
            if let Some(b) = deg(&a.fit.json["bias_instability_deg_h"], "°/h") {
                items.push(format!("bias instability {b}"));
            }
        } else {
            items.push(format!(
                "bias {} {}",
                num(a.bias["bias_input_units"].as_f64()),
                self.unit_label
            ));
        }
        items.push(format!(
            "variance {}× lower after compensation",
            fmt_sig(c.raw.variance() / c.comp.variance(), 3)
        ));
        items.push(format!(
            "{} outlier{}",
            c.outliers,
            if c.outliers == 1 { "" } else { "s" }
        ));
        if !a.fit.warnings.is_empty() {
            items.push(format!(
                "{} warning{} (section 5)",
                a.fit.warnings.len(),
                if a.fit.warnings.len() == 1 { "" } else { "s" }
            ));
        }
        let _ = writeln!(
            h,
            "<p class=\"key\" id=\"key-results\">{}</p>",
            esc(&items.join(" · "))
        );
    }

    fn to_deg_h(&self) -> Option<f64> {
        self.unit.to_deg_h()
    }

    /// The unit in a few words.
    fn unit_text(&self) -> String {
        match self.unit {
            RateUnit::Lsb {
                scale_lsb_per_deg_s: Some(d),
            } => format!("LSB, D = {} LSB/(°/s)", fmt_sig(d, 8)),
            RateUnit::Lsb { .. } => "LSB, unit unknown: give --scale".into(),
            u => u.to_string(),
        }
    }

    fn record(&self, h: &mut String) {
        let r = self.read;
        let mut rows: Vec<(String, String)> = Vec::new();
        rows.push(("File".into(), format!("<code>{}</code>", esc(self.name))));
        rows.push((
            "Size".into(),
            match self.size {
                Some(b) => bytes_text(b),
                None => "standard input".into(),
            },
        ));
        rows.push(("Samples".into(), self.samples.to_string()));
        let mut duration = format!(
            "{} s ({} samples at {} Hz)",
            num(Some(self.samples as f64 / self.fs)),
            self.samples,
            num(Some(self.fs))
        );
        // samples the timestamps say are missing (in gaps)
        let mut in_gaps = 0;
        if let Some(t) = self.times {
            if let (Some(a), Some(b)) = (t.first(), t.last()) {
                let _ = write!(
                    duration,
                    "; timestamps {} s to {} s",
                    num(Some(*a)),
                    num(Some(*b))
                );
                let expected = ((b - a) * self.fs).round() + 1.0;
                if expected.is_finite() && expected > self.samples as f64 {
                    in_gaps = (expected - self.samples as f64) as u64;
                }
            }
        }
        rows.push(("Duration".into(), esc(&duration)));
        let from = match (self.rate_given, self.has_time) {
            (true, true) => "--sample-rate, agreeing with the time column",
            (true, false) => "--sample-rate",
            (false, _) => "the time column (its median interval)",
        };
        rows.push((
            "Sample rate".into(),
            format!(
                "{} Hz <span class=\"note\">(from {})</span>",
                num(Some(self.fs)),
                esc(from)
            ),
        ));
        let gaps = r["gaps"].as_u64().unwrap_or(0);
        rows.push((
            "Gaps".into(),
            if gaps == 0 {
                if self.has_time {
                    "none".into()
                } else {
                    "none detectable (no time column)".into()
                }
            } else {
                let mut g = match r["first_gap_line"].as_u64() {
                    Some(l) => format!("{gaps} (the first at line {l})"),
                    None => gaps.to_string(),
                };
                if in_gaps > 0 {
                    let _ = write!(g, "; about {in_gaps} samples missing in them");
                }
                g
            },
        ));
        let (skipped, interp) = (
            r["skipped"].as_u64().unwrap_or(0),
            r["interpolated"].as_u64().unwrap_or(0),
        );
        rows.push((
            "Missing samples".into(),
            match (skipped, interp) {
                (0, 0) => "none".into(),
                (s, 0) => format!("{s} skipped"),
                (0, i) => format!("{i} interpolated"),
                (s, i) => format!("{s} skipped, {i} interpolated"),
            },
        ));
        rows.push(("Unit".into(), esc(&self.unit.to_string())));
        rows.push((
            "Scale factor".into(),
            match self.unit {
                RateUnit::Lsb {
                    scale_lsb_per_deg_s: Some(d),
                } => format!("D = {} LSB/(°/s)", esc(&fmt_sig(d, 8))),
                RateUnit::Lsb { .. } => "<span class=\"alert\">unit unknown: give --scale \
                     LSB_PER_DEG_S (the page is in input units; no °/h, no noise terms in gyro units)</span>"
                    .into(),
                _ => "— (physical unit)".into(),
            },
        ));
        h.push_str("<section id=\"record\">\n<h2>1 Record</h2>\n<table class=\"kv\">\n");
        for (k, v) in rows {
            let _ = writeln!(h, "<tr><th>{k}</th><td>{v}</td></tr>");
        }
        h.push_str("</table>\n");
        let mut notes: Vec<String> = Vec::new();
        for key in ["notes", "warnings"] {
            if let Some(a) = r[key].as_array() {
                notes.extend(a.iter().filter_map(|v| v.as_str().map(str::to_string)));
            }
        }
        for n in notes {
            let _ = writeln!(h, "<p class=\"warn\">{}</p>", esc(&n));
        }
        h.push_str("</section>\n");
    }

    fn table1(&self, h: &mut String) {
        let c = self.comp;
        let j = c.json(self.to_deg_h());
        let u = esc(self.unit_label);
        let known = self.to_deg_h().is_some();
        h.push_str("<section id=\"table1\">\n<h2>2 Compensation (Table 1)</h2>\n<p>Stages, in this order:</p>\n<ol>\n");
        for l in &c.labels {
            let _ = writeln!(
                h,
                "<li><code>{}</code>: {}</li>",
                esc(l),
                esc(&super::compensate::explain_stage(l))
            );
        }
        h.push_str("</ol>\n");
        if self.detrend != DetrendKind::Segmented {
            h.push_str("<p class=\"note\">Detrending changed from the default (segmented) by --detrend.</p>\n");
        }
        let _ = write!(
            h,
            "<table id=\"table1-stats\">\n<thead><tr><th></th><th class=\"n\">before ({u})</th><th class=\"n\">after ({u})</th>"
        );
        if known {
            h.push_str("<th class=\"n\">before (°/h)</th><th class=\"n\">after (°/h)</th>");
        }
        h.push_str("</tr></thead>\n<tbody>\n");
        for (key, label) in [
            ("mean", "mean".to_string()),
            ("std", "standard deviation".to_string()),
            (
                "variance",
                format!("variance ({u}²{})", if known { ", (°/h)²" } else { "" }),
            ),
            ("min", "min".to_string()),
            ("max", "max".to_string()),
        ] {
            let _ = write!(h, "<tr><th>{label}</th>");
            let mut groups = vec!["raw", "compensated"];
            if known {
                groups.extend(["raw_deg_h", "compensated_deg_h"]);
            }
            for g in groups {
                h.push_str(&cell(&format!("{g}.{key}"), &j[g][key]));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</tbody>\n</table>\n");
        let vr = &j["variance_reduction"];
        let _ = writeln!(
            h,
            "<p>Variance reduction (before/after): <b data-key=\"variance_reduction\" data-value=\"{}\">{}×</b>.</p>",
            vr.as_f64().map_or("null".to_string(), fmt_f64),
            vr.as_f64().map_or("—".to_string(), |v| fmt_sig(v, 4))
        );
        if !known {
            h.push_str("<p class=\"warn\">unit unknown: give --scale LSB_PER_DEG_S for the figures in °/h.</p>\n");
        }
        // the detrender's segments
        if !c.segments.is_empty() {
            let slopes: Vec<f64> = c.segments.iter().map(|s| s.slope * self.fs).collect();
            let (lo, hi) = slopes
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
                    (a.min(s), b.max(s))
                });
            let _ = write!(
                h,
                "<details>\n<summary>{} segment{}, slopes from {} to {} {u}/s</summary>\n<table>\n<thead><tr><th class=\"n\">segment</th><th class=\"n\">start</th><th class=\"n\">samples</th><th class=\"n\">slope K ({u}/sample)</th><th class=\"n\">slope ({u}/s)</th>{}</tr></thead>\n<tbody>\n",
                c.segments.len(),
                if c.segments.len() == 1 { "" } else { "s" },
                num(Some(lo)),
                num(Some(hi)),
                if known { "<th class=\"n\">°/h per h</th>" } else { "" }
            );
            for (i, s) in c.segments.iter().enumerate() {
                let _ = write!(
                    h,
                    "<tr><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>",
                    i + 1,
                    s.start,
                    s.len,
                    num(Some(s.slope)),
                    num(Some(s.slope * self.fs))
                );
                if let Some(k) = self.to_deg_h() {
                    let _ = write!(
                        h,
                        "<td class=\"n\">{}</td>",
                        num(Some(s.slope * self.fs * k * 3600.0))
                    );
                }
                h.push_str("</tr>\n");
            }
            h.push_str("</tbody>\n</table>\n</details>\n");
        }
        h.push_str("</section>\n");
    }

    fn outliers(&self, h: &mut String) {
        let c = self.comp;
        let u = esc(self.unit_label);
        let down = c.outliers - c.outliers_up;
        let _ = write!(
            h,
            "<section id=\"outliers\">\n<h2>3 Outliers</h2>\n<p><b data-key=\"outliers\" data-value=\"{}\">{}</b> outlier{} replaced ({} % of the samples): \
             <span data-key=\"outliers_positive\" data-value=\"{}\">{}</span> above the window median, \
             <span data-key=\"outliers_negative\" data-value=\"{}\">{}</span> below.</p>\n",
            c.outliers,
            c.outliers,
            if c.outliers == 1 { "" } else { "s" },
            fmt_sig(100.0 * c.outliers as f64 / self.samples as f64, 3),
            c.outliers_up,
            c.outliers_up,
            down,
            down
        );
        if !c.listed.is_empty() {
            let _ = write!(
                h,
                "<table id=\"outlier-list\">\n<thead><tr><th class=\"n\">index</th><th class=\"n\">time (s)</th><th class=\"n\">raw ({u})</th><th class=\"n\">replacement ({u})</th><th class=\"n\">raw − replacement</th></tr></thead>\n<tbody>\n"
            );
            for &(i, t, raw, rep) in &c.listed {
                let _ = writeln!(
                    h,
                    "<tr><td class=\"n\">{i}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>",
                    num(Some(t)),
                    num(Some(raw)),
                    num(Some(rep)),
                    num(Some(raw - rep))
                );
            }
            h.push_str("</tbody>\n</table>\n");
            if c.outliers as usize > c.listed.len() {
                let _ = writeln!(
                    h,
                    "<p class=\"note\">The first {} of {}; <code>fogkit compensate</code> lists them all (column <code>outlier</code>).</p>",
                    c.listed.len(),
                    c.outliers
                );
            }
        }
        h.push_str("</section>\n");
    }

    fn bias(&self, h: &mut String) {
        let a = self.allan;
        let u = esc(self.unit_label);
        let known = self.to_deg_h().is_some();
        h.push_str("<section id=\"bias\">\n<h2>4 Bias and bias stability</h2>\n");
        let _ = write!(
            h,
            "<table id=\"bias-table\">\n<thead><tr><th></th>{}<th class=\"n\">raw ({u})</th><th class=\"n\">compensated ({u})</th></tr></thead>\n<tbody>\n",
            if known {
                "<th class=\"n\">raw (°/h)</th><th class=\"n\">compensated (°/h)</th>"
            } else {
                ""
            }
        );
        for (label, deg, input) in [
            ("bias (mean)", "bias_deg_h", "bias_input_units"),
            (
                "bias stability, 10 s",
                "bias_stability_deg_h",
                "bias_stability_10s_input_units",
            ),
            (
                "bias stability, 100 s",
                "bias_stability_100s_deg_h",
                "bias_stability_100s_input_units",
            ),
        ] {
            let _ = write!(h, "<tr><th>{label}</th>");
            if known {
                h.push_str(&cell(&format!("bias.{deg}"), &a.bias[deg]));
                h.push_str(&cell(&format!("bias_compensated.{deg}"), &a.bias_comp[deg]));
            }
            h.push_str(&cell(&format!("bias.{input}"), &a.bias[input]));
            h.push_str(&cell(
                &format!("bias_compensated.{input}"),
                &a.bias_comp[input],
            ));
            h.push_str("</tr>\n");
        }
        h.push_str("</tbody>\n</table>\n<p class=\"note\">Bias stability: GJB 2426-style, the standard deviation (n − 1) of the means of consecutive non-overlapping 10 s (100 s) windows; a partial last window is not used; — when fewer than two windows fit. The raw column is <code>allan --json</code>'s.</p>\n");
        if !known {
            h.push_str(
                "<p class=\"warn\">unit unknown: give --scale LSB_PER_DEG_S for bias in °/h.</p>\n",
            );
        }
        if let Some(l) = self.lat {
            let r = l.to_radians();
            let (v, hz) = (EARTH_RATE_DEG_H * r.sin(), EARTH_RATE_DEG_H * r.cos());
            let _ = write!(
                h,
                "<h3>Earth rate at latitude {}°, for reference</h3>\n<table id=\"earth-rate\">\n<thead><tr><th></th><th class=\"n\">°/h</th>{}</tr></thead>\n<tbody>\n",
                fmt_sig(l, 8),
                if known { format!("<th class=\"n\">{u}</th>") } else { String::new() }
            );
            for (label, key, x) in [
                ("vertical, ω<sub>ie</sub>·sin L", "earth_vertical_deg_h", v),
                (
                    "horizontal (north), ω<sub>ie</sub>·cos L",
                    "earth_horizontal_deg_h",
                    hz,
                ),
            ] {
                let _ = write!(h, "<tr><th>{label}</th>{}", cell(key, &json!(x)));
                if let Some(k) = self.to_deg_h() {
                    let _ = write!(h, "<td class=\"n\">{}</td>", num(Some(x / k)));
                }
                h.push_str("</tr>\n");
            }
            let _ = writeln!(
                h,
                "</tbody>\n</table>\n<p class=\"note\">ω<sub>ie</sub> = {EARTH_RATE_DEG_H} °/h. A static gyro's bias includes the Earth-rate component along its sensitive axis (up to ω<sub>ie</sub>·sin L when vertical, ω<sub>ie</sub>·cos L·cos heading when horizontal).</p>"
            );
        }
        h.push_str("</section>\n");
    }

    fn allan(&self, h: &mut String) {
        let a = self.allan;
        let f = &a.fit.json;
        let gyro = self.to_deg_h().is_some();
        h.push_str("<section id=\"allan\">\n<h2>5 Allan deviation and noise terms</h2>\n");
        let _ = writeln!(
            h,
            "<p>Overlapping Allan deviation of the raw record, octave τ grid (m = 1, 2, 4, …), bounds at {} % (chi-square with the equivalent degrees of freedom of the noise type at each τ). Noise terms: IEEE Std 952 model fitted to the overlapping Allan variance on its own grid (log:{}), bounds at 95 %; as <code>allan --json</code>.</p>",
            fmt_sig(LEVEL * 100.0, 3),
            fogkit::allan::fit::FIT_GRID
        );
        match self.allan_fig {
            Ok(svg) => {
                let _ = writeln!(
                    h,
                    "<figure id=\"fig-allan\">\n{}\n<figcaption>Figure 5. Allan deviation with its {} % band and the fitted noise terms.</figcaption>\n</figure>",
                    inline_svg(svg, "Allan deviation"),
                    fmt_sig(LEVEL * 100.0, 3)
                );
            }
            Err(why) => {
                let _ = writeln!(h, "<p class=\"warn\">No Allan figure: {}.</p>", esc(why));
            }
        }
        h.push_str("<h3>IEEE-952 noise terms</h3>\n");
        let _ = write!(
            h,
            "<table id=\"noise-terms\">\n<thead><tr><th>term</th><th>symbol</th><th class=\"n\">value</th><th class=\"n\">95 % bounds</th><th>unit</th><th>note</th></tr></thead>\n<tbody>\n"
        );
        let unsupported = &f["unsupported"];
        for k in TermKind::ALL {
            let (sym, gunit, ufix) = term_symbol(k);
            let key = if gyro {
                k.key().to_string()
            } else {
                format!("{}_input_units", k.key())
            };
            let unit = if gyro {
                gunit.to_string()
            } else {
                format!("{}{ufix}", self.unit_label)
            };
            let bounds = match (
                f[format!("{key}_lo")].as_f64(),
                f[format!("{key}_hi")].as_f64(),
            ) {
                (Some(lo), Some(hi)) => format!("{} – {}", num(Some(lo)), num(Some(hi))),
                (Some(lo), None) => format!("≥ {}", num(Some(lo))),
                _ => "—".into(),
            };
            let note = match unsupported[&key].as_str() {
                Some(why) => format!("not supported: {}", esc(why)),
                None => match f[format!("{key}_dominant_taus_s")].as_array() {
                    Some(t) if !t.is_empty() => format!(
                        "dominant from τ = {} s to {} s",
                        t.first()
                            .and_then(Value::as_f64)
                            .map_or("—".into(), |v| fmt_sig(v, 3)),
                        t.last()
                            .and_then(Value::as_f64)
                            .map_or("—".into(), |v| fmt_sig(v, 3))
                    ),
                    _ => String::new(),
                },
            };
            let _ = writeln!(
                h,
                "<tr><td class=\"nw\">{}</td><td><i>{sym}</i></td>{}<td class=\"n\">{bounds}</td><td class=\"nw\">{}</td><td class=\"why\">{note}</td></tr>",
                esc(k.name()),
                cell(&format!("fit.{key}"), &f[&key]),
                esc(&unit)
            );
        }
        h.push_str("</tbody>\n</table>\n");
        if k_is_bias_instability_note(f) {
            let _ = writeln!(
                h,
                "<p class=\"note\">B is the bias-instability coefficient; the Allan-deviation floor it gives is {} B.</p>",
                fmt_sig(fogkit::allan::fit::bias_instability_factor(), 3)
            );
        }
        let g = &f["fit_goodness"];
        if g.is_object() {
            let _ = writeln!(
                h,
                "<h3>Fit goodness</h3>\n<table class=\"kv\" id=\"fit-goodness\">\n\
                 <tr><th>reduced χ²</th>{}</tr>\n\
                 <tr><th>worst model/curve ratio</th>{}</tr>\n\
                 <tr><th>at τ (s)</th>{}</tr>\n\
                 <tr><th>fitted τ range (s)</th><td>{} – {}</td></tr>\n\
                 <tr><th>points fitted</th><td>{}</td></tr>\n\
                 <tr><th>shortest τ left out</th><td>{}</td></tr>\n\
                 <tr><th>points the model misses</th><td>{}</td></tr>\n</table>",
                cell("fit.fit_goodness.reduced_chi2", &g["reduced_chi2"]),
                cell("fit.fit_goodness.worst_ratio", &g["worst_ratio"]),
                cell(
                    "fit.fit_goodness.worst_ratio_tau_s",
                    &g["worst_ratio_tau_s"]
                ),
                num(g["tau_min_s"].as_f64()),
                num(g["tau_max_s"].as_f64()),
                g["points"],
                g["excluded_short"],
                g["missed"]
            );
        }
        h.push_str("<h3>Warnings</h3>\n");
        let gaps = self.read["gaps"].as_u64().unwrap_or(0);
        if gaps > 0 {
            let _ = writeln!(
                h,
                "<p class=\"warn\" id=\"gap-warning\">the record has {gaps} gap{} in its timestamps: the Allan curve and the bias stability treat the samples as contiguous (as <code>allan</code> does)</p>",
                if gaps == 1 { "" } else { "s" }
            );
        }
        if a.fit.warnings.is_empty() {
            h.push_str("<p id=\"warnings\">None: the record does not look spiky or smoothed, and the model describes the curve.</p>\n");
        } else {
            h.push_str("<ul class=\"warnings\" id=\"warnings\">\n");
            for w in &a.fit.warnings {
                let _ = writeln!(h, "<li class=\"warn\">{}</li>", esc(w));
            }
            h.push_str("</ul>\n");
        }
        // the curve's numbers
        let u = esc(self.unit_label);
        let _ = write!(
            h,
            "<details>\n<summary>The curve: {} τ values</summary>\n<table id=\"allan-curve\">\n<thead><tr><th class=\"n\">τ (s)</th><th class=\"n\">m</th><th class=\"n\">terms</th><th class=\"n\">σ ({u})</th><th class=\"n\">lower</th><th class=\"n\">upper</th>{}</tr></thead>\n<tbody>\n",
            a.rows.len(),
            if gyro { "<th class=\"n\">σ (°/h)</th>" } else { "" }
        );
        for r in &a.rows {
            let _ = write!(
                h,
                "<tr><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>",
                num(Some(r.point.tau)),
                r.point.m,
                r.point.n,
                num(Some(r.point.dev)),
                num(Some(r.lo)),
                num(Some(r.hi))
            );
            if let Some(k) = self.to_deg_h() {
                let _ = write!(
                    h,
                    "<td class=\"n\">{}</td>",
                    num(Some(r.point.dev * k.abs()))
                );
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</tbody>\n</table>\n</details>\n</section>\n");
    }

    fn figures(&self, h: &mut String) {
        h.push_str("<section id=\"figures\">\n<h2>6 Figures of the compensation</h2>\n");
        for (i, (name, title, svg)) in self.figures.iter().enumerate() {
            let what = match name.as_str() {
                "fig1_raw" => "the record as read, with the flagged outliers and a moving mean",
                "fig2_trend" => "the trend the detrender removes, over the despiked signal's moving mean",
                "fig3_compensated" => "the compensated signal (despiked, detrended, smoothed)",
                "fig4_overlay" => "raw against compensated, on the same y range, with a zoom around the first outlier",
                _ => "",
            };
            let _ = writeln!(
                h,
                "<figure id=\"{}\">\n{}\n<figcaption>Figure {}. {}: {}.</figcaption>\n</figure>",
                esc(name),
                inline_svg(svg, title),
                i + 1,
                esc(title),
                esc(what)
            );
        }
        h.push_str("</section>\n");
    }
}

/// Whether the fit reports a bias instability (then its floor factor is
/// worth a line).
fn k_is_bias_instability_note(f: &Value) -> bool {
    f["bias_instability_deg_h"].is_number() || f["bias_instability_deg_h_input_units"].is_number()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(utc_text(0), "1970-01-01 00:00:00 UTC");
        // 2024-02-29 12:34:56 UTC (a leap day)
        assert_eq!(utc_text(1_709_210_096), "2024-02-29 12:34:56 UTC");
        assert_eq!(utc_text(951_782_400), "2000-02-29 00:00:00 UTC");
        assert_eq!(utc_text(4_102_444_800), "2100-01-01 00:00:00 UTC");
    }

    #[test]
    fn quoting() {
        assert_eq!(shell_quote("rec.csv"), "rec.csv");
        assert_eq!(shell_quote("--scale=34000"), "--scale=34000");
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), "'it'\\''s'");
        assert_eq!(shell_quote(""), "''");
        assert_eq!(shell_quote("<x>&"), "'<x>&'");
    }

    #[test]
    fn escaping() {
        assert_eq!(
            esc("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }

    #[test]
    fn svg_inlined_without_namespace_url() {
        let s = "<?xml version=\"1.0\"?>\n<svg width=\"10\" height=\"10\" xmlns=\"http://www.w3.org/2000/svg\">\n</svg>";
        let i = inline_svg(s, "a <b>");
        assert!(i.starts_with("<svg role=\"img\" aria-label=\"a &lt;b&gt;\" width=\"10\""));
        assert!(!i.contains("http"));
    }

    #[test]
    fn stage_labels_explained() {
        for l in [
            "despike:hampel:15:4.5",
            "detrend:segmented:1500",
            "detrend:classic",
            "detrend:lsq:1500",
            "smooth:sg5:1",
        ] {
            assert!(!crate::cmd::compensate::explain_stage(l).is_empty(), "{l}");
        }
    }
}
