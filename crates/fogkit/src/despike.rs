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
//! but gives unspecified flags for its block. All medians are exact; a
//! zero median of a window holding both `−0.0` and `+0.0` may come out
//! with either sign, depending on `W` and the position, but batch and
//! streaming agree bit for bit. The block MAD is an `O(block_len)`
//! selection (`select_nth_unstable`).
//!
//! **Layout.** This file is the definition: configuration, the moving
//! median with its end rules, the block scale and the stage. The running
//! median kernels are in `despike/medians.rs` (for `W` = 3 … 15
//! branch-free selection networks, min/max only so that they vectorise
//! across output positions, for `W` = 11, 13, 15 one network per two
//! neighbouring medians; other windows up to 63 a sorted window updated by
//! a branch-free min/max pass, longer ones binary-search insert/remove,
//! both `O(W)` per sample). The networks are written once each, as
//! comparator lists expanded by a `macro_rules!`, in
//! `despike/networks.rs`, with their provenance and exhaustive 0-1 tests.
//! The parallel bulk path of the stage is `despike/par.rs`.

mod medians;
mod networks;
mod par;

use crate::segment::block_end;
use crate::stage::{Sample, Stage};
use medians::{centred_medians, median_of};
use networks::hi;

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
        if self.window.is_multiple_of(2) {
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
    if window.is_multiple_of(2) {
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
        out: &mut impl Emit,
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
        out.put(xb, &sc.med, limit);
    }
}

impl Hampel {
    /// [`Stage::push`] into either kind of output ([`Emit`]).
    fn push_into(&mut self, input: &[f64], out: &mut impl Emit) {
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
                // Whole final blocks inside `input`: in parallel when there
                // are enough for rayon to split (else one block at a time,
                // below; the numbers are the same either way). Block j is
                // final once seen ≥ start_j + len + ⌈len/2⌉.
                let nb = (self.seen - self.next - len - len.div_ceil(2)) / len + 1;
                if par::splits(&self.cfg, nb) {
                    out.bulk(&self.cfg, input, in_base, self.next, nb);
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

    /// [`Stage::finish`] into either kind of output ([`Emit`]).
    fn finish_into(&mut self, out: &mut impl Emit) {
        let n = self.seen;
        let len = self.cfg.block_len;
        while let Some(end) = block_end(self.next, n, len, true) {
            self.process_block(self.next, end, Some(n), &[], n, out);
            self.next = end;
        }
        self.reset();
    }
}

impl Stage for Hampel {
    type Out = Despiked;

    fn push(&mut self, input: &[f64], out: &mut Vec<Despiked>) {
        self.push_into(input, out);
    }

    fn finish(&mut self, out: &mut Vec<Despiked>) {
        self.finish_into(out);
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

/// Where a block's outputs go: [`Despiked`] pairs (the [`Stage`]'s), or
/// two columns ([`DespikedColumns`], for the pipeline's columns).
pub(crate) trait Emit {
    /// The outputs of one block `x` with running medians `m`: outlier iff
    /// `|x − m| > limit`.
    fn put(&mut self, x: &[f64], m: &[f64], limit: f64);
    /// The outputs of `nb` whole final blocks of `xs` (global indices
    /// from `base`) from global index `first`, on rayon's pool (see
    /// [`par::bulk`]).
    fn bulk(&mut self, cfg: &HampelConfig, xs: &[f64], base: usize, first: usize, nb: usize);
}

impl Emit for Vec<Despiked> {
    fn put(&mut self, x: &[f64], m: &[f64], limit: f64) {
        self.extend(x.iter().zip(m).map(|(&xi, &mi)| despiked(xi, mi, limit)));
    }
    fn bulk(&mut self, cfg: &HampelConfig, xs: &[f64], base: usize, first: usize, nb: usize) {
        par::bulk(cfg, xs, base, first, nb, self);
    }
}

/// Despiked values and outlier flags appended to two columns; `pairs` is
/// room for the parallel path's [`Despiked`] pairs (rayon's collection
/// writes one vector).
pub(crate) struct DespikedColumns<'a> {
    pub values: &'a mut Vec<f64>,
    pub outliers: &'a mut Vec<bool>,
    pub pairs: &'a mut Vec<Despiked>,
}

impl Emit for DespikedColumns<'_> {
    fn put(&mut self, x: &[f64], m: &[f64], limit: f64) {
        put_columns(x, m, limit, self.values, self.outliers);
    }
    fn bulk(&mut self, cfg: &HampelConfig, xs: &[f64], base: usize, first: usize, nb: usize) {
        self.pairs.clear();
        par::bulk(cfg, xs, base, first, nb, self.pairs);
        self.values.extend(self.pairs.iter().map(|d| d.value));
        self.outliers.extend(self.pairs.iter().map(|d| d.outlier));
    }
}

dispatched! {
/// [`Emit::put`] into two columns on the widest vector unit
/// (`crate::simd`: the same bits on every processor).
fn put_columns<'a>(
    x: &'a [f64],
    m: &'a [f64],
    limit: f64,
    values: &'a mut Vec<f64>,
    outliers: &'a mut Vec<bool>,
) -> () = put_columns_lanes;
}

#[inline(always)]
fn put_columns_lanes(
    x: &[f64],
    m: &[f64],
    limit: f64,
    values: &mut Vec<f64>,
    outliers: &mut Vec<bool>,
) {
    let m = &m[..x.len()];
    values.extend(
        x.iter()
            .zip(m)
            .map(|(&xi, &mi)| despiked(xi, mi, limit).value),
    );
    outliers.extend(
        x.iter()
            .zip(m)
            .map(|(&xi, &mi)| despiked(xi, mi, limit).outlier),
    );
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The columns' path (blocks straight into two columns, or as pairs
    /// on the pool where a push has enough whole blocks) gives the
    /// [`Stage`]'s outputs, for one pass and two, for pushes of every kind.
    #[test]
    fn columns_are_the_stage_outputs() {
        let n = 300_000;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let spike = if i % 997 == 0 {
                    300.0
                } else if i % 1499 == 0 {
                    -250.0
                } else {
                    0.0
                };
                (((i * 7919) % 101) as f64 - 50.0) * 0.3 + spike
            })
            .collect();
        for (cfg, passes) in [
            (HampelConfig::default(), 1),
            (HampelConfig::default(), 2),
            (
                HampelConfig {
                    window: 7,
                    block_len: 50,
                    ..Default::default()
                },
                1,
            ),
        ] {
            let want = HampelPasses::new(cfg, passes).unwrap().run(&x);
            for chunks in [&[32_768usize][..], &[150_000], &[n], &[1, 7, 1000, 20_000]] {
                let mut h = HampelPasses::new(cfg, passes).unwrap();
                let (mut values, mut outliers) = (Vec::new(), Vec::new());
                let (mut pos, mut k) = (0, 0);
                while pos < n {
                    let end = (pos + chunks[k % chunks.len()]).min(n);
                    h.step_columns(&x[pos..end], false, &mut values, &mut outliers);
                    (pos, k) = (end, k + 1);
                }
                h.step_columns(&[], true, &mut values, &mut outliers);
                let got: Vec<Despiked> = values
                    .iter()
                    .zip(&outliers)
                    .map(|(&value, &outlier)| Despiked { value, outlier })
                    .collect();
                assert_eq!(got.len(), n);
                assert!(got == want, "{cfg:?} passes {passes} chunks {chunks:?}");
                assert!(outliers.iter().filter(|&&o| o).count() > 300);
            }
        }
    }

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
    /// `flags[k]` (k ≥ 1): OR of the earlier passes' flags for the samples
    /// pass k holds (`flags[0]` stays empty: pass 0 has no earlier pass).
    flags: Vec<std::collections::VecDeque<bool>>,
    scratch: Vec<Despiked>,
    values: Vec<f64>,
    /// The last pass's pairs, for [`HampelPasses::step_columns`].
    pairs: Vec<Despiked>,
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
            pairs: Vec::new(),
        })
    }

    /// [`Stage::push`] (with `end`, then [`Stage::finish`]) with the
    /// outputs appended to two columns, despiked values and outlier flags:
    /// the same outputs. One pass writes them there directly.
    pub(crate) fn step_columns(
        &mut self,
        input: &[f64],
        end: bool,
        values: &mut Vec<f64>,
        outliers: &mut Vec<bool>,
    ) {
        if let [h] = &mut self.passes[..] {
            let mut out = DespikedColumns {
                values,
                outliers,
                pairs: &mut self.scratch,
            };
            h.push_into(input, &mut out);
            if end {
                h.finish_into(&mut out);
            }
            return;
        }
        let mut pairs = std::mem::take(&mut self.pairs);
        pairs.clear();
        self.step(input, end, &mut pairs);
        values.extend(pairs.iter().map(|d| d.value));
        outliers.extend(pairs.iter().map(|d| d.outlier));
        self.pairs = pairs;
    }

    fn step(&mut self, input: &[f64], end: bool, out: &mut Vec<Despiked>) {
        let last = self.passes.len() - 1;
        // pass 0 runs on the input itself (no earlier flags), straight
        // into `out` when it is the only one
        if last == 0 {
            self.passes[0].push(input, out);
            if end {
                self.passes[0].finish(out);
            }
            return;
        }
        for k in 0..=last {
            self.scratch.clear();
            let x = if k == 0 { input } else { &self.values[..] };
            self.passes[k].push(x, &mut self.scratch);
            if end {
                self.passes[k].finish(&mut self.scratch);
            }
            self.values.clear();
            if k > 0 {
                for d in &mut self.scratch {
                    d.outlier |= self.flags[k].pop_front().expect("one output per input");
                }
            }
            if k < last {
                self.values.extend(self.scratch.iter().map(|d| d.value));
                self.flags[k + 1].extend(self.scratch.iter().map(|d| d.outlier));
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
