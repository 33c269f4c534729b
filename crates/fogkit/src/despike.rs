//! Hampel despiking: replace samples far from their running median.
//!
//! The paper asks for outliers to be detected and removed before smoothing
//! (`PAPER.md` §4: a linear smoother only spreads a spike, leaving 17A/35 of
//! it in place). This module implements the Hampel identifier (Hampel 1974;
//! Pearson 2002, "Outliers in process modeling and identification") with a
//! per-block robust scale. The definition, for a record `x_0 … x_{n−1}`:
//!
//! * **Running median.** Window `W` odd, `W ≥ 3`, `h = (W − 1)/2`. `m_i` is
//!   the *exact* median of `x_{i−h} … x_{i+h}`. At the ends the nearest full
//!   window is used: for `i < h` the window `[0, W)`, for `i > n − 1 − h` the
//!   window `[n − W, n)`. A record shorter than `W` uses the whole record as
//!   every sample's window; the median of an even count is the mean of the
//!   two middle values, `(a + b)/2` (the same convention everywhere).
//! * **Residual.** `d_i = x_i − m_i`.
//! * **Scale per block.** The record is cut into scale blocks by
//!   [`crate::segment::blocks`]`(n, block_len)` (consecutive blocks of
//!   `block_len` samples; a last piece shorter than half a block joins the
//!   block before). For block `b`, `s_b = 1.4826 · median_{i∈b} |d_i|`
//!   (1.4826 · MAD estimates σ of Gaussian noise; Rousseeuw & Croux 1993).
//!   A block scale is used rather than the MAD of each 7-sample window: a
//!   7-sample MAD is so noisy that it flags far too many clean samples.
//! * **Degenerate blocks (`MAD = 0`).** More than half of the block sits
//!   exactly on its running median (constant or coarsely quantised flat
//!   data). Flagging every `|d_i| > 0` would flag every single-LSB step, so
//!   the scale falls back to the block's RMS residual,
//!   `s_b = sqrt(mean_{i∈b} d_i²)`. Nonzero residuals of one size are then
//!   flagged only if they are rare: fewer than `1/T²` of the block (4.9 %
//!   at `T = 4.5`). So isolated spikes on constant data are still removed,
//!   while ±1 LSB dither on flat quantised data is kept once it touches
//!   more than `1/T²` of the samples (Gaussian σ ≳ 0.26 LSB). If every
//!   residual is 0, `s_b = 0` and nothing can be flagged.
//! * **Floor.** Finally `s_b = max(s_b, min_scale)`; `min_scale = 0` (the
//!   default) disables the floor. For quantised flat data a floor of about
//!   one quantisation step keeps all small steps unflagged.
//! * **Flag and replace.** Sample `i` of block `b` is an outlier when
//!   `|d_i| > T · s_b`; an outlier's output value is `m_i`, any other
//!   sample's is `x_i` unchanged.
//!
//! **Defaults** ([`HampelConfig::default`]): `W = 15`, `T = 4.5`,
//! `block_len = 1500`, `min_scale = 0`. The threshold was chosen on white
//! Gaussian noise (σ = 20, quantised to integers) with single and
//! 2–3-sample spikes of either sign. The residual `x_i − m_i` of clean noise
//! has heavier tails than its MAD suggests (it is exactly 0 for the sample
//! that *is* the median), so with `W = 7`, `T = 4` already flags ≈ 0.2 % of
//! clean samples and `T = 3` ≈ 1.8 %. At `W = 7, T = 4.5`, measured by the
//! `despike` benchmark:
//!
//! * false positives: **0.055 %** of 10⁷ spike-free samples (target
//!   ≤ 0.1 %), and 0.054 % of the clean samples of a spiky record;
//! * detection, spike amplitudes uniform in 6σ … 20σ: 99.9 % of single
//!   spikes, 99.8 % of 2-sample and 99.2 % of 3-sample bursts (99.5 % of
//!   all spike samples of a mixed record; target ≥ 99 %);
//! * detection at exactly 6σ: 96.7 %, 93.9 % and 84.3 %. With three of the
//!   seven window samples displaced, the median is the largest of four
//!   clean ones, which eats about σ of the spike.
//!
//! The window is 15, not 7, because of bursts that come close together: a
//! window of W samples breaks down when more than ⌊W/2⌋ of them are spikes
//! (the median is then a spike value). On the simulator's paper preset
//! (3 × 1 h, 24 spikes/min of 1–3 samples, `examples/quality.rs`) the
//! spike samples left with an error above 5σ after the pipeline are 83 of
//! 8597 for W = 7, 44 for W = 9, 10 for W = 11 and none for W = 15 (worst
//! 3.4σ), and the clean samples flagged are 0.054 % (W = 7), 0.012 %
//! (W = 11) and 0.005 % (W = 15). With the median networks W = 15 costs
//! about 1.3× W = 7 (`benches/despike.rs`).
//!
//! The `quality_*` integration tests check the targets on 10⁶ seeded
//! samples.
//!
//! **Streaming.** [`Hampel`] is a [`Stage`]. A block is emitted once it is
//! final (the short-tail rule can no longer merge the next piece into it),
//! so its look-ahead is `block_len + ⌈block_len/2⌉ − 1` samples (2249 for
//! the defaults), which also covers the median's `h`. Streaming output is
//! bit-identical to batch output for any chunking: both run the same
//! per-block code on the same values. A push that completes at least
//! 65536 samples of whole blocks inside its input slice (a batch `run`, or
//! [`Hampel::despike_into`]) despikes them in parallel on rayon's pool,
//! straight from the input slice and into the output vector. It makes no
//! copy of the record and gives the same numbers.
//!
//! **Inputs** must be finite (the readers reject NaN). A NaN does not panic
//! but gives unspecified flags for its block. Medians for `W` = 3 … 15
//! use branch-free selection networks (min/max only, so they vectorise
//! across output positions); for `W` = 11, 13, 15 one network gives two
//! neighbouring medians, from the middle two of the `W − 1` samples their
//! windows share. Other windows up to 63 keep a sorted window updated by a
//! branch-free min/max pass, longer ones a sorted window with
//! binary-search insert/remove (both `O(W)` per sample). All are exact; a
//! zero median of a window holding both `−0.0` and `+0.0` may come out
//! with either sign, depending on `W` and the position, but batch and
//! streaming agree bit for bit. The block MAD is an `O(block_len)`
//! selection (`select_nth_unstable`).

use crate::segment::block_end;
use crate::stage::{Sample, Stage};

/// Default window `W` (samples, odd).
pub const DEFAULT_WINDOW: usize = 15;
/// Default threshold `T`, in units of the block scale `s_b`.
pub const DEFAULT_THRESHOLD: f64 = 4.5;
/// Default scale-block length (samples), the paper's segment length.
pub const DEFAULT_BLOCK_LEN: usize = 1500;
/// Consistency factor from the MAD to σ of Gaussian noise, `1/Φ⁻¹(3/4)`
/// (Rousseeuw & Croux 1993).
pub const MAD_TO_SIGMA: f64 = 1.4826;

/// Errors of an invalid Hampel configuration or median window.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HampelError {
    /// The window must be odd (so that it has a centre).
    #[error("despike window must be odd, got {0}")]
    EvenWindow(usize),
    /// The Hampel window must be at least 3 samples.
    #[error("despike window must be at least 3, got {0}")]
    WindowTooSmall(usize),
    /// The threshold must be finite and positive.
    #[error("despike threshold must be finite and positive, got {0}")]
    BadThreshold(f64),
    /// The scale floor must be finite and non-negative.
    #[error("despike min_scale must be finite and non-negative, got {0}")]
    BadMinScale(f64),
    /// A scale block must hold at least one window.
    #[error("despike scale block ({block_len} samples) must be at least the window ({window})")]
    BlockTooShort {
        /// The requested block length.
        block_len: usize,
        /// The window.
        window: usize,
    },
    /// At least one pass is needed.
    #[error("despike passes must be at least 1, got 0")]
    NoPasses,
    /// More than [`MAX_PASSES`](crate::stage::MAX_PASSES) passes.
    #[error("despike passes must be at most {max}, got {found}")]
    TooManyPasses {
        /// The count asked for.
        found: usize,
        /// The maximum, [`MAX_PASSES`](crate::stage::MAX_PASSES).
        max: usize,
    },
}

/// Configuration of the Hampel despiker (see the [module docs](self) for
/// the definition).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HampelConfig {
    /// Median window `W` (odd, ≥ 3).
    pub window: usize,
    /// Threshold `T`: an outlier has `|x_i − m_i| > T · s_b`.
    pub threshold: f64,
    /// Scale-block length (≥ `window`).
    pub block_len: usize,
    /// Floor of the block scale `s_b` (≥ 0; 0 disables it).
    pub min_scale: f64,
}

impl Default for HampelConfig {
    /// `W = 15`, `T = 4.5`, `block_len = 1500`, `min_scale = 0`.
    fn default() -> Self {
        HampelConfig {
            window: DEFAULT_WINDOW,
            threshold: DEFAULT_THRESHOLD,
            block_len: DEFAULT_BLOCK_LEN,
            min_scale: 0.0,
        }
    }
}

impl HampelConfig {
    /// Check the configuration.
    ///
    /// # Examples
    /// ```
    /// use fogkit::despike::{HampelConfig, HampelError};
    /// assert!(HampelConfig::default().validate().is_ok());
    /// let even = HampelConfig { window: 6, ..Default::default() };
    /// assert_eq!(even.validate(), Err(HampelError::EvenWindow(6)));
    /// let t = HampelConfig { threshold: 0.0, ..Default::default() };
    /// assert_eq!(t.validate(), Err(HampelError::BadThreshold(0.0)));
    /// ```
    pub fn validate(&self) -> Result<(), HampelError> {
        if self.window < 3 {
            return Err(HampelError::WindowTooSmall(self.window));
        }
        if self.window % 2 == 0 {
            return Err(HampelError::EvenWindow(self.window));
        }
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(HampelError::BadThreshold(self.threshold));
        }
        if !(self.min_scale.is_finite() && self.min_scale >= 0.0) {
            return Err(HampelError::BadMinScale(self.min_scale));
        }
        if self.block_len < self.window {
            return Err(HampelError::BlockTooShort {
                block_len: self.block_len,
                window: self.window,
            });
        }
        Ok(())
    }
}

/// One despiked sample: the output value and whether it was an outlier.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Despiked {
    /// `m_i` for an outlier, else the input `x_i` unchanged.
    pub value: f64,
    /// Whether `|x_i − m_i| > T · s_b`.
    pub outlier: bool,
}

impl Sample for Despiked {
    fn value(&self) -> f64 {
        self.value
    }
}

/// The exact moving median with the Hampel end rule: `m_i` = median of
/// `x[i−h ..= i+h]`, the nearest full window at the ends, the whole record
/// when `x.len() < window` (even count: mean of the two middle values).
/// `window` must be odd (1 gives `x` back).
///
/// # Examples
/// ```
/// use fogkit::despike::moving_median;
/// let m = moving_median(&[1.0, 9.0, 2.0, 8.0, 3.0, 7.0], 3).unwrap();
/// assert_eq!(m, vec![2.0, 2.0, 8.0, 3.0, 7.0, 7.0]);
/// // shorter than the window: the median of the whole record (even count)
/// assert_eq!(moving_median(&[4.0, 1.0], 3).unwrap(), vec![2.5, 2.5]);
/// assert!(moving_median(&[1.0], 4).is_err());
/// ```
pub fn moving_median(x: &[f64], window: usize) -> Result<Vec<f64>, HampelError> {
    let mut out = Vec::new();
    moving_median_into(x, window, &mut out)?;
    Ok(out)
}

/// [`moving_median`] into `out`, which is cleared and refilled (its
/// capacity is reused).
///
/// # Examples
/// ```
/// use fogkit::despike::moving_median_into;
/// let mut out = Vec::new();
/// moving_median_into(&[5.0, 0.0, 5.0, 5.0, 0.0], 3, &mut out).unwrap();
/// assert_eq!(out, vec![5.0, 5.0, 5.0, 5.0, 5.0]);
/// ```
pub fn moving_median_into(x: &[f64], window: usize, out: &mut Vec<f64>) -> Result<(), HampelError> {
    if window % 2 == 0 {
        return Err(HampelError::EvenWindow(window));
    }
    let n = x.len();
    let h = window / 2;
    out.clear();
    if n == 0 {
        return Ok(());
    }
    if n < window {
        let mut tmp = x.to_vec();
        out.resize(n, median_of(&mut tmp));
        return Ok(());
    }
    out.resize(n, 0.0);
    let mut sorted = Vec::new();
    centred_medians(x, window, &mut out[h..n - h], &mut sorted);
    let (first, last) = (out[h], out[n - 1 - h]);
    out[..h].fill(first);
    out[n - h..].fill(last);
    Ok(())
}

/// The Hampel despiker as a streaming [`Stage`] (see the
/// [module docs](self)). One configuration, cheap state: build one per
/// channel.
#[derive(Debug, Clone)]
pub struct Hampel {
    cfg: HampelConfig,
    /// Raw samples with global indices `tail_base .. seen`.
    tail: Vec<f64>,
    tail_base: usize,
    /// First sample not yet emitted (the start of the next scale block).
    next: usize,
    /// Samples pushed so far.
    seen: usize,
    scratch: Scratch,
    /// Scratch: a joined range of tail and input.
    join: Vec<f64>,
}

/// Per-thread scratch buffers of the block computations.
#[derive(Debug, Clone, Default)]
struct Scratch {
    /// Running medians of one block.
    med: Vec<f64>,
    /// `|d|` bit patterns of one block, for the MAD.
    abs: Vec<u64>,
    /// The sorted window of the general moving median.
    sorted: Vec<f64>,
}

/// Pushes that complete at least this many samples of whole blocks inside
/// one input slice are despiked in parallel (rayon); the numbers are the
/// same either way.
const PAR_MIN_SAMPLES: usize = 1 << 16;

impl Hampel {
    /// Validate `cfg` and build a despiker.
    ///
    /// # Examples
    /// ```
    /// use fogkit::despike::{Hampel, HampelConfig};
    /// use fogkit::Stage;
    /// let mut h = Hampel::new(HampelConfig { window: 7, block_len: 10, ..Default::default() }).unwrap();
    /// let mut x = vec![0.0, 1.0, -1.0, 2.0, 0.0, -2.0, 1.0, 0.0, -1.0, 1.0, 2.0, -1.0];
    /// x[5] = 50.0;
    /// let out = h.run(&x);
    /// assert!(out[5].outlier);
    /// assert_eq!(out[5].value, 0.0); // the median of x[2..9]
    /// assert_eq!(out.iter().filter(|s| s.outlier).count(), 1);
    /// assert!(Hampel::new(HampelConfig { window: 4, ..Default::default() }).is_err());
    /// ```
    pub fn new(cfg: HampelConfig) -> Result<Hampel, HampelError> {
        cfg.validate()?;
        Ok(Hampel {
            cfg,
            tail: Vec::new(),
            tail_base: 0,
            next: 0,
            seen: 0,
            scratch: Scratch::default(),
            join: Vec::new(),
        })
    }

    /// The validated configuration.
    pub fn config(&self) -> &HampelConfig {
        &self.cfg
    }

    /// Batch: despike the whole record `x` and append its outputs to `out`
    /// (push all, then finish; the state is reset afterwards). Same numbers
    /// as any chunked streaming of `x`. Large records are processed in
    /// parallel on rayon's pool.
    ///
    /// # Examples
    /// ```
    /// use fogkit::despike::{Hampel, HampelConfig};
    /// let mut h = Hampel::new(HampelConfig::default()).unwrap();
    /// let mut x: Vec<f64> = (0..3000).map(|i| ((i * 7919) % 41) as f64 - 20.0).collect();
    /// x[1234] += 500.0;
    /// let mut out = Vec::new();
    /// h.despike_into(&x, &mut out);
    /// assert_eq!(out.len(), 3000);
    /// assert!(out[1234].outlier && out[1234].value.abs() <= 20.0);
    /// ```
    pub fn despike_into(&mut self, x: &[f64], out: &mut Vec<Despiked>) {
        out.reserve(x.len());
        self.push(x, out);
        self.finish(out);
    }

    fn reset(&mut self) {
        self.tail.clear();
        self.tail_base = 0;
        self.next = 0;
        self.seen = 0;
    }

    /// Despike the block `[s, e)`. `n` is the record length when the input
    /// has ended (`None` while streaming: then `e + h ≤ seen`). The data
    /// are `tail` (from `tail_base`) followed by `input` (from `in_base`).
    fn process_block(
        &mut self,
        s: usize,
        e: usize,
        n: Option<usize>,
        input: &[f64],
        in_base: usize,
        out: &mut Vec<Despiked>,
    ) {
        let h = self.cfg.window / 2;
        // The x range this block needs: [lo, hi).
        let lo = s.saturating_sub(h);
        let hi = match n {
            Some(n) => (e + h).min(n),
            None => e + h,
        };
        let xw = gather(
            &self.tail,
            self.tail_base,
            input,
            in_base,
            lo,
            hi,
            &mut self.join,
        );
        let sc = &mut self.scratch;
        sc.med.clear();
        sc.med.resize(e - s, 0.0);
        block_medians(xw, lo, s, n, self.cfg.window, &mut sc.med, &mut sc.sorted);
        let xb = &xw[s - lo..e - lo];
        let limit = block_limit(&self.cfg, xb, &sc.med, &mut sc.abs);
        emit(xb, &sc.med, limit, out);
    }
}

impl Stage for Hampel {
    type Out = Despiked;

    fn push(&mut self, input: &[f64], out: &mut Vec<Despiked>) {
        let len = self.cfg.block_len;
        let h = self.cfg.window / 2;
        let in_base = self.seen;
        self.seen += input.len();
        let mut emitted = false;
        while let Some(end) = block_end(self.next, self.seen, len, false) {
            // Always true when block_len ≥ W; checked so that the medians of
            // the block are certainly final.
            if end + h > self.seen {
                break;
            }
            emitted = true;
            if self.next.saturating_sub(h) >= in_base {
                // Whole final blocks inside `input`: in parallel when many.
                // Block j is final once seen ≥ start_j + len + ⌈len/2⌉.
                let nb = (self.seen - self.next - len - len.div_ceil(2)) / len + 1;
                if nb * len >= PAR_MIN_SAMPLES {
                    bulk(&self.cfg, input, in_base, self.next, nb, out);
                    self.next += nb * len;
                    continue;
                }
            }
            self.process_block(self.next, end, None, input, in_base, out);
            self.next = end;
        }
        // Keep the samples from `next − h` on.
        let keep = self.next.saturating_sub(h);
        if keep >= in_base {
            self.tail.clear();
            self.tail.extend_from_slice(&input[keep - in_base..]);
            self.tail_base = keep;
        } else {
            if emitted && keep > self.tail_base {
                self.tail.drain(..keep - self.tail_base);
                self.tail_base = keep;
            }
            self.tail.extend_from_slice(input);
        }
    }

    fn finish(&mut self, out: &mut Vec<Despiked>) {
        let n = self.seen;
        let len = self.cfg.block_len;
        while let Some(end) = block_end(self.next, n, len, true) {
            self.process_block(self.next, end, Some(n), &[], n, out);
            self.next = end;
        }
        self.reset();
    }

    /// `block_len + ⌈block_len/2⌉ − 1`: sample `i` is emitted once sample
    /// `i + lookahead` has been pushed (a block is final when the short-tail
    /// rule can no longer merge the next piece into it; the median's `h`
    /// is covered since `block_len ≥ W`).
    fn lookahead(&self) -> usize {
        let len = self.cfg.block_len;
        (len + len.div_ceil(2) - 1).max(self.cfg.window / 2)
    }

    /// `despike:hampel:W:T`, e.g. `despike:hampel:7:4.5`.
    fn label(&self) -> String {
        format!("despike:hampel:{}:{}", self.cfg.window, self.cfg.threshold)
    }
}

/// The global range `[lo, hi)` of the concatenation `tail ++ input` as one
/// slice (borrowed when it lies in one of them, else joined into `join`).
fn gather<'a>(
    tail: &'a [f64],
    tail_base: usize,
    input: &'a [f64],
    in_base: usize,
    lo: usize,
    hi: usize,
    join: &'a mut Vec<f64>,
) -> &'a [f64] {
    if lo >= in_base {
        &input[lo - in_base..hi - in_base]
    } else if hi <= in_base {
        &tail[lo - tail_base..hi - tail_base]
    } else {
        join.clear();
        join.extend_from_slice(&tail[lo - tail_base..]);
        join.extend_from_slice(&input[..hi - in_base]);
        join
    }
}

/// Running medians `med[k] = m_{s+k}` for `k < med.len()`, by the end rules
/// of the module docs. `xs` holds the samples with global indices from
/// `base` on, at least `[s − h, s + med.len() + h)` clamped to the record;
/// `n` is the record length if the input has ended (else the range must
/// not reach the last `h` samples of the record).
fn block_medians(
    xs: &[f64],
    base: usize,
    s: usize,
    n: Option<usize>,
    w: usize,
    med: &mut [f64],
    sorted: &mut Vec<f64>,
) {
    let h = w / 2;
    let e = s + med.len();
    if let Some(n) = n {
        if n < w {
            // The whole record is every sample's window.
            let mut tmp = xs[..n - base].to_vec();
            med.fill(median_of(&mut tmp));
            return;
        }
    }
    let cap = match n {
        Some(n) => n - h,
        None => e,
    };
    let c0 = s.max(h);
    let c1 = e.min(cap);
    if c1 > c0 {
        centred_medians(
            &xs[c0 - h - base..c1 + h - base],
            w,
            &mut med[c0 - s..c1 - s],
            sorted,
        );
    }
    if s < h {
        // Start: the window [0, W).
        med[..h.min(e) - s].fill(start_median(xs, base, w, sorted));
    }
    if let Some(n) = n {
        if e > n - h {
            // End: the window [n − W, n).
            let mut one = [0.0];
            centred_medians(&xs[n - w - base..n - base], w, &mut one, sorted);
            med[(n - h).max(s) - s..].fill(one[0]);
        }
    }
}

/// The median of the first window `[0, W)` (`xs` starts at `base = 0`).
fn start_median(xs: &[f64], base: usize, w: usize, sorted: &mut Vec<f64>) -> f64 {
    debug_assert_eq!(base, 0);
    let mut one = [0.0];
    centred_medians(&xs[..w], w, &mut one, sorted);
    one[0]
}

/// Append the outputs of one block: outlier iff `|x − m| > limit`.
fn emit(x: &[f64], m: &[f64], limit: f64, out: &mut Vec<Despiked>) {
    out.extend(x.iter().zip(m).map(|(&xi, &mi)| despiked(xi, mi, limit)));
}

#[inline(always)]
fn despiked(xi: f64, mi: f64, limit: f64) -> Despiked {
    let outlier = (xi - mi).abs() > limit;
    Despiked {
        value: if outlier { mi } else { xi },
        outlier,
    }
}

/// `T · s_b` of one block (`x`, `m` of equal length): `s_b = 1.4826 · MAD`,
/// the RMS residual when that is 0, floored at `min_scale`.
fn block_limit(cfg: &HampelConfig, x: &[f64], m: &[f64], abs: &mut Vec<u64>) -> f64 {
    cfg.threshold * block_scale(x, m, cfg.min_scale, abs)
}

/// `s_b = 1.4826 · median |x − m|`, the RMS residual when that is 0, then
/// floored at `min_scale`.
fn block_scale(x: &[f64], m: &[f64], min_scale: f64, abs: &mut Vec<u64>) -> f64 {
    let n = x.len();
    if n == 0 {
        return min_scale;
    }
    // For non-negative floats the bit patterns order like the values, and
    // integer selection is faster than a float comparator.
    abs.clear();
    abs.extend(x.iter().zip(m).map(|(&a, &b)| (a - b).abs().to_bits()));
    let k = n / 2;
    let (lower, &mut upper, _) = abs.select_nth_unstable(k);
    let upper = f64::from_bits(upper);
    let mad = if n % 2 == 1 {
        upper
    } else {
        (max_of_bits(lower) + upper) / 2.0
    };
    let mut scale = MAD_TO_SIGMA * mad;
    if scale == 0.0 {
        let ss: f64 = x
            .iter()
            .zip(m)
            .map(|(&a, &b)| (a - b) * (a - b))
            .sum::<f64>();
        scale = (ss / n as f64).sqrt();
    }
    scale.max(min_scale)
}

/// The largest of non-negative float bit patterns, as a float (0 if empty).
fn max_of_bits(v: &[u64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for (a, &b) in acc.iter_mut().zip(c) {
            *a = hi(*a, f64::from_bits(b));
        }
    }
    for &b in chunks.remainder() {
        acc[0] = hi(acc[0], f64::from_bits(b));
    }
    hi(hi(acc[0], acc[1]), hi(acc[2], acc[3]))
}

/// Exact median of `v` (reordered); even count: mean of the two middle.
fn median_of(v: &mut [f64]) -> f64 {
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    v.sort_unstable_by(f64::total_cmp);
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Despike `nb` whole final blocks of `block_len` from global index
/// `first`, all inside `xs` (global indices from `base`), in parallel:
/// rayon writes the outputs in place; each parallel piece computes the
/// blocks it touches with the same functions as [`Hampel::process_block`].
fn bulk(
    cfg: &HampelConfig,
    xs: &[f64],
    base: usize,
    first: usize,
    nb: usize,
    out: &mut Vec<Despiked>,
) {
    use rayon::prelude::*;
    out.par_extend(par::Bulk {
        cfg,
        xs,
        base,
        first,
        a: first,
        b: first + nb * cfg.block_len,
    });
}

/// A rayon indexed parallel iterator over the outputs of whole blocks, so
/// that `par_extend` writes them straight into the output vector.
mod par {
    use super::{block_limit, block_medians, despiked, Despiked, HampelConfig, Scratch};
    use rayon::iter::plumbing::{
        bridge, Consumer, Folder, Producer, ProducerCallback, UnindexedConsumer,
    };
    use rayon::iter::{IndexedParallelIterator, ParallelIterator};

    /// Outputs for global samples `[a, b)` of the whole blocks from `first`.
    #[derive(Clone, Copy)]
    pub(super) struct Bulk<'a> {
        pub cfg: &'a HampelConfig,
        pub xs: &'a [f64],
        pub base: usize,
        pub first: usize,
        pub a: usize,
        pub b: usize,
    }

    impl<'a> ParallelIterator for Bulk<'a> {
        type Item = Despiked;
        fn drive_unindexed<C: UnindexedConsumer<Despiked>>(self, consumer: C) -> C::Result {
            bridge(self, consumer)
        }
        fn opt_len(&self) -> Option<usize> {
            Some(self.b - self.a)
        }
    }

    impl<'a> IndexedParallelIterator for Bulk<'a> {
        fn len(&self) -> usize {
            self.b - self.a
        }
        fn drive<C: Consumer<Despiked>>(self, consumer: C) -> C::Result {
            bridge(self, consumer)
        }
        fn with_producer<CB: ProducerCallback<Despiked>>(self, callback: CB) -> CB::Output {
            callback.callback(self)
        }
    }

    impl<'a> Producer for Bulk<'a> {
        type Item = Despiked;
        type IntoIter = BulkIter<'a>;
        fn into_iter(self) -> BulkIter<'a> {
            BulkIter {
                p: self,
                front: Loaded::default(),
                back: Loaded::default(),
                sc: Scratch::default(),
            }
        }
        /// Pieces of at least 8 blocks (and 16384 samples), so that the
        /// blocks computed twice at piece boundaries cost little.
        fn min_len(&self) -> usize {
            (8 * self.cfg.block_len).max(1 << 14)
        }
        fn split_at(self, index: usize) -> (Self, Self) {
            let mid = self.a + index;
            (Bulk { b: mid, ..self }, Bulk { a: mid, ..self })
        }
        /// Block by block: the outputs of a block's part in `[a, b)` go to
        /// the folder as one slice-backed iterator.
        fn fold_with<F: Folder<Despiked>>(self, mut folder: F) -> F {
            let mut l = Loaded::default();
            let mut sc = Scratch::default();
            let mut i = self.a;
            while i < self.b && !folder.full() {
                self.load(i, &mut l, &mut sc);
                let e = l.end.min(self.b);
                let x = &self.xs[i - self.base..e - self.base];
                let m = &l.med[i - l.start..e - l.start];
                let limit = l.limit;
                folder =
                    folder.consume_iter(x.iter().zip(m).map(|(&xi, &mi)| despiked(xi, mi, limit)));
                i = e;
            }
            folder
        }
    }

    /// One block's running medians and limit `T · s_b`.
    #[derive(Default)]
    struct Loaded {
        start: usize,
        end: usize,
        med: Vec<f64>,
        limit: f64,
    }

    impl Bulk<'_> {
        /// Load the block that holds sample `i` into `l`.
        fn load(&self, i: usize, l: &mut Loaded, sc: &mut Scratch) {
            let len = self.cfg.block_len;
            let s = self.first + (i - self.first) / len * len;
            l.med.clear();
            l.med.resize(len, 0.0);
            block_medians(
                self.xs,
                self.base,
                s,
                None,
                self.cfg.window,
                &mut l.med,
                &mut sc.sorted,
            );
            let x = &self.xs[s - self.base..s + len - self.base];
            l.limit = block_limit(self.cfg, x, &l.med, &mut sc.abs);
            l.start = s;
            l.end = s + len;
        }
    }

    /// Sequential iterator of one piece, block by block.
    pub(super) struct BulkIter<'a> {
        p: Bulk<'a>,
        front: Loaded,
        back: Loaded,
        sc: Scratch,
    }

    impl Iterator for BulkIter<'_> {
        type Item = Despiked;
        #[inline]
        fn next(&mut self) -> Option<Despiked> {
            let i = self.p.a;
            if i == self.p.b {
                return None;
            }
            if i >= self.front.end || self.front.med.is_empty() {
                self.p.load(i, &mut self.front, &mut self.sc);
            }
            self.p.a = i + 1;
            let f = &self.front;
            Some(despiked(
                self.p.xs[i - self.p.base],
                f.med[i - f.start],
                f.limit,
            ))
        }
        fn size_hint(&self) -> (usize, Option<usize>) {
            let n = self.p.b - self.p.a;
            (n, Some(n))
        }
    }

    impl ExactSizeIterator for BulkIter<'_> {}

    impl DoubleEndedIterator for BulkIter<'_> {
        fn next_back(&mut self) -> Option<Despiked> {
            if self.p.a == self.p.b {
                return None;
            }
            let i = self.p.b - 1;
            if i < self.back.start || i >= self.back.end || self.back.med.is_empty() {
                self.p.load(i, &mut self.back, &mut self.sc);
            }
            self.p.b = i;
            let l = &self.back;
            Some(despiked(
                self.p.xs[i - self.p.base],
                l.med[i - l.start],
                l.limit,
            ))
        }
    }
}

/// `out[k]` = median of `x[k .. k + w]` (`w` odd, `x.len() = out.len() + w − 1`).
fn centred_medians(x: &[f64], w: usize, out: &mut [f64], sorted: &mut Vec<f64>) {
    debug_assert_eq!(x.len() + 1, out.len() + w);
    match w {
        1 => out.copy_from_slice(&x[..out.len()]),
        3 => slide3(x, out),
        5 => slide5(x, out),
        7 => slide7(x, out),
        9 => slide9(x, out),
        11 => slide_pairs::<11, 10>(x, out, mid10, med11),
        13 => slide_pairs::<13, 12>(x, out, mid12, med13),
        15 => slide_pairs::<15, 14>(x, out, mid14, med15),
        _ if w <= LINEAR_MAX => slide_minmax(x, w, out),
        _ => slide_sorted(x, w, out, sorted),
    }
}

/// Compare-exchange: `(min, max)`, branch-free for finite values.
#[inline(always)]
fn cx(a: f64, b: f64) -> (f64, f64) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

#[inline(always)]
fn lo(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn hi(a: f64, b: f64) -> f64 {
    if a < b {
        b
    } else {
        a
    }
}

#[inline(always)]
fn med3(a: f64, b: f64, c: f64) -> f64 {
    let (a, b) = cx(a, b);
    hi(a, lo(b, c))
}

/// Median-of-5 selection network (7 comparators; Devillard 1998,
/// "Fast median search: an ANSI C implementation").
#[inline(always)]
fn med5(p0: f64, p1: f64, p2: f64, p3: f64, p4: f64) -> f64 {
    let (p0, p1) = cx(p0, p1);
    let (p3, p4) = cx(p3, p4);
    let p3 = hi(p0, p3);
    let p1 = lo(p1, p4);
    let (p1, p2) = cx(p1, p2);
    let p2 = lo(p2, p3);
    hi(p1, p2)
}

/// Median-of-7 selection network (13 comparators; Devillard 1998).
#[inline(always)]
fn med7(p0: f64, p1: f64, p2: f64, p3: f64, p4: f64, p5: f64, p6: f64) -> f64 {
    let (p0, p5) = cx(p0, p5);
    let (p0, p3) = cx(p0, p3);
    let (p1, p6) = cx(p1, p6);
    let (p2, p4) = cx(p2, p4);
    let p1 = hi(p0, p1);
    let (p3, p5) = cx(p3, p5);
    let (p2, p6) = cx(p2, p6);
    let p3 = hi(p2, p3);
    let p3 = lo(p3, p6);
    let p4 = lo(p4, p5);
    let (p1, p4) = cx(p1, p4);
    let p3 = hi(p1, p3);
    lo(p3, p4)
}

/// Median-of-9 selection network (19 comparators; Devillard 1998, after
/// Paeth's "Median finding on a 3×3 grid", Graphics Gems 1990).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn med9(p0: f64, p1: f64, p2: f64, p3: f64, p4: f64, p5: f64, p6: f64, p7: f64, p8: f64) -> f64 {
    let (p1, p2) = cx(p1, p2);
    let (p4, p5) = cx(p4, p5);
    let (p7, p8) = cx(p7, p8);
    let (p0, p1) = cx(p0, p1);
    let (p3, p4) = cx(p3, p4);
    let (p6, p7) = cx(p6, p7);
    let (p1, p2) = cx(p1, p2);
    let (p4, p5) = cx(p4, p5);
    let (p7, p8) = cx(p7, p8);
    let p3 = hi(p0, p3);
    let p5 = lo(p5, p8);
    let (p4, p7) = cx(p4, p7);
    let p6 = hi(p3, p6);
    let p4 = hi(p1, p4);
    let p2 = lo(p2, p5);
    let p4 = lo(p4, p7);
    let (p4, p2) = cx(p4, p2);
    let p4 = hi(p6, p4);
    lo(p4, p2)
}

/// Median-of-11 selection network (26 comparators: 16 exchanges and 10
/// single min/max), pruned from a sorting network (see [`slide_pairs`]).
#[inline(always)]
fn med11(p: [f64; 11]) -> f64 {
    let [p0, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10] = p;
    let (p0, p8) = cx(p0, p8);
    let (p1, p7) = cx(p1, p7);
    let (p2, p5) = cx(p2, p5);
    let (p4, p6) = cx(p4, p6);
    let (p0, p4) = cx(p0, p4);
    let (p1, p2) = cx(p1, p2);
    let (p3, p9) = cx(p3, p9);
    let (p5, p7) = cx(p5, p7);
    let (p6, p8) = cx(p6, p8);
    let p1 = hi(p0, p1);
    let (p2, p4) = cx(p2, p4);
    let (p5, p6) = cx(p5, p6);
    let (p9, p10) = cx(p9, p10);
    let (p3, p4) = cx(p3, p4);
    let (p6, p9) = cx(p6, p9);
    let p8 = lo(p8, p10);
    let p6 = hi(p2, p6);
    let p5 = hi(p3, p5);
    let p4 = lo(p4, p9);
    let p7 = lo(p7, p8);
    let p4 = lo(p4, p7);
    let (p5, p6) = cx(p5, p6);
    let (p1, p4) = cx(p1, p4);
    let p5 = hi(p1, p5);
    let p4 = lo(p4, p6);
    hi(p4, p5)
}

/// The 5th and 6th smallest of 10 (a selection network of 25
/// comparators: 17 exchanges and 8 single min/max), pruned from a sorting network.
#[inline(always)]
fn mid10(p: [f64; 10]) -> (f64, f64) {
    let [p0, p1, p2, p3, p4, p5, p6, p7, p8, p9] = p;
    let (p0, p5) = cx(p0, p5);
    let (p1, p3) = cx(p1, p3);
    let (p2, p6) = cx(p2, p6);
    let (p4, p7) = cx(p4, p7);
    let (p8, p0) = cx(p8, p0);
    let (p2, p4) = cx(p2, p4);
    let (p3, p9) = cx(p3, p9);
    let (p6, p7) = cx(p6, p7);
    let (p0, p2) = cx(p0, p2);
    let (p1, p4) = cx(p1, p4);
    let (p3, p6) = cx(p3, p6);
    let p7 = lo(p7, p9);
    let p3 = hi(p8, p3);
    let p1 = hi(p0, p1);
    let (p2, p6) = cx(p2, p6);
    let (p5, p7) = cx(p5, p7);
    let (p1, p5) = cx(p1, p5);
    let (p3, p4) = cx(p3, p4);
    let p6 = lo(p6, p7);
    let p3 = hi(p1, p3);
    let (p2, p5) = cx(p2, p5);
    let p4 = lo(p4, p6);
    let p3 = hi(p2, p3);
    let p4 = lo(p4, p5);
    cx(p3, p4)
}

/// Median-of-13 selection network (34 comparators: 22 exchanges and 12
/// single min/max), pruned from a sorting network.
#[inline(always)]
fn med13(p: [f64; 13]) -> f64 {
    let [p0, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11, p12] = p;
    let (p0, p1) = cx(p0, p1);
    let (p2, p8) = cx(p2, p8);
    let (p3, p6) = cx(p3, p6);
    let (p4, p11) = cx(p4, p11);
    let (p7, p9) = cx(p7, p9);
    let (p0, p3) = cx(p0, p3);
    let (p1, p6) = cx(p1, p6);
    let (p4, p7) = cx(p4, p7);
    let (p9, p11) = cx(p9, p11);
    let (p12, p5) = cx(p12, p5);
    let p4 = hi(p0, p4);
    let (p1, p7) = cx(p1, p7);
    let (p3, p9) = cx(p3, p9);
    let p6 = lo(p6, p11);
    let (p12, p4) = cx(p12, p4);
    let (p2, p3) = cx(p2, p3);
    let (p5, p9) = cx(p5, p9);
    let (p6, p8) = cx(p6, p8);
    let (p7, p10) = cx(p7, p10);
    let p2 = hi(p12, p2);
    let (p1, p5) = cx(p1, p5);
    let (p3, p7) = cx(p3, p7);
    let (p4, p6) = cx(p4, p6);
    let p8 = lo(p8, p9);
    let p4 = hi(p1, p4);
    let (p5, p7) = cx(p5, p7);
    let p8 = lo(p8, p10);
    let p3 = hi(p2, p3);
    let p6 = lo(p6, p8);
    let p4 = hi(p3, p4);
    let (p5, p6) = cx(p5, p6);
    let p5 = hi(p4, p5);
    let p6 = lo(p6, p7);
    lo(p5, p6)
}

/// The 6th and 7th smallest of 12 (a selection network of 31
/// comparators: 21 exchanges and 10 single min/max), pruned from a sorting network.
#[inline(always)]
fn mid12(p: [f64; 12]) -> (f64, f64) {
    let [p0, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11] = p;
    let (p0, p8) = cx(p0, p8);
    let (p1, p7) = cx(p1, p7);
    let (p2, p6) = cx(p2, p6);
    let (p3, p11) = cx(p3, p11);
    let (p4, p10) = cx(p4, p10);
    let (p5, p9) = cx(p5, p9);
    let (p0, p1) = cx(p0, p1);
    let (p2, p5) = cx(p2, p5);
    let (p3, p4) = cx(p3, p4);
    let (p6, p9) = cx(p6, p9);
    let (p7, p8) = cx(p7, p8);
    let (p10, p11) = cx(p10, p11);
    let p2 = hi(p0, p2);
    let (p1, p6) = cx(p1, p6);
    let (p5, p10) = cx(p5, p10);
    let p9 = lo(p9, p11);
    let (p1, p2) = cx(p1, p2);
    let (p4, p6) = cx(p4, p6);
    let (p5, p7) = cx(p5, p7);
    let (p9, p10) = cx(p9, p10);
    let p4 = hi(p1, p4);
    let p5 = hi(p3, p5);
    let p6 = lo(p6, p8);
    let p7 = lo(p7, p10);
    let p5 = hi(p2, p5);
    let p6 = lo(p6, p9);
    let (p4, p5) = cx(p4, p5);
    let (p6, p7) = cx(p6, p7);
    let p6 = hi(p4, p6);
    let p5 = lo(p5, p7);
    cx(p5, p6)
}

/// Median-of-15 selection network (46 comparators: 32 exchanges and 14
/// single min/max), pruned from a sorting network.
#[inline(always)]
fn med15(p: [f64; 15]) -> f64 {
    let [p0, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11, p12, p13, p14] = p;
    let (p1, p2) = cx(p1, p2);
    let (p4, p14) = cx(p4, p14);
    let (p5, p8) = cx(p5, p8);
    let (p6, p13) = cx(p6, p13);
    let (p7, p12) = cx(p7, p12);
    let (p9, p11) = cx(p9, p11);
    let (p0, p14) = cx(p0, p14);
    let (p1, p5) = cx(p1, p5);
    let (p2, p8) = cx(p2, p8);
    let (p3, p7) = cx(p3, p7);
    let (p6, p9) = cx(p6, p9);
    let (p10, p12) = cx(p10, p12);
    let (p11, p13) = cx(p11, p13);
    let (p0, p7) = cx(p0, p7);
    let (p1, p6) = cx(p1, p6);
    let (p2, p9) = cx(p2, p9);
    let (p4, p10) = cx(p4, p10);
    let (p5, p11) = cx(p5, p11);
    let (p8, p13) = cx(p8, p13);
    let (p12, p14) = cx(p12, p14);
    let (p0, p6) = cx(p0, p6);
    let (p2, p4) = cx(p2, p4);
    let (p3, p5) = cx(p3, p5);
    let (p7, p11) = cx(p7, p11);
    let (p8, p10) = cx(p8, p10);
    let (p9, p12) = cx(p9, p12);
    let p13 = lo(p13, p14);
    let p3 = hi(p0, p3);
    let p2 = hi(p1, p2);
    let (p4, p7) = cx(p4, p7);
    let (p5, p9) = cx(p5, p9);
    let (p6, p8) = cx(p6, p8);
    let p10 = lo(p10, p11);
    let p12 = lo(p12, p13);
    let p3 = hi(p2, p3);
    let p6 = hi(p4, p6);
    let (p7, p9) = cx(p7, p9);
    let p10 = lo(p10, p12);
    let p5 = hi(p3, p5);
    let (p8, p10) = cx(p8, p10);
    let p6 = hi(p5, p6);
    let (p7, p8) = cx(p7, p8);
    let p9 = lo(p9, p10);
    let p7 = hi(p6, p7);
    let p8 = lo(p8, p9);
    lo(p7, p8)
}

/// The 7th and 8th smallest of 14 (a selection network of 43
/// comparators: 31 exchanges and 12 single min/max), pruned from a sorting network.
#[inline(always)]
fn mid14(p: [f64; 14]) -> (f64, f64) {
    let [p0, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11, p12, p13] = p;
    let (p0, p1) = cx(p0, p1);
    let (p2, p3) = cx(p2, p3);
    let (p4, p5) = cx(p4, p5);
    let (p8, p9) = cx(p8, p9);
    let (p10, p11) = cx(p10, p11);
    let (p12, p13) = cx(p12, p13);
    let (p0, p2) = cx(p0, p2);
    let (p1, p3) = cx(p1, p3);
    let (p4, p8) = cx(p4, p8);
    let (p5, p9) = cx(p5, p9);
    let (p10, p12) = cx(p10, p12);
    let (p11, p13) = cx(p11, p13);
    let (p0, p4) = cx(p0, p4);
    let (p3, p7) = cx(p3, p7);
    let (p5, p8) = cx(p5, p8);
    let (p6, p10) = cx(p6, p10);
    let (p9, p13) = cx(p9, p13);
    let (p11, p12) = cx(p11, p12);
    let p6 = hi(p0, p6);
    let (p1, p5) = cx(p1, p5);
    let (p3, p9) = cx(p3, p9);
    let (p4, p10) = cx(p4, p10);
    let p7 = lo(p7, p13);
    let (p8, p12) = cx(p8, p12);
    let (p2, p10) = cx(p2, p10);
    let (p3, p11) = cx(p3, p11);
    let p6 = hi(p4, p6);
    let p7 = lo(p7, p9);
    let p3 = hi(p1, p3);
    let (p2, p8) = cx(p2, p8);
    let (p5, p11) = cx(p5, p11);
    let (p6, p7) = cx(p6, p7);
    let p10 = lo(p10, p12);
    let p6 = hi(p2, p6);
    let (p3, p5) = cx(p3, p5);
    let p7 = lo(p7, p11);
    let (p8, p10) = cx(p8, p10);
    let p6 = hi(p3, p6);
    let (p5, p8) = cx(p5, p8);
    let p7 = lo(p7, p10);
    let p6 = hi(p5, p6);
    let p7 = lo(p7, p8);
    cx(p6, p7)
}

fn slide3(x: &[f64], out: &mut [f64]) {
    let n = out.len();
    let (a, b, c) = (&x[..n], &x[1..n + 1], &x[2..n + 2]);
    for i in 0..n {
        out[i] = med3(a[i], b[i], c[i]);
    }
}

fn slide5(x: &[f64], out: &mut [f64]) {
    let n = out.len();
    let (a, b, c, d, e) = (
        &x[..n],
        &x[1..n + 1],
        &x[2..n + 2],
        &x[3..n + 3],
        &x[4..n + 4],
    );
    for i in 0..n {
        out[i] = med5(a[i], b[i], c[i], d[i], e[i]);
    }
}

fn slide7(x: &[f64], out: &mut [f64]) {
    let n = out.len();
    let (a, b, c, d) = (&x[..n], &x[1..n + 1], &x[2..n + 2], &x[3..n + 3]);
    let (e, f, g) = (&x[4..n + 4], &x[5..n + 5], &x[6..n + 6]);
    for i in 0..n {
        out[i] = med7(a[i], b[i], c[i], d[i], e[i], f[i], g[i]);
    }
}

fn slide9(x: &[f64], out: &mut [f64]) {
    let n = out.len();
    let (a, b, c, d, e) = (
        &x[..n],
        &x[1..n + 1],
        &x[2..n + 2],
        &x[3..n + 3],
        &x[4..n + 4],
    );
    let (f, g, hh, k) = (&x[5..n + 5], &x[6..n + 6], &x[7..n + 7], &x[8..n + 8]);
    for i in 0..n {
        out[i] = med9(a[i], b[i], c[i], d[i], e[i], f[i], g[i], hh[i], k[i]);
    }
}

/// Medians of `W = 2h + 1` (11, 13, 15) two at a time. The windows of
/// outputs `k` and `k + 1` share the `W − 1` samples `x[k+1 .. k+W)`; if
/// `a ≤ b` are their middle two (ranks `h − 1` and `h`, by the `mid`
/// network), the median of the shared samples plus one more sample `e` is
/// `clamp(e, a, b) = max(a, min(e, b))`, with `e = x[k]` and `x[k + W]`.
/// Together that is one min/max network per pair, exact like the others
/// (the tests check it on all 0-1 inputs). The samples are split into even
/// and odd ones per chunk so that every network input is a contiguous
/// run and the loop vectorises. An odd last output uses `med`.
///
/// The `med*` and `mid*` networks were derived from published sorting
/// networks for 10 … 16 inputs (Knuth, TAOCP vol. 3 §5.3.4; Dobbelaere's
/// list of smallest known networks): keep only the comparators that reach
/// the wanted outputs (a comparator with one output used becomes a single
/// min or max), also with one or two inputs fixed at ±∞, then drop
/// comparators greedily while the exhaustive 0-1 check still passes. The
/// smallest result per size is used; the unit tests re-check each one.
#[inline(always)]
fn slide_pairs<const W: usize, const C: usize>(
    x: &[f64],
    out: &mut [f64],
    mid: impl Fn([f64; C]) -> (f64, f64),
    med: impl Fn([f64; W]) -> f64,
) {
    /// Pairs per chunk.
    const P: usize = 128;
    debug_assert!(C + 1 == W && W % 2 == 1 && W / 2 <= 8);
    let h = W / 2;
    let n = out.len();
    let np = n / 2;
    let mut ev = [0.0; P + 8];
    let mut od = [0.0; P + 8];
    let mut p0 = 0;
    while p0 < np {
        let m = (np - p0).min(P);
        // x[2(p0 + q)] = ev[q], x[2(p0 + q) + 1] = od[q], q < m + h.
        for (q, two) in x[2 * p0..2 * (p0 + m + h)].chunks_exact(2).enumerate() {
            ev[q] = two[0];
            od[q] = two[1];
        }
        let (ev, od) = (&ev[..m + h], &od[..m + h]);
        for (q, two) in out[2 * p0..2 * (p0 + m)].chunks_exact_mut(2).enumerate() {
            // The shared x[k+1 .. k+W) of k = 2(p0 + q).
            let (a, b) = mid(std::array::from_fn(|j| {
                if j % 2 == 0 {
                    od[q + j / 2]
                } else {
                    ev[q + j / 2 + 1]
                }
            }));
            two[0] = hi(a, lo(ev[q], b));
            two[1] = hi(a, lo(od[q + h], b));
        }
        p0 += m;
    }
    if n % 2 == 1 {
        let k = n - 1;
        out[k] = med(std::array::from_fn(|j| x[k + j]));
    }
}

/// Windows up to this length (other than the networks' 3 … 15) use
/// [`slide_minmax`], longer ones [`slide_sorted`] (measured crossover:
/// beyond about 70 samples the `O(w)` pass costs more than the searches).
const LINEAR_MAX: usize = 64;

/// Odd `w ≤ LINEAR_MAX`: the sorted window in a fixed array, updated by
/// one branch-free min/max pass (which vectorises) instead of searches
/// and a shift. With `s` the sorted window (`s[−1] = −∞`, `s[w] = +∞`),
/// `t_j = s_j` if `s_j < old` else `s_{j+1}` is `s` without the leaving
/// sample `old` (one copy of it), and `min(t_j, max(new, t_{j−1}))` is `t`
/// with the entering sample `new` inserted. Comparisons are by value, so
/// a zero median is given the sign [`f64::total_cmp`] gives it: `−0.0`
/// iff more than `h` samples of the window are negative or `−0.0`
/// (counted as they enter and leave). So the medians are bit-identical to
/// [`slide_sorted`]'s for inputs without NaN.
fn slide_minmax(x: &[f64], w: usize, out: &mut [f64]) {
    let n = out.len();
    if n == 0 {
        return;
    }
    let h = w / 2;
    // a[0] = −∞, a[1 ..= w] the sorted window, a[w + 1 ..] = +∞.
    let mut a = [f64::INFINITY; LINEAR_MAX + 2];
    let mut b = [f64::INFINITY; LINEAR_MAX + 2];
    a[0] = f64::NEG_INFINITY;
    b[0] = f64::NEG_INFINITY;
    a[1..=w].copy_from_slice(&x[..w]);
    a[1..=w].sort_unstable_by(f64::total_cmp);
    out[0] = a[1 + h];
    let neg_zero = |v: f64| (v.to_bits() == (-0.0f64).to_bits()) as usize;
    let below = |v: f64| (v < 0.0) as usize;
    // The window's count of −0.0 and of negative samples.
    let (mut nz, mut nb) = (0usize, 0usize);
    for &v in &x[..w] {
        nz += neg_zero(v);
        nb += below(v);
    }
    let (mut src, mut dst) = (&mut a, &mut b);
    for i in 1..n {
        let old = x[i - 1];
        let new = x[i + w - 1];
        nz = nz + neg_zero(new) - neg_zero(old);
        nb = nb + below(new) - below(old);
        let s = &src[..w + 2];
        for (j, d) in dst[1..=w].iter_mut().enumerate() {
            // s[j + 1] is s_j.
            let (sm, s0, sp) = (s[j], s[j + 1], s[j + 2]);
            let t = if s0 < old { s0 } else { sp };
            let tm = if sm < old { sm } else { s0 };
            *d = lo(t, hi(new, tm));
        }
        std::mem::swap(&mut src, &mut dst);
        let m = src[1 + h];
        out[i] = if m != 0.0 {
            m
        } else if nb + nz > h {
            -0.0
        } else {
            0.0
        };
    }
}

/// General odd `w`: a sorted copy of the window, updated by binary-search
/// remove and insert (total order, so the result does not depend on history).
fn slide_sorted(x: &[f64], w: usize, out: &mut [f64], sorted: &mut Vec<f64>) {
    let n = out.len();
    if n == 0 {
        return;
    }
    let h = w / 2;
    sorted.clear();
    sorted.extend_from_slice(&x[..w]);
    sorted.sort_unstable_by(f64::total_cmp);
    out[0] = sorted[h];
    for i in 1..n {
        let old = x[i - 1];
        let new = x[i + w - 1];
        // `old` is in the window; Err cannot happen under a total order.
        let p = match sorted.binary_search_by(|v| v.total_cmp(&old)) {
            Ok(p) | Err(p) => p.min(w - 1),
        };
        let q = sorted.partition_point(|v| v.total_cmp(&new).is_lt());
        // Remove at p and insert at q with one shift.
        if q <= p {
            sorted.copy_within(q..p, q + 1);
            sorted[q] = new;
        } else {
            sorted.copy_within(p + 1..q, p);
            sorted[q - 1] = new;
        }
        out[i] = sorted[h];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pass_count_is_bounded_before_anything_is_allocated() {
        use crate::stage::MAX_PASSES;
        let cfg = HampelConfig::default();
        assert!(HampelPasses::new(cfg, MAX_PASSES).is_ok());
        for n in [MAX_PASSES + 1, 1_000_000, usize::MAX] {
            assert_eq!(
                HampelPasses::new(cfg, n).unwrap_err(),
                HampelError::TooManyPasses {
                    found: n,
                    max: MAX_PASSES
                }
            );
        }
    }

    fn sorted_median(v: &[f64]) -> f64 {
        let mut v = v.to_vec();
        median_of(&mut v)
    }

    /// All 0/1 inputs (0-1 principle for comparator networks) and all
    /// permutations of distinct values (for w ≤ 7).
    fn check_network(w: usize) {
        let mut x = vec![0.0; w];
        let mut sorted = Vec::new();
        let mut out = [0.0];
        for bits in 0u32..(1 << w) {
            for (k, v) in x.iter_mut().enumerate() {
                *v = ((bits >> k) & 1) as f64;
            }
            centred_medians(&x, w, &mut out, &mut sorted);
            assert_eq!(out[0], sorted_median(&x), "w={w} bits={bits:b}");
        }
        if w <= 7 {
            let mut perm: Vec<usize> = (0..w).collect();
            // Heap's algorithm.
            let mut c = vec![0usize; w];
            let mut check = |p: &[usize]| {
                let x: Vec<f64> = p.iter().map(|&k| k as f64).collect();
                centred_medians(&x, w, &mut out, &mut sorted);
                assert_eq!(out[0], (w / 2) as f64, "w={w} perm={p:?}");
            };
            check(&perm);
            let mut i = 0;
            while i < w {
                if c[i] < i {
                    if i % 2 == 0 {
                        perm.swap(0, i);
                    } else {
                        perm.swap(c[i], i);
                    }
                    check(&perm);
                    c[i] += 1;
                    i = 0;
                } else {
                    c[i] = 0;
                    i += 1;
                }
            }
        }
    }

    #[test]
    fn networks_are_exact() {
        for w in [3, 5, 7, 9, 11, 13, 15] {
            check_network(w);
        }
    }

    /// The paired path of W = 11, 13, 15 (two outputs from W + 1 samples)
    /// on all 0-1 inputs, then long runs across its chunks, with an odd
    /// last output, on values with many ties.
    #[test]
    fn paired_networks_are_exact() {
        let mut sorted = Vec::new();
        for w in [11, 13, 15] {
            let mut x = vec![0.0; w + 1];
            let mut out = [0.0; 2];
            for bits in 0u32..(1 << (w + 1)) {
                for (k, v) in x.iter_mut().enumerate() {
                    *v = ((bits >> k) & 1) as f64;
                }
                centred_medians(&x, w, &mut out, &mut sorted);
                assert_eq!(out[0], sorted_median(&x[..w]), "w={w} bits={bits:b}");
                assert_eq!(out[1], sorted_median(&x[1..]), "w={w} bits={bits:b}");
            }
            let x: Vec<f64> = (0..700).map(|i| ((i * 7919) % 23) as f64 - 11.0).collect();
            for len in [w, w + 1, w + 2, w + 255, w + 256, w + 257, 700] {
                let x = &x[..len];
                let mut out = vec![0.0; len - w + 1];
                centred_medians(x, w, &mut out, &mut sorted);
                for (k, o) in out.iter().enumerate() {
                    assert_eq!(*o, sorted_median(&x[k..k + w]), "w={w} len={len} k={k}");
                }
            }
        }
    }

    #[test]
    fn sliding_sorted_window_matches_sort() {
        let x: Vec<f64> = (0..300)
            .map(|i| (((i * 7919) % 97) as f64 - 48.0) * if i % 5 == 0 { 0.0 } else { 1.0 })
            .collect();
        for w in [1, 3, 11, 13, 21, 51, 63, 65] {
            let mut out = vec![0.0; x.len() - w + 1];
            slide_sorted(&x, w, &mut out, &mut Vec::new());
            for (k, o) in out.iter().enumerate() {
                assert_eq!(*o, sorted_median(&x[k..k + w]), "w={w} k={k}");
            }
            if w <= LINEAR_MAX {
                let mut lin = vec![0.0; out.len()];
                slide_minmax(&x, w, &mut lin);
                let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&lin), bits(&out), "w={w}");
            }
        }
    }

    /// The min/max sorted window of every `w ≤ LINEAR_MAX`, bit for bit
    /// against sorting (so also the sign of zero medians), on data with
    /// ties, `−0.0` and `+0.0`; a NaN does not panic any path.
    #[test]
    fn minmax_window_matches_sort_bitwise() {
        let x: Vec<f64> = (0..400)
            .map(|i| match (i * 7919) % 11 {
                0 | 1 => -0.0,
                2 | 3 => 0.0,
                r => r as f64 - 7.0,
            })
            .collect();
        for w in (1..=LINEAR_MAX).step_by(2) {
            let mut out = vec![0.0; x.len() - w + 1];
            slide_minmax(&x, w, &mut out);
            for (k, o) in out.iter().enumerate() {
                let want = sorted_median(&x[k..k + w]);
                assert_eq!(o.to_bits(), want.to_bits(), "w={w} k={k}");
            }
        }
        let mut x = x;
        x[200] = f64::NAN;
        for w in (1..=2 * LINEAR_MAX + 1).step_by(2) {
            assert_eq!(moving_median(&x, w).unwrap().len(), x.len());
        }
    }

    #[test]
    fn validation_errors() {
        let d = HampelConfig::default();
        let with = |f: fn(&mut HampelConfig)| {
            let mut c = d;
            f(&mut c);
            c.validate()
        };
        assert_eq!(with(|c| c.window = 1), Err(HampelError::WindowTooSmall(1)));
        assert_eq!(with(|c| c.window = 8), Err(HampelError::EvenWindow(8)));
        assert_eq!(
            with(|c| c.threshold = -1.0),
            Err(HampelError::BadThreshold(-1.0))
        );
        assert!(with(|c| c.threshold = f64::NAN).is_err());
        assert!(with(|c| c.threshold = f64::INFINITY).is_err());
        assert_eq!(
            with(|c| c.min_scale = -0.5),
            Err(HampelError::BadMinScale(-0.5))
        );
        assert_eq!(
            with(|c| c.block_len = 5),
            Err(HampelError::BlockTooShort {
                block_len: 5,
                window: 15
            })
        );
        assert!(with(|c| c.block_len = 15).is_ok());
        assert!(moving_median(&[1.0, 2.0], 0).is_err());
        assert_eq!(moving_median(&[1.0, 2.0], 1).unwrap(), vec![1.0, 2.0]);
    }

    #[test]
    fn label_and_lookahead() {
        let h = Hampel::new(HampelConfig::default()).unwrap();
        assert_eq!(h.label(), "despike:hampel:15:4.5");
        assert_eq!(h.lookahead(), 2249);
        let h = Hampel::new(HampelConfig {
            threshold: 4.0,
            window: 9,
            block_len: 9,
            ..Default::default()
        })
        .unwrap();
        assert_eq!(h.label(), "despike:hampel:9:4");
        assert_eq!(h.lookahead(), 9 + 5 - 1);
    }

    #[test]
    fn block_scale_mad_and_even_count() {
        let m = [0.0; 4];
        let mut abs = Vec::new();
        // |d| = 1, 2, 3, 10: median (2 + 3)/2
        let s = block_scale(&[1.0, -2.0, 3.0, 10.0], &m, 0.0, &mut abs);
        assert_eq!(s, MAD_TO_SIGMA * 2.5);
        let s = block_scale(&[1.0, -2.0, 3.0], &m[..3], 0.0, &mut abs);
        assert_eq!(s, MAD_TO_SIGMA * 2.0);
        // floor
        let s = block_scale(&[1.0, -2.0, 3.0], &m[..3], 5.0, &mut abs);
        assert_eq!(s, 5.0);
    }

    #[test]
    fn zero_mad_falls_back_to_rms() {
        let mut abs = Vec::new();
        let m = [0.0; 5];
        // MAD 0; RMS = sqrt(25/5)
        let s = block_scale(&[0.0, 0.0, 5.0, 0.0, 0.0], &m, 0.0, &mut abs);
        assert_eq!(s, 5f64.sqrt());
        // all residuals zero: scale 0, floored
        assert_eq!(block_scale(&[0.0; 5], &m, 0.0, &mut abs), 0.0);
        assert_eq!(block_scale(&[0.0; 5], &m, 0.25, &mut abs), 0.25);
    }

    #[test]
    fn zero_mad_rules_on_flat_data() {
        let cfg = HampelConfig {
            block_len: 100,
            ..Default::default()
        };
        // Constant data with one isolated spike: flagged (RMS fallback).
        let mut x = vec![7.0; 300];
        x[150] = 40.0;
        let out = Hampel::new(cfg).unwrap().run(&x);
        let flagged: Vec<usize> = (0..300).filter(|&i| out[i].outlier).collect();
        assert_eq!(flagged, vec![150]);
        assert_eq!(out[150].value, 7.0);
        // Constant data: nothing flagged, output equals input.
        let out = Hampel::new(cfg).unwrap().run(&[3.0; 250]);
        assert!(out.iter().all(|s| !s.outlier && s.value == 3.0));
        // Flat quantised dither: ±1 steps on 10 % of the samples (MAD = 0)
        // are not flagged...
        let x: Vec<f64> = (0..300)
            .map(|i| match i % 20 {
                3 => 1.0,
                13 => -1.0,
                _ => 0.0,
            })
            .collect();
        let out = Hampel::new(cfg).unwrap().run(&x);
        assert!(out.iter().all(|s| !s.outlier));
        // ...but a 2 % step rate is rare enough to flag, unless a floor of
        // one quantisation step is set.
        let x: Vec<f64> = (0..300).map(|i| (i % 50 == 7) as u8 as f64).collect();
        let out = Hampel::new(cfg).unwrap().run(&x);
        assert_eq!(out.iter().filter(|s| s.outlier).count(), 6);
        let floored = HampelConfig {
            min_scale: 1.0,
            ..cfg
        };
        let out = Hampel::new(floored).unwrap().run(&x);
        assert!(out.iter().all(|s| !s.outlier));
    }

    #[test]
    fn bulk_path_matches_serial_blocks() {
        use rayon::prelude::*;
        let cfg = HampelConfig {
            block_len: 50,
            threshold: 3.0,
            ..Default::default()
        };
        let x: Vec<f64> = (0..10_000)
            .map(|i| (((i * 7919) % 101) as f64 - 50.0) + if i % 97 == 0 { 400.0 } else { 0.0 })
            .collect();
        let serial = Hampel::new(cfg).unwrap().run(&x); // below PAR_MIN_SAMPLES
        let nb = (x.len() - 50 - 25) / 50 + 1;
        // from the record start, and from block 3 of a slice starting at 120
        for (base, first) in [(0, 0), (120, 150)] {
            let nbk = nb - first / 50;
            let mut out = Vec::new();
            bulk(&cfg, &x[base..], base, first, nbk, &mut out);
            assert_eq!(out.len(), nbk * 50);
            assert_eq!(out[..], serial[first..first + nbk * 50]);
        }
        // the reverse iterator agrees too
        let it = par::Bulk {
            cfg: &cfg,
            xs: &x,
            base: 0,
            first: 0,
            a: 0,
            b: nb * 50,
        };
        let mut rev: Vec<Despiked> = it.rev().collect();
        rev.reverse();
        assert_eq!(rev[..], serial[..nb * 50]);
    }

    #[test]
    fn short_records() {
        let cfg = HampelConfig {
            threshold: 1.0,
            ..Default::default()
        };
        let mut h = Hampel::new(cfg).unwrap();
        assert!(h.run(&[]).is_empty());
        // n = 4 < W: median (2 + 3)/2 = 2.5 for all; |d| = 1.5 6.5 0.5 0.5
        // MAD = (0.5 + 1.5)/2 = 1, s = 1.4826: 1 and 9 are outliers.
        let out = h.run(&[1.0, 9.0, 2.0, 3.0]);
        assert_eq!(
            out.iter().map(|s| s.outlier).collect::<Vec<_>>(),
            vec![true, true, false, false]
        );
        assert_eq!(out[1].value, 2.5);
        assert_eq!(out[0].value, 2.5);
        let out = h.run(&[5.0]);
        assert_eq!(
            out,
            vec![Despiked {
                value: 5.0,
                outlier: false
            }]
        );
    }
}

/// Hampel despiking in `passes` passes: each pass runs on the previous
/// pass's output, and a sample is an outlier when any pass flagged it.
///
/// A later pass sees the earlier passes' repairs, so it can flag what they
/// uncovered; it cannot repair a window in which more than ⌊W/2⌋ samples
/// are spikes (the median is a spike value there in every pass): that needs
/// a wider window, which is why the default window is 15. The default is
/// one pass.
///
/// # Examples
/// ```
/// use fogkit::despike::{HampelConfig, HampelPasses};
/// use fogkit::Stage;
/// let mut x: Vec<f64> = (0..3000).map(|i| ((i * 7919) % 13) as f64).collect();
/// for i in [1000, 1001, 1002, 1004, 1005, 1006] { x[i] += 500.0; } // 6 spikes in 7 samples
/// let w7 = HampelConfig { window: 7, ..HampelConfig::default() };
/// let two = HampelPasses::new(w7, 2).unwrap().run(&x);
/// assert!(two[1002].value > 400.0); // W = 7 breaks down here, in every pass
/// let w15 = HampelPasses::new(HampelConfig::default(), 1).unwrap().run(&x);
/// assert!((1000..1007).all(|i| w15[i].value < 20.0)); // W = 15 does not
/// ```
#[derive(Debug, Clone)]
pub struct HampelPasses {
    passes: Vec<Hampel>,
    /// flags[k]: OR of the earlier passes' flags for the samples pass k holds.
    flags: Vec<std::collections::VecDeque<bool>>,
    scratch: Vec<Despiked>,
    values: Vec<f64>,
}

impl HampelPasses {
    /// `passes` Hampel passes of one configuration
    /// (`1 ≤ passes ≤ `[`MAX_PASSES`](crate::stage::MAX_PASSES)).
    ///
    /// # Errors
    /// [`HampelError::NoPasses`] for 0, [`HampelError::TooManyPasses`]
    /// above the maximum, and the errors of [`Hampel::new`].
    pub fn new(cfg: HampelConfig, passes: usize) -> Result<Self, HampelError> {
        if passes == 0 {
            return Err(HampelError::NoPasses);
        }
        if passes > crate::stage::MAX_PASSES {
            return Err(HampelError::TooManyPasses {
                found: passes,
                max: crate::stage::MAX_PASSES,
            });
        }
        let h = Hampel::new(cfg)?;
        Ok(HampelPasses {
            passes: vec![h; passes],
            flags: vec![std::collections::VecDeque::new(); passes],
            scratch: Vec::new(),
            values: Vec::new(),
        })
    }

    fn step(&mut self, input: &[f64], end: bool, out: &mut Vec<Despiked>) {
        let last = self.passes.len() - 1;
        self.values.clear();
        self.values.extend_from_slice(input);
        self.flags[0].extend(std::iter::repeat_n(false, input.len()));
        for k in 0..=last {
            self.scratch.clear();
            self.passes[k].push(&self.values, &mut self.scratch);
            if end {
                self.passes[k].finish(&mut self.scratch);
            }
            self.values.clear();
            for d in &mut self.scratch {
                d.outlier |= self.flags[k].pop_front().expect("one output per input");
            }
            if k < last {
                self.values.extend(self.scratch.iter().map(|d| d.value));
                let (_, rest) = self.flags.split_at_mut(k + 1);
                rest[0].extend(self.scratch.iter().map(|d| d.outlier));
            } else {
                out.extend_from_slice(&self.scratch);
            }
        }
    }
}

impl Stage for HampelPasses {
    type Out = Despiked;

    fn push(&mut self, input: &[f64], out: &mut Vec<Despiked>) {
        self.step(input, false, out);
    }

    fn finish(&mut self, out: &mut Vec<Despiked>) {
        self.step(&[], true, out);
    }

    fn lookahead(&self) -> usize {
        self.passes.iter().map(|p| p.lookahead()).sum()
    }

    fn label(&self) -> String {
        let one = self.passes[0].label();
        match self.passes.len() {
            1 => one,
            n => format!("{one}:{n}"),
        }
    }
}
