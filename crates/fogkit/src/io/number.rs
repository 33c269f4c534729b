//! Fast, exact parsing of decimal numbers from bytes.
//!
//! The fast path is Clinger's: a decimal with at most 19 significant digits
//! whose integer mantissa `m` is at most 2^53 and whose decimal exponent `e`
//! satisfies |e| ≤ 22 is `m · 10^e` or `m / 10^-e` computed with one
//! correctly rounded IEEE operation on two exact operands, hence itself
//! correctly rounded (W. D. Clinger, "How to read floating point numbers
//! accurately", PLDI 1990). Everything else (long mantissas, big exponents,
//! `nan`, `inf`) goes to the standard library's correctly rounded parser, so
//! the result is always the same as `str::parse::<f64>`.

/// Exact powers of ten 10^0 ..= 10^22 (all representable in an f64).
pub(crate) const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Parse a number written like Rust's `f64::from_str` accepts it
/// (`1`, `-2.5`, `.5`, `3.`, `1e-7`, `+4E3`, `nan`, `inf`, `-infinity`),
/// without surrounding spaces. `None` when the bytes are not a number.
///
/// The result is bit-for-bit what `str::parse::<f64>` returns.
///
/// # Examples
/// ```
/// use fogkit::io::parse_f64;
/// assert_eq!(parse_f64(b"-12.5e1"), Some(-125.0));
/// assert_eq!(parse_f64(b"0.1"), Some(0.1));
/// assert_eq!(parse_f64(b"12,5"), None);
/// assert!(parse_f64(b"nan").unwrap().is_nan());
/// ```
#[inline]
pub fn parse_f64(s: &[u8]) -> Option<f64> {
    if let Some(v) = parse_fast(s) {
        return Some(v);
    }
    parse_slow(s)
}

#[inline(never)]
pub(crate) fn parse_slow(s: &[u8]) -> Option<f64> {
    std::str::from_utf8(s).ok()?.parse::<f64>().ok()
}

/// Clinger's fast path; `None` means "not handled here" (which includes
/// "not a number": the slow path then decides).
#[inline]
pub(crate) fn parse_fast(s: &[u8]) -> Option<f64> {
    parse_fast_prefix(s).and_then(|(v, len)| (len == s.len()).then_some(v))
}

/// The number at the start of `s` as [`parse_fast`] reads it: its value
/// and its length `n`. Where `s[n]` is not a byte the scan takes on (a
/// digit, `.`, `e`, `E`), the value is `parse_fast(&s[..n])`: the scan
/// reads the same bytes and stops at the same place. `None` where those
/// bytes are not a number `parse_fast` takes.
///
/// Always inlined: as a call (the `#[inline]` hint was not taken), the
/// one-column loop of `io::text` spent about 40 ns a line in it and
/// around it; inlined there, a one-column CSV → f64le run takes 20 % less
/// CPU (BENCHMARKS.md, "session 8").
#[inline(always)]
pub(crate) fn parse_fast_prefix(s: &[u8]) -> Option<(f64, usize)> {
    let n = s.len();
    let mut i = 0;
    let neg = match s.first()? {
        b'-' => {
            i = 1;
            true
        }
        b'+' => {
            i = 1;
            false
        }
        _ => false,
    };
    let mut m: u64 = 0;
    let int_start = i;
    while i < n {
        let d = s[i].wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        m = m.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    let int_digits = i - int_start;
    let mut frac_digits = 0;
    if i < n && s[i] == b'.' {
        i += 1;
        let frac_start = i;
        while i < n {
            let d = s[i].wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            m = m.wrapping_mul(10).wrapping_add(u64::from(d));
            i += 1;
        }
        frac_digits = i - frac_start;
    }
    let digits = int_digits + frac_digits;
    if digits == 0 || digits > 19 {
        return None;
    }
    let mut e = -(frac_digits as i64);
    if i < n && (s[i] | 0x20) == b'e' {
        i += 1;
        let exp_neg = match s.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let exp_start = i;
        let mut x: i64 = 0;
        while i < n && s[i].is_ascii_digit() {
            x = x * 10 + i64::from(s[i] - b'0');
            i += 1;
            if i - exp_start > 5 {
                return None;
            }
        }
        if i == exp_start {
            return None;
        }
        e += if exp_neg { -x } else { x };
    }
    let v = if m == 0 {
        0.0
    } else {
        if m > (1u64 << 53) {
            return None;
        }
        let f = m as f64;
        if e == 0 {
            f
        } else if (1..=22).contains(&e) {
            f * POW10[e as usize]
        } else if (-22..0).contains(&e) {
            f / POW10[(-e) as usize]
        } else {
            return None;
        }
    };
    Some((if neg { -v } else { v }, i))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(s: &str) {
        let want = s.parse::<f64>().ok();
        let got = parse_f64(s.as_bytes());
        match (want, got) {
            (Some(a), Some(b)) => assert!(
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                "{s}: {a} vs {b}"
            ),
            (None, None) => {}
            _ => panic!("{s}: std {want:?}, ours {got:?}"),
        }
    }

    #[test]
    fn agrees_with_std_on_edge_cases() {
        for s in [
            "0",
            "-0",
            "+0",
            "0.0",
            "-0.0",
            "1",
            "-1",
            "1.",
            ".5",
            "-.5",
            ".",
            "-",
            "+",
            "",
            "e5",
            "1e",
            "1e+",
            "1e-",
            "1e5",
            "1E5",
            "1e-5",
            "1e22",
            "1e23",
            "1e-22",
            "1e-23",
            "9007199254740992",
            "9007199254740993",
            "9999999999999999999",
            "99999999999999999999",
            "0.1",
            "0.3",
            "123.456",
            "-2.29",
            "2.30",
            "1e999999",
            "1e-999999",
            "0e999999",
            "nan",
            "NaN",
            "inf",
            "-inf",
            "Infinity",
            "12,5",
            "1 2",
            "0x10",
            "1_000",
            "1.5.2",
            "--1",
            "1e5.5",
            "00000000000000000001",
            "0.0000000000000000001",
            "4.9e-324",
            "1.7976931348623157e308",
        ] {
            same(s);
        }
    }

    #[test]
    fn agrees_with_std_on_pseudo_random_decimals() {
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let digits = (x % 10_000_000_000_000) as i64 - 5_000_000_000_000;
            let scale = ((x >> 50) % 40) as i32 - 20;
            let s = format!("{digits}e{scale}");
            same(&s);
            let s = format!("{}", f64::from_bits(x));
            same(&s);
            let frac = (x >> 20) % 1_000_000;
            same(&format!("{}.{frac:06}", (x >> 44) as i64 - 500));
        }
    }
}
