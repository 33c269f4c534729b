//! The error budget of a gyro north-finder: the heading error each error
//! source causes, from the paper's eq. 2, for the estimator of each
//! multi-position method (`fogkit budget`).
//!
//! # Model and estimators
//!
//! Everything is in one unit system: rates in °/h, angles in degrees at the
//! boundary (radians inside). The output at turntable angle θ (CLI.md's
//! convention, θ clockwise like a heading) is (eq. 1)
//!
//! ω(θ) = ω0 + D·Ω·cos(φ + θ),  Ω = ω_ie·cos L,
//!
//! with the scale factor D normalised to 1 (the rate already in °/h), so
//! δD/D is the relative scale-factor error (ppm · 10⁻⁶). Eq. 2 is its first
//! variation, δω = δω0 + δD·Ω·cos(φ+θ) − D·ω_ie·sin L·cos(φ+θ)·δL −
//! D·Ω·sin(φ+θ)·δφ (+ δω_d). Each method's estimator and the first-order
//! heading error of each source through it (magnitudes are reported):
//!
//! * **two** (θ = 0, 180°): Δ = ω(0) − ω(180) = 2·D·Ω·cos φ, and
//!   cos φ = Δ/(2·D·ω_ie·cos L) with the assumed D and L.
//!   - constant bias δω0: cancels in Δ → 0;
//!   - scale factor: Δ is (1 + δD/D) times larger, −sin φ·δφ = (δD/D)·cos φ,
//!     so |δφ| = |(δD/D)·cot φ|;
//!   - latitude (the true latitude is L, the assumed L + δL):
//!     cos L/cos(L+δL) ≈ 1 + tan L·δL, so δφ = −tan L·cot φ·δL,
//!     |δφ| = |tan L·cot φ|·δL;
//!   - disturbance δω_d (an extra rate during one of the two dwells: a bias
//!     step, base motion): δΔ = δω_d, so |δφ| = δω_d/(2·Ω·|sin φ|);
//!   - noise (independent position means of σ σ_mean): σ_Δ = √2·σ_mean, so
//!     σ_φ = σ_mean/(√2·Ω·|sin φ|).
//!
//!   The estimator cannot tell φ from −φ, and at sin φ = 0 (heading 0° or
//!   180°, where cos φ is stationary) the first-order errors of scale
//!   factor, latitude, disturbance and noise are unbounded: reported as
//!   [`f64::INFINITY`] (the CLI prints null / "unbounded"), never NaN. An
//!   error source that is zero contributes exactly 0 at any heading.
//!   sin and cos are taken of the heading in degrees with exact values at
//!   multiples of 90° ([`sin_cos_deg`]), so 180° is singular, not 10¹⁶.
//! * **four** (θ = 0, 90, 180, 270°): X = ω(0) − ω(180) = 2·D·Ω·cos φ,
//!   Y = ω(270) − ω(90) = 2·D·Ω·sin φ, φ = atan2(Y, X).
//!   - bias, scale factor and latitude: X and Y shift or scale alike → 0;
//!   - disturbance δω_d at one position: δφ = (X·δY − Y·δX)/(X² + Y²); at
//!     θ = 0 (δX = δω_d) δφ = −sin φ·δω_d/(2·Ω), at θ = 90° (δY = −δω_d)
//!     δφ = −cos φ·δω_d/(2·Ω), at 180° and 270° the same with the sign
//!     changed. Reported: the worst position,
//!     |δφ| = max(|sin φ|, |cos φ|)·δω_d/(2·Ω), between δω_d/(2√2·Ω)
//!     (φ = 45°) and δω_d/(2·Ω) (φ a multiple of 90°);
//!   - noise: σ_X = σ_Y = √2·σ_mean, independent, so
//!     σ_φ = σ_X/|(X, Y)| = σ_mean/(√2·Ω) at every heading.
//! * **multi** (N ≥ 3 equally spaced positions θ_k = 360°·k/N): the least
//!   squares fit of b + a·cos θ + c·sin θ, a = (2/N)·Σ ω_k·cos θ_k =
//!   D·Ω·cos φ, c = (2/N)·Σ ω_k·sin θ_k = −D·Ω·sin φ, φ = atan2(−c, a)
//!   (four is N = 4).
//!   - bias (Σ cos θ_k = Σ sin θ_k = 0), scale factor and latitude
//!     (a and c scale alike) → 0;
//!   - disturbance δω_d at position k: δa = (2/N)·δω_d·cos θ_k,
//!     δc = (2/N)·δω_d·sin θ_k, δφ = (c·δa − a·δc)/Ω² =
//!     −(2·δω_d/(N·Ω))·sin(φ + θ_k); reported: the worst position,
//!     |δφ| = (2·δω_d/(N·Ω))·max_k |sin(φ + θ_k)|;
//!   - noise: σ_a = σ_c = √(2/N)·σ_mean, independent (Σ cos² θ_k =
//!     Σ sin² θ_k = N/2, Σ cos θ_k·sin θ_k = 0 for N ≥ 3), so
//!     σ_φ = √(2/N)·σ_mean/Ω.
//!
//! The root-sum-square of the contributions ([`Contributions::rss_deg`])
//! adds the deterministic errors and the 1σ noise in quadrature, as a
//! budget does; it is unbounded when any contribution is.
//!
//! # Noise of a position mean against dwell
//!
//! The estimators use differences of position means, and the Allan variance
//! at τ = T is by definition half the expected squared difference of two
//! adjacent T-second means: σ²_A(T) = ½·E[(ȳ₂ − ȳ₁)²]. So the σ of a
//! position mean, in the sense the formulas above use (independent means
//! whose difference has variance 2·σ²_mean), is taken as the Allan
//! deviation of the IEEE 952 model (Annex C) at the dwell T:
//!
//! σ²_mean(T) = 3Q²/T² + N²/T + (2 ln 2/π)·B² + K²·T/3 + R²·T²/2,
//!
//! T in hours, Q in °, N in °/√h, B in °/h, K in °/h/√h, R in °/h²
//! ([`NoiseModel::sigma_mean_deg_h`]). For white rate noise this is exact
//! (N/√T is the σ of a T-mean); for bias instability, rate random walk and
//! ramp it is the adjacent-dwell approximation: positions that are not
//! adjacent in time (0° and 180° of a 0/90/180/270 sequence) and the time
//! spent turning make the real difference of those terms somewhat larger.
//! The dwell curve ([`dwell_grid`], 21 log-spaced dwells from 30 s to
//! 3600 s) gives σ_φ(T), and the **best dwell** ([`best_dwell_s`]) is the
//! shortest dwell on the grid whose σ_φ is within 5 % of the grid's
//! minimum: beyond it, a longer dwell buys less than 5 %, since bias
//! instability (flat) and rate random walk (rising) stop the 1/√T gain of
//! angle random walk. When σ_φ still falls at 3600 s the best dwell is
//! near the grid's end, and [`best_dwell_s`] says so.

use std::f64::consts::PI;

use crate::units::EARTH_RATE_DEG_H;

/// The largest |latitude| a budget accepts, degrees (near the poles the
/// horizontal Earth rate vanishes and the heading is undefined).
pub const MAX_LAT_DEG: f64 = 89.0;

/// The first and last dwells of [`dwell_grid`], seconds.
pub const DWELL_RANGE_S: (f64, f64) = (30.0, 3600.0);

/// Points of [`dwell_grid`].
pub const DWELL_POINTS: usize = 21;

/// The best dwell is the shortest whose σ_φ is within this share of the
/// minimum ([`best_dwell_s`]).
pub const BEST_DWELL_TOLERANCE: f64 = 0.05;

/// A north-finding method and its positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Two positions, θ = 0 and 180°.
    Two,
    /// Four positions, θ = 0, 90, 180 and 270°.
    Four,
    /// `positions` (≥ 3) equally spaced positions, least-squares fit.
    Multi {
        /// Number of positions N.
        positions: usize,
    },
}

impl Method {
    /// The method's name in CLI.md (`two`, `four`, `multi`).
    pub fn name(&self) -> &'static str {
        match self {
            Method::Two => "two",
            Method::Four => "four",
            Method::Multi { .. } => "multi",
        }
    }

    /// Number of positions.
    pub fn positions(&self) -> usize {
        match *self {
            Method::Two => 2,
            Method::Four => 4,
            Method::Multi { positions } => positions,
        }
    }
}

/// What is wrong with a budget's inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BudgetError {
    /// Latitude not finite or beyond ±[`MAX_LAT_DEG`].
    #[error("latitude must be within ±89°, got {0}")]
    Latitude(f64),
    /// Heading not finite.
    #[error("heading must be a finite angle in degrees, got {0}")]
    Heading(f64),
    /// An error magnitude that is negative or not finite.
    #[error("{name} must be finite and non-negative, got {value}")]
    Negative {
        /// Which error.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// Multi-position with fewer than three positions.
    #[error("multi-position needs at least 3 positions, got {0}")]
    Positions(usize),
    /// A dwell that is not finite and positive.
    #[error("dwell must be finite and positive seconds, got {0}")]
    Dwell(f64),
    /// A noise term that is negative or not finite.
    #[error("noise term {name} must be finite and non-negative, got {value}")]
    NoiseTerm {
        /// The FIT.json key.
        name: &'static str,
        /// The value.
        value: f64,
    },
}

/// The configuration a budget is for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setup {
    /// The method.
    pub method: Method,
    /// Heading φ of the position-0 sensitive axis from north, degrees.
    pub heading_deg: f64,
    /// Latitude L, degrees.
    pub lat_deg: f64,
}

impl Setup {
    /// Check the setup (latitude within ±89°, heading finite, N ≥ 3).
    pub fn validate(&self) -> Result<(), BudgetError> {
        if !(self.lat_deg.is_finite() && self.lat_deg.abs() <= MAX_LAT_DEG) {
            return Err(BudgetError::Latitude(self.lat_deg));
        }
        if !self.heading_deg.is_finite() {
            return Err(BudgetError::Heading(self.heading_deg));
        }
        if let Method::Multi { positions } = self.method {
            if positions < 3 {
                return Err(BudgetError::Positions(positions));
            }
        }
        Ok(())
    }

    /// The horizontal Earth rate Ω = ω_ie·cos L, °/h.
    pub fn horizontal_rate_deg_h(&self) -> f64 {
        EARTH_RATE_DEG_H * sin_cos_deg(self.lat_deg).1
    }
}

/// The error sources, as magnitudes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Errors {
    /// Constant bias error δω0, °/h.
    pub bias_deg_h: f64,
    /// Scale-factor error δD/D, ppm.
    pub scale_ppm: f64,
    /// Latitude error δL, degrees.
    pub lat_deg: f64,
    /// Disturbance δω_d during one position's dwell, °/h.
    pub disturbance_deg_h: f64,
}

impl Errors {
    /// Check that every magnitude is finite and non-negative.
    pub fn validate(&self) -> Result<(), BudgetError> {
        for (name, value) in [
            ("bias error", self.bias_deg_h),
            ("scale-factor error", self.scale_ppm),
            ("latitude error", self.lat_deg),
            ("disturbance", self.disturbance_deg_h),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(BudgetError::Negative { name, value });
            }
        }
        Ok(())
    }
}

/// The heading error of each source, degrees (magnitudes; 0 where the
/// method cancels the source, [`f64::INFINITY`] where the first-order
/// error is unbounded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contributions {
    /// Constant bias.
    pub bias: f64,
    /// Scale factor.
    pub scale_factor: f64,
    /// Latitude.
    pub latitude: f64,
    /// Disturbance at one position (the worst one).
    pub disturbance: f64,
    /// Noise, 1σ (0 without a noise model).
    pub noise: f64,
}

impl Contributions {
    /// The root-sum-square, degrees (infinite when any contribution is).
    pub fn rss_deg(&self) -> f64 {
        let all = [
            self.bias,
            self.scale_factor,
            self.latitude,
            self.disturbance,
            self.noise,
        ];
        if all.iter().any(|v| v.is_infinite()) {
            return f64::INFINITY;
        }
        all.iter().map(|v| v * v).sum::<f64>().sqrt()
    }
}

/// sin and cos of an angle in degrees, exact (0, ±1) at multiples of 90°.
///
/// # Examples
/// ```
/// use fogkit::budget::sin_cos_deg;
/// assert_eq!(sin_cos_deg(180.0), (0.0, -1.0));
/// assert_eq!(sin_cos_deg(-90.0), (-1.0, 0.0));
/// ```
pub fn sin_cos_deg(x: f64) -> (f64, f64) {
    let r = x.rem_euclid(360.0);
    if r == 0.0 {
        (0.0, 1.0)
    } else if r == 90.0 {
        (1.0, 0.0)
    } else if r == 180.0 {
        (0.0, -1.0)
    } else if r == 270.0 {
        (-1.0, 0.0)
    } else {
        r.to_radians().sin_cos()
    }
}

/// `error · factor`, exactly 0 when the error is 0 (also where the factor
/// is infinite), infinite where the factor is and the error is not.
fn times(error: f64, factor: f64) -> f64 {
    if error == 0.0 {
        0.0
    } else {
        error * factor
    }
}

/// `1/|x|`, infinite at 0.
fn inv_abs(x: f64) -> f64 {
    if x == 0.0 {
        f64::INFINITY
    } else {
        1.0 / x.abs()
    }
}

/// The heading error of each deterministic source (eq. 2 through the
/// method's estimator, see the module doc), degrees; `noise` is 0 (see
/// [`noise_sigma_deg`]).
///
/// # Examples
/// ```
/// use fogkit::budget::{contributions, Errors, Method, Setup};
/// // two-position at heading 45°, latitude 45°: |δφ| = tan L·cot φ·δL = δL
/// let s = Setup { method: Method::Two, heading_deg: 45.0, lat_deg: 45.0 };
/// let e = Errors { lat_deg: 0.01, ..Errors::default() };
/// let c = contributions(&s, &e).unwrap();
/// assert!((c.latitude - 0.01).abs() < 1e-12);
/// assert_eq!(c.bias, 0.0);
/// ```
pub fn contributions(setup: &Setup, errors: &Errors) -> Result<Contributions, BudgetError> {
    setup.validate()?;
    errors.validate()?;
    let omega = setup.horizontal_rate_deg_h();
    let (s, c) = sin_cos_deg(setup.heading_deg);
    let deg = 180.0 / PI;
    let mut out = Contributions {
        bias: 0.0,
        scale_factor: 0.0,
        latitude: 0.0,
        disturbance: 0.0,
        noise: 0.0,
    };
    match setup.method {
        Method::Two => {
            let cot = c.abs() * inv_abs(s);
            let (sl, cl) = sin_cos_deg(setup.lat_deg);
            let tan_l = sl.abs() / cl;
            out.scale_factor = times(errors.scale_ppm * 1e-6, cot) * deg;
            // δL in degrees in, δφ in degrees out: the radians cancel
            out.latitude = times(errors.lat_deg, tan_l * cot);
            out.disturbance = times(errors.disturbance_deg_h, inv_abs(s) / (2.0 * omega)) * deg;
        }
        Method::Four | Method::Multi { .. } => {
            let n = setup.method.positions();
            let worst = (0..n)
                .map(|k| {
                    let theta = 360.0 * k as f64 / n as f64;
                    sin_cos_deg(setup.heading_deg + theta).0.abs()
                })
                .fold(0.0, f64::max);
            out.disturbance =
                times(errors.disturbance_deg_h, 2.0 * worst / (n as f64 * omega)) * deg;
        }
    }
    Ok(out)
}

/// σ_φ / σ_mean·Ω for the method at the heading (dimensionless; infinite
/// for two-position at sin φ = 0): 1/(√2·|sin φ|), 1/√2, √(2/N).
pub fn noise_factor(setup: &Setup) -> f64 {
    match setup.method {
        Method::Two => inv_abs(sin_cos_deg(setup.heading_deg).0) / 2f64.sqrt(),
        Method::Four => 1.0 / 2f64.sqrt(),
        Method::Multi { positions } => (2.0 / positions as f64).sqrt(),
    }
}

/// The heading σ, degrees, from the σ of one position mean, °/h (see the
/// module doc for each method).
///
/// # Examples
/// ```
/// use fogkit::budget::{noise_sigma_deg, Method, Setup};
/// use fogkit::units::EARTH_RATE_DEG_H;
/// let s = Setup { method: Method::Four, heading_deg: 10.0, lat_deg: 60.0 };
/// // four: σ_mean/(√2·ω_ie·cos L); cos 60° = 1/2
/// let sigma = noise_sigma_deg(&s, 0.01).unwrap();
/// let expect = (0.01 / (2f64.sqrt() * EARTH_RATE_DEG_H * 0.5)).to_degrees();
/// assert!((sigma - expect).abs() < 1e-12 * expect);
/// ```
pub fn noise_sigma_deg(setup: &Setup, sigma_mean_deg_h: f64) -> Result<f64, BudgetError> {
    setup.validate()?;
    if !(sigma_mean_deg_h.is_finite() && sigma_mean_deg_h >= 0.0) {
        return Err(BudgetError::NoiseTerm {
            name: "sigma_mean",
            value: sigma_mean_deg_h,
        });
    }
    Ok(times(
        sigma_mean_deg_h,
        noise_factor(setup) / setup.horizontal_rate_deg_h(),
    )
    .to_degrees())
}

/// The IEEE 952 noise terms of a gyro, in gyro units (FIT.json's keys);
/// a missing term is 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoiseModel {
    /// Quantisation noise Q, degrees (`quantization_deg`).
    pub quantization_deg: f64,
    /// Angle random walk N, °/√h (`arw_deg_sqrt_h`).
    pub arw_deg_sqrt_h: f64,
    /// Bias instability B, °/h (`bias_instability_deg_h`).
    pub bias_instability_deg_h: f64,
    /// Rate random walk K, °/h/√h (`rrw_deg_h_sqrt_h`).
    pub rrw_deg_h_sqrt_h: f64,
    /// Rate ramp R, °/h² (`rate_ramp_deg_h2`).
    pub rate_ramp_deg_h2: f64,
}

impl NoiseModel {
    /// Check that every term is finite and non-negative.
    pub fn validate(&self) -> Result<(), BudgetError> {
        for (name, value) in [
            ("quantization_deg", self.quantization_deg),
            ("arw_deg_sqrt_h", self.arw_deg_sqrt_h),
            ("bias_instability_deg_h", self.bias_instability_deg_h),
            ("rrw_deg_h_sqrt_h", self.rrw_deg_h_sqrt_h),
            ("rate_ramp_deg_h2", self.rate_ramp_deg_h2),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(BudgetError::NoiseTerm { name, value });
            }
        }
        Ok(())
    }

    /// σ of a position mean of a `dwell_s`-second dwell, °/h: the Allan
    /// deviation of the IEEE 952 model at τ = T (module doc),
    /// √(3Q²/T² + N²/T + (2 ln 2/π)·B² + K²·T/3 + R²·T²/2), T in hours.
    ///
    /// # Examples
    /// ```
    /// use fogkit::budget::NoiseModel;
    /// // ARW 0.06 °/√h over 1 h: 0.06 °/h
    /// let m = NoiseModel { arw_deg_sqrt_h: 0.06, ..NoiseModel::default() };
    /// assert!((m.sigma_mean_deg_h(3600.0).unwrap() - 0.06).abs() < 1e-15);
    /// ```
    pub fn sigma_mean_deg_h(&self, dwell_s: f64) -> Result<f64, BudgetError> {
        self.validate()?;
        if !(dwell_s.is_finite() && dwell_s > 0.0) {
            return Err(BudgetError::Dwell(dwell_s));
        }
        // the fit's own model (IEEE 952 Annex C, `TermKind::basis`, τ in s)
        // with the coefficients in °/h units (`to_gyro_units(1)` is the
        // factor from a coefficient in °/h·s^k to its gyro unit)
        use crate::allan::fit::TermKind;
        let values = [
            self.quantization_deg,
            self.arw_deg_sqrt_h,
            self.bias_instability_deg_h,
            self.rrw_deg_h_sqrt_h,
            self.rate_ramp_deg_h2,
        ];
        let var: f64 = TermKind::ALL
            .iter()
            .zip(values)
            .map(|(k, v)| {
                let c = v / k.to_gyro_units(1.0);
                c * c * k.basis(dwell_s)
            })
            .sum();
        Ok(var.sqrt())
    }
}

/// The dwells of the σ-against-dwell curve, seconds: [`DWELL_POINTS`]
/// log-spaced from 30 s to 3600 s, both ends exact.
pub fn dwell_grid() -> Vec<f64> {
    let (a, b) = DWELL_RANGE_S;
    let m = (DWELL_POINTS - 1) as f64;
    (0..DWELL_POINTS)
        .map(|i| match i {
            0 => a,
            i if i == DWELL_POINTS - 1 => b,
            i => a * (b / a).powf(i as f64 / m),
        })
        .collect()
}

/// One point of the σ-against-dwell curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DwellPoint {
    /// Dwell at each position, seconds.
    pub dwell_s: f64,
    /// Heading σ, degrees (infinite at a singular two-position heading).
    pub sigma_deg: f64,
}

/// The heading σ against dwell (at every dwell of `dwells_s`).
pub fn sigma_vs_dwell(
    setup: &Setup,
    model: &NoiseModel,
    dwells_s: &[f64],
) -> Result<Vec<DwellPoint>, BudgetError> {
    dwells_s
        .iter()
        .map(|&dwell_s| {
            let sm = model.sigma_mean_deg_h(dwell_s)?;
            Ok(DwellPoint {
                dwell_s,
                sigma_deg: noise_sigma_deg(setup, sm)?,
            })
        })
        .collect()
}

/// The best dwell of a curve: the shortest dwell whose σ is within
/// [`BEST_DWELL_TOLERANCE`] (5 %) of the curve's minimum, and whether the
/// curve's minimum is its last point (σ still falling at the grid's end:
/// a longer dwell than the grid's would still help). `None` when the
/// curve is empty or its σ is nowhere finite and positive (a singular
/// heading, or no noise).
pub fn best_dwell_s(curve: &[DwellPoint]) -> Option<(f64, bool)> {
    let min = curve
        .iter()
        .map(|p| p.sigma_deg)
        .filter(|s| s.is_finite())
        .fold(f64::INFINITY, f64::min);
    if !(min.is_finite() && min > 0.0) {
        return None;
    }
    let best = curve
        .iter()
        .find(|p| p.sigma_deg <= min * (1.0 + BEST_DWELL_TOLERANCE))?;
    let last = curve.last()?;
    let at_end = last.sigma_deg <= min;
    Some((best.dwell_s, at_end))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::rng::Xoshiro256StarStar;

    const W: f64 = EARTH_RATE_DEG_H;

    fn close(a: f64, b: f64, rel: f64) {
        assert!(
            (a - b).abs() <= rel * b.abs().max(1e-300),
            "{a} vs {b} (rel {rel})"
        );
    }

    fn setup(method: Method, heading_deg: f64, lat_deg: f64) -> Setup {
        Setup {
            method,
            heading_deg,
            lat_deg,
        }
    }

    /// Two-position at φ = 30°, L = 60° (Ω = ω_ie/2 = 7.5205 °/h):
    /// cot 30° = √3, tan 60° = √3.
    /// * 100 ppm: |δφ| = 1e-4·√3 rad = 0.0099239 °;
    /// * δL = 0.1°: |δφ| = tan L·cot φ·δL = 3·0.1 = 0.3°;
    /// * δω_d = 0.01 °/h: δω_d/(2·Ω·sin φ) = 0.01/(2·7.5205·0.5) rad
    ///   = 1.32969e-3 rad = 0.076186°;
    /// * bias cancels: 0.
    #[test]
    fn two_position_against_hand_computation() {
        let s = setup(Method::Two, 30.0, 60.0);
        let e = Errors {
            bias_deg_h: 0.5,
            scale_ppm: 100.0,
            lat_deg: 0.1,
            disturbance_deg_h: 0.01,
        };
        let c = contributions(&s, &e).unwrap();
        assert_eq!(c.bias, 0.0);
        close(c.scale_factor, (1e-4 * 3f64.sqrt()).to_degrees(), 1e-12);
        close(c.scale_factor, 0.009_923_9, 1e-5);
        close(c.latitude, 0.3, 1e-12);
        let omega = W * 0.5;
        close(
            c.disturbance,
            (0.01 / (2.0 * omega * 0.5)).to_degrees(),
            1e-12,
        );
        close(c.disturbance, 0.076_186, 1e-4);
        close(
            c.rss_deg(),
            (c.scale_factor.powi(2) + 0.09 + c.disturbance.powi(2)).sqrt(),
            1e-12,
        );
    }

    /// The two-position formulas are the first order of the exact
    /// estimator: perturb the simulated Δ and recompute acos.
    #[test]
    fn two_position_is_first_order_of_the_estimator() {
        let (phi, lat) = (50f64, 35f64);
        let omega = |l: f64| W * l.to_radians().cos();
        let est = |delta: f64, l: f64| (delta / (2.0 * omega(l))).acos().to_degrees();
        let delta = |sf: f64, d: f64| 2.0 * (1.0 + sf) * omega(lat) * phi.to_radians().cos() + d;
        let s = setup(Method::Two, phi, lat);
        let e = Errors {
            scale_ppm: 10.0,
            lat_deg: 1e-4,
            disturbance_deg_h: 1e-4,
            ..Errors::default()
        };
        let c = contributions(&s, &e).unwrap();
        close(
            (est(delta(1e-5, 0.0), lat) - phi).abs(),
            c.scale_factor,
            1e-4,
        );
        close(
            (est(delta(0.0, 0.0), lat + 1e-4) - phi).abs(),
            c.latitude,
            1e-3,
        );
        close(
            (est(delta(0.0, 1e-4), lat) - phi).abs(),
            c.disturbance,
            1e-4,
        );
    }

    /// Four-position at φ = 30°, L = 60° (Ω = 7.5205 °/h): bias, scale
    /// factor and latitude cancel; δω_d = 0.01 °/h at the worst position
    /// gives max(sin 30°, cos 30°)·δω_d/(2Ω) = 0.866025·0.01/15.041 rad
    /// = 5.7578e-4 rad = 0.032990°.
    #[test]
    fn four_position_against_hand_computation() {
        let s = setup(Method::Four, 30.0, 60.0);
        let e = Errors {
            bias_deg_h: 0.5,
            scale_ppm: 100.0,
            lat_deg: 0.1,
            disturbance_deg_h: 0.01,
        };
        let c = contributions(&s, &e).unwrap();
        assert_eq!((c.bias, c.scale_factor, c.latitude), (0.0, 0.0, 0.0));
        let omega = W * 0.5;
        close(
            c.disturbance,
            (0.75f64.sqrt() * 0.01 / (2.0 * omega)).to_degrees(),
            1e-12,
        );
        close(c.disturbance, 0.032_990, 1e-4);
        // the exact atan2 estimator with the disturbance at θ = 90° (the
        // worst position here: cos φ > sin φ) moves the heading by that
        let p = 30f64.to_radians();
        let mut w =
            [0.0, 90.0, 180.0, 270.0].map(|t: f64| 3.0 + omega * (p + t.to_radians()).cos());
        w[1] += 1e-6;
        let est = (w[3] - w[1]).atan2(w[0] - w[2]).to_degrees();
        close((est - 30.0).abs(), c.disturbance * 1e-4, 1e-4);
        // and scale factor, bias and latitude do not move it at all
        let w2 = [0.0, 90.0, 180.0, 270.0]
            .map(|t: f64| 7.0 + 1.001 * omega * 1.01 * (p + t.to_radians()).cos());
        close(
            (w2[3] - w2[1]).atan2(w2[0] - w2[2]).to_degrees(),
            30.0,
            1e-12,
        );
    }

    /// Multi, N = 8, φ = 10°, L = 0 (Ω = ω_ie = 15.041 °/h): the worst
    /// position has sin(φ + θ_k) largest, θ_k = 90° → cos 10° = 0.98481;
    /// |δφ| = 2·0.01/(8·15.041)·0.98481 rad = 1.6369e-4 rad = 0.0093787°.
    /// N = 4 gives the four-position numbers.
    #[test]
    fn multi_position_against_hand_computation() {
        let e = Errors {
            bias_deg_h: 1.0,
            scale_ppm: 500.0,
            lat_deg: 1.0,
            disturbance_deg_h: 0.01,
        };
        let c = contributions(&setup(Method::Multi { positions: 8 }, 10.0, 0.0), &e).unwrap();
        assert_eq!((c.bias, c.scale_factor, c.latitude), (0.0, 0.0, 0.0));
        let expect = (2.0 * 0.01 / (8.0 * W) * 10f64.to_radians().cos()).to_degrees();
        close(c.disturbance, expect, 1e-12);
        close(c.disturbance, 0.009_378_7, 1e-4);
        let m4 = contributions(&setup(Method::Multi { positions: 4 }, 33.0, 20.0), &e).unwrap();
        let f4 = contributions(&setup(Method::Four, 33.0, 20.0), &e).unwrap();
        close(m4.disturbance, f4.disturbance, 1e-12);
        let s8 = setup(Method::Multi { positions: 8 }, 0.0, 0.0);
        close(
            noise_sigma_deg(&s8, 0.01).unwrap(),
            (0.5 * 0.01 / W).to_degrees(),
            1e-12,
        );
    }

    /// At heading 0° and 180° the two-position errors are unbounded
    /// (infinite, never NaN); a zero error contributes 0 even there.
    #[test]
    fn two_position_singular_heading() {
        for h in [0.0, 180.0, -180.0, 360.0] {
            let s = setup(Method::Two, h, 45.0);
            let e = Errors {
                scale_ppm: 1.0,
                ..Errors::default()
            };
            let c = contributions(&s, &e).unwrap();
            assert!(c.scale_factor.is_infinite(), "{h}: {c:?}");
            assert_eq!((c.latitude, c.disturbance, c.bias), (0.0, 0.0, 0.0));
            assert!(c.rss_deg().is_infinite());
            assert!(noise_sigma_deg(&s, 0.01).unwrap().is_infinite());
            assert_eq!(noise_sigma_deg(&s, 0.0).unwrap(), 0.0);
            let c0 = contributions(&s, &Errors::default()).unwrap();
            assert_eq!(c0.rss_deg(), 0.0);
        }
        // at 90° the scale factor and latitude errors vanish (cot 90° = 0)
        let c = contributions(
            &setup(Method::Two, 90.0, 45.0),
            &Errors {
                scale_ppm: 100.0,
                lat_deg: 1.0,
                ..Errors::default()
            },
        )
        .unwrap();
        assert_eq!((c.scale_factor, c.latitude), (0.0, 0.0));
        // four and multi are regular at every heading
        let s = setup(Method::Four, 0.0, 45.0);
        assert!(noise_sigma_deg(&s, 0.01).unwrap().is_finite());
    }

    /// The four-position noise formula σ_mean/(√2·ω_ie·cos L) against a
    /// Monte-Carlo of the atan2 estimator with independent Gaussian
    /// position means (20000 trials: the sample σ is within ~1 %).
    #[test]
    fn four_position_noise_against_monte_carlo() {
        let (lat, sigma_mean) = (30.0f64, 0.05);
        let omega = W * lat.to_radians().cos();
        let mut rng = Xoshiro256StarStar::from_seed(7);
        for phi in [0.0f64, 37.0, 135.0, 260.0] {
            let p = phi.to_radians();
            let trials = 20_000;
            let mut sum2 = 0.0;
            for _ in 0..trials {
                let w = [0.0, 90.0, 180.0, 270.0].map(|t: f64| {
                    2.0 + omega * (p + t.to_radians()).cos() + sigma_mean * rng.normal()
                });
                let est = (w[3] - w[1]).atan2(w[0] - w[2]).to_degrees();
                let d = (est - phi + 540.0).rem_euclid(360.0) - 180.0;
                sum2 += d * d;
            }
            let observed = (sum2 / trials as f64).sqrt();
            let s = setup(Method::Four, phi, lat);
            let predicted = noise_sigma_deg(&s, sigma_mean).unwrap();
            close(
                predicted,
                (sigma_mean / (2f64.sqrt() * omega)).to_degrees(),
                1e-12,
            );
            close(observed, predicted, 0.03);
        }
    }

    /// The two-position noise formula against a Monte-Carlo of acos.
    #[test]
    fn two_position_noise_against_monte_carlo() {
        let (lat, phi, sigma_mean) = (30.0f64, 60.0f64, 0.02);
        let omega = W * lat.to_radians().cos();
        let mut rng = Xoshiro256StarStar::from_seed(11);
        let trials = 20_000;
        let mut sum2 = 0.0;
        for _ in 0..trials {
            let d =
                2.0 * omega * phi.to_radians().cos() + sigma_mean * (rng.normal() - rng.normal());
            let e = (d / (2.0 * omega)).acos().to_degrees() - phi;
            sum2 += e * e;
        }
        let observed = (sum2 / trials as f64).sqrt();
        let predicted = noise_sigma_deg(&setup(Method::Two, phi, lat), sigma_mean).unwrap();
        close(observed, predicted, 0.03);
    }

    /// σ_mean(T) of each term alone against its closed form, in °/h with
    /// T in hours; and the dwell curve's best dwell.
    #[test]
    fn sigma_mean_terms_and_best_dwell() {
        let one = |m: NoiseModel, t: f64| m.sigma_mean_deg_h(t).unwrap();
        let arw = NoiseModel {
            arw_deg_sqrt_h: 0.01,
            ..NoiseModel::default()
        };
        // 0.01 °/√h over 36 s = 0.01 h: 0.1 °/h
        close(one(arw, 36.0), 0.1, 1e-12);
        let bi = NoiseModel {
            bias_instability_deg_h: 0.02,
            ..NoiseModel::default()
        };
        close(one(bi, 10.0), 0.02 * 0.664, 1e-3);
        close(one(bi, 1000.0), one(bi, 10.0), 1e-12);
        let rrw = NoiseModel {
            rrw_deg_h_sqrt_h: 0.03,
            ..NoiseModel::default()
        };
        // K·√(T/3), T = 3 h: K
        close(one(rrw, 3.0 * 3600.0), 0.03, 1e-12);
        let q = NoiseModel {
            quantization_deg: 1e-4,
            ..NoiseModel::default()
        };
        // √3·Q/T, T = 1 s = 1/3600 h
        close(one(q, 1.0), 3f64.sqrt() * 1e-4 * 3600.0, 1e-12);
        let ramp = NoiseModel {
            rate_ramp_deg_h2: 0.5,
            ..NoiseModel::default()
        };
        close(one(ramp, 7200.0), 0.5 * 2.0 / 2f64.sqrt(), 1e-12);

        let grid = dwell_grid();
        assert_eq!(grid.len(), DWELL_POINTS);
        assert_eq!((grid[0], grid[DWELL_POINTS - 1]), DWELL_RANGE_S);
        assert!(grid.windows(2).all(|w| w[1] > w[0]));
        let s = setup(Method::Four, 20.0, 40.0);
        // ARW + bias instability: N²/T = 0.441·B² at T = N²/(0.441·B²)
        // = 2.5e-5/4.41e-5 h = 2041 s; σ falls all the way (minimum at the
        // grid's end) but by less than 5 % over the last dwells
        let gyro = NoiseModel {
            arw_deg_sqrt_h: 0.005,
            bias_instability_deg_h: 0.01,
            ..NoiseModel::default()
        };
        let curve = sigma_vs_dwell(&s, &gyro, &grid).unwrap();
        let (best, at_end) = best_dwell_s(&curve).unwrap();
        assert!(best > 30.0);
        assert!(at_end && best < 3600.0, "{best}");
        // every later dwell improves σ by less than 5 %, the one before by more
        let i = grid.iter().position(|&g| g == best).unwrap();
        let min = curve
            .iter()
            .map(|p| p.sigma_deg)
            .fold(f64::INFINITY, f64::min);
        assert!(curve[i].sigma_deg <= 1.05 * min);
        assert!(curve[i - 1].sigma_deg > 1.05 * min);
        // with rate random walk the curve has a minimum inside the grid
        let rw = NoiseModel {
            arw_deg_sqrt_h: 0.01,
            rrw_deg_h_sqrt_h: 0.05,
            ..NoiseModel::default()
        };
        let curve = sigma_vs_dwell(&s, &rw, &grid).unwrap();
        let (best, at_end) = best_dwell_s(&curve).unwrap();
        assert!(!at_end);
        // σ² ∝ N²/T + K²T/3 is smallest at T = √3·N/K h = 0.3464 h = 1247 s;
        // within 5 % of it from well before
        assert!(best < 1247.0 && best > 100.0, "{best}");
        assert!(best_dwell_s(&[]).is_none());
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let e = Errors::default();
        assert_eq!(
            contributions(&setup(Method::Four, 0.0, 89.5), &e),
            Err(BudgetError::Latitude(89.5))
        );
        assert!(matches!(
            contributions(&setup(Method::Four, f64::NAN, 10.0), &e),
            Err(BudgetError::Heading(_))
        ));
        assert_eq!(
            contributions(&setup(Method::Multi { positions: 2 }, 0.0, 10.0), &e),
            Err(BudgetError::Positions(2))
        );
        let neg = Errors {
            scale_ppm: -1.0,
            ..Errors::default()
        };
        assert!(matches!(
            contributions(&setup(Method::Two, 45.0, 10.0), &neg),
            Err(BudgetError::Negative { .. })
        ));
        let m = NoiseModel {
            arw_deg_sqrt_h: -0.1,
            ..NoiseModel::default()
        };
        assert!(m.sigma_mean_deg_h(10.0).is_err());
        assert!(NoiseModel::default().sigma_mean_deg_h(0.0).is_err());
    }
}
