//! `fogkit budget`: the north-finder error budget of eq. 2 (a thin adapter
//! over `fogkit::budget`).

use crate::error::{CliError, CliResult};
use fogkit::budget::{
    best_dwell_s, contributions, dwell_grid, noise_sigma_deg, sigma_vs_dwell, Contributions,
    DwellPoint, Errors, Method, NoiseModel, Setup,
};
use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
The heading error (degrees) each error source causes through the method's estimator,
to first order in eq. 2 (see the fogkit::budget docs for every formula), and their
root-sum-square. Rates are deg/h, the scale factor error ppm, angles degrees.
  two   (0/180):          cos(phi) = diff/(2 w_ie cos L); bias cancels; scale factor
                          |dD/D cot(phi)|; latitude |tan L cot(phi)| dL; disturbance
                          d/(2 w_ie cos L |sin phi|); noise s/(sqrt2 w_ie cos L |sin phi|);
                          unbounded (null) at heading 0/180.
  four  (0/90/180/270):   phi = atan2 of the two differences; bias, scale factor and
                          latitude cancel; disturbance at the worst position
                          max(|sin phi|,|cos phi|) d/(2 w_ie cos L); noise s/(sqrt2 w_ie cos L).
  multi (N equally spaced, --positions N): least squares; bias, scale factor and
                          latitude cancel; disturbance (2d/(N w_ie cos L)) max_k|sin(phi+theta_k)|;
                          noise sqrt(2/N) s/(w_ie cos L).
--disturbance is an extra rate during one position's dwell (a bias step, base motion).
With --noise FIT.json (written by `fogkit allan --json`) and --dwell S (per position),
the sigma s of a position mean is the IEEE-952 model's Allan deviation at the dwell,
s^2 = 3Q^2/T^2 + N^2/T + (2 ln2/pi) B^2 + K^2 T/3 + R^2 T^2/2 (a missing term is 0),
the noise row is the heading sigma at --dwell, and the heading sigma is listed against
21 log-spaced dwells from 30 s to 3600 s; the best dwell is the shortest whose sigma is
within 5 % of the list's minimum.

Examples:
  fogkit budget --lat 30 --heading 60 --method two --scale-error 100 --lat-error 0.01
  fogkit budget --lat 30 --method four --disturbance 0.01 --noise fit.json --dwell 60 --json";

/// Arguments of `fogkit budget`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// Latitude L, degrees (within ±89).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub lat: f64,
    /// Heading φ of the position-0 sensitive axis from north, degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 45.0,
        allow_hyphen_values = true
    )]
    pub heading: f64,
    /// Method: two (0/180), four (0/90/180/270) or multi (--positions N).
    #[arg(long, value_name = "two|four|multi", default_value = "four")]
    pub method: String,
    /// Positions of the multi-position method (equally spaced, at least 3).
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub positions: usize,
    /// Constant bias error δω0, deg/h.
    #[arg(
        long,
        value_name = "DEG_H",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub bias_error: f64,
    /// Scale-factor error δD/D, ppm.
    #[arg(
        long,
        value_name = "PPM",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub scale_error: f64,
    /// Latitude error δL, degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub lat_error: f64,
    /// Disturbance δω_d during one position's dwell, deg/h.
    #[arg(
        long,
        value_name = "DEG_H",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub disturbance: f64,
    /// Noise terms: the FIT.json of `fogkit allan --json` (needs --dwell).
    #[arg(long, value_name = "FIT.json")]
    pub noise: Option<PathBuf>,
    /// Dwell at each position, seconds (with --noise).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub dwell: Option<f64>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The FIT.json keys of the noise terms, in [`NoiseModel`] order.
const TERM_KEYS: [&str; 5] = [
    "quantization_deg",
    "arw_deg_sqrt_h",
    "bias_instability_deg_h",
    "rrw_deg_h_sqrt_h",
    "rate_ramp_deg_h2",
];

impl Args {
    /// The validated setup and errors (everything but the FIT.json file).
    pub fn config(&self) -> CliResult<(Setup, Errors)> {
        let method = match self.method.as_str() {
            "two" => Method::Two,
            "four" => Method::Four,
            "multi" => Method::Multi {
                positions: self.positions,
            },
            m => {
                return Err(CliError::input(format!(
                    "--method: unknown method '{m}': expected two, four or multi"
                )))
            }
        };
        let setup = Setup {
            method,
            heading_deg: self.heading,
            lat_deg: self.lat,
        };
        let errors = Errors {
            bias_deg_h: self.bias_error,
            scale_ppm: self.scale_error,
            lat_deg: self.lat_error,
            disturbance_deg_h: self.disturbance,
        };
        let flag = |e: &fogkit::budget::BudgetError| match e {
            fogkit::budget::BudgetError::Latitude(_) => "--lat",
            fogkit::budget::BudgetError::Heading(_) => "--heading",
            fogkit::budget::BudgetError::Positions(_) => "--positions",
            fogkit::budget::BudgetError::Negative { name, .. } => match *name {
                "bias error" => "--bias-error",
                "scale-factor error" => "--scale-error",
                "latitude error" => "--lat-error",
                _ => "--disturbance",
            },
            _ => "--dwell",
        };
        let check = |r: Result<(), fogkit::budget::BudgetError>| {
            r.map_err(|e| CliError::input(format!("{}: {e}", flag(&e))))
        };
        check(setup.validate())?;
        check(errors.validate())?;
        match (&self.noise, self.dwell) {
            (Some(_), None) => {
                return Err(CliError::input(
                    "--noise needs --dwell S (the dwell at each position, seconds)",
                ))
            }
            (None, Some(_)) => {
                return Err(CliError::input(
                    "--dwell needs --noise FIT.json (the noise terms of `fogkit allan --json`)",
                ))
            }
            (_, Some(d)) if !(d.is_finite() && d > 0.0) => {
                return Err(CliError::input(format!(
                    "--dwell: expected positive seconds, found {d}"
                )))
            }
            _ => {}
        }
        Ok((setup, errors))
    }
}

/// Read the noise terms of a FIT.json; a null or absent term is 0 (named
/// in the returned notes); no usable term at all is an error.
fn read_noise(path: &Path) -> CliResult<(NoiseModel, Vec<String>)> {
    let shown = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::input(format!(
            "{shown}: cannot read FIT.json: {}",
            crate::output::io_message(&e)
        ))
    })?;
    let v: Value = serde_json::from_str(&text).map_err(|e| {
        CliError::input(format!(
            "{shown}: malformed FIT.json: line {}, column {}: {e}",
            e.line(),
            e.column()
        ))
    })?;
    let obj = v.as_object().ok_or_else(|| {
        CliError::input(format!(
            "{shown}: malformed FIT.json: expected an object of noise terms (`fogkit allan --json`)"
        ))
    })?;
    let mut values = [0.0; 5];
    let mut notes = Vec::new();
    let mut usable = 0;
    for (i, key) in TERM_KEYS.iter().enumerate() {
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
                    return Err(CliError::input(format!(
                        "{shown}: malformed FIT.json: '{key}': expected a non-negative number or null, found {x}"
                    )))
                }
            },
        }
    }
    if usable == 0 {
        let input_units = obj.keys().any(|k| k.ends_with("_input_units"));
        return Err(CliError::input(format!(
            "{shown}: no usable noise term: {} are all missing or null{}",
            TERM_KEYS.join(", "),
            if input_units {
                " (the terms are in input units: run `fogkit allan` with a known unit)"
            } else {
                ""
            }
        )));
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

/// A number for JSON: null when infinite (unbounded).
fn deg(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// Run `fogkit budget`.
pub fn run(args: Args) -> CliResult {
    let (setup, errors) = args.config()?;
    let lib = |e: fogkit::budget::BudgetError| CliError::input(e);
    let mut c: Contributions = contributions(&setup, &errors).map_err(lib)?;
    let mut notes: Vec<String> = Vec::new();
    let omega = setup.horizontal_rate_deg_h();
    let mut noise = None;
    if let (Some(path), Some(dwell)) = (&args.noise, args.dwell) {
        let (model, n) = read_noise(path)?;
        notes.extend(n);
        let sm = model.sigma_mean_deg_h(dwell).map_err(lib)?;
        c.noise = noise_sigma_deg(&setup, sm).map_err(lib)?;
        let curve = sigma_vs_dwell(&setup, &model, &dwell_grid()).map_err(lib)?;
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
        noise = Some((path.clone(), dwell, model, sm, curve, best.map(|b| b.0)));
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
    if let Some((path, dwell, model, sm, curve, best)) = &noise {
        v.insert("noise_file".into(), json!(path.display().to_string()));
        v.insert("dwell_s".into(), json!(dwell));
        v.insert("sigma_mean_deg_h".into(), json!(sm));
        let mut terms = Map::new();
        for (k, x) in TERM_KEYS.iter().zip([
            model.quantization_deg,
            model.arw_deg_sqrt_h,
            model.bias_instability_deg_h,
            model.rrw_deg_h_sqrt_h,
            model.rate_ramp_deg_h2,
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
    let v = Value::Object(v);
    let text = if args.json {
        let mut t = serde_json::to_string_pretty(&v).expect("serialises");
        t.push('\n');
        t
    } else {
        table(&v, &setup)
    };
    crate::output::print_stdout(&text)
}

/// A number in few characters (for degrees and seconds in messages).
fn short(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" {
        "0".into()
    } else {
        s.into()
    }
}

/// A heading error for the table: 6 significant digits, "unbounded".
fn cell(x: &Value) -> String {
    match x.as_f64() {
        None => "unbounded".into(),
        Some(0.0) => "0".into(),
        Some(f) if (1e-6..1e6).contains(&f.abs()) => {
            // six significant digits
            let decimals = (5 - f.abs().log10().floor() as i32).clamp(0, 12) as usize;
            format!("{f:.decimals$}")
        }
        Some(f) => format!("{f:.5e}"),
    }
}

fn table(v: &Value, setup: &Setup) -> String {
    use std::fmt::Write as _;
    let mut o = String::new();
    let method = match setup.method {
        Method::Two => "two-position (0/180)".to_string(),
        Method::Four => "four-position (0/90/180/270)".to_string(),
        Method::Multi { positions } => format!("multi-position ({positions} equally spaced)"),
    };
    let _ = writeln!(
        o,
        "error budget: {method}, heading {} deg, latitude {} deg (horizontal Earth rate {:.6} deg/h)",
        short(setup.heading_deg),
        short(setup.lat_deg),
        v["horizontal_earth_rate_deg_h"].as_f64().unwrap_or(0.0)
    );
    let e = &v["errors"];
    let c = &v["contributions_deg"];
    let num = |x: &Value| short(x.as_f64().unwrap_or(0.0));
    let noise_err = match v.get("dwell_s") {
        Some(d) => format!(
            "{} deg/h ({} s dwell)",
            format_args!("{:.4e}", v["sigma_mean_deg_h"].as_f64().unwrap_or(0.0)),
            num(d)
        ),
        None => "none".into(),
    };
    let _ = writeln!(o, "  {:<16} {:<32} heading error (deg)", "source", "error");
    for (name, err, key) in [
        ("bias", format!("{} deg/h", num(&e["bias_deg_h"])), "bias"),
        (
            "scale factor",
            format!("{} ppm", num(&e["scale_ppm"])),
            "scale_factor",
        ),
        (
            "latitude",
            format!("{} deg", num(&e["lat_deg"])),
            "latitude",
        ),
        (
            "disturbance",
            format!("{} deg/h", num(&e["disturbance_deg_h"])),
            "disturbance",
        ),
        ("noise (1 sigma)", noise_err, "noise"),
    ] {
        let _ = writeln!(o, "  {name:<16} {err:<32} {}", cell(&c[key]));
    }
    let _ = writeln!(o, "  {:<16} {:<32} {}", "RSS", "", cell(&v["rss_deg"]));
    if let Some(curve) = v.get("sigma_vs_dwell").and_then(Value::as_array) {
        let _ = writeln!(o, "heading sigma against dwell (per position):");
        let _ = writeln!(o, "  {:>10}  sigma_deg", "dwell_s");
        for p in curve {
            let _ = writeln!(
                o,
                "  {:>10.1}  {}",
                p["dwell_s"].as_f64().unwrap_or(0.0),
                cell(&p["sigma_deg"])
            );
        }
        match v["best_dwell_s"].as_f64() {
            Some(b) => {
                let _ = writeln!(
                    o,
                    "best dwell: {} s (the shortest within 5 % of the minimum sigma)",
                    short(b)
                );
            }
            None => {
                let _ = writeln!(o, "best dwell: none");
            }
        }
    }
    for n in v["notes"].as_array().into_iter().flatten() {
        let _ = writeln!(o, "note: {}", n.as_str().unwrap_or(""));
    }
    o
}
