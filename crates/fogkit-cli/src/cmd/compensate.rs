//! `fogkit compensate`: the paper's pipeline, despike → detrend → smooth.

use crate::error::{CliError, CliResult};
use crate::input::{InputArgs, Opened};
use crate::output::{self, Output, Pending, TextPiece};
use crate::plot::{CompensateContext, CompensatePlots};
use fogkit::despike::HampelConfig;
use fogkit::detrend::{DetrendMethod, Segment};
use fogkit::io::write::{DecimalPlaces, IndexDigits, Slot, INDEX_DIGITS};
use fogkit::pipeline::{Columns, Pipeline, PipelineConfig, Row};
use fogkit::report::{
    compensate_report, non_finite_error, segment_json, CompensateContext as ReportContext,
    CompensateTally,
};
use fogkit::savgol::SavGol;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Stages, in this fixed order (spikes first: a spike biases the group means of the slope):
  despike  hampel: a sample is an outlier when it differs from the exact median of the
           centred window by more than THRESHOLD x 1.4826 x MAD, the MAD taken over the
           residuals (sample minus moving median) of its 1500-sample scale block; it is
           replaced by the median. Ends use the nearest full window. Defaults: window 15,
           threshold 4.5, block 1500, one pass. A window breaks down where more than
           W/2 of its samples are spikes, hence 15 rather than 7 (close bursts). On
           the paper preset 0.005 % of clean samples are flagged and every spike
           above 6 sigma is found (BENCHMARKS.md).
  detrend  segmented (default): the paper's average-point slope K = (P2 - P1)/(n/2) per
           segment of --segment samples, trend K*(i - c_j) about each segment's centre, so
           each segment keeps its mean; a tail shorter than half a segment joins the one
           before. classic: one segment. lsq: least-squares line per segment.
  smooth   sg5: the paper's five-point quadratic, eqs. 7-11 with their end rows;
           sg:W:P: Savitzky-Golay window W (odd), order P < W; --passes N repeats it.

Outputs: all are written to temporary files and renamed together at the end; a failed or
  interrupted run leaves none (with --follow, see below). If the reader closes standard output (| head), the rest of
  it is discarded and --report and --plot are still finished (exit 0 only if they are).

Following (--follow):
  A row is written once no later input can change it: at most one and a half segments
  (the short-tail rule decides a segment only then) plus the despiker's and the smoother's
  look-ahead behind the input (with the defaults 2249 + 2250 + 2 = 4501 samples), and the
  output is flushed as rows are written, so `tail -f OUT.csv` shows them. A partial last
  line waits for its newline. The rows are those compensate gives for the same data
  without --follow, byte for byte. A regular -o file is written in place as it grows (not
  renamed at the end; a failed or aborted run still removes it, and an existing file is
  replaced when following starts); --report and --plot are written at the end. On a stop
  (Ctrl-C, SIGTERM, SIGHUP, --duration) a file is read on to the size it has then; a pipe
  ends at once; a row torn by the stop (no newline yet, part of a binary element) is
  dropped, with a note. Memory does not grow with the stream (with --plot the trend figure keeps
  at most 16384 segments, thinned beyond). Not with --detrend classic (one line through
  the whole record: no row is final before the end) or --truth. A followed file that
  shrinks is an error.

Examples:
  fogkit compensate rec.csv -o out.csv --report report.json --plot figs
  fogkit compensate --follow live.csv -o out.csv --report report.json   (then: tail -f out.csv)
  my_logger | fogkit compensate --follow - --sample-rate 1000 --duration 3600 -o out.csv
  fogkit compensate rec.f64 --format f64le --sample-rate 1000 --output-format f64le -o out.f64
  fogkit compensate rec.csv --detrend classic --smooth sg:7:2 --passes 2 -o out.csv";

/// Arguments of `fogkit compensate`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    #[command(flatten)]
    pub input: InputArgs,
    /// Output path (`-`: standard output).
    #[arg(short, long, default_value = "-")]
    pub output: PathBuf,
    /// Write the report (the paper's Table 1, slopes, outliers) as JSON here.
    #[arg(long, value_name = "REPORT.json")]
    pub report: Option<PathBuf>,
    /// Write the figures (PNG and SVG) into this directory: fig1_raw,
    /// fig2_trend, fig3_compensated, fig4_overlay (a name ending in .png or
    /// .svg is refused: this is a directory).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// The simulator's truth file (`t,true_rate,bias,trend,...`, one row
    /// per sample): the true signal true_rate + bias + trend is drawn
    /// dashed on the trend figure. Its length and its `trend` column are
    /// checked.
    #[arg(long, value_name = "TRUTH.csv")]
    pub truth: Option<PathBuf>,
    /// `csv`: all columns; `f64le`: only `compensated`, raw little-endian f64.
    #[arg(long, value_enum, default_value = "csv")]
    pub output_format: OutputFormat,
    /// Despiking method.
    #[arg(long, value_enum, default_value = "hampel")]
    pub despike: DespikeMethod,
    /// Hampel window, samples (odd, at least 3).
    #[arg(long, value_name = "W", default_value_t = HampelConfig::default().window)]
    pub despike_window: usize,
    /// Hampel threshold, in robust standard deviations (1.4826 x MAD).
    #[arg(long, value_name = "T", default_value_t = HampelConfig::default().threshold, allow_negative_numbers = true)]
    pub despike_threshold: f64,
    /// Hampel scale block, samples: the MAD is taken per block.
    #[arg(long, value_name = "N", default_value_t = HampelConfig::default().block_len)]
    pub despike_block: usize,
    /// Hampel passes: each runs on the previous one's output and flags what
    /// the earlier repairs uncovered (1 to 100).
    #[arg(long, value_name = "N", default_value_t = fogkit::pipeline::DEFAULT_DESPIKE_PASSES)]
    pub despike_passes: usize,
    /// Detrending method.
    #[arg(long, value_enum, default_value = "segmented")]
    pub detrend: DetrendKind,
    /// Segment length for segmented and lsq detrending, samples (at least 4).
    #[arg(long, value_name = "N", default_value_t = 1500)]
    pub segment: usize,
    /// Smoother: `sg5`, `sg:W:P` or `none`.
    #[arg(long, value_name = "sg5|sg:W:P|none", default_value = "sg5")]
    pub smooth: String,
    /// Number of smoothing passes (1 to 100).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub passes: usize,
    /// Follow the input like `tail -f`: a growing file (from its beginning, like
    /// `tail -f -n +1`; standard input redirected from a file too) or a pipe, writing each
    /// row as soon as it is final and flushing the output as rows come. Ends when a pipe's
    /// writer closes it, at --duration, or on Ctrl-C/SIGTERM/SIGHUP, all normal ends
    /// (exit 0): the stages' tails are written as at the end of input, then the report and
    /// figures; a second Ctrl-C aborts without outputs. See "Following" below.
    #[arg(long)]
    pub follow: bool,
    /// With --follow: stop after S seconds of following (wall-clock time from the start of
    /// the command, not sample time); a file is then read to the size it has at that moment.
    #[arg(
        long,
        value_name = "S",
        requires = "follow",
        allow_negative_numbers = true
    )]
    pub duration: Option<f64>,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Output formats.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// CSV with every column.
    Csv,
    /// Raw little-endian f64 of the compensated column.
    F64le,
}

/// Despiking methods.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DespikeMethod {
    /// Hampel filter.
    Hampel,
    /// No despiking.
    None,
}

/// Detrending methods.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DetrendKind {
    /// Average-point per segment.
    Segmented,
    /// Average-point over the whole record.
    Classic,
    /// Least-squares line per segment.
    Lsq,
    /// No detrending.
    None,
}

impl DetrendKind {
    /// The detrender this choice runs, with `segment` samples per segment
    /// (segmented, lsq); None for `none`.
    pub fn method(self, segment: usize) -> Option<DetrendMethod> {
        match self {
            DetrendKind::None => None,
            DetrendKind::Classic => Some(DetrendMethod::Classic),
            DetrendKind::Segmented => Some(DetrendMethod::Segmented(segment)),
            DetrendKind::Lsq => Some(DetrendMethod::LeastSquares(segment)),
        }
    }
}

impl Args {
    /// The validated pipeline configuration.
    pub fn pipeline(&self) -> CliResult<PipelineConfig> {
        let despike = match self.despike {
            DespikeMethod::None => None,
            DespikeMethod::Hampel => Some((
                HampelConfig {
                    window: self.despike_window,
                    threshold: self.despike_threshold,
                    block_len: self.despike_block,
                    ..HampelConfig::default()
                },
                self.despike_passes,
            )),
        };
        let detrend = self.detrend.method(self.segment);
        let smooth = match self.smooth.as_str() {
            "none" => None,
            s => Some((
                s.parse::<SavGol>()
                    .map_err(|e| CliError::input(format!("--smooth: {e}")))?,
                self.passes,
            )),
        };
        let cfg = PipelineConfig {
            despike,
            detrend,
            smooth,
        };
        Pipeline::new(&cfg).map_err(|e| CliError::input(format!("{}: {e}", e.flag())))?;
        Ok(cfg)
    }
}

/// What a compensate run produced, for the demo's summary.
pub struct Outcome {
    /// The report JSON (its `segments` empty unless `--report` is given:
    /// only the report file shows them).
    pub report: serde_json::Value,
    /// The finished outputs, not yet in place.
    pub pending: Pending,
}

/// Run `fogkit compensate`: then, unless `-q`, one line on standard error
/// of what it did.
pub fn run(args: Args) -> CliResult {
    let outcome = compensate(&args)?;
    outcome.pending.commit()?;
    if !args.quiet {
        eprintln!("{}", success_line(&args, &outcome.report));
    }
    Ok(())
}

/// `fogkit compensate: rec.csv: 9000 samples, 12 outliers replaced (7 up, 5
/// down); variance 24.1 -> 2.3 LSB^2 (10.5x lower); wrote out.csv, ...`.
fn success_line(args: &Args, r: &serde_json::Value) -> String {
    let num = |v: &serde_json::Value| match v.as_f64() {
        Some(x) => fogkit::io::sig(x, 4),
        None => "-".to_string(),
    };
    let mut wrote = Vec::new();
    let o = args.output.to_string_lossy();
    wrote.push(if o == "-" {
        "standard output".to_string()
    } else {
        o.into_owned()
    });
    if let Some(p) = &args.report {
        wrote.push(p.to_string_lossy().into_owned());
    }
    if let Some(p) = &args.plot {
        wrote.push(format!("figures in {}", p.display()));
    }
    let followed = match (r["followed_s"].as_f64(), r["stopped_by"].as_str()) {
        (Some(t), Some(by)) => format!("; followed {} s, until {by}", fogkit::io::sig(t, 3)),
        _ => String::new(),
    };
    format!(
        "fogkit compensate: {}: {} samples, {} outliers replaced ({} up, {} down); \
         variance {} -> {} {} ({}x lower){followed}; wrote {}",
        r["input"].as_str().unwrap_or(""),
        r["samples"],
        r["outliers"],
        r["outliers_positive"],
        r["outliers_negative"],
        num(&r["raw"]["variance"]),
        num(&r["compensated"]["variance"]),
        r["variance_unit"].as_str().unwrap_or(""),
        r["variance_reduction"]
            .as_f64()
            .map_or("-".to_string(), |x| fogkit::io::sig(x, 3)),
        wrote.join(", ")
    )
}

/// `--follow`'s checks, before anything is opened: `--duration` (as a
/// wall-clock time), and the settings with which no row is ever final
/// before the end.
fn follow_duration(args: &Args) -> CliResult<Option<std::time::Duration>> {
    if !args.follow {
        return Ok(None);
    }
    if args.detrend == DetrendKind::Classic {
        return Err(CliError::input(
            "--follow: --detrend classic fits one line through the whole record, so no row is \
             final before the input ends; use --detrend segmented (the default) or lsq to follow",
        ));
    }
    if args.truth.is_some() {
        return Err(CliError::input(
            "--follow: --truth describes a whole recorded file; compensate the file without \
             --follow to draw it",
        ));
    }
    args.duration
        .map(|d| {
            if !(d.is_finite() && d > 0.0) {
                return Err(CliError::input(format!(
                    "--duration: expected a positive number of seconds, found {d}"
                )));
            }
            std::time::Duration::try_from_secs_f64(d)
                .map_err(|_| CliError::input(format!("--duration: {d} seconds is too long")))
        })
        .transpose()
}

/// `--follow` reading the file it writes would never end (and a live
/// output truncates it first): refused when `-o` is the input.
fn check_not_input(args: &Args) -> CliResult {
    use std::os::unix::fs::MetadataExt;
    let o = &args.output;
    if o.as_os_str() == "-" {
        return Ok(());
    }
    let Ok(out) = std::fs::metadata(o) else {
        return Ok(());
    };
    let input = if args.input.path() == "-" {
        crate::follow::stdin_file().and_then(|f| f.metadata())
    } else {
        std::fs::metadata(&args.input.input)
    };
    match input {
        Ok(i) if out.is_file() && i.dev() == out.dev() && i.ino() == out.ino() => {
            Err(CliError::input(format!(
                "{}: --follow would write the file it reads (-o is the input); give another output",
                o.display()
            )))
        }
        _ => Ok(()),
    }
}

/// Run the pipeline as `args` say; used by `demo` too.
pub fn compensate(args: &Args) -> CliResult<Outcome> {
    let cfg = args.pipeline()?;
    let pipeline = Pipeline::new(&cfg).map_err(CliError::input)?;
    let duration = follow_duration(args)?;
    let stop = if args.follow {
        check_not_input(args)?;
        Some(crate::cleanup::stop_on_signal(args.quiet).with_deadline(duration))
    } else {
        None
    };
    let started = std::time::Instant::now();
    let opened = match &stop {
        Some(stop) => Opened::open_follow(&args.input, stop)?,
        None => Opened::open(&args.input, args.quiet)?,
    };
    // create every output before the work, so an unwritable path fails at once
    let mut out = if args.follow {
        Output::create_live(&args.output)?
    } else {
        Output::create(&args.output)?
    };
    let mut report_out = args.report.as_deref().map(Output::create).transpose()?;
    let plot_dir = args.plot.as_deref().map(check_plot_dir).transpose()?;
    let truth = args
        .truth
        .as_deref()
        .map(crate::truth::read_truth)
        .transpose()?;
    if report_out.is_some() || plot_dir.is_some() {
        // a reader closing standard output early must not cost the side
        // outputs: the rest of the stream is discarded, they are finished
        out.keep_going_if_closed();
        if let Some(r) = report_out.as_mut() {
            r.keep_going_if_closed();
        }
    }
    let has_time = opened.has_time();
    let csv = args.output_format == OutputFormat::Csv;
    let mut buf: Vec<u8> = Vec::with_capacity(1 << 20);
    if csv {
        buf.extend_from_slice(if has_time {
            b"index,t,raw,despiked,trend,detrended,compensated,outlier\n"
        } else {
            b"index,raw,despiked,trend,detrended,compensated,outlier\n"
        });
    }
    // (a CSV file's text is written on its own thread; a live output is
    // flushed after each batch, here)
    let mut out = if csv && !args.follow {
        Written::Thread(TextWriter::spawn(out)?)
    } else {
        Written::Here(out)
    };
    let mut tally = CompensateTally::default();
    let mut plots = args.plot.as_ref().map(|_| {
        let x_is_time = has_time || args.input.sample_rate.is_some();
        CompensatePlots::new(
            x_is_time,
            args.input.sample_rate,
            truth.as_ref().map(|t| t.signal.clone()),
        )
    });
    let mut pieces: Vec<TextPiece> = Vec::new();
    // --follow: the segments go out as they complete (to a spool for the
    // report, a thinned copy for the trend figure), not kept
    let mut spool = match (args.follow, report_out.is_some()) {
        (true, true) => Some(SegmentSpool::new()?),
        _ => None,
    };
    let mut plot_segs = PlotSegments::default();
    // the reading and the stages run on their own threads; this one keeps
    // the statistics, the figures' state and the writing
    let name = opened.name();
    let plot_rate = opened.sample_rate().unwrap_or(1.0);
    let mut staged = Staged::spawn(opened, pipeline, has_time, args.follow);
    let mut ended = false;
    while !ended {
        let batch = staged.next()?;
        ended = batch.end;
        let (cols, row_t) = (&batch.cols, &batch.t);
        if let Some(e) = non_finite_error(&name, cols) {
            return Err(CliError::input(e));
        }
        tally.add_columns(cols);
        if let Some(p) = plots.as_mut() {
            for (j, r) in cols.rows().enumerate() {
                let x = row_t.get(j).copied().unwrap_or(r.index as f64 / plot_rate);
                p.push(x, &r);
            }
        }
        if !csv {
            if cfg!(target_endian = "little") {
                // the column's bytes are its little-endian f64s: out as
                // they are (`buf` is empty in this format)
                out.here()
                    .write_all(bytemuck::cast_slice(&cols.compensated))?;
            } else {
                push_f64le(&mut buf, &cols.compensated);
            }
        } else if format_rows(cols, has_time.then_some(&row_t[..]), &mut pieces, &mut buf) {
            // the pieces go out as they are (no copy into `buf`)
            out.text(&mut buf)?;
            out.pieces(&mut pieces)?;
        }
        if buf.len() >= 1 << 20 || (args.follow && !cols.is_empty()) {
            out.text(&mut buf)?;
        }
        if args.follow {
            // every row final so far is out (`tail -f` shows it)
            if !cols.is_empty() {
                out.here().flush()?;
            }
            let done = &batch.segments;
            if let Some(sp) = spool.as_mut() {
                sp.add(done)?;
            }
            if plots.is_some() {
                plot_segs.add(done);
            }
        }
        staged.recycle(batch);
    }
    let (opened, pipeline) = staged.join();
    out.text(&mut buf)?;
    let out = out.finish()?;
    let summary = opened.finish();
    let dropped = opened.dropped_at_stop();
    if dropped > 0 && !args.quiet {
        eprintln!(
            "note: {}: stopped inside a row: its {dropped} bytes received so far are not read",
            opened.name()
        );
    }
    let segments = if args.follow {
        std::mem::take(&mut plot_segs.kept)
    } else {
        pipeline.segments().to_vec()
    };
    let samples = tally.count();
    if samples == 0 {
        return Err(CliError::input(format!("{}: no samples", opened.name())));
    }
    let fs = opened.sample_rate();
    let k = opened.unit().to_deg_h();
    let mut report = compensate_report(
        &tally,
        &ReportContext {
            input: &opened.name(),
            unit: opened.unit(),
            sample_rate_hz: fs,
            // --follow: written from the spool with the report (see
            // `write_report`); without a report file, not wanted (on a long
            // record their JSON is a serial step of tens of ms)
            segments: if args.follow || report_out.is_none() {
                &[]
            } else {
                &segments
            },
            stages: pipeline.labels(),
            input_report: summary,
        },
    );
    if let (Some(t), Some(path)) = (&truth, args.truth.as_deref()) {
        t.check_len(path, samples, &opened.name())?;
    }
    // every output is finished before any is renamed into place
    let mut pending = Pending::default();
    if let (Some(dir), Some(p)) = (&plot_dir, plots.as_ref()) {
        let (path, made) = dir.create()?;
        pending.add_dirs(made);
        let name = opened.name();
        let unit = opened.unit_label();
        let stages = pipeline.labels();
        let ctx = CompensateContext {
            file: &name,
            unit: &unit,
            to_deg_h: opened.unit().to_deg_h(),
            sample_rate_hz: fs,
            x_is_time: has_time || fs.is_some(),
            segments: &segments,
            detrend: cfg.detrend,
            stages: &stages,
        };
        pending.add(crate::plot::write_compensate_figures(path, p, &ctx)?);
    }
    if let Some(mut r) = report_out.take() {
        match spool.as_mut() {
            Some(sp) => {
                sp.flush()?;
                write_report(&mut r, &report, sp, fs, k)?
            }
            None => {
                let mut s = serde_json::to_string_pretty(&report).expect("report serialises");
                s.push('\n');
                r.write_all(s.as_bytes())?;
            }
        }
        pending.finish(r)?;
    }
    pending.finish(out)?;
    if let Some(stop) = &stop {
        report["followed_s"] = serde_json::json!(started.elapsed().as_secs_f64());
        report["stopped_by"] = serde_json::json!(match stop.signal() {
            Some(sig) => sig.to_string(),
            None if stop.is_set() => "--duration".to_string(),
            None => "end of input".to_string(),
        });
    }
    Ok(Outcome { report, pending })
}

/// Where `compensate`'s output text goes: written here, or on a
/// [`TextWriter`].
enum Written {
    Here(Output),
    Thread(TextWriter),
}

impl Written {
    /// The output itself (binary and live outputs, which are written here).
    fn here(&mut self) -> &mut Output {
        match self {
            Written::Here(o) => o,
            Written::Thread(_) => unreachable!("binary and live outputs are written here"),
        }
    }

    /// Write `buf` after what came before and empty it.
    fn text(&mut self, buf: &mut Vec<u8>) -> CliResult {
        if buf.is_empty() {
            return Ok(());
        }
        match self {
            Written::Here(o) => o.write_all(buf)?,
            // (a copy: the buffer keeps its room here)
            Written::Thread(w) => w.send(Text::Bytes(buf.clone()))?,
        }
        buf.clear();
        Ok(())
    }

    /// Write `pieces` in order after what came before; `pieces` is then
    /// the written buffers of the hand-over before (or none), for reuse: two
    /// sets of buffers in all, one written while the other is filled.
    fn pieces(&mut self, pieces: &mut Vec<TextPiece>) -> CliResult {
        match self {
            Written::Here(o) => pieces.iter().try_for_each(|p| o.write_all(p.bytes())),
            Written::Thread(w) => {
                w.send(Text::Pieces(std::mem::take(pieces)))?;
                *pieces = w.spare();
                Ok(())
            }
        }
    }

    /// Everything written: the output, to finish.
    fn finish(self) -> CliResult<Output> {
        match self {
            Written::Here(o) => Ok(o),
            Written::Thread(w) => w.finish(),
        }
    }
}

/// An output's text written on its own thread ("fogkit-write"), in the
/// order handed over: much of a large CSV output's time is the kernel's
/// copy of the text into the file, which then overlaps the formatting of
/// the next rows. A hand-over waits for the text before it to be written;
/// pieces come back written, for reuse. The first write error stops the
/// writing and is the error of the next hand-over, or of
/// [`TextWriter::finish`]; dropped unfinished (the command failed), it
/// waits for the thread, which drops the output (an unfinished file is
/// not kept).
struct TextWriter {
    tx: Option<std::sync::mpsc::SyncSender<Text>>,
    back: std::sync::mpsc::Receiver<Vec<TextPiece>>,
    thread: Option<std::thread::JoinHandle<(Output, CliResult)>>,
}

/// What a [`TextWriter`] is handed.
enum Text {
    Bytes(Vec<u8>),
    /// Rows formatted in pieces (they come back, for reuse).
    Pieces(Vec<TextPiece>),
}

impl TextWriter {
    fn spawn(mut out: Output) -> CliResult<Self> {
        // (a rendezvous: a hand-over waits until the thread takes it, when
        // the text before is written and its pieces are back)
        let (tx, rx) = std::sync::mpsc::sync_channel::<Text>(0);
        let (back_tx, back) = std::sync::mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("fogkit-write".into())
            .spawn(move || {
                let written = (|| {
                    for text in rx {
                        match text {
                            Text::Bytes(b) => out.write_all(&b)?,
                            Text::Pieces(pieces) => {
                                for p in &pieces {
                                    out.write_all(p.bytes())?;
                                }
                                // (none wanted back once the command is done)
                                let _ = back_tx.send(pieces);
                            }
                        }
                    }
                    Ok(())
                })();
                (out, written)
            })
            .map_err(|e| CliError::input(format!("cannot start the writing thread: {e}")))?;
        Ok(TextWriter {
            tx: Some(tx),
            back,
            thread: Some(thread),
        })
    }

    /// The pieces of an earlier hand-over, written, if they have come back.
    fn spare(&self) -> Vec<TextPiece> {
        self.back.try_recv().unwrap_or_default()
    }

    /// Hand `text` over, to be written after what came before.
    fn send(&mut self, text: Text) -> CliResult {
        let sent = self.tx.as_ref().is_some_and(|tx| tx.send(text).is_ok());
        if sent {
            return Ok(());
        }
        // the thread has stopped, on an error
        Err(self.end().err().unwrap_or_else(stopped))
    }

    /// Wait for every text to be written; the output.
    fn finish(mut self) -> CliResult<Output> {
        self.end()
    }

    /// [`TextWriter::join`]: the output, or the error that stopped the
    /// writing.
    fn end(&mut self) -> CliResult<Output> {
        let (out, written) = self.join().ok_or_else(stopped)?;
        written.map(|()| out)
    }

    /// Close the hand-over and wait for the thread (its panic goes on here).
    fn join(&mut self) -> Option<(Output, CliResult)> {
        self.tx = None;
        let thread = self.thread.take()?;
        Some(
            thread
                .join()
                .unwrap_or_else(|p| std::panic::resume_unwind(p)),
        )
    }
}

/// A [`TextWriter`] already ended (not expected: each ends once).
fn stopped() -> CliError {
    CliError::input("the writing thread stopped")
}

impl Drop for TextWriter {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            self.join();
        }
    }
}

/// The segments of a followed stream, as they complete, in an unnamed
/// temporary file (40 bytes each), for the report's `segments` at the end:
/// memory stays the same however long the stream.
struct SegmentSpool {
    w: std::io::BufWriter<std::fs::File>,
    count: usize,
}

impl SegmentSpool {
    fn new() -> CliResult<Self> {
        let f = tempfile::tempfile().map_err(|e| {
            CliError::input(format!(
                "cannot create a temporary file for the report's segments: {}",
                output::io_message(&e)
            ))
        })?;
        Ok(SegmentSpool {
            w: std::io::BufWriter::new(f),
            count: 0,
        })
    }

    fn fail(e: &std::io::Error) -> CliError {
        CliError::input(format!(
            "cannot write the temporary file of the report's segments: {}",
            output::io_message(e)
        ))
    }

    fn add(&mut self, segs: &[Segment]) -> CliResult {
        use std::io::Write;
        for s in segs {
            let mut b = [0u8; 40];
            b[..8].copy_from_slice(&(s.start as u64).to_le_bytes());
            b[8..16].copy_from_slice(&(s.len as u64).to_le_bytes());
            b[16..24].copy_from_slice(&s.slope.to_le_bytes());
            b[24..32].copy_from_slice(&s.centre.to_le_bytes());
            b[32..40].copy_from_slice(&s.mean.to_le_bytes());
            self.w.write_all(&b).map_err(|e| Self::fail(&e))?;
        }
        self.count += segs.len();
        Ok(())
    }

    /// Make every segment added readable.
    fn flush(&mut self) -> CliResult {
        use std::io::Write;
        self.w.flush().map_err(|e| Self::fail(&e))
    }

    /// Read the segments back, in order, one at a time (after
    /// [`SegmentSpool::flush`]).
    fn for_each(&self, mut f: impl FnMut(Segment) -> CliResult) -> CliResult {
        use std::io::{Read, Seek};
        let mut file = self.w.get_ref();
        file.seek(std::io::SeekFrom::Start(0))
            .map_err(|e| Self::fail(&e))?;
        let mut r = std::io::BufReader::new(file);
        let word =
            |b: &[u8; 40], i: usize| u64::from_le_bytes(b[i..i + 8].try_into().expect("8 bytes"));
        let f64_at = |b: &[u8; 40], i: usize| f64::from_bits(word(b, i));
        for _ in 0..self.count {
            let mut b = [0u8; 40];
            r.read_exact(&mut b).map_err(|e| Self::fail(&e))?;
            f(Segment {
                start: word(&b, 0) as usize,
                len: word(&b, 8) as usize,
                slope: f64_at(&b, 16),
                centre: f64_at(&b, 24),
                mean: f64_at(&b, 32),
            })?;
        }
        Ok(())
    }
}

/// The report as `serde_json::to_string_pretty` writes it, its `segments`
/// read from the spool one at a time (not built in memory): the same
/// bytes as the report of the same data without `--follow`.
fn write_report(
    r: &mut Output,
    report: &serde_json::Value,
    spool: &SegmentSpool,
    fs: Option<f64>,
    k: Option<f64>,
) -> CliResult {
    use serde::ser::{Error as _, SerializeMap, SerializeSeq};
    use serde::{Serialize, Serializer};
    struct Segs<'a>(&'a SegmentSpool, Option<f64>, Option<f64>);
    impl Serialize for Segs<'_> {
        fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
            let mut seq = ser.serialize_seq(Some(self.0.count))?;
            let mut err = None;
            let res = self.0.for_each(|s| {
                seq.serialize_element(&segment_json(&s, self.1, self.2))
                    .map_err(|e| {
                        err = Some(e);
                        CliError::input("")
                    })
            });
            if let Some(e) = err {
                return Err(e);
            }
            res.map_err(|e| S::Error::custom(e.msg))?;
            seq.end()
        }
    }
    struct Report<'a>(&'a serde_json::Value, Segs<'a>);
    impl Serialize for Report<'_> {
        fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
            let obj = self.0.as_object().expect("the report is an object");
            let mut m = ser.serialize_map(Some(obj.len()))?;
            for (key, v) in obj {
                if key == "segments" {
                    m.serialize_entry(key, &self.1)?;
                } else {
                    m.serialize_entry(key, v)?;
                }
            }
            m.end()
        }
    }
    /// `io::Write` into an `Output`, keeping its error.
    struct W<'a>(&'a mut Output, Option<CliError>);
    impl std::io::Write for W<'_> {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            match self.0.write_all(b) {
                Ok(()) => Ok(b.len()),
                Err(e) => {
                    self.1 = Some(e);
                    Err(std::io::Error::other("output failed"))
                }
            }
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut w = W(r, None);
    let res = serde_json::to_writer_pretty(&mut w, &Report(report, Segs(spool, fs, k)));
    if let Some(e) = w.1.take() {
        return Err(e);
    }
    res.map_err(|e| CliError::input(e.to_string()))?;
    r.write_all(b"\n")
}

/// The segments the trend figure draws under `--follow`: every one up to
/// [`PlotSegments::CAP`], then every second, fourth, … (memory bounded).
#[derive(Default)]
struct PlotSegments {
    kept: Vec<Segment>,
    stride: usize,
    seen: usize,
}

impl PlotSegments {
    /// The most segments kept (16384 × 40 bytes).
    const CAP: usize = 1 << 14;

    fn add(&mut self, segs: &[Segment]) {
        self.stride = self.stride.max(1);
        for s in segs {
            if self.seen.is_multiple_of(self.stride) {
                self.kept.push(*s);
                if self.kept.len() >= Self::CAP {
                    self.kept = self.kept.iter().copied().step_by(2).collect();
                    self.stride *= 2;
                }
            }
            self.seen += 1;
        }
    }
}

fn passes(p: &str) -> String {
    if p == "1" {
        "1 pass".to_string()
    } else {
        format!("{p} passes")
    }
}

/// A stage label (`despike:hampel:15:4.5`, as `Pipeline::labels` writes
/// it) in words: the demo's and the report's one line per stage.
pub(crate) fn explain_stage(label: &str) -> String {
    let f: Vec<&str> = label.split(':').collect();
    match f.as_slice() {
        ["despike", "hampel", w, t, ..] => format!(
            "Hampel filter: a sample more than {t} robust sigma (1.4826 x MAD) from the median of the {w} samples around it is an outlier, replaced by that median"
        ),
        ["detrend", "segmented", n] => format!(
            "average-point trend per {n}-sample segment (paper eq. 6): slope K = (P2 - P1)/(n/2) from the two half-segment means, removed about each segment's centre"
        ),
        ["detrend", "classic", ..] => "average-point trend over the whole record (paper eq. 6)".to_string(),
        ["detrend", "lsq", n] => format!("least-squares line per {n}-sample segment"),
        ["smooth", "sg5", p] => format!(
            "five-point quadratic smoother (paper eqs. 7-11, Savitzky-Golay 5/2), {}",
            passes(p)
        ),
        ["smooth", "sg", w, o, p] => format!(
            "Savitzky-Golay smoother, window {w}, order {o}, {}",
            passes(p)
        ),
        _ => String::new(),
    }
}

/// Rows per thread's share below which CSV rows are formatted on one
/// thread.
const FORMAT_PIECE_ROWS: usize = 4096;

/// The CSV rows of `rows` (with their timestamps): appended to `buf`
/// (`false`), or, when there are many, formatted in `pieces` on rayon's
/// threads (`true`: the text is `pieces` in order, `buf` untouched), since
/// shortest round-trip formatting is most of the cost of a CSV output.
/// `pieces` are reused buffers.
fn format_rows(
    cols: &Columns,
    t: Option<&[f64]>,
    pieces: &mut Vec<TextPiece>,
    buf: &mut Vec<u8>,
) -> bool {
    let n = cols.len();
    let threads = rayon::current_num_threads();
    if n < 2 * FORMAT_PIECE_ROWS || threads < 2 {
        let at = buf.len();
        let end = append_rows(buf, at, cols, t, 0..n);
        buf.truncate(end);
        return false;
    }
    let k = (n / FORMAT_PIECE_ROWS).clamp(2, 4 * threads);
    let per = n.div_ceil(k);
    pieces.resize_with(k, TextPiece::default);
    use rayon::prelude::*;
    pieces.par_iter_mut().enumerate().for_each(|(p, out)| {
        // (its room grown by `append_rows` as the rows need)
        let end = append_rows(
            out.room(0),
            0,
            cols,
            t,
            (p * per).min(n)..((p + 1) * per).min(n),
        );
        out.set_len(end);
    });
    true
}

/// Append `values` as little-endian f64 bytes (the `f64le` output).
fn push_f64le(buf: &mut Vec<u8>, values: &[f64]) {
    let at = buf.len();
    buf.resize(at + 8 * values.len(), 0);
    for (d, v) in buf[at..].chunks_exact_mut(8).zip(values) {
        d.copy_from_slice(&v.to_le_bytes());
    }
}

/// The most bytes [`put_row`] writes.
const ROW_TEXT_MAX: usize = INDEX_DIGITS + 6 * fogkit::io::write::FIELD_TEXT_MAX + 3;

/// Rows [`append_rows`] makes room for at a time.
const ROW_RUN: usize = 256;

/// Write the CSV rows `range` of `cols` (with their timestamps) into
/// `text` from byte `at` on; the end of the text. Each row is written in
/// place ([`put_row`]): no copy of a row, whose bytes the conversions have
/// just stored one by one (a copy would wait for them). `text` is grown
/// with zeros, [`ROW_RUN`] rows at their longest at a time, only where it
/// is too short; the bytes after the end of the text are left as they
/// are (a reused buffer is not zeroed again).
fn append_rows(
    text: &mut Vec<u8>,
    mut at: usize,
    cols: &Columns,
    t: Option<&[f64]>,
    range: std::ops::Range<usize>,
) -> usize {
    let mut places = Default::default();
    let mut index = IndexDigits::new(cols.first_index + range.start as u64);
    let mut j = range.start;
    while j < range.end {
        let run = (range.end - j).min(ROW_RUN);
        let need = at + run * ROW_TEXT_MAX;
        if text.len() < need {
            text.resize(need, 0);
        }
        for j in j..j + run {
            at += put_row(
                &mut text[at..],
                &index,
                &cols.row(j),
                t.map(|t| t[j]),
                &mut places,
            );
            index.next();
        }
        j += run;
    }
    at
}

/// One CSV row at the start of `b` (at least [`ROW_TEXT_MAX`] bytes); its
/// length. The numbers as [`fogkit::io::write::push_f64`] writes them,
/// without a temporary per number: the index from its digits (`index`,
/// counted up from row to row), the read columns (`t`, `raw`) by
/// `put_decimal`'s rule (readings have few digits), `despiked` as `raw`'s
/// text where it is the same value (all but the outliers), the computed
/// columns by `put_f64`'s. All of them are converted first and placed
/// after ([`Slot`]). `places` carries the decimal places of `t` and `raw`
/// from row to row.
fn put_row(
    b: &mut [u8],
    index: &IndexDigits,
    r: &Row,
    t: Option<f64>,
    places: &mut [DecimalPlaces; 2],
) -> usize {
    let b = &mut b[..ROW_TEXT_MAX];
    let [t_places, raw_places] = places;
    let mut slots = [(); 6].map(|()| Slot::new());
    let [s_t, s_raw, s_desp, s_trend, s_det, s_comp] = &mut slots;
    let t = t.map(|t| s_t.decimal(t, t_places));
    let raw = s_raw.decimal(r.raw, raw_places);
    let despiked = if r.despiked.to_bits() == r.raw.to_bits() {
        raw
    } else {
        s_desp.decimal(r.despiked, raw_places)
    };
    let computed = [
        s_trend.f64(r.trend),
        s_det.f64(r.detrended),
        s_comp.f64(r.compensated),
    ];
    let mut n = index.put(b);
    for v in t.into_iter().chain([raw, despiked]).chain(computed) {
        b[n] = b',';
        n += 1 + v.put(&mut b[n + 1..]);
    }
    b[n] = b',';
    b[n + 1] = if r.outlier { b'1' } else { b'0' };
    b[n + 2] = b'\n';
    n + 3
}

/// `--plot DIR`: a directory; a name ending in `.png` or `.svg` is a
/// mistake for `allan --plot FILE` and refused before any work.
fn check_plot_dir(dir: &std::path::Path) -> CliResult<output::OutDir> {
    let ext = dir
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if matches!(ext.as_deref(), Some("png" | "svg")) && !dir.is_dir() {
        return Err(CliError::input(format!(
            "{}: --plot takes a directory (the figures fig1_raw … fig4_overlay are written into it as .png and .svg), not a file name ending in .{}",
            dir.display(),
            ext.unwrap_or_default()
        )));
    }
    output::OutDir::check(dir)
}

/// Samples the stages' thread pushes through the pipeline at a time (a
/// read chunk in pieces): the rows of three such batches are in flight.
const STAGE_ROWS: usize = 1 << 15;

/// One batch of rows from the stages' thread.
struct Batch {
    cols: Columns,
    /// The rows' timestamps (with a time column).
    t: Vec<f64>,
    /// Under `--follow`: the detrend segments completed with these rows.
    segments: Vec<fogkit::detrend::Segment>,
    /// The last batch (the stages' tails).
    end: bool,
}

/// The stages on their own thread ("fogkit-stages"): it takes the
/// recording's chunks as the reading thread delivers them, runs the
/// pipeline over each and hands the rows over in order (two batches
/// ahead at most), errors in their place; the command's thread keeps
/// the statistics and the writing, so the three overlap. The rows are
/// those of the pipeline run in turn (the same `push`/`finish` calls on
/// the same chunks).
struct Staged {
    rx: std::sync::mpsc::Receiver<CliResult<Batch>>,
    /// Row buffers handed back for reuse.
    back: std::sync::mpsc::Sender<Columns>,
    thread: Option<std::thread::JoinHandle<(Opened, Pipeline)>>,
}

impl Staged {
    fn spawn(mut opened: Opened, mut pipeline: Pipeline, has_time: bool, follow: bool) -> Self {
        let (tx, rx) = std::sync::mpsc::sync_channel::<CliResult<Batch>>(1);
        let (back, returned) = std::sync::mpsc::channel::<Columns>();
        // the row buffers in flight: one being filled, one in the channel,
        // one being written (memory does not grow with the record)
        for _ in 0..3 {
            let _ = back.send(Columns::default());
        }
        let thread = std::thread::Builder::new()
            .name("fogkit-stages".into())
            .spawn(move || {
                let mut times = std::collections::VecDeque::<f64>::new();
                let (mut vals, mut tbuf) = (Vec::new(), Vec::new());
                // one batch: `piece` pushed (None: the stages' tails); false
                // when the command has stopped (a closed channel: an error)
                let mut emit =
                    |piece: Option<&[f64]>, times: &mut std::collections::VecDeque<f64>| {
                        let Ok(mut cols) = returned.recv() else {
                            return false;
                        };
                        cols.clear();
                        match piece {
                            Some(p) => pipeline.push_columns(p, &mut cols),
                            None => pipeline.finish_columns(&mut cols),
                        }
                        // the timestamps of these rows, in order
                        let t = if has_time {
                            times.drain(..cols.len().min(times.len())).collect()
                        } else {
                            Vec::new()
                        };
                        let segments = if follow {
                            pipeline.take_segments()
                        } else {
                            Vec::new()
                        };
                        let end = piece.is_none();
                        tx.send(Ok(Batch {
                            cols,
                            t,
                            segments,
                            end,
                        }))
                        .is_ok()
                    };
                loop {
                    match opened.read_chunk(&mut vals, &mut tbuf) {
                        Err(e) => {
                            let _ = tx.send(Err(e));
                            break;
                        }
                        Ok(0) => {
                            emit(None, &mut times);
                            break;
                        }
                        Ok(_) => {
                            times.extend(tbuf.iter().copied());
                            // in pieces of STAGE_ROWS (the stages give the
                            // same rows for any split of their input)
                            if !vals.chunks(STAGE_ROWS).all(|p| emit(Some(p), &mut times)) {
                                break;
                            }
                        }
                    }
                }
                (opened, pipeline)
            })
            .expect("the stages' thread starts");
        Staged {
            rx,
            back,
            thread: Some(thread),
        }
    }

    /// The next batch, in order.
    fn next(&mut self) -> CliResult<Batch> {
        match self.rx.recv() {
            Ok(b) => b,
            // the thread ended without a word: it panicked; so does this
            Err(_) => match self.thread.take().map(std::thread::JoinHandle::join) {
                Some(Err(panic)) => std::panic::resume_unwind(panic),
                _ => unreachable!("the stages' thread ends with a message"),
            },
        }
    }

    /// Hand a batch's row buffer back for reuse.
    fn recycle(&self, b: Batch) {
        let _ = self.back.send(b.cols);
    }

    /// After the last batch: the recording and the pipeline back.
    fn join(mut self) -> (Opened, Pipeline) {
        match self.thread.take().map(std::thread::JoinHandle::join) {
            Some(Ok(x)) => x,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            None => unreachable!("joined once"),
        }
    }
}

#[cfg(test)]
mod format_tests {
    use super::*;

    fn columns_of(rows: &[Row]) -> Columns {
        let mut c = Columns {
            first_index: rows[0].index,
            ..Columns::default()
        };
        for r in rows {
            c.raw.push(r.raw);
            c.despiked.push(r.despiked);
            c.outlier.push(r.outlier);
            c.trend.push(r.trend);
            c.detrended.push(r.detrended);
            c.compensated.push(r.compensated);
        }
        c
    }

    /// The rows formatted in pieces on several threads are byte for byte
    /// the rows formatted one after another, with and without times, and
    /// those are the rows as `push_f64` writes each number (read columns
    /// of short decimals and of full precision, despiked values equal to
    /// the raw ones and not).
    #[test]
    fn pieces_join_to_the_serial_text() {
        let rows: Vec<Row> = (0..20_011u64)
            .map(|i| {
                let x = (i as f64 * 0.731).sin() * 1e3 + 1.0 / (i as f64 + 3.0);
                let raw = if i % 3 == 0 {
                    (i % 1000) as f64 / 100.0 - 3.0
                } else {
                    x
                };
                Row {
                    index: i,
                    raw,
                    despiked: if i % 5 == 0 { x.round() } else { raw },
                    outlier: i % 97 == 0,
                    trend: x * 1e-7,
                    detrended: x - 0.5,
                    compensated: x / 3.0,
                }
            })
            .collect();
        let t: Vec<f64> = (0..rows.len()).map(|i| i as f64 * 0.01).collect();
        for times in [None, Some(&t[..])] {
            let mut serial = Vec::new();
            let mut places = Default::default();
            for (j, r) in rows.iter().enumerate() {
                let mut b = [0u8; ROW_TEXT_MAX];
                let index = IndexDigits::new(r.index);
                let n = put_row(&mut b, &index, r, times.map(|t| t[j]), &mut places);
                serial.extend_from_slice(&b[..n]);
            }
            let mut want = Vec::new();
            for (j, r) in rows.iter().enumerate() {
                use fogkit::io::write::{push_f64, push_u64};
                push_u64(&mut want, r.index);
                let t = times.map(|t| t[j]);
                for v in t
                    .iter()
                    .chain(&[r.raw, r.despiked, r.trend, r.detrended, r.compensated])
                {
                    want.push(b',');
                    push_f64(&mut want, *v);
                }
                want.extend_from_slice(if r.outlier { b",1\n" } else { b",0\n" });
            }
            assert_eq!(
                String::from_utf8_lossy(&serial),
                String::from_utf8_lossy(&want)
            );
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(3)
                .build()
                .unwrap();
            let mut pieces = Vec::new();
            let mut buf = b"head\n".to_vec();
            let cols = columns_of(&rows);
            let in_pieces = pool.install(|| format_rows(&cols, times, &mut pieces, &mut buf));
            assert!(in_pieces && pieces.len() > 1, "formatted in pieces");
            assert_eq!(buf, b"head\n", "buf untouched");
            let joined = |pieces: &[TextPiece]| -> Vec<u8> {
                pieces.iter().flat_map(TextPiece::bytes).copied().collect()
            };
            assert_eq!(joined(&pieces), serial);
            // the same buffers again, for shorter rows whose index passes
            // 99999 → 100000 inside a piece: the old text after each
            // piece's end is not part of it
            let short: Vec<Row> = rows[..9001]
                .iter()
                .map(|r| Row {
                    index: r.index + 99_990,
                    raw: 1.0,
                    despiked: 1.0,
                    trend: 0.5,
                    detrended: 0.5,
                    compensated: 0.25,
                    ..*r
                })
                .collect();
            let mut want_short = Vec::new();
            for (j, r) in short.iter().enumerate() {
                want_short.extend_from_slice(format!("{}", r.index).as_bytes());
                if let Some(t) = times {
                    want_short.push(b',');
                    fogkit::io::write::push_f64(&mut want_short, t[j]);
                }
                let o = if r.outlier { 1 } else { 0 };
                want_short.extend_from_slice(format!(",1,1,0.5,0.5,0.25,{o}\n").as_bytes());
            }
            let in_pieces =
                pool.install(|| format_rows(&columns_of(&short), times, &mut pieces, &mut buf));
            assert!(in_pieces && pieces.len() > 1, "formatted in pieces");
            assert_eq!(
                String::from_utf8_lossy(&joined(&pieces)),
                String::from_utf8_lossy(&want_short)
            );
            // few rows: into buf, on this thread
            let mut small = Vec::new();
            assert!(!format_rows(
                &columns_of(&rows[..100]),
                times,
                &mut pieces,
                &mut small
            ));
            let end = serial
                .iter()
                .enumerate()
                .filter(|(_, &b)| b == b'\n')
                .nth(99)
                .unwrap()
                .0;
            assert_eq!(small, &serial[..=end]);
        }
    }
}
