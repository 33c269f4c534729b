//! Tau grids: which averaging factors m (tau = m·tau0) a curve is computed at.
//!
//! The grids of `fogkit allan --taus` (CLI.md): `octave` (m = 1, 2, 4, …),
//! `decade` (m = 1, 2, 4 × 10^k), `all` (every m), `log:N` (N log-spaced m
//! per decade, rounded, duplicates removed) and an explicit list of taus in
//! seconds, each rounded to the nearest whole m. Every grid stops at the
//! largest m for which the deviation still has at least one term
//! ([`max_factor`]).

use std::fmt;
use std::str::FromStr;

use super::{AllanError, DataKind, DevKind};

/// The longest record the `all` grid runs on without being forced (the
/// CLI's `--force`, the Python package's `force=True`): every m is a pass
/// over the whole record, so the work grows as n²/2 (measured on the
/// project's 2-core machine: 3.3 s for 2·10⁴ samples, 5.6 s for 4·10⁴,
/// 19 s for 8·10⁴ under load; 436 s for 3.6·10⁵).
pub const ALL_TAUS_MAX_SAMPLES: usize = 50_000;

/// The largest `N` accepted in `log:N`.
pub const MAX_LOG_PER_DECADE: u32 = 1_000_000;

/// A tau grid, as given to `--taus`.
#[derive(Debug, Clone, PartialEq)]
pub enum TauGrid {
    /// m = 1, 2, 4, 8, …
    Octave,
    /// m = 1, 2, 4, 10, 20, 40, 100, …
    Decade,
    /// Every m = 1, 2, 3, …
    All,
    /// `log:N`: m = round(10^(k/N)) for k = 0, 1, 2, …, duplicates removed.
    Log(u32),
    /// Explicit taus in seconds, each rounded to the nearest whole m.
    Seconds(Vec<f64>),
}

impl FromStr for TauGrid {
    type Err = AllanError;

    /// Parses `octave`, `decade`, `all`, `log:N` or a comma-separated list
    /// of taus in seconds (`1,10,100`).
    ///
    /// # Examples
    ///
    /// ```
    /// use fogkit::allan::TauGrid;
    /// assert_eq!("log:10".parse::<TauGrid>().unwrap(), TauGrid::Log(10));
    /// assert_eq!("1, 10".parse::<TauGrid>().unwrap(), TauGrid::Seconds(vec![1.0, 10.0]));
    /// assert!("log:0".parse::<TauGrid>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Self, AllanError> {
        let spec = s.trim();
        let bad = |reason: String| AllanError::InvalidTauGrid {
            spec: s.to_string(),
            reason,
        };
        match spec {
            "octave" => return Ok(TauGrid::Octave),
            "decade" => return Ok(TauGrid::Decade),
            "all" => return Ok(TauGrid::All),
            _ => {}
        }
        if let Some(n) = spec.strip_prefix("log:") {
            let n: u32 = n.trim().parse().map_err(|_| {
                bad(format!(
                    "'{n}' is not a whole number of taus per decade (e.g. log:10)"
                ))
            })?;
            if n == 0 {
                return Err(bad(
                    "log:N needs N >= 1 taus per decade, got log:0".to_string()
                ));
            }
            if n > MAX_LOG_PER_DECADE {
                return Err(bad(format!(
                    "log:N takes at most {MAX_LOG_PER_DECADE} taus per decade (use 'all' for every m)"
                )));
            }
            return Ok(TauGrid::Log(n));
        }
        if spec.is_empty() {
            return Err(bad(
                "expected octave, decade, all, log:N or a list of taus in seconds".to_string(),
            ));
        }
        let mut taus = Vec::new();
        for item in spec.split(',') {
            let item = item.trim();
            let t: f64 = item.parse().map_err(|_| {
                bad(format!(
                    "'{item}' is not a tau in seconds (expected octave, decade, all, log:N or a list like 1,10,100)"
                ))
            })?;
            if !(t.is_finite() && t > 0.0) {
                return Err(bad(format!(
                    "tau {item} s must be a positive, finite number of seconds"
                )));
            }
            taus.push(t);
        }
        Ok(TauGrid::Seconds(taus))
    }
}

impl fmt::Display for TauGrid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TauGrid::Octave => f.write_str("octave"),
            TauGrid::Decade => f.write_str("decade"),
            TauGrid::All => f.write_str("all"),
            TauGrid::Log(n) => write!(f, "log:{n}"),
            TauGrid::Seconds(t) => {
                for (i, v) in t.iter().enumerate() {
                    if i > 0 {
                        f.write_str(",")?;
                    }
                    write!(f, "{v}")?;
                }
                Ok(())
            }
        }
    }
}

/// Phase (integrated angle) points of a record of `n_samples` samples:
/// `n_samples + 1` for rate input (x_0 = 0 is prepended), `n_samples` for
/// angle input.
pub fn phase_len(n_samples: usize, data: DataKind) -> usize {
    match data {
        DataKind::Rate => n_samples.saturating_add(1),
        DataKind::Angle => n_samples,
    }
}

/// Number of terms ("#" in Stable32) of `kind` at averaging factor `m` on
/// `n_phase` phase points (NIST SP 1065 §5): adev ⌊(N−1)/m⌋−1, oadev N−2m,
/// mdev/tdev N−3m+1, hdev ⌊(N−1)/m⌋−2, ohdev N−3m, totdev N−2.
/// Zero when the deviation is not defined there (or m = 0).
///
/// # Examples
///
/// ```
/// use fogkit::allan::{taus::n_terms, DevKind};
/// assert_eq!(n_terms(DevKind::Oadev, 1001, 128), 745);
/// assert_eq!(n_terms(DevKind::Mdev, 1001, 128), 618);
/// assert_eq!(n_terms(DevKind::Hdev, 1001, 128), 5);
/// ```
pub fn n_terms(kind: DevKind, n_phase: usize, m: usize) -> usize {
    if m == 0 || n_phase == 0 {
        return 0;
    }
    let n = n_phase;
    match kind {
        DevKind::Adev => ((n - 1) / m).saturating_sub(1),
        DevKind::Oadev => n.saturating_sub(2 * m),
        DevKind::Mdev | DevKind::Tdev => (n + 1).saturating_sub(3 * m),
        DevKind::Hdev => ((n - 1) / m).saturating_sub(2),
        DevKind::Ohdev => n.saturating_sub(3 * m),
        DevKind::Totdev => {
            if n >= 3 && m < n {
                n - 2
            } else {
                0
            }
        }
    }
}

/// The largest averaging factor at which `kind` has at least one term on
/// `n_phase` phase points; 0 if there is none.
///
/// adev/oadev need N ≥ 2m+1, mdev/tdev N ≥ 3m, hdev/ohdev N ≥ 3m+1. totdev
/// always has N−2 terms; its reflected extension (SP 1065 §5.2.11) reaches
/// m = N−1, which is where allantools stops too (Stable32 stops at T/2).
///
/// # Examples
///
/// ```
/// use fogkit::allan::{taus::max_factor, DevKind};
/// assert_eq!(max_factor(DevKind::Oadev, 1001), 500);
/// assert_eq!(max_factor(DevKind::Mdev, 1001), 333);
/// assert_eq!(max_factor(DevKind::Ohdev, 1001), 333);
/// assert_eq!(max_factor(DevKind::Totdev, 1001), 1000);
/// assert_eq!(max_factor(DevKind::Oadev, 2), 0);
/// ```
pub fn max_factor(kind: DevKind, n_phase: usize) -> usize {
    let n = n_phase;
    match kind {
        DevKind::Adev | DevKind::Oadev => n.saturating_sub(1) / 2,
        DevKind::Mdev | DevKind::Tdev => {
            if n >= 3 {
                n / 3
            } else {
                0
            }
        }
        DevKind::Hdev | DevKind::Ohdev => n.saturating_sub(1) / 3,
        DevKind::Totdev => {
            if n >= 3 {
                n - 1
            } else {
                0
            }
        }
    }
}

/// The fewest phase points for which `kind` has one term at m = 1.
pub fn min_phase_len(kind: DevKind) -> usize {
    match kind {
        DevKind::Hdev | DevKind::Ohdev => 4,
        _ => 3,
    }
}

fn unit_word(data: DataKind) -> &'static str {
    match data {
        DataKind::Rate => "rate",
        DataKind::Angle => "angle",
    }
}

/// Checks that `kind` has at least one term on a record of `n_samples`
/// samples and returns its largest averaging factor.
pub(crate) fn check_record(
    kind: DevKind,
    n_samples: usize,
    data: DataKind,
) -> Result<usize, AllanError> {
    let max_m = max_factor(kind, phase_len(n_samples, data));
    if max_m == 0 {
        let min_phase = min_phase_len(kind);
        let min_samples = match data {
            DataKind::Rate => min_phase - 1,
            DataKind::Angle => min_phase,
        };
        return Err(AllanError::TooFewSamples {
            kind,
            n_samples,
            min_samples,
            unit: unit_word(data),
        });
    }
    Ok(max_m)
}

/// Round half away from zero, as an averaging factor (saturating).
fn round_factor(v: f64) -> usize {
    let r = (v + 0.5).floor();
    if r <= 0.0 {
        0
    } else if r >= usize::MAX as f64 {
        usize::MAX
    } else {
        r as usize
    }
}

impl TauGrid {
    /// The averaging factors m of this grid for `kind` on a record of
    /// `n_samples` samples of `data` taken every `tau0_s` seconds,
    /// ascending and without duplicates, up to [`max_factor`].
    ///
    /// Errors: `tau0_s` not positive and finite; a record too short for any
    /// tau ([`AllanError::TooFewSamples`], with the minimum); for explicit
    /// taus, one that rounds to m = 0 (below the sample period) or exceeds
    /// the deviation's reach on this record.
    ///
    /// # Examples
    ///
    /// ```
    /// use fogkit::allan::{DataKind, DevKind, TauGrid};
    /// let ms = TauGrid::Octave.factors(DevKind::Oadev, 1001, DataKind::Angle, 1.0).unwrap();
    /// assert_eq!(ms, vec![1, 2, 4, 8, 16, 32, 64, 128, 256]);
    /// let ms = TauGrid::Decade.factors(DevKind::Mdev, 1000, DataKind::Rate, 0.01).unwrap();
    /// assert_eq!(ms, vec![1, 2, 4, 10, 20, 40, 100, 200]);
    /// let ms = TauGrid::Seconds(vec![0.1, 1.0, 1.004]).factors(DevKind::Oadev, 1000, DataKind::Rate, 0.01).unwrap();
    /// assert_eq!(ms, vec![10, 100]);
    /// ```
    pub fn factors(
        &self,
        kind: DevKind,
        n_samples: usize,
        data: DataKind,
        tau0_s: f64,
    ) -> Result<Vec<usize>, AllanError> {
        if !(tau0_s.is_finite() && tau0_s > 0.0) {
            return Err(AllanError::InvalidSamplePeriod(tau0_s));
        }
        let max_m = check_record(kind, n_samples, data)?;
        let mut ms: Vec<usize> = Vec::new();
        match self {
            TauGrid::Octave => {
                let mut m = 1usize;
                while m <= max_m {
                    ms.push(m);
                    match m.checked_mul(2) {
                        Some(v) => m = v,
                        None => break,
                    }
                }
            }
            TauGrid::Decade => {
                let mut p = 1usize;
                'outer: loop {
                    for k in [1usize, 2, 4] {
                        match p.checked_mul(k) {
                            Some(m) if m <= max_m => ms.push(m),
                            _ => break 'outer,
                        }
                    }
                    match p.checked_mul(10) {
                        Some(v) => p = v,
                        None => break,
                    }
                }
            }
            TauGrid::All => ms.extend(1..=max_m),
            TauGrid::Log(n) => {
                if *n == 0 {
                    return Err(AllanError::InvalidTauGrid {
                        spec: "log:0".to_string(),
                        reason: "log:N needs N >= 1 taus per decade, got log:0".to_string(),
                    });
                }
                let per = f64::from(*n);
                let mut k: u64 = 0;
                loop {
                    let m = round_factor(10f64.powf(k as f64 / per));
                    if m > max_m {
                        break;
                    }
                    if ms.last() != Some(&m) {
                        ms.push(m);
                    }
                    k += 1;
                }
            }
            TauGrid::Seconds(taus) => {
                for &t in taus {
                    if !(t.is_finite() && t > 0.0) {
                        return Err(AllanError::InvalidTauGrid {
                            spec: self.to_string(),
                            reason: format!(
                                "tau {t} s must be a positive, finite number of seconds"
                            ),
                        });
                    }
                    let m = round_factor(t / tau0_s);
                    // the pipeline issue: a tau below the sample period is
                    // bad input (not rounded up to one period)
                    if m == 0 || t < tau0_s * (1.0 - 1e-9) {
                        return Err(AllanError::TauBelowSamplePeriod { tau_s: t, tau0_s });
                    }
                    if m > max_m {
                        return Err(AllanError::TauBeyondRecord {
                            tau_s: t,
                            kind,
                            n_samples,
                            max_tau_s: max_m as f64 * tau0_s,
                            max_m,
                        });
                    }
                    ms.push(m);
                }
                ms.sort_unstable();
                ms.dedup();
            }
        }
        Ok(ms)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_round_trip() {
        for s in ["octave", "decade", "all", "log:7", "1,10,100", "0.5"] {
            let g: TauGrid = s.parse().unwrap();
            assert_eq!(g.to_string(), s);
        }
    }

    #[test]
    fn parse_errors() {
        for s in [
            "", "log:0", "log:x", "log:-3", "1,,2", "1,-2", "0", "nan", "inf", "octaves",
        ] {
            let e = s.parse::<TauGrid>().unwrap_err();
            assert!(matches!(e, AllanError::InvalidTauGrid { .. }), "{s}: {e:?}");
        }
        let msg = "log:0".parse::<TauGrid>().unwrap_err().to_string();
        assert!(msg.contains("log:0") && msg.contains("N >= 1"), "{msg}");
    }

    #[test]
    fn log_grid_rounds_and_dedups() {
        let ms = TauGrid::Log(10)
            .factors(DevKind::Oadev, 10_000, DataKind::Angle, 1.0)
            .unwrap();
        assert_eq!(
            &ms[..16],
            &[1, 2, 3, 4, 5, 6, 8, 10, 13, 16, 20, 25, 32, 40, 50, 63]
        );
        assert!(ms.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(*ms.last().unwrap(), 3981);
        let ms = TauGrid::Log(1)
            .factors(DevKind::Oadev, 10_000, DataKind::Angle, 1.0)
            .unwrap();
        assert_eq!(ms, vec![1, 10, 100, 1000]);
    }

    #[test]
    fn every_grid_stops_at_one_term() {
        for kind in DevKind::ALL {
            for n_phase in 3..60usize {
                let Ok(ms) = TauGrid::All.factors(kind, n_phase, DataKind::Angle, 1.0) else {
                    assert!(n_phase < min_phase_len(kind));
                    continue;
                };
                let last = *ms.last().unwrap();
                assert!(n_terms(kind, n_phase, last) >= 1, "{kind} {n_phase}");
                assert_eq!(n_terms(kind, n_phase, last + 1), 0, "{kind} {n_phase}");
                assert_eq!(ms.len(), last);
            }
        }
    }

    #[test]
    fn too_few_samples_names_the_minimum() {
        let e = TauGrid::Octave
            .factors(DevKind::Ohdev, 2, DataKind::Rate, 1.0)
            .unwrap_err();
        assert_eq!(
            e,
            AllanError::TooFewSamples {
                kind: DevKind::Ohdev,
                n_samples: 2,
                min_samples: 3,
                unit: "rate"
            }
        );
        assert!(e.to_string().contains("at least 3"), "{e}");
        let e = TauGrid::Octave
            .factors(DevKind::Oadev, 2, DataKind::Angle, 1.0)
            .unwrap_err();
        assert!(e.to_string().contains("at least 3 are needed"), "{e}");
        assert!(TauGrid::Octave
            .factors(DevKind::Oadev, 2, DataKind::Rate, 1.0)
            .is_ok());
    }

    #[test]
    fn explicit_taus_are_checked() {
        let g = TauGrid::Seconds(vec![0.004]);
        let e = g
            .factors(DevKind::Oadev, 1000, DataKind::Rate, 0.01)
            .unwrap_err();
        assert!(
            matches!(e, AllanError::TauBelowSamplePeriod { .. }),
            "{e:?}"
        );
        // 0.006 s is below the 0.01 s period too; 0.014 s rounds to m = 1.
        let g = TauGrid::Seconds(vec![0.006]);
        assert!(g
            .factors(DevKind::Oadev, 1000, DataKind::Rate, 0.01)
            .is_err());
        let g = TauGrid::Seconds(vec![0.014, 0.01, 0.02]);
        assert_eq!(
            g.factors(DevKind::Oadev, 1000, DataKind::Rate, 0.01)
                .unwrap(),
            vec![1, 2]
        );
        let g = TauGrid::Seconds(vec![5.0, 5.004]);
        assert_eq!(
            g.factors(DevKind::Oadev, 1000, DataKind::Rate, 0.01)
                .unwrap(),
            vec![500]
        );
        let g = TauGrid::Seconds(vec![1.0, 5.01]);
        let e = g
            .factors(DevKind::Oadev, 1000, DataKind::Rate, 0.01)
            .unwrap_err();
        assert!(
            matches!(e, AllanError::TauBeyondRecord { max_m: 500, .. }),
            "{e:?}"
        );
        assert!(e.to_string().contains("beyond the record"), "{e}");
        assert!(matches!(
            TauGrid::Octave.factors(DevKind::Oadev, 1000, DataKind::Rate, 0.0),
            Err(AllanError::InvalidSamplePeriod(_))
        ));
    }

    #[test]
    fn octave_and_decade_on_phase_dat() {
        let oct = TauGrid::Octave
            .factors(DevKind::Hdev, 1001, DataKind::Angle, 1.0)
            .unwrap();
        assert_eq!(oct, vec![1, 2, 4, 8, 16, 32, 64, 128, 256]);
        let dec = TauGrid::Decade
            .factors(DevKind::Totdev, 1001, DataKind::Angle, 1.0)
            .unwrap();
        assert_eq!(dec, vec![1, 2, 4, 10, 20, 40, 100, 200, 400, 1000]);
    }
}
