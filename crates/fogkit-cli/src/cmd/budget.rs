//! `fogkit budget`: the north-finder error budget of eq. 2 (a thin adapter
//! over `fogkit::budget`).

use crate::error::{CliError, CliResult};
use fogkit::budget::{Errors, Method, NoiseModel, Setup};
use serde_json::Value;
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

impl Args {
    /// The validated setup and errors (everything but the FIT.json file).
    pub fn config(&self) -> CliResult<(Setup, Errors)> {
        let errors = Errors {
            bias_deg_h: self.bias_error,
            scale_ppm: self.scale_error,
            lat_deg: self.lat_error,
            disturbance_deg_h: self.disturbance,
        };
        fogkit::report::budget_setup(
            &self.method,
            self.positions,
            self.heading,
            self.lat,
            errors,
            self.noise.is_some(),
            self.dwell,
        )
        .map_err(CliError::input)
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
    fogkit::report::noise_model_from_fit(&v, &shown.to_string()).map_err(CliError::input)
}

/// Run `fogkit budget`.
pub fn run(args: Args) -> CliResult {
    let (setup, errors) = args.config()?;
    let noise = match (&args.noise, args.dwell) {
        (Some(path), Some(dwell)) => Some((path.display().to_string(), dwell, read_noise(path)?)),
        _ => None,
    };
    let v = fogkit::report::budget_json(
        &setup,
        &errors,
        noise.as_ref().map(
            |(source, dwell, (model, notes))| fogkit::report::BudgetNoise {
                source,
                dwell_s: *dwell,
                model: *model,
                notes: notes.clone(),
            },
        ),
    )
    .map_err(CliError::input)?;
    let text = if args.json {
        let mut t = serde_json::to_string_pretty(&v).expect("serialises");
        t.push('\n');
        t
    } else {
        table(&v, &setup)
    };
    crate::output::print_stdout(&text)
}

use fogkit::report::short;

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
