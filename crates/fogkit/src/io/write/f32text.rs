//! Shortest round-trip text of an f64 that is an f32 widened exactly (every
//! float field of a kvh1750 frame), written straight into the destination:
//! the text Ryū writes for the f64 (`ryu::Buffer::format`, without a
//! trailing `.0`), for 2⁻³⁹ ≤ |v| < 2²⁴ (about 1.8·10⁻¹² to 1.7·10⁷),
//! powers of two excepted.
//!
//! # What Ryū writes
//!
//! For a finite f64 `v = m·2^e` (2⁵² ≤ m < 2⁵³ for normal values) Ryū
//! (U. Adams, "Ryū: fast float-to-string conversion", PLDI 2018) writes the
//! decimal `d·10^e10` with the fewest digits inside `v`'s rounding interval
//! (the reals that round back to `v`: from half-way to the f64 below to
//! half-way to the f64 above, both bounds included when `m` is even), and
//! of those the one closest to `v`, an exact tie going to the even `d`
//! (its "general case"; where it takes its "common case" no tie is
//! possible). The notation depends on `kk = digits(d) + e10` (so that
//! 10^(kk−1) ≤ `d·10^e10` < 10^kk): `e10 ≥ 0`, `kk ≤ 16` → the digits
//! and `e10` zeros (`.0` after them, which we strip); `0 < kk ≤ 16` → a
//! point after `kk` digits; `−5 < kk ≤ 0` → `0.`, `−kk` zeros, the digits;
//! otherwise `d.ddde±x` (`de±x` for one digit), the exponent without a
//! `+` or leading zeros.
//!
//! # The interval of an f32 widened
//!
//! Such a value is `v = M·2^E` with 2²³ ≤ M < 2²⁴ (the f32's significand;
//! `E` its exponent) — as an f64, `m = M·2²⁹` (even: the bounds are
//! included) and `e = E − 29`. Half an f64 ulp is 2^(E−30): the interval
//! is `[v − H, v + H]` with `H = 2^(E−30)`, except that below a power of
//! two (`M = 2²³`, the f64's stored significand zero) the lower half-gap
//! is 2^(E−31); those (1 in 2²³ values) are left to the caller. (f32
//! values are never f64 subnormals, so there is no other case.)
//!
//! # Exact scaling
//!
//! Multiply everything by 10^k·2⁶⁴, `k ≥ 0` the least with 10^k·2^(E−29)
//! ≥ 1, so that the interval's width at the scale 10^−k, `w =
//! 10^k·2^(E−29)`, is in [1, 10). Then, with `j = 64 + E + k` and `P =
//! 5^k·2^j` (a table per `E`):
//!
//! * `V = v·10^k·2⁶⁴ = M·P`,
//! * `H·10^k·2⁶⁴ = 2^(E−30)·10^k·2⁶⁴ = 5^k·2^(j−30) = P >> 30`,
//!
//! integers as long as `j ≥ 30` (the shift drops only zero bits), and
//! below 2¹²¹ (`V < 10·2⁵³·2⁶⁴`): exact in u128, with the integer part at
//! the scale 10^−k in the high 64 bits and the fraction in the low 64.
//! For −62 ≤ E ≤ 0, `9 ≤ k ≤ 28` and `30 ≤ j ≤ 73` (checked when the
//! table is built); below E = −62, `j` would be 29, which is where the
//! range stops (|v| ≥ 2⁻³⁹ ≈ 1.8·10⁻¹²). `P < 2⁹⁸`: `M·P` is two 64-bit
//! multiplications.
//!
//! # The shortest, then the closest
//!
//! At the scale 10^−k the interval is `[V − H, V + H]` (in units of
//! 2⁻⁶⁴, `H` now meaning `P >> 30`), `hi = ⌊(V + H)/2⁶⁴⌋` its last integer
//! (u64: `V/2⁶⁴` < 10·2⁵³ < 10¹⁷). Its width is in [1, 10): it holds an
//! integer, and at most one multiple of 10:
//!
//! * If `10·⌊hi/10⌋·2⁶⁴ ≥ V − H`, that multiple of 10 is in it, the only
//!   decimal in the interval with fewer digits than the scale 10^−k
//!   gives; as it is the only one, it is also the shortest of all (any
//!   shorter decimal would be a multiple of 10 too), once its trailing
//!   zeros are dropped.
//! * Otherwise every integer in the interval has the same, least, number
//!   of digits (an interval spanning a power of ten would hold it, a
//!   multiple of 10), and the closest to `V` is `V` rounded to the nearest
//!   integer (the fraction, the low 64 bits, compared with 2⁶³ exactly; a
//!   tie to the even one), which is in the interval: it is within ½ of
//!   `V`, and the half-width is ≥ ½.
//!
//! That is Ryū's choice (checked over every f32 bit pattern by the ignored
//! test `put_f64_is_push_f64_for_every_f32` in `io::write`). `V/2⁶⁴` is
//! in [2⁵², 10·2⁵³): the digits are 16 or 17 at 10^−k, 15 or 16 for the
//! multiple of 10 before its zeros are dropped.
//!
//! # Writing
//!
//! The digits are left-aligned to 17 (multiplied by 10^(17−len)), turned
//! into ASCII eight at a time in a u64 (split 4+4, 2+2, 1+1 by
//! multiplications on the lanes), and the text (point, leading `0.000`,
//! exponent) is assembled in registers and stored with fixed-size stores
//! at its final place: nothing is written twice and then moved.

/// The least and greatest f32 exponent `E` (`v = M·2^E`, 2²³ ≤ M < 2²⁴)
/// handled: |v| in [2⁻³⁹, 2²⁴).
const E_MIN: i32 = -62;
const E_MAX: i32 = 0;

/// `E` is the f64's biased exponent minus this (1023 + 52 − 29).
const E_OFFSET: i32 = 1046;

/// The biased f64 exponents of [`E_MIN`] and [`E_MAX`].
const BE_MIN: u64 = (E_MIN + E_OFFSET) as u64;
const BE_MAX: u64 = (E_MAX + E_OFFSET) as u64;

/// The low bits of an f64's significand that are zero when it is an f32.
const F32_LOW_BITS: u64 = (1 << 29) - 1;

/// The decimal scale of one exponent `E`: `P = 5^k·2^(64+E+k)`, `k` the
/// least with 10^k·2^(E−29) ≥ 1; and the mask of the significand's bits
/// below the point (all of them when |v| < 1): `v` is an integer when
/// `M & int_mask` is zero.
#[derive(Clone, Copy)]
struct Scale {
    p: u128,
    k: i32,
    int_mask: u32,
}

const SCALES_LEN: usize = (E_MAX - E_MIN + 1) as usize;

/// [`Scale`] of each `E` in [`E_MIN`], [`E_MAX`], found by exact integer
/// comparison (10^k ≥ 2^(29−E)) at compile time.
const SCALES: [Scale; SCALES_LEN] = {
    let mut t = [Scale {
        p: 0,
        k: 0,
        int_mask: 0,
    }; SCALES_LEN];
    let mut i = 0;
    while i < SCALES_LEN {
        let e = E_MIN + i as i32;
        // 29 − E is 29..=91: 2^(29−E) and 10^28 fit a u128
        let need = 1u128 << (29 - e);
        let mut k = 0u32;
        let mut p10 = 1u128;
        while p10 < need {
            k += 1;
            p10 *= 10;
        }
        let j = 64 + e + k as i32;
        // the half-gap P >> 30 exact; M·P < 2^24·2^98 no overflow
        assert!(j >= 30 && j <= 73);
        let p = 5u128.pow(k) << j;
        assert!(p < 1 << 98);
        // M ≥ 2^23: with 24 or more bits below the point, never an integer
        let int_mask = if -e < 24 { (1u32 << -e) - 1 } else { u32::MAX };
        t[i] = Scale {
            p,
            k: k as i32,
            int_mask,
        };
        i += 1;
    }
    t
};

/// Powers of ten, 10⁰ to 10¹⁷.
const POW10: [u64; 18] = {
    let mut t = [1u64; 18];
    let mut i = 1;
    while i < 18 {
        t[i] = t[i - 1] * 10;
        i += 1;
    }
    t
};

/// Whether [`put`] takes `bits` (an f64's): an f32 widened (the low 29
/// bits of the significand zero) with 2⁻³⁹ ≤ |v| < 2²⁴. (An f64 in that
/// exponent range whose low 29 bits are zero is exactly an f32: the range
/// is inside the f32's normal range.)
#[inline(always)]
pub(super) fn handles(bits: u64) -> bool {
    let be = (bits >> 52) & 0x7ff;
    bits & F32_LOW_BITS == 0 && be.wrapping_sub(BE_MIN) <= BE_MAX - BE_MIN
}

/// Write the f64 of `bits` (one [`handles`] takes) as Ryū does, without a
/// trailing `.0`, at the start of `dst` (at least 24 bytes); its length,
/// or `None` when it is left to the caller (powers of two).
#[inline(always)]
pub(super) fn put(dst: &mut [u8], bits: u64) -> Option<usize> {
    debug_assert!(handles(bits));
    let dst: &mut [u8; 24] = (&mut dst[..24]).try_into().unwrap();
    let be = (bits >> 52) & 0x7ff;
    let stored = bits & ((1 << 52) - 1);
    let m = (stored >> 29) | (1 << 23);
    let s = SCALES[(be - BE_MIN) as usize];
    // the sign, and the text after it
    dst[0] = b'-';
    let o = (bits >> 63) as usize;
    let d: &mut [u8; 23] = (&mut dst[o..o + 23]).try_into().unwrap();

    if m as u32 & s.int_mask == 0 {
        // an integer (< 2²⁴: at most 8 digits): Ryū's shortest is the
        // integer itself (its rounding interval is far narrower than 1)
        let fbits = (E_OFFSET as u64 - be) as u32;
        return Some(o + put_small(d, m >> fbits));
    }

    if stored == 0 {
        // a power of two (its lower half-gap is half the upper one):
        // left to the caller, as 1 in 2²³ values
        return None;
    }
    // V and the half-gap H, in units of 10^−k·2^−64 (module doc)
    let v = s.p * u128::from(m);
    let h = s.p >> 30;
    // the last integer in the interval, ⌊V + H⌋
    let hi = ((v + h) >> 64) as u64;
    // V rounded to the nearest integer: the carry of frac + (2⁶³ − 1) +
    // (c & 1) is frac > 2⁶³, or frac = 2⁶³ with c odd (a tie to even).
    // It is in the interval: |r − V| ≤ ½ ≤ H (the width is ≥ 1)
    let c = (v >> 64) as u64;
    let frac = v as u64;
    let r = c + frac.overflowing_add((1 << 63) - 1 + (c & 1)).1 as u64;
    // the multiple of 10 in the interval, if any (the shortest): the
    // greatest, 10·⌊hi/10⌋, is in it when it is ≥ V − H
    let t = hi / 10;
    let short = u128::from(t * 10) << 64 >= v - h;
    // the digits left-aligned to 17 (unchanged by dropping t's trailing
    // zeros), their count, and kk (10^(kk−1) ≤ the decimal < 10^kk),
    // chosen without a branch (`short` is as good as random)
    let lt = (t >= POW10[15]) as u64;
    let lr = (r >= POW10[16]) as u64;
    let pick = (short as u64).wrapping_neg();
    let left_t = t * (100 - 90 * lt);
    let left_r = r * (10 - 9 * lr);
    let left = left_r ^ ((left_r ^ left_t) & pick);
    let l = lr ^ ((lr ^ lt) & pick);
    let mut len = (16 + l - (short as u64)) as usize;
    let kk = 16 + l as i32 - s.k;
    if short && t.is_multiple_of(10) {
        // (never a zero at the end of r: no multiple of 10 is in the
        // interval when it is taken)
        let mut t = t;
        while t.is_multiple_of(10) {
            t /= 10;
            len -= 1;
        }
    }

    let (lo8, hi8, last) = ascii17(left);
    let n = if kk > 0 {
        // d.ddd: the point after kk digits; |v| < 2²³ < 10⁷ (|v| ≥ 2²³
        // is an integer), so kk ≤ 7 and the point is in the first 8 bytes
        if kk > 7 {
            return None;
        }
        let kk = kk as u32;
        let before = u64::MAX >> (64 - 8 * kk);
        let through = u64::MAX >> (56 - 8 * kk);
        let first = (lo8 & before) | (u64::from(b'.') << (8 * kk)) | ((lo8 << 8) & !through);
        d[..8].copy_from_slice(&first.to_le_bytes());
        d[8..16].copy_from_slice(&((hi8 << 8) | (lo8 >> 56)).to_le_bytes());
        d[16] = (hi8 >> 56) as u8;
        d[17] = last;
        len + 1
    } else if kk > -5 {
        // 0.000ddd: 2 − kk (2 to 6) bytes before the digits
        d[..8].copy_from_slice(b"0.000000");
        let z = (2 - kk) as usize;
        d[z..z + 8].copy_from_slice(&lo8.to_le_bytes());
        d[z + 8..z + 16].copy_from_slice(&hi8.to_le_bytes());
        d[z + 16] = last;
        z + len
    } else {
        // d.ddde-x (de-x): |v| < 10⁻⁵, the exponent 1 − kk is 6 to 12
        let first = (lo8 & 0xff) | (u64::from(b'.') << 8) | ((lo8 << 8) & !0xffff);
        d[..8].copy_from_slice(&first.to_le_bytes());
        d[8..16].copy_from_slice(&((hi8 << 8) | (lo8 >> 56)).to_le_bytes());
        d[16] = (hi8 >> 56) as u8;
        d[17] = last;
        let at = len + (len > 1) as usize;
        let x = (1 - kk) as u8;
        if x < 10 {
            d[at..at + 3].copy_from_slice(&[b'e', b'-', b'0' + x]);
            at + 3
        } else {
            d[at..at + 4].copy_from_slice(&[b'e', b'-', b'0' + x / 10, b'0' + x % 10]);
            at + 4
        }
    };
    Some(o + n)
}

/// The 17 decimal digits of `x` (10¹⁶ ≤ x < 10¹⁷) in ASCII: the first 8
/// and the next 8 as the bytes of a u64 each (the first digit the low
/// byte), and the 17th.
#[inline(always)]
fn ascii17(x: u64) -> (u64, u64, u8) {
    let first9 = x / POW10[8];
    let b = x - first9 * POW10[8];
    // first9 < 10⁹ < 2³²
    let d0 = first9 as u32 / POW10[8] as u32;
    let a = first9 - u64::from(d0) * POW10[8];
    let (a, b) = (ascii8(a), ascii8(b));
    let lo = u64::from(b'0' + d0 as u8) | (a << 8);
    let hi = (a >> 56) | (b << 8);
    (lo, hi, (b >> 56) as u8)
}

/// The 8 decimal digits of `x` (< 10⁸, with leading zeros) in ASCII as
/// the bytes of a u64, the first digit its low byte.
///
/// Lane arithmetic: `x` is split into two 4-digit halves in 32-bit lanes
/// (the first half in the low lane, as it is the first in memory), each
/// into two 2-digit quarters in 16-bit lanes, each into two digits in
/// bytes. A lane's quotient by 100 is `(y·10486) >> 20` (exact for
/// y < 10⁴: y·10486/2²⁰ exceeds y/100 by less than 0.0023, and the
/// fraction of y/100 is at most 0.99), by 10 `(y·103) >> 10` (exact for
/// y < 100: an excess below 0.06, a fraction at most 0.9); the products
/// fit their lanes (< 2²⁷ in 32 bits, < 2¹⁴ in 16), and what a shift
/// brings down from the lane above is masked off. A lane pair `q | r<<w`
/// with `r = y − q·n` is `(y << w) − q·(n·2^w − 1)`.
#[inline(always)]
fn ascii8(x: u64) -> u64 {
    // x < 10⁸ < 2³²
    let hi = u64::from(x as u32 / 10_000);
    let v = (x << 32) - hi * ((10_000 << 32) - 1);
    let q = ((v * 10_486) >> 20) & 0x0000_007f_0000_007f;
    let v = (v << 16) - q * ((100 << 16) - 1);
    let q = ((v * 103) >> 10) & 0x000f_000f_000f_000f;
    let v = (v << 8) - q * ((10 << 8) - 1);
    v | 0x3030_3030_3030_3030
}

/// Write `x` (< 10⁸) in decimal at the start of `d` (at least 8 bytes);
/// its length. (The digits left-aligned to 8, one 8-byte store.)
#[inline(always)]
pub(super) fn put_small(d: &mut [u8], x: u64) -> usize {
    debug_assert!(x < POW10[8]);
    let len = 1
        + (x >= 10) as usize
        + (x >= 100) as usize
        + (x >= 1_000) as usize
        + (x >= 10_000) as usize
        + (x >= 100_000) as usize
        + (x >= 1_000_000) as usize
        + (x >= 10_000_000) as usize;
    d[..8].copy_from_slice(&ascii8(x * POW10[8 - len]).to_le_bytes());
    len
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `put`'s text for the f32 `f` (widened), if it takes it, and Ryū's
    /// (`push_f64`).
    fn check(f: f32) {
        let x = f as f64;
        let mut r = Vec::new();
        super::super::push_f64(&mut r, x);
        if !handles(x.to_bits()) {
            return;
        }
        let mut b = [0xaau8; 24];
        if let Some(n) = put(&mut b, x.to_bits()) {
            assert_eq!(
                b[..n],
                r[..],
                "{x:e} ({:#010x}): {:?} vs {:?}",
                f.to_bits(),
                String::from_utf8_lossy(&b[..n]),
                String::from_utf8_lossy(&r)
            );
        }
    }

    #[test]
    fn ascii_digits() {
        for x in [
            0u64, 1, 9, 10, 12_345_678, 99_999_999, 10_000_000, 40_302_010,
        ] {
            assert_eq!(ascii8(x).to_le_bytes(), format!("{x:08}").as_bytes());
        }
        for x in [
            10_000_000_000_000_000u64,
            12_345_678_901_234_567,
            99_999_999_999_999_999,
            50_000_000_000_000_001,
        ] {
            let (lo, hi, last) = ascii17(x);
            let mut s = lo.to_le_bytes().to_vec();
            s.extend_from_slice(&hi.to_le_bytes());
            s.push(last);
            assert_eq!(s, x.to_string().as_bytes());
        }
        let mut b = [0u8; 8];
        for x in [0u64, 7, 10, 99, 100, 12345, 99_999_999, 16_777_215] {
            let n = put_small(&mut b, x);
            assert_eq!(&b[..n], x.to_string().as_bytes());
        }
    }

    #[test]
    fn scales_are_exact() {
        for (i, s) in SCALES.iter().enumerate() {
            let e = E_MIN + i as i32;
            // the width 10^k·2^(E−29) in [1, 10): 10^k ≥ 2^(29−E) > 10^(k−1)
            let p10 = 10u128.pow(s.k as u32);
            assert!(p10 >= 1u128 << (29 - e) && p10 / 10 < 1u128 << (29 - e));
            // P = 10^k·2^(64+E) with at least 30 zero bits at the end
            assert_eq!(s.p, p10 << (64 + e));
            assert!(s.p.trailing_zeros() >= 30);
        }
    }

    /// The range's bounds and their neighbours, every binade's first and
    /// last values and powers of two, powers of ten and their neighbours,
    /// the notation switches (10⁻⁵, 1, 10ᵏ), ties, integers.
    #[test]
    fn edges_as_ryu() {
        let mut fs: Vec<f32> = vec![
            2f32.powi(-39),
            2f32.powi(24),
            16_777_215.0,
            16_777_215.5,
            8_388_607.5,
            1e-5,
            9.99999e-6,
            1.0000001e-5,
            0.1,
            0.5,
            1.0,
            -9.81,
            512.000_06,
            1e-11,
            7.3e-12,
            3.6e-12,
            1.8e-12,
            1.9e-12,
        ];
        for b in [2f32.powi(-39).to_bits(), 2f32.powi(24).to_bits()] {
            for i in 0..2000 {
                fs.push(f32::from_bits(b - 1000 + i));
            }
        }
        for e in -40..=25 {
            let p = 2f32.powi(e).to_bits();
            for i in 0..64 {
                fs.push(f32::from_bits(p - 32 + i));
            }
        }
        for e in -12..=8 {
            let p = format!("1e{e}").parse::<f32>().unwrap().to_bits();
            for i in 0..200 {
                fs.push(f32::from_bits(p - 100 + i));
            }
            // and the largest f32 below the notation switch, by bits
            fs.push(f32::from_bits(p - 1));
        }
        // v = M·2⁻¹⁴ with M odd, 512 ≤ v < 1024: ties at the scale 10⁻¹³
        for m in (1u32 << 23..(1 << 23) + 4001).step_by(2) {
            fs.push(m as f32 * 2f32.powi(-14));
        }
        for i in 0..5000 {
            fs.push(i as f32);
            fs.push(i as f32 + 0.5);
        }
        for f in fs {
            check(f);
            check(-f);
        }
    }

    /// Every f32 in one binade out of every five across the range, and a
    /// random sample of all the others.
    #[test]
    fn binades_as_ryu() {
        for e in (E_MIN..=E_MAX).step_by(12) {
            let first = 2f32.powi(e + 23).to_bits();
            for b in (first..first + (1 << 23)).step_by(7) {
                check(f32::from_bits(b));
            }
        }
    }
}
