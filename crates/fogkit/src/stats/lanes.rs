//! [`Summary::of`](super::Summary::of)'s two passes on four explicit
//! lanes, for one column or several of one length at once.
//!
//! What is summed is fixed (module `stats`): per block of
//! [`BLOCK`](super::BLOCK) values, four lanes (lane k takes the values
//! 4j + k in order) folded as (l₀ + l₁) + (l₂ + l₃), the block's tail added
//! after, the block totals added with Neumaier's compensation; the extremes
//! in four `min`/`max` lanes across the blocks, each tail into lane 0. Left
//! to the compiler, those lanes came out as two-wide and scalar
//! instructions (LLVM's SLP vectoriser pairs the two sums of a lane rather
//! than the four lanes of a sum), 2–3 ns a value on the machine of
//! BENCHMARKS.md ("session 8"). Here each lane group is one AVX2 register
//! (`pulp`'s safe `V3` operations, where the processor has AVX2) or an
//! array of four (elsewhere), with the same operations in the same order
//! either way, so the same bits; and several columns go through one loop,
//! which puts more of these (latency-bound) additions in flight.
//!
//! The lanes' `min`/`max` are `if v < lo { v } else { lo }` (the AVX
//! instruction's own rule): `f64::min` for every value but the sign of a
//! tie of zeros, which `Summary::of` takes from a sequential fold. A NaN
//! value leaves a lane as it is, and a lane never becomes NaN.

use super::{NeumaierSum, Summary, BLOCK};

/// Four f64 lanes and the operations the passes use, lane by lane (also
/// for other kernels of the crate whose lanes must give the same bits on
/// every processor: [`run`]).
pub(crate) trait X4: Copy {
    type V: Copy;
    fn splat(self, v: f64) -> Self::V;
    /// The four values at the start of `c` (at least four).
    fn load(self, c: &[f64]) -> Self::V;
    fn add(self, a: Self::V, b: Self::V) -> Self::V;
    fn sub(self, a: Self::V, b: Self::V) -> Self::V;
    fn mul(self, a: Self::V, b: Self::V) -> Self::V;
    /// `if v < lo { v } else { lo }`, lane by lane.
    fn min(self, v: Self::V, lo: Self::V) -> Self::V;
    /// `if v > hi { v } else { hi }`, lane by lane.
    fn max(self, v: Self::V, hi: Self::V) -> Self::V;
    fn lanes(self, v: Self::V) -> [f64; 4];
    fn of_lanes(self, l: [f64; 4]) -> Self::V;
    /// `[p₃, v₀, v₁, v₂]`: the lanes of `v` moved up by one, the last lane
    /// of `prev` in lane 0 (in registers: through memory, as `lanes` and
    /// `of_lanes`, the store and the wider load after it stall the loop).
    fn shift_in(self, prev: Self::V, v: Self::V) -> Self::V;
}

/// The lanes as an array (any processor).
#[derive(Clone, Copy)]
pub(crate) struct Plain;

impl X4 for Plain {
    type V = [f64; 4];
    #[inline(always)]
    fn splat(self, v: f64) -> [f64; 4] {
        [v; 4]
    }
    #[inline(always)]
    fn load(self, c: &[f64]) -> [f64; 4] {
        [c[0], c[1], c[2], c[3]]
    }
    #[inline(always)]
    fn add(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|k| a[k] + b[k])
    }
    #[inline(always)]
    fn sub(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|k| a[k] - b[k])
    }
    #[inline(always)]
    fn mul(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|k| a[k] * b[k])
    }
    #[inline(always)]
    fn min(self, v: [f64; 4], lo: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|k| if v[k] < lo[k] { v[k] } else { lo[k] })
    }
    #[inline(always)]
    fn max(self, v: [f64; 4], hi: [f64; 4]) -> [f64; 4] {
        std::array::from_fn(|k| if v[k] > hi[k] { v[k] } else { hi[k] })
    }
    #[inline(always)]
    fn lanes(self, v: [f64; 4]) -> [f64; 4] {
        v
    }
    #[inline(always)]
    fn of_lanes(self, l: [f64; 4]) -> [f64; 4] {
        l
    }
    #[inline(always)]
    fn shift_in(self, prev: [f64; 4], v: [f64; 4]) -> [f64; 4] {
        [prev[3], v[0], v[1], v[2]]
    }
}

#[cfg(target_arch = "x86_64")]
impl X4 for pulp::x86::V3 {
    type V = pulp::f64x4;
    #[inline(always)]
    fn splat(self, v: f64) -> pulp::f64x4 {
        self.splat_f64x4(v)
    }
    #[inline(always)]
    fn load(self, c: &[f64]) -> pulp::f64x4 {
        pulp::f64x4(c[0], c[1], c[2], c[3])
    }
    #[inline(always)]
    fn add(self, a: pulp::f64x4, b: pulp::f64x4) -> pulp::f64x4 {
        self.add_f64x4(a, b)
    }
    #[inline(always)]
    fn sub(self, a: pulp::f64x4, b: pulp::f64x4) -> pulp::f64x4 {
        self.sub_f64x4(a, b)
    }
    #[inline(always)]
    fn mul(self, a: pulp::f64x4, b: pulp::f64x4) -> pulp::f64x4 {
        self.mul_f64x4(a, b)
    }
    #[inline(always)]
    fn min(self, v: pulp::f64x4, lo: pulp::f64x4) -> pulp::f64x4 {
        // vminpd: the first operand where it is less, else the second
        self.min_f64x4(v, lo)
    }
    #[inline(always)]
    fn max(self, v: pulp::f64x4, hi: pulp::f64x4) -> pulp::f64x4 {
        self.max_f64x4(v, hi)
    }
    #[inline(always)]
    fn lanes(self, v: pulp::f64x4) -> [f64; 4] {
        [v.0, v.1, v.2, v.3]
    }
    #[inline(always)]
    fn of_lanes(self, l: [f64; 4]) -> pulp::f64x4 {
        pulp::f64x4(l[0], l[1], l[2], l[3])
    }
    #[inline(always)]
    fn shift_in(self, prev: pulp::f64x4, v: pulp::f64x4) -> pulp::f64x4 {
        let (p, v): (std::arch::x86_64::__m256d, std::arch::x86_64::__m256d) =
            (pulp::cast(prev), pulp::cast(v));
        // [p₂, p₃, v₀, v₁], then lanes 1, 0, 3, 2 of it and v alternately
        let mid = self.avx._mm256_permute2f128_pd::<0x21>(p, v);
        pulp::cast(self.avx._mm256_shuffle_pd::<0b0101>(mid, v))
    }
}

/// (l₀ + l₁) + (l₂ + l₃).
#[inline(always)]
fn fold(l: [f64; 4]) -> f64 {
    (l[0] + l[1]) + (l[2] + l[3])
}

/// The groups of four values of block `b` of each of `cols` (of one
/// length). The passes take `len / 4` of them from every iterator, so the
/// `unwrap_or` there never gives its zeros: it keeps a panic path out of
/// the loop. (Taking the tails as the iterators' remainders instead of
/// slicing the block again measured slower for two columns, 0.75 → 0.95
/// ns a value: BENCHMARKS.md, "session 8".)
#[inline(always)]
fn quads<const C: usize>(cols: [&[f64]; C], b: usize) -> [std::slice::ChunksExact<'_, f64>; C] {
    std::array::from_fn(|c| {
        let x = cols[c];
        x[b * BLOCK..((b + 1) * BLOCK).min(x.len())].chunks_exact(4)
    })
}

/// The summaries of `cols` (of one length; zero extremes' signs still to
/// be settled by the caller).
#[inline(always)]
fn passes<X: X4, const C: usize>(x: X, cols: [&[f64]; C]) -> [Summary; C] {
    let n = cols[0].len();
    if n == 0 {
        return [Summary::default(); C];
    }
    let blocks = n.div_ceil(BLOCK);
    let block = |c: usize, b: usize| &cols[c][b * BLOCK..((b + 1) * BLOCK).min(n)];
    // 1. the sums and the extremes
    let mut sum = [NeumaierSum::default(); C];
    let mut lo = [x.splat(f64::INFINITY); C];
    let mut hi = [x.splat(f64::NEG_INFINITY); C];
    for b in 0..blocks {
        let len = block(0, b).len();
        let whole = len - len % 4;
        let mut acc = [x.splat(0.0); C];
        let mut quads = quads(cols, b);
        for _ in 0..whole / 4 {
            for c in 0..C {
                let v = x.load(quads[c].next().unwrap_or(&[0.0; 4]));
                acc[c] = x.add(acc[c], v);
                lo[c] = x.min(v, lo[c]);
                hi[c] = x.max(v, hi[c]);
            }
        }
        for c in 0..C {
            let mut s = fold(x.lanes(acc[c]));
            let (mut l, mut h) = (x.lanes(lo[c]), x.lanes(hi[c]));
            for &v in &block(c, b)[whole..] {
                s += v;
                l[0] = l[0].min(v);
                h[0] = h[0].max(v);
            }
            (lo[c], hi[c]) = (x.of_lanes(l), x.of_lanes(h));
            sum[c].add(s);
        }
    }
    let mean: [f64; C] = std::array::from_fn(|c| sum[c].sum() / n as f64);
    // 2. the squared deviations from the mean, and the deviations
    let mut m2 = [NeumaierSum::default(); C];
    let mut dev = [NeumaierSum::default(); C];
    let mu: [X::V; C] = std::array::from_fn(|c| x.splat(mean[c]));
    for b in 0..blocks {
        let len = block(0, b).len();
        let whole = len - len % 4;
        let mut sq = [x.splat(0.0); C];
        let mut dv = [x.splat(0.0); C];
        let mut quads = quads(cols, b);
        for _ in 0..whole / 4 {
            for c in 0..C {
                let d = x.sub(x.load(quads[c].next().unwrap_or(&[0.0; 4])), mu[c]);
                sq[c] = x.add(sq[c], x.mul(d, d));
                dv[c] = x.add(dv[c], d);
            }
        }
        for c in 0..C {
            let (mut a, mut e) = (fold(x.lanes(sq[c])), fold(x.lanes(dv[c])));
            for &v in &block(c, b)[whole..] {
                let d = v - mean[c];
                a += d * d;
                e += d;
            }
            m2[c].add(a);
            dev[c].add(e);
        }
    }
    std::array::from_fn(|c| {
        let [l, h] = [x.lanes(lo[c]), x.lanes(hi[c])];
        // the mean of the deviations corrects the first pass's rounding
        let corr = dev[c].sum() / n as f64;
        Summary {
            n: n as u64,
            mean: mean[c] + corr,
            m2: m2[c].sum() - corr * corr * n as f64,
            min: l[0].min(l[1]).min(l[2].min(l[3])),
            max: h[0].max(h[1]).max(h[2].max(h[3])),
        }
    })
}

/// A kernel on four lanes of any [`X4`].
pub(crate) trait X4Op {
    type Output;
    fn run<X: X4>(self, x: X) -> Self::Output;
}

/// `op` on AVX2 registers where the processor has AVX2 (compiled for it,
/// by `pulp`'s safe runtime dispatch), else on arrays: the same operations
/// in the same order, so the same bits.
#[inline(always)]
pub(crate) fn run<O: X4Op>(op: O) -> O::Output {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = pulp::x86::V3::try_new() {
        struct Run<O>(pulp::x86::V3, O);
        impl<O: X4Op> pulp::NullaryFnOnce for Run<O> {
            type Output = O::Output;
            #[inline(always)]
            fn call(self) -> O::Output {
                self.1.run(self.0)
            }
        }
        return simd.vectorize(Run(simd, op));
    }
    op.run(Plain)
}

/// The [`passes`] of some columns.
struct Passes<'a, const C: usize>([&'a [f64]; C]);

impl<const C: usize> X4Op for Passes<'_, C> {
    type Output = [Summary; C];
    #[inline(always)]
    fn run<X: X4>(self, x: X) -> [Summary; C] {
        passes(x, self.0)
    }
}

/// [`passes`] on AVX2 where the processor has it, else on arrays.
pub(super) fn summaries<const C: usize>(cols: [&[f64]; C]) -> [Summary; C] {
    run(Passes(cols))
}

/// [`passes`] on arrays, whatever the processor (for the tests).
#[cfg(test)]
pub(super) fn summaries_plain<const C: usize>(cols: [&[f64]; C]) -> [Summary; C] {
    Passes(cols).run(Plain)
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::{Plain, X4};

    /// The register lane shift moves the same values as the arrays'.
    #[test]
    fn shift_in_on_registers_is_the_arrays_shift() {
        let Some(v3) = pulp::x86::V3::try_new() else {
            eprintln!("no AVX2 on this processor: the register shift is not run");
            return;
        };
        let (p, v) = ([1.0, 2.0, 3.0, -0.0], [5.0, f64::NAN, -7.5, 8.0]);
        let want = Plain.shift_in(p, v).map(f64::to_bits);
        let got = v3.lanes(v3.shift_in(v3.of_lanes(p), v3.of_lanes(v)));
        assert_eq!(got.map(f64::to_bits), want);
        assert_eq!(want, [-0.0, 5.0, f64::NAN, -7.5].map(f64::to_bits));
    }
}
