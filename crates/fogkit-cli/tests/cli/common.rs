//! Helpers shared by the CLI tests: running the binary in a temporary
//! directory, writing inputs, reading CSV and JSON outputs back, and the
//! reference statistics the outputs are checked against.

#![allow(dead_code)]

use assert_cmd::Command;
use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// The `fogkit` binary, run in `dir`.
pub fn fogkit(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("fogkit").expect("the fogkit binary is built");
    c.current_dir(dir);
    c
}

/// A fresh temporary directory.
pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}

/// The names in `dir` (not recursive), sorted.
pub fn listing(dir: &Path) -> BTreeSet<String> {
    fs::read_dir(dir)
        .expect("readable directory")
        .map(|e| {
            e.expect("dir entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect()
}

/// Result of a run.
pub struct Run {
    pub code: Option<i32>,
    pub stdout: Vec<u8>,
    pub stderr: String,
}

impl Run {
    pub fn stdout_str(&self) -> String {
        String::from_utf8(self.stdout.clone()).expect("UTF-8 stdout")
    }
}

/// Run `fogkit ARGS` in `dir` and collect everything.
pub fn run(dir: &Path, args: &[&str]) -> Run {
    let out = fogkit(dir).args(args).output().expect("fogkit runs");
    Run {
        code: out.status.code(),
        stdout: out.stdout,
        stderr: String::from_utf8(out.stderr).expect("UTF-8 stderr"),
    }
}

/// Run `fogkit ARGS` in `dir`, feeding `stdin`.
pub fn run_stdin(dir: &Path, args: &[&str], stdin: &[u8]) -> Run {
    let out = fogkit(dir)
        .args(args)
        .write_stdin(stdin.to_vec())
        .output()
        .expect("fogkit runs");
    Run {
        code: out.status.code(),
        stdout: out.stdout,
        stderr: String::from_utf8(out.stderr).expect("UTF-8 stderr"),
    }
}

/// Run and require success; returns the run.
pub fn ok(dir: &Path, args: &[&str]) -> Run {
    let r = run(dir, args);
    assert_eq!(
        r.code,
        Some(0),
        "fogkit {args:?} failed: stderr: {}",
        r.stderr
    );
    r
}

/// Run a command that must fail on bad input: exit code 2, exactly one line
/// on standard error that starts with `error: ` and contains every one of
/// `needles`, and no file created or changed in `dir` (no output, no
/// temporary file). Returns the error line.
pub fn bad(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    let before = listing(dir);
    let snapshot: Vec<(String, Vec<u8>)> = before
        .iter()
        .filter(|n| dir.join(n).is_file())
        .map(|n| (n.clone(), fs::read(dir.join(n)).expect("readable")))
        .collect();
    let r = run(dir, args);
    check_bad(&r, args, needles);
    let after = listing(dir);
    assert_eq!(
        before, after,
        "fogkit {args:?} left files behind (before {before:?}, after {after:?})"
    );
    for (n, bytes) in snapshot {
        assert_eq!(
            fs::read(dir.join(&n)).expect("readable"),
            bytes,
            "fogkit {args:?} changed {n}"
        );
    }
    r.stderr.trim_end().to_string()
}

/// The checks of [`bad`] on a finished run, without the directory check.
pub fn check_bad(r: &Run, args: &[&str], needles: &[&str]) {
    assert_eq!(
        r.code,
        Some(2),
        "fogkit {args:?}: expected exit code 2, stderr: {}",
        r.stderr
    );
    let err = r.stderr.trim_end();
    assert!(
        err.starts_with("error: "),
        "fogkit {args:?}: stderr should start with 'error: ': {err:?}"
    );
    assert_eq!(
        err.lines().count(),
        1,
        "fogkit {args:?}: the error should be one line: {err:?}"
    );
    for n in needles {
        assert!(
            err.contains(n),
            "fogkit {args:?}: error {err:?} should contain {n:?}"
        );
    }
}

/// Write `text` to `dir/name`, returning the path.
pub fn write(dir: &Path, name: &str, text: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, text).expect("write input");
    p
}

/// The shortest round-trip text of `v` (Rust's `Debug` for f64).
pub fn num(v: f64) -> String {
    format!("{v:?}")
}

/// Write a one-column CSV `rate` of `values`.
pub fn write_rate_csv(dir: &Path, name: &str, values: &[f64]) -> PathBuf {
    let mut s = String::from("rate\n");
    for v in values {
        s.push_str(&num(*v));
        s.push('\n');
    }
    write(dir, name, s)
}

/// Write a CSV `t,rate` with t = i / fs.
pub fn write_t_rate_csv(dir: &Path, name: &str, values: &[f64], fs_hz: f64) -> PathBuf {
    let mut s = String::from("t,rate\n");
    for (i, v) in values.iter().enumerate() {
        s.push_str(&format!("{},{}\n", num(i as f64 / fs_hz), num(*v)));
    }
    write(dir, name, s)
}

/// A parsed CSV file: header and rows of text cells.
#[derive(Debug, Clone)]
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn parse(text: &str) -> Csv {
        let mut lines = text.lines();
        let header = lines
            .next()
            .expect("a header line")
            .split(',')
            .map(str::to_string)
            .collect::<Vec<_>>();
        let rows = lines
            .map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>())
            .collect::<Vec<_>>();
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r.len(), header.len(), "row {i} has {} cells", r.len());
        }
        Csv { header, rows }
    }

    pub fn read(path: &Path) -> Csv {
        Csv::parse(&fs::read_to_string(path).expect("readable CSV"))
    }

    pub fn idx(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header))
    }

    /// The text cells of a column.
    pub fn text(&self, name: &str) -> Vec<String> {
        let i = self.idx(name);
        self.rows.iter().map(|r| r[i].clone()).collect()
    }

    /// A column as numbers (empty cells are NaN).
    pub fn col(&self, name: &str) -> Vec<f64> {
        self.text(name)
            .iter()
            .map(|c| {
                if c.is_empty() {
                    f64::NAN
                } else {
                    c.parse::<f64>()
                        .unwrap_or_else(|e| panic!("cell {c:?} of {name}: {e}"))
                }
            })
            .collect()
    }

    pub fn len(&self) -> usize {
        self.rows.len()
    }
}

/// Parse a JSON file.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(path).expect("readable JSON")).expect("valid JSON")
}

pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Unbiased sample variance (n − 1), two-pass.
pub fn var(x: &[f64]) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() as f64 - 1.0)
}

pub fn min(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::INFINITY, f64::min)
}

pub fn max(x: &[f64]) -> f64 {
    x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// |a − b| ≤ tol·max(1, |a|, |b|).
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * 1f64.max(a.abs()).max(b.abs())
}

#[track_caller]
pub fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
    assert!(close(a, b, tol), "{what}: {a} vs {b} (tol {tol})");
}

/// The paper's average-point slope of `x`: group 1 the first ⌈n/2⌉
/// samples, group 2 the rest, K = (P2 − P1)/(n/2).
pub fn avg_point_slope(x: &[f64]) -> f64 {
    let n = x.len();
    let h = n.div_ceil(2);
    (mean(&x[h..]) - mean(&x[..h])) / (n as f64 / 2.0)
}

/// Least-squares slope of `x` against its index.
pub fn lsq_slope(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let ci = (n - 1.0) / 2.0;
    let m = mean(x);
    let num: f64 = x
        .iter()
        .enumerate()
        .map(|(i, v)| (i as f64 - ci) * (v - m))
        .sum();
    let den: f64 = (0..x.len()).map(|i| (i as f64 - ci).powi(2)).sum();
    num / den
}

/// Median of a small slice.
pub fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(|a, b| a.partial_cmp(b).expect("no NaN"));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// A small deterministic generator (SplitMix64) for test signals.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Approximately standard normal (Irwin–Hall, 12 uniforms), bounded by 6.
    pub fn normal(&mut self) -> f64 {
        (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
    }
}

/// A gyro-like test signal: level 236, a slow drift, unit noise, and
/// isolated spikes of +50 at `spikes`.
pub fn signal(n: usize, seed: u64, spikes: &[usize]) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|i| {
            let s = if spikes.contains(&i) { 50.0 } else { 0.0 };
            236.0 + 0.002 * i as f64 + rng.normal() + s
        })
        .collect()
}

/// The paper's five-point quadratic smoother at an interior index (eq. 9).
pub fn sg5_at(x: &[f64], i: usize) -> f64 {
    (-3.0 * x[i - 2] + 12.0 * x[i - 1] + 17.0 * x[i] + 12.0 * x[i + 1] - 3.0 * x[i + 2]) / 35.0
}

/// Seven-point quadratic Savitzky–Golay at an interior index
/// (coefficients −2, 3, 6, 7, 6, 3, −2 over 21).
pub fn sg7q_at(x: &[f64], i: usize) -> f64 {
    let c = [-2.0, 3.0, 6.0, 7.0, 6.0, 3.0, -2.0];
    c.iter()
        .enumerate()
        .map(|(k, c)| c * x[i + k - 3])
        .sum::<f64>()
        / 21.0
}

/// The columns `compensate` writes, in order (CLI.md).
pub const OUT_COLUMNS: [&str; 7] = [
    "index",
    "raw",
    "despiked",
    "trend",
    "detrended",
    "compensated",
    "outlier",
];

/// The report of a run as JSON.
pub fn report(dir: &Path, name: &str) -> serde_json::Value {
    json(&dir.join(name))
}

/// A JSON number as f64.
pub fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Run `fogkit ARGS` in `dir`, killed after `secs` seconds: a hang fails
/// the test instead of stalling the suite.
pub fn run_within(dir: &Path, args: &[&str], secs: u64) -> Run {
    let out = fogkit(dir)
        .args(args)
        .timeout(std::time::Duration::from_secs(secs))
        .output()
        .unwrap_or_else(|e| panic!("fogkit {args:?}: did not finish in {secs} s (hang?): {e}"));
    Run {
        code: out.status.code(),
        stdout: out.stdout,
        stderr: String::from_utf8(out.stderr).expect("UTF-8 stderr"),
    }
}

/// [`run_within`] and require success.
pub fn ok_within(dir: &Path, args: &[&str], secs: u64) -> Run {
    let r = run_within(dir, args, secs);
    assert_eq!(
        r.code,
        Some(0),
        "fogkit {args:?} failed (a timeout shows as no exit code): stderr: {}",
        r.stderr
    );
    r
}
