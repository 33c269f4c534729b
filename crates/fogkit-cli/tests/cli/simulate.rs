//! `fogkit simulate`: columns, ground truth, reproducibility, the paper
//! preset, and what each physical flag changes (CLI.md "fogkit simulate").

use super::common::*;
use std::fs;
use std::path::Path;

/// Simulate with `args` into `out.csv` and `truth.csv` in `d`.
/// Without a preset in `args`, the `ideal` one (the Earth rate alone), so
/// that each test sees what its flags add.
fn sim(d: &Path, args: &[&str]) -> (Csv, Csv) {
    let mut v = vec!["simulate", "-o", "out.csv", "--truth", "truth.csv"];
    if !args.contains(&"--preset") {
        v.extend(["--preset", "ideal"]);
    }
    v.extend(args);
    ok(d, &v);
    (
        Csv::read(&d.join("out.csv")),
        Csv::read(&d.join("truth.csv")),
    )
}

/// ω_ie, °/h (WGS-84: 7.292115e-5 rad/s).
const EARTH_DEG_H: f64 = 7.292115e-5 * 180.0 / std::f64::consts::PI * 3600.0;

#[test]
fn columns_t_rate_and_truth() {
    let d = tmp();
    let (o, t) = sim(d.path(), &["--duration", "2", "--sample-rate", "10"]);
    assert_eq!(o.header, ["t", "rate"]);
    assert_eq!(o.len(), 20);
    assert_eq!(
        t.header,
        ["t", "true_rate", "bias", "trend", "noise", "spike"]
    );
    assert_eq!(t.len(), 20);
    for (i, v) in o.col("t").iter().enumerate() {
        assert_close(*v, i as f64 / 10.0, 1e-12, "t = i / fs");
    }
    assert_eq!(o.col("t"), t.col("t"));
    // a clean gyro at 30.25° N, axis north: D·ω_ie·cos L
    let want = 34000.0 / 3600.0 * EARTH_DEG_H * 30.25f64.to_radians().cos();
    for v in o.col("rate") {
        assert_close(v, want, 1e-6, "Earth rate in LSB");
    }
}

#[test]
fn rate_is_the_sum_of_the_truth_columns() {
    let d = tmp();
    for extra in [&[][..], &["--no-quantize"][..]] {
        let mut args = vec!["--preset", "paper", "--duration", "20", "--seed", "3"];
        args.extend(extra);
        let (o, t) = sim(d.path(), &args);
        let rate = o.col("rate");
        let parts: Vec<Vec<f64>> = ["true_rate", "bias", "trend", "noise", "spike"]
            .iter()
            .map(|c| t.col(c))
            .collect();
        for (i, r) in rate.iter().enumerate() {
            let s: f64 = parts.iter().map(|p| p[i]).sum();
            assert!(
                (r - s).abs() <= 1e-9,
                "{extra:?} row {i}: rate {r} vs sum of truth {s}"
            );
        }
        let integral = rate.iter().all(|r| r.fract() == 0.0);
        assert_eq!(
            integral,
            extra.is_empty(),
            "{extra:?}: quantised to whole LSB"
        );
    }
}

#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    let d = tmp();
    let go = |seed: &str, out: &str, truth: &str| {
        ok(
            d.path(),
            &[
                "simulate",
                "--preset",
                "paper",
                "--duration",
                "5",
                "--seed",
                seed,
                "-o",
                out,
                "--truth",
                truth,
            ],
        );
        (
            fs::read(d.path().join(out)).unwrap(),
            fs::read(d.path().join(truth)).unwrap(),
        )
    };
    let a = go("7", "a.csv", "ta.csv");
    let b = go("7", "b.csv", "tb.csv");
    let c = go("8", "c.csv", "tc.csv");
    assert_eq!(a.0, b.0, "same seed: byte-identical output");
    assert_eq!(a.1, b.1, "same seed: byte-identical truth");
    assert_ne!(a.0, c.0, "another seed: another output");
    assert_ne!(a.1, c.1, "another seed: another truth");
    // standard output carries the same bytes as the file
    let s = ok(
        d.path(),
        &[
            "simulate",
            "--preset",
            "paper",
            "--duration",
            "5",
            "--seed",
            "7",
        ],
    );
    assert_eq!(s.stdout, a.0, "stdout is the default output");
}

#[test]
fn preset_paper_is_9000_samples_at_100_hz_near_236_lsb() {
    let d = tmp();
    let (o, t) = sim(d.path(), &["--preset", "paper"]);
    assert_eq!(o.len(), 9000);
    assert_eq!(
        o.header,
        ["t", "rate", "temp"],
        "the paper's record has drift"
    );
    let tt = o.col("t");
    assert_eq!(tt[0], 0.0);
    assert_close(tt[1], 0.01, 1e-12, "100 Hz");
    assert_close(tt[8999], 89.99, 1e-9, "90 s");
    let m = mean(&o.col("rate"));
    assert!(
        (m - 236.25).abs() < 3.0,
        "mean {m} near the paper's 236.26 LSB"
    );
    assert!(
        t.col("spike").iter().any(|s| *s != 0.0),
        "the paper's record has spikes"
    );
    assert!(t.col("trend").iter().any(|s| *s != 0.0), "and drift");
}

#[test]
fn drift_adds_temp_and_a_trend_with_the_given_slope() {
    let d = tmp();
    let (o, t) = sim(
        d.path(),
        &[
            "--duration",
            "20",
            "--sample-rate",
            "10",
            "--drift",
            "20",
            "--drift-period",
            "20",
        ],
    );
    assert_eq!(o.header, ["t", "rate", "temp"]);
    let trend = t.col("trend");
    let temp = o.col("temp");
    // 20 (°/h)/h for half a period (10 s), LSB = °/h · D/3600
    let per_s = 20.0 / 3600.0 * 34000.0 / 3600.0;
    assert_close(trend[50] - trend[0], 5.0 * per_s, 1e-6, "rising slope");
    assert_close(trend[150] - trend[100], -5.0 * per_s, 1e-6, "falling slope");
    assert!(
        temp[100] > temp[0] && temp[100] > temp[199],
        "temperature cycle"
    );
    // without drift there is no temp column and no trend
    let (o, t) = sim(d.path(), &["--duration", "2", "--sample-rate", "10"]);
    assert_eq!(o.header, ["t", "rate"]);
    assert!(t.col("trend").iter().all(|v| *v == 0.0));
}

#[test]
fn positions_add_a_pos_column_and_turn_the_axis() {
    let d = tmp();
    let (o, t) = sim(
        d.path(),
        &[
            "--sample-rate",
            "10",
            "--positions",
            "0,90,180,270",
            "--dwell",
            "1",
            "--turn",
            "0.5",
        ],
    );
    assert_eq!(o.header, ["t", "rate", "pos"]);
    // duration: 4 dwells and 3 turns
    assert_eq!(o.len(), 55);
    let pos = o.text("pos");
    let tr = t.col("true_rate");
    let r0 = tr[0];
    assert!(r0 > 100.0, "axis north at position 0: {r0}");
    let at = |p: &str| -> Vec<usize> { (0..pos.len()).filter(|&i| pos[i] == p).collect() };
    for (p, want) in [("0", r0), ("90", 0.0), ("180", -r0), ("270", 0.0)] {
        let idx = at(p);
        assert_eq!(idx.len(), 10, "dwell of 1 s at position {p}");
        for i in idx {
            assert!(
                (tr[i] - want).abs() < 1e-6,
                "position {p}: {} vs {want}",
                tr[i]
            );
        }
    }
    assert_eq!(
        pos.iter().filter(|p| p.is_empty()).count(),
        15,
        "empty while turning"
    );
}

#[test]
fn heading_180_flips_the_true_rate() {
    let d = tmp();
    let base = ["--duration", "1", "--sample-rate", "20", "--seed", "4"];
    let (_, t0) = sim(d.path(), &base);
    let (_, t180) = sim(d.path(), &[&base[..], &["--heading", "180"]].concat());
    let (_, t90) = sim(d.path(), &[&base[..], &["--heading", "90"]].concat());
    for i in 0..20 {
        let a = t0.col("true_rate")[i];
        assert_close(t180.col("true_rate")[i], -a, 1e-9, "heading 180");
        assert!(t90.col("true_rate")[i].abs() < 1e-9, "heading 90: east");
    }
    // negative headings are values, not flags
    let (_, tm) = sim(d.path(), &[&base[..], &["--heading", "-180"]].concat());
    assert_close(
        tm.col("true_rate")[0],
        -t0.col("true_rate")[0],
        1e-9,
        "heading -180",
    );
}

#[test]
fn latitude_and_scale_scale_the_true_rate() {
    let d = tmp();
    let base = ["--duration", "1", "--sample-rate", "10"];
    let (_, t0) = sim(d.path(), &[&base[..], &["--lat", "0"]].concat());
    let (_, t60) = sim(d.path(), &[&base[..], &["--lat", "60"]].concat());
    let (_, ts60) = sim(d.path(), &[&base[..], &["--lat=-60"]].concat());
    let (_, tsc) = sim(
        d.path(),
        &[&base[..], &["--lat", "0", "--scale", "17000"]].concat(),
    );
    let r0 = t0.col("true_rate")[0];
    assert_close(r0, 34000.0 / 3600.0 * EARTH_DEG_H, 1e-6, "equator: D·ω_ie");
    assert_close(t60.col("true_rate")[0], r0 * 0.5, 1e-9, "cos 60°");
    assert_close(ts60.col("true_rate")[0], r0 * 0.5, 1e-9, "cos −60°");
    assert_close(tsc.col("true_rate")[0], r0 * 0.5, 1e-9, "half the scale");
}

#[test]
fn bias_flag_is_a_constant_offset_in_lsb() {
    let d = tmp();
    let (_, t) = sim(
        d.path(),
        &["--duration", "1", "--sample-rate", "10", "--bias", "-36"],
    );
    for b in t.col("bias") {
        assert_close(b, -36.0 * 34000.0 / 3600.0, 1e-9, "−36 °/h = −340 LSB");
    }
}

#[test]
fn arw_sets_the_white_noise_level() {
    let d = tmp();
    let (_, t) = sim(
        d.path(),
        &[
            "--duration",
            "40",
            "--sample-rate",
            "100",
            "--arw",
            "0.004",
            "--seed",
            "5",
        ],
    );
    // σ = N·60/√Ts °/h per sample = 0.004·60·10 = 2.4 °/h = 22.67 LSB
    let sd = var(&t.col("noise")).sqrt();
    let want = 2.4 * 34000.0 / 3600.0;
    assert!((sd / want - 1.0).abs() < 0.05, "noise sd {sd} vs {want}");
    assert!(t.col("bias").iter().all(|b| *b == 0.0), "ARW is not bias");
}

#[test]
fn bias_instability_and_rrw_move_the_bias() {
    let d = tmp();
    let base = ["--duration", "20", "--sample-rate", "10", "--seed", "6"];
    for flag in ["--bias-instability", "--rrw"] {
        let (_, t) = sim(d.path(), &[&base[..], &[flag, "0.5"]].concat());
        let b = t.col("bias");
        assert!(var(&b) > 0.0, "{flag} makes the bias wander");
        assert!(
            t.col("noise").iter().all(|v| *v == 0.0),
            "{flag} is not white noise"
        );
    }
    let (_, t) = sim(d.path(), &base);
    assert!(t.col("bias").iter().all(|b| *b == 0.0), "off by default");
}

#[test]
fn spike_flags_set_rate_and_height() {
    let d = tmp();
    let base = ["--duration", "60", "--sample-rate", "100", "--seed", "9"];
    let (_, t) = sim(
        d.path(),
        &[
            &base[..],
            &["--spikes-per-min", "30", "--spike-amplitude", "100"],
        ]
        .concat(),
    );
    let s = t.col("spike");
    let starts = (0..s.len())
        .filter(|&i| s[i] != 0.0 && (i == 0 || s[i - 1] == 0.0))
        .count();
    assert!(
        (10..=60).contains(&starts),
        "about 30 spikes a minute: {starts}"
    );
    for v in s.iter().filter(|v| **v != 0.0) {
        // single spikes are within 60..140 LSB; overlapping ones add up
        assert!(
            v.abs() >= 60.0 - 1e-9 && v.abs() <= 280.0 + 1e-9,
            "height {v}"
        );
    }
    let (_, t) = sim(
        d.path(),
        &[&base[..], &["--preset", "paper", "--spikes-per-min", "0"]].concat(),
    );
    assert!(
        t.col("spike").iter().all(|v| *v == 0.0),
        "no spikes at rate 0"
    );
    let (_, t) = sim(
        d.path(),
        &[&base[..], &["--preset", "paper", "--spike-amplitude", "0"]].concat(),
    );
    assert!(
        t.col("spike").iter().all(|v| *v == 0.0),
        "no spikes of height 0"
    );
}

#[test]
fn output_format_f64le_is_the_rate_column() {
    let d = tmp();
    let args = ["--preset", "paper", "--duration", "3", "--seed", "2"];
    let (o, _) = sim(d.path(), &args);
    ok(
        d.path(),
        &[
            &["simulate", "-o", "rate.f64", "--output-format", "f64le"][..],
            &args,
        ]
        .concat(),
    );
    let bytes = fs::read(d.path().join("rate.f64")).unwrap();
    assert_eq!(bytes.len(), 8 * 300);
    let vals: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(vals, o.col("rate"));
}

#[test]
fn bad_values_name_the_flag() {
    let d = tmp();
    let o = ["-o", "out.csv", "--truth", "truth.csv"];
    for (args, flag) in [
        (vec!["--duration", "1", "--sample-rate=-5"], "--sample-rate"),
        (
            vec!["--duration", "1", "--sample-rate", "0"],
            "--sample-rate",
        ),
        (vec!["--duration", "1", "--lat", "100"], "--lat"),
        (vec!["--duration", "1", "--lat=-90.5"], "--lat"),
        (vec!["--duration", "0"], "--duration"),
        (vec!["--duration=-3"], "--duration"),
        (vec![], "--duration"),
        (vec!["--duration", "1", "--arw=-1"], "--arw"),
        (vec!["--duration", "1", "--scale", "0"], "--scale"),
        (
            vec!["--duration", "1", "--spikes-per-min=-2"],
            "--spikes-per-min",
        ),
        (
            vec!["--duration", "1", "--spike-amplitude=-2"],
            "--spike-amplitude",
        ),
        (
            vec!["--duration", "1", "--bias-instability=-1"],
            "--bias-instability",
        ),
        (vec!["--duration", "1", "--rrw=-1"], "--rrw"),
        (vec!["--duration", "1", "--heading", "inf"], "--heading"),
        (
            vec!["--duration", "1", "--drift", "1", "--drift-period", "0"],
            "--drift-period",
        ),
        (vec!["--positions", "0,90", "--dwell", "0"], "--dwell"),
    ] {
        let mut v = vec!["simulate"];
        v.extend(&args);
        v.extend(o);
        bad(d.path(), &v, &[flag]);
    }
}

/// Issue 7 item 8: finite but absurd values once wrote inf/NaN and exited
/// 0 (or hung, for the spike rate); now each is a one-line exit-2 error
/// naming the flag, with no output left behind.
#[test]
fn absurd_but_finite_values_are_refused() {
    let d = tmp();
    let o = ["-o", "out.csv", "--truth", "truth.csv"];
    for (args, flag) in [
        (vec!["--bias", "1e308"], "--bias"),
        (vec!["--bias=-1e308"], "--bias"),
        (vec!["--arw", "1e308"], "--arw"),
        (vec!["--rrw", "1e300"], "--rrw"),
        (vec!["--bias-instability", "1e300"], "--bias-instability"),
        (vec!["--drift", "1e308"], "--drift"),
        (
            vec!["--drift", "20", "--drift-period", "1e308"],
            "--drift-period",
        ),
        (vec!["--spikes-per-min", "1e308"], "--spikes-per-min"),
        (vec!["--spikes-per-min", "1e9"], "--spikes-per-min"),
        (vec!["--spike-amplitude", "1e300"], "--spike-amplitude"),
        (vec!["--scale", "1e308"], "--scale"),
    ] {
        let mut v = vec!["simulate", "--duration", "60", "--sample-rate", "100"];
        v.extend(&args);
        v.extend(o);
        let e = bad(d.path(), &v, &[flag, "expected"]);
        assert!(!e.contains("inf") && !e.contains("NaN"), "{e}");
    }
    // one spike per sample on average is still accepted, and finite
    ok(
        d.path(),
        &[
            "simulate",
            "--duration",
            "1",
            "--sample-rate",
            "100",
            "--spikes-per-min",
            "6000",
            "--spike-amplitude",
            "500",
            "-o",
            "out.csv",
        ],
    );
    let text = std::fs::read_to_string(d.path().join("out.csv")).unwrap();
    assert!(!text.contains("inf") && !text.contains("NaN"));
}

#[test]
fn negative_sample_rate_after_a_space_names_the_flag() {
    let d = tmp();
    bad(
        d.path(),
        &[
            "simulate",
            "--duration",
            "1",
            "--sample-rate",
            "-5",
            "-o",
            "out.csv",
        ],
        &["--sample-rate"],
    );
}

#[test]
fn unwritable_truth_leaves_no_output() {
    let d = tmp();
    bad(
        d.path(),
        &[
            "simulate",
            "--duration",
            "1",
            "-o",
            "out.csv",
            "--truth",
            "no/dir/truth.csv",
        ],
        &["no/dir/truth.csv"],
    );
    bad(
        d.path(),
        &["simulate", "--duration", "1", "-o", "no/dir/out.csv"],
        &["no/dir/out.csv"],
    );
}

#[test]
fn simulate_then_compensate_round_trip() {
    let d = tmp();
    ok(
        d.path(),
        &[
            "simulate",
            "--preset",
            "paper",
            "--duration",
            "30",
            "-o",
            "rec.csv",
            "--truth",
            "truth.csv",
        ],
    );
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--scale",
            "34000",
        ],
    );
    let r = report(d.path(), "r.json");
    assert_eq!(r["samples"], 3000);
    assert_eq!(f(&r["sample_rate_hz"]), 100.0, "from the time column");
    let truth = Csv::read(&d.path().join("truth.csv"));
    let out = Csv::read(&d.path().join("out.csv"));
    let spike = truth.col("spike");
    let flagged = out.col("outlier");
    let hits = (0..3000)
        .filter(|&i| spike[i] != 0.0 && flagged[i] == 1.0)
        .count();
    let spikes = spike.iter().filter(|s| **s != 0.0).count();
    assert!(
        spikes > 0 && hits * 10 >= spikes * 9,
        "{hits} of {spikes} spike samples found"
    );
    assert!(
        f(&r["compensated"]["variance"]) < f(&r["raw"]["variance"]) / 3.0,
        "compensation reduces the variance"
    );
}

// ---------------------------------------------------------------- sensor models

/// Every row: rate = true_rate + bias + trend + noise + spike.
fn assert_truth_sums(o: &Csv, t: &Csv, what: &str) {
    let rate = o.col("rate");
    let parts: Vec<Vec<f64>> = ["true_rate", "bias", "trend", "noise", "spike"]
        .iter()
        .map(|c| t.col(c))
        .collect();
    for (i, r) in rate.iter().enumerate() {
        let s: f64 = parts.iter().map(|p| p[i]).sum();
        assert!((r - s).abs() <= 1e-9, "{what} row {i}: rate {r} vs sum {s}");
    }
}

#[test]
fn simulate_preset_mems_is_deg_s_in_steps_of_0_05() {
    let d = tmp();
    let (o, t) = sim(d.path(), &["--preset", "mems", "--duration", "20"]);
    assert_eq!(o.header, ["t", "rate"], "no drift, no positions");
    assert_eq!(o.len(), 2000);
    assert_close(o.col("t")[1], 0.01, 1e-12, "100 Hz");
    let rate = o.col("rate");
    for r in &rate {
        // written as the shortest decimal of k/20: 0.15, not 0.15000000000000002
        assert_eq!(
            (r * 20.0).round() / 20.0,
            *r,
            "a multiple of 0.05 deg/s: {r}"
        );
    }
    assert!(
        o.text("rate").iter().all(|s| s.len() <= 6),
        "short decimals"
    );
    assert_truth_sums(&o, &t, "mems");
    // deg/s: the 0.2 deg/s turn-on bias, about 0.3 deg/s of noise
    assert_close(t.col("bias")[0], 0.2, 0.05, "bias in deg/s");
    let sd = var(&rate).sqrt();
    assert!((sd - 0.307).abs() < 0.03, "noise sd {sd} deg/s");
    // the whole preset is 10^6 samples
    let r = ok(
        d.path(),
        &[
            "simulate",
            "--preset",
            "mems",
            "--output-format",
            "f64le",
            "-o",
            "m.f64",
        ],
    );
    assert_eq!(r.code, Some(0));
    assert_eq!(
        fs::metadata(d.path().join("m.f64")).unwrap().len(),
        8_000_000
    );
}

#[test]
fn simulate_preset_fog_is_whole_lsb_with_a_filter() {
    let d = tmp();
    let (o, t) = sim(d.path(), &["--preset", "fog", "--duration", "20"]);
    assert_eq!(o.header, ["t", "rate"]);
    assert_eq!(o.len(), 2000);
    assert!(o.col("rate").iter().all(|r| r.fract() == 0.0), "whole LSB");
    assert_truth_sums(&o, &t, "fog");
    // the paper's scale and bias: the mean near 122.7 + 113.1 LSB
    let m = mean(&o.col("rate"));
    assert!((m - 235.9).abs() < 10.0, "mean {m}");
    // the 10 Hz low-pass colours the noise: neighbours are correlated
    let n = t.col("noise");
    let nm = mean(&n);
    let c1: f64 =
        n.windows(2).map(|w| (w[0] - nm) * (w[1] - nm)).sum::<f64>() / (n.len() - 1) as f64;
    let rho = c1 / var(&n);
    let p = (-0.2 * std::f64::consts::PI).exp();
    assert!(
        (rho - p).abs() < 0.05,
        "lag-1 correlation {rho} vs the pole {p}"
    );
}

#[test]
fn simulate_filter_flag_smooths_every_component_but_the_spikes() {
    let d = tmp();
    let base = [
        "--duration",
        "40",
        "--sample-rate",
        "100",
        "--arw",
        "0.004",
        "--seed",
        "5",
        "--spikes-per-min",
        "30",
        "--spike-amplitude",
        "300",
    ];
    let (o0, t0) = sim(d.path(), &base);
    let raw_sd = var(&t0.col("noise")).sqrt();
    // ma:4.43 at 100 Hz: L = 10 samples, white noise sd / sqrt(10)
    let (o, t) = sim(d.path(), &[&base[..], &["--filter", "ma:4.43"]].concat());
    assert_truth_sums(&o, &t, "ma");
    let sd = var(&t.col("noise")).sqrt();
    assert!(
        (sd / raw_sd - 10f64.powf(-0.5)).abs() < 0.03,
        "ma: {sd} vs {raw_sd}"
    );
    // the output's disturbance spikes come after the filter: unchanged
    assert_eq!(t.col("spike"), t0.col("spike"));
    assert!(t0.col("spike").iter().any(|v| *v != 0.0));
    // lowpass:5: sd · sqrt((1 − p)/(1 + p)), p = exp(−2π·5/100)
    let (o, t) = sim(d.path(), &[&base[..], &["--filter", "lowpass:5"]].concat());
    assert_truth_sums(&o, &t, "lowpass");
    let p = (-0.1 * std::f64::consts::PI).exp();
    let want = ((1.0 - p) / (1.0 + p)).sqrt();
    let sd = var(&t.col("noise")).sqrt();
    assert!(
        (sd / raw_sd - want).abs() < 0.03,
        "lowpass: {} vs {want}",
        sd / raw_sd
    );
    // the constant true rate passes unchanged
    for (a, b) in t.col("true_rate").iter().zip(t0.col("true_rate")) {
        assert_close(*a, b, 1e-9, "true rate through the filter");
    }
    // none is the same record as no flag
    let (on, _) = sim(d.path(), &[&base[..], &["--filter", "none"]].concat());
    assert_eq!(on.col("rate"), o0.col("rate"));
}

#[test]
fn simulate_quantum_flag_sets_the_output_step() {
    let d = tmp();
    let base = ["--duration", "10", "--arw", "0.004", "--seed", "2"];
    // 0.0005 deg/s × 34000 LSB/(deg/s) = 17 LSB
    let (o, t) = sim(d.path(), &[&base[..], &["--quantum", "0.0005"]].concat());
    assert_truth_sums(&o, &t, "quantum");
    let rate = o.col("rate");
    assert!(
        rate.iter().all(|r| (r / 17.0).fract() == 0.0),
        "multiples of 17 LSB"
    );
    let levels: std::collections::BTreeSet<i64> = rate.iter().map(|r| *r as i64).collect();
    assert!(levels.len() >= 5, "{levels:?}");
    // the preset's quantum goes with --no-quantize; --quantize makes it whole deg/s
    let (o, _) = sim(
        d.path(),
        &["--preset", "mems", "--duration", "5", "--no-quantize"],
    );
    assert!(o
        .col("rate")
        .iter()
        .any(|r| ((r * 20.0).round() / 20.0 - r).abs() > 1e-6));
    let (o, _) = sim(
        d.path(),
        &["--preset", "mems", "--duration", "5", "--quantize"],
    );
    assert!(o.col("rate").iter().all(|r| r.fract() == 0.0));
    // another quantum replaces the preset's
    let (o, _) = sim(
        d.path(),
        &["--preset", "mems", "--duration", "5", "--quantum", "0.25"],
    );
    assert!(o.col("rate").iter().all(|r| (r * 4.0).fract() == 0.0));
}

#[test]
fn simulate_flicker_span_flag_adds_slow_processes() {
    let d = tmp();
    let base = [
        "--duration",
        "100",
        "--sample-rate",
        "10",
        "--bias-instability",
        "0.5",
        "--seed",
        "6",
    ];
    let (_, t1) = sim(d.path(), &base);
    let (_, t1b) = sim(d.path(), &[&base[..], &["--flicker-span", "1"]].concat());
    let (_, t100) = sim(d.path(), &[&base[..], &["--flicker-span", "100"]].concat());
    assert_eq!(t1.col("bias"), t1b.col("bias"), "1 is the default");
    assert_ne!(t1.col("bias"), t100.col("bias"), "more, slower processes");
    // the difference is slow: the added processes barely move in 100 s
    let diff: Vec<f64> = t100
        .col("bias")
        .iter()
        .zip(t1.col("bias"))
        .map(|(a, b)| a - b)
        .collect();
    let step = diff
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    assert!(step < 0.05 * var(&diff).sqrt(), "step {step}");
}

#[test]
fn simulate_bad_sensor_model_values_name_the_flag() {
    let d = tmp();
    let o = ["-o", "out.csv", "--truth", "truth.csv"];
    for (args, flag) in [
        (vec!["--duration", "1", "--filter", "bogus"], "--filter"),
        (vec!["--duration", "1", "--filter", "ma:"], "--filter"),
        (vec!["--duration", "1", "--filter", "ma:0"], "--filter"),
        (
            vec!["--duration", "1", "--filter", "lowpass:50"],
            "--filter",
        ),
        (
            vec!["--duration", "1", "--filter", "lowpass:-1"],
            "--filter",
        ),
        (
            vec!["--duration", "1", "--sample-rate", "10", "--filter", "ma:6"],
            "--filter",
        ),
        (vec!["--duration", "1", "--quantum", "0"], "--quantum"),
        (vec!["--duration", "1", "--quantum=-0.05"], "--quantum"),
        (vec!["--duration", "1", "--quantum", "inf"], "--quantum"),
        (
            vec!["--duration", "1", "--quantum", "0.05", "--quantize"],
            "--quantum",
        ),
        (
            vec!["--duration", "1", "--quantum", "0.05", "--no-quantize"],
            "--quantum",
        ),
        (
            vec!["--duration", "1", "--flicker-span", "0.5"],
            "--flicker-span",
        ),
        (
            vec!["--duration", "1", "--flicker-span=-1"],
            "--flicker-span",
        ),
        (
            vec!["--preset", "mems", "--flicker-span", "1e9"],
            "--flicker-span",
        ),
    ] {
        let mut v = vec!["simulate"];
        v.extend(&args);
        v.extend(o);
        bad(d.path(), &v, &[flag]);
    }
}

#[test]
fn simulate_help_lists_the_sensor_model_flags_with_units() {
    let d = tmp();
    let text = ok(d.path(), &["simulate", "--help"]).stdout_str();
    for needle in [
        "--filter <none|ma:HZ|lowpass:HZ>",
        "--quantum <DEG_S>",
        "--flicker-span <FACTOR>",
        "mems",
        "fog",
        "-3 dB",
    ] {
        assert!(text.contains(needle), "--help should mention {needle:?}");
    }
}
