//! The IEEE-952 fit on simulated records: the simulator's ARW, bias
//! instability and RRW come back from the Allan curve (the full 10-seed,
//! 3-hour study is `examples/recovery.rs`, reported in BENCHMARKS.md).

use fogkit::allan::curve::{allan_curve, fit_points, fit_record};
use fogkit::allan::fit::{fit_noise_terms, NoiseTerms, Term, TermKind};
use fogkit::allan::{rate_to_phase, DataKind, DevKind, TauGrid};
use fogkit::sim::{SimConfig, Simulator};

const TO_DEG_H: f64 = 3600.0 / 34000.0;

fn fit(cfg: &SimConfig) -> NoiseTerms {
    let tau0 = 1.0 / cfg.sample_rate_hz;
    let rate: Vec<f64> = Simulator::new(cfg).unwrap().map(|s| s.rate).collect();
    let phase = rate_to_phase(&rate, tau0);
    let ms = TauGrid::Octave
        .factors(DevKind::Oadev, rate.len(), DataKind::Rate, tau0)
        .unwrap();
    let bounded = allan_curve(DevKind::Oadev, &phase, tau0, &ms, 0.683).unwrap();
    let curve = fit_points(&bounded, phase.len());
    fit_noise_terms(&curve).unwrap()
}

fn gyro(t: &NoiseTerms, k: TermKind) -> Option<(f64, f64, f64)> {
    let f = k.to_gyro_units(TO_DEG_H);
    match t.term(k) {
        Term::Supported { value, lo, hi, .. } => Some((value * f, lo * f, hi * f)),
        Term::Unsupported { .. } => None,
    }
}

fn base(seed: u64) -> SimConfig {
    SimConfig {
        duration_s: 3.0 * 3600.0,
        sample_rate_hz: 10.0,
        seed,
        quantize: true,
        ..SimConfig::default()
    }
}

#[test]
fn arw_and_bias_instability_come_back() {
    let t = fit(&SimConfig {
        arw_deg_sqrt_h: 0.01,
        bias_instability_deg_h: 0.05,
        ..base(4)
    });
    let (n, ..) = gyro(&t, TermKind::Arw).expect("ARW supported");
    assert!((n / 0.01 - 1.0).abs() < 0.05, "N = {n}");
    let (b, lo, hi) = gyro(&t, TermKind::BiasInstability).expect("B supported");
    assert!(lo <= 0.05 && 0.05 <= hi, "B = {b} [{lo}, {hi}]");
    assert!((b / 0.05 - 1.0).abs() < 0.25, "B = {b}");
    // no RRW in the simulation: not guessed
    assert!(gyro(&t, TermKind::Rrw).is_none());
    assert!(gyro(&t, TermKind::RateRamp).is_none());
}

#[test]
fn rate_random_walk_comes_back() {
    let t = fit(&SimConfig {
        arw_deg_sqrt_h: 0.01,
        rrw_deg_h_sqrt_h: 0.5,
        ..base(5)
    });
    let (k, lo, hi) = gyro(&t, TermKind::Rrw).expect("K supported");
    assert!(lo <= 0.5 && 0.5 <= hi, "K = {k} [{lo}, {hi}]");
    assert!((k / 0.5 - 1.0).abs() < 0.25, "K = {k}");
    assert!(
        gyro(&t, TermKind::BiasInstability).is_none(),
        "no BI simulated"
    );
}

#[test]
fn a_region_the_record_does_not_reach_is_unsupported() {
    // weak RRW: its +1/2 region starts far beyond 3 h
    let t = fit(&SimConfig {
        arw_deg_sqrt_h: 0.01,
        bias_instability_deg_h: 0.05,
        rrw_deg_h_sqrt_h: 0.005,
        ..base(6)
    });
    match t.term(TermKind::Rrw) {
        Term::Unsupported { reason } => assert!(
            reason.contains("rate random walk") || reason.contains("+1/2"),
            "{reason}"
        ),
        s => panic!("RRW should be unsupported: {s:?}"),
    }
}

/// The model against the octave curve at τ ≥ 1 s where the point has at
/// least 8 degrees of freedom: the worst ratio.
fn worst_ratio(cfg: &SimConfig, t: &NoiseTerms, phase: &[f64]) -> f64 {
    let tau0 = 1.0 / cfg.sample_rate_hz;
    let ms = TauGrid::Octave
        .factors(DevKind::Oadev, phase.len(), DataKind::Angle, tau0)
        .unwrap();
    allan_curve(DevKind::Oadev, phase, tau0, &ms, 0.683)
        .unwrap()
        .iter()
        .filter(|p| p.point.tau >= 1.0 && p.edf >= 8.0)
        .map(|p| t.model_dev(p.point.tau) / p.point.dev)
        .fold(
            1.0,
            |w: f64, r| if r.ln().abs() > w.ln().abs() { r } else { w },
        )
}

/// The sensor-model presets (internal filter, quantisation, flicker beyond
/// the record) on seeds the fit was never tuned on (the tuning and
/// BENCHMARKS.md used seeds 1–10): N within 3 % of the simulated value,
/// B within 25 % and inside its bounds, the model within [0.8, 1.25] of the
/// curve wherever the curve is known to 8 degrees of freedom, no term
/// reported that was not simulated.
#[test]
fn sensor_model_presets_on_held_out_seeds() {
    for (name, base) in [("mems", SimConfig::mems()), ("fog", SimConfig::fog())] {
        for seed in [41, 42] {
            let cfg = SimConfig {
                seed,
                ..base.clone()
            };
            let tau0 = 1.0 / cfg.sample_rate_hz;
            let rate: Vec<f64> = Simulator::new(&cfg).unwrap().map(|s| s.rate).collect();
            let phase = rate_to_phase(&rate, tau0);
            let f = fit_record(&phase, tau0).unwrap();
            let to_deg_h = 3600.0 / cfg.scale_lsb_per_deg_s;
            let at = format!("{name} seed {seed}");
            let val = |k: TermKind| {
                let c = k.to_gyro_units(to_deg_h);
                match f.terms.term(k) {
                    Term::Supported { value, lo, hi, .. } => Some((value * c, lo * c, hi * c)),
                    Term::Unsupported { .. } => None,
                }
            };
            let (n, ..) = val(TermKind::Arw).unwrap_or_else(|| panic!("{at}: N unsupported"));
            assert!((n / cfg.arw_deg_sqrt_h - 1.0).abs() < 0.03, "{at}: N = {n}");
            let (b, lo, hi) =
                val(TermKind::BiasInstability).unwrap_or_else(|| panic!("{at}: B unsupported"));
            let bt = cfg.bias_instability_deg_h;
            assert!((b / bt - 1.0).abs() < 0.25, "{at}: B = {b}");
            assert!(lo <= bt && bt <= hi, "{at}: B {b} [{lo}, {hi}]");
            for k in [TermKind::Quantization, TermKind::RateRamp] {
                assert!(val(k).is_none(), "{at}: {k:?} reported");
            }
            let w = worst_ratio(&cfg, &f.terms, &phase);
            assert!((0.8..=1.25).contains(&w), "{at}: model/curve {w}");
            let g = f.terms.goodness.as_ref().unwrap();
            assert!(g.reduced_chi2 < 2.0, "{at}: {g:?}");
        }
    }
}

/// The report: on the paper preset as recorded (spikes), the old
/// fit gave B = 2.98 °/h [2.69, 3.33] against a curve that falls to
/// 0.08 °/h. Now the record is flagged as spiky, and no bias instability is
/// read off the spikes' flat start.
#[test]
fn spiky_paper_record_gives_no_bias_instability_from_the_spikes() {
    for seed in [1, 7] {
        let cfg = SimConfig {
            seed,
            ..SimConfig::paper()
        };
        let tau0 = 1.0 / cfg.sample_rate_hz;
        let rate: Vec<f64> = Simulator::new(&cfg).unwrap().map(|s| s.rate).collect();
        assert!(
            fogkit::allan::checks::RecordChecks::of(&rate).spiky(),
            "seed {seed}"
        );
        let phase = rate_to_phase(&rate, tau0);
        let f = fit_record(&phase, tau0).unwrap();
        let b = f.terms.term(TermKind::BiasInstability).value();
        // if reported at all, B may not lie above the curve's own minimum / 0.664
        let min_dev = f.points.iter().map(|p| p.dev).fold(f64::INFINITY, f64::min);
        if let Some(b) = b {
            assert!(
                b * fogkit::allan::fit::bias_instability_factor() <= min_dev * 1.25,
                "seed {seed}: B floor {} above the curve minimum {min_dev}",
                b * 0.664
            );
        }
        let g = f.terms.goodness.as_ref().unwrap();
        assert!(
            g.worst_ratio < 2.0 && g.worst_ratio > 0.5,
            "seed {seed}: {g:?}"
        );
    }
}
