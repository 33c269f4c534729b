//! The paper's pipeline as one stage: despike → detrend → smooth.
//!
//! The order is fixed: spikes first, because a spike biases the group means
//! that the average-point slope is computed from. Each stage is optional
//! ("none"). The pipeline keeps every intermediate column of each sample
//! (`raw`, `despiked`, `trend`, `detrended`, `compensated`, `outlier`) and
//! emits a [`Row`] once all stages have finalised that sample, so its look-
//! ahead is the sum of the stages' look-aheads.

use crate::despike::{HampelConfig, HampelPasses};
use crate::detrend::{DetrendError, DetrendMethod, Detrender, Segment};
use crate::savgol::{SavGol, SavGolError, Smoother};
use crate::stage::{Sample, Stage};
use crate::stats::Summary;

/// Default number of Hampel passes: the second catches bursts that break
/// one pass down (see [`HampelPasses`]).
pub const DEFAULT_DESPIKE_PASSES: usize = 1;

/// What to run.
#[derive(Debug, Clone)]
pub struct PipelineConfig {
    /// Hampel despiking and its number of passes, or none.
    pub despike: Option<(HampelConfig, usize)>,
    /// Detrending method, or none.
    pub detrend: Option<DetrendMethod>,
    /// Smoother design and number of passes, or none.
    pub smooth: Option<(SavGol, usize)>,
}

impl Default for PipelineConfig {
    /// The paper's pipeline with fogkit's defaults: Hampel (two passes),
    /// segmented average-point detrending with 1500-sample segments, one
    /// SG5 pass.
    fn default() -> Self {
        PipelineConfig {
            despike: Some((HampelConfig::default(), DEFAULT_DESPIKE_PASSES)),
            detrend: Some(DetrendMethod::Segmented(1500)),
            smooth: Some((SavGol::sg5(), 1)),
        }
    }
}

/// An invalid pipeline configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PipelineError {
    /// Bad despiker settings.
    #[error("{0}")]
    Despike(#[from] crate::despike::HampelError),
    /// Bad detrender settings.
    #[error("{0}")]
    Detrend(#[from] DetrendError),
    /// Bad smoother settings.
    #[error("{0}")]
    Smooth(#[from] SavGolError),
}

impl PipelineError {
    /// The `fogkit compensate` flag(s) (and Python keyword arguments) that
    /// set what is wrong, e.g. `--despike-passes`.
    pub fn flag(&self) -> &'static str {
        use crate::despike::HampelError;
        match self {
            PipelineError::Despike(HampelError::NoPasses | HampelError::TooManyPasses { .. }) => {
                "--despike-passes"
            }
            PipelineError::Despike(_) => "--despike-window/--despike-threshold/--despike-block",
            PipelineError::Detrend(_) => "--segment",
            PipelineError::Smooth(SavGolError::ZeroPasses | SavGolError::TooManyPasses { .. }) => {
                "--passes"
            }
            PipelineError::Smooth(_) => "--smooth/--passes",
        }
    }
}

/// One sample through every stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// 0-based sample number.
    pub index: u64,
    /// The input sample.
    pub raw: f64,
    /// After despiking (the raw value unless it was an outlier).
    pub despiked: f64,
    /// Whether the despiker flagged the sample.
    pub outlier: bool,
    /// The trend removed.
    pub trend: f64,
    /// Despiked minus trend.
    pub detrended: f64,
    /// After smoothing: the pipeline's output.
    pub compensated: f64,
}

impl Row {
    /// The first column that is not finite, with its value (finite input
    /// can overflow: a segment mean of values near `f64::MAX`).
    pub fn first_non_finite(&self) -> Option<(&'static str, f64)> {
        [
            ("despiked value", self.despiked),
            ("trend", self.trend),
            ("detrended value", self.detrended),
            ("compensated value", self.compensated),
        ]
        .into_iter()
        .find(|(_, v)| !v.is_finite())
    }
}

/// Samples per block of [`CompensateTally`]'s summaries: the reading
/// chunk, so the raw column's summary is the one `fogkit stats` gives the
/// same input ([`Summary::of_chunks`] with [`READ_CHUNK`](crate::io::READ_CHUNK)).
pub const TALLY_BLOCK: usize = crate::io::READ_CHUNK;

/// The running figures of a compensation (report.json, `fogkit batch`):
/// the raw and compensated summaries and the outliers by sign.
///
/// The summaries are those of [`Summary::of_chunks`] with
/// [`TALLY_BLOCK`]: each block of rows (by index, whatever the pieces the
/// rows come in) is summarised by [`Summary::of`] (two compensated passes)
/// and merged in order, so the figures do not depend on how the rows were
/// delivered, and a record is not held.
///
/// # Examples
/// ```
/// use fogkit::pipeline::{CompensateTally, Pipeline, PipelineConfig};
/// use fogkit::stats::Summary;
/// let x: Vec<f64> = (0..100_000).map(|i| (i as f64 * 0.1).sin()).collect();
/// let mut p = Pipeline::new(&PipelineConfig::default()).unwrap();
/// let mut t = CompensateTally::default();
/// p.run_pieces(&x, 7_777, |c| {
///     t.add_columns(c);
///     Ok::<(), ()>(())
/// })
/// .unwrap();
/// let raw = t.raw();
/// assert_eq!(raw.count(), 100_000);
/// assert_eq!(raw.mean(), Summary::of_chunks(&x, fogkit::pipeline::TALLY_BLOCK).mean());
/// ```
#[derive(Debug, Clone, Default)]
pub struct CompensateTally {
    /// The raw column's summary of the blocks done.
    raw_done: Summary,
    /// The compensated column's summary of the blocks done.
    compensated_done: Summary,
    /// The rows of the block being filled.
    raw_block: Vec<f64>,
    compensated_block: Vec<f64>,
    /// Samples the despiker replaced.
    pub outliers: u64,
    /// Of those, the ones above the replacing median (positive spikes).
    pub outliers_up: u64,
}

/// Merge the summaries of a whole block of rows into `done` (raw,
/// compensated): both columns in one loop per pass (`Summary::of_pair`,
/// the bits of `Summary::of`).
fn merge_block(done: [&mut Summary; 2], raw: &[f64], compensated: &[f64]) {
    let [r, c] = Summary::of_pair(raw, compensated);
    let [raw_done, compensated_done] = done;
    raw_done.merge(&r);
    compensated_done.merge(&c);
}

impl CompensateTally {
    /// Count one row (rows come in order).
    #[inline]
    pub fn add(&mut self, r: &Row) {
        self.push_values(&[r.raw], &[r.compensated]);
        self.outliers += r.outlier as u64;
        self.outliers_up += (r.outlier && r.raw > r.despiked) as u64;
    }

    /// Count the rows of `c` (they follow the rows counted so far).
    pub fn add_columns(&mut self, c: &Columns) {
        self.push_values(&c.raw, &c.compensated);
        // (outliers are rare: the values are read at them only, in the
        // runs of 64 flags that have one, found by an OR that vectorises)
        const RUN: usize = 64;
        for (k, run) in c.outlier.chunks(RUN).enumerate() {
            if !run.iter().fold(false, |a, &o| a | o) {
                continue;
            }
            for (j, _) in run.iter().enumerate().filter(|(_, &o)| o) {
                let j = k * RUN + j;
                self.outliers += 1;
                self.outliers_up += (c.raw[j] > c.despiked[j]) as u64;
            }
        }
    }

    fn push_values(&mut self, mut raw: &[f64], mut comp: &[f64]) {
        debug_assert_eq!(raw.len(), comp.len());
        while !raw.is_empty() {
            let room = TALLY_BLOCK - self.raw_block.len();
            if self.raw_block.is_empty() && raw.len() >= TALLY_BLOCK {
                // a whole block in place (no copy)
                let (r, rest) = raw.split_at(TALLY_BLOCK);
                let (c, crest) = comp.split_at(TALLY_BLOCK);
                merge_block([&mut self.raw_done, &mut self.compensated_done], r, c);
                (raw, comp) = (rest, crest);
                continue;
            }
            let k = room.min(raw.len());
            self.raw_block.extend_from_slice(&raw[..k]);
            self.compensated_block.extend_from_slice(&comp[..k]);
            (raw, comp) = (&raw[k..], &comp[k..]);
            if self.raw_block.len() == TALLY_BLOCK {
                merge_block(
                    [&mut self.raw_done, &mut self.compensated_done],
                    &self.raw_block,
                    &self.compensated_block,
                );
                self.raw_block.clear();
                self.compensated_block.clear();
            }
        }
    }

    /// The raw column's summary (of the rows counted so far).
    pub fn raw(&self) -> Summary {
        let mut s = self.raw_done;
        s.merge(&Summary::of(&self.raw_block));
        s
    }

    /// The compensated column's summary (of the rows counted so far).
    pub fn compensated(&self) -> Summary {
        let mut s = self.compensated_done;
        s.merge(&Summary::of(&self.compensated_block));
        s
    }

    /// Rows counted.
    pub fn count(&self) -> u64 {
        self.raw_done.count() + self.raw_block.len() as u64
    }
}

impl Sample for Row {
    fn value(&self) -> f64 {
        self.compensated
    }
}

/// Rows in columns: what [`Pipeline::push_columns`] emits, one entry per
/// sample in each column, rows `first_index`, `first_index + 1`, … (the
/// [`Row`]s of [`Stage::push`], laid out so that each column is a slice:
/// statistics and writers run over a column without gathering it).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Columns {
    /// The index of the first row.
    pub first_index: u64,
    /// The input samples.
    pub raw: Vec<f64>,
    /// After despiking.
    pub despiked: Vec<f64>,
    /// Whether the despiker flagged the sample.
    pub outlier: Vec<bool>,
    /// The trend removed.
    pub trend: Vec<f64>,
    /// Despiked minus trend.
    pub detrended: Vec<f64>,
    /// After smoothing: the pipeline's output.
    pub compensated: Vec<f64>,
}

impl Columns {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.raw.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.raw.is_empty()
    }

    /// Empty every column (keeping their memory).
    pub fn clear(&mut self) {
        self.raw.clear();
        self.despiked.clear();
        self.outlier.clear();
        self.trend.clear();
        self.detrended.clear();
        self.compensated.clear();
    }

    /// Row `j` (0-based within these columns).
    #[inline]
    pub fn row(&self, j: usize) -> Row {
        Row {
            index: self.first_index + j as u64,
            raw: self.raw[j],
            despiked: self.despiked[j],
            outlier: self.outlier[j],
            trend: self.trend[j],
            detrended: self.detrended[j],
            compensated: self.compensated[j],
        }
    }

    /// The rows, in order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = Row> + '_ {
        (0..self.len()).map(|j| self.row(j))
    }

    /// The first row with a column that is not finite
    /// ([`Row::first_non_finite`]).
    ///
    /// Only the `compensated` column is scanned whole (then, when it has a
    /// value that is not finite, every column row by row): a row whose
    /// despiked value, trend or detrended value is not finite has a
    /// compensated value that is not finite either. Despiked − trend is
    /// then ±inf or NaN, and each smoothing pass gives each output a
    /// non-zero weight on its own input (the centre weight of the
    /// Savitzky–Golay interior formula, the hat-matrix diagonal of the
    /// edge fits, h_ii ≥ 1/n), so ±inf times it, plus anything, is not
    /// finite: no finite compensated value can hide one.
    pub fn first_non_finite(&self) -> Option<Row> {
        // the exponent bits all set: infinite or NaN (an OR over the
        // column, which vectorises; `all` would stop at each value)
        const EXP: u64 = 0x7ff0_0000_0000_0000;
        let bad = self
            .compensated
            .iter()
            .fold(0u64, |a, v| a | ((v.to_bits() & EXP) == EXP) as u64);
        if bad == 0 {
            return None;
        }
        self.rows().find(|r| r.first_non_finite().is_some())
    }
}

/// The pipeline stage.
///
/// # Examples
/// ```
/// use fogkit::pipeline::{Pipeline, PipelineConfig};
/// use fogkit::Stage;
/// let x: Vec<f64> = (0..3000).map(|i| 100.0 + 0.01 * i as f64 + if i == 1234 { 500.0 } else { 0.0 }).collect();
/// let mut p = Pipeline::new(&PipelineConfig::default()).unwrap();
/// let rows = p.run(&x);
/// assert_eq!(rows.len(), 3000);
/// assert!(rows[1234].outlier);
/// assert!((rows[1234].compensated - rows[1233].compensated).abs() < 1.0);
/// ```
#[derive(Debug, Clone)]
pub struct Pipeline {
    despike: Option<HampelPasses>,
    detrend: Option<Detrender>,
    smooth: Option<Smoother>,
    /// The columns of the samples pushed but not yet emitted: `raw` of
    /// every one, `despiked`/`outlier` of those the despiker has emitted,
    /// `trend`/`detrended` of those the detrender has emitted (each
    /// stage emits in order, one output per input, so these are prefixes
    /// of the same run of samples, starting at `first_index`).
    wait: Columns,
    /// [`Stage::push`]'s columns, turned into rows.
    scratch_c: Columns,
    segments: Vec<Segment>,
}

impl Pipeline {
    /// Build the stages of `cfg`.
    pub fn new(cfg: &PipelineConfig) -> Result<Self, PipelineError> {
        Ok(Pipeline {
            despike: cfg
                .despike
                .map(|(c, p)| HampelPasses::new(c, p))
                .transpose()?,
            detrend: cfg.detrend.map(Detrender::new).transpose()?,
            smooth: cfg
                .smooth
                .clone()
                .map(|(d, p)| Smoother::new(d, p))
                .transpose()?,
            wait: Columns::default(),
            scratch_c: Columns::default(),
            segments: Vec::new(),
        })
    }

    /// The labels of the stages that run, e.g. `["despike:hampel:7:4", …]`.
    pub fn labels(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(s) = &self.despike {
            v.push(s.label());
        }
        if let Some(s) = &self.detrend {
            v.push(s.label());
        }
        if let Some(s) = &self.smooth {
            v.push(s.label());
        }
        v
    }

    /// The detrender's segments completed so far (all after `finish`).
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Take the completed segments out (for long streams).
    pub fn take_segments(&mut self) -> Vec<Segment> {
        std::mem::take(&mut self.segments)
    }

    /// [`Stage::push`] into columns: append the rows that are now final
    /// to `out` (whose `first_index` is set when it is empty; otherwise
    /// the rows continue it). The same rows as `push`, for any split of
    /// the input.
    pub fn push_columns(&mut self, input: &[f64], out: &mut Columns) {
        self.step(input, false, out);
    }

    /// [`Stage::finish`] into columns (see [`Pipeline::push_columns`]).
    pub fn finish_columns(&mut self, out: &mut Columns) {
        self.step(&[], true, out);
    }

    /// The whole record `x`: pushed `chunk` samples at a time, then
    /// finished; `f` is given each push's rows (the finish's last), in
    /// order, and its first error ends the run.
    pub fn run_pieces<E>(
        &mut self,
        x: &[f64],
        chunk: usize,
        mut f: impl FnMut(&Columns) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut cols = Columns::default();
        for piece in x.chunks(chunk.max(1)) {
            cols.clear();
            self.push_columns(piece, &mut cols);
            f(&cols)?;
        }
        cols.clear();
        self.finish_columns(&mut cols);
        f(&cols)
    }

    /// One push (or, with `end`, the finish) through the stages, a slice
    /// at a time, column by column, in `out` itself: the samples waiting
    /// from earlier pushes and this input go to the end of `out`'s
    /// columns, each stage's outputs (the next of the samples waiting for
    /// it, in order) are appended to its columns in bulk, and what the
    /// last stage has not completed (only the stages' look-ahead, a short
    /// tail) is moved back to wait. Each value is written once.
    fn step(&mut self, input: &[f64], end: bool, out: &mut Columns) {
        let w = &mut self.wait;
        if out.is_empty() {
            out.first_index = w.first_index;
        }
        debug_assert_eq!(out.first_index + out.len() as u64, w.first_index);
        // the waiting tails (ragged: each column as far as its stage got)
        let despike_from = out.despiked.len() + w.despiked.len();
        let smooth_from = out.detrended.len() + w.detrended.len();
        let done = out.len();
        out.raw.extend_from_slice(&w.raw);
        out.raw.extend_from_slice(input);
        out.despiked.extend_from_slice(&w.despiked);
        out.outlier.extend_from_slice(&w.outlier);
        out.trend.extend_from_slice(&w.trend);
        out.detrended.extend_from_slice(&w.detrended);
        // 1. despike: the despiked values of the next samples
        match &mut self.despike {
            Some(h) => h.step_columns(input, end, &mut out.despiked, &mut out.outlier),
            None => {
                out.despiked.extend_from_slice(input);
                out.outlier.resize(out.despiked.len(), false);
            }
        }
        debug_assert!(out.despiked.len() <= out.raw.len(), "one output per input");
        // 2. detrend the despiked values not yet fed
        let fresh = &out.despiked[despike_from..];
        match &mut self.detrend {
            Some(d) => {
                d.push_columns(fresh, &mut out.trend, &mut out.detrended);
                if end {
                    d.finish_columns(&mut out.trend, &mut out.detrended);
                }
                self.segments.extend(d.take_segments());
            }
            None => {
                out.trend.resize(out.trend.len() + fresh.len(), 0.0);
                out.detrended.extend_from_slice(fresh);
            }
        }
        debug_assert!(
            out.detrended.len() <= out.despiked.len(),
            "one output per input"
        );
        // 3. smooth the detrended values not yet fed: the rows it
        // completes are the rows of `out` (its outputs continue them)
        let fresh = &out.detrended[smooth_from..];
        match &mut self.smooth {
            Some(s) => {
                s.push(fresh, &mut out.compensated);
                if end {
                    s.finish(&mut out.compensated);
                }
            }
            None => out.compensated.extend_from_slice(fresh),
        }
        let c = out.compensated.len();
        debug_assert!(c <= out.detrended.len(), "one output per input");
        // the rest waits
        keep_tail(&mut out.raw, c, &mut w.raw);
        keep_tail(&mut out.despiked, c, &mut w.despiked);
        keep_tail(&mut out.outlier, c, &mut w.outlier);
        keep_tail(&mut out.trend, c, &mut w.trend);
        keep_tail(&mut out.detrended, c, &mut w.detrended);
        w.first_index += (c - done) as u64;
        if end {
            debug_assert!(w.raw.is_empty() && w.despiked.is_empty() && w.detrended.is_empty());
            w.first_index = 0;
        }
    }
}

/// Move `v[at..]` into `tail` (replacing what it held) and cut `v` there.
fn keep_tail<T: Copy>(v: &mut Vec<T>, at: usize, tail: &mut Vec<T>) {
    tail.clear();
    tail.extend_from_slice(&v[at..]);
    v.truncate(at);
}

impl Pipeline {
    /// [`Pipeline::step`] with the rows appended to `out` as [`Row`]s.
    fn step_rows(&mut self, input: &[f64], end: bool, out: &mut Vec<Row>) {
        let mut c = std::mem::take(&mut self.scratch_c);
        c.clear();
        self.step(input, end, &mut c);
        out.extend(c.rows());
        self.scratch_c = c;
    }
}

impl Stage for Pipeline {
    type Out = Row;

    fn push(&mut self, input: &[f64], out: &mut Vec<Row>) {
        self.step_rows(input, false, out);
    }

    fn finish(&mut self, out: &mut Vec<Row>) {
        self.step_rows(&[], true, out);
    }

    fn lookahead(&self) -> usize {
        let a = self.despike.as_ref().map_or(0, |s| s.lookahead());
        let b = self.detrend.as_ref().map_or(0, |s| s.lookahead());
        let c = self.smooth.as_ref().map_or(0, |s| s.lookahead());
        a.saturating_add(b).saturating_add(c)
    }

    fn label(&self) -> String {
        self.labels().join(",")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage::Stage;

    /// The tally's summaries are `Summary::of_chunks` with `TALLY_BLOCK`
    /// to the bit, whatever the pieces the rows come in (pieces that
    /// straddle blocks, whole blocks, single rows), and the columns are
    /// the rows of `Stage::push`.
    #[test]
    fn tally_is_blockwise_for_any_pieces() {
        let n = 3 * TALLY_BLOCK + 12_345;
        let x: Vec<f64> = (0..n)
            .map(|i| 1e3 + (i as f64 * 0.013).sin() * 7.0 + if i % 4099 == 0 { 90.0 } else { 0.0 })
            .collect();
        let cfg = PipelineConfig::default();
        let rows = Pipeline::new(&cfg).unwrap().run(&x);
        let comp: Vec<f64> = rows.iter().map(|r| r.compensated).collect();
        let want_raw = Summary::of_chunks(&x, TALLY_BLOCK);
        let want_comp = Summary::of_chunks(&comp, TALLY_BLOCK);
        for pieces in [
            vec![1usize, 7, 1000],
            vec![TALLY_BLOCK],
            vec![2 * TALLY_BLOCK + 3],
            vec![n],
        ] {
            let mut p = Pipeline::new(&cfg).unwrap();
            let (mut c, mut t) = (Columns::default(), CompensateTally::default());
            let mut got = Vec::new();
            let (mut pos, mut k) = (0, 0);
            while pos < n {
                let end = (pos + pieces[k % pieces.len()]).min(n);
                c.clear();
                p.push_columns(&x[pos..end], &mut c);
                t.add_columns(&c);
                got.extend(c.rows());
                (pos, k) = (end, k + 1);
            }
            c.clear();
            p.finish_columns(&mut c);
            t.add_columns(&c);
            got.extend(c.rows());
            assert_eq!(got, rows);
            assert_eq!(t.count(), n as u64);
            for (a, b) in [(t.raw(), want_raw), (t.compensated(), want_comp)] {
                assert_eq!(a.mean().to_bits(), b.mean().to_bits());
                assert_eq!(a.variance().to_bits(), b.variance().to_bits());
                assert_eq!((a.min(), a.max()), (b.min(), b.max()));
            }
            let outliers = rows.iter().filter(|r| r.outlier).count() as u64;
            assert!(outliers > 0);
            assert_eq!(t.outliers, outliers);
            let up = rows
                .iter()
                .filter(|r| r.outlier && r.raw > r.despiked)
                .count() as u64;
            assert!(up > 0 && up < outliers);
            assert_eq!(t.outliers_up, up);
        }
    }

    /// The columns' check finds the first row with any column not
    /// finite (the rows' own check) for every stage combination, when
    /// values near the f64 limit overflow the stages' sums at various
    /// places; and nothing on finite results.
    #[test]
    fn first_non_finite_is_the_rows_check() {
        use crate::despike::HampelConfig;
        use crate::savgol::SavGol;
        let despikes = [
            None,
            Some((HampelConfig::default(), 1)),
            Some((HampelConfig::default(), 2)),
        ];
        let detrends = [
            None,
            Some(DetrendMethod::Segmented(40)),
            Some(DetrendMethod::LeastSquares(40)),
            Some(DetrendMethod::Classic),
        ];
        let smooths = [
            None,
            Some((SavGol::sg5(), 1)),
            Some((SavGol::sg5(), 3)),
            Some((SavGol::new(9, 4).unwrap(), 1)),
        ];
        let mut found = 0;
        for despike in &despikes {
            for detrend in &detrends {
                for smooth in &smooths {
                    let cfg = PipelineConfig {
                        despike: *despike,
                        detrend: *detrend,
                        smooth: smooth.clone(),
                    };
                    for at in [None, Some(0), Some(3), Some(57), Some(118), Some(119)] {
                        let mut x: Vec<f64> = (0..120).map(|i| (i as f64 * 0.3).sin()).collect();
                        if let Some(at) = at {
                            // a run of huge values: their sums overflow
                            for k in at..(at + 6).min(x.len()) {
                                x[k] = if k % 2 == 0 { f64::MAX } else { f64::MAX * 0.9 };
                            }
                        }
                        let mut p = Pipeline::new(&cfg).unwrap();
                        let mut check = |c: &Columns| {
                            let want = c
                                .rows()
                                .find(|r| r.first_non_finite().is_some())
                                .map(|r| r.index);
                            assert_eq!(
                                c.first_non_finite().map(|r| r.index),
                                want,
                                "{cfg:?} at {at:?}"
                            );
                            found += want.is_some() as usize;
                        };
                        for piece in [&x[..50], &x[50..]] {
                            let mut c = Columns::default();
                            p.push_columns(piece, &mut c);
                            check(&c);
                        }
                        let mut c = Columns::default();
                        p.finish_columns(&mut c);
                        check(&c);
                    }
                }
            }
        }
        assert!(found > 50, "overflows were produced: {found}");
    }
}
