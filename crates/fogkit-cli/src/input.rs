//! The flags of CLI.md "Reading a recording", shared by every command that
//! reads one, and an opened recording with its progress bar.

use crate::error::{CliError, CliResult};
use fogkit::bigbuf::F64Vec;
use fogkit::frames::FrameStats;
use fogkit::io::{
    ColumnSel, Format, Missing, ReadFlags, ReadOptions, ReadSummary, RecordingReader,
};
use fogkit::units::RateUnit;
use indicatif::ProgressBar;
use std::path::PathBuf;

/// How to read the input recording.
#[derive(clap::Args, Debug, Clone)]
pub struct InputArgs {
    /// Input recording (`-`: standard input).
    #[arg(value_name = "INPUT")]
    pub input: PathBuf,
    /// Input format: csv, tsv (whitespace), or binary f64le|f32le|i32le|i16le|f64be|f32be|i32be|i16be
    /// (default: by extension: .csv csv; .tsv .txt .dat tsv; .f64 .f32 .i32 .i16 little-endian
    /// binary of that type; anything else and standard input csv).
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<Format>,
    /// Field delimiter of text input: one character, e.g. ';' (the CSV a European Excel
    /// writes) or `tab` (default: ',' for csv, runs of blanks for tsv). Not a letter, digit,
    /// '.', '+', '-', '"', '#' or space.
    #[arg(long, value_name = "C")]
    pub delimiter: Option<String>,
    /// Read numbers written with a decimal comma: `0,5` is 0.5 (a point still reads as a
    /// decimal point). Needs a delimiter other than ',' (e.g. --delimiter ';') or tsv input.
    #[arg(long)]
    pub decimal_comma: bool,
    /// The rate column: a header name or a 1-based index (default `rate`, or the only column).
    #[arg(long, value_name = "NAME|N")]
    pub column: Option<ColumnSel>,
    /// Timestamp column (default: the first of `t`, `time`, `timestamp`, `t_s` in the header;
    /// `Time`, `TIMESTAMP` match too, `T` does not); `none` ignores it.
    #[arg(long, value_name = "NAME")]
    pub time_column: Option<String>,
    /// Unit of the timestamps, converted to seconds [default: s]. A median interval of 10 s
    /// or more, or below 1 us, gets a warning naming the unit to try.
    #[arg(long, value_name = "s|ms|us|ns")]
    pub time_unit: Option<String>,
    /// Sample rate, Hz: needed without a time column. With one it must agree with the
    /// time column's nominal (median) interval within 1 % (else an error) and is then the
    /// rate used.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub sample_rate: Option<f64>,
    /// Unit of the rate column.
    #[arg(long, value_name = "lsb|deg/s|deg/h|rad/s", default_value = "lsb")]
    pub unit: RateUnit,
    /// Scale factor D for `lsb` input, LSB per deg/s (the paper's gyro: 34000).
    #[arg(long, value_name = "LSB_PER_DEG_S", allow_negative_numbers = true)]
    pub scale: Option<f64>,
    /// Missing values (empty cells, NaN, inf, and the words NA, N/A, #N/A, NULL in any case):
    /// an error by default, naming the first; or skip or interpolate them (counted).
    #[arg(long, value_name = "skip|interpolate")]
    pub missing: Option<Missing>,
    /// Read serial frames instead of a recording: kvh1750, dsp3000, or a SPEC.toml file
    /// (see `fogkit decode --help`). --column picks the frame's field (default: kvh1750
    /// gyro_z, dsp3000 rate, a spec its `default` or first field); --sample-rate is needed
    /// unless the spec gives `sample_rate`. Not with --format.
    #[arg(long, value_name = "kvh1750|dsp3000|SPEC.toml")]
    pub frame: Option<String>,
    /// Read the content from this file instead, still named `input` (the
    /// demo's recording before it is renamed into place).
    #[arg(skip)]
    pub read_from: Option<PathBuf>,
}

impl InputArgs {
    /// The reader options these flags give ([`fogkit::io::ReadFlags`]).
    pub fn read_options(&self) -> CliResult<ReadOptions> {
        self.flags().read_options().map_err(CliError::input)
    }

    /// The flags as the library checks them.
    pub fn flags(&self) -> ReadFlags {
        ReadFlags {
            path: self.path(),
            format: self.format,
            delimiter: self.delimiter.clone(),
            decimal_comma: self.decimal_comma,
            column: self.column.clone(),
            time_column: self.time_column.clone(),
            time_unit: self.time_unit.clone(),
            sample_rate: self.sample_rate,
            missing: self.missing,
            frame: self.frame.clone(),
        }
    }

    /// The rate unit, with the scale factor for `lsb`.
    pub fn rate_unit(&self) -> CliResult<RateUnit> {
        fogkit::io::rate_unit(self.unit, self.scale).map_err(CliError::input)
    }

    /// The input path as text (`-` for standard input).
    pub fn path(&self) -> String {
        self.input.to_string_lossy().into_owned()
    }
}

/// The reader type: a file or standard input, movable to the reading
/// thread.
type Reader = RecordingReader<Box<dyn std::io::Read + Send>>;

/// One chunk read ahead by the reading thread, with the reader's state
/// after it.
struct Ahead {
    n: usize,
    values: Vec<f64>,
    times: Vec<f64>,
    extras: Vec<Vec<f64>>,
    summary: ReadSummary,
    bytes_read: u64,
    estimated: Option<u64>,
    frames: Option<FrameStats>,
}

/// Where the chunks come from.
enum Source {
    /// Not reading yet (columns may still be added).
    Ready(Box<Reader>),
    /// The reader runs one or two chunks ahead on its own thread (reading
    /// and parsing overlap the command's work on the chunks before), in
    /// order, errors included, so the command sees what it would see
    /// reading in turn.
    Running {
        rx: std::sync::mpsc::Receiver<Result<Ahead, fogkit::io::ReadError>>,
        thread: Option<std::thread::JoinHandle<()>>,
        done: bool,
    },
}

/// An open recording: the reader, its unit and a progress bar.
pub struct Opened {
    source: Source,
    unit: RateUnit,
    given_rate: Option<f64>,
    pb: ProgressBar,
    /// The input's size in bytes, when it is a file.
    total: Option<u64>,
    name: String,
    columns: Vec<String>,
    format: Format,
    has_time: bool,
    /// The reader's summary as of the last chunk delivered.
    summary: ReadSummary,
    estimated: Option<u64>,
    /// The added columns' values delivered so far.
    extras: Vec<Vec<f64>>,
    /// Under `--follow`: the bytes dropped at a stop.
    dropped: Option<std::sync::Arc<std::sync::atomic::AtomicU64>>,
    /// Serial frames: the decoder's name and counts as of the last chunk.
    frames: Option<(String, FrameStats)>,
}

/// Samples per read.
pub const CHUNK: usize = fogkit::io::READ_CHUNK;

/// Chunks the reading thread may hold ready.
const AHEAD_CHUNKS: usize = 2;

/// What [`Opened::read_all_with`] reads a record into: `Vec<f64>`, or
/// [`F64Vec`] (the same operations; a long record on huge pages, a
/// quarter of the page faults' time).
pub trait Values: Default + std::ops::Deref<Target = [f64]> {
    /// Room for `n` more values exactly; false where there is no memory.
    fn reserve_exact(&mut self, n: usize) -> bool;
    /// Room for `n` more values (amortised growth); false where there is
    /// no memory.
    fn reserve(&mut self, n: usize) -> bool;
    /// Appends `v` (room reserved).
    fn extend_from_slice(&mut self, v: &[f64]);
    /// Values held without growing.
    fn capacity(&self) -> usize;
    /// Fault in the room reserved, in parallel, where that is cheaper than
    /// the reader's writes faulting it page by page ([`F64Vec::prefault`]).
    fn prefault(&mut self) {}
}

impl Values for Vec<f64> {
    fn reserve_exact(&mut self, n: usize) -> bool {
        self.try_reserve_exact(n).is_ok()
    }
    fn reserve(&mut self, n: usize) -> bool {
        self.try_reserve(n).is_ok()
    }
    fn extend_from_slice(&mut self, v: &[f64]) {
        Vec::extend_from_slice(self, v)
    }
    fn capacity(&self) -> usize {
        Vec::capacity(self)
    }
}

impl Values for F64Vec {
    fn reserve_exact(&mut self, n: usize) -> bool {
        self.try_reserve_exact(n).is_ok()
    }
    fn reserve(&mut self, n: usize) -> bool {
        self.try_reserve(n).is_ok()
    }
    fn extend_from_slice(&mut self, v: &[f64]) {
        F64Vec::extend_from_slice(self, v)
    }
    fn capacity(&self) -> usize {
        F64Vec::capacity(self)
    }
    fn prefault(&mut self) {
        F64Vec::prefault(self)
    }
}

impl Opened {
    /// Open the recording the flags name.
    pub fn open(args: &InputArgs, quiet: bool) -> CliResult<Self> {
        // bad flags are reported before the file is looked at
        args.read_options()?;
        args.rate_unit()?;
        let path = args.path();
        let reader: Box<dyn std::io::Read + Send> = if path == "-" {
            Box::new(std::io::stdin())
        } else {
            Box::new(
                std::fs::File::open(args.read_from.as_ref().unwrap_or(&args.input))
                    .map_err(|e| CliError::input(format!("{path}: cannot open: {e}")))?,
            )
        };
        let total = if path == "-" {
            None
        } else {
            std::fs::metadata(args.read_from.as_ref().unwrap_or(&args.input))
                .ok()
                .map(|m| m.len())
        };
        Self::build(args, reader, total, quiet, false)
    }

    /// Open the recording to follow it ([`crate::follow`]): a regular file
    /// (named, or on standard input) from its beginning, waiting at its
    /// end for more; a pipe until its writer closes it; either until
    /// `stop`. Every chunk holds the rows complete when it was read: a
    /// row waits only for its own newline. Opening waits for the header
    /// and the first row. No progress bar (there is no known end).
    pub fn open_follow(args: &InputArgs, stop: &crate::cleanup::Stop) -> CliResult<Self> {
        args.read_options()?;
        args.rate_unit()?;
        let path = args.path();
        let file = if path == "-" {
            crate::follow::stdin_file()
        } else {
            std::fs::File::open(args.read_from.as_ref().unwrap_or(&args.input))
        }
        .map_err(|e| CliError::input(format!("{path}: cannot open: {e}")))?;
        let feed = crate::follow::Feed::spawn(file, stop)
            .map_err(|e| CliError::input(format!("{path}: cannot read: {e}")))?;
        let format = args
            .format
            .unwrap_or_else(|| Format::from_path(&args.path()));
        let cut = match format {
            // frames resynchronise on their own: any byte boundary will do
            _ if args.frame.is_some() => crate::follow::Cut::Element(1),
            Format::Binary(b) => crate::follow::Cut::Element(b.size()),
            Format::Csv | Format::Tsv | Format::Frames => crate::follow::Cut::Line,
        };
        let follow = crate::follow::FollowRead::new(feed, cut);
        let switch = follow.pause_switch();
        let dropped = follow.dropped();
        let mut o = Self::build(args, Box::new(follow), None, true, true)?;
        switch.store(true, std::sync::atomic::Ordering::Relaxed);
        o.dropped = Some(dropped);
        Ok(o)
    }

    /// Under `--follow`, the bytes of an incomplete last line (or
    /// element) dropped at a stop; once the input has ended.
    pub fn dropped_at_stop(&self) -> u64 {
        self.dropped
            .as_ref()
            .map_or(0, |d| d.load(std::sync::atomic::Ordering::Relaxed))
    }

    fn build(
        args: &InputArgs,
        reader: Box<dyn std::io::Read + Send>,
        total: Option<u64>,
        quiet: bool,
        pausable: bool,
    ) -> CliResult<Self> {
        let opts = args.read_options()?;
        let unit = args.rate_unit()?;
        let path = args.path();
        let name = if path == "-" {
            fogkit::io::STDIN_NAME.to_string()
        } else {
            path.clone()
        };
        let mut frames = None;
        let mut reader = match &args.frame {
            Some(f) => {
                let d = fogkit::frames::decoder(f).map_err(CliError::input)?;
                let label = d.name().to_string();
                let r = RecordingReader::from_frames(reader, &name, d, &opts)
                    .map_err(CliError::input)?;
                frames = Some((label, r.frame_stats().cloned().unwrap_or_default()));
                r
            }
            None => RecordingReader::new(reader, &name, &opts).map_err(CliError::input)?,
        };
        let given_rate = args.sample_rate.or(reader.frame_rate_hz());
        if let (Some(f), None) = (&args.frame, given_rate) {
            return Err(CliError::input(format!(
                "{name}: --frame {}: serial frames carry no time: give --sample-rate HZ (the frame rate)",
                fogkit::io::escape_input(f)
            )));
        }
        reader.set_pausable(pausable);
        // a bar only for inputs that take more than about a second to read
        let big = total.is_some_and(|t| t > 64 << 20);
        let pb = crate::progress::bytes_bar(total, "reading", quiet || !big);
        Ok(Opened {
            unit,
            given_rate,
            frames,
            pb,
            total,
            name: reader.file().to_string(),
            columns: reader.columns().to_vec(),
            format: reader.format(),
            has_time: reader.has_time(),
            summary: reader.summary().clone(),
            estimated: None,
            extras: Vec::new(),
            dropped: None,
            source: Source::Ready(Box::new(reader)),
        })
    }

    /// Start the reading thread (at the first read).
    fn start(&mut self) {
        let Source::Ready(_) = &self.source else {
            return;
        };
        let (tx, rx) = std::sync::mpsc::sync_channel(AHEAD_CHUNKS);
        let placeholder = Source::Running {
            rx,
            thread: None,
            done: false,
        };
        let Source::Ready(mut reader) = std::mem::replace(&mut self.source, placeholder) else {
            unreachable!("checked above");
        };
        let thread = std::thread::Builder::new()
            .name("fogkit-read".into())
            .spawn(move || loop {
                let (mut v, mut t) = (Vec::with_capacity(CHUNK), Vec::new());
                match reader.read_chunk(&mut v, &mut t, CHUNK) {
                    // a pause with no complete row: the next read waits
                    Ok(0) if reader.paused() => {}
                    Ok(n) => {
                        let a = Ahead {
                            n,
                            values: v,
                            times: t,
                            extras: reader.take_columns(),
                            summary: reader.summary().clone(),
                            bytes_read: reader.bytes_read(),
                            estimated: reader.estimated_samples(),
                            frames: reader.frame_stats().cloned(),
                        };
                        // a closed channel: the command stopped reading
                        if tx.send(Ok(a)).is_err() || n == 0 {
                            return;
                        }
                    }
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        return;
                    }
                }
            })
            .expect("the reading thread starts");
        if let Source::Running { thread: slot, .. } = &mut self.source {
            *slot = Some(thread);
        }
    }

    /// Read the next chunk into `values` (and `times` with a time column);
    /// 0 at the end of input.
    pub fn read_chunk(&mut self, values: &mut Vec<f64>, times: &mut Vec<f64>) -> CliResult<usize> {
        self.start();
        let Source::Running { rx, thread, done } = &mut self.source else {
            unreachable!("started");
        };
        values.clear();
        times.clear();
        if *done {
            return Ok(0);
        }
        match rx.recv() {
            Ok(Ok(a)) => {
                *values = a.values;
                *times = a.times;
                self.extras.resize_with(a.extras.len(), Vec::new);
                for (o, e) in self.extras.iter_mut().zip(&a.extras) {
                    o.extend_from_slice(e);
                }
                self.summary = a.summary;
                if let (Some((_, s)), Some(f)) = (self.frames.as_mut(), a.frames) {
                    *s = f;
                }
                self.estimated = a.estimated;
                self.pb.set_position(a.bytes_read);
                *done = a.n == 0;
                Ok(a.n)
            }
            Ok(Err(e)) => {
                *done = true;
                self.pb.finish_and_clear();
                Err(CliError::input(e))
            }
            Err(_) => {
                // the thread ended without a word: it panicked; so does this
                *done = true;
                match thread.take().map(std::thread::JoinHandle::join) {
                    Some(Err(panic)) => std::panic::resume_unwind(panic),
                    _ => unreachable!("the reading thread ends with a message"),
                }
            }
        }
    }

    /// Read the whole recording (values, and times if any).
    ///
    /// The buffers are allocated fallibly: a record that does not fit in
    /// memory is an input error naming the file, the samples and the bytes
    /// needed ([`ReadError::OutOfMemory`](fogkit::io::ReadError::OutOfMemory)),
    /// not an abort.
    pub fn read_all(&mut self) -> CliResult<(Vec<f64>, Option<Vec<f64>>)> {
        self.read_all_with(|_| {})
    }

    /// [`Opened::read_all`] into `V` (a vector, or an [`F64Vec`] on huge
    /// pages, as `allan` reads), calling `each(values)` with the values read
    /// so far after every chunk (the newest still in cache).
    pub fn read_all_with<V: Values>(
        &mut self,
        mut each: impl FnMut(&[f64]),
    ) -> CliResult<(V, Option<Vec<f64>>)> {
        let has_time = self.has_time();
        let oom = |this: &Self, samples: u64, exact: bool| {
            this.pb.finish_and_clear();
            CliError::input(fogkit::io::ReadError::OutOfMemory {
                file: this.name(),
                samples,
                bytes: samples.saturating_mul(if has_time { 16 } else { 8 }),
                exact,
            })
        };
        // binary input: the exact count is known, so the record is held once
        // (no doubling growth), with one spare point (`allan` integrates a
        // rate record into its n + 1 phase points in this buffer)
        let mut values = V::default();
        if let (Format::Binary(b), Some(t)) = (self.format, self.total) {
            let n = t / b.size() as u64;
            if !values.reserve_exact(usize::try_from(n).unwrap_or(usize::MAX).saturating_add(1)) {
                return Err(oom(self, n, true));
            }
            values.prefault();
        }
        let mut times = Vec::new();
        let mut v = Vec::with_capacity(CHUNK);
        let mut t = Vec::with_capacity(CHUNK);
        let mut first = true;
        while self.read_chunk(&mut v, &mut t)? > 0 {
            if first {
                // text of known size: reserve for the rows the first chunk
                // says there are (less copying and fewer page faults than
                // growing by doubling); a wrong guess only costs growth
                first = false;
                if let (Some(est), 0) = (self.estimated, values.capacity()) {
                    let est = (est as f64 * 1.02) as usize;
                    let _ = values.reserve_exact(est);
                    if has_time {
                        let _ = times.try_reserve_exact(est);
                    }
                }
            }
            let need = (values.len() + v.len()) as u64;
            if !values.reserve(v.len()) || times.try_reserve(t.len()).is_err() {
                return Err(oom(self, need, false));
            }
            values.extend_from_slice(&v);
            times.extend_from_slice(&t);
            each(&values);
        }
        Ok((values, has_time.then_some(times)))
    }

    /// Read the column `name` too, in the same pass (see
    /// [`RecordingReader::add_column`]); before reading.
    pub fn add_column(&mut self, name: &str) -> CliResult {
        match &mut self.source {
            Source::Ready(r) => r
                .add_column(&fogkit::io::ColumnSel::Name(name.to_string()))
                .map_err(CliError::input),
            Source::Running { .. } => Err(CliError::input(format!(
                "{}: internal: column {name} added after reading started",
                self.name
            ))),
        }
    }

    /// The added columns' values, one per sample (NaN for an empty cell).
    pub fn take_columns(&mut self) -> Vec<Vec<f64>> {
        std::mem::take(&mut self.extras)
    }

    /// The recording's column names (text with a header).
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The input's format (as given or detected).
    pub fn format(&self) -> Format {
        self.format
    }

    /// Whether the recording has a time column.
    pub fn has_time(&self) -> bool {
        self.has_time
    }

    /// The input's name for messages (`<stdin>` for standard input).
    pub fn name(&self) -> String {
        self.name.clone()
    }

    /// The rate unit.
    pub fn unit(&self) -> RateUnit {
        self.unit
    }

    /// The unit's label for columns and axes, e.g. `LSB`.
    pub fn unit_label(&self) -> String {
        self.unit.to_string()
    }

    /// The sample rate, Hz: as given (the reader has checked it against a
    /// time column), else the time column's
    /// ([`fogkit::io::ReadSummary::time_rate_hz`]: from its nominal
    /// interval, which gaps do not change), complete once the whole input
    /// is read.
    pub fn sample_rate(&self) -> Option<f64> {
        self.given_rate.or_else(|| self.summary.time_rate_hz())
    }

    /// The reader's summary as of the last chunk delivered.
    pub fn summary(&self) -> &fogkit::io::ReadSummary {
        &self.summary
    }

    /// End of reading: clear the bar, print the summary's notes (skipped or
    /// interpolated values, gaps) to standard error, and return them as JSON.
    pub fn finish(&self) -> serde_json::Value {
        self.finish_with(true)
    }

    /// [`Opened::finish`], printing the notes only with `print` (a batch
    /// keeps them in its per-recording JSON instead).
    pub fn finish_with(&self, print: bool) -> serde_json::Value {
        self.pb.finish_and_clear();
        let s = &self.summary;
        let notes = s.notes();
        let warnings: Vec<String> = s.time_unit_warning().into_iter().collect();
        if print {
            for n in &notes {
                eprintln!("note: {}: {n}", self.name());
            }
            if let Some((label, f)) = &self.frames {
                if f.bytes_skipped > 0 || f.counter_gaps > 0 {
                    eprintln!("note: {}: {label}: {}", self.name(), f.summary());
                }
            }
            for w in &warnings {
                eprintln!("warning: {}: {w}", self.name());
            }
        }
        let frames = self
            .frames
            .as_ref()
            .map(|(label, f)| crate::cmd::decode::stats_json(&self.name(), label, f));
        fogkit::report::read_summary_json(s, frames)
    }
}
