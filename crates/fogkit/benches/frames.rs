//! Benchmarks of the frame decoder kernels (issue 10): the kvh1750
//! decoder on 10⁶ clean frames (36 MB) pushed in 4 MB chunks, the same
//! capture with 1 % of its bytes corrupted, the CRC-32/MPEG-2 alone, the
//! fog38400 spec and dsp3000 lines; and the CSV text of decoded kvh1750
//! rows (what `fogkit decode` spends most of its time on), by the
//! reference per-value path (`push_f64`, Ryū) and by `put_fields` (the
//! f32 conversion of `io::write`, a row at a time); and the f32 fields'
//! numbers alone by `put_f64` and by `zmij` (the conversion `put_f64`
//! used before). Throughput is in input bytes.
//!
//!     cargo bench -p fogkit --bench frames

use std::hint::black_box;

use criterion::{Criterion, Throughput};
use fogkit::frames::dsp3000::{self, Dsp3000Decoder};
use fogkit::frames::kvh1750::{self, Kvh1750Frame};
use fogkit::frames::{ChecksumKind, FrameDecoder, FrameSpec};
use fogkit::io::write::{push_f64, push_u64, put_f64, put_fields, FIELD_TEXT_MAX};

/// splitmix64.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn small(&mut self) -> f32 {
        ((self.next_u64() >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 1e-3
    }
}

fn kvh_capture(n: usize) -> Vec<u8> {
    let mut rng = SplitMix(1);
    (0..n)
        .flat_map(|i| {
            kvh1750::encode(&Kvh1750Frame {
                gyro: [rng.small(), rng.small(), rng.small()],
                accel: [rng.small(), rng.small(), -9.81 + rng.small()],
                status: 0x77,
                sequence: (i % 128) as u8,
                temp: 25,
            })
        })
        .collect()
}

fn decode_all(d: &mut dyn FrameDecoder, data: &[u8], out: &mut Vec<f64>) -> usize {
    let mut n = 0;
    for c in data.chunks(4 << 20) {
        out.clear();
        n += d.push(c, out);
    }
    n + d.finish(out)
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let clean = kvh_capture(1_000_000);
    let mut dirty = clean.clone();
    let mut rng = SplitMix(7);
    for _ in 0..dirty.len() / 100 {
        let p = (rng.next_u64() % dirty.len() as u64) as usize;
        dirty[p] ^= 1 << (rng.next_u64() % 8);
    }
    let mut g = c.benchmark_group("frames");
    g.sample_size(10);
    g.throughput(Throughput::Bytes(clean.len() as u64));
    let mut out = Vec::with_capacity(5 << 20);
    g.bench_function("kvh1750_decode_1e6_frames", |b| {
        b.iter(|| {
            black_box(decode_all(
                &mut kvh1750::decoder(),
                black_box(&clean),
                &mut out,
            ))
        })
    });
    g.bench_function("kvh1750_decode_1e6_frames_1pct_bytes_corrupted", |b| {
        b.iter(|| {
            black_box(decode_all(
                &mut kvh1750::decoder(),
                black_box(&dirty),
                &mut out,
            ))
        })
    });
    g.bench_function("crc32_mpeg2_of_32_byte_frames", |b| {
        b.iter(|| {
            black_box(
                clean
                    .chunks_exact(36)
                    .map(|f| ChecksumKind::Crc32Mpeg2.compute(&f[..32]))
                    .fold(0u32, |a, x| a ^ x),
            )
        })
    });
    let spec_path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/frames/fog38400.toml"
    );
    let spec = FrameSpec::parse(&std::fs::read_to_string(spec_path).unwrap(), spec_path).unwrap();
    let fog: Vec<u8> = (0..3_600_000)
        .flat_map(|i| spec.encode(&[(i % 1000) as f64 * 1e-6, 23.5, (i % 256) as f64]))
        .collect();
    g.throughput(Throughput::Bytes(fog.len() as u64));
    g.bench_function("fog38400_spec_decode_3.6e6_frames", |b| {
        b.iter(|| black_box(decode_all(&mut spec.decoder(), black_box(&fog), &mut out)))
    });
    let lines: Vec<u8> = (0..1_000_000)
        .flat_map(|i| dsp3000::encode(rng.small() as f64, i % 100 != 0))
        .collect();
    g.throughput(Throughput::Bytes(lines.len() as u64));
    g.bench_function("dsp3000_decode_1e6_lines", |b| {
        b.iter(|| {
            black_box(decode_all(
                &mut Dsp3000Decoder::new(),
                black_box(&lines),
                &mut out,
            ))
        })
    });

    // CSV text of 10⁵ decoded rows (the capture generator's values)
    let mut rows = Vec::new();
    decode_all(&mut kvh1750::decoder(), &clean[..100_000 * 36], &mut rows);
    let rows = rows;
    let mut text = Vec::with_capacity(200 * 100_000);
    g.throughput(Throughput::Bytes(100_000 * 36));
    g.bench_function("kvh1750_csv_text_1e5_rows_push_f64_per_value", |b| {
        b.iter(|| {
            text.clear();
            for (i, r) in black_box(&rows).chunks_exact(9).enumerate() {
                push_u64(&mut text, i as u64);
                for &v in r {
                    text.push(b',');
                    push_f64(&mut text, v);
                }
                text.push(b'\n');
            }
            black_box(text.len())
        })
    });
    g.bench_function("kvh1750_csv_text_1e5_rows_put_fields", |b| {
        b.iter(|| {
            text.clear();
            let mut row = [0u8; 20 + 9 * FIELD_TEXT_MAX + 1];
            for (i, r) in black_box(&rows).chunks_exact(9).enumerate() {
                push_u64(&mut text, i as u64);
                let n = put_fields(&mut row, r);
                row[n] = b'\n';
                text.extend_from_slice(&row[..n + 1]);
            }
            black_box(text.len())
        })
    });
    // the six f32 fields of each row, one number at a time
    let floats: Vec<f64> = rows
        .chunks_exact(9)
        .flat_map(|r| r[..6].iter().copied())
        .collect();
    g.bench_function("kvh1750_f32_fields_6e5_put_f64", |b| {
        let mut d = [0u8; 64];
        b.iter(|| {
            let mut n = 0;
            for &v in black_box(&floats) {
                n += put_f64(&mut d[n & 31..], v);
            }
            black_box(n)
        })
    });
    g.bench_function("kvh1750_f32_fields_6e5_zmij", |b| {
        let mut d = [0u8; 64];
        b.iter(|| {
            let mut n = 0;
            for &v in black_box(&floats) {
                let mut z = zmij::Buffer::new();
                let s = z.format_finite(v).as_bytes();
                let at = n & 31;
                d[at..at + s.len()].copy_from_slice(s);
                n += s.len();
            }
            black_box(n)
        })
    });
    g.finish();
    c.final_summary();
}
