//! [`RecordingReader`]: the rate (and time) series of a recording, read in
//! chunks, with the missing-value and timestamp checks of `CLI.md`.

use std::io::Read;

use super::binary::BinarySource;
use super::error::unit_words;
use super::error::{cell_text, sig};
use super::source::{open_input, DynRead};
use super::text::{text_dialect, HINT_AUTO_TIME};
use super::text::{Block, Cell, Piece, TextRows, Want};
use super::{
    is_time_name, ColumnSel, Format, Location, Missing, ReadError, ReadOptions, TimeColumn,
    TimeUnit, TIME_COLUMN_NAMES,
};
use crate::frames::{FrameDecoder, FrameError, FrameReader, FrameStats};

/// Most raw binary elements decoded at once when they are filtered.
const RAW_CHUNK: usize = 1 << 16;

/// Intervals of a time column whose median is the nominal interval: all of
/// them in a record with at most this many, else the first this many (held
/// until then: memory stays bounded). A nominal interval taken from the
/// first intervals is verified at the end: it must fit (within the gap
/// factor, either way) more than half of all the intervals, else reading
/// fails with [`ReadError::IrregularTime`]. For a regular record the median
/// of any run of intervals is the nominal interval, so the estimate is
/// exact there.
pub const MEDIAN_INTERVALS: usize = 4096;

/// Samples per chunk of [`RecordingReader::read_all`].
const READ_ALL_CHUNK: usize = 1 << 16;

/// The first gap in the timestamps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// Line of the timestamp after the gap.
    pub line: u64,
    /// Timestamp before the gap, s.
    pub from_s: f64,
    /// Timestamp after the gap, s.
    pub to_s: f64,
}

impl Gap {
    /// The interval across the gap, s.
    pub fn interval_s(&self) -> f64 {
        self.to_s - self.from_s
    }
}

/// What reading found, for reports. Counts grow as the reader advances;
/// after the last chunk they describe the whole input.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadSummary {
    /// Samples delivered (after skipping or interpolating).
    pub samples: u64,
    /// Data rows (text) or elements (binary) read, missing ones included.
    pub rows: u64,
    /// Non-finite values dropped ([`Missing::Skip`]).
    pub skipped: u64,
    /// Non-finite values filled ([`Missing::Interpolate`]).
    pub interpolated: u64,
    /// Intervals between timestamps longer than `gap_factor` × nominal.
    pub gaps: u64,
    /// The first of those gaps.
    pub first_gap: Option<Gap>,
    /// The nominal interval used for gap detection, s: 1/sample rate when
    /// given, else the time column's median interval
    /// ([`median_interval_s`](Self::median_interval_s)).
    pub nominal_interval_s: Option<f64>,
    /// The time column's nominal interval, s: the median of its intervals
    /// (of the first [`MEDIAN_INTERVALS`] in a longer record), refined to
    /// the span of those intervals over the nominal intervals in it (see
    /// [`nominal_intervals`](Self::nominal_intervals)), which removes the
    /// rounding error of a difference of decimal timestamps. Known once
    /// that many intervals are read, or at the end of a shorter record.
    pub median_interval_s: Option<f64>,
    /// Nominal intervals between the first and the last timestamp: each
    /// interval counts round(interval / median interval), at least 1, so a
    /// gap left by 100 missing samples counts 101. Without gaps, the number
    /// of intervals.
    pub nominal_intervals: u64,
    /// The factor that defines a gap.
    pub gap_factor: f64,
    /// First timestamp, s (with a time column).
    pub first_time_s: Option<f64>,
    /// Last timestamp, s (with a time column).
    pub last_time_s: Option<f64>,
    /// The unit the timestamps were read in.
    pub time_unit: TimeUnit,
    /// The time column's name, when there is one (for messages).
    pub time_column: Option<String>,
}

/// The shortest plausible sample interval of a gyro recording, s
/// (1 MHz): a median interval below it suggests the timestamps are in a
/// larger unit than the one they are read in
/// ([`ReadSummary::time_unit_warning`]).
pub const MIN_PLAUSIBLE_INTERVAL_S: f64 = 1e-6;

/// The longest plausible sample interval of a gyro recording, s (0.1 Hz):
/// a median interval of this or more suggests the timestamps are in a
/// smaller unit (10 ms timestamps written in ms read as seconds give 10).
pub const MAX_PLAUSIBLE_INTERVAL_S: f64 = 10.0;

impl ReadSummary {
    /// The sample period the time column implies, s: (last − first) /
    /// [`nominal_intervals`](Self::nominal_intervals). For a record without
    /// gaps it is the mean interval; gaps of whole missing samples do not
    /// change it (unlike [`mean_interval_s`](Self::mean_interval_s)), and
    /// it is exact where the median of intervals computed from rounded
    /// decimal timestamps is off by rounding.
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::{ReadOptions, RecordingReader};
    /// // 2 Hz, the samples at 1.5 s and 2 s missing
    /// let data = b"t,rate\n0,1\n0.5,1\n1,1\n2.5,1\n3,1\n";
    /// let rec = RecordingReader::new(&data[..], "x.csv", &ReadOptions::default())?.read_all()?;
    /// assert_eq!(rec.summary.gaps, 1);
    /// assert_eq!(rec.summary.nominal_intervals, 6);
    /// assert_eq!(rec.summary.time_interval_s(), Some(0.5));
    /// assert_eq!(rec.summary.mean_interval_s(), Some(0.75));
    /// # Ok::<(), fogkit::io::ReadError>(())
    /// ```
    pub fn time_interval_s(&self) -> Option<f64> {
        match (self.first_time_s, self.last_time_s) {
            (Some(a), Some(b)) if self.nominal_intervals > 0 => {
                Some((b - a) / self.nominal_intervals as f64)
            }
            _ => None,
        }
    }

    /// The sample rate the time column implies, Hz: 1 /
    /// [`time_interval_s`](Self::time_interval_s), tidied — where a
    /// rate or period with fewer significant digits lies within the
    /// rounding error of the timestamps as binary numbers (a few units in
    /// the last place, relative to the span), that one: so a record at
    /// 100 Hz written with decimal timestamps gives exactly 100 Hz and
    /// τ0 = 0.01 s, while jitter of real clocks is kept.
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::{ReadOptions, RecordingReader};
    /// let mut d = String::from("t,rate\n");
    /// for i in 0..2000 {
    ///     d.push_str(&format!("{},1\n", i as f64 / 100.0));
    /// }
    /// let s = RecordingReader::new(d.as_bytes(), "x.csv", &ReadOptions::default())?
    ///     .read_all()?
    ///     .summary;
    /// assert_eq!(s.time_interval_s(), Some(0.009999999999999998)); // 19.99 / 1999
    /// assert_eq!(s.time_rate_hz(), Some(100.0));
    /// # Ok::<(), fogkit::io::ReadError>(())
    /// ```
    pub fn time_rate_hz(&self) -> Option<f64> {
        let p = self.time_interval_s()?;
        let (a, b) = (self.first_time_s?, self.last_time_s?);
        let eps = 4.0 * f64::EPSILON * (1.0 + (a.abs() + b.abs()) / (b - a));
        let (r, dr) = shortest_within(1.0 / p, eps);
        let (q, dq) = shortest_within(p, eps);
        Some(if dq < dr { 1.0 / q } else { r })
    }

    /// Mean interval between timestamps, s: (last − first)/(rows − 1).
    /// Timestamps of skipped rows count (they are checked like the others).
    /// Gaps lengthen it: the sample period is
    /// [`time_interval_s`](Self::time_interval_s).
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::{ReadOptions, RecordingReader};
    /// let mut r = RecordingReader::new(&b"t,rate\n0,1\n0.5,2\n1,3\n"[..], "x", &ReadOptions::default())?;
    /// let rec = r.read_all()?;
    /// assert_eq!(rec.summary.mean_interval_s(), Some(0.5));
    /// # Ok::<(), fogkit::io::ReadError>(())
    /// ```
    pub fn mean_interval_s(&self) -> Option<f64> {
        match (self.first_time_s, self.last_time_s) {
            (Some(a), Some(b)) if self.rows > 1 => Some((b - a) / (self.rows - 1) as f64),
            _ => None,
        }
    }

    /// A one-line warning when the median interval of the time column is
    /// implausible for a gyro in the unit it was read in: at least
    /// [`MAX_PLAUSIBLE_INTERVAL_S`] or below [`MIN_PLAUSIBLE_INTERVAL_S`].
    /// It names the unit that brings the interval nearest to 10 ms (100 Hz)
    /// among those that make it plausible. `None` when it is plausible (or
    /// there is no time column).
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::{ReadOptions, RecordingReader};
    /// let data = b"t,rate\n0,1\n10,2\n20,3\n"; // ms read as s
    /// let rec = RecordingReader::new(&data[..], "x.csv", &ReadOptions::default())?.read_all()?;
    /// let w = rec.summary.time_unit_warning().unwrap();
    /// assert!(w.contains("--time-unit ms"), "{w}");
    /// # Ok::<(), fogkit::io::ReadError>(())
    /// ```
    pub fn time_unit_warning(&self) -> Option<String> {
        let m = self.median_interval_s?;
        if (MIN_PLAUSIBLE_INTERVAL_S..MAX_PLAUSIBLE_INTERVAL_S).contains(&m) {
            return None;
        }
        let raw = m * self.time_unit.per_second();
        let fits = |u: &TimeUnit| {
            (MIN_PLAUSIBLE_INTERVAL_S..MAX_PLAUSIBLE_INTERVAL_S).contains(&(raw / u.per_second()))
        };
        let best = TimeUnit::ALL.into_iter().filter(fits).min_by(|a, b| {
            let d = |u: &TimeUnit| (raw / u.per_second() / 0.01).log10().abs();
            d(a).total_cmp(&d(b))
        });
        let col = self.time_column.as_deref().unwrap_or("t");
        let what = if m >= MAX_PLAUSIBLE_INTERVAL_S {
            format!("slower than {} Hz", sig6(1.0 / MAX_PLAUSIBLE_INTERVAL_S))
        } else {
            format!("faster than {} MHz", sig6(1e-6 / MIN_PLAUSIBLE_INTERVAL_S))
        };
        let try_unit = match best {
            Some(u) => format!(
                "if the timestamps are in {}, give --time-unit {u}",
                unit_words(u)
            ),
            None => "check the time column's unit (--time-unit s|ms|us|ns)".to_string(),
        };
        Some(format!(
            "time column '{}': the median interval is {} s read as {} ({what}, unlikely \
             for a gyro): {try_unit}",
            super::escape_input(col),
            sig6(m),
            unit_words(self.time_unit)
        ))
    }

    /// One-line notes for a report or standard error, one per thing worth
    /// telling (skipped or interpolated values, gaps); empty when there is
    /// nothing to say.
    pub fn notes(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.skipped > 0 {
            v.push(format!(
                "skipped {} non-finite value{}",
                self.skipped,
                if self.skipped == 1 { "" } else { "s" }
            ));
        }
        if self.interpolated > 0 {
            v.push(format!(
                "interpolated {} non-finite value{}",
                self.interpolated,
                if self.interpolated == 1 { "" } else { "s" }
            ));
        }
        if let (Some(g), Some(nom)) = (self.first_gap, self.nominal_interval_s) {
            v.push(format!(
                "{} gaps in the timestamps (intervals > {} × {} s); \
                 the first at line {}: {} s after t = {} s",
                self.gaps,
                self.gap_factor,
                sig6(nom),
                g.line,
                sig6(g.interval_s()),
                sig6(g.from_s)
            ));
        }
        v
    }
}

/// The number with the fewest significant digits (at most 15) within
/// relative `eps` of `x`, and how many digits it has (17 for `x` itself).
fn shortest_within(x: f64, eps: f64) -> (f64, usize) {
    for d in 1..=15 {
        if let Ok(y) = format!("{:.*e}", d - 1, x).parse::<f64>() {
            if ((y - x) / x).abs() <= eps {
                return (y, d);
            }
        }
    }
    (x, 17)
}

/// `x` with at most 6 significant digits, for human-readable notes.
fn sig6(x: f64) -> String {
    sig(x, 6)
}

/// A whole recording in memory (see [`RecordingReader::read_all`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The rate samples.
    pub values: Vec<f64>,
    /// Their timestamps, s, when there is a time column.
    pub times: Option<Vec<f64>>,
    /// What reading found.
    pub summary: ReadSummary,
}

/// Read a whole recording (`-` is standard input).
///
/// # Examples
/// ```no_run
/// use fogkit::io::{read_all, ReadOptions};
/// let rec = read_all("rec.csv", &ReadOptions::default())?;
/// println!("{} samples", rec.values.len());
/// # Ok::<(), fogkit::io::ReadError>(())
/// ```
pub fn read_all(path: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
    RecordingReader::open(path, opts)?.read_all()
}

/// Holds runs of missing values and fills them (skip / interpolate).
#[derive(Debug)]
struct Filler {
    mode: Missing,
    has_time: bool,
    /// Length of the run being held.
    held: u64,
    /// Timestamps of the held run (with a time column).
    held_t: Vec<f64>,
    last: Option<(f64, f64)>,
}

impl Filler {
    #[inline(always)]
    fn push(
        &mut self,
        v: f64,
        t: f64,
        out_v: &mut Vec<f64>,
        out_t: &mut Vec<f64>,
        s: &mut ReadSummary,
    ) {
        if v.is_finite() {
            if self.held > 0 {
                self.release(v, t, out_v, out_t, s);
            }
            out_v.push(v);
            if self.has_time {
                out_t.push(t);
            }
            self.last = Some((v, t));
        } else if self.mode == Missing::Interpolate {
            self.held += 1;
            if self.has_time {
                self.held_t.push(t);
            }
        } else {
            // Missing::Skip (Missing::Error stops before it gets here).
            s.skipped += 1;
        }
    }

    /// A finite value `v` at `t` ends a held run: fill it.
    fn release(
        &mut self,
        v: f64,
        t: f64,
        out_v: &mut Vec<f64>,
        out_t: &mut Vec<f64>,
        s: &mut ReadSummary,
    ) {
        let k = self.held;
        match self.last {
            // A leading run takes the first finite value.
            None => {
                for i in 0..k {
                    out_v.push(v);
                    if self.has_time {
                        out_t.push(self.held_t[i as usize]);
                    }
                }
            }
            Some((lv, lt)) => {
                for i in 0..k {
                    let frac = if self.has_time {
                        (self.held_t[i as usize] - lt) / (t - lt)
                    } else {
                        (i + 1) as f64 / (k + 1) as f64
                    };
                    out_v.push(lv + (v - lv) * frac);
                    if self.has_time {
                        out_t.push(self.held_t[i as usize]);
                    }
                }
            }
        }
        s.interpolated += k;
        self.held = 0;
        self.held_t.clear();
    }

    /// End of input: a trailing run takes the last finite value. `false`
    /// when there never was a finite value.
    fn finish(&mut self, out_v: &mut Vec<f64>, out_t: &mut Vec<f64>, s: &mut ReadSummary) -> bool {
        let Some((lv, _)) = self.last else {
            return false;
        };
        for i in 0..self.held {
            out_v.push(lv);
            if self.has_time {
                out_t.push(self.held_t[i as usize]);
            }
        }
        s.interpolated += self.held;
        self.held = 0;
        self.held_t.clear();
        true
    }
}

/// The first bytes of a cell's text, kept without allocating (for the
/// "not increasing" message, which quotes the previous timestamp).
#[derive(Debug, Clone, Copy, Default)]
struct ShortText {
    b: [u8; 32],
    len: usize,
}

impl ShortText {
    #[inline]
    fn set(&mut self, s: &[u8]) {
        let n = s.len().min(self.b.len());
        for (d, &c) in self.b[..n].iter_mut().zip(s) {
            *d = c;
        }
        self.len = n;
    }

    fn get(&self) -> &[u8] {
        &self.b[..self.len]
    }
}

/// The text side: rows, the selected columns, the timestamp checks.
struct TextSide<R> {
    rows: TextRows<R>,
    rate: usize,
    rate_label: ColumnSel,
    time: Option<(usize, ColumnSel)>,
    /// Whether the time column was found by a name other than `t` (its
    /// bad cells then say how to ignore it).
    time_auto: bool,
    /// Timestamps are divided by this (1 for seconds).
    time_div: f64,
    prev_t: Option<f64>,
    prev_text: ShortText,
    tb: TimeBase,
    /// Further columns read with the rate ([`RecordingReader::add_column`]).
    extra: Vec<(usize, ColumnSel)>,
    /// Whether rows are parsed in bulk ([`TextRows::next_block`]).
    blocks: bool,
    block: Block,
    /// The block's first row not yet delivered.
    block_at: usize,
    pieces: Vec<Piece>,
}

impl<R> TextSide<R> {
    /// The columns a block parses: the rate, the time, the extras.
    fn want(&self, missing: Missing) -> (Vec<(usize, Want)>, Option<usize>) {
        let mut w = vec![(
            self.rate,
            if missing == Missing::Error {
                Want::Finite
            } else {
                Want::NumberOrEmpty
            },
        )];
        let inc = self.time.as_ref().map(|(i, _)| {
            w.push((*i, Want::Finite));
            1
        });
        for (i, _) in &self.extra {
            w.push((*i, Want::FiniteOrEmpty));
        }
        (w, inc)
    }
}

/// The time base of a text recording: the nominal interval (the median of
/// the first [`MEDIAN_INTERVALS`] intervals), gaps, nominal intervals.
#[derive(Debug)]
struct TimeBase {
    /// 1/sample rate, when given.
    given: Option<f64>,
    tolerance: Option<f64>,
    gap_factor: f64,
    unit: TimeUnit,
    /// Line and timestamp of each row after the first until the median is
    /// known (at most [`MEDIAN_INTERVALS`]).
    pending: Vec<(u64, f64)>,
    /// The timestamp before the first pending one.
    pending_from: f64,
    /// The median interval, once known.
    median: Option<f64>,
    /// The interval gaps are measured against.
    nominal: f64,
    /// Whether the median is of the first intervals only.
    from_prefix: bool,
    /// Intervals within `gap_factor` of the median, either way.
    fitting: u64,
    intervals: u64,
    last_line: u64,
}

impl TimeBase {
    fn new(opts: &ReadOptions) -> Self {
        TimeBase {
            given: opts.sample_rate_hz.map(|hz| 1.0 / hz),
            tolerance: opts.rate_tolerance,
            gap_factor: opts.gap_factor,
            unit: opts.time_unit,
            pending: Vec::new(),
            pending_from: 0.0,
            median: None,
            nominal: 0.0,
            from_prefix: false,
            fitting: 0,
            intervals: 0,
            last_line: 0,
        }
    }

    /// The interval from `p` to `t`, whose second timestamp is at `line`.
    #[inline]
    fn interval(
        &mut self,
        file: &str,
        column: &ColumnSel,
        line: u64,
        (p, t): (f64, f64),
        s: &mut ReadSummary,
    ) -> Result<(), ReadError> {
        if let Some(m) = self.median {
            self.count(m, line, p, t, s);
            return Ok(());
        }
        if self.pending.is_empty() {
            self.pending_from = p;
        }
        self.pending.push((line, t));
        if self.pending.len() >= MEDIAN_INTERVALS {
            self.establish(file, column, s, true)?;
        }
        Ok(())
    }

    /// The pending intervals give the median: check it against the given
    /// rate, then count them.
    fn establish(
        &mut self,
        file: &str,
        column: &ColumnSel,
        s: &mut ReadSummary,
        from_prefix: bool,
    ) -> Result<(), ReadError> {
        let pending = std::mem::take(&mut self.pending);
        let Some(&(line, _)) = pending.last() else {
            return Ok(());
        };
        let mut d = Vec::with_capacity(pending.len());
        let mut p = self.pending_from;
        for &(_, t) in &pending {
            d.push(t - p);
            p = t;
        }
        // The median of intervals between decimal timestamps is off by
        // their rounding (45.01 − 45 is 0.009999999999999787); the span
        // over the nominal intervals in it is not.
        let raw = crate::stats::median(&mut d).expect("at least one interval");
        let k: u64 = d.iter().map(|&dt| nominal_count(dt, raw)).sum();
        let m = (p - self.pending_from) / k as f64;
        s.median_interval_s = Some(m);
        if let (Some(g), Some(tol)) = (self.given, self.tolerance) {
            // relative to the time column's rate: given/time − 1 = m/g − 1
            if (m / g - 1.0).abs() > tol {
                return Err(ReadError::RateMismatch {
                    file: file.to_string(),
                    line,
                    column: column.clone(),
                    time_hz: 1.0 / m,
                    given_hz: 1.0 / g,
                    tolerance: tol,
                    time_unit: self.unit,
                });
            }
        }
        self.median = Some(m);
        self.nominal = self.given.unwrap_or(m);
        self.from_prefix = from_prefix;
        s.nominal_interval_s = Some(self.nominal);
        let mut p = self.pending_from;
        for (line, t) in pending {
            self.count(m, line, p, t, s);
            p = t;
        }
        Ok(())
    }

    #[inline]
    fn count(&mut self, m: f64, line: u64, p: f64, t: f64, s: &mut ReadSummary) {
        let dt = t - p;
        s.nominal_intervals += nominal_count(dt, m);
        self.intervals += 1;
        self.last_line = line;
        if dt <= self.gap_factor * m && dt * self.gap_factor >= m {
            self.fitting += 1;
        }
        if dt > self.gap_factor * self.nominal {
            s.gaps += 1;
            if s.first_gap.is_none() {
                s.first_gap = Some(Gap {
                    line,
                    from_s: p,
                    to_s: t,
                });
            }
        }
    }

    /// End of input: the median of a short record; the check of one taken
    /// from the first intervals.
    fn finish(
        &mut self,
        file: &str,
        column: &ColumnSel,
        s: &mut ReadSummary,
    ) -> Result<(), ReadError> {
        if self.median.is_none() {
            self.establish(file, column, s, false)?;
        }
        let checked = self.given.is_none() || self.tolerance.is_some();
        if let (Some(m), true) = (self.median, self.from_prefix && checked) {
            if 2 * self.fitting <= self.intervals {
                return Err(ReadError::IrregularTime {
                    file: file.to_string(),
                    line: self.last_line,
                    column: column.clone(),
                    nominal_s: m,
                    prefix: MEDIAN_INTERVALS as u64,
                    fitting: self.fitting,
                    intervals: self.intervals,
                });
            }
        }
        Ok(())
    }
}

/// The rows `total` bytes of text hold, at the bytes per row of the
/// `parsed` rows in the first `bytes` (a guess, to reserve memory).
fn rows_in(total: u64, bytes: u64, parsed: u64) -> Option<u64> {
    (parsed > 0 && bytes > 0).then(|| (total as f64 / bytes as f64 * parsed as f64) as u64)
}

/// How many nominal intervals `m` an interval `dt` counts as: the nearest
/// whole number, at least 1.
#[inline]
fn nominal_count(dt: f64, m: f64) -> u64 {
    // the usual interval, well inside (0.5, 1.5)·m, counts 1 without the
    // division (a row-rate cost): 0.6·m and 1.4·m are far enough from the
    // rounding boundaries that no rounding of the products or of dt/m can
    // move dt/m across them (m > 0 and finite here)
    if dt > 0.6 * m && dt < 1.4 * m {
        return 1;
    }
    (dt / m).round().max(1.0) as u64
}

enum Side<R> {
    Text(Box<TextSide<R>>),
    Binary(BinarySource<R>),
    Frames(Box<FrameSide<R>>),
}

/// Serial frames: the decoder's rows, the rate field and the added ones.
struct FrameSide<R> {
    reader: FrameReader<R>,
    /// Fields per row.
    nf: usize,
    rate: usize,
    extra: Vec<usize>,
    /// Decoded rows not yet delivered from `at` on, row-major.
    rows: Vec<f64>,
    at: usize,
    /// The rows' input offsets.
    offsets: Vec<u64>,
}

impl<R: Read> FrameSide<R> {
    /// Decode the next rows; `false` at the end of the input.
    fn refill(&mut self) -> Result<bool, ReadError> {
        self.rows.clear();
        self.at = 0;
        let n = self
            .reader
            .read_frames(&mut self.rows)
            .map_err(frame_read_error)?;
        self.offsets.clear();
        self.offsets
            .extend_from_slice(self.reader.decoder().frame_offsets());
        Ok(n > 0)
    }

    fn len(&self) -> usize {
        self.rows.len() / self.nf
    }
}

fn frame_read_error(e: FrameError) -> ReadError {
    match e {
        FrameError::Io {
            file,
            offset,
            source,
        } => ReadError::Io {
            file,
            at: Location::Byte(offset),
            source,
        },
        other => ReadError::BadOption {
            file: String::new(),
            message: other.to_string(),
        },
    }
}

/// A streaming reader of the rate series (and timestamps) of a text or
/// binary recording.
///
/// Choose formats and columns with [`ReadOptions`]; read with
/// [`read_chunk`](Self::read_chunk) in a loop (memory stays bounded) or
/// [`read_all`](Self::read_all). Errors are [`ReadError`]s naming the file
/// and the line or byte offset. Construction reads the header and the first
/// data row, so an empty file, a header-only file or a missing column fails
/// before any output is made.
///
/// # Examples
/// ```
/// use fogkit::io::{Missing, ReadOptions, RecordingReader};
/// let data = b"rate\n1\nnan\n3\n4\n";
/// let opts = ReadOptions { missing: Missing::Interpolate, ..Default::default() };
/// let mut r = RecordingReader::new(&data[..], "<stdin>", &opts)?;
/// let (mut v, mut t) = (Vec::new(), Vec::new());
/// let mut all = Vec::new();
/// while r.read_chunk(&mut v, &mut t, 2)? > 0 {
///     all.extend_from_slice(&v);
/// }
/// assert_eq!(all, [1.0, 2.0, 3.0, 4.0]);
/// assert_eq!(r.summary().interpolated, 1);
/// # Ok::<(), fogkit::io::ReadError>(())
/// ```
pub struct RecordingReader<R = DynRead> {
    file: String,
    format: Format,
    side: Side<R>,
    missing: Missing,
    filler: Filler,
    summary: ReadSummary,
    columns: Vec<String>,
    ready_v: Vec<f64>,
    ready_t: Vec<f64>,
    ready_pos: usize,
    raw: Vec<f64>,
    /// The extra columns' values of the rows read so far.
    extra_out: Vec<Vec<f64>>,
    done: bool,
}

impl RecordingReader<DynRead> {
    /// Open a recording; `path` `-` is standard input (named `<stdin>` in
    /// messages). The format comes from `opts.format` or the extension.
    pub fn open(path: &str, opts: &ReadOptions) -> Result<Self, ReadError> {
        let format = opts.format.unwrap_or_else(|| Format::from_path(path));
        let name = super::display_name(path);
        check_options(&name, opts, format)?;
        let o = open_input(path)?;
        Self::build(o.reader, &o.name, opts, format, o.size)
    }
}

fn check_options(file: &str, opts: &ReadOptions, format: Format) -> Result<(), ReadError> {
    let bad = |message: String| {
        Err(ReadError::BadOption {
            file: file.to_string(),
            message,
        })
    };
    if let Some(hz) = opts.sample_rate_hz {
        if !(hz.is_finite() && hz > 0.0) {
            return bad(format!(
                "sample rate must be a positive number of Hz, got {hz}"
            ));
        }
    }
    if let Some(tol) = opts.rate_tolerance {
        if !(tol.is_finite() && tol >= 0.0) {
            return bad(format!(
                "rate tolerance must be a non-negative fraction, got {tol}"
            ));
        }
    }
    if !(opts.gap_factor.is_finite() && opts.gap_factor >= 1.0) {
        return bad(format!(
            "gap factor must be a number ≥ 1, got {}",
            opts.gap_factor
        ));
    }
    if let (Format::Binary(b), TimeColumn::Column(c)) = (format, &opts.time_column) {
        return bad(format!(
            "time column {c} asked for, but {b} input has no time column"
        ));
    }
    if let (Format::Binary(b), true) = (format, opts.time_unit != TimeUnit::S) {
        return bad(format!(
            "--time-unit {} given, but {b} input has no time column",
            opts.time_unit
        ));
    }
    if let Err(message) = super::Dialect::new(format, opts) {
        return bad(message);
    }
    Ok(())
}

impl<R: Read> RecordingReader<R> {
    /// Read a recording from any reader (e.g. `&[u8]`, standard input);
    /// `name` is used in messages. Without `opts.format` the format comes
    /// from `name`'s extension (so `"-"` or `"<stdin>"` means CSV).
    pub fn new(reader: R, name: &str, opts: &ReadOptions) -> Result<Self, ReadError> {
        let format = opts.format.unwrap_or_else(|| Format::from_path(name));
        check_options(name, opts, format)?;
        Self::build(reader, name, opts, format, None)
    }

    /// Read serial frames: `decoder`'s fields become the columns, and the
    /// field `opts.column` (by name or 1-based number; default: the
    /// decoder's [`default_field`](FrameDecoder::default_field)) the rate
    /// series. Frames carry no time: there is no time column, and the
    /// sample rate is `opts.sample_rate_hz` or the decoder's
    /// ([`frame_rate_hz`](Self::frame_rate_hz)). Other fields (e.g. a
    /// temperature) are read with [`add_column`](Self::add_column).
    /// Missing-value rules apply to the rate field (a NaN f32 is
    /// non-finite); an error names the frame's byte offset. The counts of
    /// what the decoder dropped are in [`frame_stats`](Self::frame_stats).
    /// Construction decodes until the first frame, so input without one
    /// fails here ([`ReadError::NoFrames`]).
    ///
    /// # Errors
    /// [`ReadError::NoColumn`] for a field that is not there (the message
    /// lists the fields), [`ReadError::BadOption`] for text or binary
    /// options (a format, delimiter, time column or time unit).
    ///
    /// # Examples
    /// ```
    /// use fogkit::frames::{self, kvh1750};
    /// use fogkit::io::{ColumnSel, ReadOptions, RecordingReader};
    /// let mut cap = Vec::new();
    /// for i in 0..3u8 {
    ///     let f = kvh1750::Kvh1750Frame { gyro: [0.0, 0.0, i as f32], sequence: i, temp: 20 + i as i16, ..Default::default() };
    ///     cap.extend_from_slice(&kvh1750::encode(&f));
    /// }
    /// let mut r = RecordingReader::from_frames(&cap[..], "cap.bin", frames::decoder("kvh1750")?, &ReadOptions::default())?;
    /// r.add_column(&ColumnSel::Name("temp".into()))?;
    /// assert_eq!(r.rate_column(), "gyro_z");
    /// assert_eq!(r.read_all()?.values, [0.0, 1.0, 2.0]);
    /// assert_eq!(r.take_columns(), [vec![20.0, 21.0, 22.0]]);
    /// assert_eq!(r.frame_stats().unwrap().frames, 3);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn from_frames(
        reader: R,
        name: &str,
        decoder: Box<dyn FrameDecoder>,
        opts: &ReadOptions,
    ) -> Result<Self, ReadError> {
        let bad = |message: String| {
            Err(ReadError::BadOption {
                file: name.to_string(),
                message,
            })
        };
        if let Some(f) = opts.format {
            return bad(format!(
                "serial frames are decoded from raw bytes: --format {f} does not apply"
            ));
        }
        if opts.delimiter.is_some() || opts.decimal_comma {
            return bad(
                "--delimiter and --decimal-comma are for text input, not serial frames".into(),
            );
        }
        if let TimeColumn::Column(c) = &opts.time_column {
            return bad(format!(
                "time column {c} asked for, but serial frames carry no time"
            ));
        }
        if opts.time_unit != TimeUnit::S {
            return bad(format!(
                "--time-unit {} given, but serial frames carry no time",
                opts.time_unit
            ));
        }
        check_options(
            name,
            &ReadOptions {
                format: None,
                ..opts.clone()
            },
            Format::Csv,
        )?;
        let columns = decoder.fields().to_vec();
        let rate = match &opts.column {
            None => columns
                .iter()
                .position(|c| c == decoder.default_field())
                .unwrap_or(0),
            Some(c) => find_field(name, &columns, c)?,
        };
        let nf = columns.len();
        let format_name = decoder.name().to_string();
        let mut side = FrameSide {
            reader: FrameReader::new(reader, name, decoder),
            nf,
            rate,
            extra: Vec::new(),
            rows: Vec::new(),
            at: 0,
            offsets: Vec::new(),
        };
        if !side.refill()? {
            return Err(ReadError::NoFrames {
                file: name.to_string(),
                format: format_name,
                bytes: side.reader.bytes_read(),
                counts: side.reader.stats().summary(),
            });
        }
        Ok(RecordingReader {
            file: name.to_string(),
            format: Format::Frames,
            side: Side::Frames(Box::new(side)),
            missing: opts.missing,
            filler: Filler {
                mode: opts.missing,
                has_time: false,
                held: 0,
                held_t: Vec::new(),
                last: None,
            },
            summary: ReadSummary {
                gap_factor: opts.gap_factor,
                time_unit: opts.time_unit,
                ..ReadSummary::default()
            },
            columns,
            ready_v: Vec::new(),
            ready_t: Vec::new(),
            ready_pos: 0,
            raw: Vec::new(),
            extra_out: Vec::new(),
            done: false,
        })
    }

    /// The counts of the frame decoder, for serial frames input.
    pub fn frame_stats(&self) -> Option<&FrameStats> {
        match &self.side {
            Side::Frames(f) => Some(f.reader.stats()),
            _ => None,
        }
    }

    /// The frame rate the decoder's format fixes (a spec's
    /// `sample_rate`), for serial frames input.
    pub fn frame_rate_hz(&self) -> Option<f64> {
        match &self.side {
            Side::Frames(f) => f.reader.decoder().sample_rate_hz(),
            _ => None,
        }
    }

    fn build(
        reader: R,
        name: &str,
        opts: &ReadOptions,
        format: Format,
        size: Option<u64>,
    ) -> Result<Self, ReadError> {
        let (side, columns, has_time) = match format {
            Format::Frames => {
                return Err(ReadError::BadOption {
                    file: name.to_string(),
                    message: "serial frames are read with RecordingReader::from_frames".into(),
                })
            }
            Format::Binary(b) => {
                let columns = vec!["1".to_string()];
                match &opts.column {
                    None | Some(ColumnSel::Index(1)) => {}
                    Some(ColumnSel::Name(n)) if n == "1" => {}
                    Some(c) => {
                        return Err(ReadError::NoColumn {
                            file: name.to_string(),
                            column: c.clone(),
                            columns,
                            hint: None,
                        })
                    }
                }
                let src = BinarySource::new(reader, name, b, size)?;
                (Side::Binary(src), columns, false)
            }
            Format::Csv | Format::Tsv => {
                let dialect = text_dialect(name, format, opts)?;
                let mut rows = TextRows::with_size(reader, name, dialect, size);
                rows.start_reading()?;
                let rate = match &opts.column {
                    Some(c) => rows.find(c)?,
                    None => match rows.columns().iter().position(|c| c == "rate") {
                        Some(i) if rows.has_header() => i,
                        _ if rows.columns().len() == 1 => 0,
                        _ => {
                            return Err(ReadError::NoRateColumn {
                                file: name.to_string(),
                                columns: rows.columns().to_vec(),
                                hint: rows.hint(),
                            })
                        }
                    },
                };
                let time = match &opts.time_column {
                    TimeColumn::Off => None,
                    TimeColumn::Auto if rows.has_header() => {
                        TIME_COLUMN_NAMES.iter().find_map(|want| {
                            rows.columns()
                                .iter()
                                .enumerate()
                                .position(|(i, c)| i != rate && is_time_name(c, want))
                        })
                    }
                    TimeColumn::Auto => None,
                    TimeColumn::Column(c) => {
                        let i = rows.find(c)?;
                        if i == rate {
                            return Err(ReadError::BadOption {
                                file: name.to_string(),
                                message: format!(
                                    "the time column {} is also the rate column",
                                    rows.label(i)
                                ),
                            });
                        }
                        Some(i)
                    }
                };
                let columns = rows.columns().to_vec();
                let side = TextSide {
                    rate_label: rows.label(rate),
                    time: time.map(|i| (i, rows.label(i))),
                    // `t` was the only name before the others (issue 9): its
                    // messages stay as they were
                    time_auto: opts.time_column == TimeColumn::Auto
                        && time.is_some_and(|i| rows.columns()[i] != "t"),
                    time_div: opts.time_unit.per_second(),
                    rows,
                    rate,
                    prev_t: None,
                    prev_text: ShortText::default(),
                    tb: TimeBase::new(opts),
                    extra: Vec::new(),
                    blocks: true,
                    block: Block::default(),
                    block_at: 0,
                    pieces: Vec::new(),
                };
                (Side::Text(Box::new(side)), columns, time.is_some())
            }
        };
        let summary = ReadSummary {
            gap_factor: opts.gap_factor,
            time_unit: opts.time_unit,
            time_column: match &side {
                Side::Text(t) => t.time.as_ref().map(|(i, _)| columns[*i].clone()),
                Side::Binary(_) | Side::Frames(_) => None,
            },
            nominal_interval_s: match &side {
                Side::Text(t) if t.time.is_some() => t.tb.given,
                _ => None,
            },
            ..ReadSummary::default()
        };
        Ok(RecordingReader {
            file: name.to_string(),
            format,
            side,
            missing: opts.missing,
            filler: Filler {
                mode: opts.missing,
                has_time,
                held: 0,
                held_t: Vec::new(),
                last: None,
            },
            summary,
            columns,
            ready_v: Vec::new(),
            ready_t: Vec::new(),
            ready_pos: 0,
            raw: Vec::new(),
            extra_out: Vec::new(),
            done: false,
        })
    }

    /// The file name used in messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Read column `sel` of a text recording too, in the same pass: its
    /// values, one per delivered sample, come from
    /// [`take_columns`](Self::take_columns) (in the order added). A cell
    /// must be a finite number or empty (NaN: e.g. a turntable angle while
    /// it turns); other cells are errors naming the line. With
    /// [`Missing::Skip`] a skipped row's values are dropped with it, so the
    /// columns stay aligned with the samples. Call it before reading.
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::{ColumnSel, ReadOptions, RecordingReader};
    /// let data = b"t,rate,pos\n0,1,0\n1,2,\n2,3,90\n";
    /// let mut r = RecordingReader::new(&data[..], "rec.csv", &ReadOptions::default())?;
    /// r.add_column(&ColumnSel::Name("pos".into()))?;
    /// let rec = r.read_all()?;
    /// let pos = r.take_columns().remove(0);
    /// assert_eq!(rec.values, [1.0, 2.0, 3.0]);
    /// assert_eq!(pos[0], 0.0);
    /// assert!(pos[1].is_nan());
    /// assert_eq!(pos[2], 90.0);
    /// # Ok::<(), fogkit::io::ReadError>(())
    /// ```
    ///
    /// # Errors
    /// [`ReadError::NoColumn`] for a column that is not there (binary input
    /// has only the rate), [`ReadError::BadOption`] after reading started.
    pub fn add_column(&mut self, sel: &ColumnSel) -> Result<(), ReadError> {
        if let Side::Frames(fs) = &mut self.side {
            if self.summary.rows > 0 {
                return Err(ReadError::BadOption {
                    file: self.file.clone(),
                    message: "a column is added before reading".to_string(),
                });
            }
            let i = find_field(&self.file, &self.columns, sel)?;
            fs.extra.push(i);
            self.extra_out.push(Vec::new());
            return Ok(());
        }
        let Side::Text(ts) = &mut self.side else {
            return Err(ReadError::NoColumn {
                file: self.file.clone(),
                column: sel.clone(),
                columns: self.columns.clone(),
                hint: None,
            });
        };
        if self.summary.rows > 0 {
            return Err(ReadError::BadOption {
                file: self.file.clone(),
                message: "a column is added before reading".to_string(),
            });
        }
        let i = ts.rows.find(sel)?;
        ts.extra.push((i, ts.rows.label(i)));
        self.extra_out.push(Vec::new());
        Ok(())
    }

    /// The values of the columns added with [`add_column`](Self::add_column)
    /// read so far (each as long as the samples delivered once the input
    /// is read to its end), leaving them empty.
    pub fn take_columns(&mut self) -> Vec<Vec<f64>> {
        self.extra_out.iter_mut().map(std::mem::take).collect()
    }

    /// Parse text rows in bulk and in parallel (the default) or one at a
    /// time: the results are the same either way (a test compares them);
    /// this switch exists for that test.
    #[doc(hidden)]
    pub fn set_block_parsing(&mut self, on: bool) {
        if let Side::Text(ts) = &mut self.side {
            ts.blocks = on;
        }
    }

    /// The format being read.
    pub fn format(&self) -> Format {
        self.format
    }

    /// Column names: the header's, `1`, `2`, ... for a headerless text
    /// file, `1` for binary input.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The name of the rate column.
    pub fn rate_column(&self) -> &str {
        match &self.side {
            Side::Text(t) => &self.columns[t.rate],
            Side::Binary(_) => &self.columns[0],
            Side::Frames(f) => &self.columns[f.rate],
        }
    }

    /// The name of the time column, if there is one.
    pub fn time_column(&self) -> Option<&str> {
        match &self.side {
            Side::Text(t) => t.time.as_ref().map(|(i, _)| self.columns[*i].as_str()),
            Side::Binary(_) | Side::Frames(_) => None,
        }
    }

    /// Whether there is a time column (then chunks come with timestamps).
    pub fn has_time(&self) -> bool {
        self.filler.has_time
    }

    /// What reading has found so far (complete after the last chunk).
    pub fn summary(&self) -> &ReadSummary {
        &self.summary
    }

    /// How many samples the whole input holds, as far as can be told now:
    /// for binary input of known size, exactly (before skipping); for text
    /// of known size, its size over the bytes per row of the rows parsed so
    /// far (a guess, e.g. to reserve memory); `None` for a stream.
    pub fn estimated_samples(&self) -> Option<u64> {
        let total = self.total_bytes()?;
        match &self.side {
            Side::Binary(b) => Some(total / b.format().size() as u64),
            Side::Frames(_) => None,
            Side::Text(t) => {
                let parsed = self.summary.rows + (t.block.len() - t.block_at) as u64;
                rows_in(total, t.rows.bytes_consumed(), parsed)
            }
        }
    }

    /// Bytes read from the input so far (for progress).
    pub fn bytes_read(&self) -> u64 {
        match &self.side {
            Side::Text(t) => t.rows.bytes_read(),
            Side::Binary(b) => b.bytes_read(),
            Side::Frames(f) => f.reader.bytes_read(),
        }
    }

    /// The input's size, when it is a regular file opened by path.
    pub fn total_bytes(&self) -> Option<u64> {
        match &self.side {
            Side::Text(t) => t.rows.total_bytes(),
            Side::Binary(b) => b.total_bytes(),
            Side::Frames(_) => None,
        }
    }

    /// Let the source pause: with `on`, a read of the source that fails
    /// with [`std::io::ErrorKind::WouldBlock`] means "no bytes now, more
    /// may come" rather than an error. [`read_chunk`](Self::read_chunk)
    /// then returns at once with the samples that are complete (possibly
    /// none: see [`paused`](Self::paused)); a partial last line (or
    /// element) is kept until its newline (its other bytes) or the end of
    /// the input arrives, so the samples are the same, row for row, as
    /// those of a source that never pauses. The next `read_chunk` reads the
    /// source again. For following a growing file or a pipe
    /// (`compensate --follow`): the source decides when to pause (e.g.
    /// when no bytes are waiting) and when to block. Construction never
    /// pauses: set this after [`new`](Self::new).
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::{ReadOptions, RecordingReader};
    /// use std::io::{self, Read};
    /// // gives its pieces in turn, pausing after each
    /// struct Pieces(Vec<&'static [u8]>, bool);
    /// impl Read for Pieces {
    ///     fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
    ///         self.1 = !self.1;
    ///         if !self.1 && !self.0.is_empty() {
    ///             return Err(io::ErrorKind::WouldBlock.into());
    ///         }
    ///         let Some(p) = self.0.first().copied() else { return Ok(0) };
    ///         self.0.remove(0);
    ///         buf[..p.len()].copy_from_slice(p);
    ///         Ok(p.len())
    ///     }
    /// }
    /// let src = Pieces(vec![b"rate\n1\n", b"2\n3", b".5\n4\n"], false);
    /// let mut r = RecordingReader::new(src, "live.csv", &ReadOptions::default())?;
    /// r.set_pausable(true);
    /// let (mut v, mut t) = (Vec::new(), Vec::new());
    /// assert_eq!(r.read_chunk(&mut v, &mut t, 100)?, 1); // "1"; then a pause
    /// assert!(r.paused());
    /// assert_eq!(r.read_chunk(&mut v, &mut t, 100)?, 1); // "2"; "3" waits
    /// assert_eq!(v, [2.0]);
    /// assert_eq!(r.read_chunk(&mut v, &mut t, 100)?, 2); // "3.5", "4", the end
    /// assert_eq!(v, [3.5, 4.0]);
    /// assert_eq!(r.read_chunk(&mut v, &mut t, 100)?, 0);
    /// assert!(!r.paused());
    /// # Ok::<(), fogkit::io::ReadError>(())
    /// ```
    pub fn set_pausable(&mut self, on: bool) {
        match &mut self.side {
            Side::Text(t) => t.rows.set_pausable(on),
            Side::Binary(b) => b.set_pausable(on),
            Side::Frames(f) => f.reader.set_pausable(on),
        }
    }

    /// Whether the last [`read_chunk`](Self::read_chunk) returned because
    /// the source paused ([`set_pausable`](Self::set_pausable)): then its
    /// count, even 0, does not mean the end of the input.
    pub fn paused(&self) -> bool {
        !self.done
            && match &self.side {
                Side::Text(t) => t.rows.paused(),
                Side::Binary(b) => b.paused(),
                Side::Frames(f) => f.reader.paused(),
            }
    }

    fn resume(&mut self) {
        match &mut self.side {
            Side::Text(t) => t.rows.resume(),
            Side::Binary(b) => b.resume(),
            Side::Frames(f) => f.reader.resume(),
        }
    }

    /// Replace the contents of `values` (and of `times`, when there is a
    /// time column; otherwise `times` is left empty) with the next up to
    /// `max` samples. Returns how many; 0 only at the end of the input (or
    /// for `max` 0, or at a pause of a [pausable](Self::set_pausable)
    /// source).
    ///
    /// # Errors
    /// Any [`ReadError`]: a bad cell, a ragged row, a non-finite value with
    /// [`Missing::Error`], non-increasing timestamps, trailing bytes...
    /// Errors are final: do not read on after one.
    pub fn read_chunk(
        &mut self,
        values: &mut Vec<f64>,
        times: &mut Vec<f64>,
        max: usize,
    ) -> Result<usize, ReadError> {
        values.clear();
        times.clear();
        if max == 0 {
            return Ok(0);
        }
        let has_time = self.filler.has_time;
        if self.ready_pos < self.ready_v.len() {
            let n = (self.ready_v.len() - self.ready_pos).min(max);
            let r = self.ready_pos..self.ready_pos + n;
            values.extend_from_slice(&self.ready_v[r.clone()]);
            if has_time {
                times.extend_from_slice(&self.ready_t[r]);
            }
            self.ready_pos += n;
            if self.ready_pos == self.ready_v.len() {
                self.ready_v.clear();
                self.ready_t.clear();
                self.ready_pos = 0;
            }
        }
        self.resume();
        while values.len() < max && !self.done {
            self.fill(values, times, max)?;
            if self.paused() {
                break;
            }
        }
        if values.len() > max {
            // A released run of held values overflowed the chunk.
            self.ready_v.extend_from_slice(&values[max..]);
            values.truncate(max);
            if has_time {
                self.ready_t.extend_from_slice(&times[max..]);
                times.truncate(max);
            }
        }
        self.summary.samples += values.len() as u64;
        Ok(values.len())
    }

    /// Read everything that is left.
    ///
    /// The record's buffers are allocated fallibly: when the allocator
    /// refuses (a record larger than memory, or a memory limit), the error
    /// is [`ReadError::OutOfMemory`] with the samples and bytes needed,
    /// not an abort. Binary input of known size is allocated once, exactly.
    pub fn read_all(&mut self) -> Result<Recording, ReadError> {
        let has_time = self.has_time();
        let mut all_v = Vec::new();
        let mut all_t = Vec::new();
        if let (Some(total), Format::Binary(b)) = (self.total_bytes(), self.format) {
            // every element not yet delivered (some are buffered already)
            let left = (total / b.size() as u64).saturating_sub(self.summary.samples);
            let n = usize::try_from(left).unwrap_or(usize::MAX);
            all_v
                .try_reserve_exact(n)
                .map_err(|_| self.out_of_memory(left, true))?;
        }
        let (mut v, mut t) = (Vec::new(), Vec::new());
        while self.read_chunk(&mut v, &mut t, READ_ALL_CHUNK)? > 0 {
            let need = all_v.len() + v.len();
            if all_v.try_reserve(v.len()).is_err()
                || (has_time && all_t.try_reserve(t.len()).is_err())
            {
                return Err(self.out_of_memory(need as u64, false));
            }
            all_v.extend_from_slice(&v);
            all_t.extend_from_slice(&t);
        }
        Ok(Recording {
            values: all_v,
            times: has_time.then_some(all_t),
            summary: self.summary.clone(),
        })
    }

    fn out_of_memory(&self, samples: u64, exact: bool) -> ReadError {
        let per = if self.has_time() { 16 } else { 8 };
        ReadError::OutOfMemory {
            file: self.file.clone(),
            samples,
            bytes: samples.saturating_mul(per),
            exact,
        }
    }

    /// Read from the source until `values` holds at least `max` samples or
    /// the input ends.
    fn fill(
        &mut self,
        values: &mut Vec<f64>,
        times: &mut Vec<f64>,
        max: usize,
    ) -> Result<(), ReadError> {
        let RecordingReader {
            file,
            side,
            missing,
            filler,
            summary,
            raw,
            extra_out,
            done,
            columns,
            ..
        } = self;
        let ended = match side {
            Side::Frames(fs) => fill_frames(
                fs,
                (file, columns),
                *missing,
                filler,
                summary,
                (values, times, extra_out),
                max,
            )?,
            Side::Text(ts) => fill_text(
                ts,
                *missing,
                filler,
                summary,
                (values, times, extra_out),
                max,
            )?,
            Side::Binary(src) => {
                let want = max - values.len();
                let base = values.len();
                let off0 = src.offset();
                let es = src.format().size() as u64;
                let n = match *missing {
                    Missing::Error => {
                        let n = src.read(values, want)?;
                        if src.format().is_float() {
                            if let Some(j) = values[base..].iter().position(|v| !v.is_finite()) {
                                return Err(ReadError::NonFinite {
                                    file: file.clone(),
                                    at: Location::Byte(off0 + j as u64 * es),
                                    column: None,
                                    found: values[base + j].to_string(),
                                });
                            }
                        }
                        if let Some(&v) = values.last().filter(|_| n > 0) {
                            filler.last = Some((v, 0.0));
                        }
                        n
                    }
                    Missing::Skip => {
                        let n = src.read(values, want.min(RAW_CHUNK))?;
                        let mut w = base;
                        for r in base..values.len() {
                            let v = values[r];
                            if v.is_finite() {
                                values[w] = v;
                                w += 1;
                                filler.last = Some((v, 0.0));
                            }
                        }
                        summary.skipped += (values.len() - w) as u64;
                        values.truncate(w);
                        n
                    }
                    Missing::Interpolate => {
                        raw.clear();
                        let n = src.read(raw, want.min(RAW_CHUNK))?;
                        for &v in raw.iter() {
                            filler.push(v, 0.0, values, times, summary);
                        }
                        n
                    }
                };
                summary.rows += n as u64;
                n == 0 && !src.paused()
            }
        };
        if ended {
            if !filler.finish(values, times, summary) {
                return Err(ReadError::NoFiniteSamples {
                    file: file.clone(),
                    column: match side {
                        Side::Text(ts) => Some(ts.rate_label.clone()),
                        Side::Binary(_) => None,
                        Side::Frames(fs) => Some(ColumnSel::Name(columns[fs.rate].clone())),
                    },
                    missing: summary.skipped + filler.held,
                });
            }
            *done = true;
        }
        Ok(())
    }
}

/// The field `sel` of a frame decoder's `fields`.
fn find_field(file: &str, fields: &[String], sel: &ColumnSel) -> Result<usize, ReadError> {
    let i = match sel {
        ColumnSel::Name(n) => fields.iter().position(|f| f == n),
        ColumnSel::Index(i) => (*i <= fields.len()).then(|| i - 1),
    };
    i.ok_or_else(|| ReadError::NoColumn {
        file: file.to_string(),
        column: sel.clone(),
        columns: fields.to_vec(),
        hint: None,
    })
}

/// The frames half of `fill`; `true` at the end of the input.
fn fill_frames<R: Read>(
    fs: &mut FrameSide<R>,
    (file, columns): (&str, &[String]),
    missing: Missing,
    filler: &mut Filler,
    summary: &mut ReadSummary,
    (values, times, extra_out): Outs,
    max: usize,
) -> Result<bool, ReadError> {
    loop {
        let nf = fs.nf;
        while fs.at < fs.len() && values.len() < max {
            let row = &fs.rows[fs.at * nf..(fs.at + 1) * nf];
            let v = row[fs.rate];
            if !v.is_finite() && missing == Missing::Error {
                return Err(ReadError::NonFinite {
                    file: file.to_string(),
                    at: Location::Byte(fs.offsets.get(fs.at).copied().unwrap_or(0)),
                    column: Some(ColumnSel::Name(columns[fs.rate].clone())),
                    found: v.to_string(),
                });
            }
            let keep = missing == Missing::Interpolate || v.is_finite();
            filler.push(v, 0.0, values, times, summary);
            if keep {
                for (o, &i) in extra_out.iter_mut().zip(&fs.extra) {
                    o.push(row[i]);
                }
            }
            summary.rows += 1;
            fs.at += 1;
        }
        if values.len() >= max {
            return Ok(false);
        }
        if !fs.refill()? {
            // a pause is not the end (see `set_pausable`)
            return Ok(!fs.reader.paused());
        }
    }
}

/// The samples, timestamps and extra columns being delivered.
type Outs<'a> = (&'a mut Vec<f64>, &'a mut Vec<f64>, &'a mut Vec<Vec<f64>>);

/// The text half of `fill`; `true` at the end of the input. Rows are
/// parsed in blocks ([`TextRows::next_block`]) where they can be, else
/// one at a time (the first row, and any row a block stops at: its error,
/// or its acceptance, is the row path's); the checks and counts that
/// follow are the same code for both.
fn fill_text<R: Read>(
    ts: &mut TextSide<R>,
    missing: Missing,
    filler: &mut Filler,
    summary: &mut ReadSummary,
    (values, times, extra_out): Outs,
    max: usize,
) -> Result<bool, ReadError> {
    let (want, inc) = ts.want(missing);
    let TextSide {
        rows,
        rate,
        rate_label,
        time,
        time_auto,
        time_div,
        prev_t,
        prev_text,
        tb,
        extra,
        blocks,
        block,
        block_at,
        pieces,
    } = ts;
    while values.len() < max {
        if *blocks && *block_at == block.len() {
            rows.next_block(&want, (inc, *time_div), *prev_t, block, pieces)?;
            *block_at = 0;
            if let (Some(total), true) = (rows.total_bytes(), !extra_out.is_empty()) {
                // the extra columns of a file: reserved once, for the rows
                // the first block says there are
                let parsed = summary.rows + block.len() as u64;
                let est = rows_in(total, rows.bytes_consumed(), parsed);
                if let (Some(est), 0) = (est, extra_out[0].capacity()) {
                    let est = (est as f64 * 1.02) as usize;
                    for o in extra_out.iter_mut() {
                        let _ = o.try_reserve_exact(est);
                    }
                }
            }
        }
        if *block_at < block.len() {
            // the block's rows, as many as the chunk takes (so the summary
            // is where the row path's would be at the chunk's end)
            let n = block.len();
            let j0 = *block_at;
            let first_extra = want.len() - extra.len();
            let tc: Option<&[f64]> = inc.map(|k| &block.cols[k][..]);
            let t_at = |j: usize| tc.map_or(0.0, |c| c[j]);
            let rc = &block.cols[0];
            let j1 = if missing == Missing::Error {
                // every value finite: nothing held, nothing skipped
                let j1 = (j0 + (max - values.len())).min(n);
                values.extend_from_slice(&rc[j0..j1]);
                if let Some(c) = tc.filter(|_| filler.has_time) {
                    times.extend_from_slice(&c[j0..j1]);
                }
                filler.last = Some((rc[j1 - 1], t_at(j1 - 1)));
                for (o, c) in extra_out.iter_mut().zip(&block.cols[first_extra..]) {
                    o.extend_from_slice(&c[j0..j1]);
                }
                j1
            } else {
                let mut j = j0;
                while j < n && values.len() < max {
                    filler.push(rc[j], t_at(j), values, times, summary);
                    if missing == Missing::Interpolate || rc[j].is_finite() {
                        for (o, c) in extra_out.iter_mut().zip(&block.cols[first_extra..]) {
                            o.push(c[j]);
                        }
                    }
                    j += 1;
                }
                j
            };
            summary.rows += (j1 - j0) as u64;
            if let (Some(tc), Some((_, tlabel))) = (tc, time.as_ref()) {
                let mut j = j0;
                if prev_t.is_none() {
                    summary.first_time_s = Some(tc[0]);
                    j += 1;
                }
                let mut p = prev_t.unwrap_or(tc[0]);
                for (&t, &line) in tc[j..j1].iter().zip(&block.lines[j..j1]) {
                    tb.interval(rows.file(), tlabel, line, (p, t), summary)?;
                    p = t;
                }
                *prev_t = Some(p);
                summary.last_time_s = Some(p);
                if j1 == n {
                    prev_text.set(&block.last_inc_text);
                }
            }
            *block_at = j1;
            continue;
        }
        let Some(row) = rows.next_row()? else {
            if rows.paused() {
                // not the end: the source has no more bytes for now
                return Ok(false);
            }
            if let Some((_, tlabel)) = time.as_ref() {
                tb.finish(rows.file(), tlabel, summary)?;
            }
            return Ok(true);
        };
        summary.rows += 1;
        let line = row.line();
        let mut t = 0.0;
        if let Some((ti, tlabel)) = time.as_ref() {
            let cell = row.field(*ti).unwrap_or_default();
            t = match row.cell(*ti) {
                Cell::Num(v) if v.is_finite() => v,
                Cell::Bad => {
                    let mut e = row.bad_number(*ti);
                    if let (ReadError::BadNumber { hint, .. }, true) = (&mut e, *time_auto) {
                        hint.get_or_insert(HINT_AUTO_TIME);
                    }
                    return Err(e);
                }
                _ => {
                    return Err(ReadError::BadTime {
                        file: row.file().to_string(),
                        line,
                        column: tlabel.clone(),
                        found: cell_text(cell),
                    })
                }
            };
            if *time_div != 1.0 {
                t /= *time_div;
            }
            if let Some(p) = *prev_t {
                if t <= p {
                    return Err(ReadError::NotIncreasing {
                        file: row.file().to_string(),
                        line,
                        column: tlabel.clone(),
                        previous: cell_text(prev_text.get()),
                        found: cell_text(cell),
                    });
                }
                tb.interval(row.file(), tlabel, line, (p, t), summary)?;
            } else {
                summary.first_time_s = Some(t);
            }
            summary.last_time_s = Some(t);
            *prev_t = Some(t);
            prev_text.set(cell);
        }
        let v = match row.cell(*rate) {
            Cell::Num(v) => v,
            Cell::Empty => f64::NAN,
            Cell::Bad => return Err(row.bad_number(*rate)),
        };
        if !v.is_finite() && missing == Missing::Error {
            return Err(ReadError::NonFinite {
                file: row.file().to_string(),
                at: Location::Line(line),
                column: Some(rate_label.clone()),
                found: cell_text(row.field(*rate).unwrap_or_default()),
            });
        }
        let keep = missing != Missing::Skip || v.is_finite();
        for (o, (i, label)) in extra_out.iter_mut().zip(extra.iter()) {
            let x = match row.cell(*i) {
                Cell::Num(x) if x.is_finite() => x,
                Cell::Empty => f64::NAN,
                Cell::Bad => return Err(row.bad_number(*i)),
                Cell::Num(_) => {
                    return Err(ReadError::NonFiniteCell {
                        file: row.file().to_string(),
                        line,
                        column: label.clone(),
                        found: cell_text(row.field(*i).unwrap_or_default()),
                    })
                }
            };
            if keep {
                o.push(x);
            }
        }
        filler.push(v, t, values, times, summary);
    }
    Ok(false)
}

#[cfg(test)]
mod nominal_count_tests {
    use super::nominal_count;

    /// The shortcut gives what the division gives, around it and across
    /// scales.
    #[test]
    fn shortcut_equals_division() {
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let m =
                10f64.powi((x % 17) as i32 - 9) * (1.0 + (x >> 40) as f64 / (1u64 << 24) as f64);
            let r = ((x >> 8) & 0xFFFF) as f64 / 65536.0 * 3.0;
            let dt = m * r;
            assert_eq!(
                nominal_count(dt, m),
                (dt / m).round().max(1.0) as u64,
                "{dt} {m}"
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::{BinaryFormat, TimeUnit};

    fn read(data: &[u8], name: &str, opts: &ReadOptions) -> Result<Recording, ReadError> {
        RecordingReader::new(data, name, opts)?.read_all()
    }

    fn euro() -> ReadOptions {
        ReadOptions {
            delimiter: Some(b';'),
            decimal_comma: true,
            ..ReadOptions::default()
        }
    }

    #[test]
    fn european_csv() {
        let data = b"t;rate;temp\n0;228,5;25,1\n0,01;229;25\n0,02;-0,25;25\n";
        let rec = read(data, "x.csv", &euro()).unwrap();
        assert_eq!(rec.values, [228.5, 229.0, -0.25]);
        assert_eq!(rec.times, Some(vec![0.0, 0.01, 0.02]));
        // --column NAME, quoted names and cells, headerless
        let o = ReadOptions {
            column: Some(ColumnSel::Name("temp C".into())),
            ..euro()
        };
        let rec = read(b"\"t\";rate;\"temp C\"\n0;1;\"25,5\"\n", "x.csv", &o).unwrap();
        assert_eq!(rec.values, [25.5]);
        let o = ReadOptions {
            column: Some(ColumnSel::Index(2)),
            ..euro()
        };
        let rec = read(b"0;228,5\n1;229,5\n", "x.csv", &o).unwrap();
        assert_eq!(rec.values, [228.5, 229.5]);
        // whitespace-separated with a decimal comma needs no delimiter
        let o = ReadOptions {
            decimal_comma: true,
            ..ReadOptions::default()
        };
        let rec = read(b"rate\n0,5\n1,5\n", "x.txt", &o).unwrap();
        assert_eq!(rec.values, [0.5, 1.5]);
        // a tab delimiter keeps empty cells
        let o = ReadOptions {
            delimiter: Some(b'\t'),
            missing: Missing::Skip,
            ..ReadOptions::default()
        };
        let rec = read(b"t\trate\n0\t1\n1\t\n2\t3\n", "x.tsv", &o).unwrap();
        assert_eq!(rec.values, [1.0, 3.0]);
        assert_eq!(rec.summary.skipped, 1);
    }

    #[test]
    fn european_csv_read_as_csv_suggests_the_options() {
        for data in [
            &b"0;228;25\n1;229;25\n"[..],
            b"t;rate;temp\n0;228,5;25\n",
            b"0;228,5;25\n",
            b"t;rate\n",
        ] {
            let e = read(data, "x.csv", &ReadOptions::default()).unwrap_err();
            let m = e.to_string();
            assert!(m.contains("--delimiter ';'"), "{m}");
            assert!(m.contains("--decimal-comma"), "{m}");
        }
        let o = ReadOptions {
            delimiter: Some(b';'),
            ..ReadOptions::default()
        };
        let e = read(b"t;rate\n0;228,5\n", "x.csv", &o).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("(numbers written with a decimal comma? give --decimal-comma)"),
            "{e}"
        );
    }

    #[test]
    fn text_options_that_cannot_work() {
        let o = ReadOptions {
            decimal_comma: true,
            ..ReadOptions::default()
        };
        let e = read(b"rate\n1\n", "x.csv", &o).unwrap_err();
        assert!(matches!(e, ReadError::BadOption { .. }), "{e}");
        assert!(e.to_string().contains("other than ','"), "{e}");
        let o = ReadOptions {
            delimiter: Some(b','),
            ..o
        };
        assert!(read(b"rate\n1\n", "x.txt", &o).is_err());
        for o in [
            ReadOptions {
                delimiter: Some(b';'),
                ..ReadOptions::default()
            },
            ReadOptions {
                time_unit: TimeUnit::Ms,
                ..ReadOptions::default()
            },
        ] {
            let e = read(&[0; 16], "x.f64", &o).unwrap_err();
            assert!(matches!(e, ReadError::BadOption { .. }), "{e}");
        }
    }

    #[test]
    fn binary_by_extension_and_binary_read_as_text() {
        let mut bytes = Vec::new();
        for v in [1.5f64, -2.0, 3.25] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let rec = read(&bytes, "x.F64", &ReadOptions::default()).unwrap();
        assert_eq!(rec.values, [1.5, -2.0, 3.25]);
        let rec = read(&[1, 0, 0xFF, 0xFF], "x.i16", &ReadOptions::default()).unwrap();
        assert_eq!(rec.values, [1.0, -1.0]);
        // --format wins over the extension
        let o = ReadOptions {
            format: Some(Format::Binary(BinaryFormat::I16Be)),
            ..ReadOptions::default()
        };
        assert_eq!(read(&[1, 0], "x.f64", &o).unwrap().values, [256.0]);
        // the same bytes named .csv
        let e = read(&bytes, "x.csv", &ReadOptions::default()).unwrap_err();
        assert!(matches!(e, ReadError::NotText { .. }), "{e}");
        let m = e.to_string();
        assert!(m.starts_with("x.csv: byte "), "{m}");
        assert!(m.contains("--format"), "{m}");
        let e = read(b"\xFF\xFEr\x00a\x00", "x.csv", &ReadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("UTF-16"), "{e}");
    }

    #[test]
    fn time_column_names_in_order() {
        let rec = read(
            b"timestamp,time,rate\n5,0,1\n4,1,2\n",
            "x.csv",
            &ReadOptions::default(),
        )
        .unwrap();
        assert_eq!(rec.times, Some(vec![0.0, 1.0]));
        for name in ["t", "time", "Time", "TIMESTAMP", "t_s"] {
            let data = format!("rate,{name}\n1,0\n2,0.5\n");
            let r =
                RecordingReader::new(data.as_bytes(), "x.csv", &ReadOptions::default()).unwrap();
            assert_eq!(r.time_column(), Some(name), "{name}");
        }
        // `T` is not `t` (a temperature, more often), and none disables
        let rec = read(b"T,rate\n25,1\n24,2\n", "x.csv", &ReadOptions::default()).unwrap();
        assert_eq!(rec.times, None);
        let o = ReadOptions {
            time_column: TimeColumn::Off,
            ..ReadOptions::default()
        };
        assert_eq!(
            read(b"time,rate\n5,1\n4,2\n", "x.csv", &o).unwrap().times,
            None
        );
        // a time-of-day column found by its name says how to ignore it
        let e = read(b"time,rate\n12:00:00,1\n", "x.csv", &ReadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("--time-column none"), "{e}");
    }

    #[test]
    fn time_units_convert_and_warn() {
        let ms = ReadOptions {
            time_unit: TimeUnit::Ms,
            ..ReadOptions::default()
        };
        let rec = read(b"t,rate\n0,1\n10,2\n20,3\n", "x.csv", &ms).unwrap();
        assert_eq!(rec.times, Some(vec![0.0, 0.01, 0.02]));
        assert_eq!(rec.summary.time_rate_hz(), Some(100.0));
        assert_eq!(rec.summary.time_unit_warning(), None);
        let w = |data: &[u8], o: &ReadOptions| {
            read(data, "x.csv", o).unwrap().summary.time_unit_warning()
        };
        let s = ReadOptions::default();
        let m = w(b"t,rate\n0,1\n10,2\n20,3\n", &s).unwrap();
        assert!(
            m.contains("time column 't'") && m.contains("--time-unit ms"),
            "{m}"
        );
        let m = w(b"t,rate\n0,1\n10000,2\n", &s).unwrap();
        assert!(m.contains("--time-unit us"), "{m}");
        let m = w(b"time,rate\n0,1\n10000000,2\n", &s).unwrap();
        assert!(
            m.contains("time column 'time'") && m.contains("--time-unit ns"),
            "{m}"
        );
        // too fast for the unit given: seconds read as ns
        let ns = ReadOptions {
            time_unit: TimeUnit::Ns,
            ..ReadOptions::default()
        };
        let m = w(b"t,rate\n0,1\n0.01,2\n", &ns).unwrap();
        assert!(
            m.contains("faster than") && m.contains("--time-unit s"),
            "{m}"
        );
        // the thresholds: 1 Hz is fine, 0.1 Hz is not
        assert_eq!(w(b"t,rate\n0,1\n1,2\n", &s), None);
        assert!(w(b"t,rate\n0,1\n10,2\n", &s).is_some());
        // no time column: nothing to say
        assert_eq!(w(b"rate\n1\n2\n", &s), None);
        // a --sample-rate 1000 times the time column's names the unit
        let o = ReadOptions {
            sample_rate_hz: Some(100.0),
            rate_tolerance: Some(0.01),
            ..ReadOptions::default()
        };
        let e = read(b"t,rate\n0,1\n10,2\n20,3\n", "x.csv", &o).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("are the timestamps in milliseconds? give --time-unit ms"),
            "{e}"
        );
    }

    #[test]
    fn missing_words_are_missing_values() {
        let data = b"t,rate\n0,1\n1,NA\n2,\n3,NaN\n4,n/a\n5,6\n";
        let e = read(data, "x.csv", &ReadOptions::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "x.csv:3: column 'rate': missing value \"NA\", expected a number \
             (use --missing skip|interpolate)"
        );
        let o = |m| ReadOptions {
            missing: m,
            ..ReadOptions::default()
        };
        let rec = read(data, "x.csv", &o(Missing::Skip)).unwrap();
        assert_eq!(rec.values, [1.0, 6.0]);
        assert_eq!(rec.summary.skipped, 4);
        let rec = read(data, "x.csv", &o(Missing::Interpolate)).unwrap();
        assert_eq!(rec.values, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(rec.summary.interpolated, 4);
        // a first line of missing words is data, not a header
        let rec = read(b"NA\n2\n", "x.csv", &o(Missing::Skip)).unwrap();
        assert_eq!(rec.values, [2.0]);
        // and a timestamp must still be a number
        let e = read(b"t,rate\n0,1\nNA,2\n", "x.csv", &o(Missing::Skip)).unwrap_err();
        assert!(matches!(e, ReadError::BadTime { line: 3, .. }), "{e}");
    }
}
