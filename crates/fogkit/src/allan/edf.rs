//! Equivalent degrees of freedom (EDF) of the Allan-family variance
//! estimators, per deviation kind and power-law noise type α
//! (S_y(f) ∝ f^α: 2 white PM, 1 flicker PM, 0 white FM, −1 flicker FM,
//! −2 random-walk FM, −3 flicker walk FM, −4 random-run FM).
//!
//! * adev, oadev, mdev, tdev, hdev, ohdev: the general algorithm of
//!   C. A. Greenhall and W. J. Riley, "Uncertainty of stability variances
//!   based on finite differences", Proc. 35th PTTI Meeting, 2003 — the one
//!   Stable32 uses. A variance is described by the difference order d
//!   (2 Allan, 3 Hadamard), the filter factor F (m unmodified, 1 modified)
//!   and the stride S (1 non-overlapping, m overlapping). With N phase points,
//!   L = m/F + m·d, M = 1 + ⌊S(N − L)/m⌋ terms and J = min(M, (d+1)S),
//!   `edf = M·sz(0)² / BasicSum`, where
//!   `BasicSum = sz(0)² + 2 Σ_{j=1}^{J−1} (1 − j/M) sz(j/S)² + (1 − J/M) sz(J/S)²`
//!   and sz is the covariance kernel built from
//!   sw(t) ∈ {−|t|, t² ln|t|, |t|³, −t⁴ ln|t|, −|t|⁵, t⁶ ln|t|, |t|⁷} (α = 2 … −4),
//!   sx(t) = F²[2sw(t) − sw(t − 1/F) − sw(t + 1/F)] (sx = sw(·, α+2) for F = ∞),
//!   sz(t) = Σ_{k=−d}^{d} (−1)^k C(2d, d−k) sx(t − k).
//!   As in the paper's main procedure, unmodified variances with α ≤ 0 use
//!   F = ∞ in the kernel when m(d+1) > J_max = 100.
//!
//!   The paper also gives, for J > J_max, closed-form approximations from
//!   three coefficient tables. Here the basic sum is instead evaluated
//!   exactly for every J (the kernel is tabulated once on the lag grid, so
//!   the cost is O((2d+2)·S) per call). This is the quantity those
//!   approximations stand for: results equal Stable32/allantools where
//!   J ≤ 100 and differ by ≲ 0.2 % (≲ 2.5 % for unmodified flicker PM,
//!   whose table is a fit in ln m) where J > 100.
//!
//!   Where the kernel is a polynomial between integer lags — even α with
//!   F = ∞ (oadev, ohdev at long τ: white and random-walk FM, random-run
//!   FM) or F = 1 (mdev, tdev) — a grid of 4096 lags or more is summed in
//!   closed form instead (`closed_sum`: Euler–Maclaurin on each piece,
//!   exact for a polynomial): O(1) work, within 1e-15 of the exact rational
//!   sum (tested against scripts/fixtures/gen_edf_exact.py). Other lag
//!   grids longer than 2²¹ points (odd α at the longest τs of long records)
//!   are not tabulated: their sum is taken from sz at sampled lags (for
//!   α ≥ 1 lag by lag near the multiples of S; `untabulated_sum`), which
//!   changes the EDF by less than 1e-5 (relative).
//! * totdev: NIST SP 1065 (2008), total-variance EDF table, `edf = b·(T/τ) − c`
//!   with (b, c) = (1.50, 0) white FM, (1.17, 0.22) flicker FM,
//!   (0.93, 0.36) random-walk FM and T/τ = (N − 1)/m for N phase points.
//!   SP 1065 gives no totvar coefficients for PM noise; for α = 1, 2 the
//!   overlapping-Allan EDF (which totvar equals in the PM limit) is used
//!   where it is defined (N ≥ 2m + 1), else the white FM formula.

use super::DevKind;
use thiserror::Error;

/// The paper's J_max: above it unmodified α ≤ 0 kernels switch to F = ∞.
pub const J_MAX: usize = 100;

/// Errors of the EDF computations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum EdfError {
    /// The noise type is outside what the estimator supports
    /// (α ∈ [−4, 2] and α + 2d > 1 for Greenhall; α ∈ [−2, 2] for totdev).
    #[error("noise type alpha = {alpha} is not supported for {kind}")]
    UnsupportedAlpha {
        /// The deviation kind.
        kind: DevKind,
        /// The offending α.
        alpha: i32,
    },
    /// The averaging factor must be ≥ 1.
    #[error("averaging factor m must be >= 1")]
    ZeroAveragingFactor,
    /// Not enough phase points for one term at this averaging factor.
    #[error("{n_phase} phase points are too few for averaging factor {m} (need {needed})")]
    TooFewPoints {
        /// The averaging factor.
        m: usize,
        /// The number of phase points given.
        n_phase: usize,
        /// The minimum number of phase points.
        needed: usize,
    },
    /// The difference order must be 1, 2 or 3.
    #[error("difference order d must be 1, 2 or 3, got {0}")]
    InvalidOrder(u32),
}

/// The filter factor F of Greenhall & Riley: how phase is averaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Filter {
    /// F = m: unmodified variances (adev, oadev, hdev, ohdev).
    Unmodified,
    /// F = 1: modified variances (mdev, tdev).
    Modified,
}

/// The stride S of Greenhall & Riley: how far apart successive terms are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stride {
    /// S = 1: terms a whole τ apart (adev, hdev).
    NonOverlapping,
    /// S = m: terms τ0 apart (oadev, ohdev, mdev, tdev).
    Overlapping,
}

/// Greenhall–Riley parameters (d, F, S) of a deviation kind; `None` for
/// totdev, which is not a finite-difference variance.
pub fn greenhall_params(kind: DevKind) -> Option<(u32, Filter, Stride)> {
    match kind {
        DevKind::Adev => Some((2, Filter::Unmodified, Stride::NonOverlapping)),
        DevKind::Oadev => Some((2, Filter::Unmodified, Stride::Overlapping)),
        DevKind::Mdev | DevKind::Tdev => Some((2, Filter::Modified, Stride::Overlapping)),
        DevKind::Hdev => Some((3, Filter::Unmodified, Stride::NonOverlapping)),
        DevKind::Ohdev => Some((3, Filter::Unmodified, Stride::Overlapping)),
        DevKind::Totdev => None,
    }
}

/// Equivalent degrees of freedom of the `kind` variance at averaging factor
/// `m` for `n_phase` phase points under power-law noise `alpha`.
///
/// Greenhall & Riley (PTTI 2003) for the finite-difference kinds, NIST
/// NIST SP 1065 for totdev (see the module docs).
///
/// # Examples
/// ```
/// use fogkit::allan::{edf::edf, DevKind};
/// // Non-overlapping ADEV, white FM, 6 terms: M²/(M + (M−1)/2) = 36/8.5.
/// let e = edf(DevKind::Adev, 0, 128, 1001).unwrap();
/// assert!((e - 36.0 / 8.5).abs() < 1e-9);
/// // Total deviation, white FM: 1.5·(N−1)/m.
/// assert!((edf(DevKind::Totdev, 0, 10, 1001).unwrap() - 150.0).abs() < 1e-12);
/// ```
pub fn edf(kind: DevKind, alpha: i32, m: usize, n_phase: usize) -> Result<f64, EdfError> {
    match greenhall_params(kind) {
        Some((d, filter, stride)) => {
            greenhall_edf(alpha, d, m, filter, stride, n_phase).map_err(|e| match e {
                EdfError::UnsupportedAlpha { alpha, .. } => {
                    EdfError::UnsupportedAlpha { kind, alpha }
                }
                other => other,
            })
        }
        None => totdev_edf(alpha, m, n_phase),
    }
}

/// Total-deviation EDF, NIST SP 1065 (2008): `b·(T/τ) − c`,
/// T/τ = (n_phase − 1)/m; PM noise as described in the module docs.
///
/// # Examples
/// ```
/// use fogkit::allan::edf::totdev_edf;
/// // Random-walk FM: 0.93·T/τ − 0.36.
/// let e = totdev_edf(-2, 100, 10_001).unwrap();
/// assert!((e - (0.93 * 100.0 - 0.36)).abs() < 1e-12);
/// ```
pub fn totdev_edf(alpha: i32, m: usize, n_phase: usize) -> Result<f64, EdfError> {
    if m == 0 {
        return Err(EdfError::ZeroAveragingFactor);
    }
    if n_phase < m + 1 {
        return Err(EdfError::TooFewPoints {
            m,
            n_phase,
            needed: m + 1,
        });
    }
    let t_over_tau = (n_phase - 1) as f64 / m as f64;
    let (b, c) = match alpha {
        0 => (1.50, 0.0),
        -1 => (1.17, 0.22),
        -2 => (0.93, 0.36),
        1 | 2 => {
            if n_phase > 2 * m {
                return greenhall_edf(
                    alpha,
                    2,
                    m,
                    Filter::Unmodified,
                    Stride::Overlapping,
                    n_phase,
                );
            }
            (1.50, 0.0)
        }
        _ => {
            return Err(EdfError::UnsupportedAlpha {
                kind: DevKind::Totdev,
                alpha,
            });
        }
    };
    // b·T/τ − c > 0 for every T/τ ≥ 1.
    Ok(b * t_over_tau - c)
}

/// sw(t, α) of Greenhall & Riley (even in t; 0·ln 0 = 0).
#[inline]
fn sw(t: f64, alpha: i32) -> f64 {
    let t = t.abs();
    let ln = || if t > 0.0 { t.ln() } else { 0.0 };
    match alpha {
        2 => -t,
        1 => t * t * ln(),
        0 => t * t * t,
        -1 => -(t * t) * (t * t) * ln(),
        -2 => -(t * t) * (t * t) * t,
        -3 => (t * t * t) * (t * t * t) * ln(),
        _ => (t * t * t) * (t * t * t) * t, // −4
    }
}

/// c_k = 1/(k+1) + 1/k − 4/(2k+1), k = 1..10: the flicker-PM sx series.
const FPM_SERIES: [f64; 10] = [
    0.16666666666666666,
    0.03333333333333333,
    0.011904761904761904,
    0.005555555555555556,
    0.0030303030303030303,
    0.0018315018315018315,
    0.0011904761904761906,
    0.0008169934640522876,
    0.0005847953216374269,
    0.0004329004329004329,
];

/// sx(t, F, α); `f = None` means F = ∞ (sx = sw(t, α+2)).
#[inline]
fn sx(t: f64, f: Option<f64>, alpha: i32) -> f64 {
    let Some(f) = f else {
        return sw(t, alpha + 2);
    };
    let h = 1.0 / f;
    let t = t.abs();
    if alpha == 1 && t > h {
        // 2sw(t) − sw(t−h) − sw(t+h) for sw = t² ln t without cancellation:
        // −2h² ln t − (t² + h²) ln(1 − u²) − 4th·atanh(u), u = h/t.
        let u = h / t;
        if u <= 0.125 {
            // Same, expanded in w = u²: F²·D = −2 ln t − 3 + Σ c_k w^k,
            // c_k = 1/(k+1) + 1/k − 4/(2k+1) (1/6, 1/30, 1/84, …).
            let w = u * u;
            let series = w * FPM_SERIES.iter().rev().fold(0.0, |acc, c| acc * w + c);
            return -2.0 * t.ln() - 3.0 + series;
        }
        let d = -2.0 * h * h * t.ln()
            - (t * t + h * h) * libm::log1p(-u * u)
            - 4.0 * t * h * libm::atanh(u);
        return f * f * d;
    }
    f * f * (2.0 * sw(t, alpha) - sw(t - h, alpha) - sw(t + h, alpha))
}

/// Lag grids longer than this are not tabulated (see [`greenhall_edf`]).
const TABLE_MAX: usize = 1 << 21;
/// Lags sampled in the sum when the grid is not tabulated.
const SAMPLED_LAGS: usize = 1 << 16;

fn binomial(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// sx(i/S, F, α) for i = 0 .. n_grid: where [`grid_step`] gives a step,
/// from one tabulated sw per grid point instead of three evaluations.
fn tabulate_sx(n_grid: usize, s: usize, m: usize, f: Option<f64>, alpha: i32) -> Vec<f64> {
    let sf = s as f64;
    match (grid_step(s, m, f, alpha), f) {
        (Some(step), Some(fv)) => {
            let sw_grid = sw_grid(n_grid + step, sf, alpha);
            let f2 = fv * fv;
            (0..n_grid)
                .map(|i| f2 * (2.0 * sw_grid[i] - sw_grid[i.abs_diff(step)] - sw_grid[i + step]))
                .collect()
        }
        // (F = ∞: sx = sw(·, α + 2), as `sx` returns it)
        (_, None) => sw_grid(n_grid, sf, alpha + 2),
        _ => (0..n_grid).map(|i| sx(i as f64 / sf, f, alpha)).collect(),
    }
}

/// Where the ±1/F offsets of sx fall on the lag grid i/S (S = m with F = m
/// or F = 1), the step in grid points (1 or m) by which sx is formed from sw
/// at grid points; `None` elsewhere, and for flicker PM with F = m, which
/// keeps the cancellation-free direct form.
fn grid_step(s: usize, m: usize, f: Option<f64>, alpha: i32) -> Option<usize> {
    match f {
        Some(fv) if s == m && !(alpha == 1 && fv > 1.0) => Some(if fv == 1.0 { m } else { 1 }),
        _ => None,
    }
}

/// sw(i/S, α) for i = 0 .. n: the same values as `sw` gives, each α's loop
/// compiled for its constant α (vectorised where sw is a polynomial; the
/// long-lag EDFs of `fogkit allan` spend most of their time here).
fn sw_grid(n: usize, sf: f64, alpha: i32) -> Vec<f64> {
    fn tab(n: usize, sf: f64, g: impl Fn(f64) -> f64) -> Vec<f64> {
        (0..n).map(|i| g(i as f64 / sf)).collect()
    }
    match alpha {
        2 => tab(n, sf, |t| sw(t, 2)),
        1 => tab(n, sf, |t| sw(t, 1)),
        0 => tab(n, sf, |t| sw(t, 0)),
        -1 => tab(n, sf, |t| sw(t, -1)),
        -2 => tab(n, sf, |t| sw(t, -2)),
        -3 => tab(n, sf, |t| sw(t, -3)),
        _ => tab(n, sf, |t| sw(t, alpha)),
    }
}

/// sz(jj) = Σ_k coef_k sx(|jj − k·S|), k = −d ..= d, added in this order
/// from −0.0 (as `Iterator::sum` adds); `d` constant where it is inlined,
/// so the loop unrolls.
#[inline(always)]
fn sz_of(coef: &[f64], d: usize, s: usize, jj: usize, sx_at: impl Fn(usize) -> f64) -> f64 {
    let mut z = -0.0;
    for (idx, c) in coef.iter().enumerate().take(2 * d + 1) {
        z += c * sx_at((jj as i64 - (idx as i64 - d as i64) * s as i64).unsigned_abs() as usize);
    }
    z
}

/// The basic sum on the tabulated sx (module docs):
/// (sz(0), sz(0)² + 2 Σ_{jj=1}^{J−1} (1 − jj/M) sz(jj)² + (1 − J/M) sz(J)²),
/// added in this order. `D` = d.
fn basic_sum<const D: usize>(
    sx_grid: &[f64],
    coef: &[f64],
    s: usize,
    j: usize,
    mf: f64,
) -> (f64, f64) {
    let sz = |jj: usize| sz_of(coef, D, s, jj, |i| sx_grid[i]);
    let sz0 = sz(0);
    let mut sum = sz0 * sz0;
    for jj in 1..j {
        let z = sz(jj);
        sum += 2.0 * (1.0 - jj as f64 / mf) * z * z;
    }
    let zj = sz(j);
    sum += (1.0 - j as f64 / mf) * zj * zj;
    (sz0, sum)
}

/// sx(i/S, F, α = `A`) as [`tabulate_sx`] forms it (from sw at grid points
/// where [`grid_step`] gives a step), for the untabulated sums.
#[inline(always)]
fn sx_point<const A: i32>(i: usize, sf: f64, step: Option<usize>, f: Option<f64>) -> f64 {
    match (step, f) {
        (Some(step), Some(fv)) => {
            fv * fv
                * (2.0 * sw(i as f64 / sf, A)
                    - sw(i.abs_diff(step) as f64 / sf, A)
                    - sw((i + step) as f64 / sf, A))
        }
        _ => sx(i as f64 / sf, f, A),
    }
}

/// Σ_{jj=a}^{b} g(jj) of a smooth g, a ≤ b, from g every `r` lags:
/// Euler–Maclaurin, the integral from a to b (trapezoid rule with step
/// ≈ r on the sampled points) plus half the end values.
#[inline(always)]
fn sampled_lags(g: impl Fn(usize) -> f64, a: usize, b: usize, r: usize) -> f64 {
    let steps = ((b - a) / r).max(1);
    let h = (b - a) as f64 / steps as f64;
    let (ga, gb) = (g(a), g(b));
    let mut integral = 0.5 * (ga + gb);
    for k in 1..steps {
        integral += g(a + ((k as f64 * h).round() as usize));
    }
    integral *= h;
    integral + 0.5 * (ga + gb)
}

/// Lags on each side of a multiple of S that [`untabulated_sum`] adds one
/// by one for white and flicker PM.
const WINDOW_LAGS: usize = 1 << 12;

/// The basic sum (as [`basic_sum`]) of a long lag grid, α = `A`, without a
/// table (it would be several times the record's size), sx evaluated where
/// needed. The sum over jj = 1 .. J−1 is taken every `r` lags (r ≪ S; see
/// [`sampled_lags`]) where sz is smooth in jj: everywhere for α ≤ 0; for
/// α ≥ 1 (white and flicker PM) between the multiples of S, and lag by lag
/// within [`WINDOW_LAGS`] of each of them, where one term of sz has its
/// argument near 0 (sx has a log singularity for flicker PM and vanishes
/// beyond one lag for white PM). About 2·10⁵ sx instead of a table of
/// J + d·S (10⁷ for the longest octave τ of a 10⁷-sample record, one `ln`
/// each for flicker PM). Relative change of the EDF: < 1e-5 (tested).
fn untabulated_sum<const A: i32>(
    f: Option<f64>,
    s: usize,
    m: usize,
    coef: &[f64],
    d: usize,
    j: usize,
    mf: f64,
) -> (f64, f64) {
    let sf = s as f64;
    let step = grid_step(s, m, f, A);
    let sz = |jj: usize| sz_of(coef, d, s, jj, |i| sx_point::<A>(i, sf, step, f));
    // Σ_{jj=1}^{J−1} g(jj), g(jj) = 2(1 − jj/M)·sz(jj)²
    let g = |jj: usize| {
        let z = sz(jj);
        2.0 * (1.0 - jj as f64 / mf) * z * z
    };
    let sz0 = sz(0);
    let mut sum = sz0 * sz0;
    if j >= 2 {
        let (last, r) = (j - 1, (j / SAMPLED_LAGS).max(1));
        // `at`: the first lag not yet added
        let mut at = 1;
        if A >= 1 {
            let mut centre = 0usize;
            while at <= last {
                let lo = centre.saturating_sub(WINDOW_LAGS).max(at);
                if lo > last {
                    break;
                }
                if lo > at {
                    sum += sampled_lags(g, at, lo - 1, r);
                }
                let hi = (centre + WINDOW_LAGS).min(last);
                for jj in lo..=hi {
                    sum += g(jj);
                }
                at = at.max(hi + 1);
                centre += s;
            }
        }
        if at <= last {
            sum += sampled_lags(g, at, last, r);
        }
    }
    let zj = sz(j);
    sum += (1.0 - j as f64 / mf) * zj * zj;
    (sz0, sum)
}

/// Lag grids at least this long are summed in closed form where the kernel
/// is a polynomial between integer lags ([`closed_sum`]). Shorter grids
/// keep the direct sum (every EDF with J ≤ J_MAX, those that equal
/// Stable32's, among them), which is cheap there.
const CLOSED_MIN: usize = 1 << 12;

/// The basic sum (as [`basic_sum`]) of a [`PolyKernel`] in closed form,
/// for `big_m` terms and J = `j`: on each piece n (lags jj = n·m + i),
/// Σ 2(1 − jj/M)·sz(jj/m)² = 2[(M − n·m)·Σ Q(i/m) − m·Σ (i/m)·Q(i/m)]/M
/// with Q = P_n², both by [`poly_lattice_sum`]. The quantity of the direct
/// sum (tested against it) in O(1) instead of O(J) work.
fn closed_sum(k: &PolyKernel, m: usize, j: usize, big_m: usize) -> (f64, f64) {
    let sz0 = k.at(0, 0.0);
    let mut sum = sz0 * sz0;
    let (mm, mf) = (m as f64, big_m as f64);
    let p = k.p as usize;
    if j >= 2 {
        for (n, c) in k.pieces.iter().enumerate() {
            let (lo, hi) = ((n * m).max(1), (n * m + m - 1).min(j - 1));
            if lo > hi {
                break;
            }
            // Q = P², R = u·Q
            let mut q = [0.0; 12];
            for (a, ca) in c.iter().enumerate().take(p + 1) {
                for (b, cb) in c.iter().enumerate().take(p + 1) {
                    q[a + b] += ca * cb;
                }
            }
            let mut r = [0.0; 12];
            r[1..=2 * p + 1].copy_from_slice(&q[..=2 * p]);
            let (ia, ib) = (lo - n * m, hi - n * m);
            let sq = poly_lattice_sum(&q[..=2 * p], ia, ib, mm);
            let sr = poly_lattice_sum(&r[..=2 * p + 1], ia, ib, mm);
            sum += 2.0 * ((big_m - n * m) as f64 * sq - mm * sr) / mf;
        }
    }
    let zj = k.at(j / m, (j % m) as f64 / mm);
    sum += (1.0 - j as f64 / mf) * zj * zj;
    (sz0, sum)
}

/// B_2k/(2k)!, k = 1..=6: the Euler–Maclaurin coefficients (Bernoulli
/// numbers 1/6, −1/30, 1/42, −1/30, 5/66, −691/2730).
const EM_COEF: [f64; 6] = [
    1.0 / 12.0,
    -1.0 / 720.0,
    1.0 / 30_240.0,
    -1.0 / 1_209_600.0,
    1.0 / 47_900_160.0,
    -691.0 / 1_307_674_368_000.0,
];

/// A kernel sz(t) = Σ_q b_q |t − q|^p over integer q, p odd: what sz is
/// for an even α (sw = κ|t|^p) when sx does not depend on m, that is with
/// F = ∞ (sx = sw(·, α + 2)) or F = 1 (sx = 2sw(t) − sw(t − 1) − sw(t + 1)),
/// on the overlapping grid t = jj/m. Between consecutive integers it is a
/// polynomial of degree p; the b_q are integers, so are its coefficients.
struct PolyKernel {
    /// p (odd, ≤ 5).
    p: u32,
    /// The pieces on [n, n + 1), n = 0, 1, …: coefficients of u⁰ … u^p,
    /// t = n + u; sz is 0 from the last piece on.
    pieces: Vec<[f64; 8]>,
}

impl PolyKernel {
    /// The kernel of `alpha` with the difference coefficients `coef`
    /// (k = −d ..= d) under filter `filter` / F = `f`, when it is such a
    /// polynomial; `None` otherwise (odd α, whose sw has a logarithm, and
    /// finite F ≠ 1, where sx depends on m).
    fn of(alpha: i32, coef: &[f64], filter: Filter, f: Option<f64>) -> Option<PolyKernel> {
        // sw(t, a) = κ|t|^p for even a
        let power = |a: i32| -> Option<(f64, u32)> {
            match a {
                2 => Some((-1.0, 1)),
                0 => Some((1.0, 3)),
                -2 => Some((-1.0, 5)),
                -4 => Some((1.0, 7)),
                _ => None,
            }
        };
        // sx(t) = Σ_i a_i |t − i|^p, i = −e ..= e
        let (p, sx_coef): (u32, Vec<f64>) = match (filter, f) {
            (Filter::Modified, _) => {
                let (k, p) = power(alpha)?;
                (p, vec![-k, 2.0 * k, -k])
            }
            (Filter::Unmodified, None) => {
                let (k, p) = power(alpha + 2)?;
                (p, vec![k])
            }
            _ => return None,
        };
        if p > 5 {
            // (α = −4 with F = 1: no deviation has it)
            return None;
        }
        // b = coef ∗ a, offsets −q_max ..= q_max
        let mut b = vec![0.0; coef.len() + sx_coef.len() - 1];
        for (i, c) in coef.iter().enumerate() {
            for (k, a) in sx_coef.iter().enumerate() {
                b[i + k] += c * a;
            }
        }
        let q_max = (b.len() / 2) as i64;
        let pieces = (0..q_max)
            .map(|n| {
                // on [n, n + 1): |t − q|^p = ±(u + n − q)^p, + for q ≤ n
                let mut c = [0.0; 8];
                for (i, &bq) in b.iter().enumerate() {
                    let q = i as i64 - q_max;
                    let sign = if q <= n { bq } else { -bq };
                    let shift = (n - q) as f64;
                    for (r, cr) in c.iter_mut().enumerate().take(p as usize + 1) {
                        *cr += sign * binomial(p, r as u32) * shift.powi((p as usize - r) as i32);
                    }
                }
                c
            })
            .collect();
        Some(PolyKernel { p, pieces })
    }

    /// sz(n + u), 0 ≤ u ≤ 1 (0 from the last piece on).
    fn at(&self, n: usize, u: f64) -> f64 {
        self.pieces
            .get(n)
            .map_or(0.0, |c| horner(&c[..=self.p as usize], u))
    }
}

/// Σ_r c_r u^r.
fn horner(c: &[f64], u: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &cr| acc * u + cr)
}

/// Σ_{i=a}^{b} g(i/m) for the polynomial g = Σ_r c_r u^r (degree ≤ 11),
/// a ≤ b: Euler–Maclaurin, m·∫ g + (g(a/m) + g(b/m))/2 + Σ_k B_2k/(2k)!
/// m^{1−2k} (g^{(2k−1)}(b/m) − g^{(2k−1)}(a/m)), which is exact for a
/// polynomial once the derivatives run out.
fn poly_lattice_sum(c: &[f64], a: usize, b: usize, m: f64) -> f64 {
    let (ua, ub) = (a as f64 / m, b as f64 / m);
    // the antiderivative
    let mut int = [0.0; 13];
    for (r, &cr) in c.iter().enumerate() {
        int[r + 1] = cr / (r + 1) as f64;
    }
    let int = &int[..c.len() + 1];
    let mut sum = m * (horner(int, ub) - horner(int, ua)) + 0.5 * (horner(c, ua) + horner(c, ub));
    // the odd derivatives g', g''', … at both ends, scaled by m^{−(2k−1)}
    let differentiate = |c: &[f64]| -> Vec<f64> {
        c.iter()
            .enumerate()
            .skip(1)
            .map(|(r, &cr)| r as f64 * cr)
            .collect()
    };
    let mut der = differentiate(c);
    let mut scale = 1.0 / m;
    for em in EM_COEF {
        if der.is_empty() {
            break;
        }
        sum += em * scale * (horner(&der, ub) - horner(&der, ua));
        der = differentiate(&differentiate(&der));
        scale /= m * m;
    }
    debug_assert!(der.is_empty(), "a degree above 11");
    sum
}

/// sz(0, F, α, d): proportional to the expected variance of the estimator
/// (the R(n) = MVAR/AVAR ratio of noise identification is
/// sz(0, 1, α, 2)/sz(0, m, α, 2)). `f = None` means F = ∞.
pub(crate) fn kernel_sz0(alpha: i32, d: u32, f: Option<f64>) -> f64 {
    (-(d as i64)..=d as i64)
        .map(|k| {
            let c = binomial(2 * d, (d as i64 - k) as u32);
            let c = if k % 2 == 0 { c } else { -c };
            c * sx(k as f64, f, alpha)
        })
        .sum()
}

/// Greenhall–Riley EDF for a d-th difference variance with filter `filter`
/// (F) and stride `stride` (S) at averaging factor `m`, `n_phase` phase
/// points, noise `alpha` (module docs; PTTI 2003 §3).
///
/// # Examples
/// ```
/// use fogkit::allan::edf::{greenhall_edf, Filter, Stride};
/// // White PM, non-overlapping Allan: second differences of white phase
/// // are MA(2) with lag correlations −2/3, 1/6 in units of τ.
/// let e = greenhall_edf(2, 2, 10, Filter::Unmodified, Stride::NonOverlapping, 1001).unwrap();
/// let m_terms = 99.0;
/// let sum = m_terms + 2.0 * (m_terms - 1.0) * 4.0 / 9.0 + 2.0 * (m_terms - 2.0) / 36.0;
/// assert!((e - m_terms * m_terms / sum).abs() < 1e-9);
/// ```
pub fn greenhall_edf(
    alpha: i32,
    d: u32,
    m: usize,
    filter: Filter,
    stride: Stride,
    n_phase: usize,
) -> Result<f64, EdfError> {
    greenhall_edf_with(alpha, d, m, filter, stride, n_phase, TABLE_MAX, CLOSED_MIN)
}

/// The d-th difference's coefficients (−1)^k C(2d, d−k), k = −d ..= d.
fn difference_coef(d: u32) -> Vec<f64> {
    (-(d as i64)..=d as i64)
        .map(|k| {
            let c = binomial(2 * d, (d as i64 - k) as u32);
            if k % 2 == 0 {
                c
            } else {
                -c
            }
        })
        .collect()
}

/// [`greenhall_edf`] with the largest tabulated lag grid and the shortest
/// grid summed in closed form ([`closed_sum`]) as parameters.
#[allow(clippy::too_many_arguments)]
fn greenhall_edf_with(
    alpha: i32,
    d: u32,
    m: usize,
    filter: Filter,
    stride: Stride,
    n_phase: usize,
    table_max: usize,
    closed_min: usize,
) -> Result<f64, EdfError> {
    if !(1..=3).contains(&d) {
        return Err(EdfError::InvalidOrder(d));
    }
    if !(-4..=2).contains(&alpha) || alpha + 2 * d as i32 <= 1 {
        // The kind is filled in by `edf`; Adev is a placeholder here.
        return Err(EdfError::UnsupportedAlpha {
            kind: DevKind::Adev,
            alpha,
        });
    }
    if m == 0 {
        return Err(EdfError::ZeroAveragingFactor);
    }
    let du = d as usize;
    // L = m/F + m·d (number of phase points one term spans).
    let l = match filter {
        Filter::Unmodified => 1 + m * du,
        Filter::Modified => m * (du + 1),
    };
    if n_phase < l {
        return Err(EdfError::TooFewPoints {
            m,
            n_phase,
            needed: l,
        });
    }
    let s = match stride {
        Stride::NonOverlapping => 1,
        Stride::Overlapping => m,
    };
    let big_m = 1 + s * (n_phase - l) / m;
    let j = big_m.min((du + 1) * s);
    let f: Option<f64> = match filter {
        Filter::Modified => Some(1.0),
        Filter::Unmodified => {
            if alpha <= 0 && m * (du + 1) > J_MAX {
                None
            } else {
                Some(m as f64)
            }
        }
    };
    let coef = difference_coef(d);
    // sx on the lag grid i/S, i = 0 ..= J + d·S (sx is even).
    let n_grid = j + du * s + 1;
    let mf = big_m as f64;
    if n_grid >= closed_min && s == m {
        if let Some(kernel) = PolyKernel::of(alpha, &coef, filter, f) {
            let (sz0, sum) = closed_sum(&kernel, m, j, big_m);
            return Ok(mf * sz0 * sz0 / sum);
        }
    }
    if n_grid > table_max {
        // long lags: no table; see `untabulated_sum` (each α compiled for
        // its constant)
        let sum_of = match alpha {
            2 => untabulated_sum::<2>,
            1 => untabulated_sum::<1>,
            0 => untabulated_sum::<0>,
            -1 => untabulated_sum::<-1>,
            -2 => untabulated_sum::<-2>,
            -3 => untabulated_sum::<-3>,
            _ => untabulated_sum::<-4>,
        };
        let (sz0, sum) = sum_of(f, s, m, &coef, du, j, mf);
        return Ok(mf * sz0 * sz0 / sum);
    }
    let sx_grid = tabulate_sx(n_grid, s, m, f, alpha);
    let (sz0, sum) = match d {
        1 => basic_sum::<1>(&sx_grid, &coef, s, j, mf),
        2 => basic_sum::<2>(&sx_grid, &coef, s, j, mf),
        _ => basic_sum::<3>(&sx_grid, &coef, s, j, mf),
    };
    Ok(mf * sz0 * sz0 / sum)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// EDF of the mean square of M terms of a stationary sequence with lag
    /// correlations `rho` (lag 1, 2, …): M² / Σ_{i,j} ρ²_{i−j}.
    fn edf_ma(big_m: usize, rho: &[f64]) -> f64 {
        let mf = big_m as f64;
        let mut s = mf;
        for (k, r) in rho.iter().enumerate() {
            let lag = k + 1;
            if lag < big_m {
                s += 2.0 * (mf - lag as f64) * r * r;
            }
        }
        mf * mf / s
    }

    #[test]
    fn nonoverlapping_white_fm_is_ma1() {
        // F = ∞ (m ≥ 34): discrete white FM, 2nd differences have ρ1 = −1/2.
        for &(m, n) in &[(40usize, 10_001usize), (64, 1001), (128, 1001)] {
            let e = edf(DevKind::Adev, 0, m, n).unwrap();
            let big_m = (n - 1) / m - 1;
            assert!((e - edf_ma(big_m, &[-0.5])).abs() < 1e-9 * e, "m={m}");
        }
    }

    #[test]
    fn nonoverlapping_white_pm_is_ma2() {
        // White PM, Allan: coefficients (1, −2, 1) → ρ1 = −4/6, ρ2 = 1/6.
        let e = edf(DevKind::Adev, 2, 7, 701).unwrap();
        let big_m = 700 / 7 - 1;
        let want = edf_ma(big_m, &[-2.0 / 3.0, 1.0 / 6.0]);
        assert!((e - want).abs() < 1e-9 * want);
        // Hadamard (1, −3, 3, −1): ρ = −15/20, 6/20, −1/20.
        let e = edf(DevKind::Hdev, 2, 5, 1001).unwrap();
        let big_m = 1000 / 5 - 2;
        let want = edf_ma(big_m, &[-0.75, 0.3, -0.05]);
        assert!((e - want).abs() < 1e-9 * want);
    }

    #[test]
    fn overlapping_white_pm_matches_direct_sum() {
        // Overlapping Allan, white PM: terms at stride τ0 are correlated only
        // at lags 0, m, 2m (ρ = −2/3, 1/6), whatever J.
        for &m in &[3usize, 40, 200] {
            let n = 5000;
            let big_m = n - 2 * m;
            let mut rho = vec![0.0; 2 * m];
            rho[m - 1] = -2.0 / 3.0;
            rho[2 * m - 1] = 1.0 / 6.0;
            let e = edf(DevKind::Oadev, 2, m, n).unwrap();
            let want = edf_ma(big_m, &rho);
            assert!((e - want).abs() < 1e-9 * want, "m={m}: {e} vs {want}");
        }
    }

    #[test]
    fn sx_flicker_pm_has_no_cancellation() {
        // Against the direct second difference at moderate F, and against
        // −sw'' = −(2 ln t + 3) for huge F.
        for &t in &[0.3, 1.0, 2.7] {
            let f = 8.0;
            let h = 1.0 / f;
            let direct = f * f * (2.0 * sw(t, 1) - sw(t - h, 1) - sw(t + h, 1));
            assert!((sx(t, Some(f), 1) - direct).abs() < 1e-12 * direct.abs().max(1.0));
            let big = sx(t, Some(1e7), 1);
            assert!((big + 2.0 * f64::ln(t) + 3.0).abs() < 1e-9);
        }
        // Series and closed form agree across their switch at h/t = 1/8.
        let t = 1.0;
        for &f in &[7.99, 8.0, 8.01, 20.0] {
            let h = 1.0 / f;
            let u = h / t;
            let closed = f
                * f
                * (-2.0 * h * h * f64::ln(t)
                    - (t * t + h * h) * libm::log1p(-u * u)
                    - 4.0 * t * h * libm::atanh(u));
            assert!((sx(t, Some(f), 1) - closed).abs() < 1e-13, "F={f}");
        }
    }

    /// The EDFs of the untabulated sums against the tabulated ones (the
    /// untabulated path forced on grids of 1e5..1e6 lags), for each α and
    /// (m, n); how many were compared.
    fn untabulated_against_tabulated(alphas: &[i32], sizes: &[(usize, usize)]) -> usize {
        let mut compared = 0;
        for &alpha in alphas {
            for &(m, n) in sizes {
                for (filter, d) in [
                    (Filter::Unmodified, 2),
                    (Filter::Modified, 2),
                    (Filter::Unmodified, 3),
                ] {
                    let (all, none) = (usize::MAX, usize::MAX);
                    let Ok(a) =
                        greenhall_edf_with(alpha, d, m, filter, Stride::Overlapping, n, all, none)
                    else {
                        continue;
                    };
                    let b =
                        greenhall_edf_with(alpha, d, m, filter, Stride::Overlapping, n, 1000, none)
                            .unwrap();
                    assert!(
                        (a - b).abs() <= 1e-5 * a,
                        "alpha {alpha} m {m} d {d} {filter:?}: {a} vs {b}"
                    );
                    compared += 1;
                }
            }
        }
        compared
    }

    #[test]
    fn closed_form_sum_equals_the_direct_sum() {
        // every kernel that has a closed form, on long records (J = (d+1)m)
        // and short ones (J = M, ending inside each piece of the kernel)
        let mut compared = 0;
        for (filter, d) in [
            (Filter::Unmodified, 2),
            (Filter::Modified, 2),
            (Filter::Unmodified, 3),
        ] {
            let l = |m: usize| match filter {
                Filter::Unmodified => 1 + m * d,
                Filter::Modified => m * (d + 1),
            };
            for alpha in [2, 0, -2, -4] {
                for m in [34, 35, 100, 999, 4096] {
                    let fv = match filter {
                        Filter::Modified => Some(1.0),
                        Filter::Unmodified => None,
                    };
                    let coef = difference_coef(d as u32);
                    if PolyKernel::of(alpha, &coef, filter, fv).is_none() {
                        continue;
                    }
                    for n in [
                        l(m),
                        l(m) + 1,
                        l(m) + m / 2,
                        l(m) + m,
                        l(m) + 2 * m + 7,
                        l(m) + 5 * m,
                        50 * m,
                    ] {
                        let edf_with = |closed_min| {
                            greenhall_edf_with(
                                alpha,
                                d as u32,
                                m,
                                filter,
                                Stride::Overlapping,
                                n,
                                usize::MAX,
                                closed_min,
                            )
                        };
                        let (Ok(closed), Ok(direct)) = (edf_with(0), edf_with(usize::MAX)) else {
                            continue;
                        };
                        assert!(
                            (closed / direct - 1.0).abs() < 1e-13,
                            "alpha {alpha} m {m} n {n} d {d} {filter:?}: {closed} vs {direct}"
                        );
                        compared += 1;
                    }
                }
            }
        }
        // oadev α = 0, −2; mdev 2, 0, −2; ohdev 0, −2, −4 (m ≥ 34 for F = ∞)
        assert!(compared >= 8 * 5 * 6, "{compared}");
    }

    #[test]
    fn sampled_lag_sum_equals_the_tabulated_sum() {
        untabulated_against_tabulated(&[0, -1, -2], &[(20_000, 100_000), (60_000, 400_000)]);
    }

    #[test]
    fn windowed_lag_sum_equals_the_tabulated_sum() {
        // white and flicker PM; at m ≥ 60 000 sampled every 2 and 4 lags
        // between the windows
        let sampled =
            untabulated_against_tabulated(&[1, 2], &[(60_000, 400_000), (100_000, 2_000_000)]);
        assert!(sampled >= 8);
        untabulated_against_tabulated(&[1, 2], &[(20_000, 100_000)]);
    }

    #[test]
    fn errors() {
        assert!(matches!(
            edf(DevKind::Oadev, -3, 1, 100),
            Err(EdfError::UnsupportedAlpha {
                kind: DevKind::Oadev,
                alpha: -3
            })
        ));
        assert!(edf(DevKind::Ohdev, -4, 1, 100).is_ok());
        assert!(matches!(
            edf(DevKind::Hdev, 3, 1, 100),
            Err(EdfError::UnsupportedAlpha { .. })
        ));
        assert!(matches!(
            edf(DevKind::Totdev, -3, 1, 100),
            Err(EdfError::UnsupportedAlpha { .. })
        ));
        assert!(matches!(
            edf(DevKind::Adev, 0, 0, 100),
            Err(EdfError::ZeroAveragingFactor)
        ));
        assert!(matches!(
            edf(DevKind::Mdev, 0, 40, 100),
            Err(EdfError::TooFewPoints {
                m: 40,
                n_phase: 100,
                needed: 120
            })
        ));
        assert!(edf(DevKind::Mdev, 0, 40, 120).is_ok());
        assert!(matches!(
            edf(DevKind::Oadev, 0, 50, 100),
            Err(EdfError::TooFewPoints { .. })
        ));
        assert!(edf(DevKind::Oadev, 0, 50, 101).is_ok());
        assert!(matches!(
            greenhall_edf(0, 4, 1, Filter::Unmodified, Stride::Overlapping, 100),
            Err(EdfError::InvalidOrder(4))
        ));
    }

    #[test]
    fn totdev_coefficients() {
        assert!((totdev_edf(-1, 4, 401).unwrap() - (1.17 * 100.0 - 0.22)).abs() < 1e-12);
        // PM: overlapping-Allan EDF where defined.
        let a = totdev_edf(2, 4, 401).unwrap();
        let b = edf(DevKind::Oadev, 2, 4, 401).unwrap();
        assert_eq!(a, b);
        assert!((totdev_edf(1, 300, 401).unwrap() - 1.5 * 400.0 / 300.0).abs() < 1e-12);
    }
}
