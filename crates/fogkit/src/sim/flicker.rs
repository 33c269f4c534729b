//! Bias instability as a sum of first-order Gauss–Markov processes.
//!
//! Flicker (1/f) rate noise has a flat Allan deviation, the floor
//! σ = B·sqrt(2 ln 2/π) ≈ 0.664·B of the IEEE 952 bias-instability
//! coefficient B. We approximate it by a comb of first-order Gauss–Markov
//! (GM) processes with correlation times T_k = 10^(k/2) s, one per half
//! decade (ratio r = √10), all with the same variance s².
//!
//! The Allan variance of one GM process of variance s² and correlation
//! time T is (IEEE 952 annex C; El-Sheimy et al. 2008)
//!
//! ```text
//! σ²(τ) = s² g(τ/T),  g(x) = (2/x)·[1 − (3 − 4e^(−x) + e^(−2x)) / (2x)]
//! ```
//!
//! and ∫₀^∞ g(x) dx/x = 2 ln 2, so a comb with log spacing ln r has, far
//! from its ends, the mean Allan variance s²·2 ln 2 / ln r; its ripple is
//! below 0.01 % for r = √10 (`g` is broad). Equating with the floor
//! B²·2 ln 2/π gives the weight
//!
//! ```text
//! s = B·sqrt(ln r / π) = B·sqrt(ln 10 / (2π)) ≈ 0.6054·B
//! ```
//!
//! The comb spans T from T_min, the first half decade ≥ 2 sample periods,
//! to T_max, the first ≥ the record length times `flicker_span`
//! ([`super::SimConfig::flicker_span`], default 1; the simulator passes
//! `duration_s · flicker_span` as the `duration_s` of the functions
//! below). Its Allan deviation is then
//! within 1.5 % of 0.664·B for τ from 30·T_min to T_max/30 and within 7 %
//! from 6·T_min to T_max/4 (below, it falls off like the missing faster
//! processes: −11 % at 3·T_min). T_min is 2 to 6.3 sample periods. With
//! span 1 the floor therefore sags over the record's last decade (1.7 to
//! 4.5 % low at τ = record/3); a span of 100 moves the edge two decades
//! beyond the record for 4 more processes, and the floor is flat (within
//! 0.5 %) to τ = record/2.
//!
//! Each process is simulated exactly at knots every m samples
//! (x_{j+1} = a·x_j + s·sqrt(1 − a²)·w_j, a = e^(−m·Ts/T), started from
//! its stationary distribution) and interpolated linearly between knots,
//! with m = max(1, ⌊T/(16·Ts)⌋): the slow processes cost one
//! multiply-add per sample (vectorised) and a normal deviate per knot,
//! and what the interpolation removes (variations faster than
//! T/16) is a few per cent of that process's own, already minor,
//! contribution at those short times. The processes beyond the record
//! (those a `flicker_span` > 1 adds) keep instead the knot interval of the
//! slowest in-record process, so that their variations within the record
//! are followed as closely: with T/16 knots, the Allan variance they add
//! at τ ≈ record/3 would be a third short (measured: 0.053 instead of
//! 0.080·(0.664·B)² for a 1000 s record at 1 Hz; with the capped interval
//! 0.080 ± 0.011, as the closed form).

use super::rng::Xoshiro256StarStar;

/// Samples of correlation time per knot interval: m = ⌊T/(16·Ts)⌋.
const KNOTS_PER_T: f64 = 16.0;

/// Sub-stream tag of the GM process with index k (T = 10^(k/2) s).
pub(crate) fn gm_tag(k: i32) -> u64 {
    1000 + (k as i64 + 1_000_000) as u64
}

/// The weight s/B of each GM process: sqrt(ln 10 / (2π)).
///
/// # Examples
/// ```
/// use fogkit::sim::flicker::gm_sigma_per_b;
/// assert!((gm_sigma_per_b() - 0.6054).abs() < 1e-4);
/// ```
pub fn gm_sigma_per_b() -> f64 {
    libm::sqrt(std::f64::consts::LN_10 / (2.0 * std::f64::consts::PI))
}

/// The half-decade indices k (T_k = 10^(k/2) s) of the comb for a record
/// of `duration_s` seconds sampled every `ts` seconds: from the first
/// T ≥ 2·Ts to the first T ≥ duration (at least one process).
///
/// # Examples
/// ```
/// use fogkit::sim::flicker::comb_indices;
/// // 100 Hz, 90 s: T from 10^-1.5 s = 0.032 s to 10^2 s.
/// assert_eq!(comb_indices(0.01, 90.0), -3..=4);
/// ```
pub fn comb_indices(ts: f64, duration_s: f64) -> std::ops::RangeInclusive<i32> {
    let lo = first_at_least(2.0 * ts);
    let hi = first_at_least(duration_s).max(lo);
    lo..=hi
}

/// The smallest k with 10^(k/2) ≥ t.
fn first_at_least(t: f64) -> i32 {
    let mut k = libm::ceil(2.0 * libm::log10(t)) as i32;
    // Guard against the last bit of log10 at exact powers.
    while correlation_time_s(k - 1) >= t {
        k -= 1;
    }
    while correlation_time_s(k) < t {
        k += 1;
    }
    k
}

/// T_k = 10^(k/2) seconds.
pub fn correlation_time_s(k: i32) -> f64 {
    libm::pow(10.0, k as f64 / 2.0)
}

/// The Allan variance of a unit-variance first-order GM process at
/// x = τ/T: g(x) above (with its series 2x/3 − x²/6 for small x).
///
/// # Examples
/// ```
/// use fogkit::sim::flicker::gm_allan_var_unit;
/// // Peak of the GM Allan deviation: 0.6174 s at τ ≈ 1.89 T.
/// assert!((gm_allan_var_unit(1.893).sqrt() - 0.6174).abs() < 1e-3);
/// ```
pub fn gm_allan_var_unit(x: f64) -> f64 {
    if x < 1e-4 {
        return 2.0 * x / 3.0 - x * x / 6.0;
    }
    (2.0 / x) * (1.0 - (3.0 - 4.0 * libm::exp(-x) + libm::exp(-2.0 * x)) / (2.0 * x))
}

/// The analytic Allan deviation of the comb for B = 1 at averaging time
/// `tau_s`, ignoring the knot interpolation.
pub fn comb_allan_dev_per_b(ts: f64, duration_s: f64, tau_s: f64) -> f64 {
    let s2 = gm_sigma_per_b() * gm_sigma_per_b();
    let v: f64 = comb_indices(ts, duration_s)
        .map(|k| s2 * gm_allan_var_unit(tau_s / correlation_time_s(k)))
        .sum();
    libm::sqrt(v)
}

/// One GM process, interpolated linearly between knots.
#[derive(Debug, Clone)]
struct GmProcess {
    rng: Xoshiro256StarStar,
    /// Samples between knots.
    m: u64,
    /// Samples since the last knot, 0..m.
    phase: u64,
    prev: f64,
    next: f64,
    /// (next − prev)/m.
    inc: f64,
    /// e^(−m·Ts/T).
    a: f64,
    /// s·sqrt(1 − a²).
    c: f64,
}

/// The knot interval m = max(1, ⌊T_k/(16·Ts)⌋) of process k, in samples.
fn knot_interval(k: i32, ts: f64) -> u64 {
    libm::floor(correlation_time_s(k) / (KNOTS_PER_T * ts)).max(1.0) as u64
}

impl GmProcess {
    fn new(seed: u64, k: i32, ts: f64, sigma: f64) -> Self {
        GmProcess::with_interval(seed, k, ts, sigma, knot_interval(k, ts))
    }

    /// Process k with knots every `m` samples.
    fn with_interval(seed: u64, k: i32, ts: f64, sigma: f64, m: u64) -> Self {
        let t = correlation_time_s(k);
        let a = libm::exp(-(m as f64) * ts / t);
        let c = sigma * libm::sqrt(1.0 - a * a);
        let mut rng = Xoshiro256StarStar::for_stream(seed, gm_tag(k));
        let prev = sigma * rng.normal();
        let next = a * prev + c * rng.normal();
        GmProcess {
            rng,
            m,
            phase: 0,
            prev,
            next,
            inc: (next - prev) / m as f64,
            a,
            c,
        }
    }

    /// Add the next `out.len()` values of the process to `out`; `ramp`
    /// holds 0, 1, 2, … and is at least as long as `out`.
    fn add_to(&mut self, out: &mut [f64], ramp: &[f64]) {
        if self.m == 1 {
            // State in locals so that it stays in registers.
            let (a, c) = (self.a, self.c);
            let mut rng = self.rng.clone();
            let (mut prev, mut next) = (self.prev, self.next);
            for v in out.iter_mut() {
                *v += prev;
                prev = next;
                next = a * next + c * rng.normal();
            }
            (self.prev, self.next, self.rng) = (prev, next, rng);
            return;
        }
        let mut j = 0;
        while j < out.len() {
            let run = ((self.m - self.phase) as usize).min(out.len() - j);
            let (prev, inc, p0) = (self.prev, self.inc, self.phase as f64);
            // (p0 + t) as f64 == p0 + ramp[t] exactly (integers < 2^53); the
            // table form vectorises.
            for (v, r) in out[j..j + run].iter_mut().zip(&ramp[..run]) {
                *v += prev + (p0 + r) * inc;
            }
            j += run;
            self.phase += run as u64;
            if self.phase == self.m {
                self.phase = 0;
                self.prev = self.next;
                self.next = self.a * self.next + self.c * self.rng.normal();
                self.inc = (self.next - self.prev) / self.m as f64;
            }
        }
    }
}

/// The bias-instability comb: a sum of [`GmProcess`]es.
#[derive(Debug, Clone)]
pub(crate) struct FlickerComb {
    procs: Vec<GmProcess>,
    /// 0, 1, 2, … (grown to the longest block seen).
    ramp: Vec<f64>,
}

impl FlickerComb {
    /// The comb for coefficient `b` (output units) at sample period `ts`
    /// for a record of `duration_s` and a comb of `span` × that
    /// ([`comb_indices`] of `duration_s · span`), drawing from sub-streams
    /// of `seed`.
    ///
    /// The processes beyond the span-1 comb (T longer than its slowest,
    /// T_1) keep the knot interval of T_1 instead of T/16: their
    /// variations within the record, at τ up to the record length, are
    /// then followed as closely as those of the slowest in-record process
    /// (with T/16 knots, a process of T = 100 × record would have knots
    /// only every 6 records' lengths and its Allan variance at τ ≈
    /// record/3 would be mostly lost to the interpolation). They cost a
    /// normal deviate per knot (≤ 16 per record length) and one
    /// multiply-add per sample.
    pub(crate) fn new(seed: u64, b: f64, ts: f64, duration_s: f64, span: f64) -> Self {
        let sigma = b * gm_sigma_per_b();
        let in_record = comb_indices(ts, duration_s);
        let (last, m_last) = (*in_record.end(), knot_interval(*in_record.end(), ts));
        let procs = comb_indices(ts, duration_s * span)
            .map(|k| {
                if k <= last {
                    GmProcess::new(seed, k, ts, sigma)
                } else {
                    GmProcess::with_interval(seed, k, ts, sigma, m_last)
                }
            })
            .collect();
        FlickerComb {
            procs,
            ramp: Vec::new(),
        }
    }

    /// Add the next `out.len()` values of the comb to `out`.
    pub(crate) fn add_to(&mut self, out: &mut [f64]) {
        while self.ramp.len() < out.len() {
            self.ramp.push(self.ramp.len() as f64);
        }
        for p in &mut self.procs {
            p.add_to(out, &self.ramp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_of_g_is_2_ln_2() {
        // ∫ g(e^u) du over u, trapezoid on a fine grid.
        let (a, b, n) = (-30.0f64, 30.0f64, 60_000);
        let h = (b - a) / n as f64;
        let mut s = 0.0;
        for i in 0..=n {
            let w = if i == 0 || i == n { 0.5 } else { 1.0 };
            s += w * gm_allan_var_unit(libm::exp(a + i as f64 * h));
        }
        s *= h;
        assert!((s - 2.0 * std::f64::consts::LN_2).abs() < 1e-6, "{s}");
    }

    #[test]
    fn comb_floor_is_flat_at_0664_b() {
        let floor = libm::sqrt(2.0 * std::f64::consts::LN_2 / std::f64::consts::PI);
        // 10 Hz, 1e5 s: comb from T_min = 0.316 s to T_max = 1e5 s.
        for i in 0..=50 {
            let tau = libm::pow(10.0, 0.3 + 0.1 * i as f64); // 2 s .. 2e5 s
            let d = comb_allan_dev_per_b(0.1, 1e5, tau) / floor;
            if (6.0 * 0.316..=1e5 / 4.0).contains(&tau) {
                assert!((d - 1.0).abs() < 0.07, "tau {tau}: {d}");
            }
            if (30.0 * 0.316..=1e5 / 30.0).contains(&tau) {
                assert!((d - 1.0).abs() < 0.015, "tau {tau}: {d}");
            }
            assert!(d < 1.001, "tau {tau}: {d}");
        }
    }

    #[test]
    fn comb_range() {
        assert_eq!(comb_indices(0.001, 1e5), -5..=10);
        assert_eq!(comb_indices(0.05, 100.0), -2..=4);
        assert_eq!(comb_indices(0.2, 99.0), 0..=4);
        assert_eq!(comb_indices(1.0, 1.0), 1..=1);
    }

    #[test]
    fn interpolated_knots_follow_the_process() {
        let mut p = GmProcess::new(1, 4, 0.01, 2.0); // T = 100 s, m = 625
        assert_eq!(p.m, 625);
        let (p0, p1) = (p.prev, p.next);
        let mut buf = vec![0.0; 1000];
        let ramp: Vec<f64> = (0..1000).map(|i| i as f64).collect();
        p.add_to(&mut buf, &ramp);
        assert_eq!(buf[0], p0);
        assert!((buf[625] - p1).abs() < 1e-12);
        assert!((buf[300] - (p0 + 300.0 * (p1 - p0) / 625.0)).abs() < 1e-12);
    }
}
