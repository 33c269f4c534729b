//! The input conveniences of issue 9 through the binary: binary by
//! extension, the CSV a European Excel writes (`--delimiter ';'
//! --decimal-comma`), time columns found by name, `--time-unit` and its
//! warning, missing-value words, and `allan --dev` in any case.

use super::common::*;
use serde_json::Value;
use std::path::Path;

/// `fogkit stats ARGS --json`, parsed.
fn stats(d: &Path, args: &[&str]) -> (Value, String) {
    let mut v = vec!["stats"];
    v.extend(args);
    v.push("--json");
    let r = ok(d, &v);
    (
        serde_json::from_slice(&r.stdout).expect("stats JSON"),
        r.stderr,
    )
}

#[test]
fn binary_by_extension() {
    let d = tmp();
    let x = [1.5f64, 2.5, -3.0, 4.0];
    let mut f64le = Vec::new();
    let mut i16le = Vec::new();
    for v in x {
        f64le.extend_from_slice(&v.to_le_bytes());
        i16le.extend_from_slice(&((v * 2.0) as i16).to_le_bytes());
    }
    write(d.path(), "rec.f64", &f64le);
    write(d.path(), "rec.I16", &i16le);
    let (j, _) = stats(d.path(), &["rec.f64", "--sample-rate", "10"]);
    assert_eq!(f(&j["samples"]), 4.0);
    assert_eq!(f(&j["mean"]), 1.25);
    assert_eq!(f(&j["min"]), -3.0);
    let (j, _) = stats(d.path(), &["rec.I16", "--sample-rate", "10"]);
    assert_eq!(f(&j["mean"]), 2.5);
    // --format wins: the same bytes as f32le are 8 samples
    let (j, _) = stats(
        d.path(),
        &["rec.f64", "--format", "f32le", "--sample-rate", "10"],
    );
    assert_eq!(f(&j["samples"]), 8.0);
}

#[test]
fn european_excel_csv() {
    let d = tmp();
    let mut text = String::from("\"t\";\"rate\";\"temp C\"\r\n");
    for i in 0..200 {
        let v = 228.0 + (i % 4) as f64 * 0.25;
        text.push_str(&format!("{},{:02};{};25,5\r\n", i / 100, i % 100, v).replace('.', ","));
    }
    write(d.path(), "euro.csv", &text);
    let (j, _) = stats(
        d.path(),
        &["euro.csv", "--delimiter", ";", "--decimal-comma"],
    );
    assert_eq!(f(&j["samples"]), 200.0);
    assert_eq!(f(&j["sample_rate_hz"]), 100.0);
    assert_eq!(f(&j["mean"]), 228.375);
    assert_eq!(f(&j["max"]), 228.75);
    // another column by name, through compensate
    ok(
        d.path(),
        &[
            "compensate",
            "euro.csv",
            "--delimiter",
            ";",
            "--decimal-comma",
            "--column",
            "temp C",
            "-o",
            "out.csv",
        ],
    );
    let c = Csv::read(&d.path().join("out.csv"));
    assert_eq!(c.header[..3], ["index", "t", "raw"]);
    assert!(c.col("raw").iter().all(|&v| v == 25.5));
    // a tab-delimited file with empty cells
    write(d.path(), "tab.tsv", "t\trate\tnote\n0\t1\t\n1\t3\tx\n");
    let (j, _) = stats(
        d.path(),
        &["tab.tsv", "--delimiter", "tab", "--sample-rate", "1"],
    );
    assert_eq!(f(&j["mean"]), 2.0);
}

#[test]
fn semicolon_file_read_as_csv_suggests_the_flags() {
    let d = tmp();
    write(d.path(), "euro.csv", "0;228;25\n1;229;25\n");
    let e = bad(
        d.path(),
        &["stats", "euro.csv"],
        &["euro.csv:2", "--delimiter ';'", "--decimal-comma"],
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    write(d.path(), "euro2.csv", "t;rate\n0;228,5\n");
    bad(
        d.path(),
        &["stats", "euro2.csv", "--delimiter", ";"],
        &["euro2.csv:2", "\"228,5\"", "--decimal-comma"],
    );
}

#[test]
fn time_columns_by_name_and_unit() {
    let d = tmp();
    let mut text = String::from("timestamp,rate\n");
    for i in 0..500 {
        text.push_str(&format!("{},{}\n", 1_000_000 + 10 * i, i % 7));
    }
    write(d.path(), "ms.csv", &text);
    // read as seconds: 0.1 Hz, with a warning naming the file and the unit
    let (j, err) = stats(d.path(), &["ms.csv"]);
    assert_eq!(f(&j["sample_rate_hz"]), 0.1);
    assert!(
        err.contains("warning: ms.csv: time column 'timestamp'"),
        "{err}"
    );
    assert!(err.contains("--time-unit ms"), "{err}");
    assert_eq!(err.matches("warning:").count(), 1, "{err}");
    // with the unit: 100 Hz, no warning
    let (j, err) = stats(d.path(), &["ms.csv", "--time-unit", "ms"]);
    assert_eq!(f(&j["sample_rate_hz"]), 100.0);
    assert!(!err.contains("warning"), "{err}");
    // with --sample-rate the mismatch names the unit to try
    bad(
        d.path(),
        &["stats", "ms.csv", "--sample-rate", "100"],
        &["ms.csv", "--time-unit ms"],
    );
    // `--time-column none` still disables it
    let (j, _) = stats(
        d.path(),
        &["ms.csv", "--time-column", "none", "--sample-rate", "50"],
    );
    assert_eq!(f(&j["sample_rate_hz"]), 50.0);
}

#[test]
fn missing_words_like_empty_cells() {
    let d = tmp();
    write(
        d.path(),
        "na.csv",
        "t,rate\n0,1\n1,NA\n2,\n3,nan\n4,N/A\n5,#N/A\n6,7\n",
    );
    bad(
        d.path(),
        &["stats", "na.csv"],
        &["na.csv:3", "missing value \"NA\"", "--missing"],
    );
    let r = ok(
        d.path(),
        &["stats", "na.csv", "--missing", "interpolate", "--json"],
    );
    let j: Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(f(&j["samples"]), 7.0);
    assert_eq!(f(&j["mean"]), 4.0);
    assert!(
        r.stderr.contains("interpolated 5 non-finite values"),
        "{}",
        r.stderr
    );
    let r = ok(
        d.path(),
        &["stats", "na.csv", "--missing", "skip", "--json"],
    );
    let j: Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(f(&j["samples"]), 2.0);
}

#[test]
fn binary_read_as_text_suggests_format() {
    let d = tmp();
    let mut bytes = Vec::new();
    for i in 0..100 {
        bytes.extend_from_slice(&(i as f64).to_le_bytes());
    }
    write(d.path(), "rec.csv", &bytes);
    bad(
        d.path(),
        &["stats", "rec.csv"],
        &["rec.csv: byte ", "--format", "f64le"],
    );
}

#[test]
fn allan_dev_in_any_case_and_listed_in_help() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(400, 3, &[]));
    let base = ["allan", "rec.csv", "--sample-rate", "10", "-o", "-"];
    let lower = ok(d.path(), &[&base[..], &["--dev", "mdev"]].concat()).stdout;
    for kind in ["MDEV", "Mdev"] {
        let r = ok(d.path(), &[&base[..], &["--dev", kind]].concat());
        assert_eq!(r.stdout, lower, "{kind}");
    }
    // a usage error (clap's layout), exit 2, listing the values
    let r = run(d.path(), &[&base[..], &["--dev", "allan"]].concat());
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.contains("oadev, adev, mdev"), "{}", r.stderr);
    let help = ok(d.path(), &["allan", "--help"]).stdout_str();
    assert!(
        help.contains("oadev|adev|mdev|hdev|ohdev|tdev|totdev"),
        "{help}"
    );
}

#[test]
fn simulate_without_preset_is_a_noisy_gyro() {
    let d = tmp();
    ok(
        d.path(),
        &[
            "simulate",
            "--duration",
            "100",
            "--sample-rate",
            "100",
            "--seed",
            "1",
            "-o",
            "rec.csv",
        ],
    );
    let c = Csv::read(&d.path().join("rec.csv"));
    let x = c.col("rate");
    assert_eq!(x.len(), 10_000);
    // the paper's gyro: mean ≈ 236 LSB, ≈ 22.7 LSB of white noise per
    // sample, whole LSB
    assert!((mean(&x) - 236.25).abs() < 2.0, "mean {}", mean(&x));
    let sd = var(&x).sqrt();
    assert!((sd / 22.67 - 1.0).abs() < 0.1, "std {sd}");
    assert!(x.iter().all(|v| v.fract() == 0.0));
    let help = ok(d.path(), &["simulate", "--help"]).stdout_str();
    for needle in [
        "[default: 11.98",
        "[default: 0.004",
        "[default: 0.02",
        "ideal",
    ] {
        assert!(help.contains(needle), "--help should show {needle:?}");
    }
}

/// northfind reads its `pos` column with the same delimiter and decimal
/// comma as the rate.
#[test]
fn northfind_reads_a_european_csv_like_the_plain_one() {
    let d = tmp();
    ok(
        d.path(),
        &[
            "simulate",
            "--preset",
            "paper",
            "--positions",
            "0,90,180,270",
            "--dwell",
            "20",
            "--turn",
            "5",
            "-q",
            "-o",
            "4pos.csv",
        ],
    );
    let text = std::fs::read_to_string(d.path().join("4pos.csv")).unwrap();
    write(
        d.path(),
        "4pos_eu.csv",
        text.replace(',', ";").replace('.', ","),
    );
    let base = ["northfind", "--lat", "30.25", "--scale", "34000", "--json"];
    let plain = ok(d.path(), &[&base[..], &["4pos.csv"]].concat()).stdout;
    let eu = ok(
        d.path(),
        &[
            &base[..],
            &["4pos_eu.csv", "--delimiter", ";", "--decimal-comma"],
        ]
        .concat(),
    )
    .stdout;
    let (p, e): (Value, Value) = (
        serde_json::from_slice(&plain).unwrap(),
        serde_json::from_slice(&eu).unwrap(),
    );
    assert_eq!(p["heading_deg"], e["heading_deg"]);
    assert_eq!(p["positions"], e["positions"]);
}
