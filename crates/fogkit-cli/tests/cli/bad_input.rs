//! Every bad input of the issue: exit code 2, one line on standard error
//! starting with `error: ` that names the file and the line (text) or byte
//! offset (binary), and no output file (nor temporary file) left behind.

use super::common::*;
use std::fs;
use std::path::Path;

fn comp<'a>(input: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "compensate",
        input,
        "-o",
        "out.csv",
        "--report",
        "report.json",
    ];
    v.extend(extra);
    v
}

fn good(d: &Path) {
    write_rate_csv(d, "good.csv", &signal(40, 1, &[]));
}

#[test]
fn missing_file() {
    let d = tmp();
    bad(
        d.path(),
        &comp("nope.csv", &[]),
        &["nope.csv", "cannot open"],
    );
}

#[test]
fn empty_file() {
    let d = tmp();
    write(d.path(), "empty.csv", "");
    bad(d.path(), &comp("empty.csv", &[]), &["empty.csv", "empty"]);
    // only comments and blank lines is empty too
    write(d.path(), "blank.csv", "# nothing here\n\n");
    bad(d.path(), &comp("blank.csv", &[]), &["blank.csv", "empty"]);
}

#[test]
fn header_only() {
    let d = tmp();
    write(d.path(), "head.csv", "t,rate\n");
    bad(d.path(), &comp("head.csv", &[]), &["head.csv:1", "header"]);
}

#[test]
fn non_numeric_cell() {
    let d = tmp();
    write(d.path(), "rec.csv", "t,rate\n0,1\n1,2\n2,12;5\n3,4\n");
    let e = bad(
        d.path(),
        &comp("rec.csv", &[]),
        &["rec.csv:4", "rate", "expected a number", "12;5"],
    );
    assert!(e.starts_with("error: rec.csv:4:"), "{e}");
    // in the time column too
    write(d.path(), "rec2.csv", "t,rate\n0,1\nzero,2\n2,3\n");
    bad(
        d.path(),
        &comp("rec2.csv", &[]),
        &["rec2.csv:3", "t", "zero"],
    );
}

#[test]
fn ragged_row() {
    let d = tmp();
    write(d.path(), "more.csv", "t,rate\n0,1\n1,2,3\n2,3\n");
    bad(
        d.path(),
        &comp("more.csv", &[]),
        &["more.csv:3", "expected 2 fields, found 3"],
    );
    write(d.path(), "fewer.csv", "t,rate\n0,1\n1,2\n2\n");
    bad(
        d.path(),
        &comp("fewer.csv", &[]),
        &["fewer.csv:4", "expected 2 fields, found 1"],
    );
}

#[test]
fn nan_inf_and_empty_cells_without_missing() {
    let d = tmp();
    for (k, cell) in ["NaN", "nan", "inf", "-inf", "Infinity", "1e999", ""]
        .iter()
        .enumerate()
    {
        let name = format!("rec{k}.csv");
        write(
            d.path(),
            &name,
            format!("t,rate\n0,1\n1,2\n2,{cell}\n3,4\n"),
        );
        let line = format!("{name}:4");
        bad(d.path(), &comp(&name, &[]), &[&line, "rate", "--missing"]);
    }
    // binary: the byte offset of the first non-finite element
    let bytes: Vec<u8> = [1.0, 2.0, f64::NAN, 4.0, f64::INFINITY]
        .iter()
        .flat_map(|v: &f64| v.to_le_bytes())
        .collect();
    write(d.path(), "rec.f64", bytes);
    bad(
        d.path(),
        &comp("rec.f64", &["--format", "f64le"]),
        &["rec.f64", "byte 16", "--missing"],
    );
}

#[test]
fn every_value_missing_even_with_missing_flag() {
    let d = tmp();
    write(d.path(), "rec.csv", "rate\nNaN\nnan\n\n");
    bad(
        d.path(),
        &comp("rec.csv", &["--missing", "interpolate"]),
        &["rec.csv"],
    );
}

#[test]
fn unknown_column_lists_the_columns() {
    let d = tmp();
    write(d.path(), "rec.csv", "time,gyro,temp\n0,1,2\n1,2,3\n2,3,4\n");
    // no `rate` and more than one column
    bad(
        d.path(),
        &comp("rec.csv", &[]),
        &["rec.csv", "time, gyro, temp"],
    );
    bad(
        d.path(),
        &comp("rec.csv", &["--column", "rat"]),
        &["rec.csv", "rat", "time, gyro, temp"],
    );
    bad(
        d.path(),
        &comp("rec.csv", &["--column", "4"]),
        &["rec.csv", "4", "time, gyro, temp"],
    );
    bad(
        d.path(),
        &comp("rec.csv", &["--column", "gyro", "--time-column", "clock"]),
        &["rec.csv", "clock", "time, gyro, temp"],
    );
    // a headerless file names its columns by number
    write(d.path(), "nohead.csv", "1,2\n3,4\n");
    bad(d.path(), &comp("nohead.csv", &[]), &["nohead.csv", "1, 2"]);
}

#[test]
fn column_zero_is_a_usage_error() {
    let d = tmp();
    good(d.path());
    let r = run(d.path(), &comp("good.csv", &["--column", "0"]));
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.contains("--column"), "{}", r.stderr);
    assert!(!d.path().join("out.csv").exists());
}

#[test]
fn binary_size_not_a_multiple_of_the_element_size() {
    let d = tmp();
    for (fmt, size) in [
        ("f64le", 8),
        ("f32le", 4),
        ("i32le", 4),
        ("i16le", 2),
        ("f64be", 8),
        ("f32be", 4),
        ("i32be", 4),
        ("i16be", 2),
    ] {
        let name = format!("rec.{fmt}");
        let len = 5 * size + 1;
        write(d.path(), &name, vec![0u8; len]);
        let offset = format!("offset {}", 5 * size);
        let total = format!("{len} bytes");
        bad(
            d.path(),
            &comp(&name, &["--format", fmt]),
            &[&name, fmt, &offset, &total],
        );
    }
}

#[test]
fn segment_shorter_than_four() {
    let d = tmp();
    good(d.path());
    for s in ["3", "1", "0"] {
        bad(
            d.path(),
            &comp("good.csv", &["--segment", s]),
            &["--segment"],
        );
    }
    bad(
        d.path(),
        &comp("good.csv", &["--detrend", "lsq", "--segment", "2"]),
        &["--segment"],
    );
}

#[test]
fn bad_savitzky_golay_windows() {
    let d = tmp();
    good(d.path());
    for spec in [
        "sg:4:2", "sg:6:1", "sg:1:0", "sg:5:5", "sg:5:7", "sg:x", "sg7", "box",
    ] {
        bad(
            d.path(),
            &comp("good.csv", &["--smooth", spec]),
            &["--smooth"],
        );
    }
    bad(
        d.path(),
        &comp("good.csv", &["--passes", "0"]),
        &["--passes"],
    );
}

/// Issue 7 item 5: huge pass counts once panicked (capacity overflow) or
/// aborted asking for tens of GB; now a one-line error naming the flag and
/// the maximum, before anything is allocated or written.
#[test]
fn pass_counts_are_bounded() {
    let d = tmp();
    good(d.path());
    for n in ["101", "1000000000", "18446744073709551615"] {
        let e = bad(
            d.path(),
            &comp("good.csv", &["--passes", n]),
            &["--passes", "at most 100", n],
        );
        assert!(!e.contains("--smooth"), "{e}");
        bad(
            d.path(),
            &comp("good.csv", &["--despike-passes", n]),
            &["--despike-passes", "at most 100", n],
        );
    }
    bad(
        d.path(),
        &comp("good.csv", &["--despike-passes", "0"]),
        &["--despike-passes", "at least 1"],
    );
    // the maximum itself runs
    ok(
        d.path(),
        &[
            "compensate",
            "good.csv",
            "-o",
            "out.csv",
            "--passes",
            "100",
            "--despike-passes",
            "100",
        ],
    );
}

#[test]
fn bad_hampel_settings() {
    let d = tmp();
    good(d.path());
    bad(
        d.path(),
        &comp("good.csv", &["--despike-window", "4"]),
        &["--despike-window"],
    );
    bad(
        d.path(),
        &comp("good.csv", &["--despike-window", "1"]),
        &["--despike-window"],
    );
    bad(
        d.path(),
        &comp("good.csv", &["--despike-threshold=-1"]),
        &["--despike-threshold"],
    );
    bad(
        d.path(),
        &comp("good.csv", &["--despike-block", "3"]),
        &["--despike-block"],
    );
}

#[test]
fn bad_sample_rate_and_scale() {
    let d = tmp();
    good(d.path());
    bad(
        d.path(),
        &comp("good.csv", &["--sample-rate=-5"]),
        &["--sample-rate", "-5"],
    );
    bad(
        d.path(),
        &comp("good.csv", &["--sample-rate", "0"]),
        &["--sample-rate"],
    );
    bad(d.path(), &comp("good.csv", &["--scale", "0"]), &["--scale"]);
    bad(
        d.path(),
        &comp("good.csv", &["--scale", "nan"]),
        &["--scale"],
    );
}

#[test]
fn negative_sample_rate_after_a_space_names_the_flag() {
    let d = tmp();
    good(d.path());
    bad(
        d.path(),
        &comp("good.csv", &["--sample-rate", "-5"]),
        &["--sample-rate"],
    );
    bad(
        d.path(),
        &comp("good.csv", &["--despike-threshold", "-1"]),
        &["--despike-threshold"],
    );
}

#[test]
fn time_column_with_binary_input() {
    let d = tmp();
    write(d.path(), "rec.i16le", [1u8, 0, 2, 0, 3, 0, 4, 0]);
    bad(
        d.path(),
        &comp("rec.i16le", &["--format", "i16le", "--time-column", "t"]),
        &["rec.i16le", "time column"],
    );
}

#[test]
fn non_monotonic_time_column() {
    let d = tmp();
    write(
        d.path(),
        "back.csv",
        "t,rate\n0,1\n0.1,2\n0.3,3\n0.2,4\n0.4,5\n",
    );
    bad(
        d.path(),
        &comp("back.csv", &[]),
        &["back.csv:5", "not increasing", "0.2", "0.3"],
    );
    write(d.path(), "same.csv", "t,rate\n0,1\n0.1,2\n0.1,3\n0.2,4\n");
    bad(
        d.path(),
        &comp("same.csv", &[]),
        &["same.csv:4", "not increasing"],
    );
}

#[test]
fn unwritable_output_path() {
    let d = tmp();
    good(d.path());
    bad(
        d.path(),
        &["compensate", "good.csv", "-o", "no/such/dir/out.csv"],
        &["no/such/dir/out.csv", "cannot write"],
    );
    // the output is a directory
    fs::create_dir(d.path().join("adir")).unwrap();
    bad(
        d.path(),
        &["compensate", "good.csv", "-o", "adir"],
        &["adir", "directory"],
    );
    assert!(listing(&d.path().join("adir")).is_empty());
    // an unwritable report: the CSV is not written either
    bad(
        d.path(),
        &[
            "compensate",
            "good.csv",
            "-o",
            "out.csv",
            "--report",
            "no/such/report.json",
        ],
        &["no/such/report.json"],
    );
    // a plot directory that cannot be created (a file is in the way)
    bad(
        d.path(),
        &[
            "compensate",
            "good.csv",
            "-o",
            "out.csv",
            "--plot",
            "good.csv/figs",
        ],
        &["good.csv/figs"],
    );
}

#[test]
fn unwritable_output_message_names_only_the_users_path() {
    let d = tmp();
    good(d.path());
    let e = bad(
        d.path(),
        &["compensate", "good.csv", "-o", "no/such/out.csv"],
        &["no/such/out.csv"],
    );
    assert!(!e.contains(".tmp"), "{e}");
}

#[test]
fn an_existing_output_is_not_clobbered_by_a_failed_run() {
    let d = tmp();
    write(d.path(), "out.csv", "precious\n");
    write(d.path(), "report.json", "{\"keep\": true}\n");
    write(d.path(), "rec.csv", "t,rate\n0,1\n1,x\n");
    // `bad` checks that every file is byte-for-byte unchanged
    bad(d.path(), &comp("rec.csv", &[]), &["rec.csv:3"]);
    bad(
        d.path(),
        &comp("rec.csv", &["--segment", "2"]),
        &["--segment"],
    );
    assert_eq!(
        fs::read_to_string(d.path().join("out.csv")).unwrap(),
        "precious\n"
    );
}

#[test]
fn a_failure_after_output_was_written_leaves_no_file() {
    let d = tmp();
    // more rows than one read chunk (65536) and more than 1 MiB of output,
    // so part of the output is in the temporary file when the bad cell is met
    let mut text = String::with_capacity(1 << 20);
    text.push_str("rate\n");
    for i in 0..70_000u32 {
        if i == 68_000 {
            text.push_str("oops\n");
        } else {
            text.push_str(&format!("{}\n", 236 + (i * 7919) % 13));
        }
    }
    write(d.path(), "big.csv", text);
    bad(d.path(), &comp("big.csv", &[]), &["big.csv:68002", "oops"]);
    write(d.path(), "out.csv", "precious\n");
    bad(d.path(), &comp("big.csv", &[]), &["big.csv:68002"]);
}

#[test]
fn a_failed_run_with_plot_leaves_no_plot_directory() {
    let d = tmp();
    write(d.path(), "rec.csv", "rate\n1\n2\nx\n");
    bad(
        d.path(),
        &comp("rec.csv", &["--plot", "figs"]),
        &["rec.csv:4"],
    );
}

#[test]
fn bad_input_from_stdin_is_named() {
    let d = tmp();
    let r = run_stdin(
        d.path(),
        &["compensate", "-", "-o", "out.csv"],
        b"rate\n1\nx\n",
    );
    check_bad(&r, &[], &[":3", "expected a number"]);
    assert!(!d.path().join("out.csv").exists());
    let r = run_stdin(d.path(), &["compensate", "-", "-o", "out.csv"], b"");
    check_bad(&r, &[], &["empty"]);
    assert!(listing(d.path()).is_empty());
}

#[test]
fn stdin_is_named_stdin_in_messages() {
    let d = tmp();
    let r = run_stdin(
        d.path(),
        &["compensate", "-", "-o", "out.csv"],
        b"rate\n1\nx\n",
    );
    check_bad(&r, &[], &["<stdin>:3"]);
}

#[test]
fn usage_errors_exit_2() {
    let d = tmp();
    good(d.path());
    for args in [
        vec!["compensate"],
        vec!["compensate", "good.csv", "--detrend", "bogus"],
        vec!["compensate", "good.csv", "--despike", "median"],
        vec!["compensate", "good.csv", "--output-format", "xml"],
        vec!["compensate", "good.csv", "--format", "f16le"],
        vec!["compensate", "good.csv", "--missing", "zero"],
        vec!["compensate", "good.csv", "--unit", "furlongs"],
        vec!["compensate", "good.csv", "--no-such-flag"],
        vec!["frobnicate"],
    ] {
        let r = run(d.path(), &args);
        assert_eq!(r.code, Some(2), "{args:?}: {}", r.stderr);
        assert!(r.stderr.starts_with("error: "), "{args:?}: {}", r.stderr);
    }
    assert_eq!(listing(d.path()), ["good.csv".to_string()].into());
}

/// A FIFO as the output (like `-o /dev/stdout`): the data must go into it,
/// not replace it with a regular file.
#[test]
fn output_to_a_fifo_writes_into_it() {
    let d = tmp();
    good(d.path());
    let fifo = d.path().join("pipe");
    let st = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(st.success());
    let captured = d.path().join("captured.txt");
    let mut reader = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "cat '{}' > '{}'",
            fifo.display(),
            captured.display()
        ))
        .spawn()
        .expect("reader starts");
    let r = run(d.path(), &["compensate", "good.csv", "-o", "pipe"]);
    let still_fifo = {
        use std::os::unix::fs::FileTypeExt;
        fs::symlink_metadata(&fifo)
            .map(|m| m.file_type().is_fifo())
            .unwrap_or(false)
    };
    if !still_fifo {
        // the reader is blocked on the replaced FIFO: end it
        let _ = reader.kill();
    }
    let _ = reader.wait();
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(still_fifo, "the FIFO was replaced by a regular file");
    let got = fs::read_to_string(&captured).unwrap_or_default();
    assert!(
        got.starts_with("index,raw,"),
        "the reader got the CSV: {got:?}"
    );
}

/// A symlink as the output (like `/dev/stdout -> /proc/self/fd/1`).
#[test]
fn output_through_a_symlink_writes_the_target() {
    let d = tmp();
    good(d.path());
    write(d.path(), "target.csv", "");
    std::os::unix::fs::symlink("target.csv", d.path().join("link.csv")).unwrap();
    ok(d.path(), &["compensate", "good.csv", "-o", "link.csv"]);
    let meta = fs::symlink_metadata(d.path().join("link.csv")).unwrap();
    assert!(meta.file_type().is_symlink(), "link.csv is still a symlink");
    let got = fs::read_to_string(d.path().join("target.csv")).unwrap();
    assert!(got.starts_with("index,raw,"), "target.csv got the CSV");
}

/// Run `args` with standard output a pipe whose reader goes away after the
/// first line; returns the exit code and standard error.
fn closed_pipe(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    use std::io::{BufRead, BufReader, Read};
    use std::process::Stdio;
    let bin = assert_cmd::cargo::cargo_bin("fogkit");
    let mut child = std::process::Command::new(bin)
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fogkit starts");
    let mut out = BufReader::new(child.stdout.take().expect("stdout"));
    let mut first = String::new();
    out.read_line(&mut first).expect("a first line");
    assert!(!first.is_empty(), "fogkit {args:?} wrote something");
    drop(out); // like `| head -1`
    let mut err = String::new();
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut err)
        .expect("stderr read");
    let status = child.wait().expect("fogkit ends");
    (status.code(), err)
}

#[test]
fn a_closed_stdout_pipe_is_not_an_error() {
    let d = tmp();
    let mut text = String::from("rate\n");
    for i in 0..200_000u32 {
        text.push_str(&format!("{}\n", 236 + i % 17));
    }
    write(d.path(), "big.csv", text);
    let (code, err) = closed_pipe(d.path(), &["compensate", "big.csv"]);
    assert_eq!((code, err.as_str()), (Some(0), ""), "compensate | head");
    let (code, err) = closed_pipe(
        d.path(),
        &["simulate", "--preset", "paper", "--duration", "3000"],
    );
    assert_eq!((code, err.as_str()), (Some(0), ""), "simulate | head");
}

/// `t,rate` at 100 Hz for 20 s with 1 s (rows 1000..1100) left out.
fn gapped(d: &Path) {
    let mut s = String::from("t,rate\n");
    for i in (0..2000).filter(|i| !(1000..1100).contains(i)) {
        s.push_str(&format!("{},{}\n", num(i as f64 / 100.0), i % 13));
    }
    write(d, "gap.csv", s);
}

#[test]
fn sample_rate_disagreeing_with_the_time_column() {
    let d = tmp();
    gapped(d.path());
    let needles = [
        "gap.csv:1901:",
        "gives 100 Hz",
        "--sample-rate gives 50 Hz",
        "drop --sample-rate",
    ];
    bad(
        d.path(),
        &comp("gap.csv", &["--sample-rate", "50"]),
        &needles,
    );
    bad(
        d.path(),
        &["stats", "gap.csv", "--sample-rate", "50"],
        &needles,
    );
    // standard input: named <stdin>, nothing on standard output
    let text = fs::read(d.path().join("gap.csv")).unwrap();
    let r = run_stdin(
        d.path(),
        &["compensate", "-", "--sample-rate", "50", "-o", "-"],
        &text,
    );
    check_bad(&r, &[], &["<stdin>:1901:", "50 Hz"]);
    assert!(r.stdout.is_empty());
    // agreeing within 1 %: accepted, and the rate used
    ok(d.path(), &comp("gap.csv", &["--sample-rate", "99.5"]));
    let rep = report(d.path(), "report.json");
    assert_eq!(rep["sample_rate_hz"], 99.5);
    assert_eq!(rep["input_report"]["gaps"], 1);
}

// ------------------------------------------- issue 7, item 13: messages

/// Finite rates whose integral overflows at `--sample-rate 1e-308`: the
/// message names the file, the sample and the cause (the sample rate and
/// the values), not "sample 1 is not a finite number".
#[test]
fn integrated_angle_overflow_names_the_file_and_the_sample_rate() {
    let d = tmp();
    write(d.path(), "small.csv", "rate\n1\n2\n3\n4\n");
    let e = bad(
        d.path(),
        &[
            "allan",
            "small.csv",
            "--sample-rate",
            "1e-308",
            "-o",
            "c.csv",
        ],
        &[
            "error: small.csv: the integrated angle overflows",
            "at sample 1",
            "--sample-rate 1e-308",
            "expected a larger sample rate or smaller values",
        ],
    );
    assert!(!e.contains("not a finite number"), "{e}");
}

/// Finite values whose differences overflow: the deviation's message
/// names the file and says the values overflow.
#[test]
fn deviation_overflow_names_the_file() {
    let d = tmp();
    write(d.path(), "huge.csv", "rate\n1e308\n-1e308\n1e308\n-1e308\n");
    bad(
        d.path(),
        &["allan", "huge.csv", "--sample-rate", "1", "-o", "c.csv"],
        &[
            "error: huge.csv: oadev at tau 1 s overflows",
            "exceed the f64 range",
        ],
    );
}

/// `--time-column 0` names the flag and what it expects.
#[test]
fn time_column_zero_names_the_flag() {
    let d = tmp();
    good(d.path());
    for cmd in ["compensate", "allan"] {
        bad(
            d.path(),
            &[cmd, "rec.csv", "--time-column", "0", "-o", "c.csv"],
            &[
                "error: --time-column: expected a column name, a 1-based index or none",
                "got 0",
            ],
        );
    }
}

/// A file with CR-only line endings says so, with the line, instead of
/// "header only"; CRLF files still read.
#[test]
fn cr_only_line_endings_are_named() {
    let d = tmp();
    write(d.path(), "cr.csv", "rate\r1\r2\r3\r4\r");
    write(d.path(), "crc.csv", "# comment\rrate\r1\r2\r");
    write(d.path(), "nohdr.csv", "1\r2\r3\r");
    for f in ["cr.csv", "crc.csv", "nohdr.csv"] {
        let e = bad(
            d.path(),
            &comp(f, &[]),
            &[
                &format!("error: {f}:1: lines end in a lone CR"),
                "expected LF or CRLF line endings",
            ],
        );
        assert!(!e.contains("header only"), "{e}");
    }
    write(d.path(), "crlf.csv", "rate\r\n1\r\n2\r\n3\r\n");
    ok(d.path(), &["stats", "crlf.csv"]);
}

/// `--dwell=-1` (and `--turn=-5`) without `--duration` name their own
/// flag, not --duration; an overflowing schedule names both.
#[test]
fn bad_dwell_and_turn_name_their_flags() {
    let d = tmp();
    let sim = |extra: &[&'static str]| {
        let mut v = vec![
            "simulate",
            "--sample-rate",
            "10",
            "--seed",
            "1",
            "--positions",
            "0,180",
            "-o",
            "s.csv",
        ];
        v.extend_from_slice(extra);
        v
    };
    for (args, needle) in [
        (
            sim(&["--dwell=-1", "--turn", "1"]),
            "invalid --dwell: expected a positive finite number, got -1",
        ),
        (
            sim(&["--dwell", "10", "--turn=-5"]),
            "invalid --turn: expected a non-negative finite number, got -5",
        ),
        (
            sim(&["--dwell=1e308", "--turn=1e308"]),
            "invalid --dwell/--turn: the schedule",
        ),
        // with --duration, the simulator's own check: also --dwell
        (sim(&["--duration", "30", "--dwell=-1"]), "invalid --dwell"),
    ] {
        let e = bad(d.path(), &args, &[needle]);
        assert!(
            !e.contains("--duration:") && !e.contains("invalid --duration"),
            "{e}"
        );
    }
}

/// Issue 7 item 9: names and values from the input are escaped in error
/// messages (a header could clear the terminal and set its title), and the
/// column list and long names are capped.
#[test]
fn input_text_in_errors_is_escaped_and_capped() {
    let d = tmp();
    write(d.path(), "esc.csv", b"t,a,\x1b[2J\x1b]0;X\x07x\n0,1,2\n");
    let e = bad(
        d.path(),
        &["stats", "esc.csv"],
        &["esc.csv", r"\x1b[2J\x1b]0;X\x07x"],
    );
    assert!(!e.chars().any(|c| c.is_control()), "{e:?}");
    let e = bad(
        d.path(),
        &["stats", "esc.csv", "--column", "zz"],
        &["esc.csv", "'zz'", r"\x1b[2J"],
    );
    assert!(!e.chars().any(|c| c.is_control()), "{e:?}");
    write(d.path(), "cell.csv", "rate\n1\n\u{1b}[31m\u{202e}\n");
    let e = bad(
        d.path(),
        &["stats", "cell.csv"],
        &["cell.csv:3", r#""\x1b[31m\u{202e}""#],
    );
    assert!(!e.chars().any(|c| c.is_control()), "{e:?}");
    // 100 000 columns: the first 20 and a count, not a megabyte line
    let mut s = String::from("t");
    for i in 0..100_000 {
        s.push_str(&format!(",col{i}"));
    }
    s.push_str("\n0");
    s.push_str(&",0".repeat(100_000));
    s.push('\n');
    write(d.path(), "wide.csv", s);
    let e = bad(
        d.path(),
        &["stats", "wide.csv"],
        &["wide.csv", "100001 columns", "col18, … (99981 more)"],
    );
    assert!(e.len() < 600, "{} bytes", e.len());
    let long = "n".repeat(5000);
    write(d.path(), "long.csv", format!("t,{long},b\n0,1,2\n"));
    let e = bad(
        d.path(),
        &["stats", "long.csv"],
        &["long.csv", "… (4800 more characters)"],
    );
    assert!(e.len() < 600, "{} bytes", e.len());
}

/// Issue 9: every new reading flag's bad values are exit 2 with one line
/// naming the flag, and no output.
#[test]
fn bad_reading_flags() {
    let d = tmp();
    good(d.path());
    write(d.path(), "semi.csv", "t;rate\n0;1,5\n1;2,5\n");
    write(d.path(), "rec.f64", 1.5f64.to_le_bytes());
    for (extra, needles) in [
        (
            vec!["--delimiter", ";;"],
            vec!["--delimiter", "one character"],
        ),
        (
            vec!["--delimiter", ""],
            vec!["--delimiter", "one character"],
        ),
        (
            vec!["--delimiter", "5"],
            vec!["--delimiter", "part of numbers"],
        ),
        (
            vec!["--delimiter", "."],
            vec!["--delimiter", "part of numbers"],
        ),
        (vec!["--delimiter", "e"], vec!["--delimiter", "letters"]),
        (
            vec!["--delimiter", " "],
            vec!["--delimiter", "--format tsv"],
        ),
        (vec!["--delimiter", "\""], vec!["--delimiter", "quote"]),
        (vec!["--delimiter", "#"], vec!["--delimiter", "comment"]),
        (vec!["--delimiter", "é"], vec!["--delimiter", "ASCII"]),
        (
            vec!["--decimal-comma"],
            vec!["--decimal-comma", "other than ','"],
        ),
        (
            vec!["--decimal-comma", "--delimiter", ","],
            vec!["--decimal-comma", "--delimiter ';'"],
        ),
        (
            vec!["--time-unit", "min"],
            vec!["--time-unit", "s, ms, us or ns"],
        ),
        (vec!["--time-unit", ""], vec!["--time-unit"]),
    ] {
        let e = bad(d.path(), &comp("good.csv", &extra), &needles);
        assert_eq!(e.lines().count(), 1, "{extra:?}: {e}");
    }
    // text-only flags on binary input
    for extra in [
        vec!["--delimiter", ";"],
        vec!["--decimal-comma", "--format", "f64le"],
        vec!["--time-unit", "ms"],
    ] {
        bad(
            d.path(),
            &comp("rec.f64", &extra),
            &[extra[0], "text input", "f64le"],
        );
    }
    // the semicolon file itself reads fine with the flags
    ok(
        d.path(),
        &["stats", "semi.csv", "--delimiter", ";", "--decimal-comma"],
    );
}
