//! The simulator's configuration: [`SimConfig`], its presets and checks.

use super::filter::{moving_average_len, SensorFilter};
use super::SimError;

/// Everything that defines a simulated record. All rates are physical
/// (°/h and friends) and converted once to output units (LSB) with the
/// scale factor; the output is in LSB.
///
/// [`SimConfig::default`] is a clean gyro: the true Earth-rate signal
/// only (every error term off, no quantisation, no filter), with the
/// paper's geometry (34000 LSB/(°/s), 30.25° N, heading 0, 100 Hz, 90 s).
/// [`SimConfig::paper`] is the paper's record; [`SimConfig::mems`] and
/// [`SimConfig::fog`] are realistic sensors (filtered, quantised, flicker
/// beyond the record) for testing the noise-term fit.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Record length, s. The number of samples is round(duration·rate)
    /// ([`SimConfig::len`]). With positions, see
    /// [`SimConfig::schedule_duration_s`].
    pub duration_s: f64,
    /// Sample rate, Hz (samples at t = i / rate).
    pub sample_rate_hz: f64,
    /// Master seed; every component draws from its own sub-stream of it.
    pub seed: u64,
    /// Latitude L, degrees, in [−90, 90].
    pub lat_deg: f64,
    /// Heading φ of the sensitive axis (angle from geographic north),
    /// degrees, at turntable angle 0.
    pub heading_deg: f64,
    /// Scale factor D, LSB per °/s (the paper's gyro: 34000).
    pub scale_lsb_per_deg_s: f64,
    /// Constant turn-on bias ω0, °/h.
    pub bias_deg_h: f64,
    /// Angle random walk N, °/√h (IEEE 952): white rate noise with Allan
    /// deviation N/√τ.
    pub arw_deg_sqrt_h: f64,
    /// Bias instability B, °/h (IEEE 952 coefficient; Allan floor
    /// B·sqrt(2 ln 2/π) ≈ 0.664·B).
    pub bias_instability_deg_h: f64,
    /// Rate random walk K, °/h/√h (IEEE 952): Allan deviation K·sqrt(τ/3).
    pub rrw_deg_h_sqrt_h: f64,
    /// Temperature-driven drift: the peak slope of the trend, (°/h)/h. The
    /// sign of the first half period; 0 turns drift (and `temp`) off.
    pub drift_deg_h_per_h: f64,
    /// Period of the temperature cycle, s: the temperature rises for half
    /// a period and falls for the other half, so the trend slope changes
    /// sign every `drift_period_s / 2`.
    pub drift_period_s: f64,
    /// Temperature at t = 0 and at the bottom of each cycle, °C.
    pub temp_base_c: f64,
    /// Peak-to-peak temperature swing of the cycle, °C (> 0 with drift).
    pub temp_swing_c: f64,
    /// Mean rate of disturbance spikes (Poisson arrivals), per minute.
    pub spikes_per_min: f64,
    /// Nominal spike height A, LSB; each spike is ±A·U(0.6, 1.4).
    pub spike_amplitude_lsb: f64,
    /// Turntable positions θ, degrees, visited in order (empty: no
    /// turntable, θ = 0 throughout).
    pub positions_deg: Vec<f64>,
    /// Rest time at each position, s.
    pub dwell_s: f64,
    /// Time to turn from one position to the next, s (θ moves linearly).
    pub turn_s: f64,
    /// Continuous rotation of the turntable, °/s (0: none): θ(t) = rate·t
    /// from θ = 0, reported in `pos` (mod 360°) on every sample. Exclusive
    /// with `positions_deg`. A turn about the vertical adds no rate on a
    /// horizontal sensitive axis: only the Earth-rate term moves.
    pub rotation_deg_s: f64,
    /// Tilt α of the sensitive axis out of the horizontal plane, degrees
    /// (0: level): it sees cos α of the horizontal Earth rate, sin α of the
    /// vertical one, and sin α of the turntable's rate while turning.
    /// Within ±90°.
    pub axis_tilt_deg: f64,
    /// Round the output to integer LSB (half away from zero). Ignored when
    /// [`SimConfig::quantum_deg_s`] is set.
    pub quantize: bool,
    /// Output step in physical units, °/s: the output is rounded (half away
    /// from zero) to a multiple of quantum·D LSB, like a MEMS gyro whose
    /// counts are `quantum` °/s each. `None`: no step (then `quantize`
    /// decides). When set it wins over `quantize` (an output that is a
    /// multiple of quantum·D is not, in general, a whole number of LSB).
    /// The rounding error goes into `noise`, as for `quantize`. Positive,
    /// with a step quantum·D of at least 1e-12 LSB.
    pub quantum_deg_s: Option<f64>,
    /// The sensor's internal filter, applied to the sensor's signal before
    /// quantisation ([`super::filter`]); the truth columns but `spike` are
    /// then the filtered components (the disturbance spikes are the
    /// recorded output's, added after the filter). The bandwidth must be positive and below
    /// Nyquist (`sample_rate_hz / 2`); a moving average at most 2^20
    /// samples long.
    pub filter: SensorFilter,
    /// Span of the bias-instability comb: its slowest Gauss–Markov process
    /// has the first half-decade correlation time ≥ `flicker_span` ×
    /// `duration_s` ([`super::flicker`]). 1 (the default) stops the comb at
    /// the record length, so the Allan floor falls off over the last
    /// decade of τ; real flicker goes on beyond the record, which a span of
    /// 100 imitates (floor flat to τ ≈ duration/3). In [1, 10^6].
    pub flicker_span: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            duration_s: 90.0,
            sample_rate_hz: 100.0,
            seed: 0,
            lat_deg: 30.25,
            heading_deg: 0.0,
            scale_lsb_per_deg_s: 34_000.0,
            bias_deg_h: 0.0,
            arw_deg_sqrt_h: 0.0,
            bias_instability_deg_h: 0.0,
            rrw_deg_h_sqrt_h: 0.0,
            drift_deg_h_per_h: 0.0,
            drift_period_s: 30.0,
            temp_base_c: 25.0,
            temp_swing_c: 1.0,
            spikes_per_min: 0.0,
            spike_amplitude_lsb: 0.0,
            positions_deg: Vec::new(),
            dwell_s: 60.0,
            turn_s: 5.0,
            rotation_deg_s: 0.0,
            axis_tilt_deg: 0.0,
            quantize: false,
            quantum_deg_s: None,
            filter: SensorFilter::None,
            flicker_span: 1.0,
        }
    }
}

impl SimConfig {
    /// The paper's record (PAPER.md §5): an open-loop FOG at Hangzhou.
    ///
    /// | field | value | why |
    /// |---|---|---|
    /// | `scale_lsb_per_deg_s` | 34000 | the paper's scale factor |
    /// | `lat_deg`, `heading_deg` | 30.25, 0 | Hangzhou; axis north: true rate 122.71 LSB |
    /// | `sample_rate_hz`, `duration_s` | 100, 90 | 9000 samples, six segments of 1500 |
    /// | `bias_deg_h` | 11.98 | 113.14 LSB: expected mean 236.25 LSB (paper: 236.2571) |
    /// | `arw_deg_sqrt_h` | 0.004 | 22.67 LSB per sample at 100 Hz; 0.0759 °/h for a 10 s mean |
    /// | `bias_instability_deg_h` | 0.02 | Allan floor 0.0133 °/h |
    /// | `rrw_deg_h_sqrt_h` | 0 | |
    /// | `drift_deg_h_per_h` | 20 | 5.25e-4 LSB/sample, like the paper's segment slopes |
    /// | `drift_period_s` | 30 | slope sign changes every 15 s = 1500 samples |
    /// | `temp_base_c`, `temp_swing_c` | 25, 1 | 25–26 °C; 0.0833 (°/h)/°C |
    /// | `spikes_per_min`, `spike_amplitude_lsb` | 24, 500 | 36 spikes expected in 90 s, 300–700 LSB |
    /// | `quantize` | true | integer counts |
    /// | `seed` | 1 | |
    ///
    /// ARW and bias instability together give a bias stability (standard
    /// deviation of 10 s means, GJB style) of 0.080 °/h for a 1 h record
    /// (0.078 °/h over 90 s, 0.081 °/h over 2 h), drift and spikes off.
    /// The spikes alone would add about 0.2 °/h to that figure.
    ///
    /// # Examples
    /// ```
    /// use fogkit::sim::SimConfig;
    /// let c = SimConfig::paper();
    /// assert_eq!(c.len(), 9000);
    /// assert!(c.validate().is_ok());
    /// ```
    pub fn paper() -> Self {
        SimConfig {
            duration_s: 90.0,
            sample_rate_hz: 100.0,
            seed: 1,
            lat_deg: 30.25,
            heading_deg: 0.0,
            scale_lsb_per_deg_s: 34_000.0,
            bias_deg_h: 11.98,
            arw_deg_sqrt_h: 0.004,
            bias_instability_deg_h: 0.02,
            rrw_deg_h_sqrt_h: 0.0,
            drift_deg_h_per_h: 20.0,
            drift_period_s: 30.0,
            temp_base_c: 25.0,
            temp_swing_c: 1.0,
            spikes_per_min: 24.0,
            spike_amplitude_lsb: 500.0,
            positions_deg: Vec::new(),
            dwell_s: 60.0,
            turn_s: 5.0,
            rotation_deg_s: 0.0,
            axis_tilt_deg: 0.0,
            quantize: true,
            quantum_deg_s: None,
            filter: SensorFilter::None,
            flicker_span: 1.0,
        }
    }

    /// A MEMS-like gyro for testing the noise-term fit: 100 Hz, 10^6
    /// samples, output in °/s, quantised, with an internal filter, bias
    /// instability that goes on beyond the record and a visible rate random
    /// walk. Drift, spikes and the Earth rate's heading dependence are left
    /// as in [`SimConfig::default`] (no drift, no spikes, axis north).
    ///
    /// | field | value | why |
    /// |---|---|---|
    /// | `scale_lsb_per_deg_s` | 1 | output (and truth) in °/s, as MEMS drivers deliver it; the Earth rate is 0.0036 °/s |
    /// | `sample_rate_hz`, `duration_s` | 100, 10000 | 10^6 samples per axis |
    /// | `bias_deg_h` | 720 | 0.2 °/s, a typical uncalibrated MEMS turn-on bias |
    /// | `arw_deg_sqrt_h` | 2 | the target ARW: 0.333 °/s per sample at 100 Hz |
    /// | `bias_instability_deg_h` | 25 | the target in-run bias stability (IEEE 952 B): Allan floor 16.6 °/h |
    /// | `flicker_span` | 100 | flicker beyond the record: the floor does not sag at long τ |
    /// | `rrw_deg_h_sqrt_h` | 50 | see below: RRW in the last decade, floor over 1.3 decades |
    /// | `filter` | `lowpass:40` | short-τ slope −0.452 over 0.01–0.1 s instead of −0.5 (see below) |
    /// | `quantum_deg_s` | 0.05 | the output step (0.05 °/s per count); `quantize` is then ignored |
    /// | `seed` | 1 | |
    ///
    /// *RRW.* With N = 2 °/√h, floor F = 0.664·B = 16.6 °/h and K, the
    /// Allan variance is N²/τ + F² + K²τ/3 (τ in h). The bias-instability
    /// term carries more than half of it where F² > N²/τ + K²τ/3; for
    /// K = 50 °/h/√h that is τ from 55 s to 1140 s (1.32 decades); RRW
    /// equals the floor at τ = 3F²/K² = 0.331 h = 1190 s and dominates the
    /// last decade (at 10^4 s RRW alone is 48 °/h, three times the floor:
    /// the curve rises with slope ≈ +0.35 from 10^3 to 10^4 s). K = 60
    /// would leave only 1.14 decades, K = 40 would push the RRW crossing
    /// to 1860 s.
    ///
    /// *Filter.* A first-order low-pass at f_c with pole p = e^(−2π f_c/f_s)
    /// ([`super::filter`]) colours the white noise (autocorrelation p^|k|);
    /// its Allan deviation at τ = m/f_s follows in closed form, and the
    /// slope log(σ(0.1 s)/σ(0.01 s))/log 10 is −0.408 at 30 Hz, −0.434 at
    /// 35 Hz, −0.452 at 40 Hz (−0.4519 with the quantisation noise added),
    /// −0.465 at 45 Hz. 40 Hz is the round value closest to −0.45; the
    /// Allan deviation is 11.6 % low at 0.01 s, 1.2 % at 0.1 s and 0.12 %
    /// at 1 s. (A moving average cannot do this at 100 Hz: two taps already
    /// give −0.22.)
    ///
    /// *Quantum.* 0.05 °/s = 180 °/h per count, far below the per-sample
    /// noise (0.333 °/s before the filter, 0.307 °/s after): the rounding
    /// error (σ = 0.05/√12 = 0.0144 °/s) adds 0.19 % to the white-noise
    /// variance, so the ARW the fit should find is 2.0019 °/√h.
    ///
    /// # Examples
    /// ```
    /// use fogkit::sim::SimConfig;
    /// let c = SimConfig::mems();
    /// assert_eq!(c.len(), 1_000_000);
    /// assert!(c.validate().is_ok());
    /// ```
    pub fn mems() -> Self {
        SimConfig {
            duration_s: 10_000.0,
            sample_rate_hz: 100.0,
            seed: 1,
            scale_lsb_per_deg_s: 1.0,
            bias_deg_h: 720.0,
            arw_deg_sqrt_h: 2.0,
            bias_instability_deg_h: 25.0,
            rrw_deg_h_sqrt_h: 50.0,
            quantize: false,
            quantum_deg_s: Some(0.05),
            filter: SensorFilter::LowPass { bandwidth_hz: 40.0 },
            flicker_span: 100.0,
            ..SimConfig::default()
        }
    }

    /// A FOG-like gyro for testing the noise-term fit: the paper's scale
    /// factor and integer-LSB output, a mild internal filter, bias
    /// instability beyond the record and a small rate random walk, 3 h at
    /// 100 Hz. No drift, no spikes (they are the paper preset's business).
    ///
    /// | field | value | why |
    /// |---|---|---|
    /// | `scale_lsb_per_deg_s` | 34000 | the paper's gyro |
    /// | `lat_deg`, `heading_deg` | 30.25, 0 | as the paper: true rate 122.71 LSB |
    /// | `sample_rate_hz`, `duration_s` | 100, 10800 | 3 h, 1.08·10^6 samples |
    /// | `bias_deg_h` | 11.98 | the paper preset's turn-on bias |
    /// | `arw_deg_sqrt_h` | 0.005 | 3 °/h = 28.3 LSB per sample at 100 Hz |
    /// | `bias_instability_deg_h` | 0.05 | Allan floor 0.0332 °/h |
    /// | `flicker_span` | 100 | flicker beyond the record: no sag at long τ |
    /// | `rrw_deg_h_sqrt_h` | 0.02 | small: see below |
    /// | `filter` | `lowpass:10` | a mild anti-alias filter, well below Nyquist (50 Hz), above 1 Hz |
    /// | `quantize` | true | integer LSB (1 LSB = 0.106 °/h, σ 0.29 LSB against 28.3 LSB of noise) |
    /// | `seed` | 1 | |
    ///
    /// *Floor.* ARW equals the floor at τ = (N/F)² h = 81.6 s; with
    /// K = 0.02 RRW would equal it only at 3F²/K² = 8.3 h, beyond the
    /// record, so the bias-instability term carries more than half of the
    /// Allan variance from 82 s to the end of the record (10800 s, 2.1
    /// decades; usable τ ≤ 3600 s: 1.6 decades); at τ = 1 h RRW adds 12 %
    /// to the variance, a slight upturn at the end.
    ///
    /// *Filter.* The 10 Hz low-pass (pole p = e^(−0.2π) = 0.533) lowers the
    /// Allan deviation by 62 % at 0.01 s, 12 % at 0.1 s and 1.1 % at 1 s:
    /// the first decade of τ is smoothed (slope −0.13 instead of −0.5 from
    /// 0.01 to 0.1 s), the white-noise region from 1 s to the floor is
    /// clean.
    ///
    /// # Examples
    /// ```
    /// use fogkit::sim::SimConfig;
    /// let c = SimConfig::fog();
    /// assert_eq!(c.len(), 1_080_000);
    /// assert!(c.validate().is_ok());
    /// ```
    pub fn fog() -> Self {
        SimConfig {
            duration_s: 10_800.0,
            sample_rate_hz: 100.0,
            seed: 1,
            scale_lsb_per_deg_s: 34_000.0,
            bias_deg_h: 11.98,
            arw_deg_sqrt_h: 0.005,
            bias_instability_deg_h: 0.05,
            rrw_deg_h_sqrt_h: 0.02,
            quantize: true,
            quantum_deg_s: None,
            filter: SensorFilter::LowPass { bandwidth_hz: 10.0 },
            flicker_span: 100.0,
            ..SimConfig::default()
        }
    }

    /// Set the turntable schedule and make the record exactly as long as it
    /// ([`SimConfig::schedule_duration_s`]).
    ///
    /// # Examples
    /// ```
    /// use fogkit::sim::SimConfig;
    /// let c = SimConfig::default().with_positions(&[0.0, 90.0, 180.0, 270.0], 30.0, 5.0);
    /// assert_eq!(c.duration_s, 4.0 * 30.0 + 3.0 * 5.0);
    /// ```
    pub fn with_positions(mut self, positions_deg: &[f64], dwell_s: f64, turn_s: f64) -> Self {
        self.positions_deg = positions_deg.to_vec();
        self.dwell_s = dwell_s;
        self.turn_s = turn_s;
        if let Some(d) = self.schedule_duration_s() {
            self.duration_s = d;
        }
        self
    }

    /// Length of the turntable schedule, s: n·dwell + (n − 1)·turn for n
    /// positions; `None` without positions. A record longer than this stays
    /// at the last position; a shorter one is cut.
    pub fn schedule_duration_s(&self) -> Option<f64> {
        let n = self.positions_deg.len();
        if n == 0 {
            return None;
        }
        Some(n as f64 * self.dwell_s + (n - 1) as f64 * self.turn_s)
    }

    /// Number of samples: round(duration·rate) (0 for a non-finite
    /// product).
    ///
    /// # Examples
    /// ```
    /// use fogkit::sim::SimConfig;
    /// let c = SimConfig { duration_s: 2.5, sample_rate_hz: 10.0, ..SimConfig::default() };
    /// assert_eq!(c.len(), 25);
    /// ```
    pub fn len(&self) -> u64 {
        let n = libm::round(self.duration_s * self.sample_rate_hz);
        if n.is_finite() && n > 0.0 {
            n as u64
        } else {
            0
        }
    }

    /// True when the configuration gives no sample (`len() == 0`).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Check every field; the first problem found is returned.
    ///
    /// Besides each field's domain, every component of the output must stay
    /// within [`MAX_TERM_LSB`] (1e299 LSB; random ones with a margin of
    /// [`RANDOM_MARGIN`] standard deviations), so that every sample is
    /// finite, and the spike rate is at most one arrival per sample on
    /// average (`spikes_per_min ≤ 60·sample_rate_hz`), so that the time to
    /// simulate grows with the record, not with the rate; angles are within
    /// ±1e300 degrees.
    ///
    /// # Examples
    /// ```
    /// use fogkit::sim::{SimConfig, SimError};
    /// let c = SimConfig { arw_deg_sqrt_h: -1.0, ..SimConfig::default() };
    /// assert!(matches!(c.validate(), Err(SimError::Invalid { name: "arw_deg_sqrt_h", .. })));
    /// ```
    pub fn validate(&self) -> Result<(), SimError> {
        positive("sample_rate_hz", self.sample_rate_hz)?;
        positive("duration_s", self.duration_s)?;
        let n = libm::round(self.duration_s * self.sample_rate_hz);
        if n.is_nan() || n < 1.0 {
            return Err(SimError::Empty {
                duration_s: self.duration_s,
                sample_rate_hz: self.sample_rate_hz,
            });
        }
        if n > MAX_SAMPLES {
            return Err(SimError::TooLong {
                samples: n,
                max: MAX_SAMPLES,
            });
        }
        check(
            "lat_deg",
            self.lat_deg,
            "a latitude in [-90, 90] degrees",
            (-90.0..=90.0).contains(&self.lat_deg),
        )?;
        angle("heading_deg", self.heading_deg)?;
        positive("scale_lsb_per_deg_s", self.scale_lsb_per_deg_s)?;
        finite("bias_deg_h", self.bias_deg_h)?;
        non_negative("arw_deg_sqrt_h", self.arw_deg_sqrt_h)?;
        non_negative("bias_instability_deg_h", self.bias_instability_deg_h)?;
        non_negative("rrw_deg_h_sqrt_h", self.rrw_deg_h_sqrt_h)?;
        finite("drift_deg_h_per_h", self.drift_deg_h_per_h)?;
        finite("temp_base_c", self.temp_base_c)?;
        if self.drift_deg_h_per_h != 0.0 {
            positive("drift_period_s", self.drift_period_s)?;
            positive("temp_swing_c", self.temp_swing_c)?;
        }
        non_negative("spikes_per_min", self.spikes_per_min)?;
        non_negative("spike_amplitude_lsb", self.spike_amplitude_lsb)?;
        self.check_magnitudes(n)?;
        if !self.positions_deg.is_empty() {
            for &p in &self.positions_deg {
                angle("positions_deg", p)?;
            }
            positive("dwell_s", self.dwell_s)?;
            non_negative("turn_s", self.turn_s)?;
        }
        check(
            "axis_tilt_deg",
            self.axis_tilt_deg,
            "a tilt within ±90 degrees",
            (-90.0..=90.0).contains(&self.axis_tilt_deg),
        )?;
        if self.axis_tilt_deg != 0.0 {
            // the turn rate the tilted axis sees must stay a finite output
            let steps = self.positions_deg.windows(2).map(|w| (w[1] - w[0]).abs());
            let turn_rate = if self.turn_s > 0.0 {
                steps.fold(0.0, f64::max) / self.turn_s
            } else {
                0.0
            };
            let seen = turn_rate.max(self.rotation_deg_s.abs()) * self.scale_lsb_per_deg_s;
            check(
                "axis_tilt_deg",
                self.axis_tilt_deg,
                "a tilt with a turn rate times the scale factor within 1e299 LSB",
                seen.is_finite() && seen <= super::MAX_TERM_LSB,
            )?;
        }
        check(
            "rotation_deg_s",
            self.rotation_deg_s,
            "a rotation rate within ±1e6 deg/s",
            self.rotation_deg_s.is_finite() && self.rotation_deg_s.abs() <= 1e6,
        )?;
        check(
            "rotation_deg_s",
            self.rotation_deg_s,
            "no continuous rotation together with turntable positions (one or the other)",
            self.rotation_deg_s == 0.0 || self.positions_deg.is_empty(),
        )?;
        if let Some(q) = self.quantum_deg_s {
            positive("quantum_deg_s", q)?;
            let step = q * self.scale_lsb_per_deg_s;
            check(
                "quantum_deg_s",
                q,
                "a step (quantum times the scale factor) of at least 1e-12 LSB",
                step.is_finite() && step >= 1e-12,
            )?;
        }
        if let Some(f) = self.filter.bandwidth_hz() {
            check(
                "filter",
                f,
                "a positive bandwidth below the Nyquist frequency, Hz",
                f.is_finite() && f > 0.0 && f < self.sample_rate_hz / 2.0,
            )?;
            if let SensorFilter::MovingAverage { bandwidth_hz } = self.filter {
                check(
                    "filter",
                    f,
                    "a bandwidth giving a moving average of at most 2^20 samples, Hz",
                    moving_average_len(bandwidth_hz, self.sample_rate_hz) <= MAX_MA_LEN,
                )?;
            }
        }
        check(
            "flicker_span",
            self.flicker_span,
            "a factor in [1, 1e6]",
            (1.0..=1e6).contains(&self.flicker_span),
        )?;
        Ok(())
    }

    /// The bounds that keep every sample finite and the spike generator
    /// linear in the record length (see [`MAX_TERM_LSB`]); `n` is the number
    /// of samples. Each bound is on the magnitude of one component of the
    /// output in LSB, computed as the simulator computes it (so a product
    /// that overflows is caught as an infinite magnitude):
    ///
    /// * true rate: D·ω_ie/3600 (the Earth rate at the equator);
    /// * turn-on bias: |ω0|·D/3600;
    /// * ARW: [`RANDOM_MARGIN`] × the per-sample σ;
    /// * RRW: [`RANDOM_MARGIN`] × the step σ × √n (the walk's σ at the end);
    /// * bias instability: [`RANDOM_MARGIN`] × 10 × 0.605·B·D/3600 (the
    ///   comb has at most about 60 processes: √60 < 10);
    /// * drift: the trend's peak |drift|·(P/2)/3600·D/3600 (reached after
    ///   half a period), with its coefficient per °C finite, and the
    ///   temperature |T0| + swing;
    /// * spikes: 100 × 1.4·A (overlapping spikes add; with at most one
    ///   arrival per sample on average a hundred overlapping is beyond
    ///   reach), and at most one spike arrival per sample on average,
    ///   `spikes_per_min ≤ 60·sample_rate_hz` (the generator's work is one
    ///   step per arrival).
    fn check_magnitudes(&self, n: f64) -> Result<(), SimError> {
        let k = self.lsb_per_deg_h();
        within(
            "scale_lsb_per_deg_s",
            self.scale_lsb_per_deg_s,
            self.scale_lsb_per_deg_s * (crate::units::EARTH_RATE_DEG_H / 3600.0),
            "a scale factor whose Earth rate stays within 1e299 LSB",
        )?;
        within(
            "bias_deg_h",
            self.bias_deg_h,
            self.bias_deg_h.abs() * k,
            "a bias within 1e299 LSB (bias times scale / 3600)",
        )?;
        let ts = 1.0 / self.sample_rate_hz;
        within(
            "arw_deg_sqrt_h",
            self.arw_deg_sqrt_h,
            self.arw_deg_sqrt_h * 60.0 / libm::sqrt(ts) * k * RANDOM_MARGIN,
            "an ARW whose per-sample noise stays within 1e299 LSB",
        )?;
        within(
            "rrw_deg_h_sqrt_h",
            self.rrw_deg_h_sqrt_h,
            self.rrw_deg_h_sqrt_h * libm::sqrt(ts) / 60.0 * k * libm::sqrt(n) * RANDOM_MARGIN,
            "an RRW whose walk over the record stays within 1e299 LSB",
        )?;
        within(
            "bias_instability_deg_h",
            self.bias_instability_deg_h,
            self.bias_instability_deg_h * k * 0.605 * 10.0 * RANDOM_MARGIN,
            "a bias instability whose processes stay within 1e299 LSB",
        )?;
        if self.drift_deg_h_per_h != 0.0 {
            let d = self.drift_deg_h_per_h.abs();
            // a drift too large for any period, else the period's fault
            let name = if d * k <= MAX_TERM_LSB {
                "drift_period_s"
            } else {
                "drift_deg_h_per_h"
            };
            let value = if name == "drift_period_s" {
                self.drift_period_s
            } else {
                self.drift_deg_h_per_h
            };
            let coef = d * (self.drift_period_s / 2.0) / (3600.0 * self.temp_swing_c) * k;
            let peak = d * (self.drift_period_s / 2.0) / 3600.0 * k;
            within(
                name,
                value,
                if coef.is_finite() {
                    peak
                } else {
                    f64::INFINITY
                },
                "a drift and period whose trend (drift times period / 2) stays within 1e299 LSB",
            )?;
            within(
                "temp_swing_c",
                self.temp_swing_c,
                self.temp_base_c.abs() + self.temp_swing_c,
                "a temperature (base plus swing) within 1e299 degrees C",
            )?;
        }
        within(
            "spike_amplitude_lsb",
            self.spike_amplitude_lsb,
            self.spike_amplitude_lsb * 1.4 * 100.0,
            "a spike height whose overlaps stay within 1e299 LSB",
        )?;
        check(
            "spikes_per_min",
            self.spikes_per_min,
            "at most one spike per sample on average (60 times the sample rate per minute)",
            self.spikes_per_min <= 60.0 * self.sample_rate_hz,
        )
    }

    /// Scale factor in LSB per °/h: D/3600.
    pub(crate) fn lsb_per_deg_h(&self) -> f64 {
        self.scale_lsb_per_deg_s / 3600.0
    }
}

/// The largest magnitude any one component of the output (true rate,
/// bias, trend, noise, spike) may reach, LSB: 1e299. The five components,
/// the quantisation step's rounding and the sensor filter (DC gain 1, no
/// overshoot beyond the input's range for a moving average or a
/// first-order low-pass) then stay far below `f64::MAX` ≈ 1.8e308, so every
/// sample is finite. [`SimConfig::validate`] checks each component's bound.
pub const MAX_TERM_LSB: f64 = 1e299;

/// How many standard deviations a random component's bound allows: 1000.
/// The normal deviates of the generator are far within that (the largest
/// a 64-bit ziggurat can return is below 40σ).
pub const RANDOM_MARGIN: f64 = 1e3;

/// Largest angle (heading, turntable position) accepted, degrees: 1e300,
/// so that sums and differences of two angles stay finite.
const MAX_ANGLE_DEG: f64 = 1e300;

/// Longest moving average accepted: 2^20 samples (five windows of 8 MiB).
const MAX_MA_LEN: usize = 1 << 20;

/// Largest record accepted: 2^53 samples (sample indices stay exact in f64).
const MAX_SAMPLES: f64 = 9_007_199_254_740_992.0;

fn check(name: &'static str, value: f64, expected: &'static str, ok: bool) -> Result<(), SimError> {
    if ok {
        Ok(())
    } else {
        Err(SimError::Invalid {
            name,
            value,
            expected,
        })
    }
}

fn finite(name: &'static str, v: f64) -> Result<(), SimError> {
    check(name, v, "a finite number", v.is_finite())
}

/// `magnitude` (the component's size in LSB that `value` gives) is within
/// [`MAX_TERM_LSB`]; an overflowed (infinite) magnitude fails.
fn within(
    name: &'static str,
    value: f64,
    magnitude: f64,
    expected: &'static str,
) -> Result<(), SimError> {
    check(name, value, expected, magnitude <= MAX_TERM_LSB)
}

fn angle(name: &'static str, v: f64) -> Result<(), SimError> {
    check(
        name,
        v,
        "a finite angle of at most 1e300 degrees",
        v.abs() <= MAX_ANGLE_DEG,
    )
}

fn positive(name: &'static str, v: f64) -> Result<(), SimError> {
    check(
        name,
        v,
        "a positive finite number",
        v.is_finite() && v > 0.0,
    )
}

fn non_negative(name: &'static str, v: f64) -> Result<(), SimError> {
    check(
        name,
        v,
        "a non-negative finite number",
        v.is_finite() && v >= 0.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Simulator;

    fn field(c: &SimConfig) -> Option<&'static str> {
        match c.validate() {
            Err(SimError::Invalid { name, .. }) => Some(name),
            Ok(()) => None,
            Err(e) => panic!("unexpected {e}"),
        }
    }

    fn all_finite(c: &SimConfig) -> bool {
        let sim = Simulator::new(c).expect("valid");
        sim.into_iter().all(|s| {
            [s.rate, s.true_rate, s.bias, s.trend, s.noise, s.spike]
                .iter()
                .chain(s.temp.iter())
                .all(|v| v.is_finite())
        })
    }

    /// Issue 7 item 8: finite but absurd values used to give inf/NaN
    /// samples (or a hang for the spike rate); each is now refused, naming
    /// its field.
    #[test]
    fn absurd_magnitudes_are_refused_naming_the_field() {
        let base = SimConfig {
            duration_s: 1.0,
            ..SimConfig::paper()
        };
        let cases: [(&str, SimConfig); 9] = [
            (
                "bias_deg_h",
                SimConfig {
                    bias_deg_h: 1e308,
                    ..base.clone()
                },
            ),
            (
                "bias_deg_h",
                SimConfig {
                    bias_deg_h: -1e300,
                    ..base.clone()
                },
            ),
            (
                "arw_deg_sqrt_h",
                SimConfig {
                    arw_deg_sqrt_h: 1e308,
                    ..base.clone()
                },
            ),
            (
                "rrw_deg_h_sqrt_h",
                SimConfig {
                    rrw_deg_h_sqrt_h: 1e300,
                    ..base.clone()
                },
            ),
            (
                "bias_instability_deg_h",
                SimConfig {
                    bias_instability_deg_h: 1e300,
                    ..base.clone()
                },
            ),
            (
                "drift_deg_h_per_h",
                SimConfig {
                    drift_deg_h_per_h: 1e308,
                    ..base.clone()
                },
            ),
            (
                "drift_period_s",
                SimConfig {
                    drift_period_s: 1e308,
                    ..base.clone()
                },
            ),
            (
                "spikes_per_min",
                SimConfig {
                    spikes_per_min: 1e308,
                    ..base.clone()
                },
            ),
            (
                "scale_lsb_per_deg_s",
                SimConfig {
                    scale_lsb_per_deg_s: 1e308,
                    ..base.clone()
                },
            ),
        ];
        for (name, c) in &cases {
            assert_eq!(field(c), Some(*name), "{c:?}");
        }
        let spiky = SimConfig {
            spikes_per_min: 1e9,
            ..base.clone()
        };
        assert_eq!(field(&spiky), Some("spikes_per_min"));
        let huge_spikes = SimConfig {
            spike_amplitude_lsb: 1e298,
            ..base.clone()
        };
        assert_eq!(field(&huge_spikes), Some("spike_amplitude_lsb"));
        let far = SimConfig {
            heading_deg: 1e308,
            ..base.clone()
        };
        assert_eq!(field(&far), Some("heading_deg"));
        let hot = SimConfig {
            temp_base_c: 1e308,
            temp_swing_c: 1e308,
            ..base.clone()
        };
        assert_eq!(field(&hot), Some("temp_swing_c"));
    }

    /// Just inside every bound the samples are finite: the bounds are
    /// sufficient, not only restrictive.
    #[test]
    fn values_at_the_bounds_give_finite_samples() {
        let base = SimConfig {
            duration_s: 2.0,
            ..SimConfig::paper()
        };
        let k = base.lsb_per_deg_h();
        let edge = |x: f64| x * (1.0 - 1e-9);
        let cases = [
            SimConfig {
                bias_deg_h: edge(MAX_TERM_LSB / k),
                ..base.clone()
            },
            SimConfig {
                arw_deg_sqrt_h: edge(MAX_TERM_LSB / (60.0 * 10.0 * k * RANDOM_MARGIN)),
                ..base.clone()
            },
            SimConfig {
                bias_instability_deg_h: edge(MAX_TERM_LSB / (k * 6.05 * RANDOM_MARGIN)),
                ..base.clone()
            },
            SimConfig {
                drift_deg_h_per_h: edge(MAX_TERM_LSB / k * 3600.0 / 15.0),
                ..base.clone()
            },
            SimConfig {
                spike_amplitude_lsb: edge(MAX_TERM_LSB / 140.0),
                ..base.clone()
            },
            // one spike per sample on average, every component at its largest
            SimConfig {
                spikes_per_min: 6000.0,
                spike_amplitude_lsb: edge(MAX_TERM_LSB / 140.0),
                bias_deg_h: -edge(MAX_TERM_LSB / k),
                drift_deg_h_per_h: edge(MAX_TERM_LSB / k * 3600.0 / 15.0),
                ..base.clone()
            },
        ];
        for c in &cases {
            assert_eq!(field(c), None, "{c:?}");
            assert!(all_finite(c), "{c:?}");
        }
        assert_eq!(
            field(&SimConfig {
                spikes_per_min: 6000.0,
                ..base.clone()
            }),
            None
        );
    }
}
