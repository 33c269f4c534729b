//! Savitzky–Golay smoothing: the paper's five-point quadratic (PAPER.md §4,
//! eqs. 7–11) and the general window-`W`, order-`P` smoother.
//!
//! *Plan once, run many*: [`SavGol`] is a validated design that owns its
//! coefficient rows; [`SavGol::smooth_into`] runs it on caller buffers and
//! [`Smoother`] is the streaming [`Stage`] built from it (cheap state, any
//! number of passes). Batch and streaming call the same kernels on the same
//! values in the same order, so their outputs are bit-identical.
//!
//! # Rows
//!
//! A design of window `W = 2h + 1` and order `P` fits, by least squares, a
//! polynomial of degree `P` to `W` consecutive samples. Output `i` of a
//! record of `n ≥ W` samples is
//!
//! * for `h ≤ i < n − h` (interior), the fit over `x[i−h ..= i+h]` evaluated
//!   at its centre (paper eq. 7 for `sg5`);
//! * for `i < h`, the fit over the first `W` samples evaluated at `i`
//!   (eqs. 8–9);
//! * for `i ≥ n − h`, the fit over the last `W` samples evaluated at `i`
//!   (eqs. 10–11).
//!
//! This is what `scipy.signal.savgol_filter(x, W, P, mode='interp')` does.
//!
//! # Records shorter than the window
//!
//! A record of `0 < n < W` samples is fitted as a whole: a polynomial of
//! degree `min(P, n − 1)` over all `n` samples, evaluated at each sample. So
//! a record of `n ≤ P + 1` samples is returned unchanged, and `n = 0` gives
//! an empty output. (For `n = W` this is the same fit as the end rows, so the
//! rule joins the normal case without a seam.)

use std::fmt;
use std::str::FromStr;

use crate::stage::Stage;

/// Integer weights of the paper's five-point quadratic smoother, one row per
/// output position within a five-sample window; divide by
/// [`SG5_DENOMINATOR`]. Rows: `Y_0` (eq. 8), `Y_1` (eq. 9), interior `Y_i`
/// (eq. 7), `Y_{n−1}` (eq. 10), `Y_n` (eq. 11) of PAPER.md §4.
pub const SG5_WEIGHTS: [[i32; 5]; 5] = [
    [31, 9, -3, -5, 3],
    [9, 13, 12, 6, -5],
    [-3, 12, 17, 12, -3],
    [-5, 6, 12, 13, 9],
    [3, -5, -3, 9, 31],
];

/// The common denominator of [`SG5_WEIGHTS`] (PAPER.md eqs. 7–11).
pub const SG5_DENOMINATOR: i32 = 35;

/// The largest window [`SavGol::new`] accepts. A design stores `W²`
/// coefficients, so this bounds its memory (8 MB) and set-up time.
pub const MAX_WINDOW: usize = 1001;

/// Errors of Savitzky–Golay designs and smoothers.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SavGolError {
    /// The window is shorter than 3 samples.
    #[error("Savitzky-Golay window must be at least 3, found {window}")]
    WindowTooSmall {
        /// The window asked for.
        window: usize,
    },
    /// The window is even (it must have a centre sample).
    #[error("Savitzky-Golay window must be odd, found {window}")]
    EvenWindow {
        /// The window asked for.
        window: usize,
    },
    /// The window is larger than [`MAX_WINDOW`].
    #[error("Savitzky-Golay window must be at most {max}, found {window}")]
    WindowTooLarge {
        /// The window asked for.
        window: usize,
        /// The largest window accepted.
        max: usize,
    },
    /// The polynomial order is not less than the window.
    #[error("order {order} must be less than the window {window}")]
    OrderTooHigh {
        /// The order asked for.
        order: usize,
        /// The window of the design.
        window: usize,
    },
    /// Input and output buffers differ in length.
    #[error("output buffer has {output} samples but the input has {input}")]
    LengthMismatch {
        /// Length of the input.
        input: usize,
        /// Length of the output buffer.
        output: usize,
    },
    /// A smoother was asked for zero passes.
    #[error("number of smoothing passes must be at least 1, found 0")]
    ZeroPasses,
    /// A smoother was asked for more than [`MAX_PASSES`](crate::stage::MAX_PASSES) passes.
    #[error("number of smoothing passes must be at most {max}, found {found}")]
    TooManyPasses {
        /// The count asked for.
        found: usize,
        /// The maximum, [`MAX_PASSES`](crate::stage::MAX_PASSES).
        max: usize,
    },
    /// A design string is neither `sg5` nor `sg:W:P`.
    #[error("expected a smoother `sg5` or `sg:W:P` (W odd window, P order, e.g. sg:7:2), found `{input}`")]
    Parse {
        /// The string that failed to parse.
        input: String,
    },
}

/// A validated Savitzky–Golay design: window, order and coefficient rows.
///
/// Build once ([`SavGol::sg5`], [`SavGol::new`] or by parsing `sg5` /
/// `sg:W:P`), then run it on any number of records with
/// [`SavGol::smooth_into`] or wrap it in a streaming [`Smoother`].
///
/// # Examples
/// ```
/// use fogkit::savgol::SavGol;
/// let sg = SavGol::new(7, 2).unwrap();
/// // A quadratic is kept (to rounding), ends included.
/// let x: Vec<f64> = (0..20).map(|i| 1.0 + 0.5 * i as f64 - 0.02 * (i * i) as f64).collect();
/// let y = sg.smooth(&x);
/// assert!(x.iter().zip(&y).all(|(a, b)| (a - b).abs() < 1e-12));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SavGol {
    window: usize,
    order: usize,
    /// The paper's integer-weighted five-point formulas (eqs. 7–11).
    paper: bool,
    /// `window × window`, row-major: row `j` gives the fit over a window
    /// evaluated at position `j` of that window.
    rows: Vec<f64>,
}

impl SavGol {
    /// The paper's five-point quadratic smoother, eqs. 7–11, end rows
    /// included (PAPER.md §4). Every output is computed exactly as the paper
    /// writes it: an integer-weighted sum, left to right, divided by 35.
    ///
    /// # Examples
    /// ```
    /// use fogkit::savgol::SavGol;
    /// let sg = SavGol::sg5();
    /// let x = [0.0, 0.0, 35.0, 0.0, 0.0, 0.0];
    /// let y = sg.smooth(&x);
    /// // A spike of 35 leaves 17 at its own sample (eq. 7) and 12 beside it.
    /// assert_eq!(y[2], 17.0);
    /// assert_eq!(y[3], 12.0);
    /// assert_eq!(sg.label(), "sg5");
    /// ```
    pub fn sg5() -> SavGol {
        let den = f64::from(SG5_DENOMINATOR);
        let rows = SG5_WEIGHTS
            .iter()
            .flat_map(|r| r.iter().map(move |&w| f64::from(w) / den))
            .collect();
        SavGol {
            window: 5,
            order: 2,
            paper: true,
            rows,
        }
    }

    /// A general Savitzky–Golay design: window `window` (odd, `3 ≤ window ≤`
    /// [`MAX_WINDOW`]) and polynomial order `order < window`.
    ///
    /// The coefficients are the rows of the least-squares hat matrix
    /// `Q Qᵀ`, with `Q` an orthonormal basis of the polynomials of degree
    /// `≤ order` on the window's points (discrete Gram polynomials, built by
    /// Arnoldi with full re-orthogonalisation in f64), which is accurate to a
    /// few ulps for any window and order. Set-up costs `O(W²·P)` time and
    /// `W²` coefficients of memory; running costs `W` multiply-adds per
    /// sample (the paper's `sg5` runs near memory bandwidth).
    ///
    /// `SavGol::new(5, 2)` has the same coefficients as [`SavGol::sg5`] to
    /// rounding, but uses the general floating-point kernel and the label
    /// `sg:5:2`.
    ///
    /// # Errors
    /// [`SavGolError::WindowTooSmall`], [`SavGolError::EvenWindow`],
    /// [`SavGolError::WindowTooLarge`], [`SavGolError::OrderTooHigh`].
    ///
    /// # Examples
    /// ```
    /// use fogkit::savgol::SavGol;
    /// let sg = SavGol::new(7, 2).unwrap();
    /// // Classic 7-point quadratic: (−2, 3, 6, 7, 6, 3, −2) / 21.
    /// assert!((sg.interior()[3] - 7.0 / 21.0).abs() < 1e-15);
    /// assert_eq!(
    ///     SavGol::new(6, 2).unwrap_err().to_string(),
    ///     "Savitzky-Golay window must be odd, found 6"
    /// );
    /// assert_eq!(
    ///     SavGol::new(5, 5).unwrap_err().to_string(),
    ///     "order 5 must be less than the window 5"
    /// );
    /// ```
    pub fn new(window: usize, order: usize) -> Result<SavGol, SavGolError> {
        if window < 3 {
            return Err(SavGolError::WindowTooSmall { window });
        }
        if window.is_multiple_of(2) {
            return Err(SavGolError::EvenWindow { window });
        }
        if window > MAX_WINDOW {
            return Err(SavGolError::WindowTooLarge {
                window,
                max: MAX_WINDOW,
            });
        }
        if order >= window {
            return Err(SavGolError::OrderTooHigh { order, window });
        }
        Ok(SavGol {
            window,
            order,
            paper: false,
            rows: hat_matrix(window, order),
        })
    }

    /// The window length `W` (odd).
    pub fn window(&self) -> usize {
        self.window
    }

    /// The polynomial order `P`.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The half-width `h = (W − 1)/2`: the look-ahead of one pass, and the
    /// number of end rows at each end of a record.
    pub fn half_width(&self) -> usize {
        self.window / 2
    }

    /// Whether this is the paper's integer-weighted `sg5` ([`SavGol::sg5`]).
    pub fn is_sg5(&self) -> bool {
        self.paper
    }

    /// Coefficient row `j` (`0 ≤ j < W`): the weights of the `W` samples of a
    /// window that give the fit evaluated at position `j` of that window.
    /// Row `h` is the interior row; rows `0..h` give the first `h` outputs
    /// of a record (from its first `W` samples) and rows `h+1..W` the last
    /// `h` (from its last `W` samples). `None` if `j ≥ W`.
    ///
    /// # Examples
    /// ```
    /// use fogkit::savgol::SavGol;
    /// let sg = SavGol::sg5();
    /// assert_eq!(sg.row(0).unwrap()[0], 31.0 / 35.0); // eq. 8
    /// assert!(sg.row(5).is_none());
    /// ```
    pub fn row(&self, j: usize) -> Option<&[f64]> {
        (j < self.window).then(|| &self.rows[j * self.window..(j + 1) * self.window])
    }

    /// The interior row (row `h`), the convolution weights of the smoother.
    pub fn interior(&self) -> &[f64] {
        let h = self.half_width();
        &self.rows[h * self.window..(h + 1) * self.window]
    }

    /// All `W` coefficient rows in order (see [`SavGol::row`]).
    pub fn rows(&self) -> impl Iterator<Item = &[f64]> + '_ {
        self.rows.chunks_exact(self.window)
    }

    /// The design's label: `sg5` or `sg:W:P`.
    pub fn label(&self) -> String {
        if self.paper {
            "sg5".to_string()
        } else {
            format!("sg:{}:{}", self.window, self.order)
        }
    }

    /// Smooth `x` into `out` (same length); no allocation except for
    /// records shorter than the window (see the module docs).
    ///
    /// # Errors
    /// [`SavGolError::LengthMismatch`] if `out.len() != x.len()`.
    ///
    /// # Examples
    /// ```
    /// use fogkit::savgol::SavGol;
    /// let sg = SavGol::sg5();
    /// let x = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];
    /// let mut y = [0.0; 6];
    /// sg.smooth_into(&x, &mut y).unwrap();
    /// // eq. 7 at i = 2: (−3·1 + 12·2 + 17·4 + 12·8 − 3·16) / 35
    /// assert_eq!(y[2], (-3.0 + 24.0 + 68.0 + 96.0 - 48.0) / 35.0);
    /// assert!(sg.smooth_into(&x, &mut [0.0; 5]).is_err());
    /// ```
    pub fn smooth_into(&self, x: &[f64], out: &mut [f64]) -> Result<(), SavGolError> {
        if x.len() != out.len() {
            return Err(SavGolError::LengthMismatch {
                input: x.len(),
                output: out.len(),
            });
        }
        self.run_into(x, out);
        Ok(())
    }

    /// Smooth `x` into a new vector (see [`SavGol::smooth_into`]).
    ///
    /// # Examples
    /// ```
    /// use fogkit::savgol::SavGol;
    /// let y = SavGol::new(9, 4).unwrap().smooth(&[3.0; 12]);
    /// assert!(y.iter().all(|v| (v - 3.0).abs() < 1e-14));
    /// assert!(SavGol::sg5().smooth(&[]).is_empty());
    /// ```
    pub fn smooth(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; x.len()];
        self.run_into(x, &mut out);
        out
    }

    /// [`SavGol::smooth_into`] without the length check (`out.len() ==
    /// x.len()`).
    fn run_into(&self, x: &[f64], out: &mut [f64]) {
        let n = x.len();
        let (w, h) = (self.window, self.half_width());
        if n < w {
            self.short_into(x, out);
        } else {
            self.start_rows_into(&x[..w], &mut out[..h]);
            self.interior_into(x, &mut out[h..n - h]);
            self.end_rows_into(&x[n - w..], &mut out[n - h..]);
        }
    }

    /// Interior rows: `out[i] = Σ_k c[k]·x[i+k]` with `out.len() =
    /// x.len() − W + 1` (the caller guarantees it).
    #[inline]
    fn interior_into(&self, x: &[f64], out: &mut [f64]) {
        if self.paper {
            // long records: split over the cores (each output is independent,
            // so the result is the same bits as one pass)
            const PAR_MIN: usize = 1 << 20;
            const PAR_CHUNK: usize = 1 << 18;
            if out.len() >= PAR_MIN {
                use rayon::prelude::*;
                out.par_chunks_mut(PAR_CHUNK)
                    .enumerate()
                    .for_each(|(k, chunk)| {
                        let start = k * PAR_CHUNK;
                        let src = &x[start..start + chunk.len() + 4];
                        for (o, v) in chunk.iter_mut().zip(sg5_interior(src)) {
                            *o = v;
                        }
                    });
                return;
            }
            for (o, v) in out.iter_mut().zip(sg5_interior(x)) {
                *o = v;
            }
        } else {
            convolve(self.interior(), x, out);
        }
    }

    /// The same outputs as [`SavGol::interior_into`] (same arithmetic),
    /// appended to `out` (`x.len() ≥ W`); no zero-fill of the new space.
    #[inline]
    fn interior_extend(&self, x: &[f64], out: &mut Vec<f64>) {
        if self.paper {
            sg5_extend(x, out);
        } else {
            let c = self.interior();
            let m = x.len() + 1 - c.len();
            out.reserve(m);
            let mut acc = [0.0; CONV_BLOCK];
            let mut start = 0;
            while start < m {
                let len = CONV_BLOCK.min(m - start);
                let block = &mut acc[..len];
                convolve_block(c, &x[start..start + len + c.len() - 1], block);
                out.extend_from_slice(block);
                start += len;
            }
        }
    }

    /// The first `h` outputs from the first `W` samples `x`.
    fn start_rows_into(&self, x: &[f64], out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = self.apply_row(j, x);
        }
    }

    /// The last `h` outputs from the last `W` samples `x`.
    fn end_rows_into(&self, x: &[f64], out: &mut [f64]) {
        let first = self.half_width() + 1;
        for (j, o) in out.iter_mut().enumerate() {
            *o = self.apply_row(first + j, x);
        }
    }

    /// Row `j` applied to one window `x` (`x.len() == W`).
    #[inline]
    fn apply_row(&self, j: usize, x: &[f64]) -> f64 {
        if self.paper {
            sg5_row(&SG5_WEIGHTS[j], x)
        } else {
            dot_ascending(&self.rows[j * self.window..(j + 1) * self.window], x)
        }
    }

    /// The short-record rule: fit degree `min(P, n − 1)` over all `n < W`
    /// samples and evaluate at each one.
    fn short_into(&self, x: &[f64], out: &mut [f64]) {
        let n = x.len();
        if n <= self.order + 1 {
            out.copy_from_slice(x);
            return;
        }
        let hat = hat_matrix(n, self.order);
        for (o, row) in out.iter_mut().zip(hat.chunks_exact(n)) {
            *o = dot_ascending(row, x);
        }
    }
}

impl fmt::Display for SavGol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.label())
    }
}

impl FromStr for SavGol {
    type Err = SavGolError;

    /// Parse `sg5` (the paper's smoother) or `sg:W:P` (general design).
    ///
    /// # Examples
    /// ```
    /// use fogkit::savgol::SavGol;
    /// let sg: SavGol = "sg:7:3".parse().unwrap();
    /// assert_eq!((sg.window(), sg.order()), (7, 3));
    /// assert!("sg5".parse::<SavGol>().unwrap().is_sg5());
    /// assert!("sg:7".parse::<SavGol>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<SavGol, SavGolError> {
        let parse_err = || SavGolError::Parse {
            input: s.to_string(),
        };
        if s == "sg5" {
            return Ok(SavGol::sg5());
        }
        let mut parts = s.split(':');
        let (Some("sg"), Some(w), Some(p), None) =
            (parts.next(), parts.next(), parts.next(), parts.next())
        else {
            return Err(parse_err());
        };
        let num = |t: &str| -> Result<usize, SavGolError> {
            if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
                return Err(parse_err());
            }
            t.parse::<usize>().map_err(|_| parse_err())
        };
        SavGol::new(num(w)?, num(p)?)
    }
}

/// The paper's interior row, eq. 7: `(−3a + 12b + 17c + 12d − 3e) / 35`
/// for every five-sample window of `x` (`x.len() ≥ 4`), in order.
#[inline]
fn sg5_interior(x: &[f64]) -> impl Iterator<Item = f64> + '_ {
    let m = x.len() - 4;
    // Five equal-length shifted views: the zip has no bounds checks and
    // vectorises (each output is independent).
    let (a, b, c, d, e) = (
        &x[..m],
        &x[1..m + 1],
        &x[2..m + 2],
        &x[3..m + 3],
        &x[4..m + 4],
    );
    a.iter()
        .zip(b)
        .zip(c)
        .zip(d)
        .zip(e)
        .map(|((((&a, &b), &c), &d), &e)| {
            (-3.0 * a + 12.0 * b + 17.0 * c + 12.0 * d - 3.0 * e) / 35.0
        })
}

dispatched! {
/// [`sg5_interior`] of `x` appended to `out`, on the widest vector unit
/// (`crate::simd`: the same bits on every processor).
fn sg5_extend<'a>(x: &'a [f64], out: &'a mut Vec<f64>) -> () = sg5_extend_lanes;
}

#[inline(always)]
fn sg5_extend_lanes(x: &[f64], out: &mut Vec<f64>) {
    out.extend(sg5_interior(x));
}

/// One row of the paper's formulas (eqs. 7–11) on a five-sample window:
/// the integer-weighted sum, left to right, divided by 35. (`s + (−3)·x` is
/// bitwise `s − 3·x`, so this equals eq. 7 written out as in
/// [`sg5_interior`].)
#[inline]
fn sg5_row(w: &[i32; 5], x: &[f64]) -> f64 {
    let f = |k: usize| f64::from(w[k]);
    (f(0) * x[0] + f(1) * x[1] + f(2) * x[2] + f(3) * x[3] + f(4) * x[4])
        / f64::from(SG5_DENOMINATOR)
}

/// `Σ_k c[k]·x[k]`, summed in ascending `k`.
#[inline]
fn dot_ascending(c: &[f64], x: &[f64]) -> f64 {
    let mut s = c[0] * x[0];
    for (&ck, &xk) in c.iter().zip(x).skip(1) {
        s += ck * xk;
    }
    s
}

/// Outputs per block of the general kernel: the accumulators stay in L1.
const CONV_BLOCK: usize = 512;

/// `out[i] = Σ_k c[k]·x[i+k]`, each sum in ascending `k` (so an output does
/// not depend on where a block starts); `out.len() == x.len() − c.len() + 1`.
fn convolve(c: &[f64], x: &[f64], out: &mut [f64]) {
    let w = c.len();
    for (blk, o) in out.chunks_mut(CONV_BLOCK).enumerate() {
        let at = blk * CONV_BLOCK;
        convolve_block(c, &x[at..at + o.len() + w - 1], o);
    }
}

/// One block of [`convolve`]: the inner loops run across outputs and
/// vectorise.
#[inline]
fn convolve_block(c: &[f64], xs: &[f64], o: &mut [f64]) {
    let len = o.len();
    let c0 = c[0];
    for (oi, &xi) in o.iter_mut().zip(&xs[..len]) {
        *oi = c0 * xi;
    }
    for (k, &ck) in c.iter().enumerate().skip(1) {
        for (oi, &xi) in o.iter_mut().zip(&xs[k..k + len]) {
            *oi += ck * xi;
        }
    }
}

/// Orthonormal basis of the polynomials of degree `≤ p` on `n` equispaced
/// points (discrete Gram polynomials), `p + 1` columns of length `n`
/// stored one after the other; Arnoldi on the centred abscissae with two
/// rounds of full re-orthogonalisation (`p < n`).
fn gram_basis(n: usize, p: usize) -> Vec<f64> {
    let centre = (n as f64 - 1.0) / 2.0;
    let t: Vec<f64> = (0..n)
        .map(|k| (k as f64 - centre) / centre.max(1.0))
        .collect();
    let mut q = Vec::with_capacity(n * (p + 1));
    q.resize(n, 1.0 / (n as f64).sqrt());
    let mut v = vec![0.0; n];
    for m in 0..p {
        for ((vi, &qi), &ti) in v.iter_mut().zip(&q[m * n..(m + 1) * n]).zip(&t) {
            *vi = qi * ti;
        }
        for _ in 0..2 {
            for l in 0..=m {
                let ql = &q[l * n..(l + 1) * n];
                let d: f64 = ql.iter().zip(&v).map(|(a, b)| a * b).sum();
                for (vi, &qi) in v.iter_mut().zip(ql) {
                    *vi -= d * qi;
                }
            }
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        q.extend(v.iter().map(|a| a / norm));
    }
    q
}

/// The `n × n` least-squares hat matrix of polynomial fitting of degree
/// `min(order, n − 1)` on `n` equispaced points, row-major: row `j` evaluates
/// the fit at point `j`. Rows past the middle are mirrored from the first
/// half (`H[n−1−j][n−1−k] = H[j][k]`, exact by symmetry of the points).
fn hat_matrix(n: usize, order: usize) -> Vec<f64> {
    let mut hat = vec![0.0; n * n];
    let p = order.min(n.saturating_sub(1));
    if p + 1 >= n {
        for j in 0..n {
            hat[j * n + j] = 1.0;
        }
        return hat;
    }
    let q = gram_basis(n, p);
    let half = n.div_ceil(2);
    for j in 0..half {
        let row = &mut hat[j * n..(j + 1) * n];
        for m in 0..=p {
            let col = &q[m * n..(m + 1) * n];
            let qj = col[j];
            for (r, &qk) in row.iter_mut().zip(col) {
                *r += qj * qk;
            }
        }
    }
    if n % 2 == 1 {
        // Make the centre row exactly symmetric.
        let c = n / 2;
        for k in 0..c {
            let a = hat[c * n + k];
            let b = hat[c * n + n - 1 - k];
            let s = 0.5 * (a + b);
            hat[c * n + k] = s;
            hat[c * n + n - 1 - k] = s;
        }
    }
    for j in half..n {
        for k in 0..n {
            hat[j * n + k] = hat[(n - 1 - j) * n + (n - 1 - k)];
        }
    }
    hat
}

/// The streaming state of one pass of a smoother.
#[derive(Debug, Clone, Default)]
struct Pass {
    /// The last `min(seen, W)` input samples.
    hist: Vec<f64>,
    /// Samples pushed since the start of the record.
    seen: usize,
    /// Scratch for the windows that straddle `hist` and a new chunk.
    seam: Vec<f64>,
}

impl Pass {
    fn push(&mut self, d: &SavGol, input: &[f64], out: &mut Vec<f64>) {
        let w = d.window;
        let h = d.half_width();
        let mut rest = input;
        if self.seen < w {
            let take = (w - self.seen).min(rest.len());
            self.hist.extend_from_slice(&rest[..take]);
            self.seen += take;
            rest = &rest[take..];
            if self.seen < w {
                return;
            }
            // The first full window: the start rows and output h are final.
            let start = out.len();
            out.resize(start + h, 0.0);
            d.start_rows_into(&self.hist, &mut out[start..]);
            d.interior_extend(&self.hist, out);
        }
        if rest.is_empty() {
            return;
        }
        // `hist` holds the last W samples; each new sample completes the
        // window of the output h samples before it. First the windows that
        // straddle `hist` and `rest`, then those inside `rest`.
        let m = rest.len();
        let s = m.min(w - 1);
        self.seam.clear();
        self.seam.extend_from_slice(&self.hist[1..]);
        self.seam.extend_from_slice(&rest[..s]);
        d.interior_extend(&self.seam, out);
        if m >= w {
            d.interior_extend(rest, out);
        }
        self.seen += m;
        if m >= w {
            self.hist.clear();
            self.hist.extend_from_slice(&rest[m - w..]);
        } else {
            self.hist.drain(..m);
            self.hist.extend_from_slice(rest);
        }
    }

    fn finish(&mut self, d: &SavGol, out: &mut Vec<f64>) {
        let n = self.seen;
        let start = out.len();
        if n >= d.window {
            out.resize(start + d.half_width(), 0.0);
            d.end_rows_into(&self.hist, &mut out[start..]);
        } else if n > 0 {
            out.resize(start + n, 0.0);
            d.short_into(&self.hist, &mut out[start..]);
        }
        self.hist.clear();
        self.seen = 0;
    }
}

/// The smoothing stage: a [`SavGol`] design applied `passes` times.
///
/// Pass `k + 1` smooths the output of pass `k`, each pass with its own end
/// rows at the record's ends, exactly as calling [`SavGol::smooth`]
/// `passes` times (bit for bit, for any chunking). Interior outputs are
/// emitted as soon as their look-ahead of `h` samples per pass has arrived
/// (the first ones once a pass has seen its first `W` samples); the last
/// `h` of each pass, and records shorter than the window, are emitted by
/// [`Stage::finish`]. State is `O(W · passes)` plus scratch the size of a
/// chunk.
///
/// # Examples
/// ```
/// use fogkit::savgol::{SavGol, Smoother};
/// use fogkit::stage::{run_chunked, Stage};
/// let x: Vec<f64> = (0..100).map(|i| ((i * 37) % 11) as f64).collect();
/// let mut sm = Smoother::new(SavGol::sg5(), 2).unwrap();
/// let streamed = run_chunked(&mut sm, &x, &[3, 8, 1]);
/// let sg = SavGol::sg5();
/// assert_eq!(streamed, sg.smooth(&sg.smooth(&x)));
/// assert_eq!(sm.label(), "smooth:sg5:2");
/// assert_eq!(sm.lookahead(), 4);
/// ```
#[derive(Debug, Clone)]
pub struct Smoother {
    design: SavGol,
    passes: Vec<Pass>,
    scratch_a: Vec<f64>,
    scratch_b: Vec<f64>,
}

impl Smoother {
    /// A smoother applying `design` `passes` times
    /// (`1 ≤ passes ≤ `[`MAX_PASSES`](crate::stage::MAX_PASSES)).
    ///
    /// # Errors
    /// [`SavGolError::ZeroPasses`] if `passes == 0`,
    /// [`SavGolError::TooManyPasses`] above the maximum.
    ///
    /// # Examples
    /// ```
    /// use fogkit::savgol::{SavGol, Smoother};
    /// assert!(Smoother::new(SavGol::sg5(), 0).is_err());
    /// assert!(Smoother::new(SavGol::sg5(), 101).is_err());
    /// assert_eq!(Smoother::new(SavGol::sg5(), 3).unwrap().passes(), 3);
    /// ```
    pub fn new(design: SavGol, passes: usize) -> Result<Smoother, SavGolError> {
        if passes == 0 {
            return Err(SavGolError::ZeroPasses);
        }
        if passes > crate::stage::MAX_PASSES {
            return Err(SavGolError::TooManyPasses {
                found: passes,
                max: crate::stage::MAX_PASSES,
            });
        }
        Ok(Smoother {
            design,
            passes: vec![Pass::default(); passes],
            scratch_a: Vec::new(),
            scratch_b: Vec::new(),
        })
    }

    /// The design applied at each pass.
    pub fn design(&self) -> &SavGol {
        &self.design
    }

    /// The number of passes.
    pub fn passes(&self) -> usize {
        self.passes.len()
    }
}

impl Stage for Smoother {
    type Out = f64;

    fn push(&mut self, input: &[f64], out: &mut Vec<f64>) {
        let last = self.passes.len() - 1;
        if last == 0 {
            self.passes[0].push(&self.design, input, out);
            return;
        }
        let mut a = std::mem::take(&mut self.scratch_a);
        let mut b = std::mem::take(&mut self.scratch_b);
        a.clear();
        self.passes[0].push(&self.design, input, &mut a);
        for pass in &mut self.passes[1..last] {
            b.clear();
            pass.push(&self.design, &a, &mut b);
            std::mem::swap(&mut a, &mut b);
        }
        self.passes[last].push(&self.design, &a, out);
        self.scratch_a = a;
        self.scratch_b = b;
    }

    fn finish(&mut self, out: &mut Vec<f64>) {
        let last = self.passes.len() - 1;
        // `tail`: what the previous pass emitted at its end, pushed into the
        // next pass before that pass finishes.
        let mut tail = std::mem::take(&mut self.scratch_a);
        let mut next = std::mem::take(&mut self.scratch_b);
        tail.clear();
        for (k, pass) in self.passes.iter_mut().enumerate() {
            if k == last {
                pass.push(&self.design, &tail, out);
                pass.finish(&self.design, out);
            } else {
                next.clear();
                pass.push(&self.design, &tail, &mut next);
                pass.finish(&self.design, &mut next);
                std::mem::swap(&mut tail, &mut next);
            }
        }
        tail.clear();
        self.scratch_a = tail;
        self.scratch_b = next;
    }

    /// `passes · h`: each pass emits an interior output once the `h` samples
    /// after it have arrived (at the very start a pass waits for its first
    /// full window of `W = 2h + 1` samples).
    fn lookahead(&self) -> usize {
        self.passes.len() * self.design.half_width()
    }

    fn label(&self) -> String {
        format!("smooth:{}:{}", self.design.label(), self.passes.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dispatched interior rows are the baseline loops' bits.
    #[test]
    fn sg5_extend_is_the_baseline_loop() {
        let x: Vec<f64> = (0..10_007)
            .map(|i| ((i * 7919) % 113) as f64 * 0.37 + (i as f64).sin())
            .collect();
        for len in [5, 6, 9, 1000, 10_007] {
            let (mut fast, mut base) = (vec![7.0], vec![7.0]);
            sg5_extend(&x[..len], &mut fast);
            sg5_extend_lanes(&x[..len], &mut base);
            let bits = |v: &[f64]| v.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&base), "len {len}");
            assert_eq!(fast.len(), len - 3);
        }
    }

    #[test]
    fn pass_count_is_bounded_before_anything_is_allocated() {
        use crate::stage::MAX_PASSES;
        assert_eq!(
            Smoother::new(SavGol::sg5(), MAX_PASSES).unwrap().passes(),
            100
        );
        for n in [MAX_PASSES + 1, 1_000_000_000, usize::MAX] {
            assert_eq!(
                Smoother::new(SavGol::sg5(), n).unwrap_err(),
                SavGolError::TooManyPasses {
                    found: n,
                    max: MAX_PASSES
                }
            );
        }
    }

    #[test]
    fn sg5_float_rows_match_general_design() {
        let a = SavGol::sg5();
        let b = SavGol::new(5, 2).unwrap();
        for (ra, rb) in a.rows().zip(b.rows()) {
            for (x, y) in ra.iter().zip(rb) {
                assert!((x - y).abs() < 1e-15, "{x} vs {y}");
            }
        }
    }

    #[test]
    fn rows_sum_to_one_and_mirror() {
        for (w, p) in [(3, 1), (7, 3), (11, 2), (21, 5), (101, 7)] {
            let sg = SavGol::new(w, p).unwrap();
            for (j, row) in sg.rows().enumerate() {
                let s: f64 = row.iter().sum();
                assert!((s - 1.0).abs() < 1e-12, "W={w} P={p} row {j}: {s}");
                let mirror = sg.row(w - 1 - j).unwrap();
                for k in 0..w {
                    assert_eq!(row[k], mirror[w - 1 - k]);
                }
            }
        }
    }

    #[test]
    fn gram_basis_is_orthonormal() {
        let (n, p) = (31, 12);
        let q = gram_basis(n, p);
        for a in 0..=p {
            for b in 0..=p {
                let d: f64 = (0..n).map(|k| q[a * n + k] * q[b * n + k]).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((d - want).abs() < 1e-13, "({a},{b}) = {d}");
            }
        }
    }

    #[test]
    fn full_order_is_identity() {
        let sg = SavGol::new(5, 4).unwrap();
        let x = [1.5, -2.0, 7.0, 0.25, 3.0, 9.0, -1.0];
        assert_eq!(sg.smooth(&x), x.to_vec());
    }

    #[test]
    fn short_record_rule() {
        let sg = SavGol::sg5();
        assert_eq!(sg.smooth(&[1.0, 5.0, 2.0]), vec![1.0, 5.0, 2.0]);
        // n = 4 < 5: a quadratic over the 4 points keeps a quadratic.
        let x = [1.0, 2.0, 5.0, 10.0];
        let y = sg.smooth(&x);
        for (a, b) in x.iter().zip(&y) {
            assert!((a - b).abs() < 1e-13);
        }
        // and smooths a zig-zag towards its fit: [1,-1,1,-1] fit quadratic.
        let y = sg.smooth(&[1.0, -1.0, 1.0, -1.0]);
        let want = [0.6, 0.2, -0.2, -0.6];
        for (a, b) in y.iter().zip(&want) {
            assert!((a - b).abs() < 1e-14, "{y:?}");
        }
    }
}
