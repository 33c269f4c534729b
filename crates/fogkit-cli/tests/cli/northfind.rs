//! `fogkit northfind` (CLI.md "fogkit northfind", issue 8): the simulator →
//! northfind loop, the JSON keys, two-position candidates, the drift of a
//! revisited position, dwell detection without a `pos` column, the plot,
//! and every bad input of the issue (exit 2, one line, no output).

use super::common::*;
use serde_json::Value;
use std::fs;
use std::path::Path;

fn simulate(d: &Path, name: &str, heading: &str, positions: &str) {
    ok(
        d,
        &[
            "simulate",
            "--preset",
            "paper",
            "--heading",
            heading,
            "--positions",
            positions,
            "--dwell",
            "60",
            "--turn",
            "5",
            "-o",
            name,
        ],
    );
}

fn nf_json(d: &Path, args: &[&str]) -> Value {
    let mut v = vec!["northfind"];
    v.extend(args);
    v.push("--json");
    let r = ok(d, &v);
    serde_json::from_str(&r.stdout_str()).expect("northfind --json is JSON")
}

fn angdiff(a: f64, b: f64) -> f64 {
    let x = (a - b).rem_euclid(360.0);
    x.min(360.0 - x)
}

/// Exit 2, one line naming `needles`, nothing on standard output, no file
/// created or changed.
fn nf_bad(d: &Path, args: &[&str], needles: &[&str]) {
    let before = listing(d);
    let r = run(d, args);
    check_bad(&r, args, needles);
    assert!(r.stdout.is_empty(), "{args:?}: stdout {:?}", r.stdout_str());
    assert_eq!(before, listing(d), "{args:?} left files behind");
}

#[test]
fn northfind_simulator_loop_four_position() {
    let d = tmp();
    simulate(d.path(), "r.csv", "37", "0,90,180,270");
    let v = nf_json(d.path(), &["r.csv", "--lat", "30.25", "--scale", "34000"]);
    let h = f(&v["heading_deg"]);
    let s = f(&v["sigma_deg"]);
    assert!(s > 0.0 && s < 1.0, "sigma {s}");
    assert!(angdiff(h, 37.0) < 4.0 * s, "heading {h} ± {s}");
    assert_eq!(v["method"], "four");
    let a = f(&v["earth_rate_h"]);
    let want = f(&v["expected_earth_rate_h"]);
    assert!(
        (a - want).abs() < 4.0 * f(&v["earth_rate_h_sigma"]),
        "{a} vs {want}"
    );
    assert!(f(&v["bias"]).is_finite());
    let ps = v["positions"].as_array().unwrap();
    assert_eq!(ps.len(), 4);
    for (p, th) in ps.iter().zip([0.0, 90.0, 180.0, 270.0]) {
        assert_eq!(f(&p["angle"]), th);
        assert_eq!(p["samples"], 6000);
        assert!(f(&p["std"]) > 0.0 && f(&p["mean"]).is_finite());
    }
    assert!(v["warnings"].as_array().unwrap().is_empty(), "{v}");
    // an inverted axis: −rate with a negative scale factor gives the same
    // heading, and the bias and means in input units
    let text = fs::read_to_string(d.path().join("r.csv")).unwrap();
    let mut neg = String::from("t,rate,temp,pos\n");
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let r: f64 = c[1].parse().unwrap();
        neg.push_str(&format!("{},{},{},{}\n", c[0], -r, c[2], c[3]));
    }
    write(d.path(), "neg.csv", neg);
    let n = nf_json(
        d.path(),
        &["neg.csv", "--lat", "30.25", "--scale", "-34000"],
    );
    assert!(
        angdiff(f(&n["heading_deg"]), h) < 1e-9,
        "{} vs {h}",
        n["heading_deg"]
    );
    assert!((f(&n["bias"]) + f(&v["bias"])).abs() < 1e-9);
    assert!((f(&n["positions"][0]["mean"]) + f(&ps[0]["mean"])).abs() < 1e-9);
    // the human summary
    let r = ok(
        d.path(),
        &["northfind", "r.csv", "--lat", "30.25", "--scale", "34000"],
    );
    let t = r.stdout_str();
    assert!(
        t.contains("heading 37.") && t.contains("method four"),
        "{t}"
    );
}

#[test]
fn northfind_two_position_candidates_and_drift() {
    let d = tmp();
    simulate(d.path(), "r2.csv", "37", "0,180");
    let v = nf_json(d.path(), &["r2.csv", "--lat", "30.25", "--scale", "34000"]);
    assert_eq!(v["method"], "two");
    let c: Vec<f64> = v["candidates_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    assert_eq!(c.len(), 2);
    let s = f(&v["sigma_deg"]);
    assert!(
        angdiff(c[0], 37.0) < 4.0 * s && angdiff(c[1], 323.0) < 4.0 * s,
        "{c:?} ± {s}"
    );
    assert!(v["warnings"][0].as_str().unwrap().contains("cannot tell"));
    simulate(d.path(), "r5.csv", "200", "0,90,180,270,0");
    let v = nf_json(d.path(), &["r5.csv", "--lat", "30.25", "--scale", "34000"]);
    assert!(v["drift_per_s"].as_f64().is_some(), "{v}");
    assert!(angdiff(f(&v["heading_deg"]), 200.0) < 4.0 * f(&v["sigma_deg"]));
    assert_eq!(v["positions"].as_array().unwrap().len(), 5);
}

/// The simulated record without its pos column and with a turning rate of
/// 18 °/s (612000 LSB) while the table turns.
fn without_pos(d: &Path, from: &str, to: &str) {
    let text = fs::read_to_string(d.join(from)).unwrap();
    let mut out = String::from("t,rate\n");
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let r: f64 = f[1].parse().unwrap();
        let r = if f[3].is_empty() {
            r + 18.0 * 34000.0
        } else {
            r
        };
        out.push_str(&format!("{},{r}\n", f[0]));
    }
    fs::write(d.join(to), out).unwrap();
}

#[test]
fn northfind_finds_dwells_without_pos() {
    let d = tmp();
    simulate(d.path(), "r.csv", "37", "0,90,180,270");
    without_pos(d.path(), "r.csv", "nopos.csv");
    let v = nf_json(
        d.path(),
        &[
            "nopos.csv",
            "--lat",
            "30.25",
            "--scale",
            "34000",
            "--positions",
            "0,90,180,270",
        ],
    );
    let dw = v["dwells_found"].as_array().unwrap();
    assert_eq!(dw.len(), 4);
    for (k, w) in dw.iter().enumerate() {
        // inside the k-th dwell: [65k, 65k + 60) s
        let (s, e) = (f(&w["start_s"]), f(&w["end_s"]));
        let lo = 65.0 * k as f64;
        assert!(
            s >= lo && e < lo + 60.0 && e - s > 50.0,
            "dwell {k}: {s}..{e}"
        );
    }
    assert!(angdiff(f(&v["heading_deg"]), 37.0) < 4.0 * f(&v["sigma_deg"]));
    nf_bad(
        d.path(),
        &[
            "northfind",
            "nopos.csv",
            "--lat",
            "30.25",
            "--scale",
            "34000",
            "--positions",
            "0,90,180",
        ],
        &["nopos.csv", "found 4 dwell", "--positions lists 3"],
    );
}

#[test]
fn northfind_plot_png_and_svg() {
    let d = tmp();
    simulate(d.path(), "r.csv", "37", "0,90,180,270");
    ok(
        d.path(),
        &[
            "northfind",
            "r.csv",
            "--lat",
            "30.25",
            "--scale",
            "34000",
            "--plot",
            "n.png",
        ],
    );
    let png = fs::read(d.path().join("n.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    ok(
        d.path(),
        &[
            "northfind",
            "r.csv",
            "--lat",
            "30.25",
            "--scale",
            "34000",
            "--plot",
            "n.svg",
        ],
    );
    let svg = fs::read_to_string(d.path().join("n.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("heading 37."));
}

#[test]
fn northfind_bad_input() {
    let d = tmp();
    let p = d.path();
    simulate(p, "r.csv", "37", "0,90,180,270");
    simulate(p, "one.csv", "37", "0");
    simulate(p, "near.csv", "37", "0,10,20");
    simulate(p, "three.csv", "37", "0,90,180");
    write(p, "nopos.csv", "t,rate\n0,1\n0.01,2\n0.02,3\n");
    write(
        p,
        "badpos.csv",
        "t,rate,pos\n0,1,0\n0.01,2,abc\n0.02,3,90\n",
    );
    let base = ["--lat", "30.25", "--scale", "34000", "--plot", "x.png"];
    let with = |file: &'static str, extra: &[&'static str]| {
        let mut v = vec!["northfind", file];
        v.extend(base);
        v.extend(extra);
        v
    };
    // no pos column and no --positions
    nf_bad(
        p,
        &with("nopos.csv", &[]),
        &["nopos.csv", "no 'pos' column", "--positions"],
    );
    // fewer distinct positions than the method needs
    nf_bad(p, &with("one.csv", &[]), &["one.csv", "1 distinct"]);
    nf_bad(
        p,
        &with("three.csv", &["--method", "four"]),
        &["three.csv", "needs 4"],
    );
    // not spread enough around the circle
    nf_bad(
        p,
        &with("near.csv", &[]),
        &["near.csv", "not spread enough"],
    );
    nf_bad(
        p,
        &with("r.csv", &["--method", "two"]),
        &["r.csv", "not spread enough", "180 degrees apart"],
    );
    // latitude outside ±89
    for lat in ["89.5", "-90", "nan"] {
        nf_bad(
            p,
            &[
                "northfind",
                "r.csv",
                "--lat",
                lat,
                "--scale",
                "34000",
                "--plot",
                "x.png",
            ],
            &["--lat"],
        );
    }
    // unknown unit: lsb without --scale
    nf_bad(
        p,
        &["northfind", "r.csv", "--lat", "30", "--plot", "x.png"],
        &["r.csv", "--scale"],
    );
    // non-numeric angles: in --positions and in the pos column
    nf_bad(
        p,
        &with("nopos.csv", &["--positions", "0,ninety"]),
        &["--positions", "ninety"],
    );
    nf_bad(
        p,
        &with("nopos.csv", &["--positions", "0,inf"]),
        &["--positions"],
    );
    nf_bad(p, &with("badpos.csv", &[]), &["badpos.csv:3", "pos"]);
    write(
        p,
        "infpos.csv",
        "t,rate,pos\n0,1,0\n0.01,2,inf\n0.02,3,90\n",
    );
    nf_bad(
        p,
        &with("infpos.csv", &[]),
        &[
            "infpos.csv:3",
            "'pos'",
            "finite number or an empty cell",
            "inf",
        ],
    );
    // a dwell count that differs from --positions: the simulator's turns
    // add no rate, so the rate alone shows one long dwell
    nf_bad(
        p,
        &with("r.csv", &["--positions", "0,90,180,270"]),
        &["r.csv", "found 1 dwell", "--positions lists 4"],
    );
    // a record too short to look for dwells
    nf_bad(
        p,
        &with(
            "nopos.csv",
            &["--positions", "0,90", "--sample-rate", "100"],
        ),
        &["nopos.csv", "too short"],
    );
    // rates too large for the arithmetic
    let mut huge = String::from("t,rate,pos\n");
    for i in 0..400 {
        let th = [0, 90, 180, 270][i / 100];
        let r = if th == 0 { "1.7e308" } else { "-1.7e308" };
        huge.push_str(&format!("{},{r},{th}\n", i as f64 * 0.01));
    }
    write(p, "huge.csv", huge);
    nf_bad(p, &with("huge.csv", &[]), &["huge.csv", "not finite"]);
    nf_bad(p, &with("r.csv", &["--settle", "-1"]), &["--settle"]);
}

#[test]
fn northfind_continuous_rotation_per_sample() {
    let d = tmp();
    // 6 °/s for 120 s at 50 Hz, in deg/h: ω = 3 + 15.041·cos 30°·cos(φ + θ)
    let a = 15.041_067_179_151_58 * 30f64.to_radians().cos();
    let mut s = String::from("t,rate,pos\n");
    for i in 0..6000 {
        let t = i as f64 / 50.0;
        let th = 6.0 * t;
        let r = 3.0 + a * (250f64 + th).to_radians().cos();
        s.push_str(&format!("{t},{r},{th}\n"));
    }
    write(d.path(), "spin.csv", s);
    let v = nf_json(d.path(), &["spin.csv", "--lat", "30", "--unit", "deg/h"]);
    assert_eq!(v["continuous"], true);
    assert_eq!(v["method"], "multi");
    assert!(angdiff(f(&v["heading_deg"]), 250.0) < 1e-6, "{v}");
    assert!((f(&v["bias"]) - 3.0).abs() < 1e-6);
}

/// The loop: a static record of a gyro → `allan --json` → `budget
/// --noise FIT.json --dwell 60` predicts the four-position heading σ; the
/// same gyro on the turntable → `northfind`, whose `sigma_deg` comes from the
/// data (sub-means of each dwell). The two agree within 40 % (the budget's
/// σ of a mean is the Allan deviation at the dwell; the fit's N and B carry
/// their own uncertainty on this short record).
#[test]
fn simulator_allan_budget_northfind_loop_agrees_with_itself() {
    let d = tmp();
    let gyro = [
        "--sample-rate",
        "50",
        "--arw",
        "0.004",
        "--bias-instability",
        "0.02",
        "--scale",
        "34000",
        "--lat",
        "30",
        "--quantize",
    ];
    let mut st = vec![
        "simulate",
        "-q",
        "--duration",
        "7200",
        "--seed",
        "3",
        "-o",
        "static.csv",
    ];
    st.extend(gyro);
    ok(d.path(), &st);
    ok(
        d.path(),
        &[
            "allan",
            "static.csv",
            "--scale",
            "34000",
            "--json",
            "fit.json",
            "-o",
            "c.csv",
        ],
    );
    let r = ok(
        d.path(),
        &[
            "budget", "--lat", "30", "--method", "four", "--noise", "fit.json", "--dwell", "60",
            "--json",
        ],
    );
    let b: Value = serde_json::from_str(&r.stdout_str()).expect("budget --json is JSON");
    let predicted = b["contributions_deg"]["noise"]
        .as_f64()
        .expect("noise term");
    assert!(predicted > 0.0, "{b}");
    let mut sigmas = Vec::new();
    for seed in ["11", "12", "13", "14"] {
        let mut v = vec![
            "simulate",
            "-q",
            "--seed",
            seed,
            "--heading",
            "123",
            "--positions",
            "0,90,180,270",
            "--dwell",
            "60",
            "--turn",
            "5",
            "-o",
            "nf.csv",
        ];
        v.extend(gyro);
        ok(d.path(), &v);
        let j = nf_json(d.path(), &["nf.csv", "--lat", "30", "--scale", "34000"]);
        let s = j["sigma_deg"].as_f64().expect("sigma_deg");
        let h = j["heading_deg"].as_f64().expect("heading");
        assert!(angdiff(h, 123.0).abs() < 5.0 * s, "seed {seed}: {h} ± {s}");
        sigmas.push(s);
    }
    let mean = sigmas.iter().sum::<f64>() / sigmas.len() as f64;
    assert!(
        (mean / predicted - 1.0).abs() < 0.4,
        "northfind sigma_deg {mean} (seeds {sigmas:?}) vs budget {predicted}"
    );
}

/// Column names from the input are escaped in northfind's messages too
/// (found by `scripts/fuzz/mutate_cli.py`).
#[test]
fn northfind_escapes_column_names_in_errors() {
    let d = tmp();
    write(d.path(), "esc.csv", b"ra\x1b[2Jte\n1\n2\n");
    let e = bad(
        d.path(),
        &["northfind", "esc.csv", "--lat", "30", "--scale", "34000"],
        &["esc.csv", "ra\\x1b[2Jte", "no 'pos' column"],
    );
    assert!(!e.contains('\u{1b}'), "{e:?}");
}

/// `simulate --rotate` (continuous rotation, `pos` on every sample) →
/// `northfind` fits per sample and recovers the heading within 4 σ.
#[test]
fn northfind_on_a_simulated_continuous_rotation() {
    let d = tmp();
    ok(
        d.path(),
        &[
            "simulate",
            "-q",
            "--preset",
            "paper",
            "--heading",
            "123",
            "--rotate",
            "6",
            "--duration",
            "255",
            "-o",
            "spin.csv",
        ],
    );
    let j = nf_json(
        d.path(),
        &["spin.csv", "--lat", "30.25", "--scale", "34000"],
    );
    assert_eq!(j["continuous"], true, "{j}");
    let (h, s) = (f(&j["heading_deg"]), f(&j["sigma_deg"]));
    assert!(s > 0.0 && s < 2.0, "{s}");
    assert!(angdiff(h, 123.0).abs() < 4.0 * s, "{h} ± {s}");
}

/// A log without a `pos` column from a gyro whose axis is tilted 2°
/// (`simulate --axis-tilt 2`: the turns show in the rate): `northfind
/// --positions` finds the four dwells itself and the heading.
#[test]
fn northfind_finds_the_dwells_of_a_raw_simulated_log() {
    let d = tmp();
    ok(
        d.path(),
        &[
            "simulate",
            "-q",
            "--preset",
            "paper",
            "--heading",
            "37",
            "--positions",
            "0,90,180,270",
            "--dwell",
            "60",
            "--turn",
            "5",
            "--axis-tilt",
            "2",
            "-o",
            "tilt.csv",
        ],
    );
    let c = Csv::read(&d.path().join("tilt.csv"));
    let (t, r) = (c.col("t"), c.col("rate"));
    let mut text = String::from("t,rate\n");
    for (a, b) in t.iter().zip(&r) {
        text.push_str(&format!("{},{}\n", num(*a), num(*b)));
    }
    write(d.path(), "nopos.csv", text);
    let j = nf_json(
        d.path(),
        &[
            "nopos.csv",
            "--lat",
            "30.25",
            "--scale",
            "34000",
            "--positions",
            "0,90,180,270",
        ],
    );
    assert_eq!(
        j["dwells_found"].as_array().map(|a| a.len()),
        Some(4),
        "{j}"
    );
    let (h, s) = (f(&j["heading_deg"]), f(&j["sigma_deg"]));
    assert!(angdiff(h, 37.0).abs() < 4.0 * s, "{h} ± {s}");
}

/// The `pos` column is read in the same pass as the rate, so a log piped
/// in on standard input works like the file; and with `--missing skip` a
/// skipped row takes its angle with it (the columns stay aligned).
#[test]
fn northfind_reads_pos_from_standard_input_and_skips_aligned() {
    let d = tmp();
    simulate(d.path(), "r.csv", "123", "0,90,180,270");
    let file = nf_json(d.path(), &["r.csv", "--lat", "30.25", "--scale", "34000"]);
    let bytes = fs::read(d.path().join("r.csv")).unwrap();
    let r = run_stdin(
        d.path(),
        &[
            "northfind",
            "-",
            "--lat",
            "30.25",
            "--scale",
            "34000",
            "--json",
        ],
        &bytes,
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let piped: Value = serde_json::from_str(&r.stdout_str()).unwrap();
    assert_eq!(piped["heading_deg"], file["heading_deg"]);
    assert_eq!(piped["sigma_deg"], file["sigma_deg"]);
    assert_eq!(piped["positions"], file["positions"]);
    // blank out some rates: skipped, with their angles
    let text = String::from_utf8(bytes).unwrap();
    let mut out = String::new();
    let mut blanked = 0;
    for (i, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        if i > 0 && i % 997 == 0 {
            out.push_str(&format!("{},,{},{}\n", f[0], f[2], f[3]));
            blanked += 1;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    write(d.path(), "holes.csv", &out);
    let v = nf_json(
        d.path(),
        &[
            "holes.csv",
            "--lat",
            "30.25",
            "--scale",
            "34000",
            "--missing",
            "skip",
        ],
    );
    assert_eq!(v["input_report"]["skipped"], blanked);
    assert_eq!(
        v["samples"].as_u64().unwrap() + blanked,
        file["samples"].as_u64().unwrap()
    );
    assert!(angdiff(f(&v["heading_deg"]), f(&file["heading_deg"])) < 0.2);
}
