//! Noise-term recovery on simulated static records, for BENCHMARKS.md:
//! `cargo run --release -p fogkit --example recovery [seeds] [case…]`.
//!
//! For each configuration and seed: simulate the record, fit the IEEE-952
//! terms as `fogkit allan --json` does ([`fit_record`]: the overlapping
//! Allan deviation on the fit's own log:10 grid), and compare N, B, K with
//! the simulated values. Also: the fit's goodness; the worst ratio of the
//! model to the octave curve at τ ≥ 1 s with n ≥ 8 (the `allan` default
//! grid), over every such point and over those whose own EDF is at least 8;
//! the record checks (spikes, smoothing). Spiky cases are fitted as
//! recorded (the warning must fire) and after the Hampel stage with its
//! defaults (what the warning tells the user to do).
//!
//! Cases: `mems`, `fog` (the sensor-model presets, [`SimConfig::mems`],
//! [`SimConfig::fog`]: internal filter, quantisation, flicker beyond the
//! record), each clean and spiky; `A`–`D`, the ideal-sensor cases of the
//! first study (no filter, integer-LSB quantisation, flicker comb ending
//! at the record length).

use fogkit::allan::checks::RecordChecks;
use fogkit::allan::curve::{allan_curve, fit_record};
use fogkit::allan::fit::{bias_instability_factor, NoiseTerms, Term, TermKind};
use fogkit::allan::{rate_to_phase, DataKind, DevKind, TauGrid};
use fogkit::despike::{Hampel, HampelConfig};
use fogkit::sim::{SimConfig, Simulator};
use fogkit::Stage;

struct Case {
    key: &'static str,
    name: &'static str,
    cfg: SimConfig,
    /// Fit the Hampel-despiked record too.
    despike: bool,
}

fn cases() -> Vec<Case> {
    let ideal = |arw: f64, bi: f64, rrw: f64| SimConfig {
        duration_s: 3.0 * 3600.0,
        sample_rate_hz: 100.0,
        arw_deg_sqrt_h: arw,
        bias_instability_deg_h: bi,
        rrw_deg_h_sqrt_h: rrw,
        quantize: true,
        ..SimConfig::default()
    };
    vec![
        Case {
            key: "mems",
            name: "MEMS-like preset (`simulate --preset mems`), clean",
            cfg: SimConfig::mems(),
            despike: false,
        },
        Case {
            key: "mems-spiky",
            name: "MEMS-like preset with spikes (6/min, 5 °/s ≈ 15 σ, 1–3 samples)",
            cfg: SimConfig {
                spikes_per_min: 6.0,
                spike_amplitude_lsb: 5.0,
                ..SimConfig::mems()
            },
            despike: true,
        },
        Case {
            key: "fog",
            name: "FOG-like preset (`simulate --preset fog`), clean",
            cfg: SimConfig::fog(),
            despike: false,
        },
        Case {
            key: "fog-spiky",
            name: "FOG-like preset with the paper's spikes (24/min, 500 LSB ≈ 18 σ, 1–3 samples)",
            cfg: SimConfig {
                spikes_per_min: 24.0,
                spike_amplitude_lsb: 500.0,
                ..SimConfig::fog()
            },
            despike: true,
        },
        Case {
            key: "A",
            name: "A: ideal sensor, ARW + BI (BI floor over > 1 decade)",
            cfg: ideal(0.005, 0.05, 0.0),
            despike: false,
        },
        Case {
            key: "B",
            name: "B: ideal sensor, ARW + RRW (RRW over > 1 decade)",
            cfg: ideal(0.005, 0.0, 0.5),
            despike: false,
        },
        Case {
            key: "C",
            name: "C: ideal sensor, ARW + BI + RRW (BI and RRW each dominate less than a decade)",
            cfg: ideal(0.005, 0.05, 0.2),
            despike: false,
        },
        Case {
            key: "D",
            name: "D: ideal sensor, ARW + BI + weak RRW (RRW not reached in 3 h)",
            cfg: ideal(0.005, 0.05, 0.02),
            despike: false,
        },
    ]
}

/// Per-term tally over seeds.
#[derive(Default, Clone, Copy)]
struct Tally {
    supported: u32,
    inside: u32,
    within25: u32,
    max_err: f64,
}

/// Tally over seeds of one way of fitting a case.
#[derive(Default)]
struct Summary {
    terms: [Tally; 3],
    /// Seeds whose model lies in [0.8, 1.25] of the octave curve at every
    /// τ ≥ 1 s with n ≥ 8, and at those of them with EDF ≥ 8.
    ratio_all: u32,
    ratio_edf8: u32,
    warned_spiky: u32,
    warned_smoothed: u32,
    worst_all: Vec<(f64, f64, f64)>,
}

fn main() {
    let mut args = std::env::args().skip(1);
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(10);
    let only: Vec<String> = args.collect();
    for c in cases()
        .into_iter()
        .filter(|c| only.is_empty() || only.iter().any(|k| k == c.key))
    {
        let modes: &[bool] = if c.despike { &[false, true] } else { &[false] };
        for &despiked in modes {
            run_case(&c, despiked, seeds);
        }
    }
}

fn run_case(c: &Case, despiked: bool, seeds: u64) {
    let cfg0 = &c.cfg;
    let fs = cfg0.sample_rate_hz;
    let tau0 = 1.0 / fs;
    let to_deg_h = 3600.0 / cfg0.scale_lsb_per_deg_s;
    let truth = [
        cfg0.arw_deg_sqrt_h,
        cfg0.bias_instability_deg_h,
        cfg0.rrw_deg_h_sqrt_h,
    ];
    println!(
        "### {}{} — N = {} °/√h, B = {} °/h, K = {} °/h/√h; {} s at {} Hz, {seeds} seeds",
        c.name,
        if despiked {
            ", after `compensate --detrend none --smooth none` (Hampel defaults)"
        } else if c.despike {
            ", as recorded"
        } else {
            ""
        },
        truth[0],
        truth[1],
        truth[2],
        cfg0.duration_s,
        fs
    );
    println!();
    println!("| seed | N (°/√h) [95 %] | B (°/h) [95 %] | K (°/h/√h) [95 %] | fit from (s) | reduced χ² | worst model/curve, τ ≥ 1 s, n ≥ 8 (τ s, EDF) | warnings |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut sum = Summary::default();
    for seed in 1..=seeds {
        let cfg = SimConfig {
            seed,
            ..cfg0.clone()
        };
        let mut rate: Vec<f64> = Simulator::new(&cfg)
            .expect("valid")
            .map(|s| s.rate)
            .collect();
        if despiked {
            let mut h = Hampel::new(HampelConfig::default()).expect("default config");
            rate = h.run(&rate).iter().map(|s| s.value).collect();
        }
        let checks = RecordChecks::of(&rate);
        sum.warned_spiky += checks.spiky() as u32;
        sum.warned_smoothed += checks.smoothed() as u32;
        let phase = rate_to_phase(&rate, tau0);
        let fit = fit_record(&phase, tau0).expect("fit");
        let t = &fit.terms;
        let mut cells = Vec::new();
        for (j, kind) in [TermKind::Arw, TermKind::BiasInstability, TermKind::Rrw]
            .into_iter()
            .enumerate()
        {
            cells.push(term_cell(t, kind, truth[j], to_deg_h, &mut sum.terms[j]));
        }
        // the model against the default (octave) curve
        let ms = TauGrid::Octave
            .factors(DevKind::Oadev, rate.len(), DataKind::Rate, tau0)
            .expect("grid");
        let oct = allan_curve(DevKind::Oadev, &phase, tau0, &ms, 0.683).expect("curve");
        let (mut worst, mut worst8) = ((1.0f64, 0.0, 0.0), (1.0f64, 0.0, 0.0));
        for p in oct.iter().filter(|p| p.point.tau >= 1.0 && p.point.n >= 8) {
            let r = t.model_dev(p.point.tau) / p.point.dev;
            if r.ln().abs() > worst.0.ln().abs() {
                worst = (r, p.point.tau, p.edf);
            }
            if p.edf >= 8.0 && r.ln().abs() > worst8.0.ln().abs() {
                worst8 = (r, p.point.tau, p.edf);
            }
        }
        let inside = |r: f64| (0.8..=1.25).contains(&r);
        sum.ratio_all += inside(worst.0) as u32;
        sum.ratio_edf8 += inside(worst8.0) as u32;
        sum.worst_all.push(worst);
        let g = t.goodness.as_ref();
        let mut warn: Vec<&str> = Vec::new();
        if checks.spiky() {
            warn.push("spiky");
        }
        if checks.smoothed() {
            warn.push("smoothed");
        }
        if g.is_some_and(|g| g.missed > 0) {
            warn.push("misses");
        }
        println!(
            "| {seed} | {} | {} | {:.2} | {:.3} ({:.0}, {:.1}) | {} |",
            cells.join(" | "),
            g.map_or("–".into(), |g| format!("{}", g.tau_min_s)),
            g.map_or(f64::NAN, |g| g.reduced_chi2),
            worst.0,
            worst.1,
            worst.2,
            if warn.is_empty() {
                "–".to_string()
            } else {
                warn.join(", ")
            }
        );
    }
    println!();
    for (j, name) in ["N", "B", "K"].iter().enumerate() {
        let s = sum.terms[j];
        if truth[j] > 0.0 {
            println!(
                "* {name}: supported {}/{seeds}; truth inside 95 % bounds {}/{}; within ±25 % {}/{}; max |error| {:.1} %",
                s.supported,
                s.inside,
                s.supported,
                s.within25,
                s.supported,
                100.0 * s.max_err
            );
        } else {
            println!(
                "* {name}: absent in the simulation; reported supported {}/{seeds}",
                s.supported
            );
        }
    }
    println!(
        "* model within [0.8, 1.25] of the octave curve at every τ ≥ 1 s with n ≥ 8: {}/{seeds} seeds; at those with EDF ≥ 8: {}/{seeds}",
        sum.ratio_all, sum.ratio_edf8
    );
    println!(
        "* record checks: spiky {}/{seeds}, smoothed {}/{seeds}",
        sum.warned_spiky, sum.warned_smoothed
    );
    println!(
        "* B floor 0.664·B = {:.4} °/h",
        bias_instability_factor() * truth[1]
    );
    println!();
}

/// One table cell for a term, and its tally.
fn term_cell(t: &NoiseTerms, kind: TermKind, truth: f64, to_deg_h: f64, s: &mut Tally) -> String {
    let f = kind.to_gyro_units(to_deg_h);
    match t.term(kind) {
        Term::Supported { value, lo, hi, .. } => {
            let (v, l, h) = (value * f, lo * f, hi * f);
            s.supported += 1;
            if truth > 0.0 {
                s.inside += (l <= truth && truth <= h) as u32;
                let e = (v - truth) / truth;
                s.within25 += (e.abs() <= 0.25) as u32;
                s.max_err = s.max_err.max(e.abs());
            }
            format!("{} [{}, {}]", sig4(v), sig4(l), sig4(h))
        }
        Term::Unsupported { .. } => "unsupported".into(),
    }
}

/// Four significant digits.
fn sig4(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let d = (3 - v.abs().log10().floor() as i32).clamp(0, 8) as usize;
    format!("{v:.d$}")
}
