//! Is this a raw static record? Two checks on the rate that tell when the
//! noise terms will not mean what a datasheet means.
//!
//! Both work on the first differences d_i = x_{i+1} − x_i of the rate,
//! which remove the bias, the drift and the slow noise (bias instability,
//! rate random walk) and leave the fast part, where white rate noise (the
//! angle random walk) dominates a gyro sampled at 100 Hz and above:
//!
//! * **Spikes.** The differences of Gaussian noise are Gaussian. Their
//!   robust scale is s = 1.4826·MAD (median absolute deviation from the
//!   median, on at most [`SCALE_SAMPLE`] evenly spaced differences); a
//!   difference beyond [`SPIKE_SIGMA`]·s (probability about 1e-15 for
//!   Gaussian noise) is a jump. The record is *spiky* when the jumps carry
//!   more than [`SPIKE_SHARE`] of the sum of squared differences: then the
//!   white part of the curve, and so N, is set by the spikes. A record
//!   whose MAD is 0 (output quantised coarser than its noise) is not
//!   judged.
//! * **Smoothing.** For white rate noise the lag-1 autocorrelation of the
//!   differences is exactly −1/2 (d_i and d_{i+1} share x_{i+1} with
//!   opposite signs). Smoothing or an internal low-pass filter correlates
//!   neighbouring samples and raises it (a 2-sample average gives 0, the
//!   paper's five-point smoother +0.07); angle quantisation (white phase
//!   noise) lowers it (−2/3). The record is *smoothed* when it exceeds
//!   −1/2 by more than [`SMOOTH_MARGIN`] (and by five standard errors,
//!   1/√n each); pairs that hold a jump are left out.

use crate::despike::MAD_TO_SIGMA;
use crate::stats::median;

/// Differences used for the robust scale, at most.
pub const SCALE_SAMPLE: usize = 1 << 20;

/// A difference beyond this many robust standard deviations is a jump.
pub const SPIKE_SIGMA: f64 = 8.0;

/// Share of the squared differences carried by jumps above which the
/// record is called spiky.
pub const SPIKE_SHARE: f64 = 0.01;

/// How far above −1/2 the lag-1 autocorrelation of the differences may
/// be before the record is called smoothed.
pub const SMOOTH_MARGIN: f64 = 0.05;

/// The checks' findings on one record.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordChecks {
    /// Rate samples looked at.
    pub samples: usize,
    /// Jumps: differences beyond [`SPIKE_SIGMA`] robust standard
    /// deviations (None when the robust scale is 0 or there are fewer than
    /// 3 samples).
    pub jumps: Option<usize>,
    /// Share of the squared differences carried by the jumps.
    pub jump_share: Option<f64>,
    /// Lag-1 autocorrelation of the differences, jump pairs left out
    /// (−1/2 for white rate noise).
    pub diff_lag1: Option<f64>,
}

impl RecordChecks {
    /// Run both checks on `rate` (finite samples).
    ///
    /// # Examples
    /// ```
    /// use fogkit::allan::checks::RecordChecks;
    /// let mut s = 3u64;
    /// let mut white: Vec<f64> = (0..50_000)
    ///     .map(|_| {
    ///         (0..12).map(|_| {
    ///             s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ///             (s >> 11) as f64 / (1u64 << 53) as f64
    ///         }).sum::<f64>() - 6.0
    ///     })
    ///     .collect();
    /// let c = RecordChecks::of(&white);
    /// assert!(c.warnings().is_empty());
    /// assert!((c.diff_lag1.unwrap() + 0.5).abs() < 0.02);
    /// // 50 spikes of 100 sigma: spiky
    /// for i in 0..50 { white[i * 997] += 100.0; }
    /// assert!(RecordChecks::of(&white).spiky());
    /// // a two-sample average: smoothed
    /// let smooth: Vec<f64> = white.windows(2).map(|w| (w[0] + w[1]) / 2.0).collect();
    /// assert!(RecordChecks::of(&smooth).smoothed());
    /// ```
    pub fn of(rate: &[f64]) -> RecordChecks {
        let n = rate.len();
        let mut out = RecordChecks {
            samples: n,
            jumps: None,
            jump_share: None,
            diff_lag1: None,
        };
        if n < 3 {
            return out;
        }
        let nd = n - 1;
        let d = |i: usize| rate[i + 1] - rate[i];
        // robust centre and scale on evenly spaced differences
        let step = nd.div_ceil(SCALE_SAMPLE).max(1);
        let mut sample: Vec<f64> = (0..nd).step_by(step).map(d).collect();
        let med = median(&mut sample).unwrap_or(0.0);
        for v in sample.iter_mut() {
            *v = (*v - med).abs();
        }
        let scale = MAD_TO_SIGMA * median(&mut sample).unwrap_or(0.0);
        let limit = SPIKE_SIGMA * scale;
        let is_jump = |v: f64| scale > 0.0 && (v - med).abs() > limit;
        // jumps and their share; lag-1 autocorrelation without them
        let (mut jumps, mut sum_all, mut sum_jump) = (0usize, 0.0f64, 0.0f64);
        let (mut s1, mut s11, mut s01, mut pairs) = (0.0f64, 0.0f64, 0.0f64, 0usize);
        let mut prev: Option<f64> = None;
        for i in 0..nd {
            let v = d(i) - med;
            sum_all += v * v;
            if is_jump(v + med) {
                jumps += 1;
                sum_jump += v * v;
                prev = None;
                continue;
            }
            s1 += v;
            s11 += v * v;
            if let Some(p) = prev {
                s01 += p * v;
                pairs += 1;
            }
            prev = Some(v);
        }
        if scale > 0.0 {
            out.jumps = Some(jumps);
            out.jump_share = (sum_all > 0.0).then(|| sum_jump / sum_all);
        }
        let kept = (nd - jumps) as f64;
        if pairs >= 2 && kept > 0.0 {
            let mean = s1 / kept;
            let var = s11 / kept - mean * mean;
            if var > 0.0 {
                out.diff_lag1 = Some((s01 / pairs as f64 - mean * mean) / var);
            }
        }
        out
    }

    /// Whether the jumps carry more than [`SPIKE_SHARE`] of the short-term
    /// variance.
    pub fn spiky(&self) -> bool {
        self.jump_share.is_some_and(|s| s > SPIKE_SHARE)
    }

    /// Whether neighbouring samples are correlated beyond white noise.
    pub fn smoothed(&self) -> bool {
        let margin = SMOOTH_MARGIN.max(5.0 / (self.samples.max(1) as f64).sqrt());
        self.diff_lag1.is_some_and(|r| r > -0.5 + margin)
    }

    /// One-line warnings, each with what to do; empty for a record that
    /// looks raw and static.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if self.spiky() {
            w.push(format!(
                "the record looks spiky: {} sample-to-sample jumps beyond {SPIKE_SIGMA} robust sigma carry {:.0} % of the short-term variance, \
                 so the white part of the curve (and N) describes the spikes as much as the gyro: despike first \
                 (`fogkit compensate IN --detrend none --smooth none -o d.csv`, then `fogkit allan d.csv --column despiked`)",
                self.jumps.unwrap_or(0),
                100.0 * self.jump_share.unwrap_or(0.0)
            ));
        }
        if self.smoothed() {
            w.push(format!(
                "the record looks smoothed or filtered: the lag-1 correlation of its sample-to-sample differences is {:.3} (-0.5 for white rate noise), \
                 so the shortest taus do not show the gyro's angle random walk: use the raw output (for `fogkit compensate` output, \
                 `--smooth none` or the `despiked` column); an internal filter of the sensor does the same",
                self.diff_lag1.unwrap_or(f64::NAN)
            ));
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn white(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                (0..12)
                    .map(|_| {
                        s = s
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        (s >> 11) as f64 / (1u64 << 53) as f64
                    })
                    .sum::<f64>()
                    - 6.0
            })
            .collect()
    }

    #[test]
    fn white_noise_is_neither() {
        for seed in 1..5 {
            let c = RecordChecks::of(&white(100_000, seed));
            assert!(!c.spiky() && !c.smoothed(), "{c:?}");
            assert_eq!(c.jumps, Some(0));
        }
    }

    #[test]
    fn sg5_smoothing_is_seen() {
        let x = white(100_000, 9);
        let y: Vec<f64> = x
            .windows(5)
            .map(|w| (-3.0 * w[0] + 12.0 * w[1] + 17.0 * w[2] + 12.0 * w[3] - 3.0 * w[4]) / 35.0)
            .collect();
        let c = RecordChecks::of(&y);
        assert!(c.smoothed(), "{c:?}");
        // closed form of the kernel's differences: h = [-3,15,5,-5,-15,3]/35,
        // lag-1 autocorrelation Σh_k h_(k+1) / Σh_k² = 35/518
        assert!((c.diff_lag1.unwrap() - 35.0 / 518.0).abs() < 0.02, "{c:?}");
    }

    #[test]
    fn white_phase_noise_is_not_smoothed() {
        // rate = differences of white phase: lag-1 of its differences -2/3
        let p = white(100_001, 4);
        let r: Vec<f64> = p.windows(2).map(|w| w[1] - w[0]).collect();
        let c = RecordChecks::of(&r);
        assert!(
            !c.smoothed() && (c.diff_lag1.unwrap() + 2.0 / 3.0).abs() < 0.02,
            "{c:?}"
        );
    }

    #[test]
    fn degenerate_records() {
        assert_eq!(RecordChecks::of(&[]).warnings(), Vec::<String>::new());
        let c = RecordChecks::of(&[1.0; 100]);
        assert_eq!(c.jumps, None);
        assert!(c.warnings().is_empty());
        assert!(RecordChecks::of(&[1.0, 2.0]).warnings().is_empty());
    }
}
