//! The Allan-deviation family: adev, oadev, mdev, hdev, ohdev, tdev, totdev.
//!
//! Formulas are those of NIST SP 1065 (W. J. Riley, *Handbook of Frequency
//! Stability Analysis*, 2008), §5.2, written on phase (integrated angle)
//! x_0 … x_{N−1} sampled every τ0, at averaging time τ = m·τ0:
//!
//! * adev² = Σ_j (x_{(j+2)m} − 2x_{(j+1)m} + x_{jm})² / (2τ²n), non-overlapping;
//! * oadev² = Σ_i (x_{i+2m} − 2x_{i+m} + x_i)² / (2τ²(N−2m));
//! * mdev² = Σ_j (Σ_{i=j}^{j+m−1} (x_{i+2m} − 2x_{i+m} + x_i))² / (2m²τ²(N−3m+1));
//! * tdev = τ·mdev/√3;
//! * hdev² = Σ_j (x_{(j+3)m} − 3x_{(j+2)m} + 3x_{(j+1)m} − x_{jm})² / (6τ²n), non-overlapping;
//! * ohdev² = Σ_i (x_{i+3m} − 3x_{i+2m} + 3x_{i+m} − x_i)² / (6τ²(N−3m));
//! * totdev² = Σ_{i=1}^{N−2} (x*_{i−m} − 2x_i + x*_{i+m})² / (2τ²(N−2)) on the
//!   series extended by reflection about both end points,
//!   x*_{−j} = 2x_0 − x_j and x*_{N−1+j} = 2x_{N−1} − x_{N−1−j}.
//!
//! Rate input (allantools' "freq") is integrated first ([`rate_to_phase`]).
//!
//! Every term is formed from differences of neighbouring phase values
//! ((x_{i+2m} − x_{i+m}) − (x_{i+m} − x_i) rather than x_{i+2m} − 2x_{i+m} + x_i),
//! which are exact when the values are close, so a large phase offset
//! costs no precision; sums of squares are accumulated lane-wise over
//! blocks of 2048 terms whose totals are added with compensated
//! (Neumaier) summation. The modified deviation's inner sums are carried
//! with the third difference (S_{j+1} = S_j + x_{j+3m} − 3x_{j+2m} + 3x_{j+m} − x_j)
//! and restarted at every parallel super-block (at most 2^20 terms), from a
//! direct sum for short lags and from compensated block totals for long
//! ones.
//!
//! Work is O(N) per τ. All taus of a curve are computed in one sweep over
//! the record (each block of terms is done for every τ before the next), so
//! the phase near the current term stays in cache for the short lags; long
//! lags that are multiples of a power of two (the octave grid) are summed
//! along cache-sized chains of the record on which every term finds its
//! x_{i+m}, x_{i+2m}, so the phase is read from memory about twice per
//! curve rather than once per τ. The kernels run on the processor's widest
//! vector unit (`dispatched!`, the same bits on every processor).
//! Everything runs in parallel with rayon;
//! the only array besides the input is the phase of a rate record, and
//! results do not depend on the number of threads.

use rayon::prelude::*;

use crate::bigbuf::F64Vec;
use crate::stats::two_sum_err;

use super::taus::{check_record, max_factor, n_terms, TauGrid};
use super::{AllanError, DataKind, DevKind};

/// One point of a deviation curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DevPoint {
    /// Averaging time τ = m·τ0, s.
    pub tau: f64,
    /// Averaging factor m.
    pub m: usize,
    /// Number of terms of the estimate (Stable32's "#" column).
    pub n: usize,
    /// The deviation, in rate units (angle units for tdev).
    pub dev: f64,
}

/// Blocks of the finiteness check and the non-overlapping sums.
const BLOCK: usize = 1 << 14;
/// Accumulator lanes of the inner loops (lets the compiler vectorise).
const LANES: usize = 8;
/// Accumulator lanes of the overlapping sweeps ([`sumsq_d2`], [`sumsq_d3`]):
/// four AVX-512 registers (eight AVX2 ones) of additions in flight. With
/// [`LANES`] (one AVX-512 register) the loop waited on its one chain of
/// additions: measured in one process, the variants rotated call by call,
/// the deviation-only call of 10⁷ samples took 0.0580 → 0.0552 s and
/// 0.0594 → 0.0556 s (AVX-512), 0.0616 → 0.0568 s (AVX2); 16 lanes gave
/// nothing and 64 were slower (BENCHMARKS.md, "session 11").
const SWEEP_LANES: usize = 32;
/// Terms per inner block of the sweeps: all taus are advanced over one
/// block before the next, so the phase of the small lags stays in cache.
const SUB: usize = 2048;
/// Blocks of the rate integration integrated in lock-step, which hides
/// the latency of their running sums.
const STREAMS: usize = 4;
/// mdev factors scanned in lock-step ([`scan_group`]): two AVX2 registers
/// of running sums, for a loop bound by the latency of its additions
/// (perf annotate; BENCHMARKS.md, "session 4").
const SCAN_STREAMS: usize = 8;
/// Block of the rate integration.
const INT_BLOCK: usize = 4096;

/// Integrates rate samples y_i into phase (integrated angle) x, with
/// x_0 = 0 and x_{i+1} = x_i + (y_i − ȳ)·τ0 (the frequency → phase
/// conversion of NIST SP 1065, allantools' freq input; `rate.len() + 1`
/// points).
///
/// The mean rate ȳ is removed first. That changes x by a linear ramp, which
/// none of the deviations sees (their differences annihilate it, and the
/// reflection of totdev maps a line onto itself), and it keeps x small so
/// its differences keep their precision. The running sums are compensated
/// (Neumaier, block offsets carried as (hi, lo) pairs), so the x_i carry no
/// accumulated rounding. Parallel over blocks; the result does not depend
/// on the number of threads.
///
/// # Examples
///
/// ```
/// use fogkit::allan::rate_to_phase;
/// let x = rate_to_phase(&[1.0, 3.0, 2.0], 0.5);
/// // mean 2: increments -0.5, +0.5, 0
/// assert_eq!(x, vec![0.0, -0.5, 0.0, 0.0]);
/// ```
pub fn rate_to_phase(rate: &[f64], tau0_s: f64) -> Vec<f64> {
    // zeroed by the allocator (fresh pages for a long record: no pass)
    let mut x = vec![0.0f64; rate.len() + 1];
    let plan = Integration::of(rate);
    plan.write(rate, tau0_s, &mut x, None);
    x
}

/// [`rate_to_phase`] with a fallible allocation of the `rate.len() + 1`
/// phase points, for records that may not fit in memory: the error
/// ([`PhaseError::NoMemory`]), not an abort, when the allocator refuses.
///
/// # Examples
///
/// ```
/// use fogkit::allan::{rate_to_phase, try_rate_to_phase};
/// let y = [1.0, 3.0, 2.0];
/// assert_eq!(try_rate_to_phase(&y, 0.5).unwrap(), rate_to_phase(&y, 0.5));
/// ```
pub fn try_rate_to_phase(rate: &[f64], tau0_s: f64) -> Result<Vec<f64>, PhaseError> {
    let mut x = zeroed(rate.len() + 1)?;
    let plan = Integration::of(rate);
    plan.write(rate, tau0_s, &mut x, None);
    Ok(x)
}

/// `len` zeros, allocated fallibly: by the allocator's zeroed allocation
/// (`calloc`), which for a long record maps fresh zero pages instead of
/// writing them, so the integration's parallel writes are the first touch.
fn zeroed(len: usize) -> Result<Vec<f64>, PhaseError> {
    bytemuck::allocation::try_zeroed_vec(len).map_err(|()| PhaseError::NoMemory { len })
}

/// Why a record gives no phase ([`checked_phase`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PhaseError {
    /// An input sample is NaN or infinite.
    #[error("sample {index} is not finite")]
    NonFinite {
        /// Its index.
        index: usize,
    },
    /// Finite rates whose integral (sum of rate × period) overflows.
    #[error("the integrated angle overflows f64 at sample {index} ({value})")]
    Overflow {
        /// The rate sample whose step overflowed.
        index: usize,
        /// The phase value there.
        value: f64,
    },
    /// The phase buffer could not be allocated.
    #[error("not enough memory for the phase of {len} samples")]
    NoMemory {
        /// Phase points needed.
        len: usize,
    },
}

/// Phase (integrated angle) points known to be finite: what
/// [`checked_phase`] and [`phase_from_rate`] return. The functions that
/// take it ([`deviation_finite`], `curve::allan_curve_finite`) skip the
/// finiteness scan of the record that their slice versions make. Derefs to
/// the points.
///
/// # Examples
/// ```
/// use fogkit::allan::dev::FinitePhase;
/// let x = [0.0, 1.0, 3.0];
/// let p = FinitePhase::new(&x).unwrap();
/// assert_eq!(&p[..], &x);
/// assert!(FinitePhase::new(&[0.0, f64::INFINITY]).is_err());
/// ```
#[derive(Debug, Clone)]
pub struct FinitePhase<'a>(Points<'a>, Option<Vec<f64>>);

/// The stride of the phase points that the rate integration keeps aside
/// ([`FinitePhase::every_8th`]).
pub(crate) const DECIMATED: usize = 8;

/// Where a [`FinitePhase`]'s points are.
#[derive(Debug, Clone)]
enum Points<'a> {
    /// The caller's angle data.
    Borrowed(&'a [f64]),
    /// A record read whole or converted in its own buffer, or the phase of
    /// a borrowed rate record ([`checked_phase`]): on huge pages where it is
    /// long ([`F64Vec`]).
    Owned(F64Vec),
}

/// Equal points (wherever they are).
impl PartialEq for FinitePhase<'_> {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl<'a> FinitePhase<'a> {
    /// `x` checked (one parallel scan): [`PhaseError::NonFinite`] names the
    /// first point that is not.
    pub fn new(x: &'a [f64]) -> Result<Self, PhaseError> {
        match first_non_finite(x) {
            Some(index) => Err(PhaseError::NonFinite { index }),
            None => Ok(FinitePhase(Points::Borrowed(x), None)),
        }
    }

    /// [`FinitePhase::new`] of an owned record (angle data read whole: a
    /// vector or an [`F64Vec`]).
    pub fn from_vec(x: impl Into<F64Vec>) -> Result<FinitePhase<'static>, PhaseError> {
        let x = x.into();
        match first_non_finite(&x) {
            Some(index) => Err(PhaseError::NonFinite { index }),
            None => Ok(FinitePhase(Points::Owned(x), None)),
        }
    }

    /// `x`, which the caller has checked.
    pub(crate) fn checked(x: &'a [f64]) -> Self {
        FinitePhase(Points::Borrowed(x), None)
    }

    /// x_{8t} for every 8t < len, where the rate integration kept them
    /// aside while each block was in cache (rate data): the noise
    /// identification of the factors that are multiples of 8 reads these
    /// rather than the whole record, one cache line for each point
    /// (`noise_id::identify_all_with`). `None` for angle data.
    pub(crate) fn every_8th(&self) -> Option<&[f64]> {
        self.1.as_deref()
    }

    /// The points (borrowed angle data, or the owned phase of a rate
    /// record: a copy where it is on huge pages).
    pub fn into_inner(self) -> std::borrow::Cow<'a, [f64]> {
        match self.0 {
            Points::Borrowed(x) => std::borrow::Cow::Borrowed(x),
            Points::Owned(x) => std::borrow::Cow::Owned(x.into_vec()),
        }
    }
}

impl std::ops::Deref for FinitePhase<'_> {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        match &self.0 {
            Points::Borrowed(x) => x,
            Points::Owned(x) => x,
        }
    }
}

/// The index of the first non-finite value (parallel over blocks).
fn first_non_finite(x: &[f64]) -> Option<usize> {
    x.par_chunks(BLOCK)
        .enumerate()
        .find_first(|(_, c)| lane_sum_map(c, |v| v * 0.0).is_nan())
        .and_then(|(k, c)| c.iter().position(|v| !v.is_finite()).map(|i| k * BLOCK + i))
}

/// The phase a deviation is computed on, checked as `fogkit allan` checks
/// it: every input sample finite, then (rate data) the integral
/// ([`try_rate_to_phase`]) finite. Angle data is the phase itself,
/// borrowed (no copy).
///
/// # Examples
/// ```
/// use fogkit::allan::dev::{checked_phase, PhaseError};
/// use fogkit::allan::DataKind;
/// let p = checked_phase(&[1.0, 3.0, 2.0], DataKind::Rate, 0.5).unwrap();
/// assert_eq!(&p[..], &[0.0, -0.5, 0.0, 0.0]);
/// let x = [0.0, f64::NAN, 1.0];
/// assert_eq!(checked_phase(&x, DataKind::Angle, 1.0), Err(PhaseError::NonFinite { index: 1 }));
/// assert_eq!(checked_phase(&x, DataKind::Rate, 1.0), Err(PhaseError::NonFinite { index: 1 }));
/// let big = [1.7e308, 1.7e308, -1.7e308, -1.7e308]; // the sum passes f64::MAX
/// assert!(matches!(checked_phase(&big, DataKind::Rate, 1.0), Err(PhaseError::Overflow { .. })));
/// ```
pub fn checked_phase(
    x: &[f64],
    data: DataKind,
    tau0_s: f64,
) -> Result<FinitePhase<'_>, PhaseError> {
    phase_keeping(x, data, tau0_s, true)
}

/// [`checked_phase`] for [`deviation_finite`] alone: the same points and
/// errors, without the every-8th points that rate data keeps aside for the
/// noise identification of a curve with bounds (which works from this
/// phase too, only slower).
///
/// # Examples
/// ```
/// use fogkit::allan::dev::{checked_phase, checked_phase_dev_only};
/// use fogkit::allan::DataKind;
/// let y = [1.0, 3.0, 2.0];
/// let p = checked_phase_dev_only(&y, DataKind::Rate, 0.5).unwrap();
/// assert_eq!(p, checked_phase(&y, DataKind::Rate, 0.5).unwrap());
/// ```
pub fn checked_phase_dev_only(
    x: &[f64],
    data: DataKind,
    tau0_s: f64,
) -> Result<FinitePhase<'_>, PhaseError> {
    phase_keeping(x, data, tau0_s, false)
}

/// [`checked_phase`], keeping every 8th point of rate data aside or not.
fn phase_keeping(
    x: &[f64],
    data: DataKind,
    tau0_s: f64,
    keep: bool,
) -> Result<FinitePhase<'_>, PhaseError> {
    match data {
        DataKind::Angle => FinitePhase::new(x),
        DataKind::Rate => {
            // the integration's block sums are finite unless a sample is
            // not (or they overflow): only then is the input scanned
            let plan = Integration::of(x);
            if !plan.finite {
                if let Some(index) = first_non_finite(x) {
                    return Err(PhaseError::NonFinite { index });
                }
            }
            // (on huge pages: a quarter of the faults' time, see bigbuf)
            let len = x.len() + 1;
            let mut p = F64Vec::zeroed(len).map_err(|_| PhaseError::NoMemory { len })?;
            let mut every = if keep {
                Some(decimated_buffer(len)?)
            } else {
                None
            };
            if !plan.write(x, tau0_s, &mut p, every.as_deref_mut()) {
                return Err(overflow(&p));
            }
            if let Some(e) = &mut every {
                e.truncate((len - 1) / DECIMATED + 1);
            }
            Ok(FinitePhase(Points::Owned(p), every))
        }
    }
}

/// [`checked_phase`] of rate samples that the caller owns, converted in
/// their own buffer: no second record-sized buffer (the vector grows by
/// the one point x_0, which its capacity usually holds; `fogkit allan`
/// reads binary records with that spare capacity). The same points,
/// bit for bit, and the same errors as [`checked_phase`] with
/// [`DataKind::Rate`].
///
/// # Examples
/// ```
/// use fogkit::allan::dev::{checked_phase, phase_from_rate};
/// use fogkit::allan::DataKind;
/// let y = vec![1.0, 3.0, 2.0];
/// let p = phase_from_rate(y.clone(), 0.5).unwrap();
/// assert_eq!(p, checked_phase(&y, DataKind::Rate, 0.5).unwrap());
/// ```
pub fn phase_from_rate(rate: Vec<f64>, tau0_s: f64) -> Result<FinitePhase<'static>, PhaseError> {
    let sums = RateSums::of(&rate);
    phase_from_rate_summed(rate, sums, tau0_s)
}

/// [`phase_from_rate`] with the integration's first pass (the block sums
/// for the mean) already taken, e.g. while the record was read
/// ([`RateSums::update`]): the same points, bit for bit. The record may be
/// a vector or an [`F64Vec`] (`fogkit allan` reads into one, on huge pages).
///
/// # Examples
/// ```
/// use fogkit::allan::dev::{phase_from_rate, phase_from_rate_summed, RateSums};
/// let y: Vec<f64> = (0..10_000).map(|i| ((i * 7919) % 101) as f64).collect();
/// let mut read = Vec::new();
/// let mut sums = RateSums::new();
/// for chunk in y.chunks(3000) {
///     read.extend_from_slice(chunk);
///     sums.update(&read);
/// }
/// let p = phase_from_rate_summed(read, sums, 0.1).unwrap();
/// assert_eq!(p, phase_from_rate(y, 0.1).unwrap());
/// ```
pub fn phase_from_rate_summed(
    rate: impl Into<F64Vec>,
    sums: RateSums,
    tau0_s: f64,
) -> Result<FinitePhase<'static>, PhaseError> {
    let mut rate = rate.into();
    let n = rate.len();
    let plan = Integration::from_sums(sums.finish(&rate), n);
    if !plan.finite {
        if let Some(index) = first_non_finite(&rate) {
            return Err(PhaseError::NonFinite { index });
        }
    }
    rate.try_reserve_exact(1)
        .map_err(|_| PhaseError::NoMemory { len: n + 1 })?;
    rate.push(0.0);
    let mut every = decimated_buffer(n + 1)?;
    if !plan.write_in_place(tau0_s, &mut rate, &mut every) {
        return Err(overflow(&rate));
    }
    every.truncate(n / DECIMATED + 1);
    Ok(FinitePhase(Points::Owned(rate), Some(every)))
}

/// The first pass of the rate integration, the compensated sum of every
/// block of the record, taken block by block as the record grows (while it
/// is read, each block still in cache) or at once ([`RateSums::of`]).
#[derive(Debug, Clone, Default)]
pub struct RateSums {
    sums: Vec<(f64, f64)>,
}

impl RateSums {
    /// No block yet.
    pub fn new() -> Self {
        RateSums::default()
    }

    /// The sums of a whole record (parallel over blocks; the record is not
    /// to grow after).
    pub fn of(rate: &[f64]) -> Self {
        RateSums {
            sums: rate
                .par_chunks(INT_BLOCK)
                .map(|b| lane_neumaier(b, 0.0))
                .collect(),
        }
    }

    /// Takes the blocks that `rate` (the record so far: the same samples as
    /// at the last call, and more) has completed since the last call.
    pub fn update(&mut self, rate: &[f64]) {
        let full = rate.len() / INT_BLOCK;
        for k in self.sums.len()..full {
            self.sums.push(lane_neumaier(
                &rate[k * INT_BLOCK..(k + 1) * INT_BLOCK],
                0.0,
            ));
        }
    }

    /// Every block of the whole record `rate`, the last one short.
    fn finish(mut self, rate: &[f64]) -> Vec<(f64, f64)> {
        self.update(rate);
        let k = self.sums.len();
        if k * INT_BLOCK < rate.len() {
            self.sums.push(lane_neumaier(&rate[k * INT_BLOCK..], 0.0));
        }
        self.sums
    }
}

/// Room for the points that [`Integration::write`] keeps aside from a
/// phase of `len` points: x_0 and [`GROUP`] / [`DECIMATED`] for each group
/// of the integration, the last one's in full (truncated after).
fn decimated_buffer(len: usize) -> Result<Vec<f64>, PhaseError> {
    let groups = len.saturating_sub(1).div_ceil(GROUP);
    let n = 1 + groups * (GROUP / DECIMATED);
    bytemuck::allocation::try_zeroed_vec(n).map_err(|()| PhaseError::NoMemory { len: n })
}

/// Puts x_{8t} of one group of the integration (`out`: the points from
/// x_{1 + k·GROUP}, GROUP a multiple of 8) into `every` (from place
/// 1 + k·GROUP/8).
#[inline]
fn take_every_8th(out: &[f64], every: &mut [f64]) {
    for (e, &v) in every
        .iter_mut()
        .zip(out.iter().skip(DECIMATED - 1).step_by(DECIMATED))
    {
        *e = v;
    }
}

/// The error for a phase with a non-finite point (finite rates whose
/// integral overflows).
fn overflow(p: &[f64]) -> PhaseError {
    let i = p.iter().position(|v| !v.is_finite()).unwrap_or(0);
    PhaseError::Overflow {
        index: i.saturating_sub(1),
        value: p[i],
    }
}

/// Pass 1 of the rate integration (one read of the input): the mean and
/// every block's starting offset.
struct Integration {
    /// The mean rate ȳ.
    mean: f64,
    /// Σ over the earlier blocks of (y − ȳ), as compensated (hi, lo) pairs.
    offsets: Vec<(f64, f64)>,
    /// Every block sum is finite (so is every sample).
    finite: bool,
}

impl Integration {
    fn of(rate: &[f64]) -> Self {
        Integration::from_sums(RateSums::of(rate).sums, rate.len())
    }

    /// From the compensated raw sum of every block of n samples.
    fn from_sums(sums: Vec<(f64, f64)>, n: usize) -> Self {
        debug_assert_eq!(sums.len(), n.div_ceil(INT_BLOCK));
        let finite = sums.iter().all(|(s, c)| s.is_finite() && c.is_finite());
        let (mut s, mut c) = (0.0, 0.0);
        for &(bs, bc) in &sums {
            neumaier_add(&mut s, &mut c, bs);
            neumaier_add(&mut s, &mut c, bc);
        }
        let mean = if n == 0 { 0.0 } else { (s + c) / n as f64 };
        // len·ȳ is split exactly into product and rounding error
        let mut offsets = Vec::with_capacity(sums.len());
        let (mut s, mut c) = (0.0, 0.0);
        for (k, &(bs, bc)) in sums.iter().enumerate() {
            offsets.push((s, c));
            let len = (n - k * INT_BLOCK).min(INT_BLOCK) as f64;
            let p = len * mean;
            let p_err = len.mul_add(mean, -p);
            neumaier_add(&mut s, &mut c, bs);
            neumaier_add(&mut s, &mut c, bc);
            neumaier_add(&mut s, &mut c, -p);
            neumaier_add(&mut s, &mut c, -p_err);
        }
        Integration {
            mean,
            offsets,
            finite,
        }
    }

    /// Pass 2: x_{i+1} for every rate sample, into `x` (`rate.len() + 1`
    /// points, x_0 = 0 already), every block from its offset, [`STREAMS`]
    /// blocks in lock-step per task; and every 8th point into `every`
    /// where given ([`decimated_buffer`]). Whether every point is finite.
    fn write(&self, rate: &[f64], tau0_s: f64, x: &mut [f64], every: Option<&mut [f64]>) -> bool {
        let mean = self.mean;
        // each group's places in `every` (none where it is not given)
        let evs: Vec<&mut [f64]> = match every {
            Some(e) => e[1..].chunks_mut(GROUP / DECIMATED).collect(),
            None => std::iter::repeat_with(<&mut [f64]>::default)
                .take(rate.len().div_ceil(GROUP))
                .collect(),
        };
        x[1..]
            .par_chunks_mut(GROUP)
            .zip(rate.par_chunks(GROUP))
            .zip(self.offsets.par_chunks(STREAMS))
            .zip(evs)
            .map(|(((out, y), offs), ev)| {
                let finite = int_group(out, y, offs, mean, tau0_s);
                take_every_8th(out, ev);
                finite
            })
            .reduce(|| true, |a, b| a && b)
    }

    /// [`Integration::write`] in the rate's own buffer: `buf` holds the
    /// n rate samples and one more slot; on return it holds the n + 1
    /// phase points (and `every` every 8th, as `write`'s). Each block
    /// reads its first sample from a copy taken before, and every other
    /// one before writing over it.
    fn write_in_place(&self, tau0_s: f64, buf: &mut [f64], every: &mut [f64]) -> bool {
        let mean = self.mean;
        let n = buf.len() - 1;
        let firsts: Vec<f64> = (0..n).step_by(INT_BLOCK).map(|i| buf[i]).collect();
        buf[0] = 0.0;
        buf[1..]
            .par_chunks_mut(GROUP)
            .zip(firsts.par_chunks(STREAMS))
            .zip(self.offsets.par_chunks(STREAMS))
            .zip(every[1..].par_chunks_mut(GROUP / DECIMATED))
            .map(|(((io, first), offs), ev)| {
                let finite = int_group_in_place(io, first, offs, mean, tau0_s);
                take_every_8th(io, ev);
                finite
            })
            .reduce(|| true, |a, b| a && b)
    }
}

dispatched! {
/// One task of [`Integration::write`]: the phase of the blocks of `y`
/// (up to [`STREAMS`], from their offsets `offs`) into `out`; whether
/// every point is finite.
fn int_group<'a>(
    out: &'a mut [f64],
    y: &'a [f64],
    offs: &'a [(f64, f64)],
    mean: f64,
    tau0_s: f64,
) -> bool = int_group_lanes;
}

/// [`int_group`]: the samples of `y` moved into `out` as the in-place
/// form holds them (each block's first aside, every other one a slot
/// early; the group is then in cache), and converted there.
#[inline(always)]
fn int_group_lanes(
    out: &mut [f64],
    y: &[f64],
    offs: &[(f64, f64)],
    mean: f64,
    tau0_s: f64,
) -> bool {
    let mut first = [0.0f64; STREAMS];
    for (f, b) in first.iter_mut().zip(y.chunks(INT_BLOCK)) {
        *f = b[0];
    }
    let n = y.len();
    out[..n - 1].copy_from_slice(&y[1..]);
    int_group_in_place_lanes(out, &first[..offs.len()], offs, mean, tau0_s)
}

dispatched! {
/// One task of [`Integration::write_in_place`]: `io` holds rate samples
/// (each block's first in `first`) and gets their phase.
fn int_group_in_place<'a>(
    io: &'a mut [f64],
    first: &'a [f64],
    offs: &'a [(f64, f64)],
    mean: f64,
    tau0_s: f64,
) -> bool = int_group_in_place_lanes;
}

/// [`int_group_in_place`]'s loops.
#[inline(always)]
fn int_group_in_place_lanes(
    io: &mut [f64],
    first: &[f64],
    offs: &[(f64, f64)],
    mean: f64,
    tau0_s: f64,
) -> bool {
    if io.len() == GROUP {
        let (o01, o23) = io.split_at_mut(2 * INT_BLOCK);
        let (o0, o1) = o01.split_at_mut(INT_BLOCK);
        let (o2, o3) = o23.split_at_mut(INT_BLOCK);
        let mut s = [offs[0].0, offs[1].0, offs[2].0, offs[3].0];
        let mut c = [offs[0].1, offs[1].1, offs[2].1, offs[3].1];
        let mut y = [first[0], first[1], first[2], first[3]];
        for i in 0..INT_BLOCK {
            let next = [o0[i], o1[i], o2[i], o3[i]];
            o0[i] = int_step(&mut s[0], &mut c[0], y[0], mean, tau0_s);
            o1[i] = int_step(&mut s[1], &mut c[1], y[1], mean, tau0_s);
            o2[i] = int_step(&mut s[2], &mut c[2], y[2], mean, tau0_s);
            o3[i] = int_step(&mut s[3], &mut c[3], y[3], mean, tau0_s);
            y = next;
        }
    } else {
        for ((ob, &y0), &(s0, c0)) in io.chunks_mut(INT_BLOCK).zip(first).zip(offs) {
            let (mut s, mut c) = (s0, c0);
            let mut y = y0;
            for o in ob.iter_mut() {
                let next = *o;
                *o = int_step(&mut s, &mut c, y, mean, tau0_s);
                y = next;
            }
        }
    }
    !lane_sum_map(io, |v| v * 0.0).is_nan()
}

/// Blocks of the rate integration that one task does in lock-step.
const GROUP: usize = STREAMS * INT_BLOCK;

/// One step of the compensated integration: (s, c) += v − ȳ, the phase
/// point (s + c)·τ0. The correction is TwoSum's exact error
/// ([`two_sum_err`]), the number of [`neumaier_add`]'s branch; the points
/// are the same even where the sum overflows (from there on s + c is NaN
/// either way).
#[inline(always)]
fn int_step(s: &mut f64, c: &mut f64, v: f64, mean: f64, tau0_s: f64) -> f64 {
    let y = v - mean;
    let t = *s + y;
    *c += two_sum_err(*s, y, t);
    *s = t;
    (*s + *c) * tau0_s
}

/// A deviation curve from rate or angle samples taken every `tau0_s`
/// seconds, at the averaging factors `ms` (any order; each 1 ≤ m ≤
/// [`max_factor`]). Returns one [`DevPoint`] per factor, in the order
/// given.
///
/// Rate input is integrated with [`rate_to_phase`]; angle input is used as
/// phase directly. Errors: a non-finite sample or sample period, a record
/// too short for the deviation, a factor out of range.
///
/// # Examples
///
/// ```
/// use fogkit::allan::{deviation, DataKind, DevKind};
/// // NIST SP 1065 Table 30: the nine NBS frequency values.
/// let y = [892.0, 809.0, 823.0, 798.0, 671.0, 644.0, 883.0, 903.0, 677.0];
/// let c = deviation(DevKind::Oadev, &y, DataKind::Rate, 1.0, &[1, 2]).unwrap();
/// assert!((c[0].dev - 91.22945).abs() < 1e-5);
/// assert!((c[1].dev - 85.95287).abs() < 1e-5);
/// assert_eq!((c[1].m, c[1].n), (2, 6));
/// ```
pub fn deviation(
    kind: DevKind,
    data: &[f64],
    data_kind: DataKind,
    tau0_s: f64,
    ms: &[usize],
) -> Result<Vec<DevPoint>, AllanError> {
    check_period(tau0_s)?;
    check_record(kind, data.len(), data_kind)?;
    match data_kind {
        DataKind::Angle => {
            check_factors(kind, data.len(), ms)?;
            check_finite(data)?;
            Ok(from_phase(kind, data, tau0_s, ms))
        }
        DataKind::Rate => {
            check_factors(kind, data.len() + 1, ms)?;
            let x = rate_to_phase(data, tau0_s);
            // A non-finite sample makes every later phase value (and so the
            // last) non-finite; only then look for it.
            if !x[x.len() - 1].is_finite() {
                check_finite(data)?;
                check_finite(&x).map_err(|e| match e {
                    AllanError::NonFinite { index, .. } => {
                        let i = index.saturating_sub(1);
                        AllanError::NonFinite {
                            index: i,
                            value: data[i],
                        }
                    }
                    other => other,
                })?;
            }
            Ok(from_phase(kind, &x, tau0_s, ms))
        }
    }
}

/// [`deviation`] at the factors of a tau grid ([`TauGrid::factors`]).
///
/// # Examples
///
/// ```
/// use fogkit::allan::{deviation_on_grid, DataKind, DevKind, TauGrid};
/// let y: Vec<f64> = (0..64).map(|i| ((i * 7919) % 13) as f64).collect();
/// let c = deviation_on_grid(DevKind::Mdev, &y, DataKind::Rate, 0.1, &TauGrid::Octave).unwrap();
/// let ms: Vec<usize> = c.iter().map(|p| p.m).collect();
/// assert_eq!(ms, vec![1, 2, 4, 8, 16]);
/// assert!((c[2].tau - 0.4).abs() < 1e-12);
/// ```
pub fn deviation_on_grid(
    kind: DevKind,
    data: &[f64],
    data_kind: DataKind,
    tau0_s: f64,
    grid: &TauGrid,
) -> Result<Vec<DevPoint>, AllanError> {
    let ms = grid.factors(kind, data.len(), data_kind, tau0_s)?;
    deviation(kind, data, data_kind, tau0_s, &ms)
}

/// The phase-input core: a deviation of phase (integrated angle) samples
/// `phase` taken every `tau0_s` seconds, at the factors `ms`. Equivalent to
/// [`deviation`] with [`DataKind::Angle`]; call it directly to compute
/// several deviations from one [`rate_to_phase`] integration.
///
/// # Examples
///
/// ```
/// use fogkit::allan::{deviation_phase, DevKind};
/// // NIST SP 1065 Table 30 as phase: the NBS data integrated.
/// let x = [0.0, 103.11111, 123.22222, 157.33333, 166.44444, 48.55555,
///          -96.33333, -2.22222, 111.88889, 0.0];
/// let c = deviation_phase(DevKind::Mdev, &x, 1.0, &[2]).unwrap();
/// assert!((c[0].dev - 74.78849).abs() < 1e-4);
/// ```
pub fn deviation_phase(
    kind: DevKind,
    phase: &[f64],
    tau0_s: f64,
    ms: &[usize],
) -> Result<Vec<DevPoint>, AllanError> {
    deviation(kind, phase, DataKind::Angle, tau0_s, ms)
}

/// [`deviation_phase`] on phase already checked finite ([`FinitePhase`]):
/// the same points, without the scan of the record for non-finite values.
///
/// # Examples
///
/// ```
/// use fogkit::allan::dev::{checked_phase, deviation_finite};
/// use fogkit::allan::{deviation, DataKind, DevKind};
/// let y = [892.0, 809.0, 823.0, 798.0, 671.0, 644.0, 883.0, 903.0, 677.0];
/// let x = checked_phase(&y, DataKind::Rate, 1.0).unwrap();
/// assert_eq!(
///     deviation_finite(DevKind::Oadev, &x, 1.0, &[1, 2]).unwrap(),
///     deviation(DevKind::Oadev, &y, DataKind::Rate, 1.0, &[1, 2]).unwrap()
/// );
/// ```
pub fn deviation_finite(
    kind: DevKind,
    phase: &FinitePhase<'_>,
    tau0_s: f64,
    ms: &[usize],
) -> Result<Vec<DevPoint>, AllanError> {
    check_args(kind, phase.len(), tau0_s, ms)?;
    Ok(from_phase(kind, phase, tau0_s, ms))
}

/// The checks of [`deviation_finite`] (of [`deviation`] on angle data but
/// the scan for non-finite points), in its order.
pub(crate) fn check_args(
    kind: DevKind,
    n_phase: usize,
    tau0_s: f64,
    ms: &[usize],
) -> Result<(), AllanError> {
    check_period(tau0_s)?;
    check_record(kind, n_phase, DataKind::Angle)?;
    check_factors(kind, n_phase, ms)
}

fn check_period(tau0_s: f64) -> Result<(), AllanError> {
    if tau0_s.is_finite() && tau0_s > 0.0 {
        Ok(())
    } else {
        Err(AllanError::InvalidSamplePeriod(tau0_s))
    }
}

pub(crate) fn check_finite(data: &[f64]) -> Result<(), AllanError> {
    // 0·v is NaN exactly for NaN and ±inf; the sum vectorises.
    let bad = data
        .par_chunks(BLOCK)
        .enumerate()
        .filter(|(_, c)| lane_sum_map(c, |v| v * 0.0).is_nan())
        .map(|(k, _)| k)
        .min();
    if let Some(k) = bad {
        let start = k * BLOCK;
        if let Some(off) = data[start..].iter().position(|v| !v.is_finite()) {
            return Err(AllanError::NonFinite {
                index: start + off,
                value: data[start + off],
            });
        }
    }
    Ok(())
}

fn check_factors(kind: DevKind, n_phase: usize, ms: &[usize]) -> Result<(), AllanError> {
    let max_m = max_factor(kind, n_phase);
    match ms.iter().find(|&&m| m == 0 || m > max_m) {
        Some(&m) => Err(AllanError::FactorOutOfRange {
            m,
            kind,
            n_phase,
            max_m,
        }),
        None => Ok(()),
    }
}

/// All checks done: the curve from phase.
fn from_phase(kind: DevKind, x: &[f64], tau0: f64, ms: &[usize]) -> Vec<DevPoint> {
    let n_phase = x.len();
    // The sweeps want distinct factors in ascending order.
    let mut uniq: Vec<usize> = ms.to_vec();
    uniq.sort_unstable();
    uniq.dedup();
    let sums_u: Vec<f64> = match kind {
        DevKind::Adev => uniq.par_iter().map(|&m| strided_sum(x, m, 2)).collect(),
        DevKind::Hdev => uniq.par_iter().map(|&m| strided_sum(x, m, 3)).collect(),
        DevKind::Oadev => overlapping_sums(x, &uniq, 2),
        DevKind::Ohdev => overlapping_sums(x, &uniq, 3),
        DevKind::Mdev | DevKind::Tdev => modified_sums(x, &uniq),
        DevKind::Totdev => total_sums(x, &uniq),
    };
    let sums = ms
        .iter()
        .map(|m| sums_u[uniq.binary_search(m).unwrap_or(0)]);
    ms.iter()
        .zip(sums)
        .map(|(&m, s)| {
            let n = n_terms(kind, n_phase, m);
            let tau = m as f64 * tau0;
            let nf = n as f64;
            let dev = match kind {
                DevKind::Adev | DevKind::Oadev | DevKind::Totdev => (s / (2.0 * nf)).sqrt() / tau,
                DevKind::Hdev | DevKind::Ohdev => (s / (6.0 * nf)).sqrt() / tau,
                DevKind::Mdev => (s / (2.0 * nf)).sqrt() / (m as f64 * tau),
                DevKind::Tdev => tau * ((s / (2.0 * nf)).sqrt() / (m as f64 * tau)) / 3f64.sqrt(),
            };
            DevPoint { tau, m, n, dev }
        })
        .collect()
}

// ---------------------------------------------------------------- kernels

/// Neumaier's compensated addition: (s, c) += v.
#[inline(always)]
fn neumaier_add(s: &mut f64, c: &mut f64, v: f64) {
    let t = *s + v;
    if s.abs() >= v.abs() {
        *c += (*s - t) + v;
    } else {
        *c += (v - t) + *s;
    }
    *s = t;
}

/// Compensated sum of a sequence (block totals).
fn compensated(vals: impl IntoIterator<Item = f64>) -> f64 {
    let (mut s, mut c) = (0.0, 0.0);
    for v in vals {
        neumaier_add(&mut s, &mut c, v);
    }
    s + c
}

/// Pairwise total of the lanes.
///
/// The lanes pass through `black_box` first. Without it LLVM plans the
/// loop that fills them for this pairing: it kept them in 2-lane
/// registers and shuffled every product into place, 6 shuffles per 8
/// terms (`sumsq_d2` on AVX2, seen in perf annotate). The same operations
/// on each lane, so the same bits; only the registers change.
#[inline(always)]
fn fold_lanes(acc: [f64; LANES]) -> f64 {
    let acc = std::hint::black_box(acc);
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
}

/// Pairwise total of the [`SWEEP_LANES`] lanes (through `black_box`, as
/// [`fold_lanes`]): ((l₀ + l₁) + (l₂ + l₃)) + …, each level adding
/// neighbours.
#[inline(always)]
fn fold_sweep_lanes(acc: [f64; SWEEP_LANES]) -> f64 {
    let mut a = std::hint::black_box(acc);
    let mut w = SWEEP_LANES;
    while w > 1 {
        w /= 2;
        for l in 0..w {
            a[l] = a[2 * l] + a[2 * l + 1];
        }
    }
    a[0]
}

/// Lane-wise Σ f(v_i) (vectorises).
#[inline(always)]
fn lane_sum_map(v: &[f64], f: impl Fn(f64) -> f64) -> f64 {
    let mut acc = [0.0f64; LANES];
    let mut it = v.chunks_exact(LANES);
    for c in it.by_ref() {
        for l in 0..LANES {
            acc[l] += f(c[l]);
        }
    }
    let mut tail = 0.0;
    for &a in it.remainder() {
        tail += f(a);
    }
    fold_lanes(acc) + tail
}

dispatched! { wide:
/// Σ_{i=b}^{e−1} ((x_{i+2m} − x_{i+m}) − (x_{i+m} − x_i))².
fn sumsq_d2<'a>(x: &'a [f64], m: usize, b: usize, e: usize) -> f64 = sumsq_d2_lanes;
}

/// [`sumsq_d2`]'s loop.
#[inline(always)]
fn sumsq_d2_lanes(x: &[f64], m: usize, b: usize, e: usize) -> f64 {
    let len = e - b;
    let x0 = &x[b..b + len];
    let x1 = &x[b + m..b + m + len];
    let x2 = &x[b + 2 * m..b + 2 * m + len];
    let mut acc = [0.0f64; SWEEP_LANES];
    let mut i0 = x0.chunks_exact(SWEEP_LANES);
    let mut i1 = x1.chunks_exact(SWEEP_LANES);
    let mut i2 = x2.chunks_exact(SWEEP_LANES);
    for ((a, p), q) in i0.by_ref().zip(i1.by_ref()).zip(i2.by_ref()) {
        for l in 0..SWEEP_LANES {
            let t = (q[l] - p[l]) - (p[l] - a[l]);
            acc[l] += t * t;
        }
    }
    let mut tail = 0.0;
    for ((a, p), q) in i0
        .remainder()
        .iter()
        .zip(i1.remainder())
        .zip(i2.remainder())
    {
        let t = (q - p) - (p - a);
        tail += t * t;
    }
    fold_sweep_lanes(acc) + tail
}

/// Third difference (x_{i+3m} − x_{i+2m}) − 2(x_{i+2m} − x_{i+m}) + (x_{i+m} − x_i).
#[inline(always)]
fn d3(a: f64, p: f64, q: f64, r: f64) -> f64 {
    ((r - q) - 2.0 * (q - p)) + (p - a)
}

dispatched! { wide:
/// Σ_{i=b}^{e−1} (third difference at i)².
fn sumsq_d3<'a>(x: &'a [f64], m: usize, b: usize, e: usize) -> f64 = sumsq_d3_lanes;
}

/// [`sumsq_d3`]'s loop.
#[inline(always)]
fn sumsq_d3_lanes(x: &[f64], m: usize, b: usize, e: usize) -> f64 {
    let len = e - b;
    let x0 = &x[b..b + len];
    let x1 = &x[b + m..b + m + len];
    let x2 = &x[b + 2 * m..b + 2 * m + len];
    let x3 = &x[b + 3 * m..b + 3 * m + len];
    let mut acc = [0.0f64; SWEEP_LANES];
    let mut i0 = x0.chunks_exact(SWEEP_LANES);
    let mut i1 = x1.chunks_exact(SWEEP_LANES);
    let mut i2 = x2.chunks_exact(SWEEP_LANES);
    let mut i3 = x3.chunks_exact(SWEEP_LANES);
    for (((a, p), q), r) in i0
        .by_ref()
        .zip(i1.by_ref())
        .zip(i2.by_ref())
        .zip(i3.by_ref())
    {
        for l in 0..SWEEP_LANES {
            let t = d3(a[l], p[l], q[l], r[l]);
            acc[l] += t * t;
        }
    }
    let mut tail = 0.0;
    for (((a, p), q), r) in i0
        .remainder()
        .iter()
        .zip(i1.remainder())
        .zip(i2.remainder())
        .zip(i3.remainder())
    {
        let t = d3(*a, *p, *q, *r);
        tail += t * t;
    }
    fold_sweep_lanes(acc) + tail
}

dispatched! {
/// Lane-wise compensated sum of v_i − mean, as (sum, compensation): the
/// Neumaier sums of [`lane_neumaier_branchy`], bit for bit, faster. Each
/// lane's correction is the exact rounding error of its addition, which
/// Knuth's branch-free TwoSum finds as Neumaier's branch does (the error
/// is a representable number, and both compute it exactly when nothing
/// overflows); where something does overflow (a sum that is not finite),
/// the branchy form is taken, so even its infinities and NaNs are the same.
fn lane_neumaier<'a>(v: &'a [f64], mean: f64) -> (f64, f64) = lane_neumaier_lanes;
}

/// [`lane_neumaier`]'s loops.
#[inline(always)]
fn lane_neumaier_lanes(v: &[f64], mean: f64) -> (f64, f64) {
    let mut s = [0.0f64; LANES];
    let mut c = [0.0f64; LANES];
    let mut it = v.chunks_exact(LANES);
    for ch in it.by_ref() {
        for l in 0..LANES {
            let y = ch[l] - mean;
            let t = s[l] + y;
            c[l] += two_sum_err(s[l], y, t);
            s[l] = t;
        }
    }
    if !s.iter().chain(&c).all(|v| v.is_finite()) {
        return lane_neumaier_branchy(v, mean);
    }
    lane_total(s, c, it.remainder(), mean)
}

/// The lanes' total and the tail of [`lane_neumaier`] (compensated).
#[inline(always)]
fn lane_total(s: [f64; LANES], c: [f64; LANES], tail: &[f64], mean: f64) -> (f64, f64) {
    let (mut ss, mut cc) = (0.0, 0.0);
    for l in 0..LANES {
        neumaier_add(&mut ss, &mut cc, s[l]);
        cc += c[l];
    }
    for &y in tail {
        neumaier_add(&mut ss, &mut cc, y - mean);
    }
    (ss, cc)
}

/// [`lane_neumaier`] as Neumaier wrote it (the larger magnitude first).
fn lane_neumaier_branchy(v: &[f64], mean: f64) -> (f64, f64) {
    let mut s = [0.0f64; LANES];
    let mut c = [0.0f64; LANES];
    let mut it = v.chunks_exact(LANES);
    for ch in it.by_ref() {
        for l in 0..LANES {
            let y = ch[l] - mean;
            let t = s[l] + y;
            let keep = s[l].abs() >= y.abs();
            let big = if keep { s[l] } else { y };
            let small = if keep { y } else { s[l] };
            c[l] += (big - t) + small;
            s[l] = t;
        }
    }
    lane_total(s, c, it.remainder(), mean)
}

/// Length of the parallel super-blocks of a sweep over `n` terms, at most
/// `max` (a multiple of [`SUB`]; fixed by `n`, so results do not depend on
/// the number of threads).
fn super_len(n: usize, max: usize) -> usize {
    (n / 16).next_power_of_two().clamp(8 * SUB, max)
}

/// For every factor m: Σ over its N − order·m terms of the squared second
/// (order 2, oadev) or third (order 3, ohdev) difference at lag m.
fn overlapping_sums(x: &[f64], ms: &[usize], order: usize) -> Vec<f64> {
    let ns: Vec<usize> = ms
        .iter()
        .map(|&m| x.len().saturating_sub(order * m))
        .collect();
    sweep_sums(x, ms, &ns, order)
}

/// Chunk length of the chained sweep.
const CHAIN_CHUNK: usize = 256;
/// Phase values of one chain (kept in cache while its terms are summed).
#[cfg(not(test))]
const CHAIN_POINTS: usize = 1 << 17;
/// Small in unit tests, so that short records take the chained path.
#[cfg(test)]
const CHAIN_POINTS: usize = 1 << 12;

/// Σ of the squared differences of every factor k over its terms i < ns[k].
///
/// Factors that are multiples of a stride s (all long octave lags) are
/// summed along chains: chain c holds the chunks [c·L + j·s, c·L + j·s + L)
/// for j = 0, 1, …, and a term at i uses x_i, x_{i+m}, x_{i+2m} (x_{i+3m}),
/// all on the chain of i. A chain fits in cache, so the phase is read from
/// memory once for all of these lags rather than once per lag. The other
/// factors go through [`sweep_plain`].
fn sweep_sums(x: &[f64], ms: &[usize], ns: &[usize], order: usize) -> Vec<f64> {
    let n_max = ns.iter().copied().max().unwrap_or(0);
    if n_max == 0 {
        return vec![0.0; ms.len()];
    }
    // Stride: a chain has at most CHAIN_POINTS phase values.
    let stride = (n_max.div_ceil(CHAIN_POINTS / CHAIN_CHUNK) + 1).next_power_of_two();
    if stride < 16 * CHAIN_CHUNK {
        return sweep_plain(x, ms, ns, order);
    }
    let chained: Vec<bool> = ms.iter().map(|&m| m % stride == 0).collect();
    let plain_ns: Vec<usize> = ns
        .iter()
        .zip(&chained)
        .map(|(&n, &c)| if c { 0 } else { n })
        .collect();
    let (plain, chain) = rayon::join(
        || sweep_plain(x, ms, &plain_ns, order),
        || {
            let idx: Vec<usize> = (0..ms.len()).filter(|&k| chained[k]).collect();
            let parts: Vec<Vec<(f64, f64)>> = (0..stride / CHAIN_CHUNK)
                .into_par_iter()
                .map(|c| {
                    let mut acc = vec![(0.0, 0.0); idx.len()];
                    let mut b = c * CHAIN_CHUNK;
                    while b < n_max {
                        for (a, &k) in acc.iter_mut().zip(&idx) {
                            let e = (b + CHAIN_CHUNK).min(ns[k]);
                            if b >= e {
                                continue;
                            }
                            let v = if order == 2 {
                                sumsq_d2(x, ms[k], b, e)
                            } else {
                                sumsq_d3(x, ms[k], b, e)
                            };
                            neumaier_add(&mut a.0, &mut a.1, v);
                        }
                        b += stride;
                    }
                    acc
                })
                .collect();
            let mut out = vec![0.0; ms.len()];
            for (j, &k) in idx.iter().enumerate() {
                out[k] = compensated(parts.iter().flat_map(|p| [p[j].0, p[j].1]));
            }
            out
        },
    );
    plain
        .iter()
        .zip(&chain)
        .zip(&chained)
        .map(|((&p, &c), &is_chained)| if is_chained { c } else { p })
        .collect()
}

/// One sweep over the term index: factor k sums its terms i < ns[k]. Each
/// parallel super-block advances every factor over one [`SUB`] block before
/// the next, so the phase near i stays in cache for the short lags.
fn sweep_plain(x: &[f64], ms: &[usize], ns: &[usize], order: usize) -> Vec<f64> {
    let n_max = ns.iter().copied().max().unwrap_or(0);
    if n_max == 0 {
        return vec![0.0; ms.len()];
    }
    let sl = super_len(n_max, 1 << 18);
    let parts: Vec<Vec<(f64, f64)>> = (0..n_max.div_ceil(sl))
        .into_par_iter()
        .map(|t| {
            let b0 = t * sl;
            let b1 = (b0 + sl).min(n_max);
            let mut acc = vec![(0.0, 0.0); ms.len()];
            let mut b = b0;
            while b < b1 {
                let e = (b + SUB).min(b1);
                for (k, (&m, &n)) in ms.iter().zip(ns).enumerate() {
                    let ek = e.min(n);
                    if b >= ek {
                        continue;
                    }
                    let v = if order == 2 {
                        sumsq_d2(x, m, b, ek)
                    } else {
                        sumsq_d3(x, m, b, ek)
                    };
                    let (s, c) = &mut acc[k];
                    neumaier_add(s, c, v);
                }
                b = e;
            }
            acc
        })
        .collect();
    (0..ms.len())
        .map(|k| compensated(parts.iter().flat_map(|p| [p[k].0, p[k].1])))
        .collect()
}

/// Non-overlapping sum: terms at i = 0, m, 2m, … (adev order 2, hdev 3).
fn strided_sum(x: &[f64], m: usize, order: usize) -> f64 {
    let n_idx = (x.len() - 1) / m; // last usable multiple of m
    let n = n_idx.saturating_sub(order - 1);
    let nblocks = n.div_ceil(BLOCK);
    let parts: Vec<f64> = (0..nblocks)
        .into_par_iter()
        .map(|k| {
            let jb = k * BLOCK;
            let je = (jb + BLOCK).min(n);
            let mut acc = [0.0f64; 4];
            for (c, j) in (jb..je).enumerate() {
                let i = j * m;
                let t = if order == 2 {
                    (x[i + 2 * m] - x[i + m]) - (x[i + m] - x[i])
                } else {
                    d3(x[i], x[i + m], x[i + 2 * m], x[i + 3 * m])
                };
                acc[c & 3] += t * t;
            }
            (acc[0] + acc[2]) + (acc[1] + acc[3])
        })
        .collect();
    compensated(parts)
}

/// mdev: for every factor m, Σ_{j=0}^{n−1} S_j² with
/// S_j = Σ_{i=j}^{j+m−1} d2_i and n = N − 3m + 1.
///
/// S is carried along with S_{j+1} = S_j + h_j (h the third difference) and
/// restarted exactly at every super-block: for short lags as the direct sum
/// of m second differences, for long ones as A_{b+2m} − 2A_{b+m} + A_b with
/// the window sums A_j = Σ_{i=j}^{j+m−1} x_i taken from compensated block
/// sums of the phase (O(m/4096 + 4096) work instead of O(m)).
fn modified_sums(x: &[f64], ms: &[usize]) -> Vec<f64> {
    let ns: Vec<usize> = ms
        .iter()
        .map(|&m| (x.len() + 1).saturating_sub(3 * m))
        .collect();
    let n_max = ns.iter().copied().max().unwrap_or(0);
    if n_max == 0 {
        return vec![0.0; ms.len()];
    }
    let sl = super_len(n_max, 1 << 20);
    let is_long = |k: usize| ms[k] > 2 * PSUM_BLOCK;
    let bsums: Vec<(f64, f64)> = if (0..ms.len()).any(is_long) {
        x.par_chunks(PSUM_BLOCK)
            .map(|b| lane_neumaier(b, 0.0))
            .collect()
    } else {
        Vec::new()
    };
    let start = |k: usize, b0: usize| -> f64 {
        let m = ms[k];
        if is_long(k) {
            let mut acc = (0.0, 0.0);
            add_window(x, &bsums, b0 + 2 * m, m, 1.0, &mut acc);
            add_window(x, &bsums, b0 + m, m, -2.0, &mut acc);
            add_window(x, &bsums, b0, m, 1.0, &mut acc);
            acc.0 + acc.1
        } else {
            inner_sum(x, m, b0)
        }
    };
    let parts: Vec<Vec<(f64, f64)>> = (0..n_max.div_ceil(sl))
        .into_par_iter()
        .map(|t| {
            let b0 = t * sl;
            let b1 = (b0 + sl).min(n_max);
            let active: Vec<usize> = (0..ms.len()).filter(|&k| ns[k] > b0).collect();
            let mut s: Vec<f64> = active.iter().map(|&k| start(k, b0)).collect();
            let mut acc = vec![(0.0, 0.0); ms.len()];
            let mut hbuf = vec![0.0f64; SCAN_STREAMS * SUB];
            let mut b = b0;
            while b < b1 {
                let e = (b + SUB).min(b1);
                for (grp, sg) in active.chunks(SCAN_STREAMS).zip(s.chunks_mut(SCAN_STREAMS)) {
                    scan_group(x, ms, &ns, grp, sg, &mut acc, &mut hbuf, b, e);
                }
                b = e;
            }
            acc
        })
        .collect();
    (0..ms.len())
        .map(|k| compensated(parts.iter().flat_map(|p| [p[k].0, p[k].1])))
        .collect()
}

dispatched! {
/// Advances up to [`SCAN_STREAMS`] mdev factors `grp` over the terms j in
/// [b, e): acc += S_j², S_{j+1} = S_j + h_j, in lock-step while all of them
/// have terms left.
fn scan_group<'a>(
    x: &'a [f64],
    ms: &'a [usize],
    ns: &'a [usize],
    grp: &'a [usize],
    s: &'a mut [f64],
    acc: &'a mut [(f64, f64)],
    hbuf: &'a mut [f64],
    b: usize,
    e: usize,
) -> () = scan_group_lanes;
}

/// [`scan_group`]'s loops.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn scan_group_lanes(
    x: &[f64],
    ms: &[usize],
    ns: &[usize],
    grp: &[usize],
    s: &mut [f64],
    acc: &mut [(f64, f64)],
    hbuf: &mut [f64],
    b: usize,
    e: usize,
) {
    // j < n − 1 for every factor: both the square and the update apply.
    let common = grp
        .iter()
        .map(|&q| e.min(ns[q].saturating_sub(1)))
        .min()
        .unwrap_or(b)
        .saturating_sub(b);
    let mut a = [0.0f64; SCAN_STREAMS];
    let mut start = b;
    if common > 0 {
        for q in 0..SCAN_STREAMS {
            let h = &mut hbuf[q * SUB..q * SUB + common];
            match grp.get(q) {
                Some(&k) => fill_d3(x, ms[k], b, h),
                None => h.fill(0.0),
            }
        }
        let hs: [&[f64]; SCAN_STREAMS] = std::array::from_fn(|q| &hbuf[q * SUB..q * SUB + common]);
        let mut sv = [0.0f64; SCAN_STREAMS];
        sv[..grp.len()].copy_from_slice(&s[..grp.len()]);
        // (i indexes every stream's h at once: lanes, not an iterator)
        #[allow(clippy::needless_range_loop)]
        for i in 0..common {
            for q in 0..SCAN_STREAMS {
                a[q] += sv[q] * sv[q];
            }
            for q in 0..SCAN_STREAMS {
                sv[q] += hs[q][i];
            }
        }
        s[..grp.len()].copy_from_slice(&sv[..grp.len()]);
        start = b + common;
    }
    for (qi, &k) in grp.iter().enumerate() {
        let (m, n) = (ms[k], ns[k]);
        let end = e.min(n);
        let (mut sq, mut aq) = (s[qi], a[qi]);
        for j in start..end {
            aq += sq * sq;
            if j + 1 < n {
                sq += d3(x[j], x[j + m], x[j + 2 * m], x[j + 3 * m]);
            }
        }
        s[qi] = sq;
        let (s_k, c_k) = &mut acc[k];
        neumaier_add(s_k, c_k, aq);
    }
}

/// Block of the phase sums that restart the long mdev inner sums.
const PSUM_BLOCK: usize = 4096;

/// (s, c) += w · Σ_{i=j}^{j+m−1} x_i, compensated, from the block sums
/// `bsums` of [`PSUM_BLOCK`] phase values (w = 1 or −2, exact scalings).
fn add_window(x: &[f64], bsums: &[(f64, f64)], j: usize, m: usize, w: f64, acc: &mut (f64, f64)) {
    let end = j + m;
    let k0 = j.div_ceil(PSUM_BLOCK);
    let k1 = end / PSUM_BLOCK;
    let mut add = |(hi, lo): (f64, f64)| {
        neumaier_add(&mut acc.0, &mut acc.1, w * hi);
        neumaier_add(&mut acc.0, &mut acc.1, w * lo);
    };
    if k0 >= k1 {
        add(lane_neumaier(&x[j..end], 0.0));
    } else {
        add(lane_neumaier(&x[j..k0 * PSUM_BLOCK], 0.0));
        for &b in &bsums[k0..k1] {
            add(b);
        }
        add(lane_neumaier(&x[k1 * PSUM_BLOCK..end], 0.0));
    }
}

/// S_b = Σ_{i=b}^{b+m−1} ((x_{i+2m} − x_{i+m}) − (x_{i+m} − x_i)).
#[inline(always)]
fn inner_sum(x: &[f64], m: usize, b: usize) -> f64 {
    let x0 = &x[b..b + m];
    let x1 = &x[b + m..b + 2 * m];
    let x2 = &x[b + 2 * m..b + 3 * m];
    let mut acc = [0.0f64; LANES];
    let mut i0 = x0.chunks_exact(LANES);
    let mut i1 = x1.chunks_exact(LANES);
    let mut i2 = x2.chunks_exact(LANES);
    for ((a, p), q) in i0.by_ref().zip(i1.by_ref()).zip(i2.by_ref()) {
        for l in 0..LANES {
            acc[l] += (q[l] - p[l]) - (p[l] - a[l]);
        }
    }
    let mut tail = 0.0;
    for ((a, p), q) in i0
        .remainder()
        .iter()
        .zip(i1.remainder())
        .zip(i2.remainder())
    {
        tail += (q - p) - (p - a);
    }
    fold_lanes(acc) + tail
}

/// h_j for j in [b, b + out.len()).
#[inline(always)]
fn fill_d3(x: &[f64], m: usize, b: usize, out: &mut [f64]) {
    let len = out.len();
    let x0 = &x[b..b + len];
    let x1 = &x[b + m..b + m + len];
    let x2 = &x[b + 2 * m..b + 2 * m + len];
    let x3 = &x[b + 3 * m..b + 3 * m + len];
    for ((((o, a), p), q), r) in out.iter_mut().zip(x0).zip(x1).zip(x2).zip(x3) {
        *o = d3(*a, *p, *q, *r);
    }
}

/// totdev: Σ_{i=1}^{N−2} (x*_{i−m} − 2x_i + x*_{i+m})² on the reflected
/// series, for every factor: the interior i in [m, N−1−m] holds the oadev
/// terms (one sweep for all factors), the rest reaches into the reflection.
fn total_sums(x: &[f64], ms: &[usize]) -> Vec<f64> {
    let last = x.len() - 1;
    let ns: Vec<usize> = ms
        .iter()
        .map(|&m| if 2 * m <= last { x.len() - 2 * m } else { 0 })
        .collect();
    let (interior, edges) = rayon::join(
        || sweep_sums(x, ms, &ns, 2),
        || {
            ms.par_iter()
                .map(|&m| total_edges(x, m))
                .collect::<Vec<f64>>()
        },
    );
    interior
        .iter()
        .zip(edges)
        .map(|(&a, b)| compensated([a, b]))
        .collect()
}

/// The totdev terms with i in [1, L−1] outside [m, L−m] (L = N − 1), where
/// x*_{i−m} = 2x_0 − x_{m−i} or x*_{i+m} = 2x_L − x_{2L−i−m}.
fn total_edges(x: &[f64], m: usize) -> f64 {
    let last = x.len() - 1;
    if last < 2 {
        return 0.0;
    }
    // up reflects for i ≥ L − m + 1, down reflects for i < m.
    let p_up = (last + 1).saturating_sub(m).clamp(1, last);
    let p_down = m.clamp(1, last);
    let mut cuts = [1, p_up, p_down, last];
    cuts.sort_unstable();
    // Pieces outside the interior, cut into parallel chunks.
    const CHUNK: usize = 1 << 15;
    let mut chunks: Vec<(usize, usize, bool, bool)> = Vec::new();
    for w in cuts.windows(2) {
        let (lo, hi) = (w[0], w[1]);
        let up_reflect = lo >= p_up;
        let down_reflect = lo < p_down;
        if lo >= hi || (!up_reflect && !down_reflect) {
            continue; // empty, or interior (done by the sweep)
        }
        let mut c = lo;
        while c < hi {
            let e = (c + CHUNK).min(hi);
            chunks.push((c, e, up_reflect, down_reflect));
            c = e;
        }
    }
    let parts: Vec<f64> = chunks
        .par_iter()
        .map(|&(lo, hi, up_reflect, down_reflect)| {
            edge_chunk(x, m, lo, hi, up_reflect, down_reflect)
        })
        .collect();
    compensated(parts)
}

/// Σ over i in [lo, hi) of ((x*_{i+m} − x_i) − (x_i − x*_{i−m}))², one
/// reflection case throughout.
fn edge_chunk(
    x: &[f64],
    m: usize,
    lo: usize,
    hi: usize,
    up_reflect: bool,
    down_reflect: bool,
) -> f64 {
    let last = x.len() - 1;
    const PIECE: usize = 256;
    let mut u = [0.0f64; PIECE];
    let mut d = [0.0f64; PIECE];
    let mut total = (0.0, 0.0);
    let mut i0 = lo;
    while i0 < hi {
        let len = (hi - i0).min(PIECE);
        let (u, d) = (&mut u[..len], &mut d[..len]);
        let xi = &x[i0..i0 + len];
        // up = x*_{i+m} − x_i
        if up_reflect {
            // (x_L − x_i) + (x_L − x_{2L−m−i}), index falling with i
            let top = 2 * last - m - i0;
            let r = &x[top + 1 - len..=top];
            let xl = x[last];
            for ((o, &a), &b) in u.iter_mut().zip(xi).zip(r.iter().rev()) {
                *o = (xl - a) + (xl - b);
            }
        } else {
            for ((o, &a), &b) in u.iter_mut().zip(xi).zip(&x[i0 + m..i0 + m + len]) {
                *o = b - a;
            }
        }
        // down = x_i − x*_{i−m}
        if down_reflect {
            // (x_i − x_0) + (x_{m−i} − x_0), index falling with i
            let top = m - i0;
            let r = &x[top + 1 - len..=top];
            let x0 = x[0];
            for ((o, &a), &b) in d.iter_mut().zip(xi).zip(r.iter().rev()) {
                *o = (a - x0) + (b - x0);
            }
        } else {
            for ((o, &a), &b) in d.iter_mut().zip(xi).zip(&x[i0 - m..i0 - m + len]) {
                *o = a - b;
            }
        }
        let v = lane_sum_map2(u, d);
        neumaier_add(&mut total.0, &mut total.1, v);
        i0 += len;
    }
    total.0 + total.1
}

/// Σ (u_i − d_i)², lane-wise.
fn lane_sum_map2(u: &[f64], d: &[f64]) -> f64 {
    let mut acc = [0.0f64; LANES];
    let mut iu = u.chunks_exact(LANES);
    let mut id = d.chunks_exact(LANES);
    for (a, b) in iu.by_ref().zip(id.by_ref()) {
        for l in 0..LANES {
            let t = a[l] - b[l];
            acc[l] += t * t;
        }
    }
    let mut tail = 0.0;
    for (a, b) in iu.remainder().iter().zip(id.remainder()) {
        let t = a - b;
        tail += t * t;
    }
    fold_lanes(acc) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Straightforward O(N·m) evaluation of the SP 1065 formulas.
    fn naive(kind: DevKind, x: &[f64], tau0: f64, m: usize) -> f64 {
        let n = x.len();
        let tau = m as f64 * tau0;
        match kind {
            DevKind::Oadev => {
                let s: f64 = (0..n - 2 * m)
                    .map(|i| (x[i + 2 * m] - 2.0 * x[i + m] + x[i]).powi(2))
                    .sum();
                (s / (2.0 * tau * tau * (n - 2 * m) as f64)).sqrt()
            }
            DevKind::Adev => {
                let mut s = 0.0;
                let mut c = 0;
                let mut i = 0;
                while i + 2 * m < n {
                    s += (x[i + 2 * m] - 2.0 * x[i + m] + x[i]).powi(2);
                    c += 1;
                    i += m;
                }
                (s / (2.0 * tau * tau * c as f64)).sqrt()
            }
            DevKind::Hdev => {
                let mut s = 0.0;
                let mut c = 0;
                let mut i = 0;
                while i + 3 * m < n {
                    s += (x[i + 3 * m] - 3.0 * x[i + 2 * m] + 3.0 * x[i + m] - x[i]).powi(2);
                    c += 1;
                    i += m;
                }
                (s / (6.0 * tau * tau * c as f64)).sqrt()
            }
            DevKind::Ohdev => {
                let s: f64 = (0..n - 3 * m)
                    .map(|i| (x[i + 3 * m] - 3.0 * x[i + 2 * m] + 3.0 * x[i + m] - x[i]).powi(2))
                    .sum();
                (s / (6.0 * tau * tau * (n - 3 * m) as f64)).sqrt()
            }
            DevKind::Mdev | DevKind::Tdev => {
                // Inner sums from a plain prefix sum of the second differences.
                let cnt = n + 1 - 3 * m;
                let mut pre = vec![0.0f64; n - 2 * m + 1];
                for i in 0..n - 2 * m {
                    pre[i + 1] = pre[i] + (x[i + 2 * m] - 2.0 * x[i + m] + x[i]);
                }
                let mut s = 0.0;
                for j in 0..cnt {
                    let inner = pre[j + m] - pre[j];
                    s += inner * inner;
                }
                let mdev = (s / (2.0 * (m * m) as f64 * tau * tau * cnt as f64)).sqrt();
                if kind == DevKind::Tdev {
                    tau * mdev / 3f64.sqrt()
                } else {
                    mdev
                }
            }
            DevKind::Totdev => {
                let ext = |k: isize| -> f64 {
                    let l = (n - 1) as isize;
                    if k < 0 {
                        2.0 * x[0] - x[(-k) as usize]
                    } else if k > l {
                        2.0 * x[n - 1] - x[(2 * l - k) as usize]
                    } else {
                        x[k as usize]
                    }
                };
                let mi = m as isize;
                let s: f64 = (1..n as isize - 1)
                    .map(|i| (ext(i - mi) - 2.0 * ext(i) + ext(i + mi)).powi(2))
                    .sum();
                (s / (2.0 * tau * tau * (n - 2) as f64)).sqrt()
            }
        }
    }

    use crate::allan::test_uniforms as lcg;

    /// 40 000 points with a large offset and trend, as a phase has.
    fn phase_like(seed: u64) -> Vec<f64> {
        lcg(seed, 40_000)
            .iter()
            .enumerate()
            .map(|(i, v)| 1e6 + 3.0 * i as f64 + v)
            .collect()
    }

    /// (m, b, e): the sweep kernels' tests sum terms b .. e at lag m.
    const SWEEP_CASES: [(usize, usize, usize); 6] = [
        (1, 0, 2048),
        (3, 5, 1000),
        (64, 100, 2100),
        (1000, 17, 30_000),
        (7, 0, 13),
        (2, 1, 1),
    ];

    // the wide sweeps compiled for AVX-512 whatever simd::wide_arch would
    // choose here (called only where the processor has it)
    #[cfg(target_arch = "x86_64")]
    dispatched!(@def pulp::Arch::V4(pulp::x86::V4::try_new().expect("AVX-512"));
        fn sumsq_d2_avx512<'a>(x: &'a [f64], m: usize, b: usize, e: usize) -> f64 = sumsq_d2_lanes;);
    #[cfg(target_arch = "x86_64")]
    dispatched!(@def pulp::Arch::V4(pulp::x86::V4::try_new().expect("AVX-512"));
        fn sumsq_d3_avx512<'a>(x: &'a [f64], m: usize, b: usize, e: usize) -> f64 = sumsq_d3_lanes;);

    /// The `wide` sweeps on AVX-512 give the baseline's bits (where the
    /// processor has AVX-512; elsewhere there is nothing to run them on).
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn wide_kernels_on_avx512_are_the_baseline_bits() {
        if pulp::x86::V4::try_new().is_none() {
            eprintln!("no AVX-512 on this processor: the AVX-512 sweeps are not run");
            return;
        }
        let x = phase_like(11);
        for (m, b, e) in SWEEP_CASES {
            let want = sumsq_d2_lanes(&x, m, b, e).to_bits();
            assert_eq!(sumsq_d2_avx512(&x, m, b, e).to_bits(), want, "d2 m={m}");
            let want = sumsq_d3_lanes(&x, m, b, e).to_bits();
            assert_eq!(sumsq_d3_avx512(&x, m, b, e).to_bits(), want, "d3 m={m}");
        }
    }

    /// The dispatched kernels (AVX2 where the processor has it, as on the
    /// machines the tests run on, and AVX-512 for the wide sweeps where it
    /// pays) against the same loops called here, where they are compiled
    /// for the baseline (SSE2): every bit.
    #[test]
    fn dispatched_kernels_are_the_baseline_bits() {
        let bits = |v: &[f64]| v.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let x = phase_like(7);
        for (m, b, e) in SWEEP_CASES {
            let d2 = (sumsq_d2(&x, m, b, e), sumsq_d2_lanes(&x, m, b, e));
            assert_eq!(d2.0.to_bits(), d2.1.to_bits(), "d2 m={m}");
            let d3 = (sumsq_d3(&x, m, b, e), sumsq_d3_lanes(&x, m, b, e));
            assert_eq!(d3.0.to_bits(), d3.1.to_bits(), "d3 m={m}");
        }
        for len in [0, 7, 8, 100, 4096, 4099] {
            let (a, b) = (
                lane_neumaier(&x[..len], 0.5),
                lane_neumaier_lanes(&x[..len], 0.5),
            );
            assert_eq!(bits(&[a.0, a.1]), bits(&[b.0, b.1]), "len {len}");
        }
        let plan = Integration::of(&x);
        for y in [&x[..GROUP], &x[..GROUP / 2 + 3]] {
            let offs = &plan.offsets[..y.len().div_ceil(INT_BLOCK)];
            let (mut o1, mut o2) = (vec![0.0; y.len()], vec![0.0; y.len()]);
            let f1 = int_group(&mut o1, y, offs, plan.mean, 0.01);
            let f2 = int_group_lanes(&mut o2, y, offs, plan.mean, 0.01);
            assert_eq!((f1, bits(&o1)), (f2, bits(&o2)));
            let first: Vec<f64> = y.iter().step_by(INT_BLOCK).copied().collect();
            let (mut i1, mut i2) = (y[1..].to_vec(), y[1..].to_vec());
            i1.push(0.0);
            i2.push(0.0);
            let f1 = int_group_in_place(&mut i1, &first, offs, plan.mean, 0.01);
            let f2 = int_group_in_place_lanes(&mut i2, &first, offs, plan.mean, 0.01);
            assert_eq!((f1, bits(&i1)), (f2, bits(&i2)));
        }
        let ms = [1, 3, 8, 50, 700];
        let ns: Vec<usize> = ms.iter().map(|&m| (x.len() + 1) - 3 * m).collect();
        for grp in [&[0usize, 1, 2, 3, 4, 0, 1, 2][..], &[2, 4][..]] {
            let run = |dispatch: bool| {
                let mut s: Vec<f64> = grp.iter().map(|&k| inner_sum(&x, ms[k], 0)).collect();
                let mut acc = vec![(0.0, 0.0); ms.len()];
                let mut hbuf = vec![0.0; SCAN_STREAMS * SUB];
                for (b, e) in [(0, SUB), (SUB, 2 * SUB - 5), (2 * SUB - 5, 3 * SUB - 5)] {
                    if dispatch {
                        scan_group(&x, &ms, &ns, grp, &mut s, &mut acc, &mut hbuf, b, e);
                    } else {
                        scan_group_lanes(&x, &ms, &ns, grp, &mut s, &mut acc, &mut hbuf, b, e);
                    }
                }
                let acc: Vec<f64> = acc.iter().flat_map(|&(a, c)| [a, c]).collect();
                (bits(&s), bits(&acc))
            };
            assert_eq!(run(true), run(false));
        }
    }

    /// The points the rate integration keeps aside are every 8th of the
    /// phase, whichever way it is made and whatever the length.
    #[test]
    fn every_8th_point_is_kept_aside() {
        for n in [
            0,
            1,
            7,
            8,
            9,
            100,
            GROUP - 1,
            GROUP,
            GROUP + 1,
            3 * GROUP + 13,
        ] {
            let y = lcg(n as u64 + 1, n);
            let p = checked_phase(&y, DataKind::Rate, 0.01).unwrap();
            let want: Vec<f64> = p.iter().step_by(DECIMATED).copied().collect();
            assert_eq!(p.every_8th(), Some(&want[..]), "n {n}");
            let q = phase_from_rate(y.clone(), 0.01).unwrap();
            assert_eq!((&q[..], q.every_8th()), (&p[..], Some(&want[..])), "n {n}");
            let x = FinitePhase::new(&y).unwrap();
            assert_eq!(x.every_8th(), None);
            let d = checked_phase_dev_only(&y, DataKind::Rate, 0.01).unwrap();
            assert_eq!((&d[..], d.every_8th()), (&p[..], None), "n {n}");
        }
    }

    #[test]
    fn kernels_match_the_naive_formulas() {
        // Long enough that blocks, segments and lock-step scans all occur.
        let n = 60_000 + 777;
        let y = lcg(7, n);
        let x = rate_to_phase(&y, 1.0);
        for kind in DevKind::ALL {
            let max_m = max_factor(kind, x.len());
            let ms: Vec<usize> = [
                1usize, 2, 3, 7, 64, 1000, 4096, 4097, 8192, 8200, 9000, max_m,
            ]
            .into_iter()
            .filter(|&m| m <= max_m)
            .collect();
            let mut got = deviation_phase(kind, &x, 0.5, &ms).unwrap();
            // Groups of mdev factors that do not fill SCAN_STREAMS, repeated and
            // unsorted factors.
            got.extend(deviation_phase(kind, &x, 0.5, &[6000, 5, 300, 5, 1]).unwrap());
            for p in &got {
                let want = naive(kind, &x, 0.5, p.m);
                assert!(
                    ((p.dev - want) / want).abs() < 1e-10,
                    "{kind} m={} got {} want {want}",
                    p.m,
                    p.dev
                );
            }
        }
    }

    #[test]
    fn totdev_reaches_n_minus_one() {
        let x = lcg(3, 41);
        for m in [19, 20, 21, 39, 40] {
            let got = deviation_phase(DevKind::Totdev, &x, 1.0, &[m]).unwrap()[0];
            let want = naive(DevKind::Totdev, &x, 1.0, m);
            assert!(((got.dev - want) / want).abs() < 1e-12, "m={m}");
            assert_eq!(got.n, 39);
        }
    }

    #[test]
    fn rate_to_phase_keeps_precision_under_a_large_bias() {
        // A bias of 1e6 and unit white noise: the deviations must not see it.
        let y = lcg(11, 50_000);
        let biased: Vec<f64> = y.iter().map(|v| v + 1e6).collect();
        for kind in [DevKind::Oadev, DevKind::Mdev, DevKind::Totdev] {
            let a = deviation(kind, &y, DataKind::Rate, 1.0, &[1, 16, 1024]).unwrap();
            let b = deviation(kind, &biased, DataKind::Rate, 1.0, &[1, 16, 1024]).unwrap();
            for (p, q) in a.iter().zip(&b) {
                assert!(((p.dev - q.dev) / p.dev).abs() < 1e-9, "{kind} {p:?} {q:?}");
            }
        }
    }

    #[test]
    fn errors_are_typed() {
        let y = [1.0, 2.0, f64::NAN, 3.0];
        assert!(matches!(
            deviation(DevKind::Oadev, &y, DataKind::Rate, 1.0, &[1]),
            Err(AllanError::NonFinite { index: 2, .. })
        ));
        let y = [1.0, 2.0, 3.0, 4.0];
        assert!(matches!(
            deviation(DevKind::Oadev, &y, DataKind::Rate, 1.0, &[3]),
            Err(AllanError::FactorOutOfRange { m: 3, max_m: 2, .. })
        ));
        assert!(matches!(
            deviation(DevKind::Oadev, &y, DataKind::Rate, 1.0, &[0]),
            Err(AllanError::FactorOutOfRange { m: 0, .. })
        ));
        assert!(matches!(
            deviation(DevKind::Ohdev, &y[..3], DataKind::Angle, 1.0, &[1]),
            Err(AllanError::TooFewSamples { min_samples: 4, .. })
        ));
        assert!(matches!(
            deviation(DevKind::Oadev, &y, DataKind::Rate, -1.0, &[1]),
            Err(AllanError::InvalidSamplePeriod(_))
        ));
    }

    #[test]
    fn twosum_corrections_are_neumaiers() {
        // magnitudes from subnormal to near overflow, both signs, zeros of
        // both signs, cancellations: the same (sum, correction) bit for bit
        let u = lcg(12, 40_000);
        let mut v: Vec<f64> = u
            .iter()
            .enumerate()
            .map(|(i, &r)| {
                let e = ((i * 7919) % 600) as i32 - 300;
                match i % 11 {
                    0 => 0.0,
                    1 => -0.0,
                    2 => f64::MIN_POSITIVE * r,
                    3 => -u[i.saturating_sub(1)] * 2f64.powi(e),
                    _ => r * 2f64.powi(e),
                }
            })
            .collect();
        v[777] = 1e300;
        v[778] = -1e300;
        for (k, chunk) in v.chunks(1000).enumerate() {
            for mean in [0.0, 0.25, -1e-200] {
                let (a, b) = (
                    lane_neumaier(chunk, mean),
                    lane_neumaier_branchy(chunk, mean),
                );
                assert_eq!(
                    (a.0.to_bits(), a.1.to_bits()),
                    (b.0.to_bits(), b.1.to_bits()),
                    "{k}"
                );
            }
        }
        // a sum that overflows: the branchy form's infinities and NaNs
        let big = [1.7e308; 24];
        let (a, b) = (lane_neumaier(&big, 0.0), lane_neumaier_branchy(&big, 0.0));
        assert_eq!(
            (a.0.to_bits(), a.1.to_bits()),
            (b.0.to_bits(), b.1.to_bits())
        );
        // the integration step against Neumaier's branch
        let (mut s1, mut c1, mut s2, mut c2) = (0.0, 0.0, 0.0, 0.0);
        for &x in &v {
            let p = int_step(&mut s1, &mut c1, x, 0.5, 0.01);
            neumaier_add(&mut s2, &mut c2, x - 0.5);
            assert_eq!(p.to_bits(), ((s2 + c2) * 0.01).to_bits());
            assert_eq!((s1.to_bits(), c1.to_bits()), (s2.to_bits(), c2.to_bits()));
        }
    }

    #[test]
    fn the_phase_is_the_same_in_place_and_checked() {
        for n in [
            0,
            1,
            5,
            INT_BLOCK - 1,
            INT_BLOCK,
            INT_BLOCK + 1,
            GROUP - 1,
            GROUP,
            GROUP + 1,
            3 * GROUP + 777,
        ] {
            let y: Vec<f64> = lcg(n as u64 + 1, n).iter().map(|v| v + 1e3).collect();
            let want = rate_to_phase(&y, 0.01);
            assert_eq!(try_rate_to_phase(&y, 0.01).unwrap(), want, "n={n}");
            assert_eq!(
                &checked_phase(&y, DataKind::Rate, 0.01).unwrap()[..],
                &want[..]
            );
            let mut spare = Vec::with_capacity(n + 1);
            spare.extend_from_slice(&y);
            for v in [y.clone(), spare] {
                let p = phase_from_rate(v, 0.01).unwrap();
                assert_eq!(&p[..], &want[..], "n={n}");
            }
        }
    }

    #[test]
    fn phase_errors_are_those_of_the_checks() {
        let n = 2 * GROUP + 100;
        for bad in [0, 1, INT_BLOCK, GROUP + 3, n - 1] {
            for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut y = lcg(2, n);
                y[bad] = v;
                let e = Err(PhaseError::NonFinite { index: bad });
                assert_eq!(checked_phase(&y, DataKind::Rate, 1.0), e);
                assert_eq!(checked_phase(&y, DataKind::Angle, 1.0), e);
                assert_eq!(FinitePhase::from_vec(y.clone()), e);
                assert_eq!(phase_from_rate(y, 1.0), e);
            }
        }
        // finite rates whose integral overflows, first in the middle of a block
        let mut y = vec![0.0; n];
        for v in &mut y[GROUP + 5..GROUP + 15] {
            *v = 1.0e308;
        }
        // (the mean overflows: every point is NaN; compared as text, NaN ≠ NaN)
        let e = checked_phase(&y, DataKind::Rate, 1.0).unwrap_err();
        assert!(matches!(e, PhaseError::Overflow { index: 0, .. }), "{e:?}");
        assert_eq!(
            format!("{:?}", phase_from_rate(y, 1.0)),
            format!("{:?}", Err::<(), _>(e))
        );
        // one step overflows only through τ0 > 1
        let mut y = vec![0.0; 100];
        (y[40], y[41]) = (1.0e308, -1.0e308);
        let e = checked_phase(&y, DataKind::Rate, 10.0).unwrap_err();
        assert!(matches!(e, PhaseError::Overflow { index: 40, .. }), "{e:?}");
        assert_eq!(phase_from_rate(y, 10.0).unwrap_err(), e);
    }

    #[test]
    fn deviation_finite_is_deviation_phase() {
        let x = rate_to_phase(&lcg(8, 20_000), 0.5);
        let p = FinitePhase::new(&x).unwrap();
        for kind in DevKind::ALL {
            let ms = [1, 2, 3, 64, 1000];
            assert_eq!(
                deviation_finite(kind, &p, 0.5, &ms),
                deviation_phase(kind, &x, 0.5, &ms)
            );
        }
        assert!(matches!(
            deviation_finite(DevKind::Oadev, &p, 0.5, &[20_000]),
            Err(AllanError::FactorOutOfRange { .. })
        ));
    }

    #[test]
    fn rate_to_phase_matches_a_plain_cumsum() {
        let y = lcg(5, 3 * INT_BLOCK + 5);
        let x = rate_to_phase(&y, 0.25);
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        let mut s = 0.0;
        for (i, v) in y.iter().enumerate() {
            s += (v - mean) * 0.25;
            assert!((x[i + 1] - s).abs() < 1e-9, "{i}");
        }
        assert_eq!(x[0], 0.0);
        assert!(x[y.len()].abs() < 1e-9);
    }
}
