//! The figures of `fogkit compensate --plot`: the raw rate, the fitted
//! trend over the data behind it, the compensated rate, and raw against
//! compensated with a zoom of a few seconds.
//!
//! How they are drawn, and why:
//! * raw, compensated and the overlay share one y range, robust: the
//!   despiked data's extent, at most 6 robust σ (1.4826·MAD) about their
//!   median, so the noise fills the panel and the variance reduction shows
//!   as a narrower band; samples beyond it are marked ▲/▼ at the edge
//!   (flagged outliers in vermillion, others in grey), never stretched to;
//! * traces behind others are semi-transparent, and each signal has a
//!   moving mean (of about 1 s of samples, or 100 samples without a rate);
//! * the trend is drawn over the despiked data's moving means (light grey),
//!   with the segment boundaries and each segment's K when there are few
//!   enough segments to label, and the true signal (dashed) when a truth
//!   file is given, so a noise-driven slope is seen as one;
//! * a right axis in deg/h when the unit is known (not for deg/h input);
//! * the Okabe–Ito palette ([`super::palette`]).
//!
//! Memory is bounded for any record length: envelopes and block means
//! halve their resolution as they grow, the robust range is read from a
//! decimated sample, and at most [`MAX_OUTLIERS_MARKED`] outliers are kept.

use super::palette::{BLACK, BLUE, GREY, LIGHT_GREY, VERMILLION};
use super::{fmt_sig, Envelope, Figure, Panel, SecondaryAxis, Series, Stroke};
use crate::error::CliResult;
use crate::output::Pending;
use fogkit::detrend::{DetrendMethod, Segment};
use fogkit::pipeline::Row;
use fogkit::stats::Summary;
use std::collections::VecDeque;
use std::path::Path;

/// Flagged outliers kept for marking (the rest are counted).
pub const MAX_OUTLIERS_MARKED: usize = 20_000;
/// Points of a moving-mean line (at most about twice this).
const MEANS_CAP: usize = 2_000;
/// Samples of the decimated sample the robust range is read from.
const SAMPLE_CAP: usize = 1 << 16;
/// Segments labelled with their K at most.
const MAX_K_LABELS: usize = 8;
/// Segment boundaries drawn at most.
const MAX_BOUNDARIES: usize = 60;
/// Half-width of the robust range, robust standard deviations.
const ROBUST_SIGMAS: f64 = 6.0;

/// Means of consecutive blocks of samples, the block doubling (pairs of
/// blocks merged) when there are more than `2·cap`.
#[derive(Debug, Clone)]
struct BlockMeans {
    block: usize,
    cap: usize,
    /// (sum of x, sum of v, count) per finished block
    done: Vec<(f64, f64, usize)>,
    cur: (f64, f64, usize),
}

impl BlockMeans {
    fn new(block: usize, cap: usize) -> Self {
        BlockMeans {
            block: block.max(1),
            cap,
            done: Vec::new(),
            cur: (0.0, 0.0, 0),
        }
    }

    fn push(&mut self, x: f64, v: f64) {
        self.cur.0 += x;
        self.cur.1 += v;
        self.cur.2 += 1;
        if self.cur.2 == self.block {
            self.done.push(self.cur);
            self.cur = (0.0, 0.0, 0);
            if self.done.len() >= 2 * self.cap {
                self.done = self
                    .done
                    .chunks(2)
                    .map(|c| {
                        c.iter()
                            .fold((0.0, 0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2))
                    })
                    .collect();
                self.block *= 2;
            }
        }
    }

    /// (mean x, mean v) of each block, the partial last one included.
    fn path(&self) -> Vec<(f64, f64)> {
        let last = (self.cur.2 > 0).then_some(self.cur);
        self.done
            .iter()
            .chain(last.iter())
            .map(|&(x, v, n)| (x / n as f64, v / n as f64))
            .collect()
    }
}

/// Every `stride`-th value, the stride doubling when the sample is full.
#[derive(Debug, Clone, Default)]
struct Decimated {
    stride: u64,
    seen: u64,
    values: Vec<f64>,
}

impl Decimated {
    fn push(&mut self, v: f64) {
        if self.stride == 0 {
            self.stride = 1;
        }
        if self.seen.is_multiple_of(self.stride) {
            self.values.push(v);
            if self.values.len() >= SAMPLE_CAP {
                self.values = self.values.iter().copied().step_by(2).collect();
                self.stride *= 2;
            }
        }
        self.seen += 1;
    }

    /// Median and robust standard deviation (1.4826·MAD).
    fn median_sigma(&self) -> Option<(f64, f64)> {
        let mut v: Vec<f64> = self
            .values
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect();
        let med = fogkit::stats::median(&mut v)?;
        let mut dev: Vec<f64> = v.iter().map(|x| (x - med).abs()).collect();
        let mad = fogkit::stats::median(&mut dev)?;
        Some((med, fogkit::despike::MAD_TO_SIGMA * mad))
    }
}

/// One sample of the zoom panel.
#[derive(Debug, Clone, Copy)]
struct ZoomRow {
    x: f64,
    raw: f64,
    compensated: f64,
    outlier: bool,
}

/// A window of consecutive samples for the zoom panel: centred on the
/// first flagged outlier that has half a window before it, else the first
/// window of the record.
#[derive(Debug, Clone)]
struct Zoom {
    len: usize,
    first: Vec<ZoomRow>,
    before: VecDeque<ZoomRow>,
    around: Vec<ZoomRow>,
    /// whether `around` is being filled / is complete
    state: ZoomState,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ZoomState {
    Waiting,
    Filling,
    Done,
}

impl Zoom {
    fn new(len: usize) -> Self {
        Zoom {
            len: len.max(10),
            first: Vec::new(),
            before: VecDeque::new(),
            around: Vec::new(),
            state: ZoomState::Waiting,
        }
    }

    fn push(&mut self, z: ZoomRow) {
        if self.first.len() < self.len {
            self.first.push(z);
        }
        match self.state {
            ZoomState::Waiting => {
                if z.outlier && self.before.len() == self.len / 2 {
                    self.around.extend(self.before.drain(..));
                    self.around.push(z);
                    self.state = ZoomState::Filling;
                } else {
                    self.before.push_back(z);
                    if self.before.len() > self.len / 2 {
                        self.before.pop_front();
                    }
                }
            }
            ZoomState::Filling => {
                self.around.push(z);
                if self.around.len() >= self.len {
                    self.state = ZoomState::Done;
                }
            }
            ZoomState::Done => {}
        }
    }

    /// The window and whether it is around an outlier.
    fn rows(&self) -> (&[ZoomRow], bool) {
        if self.state == ZoomState::Waiting {
            (&self.first, false)
        } else {
            (&self.around, true)
        }
    }
}

/// The streaming data of the compensate figures: push every row of the
/// pipeline's output, then draw with [`compensate_figures`].
#[derive(Debug, Clone)]
pub struct CompensatePlots {
    x_is_time: bool,
    raw: Envelope,
    comp: Envelope,
    raw_means: Option<BlockMeans>,
    comp_means: Option<BlockMeans>,
    desp_means: Option<BlockMeans>,
    truth_means: Option<BlockMeans>,
    truth: Option<Vec<f64>>,
    /// the first sample, held until the second tells the block length
    held: Option<(f64, f64, f64, f64, u64)>,
    desp_sample: Decimated,
    desp_lo: f64,
    desp_hi: f64,
    raw_sum: Summary,
    comp_sum: Summary,
    outliers: Vec<(f64, f64)>,
    outlier_count: u64,
    /// (index, x) every 256 samples: x of any sample index by interpolation
    xmap: Vec<(u64, f64)>,
    next_mark: u64,
    zoom: Zoom,
}

impl CompensatePlots {
    /// Plot data for a record whose x is time in seconds (`x_is_time`,
    /// with the sample rate `fs` when known in advance) or the sample
    /// index; `truth`: the true signal per sample (from `--truth`).
    pub fn new(x_is_time: bool, fs: Option<f64>, truth: Option<Vec<f64>>) -> Self {
        // a zoom of 2 s (50 to 400 samples), or 200 samples
        let zoom = match fs.filter(|f| f.is_finite() && *f > 0.0) {
            Some(f) => ((2.0 * f).round() as usize).clamp(50, 400),
            None => 200,
        };
        CompensatePlots {
            x_is_time,
            raw: Envelope::new(2000),
            comp: Envelope::new(2000),
            raw_means: None,
            comp_means: None,
            desp_means: None,
            truth_means: None,
            truth,
            held: None,
            desp_sample: Decimated::default(),
            desp_lo: f64::INFINITY,
            desp_hi: f64::NEG_INFINITY,
            raw_sum: Summary::default(),
            comp_sum: Summary::default(),
            outliers: Vec::new(),
            outlier_count: 0,
            xmap: Vec::new(),
            next_mark: 0,
            zoom: Zoom::new(zoom),
        }
    }

    /// Add the next row of the pipeline's output, at abscissa `x`.
    pub fn push(&mut self, x: f64, r: &Row) {
        self.raw.push(x, r.raw);
        self.comp.push(x, r.compensated);
        let here = (x, r.raw, r.compensated, r.despiked, r.index);
        match (self.raw_means.is_some(), self.held.take()) {
            (true, _) => self.push_means(here),
            (false, None) => self.held = Some(here),
            (false, Some(first)) => {
                // about 1 s of samples (at least 5), or 100 samples
                let dx = x - first.0;
                let block = if self.x_is_time && dx > 0.0 && dx.is_finite() {
                    ((1.0 / dx).round().min(1e9) as usize).max(5)
                } else {
                    100
                };
                let m = BlockMeans::new(block, MEANS_CAP);
                self.raw_means = Some(m.clone());
                self.comp_means = Some(m.clone());
                self.desp_means = Some(m.clone());
                self.truth_means = self.truth.as_ref().map(|_| m);
                self.push_means(first);
                self.push_means(here);
            }
        }
        self.desp_sample.push(r.despiked);
        self.desp_lo = self.desp_lo.min(r.despiked);
        self.desp_hi = self.desp_hi.max(r.despiked);
        self.raw_sum.add(r.raw);
        self.comp_sum.add(r.compensated);
        if r.outlier {
            self.outlier_count += 1;
            if self.outliers.len() < MAX_OUTLIERS_MARKED {
                self.outliers.push((x, r.raw));
            }
        }
        self.zoom.push(ZoomRow {
            x,
            raw: r.raw,
            compensated: r.compensated,
            outlier: r.outlier,
        });
        if r.index >= self.next_mark {
            self.xmap.push((r.index, x));
            self.next_mark = r.index + 256;
        }
    }

    fn push_means(&mut self, (x, raw, comp, desp, index): (f64, f64, f64, f64, u64)) {
        let (Some(r), Some(c), Some(d)) = (
            self.raw_means.as_mut(),
            self.comp_means.as_mut(),
            self.desp_means.as_mut(),
        ) else {
            return;
        };
        r.push(x, raw);
        c.push(x, comp);
        d.push(x, desp);
        let t = self.truth.as_ref().and_then(|t| t.get(index as usize));
        if let (Some(m), Some(&t)) = (self.truth_means.as_mut(), t) {
            m.push(x, t);
        }
    }

    /// The moving means (raw, compensated, despiked, truth) and the x span
    /// of a block.
    fn means(&self) -> [Vec<(f64, f64)>; 4] {
        let path = |m: &Option<BlockMeans>, v: Option<f64>| match (m, self.held) {
            (Some(m), _) => m.path(),
            (None, Some(h)) => v.map(|v| vec![(h.0, v)]).unwrap_or_default(),
            (None, None) => Vec::new(),
        };
        let h = self.held;
        let truth0 = self
            .truth
            .as_ref()
            .and_then(|t| t.first().copied())
            .filter(|_| h.is_some());
        [
            path(&self.raw_means, h.map(|h| h.1)),
            path(&self.comp_means, h.map(|h| h.2)),
            path(&self.desp_means, h.map(|h| h.3)),
            path(&self.truth_means, truth0),
        ]
    }

    /// Samples per moving-mean block (at the end: after any doubling).
    fn block(&self) -> usize {
        self.raw_means.as_ref().map_or(1, |m| m.block)
    }

    /// x of sample `i`, interpolated from the sparse map.
    pub fn x_of(&self, i: f64) -> f64 {
        let k = self.xmap.partition_point(|&(j, _)| (j as f64) <= i);
        match (
            k.checked_sub(1).and_then(|a| self.xmap.get(a)),
            self.xmap.get(k),
        ) {
            (Some(&(ja, xa)), Some(&(jb, xb))) => {
                xa + (xb - xa) * (i - ja as f64) / (jb - ja) as f64
            }
            (Some(&(ja, xa)), None) => {
                // past the last mark: extrapolate with the last interval,
                // or the spacing of the record's samples
                let n = self.xmap.len();
                let dx = if n >= 2 {
                    let (j0, x0) = self.xmap[n - 2];
                    (xa - x0) / (ja - j0) as f64
                } else {
                    self.spacing()
                };
                xa + dx * (i - ja as f64)
            }
            _ => i,
        }
    }

    /// The x spacing of consecutive samples (from the zoom's first rows).
    fn spacing(&self) -> f64 {
        match self.zoom.first.as_slice() {
            [a, b, ..] if b.x > a.x => b.x - a.x,
            _ => 1.0,
        }
    }

    /// The shared y range of the raw, compensated and overlay panels (data
    /// units): the despiked data's extent, at most 6 robust σ about their
    /// median, padded 5 %.
    fn robust_range(&self) -> (f64, f64) {
        let (mut lo, mut hi) = (self.desp_lo, self.desp_hi);
        if let Some((med, sigma)) = self.desp_sample.median_sigma() {
            if sigma > 0.0 && sigma.is_finite() {
                lo = lo.max(med - ROBUST_SIGMAS * sigma);
                hi = hi.min(med + ROBUST_SIGMAS * sigma);
            }
        }
        padded(lo, hi, 0.05)
    }
}

/// `lo..hi` widened by `pad` of the width on each side (a single value
/// gets ± 5 % or ± 1), as data units.
fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    let r = super::AxisRange::linear(lo, hi, pad);
    (r.to_data(r.lo), r.to_data(r.hi))
}

/// What the compensate figures say about the run.
#[derive(Debug, Clone)]
pub struct CompensateContext<'a> {
    /// The input's name (file name, or `<stdin>`).
    pub file: &'a str,
    /// The rate unit's label (`LSB`, `deg/s`, …).
    pub unit: &'a str,
    /// Factor from the input unit to deg/h, when known.
    pub to_deg_h: Option<f64>,
    /// The sample rate, Hz, when known.
    pub sample_rate_hz: Option<f64>,
    /// Whether x is time in seconds (a time column or a sample rate).
    pub x_is_time: bool,
    /// The detrender's segments.
    pub segments: &'a [Segment],
    /// The detrending method.
    pub detrend: Option<DetrendMethod>,
    /// The pipeline's stage labels (`despike:hampel:15:4.5`, …).
    pub stages: &'a [String],
}

/// A figure of the compensate set, with its file stem.
#[derive(Debug, Clone)]
pub struct NamedFigure {
    /// File stem: `fig1_raw`, `fig2_trend`, `fig3_compensated`, `fig4_overlay`.
    pub name: &'static str,
    /// The figure.
    pub figure: Figure,
}

/// Draw every figure of `plots` into `dir` as `<name>.png` and
/// `<name>.svg` (temporary files, renamed with the run's other outputs).
pub fn write_compensate_figures(
    dir: &Path,
    plots: &CompensatePlots,
    ctx: &CompensateContext<'_>,
) -> CliResult<Pending> {
    let mut pending = Pending::default();
    for f in compensate_figures(plots, ctx) {
        pending.add(f.figure.write(&dir.join(f.name))?);
    }
    Ok(pending)
}

/// The four compensate figures, in order: `fig1_raw`, `fig2_trend`,
/// `fig3_compensated`, `fig4_overlay`. Render each with
/// [`Figure::svg_string`] (inline SVG) or [`Figure::png_bytes`].
pub fn compensate_figures(
    plots: &CompensatePlots,
    ctx: &CompensateContext<'_>,
) -> Vec<NamedFigure> {
    let p = plots;
    let unit = ctx.unit;
    let x_label = if ctx.x_is_time {
        "time (s)"
    } else {
        "sample index"
    };
    let y_label = format!("rate ({unit})");
    // a right axis in deg/h, unless the input is in deg/h already
    let secondary = ctx
        .to_deg_h
        .filter(|k| k.is_finite() && *k > 0.0 && *k != 1.0)
        .map(|k| SecondaryAxis {
            factor: k,
            label: "rate (deg/h)".into(),
        });
    let n = p.raw_sum.count();
    let record = record_text(n, ctx);
    let [raw_means, comp_means, desp_means, truth_means] = p.means();
    let block_s = p.block() as f64 * p.spacing();
    let mean_label = if ctx.x_is_time {
        format!("moving mean ({} s)", fmt_sig(block_s, 2))
    } else {
        format!("moving mean ({} samples)", p.block())
    };
    let yr = p.robust_range();
    let sd = |s: &Summary| s.variance().sqrt();
    let (raw_sd, comp_sd) = (sd(&p.raw_sum), sd(&p.comp_sum));
    let panel = |series: Vec<Series>| Panel {
        y_range: Some(yr),
        secondary: secondary.clone(),
        series,
        ..Panel::new(x_label, y_label.clone())
    };
    let outliers = |label: &str| Series::Markers {
        label: label.into(),
        color: VERMILLION,
        size: 4,
        points: p.outliers.clone(),
    };
    let flagged = if p.outlier_count as usize > p.outliers.len() {
        format!(
            "flagged outliers (first {} of {} marked)",
            p.outliers.len(),
            p.outlier_count
        )
    } else {
        format!("flagged outliers ({})", p.outlier_count)
    };
    let clip_note = |env: &Envelope| {
        let beyond = beyond_range(env, yr);
        if beyond == 0 {
            String::new()
        } else {
            "values beyond the y axis are marked ▲/▼ at its edge".to_string()
        }
    };
    let despike = ctx
        .stages
        .iter()
        .find(|s| s.starts_with("despike"))
        .map_or("no despiking: no outliers flagged".to_string(), |s| {
            format!("outliers flagged by {s}")
        });

    // fig1: the raw rate
    let mut s1 = vec![Series::Line {
        label: format!("raw (σ = {} {unit})", fmt_sig(raw_sd, 3)),
        color: BLUE,
        alpha: 0.55,
        width: 1,
        stroke: Stroke::Solid,
        points: p.raw.path(),
    }];
    s1.extend(unflagged_beyond(&p.raw, yr, &p.outliers));
    s1.push(Series::Line {
        label: mean_label.clone(),
        color: BLACK,
        alpha: 1.0,
        width: 2,
        stroke: Stroke::Solid,
        points: raw_means.clone(),
    });
    s1.push(outliers(&flagged));
    let fig1 = Figure {
        title: format!("Raw rate: {}", ctx.file),
        subtitle: format!("{record}; {despike}; y range: the despiked data's, as in fig3 and fig4"),
        size: (1200, 650),
        panels: vec![Panel {
            note: clip_note(&p.raw),
            ..panel(s1)
        }],
    };

    // fig2: the trend over the data behind it
    let fig2 = trend_figure(
        p,
        ctx,
        &record,
        x_label,
        &y_label,
        secondary.clone(),
        &desp_means,
        &truth_means,
        &mean_label,
    );

    // fig3: the compensated rate
    let mut s3 = vec![Series::Line {
        label: format!("compensated (σ = {} {unit})", fmt_sig(comp_sd, 3)),
        color: BLUE,
        alpha: 0.75,
        width: 1,
        stroke: Stroke::Solid,
        points: p.comp.path(),
    }];
    s3.extend(unflagged_beyond(&p.comp, yr, &[]));
    s3.push(Series::Line {
        label: mean_label.clone(),
        color: BLACK,
        alpha: 1.0,
        width: 2,
        stroke: Stroke::Solid,
        points: comp_means,
    });
    let fig3 = Figure {
        title: format!("Compensated rate: {}", ctx.file),
        subtitle: format!(
            "{record}; {}; y range as in fig1 and fig4",
            ctx.stages.join(" → ")
        ),
        size: (1200, 650),
        panels: vec![Panel {
            note: clip_note(&p.comp),
            ..panel(s3)
        }],
    };

    // fig4: raw against compensated, the whole record and a zoom
    let (rv, cv) = (p.raw_sum.variance(), p.comp_sum.variance());
    let ratio = if cv > 0.0 { rv / cv } else { f64::INFINITY };
    let mut s4 = vec![Series::Line {
        label: format!("raw (σ = {} {unit})", fmt_sig(raw_sd, 3)),
        color: GREY,
        alpha: 0.45,
        width: 1,
        stroke: Stroke::Solid,
        points: p.raw.path(),
    }];
    s4.extend(unflagged_beyond(&p.raw, yr, &p.outliers));
    s4.push(Series::Line {
        label: format!("compensated (σ = {} {unit})", fmt_sig(comp_sd, 3)),
        color: BLUE,
        alpha: 0.8,
        width: 1,
        stroke: Stroke::Solid,
        points: p.comp.path(),
    });
    s4.push(outliers(&flagged));
    let top = Panel {
        weight: 3,
        note: clip_note(&p.raw),
        ..panel(s4)
    };
    let (rows, at_outlier) = p.zoom.rows();
    let zx: Vec<f64> = rows.iter().map(|z| z.x).collect();
    let zoom_note = match (zx.first(), zx.last()) {
        (Some(a), Some(b)) => {
            let what = if at_outlier {
                "around the first flagged outlier"
            } else {
                "at the start of the record"
            };
            let span = if ctx.x_is_time {
                format!("{} s", fmt_sig(b - a, 2))
            } else {
                format!("{} samples", rows.len())
            };
            format!("zoom: {span} {what}")
        }
        _ => String::new(),
    };
    let zoom = Panel {
        weight: 2,
        note: zoom_note,
        ..panel(vec![
            Series::Line {
                label: "raw".into(),
                color: GREY,
                alpha: 0.7,
                width: 1,
                stroke: Stroke::Solid,
                points: rows.iter().map(|z| (z.x, z.raw)).collect(),
            },
            Series::Line {
                label: "compensated".into(),
                color: BLUE,
                alpha: 1.0,
                width: 2,
                stroke: Stroke::Solid,
                points: rows.iter().map(|z| (z.x, z.compensated)).collect(),
            },
            Series::Markers {
                label: "flagged outlier (replaced by the window median)".into(),
                color: VERMILLION,
                size: 4,
                points: rows
                    .iter()
                    .filter(|z| z.outlier)
                    .map(|z| (z.x, z.raw))
                    .collect(),
            },
        ])
    };
    let fig4 = Figure {
        title: format!("Raw vs compensated: {}", ctx.file),
        subtitle: format!(
            "{record}; variance {} → {} {unit}² (reduced {}×); same y range in both panels",
            fmt_sig(rv, 4),
            fmt_sig(cv, 4),
            fmt_sig(ratio, 3)
        ),
        size: (1200, 1000),
        panels: vec![top, zoom],
    };
    vec![
        NamedFigure {
            name: "fig1_raw",
            figure: fig1,
        },
        NamedFigure {
            name: "fig2_trend",
            figure: fig2,
        },
        NamedFigure {
            name: "fig3_compensated",
            figure: fig3,
        },
        NamedFigure {
            name: "fig4_overlay",
            figure: fig4,
        },
    ]
}

/// "90 s at 100 Hz, 9000 samples" (or the sample count alone).
fn record_text(n: u64, ctx: &CompensateContext<'_>) -> String {
    match ctx.sample_rate_hz.filter(|f| f.is_finite() && *f > 0.0) {
        Some(fs) => format!(
            "{} s at {} Hz, {n} samples",
            fmt_sig(n as f64 / fs, 3),
            fmt_sig(fs, 4)
        ),
        None => format!("{n} samples"),
    }
}

/// How many envelope points lie beyond `yr`.
fn beyond_range(env: &Envelope, yr: (f64, f64)) -> usize {
    env.path()
        .iter()
        .filter(|&&(_, v)| v > yr.1 || v < yr.0)
        .count()
}

/// Grey edge markers for envelope points beyond `yr` that are not near a
/// flagged outlier (those are marked in vermillion).
fn unflagged_beyond(env: &Envelope, yr: (f64, f64), flagged: &[(f64, f64)]) -> Option<Series> {
    let path = env.path();
    let span = match (path.first(), path.last()) {
        (Some(a), Some(b)) => b.0 - a.0,
        _ => 0.0,
    };
    // the envelope's bucket width, about
    let tol = 1.5 * span / (path.len().max(1) as f64 / 2.0).max(1.0);
    let points: Vec<(f64, f64)> = path
        .into_iter()
        .filter(|&(_, v)| v > yr.1 || v < yr.0)
        .filter(|&(x, _)| {
            let k = flagged.partition_point(|&(fx, _)| fx < x - tol);
            !flagged.get(k).is_some_and(|&(fx, _)| fx <= x + tol)
        })
        .collect();
    (!points.is_empty()).then(|| Series::Markers {
        label: "beyond the axis, not flagged".into(),
        color: GREY,
        size: 3,
        points,
    })
}

/// fig2: the fitted trend (per segment) over the despiked data's moving
/// means, the segment boundaries, each K labelled, and the true signal.
#[allow(clippy::too_many_arguments)]
fn trend_figure(
    p: &CompensatePlots,
    ctx: &CompensateContext<'_>,
    record: &str,
    x_label: &str,
    y_label: &str,
    secondary: Option<SecondaryAxis>,
    desp_means: &[(f64, f64)],
    truth_means: &[(f64, f64)],
    mean_label: &str,
) -> Figure {
    let unit = ctx.unit;
    let segs = ctx.segments;
    let lines: Vec<(f64, f64, f64, f64)> = segs
        .iter()
        .map(|s| {
            let a = s.start as f64;
            let b = (s.start + s.len).saturating_sub(1) as f64;
            let ya = s.mean + s.slope * (a - s.centre);
            let yb = s.mean + s.slope * (b - s.centre);
            (p.x_of(a), ya, p.x_of(b), yb)
        })
        .collect();
    let mut series = vec![Series::Line {
        label: format!("despiked, {mean_label}"),
        color: LIGHT_GREY,
        alpha: 1.0,
        width: 2,
        stroke: Stroke::Solid,
        points: desp_means.to_vec(),
    }];
    let many = segs.len() > MAX_BOUNDARIES;
    if segs.len() > 1 && !many {
        series.push(Series::VLines {
            label: "segment boundaries".into(),
            color: GREY,
            stroke: Stroke::Dotted,
            xs: segs
                .iter()
                .skip(1)
                .map(|s| p.x_of(s.start as f64))
                .collect(),
        });
    }
    for &(xa, ya, xb, yb) in &lines {
        series.push(Series::Line {
            label: "fitted trend, segment mean + K·(i − c)".into(),
            color: super::palette::VERMILLION,
            alpha: 1.0,
            width: if many { 1 } else { 3 },
            stroke: Stroke::Solid,
            points: vec![(xa, ya), (xb, yb)],
        });
    }
    if !truth_means.is_empty() {
        series.push(Series::Line {
            label: "true signal (truth: true_rate + bias + trend)".into(),
            color: BLACK,
            alpha: 1.0,
            width: 2,
            stroke: Stroke::Dashed,
            points: truth_means.to_vec(),
        });
    }
    // K per segment, when they fit
    let per_h = match (ctx.to_deg_h, ctx.sample_rate_hz) {
        (Some(k), Some(fs)) if k.is_finite() && fs.is_finite() => Some(k * fs * 3600.0),
        _ => None,
    };
    let mut note = String::new();
    if segs.len() <= MAX_K_LABELS {
        let items = segs
            .iter()
            .zip(&lines)
            .map(|(s, &(xa, _, xb, _))| {
                let mut t = format!("K = {}", fmt_sig(s.slope, 3));
                if let Some(f) = per_h {
                    t.push_str(&format!(
                        "
{} deg/h/h",
                        fmt_sig(s.slope * f, 3)
                    ));
                }
                (0.5 * (xa + xb), t)
            })
            .collect();
        series.push(Series::TopLabels {
            color: super::palette::VERMILLION,
            items,
        });
    } else {
        note = format!(
            "{} segments: K{} not labelled (see the report's segments)",
            segs.len(),
            if many { " and boundaries" } else { "" }
        );
    }
    // y: the means, the trend and the truth, with room for the K labels
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let ys = desp_means
        .iter()
        .map(|q| q.1)
        .chain(truth_means.iter().map(|q| q.1))
        .chain(lines.iter().flat_map(|l| [l.1, l.3]));
    for y in ys.filter(|y| y.is_finite()) {
        lo = lo.min(y);
        hi = hi.max(y);
    }
    let (lo, hi) = padded(lo, hi, 0.05);
    let room = if segs.len() <= MAX_K_LABELS {
        if per_h.is_some() {
            0.16
        } else {
            0.09
        }
    } else {
        0.0
    };
    let hi = hi + room * (hi - lo);
    let method = match ctx.detrend {
        Some(DetrendMethod::Classic) => "classic average-point trend (one line)".to_string(),
        Some(DetrendMethod::Segmented(n)) => {
            format!("segmented average-point trend, {n}-sample segments")
        }
        Some(DetrendMethod::LeastSquares(n)) => {
            format!("least-squares trend, {n}-sample segments")
        }
        None => "no detrending".to_string(),
    };
    let k_unit = match per_h {
        Some(_) => format!("K in {unit}/sample and deg/h per hour"),
        None => format!("K in {unit}/sample"),
    };
    Figure {
        title: format!("Fitted trend: {}", ctx.file),
        subtitle: format!("{record}; {method}; {k_unit}"),
        size: (1200, 650),
        panels: vec![Panel {
            y_range: Some((lo, hi)),
            secondary,
            series,
            note,
            ..Panel::new(x_label, y_label)
        }],
    }
}
