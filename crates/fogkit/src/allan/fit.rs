//! IEEE Std 952 noise terms of a gyro from its Allan deviation curve.
//!
//! Model (IEEE 952-1997, Annex C), the Allan variance of rate data as a sum
//! of independent terms:
//!
//! σ²(τ) = 3Q²/τ² + N²/τ + (2 ln 2/π)·B² + K²τ/3 + R²τ²/2
//!
//! with Q quantisation (angle), N angle random walk, B bias instability,
//! K rate random walk and R rate ramp. The bias-instability floor is
//! σ = √(2 ln 2/π)·B = 0.664·B: B is the floor divided by 0.664.
//!
//! **Fit.** The curve the terms are read from is the fit's own: the
//! overlapping Allan deviation on a dense grid ([`FIT_GRID`], ten factors
//! per decade), whatever grid the user prints, so the terms are a property
//! of the record and not of `--taus` ([`crate::allan::curve::fit_record`]).
//! The five coefficients c = (Q², N², B², K², R²) ≥ 0 minimise
//! Σ_i w_i·ln²(y_i/m_i), where y_i is the measured Allan variance at τ_i,
//! m_i the model, and w_i = 1/(2/edf_i + tol²): the chi-square variance of
//! ln y_i (2/edf) bounded by a model tolerance ([`MODEL_TOLERANCE`]). The
//! bound matters on real sensors: the shortest τs carry 10⁵ degrees of
//! freedom and are where an internal filter, quantisation or spikes make
//! the curve least like the ideal model; with weights by EDF alone they
//! bend the whole model (a bias instability spent on the first decade).
//! On the dense log grid every decade then counts alike where the points
//! are precise, and the long-τ points by their own statistics. The log
//! residual is solved as iteratively reweighted least squares (to first
//! order ln(y/m) = (y − m)/m); each iteration solves the non-negative
//! problem exactly by trying every set of active terms (2⁵ subsets).
//!
//! **Range.** A point is *described* when the model lies in its 99 %
//! chi-square interval widened by the tolerance ([`MISS_LEVEL`]). The fit
//! starts at the point s that minimises a trimmed least-squares cost: each
//! of the s points left out counts z_c² (z_c = 2.576, the miss level), each
//! fitted point its squared log residual in units of its own statistics,
//! ln²(y/m)·edf/2, capped at z_c² (the earliest s on a tie), searched over
//! the first [`MAX_TRIM_DECADES`] decades. The start moves up only where
//! the short end itself is what the model cannot follow (left in, it bends
//! the model away from many precise points), never to dodge a misfit
//! elsewhere, which stays in the range whatever the start. An internal
//! averaging filter or smoothing flattens the start of the curve, and no
//! sum of the terms describes that; fitted anyway, it would be read as
//! bias instability. What was left out is reported
//! ([`Goodness::excluded_short`] and a warning).
//!
//! **Goodness.** [`Goodness`]: the reduced χ² of the log residuals with
//! the tolerance, the worst model/curve ratio and its τ, the fitted range
//! and the points the model misses; every miss is also a warning.
//!
//! **Support.** A term is reported only where the curve supports it: at
//! least [`MIN_DOMINANT_POINTS`] points over a factor [`MIN_DOMINANT_SPAN`]
//! in τ where the term is at least half of the fitted model, a model that
//! describes at least 1 − [`MAX_MISSED_SHARE`] of those points, and at
//! least [`MIN_TERM_DOF`] degrees of freedom of its own (see the bounds).
//! Otherwise it is unsupported, with the reason — never a number read off a
//! slope that belongs to another term, nor one guessed from the last few
//! taus, nor one from a region the model does not follow.
//!
//! **Bounds (95 %).** Overlapping Allan estimates at neighbouring taus are
//! strongly correlated, so the fit's formal covariance would be far too
//! optimistic. Each term's degrees of freedom come from the single point
//! that carries the most information about it: the point maximising
//! edf_i·s_i², where s_i is the term's share of the model there
//! (ν = edf_i·s_i²: its relative variance is that of the point divided by
//! s_i²), or from the fit's covariance with the term's dominant points
//! counted as one, whichever is smaller. Where the model departs from the
//! curve by more than the points' statistics, the information is deflated
//! by the misfit z² = ln²(y/m)·edf/2 (when above 1): each point's
//! edf·s² by its own, the covariance figure by the median over the term's
//! dominant points. The bounds widen as far as the model misses, and a
//! term is read from where the model describes the curve best. The
//! coefficient c_k is bounded by c_k·ν/χ²_{0.975}(ν) … c_k·ν/χ²_{0.025}(ν);
//! the reported values are their square roots. Last, each term's bounds
//! are widened by how much it moves when the fit starts later, by up to
//! [`START_SENSITIVITY_DECADES`] (the largest change of ln value, added in
//! quadrature to the log half-widths): what is left of an internal filter
//! or of smoothing just above the start biases the terms by about that, and
//! the statistics of the points do not show it.

use super::chi2::chi2_quantile;

/// Points at which a term must be at least half of the model to be
/// reported.
pub const MIN_DOMINANT_POINTS: usize = 2;

/// The factor in τ over which a term must be at least half of the model
/// (from its first such point to its last): an octave.
pub const MIN_DOMINANT_SPAN: f64 = 2.0;

/// The grid of the curve the noise terms are fitted to: ten factors per
/// decade ([`crate::allan::TauGrid::Log`]).
pub const FIT_GRID: u32 = 10;

/// The least information a reported term must have: its own degrees of
/// freedom ν = edf·share² at its best point (ν = 8 bounds the coefficient
/// to about ±50 % at 95 %). Below this the term is a guess from the last,
/// noisiest taus, and is reported as unsupported.
pub const MIN_TERM_DOF: f64 = 8.0;

/// The bias-instability factor √(2 ln 2/π) ≈ 0.664 (IEEE 952 Annex C).
pub fn bias_instability_factor() -> f64 {
    (2.0 * std::f64::consts::LN_2 / std::f64::consts::PI).sqrt()
}

/// One point of an overlapping Allan deviation curve of rate data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// Averaging time, s.
    pub tau_s: f64,
    /// Allan deviation, rate units.
    pub dev: f64,
    /// Equivalent degrees of freedom of the estimate.
    pub edf: f64,
}

/// The noise terms, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TermKind {
    /// Quantisation Q.
    Quantization,
    /// Angle random walk N.
    Arw,
    /// Bias instability B.
    BiasInstability,
    /// Rate random walk K.
    Rrw,
    /// Rate ramp R.
    RateRamp,
}

impl TermKind {
    /// All terms, in the model's order.
    pub const ALL: [TermKind; 5] = [
        TermKind::Quantization,
        TermKind::Arw,
        TermKind::BiasInstability,
        TermKind::Rrw,
        TermKind::RateRamp,
    ];

    /// The basis function f_k(τ) of the Allan variance: σ² = Σ c_k f_k(τ).
    pub fn basis(self, tau: f64) -> f64 {
        match self {
            TermKind::Quantization => 3.0 / (tau * tau),
            TermKind::Arw => 1.0 / tau,
            TermKind::BiasInstability => 2.0 * std::f64::consts::LN_2 / std::f64::consts::PI,
            TermKind::Rrw => tau / 3.0,
            TermKind::RateRamp => tau * tau / 2.0,
        }
    }

    /// The power-law noise type α of the term (S_y(f) ∝ f^α, SP 1065):
    /// quantisation is white phase (2), ARW white rate (0), bias
    /// instability flicker rate (−1), RRW random-walk rate (−2); a rate
    /// ramp is not a power-law noise and is given −2, the nearest type the
    /// EDF formulas cover.
    pub fn alpha(self) -> i32 {
        match self {
            TermKind::Quantization => 2,
            TermKind::Arw => 0,
            TermKind::BiasInstability => -1,
            TermKind::Rrw | TermKind::RateRamp => -2,
        }
    }

    /// The slope of the term on the log-log Allan deviation plot.
    pub fn slope(self) -> &'static str {
        match self {
            TermKind::Quantization => "-1",
            TermKind::Arw => "-1/2",
            TermKind::BiasInstability => "0",
            TermKind::Rrw => "+1/2",
            TermKind::RateRamp => "+1",
        }
    }

    /// The FIT.json key (gyro units).
    pub fn key(self) -> &'static str {
        match self {
            TermKind::Quantization => "quantization_deg",
            TermKind::Arw => "arw_deg_sqrt_h",
            TermKind::BiasInstability => "bias_instability_deg_h",
            TermKind::Rrw => "rrw_deg_h_sqrt_h",
            TermKind::RateRamp => "rate_ramp_deg_h2",
        }
    }

    /// A name for people.
    pub fn name(self) -> &'static str {
        match self {
            TermKind::Quantization => "quantization",
            TermKind::Arw => "angle random walk",
            TermKind::BiasInstability => "bias instability",
            TermKind::Rrw => "rate random walk",
            TermKind::RateRamp => "rate ramp",
        }
    }

    /// Factor from the coefficient in input units (rate unit U, seconds) to
    /// gyro units, given `to_deg_h` (U → °/h): Q U·s → deg, N U·√s → °/√h,
    /// B U → °/h, K U/√s → °/h/√h, R U/s → °/h².
    pub fn to_gyro_units(self, to_deg_h: f64) -> f64 {
        match self {
            TermKind::Quantization => to_deg_h / 3600.0,
            TermKind::Arw => to_deg_h / 60.0,
            TermKind::BiasInstability => to_deg_h,
            TermKind::Rrw => to_deg_h * 60.0,
            TermKind::RateRamp => to_deg_h * 3600.0,
        }
    }
}

/// A fitted term.
#[derive(Debug, Clone, PartialEq)]
pub enum Term {
    /// The curve supports the term.
    Supported {
        /// The coefficient (Q, N, B, K or R), input units.
        value: f64,
        /// Lower 95 % bound.
        lo: f64,
        /// Upper 95 % bound.
        hi: f64,
        /// Taus (s) where the term is at least half of the model.
        dominant_taus_s: Vec<f64>,
    },
    /// It does not.
    Unsupported {
        /// Why.
        reason: String,
    },
}

impl Term {
    /// The value, when supported.
    pub fn value(&self) -> Option<f64> {
        match self {
            Term::Supported { value, .. } => Some(*value),
            Term::Unsupported { .. } => None,
        }
    }
}

/// The five noise terms, in input units (rate unit U and seconds).
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseTerms {
    /// Q, N, B, K, R in [`TermKind::ALL`] order.
    pub terms: [Term; 5],
    /// The fitted coefficients c_k = (Q², N², B², K², R²), whether or not
    /// the term is supported (for the fitted model line).
    pub coefficients: [f64; 5],
    /// How the fit was made.
    pub fit_method: String,
    /// How well the model describes the curve (None without a fit: too
    /// few points).
    pub goodness: Option<Goodness>,
    /// One-line warnings about the fit (points left out, points missed,
    /// no term at all), empty when there is nothing to say.
    pub warnings: Vec<String>,
}

impl NoiseTerms {
    /// No term: every one unsupported for `reason` (no fit could be made),
    /// with a warning that says so.
    pub fn unsupported(reason: String) -> NoiseTerms {
        NoiseTerms {
            terms: std::array::from_fn(|_| Term::Unsupported {
                reason: reason.clone(),
            }),
            coefficients: [0.0; 5],
            fit_method: method(),
            goodness: None,
            warnings: vec![format!("no noise term: {reason}")],
        }
    }

    /// The term of `kind`.
    pub fn term(&self, kind: TermKind) -> &Term {
        &self.terms[kind as usize]
    }

    /// The noise type α of the term with the largest share of the fitted
    /// model at `tau` (None without a fitted term).
    pub fn dominant_alpha(&self, tau: f64) -> Option<i32> {
        TermKind::ALL
            .iter()
            .zip(&self.coefficients)
            .map(|(k, c)| (k, c * k.basis(tau)))
            .filter(|(_, v)| *v > 0.0)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(k, _)| k.alpha())
    }

    /// The fitted model's Allan deviation at `tau` (all fitted terms).
    pub fn model_dev(&self, tau: f64) -> f64 {
        TermKind::ALL
            .iter()
            .zip(&self.coefficients)
            .map(|(k, c)| c * k.basis(tau))
            .sum::<f64>()
            .sqrt()
    }
}

/// Errors of the fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// No usable point.
    #[error("no curve points to fit")]
    Empty,
    /// A point is not finite and positive.
    #[error("curve point at tau {tau_s} s is not usable (dev {dev}, edf {edf}): expected positive finite values")]
    BadPoint {
        /// Its tau.
        tau_s: f64,
        /// Its deviation.
        dev: f64,
        /// Its edf.
        edf: f64,
    },
}

/// Solve the weighted least-squares problem on the terms in `set` (bit k:
/// term k). Returns the coefficients, or None if singular or a coefficient
/// is negative.
fn solve_subset(a: &[[f64; 5]], y: &[f64], w: &[f64], set: u32) -> Option<[f64; 5]> {
    let idx: Vec<usize> = (0..5).filter(|k| set & (1 << k) != 0).collect();
    let p = idx.len();
    let mut m = vec![vec![0.0; p + 1]; p];
    for (i, row) in a.iter().enumerate() {
        for (r, &kr) in idx.iter().enumerate() {
            for (c, &kc) in idx.iter().enumerate() {
                m[r][c] += w[i] * row[kr] * row[kc];
            }
            m[r][p] += w[i] * row[kr] * y[i];
        }
    }
    // Gaussian elimination with partial pivoting (p ≤ 5)
    for col in 0..p {
        let piv = (col..p).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[piv][col].abs() < 1e-300 {
            return None;
        }
        m.swap(col, piv);
        let pivot = m[col].clone();
        for (r, row) in m.iter_mut().enumerate() {
            if r != col {
                let f = row[col] / pivot[col];
                for (v, pv) in row.iter_mut().zip(&pivot).skip(col) {
                    *v -= f * pv;
                }
            }
        }
    }
    let mut out = [0.0; 5];
    for (r, &k) in idx.iter().enumerate() {
        let v = m[r][p] / m[r][r];
        if !(v.is_finite() && v >= 0.0) {
            return None;
        }
        out[k] = v;
    }
    Some(out)
}

/// Non-negative weighted least squares by trying every active set within
/// `allowed` (bit k: term k may be non-zero).
fn nnls(a: &[[f64; 5]], y: &[f64], w: &[f64], allowed: u32) -> [f64; 5] {
    let mut best = ([0.0; 5], f64::INFINITY);
    for set in (1u32..32).filter(|s| s & !allowed == 0) {
        if let Some(c) = solve_subset(a, y, w, set) {
            let cost: f64 = a
                .iter()
                .zip(y)
                .zip(w)
                .map(|((row, &yi), &wi)| {
                    let m: f64 = row.iter().zip(&c).map(|(f, c)| f * c).sum();
                    wi * (yi - m) * (yi - m)
                })
                .sum();
            if cost < best.1 {
                best = (c, cost);
            }
        }
    }
    best.0
}

/// Iteratively reweighted NNLS on the scaled problem: the weight of point
/// i is `wlog[i]/model_i²` (a relative residual (y − m)/m is the log
/// residual to first order).
fn irls(a: &[[f64; 5]], y: &[f64], wlog: &[f64], allowed: u32) -> [f64; 5] {
    let mut model = y.to_vec();
    let mut c = [0.0; 5];
    for _ in 0..30 {
        let w: Vec<f64> = wlog
            .iter()
            .zip(&model)
            .map(|(&wl, &m)| wl / (m.max(1e-300) * m.max(1e-300)))
            .collect();
        let next = nnls(a, y, &w, allowed);
        let new_model: Vec<f64> = a
            .iter()
            .map(|row| row.iter().zip(&next).map(|(f, c)| f * c).sum::<f64>())
            .collect();
        let done = next
            .iter()
            .zip(&c)
            .all(|(x, y)| (x - y).abs() <= 1e-12 * x.abs().max(1e-300));
        c = next;
        if new_model.iter().any(|m| *m <= 0.0) {
            break;
        }
        model = new_model;
        if done {
            break;
        }
    }
    c
}

/// Everything the fit needs to know about one point, computed once.
struct Prepared {
    /// Basis f_k(τ_i), unscaled.
    raw: Vec<[f64; 5]>,
    /// Basis scaled per column (well-conditioned normal equations).
    a: Vec<[f64; 5]>,
    /// Allan variance scaled by `ymax`.
    y: Vec<f64>,
    /// Column scales and the variance scale.
    scale: [f64; 5],
    ymax: f64,
    /// Weight of the log residual: 1/(2/edf + tol²).
    wlog: Vec<f64>,
    /// The range of model variances (unscaled) that describes each point:
    /// its chi-square interval at [`MISS_LEVEL`], widened by the model
    /// tolerance.
    accept: Vec<(f64, f64)>,
}

impl Prepared {
    fn new(curve: &[CurvePoint]) -> Prepared {
        let raw: Vec<[f64; 5]> = curve
            .iter()
            .map(|p| TermKind::ALL.map(|k| k.basis(p.tau_s)))
            .collect();
        let mut scale = [0.0f64; 5];
        for row in &raw {
            for k in 0..5 {
                scale[k] = scale[k].max(row[k]);
            }
        }
        let ymax = curve.iter().map(|p| p.dev * p.dev).fold(0.0, f64::max);
        let a = raw
            .iter()
            .map(|r| std::array::from_fn(|k| r[k] / scale[k]))
            .collect();
        let y = curve.iter().map(|p| p.dev * p.dev / ymax).collect();
        let tol2 = MODEL_TOLERANCE * MODEL_TOLERANCE;
        let wlog = curve.iter().map(|p| 1.0 / (2.0 / p.edf + tol2)).collect();
        let widen = (MISS_Z * MODEL_TOLERANCE).exp();
        let accept = curve
            .iter()
            .map(|p| {
                let v = p.dev * p.dev;
                let q = |pr: f64| chi2_quantile(pr, p.edf).ok().filter(|q| *q > 0.0);
                let hi_q = q(0.5 + MISS_LEVEL / 2.0);
                let lo_q = q(0.5 - MISS_LEVEL / 2.0);
                let lo = hi_q.map_or(0.0, |q| v * p.edf / q) / widen;
                let hi = lo_q.map_or(f64::INFINITY, |q| v * p.edf / q) * widen;
                (lo, hi)
            })
            .collect();
        Prepared {
            raw,
            a,
            y,
            scale,
            ymax,
            wlog,
            accept,
        }
    }

    /// The model variance at point i for coefficients in input units.
    fn model(&self, i: usize, coef: &[f64; 5]) -> f64 {
        (0..5).map(|k| coef[k] * self.raw[i][k]).sum()
    }

    /// Whether the model misses point i.
    fn missed(&self, i: usize, coef: &[f64; 5]) -> bool {
        let m = self.model(i, coef);
        let (lo, hi) = self.accept[i];
        !(m >= lo && m <= hi)
    }

    /// Fit the points `range`: IRLS, then drop the terms that are nowhere
    /// a real part of the model and refit with the rest, until stable.
    fn fit_range(&self, range: std::ops::Range<usize>) -> [f64; 5] {
        let (a, y, w) = (
            &self.a[range.clone()],
            &self.y[range.clone()],
            &self.wlog[range.clone()],
        );
        let mut allowed = 0b11111u32;
        loop {
            let c = irls(a, y, w, allowed);
            let coef: [f64; 5] = std::array::from_fn(|k| c[k] * self.ymax / self.scale[k]);
            let peak = max_shares(&self.raw[range.clone()], &coef);
            let mut next = allowed;
            for (k, p) in peak.iter().enumerate() {
                if allowed & (1 << k) != 0 && *p < DROP_SHARE {
                    next &= !(1 << k);
                }
            }
            if next == allowed || next == 0 {
                return coef;
            }
            allowed = next;
        }
    }
}

/// Relative tolerance of the model on the Allan variance: how closely any
/// sum of the five ideal terms can be expected to describe a real sensor's
/// curve (internal filters, temperature, a flicker floor that is not
/// exactly flat). It bounds each point's weight in the fit — a point known
/// to 0.1 % counts no more than one known to 10 % — so that the points at
/// the shortest τ (the most degrees of freedom, and the least ideal on a
/// real sensor) cannot bend the whole model; and it widens the range in
/// which a point counts as described.
pub const MODEL_TOLERANCE: f64 = 0.1;

/// Confidence level of the interval in which the model must lie for a
/// point to count as described (then widened by [`MODEL_TOLERANCE`]).
pub const MISS_LEVEL: f64 = 0.99;

/// z-score that goes with [`MISS_LEVEL`] (two-sided, normal).
const MISS_Z: f64 = 2.5758293035489;

/// The fit may leave out the curve's shortest τs, up to this many decades
/// above the first, where the model cannot describe them (an internal
/// filter or smoothing flattens the start of the curve, spikes of a few
/// samples make it flat).
pub const MAX_TRIM_DECADES: f64 = 2.0;

/// The bounds of each term are widened by how much it changes when the
/// fit starts later by up to this many decades.
pub const START_SENSITIVITY_DECADES: f64 = 0.5;

/// Fewest points a fit is made on.
pub const MIN_FIT_POINTS: usize = 4;

/// Largest share of a term's dominant points that the model may miss for
/// the term to be reported.
pub const MAX_MISSED_SHARE: f64 = 0.25;

/// A term whose share of the model stays below this at every tau is
/// dropped from the model and the rest refitted.
const DROP_SHARE: f64 = 0.25;

/// How well the reported model describes the curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Goodness {
    /// Σ ln²(curve/model)/(2/edf + tol²) over the fitted points, divided
    /// by (points − fitted terms): about 1 or less when the model follows
    /// the curve within its statistics and [`MODEL_TOLERANCE`]
    /// (neighbouring overlapping points are correlated, so this is a
    /// measure, not a chi-square test).
    pub reduced_chi2: f64,
    /// The model's deviation over the curve's at the fitted point where
    /// they differ most (> 1: the model lies above the curve).
    pub worst_ratio: f64,
    /// The τ of that point, s.
    pub worst_ratio_tau_s: f64,
    /// The fitted range of τ, s.
    pub tau_min_s: f64,
    /// The fitted range of τ, s.
    pub tau_max_s: f64,
    /// Points fitted.
    pub points: usize,
    /// Points at the short end left out of the fit (not described by any
    /// sum of the terms).
    pub excluded_short: usize,
    /// Fitted points whose 99 % interval (widened by the tolerance) the
    /// model misses.
    pub missed: usize,
}

/// The largest share of the model each term has over the points `raw`.
fn max_shares(raw: &[[f64; 5]], coef: &[f64; 5]) -> [f64; 5] {
    let mut peak = [0.0f64; 5];
    for row in raw {
        let m: f64 = (0..5).map(|k| coef[k] * row[k]).sum();
        if m > 0.0 {
            for k in 0..5 {
                peak[k] = peak[k].max(coef[k] * row[k] / m);
            }
        }
    }
    peak
}

/// Diagonal of the weighted least-squares covariance of the coefficients
/// (Fisher information Σ w_i f_i f_iᵀ over the non-zero terms, inverted,
/// with w_i = edf_i/(2m_i²)); None for terms at zero or a singular matrix.
fn covariance_diag(curve: &[CurvePoint], raw: &[[f64; 5]], coef: &[f64; 5]) -> [Option<f64>; 5] {
    let idx: Vec<usize> = (0..5).filter(|&k| coef[k] > 0.0).collect();
    let p = idx.len();
    let mut out = [None; 5];
    if p == 0 {
        return out;
    }
    // scale each column by its coefficient: the information of log c_k
    let mut m = vec![vec![0.0; 2 * p]; p];
    for (i, row) in raw.iter().enumerate() {
        let model: f64 = (0..5).map(|k| coef[k] * row[k]).sum();
        if model <= 0.0 {
            continue;
        }
        let w = curve[i].edf / (2.0 * model * model);
        for (r, &kr) in idx.iter().enumerate() {
            for (c, &kc) in idx.iter().enumerate() {
                m[r][c] += w * row[kr] * coef[kr] * row[kc] * coef[kc];
            }
        }
    }
    for (r, row) in m.iter_mut().enumerate() {
        row[p + r] = 1.0;
    }
    for col in 0..p {
        let Some(piv) = (col..p).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))
        else {
            return out;
        };
        if m[piv][col].abs() < 1e-300 {
            return out;
        }
        m.swap(col, piv);
        let d = m[col][col];
        for v in m[col].iter_mut() {
            *v /= d;
        }
        let pivot = m[col].clone();
        for (r, row) in m.iter_mut().enumerate() {
            if r != col {
                let f = row[col];
                if f != 0.0 {
                    for (v, pv) in row.iter_mut().zip(&pivot) {
                        *v -= f * pv;
                    }
                }
            }
        }
    }
    for (r, &k) in idx.iter().enumerate() {
        let v = m[r][p + r];
        if v.is_finite() && v > 0.0 {
            // variance of c_k = c_k² · var(log c_k)
            out[k] = Some(v * coef[k] * coef[k]);
        }
    }
    out
}

/// Fit the IEEE-952 terms to an overlapping Allan deviation curve of rate
/// data (see the module docs for the method). Values are in input units.
///
/// # Examples
/// ```
/// use fogkit::allan::fit::{fit_noise_terms, CurvePoint, TermKind};
/// // an exact white-noise curve: N = 0.5 U·√s
/// let curve: Vec<CurvePoint> = (0..12)
///     .map(|k| { let t = 2f64.powi(k); CurvePoint { tau_s: t, dev: 0.5 / t.sqrt(), edf: 1000.0 } })
///     .collect();
/// let terms = fit_noise_terms(&curve).unwrap();
/// let n = terms.term(TermKind::Arw).value().unwrap();
/// assert!((n - 0.5).abs() < 1e-9);
/// assert!(terms.term(TermKind::Rrw).value().is_none());
/// let g = terms.goodness.unwrap();
/// assert!(g.reduced_chi2 < 1e-12 && g.missed == 0);
/// ```
pub fn fit_noise_terms(curve: &[CurvePoint]) -> Result<NoiseTerms, FitError> {
    if curve.is_empty() {
        return Err(FitError::Empty);
    }
    for p in curve {
        if !(p.tau_s.is_finite()
            && p.tau_s > 0.0
            && p.dev.is_finite()
            && p.dev > 0.0
            && p.edf.is_finite()
            && p.edf > 0.0)
        {
            return Err(FitError::BadPoint {
                tau_s: p.tau_s,
                dev: p.dev,
                edf: p.edf,
            });
        }
    }
    let n = curve.len();
    if n < MIN_FIT_POINTS {
        let reason = format!(
            "the curve has {n} point{} (at least {MIN_FIT_POINTS} needed for any term): the record is too short",
            if n == 1 { "" } else { "s" }
        );
        return Ok(NoiseTerms::unsupported(reason));
    }
    let prep = Prepared::new(curve);
    // The fitted range starts at the first point from which the model
    // describes every point (the fewest missed, the earliest start on a
    // tie), searched over the first MAX_TRIM_DECADES.
    let trim_limit = curve[0].tau_s * 10f64.powf(MAX_TRIM_DECADES);
    let last_start = (0..n)
        .take_while(|&s| curve[s].tau_s < trim_limit && n - s >= MIN_FIT_POINTS.max(n / 3))
        .last()
        .unwrap_or(0);
    // cost of a start s: each point left out counts as a miss, z_c², and
    // each fitted point its squared log residual in units of its own
    // statistics (edf/2), capped at z_c² (a trimmed least-squares criterion
    // over starts only); the start moves up only where the short end itself
    // is what the model cannot follow, never to dodge a misfit elsewhere
    let zc2 = MISS_Z * MISS_Z;
    let tol2 = MODEL_TOLERANCE * MODEL_TOLERANCE;
    let mut best: Option<(usize, [f64; 5], f64)> = None;
    for s in 0..=last_start {
        if best.as_ref().is_some_and(|b| s as f64 * zc2 >= b.2) {
            break; // cannot beat the best any more
        }
        let coef = prep.fit_range(s..n);
        let cost = s as f64 * zc2
            + (s..n)
                .map(|i| {
                    let r = (curve[i].dev * curve[i].dev / prep.model(i, &coef)).ln();
                    (r * r * curve[i].edf / 2.0).min(zc2)
                })
                .sum::<f64>();
        if best.as_ref().is_none_or(|b| cost < b.2) {
            best = Some((s, coef, cost));
        }
    }
    let (start, coef, _) = best.expect("at least one start");
    let missed = (start..n).filter(|&i| prep.missed(i, &coef)).count();
    let fitted = &curve[start..];
    let raw = &prep.raw[start..];
    let mut terms = assess(fitted, raw, &coef, |i| prep.missed(start + i, &coef));
    // how much each term depends on where the fit starts: refit from the
    // later starts within half a decade and widen the bounds by the largest
    // change (in quadrature on the log scale) — what is left of a filter
    // or of smoothing just above the start biases the terms by about that
    let start_limit = curve[start].tau_s * 10f64.powf(START_SENSITIVITY_DECADES);
    let alternatives: Vec<[f64; 5]> = (start + 1..n)
        .take_while(|&s| curve[s].tau_s <= start_limit && n - s >= MIN_FIT_POINTS.max(n / 3))
        .map(|s| prep.fit_range(s..n))
        .collect();
    for (k, t) in terms.iter_mut().enumerate() {
        if let Term::Supported { value, lo, hi, .. } = t {
            let sys = alternatives
                .iter()
                .filter(|c| c[k] > 0.0)
                .map(|c| 0.5 * (c[k] / coef[k]).ln().abs())
                .fold(0.0, f64::max);
            if sys > 0.0 {
                let widen = |b: f64| {
                    let d = (b / *value).ln();
                    (*value) * (d.signum() * (d * d + sys * sys).sqrt()).exp()
                };
                *lo = widen(*lo);
                if hi.is_finite() {
                    *hi = widen(*hi);
                }
            }
        }
    }

    // goodness over the fitted points
    let p_fit = coef.iter().filter(|c| **c > 0.0).count();
    let mut chi2 = 0.0;
    let mut worst = (1.0f64, fitted[0].tau_s);
    for (i, p) in fitted.iter().enumerate() {
        let m = prep.model(start + i, &coef);
        let r = (p.dev * p.dev / m).ln();
        chi2 += r * r / (2.0 / p.edf + tol2);
        let ratio = (m / (p.dev * p.dev)).sqrt();
        if ratio.ln().abs() > worst.0.ln().abs() {
            worst = (ratio, p.tau_s);
        }
    }
    let goodness = Goodness {
        reduced_chi2: chi2 / (fitted.len().saturating_sub(p_fit).max(1)) as f64,
        worst_ratio: worst.0,
        worst_ratio_tau_s: worst.1,
        tau_min_s: fitted[0].tau_s,
        tau_max_s: fitted[fitted.len() - 1].tau_s,
        points: fitted.len(),
        excluded_short: start,
        missed,
    };
    let mut warnings = Vec::new();
    if start > 0 {
        warnings.push(format!(
            "the curve below tau = {} s does not follow any sum of the IEEE-952 terms ({start} point{} left out of the fit): \
             an internal filter, smoothing or spikes; the terms are fitted from {} s on",
            sig(curve[start].tau_s),
            if start == 1 { "" } else { "s" },
            sig(curve[start].tau_s)
        ));
    }
    if missed > 0 {
        warnings.push(format!(
            "the fitted model misses the curve at {missed} of {} taus (worst: model/curve {} at tau = {} s); \
             terms where it misses are not reported and the bounds are widened",
            fitted.len(),
            sig(worst.0),
            sig(worst.1)
        ));
    }
    Ok(NoiseTerms {
        terms,
        coefficients: coef,
        fit_method: method(),
        goodness: Some(goodness),
        warnings,
    })
}

/// Three significant digits, for messages.
fn sig(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e4 || v.abs() < 1e-3) {
        format!("{v:.2e}")
    } else {
        let d = (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
        format!("{v:.d$}")
    }
}

/// Support and bounds of each term of a fit (coefficients in input units)
/// on the fitted points; `missed(i)` tells whether the model misses point i.
fn assess(
    curve: &[CurvePoint],
    raw: &[[f64; 5]],
    coef: &[f64; 5],
    missed: impl Fn(usize) -> bool,
) -> [Term; 5] {
    let model_at = |i: usize| -> f64 { (0..5).map(|k| coef[k] * raw[i][k]).sum() };
    let cov = covariance_diag(curve, raw, coef);
    std::array::from_fn(|k| {
        let kind = TermKind::ALL[k];
        let shares: Vec<f64> = (0..curve.len())
            .map(|i| {
                let m = model_at(i);
                if m > 0.0 {
                    coef[k] * raw[i][k] / m
                } else {
                    0.0
                }
            })
            .collect();
        let dominant: Vec<usize> = (0..curve.len()).filter(|&i| shares[i] >= 0.5).collect();
        let span = match (dominant.first(), dominant.last()) {
            (Some(&f), Some(&l)) => curve[l].tau_s / curve[f].tau_s,
            _ => 1.0,
        };
        if coef[k] <= 0.0 || dominant.len() < MIN_DOMINANT_POINTS || span < MIN_DOMINANT_SPAN {
            let reason = if coef[k] <= 0.0 {
                format!("the fit gives this term no weight: no region of the curve with slope {} that the other terms do not explain", kind.slope())
            } else {
                format!(
                    "the term is at least half of the model at {} of {} taus, over a factor {} in tau (at least {MIN_DOMINANT_POINTS} taus over a factor {MIN_DOMINANT_SPAN} needed): the record does not reach a region where the slope {} ({}) dominates",
                    dominant.len(),
                    curve.len(),
                    sig(span),
                    kind.slope(),
                    kind.name()
                )
            };
            return Term::Unsupported { reason };
        }
        // the model must describe the curve where the term is claimed
        let misses: Vec<usize> = dominant.iter().copied().filter(|&i| missed(i)).collect();
        if misses.len() as f64 > MAX_MISSED_SHARE * dominant.len() as f64 {
            let w = misses
                .iter()
                .copied()
                .max_by(|&i, &j| {
                    let r = |i: usize| (model_at(i) / (curve[i].dev * curve[i].dev)).ln().abs();
                    r(i).total_cmp(&r(j))
                })
                .expect("misses");
            return Term::Unsupported {
                reason: format!(
                    "the fitted model misses the curve where the {} (slope {}) would dominate: at {} of {} taus (model/curve {} at tau = {} s)",
                    kind.name(),
                    kind.slope(),
                    misses.len(),
                    dominant.len(),
                    sig((model_at(w) / (curve[w].dev * curve[w].dev)).sqrt()),
                    sig(curve[w].tau_s)
                ),
            };
        }
        // each point's misfit in units of its own variance: where the model
        // departs from the curve by more than the point's statistics, the
        // point tells less about the term than its EDF says
        let misfit: Vec<f64> = dominant
            .iter()
            .map(|&i| {
                let r = (curve[i].dev * curve[i].dev / model_at(i)).ln();
                (r * r * curve[i].edf / 2.0).max(1.0)
            })
            .collect();
        // the point with the most information about this term
        let nu_point = dominant
            .iter()
            .zip(&misfit)
            .map(|(&i, z2)| curve[i].edf * shares[i] * shares[i] / z2)
            .fold(0.0, f64::max);
        // the fit's own variance of c_k, which carries the trade-off with
        // overlapping terms; its dominant points counted as one (they are
        // correlated), and deflated by their median misfit
        let mut sorted = misfit.clone();
        sorted.sort_by(f64::total_cmp);
        let median_misfit = sorted[sorted.len() / 2];
        let nu_fit = cov[k].map_or(f64::INFINITY, |v| {
            2.0 * coef[k] * coef[k] / (v * dominant.len() as f64) / median_misfit
        });
        let nu = nu_point.min(nu_fit);
        if nu < MIN_TERM_DOF {
            return Term::Unsupported {
                reason: format!(
                    "the {} region (slope {}) holds only {nu:.1} degrees of freedom (at least {MIN_TERM_DOF} needed): the record is too short to estimate it",
                    kind.name(),
                    kind.slope()
                ),
            };
        }
        let (lo, hi) = match (chi2_quantile(0.975, nu), chi2_quantile(0.025, nu)) {
            (Ok(q_hi), Ok(q_lo)) => ((coef[k] * nu / q_hi).sqrt(), (coef[k] * nu / q_lo).sqrt()),
            _ => (0.0, f64::INFINITY),
        };
        Term::Supported {
            value: coef[k].sqrt(),
            lo,
            hi,
            dominant_taus_s: dominant.iter().map(|&i| curve[i].tau_s).collect(),
        }
    })
}

fn method() -> String {
    format!(
        "IEEE Std 952-1997 Annex C model sigma^2(tau) = 3Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2 \
         (bias-instability floor 0.664 B, 0.664 = sqrt(2 ln2/pi)), fitted to the overlapping Allan variance curve by \
         iteratively reweighted non-negative least squares of the log residuals, each point weighted 1/(2/edf + {MODEL_TOLERANCE}^2) \
         (its chi-square variance, bounded by a model tolerance of {MODEL_TOLERANCE} so that no decade outweighs the others); \
         the shortest taus (at most {MAX_TRIM_DECADES} decades) are left out where no sum of the terms describes them; \
         a point is described when the model lies in its {MISS_LEVEL} chi-square interval widened by the tolerance; \
         a term is reported where it is at least half of the model at {MIN_DOMINANT_POINTS} or more taus over a factor {MIN_DOMINANT_SPAN} in tau, \
         the model describes at least {} % of those points, and it has at least {MIN_TERM_DOF} degrees of freedom of its own; \
         95 % bounds from chi-square with the term's own degrees of freedom: the smaller of edf*share^2/max(1, z^2) at its most informative point \
         (z^2 = ln^2(curve/model)*edf/2, the misfit in units of the point's own variance) and \
         2c^2/(var(c)*D)/median(max(1, z^2)) from the fit's covariance with its D dominant points counted as one (overlapping estimates are correlated); \
         terms that are nowhere a quarter of the model are dropped and the rest refitted; \
         last, the bounds are widened (in quadrature, log scale) by the largest change of each term when the fit starts up to {START_SENSITIVITY_DECADES} decade later",
        100.0 * (1.0 - MAX_MISSED_SHARE)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(c: [f64; 5], taus: &[f64], edf: f64) -> Vec<CurvePoint> {
        taus.iter()
            .map(|&t| {
                let v: f64 = TermKind::ALL
                    .iter()
                    .zip(&c)
                    .map(|(k, c)| c * k.basis(t))
                    .sum();
                CurvePoint {
                    tau_s: t,
                    dev: v.sqrt(),
                    edf,
                }
            })
            .collect()
    }

    fn octaves(n: i32) -> Vec<f64> {
        (0..n).map(|k| 0.01 * 2f64.powi(k)).collect()
    }

    #[test]
    fn exact_model_is_recovered() {
        // Q, N, B, K, R chosen so each dominates somewhere on 0.01 s … 8.6e7 s
        let truth = [0.01f64, 0.05, 0.01, 5e-5, 1e-8];
        let c = truth.map(|v| v * v);
        let t = fit_noise_terms(&curve(c, &octaves(34), 1e4)).unwrap();
        for (k, kind) in TermKind::ALL.iter().enumerate() {
            let v = t
                .term(*kind)
                .value()
                .unwrap_or_else(|| panic!("{kind:?} unsupported: {:?}", t.term(*kind)));
            assert!(
                (v - truth[k]).abs() <= 1e-6 * truth[k],
                "{kind:?}: {v} vs {}",
                truth[k]
            );
            if let Term::Supported { lo, hi, .. } = t.term(*kind) {
                assert!(*lo < v && v < *hi);
            }
        }
    }

    #[test]
    fn white_only_supports_only_arw() {
        let t = fit_noise_terms(&curve([0.0, 0.04, 0.0, 0.0, 0.0], &octaves(16), 500.0)).unwrap();
        assert!((t.term(TermKind::Arw).value().unwrap() - 0.2).abs() < 1e-9);
        for k in [
            TermKind::Quantization,
            TermKind::BiasInstability,
            TermKind::Rrw,
            TermKind::RateRamp,
        ] {
            match t.term(k) {
                Term::Unsupported { reason } => assert!(!reason.is_empty()),
                s => panic!("{k:?} should be unsupported: {s:?}"),
            }
        }
    }

    #[test]
    fn unreached_region_is_unsupported() {
        // RRW that only reaches a third of the model at the last tau
        let taus = octaves(10); // up to 5.12 s
        let n2 = 0.01f64;
        let k2 = 0.3 * n2 / (5.12 * 5.12 / 3.0);
        let t = fit_noise_terms(&curve([0.0, n2, 0.0, k2, 0.0], &taus, 1e3)).unwrap();
        assert!(t.term(TermKind::Arw).value().is_some());
        assert!(
            matches!(t.term(TermKind::Rrw), Term::Unsupported { .. }),
            "{:?}",
            t.term(TermKind::Rrw)
        );
    }

    #[test]
    fn bad_points_are_errors() {
        assert_eq!(fit_noise_terms(&[]), Err(FitError::Empty));
        let p = CurvePoint {
            tau_s: 1.0,
            dev: f64::NAN,
            edf: 3.0,
        };
        assert!(matches!(
            fit_noise_terms(&[p]),
            Err(FitError::BadPoint { .. })
        ));
    }

    #[test]
    fn unit_conversions() {
        // N = 1 (°/h)·√s is 1/60 °/√h; K = 1 (°/h)/√s is 60 °/h/√h
        assert_eq!(TermKind::Arw.to_gyro_units(1.0), 1.0 / 60.0);
        assert_eq!(TermKind::Rrw.to_gyro_units(1.0), 60.0);
        assert!((bias_instability_factor() - 0.664).abs() < 5e-4);
    }

    fn log10_grid(t0: f64, decades: f64) -> Vec<f64> {
        let n = (decades * 10.0) as i32;
        (0..=n).map(|k| t0 * 10f64.powf(k as f64 / 10.0)).collect()
    }

    #[test]
    fn flattened_start_is_left_out_and_does_not_become_bias_instability() {
        // N + B, 0.01 s … 1000 s; the first decade pulled down as by an
        // internal averaging filter (the deviation at 0.01 s at 45 % of the
        // white line, rejoining it by 0.1 s)
        let c = [0.0, 0.04, 0.01, 0.0, 0.0];
        let mut pts = curve(c, &log10_grid(0.01, 5.0), 1e5);
        for p in pts.iter_mut() {
            let x = (p.tau_s / 0.01).log10(); // 0 … 1 over the first decade
            if x < 1.0 {
                p.dev *= 0.45 + 0.55 * x;
            }
        }
        for p in pts.iter_mut() {
            p.edf = (1e5 / p.tau_s).clamp(5.0, 1e5);
        }
        let t = fit_noise_terms(&pts).unwrap();
        let g = t.goodness.clone().unwrap();
        assert!(g.excluded_short >= 5, "{g:?}");
        assert!(g.tau_min_s <= 0.11, "{g:?}");
        assert_eq!(g.missed, 0, "{g:?}");
        let n = t.term(TermKind::Arw).value().unwrap();
        let b = t.term(TermKind::BiasInstability).value().unwrap();
        assert!((n / 0.2 - 1.0).abs() < 0.01, "N {n}");
        assert!((b / 0.1 - 1.0).abs() < 0.05, "B {b}");
        assert!(
            t.warnings.iter().any(|w| w.contains("left out")),
            "{:?}",
            t.warnings
        );
    }

    #[test]
    fn the_old_weights_would_have_spent_b_on_the_first_decade() {
        // the same curve fitted without trimming and with edf weights only
        // (what the fit did before): B far from the truth; the new fit keeps
        // it within 5 % (previous test). This pins why both parts are there.
        let c = [0.0, 0.04, 0.01, 0.0, 0.0];
        let mut pts = curve(c, &log10_grid(0.01, 5.0), 1e5);
        for p in pts.iter_mut() {
            let x = (p.tau_s / 0.01).log10();
            if x < 1.0 {
                p.dev *= 0.45 + 0.55 * x;
            }
            p.edf = (1e5 / p.tau_s).clamp(5.0, 1e5);
        }
        let prep = Prepared::new(&pts);
        let w: Vec<f64> = pts.iter().map(|p| p.edf / 2.0).collect();
        let cs = irls(&prep.a, &prep.y, &w, 0b11111);
        let b_old = (cs[2] * prep.ymax / prep.scale[2]).sqrt();
        assert!((b_old / 0.1 - 1.0).abs() > 0.25, "old B {b_old}");
    }

    #[test]
    fn a_region_the_model_misses_is_not_supported() {
        // ARW, then a hump the terms cannot follow where B would dominate:
        // a periodic disturbance (here a sine-like bump) at 3–30 s
        let c = [0.0, 0.04, 0.01, 0.0, 0.0];
        let mut pts = curve(c, &log10_grid(0.01, 4.0), 1e4);
        for p in pts.iter_mut() {
            let x = (p.tau_s / 3.0).log10(); // 0 … 1 over 3–30 s
            if (0.0..=1.0).contains(&x) {
                p.dev *= 1.0 + 2.0 * (std::f64::consts::PI * x).sin();
            }
        }
        let t = fit_noise_terms(&pts).unwrap();
        let g = t.goodness.clone().unwrap();
        assert!(
            g.missed > 0 && g.worst_ratio.ln().abs() > 1.25f64.ln(),
            "{g:?}"
        );
        assert_eq!(
            g.excluded_short, 0,
            "the misfit is not at the short end: {g:?}"
        );
        assert!(
            t.warnings.iter().any(|w| w.contains("misses")),
            "{:?}",
            t.warnings
        );
        // whatever the fit gives B (or RRW for the rising side), no term is
        // reported over a region where the model misses a quarter of its
        // points
        for k in TermKind::ALL {
            if let Term::Supported {
                dominant_taus_s, ..
            } = t.term(k)
            {
                let missed = dominant_taus_s
                    .iter()
                    .filter(|tau| {
                        let i = pts.iter().position(|p| p.tau_s == **tau).unwrap();
                        let m = t.model_dev(pts[i].tau_s);
                        (m / pts[i].dev - 1.0).abs() > 0.5
                    })
                    .count();
                assert!(
                    (missed as f64) <= MAX_MISSED_SHARE * dominant_taus_s.len() as f64,
                    "{k:?} supported over a missed region: {:?}",
                    t.term(k)
                );
            }
        }
    }

    #[test]
    fn bounds_widen_when_the_model_misfits() {
        // N + B; a 4 % ripple on the deviation is far beyond what points of
        // 10⁴ degrees of freedom allow (0.7 %), within the tolerance
        let c = [0.0, 0.04, 0.01, 0.0, 0.0];
        let taus = log10_grid(0.01, 5.0);
        let clean = curve(c, &taus, 1e4);
        let mut wavy = clean.clone();
        for (i, p) in wavy.iter_mut().enumerate() {
            p.dev *= 1.0 + 0.04 * if i % 2 == 0 { 1.0 } else { -1.0 };
        }
        let width = |pts: &[CurvePoint]| match fit_noise_terms(pts)
            .unwrap()
            .term(TermKind::BiasInstability)
        {
            Term::Supported { lo, hi, .. } => hi / lo,
            t => panic!("{t:?}"),
        };
        assert!(
            width(&wavy).ln() > 3.0 * width(&clean).ln(),
            "{} vs {}",
            width(&wavy),
            width(&clean)
        );
    }

    #[test]
    fn too_few_points_give_no_term_with_reasons() {
        let t =
            fit_noise_terms(&curve([0.0, 0.04, 0.0, 0.0, 0.0], &[1.0, 2.0, 4.0], 50.0)).unwrap();
        assert!(t.goodness.is_none());
        for k in TermKind::ALL {
            match t.term(k) {
                Term::Unsupported { reason } => assert!(reason.contains("3 points"), "{reason}"),
                s => panic!("{s:?}"),
            }
        }
        assert_eq!(t.warnings.len(), 1);
    }

    #[test]
    fn dominant_alpha_follows_the_model() {
        let t = fit_noise_terms(&curve(
            [0.0, 0.04, 1e-4, 1e-7, 0.0],
            &log10_grid(0.01, 6.0),
            1e4,
        ))
        .unwrap();
        assert_eq!(t.dominant_alpha(0.01), Some(0));
        assert_eq!(t.dominant_alpha(1000.0), Some(-1));
        assert_eq!(t.dominant_alpha(1e6), Some(-2));
    }
}
