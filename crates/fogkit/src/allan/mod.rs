//! The Allan-deviation family (NIST SP 1065), tau grids, equivalent degrees
//! of freedom, confidence intervals and noise identification.

use std::fmt;
use std::str::FromStr;

pub mod checks;
pub mod chi2;
pub mod ci;
pub mod curve;
pub mod dev;
pub mod edf;
pub mod fit;
pub mod noise_id;
pub mod taus;

/// Which deviation of the Allan family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DevKind {
    /// Non-overlapping Allan deviation.
    Adev,
    /// Overlapping Allan deviation.
    Oadev,
    /// Modified Allan deviation.
    Mdev,
    /// Non-overlapping Hadamard deviation.
    Hdev,
    /// Overlapping Hadamard deviation.
    Ohdev,
    /// Time deviation, τ·mdev/√3.
    Tdev,
    /// Total deviation.
    Totdev,
}

impl DevKind {
    /// All kinds, in CLI order.
    pub const ALL: [DevKind; 7] = [
        DevKind::Oadev,
        DevKind::Adev,
        DevKind::Mdev,
        DevKind::Hdev,
        DevKind::Ohdev,
        DevKind::Tdev,
        DevKind::Totdev,
    ];

    /// The CLI name, e.g. `oadev`.
    pub fn name(&self) -> &'static str {
        match self {
            DevKind::Adev => "adev",
            DevKind::Oadev => "oadev",
            DevKind::Mdev => "mdev",
            DevKind::Hdev => "hdev",
            DevKind::Ohdev => "ohdev",
            DevKind::Tdev => "tdev",
            DevKind::Totdev => "totdev",
        }
    }
}

impl fmt::Display for DevKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for DevKind {
    type Err = String;
    /// A [`name`](DevKind::name), in any case (`OADEV`, `Oadev`).
    ///
    /// ```
    /// use fogkit::allan::DevKind;
    /// assert_eq!("Oadev".parse::<DevKind>(), "oadev".parse::<DevKind>());
    /// assert!("OADEV".parse::<DevKind>().is_ok());
    /// assert!("allan".parse::<DevKind>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Self, String> {
        DevKind::ALL
            .iter()
            .copied()
            .find(|k| k.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| format!("unknown deviation '{s}': expected one of oadev, adev, mdev, hdev, ohdev, tdev, totdev"))
    }
}

/// What the samples are: rates (allantools' "freq") or integrated angle
/// (allantools' "phase").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataKind {
    /// Rate samples (fractional frequency for clocks).
    Rate,
    /// Integrated angle samples (phase for clocks).
    Angle,
}

pub use dev::{
    deviation, deviation_finite, deviation_on_grid, deviation_phase, rate_to_phase,
    try_rate_to_phase, DevPoint, FinitePhase,
};
pub use taus::TauGrid;

/// Errors of the deviation and tau-grid functions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AllanError {
    /// The sample period is not a positive finite number of seconds.
    #[error("sample period must be a positive, finite number of seconds, got {0}")]
    InvalidSamplePeriod(f64),
    /// A sample is NaN or infinite.
    #[error("sample {index} is not a finite number ({value})")]
    NonFinite {
        /// Index of the first offending sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The record is too short for even the smallest averaging factor.
    #[error(
        "too few samples for {kind}: {n_samples} {unit} samples, at least {min_samples} are needed"
    )]
    TooFewSamples {
        /// The deviation asked for.
        kind: DevKind,
        /// Samples in the record.
        n_samples: usize,
        /// The minimum number of samples for one term at m = 1.
        min_samples: usize,
        /// `rate` or `angle`.
        unit: &'static str,
    },
    /// An explicit tau rounds to m = 0.
    #[error("tau {tau_s} s is below the sample period {tau0_s} s")]
    TauBelowSamplePeriod {
        /// The requested tau, s.
        tau_s: f64,
        /// The sample period, s.
        tau0_s: f64,
    },
    /// An explicit tau is longer than the deviation can reach on this record.
    #[error(
        "tau {tau_s} s is beyond the record: {kind} of {n_samples} samples reaches at most tau = {max_tau_s} s (m = {max_m})"
    )]
    TauBeyondRecord {
        /// The requested tau, s.
        tau_s: f64,
        /// The deviation asked for.
        kind: DevKind,
        /// Samples in the record.
        n_samples: usize,
        /// The longest tau with at least one term, s.
        max_tau_s: f64,
        /// Its averaging factor.
        max_m: usize,
    },
    /// An averaging factor is 0 or too large for the record.
    #[error("averaging factor m = {m} is out of range for {kind} on {n_phase} phase points (1 <= m <= {max_m})")]
    FactorOutOfRange {
        /// The offending factor.
        m: usize,
        /// The deviation asked for.
        kind: DevKind,
        /// Phase points of the record.
        n_phase: usize,
        /// The largest valid factor.
        max_m: usize,
    },
    /// A `--taus` specification that does not parse.
    #[error("invalid tau grid '{spec}': {reason}")]
    InvalidTauGrid {
        /// The text given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The deviation overflowed f64 (finite samples whose differences or
    /// sums exceed about 1.8e308).
    #[error("{kind} at tau {tau_s} s overflows ({dev}): the values or their differences exceed the f64 range (about 1.8e308); scale the input down")]
    Overflow {
        /// The deviation.
        kind: DevKind,
        /// The tau, s.
        tau_s: f64,
        /// The deviation computed (inf or NaN).
        dev: f64,
    },
    /// A confidence interval could not be formed.
    #[error("{kind} at tau {tau_s} s: confidence interval: {reason}")]
    Interval {
        /// The deviation.
        kind: DevKind,
        /// The tau, s.
        tau_s: f64,
        /// Why.
        reason: String,
    },
}

/// Uniforms in [−0.5, 0.5) from a 64-bit LCG (Knuth's MMIX constants),
/// for the unit tests of this module's parts.
#[cfg(test)]
pub(crate) fn test_uniforms(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
        .collect()
}
