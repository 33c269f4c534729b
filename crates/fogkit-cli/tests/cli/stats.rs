//! `fogkit stats` (CLI.md "fogkit stats"): mean, unbiased variance, min,
//! max and GJB bias stability per window, in input units and °/h, against
//! values computed here; the JSON keys, the text table and its units, and
//! windows the record cannot hold.

use super::common::*;
use serde_json::Value;
use std::path::Path;

/// LSB → °/h for the paper's scale factor 34000 LSB/(°/s).
const LSB_DEG_H: f64 = 3600.0 / 34000.0;

/// GJB-style bias stability: std (n − 1) of the means of consecutive,
/// non-overlapping windows of `w` samples; the partial last window dropped.
fn gjb(x: &[f64], w: usize) -> Option<f64> {
    let means: Vec<f64> = x.chunks_exact(w).map(mean).collect();
    (means.len() >= 2).then(|| var(&means).sqrt())
}

fn stats_json(d: &Path, args: &[&str]) -> Value {
    let mut v = vec!["stats"];
    v.extend(args);
    v.push("--json");
    let r = ok(d, &v);
    let text = r.stdout_str();
    assert!(!text.to_lowercase().contains("nan"), "no NaN: {text}");
    serde_json::from_str(&text).expect("stats --json is JSON")
}

/// A record of 2345 samples at 10 Hz: 23 whole 10 s windows (45 samples
/// left over) and 2 whole 100 s windows (345 left over).
fn record(d: &Path) -> Vec<f64> {
    let x = signal(2345, 21, &[100, 1700]);
    write_t_rate_csv(d, "rec.csv", &x, 10.0);
    x
}

#[test]
fn figures_match_reference_in_input_units_and_deg_h() {
    let d = tmp();
    let x = record(d.path());
    let j = stats_json(
        d.path(),
        &["rec.csv", "--window", "10,100", "--scale", "34000"],
    );
    assert_eq!(j["samples"], 2345);
    assert_eq!(f(&j["sample_rate_hz"]), 10.0);
    assert_close(f(&j["mean"]), mean(&x), 1e-12, "mean");
    assert_close(f(&j["variance"]), var(&x), 1e-10, "unbiased variance");
    assert_close(f(&j["std"]), var(&x).sqrt(), 1e-10, "std");
    assert_eq!(f(&j["min"]), min(&x), "min");
    assert_eq!(f(&j["max"]), max(&x), "max");
    assert_close(f(&j["mean_deg_h"]), mean(&x) * LSB_DEG_H, 1e-12, "mean °/h");
    assert_close(
        f(&j["std_deg_h"]),
        var(&x).sqrt() * LSB_DEG_H,
        1e-10,
        "std °/h",
    );
    let w = j["bias_stability"].as_array().expect("an array of windows");
    assert_eq!(w.len(), 2);
    for (e, (secs, n, windows)) in w.iter().zip([(10.0, 100, 23), (100.0, 1000, 2)]) {
        assert_eq!(f(&e["window_s"]), secs);
        assert_eq!(e["windows"], windows, "{secs} s: whole windows");
        let want = gjb(&x, n).expect("two windows");
        assert_close(f(&e["bias_stability"]), want, 1e-10, "bias stability");
        assert_close(
            f(&e["bias_stability_deg_h"]),
            want * LSB_DEG_H,
            1e-10,
            "bias stability °/h",
        );
        assert!(e["unsupported"].is_null());
    }
    // the partial window really is dropped: with it, the figure differs
    let with_partial: Vec<f64> = x.chunks(100).map(mean).collect();
    assert!((var(&with_partial).sqrt() - f(&w[0]["bias_stability"])).abs() > 1e-9);
}

#[test]
fn default_windows_are_10_and_100_s() {
    let d = tmp();
    record(d.path());
    let a = ok(d.path(), &["stats", "rec.csv", "--json"]);
    let b = ok(
        d.path(),
        &["stats", "rec.csv", "--window", "10,100", "--json"],
    );
    assert_eq!(a.stdout, b.stdout);
    let j: Value = serde_json::from_str(&a.stdout_str()).expect("JSON");
    let secs: Vec<f64> = j["bias_stability"]
        .as_array()
        .expect("array")
        .iter()
        .map(|e| f(&e["window_s"]))
        .collect();
    assert_eq!(secs, [10.0, 100.0]);
}

/// A physical unit converts to °/h: deg/s × 3600, rad/s × 3600·180/π,
/// deg/h × 1; without a unit (LSB, no --scale) the °/h figures are null.
#[test]
fn units_convert_to_deg_h() {
    let d = tmp();
    let x = record(d.path());
    for (unit, k) in [
        ("deg/s", 3600.0),
        ("deg/h", 1.0),
        ("rad/s", 3600.0 * 180.0 / std::f64::consts::PI),
    ] {
        let j = stats_json(d.path(), &["rec.csv", "--unit", unit, "--window", "10"]);
        assert_close(f(&j["mean"]), mean(&x), 1e-12, "mean in input units");
        assert_close(f(&j["mean_deg_h"]), mean(&x) * k, 1e-12, unit);
        assert_close(f(&j["std_deg_h"]), var(&x).sqrt() * k, 1e-10, unit);
        let bs = gjb(&x, 100).expect("windows");
        assert_close(
            f(&j["bias_stability"][0]["bias_stability_deg_h"]),
            bs * k,
            1e-10,
            unit,
        );
    }
    let j = stats_json(d.path(), &["rec.csv"]);
    assert!(j["mean_deg_h"].is_null(), "LSB without --scale: no °/h");
    assert!(j["std_deg_h"].is_null());
    for e in j["bias_stability"].as_array().expect("array") {
        assert!(e["bias_stability"].is_number(), "input units still given");
        assert!(e["bias_stability_deg_h"].is_null());
    }
}

/// The table names the units: LSB (and deg/h with --scale), deg/s, the
/// variance in unit², and prints the same numbers as the JSON.
#[test]
fn text_output_mentions_the_units() {
    let d = tmp();
    let x = record(d.path());
    let t = ok(d.path(), &["stats", "rec.csv", "--scale", "34000"]).stdout_str();
    assert!(t.contains("rec.csv"), "{t}");
    assert!(t.contains("2345"), "sample count: {t}");
    let line = |key: &str| {
        t.lines()
            .find(|l| l.trim_start().starts_with(key))
            .unwrap_or_else(|| panic!("no {key:?} line in {t}"))
            .to_string()
    };
    let m = line("mean");
    assert!(m.contains("LSB") && m.contains("deg/h"), "{m}");
    assert!(m.contains(&format!("{:.6}", mean(&x))), "{m}");
    assert!(m.contains(&format!("{:.6}", mean(&x) * LSB_DEG_H)), "{m}");
    let v = line("variance");
    assert!(v.contains("LSB^2") && v.contains("unbiased"), "{v}");
    assert!(v.contains(&format!("{:.6}", var(&x))), "{v}");
    let mm = line("min, max");
    assert!(mm.contains(&format!("{:.6}", min(&x))), "{mm}");
    assert!(mm.contains(&format!("{:.6}", max(&x))), "{mm}");
    for (secs, n) in [("10", 100), ("100", 1000)] {
        let b = line(&format!("bias stability ({secs} s"));
        let bs = gjb(&x, n).expect("windows");
        assert!(b.contains(&format!("{bs:.6}")) && b.contains("LSB"), "{b}");
        assert!(
            b.contains(&format!("{:.6}", bs * LSB_DEG_H)) && b.contains("deg/h"),
            "{b}"
        );
    }
    let t = ok(d.path(), &["stats", "rec.csv", "--unit", "deg/s"]).stdout_str();
    assert!(t.contains("deg/s") && t.contains("deg/h"), "{t}");
    assert!(!t.contains("LSB"), "{t}");
    let t = ok(d.path(), &["stats", "rec.csv"]).stdout_str();
    assert!(t.contains("LSB") && !t.contains("deg/h"), "{t}");
}

/// A window longer than half the record (fewer than two whole windows)
/// reports n/a with a reason, in the table and in the JSON (null, never
/// NaN); exactly half still gives a figure.
#[test]
fn window_longer_than_half_the_record_is_na_with_a_reason() {
    let d = tmp();
    let x = signal(6000, 4, &[]);
    write_t_rate_csv(d.path(), "rec.csv", &x, 10.0); // 600 s
    let j = stats_json(
        d.path(),
        &["rec.csv", "--window", "300,301,1000", "--scale", "34000"],
    );
    let w = j["bias_stability"].as_array().expect("array");
    assert_close(
        f(&w[0]["bias_stability"]),
        gjb(&x, 3000).expect("two windows"),
        1e-10,
        "300 s: two windows",
    );
    for e in &w[1..] {
        assert!(e["bias_stability"].is_null(), "{e}");
        assert!(e["bias_stability_deg_h"].is_null(), "{e}");
        let r = e["unsupported"].as_str().expect("a reason");
        assert!(r.contains("two"), "reason {r:?}");
    }
    let t = ok(
        d.path(),
        &[
            "stats",
            "rec.csv",
            "--window",
            "300,301,1000",
            "--scale",
            "34000",
        ],
    )
    .stdout_str();
    assert!(!t.to_lowercase().contains("nan"), "{t}");
    for secs in ["301", "1000"] {
        let l = t
            .lines()
            .find(|l| l.contains(&format!("({secs} s means)")))
            .unwrap_or_else(|| panic!("no {secs} s line: {t}"));
        assert!(l.contains("n/a") && l.contains("fewer than two"), "{l}");
    }
    let l = t
        .lines()
        .find(|l| l.contains("(300 s means)"))
        .expect("300 s line");
    assert!(!l.contains("n/a"), "{l}");
}

/// Without a sample rate the summary is still given; bias stability is n/a
/// with a reason.
#[test]
fn no_sample_rate_bias_stability_na() {
    let d = tmp();
    let x = signal(500, 8, &[]);
    write_rate_csv(d.path(), "r.csv", &x);
    let j = stats_json(d.path(), &["r.csv"]);
    assert_close(f(&j["mean"]), mean(&x), 1e-12, "mean");
    for e in j["bias_stability"].as_array().expect("array") {
        assert!(e["bias_stability"].is_null());
        assert!(e["unsupported"]
            .as_str()
            .is_some_and(|r| r.contains("sample rate")));
    }
    let t = ok(d.path(), &["stats", "r.csv"]).stdout_str();
    assert!(t.contains("n/a") && t.contains("sample rate"), "{t}");
    // --sample-rate gives it
    let j = stats_json(
        d.path(),
        &["r.csv", "--sample-rate", "10", "--window", "10"],
    );
    assert_close(
        f(&j["bias_stability"][0]["bias_stability"]),
        gjb(&x, 100).expect("windows"),
        1e-10,
        "bias stability with --sample-rate",
    );
}

/// Standard input and a binary record give the same figures as the file.
#[test]
fn stdin_and_binary_input() {
    let d = tmp();
    let x = record(d.path());
    let text = std::fs::read(d.path().join("rec.csv")).expect("rec.csv");
    let r = run_stdin(d.path(), &["stats", "-", "--json"], &text);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let a: Value = serde_json::from_str(&r.stdout_str()).expect("JSON");
    let bytes: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
    write(d.path(), "rec.f64", &bytes);
    let b = stats_json(
        d.path(),
        &["rec.f64", "--format", "f64le", "--sample-rate", "10"],
    );
    let c = stats_json(d.path(), &["rec.csv"]);
    for k in ["mean", "variance", "min", "max", "bias_stability"] {
        assert_eq!(a[k], c[k], "stdin {k}");
        assert_eq!(b[k], c[k], "f64le {k}");
    }
}

/// CLI.md: mean, variance, min and max too are given in °/h when the unit
/// is known (only the mean, std and bias stability are).
#[test]
fn min_max_variance_in_deg_h_when_the_unit_is_known() {
    let d = tmp();
    let x = record(d.path());
    let j = stats_json(d.path(), &["rec.csv", "--scale", "34000"]);
    // key names proposed here; CLI.md fixes only that the figures exist
    assert_close(f(&j["min_deg_h"]), min(&x) * LSB_DEG_H, 1e-12, "min °/h");
    assert_close(f(&j["max_deg_h"]), max(&x) * LSB_DEG_H, 1e-12, "max °/h");
    assert_close(
        f(&j["variance_deg_h2"]),
        var(&x) * LSB_DEG_H * LSB_DEG_H,
        1e-10,
        "variance (°/h)²",
    );
    let t = ok(d.path(), &["stats", "rec.csv", "--scale", "34000"]).stdout_str();
    for key in ["variance", "min, max"] {
        let l = t
            .lines()
            .find(|l| l.trim_start().starts_with(key))
            .expect("line");
        assert!(l.contains("deg/h"), "{l}");
    }
}

#[test]
fn bad_window() {
    let d = tmp();
    record(d.path());
    for w in ["0", "10,0", "inf", "nan"] {
        bad(
            d.path(),
            &["stats", "rec.csv", "--window", w],
            &["--window"],
        );
    }
    bad(
        d.path(),
        &["stats", "rec.csv", "--window=-5"],
        &["--window", "-5"],
    );
}

#[test]
fn bad_input_file() {
    let d = tmp();
    write(d.path(), "empty.csv", "");
    bad(d.path(), &["stats", "empty.csv"], &["empty.csv"]);
    bad(d.path(), &["stats", "nope.csv"], &["nope.csv"]);
    write(d.path(), "x.csv", "rate\n1\n2\nabc\n");
    bad(d.path(), &["stats", "x.csv"], &["x.csv:4", "abc"]);
}

/// A 1 s gap in a 100 Hz time column: the sample rate is 100 Hz (the
/// nominal interval, not the record average), so the 10 s windows hold
/// 1000 samples; the gap is reported.
#[test]
fn a_gap_in_the_time_column_keeps_the_sample_rate() {
    let d = tmp();
    let mut s = String::from("t,rate\n");
    let mut x = Vec::new();
    for i in (0..3000).filter(|i| !(1000..1100).contains(i)) {
        s.push_str(&format!("{},{}\n", num(i as f64 / 100.0), i % 13));
        x.push((i % 13) as f64);
    }
    write(d.path(), "gap.csv", s);
    let j = stats_json(d.path(), &["gap.csv", "--window", "10"]);
    assert_eq!(j["sample_rate_hz"], 100.0);
    assert_eq!(j["bias_stability"][0]["windows"], 2);
    assert_close(
        f(&j["bias_stability"][0]["bias_stability"]),
        gjb(&x, 1000).unwrap(),
        1e-9,
        "10 s windows of 1000 samples",
    );
    assert_eq!(j["input_report"]["gaps"], 1);
    assert_eq!(j["input_report"]["first_gap_line"], 1002);
}

/// Run `fogkit ARGS` in `dir` under a virtual-memory limit (`ulimit -v`,
/// KiB).
#[cfg(target_os = "linux")]
fn run_limited(dir: &Path, limit_kib: u64, args: &[&str]) -> Run {
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {limit_kib} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_fogkit"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("sh runs");
    Run {
        code: out.status.code(),
        stdout: out.stdout,
        stderr: String::from_utf8(out.stderr).expect("UTF-8 stderr"),
    }
}

/// Issue 7 item 6: `stats` holds no whole-record buffer, so a record
/// larger than the memory limit is summarised (it once aborted with exit
/// 134): 12.6·10⁶ samples (100 MB) under a 70 MB limit.
#[cfg(target_os = "linux")]
#[test]
fn stats_streams_a_record_larger_than_the_memory_limit() {
    let d = tmp();
    let f = std::fs::File::create(d.path().join("z.f64")).unwrap();
    f.set_len(100_000_000).unwrap(); // sparse: zeros
    drop(f);
    let r = run_limited(
        d.path(),
        70_000,
        &[
            "stats",
            "z.f64",
            "--format",
            "f64le",
            "--sample-rate",
            "1000",
            "--json",
        ],
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let j: Value = serde_json::from_str(&r.stdout_str()).expect("JSON");
    assert_eq!(j["samples"], 12_500_000);
    assert_eq!(j["mean"], 0.0);
    assert_eq!(j["bias_stability"][0]["windows"], 1250);
    assert_eq!(j["bias_stability"][0]["bias_stability"], 0.0);
}

/// The streamed figures are the whole-buffer ones: the bias stability of
/// every window bit for bit (`fogkit::stats::bias_stability` on the whole
/// record), mean and variance within 1e-12, for text with a time column,
/// binary and standard input, over several read chunks (65 536 samples
/// each).
#[test]
fn streamed_stats_equal_the_whole_buffer_computation() {
    let d = tmp();
    let x = signal(200_003, 5, &[10, 70_000, 150_000]);
    write_t_rate_csv(d.path(), "big.csv", &x, 100.0);
    let bytes: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
    write(d.path(), "big.f64", &bytes);
    let whole = fogkit::stats::Summary::of(&x);
    let text = std::fs::read(d.path().join("big.csv")).unwrap();
    let w = ["--window", "1,10,99.99", "--json"];
    let runs = [
        run_stdin(d.path(), &["stats", "-", w[0], w[1], w[2]], &text),
        run(d.path(), &["stats", "big.csv", w[0], w[1], w[2]]),
        run(
            d.path(),
            &[
                "stats",
                "big.f64",
                "--format",
                "f64le",
                "--sample-rate",
                "100",
                w[0],
                w[1],
                w[2],
            ],
        ),
    ];
    for r in runs {
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        let out = r.stdout_str();
        let j: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(j["samples"], 200_003);
        assert_close(f(&j["mean"]), whole.mean(), 1e-12, "mean");
        assert_close(f(&j["variance"]), whole.variance(), 1e-12, "variance");
        assert_eq!((f(&j["min"]), f(&j["max"])), (whole.min(), whole.max()));
        // the figures as printed, parsed with Rust's exact parser
        let printed: Vec<f64> = out
            .lines()
            .filter_map(|l| l.trim().strip_prefix("\"bias_stability\": "))
            .filter(|v| !v.starts_with('['))
            .map(|v| v.trim_end_matches(',').parse().expect("a number"))
            .collect();
        assert_eq!(printed.len(), 3, "{out}");
        for (i, n) in [100usize, 1000, 9999].into_iter().enumerate() {
            let want = fogkit::stats::bias_stability(&x, n).unwrap();
            assert_eq!(printed[i].to_bits(), want.to_bits(), "window {n}");
            assert_eq!(j["bias_stability"][i]["windows"], 200_003 / n);
        }
    }
}

/// With a time column the sample rate is final only at the end of the
/// input; where it changes a window's length after the first chunk (here
/// 10.5 samples at exactly 100 Hz over the first chunk, 10.49999 over the
/// whole record), a file is read again for those windows, and standard
/// input says so instead of giving a figure for the wrong window.
#[test]
fn a_window_length_settled_only_at_the_end_is_right() {
    let d = tmp();
    let n = 100_000;
    let mut s = String::from("t,rate\n");
    let mut x = Vec::new();
    let mut t = 0.0f64;
    for i in 0..n {
        s.push_str(&format!("{},{}\n", num(t), i % 17));
        x.push((i % 17) as f64);
        t = if i < 70_000 {
            (i + 1) as f64 / 100.0
        } else {
            700.0 + (i + 1 - 70_000) as f64 * 0.010001
        };
    }
    write(d.path(), "late.csv", &s);
    let j = stats_json(d.path(), &["late.csv", "--window", "0.105,10"]);
    let fs = f(&j["sample_rate_hz"]);
    assert!(fs < 100.0 && fs > 99.99, "{fs}");
    assert_eq!((0.105 * fs).round(), 10.0);
    assert_eq!(j["bias_stability"][0]["windows"], n / 10);
    assert_close(
        f(&j["bias_stability"][0]["bias_stability"]),
        gjb(&x, 10).unwrap(),
        1e-12,
        "10-sample windows",
    );
    let r = run_stdin(
        d.path(),
        &["stats", "-", "--window", "0.105,10", "--json"],
        s.as_bytes(),
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let j: Value = serde_json::from_str(&r.stdout_str()).unwrap();
    assert!(j["bias_stability"][0]["bias_stability"].is_null());
    assert!(
        j["bias_stability"][0]["unsupported"]
            .as_str()
            .unwrap()
            .contains("--sample-rate"),
        "{j}"
    );
    assert_close(
        f(&j["bias_stability"][1]["bias_stability"]),
        gjb(&x, (10.0 * fs).round() as usize).unwrap(),
        1e-12,
        "10 s windows",
    );
}
