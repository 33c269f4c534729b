//! Chi-square confidence intervals of Allan-family deviations.
//!
//! For an estimate σ̂ with ν equivalent degrees of freedom, ν·σ̂²/σ² is
//! χ²(ν)-distributed, so the two-sided interval at confidence `ci` is
//! `σ̂·√(ν/χ²((1+ci)/2; ν)) ≤ σ ≤ σ̂·√(ν/χ²((1−ci)/2; ν))`
//! (NIST SP 1065, 2008, section on confidence intervals). Stable32 prints exactly these bounds with
//! ci = 0.683 (checked on its PHASE.DAT results for all seven kinds,
//! including the last τ with 5–6 terms: no single-sided bound and no clamp
//! of the EDF to the term count there).

use super::chi2::{chi2_quantile, Chi2Error};
use super::edf::{edf, EdfError};
use super::DevKind;
use thiserror::Error;

/// Errors of the confidence-interval functions.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum CiError {
    /// The confidence level must lie strictly between 0 and 1.
    #[error("confidence level must be in (0, 1), got {0}")]
    InvalidConfidence(f64),
    /// The EDF must be finite and > 0.
    #[error("equivalent degrees of freedom must be finite and > 0, got {0}")]
    InvalidEdf(f64),
    /// The deviation must be finite and ≥ 0.
    #[error("deviation must be finite and >= 0, got {0}")]
    InvalidDeviation(f64),
    /// The EDF could not be computed.
    #[error(transparent)]
    Edf(#[from] EdfError),
    /// The chi-square quantile failed (not expected for valid inputs).
    #[error(transparent)]
    Chi2(#[from] Chi2Error),
}

/// A deviation with its confidence bounds and the EDF they came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Equivalent degrees of freedom used.
    pub edf: f64,
}

/// Two-sided chi-square confidence interval `(lo, hi)` of a deviation `dev`
/// with `edf` degrees of freedom at confidence `ci` ∈ (0, 1)
/// (NIST SP 1065): `lo = dev·√(edf/χ²((1+ci)/2))`,
/// `hi = dev·√(edf/χ²((1−ci)/2))`.
///
/// # Examples
/// ```
/// use fogkit::allan::ci::confidence_interval;
/// // Stable32, PHASE.DAT, ADEV at AF 128 (white FM, EDF 36/8.5):
/// // 2.6481e-02 ≤ 3.3855e-02 ≤ 5.5744e-02.
/// let (lo, hi) = confidence_interval(3.3855e-2, 36.0 / 8.5, 0.683).unwrap();
/// assert!((lo / 2.6481e-2 - 1.0).abs() < 1e-3);
/// assert!((hi / 5.5744e-2 - 1.0).abs() < 1e-3);
/// ```
pub fn confidence_interval(dev: f64, edf: f64, ci: f64) -> Result<(f64, f64), CiError> {
    check_level(edf, ci)?;
    if !(dev.is_finite() && dev >= 0.0) {
        return Err(CiError::InvalidDeviation(dev));
    }
    let iv = Bounds::for_edf(edf, ci)?.apply(dev)?;
    Ok((iv.lo, iv.hi))
}

/// A confidence level in (0, 1) and a finite positive EDF, in that order.
fn check_level(edf: f64, ci: f64) -> Result<(), CiError> {
    if !(ci > 0.0 && ci < 1.0) {
        return Err(CiError::InvalidConfidence(ci));
    }
    if !(edf.is_finite() && edf > 0.0) {
        return Err(CiError::InvalidEdf(edf));
    }
    Ok(())
}

/// What the bounds of a deviation at one τ need besides the deviation:
/// the EDF and the two χ² quantiles. They depend on the noise type, m, the
/// record length and the level only, so they can be found while the
/// deviation is computed; [`Bounds::apply`] then gives the interval of
/// [`interval`], bit for bit.
///
/// # Examples
/// ```
/// use fogkit::allan::{ci::{interval, Bounds}, DevKind};
/// let b = Bounds::of(DevKind::Oadev, 0, 16, 1001, 0.683).unwrap();
/// assert_eq!(b.apply(0.25).unwrap(), interval(DevKind::Oadev, 0.25, 0, 16, 1001, 0.683).unwrap());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    edf: f64,
    chi_hi: f64,
    chi_lo: f64,
}

impl Bounds {
    /// The EDF ([`edf`]) of a `kind` deviation at averaging factor `m` with
    /// `n_phase` phase points and noise type `alpha`, and its quantiles at
    /// confidence `ci`.
    pub fn of(
        kind: DevKind,
        alpha: i32,
        m: usize,
        n_phase: usize,
        ci: f64,
    ) -> Result<Bounds, CiError> {
        let e = edf(kind, alpha, m, n_phase)?;
        check_level(e, ci)?;
        Bounds::for_edf(e, ci)
    }

    /// The quantiles for a checked EDF and level.
    fn for_edf(edf: f64, ci: f64) -> Result<Bounds, CiError> {
        let chi_hi = chi2_quantile(0.5 * (1.0 + ci), edf)?;
        let chi_lo = chi2_quantile(0.5 * (1.0 - ci), edf)?;
        Ok(Bounds {
            edf,
            chi_hi,
            chi_lo,
        })
    }

    /// The EDF.
    pub fn edf(&self) -> f64 {
        self.edf
    }

    /// The interval of the deviation `dev` (finite, ≥ 0).
    pub fn apply(&self, dev: f64) -> Result<Interval, CiError> {
        if !(dev.is_finite() && dev >= 0.0) {
            return Err(CiError::InvalidDeviation(dev));
        }
        let (edf, chi_hi, chi_lo) = (self.edf, self.chi_hi, self.chi_lo);
        let lo = dev * (edf / chi_hi).sqrt();
        // χ² quantiles of tiny EDFs can underflow to 0: the bound is then +∞.
        let hi = if chi_lo > 0.0 {
            dev * (edf / chi_lo).sqrt()
        } else {
            f64::INFINITY
        };
        Ok(Interval { lo, hi, edf })
    }
}

/// EDF ([`edf`]) and confidence interval of a `kind` deviation `dev` at
/// averaging factor `m` with `n_phase` phase points and noise type `alpha`.
///
/// # Examples
/// ```
/// use fogkit::allan::{ci::interval, DevKind};
/// // Stable32, PHASE.DAT, total deviation at AF 16: 5.7732e-02 … 6.6839e-02.
/// let iv = interval(DevKind::Totdev, 6.1788e-2, 0, 16, 1001, 0.683).unwrap();
/// assert!((iv.lo / 5.7732e-2 - 1.0).abs() < 1e-3);
/// assert!((iv.hi / 6.6839e-2 - 1.0).abs() < 1e-3);
/// ```
pub fn interval(
    kind: DevKind,
    dev: f64,
    alpha: i32,
    m: usize,
    n_phase: usize,
    ci: f64,
) -> Result<Interval, CiError> {
    let e = edf(kind, alpha, m, n_phase)?;
    let (lo, hi) = confidence_interval(dev, e, ci)?;
    Ok(Interval { lo, hi, edf: e })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_bracket_and_narrow_with_edf() {
        let mut prev = f64::INFINITY;
        for &e in &[0.5, 2.0, 10.0, 100.0, 1e4, 1e6] {
            let (lo, hi) = confidence_interval(1.0, e, 0.683).unwrap();
            assert!(lo < 1.0 && hi > 1.0, "edf={e}");
            assert!(hi - lo < prev);
            prev = hi - lo;
        }
        // Large EDF: half-width ≈ z/√(2ν).
        let (lo, hi) = confidence_interval(1.0, 1e6, 0.683).unwrap();
        assert!(((hi - lo) / 2.0 - 1.00045 / (2e6f64).sqrt()).abs() < 1e-6);
    }

    #[test]
    fn one_dof_exact() {
        // ν = 1: χ² quantiles are squared normal quantiles.
        let (lo, hi) = confidence_interval(2.0, 1.0, 0.5).unwrap();
        let z_hi = 1.150_349_380_376_008; // Φ⁻¹(0.875)
        let z_lo = 0.318_639_363_964_375; // Φ⁻¹(0.5625)
        assert!((lo - 2.0 / z_hi).abs() < 1e-12);
        assert!((hi - 2.0 / z_lo).abs() < 1e-12);
    }

    #[test]
    fn errors() {
        assert!(matches!(
            confidence_interval(1.0, 5.0, 0.0),
            Err(CiError::InvalidConfidence(_))
        ));
        assert!(matches!(
            confidence_interval(1.0, 5.0, 1.0),
            Err(CiError::InvalidConfidence(_))
        ));
        assert!(matches!(
            confidence_interval(1.0, 5.0, f64::NAN),
            Err(CiError::InvalidConfidence(_))
        ));
        assert!(matches!(
            confidence_interval(1.0, 0.0, 0.5),
            Err(CiError::InvalidEdf(_))
        ));
        assert!(matches!(
            confidence_interval(-1.0, 5.0, 0.5),
            Err(CiError::InvalidDeviation(_))
        ));
        assert!(matches!(
            interval(DevKind::Adev, 1.0, 0, 0, 10, 0.5),
            Err(CiError::Edf(EdfError::ZeroAveragingFactor))
        ));
        assert_eq!(confidence_interval(0.0, 5.0, 0.9).unwrap(), (0.0, 0.0));
    }
}
