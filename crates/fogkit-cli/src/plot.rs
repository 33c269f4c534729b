//! Figures (PNG and SVG) with plotters and a bundled font (no system fonts).

use crate::error::{CliError, CliResult};
use crate::output::{Output, Pending};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::Once;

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

/// One line of a figure.
pub struct Line {
    /// Legend label (empty: no legend entry).
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Points in plot coordinates.
    pub points: Vec<(f64, f64)>,
    /// Stroke width, pixels.
    pub width: u32,
}

/// A figure: title, axis labels with units, lines (pieces of one logical
/// series may be several `Line`s with the same label; only the first with a
/// label gets a legend entry).
pub struct Figure {
    /// Title.
    pub title: String,
    /// X-axis label, with unit.
    pub x_label: String,
    /// Y-axis label, with unit.
    pub y_label: String,
    /// Lines to draw.
    pub lines: Vec<Line>,
}

impl Figure {
    /// Draw `<base>.png` and `<base>.svg` into temporary files, to be
    /// renamed into place with the run's other outputs.
    pub fn write(&self, base: &Path) -> CliResult<Pending> {
        init_font();
        let png = base.with_extension("png");
        let svg = base.with_extension("svg");
        let size = (1200, 700);
        let mut pending = Pending::default();
        let bytes = png_bytes(size, |root| self.draw(root)).map_err(|err| fig_err(&png, err))?;
        pending.add(write_figure(&png, &bytes)?);
        let bytes = svg_bytes(size, |root| self.draw(root)).map_err(|err| fig_err(&svg, err))?;
        pending.add(write_figure(&svg, &bytes)?);
        Ok(pending)
    }

    fn bounds(&self) -> (f64, f64, f64, f64) {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for l in &self.lines {
            for &(x, y) in &l.points {
                if x.is_finite() && y.is_finite() {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        if !x0.is_finite() {
            return (0.0, 1.0, 0.0, 1.0);
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        let pad = if y1 > y0 {
            0.05 * (y1 - y0)
        } else {
            1.0_f64.max(y0.abs() * 0.05)
        };
        (x0, x1, y0 - pad, y1 + pad)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (x0, x1, y0, y1) = self.bounds();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 26))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        let mut legend = false;
        let mut seen: Vec<&str> = Vec::new();
        for l in &self.lines {
            let style = l.color.stroke_width(l.width);
            let s = chart
                .draw_series(LineSeries::new(l.points.iter().copied(), style))
                .map_err(|e| e.to_string())?;
            if !l.label.is_empty() && !seen.contains(&l.label.as_str()) {
                seen.push(&l.label);
                let c = l.color;
                s.label(l.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                });
                legend = true;
            }
        }
        if legend {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 16))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

fn fig_err(p: &Path, err: String) -> CliError {
    CliError::input(format!("{}: cannot write figure: {err}", p.display()))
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

/// The Allan curve: log-log deviation with confidence bars, the fitted
/// IEEE-952 noise-term lines where they apply, and a box of the fitted
/// values below the plot. `unit` is the input's rate unit (the deviation's,
/// for angle data too), `to_deg_h` its factor to °/h when known.
pub fn allan_plot(
    target: &mut PlotTarget,
    kind: fogkit::allan::DevKind,
    rows: &[crate::cmd::allan::CurveRow],
    fit: Option<&crate::cmd::fit::FitOut>,
    unit: &str,
    to_deg_h: Option<f64>,
    level: f64,
) -> CliResult {
    init_font();
    let e = |err: String| {
        CliError::input(format!(
            "{}: cannot write figure: {err}",
            target.path.display()
        ))
    };
    let values = term_values(fit, unit, to_deg_h, terms_drawn_on(kind));
    // the values box sits below the chart, so it never covers the curve
    let size = (1000, 750 + values_box_height(&values));
    let bytes = if target.svg {
        svg_bytes(size, |root| {
            draw_allan(root, kind, rows, fit, &values, unit, (to_deg_h, level))
        })
    } else {
        png_bytes(size, |root| {
            draw_allan(root, kind, rows, fit, &values, unit, (to_deg_h, level))
        })
    }
    .map_err(e)?;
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
const CURVE_COLOR: RGBColor = RGBColor(0, 114, 178);
const MODEL_COLOR: RGBColor = RGBColor(0, 0, 0);

/// The colour of a term's line, marker and value row.
fn term_color(kind: fogkit::allan::fit::TermKind) -> RGBColor {
    use fogkit::allan::fit::TermKind;
    match kind {
        TermKind::Quantization => RGBColor(204, 121, 167),
        TermKind::Arw => RGBColor(213, 94, 0),
        TermKind::BiasInstability => RGBColor(0, 158, 115),
        TermKind::Rrw => RGBColor(230, 159, 0),
        TermKind::RateRamp => RGBColor(86, 180, 233),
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

fn draw_allan<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    kind: fogkit::allan::DevKind,
    rows: &[crate::cmd::allan::CurveRow],
    fit: Option<&crate::cmd::fit::FitOut>,
    values: &Values,
    unit: &str,
    (to_deg_h, level): (Option<f64>, f64),
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use fogkit::allan::fit::TermKind;
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let pts: Vec<&crate::cmd::allan::CurveRow> = rows
        .iter()
        .filter(|r| r.point.dev > 0.0 && r.point.dev.is_finite())
        .collect();
    if pts.is_empty() {
        return Err("no positive deviation to plot".into());
    }
    let drawn = terms_drawn_on(kind);
    // show °/h when the unit is known (what datasheets use), else input units
    let k = to_deg_h.unwrap_or(1.0);
    let yunit = if to_deg_h.is_some() {
        "deg/h".to_string()
    } else {
        unit.to_string()
    };
    let (mut x0, mut x1) = (f64::INFINITY, 0.0f64);
    let (mut y0, mut y1) = (f64::INFINITY, 0.0f64);
    for r in &pts {
        x0 = x0.min(r.point.tau);
        x1 = x1.max(r.point.tau);
        let lo = if r.lo > 0.0 { r.lo } else { r.point.dev };
        y0 = y0.min(lo * k);
        y1 = y1.max(r.hi.max(r.point.dev) * k);
    }
    let (x0, x1) = (x0 / 1.5, x1 * 1.5);
    let (y0, y1) = (y0 / 2.0, y1 * 2.0);
    let ylabel = match kind {
        fogkit::allan::DevKind::Tdev => format!("time deviation ({yunit}·s)"),
        _ => format!("{} ({yunit})", kind.name()),
    };
    let pct = (level * 1000.0).round() / 10.0;

    let (w, h) = root.dim_in_pixel();
    let (top, panel) = root.split_vertically(h - values_box_height(values));
    let (head, plot) = top.split_vertically(64);
    // title, and under it which terms are drawn
    let any = values.rows.iter().any(|r| r.supported);
    let (title, note) = if drawn && !any {
        (
            format!("{} with {pct} % bounds", kind.name()),
            "noise terms: fitted to the overlapping Allan deviation, none supported by this curve"
                .to_string(),
        )
    } else if drawn {
        (
            format!("{} with {pct} % bounds and IEEE-952 terms", kind.name()),
            format!(
                "noise terms: fitted to the overlapping Allan deviation, drawn with its formulas{}",
                if kind == fogkit::allan::DevKind::Adev {
                    " (adev has the same expectation)"
                } else {
                    ""
                }
            ),
        )
    } else {
        (
            format!("{} with {pct} % bounds", kind.name()),
            format!(
                "noise terms: fitted to the overlapping Allan deviation, not drawn on {} axes",
                kind.name()
            ),
        )
    };
    let centre = Pos::new(HPos::Center, VPos::Top);
    head.draw(&Text::new(
        title,
        (w as i32 / 2, 12),
        ("sans-serif", 24).into_font().color(&BLACK).pos(centre),
    ))
    .map_err(err)?;
    head.draw(&Text::new(
        note,
        (w as i32 / 2, 42),
        ("sans-serif", 15)
            .into_font()
            .color(&RGBColor(60, 60, 60))
            .pos(centre),
    ))
    .map_err(err)?;

    let mut chart = ChartBuilder::on(&plot)
        .margin(15)
        .margin_top(0)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("averaging time tau (s)")
        .y_desc(ylabel)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.1e}"))
        .draw()
        .map_err(err)?;
    let blue = CURVE_COLOR;
    chart
        .draw_series(LineSeries::new(
            pts.iter().map(|r| (r.point.tau, r.point.dev * k)),
            blue.stroke_width(2),
        ))
        .map_err(err)?
        .label(kind.name())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(3)));
    chart
        .draw_series(
            pts.iter()
                .map(|r| Circle::new((r.point.tau, r.point.dev * k), 3, blue.filled())),
        )
        .map_err(err)?;
    chart
        .draw_series(pts.iter().filter(|r| r.lo > 0.0).map(|r| {
            PathElement::new(
                vec![(r.point.tau, r.lo * k), (r.point.tau, r.hi * k)],
                blue.mix(0.6).stroke_width(1),
            )
        }))
        .map_err(err)?
        .label(format!("{pct} % confidence bounds"))
        .legend(move |(x, y)| {
            PathElement::new(vec![(x + 10, y - 6), (x + 10, y + 6)], blue.stroke_width(1))
        });
    let in_view = |t: f64, v: f64| t > x0 && t < x1 && v > y0 && v < y1;
    if let (Some(f), true) = (fit, drawn) {
        let taus: Vec<f64> = (0..=60)
            .map(|i| x0 * (x1 / x0).powf(i as f64 / 60.0))
            .collect();
        for (name, line) in f.term_lines(&taus) {
            let term = TermKind::ALL
                .into_iter()
                .find(|t| name.starts_with(t.name()));
            let (c, width) = term.map_or((MODEL_COLOR, 1), |t| (term_color(t), 2));
            let pts: Vec<(f64, f64)> = taus
                .iter()
                .zip(&line)
                .map(|(&t, &v)| (t, v * k))
                .filter(|&(_, v)| v > y0 && v < y1)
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
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(width))
                });
        }
        // N at 1 s and K at 3 s on their lines; "0.664·B" on the floor
        let font = ("sans-serif", 16).into_font();
        for r in &values.rows {
            let c = term_color(r.kind);
            if let Some((t, v, text)) = r.mark {
                let v = v * k;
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
                            EmptyElement::at((t, v))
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
            let floor = fogkit::allan::fit::bias_instability_factor() * b * k;
            let t = x0 * 1.15;
            if in_view(t, floor) {
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((t, floor))
                            + Text::new("0.664·B", (0, -22), font.clone().color(&BLACK)),
                    ))
                    .map_err(err)?;
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;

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
            if i == 3 && drawn && r.mark.is_some_and(|(t, v, _)| !in_view(t, v * k)) {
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

#[cfg(test)]
mod tests {
    use super::*;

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
