//! Benchmarks of the Hampel despiker on 10⁷ samples (σ = 20 quantised
//! Gaussian noise with 1–3-sample spikes): batch, streaming in 4096-sample
//! chunks, and the moving median alone. Under `cargo bench` it then times
//! the numpy reference (`scripts/fixtures/gen_hampel.py --time`, median of
//! 3) on the same data, prints the ratio, and the quality rates measured on
//! this record at the defaults.

use std::hint::black_box;
use std::process::Command;
use std::time::Instant;

use criterion::Criterion;
use fogkit::despike::{moving_median_into, Hampel, HampelConfig};
use fogkit::stage::run_chunked;
use fogkit::Stage;

const N: usize = 10_000_000;

/// splitmix64 + Box–Muller, as in the tests.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// σ = 20 Gaussian noise quantised to integers, with bursts of `lens`
/// spike samples (cycled; empty: none) of random sign, amplitudes uniform
/// in `amp`·σ, one burst per ~320 samples.
fn data(n: usize, seed: u64, lens: &[usize], amp: (f64, f64)) -> (Vec<f64>, Vec<bool>) {
    let sigma = 20.0;
    let mut rng = SplitMix(seed);
    let mut x: Vec<f64> = (0..n).map(|_| sigma * rng.normal()).collect();
    let mut spike = vec![false; n];
    let mut i = 100;
    let mut b = 0;
    while !lens.is_empty() && i + 3 < n {
        let len = lens[b % lens.len()];
        b += 1;
        let sign = if rng.next_u64().is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        for k in 0..len {
            x[i + k] += sign * sigma * (amp.0 + (amp.1 - amp.0) * rng.uniform());
            spike[i + k] = true;
        }
        i += len + 20 + (rng.next_u64() % 600) as usize;
    }
    for v in &mut x {
        *v = v.round();
    }
    (x, spike)
}

/// (false-positive rate among clean samples, detection rate of spike samples).
fn rates(x: &[f64], spike: &[bool]) -> (f64, f64) {
    let out = Hampel::new(HampelConfig::default()).unwrap().run(x);
    let (mut fp, mut clean, mut found, mut spikes) = (0usize, 0usize, 0usize, 0usize);
    for (o, &s) in out.iter().zip(spike) {
        if s {
            spikes += 1;
            found += o.outlier as usize;
        } else {
            clean += 1;
            fp += o.outlier as usize;
        }
    }
    (
        fp as f64 / clean as f64,
        found as f64 / spikes.max(1) as f64,
    )
}

fn quality_table() {
    let (x, s) = data(N, 7, &[], (0.0, 0.0));
    println!(
        "quality: pure noise, {N} samples: false positives {:.4} %",
        100.0 * rates(&x, &s).0
    );
    for (amp, what) in [
        ((6.0, 20.0), "uniform 6-20 sigma"),
        ((6.0, 6.0), "exactly 6 sigma"),
    ] {
        for len in 1..=3 {
            let (x, s) = data(2_000_000, 10 + len as u64, &[len], amp);
            let (fp, det) = rates(&x, &s);
            println!(
                "quality: {len}-sample bursts, {what}: detected {:.2} %, false positives {:.4} %",
                100.0 * det,
                100.0 * fp
            );
        }
    }
}

fn benches(c: &mut Criterion, x: &[f64]) {
    let mut g = c.benchmark_group("despike_1e7");
    g.sample_size(10);
    // W = 7 is the speed target; 11 is fogkit's default; 15 for scale.
    for w in [7usize, 11, 15] {
        let cfg = HampelConfig {
            window: w,
            ..HampelConfig::default()
        };
        g.bench_function(format!("hampel_w{w}_batch_run"), |b| {
            let mut h = Hampel::new(cfg).unwrap();
            b.iter(|| black_box(h.run(black_box(x))))
        });
        g.bench_function(format!("hampel_w{w}_batch_into_reused"), |b| {
            let mut h = Hampel::new(cfg).unwrap();
            let mut out = Vec::with_capacity(x.len());
            b.iter(|| {
                out.clear();
                h.despike_into(black_box(x), &mut out);
                black_box(out.len())
            })
        });
        g.bench_function(format!("hampel_w{w}_stream_4096"), |b| {
            let mut h = Hampel::new(cfg).unwrap();
            b.iter(|| black_box(run_chunked(&mut h, black_box(x), &[4096])))
        });
        g.bench_function(format!("moving_median_w{w}_into"), |b| {
            let mut out = Vec::with_capacity(x.len());
            b.iter(|| {
                moving_median_into(black_box(x), w, &mut out).unwrap();
                black_box(out.len())
            })
        });
    }
    g.finish();
}

/// User + system CPU seconds of this process (all threads), if readable.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let f: Vec<&str> = stat.rsplit(')').next()?.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0) // USER_HZ
}

/// Median wall time of 3 runs, and the mean CPU time per run.
fn median3<F: FnMut()>(mut f: F) -> (f64, Option<f64>) {
    let c0 = cpu_seconds();
    let mut t: Vec<f64> = (0..3)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    let cpu = match (c0, cpu_seconds()) {
        (Some(a), Some(b)) => Some((b - a) / 3.0),
        _ => None,
    };
    t.sort_by(f64::total_cmp);
    (t[1], cpu)
}

fn compare_with_numpy(x: &[f64], spike: &[bool]) {
    let cfg = HampelConfig {
        window: 7,
        ..HampelConfig::default()
    }; // the target: W = 7
    let mut h = Hampel::new(cfg).unwrap();
    let (rust_s, rust_cpu) = median3(|| {
        black_box(h.run(black_box(x)));
    });
    let out = h.run(x);
    let clean = spike.iter().filter(|&&s| !s).count();
    let fp = (0..x.len())
        .filter(|&i| !spike[i] && out[i].outlier)
        .count();
    let spikes = x.len() - clean;
    let found = (0..x.len()).filter(|&i| spike[i] && out[i].outlier).count();
    println!(
        "quality: bench record, {} samples: false positives {:.4} % of {clean} clean, detected {:.3} % of {spikes} spike samples",
        x.len(),
        100.0 * fp as f64 / clean as f64,
        100.0 * found as f64 / spikes as f64
    );
    println!(
        "rust hampel batch run (median of 3): {:.1} ms wall, {:.1} ms cpu",
        1e3 * rust_s,
        1e3 * rust_cpu.unwrap_or(f64::NAN)
    );

    let path =
        std::env::temp_dir().join(format!("fogkit_despike_bench_{}.f64", std::process::id()));
    let bytes: Vec<u8> = x.iter().flat_map(|v| v.to_le_bytes()).collect();
    if let Err(e) = std::fs::write(&path, bytes) {
        println!("numpy comparison skipped: {e}");
        return;
    }
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scripts/fixtures/gen_hampel.py"
    );
    let res = Command::new("python3")
        .arg(script)
        .arg("--time")
        .arg(&path)
        .output();
    let _ = std::fs::remove_file(&path);
    match res {
        Ok(o) if o.status.success() => {
            let text = String::from_utf8_lossy(&o.stdout);
            let field = |key: &str| {
                text.split_whitespace()
                    .skip_while(|w| *w != key)
                    .nth(1)
                    .and_then(|v| v.parse::<f64>().ok())
            };
            match (field("numpy_seconds"), field("numpy_cpu_seconds")) {
                (Some(np_s), np_cpu) => {
                    println!(
                        "numpy reference (median of 3): {:.1} ms wall, {:.1} ms cpu",
                        1e3 * np_s,
                        1e3 * np_cpu.unwrap_or(f64::NAN)
                    );
                    println!(
                        "ratio numpy/rust: {:.1}x wall, {:.1}x cpu",
                        np_s / rust_s,
                        np_cpu.unwrap_or(f64::NAN) / rust_cpu.unwrap_or(f64::NAN)
                    );
                }
                _ => println!("numpy comparison: unexpected output {text}"),
            }
        }
        Ok(o) => println!(
            "numpy comparison failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => println!("numpy comparison skipped (python3: {e})"),
    }
}

fn main() {
    let (x, spike) = data(N, 2024, &[1, 2, 3], (6.0, 20.0));
    let mut c = Criterion::default().configure_from_args();
    benches(&mut c, &x);
    c.final_summary();
    // Only under `cargo bench` (not `cargo test --benches`).
    if std::env::args().any(|a| a == "--bench") {
        compare_with_numpy(&x, &spike);
        quality_table();
    }
}
