//! The flags of `fogkit simulate` as a user gives them, turned into a
//! checked [`SimConfig`] with the flag named in each message: shared by
//! the `fogkit` tool and the Python package, so that both start from the
//! same presets and defaults and refuse the same values with the same
//! words.

use super::{SensorFilter, SimConfig};
use std::fmt;
use std::str::FromStr;

/// A starting configuration (`--preset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// The paper's gyro and record (docs/METHOD.md): drift and spikes, 90 s.
    Paper,
    /// The Earth rate alone: no bias, noise, drift, spikes or quantisation.
    Ideal,
    /// A MEMS-like gyro in deg/s: filtered, 0.05 deg/s steps, 10^4 s.
    Mems,
    /// A FOG-like gyro: the paper's scale, mild filter, whole LSB, 3 h.
    Fog,
}

impl Preset {
    /// Every preset, in `--help` order.
    pub const ALL: [Preset; 4] = [Preset::Paper, Preset::Ideal, Preset::Mems, Preset::Fog];

    /// The preset's name, as `--preset` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Ideal => "ideal",
            Preset::Mems => "mems",
            Preset::Fog => "fog",
        }
    }

    /// The preset's configuration.
    pub fn config(self) -> SimConfig {
        match self {
            Preset::Paper => SimConfig::paper(),
            Preset::Mems => SimConfig::mems(),
            Preset::Fog => SimConfig::fog(),
            Preset::Ideal => SimConfig::default(),
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Preset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| format!("unknown preset {s:?}: expected paper, ideal, mems or fog"))
    }
}

/// The flags of `fogkit simulate`: `None` (or `false`) where a flag is not
/// given, so that a preset's value stands.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimFlags {
    /// `--preset`; without one, [`default_gyro`].
    pub preset: Option<Preset>,
    /// `--duration`, s.
    pub duration: Option<f64>,
    /// `--sample-rate`, Hz.
    pub sample_rate: Option<f64>,
    /// `--seed`.
    pub seed: u64,
    /// `--lat`, degrees.
    pub lat: Option<f64>,
    /// `--heading`, degrees.
    pub heading: Option<f64>,
    /// `--scale`, LSB per °/s.
    pub scale: Option<f64>,
    /// `--bias`, °/h.
    pub bias: Option<f64>,
    /// `--arw`, °/√h.
    pub arw: Option<f64>,
    /// `--bias-instability`, °/h.
    pub bias_instability: Option<f64>,
    /// `--rrw`, °/h/√h.
    pub rrw: Option<f64>,
    /// `--drift`, °/h per hour.
    pub drift: Option<f64>,
    /// `--drift-period`, s.
    pub drift_period: Option<f64>,
    /// `--spikes-per-min`.
    pub spikes_per_min: Option<f64>,
    /// `--spike-amplitude`, LSB.
    pub spike_amplitude: Option<f64>,
    /// `--positions`, degrees.
    pub positions: Option<Vec<f64>>,
    /// `--dwell`, s.
    pub dwell: Option<f64>,
    /// `--turn`, s.
    pub turn: Option<f64>,
    /// `--rotate`, °/s.
    pub rotate: Option<f64>,
    /// `--axis-tilt`, degrees.
    pub axis_tilt: Option<f64>,
    /// `--no-quantize`.
    pub no_quantize: bool,
    /// `--quantize`.
    pub quantize: bool,
    /// `--quantum`, °/s.
    pub quantum: Option<f64>,
    /// `--filter`: `none`, `ma:HZ` or `lowpass:HZ`.
    pub filter: Option<String>,
    /// `--flicker-span`.
    pub flicker_span: Option<f64>,
}

impl SimFlags {
    /// The checked configuration the flags describe, or the one-line
    /// error naming the flag at fault.
    ///
    /// # Examples
    /// ```
    /// use fogkit::sim::{Preset, SimFlags};
    /// let f = SimFlags { preset: Some(Preset::Paper), seed: 3, ..SimFlags::default() };
    /// assert_eq!(f.config().unwrap().len(), 9000);
    /// let bad = SimFlags { duration: Some(-1.0), ..SimFlags::default() };
    /// assert!(bad.config().unwrap_err().contains("--duration"));
    /// ```
    pub fn config(&self) -> Result<SimConfig, String> {
        let mut c = match self.preset {
            Some(p) => p.config(),
            None => default_gyro(),
        };
        c.seed = self.seed;
        if let Some(v) = self.sample_rate {
            c.sample_rate_hz = v;
        }
        macro_rules! set {
            ($($flag:ident => $field:ident),*) => { $( if let Some(v) = self.$flag { c.$field = v; } )* };
        }
        set!(lat => lat_deg, heading => heading_deg, scale => scale_lsb_per_deg_s, bias => bias_deg_h,
             arw => arw_deg_sqrt_h, bias_instability => bias_instability_deg_h, rrw => rrw_deg_h_sqrt_h,
             drift => drift_deg_h_per_h, drift_period => drift_period_s, spikes_per_min => spikes_per_min,
             spike_amplitude => spike_amplitude_lsb, dwell => dwell_s, turn => turn_s, rotate => rotation_deg_s, axis_tilt => axis_tilt_deg,
             flicker_span => flicker_span);
        if let Some(p) = &self.positions {
            c.positions_deg = p.clone();
        }
        if let Some(f) = &self.filter {
            c.filter = f
                .parse::<SensorFilter>()
                .map_err(|e| format!("invalid --filter: {e}"))?;
        }
        if self.quantum.is_some() && (self.quantize || self.no_quantize) {
            let other = if self.quantize {
                "--quantize"
            } else {
                "--no-quantize"
            };
            return Err(format!("--quantum cannot be used with {other}"));
        }
        if self.quantum.is_some() {
            c.quantum_deg_s = self.quantum;
        }
        if self.no_quantize {
            c.quantize = false;
            c.quantum_deg_s = None;
        }
        if self.quantize {
            c.quantize = true;
            c.quantum_deg_s = None;
        }
        match self.duration {
            Some(d) => c.duration_s = d,
            None if c.schedule_duration_s().is_some() => {
                c.duration_s = schedule_duration(&c)?;
            }
            None if self.preset.is_none() => {
                return Err("--duration is required without --preset or --positions".to_string())
            }
            None => {}
        }
        c.validate().map_err(|e| flag_names(&e.to_string()))?;
        Ok(c)
    }
}

/// The gyro without a preset: the paper's, as a sensor at rest in a quiet
/// lab (its scale, bias, ARW, bias instability and whole-LSB output), with
/// no temperature drift and no disturbance spikes.
pub fn default_gyro() -> SimConfig {
    let p = SimConfig::paper();
    SimConfig {
        scale_lsb_per_deg_s: p.scale_lsb_per_deg_s,
        bias_deg_h: p.bias_deg_h,
        arw_deg_sqrt_h: p.arw_deg_sqrt_h,
        bias_instability_deg_h: p.bias_instability_deg_h,
        rrw_deg_h_sqrt_h: p.rrw_deg_h_sqrt_h,
        quantize: p.quantize,
        ..SimConfig::default()
    }
}

/// The duration of the turntable schedule (no `--duration` given), with
/// the flag at fault named when it is not a positive finite time: a bad
/// `--dwell` or `--turn` is reported as such, not as an invalid duration.
fn schedule_duration(c: &SimConfig) -> Result<f64, String> {
    use crate::io::write::fmt_f64;
    let n = c.positions_deg.len();
    if !(c.dwell_s.is_finite() && c.dwell_s > 0.0) {
        return Err(format!(
            "invalid --dwell: expected a positive finite number, got {}",
            c.dwell_s
        ));
    }
    if !(c.turn_s.is_finite() && c.turn_s >= 0.0) {
        return Err(format!(
            "invalid --turn: expected a non-negative finite number, got {}",
            c.turn_s
        ));
    }
    let d = c.schedule_duration_s().unwrap_or(c.duration_s);
    if !d.is_finite() {
        return Err(format!(
            "invalid --dwell/--turn: the schedule ({n} positions × --dwell {} s + {} turns × --turn {} s) lasts longer than f64 can hold: expected a finite total duration (or give --duration)",
            fmt_f64(c.dwell_s),
            n.saturating_sub(1),
            fmt_f64(c.turn_s)
        ));
    }
    Ok(d)
}

/// The simulator names configuration fields; a user knows the flags.
/// Every field named in `msg` is replaced, each only where it is a whole
/// word (`dwell_s` never inside another name).
pub fn flag_names(msg: &str) -> String {
    const FLAGS: [(&str, &str); 22] = [
        ("rotation_deg_s", "--rotate"),
        ("axis_tilt_deg", "--axis-tilt"),
        ("duration_s", "--duration"),
        ("sample_rate_hz", "--sample-rate"),
        ("lat_deg", "--lat"),
        ("heading_deg", "--heading"),
        ("scale_lsb_per_deg_s", "--scale"),
        ("bias_deg_h", "--bias"),
        ("arw_deg_sqrt_h", "--arw"),
        ("bias_instability_deg_h", "--bias-instability"),
        ("rrw_deg_h_sqrt_h", "--rrw"),
        ("drift_deg_h_per_h", "--drift"),
        ("drift_period_s", "--drift-period"),
        ("spikes_per_min", "--spikes-per-min"),
        ("spike_amplitude_lsb", "--spike-amplitude"),
        ("positions_deg", "--positions"),
        ("dwell_s", "--dwell"),
        ("turn_s", "--turn"),
        ("seed", "--seed"),
        ("quantum_deg_s", "--quantum"),
        ("filter", "--filter"),
        ("flicker_span", "--flicker-span"),
    ];
    let word = |c: char| c.is_alphanumeric() || c == '_';
    let mut out = String::with_capacity(msg.len() + 16);
    let mut rest = msg;
    // scan word by word: a word that is a field name becomes its flag
    while let Some(start) = rest.find(word) {
        out.push_str(&rest[..start]);
        let tail = &rest[start..];
        let len = tail.find(|c: char| !word(c)).unwrap_or(tail.len());
        let w = &tail[..len];
        match FLAGS.iter().find(|(field, _)| *field == w) {
            Some((_, flag)) => out.push_str(flag),
            None => out.push_str(w),
        }
        rest = &tail[len..];
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::flag_names;

    #[test]
    fn flag_names_replaces_whole_field_names_only() {
        assert_eq!(
            flag_names("invalid dwell_s: expected a positive finite number, got -1"),
            "invalid --dwell: expected a positive finite number, got -1"
        );
        // every field of the message, each a whole word only
        assert_eq!(
            flag_names("dwell_s exceeds duration_s; turn_s and my_dwell_s, dwell_s2"),
            "--dwell exceeds --duration; --turn and my_dwell_s, dwell_s2"
        );
        assert_eq!(flag_names("no fields here"), "no fields here");
    }
}
