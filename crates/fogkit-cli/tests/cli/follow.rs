//! `compensate --follow`: a growing file written in irregular pieces (split
//! inside lines) and a slowly fed pipe give the batch output of the same
//! data byte for byte, and the same report; Ctrl-C, SIGTERM and
//! `--duration` are normal ends; rows that are final are in the output
//! while the writer pauses; bad settings and bad rows arriving late fail
//! with the one-line error and leave no output.
//!
//! No timing is asserted: waits have generous timeouts that only turn a
//! hang into a failure.

use super::common::*;
use std::fs;
use std::io::Write;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Generous bound on any wait (a hang fails the test instead of stalling).
const HANG: Duration = Duration::from_secs(120);

fn spawn(dir: &Path, args: &[&str], stdin: Stdio) -> Child {
    Command::new(assert_cmd::cargo::cargo_bin("fogkit"))
        .current_dir(dir)
        .args(args)
        .stdin(stdin)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fogkit starts")
}

/// Wait for the child (killed after [`HANG`]); its exit code and stderr.
fn finish(mut c: Child) -> (Option<i32>, String) {
    let t0 = Instant::now();
    loop {
        if c.try_wait().expect("wait").is_some() {
            break;
        }
        if t0.elapsed() > HANG {
            let _ = c.kill();
            panic!("fogkit --follow did not end");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = c.wait_with_output().expect("output");
    (
        out.status.code(),
        String::from_utf8(out.stderr).expect("UTF-8"),
    )
}

fn signal_to(c: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &c.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(ok.success());
}

/// Wait until `cond` holds (failing after [`HANG`]).
fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < HANG, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A CSV recording with a time column, spikes included.
fn recording(n: usize, seed: u64) -> Vec<u8> {
    let x = signal(n, seed, &[100, 2500, 7777, n / 2]);
    let mut s = String::from("t,rate\n");
    for (i, v) in x.iter().enumerate() {
        s.push_str(&format!("{},{}\n", num(i as f64 / 100.0), num(*v)));
    }
    s.into_bytes()
}

/// Irregular piece sizes (1 to ~3000 bytes), deterministic.
fn pieces(len: usize, seed: u64) -> Vec<usize> {
    let mut x = seed | 1;
    let mut out = Vec::new();
    let mut at = 0;
    while at < len {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let k = match x % 4 {
            0 => 1 + (x >> 8) as usize % 7,
            1 => 1 + (x >> 8) as usize % 300,
            _ => 1 + (x >> 8) as usize % 3000,
        };
        let k = k.min(len - at);
        out.push(k);
        at += k;
    }
    out
}

/// Append `data` to `path` in irregular pieces with short pauses.
fn write_slowly(path: &Path, data: &[u8], seed: u64) {
    let mut f = fs::OpenOptions::new().append(true).open(path).unwrap();
    let mut at = 0;
    for (j, k) in pieces(data.len(), seed).into_iter().enumerate() {
        f.write_all(&data[at..at + k]).unwrap();
        f.flush().unwrap();
        at += k;
        if j % 5 == 0 {
            std::thread::sleep(Duration::from_millis(3));
        }
    }
}

fn data_rows(path: &Path) -> usize {
    fs::read(path)
        .map(|b| b.iter().filter(|&&c| c == b'\n').count().saturating_sub(1))
        .unwrap_or(0)
}

/// Batch `compensate` of `input` (a file in `dir`) with `extra` flags:
/// writes `batch.csv` and `batch.json`.
fn batch(dir: &Path, input: &str, extra: &[&str]) -> (Vec<u8>, serde_json::Value) {
    let mut args = vec![
        "compensate",
        input,
        "-o",
        "batch.csv",
        "--report",
        "batch.json",
        "-q",
    ];
    args.extend_from_slice(extra);
    ok(dir, &args);
    (
        fs::read(dir.join("batch.csv")).unwrap(),
        report(dir, "batch.json"),
    )
}

#[test]
fn growing_file_then_sigint_is_the_batch_output() {
    let d = tmp();
    let data = recording(20_000, 11);
    // the batch reference, from the complete file under another name
    write(d.path(), "whole.csv", &data);
    let (want, want_report) = batch(d.path(), "whole.csv", &[]);
    // the live file starts with part of the header: opening waits for it
    write(d.path(), "live.csv", &data[..3]);
    let c = spawn(
        d.path(),
        &[
            "compensate",
            "--follow",
            "live.csv",
            "-o",
            "out.csv",
            "--report",
            "out.json",
        ],
        Stdio::null(),
    );
    write_slowly(&d.path().join("live.csv"), &data[3..], 5);
    // the live output exists once following has started (stop mode armed)
    wait_for("out.csv", || d.path().join("out.csv").exists());
    signal_to(&c, "-INT");
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert!(err.contains("until SIGINT"), "{err}");
    assert_eq!(
        fs::read(d.path().join("out.csv")).unwrap(),
        want,
        "rows differ"
    );
    let mut got = report(d.path(), "out.json");
    assert_eq!(got["input"], "live.csv");
    got["input"] = want_report["input"].clone();
    assert_eq!(got, want_report);
    // nothing else left behind (no temporary files)
    let names = listing(d.path());
    let expect: std::collections::BTreeSet<String> = [
        "batch.csv",
        "batch.json",
        "live.csv",
        "out.csv",
        "out.json",
        "whole.csv",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    assert_eq!(names, expect);
}

#[test]
fn sigterm_and_duration_are_normal_ends_too() {
    let d = tmp();
    let data = recording(6000, 12);
    write(d.path(), "rec.csv", &data);
    let (want, want_report) = batch(d.path(), "rec.csv", &[]);
    // --duration: the file is complete; following ends after 0.3 s
    let r = ok_within(
        d.path(),
        &[
            "compensate",
            "--follow",
            "rec.csv",
            "--duration",
            "0.3",
            "-o",
            "a.csv",
            "--report",
            "a.json",
        ],
        120,
    );
    assert!(r.stderr.contains("until --duration"), "{}", r.stderr);
    assert_eq!(fs::read(d.path().join("a.csv")).unwrap(), want);
    assert_eq!(report(d.path(), "a.json"), want_report);
    // SIGTERM
    let c = spawn(
        d.path(),
        &["compensate", "--follow", "rec.csv", "-o", "b.csv"],
        Stdio::null(),
    );
    wait_for("b.csv", || d.path().join("b.csv").exists());
    signal_to(&c, "-TERM");
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert_eq!(fs::read(d.path().join("b.csv")).unwrap(), want);
}

#[test]
fn binary_file_followed_is_the_batch_output() {
    let d = tmp();
    let x = signal(9000, 21, &[1234, 5000]);
    let bytes: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
    write(d.path(), "whole.f64", &bytes);
    let (want, _) = batch(d.path(), "whole.f64", &["--sample-rate", "100"]);
    // 5 bytes: not even one element yet
    write(d.path(), "live.f64", &bytes[..5]);
    let c = spawn(
        d.path(),
        &[
            "compensate",
            "--follow",
            "live.f64",
            "--sample-rate",
            "100",
            "-o",
            "out.csv",
        ],
        Stdio::null(),
    );
    write_slowly(&d.path().join("live.f64"), &bytes[5..], 9);
    wait_for("out.csv", || d.path().join("out.csv").exists());
    signal_to(&c, "-INT");
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert_eq!(fs::read(d.path().join("out.csv")).unwrap(), want);
}

/// Feed `data` to the child's standard input slowly, then close it.
fn feed_pipe(c: &mut Child, data: &[u8], seed: u64) {
    let mut stdin = c.stdin.take().expect("piped stdin");
    let mut at = 0;
    for (j, k) in pieces(data.len(), seed).into_iter().enumerate() {
        stdin.write_all(&data[at..at + k]).unwrap();
        stdin.flush().unwrap();
        at += k;
        if j % 7 == 0 {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    // dropped: the writer closes the pipe, the input ends
}

#[test]
fn pipe_fed_slowly_and_closed_is_the_batch_output() {
    let d = tmp();
    let data = recording(12_000, 13);
    write(d.path(), "whole.csv", &data);
    let (want, want_report) = batch(d.path(), "whole.csv", &[]);
    let mut c = spawn(
        d.path(),
        &[
            "compensate",
            "--follow",
            "-",
            "-o",
            "out.csv",
            "--report",
            "out.json",
        ],
        Stdio::piped(),
    );
    feed_pipe(&mut c, &data, 3);
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert!(err.contains("until end of input"), "{err}");
    assert_eq!(fs::read(d.path().join("out.csv")).unwrap(), want);
    let mut got = report(d.path(), "out.json");
    assert_eq!(got["input"], "<stdin>");
    got["input"] = want_report["input"].clone();
    assert_eq!(got, want_report);
}

#[test]
fn binary_pipe_with_f64le_output_is_the_batch_output() {
    let d = tmp();
    let x = signal(7000, 31, &[10, 3000]);
    let bytes: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
    write(d.path(), "whole.f64", &bytes);
    ok(
        d.path(),
        &[
            "compensate",
            "whole.f64",
            "--output-format",
            "f64le",
            "-o",
            "batch.f64",
            "-q",
        ],
    );
    let mut c = spawn(
        d.path(),
        &[
            "compensate",
            "--follow",
            "-",
            "--format",
            "f64le",
            "--output-format",
            "f64le",
            "-o",
            "out.f64",
        ],
        Stdio::piped(),
    );
    feed_pipe(&mut c, &bytes, 4);
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert_eq!(
        fs::read(d.path().join("out.f64")).unwrap(),
        fs::read(d.path().join("batch.f64")).unwrap()
    );
}

#[test]
fn final_rows_are_in_the_output_while_the_writer_pauses() {
    let d = tmp();
    let data = recording(20_000, 14);
    write(d.path(), "whole.csv", &data);
    let (want, _) = batch(d.path(), "whole.csv", &[]);
    let lookahead = {
        use fogkit::Stage;
        fogkit::pipeline::Pipeline::new(&fogkit::pipeline::PipelineConfig::default())
            .unwrap()
            .lookahead()
    };
    // 1.5 segments + the despiker's and the smoother's look-ahead
    assert_eq!(lookahead, 2250 + 2249 + 2);
    let nl: Vec<usize> = data
        .iter()
        .enumerate()
        .filter(|(_, &b)| b == b'\n')
        .map(|(i, _)| i)
        .collect();
    write(d.path(), "live.csv", b"");
    let c = spawn(
        d.path(),
        &["compensate", "--follow", "live.csv", "-o", "out.csv"],
        Stdio::null(),
    );
    let live = d.path().join("live.csv");
    let out = d.path().join("out.csv");
    let mut at = 0;
    // pause after 6000, 12000 and 16000 rows, each time inside the next line
    for rows in [6000usize, 12_000, 16_000] {
        let end = nl[rows] + 4; // the header is line 0: `rows` data rows and 3 bytes
        write_slowly(&live, &data[at..end], rows as u64);
        at = end;
        let need = rows - lookahead;
        wait_for("the final rows", || data_rows(&out) >= need);
        // the rows final at this pause may still be being written: read
        // the output once it has stopped growing (a reader may see a row
        // half-written while a write is under way, as `tail -f` does)
        let mut last = fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
        wait_for("the output to settle", || {
            std::thread::sleep(Duration::from_millis(150));
            let now = fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
            std::mem::replace(&mut last, now) == now
        });
        // what is there is the batch output's beginning, whole rows only
        let got = fs::read(&out).unwrap();
        assert!(got.len() <= want.len() && want.starts_with(&got[..got.len()]));
        assert_eq!(got.last(), Some(&b'\n'), "no half row");
        assert!(
            data_rows(&out) <= rows,
            "no row before its line is complete"
        );
    }
    write_slowly(&live, &data[at..], 1);
    signal_to(&c, "-INT");
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert_eq!(fs::read(&out).unwrap(), want);
}

#[test]
fn bad_settings_with_follow() {
    let d = tmp();
    write(d.path(), "rec.csv", recording(100, 1));
    for v in ["0", "-1", "nan", "inf", "-inf", "1e300"] {
        let flag = format!("--duration={v}");
        bad(
            d.path(),
            &["compensate", "--follow", "rec.csv", &flag, "-o", "o.csv"],
            &["--duration", "seconds"],
        );
    }
    // not a number, and --duration without --follow: usage errors
    for args in [
        &[
            "compensate",
            "--follow",
            "rec.csv",
            "--duration",
            "soon",
            "-o",
            "o.csv",
        ][..],
        &["compensate", "rec.csv", "--duration", "5", "-o", "o.csv"][..],
    ] {
        let r = run(d.path(), args);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert!(!d.path().join("o.csv").exists());
    }
    bad(
        d.path(),
        &[
            "compensate",
            "--follow",
            "rec.csv",
            "--detrend",
            "classic",
            "-o",
            "o.csv",
        ],
        &["--follow", "classic"],
    );
    write(
        d.path(),
        "truth.csv",
        "t,true_rate,bias,trend,noise,spike\n",
    );
    bad(
        d.path(),
        &[
            "compensate",
            "--follow",
            "rec.csv",
            "--truth",
            "truth.csv",
            "--plot",
            "figs",
        ],
        &["--truth"],
    );
    // following the file it writes would never end: refused, input kept
    bad(
        d.path(),
        &["compensate", "--follow", "rec.csv", "-o", "rec.csv"],
        &["rec.csv", "the input"],
    );
}

#[test]
fn a_bad_row_arriving_later_fails_and_leaves_no_output() {
    let d = tmp();
    let mut data = recording(8000, 15);
    // line 6003 of the file (the header is line 1): a bad rate
    let good = data.clone();
    let nl: Vec<usize> = good
        .iter()
        .enumerate()
        .filter(|(_, &b)| b == b'\n')
        .map(|(i, _)| i)
        .collect();
    data.truncate(nl[6001] + 1);
    data.extend_from_slice(b"60.02,12;5\n");
    data.extend_from_slice(&good[nl[6002] + 1..]);
    write(d.path(), "live.csv", &data[..2000]);
    let c = spawn(
        d.path(),
        &[
            "compensate",
            "--follow",
            "live.csv",
            "-o",
            "out.csv",
            "--report",
            "out.json",
        ],
        Stdio::null(),
    );
    write_slowly(&d.path().join("live.csv"), &data[2000..], 2);
    let (code, err) = finish(c);
    assert_eq!(code, Some(2), "stderr: {err}");
    let err = err.trim_end();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("error: live.csv:6003:"), "{err}");
    assert!(!d.path().join("out.csv").exists(), "no output left");
    assert!(!d.path().join("out.json").exists(), "no report left");
    assert_eq!(listing(d.path()).len(), 1, "{:?}", listing(d.path()));
}

#[test]
fn a_followed_file_truncated_under_it_is_an_error() {
    let d = tmp();
    let data = recording(3000, 16);
    write(d.path(), "live.csv", &data);
    let c = spawn(
        d.path(),
        &["compensate", "--follow", "live.csv", "-o", "out.csv"],
        Stdio::null(),
    );
    // following has started (it has read past byte 100): cut the file, as
    // a restarted logger would
    wait_for("out.csv", || d.path().join("out.csv").exists());
    fs::write(d.path().join("live.csv"), &data[..100]).unwrap();
    let (code, err) = finish(c);
    assert_eq!(code, Some(2), "stderr: {err}");
    let err = err.trim_end();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("live.csv") && err.contains("truncated"),
        "{err}"
    );
    assert!(!d.path().join("out.csv").exists());
}

/// A stop while a pipe's writer is in the middle of a row (a line, a
/// binary element): that torn row is dropped (a note says so), the rows
/// before it are the batch output of the complete rows, exit 0.
#[test]
fn a_stop_inside_a_row_drops_the_torn_row() {
    let d = tmp();
    let data = recording(7000, 17);
    let nl: Vec<usize> = data
        .iter()
        .enumerate()
        .filter(|(_, &b)| b == b'\n')
        .map(|(i, _)| i)
        .collect();
    // 6000 complete rows, then 4 bytes of the next
    let whole = &data[..nl[6000] + 1];
    write(d.path(), "whole.csv", whole);
    let (want, _) = batch(d.path(), "whole.csv", &[]);
    let mut c = spawn(
        d.path(),
        &["compensate", "--follow", "-", "-o", "out.csv"],
        Stdio::piped(),
    );
    let mut stdin = c.stdin.take().unwrap();
    stdin.write_all(&data[..nl[6000] + 5]).unwrap();
    stdin.flush().unwrap();
    // the rows final so far are out: following is under way
    let out = d.path().join("out.csv");
    wait_for("rows", || data_rows(&out) > 0);
    signal_to(&c, "-INT");
    let (code, err) = finish(c);
    drop(stdin);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert!(err.contains("stopped inside a row: its 4 bytes"), "{err}");
    assert_eq!(fs::read(&out).unwrap(), want);

    // f64le: 5000 elements and 3 bytes of the next
    let x = signal(6000, 18, &[77]);
    let bytes: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
    write(d.path(), "whole.f64", &bytes[..5000 * 8]);
    let (want, _) = batch(d.path(), "whole.f64", &[]);
    let mut c = spawn(
        d.path(),
        &[
            "compensate",
            "--follow",
            "-",
            "--format",
            "f64le",
            "-o",
            "b.csv",
        ],
        Stdio::piped(),
    );
    let mut stdin = c.stdin.take().unwrap();
    stdin.write_all(&bytes[..5000 * 8 + 3]).unwrap();
    stdin.flush().unwrap();
    let out = d.path().join("b.csv");
    wait_for("rows", || data_rows(&out) > 0);
    signal_to(&c, "-INT");
    let (code, err) = finish(c);
    drop(stdin);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert!(err.contains("its 3 bytes"), "{err}");
    assert_eq!(fs::read(&out).unwrap(), want);
}

#[test]
fn serial_frames_through_a_pipe_are_the_batch_output() {
    use fogkit::frames::kvh1750::{self, Kvh1750Frame};
    let d = tmp();
    let x = signal(6000, 41, &[700, 3100]);
    let mut cap: Vec<u8> = Vec::new();
    for (i, v) in x.iter().enumerate() {
        let f = Kvh1750Frame {
            gyro: [0.0, 0.0, *v as f32],
            accel: [0.0, 0.0, -9.81],
            status: 0x77,
            sequence: (i % 128) as u8,
            temp: 21,
        };
        cap.extend_from_slice(&kvh1750::encode(&f));
        if i % 997 == 0 {
            // line noise between frames: resynchronised, counted
            cap.extend_from_slice(&[0x00, 0xFE, 0x81, 0x13]);
        }
    }
    write(d.path(), "cap.bin", &cap);
    let flags = ["--frame", "kvh1750", "--sample-rate", "1000"];
    let (want, want_report) = batch(d.path(), "cap.bin", &flags);
    let mut args = vec![
        "compensate",
        "--follow",
        "-",
        "-o",
        "out.csv",
        "--report",
        "out.json",
    ];
    args.extend_from_slice(&flags);
    let mut c = spawn(d.path(), &args, Stdio::piped());
    // pieces split frames anywhere
    feed_pipe(&mut c, &cap, 5);
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert_eq!(fs::read(d.path().join("out.csv")).unwrap(), want);
    let mut got = report(d.path(), "out.json");
    assert_eq!(got["input_report"]["frames"]["input"], "<stdin>");
    got["input"] = want_report["input"].clone();
    got["input_report"]["frames"]["input"] = want_report["input"].clone();
    assert_eq!(got, want_report);
    assert!(
        want_report["input_report"]["frames"]["resyncs"]
            .as_u64()
            .unwrap()
            >= 6
    );
}
