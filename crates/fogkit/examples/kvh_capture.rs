//! Write a synthetic kvh1750 capture (for the decode benchmark and for
//! playing captures by hand):
//!
//!     cargo run --release -p fogkit --example kvh_capture -- FRAMES OUT.bin [SEED]
//!
//! Frames at 1000 Hz: gyro rates in rad/s (a static gyro: the Earth's rate
//! component plus white noise of 1e-4 rad/s), accelerations in m/s² (about
//! (0, 0, -9.81) with 1e-3 noise), status 0x77, the sequence counting 0..127,
//! the temperature rising slowly from 25.

use fogkit::frames::kvh1750::{encode, Kvh1750Frame};
use std::io::Write;

/// splitmix64, as in the tests.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Roughly Gaussian (sum of 4 uniforms, centred, unit variance).
    fn noise(&mut self) -> f64 {
        let s: f64 = (0..4)
            .map(|_| (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
            .sum();
        (s - 2.0) * 3f64.sqrt()
    }
}

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: kvh_capture FRAMES OUT.bin [SEED]");
        std::process::exit(2);
    }
    let n: u64 = args[1].parse().expect("FRAMES: a number");
    let seed: u64 = args
        .get(3)
        .map_or(1, |s| s.parse().expect("SEED: a number"));
    let mut rng = SplitMix(seed);
    let mut out = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(&args[2])?);
    for i in 0..n {
        let f = Kvh1750Frame {
            gyro: [
                (5.3e-5 + 1e-4 * rng.noise()) as f32,
                (1e-4 * rng.noise()) as f32,
                (4.1e-5 + 1e-4 * rng.noise()) as f32,
            ],
            accel: [
                (1e-3 * rng.noise()) as f32,
                (1e-3 * rng.noise()) as f32,
                (-9.81 + 1e-3 * rng.noise()) as f32,
            ],
            status: 0x77,
            sequence: (i % 128) as u8,
            temp: 25 + (i / 600_000) as i16,
        };
        out.write_all(&encode(&f))?;
    }
    out.flush()
}
