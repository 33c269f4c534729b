//! Per-τ power-law noise identification: the noise type α
//! (S_y(f) ∝ f^α) that the confidence interval at averaging factor m uses.
//!
//! Input is always phase (integrated angle); for rate input the caller
//! integrates to phase first.
//!
//! * **Lag-1 autocorrelation** (W. J. Riley and C. A. Greenhall, "Power law
//!   noise identification using the lag 1 autocorrelation", EFTF 2004; NIST
//!   SP 1065, 2008), used when the phase decimated by m has at least
//!   [`LAG1_MIN_POINTS`] points: z = x₀, x_m, x_2m, …; for d = 0, 1, …:
//!   r₁ = lag-1 autocorrelation of z, δ = r₁/(1 + r₁); stop when δ < 0.25
//!   (z stationary) or d = d_max, else z ← first difference of z. Then
//!   p = −2(δ + d) estimates the spectral slope of the decimated phase and
//!   α = p + 2, rounded to the nearest integer. d_max = 2 for the Allan kinds
//!   (α ∈ [−2, 2]) and 3 for the Hadamard kinds (α ∈ [−4, 2]).
//! * **B1 ratio + R(n)** (NIST SP 1065; what Stable32 falls back to
//!   when too few points remain for the lag-1 method): from the n τ-average
//!   rates y_i = (x_{(i+1)m} − x_{im})/τ (n ≥ 3), B1 = s²/σ²_A (standard
//!   over two-sample variance) is compared with Barnes' theoretical
//!   `B1(n, μ) = n(1 − n^μ) / (2(n − 1)(1 − 2^μ))` for μ = −2 (PM), −1
//!   (white FM), 0 (flicker FM), 1 (random-walk FM); the μ whose
//!   half-integer neighbourhood contains the measured B1 wins
//!   (α = −μ − 1). When B1 says PM (μ = −2), R(n) = MVAR/AVAR at m decides
//!   among white PM, flicker PM and white FM (theory 1/m, the Greenhall–Riley
//!   kernel ratio sz(0,1,α,2)/sz(0,m,α,2) for α = 1, and ≈ 0.5), with
//!   boundaries at the geometric means of neighbouring theoretical values.
//!   SP 1065 uses R(n) only to split white from flicker PM; white FM is
//!   admitted here because B1 from a handful of intervals often mistakes
//!   white FM for PM, while R(n), from all overlapping terms, clearly does
//!   not (PHASE.DAT at m = 128: B1 says PM, R(n) = 0.46). At m = 1, where
//!   R(1) = 1 for every noise, PM is reported as white PM.
//!
//! The B1 fallback cannot see α < −2; when neither method applies (fewer
//! than 3 τ-intervals, non-finite or constant data) the result is `None`, and
//! [`identify_curve`] carries the last identified α forward.

use super::edf::kernel_sz0;
use super::DevKind;
use crate::stats::lanes::{self, X4Op, X4};

/// The most decimated points the lag-1 method uses: the first
/// `LAG1_MAX_POINTS` (the record's start) at long records. An integer
/// noise type needs far fewer; more only costs passes over the record.
pub const LAG1_MAX_POINTS: usize = 1 << 20;

/// Minimum number of decimated phase points for the lag-1 method (a
/// conventional floor: with fewer points r₁, hence α, scatters too much;
/// below it the B1/R(n) fallback runs).
pub const LAG1_MIN_POINTS: usize = 30;

/// Which method produced an identification.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseIdMethod {
    /// Lag-1 autocorrelation of the decimated (and differenced) phase.
    Lag1Acf,
    /// Barnes B1 ratio alone.
    B1,
    /// B1 ratio, then R(n) = MVAR/AVAR among white PM, flicker PM, white FM.
    B1Rn,
}

/// A noise identification at one averaging factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseId {
    /// The noise type α, rounded and clamped to the kind's range.
    pub alpha: i32,
    /// The method used.
    pub method: NoiseIdMethod,
    /// The statistic behind it: the unrounded α estimate (lag-1), the
    /// measured B1 (B1), or the measured R(n) (B1Rn).
    pub statistic: f64,
}

/// Lag-1 autocorrelation r₁ = Σ(z_t − z̄)(z_{t+1} − z̄) / Σ(z_t − z̄)²
/// (Riley & Greenhall 2004); `None` for fewer than 2 points, non-finite or
/// constant data.
///
/// # Examples
/// ```
/// use fogkit::allan::noise_id::lag1_acf;
/// // Alternating signs: strongly negative correlation.
/// let r = lag1_acf(&[1.0, -1.0, 1.0, -1.0, 1.0, -1.0]).unwrap();
/// assert!((r - (-5.0 / 6.0)).abs() < 1e-12);
/// ```
pub fn lag1_acf(z: &[f64]) -> Option<f64> {
    if z.len() < 2 {
        return None;
    }
    let n = z.len() as f64;
    // every sum in SUM_LANES lanes, term i in lane i mod SUM_LANES
    // (fold_sum_lanes)
    let mut sum = [-0.0f64; SUM_LANES];
    for (i, &v) in z.iter().enumerate() {
        sum[i % SUM_LANES] += v;
    }
    let mean = fold_sum_lanes(sum) / n;
    // Σ(z_i − z̄)² and Σ(z_i − z̄)(z_{i−1} − z̄) (term i), in one pass
    let mut prev = z[0] - mean;
    let (mut den, mut num) = ([0.0f64; SUM_LANES], [0.0f64; SUM_LANES]);
    den[0] = prev * prev;
    for (i, &v) in z.iter().enumerate().skip(1) {
        let c = v - mean;
        den[i % SUM_LANES] += c * c;
        num[i % SUM_LANES] += prev * c;
        prev = c;
    }
    let (den, num) = (fold_sum_lanes(den), fold_sum_lanes(num));
    let r = num / den;
    if den > 0.0 && r.is_finite() {
        Some(r)
    } else {
        None
    }
}

/// Lanes of the lag-1 method's sums: term i of a sum goes to lane
/// i mod 4, and the lanes are added pairwise at the end. Four additions
/// in flight instead of one chain: the sweeps' loops were bound by the
/// latency of their additions (perf annotate; BENCHMARKS.md, "session 10").
const SUM_LANES: usize = 4;

/// The total of a sum's lanes ([`SUM_LANES`]).
#[inline(always)]
fn fold_sum_lanes(l: [f64; SUM_LANES]) -> f64 {
    (l[0] + l[1]) + (l[2] + l[3])
}

/// The lane of term i of order d's sums for the point at t = i + d, and
/// the rotation that puts lane (t0 − d + k) mod 4 at k for a step whose
/// first point is t0.
#[inline(always)]
fn lane_shift(t0: usize, d: usize) -> usize {
    (t0 % SUM_LANES + SUM_LANES - d) % SUM_LANES
}

/// Unrounded lag-1 estimate of α for `phase` decimated by `m`, differencing
/// at most `dmax` times (Riley & Greenhall 2004): α = 2 − 2(δ + d).
/// `None` if fewer than `dmax + 2` decimated points, or data that are
/// non-finite or constant after differencing.
///
/// # Examples
/// ```
/// use fogkit::allan::noise_id::lag1_alpha_estimate;
/// // A pure random walk of phase (white FM) with ±1 steps.
/// let mut x = vec![0.0];
/// let mut s = 12345u32;
/// for _ in 0..4000 {
///     s = s.wrapping_mul(1_103_515_245).wrapping_add(12_345);
///     let step = if (s >> 16) & 1 == 1 { 1.0 } else { -1.0 };
///     x.push(x.last().unwrap() + step);
/// }
/// let a = lag1_alpha_estimate(&x, 1, 2).unwrap();
/// assert!(a.round() == 0.0);
/// ```
pub fn lag1_alpha_estimate(phase: &[f64], m: usize, dmax: usize) -> Option<f64> {
    if m == 0 || phase.is_empty() {
        return None;
    }
    let mut z: Vec<f64> = phase.iter().step_by(m).copied().collect();
    if z.len() < dmax + 2 {
        return None;
    }
    let mut d = 0usize;
    loop {
        let r1 = lag1_acf(&z)?;
        let delta = r1 / (1.0 + r1);
        if delta < 0.25 || d >= dmax {
            let p = -2.0 * (delta + d as f64);
            return Some(p + 2.0);
        }
        // first differences, in place
        for i in 0..z.len() - 1 {
            z[i] = z[i + 1] - z[i];
        }
        z.pop();
        d += 1;
    }
}

/// Barnes' theoretical B1(n, μ) = n(1 − n^μ)/(2(n − 1)(1 − 2^μ)) for n
/// rate samples with σ²_y(τ) ∝ τ^μ (Barnes; NIST SP 1065; μ = 0 by its limit
/// n ln n / (2(n − 1) ln 2)).
///
/// # Examples
/// ```
/// use fogkit::allan::noise_id::b1_theoretical;
/// // White FM: B1 = 1 for any n.
/// assert!((b1_theoretical(50, -1.0) - 1.0).abs() < 1e-12);
/// ```
pub fn b1_theoretical(n: usize, mu: f64) -> f64 {
    let nf = n as f64;
    if mu.abs() < 1e-12 {
        nf * nf.ln() / (2.0 * (nf - 1.0) * std::f64::consts::LN_2)
    } else {
        nf * (1.0 - nf.powf(mu)) / (2.0 * (nf - 1.0) * (1.0 - 2f64.powf(mu)))
    }
}

/// Theoretical R(n) = MVAR/AVAR at averaging factor `m` for noise `alpha`,
/// from the Greenhall–Riley kernel: sz(0, 1, α, 2)/sz(0, m, α, 2)
/// (1/m for white PM; → 0.5, 0.67, 0.82 for white, flicker, random-walk FM).
///
/// # Examples
/// ```
/// use fogkit::allan::noise_id::rn_theoretical;
/// assert!((rn_theoretical(2, 16) - 1.0 / 16.0).abs() < 1e-12);
/// assert!((rn_theoretical(0, 1000) - 0.5).abs() < 1e-3);
/// ```
pub fn rn_theoretical(alpha: i32, m: usize) -> f64 {
    if m <= 1 {
        return 1.0;
    }
    kernel_sz0(alpha, 2, Some(1.0)) / kernel_sz0(alpha, 2, Some(m as f64))
}

/// Measured R(n) = MVAR(m)/AVAR(m) from phase (overlapping estimators;
/// τ0 cancels). `None` if fewer than 3m + 1 points or zero AVAR.
fn rn_measured(x: &[f64], m: usize) -> Option<f64> {
    let n = x.len();
    if m == 0 || n < 3 * m + 1 {
        return None;
    }
    // Second differences w_i = x_{i+2m} − 2x_{i+m} + x_i, i = 0 .. n−2m−1,
    // formed where needed (no copy of the record's size) in one pass: the
    // sum of their squares, and the sliding sums s of m consecutive w
    // (n − 3m + 1 of them), each sum added in index order as a sequential
    // fold from −0.0 (`Iterator::sum`'s) adds it.
    let w = |i: usize| x[i + 2 * m] - 2.0 * x[i + m] + x[i];
    let len = n - 2 * m;
    let (mut sq, mut s) = (-0.0f64, -0.0f64);
    for i in 0..m {
        let v = w(i);
        sq += v * v;
        s += v;
    }
    let mut acc = s * s;
    for i in m..len {
        let v = w(i);
        sq += v * v;
        s += v - w(i - m);
        acc += s * s;
    }
    let avar = sq / (2.0 * (m * m) as f64 * len as f64);
    let terms = n - 3 * m + 1;
    let mf = m as f64;
    let mvar = acc / (2.0 * mf * mf * mf * mf * terms as f64);
    let r = mvar / avar;
    if avar > 0.0 && r.is_finite() {
        Some(r)
    } else {
        None
    }
}

fn alpha_range(kind: DevKind) -> (i32, i32, usize) {
    match kind {
        DevKind::Hdev | DevKind::Ohdev => (-4, 2, 3),
        _ => (-2, 2, 2),
    }
}

/// B1 (+ R(n)) identification at averaging factor m (module docs).
fn identify_b1(phase: &[f64], m: usize) -> Option<NoiseId> {
    let n_y = (phase.len() - 1) / m;
    if n_y < 3 {
        return None;
    }
    let y: Vec<f64> = (0..n_y)
        .map(|i| phase[(i + 1) * m] - phase[i * m])
        .collect();
    let nf = n_y as f64;
    let mean = y.iter().sum::<f64>() / nf;
    let s2 = y.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (nf - 1.0);
    let a2 = y
        .windows(2)
        .map(|w| (w[1] - w[0]) * (w[1] - w[0]))
        .sum::<f64>()
        / (2.0 * (nf - 1.0));
    let b1 = s2 / a2;
    if !(a2 > 0.0 && b1.is_finite()) {
        return None;
    }
    // B1(n, μ) increases with μ: pick μ by half-integer boundaries.
    let mu = if b1 < b1_theoretical(n_y, -1.5) {
        -2
    } else if b1 < b1_theoretical(n_y, -0.5) {
        -1
    } else if b1 < b1_theoretical(n_y, 0.5) {
        0
    } else {
        1
    };
    let b1_only = NoiseId {
        alpha: -mu - 1,
        method: NoiseIdMethod::B1,
        statistic: b1,
    };
    if mu > -2 {
        return Some(b1_only);
    }
    let pm_default = NoiseId {
        alpha: 2,
        ..b1_only
    };
    if m == 1 {
        // R(1) = 1 for every noise type: no information.
        return Some(pm_default);
    }
    // PM by B1: R(n) tells white PM, flicker PM and white FM apart (theory
    // 1/m, ~0.15–0.3 and ~0.5), better than B1 from a handful of intervals.
    let Some(rn) = rn_measured(phase, m) else {
        return Some(pm_default);
    };
    let (r2, r1, r0) = (
        rn_theoretical(2, m),
        rn_theoretical(1, m),
        rn_theoretical(0, m),
    );
    let alpha = if rn < (r2 * r1).sqrt() {
        2
    } else if rn < (r1 * r0).sqrt() {
        1
    } else {
        0
    };
    Some(NoiseId {
        alpha,
        method: NoiseIdMethod::B1Rn,
        statistic: rn,
    })
}

/// Identify the dominant power-law noise α of `phase` at averaging factor
/// `m` for a `kind` deviation: lag-1 autocorrelation when the decimated
/// phase has ≥ [`LAG1_MIN_POINTS`] points, else B1 ratio and R(n)
/// (module docs). `None` when neither applies.
///
/// # Examples
/// ```
/// use fogkit::allan::{noise_id::{identify, NoiseIdMethod}, DevKind};
/// // White phase noise (α = 2) from a small LCG.
/// let mut s = 7u64;
/// let x: Vec<f64> = (0..2000)
///     .map(|_| {
///         s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
///         (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
///     })
///     .collect();
/// let id = identify(&x, 4, DevKind::Oadev).unwrap();
/// assert_eq!(id.alpha, 2);
/// assert_eq!(id.method, NoiseIdMethod::Lag1Acf);
/// ```
pub fn identify(phase: &[f64], m: usize, kind: DevKind) -> Option<NoiseId> {
    if m == 0 || phase.len() < 2 {
        return None;
    }
    // the lag-1 method looks at no more than LAG1_MAX_POINTS decimated points
    let phase = &phase[..phase.len().min((LAG1_MAX_POINTS - 1) * m + 1)];
    // only the decimated points are used, and so only they are checked
    if phase.iter().step_by(m).any(|v| !v.is_finite()) {
        return None;
    }
    let (lo, hi, dmax) = alpha_range(kind);
    let n_dec = (phase.len() - 1) / m + 1;
    if n_dec >= LAG1_MIN_POINTS {
        let est = lag1_alpha_estimate(phase, m, dmax)?;
        let alpha = (est.round() as i32).clamp(lo, hi);
        return Some(NoiseId {
            alpha,
            method: NoiseIdMethod::Lag1Acf,
            statistic: est,
        });
    }
    identify_b1(phase, m)
}

/// Phase points per step of [`identify_all`]'s sweeps: every factor takes
/// its decimated points in the step before the next (the step stays in
/// cache, so the phase is read from memory once for all the factors).
const SWEEP_STEP: usize = 1 << 15;

/// [`identify`] at every factor of `ms`, in order: the same results, bit
/// for bit, computed together.
///
/// The lag-1 factors are identified in two sweeps over the phase, each
/// reading it from memory once for all of them (rather than two strided
/// passes per factor, and a copy of its points): the first takes the
/// running sums of the decimated points and of their first, second (and
/// third) differences, for the means; the second the autocorrelation sums
/// of all of them, so r₁ is at hand for whichever difference the method
/// stops at. Every difference and every sum is formed and added in the
/// order [`lag1_alpha_estimate`] forms and adds it. The factors of the B1
/// fallback (few points) are identified as by [`identify`]. Parallel over
/// groups of factors (as many as threads, of about equal points); each
/// factor's sums are those of [`identify`], so the result does not depend
/// on the number of threads.
///
/// # Examples
/// ```
/// use fogkit::allan::{noise_id::{identify, identify_all}, DevKind};
/// let mut s = 7u64;
/// let x: Vec<f64> = (0..5000)
///     .map(|_| {
///         s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
///         (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
///     })
///     .collect();
/// let ms = [1, 2, 4, 8, 100, 1000];
/// let all = identify_all(&x, &ms, DevKind::Oadev);
/// for (m, id) in ms.iter().zip(&all) {
///     assert_eq!(*id, identify(&x, *m, DevKind::Oadev));
/// }
/// ```
pub fn identify_all(phase: &[f64], ms: &[usize], kind: DevKind) -> Vec<Option<NoiseId>> {
    identify_all_with(phase, None, ms, kind)
}

/// [`identify_all`] with `every_8th` (x_{8t} for every 8t < len, e.g.
/// what the rate integration kept aside: `FinitePhase::every_8th`) at
/// hand: the factors that are multiples of 8 read their points from
/// there in every sweep, not from the whole record. The same results, bit
/// for bit.
pub(crate) fn identify_all_with(
    phase: &[f64],
    every_8th: Option<&[f64]>,
    ms: &[usize],
    kind: DevKind,
) -> Vec<Option<NoiseId>> {
    use rayon::prelude::*;
    debug_assert!(every_8th.is_none_or(|e| e.len() == phase.len().div_ceil(COPY_STRIDE_MIN)));
    let (lo, hi, dmax) = alpha_range(kind);
    let mut out: Vec<Option<NoiseId>> = vec![None; ms.len()];
    // the lag-1 factors, ascending, with their numbers of points
    let mut lag1: Vec<(usize, usize, usize)> = Vec::new(); // (index, m, points)
    let mut fallback: Vec<usize> = Vec::new();
    for (k, &m) in ms.iter().enumerate() {
        if m == 0 || phase.len() < 2 {
            continue;
        }
        let len = phase.len().min((LAG1_MAX_POINTS - 1) * m + 1);
        let n_dec = (len - 1) / m + 1;
        if n_dec >= LAG1_MIN_POINTS {
            lag1.push((k, m, n_dec));
        } else {
            fallback.push(k);
        }
    }
    lag1.sort_unstable_by_key(|&(_, m, _)| m);
    // groups: runs of consecutive factors of about equal points, one per
    // thread
    let total: usize = lag1.iter().map(|t| t.2).sum();
    let share = total.div_ceil(rayon::current_num_threads().max(1)).max(1);
    let mut groups: Vec<&[(usize, usize, usize)]> = Vec::new();
    let mut rest = &lag1[..];
    while !rest.is_empty() {
        let (mut work, mut take) = (0usize, 0usize);
        for &(_, _, n) in rest {
            if take > 0 && work + n > share {
                break;
            }
            work += n;
            take += 1;
        }
        let (a, b) = rest.split_at(take);
        groups.push(a);
        rest = b;
    }
    let found: Vec<Vec<(usize, Option<f64>)>> = groups
        .par_iter()
        .map(|g| {
            if dmax >= 3 {
                lanes::run(Sweeps::<3>(phase, every_8th, g))
            } else {
                lanes::run(Sweeps::<2>(phase, every_8th, g))
            }
        })
        .collect();
    for (k, est) in found.into_iter().flatten() {
        out[k] = est.map(|est| NoiseId {
            alpha: (est.round() as i32).clamp(lo, hi),
            method: NoiseIdMethod::Lag1Acf,
            statistic: est,
        });
    }
    let fb: Vec<Option<NoiseId>> = fallback
        .par_iter()
        .map(|&k| identify(phase, ms[k], kind))
        .collect();
    for (&k, id) in fallback.iter().zip(fb) {
        out[k] = id;
    }
    out
}

/// Factors at least this far apart (and a common divisor of them) have their
/// points copied in [`lag1_sweeps`]' first sweep, read from the copy after.
const COPY_STRIDE_MIN: usize = 8;

/// Whether factor m's points are read from the copy of every g-th phase
/// point ([`lag1_sweeps`]).
fn copied(g: usize, m: usize) -> bool {
    g >= COPY_STRIDE_MIN && m.is_multiple_of(g)
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// The decimated points z_t = x_{tm} (t < n) of every factor (m, n) of
/// `fs`, in [`SWEEP_STEP`] steps of the phase: `take(f, points)` for factor
/// f and its points of one step, in order.
#[inline(always)]
fn sweep<'a>(phase: &'a [f64], fs: &[(usize, usize, usize)], take: &mut impl Take<'a>) {
    let end = fs
        .iter()
        .map(|&(_, m, n)| (n - 1) * m + 1)
        .max()
        .unwrap_or(0);
    let mut c0 = 0;
    while c0 < end {
        let c1 = (c0 + SWEEP_STEP).min(end);
        for (f, &(_, m, n)) in fs.iter().enumerate() {
            let k0 = c0.div_ceil(m);
            let k1 = c1.div_ceil(m).min(n);
            if k0 < k1 {
                take.take(f, phase[k0 * m..].iter().step_by(m).take(k1 - k0).copied());
            }
        }
        c0 = c1;
    }
}

/// What a [`sweep`] does with each factor's points of a step (a trait,
/// not a closure, so that the lanes' operations inside are compiled for
/// the vector unit `lanes::run` chose: inlined by `#[inline(always)]`).
trait Take<'a> {
    fn take(&mut self, f: usize, z: Points<'a>);
}

/// The decimated points of one factor in one step of [`sweep`].
type Points<'a> = std::iter::Copied<std::iter::Take<std::iter::StepBy<std::slice::Iter<'a, f64>>>>;

/// The d-th differences of the decimated points, d = 0 ..= D, formed as
/// they arrive: z_{d+1}[i] = z_d[i+1] − z_d[i], as
/// [`lag1_alpha_estimate`]'s in-place differencing forms them.
#[derive(Clone, Copy)]
struct Diffs<const D: usize> {
    /// The last difference of each order below D.
    last: [f64; 3],
    /// Points taken.
    seen: usize,
}

impl<const D: usize> Diffs<D> {
    /// Takes z_t (t = `seen`); `out(d, v)` for each difference z_d[t − d]
    /// that it completes, d = 0 ..= min(t, D), in increasing d.
    #[inline(always)]
    fn take(&mut self, v: f64, mut out: impl FnMut(usize, f64)) {
        let t = self.seen;
        self.seen = t + 1;
        out(0, v);
        if t == 0 {
            self.last[0] = v;
            return;
        }
        let d1 = v - self.last[0];
        out(1, d1);
        self.last[0] = v;
        if t == 1 {
            self.last[1] = d1;
            return;
        }
        let d2 = d1 - self.last[1];
        out(2, d2);
        self.last[1] = d1;
        if D >= 3 {
            if t >= 3 {
                out(3, d2 - self.last[2]);
            }
            self.last[2] = d2;
        }
    }
}

/// The sums of the first sweep: Σ z_d for d = 0 ..= D, each in
/// [`SUM_LANES`] lanes by the index of z_d (as [`lag1_acf`] adds them,
/// from −0.0).
#[derive(Clone, Copy)]
struct MeanSums<const D: usize> {
    diffs: Diffs<D>,
    sum: [[f64; SUM_LANES]; 4],
}

/// The sums of the second sweep: [`lag1_acf`]'s Σ(z_t − z̄)² and
/// Σ(z_t − z̄)(z_{t+1} − z̄) of each difference order d = 0 ..= D, with its
/// mean given.
#[derive(Clone, Copy)]
struct AcfSums<const D: usize> {
    diffs: Diffs<D>,
    mean: [f64; 4],
    prev: [f64; 4],
    /// (in lanes, as `sum`)
    den: [[f64; SUM_LANES]; 4],
    num: [[f64; SUM_LANES]; 4],
}

/// [`lag1_sweeps`] as a kernel on four lanes ([`lanes::run`]: AVX2
/// registers where the processor has them, else arrays; the same bits).
struct Sweeps<'a, const D: usize>(&'a [f64], Option<&'a [f64]>, &'a [(usize, usize, usize)]);

impl<const D: usize> X4Op for Sweeps<'_, D> {
    type Output = Vec<(usize, Option<f64>)>;
    #[inline(always)]
    fn run<X: X4>(self, x: X) -> Self::Output {
        lag1_sweeps::<D, X>(x, self.0, self.1, self.2)
    }
}

/// The lag-1 estimates (unrounded α, as [`lag1_alpha_estimate`]) of the
/// factors `fs` (index, m, points), d_max = D; `every_8th` as
/// [`identify_all_with`]'s.
///
/// The autocorrelation sums of orders 0 and 1 are taken for every factor;
/// those of orders 2 ..= D only for the factors whose estimate reaches
/// them (δ ≥ 0.25 at d = 1: flicker and random-walk FM), in a third sweep
/// of those factors alone. Each order's sums are the same either way.
#[inline(always)]
fn lag1_sweeps<const D: usize, X: X4>(
    x4: X,
    phase: &[f64],
    every_8th: Option<&[f64]>,
    fs: &[(usize, usize, usize)],
) -> Vec<(usize, Option<f64>)> {
    let diffs = Diffs::<D> {
        last: [0.0; 3],
        seen: 0,
    };
    let mut means: Vec<MeanSums<D>> = vec![
        MeanSums {
            diffs,
            sum: [[-0.0; SUM_LANES]; 4],
        };
        fs.len()
    ];
    // The factors of at least COPY_STRIDE_MIN and their common divisor g.
    let g = fs
        .iter()
        .filter(|f| f.1 >= COPY_STRIDE_MIN)
        .fold(0, |g, f| gcd(g, f.1));
    // Given every 8th point and g a multiple of 8 (octave grids), those
    // factors read their points from there (x_{tm} = every_8th[t·m/8]) in
    // every sweep, and the record only for the others. (Else, e.g. the
    // decade grid's 10, 20, 40, …, they would read the record in every
    // sweep: the copy below serves them better.)
    let given = every_8th.filter(|_| g > 0 && g.is_multiple_of(COPY_STRIDE_MIN));
    let mut copy: Vec<f64> = Vec::new();
    let g = if let Some(every) = given {
        let g = COPY_STRIDE_MIN;
        for in_copy in [false, true] {
            let x = if in_copy { every } else { phase };
            let (ks, sub) = split_factors(fs, g, (0..fs.len()).collect(), in_copy);
            let mut part: Vec<MeanSums<D>> = ks.iter().map(|&k| means[k]).collect();
            let mut pass = MeanPass {
                x4,
                means: &mut part,
                copy: &mut copy,
            };
            sweep(x, &sub, &mut pass);
            for (&k, s) in ks.iter().zip(part) {
                means[k] = s;
            }
        }
        g
    } else {
        // Else, g at least COPY_STRIDE_MIN: the later sweeps read those
        // factors' points from a copy of every g-th phase point, taken in
        // this one (x_{tm} = copy[t·m/g]), so the record is read from
        // memory once instead of twice or three times.
        let copy_len = fs
            .iter()
            .filter(|f| copied(g, f.1))
            .map(|&(_, m, n)| (n - 1) * m / g + 1)
            .max()
            .unwrap_or(0);
        copy.reserve_exact(copy_len);
        let mut with_copy = fs.to_vec();
        if copy_len > 0 {
            with_copy.push((usize::MAX, g, copy_len));
        }
        let mut pass = MeanPass {
            x4,
            means: &mut means,
            copy: &mut copy,
        };
        sweep(phase, &with_copy, &mut pass);
        g
    };
    let copy: &[f64] = given.unwrap_or(&copy);
    // the second and third sweeps: of the phase (the factors not copied),
    // then of the copy (those copied, m/g apart there)
    let fresh: Vec<AcfSums<D>> = means
        .iter()
        .zip(fs)
        .map(|(s, &(_, _, n))| AcfSums {
            diffs,
            mean: std::array::from_fn(|d| {
                if d <= D {
                    fold_sum_lanes(s.sum[d]) / (n - d) as f64
                } else {
                    0.0
                }
            }),
            prev: [0.0; 4],
            den: [[0.0; SUM_LANES]; 4],
            num: [[0.0; SUM_LANES]; 4],
        })
        .collect();
    let mut acfs = fresh.clone();
    let all: Vec<usize> = (0..fs.len()).collect();
    acf_sweeps::<D, X>(x4, true, phase, copy, fs, g, &all, &mut acfs);
    // the factors whose estimate goes on to d = 2: their orders 2 ..= D
    let needy: Vec<usize> = (0..fs.len())
        .filter(|&f| matches!(lag1_estimate::<D>(&acfs[f], 1), Err(2)))
        .collect();
    if !needy.is_empty() {
        let mut more: Vec<AcfSums<D>> = needy.iter().map(|&f| fresh[f]).collect();
        acf_sweeps::<D, X>(x4, false, phase, copy, fs, g, &needy, &mut more);
        for (&f, a) in needy.iter().zip(&more) {
            for d in 2..=D {
                acfs[f].den[d] = a.den[d];
                acfs[f].num[d] = a.num[d];
            }
        }
    }
    fs.iter()
        .zip(&acfs)
        .map(|(&(index, _, _), a)| (index, lag1_estimate::<D>(a, D).unwrap_or(None)))
        .collect()
}

/// The second (`lo_orders`: orders 0 and 1) or third (orders 2 ..= D)
/// sweep of [`lag1_sweeps`] over the factors `which` of `fs`: of the phase
/// (the factors not copied), then of the copy (those copied, m/g apart
/// there).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn acf_sweeps<const D: usize, X: X4>(
    x4: X,
    lo_orders: bool,
    phase: &[f64],
    copy: &[f64],
    fs: &[(usize, usize, usize)],
    g: usize,
    which: &[usize],
    acfs: &mut [AcfSums<D>],
) {
    for in_copy in [false, true] {
        let (ks, sub) = split_factors(fs, g, which.to_vec(), in_copy);
        if sub.is_empty() {
            continue;
        }
        let x = if in_copy { copy } else { phase };
        let mut part: Vec<AcfSums<D>> = ks.iter().map(|&k| acfs[k]).collect();
        if lo_orders {
            acf_sweep::<D, 0, 1, X>(x4, x, &sub, &mut part);
        } else {
            acf_sweep::<D, 2, D, X>(x4, x, &sub, &mut part);
        }
        for (&k, a) in ks.iter().zip(part) {
            acfs[k] = a;
        }
    }
}

/// The factors fs[which[k]] read from the copy of every g-th point
/// (`in_copy`, at m/g there) or from the record (the others): their places
/// k in `which`, and their (index, factor there, points).
fn split_factors(
    fs: &[(usize, usize, usize)],
    g: usize,
    which: Vec<usize>,
    in_copy: bool,
) -> (Vec<usize>, Vec<(usize, usize, usize)>) {
    which
        .iter()
        .enumerate()
        .filter(|(_, &f)| copied(g, fs[f].1) == in_copy)
        .map(|(k, &f)| {
            let (i, m, n) = fs[f];
            (k, (i, if in_copy { m / g } else { m }, n))
        })
        .unzip()
}

/// [`lag1_alpha_estimate`]'s loop on the sums `a`: d = 0, 1, … until
/// δ < 0.25 or D; `Err(d)` where it would go on to an order d above
/// `known` (whose sums are not taken yet).
fn lag1_estimate<const D: usize>(a: &AcfSums<D>, known: usize) -> Result<Option<f64>, usize> {
    let mut d = 0usize;
    loop {
        if d > known {
            return Err(d);
        }
        let (num, den) = (fold_sum_lanes(a.num[d]), fold_sum_lanes(a.den[d]));
        let r1 = num / den;
        if !(den > 0.0 && r1.is_finite()) {
            return Ok(None);
        }
        let delta = r1 / (1.0 + r1);
        if delta < 0.25 || d >= D {
            let p = -2.0 * (delta + d as f64);
            return Ok(Some(p + 2.0));
        }
        d += 1;
    }
}

/// The second sweep: [`AcfSums`] of the orders LO ..= HI of each factor
/// of `fs` (the other orders' sums are left as they come).
#[inline(always)]
fn acf_sweep<const D: usize, const LO: usize, const HI: usize, X: X4>(
    x4: X,
    phase: &[f64],
    fs: &[(usize, usize, usize)],
    acfs: &mut [AcfSums<D>],
) {
    sweep(phase, fs, &mut AcfPass::<D, LO, HI, X> { x4, acfs });
}

/// The first sweep's [`Take`]: [`MeanSums`] of each factor, and the copy
/// (the factor after the last).
struct MeanPass<'m, const D: usize, X> {
    x4: X,
    means: &'m mut [MeanSums<D>],
    copy: &'m mut Vec<f64>,
}

impl<'a, const D: usize, X: X4> Take<'a> for MeanPass<'_, D, X> {
    #[inline(always)]
    fn take(&mut self, f: usize, mut z: Points<'a>) {
        if f == self.means.len() {
            self.copy.extend(z);
            return;
        }
        // (in registers for the step)
        let mut s = self.means[f];
        // the first D points complete their orders one by one
        while s.diffs.seen < D {
            let Some(v) = z.next() else { break };
            let (sum, t) = (&mut s.sum, s.diffs.seen);
            s.diffs.take(v, |d, x| sum[d][(t - d) % SUM_LANES] += x);
        }
        s.steady(self.x4, z);
        self.means[f] = s;
    }
}

/// The later sweeps' [`Take`]: [`AcfSums`] of orders LO ..= HI.
struct AcfPass<'m, const D: usize, const LO: usize, const HI: usize, X> {
    x4: X,
    acfs: &'m mut [AcfSums<D>],
}

impl<'a, const D: usize, const LO: usize, const HI: usize, X: X4> Take<'a>
    for AcfPass<'_, D, LO, HI, X>
{
    #[inline(always)]
    fn take(&mut self, f: usize, mut z: Points<'a>) {
        let mut a = self.acfs[f];
        // the first D + 1 points start their orders one by one
        while a.diffs.seen <= D {
            let Some(v) = z.next() else { break };
            let t = a.diffs.seen;
            let (mean, prev, den, num) = (&a.mean, &mut a.prev, &mut a.den, &mut a.num);
            a.diffs.take(v, |d, x| {
                let c = x - mean[d];
                if t == d {
                    prev[d] = c;
                    den[d] = [0.0; SUM_LANES];
                    num[d] = [0.0; SUM_LANES];
                    den[d][0] = c * c;
                } else {
                    let l = (t - d) % SUM_LANES;
                    den[d][l] += c * c;
                    num[d][l] += prev[d] * c;
                    prev[d] = c;
                }
            });
        }
        a.steady::<LO, HI, X>(self.x4, z);
        self.acfs[f] = a;
    }
}

/// A vector whose last lane is `s` (what [`X4::shift_in`] takes from it).
#[inline(always)]
fn last_lane<X: X4>(x: X, s: f64) -> X::V {
    x.of_lanes([0.0, 0.0, 0.0, s])
}

/// What [`Diffs::steady`] gives its points to (a trait, not closures, for
/// the reason of [`Take`]).
trait Sink<X: X4> {
    /// Four points: x[d] holds their differences z_d as lanes.
    fn four(&mut self, x4: X, x: &[X::V; 4]);
    /// One point of a last group of fewer than four, at place k of it.
    fn one(&mut self, x4: X, k: usize, x: &[f64; 4]);
}

impl<const D: usize> Diffs<D> {
    /// [`Diffs::take`] of every point of `z` once every order is complete
    /// at each point (D points taken), without the start's branches, four
    /// points at a time where there are four: `four(x)` with x[d] the
    /// differences z_d of the four points as lanes (x[3] = z_3 for D ≥ 3,
    /// else 0), `one(k, x)` for each point of a last group of fewer, with
    /// x = [z_0, z_1, z_2, z_3] of the point and k its place in the group.
    ///
    /// Lane k (or place k) is the point's place j mod 4 in the step
    /// (j = 0, 1, …), so each sum's lanes stay in registers.
    #[inline(always)]
    fn steady<X: X4>(&mut self, x4: X, mut z: impl Iterator<Item = f64>, sink: &mut impl Sink<X>) {
        // the last point and differences as the last lanes of vectors
        // (X4::shift_in takes the value before each lane's from there)
        let [mut l0, mut l1, mut l2] = self.last.map(|l| last_lane(x4, l));
        let mut n = 0;
        let mut rest = [0.0f64; 3];
        let mut left = 0;
        while let Some(a) = z.next() {
            let Some(b) = z.next() else {
                (rest[0], left) = (a, 1);
                break;
            };
            let Some(c) = z.next() else {
                (rest[0], rest[1], left) = (a, b, 2);
                break;
            };
            let Some(d) = z.next() else {
                (rest, left) = ([a, b, c], 3);
                break;
            };
            let v = x4.of_lanes([a, b, c, d]);
            let d1 = x4.sub(v, x4.shift_in(l0, v));
            let d2 = x4.sub(d1, x4.shift_in(l1, d1));
            let d3 = if D >= 3 {
                x4.sub(d2, x4.shift_in(l2, d2))
            } else {
                x4.splat(0.0)
            };
            sink.four(x4, &[v, d1, d2, d3]);
            (l0, l1) = (v, d1);
            if D >= 3 {
                l2 = d2;
            }
            n += 4;
        }
        let [mut l0, mut l1, mut l2] = [l0, l1, l2].map(|l| x4.lanes(l)[3]);
        for (k, &v) in rest[..left].iter().enumerate() {
            let d1 = v - l0;
            let d2 = d1 - l1;
            sink.one(x4, k, &[v, d1, d2, if D >= 3 { d2 - l2 } else { 0.0 }]);
            if D >= 3 {
                l2 = d2;
            }
            l0 = v;
            l1 = d1;
        }
        self.last = [l0, l1, l2];
        self.seen += n + left;
    }
}

/// [`MeanSums::steady`]'s [`Sink`]: Σ z_d in lanes.
struct MeanSink<const D: usize, V>([V; 4]);

impl<const D: usize, X: X4> Sink<X> for MeanSink<D, X::V> {
    #[inline(always)]
    fn four(&mut self, x4: X, x: &[X::V; 4]) {
        for (s, &v) in self.0.iter_mut().zip(x).take(D + 1) {
            *s = x4.add(*s, v);
        }
    }
    #[inline(always)]
    fn one(&mut self, x4: X, k: usize, x: &[f64; 4]) {
        for (s, &v) in self.0.iter_mut().zip(x).take(D + 1) {
            let mut l = x4.lanes(*s);
            l[k] += v;
            *s = x4.of_lanes(l);
        }
    }
}

// (order d indexes several arrays in step)
#[allow(clippy::needless_range_loop)]
impl<const D: usize> MeanSums<D> {
    /// The sums of every point of `z` ([`Diffs::steady`]).
    #[inline(always)]
    fn steady<X: X4>(&mut self, x4: X, z: impl Iterator<Item = f64>) {
        let (mut sum, t0) = (self.sum, self.diffs.seen);
        for (d, s) in sum.iter_mut().enumerate().take(D + 1) {
            s.rotate_left(lane_shift(t0, d));
        }
        let mut sink = MeanSink::<D, X::V>(std::array::from_fn(|d| x4.of_lanes(sum[d])));
        self.diffs.steady(x4, z, &mut sink);
        for d in 0..=D {
            sum[d] = x4.lanes(sink.0[d]);
        }
        for (d, s) in sum.iter_mut().enumerate().take(D + 1) {
            s.rotate_right(lane_shift(t0, d));
        }
        self.sum = sum;
    }
}

/// [`AcfSums::steady`]'s [`Sink`]: the centred sums of orders LO ..= HI.
struct AcfSink<const LO: usize, const HI: usize, V> {
    mean: [f64; 4],
    means: [V; 4],
    /// The last centred value of each order, in the last lane.
    prev: [V; 4],
    den: [V; 4],
    num: [V; 4],
}

// (order d indexes several arrays in step)
#[allow(clippy::needless_range_loop)]
impl<const LO: usize, const HI: usize, X: X4> Sink<X> for AcfSink<LO, HI, X::V> {
    #[inline(always)]
    fn four(&mut self, x4: X, x: &[X::V; 4]) {
        for d in LO..=HI {
            let c = x4.sub(x[d], self.means[d]);
            let p = x4.shift_in(self.prev[d], c);
            self.den[d] = x4.add(self.den[d], x4.mul(c, c));
            self.num[d] = x4.add(self.num[d], x4.mul(p, c));
            self.prev[d] = c;
        }
    }
    #[inline(always)]
    fn one(&mut self, x4: X, k: usize, x: &[f64; 4]) {
        for d in LO..=HI {
            let c = x[d] - self.mean[d];
            let (mut dl, mut nl) = (x4.lanes(self.den[d]), x4.lanes(self.num[d]));
            dl[k] += c * c;
            nl[k] += x4.lanes(self.prev[d])[3] * c;
            self.den[d] = x4.of_lanes(dl);
            self.num[d] = x4.of_lanes(nl);
            self.prev[d] = last_lane(x4, c);
        }
    }
}

impl<const D: usize> AcfSums<D> {
    /// The sums of orders LO ..= HI over every point of `z`, once every
    /// order has started (D + 1 points taken; [`Diffs::steady`]): the
    /// operations of the second sweep's start, without its branches.
    #[inline(always)]
    fn steady<const LO: usize, const HI: usize, X: X4>(
        &mut self,
        x4: X,
        z: impl Iterator<Item = f64>,
    ) {
        let (mut den, mut num) = (self.den, self.num);
        let t0 = self.diffs.seen;
        for d in LO..=HI {
            den[d].rotate_left(lane_shift(t0, d));
            num[d].rotate_left(lane_shift(t0, d));
        }
        let mut sink = AcfSink::<LO, HI, X::V> {
            mean: self.mean,
            means: std::array::from_fn(|d| x4.splat(self.mean[d])),
            prev: self.prev.map(|p| last_lane(x4, p)),
            den: std::array::from_fn(|d| x4.of_lanes(den[d])),
            num: std::array::from_fn(|d| x4.of_lanes(num[d])),
        };
        self.diffs.steady(x4, z, &mut sink);
        for d in LO..=HI {
            den[d] = x4.lanes(sink.den[d]);
            num[d] = x4.lanes(sink.num[d]);
            den[d].rotate_right(lane_shift(t0, d));
            num[d].rotate_right(lane_shift(t0, d));
        }
        let prev = sink.prev.map(|p| x4.lanes(p)[3]);
        (self.prev, self.den, self.num) = (prev, den, num);
    }
}

/// [`identify`]'s α only.
///
/// # Examples
/// ```
/// use fogkit::allan::{noise_id::identify_alpha, DevKind};
/// assert_eq!(identify_alpha(&[1.0, 1.0, 1.0], 1, DevKind::Adev), None);
/// ```
pub fn identify_alpha(phase: &[f64], m: usize, kind: DevKind) -> Option<i32> {
    identify(phase, m, kind).map(|id| id.alpha)
}

/// α for each averaging factor of a curve: [`identify_alpha`], with an
/// unidentifiable τ taking the α of the nearest earlier identified τ (still
/// `None` before the first identification).
///
/// # Examples
/// ```
/// use fogkit::allan::{noise_id::identify_curve, DevKind};
/// let x: Vec<f64> = (0..200).map(|i| ((i * 7919) % 101) as f64).collect();
/// let a = identify_curve(&x, &[1, 2, 150], DevKind::Oadev);
/// assert_eq!(a.len(), 3);
/// assert_eq!(a[2], a[1]); // m = 150 leaves too few intervals
/// ```
pub fn identify_curve(phase: &[f64], ms: &[usize], kind: DevKind) -> Vec<Option<i32>> {
    use rayon::prelude::*;
    let found: Vec<Option<i32>> = ms
        .par_iter()
        .map(|&m| identify_alpha(phase, m, kind))
        .collect();
    carry_forward(found)
}

/// Each `None` takes the nearest earlier `Some` (still `None` before the
/// first): the step of [`identify_curve`] after the per-τ identification.
///
/// # Examples
/// ```
/// use fogkit::allan::noise_id::carry_forward;
/// assert_eq!(carry_forward(vec![None, Some(0), None, Some(-1), None]),
///            vec![None, Some(0), Some(0), Some(-1), Some(-1)]);
/// ```
pub fn carry_forward(found: Vec<Option<i32>>) -> Vec<Option<i32>> {
    let mut last = None;
    found
        .into_iter()
        .map(|a| {
            if a.is_some() {
                last = a;
            }
            last
        })
        .collect()
}

/// The identified noise types of a curve with isolated outliers removed:
/// each alpha becomes the median of itself and its two neighbours (the
/// ends keep theirs). The lag-1 estimate at one tau can land on the wrong
/// side of a rounding boundary by chance; a fit that weights the points by
/// their equivalent degrees of freedom should not trust such a point more
/// than its neighbours (a flicker-PM alpha between white-FM ones gives an
/// EDF several times too high).
///
/// # Examples
/// ```
/// use fogkit::allan::noise_id::smooth_alphas;
/// assert_eq!(smooth_alphas(&[0, 0, 1, 0, -1, -1, -2]), vec![0, 0, 0, 0, -1, -1, -2]);
/// ```
pub fn smooth_alphas(alphas: &[i32]) -> Vec<i32> {
    (0..alphas.len())
        .map(|i| {
            if i == 0 || i + 1 == alphas.len() {
                alphas[i]
            } else {
                let mut w = [alphas[i - 1], alphas[i], alphas[i + 1]];
                w.sort_unstable();
                w[1]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn b1_theory_limits() {
        // White PM: (n+1)/(1.5n) → 2/3; μ = 0 limit is continuous.
        assert!((b1_theoretical(10, -2.0) - 11.0 / 15.0).abs() < 1e-12);
        let near = b1_theoretical(20, 1e-6);
        assert!((near - b1_theoretical(20, 0.0)).abs() < 1e-5);
        // Random-walk FM: n(n+1)/6·… = n(1−n)/(2(n−1)(−1)) = n/2.
        assert!((b1_theoretical(12, 1.0) - 6.0).abs() < 1e-12);
    }

    #[test]
    fn rn_theory_values() {
        assert!((rn_theoretical(2, 8) - 0.125).abs() < 1e-12);
        assert!((rn_theoretical(-1, 4096) - 0.6746).abs() < 1e-3);
        assert!((rn_theoretical(-2, 4096) - 0.825).abs() < 1e-3);
        // Flicker PM lies between white PM and white FM.
        let r = rn_theoretical(1, 64);
        assert!(r > rn_theoretical(2, 64) && r < rn_theoretical(0, 64));
    }

    #[test]
    fn rn_measured_needs_points_and_nonzero_avar() {
        // A linear phase ramp has zero second differences: AVAR = 0 → None.
        let x: Vec<f64> = (0..100).map(|i| i as f64).collect();
        assert_eq!(rn_measured(&x, 3), None);
        assert_eq!(rn_measured(&x[..9], 3), None);
    }

    /// The one-pass form gives the bits of the form with the second
    /// differences in a vector (their squares summed, then the sliding sums).
    #[test]
    fn rn_measured_is_the_two_pass_form() {
        let two_pass = |x: &[f64], m: usize| {
            let n = x.len();
            let w: Vec<f64> = (0..n - 2 * m)
                .map(|i| x[i + 2 * m] - 2.0 * x[i + m] + x[i])
                .collect();
            let avar =
                w.iter().map(|v| v * v).sum::<f64>() / (2.0 * (m * m) as f64 * w.len() as f64);
            let mut s: f64 = w[..m].iter().sum();
            let mut acc = s * s;
            let terms = n - 3 * m + 1;
            for j in 1..terms {
                s += w[j + m - 1] - w[j - 1];
                acc += s * s;
            }
            let mf = m as f64;
            acc / (2.0 * mf * mf * mf * mf * terms as f64) / avar
        };
        // (values whose differences round)
        let x: Vec<f64> = cumsum(&noise(11, 5000), 0.0)
            .iter()
            .enumerate()
            .map(|(i, v)| v * std::f64::consts::FRAC_1_SQRT_2 + (i as f64 * 0.37).sin())
            .collect();
        for m in [1usize, 2, 7, 64, 333, 1666] {
            assert_eq!(
                rn_measured(&x, m).unwrap().to_bits(),
                two_pass(&x, m).to_bits(),
                "m={m}"
            );
        }
    }

    #[test]
    fn rn_measured_matches_definitions() {
        // Brute-force MVAR/AVAR (overlapping estimators of NIST SP 1065, τ0 = 1).
        let x: Vec<f64> = (0..200u64)
            .map(|i| ((i * 2_654_435_761) % 1000) as f64 / 100.0)
            .collect();
        for m in [1usize, 2, 5, 13] {
            let n = x.len();
            let d2 = |i: usize| x[i + 2 * m] - 2.0 * x[i + m] + x[i];
            let mf = m as f64;
            let avar = (0..n - 2 * m).map(|i| d2(i).powi(2)).sum::<f64>()
                / (2.0 * mf * mf * (n - 2 * m) as f64);
            let mvar = (0..=n - 3 * m)
                .map(|j| (j..j + m).map(d2).sum::<f64>().powi(2))
                .sum::<f64>()
                / (2.0 * mf.powi(4) * (n - 3 * m + 1) as f64);
            let r = rn_measured(&x, m).unwrap();
            assert!((r - mvar / avar).abs() < 1e-12 * r, "m={m}");
        }
    }

    use crate::allan::test_uniforms as noise;

    fn cumsum(v: &[f64], offset: f64) -> Vec<f64> {
        let mut acc = offset;
        v.iter()
            .map(|x| {
                acc += x;
                acc
            })
            .collect()
    }

    /// r₁ against the definition computed exactly (the mean as hi + lo,
    /// every sum compensated by `NeumaierSum`), 10⁵ points: within 1e-13 where the record
    /// wanders, trends, sits at −3e7 or starts with a 1000-σ spike; within
    /// 1e-9 for white noise about 1e9, where the mean itself rounds to
    /// ulp(1e9) (measured 1.9e-10; α is r₁ rounded through δ = r₁/(1 + r₁)).
    #[test]
    fn lag1_acf_is_the_exact_form() {
        fn exact(z: &[f64]) -> f64 {
            use crate::stats::NeumaierSum;
            let n = z.len() as f64;
            // the mean as hi + lo, lo the mean of the residuals
            let hi = NeumaierSum::of(z.iter().copied()) / n;
            let lo = NeumaierSum::of(z.iter().map(|&v| v - hi)) / n;
            let centred = |v: f64| (v - hi) - lo;
            let den = NeumaierSum::of(z.iter().map(|&v| centred(v).powi(2)));
            let num = NeumaierSum::of(z.windows(2).map(|w| centred(w[0]) * centred(w[1])));
            num / den
        }
        let n = 100_003;
        let w = noise(11, n);
        let rw = cumsum(&w, 0.0);
        let far: Vec<f64> = w.iter().map(|v| 1e9 + v).collect();
        let trend: Vec<f64> = w
            .iter()
            .enumerate()
            .map(|(i, v)| 5e3 * i as f64 + v)
            .collect();
        let walk_far = cumsum(&w, -3e7);
        let mut spike = w.clone();
        spike[0] = 1000.0 * (1.0f64 / 12.0).sqrt();
        for (name, z, tol) in [
            ("white", &w, 1e-13),
            ("walk", &rw, 1e-13),
            ("white about 1e9", &far, 1e-9),
            ("trend", &trend, 1e-13),
            ("walk from -3e7", &walk_far, 1e-13),
            ("first point a 1000-sigma spike", &spike, 1e-13),
        ] {
            let (r, want) = (lag1_acf(z).unwrap(), exact(z));
            assert!((r - want).abs() <= tol, "{name}: {r} against {want}");
        }
        assert_eq!(lag1_acf(&[3.0; 10]), None);
        assert_eq!(lag1_acf(&[3.0]), None);
        assert_eq!(lag1_acf(&[1.0, f64::NAN, 2.0]), None);
    }

    #[test]
    fn identify_all_is_identify_at_every_factor() {
        // white PM (stops at d = 0), white FM (d = 1), random-walk FM
        // (d = 2), a random run for the Hadamard kinds (d = 3), a large
        // offset, and records over many sweep steps
        let n = 3 * SWEEP_STEP + 1234;
        let w = noise(3, n);
        let rw = cumsum(&w, 0.0);
        let rrw = cumsum(&rw, 1e9);
        let rrr = cumsum(&rrw, 0.0);
        let mixed: Vec<f64> = w.iter().zip(&rrw).map(|(a, b)| a + 1e-4 * b).collect();
        let ms: Vec<usize> = vec![
            1, 2, 3, 4, 7, 8, 16, 100, 1000, 4096, 4097, 20_000, 40_000, 100_000, 1, 5,
        ];
        // grids whose factors from COPY_STRIDE_MIN on have a common divisor
        // (8, 10): their later sweeps read the copy
        let octave: Vec<usize> = (0..17).map(|k| 1usize << k).chain([24, 40]).collect();
        let decade = vec![1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 10_000, 50_000];
        for grid in [&ms, &octave, &decade] {
            for x in [&w, &rw, &rrw, &rrr, &mixed] {
                for kind in [DevKind::Oadev, DevKind::Mdev, DevKind::Hdev, DevKind::Ohdev] {
                    let all = identify_all(x, grid, kind);
                    for (&m, id) in grid.iter().zip(&all) {
                        assert_eq!(*id, identify(x, m, kind), "{kind} m={m}");
                    }
                    // with every 8th point at hand, as the rate integration
                    // keeps it
                    let every: Vec<f64> = x.iter().step_by(8).copied().collect();
                    assert_eq!(identify_all_with(x, Some(&every), grid, kind), all);
                    // the order of the factors does not matter
                    let rev: Vec<usize> = grid.iter().rev().copied().collect();
                    let back = identify_all(x, &rev, kind);
                    assert!(back.iter().rev().eq(all.iter()));
                }
            }
        }
        // every method and d occurs
        let methods: Vec<NoiseIdMethod> = [&w, &rw, &rrw, &rrr]
            .iter()
            .flat_map(|x| identify_all(x, &ms, DevKind::Hdev))
            .flatten()
            .map(|id| id.method)
            .collect();
        assert!(methods.contains(&NoiseIdMethod::Lag1Acf));
        assert!(methods.contains(&NoiseIdMethod::B1) || methods.contains(&NoiseIdMethod::B1Rn));
        let alphas: Vec<i32> = [&w, &rw, &rrw, &rrr]
            .iter()
            .filter_map(|x| identify_all(x, &[1], DevKind::Hdev)[0])
            .map(|id| id.alpha)
            .collect();
        assert_eq!(alphas, vec![2, 0, -2, -4]);
    }

    /// The sweeps on AVX2 registers (where the processor has them, as
    /// `identify_all` runs them) and on arrays: the same bits.
    #[test]
    fn sweeps_on_registers_are_the_sweeps_on_arrays() {
        use crate::stats::lanes::Plain;
        let w = noise(5, 3 * SWEEP_STEP + 77);
        let rw = cumsum(&w, 1e6);
        let fs: Vec<(usize, usize, usize)> = [1usize, 2, 3, 8, 16, 24, 100, 1000]
            .iter()
            .enumerate()
            .map(|(k, &m)| (k, m, (rw.len() - 1) / m + 1))
            .collect();
        let bits = |v: Vec<(usize, Option<f64>)>| {
            v.into_iter()
                .map(|(k, e)| (k, e.map(f64::to_bits)))
                .collect::<Vec<_>>()
        };
        for x in [&w, &rw] {
            let every: Vec<f64> = x.iter().step_by(8).copied().collect();
            for ev in [None, Some(&every[..])] {
                assert_eq!(
                    bits(lanes::run(Sweeps::<2>(x, ev, &fs))),
                    bits(Sweeps::<2>(x, ev, &fs).run(Plain))
                );
                assert_eq!(
                    bits(lanes::run(Sweeps::<3>(x, ev, &fs))),
                    bits(Sweeps::<3>(x, ev, &fs).run(Plain))
                );
            }
        }
    }

    #[test]
    fn identify_all_caps_the_points_as_identify() {
        // more than LAG1_MAX_POINTS decimated points at m = 1, 2
        let x = cumsum(&noise(9, LAG1_MAX_POINTS + 5000), 0.0);
        let ms = [1, 2, 3];
        for (&m, id) in ms.iter().zip(identify_all(&x, &ms, DevKind::Oadev)) {
            assert_eq!(id, identify(&x, m, DevKind::Oadev), "m={m}");
        }
    }

    #[test]
    fn identify_all_on_bad_input() {
        let mut x = cumsum(&noise(4, 5000), 0.0);
        let ms = [0, 1, 2, 7, 64, 400, 2000, 6000];
        x[14] = f64::NAN; // a decimated point of m = 1, 2, 7, not of 64
        let c = vec![3.0; 5000];
        let big: Vec<f64> = (0..5000)
            .map(|i| if i % 2 == 0 { 1e308 } else { -1e308 })
            .collect();
        for x in [&x[..], &c, &big, &x[..1], &[]] {
            for (&m, id) in ms.iter().zip(identify_all(x, &ms, DevKind::Adev)) {
                assert_eq!(id, identify(x, m, DevKind::Adev), "m={m}");
            }
        }
        assert_eq!(identify_all(&x, &[1, 64], DevKind::Adev)[0], None);
        assert!(identify_all(&x, &[1, 64], DevKind::Adev)[1].is_some());
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(identify(&[], 1, DevKind::Adev), None);
        assert_eq!(identify(&[1.0, f64::NAN, 2.0], 1, DevKind::Adev), None);
        assert_eq!(identify(&[1.0, 2.0, 3.0], 0, DevKind::Adev), None);
        assert_eq!(lag1_acf(&[2.0; 10]), None);
    }
}
