//! `fogkit allan`: the Allan-deviation family with confidence intervals,
//! per-tau noise identification, IEEE-952 noise terms and bias figures.

use crate::error::{CliError, CliResult};
use crate::input::{InputArgs, Opened};
use crate::output::Output;
use fogkit::allan::checks::RecordChecks;
use fogkit::allan::curve::{
    allan_curve_finite, allan_curve_finite_with_progress, fit_record, BoundedPoint,
};
use fogkit::allan::dev::{phase_from_rate_summed, FinitePhase, PhaseError, RateSums};
use fogkit::allan::taus::phase_len;
use fogkit::allan::{DataKind, DevKind, TauGrid};
use fogkit::bigbuf::F64Vec;
use fogkit::io::write::push_f64;
use fogkit::report::{bias_figures, fit_file_json, FitContext};
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Input is rate samples (--data rate, allantools' \"freq\") or integrated angle
(--data angle, \"phase\", in the rate unit times seconds). The curve CSV has
tau,m,n,alpha,dev,lo,hi: n the number of terms, alpha the noise type identified
at that tau (lag-1 autocorrelation, Riley & Greenhall; B1/R(n) where too few points
remain) and used for the equivalent degrees of freedom (Greenhall & Riley), lo/hi the
chi-square bounds at --ci (default 0.683, Stable32's convention).

--json writes the IEEE-952 noise terms fitted to the overlapping Allan deviation and
the GJB-style bias stability (std of 10 s and 100 s means); both need a known unit
(--unit deg/s|deg/h|rad/s, or lsb with --scale).

--taus all computes every m: each is a pass over the whole record, so the time
grows with the square of the record length (seconds for 5*10^4 samples, minutes
beyond 10^5). It is refused beyond 50 000 samples unless --force; a progress bar
shows on long jobs. The noise terms are fitted on their own grid (oadev at log:10)
whatever --taus prints, so they do not depend on it. FIT.json's `fit_goodness`
says how well the model describes the curve (reduced chi-square, worst
model/curve ratio and its tau, fitted range, points missed); `warnings` says when
the record looks spiky or smoothed, when the shortest taus were left out of the
fit, and when the model misses the curve (also printed on standard error).

Outputs: all are written to temporary files and renamed together at the end; a failed or
  interrupted run leaves none. If the reader closes standard output (| head), the rest of
  the curve is discarded and --json and --plot are still finished (exit 0 only if they are).

Examples:
  fogkit allan static.csv --scale 34000 --json fit.json --plot adev.png -o adev.csv
  fogkit allan rec.f64 --format f64le --sample-rate 1000 --unit deg/s --taus log:10
  fogkit allan PHASE.DAT --data angle --sample-rate 1 --dev mdev";

/// Arguments of `fogkit allan`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[command(flatten)]
    pub input: InputArgs,
    /// What the samples are.
    #[arg(long, value_enum, default_value = "rate")]
    pub data: DataArg,
    /// Which deviation (any case): oadev overlapping Allan, adev Allan, mdev modified Allan,
    /// hdev Hadamard, ohdev overlapping Hadamard, tdev time deviation, totdev total.
    #[arg(
        long,
        value_name = "oadev|adev|mdev|hdev|ohdev|tdev|totdev",
        default_value = "oadev"
    )]
    pub dev: DevKind,
    /// Tau grid: octave, decade, all, log:N, or taus in seconds T1,T2,...
    #[arg(long, value_name = "GRID", default_value = "octave")]
    pub taus: String,
    /// Confidence level of the bounds, in (0, 1).
    #[arg(
        long,
        value_name = "P",
        default_value_t = 0.683,
        allow_negative_numbers = true
    )]
    pub ci: f64,
    /// Curve CSV (`tau,m,n,alpha,dev,lo,hi`); `-` is standard output.
    #[arg(short, long, default_value = "-")]
    pub output: PathBuf,
    /// Write the noise terms and bias figures as JSON here.
    #[arg(long, value_name = "FIT.json")]
    pub json: Option<PathBuf>,
    /// Write the log-log curve with bounds and fitted terms (.png or .svg).
    /// When no deviation is positive (constant input: the curve is zero),
    /// no figure is written (nor an empty file) and a note on standard
    /// error says so; the curve and --json are written as usual.
    #[arg(long, value_name = "FILE.png|FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Run `--taus all` on a record longer than 50 000 samples anyway
    /// (its cost grows with the square of the record length).
    #[arg(long)]
    pub force: bool,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The longest record `--taus all` runs on without `--force`: every m is a
/// pass over the whole record, so the work grows as n²/2 (measured on the
/// project's 2-core machine: 3.3 s for 2·10⁴ samples, 5.6 s for 4·10⁴,
/// 19 s for 8·10⁴ under load; 436 s for 3.6·10⁵).
pub const ALL_TAUS_MAX_SAMPLES: usize = fogkit::allan::taus::ALL_TAUS_MAX_SAMPLES;

/// `--data`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataArg {
    /// Rate samples.
    Rate,
    /// Integrated angle samples.
    Angle,
}

/// Compute a curve with bounds on phase data, with a progress bar over
/// the taus when the job is large (`quiet`: never).
fn curve(
    kind: DevKind,
    phase: &FinitePhase<'_>,
    tau0: f64,
    ms: &[usize],
    level: f64,
    quiet: bool,
) -> Result<Vec<BoundedPoint>, fogkit::allan::AllanError> {
    // work in sample passes: one per tau
    let big = ms.len() as f64 * phase.len() as f64 > 2e9;
    if !big {
        return allan_curve_finite(kind, phase, tau0, ms, level);
    }
    let pb = crate::progress::items_bar(2 * ms.len() as u64, "taus", quiet);
    let rows =
        allan_curve_finite_with_progress(kind, phase, tau0, ms, level, &|k| pb.inc(k as u64));
    pb.finish_and_clear();
    rows
}

/// The error for a whole-record buffer of `len` f64 that could not be
/// allocated (beside the record itself).
fn no_memory(file: &str, what: &str, len: usize) -> CliError {
    let bytes = (len as u64).saturating_mul(8);
    CliError::input(format!(
        "{file}: not enough memory for the {what} of {len} samples: {bytes} bytes more \
         are needed beside the record"
    ))
}

/// Run `fogkit allan`.
pub fn run(args: Args) -> CliResult {
    if !(args.ci > 0.0 && args.ci < 1.0) {
        return Err(CliError::input(format!(
            "--ci: expected a confidence level strictly between 0 and 1, found {}",
            args.ci
        )));
    }
    let grid: TauGrid = args
        .taus
        .parse()
        .map_err(|e| CliError::input(format!("--taus: {e}")))?;
    let unit = args.input.rate_unit()?;
    let to_deg_h = unit.to_deg_h();
    if args.json.is_some() && to_deg_h.is_none() {
        return Err(CliError::input(
            "--json: noise terms and bias in deg/h need a known unit: give --scale LSB_PER_DEG_S for lsb input, or --unit deg/s|deg/h|rad/s",
        ));
    }
    let mut opened = Opened::open(&args.input, args.quiet)?;
    let has_time = opened.has_time();
    if args.input.sample_rate.is_none() && !has_time {
        return Err(CliError::input(format!(
            "{}: no sample rate: give --sample-rate HZ or a time column (--time-column NAME)",
            opened.name()
        )));
    }
    let mut out = Output::create(&args.output)?;
    let mut json_out = args.json.as_deref().map(Output::create).transpose()?;
    let mut plot_out = args
        .plot
        .as_deref()
        .map(crate::plot::PlotTarget::new)
        .transpose()?;
    if json_out.is_some() || plot_out.is_some() {
        // a reader closing standard output early must not cost the side
        // outputs: the rest of the curve is discarded, they are finished
        out.keep_going_if_closed();
        if let Some(j) = json_out.as_mut() {
            j.keep_going_if_closed();
        }
        if let Some(p) = plot_out.as_mut() {
            p.keep_going_if_closed();
        }
    }

    // (rate data: the integration's first pass is taken as the record is
    // read, each chunk still in cache)
    let mut sums = RateSums::new();
    // (into huge pages: the record becomes its own phase)
    let (data, _times): (F64Vec, _) = match args.data {
        DataArg::Rate => opened.read_all_with(|v| sums.update(v))?,
        DataArg::Angle => opened.read_all_with(|_| {})?,
    };
    let notes = opened.finish();
    let fs = opened.sample_rate().ok_or_else(|| {
        CliError::input(format!("{}: cannot tell the sample rate", opened.name()))
    })?;
    let tau0 = 1.0 / fs;
    let data_kind = match args.data {
        DataArg::Rate => DataKind::Rate,
        DataArg::Angle => DataKind::Angle,
    };
    let n = data.len();
    if grid == TauGrid::All && n > ALL_TAUS_MAX_SAMPLES && !args.force {
        return Err(CliError::input(format!(
            "{}: --taus all on {n} samples computes about {} taus, each a pass over the whole record (the time grows with the square of its length: minutes beyond 10^5 samples); use --taus log:N (e.g. log:100) or add --force to run it anyway (limit without --force: {ALL_TAUS_MAX_SAMPLES} samples)",
            opened.name(),
            n / 2
        )));
    }
    let ms = grid
        .factors(args.dev, n, data_kind, tau0)
        .map_err(|e| CliError::input(format!("{}: {e}", opened.name())))?;

    // bias figures need the rate; then the rate becomes phase (one array at a time)
    let want_fit = args.json.is_some() || plot_out.is_some();
    // (only what is asked for: the bias figures are FIT.json's)
    let want_bias = args.json.is_some();
    let (bias, checks) = match data_kind {
        DataKind::Rate => (
            want_bias.then(|| bias_figures(&data, fs, to_deg_h)),
            want_fit.then(|| RecordChecks::of(&data)),
        ),
        // the rate the angle integrates: first differences over the period
        DataKind::Angle if !(want_bias || want_fit) => (None, None),
        DataKind::Angle => {
            let mut rate = Vec::new();
            rate.try_reserve_exact(n.saturating_sub(1))
                .map_err(|_| no_memory(&opened.name(), "rate", n.saturating_sub(1)))?;
            rate.extend(data.windows(2).map(|w| (w[1] - w[0]) / tau0));
            (
                want_bias.then(|| bias_figures(&rate, fs, to_deg_h)),
                want_fit.then(|| RecordChecks::of(&rate)),
            )
        }
    };
    // the phase in the record's own buffer (rate data is integrated in
    // place), checked finite in the same passes
    let not_finite =
        |index: usize| CliError::input(format!("{}: sample {index} is not finite", opened.name()));
    let phase = match data_kind {
        DataKind::Rate => phase_from_rate_summed(data, sums, tau0).map_err(|e| match e {
            PhaseError::NonFinite { index } => not_finite(index),
            PhaseError::NoMemory { len } => no_memory(&opened.name(), "phase", len),
            PhaseError::Overflow { index, value } => {
                // finite rates whose integral (sum of rate × period) overflows
                use fogkit::io::write::fmt_f64;
                let from = if args.input.sample_rate.is_some() {
                    format!("--sample-rate {}", fmt_f64(fs))
                } else {
                    format!("{} Hz from the time column", fmt_f64(fs))
                };
                CliError::input(format!(
                    "{}: the integrated angle overflows f64 at sample {index} ({value}): the sum of rate × sample period ({} s, {from}) exceeds about 1.8e308; expected a larger sample rate or smaller values",
                    opened.name(),
                    fmt_f64(tau0)
                ))
            }
        })?,
        DataKind::Angle => FinitePhase::from_vec(data).map_err(|e| match e {
            PhaseError::NonFinite { index } => not_finite(index),
            other => CliError::input(format!("{}: {other}", opened.name())),
        })?,
    };
    debug_assert_eq!(phase.len(), phase_len(n, data_kind));
    let rows = curve(args.dev, &phase, tau0, &ms, args.ci, args.quiet)
        .map_err(|e| CliError::input(format!("{}: {e}", opened.name())))?;
    let pb = crate::progress::spinner("computing", args.quiet || n < 20_000_000);
    // the noise terms are read from the overlapping Allan deviation on the
    // fit's own dense grid, whatever grid is printed
    let fitted = want_fit.then(|| {
        fit_record(&phase, tau0)
            .map(|f| f.terms)
            .map_err(|e| e.to_string())
    });
    pb.finish_and_clear();

    let mut buf = Vec::with_capacity(64 * (rows.len() + 1));
    buf.extend_from_slice(b"tau,m,n,alpha,dev,lo,hi\n");
    for r in &rows {
        push_f64(&mut buf, r.point.tau);
        buf.extend_from_slice(format!(",{},{},{},", r.point.m, r.point.n, r.alpha).as_bytes());
        push_f64(&mut buf, r.point.dev);
        buf.push(b',');
        push_f64(&mut buf, r.lo);
        buf.push(b',');
        push_f64(&mut buf, r.hi);
        buf.push(b'\n');
    }
    out.write_all(&buf)?;

    let mut terms = fitted.map(|f| crate::cmd::fit::fit(f, to_deg_h));
    let mut warnings: Vec<String> = checks.map(|c| c.warnings()).unwrap_or_default();
    if let Some(t) = terms.as_ref().and_then(|t| t.terms.as_ref()) {
        warnings.extend(t.warnings.iter().cloned());
    }
    for w in &warnings {
        eprintln!("warning: {}: {w}", opened.name());
    }
    if let Some(t) = terms.as_mut() {
        t.warnings = warnings.clone();
    }
    if let Some(j) = json_out.as_mut() {
        let v = fit_file_json(
            terms.as_ref().map(|t| &t.json),
            &FitContext {
                warnings: &warnings,
                dev: args.dev,
                samples: n,
                sample_rate_hz: fs,
                ci: args.ci,
                bias: bias.as_ref(),
                input_report: notes,
            },
        );
        let mut s = serde_json::to_string_pretty(&v).expect("serialises");
        s.push('\n');
        j.write_all(s.as_bytes())?;
    }
    if plot_out.is_some() && !rows.iter().any(crate::plot::plottable) {
        // valid input (e.g. constant): nothing to draw on log axes
        let what = if rows.iter().all(|r| r.point.dev == 0.0) {
            "the deviation is zero at every tau (constant input)"
        } else {
            "no tau has a positive finite deviation"
        };
        eprintln!(
            "note: {}: --plot {}: no figure written: {what}, nothing to draw on log axes",
            opened.name(),
            args.plot
                .as_deref()
                .unwrap_or(std::path::Path::new(""))
                .display()
        );
        plot_out = None;
    }
    if let Some(p) = plot_out.as_mut() {
        // the deviation is in the rate unit for angle data too (angle/τ)
        let name = opened.name();
        let unit = unit.to_string();
        let fig = crate::plot::AllanFigure {
            kind: args.dev,
            rows: &rows,
            fit: terms.as_ref(),
            unit: &unit,
            to_deg_h,
            level: args.ci,
            file: &name,
            samples: n,
            sample_rate_hz: fs,
        };
        crate::plot::allan_plot(p, &fig)?;
    }
    // every output is finished before any is renamed into place
    let mut pending = crate::output::Pending::default();
    if let Some(p) = plot_out {
        pending.add(p.finish()?);
    }
    if let Some(j) = json_out {
        pending.finish(j)?;
    }
    pending.finish(out)?;
    pending.commit()
}
