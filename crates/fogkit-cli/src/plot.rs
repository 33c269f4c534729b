//! Figures (PNG and SVG) with plotters and a bundled font (no system fonts).

use crate::error::{CliError, CliResult};
use crate::output::{Output, Pending};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::Once;

use fogkit::allan::curve::BoundedPoint;

pub mod compensate;
pub use compensate::{write_compensate_figures, CompensateContext, CompensatePlots};

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Register the bundled font as "sans-serif" (once).
pub fn init_font() {
    REGISTER.call_once(|| {
        // the bundled font is known to be valid
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A streaming min/max envelope of a long series: at most `2·cap` buckets,
/// the bucket size doubling as the series grows, so any length plots in
/// bounded memory and every extreme sample stays visible.
#[derive(Debug, Clone)]
pub struct Envelope {
    bucket: usize,
    cap: usize,
    mins: Vec<f64>,
    maxs: Vec<f64>,
    /// x of each bucket's first and last sample
    xs: Vec<(f64, f64)>,
    cur: Option<(f64, f64)>,
    cur_x: (f64, f64),
    cur_n: usize,
    count: usize,
}

impl Envelope {
    /// An envelope keeping about `cap` buckets.
    pub fn new(cap: usize) -> Self {
        Envelope {
            bucket: 1,
            cap: cap.max(16),
            mins: Vec::new(),
            maxs: Vec::new(),
            xs: Vec::new(),
            cur: None,
            cur_x: (0.0, 0.0),
            cur_n: 0,
            count: 0,
        }
    }

    /// Add the next sample, at abscissa `x` (non-decreasing).
    #[inline]
    pub fn push(&mut self, x: f64, v: f64) {
        self.count += 1;
        self.cur = Some(match self.cur {
            None => {
                self.cur_x = (x, x);
                (v, v)
            }
            Some((lo, hi)) => {
                self.cur_x.1 = x;
                (lo.min(v), hi.max(v))
            }
        });
        self.cur_n += 1;
        if self.cur_n == self.bucket {
            let (lo, hi) = self.cur.take().expect("bucket has a sample");
            self.mins.push(lo);
            self.maxs.push(hi);
            self.xs.push(self.cur_x);
            self.cur_n = 0;
            if self.mins.len() >= 2 * self.cap {
                self.mins = self
                    .mins
                    .chunks(2)
                    .map(|c| c.iter().copied().fold(f64::INFINITY, f64::min))
                    .collect();
                self.maxs = self
                    .maxs
                    .chunks(2)
                    .map(|c| c.iter().copied().fold(f64::NEG_INFINITY, f64::max))
                    .collect();
                self.xs = self
                    .xs
                    .chunks(2)
                    .map(|c| (c[0].0, c[c.len() - 1].1))
                    .collect();
                self.bucket *= 2;
            }
        }
    }

    /// The plotted path as (x, value): each bucket's minimum then maximum at
    /// the bucket's centre (the samples themselves at bucket size 1).
    pub fn path(&self) -> Vec<(f64, f64)> {
        let mut pts = Vec::with_capacity(2 * self.mins.len() + 2);
        let cur = self.cur.map(|c| (c, self.cur_x));
        let buckets = self
            .mins
            .iter()
            .zip(&self.maxs)
            .zip(&self.xs)
            .map(|((&lo, &hi), &x)| ((lo, hi), x));
        for ((lo, hi), (xa, xb)) in buckets.chain(cur) {
            let x = 0.5 * (xa + xb);
            pts.push((x, lo));
            if hi != lo {
                pts.push((x, hi));
            }
        }
        pts
    }
}

/// How one axis shows its data: the plotted coordinate is the data value
/// times `10^-exp` (times the caller's unit factor), over `lo..hi` in plotted
/// coordinates. Built from the data's extents so that nothing overflows:
/// `lo` and `hi` are finite, `lo < hi`, the width is at least 10⁻¹² of the
/// magnitude (plotters' tick search ends; it loops forever on an infinite,
/// NaN or too narrow range), and the magnitudes stay moderate (below 10¹⁵
/// on a linear axis, within 10^±100 on a log axis) by moving a power of ten
/// into `exp` — shown in the axis label (linear) or the tick labels (log).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisRange {
    /// Lower end, plotted coordinates.
    pub lo: f64,
    /// Upper end, plotted coordinates.
    pub hi: f64,
    /// The power of ten taken out of the data (0 for ordinary magnitudes).
    pub exp: i32,
    /// data × m.0 × m.1 = plotted (two factors, each finite, so that a
    /// subnormal or huge value maps without overflow).
    m: (f64, f64),
}

/// Magnitudes a linear axis shows as they are: 10^±15.
const LINEAR_PLAIN_DECADES: f64 = 15.0;
/// Log axes: data within 10^±100 are shown as they are.
const LOG_PLAIN_DECADES: f64 = 100.0;
/// Log axes show at most this many decades (the bottom is cut).
const LOG_MAX_DECADES: f64 = 200.0;
/// A linear range narrower than this fraction of its magnitude is treated
/// as a single value.
const MIN_REL_WIDTH: f64 = 1e-12;

/// `10^a` as two finite factors (a in about ±640).
fn split_pow10(a: f64) -> (f64, f64) {
    let h = (a / 2.0).trunc();
    (10f64.powf(h), 10f64.powf(a - h))
}

impl AxisRange {
    /// A linear axis over data extents `lo ..= hi` (the finite data's
    /// minimum and maximum; `lo > hi` or non-finite: no data), widened by
    /// `pad` of the width on each side. A single value `c` (or a range too
    /// narrow to tick) gets `c ± max(1, 5 % of |c|)` with `pad > 0`, and
    /// `lo .. lo + max(1, 10⁻⁶·|lo|)` with `pad == 0` (a time axis).
    pub fn linear(lo: f64, hi: f64, pad: f64) -> AxisRange {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return AxisRange {
                lo: 0.0,
                hi: 1.0,
                exp: 0,
                m: (1.0, 1.0),
            };
        }
        let mag = lo.abs().max(hi.abs());
        let e = if mag > 0.0 { mag.log10() } else { 0.0 };
        let exp = if e.abs() < LINEAR_PLAIN_DECADES {
            0
        } else {
            e.floor() as i32
        };
        let m = split_pow10(-f64::from(exp));
        let (a, b) = (lo * m.0 * m.1, hi * m.0 * m.1);
        let mag = a.abs().max(b.abs());
        // halve before subtracting: the width itself cannot overflow
        let half = 0.5 * b - 0.5 * a;
        let (lo, hi) = if half <= 0.5 * MIN_REL_WIDTH * mag || half == 0.0 {
            let c = 0.5 * a + 0.5 * b;
            if pad > 0.0 {
                let h = 1f64.max(0.05 * c.abs());
                (c - h, c + h)
            } else {
                (a, a + 1f64.max(1e-6 * a.abs()))
            }
        } else {
            (a - 2.0 * pad * half, b + 2.0 * pad * half)
        };
        AxisRange { lo, hi, exp, m }
    }

    /// A log axis over positive data extents `lo ..= hi` shown times `k`
    /// (a unit factor, positive and finite), widened by the factor `pad`
    /// (at least 1.5) at each end. At most 200 decades are shown (the
    /// bottom is cut); no positive data: 0.1 to 10.
    pub fn log(lo: f64, hi: f64, k: f64, pad: f64) -> AxisRange {
        let pad = if pad.is_finite() { pad.max(1.5) } else { 1.5 };
        let k = if k.is_finite() && k > 0.0 { k } else { 1.0 };
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
            return AxisRange {
                lo: 0.1,
                hi: 10.0,
                exp: 0,
                m: (k, 1.0),
            };
        }
        let lk = k.log10();
        let l1 = hi.log10() + lk;
        let l0 = (lo.log10() + lk).max(l1 - LOG_MAX_DECADES);
        let exp = if l0 > -LOG_PLAIN_DECADES && l1 < LOG_PLAIN_DECADES {
            0
        } else {
            (0.5 * (l0 + l1)).round() as i32
        };
        let m = if exp == 0 {
            (k, 1.0)
        } else {
            split_pow10(lk - f64::from(exp))
        };
        let e = f64::from(exp);
        let lp = pad.log10();
        AxisRange {
            lo: 10f64.powf(l0 - e - lp),
            hi: 10f64.powf(l1 - e + lp),
            exp,
            m,
        }
    }

    /// The plotted coordinate of data value `v` (non-finite when `v` is far
    /// outside the range).
    pub fn to_plot(self, v: f64) -> f64 {
        v * self.m.0 * self.m.1
    }

    /// The data value at plotted coordinate `p`.
    pub fn to_data(self, p: f64) -> f64 {
        p / self.m.1 / self.m.0
    }

    /// Whether plotted coordinate `p` is strictly inside the range.
    pub fn contains(&self, p: f64) -> bool {
        p > self.lo && p < self.hi
    }

    /// `" × 10ⁿ"` for a linear axis that took a power of ten out, else "".
    pub fn label_suffix(&self) -> String {
        if self.exp == 0 {
            String::new()
        } else {
            format!(" × {}", pow10_text(i64::from(self.exp)))
        }
    }
}

// ------------------------------------------------------------ tick labels

/// `n` in superscript digits, e.g. `-3` → `⁻³`.
pub fn superscript(n: i64) -> String {
    let digits = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        s.push(digits[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// `10ⁿ`.
pub fn pow10_text(n: i64) -> String {
    format!("10{}", superscript(n))
}

/// A number for a figure's text to `digits` significant digits: plain
/// between 10⁻³ and 10⁵ (`0.00213`, `2130`), else `2.13×10⁻⁴`; never
/// `1.0e-1` nor `inf` (`∞`).
pub fn fmt_sig(v: f64, digits: usize) -> String {
    if v.is_nan() {
        return "—".into();
    }
    if !v.is_finite() {
        return if v > 0.0 { "∞".into() } else { "-∞".into() };
    }
    if v == 0.0 {
        return "0".into();
    }
    let digits = digits.max(1);
    // trailing zeros dropped, as %g does: 90, not 90.0
    let trim = |s: String| {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    let e = v.abs().log10().floor() as i32;
    if (-3..5).contains(&e) {
        let d = (digits as i32 - 1 - e).max(0) as usize;
        // 9.996 to 3 digits is 10.00: one digit too many, harmless
        return trim(format!("{v:.d$}"));
    }
    let s = format!("{:.*e}", digits - 1, v);
    match s.split_once('e') {
        Some((m, ex)) => format!(
            "{}×{}",
            trim(m.to_string()),
            pow10_text(ex.parse().unwrap_or(0))
        ),
        None => s,
    }
}

/// How a linear axis writes its ticks: every label with the same number
/// of decimals (those the tick step needs: `0`, `500`, `1000`; `0.5`,
/// `1.0`), and, when the ticks are large (≥ 10⁵) or small (< 10⁻³), a
/// power of ten taken out into the axis label (`× 10⁻⁶`), on top of any
/// the [`AxisRange`] took out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearTicks {
    /// Decimals of every label.
    pub decimals: usize,
    /// Power of ten divided out of the plotted coordinates.
    pub exp: i32,
    /// The axis range's own power of ten (shown with `exp` in the label).
    range_exp: i32,
}

/// Labels on a linear axis (about; plotters picks a 1-2-5 step).
const LINEAR_TICKS: usize = 8;

impl LinearTicks {
    /// The ticks plotters draws on `r` with at most `n` labels.
    pub fn of(r: &AxisRange, n: usize) -> LinearTicks {
        use plotters::coord::ranged1d::Ranged;
        use plotters::coord::types::RangedCoordf64;
        let c: RangedCoordf64 = (r.lo..r.hi).into();
        let kp = c.key_points(n);
        let step = kp
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let mag = kp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let exp = if mag.is_finite() && mag > 0.0 && !(1e-3..1e5).contains(&mag) {
            mag.log10().floor() as i32
        } else {
            0
        };
        let step = if step.is_finite() && step > 0.0 {
            step / 10f64.powi(exp)
        } else {
            1.0
        };
        let decimals = if step >= 1.0 {
            0
        } else {
            ((-step.log10()) - 1e-9).ceil().clamp(0.0, 12.0) as usize
        };
        LinearTicks {
            decimals,
            exp,
            range_exp: r.exp,
        }
    }

    /// The label of plotted coordinate `p`.
    pub fn label(&self, p: f64) -> String {
        let v = p / 10f64.powi(self.exp);
        let s = format!("{v:.*}", self.decimals);
        // no "-0" or "-0.0"
        if s.trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            s.trim_start_matches('-').to_string()
        } else {
            s
        }
    }

    /// `" × 10ⁿ"` when a power of ten is out of the labels, else "".
    pub fn suffix(&self) -> String {
        let e = i64::from(self.exp) + i64::from(self.range_exp);
        if e == 0 {
            String::new()
        } else {
            format!(" × {}", pow10_text(e))
        }
    }
}

/// The label of a log axis' tick at plotted coordinate `p` (`exp`: the
/// axis range's power of ten): `10ⁿ` at a decade, `2×10ⁿ` between.
pub fn log_tick_label(p: f64, exp: i32) -> String {
    if !(p.is_finite() && p > 0.0) {
        return String::new();
    }
    let l = p.log10();
    let e = l.floor();
    let m = 10f64.powf(l - e);
    let (m, e) = if (m - 10.0).abs() < 1e-6 {
        (1.0, e + 1.0)
    } else {
        (m, e)
    };
    let n = e as i64 + i64::from(exp);
    if (m - 1.0).abs() < 1e-6 {
        pow10_text(n)
    } else {
        format!("{}×{}", fmt_sig(m, 1), pow10_text(n))
    }
}

// ------------------------------------------------------------ palette

/// The Okabe–Ito palette (Okabe & Ito 2008; safe for the common
/// colour-vision deficiencies), used by every figure.
pub mod palette {
    use plotters::style::RGBColor;
    /// Black.
    pub const BLACK: RGBColor = RGBColor(0, 0, 0);
    /// Orange.
    pub const ORANGE: RGBColor = RGBColor(230, 159, 0);
    /// Sky blue.
    pub const SKY_BLUE: RGBColor = RGBColor(86, 180, 233);
    /// Bluish green.
    pub const GREEN: RGBColor = RGBColor(0, 158, 115);
    /// Blue.
    pub const BLUE: RGBColor = RGBColor(0, 114, 178);
    /// Vermillion.
    pub const VERMILLION: RGBColor = RGBColor(213, 94, 0);
    /// Reddish purple.
    pub const PURPLE: RGBColor = RGBColor(204, 121, 167);
    /// Neutral grey for raw data behind a result.
    pub const GREY: RGBColor = RGBColor(120, 120, 120);
    /// Light grey for data behind a fit.
    pub const LIGHT_GREY: RGBColor = RGBColor(175, 175, 175);
}

// ------------------------------------------------------------ figures

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    /// Solid.
    Solid,
    /// Dashed (8 px dash, 5 px gap).
    Dashed,
    /// Dotted (2 px dot, 4 px gap).
    Dotted,
}

impl Stroke {
    fn dash(self) -> Option<(u32, u32)> {
        match self {
            Stroke::Solid => None,
            Stroke::Dashed => Some((8, 5)),
            Stroke::Dotted => Some((2, 4)),
        }
    }
}

/// One thing drawn on a panel.
#[derive(Debug, Clone)]
pub enum Series {
    /// A polyline through `points` (data units; non-finite points cut it).
    /// On a panel with a fixed y range, points beyond it are drawn at its
    /// edge (so a clipped spike reaches the edge).
    Line {
        /// Legend label (empty: no entry; repeated: one entry).
        label: String,
        /// Colour.
        color: RGBColor,
        /// Opacity, 0 to 1.
        alpha: f64,
        /// Width, pixels.
        width: u32,
        /// Solid, dashed or dotted.
        stroke: Stroke,
        /// Points (x, y) in data units.
        points: Vec<(f64, f64)>,
    },
    /// Filled circles at `points`; points beyond the y range are drawn as
    /// triangles at its edge (▲ above, ▼ below).
    Markers {
        /// Legend label.
        label: String,
        /// Colour.
        color: RGBColor,
        /// Radius, pixels.
        size: u32,
        /// Points (x, y) in data units.
        points: Vec<(f64, f64)>,
    },
    /// Vertical lines across the panel at `xs`.
    VLines {
        /// Legend label.
        label: String,
        /// Colour.
        color: RGBColor,
        /// Solid, dashed or dotted.
        stroke: Stroke,
        /// Abscissas, data units.
        xs: Vec<f64>,
    },
    /// Texts centred at x, just below the top of the plot area (one line
    /// per `\n`).
    TopLabels {
        /// Colour.
        color: RGBColor,
        /// (x in data units, text).
        items: Vec<(f64, String)>,
    },
}

impl Series {
    fn label(&self) -> &str {
        match self {
            Series::Line { label, .. }
            | Series::Markers { label, .. }
            | Series::VLines { label, .. } => label,
            Series::TopLabels { .. } => "",
        }
    }
}

/// A second y axis on the right, the left one's values times `factor`
/// (e.g. LSB to deg/h).
#[derive(Debug, Clone, PartialEq)]
pub struct SecondaryAxis {
    /// Right value = left value × factor.
    pub factor: f64,
    /// The right axis' label, with unit.
    pub label: String,
}

/// One plot of a figure: axes, series and a legend above it.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Relative height among the figure's panels.
    pub weight: u32,
    /// X-axis label, with unit.
    pub x_label: String,
    /// Y-axis label, with unit.
    pub y_label: String,
    /// Fixed x range (data units); `None`: the series' extents.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (data units); `None`: the series' extents padded 5 %.
    pub y_range: Option<(f64, f64)>,
    /// A right axis in another unit.
    pub secondary: Option<SecondaryAxis>,
    /// What is drawn, in order (later on top).
    pub series: Vec<Series>,
    /// A note at the right of the legend strip (e.g. what is clipped).
    pub note: String,
}

impl Panel {
    /// An empty panel with axis labels.
    pub fn new(x_label: impl Into<String>, y_label: impl Into<String>) -> Panel {
        Panel {
            weight: 1,
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_range: None,
            y_range: None,
            secondary: None,
            series: Vec::new(),
            note: String::new(),
        }
    }

    /// The axes: fixed ranges as given, else the finite points' extents
    /// (y padded by 5 %).
    fn ranges(&self) -> (AxisRange, AxisRange) {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        let mut add = |x: f64, y: Option<f64>| {
            if x.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
            }
            if let Some(y) = y.filter(|y| y.is_finite()) {
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        };
        for s in &self.series {
            match s {
                Series::Line { points, .. } | Series::Markers { points, .. } => {
                    for &(x, y) in points {
                        if x.is_finite() && y.is_finite() {
                            add(x, Some(y));
                        }
                    }
                }
                Series::VLines { xs, .. } => xs.iter().for_each(|&x| add(x, None)),
                Series::TopLabels { .. } => {}
            }
        }
        let xr = match self.x_range {
            Some((a, b)) => AxisRange::linear(a, b, 0.0),
            None => AxisRange::linear(x0, x1, 0.0),
        };
        let yr = match self.y_range {
            Some((a, b)) => AxisRange::linear(a, b, 0.0),
            None => AxisRange::linear(y0, y1, 0.05),
        };
        (xr, yr)
    }
}

/// A figure: a title naming what and which file, a subtitle saying how,
/// and one or more panels stacked vertically.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title.
    pub title: String,
    /// One-line subtitle under it (may be empty).
    pub subtitle: String,
    /// Size in pixels.
    pub size: (u32, u32),
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// Pixels of the title area.
const HEAD_PX: u32 = 64;
/// Pixels of a panel's legend strip (one row).
const LEGEND_PX: u32 = 28;
/// Pixels of the Allan figure's legend strip (two rows).
const ALLAN_LEGEND_PX: u32 = 50;
/// Pixels of a legend row.
const LEGEND_ROW_PX: i32 = 22;

impl Figure {
    /// The figure as an SVG document (text as `<text>`, no external
    /// references), e.g. to inline in an HTML page.
    pub fn svg_string(&self) -> CliResult<String> {
        init_font();
        let bytes = svg_bytes(self.size, |root| self.draw(root, true))
            .map_err(|e| CliError::input(format!("cannot draw figure '{}': {e}", self.title)))?;
        Ok(String::from_utf8(bytes).expect("plotters writes UTF-8"))
    }

    /// The figure as PNG bytes.
    pub fn png_bytes(&self) -> CliResult<Vec<u8>> {
        init_font();
        png_bytes(self.size, |root| self.draw(root, false))
            .map_err(|e| CliError::input(format!("cannot draw figure '{}': {e}", self.title)))
    }

    /// Draw `<base>.png` and `<base>.svg` into temporary files, to be
    /// renamed into place with the run's other outputs.
    pub fn write(&self, base: &Path) -> CliResult<Pending> {
        let png = base.with_extension("png");
        let svg = base.with_extension("svg");
        let mut pending = Pending::default();
        pending.add(write_figure(&png, &self.png_bytes()?)?);
        pending.add(write_figure(&svg, self.svg_string()?.as_bytes())?);
        Ok(pending)
    }

    /// Draw on `root`; `svg`: the backend joins thick lines itself (the
    /// bitmap backend's miter joins spike at sharp turns, so there thick
    /// lines are drawn segment by segment).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        svg: bool,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (w, h) = root.dim_in_pixel();
        let (head, mut rest) = root.split_vertically(HEAD_PX);
        draw_title(&head, w, &self.title, &self.subtitle)?;
        let total: u32 = self.panels.iter().map(|p| p.weight.max(1)).sum();
        let mut left = h.saturating_sub(HEAD_PX);
        let all = left;
        for (i, p) in self.panels.iter().enumerate() {
            let ph = if i + 1 == self.panels.len() {
                left
            } else {
                all * p.weight.max(1) / total.max(1)
            };
            let (area, below) = rest.split_vertically(ph);
            draw_panel(&area, p, svg)?;
            rest = below;
            left = left.saturating_sub(ph);
        }
        Ok(())
    }
}

/// A legend entry: what its swatch looks like.
#[derive(Debug, Clone, Copy)]
enum Swatch {
    Line(RGBColor, f64, u32, Stroke),
    /// A line with a marker on it (a curve through its points).
    LineMarker(RGBColor),
    Marker(RGBColor),
    Band(RGBColor),
}

/// Draw a horizontal legend (swatch, label, …) into `area`, from the
/// left at `x0`, and `note` right-aligned; returns nothing drawn beyond it.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x0: i32,
    entries: &[(Swatch, String)],
    note: &str,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let font = ("sans-serif", 15).into_font();
    let (w, h) = area.dim_in_pixel();
    let width = |t: &str| {
        area.estimate_text_size(t, &TextStyle::from(font.clone()))
            .map(|s| s.0 as i32)
            .unwrap_or(8 * t.len() as i32)
    };
    // one row when all fit, else wrapped rows from the top
    let total: i32 = entries.iter().map(|(_, t)| 58 + width(t)).sum();
    let right = w as i32 - 15 - if note.is_empty() { 0 } else { width(note) + 20 };
    let mut y = if x0 + total <= right {
        h as i32 / 2
    } else {
        LEGEND_ROW_PX / 2 + 2
    };
    let mut x = x0;
    for (sw, text) in entries {
        let tw = width(text);
        if x > x0 && x + 36 + tw > right {
            x = x0;
            y += LEGEND_ROW_PX;
        }
        match *sw {
            Swatch::Line(c, alpha, width, stroke) => {
                let style = c.mix(alpha.max(0.5)).stroke_width(width.max(2));
                match stroke.dash() {
                    None => area
                        .draw(&PathElement::new(vec![(x, y), (x + 30, y)], style))
                        .map_err(err)?,
                    Some((on, off)) => {
                        let mut a = x;
                        while a < x + 30 {
                            let b = (a + on as i32).min(x + 30);
                            area.draw(&PathElement::new(vec![(a, y), (b, y)], style))
                                .map_err(err)?;
                            a = b + off as i32;
                        }
                    }
                }
            }
            Swatch::Marker(c) => {
                area.draw(&Circle::new((x + 15, y), 4, c.filled()))
                    .map_err(err)?;
            }
            Swatch::LineMarker(c) => {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + 30, y)],
                    c.stroke_width(2),
                ))
                .map_err(err)?;
                area.draw(&Circle::new((x + 15, y), 3, c.filled()))
                    .map_err(err)?;
            }
            Swatch::Band(c) => {
                area.draw(&Rectangle::new(
                    [(x, y - 6), (x + 30, y + 6)],
                    c.mix(0.25).filled(),
                ))
                .map_err(err)?;
            }
        }
        area.draw(&Text::new(
            text.clone(),
            (x + 36, y),
            font.clone()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(err)?;
        x += 36 + tw + 22;
    }
    if !note.is_empty() {
        area.draw(&Text::new(
            note.to_string(),
            (w as i32 - 20, h as i32 / 2),
            font.color(&RGBColor(60, 60, 60))
                .pos(Pos::new(HPos::Right, VPos::Center)),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// Points in plotted coordinates, y clamped into the range when `clamp`,
/// cut into pieces at points that are not finite.
fn clamped_pieces(
    points: &[(f64, f64)],
    xr: &AxisRange,
    yr: &AxisRange,
    clamp: bool,
) -> Vec<Vec<(f64, f64)>> {
    let mut pieces = vec![Vec::new()];
    for &(x, y) in points {
        let mut p = (xr.to_plot(x), yr.to_plot(y));
        if clamp && !p.1.is_nan() {
            p.1 = p.1.clamp(yr.lo, yr.hi);
        }
        if p.0.is_finite() && p.1.is_finite() {
            pieces.last_mut().expect("a piece").push(p);
        } else if !pieces.last().expect("a piece").is_empty() {
            pieces.push(Vec::new());
        }
    }
    pieces.retain(|p| !p.is_empty());
    pieces
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    svg: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (strip, plot) = area.split_vertically(LEGEND_PX);
    let (xr, yr) = p.ranges();
    let clamp = p.y_range.is_some();
    let xt = LinearTicks::of(&xr, 10);
    let yt = LinearTicks::of(&yr, LINEAR_TICKS);
    // the right axis: the left one's data range times the factor
    let secondary = p.secondary.as_ref().and_then(|s| {
        let (a, b) = (yr.to_data(yr.lo) * s.factor, yr.to_data(yr.hi) * s.factor);
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        let ok = a.is_finite() && b.is_finite() && s.factor.is_finite() && s.factor > 0.0;
        ok.then(|| {
            let r = AxisRange::linear(a, b, 0.0);
            (s, r, LinearTicks::of(&r, LINEAR_TICKS))
        })
    });
    let mut chart = ChartBuilder::on(&plot)
        .margin_left(10)
        .margin_right(if secondary.is_some() { 10 } else { 25 })
        .margin_bottom(6)
        .x_label_area_size(48)
        .y_label_area_size(88)
        .right_y_label_area_size(if secondary.is_some() { 88 } else { 0 })
        .build_cartesian_2d(xr.lo..xr.hi, yr.lo..yr.hi)
        .map_err(err)?
        .set_secondary_coord(
            xr.lo..xr.hi,
            secondary.map_or(0.0..1.0, |(_, r, _)| r.lo..r.hi),
        );
    chart
        .configure_mesh()
        .x_desc(format!("{}{}", p.x_label, xt.suffix()))
        .y_desc(format!("{}{}", p.y_label, yt.suffix()))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .x_labels(10)
        .y_labels(LINEAR_TICKS)
        .x_label_formatter(&|v| xt.label(*v))
        .y_label_formatter(&|v| yt.label(*v))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(err)?;
    if let Some((s, _, st)) = secondary {
        chart
            .configure_secondary_axes()
            .y_desc(format!("{}{}", s.label, st.suffix()))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .y_labels(LINEAR_TICKS)
            .y_label_formatter(&|v| st.label(*v))
            .draw()
            .map_err(err)?;
    }
    let mut entries: Vec<(Swatch, String)> = Vec::new();
    let mut entry = |label: &str, sw: Swatch| {
        if !label.is_empty() && !entries.iter().any(|(_, l)| l == label) {
            entries.push((sw, label.to_string()));
        }
    };
    for s in &p.series {
        match s {
            Series::Line {
                color,
                alpha,
                width,
                stroke,
                points,
                ..
            } => {
                let style = color.mix(*alpha).stroke_width(*width);
                let pieces = clamped_pieces(points, &xr, &yr, clamp);
                if pieces.is_empty() {
                    continue;
                }
                let pieces = if *width >= 2 && !svg && *stroke == Stroke::Solid {
                    pieces
                        .iter()
                        .flat_map(|q| q.windows(2).map(<[(f64, f64)]>::to_vec))
                        .collect()
                } else {
                    pieces
                };
                for piece in pieces {
                    match stroke.dash() {
                        None => chart
                            .draw_series(LineSeries::new(piece, style))
                            .map(|_| ())
                            .map_err(err)?,
                        Some((on, off)) => chart
                            .draw_series(DashedLineSeries::new(piece, on, off, style))
                            .map(|_| ())
                            .map_err(err)?,
                    }
                }
                entry(s.label(), Swatch::Line(*color, *alpha, *width, *stroke));
            }
            Series::Markers {
                color,
                size,
                points,
                ..
            } => {
                let (c, r) = (*color, *size as i32);
                let mut any = false;
                for &(x, y) in points {
                    let (px, py) = (xr.to_plot(x), yr.to_plot(y));
                    if py.is_nan() || !(xr.lo..=xr.hi).contains(&px) {
                        continue;
                    }
                    any = true;
                    if py > yr.hi || py < yr.lo {
                        // a triangle at the edge, pointing the way out
                        // (pixel y grows downwards: the base is inside the plot)
                        let (edge, base) = if py > yr.hi {
                            (yr.hi, 2 * r + 2)
                        } else {
                            (yr.lo, -2 * r - 2)
                        };
                        let tri = EmptyElement::at((px, edge))
                            + Polygon::new(vec![(0, 0), (-r - 1, base), (r + 1, base)], c.filled());
                        chart.plotting_area().draw(&tri).map_err(err)?;
                    } else {
                        chart
                            .plotting_area()
                            .draw(&Circle::new((px, py), r, c.filled()))
                            .map_err(err)?;
                    }
                }
                if any {
                    entry(s.label(), Swatch::Marker(c));
                }
            }
            Series::VLines {
                color, stroke, xs, ..
            } => {
                let style = color.stroke_width(1);
                let mut any = false;
                for &x in xs {
                    let px = xr.to_plot(x);
                    if !xr.contains(px) {
                        continue;
                    }
                    any = true;
                    let line = vec![(px, yr.lo), (px, yr.hi)];
                    match stroke.dash() {
                        None => chart.draw_series(LineSeries::new(line, style)).map(|_| ()),
                        Some((on, off)) => chart
                            .draw_series(DashedLineSeries::new(line, on, off, style))
                            .map(|_| ()),
                    }
                    .map_err(err)?;
                }
                if any {
                    entry(s.label(), Swatch::Line(*color, 1.0, 1, *stroke));
                }
            }
            Series::TopLabels { color, items } => {
                let font = ("sans-serif", 14).into_font();
                for (x, text) in items {
                    let px = xr.to_plot(*x);
                    if !xr.contains(px) {
                        continue;
                    }
                    for (k, line) in text.lines().enumerate() {
                        let t = EmptyElement::at((px, yr.hi))
                            + Text::new(
                                line.to_string(),
                                (0, 6 + 17 * k as i32),
                                font.clone()
                                    .color(color)
                                    .pos(Pos::new(HPos::Center, VPos::Top)),
                            );
                        chart.plotting_area().draw(&t).map_err(err)?;
                    }
                }
            }
        }
    }
    draw_legend(&strip, 98, &entries, &p.note)
}

/// Write a figure's bytes to a temporary file beside `path`.
fn write_figure(path: &Path, bytes: &[u8]) -> CliResult<Pending> {
    let mut out = Output::create_as(path, "figure")?;
    out.write_all(bytes)?;
    out.finish()
}

/// Draw into an RGB buffer of `size` with `draw` and encode it as PNG.
fn png_bytes(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<Vec<u8>, String> {
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, size.0, size.1);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(&rgb).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Draw an SVG of `size` with `draw` and return its text.
fn svg_bytes(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<Vec<u8>, String> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(text.into_bytes())
}

/// A figure file written atomically: drawn in memory, written to a
/// temporary file beside the target, renamed with the run's other outputs.
pub struct PlotTarget {
    path: std::path::PathBuf,
    out: Option<Output>,
    svg: bool,
}

impl PlotTarget {
    /// A target at `path`, which must end in `.png` or `.svg`.
    pub fn new(path: &Path) -> CliResult<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let svg = match ext.as_deref() {
            Some("png") => false,
            Some("svg") => true,
            _ => {
                return Err(CliError::input(format!(
                    "{}: --plot: expected a file name ending in .png or .svg",
                    path.display()
                )))
            }
        };
        Ok(PlotTarget {
            path: path.to_path_buf(),
            out: Some(Output::create_as(path, "figure")?),
            svg,
        })
    }

    /// See [`Output::keep_going_if_closed`].
    pub fn keep_going_if_closed(&mut self) {
        if let Some(o) = self.out.as_mut() {
            o.keep_going_if_closed();
        }
    }

    /// The drawn figure, ready to be renamed into place.
    pub fn finish(self) -> CliResult<Pending> {
        match self.out {
            Some(o) => o.finish(),
            None => Ok(Pending::default()),
        }
    }
}

/// The Allan figure of `fogkit allan --plot`: what is drawn and what the
/// title says about the record. Render it with [`allan_svg`] (inline SVG),
/// [`AllanFigure::png_bytes`], or into a file with [`allan_plot`].
#[derive(Clone, Copy)]
pub struct AllanFigure<'a> {
    /// Which deviation the curve is.
    pub kind: fogkit::allan::DevKind,
    /// The curve with its bounds.
    pub rows: &'a [BoundedPoint],
    /// The noise-term fit (values box and term lines), when made.
    pub fit: Option<&'a crate::cmd::fit::FitOut>,
    /// The deviation's unit (the input's rate unit, for angle data too).
    pub unit: &'a str,
    /// The unit's factor to deg/h, when known (the right axis and the
    /// values box in gyro units).
    pub to_deg_h: Option<f64>,
    /// Confidence level of the bounds.
    pub level: f64,
    /// The input's name, for the title.
    pub file: &'a str,
    /// Samples in the record.
    pub samples: usize,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
}

impl AllanFigure<'_> {
    fn values(&self) -> Values {
        term_values(
            self.fit,
            self.unit,
            self.to_deg_h,
            terms_drawn_on(self.kind),
        )
    }

    /// The figure's size: the values box sits below the chart, so it never
    /// covers the curve.
    fn size(&self) -> (u32, u32) {
        (1000, 780 + values_box_height(&self.values()))
    }

    /// The figure as PNG bytes.
    pub fn png_bytes(&self) -> CliResult<Vec<u8>> {
        self.render(false).map_err(|e| self.draw_err(e))
    }

    /// PNG or SVG bytes.
    fn render(&self, svg: bool) -> Result<Vec<u8>, String> {
        init_font();
        let values = self.values();
        if svg {
            svg_bytes(self.size(), |root| draw_allan(root, self, &values))
        } else {
            png_bytes(self.size(), |root| draw_allan(root, self, &values))
        }
    }

    fn draw_err(&self, e: String) -> CliError {
        CliError::input(format!("{}: cannot draw the Allan figure: {e}", self.file))
    }
}

/// The Allan figure as an SVG document (text as `<text>`, no external
/// references), e.g. to inline in an HTML page. An error when no point of
/// the curve can be drawn on log axes ([`plottable`]).
pub fn allan_svg(fig: &AllanFigure<'_>) -> CliResult<String> {
    let bytes = fig.render(true).map_err(|e| fig.draw_err(e))?;
    Ok(String::from_utf8(bytes).expect("plotters writes UTF-8"))
}

/// The Allan curve into `target` (PNG or SVG by its extension): log-log
/// deviation with its confidence band, the fitted IEEE-952 noise-term
/// lines where they apply, a right axis in deg/h when the unit is known,
/// and a box of the fitted values below the plot.
pub fn allan_plot(target: &mut PlotTarget, fig: &AllanFigure<'_>) -> CliResult {
    let bytes = if target.svg {
        allan_svg(fig)?.into_bytes()
    } else {
        fig.png_bytes()?
    };
    match target.out.as_mut() {
        Some(o) => o.write_all(&bytes),
        None => Ok(()),
    }
}

/// Whether the IEEE-952 terms, fitted to the overlapping Allan variance
/// σ² = 3Q²/τ² + N²/τ + (2 ln2/π)B² + K²τ/3 + R²τ²/2, are drawn on `kind`'s
/// axes: on adev and oadev (the same expectation, the same formulas); not on
/// the others, whose formulas per noise type differ (the modified, time,
/// Hadamard and total deviations).
fn terms_drawn_on(kind: fogkit::allan::DevKind) -> bool {
    use fogkit::allan::DevKind;
    matches!(kind, DevKind::Adev | DevKind::Oadev)
}

/// Okabe–Ito colours (safe for the common colour-vision deficiencies).
const CURVE_COLOR: RGBColor = palette::BLUE;
const MODEL_COLOR: RGBColor = palette::BLACK;

/// The colour of a term's line, marker and value row.
fn term_color(kind: fogkit::allan::fit::TermKind) -> RGBColor {
    use fogkit::allan::fit::TermKind;
    match kind {
        TermKind::Quantization => palette::PURPLE,
        TermKind::Arw => palette::VERMILLION,
        TermKind::BiasInstability => palette::GREEN,
        TermKind::Rrw => palette::ORANGE,
        TermKind::RateRamp => palette::SKY_BLUE,
    }
}

/// `v` to three significant digits (exponent form when very small or
/// large).
fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return "∞".to_string();
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let e = v.abs().log10().floor() as i32;
    if !(-3..5).contains(&e) {
        format!("{v:.2e}")
    } else {
        format!("{v:.*}", (2 - e).max(0) as usize)
    }
}

/// One row of the values box.
struct ValueRow {
    kind: fogkit::allan::fit::TermKind,
    /// symbol and name, value with unit, bounds, where it is marked
    cols: [String; 4],
    /// Where the term is marked on the plot (τ in s, deviation in the
    /// curve's input units) and the marker's text, when supported.
    mark: Option<(f64, f64, &'static str)>,
    /// Whether the fit supports the term.
    supported: bool,
}

/// The values box: a heading and one row per term (N, B, K always;
/// Q and R when supported).
struct Values {
    heading: String,
    rows: Vec<ValueRow>,
    /// Lines under the rows: how well the model fits, then the warnings
    /// (shortened; FIT.json and standard error have them whole).
    notes: Vec<String>,
}

fn values_box_height(v: &Values) -> u32 {
    36 + 22 * (v.rows.len() + v.notes.len()) as u32
}

/// A warning cut to its first clause (before the first ':' or ';'), at
/// most `max` characters, for the plot.
fn short_warning(w: &str, max: usize) -> String {
    let cut = w.find([':', ';']).unwrap_or(w.len());
    let mut s: String = w[..cut].trim_end().to_string();
    if s.chars().count() > max {
        s = s.chars().take(max - 1).collect::<String>();
        if let Some(sp) = s.rfind(' ') {
            s.truncate(sp);
        }
        s.push('…');
    }
    s
}

/// The fitted values, in gyro units when the unit is known (`to_deg_h`),
/// else in the input (rate) unit `unit`, each with its 95 % bounds; `drawn`:
/// whether the term lines are on the plot (else the line values are the
/// overlapping Allan deviation's, said so).
fn term_values(
    fit: Option<&crate::cmd::fit::FitOut>,
    unit: &str,
    to_deg_h: Option<f64>,
    drawn: bool,
) -> Values {
    use fogkit::allan::fit::{bias_instability_factor, Term, TermKind};
    let terms = fit.and_then(|f| f.terms.as_ref());
    let heading = match terms {
        Some(_) => "IEEE-952 noise terms fitted to the overlapping Allan deviation (95 % bounds):"
            .to_string(),
        None => "IEEE-952 noise terms: no fit could be made to the overlapping Allan deviation"
            .to_string(),
    };
    let yunit = if to_deg_h.is_some() { "deg/h" } else { unit };
    let k = to_deg_h.unwrap_or(1.0);
    let term_unit = |t: TermKind| match (to_deg_h, t) {
        (Some(_), TermKind::Quantization) => "deg".to_string(),
        (Some(_), TermKind::Arw) => "deg/√h".to_string(),
        (Some(_), TermKind::BiasInstability) => "deg/h".to_string(),
        (Some(_), TermKind::Rrw) => "deg/h/√h".to_string(),
        (Some(_), TermKind::RateRamp) => "deg/h²".to_string(),
        (None, TermKind::Quantization) => format!("{unit}·s"),
        (None, TermKind::Arw) => format!("{unit}·√s"),
        (None, TermKind::BiasInstability) => unit.to_string(),
        (None, TermKind::Rrw) => format!("{unit}/√s"),
        (None, TermKind::RateRamp) => format!("{unit}/s"),
    };
    let symbol = |t: TermKind| match t {
        TermKind::Quantization => "Q",
        TermKind::Arw => "N",
        TermKind::BiasInstability => "B",
        TermKind::Rrw => "K",
        TermKind::RateRamp => "R",
    };
    let on = if drawn { "" } else { "oadev " };
    let mut rows = Vec::new();
    for t in TermKind::ALL {
        let name = format!("{} ({})", symbol(t), t.name());
        let supported = terms.and_then(|ts| match ts.term(t) {
            Term::Supported { value, lo, hi, .. } => Some((*value, *lo, *hi)),
            _ => None,
        });
        let Some((value, lo, hi)) = supported else {
            if matches!(t, TermKind::Arw | TermKind::BiasInstability | TermKind::Rrw) {
                let cols = [name, "not supported".into(), String::new(), String::new()];
                rows.push(ValueRow {
                    kind: t,
                    cols,
                    mark: None,
                    supported: false,
                });
            }
            continue;
        };
        let f = to_deg_h.map_or(1.0, |d| t.to_gyro_units(d));
        let u = term_unit(t);
        // the term's line σ = √(c·f(τ)) at the reference tau: N at 1 s, K at 3 s
        // (both equal to the coefficient there), B's floor 0.664·B
        let (note, mark) = match t {
            TermKind::Arw => (
                format!("{on}ARW line at τ = 1 s: {} {yunit}", sig3(value * k)),
                Some((1.0, value, "N")),
            ),
            TermKind::BiasInstability => {
                let floor = bias_instability_factor() * value;
                (
                    format!("{on}floor 0.664·B = {} {yunit}", sig3(floor * k)),
                    None,
                )
            }
            TermKind::Rrw => (
                format!("{on}RRW line at τ = 3 s: {} {yunit}", sig3(value * k)),
                Some((3.0, value, "K")),
            ),
            _ => (String::new(), None),
        };
        let cols = [
            name,
            format!("= {} {u}", sig3(value * f)),
            format!("95 %: {} to {}", sig3(lo * f), sig3(hi * f)),
            note,
        ];
        rows.push(ValueRow {
            kind: t,
            cols,
            mark,
            supported: true,
        });
    }
    let mut notes = Vec::new();
    if let Some(g) = terms.and_then(|t| t.goodness.as_ref()) {
        notes.push(format!(
            "fit: tau {} to {} s ({} points, {} left out at the start), reduced chi² {}, worst model/curve {} at tau = {} s, {} missed",
            sig3(g.tau_min_s),
            sig3(g.tau_max_s),
            g.points,
            g.excluded_short,
            sig3(g.reduced_chi2),
            sig3(g.worst_ratio),
            sig3(g.worst_ratio_tau_s),
            g.missed
        ));
    }
    if let Some(f) = fit {
        notes.extend(
            f.warnings
                .iter()
                .map(|w| format!("warning: {}", short_warning(w, 110))),
        );
    }
    Values {
        heading,
        rows,
        notes,
    }
}

/// Whether a curve point can be drawn on log axes: a positive finite
/// deviation at a positive finite tau.
pub fn plottable(r: &BoundedPoint) -> bool {
    r.point.dev > 0.0 && r.point.dev.is_finite() && r.point.tau > 0.0 && r.point.tau.is_finite()
}

/// A figure's title and, under it, its one-line subtitle, centred in the
/// header area `head` of width `w`.
fn draw_title<DB: DrawingBackend>(
    head: &DrawingArea<DB, Shift>,
    w: u32,
    title: &str,
    subtitle: &str,
) -> Result<(), String> {
    let centre = Pos::new(HPos::Center, VPos::Top);
    head.draw(&Text::new(
        title,
        (w as i32 / 2, 12),
        ("sans-serif", 24).into_font().color(&BLACK).pos(centre),
    ))
    .map_err(|e| e.to_string())?;
    head.draw(&Text::new(
        subtitle,
        (w as i32 / 2, 42),
        ("sans-serif", 15)
            .into_font()
            .color(&RGBColor(60, 60, 60))
            .pos(centre),
    ))
    .map_err(|e| e.to_string())
}

fn draw_allan<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &AllanFigure<'_>,
    values: &Values,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use fogkit::allan::fit::TermKind;
    let AllanFigure {
        kind,
        rows,
        fit,
        unit,
        to_deg_h,
        level,
        ..
    } = *fig;
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let pts: Vec<&BoundedPoint> = rows.iter().filter(|r| plottable(r)).collect();
    if pts.is_empty() {
        return Err("no positive deviation to plot".into());
    }
    let drawn = terms_drawn_on(kind);
    // the left axis in the curve's (input) units, the right one in deg/h
    // when the unit is known (what datasheets use) and not deg/h already
    let k2 = to_deg_h.filter(|k| k.is_finite() && *k > 0.0 && *k != 1.0);
    let dev_label = |u: &str| match kind {
        fogkit::allan::DevKind::Tdev => format!("time deviation ({u}·s)"),
        _ => format!("{} ({u})", kind.name()),
    };
    // extents in data units (finite bounds only); the axes take the unit
    // factor and any power of ten out without overflow
    let (mut x0, mut x1) = (f64::INFINITY, 0.0f64);
    let (mut y0, mut y1) = (f64::INFINITY, 0.0f64);
    for r in &pts {
        x0 = x0.min(r.point.tau);
        x1 = x1.max(r.point.tau);
        let lo = if r.lo > 0.0 && r.lo.is_finite() {
            r.lo
        } else {
            r.point.dev
        };
        let hi = if r.hi.is_finite() { r.hi } else { 0.0 };
        y0 = y0.min(lo.min(r.point.dev));
        y1 = y1.max(hi.max(r.point.dev));
    }
    let xr = AxisRange::log(x0, x1, 1.0, 1.5);
    let yr = AxisRange::log(y0, y1, 1.0, 2.0);
    // the same padding and decades: the right axis lines up with the left
    let sr = k2.map(|k| AxisRange::log(y0, y1, k, 2.0));
    let (x0, x1) = (xr.lo, xr.hi);
    let (y0, y1) = (yr.lo, yr.hi);
    let pct = (level * 1000.0).round() / 10.0;

    let (w, h) = root.dim_in_pixel();
    let (top, panel) = root.split_vertically(h - values_box_height(values));
    let (head, rest) = top.split_vertically(HEAD_PX);
    let (strip, plot) = rest.split_vertically(ALLAN_LEGEND_PX);
    // title: the file, its duration and rate; under it which terms are drawn
    let fs = fig.sample_rate_hz;
    let title = format!(
        "{} of {}: {} s at {} Hz ({} samples)",
        kind.name(),
        fig.file,
        fmt_sig(fig.samples as f64 / fs, 3),
        fmt_sig(fs, 4),
        fig.samples
    );
    let any = values.rows.iter().any(|r| r.supported);
    let note = if drawn && !any {
        format!("{pct} % bounds; noise terms: fitted to the overlapping Allan deviation, none supported by this curve")
    } else if drawn {
        format!(
            "{pct} % bounds and IEEE-952 terms; noise terms: fitted to the overlapping Allan deviation, drawn with its formulas{}",
            if kind == fogkit::allan::DevKind::Adev {
                " (adev has the same expectation)"
            } else {
                ""
            }
        )
    } else {
        format!(
            "{pct} % bounds; noise terms: fitted to the overlapping Allan deviation, not drawn on {} axes",
            kind.name()
        )
    };
    draw_title(&head, w, &title, &note)?;

    let mut chart = ChartBuilder::on(&plot)
        .margin_left(15)
        .margin_right(if sr.is_some() { 15 } else { 30 })
        .margin_top(4)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .right_y_label_area_size(if sr.is_some() { 90 } else { 0 })
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?
        .set_secondary_coord(
            (x0..x1).log_scale(),
            sr.map_or(0.1..10.0, |r| r.lo..r.hi).log_scale(),
        );
    chart
        .configure_mesh()
        .x_desc("averaging time τ (s)")
        .y_desc(dev_label(unit))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .x_label_formatter(&|v| log_tick_label(*v, xr.exp))
        .y_label_formatter(&|v| log_tick_label(*v, yr.exp))
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(err)?;
    if let Some(sr) = sr {
        chart
            .configure_secondary_axes()
            .y_desc(dev_label("deg/h"))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 18))
            .y_label_formatter(&|v| log_tick_label(*v, sr.exp))
            .draw()
            .map_err(err)?;
    }
    let blue = CURVE_COLOR;
    let mut legend: Vec<(Swatch, String)> = Vec::new();
    // the bounds: a shaded band through the points that have both
    let mut band: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new()];
    for r in &pts {
        let t = xr.to_plot(r.point.tau);
        if r.lo > 0.0 && r.lo.is_finite() && r.hi.is_finite() {
            band.last_mut()
                .expect("a piece")
                .push((t, yr.to_plot(r.lo), yr.to_plot(r.hi)));
        } else if !band.last().expect("a piece").is_empty() {
            band.push(Vec::new());
        }
    }
    let mut any_band = false;
    for piece in band.iter().filter(|p| !p.is_empty()) {
        let poly: Vec<(f64, f64)> = piece
            .iter()
            .map(|&(t, lo, _)| (t, lo))
            .chain(piece.iter().rev().map(|&(t, _, hi)| (t, hi)))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(poly, blue.mix(0.2).filled())))
            .map_err(err)?;
        // a lone point's band is a bar with caps
        if piece.len() == 1 {
            let (t, lo, hi) = piece[0];
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((t, lo))
                        + PathElement::new(vec![(-5, 0), (5, 0)], blue.stroke_width(1)),
                ))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((t, hi))
                        + PathElement::new(vec![(-5, 0), (5, 0)], blue.stroke_width(1)),
                ))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(t, lo), (t, hi)],
                    blue.stroke_width(1),
                )))
                .map_err(err)?;
        }
        any_band = true;
    }
    chart
        .draw_series(LineSeries::new(
            pts.iter()
                .map(|r| (xr.to_plot(r.point.tau), yr.to_plot(r.point.dev))),
            blue.stroke_width(2),
        ))
        .map_err(err)?;
    chart
        .draw_series(pts.iter().map(|r| {
            Circle::new(
                (xr.to_plot(r.point.tau), yr.to_plot(r.point.dev)),
                3,
                blue.filled(),
            )
        }))
        .map_err(err)?;
    legend.push((Swatch::LineMarker(blue), kind.name().to_string()));
    if any_band {
        legend.push((Swatch::Band(blue), format!("{pct} % confidence bounds")));
    }
    // whether data point (tau, value) is inside the plot
    let in_view = |t: f64, v: f64| xr.contains(xr.to_plot(t)) && yr.contains(yr.to_plot(v));
    if let (Some(f), true) = (fit, drawn) {
        let xs: Vec<f64> = (0..=60)
            .map(|i| x0 * (x1 / x0).powf(i as f64 / 60.0))
            .collect();
        let taus: Vec<f64> = xs.iter().map(|&x| xr.to_data(x)).collect();
        for (name, line) in f.term_lines(&taus) {
            let term = TermKind::ALL
                .into_iter()
                .find(|t| name.starts_with(t.name()));
            let (c, width) = term.map_or((MODEL_COLOR, 1), |t| (term_color(t), 2));
            let pts: Vec<(f64, f64)> = xs
                .iter()
                .zip(&line)
                .map(|(&x, &v)| (x, yr.to_plot(v)))
                .filter(|&(_, v)| yr.contains(v))
                .collect();
            if pts.len() < 2 {
                continue;
            }
            let label = match term {
                Some(TermKind::BiasInstability) => format!("{name}, floor 0.664·B"),
                _ => name,
            };
            chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, c.stroke_width(width)))
                .map_err(err)?;
            legend.push((Swatch::Line(c, 1.0, width, Stroke::Dashed), label));
        }
        // N at 1 s and K at 3 s on their lines; "0.664·B" on the floor
        let font = ("sans-serif", 16).into_font();
        for r in &values.rows {
            let c = term_color(r.kind);
            if let Some((t, v, text)) = r.mark {
                // the letter on the side away from the line: above right of
                // the falling ARW line, above left of the rising RRW line
                let offset = if r.kind == TermKind::Rrw {
                    (-22, -24)
                } else {
                    (10, -24)
                };
                if in_view(t, v) {
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at((xr.to_plot(t), yr.to_plot(v)))
                                + Circle::new((0, 0), 6, c.filled())
                                + Circle::new((0, 0), 6, BLACK.stroke_width(1))
                                + Text::new(text, offset, font.clone().color(&BLACK)),
                        ))
                        .map_err(err)?;
                }
            }
        }
        if let Some(b) = f
            .terms
            .as_ref()
            .and_then(|t| t.term(TermKind::BiasInstability).value())
        {
            let floor = yr.to_plot(fogkit::allan::fit::bias_instability_factor() * b);
            let t = x0 * 1.15;
            if xr.contains(t) && yr.contains(floor) {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((t, floor))
                            + Text::new("0.664·B", (0, -22), font.clone().color(&BLACK)),
                    ))
                    .map_err(err)?;
            }
        }
    }
    draw_legend(&strip, 105, &legend, "")?;

    // the values box
    let (pw, ph) = panel.dim_in_pixel();
    let (left, right) = (20i32, pw as i32 - 20);
    panel
        .draw(&Rectangle::new(
            [(left, 2), (right, ph as i32 - 8)],
            RGBColor(248, 248, 248).filled(),
        ))
        .map_err(err)?;
    panel
        .draw(&Rectangle::new(
            [(left, 2), (right, ph as i32 - 8)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
    let text = ("sans-serif", 15).into_font();
    panel
        .draw(&Text::new(
            values.heading.clone(),
            (left + 12, 10),
            text.clone().color(&BLACK),
        ))
        .map_err(err)?;
    let xs = [left + 34, left + 250, left + 420, left + 620];
    for (i, r) in values.rows.iter().enumerate() {
        let y = 34 + 22 * i as i32;
        // the term's colour when its line is drawn, an empty grey square otherwise
        let swatch = if r.supported && drawn {
            term_color(r.kind).filled()
        } else {
            RGBColor(150, 150, 150).stroke_width(1)
        };
        panel
            .draw(&Rectangle::new(
                [(left + 14, y + 2), (left + 26, y + 14)],
                swatch,
            ))
            .map_err(err)?;
        for (i, (x, s)) in xs.iter().zip(&r.cols).enumerate() {
            let mut s = s.clone();
            if i == 3 && drawn && r.mark.is_some_and(|(t, v, _)| !in_view(t, v)) {
                s.push_str(" (off the plot)");
            }
            if !s.is_empty() {
                panel
                    .draw(&Text::new(s, (*x, y), text.clone().color(&BLACK)))
                    .map_err(err)?;
            }
        }
    }
    for (i, note) in values.notes.iter().enumerate() {
        let y = 34 + 22 * (values.rows.len() + i) as i32;
        // warnings in the palette's vermillion, the fit line in black
        let color = if note.starts_with("warning") {
            RGBColor(213, 94, 0)
        } else {
            BLACK
        };
        panel
            .draw(&Text::new(
                note.clone(),
                (left + 14, y),
                text.clone().color(&color),
            ))
            .map_err(err)?;
    }
    Ok(())
}

/// `fogkit northfind --plot`: the position means with their ±1σ error bars
/// against the turntable angle θ, the fitted cosine b + a·cos θ + c·sin θ
/// (two-position: b + u·cos(θ − θ1)·… drawn as b + A·cos(φ + θ) with the
/// first candidate), and the angle θ = −φ where the sensitive axis points
/// north (the cosine's maximum), labelled with the heading.
pub fn north_plot(target: &mut PlotTarget, h: &fogkit::north::Heading, unit: &str) -> CliResult {
    init_font();
    let e = |err: String| {
        CliError::input(format!(
            "{}: cannot write figure: {err}",
            target.path.display()
        ))
    };
    let size = (1000, 650);
    let bytes = if target.svg {
        svg_bytes(size, |root| draw_north(root, h, unit))
    } else {
        png_bytes(size, |root| draw_north(root, h, unit))
    }
    .map_err(e)?;
    match target.out.as_mut() {
        Some(o) => o.write_all(&bytes),
        None => Ok(()),
    }
}

fn draw_north<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    h: &fogkit::north::Heading,
    unit: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let deg = std::f64::consts::PI / 180.0;
    // the fitted model as a function of θ (at the mean time with drift)
    let (b, amp, phi) = (h.bias, h.earth_rate_h, h.heading_deg);
    let model = |th: f64| b + amp * ((phi + th) * deg).cos();
    let curve: Vec<(f64, f64)> = (0..=360).map(|i| (i as f64, model(i as f64))).collect();
    let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(_, v) in &curve {
        y0 = y0.min(v);
        y1 = y1.max(v);
    }
    let pts: Vec<(f64, f64, f64)> = h
        .positions
        .iter()
        .map(|p| {
            let th = p.angle_deg.rem_euclid(360.0);
            let s = if p.sigma_mean.is_finite() {
                p.sigma_mean
            } else {
                0.0
            };
            (th, p.mean, s)
        })
        .filter(|(_, m, _)| m.is_finite())
        .collect();
    for &(_, m, s) in &pts {
        y0 = y0.min(m - s);
        y1 = y1.max(m + s);
    }
    let yr = AxisRange::linear(y0, y1, 0.08);
    let (w, _) = root.dim_in_pixel();
    let (head, plot) = root.split_vertically(64);
    let sigma = if h.sigma_deg.is_finite() {
        format!("{:.3}", h.sigma_deg)
    } else {
        "∞".into()
    };
    let title = if h.candidates_deg.len() == 2 {
        format!(
            "heading {:.3} or {:.3} ± {sigma} deg (method two: ±φ ambiguous)",
            h.candidates_deg[0], h.candidates_deg[1]
        )
    } else {
        format!(
            "heading {:.3} ± {sigma} deg (method {}{})",
            h.heading_deg,
            h.method.name(),
            if h.continuous { ", continuous" } else { "" }
        )
    };
    let subtitle = format!(
            "position means ±1σ (σ ≤ {} {unit}) against turntable angle; fit b + A·cos(φ + θ), A = {} {unit} (expected {})",
            sig3(pts.iter().map(|p| p.2).fold(0.0, f64::max)),
            sig3(amp),
            sig3(h.expected_earth_rate_h)
        );
    draw_title(&head, w, &title, &subtitle)?;
    let mut chart = ChartBuilder::on(&plot)
        .margin(15)
        .margin_top(0)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..360.0, yr.lo..yr.hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("turntable angle θ (deg, clockwise)")
        .y_desc(format!("rate ({unit}{})", yr.label_suffix()))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .x_labels(9)
        .draw()
        .map_err(err)?;
    let blue = CURVE_COLOR;
    chart
        .draw_series(LineSeries::new(
            curve.iter().map(|&(x, v)| (x, yr.to_plot(v))),
            MODEL_COLOR.stroke_width(2),
        ))
        .map_err(err)?
        .label("fitted cosine")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], MODEL_COLOR.stroke_width(2)));
    chart
        .draw_series(pts.iter().flat_map(|&(th, m, s)| {
            // the bar and its caps (the errorbar element is not built in)
            let (lo, hi) = (yr.to_plot(m - s), yr.to_plot(m + s));
            [
                PathElement::new(vec![(th, lo), (th, hi)], blue.stroke_width(2)),
                PathElement::new(vec![(th - 2.5, lo), (th + 2.5, lo)], blue.stroke_width(2)),
                PathElement::new(vec![(th - 2.5, hi), (th + 2.5, hi)], blue.stroke_width(2)),
            ]
        }))
        .map_err(err)?;
    chart
        .draw_series(
            pts.iter()
                .map(|&(th, m, _)| Circle::new((th, yr.to_plot(m)), 5, blue.filled())),
        )
        .map_err(err)?
        .label("position mean ±1σ")
        .legend(move |(x, y)| Circle::new((x + 10, y), 5, blue.filled()));
    // where the sensitive axis points north: φ + θ = 0
    let north = (-phi).rem_euclid(360.0);
    let orange = RGBColor(213, 94, 0);
    chart
        .draw_series(DashedLineSeries::new(
            vec![(north, yr.lo), (north, yr.hi)],
            8,
            5,
            orange.stroke_width(2),
        ))
        .map_err(err)?
        .label(format!(
            "axis points north: θ = {north:.2} (heading {phi:.2})"
        ))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], orange.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Run `f` on a thread; fail instead of hanging when it does not end.
    fn ends<T: Send + 'static>(what: String, f: impl FnOnce() -> T + Send + 'static) -> T {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(f());
        });
        rx.recv_timeout(std::time::Duration::from_secs(10))
            .unwrap_or_else(|_| panic!("{what}: did not end (or panicked)"))
    }

    /// plotters' tick search on the range ends with a few ticks.
    fn ticks_end(r: AxisRange, log: bool) -> usize {
        use plotters::coord::combinators::LogCoord;
        use plotters::coord::ranged1d::Ranged;
        use plotters::coord::types::RangedCoordf64;
        ends(format!("ticks of {r:?}"), move || {
            if log {
                let c: LogCoord<f64> = (r.lo..r.hi).log_scale().into();
                c.key_points(12usize).len()
            } else {
                let c: RangedCoordf64 = (r.lo..r.hi).into();
                c.key_points(12usize).len()
            }
        })
    }

    #[track_caller]
    fn check_range(r: AxisRange, data: &[f64], log: bool) {
        assert!(r.lo.is_finite() && r.hi.is_finite() && r.lo < r.hi, "{r:?}");
        if log {
            assert!(r.lo > 0.0, "{r:?}");
            assert!(r.hi / r.lo >= 2.0 && r.hi / r.lo < 1e210, "{r:?}");
        } else {
            let mag = r.lo.abs().max(r.hi.abs());
            assert!(mag < 1e16 && r.hi - r.lo >= 1e-12 * mag, "{r:?}");
        }
        for &v in data {
            let p = r.to_plot(v);
            assert!(
                p.is_finite() && p >= r.lo && p <= r.hi,
                "{v} -> {p} not in {r:?}"
            );
        }
        let n = ticks_end(r, log);
        assert!(n <= 40, "{r:?}: {n} ticks");
    }

    const TINY: f64 = 5e-324;

    #[test]
    fn linear_range_is_safe_for_any_extents() {
        let cases: &[(f64, f64)] = &[
            (-1e308, 1e308),
            (-f64::MAX, f64::MAX),
            (1.79e308, 1.79e308),
            (f64::MAX, f64::MAX),
            (-f64::MAX, -f64::MAX),
            (0.0, 0.0),
            (TINY, TINY),
            (-TINY, TINY),
            (1e-310, 3e-310),
            (1e-300, 1e-300),
            (5.0, 5.0),
            (1e6, 1e6 + 1e-9),
            (8000.0, 8000.0 + 1e-9),
            (1e14, 1e14 + 1.0),
            (1e15, 1e15),
            (-3.0, 7.0),
            (0.0, 9000.0),
            (1.0, f64::MAX),
            (-1e-20, 1e300),
        ];
        for &(lo, hi) in cases {
            for pad in [0.0, 0.05] {
                let r = AxisRange::linear(lo, hi, pad);
                check_range(r, &[lo, hi], false);
            }
        }
    }

    #[test]
    fn linear_range_keeps_ordinary_data_as_they_were() {
        // no power of ten taken out, 5 % padding; a single value ± 1 or 5 %
        assert_eq!(
            AxisRange::linear(-3.0, 7.0, 0.05),
            AxisRange {
                lo: -3.5,
                hi: 7.5,
                exp: 0,
                m: (1.0, 1.0)
            }
        );
        let r = AxisRange::linear(5.0, 5.0, 0.05);
        assert_eq!((r.lo, r.hi, r.exp), (4.0, 6.0, 0));
        let r = AxisRange::linear(8000.0, 8000.0, 0.05);
        assert_eq!((r.lo, r.hi), (7600.0, 8400.0));
        let r = AxisRange::linear(10.0, 10.0, 0.0);
        assert_eq!((r.lo, r.hi), (10.0, 11.0));
        assert_eq!(r.label_suffix(), "");
        // nothing to show
        let r = AxisRange::linear(f64::INFINITY, f64::NEG_INFINITY, 0.05);
        assert_eq!((r.lo, r.hi), (0.0, 1.0));
    }

    #[test]
    fn linear_range_takes_out_a_power_of_ten_when_huge_or_tiny() {
        let r = AxisRange::linear(-1e308, 1e308, 0.05);
        assert_eq!(r.exp, 308);
        assert_eq!(r.label_suffix(), " × 10³⁰⁸");
        assert!((r.to_plot(1e308) - 1.0).abs() < 1e-12);
        assert!((r.to_data(1.0) - 1e308).abs() < 1e296);
        let r = AxisRange::linear(1e-310, 3e-310, 0.05);
        assert_eq!(r.exp, -310);
        assert!((r.to_plot(3e-310) - 3.0).abs() < 1e-6);
    }

    #[test]
    fn log_range_is_safe_for_any_extents() {
        let cases: &[(f64, f64, f64)] = &[
            (1e-2, 25.0, 1.0),
            (1e307, 1.7e308, 1.0),
            (f64::MAX, f64::MAX, 1.0),
            (TINY, TINY, 1.0),
            (TINY, f64::MAX, 1.0),
            (1e-310, 1e-305, 1.0),
            (3.0, 3.0, 1.0),
            (100.0, 1e4, 3.6e306),
            (1e300, 1e308, 3.6e306),
            (1e-300, 1e-290, 1e-300),
            (1e-5, 1e5, 1e300),
        ];
        for &(lo, hi, k) in cases {
            for pad in [1.5, 2.0] {
                let r = AxisRange::log(lo, hi, k, pad);
                // the bottom is cut beyond 200 decades
                let shown: Vec<f64> = [lo, hi]
                    .into_iter()
                    .filter(|&v| v.log10() + k.log10() >= hi.log10() + k.log10() - 200.0)
                    .collect();
                check_range(r, &shown, true);
                assert!(!log_tick_label(r.lo, r.exp).contains("inf"));
            }
        }
        // no positive data
        let r = AxisRange::log(0.0, 0.0, 1.0, 2.0);
        check_range(r, &[], true);
    }

    #[test]
    fn log_range_labels_in_data_units() {
        let r = AxisRange::log(1e-2, 25.0, 1.0, 1.5);
        assert_eq!(r.exp, 0);
        assert_eq!(log_tick_label(0.1, r.exp), "10⁻¹");
        assert_eq!(log_tick_label(1.0, r.exp), "10⁰");
        assert_eq!(log_tick_label(1000.0, r.exp), "10³");
        assert_eq!(log_tick_label(0.5, r.exp), "5×10⁻¹");
        let r = AxisRange::log(100.0, 1e4, 3.6e306, 2.0);
        assert_ne!(r.exp, 0);
        let p = r.to_plot(100.0);
        assert!(p.is_finite());
        // 100 × 3.6e306 = 3.6e308, beyond f64: the label still says so
        assert_eq!(log_tick_label(p, r.exp), "4×10³⁰⁸");
        assert_eq!(log_tick_label(r.to_plot(1e-306 / 3.6), r.exp), "10⁰");
    }

    #[test]
    fn figure_renders_to_a_self_contained_svg_string() {
        let mut p = Panel::new("time (s)", "rate (LSB)");
        p.secondary = Some(SecondaryAxis {
            factor: 3600.0 / 34000.0,
            label: "rate (deg/h)".into(),
        });
        p.series.push(Series::Line {
            label: "truth".into(),
            color: palette::BLACK,
            alpha: 1.0,
            width: 2,
            stroke: Stroke::Dashed,
            points: (0..100).map(|i| (i as f64, (i % 7) as f64)).collect(),
        });
        p.series.push(Series::Markers {
            label: "beyond".into(),
            color: palette::VERMILLION,
            size: 4,
            points: vec![(50.0, 1e9)],
        });
        p.y_range = Some((0.0, 10.0));
        let f = Figure {
            title: "a title".into(),
            subtitle: "a subtitle".into(),
            size: (800, 500),
            panels: vec![p],
        };
        let svg = f.svg_string().expect("drawn");
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(!svg.contains("href") && !svg.contains("url("));
        for t in ["a title", "rate (deg/h)", "truth", "beyond"] {
            assert!(svg.contains(&format!(">{t}<")) || svg.contains(t), "{t}");
        }
        // the marker beyond the range is a triangle at the edge
        assert!(svg.contains("<polygon"));
        let png = f.png_bytes().expect("drawn");
        assert!(png.starts_with(b"\x89PNG"));
    }

    #[test]
    fn tick_labels_have_one_format() {
        // a linear axis: the decimals its step needs, the same on every tick
        let t = LinearTicks::of(&AxisRange::linear(0.0, 1000.0, 0.0), 8);
        assert_eq!(
            (t.label(1000.0), t.label(0.0), t.suffix()),
            ("1000".into(), "0".into(), String::new())
        );
        let t = LinearTicks::of(&AxisRange::linear(-1.0, 1.0, 0.0), 8);
        assert_eq!(
            (t.label(0.5), t.label(-0.0), t.label(1.0)),
            ("0.5".into(), "0.0".into(), "1.0".into())
        );
        // tiny and huge: a power of ten in the axis label
        let t = LinearTicks::of(&AxisRange::linear(1e-6, 5e-6, 0.0), 8);
        assert_eq!(t.suffix(), " × 10⁻⁶");
        assert_eq!(t.label(2e-6), "2");
        let t = LinearTicks::of(&AxisRange::linear(-1e308, 1e308, 0.0), 8);
        assert_eq!(t.suffix(), " × 10³⁰⁸");
        // figure numbers: %g-like, exponents as 10ⁿ
        assert_eq!(fmt_sig(90.0, 3), "90");
        assert_eq!(fmt_sig(0.002, 3), "0.002");
        assert_eq!(fmt_sig(-9.69e-4, 3), "-9.69×10⁻⁴");
        assert_eq!(fmt_sig(2.5e7, 3), "2.5×10⁷");
        assert_eq!(fmt_sig(f64::INFINITY, 3), "∞");
        assert_eq!(superscript(-12), "⁻¹²");
    }

    #[test]
    fn envelope_keeps_extremes_and_bounds_size() {
        let mut e = Envelope::new(16);
        for i in 0..10_000 {
            e.push(i as f64, if i == 5_000 { 1e6 } else { (i % 7) as f64 });
        }
        let p = e.path();
        assert!(p.len() <= 2 * 2 * 16 + 2);
        assert!(p.iter().any(|&(_, y)| y == 1e6));
        assert_eq!(e.count, 10_000);
    }

    #[test]
    fn envelope_of_short_series_is_the_series() {
        let mut e = Envelope::new(16);
        for (i, v) in [3.0, 1.0, 2.0].into_iter().enumerate() {
            e.push(i as f64, v);
        }
        assert_eq!(e.path(), vec![(0.0, 3.0), (1.0, 1.0), (2.0, 2.0)]);
    }
}
