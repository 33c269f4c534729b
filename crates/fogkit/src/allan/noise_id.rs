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
    let mean = z.iter().sum::<f64>() / n;
    // Σ(z_i − z̄)² and Σ(z_i − z̄)(z_{i+1} − z̄), each summed left to
    // right, in one pass (the same sums as two separate ones)
    let mut prev = z[0] - mean;
    let (mut den, mut num) = (prev * prev, 0.0f64);
    for &v in &z[1..] {
        let c = v - mean;
        den += c * c;
        num += prev * c;
        prev = c;
    }
    let r = num / den;
    if den > 0.0 && r.is_finite() {
        Some(r)
    } else {
        None
    }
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
    // Second differences w_i = x_{i+2m} − 2x_{i+m} + x_i, i = 0 .. n−2m−1.
    let w: Vec<f64> = (0..n - 2 * m)
        .map(|i| x[i + 2 * m] - 2.0 * x[i + m] + x[i])
        .collect();
    let avar = w.iter().map(|v| v * v).sum::<f64>() / (2.0 * (m * m) as f64 * w.len() as f64);
    // Sliding sums of m consecutive w: n − 3m + 1 of them.
    let mut s: f64 = w[..m].iter().sum();
    let mut acc = s * s;
    let terms = n - 3 * m + 1;
    for j in 1..terms {
        s += w[j + m - 1] - w[j - 1];
        acc += s * s;
    }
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

    #[test]
    fn rejects_bad_input() {
        assert_eq!(identify(&[], 1, DevKind::Adev), None);
        assert_eq!(identify(&[1.0, f64::NAN, 2.0], 1, DevKind::Adev), None);
        assert_eq!(identify(&[1.0, 2.0, 3.0], 0, DevKind::Adev), None);
        assert_eq!(lag1_acf(&[2.0; 10]), None);
    }
}
