//! The running-median kernels of [`super::moving_median`] and the Hampel
//! stage: `out[k]` = exact median of `x[k .. k + W]`.
//!
//! * `W` = 3 … 9: one selection network per output ([`slide`]);
//! * `W` = 11, 13, 15: one network per *pair* of outputs, from the two
//!   middle values of the `W − 1` samples their windows share
//!   ([`slide_pairs`]);
//! * other `W ≤` [`LINEAR_MAX`]: a sorted window updated by a branch-free
//!   min/max pass ([`slide_minmax`]);
//! * longer windows: a sorted window with binary-search insert and remove
//!   ([`slide_sorted`]).
//!
//! The networks themselves are described once each, as comparator lists,
//! in [`super::networks`] (with their provenance and the exhaustive 0-1
//! tests). All paths are min/max only, so the network loops vectorise
//! across output positions. The tests here check every path against a
//! sort, across chunk boundaries and with ties and signed zeros.

use super::networks::{hi, lo, med11, med13, med15, med3, med5, med7, med9, mid10, mid12, mid14};

dispatched! {
/// `out[k]` = median of `x[k .. k + w]` (`w` odd, `x.len() = out.len() + w − 1`),
/// on the widest vector unit (`crate::simd`: the networks select, so the
/// medians are the same on every processor).
pub(super) fn centred_medians<'a>(
    x: &'a [f64],
    w: usize,
    out: &'a mut [f64],
    sorted: &'a mut Vec<f64>,
) -> () = centred_medians_lanes;
}

/// [`centred_medians`]' loops.
#[inline(always)]
fn centred_medians_lanes(x: &[f64], w: usize, out: &mut [f64], sorted: &mut Vec<f64>) {
    debug_assert_eq!(x.len() + 1, out.len() + w);
    match w {
        1 => out.copy_from_slice(&x[..out.len()]),
        3 => slide(x, out, med3),
        5 => slide(x, out, med5),
        7 => slide(x, out, med7),
        9 => slide(x, out, med9),
        11 => slide_pairs::<11, 10>(x, out, mid10, med11),
        13 => slide_pairs::<13, 12>(x, out, mid12, med13),
        15 => slide_pairs::<15, 14>(x, out, mid14, med15),
        _ if w <= LINEAR_MAX => slide_minmax(x, w, out),
        _ => slide_sorted(x, w, out, sorted),
    }
}

/// `out[k]` = `med(x[k .. k + W])` for a `W`-input median network. The
/// `W` inputs of output `k` are `cols[j][k]`, `W` shifted slices of equal
/// length, so the loop has no bounds checks and vectorises.
#[inline(always)]
fn slide<const W: usize>(x: &[f64], out: &mut [f64], med: impl Fn([f64; W]) -> f64) {
    let n = out.len();
    let cols: [&[f64]; W] = std::array::from_fn(|j| &x[j..j + n]);
    for (k, o) in out.iter_mut().enumerate() {
        *o = med(std::array::from_fn(|j| cols[j][k]));
    }
}

/// Medians of `W = 2h + 1` (11, 13, 15) two at a time. The windows of
/// outputs `k` and `k + 1` share the `W − 1` samples `x[k+1 .. k+W)`; if
/// `a ≤ b` are their middle two (ranks `h − 1` and `h`, by the `mid`
/// network), the median of the shared samples plus one more sample `e` is
/// `clamp(e, a, b) = max(a, min(e, b))`, with `e = x[k]` and `x[k + W]`.
/// Together that is one min/max network per pair, exact like the others
/// (the tests check it on all 0-1 inputs). The samples are split into even
/// and odd ones per chunk so that every network input is a contiguous
/// run and the loop vectorises. An odd last output uses `med`. The `mid`
/// and `med` networks and their provenance: [`super::networks`].
#[inline(always)]
fn slide_pairs<const W: usize, const C: usize>(
    x: &[f64],
    out: &mut [f64],
    mid: impl Fn([f64; C]) -> (f64, f64),
    med: impl Fn([f64; W]) -> f64,
) {
    /// Pairs per chunk.
    const P: usize = 128;
    debug_assert!(C + 1 == W && W % 2 == 1 && W / 2 <= 8);
    let h = W / 2;
    let n = out.len();
    let np = n / 2;
    let mut ev = [0.0; P + 8];
    let mut od = [0.0; P + 8];
    let mut p0 = 0;
    while p0 < np {
        let m = (np - p0).min(P);
        // x[2(p0 + q)] = ev[q], x[2(p0 + q) + 1] = od[q], q < m + h.
        for (q, two) in x[2 * p0..2 * (p0 + m + h)].chunks_exact(2).enumerate() {
            ev[q] = two[0];
            od[q] = two[1];
        }
        let (ev, od) = (&ev[..m + h], &od[..m + h]);
        for (q, two) in out[2 * p0..2 * (p0 + m)].chunks_exact_mut(2).enumerate() {
            // The shared x[k+1 .. k+W) of k = 2(p0 + q).
            let (a, b) = mid(std::array::from_fn(|j| {
                if j % 2 == 0 {
                    od[q + j / 2]
                } else {
                    ev[q + j / 2 + 1]
                }
            }));
            two[0] = hi(a, lo(ev[q], b));
            two[1] = hi(a, lo(od[q + h], b));
        }
        p0 += m;
    }
    if n % 2 == 1 {
        let k = n - 1;
        out[k] = med(std::array::from_fn(|j| x[k + j]));
    }
}

/// Windows up to this length (other than the networks' 3 … 15) use
/// [`slide_minmax`], longer ones [`slide_sorted`] (measured crossover:
/// beyond about 70 samples the `O(w)` pass costs more than the searches).
const LINEAR_MAX: usize = 64;

/// Odd `w ≤ LINEAR_MAX`: the sorted window in a fixed array, updated by
/// one branch-free min/max pass (which vectorises) instead of searches
/// and a shift. With `s` the sorted window (`s[−1] = −∞`, `s[w] = +∞`),
/// `t_j = s_j` if `s_j < old` else `s_{j+1}` is `s` without the leaving
/// sample `old` (one copy of it), and `min(t_j, max(new, t_{j−1}))` is `t`
/// with the entering sample `new` inserted. Comparisons are by value, so
/// a zero median is given the sign [`f64::total_cmp`] gives it: `−0.0`
/// iff more than `h` samples of the window are negative or `−0.0`
/// (counted as they enter and leave). So the medians are bit-identical to
/// [`slide_sorted`]'s for inputs without NaN.
fn slide_minmax(x: &[f64], w: usize, out: &mut [f64]) {
    let n = out.len();
    if n == 0 {
        return;
    }
    let h = w / 2;
    // a[0] = −∞, a[1 ..= w] the sorted window, a[w + 1 ..] = +∞.
    let mut a = [f64::INFINITY; LINEAR_MAX + 2];
    let mut b = [f64::INFINITY; LINEAR_MAX + 2];
    a[0] = f64::NEG_INFINITY;
    b[0] = f64::NEG_INFINITY;
    a[1..=w].copy_from_slice(&x[..w]);
    a[1..=w].sort_unstable_by(f64::total_cmp);
    out[0] = a[1 + h];
    let neg_zero = |v: f64| (v.to_bits() == (-0.0f64).to_bits()) as usize;
    let below = |v: f64| (v < 0.0) as usize;
    // The window's count of −0.0 and of negative samples.
    let (mut nz, mut nb) = (0usize, 0usize);
    for &v in &x[..w] {
        nz += neg_zero(v);
        nb += below(v);
    }
    let (mut src, mut dst) = (&mut a, &mut b);
    for i in 1..n {
        let old = x[i - 1];
        let new = x[i + w - 1];
        nz = nz + neg_zero(new) - neg_zero(old);
        nb = nb + below(new) - below(old);
        let s = &src[..w + 2];
        for (j, d) in dst[1..=w].iter_mut().enumerate() {
            // s[j + 1] is s_j.
            let (sm, s0, sp) = (s[j], s[j + 1], s[j + 2]);
            let t = if s0 < old { s0 } else { sp };
            let tm = if sm < old { sm } else { s0 };
            *d = lo(t, hi(new, tm));
        }
        std::mem::swap(&mut src, &mut dst);
        let m = src[1 + h];
        out[i] = if m != 0.0 {
            m
        } else if nb + nz > h {
            -0.0
        } else {
            0.0
        };
    }
}

/// General odd `w`: a sorted copy of the window, updated by binary-search
/// remove and insert (total order, so the result does not depend on history).
fn slide_sorted(x: &[f64], w: usize, out: &mut [f64], sorted: &mut Vec<f64>) {
    let n = out.len();
    if n == 0 {
        return;
    }
    let h = w / 2;
    sorted.clear();
    sorted.extend_from_slice(&x[..w]);
    sorted.sort_unstable_by(f64::total_cmp);
    out[0] = sorted[h];
    for i in 1..n {
        let old = x[i - 1];
        let new = x[i + w - 1];
        // `old` is in the window; Err cannot happen under a total order.
        let p = match sorted.binary_search_by(|v| v.total_cmp(&old)) {
            Ok(p) | Err(p) => p.min(w - 1),
        };
        let q = sorted.partition_point(|v| v.total_cmp(&new).is_lt());
        // Remove at p and insert at q with one shift.
        if q <= p {
            sorted.copy_within(q..p, q + 1);
            sorted[q] = new;
        } else {
            sorted.copy_within(p + 1..q, p);
            sorted[q - 1] = new;
        }
        out[i] = sorted[h];
    }
}

/// Exact median of `v` (reordered); even count: mean of the two middle.
pub(super) fn median_of(v: &mut [f64]) -> f64 {
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    v.sort_unstable_by(f64::total_cmp);
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted_median(v: &[f64]) -> f64 {
        let mut v = v.to_vec();
        median_of(&mut v)
    }

    /// All 0/1 inputs (0-1 principle for comparator networks) and all
    /// permutations of distinct values (for w ≤ 7).
    fn check_network(w: usize) {
        let mut x = vec![0.0; w];
        let mut sorted = Vec::new();
        let mut out = [0.0];
        for bits in 0u32..(1 << w) {
            for (k, v) in x.iter_mut().enumerate() {
                *v = ((bits >> k) & 1) as f64;
            }
            centred_medians(&x, w, &mut out, &mut sorted);
            assert_eq!(out[0], sorted_median(&x), "w={w} bits={bits:b}");
        }
        if w <= 7 {
            let mut perm: Vec<usize> = (0..w).collect();
            // Heap's algorithm.
            let mut c = vec![0usize; w];
            let mut check = |p: &[usize]| {
                let x: Vec<f64> = p.iter().map(|&k| k as f64).collect();
                centred_medians(&x, w, &mut out, &mut sorted);
                assert_eq!(out[0], (w / 2) as f64, "w={w} perm={p:?}");
            };
            check(&perm);
            let mut i = 0;
            while i < w {
                if c[i] < i {
                    if i % 2 == 0 {
                        perm.swap(0, i);
                    } else {
                        perm.swap(c[i], i);
                    }
                    check(&perm);
                    c[i] += 1;
                    i = 0;
                } else {
                    c[i] = 0;
                    i += 1;
                }
            }
        }
    }

    /// The dispatched medians (AVX2 where the processor has it) are the
    /// loops compiled here for the baseline (SSE2), bit for bit: every
    /// path, with ties and signed zeros.
    #[test]
    fn dispatched_medians_are_the_baseline_bits() {
        let x: Vec<f64> = (0..3000u64)
            .map(|i| {
                let h = i.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 40;
                match h % 5 {
                    0 => 0.0,
                    1 => -0.0,
                    _ => (h % 97) as f64 - 48.0,
                }
            })
            .collect();
        let mut sorted = Vec::new();
        for w in (1..=LINEAR_MAX + 6).step_by(2) {
            let n = x.len() + 1 - w;
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            centred_medians(&x, w, &mut a, &mut sorted);
            centred_medians_lanes(&x, w, &mut b, &mut sorted);
            let bits = |v: &[f64]| v.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "w={w}");
        }
    }

    #[test]
    fn networks_are_exact() {
        for w in [3, 5, 7, 9, 11, 13, 15] {
            check_network(w);
        }
    }

    /// The paired path of W = 11, 13, 15 (two outputs from W + 1 samples)
    /// on all 0-1 inputs, then long runs across its chunks, with an odd
    /// last output, on values with many ties.
    #[test]
    fn paired_networks_are_exact() {
        let mut sorted = Vec::new();
        for w in [11, 13, 15] {
            let mut x = vec![0.0; w + 1];
            let mut out = [0.0; 2];
            for bits in 0u32..(1 << (w + 1)) {
                for (k, v) in x.iter_mut().enumerate() {
                    *v = ((bits >> k) & 1) as f64;
                }
                centred_medians(&x, w, &mut out, &mut sorted);
                assert_eq!(out[0], sorted_median(&x[..w]), "w={w} bits={bits:b}");
                assert_eq!(out[1], sorted_median(&x[1..]), "w={w} bits={bits:b}");
            }
            let x: Vec<f64> = (0..700).map(|i| ((i * 7919) % 23) as f64 - 11.0).collect();
            for len in [w, w + 1, w + 2, w + 255, w + 256, w + 257, 700] {
                let x = &x[..len];
                let mut out = vec![0.0; len - w + 1];
                centred_medians(x, w, &mut out, &mut sorted);
                for (k, o) in out.iter().enumerate() {
                    assert_eq!(*o, sorted_median(&x[k..k + w]), "w={w} len={len} k={k}");
                }
            }
        }
    }

    #[test]
    fn sliding_sorted_window_matches_sort() {
        let x: Vec<f64> = (0..300)
            .map(|i| (((i * 7919) % 97) as f64 - 48.0) * if i % 5 == 0 { 0.0 } else { 1.0 })
            .collect();
        for w in [1, 3, 11, 13, 21, 51, 63, 65] {
            let mut out = vec![0.0; x.len() - w + 1];
            slide_sorted(&x, w, &mut out, &mut Vec::new());
            for (k, o) in out.iter().enumerate() {
                assert_eq!(*o, sorted_median(&x[k..k + w]), "w={w} k={k}");
            }
            if w <= LINEAR_MAX {
                let mut lin = vec![0.0; out.len()];
                slide_minmax(&x, w, &mut lin);
                let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&lin), bits(&out), "w={w}");
            }
        }
    }

    /// The min/max sorted window of every `w ≤ LINEAR_MAX`, bit for bit
    /// against sorting (so also the sign of zero medians), on data with
    /// ties, `−0.0` and `+0.0`; a NaN does not panic any path.
    #[test]
    fn minmax_window_matches_sort_bitwise() {
        let x: Vec<f64> = (0..400)
            .map(|i| match (i * 7919) % 11 {
                0 | 1 => -0.0,
                2 | 3 => 0.0,
                r => r as f64 - 7.0,
            })
            .collect();
        for w in (1..=LINEAR_MAX).step_by(2) {
            let mut out = vec![0.0; x.len() - w + 1];
            slide_minmax(&x, w, &mut out);
            for (k, o) in out.iter().enumerate() {
                let want = sorted_median(&x[k..k + w]);
                assert_eq!(o.to_bits(), want.to_bits(), "w={w} k={k}");
            }
        }
        let mut x = x;
        x[200] = f64::NAN;
        for w in (1..=2 * LINEAR_MAX + 1).step_by(2) {
            assert_eq!(super::super::moving_median(&x, w).unwrap().len(), x.len());
        }
    }
}
