//! Time the library call that `fogkit.allan` (the Python package) makes,
//! from Rust, for the binding-overhead figure of BENCHMARKS.md ("Python
//! (#11)"): the factors of the grid, rate → phase, and the bounded curve,
//! exactly as `crates/fogkit-py` runs them.
//!
//! `cargo run --release -p fogkit --example allan_time -- REC.f64 RATE_HZ [REPEAT]`
//! (REC.f64: little-endian f64 rate samples). Prints each run's seconds,
//! the median, and the process's peak RSS.

use fogkit::allan::curve::allan_curve;
use fogkit::allan::dev::try_rate_to_phase;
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
    let tau0 = 1.0 / fs;
    let mut times = Vec::new();
    let mut taus = 0;
    for _ in 0..repeat {
        let t = Instant::now();
        let ms = TauGrid::Octave
            .factors(DevKind::Oadev, x.len(), DataKind::Rate, tau0)
            .expect("factors");
        let phase = try_rate_to_phase(&x, tau0).expect("memory");
        let c = allan_curve(DevKind::Oadev, &phase, tau0, &ms, 0.683).expect("curve");
        times.push(t.elapsed().as_secs_f64());
        taus = c.len();
        drop(phase);
    }
    let mut s = times.clone();
    s.sort_by(f64::total_cmp);
    let median = s[s.len() / 2];
    let hwm = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|st| {
            st.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .map(|l| l.split_whitespace().nth(1).unwrap_or("0").to_string())
        })
        .unwrap_or_default();
    println!(
        "samples {} taus {taus} runs {times:?} median {median:.6} peak_rss_kb {hwm}",
        x.len()
    );
}
