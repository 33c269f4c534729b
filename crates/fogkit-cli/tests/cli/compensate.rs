//! `fogkit compensate`: every flag, the output columns, the report and the
//! figures (CLI.md "fogkit compensate", "Reading a recording").

use super::common::*;
use std::fs;

/// Flags that turn every stage off, so every column equals `raw`.
const ALL_OFF: [&str; 6] = ["--despike", "none", "--detrend", "none", "--smooth", "none"];

fn stages(r: &serde_json::Value) -> Vec<String> {
    r["stages"]
        .as_array()
        .expect("stages is an array")
        .iter()
        .map(|s| s.as_str().expect("a label").to_string())
        .collect()
}

// ---------------------------------------------------------------- columns

#[test]
fn output_columns_in_contract_order_without_time() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(40, 1, &[]));
    ok(d.path(), &["compensate", "rec.csv", "-o", "out.csv"]);
    let c = Csv::read(&d.path().join("out.csv"));
    assert_eq!(c.header, OUT_COLUMNS);
    assert_eq!(c.len(), 40);
    let idx = c.text("index");
    for (i, s) in idx.iter().enumerate() {
        assert_eq!(s, &i.to_string(), "index is the 0-based sample number");
    }
    for o in c.text("outlier") {
        assert!(o == "0" || o == "1", "outlier is 0 or 1, found {o:?}");
    }
}

#[test]
fn output_has_t_after_index_with_a_time_column() {
    let d = tmp();
    let x = signal(30, 2, &[]);
    write_t_rate_csv(d.path(), "rec.csv", &x, 4.0);
    ok(d.path(), &["compensate", "rec.csv", "-o", "out.csv"]);
    let c = Csv::read(&d.path().join("out.csv"));
    let mut want: Vec<&str> = OUT_COLUMNS.to_vec();
    want.insert(1, "t");
    assert_eq!(c.header, want);
    let t = c.col("t");
    for (i, v) in t.iter().enumerate() {
        assert_eq!(*v, i as f64 / 4.0, "t echoes the input's time column");
    }
    assert_eq!(c.col("raw"), x, "raw echoes the input exactly");
}

#[test]
fn numbers_read_back_exactly_in_shortest_form() {
    let d = tmp();
    let cells = [
        "0.1",
        "0.30000000000000004",
        "1e-300",
        "-2.5e20",
        "123456.789",
        "5e-324",
        "1.7976931348623157e308",
        "-0",
        "0.3333333333333333",
        "236.25",
        "100",
        "-7.513926887329014e-15",
    ];
    let mut text = String::from("rate\n");
    for c in cells {
        text.push_str(c);
        text.push('\n');
    }
    write(d.path(), "rec.csv", text);
    let mut args = vec!["compensate", "rec.csv", "-o", "out.csv"];
    args.extend(ALL_OFF);
    ok(d.path(), &args);
    let c = Csv::read(&d.path().join("out.csv"));
    for name in ["raw", "despiked", "detrended", "compensated"] {
        for (cell, want) in c.text(name).iter().zip(cells) {
            let got: f64 = cell.parse().expect("a number");
            let want: f64 = want.parse().expect("a number");
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "{name}: {cell:?} reads back as {got:e}, the input was {want:e}"
            );
            assert_eq!(
                sig_digits(cell),
                sig_digits(&format!("{want:e}")),
                "{name}: {cell:?} is not the shortest round-trip form of {want:e}"
            );
        }
    }
}

/// Significant digits of a decimal number's text.
fn sig_digits(s: &str) -> usize {
    let mant = s.split(['e', 'E']).next().unwrap_or(s);
    let digits: String = mant.chars().filter(char::is_ascii_digit).collect();
    digits.trim_start_matches('0').trim_end_matches('0').len()
}

// ------------------------------------------------------------------ -o

#[test]
fn output_goes_to_stdout_by_default_and_with_dash() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(25, 3, &[]));
    let default = ok(d.path(), &["compensate", "rec.csv"]).stdout;
    let dash = ok(d.path(), &["compensate", "rec.csv", "-o", "-"]).stdout;
    ok(d.path(), &["compensate", "rec.csv", "--output", "out.csv"]);
    let file = fs::read(d.path().join("out.csv")).expect("out.csv written");
    assert!(default.starts_with(b"index,raw,"), "CSV on stdout");
    assert_eq!(default, dash);
    assert_eq!(default, file, "-o FILE and stdout carry the same bytes");
    assert_eq!(
        listing(d.path()),
        ["out.csv", "rec.csv"].map(String::from).into(),
        "no temporary file left after a successful run"
    );
}

#[test]
fn input_from_stdin() {
    let d = tmp();
    let x = signal(20, 4, &[]);
    let mut text = String::from("rate\n");
    for v in &x {
        text.push_str(&format!("{}\n", num(*v)));
    }
    let r = run_stdin(d.path(), &["compensate", "-", "-o", "-"], text.as_bytes());
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let c = Csv::parse(&r.stdout_str());
    assert_eq!(c.col("raw"), x);
}

// ---------------------------------------------------------------- report

#[test]
fn report_keys_and_values_match_the_csv() {
    let d = tmp();
    let spikes = [37, 120, 121, 250];
    write_rate_csv(d.path(), "rec.csv", &signal(400, 5, &spikes));
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "report.json",
            "--segment",
            "100",
        ],
    );
    let c = Csv::read(&d.path().join("out.csv"));
    let r = report(d.path(), "report.json");
    assert_eq!(r["samples"], 400);
    for (key, col) in [("raw", "raw"), ("compensated", "compensated")] {
        let x = c.col(col);
        assert_close(f(&r[key]["mean"]), mean(&x), 1e-12, &format!("{key} mean"));
        assert_close(
            f(&r[key]["variance"]),
            var(&x),
            1e-9,
            &format!("{key} unbiased variance"),
        );
        assert_eq!(f(&r[key]["min"]), min(&x), "{key} min");
        assert_eq!(f(&r[key]["max"]), max(&x), "{key} max");
    }
    let outliers: f64 = c.col("outlier").iter().sum();
    assert_eq!(r["outliers"].as_u64(), Some(outliers as u64));
    assert!(outliers >= 4.0, "the spikes are found: {outliers}");
    let segs = r["segments"].as_array().expect("segments");
    assert_eq!(segs.len(), 4);
    for (k, s) in segs.iter().enumerate() {
        assert_eq!(s["start"].as_u64(), Some(100 * k as u64));
        assert_eq!(s["len"].as_u64(), Some(100));
        assert!(s["slope"].is_f64(), "slope is a number");
    }
    assert_eq!(
        stages(&r),
        [
            "despike:hampel:15:4.5",
            "detrend:segmented:100",
            "smooth:sg5:1"
        ]
    );
}

/// The report's raw figures are `fogkit stats`' of the same input to the
/// bit (one blockwise summary, over more than one block here).
#[test]
fn report_raw_figures_are_stats_figures() {
    let d = tmp();
    let x: Vec<f64> = (0..150_001)
        .map(|i| 236.0 + ((i as f64) * 0.37).sin() * 50.0 + (i % 7) as f64)
        .collect();
    write_rate_csv(d.path(), "rec.csv", &x);
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "-q",
        ],
    );
    let s = ok(d.path(), &["stats", "rec.csv", "--json"]);
    let s: serde_json::Value = serde_json::from_slice(&s.stdout).expect("stats JSON");
    let r = report(d.path(), "r.json");
    for key in ["mean", "variance", "std", "min", "max"] {
        assert_eq!(r["raw"][key], s[key], "{key}");
    }
    assert_eq!(r["samples"], s["samples"]);
}

#[test]
fn report_to_stdout_with_dash() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(30, 6, &[]));
    let r = ok(
        d.path(),
        &["compensate", "rec.csv", "-o", "out.csv", "--report", "-"],
    );
    let j: serde_json::Value = serde_json::from_slice(&r.stdout).expect("JSON on stdout");
    assert_eq!(j["samples"], 30);
}

#[test]
fn default_stage_labels_and_segment() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(50, 7, &[]));
    ok(
        d.path(),
        &["compensate", "rec.csv", "-o", "o.csv", "--report", "r.json"],
    );
    let r = report(d.path(), "r.json");
    assert_eq!(
        stages(&r),
        [
            "despike:hampel:15:4.5",
            "detrend:segmented:1500",
            "smooth:sg5:1"
        ]
    );
    // a record shorter than one segment is one segment
    assert_eq!(r["segments"].as_array().map(Vec::len), Some(1));
    assert_eq!(r["segments"][0]["len"], 50);
}

// --------------------------------------------------------------- detrend

#[test]
fn segmented_slopes_by_hand_and_short_tail_joins() {
    let d = tmp();
    // 1001 samples in segments of 300: the tail of 101 (< 150) joins the
    // last segment, which then has an odd length (group 1 = first 201)
    write_rate_csv(d.path(), "rec.csv", &signal(1001, 8, &[17, 640]));
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--segment",
            "300",
        ],
    );
    let c = Csv::read(&d.path().join("out.csv"));
    let r = report(d.path(), "r.json");
    let segs = r["segments"].as_array().expect("segments");
    let got: Vec<(u64, u64)> = segs
        .iter()
        .map(|s| (s["start"].as_u64().unwrap(), s["len"].as_u64().unwrap()))
        .collect();
    assert_eq!(got, [(0, 300), (300, 300), (600, 401)]);
    let desp = c.col("despiked");
    let trend = c.col("trend");
    let detr = c.col("detrended");
    for s in segs {
        let a = s["start"].as_u64().unwrap() as usize;
        let n = s["len"].as_u64().unwrap() as usize;
        let k = avg_point_slope(&desp[a..a + n]);
        assert_close(f(&s["slope"]), k, 1e-9, "average-point slope");
        let centre = a as f64 + (n as f64 - 1.0) / 2.0;
        for i in a..a + n {
            assert_close(trend[i], k * (i as f64 - centre), 1e-9, "trend K(i - c_j)");
            assert_close(detr[i], desp[i] - trend[i], 1e-12, "detrended");
        }
        // each segment keeps its mean
        assert_close(
            mean(&detr[a..a + n]),
            mean(&desp[a..a + n]),
            1e-12,
            "segment mean kept",
        );
    }
    assert_eq!(stages(&r)[1], "detrend:segmented:300");
}

#[test]
fn detrend_classic_is_one_average_point_line() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(301, 9, &[]));
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--detrend",
            "classic",
            "--segment",
            "50",
        ],
    );
    let c = Csv::read(&d.path().join("out.csv"));
    let r = report(d.path(), "r.json");
    let segs = r["segments"].as_array().expect("segments");
    assert_eq!(segs.len(), 1, "classic ignores --segment");
    assert_eq!(segs[0]["start"], 0);
    assert_eq!(segs[0]["len"], 301);
    let desp = c.col("despiked");
    let k = avg_point_slope(&desp);
    assert_close(f(&segs[0]["slope"]), k, 1e-9, "classic slope");
    assert!(k > 0.001, "the drift of the signal is seen: {k}");
    let trend = c.col("trend");
    for (i, t) in trend.iter().enumerate() {
        assert_close(*t, k * (i as f64 - 150.0), 1e-9, "trend K(i - c)");
    }
    assert_close(mean(&c.col("detrended")), mean(&desp), 1e-12, "mean kept");
    assert_eq!(stages(&r)[1], "detrend:classic");
}

#[test]
fn detrend_lsq_is_a_least_squares_line_per_segment() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(200, 10, &[]));
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--detrend",
            "lsq",
            "--segment",
            "100",
        ],
    );
    let c = Csv::read(&d.path().join("out.csv"));
    let r = report(d.path(), "r.json");
    let segs = r["segments"].as_array().expect("segments");
    assert_eq!(segs.len(), 2);
    let desp = c.col("despiked");
    let trend = c.col("trend");
    for s in segs {
        let a = s["start"].as_u64().unwrap() as usize;
        let n = s["len"].as_u64().unwrap() as usize;
        let k = lsq_slope(&desp[a..a + n]);
        assert_close(f(&s["slope"]), k, 1e-9, "least-squares slope");
        let centre = a as f64 + (n as f64 - 1.0) / 2.0;
        assert_close(trend[a], k * (a as f64 - centre), 1e-9, "lsq trend");
    }
    assert_eq!(stages(&r)[1], "detrend:lsq:100");
}

#[test]
fn detrend_none_leaves_the_signal() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(60, 11, &[]));
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--detrend",
            "none",
        ],
    );
    let c = Csv::read(&d.path().join("out.csv"));
    assert!(c.col("trend").iter().all(|t| *t == 0.0), "trend is 0");
    assert_eq!(c.col("detrended"), c.col("despiked"));
    let r = report(d.path(), "r.json");
    assert_eq!(r["segments"].as_array().map(Vec::len), Some(0));
    assert!(
        stages(&r).iter().all(|s| !s.starts_with("detrend")),
        "{:?}",
        stages(&r)
    );
}

#[test]
fn segment_of_four_is_the_minimum_accepted() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(16, 12, &[]));
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--segment",
            "4",
        ],
    );
    let r = report(d.path(), "r.json");
    assert_eq!(r["segments"].as_array().map(Vec::len), Some(4));
}

// ---------------------------------------------------------------- smooth

fn smooth_only(d: &std::path::Path, x: &[f64], extra: &[&str]) -> Csv {
    write_rate_csv(d, "rec.csv", x);
    let mut args = vec![
        "compensate",
        "rec.csv",
        "-o",
        "out.csv",
        "--report",
        "r.json",
        "--despike",
        "none",
        "--detrend",
        "none",
    ];
    args.extend(extra);
    ok(d, &args);
    Csv::read(&d.join("out.csv"))
}

#[test]
fn smooth_sg5_is_the_papers_five_point_quadratic() {
    let d = tmp();
    let x = signal(40, 13, &[]);
    let c = smooth_only(d.path(), &x, &["--smooth", "sg5"]);
    let y = c.col("compensated");
    for (i, yi) in y.iter().enumerate().take(38).skip(2) {
        assert_close(*yi, sg5_at(&x, i), 1e-12, "sg5 interior (eq. 9)");
    }
    assert_eq!(stages(&report(d.path(), "r.json")), ["smooth:sg5:1"]);
    // a quadratic passes unchanged, end rows included
    let q: Vec<f64> = (0..20)
        .map(|i| 3.0 - 0.5 * i as f64 + 0.25 * (i * i) as f64)
        .collect();
    let c = smooth_only(d.path(), &q, &["--smooth", "sg5"]);
    for (i, (y, q)) in c.col("compensated").iter().zip(&q).enumerate() {
        assert_close(*y, *q, 1e-9, &format!("quadratic kept at row {i}"));
    }
}

#[test]
fn smooth_sg_w_p_is_general_savitzky_golay() {
    let d = tmp();
    let x = signal(40, 14, &[]);
    let c = smooth_only(d.path(), &x, &["--smooth", "sg:7:2"]);
    let y = c.col("compensated");
    for (i, yi) in y.iter().enumerate().take(37).skip(3) {
        assert_close(*yi, sg7q_at(&x, i), 1e-12, "sg:7:2 interior");
    }
    assert_eq!(stages(&report(d.path(), "r.json")), ["smooth:sg:7:2:1"]);
    // order 3 keeps a cubic, polynomial-fit end rows included
    let cubic: Vec<f64> = (0..25)
        .map(|i| {
            let t = i as f64;
            1.0 + 0.3 * t - 0.02 * t * t + 0.001 * t * t * t
        })
        .collect();
    let c = smooth_only(d.path(), &cubic, &["--smooth", "sg:9:3"]);
    for (i, (y, q)) in c.col("compensated").iter().zip(&cubic).enumerate() {
        assert_close(*y, *q, 1e-9, &format!("cubic kept at row {i}"));
    }
}

#[test]
fn smooth_passes_repeat_the_smoother() {
    let d = tmp();
    let x = signal(40, 15, &[]);
    let c = smooth_only(d.path(), &x, &["--smooth", "sg5", "--passes", "2"]);
    let y = c.col("compensated");
    let once: Vec<f64> = (0..40)
        .map(|i| {
            if (2..38).contains(&i) {
                sg5_at(&x, i)
            } else {
                f64::NAN
            }
        })
        .collect();
    for (i, yi) in y.iter().enumerate().take(36).skip(4) {
        assert_close(*yi, sg5_at(&once, i), 1e-12, "two passes of sg5");
    }
    assert_eq!(stages(&report(d.path(), "r.json")), ["smooth:sg5:2"]);
}

#[test]
fn smooth_none_leaves_the_detrended_signal() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(50, 16, &[20]));
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--smooth",
            "none",
        ],
    );
    let c = Csv::read(&d.path().join("out.csv"));
    assert_eq!(c.col("compensated"), c.col("detrended"));
    assert!(stages(&report(d.path(), "r.json"))
        .iter()
        .all(|s| !s.starts_with("smooth")));
}

// --------------------------------------------------------------- despike

#[test]
fn despike_none_keeps_every_sample() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(60, 17, &[10, 30]));
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--despike",
            "none",
        ],
    );
    let c = Csv::read(&d.path().join("out.csv"));
    assert_eq!(c.col("despiked"), c.col("raw"));
    assert!(c.col("outlier").iter().all(|o| *o == 0.0));
    let r = report(d.path(), "r.json");
    assert_eq!(r["outliers"], 0);
    assert!(stages(&r).iter().all(|s| !s.starts_with("despike")));
}

#[test]
fn hampel_replaces_spikes_by_the_window_median() {
    let d = tmp();
    // index 1 is within the first half window: the nearest full window is used
    let spikes = [1, 40, 77, 150];
    let x = signal(200, 18, &spikes);
    write_rate_csv(d.path(), "rec.csv", &x);
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--despike",
            "hampel",
        ],
    );
    let c = Csv::read(&d.path().join("out.csv"));
    let out = c.col("outlier");
    let desp = c.col("despiked");
    let flagged: Vec<usize> = (0..200).filter(|&i| out[i] == 1.0).collect();
    assert_eq!(flagged, spikes, "exactly the spikes are flagged");
    for &i in &spikes {
        // the default window is 15 samples
        let a = i.saturating_sub(7).min(200 - 15);
        assert_eq!(desp[i], median(&x[a..a + 15]), "spike {i} -> window median");
    }
    for i in (0..200).filter(|i| !spikes.contains(i)) {
        assert_eq!(desp[i], x[i], "clean sample {i} kept");
    }
    assert_eq!(report(d.path(), "r.json")["outliers"], 4);
}

#[test]
fn despike_window_sets_the_hampel_window() {
    let d = tmp();
    // a spike two samples wide: the median of 3 around it is the spike
    // itself, the median of 7 is not
    let mut x = signal(100, 19, &[]);
    x[50] += 50.0;
    x[51] = x[50];
    write_rate_csv(d.path(), "rec.csv", &x);
    let outliers = |w: &str| {
        ok(
            d.path(),
            &[
                "compensate",
                "rec.csv",
                "-o",
                "out.csv",
                "--report",
                "r.json",
                "--despike-window",
                w,
            ],
        );
        let r = report(d.path(), "r.json");
        assert_eq!(stages(&r)[0], format!("despike:hampel:{w}:4.5"));
        let c = Csv::read(&d.path().join("out.csv"));
        (0..100)
            .filter(|&i| c.col("outlier")[i] == 1.0)
            .collect::<Vec<_>>()
    };
    let w3 = outliers("3");
    assert!(
        !w3.contains(&50) && !w3.contains(&51),
        "window 3: the wide spike is its own median: {w3:?}"
    );
    let w7 = outliers("7");
    assert!(
        w7.contains(&50) && w7.contains(&51),
        "window 7: the wide spike is found: {w7:?}"
    );
}

#[test]
fn despike_threshold_sets_the_hampel_threshold() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(300, 20, &[100, 200]));
    let outliers = |t: &str| {
        ok(
            d.path(),
            &[
                "compensate",
                "rec.csv",
                "-o",
                "out.csv",
                "--report",
                "r.json",
                "--despike-threshold",
                t,
            ],
        );
        let r = report(d.path(), "r.json");
        assert_eq!(stages(&r)[0], format!("despike:hampel:15:{t}"));
        r["outliers"].as_u64().expect("outliers")
    };
    assert_eq!(outliers("1000"), 0, "nothing is that far out");
    assert_eq!(outliers("4.5"), 2, "the two spikes");
    assert!(outliers("1") > 20, "a low threshold flags noise too");
}

#[test]
fn despike_block_is_accepted() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(300, 21, &[100, 200]));
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--despike-block",
            "50",
        ],
    );
    assert_eq!(report(d.path(), "r.json")["outliers"], 2);
}

// ---------------------------------------------------------- output format

#[test]
fn output_format_f64le_writes_the_compensated_column() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(123, 22, &[60]));
    ok(d.path(), &["compensate", "rec.csv", "-o", "out.csv"]);
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.f64",
            "--output-format",
            "f64le",
        ],
    );
    let bytes = fs::read(d.path().join("out.f64")).expect("out.f64");
    assert_eq!(bytes.len(), 8 * 123);
    let vals: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let want = Csv::read(&d.path().join("out.csv")).col("compensated");
    for (i, (a, b)) in vals.iter().zip(&want).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "row {i}: CSV reads back exactly");
    }
    let stdout = ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "--output-format",
            "f64le",
            "-o",
            "-",
        ],
    )
    .stdout;
    assert_eq!(stdout, bytes, "f64le on standard output");
}

// --------------------------------------------------------- reading input

#[test]
fn column_by_name_and_by_index() {
    let d = tmp();
    let a = signal(30, 23, &[]);
    let b: Vec<f64> = signal(30, 24, &[]).iter().map(|v| v * 2.0).collect();
    let mut text = String::from("a,rate,b\n");
    for i in 0..30 {
        text.push_str(&format!(
            "{},{},{}\n",
            num(a[i]),
            num(a[i] + 1.0),
            num(b[i])
        ));
    }
    write(d.path(), "rec.csv", text);
    let raw = |args: &[&str]| {
        let mut v = vec!["compensate", "rec.csv", "-o", "-"];
        v.extend(args);
        Csv::parse(&ok(d.path(), &v).stdout_str()).col("raw")
    };
    let by_default = raw(&[]);
    assert_eq!(by_default, a.iter().map(|v| v + 1.0).collect::<Vec<_>>());
    assert_eq!(raw(&["--column", "b"]), b);
    assert_eq!(raw(&["--column", "3"]), b);
    assert_eq!(raw(&["--column", "a"]), a);
    assert_eq!(raw(&["--column", "1"]), a);
}

#[test]
fn a_single_column_without_a_header_is_the_rate() {
    let d = tmp();
    let x = signal(20, 25, &[]);
    let text: String = x.iter().map(|v| format!("{}\n", num(*v))).collect();
    write(d.path(), "rec.csv", text);
    let c = Csv::parse(&ok(d.path(), &["compensate", "rec.csv"]).stdout_str());
    assert_eq!(c.col("raw"), x);
}

#[test]
fn time_column_by_name_is_echoed_as_t() {
    let d = tmp();
    let x = signal(20, 26, &[]);
    let mut text = String::from("time,rate\n");
    for (i, v) in x.iter().enumerate() {
        text.push_str(&format!("{},{}\n", num(10.0 + 0.5 * i as f64), num(*v)));
    }
    write(d.path(), "rec.csv", text);
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "--time-column",
            "time",
            "-o",
            "out.csv",
            "--report",
            "r.json",
        ],
    );
    let c = Csv::read(&d.path().join("out.csv"));
    assert_eq!(c.header[..3], ["index", "t", "raw"]);
    let t = c.col("t");
    for (i, v) in t.iter().enumerate() {
        assert_eq!(*v, 10.0 + 0.5 * i as f64);
    }
    assert_eq!(f(&report(d.path(), "r.json")["sample_rate_hz"]), 2.0);
    // without --time-column the `time` column is found by its name (issue 9)
    ok(d.path(), &["compensate", "rec.csv", "-o", "out2.csv"]);
    assert_eq!(
        Csv::read(&d.path().join("out2.csv")).header[..3],
        ["index", "t", "raw"]
    );
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "--time-column",
            "none",
            "-o",
            "out3.csv",
        ],
    );
    assert_eq!(Csv::read(&d.path().join("out3.csv")).header, OUT_COLUMNS);
    // and `--time-column none` ignores a `t` column
    write_t_rate_csv(d.path(), "rec_t.csv", &x, 4.0);
    let c = Csv::parse(
        &ok(
            d.path(),
            &["compensate", "rec_t.csv", "--time-column", "none"],
        )
        .stdout_str(),
    );
    assert_eq!(c.header, OUT_COLUMNS);
}

#[test]
fn sample_rate_flag_sets_the_rate() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(20, 27, &[]));
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "--sample-rate",
            "250",
            "-o",
            "o.csv",
            "--report",
            "r.json",
        ],
    );
    assert_eq!(f(&report(d.path(), "r.json")["sample_rate_hz"]), 250.0);
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "o.csv",
            "--report",
            "r2.json",
        ],
    );
    assert!(
        report(d.path(), "r2.json")["sample_rate_hz"].is_null(),
        "no rate known without a time column or --sample-rate"
    );
}

fn encode(fmt: &str, v: f64) -> Vec<u8> {
    match fmt {
        "f64le" => v.to_le_bytes().to_vec(),
        "f64be" => v.to_be_bytes().to_vec(),
        "f32le" => (v as f32).to_le_bytes().to_vec(),
        "f32be" => (v as f32).to_be_bytes().to_vec(),
        "i32le" => (v as i32).to_le_bytes().to_vec(),
        "i32be" => (v as i32).to_be_bytes().to_vec(),
        "i16le" => (v as i16).to_le_bytes().to_vec(),
        "i16be" => (v as i16).to_be_bytes().to_vec(),
        _ => unreachable!(),
    }
}

#[test]
fn binary_input_in_each_of_the_eight_formats() {
    let d = tmp();
    let ints = [1.0, -2.0, 300.0, 4.0, 5.0, -7.0, 8.0, 9.0, -1000.0, 12.0];
    for fmt in [
        "f64le", "f32le", "i32le", "i16le", "f64be", "f32be", "i32be", "i16be",
    ] {
        let mut vals = ints.to_vec();
        let mut want = ints.to_vec();
        match fmt {
            "f64le" | "f64be" => {
                vals.push(0.1);
                want.push(0.1);
            }
            "f32le" | "f32be" => {
                vals.push(0.1);
                want.push(0.1f32 as f64); // widened exactly
            }
            "i32le" | "i32be" => {
                vals.push(-2_000_000_000.0);
                want.push(-2_000_000_000.0);
            }
            _ => {
                vals.push(-32768.0);
                want.push(-32768.0);
            }
        }
        let bytes: Vec<u8> = vals.iter().flat_map(|v| encode(fmt, *v)).collect();
        let name = format!("rec.{fmt}");
        write(d.path(), &name, &bytes);
        let r = ok(
            d.path(),
            &[
                "compensate",
                &name,
                "--format",
                fmt,
                "-o",
                "-",
                "--despike",
                "none",
            ],
        );
        let c = Csv::parse(&r.stdout_str());
        assert_eq!(c.header, OUT_COLUMNS, "{fmt}: no time column");
        assert_eq!(c.col("raw"), want, "{fmt}");
    }
}

#[test]
fn text_formats_by_extension_and_flag_with_comments() {
    let d = tmp();
    let x = signal(12, 28, &[]);
    let mut ws = String::from("# a comment\nrate other\n");
    for v in &x {
        ws.push_str(&format!("{}\t 5\n", num(*v)));
    }
    ws.push_str("# trailing comment\n");
    for ext in ["tsv", "txt", "dat"] {
        let name = format!("rec.{ext}");
        write(d.path(), &name, &ws);
        let c = Csv::parse(&ok(d.path(), &["compensate", &name]).stdout_str());
        assert_eq!(c.col("raw"), x, ".{ext} is whitespace-separated");
    }
    write(d.path(), "rec.log", &ws);
    let c = Csv::parse(&ok(d.path(), &["compensate", "rec.log", "--format", "tsv"]).stdout_str());
    assert_eq!(c.col("raw"), x, "--format tsv");
    // CSV with comment lines
    let mut csv = String::from("# header follows\nt,rate\n");
    for (i, v) in x.iter().enumerate() {
        csv.push_str(&format!("{i},{}\n", num(*v)));
        if i == 5 {
            csv.push_str("# in between\n");
        }
    }
    write(d.path(), "rec.csv", csv);
    let c = Csv::parse(&ok(d.path(), &["compensate", "rec.csv"]).stdout_str());
    assert_eq!(c.col("raw"), x);
}

#[test]
fn unit_flag_names_the_unit_in_the_report() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(20, 29, &[]));
    for (unit, label) in [
        ("lsb", "LSB"),
        ("deg/s", "deg/s"),
        ("deg/h", "deg/h"),
        ("rad/s", "rad/s"),
    ] {
        let r = ok(
            d.path(),
            &[
                "compensate",
                "rec.csv",
                "--unit",
                unit,
                "-o",
                "o.csv",
                "--report",
                "-",
            ],
        );
        let j: serde_json::Value = serde_json::from_slice(&r.stdout).expect("JSON");
        assert_eq!(j["unit"], label, "--unit {unit}");
        assert_eq!(j["slope_unit"], format!("{label} per sample"));
    }
}

#[test]
fn scale_flag_is_accepted_and_does_not_change_the_numbers() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(40, 30, &[]));
    let plain = ok(d.path(), &["compensate", "rec.csv"]).stdout;
    let scaled = ok(d.path(), &["compensate", "rec.csv", "--scale", "34000"]).stdout;
    assert_eq!(plain, scaled, "the pipeline works in input units");
}

#[test]
fn missing_skip_and_interpolate_are_counted() {
    let d = tmp();
    write(
        d.path(),
        "rec.csv",
        "t,rate\n0,1\n1,NaN\n2,3\n3,\n4,5\n5,6\n6,inf\n7,8\n",
    );
    let run_with = |how: &str| {
        let r = ok(
            d.path(),
            &[
                "compensate",
                "rec.csv",
                "--missing",
                how,
                "-o",
                "out.csv",
                "--report",
                "r.json",
            ]
            .into_iter()
            .chain(ALL_OFF)
            .collect::<Vec<_>>(),
        );
        (
            Csv::read(&d.path().join("out.csv")),
            report(d.path(), "r.json"),
            r.stderr,
        )
    };
    let (c, r, err) = run_with("skip");
    assert_eq!(c.col("raw"), [1.0, 3.0, 5.0, 6.0, 8.0]);
    assert_eq!(c.col("t"), [0.0, 2.0, 4.0, 5.0, 7.0]);
    assert_eq!(r["samples"], 5);
    assert_eq!(r["input_report"]["skipped"], 3);
    assert!(err.contains("3"), "the count is reported: {err:?}");
    let (c, r, err) = run_with("interpolate");
    assert_eq!(c.col("raw"), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
    assert_eq!(r["samples"], 8);
    assert_eq!(r["input_report"]["interpolated"], 3);
    assert!(err.contains("3"), "the count is reported: {err:?}");
}

#[test]
fn gaps_in_the_time_column_are_reported() {
    let d = tmp();
    write(
        d.path(),
        "rec.csv",
        "t,rate\n0,1\n1,2\n2,3\n5,4\n6,5\n7,6\n",
    );
    let r = ok(
        d.path(),
        &["compensate", "rec.csv", "-o", "o.csv", "--report", "r.json"],
    );
    let j = report(d.path(), "r.json");
    assert_eq!(j["input_report"]["gaps"], 1);
    assert_eq!(j["input_report"]["first_gap_line"], 5);
    assert!(
        r.stderr.contains("rec.csv"),
        "a note names the file: {:?}",
        r.stderr
    );
    assert!(
        r.stderr.contains("gap"),
        "a note tells of the gap: {:?}",
        r.stderr
    );
}

// ------------------------------------------------------------------ plot

/// Trend lines in fig2 are drawn in vermillion, 3 px wide (one per
/// segment, and the legend's sample).
pub fn red_lines(svg: &str) -> usize {
    svg.matches("stroke=\"#D55E00\" stroke-width=\"3\"").count()
}

#[test]
fn plot_writes_the_four_figures_as_png_and_svg() {
    let d = tmp();
    write_t_rate_csv(d.path(), "rec.csv", &signal(400, 31, &[50]), 100.0);
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "out.csv",
            "--unit",
            "deg/h",
            "--segment",
            "100",
            "--plot",
            "p/figs",
        ],
    );
    let figs = d.path().join("p/figs");
    for name in ["fig1_raw", "fig2_trend", "fig3_compensated", "fig4_overlay"] {
        let png = fs::read(figs.join(format!("{name}.png"))).expect("PNG written");
        assert!(png.len() > 1000, "{name}.png has content");
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png is a PNG");
        let svg = fs::read_to_string(figs.join(format!("{name}.svg"))).expect("SVG written");
        assert!(svg.contains("<svg"), "{name}.svg is an SVG");
        assert!(svg.contains("rate (deg/h)"), "{name}.svg: y axis with unit");
        assert!(svg.contains("time (s)"), "{name}.svg: x axis with unit");
    }
    // one trend line per segment (4), plus at most a legend sample
    let n = red_lines(&fs::read_to_string(figs.join("fig2_trend.svg")).unwrap());
    assert!((4..=5).contains(&n), "fig2 has a line per segment: {n}");
    assert_eq!(listing(&figs).len(), 8, "{:?}", listing(&figs));
}

/// Issue 7, item 1: values whose range overflows f64 (1e308 and −1e308, or
/// three values of 1.79e308) once hung in plotters' tick search; the
/// figures are drawn with the power of ten in the axis label.
#[test]
fn plot_of_values_whose_range_overflows_ends() {
    let d = tmp();
    write(d.path(), "huge.csv", "rate\n1e308\n-1e308\n1e308\n-1e308\n");
    write(d.path(), "max.csv", "rate\n1.79e308\n1.79e308\n1.79e308\n");
    write(
        d.path(),
        "tiny.csv",
        "rate\n1e-310\n3e-310\n2e-310\n5e-324\n",
    );
    // three values of 1.79e308 overflow the segment means: a clean error,
    // in time, and no output (not NaN columns, not a hang)
    let r = run_within(
        d.path(),
        &["compensate", "max.csv", "-o", "o.csv", "--plot", "figs-max"],
        60,
    );
    check_bad(
        &r,
        &["compensate", "max.csv"],
        &["max.csv", "sample 0", "not finite", "1e300"],
    );
    assert!(!d.path().join("o.csv").exists() && !d.path().join("figs-max").exists());
    for (rec, exp) in [("huge.csv", "10³⁰⁸"), ("tiny.csv", "10⁻³¹⁰")] {
        let figs = format!("figs-{rec}");
        ok_within(
            d.path(),
            &["compensate", rec, "-o", "o.csv", "--plot", &figs],
            60,
        );
        for name in ["fig1_raw", "fig2_trend", "fig3_compensated", "fig4_overlay"] {
            let png = fs::read(d.path().join(&figs).join(format!("{name}.png"))).expect("PNG");
            assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{rec}: {name}.png");
            let svg =
                fs::read_to_string(d.path().join(&figs).join(format!("{name}.svg"))).expect("SVG");
            assert!(svg.trim_end().ends_with("</svg>"), "{rec}: {name}.svg");
        }
        let svg = fs::read_to_string(d.path().join(&figs).join("fig1_raw.svg")).unwrap();
        assert!(
            svg.contains(&format!("rate (LSB) × {exp}")),
            "{rec}: the y label carries the power of ten"
        );
    }
}

/// The texts of an SVG (plotters writes each as one `<text>` element).
fn svg_texts(svg: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        let after = &rest[i..];
        let (Some(open_end), Some(close)) = (after.find('>'), after.find("</text>")) else {
            break;
        };
        out.push(after[open_end + 1..close].trim().to_string());
        rest = &after[close + 7..];
    }
    out
}

/// Polylines of `color` (e.g. `#000000`) `width` px wide.
fn polylines(svg: &str, color: &str, width: u32) -> usize {
    svg.matches(&format!("stroke=\"{color}\" stroke-width=\"{width}\""))
        .count()
}

/// A paper-like record with its truth file, compensated with `--plot`.
fn paper_figures(d: &std::path::Path, extra: &[&str]) -> std::path::PathBuf {
    ok(
        d,
        &[
            "simulate",
            "-q",
            "--preset",
            "paper",
            "--seed",
            "4",
            "-o",
            "rec.csv",
            "--truth",
            "truth.csv",
        ],
    );
    let mut args = vec!["compensate", "rec.csv", "-o", "out.csv", "--plot", "figs"];
    args.extend(extra);
    ok(d, &args);
    d.join("figs")
}

/// Issue 9, figures: the data behind the trend (moving means), the segment
/// boundaries, each K labelled, the true signal dashed with `--truth`, a
/// right axis in deg/h with `--scale`, the outliers marked, the zoom, tick
/// labels without `1000.0` or `1.0e-1`, titles naming the file.
#[test]
fn plot_figures_show_the_data_the_truth_and_deg_h() {
    let d = tmp();
    let figs = paper_figures(d.path(), &["--scale", "34000", "--truth", "truth.csv"]);
    let svg = |name: &str| fs::read_to_string(figs.join(format!("{name}.svg"))).expect(name);
    let all: Vec<(String, String)> = ["fig1_raw", "fig2_trend", "fig3_compensated", "fig4_overlay"]
        .iter()
        .map(|n| (n.to_string(), svg(n)))
        .collect();
    for (name, s) in &all {
        let texts = svg_texts(s);
        let has = |t: &str| texts.iter().any(|x| x.contains(t));
        assert!(
            has("rec.csv") && has("90 s at 100 Hz"),
            "{name}: title: {texts:?}"
        );
        assert!(
            has("rate (LSB)") && has("rate (deg/h)"),
            "{name}: both axes: {texts:?}"
        );
        for t in &texts {
            assert!(
                !t.ends_with(".0") || t.contains('.') && t.len() <= 4,
                "{name}: {t:?}"
            );
            let c: Vec<char> = t.chars().collect();
            let e_form = c.windows(3).any(|w| {
                w[0].is_ascii_digit()
                    && w[1] == 'e'
                    && (w[2].is_ascii_digit() || "+-".contains(w[2]))
            });
            assert!(!e_form, "{name}: {t:?}");
            assert!(!t.contains("1000.0") && !t.contains("NaN"), "{name}: {t:?}");
        }
        // self-contained: nothing the SVG would fetch
        assert!(!s.contains("href") && !s.contains("url("), "{name}");
    }
    let trend = &all[1].1;
    let texts = svg_texts(trend);
    let ks = texts.iter().filter(|t| t.starts_with("K = ")).count();
    assert_eq!(ks, 6, "one K per segment: {texts:?}");
    assert!(texts.iter().any(|t| t.ends_with(" deg/h/h")), "{texts:?}");
    assert!(texts.iter().any(|t| t == "segment boundaries"), "{texts:?}");
    assert!(
        texts.iter().any(|t| t.starts_with("true signal (truth")),
        "{texts:?}"
    );
    assert!(
        texts.iter().any(|t| t.starts_with("despiked, moving mean")),
        "{texts:?}"
    );
    // dotted boundaries (5 lines of many dots) and the dashed truth (many dashes)
    assert!(polylines(trend, "#787878", 1) > 5 * 20, "dotted boundaries");
    assert!(polylines(trend, "#000000", 2) > 50, "the dashed truth line");
    assert_eq!(red_lines(trend), 7, "six segments and the legend's sample");
    // without --truth: no true signal
    let d2 = tmp();
    let figs2 = paper_figures(d2.path(), &[]);
    let t2 = svg_texts(&fs::read_to_string(figs2.join("fig2_trend.svg")).unwrap());
    assert!(!t2.iter().any(|t| t.starts_with("true signal")), "{t2:?}");
    assert!(
        !t2.iter().any(|t| t == "rate (deg/h)"),
        "no unit, no right axis: {t2:?}"
    );
    // the overlay: variance reduction in the subtitle, outliers, the zoom
    let texts = svg_texts(&all[3].1);
    let has = |t: &str| texts.iter().any(|x| x.contains(t));
    assert!(has("variance ") && has("(reduced "), "{texts:?}");
    assert!(
        has("flagged outliers (") && has("zoom: 2 s around the first flagged outlier"),
        "{texts:?}"
    );
    let raw = svg_texts(&all[0].1);
    assert!(
        raw.iter().any(|t| t.starts_with("moving mean (1 s)")),
        "{raw:?}"
    );
}

/// Issue 9: `--plot figs.png` (a file name for a directory option) is an
/// error that says so, before any work: exit 2, one line, nothing written.
#[test]
fn plot_with_a_figure_file_name_is_refused() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(100, 3, &[]));
    for p in ["figs.png", "figs.SVG"] {
        bad(
            d.path(),
            &["compensate", "rec.csv", "-o", "o.csv", "--plot", p],
            &[p, "--plot takes a directory", "not a file name ending in"],
        );
        assert_eq!(listing(d.path()), ["rec.csv".to_string()].into());
    }
}

/// Issue 9: `--truth` is checked: a missing `trend` column, a wrong length
/// or a bad number is exit 2 with a line naming the truth file; nothing is
/// written.
#[test]
fn truth_file_is_validated() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(50, 3, &[]));
    let rows = |n: usize| {
        let mut s = String::from("t,true_rate,bias,trend,noise,spike\n");
        for i in 0..n {
            s.push_str(&format!("{i},1,2,0.5,0,0\n"));
        }
        s
    };
    write(d.path(), "short.csv", rows(49));
    write(d.path(), "notrend.csv", "t,true_rate,bias\n0,1,2\n");
    write(d.path(), "badnum.csv", rows(3).replace("0.5", "x"));
    write(d.path(), "good.csv", rows(50));
    let before = listing(d.path());
    for (t, needles) in [
        (
            "short.csv",
            vec!["short.csv", "--truth", "49 rows", "50 samples"],
        ),
        ("notrend.csv", vec!["notrend.csv", "no column 'trend'"]),
        (
            "badnum.csv",
            vec!["badnum.csv:2", "column 'trend'", "\"x\""],
        ),
        ("missing.csv", vec!["missing.csv", "--truth", "cannot read"]),
    ] {
        bad(
            d.path(),
            &[
                "compensate",
                "rec.csv",
                "-o",
                "o.csv",
                "--plot",
                "figs",
                "--truth",
                t,
            ],
            &needles,
        );
        assert_eq!(listing(d.path()), before, "{t}: nothing written");
    }
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "-o",
            "o.csv",
            "--plot",
            "figs",
            "--truth",
            "good.csv",
        ],
    );
    assert_eq!(listing(&d.path().join("figs")).len(), 8);
}

// ------------------------------------------------------------ odds and ends

#[test]
fn report_keys_come_in_the_contracts_order() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(30, 33, &[]));
    ok(
        d.path(),
        &["compensate", "rec.csv", "-o", "o.csv", "--report", "r.json"],
    );
    let text = fs::read_to_string(d.path().join("r.json")).unwrap();
    let pos: Vec<usize> = [
        "\"samples\"",
        "\"raw\"",
        "\"compensated\"",
        "\"outliers\"",
        "\"segments\"",
        "\"stages\"",
    ]
    .iter()
    .map(|k| text.find(k).unwrap_or_else(|| panic!("{k} in the report")))
    .collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "{pos:?}");
    let j = report(d.path(), "r.json");
    for part in ["raw", "compensated"] {
        let keys: Vec<&String> = j[part].as_object().expect("an object").keys().collect();
        for k in ["mean", "variance", "min", "max"] {
            assert!(keys.iter().any(|x| *x == k), "{part}.{k}");
        }
    }
}

/// A run says what it did in one line on standard error (issue 9); `-q`
/// silences it and changes nothing else; no progress bar when standard
/// error is not a terminal.
#[test]
fn quiet_changes_nothing_and_a_clean_run_says_one_line() {
    let d = tmp();
    write_rate_csv(d.path(), "rec.csv", &signal(60, 34, &[]));
    let a = ok(d.path(), &["compensate", "rec.csv"]);
    let b = ok(d.path(), &["compensate", "rec.csv", "-q"]);
    let c = ok(d.path(), &["compensate", "rec.csv", "--quiet"]);
    assert_eq!(a.stdout, b.stdout);
    assert_eq!(a.stdout, c.stdout);
    for r in [&b, &c] {
        assert_eq!(r.stderr, "", "-q: nothing on standard error");
    }
    assert_eq!(a.stderr.lines().count(), 1, "{}", a.stderr);
    for k in [
        "fogkit compensate: rec.csv: 60 samples",
        "outliers replaced",
        "variance",
        "LSB^2",
        "x lower",
        "wrote standard output",
    ] {
        assert!(a.stderr.contains(k), "{k:?} in {}", a.stderr);
    }
    let e = ok(
        d.path(),
        &["compensate", "rec.csv", "-o", "o.csv", "--report", "r.json"],
    );
    assert!(e.stderr.contains("wrote o.csv, r.json"), "{}", e.stderr);
}

/// REPORT.json with a known unit: every figure in °/h too, the variance
/// reduction and the outliers by sign (issue 9), checked against the
/// compensated CSV.
#[test]
fn report_in_physical_units() {
    let d = tmp();
    let mut x = signal(3000, 34, &[]);
    x[500] += 900.0;
    x[1500] -= 700.0;
    x[2500] += 800.0;
    write_rate_csv(d.path(), "rec.csv", &x);
    ok(
        d.path(),
        &[
            "compensate",
            "rec.csv",
            "--sample-rate",
            "100",
            "--scale",
            "34000",
            "-o",
            "o.csv",
            "--report",
            "r.json",
        ],
    );
    let j = report(d.path(), "r.json");
    let k = 3600.0 / 34000.0;
    for part in ["raw", "compensated"] {
        let g = |key: &str| f(&j[part][key]);
        let h = |key: &str| f(&j[format!("{part}_deg_h")][key]);
        assert_close(h("mean"), g("mean") * k, 1e-12, "mean deg/h");
        assert_close(h("variance"), g("variance") * k * k, 1e-12, "variance");
        assert_close(h("std"), g("variance").sqrt() * k, 1e-12, "std");
        assert_close(g("std"), g("variance").sqrt(), 1e-15, "std");
        assert_close(h("min"), g("min") * k, 1e-12, "min");
        assert_close(h("max"), g("max") * k, 1e-12, "max");
        assert_eq!(j[format!("{part}_deg_h")]["variance_unit"], "(deg/h)^2");
    }
    assert_eq!(j["variance_unit"], "LSB^2");
    assert_close(
        f(&j["variance_reduction"]),
        f(&j["raw"]["variance"]) / f(&j["compensated"]["variance"]),
        1e-15,
        "variance reduction",
    );
    assert_eq!(j["outliers_positive"], 2);
    assert_eq!(j["outliers_negative"], 1);
    assert_eq!(j["outliers"], 3);
    for s in j["segments"].as_array().unwrap() {
        assert_close(f(&s["slope_per_s"]), f(&s["slope"]) * 100.0, 1e-12, "per s");
        assert_close(
            f(&s["slope_deg_h_per_h"]),
            f(&s["slope"]) * 100.0 * k * 3600.0,
            1e-12,
            "deg/h per h",
        );
    }
    // without a known unit the °/h parts are null
    ok(
        d.path(),
        &["compensate", "rec.csv", "-o", "p.csv", "--report", "s.json"],
    );
    let j = report(d.path(), "s.json");
    assert!(j["raw_deg_h"].is_null() && j["compensated_deg_h"].is_null());
    assert!(j["segments"][0]["slope_per_s"].is_null());
}

#[test]
fn output_may_replace_its_own_input() {
    let d = tmp();
    let x = signal(30, 35, &[]);
    write_rate_csv(d.path(), "rec.csv", &x);
    ok(d.path(), &["compensate", "rec.csv", "-o", "rec.csv"]);
    let c = Csv::read(&d.path().join("rec.csv"));
    assert_eq!(c.header, OUT_COLUMNS);
    assert_eq!(
        c.col("raw"),
        x,
        "the whole input was read before the rename"
    );
}

#[test]
fn crlf_quoted_and_spaced_headers_are_read() {
    let d = tmp();
    for (name, text) in [
        ("crlf.csv", "t,rate\r\n0,1\r\n1,2\r\n2,3\r\n3,5\r\n"),
        ("quoted.csv", "\"t\",\"rate\"\n0,1\n1,2\n2,3\n3,5\n"),
        ("spaced.csv", "t, rate\n0, 1\n1, 2\n2, 3\n3, 5\n"),
    ] {
        write(d.path(), name, text);
        let c = Csv::parse(&ok(d.path(), &["compensate", name]).stdout_str());
        assert_eq!(c.header[1], "t", "{name}: time column found");
        assert_eq!(c.col("raw"), [1.0, 2.0, 3.0, 5.0], "{name}");
    }
}

#[test]
fn tiny_records_run_through_every_stage() {
    let d = tmp();
    for n in 1..=6usize {
        let x: Vec<f64> = (1..=n).map(|i| i as f64).collect();
        write_rate_csv(d.path(), "rec.csv", &x);
        ok(
            d.path(),
            &["compensate", "rec.csv", "-o", "o.csv", "--report", "r.json"],
        );
        let r = report(d.path(), "r.json");
        assert_eq!(r["samples"], n);
        assert_eq!(f(&r["raw"]["mean"]), mean(&x), "n = {n}");
        if n == 1 {
            assert!(r["raw"]["variance"].is_null(), "no variance of one sample");
            assert_eq!(f(&r["segments"][0]["slope"]), 0.0);
        } else {
            assert_close(f(&r["raw"]["variance"]), var(&x), 1e-12, "variance");
            // a straight line: K = 1 and the compensated record is flat
            assert_close(f(&r["segments"][0]["slope"]), 1.0, 1e-12, "slope");
            for v in Csv::read(&d.path().join("o.csv")).col("compensated") {
                assert_close(v, mean(&x), 1e-12, &format!("n = {n}: flat"));
            }
        }
    }
}

#[test]
fn missing_values_in_binary_input() {
    let d = tmp();
    let bytes: Vec<u8> = [1.0, f64::NAN, 3.0, 4.0]
        .iter()
        .flat_map(|v: &f64| v.to_be_bytes())
        .collect();
    write(d.path(), "rec.bin", bytes);
    let mut args = vec![
        "compensate",
        "rec.bin",
        "--format",
        "f64be",
        "--missing",
        "interpolate",
        "-o",
        "-",
    ];
    args.extend(ALL_OFF);
    let r = ok(d.path(), &args);
    assert_eq!(Csv::parse(&r.stdout_str()).col("raw"), [1.0, 2.0, 3.0, 4.0]);
    assert!(
        r.stderr.contains("rec.bin"),
        "the count is noted: {}",
        r.stderr
    );
}
