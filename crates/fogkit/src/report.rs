//! The JSON documents of a run, shared by the `fogkit` command-line tool
//! and the Python package (feature `json`), so that both give the same
//! keys and the same numbers: `compensate --report` (report.json),
//! `allan --json` (FIT.json) and `stats --json`.
//!
//! Nothing here computes anything new: each function arranges the
//! library's results ([`Summary`], [`NoiseTerms`], the bias figures of
//! [`stats`](crate::stats)) under the keys of `CLI.md`, with `null` for a
//! number that is not finite (JSON has no NaN). Object keys keep their
//! insertion order (serde_json's `preserve_order`, set by the workspace).

use crate::allan::fit::{NoiseTerms, Term, TermKind};
use crate::allan::DevKind;
use crate::detrend::Segment;
use crate::io::ReadSummary;
use crate::pipeline::Columns;
use crate::stats::Summary;
use crate::units::RateUnit;
use serde_json::{json, Map, Value};

/// A number for JSON outputs: null when not finite (JSON has no NaN).
///
/// # Examples
/// ```
/// use fogkit::report::finite;
/// assert_eq!(finite(1.5), serde_json::json!(1.5));
/// assert!(finite(f64::NAN).is_null());
/// ```
pub fn finite(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// A summary in input units: mean, standard deviation, unbiased variance,
/// min, max (report.json's `raw` and `compensated`).
pub fn summary_json(s: &Summary) -> Value {
    json!({
        "mean": finite(s.mean()),
        "std": finite(s.variance().sqrt()),
        "variance": finite(s.variance()),
        "min": finite(s.min()),
        "max": finite(s.max()),
    })
}

/// A summary in °/h (`k` °/h per input unit): mean, standard deviation,
/// variance in (°/h)², min, max (a negative scale factor swaps min and
/// max).
pub fn summary_deg_h(s: &Summary, k: f64) -> Value {
    let (a, b) = (s.min() * k, s.max() * k);
    json!({
        "mean": finite(s.mean() * k),
        "std": finite(s.variance().sqrt() * k.abs()),
        "variance": finite(s.variance() * k * k),
        "min": finite(a.min(b)),
        "max": finite(a.max(b)),
        "unit": "deg/h",
        "variance_unit": "(deg/h)^2",
    })
}

/// What reading found, as the `input_report` of every JSON output: rows,
/// the time-unit warning, skipped and interpolated values, gaps and the
/// one-line notes ([`ReadSummary::notes`]); with `frames` (a serial
/// frame decoder's counts, as `fogkit decode`'s STATS.json has them) also
/// `frames`, after `rows`.
pub fn read_summary_json(s: &ReadSummary, frames: Option<Value>) -> Value {
    let warnings: Vec<String> = s.time_unit_warning().into_iter().collect();
    let mut v = json!({ "rows": s.rows });
    if let Some(f) = frames {
        v["frames"] = f;
    }
    let rest = json!({
        "warnings": warnings,
        "skipped": s.skipped,
        "interpolated": s.interpolated,
        "gaps": s.gaps,
        "first_gap_line": s.first_gap.map(|g| g.line),
        "notes": s.notes(),
    });
    if let (Value::Object(m), Value::Object(r)) = (&mut v, rest) {
        m.extend(r);
    }
    v
}

pub use crate::pipeline::CompensateTally;

/// The one-line error for the first row of `c` with a column that is not
/// finite (finite input near the f64 limit overflows the pipeline's sums),
/// `input` the input's name; None when every row is finite.
pub fn non_finite_error(input: &str, c: &Columns) -> Option<String> {
    let r = c.first_non_finite()?;
    let (col, v) = r.first_non_finite()?;
    Some(format!(
        "{input}: sample {}: the pipeline's {col} is not finite ({v}) for the input value {}: \
         values this close to the f64 limit overflow its sums and differences; expected values \
         within about ±1e300 (scale the input down)",
        r.index, r.raw
    ))
}

/// What report.json says about the input and the run, beside the tally.
#[derive(Debug, Clone)]
pub struct CompensateContext<'a> {
    /// The input's name (a path, `<stdin>`, or the Python package's
    /// `<array>`).
    pub input: &'a str,
    /// The rate unit (with the scale factor for LSB).
    pub unit: RateUnit,
    /// The sample rate, Hz, when known.
    pub sample_rate_hz: Option<f64>,
    /// The detrender's segments.
    pub segments: &'a [Segment],
    /// The stage labels ([`Pipeline::labels`](crate::pipeline::Pipeline::labels)).
    pub stages: Vec<String>,
    /// The reader's report ([`read_summary_json`]); null for an array.
    pub input_report: Value,
}

/// report.json of `compensate --report`: the paper's Table 1 before and
/// after (in input units and, with a known unit, in °/h), the variance
/// reduction, the outliers by sign, the segment slopes per sample, per
/// second and in °/h per hour, and the stages.
pub fn compensate_report(t: &CompensateTally, c: &CompensateContext<'_>) -> Value {
    let fs = c.sample_rate_hz;
    let k = c.unit.to_deg_h();
    let unit = c.unit.to_string();
    let seg_json: Vec<_> = c.segments.iter().map(|s| segment_json(s, fs, k)).collect();
    let (raw, compensated) = (t.raw(), t.compensated());
    let variance_reduction = raw.variance() / compensated.variance();
    json!({
        "input": c.input,
        "samples": raw.count(),
        "unit": unit,
        "scale_lsb_per_deg_s": match c.unit {
            RateUnit::Lsb { scale_lsb_per_deg_s } => json!(scale_lsb_per_deg_s),
            _ => Value::Null,
        },
        "sample_rate_hz": fs,
        "raw": summary_json(&raw),
        "compensated": summary_json(&compensated),
        "variance_unit": format!("{unit}^2"),
        "variance_reduction": finite(variance_reduction),
        "raw_deg_h": k.map(|k| summary_deg_h(&raw, k)),
        "compensated_deg_h": k.map(|k| summary_deg_h(&compensated, k)),
        "outliers": t.outliers,
        "outliers_positive": t.outliers_up,
        "outliers_negative": t.outliers - t.outliers_up,
        "segments": seg_json,
        "slope_unit": format!("{unit} per sample"),
        "slope_per_s_unit": format!("{unit}/s"),
        "stages": c.stages,
        "input_report": c.input_report,
    })
}

/// One entry of report.json's `segments`: start, length, slope per
/// sample, per second (with the sample rate `fs`) and in °/h per hour
/// (with the unit's conversion `k` to °/h).
pub fn segment_json(s: &Segment, fs: Option<f64>, k: Option<f64>) -> Value {
    let per_s = fs.map(|fs| s.slope * fs);
    json!({
        "start": s.start,
        "len": s.len,
        "slope": s.slope,
        "slope_per_s": per_s.map(finite),
        "slope_deg_h_per_h": per_s.zip(k).map(|(d, k)| finite(d * k * 3600.0)),
    })
}

/// FIT.json's noise-term part of a fit (or of why none could be made):
/// each term with `_lo`/`_hi` (95 %) and its dominant taus, or null with
/// the reason under `unsupported`; `bias_instability_factor`,
/// `fit_method`, `fit_goodness`. The values are in gyro units when
/// `to_deg_h` is known, else in input units (keys then end in
/// `_input_units`).
pub fn fit_terms_json(fitted: &Result<NoiseTerms, String>, to_deg_h: Option<f64>) -> Value {
    let mut obj = Map::new();
    let mut unsupported = Map::new();
    let key_and_factor = |k: TermKind| match to_deg_h {
        Some(d) => (k.key().to_string(), k.to_gyro_units(d)),
        None => (format!("{}_input_units", k.key()), 1.0),
    };
    match fitted {
        Err(e) => {
            for k in TermKind::ALL {
                let (key, _) = key_and_factor(k);
                for suffix in ["", "_lo", "_hi"] {
                    obj.insert(format!("{key}{suffix}"), Value::Null);
                }
                unsupported.insert(key, json!(format!("no fit: {e}")));
            }
        }
        Ok(t) => {
            for k in TermKind::ALL {
                let (key, f) = key_and_factor(k);
                match t.term(k) {
                    Term::Supported {
                        value,
                        lo,
                        hi,
                        dominant_taus_s,
                    } => {
                        obj.insert(key.clone(), json!(value * f));
                        obj.insert(format!("{key}_lo"), json!(lo * f));
                        let hi = if hi.is_finite() {
                            json!(hi * f)
                        } else {
                            Value::Null
                        };
                        obj.insert(format!("{key}_hi"), hi);
                        obj.insert(format!("{key}_dominant_taus_s"), json!(dominant_taus_s));
                    }
                    Term::Unsupported { reason } => {
                        obj.insert(key.clone(), Value::Null);
                        obj.insert(format!("{key}_lo"), Value::Null);
                        obj.insert(format!("{key}_hi"), Value::Null);
                        unsupported.insert(key, json!(reason));
                    }
                }
            }
            let factor = crate::allan::fit::bias_instability_factor();
            obj.insert("bias_instability_factor".into(), json!(factor));
            obj.insert("fit_method".into(), json!(t.fit_method));
            let goodness = match &t.goodness {
                Some(g) => json!({
                    "reduced_chi2": finite(g.reduced_chi2),
                    "worst_ratio": finite(g.worst_ratio),
                    "worst_ratio_tau_s": g.worst_ratio_tau_s,
                    "tau_min_s": g.tau_min_s,
                    "tau_max_s": g.tau_max_s,
                    "points": g.points,
                    "excluded_short": g.excluded_short,
                    "missed": g.missed,
                    "tolerance": crate::allan::fit::MODEL_TOLERANCE,
                }),
                None => Value::Null,
            };
            obj.insert("fit_goodness".into(), goodness);
        }
    }
    obj.insert("unsupported".into(), Value::Object(unsupported));
    Value::Object(obj)
}

/// Bias (mean) and GJB-style bias stability (std of 10 s and 100 s
/// means) of a rate record at `fs` Hz, in °/h when the unit is known, and
/// in input units.
pub fn bias_figures(rate: &[f64], fs: f64, to_deg_h: Option<f64>) -> Value {
    let s = Summary::of(rate);
    let conv = |v: Option<f64>, k: Option<f64>| match (v, k) {
        (Some(v), Some(k)) if v.is_finite() => json!(v * k),
        _ => Value::Null,
    };
    let bs = |w_s: f64| crate::stats::bias_stability(rate, crate::stats::window_len(w_s, fs));
    let (b10, b100) = (bs(10.0), bs(100.0));
    json!({
        "bias_deg_h": conv(Some(s.mean()), to_deg_h),
        "bias_stability_deg_h": conv(b10, to_deg_h),
        "bias_stability_100s_deg_h": conv(b100, to_deg_h),
        "bias_input_units": s.mean(),
        "bias_stability_10s_input_units": b10,
        "bias_stability_100s_input_units": b100,
        "bias_stability_method": "GJB 2426-style: standard deviation (n - 1) of the means of consecutive non-overlapping 10 s (and 100 s) windows; a partial last window is not used; null when fewer than two windows fit",
    })
}

/// The rest of FIT.json beside the noise terms.
#[derive(Debug, Clone)]
pub struct FitContext<'a> {
    /// Every warning about the record and the fit.
    pub warnings: &'a [String],
    /// The deviation of the printed curve (`--dev`).
    pub dev: DevKind,
    /// Samples in the record.
    pub samples: usize,
    /// The sample rate, Hz.
    pub sample_rate_hz: f64,
    /// The confidence level of the printed curve (`--ci`).
    pub ci: f64,
    /// The bias figures ([`bias_figures`]), when asked for.
    pub bias: Option<&'a Value>,
    /// The reader's report ([`read_summary_json`]); null for an array.
    pub input_report: Value,
}

/// FIT.json of `allan --json`: the noise terms ([`fit_terms_json`], or
/// none), the fit's grid, the warnings, the run's settings, the bias
/// figures and the reader's report.
pub fn fit_file_json(terms: Option<&Value>, c: &FitContext<'_>) -> Value {
    let mut v = terms.cloned().unwrap_or_else(|| json!({}));
    let obj = v.as_object_mut().expect("fit JSON is an object");
    obj.insert(
        "fit_grid".into(),
        json!(format!(
            "oadev at log:{} (the fit's own grid, whatever --taus prints)",
            crate::allan::fit::FIT_GRID
        )),
    );
    obj.insert("warnings".into(), json!(c.warnings));
    obj.insert("dev".into(), json!(c.dev.name()));
    obj.insert("samples".into(), json!(c.samples));
    obj.insert("sample_rate_hz".into(), json!(c.sample_rate_hz));
    obj.insert("ci".into(), json!(c.ci));
    for (k, val) in c.bias.and_then(Value::as_object).into_iter().flatten() {
        obj.insert(k.clone(), val.clone());
    }
    obj.insert("input_report".into(), c.input_report.clone());
    v
}

/// One bias-stability window of `stats`: its value, or why there is none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowStat {
    /// The window, s.
    pub window_s: f64,
    /// The standard deviation of the window means, input units.
    pub bias_stability: Option<f64>,
    /// Why there is no value.
    pub unsupported: Option<&'static str>,
}

/// The JSON of `stats --json`: count, mean, variance, std, min, max in
/// input units and (with a known unit) in °/h, and the bias stability of
/// each window.
pub fn stats_json(
    input: &str,
    unit: RateUnit,
    fs: Option<f64>,
    s: &Summary,
    windows: &[WindowStat],
    input_report: Value,
) -> Value {
    let k = unit.to_deg_h();
    let count = s.count();
    let deg_h = |v: f64| k.filter(|_| v.is_finite()).map(|k| v * k);
    let windows: Vec<Value> = windows
        .iter()
        .map(|w| {
            json!({
                "window_s": w.window_s,
                "bias_stability": w.bias_stability,
                "bias_stability_deg_h": w.bias_stability.and_then(deg_h),
                "windows": fs.map(|fs| count / (crate::stats::window_len(w.window_s, fs) as u64).max(1)),
                "unsupported": w.unsupported,
            })
        })
        .collect();
    json!({
        "input": input,
        "samples": count,
        "unit": unit.to_string(),
        "sample_rate_hz": fs,
        "mean": s.mean(),
        "variance": finite(s.variance()),
        "std": finite(s.variance().sqrt()),
        "min": s.min(),
        "max": s.max(),
        "mean_deg_h": deg_h(s.mean()),
        "variance_deg_h2": k.filter(|_| s.variance().is_finite()).map(|k| s.variance() * k * k),
        "std_deg_h": deg_h(s.variance().sqrt()),
        "min_deg_h": deg_h(s.min()),
        "max_deg_h": deg_h(s.max()),
        "bias_stability": windows,
        "input_report": input_report,
    })
}

// ---- fogkit budget ----

use crate::budget::{
    best_dwell_s, contributions, dwell_grid, noise_sigma_deg, sigma_vs_dwell, BudgetError,
    DwellPoint, Errors, Method, NoiseModel, Setup,
};

/// The FIT.json keys of the noise terms, in [`NoiseModel`] order.
pub const FIT_TERM_KEYS: [&str; 5] = [
    "quantization_deg",
    "arw_deg_sqrt_h",
    "bias_instability_deg_h",
    "rrw_deg_h_sqrt_h",
    "rate_ramp_deg_h2",
];

/// The `fogkit budget` flag (and Python keyword) that sets what a
/// [`BudgetError`] is about.
pub fn budget_flag(e: &BudgetError) -> &'static str {
    match e {
        BudgetError::Latitude(_) => "--lat",
        BudgetError::Heading(_) => "--heading",
        BudgetError::Positions(_) => "--positions",
        BudgetError::Negative { name, .. } => match *name {
            "bias error" => "--bias-error",
            "scale-factor error" => "--scale-error",
            "latitude error" => "--lat-error",
            _ => "--disturbance",
        },
        _ => "--dwell",
    }
}

/// `--method` (`two`, `four`, `multi` with `--positions`) and the site as
/// a checked [`Setup`], the errors as checked [`Errors`], and the pairing
/// of `--noise` with `--dwell`: the one-line error naming the flag.
pub fn budget_setup(
    method: &str,
    positions: usize,
    heading_deg: f64,
    lat_deg: f64,
    errors: Errors,
    has_noise: bool,
    dwell: Option<f64>,
) -> Result<(Setup, Errors), String> {
    let method = match method {
        "two" => Method::Two,
        "four" => Method::Four,
        "multi" => Method::Multi { positions },
        m => {
            return Err(format!(
                "--method: unknown method '{m}': expected two, four or multi"
            ))
        }
    };
    let setup = Setup {
        method,
        heading_deg,
        lat_deg,
    };
    let check = |r: Result<(), BudgetError>| r.map_err(|e| format!("{}: {e}", budget_flag(&e)));
    check(setup.validate())?;
    check(errors.validate())?;
    match (has_noise, dwell) {
        (true, None) => {
            return Err("--noise needs --dwell S (the dwell at each position, seconds)".to_string())
        }
        (false, Some(_)) => {
            return Err(
                "--dwell needs --noise FIT.json (the noise terms of `fogkit allan --json`)"
                    .to_string(),
            )
        }
        (_, Some(d)) if !(d.is_finite() && d > 0.0) => {
            return Err(format!("--dwell: expected positive seconds, found {d}"))
        }
        _ => {}
    }
    Ok((setup, errors))
}

/// The noise terms of a FIT.json document (`shown` names it in messages):
/// a null or absent term is 0 (named in the returned notes); no usable
/// term at all, or a term that is not a non-negative number, is an error.
pub fn noise_model_from_fit(v: &Value, shown: &str) -> Result<(NoiseModel, Vec<String>), String> {
    let obj = v.as_object().ok_or_else(|| {
        format!(
            "{shown}: malformed FIT.json: expected an object of noise terms (`fogkit allan --json`)"
        )
    })?;
    let mut values = [0.0; 5];
    let mut notes = Vec::new();
    let mut usable = 0;
    for (i, key) in FIT_TERM_KEYS.iter().enumerate() {
        match obj.get(*key) {
            None | Some(Value::Null) => {
                let why = obj
                    .get("unsupported")
                    .and_then(|u| u.get(*key))
                    .and_then(Value::as_str)
                    .map(|r| format!(" ({r})"))
                    .unwrap_or_default();
                notes.push(format!("{shown}: {key} missing, taken as 0{why}"));
            }
            Some(x) => match x.as_f64() {
                Some(f) if f.is_finite() && f >= 0.0 => {
                    values[i] = f;
                    usable += 1;
                }
                _ => {
                    return Err(format!(
                        "{shown}: malformed FIT.json: '{key}': expected a non-negative number or null, found {x}"
                    ))
                }
            },
        }
    }
    if usable == 0 {
        let input_units = obj.keys().any(|k| k.ends_with("_input_units"));
        return Err(format!(
            "{shown}: no usable noise term: {} are all missing or null{}",
            FIT_TERM_KEYS.join(", "),
            if input_units {
                " (the terms are in input units: run `fogkit allan` with a known unit)"
            } else {
                ""
            }
        ));
    }
    let [q, n, b, k, r] = values;
    Ok((
        NoiseModel {
            quantization_deg: q,
            arw_deg_sqrt_h: n,
            bias_instability_deg_h: b,
            rrw_deg_h_sqrt_h: k,
            rate_ramp_deg_h2: r,
        },
        notes,
    ))
}

/// The noise side of a budget: where the terms came from, the dwell, the
/// model and the notes of [`noise_model_from_fit`].
#[derive(Debug, Clone)]
pub struct BudgetNoise<'a> {
    /// The FIT.json's name (`noise_file`).
    pub source: &'a str,
    /// The dwell at each position, s.
    pub dwell_s: f64,
    /// The noise terms.
    pub model: NoiseModel,
    /// Notes about missing terms.
    pub notes: Vec<String>,
}

/// A number in few characters (for degrees and seconds in messages).
pub fn short(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.into()
    }
}

/// A heading error for JSON: null when infinite (unbounded).
fn deg(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// The JSON of `fogkit budget --json`: the heading error of each source
/// (eq. 2 through the method's estimator), their RSS, and with a noise
/// model the heading σ against dwell and the best dwell; `notes` says what
/// cancels, what is unbounded and what was taken as 0.
pub fn budget_json(
    setup: &Setup,
    errors: &Errors,
    noise: Option<BudgetNoise<'_>>,
) -> Result<Value, BudgetError> {
    let mut c = contributions(setup, errors)?;
    let mut notes: Vec<String> = Vec::new();
    let omega = setup.horizontal_rate_deg_h();
    let mut noise_out = None;
    if let Some(nz) = noise {
        notes.extend(nz.notes.iter().cloned());
        let sm = nz.model.sigma_mean_deg_h(nz.dwell_s)?;
        c.noise = noise_sigma_deg(setup, sm)?;
        let curve = sigma_vs_dwell(setup, &nz.model, &dwell_grid())?;
        let best = best_dwell_s(&curve);
        match best {
            Some((b, true)) => notes.push(format!(
                "the heading sigma still falls at 3600 s, the end of the list (angle random walk dominates): the best dwell {} s is where it comes within 5 % of the 3600 s figure, and a longer dwell would still help",
                short(b)
            )),
            Some(_) => {}
            None => notes.push(
                "no best dwell: the heading sigma is nowhere finite and positive".to_string(),
            ),
        }
        noise_out = Some((nz, sm, curve, best.map(|b| b.0)));
    } else {
        notes.push("noise: 0 without a noise model (--noise FIT.json --dwell S)".to_string());
    }
    match setup.method {
        Method::Two => {
            notes.push(
                "two-position: a constant bias cancels in the difference (a bias change between the positions is a disturbance); the method cannot tell the heading from its mirror image (phi and -phi)"
                    .to_string(),
            );
            let unbounded: Vec<&str> = [
                ("scale_factor", c.scale_factor),
                ("latitude", c.latitude),
                ("disturbance", c.disturbance),
                ("noise", c.noise),
            ]
            .iter()
            .filter(|(_, v)| v.is_infinite())
            .map(|(k, _)| *k)
            .collect();
            if !unbounded.is_empty() {
                notes.push(format!(
                    "heading {}: sin(phi) = 0, the two-position estimator is stationary there and the first-order heading error of {} is unbounded (null): use four or multi, or turn the instrument away from 0/180 deg",
                    short(setup.heading_deg),
                    unbounded.join(", ")
                ));
            }
        }
        _ => notes.push(format!(
            "{}: bias, scale factor and latitude cancel; the disturbance is at the worst of the {} positions",
            setup.method.name(),
            setup.method.positions()
        )),
    }
    let rss = c.rss_deg();
    let mut v = Map::new();
    v.insert("method".into(), json!(setup.method.name()));
    v.insert("positions".into(), json!(setup.method.positions()));
    v.insert("heading_deg".into(), json!(setup.heading_deg));
    v.insert("lat_deg".into(), json!(setup.lat_deg));
    v.insert("horizontal_earth_rate_deg_h".into(), json!(omega));
    v.insert(
        "errors".into(),
        json!({
            "bias_deg_h": errors.bias_deg_h,
            "scale_ppm": errors.scale_ppm,
            "lat_deg": errors.lat_deg,
            "disturbance_deg_h": errors.disturbance_deg_h,
        }),
    );
    v.insert(
        "contributions_deg".into(),
        json!({
            "bias": deg(c.bias),
            "scale_factor": deg(c.scale_factor),
            "latitude": deg(c.latitude),
            "disturbance": deg(c.disturbance),
            "noise": deg(c.noise),
        }),
    );
    v.insert("rss_deg".into(), deg(rss));
    if let Some((nz, sm, curve, best)) = &noise_out {
        v.insert("noise_file".into(), json!(nz.source));
        v.insert("dwell_s".into(), json!(nz.dwell_s));
        v.insert("sigma_mean_deg_h".into(), json!(sm));
        let mut terms = Map::new();
        for (k, x) in FIT_TERM_KEYS.iter().zip([
            nz.model.quantization_deg,
            nz.model.arw_deg_sqrt_h,
            nz.model.bias_instability_deg_h,
            nz.model.rrw_deg_h_sqrt_h,
            nz.model.rate_ramp_deg_h2,
        ]) {
            terms.insert((*k).to_string(), json!(x));
        }
        v.insert("noise_terms".into(), Value::Object(terms));
        v.insert(
            "sigma_vs_dwell".into(),
            Value::Array(
                curve
                    .iter()
                    .map(|p: &DwellPoint| json!({"dwell_s": p.dwell_s, "sigma_deg": deg(p.sigma_deg)}))
                    .collect(),
            ),
        );
        v.insert(
            "best_dwell_s".into(),
            best.map_or(Value::Null, |b| json!(b)),
        );
    }
    v.insert("notes".into(), json!(notes));
    Ok(Value::Object(v))
}

// ---- fogkit northfind ----

use crate::north::{self, Dwell, Heading, NorthConfig};

/// `--positions` parsed: finite angles, at least one.
fn parse_positions(s: &str) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    for f in s.split(',') {
        let t = f.trim();
        let v: f64 = t.parse().map_err(|_| {
            format!(
                "--positions: expected angles in degrees separated by commas, found {:?}",
                t.chars().take(40).collect::<String>()
            )
        })?;
        if !v.is_finite() {
            return Err(format!(
                "--positions: expected finite angles in degrees, found {t}"
            ));
        }
        out.push(v);
    }
    Ok(out)
}

/// `--lat` of `fogkit northfind`: finite and within ±[`north::MAX_LAT_DEG`].
pub fn north_lat(lat_deg: f64) -> Result<(), String> {
    if !(lat_deg.is_finite() && lat_deg.abs() <= north::MAX_LAT_DEG) {
        return Err(format!(
            "--lat: expected a latitude within ±{} degrees, found {}",
            north::MAX_LAT_DEG,
            lat_deg
        ));
    }
    Ok(())
}

/// The checks of `fogkit northfind` before reading (latitude, a known
/// unit, `--settle`, `--positions` as text), `input` naming the record:
/// the north-finder's configuration and the positions, or the one-line
/// error naming the flag.
pub fn north_setup(
    input: &str,
    lat_deg: f64,
    unit: RateUnit,
    method: north::Method,
    settle_s: f64,
    positions: Option<&str>,
) -> Result<(NorthConfig, Option<Vec<f64>>), String> {
    north_lat(lat_deg)?;
    let Some(k) = unit.to_deg_h() else {
        return Err(format!(
            "{input}: unknown unit: a heading needs the scale factor: give --scale LSB_PER_DEG_S for lsb input (the paper's gyro: 34000) or --unit deg/s|deg/h|rad/s"
        ));
    };
    if !(settle_s.is_finite() && settle_s >= 0.0) {
        return Err(format!(
            "--settle: expected non-negative seconds, found {settle_s}"
        ));
    }
    let positions = positions.map(parse_positions).transpose()?;
    let cfg = NorthConfig {
        lat_deg,
        deg_h_per_unit: k.abs(),
        method,
    };
    cfg.validate().map_err(|e| format!("--lat: {e}"))?;
    Ok((cfg, positions))
}

/// The heading of a record as `fogkit northfind` finds it: `rate` already
/// negated for a negative scale factor (`flip`: the bias and the means are
/// given back in input units), `t` its times, and either the turntable
/// angle of each sample (`pos`, NaN while turning) or the `positions`
/// visited (the dwells then found from the rate, which needs `fs`).
#[allow(clippy::too_many_arguments)]
pub fn north_heading(
    input: &str,
    rate: &[f64],
    t: &[f64],
    pos: Option<&[f64]>,
    positions: Option<&[f64]>,
    fs: Option<f64>,
    cfg: &NorthConfig,
    settle_s: f64,
    flip: bool,
) -> Result<(Heading, Option<Vec<Dwell>>), String> {
    let e = |err: north::NorthError| format!("{input}: {err}");
    let (mut h, detected) = match (positions, pos) {
        (Some(p), _) => {
            let Some(fs) = fs else {
                return Err(format!(
                    "{input}: --positions: finding the dwells needs a sample rate: give --sample-rate HZ or a time column"
                ));
            };
            let dw = north::detect_dwells(rate, fs, p, cfg.expected_earth_rate(), settle_s)
                .map_err(|err| format!("{input}: --positions: {err}"))?;
            let h = north::from_dwells(rate, t, &dw, cfg).map_err(e)?;
            (h, Some(dw))
        }
        (None, Some(pos)) => (north::northfind(rate, t, pos, cfg).map_err(e)?, None),
        (None, None) => {
            return Err(format!(
                "{input}: no turntable angles: give the angle of each sample (pos) or the positions visited"
            ))
        }
    };
    if flip {
        h.bias = -h.bias;
        for p in &mut h.positions {
            p.mean = -p.mean;
        }
    }
    Ok((h, detected))
}

/// The JSON of `fogkit northfind --json`.
#[allow(clippy::too_many_arguments)]
pub fn north_json(
    name: &str,
    samples: usize,
    unit: &str,
    k: f64,
    lat: f64,
    h: &Heading,
    detected: Option<&[Dwell]>,
    t: &[f64],
    notes: Value,
) -> Value {
    let positions: Vec<Value> = h
        .positions
        .iter()
        .map(|p| {
            json!({
                "angle": p.angle_deg,
                "samples": p.samples,
                "mean": p.mean,
                "std": finite(p.std),
                "sigma_mean": finite(p.sigma_mean),
                "start_s": p.start_s,
                "end_s": p.end_s,
                "outliers": p.outliers,
            })
        })
        .collect();
    let dwells = detected.map(|d| {
        d.iter()
            .map(|w| {
                json!({
                    "angle": w.angle_deg,
                    "start_s": t.get(w.start).copied(),
                    "end_s": t.get(w.end.saturating_sub(1)).copied(),
                    "samples": w.end - w.start,
                })
            })
            .collect::<Vec<_>>()
    });
    json!({
        "input": name,
        "samples": samples,
        "unit": unit,
        "lat_deg": lat,
        "method": h.method.name(),
        "continuous": h.continuous,
        "heading_deg": h.heading_deg,
        "sigma_deg": finite(h.sigma_deg),
        "candidates_deg": h.candidates_deg,
        "bias": h.bias,
        "bias_sigma": finite(h.bias_sigma),
        "bias_deg_h": h.bias * k,
        "earth_rate_h": h.earth_rate_h,
        "earth_rate_h_sigma": finite(h.earth_rate_h_sigma),
        "earth_rate_h_deg_h": h.earth_rate_h * k,
        "expected_earth_rate_h": h.expected_earth_rate_h,
        "drift_per_s": h.drift_per_s,
        "drift_sigma_per_s": h.drift_sigma_per_s.map(finite),
        "drift_deg_h_per_h": h.drift_per_s.map(|d| d * k * 3600.0),
        "reduced_chi2": h.reduced_chi2,
        "warnings": h.warnings,
        "dwells_found": dwells,
        "positions": positions,
        "input_report": notes,
    })
}
