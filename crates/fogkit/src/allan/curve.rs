//! A deviation curve with its confidence bounds: the deviations at the
//! chosen averaging factors, the noise type identified at each, the
//! equivalent degrees of freedom and the chi-square bounds — what
//! `fogkit allan` writes, and what the noise-term fit reads.

use super::dev::{
    check_args, check_finite, deviation_finite, deviation_phase, DevPoint, FinitePhase,
};
use super::noise_id::{carry_forward, identify_all_with, smooth_alphas};
use super::{ci, edf, fit, AllanError, DataKind, DevKind, TauGrid};
use rayon::prelude::*;

/// One point of a curve with its bounds: a row of `fogkit allan`'s curve
/// CSV (`tau,m,n,alpha,dev,lo,hi`) and a point of its figure, the type
/// the CLI's command and its plotting share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundedPoint {
    /// The deviation point (τ, m, number of terms, deviation).
    pub point: DevPoint,
    /// The noise type α used for the EDF (identified at this τ; where it
    /// cannot be, the previous τ's; white FM before any).
    pub alpha: i32,
    /// Equivalent degrees of freedom.
    pub edf: f64,
    /// Lower bound at the confidence level.
    pub lo: f64,
    /// Upper bound at the confidence level.
    pub hi: f64,
}

/// The curve of `kind` on `phase` (integrated angle, sampled every
/// `tau0_s`) at the factors `ms`, with bounds at confidence `level` ∈ (0, 1).
/// The EDF sums are O(m) per τ for odd α (O(1) for the polynomial kernels
/// of even α, [`edf`](super::edf)), so the τs run in parallel.
///
/// # Examples
/// ```
/// use fogkit::allan::curve::allan_curve;
/// use fogkit::allan::DevKind;
/// // a random walk of phase (white FM): bounds around each deviation
/// let mut s = 1u64;
/// let mut x = vec![0.0];
/// for _ in 0..4000 {
///     s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
///     let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
///     let last = *x.last().unwrap();
///     x.push(last + u);
/// }
/// let c = allan_curve(DevKind::Oadev, &x, 1.0, &[1, 2, 4, 8], 0.683).unwrap();
/// assert_eq!(c.len(), 4);
/// assert!(c.iter().all(|p| p.lo < p.point.dev && p.point.dev < p.hi && p.alpha == 0));
/// ```
pub fn allan_curve(
    kind: DevKind,
    phase: &[f64],
    tau0_s: f64,
    ms: &[usize],
    level: f64,
) -> Result<Vec<BoundedPoint>, AllanError> {
    allan_curve_with_progress(kind, phase, tau0_s, ms, level, &|_| {})
}

/// Taus per step of [`allan_curve_with_progress`].
const PROGRESS_CHUNK: usize = 64;

/// [`allan_curve`], calling `progress(k)` as each step of k taus is done:
/// every tau is reported twice (once for its deviation and noise type, once
/// for its bounds), so the total is `2 * ms.len()`. The work is done in
/// steps of 64 taus; the result is the same as [`allan_curve`]'s, bit for
/// bit. For long grids (`--taus all` is quadratic in the record length).
///
/// # Examples
/// ```
/// use fogkit::allan::curve::{allan_curve, allan_curve_with_progress};
/// use fogkit::allan::DevKind;
/// use std::sync::atomic::{AtomicUsize, Ordering};
/// let x: Vec<f64> = (0..1000).map(|i| ((i * 7919) % 101) as f64).collect();
/// let ms: Vec<usize> = (1..=300).collect();
/// let done = AtomicUsize::new(0);
/// let a = allan_curve_with_progress(DevKind::Oadev, &x, 1.0, &ms, 0.683, &|k| {
///     done.fetch_add(k, Ordering::Relaxed);
/// })
/// .unwrap();
/// assert_eq!(done.load(Ordering::Relaxed), 600);
/// assert_eq!(a, allan_curve(DevKind::Oadev, &x, 1.0, &ms, 0.683).unwrap());
/// ```
pub fn allan_curve_with_progress(
    kind: DevKind,
    phase: &[f64],
    tau0_s: f64,
    ms: &[usize],
    level: f64,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<BoundedPoint>, AllanError> {
    // the deviation's checks, in its order (those of the first step's
    // factors, the scan for non-finite points, the other factors)
    let first = &ms[..ms.len().min(PROGRESS_CHUNK)];
    check_args(kind, phase.len(), tau0_s, first)?;
    check_finite(phase)?;
    check_args(kind, phase.len(), tau0_s, ms)?;
    let phase = FinitePhase::checked(phase);
    allan_curve_finite_with_progress(kind, &phase, tau0_s, ms, level, progress)
}

/// [`allan_curve`] on phase already checked finite ([`FinitePhase`], e.g.
/// from [`checked_phase`](super::dev::checked_phase)): the same points,
/// without the scan of the record for non-finite values.
///
/// # Examples
/// ```
/// use fogkit::allan::curve::{allan_curve, allan_curve_finite};
/// use fogkit::allan::dev::checked_phase;
/// use fogkit::allan::{DataKind, DevKind};
/// let y: Vec<f64> = (0..3000).map(|i| ((i * 7919) % 101) as f64).collect();
/// let x = checked_phase(&y, DataKind::Rate, 0.1).unwrap();
/// let ms = [1, 2, 4, 8, 16, 32];
/// assert_eq!(
///     allan_curve_finite(DevKind::Mdev, &x, 0.1, &ms, 0.683).unwrap(),
///     allan_curve(DevKind::Mdev, &x, 0.1, &ms, 0.683).unwrap()
/// );
/// ```
pub fn allan_curve_finite(
    kind: DevKind,
    phase: &FinitePhase<'_>,
    tau0_s: f64,
    ms: &[usize],
    level: f64,
) -> Result<Vec<BoundedPoint>, AllanError> {
    allan_curve_finite_with_progress(kind, phase, tau0_s, ms, level, &|_| {})
}

/// [`allan_curve_with_progress`] on phase already checked finite.
///
/// Each step computes its deviations and, at the same time, the noise
/// types of its taus ([`identify_all`](super::noise_id::identify_all)); a curve of one step (at most 64
/// taus) also finds each tau's EDF and χ² quantiles meanwhile (they do not
/// depend on the deviation: [`ci::Bounds`]), so only the multiplication
/// by the deviation is left.
pub fn allan_curve_finite_with_progress(
    kind: DevKind,
    phase: &FinitePhase<'_>,
    tau0_s: f64,
    ms: &[usize],
    level: f64,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<BoundedPoint>, AllanError> {
    let n_phase = phase.len();
    let found = |chunk: &[usize]| -> Vec<Option<i32>> {
        identify_all_with(phase, phase.every_8th(), chunk, kind)
            .into_iter()
            .map(|id| id.map(|id| id.alpha))
            .collect()
    };
    // the noise types `alphas` (carried forward) of the factors `ms`, of
    // the curve's `all`: with their EDFs and quantiles; where no type is
    // identified (none before), the curve's first identified one (white FM
    // when none is)
    let bounds_from = |alphas: &[Option<i32>],
                       ms: &[usize],
                       all: &[Option<i32>]|
     -> Vec<(i32, Result<ci::Bounds, ci::CiError>)> {
        let first = all.iter().flatten().next().copied().unwrap_or(0);
        alphas
            .par_iter()
            .zip(ms.par_iter())
            .map(|(a, &m)| {
                let alpha = a.unwrap_or(first);
                (alpha, ci::Bounds::of(kind, alpha, m, n_phase, level))
            })
            .collect()
    };
    let bounds = |alphas: &[Option<i32>], ms: &[usize]| bounds_from(alphas, ms, alphas);
    // (the last report, after the bounds are applied)
    let mut tail = 0;
    let (points, bounds) = if ms.len() <= PROGRESS_CHUNK {
        let (points, bounds) = rayon::join(
            || deviation_finite(kind, phase, tau0_s, ms),
            || bounds(&carry_forward(found(ms)), ms),
        );
        let points = points?;
        progress(ms.len());
        tail = ms.len();
        (points, bounds)
    } else {
        let mut points = Vec::with_capacity(ms.len());
        let mut alphas = Vec::with_capacity(ms.len());
        for chunk in ms.chunks(PROGRESS_CHUNK) {
            let (p, a) = rayon::join(
                || deviation_finite(kind, phase, tau0_s, chunk),
                || found(chunk),
            );
            points.extend(p?);
            alphas.extend(a);
            progress(chunk.len());
        }
        let alphas = carry_forward(alphas);
        // (the bounds in steps too, for the progress)
        let mut b = Vec::with_capacity(ms.len());
        for (ac, mc) in alphas.chunks(PROGRESS_CHUNK).zip(ms.chunks(PROGRESS_CHUNK)) {
            b.extend(bounds_from(ac, mc, &alphas));
            progress(ac.len());
        }
        (points, b)
    };
    let mut out = Vec::with_capacity(ms.len());
    for (p, (alpha, b)) in points.iter().zip(bounds) {
        if !p.dev.is_finite() {
            return Err(AllanError::Overflow {
                kind,
                tau_s: p.tau,
                dev: p.dev,
            });
        }
        let iv = b
            .and_then(|b| b.apply(p.dev))
            .map_err(|e| AllanError::Interval {
                kind,
                tau_s: p.tau,
                reason: e.to_string(),
            })?;
        out.push(BoundedPoint {
            point: *p,
            alpha,
            edf: iv.edf,
            lo: iv.lo,
            hi: iv.hi,
        });
    }
    if tail > 0 {
        progress(tail);
    }
    Ok(out)
}

/// An overlapping Allan curve as the IEEE-952 fit reads it: each point's
/// EDF from the noise types smoothed over neighbouring τs
/// ([`smooth_alphas`]: an isolated misidentified τ would otherwise weigh
/// several times too much or too little). `n_phase` is the number of phase
/// points the curve was computed on. Points without a positive deviation
/// are left out.
pub fn fit_points(curve: &[BoundedPoint], n_phase: usize) -> Vec<fit::CurvePoint> {
    let alphas: Vec<i32> = curve.iter().map(|p| p.alpha).collect();
    curve
        .iter()
        .zip(smooth_alphas(&alphas))
        .filter(|(p, _)| p.point.dev > 0.0 && p.point.dev.is_finite())
        .map(|(p, a)| {
            let e = if a == p.alpha {
                p.edf
            } else {
                edf::edf(DevKind::Oadev, a, p.point.m, n_phase).unwrap_or(p.edf)
            };
            fit::CurvePoint {
                tau_s: p.point.tau,
                dev: p.point.dev,
                edf: e,
            }
        })
        .filter(|p| p.edf > 0.0 && p.edf.is_finite())
        .collect()
}

/// The noise-term fit of a record, on the fit's own curve.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordFit {
    /// The overlapping Allan deviation on the fit's grid
    /// ([`fit::FIT_GRID`] factors per decade) with the EDF of each point
    /// under the fitted model's noise type there: what the fit read.
    pub points: Vec<fit::CurvePoint>,
    /// The terms.
    pub terms: fit::NoiseTerms,
}

/// Passes of the fit, each with the EDFs from the previous pass's model.
const FIT_PASSES: usize = 3;

/// Fit the IEEE-952 noise terms of a record given as `phase` (integrated
/// rate, sampled every `tau0_s`): the overlapping Allan deviation on the
/// fit's own dense grid ([`fit::FIT_GRID`] factors per decade) whatever
/// grid is printed, so the terms do not depend on the output grid.
///
/// Each point's EDF (Greenhall & Riley) is that of the noise type of the
/// fitted model's dominant term there ([`fit::NoiseTerms::dominant_alpha`]):
/// white rate noise in a first pass, then the previous pass's model, three
/// passes in all. The type identified from the data is not used here: it is
/// unreliable where few averages remain (the last taus), where a
/// white-phase type gives an EDF many times too high and a point the model
/// describes would count as missed; and the model's type is what the fit
/// claims the curve is.
///
/// # Examples
/// ```
/// use fogkit::allan::curve::fit_record;
/// use fogkit::allan::fit::TermKind;
/// use fogkit::allan::rate_to_phase;
/// let mut s = 7u64;
/// let rate: Vec<f64> = (0..20_000)
///     .map(|_| {
///         // sum of 12 uniforms: about normal, variance 1
///         (0..12).map(|_| {
///             s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
///             (s >> 11) as f64 / (1u64 << 53) as f64
///         }).sum::<f64>() - 6.0
///     })
///     .collect();
/// let phase = rate_to_phase(&rate, 0.01);
/// let f = fit_record(&phase, 0.01).unwrap();
/// // white rate noise of variance 1 at 100 Hz: N = sqrt(0.01) = 0.1 U·√s
/// let n = f.terms.term(TermKind::Arw).value().unwrap();
/// assert!((n / 0.1 - 1.0).abs() < 0.05, "{n}");
/// assert!(f.terms.term(TermKind::BiasInstability).value().is_none());
/// ```
pub fn fit_record(phase: &[f64], tau0_s: f64) -> Result<RecordFit, AllanError> {
    let ms = TauGrid::Log(fit::FIT_GRID).factors(
        DevKind::Oadev,
        phase.len(),
        DataKind::Angle,
        tau0_s,
    )?;
    let devs: Vec<DevPoint> = deviation_phase(DevKind::Oadev, phase, tau0_s, &ms)?
        .into_iter()
        .filter(|p| p.dev > 0.0 && p.dev.is_finite())
        .collect();
    let n_phase = phase.len();
    // each point's (noise type, EDF) of the pass before: a pass whose model
    // gives a point the same type reuses its EDF (the same number: the
    // EDF depends on the type, m and the record length only)
    let mut known: Vec<Option<(i32, f64)>> = vec![None; devs.len()];
    let mut points_for = |terms: Option<&fit::NoiseTerms>| -> Vec<fit::CurvePoint> {
        let edfs: Vec<(i32, f64)> = devs
            .par_iter()
            .zip(known.par_iter())
            .map(|(p, k)| {
                let alpha = terms.and_then(|t| t.dominant_alpha(p.tau)).unwrap_or(0);
                match *k {
                    Some((a, e)) if a == alpha => (a, e),
                    _ => (
                        alpha,
                        edf::edf(DevKind::Oadev, alpha, p.m, n_phase).unwrap_or(0.0),
                    ),
                }
            })
            .collect();
        for (k, e) in known.iter_mut().zip(&edfs) {
            *k = Some(*e);
        }
        devs.iter()
            .zip(&edfs)
            .map(|(p, &(_, edf))| fit::CurvePoint {
                tau_s: p.tau,
                dev: p.dev,
                edf,
            })
            .filter(|p| p.edf > 0.0 && p.edf.is_finite())
            .collect()
    };
    let mut points = points_for(None);
    let mut terms = match fit::fit_noise_terms(&points) {
        Ok(t) => t,
        // no point with a positive deviation (a constant record)
        Err(e) => {
            let terms =
                fit::NoiseTerms::unsupported(format!("{e}: the deviation is zero at every tau"));
            return Ok(RecordFit { points, terms });
        }
    };
    for _ in 1..FIT_PASSES {
        if terms.goodness.is_none() {
            break;
        }
        let next = points_for(Some(&terms));
        match fit::fit_noise_terms(&next) {
            Ok(t) => {
                terms = t;
                points = next;
            }
            Err(_) => break,
        }
    }
    terms.fit_method = format!(
        "{}; curve: the overlapping Allan deviation at log:{} (the fit's own grid, whatever grid is printed), \
         each point's EDF from the noise type of the fitted model's dominant term there ({FIT_PASSES} passes, white rate noise first)",
        terms.fit_method,
        fit::FIT_GRID
    );
    Ok(RecordFit { points, terms })
}
