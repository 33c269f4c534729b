//! Writing numbers: shortest round-trip text, CSV rows, raw f64le.
//!
//! Text numbers are the shortest decimal that reads back to the same f64
//! (Ryū: U. Adams, "Ryū: fast float-to-string conversion", PLDI 2018), with
//! integral values written without a trailing `.0` (`236`, `-3`; very
//! large or small magnitudes use an exponent, `1e21`, `1.5e-7`). Non-finite
//! values are written `NaN`, `inf`, `-inf`, which Rust, Python and pandas
//! read back.

use std::io::{self, Write};

mod f32text;

/// Flush the buffer to the writer once it holds this many bytes.
const FLUSH_AT: usize = 64 * 1024;

/// Append `x` to `out` in the shortest form that reads back to the same
/// f64, without a trailing `.0` for integral values.
///
/// # Examples
/// ```
/// use fogkit::io::write::push_f64;
/// let mut b = Vec::new();
/// for x in [236.0, -3.0, 0.1, 1e21, -0.0] {
///     push_f64(&mut b, x);
///     b.push(b' ');
/// }
/// assert_eq!(b, b"236 -3 0.1 1e21 -0 ");
/// ```
#[inline]
pub fn push_f64(out: &mut Vec<u8>, x: f64) {
    let mut b = ryu::Buffer::new();
    let s = b.format(x);
    let s = s.strip_suffix(".0").unwrap_or(s);
    out.extend_from_slice(s.as_bytes());
}

/// Append `x` as [`push_f64`] does (the same text), through [`put_f64`]:
/// the faster path, for writers of many numbers.
///
/// # Examples
/// ```
/// let mut b = Vec::new();
/// fogkit::io::write::append_f64(&mut b, 0.01);
/// b.push(b',');
/// fogkit::io::write::append_f64(&mut b, 223.0);
/// assert_eq!(b, b"0.01,223");
/// ```
#[inline]
pub fn append_f64(out: &mut Vec<u8>, x: f64) {
    let mut b = [0u8; F64_TEXT_MAX];
    let n = put_f64(&mut b, x);
    out.extend_from_slice(&b[..n]);
}

/// `x` in the form of [`push_f64`], as a `String`.
///
/// # Examples
/// ```
/// assert_eq!(fogkit::io::write::fmt_f64(12.5), "12.5");
/// assert_eq!(fogkit::io::write::fmt_f64(34000.0), "34000");
/// ```
pub fn fmt_f64(x: f64) -> String {
    let mut b = Vec::with_capacity(24);
    push_f64(&mut b, x);
    String::from_utf8_lossy(&b).into_owned()
}

/// The longest text [`put_f64`] writes (`-2.2250738585072014e-308`).
pub const F64_TEXT_MAX: usize = 24;

/// Write `x` in the form of [`push_f64`] at the start of `dst` and return
/// its length: the same bytes, written without a temporary `Vec` (for row
/// formatters that fill a stack buffer and copy it out once per row).
///
/// An f32 widened to f64 (every decoded frame field) with 2⁻³⁹ ≤ |x| <
/// 2²⁴ that is not a power of two takes a dedicated conversion (module
/// `f32text`: exact in 128-bit integers, the text written in place),
/// integers among them a small-integer path; other integral values below
/// 10¹⁵ are written by the integer path; other values with |x| < 10¹⁶
/// take the `zmij` conversion. The text of all of them is the one Ryū
/// gives (the tests of `zmij_exact` say how that is checked); everything
/// else (NaN, infinities, |x| ≥ 10¹⁶, where `zmij` writes `e+`) takes Ryū
/// itself.
///
/// # Panics
/// If `dst` is shorter than [`F64_TEXT_MAX`].
///
/// # Examples
/// ```
/// use fogkit::io::write::{put_f64, F64_TEXT_MAX};
/// let mut b = [0u8; F64_TEXT_MAX];
/// let n = put_f64(&mut b, 0.1f32 as f64);
/// assert_eq!(&b[..n], b"0.10000000149011612");
/// let n = put_f64(&mut b, -3.0);
/// assert_eq!(&b[..n], b"-3");
/// ```
#[inline]
pub fn put_f64(dst: &mut [u8], x: f64) -> usize {
    let dst = &mut dst[..F64_TEXT_MAX];
    let bits = x.to_bits();
    if f32text::handles(bits) {
        if let Some(n) = f32text::put(dst, bits) {
            return n;
        }
    }
    if let Some(i) = small_integer(x) {
        return put_i64(dst, i);
    }
    let s = if zmij_exact(x) {
        let mut b = zmij::Buffer::new();
        copy_short(dst, b.format_finite(x).as_bytes())
    } else {
        // (NaN, infinities, |x| ≥ 10¹⁶)
        let mut b = ryu::Buffer::new();
        copy_short(dst, b.format(x).as_bytes())
    };
    strip_point_zero(dst, s)
}

/// Room for one number's text, converted before it is placed: a row
/// formatter converts all of a row's numbers into [`Slot`]s first and
/// places their texts after ([`Staged::put`]). A copy that reads bytes a
/// conversion has just stored one by one waits for the stores (it cannot
/// take them from the store buffer); in a 7-column CSV output that wait
/// was 55 % of [`put_f64`]'s samples (BENCHMARKS.md, "2026-12-25"). With
/// the other conversions in between, the stores are done when the copy
/// comes.
///
/// # Examples
/// ```
/// use fogkit::io::write::{DecimalPlaces, Slot, F64_TEXT_MAX};
/// let (mut a, mut b) = (Slot::new(), Slot::new());
/// let mut places = DecimalPlaces::default();
/// let (x, y) = (a.f64(1.0 / 3.0), b.decimal(0.25, &mut places));
/// let mut d = [0u8; 2 * F64_TEXT_MAX];
/// let n = x.put(&mut d);
/// let m = y.put(&mut d[n..]);
/// assert_eq!(&d[..n + m], b"0.33333333333333330.25");
/// ```
pub struct Slot {
    z: zmij::Buffer,
    i: itoa::Buffer,
}

impl Slot {
    /// An empty slot (cheap: its bytes are not initialised).
    #[inline(always)]
    pub fn new() -> Self {
        Slot {
            z: zmij::Buffer::new(),
            i: itoa::Buffer::new(),
        }
    }

    /// `x` converted for [`put_f64`]'s text: by `zmij` where `put_f64`
    /// would take it; its other paths write in place when the text is
    /// placed. (This test only says where the conversion is done: a value
    /// it sends to `put_f64`, such as an f32 that `f32text` declines, gets
    /// `put_f64`'s text all the same.)
    #[inline(always)]
    pub fn f64(&mut self, x: f64) -> Staged<'_> {
        if f32text::handles(x.to_bits()) || small_integer(x).is_some() || !zmij_exact(x) {
            Staged(Kind::Direct(x))
        } else {
            Staged(Kind::Zmij(self.z.format_finite(x)))
        }
    }

    /// `x` converted for [`put_decimal`]'s text (the same `places`
    /// rule).
    #[inline(always)]
    pub fn decimal(&mut self, x: f64, places: &mut DecimalPlaces) -> Staged<'_> {
        if places.skip > 0 {
            places.skip -= 1;
        } else if let Some((r, k)) = decimal_of(x, places) {
            return Staged(Kind::Fixed {
                neg: x.is_sign_negative(),
                digits: self.i.format(r),
                k: k as u8,
            });
        } else {
            // (a column of computed values: look again after a while)
            places.skip = DECIMAL_SKIP;
        }
        self.f64(x)
    }
}

impl Default for Slot {
    fn default() -> Self {
        Slot::new()
    }
}

/// A number converted into a [`Slot`], its text not yet placed.
#[derive(Clone, Copy)]
pub struct Staged<'a>(Kind<'a>);

#[derive(Clone, Copy)]
enum Kind<'a> {
    /// `zmij`'s text.
    Zmij(&'a str),
    /// r's digits with k decimal places ([`put_fixed`]).
    Fixed { neg: bool, digits: &'a str, k: u8 },
    /// A value [`put_f64`] writes in place (f32 widened, integral,
    /// |x| ≥ 10¹⁶, NaN, infinite).
    Direct(f64),
}

impl Staged<'_> {
    /// The text at the start of `dst` (at least [`F64_TEXT_MAX`] bytes);
    /// its length. Placing the same value twice writes the same text.
    #[inline(always)]
    pub fn put(self, dst: &mut [u8]) -> usize {
        let dst = &mut dst[..F64_TEXT_MAX];
        match self.0 {
            // (`zmij` ends an integral value, here ≥ 10¹⁵, with `.0`)
            Kind::Zmij(t) => copy_short(dst, t.strip_suffix(".0").unwrap_or(t).as_bytes()),
            Kind::Fixed { neg, digits, k } => put_fixed(dst, neg, digits.as_bytes(), k.into()),
            Kind::Direct(x) => put_f64(dst, x),
        }
    }
}

/// The decimal places [`put_decimal`] tries first for a column: those of
/// the column's last value it wrote that way. One per column of a writer.
#[derive(Debug, Clone, Copy, Default)]
pub struct DecimalPlaces {
    k: u8,
    /// Values left to write without looking for places, after one that
    /// has none up to [`DECIMAL_PLACES_MAX`].
    skip: u8,
}

/// The most decimal places [`put_decimal`] looks for.
const DECIMAL_PLACES_MAX: usize = 9;

/// Values [`put_decimal`] writes by [`put_f64`] alone after one without
/// decimal places: in a column of computed values, the search costs one
/// value in 16.
const DECIMAL_SKIP: u8 = 15;

/// [`put_f64`] (the same text) for values that were read from decimal
/// text with few digits, such as timestamps and readings: when `x` is
/// exactly the f64 of some r · 10⁻ᵏ (an integer r < 10¹⁵, k ≤ 9 decimal
/// places, tried first at `places`), the text is r's digits with the
/// decimal point, without a float-to-text conversion.
///
/// Why that is [`push_f64`]'s text: r · 10⁻ᵏ reads back to `x` (the
/// division r / 10ᵏ of two exact f64s is correctly rounded, as the reading
/// of that decimal is), and its trailing zeros are dropped. No other
/// decimal of at most 15 significant digits reads back to `x`: two such,
/// with the leading digit at 10ᵉ, differ by at least 10ᵉ⁻¹⁴, more than the
/// spacing of the f64s there (below 4.5 · 10ᵉ⁻¹⁵). So it is the shortest
/// decimal that reads back to `x`, the one Ryū writes, and 10⁻⁵ ≤ |x| <
/// 10¹⁵ is where Ryū writes it in fixed notation. (If such a decimal
/// exists, round(|x| · 10ᵏ) is its r: the two roundings are off by less
/// than r · 2.3 · 10⁻¹⁶ < ½.) Other values go to [`put_f64`].
///
/// # Panics
/// If `dst` is shorter than [`F64_TEXT_MAX`].
///
/// # Examples
/// ```
/// use fogkit::io::write::{put_decimal, DecimalPlaces, F64_TEXT_MAX};
/// let mut places = DecimalPlaces::default();
/// let mut b = [0u8; F64_TEXT_MAX];
/// let n = put_decimal(&mut b, 1234.56, &mut places);
/// assert_eq!(&b[..n], b"1234.56");
/// let n = put_decimal(&mut b, -0.001, &mut places);
/// assert_eq!(&b[..n], b"-0.001");
/// let n = put_decimal(&mut b, 0.1 + 0.2, &mut places); // 17 digits
/// assert_eq!(&b[..n], b"0.30000000000000004");
/// ```
#[inline]
pub fn put_decimal(dst: &mut [u8], x: f64, places: &mut DecimalPlaces) -> usize {
    Slot::new().decimal(x, places).put(dst)
}

/// The integer r < 10¹⁵ without trailing zeros and the places k ≤
/// [`DECIMAL_PLACES_MAX`] for which |x| is the f64 of r · 10⁻ᵏ, with
/// 10⁻⁵ ≤ |x| < 10¹⁵ (see [`put_decimal`]); `places` is tried first and
/// then, where it fails, each count from 0 (and kept when one works).
#[inline(always)]
fn decimal_of(x: f64, places: &mut DecimalPlaces) -> Option<(u64, usize)> {
    use super::number::POW10;
    let a = x.abs();
    if !(1e-5..1e15).contains(&a) {
        return None;
    }
    let fits = |k: usize| {
        let p = POW10[k];
        // round(a · 10ᵏ) where it is within ¼ of an integer (which it is
        // when a decimal fits, see `put_decimal`); any other candidate
        // fails the check. (`f64::round` is a library call on x86-64's
        // baseline; the conversion is one instruction, saturating.)
        let r = (a * p + 0.5) as i64;
        (r < 1_000_000_000_000_000 && r as f64 / p == a).then_some((r as u64, k))
    };
    let hint = usize::from(places.k);
    let (mut r, mut k) = match fits(hint) {
        Some(found) => found,
        None => {
            let found = (0..=DECIMAL_PLACES_MAX)
                .filter(|&k| k != hint)
                .find_map(fits)?;
            places.k = found.1 as u8;
            found
        }
    };
    while k > 0 && r % 10 == 0 {
        r /= 10;
        k -= 1;
    }
    Some((r, k))
}

/// `r · 10⁻ᵏ` (r ≥ 1 given by its `digits`, k ≤ [`DECIMAL_PLACES_MAX`])
/// in fixed notation, with a `-` when `neg`, at the start of `dst` (24
/// bytes); its length.
#[inline(always)]
fn put_fixed(dst: &mut [u8], neg: bool, digits: &[u8], k: usize) -> usize {
    let nd = digits.len();
    let mut n = 0;
    if neg {
        dst[0] = b'-';
        n = 1;
    }
    if nd > k {
        let int = nd - k;
        n += copy_short(&mut dst[n..], &digits[..int]);
        if k > 0 {
            dst[n] = b'.';
            n += 1 + copy_short(&mut dst[n + 1..], &digits[int..]);
        }
    } else {
        // 0.00ddd
        let zeros = k - nd;
        dst[n..n + 2].copy_from_slice(b"0.");
        dst[n + 2..n + 2 + zeros].fill(b'0');
        n += 2 + zeros;
        n += copy_short(&mut dst[n..], digits);
    }
    n
}

/// `x` as an i64 when it is integral with |x| < 10¹⁵ (not −0): there Ryū
/// writes the integer's digits and `.0`, which [`push_f64`] strips, so
/// the integer path writes the same text.
#[inline(always)]
fn small_integer(x: f64) -> Option<i64> {
    let i = x as i64;
    (x.abs() < 1e15 && x == i as f64 && !(x == 0.0 && x.is_sign_negative())).then_some(i)
}

/// Whether `zmij` writes Ryū's text for `x`: |x| < 10¹⁶, so neither NaN
/// nor infinite, and never with a positive exponent (`zmij` writes
/// `1e+16` where Ryū writes `1e16`).
///
/// Both give the shortest decimal that reads back to x, and of several
/// such the nearest to x (ties: the even one), and both write it in fixed
/// notation for decimal exponents −5 ..= 15 (exponent notation, `1.5e-7`,
/// below): so the same text. Tested: every f32 widened
/// (`put_f64_is_push_f64_for_every_f32`, by hand), 2²² mantissas of every
/// binary exponent with the neighbours of every power of ten and of two
/// (`put_f64_is_push_f64_on_many_f64`, by hand), and in CI a smaller
/// sample of the same with decimal readings
/// (`put_f64_is_push_f64_on_every_exponent`).
#[inline(always)]
fn zmij_exact(x: f64) -> bool {
    x.abs() < 1e16
}

/// Drop a trailing `.0` from the `n` bytes at the start of `dst`.
#[inline(always)]
fn strip_point_zero(dst: &[u8], n: usize) -> usize {
    if n >= 2 && dst[n - 2] == b'.' && dst[n - 1] == b'0' {
        n - 2
    } else {
        n
    }
}

/// The bytes [`put_fields`] may need per value: a comma and a number.
pub const FIELD_TEXT_MAX: usize = 1 + F64_TEXT_MAX;

/// Write `,v` for each of `values` (each number as [`put_f64`]) at the
/// start of `dst` and return the length: a CSV row's fields after its
/// first.
///
/// (Converting a group of values first and copying their text after
/// ([`Slot`]) measured slower in `fogkit decode`, whose f32 values take
/// the conversion that writes in place: BENCHMARKS.md, "Frame decoding
/// (#10)" and "2026-12-25". `compensate`'s rows, whose computed values
/// take `zmij`, do that.)
///
/// # Panics
/// If `dst` is shorter than `values.len()` × [`FIELD_TEXT_MAX`].
///
/// # Examples
/// ```
/// let mut b = [0u8; 3 * fogkit::io::write::FIELD_TEXT_MAX];
/// let n = fogkit::io::write::put_fields(&mut b, &[1.0, 0.5f32 as f64, 0.1]);
/// assert_eq!(&b[..n], b",1,0.5,0.1");
/// ```
#[inline]
pub fn put_fields(dst: &mut [u8], values: &[f64]) -> usize {
    let mut n = 0;
    for &v in values {
        let d = &mut dst[n..n + FIELD_TEXT_MAX];
        d[0] = b',';
        n += 1 + put_f64(&mut d[1..], v);
    }
    n
}

/// Copy `s` (at most [`F64_TEXT_MAX`] bytes) to the start of `dst` with
/// fixed-size (overlapping) moves instead of a `memcpy` call; its length.
#[inline(always)]
fn copy_short(dst: &mut [u8], s: &[u8]) -> usize {
    let n = s.len();
    if n >= 16 {
        dst[..16].copy_from_slice(&s[..16]);
        dst[n - 16..n].copy_from_slice(&s[n - 16..]);
    } else if n >= 8 {
        dst[..8].copy_from_slice(&s[..8]);
        dst[n - 8..n].copy_from_slice(&s[n - 8..]);
    } else if n >= 4 {
        dst[..4].copy_from_slice(&s[..4]);
        dst[n - 4..n].copy_from_slice(&s[n - 4..]);
    } else if n >= 2 {
        dst[..2].copy_from_slice(&s[..2]);
        dst[n - 2..n].copy_from_slice(&s[n - 2..]);
    } else if n == 1 {
        // (no byte loop: LLVM makes it a `memcpy` call, which was 8 % of
        // a 7-column CSV output's samples, for readings of 1 to 3 digits)
        dst[0] = s[0];
    }
    n
}

/// Write the decimal digits of `x` at the start of `dst` (at least 20
/// bytes) and return their count.
///
/// # Examples
/// ```
/// let mut b = [0u8; 20];
/// let n = fogkit::io::write::put_u64(&mut b, 1042);
/// assert_eq!(&b[..n], b"1042");
/// ```
#[inline]
pub fn put_u64(dst: &mut [u8], x: u64) -> usize {
    let mut b = itoa::Buffer::new();
    copy_short(dst, b.format(x).as_bytes())
}

/// The digits of the longest index (u64).
pub const INDEX_DIGITS: usize = 20;

/// The index of consecutive rows as decimal digits, counted up in place:
/// no conversion per row.
///
/// # Examples
/// ```
/// let mut i = fogkit::io::write::IndexDigits::new(98);
/// let mut b = [0u8; 40];
/// let mut n = 0;
/// for _ in 0..3 {
///     n += i.put(&mut b[n..]);
///     b[n] = b' ';
///     n += 1;
///     i.next();
/// }
/// assert_eq!(&b[..n], b"98 99 100 ");
/// ```
#[derive(Debug, Clone)]
pub struct IndexDigits {
    /// The digits (from the first byte; the rest zeros).
    digits: [u8; INDEX_DIGITS],
    len: usize,
}

impl IndexDigits {
    /// The digits of `index`.
    pub fn new(index: u64) -> Self {
        let mut digits = [0u8; INDEX_DIGITS];
        let len = put_u64(&mut digits, index);
        IndexDigits { digits, len }
    }

    /// The next index (+1, in decimal digits). (No index after
    /// `u64::MAX` is asked for: a u64 has at most 20 digits.)
    #[inline]
    pub fn next(&mut self) {
        let mut i = self.len;
        loop {
            i -= 1;
            if self.digits[i] != b'9' {
                self.digits[i] += 1;
                return;
            }
            self.digits[i] = b'0';
            if i == 0 {
                // 99…9 + 1 = 100…0
                self.digits[0] = b'1';
                self.digits[self.len] = b'0';
                self.len += 1;
                return;
            }
        }
    }

    /// The digits at the start of `dst` (at least [`INDEX_DIGITS`] bytes,
    /// all written: what follows the digits is to be overwritten); their
    /// count.
    #[inline(always)]
    pub fn put(&self, dst: &mut [u8]) -> usize {
        dst[..INDEX_DIGITS].copy_from_slice(&self.digits);
        self.len
    }
}

/// Write the decimal digits of `x` (with a `-` when negative) at the
/// start of `dst` (at least 20 bytes) and return their count.
///
/// # Examples
/// ```
/// let mut b = [0u8; 20];
/// let n = fogkit::io::write::put_i64(&mut b, i64::MIN);
/// assert_eq!(&b[..n], b"-9223372036854775808");
/// ```
#[inline]
pub fn put_i64(dst: &mut [u8], x: i64) -> usize {
    if x < 0 {
        dst[0] = b'-';
        1 + put_u64(&mut dst[1..], x.unsigned_abs())
    } else {
        put_u64(dst, x as u64)
    }
}

/// Append the decimal digits of `x` to `out`.
///
/// # Examples
/// ```
/// let mut b = Vec::new();
/// fogkit::io::write::push_u64(&mut b, 1042);
/// assert_eq!(b, b"1042");
/// ```
#[inline]
pub fn push_u64(out: &mut Vec<u8>, mut x: u64) {
    let mut tmp = [0u8; 20];
    let mut i = tmp.len();
    loop {
        i -= 1;
        tmp[i] = b'0' + (x % 10) as u8;
        x /= 10;
        if x == 0 {
            break;
        }
    }
    out.extend_from_slice(&tmp[i..]);
}

/// Append the decimal digits of `x` (with a `-` when negative) to `out`.
///
/// # Examples
/// ```
/// let mut b = Vec::new();
/// fogkit::io::write::push_i64(&mut b, i64::MIN);
/// assert_eq!(b, b"-9223372036854775808");
/// ```
#[inline]
pub fn push_i64(out: &mut Vec<u8>, x: i64) {
    if x < 0 {
        out.push(b'-');
    }
    push_u64(out, x.unsigned_abs());
}

/// Append `values` as little-endian f64 bytes to `out`.
///
/// # Examples
/// ```
/// let mut b = Vec::new();
/// fogkit::io::write::push_f64le(&mut b, &[1.0]);
/// assert_eq!(b, 1.0f64.to_le_bytes());
/// ```
pub fn push_f64le(out: &mut Vec<u8>, values: &[f64]) {
    out.reserve(values.len() * 8);
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// A buffered CSV writer: fields are added one at a time (`field_*`) and
/// rows ended with [`end_row`](Self::end_row); numbers as [`push_f64`].
///
/// Call [`finish`](Self::finish) at the end: it flushes the buffer and
/// returns the inner writer (dropping the writer without it loses the
/// buffered rows).
///
/// # Examples
/// ```
/// use fogkit::io::write::CsvWriter;
/// let mut w = CsvWriter::new(Vec::new());
/// w.header(&["index", "rate"])?;
/// w.field_u64(0);
/// w.field_f64(12.5);
/// w.end_row()?;
/// w.row(&[1.0, -3.25])?;
/// assert_eq!(w.finish()?, b"index,rate\n0,12.5\n1,-3.25\n");
/// # Ok::<(), std::io::Error>(())
/// ```
#[derive(Debug)]
pub struct CsvWriter<W: Write> {
    out: W,
    buf: Vec<u8>,
    fields: usize,
}

impl<W: Write> CsvWriter<W> {
    /// A writer into `out` (no header written yet).
    pub fn new(out: W) -> Self {
        CsvWriter {
            out,
            buf: Vec::with_capacity(FLUSH_AT + 1024),
            fields: 0,
        }
    }

    fn sep(&mut self) {
        if self.fields > 0 {
            self.buf.push(b',');
        }
        self.fields += 1;
    }

    /// Write a header row.
    pub fn header<S: AsRef<str>>(&mut self, names: &[S]) -> io::Result<()> {
        for n in names {
            self.field_str(n.as_ref());
        }
        self.end_row()
    }

    /// Add a number field.
    #[inline]
    pub fn field_f64(&mut self, x: f64) {
        self.sep();
        append_f64(&mut self.buf, x);
    }

    /// Add an unsigned integer field.
    #[inline]
    pub fn field_u64(&mut self, x: u64) {
        self.sep();
        push_u64(&mut self.buf, x);
    }

    /// Add a signed integer field.
    #[inline]
    pub fn field_i64(&mut self, x: i64) {
        self.sep();
        push_i64(&mut self.buf, x);
    }

    /// Add an empty field (a missing value).
    pub fn field_empty(&mut self) {
        self.sep();
    }

    /// Add a text field, quoted (RFC 4180) when it holds a comma, a quote,
    /// a line break or surrounding spaces.
    pub fn field_str(&mut self, s: &str) {
        self.sep();
        let needs = s.bytes().any(|b| matches!(b, b',' | b'"' | b'\n' | b'\r'))
            || s.starts_with(' ')
            || s.ends_with(' ');
        if needs {
            self.buf.push(b'"');
            for b in s.bytes() {
                if b == b'"' {
                    self.buf.push(b'"');
                }
                self.buf.push(b);
            }
            self.buf.push(b'"');
        } else {
            self.buf.extend_from_slice(s.as_bytes());
        }
    }

    /// End the current row (writing out the buffer when it is full).
    #[inline]
    pub fn end_row(&mut self) -> io::Result<()> {
        self.buf.push(b'\n');
        self.fields = 0;
        if self.buf.len() >= FLUSH_AT {
            self.out.write_all(&self.buf)?;
            self.buf.clear();
        }
        Ok(())
    }

    /// Write a whole row of numbers.
    pub fn row(&mut self, values: &[f64]) -> io::Result<()> {
        for &v in values {
            self.field_f64(v);
        }
        self.end_row()
    }

    /// Write out the buffer and flush the inner writer.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.write_all(&self.buf)?;
        self.buf.clear();
        self.out.flush()
    }

    /// Flush and return the inner writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.flush()?;
        Ok(self.out)
    }
}

/// A buffered writer of raw little-endian f64 samples.
///
/// # Examples
/// ```
/// use fogkit::io::write::F64LeWriter;
/// let mut w = F64LeWriter::new(Vec::new());
/// w.write(&[1.5, -2.0])?;
/// let bytes = w.finish()?;
/// assert_eq!(bytes.len(), 16);
/// assert_eq!(&bytes[8..], &(-2.0f64).to_le_bytes());
/// # Ok::<(), std::io::Error>(())
/// ```
#[derive(Debug)]
pub struct F64LeWriter<W: Write> {
    out: W,
    buf: Vec<u8>,
}

impl<W: Write> F64LeWriter<W> {
    /// A writer into `out`.
    pub fn new(out: W) -> Self {
        F64LeWriter {
            out,
            buf: Vec::with_capacity(FLUSH_AT),
        }
    }

    /// Write samples.
    pub fn write(&mut self, values: &[f64]) -> io::Result<()> {
        for chunk in values.chunks(FLUSH_AT / 8) {
            push_f64le(&mut self.buf, chunk);
            if self.buf.len() >= FLUSH_AT {
                self.out.write_all(&self.buf)?;
                self.buf.clear();
            }
        }
        Ok(())
    }

    /// Flush and return the inner writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.write_all(&self.buf)?;
        self.buf.clear();
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_values_have_no_trailing_zero() {
        for (x, s) in [
            (0.0, "0"),
            (1.0, "1"),
            (-3.0, "-3"),
            (236.0, "236"),
            (34000.0, "34000"),
            (1e15, "1000000000000000"),
            (0.5, "0.5"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(fmt_f64(x), s);
        }
    }

    /// `put_f64`'s text for `x`, and the reference `push_f64`'s.
    fn both(x: f64) -> (Vec<u8>, Vec<u8>) {
        let mut b = [0u8; F64_TEXT_MAX];
        let n = put_f64(&mut b, x);
        let mut r = Vec::new();
        push_f64(&mut r, x);
        (b[..n].to_vec(), r)
    }

    fn check(x: f64) {
        let mut f = [0u8; 3 * FIELD_TEXT_MAX];
        let n = put_fields(&mut f, &[x, 0.25, x]);
        let mut r = Vec::new();
        for v in [x, 0.25, x] {
            r.push(b',');
            push_f64(&mut r, v);
        }
        assert_eq!(f[..n], r[..], "put_fields {x:e}");
        // converted into slots first, placed after (twice: the same text)
        let (mut s0, mut s1) = (Slot::new(), Slot::new());
        let (a, b) = (s0.f64(x), s1.f64(-x));
        let mut d = [0u8; 3 * F64_TEXT_MAX];
        let n0 = a.put(&mut d);
        let n1 = b.put(&mut d[n0..]);
        let n2 = a.put(&mut d[n0 + n1..]);
        let mut r = Vec::new();
        for v in [x, -x, x] {
            push_f64(&mut r, v);
        }
        assert_eq!(d[..n0 + n1 + n2], r[..], "Slot::f64 {x:e}");
        let (a, r) = both(x);
        assert_eq!(
            a,
            r,
            "{x:e} ({:#018x}): {:?} vs {:?}",
            x.to_bits(),
            String::from_utf8_lossy(&a),
            String::from_utf8_lossy(&r)
        );
    }

    /// Counted up from any start, the index digits are the index's: past
    /// every power of ten up to 10¹⁹, and the digits after them are
    /// written (as zeros) for the next bytes of a row to overwrite.
    #[test]
    fn index_digits_count_up() {
        let starts =
            (0..20u32)
                .map(|k| 10u64.pow(k).saturating_sub(3))
                .chain([0, 7, 123_456, u64::MAX - 5]);
        for start in starts {
            let mut i = IndexDigits::new(start);
            for v in start..start.saturating_add(5) {
                let mut d = [b'x'; INDEX_DIGITS + 1];
                let n = i.put(&mut d);
                assert_eq!(d[..n], *v.to_string().as_bytes(), "from {start}");
                assert!(d[n..INDEX_DIGITS].iter().all(|&c| c == 0), "{v}");
                assert_eq!(d[INDEX_DIGITS], b'x');
                i.next();
            }
        }
    }

    /// Edge cases of the f32 values (widened), where the two conversions'
    /// notations switch, and f64 values that are not f32.
    #[test]
    fn put_f64_is_push_f64_on_edge_cases() {
        let mut xs: Vec<f64> = vec![
            0.0,
            -0.0,
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001),
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1e15,
            1e16,
            1e21,
            0.1,
            1.0 / 3.0,
        ];
        let f32s = [
            f32::MAX,
            f32::MIN_POSITIVE,
            f32::from_bits(1),
            f32::from_bits(0x007f_ffff),
            f32::EPSILON,
            1e16,
            9.999999e15,
            1e-5,
            9.99999e-6,
            1e-4,
            0.1,
            16777216.0,
            16777217.0,
            -9.81,
        ];
        for f in f32s {
            xs.push(f as f64);
        }
        // powers of ten and two across the f32 range, with neighbours
        for e in -46..=39 {
            let p = format!("1e{e}").parse::<f32>().unwrap();
            for k in -3i32..=3 {
                let b = (p.to_bits() as i32 + k).max(0) as u32;
                xs.push(f32::from_bits(b) as f64);
            }
        }
        for e in -149..=127 {
            let p = 2f32.powi(e);
            for k in -2i32..=2 {
                xs.push(f32::from_bits((p.to_bits() as i32 + k).max(0) as u32) as f64);
            }
        }
        // integers (the integral-value path) and f32 just below 1e16
        for i in 0..5000 {
            xs.push(i as f64);
            xs.push(-(i as f64) * 1021.0);
        }
        let top = 1e16f32.to_bits();
        for b in top - 2000..top + 2000 {
            xs.push(f32::from_bits(b) as f64);
        }
        for x in xs {
            check(x);
            check(-x);
        }
    }

    /// A large random sample of f32 bit patterns (all 2³² are checked by
    /// the ignored test below), every 997th subnormal, and random f64.
    #[test]
    fn put_f64_is_push_f64_on_random_f32() {
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..400_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            check(f32::from_bits(x as u32) as f64);
            check(f32::from_bits((x >> 32) as u32) as f64);
            check(f64::from_bits(x));
        }
        for b in (0..0x0080_0000u32).step_by(997) {
            check(f32::from_bits(b) as f64);
            check(f32::from_bits(b | 0x8000_0000) as f64);
        }
    }

    /// The f64 values of one binary exponent (biased `be`) that
    /// [`put_f64_is_push_f64_on_every_exponent`] checks, each to `f`: `k`
    /// pseudo-random mantissas, the mantissas with at most 9 significant
    /// bits (where ties between two shortest decimals can arise), and the
    /// ends of the range (the neighbours of the power of two).
    fn exponent_sample(be: u64, k: u64, seed: u64, mut f: impl FnMut(f64)) {
        let mut x = seed ^ be.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let of = |mant: u64| f64::from_bits(be << 52 | (mant & ((1 << 52) - 1)));
        for _ in 0..k {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            f(of(x));
        }
        for top in 0..1u64 << 8 {
            f(of(top << 44));
        }
        for i in 0..64 {
            f(of(i));
            f(of((1 << 52) - 1 - i));
        }
    }

    /// The neighbours (±`k` ulps) of every power of ten from 10⁻³²⁴ to
    /// 10¹⁶ (where the notation changes and the digits are shortest), each
    /// to `f`.
    fn powers_of_ten(k: i64, mut f: impl FnMut(f64)) {
        for e in -324..=16 {
            let p: f64 = format!("1e{e}").parse().unwrap();
            for d in -k..=k {
                let b = p.to_bits() as i64 + d;
                if b > 0 {
                    f(f64::from_bits(b as u64));
                }
            }
        }
    }

    /// General f64 below 10¹⁶ (where `put_f64` takes `zmij`): a sample of
    /// every binary exponent, the neighbours of the powers of ten, and
    /// decimal readings such as a CSV log holds.
    #[test]
    fn put_f64_is_push_f64_on_every_exponent() {
        // (2¹⁰³⁷ ≈ 1.4e16: the exponents beyond take Ryū itself)
        for be in 0..=1077u64 {
            exponent_sample(be, 300, 1, |x| {
                check(x);
                check(-x);
            });
        }
        powers_of_ten(40, check);
        let mut x: u64 = 0x5DEE_CE66_D1CE_4E5B;
        for i in 0..200_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // readings with 1 to 9 decimals, and their sums and ratios
            let v = (x % 100_000_000) as f64 / 10f64.powi((i % 9 + 1) as i32);
            check(v);
            check(v * 0.01 + 236.4);
            check(v / 7.0 - 1e-3);
        }
    }

    /// [`put_decimal`] writes [`push_f64`]'s text: decimals of 0 to 12
    /// places (beyond its 9, and past 15 digits) at every magnitude of its
    /// range and outside it, each with every starting hint, computed
    /// values among them, and the edges of its range.
    #[test]
    fn put_decimal_is_push_f64() {
        let mut b = [0u8; F64_TEXT_MAX];
        let mut want = Vec::new();
        let mut check = |x: f64, places: &mut DecimalPlaces| {
            let n = put_decimal(&mut b, x, places);
            want.clear();
            push_f64(&mut want, x);
            assert_eq!(
                String::from_utf8_lossy(&b[..n]),
                String::from_utf8_lossy(&want),
                "{x:e} places {places:?}"
            );
        };
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        for _ in 0..300_000 {
            let digits = next() % 17 + 1;
            let r = next() % 10u64.pow(digits as u32);
            let k = (next() % 13) as i32;
            let shift = (next() % 9) as i32 - 4;
            let x = r as f64 / 10f64.powi(k) * 10f64.powi(shift);
            let x = if next() % 2 == 0 { -x } else { x };
            for hint in [0u8, 2, 5, 9] {
                let mut p = DecimalPlaces { k: hint, skip: 0 };
                check(x, &mut p);
            }
            // a column: the hint carried from value to value
            let mut p = DecimalPlaces::default();
            check(x, &mut p);
            check(x * 3.0, &mut p);
            check(x / 7.0, &mut p);
        }
        let mut p = DecimalPlaces::default();
        for x in [
            0.0,
            -0.0,
            1e-5,
            1.1e-5,
            9.9e-6,
            1e15,
            999_999_999_999_999.0,
            99_999_999_999_999.9,
            123_456_789.123_456_7,
            0.1,
            0.7,
            1.0,
            10.0,
            1e14,
            5e-5,
            0.000_123_456_789,
            f64::NAN,
            f64::INFINITY,
            -1e300,
            0.1 + 0.2,
            1.0 / 3.0,
        ] {
            check(x, &mut p);
            check(-x, &mut DecimalPlaces::default());
        }
    }

    /// [`put_f64_is_push_f64_on_every_exponent`] with 2²² mantissas of
    /// every exponent and ±5000 ulps of every power of ten: about 4.5·10⁹
    /// values. Minutes in release mode:
    ///
    ///     cargo test --release -p fogkit --lib -- --ignored put_f64_is_push_f64_on_many_f64
    #[test]
    #[ignore = "4.5e9 f64 values: run by hand in release mode"]
    fn put_f64_is_push_f64_on_many_f64() {
        use rayon::prelude::*;
        let same = |x: f64, b: &mut [u8; F64_TEXT_MAX], r: &mut Vec<u8>| {
            let n = put_f64(b, x);
            r.clear();
            push_f64(r, x);
            b[..n] == r[..]
        };
        let bad: u64 = (0..=1077u64)
            .into_par_iter()
            .map(|be| {
                let (mut b, mut r, mut bad) = ([0u8; F64_TEXT_MAX], Vec::new(), 0u64);
                exponent_sample(be, 1 << 22, 2, |x| {
                    if !same(x, &mut b, &mut r) {
                        eprintln!("{x:e} ({:#018x})", x.to_bits());
                        bad += 1;
                    }
                });
                bad
            })
            .sum();
        let (mut b, mut r, mut near10) = ([0u8; F64_TEXT_MAX], Vec::new(), 0u64);
        powers_of_ten(5000, |x| near10 += u64::from(!same(x, &mut b, &mut r)));
        assert_eq!((bad, near10), (0, 0));
    }

    /// Every f32 bit pattern, widened: `put_f64` writes what `push_f64`
    /// writes, and `put_fields` on them eight at a time. Minutes in release mode:
    ///
    ///     cargo test --release -p fogkit --lib -- --ignored put_f64_is_push_f64_for_every_f32
    #[test]
    #[ignore = "all 2^32 f32 values: run by hand in release mode"]
    fn put_f64_is_push_f64_for_every_f32() {
        use rayon::prelude::*;
        let bad: u64 = (0..1u32 << 16)
            .into_par_iter()
            .map(|hi| {
                let mut bad = 0u64;
                let mut r = Vec::with_capacity(32);
                let mut b = [0u8; F64_TEXT_MAX];
                let mut f = [0u8; 8 * FIELD_TEXT_MAX];
                let mut g = Vec::with_capacity(8 * FIELD_TEXT_MAX);
                for lo in 0..1u32 << 16 {
                    let x = f32::from_bits(hi << 16 | lo) as f64;
                    let n = put_f64(&mut b, x);
                    r.clear();
                    push_f64(&mut r, x);
                    g.push(b',');
                    g.extend_from_slice(&r);
                    if lo % 8 == 7 {
                        // the same 8 values through put_fields
                        let v: [f64; 8] = std::array::from_fn(|k| {
                            f32::from_bits(hi << 16 | (lo - 7 + k as u32)) as f64
                        });
                        let m = put_fields(&mut f, &v);
                        if f[..m] != g[..] {
                            eprintln!("put_fields at {:#010x}", hi << 16 | lo);
                            bad += 1;
                        }
                        g.clear();
                    }
                    if b[..n] != r[..] {
                        if bad < 5 {
                            eprintln!(
                                "{:#010x}: {:?} vs {:?}",
                                hi << 16 | lo,
                                String::from_utf8_lossy(&b[..n]),
                                String::from_utf8_lossy(&r)
                            );
                        }
                        bad += 1;
                    }
                }
                bad
            })
            .sum();
        assert_eq!(bad, 0, "{bad} f32 values differ");
    }

    #[test]
    fn put_integers() {
        let mut b = [0u8; 20];
        for x in [
            0u64,
            9,
            10,
            99,
            100,
            12345,
            u64::MAX,
            10u64.pow(19),
            10u64.pow(19) - 1,
        ] {
            let n = put_u64(&mut b, x);
            assert_eq!(&b[..n], x.to_string().as_bytes());
        }
        for x in [0i64, -1, -10, 127, -32768, i64::MIN, i64::MAX] {
            let n = put_i64(&mut b, x);
            assert_eq!(&b[..n], x.to_string().as_bytes());
        }
    }

    #[test]
    fn round_trips_random_bit_patterns() {
        let mut x: u64 = 0x0123_4567_89AB_CDEF;
        let mut buf = Vec::new();
        let mut n = 0;
        while n < 200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            if !v.is_finite() {
                continue;
            }
            n += 1;
            buf.clear();
            push_f64(&mut buf, v);
            let s = std::str::from_utf8(&buf).unwrap();
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
            assert_eq!(
                crate::io::parse_f64(&buf).map(f64::to_bits),
                Some(v.to_bits())
            );
        }
    }
}
