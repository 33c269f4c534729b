//! The median selection networks, each written once as a list of
//! comparators and expanded by `networks!` into branch-free code.
//!
//! **How a network is described.** A network on `n` inputs `p[0 … n)` is a
//! sequence of steps on pairs of lines, then the output:
//!
//! * `cx(i, j)`: compare-exchange, `(p[i], p[j]) = (min, max)` of the two;
//! * `lo(i, j)`: `p[i] = min(p[i], p[j])`, a comparator whose maximum is
//!   never used (`p[j]` is left as it was);
//! * `hi(i, j)`: `p[j] = max(p[i], p[j])`, a comparator whose minimum is
//!   never used;
//! * `=> lo(i, j)` or `=> hi(i, j)`: the median, one value; `=> cx(i, j)`:
//!   the two middle values `(a, b)`, `a ≤ b`, of an even count.
//!
//! So in every step the smaller value goes to the first line named and the
//! larger to the second. `networks!` turns each step into one statement
//! on a local `[f64; n]` with constant indices (the compiler keeps the
//! lines in registers; no branches, no bounds checks), in the order
//! written, with the argument order of [`cx`], [`lo`] and [`hi`] as given.
//! That order is part of the description: with ties between `−0.0` and
//! `+0.0` it decides which zero comes out, so these lists reproduce the
//! earlier hand-written functions statement for statement and hence bit
//! for bit.
//!
//! **Where they come from.** Median of 5, 7 and 9: Devillard (1998, "Fast
//! median search: an ANSI C implementation"; the 9 after Paeth, "Median
//! finding on a 3×3 grid", Graphics Gems 1990). The median of 11, 13, 15
//! and the two middle values of 10, 12, 14 (the paired networks of
//! [`super::medians`], for two neighbouring windows at once) were derived
//! from published sorting networks for 10 … 16 inputs (Knuth, TAOCP vol. 3
//! §5.3.4; Dobbelaere's list of smallest known networks): keep only the
//! comparators that reach the wanted outputs (a comparator with one output
//! used becomes a single `lo` or `hi`), also with one or two inputs fixed
//! at ±∞, then drop comparators greedily while the exhaustive 0-1 check
//! still passes. The smallest result per size is used.
//!
//! **How they are checked.** The unit tests below run every network on
//! all `2ⁿ` inputs of 0s and 1s and compare each output (both middles of
//! the paired ones) with a sort. By the 0-1 principle (Knuth §5.3.4,
//! Theorem Z; it holds for selection networks too, since `min` and `max`
//! commute with monotone maps) that proves the network for all inputs. The
//! tests also compare with a sort on random `f64` inputs with and without
//! ties. An index out of range is a compile error (a constant index into
//! an array). `super::medians`' tests check the sliding loops built on
//! them.

/// Compare-exchange: `(min, max)`, branch-free for finite values (`b`
/// first on a tie).
#[inline(always)]
pub(super) fn cx(a: f64, b: f64) -> (f64, f64) {
    if a < b {
        (a, b)
    } else {
        (b, a)
    }
}

/// `min(a, b)`, branch-free (`b` on a tie).
#[inline(always)]
pub(super) fn lo(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// `max(a, b)`, branch-free (`a` on a tie).
#[inline(always)]
pub(super) fn hi(a: f64, b: f64) -> f64 {
    if a < b {
        b
    } else {
        a
    }
}

/// Expand network descriptions (see the [module docs](self)) into
/// `#[inline(always)] pub(super) fn name(p: [f64; n]) -> f64` (or
/// `-> (f64, f64)` for `=> cx`).
macro_rules! networks {
    ($(
        $(#[$doc:meta])*
        fn $name:ident([f64; $n:literal]) -> $ret:ty {
            $($op:ident($i:literal, $j:literal))*
            => $out:ident($oi:literal, $oj:literal)
        }
    )*) => {$(
        $(#[$doc])*
        #[inline(always)]
        pub(super) fn $name(p: [f64; $n]) -> $ret {
            let mut p = p;
            $(networks!(@step p $op($i, $j));)*
            networks!(@out p $out($oi, $oj))
        }
    )*};
    (@step $p:ident cx($i:literal, $j:literal)) => {
        ($p[$i], $p[$j]) = cx($p[$i], $p[$j])
    };
    (@step $p:ident lo($i:literal, $j:literal)) => {
        $p[$i] = lo($p[$i], $p[$j])
    };
    (@step $p:ident hi($i:literal, $j:literal)) => {
        $p[$j] = hi($p[$i], $p[$j])
    };
    (@out $p:ident cx($i:literal, $j:literal)) => { cx($p[$i], $p[$j]) };
    (@out $p:ident lo($i:literal, $j:literal)) => { lo($p[$i], $p[$j]) };
    (@out $p:ident hi($i:literal, $j:literal)) => { hi($p[$i], $p[$j]) };
}

networks! {
    /// Median of 3 (3 comparators: 1 exchange, 2 single min/max).
    fn med3([f64; 3]) -> f64 {
        cx(0, 1) lo(1, 2)
        => hi(0, 1)
    }

    /// Median of 5 (7 comparators: 3 exchanges, 4 single min/max; Devillard
    /// 1998, "Fast median search: an ANSI C implementation").
    fn med5([f64; 5]) -> f64 {
        cx(0, 1) cx(3, 4) hi(0, 3) lo(1, 4) cx(1, 2) lo(2, 3)
        => hi(1, 2)
    }

    /// Median of 7 (13 comparators: 7 exchanges, 6 single min/max; Devillard
    /// 1998).
    fn med7([f64; 7]) -> f64 {
        cx(0, 5) cx(0, 3) cx(1, 6) cx(2, 4) hi(0, 1) cx(3, 5) cx(2, 6) hi(2, 3) lo(3, 6)
        lo(4, 5) cx(1, 4) hi(1, 3)
        => lo(3, 4)
    }

    /// Median of 9 (19 comparators: 11 exchanges, 8 single min/max; Devillard
    /// 1998, after Paeth's "Median finding on a 3×3 grid", Graphics Gems
    /// 1990).
    fn med9([f64; 9]) -> f64 {
        cx(1, 2) cx(4, 5) cx(7, 8) cx(0, 1) cx(3, 4) cx(6, 7) cx(1, 2) cx(4, 5) cx(7, 8)
        hi(0, 3) lo(5, 8) cx(4, 7) hi(3, 6) hi(1, 4) lo(2, 5) lo(4, 7) cx(4, 2) hi(6, 4)
        => lo(4, 2)
    }

    /// The 5th and 6th smallest of 10 (25 comparators: 17 exchanges, 8 single
    /// min/max), pruned from a sorting network.
    fn mid10([f64; 10]) -> (f64, f64) {
        cx(0, 5) cx(1, 3) cx(2, 6) cx(4, 7) cx(8, 0) cx(2, 4) cx(3, 9) cx(6, 7) cx(0, 2)
        cx(1, 4) cx(3, 6) lo(7, 9) hi(8, 3) hi(0, 1) cx(2, 6) cx(5, 7) cx(1, 5) cx(3, 4)
        lo(6, 7) hi(1, 3) cx(2, 5) lo(4, 6) hi(2, 3) lo(4, 5)
        => cx(3, 4)
    }

    /// Median of 11 (26 comparators: 16 exchanges, 10 single min/max), pruned
    /// from a sorting network.
    fn med11([f64; 11]) -> f64 {
        cx(0, 8) cx(1, 7) cx(2, 5) cx(4, 6) cx(0, 4) cx(1, 2) cx(3, 9) cx(5, 7) cx(6, 8)
        hi(0, 1) cx(2, 4) cx(5, 6) cx(9, 10) cx(3, 4) cx(6, 9) lo(8, 10) hi(2, 6) hi(3, 5)
        lo(4, 9) lo(7, 8) lo(4, 7) cx(5, 6) cx(1, 4) hi(1, 5) lo(4, 6)
        => hi(4, 5)
    }

    /// The 6th and 7th smallest of 12 (31 comparators: 21 exchanges, 10 single
    /// min/max), pruned from a sorting network.
    fn mid12([f64; 12]) -> (f64, f64) {
        cx(0, 8) cx(1, 7) cx(2, 6) cx(3, 11) cx(4, 10) cx(5, 9) cx(0, 1) cx(2, 5) cx(3, 4)
        cx(6, 9) cx(7, 8) cx(10, 11) hi(0, 2) cx(1, 6) cx(5, 10) lo(9, 11) cx(1, 2) cx(4, 6)
        cx(5, 7) cx(9, 10) hi(1, 4) hi(3, 5) lo(6, 8) lo(7, 10) hi(2, 5) lo(6, 9) cx(4, 5)
        cx(6, 7) hi(4, 6) lo(5, 7)
        => cx(5, 6)
    }

    /// Median of 13 (34 comparators: 22 exchanges, 12 single min/max), pruned
    /// from a sorting network.
    fn med13([f64; 13]) -> f64 {
        cx(0, 1) cx(2, 8) cx(3, 6) cx(4, 11) cx(7, 9) cx(0, 3) cx(1, 6) cx(4, 7) cx(9, 11)
        cx(12, 5) hi(0, 4) cx(1, 7) cx(3, 9) lo(6, 11) cx(12, 4) cx(2, 3) cx(5, 9) cx(6, 8)
        cx(7, 10) hi(12, 2) cx(1, 5) cx(3, 7) cx(4, 6) lo(8, 9) hi(1, 4) cx(5, 7) lo(8, 10)
        hi(2, 3) lo(6, 8) hi(3, 4) cx(5, 6) hi(4, 5) lo(6, 7)
        => lo(5, 6)
    }

    /// The 7th and 8th smallest of 14 (43 comparators: 31 exchanges, 12 single
    /// min/max), pruned from a sorting network.
    fn mid14([f64; 14]) -> (f64, f64) {
        cx(0, 1) cx(2, 3) cx(4, 5) cx(8, 9) cx(10, 11) cx(12, 13) cx(0, 2) cx(1, 3) cx(4, 8)
        cx(5, 9) cx(10, 12) cx(11, 13) cx(0, 4) cx(3, 7) cx(5, 8) cx(6, 10) cx(9, 13)
        cx(11, 12) hi(0, 6) cx(1, 5) cx(3, 9) cx(4, 10) lo(7, 13) cx(8, 12) cx(2, 10)
        cx(3, 11) hi(4, 6) lo(7, 9) hi(1, 3) cx(2, 8) cx(5, 11) cx(6, 7) lo(10, 12) hi(2, 6)
        cx(3, 5) lo(7, 11) cx(8, 10) hi(3, 6) cx(5, 8) lo(7, 10) hi(5, 6) lo(7, 8)
        => cx(6, 7)
    }

    /// Median of 15 (46 comparators: 32 exchanges, 14 single min/max), pruned
    /// from a sorting network.
    fn med15([f64; 15]) -> f64 {
        cx(1, 2) cx(4, 14) cx(5, 8) cx(6, 13) cx(7, 12) cx(9, 11) cx(0, 14) cx(1, 5)
        cx(2, 8) cx(3, 7) cx(6, 9) cx(10, 12) cx(11, 13) cx(0, 7) cx(1, 6) cx(2, 9)
        cx(4, 10) cx(5, 11) cx(8, 13) cx(12, 14) cx(0, 6) cx(2, 4) cx(3, 5) cx(7, 11)
        cx(8, 10) cx(9, 12) lo(13, 14) hi(0, 3) hi(1, 2) cx(4, 7) cx(5, 9) cx(6, 8)
        lo(10, 11) lo(12, 13) hi(2, 3) hi(4, 6) cx(7, 9) lo(10, 12) hi(3, 5) cx(8, 10)
        hi(5, 6) cx(7, 8) lo(9, 10) hi(6, 7) lo(8, 9)
        => lo(7, 8)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `k`-th smallest of `v` (by sorting a copy).
    fn kth(v: &[f64], k: usize) -> f64 {
        let mut v = v.to_vec();
        v.sort_unstable_by(f64::total_cmp);
        v[k]
    }

    /// splitmix64, for reproducible random inputs.
    fn rng(seed: u64) -> impl FnMut() -> u64 {
        let mut s = seed;
        move || {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
    }

    /// `net` against the sorted ranks `ranks` (one output, or the two
    /// middles), on all `2ᴺ` 0/1 inputs and on random `f64` inputs: wide
    /// spread values, small integers (many ties) and signed zeros.
    fn check<const N: usize>(net: impl Fn([f64; N]) -> Vec<f64>, ranks: &[usize]) {
        let mut cases = 0usize;
        let mut one = |p: [f64; N], what: &str| {
            let got = net(p);
            for (&k, &g) in ranks.iter().zip(&got) {
                assert_eq!(g, kth(&p, k), "N={N} rank {k} of {p:?} ({what})");
            }
            cases += 1;
        };
        for bits in 0u32..1 << N {
            one(std::array::from_fn(|k| ((bits >> k) & 1) as f64), "0-1");
        }
        let mut r = rng(N as u64);
        for _ in 0..20_000 {
            let p = std::array::from_fn(|_| (r() >> 11) as f64 * 1e-10 - 4e5);
            one(p, "random");
            let p = std::array::from_fn(|_| (r() % 5) as f64 - 2.0);
            one(p, "ties");
            let p = std::array::from_fn(|_| match r() % 3 {
                0 => -0.0,
                1 => 0.0,
                _ => 1.0,
            });
            one(p, "zeros");
        }
        assert_eq!(cases, (1 << N) + 60_000);
    }

    #[test]
    fn median_networks_select_the_median() {
        check(|p| vec![med3(p)], &[1]);
        check(|p| vec![med5(p)], &[2]);
        check(|p| vec![med7(p)], &[3]);
        check(|p| vec![med9(p)], &[4]);
        check(|p| vec![med11(p)], &[5]);
        check(|p| vec![med13(p)], &[6]);
        check(|p| vec![med15(p)], &[7]);
    }

    #[test]
    fn paired_networks_select_both_middles() {
        let two = |(a, b): (f64, f64)| vec![a, b];
        check(|p| two(mid10(p)), &[4, 5]);
        check(|p| two(mid12(p)), &[5, 6]);
        check(|p| two(mid14(p)), &[6, 7]);
    }

    /// The primitives' tie rules, on which the sign of a zero median rests.
    #[test]
    fn primitives_on_ties() {
        let bits = |v: f64| v.to_bits();
        assert_eq!(bits(lo(0.0, -0.0)), bits(-0.0));
        assert_eq!(bits(hi(0.0, -0.0)), bits(0.0));
        let (a, b) = cx(0.0, -0.0);
        assert_eq!((bits(a), bits(b)), (bits(-0.0), bits(0.0)));
        assert_eq!(cx(2.0, 1.0), (1.0, 2.0));
    }
}
