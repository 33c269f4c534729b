//! Time the library call that `fogkit.allan` (the Python package) makes,
//! from Rust, for the binding-overhead figure of BENCHMARKS.md ("Python
//! (#11)"): the factors of the grid, rate → phase, and the bounded curve,
//! exactly as `crates/fogkit-py` runs them.
//!
//! `cargo run --release -p fogkit --example allan_time -- REC.f64 RATE_HZ [REPEAT] [dev-only]`
//! (REC.f64: little-endian f64 rate samples; `dev-only`: the deviation
//! without noise identification and bounds, `fogkit.allan(..., ci=None)`).
//! Prints each run's seconds, the median, the process's peak RSS and the
//! median CPU time of a run (all threads: what the machine's load changes
//! least).

use fogkit::allan::curve::allan_curve_finite;
use fogkit::allan::dev::{checked_phase, checked_phase_dev_only, deviation_finite};
use fogkit::allan::{DataKind, DevKind, TauGrid};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: allan_time REC.f64 RATE_HZ [REPEAT]");
        std::process::exit(2);
    }
    let bytes = std::fs::read(&args[1]).expect("read the record");
    let x: Vec<f64> = bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect();
    drop(bytes);
    let fs: f64 = args[2].parse().expect("a rate in Hz");
    let repeat: usize = args.get(3).map_or(5, |r| r.parse().expect("a count"));
    let dev_only = args.get(4).is_some_and(|a| a == "dev-only");
    let tau0 = 1.0 / fs;
    let mut times = Vec::new();
    let mut cpu = Vec::new();
    let mut taus = 0;
    for _ in 0..repeat {
        let c0 = cpu_ns();
        let t = Instant::now();
        let ms = TauGrid::Octave
            .factors(DevKind::Oadev, x.len(), DataKind::Rate, tau0)
            .expect("factors");
        let phase = if dev_only {
            checked_phase_dev_only(&x, DataKind::Rate, tau0)
        } else {
            checked_phase(&x, DataKind::Rate, tau0)
        }
        .expect("a finite phase");
        taus = if dev_only {
            deviation_finite(DevKind::Oadev, &phase, tau0, &ms)
                .expect("curve")
                .len()
        } else {
            allan_curve_finite(DevKind::Oadev, &phase, tau0, &ms, 0.683)
                .expect("curve")
                .len()
        };
        times.push(t.elapsed().as_secs_f64());
        cpu.push((cpu_ns() - c0) as f64 * 1e-9);
        drop(phase);
    }
    let mut s = times.clone();
    s.sort_by(f64::total_cmp);
    // (REPEAT 0: only the reading, for instruction counts of the call by
    // difference)
    let median = s.get(s.len() / 2).copied().unwrap_or(f64::NAN);
    cpu.sort_by(f64::total_cmp);
    let cpu_median = cpu.get(cpu.len() / 2).copied().unwrap_or(f64::NAN);
    let hwm = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|st| {
            st.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .map(|l| l.split_whitespace().nth(1).unwrap_or("0").to_string())
        })
        .unwrap_or_default();
    println!(
        "samples {} taus {taus} runs {times:?} median {median:.6} peak_rss_kb {hwm} cpu_median {cpu_median:.6}",
        x.len()
    );
}

/// CPU time of the process so far (every thread), ns: the first field of
/// each thread's `/proc/self/task/*/schedstat` (time on a CPU); 0 where
/// there is no such file.
fn cpu_ns() -> u64 {
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return 0;
    };
    dir.flatten()
        .filter_map(|e| std::fs::read_to_string(e.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .sum()
}
