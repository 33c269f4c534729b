//! How outputs reach the disk (CLI.md "Conventions", issue 7): paths that
//! name an open descriptor are written in place, side outputs survive a
//! reader that closes standard output, signals leave no temporary file,
//! errors on standard output are errors, modes are kept, long names work,
//! and the outputs of a run appear together or not at all.

use super::common::*;
use std::fs;
use std::io::{BufRead, BufReader, Read};
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The issue's static recording (60 s at 100 Hz, 34000 LSB/(deg/s)).
fn static_rec(d: &Path) {
    ok(
        d,
        &[
            "simulate",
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
            "-o",
            "s.csv",
        ],
    );
}

fn bin() -> std::path::PathBuf {
    assert_cmd::cargo::cargo_bin("fogkit")
}

/// A 3000-sample `t,rate` recording with a few spikes.
fn good(d: &Path) {
    let x = signal(3000, 7, &[100, 1700]);
    write_t_rate_csv(d, "good.csv", &x, 100.0);
}

/// A recording long enough that its CSV output fills any pipe buffer.
fn big(d: &Path) {
    let mut text = String::from("rate\n");
    for i in 0..200_000u32 {
        text.push_str(&format!("{}\n", 236 + i % 17));
    }
    write(d, "big.csv", text);
}

/// Hidden temporary files (`.NAME.XXXXXX.tmp`) in `dir`.
fn temps(dir: &Path) -> Vec<String> {
    listing(dir)
        .into_iter()
        .filter(|n| n.starts_with('.'))
        .collect()
}

/// Run `fogkit ARGS` with standard output a pipe whose reader goes away
/// after the first line (like `| head -1`); the exit code and stderr.
fn closed_pipe(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(bin())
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
    drop(out);
    let mut err = String::new();
    child
        .stderr
        .take()
        .expect("stderr")
        .read_to_string(&mut err)
        .expect("stderr read");
    (child.wait().expect("fogkit ends").code(), err)
}

// ---- item 2: paths naming an open descriptor are written in place ----

#[test]
fn dev_stdout_appends_to_a_file_the_shell_opened_for_appending() {
    let d = tmp();
    good(d.path());
    write(d.path(), "log.txt", "OLD\n");
    let log = fs::OpenOptions::new()
        .append(true)
        .open(d.path().join("log.txt"))
        .unwrap();
    let st = Command::new(bin())
        .args(["compensate", "good.csv", "-o", "/dev/stdout"])
        .current_dir(d.path())
        .stdout(Stdio::from(log))
        .status()
        .unwrap();
    assert!(st.success());
    let got = fs::read_to_string(d.path().join("log.txt")).unwrap();
    assert!(got.starts_with("OLD\nindex,t,raw,"), "{:?}", &got[..40]);
    assert_eq!(got.lines().count(), 1 + 1 + 3000, "OLD, header, rows");
    assert!(temps(d.path()).is_empty());

    // /dev/fd/3 and /proc/self/fd/3 opened with >>, and a symlink to /dev/stdout
    for path in ["/dev/fd/3", "/proc/self/fd/3"] {
        write(d.path(), "log3.txt", "OLD\n");
        let st = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "exec '{}' compensate good.csv -o {path} 3>>log3.txt",
                bin().display()
            ))
            .current_dir(d.path())
            .status()
            .unwrap();
        assert!(st.success(), "{path}");
        let got = fs::read_to_string(d.path().join("log3.txt")).unwrap();
        assert!(got.starts_with("OLD\nindex,t,raw,"), "{path}: {got:.40}");
    }
    std::os::unix::fs::symlink("/dev/stdout", d.path().join("link.csv")).unwrap();
    write(d.path(), "log.txt", "OLD\n");
    let log = fs::OpenOptions::new()
        .append(true)
        .open(d.path().join("log.txt"))
        .unwrap();
    let st = Command::new(bin())
        .args(["compensate", "good.csv", "-o", "link.csv"])
        .current_dir(d.path())
        .stdout(Stdio::from(log))
        .status()
        .unwrap();
    assert!(st.success());
    let got = fs::read_to_string(d.path().join("log.txt")).unwrap();
    assert!(got.starts_with("OLD\nindex,t,raw,"), "link: {got:.40}");
    assert!(fs::symlink_metadata(d.path().join("link.csv"))
        .unwrap()
        .file_type()
        .is_symlink());
}

#[test]
fn dev_stdout_into_a_closed_pipe_behaves_as_dash() {
    let d = tmp();
    big(d.path());
    for o in ["-", "/dev/stdout"] {
        let (code, err) = closed_pipe(d.path(), &["compensate", "big.csv", "-o", o]);
        assert_eq!((code, err.as_str()), (Some(0), ""), "-o {o} | head -1");
    }
}

// ---- item 3: a closed pipe never costs the side outputs ----

#[test]
fn side_outputs_are_finished_when_the_reader_closes_stdout() {
    let d = tmp();
    big(d.path());
    let (code, err) = closed_pipe(
        d.path(),
        &[
            "compensate",
            "big.csv",
            "-o",
            "-",
            "--report",
            "r.json",
            "--plot",
            "figs",
        ],
    );
    assert_eq!(code, Some(0), "compensate | head -1: {err}");
    assert!(
        err.lines().count() == 1 && err.starts_with("fogkit compensate: big.csv: 200000 samples"),
        "only the success line: {err}"
    );
    assert_eq!(report(d.path(), "r.json")["samples"], 200_000);
    let figs = listing(&d.path().join("figs"));
    assert_eq!(figs.len(), 8, "four figures, PNG and SVG: {figs:?}");

    // allan: --taus all gives a curve longer than a pipe buffer
    static_rec(d.path());
    let args = [
        "allan", "s.csv", "--scale", "34000", "--taus", "all", "--json", "fit.json", "--plot",
        "a.png",
    ];
    let (code, err) = closed_pipe(d.path(), &args);
    assert_eq!(code, Some(0), "allan | head -1: {err}");
    assert_eq!(json(&d.path().join("fit.json"))["samples"], 6000);
    assert!(fs::read(d.path().join("a.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));

    let (code, err) = closed_pipe(
        d.path(),
        &[
            "simulate",
            "--preset",
            "paper",
            "--duration",
            "3000",
            "--truth",
            "t.csv",
        ],
    );
    assert_eq!((code, err.as_str()), (Some(0), ""), "simulate | head -1");
    ok(
        d.path(),
        &[
            "simulate",
            "--preset",
            "paper",
            "--duration",
            "3000",
            "-o",
            "full.csv",
            "--truth",
            "t2.csv",
        ],
    );
    assert!(
        fs::read(d.path().join("t.csv")).unwrap() == fs::read(d.path().join("t2.csv")).unwrap(),
        "the whole truth was written"
    );
    // the other way round: the truth on standard output, the record a file
    let (code, err) = closed_pipe(
        d.path(),
        &[
            "simulate",
            "--preset",
            "paper",
            "--duration",
            "3000",
            "-o",
            "rec.csv",
            "--truth",
            "-",
        ],
    );
    assert_eq!(
        (code, err.as_str()),
        (Some(0), ""),
        "simulate --truth - | head -1"
    );
    assert!(
        fs::read(d.path().join("rec.csv")).unwrap() == fs::read(d.path().join("full.csv")).unwrap(),
        "the whole record was written"
    );
    assert!(temps(d.path()).is_empty(), "{:?}", temps(d.path()));
}

#[test]
fn a_side_output_that_fails_after_the_reader_left_is_an_error() {
    let d = tmp();
    big(d.path());
    let (code, err) = closed_pipe(
        d.path(),
        &["compensate", "big.csv", "-o", "-", "--report", "/dev/full"],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.starts_with("error: /dev/full: cannot write output"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1);
}

// ---- item 4: signals remove the temporary files ----

fn interrupt(sig: &str, code: i32) {
    let d = tmp();
    let mut child = Command::new(bin())
        .args([
            "compensate",
            "/dev/zero",
            "--format",
            "f64le",
            "--sample-rate",
            "100",
            "-o",
            "out.csv",
            "--report",
            "r.json",
        ])
        .current_dir(d.path())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fogkit starts");
    // wait until the run is under way: its temporary output has data
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let busy = temps(d.path()).iter().any(|n| {
            n.starts_with(".out.csv.") && fs::metadata(d.path().join(n)).is_ok_and(|m| m.len() > 0)
        });
        if busy {
            break;
        }
        assert!(Instant::now() < deadline, "no temporary output appeared");
        std::thread::sleep(Duration::from_millis(50));
    }
    let st = Command::new("kill")
        .args(["-s", sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(code), "SIG{sig}: {err}");
    let err = err.trim_end();
    assert_eq!(err.lines().count(), 1, "one line: {err:?}");
    assert!(
        err.starts_with(&format!("error: fogkit compensate interrupted by SIG{sig}")),
        "{err}"
    );
    assert!(err.contains("out.csv") && err.contains("r.json"), "{err}");
    assert!(listing(d.path()).is_empty(), "{:?}", listing(d.path()));
}

#[test]
fn sigint_removes_the_temporary_files_and_exits_130() {
    interrupt("INT", 130);
}

#[test]
fn sigterm_removes_the_temporary_files_and_exits_143() {
    interrupt("TERM", 143);
}

#[test]
fn sighup_removes_the_temporary_files_and_exits_129() {
    interrupt("HUP", 129);
}

/// `fogkit ARGS` in `dir` under `ulimit -f BLOCKS` (a shell word list).
fn under_file_size_limit(dir: &Path, blocks: u32, args: &str) -> Run {
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -f {blocks}; exec '{}' {args}",
            bin().display()
        ))
        .current_dir(dir)
        .output()
        .unwrap();
    Run {
        code: out.status.code(),
        stdout: out.stdout,
        stderr: String::from_utf8(out.stderr).unwrap(),
    }
}

#[test]
fn a_file_size_limit_is_a_one_line_error_without_leftovers() {
    let d = tmp();
    let r = under_file_size_limit(
        d.path(),
        100,
        "compensate /dev/zero --format f64le --sample-rate 100 -o out.csv",
    );
    check_bad(&r, &[], &["out.csv: cannot write output: File too large"]);
    assert!(listing(d.path()).is_empty(), "{:?}", listing(d.path()));
}

// ---- item 7: errors on standard output are errors ----

fn to_full(dir: &Path, args: &[&str]) -> Run {
    let full = fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = Command::new(bin())
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::from(full))
        .output()
        .unwrap();
    Run {
        code: out.status.code(),
        stdout: out.stdout,
        stderr: String::from_utf8(out.stderr).unwrap(),
    }
}

#[test]
fn a_full_standard_output_is_a_one_line_error() {
    let d = tmp();
    good(d.path());
    let sm = "No space left on device";
    for args in [
        &["stats", "good.csv"][..],
        &["stats", "good.csv", "--json"],
        &["--help"],
        &["compensate", "--help"],
        &["--version"],
        &["demo", "--out", "demo"],
    ] {
        let r = to_full(d.path(), args);
        check_bad(&r, args, &["standard output", sm]);
    }
    let r = to_full(d.path(), &["compensate", "good.csv", "--report", "r.json"]);
    check_bad(&r, &[], &["standard output", sm]);
    // a failed run leaves nothing: no demo folder, no report
    assert_eq!(listing(d.path()), ["good.csv".to_string()].into());
}

// ---- item 10: the target's mode is kept; read-only is refused ----

#[test]
fn overwriting_keeps_the_mode_and_refuses_a_read_only_target() {
    let d = tmp();
    good(d.path());
    for (name, args) in [
        ("out.csv", &["compensate", "good.csv", "-o", "out.csv"][..]),
        (
            "r.json",
            &[
                "compensate",
                "good.csv",
                "-o",
                "out.csv",
                "--report",
                "r.json",
            ],
        ),
    ] {
        write(d.path(), name, "old\n");
        fs::set_permissions(d.path().join(name), fs::Permissions::from_mode(0o600)).unwrap();
        ok(d.path(), args);
        let m = fs::metadata(d.path().join(name)).unwrap();
        assert_eq!(m.permissions().mode() & 0o7777, 0o600, "{name}");
        assert_ne!(fs::read_to_string(d.path().join(name)).unwrap(), "old\n");
    }
    fs::create_dir(d.path().join("figs")).unwrap();
    ok(
        d.path(),
        &["compensate", "good.csv", "-o", "out.csv", "--plot", "figs"],
    );
    let fig = d.path().join("figs/fig1_raw.png");
    fs::set_permissions(&fig, fs::Permissions::from_mode(0o640)).unwrap();
    ok(
        d.path(),
        &["compensate", "good.csv", "-o", "out.csv", "--plot", "figs"],
    );
    assert_eq!(
        fs::metadata(&fig).unwrap().permissions().mode() & 0o7777,
        0o640
    );

    fs::set_permissions(d.path().join("out.csv"), fs::Permissions::from_mode(0o444)).unwrap();
    bad(
        d.path(),
        &["compensate", "good.csv", "-o", "out.csv"],
        &["out.csv: cannot write output", "read-only"],
    );
    assert_eq!(
        fs::metadata(d.path().join("out.csv"))
            .unwrap()
            .permissions()
            .mode()
            & 0o7777,
        0o444
    );
}

// ---- item 11: long names, outputs as a set, plot errors ----

#[test]
fn names_up_to_name_max_are_written() {
    let d = tmp();
    good(d.path());
    for len in [243, 244, 250, 255] {
        let name = format!("{}.csv", "a".repeat(len - 4));
        let rep = format!("{}.json", "r".repeat(len - 5));
        ok(
            d.path(),
            &["compensate", "good.csv", "-o", &name, "--report", &rep],
        );
        assert!(d.path().join(&name).is_file(), "{len} bytes");
        assert!(d.path().join(&rep).is_file(), "{len} bytes");
        fs::remove_file(d.path().join(&name)).unwrap();
        fs::remove_file(d.path().join(&rep)).unwrap();
    }
    let name = format!("{}.csv", "a".repeat(251));
    ok(d.path(), &["simulate", "--duration", "1", "-o", &name]);
    assert!(temps(d.path()).is_empty());
}

#[test]
fn a_failed_figure_leaves_no_figure_and_no_output() {
    let d = tmp();
    good(d.path());
    fs::create_dir_all(d.path().join("figs/fig3_compensated.png")).unwrap();
    let r = run(
        d.path(),
        &[
            "compensate",
            "good.csv",
            "-o",
            "out.csv",
            "--report",
            "r.json",
            "--plot",
            "figs",
        ],
    );
    check_bad(&r, &[], &["figs/fig3_compensated.png", "is a directory"]);
    assert_eq!(
        listing(d.path()),
        ["figs".to_string(), "good.csv".to_string()].into()
    );
    assert_eq!(
        listing(&d.path().join("figs")),
        ["fig3_compensated.png".to_string()].into(),
        "no fig1_*, fig2_* or temporary file"
    );
    // a figure folder this run would have made is not left behind either
    fs::create_dir_all(d.path().join("new")).unwrap();
    fs::write(d.path().join("new/x"), "").unwrap();
    let r = run(
        d.path(),
        &[
            "compensate",
            "good.csv",
            "-o",
            "out.csv",
            "--report",
            "/dev/full",
            "--plot",
            "new/figs/deeper",
        ],
    );
    check_bad(&r, &[], &["/dev/full"]);
    assert!(!d.path().join("out.csv").exists());
    assert_eq!(listing(&d.path().join("new")), ["x".to_string()].into());
}

#[test]
fn allan_writes_no_figure_when_its_json_fails() {
    let d = tmp();
    static_rec(d.path());
    bad(
        d.path(),
        &[
            "allan",
            "s.csv",
            "--scale",
            "34000",
            "-o",
            "curve.csv",
            "--json",
            "/dev/full",
            "--plot",
            "a.png",
        ],
        &["/dev/full: cannot write output", "No space left on device"],
    );
}

#[test]
fn a_failed_demo_leaves_no_recording() {
    let d = tmp();
    fs::create_dir_all(d.path().join("demo/fig4_overlay.svg")).unwrap();
    let r = run(d.path(), &["demo", "--out", "demo"]);
    check_bad(&r, &[], &["demo/fig4_overlay.svg", "is a directory"]);
    assert_eq!(
        listing(&d.path().join("demo")),
        ["fig4_overlay.svg".to_string()].into(),
        "no recording, truth, output or report"
    );
    // a demo folder the run would have made is removed again
    let r = to_full(d.path(), &["demo", "--out", "fresh/demo"]);
    check_bad(&r, &[], &["standard output"]);
    assert!(!d.path().join("fresh").exists());
}

#[test]
fn a_figure_error_is_one_line_without_debug_text() {
    let d = tmp();
    static_rec(d.path());
    let r = under_file_size_limit(d.path(), 1, "allan s.csv --scale 34000 --plot a.png");
    check_bad(&r, &[], &["a.png: cannot write figure: File too large"]);
    for debug in ["Os {", "IOError", "kind:", "DrawingError"] {
        assert!(!r.stderr.contains(debug), "{}", r.stderr);
    }
    assert_eq!(listing(d.path()), ["s.csv".to_string()].into());
}
