//! Chi-square distribution for real (non-integer) degrees of freedom: CDF and
//! quantile (inverse CDF), via the regularized incomplete gamma function.
//!
//! `P(a, x) = γ(a, x)/Γ(a)` is computed by its power series for `x < a + 1`
//! and `Q(a, x) = 1 − P(a, x)` by its continued fraction (modified Lentz)
//! otherwise (Numerical Recipes 3rd ed. §6.2; DiDonato & Morris, ACM TOMS 12,
//! 1986); the smaller of the two is always computed directly, so tails keep
//! full relative precision. The prefactor `x^a e^−x / Γ(a)` is evaluated in
//! the Stirling form `√(a/2π)·exp(−a·(λ−1−ln λ) − s(a))`, λ = x/a, for large
//! `a`, which avoids the cancellation of `a ln x − x − ln Γ(a)` at 10⁶ degrees
//! of freedom. The inverse solves `P = p` (or `Q = 1 − p` in the upper half)
//! by Halley's method from the Numerical Recipes / Wilson–Hilferty starting
//! value, safeguarded by a bracket, to ~1e-14 relative.

use thiserror::Error;

/// Errors of the chi-square functions.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum Chi2Error {
    /// Degrees of freedom (or the gamma shape) must be finite and > 0.
    #[error("degrees of freedom must be finite and > 0, got {0}")]
    InvalidDof(f64),
    /// A probability must lie in [0, 1].
    #[error("probability must be in [0, 1], got {0}")]
    InvalidProbability(f64),
    /// The abscissa must be a number ≥ 0 (+∞ allowed).
    #[error("chi-square abscissa must be >= 0, got {0}")]
    InvalidArgument(f64),
}

const EPS: f64 = 1e-16;
const TINY: f64 = 1e-300;

/// Stirling-series remainder s(a) = ln Γ(a) − [(a − ½) ln a − a + ln √(2π)],
/// valid for a ≥ 10 (error < 1e-17 there).
fn stirling_remainder(a: f64) -> f64 {
    let r = 1.0 / a;
    let r2 = r * r;
    // Bernoulli-number series B_{2k}/(2k(2k−1) a^{2k−1}).
    r * (1.0 / 12.0
        - r2 * (1.0 / 360.0
            - r2 * (1.0 / 1260.0
                - r2 * (1.0 / 1680.0 - r2 * (1.0 / 1188.0 - r2 * (691.0 / 360_360.0))))))
}

/// λ − 1 − ln λ for λ > 0, accurate also near λ = 1.
fn lambda_minus_one_minus_ln(lambda: f64) -> f64 {
    let t = lambda - 1.0;
    if t.abs() < 0.1 {
        // t − ln(1+t) = t·v − 2(v³/3 + v⁵/5 + …), v = t/(2+t) (atanh series).
        let v = t / (2.0 + t);
        let v2 = v * v;
        let mut term = v * v2; // v³
        let mut sum = 0.0;
        let mut k = 3.0;
        loop {
            let add = term / k;
            sum += add;
            if add.abs() <= 1e-18 * sum.abs() {
                break;
            }
            term *= v2;
            k += 2.0;
        }
        t * v - 2.0 * sum
    } else {
        t - libm::log1p(t)
    }
}

/// ln of the prefactor x^a e^−x / Γ(a) (x > 0).
fn ln_prefix(a: f64, x: f64) -> f64 {
    if a < 10.0 {
        a * x.ln() - x - libm::lgamma(a)
    } else {
        0.5 * (a / (2.0 * std::f64::consts::PI)).ln()
            - a * lambda_minus_one_minus_ln(x / a)
            - stirling_remainder(a)
    }
}

/// Power series for P(a, x) without the prefactor: Σ x^n / (a(a+1)…(a+n)).
fn p_series(a: f64, x: f64) -> f64 {
    let mut ap = a;
    let mut term = 1.0 / a;
    let mut sum = term;
    // Converges in O(x − a + √a) terms; the cap only guards against NaN loops.
    for _ in 0..100_000_000u64 {
        ap += 1.0;
        term *= x / ap;
        sum += term;
        if term.abs() < sum.abs() * EPS {
            break;
        }
    }
    sum
}

/// Continued fraction for Q(a, x) without the prefactor (modified Lentz).
fn q_continued_fraction(a: f64, x: f64) -> f64 {
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / TINY;
    let mut d = 1.0 / b;
    let mut h = d;
    let mut i = 1.0f64;
    for _ in 0..100_000_000u64 {
        let an = -i * (i - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < TINY {
            d = TINY;
        }
        c = b + an / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
        i += 1.0;
    }
    h
}

/// (P(a, x), Q(a, x)) for a > 0, x ≥ 0; the smaller one is computed directly.
fn gamma_pq(a: f64, x: f64) -> (f64, f64) {
    if x <= 0.0 {
        return (0.0, 1.0);
    }
    if x.is_infinite() {
        return (1.0, 0.0);
    }
    let prefix = ln_prefix(a, x).exp();
    if x < a + 1.0 {
        let p = (prefix * p_series(a, x)).min(1.0);
        (p, 1.0 - p)
    } else {
        let q = (prefix * q_continued_fraction(a, x)).min(1.0);
        (1.0 - q, q)
    }
}

fn check_shape(a: f64) -> Result<(), Chi2Error> {
    if a.is_finite() && a > 0.0 {
        Ok(())
    } else {
        Err(Chi2Error::InvalidDof(a))
    }
}

fn check_x(x: f64) -> Result<(), Chi2Error> {
    if x >= 0.0 {
        Ok(())
    } else {
        Err(Chi2Error::InvalidArgument(x))
    }
}

fn check_p(p: f64) -> Result<(), Chi2Error> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(Chi2Error::InvalidProbability(p))
    }
}

/// Regularized lower incomplete gamma function P(a, x) = γ(a, x)/Γ(a)
/// (NR 3rd ed. eq. 6.2.1).
///
/// # Examples
/// ```
/// use fogkit::allan::chi2::gamma_p;
/// // P(1, x) = 1 − e^−x.
/// let p = gamma_p(1.0, 2.0).unwrap();
/// assert!((p - (1.0 - (-2.0f64).exp())).abs() < 1e-15);
/// ```
pub fn gamma_p(a: f64, x: f64) -> Result<f64, Chi2Error> {
    check_shape(a)?;
    check_x(x)?;
    Ok(gamma_pq(a, x).0)
}

/// Regularized upper incomplete gamma function Q(a, x) = 1 − P(a, x),
/// computed directly (full relative precision in the upper tail).
///
/// # Examples
/// ```
/// use fogkit::allan::chi2::gamma_q;
/// // Q(1, x) = e^−x, even far in the tail.
/// let q = gamma_q(1.0, 600.0).unwrap();
/// assert!((q / (-600.0f64).exp() - 1.0).abs() < 1e-12);
/// ```
pub fn gamma_q(a: f64, x: f64) -> Result<f64, Chi2Error> {
    check_shape(a)?;
    check_x(x)?;
    Ok(gamma_pq(a, x).1)
}

/// Chi-square CDF with `dof` (real, > 0) degrees of freedom:
/// F(x) = P(dof/2, x/2).
///
/// # Examples
/// ```
/// use fogkit::allan::chi2::chi2_cdf;
/// // dof = 2 is the exponential distribution with mean 2.
/// let f = chi2_cdf(3.0, 2.0).unwrap();
/// assert!((f - (1.0 - (-1.5f64).exp())).abs() < 1e-15);
/// ```
pub fn chi2_cdf(x: f64, dof: f64) -> Result<f64, Chi2Error> {
    check_shape(dof)?;
    check_x(x)?;
    Ok(gamma_pq(0.5 * dof, 0.5 * x).0)
}

/// Inverse of P(a, ·): the x ≥ 0 with P(a, x) = p (NR 3rd ed. §6.2.1
/// `invgammp`, with a bracket safeguard and upper-tail solving for p > ½).
/// p = 0 gives 0 and p = 1 gives +∞.
///
/// # Examples
/// ```
/// use fogkit::allan::chi2::{gamma_p, inverse_gamma_p};
/// let x = inverse_gamma_p(3.7, 0.2).unwrap();
/// assert!((gamma_p(3.7, x).unwrap() - 0.2).abs() < 1e-14);
/// ```
pub fn inverse_gamma_p(a: f64, p: f64) -> Result<f64, Chi2Error> {
    check_shape(a)?;
    check_p(p)?;
    if p == 0.0 {
        return Ok(0.0);
    }
    if p == 1.0 {
        return Ok(f64::INFINITY);
    }
    Ok(solve_gamma(a, p))
}

fn initial_guess(a: f64, p: f64) -> f64 {
    if a > 1.0 {
        // Normal quantile (A&S 26.2.23) plugged into Wilson–Hilferty.
        let pp = if p < 0.5 { p } else { 1.0 - p };
        let t = (-2.0 * pp.ln()).sqrt();
        let mut z = (2.30753 + t * 0.27061) / (1.0 + t * (0.99229 + t * 0.04481)) - t;
        if p < 0.5 {
            z = -z;
        }
        let w = 1.0 - 1.0 / (9.0 * a) - z / (3.0 * a.sqrt());
        (a * w * w * w).max(1e-3 * a)
    } else {
        let t = 1.0 - a * (0.253 + a * 0.12);
        if p < t {
            (p / t).powf(1.0 / a)
        } else {
            1.0 - (1.0 - (p - t) / (1.0 - t)).ln()
        }
    }
}

fn solve_gamma(a: f64, p: f64) -> f64 {
    solve_gamma_counted(a, p).0
}

/// [`solve_gamma`] and the number of evaluations of P it took.
fn solve_gamma_counted(a: f64, p: f64) -> (f64, usize) {
    let upper = p > 0.5;
    let q = 1.0 - p; // exact for p > 0.5 (Sterbenz)
    let ln_gamma_a = libm::lgamma(a);
    let mut x = initial_guess(a, p);
    if x <= 0.0 || !x.is_finite() {
        // Underflow of the lower-tail guess (tiny a and p): the quantile is
        // below the smallest positive double.
        if x == 0.0 {
            return (0.0, 0);
        }
        x = a.max(1.0);
    }
    let mut lo = 0.0f64;
    let mut hi = f64::INFINITY;
    for it in 1..=400 {
        let (pp, qq) = gamma_pq(a, x);
        // f(x) = P(x) − p, increasing in x, computed from the small tail.
        let f = if upper { q - qq } else { pp - p };
        if f == 0.0 {
            return (x, it);
        }
        if f > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        // Density of Gamma(a, 1): x^(a−1) e^−x / Γ(a).
        let ln_pdf = if a < 10.0 {
            (a - 1.0) * x.ln() - x - ln_gamma_a
        } else {
            ln_prefix(a, x) - x.ln()
        };
        // Newton step f/pdf formed as f·e^(−ln pdf): the density itself can
        // overflow (tiny a, x ~ 1e-200) while the step is an ordinary number.
        let u = f * (-ln_pdf).exp();
        let mut next = f64::NAN;
        if u.is_finite() {
            let corr = 1.0 - 0.5 * (u * ((a - 1.0) / x - 1.0)).min(1.0);
            let dx = u / corr;
            next = x - dx;
            if dx.abs() <= 1e-15 * x {
                // converged; a step below x's resolution leaves x where it
                // is, on an end of the bracket (x = hi or lo): x is the root
                // (bisecting from there would start over far away)
                return (if next > lo && next < hi { next } else { x }, it);
            }
        }
        if !(next > lo && next < hi) {
            // Step left the bracket: bisect (geometrically when possible).
            next = if hi.is_infinite() {
                2.0 * x.max(1e-300)
            } else if lo > 0.0 {
                lo.sqrt() * hi.sqrt()
            } else {
                0.5 * hi
            };
        }
        if hi.is_finite() && (hi - lo) <= 1e-15 * hi {
            return (0.5 * (lo + hi), it);
        }
        if next == x {
            return (x, it);
        }
        x = next;
    }
    (x, 400)
}

/// Chi-square quantile (inverse CDF) for real `dof` > 0: the x with
/// F(x) = p, x = 2·P⁻¹(dof/2, p).
///
/// Accurate to ~1e-13 relative for dof from 0.01 to 10⁶ and p from 1e-12
/// to 1 − 1e-12 (checked against scipy/mpmath fixtures).
///
/// # Examples
/// ```
/// use fogkit::allan::chi2::chi2_quantile;
/// // dof = 2: x = −2 ln(1 − p).
/// let x = chi2_quantile(0.9, 2.0).unwrap();
/// assert!((x - (-2.0 * 0.1f64.ln())).abs() < 1e-13);
/// // A classic table value: χ²(0.975; 10) = 20.483.
/// assert!((chi2_quantile(0.975, 10.0).unwrap() - 20.483177).abs() < 1e-5);
/// ```
pub fn chi2_quantile(p: f64, dof: f64) -> Result<f64, Chi2Error> {
    check_shape(dof)?;
    check_p(p)?;
    Ok(2.0 * inverse_gamma_p(0.5 * dof, p)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_shapes_converge_in_a_few_steps() {
        // Where Halley's step falls below x's resolution at an end of the
        // bracket, x is the root; bisecting from there took 100–400
        // evaluations of P at these shapes (the EDFs of short taus).
        for a in [50.0, 1131.0, 5e4, 4.4e5, 2.7e6, 3.9e6] {
            for p in [0.1585, 0.8415, 0.025, 0.975] {
                let (x, it) = solve_gamma_counted(a, p);
                assert!(it <= 8, "a {a} p {p}: {it} evaluations");
                let (pp, qq) = gamma_pq(a, x);
                let err = if p > 0.5 {
                    qq / (1.0 - p) - 1.0
                } else {
                    pp / p - 1.0
                };
                assert!(err.abs() < 1e-12, "a {a} p {p}: {err:e}");
            }
        }
    }

    #[test]
    fn exponential_case_is_exact() {
        for &x in &[1e-10, 0.1, 1.0, 5.0, 40.0, 300.0] {
            let q = gamma_q(1.0, x).unwrap();
            assert!((q / (-x).exp() - 1.0).abs() < 1e-13, "x={x} q={q}");
        }
    }

    #[test]
    fn half_shape_is_erf() {
        // P(1/2, x) = erf(√x).
        for &x in &[1e-6, 0.01, 0.3, 1.0, 2.5, 9.0] {
            let p = gamma_p(0.5, x).unwrap();
            let e = libm::erf(x.sqrt());
            assert!((p - e).abs() < 1e-15 * e.max(1e-300) + 1e-16, "x={x}");
            let q = gamma_q(0.5, x).unwrap();
            let ec = libm::erfc(x.sqrt());
            assert!((q / ec - 1.0).abs() < 1e-13, "x={x}");
        }
    }

    #[test]
    fn integer_shape_is_poisson_sum() {
        // Q(n, x) = e^−x Σ_{k<n} x^k/k!.
        let n = 7;
        for &x in &[0.5, 3.0, 7.0, 15.0] {
            let mut term: f64 = 1.0;
            let mut s = 1.0;
            for k in 1..n {
                term *= x / k as f64;
                s += term;
            }
            let want = (-x).exp() * s;
            let got = gamma_q(n as f64, x).unwrap();
            assert!((got / want - 1.0).abs() < 1e-13, "x={x}");
        }
    }

    #[test]
    fn quantile_round_trips() {
        for &dof in &[0.03, 0.5, 1.0, 3.3, 17.0, 250.0, 1e4, 1e6] {
            for &p in &[1e-12, 1e-5, 0.1585, 0.5, 0.8415, 0.99999, 1.0 - 1e-12] {
                let x = chi2_quantile(p, dof).unwrap();
                let a = 0.5 * dof;
                if x == 0.0 {
                    // Only allowed when the true quantile underflows:
                    // P(a, x) ≈ x^a/Γ(a+1) for tiny x.
                    let ln_x = (p.ln() + libm::lgamma(a + 1.0)) / a;
                    assert!(ln_x < -700.0, "dof={dof} p={p}");
                    continue;
                }
                let (pp, qq) = gamma_pq(a, 0.5 * x);
                if p < 0.5 {
                    assert!((pp / p - 1.0).abs() < 1e-11, "dof={dof} p={p} P={pp}");
                } else {
                    let q = 1.0 - p;
                    assert!((qq / q - 1.0).abs() < 1e-10, "dof={dof} p={p} Q={qq}");
                }
            }
        }
    }

    #[test]
    fn tiny_shape_lower_tail() {
        // P(a, x) ≈ x^a/Γ(a+1) for x → 0: quantiles near 1e-200 (the
        // density overflows there; the Newton step must not).
        let a = 0.025;
        for &p in &[1e-5, 1e-3, 0.01] {
            let x = inverse_gamma_p(a, p).unwrap();
            let want = ((p * libm::tgamma(a + 1.0)).ln() / a).exp();
            assert!((x / want - 1.0).abs() < 1e-9, "p={p}: {x:e} vs {want:e}");
        }
    }

    #[test]
    fn endpoints_and_errors() {
        assert_eq!(chi2_quantile(0.0, 3.0).unwrap(), 0.0);
        assert_eq!(chi2_quantile(1.0, 3.0).unwrap(), f64::INFINITY);
        assert!(matches!(
            chi2_quantile(1.5, 3.0),
            Err(Chi2Error::InvalidProbability(_))
        ));
        assert!(matches!(
            chi2_quantile(f64::NAN, 3.0),
            Err(Chi2Error::InvalidProbability(_))
        ));
        assert!(matches!(
            chi2_quantile(0.5, 0.0),
            Err(Chi2Error::InvalidDof(_))
        ));
        assert!(matches!(
            chi2_quantile(0.5, f64::INFINITY),
            Err(Chi2Error::InvalidDof(_))
        ));
        assert!(matches!(
            chi2_cdf(-1.0, 3.0),
            Err(Chi2Error::InvalidArgument(_))
        ));
        assert_eq!(chi2_cdf(f64::INFINITY, 3.0).unwrap(), 1.0);
    }

    #[test]
    fn stirling_prefix_matches_direct_form() {
        for &a in &[10.0, 30.0, 77.7] {
            for &x in &[0.5 * a, a, 1.3 * a] {
                let direct = a * f64::ln(x) - x - libm::lgamma(a);
                let stir = ln_prefix(a, x);
                assert!((direct - stir).abs() < 1e-11, "a={a} x={x}");
            }
        }
    }
}
