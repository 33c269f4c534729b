//! Confidence intervals of the Allan family: chi-square quantiles against
//! scipy/mpmath, Greenhall–Riley EDFs against allantools, Stable32's
//! PHASE.DAT bounds, and noise identification on PHASE.DAT and on seeded
//! synthetic power-law noise.

use fogkit::allan::chi2::chi2_quantile;
use fogkit::allan::ci::interval;
use fogkit::allan::edf::{edf, greenhall_params, Filter, Stride, J_MAX};
use fogkit::allan::noise_id::{identify, NoiseIdMethod};
use fogkit::allan::DevKind;
use std::path::PathBuf;

fn fixture(name: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn phase_dat() -> Vec<f64> {
    fixture("stable32-phasedat/PHASE.DAT")
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.parse::<f64>().unwrap())
        .collect()
}

/// One row of a Stable32 octave file: AF, tau, #, alpha, min, sigma, max.
struct Row {
    af: usize,
    alpha: i32,
    lo: f64,
    sigma: f64,
    hi: f64,
}

fn stable32_rows(kind: DevKind) -> Vec<Row> {
    fixture(&format!(
        "stable32-phasedat/phase_dat_{}_octave.txt",
        kind.name()
    ))
    .lines()
    .map(str::trim)
    .filter(|l| !l.is_empty() && !l.starts_with('#'))
    .map(|l| {
        let f: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
        Row {
            af: f[0] as usize,
            alpha: f[3] as i32,
            lo: f[4],
            sigma: f[5],
            hi: f[6],
        }
    })
    .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

// ---------------------------------------------------------------- chi2

#[test]
fn chi2_quantile_matches_scipy_and_mpmath() {
    let text = fixture("chi2_ppf.csv");
    let mut worst_mp = 0.0f64;
    let mut worst_scipy = 0.0f64;
    let mut n = 0;
    for line in text.lines().skip(1) {
        let f: Vec<f64> = line.split(',').map(|t| t.parse().unwrap()).collect();
        let (p, dof, scipy, mp) = (f[0], f[1], f[2], f[3]);
        let x = chi2_quantile(p, dof).unwrap();
        let e_mp = rel(x, mp);
        let e_sc = rel(x, scipy);
        assert!(
            e_mp < 1e-10,
            "p={p} dof={dof}: {x} vs mpmath {mp} ({e_mp:.1e})"
        );
        assert!(
            e_sc < 1e-10,
            "p={p} dof={dof}: {x} vs scipy {scipy} ({e_sc:.1e})"
        );
        worst_mp = worst_mp.max(e_mp);
        worst_scipy = worst_scipy.max(e_sc);
        n += 1;
    }
    assert!(n > 400);
    println!("{n} quantiles: max rel err {worst_mp:.2e} vs mpmath, {worst_scipy:.2e} vs scipy");
}

// ----------------------------------------------------------------- EDF

/// (M, J) of Greenhall & Riley for a kind.
fn m_and_j(kind: DevKind, m: usize, n: usize) -> (usize, usize) {
    let (d, filter, stride) = greenhall_params(kind).unwrap();
    let d = d as usize;
    let l = match filter {
        Filter::Unmodified => 1 + m * d,
        Filter::Modified => m * (d + 1),
    };
    let s = match stride {
        Stride::NonOverlapping => 1,
        Stride::Overlapping => m,
    };
    let big_m = 1 + s * (n - l) / m;
    (big_m, big_m.min((d + 1) * s))
}

/// The rows of an EDF fixture (`kind,alpha,m,n,edf`, a header line first).
fn edf_rows(name: &str) -> Vec<(DevKind, i32, usize, usize, f64)> {
    fixture(name)
        .lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
                f[4].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn greenhall_edf_matches_allantools() {
    let mut worst_exact = 0.0f64;
    let mut worst_table = 0.0f64;
    let mut worst_fpm = 0.0f64;
    let mut rows = 0;
    for (kind, alpha, m, n, want) in edf_rows("chi2_edf_allantools.csv") {
        let got = edf(kind, alpha, m, n).unwrap();
        let e = rel(got, want);
        let (_, j) = m_and_j(kind, m, n);
        let unmodified = greenhall_params(kind).unwrap().1 == Filter::Unmodified;
        // J ≤ J_max (and white PM always): the paper's basic sum, which we
        // evaluate exactly. J > J_max: allantools uses the paper's table
        // approximations of that sum.
        let (tol, worst) = if j <= J_MAX || (unmodified && alpha == 2) {
            (1e-9, &mut worst_exact)
        } else if unmodified && alpha == 1 {
            (3e-2, &mut worst_fpm)
        } else {
            (3e-3, &mut worst_table)
        };
        assert!(
            e < tol,
            "{kind} alpha={alpha} m={m} n={n}: {got} vs {want} ({e:.1e})"
        );
        *worst = worst.max(e);
        rows += 1;
    }
    assert!(rows > 1000);
    println!(
        "{rows} EDFs: exact-sum rows max rel err {worst_exact:.1e}; J > J_max: {worst_table:.1e} \
         (flicker PM unmodified {worst_fpm:.1e})"
    );
}

#[test]
fn closed_form_edf_is_exact() {
    // The kernels summed in closed form (even α, F = ∞ or F = 1, lag grids
    // of 4096 points and more), against the EDF computed as an exact
    // rational number by scripts/fixtures/gen_edf_exact.py, term by term
    // from Greenhall & Riley's definitions: within a few units in the last
    // place (the direct sum of the 7.9·10⁵ lags at m = 262 144 is 3e-14 off).
    let mut worst = 0.0f64;
    let mut rows = 0;
    for (kind, alpha, m, n, want) in edf_rows("edf_exact.csv") {
        let got = edf(kind, alpha, m, n).unwrap();
        let e = rel(got, want);
        assert!(
            e < 4e-15,
            "{kind} alpha={alpha} m={m} n={n}: {got} vs exact {want} ({e:.1e})"
        );
        worst = worst.max(e);
        rows += 1;
    }
    assert!(rows >= 24);
    println!("{rows} closed-form EDFs: max rel err {worst:.1e} against the exact sums");
}

#[test]
fn edf_close_to_sp1065_approximations() {
    // NIST SP 1065 (Howe, Allan & Barnes 1981) overlapping-ADEV EDF
    // approximations, N phase points, large m where they hold best. They are
    // empirical fits: for flicker and random-walk FM they are 5–6 % above the
    // Greenhall–Riley values (which allantools and Stable32 reproduce).
    let n = 10_001usize;
    let nf = n as f64;
    let m = 100usize;
    let mf = m as f64;
    let wpm = (nf + 1.0) * (nf - 2.0 * mf) / (2.0 * (nf - mf));
    let wfm = (3.0 * (nf - 1.0) / (2.0 * mf) - 2.0 * (nf - 2.0) / nf) * 4.0 * mf * mf
        / (4.0 * mf * mf + 5.0);
    let ffm = 5.0 * nf * nf / (4.0 * mf * (nf + 3.0 * mf));
    let rwfm = (nf - 2.0) / mf * ((nf - 1.0).powi(2) - 3.0 * mf * (nf - 1.0) + 4.0 * mf * mf)
        / (nf - 3.0).powi(2);
    for (alpha, approx, tol) in [
        (2, wpm, 0.03),
        (0, wfm, 0.01),
        (-1, ffm, 0.06),
        (-2, rwfm, 0.07),
    ] {
        let e = edf(DevKind::Oadev, alpha, m, n).unwrap();
        assert!(
            rel(e, approx) < tol,
            "alpha={alpha}: Greenhall {e} vs SP 1065 {approx}"
        );
    }
}

// ------------------------------------------------- Stable32 PHASE.DAT CI

#[test]
fn stable32_phase_dat_bounds_within_1_percent() {
    let n_phase = phase_dat().len();
    assert_eq!(n_phase, 1001);
    let mut worst = 0.0f64;
    let mut rows = 0;
    for kind in DevKind::ALL {
        for r in stable32_rows(kind) {
            let iv = interval(kind, r.sigma, r.alpha, r.af, n_phase, 0.683).unwrap();
            let (el, eh) = (rel(iv.lo, r.lo), rel(iv.hi, r.hi));
            assert!(
                el < 0.01 && eh < 0.01,
                "{kind} AF {}: [{}, {}] vs Stable32 [{}, {}]",
                r.af,
                iv.lo,
                iv.hi,
                r.lo,
                r.hi
            );
            worst = worst.max(el).max(eh);
            rows += 1;
        }
    }
    assert_eq!(rows, 57);
    // Measured agreement is ~5e-4: guard it well inside the 1 % criterion.
    assert!(worst < 1e-3, "worst {worst}");
    println!(
        "{rows} Stable32 rows: worst bound error {:.3} %",
        100.0 * worst
    );
}

// ------------------------------------------------------ noise identification

#[test]
fn stable32_phase_dat_noise_id() {
    let x = phase_dat();
    let (mut total, mut matched, mut lag1_total, mut lag1_matched) = (0, 0, 0, 0);
    for kind in DevKind::ALL {
        for r in stable32_rows(kind) {
            let id = identify(&x, r.af, kind).unwrap();
            total += 1;
            if id.method == NoiseIdMethod::Lag1Acf {
                lag1_total += 1;
                assert_eq!(
                    id.alpha, r.alpha,
                    "{kind} AF {} lag-1 estimate {}",
                    r.af, id.statistic
                );
                lag1_matched += 1;
            }
            if id.alpha == r.alpha {
                matched += 1;
            }
        }
    }
    println!("PHASE.DAT: lag-1 {lag1_matched}/{lag1_total}, all methods {matched}/{total}");
    assert_eq!(lag1_total, 42);
    assert_eq!(matched, total);
}

/// SplitMix64 + Box–Muller: a small portable seeded Gaussian source.
struct Gauss {
    state: u64,
    spare: Option<f64>,
}

impl Gauss {
    fn new(seed: u64) -> Self {
        Gauss {
            state: seed,
            spare: None,
        }
    }
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u, v) = (self.uniform(), self.uniform());
        let r = (-2.0 * u.ln()).sqrt();
        let th = 2.0 * std::f64::consts::PI * v;
        self.spare = Some(r * th.sin());
        r * th.cos()
    }
}

/// Phase of power-law noise: white phase integrated `k` times
/// (k = 0 white PM, 1 white FM, 2 random-walk FM, 3 random-run FM for
/// α = 2 − 2k).
fn power_law_phase(n: usize, k: usize, seed: u64) -> Vec<f64> {
    let mut g = Gauss::new(seed);
    let mut x: Vec<f64> = (0..n).map(|_| g.sample()).collect();
    for _ in 0..k {
        let mut acc = 0.0;
        for v in x.iter_mut() {
            acc += *v;
            *v = acc;
        }
    }
    x
}

#[test]
fn synthetic_noise_id_lag1() {
    let n = 1 << 14;
    for (k, alpha) in [(0usize, 2i32), (1, 0), (2, -2)] {
        let x = power_law_phase(n, k, 0xF06 + k as u64);
        for kind in [
            DevKind::Oadev,
            DevKind::Mdev,
            DevKind::Hdev,
            DevKind::Totdev,
        ] {
            for m in [1usize, 2, 8, 32, 100, 400] {
                let id = identify(&x, m, kind).unwrap();
                assert_eq!(id.method, NoiseIdMethod::Lag1Acf);
                assert_eq!(
                    id.alpha, alpha,
                    "{kind} m={m} k={k}: estimate {}",
                    id.statistic
                );
            }
        }
    }
    // Random-run FM (α = −4) needs the Hadamard kinds' third difference;
    // the Allan kinds clamp it to their limit −2.
    let x = power_law_phase(n, 3, 77);
    for m in [1usize, 4, 16, 64] {
        assert_eq!(identify(&x, m, DevKind::Ohdev).unwrap().alpha, -4, "m={m}");
        assert_eq!(identify(&x, m, DevKind::Oadev).unwrap().alpha, -2, "m={m}");
    }
}

#[test]
fn synthetic_noise_id_b1_fallback() {
    // 20 τ-intervals (21 decimated points < 30): the B1 / R(n) path. It is
    // a statistical test on so few intervals: require a clear majority over
    // 20 seeded records per noise type.
    let m = 50;
    let n = 20 * m + 1;
    for (k, alpha) in [(0usize, 2i32), (1, 0), (2, -2)] {
        let mut right = 0;
        for seed in 0..20u64 {
            let x = power_law_phase(n, k, 1000 * k as u64 + seed);
            let id = identify(&x, m, DevKind::Oadev).unwrap();
            assert_ne!(id.method, NoiseIdMethod::Lag1Acf);
            if id.alpha == alpha {
                right += 1;
            }
        }
        println!("B1 fallback, alpha {alpha}: {right}/20");
        assert!(right >= 15, "alpha {alpha}: only {right}/20");
    }
}
