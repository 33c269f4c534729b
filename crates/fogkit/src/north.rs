//! Gyro north finding from multi-position and continuous-rotation
//! measurements (PAPER.md §2 eq. 1–2; CLI.md `fogkit northfind`).
//!
//! Pure functions over samples already read: no I/O.
//!
//! # Model and convention
//!
//! With the sensitive axis level, at turntable angle θ (measured like a
//! heading, clockwise seen from above) the axis points at heading φ + θ,
//! where φ is the heading of the position-0 axis, and the output is
//! (eq. 1, rates in input units)
//!
//! ```text
//! ω(θ) = b + A·cos(φ + θ),   A = D·ω_ie·cos L
//!      = b + a·cos θ + c·sin θ,   a = A·cos φ,  c = −A·sin φ
//! φ = atan2(−c, a),   A = √(a² + c²)
//! ```
//!
//! # Methods
//!
//! * **multi** ([`Method::Multi`]): weighted least squares of
//!   `b + a·cos θ + c·sin θ` over the position means (≥ 3 distinct angles,
//!   spread around the circle: see [`MIN_SPREAD`]); per sample for
//!   continuous rotation (a different θ on most samples, see
//!   [`northfind`]).
//! * **four** ([`Method::Four`]): the same fit on four angles θ0 + k·90°.
//!   With equal dwells it is exactly the difference formula
//!   a = (m₀ − m₁₈₀)/2, c = (m₉₀ − m₂₇₀)/2 (for θ0 = 0): latitude and scale
//!   factor cancel in the ratio, and the heading covers 0–360°.
//! * **two** ([`Method::Two`]): angles θ1 and θ1 + 180°. The difference
//!   u = (m₁ − m₂)/2 = A·cos(φ + θ1) needs the expected amplitude
//!   A = D·ω_ie·cos L (latitude and scale factor, [`NorthConfig`]);
//!   φ + θ1 = ±atan2(√(1 − x²), x) with x = u/A, so both candidates ±
//!   are returned ([`Heading::candidates_deg`]); the bias is the mean.
//! * **drift**: when a position is revisited (e.g. 0, 90, 180, 270, 0) a
//!   linear bias drift `d·(t − t̄)` is added to the fit (t the dwell's
//!   mid time) and reported ([`Heading::drift_per_s`]); the bias is the
//!   one at t̄.
//!
//! # Position means and trend handling
//!
//! Each dwell's samples (those with a position; samples while turning are
//! ignored) are despiked with the Hampel stage at its defaults
//! ([`crate::despike::HampelConfig::default`]), dwell by dwell, so a turn
//! never enters a median window. The mean is the plain mean of the
//! despiked dwell. **No detrending** is done, neither inside a dwell nor
//! across dwells: a detrender across positions would take the Earth-rate
//! step between positions for a trend, and inside a 60 s dwell a linear
//! trend changes the mean only by its value at mid-dwell, which the drift
//! term models when positions are revisited.
//!
//! # Uncertainty
//!
//! The σ of a position mean comes from the data as the **scatter of
//! sub-means**: the dwell is cut into [`SUB_MEANS`] = 10 contiguous blocks,
//! σ_mean = std(block means)/√10. This accounts for correlated noise
//! shorter than a block (a tenth of the dwell). Since every dwell is the
//! same gyro, the estimates are pooled: v = mean over dwells of
//! σ²_mean·n (n samples) and σ²_mean,i = v/n_i (white-noise scaling between
//! dwells of different length); the fit weights are w_i = n_i. The fit
//! covariance v·(XᵀWX)⁻¹ gives σ_φ by the gradient of atan2,
//! dφ = (c·da − a·dc)/A², and σ_A by dA = (a·da + c·dc)/A. For the
//! two-position method σ_φ = σ_x/√(1 − x²).
//!
//! For continuous rotation the per-sample residual variance s² is
//! inflated by the lag correlation: f = B·var(block means of the
//! residuals)/s² with 20 blocks of B samples (f ≥ 1), v = s²·f.
//!
//! The estimated A is compared with D·ω_ie·cos L: a warning when they
//! differ by more than 3σ_A (wrong latitude or scale factor, moving base).
//!
//! # Dwell detection without positions
//!
//! [`detect_dwells`]: turning shows as a rate far above the Earth rate. The
//! record is cut into blocks of [`DETECT_BLOCK_S`] = 0.5 s; M is the
//! median of the block means (the record is assumed to be mostly at rest)
//! and σ_m = 1.4826·MAD(successive differences of block means)/√2 their
//! noise. A block is turning when |m − M| > 4·A + 8·σ_m: at rest the means
//! lie within b ± A and M inside that range, so a rest block exceeds the
//! threshold only by an 8σ noise excursion past 2A. Rest runs shorter than
//! 1 s are taken as part of a turn; after each turn `settle_s` is
//! skipped (default [`DEFAULT_SETTLE_S`], at least one block) and the last
//! block before a turn is dropped (the turn may start inside it). A turn
//! slower than about 4·A + 8·σ_m (≈ 60 °/h for the paper's gyro) is not
//! seen.
//!
//! Tests: the unit tests below (noiseless recovery to 1e-9° for every
//! method, both two-position candidates, drift, detection) and
//! `crates/fogkit-cli/tests/cli/northfind.rs` (simulator → northfind).

use crate::despike::{Hampel, HampelConfig};
use crate::stats::{median, NeumaierSum};
use crate::units::EARTH_RATE_DEG_H;
use std::fmt;
use std::str::FromStr;

/// Sub-means per dwell for the σ of a position mean.
pub const SUB_MEANS: usize = 10;
/// Smallest eigenvalue of the covariance of the positions' unit vectors
/// (cos θ, sin θ) over distinct angles that a heading fit accepts (four or
/// three equally spaced positions: 0.5; 0/90/180: 0.22; 0/45/90: 0.07).
pub const MIN_SPREAD: f64 = 0.1;
/// Default settle time skipped after each detected turn, s.
pub const DEFAULT_SETTLE_S: f64 = 2.0;
/// Block length of the dwell detector, s.
pub const DETECT_BLOCK_S: f64 = 0.5;
/// Fewest samples a dwell needs (fewer: dropped with a warning).
pub const MIN_DWELL_SAMPLES: usize = 2 * SUB_MEANS;
/// Angles closer than this (degrees, modulo 360) are the same position.
pub const ANGLE_TOL_DEG: f64 = 1e-6;
/// Largest |latitude| accepted, degrees (the horizontal Earth rate vanishes
/// at the poles).
pub const MAX_LAT_DEG: f64 = 89.0;

/// How the heading is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Chosen from the positions present: two opposite angles → two, four
    /// at 90° → four, else multi.
    Auto,
    /// Two positions 180° apart (needs latitude and scale factor).
    Two,
    /// Four positions 90° apart.
    Four,
    /// Least squares over ≥ 3 positions, or continuous rotation.
    Multi,
}

impl Method {
    /// The name used by the CLI and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Two => "two",
            Method::Four => "four",
            Method::Multi => "multi",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Method::Auto),
            "two" => Ok(Method::Two),
            "four" => Ok(Method::Four),
            "multi" => Ok(Method::Multi),
            _ => Err(format!(
                "unknown method '{s}': expected auto, two, four or multi"
            )),
        }
    }
}

/// Errors of north finding: every bad input is one of these.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NorthError {
    /// Latitude outside ±89° (or not finite).
    #[error("latitude {0} deg: expected a value within ±89 degrees (the horizontal Earth rate vanishes at the poles)")]
    Latitude(f64),
    /// The unit factor to °/h is not a positive finite number.
    #[error("unit factor {0} deg/h per input unit: expected a positive finite number")]
    UnitFactor(f64),
    /// A turntable angle is not finite.
    #[error("turntable angle {0}: expected a finite number of degrees")]
    BadAngle(f64),
    /// Sample, time and position slices differ in length.
    #[error("{what}: {found} values for {expected} samples")]
    LengthMismatch {
        /// Which slice.
        what: &'static str,
        /// Its length.
        found: usize,
        /// The rate's length.
        expected: usize,
    },
    /// No sample at rest at a position.
    #[error("no samples at rest at a turntable position")]
    NoDwells,
    /// Fewer distinct positions than the method needs.
    #[error("{found} distinct turntable position(s) ({angles}): method {method} needs {needed}")]
    TooFewPositions {
        /// The method.
        method: Method,
        /// Positions it needs.
        needed: usize,
        /// Distinct positions found.
        found: usize,
        /// The angles found, degrees.
        angles: String,
    },
    /// The positions do not determine a heading.
    #[error("positions not spread enough around the circle for a heading ({angles}): {why}")]
    NotSpread {
        /// The angles, degrees.
        angles: String,
        /// What is missing.
        why: String,
    },
    /// The dwells found differ in number from the positions given.
    #[error("found {found} dwell(s) in the rate but --positions lists {expected}: {boundaries}")]
    DwellCount {
        /// Dwells found.
        found: usize,
        /// Positions listed.
        expected: usize,
        /// The dwells found, as `start–end s`.
        boundaries: String,
    },
    /// The record is too short or has no sample rate for detection.
    #[error("dwell detection: {0}")]
    Detection(String),
    /// The normal equations are singular.
    #[error("the fit is degenerate: {0}")]
    Degenerate(String),
    /// A non-finite rate in a dwell.
    #[error("non-finite rate {value} at sample {index}")]
    NonFinite {
        /// Sample index (0-based).
        index: usize,
        /// The value.
        value: f64,
    },
}

/// What the heading computation needs besides the samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NorthConfig {
    /// Site latitude L, degrees (|L| ≤ 89).
    pub lat_deg: f64,
    /// °/h per input unit (3600/D for LSB input).
    pub deg_h_per_unit: f64,
    /// The method.
    pub method: Method,
}

impl NorthConfig {
    /// Check the configuration.
    pub fn validate(&self) -> Result<(), NorthError> {
        if !(self.lat_deg.is_finite() && self.lat_deg.abs() <= MAX_LAT_DEG) {
            return Err(NorthError::Latitude(self.lat_deg));
        }
        if !(self.deg_h_per_unit.is_finite() && self.deg_h_per_unit > 0.0) {
            return Err(NorthError::UnitFactor(self.deg_h_per_unit));
        }
        Ok(())
    }

    /// The expected horizontal Earth rate A = D·ω_ie·cos L, input units.
    pub fn expected_earth_rate(&self) -> f64 {
        // the simulator's order of operations, so that noiseless data agree
        // to the last bits
        let deg = std::f64::consts::PI / 180.0;
        (EARTH_RATE_DEG_H / 3600.0) * libm::cos(self.lat_deg * deg) * 3600.0 / self.deg_h_per_unit
    }
}

/// A dwell: the samples `start..end` at rest at `angle_deg`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dwell {
    /// Turntable angle θ, degrees.
    pub angle_deg: f64,
    /// First sample (0-based).
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
}

/// The mean of one dwell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionMean {
    /// Turntable angle θ, degrees.
    pub angle_deg: f64,
    /// Time of the first and last sample used, s.
    pub start_s: f64,
    /// Time of the last sample used, s.
    pub end_s: f64,
    /// Mean time of the samples, s.
    pub t_mid_s: f64,
    /// Samples used.
    pub samples: usize,
    /// Outliers the Hampel stage replaced.
    pub outliers: usize,
    /// Mean of the despiked samples, input units.
    pub mean: f64,
    /// Standard deviation (n − 1) of the despiked samples, input units.
    pub std: f64,
    /// σ of the mean, pooled over dwells (see the module docs), input units.
    pub sigma_mean: f64,
}

/// The result of north finding.
#[derive(Debug, Clone, PartialEq)]
pub struct Heading {
    /// Method used (resolved from [`Method::Auto`]).
    pub method: Method,
    /// Whether the fit was per sample (continuous rotation).
    pub continuous: bool,
    /// Heading φ of the position-0 sensitive axis from north, degrees in
    /// [0, 360) (for two-position: the first candidate).
    pub heading_deg: f64,
    /// σ of the heading, degrees (infinite where undetermined).
    pub sigma_deg: f64,
    /// Two-position: both headings ±; else the one heading.
    pub candidates_deg: Vec<f64>,
    /// Bias b, input units (at the mean time with drift).
    pub bias: f64,
    /// σ of the bias, input units.
    pub bias_sigma: f64,
    /// Estimated horizontal Earth rate A, input units (two-position: the
    /// expected one, not estimated).
    pub earth_rate_h: f64,
    /// σ of the estimated A (0 for two-position).
    pub earth_rate_h_sigma: f64,
    /// Expected A = D·ω_ie·cos L, input units.
    pub expected_earth_rate_h: f64,
    /// Cosine and sine coefficients a, c (two-position: u and 0).
    pub a: f64,
    /// See `a`.
    pub c: f64,
    /// Bias drift, input units per second, when positions are revisited.
    pub drift_per_s: Option<f64>,
    /// σ of the drift.
    pub drift_sigma_per_s: Option<f64>,
    /// Reduced χ² of the fit (None without residual degrees of freedom or
    /// without noise).
    pub reduced_chi2: Option<f64>,
    /// Warnings (disagreeing Earth rate, ambiguous two-position, …).
    pub warnings: Vec<String>,
    /// The position means (continuous rotation: empty).
    pub positions: Vec<PositionMean>,
}

fn wrap_deg(x: f64) -> f64 {
    let w = x.rem_euclid(360.0);
    if w >= 360.0 {
        0.0
    } else {
        w
    }
}

/// Whether two angles are the same position (modulo 360°).
fn same_angle(a: f64, b: f64) -> bool {
    let d = wrap_deg(a - b);
    d < ANGLE_TOL_DEG || 360.0 - d < ANGLE_TOL_DEG
}

fn angle_list(angles: &[f64]) -> String {
    let mut s = String::new();
    for (i, a) in angles.iter().take(12).enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(&format!("{a}"));
    }
    if angles.len() > 12 {
        s.push_str(&format!(", … ({} in all)", angles.len()));
    }
    s
}

/// The distinct angles (modulo 360°, first occurrence kept) of `angles`.
fn distinct(angles: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let mut d: Vec<f64> = Vec::new();
    for a in angles {
        if !d.iter().any(|&b| same_angle(a, b)) {
            d.push(a);
        }
    }
    d
}

/// Smallest eigenvalue of the covariance of the unit vectors of `angles`.
pub fn spread(angles: &[f64]) -> f64 {
    let n = angles.len() as f64;
    if angles.is_empty() {
        return 0.0;
    }
    let deg = std::f64::consts::PI / 180.0;
    let (mut mx, mut my) = (0.0, 0.0);
    for &a in angles {
        mx += libm::cos(a * deg);
        my += libm::sin(a * deg);
    }
    mx /= n;
    my /= n;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for &a in angles {
        let (x, y) = (libm::cos(a * deg) - mx, libm::sin(a * deg) - my);
        sxx += x * x;
        syy += y * y;
        sxy += x * y;
    }
    let (sxx, syy, sxy) = (sxx / n, syy / n, sxy / n);
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    (0.5 * tr - disc).max(0.0)
}

/// One cell of a position column: an angle in degrees, or none (the
/// turntable is turning). `Option<f64>` (`None`), and `f64` with NaN for
/// none (what a reader gives for an empty cell, and what numpy arrays
/// hold, with no second array to build).
pub trait PosCell: Copy + Sync {
    /// The angle, if any.
    fn angle(self) -> Option<f64>;
}

impl PosCell for Option<f64> {
    #[inline]
    fn angle(self) -> Option<f64> {
        self
    }
}

impl PosCell for f64 {
    #[inline]
    fn angle(self) -> Option<f64> {
        (!self.is_nan()).then_some(self)
    }
}

/// The dwells of a position column: maximal runs of samples with the same
/// angle (`None` or NaN: turning, ignored). Revisits are separate dwells.
///
/// # Examples
/// ```
/// use fogkit::north::dwells_from_pos;
/// let pos = [Some(0.0), Some(0.0), None, Some(90.0), Some(90.0), Some(0.0)];
/// let d = dwells_from_pos(&pos).unwrap();
/// assert_eq!(d.len(), 3);
/// assert_eq!((d[1].angle_deg, d[1].start, d[1].end), (90.0, 3, 5));
/// ```
pub fn dwells_from_pos<P: PosCell>(pos: &[P]) -> Result<Vec<Dwell>, NorthError> {
    let mut out: Vec<Dwell> = Vec::new();
    let mut cur: Option<Dwell> = None;
    for (i, p) in pos.iter().enumerate() {
        match p.angle() {
            Some(a) if !a.is_finite() => return Err(NorthError::BadAngle(a)),
            Some(a) => match cur.as_mut() {
                Some(d) if d.angle_deg == a && d.end == i => d.end = i + 1,
                _ => {
                    out.extend(cur.take());
                    cur = Some(Dwell {
                        angle_deg: a,
                        start: i,
                        end: i + 1,
                    });
                }
            },
            None => out.extend(cur.take()),
        }
    }
    out.extend(cur);
    Ok(out)
}

/// Find the dwells of a rate record without a position column: turning is
/// a rate far above the Earth rate (see the module docs for the threshold).
/// `positions_deg` are the angles in the order visited; `settle_s` is
/// skipped after each turn.
pub fn detect_dwells(
    rate: &[f64],
    sample_rate_hz: f64,
    positions_deg: &[f64],
    expected_earth_rate: f64,
    settle_s: f64,
) -> Result<Vec<Dwell>, NorthError> {
    for &a in positions_deg {
        if !a.is_finite() {
            return Err(NorthError::BadAngle(a));
        }
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(NorthError::Detection(
            "a sample rate is needed (--sample-rate or a time column)".into(),
        ));
    }
    if !(settle_s.is_finite() && settle_s >= 0.0) {
        return Err(NorthError::Detection(format!(
            "settle time {settle_s} s: expected a non-negative number"
        )));
    }
    let blen = ((DETECT_BLOCK_S * sample_rate_hz).round() as usize).max(1);
    let nb = rate.len() / blen;
    if nb < 4 {
        return Err(NorthError::Detection(format!(
            "{} samples: too short to find dwells (fewer than 4 blocks of {DETECT_BLOCK_S} s)",
            rate.len()
        )));
    }
    let mut m: Vec<f64> = Vec::with_capacity(nb + 1);
    for k in 0..nb {
        let blk = &rate[k * blen..(k + 1) * blen];
        m.push(blk.iter().sum::<f64>() / blen as f64);
    }
    // a partial last block, when at least half a block
    let tail = rate.len() - nb * blen;
    let has_tail = tail * 2 >= blen;
    if has_tail {
        let blk = &rate[nb * blen..];
        m.push(blk.iter().sum::<f64>() / tail as f64);
    }
    if let Some((k, v)) = m.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(NorthError::NonFinite {
            index: k * blen,
            value: *v,
        });
    }
    let center = median(&mut m.clone()).unwrap_or(0.0);
    let mut dif: Vec<f64> = m.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let sigma_m =
        crate::despike::MAD_TO_SIGMA * median(&mut dif).unwrap_or(0.0) / std::f64::consts::SQRT_2;
    let thr = 4.0 * expected_earth_rate.abs() + 8.0 * sigma_m;
    let rest: Vec<bool> = m.iter().map(|v| (v - center).abs() <= thr).collect();
    // runs of rest blocks
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut k = 0;
    while k < rest.len() {
        if rest[k] {
            let s = k;
            while k < rest.len() && rest[k] {
                k += 1;
            }
            runs.push((s, k));
        } else {
            k += 1;
        }
    }
    let min_blocks = ((1.0 / DETECT_BLOCK_S).ceil() as usize).max(1);
    runs.retain(|&(s, e)| e - s >= min_blocks);
    let settle = ((settle_s * sample_rate_hz).round() as usize).max(blen);
    let mut dwells = Vec::new();
    for &(s, e) in &runs {
        let mut start = s * blen;
        if s > 0 {
            start += settle;
        }
        let mut end = if e == rest.len() {
            rate.len()
        } else {
            e * blen
        };
        if e < rest.len() {
            end = end.saturating_sub(blen);
        }
        if start + MIN_DWELL_SAMPLES > end {
            continue;
        }
        dwells.push(Dwell {
            angle_deg: f64::NAN,
            start,
            end,
        });
    }
    if dwells.len() != positions_deg.len() {
        let mut b = String::new();
        for (i, d) in dwells.iter().take(8).enumerate() {
            if i > 0 {
                b.push_str(", ");
            }
            b.push_str(&format!(
                "{:.1}–{:.1} s",
                d.start as f64 / sample_rate_hz,
                d.end as f64 / sample_rate_hz
            ));
        }
        if dwells.len() > 8 {
            b.push_str(", …");
        }
        if dwells.is_empty() {
            b.push_str("none");
        }
        return Err(NorthError::DwellCount {
            found: dwells.len(),
            expected: positions_deg.len(),
            boundaries: b,
        });
    }
    for (d, &a) in dwells.iter_mut().zip(positions_deg) {
        d.angle_deg = a;
    }
    Ok(dwells)
}

/// The means of the dwells (despiked, see the module docs), with pooled
/// σ of each mean. Dwells shorter than [`MIN_DWELL_SAMPLES`] are left out
/// (their count is returned).
pub fn position_means(
    rate: &[f64],
    t_s: &[f64],
    dwells: &[Dwell],
) -> Result<(Vec<PositionMean>, usize), NorthError> {
    if t_s.len() != rate.len() {
        return Err(NorthError::LengthMismatch {
            what: "time",
            found: t_s.len(),
            expected: rate.len(),
        });
    }
    // each dwell on its own (in parallel: the dwells are independent, and
    // each result is the same as computed alone)
    let one = |d: &Dwell| -> Result<Option<(PositionMean, f64)>, NorthError> {
        if !d.angle_deg.is_finite() {
            return Err(NorthError::BadAngle(d.angle_deg));
        }
        let (s, e) = (d.start.min(rate.len()), d.end.min(rate.len()));
        if e < s + MIN_DWELL_SAMPLES {
            return Ok(None);
        }
        let x = &rate[s..e];
        if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(NorthError::NonFinite {
                index: s + i,
                value: *v,
            });
        }
        let mut h = Hampel::new(HampelConfig::default())
            .map_err(|e| NorthError::Degenerate(e.to_string()))?;
        let mut buf = Vec::new();
        h.despike_into(x, &mut buf);
        let n = buf.len();
        let outliers = buf.iter().filter(|d| d.outlier).count();
        // compensated: the means of long constant dwells are exact to the last
        // bit, which the noiseless tests need
        let mean = NeumaierSum::of(buf.iter().map(|d| d.value)) / n as f64;
        let var = buf.iter().map(|d| (d.value - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // scatter of sub-means
        let bl = n / SUB_MEANS;
        let subs: Vec<f64> = (0..SUB_MEANS)
            .map(|k| NeumaierSum::of(buf[k * bl..(k + 1) * bl].iter().map(|d| d.value)) / bl as f64)
            .collect();
        let sm = subs.iter().sum::<f64>() / SUB_MEANS as f64;
        let sv = subs.iter().map(|v| (v - sm).powi(2)).sum::<f64>() / (SUB_MEANS - 1) as f64;
        let tm = t_s[s..e].iter().sum::<f64>() / n as f64;
        // σ²_mean·n, with σ²_mean = sv/K
        let vn = sv / SUB_MEANS as f64 * n as f64;
        Ok(Some((
            PositionMean {
                angle_deg: d.angle_deg,
                start_s: t_s[s],
                end_s: t_s[e - 1],
                t_mid_s: tm,
                samples: n,
                outliers,
                mean,
                std: var.sqrt(),
                sigma_mean: 0.0,
            },
            vn,
        )))
    };
    use rayon::prelude::*;
    let each: Vec<_> = dwells.par_iter().map(one).collect();
    let mut out = Vec::new();
    let mut vs = Vec::new();
    let mut dropped = 0;
    for r in each {
        match r? {
            Some((p, v)) => {
                out.push(p);
                vs.push(v);
            }
            None => dropped += 1,
        }
    }
    if !vs.is_empty() {
        let v = vs.iter().sum::<f64>() / vs.len() as f64;
        for p in &mut out {
            p.sigma_mean = (v / p.samples as f64).sqrt();
        }
    }
    Ok((out, dropped))
}

/// Weighted least squares: parameters and (XᵀWX)⁻¹ (index loops: the
/// matrix algebra reads as written).
#[allow(clippy::needless_range_loop)]
fn wls(rows: &[Vec<f64>], w: &[f64], y: &[f64]) -> Result<(Vec<f64>, Vec<Vec<f64>>), NorthError> {
    let p = rows.first().map_or(0, Vec::len);
    let mut n = vec![vec![0.0; 2 * p]; p];
    let mut rhs = vec![0.0; p];
    for ((r, &wi), &yi) in rows.iter().zip(w).zip(y) {
        for i in 0..p {
            rhs[i] += wi * r[i] * yi;
            for j in 0..p {
                n[i][j] += wi * r[i] * r[j];
            }
        }
    }
    let scale: Vec<f64> = (0..p)
        .map(|i| n[i][i].abs().max(f64::MIN_POSITIVE))
        .collect();
    for (i, row) in n.iter_mut().enumerate() {
        row[p + i] = 1.0;
    }
    // Gauss–Jordan with partial pivoting on the normal matrix
    for col in 0..p {
        let piv = (col..p)
            .max_by(|&a, &b| n[a][col].abs().total_cmp(&n[b][col].abs()))
            .unwrap_or(col);
        if n[piv][col].abs() <= 1e-12 * scale[col] {
            return Err(NorthError::Degenerate(
                "the positions do not separate bias, cosine, sine (and drift)".into(),
            ));
        }
        n.swap(piv, col);
        let d = n[col][col];
        for v in n[col].iter_mut() {
            *v /= d;
        }
        for r in 0..p {
            if r != col {
                let f = n[r][col];
                if f != 0.0 {
                    for c in 0..2 * p {
                        n[r][c] -= f * n[col][c];
                    }
                }
            }
        }
    }
    let inv: Vec<Vec<f64>> = n.iter().map(|r| r[p..].to_vec()).collect();
    let beta = (0..p)
        .map(|i| (0..p).map(|j| inv[i][j] * rhs[j]).sum())
        .collect();
    Ok((beta, inv))
}

/// The heading from position means (see the module docs for each method).
///
/// # Examples
/// ```
/// use fogkit::north::{solve, Method, NorthConfig, PositionMean};
/// let cfg = NorthConfig { lat_deg: 30.0, deg_h_per_unit: 1.0, method: Method::Auto };
/// let a = cfg.expected_earth_rate();
/// let phi = 37f64.to_radians();
/// let means: Vec<PositionMean> = [0.0, 90.0, 180.0, 270.0].iter().map(|&th: &f64| PositionMean {
///     angle_deg: th, start_s: 0.0, end_s: 1.0, t_mid_s: 0.5, samples: 100, outliers: 0,
///     mean: 2.0 + a * (phi + th.to_radians()).cos(), std: 0.0, sigma_mean: 0.0,
/// }).collect();
/// let h = solve(&means, &cfg).unwrap();
/// assert_eq!(h.method, Method::Four);
/// assert!((h.heading_deg - 37.0).abs() < 1e-9);
/// ```
pub fn solve(means: &[PositionMean], cfg: &NorthConfig) -> Result<Heading, NorthError> {
    cfg.validate()?;
    if means.is_empty() {
        return Err(NorthError::NoDwells);
    }
    for p in means {
        if !p.angle_deg.is_finite() {
            return Err(NorthError::BadAngle(p.angle_deg));
        }
    }
    let angles = distinct(means.iter().map(|p| p.angle_deg));
    let method = resolve(cfg.method, &angles)?;
    let revisit = angles.len() < means.len();
    let expected = cfg.expected_earth_rate();
    let deg = std::f64::consts::PI / 180.0;
    let tbar = means
        .iter()
        .map(|p| p.t_mid_s * p.samples as f64)
        .sum::<f64>()
        / means.iter().map(|p| p.samples as f64).sum::<f64>();
    let w: Vec<f64> = means.iter().map(|p| p.samples as f64).collect();
    let y: Vec<f64> = means.iter().map(|p| p.mean).collect();
    // v = σ²_mean·n (pooled, the same for every dwell)
    let v = means[0].sigma_mean.powi(2) * means[0].samples as f64;
    let mut warnings = Vec::new();
    let rows: Vec<Vec<f64>> = means
        .iter()
        .map(|p| {
            let th = p.angle_deg * deg;
            let mut r = vec![1.0];
            if method == Method::Two {
                r.push(if same_angle(p.angle_deg, angles[0]) {
                    1.0
                } else {
                    -1.0
                });
            } else {
                r.push(libm::cos(th));
                r.push(libm::sin(th));
            }
            if revisit {
                r.push(p.t_mid_s - tbar);
            }
            r
        })
        .collect();
    let (beta, inv) = wls(&rows, &w, &y)?;
    let np = beta.len();
    let dof = means.len().saturating_sub(np);
    let resid: Vec<f64> = rows
        .iter()
        .zip(&y)
        .map(|(r, &yi)| yi - r.iter().zip(&beta).map(|(x, b)| x * b).sum::<f64>())
        .collect();
    // no χ² for noiseless data: residuals at the rounding level
    let rounding = resid.iter().all(|r| r.abs() <= 1e-9 * expected.abs());
    let reduced_chi2 = if dof > 0 && v > 0.0 && !rounding {
        let chi2: f64 = resid.iter().zip(&w).map(|(r, &wi)| wi * r * r / v).sum();
        Some(chi2 / dof as f64)
    } else {
        None
    };
    if let Some(c) = reduced_chi2 {
        if c > 4.0 {
            warnings.push(format!(
                "the position means scatter about the fit {:.1} times more (in variance) than their noise: bias instability, a moving base or wrong positions",
                c
            ));
        }
    }
    let cov = |i: usize, j: usize| v * inv[i][j];
    let (drift_per_s, drift_sigma_per_s) = if revisit {
        (Some(beta[np - 1]), Some(cov(np - 1, np - 1).sqrt()))
    } else {
        (None, None)
    };
    let bias = beta[0];
    let bias_sigma = cov(0, 0).sqrt();
    let (heading_deg, sigma_deg, candidates_deg, earth, earth_sigma, a, c);
    if method == Method::Two {
        let th1 = angles[0];
        let u = beta[1];
        let su = cov(1, 1).sqrt();
        let mut x = u / expected;
        let sx = su / expected;
        if x.abs() > 1.0 {
            if x.abs() - 1.0 > 3.0 * sx + 1e-9 {
                warnings.push(format!(
                    "the half difference {u} exceeds the expected horizontal Earth rate {expected} (beyond 3 sigma): wrong latitude or scale factor, or a moving base; heading taken as along the axis"
                ));
            }
            x = x.signum();
        }
        let s = ((1.0 - x) * (1.0 + x)).sqrt();
        let ang = libm::atan2(s, x) / deg;
        let c1 = wrap_deg(ang - th1);
        let c2 = wrap_deg(-ang - th1);
        heading_deg = c1;
        candidates_deg = vec![c1, c2];
        sigma_deg = if s > 0.0 { sx / s / deg } else { f64::INFINITY };
        warnings.push(format!(
            "two-position: the heading is either {c1:.4} or {c2:.4} deg (the method cannot tell phi from -phi); it needs the latitude and scale factor, and the Earth rate is assumed, not estimated"
        ));
        earth = expected;
        earth_sigma = 0.0;
        a = u;
        c = 0.0;
    } else {
        a = beta[1];
        c = beta[2];
        let aa = a * a + c * c;
        let amp = aa.sqrt();
        if amp == 0.0 {
            return Err(NorthError::Degenerate(
                "no Earth-rate signal: the position means are all equal".into(),
            ));
        }
        let phi = libm::atan2(-c, a) / deg;
        heading_deg = wrap_deg(phi);
        candidates_deg = vec![heading_deg];
        // dφ = (c·da − a·dc)/A²
        let (ga, gc) = (c / aa, -a / aa);
        let var_phi = ga * ga * cov(1, 1) + 2.0 * ga * gc * cov(1, 2) + gc * gc * cov(2, 2);
        sigma_deg = var_phi.max(0.0).sqrt() / deg;
        let (ha, hc) = (a / amp, c / amp);
        let var_a = ha * ha * cov(1, 1) + 2.0 * ha * hc * cov(1, 2) + hc * hc * cov(2, 2);
        earth = amp;
        earth_sigma = var_a.max(0.0).sqrt();
        check_earth(earth, earth_sigma, expected, &mut warnings);
    }
    if !(heading_deg.is_finite() && bias.is_finite() && earth.is_finite()) {
        return Err(NorthError::Degenerate(
            "the fit is not finite (rates too large for f64 arithmetic)".into(),
        ));
    }
    Ok(Heading {
        method,
        continuous: false,
        heading_deg,
        sigma_deg,
        candidates_deg,
        bias,
        bias_sigma,
        earth_rate_h: earth,
        earth_rate_h_sigma: earth_sigma,
        expected_earth_rate_h: expected,
        a,
        c,
        drift_per_s,
        drift_sigma_per_s,
        reduced_chi2,
        warnings,
        positions: means.to_vec(),
    })
}

fn check_earth(earth: f64, sigma: f64, expected: f64, warnings: &mut Vec<String>) {
    let d = earth - expected;
    if d.abs() > 3.0 * sigma + 1e-9 * expected.abs() {
        warnings.push(format!(
            "estimated horizontal Earth rate {earth:.6} differs from D*w_ie*cos(L) = {expected:.6} by {:.1} sigma (sigma {sigma:.3e}): wrong latitude or scale factor, or a moving base",
            if sigma > 0.0 { d.abs() / sigma } else { f64::INFINITY }
        ));
    }
}

/// Resolve `Auto` and check that the distinct `angles` suit the method.
fn resolve(method: Method, angles: &[f64]) -> Result<Method, NorthError> {
    let list = angle_list(angles);
    let opposite = angles.len() == 2 && same_angle(angles[0] + 180.0, angles[1]);
    let quad = angles.len() == 4 && {
        let mut r: Vec<f64> = angles.iter().map(|&a| wrap_deg(a - angles[0])).collect();
        r.sort_by(f64::total_cmp);
        r.iter()
            .zip([0.0, 90.0, 180.0, 270.0])
            .all(|(&x, e)| same_angle(x, e))
    };
    let too_few = |m: Method, needed: usize| NorthError::TooFewPositions {
        method: m,
        needed,
        found: angles.len(),
        angles: list.clone(),
    };
    match method {
        Method::Auto => {
            if angles.len() < 2 {
                return Err(too_few(Method::Auto, 2));
            }
            if angles.len() == 2 {
                return if opposite {
                    Ok(Method::Two)
                } else {
                    Err(NorthError::NotSpread {
                        angles: list,
                        why: "two positions must be 180 degrees apart".into(),
                    })
                };
            }
            if quad {
                return Ok(Method::Four);
            }
            resolve(Method::Multi, angles)
        }
        Method::Two => {
            if angles.len() < 2 {
                return Err(too_few(Method::Two, 2));
            }
            if !opposite {
                return Err(NorthError::NotSpread {
                    angles: list,
                    why: "method two needs exactly two positions 180 degrees apart".into(),
                });
            }
            Ok(Method::Two)
        }
        Method::Four => {
            if angles.len() < 4 {
                return Err(too_few(Method::Four, 4));
            }
            if !quad {
                return Err(NorthError::NotSpread {
                    angles: list,
                    why: "method four needs exactly four positions 90 degrees apart".into(),
                });
            }
            Ok(Method::Four)
        }
        Method::Multi => {
            if angles.len() < 3 {
                return Err(too_few(Method::Multi, 3));
            }
            let s = spread(angles);
            if s < MIN_SPREAD {
                return Err(NorthError::NotSpread {
                    angles: list,
                    why: format!(
                        "the smallest spread of their directions is {s:.3}, below {MIN_SPREAD} (four positions 90 degrees apart: 0.5)"
                    ),
                });
            }
            Ok(Method::Multi)
        }
    }
}

/// Per-sample fit for continuous rotation: every sample with an angle is
/// an observation of `b + a·cos θ + c·sin θ` (no drift term; σ from the
/// residuals inflated by their lag correlation, see the module docs).
#[allow(clippy::needless_range_loop)]
pub fn solve_continuous<P: PosCell>(
    rate: &[f64],
    theta_deg: &[P],
    cfg: &NorthConfig,
) -> Result<Heading, NorthError> {
    cfg.validate()?;
    if theta_deg.len() != rate.len() {
        return Err(NorthError::LengthMismatch {
            what: "position",
            found: theta_deg.len(),
            expected: rate.len(),
        });
    }
    let deg = std::f64::consts::PI / 180.0;
    let mut obs: Vec<(f64, f64)> = Vec::new();
    for (i, (&r, th)) in rate.iter().zip(theta_deg).enumerate() {
        if let Some(th) = th.angle() {
            if !th.is_finite() {
                return Err(NorthError::BadAngle(th));
            }
            if !r.is_finite() {
                return Err(NorthError::NonFinite { index: i, value: r });
            }
            obs.push((th, r));
        }
    }
    if obs.is_empty() {
        return Err(NorthError::NoDwells);
    }
    // spread over the angles visited (binned to 1°, so the check is cheap)
    let mut bins = [false; 360];
    for &(th, _) in &obs {
        bins[(wrap_deg(th).floor() as usize).min(359)] = true;
    }
    let visited: Vec<f64> = (0..360).filter(|&k| bins[k]).map(|k| k as f64).collect();
    if cfg.method == Method::Two || cfg.method == Method::Four {
        return Err(NorthError::NotSpread {
            angles: format!("continuous rotation over {} one-degree bins", visited.len()),
            why: format!("method {} needs dwells at fixed positions", cfg.method),
        });
    }
    if visited.len() < 3 {
        return Err(NorthError::TooFewPositions {
            method: Method::Multi,
            needed: 3,
            found: visited.len(),
            angles: angle_list(&visited),
        });
    }
    let s = spread(&visited);
    if s < MIN_SPREAD {
        return Err(NorthError::NotSpread {
            angles: format!("{}° to {}°", visited[0], visited[visited.len() - 1] + 1.0),
            why: format!("the smallest spread of their directions is {s:.3}, below {MIN_SPREAD}"),
        });
    }
    // normal equations accumulated directly (n may be large)
    let mut n = [[0.0f64; 3]; 3];
    let mut rhs = [0.0f64; 3];
    for &(th, r) in &obs {
        let x = [1.0, libm::cos(th * deg), libm::sin(th * deg)];
        for i in 0..3 {
            rhs[i] += x[i] * r;
            for j in 0..3 {
                n[i][j] += x[i] * x[j];
            }
        }
    }
    let ninv = invert3(&n)?;
    let beta: Vec<f64> = (0..3)
        .map(|i| (0..3).map(|j| ninv[i][j] * rhs[j]).sum())
        .collect();
    let resid: Vec<f64> = obs
        .iter()
        .map(|&(th, r)| r - beta[0] - beta[1] * libm::cos(th * deg) - beta[2] * libm::sin(th * deg))
        .collect();
    let m = resid.len();
    let s2 = if m > 3 {
        resid.iter().map(|r| r * r).sum::<f64>() / (m - 3) as f64
    } else {
        0.0
    };
    let bl = (m / 20).max(1);
    let nb = m / bl;
    let bm: Vec<f64> = (0..nb)
        .map(|k| resid[k * bl..(k + 1) * bl].iter().sum::<f64>() / bl as f64)
        .collect();
    let bmm = bm.iter().sum::<f64>() / nb as f64;
    let bvar = if nb > 1 {
        bm.iter().map(|v| (v - bmm).powi(2)).sum::<f64>() / (nb - 1) as f64
    } else {
        0.0
    };
    let f = if s2 > 0.0 {
        (bl as f64 * bvar / s2).max(1.0)
    } else {
        1.0
    };
    let v = s2 * f;
    let cov = |i: usize, j: usize| v * ninv[i][j];
    let (a, c) = (beta[1], beta[2]);
    let aa = a * a + c * c;
    if aa == 0.0 {
        return Err(NorthError::Degenerate("no Earth-rate signal".into()));
    }
    let amp = aa.sqrt();
    let heading_deg = wrap_deg(libm::atan2(-c, a) / deg);
    if !(heading_deg.is_finite() && beta[0].is_finite() && aa.is_finite()) {
        return Err(NorthError::Degenerate(
            "the fit is not finite (rates too large for f64 arithmetic)".into(),
        ));
    }
    let (ga, gc) = (c / aa, -a / aa);
    let sigma_deg = (ga * ga * cov(1, 1) + 2.0 * ga * gc * cov(1, 2) + gc * gc * cov(2, 2))
        .max(0.0)
        .sqrt()
        / deg;
    let (ha, hc) = (a / amp, c / amp);
    let earth_sigma = (ha * ha * cov(1, 1) + 2.0 * ha * hc * cov(1, 2) + hc * hc * cov(2, 2))
        .max(0.0)
        .sqrt();
    let expected = cfg.expected_earth_rate();
    let mut warnings = Vec::new();
    check_earth(amp, earth_sigma, expected, &mut warnings);
    Ok(Heading {
        method: Method::Multi,
        continuous: true,
        heading_deg,
        sigma_deg,
        candidates_deg: vec![heading_deg],
        bias: beta[0],
        bias_sigma: cov(0, 0).sqrt(),
        earth_rate_h: amp,
        earth_rate_h_sigma: earth_sigma,
        expected_earth_rate_h: expected,
        a,
        c,
        drift_per_s: None,
        drift_sigma_per_s: None,
        reduced_chi2: None,
        warnings,
        positions: Vec::new(),
    })
}

#[allow(clippy::needless_range_loop)]
fn invert3(n: &[[f64; 3]; 3]) -> Result<[[f64; 3]; 3], NorthError> {
    let rows: Vec<Vec<f64>> = n.iter().map(|r| r.to_vec()).collect();
    let mut out = [[0.0; 3]; 3];
    for (j, col) in (0..3).enumerate() {
        let e: Vec<f64> = (0..3).map(|i| if i == col { 1.0 } else { 0.0 }).collect();
        let (x, _) = wls(&rows, &[1.0; 3], &e)?;
        for i in 0..3 {
            out[i][j] = x[i];
        }
    }
    Ok(out)
}

/// Whether a position column is continuous rotation: most samples with a
/// position are in runs shorter than [`MIN_DWELL_SAMPLES`].
pub fn is_continuous(dwells: &[Dwell]) -> bool {
    let total: usize = dwells.iter().map(|d| d.end - d.start).sum();
    let short: usize = dwells
        .iter()
        .filter(|d| d.end - d.start < MIN_DWELL_SAMPLES)
        .map(|d| d.end - d.start)
        .sum();
    total > 0 && 2 * short > total
}

/// North finding from a record with a position per sample (`None`, or
/// NaN, while turning; see [`PosCell`]): dwells → despiked means → [`solve`], or the per-sample fit
/// ([`solve_continuous`]) for continuous rotation. `t_s`: sample times, s.
pub fn northfind<P: PosCell>(
    rate: &[f64],
    t_s: &[f64],
    pos: &[P],
    cfg: &NorthConfig,
) -> Result<Heading, NorthError> {
    cfg.validate()?;
    if pos.len() != rate.len() {
        return Err(NorthError::LengthMismatch {
            what: "position",
            found: pos.len(),
            expected: rate.len(),
        });
    }
    let dwells = dwells_from_pos(pos)?;
    if dwells.is_empty() {
        return Err(NorthError::NoDwells);
    }
    if is_continuous(&dwells) {
        // despiked like the position means: a first fit, the Hampel stage
        // (defaults) on its residuals, the flagged samples replaced by the
        // model plus the residuals' median, and the fit again (despiking
        // the residuals, not the rate, leaves a clean cosine untouched)
        let first = solve_continuous(rate, pos, cfg)?;
        let deg = std::f64::consts::PI / 180.0;
        let model: Vec<f64> = pos
            .iter()
            .map(|th| match th.angle() {
                Some(th) => {
                    first.bias + first.a * libm::cos(th * deg) + first.c * libm::sin(th * deg)
                }
                None => first.bias,
            })
            .collect();
        let resid: Vec<f64> = rate.iter().zip(&model).map(|(r, m)| r - m).collect();
        let mut h = Hampel::new(HampelConfig::default())
            .map_err(|e| NorthError::Degenerate(e.to_string()))?;
        let mut out = Vec::new();
        h.despike_into(&resid, &mut out);
        if !out.iter().any(|s| s.outlier) {
            return Ok(first);
        }
        let despiked: Vec<f64> = out
            .iter()
            .zip(&model)
            .zip(rate)
            .map(|((s, m), r)| if s.outlier { m + s.value } else { *r })
            .collect();
        return solve_continuous(&despiked, pos, cfg);
    }
    from_dwells(rate, t_s, &dwells, cfg)
}

/// North finding from known dwells (from [`dwells_from_pos`] or
/// [`detect_dwells`]).
pub fn from_dwells(
    rate: &[f64],
    t_s: &[f64],
    dwells: &[Dwell],
    cfg: &NorthConfig,
) -> Result<Heading, NorthError> {
    cfg.validate()?;
    let (means, dropped) = position_means(rate, t_s, dwells)?;
    if means.is_empty() {
        return Err(NorthError::NoDwells);
    }
    let mut h = solve(&means, cfg)?;
    if dropped > 0 {
        h.warnings.push(format!(
            "{dropped} dwell(s) shorter than {MIN_DWELL_SAMPLES} samples left out"
        ));
    }
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{SimConfig, Simulator};

    const D: f64 = 34_000.0;

    fn cfg(method: Method) -> NorthConfig {
        NorthConfig {
            lat_deg: 30.25,
            deg_h_per_unit: 3600.0 / D,
            method,
        }
    }

    /// Noiseless simulated record: rate, t, pos.
    fn sim(
        heading: f64,
        positions: &[f64],
        f: impl FnOnce(&mut SimConfig),
    ) -> Vec<(f64, f64, Option<f64>, f64)> {
        let mut c = SimConfig {
            heading_deg: heading,
            bias_deg_h: 5.0,
            sample_rate_hz: 50.0,
            ..SimConfig::default()
        }
        .with_positions(positions, 20.0, 5.0);
        f(&mut c);
        c.duration_s = c.schedule_duration_s().unwrap();
        let mut s = Simulator::new(&c).unwrap();
        let mut out = Vec::new();
        while let Some(x) = s.next_sample() {
            out.push((x.rate, x.t, x.pos, x.true_rate));
        }
        out
    }

    fn run(heading: f64, positions: &[f64], method: Method) -> Heading {
        let r = sim(heading, positions, |_| {});
        let rate: Vec<f64> = r.iter().map(|x| x.0).collect();
        let t: Vec<f64> = r.iter().map(|x| x.1).collect();
        let pos: Vec<Option<f64>> = r.iter().map(|x| x.2).collect();
        northfind(&rate, &t, &pos, &cfg(method)).unwrap()
    }

    fn angdiff(a: f64, b: f64) -> f64 {
        let d = wrap_deg(a - b);
        d.min(360.0 - d)
    }

    fn headings() -> Vec<f64> {
        let mut h = vec![37.0, 133.0, 200.0, 300.0, 359.0];
        for q in [0.0, 90.0, 180.0, 270.0] {
            h.extend([q, q + 1e-7, q - 1e-7, q + 0.01, q - 0.01]);
        }
        h.into_iter().map(wrap_deg).collect()
    }

    #[test]
    fn four_and_multi_recover_heading_noiseless() {
        for phi in headings() {
            let h = run(phi, &[0.0, 90.0, 180.0, 270.0], Method::Auto);
            assert_eq!(h.method, Method::Four);
            assert!(
                angdiff(h.heading_deg, phi) < 1e-9,
                "four {phi}: {}",
                h.heading_deg
            );
            assert!((0.0..360.0).contains(&h.heading_deg));
            let bias = 5.0 * D / 3600.0;
            assert!((h.bias - bias).abs() < 1e-9 * bias, "{}", h.bias);
            assert!((h.earth_rate_h / h.expected_earth_rate_h - 1.0).abs() < 1e-12);
            assert!(h.warnings.is_empty(), "{:?}", h.warnings);
            assert!(h.sigma_deg < 1e-9, "{}", h.sigma_deg);
            for pos in [
                &[0.0, 120.0, 240.0][..],
                &[0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0],
                &[10.0, 100.0, 250.0],
            ] {
                let h = run(phi, pos, Method::Multi);
                assert_eq!(h.method, Method::Multi);
                assert!(
                    angdiff(h.heading_deg, phi) < 1e-9,
                    "multi {phi} {pos:?}: {}",
                    h.heading_deg
                );
            }
        }
    }

    #[test]
    fn two_position_gives_both_candidates() {
        for phi in headings() {
            // exactly on the axis the two candidates meet and cos φ carries no
            // first-order information: skip the exact axes of the 0/180 pair
            for th1 in [0.0, 90.0] {
                let sinv = libm::sin((phi + th1).to_radians()).abs();
                if sinv < 1e-4 {
                    continue;
                }
                let h = run(phi, &[th1, th1 + 180.0], Method::Auto);
                assert_eq!(h.method, Method::Two);
                assert_eq!(h.candidates_deg.len(), 2);
                let best = h
                    .candidates_deg
                    .iter()
                    .map(|&c| angdiff(c, phi))
                    .fold(f64::INFINITY, f64::min);
                assert!(best < 1e-9, "two {phi} at {th1}: {:?}", h.candidates_deg);
                // the other candidate is the mirror: φ2 = −φ1 − 2θ1
                let [c1, c2] = [h.candidates_deg[0], h.candidates_deg[1]];
                assert!(angdiff(c1 + c2, -2.0 * th1) < 1e-9);
                assert!(h.warnings.iter().any(|w| w.contains("cannot tell")));
            }
        }
    }

    #[test]
    fn drift_recovered_with_revisit() {
        let positions = [0.0, 90.0, 180.0, 270.0, 0.0];
        for phi in [37.0, 200.0, 0.0, 270.0] {
            let r = sim(phi, &positions, |c| {
                c.drift_deg_h_per_h = 3.0;
                c.drift_period_s = 1000.0;
            });
            let rate: Vec<f64> = r.iter().map(|x| x.0).collect();
            let t: Vec<f64> = r.iter().map(|x| x.1).collect();
            let pos: Vec<Option<f64>> = r.iter().map(|x| x.2).collect();
            let h = northfind(&rate, &t, &pos, &cfg(Method::Auto)).unwrap();
            assert_eq!(h.method, Method::Four);
            let want = 3.0 / 3600.0 * D / 3600.0;
            let d = h.drift_per_s.unwrap();
            assert!((d - want).abs() < 1e-9 * want, "{d} vs {want}");
            assert!(
                angdiff(h.heading_deg, phi) < 1e-9,
                "{phi}: {}",
                h.heading_deg
            );
            // without the revisit the drift biases the heading
            let n = pos
                .iter()
                .rposition(|p| p.is_some() && *p != Some(0.0))
                .unwrap()
                + 1;
            let h4 = northfind(&rate[..n], &t[..n], &pos[..n], &cfg(Method::Auto)).unwrap();
            assert!(h4.drift_per_s.is_none());
            assert!(angdiff(h4.heading_deg, phi) > 1e-3);
        }
    }

    /// A turning rate of 18 °/s added to the samples between dwells.
    fn turning(r: &[(f64, f64, Option<f64>, f64)]) -> Vec<f64> {
        r.iter()
            .map(|x| if x.2.is_none() { x.0 + 18.0 * D } else { x.0 })
            .collect()
    }

    #[test]
    fn dwell_detection_without_pos() {
        let positions = [0.0, 90.0, 180.0, 270.0];
        for phi in [37.0, 180.0, 300.0] {
            let r = sim(phi, &positions, |_| {});
            let rate = turning(&r);
            let t: Vec<f64> = r.iter().map(|x| x.1).collect();
            let a = cfg(Method::Auto).expected_earth_rate();
            let d = detect_dwells(&rate, 50.0, &positions, a, DEFAULT_SETTLE_S).unwrap();
            assert_eq!(d.len(), 4);
            for (k, w) in d.iter().enumerate() {
                assert_eq!(w.angle_deg, positions[k]);
                // every sample used is at rest at that position
                assert!(r[w.start..w.end].iter().all(|x| x.2 == Some(positions[k])));
                assert!(w.end - w.start > 800, "{w:?}");
            }
            let h = from_dwells(&rate, &t, &d, &cfg(Method::Auto)).unwrap();
            assert!(angdiff(h.heading_deg, phi) < 1e-9);
            let e = detect_dwells(&rate, 50.0, &positions[..3], a, 2.0).unwrap_err();
            assert!(
                matches!(
                    e,
                    NorthError::DwellCount {
                        found: 4,
                        expected: 3,
                        ..
                    }
                ),
                "{e}"
            );
            assert!(e.to_string().contains("0.0–"), "{e}");
        }
    }

    #[test]
    fn dwell_detection_with_noise() {
        let positions = [0.0, 90.0, 180.0, 270.0, 0.0];
        let r = sim(37.0, &positions, |c| {
            c.arw_deg_sqrt_h = 0.05;
            c.bias_instability_deg_h = 0.05;
            c.spikes_per_min = 2.0;
            c.spike_amplitude_lsb = 200.0;
            c.quantize = true;
        });
        let rate = turning(&r);
        let a = cfg(Method::Auto).expected_earth_rate();
        let d = detect_dwells(&rate, 50.0, &positions, a, DEFAULT_SETTLE_S).unwrap();
        assert_eq!(d.len(), 5);
        for (k, w) in d.iter().enumerate() {
            assert!(r[w.start..w.end].iter().all(|x| x.2 == Some(positions[k])));
        }
    }

    #[test]
    fn continuous_rotation() {
        let a = cfg(Method::Auto).expected_earth_rate();
        for phi in [0.0, 37.0, 90.0, 181.0, 270.0, 359.9] {
            let n = 20_000;
            let th: Vec<Option<f64>> = (0..n).map(|i| Some(i as f64 * 0.06)).collect();
            let rate: Vec<f64> = th
                .iter()
                .map(|t| 3.0 + a * libm::cos((phi + t.unwrap()).to_radians()))
                .collect();
            let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
            let h = northfind(&rate, &t, &th, &cfg(Method::Auto)).unwrap();
            assert!(h.continuous);
            assert!(
                angdiff(h.heading_deg, phi) < 1e-9,
                "{phi}: {}",
                h.heading_deg
            );
        }
    }

    #[test]
    fn uncertainty_and_earth_rate_warning() {
        let r = sim(37.0, &[0.0, 90.0, 180.0, 270.0], |c| {
            c.arw_deg_sqrt_h = 0.05
        });
        let rate: Vec<f64> = r.iter().map(|x| x.0).collect();
        let t: Vec<f64> = r.iter().map(|x| x.1).collect();
        let pos: Vec<Option<f64>> = r.iter().map(|x| x.2).collect();
        let h = northfind(&rate, &t, &pos, &cfg(Method::Auto)).unwrap();
        assert!(h.sigma_deg > 0.0 && h.sigma_deg < 20.0, "{}", h.sigma_deg);
        assert!(angdiff(h.heading_deg, 37.0) < 5.0 * h.sigma_deg);
        assert!(h.warnings.is_empty(), "{:?}", h.warnings);
        // a wrong latitude: the estimated Earth rate disagrees
        let wrong = NorthConfig {
            lat_deg: 70.0,
            ..cfg(Method::Auto)
        };
        let h = northfind(&rate, &t, &pos, &wrong).unwrap();
        assert!(
            h.warnings.iter().any(|w| w.contains("differs")),
            "{:?}",
            h.warnings
        );
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let r = sim(37.0, &[0.0, 90.0, 180.0, 270.0], |_| {});
        let rate: Vec<f64> = r.iter().map(|x| x.0).collect();
        let t: Vec<f64> = r.iter().map(|x| x.1).collect();
        let pos: Vec<Option<f64>> = r.iter().map(|x| x.2).collect();
        let bad = NorthConfig {
            lat_deg: 89.5,
            ..cfg(Method::Auto)
        };
        assert_eq!(
            northfind(&rate, &t, &pos, &bad),
            Err(NorthError::Latitude(89.5))
        );
        let one: Vec<Option<f64>> = pos.iter().map(|p| p.map(|_| 0.0)).collect();
        let e = northfind(&rate, &t, &one, &cfg(Method::Auto)).unwrap_err();
        assert!(matches!(e, NorthError::TooFewPositions { .. }), "{e}");
        let near: Vec<Option<f64>> = pos.iter().map(|p| p.map(|a| a / 27.0)).collect();
        let e = northfind(&rate, &t, &near, &cfg(Method::Auto)).unwrap_err();
        assert!(matches!(e, NorthError::NotSpread { .. }), "{e}");
        assert!(e.to_string().contains("not spread enough"));
        let e = northfind(&rate, &t, &pos, &cfg(Method::Two)).unwrap_err();
        assert!(matches!(e, NorthError::NotSpread { .. }), "{e}");
        let r3 = sim(37.0, &[0.0, 90.0, 180.0], |_| {});
        let p3: Vec<Option<f64>> = r3.iter().map(|x| x.2).collect();
        let rt3: Vec<f64> = r3.iter().map(|x| x.0).collect();
        let t3: Vec<f64> = r3.iter().map(|x| x.1).collect();
        let e = northfind(&rt3, &t3, &p3, &cfg(Method::Four)).unwrap_err();
        assert!(
            matches!(e, NorthError::TooFewPositions { needed: 4, .. }),
            "{e}"
        );
        let mut nan = pos.clone();
        nan[5] = Some(f64::NAN);
        assert!(matches!(
            northfind(&rate, &t, &nan, &cfg(Method::Auto)),
            Err(NorthError::BadAngle(_))
        ));
        let none = vec![None; pos.len()];
        assert_eq!(
            northfind(&rate, &t, &none, &cfg(Method::Auto)),
            Err(NorthError::NoDwells)
        );
    }
}
