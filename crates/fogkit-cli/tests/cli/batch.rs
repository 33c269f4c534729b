//! `fogkit batch`: each summary row against `compensate --report` and
//! `allan --json` on the same file, the order and the errors of a fleet,
//! `--resume`, `--jobs`, `--out-dir`, and the manifest's bad inputs.

use super::common::*;
use serde_json::Value;
use std::fs;
use std::path::Path;

/// Simulate `name.csv` (paper preset, 200 s, `seed`).
fn sim(dir: &Path, name: &str, seed: u32) {
    ok(
        dir,
        &[
            "simulate",
            "--preset",
            "paper",
            "--duration",
            "200",
            "--seed",
            &seed.to_string(),
            "-o",
            &format!("{name}.csv"),
            "-q",
        ],
    );
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&fs::read(path).expect("json file")).expect("valid JSON")
}

/// The summary as rows of cells, with its header.
fn summary(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fs::read_to_string(path).expect("summary");
    let mut lines = text.lines();
    let split = |l: &str| -> Vec<String> {
        // no quoted cells in the ok rows these tests compare
        l.split(',').map(str::to_string).collect()
    };
    let header = split(lines.next().expect("header"));
    (header, lines.map(split).collect())
}

fn cell<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    &row[i]
}

/// A cell parsed, for comparison with a JSON number to the bit.
fn val(header: &[String], row: &[String], name: &str) -> f64 {
    cell(header, row, name)
        .parse()
        .unwrap_or_else(|_| panic!("{name} is not a number"))
}

#[test]
fn rows_equal_the_single_recording_commands() {
    let d = tmp();
    sim(d.path(), "g1", 1);
    sim(d.path(), "g2", 2);
    write(
        d.path(),
        "m.csv",
        "id,path,scale\ng1,g1.csv,34000\ng2,g2.csv,34000\n",
    );
    ok(d.path(), &["batch", "m.csv", "-o", "s.csv", "-q"]);
    let (h, rows) = summary(&d.path().join("s.csv"));
    assert_eq!(&h[..4], ["id", "path", "status", "error"]);
    assert_eq!(rows.len(), 2);
    for (row, g) in rows.iter().zip(["g1", "g2"]) {
        assert_eq!(cell(&h, row, "id"), g);
        assert_eq!(cell(&h, row, "status"), "ok");
        let file = format!("{g}.csv");
        ok(
            d.path(),
            &[
                "compensate",
                &file,
                "--scale",
                "34000",
                "-o",
                "o.csv",
                "--report",
                "r.json",
                "-q",
            ],
        );
        ok(
            d.path(),
            &[
                "allan", &file, "--scale", "34000", "--json", "f.json", "-o", "c.csv", "-q",
            ],
        );
        let r = json(&d.path().join("r.json"));
        let f = json(&d.path().join("f.json"));
        let num = |v: &Value| v.as_f64().expect("a number");
        for (col, v) in [
            ("raw_mean_input_units", &r["raw"]["mean"]),
            ("raw_variance_input_units", &r["raw"]["variance"]),
            ("raw_min_input_units", &r["raw"]["min"]),
            ("raw_max_input_units", &r["raw"]["max"]),
            ("compensated_mean_input_units", &r["compensated"]["mean"]),
            (
                "compensated_variance_input_units",
                &r["compensated"]["variance"],
            ),
            ("compensated_min_input_units", &r["compensated"]["min"]),
            ("compensated_max_input_units", &r["compensated"]["max"]),
            ("variance_reduction", &r["variance_reduction"]),
            ("outliers", &r["outliers"]),
            ("outliers_positive", &r["outliers_positive"]),
            ("outliers_negative", &r["outliers_negative"]),
            ("bias_deg_h", &f["bias_deg_h"]),
            ("bias_stability_10s_deg_h", &f["bias_stability_deg_h"]),
            ("bias_stability_100s_deg_h", &f["bias_stability_100s_deg_h"]),
            ("arw_deg_sqrt_h", &f["arw_deg_sqrt_h"]),
            ("arw_deg_sqrt_h_lo", &f["arw_deg_sqrt_h_lo"]),
            ("arw_deg_sqrt_h_hi", &f["arw_deg_sqrt_h_hi"]),
        ] {
            assert_eq!(
                val(&h, row, col).to_bits(),
                num(v).to_bits(),
                "{g}: {col} differs from the single-recording command"
            );
        }
        for (col, key) in [
            ("bias_instability_deg_h", "bias_instability_deg_h"),
            ("rrw_deg_h_sqrt_h", "rrw_deg_h_sqrt_h"),
        ] {
            match f[key].as_f64() {
                Some(x) => assert_eq!(val(&h, row, col).to_bits(), x.to_bits(), "{g}: {col}"),
                None => assert_eq!(cell(&h, row, col), "", "{g}: {col} unsupported: empty"),
            }
        }
        assert_eq!(val(&h, row, "samples"), 20_000.0);
        assert_eq!(val(&h, row, "duration_s"), 200.0);
        assert_eq!(val(&h, row, "sample_rate_hz"), 100.0);
        assert_eq!(cell(&h, row, "unit"), "LSB");
    }
}

#[test]
fn a_fleet_goes_on_past_bad_rows_in_manifest_order() {
    let d = tmp();
    sim(d.path(), "a", 1);
    sim(d.path(), "b", 2);
    fs::copy(d.path().join("b.csv"), d.path().join("b2.csv")).unwrap();
    write(d.path(), "bad.csv", "t,rate\n0,1\n0.01,x\n");
    fs::create_dir(d.path().join("sub")).unwrap();
    sim(&d.path().join("sub"), "c", 3);
    write(
        d.path(),
        "sub/m.csv",
        "path,scale,unit\n\
         ../a.csv,34000,\n\
         ../missing.csv,34000,\n\
         ../bad.csv,34000,\n\
         c.csv,,\n\
         ../a.csv,34000,\n\
         ../b.csv,34000,furlongs\n\
         ../b2.csv,-0,\n",
    );
    let r = run(d.path(), &["batch", "sub/m.csv", "-o", "s.csv"]);
    assert_eq!(r.code, Some(1), "a failed recording: exit 1: {}", r.stderr);
    assert!(
        r.stderr.contains("7 recordings: 2 ok, 5 failed"),
        "{}",
        r.stderr
    );
    let text = fs::read_to_string(d.path().join("s.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 8, "a header and one row per manifest row");
    let status: Vec<(&str, &str)> = lines[1..]
        .iter()
        .map(|l| {
            let mut it = l.splitn(4, ',');
            (it.next().unwrap(), it.nth(1).unwrap())
        })
        .collect();
    assert_eq!(
        status,
        [
            ("a", "ok"),
            ("missing", "error"),
            ("bad", "error"),
            ("c", "ok"),
            ("a", "error"),
            ("b", "error"),
            ("b2", "error"),
        ]
    );
    assert!(
        lines[2].contains("missing.csv: cannot open"),
        "{}",
        lines[2]
    );
    assert!(
        lines[3].contains("bad.csv:3") && lines[3].contains("rate"),
        "{}",
        lines[3]
    );
    assert!(
        lines[5].contains("duplicate id `a` (line 2 has it)"),
        "{}",
        lines[5]
    );
    assert!(lines[6].contains("column `unit`"), "{}", lines[6]);
    assert!(lines[7].contains("--scale"), "{}", lines[7]);
    // c has no scale: Table 1 in input units, the physical columns empty
    let (h, rows) = summary(&d.path().join("s.csv"));
    assert_eq!(cell(&h, &rows[3], "bias_deg_h"), "");
    assert!(val(&h, &rows[3], "raw_variance_input_units") > 0.0);
    assert!(
        !d.path().join("s.csv.partial").exists(),
        "the journal is removed"
    );
}

#[test]
fn resume_reuses_done_rows_and_reruns_failed_ones() {
    let d = tmp();
    sim(d.path(), "a", 1);
    write(d.path(), "m.csv", "path,scale\na.csv,34000\nb.csv,34000\n");
    let r = run(d.path(), &["batch", "m.csv", "-o", "s.csv", "-q"]);
    assert_eq!(r.code, Some(1));
    let first = fs::read_to_string(d.path().join("s.csv")).unwrap();
    // a's row, marked so that a reuse shows; b now exists
    let marked = first.replace(
        "a,a.csv,ok,,LSB,0,0,20000,200,",
        "a,a.csv,ok,,LSB,0,0,20000,199,",
    );
    assert_ne!(marked, first);
    fs::write(d.path().join("s.csv"), &marked).unwrap();
    sim(d.path(), "b", 2);
    let r = run(d.path(), &["batch", "m.csv", "-o", "s.csv", "--resume"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stderr.contains("(1 reused)"), "{}", r.stderr);
    let (h, rows) = summary(&d.path().join("s.csv"));
    assert_eq!(
        cell(&h, &rows[0], "duration_s"),
        "199",
        "a's row is the old text"
    );
    assert_eq!(cell(&h, &rows[1], "status"), "ok", "b is run again");
    // an interrupted run's journal: its ok rows count too, a torn last line does not
    let (h2, _) = summary(&d.path().join("s.csv"));
    let journal = format!(
        "{}\nb,b.csv,ok,,LSB,0,0,20000,77,{}\na,a.csv,ok,,LS",
        h2.join(","),
        vec![""; h2.len() - 9].join(",")
    );
    fs::write(d.path().join("s.csv.partial"), journal).unwrap();
    fs::remove_file(d.path().join("s.csv")).unwrap();
    ok(
        d.path(),
        &["batch", "m.csv", "-o", "s.csv", "--resume", "-q"],
    );
    let (h, rows) = summary(&d.path().join("s.csv"));
    assert_eq!(cell(&h, &rows[1], "duration_s"), "77", "b from the journal");
    assert_eq!(cell(&h, &rows[0], "duration_s"), "200", "a run again");
    assert!(!d.path().join("s.csv.partial").exists());
}

#[test]
fn jobs_do_not_change_the_summary_and_out_dir_holds_each_recording() {
    let d = tmp();
    let mut m = String::from("id,path,scale\n");
    for i in 0..6 {
        sim(d.path(), &format!("g{i}"), i + 1);
        m.push_str(&format!("gyro-{i},g{i}.csv,34000\n"));
    }
    write(d.path(), "m.csv", &m);
    ok(
        d.path(),
        &["batch", "m.csv", "-o", "one.csv", "--jobs", "1", "-q"],
    );
    ok(
        d.path(),
        &[
            "batch",
            "m.csv",
            "-o",
            "two.csv",
            "--jobs",
            "2",
            "--out-dir",
            "per",
            "-q",
        ],
    );
    assert_eq!(
        fs::read(d.path().join("one.csv")).unwrap(),
        fs::read(d.path().join("two.csv")).unwrap()
    );
    let (h, rows) = summary(&d.path().join("two.csv"));
    for (i, row) in rows.iter().enumerate() {
        let j = json(&d.path().join(format!("per/gyro-{i}.json")));
        assert_eq!(j["id"], format!("gyro-{i}"));
        assert_eq!(j["samples"], 20_000);
        assert_eq!(
            j["outliers"].as_u64().unwrap().to_string(),
            cell(&h, row, "outliers")
        );
        assert_eq!(
            j["arw_deg_sqrt_h"].as_f64().unwrap().to_bits(),
            val(&h, row, "arw_deg_sqrt_h").to_bits()
        );
        assert!(j["fit"]["fit_method"].is_string());
        assert_eq!(j["read"]["gaps"], 0);
    }
}

#[test]
fn bad_manifests() {
    let d = tmp();
    sim(d.path(), "a", 1);
    write(d.path(), "typo.csv", "path,scael\na.csv,34000\n");
    bad(
        d.path(),
        &["batch", "typo.csv", "-o", "s.csv"],
        &["typo.csv:1", "unknown column `scael`", "scale"],
    );
    write(d.path(), "nopath.csv", "file,scale\na.csv,34000\n");
    bad(
        d.path(),
        &["batch", "nopath.csv", "-o", "s.csv"],
        &["nopath.csv:1", "no `path` column"],
    );
    write(d.path(), "ragged.csv", "path,scale\na.csv,34000\na.csv\n");
    bad(
        d.path(),
        &["batch", "ragged.csv", "-o", "s.csv"],
        &["ragged.csv:3", "expected 2 fields"],
    );
    write(d.path(), "empty.csv", "path,scale\n");
    bad(
        d.path(),
        &["batch", "empty.csv", "-o", "s.csv"],
        &["empty.csv", "no recordings"],
    );
    write(d.path(), "twice.csv", "path,scale,Scale\na.csv,1,2\n");
    bad(
        d.path(),
        &["batch", "twice.csv", "-o", "s.csv"],
        &["twice.csv:1", "`scale` appears twice"],
    );
    bad(
        d.path(),
        &["batch", "none.csv", "-o", "s.csv"],
        &["none.csv: cannot open"],
    );
    write(d.path(), "m.csv", "path,scale\na.csv,34000\n");
    bad(
        d.path(),
        &["batch", "m.csv", "-o", "-", "--resume"],
        &["--resume", "standard output"],
    );
    bad(
        d.path(),
        &["batch", "m.csv", "-o", "s.csv", "--jobs", "0"],
        &["--jobs"],
    );
    bad(
        d.path(),
        &["batch", "m.csv", "-o", "s.csv", "--segment", "2"],
        &["--segment"],
    );
    // a summary of another layout is not resumed from
    write(d.path(), "old.csv", "id,path,status\na,a.csv,ok\n");
    bad(
        d.path(),
        &["batch", "m.csv", "-o", "old.csv", "--resume"],
        &["old.csv", "--resume", "columns"],
    );
}
