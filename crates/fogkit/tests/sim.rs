//! Integration tests of the FOG simulator (`fogkit::sim`): golden bits of
//! the generator, the truth identity, the Allan signatures of the noise
//! terms, spikes, turntable positions and the paper preset.

use fogkit::allan::{deviation, DataKind, DevKind};
use fogkit::sim::filter::{low_pass_pole, moving_average_len};
use fogkit::sim::flicker::comb_allan_dev_per_b;
use fogkit::sim::rng::{stream_seed, SplitMix64, Xoshiro256StarStar};
use fogkit::sim::{SensorFilter, SimConfig, SimError, SimSample, Simulator};
use fogkit::units::EARTH_RATE_DEG_H;

/// A clean config (true rate only) at the given rate and duration.
fn clean(sample_rate_hz: f64, duration_s: f64, seed: u64) -> SimConfig {
    SimConfig {
        sample_rate_hz,
        duration_s,
        seed,
        ..SimConfig::default()
    }
}

fn run(cfg: &SimConfig) -> Vec<SimSample> {
    Simulator::new(cfg).expect("valid config").collect()
}

/// Overlapping Allan variance of rate samples `y` (sample period `ts`) at
/// τ = m·ts, from the phase x_k = ts·Σ_{j<k} y_j (NIST SP 1065 eq. 11):
/// σ² = Σ (x_{i+2m} − 2x_{i+m} + x_i)² / (2τ²(N + 1 − 2m)).
fn oavar(y: &[f64], ts: f64, m: usize) -> f64 {
    let mut x = Vec::with_capacity(y.len() + 1);
    let mut acc = 0.0;
    x.push(0.0);
    for v in y {
        acc += v * ts;
        x.push(acc);
    }
    let tau = m as f64 * ts;
    let terms = x.len() - 2 * m;
    let s: f64 = (0..terms)
        .map(|i| {
            let d = x[i + 2 * m] - 2.0 * x[i + m] + x[i];
            d * d
        })
        .sum();
    s / (2.0 * tau * tau * terms as f64)
}

/// Mean and unbiased standard deviation.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, var.sqrt())
}

/// LSB per °/h for the default scale factor 34000 LSB/(°/s).
const LSB_PER_DEG_H: f64 = 34_000.0 / 3600.0;

// ---------------------------------------------------------------- generator

/// The generator against the independent Python implementation in
/// `scripts/fixtures/sim_prng.py`.
#[test]
fn prng_matches_python_reference() {
    let text = include_str!("fixtures/sim_prng.txt");
    let (mut sm, mut x0, mut x1, mut g7) = (
        SplitMix64::new(0),
        Xoshiro256StarStar::from_seed(0),
        Xoshiro256StarStar::from_seed(12345),
        Xoshiro256StarStar::from_seed(7),
    );
    let mut checked = [0usize; 4];
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<&str> = line.split_whitespace().collect();
        match (f[0], f[1]) {
            ("splitmix64", "0") => {
                assert_eq!(sm.next_u64(), f[2].parse::<u64>().unwrap());
                checked[0] += 1;
            }
            ("xoshiro", seed) => {
                let g = if seed == "0" { &mut x0 } else { &mut x1 };
                assert_eq!(g.next_u64(), f[2].parse::<u64>().unwrap(), "{line}");
                checked[1] += 1;
            }
            ("stream", "42") => {
                let tag: u64 = f[2].parse().unwrap();
                assert_eq!(stream_seed(42, tag), f[3].parse::<u64>().unwrap());
                checked[2] += 1;
            }
            ("normal", "7") => {
                let want: f64 = f[2].parse().unwrap();
                let got = g7.normal();
                assert!((got - want).abs() <= 1e-14, "{got} vs {want}");
                checked[3] += 1;
            }
            _ => panic!("unexpected fixture line {line}"),
        }
    }
    assert_eq!(checked, [4, 12, 4, 2000]);
}

/// Golden bits: a change of any stream is noticed.
#[test]
fn golden_generator_bits() {
    let mut g = Xoshiro256StarStar::from_seed(2024);
    let u: Vec<u64> = (0..3).map(|_| g.next_u64()).collect();
    let n: Vec<u64> = (0..4).map(|_| g.normal().to_bits()).collect();
    let e = g.exponential().to_bits();
    assert_eq!(u, GOLDEN_U64);
    assert_eq!(n, GOLDEN_NORMAL);
    assert_eq!(e, GOLDEN_EXP);
}

const GOLDEN_U64: [u64; 3] = [
    1029197146548041518,
    14427268137155694693,
    1329179038587965441,
];
const GOLDEN_NORMAL: [u64; 4] = [
    13831203380090016436,
    4604451573404531593,
    13822091432005546858,
    13821864625038286272,
];
const GOLDEN_EXP: u64 = 4608797639053321039;

/// Golden bits of a small simulation with every component on.
#[test]
fn golden_simulation_bits() {
    let cfg = SimConfig {
        duration_s: 30.0,
        rrw_deg_h_sqrt_h: 0.5,
        spikes_per_min: 600.0,
        ..SimConfig::paper()
    }
    .with_positions(&[0.0, 90.0], 14.0, 2.0);
    let s = run(&cfg);
    let pick = |i: usize| {
        let x = &s[i];
        [x.rate, x.true_rate, x.bias, x.trend, x.noise, x.spike].map(f64::to_bits)
    };
    let got: Vec<[u64; 6]> = [0, 1, 10, 1023, 1024, 1401, 2999]
        .iter()
        .map(|&i| pick(i))
        .collect();
    assert_eq!(got, GOLDEN_SIM.to_vec());
}

const GOLDEN_SIM: [[u64; 6]; 7] = [
    [
        4642226053400494080,
        4638335487869521814,
        4637646700942188747,
        0,
        13843654555529577995,
        0,
    ],
    [
        4641909394051694592,
        4638335487869521814,
        4637640836117137523,
        4557978646871161666,
        13848724342776437064,
        0,
    ],
    [
        13867937850999177216,
        4638335487869521814,
        4637657117346481031,
        4572699301653164259,
        4617927447378440592,
        13871635130383955362,
    ],
    [
        4642472344005115904,
        4638335487869521814,
        4637670687283087417,
        4603009917145251733,
        13832864134242989111,
        0,
    ],
    [
        4642859372098093056,
        4638335487869521814,
        4637678022860588551,
        4603014643144860707,
        4621471427770462435,
        0,
    ],
    [
        4642894556470181888,
        4638335221543596843,
        4637657354807559418,
        4604796344997442047,
        4622090496389730233,
        0,
    ],
    [
        4638074297494011904,
        4395772153650630428,
        4637655640492385403,
        4557978646871161666,
        4618383939703460781,
        0,
    ],
];

// ---------------------------------------------------------------- truth

#[test]
fn truth_columns_sum_to_rate() {
    let cfg = SimConfig {
        duration_s: 70.0,
        rrw_deg_h_sqrt_h: 0.3,
        ..SimConfig::paper()
    }
    .with_positions(&[0.0, 90.0, 180.0, 270.0], 15.0, 2.0);
    for quantize in [true, false] {
        let cfg = SimConfig {
            quantize,
            ..cfg.clone()
        };
        let s = run(&cfg);
        assert_eq!(s.len(), 6600);
        let mut max_err: f64 = 0.0;
        let mut max_q: f64 = 0.0;
        for x in &s {
            let sum = x.true_rate + x.bias + x.trend + x.noise + x.spike;
            max_err = max_err.max((sum - x.rate).abs());
            if quantize {
                assert_eq!(x.rate, x.rate.round());
            }
            max_q = max_q.max((x.rate - x.rate.round()).abs());
        }
        assert!(max_err < 1e-9, "quantize {quantize}: {max_err}");
        if !quantize {
            assert!(max_q > 0.1, "unquantised output has fractions");
        }
    }
}

#[test]
fn quantisation_error_goes_into_noise() {
    let base = SimConfig {
        quantize: false,
        ..SimConfig::paper()
    };
    let a = run(&base);
    let b = run(&SimConfig {
        quantize: true,
        ..base
    });
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(
            (x.true_rate, x.bias, x.trend, x.spike),
            (y.true_rate, y.bias, y.trend, y.spike)
        );
        let q = y.noise - x.noise;
        assert!(q.abs() <= 0.5 + 1e-9);
        assert!((y.rate - (x.rate + q)).abs() < 1e-9);
    }
}

#[test]
fn clean_gyro_outputs_the_earth_rate() {
    let s = run(&SimConfig {
        lat_deg: 45.0,
        heading_deg: 60.0,
        ..clean(10.0, 5.0, 0)
    });
    let want = 34_000.0 * EARTH_RATE_DEG_H / 3600.0 * 45f64.to_radians().cos() * 0.5;
    for x in &s {
        assert!((x.rate - want).abs() < 1e-9);
        assert_eq!((x.bias, x.trend, x.noise, x.spike), (0.0, 0.0, 0.0, 0.0));
        assert_eq!((x.temp, x.pos), (None, None));
    }
    assert_eq!(s[49].t, 4.9);
}

// ---------------------------------------------------------------- noise terms

#[test]
fn arw_white_noise_level_and_allan_slope() {
    let n_arw = 0.01; // °/√h
    let (fs, ts) = (100.0, 0.01f64);
    let s = run(&SimConfig {
        arw_deg_sqrt_h: n_arw,
        ..clean(fs, 3000.0, 11)
    });
    let y: Vec<f64> = s.iter().map(|x| x.noise / LSB_PER_DEG_H).collect();
    // Per-sample σ = N·60/√Ts °/h.
    let (m, sd) = mean_std(&y);
    let want_sd = n_arw * 60.0 / ts.sqrt();
    assert!((sd / want_sd - 1.0).abs() < 0.01, "{sd} vs {want_sd}");
    assert!(m.abs() < 4.0 * want_sd / (y.len() as f64).sqrt());
    // σ(τ) = N/√τ, τ in hours.
    for (mm, tol) in [(1usize, 0.01), (10, 0.02), (100, 0.05), (1000, 0.12)] {
        let tau_h = mm as f64 * ts / 3600.0;
        let want = n_arw / tau_h.sqrt();
        let got = oavar(&y, ts, mm).sqrt();
        assert!((got / want - 1.0).abs() < tol, "m {mm}: {got} vs {want}");
    }
}

#[test]
fn rrw_allan_rises_as_sqrt_tau_over_3() {
    let k = 2.0; // °/h/√h
    let ts = 0.1;
    // Average the Allan variance over independent seeds.
    let ms = [10usize, 100, 1000];
    let mut avar = [0.0; 3];
    let seeds = 4;
    for seed in 0..seeds {
        let s = run(&SimConfig {
            rrw_deg_h_sqrt_h: k,
            ..clean(10.0, 20_000.0, seed)
        });
        let y: Vec<f64> = s.iter().map(|x| x.bias / LSB_PER_DEG_H).collect();
        assert_eq!(y[0], 0.0, "the walk starts at 0");
        for (a, &m) in avar.iter_mut().zip(&ms) {
            *a += oavar(&y, ts, m) / seeds as f64;
        }
    }
    for (a, &m) in avar.iter().zip(&ms) {
        let tau_h = m as f64 * ts / 3600.0;
        let want = k * (tau_h / 3.0).sqrt();
        let got = a.sqrt();
        assert!((got / want - 1.0).abs() < 0.12, "m {m}: {got} vs {want}");
    }
}

#[test]
fn bias_instability_allan_floor_is_flat_at_0664_b() {
    let b = 0.5; // °/h
    let ts = 0.1;
    let floor = b * (2.0 * std::f64::consts::LN_2 / std::f64::consts::PI).sqrt();
    // 10 Hz, 20000 s: comb from 0.316 s to 31623 s. Middle decades: 3 s to
    // 300 s. Average over seeds to tame the long-τ scatter (over 30 groups of
    // 6 seeds the worst error was 8.5 %, at 300 s).
    let ms: Vec<usize> = vec![30, 100, 300, 1000, 3000];
    let mut avar = vec![0.0; ms.len()];
    let seeds = 6;
    for seed in 0..seeds {
        let s = run(&SimConfig {
            bias_instability_deg_h: b,
            ..clean(10.0, 20_000.0, 100 + seed)
        });
        let y: Vec<f64> = s.iter().map(|x| x.bias / LSB_PER_DEG_H).collect();
        for (a, &m) in avar.iter_mut().zip(&ms) {
            *a += oavar(&y, ts, m) / seeds as f64;
        }
    }
    for (a, &m) in avar.iter().zip(&ms) {
        let got = a.sqrt();
        assert!(
            (got / floor - 1.0).abs() < 0.10,
            "tau {} s: {got} vs floor {floor}",
            m as f64 * ts
        );
    }
}

// ---------------------------------------------------------------- drift

#[test]
fn drift_is_a_triangle_with_the_given_peak_slope() {
    let drift = 30.0; // (°/h)/h
    let cfg = SimConfig {
        drift_deg_h_per_h: drift,
        drift_period_s: 20.0,
        temp_base_c: 20.0,
        temp_swing_c: 2.0,
        ..clean(10.0, 60.0, 0)
    };
    let s = run(&cfg);
    let slope = drift / 3600.0 * LSB_PER_DEG_H / 10.0; // LSB per sample
    for (i, w) in s.windows(2).enumerate() {
        let d = w[1].trend - w[0].trend;
        // Rising during the first half of each 200-sample period.
        let want = if (i % 200) < 100 { slope } else { -slope };
        assert!((d - want).abs() < 1e-9, "sample {i}: {d} vs {want}");
        let temp = w[0].temp.unwrap();
        assert!((20.0..=22.0).contains(&temp));
        assert!((w[0].trend - (temp - 20.0) * slope * 100.0 / 2.0).abs() < 1e-9);
        assert!((w[0].rate - (w[0].true_rate + w[0].trend)).abs() < 1e-9);
    }
    assert_eq!(s[0].temp, Some(20.0));
    assert!((s[100].temp.unwrap() - 22.0).abs() < 1e-12);
    // The trend peaks at drift·(P/2) = 30 °/h/h · 10 s.
    let peak = s.iter().map(|x| x.trend).fold(f64::MIN, f64::max);
    assert!((peak - drift * 10.0 / 3600.0 * LSB_PER_DEG_H).abs() < 1e-9);
}

// ---------------------------------------------------------------- spikes

#[test]
fn spikes_are_poisson_two_signed_and_short() {
    let cfg = SimConfig {
        spikes_per_min: 60.0,
        spike_amplitude_lsb: 100.0,
        ..clean(100.0, 1200.0, 5)
    };
    let s = run(&cfg);
    let base = s[0].true_rate;
    // Runs of non-zero spike values.
    let (mut runs, mut pos, mut neg, mut out_of_range) = (0usize, 0usize, 0usize, 0usize);
    let mut widths = [0usize; 4];
    let mut i = 0;
    while i < s.len() {
        if s[i].spike == 0.0 {
            assert_eq!(s[i].rate, base);
            i += 1;
            continue;
        }
        let j0 = i;
        while i < s.len() && s[i].spike != 0.0 {
            i += 1;
        }
        let run = &s[j0..i];
        runs += 1;
        if run.len() <= 3 && run.iter().all(|x| x.spike == run[0].spike) {
            // An isolated spike: one height, in A·[0.6, 1.4] (unless two
            // spikes start on the same sample and add).
            let h = run[0].spike;
            if !(60.0..=140.0).contains(&h.abs()) {
                out_of_range += 1;
            }
            if h > 0.0 {
                pos += 1;
            } else {
                neg += 1;
            }
            widths[run.len()] += 1;
        }
    }
    // 1200 expected; a few merge into neighbours.
    assert!((1080..=1300).contains(&runs), "runs {runs}");
    let isolated = pos + neg;
    assert!(
        out_of_range <= 3,
        "{out_of_range} heights outside [60, 140]"
    );
    assert!(isolated as f64 > 0.95 * runs as f64);
    let sd = (isolated as f64).sqrt();
    assert!(
        ((pos as f64) - (neg as f64)).abs() < 4.0 * sd,
        "{pos} vs {neg}"
    );
    for &w in &widths[1..] {
        let third = isolated as f64 / 3.0;
        assert!((w as f64 - third).abs() < 5.0 * third.sqrt(), "{widths:?}");
    }
    assert_eq!(widths[0], 0);
}

#[test]
fn components_have_independent_streams() {
    let all = SimConfig {
        rrw_deg_h_sqrt_h: 0.1,
        quantize: false,
        ..SimConfig::paper()
    };
    let a = run(&all);
    let no_spikes = run(&SimConfig {
        spikes_per_min: 0.0,
        ..all.clone()
    });
    let no_bi = run(&SimConfig {
        bias_instability_deg_h: 0.0,
        arw_deg_sqrt_h: 0.0,
        ..all.clone()
    });
    let no_arw = run(&SimConfig {
        arw_deg_sqrt_h: 0.0,
        ..all.clone()
    });
    for i in 0..a.len() {
        assert_eq!(a[i].noise, no_spikes[i].noise);
        assert_eq!(a[i].bias, no_spikes[i].bias);
        assert_eq!(a[i].spike, no_bi[i].spike);
        assert_eq!(a[i].trend, no_bi[i].trend);
        assert_eq!(a[i].bias, no_arw[i].bias);
        assert_eq!(no_arw[i].noise, 0.0);
    }
    assert!(a.iter().any(|x| x.spike != 0.0));
}

// ---------------------------------------------------------------- positions

#[test]
fn positions_dwell_and_turn() {
    let cfg = SimConfig {
        heading_deg: 30.0,
        ..clean(10.0, 1.0, 0)
    }
    .with_positions(&[0.0, 90.0, 180.0, 270.0], 10.0, 2.0);
    assert_eq!(cfg.duration_s, 46.0);
    assert_eq!(cfg.schedule_duration_s(), Some(46.0));
    let sim = Simulator::new(&cfg).unwrap();
    assert!(sim.has_pos() && !sim.has_temp());
    let s: Vec<SimSample> = sim.collect();
    assert_eq!(s.len(), 460);
    let amp = 34_000.0 * EARTH_RATE_DEG_H / 3600.0 * 30.25f64.to_radians().cos();
    let mut turning = 0;
    for (i, x) in s.iter().enumerate() {
        // 120 samples per dwell + turn: 100 at rest, 20 turning.
        let (cycle, k) = (i / 120, i % 120);
        if k < 100 {
            let theta = 90.0 * cycle as f64;
            assert_eq!(x.pos, Some(theta), "sample {i}");
            let want = amp * (30.0 + theta).to_radians().cos();
            assert!((x.true_rate - want).abs() < 1e-9, "sample {i}");
        } else {
            assert_eq!(x.pos, None, "sample {i}");
            turning += 1;
            // θ moves linearly from 90·cycle to 90·(cycle+1).
            let theta = 90.0 * cycle as f64 + 90.0 * (k - 100) as f64 / 20.0;
            let want = amp * (30.0 + theta).to_radians().cos();
            assert!((x.true_rate - want).abs() < 1e-9, "sample {i}");
        }
    }
    assert_eq!(turning, 60);
    // A longer record stays at the last position.
    let longer = run(&SimConfig {
        duration_s: 60.0,
        ..cfg.clone()
    });
    assert!(longer[460..].iter().all(|x| x.pos == Some(270.0)));
    // Instant turns.
    let instant = run(&SimConfig::default().with_positions(&[0.0, 180.0], 1.0, 0.0));
    assert_eq!(instant.len(), 200);
    assert!(instant[..100].iter().all(|x| x.pos == Some(0.0)));
    assert!(instant[100..].iter().all(|x| x.pos == Some(180.0)));
}

// ---------------------------------------------------------------- streaming

#[test]
fn chunking_does_not_change_the_stream() {
    let cfg = SimConfig {
        duration_s: 50.0,
        rrw_deg_h_sqrt_h: 0.2,
        ..SimConfig::paper()
    };
    let whole = run(&cfg);
    for chunk in [1usize, 7, 1000, 1024, 3001] {
        let mut sim = Simulator::new(&cfg).unwrap();
        let mut out = Vec::new();
        let mut buf = Vec::new();
        loop {
            buf.clear();
            let n = sim.fill(&mut buf, chunk);
            assert_eq!(n, buf.len());
            if n == 0 {
                break;
            }
            out.extend_from_slice(&buf);
        }
        assert_eq!(out, whole, "chunk {chunk}");
        assert_eq!(sim.remaining(), 0);
        assert!(sim.next_sample().is_none());
    }
    assert_eq!(run(&cfg), whole, "same seed, same record");
    let other = run(&SimConfig { seed: 2, ..cfg });
    assert_ne!(other[0].noise, whole[0].noise);
}

// ---------------------------------------------------------------- preset

#[test]
fn paper_preset_values() {
    let cfg = SimConfig::paper();
    assert_eq!(cfg.len(), 9000);
    assert_eq!(cfg.scale_lsb_per_deg_s, 34_000.0);
    assert_eq!(cfg.lat_deg, 30.25);
    assert!(cfg.quantize);
    let s = run(&cfg);
    let rate: Vec<f64> = s.iter().map(|x| x.rate).collect();
    let (mean, _) = mean_std(&rate);
    assert!((mean - 236.26).abs() < 3.0, "mean {mean}");
    // The expected mean without noise: true rate + bias + mean trend.
    let exp_mean =
        s[0].true_rate + 11.98 * LSB_PER_DEG_H + 20.0 * 15.0 / 3600.0 * LSB_PER_DEG_H / 2.0;
    assert!((exp_mean - 236.25).abs() < 0.01, "{exp_mean}");
    // A few dozen spikes of a few hundred LSB.
    let spikes = s
        .windows(2)
        .filter(|w| w[1].spike != 0.0 && w[1].spike != w[0].spike)
        .count();
    assert!((15..=60).contains(&spikes), "spikes {spikes}");
    let max = rate.iter().cloned().fold(f64::MIN, f64::max);
    let min = rate.iter().cloned().fold(f64::MAX, f64::min);
    assert!(max > 236.0 + 250.0 && min < 236.0 - 250.0, "{min}..{max}");
    // Trend segments of 1500 samples: slopes ±5.25e-4 LSB/sample, alternating.
    let slope = 20.0 / 3600.0 * LSB_PER_DEG_H / 100.0;
    assert!((slope - 5.25e-4).abs() < 1e-6);
    for seg in 0..6 {
        let a = &s[seg * 1500 + 10];
        let b = &s[seg * 1500 + 1490];
        let k = (b.trend - a.trend) / 1480.0;
        let want = if seg % 2 == 0 { slope } else { -slope };
        assert!((k - want).abs() < 1e-9, "segment {seg}: {k}");
    }
    assert!(s
        .iter()
        .all(|x| matches!(x.temp, Some(t) if (25.0..=26.0).contains(&t))));
}

/// Bias stability (GJB style: standard deviation of 10 s means, °/h) of
/// the preset's gyro noise (drift and spikes off) over one hour.
#[test]
fn paper_preset_bias_stability_is_008_deg_h() {
    let mut stab = Vec::new();
    for seed in [1, 2] {
        let cfg = SimConfig {
            duration_s: 3600.0,
            drift_deg_h_per_h: 0.0,
            spikes_per_min: 0.0,
            seed,
            ..SimConfig::paper()
        };
        let s = run(&cfg);
        let means: Vec<f64> = s
            .chunks(1000)
            .map(|c| c.iter().map(|x| x.rate).sum::<f64>() / c.len() as f64 / LSB_PER_DEG_H)
            .collect();
        assert_eq!(means.len(), 360);
        stab.push(mean_std(&means).1);
    }
    for b in &stab {
        assert!((b - 0.080).abs() < 0.012, "bias stability {b} °/h");
    }
}

// ---------------------------------------------------------------- validation

#[test]
fn invalid_configs_are_rejected() {
    let d = SimConfig::default;
    let cases: Vec<(SimConfig, &str)> = vec![
        (
            SimConfig {
                sample_rate_hz: 0.0,
                ..d()
            },
            "sample_rate_hz",
        ),
        (
            SimConfig {
                sample_rate_hz: f64::NAN,
                ..d()
            },
            "sample_rate_hz",
        ),
        (
            SimConfig {
                duration_s: -1.0,
                ..d()
            },
            "duration_s",
        ),
        (
            SimConfig {
                lat_deg: 91.0,
                ..d()
            },
            "lat_deg",
        ),
        (
            SimConfig {
                lat_deg: -90.5,
                ..d()
            },
            "lat_deg",
        ),
        (
            SimConfig {
                heading_deg: f64::INFINITY,
                ..d()
            },
            "heading_deg",
        ),
        (
            SimConfig {
                scale_lsb_per_deg_s: 0.0,
                ..d()
            },
            "scale_lsb_per_deg_s",
        ),
        (
            SimConfig {
                arw_deg_sqrt_h: -0.1,
                ..d()
            },
            "arw_deg_sqrt_h",
        ),
        (
            SimConfig {
                bias_instability_deg_h: -1.0,
                ..d()
            },
            "bias_instability_deg_h",
        ),
        (
            SimConfig {
                rrw_deg_h_sqrt_h: f64::NAN,
                ..d()
            },
            "rrw_deg_h_sqrt_h",
        ),
        (
            SimConfig {
                drift_deg_h_per_h: 1.0,
                drift_period_s: 0.0,
                ..d()
            },
            "drift_period_s",
        ),
        (
            SimConfig {
                drift_deg_h_per_h: 1.0,
                temp_swing_c: -1.0,
                ..d()
            },
            "temp_swing_c",
        ),
        (
            SimConfig {
                spikes_per_min: -2.0,
                ..d()
            },
            "spikes_per_min",
        ),
        (
            SimConfig {
                spike_amplitude_lsb: -2.0,
                ..d()
            },
            "spike_amplitude_lsb",
        ),
        (
            SimConfig {
                positions_deg: vec![0.0, f64::NAN],
                ..d()
            },
            "positions_deg",
        ),
        (
            SimConfig {
                positions_deg: vec![0.0],
                dwell_s: 0.0,
                ..d()
            },
            "dwell_s",
        ),
        (
            SimConfig {
                positions_deg: vec![0.0],
                turn_s: -1.0,
                ..d()
            },
            "turn_s",
        ),
    ];
    for (cfg, field) in cases {
        match Simulator::new(&cfg) {
            Err(SimError::Invalid { name, .. }) => assert_eq!(name, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    let short = SimConfig {
        duration_s: 0.001,
        ..d()
    };
    assert!(matches!(short.validate(), Err(SimError::Empty { .. })));
    assert!(short.is_empty());
    let long = SimConfig {
        duration_s: 1e20,
        ..d()
    };
    assert!(matches!(long.validate(), Err(SimError::TooLong { .. })));
    let msg = SimConfig {
        lat_deg: 100.0,
        ..d()
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert_eq!(
        msg,
        "invalid lat_deg: expected a latitude in [-90, 90] degrees, got 100"
    );
    // Off-by-default parameters are not checked while off.
    assert!(SimConfig {
        drift_period_s: 0.0,
        dwell_s: -1.0,
        ..d()
    }
    .validate()
    .is_ok());
}

// ---------------------------------------------------------------- sensor models

/// The five truth columns of a record.
fn columns(s: &[SimSample]) -> [Vec<f64>; 5] {
    [
        s.iter().map(|x| x.true_rate).collect(),
        s.iter().map(|x| x.bias).collect(),
        s.iter().map(|x| x.trend).collect(),
        s.iter().map(|x| x.noise).collect(),
        s.iter().map(|x| x.spike).collect(),
    ]
}

/// The reference moving average: the direct mean of the last `l` samples,
/// the first sample repeated before the start.
fn reference_ma(x: &[f64], l: usize) -> Vec<f64> {
    (0..x.len())
        .map(|i| (0..l).map(|j| x[i.saturating_sub(j)]).sum::<f64>() / l as f64)
        .collect()
}

/// The reference one-pole low-pass y_n = p·y_{n−1} + (1 − p)·x_n, y_{−1} = x_0.
fn reference_low_pass(x: &[f64], p: f64) -> Vec<f64> {
    let mut y = x[0];
    x.iter()
        .map(|&v| {
            y = p * y + (1.0 - p) * v;
            y
        })
        .collect()
}

/// Everything on (drift, spikes, RRW, positions), no quantisation: 5400
/// samples, six blocks.
fn busy() -> SimConfig {
    SimConfig {
        rrw_deg_h_sqrt_h: 0.3,
        spikes_per_min: 120.0,
        quantize: false,
        ..SimConfig::paper()
    }
    .with_positions(&[0.0, 90.0, 180.0], 16.0, 3.0)
}

#[test]
fn new_fields_default_to_the_old_behaviour() {
    let d = SimConfig::default();
    assert_eq!(
        (d.filter, d.quantum_deg_s, d.flicker_span),
        (SensorFilter::None, None, 1.0)
    );
    let p = SimConfig::paper();
    assert_eq!(
        (p.filter, p.quantum_deg_s, p.flicker_span),
        (SensorFilter::None, None, 1.0)
    );
}

#[test]
fn filter_streams_like_a_reference_filter_on_the_unfiltered_record() {
    let base = busy();
    let raw = run(&base);
    assert_eq!(raw.len(), 5400);
    let raw_cols = columns(&raw);
    let fs = base.sample_rate_hz;
    for filter in [
        SensorFilter::MovingAverage { bandwidth_hz: 3.0 },
        SensorFilter::LowPass { bandwidth_hz: 7.0 },
    ] {
        let got = run(&SimConfig {
            filter,
            ..base.clone()
        });
        let got_cols = columns(&got);
        // the spikes (column 4) are the output's, after the filter
        let want_cols: Vec<Vec<f64>> = raw_cols
            .iter()
            .enumerate()
            .map(|(k, c)| match filter {
                _ if k == 4 => c.clone(),
                SensorFilter::MovingAverage { bandwidth_hz } => {
                    reference_ma(c, moving_average_len(bandwidth_hz, fs))
                }
                SensorFilter::LowPass { bandwidth_hz } => {
                    reference_low_pass(c, low_pass_pole(bandwidth_hz, fs))
                }
                SensorFilter::None => unreachable!(),
            })
            .collect();
        for (k, (g, w)) in got_cols.iter().zip(&want_cols).enumerate() {
            for i in 0..g.len() {
                assert!(
                    (g[i] - w[i]).abs() < 1e-9,
                    "{filter} column {k} sample {i}: {} vs {}",
                    g[i],
                    w[i]
                );
            }
        }
        // The filter did something, and the output is the filtered sum.
        assert!(got
            .iter()
            .zip(&raw)
            .any(|(a, b)| (a.rate - b.rate).abs() > 1.0));
        let want_rate: Vec<f64> = (0..got.len())
            .map(|i| want_cols.iter().map(|c| c[i]).sum())
            .collect();
        for (x, w) in got.iter().zip(&want_rate) {
            assert!((x.rate - w).abs() < 1e-9, "{filter}");
            // temp and pos are not sensor outputs: unfiltered.
        }
        assert!(got
            .iter()
            .zip(&raw)
            .all(|(a, b)| (a.temp, a.pos) == (b.temp, b.pos)));
        // Chunking does not matter.
        let mut sim = Simulator::new(&SimConfig {
            filter,
            ..base.clone()
        })
        .unwrap();
        let mut out = Vec::new();
        while sim.fill(&mut out, 777) > 0 {}
        assert_eq!(out, got, "{filter}");
    }
    assert_eq!(moving_average_len(3.0, 100.0), 15);
}

#[test]
fn a_constant_passes_the_filter_unchanged() {
    // The clean gyro: a constant true rate, plus a constant bias.
    for filter in [
        SensorFilter::MovingAverage { bandwidth_hz: 0.5 },
        SensorFilter::LowPass { bandwidth_hz: 2.0 },
    ] {
        let s = run(&SimConfig {
            filter,
            bias_deg_h: 11.98,
            ..clean(100.0, 30.0, 0)
        });
        let r = s[0].true_rate + 11.98 * LSB_PER_DEG_H;
        for x in &s {
            assert!((x.rate - r).abs() < 1e-10, "{filter}: {} vs {r}", x.rate);
        }
    }
}

#[test]
fn truth_sums_to_rate_with_filter_and_quantum() {
    for (filter, quantum, quantize) in [
        (
            SensorFilter::LowPass { bandwidth_hz: 20.0 },
            Some(0.00123),
            false,
        ),
        (
            SensorFilter::MovingAverage { bandwidth_hz: 5.0 },
            Some(0.0007),
            true,
        ),
        (SensorFilter::LowPass { bandwidth_hz: 10.0 }, None, true),
        (SensorFilter::None, Some(0.00377), false),
    ] {
        let cfg = SimConfig {
            filter,
            quantum_deg_s: quantum,
            quantize,
            ..busy()
        };
        let s = run(&cfg);
        let unq = run(&SimConfig {
            quantum_deg_s: None,
            quantize: false,
            ..cfg.clone()
        });
        let step = quantum.map_or(1.0, |q| q * 34_000.0);
        let label = format!("{filter} quantum {quantum:?} quantize {quantize}");
        for (x, u) in s.iter().zip(&unq) {
            let sum = x.true_rate + x.bias + x.trend + x.noise + x.spike;
            assert!((sum - x.rate).abs() < 1e-9, "{label}: {sum} vs {}", x.rate);
            // A whole multiple of the step (the quantum wins over quantize).
            let k = (x.rate / step).round();
            assert!((k * step - x.rate).abs() <= 1e-12 * x.rate.abs(), "{label}");
            // The rounding error is in the noise, within half a step.
            assert_eq!(
                (x.true_rate, x.bias, x.trend, x.spike),
                (u.true_rate, u.bias, u.trend, u.spike)
            );
            let e = x.noise - u.noise;
            assert!(e.abs() <= step / 2.0 + 1e-9, "{label}: {e}");
            assert!((x.rate - (u.rate + e)).abs() < 1e-9);
        }
        // The steps are really used (several levels, not all on whole LSB).
        let levels: std::collections::BTreeSet<i64> =
            s.iter().map(|x| (x.rate / step).round() as i64).collect();
        assert!(levels.len() >= 5, "{label}: {} levels", levels.len());
        if quantum.is_some() {
            assert!(s.iter().any(|x| x.rate.fract() != 0.0), "{label}");
        }
    }
}

#[test]
fn mems_quantum_is_0_05_deg_s() {
    let s = run(&SimConfig {
        duration_s: 20.0,
        ..SimConfig::mems()
    });
    assert_eq!(s.len(), 2000);
    for x in &s {
        // k/20: the double nearest to k·0.05 exactly (0.15, not 3·0.05).
        let k = (x.rate / 0.05).round();
        assert_eq!(k / 20.0, x.rate);
        let sum = x.true_rate + x.bias + x.trend + x.noise + x.spike;
        assert!((sum - x.rate).abs() < 1e-12);
    }
    // Output in °/s: about the 0.2 °/s bias, noise of 0.3 °/s.
    let rate: Vec<f64> = s.iter().map(|x| x.rate).collect();
    let (m, sd) = mean_std(&rate);
    assert!((m - 0.2).abs() < 0.05, "mean {m} °/s");
    assert!((sd - 0.307).abs() < 0.03, "sd {sd} °/s");
}

/// The flicker span: the Allan deviation of bias instability alone at
/// τ ≈ record/3 stays at the floor with span 100 and sags with span 1.
#[test]
fn flicker_span_keeps_the_floor_flat_to_the_end_of_the_record() {
    let floor = (2.0 * std::f64::consts::LN_2 / std::f64::consts::PI).sqrt();
    // 1 Hz, 1000 s: with span 1 the comb stops at T = 1000 s exactly, the
    // worst case (the expected floor at 333 s is 4.5 % low).
    let (ts, dur, m) = (1.0, 1000.0, 333usize);
    let tau = m as f64 * ts;
    let a1 = comb_allan_dev_per_b(ts, dur, tau) / floor;
    let a100 = comb_allan_dev_per_b(ts, 100.0 * dur, tau) / floor;
    assert!((a1 - 0.955).abs() < 0.002, "span 1, analytic: {a1}");
    assert!((a100 - 1.0).abs() < 0.005, "span 100, analytic: {a100}");
    // Simulated: 1600 records of each, the same seeds (the shared processes
    // are the same streams, so the difference is the slow processes').
    let seeds = 1600u64;
    let mut avar = [0.0f64; 2];
    let mut diffs = Vec::with_capacity(seeds as usize);
    for seed in 0..seeds {
        let mut one = [0.0; 2];
        for (a, span) in [1.0, 100.0].into_iter().enumerate() {
            let s = run(&SimConfig {
                bias_instability_deg_h: 1.0,
                scale_lsb_per_deg_s: 3600.0, // 1 LSB = 1 °/h
                flicker_span: span,
                ..clean(1.0 / ts, dur, 50_000 + seed)
            });
            let y: Vec<f64> = s.iter().map(|x| x.bias).collect();
            let d = deviation(DevKind::Oadev, &y, DataKind::Rate, ts, &[m]).unwrap()[0].dev;
            one[a] = d * d;
            avar[a] += d * d / seeds as f64;
        }
        diffs.push((one[1] - one[0]) / (floor * floor));
    }
    let d1 = avar[0].sqrt() / floor;
    let d100 = avar[1].sqrt() / floor;
    assert!((d100 - 1.0).abs() < 0.10, "span 100: {d100} of the floor");
    assert!(d1 < d100, "span 1 {d1} vs span 100 {d100}");
    // The difference of the Allan variances: 0.080 of the floor² expected.
    let (mean, sd) = mean_std(&diffs);
    let se = sd / (seeds as f64).sqrt();
    assert!(mean > 4.0 * se, "difference {mean} ± {se}");
    assert!(
        (mean - (a100 * a100 - a1 * a1)).abs() < 4.0 * se,
        "{mean} ± {se}"
    );
}

#[test]
fn mems_short_tau_slope_is_minus_0_45() {
    let cfg = SimConfig {
        duration_s: 1000.0,
        ..SimConfig::mems()
    };
    let rate: Vec<f64> = run(&cfg).iter().map(|x| x.rate).collect();
    let c = deviation(DevKind::Oadev, &rate, DataKind::Rate, 0.01, &[1, 10]).unwrap();
    let slope = (c[1].dev / c[0].dev).log10();
    assert!((slope + 0.45).abs() < 0.03, "slope {slope}");
    // Without the filter it is the white −1/2.
    let rate: Vec<f64> = run(&SimConfig {
        filter: SensorFilter::None,
        ..cfg
    })
    .iter()
    .map(|x| x.rate)
    .collect();
    let c = deviation(DevKind::Oadev, &rate, DataKind::Rate, 0.01, &[1, 10]).unwrap();
    let slope = (c[1].dev / c[0].dev).log10();
    assert!((slope + 0.5).abs() < 0.01, "unfiltered slope {slope}");
}

#[test]
fn mems_and_fog_preset_values() {
    let m = SimConfig::mems();
    assert_eq!(m.len(), 1_000_000);
    assert_eq!(
        (m.sample_rate_hz, m.scale_lsb_per_deg_s, m.arw_deg_sqrt_h),
        (100.0, 1.0, 2.0)
    );
    assert_eq!(
        (m.bias_instability_deg_h, m.rrw_deg_h_sqrt_h, m.flicker_span),
        (25.0, 50.0, 100.0)
    );
    assert_eq!(m.quantum_deg_s, Some(0.05));
    assert_eq!(m.filter, SensorFilter::LowPass { bandwidth_hz: 40.0 });
    assert_eq!((m.drift_deg_h_per_h, m.spikes_per_min), (0.0, 0.0));
    // RRW: the bias-instability term carries more than half of the Allan
    // variance over at least one decade, and RRW takes over before 10^3.5 s.
    let f2 = (0.664 * 25.0f64).powi(2);
    let (n2, k2) = (4.0, 2500.0 / 3.0);
    let disc = (f2 * f2 - 4.0 * k2 * n2).sqrt();
    let (lo, hi) = ((f2 - disc) / (2.0 * k2), (f2 + disc) / (2.0 * k2));
    assert!(
        (hi / lo).log10() > 1.0,
        "{} .. {} s",
        lo * 3600.0,
        hi * 3600.0
    );
    assert!(3.0 * f2 / 2500.0 * 3600.0 < 10f64.powf(3.5));

    let f = SimConfig::fog();
    assert_eq!(f.len(), 1_080_000);
    assert_eq!(
        (
            f.scale_lsb_per_deg_s,
            f.arw_deg_sqrt_h,
            f.bias_instability_deg_h
        ),
        (34_000.0, 0.005, 0.05)
    );
    assert_eq!((f.rrw_deg_h_sqrt_h, f.flicker_span), (0.02, 100.0));
    assert!(f.quantize);
    assert_eq!(f.quantum_deg_s, None);
    assert_eq!(f.filter, SensorFilter::LowPass { bandwidth_hz: 10.0 });
    let s = run(&SimConfig {
        duration_s: 20.0,
        ..f
    });
    assert!(s.iter().all(|x| x.rate == x.rate.round()));
}

#[test]
fn invalid_sensor_model_values_are_rejected() {
    let d = SimConfig::default;
    let cases: Vec<(SimConfig, &str)> = vec![
        (
            SimConfig {
                quantum_deg_s: Some(0.0),
                ..d()
            },
            "quantum_deg_s",
        ),
        (
            SimConfig {
                quantum_deg_s: Some(-0.05),
                ..d()
            },
            "quantum_deg_s",
        ),
        (
            SimConfig {
                quantum_deg_s: Some(f64::INFINITY),
                ..d()
            },
            "quantum_deg_s",
        ),
        (
            SimConfig {
                quantum_deg_s: Some(1e-20),
                ..d()
            },
            "quantum_deg_s",
        ),
        (
            SimConfig {
                filter: SensorFilter::LowPass { bandwidth_hz: 50.0 },
                ..d()
            },
            "filter",
        ),
        (
            SimConfig {
                filter: SensorFilter::MovingAverage { bandwidth_hz: 0.0 },
                ..d()
            },
            "filter",
        ),
        (
            SimConfig {
                filter: SensorFilter::LowPass {
                    bandwidth_hz: f64::NAN,
                },
                ..d()
            },
            "filter",
        ),
        (
            SimConfig {
                filter: SensorFilter::MovingAverage { bandwidth_hz: 1e-5 },
                ..d()
            },
            "filter",
        ),
        (
            SimConfig {
                flicker_span: 0.5,
                ..d()
            },
            "flicker_span",
        ),
        (
            SimConfig {
                flicker_span: f64::NAN,
                ..d()
            },
            "flicker_span",
        ),
        (
            SimConfig {
                flicker_span: 1e7,
                ..d()
            },
            "flicker_span",
        ),
    ];
    for (cfg, field) in cases {
        match Simulator::new(&cfg) {
            Err(SimError::Invalid { name, .. }) => assert_eq!(name, field),
            other => panic!("{field}: {:?}", other.map(|_| ())),
        }
    }
    // Just below Nyquist is fine.
    assert!(SimConfig {
        filter: SensorFilter::LowPass { bandwidth_hz: 49.9 },
        ..d()
    }
    .validate()
    .is_ok());
}

/// Continuous rotation: `pos` on every sample is rate·t (mod 360°) and the
/// true rate is D·ω_ie·cos L·cos(φ + θ); with positions it is refused.
#[test]
fn continuous_rotation_turns_the_earth_rate() {
    let cfg = SimConfig {
        duration_s: 120.0,
        sample_rate_hz: 10.0,
        heading_deg: 40.0,
        rotation_deg_s: 7.5,
        ..SimConfig::default()
    };
    let sim = Simulator::new(&cfg).unwrap();
    assert!(sim.has_pos());
    let earth =
        34_000.0 * (fogkit::units::EARTH_RATE_DEG_H / 3600.0) * (30.25f64).to_radians().cos();
    for s in sim {
        let th = (7.5 * s.t).rem_euclid(360.0);
        assert_eq!(s.pos, Some(th));
        let want = earth * (40.0 + th).to_radians().cos();
        assert!((s.true_rate - want).abs() < 1e-9 * earth, "t {}", s.t);
        assert_eq!(s.rate, s.true_rate);
    }
    let both = SimConfig {
        positions_deg: vec![0.0, 90.0],
        ..cfg.clone()
    };
    assert!(Simulator::new(&both).is_err());
}

/// A tilted sensitive axis: at rest D·ω_ie·(cos L·cos α·cos(φ + θ) +
/// sin L·sin α), while turning also D·sin α·dθ/dt; a level axis (α = 0)
/// gives the same bits as before.
#[test]
fn a_tilted_axis_sees_the_turns() {
    let base = SimConfig {
        heading_deg: 20.0,
        ..SimConfig::default()
    }
    .with_positions(&[0.0, 90.0], 2.0, 1.0);
    let level: Vec<SimSample> = Simulator::new(&base).unwrap().collect();
    let explicit0: Vec<SimSample> = Simulator::new(&SimConfig {
        axis_tilt_deg: 0.0,
        ..base.clone()
    })
    .unwrap()
    .collect();
    assert_eq!(level, explicit0);
    let tilt = 2.0f64;
    let s: Vec<SimSample> = Simulator::new(&SimConfig {
        axis_tilt_deg: tilt,
        ..base.clone()
    })
    .unwrap()
    .collect();
    let d = 34_000.0;
    let (l, a) = (30.25f64.to_radians(), tilt.to_radians());
    let w = fogkit::units::EARTH_RATE_DEG_H / 3600.0;
    for x in &s {
        let rest = |th: f64| {
            d * w * (l.cos() * a.cos() * (20.0 + th).to_radians().cos() + l.sin() * a.sin())
        };
        match x.pos {
            Some(th) => assert!((x.true_rate - rest(th)).abs() < 1e-9, "t {}", x.t),
            None => {
                // turning 90° in 1 s: the axis sees sin α of 90 °/s
                let th = 90.0 * (x.t - 2.0);
                let want = rest(th) + d * a.sin() * 90.0;
                assert!(
                    (x.true_rate - want).abs() < 1e-6,
                    "t {}: {} vs {want}",
                    x.t,
                    x.true_rate
                );
            }
        }
    }
    assert!(Simulator::new(&SimConfig {
        axis_tilt_deg: 91.0,
        ..base
    })
    .is_err());
}
