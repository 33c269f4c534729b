//! A FOG simulator with ground truth (PAPER.md §2 eq. 1, §5; CLI.md
//! `fogkit simulate`).
//!
//! # Model
//!
//! Output in LSB, scale factor D in LSB per °/s (rates in °/h are
//! multiplied by D/3600), sample i at t = i/f_s:
//!
//! ```text
//! rate = F[true_rate + bias + trend + noise + spike]     (then quantised)
//! true_rate = D·ω_ie·cos L·cos(φ + θ(t))                  (paper eq. 1)
//! bias  = ω0 + Σ_k GM_k(t) + RRW(t)
//! noise = white rate noise (ARW) [+ quantisation error]
//! trend = c·(temp(t) − T0)
//! spike = sum of the disturbance spikes active at t
//! ```
//!
//! * **True rate**: ω_ie = [`crate::units::EARTH_RATE_DEG_H`] °/h, L the
//!   latitude, φ the heading of the sensitive axis, θ the turntable angle
//!   (0 without positions; rate·t, mod 360°, with continuous rotation
//!   `rotation_deg_s`, reported in `pos` on every sample). With the
//!   sensitive axis tilted by α out of the horizontal plane
//!   (`axis_tilt_deg`), true_rate = D·ω_ie·(cos L·cos α·cos(φ + θ) +
//!   sin L·sin α) + D·sin α·dθ/dt: the turns show in the output (which is
//!   how a log without a `pos` column reveals them), the vertical Earth
//!   rate is a constant. A turn about the vertical adds no rate on a
//!   horizontal sensitive axis: during a turn only θ (linear in time)
//!   changes.
//! * **ARW** N (°/√h): white noise of per-sample standard deviation
//!   σ = N·60/√Ts °/h (Ts in s), so that the Allan deviation is
//!   σ(τ) = σ·sqrt(Ts/τ) = N/√τ (IEEE 952, τ in h).
//! * **Bias instability** B (°/h): a comb of first-order Gauss–Markov
//!   processes, one per half decade of correlation time, each of standard
//!   deviation B·sqrt(ln 10/(2π)) ≈ 0.605·B, which makes the Allan
//!   deviation flat at B·sqrt(2 ln 2/π) ≈ 0.664·B (see [`flicker`]). The
//!   slowest process has the first half-decade T ≥ `flicker_span` ×
//!   `duration_s`. With the default 1 the expected floor sags over the
//!   last decade of τ: 1.7–4.5 % low at τ = duration/3 and up to 6.3 % at
//!   duration/2, depending on where the duration falls between half
//!   decades; with 100, as for real flicker that goes on beyond the
//!   record, it is within 0.5 % of 0.664·B to the end (4 more processes).
//! * **RRW** K (°/h/√h): a random walk with steps of standard deviation
//!   K·sqrt(Ts)/60 °/h per sample, starting at 0: σ(τ) = K·sqrt(τ/3)
//!   (IEEE 952).
//! * **Drift**: the temperature is a triangle wave, starting at
//!   T0 = `temp_base_c`, rising by `temp_swing_c` over half a period
//!   `drift_period_s`, falling back over the other half; the trend is
//!   c·(temp − T0) with c = drift·(P/2)/(3600·swing) (°/h per °C), so its
//!   slope is ±`drift_deg_h_per_h` (°/h per hour), changing sign every half
//!   period. `temp` is reported when drift is on.
//! * **Spikes**: Poisson arrivals at `spikes_per_min` (exponential gaps,
//!   the start of a spike is the first sample at or after its arrival
//!   time), each of sign ± with probability 1/2, height
//!   A·U(0.6, 1.4) with A = `spike_amplitude_lsb`, held for 1, 2 or 3
//!   samples (equally likely). Overlapping spikes add.
//! * **Sensor filter** F (`filter`): none, a moving average or a
//!   first-order low-pass of a given −3 dB bandwidth ([`filter`]), applied
//!   to the sensor's signal before quantisation. It is linear, so it is
//!   applied to each component separately with the same filter (its own
//!   state per component, carried across blocks): the truth columns
//!   `true_rate`, `bias`, `trend`, `noise` are the *filtered* components
//!   (`noise` is coloured at short τ) and, with `spike`, still sum to the
//!   output. DC gain 1: the long-τ noise terms are unchanged. The spikes
//!   are *not* filtered: they are the paper's disturbance spikes of the
//!   recorded output (1–3 samples wide, eq. 7's outliers), added after the
//!   sensor's filter — a disturbance that went through the filter would
//!   be spread over its memory (≈ f_s/(2π f_c) samples), no longer the
//!   spike the model describes.
//! * **Quantisation** (`quantize`, `quantum_deg_s`): with `quantize`,
//!   rate = round(sum), half away from zero (values in (−0.5, 0.5) give
//!   +0); with a quantum q (°/s) the step is Δ = q·D LSB and
//!   rate = k·Δ, k = round(sum/Δ), a whole multiple of Δ (the quantum
//!   wins over `quantize`); when 1/Δ is a whole number r, rate is computed
//!   as k/r, the double nearest to the exact multiple (0.15 rather than
//!   3·0.05 = 0.15000000000000002). The sum is taken in the order
//!   `true_rate + bias + trend + noise + spike` (after the filter). The
//!   rounding error (rate − sum, within ±Δ/2; about white, variance
//!   Δ²/12) is put into the `noise` truth, so the truth columns still sum
//!   to `rate`: `true_rate + bias + trend + noise + spike == rate` up to
//!   f64 rounding (a few 1e-13 LSB, checked to 1e-9). Without quantisation
//!   `noise` is the (filtered) white noise alone.
//!
//! The Gauss–Markov processes start from their stationary distribution,
//! so the bias-instability part of `bias` has a random turn-on value
//! (standard deviation 0.605·B·√(number of processes), about 1.7·B for a
//! 90 s record at 100 Hz; 2.4·B for the 16 processes of
//! [`SimConfig::mems`]); the random walk starts at 0.
//!
//! # Reproducibility
//!
//! A seeded xoshiro256** generator ([`rng`]), normal deviates by a
//! ziggurat, `libm` for every transcendental function: the same
//! configuration gives the same bits on every machine (one exception:
//! 32-bit x86 without SSE2, where `libm` uses the x87 unit). Each component
//! has its own sub-stream ([`rng::stream_seed`]), so switching one on or
//! off does not change the others.
//!
//! # Streaming
//!
//! [`Simulator`] generates internally in blocks of 1024 samples and hands
//! samples out one at a time ([`Simulator::next_sample`], or as an
//! [`Iterator`]) or in chunks ([`Simulator::fill`]); memory use does not
//! depend on the record length.
//!
//! # Examples
//! ```
//! use fogkit::sim::{SimConfig, Simulator};
//! let cfg = SimConfig { duration_s: 1.0, ..SimConfig::paper() };
//! let mut sim = Simulator::new(&cfg)?;
//! let s = sim.next_sample().unwrap();
//! assert_eq!(s.t, 0.0);
//! assert_eq!(s.rate, s.rate.round()); // quantised
//! let sum = s.true_rate + s.bias + s.trend + s.noise + s.spike;
//! assert!((sum - s.rate).abs() < 1e-9);
//! assert_eq!(sim.count(), 99);
//! # Ok::<(), fogkit::sim::SimError>(())
//! ```

mod config;
pub mod filter;
mod flags;
pub mod flicker;
pub mod rng;

pub use config::{SimConfig, MAX_TERM_LSB, RANDOM_MARGIN};
pub use filter::SensorFilter;
pub use flags::{default_gyro, flag_names, Preset, SimFlags};

use crate::units::EARTH_RATE_DEG_H;
use filter::FilterState;
use flicker::FlickerComb;
use rng::Xoshiro256StarStar;

/// Why a configuration cannot be simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A field has a value outside its domain.
    #[error("invalid {name}: expected {expected}, got {}", short_num(*.value))]
    Invalid {
        /// The field name of [`SimConfig`].
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What the field must be.
        expected: &'static str,
    },
    /// Duration × sample rate rounds to zero samples.
    #[error("the record has no samples: {duration_s} s at {sample_rate_hz} Hz")]
    Empty {
        /// Requested duration, s.
        duration_s: f64,
        /// Requested sample rate, Hz.
        sample_rate_hz: f64,
    },
    /// More samples than the simulator supports.
    #[error("the record is too long: {samples} samples (at most {max})")]
    TooLong {
        /// Requested number of samples.
        samples: f64,
        /// The limit.
        max: f64,
    },
}

/// A value for a message: as usual (`30`, `-0.5`), but in exponent form
/// beyond 1e16 or below 1e-6 (`1e308`, not 309 digits).
fn short_num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() || (1e-6..1e16).contains(&a) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// One simulated sample with its ground truth, all rates in LSB.
///
/// `rate == true_rate + bias + trend + noise + spike` up to f64 rounding
/// (the quantisation error is part of `noise`; see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSample {
    /// Time, s (i / sample rate).
    pub t: f64,
    /// Gyro output, LSB (an integer when quantised).
    pub rate: f64,
    /// Earth-rate signal D·ω_ie·cos L·cos(φ + θ), LSB.
    pub true_rate: f64,
    /// Turn-on bias + bias instability + rate random walk, LSB.
    pub bias: f64,
    /// Temperature-driven trend, LSB.
    pub trend: f64,
    /// White rate noise plus the quantisation error, LSB.
    pub noise: f64,
    /// Disturbance spikes, LSB (0 between spikes).
    pub spike: f64,
    /// Temperature, °C, when drift is simulated.
    pub temp: Option<f64>,
    /// Turntable angle θ, degrees, while at rest; `None` while turning or
    /// without positions.
    pub pos: Option<f64>,
}

/// Samples per internal block.
const BLOCK: usize = 1024;

/// Sub-stream tags.
const TAG_ARW: u64 = 1;
const TAG_RRW: u64 = 2;
const TAG_SPIKE: u64 = 3;

/// One piece of the turntable schedule.
#[derive(Debug, Clone, Copy)]
enum Phase {
    /// At rest at θ (degrees) with the given true rate, until `end_s`.
    Rest {
        end_s: f64,
        theta_deg: f64,
        true_rate: f64,
    },
    /// Turning from θ0 to θ1 between `start_s` and `end_s`.
    Turn {
        start_s: f64,
        end_s: f64,
        theta0_deg: f64,
        theta1_deg: f64,
    },
}

impl Phase {
    fn end_s(&self) -> f64 {
        match *self {
            Phase::Rest { end_s, .. } | Phase::Turn { end_s, .. } => end_s,
        }
    }
}

/// The streaming simulator: built from a validated [`SimConfig`], yields
/// [`SimSample`]s in order.
#[derive(Debug, Clone)]
pub struct Simulator {
    cfg: SimConfig,
    len: u64,
    /// Index of the next sample handed out.
    next: u64,

    // Constants in output units.
    sample_rate_hz: f64,
    /// D·ω_ie·cos L, LSB.
    earth_lsb: f64,
    /// With a tilted axis: the vertical Earth rate it sees, LSB, and LSB
    /// per °/s of turntable rate (0 for a level axis).
    tilt_vertical_lsb: f64,
    tilt_turn_gain: f64,
    heading_rad: f64,
    bias0_lsb: f64,
    arw_sigma_lsb: f64,
    rrw_step_lsb: f64,
    /// Trend coefficient c, LSB per °C.
    trend_lsb_per_c: f64,
    drift_on: bool,
    spike_gap_mean_samples: f64,
    /// Output step, LSB: 1 with `quantize`, quantum·D with a quantum.
    step_lsb: Option<f64>,

    /// The sensor filter, one state per filtered component (true rate,
    /// bias, trend, noise; the output's spikes come after it).
    filters: Option<Box<[FilterState; 4]>>,

    // Random streams and process states.
    arw_rng: Xoshiro256StarStar,
    rrw_rng: Xoshiro256StarStar,
    rrw_state: f64,
    flicker: Option<FlickerComb>,
    spike_rng: Xoshiro256StarStar,
    /// Arrival time of the next spike, in samples.
    spike_arrival: f64,
    /// Spike values that spill over into the next block.
    spike_carry: [f64; 3],
    phases: Vec<Phase>,
    phase: usize,

    // The current block.
    block_start: u64,
    block_len: usize,
    buf: Block,
}

/// Column buffers of one block.
#[derive(Debug, Clone)]
struct Block {
    rate: Vec<f64>,
    true_rate: Vec<f64>,
    bias: Vec<f64>,
    trend: Vec<f64>,
    noise: Vec<f64>,
    spike: Vec<f64>,
    temp: Vec<f64>,
    pos: Vec<Option<f64>>,
}

impl Simulator {
    /// Validate `cfg` and prepare the simulation.
    ///
    /// # Examples
    /// ```
    /// use fogkit::sim::{SimConfig, Simulator};
    /// let sim = Simulator::new(&SimConfig::default()).unwrap();
    /// assert_eq!(sim.len(), 9000);
    /// let bad = SimConfig { sample_rate_hz: 0.0, ..SimConfig::default() };
    /// assert!(Simulator::new(&bad).is_err());
    /// ```
    pub fn new(cfg: &SimConfig) -> Result<Simulator, SimError> {
        cfg.validate()?;
        let len = cfg.len();
        let fs = cfg.sample_rate_hz;
        let ts = 1.0 / fs;
        let k = cfg.lsb_per_deg_h();
        let deg = std::f64::consts::PI / 180.0;
        let mut earth_lsb =
            cfg.scale_lsb_per_deg_s * (EARTH_RATE_DEG_H / 3600.0) * libm::cos(cfg.lat_deg * deg);
        // a sensitive axis tilted by α out of the horizontal plane sees
        // cos α of the horizontal Earth rate, sin α of the vertical one and
        // sin α of the turntable's own rate
        let (tilt_vertical_lsb, tilt_turn_gain) = if cfg.axis_tilt_deg != 0.0 {
            let a = cfg.axis_tilt_deg * deg;
            earth_lsb *= libm::cos(a);
            (
                cfg.scale_lsb_per_deg_s
                    * (EARTH_RATE_DEG_H / 3600.0)
                    * libm::sin(cfg.lat_deg * deg)
                    * libm::sin(a),
                cfg.scale_lsb_per_deg_s * libm::sin(a),
            )
        } else {
            (0.0, 0.0)
        };
        let heading_rad = cfg.heading_deg * deg;
        let seed = cfg.seed;

        // ARW: σ = N·60/√Ts °/h per sample (N in °/√h, Ts in s).
        let arw_sigma_lsb = cfg.arw_deg_sqrt_h * 60.0 / libm::sqrt(ts) * k;
        // RRW: step σ = K·√(Ts/3600) °/h (K in °/h/√h).
        let rrw_step_lsb = cfg.rrw_deg_h_sqrt_h * libm::sqrt(ts) / 60.0 * k;
        let flicker = (cfg.bias_instability_deg_h > 0.0).then(|| {
            FlickerComb::new(
                seed,
                cfg.bias_instability_deg_h * k,
                ts,
                cfg.duration_s,
                cfg.flicker_span,
            )
        });
        let step_lsb = match cfg.quantum_deg_s {
            Some(q) => Some(q * cfg.scale_lsb_per_deg_s),
            None => cfg.quantize.then_some(1.0),
        };
        let filters = (cfg.filter != SensorFilter::None)
            .then(|| Box::new(std::array::from_fn(|_| FilterState::new(&cfg.filter, fs))));
        let drift_on = cfg.drift_deg_h_per_h != 0.0;
        let trend_lsb_per_c = if drift_on {
            cfg.drift_deg_h_per_h * (cfg.drift_period_s / 2.0) / (3600.0 * cfg.temp_swing_c) * k
        } else {
            0.0
        };

        let mut spike_rng = Xoshiro256StarStar::for_stream(seed, TAG_SPIKE);
        let spike_gap_mean_samples = if cfg.spikes_per_min > 0.0 {
            60.0 * fs / cfg.spikes_per_min
        } else {
            f64::INFINITY
        };
        let spike_arrival = if spike_gap_mean_samples.is_finite() {
            spike_rng.exponential() * spike_gap_mean_samples
        } else {
            f64::INFINITY
        };

        let phases = build_schedule(cfg, earth_lsb, heading_rad);

        Ok(Simulator {
            cfg: cfg.clone(),
            len,
            next: 0,
            sample_rate_hz: fs,
            earth_lsb,
            tilt_vertical_lsb,
            tilt_turn_gain,
            heading_rad,
            bias0_lsb: cfg.bias_deg_h * k,
            arw_sigma_lsb,
            rrw_step_lsb,
            trend_lsb_per_c,
            drift_on,
            spike_gap_mean_samples,
            step_lsb,
            filters,
            arw_rng: Xoshiro256StarStar::for_stream(seed, TAG_ARW),
            rrw_rng: Xoshiro256StarStar::for_stream(seed, TAG_RRW),
            rrw_state: 0.0,
            flicker,
            spike_rng,
            spike_arrival,
            spike_carry: [0.0; 3],
            phases,
            phase: 0,
            block_start: 0,
            block_len: 0,
            buf: Block {
                rate: vec![0.0; BLOCK],
                true_rate: vec![0.0; BLOCK],
                bias: vec![0.0; BLOCK],
                trend: vec![0.0; BLOCK],
                noise: vec![0.0; BLOCK],
                spike: vec![0.0; BLOCK],
                temp: vec![0.0; BLOCK],
                pos: vec![None; BLOCK],
            },
        })
    }

    /// The configuration being simulated.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Total number of samples of the record.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// True for a record without samples (never, for a valid config).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Samples not yet handed out.
    pub fn remaining(&self) -> u64 {
        self.len - self.next
    }

    /// Whether samples carry a temperature (drift is simulated).
    pub fn has_temp(&self) -> bool {
        self.drift_on
    }

    /// Whether samples carry a turntable position (positions are given).
    pub fn has_pos(&self) -> bool {
        !self.cfg.positions_deg.is_empty() || self.cfg.rotation_deg_s != 0.0
    }

    /// The next sample, or `None` at the end of the record.
    ///
    /// # Examples
    /// ```
    /// use fogkit::sim::{SimConfig, Simulator};
    /// let cfg = SimConfig { duration_s: 0.05, ..SimConfig::default() };
    /// let mut sim = Simulator::new(&cfg).unwrap();
    /// let mut n = 0;
    /// while let Some(s) = sim.next_sample() {
    ///     assert_eq!(s.rate, s.true_rate); // clean gyro
    ///     n += 1;
    /// }
    /// assert_eq!(n, 5);
    /// ```
    #[inline]
    pub fn next_sample(&mut self) -> Option<SimSample> {
        if self.next >= self.len {
            return None;
        }
        if self.next >= self.block_start + self.block_len as u64 {
            self.generate_block();
        }
        let j = (self.next - self.block_start) as usize;
        let b = &self.buf;
        let s = SimSample {
            t: self.next as f64 / self.sample_rate_hz,
            rate: b.rate[j],
            true_rate: b.true_rate[j],
            bias: b.bias[j],
            trend: b.trend[j],
            noise: b.noise[j],
            spike: b.spike[j],
            temp: self.drift_on.then(|| b.temp[j]),
            pos: b.pos[j],
        };
        self.next += 1;
        Some(s)
    }

    /// Append up to `max` next samples to `out`; returns how many were
    /// appended (0 at the end of the record).
    ///
    /// # Examples
    /// ```
    /// use fogkit::sim::{SimConfig, Simulator};
    /// let mut sim = Simulator::new(&SimConfig::paper()).unwrap();
    /// let mut out = Vec::new();
    /// let mut total = 0;
    /// loop {
    ///     out.clear();
    ///     let n = sim.fill(&mut out, 4096);
    ///     if n == 0 { break; }
    ///     total += n;
    /// }
    /// assert_eq!(total, 9000);
    /// ```
    pub fn fill(&mut self, out: &mut Vec<SimSample>, max: usize) -> usize {
        let want = (max as u64).min(self.remaining()) as usize;
        out.reserve(want);
        for _ in 0..want {
            match self.next_sample() {
                Some(s) => out.push(s),
                None => break,
            }
        }
        want
    }

    /// Generate the block that starts at `self.next`.
    fn generate_block(&mut self) {
        let start = self.next;
        let n = (self.len - start).min(BLOCK as u64) as usize;
        self.block_start = start;
        self.block_len = n;
        let fs = self.sample_rate_hz;
        let b = &mut self.buf;

        // White noise.
        let noise = &mut b.noise[..n];
        if self.arw_sigma_lsb > 0.0 {
            let sd = self.arw_sigma_lsb;
            let mut rng = self.arw_rng.clone();
            for v in noise.iter_mut() {
                *v = sd * rng.normal();
            }
            self.arw_rng = rng;
        } else {
            noise.fill(0.0);
        }

        // Bias: ω0 + RRW + bias instability.
        let bias = &mut b.bias[..n];
        bias.fill(self.bias0_lsb);
        if self.rrw_step_lsb > 0.0 {
            let q = self.rrw_step_lsb;
            let mut rng = self.rrw_rng.clone();
            let mut w = self.rrw_state;
            for v in bias.iter_mut() {
                *v += w;
                w += q * rng.normal();
            }
            (self.rrw_state, self.rrw_rng) = (w, rng);
        }
        if let Some(f) = &mut self.flicker {
            f.add_to(bias);
        }

        // Spikes.
        let spike = &mut b.spike[..n];
        spike.fill(0.0);
        let carry = std::mem::take(&mut self.spike_carry);
        for (v, c) in spike.iter_mut().zip(carry) {
            *v += c;
        }
        let end = start + n as u64;
        loop {
            // First sample at or after the arrival (saturating for huge gaps).
            let at = libm::ceil(self.spike_arrival) as u64;
            if at >= end {
                break;
            }
            let r = self.spike_rng.next_u64();
            let negative = r & 1 == 1;
            let width = 1 + (((r >> 32) * 3) >> 32) as usize;
            let u = self.spike_rng.next_f64();
            let h = self.cfg.spike_amplitude_lsb * (0.6 + 0.8 * u);
            let h = if negative { -h } else { h };
            let j0 = (at - start) as usize;
            let inside = (j0 + width).min(n);
            for v in &mut spike[j0..inside] {
                *v += h;
            }
            for c in &mut self.spike_carry[..j0 + width - inside] {
                *c += h;
            }
            self.spike_arrival += self.spike_rng.exponential() * self.spike_gap_mean_samples;
        }

        // Temperature and trend.
        let trend = &mut b.trend[..n];
        let temp = &mut b.temp[..n];
        if self.drift_on {
            let (t0, swing, period) = (
                self.cfg.temp_base_c,
                self.cfg.temp_swing_c,
                self.cfg.drift_period_s,
            );
            let c = self.trend_lsb_per_c;
            for (j, (tr, te)) in trend.iter_mut().zip(temp.iter_mut()).enumerate() {
                let t = (start + j as u64) as f64 / fs;
                let x = t / period;
                // x ≥ 0 and < 2^53: the cast truncates exactly (= floor).
                let f = x - (x as u64) as f64;
                let tri = if f < 0.5 { 2.0 * f } else { 2.0 - 2.0 * f };
                *te = t0 + swing * tri;
                *tr = c * (*te - t0);
            }
        } else {
            trend.fill(0.0);
        }

        // True rate and turntable position.
        let true_rate = &mut b.true_rate[..n];
        let pos = &mut b.pos[..n];
        if self.cfg.rotation_deg_s != 0.0 {
            // continuous rotation: θ = rate·t, reported on every sample
            let deg = std::f64::consts::PI / 180.0;
            let w = self.cfg.rotation_deg_s;
            for (j, (tr, p)) in true_rate.iter_mut().zip(pos.iter_mut()).enumerate() {
                let t = (start + j as u64) as f64 / fs;
                let th = (w * t).rem_euclid(360.0);
                *tr = self.earth_lsb * libm::cos(self.heading_rad + th * deg)
                    + self.tilt_turn_gain * w;
                *p = Some(th);
            }
        } else if self.phases.is_empty() {
            let r = self.earth_lsb * libm::cos(self.heading_rad);
            true_rate.fill(r);
            pos.fill(None);
        } else {
            let deg = std::f64::consts::PI / 180.0;
            for (j, (tr, p)) in true_rate.iter_mut().zip(pos.iter_mut()).enumerate() {
                let t = (start + j as u64) as f64 / fs;
                while t >= self.phases[self.phase].end_s() {
                    self.phase += 1;
                }
                match self.phases[self.phase] {
                    Phase::Rest {
                        theta_deg,
                        true_rate,
                        ..
                    } => {
                        *tr = true_rate;
                        *p = Some(theta_deg);
                    }
                    Phase::Turn {
                        start_s,
                        end_s,
                        theta0_deg,
                        theta1_deg,
                    } => {
                        let th = theta0_deg
                            + (theta1_deg - theta0_deg) * (t - start_s) / (end_s - start_s);
                        *tr = self.earth_lsb * libm::cos(self.heading_rad + th * deg)
                            + self.tilt_turn_gain * (theta1_deg - theta0_deg) / (end_s - start_s);
                        *p = None;
                    }
                }
            }
        }

        if self.tilt_vertical_lsb != 0.0 {
            for v in true_rate.iter_mut() {
                *v += self.tilt_vertical_lsb;
            }
        }

        // The sensor filter, on each component of the sensor's signal (it
        // is linear: the sum of the filtered components is the filtered
        // sum); the output's disturbance spikes come after it.
        if let Some(f) = &mut self.filters {
            let [f0, f1, f2, f3] = &mut **f;
            f0.apply(true_rate);
            f1.apply(bias);
            f2.apply(trend);
            f3.apply(noise);
        }

        // Output.
        let rate = &mut b.rate[..n];
        if self.step_lsb == Some(1.0) {
            for j in 0..n {
                let s = true_rate[j] + bias[j] + trend[j] + noise[j] + spike[j];
                let q = round_half_away(s);
                noise[j] += q - s;
                rate[j] = q;
            }
        } else if let Some(step) = self.step_lsb {
            // With a whole reciprocal r = 1/Δ (Δ = 0.05: r = 20), k/r is the
            // double nearest to the decimal multiple (0.15, where k·Δ gives
            // 0.15000000000000002).
            let r = 1.0 / step;
            let whole = r == libm::round(r) && r <= 9_007_199_254_740_992.0;
            for j in 0..n {
                let s = true_rate[j] + bias[j] + trend[j] + noise[j] + spike[j];
                let k = round_half_away(s / step);
                let q = if whole { k / r } else { k * step };
                noise[j] += q - s;
                rate[j] = q;
            }
        } else {
            for j in 0..n {
                rate[j] = true_rate[j] + bias[j] + trend[j] + noise[j] + spike[j];
            }
        }
    }
}

/// Round to the nearest integer, halves away from zero; (−0.5, 0.5)
/// gives +0. Exact (the same as C's `round` except for the sign of zero),
/// written out because the software `round` of `libm` is slow.
#[inline]
fn round_half_away(s: f64) -> f64 {
    // From 2^52 on every f64 is an integer (and NaN/inf pass through).
    if s.is_nan() || s.abs() >= 4_503_599_627_370_496.0 {
        return s;
    }
    let t = (s as i64) as f64; // truncation toward zero
    let d = s - t; // exact
                   // Written without branches on d, which is random (a mispredicted
                   // branch per sample otherwise).
    let up = if d >= 0.5 { 1.0 } else { 0.0 };
    let down = if d <= -0.5 { 1.0 } else { 0.0 };
    t + up - down
}

/// The phases of the turntable schedule; the last rest lasts forever.
fn build_schedule(cfg: &SimConfig, earth_lsb: f64, heading_rad: f64) -> Vec<Phase> {
    let deg = std::f64::consts::PI / 180.0;
    let p = &cfg.positions_deg;
    let mut phases = Vec::with_capacity(2 * p.len());
    let mut t = 0.0;
    for (i, &theta) in p.iter().enumerate() {
        let last = i + 1 == p.len();
        let end = if last { f64::INFINITY } else { t + cfg.dwell_s };
        phases.push(Phase::Rest {
            end_s: end,
            theta_deg: theta,
            true_rate: earth_lsb * libm::cos(heading_rad + theta * deg),
        });
        if last {
            break;
        }
        t = end;
        if cfg.turn_s > 0.0 {
            phases.push(Phase::Turn {
                start_s: t,
                end_s: t + cfg.turn_s,
                theta0_deg: theta,
                theta1_deg: p[i + 1],
            });
            t += cfg.turn_s;
        }
    }
    phases
}

impl Iterator for Simulator {
    type Item = SimSample;

    fn next(&mut self) -> Option<SimSample> {
        self.next_sample()
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let r = self.remaining();
        match usize::try_from(r) {
            Ok(r) => (r, Some(r)),
            Err(_) => (usize::MAX, None),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::round_half_away;

    #[test]
    fn huge_values_are_short_in_messages() {
        let e = super::SimError::Invalid {
            name: "bias_deg_h",
            value: 1e308,
            expected: "x",
        };
        assert_eq!(e.to_string(), "invalid bias_deg_h: expected x, got 1e308");
        assert_eq!(super::short_num(100.0), "100");
        assert_eq!(super::short_num(-0.5), "-0.5");
        assert_eq!(super::short_num(2.5e-9), "2.5e-9");
    }

    #[test]
    fn rounding_is_half_away_from_zero() {
        let cases = [
            (0.5, 1.0),
            (-0.5, -1.0),
            (1.5, 2.0),
            (2.5, 3.0),
            (-2.5, -3.0),
            (0.49999999999999994, 0.0),
            (-0.3, 0.0),
            (236.4999, 236.0),
            (-559.5, -560.0),
            (4_503_599_627_370_495.5, 4_503_599_627_370_496.0),
            (1e300, 1e300),
        ];
        for (x, want) in cases {
            let got = round_half_away(x);
            assert_eq!(got, want, "{x}");
            assert!(got.is_sign_positive() || want < 0.0 || got != 0.0);
            if x.abs() > 0.5 {
                assert_eq!(got, libm::round(x), "{x}");
            }
        }
        assert_eq!(round_half_away(-0.3).to_bits(), 0.0f64.to_bits());
        assert!(round_half_away(f64::NAN).is_nan());
    }
}
