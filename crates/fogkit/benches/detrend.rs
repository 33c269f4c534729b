//! Detrending and whole-pipeline benchmarks on 10⁷ samples: segmented and
//! classic average-point detrending, and the default pipeline (Hampel →
//! segmented → sg5) in 64 Ki-sample chunks, as `fogkit compensate` runs it,
//! beside the pass-through pipeline (every stage `none`), its floor.

// `criterion_group!` generates an undocumented `pub fn benches`.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use fogkit::detrend::{DetrendMethod, Detrender};
use fogkit::pipeline::{Pipeline, PipelineConfig};
use fogkit::sim::{SimConfig, Simulator};
use fogkit::stage::Stage;

const N: usize = 10_000_000;
const CHUNK: usize = 64 * 1024;

fn data() -> Vec<f64> {
    let cfg = SimConfig {
        duration_s: N as f64 / 100.0,
        ..SimConfig::paper()
    };
    Simulator::new(&cfg)
        .expect("valid preset")
        .map(|s| s.rate)
        .collect()
}

fn bench(c: &mut Criterion) {
    let x = data();
    let mut g = c.benchmark_group("detrend");
    g.throughput(Throughput::Elements(N as u64));
    g.sample_size(10);
    for method in [
        DetrendMethod::Segmented(1500),
        DetrendMethod::LeastSquares(1500),
        DetrendMethod::Classic,
    ] {
        let mut out = Vec::with_capacity(N);
        g.bench_function(format!("{method}_1e7"), |b| {
            b.iter(|| {
                out.clear();
                let mut d = Detrender::new(method).expect("valid");
                for chunk in x.chunks(CHUNK) {
                    d.push(black_box(chunk), &mut out);
                }
                d.finish(&mut out);
                black_box(out.len())
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("pipeline");
    g.throughput(Throughput::Elements(N as u64));
    g.sample_size(10);
    let mut rows = Vec::with_capacity(CHUNK * 2);
    // the floor: every stage `none` (the pipeline's plumbing alone, what
    // `compensate --despike none --detrend none --smooth none` pays per
    // sample beside reading and writing)
    let none = PipelineConfig {
        despike: None,
        detrend: None,
        smooth: None,
    };
    for (name, cfg) in [
        ("pass_through_stream_1e7", none),
        ("default_stream_1e7", PipelineConfig::default()),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut p = Pipeline::new(&cfg).expect("valid");
                let mut sum = 0.0;
                for chunk in x.chunks(CHUNK) {
                    rows.clear();
                    p.push(black_box(chunk), &mut rows);
                    sum += rows.iter().map(|r| r.compensated).sum::<f64>();
                }
                rows.clear();
                p.finish(&mut rows);
                black_box(sum)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
