//! The paper's pipeline as one stage: despike → detrend → smooth.
//!
//! The order is fixed: spikes first, because a spike biases the group means
//! that the average-point slope is computed from. Each stage is optional
//! ("none"). The pipeline keeps every intermediate column of each sample
//! (`raw`, `despiked`, `trend`, `detrended`, `compensated`, `outlier`) and
//! emits a [`Row`] once all stages have finalised that sample, so its look-
//! ahead is the sum of the stages' look-aheads.

use crate::despike::{HampelConfig, HampelPasses};
use crate::detrend::{DetrendError, DetrendMethod, Detrender, Segment};
use crate::savgol::{SavGol, SavGolError, Smoother};
use crate::stage::{Sample, Stage};
use crate::stats::Summary;

/// Default number of Hampel passes: the second catches bursts that break
/// one pass down (see [`HampelPasses`]).
pub const DEFAULT_DESPIKE_PASSES: usize = 1;

/// What to run.
#[derive(Debug, Clone)]
pub struct PipelineConfig {
    /// Hampel despiking and its number of passes, or none.
    pub despike: Option<(HampelConfig, usize)>,
    /// Detrending method, or none.
    pub detrend: Option<DetrendMethod>,
    /// Smoother design and number of passes, or none.
    pub smooth: Option<(SavGol, usize)>,
}

impl Default for PipelineConfig {
    /// The paper's pipeline with fogkit's defaults: Hampel (two passes),
    /// segmented average-point detrending with 1500-sample segments, one
    /// SG5 pass.
    fn default() -> Self {
        PipelineConfig {
            despike: Some((HampelConfig::default(), DEFAULT_DESPIKE_PASSES)),
            detrend: Some(DetrendMethod::Segmented(1500)),
            smooth: Some((SavGol::sg5(), 1)),
        }
    }
}

/// An invalid pipeline configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PipelineError {
    /// Bad despiker settings.
    #[error("{0}")]
    Despike(#[from] crate::despike::HampelError),
    /// Bad detrender settings.
    #[error("{0}")]
    Detrend(#[from] DetrendError),
    /// Bad smoother settings.
    #[error("{0}")]
    Smooth(#[from] SavGolError),
}

impl PipelineError {
    /// The `fogkit compensate` flag(s) (and Python keyword arguments) that
    /// set what is wrong, e.g. `--despike-passes`.
    pub fn flag(&self) -> &'static str {
        use crate::despike::HampelError;
        match self {
            PipelineError::Despike(HampelError::NoPasses | HampelError::TooManyPasses { .. }) => {
                "--despike-passes"
            }
            PipelineError::Despike(_) => "--despike-window/--despike-threshold/--despike-block",
            PipelineError::Detrend(_) => "--segment",
            PipelineError::Smooth(SavGolError::ZeroPasses | SavGolError::TooManyPasses { .. }) => {
                "--passes"
            }
            PipelineError::Smooth(_) => "--smooth/--passes",
        }
    }
}

/// One sample through every stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// 0-based sample number.
    pub index: u64,
    /// The input sample.
    pub raw: f64,
    /// After despiking (the raw value unless it was an outlier).
    pub despiked: f64,
    /// Whether the despiker flagged the sample.
    pub outlier: bool,
    /// The trend removed.
    pub trend: f64,
    /// Despiked minus trend.
    pub detrended: f64,
    /// After smoothing: the pipeline's output.
    pub compensated: f64,
}

impl Row {
    /// The first column that is not finite, with its value (finite input
    /// can overflow: a segment mean of values near `f64::MAX`).
    pub fn first_non_finite(&self) -> Option<(&'static str, f64)> {
        [
            ("despiked value", self.despiked),
            ("trend", self.trend),
            ("detrended value", self.detrended),
            ("compensated value", self.compensated),
        ]
        .into_iter()
        .find(|(_, v)| !v.is_finite())
    }
}

/// The running figures of a compensation, one [`Row`] at a time (report.json, `fogkit batch`): the raw
/// and compensated summaries (Welford's update, in row order) and the
/// outliers by sign.
#[derive(Debug, Clone, Copy, Default)]
pub struct CompensateTally {
    /// The raw column's summary.
    pub raw: Summary,
    /// The compensated column's summary.
    pub compensated: Summary,
    /// Samples the despiker replaced.
    pub outliers: u64,
    /// Of those, the ones above the replacing median (positive spikes).
    pub outliers_up: u64,
}

impl CompensateTally {
    /// Count one row.
    #[inline]
    pub fn add(&mut self, r: &Row) {
        self.raw.add(r.raw);
        self.compensated.add(r.compensated);
        self.outliers += r.outlier as u64;
        self.outliers_up += (r.outlier && r.raw > r.despiked) as u64;
    }
}

impl Sample for Row {
    fn value(&self) -> f64 {
        self.compensated
    }
}

/// The pipeline stage.
///
/// # Examples
/// ```
/// use fogkit::pipeline::{Pipeline, PipelineConfig};
/// use fogkit::Stage;
/// let x: Vec<f64> = (0..3000).map(|i| 100.0 + 0.01 * i as f64 + if i == 1234 { 500.0 } else { 0.0 }).collect();
/// let mut p = Pipeline::new(&PipelineConfig::default()).unwrap();
/// let rows = p.run(&x);
/// assert_eq!(rows.len(), 3000);
/// assert!(rows[1234].outlier);
/// assert!((rows[1234].compensated - rows[1233].compensated).abs() < 1.0);
/// ```
#[derive(Debug, Clone)]
pub struct Pipeline {
    despike: Option<HampelPasses>,
    detrend: Option<Detrender>,
    smooth: Option<Smoother>,
    /// Raw samples not yet despiked.
    raw: Vec<f64>,
    /// (raw, despiked, outlier) not yet detrended.
    despiked: Vec<(f64, f64, bool)>,
    /// Rows missing only `compensated`.
    detrended: Vec<Row>,
    next_index: u64,
    segments: Vec<Segment>,
    scratch_d: Vec<crate::despike::Despiked>,
    scratch_t: Vec<crate::detrend::Detrended>,
    scratch_v: Vec<f64>,
    scratch_s: Vec<f64>,
}

impl Pipeline {
    /// Build the stages of `cfg`.
    pub fn new(cfg: &PipelineConfig) -> Result<Self, PipelineError> {
        Ok(Pipeline {
            despike: cfg
                .despike
                .map(|(c, p)| HampelPasses::new(c, p))
                .transpose()?,
            detrend: cfg.detrend.map(Detrender::new).transpose()?,
            smooth: cfg
                .smooth
                .clone()
                .map(|(d, p)| Smoother::new(d, p))
                .transpose()?,
            raw: Vec::new(),
            despiked: Vec::new(),
            detrended: Vec::new(),
            next_index: 0,
            segments: Vec::new(),
            scratch_d: Vec::new(),
            scratch_t: Vec::new(),
            scratch_v: Vec::new(),
            scratch_s: Vec::new(),
        })
    }

    /// The labels of the stages that run, e.g. `["despike:hampel:7:4", …]`.
    pub fn labels(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(s) = &self.despike {
            v.push(s.label());
        }
        if let Some(s) = &self.detrend {
            v.push(s.label());
        }
        if let Some(s) = &self.smooth {
            v.push(s.label());
        }
        v
    }

    /// The detrender's segments completed so far (all after `finish`).
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Take the completed segments out (for long streams).
    pub fn take_segments(&mut self) -> Vec<Segment> {
        std::mem::take(&mut self.segments)
    }

    /// One push (or, with `end`, the finish) through the stages, a slice
    /// at a time: each stage's outputs are the first of the values waiting
    /// for it, in order, so the waiting rows are completed in bulk and the
    /// completed ones drained from the front (only the stages' look-ahead
    /// is left waiting, so the drains move little).
    fn step(&mut self, input: &[f64], end: bool, out: &mut Vec<Row>) {
        // 1. despike: (raw, despiked, outlier) for each despiker output
        let fed_from = self.despiked.len();
        match &mut self.despike {
            Some(h) => {
                self.raw.extend_from_slice(input);
                self.scratch_d.clear();
                h.push(input, &mut self.scratch_d);
                if end {
                    h.finish(&mut self.scratch_d);
                }
                let k = self.scratch_d.len();
                debug_assert!(k <= self.raw.len(), "one output per input");
                self.despiked.extend(
                    self.raw[..k]
                        .iter()
                        .zip(&self.scratch_d)
                        .map(|(&raw, d)| (raw, d.value, d.outlier)),
                );
                self.raw.drain(..k);
            }
            None => self.despiked.extend(input.iter().map(|&v| (v, v, false))),
        }
        // 2. detrend: feed the despiked values that have not been fed yet
        self.scratch_v.clear();
        self.scratch_v
            .extend(self.despiked[fed_from..].iter().map(|t| t.1));
        self.scratch_t.clear();
        match &mut self.detrend {
            Some(d) => {
                d.push(&self.scratch_v, &mut self.scratch_t);
                if end {
                    d.finish(&mut self.scratch_t);
                }
                self.segments.extend(d.take_segments());
            }
            None => {
                self.scratch_t
                    .extend(self.scratch_v.iter().map(|&v| crate::detrend::Detrended {
                        trend: 0.0,
                        value: v,
                    }))
            }
        }
        let m = self.scratch_t.len();
        debug_assert!(m <= self.despiked.len(), "one output per input");
        let base = self.next_index;
        self.detrended.extend(
            self.despiked[..m]
                .iter()
                .zip(&self.scratch_t)
                .zip(base..)
                .map(|((&(raw, despiked, outlier), t), index)| Row {
                    index,
                    raw,
                    despiked,
                    outlier,
                    trend: t.trend,
                    detrended: t.value,
                    compensated: t.value,
                }),
        );
        self.despiked.drain(..m);
        self.next_index += m as u64;
        // 3. smooth
        match &mut self.smooth {
            Some(s) => {
                self.scratch_v.clear();
                self.scratch_v
                    .extend(self.scratch_t.iter().map(|t| t.value));
                self.scratch_s.clear();
                s.push(&self.scratch_v, &mut self.scratch_s);
                if end {
                    s.finish(&mut self.scratch_s);
                }
                let c = self.scratch_s.len();
                debug_assert!(c <= self.detrended.len(), "one output per input");
                out.extend(
                    self.detrended
                        .drain(..c)
                        .zip(&self.scratch_s)
                        .map(|(row, &compensated)| Row { compensated, ..row }),
                );
            }
            None => {
                debug_assert_eq!(self.detrended.len(), m);
                out.append(&mut self.detrended);
            }
        }
        if end {
            debug_assert!(
                self.raw.is_empty() && self.despiked.is_empty() && self.detrended.is_empty()
            );
            self.next_index = 0;
        }
    }
}

impl Stage for Pipeline {
    type Out = Row;

    fn push(&mut self, input: &[f64], out: &mut Vec<Row>) {
        self.step(input, false, out);
    }

    fn finish(&mut self, out: &mut Vec<Row>) {
        self.step(&[], true, out);
    }

    fn lookahead(&self) -> usize {
        let a = self.despike.as_ref().map_or(0, |s| s.lookahead());
        let b = self.detrend.as_ref().map_or(0, |s| s.lookahead());
        let c = self.smooth.as_ref().map_or(0, |s| s.lookahead());
        a.saturating_add(b).saturating_add(c)
    }

    fn label(&self) -> String {
        self.labels().join(",")
    }
}
