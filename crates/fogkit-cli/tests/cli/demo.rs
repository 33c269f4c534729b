//! `fogkit demo`: runs on its embedded default, prints Table 1 and the
//! slopes, and writes every listed file (CLI.md "fogkit demo").

use super::common::*;
use std::fs;

#[test]
fn demo_prints_table_1_and_writes_its_files() {
    let d = tmp();
    let r = ok(d.path(), &["demo", "--out", "out/demo"]);
    let text = r.stdout_str();
    let dir = d.path().join("out/demo");
    for name in [
        "recording.csv",
        "truth.csv",
        "compensated.csv",
        "report.json",
        "fig1_raw.png",
        "fig2_trend.png",
        "fig3_compensated.png",
        "fig4_overlay.png",
        "fig1_raw.svg",
        "fig2_trend.svg",
        "fig3_compensated.svg",
        "fig4_overlay.svg",
    ] {
        let p = dir.join(name);
        assert!(
            fs::metadata(&p).map(|m| m.len() > 0).unwrap_or(false),
            "{name} written"
        );
        if !name.ends_with(".svg") {
            assert!(text.contains(name), "the listing names {name}");
        }
    }
    assert!(
        listing(&dir).iter().all(|n| !n.ends_with(".tmp")),
        "no temporary file left"
    );
    for name in ["fig1_raw", "fig2_trend", "fig3_compensated", "fig4_overlay"] {
        let png = fs::read(dir.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png is a PNG");
        let svg = fs::read_to_string(dir.join(format!("{name}.svg"))).unwrap();
        assert!(svg.contains("rate (LSB)"), "{name}.svg: y axis in LSB");
        assert!(svg.contains("time (s)"), "{name}.svg: x axis in seconds");
    }
    let fig2 = fs::read_to_string(dir.join("fig2_trend.svg")).unwrap();
    let red = fig2
        .matches("stroke=\"#D55E00\" stroke-width=\"3\"")
        .count();
    assert!(
        (6..=7).contains(&red),
        "fig2: one trend line per segment: {red}"
    );
    assert!(text.contains("Table 1"), "{text}");
    let rep = json(&dir.join("report.json"));
    assert_eq!(rep["samples"], 9000, "the paper's 9000 samples");
    // the before/after rows carry the report's mean and variance
    let line = |label: &str| -> Vec<f64> {
        let l = text
            .lines()
            .find(|l| l.trim_start().starts_with(label))
            .unwrap_or_else(|| panic!("a {label:?} row in {text}"));
        l.split_whitespace()
            .filter_map(|w| w.parse::<f64>().ok())
            .collect()
    };
    for (label, key) in [("before", "raw"), ("after", "compensated")] {
        let nums = line(label);
        assert_eq!(
            nums.len(),
            5,
            "{label}: mean, variance, min, max, mean in deg/h: {nums:?}"
        );
        assert!((nums[2] - f(&rep[key]["min"])).abs() < 0.06, "{label} min");
        assert!((nums[3] - f(&rep[key]["max"])).abs() < 0.06, "{label} max");
        assert!(
            (nums[4] - f(&rep[format!("{key}_deg_h")]["mean"])).abs() < 1e-3,
            "{label} mean deg/h"
        );
        assert!(
            (nums[0] - f(&rep[key]["mean"])).abs() < 1e-3,
            "{label} mean {nums:?} vs report"
        );
        assert!(
            (nums[1] - f(&rep[key]["variance"])).abs() < 1e-3,
            "{label} variance {nums:?} vs report"
        );
    }
    let before = line("before");
    let after = line("after");
    assert!(
        (before[0] - 236.25).abs() < 3.0,
        "mean near 236 LSB: {before:?}"
    );
    assert!(
        after[1] < before[1] / 3.0,
        "variance reduced: {before:?} -> {after:?}"
    );
    // the segment slopes, as in the report
    let slopes_line = text
        .lines()
        .find(|l| l.contains("Segment slopes"))
        .unwrap_or_else(|| panic!("a segment-slopes line in {text}"));
    let listed: Vec<f64> = slopes_line
        .rsplit(':')
        .next()
        .unwrap()
        .split(',')
        .map(|s| s.trim().parse::<f64>().expect("a slope"))
        .collect();
    let segs = rep["segments"].as_array().expect("segments");
    assert_eq!(listed.len(), 6, "six 1500-sample segments");
    assert_eq!(listed.len(), segs.len());
    for (a, s) in listed.iter().zip(segs) {
        assert!(
            (a - f(&s["slope"])).abs() <= 5e-7,
            "slope {a} vs {}",
            s["slope"]
        );
    }
    // the compensated CSV is the contract's
    let c = Csv::read(&dir.join("compensated.csv"));
    let mut want: Vec<&str> = OUT_COLUMNS.to_vec();
    want.insert(1, "t");
    assert_eq!(c.header, want);
    assert_eq!(c.len(), 9000);
    assert_eq!(r.stderr, "", "nothing on stderr: {}", r.stderr);
}

#[test]
fn demo_into_an_unwritable_directory_fails_cleanly() {
    let d = tmp();
    write(d.path(), "file", "in the way\n");
    bad(d.path(), &["demo", "--out", "file/demo"], &["file/demo"]);
}
