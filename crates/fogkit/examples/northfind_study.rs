//! Issue 8's first target, measured: four-position north finding with a
//! paper-like gyro (`SimConfig::paper()`: ARW, bias instability, 30 s
//! thermal triangle, spikes, quantisation), 60 s dwells, latitude 30°,
//! random headings × seeds. Prints the RMS heading error against the
//! theoretical σ of the configuration, σ_mean·√(2/N)/(D·ω_ie·cos L) (N
//! positions; four: σ_mean/(√2·A)), the mean `sigma_deg` against the
//! observed scatter, and the mean error per heading quadrant (a
//! heading-dependent bias). Also two-position (the candidate nearest the
//! truth; its σ grows as 1/|sin φ|, so its "theory" is the best case) and
//! eight-position.
//!
//! σ_mean is the observed scatter of a position mean about its truth
//! (the simulator's true rate + bias averaged over the same samples, so the
//! constant turn-on bias does not count), pooled over runs and positions.
//!
//! Run: `cargo run --release -p fogkit --example northfind_study [RUNS]`

use fogkit::north::{self, Method, NorthConfig};
use fogkit::sim::{SimConfig, Simulator};

fn splitmix(s: &mut u64) -> f64 {
    *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn angdiff(a: f64, b: f64) -> f64 {
    let x = (a - b).rem_euclid(360.0);
    if x > 180.0 {
        x - 360.0
    } else {
        x
    }
}

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let lat = 30.0;
    let cfg = NorthConfig {
        lat_deg: lat,
        deg_h_per_unit: 3600.0 / 34_000.0,
        method: Method::Auto,
    };
    let amp = cfg.expected_earth_rate();
    println!("runs {runs}, latitude {lat}, dwell 60 s, turn 5 s, paper gyro, A = {amp:.4} LSB");
    let eight: Vec<f64> = (0..8).map(|k| 45.0 * k as f64).collect();
    let sets: [(&str, Vec<f64>); 3] = [
        ("four", vec![0.0, 90.0, 180.0, 270.0]),
        ("two", vec![0.0, 180.0]),
        ("eight", eight),
    ];
    for (name, positions) in sets {
        let mut rng = 7u64;
        let (mut se, mut ssig, mut n) = (0.0, 0.0, 0usize);
        let (mut sm2, mut nm) = (0.0, 0usize);
        let mut quad = [(0.0f64, 0usize); 4];
        for run in 0..runs {
            let heading = 360.0 * splitmix(&mut rng);
            let mut c = SimConfig {
                lat_deg: lat,
                heading_deg: heading,
                seed: 1000 + run as u64,
                ..SimConfig::paper()
            }
            .with_positions(&positions, 60.0, 5.0);
            c.duration_s = c.schedule_duration_s().expect("positions");
            let mut sim = Simulator::new(&c).expect("valid config");
            let (mut rate, mut t, mut pos, mut truth) = (vec![], vec![], vec![], vec![]);
            while let Some(s) = sim.next_sample() {
                rate.push(s.rate);
                t.push(s.t);
                pos.push(s.pos);
                truth.push(s.true_rate + s.bias);
            }
            let h = north::northfind(&rate, &t, &pos, &cfg).expect("northfind");
            // σ_mean: position means about the truth over the same samples
            let dwells = north::dwells_from_pos(&pos).expect("dwells");
            let errs: Vec<f64> = h
                .positions
                .iter()
                .zip(&dwells)
                .map(|(p, d)| {
                    let tm = truth[d.start..d.end].iter().sum::<f64>() / (d.end - d.start) as f64;
                    p.mean - tm
                })
                .collect();
            let em = errs.iter().sum::<f64>() / errs.len() as f64;
            for e in &errs {
                sm2 += (e - em).powi(2);
            }
            nm += errs.len() - 1;
            let err = h
                .candidates_deg
                .iter()
                .map(|&c| angdiff(c, heading))
                .min_by(|a, b| a.abs().total_cmp(&b.abs()))
                .expect("a candidate");
            se += err * err;
            ssig += if h.sigma_deg.is_finite() {
                h.sigma_deg
            } else {
                0.0
            };
            n += 1;
            let q = ((heading / 90.0) as usize).min(3);
            quad[q].0 += err;
            quad[q].1 += 1;
        }
        let rms = (se / n as f64).sqrt();
        let sigma_mean = (sm2 / nm as f64).sqrt();
        let theory =
            sigma_mean * (2.0 / positions.len() as f64).sqrt() / amp * 180.0 / std::f64::consts::PI;
        let mean_sigma = ssig / n as f64;
        print!(
            "{name:>5}: RMS error {rms:.4} deg, theory{} {theory:.4} deg (ratio {:.2}), sigma_mean {sigma_mean:.4} LSB; mean sigma_deg {mean_sigma:.4} (sigma/observed {:.2}); mean error by quadrant:",
            if name == "two" { " at |sin(phi)| = 1" } else { "" },
            rms / theory,
            mean_sigma / rms
        );
        for (s, k) in quad {
            if k > 0 {
                print!(" {:+.4}({k})", s / k as f64);
            }
        }
        println!();
    }
    continuous_row(runs, lat, &cfg);
    dwell_sweep(runs.min(200), lat, &cfg);
}

/// Continuous rotation at 6 °/s for 255 s (the four-position sequence's
/// length), fitted per sample. "Theory" is the white-noise figure
/// √(2/n)·σ_s/A, σ_s the per-sample scatter of the output about the
/// simulator's truth away from spikes (noise, quantisation and drift; the
/// spikes are despiked before the fit).
fn continuous_row(runs: usize, lat: f64, cfg: &NorthConfig) {
    let amp = cfg.expected_earth_rate();
    let mut rng = 7u64;
    let (mut se, mut ssig, mut n, mut s2, mut ns) = (0.0, 0.0, 0usize, 0.0, 0usize);
    let mut samples = 0usize;
    for run in 0..runs {
        let heading = 360.0 * splitmix(&mut rng);
        let c = SimConfig {
            lat_deg: lat,
            heading_deg: heading,
            seed: 1000 + run as u64,
            duration_s: 255.0,
            rotation_deg_s: 6.0,
            ..SimConfig::paper()
        };
        let mut sim = Simulator::new(&c).expect("valid config");
        let (mut rate, mut t, mut pos) = (vec![], vec![], vec![]);
        while let Some(s) = sim.next_sample() {
            rate.push(s.rate);
            t.push(s.t);
            pos.push(s.pos);
            if s.spike == 0.0 {
                let e = s.rate - (s.true_rate + s.bias);
                s2 += e * e;
                ns += 1;
            }
        }
        samples = rate.len();
        let h = north::northfind(&rate, &t, &pos, cfg).expect("northfind");
        let err = angdiff(h.heading_deg, heading);
        se += err * err;
        ssig += h.sigma_deg;
        n += 1;
    }
    let rms = (se / n as f64).sqrt();
    let sigma_s = (s2 / ns as f64).sqrt();
    let theory = (2.0 / samples as f64).sqrt() * sigma_s / amp * 180.0 / std::f64::consts::PI;
    let mean_sigma = ssig / n as f64;
    println!(
        "continuous (6 deg/s, 255 s): RMS error {rms:.4} deg, white-noise theory {theory:.4} deg (ratio {:.2}), per-sample sigma {sigma_s:.3} LSB; mean sigma_deg {mean_sigma:.4} (sigma/observed {:.2})",
        rms / theory,
        mean_sigma / rms
    );
}

/// Heading error against dwell time (four-position), beside the prediction
/// of `fogkit budget --noise` for the same gyro: the paper preset's noise
/// (ARW 0.004 °/√h, bias instability 0.02 °/h) without its thermal drift
/// and spikes, which are not noise terms, fed to the budget as the terms
/// they were simulated with.
fn dwell_sweep(runs: usize, lat: f64, cfg: &NorthConfig) {
    use fogkit::budget::{noise_sigma_deg, Method as BMethod, NoiseModel, Setup};
    let gyro = SimConfig {
        drift_deg_h_per_h: 0.0,
        spikes_per_min: 0.0,
        ..SimConfig::paper()
    };
    let model = NoiseModel {
        quantization_deg: 0.0,
        arw_deg_sqrt_h: gyro.arw_deg_sqrt_h,
        bias_instability_deg_h: gyro.bias_instability_deg_h,
        rrw_deg_h_sqrt_h: 0.0,
        rate_ramp_deg_h2: 0.0,
    };
    println!();
    println!(
        "dwell sweep, four-position, paper gyro without drift and spikes, {runs} runs per dwell:"
    );
    println!("| dwell (s) | RMS heading error (deg) | budget --noise prediction (deg) | ratio |");
    println!("|---|---|---|---|");
    for dwell in [30.0, 60.0, 120.0, 300.0, 600.0] {
        let mut rng = 11u64;
        let (mut se, mut n) = (0.0, 0usize);
        for run in 0..runs {
            let heading = 360.0 * splitmix(&mut rng);
            let mut c = SimConfig {
                lat_deg: lat,
                heading_deg: heading,
                seed: 5000 + run as u64,
                ..gyro.clone()
            }
            .with_positions(&[0.0, 90.0, 180.0, 270.0], dwell, 5.0);
            c.duration_s = c.schedule_duration_s().expect("positions");
            let mut sim = Simulator::new(&c).expect("valid config");
            let (mut rate, mut t, mut pos) = (vec![], vec![], vec![]);
            while let Some(s) = sim.next_sample() {
                rate.push(s.rate);
                t.push(s.t);
                pos.push(s.pos);
            }
            let h = north::northfind(&rate, &t, &pos, cfg).expect("northfind");
            let err = angdiff(h.heading_deg, heading);
            se += err * err;
            n += 1;
        }
        let rms = (se / n as f64).sqrt();
        let setup = Setup {
            method: BMethod::Four,
            heading_deg: 45.0,
            lat_deg: lat,
        };
        let pred =
            noise_sigma_deg(&setup, model.sigma_mean_deg_h(dwell).expect("model")).expect("budget");
        println!("| {dwell} | {rms:.4} | {pred:.4} | {:.2} |", rms / pred);
    }
}
