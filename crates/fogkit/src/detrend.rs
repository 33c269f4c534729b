//! Average-point detrending (the paper's eq. 6) — classic and segmented —
//! and least-squares segmented detrending for comparison.
//!
//! **Classic** (paper §3, eq. 6): for n samples, group 1 is the first ⌈n/2⌉
//! samples and group 2 the rest; with P1, P2 their means the slope is
//! K = (P2 − P1)/(n/2) per sample. The trend is K·(i − c) with
//! c = (n − 1)/2 the mean index, so only the slope is removed and the
//! record keeps its mean.
//!
//! **Segmented** (the paper's improvement): the same on consecutive segments
//! of `len` samples (default 1500), each with its own K and its own centre
//! c_j, so every segment keeps its mean (the bias a north-finder needs). A
//! last piece shorter than half a segment joins the segment before it; a
//! record shorter than one segment is one segment (see [`crate::segment`]).
//! The trend is not forced to be continuous at segment joints: each segment
//! is detrended about its own mean, as the paper's Figure 2 shows.
//!
//! **Least squares**: the ordinary least-squares line of each segment (same
//! segmentation), K = Σ(i − c)(x_i − x̄) / Σ(i − c)², for comparison.
//!
//! A one-sample segment has K = 0 (its second group is empty).

use crate::segment::block_end;
use crate::stage::{Sample, Stage};
use crate::stats::lanes::{self, X4Op, X4};
use crate::stats::NeumaierSum;
use std::fmt;

/// The smallest segment length accepted (a shorter one cannot give a
/// meaningful slope from two groups of two).
pub const MIN_SEGMENT: usize = 4;

/// Which detrending method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DetrendMethod {
    /// The paper's average-point method on the whole record.
    Classic,
    /// Average-point method per segment of this many samples.
    Segmented(usize),
    /// Least-squares line per segment of this many samples.
    LeastSquares(usize),
}

impl fmt::Display for DetrendMethod {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DetrendMethod::Classic => write!(f, "classic"),
            DetrendMethod::Segmented(n) => write!(f, "segmented:{n}"),
            DetrendMethod::LeastSquares(n) => write!(f, "lsq:{n}"),
        }
    }
}

/// Errors of the detrender's configuration.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DetrendError {
    /// The segment length is below [`MIN_SEGMENT`].
    #[error("segment length must be at least {MIN_SEGMENT} samples, found {0}")]
    SegmentTooShort(usize),
}

/// One segment of a detrended record and its slope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Index of the segment's first sample.
    pub start: usize,
    /// Number of samples.
    pub len: usize,
    /// Slope K, input units per sample.
    pub slope: f64,
    /// Centre c of the trend line (mean index of the segment), samples.
    pub centre: f64,
    /// Mean of the segment's input, input units.
    pub mean: f64,
}

impl Segment {
    /// The trend value at sample `i` (absolute index): K·(i − c).
    pub fn trend_at(&self, i: usize) -> f64 {
        self.slope * (i as f64 - self.centre)
    }
}

/// What the detrender emits per sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detrended {
    /// The trend removed at this sample, input units.
    pub trend: f64,
    /// Input minus trend.
    pub value: f64,
}

impl Sample for Detrended {
    fn value(&self) -> f64 {
        self.value
    }
}

/// The average-point slope of `x` (paper eq. 6): K = (P2 − P1)/(n/2) with
/// group 1 the first ⌈n/2⌉ samples. Returns 0 for fewer than two samples.
///
/// # Examples
/// ```
/// use fogkit::detrend::average_point_slope;
/// // even n: groups [1,2] and [3,4], K = (3.5 − 1.5)/2 = 1
/// assert_eq!(average_point_slope(&[1.0, 2.0, 3.0, 4.0]), 1.0);
/// // odd n: groups [0,1,2] and [3,4]: P1 = 1, P2 = 3.5, K = 2.5/2.5 = 1
/// assert_eq!(average_point_slope(&[0.0, 1.0, 2.0, 3.0, 4.0]), 1.0);
/// ```
pub fn average_point_slope(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 2 {
        return 0.0;
    }
    let n1 = n.div_ceil(2);
    let p1 = mean(&x[..n1]);
    let p2 = mean(&x[n1..]);
    (p2 - p1) / (n as f64 / 2.0)
}

/// [`average_point_slope`] and the mean of `x`, in one pass (the three
/// compensated sums run side by side, each as alone: the same bits).
fn average_point_slope_and_mean(x: &[f64]) -> (f64, f64) {
    let n = x.len();
    if n < 2 {
        return (0.0, mean(x));
    }
    let n1 = n.div_ceil(2);
    // the sum of all is that of the first half until the second begins
    let mut a = [NeumaierSum::default()];
    NeumaierSum::add_all(&mut a, &x[..n1]);
    let [a] = a;
    let mut b_all = [NeumaierSum::default(), a];
    NeumaierSum::add_all(&mut b_all, &x[n1..]);
    let [b, all] = b_all;
    let p1 = a.sum() / n1 as f64;
    let p2 = b.sum() / (n - n1) as f64;
    ((p2 - p1) / (n as f64 / 2.0), all.sum() / n as f64)
}

/// [`average_point_slope_and_mean`] of four segments of `len` ≥ 2 samples,
/// `x[at[k]..at[k] + len]`, on four lanes (one segment each): the same
/// operations in the same order as four calls, so the same bits, with four
/// of the (latency-bound) compensated additions in flight instead of one
/// or two. `None` for a segment whose sums are not all finite (the call
/// then adds its values again by `NeumaierSum::add`, as
/// [`NeumaierSum::add_all`] does).
fn average_point_four(x: &[f64], at: [usize; 4], len: usize) -> [Option<(f64, f64)>; 4] {
    debug_assert!(len >= 2);
    lanes::run(Four(std::array::from_fn(|k| &x[at[k]..at[k] + len])))
}

/// [`average_point_four`]'s segments (of one length).
struct Four<'a>([&'a [f64]; 4]);

impl X4Op for Four<'_> {
    type Output = [Option<(f64, f64)>; 4];
    #[inline(always)]
    fn run<X: X4>(self, x: X) -> Self::Output {
        let seg = self.0;
        let n = seg[0].len();
        let n1 = n.div_ceil(2);
        let at = |i: usize| x.of_lanes([seg[0][i], seg[1][i], seg[2][i], seg[3][i]]);
        // (s, c) += v by TwoSum (`stats::two_sum_err`), lane by lane
        let add = |(s, c): (X::V, X::V), v: X::V| {
            let t = x.add(s, v);
            let bp = x.sub(t, s);
            let e = x.add(x.sub(s, x.sub(t, bp)), x.sub(v, bp));
            (t, x.add(c, e))
        };
        let zero = (x.splat(0.0), x.splat(0.0));
        let mut a = zero;
        for i in 0..n1 {
            a = add(a, at(i));
        }
        // the sum of all is that of the first half until the second
        // begins
        let (mut b, mut all) = (zero, a);
        for i in n1..n {
            let v = at(i);
            b = add(b, v);
            all = add(all, v);
        }
        let l = |(s, c): (X::V, X::V)| (x.lanes(s), x.lanes(c));
        let (a, b, all) = (l(a), l(b), l(all));
        std::array::from_fn(|k| {
            let parts = [a.0[k], a.1[k], b.0[k], b.1[k], all.0[k], all.1[k]];
            parts.iter().all(|v| v.is_finite()).then(|| {
                let p1 = (a.0[k] + a.1[k]) / n1 as f64;
                let p2 = (b.0[k] + b.1[k]) / (n - n1) as f64;
                (
                    (p2 - p1) / (n as f64 / 2.0),
                    (all.0[k] + all.1[k]) / n as f64,
                )
            })
        })
    }
}

/// The least-squares slope of `x` against its index, per sample.
///
/// # Examples
/// ```
/// use fogkit::detrend::lsq_slope;
/// assert!((lsq_slope(&[1.0, 3.0, 5.0, 7.0]) - 2.0).abs() < 1e-15);
/// ```
pub fn lsq_slope(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 2 {
        return 0.0;
    }
    let c = (n as f64 - 1.0) / 2.0;
    let m = mean(x);
    let mut num = NeumaierSum::default();
    for (i, &v) in x.iter().enumerate() {
        num.add((i as f64 - c) * (v - m));
    }
    // Σ (i − c)² = n(n² − 1)/12
    let nf = n as f64;
    num.sum() / (nf * (nf * nf - 1.0) / 12.0)
}

fn mean(x: &[f64]) -> f64 {
    let mut s = [NeumaierSum::default()];
    NeumaierSum::add_all(&mut s, x);
    s[0].sum() / x.len() as f64
}

/// The detrending stage: classic, segmented or least-squares.
///
/// Look-ahead: one and a half segments for segmented and least-squares (a
/// segment is final only when the short-tail rule can no longer merge the
/// tail into it), the whole record for classic.
///
/// # Examples
/// ```
/// use fogkit::detrend::{Detrender, DetrendMethod};
/// use fogkit::Stage;
/// let x: Vec<f64> = (0..10).map(|i| 5.0 + 0.5 * i as f64).collect();
/// let mut d = Detrender::new(DetrendMethod::Segmented(5)).unwrap();
/// let out = d.run(&x);
/// // each segment keeps its own mean and loses its slope
/// assert!(out[..5].iter().all(|s| (s.value - 6.0).abs() < 1e-12));
/// assert!(out[5..].iter().all(|s| (s.value - 8.5).abs() < 1e-12));
/// assert_eq!(d.segments().len(), 2);
/// ```
#[derive(Debug, Clone)]
pub struct Detrender {
    method: DetrendMethod,
    /// Samples of the segment(s) not yet emitted; `buf[0]` is sample `start`.
    buf: Vec<f64>,
    /// Absolute index of `buf[0]`.
    start: usize,
    segments: Vec<Segment>,
}

impl Detrender {
    /// A detrender for `method`; segment lengths below [`MIN_SEGMENT`] are
    /// rejected.
    pub fn new(method: DetrendMethod) -> Result<Self, DetrendError> {
        match method {
            DetrendMethod::Segmented(n) | DetrendMethod::LeastSquares(n) if n < MIN_SEGMENT => {
                return Err(DetrendError::SegmentTooShort(n))
            }
            _ => {}
        }
        Ok(Detrender {
            method,
            buf: Vec::new(),
            start: 0,
            segments: Vec::new(),
        })
    }

    /// The method.
    pub fn method(&self) -> DetrendMethod {
        self.method
    }

    /// The segments completed so far (all of them after `finish`), in order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Take the completed segments out (for long streams).
    pub fn take_segments(&mut self) -> Vec<Segment> {
        std::mem::take(&mut self.segments)
    }

    fn seg_len(&self) -> Option<usize> {
        match self.method {
            DetrendMethod::Classic => None,
            DetrendMethod::Segmented(n) | DetrendMethod::LeastSquares(n) => Some(n),
        }
    }

    /// [`Stage::push`] into two columns: the trends of the samples now
    /// final appended to `trend`, their detrended values to `value` (the
    /// same numbers as the [`Detrended`] pairs).
    pub fn push_columns(&mut self, input: &[f64], trend: &mut Vec<f64>, value: &mut Vec<f64>) {
        self.push_into(input, &mut (trend, value));
    }

    /// [`Stage::finish`] into two columns (see [`Detrender::push_columns`]).
    pub fn finish_columns(&mut self, trend: &mut Vec<f64>, value: &mut Vec<f64>) {
        self.finish_into(&mut (trend, value));
    }

    /// [`Stage::push`] into either sink.
    fn push_into(&mut self, input: &[f64], out: &mut impl Sink) {
        self.buf.extend_from_slice(input);
        self.drain(false, out);
    }

    /// [`Stage::finish`] into either sink.
    fn finish_into(&mut self, out: &mut impl Sink) {
        self.drain(true, out);
        self.start = 0;
        self.buf.clear();
    }

    /// Emit the `len` buffered samples from `buf[at..]` as one segment
    /// with its average-point slope and mean `fit` (computed here when
    /// `None`; the caller drains the emitted samples from `buf` once, after
    /// its last segment: a drain per segment would move the rest each time).
    fn emit(&mut self, at: usize, len: usize, fit: Option<(f64, f64)>, out: &mut impl Sink) {
        let x = &self.buf[at..at + len];
        let (slope, mean) = match (self.method, fit) {
            (DetrendMethod::LeastSquares(_), _) => (lsq_slope(x), mean(x)),
            (_, Some(fit)) => fit,
            _ => average_point_slope_and_mean(x),
        };
        let seg = Segment {
            start: self.start,
            len,
            slope,
            centre: self.start as f64 + (len as f64 - 1.0) / 2.0,
            mean,
        };
        out.put(x, slope, (len as f64 - 1.0) / 2.0);
        self.segments.push(seg);
        self.start += len;
    }

    fn drain(&mut self, ended: bool, out: &mut impl Sink) {
        let Some(seg) = self.seg_len() else {
            if ended && !self.buf.is_empty() {
                let n = self.buf.len();
                self.emit(0, n, None, out);
                self.buf.clear();
            }
            return;
        };
        // the segments now complete, as (offset in `buf`, length): the
        // input index of `buf[at]` is `start`, the samples seen end at
        // `seen`
        let seen = self.start + self.buf.len();
        let (mut start, mut at) = (self.start, 0);
        let mut spans = Vec::new();
        while let Some(end) = block_end(start, seen, seg, ended) {
            spans.push((at, end - start));
            at += end - start;
            start = end;
        }
        // the average-point fits of runs of four segments of one length at
        // once (the least-squares method fits each in `emit`)
        let mut fits = vec![None; spans.len()];
        if matches!(self.method, DetrendMethod::Segmented(_)) {
            for (four, fit) in spans.chunks_exact(4).zip(fits.chunks_exact_mut(4)) {
                let len = four[0].1;
                if len >= 2 && four.iter().all(|&(_, l)| l == len) {
                    let at = std::array::from_fn(|k| four[k].0);
                    fit.copy_from_slice(&average_point_four(&self.buf, at, len));
                }
            }
        }
        for (&(at, len), &fit) in spans.iter().zip(&fits) {
            self.emit(at, len, fit, out);
        }
        self.buf.drain(..at);
    }
}

/// Where a segment's detrended samples go: the stage's [`Detrended`]
/// pairs, or two columns (trend, value).
trait Sink {
    /// The samples `x` of a segment with `slope` per sample about its
    /// centre `c` (in samples from its start): trend `slope·(k − c)`,
    /// value `x_k − trend`.
    fn put(&mut self, x: &[f64], slope: f64, c: f64);
}

impl Sink for Vec<Detrended> {
    fn put(&mut self, x: &[f64], slope: f64, c: f64) {
        for_index_runs(x, |xs, k| {
            self.extend(xs.iter().zip(k).map(|(&v, &k)| {
                let trend = slope * (k - c);
                Detrended {
                    trend,
                    value: v - trend,
                }
            }));
        });
    }
}

impl Sink for (&mut Vec<f64>, &mut Vec<f64>) {
    fn put(&mut self, x: &[f64], slope: f64, c: f64) {
        put_columns(x, slope, c, self.0, self.1);
    }
}

dispatched! {
/// The columns' [`Sink::put`] on the widest vector unit (`crate::simd`:
/// the same bits on every processor).
fn put_columns<'a>(
    x: &'a [f64],
    slope: f64,
    c: f64,
    trend: &'a mut Vec<f64>,
    value: &'a mut Vec<f64>,
) -> () = put_columns_lanes;
}

#[inline(always)]
fn put_columns_lanes(x: &[f64], slope: f64, c: f64, trend: &mut Vec<f64>, value: &mut Vec<f64>) {
    for_index_runs(x, |xs, k| {
        let tr = |k: f64| slope * (k - c);
        trend.extend(k.iter().map(|&k| tr(k)));
        value.extend(xs.iter().zip(k).map(|(&v, &k)| v - tr(k)));
    });
}

/// Sample offsets 0, 1, 2, … as f64, for [`for_index_runs`].
const INDEX_RUN: usize = 512;

/// `f(run, k)` for each run of up to [`INDEX_RUN`] samples of `x`, with
/// `k` the runs' offsets in `x` as f64 (`k.len() == run.len()`): exactly
/// `index as f64` (integers below 2⁵³ add exactly), without a u64 → f64
/// conversion per sample, which x86-64 has no vector instruction for (so
/// [`Sink::put`]'s loops vectorise).
#[inline(always)]
fn for_index_runs(x: &[f64], mut f: impl FnMut(&[f64], &[f64])) {
    const OFFSETS: [f64; INDEX_RUN] = {
        let mut o = [0.0; INDEX_RUN];
        let mut i = 0;
        while i < INDEX_RUN {
            o[i] = i as f64;
            i += 1;
        }
        o
    };
    let mut k = OFFSETS;
    for run in x.chunks(INDEX_RUN) {
        f(run, &k[..run.len()]);
        for v in &mut k {
            *v += INDEX_RUN as f64;
        }
    }
}

impl Stage for Detrender {
    type Out = Detrended;

    fn push(&mut self, input: &[f64], out: &mut Vec<Detrended>) {
        self.push_into(input, out);
    }

    fn finish(&mut self, out: &mut Vec<Detrended>) {
        self.finish_into(out);
    }

    fn lookahead(&self) -> usize {
        match self.seg_len() {
            Some(n) => n + n.div_ceil(2),
            None => usize::MAX,
        }
    }

    fn label(&self) -> String {
        format!("detrend:{}", self.method)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stage::run_chunked;

    /// Four segments' fits on four lanes (AVX2 where there is AVX2, and on
    /// arrays) are the fits of four calls, bit for bit, or `None` where a
    /// sum is not finite (then the call is what `emit` uses).
    #[test]
    fn four_lanes_are_four_calls() {
        use crate::stats::lanes::{Plain, X4Op};
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for len in [2usize, 3, 4, 7, 1500, 1501] {
            for kind in 0..4 {
                let x: Vec<f64> = (0..4 * len + 3)
                    .map(|i| {
                        let r = next();
                        match kind {
                            0 => 1e4 + (r >> 11) as f64 * 1e-12,
                            1 => (r >> 11) as f64 * if r % 2 == 0 { 1e290 } else { -1e290 },
                            2 if i == 2 * len + 1 => f64::INFINITY,
                            _ => f64::from_bits(r) % 1e9,
                        }
                    })
                    .collect();
                let at = [3, 3 + len, 3 + 2 * len, 3 + 3 * len];
                let segs: [&[f64]; 4] = std::array::from_fn(|k| &x[at[k]..at[k] + len]);
                let lanes = average_point_four(&x, at, len);
                let plain = Four(segs).run(Plain);
                for k in 0..4 {
                    let want = average_point_slope_and_mean(segs[k]);
                    for got in [lanes[k], plain[k]] {
                        match got {
                            Some((s, m)) => assert!(
                                s.to_bits() == want.0.to_bits() && m.to_bits() == want.1.to_bits(),
                                "len {len} kind {kind} segment {k}: {s} {m} vs {want:?}"
                            ),
                            None => assert!(
                                kind == 1
                                    || kind == 2
                                    || !want.0.is_finite()
                                    || !want.1.is_finite(),
                                "len {len} kind {kind} segment {k}: no fit"
                            ),
                        }
                    }
                    assert_eq!(lanes[k].is_some(), plain[k].is_some());
                }
            }
        }
    }

    /// The one-pass slope and mean are the separate ones to the bit.
    #[test]
    fn one_pass_slope_and_mean_are_the_separate_ones() {
        for n in [0usize, 1, 2, 3, 1499, 1500, 2249] {
            let x: Vec<f64> = (0..n)
                .map(|i| 1e5 * ((i as f64) * 0.61).sin() + (i % 13) as f64 * 1e-9 - 3.0)
                .collect();
            let (s, m) = average_point_slope_and_mean(&x);
            assert_eq!(s.to_bits(), average_point_slope(&x).to_bits(), "n {n}");
            assert!(
                m.to_bits() == mean(&x).to_bits() || (n == 0 && m.is_nan()),
                "n {n}"
            );
        }
    }

    #[test]
    fn hand_computed_even() {
        // n = 6: groups [2, 4, 3] and [5, 7, 6]; P1 = 3, P2 = 6, K = 3/3 = 1
        let x = [2.0, 4.0, 3.0, 5.0, 7.0, 6.0];
        assert_eq!(average_point_slope(&x), 1.0);
        let out = Detrender::new(DetrendMethod::Classic).unwrap().run(&x);
        // c = 2.5: trend = i − 2.5
        let want = [-2.5, -1.5, -0.5, 0.5, 1.5, 2.5];
        for (o, w) in out.iter().zip(want) {
            assert_eq!(o.trend, w);
        }
        let m: f64 = out.iter().map(|o| o.value).sum::<f64>() / 6.0;
        assert!((m - 4.5).abs() < 1e-15, "mean kept");
    }

    #[test]
    fn hand_computed_odd() {
        // n = 7: group 1 = first 4 [1, 1, 1, 1] (P1 = 1), group 2 = [8, 8, 8] (P2 = 8)
        // K = 7 / 3.5 = 2
        let x = [1.0, 1.0, 1.0, 1.0, 8.0, 8.0, 8.0];
        assert_eq!(average_point_slope(&x), 2.0);
        let out = Detrender::new(DetrendMethod::Classic).unwrap().run(&x);
        assert_eq!(out[3].trend, 0.0); // c = 3
        assert_eq!(out[0].trend, -6.0);
        assert_eq!(out[6].trend, 6.0);
    }

    #[test]
    fn short_tail_joins_previous_segment() {
        // 10 samples, segments of 4: 4 + 6 (tail of 2 = half a segment stands alone)
        let x: Vec<f64> = (0..10).map(|i| (i * i) as f64).collect();
        let mut d = Detrender::new(DetrendMethod::Segmented(4)).unwrap();
        d.run(&x);
        let lens: Vec<usize> = d.segments().iter().map(|s| s.len).collect();
        assert_eq!(lens, vec![4, 4, 2]);
        // 9 samples: tail of 1 < 2 joins: 4 + 5
        let mut d = Detrender::new(DetrendMethod::Segmented(4)).unwrap();
        d.run(&x[..9]);
        let lens: Vec<usize> = d.segments().iter().map(|s| s.len).collect();
        assert_eq!(lens, vec![4, 5]);
        // second segment = x[4..9] = [16, 25, 36, 49, 64]: n1 = 3, P1 = 77/3, P2 = 56.5
        let k = (56.5 - 77.0 / 3.0) / 2.5;
        assert!((d.segments()[1].slope - k).abs() < 1e-12);
        assert_eq!(d.segments()[1].centre, 6.0);
    }

    #[test]
    fn record_shorter_than_a_segment_is_one_segment() {
        let x = [1.0, 2.0, 4.0];
        let mut d = Detrender::new(DetrendMethod::Segmented(1500)).unwrap();
        d.run(&x);
        assert_eq!(d.segments().len(), 1);
        assert_eq!(d.segments()[0].len, 3);
        // n1 = 2: P1 = 1.5, P2 = 4, K = 2.5 / 1.5
        assert!((d.segments()[0].slope - 2.5 / 1.5).abs() < 1e-15);
    }

    #[test]
    fn removes_exact_lines() {
        for method in [
            DetrendMethod::Classic,
            DetrendMethod::Segmented(7),
            DetrendMethod::LeastSquares(7),
        ] {
            let x: Vec<f64> = (0..50).map(|i| 3.0 - 0.25 * i as f64).collect();
            let mut d = Detrender::new(method).unwrap();
            let out = d.run(&x);
            for seg in d.segments() {
                assert!((seg.slope + 0.25).abs() < 1e-12, "{method}");
                let vals = &out[seg.start..seg.start + seg.len];
                for v in vals {
                    assert!((v.value - seg.mean).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn rejects_short_segments() {
        assert_eq!(
            Detrender::new(DetrendMethod::Segmented(3)).unwrap_err(),
            DetrendError::SegmentTooShort(3)
        );
        assert!(Detrender::new(DetrendMethod::LeastSquares(2)).is_err());
        assert!(Detrender::new(DetrendMethod::Segmented(4)).is_ok());
    }

    #[test]
    fn one_sample_has_zero_slope() {
        let out = Detrender::new(DetrendMethod::Classic).unwrap().run(&[7.0]);
        assert_eq!(
            out,
            vec![Detrended {
                trend: 0.0,
                value: 7.0
            }]
        );
    }

    /// Both sinks write trend `slope·(k − c)` with `k` the sample's index
    /// converted directly (`k as f64`), bit for bit, across index runs.
    #[test]
    fn sinks_are_the_index_formula() {
        for n in [
            0usize,
            1,
            5,
            INDEX_RUN - 1,
            INDEX_RUN,
            INDEX_RUN + 1,
            3 * INDEX_RUN + 17,
        ] {
            let x: Vec<f64> = (0..n)
                .map(|i| ((i * 7919) % 113) as f64 * 0.37 - 9.0)
                .collect();
            for (slope, c) in [(0.013, (n as f64 - 1.0) / 2.0), (-1e-7, 749.5), (3.0, 0.0)] {
                let (mut t, mut v) = (vec![1.0], vec![2.0]);
                (&mut t, &mut v).put(&x, slope, c);
                let mut pairs = Vec::new();
                pairs.put(&x, slope, c);
                assert_eq!((t.len(), v.len(), pairs.len()), (n + 1, n + 1, n));
                for (k, &xk) in x.iter().enumerate() {
                    let trend = slope * (k as f64 - c);
                    let want = [trend.to_bits(), (xk - trend).to_bits()];
                    assert_eq!(
                        [t[k + 1].to_bits(), v[k + 1].to_bits()],
                        want,
                        "n {n} k {k}"
                    );
                    assert_eq!([pairs[k].trend.to_bits(), pairs[k].value.to_bits()], want);
                }
            }
        }
    }

    #[test]
    fn chunking_does_not_change_output() {
        let x: Vec<f64> = (0..1000)
            .map(|i| ((i * 7919) % 113) as f64 + 0.01 * i as f64)
            .collect();
        for method in [
            DetrendMethod::Classic,
            DetrendMethod::Segmented(64),
            DetrendMethod::LeastSquares(50),
        ] {
            let batch = Detrender::new(method).unwrap().run(&x);
            for chunks in [&[1usize][..], &[7, 100, 3], &[999], &[64]] {
                let mut d = Detrender::new(method).unwrap();
                assert_eq!(run_chunked(&mut d, &x, chunks), batch);
            }
        }
    }
}
