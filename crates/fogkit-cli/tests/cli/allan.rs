//! `fogkit allan` (CLI.md "fogkit allan"): every deviation and its bounds
//! for PHASE.DAT against the Stable32 files, every flag, the simulator
//! loop (known terms recovered by `--json`), closed forms, and bad input.

use super::common::*;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

/// The deviations of CLI.md, in its order.
const KINDS: [&str; 7] = ["oadev", "adev", "mdev", "hdev", "ohdev", "tdev", "totdev"];

/// The IEEE-952 noise-term keys of FIT.json.
const TERMS: [&str; 5] = [
    "quantization_deg",
    "arw_deg_sqrt_h",
    "bias_instability_deg_h",
    "rrw_deg_h_sqrt_h",
    "rate_ramp_deg_h2",
];

/// LSB → °/h for the paper's scale factor 34000 LSB/(°/s).
const LSB_DEG_H: f64 = 3600.0 / 34000.0;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fogkit/tests/fixtures/stable32-phasedat")
}

fn phase_dat() -> String {
    fixtures().join("PHASE.DAT").to_string_lossy().into_owned()
}

/// One row of a Stable32 table.
#[derive(Debug)]
struct S32 {
    af: usize,
    tau: f64,
    n: usize,
    alpha: i32,
    lo: f64,
    sigma: f64,
    hi: f64,
}

fn stable32(kind: &str) -> Vec<S32> {
    let p = fixtures().join(format!("phase_dat_{kind}_octave.txt"));
    fs::read_to_string(&p)
        .expect("Stable32 fixture")
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let c: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(c.len(), 7, "Stable32 row {l:?}");
            S32 {
                af: c[0].parse().expect("AF"),
                tau: c[1].parse().expect("Tau"),
                n: c[2].parse().expect("#"),
                alpha: c[3].parse().expect("Alpha"),
                lo: c[4].parse().expect("Min Sigma"),
                sigma: c[5].parse().expect("Sigma"),
                hi: c[6].parse().expect("Max Sigma"),
            }
        })
        .collect()
}

/// `fogkit allan ARGS -o curve.csv` in `d`, the curve read back.
fn curve(d: &Path, args: &[&str]) -> Csv {
    let mut v = vec!["allan"];
    v.extend(args);
    v.extend(["-o", "curve.csv"]);
    ok(d, &v);
    Csv::read(&d.join("curve.csv"))
}

/// `fogkit allan ARGS` to standard output, parsed.
fn curve_stdout(d: &Path, args: &[&str]) -> Csv {
    let mut v = vec!["allan"];
    v.extend(args);
    Csv::parse(&ok(d, &v).stdout_str())
}

fn ms(c: &Csv) -> Vec<usize> {
    c.text("m")
        .iter()
        .map(|v| v.parse().expect("m is a whole number"))
        .collect()
}

fn ns(c: &Csv) -> Vec<usize> {
    c.text("n")
        .iter()
        .map(|v| v.parse().expect("n is a whole number"))
        .collect()
}

/// Number of terms of each deviation at factor m for `p` phase points (NIST
/// SP 1065 §5.2; totdev counts the P − 2 second differences, as Stable32).
fn terms(kind: &str, p: usize, m: usize) -> i64 {
    let (p, m) = (p as i64, m as i64);
    match kind {
        "adev" => (p - 1) / m - 1,
        "oadev" => p - 2 * m,
        "mdev" | "tdev" => p - 3 * m + 1,
        "hdev" => (p - 1) / m - 2,
        "ohdev" => p - 3 * m,
        "totdev" => {
            if m < p {
                p - 2
            } else {
                0
            }
        }
        _ => unreachable!(),
    }
}

/// Least-squares slope of log dev against log tau over the rows with
/// `keep(m)`.
fn loglog_slope(c: &Csv, keep: impl Fn(usize) -> bool) -> f64 {
    let pts: Vec<(f64, f64)> = ms(c)
        .iter()
        .zip(c.col("tau").iter().zip(c.col("dev")))
        .filter(|(m, _)| keep(**m))
        .map(|(_, (t, d))| (t.ln(), d.ln()))
        .collect();
    assert!(pts.len() >= 4, "too few points for a slope: {}", pts.len());
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64;
    let sxy: f64 = pts.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = pts.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

/// `fogkit simulate ARGS -o NAME` (with `--truth TRUTH` when given);
/// without a preset in `args`, the `ideal` one (only the noise asked for).
fn simulate(d: &Path, name: &str, truth: Option<&str>, args: &[&str]) {
    let mut v = vec!["simulate", "-q", "-o", name];
    if !args.contains(&"--preset") {
        v.extend(["--preset", "ideal"]);
    }
    if let Some(t) = truth {
        v.extend(["--truth", t]);
    }
    v.extend(args);
    ok(d, &v);
}

/// The FIT.json of `fogkit allan REC --scale 34000 --json fit.json`.
fn fit(d: &Path, rec: &str, extra: &[&str]) -> Value {
    let mut v = vec![
        "allan",
        rec,
        "--scale",
        "34000",
        "--json",
        "fit.json",
        "-o",
        "fitcurve.csv",
    ];
    v.extend(extra);
    ok(d, &v);
    json(&d.join("fit.json"))
}

/// Every noise term is a finite number with finite bounds around it and no
/// reason, or null (bounds null too) with a reason under `unsupported`.
#[track_caller]
fn check_terms(j: &Value) {
    let uns = j["unsupported"]
        .as_object()
        .unwrap_or_else(|| panic!("`unsupported` is an object: {j}"));
    for k in TERMS {
        let v = &j[k];
        assert!(j.get(k).is_some(), "{k} is present (null when unsupported)");
        for b in ["_lo", "_hi"] {
            assert!(j.get(format!("{k}{b}")).is_some(), "{k}{b} is present");
        }
        if v.is_null() {
            let r = uns
                .get(k)
                .and_then(Value::as_str)
                .unwrap_or_else(|| panic!("{k} is null without a reason: {j}"));
            assert!(r.len() > 10, "{k}: reason {r:?} says something");
            assert!(j[format!("{k}_lo")].is_null(), "{k}_lo null with {k}");
            assert!(j[format!("{k}_hi")].is_null(), "{k}_hi null with {k}");
        } else {
            let x = f(v);
            let lo = f(&j[format!("{k}_lo")]);
            let hi = f(&j[format!("{k}_hi")]);
            assert!(x.is_finite() && x > 0.0, "{k} = {x}");
            assert!(lo <= x && x <= hi, "{k}: {lo} <= {x} <= {hi}");
            assert!(!uns.contains_key(k), "{k} has a value and a reason");
        }
    }
}

/// `term` is null, with a reason.
#[track_caller]
fn assert_null_with_reason(j: &Value, term: &str) {
    assert!(j[term].is_null(), "{term} should be null: {}", j[term]);
    assert!(
        j["unsupported"][term]
            .as_str()
            .is_some_and(|r| !r.is_empty()),
        "{term} needs a reason under unsupported: {}",
        j["unsupported"]
    );
}

/// `term` is recovered: within `tol` of `truth`, and `truth` inside its bounds.
#[track_caller]
fn assert_recovered(j: &Value, term: &str, truth: f64, tol: f64) {
    let v = j[term]
        .as_f64()
        .unwrap_or_else(|| panic!("{term} is null: {}", j["unsupported"]));
    assert!(
        (v - truth).abs() <= tol * truth,
        "{term} = {v}, simulated {truth} (±{}%)",
        tol * 100.0
    );
    let (lo, hi) = (f(&j[format!("{term}_lo")]), f(&j[format!("{term}_hi")]));
    assert!(
        lo <= truth && truth <= hi,
        "{term}: simulated {truth} outside the 95% bounds [{lo}, {hi}]"
    );
}

// ---------------------------------------------------------------- golden

/// PHASE.DAT as angle data at 1 s against Stable32: tau and m are AF, n is
/// `#`, alpha the Alpha column, dev rounds to the printed 5 digits, lo/hi
/// within 1 % of Min/Max Sigma; the rows beyond Stable32's last AF continue
/// the octave grid while a term is left.
fn golden(kind: &str) {
    let d = tmp();
    let pd = phase_dat();
    let c = curve(
        d.path(),
        &[&pd, "--data", "angle", "--sample-rate", "1", "--dev", kind],
    );
    assert_eq!(c.header, ["tau", "m", "n", "alpha", "dev", "lo", "hi"]);
    let want = stable32(kind);
    assert!(c.len() >= want.len(), "{kind}: {} rows", c.len());
    let (m, n) = (ms(&c), ns(&c));
    let (tau, alpha) = (c.col("tau"), c.text("alpha"));
    let (dev, lo, hi) = (c.col("dev"), c.col("lo"), c.col("hi"));
    for (i, w) in want.iter().enumerate() {
        let at = format!("{kind} AF {}", w.af);
        assert_eq!(m[i], w.af, "{at}: m");
        assert_eq!(tau[i], w.tau, "{at}: tau");
        assert_eq!(tau[i], w.af as f64, "{at}: tau = AF at 1 s");
        assert_eq!(n[i], w.n, "{at}: n");
        assert_eq!(alpha[i], w.alpha.to_string(), "{at}: alpha");
        let printed: f64 = format!("{:.4e}", dev[i]).parse().expect("number");
        assert_eq!(printed, w.sigma, "{at}: dev {} to 5 digits", dev[i]);
        assert!(
            (lo[i] / w.lo - 1.0).abs() <= 0.01,
            "{at}: lo {} vs Min Sigma {}",
            lo[i],
            w.lo
        );
        assert!(
            (hi[i] / w.hi - 1.0).abs() <= 0.01,
            "{at}: hi {} vs Max Sigma {}",
            hi[i],
            w.hi
        );
        assert!(lo[i] < dev[i] && dev[i] < hi[i], "{at}: lo < dev < hi");
    }
    // the octave grid goes on to the last m with a term (CLI.md)
    for i in 1..c.len() {
        assert_eq!(m[i], 2 * m[i - 1], "{kind}: octave grid");
    }
    for (mi, ni) in m.iter().zip(&n) {
        assert_eq!(*ni as i64, terms(kind, 1001, *mi), "{kind} m {mi}: n");
        assert!(*ni >= 1);
    }
    let last = *m.last().expect("rows");
    assert!(
        terms(kind, 1001, 2 * last) < 1,
        "{kind}: m = {} still has terms",
        2 * last
    );
}

#[test]
fn golden_phase_dat_adev() {
    golden("adev");
}

#[test]
fn golden_phase_dat_oadev() {
    golden("oadev");
}

#[test]
fn golden_phase_dat_mdev() {
    golden("mdev");
}

#[test]
fn golden_phase_dat_hdev() {
    golden("hdev");
}

#[test]
fn golden_phase_dat_ohdev() {
    golden("ohdev");
}

#[test]
fn golden_phase_dat_tdev() {
    golden("tdev");
}

#[test]
fn golden_phase_dat_totdev() {
    golden("totdev");
}

/// PHASE.DAT has `#` comments and one unnamed column: the default column is
/// that one, the same as `--column 1`; `oadev` is the default `--dev`.
#[test]
fn phase_dat_default_column_is_the_only_one() {
    let d = tmp();
    let pd = phase_dat();
    let base = [pd.as_str(), "--data", "angle", "--sample-rate", "1"];
    let a = ok(d.path(), &[&["allan"][..], &base].concat());
    let b = ok(
        d.path(),
        &[&["allan"][..], &base, &["--column", "1", "--dev", "oadev"]].concat(),
    );
    assert_eq!(a.stdout_str(), b.stdout_str());
    let c = Csv::parse(&a.stdout_str());
    assert_eq!(ns(&c)[0], 999, "1001 angle samples read");
}

// ---------------------------------------------------------------- flags

/// `--data rate` of a record equals `--data angle` of its integral
/// x[0] = 0, x[k+1] = x[k] + y[k]·τ0, for every deviation.
#[test]
fn data_rate_equals_angle_of_its_integral() {
    let d = tmp();
    let fs = 4.0;
    let tau0 = 1.0 / fs;
    let rate = signal(400, 7, &[]);
    let mut angle = vec![0.0];
    for r in &rate {
        let last = *angle.last().expect("one value");
        angle.push(last + r * tau0);
    }
    write_rate_csv(d.path(), "rate.csv", &rate);
    write_rate_csv(d.path(), "angle.csv", &angle);
    for kind in KINDS {
        let r = curve_stdout(
            d.path(),
            &[
                "rate.csv",
                "--sample-rate",
                "4",
                "--dev",
                kind,
                "--taus",
                "all",
            ],
        );
        let a = curve_stdout(
            d.path(),
            &[
                "angle.csv",
                "--data",
                "angle",
                "--sample-rate",
                "4",
                "--dev",
                kind,
                "--taus",
                "all",
            ],
        );
        assert_eq!(r.len(), a.len(), "{kind}: same rows");
        assert!(r.len() > 50, "{kind}: {} rows", r.len());
        for col in ["m", "n", "alpha"] {
            assert_eq!(r.text(col), a.text(col), "{kind}: {col}");
        }
        for col in ["tau", "dev", "lo", "hi"] {
            for (i, (x, y)) in r.col(col).iter().zip(a.col(col)).enumerate() {
                assert_close(*x, y, 1e-9, &format!("{kind} row {i} {col}"));
            }
        }
    }
    // the default is rate
    let dflt = ok(d.path(), &["allan", "rate.csv", "--sample-rate", "4"]);
    let expl = ok(
        d.path(),
        &["allan", "rate.csv", "--sample-rate", "4", "--data", "rate"],
    );
    assert_eq!(dflt.stdout, expl.stdout);
}

/// The rate/angle pair of [`data_rate_equals_angle_of_its_integral`] as
/// files `rate.csv` and `angle.csv` (10 Hz, 60 s), for `--json` runs.
fn rate_angle_pair(d: &Path) {
    let tau0 = 0.1;
    let rate = signal(600, 17, &[]);
    let mut angle = vec![0.0];
    for r in &rate {
        let last = *angle.last().expect("one value");
        angle.push(last + r * tau0);
    }
    write_rate_csv(d, "rate.csv", &rate);
    write_rate_csv(d, "angle.csv", &angle);
}

/// The noise terms of `--data angle` equal those of the rate it integrates.
#[test]
fn data_angle_json_noise_terms_equal_rate() {
    let d = tmp();
    rate_angle_pair(d.path());
    let r = fit(d.path(), "rate.csv", &["--sample-rate", "10"]);
    let a = fit(
        d.path(),
        "angle.csv",
        &["--sample-rate", "10", "--data", "angle"],
    );
    check_terms(&a);
    assert!(a["arw_deg_sqrt_h"].is_number(), "{}", a["unsupported"]);
    for k in TERMS {
        for b in ["", "_lo", "_hi"] {
            let key = format!("{k}{b}");
            match (r[&key].as_f64(), a[&key].as_f64()) {
                (Some(x), Some(y)) => assert_close(x, y, 1e-9, &key),
                (x, y) => assert_eq!(x, y, "{key}"),
            }
        }
    }
}

/// CLI.md lists `bias_stability_deg_h` among the FIT.json keys; from angle
/// data the 10 s mean rates are (x[k + 10/τ0] − x[k])/10 s, the same as
/// for the rate it integrates.
#[test]
fn data_angle_json_has_bias_stability() {
    let d = tmp();
    rate_angle_pair(d.path());
    let r = fit(d.path(), "rate.csv", &["--sample-rate", "10"]);
    let a = fit(
        d.path(),
        "angle.csv",
        &["--sample-rate", "10", "--data", "angle"],
    );
    assert!(
        a.get("bias_stability_deg_h").is_some(),
        "bias_stability_deg_h missing for angle input"
    );
    assert_close(
        f(&a["bias_stability_deg_h"]),
        f(&r["bias_stability_deg_h"]),
        1e-9,
        "bias stability from angle = from rate",
    );
}

/// `--dev` picks the deviation: the kinds give different curves of the
/// same record (each is checked against Stable32 above), and
/// tdev = τ·mdev/√3 (NIST SP 1065 §5.2.6).
#[test]
fn dev_kinds_differ_and_tdev_is_tau_mdev_over_sqrt3() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(600, 11, &[]));
    let mut curves = Vec::new();
    for kind in KINDS {
        curves.push((
            kind,
            curve_stdout(d.path(), &["r.csv", "--sample-rate", "2", "--dev", kind]),
        ));
    }
    for (i, (ka, a)) in curves.iter().enumerate() {
        for (kb, b) in &curves[i + 1..] {
            let n = a.len().min(b.len());
            assert!(
                (0..n).any(|r| a.col("dev")[r] != b.col("dev")[r]),
                "{ka} and {kb} give the same curve"
            );
        }
    }
    let mdev = &curves[2].1;
    let tdev = &curves[5].1;
    assert_eq!(mdev.text("m"), tdev.text("m"));
    for ((t, m), td) in mdev
        .col("tau")
        .iter()
        .zip(mdev.col("dev"))
        .zip(tdev.col("dev"))
    {
        assert_close(td, t * m / 3f64.sqrt(), 1e-12, "tdev = tau mdev / sqrt 3");
    }
}

/// `--taus`: octave m = 1, 2, 4, …; decade 1, 2, 4 × 10^k; all every m;
/// log:N N log-spaced per decade without duplicates; each grid stops at the
/// last m with at least one term.
#[test]
fn taus_grids_give_the_m_of_cli_md() {
    let d = tmp();
    let n_rate = 3000usize;
    write_rate_csv(d.path(), "r.csv", &signal(n_rate, 3, &[]));
    let p = n_rate + 1;
    for kind in KINDS {
        let max_m = (1..=p)
            .take_while(|&m| terms(kind, p, m) >= 1)
            .last()
            .expect("m = 1 has terms");
        let run = |grid: &str| {
            let c = curve_stdout(
                d.path(),
                &[
                    "r.csv",
                    "--sample-rate",
                    "10",
                    "--dev",
                    kind,
                    "--taus",
                    grid,
                ],
            );
            for ((m, n), t) in ms(&c).iter().zip(ns(&c)).zip(c.col("tau")) {
                assert_eq!(n as i64, terms(kind, p, *m), "{kind} {grid} m {m}: n");
                assert_close(t, *m as f64 / 10.0, 1e-12, "tau = m tau0");
            }
            ms(&c)
        };
        let octave: Vec<usize> = (0..)
            .map(|k| 1usize << k)
            .take_while(|&m| m <= max_m)
            .collect();
        assert_eq!(run("octave"), octave, "{kind} octave");
        let mut decade = Vec::new();
        'd: for k in 0.. {
            for a in [1, 2, 4] {
                let m = a * 10usize.pow(k);
                if m > max_m {
                    break 'd;
                }
                decade.push(m);
            }
        }
        assert_eq!(run("decade"), decade, "{kind} decade");
        let all: Vec<usize> = (1..=max_m).collect();
        if kind == "oadev" || kind == "hdev" {
            // every m, up to the last with a term
            assert_eq!(run("all"), all, "{kind} all");
        }
        for per in [1u32, 3, 10] {
            let mut want: Vec<usize> = Vec::new();
            for k in 0.. {
                let m = 10f64.powf(f64::from(k) / f64::from(per)).round() as usize;
                if m > max_m {
                    break;
                }
                if want.last() != Some(&m) {
                    want.push(m);
                }
            }
            let got = run(&format!("log:{per}"));
            assert_eq!(got, want, "{kind} log:{per}");
        }
    }
    // the default grid is octave
    let dflt = ok(d.path(), &["allan", "r.csv", "--sample-rate", "10"]);
    let oct = ok(
        d.path(),
        &["allan", "r.csv", "--sample-rate", "10", "--taus", "octave"],
    );
    assert_eq!(dflt.stdout, oct.stdout);
}

/// An explicit list is in seconds, each rounded to the nearest whole m;
/// tau is then m·τ0, and the last m may have a single term.
#[test]
fn taus_explicit_seconds_round_to_whole_m() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(100, 5, &[]));
    let c = curve_stdout(
        d.path(),
        &[
            "r.csv",
            "--sample-rate",
            "10",
            "--taus",
            "0.1,0.33,1,2.04,4.96",
        ],
    );
    assert_eq!(ms(&c), [1, 3, 10, 20, 50]);
    assert_eq!(ns(&c), [99, 95, 81, 61, 1], "oadev terms N + 1 − 2m");
    for (t, m) in c.col("tau").iter().zip(ms(&c)) {
        assert_close(*t, m as f64 * 0.1, 1e-12, "tau = m tau0");
    }
    // the same m as the grid gives the same values (alpha, and with it the
    // bounds, of the last m, with a single term, comes from the nearest
    // earlier identified tau of the grid: it may differ between grids)
    let all = curve_stdout(d.path(), &["r.csv", "--sample-rate", "10", "--taus", "all"]);
    for (i, m) in ms(&c).iter().enumerate() {
        let j = ms(&all).iter().position(|x| x == m).expect("m in all");
        let cols = if *m == 50 { 3 } else { 7 };
        assert_eq!(c.rows[i][..cols], all.rows[j][..cols], "m {m}");
        assert_eq!(c.rows[i][4], all.rows[j][4], "m {m}: dev");
    }
}

/// `--ci`: the default is 0.683 (Stable32); a wider level gives wider
/// bounds around the same deviation; the noise-term bounds stay at 95 %.
#[test]
fn ci_wider_level_gives_wider_bounds() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &[
            "--duration",
            "600",
            "--sample-rate",
            "10",
            "--arw",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "2",
        ],
    );
    let at = |ci: Option<&str>, j: &str| {
        let mut v = vec!["allan", "rec.csv", "--scale", "34000", "--json", j];
        if let Some(ci) = ci {
            v.extend(["--ci", ci]);
        }
        let r = ok(d.path(), &v);
        (Csv::parse(&r.stdout_str()), json(&d.path().join(j)))
    };
    let (dflt, jd) = at(None, "d.json");
    let (c683, j683) = at(Some("0.683"), "a.json");
    let (c95, j95) = at(Some("0.95"), "b.json");
    let (c50, _) = at(Some("0.5"), "c.json");
    assert_eq!(dflt.rows, c683.rows, "default --ci is 0.683");
    assert_eq!(f(&jd["ci"]), 0.683);
    assert_eq!(f(&j95["ci"]), 0.95);
    assert_eq!(c683.text("dev"), c95.text("dev"));
    assert_eq!(c683.text("dev"), c50.text("dev"));
    let (lo, hi, dev) = (c683.col("lo"), c683.col("hi"), c683.col("dev"));
    let (lo95, hi95) = (c95.col("lo"), c95.col("hi"));
    let (lo50, hi50) = (c50.col("lo"), c50.col("hi"));
    for i in 0..dev.len() {
        assert!(
            lo95[i] < lo50[i] && lo50[i] < dev[i] && dev[i] < hi50[i] && hi50[i] < hi95[i],
            "row {i}: 95 % [{}, {}] ⊃ 50 % [{}, {}] ∋ {}",
            lo95[i],
            hi95[i],
            lo50[i],
            hi50[i],
            dev[i]
        );
        assert!(lo95[i] < lo[i] && lo[i] < lo50[i], "row {i}: lo ordered");
        assert!(hi50[i] < hi[i] && hi[i] < hi95[i], "row {i}: hi ordered");
    }
    for k in TERMS {
        for b in ["", "_lo", "_hi"] {
            let key = format!("{k}{b}");
            assert_eq!(j683[&key], j95[&key], "{key} does not depend on --ci");
        }
    }
}

/// `-o FILE` writes exactly what standard output (the default, or `-o -`)
/// gets; nothing else is written.
#[test]
fn output_file_equals_stdout() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(500, 9, &[]));
    let s = ok(d.path(), &["allan", "r.csv", "--sample-rate", "5"]);
    let dash = ok(
        d.path(),
        &["allan", "r.csv", "--sample-rate", "5", "-o", "-"],
    );
    assert_eq!(s.stdout, dash.stdout);
    let before = listing(d.path());
    let f = ok(
        d.path(),
        &["allan", "r.csv", "--sample-rate", "5", "--output", "c.csv"],
    );
    assert!(f.stdout.is_empty(), "nothing on stdout with -o FILE");
    assert_eq!(fs::read(d.path().join("c.csv")).expect("c.csv"), s.stdout);
    let mut after = listing(d.path());
    after.remove("c.csv");
    assert_eq!(before, after, "only c.csv is new");
    // numbers read back to the same f64 (shortest round trip)
    let c = Csv::read(&d.path().join("c.csv"));
    for (t, v) in c.text("dev").iter().zip(c.col("dev")) {
        assert_eq!(*t, num(v));
    }
}

/// FIT.json carries every key of CLI.md; no NaN anywhere; null terms have a
/// reason; bias stability is the GJB std of 10 s means.
#[test]
fn json_keys_and_no_nan() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &[
            "--duration",
            "1200",
            "--sample-rate",
            "10",
            "--arw",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "4",
        ],
    );
    let j = fit(d.path(), "rec.csv", &[]);
    no_nan(&j);
    for k in TERMS {
        for b in ["", "_lo", "_hi"] {
            assert!(j.get(format!("{k}{b}")).is_some(), "key {k}{b}");
        }
    }
    for k in ["unsupported", "bias_stability_deg_h", "fit_method"] {
        assert!(j.get(k).is_some(), "key {k}");
    }
    assert!(j["fit_method"].as_str().is_some_and(|s| s.contains("952")));
    check_terms(&j);
    // GJB bias stability from the record itself
    let rate = Csv::read(&d.path().join("rec.csv")).col("rate");
    let means: Vec<f64> = rate.chunks_exact(100).map(mean).collect();
    assert_eq!(means.len(), 120);
    assert_close(
        f(&j["bias_stability_deg_h"]),
        var(&means).sqrt() * LSB_DEG_H,
        1e-9,
        "bias stability of 10 s means, deg/h",
    );
    // a record shorter than two 10 s windows: null, not NaN
    write_rate_csv(d.path(), "short.csv", &signal(150, 1, &[]));
    let s = fit(d.path(), "short.csv", &["--sample-rate", "10"]);
    assert!(s["bias_stability_deg_h"].is_null());
    no_nan(&s);
    check_terms(&s);
}

/// No NaN or infinity anywhere in a JSON value, not even spelled as text.
#[track_caller]
fn no_nan(v: &Value) {
    match v {
        Value::Number(n) => assert!(n.as_f64().is_some_and(f64::is_finite), "{n}"),
        Value::String(s) => {
            let l = s.trim().to_lowercase();
            assert!(
                !["nan", "inf", "-inf", "infinity", "-infinity"].contains(&l.as_str()),
                "a non-finite number as text: {s:?}"
            );
        }
        Value::Array(a) => a.iter().for_each(no_nan),
        Value::Object(o) => o.values().for_each(no_nan),
        Value::Bool(_) | Value::Null => {}
    }
}

/// `--plot x.png` is a PNG; `--plot x.svg` an SVG with axis labels in
/// units (deg/h when the unit is known, the input unit otherwise).
#[test]
fn plot_png_and_svg() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &[
            "--duration",
            "600",
            "--sample-rate",
            "10",
            "--arw",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "1",
        ],
    );
    ok(
        d.path(),
        &[
            "allan", "rec.csv", "--scale", "34000", "--plot", "a.png", "-o", "c.csv",
        ],
    );
    let png = fs::read(d.path().join("a.png")).expect("a.png");
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "PNG magic bytes");
    assert!(png.len() > 1000);
    ok(
        d.path(),
        &[
            "allan", "rec.csv", "--scale", "34000", "--plot", "a.svg", "-o", "c.csv",
        ],
    );
    let svg = fs::read_to_string(d.path().join("a.svg")).expect("a.svg");
    assert!(svg.contains("<svg"), "an SVG document");
    assert!(svg.trim_end().ends_with("</svg>"));
    let texts = svg_texts(&svg);
    assert!(
        texts.iter().any(|t| t.contains("averaging time τ (s)")),
        "x label with seconds: {texts:?}"
    );
    assert!(
        texts
            .iter()
            .any(|t| t.contains("oadev") && t.contains("deg/h")),
        "y label with deg/h: {texts:?}"
    );
    // unknown unit: the input unit; another deviation: its name
    ok(
        d.path(),
        &[
            "allan", "rec.csv", "--dev", "mdev", "--plot", "b.svg", "-o", "c.csv",
        ],
    );
    let texts = svg_texts(&fs::read_to_string(d.path().join("b.svg")).expect("b.svg"));
    assert!(
        texts
            .iter()
            .any(|t| t.contains("mdev") && t.contains("LSB")),
        "y label with LSB: {texts:?}"
    );
}

/// Issue 9, figures: the title names the file, its duration and rate;
/// the bounds are a shaded band; the legend's term samples are dashed like
/// their lines; ticks read 10ⁿ; a right axis in deg/h when the unit is
/// known (none for deg/h input); colours from the Okabe–Ito palette.
#[test]
fn plot_title_band_dashed_legend_and_deg_h_axis() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &[
            "--duration",
            "3600",
            "--sample-rate",
            "10",
            "--arw",
            "0.01",
            "--bias-instability",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "2",
        ],
    );
    ok(
        d.path(),
        &[
            "allan", "rec.csv", "--scale", "34000", "--plot", "a.svg", "-o", "c.csv",
        ],
    );
    let svg = fs::read_to_string(d.path().join("a.svg")).expect("a.svg");
    let texts = svg_texts(&svg);
    let has = |t: &str| texts.iter().any(|x| x == t);
    assert!(
        has("oadev of rec.csv: 3600 s at 10 Hz (36000 samples)"),
        "{texts:?}"
    );
    assert!(
        has("oadev (LSB)") && has("oadev (deg/h)"),
        "both axes: {texts:?}"
    );
    assert!(has("10⁰") && has("10¹"), "10ⁿ ticks: {texts:?}");
    for t in &texts {
        let c: Vec<char> = t.chars().collect();
        let e_form = c.windows(3).any(|w| {
            w[0].is_ascii_digit() && w[1] == 'e' && (w[2].is_ascii_digit() || w[2] == '-')
        });
        assert!(!e_form, "no 1.0e-1 labels: {t:?}");
    }
    assert!(
        svg.contains("<polygon opacity=\"0.2\" fill=\"#0072B2\""),
        "the bounds as a shaded band"
    );
    assert!(has("68.3 % confidence bounds"), "{texts:?}");
    // the ARW line and its legend sample are dashes: many short pieces in
    // vermillion (the line's dashes plus at least three in the legend)
    let arw = svg.matches("stroke=\"#D55E00\" stroke-width=\"2\"").count();
    assert!(arw > 10, "dashed ARW line: {arw}");
    assert!(
        !svg.contains("href") && !svg.contains("url("),
        "self-contained"
    );
    // deg/h input: the left axis is deg/h already, no right axis
    let csv = fs::read_to_string(d.path().join("rec.csv")).expect("rec.csv");
    let mut degh = String::from("t,rate\n");
    for line in csv.lines().skip(1) {
        let (t, v) = line.split_once(',').expect("t,rate");
        let v: f64 = v.parse().expect("f64");
        degh.push_str(&format!("{t},{}\n", v * 3600.0 / 34000.0));
    }
    fs::write(d.path().join("degh.csv"), degh).expect("degh.csv");
    let texts = plot_texts(d.path(), "degh.csv", &["--unit", "deg/h"]);
    assert_eq!(
        texts.iter().filter(|t| t.contains("(deg/h)")).count(),
        1,
        "one axis in deg/h: {texts:?}"
    );
}

/// Issue 7, item 1: `--scale 1e-303` puts the deviation in °/h near
/// 1e307, where the doubled upper end of the axis overflowed and plotters'
/// tick search never ended. The plot is drawn, its tick labels in °/h.
#[test]
fn plot_of_a_curve_near_the_largest_f64_ends() {
    let d = tmp();
    simulate(
        d.path(),
        "static.csv",
        None,
        &[
            "--duration",
            "60",
            "--sample-rate",
            "100",
            "--arw",
            "0.005",
            "--bias-instability",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "3",
        ],
    );
    for plot in ["a.svg", "a.png"] {
        ok_within(
            d.path(),
            &[
                "allan",
                "static.csv",
                "--scale",
                "1e-303",
                "-o",
                "c.csv",
                "--plot",
                plot,
            ],
            60,
        );
    }
    let png = fs::read(d.path().join("a.png")).expect("a.png");
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
    let texts = svg_texts(&fs::read_to_string(d.path().join("a.svg")).expect("a.svg"));
    assert!(
        texts
            .iter()
            .any(|t| ["10³⁰⁵", "10³⁰⁶", "10³⁰⁷", "10³⁰⁸"].contains(&t.as_str())),
        "right axis ticks in deg/h near 1e307: {texts:?}"
    );
    assert!(
        texts.iter().any(|t| t == "oadev (deg/h)"),
        "the right axis in deg/h: {texts:?}"
    );
    assert!(
        texts.iter().any(|t| t == "10⁰"),
        "x ticks unchanged: {texts:?}"
    );
    assert!(!texts.iter().any(|t| t.contains("inf") || t.contains("NaN")));
}

/// Issue 7, item 12: constant input is valid (the curve is zero); with
/// `--plot` the run succeeds, writes the curve and FIT.json, writes no
/// figure (nor an empty file, nor a temporary one) and says so in one note.
#[test]
fn plot_of_constant_data_is_skipped_with_a_note() {
    let d = tmp();
    write_rate_csv(d.path(), "const.csv", &[5.0; 64]);
    for plot in ["p.png", "p.svg"] {
        let r = ok_within(
            d.path(),
            &[
                "allan",
                "const.csv",
                "--sample-rate",
                "1",
                "--scale",
                "34000",
                "-o",
                "c.csv",
                "--json",
                "f.json",
                "--plot",
                plot,
            ],
            60,
        );
        let notes: Vec<&str> = r
            .stderr
            .lines()
            .filter(|l| l.starts_with("note:"))
            .collect();
        assert_eq!(
            notes,
            [format!(
                "note: const.csv: --plot {plot}: no figure written: the deviation is zero at every tau (constant input), nothing to draw on log axes"
            )],
            "stderr: {}",
            r.stderr
        );
        assert!(!r.stderr.contains("error"), "stderr: {}", r.stderr);
        let c = Csv::read(&d.path().join("c.csv"));
        assert!(c.len() >= 3);
        assert!(c.col("dev").iter().all(|&v| v == 0.0));
        let j = json(&d.path().join("f.json"));
        assert!(j["arw_deg_sqrt_h"].is_null());
        assert!(j["warnings"].is_array());
        assert_eq!(
            listing(d.path()),
            ["c.csv", "const.csv", "f.json"]
                .into_iter()
                .map(String::from)
                .collect(),
            "no figure, no temporary file"
        );
        fs::remove_file(d.path().join("c.csv")).unwrap();
        fs::remove_file(d.path().join("f.json")).unwrap();
    }
    let help = ok(d.path(), &["allan", "--help"]).stdout_str();
    assert!(help.contains("no figure is written"), "{help}");
}

/// The SVG's texts of `fogkit allan REC ARGS --plot p.svg`.
fn plot_texts(d: &Path, rec: &str, args: &[&str]) -> Vec<String> {
    let mut v = vec!["allan", rec, "--plot", "p.svg", "-o", "pc.csv"];
    v.extend(args);
    ok(d, &v);
    svg_texts(&fs::read_to_string(d.join("p.svg")).expect("p.svg"))
}

/// The number after `prefix` in the text that contains it.
#[track_caller]
fn number_after(texts: &[String], prefix: &str) -> f64 {
    let t = texts
        .iter()
        .find(|t| t.contains(prefix))
        .unwrap_or_else(|| panic!("no text with {prefix:?}: {texts:?}"));
    let rest = &t[t.find(prefix).expect("found") + prefix.len()..];
    let num: String = rest
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+'))
        .collect();
    num.parse()
        .unwrap_or_else(|e| panic!("{prefix:?} then {rest:?}: {e}"))
}

#[track_caller]
fn assert_3_digits(shown: f64, value: f64) {
    assert!(
        (shown - value).abs() <= 5e-3 * value.abs(),
        "shown {shown}, value {value}"
    );
}

/// The plot's values box: N, B with its floor 0.664·B, and the line value at
/// 1 s, equal (to the three digits shown) to FIT.json, in gyro units; the
/// term lines with their legend entries on oadev and adev, not on the other
/// deviations, and a note saying which.
#[test]
fn plot_values_box_and_term_lines_only_on_allan_axes() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &[
            "--duration",
            "36000",
            "--sample-rate",
            "2",
            "--arw",
            "0.01",
            "--bias-instability",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "1",
        ],
    );
    let j = fit(d.path(), "rec.csv", &[]);
    let n = j["arw_deg_sqrt_h"].as_f64().expect("N supported");
    let b = j["bias_instability_deg_h"].as_f64().expect("B supported");
    let factor = j["bias_instability_factor"].as_f64().expect("factor");
    for dev in ["oadev", "adev", "mdev", "tdev", "hdev", "ohdev", "totdev"] {
        let texts = plot_texts(d.path(), "rec.csv", &["--scale", "34000", "--dev", dev]);
        let has = |s: &str| texts.iter().any(|t| t.contains(s));
        assert!(has("N (angle random walk)"), "{dev}: {texts:?}");
        assert!(has("deg/√h"), "{dev}: N in deg/√h: {texts:?}");
        let only = |unit: &str| -> Vec<String> {
            let v: Vec<String> = texts
                .iter()
                .filter(|t| t.starts_with("= ") && t.ends_with(unit))
                .cloned()
                .collect();
            assert_eq!(v.len(), 1, "{dev}: one value in {unit}: {texts:?}");
            v
        };
        assert_3_digits(number_after(&only(" deg/√h"), "= "), n);
        assert_3_digits(number_after(&only(" deg/h"), "= "), b);
        assert_3_digits(number_after(&texts, "0.664·B = "), factor * b);
        let lo = j["arw_deg_sqrt_h_lo"].as_f64().expect("lo");
        assert_3_digits(number_after(&texts, "95 %: "), lo);
        // the ARW line at 1 s: N in deg/√h is N·60 deg/h there
        assert_3_digits(number_after(&texts, "at τ = 1 s: "), 60.0 * n);
        assert!(
            has("K (rate random walk)") && has("not supported"),
            "{texts:?}"
        );
        let legend = has("angle random walk (slope -1/2)");
        if dev == "oadev" || dev == "adev" {
            assert!(legend, "{dev}: term lines drawn: {texts:?}");
            assert!(
                has("bias instability (slope 0), floor 0.664·B"),
                "{texts:?}"
            );
            assert!(has("fitted model") && has("0.664·B"), "{texts:?}");
            assert!(has("and IEEE-952 terms"), "{texts:?}");
        } else {
            assert!(!legend, "{dev}: no oadev term lines: {texts:?}");
            assert!(!has("(slope") && !has("fitted model"), "{texts:?}");
            assert!(
                has(&format!(
                    "noise terms: fitted to the overlapping Allan deviation, not drawn on {dev} axes"
                )),
                "{dev}: the note: {texts:?}"
            );
            assert!(has("oadev ARW line at τ = 1 s"), "{texts:?}");
            assert!(!has("IEEE-952 terms"), "{texts:?}");
        }
    }
}

/// Without a known unit the values are in input units (LSB·√s, LSB); for
/// angle data the deviation, and so the values, are in the rate unit; a
/// record that supports no term plots, saying so.
#[test]
fn plot_values_in_input_units_and_no_supported_term() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &[
            "--duration",
            "600",
            "--sample-rate",
            "10",
            "--arw",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "1",
        ],
    );
    let texts = plot_texts(d.path(), "rec.csv", &[]);
    let has = |s: &str| texts.iter().any(|t| t.contains(s));
    assert!(has("LSB·√s") && has("ARW line at τ = 1 s"), "{texts:?}");
    assert!(!has("deg"), "{texts:?}");
    // the same record as integrated angle (LSB·s): the deviation is in LSB
    let csv = fs::read_to_string(d.path().join("rec.csv")).expect("rec.csv");
    let mut x = 0.0;
    let mut angle = String::from("angle\n0\n");
    for line in csv.lines().skip(1) {
        let v: f64 = line.rsplit(',').next().expect("rate").parse().expect("f64");
        x += v * 0.1;
        angle.push_str(&format!("{x}\n"));
    }
    fs::write(d.path().join("angle.csv"), angle).expect("angle.csv");
    let texts_a = plot_texts(
        d.path(),
        "angle.csv",
        &["--data", "angle", "--sample-rate", "10"],
    );
    let has_a = |s: &str| texts_a.iter().any(|t| t.contains(s));
    assert!(has_a("oadev (LSB)") && has_a("LSB·√s"), "{texts_a:?}");
    assert!(!has_a("LSB·s"), "{texts_a:?}");
    // 20 s: no term supported
    simulate(
        d.path(),
        "short.csv",
        None,
        &[
            "--duration",
            "20",
            "--sample-rate",
            "1",
            "--arw",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "1",
        ],
    );
    for dev in ["oadev", "mdev"] {
        let texts = plot_texts(d.path(), "short.csv", &["--scale", "34000", "--dev", dev]);
        let has = |s: &str| texts.iter().any(|t| t.contains(s));
        let unsupported = texts.iter().filter(|t| *t == "not supported").count();
        assert_eq!(unsupported, 3, "N, B, K: {texts:?}");
        assert!(!has("(slope") && !has("IEEE-952 terms"), "{texts:?}");
        if dev == "oadev" {
            assert!(has("none supported by this curve"), "{texts:?}");
        }
    }
}

fn svg_texts(svg: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        let after = &rest[i..];
        let Some(open_end) = after.find('>') else {
            break;
        };
        let Some(close) = after.find("</text>") else {
            break;
        };
        out.push(after[open_end + 1..close].trim().to_string());
        rest = &after[close + 7..];
    }
    out
}

/// Input flags: `--format f64le` reads the same record as the CSV; `--unit
/// deg/s|deg/h|rad/s` data give the same noise terms as LSB with `--scale`;
/// `--scale` does not change the curve (it is in input units); a `t` column
/// gives the sample rate.
#[test]
fn input_format_unit_scale_and_time_column() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &[
            "--duration",
            "1200",
            "--sample-rate",
            "10",
            "--arw",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "6",
        ],
    );
    let lsb = Csv::read(&d.path().join("rec.csv")).col("rate");
    // time column = --sample-rate
    let with_t = ok(d.path(), &["allan", "rec.csv"]);
    let with_fs = ok(
        d.path(),
        &[
            "allan",
            "rec.csv",
            "--time-column",
            "none",
            "--sample-rate",
            "10",
        ],
    );
    assert_eq!(with_t.stdout, with_fs.stdout, "t column gives 10 Hz");
    // binary f64le, LSB
    let bytes: Vec<u8> = lsb.iter().flat_map(|v| v.to_le_bytes()).collect();
    write(d.path(), "rec.bin", &bytes);
    let bin = ok(
        d.path(),
        &[
            "allan",
            "rec.bin",
            "--format",
            "f64le",
            "--sample-rate",
            "10",
        ],
    );
    assert_eq!(bin.stdout, with_t.stdout, "f64le = CSV");
    // --scale changes the JSON units, not the curve
    let scaled = ok(d.path(), &["allan", "rec.csv", "--scale", "34000"]);
    assert_eq!(scaled.stdout, with_t.stdout);
    let j_lsb = fit(d.path(), "rec.csv", &[]);
    let c_lsb = Csv::parse(&with_t.stdout_str());
    for (unit, k) in [
        ("deg/s", 1.0 / 34000.0),
        ("deg/h", 3600.0 / 34000.0),
        ("rad/s", (1.0f64 / 34000.0).to_radians()),
    ] {
        let vals: Vec<f64> = lsb.iter().map(|v| v * k).collect();
        let bytes: Vec<u8> = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
        write(d.path(), "u.f64", &bytes);
        let args = [
            "allan",
            "u.f64",
            "--format",
            "f64le",
            "--sample-rate",
            "10",
            "--unit",
            unit,
        ];
        let c = Csv::parse(&ok(d.path(), &args).stdout_str());
        assert_eq!(c.text("m"), c_lsb.text("m"), "{unit}");
        for (a, b) in c.col("dev").iter().zip(c_lsb.col("dev")) {
            assert_close(*a, b * k, 1e-9, &format!("{unit}: curve in input units"));
        }
        ok(
            d.path(),
            &[&args[..], &["--json", "u.json", "-o", "c.csv"]].concat(),
        );
        let j = json(&d.path().join("u.json"));
        check_terms(&j);
        for key in TERMS
            .iter()
            .flat_map(|t| [t.to_string(), format!("{t}_lo"), format!("{t}_hi")])
            .chain(["bias_stability_deg_h".to_string()])
        {
            match (j[&key].as_f64(), j_lsb[&key].as_f64()) {
                (Some(a), Some(b)) => assert_close(a, b, 1e-6, &format!("{unit}: {key}")),
                (a, b) => assert_eq!(a, b, "{unit}: {key}"),
            }
        }
    }
}

// ---------------------------------------------------------- simulator loop

/// ARW alone (10 Hz, 1 h): N recovered within ±5 % for several seeds, with
/// the truth inside the bounds; quantization, RRW and rate ramp (absent, or
/// their region not reached) are null with a reason; bias stability is what
/// `fogkit stats` reports for the same file.
#[test]
fn simulator_loop_arw_recovered_absent_terms_null() {
    let d = tmp();
    for seed in ["1", "2", "3"] {
        simulate(
            d.path(),
            "rec.csv",
            None,
            &[
                "--duration",
                "3600",
                "--sample-rate",
                "10",
                "--arw",
                "0.05",
                "--scale",
                "34000",
                "--seed",
                seed,
            ],
        );
        let j = fit(d.path(), "rec.csv", &[]);
        check_terms(&j);
        assert_recovered(&j, "arw_deg_sqrt_h", 0.05, 0.05);
        for t in ["quantization_deg", "rrw_deg_h_sqrt_h", "rate_ramp_deg_h2"] {
            assert_null_with_reason(&j, t);
        }
        // the same figure as `fogkit stats`
        let s = ok(
            d.path(),
            &[
                "stats", "rec.csv", "--scale", "34000", "--window", "10", "--json",
            ],
        );
        let sj: Value = serde_json::from_str(&s.stdout_str()).expect("stats JSON");
        let bs = f(&sj["bias_stability"][0]["bias_stability_deg_h"]);
        assert_close(f(&j["bias_stability_deg_h"]), bs, 1e-9, "allan vs stats");
        let text = ok(d.path(), &["stats", "rec.csv", "--scale", "34000"]).stdout_str();
        let line = text
            .lines()
            .find(|l| l.contains("bias stability (10 s"))
            .expect("a 10 s line");
        let printed: f64 = line
            .rsplit('(')
            .next()
            .and_then(|s| s.split_whitespace().next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("deg/h figure in {line:?}"));
        assert!(
            (printed - bs).abs() <= 1e-6 * bs.max(1.0),
            "stats prints {printed}, allan {bs}"
        );
    }
}

/// ARW alone: the curve never flattens, so bias instability must be null
/// with a reason for every seed (CLI.md: null where the curve does not
/// support the term).
#[test]
fn simulator_loop_arw_only_has_no_bias_instability() {
    let d = tmp();
    for seed in ["1", "2", "3", "4", "5"] {
        simulate(
            d.path(),
            "rec.csv",
            None,
            &[
                "--duration",
                "3600",
                "--sample-rate",
                "10",
                "--arw",
                "0.05",
                "--scale",
                "34000",
                "--seed",
                seed,
            ],
        );
        let j = fit(d.path(), "rec.csv", &[]);
        assert!(
            j["bias_instability_deg_h"].is_null(),
            "seed {seed}: bias_instability_deg_h = {} [{}, {}] on an ARW-only record",
            j["bias_instability_deg_h"],
            j["bias_instability_deg_h_lo"],
            j["bias_instability_deg_h_hi"]
        );
        assert_null_with_reason(&j, "bias_instability_deg_h");
    }
}

/// ARW + bias instability (2 Hz, 10 h): N within ±5 %, B within ±25 % with
/// the truth inside its bounds; RRW and rate ramp null with a reason.
#[test]
fn simulator_loop_arw_and_bias_instability() {
    let d = tmp();
    for seed in ["1", "4"] {
        simulate(
            d.path(),
            "rec.csv",
            None,
            &[
                "--duration",
                "36000",
                "--sample-rate",
                "2",
                "--arw",
                "0.01",
                "--bias-instability",
                "0.05",
                "--scale",
                "34000",
                "--seed",
                seed,
            ],
        );
        let j = fit(d.path(), "rec.csv", &[]);
        check_terms(&j);
        assert_recovered(&j, "arw_deg_sqrt_h", 0.01, 0.05);
        assert_recovered(&j, "bias_instability_deg_h", 0.05, 0.25);
        for t in ["quantization_deg", "rrw_deg_h_sqrt_h", "rate_ramp_deg_h2"] {
            assert_null_with_reason(&j, t);
        }
    }
}

/// ARW + rate random walk (2 Hz, 10 h): N within ±5 %, K within ±15 % with
/// the truth inside its bounds.
#[test]
fn simulator_loop_arw_and_rrw() {
    let d = tmp();
    for seed in ["2", "5"] {
        simulate(
            d.path(),
            "rec.csv",
            None,
            &[
                "--duration",
                "36000",
                "--sample-rate",
                "2",
                "--arw",
                "0.01",
                "--rrw",
                "1",
                "--scale",
                "34000",
                "--seed",
                seed,
            ],
        );
        let j = fit(d.path(), "rec.csv", &[]);
        check_terms(&j);
        assert_recovered(&j, "arw_deg_sqrt_h", 0.01, 0.05);
        assert_recovered(&j, "rrw_deg_h_sqrt_h", 1.0, 0.15);
        assert_null_with_reason(&j, "quantization_deg");
    }
}

// ------------------------------------------------------------ closed forms

/// White rate noise (`simulate --arw` only): oadev slope −1/2 in log-log,
/// and the level σ/√m with σ the std of the simulated noise (TRUTH.csv).
#[test]
fn closed_form_white_rate_noise_slope_minus_half() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        Some("truth.csv"),
        &[
            "--duration",
            "3600",
            "--sample-rate",
            "10",
            "--arw",
            "0.05",
            "--scale",
            "34000",
            "--seed",
            "8",
        ],
    );
    let sigma = var(&Csv::read(&d.path().join("truth.csv")).col("noise")).sqrt();
    let c = curve(d.path(), &["rec.csv"]);
    let slope = loglog_slope(&c, |m| m <= 2048);
    assert!((slope + 0.5).abs() < 0.03, "white rate noise slope {slope}");
    for ((m, dev), n) in ms(&c).iter().zip(c.col("dev")).zip(ns(&c)) {
        if *m <= 64 {
            let want = sigma / (*m as f64).sqrt();
            assert!(
                (dev / want - 1.0).abs() < 0.03,
                "m {m}: oadev {dev} vs σ/√m {want} ({n} terms)"
            );
        }
    }
    // ARW from the same closed form: N = σ·√τ0, in deg/√h
    let n_deg = sigma * LSB_DEG_H * 0.1f64.sqrt() / 60.0;
    assert!((n_deg / 0.05 - 1.0).abs() < 0.01, "simulated N {n_deg}");
}

/// Random-walk rate (`simulate --rrw` only): slope +1/2, and the level
/// K·√(τ/3) of IEEE 952.
#[test]
fn closed_form_random_walk_rate_slope_plus_half() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &[
            "--duration",
            "3600",
            "--sample-rate",
            "10",
            "--rrw",
            "2",
            "--scale",
            "34000",
            "--seed",
            "5",
        ],
    );
    let c = curve(d.path(), &["rec.csv"]);
    let slope = loglog_slope(&c, |m| (8..=2048).contains(&m));
    assert!((slope - 0.5).abs() < 0.1, "random-walk rate slope {slope}");
    // level: σ(τ) = K √(τ/3), K in deg/h/√s = 2/60
    for ((m, t), dev) in ms(&c).iter().zip(c.col("tau")).zip(c.col("dev")) {
        if (8..=512).contains(m) {
            let want = 2.0 / 60.0 * (t / 3.0).sqrt() / LSB_DEG_H;
            assert!(
                (dev / want - 1.0).abs() < 0.2,
                "m {m}: oadev {dev} LSB vs K√(τ/3) {want}"
            );
        }
    }
}

/// White rate noise from an independent generator (not the simulator):
/// slope −1/2 for every deviation but tdev (white FM: τ^−1/2 for the
/// Allan, modified, Hadamard and total deviations, NIST SP 1065 Table 5);
/// its running sum (random-walk rate) gives +1/2 and the discrete closed
/// form σ²(2m² + 1)/(6m).
#[test]
fn closed_form_white_rate_noise_every_kind() {
    let d = tmp();
    let mut rng = Rng::new(42);
    let x: Vec<f64> = (0..20_000).map(|_| rng.normal()).collect();
    write_rate_csv(d.path(), "w.csv", &x);
    for kind in ["oadev", "adev", "mdev", "hdev", "ohdev", "totdev"] {
        let c = curve_stdout(d.path(), &["w.csv", "--sample-rate", "1", "--dev", kind]);
        let slope = loglog_slope(&c, |m| (4..=256).contains(&m));
        assert!((slope + 0.5).abs() < 0.06, "{kind}: slope {slope}");
    }
    // and a random walk of it: +1/2
    let mut acc = 0.0;
    let rw: Vec<f64> = x
        .iter()
        .map(|v| {
            acc += v;
            acc
        })
        .collect();
    write_rate_csv(d.path(), "rw.csv", &rw);
    let c = curve_stdout(d.path(), &["rw.csv", "--sample-rate", "1"]);
    let slope = loglog_slope(&c, |m| (8..=512).contains(&m));
    assert!((slope - 0.5).abs() < 0.1, "random walk slope {slope}");
    // discrete random walk: AVAR(m) = σ²(2m² + 1)/(6m)
    for (m, dev) in ms(&c).iter().zip(c.col("dev")) {
        if *m <= 64 {
            let m = *m as f64;
            let want = ((2.0 * m * m + 1.0) / (6.0 * m)).sqrt();
            assert!((dev / want - 1.0).abs() < 0.15, "m {m}: {dev} vs {want}");
        }
    }
}

// --------------------------------------------------------------- bad input

/// The arguments of a run that would write every output.
fn all_outputs<'a>(input: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "allan",
        input,
        "-o",
        "curve.csv",
        "--json",
        "fit.json",
        "--plot",
        "plot.png",
        "--scale",
        "34000",
    ];
    v.extend(extra);
    v
}

/// A usage error (clap's layout is allowed, CLI.md): exit 2, the first
/// line `error: ...` with every needle, and no file created or changed.
fn bad_usage(dir: &Path, args: &[&str], needles: &[&str]) {
    let before = listing(dir);
    let r = run(dir, args);
    assert_eq!(r.code, Some(2), "fogkit {args:?}: {}", r.stderr);
    let first = r.stderr.lines().next().unwrap_or("");
    assert!(first.starts_with("error: "), "fogkit {args:?}: {first:?}");
    for n in needles {
        assert!(first.contains(n), "fogkit {args:?}: {first:?} lacks {n:?}");
    }
    assert!(r.stdout.is_empty(), "nothing on stdout");
    assert_eq!(before, listing(dir), "fogkit {args:?} left files");
}

#[test]
fn bad_too_few_samples_gives_the_minimum() {
    let d = tmp();
    write_rate_csv(d.path(), "one.csv", &[1.0]);
    write_rate_csv(d.path(), "two.csv", &[1.0, 2.0]);
    for kind in ["oadev", "adev", "mdev", "tdev", "totdev"] {
        bad(
            d.path(),
            &all_outputs("one.csv", &["--sample-rate", "1", "--dev", kind]),
            &[
                "one.csv",
                "too few samples",
                kind,
                "1 rate samples",
                "at least 2",
            ],
        );
        bad(
            d.path(),
            &all_outputs(
                "two.csv",
                &["--sample-rate", "1", "--dev", kind, "--data", "angle"],
            ),
            &[
                "two.csv",
                "too few samples",
                "2 angle samples",
                "at least 3",
            ],
        );
    }
    for kind in ["hdev", "ohdev"] {
        bad(
            d.path(),
            &all_outputs("two.csv", &["--sample-rate", "1", "--dev", kind]),
            &[
                "two.csv",
                "too few samples",
                kind,
                "2 rate samples",
                "at least 3",
            ],
        );
    }
    // the minimum is enough
    let c = curve(d.path(), &["two.csv", "--sample-rate", "1"]);
    assert_eq!(ns(&c), [1], "oadev of 2 rates: one term");
}

#[test]
fn bad_tau_below_sample_period_or_beyond_record() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(100, 2, &[]));
    for t in ["0.01", "0.04", "1,0.01,2"] {
        bad(
            d.path(),
            &all_outputs("r.csv", &["--sample-rate", "10", "--taus", t]),
            &["r.csv", "below the sample period", "0.1 s"],
        );
    }
    for (t, kind) in [
        ("5.1", "oadev"),
        ("1,100", "oadev"),
        ("3.4", "mdev"),
        ("1e6", "totdev"),
    ] {
        bad(
            d.path(),
            &all_outputs(
                "r.csv",
                &["--sample-rate", "10", "--taus", t, "--dev", kind],
            ),
            &["r.csv", "beyond the record", kind, "at most"],
        );
    }
}

/// The issue: "a tau below the sample period" is bad input. 0.06 s at
/// 10 Hz is below the 0.1 s period, yet it is rounded to m = 1 (tau 0.1 s)
/// while 0.04 s is rejected as "below the sample period".
#[test]
fn bad_tau_just_below_sample_period_rounding_to_m1() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(100, 2, &[]));
    bad(
        d.path(),
        &all_outputs("r.csv", &["--sample-rate", "10", "--taus", "0.06"]),
        &["r.csv", "below the sample period", "0.1 s"],
    );
}

#[test]
fn bad_ci_outside_0_1() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(100, 2, &[]));
    for ci in ["0", "1", "1.5", "-0.1", "NaN"] {
        bad(
            d.path(),
            &all_outputs("r.csv", &["--sample-rate", "10", "--ci", ci]),
            &["--ci", "between 0 and 1"],
        );
    }
    bad_usage(
        d.path(),
        &all_outputs("r.csv", &["--sample-rate", "10", "--ci", "high"]),
        &["--ci"],
    );
}

#[test]
fn bad_no_sample_rate_and_no_time_column() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(100, 2, &[]));
    bad(
        d.path(),
        &all_outputs("r.csv", &[]),
        &["r.csv", "sample rate", "--sample-rate"],
    );
    // a time column ignored is no time column
    write_t_rate_csv(d.path(), "t.csv", &signal(100, 2, &[]), 10.0);
    bad(
        d.path(),
        &all_outputs("t.csv", &["--time-column", "none"]),
        &["t.csv", "sample rate"],
    );
    let bytes: Vec<u8> = signal(100, 2, &[])
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    write(d.path(), "r.bin", &bytes);
    bad(
        d.path(),
        &all_outputs("r.bin", &["--format", "f64le"]),
        &["r.bin", "sample rate"],
    );
}

#[test]
fn bad_json_with_unknown_unit() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(100, 2, &[]));
    // lsb (the default) without --scale
    for extra in [&[][..], &["--unit", "lsb"][..]] {
        let mut v = vec![
            "allan",
            "r.csv",
            "--sample-rate",
            "10",
            "--json",
            "fit.json",
            "-o",
            "c.csv",
        ];
        v.extend(extra);
        bad(d.path(), &v, &["--json", "unit", "--scale"]);
    }
    // the curve alone needs no unit
    curve(d.path(), &["r.csv", "--sample-rate", "10"]);
}

#[test]
fn bad_plot_extension() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(100, 2, &[]));
    for p in ["plot.jpg", "plot", "plot.pdf"] {
        bad(
            d.path(),
            &[
                "allan",
                "r.csv",
                "--sample-rate",
                "10",
                "--plot",
                p,
                "-o",
                "c.csv",
                "--json",
                "f.json",
                "--scale",
                "34000",
            ],
            &[p, "--plot", ".png", ".svg"],
        );
    }
}

#[test]
fn bad_dev_kind() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(100, 2, &[]));
    bad_usage(
        d.path(),
        &all_outputs("r.csv", &["--sample-rate", "10", "--dev", "allan"]),
        &["--dev", "allan", "oadev", "totdev"],
    );
}

#[test]
fn bad_taus_grid() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(100, 2, &[]));
    for (t, needle) in [
        ("log:0", "log:0"),
        ("garbage", "garbage"),
        ("log:x", "log:x"),
        ("log:", "log:"),
        ("1,,2", "1,,2"),
        ("0", "positive"),
        ("nan", "positive"),
        ("inf", "positive"),
        ("--taus=-1", "positive"),
    ] {
        let mut v = all_outputs("r.csv", &["--sample-rate", "10"]);
        if t.starts_with("--taus=") {
            v.push(t); // a negative number needs the = form
        } else {
            v.extend(["--taus", t]);
        }
        bad(d.path(), &v, &["--taus", needle]);
    }
}

#[test]
fn bad_input_leaves_an_existing_output_unchanged() {
    let d = tmp();
    write_rate_csv(d.path(), "r.csv", &signal(100, 2, &[]));
    write(d.path(), "curve.csv", "old curve\n");
    write(d.path(), "fit.json", "{\"old\": true}\n");
    // `bad` checks that both files are byte-for-byte unchanged
    bad(
        d.path(),
        &all_outputs("r.csv", &["--sample-rate", "10", "--taus", "100"]),
        &["beyond the record"],
    );
}

// --------------------------------------------------------------- time base

/// The record: 90 s at 100 Hz (seed 3) with 100 rows, 1 s, left
/// out in the middle (data rows 4500..4600, lines 4502..4601).
fn gapped_record(d: &Path) {
    simulate(
        d,
        "s.csv",
        None,
        &[
            "--duration",
            "90",
            "--sample-rate",
            "100",
            "--arw",
            "0.005",
            "--scale",
            "34000",
            "--seed",
            "3",
        ],
    );
    let text = fs::read_to_string(d.join("s.csv")).unwrap();
    let kept: Vec<&str> = text
        .lines()
        .enumerate()
        .filter(|(i, _)| !(4501..4601).contains(i))
        .map(|(_, l)| l)
        .collect();
    assert_eq!(kept.len(), 1 + 8900);
    write(d, "g.csv", kept.join("\n") + "\n");
}

/// A 1 s gap does not move τ0: the taus are 0.01 × 2^k exactly, the gap is
/// reported, and the curve is the one `--sample-rate 100` gives the same
/// samples without their timestamps.
#[test]
fn a_gap_in_the_time_column_keeps_tau0() {
    let d = tmp();
    gapped_record(d.path());
    let r = ok(
        d.path(),
        &[
            "allan", "g.csv", "--scale", "34000", "--json", "fit.json", "-o", "c.csv",
        ],
    );
    let c = Csv::read(&d.path().join("c.csv"));
    let taus = c.col("tau");
    assert!(taus.len() >= 8, "{taus:?}");
    for (k, tau) in taus.iter().enumerate() {
        assert_eq!(*tau, 0.01 * (1u64 << k) as f64, "tau {k}");
    }
    assert_eq!(&c.text("tau")[..4], ["0.01", "0.02", "0.04", "0.08"]);
    let j = json(&d.path().join("fit.json"));
    assert_eq!(j["sample_rate_hz"], 100.0);
    assert_eq!(j["input_report"]["gaps"], 1);
    assert_eq!(j["input_report"]["first_gap_line"], 4502);
    let note = "1 gaps in the timestamps (intervals > 1.5 × 0.01 s); \
                the first at line 4502: 1.01 s after t = 44.99 s";
    assert_eq!(j["input_report"]["notes"][0], note);
    assert!(
        r.stderr.contains(&format!("note: g.csv: {note}")),
        "{}",
        r.stderr
    );
    // = the same samples at --sample-rate 100 without the time column, and
    // = with an agreeing --sample-rate
    let c = fs::read(d.path().join("c.csv")).unwrap();
    for extra in [
        &["--time-column", "none", "--sample-rate", "100"][..],
        &["--sample-rate", "100"][..],
    ] {
        let v = [&["allan", "g.csv", "--scale", "34000"][..], extra].concat();
        assert_eq!(ok(d.path(), &v).stdout, c, "{extra:?}");
    }
}

/// `--sample-rate` that disagrees with the time column by more than 1 %:
/// one error line naming the file, the line, both rates and what to do;
/// no output. Within 1 % it is accepted and it is the rate used.
#[test]
fn a_sample_rate_that_disagrees_with_the_time_column() {
    let d = tmp();
    gapped_record(d.path());
    for hz in ["50", "200", "98.9", "101.2"] {
        let e = bad(
            d.path(),
            &all_outputs("g.csv", &["--sample-rate", hz]),
            &[
                "g.csv:4098:",
                "time column 't' gives 100 Hz",
                &format!("--sample-rate gives {hz} Hz"),
                "drop --sample-rate",
            ],
        );
        assert!(!e.contains("gaps"), "{e}");
    }
    // within 1 %: the flag wins (τ0 = 1/100.5 s), the gap is still reported
    ok(d.path(), &all_outputs("g.csv", &["--sample-rate", "100.5"]));
    let j = json(&d.path().join("fit.json"));
    assert_eq!(j["sample_rate_hz"], 100.5);
    assert_eq!(j["input_report"]["gaps"], 1);
    let c = Csv::read(&d.path().join("curve.csv"));
    assert_eq!(c.col("tau")[0], 1.0 / 100.5);
}

// ------------------------------------------------ the fit describes the curve

/// The noise terms are the record's, not the grid's: the fit reads its own
/// curve (oadev at log:10), so `--taus octave`, `decade`, `log:10` and an
/// explicit list give the same FIT.json terms, bit for bit.
#[test]
fn fit_terms_do_not_depend_on_the_output_grid() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &[
            "--duration",
            "1800",
            "--sample-rate",
            "50",
            "--arw",
            "0.01",
            "--bias-instability",
            "0.1",
            "--scale",
            "34000",
            "--quantize",
            "--seed",
            "21",
        ],
    );
    let grids = ["octave", "decade", "log:10", "0.1,1,10,100"];
    let fits: Vec<Value> = grids
        .iter()
        .map(|g| fit(d.path(), "rec.csv", &["--taus", g]))
        .collect();
    for (g, j) in grids.iter().zip(&fits) {
        check_terms(j);
        for k in TERMS {
            for suffix in ["", "_lo", "_hi"] {
                let key = format!("{k}{suffix}");
                assert_eq!(j[&key], fits[0][&key], "{key} with --taus {g}");
            }
        }
        assert_eq!(j["fit_goodness"], fits[0]["fit_goodness"], "--taus {g}");
        assert!(
            j["fit_grid"].as_str().is_some_and(|s| s.contains("log:10")),
            "{}",
            j["fit_grid"]
        );
    }
    assert!(fits[0]["arw_deg_sqrt_h"].is_number());
}

/// FIT.json says how well the model describes the curve.
#[test]
fn fit_goodness_is_reported() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &[
            "--duration",
            "600",
            "--sample-rate",
            "100",
            "--arw",
            "0.01",
            "--scale",
            "34000",
            "--seed",
            "5",
        ],
    );
    let j = fit(d.path(), "rec.csv", &[]);
    let g = &j["fit_goodness"];
    for k in [
        "reduced_chi2",
        "worst_ratio",
        "worst_ratio_tau_s",
        "tau_min_s",
        "tau_max_s",
        "points",
        "excluded_short",
        "missed",
    ] {
        assert!(g[k].is_number(), "fit_goodness.{k}: {g}");
    }
    // white noise: the model follows the whole curve
    assert_eq!(g["excluded_short"], 0, "{g}");
    assert_eq!(g["missed"], 0, "{g}");
    assert!(f(&g["reduced_chi2"]) < 2.0, "{g}");
    assert_eq!(f(&g["tau_min_s"]), 0.01);
    assert_eq!(j["warnings"], serde_json::json!([]), "{}", j["warnings"]);
}

/// A spiky record (the paper preset, as recorded) and a smoothed one (its
/// `compensate` output) are flagged in FIT.json's `warnings` and on
/// standard error, with what to do; the despiked, unsmoothed column is not.
#[test]
fn spiky_and_smoothed_records_are_warned() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &["--preset", "paper", "--seed", "2"],
    );
    let run_fit = |file: &str, column: &str| {
        let r = ok(
            d.path(),
            &[
                "allan", file, "--column", column, "--scale", "34000", "--json", "w.json", "-o",
                "w.csv",
            ],
        );
        (json(&d.path().join("w.json")), r.stderr.clone())
    };
    let texts = |j: &Value| -> Vec<String> {
        j["warnings"]
            .as_array()
            .expect("warnings is a list")
            .iter()
            .map(|w| w.as_str().expect("a string").to_string())
            .collect()
    };
    let (j, err) = run_fit("rec.csv", "rate");
    let w = texts(&j);
    assert!(
        w.iter()
            .any(|s| s.contains("spiky") && s.contains("despiked")),
        "{w:?}"
    );
    assert!(
        err.contains("warning: rec.csv: the record looks spiky"),
        "{err}"
    );
    for s in &w {
        assert!(!s.contains('\n'), "one line: {s:?}");
    }

    ok(d.path(), &["compensate", "rec.csv", "-o", "comp.csv"]);
    let (j, err) = run_fit("comp.csv", "compensated");
    let w = texts(&j);
    assert!(
        w.iter()
            .any(|s| s.contains("smoothed") && s.contains("--smooth none")),
        "{w:?}"
    );
    assert!(err.contains("smoothed"), "{err}");

    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "--detrend",
            "none",
            "--smooth",
            "none",
            "-o",
            "desp.csv",
        ],
    );
    let (j, _) = run_fit("desp.csv", "despiked");
    let w = texts(&j);
    assert!(
        !w.iter()
            .any(|s| s.contains("spiky") || s.contains("smoothed")),
        "{w:?}"
    );
}

/// A record too short for any term: exit 0, every term null with its
/// reason, and a warning.
#[test]
fn too_few_points_for_any_term() {
    let d = tmp();
    write_rate_csv(d.path(), "tiny.csv", &[1.0, 2.0, 3.0, 2.0, 5.0]);
    let r = ok(
        d.path(),
        &[
            "allan",
            "tiny.csv",
            "--sample-rate",
            "1",
            "--scale",
            "34000",
            "--json",
            "t.json",
        ],
    );
    let j = json(&d.path().join("t.json"));
    check_terms(&j);
    for k in TERMS {
        assert_null_with_reason(&j, k);
    }
    assert!(
        j["warnings"][0]
            .as_str()
            .is_some_and(|w| w.contains("no noise term")),
        "{}",
        j["warnings"]
    );
    assert!(
        r.stderr.contains("warning: tiny.csv: no noise term"),
        "{}",
        r.stderr
    );
}

/// `--taus all` is quadratic: refused beyond 50 000 samples without
/// `--force`, with the reason and the way out, and no output left.
#[test]
fn bad_taus_all_beyond_the_limit_without_force() {
    let d = tmp();
    let bytes: Vec<u8> = (0..50_001u32)
        .flat_map(|i| f64::from(i % 7).to_le_bytes())
        .collect();
    write(d.path(), "big.f64", &bytes);
    bad(
        d.path(),
        &[
            "allan",
            "big.f64",
            "--format",
            "f64le",
            "--sample-rate",
            "10",
            "--taus",
            "all",
            "-o",
            "c.csv",
        ],
        &["big.f64", "--taus all", "50001 samples", "--force", "log:"],
    );
    assert!(!d.path().join("c.csv").exists());
    // at the limit it runs
    write(d.path(), "ok.f64", &bytes[..8 * 2000]);
    ok(
        d.path(),
        &[
            "allan",
            "ok.f64",
            "--format",
            "f64le",
            "--sample-rate",
            "10",
            "--taus",
            "all",
            "-o",
            "c.csv",
        ],
    );
}

/// The plot carries the fit's goodness and the warnings (shortened), so a
/// figure put in a report says what FIT.json says.
#[test]
fn plot_shows_the_fit_goodness_and_the_warnings() {
    let d = tmp();
    simulate(
        d.path(),
        "rec.csv",
        None,
        &["--preset", "paper", "--seed", "3"],
    );
    ok(
        d.path(),
        &[
            "allan", "rec.csv", "--scale", "34000", "--plot", "p.svg", "--json", "p.json", "-o",
            "p.csv",
        ],
    );
    let texts = svg_texts(&std::fs::read_to_string(d.path().join("p.svg")).expect("svg"));
    let j = json(&d.path().join("p.json"));
    let g = &j["fit_goodness"];
    let fit_line = texts
        .iter()
        .find(|t| t.starts_with("fit: tau"))
        .unwrap_or_else(|| panic!("no fit line in {texts:?}"));
    assert!(
        fit_line.contains(&format!("{} points", g["points"])),
        "{fit_line} vs {g}"
    );
    assert!(
        texts.iter().any(|t| t == "warning: the record looks spiky"),
        "{texts:?}"
    );
    assert_eq!(
        texts.iter().filter(|t| t.starts_with("warning: ")).count(),
        j["warnings"].as_array().expect("list").len()
    );
}

/// Issue 7 item 6: a record larger than the memory limit once aborted
/// `allan` (exit 134 and a backtrace); now the whole-record buffer is
/// allocated fallibly: exit 2, one line naming the file, the samples and
/// the bytes needed, no output left.
#[cfg(target_os = "linux")]
#[test]
fn allan_out_of_memory_is_an_input_error() {
    let d = tmp();
    let f = std::fs::File::create(d.path().join("z.f64")).unwrap();
    f.set_len(2 << 30).unwrap(); // 2 GiB, sparse
    drop(f);
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 1000000 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_fogkit"))
        .args([
            "allan",
            "z.f64",
            "--format",
            "f64le",
            "--sample-rate",
            "100",
            "-o",
            "c.csv",
        ])
        .current_dir(d.path())
        .output()
        .expect("sh runs");
    let r = Run {
        code: out.status.code(),
        stdout: out.stdout,
        stderr: String::from_utf8(out.stderr).expect("UTF-8 stderr"),
    };
    check_bad(
        &r,
        &["allan"],
        &[
            "z.f64",
            "not enough memory",
            "268435456 samples",
            "2147483648 bytes",
        ],
    );
    assert!(!d.path().join("c.csv").exists());
    assert_eq!(listing(d.path()).len(), 1, "{:?}", listing(d.path()));
}
