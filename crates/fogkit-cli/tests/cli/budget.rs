//! `fogkit budget`: the table, the JSON keys of CLI.md against hand
//! computations of eq. 2, `--noise` with a FIT.json from the simulator and
//! `allan --json`, and every bad input.

use super::common::*;
use serde_json::Value;

/// ω_ie, °/h (units.rs).
const W: f64 = 7.292_115_0e-5 * 180.0 / std::f64::consts::PI * 3600.0;

fn budget_json(d: &std::path::Path, args: &[&str]) -> Value {
    let mut v = vec!["budget", "--json"];
    v.extend(args);
    let r = ok(d, &v);
    serde_json::from_slice(&r.stdout).expect("budget --json prints JSON")
}

/// No NaN anywhere (serde_json cannot hold one; infinite values are null).
fn finite_or_null(v: &Value) {
    match v {
        Value::Number(n) => assert!(n.as_f64().is_some_and(f64::is_finite)),
        Value::Array(a) => a.iter().for_each(finite_or_null),
        Value::Object(o) => o.values().for_each(finite_or_null),
        _ => {}
    }
}

/// Two-position, φ = 60°, L = 30° (Ω = ω_ie·cos 30° = 13.025946 °/h):
/// * 100 ppm: 1e-4·cot 60° rad = 5.7735e-5 rad = 0.00330797°;
/// * δL = 0.01°: tan 30°·cot 60°·0.01 = (1/3)·0.01 = 0.00333333°;
/// * δω_d = 0.01 °/h: 0.01/(2·13.025946·sin 60°) rad = 4.4323e-4 rad
///   = 0.0253953°;
/// * bias 0.1 °/h cancels; RSS = √(sum of squares) = 0.0258258°.
#[test]
fn budget_table_two_position() {
    let d = tmp();
    let r = ok(
        d.path(),
        &[
            "budget",
            "--lat",
            "30",
            "--heading",
            "60",
            "--method",
            "two",
            "--bias-error",
            "0.1",
            "--scale-error",
            "100",
            "--lat-error",
            "0.01",
            "--disturbance",
            "0.01",
        ],
    );
    let t = r.stdout_str();
    for needle in [
        "two-position",
        "scale factor",
        "0.00330797",
        "0.00333333",
        "0.0253953",
        "RSS",
        "0.0258258",
        "cannot tell",
    ] {
        assert!(t.contains(needle), "{needle:?} in\n{t}");
    }
    let bias = t
        .lines()
        .find(|l| l.trim_start().starts_with("bias"))
        .unwrap();
    assert!(bias.trim_end().ends_with(" 0"), "{bias}");
    assert!(r.stderr.is_empty(), "{}", r.stderr);
}

#[test]
fn budget_json_keys_and_hand_computations() {
    let d = tmp();
    let args = [
        "--lat",
        "30",
        "--heading",
        "60",
        "--bias-error",
        "0.1",
        "--scale-error",
        "100",
        "--lat-error",
        "0.01",
        "--disturbance",
        "0.01",
    ];
    let mut two = args.to_vec();
    two.extend(["--method", "two"]);
    let j = budget_json(d.path(), &two);
    for k in [
        "method",
        "heading_deg",
        "lat_deg",
        "contributions_deg",
        "rss_deg",
    ] {
        assert!(j.get(k).is_some(), "key {k}");
    }
    assert_eq!(j["method"], "two");
    assert_eq!(f(&j["heading_deg"]), 60.0);
    assert_eq!(f(&j["lat_deg"]), 30.0);
    let c = &j["contributions_deg"];
    let omega = W * 30f64.to_radians().cos();
    let cot = 1.0 / 3f64.sqrt();
    assert_eq!(f(&c["bias"]), 0.0);
    assert_close(
        f(&c["scale_factor"]),
        (1e-4 * cot).to_degrees(),
        1e-12,
        "sf",
    );
    assert_close(f(&c["latitude"]), 0.01 / 3.0, 1e-12, "lat");
    assert_close(
        f(&c["disturbance"]),
        (0.01 / (2.0 * omega * 0.75f64.sqrt())).to_degrees(),
        1e-12,
        "dist",
    );
    assert_eq!(f(&c["noise"]), 0.0);
    let ss: f64 = ["bias", "scale_factor", "latitude", "disturbance", "noise"]
        .iter()
        .map(|k| f(&c[k]).powi(2))
        .sum();
    assert_close(f(&j["rss_deg"]), ss.sqrt(), 1e-12, "rss");
    assert!(j.get("sigma_vs_dwell").is_none());

    // four: bias, scale factor, latitude cancel; the disturbance at the
    // worst position, θ = 0° or 180° (|sin φ| = sin 60° > |cos φ|), is
    // sin 60°·0.01/(2Ω) rad = 3.3241e-4 rad = 0.0190465°
    let mut four = args.to_vec();
    four.extend(["--method", "four"]);
    let j = budget_json(d.path(), &four);
    let c = &j["contributions_deg"];
    assert_eq!(j["method"], "four");
    for k in ["bias", "scale_factor", "latitude", "noise"] {
        assert_eq!(f(&c[k]), 0.0, "{k}");
    }
    let dist = (0.75f64.sqrt() * 0.01 / (2.0 * omega)).to_degrees();
    assert_close(f(&c["disturbance"]), dist, 1e-12, "four dist");
    assert_close(dist, 0.019_046_5, 1e-5, "four dist by hand");
    assert_close(f(&j["rss_deg"]), dist, 1e-12, "four rss");

    // multi with 4 positions is four; with 8 the disturbance is 2/8 of
    // δω_d/Ω times max_k |sin(60° + 45°·k)| = sin 105° = 0.965926
    // (0.25·0.01/13.025946 rad·0.965926 = 1.85385e-4 rad = 0.0106218°)
    let mut m4 = args.to_vec();
    m4.extend(["--method", "multi", "--positions", "4"]);
    let j4 = budget_json(d.path(), &m4);
    assert_close(
        f(&j4["contributions_deg"]["disturbance"]),
        dist,
        1e-12,
        "multi 4",
    );
    let mut m8 = args.to_vec();
    m8.extend(["--method", "multi"]);
    let j8 = budget_json(d.path(), &m8);
    assert_eq!(j8["method"], "multi");
    assert_eq!(j8["positions"], 8);
    assert_close(
        f(&j8["contributions_deg"]["disturbance"]),
        (0.25 * 0.01 / omega * 105f64.to_radians().sin()).to_degrees(),
        1e-12,
        "multi 8",
    );
    assert_close(
        f(&j8["contributions_deg"]["disturbance"]),
        0.010_621_8,
        1e-5,
        "multi 8 by hand",
    );
}

/// At heading 0° or 180° the two-position errors are unbounded: null in
/// JSON with a note, "unbounded" in the table, never NaN.
#[test]
fn budget_singular_heading() {
    let d = tmp();
    for h in ["0", "180"] {
        let a = [
            "--lat",
            "45",
            "--heading",
            h,
            "--method",
            "two",
            "--scale-error",
            "10",
        ];
        let j = budget_json(d.path(), &a);
        finite_or_null(&j);
        assert!(j["contributions_deg"]["scale_factor"].is_null());
        assert_eq!(f(&j["contributions_deg"]["latitude"]), 0.0);
        assert!(j["rss_deg"].is_null());
        assert!(j["notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("unbounded")));
        let mut t = vec!["budget"];
        t.extend(a);
        let text = ok(d.path(), &t).stdout_str();
        let row = text
            .lines()
            .find(|l| l.trim_start().starts_with("scale factor"))
            .unwrap();
        assert!(row.contains("unbounded"), "{row}");
        assert!(!text.to_lowercase().contains("nan"), "{text}");
    }
}

/// `simulate | allan --json` → `budget --noise`: the noise row is the
/// four-position σ of the fitted ARW at the dwell, N·√(1 h/T)/(√2·Ω).
#[test]
fn budget_noise_from_simulated_fit() {
    let d = tmp();
    let rec = ok(
        d.path(),
        &[
            "simulate",
            "-q",
            "-o",
            "-",
            "--duration",
            "1200",
            "--sample-rate",
            "10",
            "--arw",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "5",
        ],
    )
    .stdout;
    let r = run_stdin(
        d.path(),
        &[
            "allan",
            "-",
            "--scale",
            "34000",
            "--json",
            "fit.json",
            "-o",
            "curve.csv",
        ],
        &rec,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let fit = json(&d.path().join("fit.json"));
    let n = f(&fit["arw_deg_sqrt_h"]);
    assert!((n - 0.05).abs() < 0.01, "fitted ARW {n}");
    let j = budget_json(
        d.path(),
        &[
            "--lat",
            "30",
            "--heading",
            "10",
            "--noise",
            "fit.json",
            "--dwell",
            "60",
        ],
    );
    finite_or_null(&j);
    let omega = W * 30f64.to_radians().cos();
    let terms = &j["noise_terms"];
    let sm = (3.0 * f(&terms["quantization_deg"]).powi(2) * 60f64.powi(2)
        + n * n * 60.0
        + 2.0 * 2f64.ln() / std::f64::consts::PI * f(&terms["bias_instability_deg_h"]).powi(2)
        + f(&terms["rrw_deg_h_sqrt_h"]).powi(2) / 60.0 / 3.0
        + f(&terms["rate_ramp_deg_h2"]).powi(2) / 3600.0 / 2.0)
        .sqrt();
    assert_eq!(f(&terms["arw_deg_sqrt_h"]), n);
    assert_close(f(&j["sigma_mean_deg_h"]), sm, 1e-9, "sigma_mean");
    let noise = (sm / (2f64.sqrt() * omega)).to_degrees();
    assert_close(
        f(&j["contributions_deg"]["noise"]),
        noise,
        1e-9,
        "noise row",
    );
    assert_close(f(&j["rss_deg"]), noise, 1e-12, "rss = noise");
    let curve = j["sigma_vs_dwell"].as_array().unwrap();
    assert_eq!(curve.len(), 21);
    assert_eq!(f(&curve[0]["dwell_s"]), 30.0);
    assert_eq!(f(&curve[20]["dwell_s"]), 3600.0);
    for w in curve.windows(2) {
        assert!(f(&w[1]["dwell_s"]) > f(&w[0]["dwell_s"]));
        assert!(f(&w[1]["sigma_deg"]) > 0.0);
    }
    // the best dwell is on the list, within 5 % of the smallest σ, and the
    // dwell before it is not
    let best = f(&j["best_dwell_s"]);
    let i = curve.iter().position(|p| f(&p["dwell_s"]) == best).unwrap();
    let min = curve
        .iter()
        .map(|p| f(&p["sigma_deg"]))
        .fold(f64::INFINITY, f64::min);
    assert!(f(&curve[i]["sigma_deg"]) <= 1.05 * min);
    assert!(i == 0 || f(&curve[i - 1]["sigma_deg"]) > 1.05 * min);
    // the missing terms are named in notes
    let notes: Vec<&str> = j["notes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert!(
        notes
            .iter()
            .any(|n| n.contains("taken as 0") && n.contains("fit.json")),
        "{notes:?}"
    );
    // the table shows the dwell list and the best dwell
    let t = ok(
        d.path(),
        &[
            "budget", "--lat", "30", "--noise", "fit.json", "--dwell", "60",
        ],
    )
    .stdout_str();
    assert!(t.contains("best dwell:"), "{t}");
    assert!(t.contains("3600.0"), "{t}");
    assert!(t.contains("noise (1 sigma)"), "{t}");
}

#[test]
fn budget_bad_inputs() {
    let d = tmp();
    let p = d.path();
    write(p, "fit_ok.json", r#"{"arw_deg_sqrt_h": 0.05}"#);
    write(p, "broken.json", "{\"arw_deg_sqrt_h\": 0.05,");
    write(p, "array.json", "[1, 2]");
    write(
        p,
        "nulls.json",
        r#"{"arw_deg_sqrt_h": null, "bias_instability_deg_h": null, "unsupported": {}}"#,
    );
    write(p, "negative.json", r#"{"arw_deg_sqrt_h": -0.05}"#);
    write(p, "text.json", r#"{"arw_deg_sqrt_h": "0.05"}"#);
    let cases: &[(&[&str], &[&str])] = &[
        (&["--lat", "89.5"], &["--lat", "89"]),
        (&["--lat", "-90"], &["--lat"]),
        (&["--lat", "nan"], &["--lat"]),
        (&["--lat", "30", "--method", "six"], &["--method", "six"]),
        (&["--lat", "30", "--heading", "nan"], &["--heading"]),
        (&["--lat", "30", "--heading", "inf"], &["--heading"]),
        (&["--lat", "30", "--heading", "-inf"], &["--heading"]),
        (&["--lat", "30", "--bias-error", "-0.1"], &["--bias-error"]),
        (&["--lat", "30", "--scale-error", "-5"], &["--scale-error"]),
        (&["--lat", "30", "--lat-error", "-0.01"], &["--lat-error"]),
        (&["--lat", "30", "--disturbance", "-1"], &["--disturbance"]),
        (&["--lat", "30", "--scale-error", "inf"], &["--scale-error"]),
        (
            &["--lat", "30", "--method", "multi", "--positions", "2"],
            &["--positions", "3"],
        ),
        (&["--lat", "30", "--noise", "fit_ok.json"], &["--dwell"]),
        (&["--lat", "30", "--dwell", "60"], &["--noise"]),
        (
            &["--lat", "30", "--noise", "fit_ok.json", "--dwell", "0"],
            &["--dwell"],
        ),
        (
            &["--lat", "30", "--noise", "fit_ok.json", "--dwell", "-60"],
            &["--dwell"],
        ),
        (
            &["--lat", "30", "--noise", "missing.json", "--dwell", "60"],
            &["missing.json", "cannot read"],
        ),
        (
            &["--lat", "30", "--noise", "broken.json", "--dwell", "60"],
            &["broken.json", "malformed"],
        ),
        (
            &["--lat", "30", "--noise", "array.json", "--dwell", "60"],
            &["array.json", "malformed"],
        ),
        (
            &["--lat", "30", "--noise", "nulls.json", "--dwell", "60"],
            &["nulls.json", "no usable noise term"],
        ),
        (
            &["--lat", "30", "--noise", "negative.json", "--dwell", "60"],
            &["negative.json", "arw_deg_sqrt_h"],
        ),
        (
            &["--lat", "30", "--noise", "text.json", "--dwell", "60"],
            &["text.json", "arw_deg_sqrt_h"],
        ),
    ];
    for (args, needles) in cases {
        let mut v = vec!["budget"];
        v.extend(*args);
        bad(p, &v, needles);
        v.push("--json");
        bad(p, &v, needles);
    }
    // and a good one with the same files
    ok(
        p,
        &[
            "budget",
            "--lat",
            "30",
            "--noise",
            "fit_ok.json",
            "--dwell",
            "60",
        ],
    );
}

#[test]
fn budget_help_shows_examples() {
    let d = tmp();
    let t = ok(d.path(), &["budget", "--help"]).stdout_str();
    assert!(t.contains("Examples:"));
    assert!(t
        .split("Examples:")
        .nth(1)
        .unwrap()
        .lines()
        .any(|l| l.trim_start().starts_with("fogkit budget")));
}
