//! One recording's figures for fleet characterisation: what `fogkit batch`
//! writes as one row of its summary, and what the Python package returns
//! for one array, from one definition.
//!
//! [`characterise`] runs, on the rate samples of one recording at a known
//! sample rate:
//!
//! * the paper's pipeline ([`Pipeline`], the configuration given): the
//!   mean, variance, min and max of the raw and the compensated record
//!   (Table 1), and the outliers the despiker replaced, by sign (above or
//!   below the replacing median);
//! * on the **raw** record: the bias (its mean) and the GJB 2426-style
//!   bias stability, the sample standard deviation (n − 1) of the means of
//!   consecutive non-overlapping 10 s and 100 s windows (a partial last
//!   window is not used; `None` when fewer than two windows fit), as
//!   `fogkit allan --json` reports them;
//! * on the **raw** record: the IEEE-952 noise terms of its overlapping
//!   Allan deviation ([`fit_record`], as `fogkit allan --json` fits them),
//!   with their bounds.
//!
//! [`Figures::columns`] turns them into the summary's named columns, rate
//! figures in °/h (noise terms in their gyro units) when the unit's
//! conversion is known, empty (`None`) otherwise; Table 1 is in input units
//! as the paper gives it. The column names and their order are the
//! contract of `fogkit batch`'s SUMMARY.csv ([`COLUMNS`]).
//!
//! # Examples
//! ```
//! use fogkit::fleet::{characterise, COLUMNS};
//! use fogkit::pipeline::PipelineConfig;
//! // a constant rate with one spike, at 100 Hz
//! let mut x: Vec<f64> = (0..20_000).map(|i| 100.0 + ((i * 7919) % 13) as f64 - 6.0).collect();
//! x[5000] = 1e4;
//! let f = characterise(&x, 100.0, &PipelineConfig::default()).unwrap();
//! assert_eq!(f.samples, 20_000);
//! assert!(f.outliers >= 1 && f.outliers_positive >= 1);
//! let cols = f.columns(Some(1.0));
//! assert_eq!(cols.len(), COLUMNS.len());
//! assert_eq!(cols[0], ("samples", Some(20_000.0)));
//! ```

use crate::allan::curve::fit_record;
use crate::allan::dev::try_rate_to_phase;
use crate::allan::fit::{NoiseTerms, Term, TermKind};
use crate::pipeline::{CompensateTally, Pipeline, PipelineConfig};
use crate::stats::{bias_stability, Summary};

/// Samples pushed through the pipeline at a time.
const CHUNK: usize = 1 << 16;

/// Why a recording could not be characterised.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CharacteriseError {
    /// No samples at all.
    #[error("no samples")]
    Empty,
    /// The sample rate is not a positive finite number.
    #[error("expected a positive sample rate in Hz, found {0}")]
    BadRate(f64),
    /// The pipeline configuration is invalid.
    #[error("{0}")]
    Pipeline(String),
    /// A stage's output is not finite (inputs near the f64 limit).
    #[error(
        "sample {index}: the pipeline's {column} is not finite ({value}) for the input value \
         {raw}: expected values within about ±1e300"
    )]
    NotFinite {
        /// 0-based sample.
        index: u64,
        /// The stage's column (`despiked value`, `trend`, …).
        column: &'static str,
        /// Its value.
        value: f64,
        /// The input value.
        raw: f64,
    },
    /// The integrated angle could not be held in memory.
    #[error("not enough memory for the integrated angle of {0} samples")]
    OutOfMemory(usize),
}

/// The figures of one recording (input units; see [`Figures::columns`]
/// for the converted, named values).
#[derive(Debug, Clone)]
pub struct Figures {
    /// Samples.
    pub samples: usize,
    /// The sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Mean, variance, min and max of the raw record.
    pub raw: Summary,
    /// The same of the compensated record.
    pub compensated: Summary,
    /// Samples the despiker replaced.
    pub outliers: u64,
    /// Of those, the ones above their replacement.
    pub outliers_positive: u64,
    /// The bias: the raw record's mean as [`Summary::of`] computes it (as
    /// `fogkit allan --json` reports it; it may differ from `raw.mean()`,
    /// summed sample by sample as `compensate --report` does, in the last
    /// digits).
    pub bias: f64,
    /// Bias stability of the raw record over 10 s windows, input units.
    pub bias_stability_10s: Option<f64>,
    /// The same over 100 s windows.
    pub bias_stability_100s: Option<f64>,
    /// The noise terms of the raw record's Allan curve, in input units,
    /// or why they could not be fitted.
    pub terms: Result<NoiseTerms, String>,
}

/// The summary's columns after `id, path, status, error`, in order, with
/// their units in their names (`_deg_h`: °/h; `_input_units`: the
/// recording's own unit; noise terms in their IEEE-952 gyro units).
pub const COLUMNS: &[&str] = &[
    "samples",
    "duration_s",
    "sample_rate_hz",
    "raw_mean_input_units",
    "raw_variance_input_units",
    "raw_min_input_units",
    "raw_max_input_units",
    "compensated_mean_input_units",
    "compensated_variance_input_units",
    "compensated_min_input_units",
    "compensated_max_input_units",
    "variance_reduction",
    "outliers",
    "outliers_positive",
    "outliers_negative",
    "bias_deg_h",
    "bias_stability_10s_deg_h",
    "bias_stability_100s_deg_h",
    "arw_deg_sqrt_h",
    "arw_deg_sqrt_h_lo",
    "arw_deg_sqrt_h_hi",
    "bias_instability_deg_h",
    "bias_instability_deg_h_lo",
    "bias_instability_deg_h_hi",
    "rrw_deg_h_sqrt_h",
    "rrw_deg_h_sqrt_h_lo",
    "rrw_deg_h_sqrt_h_hi",
];

/// Characterise one recording: `rate` sampled at `sample_rate_hz`,
/// compensated with `cfg` (see the module doc).
///
/// # Errors
/// [`CharacteriseError`]: no samples, a bad rate or configuration, a
/// stage output that overflows, not enough memory.
pub fn characterise(
    rate: &[f64],
    sample_rate_hz: f64,
    cfg: &PipelineConfig,
) -> Result<Figures, CharacteriseError> {
    if rate.is_empty() {
        return Err(CharacteriseError::Empty);
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(CharacteriseError::BadRate(sample_rate_hz));
    }
    let mut pipeline =
        Pipeline::new(cfg).map_err(|e| CharacteriseError::Pipeline(e.to_string()))?;
    let mut tally = CompensateTally::default();
    pipeline.run_pieces(rate, CHUNK, |cols| {
        if let Some(r) = cols.first_non_finite() {
            let (column, value) = r.first_non_finite().expect("a non-finite column");
            return Err(CharacteriseError::NotFinite {
                index: r.index,
                column,
                value,
                raw: r.raw,
            });
        }
        tally.add_columns(cols);
        Ok(())
    })?;
    let window = |s: f64| (s * sample_rate_hz).round() as usize;
    let tau0 = 1.0 / sample_rate_hz;
    let terms = match try_rate_to_phase(rate, tau0) {
        Err(_) => return Err(CharacteriseError::OutOfMemory(rate.len())),
        Ok(phase) if phase.iter().all(|v| v.is_finite()) => fit_record(&phase, tau0)
            .map(|f| f.terms)
            .map_err(|e| e.to_string()),
        Ok(_) => Err("the integrated angle overflows f64".to_string()),
    };
    Ok(Figures {
        samples: rate.len(),
        sample_rate_hz,
        raw: tally.raw(),
        compensated: tally.compensated(),
        outliers: tally.outliers,
        outliers_positive: tally.outliers_up,
        bias: Summary::of(rate).mean(),
        bias_stability_10s: bias_stability(rate, window(10.0)),
        bias_stability_100s: bias_stability(rate, window(100.0)),
        terms,
    })
}

impl Figures {
    /// The recording's length, s.
    pub fn duration_s(&self) -> f64 {
        self.samples as f64 / self.sample_rate_hz
    }

    /// The values of [`COLUMNS`], in order; `to_deg_h` converts the input
    /// unit to °/h (`None`: the unit is unknown and the physical columns
    /// are empty). Non-finite values are `None`.
    pub fn columns(&self, to_deg_h: Option<f64>) -> Vec<(&'static str, Option<f64>)> {
        let fin = |v: f64| v.is_finite().then_some(v);
        let deg = |v: Option<f64>| match (v, to_deg_h) {
            (Some(v), Some(k)) => fin(v * k),
            _ => None,
        };
        let (r, c) = (&self.raw, &self.compensated);
        let mut v: Vec<Option<f64>> = vec![
            Some(self.samples as f64),
            fin(self.duration_s()),
            fin(self.sample_rate_hz),
            fin(r.mean()),
            fin(r.variance()),
            fin(r.min()),
            fin(r.max()),
            fin(c.mean()),
            fin(c.variance()),
            fin(c.min()),
            fin(c.max()),
            fin(r.variance() / c.variance()),
            Some(self.outliers as f64),
            Some(self.outliers_positive as f64),
            Some((self.outliers - self.outliers_positive) as f64),
            deg(Some(self.bias)),
            deg(self.bias_stability_10s),
            deg(self.bias_stability_100s),
        ];
        for k in [TermKind::Arw, TermKind::BiasInstability, TermKind::Rrw] {
            let (value, lo, hi) = match (&self.terms, to_deg_h) {
                (Ok(t), Some(d)) => match t.term(k) {
                    Term::Supported { value, lo, hi, .. } => {
                        let f = k.to_gyro_units(d);
                        (fin(value * f), fin(lo * f), fin(hi * f))
                    }
                    Term::Unsupported { .. } => (None, None, None),
                },
                _ => (None, None, None),
            };
            v.extend([value, lo, hi]);
        }
        COLUMNS.iter().copied().zip(v).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{SimConfig, Simulator};
    use crate::Stage;

    #[test]
    fn table_one_is_the_pipelines() {
        // against the pipeline run by hand
        let x: Vec<f64> = (0..30_000)
            .map(|i| ((i as f64) * 0.37).sin() * 5.0 + if i % 997 == 0 { 400.0 } else { 0.0 })
            .collect();
        let cfg = PipelineConfig::default();
        let f = characterise(&x, 200.0, &cfg).unwrap();
        let mut p = Pipeline::new(&cfg).unwrap();
        let mut rows = Vec::new();
        p.push(&x, &mut rows);
        p.finish(&mut rows);
        // summarised in blocks, as compensate's report summarises them
        let block = crate::pipeline::TALLY_BLOCK;
        let c: Vec<f64> = rows.iter().map(|r| r.compensated).collect();
        let comp = Summary::of_chunks(&c, block);
        let raw = Summary::of_chunks(&x, block);
        assert_eq!(f.compensated.mean(), comp.mean());
        assert_eq!(f.compensated.variance(), comp.variance());
        assert_eq!(f.raw.variance(), raw.variance());
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
        assert!(close(f.raw.variance(), Summary::of(&x).variance()));
        assert_eq!(f.outliers, rows.iter().filter(|r| r.outlier).count() as u64);
        assert_eq!(
            f.outliers_positive, f.outliers,
            "the spikes are all positive"
        );
        assert_eq!(f.bias_stability_10s, bias_stability(&x, 2000));
        assert_eq!(f.bias_stability_100s, None, "150 s: one 100 s window");
    }

    #[test]
    fn columns_convert_and_name_their_units() {
        let cfg = SimConfig {
            duration_s: 2000.0,
            seed: 7,
            ..SimConfig::paper()
        };
        let mut sim = Simulator::new(&cfg).unwrap();
        let mut rate = Vec::new();
        while let Some(s) = sim.next_sample() {
            rate.push(s.rate);
        }
        let f = characterise(&rate, 100.0, &PipelineConfig::default()).unwrap();
        let k = 3600.0 / 34_000.0; // LSB → °/h at the paper's scale
        let with = f.columns(Some(k));
        let without = f.columns(None);
        let get =
            |c: &[(&str, Option<f64>)], name: &str| c.iter().find(|(n, _)| *n == name).unwrap().1;
        assert_eq!(get(&with, "bias_deg_h"), Some(f.bias * k));
        assert!((f.bias - f.raw.mean()).abs() <= 1e-12 * f.bias.abs());
        assert_eq!(get(&without, "bias_deg_h"), None);
        assert_eq!(
            get(&with, "raw_variance_input_units"),
            get(&without, "raw_variance_input_units")
        );
        let arw = get(&with, "arw_deg_sqrt_h").expect("the paper gyro's ARW is fitted");
        let lo = get(&with, "arw_deg_sqrt_h_lo").unwrap();
        let hi = get(&with, "arw_deg_sqrt_h_hi").unwrap();
        assert!(lo <= arw && arw <= hi);
        assert_eq!(get(&with, "duration_s"), Some(2000.0));
    }

    #[test]
    fn bad_inputs() {
        let cfg = PipelineConfig::default();
        assert_eq!(
            characterise(&[], 100.0, &cfg).unwrap_err(),
            CharacteriseError::Empty
        );
        assert_eq!(
            characterise(&[1.0; 100], 0.0, &cfg).unwrap_err(),
            CharacteriseError::BadRate(0.0)
        );
    }
}
