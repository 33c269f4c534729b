//! The sensor's internal output filter ([`SensorFilter`]).
//!
//! Real gyros smooth their output before it is sampled or sent: MEMS parts
//! have a digital low-pass or an averaging decimator, FOGs an analogue
//! anti-alias filter and a digital one. Both flatten the white-noise slope
//! of the Allan deviation at the shortest averaging times, which a
//! noise-term fit must cope with.
//!
//! # The two filters
//!
//! * **Moving average** of L samples, `y_n = (1/L)·Σ_{j<L} x_{n−j}`, with L
//!   the nearest whole length to the requested −3 dB bandwidth f:
//!   `L = max(1, round(c·f_s/f))`, `c = 0.442946…` the root of
//!   sin(πx)/(πx) = 1/√2. The −3 dB frequency of the L-tap average is
//!   c·f_s/L for large L (0.4430·f_s/L at L = 100, 0.4449·f_s/L at L = 10);
//!   for short ones it is higher: 0.25·f_s at L = 2, 0.155·f_s at L = 3.
//!   L = 1 is no filter ([`moving_average_len`]).
//! * **First-order low-pass** of −3 dB bandwidth f_c: the continuous RC
//!   filter (time constant 1/(2π·f_c)) sampled at f_s, discretised exactly
//!   (step invariance): `y_n = y_{n−1} + a·(x_n − y_{n−1})`, a = 1 − p,
//!   pole p = e^(−2π·f_c/f_s) ([`low_pass_pole`]). After a unit step at
//!   sample 0 (the state 0 before it) the output at sample n − 1 is
//!   1 − p^n, the RC step response at t = n/f_s. Filtered white noise has
//!   the autocorrelation p^|k| of white noise through the continuous filter,
//!   sampled; the digital −3 dB frequency is f_c within 3.5 % up to
//!   f_c = f_s/10, and there is none below Nyquist from f_c = 0.2805·f_s
//!   on (p = 3 − √8: the attenuation at f_s/2 is then less than 3 dB, as
//!   for a MEMS gyro sampled near its filter's band edge).
//!
//! Both have DC gain exactly 1 (a constant passes unchanged, and the
//! long-τ Allan deviation, i.e. ARW, bias instability and RRW, is kept);
//! the bandwidth must be positive and below the Nyquist frequency f_s/2
//! ([`super::SimConfig::validate`]).
//!
//! # State and start-up
//!
//! Each filter starts as if its input had been constant at its first value
//! forever (the sensor was on before the record began): the moving
//! average's window is filled with x_0, the low-pass state is x_0. So
//! there is no turn-on transient and a constant is passed unchanged from
//! the first sample. The state is carried from block to block, so the
//! output does not depend on how the record is cut.
//!
//! The moving average keeps a running sum of its window; the sum is
//! recomputed from the window every L samples, so rounding errors do not
//! accumulate over long records (the output equals the direct L-term mean
//! to a few ulps).

use std::fmt;
use std::str::FromStr;

/// c in f_3dB ≈ c·f_s/L for an L-sample moving average: the root of
/// sin(πx)/(πx) = 1/√2.
pub const MOVING_AVERAGE_BANDWIDTH_FACTOR: f64 = 0.442_946_470_689_452_3;

/// The sensor's internal filter, applied to the output before quantisation
/// (see the [module docs](self)).
///
/// Written and parsed (`FromStr`, `Display`) as `none`, `ma:HZ` or
/// `lowpass:HZ`.
///
/// # Examples
/// ```
/// use fogkit::sim::filter::SensorFilter;
/// let f: SensorFilter = "lowpass:40".parse().unwrap();
/// assert_eq!(f, SensorFilter::LowPass { bandwidth_hz: 40.0 });
/// assert_eq!(f.to_string(), "lowpass:40");
/// assert_eq!("none".parse::<SensorFilter>().unwrap(), SensorFilter::None);
/// assert!("ma:fast".parse::<SensorFilter>().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SensorFilter {
    /// No filter: the output is the sum of the components.
    #[default]
    None,
    /// A moving average of L samples with −3 dB bandwidth ≈
    /// `bandwidth_hz` ([`moving_average_len`]).
    MovingAverage {
        /// Requested −3 dB bandwidth, Hz.
        bandwidth_hz: f64,
    },
    /// A first-order low-pass of −3 dB bandwidth `bandwidth_hz` (the
    /// sampled RC filter, [`low_pass_pole`]).
    LowPass {
        /// −3 dB bandwidth of the continuous filter, Hz.
        bandwidth_hz: f64,
    },
}

impl SensorFilter {
    /// The bandwidth, Hz; `None` without a filter.
    pub fn bandwidth_hz(&self) -> Option<f64> {
        match *self {
            SensorFilter::None => None,
            SensorFilter::MovingAverage { bandwidth_hz }
            | SensorFilter::LowPass { bandwidth_hz } => Some(bandwidth_hz),
        }
    }
}

impl fmt::Display for SensorFilter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SensorFilter::None => f.write_str("none"),
            SensorFilter::MovingAverage { bandwidth_hz } => write!(f, "ma:{bandwidth_hz}"),
            SensorFilter::LowPass { bandwidth_hz } => write!(f, "lowpass:{bandwidth_hz}"),
        }
    }
}

impl FromStr for SensorFilter {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "none" {
            return Ok(SensorFilter::None);
        }
        let bad = || format!("expected none, ma:HZ or lowpass:HZ, got '{s}'");
        let (kind, hz) = s.split_once(':').ok_or_else(bad)?;
        let bandwidth_hz: f64 = hz.trim().parse().map_err(|_| bad())?;
        match kind {
            "ma" => Ok(SensorFilter::MovingAverage { bandwidth_hz }),
            "lowpass" => Ok(SensorFilter::LowPass { bandwidth_hz }),
            _ => Err(bad()),
        }
    }
}

/// The length L of the moving average with −3 dB bandwidth nearest
/// `bandwidth_hz` at `sample_rate_hz`: max(1, round(c·f_s/f)),
/// c = [`MOVING_AVERAGE_BANDWIDTH_FACTOR`].
///
/// # Examples
/// ```
/// use fogkit::sim::filter::moving_average_len;
/// assert_eq!(moving_average_len(4.43, 100.0), 10);
/// assert_eq!(moving_average_len(49.0, 100.0), 1);
/// ```
pub fn moving_average_len(bandwidth_hz: f64, sample_rate_hz: f64) -> usize {
    let l = libm::round(MOVING_AVERAGE_BANDWIDTH_FACTOR * sample_rate_hz / bandwidth_hz);
    if l.is_finite() && l > 1.0 {
        l as usize
    } else {
        1
    }
}

/// The pole p = e^(−2π·f_c/f_s) of the first-order low-pass of −3 dB
/// bandwidth `bandwidth_hz` at `sample_rate_hz`; the update is
/// y += (1 − p)·(x − y).
///
/// # Examples
/// ```
/// use fogkit::sim::filter::low_pass_pole;
/// let p = low_pass_pole(10.0, 100.0);
/// assert!((p - (-0.2 * std::f64::consts::PI).exp()).abs() < 1e-15);
/// ```
pub fn low_pass_pole(bandwidth_hz: f64, sample_rate_hz: f64) -> f64 {
    libm::exp(-2.0 * std::f64::consts::PI * bandwidth_hz / sample_rate_hz)
}

/// The running state of one filter on one signal.
#[derive(Debug, Clone)]
pub(crate) enum FilterState {
    /// Pass-through (no filter, or a moving average of one sample).
    Identity,
    /// A moving average over `window` (a ring; `pos` the oldest sample).
    MovingAverage {
        window: Vec<f64>,
        pos: usize,
        sum: f64,
        started: bool,
    },
    /// The one-pole low-pass: y += a·(x − y).
    LowPass { a: f64, y: f64, started: bool },
}

impl FilterState {
    /// The state of `filter` at `sample_rate_hz`, before the first sample.
    pub(crate) fn new(filter: &SensorFilter, sample_rate_hz: f64) -> FilterState {
        match *filter {
            SensorFilter::None => FilterState::Identity,
            SensorFilter::MovingAverage { bandwidth_hz } => {
                let l = moving_average_len(bandwidth_hz, sample_rate_hz);
                if l == 1 {
                    FilterState::Identity
                } else {
                    FilterState::MovingAverage {
                        window: vec![0.0; l],
                        pos: 0,
                        sum: 0.0,
                        started: false,
                    }
                }
            }
            SensorFilter::LowPass { bandwidth_hz } => FilterState::LowPass {
                a: 1.0 - low_pass_pole(bandwidth_hz, sample_rate_hz),
                y: 0.0,
                started: false,
            },
        }
    }

    /// Filter the next `x.len()` samples in place.
    pub(crate) fn apply(&mut self, x: &mut [f64]) {
        let Some(&x0) = x.first() else { return };
        match self {
            FilterState::Identity => {}
            FilterState::MovingAverage {
                window,
                pos,
                sum,
                started,
            } => {
                let l = window.len();
                let inv = 1.0 / l as f64;
                if !*started {
                    window.fill(x0);
                    *sum = x0 * l as f64;
                    *started = true;
                }
                for v in x.iter_mut() {
                    let old = std::mem::replace(&mut window[*pos], *v);
                    *pos += 1;
                    if *pos == l {
                        *pos = 0;
                        // Re-sum the window (oldest first) so that the
                        // running sum does not drift.
                        *sum = window.iter().sum();
                    } else {
                        *sum += *v - old;
                    }
                    *v = *sum * inv;
                }
            }
            FilterState::LowPass { a, y, started } => {
                let (a, mut s) = (*a, if *started { *y } else { x0 });
                for v in x.iter_mut() {
                    s += a * (*v - s);
                    *v = s;
                }
                (*y, *started) = (s, true);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(f: SensorFilter, fs: f64, x: &[f64]) -> Vec<f64> {
        let mut st = FilterState::new(&f, fs);
        let mut y = x.to_vec();
        st.apply(&mut y);
        y
    }

    #[test]
    fn constant_passes_unchanged() {
        let x = vec![236.25; 5000];
        for f in [
            SensorFilter::MovingAverage { bandwidth_hz: 1.0 },
            SensorFilter::MovingAverage { bandwidth_hz: 7.0 },
            SensorFilter::LowPass { bandwidth_hz: 10.0 },
            SensorFilter::LowPass { bandwidth_hz: 40.0 },
        ] {
            for v in run(f, 100.0, &x) {
                assert!((v - 236.25).abs() < 1e-12, "{f}: {v}");
            }
        }
    }

    #[test]
    fn moving_average_impulse_response_is_l_samples_of_1_over_l() {
        // 100 Hz, 4.43 Hz: L = 10.
        let f = SensorFilter::MovingAverage { bandwidth_hz: 4.43 };
        assert_eq!(moving_average_len(4.43, 100.0), 10);
        // The first sample sets the history: start from 0, impulse at 1.
        let mut x = vec![0.0; 40];
        x[1] = 1.0;
        let y = run(f, 100.0, &x);
        for (i, v) in y.iter().enumerate() {
            let want = if (1..=10).contains(&i) { 0.1 } else { 0.0 };
            assert!((v - want).abs() < 1e-15, "sample {i}: {v}");
        }
        // L from the bandwidth: c·fs/L.
        assert_eq!(moving_average_len(0.442_946_5, 100.0), 100);
        assert_eq!(moving_average_len(20.0, 100.0), 2);
        assert_eq!(moving_average_len(30.0, 100.0), 1);
    }

    #[test]
    fn low_pass_step_response_is_1_minus_p_to_the_n() {
        let fs = 100.0;
        let f = SensorFilter::LowPass { bandwidth_hz: 5.0 };
        let p = low_pass_pole(5.0, fs);
        assert!((p - (-std::f64::consts::PI / 10.0).exp()).abs() < 1e-15);
        // State 0 (first sample 0), unit step from sample 1 on.
        let mut x = vec![1.0; 200];
        x[0] = 0.0;
        let y = run(f, fs, &x);
        assert_eq!(y[0], 0.0);
        for (n, v) in y.iter().enumerate().skip(1) {
            let want = 1.0 - p.powi(n as i32);
            assert!((v - want).abs() < 1e-14, "n {n}: {v} vs {want}");
        }
        // The RC response at t = n/fs: 1 − e^(−2π·f_c·t).
        let t = 20.0 / fs;
        assert!((y[20] - (1.0 - (-2.0 * std::f64::consts::PI * 5.0 * t).exp())).abs() < 1e-14);
    }

    #[test]
    fn blocks_stream_exactly() {
        let x: Vec<f64> = (0..5000)
            .map(|i| ((i * 7919) % 1013) as f64 - 500.0)
            .collect();
        for f in [
            SensorFilter::MovingAverage { bandwidth_hz: 0.3 },
            SensorFilter::LowPass { bandwidth_hz: 3.0 },
        ] {
            let whole = run(f, 100.0, &x);
            let mut st = FilterState::new(&f, 100.0);
            let mut out = Vec::new();
            for c in x.chunks(333) {
                let mut c = c.to_vec();
                st.apply(&mut c);
                out.extend(c);
            }
            assert_eq!(out, whole, "{f}");
        }
        // The re-summed running mean equals the direct mean.
        let l = moving_average_len(0.3, 100.0);
        let y = run(SensorFilter::MovingAverage { bandwidth_hz: 0.3 }, 100.0, &x);
        for (i, v) in y.iter().enumerate() {
            let want: f64 = (0..l).map(|j| x[i.saturating_sub(j)]).sum::<f64>() / l as f64;
            assert!((v - want).abs() < 1e-10, "sample {i}");
        }
    }

    #[test]
    fn parse_and_print() {
        for s in ["none", "ma:2.5", "lowpass:40"] {
            let f: SensorFilter = s.parse().unwrap();
            assert_eq!(f.to_string(), s);
        }
        for s in ["", "ma", "ma:", "lp:3", "lowpass:x", "none:3"] {
            assert!(s.parse::<SensorFilter>().is_err(), "{s}");
        }
        assert_eq!(
            "ma:-1".parse::<SensorFilter>(),
            Ok(SensorFilter::MovingAverage { bandwidth_hz: -1.0 }),
            "the range is checked by validate"
        );
    }
}
