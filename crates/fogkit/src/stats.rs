//! Summary statistics: compensated sums, streaming mean/variance/min/max.

pub(crate) mod lanes;

/// Neumaier's compensated summation (an improved Kahan sum).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NeumaierSum {
    sum: f64,
    comp: f64,
}

impl NeumaierSum {
    /// Add one value.
    #[inline]
    pub fn add(&mut self, v: f64) {
        let t = self.sum + v;
        // the larger magnitude first: (big − t) + small (selected, not
        // branched on: the branch follows the data)
        let (big, small) = if self.sum.abs() >= v.abs() {
            (self.sum, v)
        } else {
            (v, self.sum)
        };
        self.comp += (big - t) + small;
        self.sum = t;
    }

    /// Adds every value of `xs`, in order, to each of the `sums`: the
    /// same states, bit for bit, as [`NeumaierSum::add`] of each value to
    /// each sum, in about half the operations. Knuth's branch-free TwoSum
    /// finds the same exact rounding error that Neumaier's `(big − t) +
    /// small` does whenever nothing overflows; where a state ends up not
    /// finite, the values are added again by `add`, so even its
    /// infinities and NaNs are the same.
    ///
    /// # Examples
    /// ```
    /// use fogkit::stats::NeumaierSum;
    /// let xs = [1.0, 1e100, 1.0, -1e100, 0.1];
    /// let mut one = NeumaierSum::default();
    /// for &v in &xs { one.add(v); }
    /// let mut both = [NeumaierSum::default(), one];
    /// NeumaierSum::add_all(&mut both, &xs);
    /// assert_eq!(both[0], one);
    /// ```
    pub fn add_all<const K: usize>(sums: &mut [NeumaierSum; K], xs: &[f64]) {
        let mut s: [f64; K] = std::array::from_fn(|k| sums[k].sum);
        let mut c: [f64; K] = std::array::from_fn(|k| sums[k].comp);
        for &v in xs {
            for k in 0..K {
                let t = s[k] + v;
                c[k] += two_sum_err(s[k], v, t);
                s[k] = t;
            }
        }
        if s.iter().chain(&c).all(|v| v.is_finite()) {
            for k in 0..K {
                sums[k] = NeumaierSum {
                    sum: s[k],
                    comp: c[k],
                };
            }
        } else {
            for sum in sums.iter_mut() {
                for &v in xs {
                    sum.add(v);
                }
            }
        }
    }

    /// The compensated sum.
    ///
    /// # Examples
    /// ```
    /// use fogkit::stats::NeumaierSum;
    /// let mut s = NeumaierSum::default();
    /// for v in [1.0, 1e100, 1.0, -1e100] { s.add(v); }
    /// assert_eq!(s.sum(), 2.0);
    /// ```
    pub fn sum(&self) -> f64 {
        self.sum + self.comp
    }

    /// The compensated sum of `values`.
    ///
    /// # Examples
    /// ```
    /// use fogkit::stats::NeumaierSum;
    /// assert_eq!(NeumaierSum::of([1.0, 1e100, 1.0, -1e100]), 2.0);
    /// ```
    pub fn of(values: impl IntoIterator<Item = f64>) -> f64 {
        let mut s = NeumaierSum::default();
        for v in values {
            s.add(v);
        }
        s.sum()
    }
}

/// The exact rounding error (s + y) − t of t = fl(s + y), by Knuth's
/// TwoSum: the number Neumaier's `(big − t) + small` gives, without its
/// branch (both exact when nothing overflows).
#[inline(always)]
pub(crate) fn two_sum_err(s: f64, y: f64, t: f64) -> f64 {
    let bp = t - s;
    (s - (t - bp)) + (y - bp)
}

/// The median of `v` (reordered in place): the middle value, or halfway
/// between the two middle values (computed without overflow); `None` for
/// an empty slice.
///
/// # Examples
/// ```
/// use fogkit::stats::median;
/// assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
/// assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), Some(2.5));
/// assert_eq!(median(&mut []), None);
/// ```
pub fn median(v: &mut [f64]) -> Option<f64> {
    let n = v.len();
    if n == 0 {
        return None;
    }
    let (lo, &mut mid, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    if n % 2 == 1 {
        Some(mid)
    } else {
        let below = lo.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(below + (mid - below) / 2.0)
    }
}

/// Streaming count, mean, unbiased variance, min and max (Welford's update).
#[derive(Debug, Clone, Copy)]
pub struct Summary {
    n: u64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl Default for Summary {
    fn default() -> Self {
        Summary {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
        }
    }
}

impl Summary {
    /// Add one value.
    #[inline]
    pub fn add(&mut self, v: f64) {
        self.n += 1;
        let d = v - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (v - self.mean);
        self.min = self.min.min(v);
        self.max = self.max.max(v);
    }

    /// A summary of a slice.
    ///
    /// # Examples
    /// ```
    /// use fogkit::stats::Summary;
    /// let s = Summary::of(&[1.0, 2.0, 3.0, 4.0]);
    /// assert_eq!(s.mean(), 2.5);
    /// assert!((s.variance() - 5.0 / 3.0).abs() < 1e-15);
    /// assert_eq!((s.min(), s.max()), (1.0, 4.0));
    /// ```
    pub fn of(x: &[f64]) -> Self {
        let [s] = Summary::of_columns([x]);
        s
    }

    /// `[Summary::of(a), Summary::of(b)]`, the same bits, in one loop per
    /// pass over both columns (twice the additions in flight, which is
    /// what bounds each column's loop).
    ///
    /// # Panics
    /// If the columns' lengths differ.
    ///
    /// # Examples
    /// ```
    /// use fogkit::stats::Summary;
    /// let (a, b) = ([1.0, 2.0, 3.0, 4.0], [0.5, -1.0, 8.0, 2.0]);
    /// let [sa, sb] = Summary::of_pair(&a, &b);
    /// assert_eq!(sa.mean().to_bits(), Summary::of(&a).mean().to_bits());
    /// assert_eq!(sb.variance().to_bits(), Summary::of(&b).variance().to_bits());
    /// ```
    pub fn of_pair(a: &[f64], b: &[f64]) -> [Summary; 2] {
        assert_eq!(a.len(), b.len(), "Summary::of_pair: columns of one length");
        Summary::of_columns([a, b])
    }

    /// [`Summary::of`] of each of `cols` (of one length).
    fn of_columns<const C: usize>(cols: [&[f64]; C]) -> [Summary; C] {
        Summary::settle_zeros(lanes::summaries(cols), cols)
    }

    /// [`Summary::of_columns`] on the array lanes, whatever the processor.
    #[cfg(test)]
    fn of_columns_plain<const C: usize>(cols: [&[f64]; C]) -> [Summary; C] {
        Summary::settle_zeros(lanes::summaries_plain(cols), cols)
    }

    /// The lanes' summaries with the sign of each zero extreme settled.
    fn settle_zeros<const C: usize>(mut out: [Summary; C], cols: [&[f64]; C]) -> [Summary; C] {
        for (s, x) in out.iter_mut().zip(cols) {
            if s.min == 0.0 || s.max == 0.0 {
                // a zero extreme: its sign is the sequential fold's (the
                // lanes' `min`/`max` leave the sign of a tie of zeros to
                // the instructions)
                (s.min, s.max) = x
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                        (a.min(v), b.max(v))
                    });
            }
        }
        out
    }

    /// Combine with the summary of the values that follow (Chan, Golub &
    /// LeVeque's pairwise update), so a record can be summarised chunk by
    /// chunk with [`Summary::of`] without holding it: the result agrees
    /// with the summary of the whole to rounding (a few 1e-16 relative).
    ///
    /// # Examples
    /// ```
    /// use fogkit::stats::Summary;
    /// let x = [1.0, 2.0, 3.0, 4.0, 10.0];
    /// let mut s = Summary::of(&x[..2]);
    /// s.merge(&Summary::of(&x[2..]));
    /// let whole = Summary::of(&x);
    /// assert_eq!(s.count(), 5);
    /// assert!((s.mean() - whole.mean()).abs() < 1e-15);
    /// assert!((s.variance() - whole.variance()).abs() < 1e-14);
    /// assert_eq!((s.min(), s.max()), (1.0, 10.0));
    /// ```
    pub fn merge(&mut self, other: &Summary) {
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *other;
            return;
        }
        let (na, nb) = (self.n as f64, other.n as f64);
        let n = na + nb;
        let d = other.mean - self.mean;
        self.mean += d * (nb / n);
        self.m2 += other.m2 + d * d * (na * nb / n);
        self.n += other.n;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// The summary of `x` formed as a reader delivers it: [`Summary::of`]
    /// of each `chunk` samples, merged in order ([`Summary::merge`]). The
    /// CLI's `stats` reads [`READ_CHUNK`](crate::io::READ_CHUNK) samples at
    /// a time, so `of_chunks(x, READ_CHUNK)` is its summary to the last
    /// bit (a chunk of 0 is taken as the whole).
    ///
    /// # Examples
    /// ```
    /// use fogkit::stats::Summary;
    /// let x: Vec<f64> = (0..1000).map(|i| (i as f64).sqrt()).collect();
    /// let mut s = Summary::default();
    /// for c in x.chunks(64) {
    ///     s.merge(&Summary::of(c));
    /// }
    /// let t = Summary::of_chunks(&x, 64);
    /// assert_eq!((s.mean(), s.variance()), (t.mean(), t.variance()));
    /// ```
    pub fn of_chunks(x: &[f64], chunk: usize) -> Self {
        let mut s = Summary::default();
        for c in x.chunks(chunk.max(1).min(x.len().max(1))) {
            s.merge(&Summary::of(c));
        }
        s
    }

    /// Number of values.
    pub fn count(&self) -> u64 {
        self.n
    }
    /// Mean (NaN when empty).
    pub fn mean(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.mean
        }
    }
    /// Unbiased sample variance, divided by n − 1 (NaN for fewer than 2 values).
    pub fn variance(&self) -> f64 {
        if self.n < 2 {
            f64::NAN
        } else {
            self.m2 / (self.n - 1) as f64
        }
    }
    /// Smallest value.
    pub fn min(&self) -> f64 {
        self.min
    }
    /// Largest value.
    pub fn max(&self) -> f64 {
        self.max
    }
}

/// Block length of [`block_sum`].
const BLOCK: usize = 4096;

/// Σ f(x_i): plain sums over blocks of 4096 in 4 lanes, block totals
/// added with Neumaier's compensation (the sums of `Summary::of`, whose
/// own loops are in module `lanes`).
fn block_sum(x: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    let mut total = NeumaierSum::default();
    for block in x.chunks(BLOCK) {
        total.add(block_lanes(block, &f));
    }
    total.sum()
}

/// One block's sum of f in 4 lanes, folded as (l₀ + l₁) + (l₂ + l₃), the
/// tail added after.
#[inline(always)]
fn block_lanes(block: &[f64], f: &impl Fn(f64) -> f64) -> f64 {
    let mut lanes = [0.0f64; 4];
    let mut it = block.chunks_exact(4);
    for c in &mut it {
        for k in 0..4 {
            lanes[k] += f(c[k]);
        }
    }
    let mut s = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
    for &v in it.remainder() {
        s += f(v);
    }
    s
}

/// Samples in a window of `w_s` seconds at `fs` Hz: round(w_s·fs) (0: the
/// window is shorter than one sample).
pub fn window_len(w_s: f64, fs: f64) -> usize {
    (w_s * fs).round() as usize
}

/// Bias stability, GJB 2426-style: the unbiased standard deviation (n − 1)
/// of the means of consecutive, non-overlapping windows of `window`
/// samples (e.g. 10 s of data). A last partial window is not used. `None`
/// when fewer than two full windows fit.
///
/// # Examples
/// ```
/// use fogkit::stats::bias_stability;
/// // window means 1, 3, 5 (the trailing 9 is a partial window): std = 2
/// let x = [0.0, 2.0, 2.0, 4.0, 4.0, 6.0, 9.0];
/// assert_eq!(bias_stability(&x, 2), Some(2.0));
/// assert_eq!(bias_stability(&x, 4), None);
/// ```
pub fn bias_stability(x: &[f64], window: usize) -> Option<f64> {
    if window == 0 {
        return None;
    }
    let mut s = Summary::default();
    for w in x.chunks_exact(window) {
        s.add(block_sum(w, |v| v) / window as f64);
    }
    (s.count() >= 2).then(|| s.variance().sqrt())
}

/// [`bias_stability`] computed as the samples arrive, holding one running
/// window sum instead of the record: push the record in chunks of any size,
/// then read [`BiasStabilityStream::value`]. Each window's sum is formed
/// exactly as [`bias_stability`] forms it (the same blocks, lanes and
/// compensated block totals, in the same order), so the result is
/// bit-identical to it for any chunking.
///
/// # Examples
/// ```
/// use fogkit::stats::{bias_stability, BiasStabilityStream};
/// let x: Vec<f64> = (0..10_000).map(|i| ((i * 7919) % 101) as f64).collect();
/// let mut s = BiasStabilityStream::new(300);
/// for c in x.chunks(777) {
///     s.push(c);
/// }
/// assert_eq!(s.value(), bias_stability(&x, 300));
/// assert_eq!(s.windows(), 33);
/// ```
#[derive(Debug, Clone)]
pub struct BiasStabilityStream {
    window: usize,
    /// Position in the window.
    q: usize,
    /// Position in the block, the block's length and its part summed in
    /// lanes (a multiple of 4).
    o: usize,
    lb: usize,
    exact: usize,
    lanes: [f64; 4],
    /// The block's sum once past its lanes.
    s: f64,
    total: NeumaierSum,
    means: Summary,
}

impl BiasStabilityStream {
    /// A stream for windows of `window` samples (0: never a value).
    pub fn new(window: usize) -> Self {
        let mut b = BiasStabilityStream {
            window,
            q: 0,
            o: 0,
            lb: 0,
            exact: 0,
            lanes: [0.0; 4],
            s: 0.0,
            total: NeumaierSum::default(),
            means: Summary::default(),
        };
        b.start_block();
        b
    }

    fn start_block(&mut self) {
        self.o = 0;
        self.lb = (self.window - self.q).min(BLOCK);
        self.exact = self.lb - self.lb % 4;
        self.lanes = [0.0; 4];
    }

    /// Push the next samples.
    pub fn push(&mut self, x: &[f64]) {
        if self.window == 0 {
            return;
        }
        for &v in x {
            let o = self.o;
            if o < self.exact {
                self.lanes[o % 4] += v;
            } else {
                if o == self.exact {
                    let l = &self.lanes;
                    self.s = (l[0] + l[1]) + (l[2] + l[3]);
                }
                self.s += v;
            }
            self.o += 1;
            self.q += 1;
            if self.o == self.lb {
                if self.exact == self.lb {
                    let l = &self.lanes;
                    self.s = (l[0] + l[1]) + (l[2] + l[3]);
                }
                self.total.add(self.s);
                if self.q == self.window {
                    self.means.add(self.total.sum() / self.window as f64);
                    self.total = NeumaierSum::default();
                    self.q = 0;
                }
                self.start_block();
            }
        }
    }

    /// Whole windows so far.
    pub fn windows(&self) -> u64 {
        self.means.count()
    }

    /// The bias stability of the whole windows so far ([`bias_stability`]);
    /// `None` with fewer than two.
    pub fn value(&self) -> Option<f64> {
        (self.means.count() >= 2).then(|| self.means.variance().sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// add_all (TwoSum) leaves the states `add` (Neumaier's branch) does,
    /// bit for bit: values of every size and sign, cancellations, and
    /// overflows (infinities, NaNs) in either order.
    #[test]
    fn add_all_is_add_bit_for_bit() {
        let mut r = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            r
        };
        let bits = |s: &NeumaierSum| (s.sum.to_bits(), s.comp.to_bits());
        for case in 0..400 {
            let n = (next() % 3000) as usize;
            let xs: Vec<f64> = (0..n)
                .map(|_| {
                    let u = next();
                    match case % 4 {
                        // a signal with an offset
                        0 => 236.0 + (u >> 11) as f64 / (1u64 << 53) as f64 - 0.5,
                        // any finite bit pattern
                        1 => f64::from_bits(u).clamp(-1e300, 1e300),
                        // wide range, both signs
                        2 => {
                            ((u >> 11) as f64 - (1u64 << 52) as f64)
                                * 2f64.powi((u % 200) as i32 - 100)
                        }
                        // near overflow
                        _ => {
                            (if u & 1 == 0 { 1.0 } else { -1.0 })
                                * f64::MAX
                                * (0.3 + (u % 7) as f64 / 10.0)
                        }
                    }
                })
                .map(|v| if v.is_nan() { 1.0 } else { v })
                .collect();
            let start = NeumaierSum {
                sum: if case % 3 == 0 { 1e6 } else { 0.0 },
                comp: 0.0,
            };
            let mut want = start;
            for &v in &xs {
                want.add(v);
            }
            let mut got = [start, NeumaierSum::default()];
            NeumaierSum::add_all(&mut got, &xs);
            assert_eq!(bits(&got[0]), bits(&want), "case {case}");
            let mut alone = NeumaierSum::default();
            for &v in &xs {
                alone.add(v);
            }
            assert_eq!(bits(&got[1]), bits(&alone), "case {case}");
        }
    }

    #[test]
    fn batch_summary_equals_streaming_summary() {
        let x: Vec<f64> = (0..10_001)
            .map(|i| 236.0 + ((i * 7919) % 101) as f64 * 0.37 - 18.0)
            .collect();
        let mut w = Summary::default();
        for &v in &x {
            w.add(v);
        }
        let b = Summary::of(&x);
        assert_eq!(b.count(), w.count());
        assert!((b.mean() - w.mean()).abs() <= 1e-12 * w.mean().abs());
        assert!((b.variance() - w.variance()).abs() <= 1e-10 * w.variance());
        assert_eq!((b.min(), b.max()), (w.min(), w.max()));
    }

    #[test]
    fn variance_is_unbiased_and_stable_with_offset() {
        // offset 1e9 would ruin a naive Σx² − n·mean² formula
        let x: Vec<f64> = (0..1000).map(|i| 1e9 + (i % 10) as f64).collect();
        let s = Summary::of(&x);
        // values 0..9 repeated 100×: population variance 8.25, unbiased 8.25·1000/999
        assert!((s.variance() - 8.25 * 1000.0 / 999.0).abs() < 1e-6);
        assert!((s.mean() - (1e9 + 4.5)).abs() < 1e-6);
    }

    /// The streaming bias stability is bit-identical to the whole-buffer
    /// [`bias_stability`] for any chunking and window (across blocks of
    /// 4096, remainders of 0–3, windows of 1 to 3 samples).
    #[test]
    fn streamed_bias_stability_is_bit_identical_to_the_whole_buffer() {
        let x: Vec<f64> = (0..50_003u64)
            .map(|i| 236.0 + ((i * 7919) % 1013) as f64 * 0.37 + 1e-3 * (i as f64).sin())
            .collect();
        for window in [
            1, 2, 3, 5, 100, 4095, 4096, 4097, 4099, 8195, 12_289, 25_001, 50_004,
        ] {
            let want = bias_stability(&x, window);
            for chunk in [1usize, 3, 4096, 65_536, 7777] {
                if chunk == 1 && window > 200 {
                    continue;
                }
                let mut s = BiasStabilityStream::new(window);
                for c in x.chunks(chunk) {
                    s.push(c);
                }
                assert_eq!(
                    s.value().map(f64::to_bits),
                    want.map(f64::to_bits),
                    "window {window}, chunks of {chunk}"
                );
                assert_eq!(s.windows(), (x.len() / window) as u64);
            }
        }
        assert_eq!(BiasStabilityStream::new(0).value(), None);
    }

    /// Summaries merged chunk by chunk agree with the whole-buffer one
    /// within 1e-12 relative (mean, variance), exactly for min and max.
    #[test]
    fn merged_chunk_summaries_match_the_whole_record() {
        let x: Vec<f64> = (0..300_001u64)
            .map(|i| 1e6 + ((i * 7919) % 1013) as f64 * 0.37 + (i as f64 * 1e-4).sin())
            .collect();
        let whole = Summary::of(&x);
        for chunk in [1000, 65_536, 77_777] {
            let mut s = Summary::default();
            for c in x.chunks(chunk) {
                s.merge(&Summary::of(c));
            }
            assert_eq!(s.count(), whole.count());
            assert!((s.mean() - whole.mean()).abs() <= 1e-12 * whole.mean().abs());
            assert!(
                (s.variance() - whole.variance()).abs() <= 1e-12 * whole.variance(),
                "{} vs {}",
                s.variance(),
                whole.variance()
            );
            assert_eq!((s.min(), s.max()), (whole.min(), whole.max()));
        }
    }

    /// `Summary::of` in one pass per sum group gives the bits of the
    /// pass-per-sum form it replaced (each sum alone, then a sequential
    /// min/max fold), signed zeros and NaN included.
    #[test]
    fn fused_passes_are_the_separate_passes() {
        fn reference(x: &[f64]) -> Summary {
            let n = x.len();
            let mean = block_sum(x, |v| v) / n as f64;
            let m2 = block_sum(x, |v| (v - mean) * (v - mean));
            let corr = block_sum(x, |v| v - mean) / n as f64;
            let (min, max) = x
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            Summary {
                n: n as u64,
                mean: mean + corr,
                m2: m2 - corr * corr * n as f64,
                min,
                max,
            }
        }
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for n in [1usize, 2, 3, 5, 4095, 4096, 4097, 10_001, 70_003] {
            for kind in 0..5 {
                let x: Vec<f64> = (0..n)
                    .map(|i| {
                        let r = next();
                        match kind {
                            0 => (r >> 11) as f64 * 1e-10 - 400.0,
                            1 => {
                                if r % 3 == 0 {
                                    -0.0
                                } else if r % 3 == 1 {
                                    0.0
                                } else {
                                    -((r % 5) as f64)
                                }
                            }
                            2 => {
                                if i % 17 == 0 {
                                    f64::NAN
                                } else {
                                    (r % 1000) as f64
                                }
                            }
                            3 => {
                                if r % 2 == 0 {
                                    0.0
                                } else {
                                    -0.0
                                }
                            }
                            _ => f64::from_bits(r) % 1e6,
                        }
                    })
                    .collect();
                // the AVX2 lanes (on a processor with AVX2), the array
                // lanes, and a pair of columns through one loop (this one
                // with its reverse)
                let y: Vec<f64> = x.iter().rev().copied().collect();
                let [pa, pb] = Summary::of_pair(&x, &y);
                let [plain] = Summary::of_columns_plain([&x[..]]);
                let want = reference(&x);
                for (got, want, what) in [
                    (Summary::of(&x), want, "of"),
                    (plain, want, "array lanes"),
                    (pa, want, "pair, first"),
                    (pb, reference(&y), "pair, second"),
                ] {
                    assert_eq!(got.n, want.n);
                    for (p, q) in [
                        (got.mean, want.mean),
                        (got.m2, want.m2),
                        (got.min, want.min),
                        (got.max, want.max),
                    ] {
                        assert!(
                            p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()),
                            "{what}: n {n} kind {kind}: {p} vs {q}"
                        );
                    }
                }
            }
        }
    }
}
