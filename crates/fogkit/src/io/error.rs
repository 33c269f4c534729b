//! [`ReadError`]: the one error type of the readers.

use std::fmt;
use std::io;

use super::{BinaryFormat, ColumnSel};

/// Where in the input something happened: a 1-based line of a text file or
/// a 0-based byte offset of a binary one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// 1-based line number (text input).
    Line(u64),
    /// 0-based byte offset (binary input).
    Byte(u64),
}

impl fmt::Display for Location {
    /// Written right after the file name: `:17` or `: byte 8000`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(n) => write!(f, ":{n}"),
            Location::Byte(n) => write!(f, ": byte {n}"),
        }
    }
}

/// Everything that can go wrong while reading a recording.
///
/// Every variant carries the file name as given (`<stdin>` for standard
/// input) and, where it applies, the 1-based line (text) or the byte offset
/// (binary). `Display` is one line, `file:line: what was found and what was
/// expected`, ready for `error: ...` on standard error.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened.
    Open {
        /// File name as given.
        file: String,
        /// The operating system's error.
        #[source]
        source: io::Error,
    },
    /// Reading failed after the file was opened.
    Io {
        /// File name as given.
        file: String,
        /// Where the read failed.
        at: Location,
        /// The operating system's error.
        #[source]
        source: io::Error,
    },
    /// No data at all (text: nothing but comments and blank lines).
    Empty {
        /// File name as given.
        file: String,
        /// What was expected instead, e.g. "a header or at least one sample".
        expected: &'static str,
    },
    /// Lines end in a lone CR (classic Mac OS), so the whole input reads
    /// as one line.
    CrLineEndings {
        /// File name as given.
        file: String,
        /// The (physical) line holding the lone CRs.
        line: u64,
    },
    /// A header line and no data row after it.
    HeaderOnly {
        /// File name as given.
        file: String,
        /// Line of the header.
        line: u64,
    },
    /// A row with a different number of fields than the first row.
    Ragged {
        /// File name as given.
        file: String,
        /// Line of the row.
        line: u64,
        /// Number of fields of the header (or first row).
        expected: usize,
        /// Number of fields found.
        found: usize,
    },
    /// A cell of a selected column that is neither empty nor a number.
    BadNumber {
        /// File name as given.
        file: String,
        /// Line of the row.
        line: u64,
        /// The column, by header name or (headerless file) 1-based index.
        column: ColumnSel,
        /// The cell's text (shortened when very long).
        found: String,
    },
    /// A non-finite rate value (NaN, ±inf, empty cell) with
    /// [`Missing::Error`](super::Missing::Error).
    NonFinite {
        /// File name as given.
        file: String,
        /// Line (text) or byte offset (binary) of the value.
        at: Location,
        /// The column (text input only).
        column: Option<ColumnSel>,
        /// The value's text; empty for an empty cell.
        found: String,
    },
    /// A column asked for (or the default one) is not in the file.
    NoColumn {
        /// File name as given.
        file: String,
        /// The column asked for.
        column: ColumnSel,
        /// The file's columns (header names, or `1`, `2`, ... without one).
        columns: Vec<String>,
    },
    /// No rate column was asked for, there is no column named `rate` and
    /// more than one column to choose from.
    NoRateColumn {
        /// File name as given.
        file: String,
        /// The file's columns.
        columns: Vec<String>,
    },
    /// A time cell that is empty, not finite, or not a number.
    BadTime {
        /// File name as given.
        file: String,
        /// Line of the row.
        line: u64,
        /// The time column.
        column: ColumnSel,
        /// The cell's text; empty for an empty cell.
        found: String,
    },
    /// A timestamp not greater than the one before it.
    NotIncreasing {
        /// File name as given.
        file: String,
        /// Line of the offending timestamp.
        line: u64,
        /// The time column.
        column: ColumnSel,
        /// The previous timestamp, as written in the file.
        previous: String,
        /// The offending timestamp, as written in the file.
        found: String,
    },
    /// A binary input whose size is not a multiple of the element size.
    TrailingBytes {
        /// File name as given.
        file: String,
        /// Total size in bytes.
        size: u64,
        /// The element format.
        format: BinaryFormat,
        /// Offset of the first trailing byte (= size rounded down to a
        /// multiple of the element size).
        offset: u64,
    },
    /// Every rate value was non-finite, so there is nothing to skip to or
    /// interpolate from.
    NoFiniteSamples {
        /// File name as given.
        file: String,
        /// The rate column (text input only).
        column: Option<ColumnSel>,
        /// How many non-finite values there were.
        missing: u64,
    },
    /// A sample rate was given ([`ReadOptions::sample_rate_hz`](super::ReadOptions::sample_rate_hz))
    /// with a time column whose nominal interval implies another rate,
    /// further apart than [`ReadOptions::rate_tolerance`](super::ReadOptions::rate_tolerance).
    RateMismatch {
        /// File name as given.
        file: String,
        /// Line of the row where the nominal interval was established (the
        /// last row of the median's intervals).
        line: u64,
        /// The time column.
        column: ColumnSel,
        /// The rate the time column implies, Hz: 1 / nominal interval.
        time_hz: f64,
        /// The rate given, Hz.
        given_hz: f64,
        /// The tolerance exceeded, relative (0.01 is 1 %).
        tolerance: f64,
    },
    /// A long time column whose nominal interval (the median of its first
    /// intervals) turns out to fit fewer than half of all its intervals.
    IrregularTime {
        /// File name as given.
        file: String,
        /// Last line of the input, where this is established.
        line: u64,
        /// The time column.
        column: ColumnSel,
        /// The nominal interval, s.
        nominal_s: f64,
        /// How many intervals it was the median of.
        prefix: u64,
        /// Intervals within the gap factor of it (either way).
        fitting: u64,
        /// All intervals.
        intervals: u64,
    },
    /// An option that cannot work with this input (e.g. a non-positive
    /// sample rate, a time column with binary input).
    BadOption {
        /// File name as given.
        file: String,
        /// What is wrong, e.g. "sample rate must be positive, got -1".
        message: String,
    },
}

/// Cut very long cell texts so an error stays one readable line.
pub(crate) fn shorten(bytes: &[u8]) -> String {
    const MAX: usize = 60;
    let s = String::from_utf8_lossy(bytes);
    if s.chars().count() <= MAX {
        s.into_owned()
    } else {
        let mut t: String = s.chars().take(MAX).collect();
        t.push('…');
        t
    }
}

/// `x` with at most `digits` significant digits, for human-readable
/// messages (`0.01`, `100`, `1.01`).
pub(crate) fn sig(x: f64, digits: i32) -> String {
    if x == 0.0 || !x.is_finite() {
        return x.to_string();
    }
    let mag = x.abs().log10().floor() as i32;
    let decimals = (digits - 1 - mag).clamp(0, 17) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn column_prefix(column: &Option<ColumnSel>) -> String {
    match column {
        Some(c) => format!(" column {c}:"),
        None => String::new(),
    }
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use ReadError::*;
        match self {
            Open { file, source } => write!(f, "{file}: cannot open: {source}"),
            Io { file, at, source } => write!(f, "{file}{at}: read error: {source}"),
            Empty { file, expected } => write!(f, "{file}: empty file: expected {expected}"),
            CrLineEndings { file, line } => write!(
                f,
                "{file}:{line}: lines end in a lone CR (carriage return, classic Mac OS): expected LF or CRLF line endings; convert the file first, e.g. tr '\\r' '\\n' < IN > OUT"
            ),
            HeaderOnly { file, line } => write!(
                f,
                "{file}:{line}: header only: expected at least one sample after it"
            ),
            Ragged {
                file,
                line,
                expected,
                found,
            } => write!(
                f,
                "{file}:{line}: expected {expected} fields, found {found}"
            ),
            BadNumber {
                file,
                line,
                column,
                found,
            } => write!(
                f,
                "{file}:{line}: column {column}: expected a number, found {found:?}"
            ),
            NonFinite {
                file,
                at,
                column,
                found,
            } => {
                let col = column_prefix(column);
                if found.is_empty() {
                    write!(
                        f,
                        "{file}{at}:{col} empty cell, expected a number \
                         (use --missing skip|interpolate)"
                    )
                } else {
                    write!(
                        f,
                        "{file}{at}:{col} non-finite value {found:?} \
                         (use --missing skip|interpolate)"
                    )
                }
            }
            NoColumn {
                file,
                column,
                columns,
            } => write!(
                f,
                "{file}: no column {column}; columns are: {}",
                columns.join(", ")
            ),
            NoRateColumn { file, columns } => write!(
                f,
                "{file}: no column 'rate' and {} columns to choose from \
                 (pick one with --column NAME|N); columns are: {}",
                columns.len(),
                columns.join(", ")
            ),
            BadTime {
                file,
                line,
                column,
                found,
            } => {
                if found.is_empty() {
                    write!(
                        f,
                        "{file}:{line}: time column {column}: expected a finite timestamp, \
                         found an empty cell"
                    )
                } else {
                    write!(
                        f,
                        "{file}:{line}: time column {column}: expected a finite timestamp, \
                         found {found:?}"
                    )
                }
            }
            NotIncreasing {
                file,
                line,
                column,
                previous,
                found,
            } => write!(
                f,
                "{file}:{line}: time column {column} is not increasing: {found} after {previous}"
            ),
            TrailingBytes {
                file,
                size,
                format,
                offset,
            } => write!(
                f,
                "{file}: size {size} bytes is not a multiple of the {format} element size {} \
                 ({} trailing bytes at offset {offset})",
                format.size(),
                size - offset
            ),
            NoFiniteSamples {
                file,
                column,
                missing,
            } => {
                let col = column_prefix(column);
                write!(
                    f,
                    "{file}:{col} no finite value to keep or interpolate from \
                     ({missing} non-finite values)"
                )
            }
            RateMismatch {
                file,
                line,
                column,
                time_hz,
                given_hz,
                tolerance,
            } => write!(
                f,
                "{file}:{line}: time column {column} gives {} Hz (median interval {} s), \
                 but --sample-rate gives {} Hz ({} % apart, more than {} %): \
                 drop --sample-rate to use the time column, or fix it \
                 (--time-column none ignores the timestamps)",
                sig(*time_hz, 6),
                sig(1.0 / time_hz, 6),
                sig(*given_hz, 6),
                sig((given_hz / time_hz - 1.0).abs() * 100.0, 3),
                sig(tolerance * 100.0, 6)
            ),
            IrregularTime {
                file,
                line,
                column,
                nominal_s,
                prefix,
                fitting,
                intervals,
            } => write!(
                f,
                "{file}:{line}: time column {column} has no steady interval: {} s, \
                 the median of the first {prefix} intervals, fits only {fitting} of \
                 {intervals}; give --time-column none --sample-rate HZ",
                sig(*nominal_s, 6)
            ),
            BadOption { file, message } => write!(f, "{file}: {message}"),
        }
    }
}

impl ReadError {
    /// The file name the error is about, as given (`<stdin>` for `-`).
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::ReadError;
    /// let e = ReadError::HeaderOnly { file: "rec.csv".into(), line: 1 };
    /// assert_eq!(e.file(), "rec.csv");
    /// assert_eq!(e.line(), Some(1));
    /// ```
    pub fn file(&self) -> &str {
        use ReadError::*;
        match self {
            Open { file, .. }
            | Io { file, .. }
            | Empty { file, .. }
            | HeaderOnly { file, .. }
            | CrLineEndings { file, .. }
            | Ragged { file, .. }
            | BadNumber { file, .. }
            | NonFinite { file, .. }
            | NoColumn { file, .. }
            | NoRateColumn { file, .. }
            | BadTime { file, .. }
            | NotIncreasing { file, .. }
            | TrailingBytes { file, .. }
            | NoFiniteSamples { file, .. }
            | RateMismatch { file, .. }
            | IrregularTime { file, .. }
            | BadOption { file, .. } => file,
        }
    }

    /// Where in the input the error is, when it is at one place.
    pub fn location(&self) -> Option<Location> {
        use ReadError::*;
        match self {
            Io { at, .. } | NonFinite { at, .. } => Some(*at),
            HeaderOnly { line, .. }
            | CrLineEndings { line, .. }
            | Ragged { line, .. }
            | BadNumber { line, .. }
            | BadTime { line, .. }
            | NotIncreasing { line, .. }
            | RateMismatch { line, .. }
            | IrregularTime { line, .. } => Some(Location::Line(*line)),
            TrailingBytes { offset, .. } => Some(Location::Byte(*offset)),
            _ => None,
        }
    }

    /// The 1-based line of a text input the error is about, if any.
    pub fn line(&self) -> Option<u64> {
        match self.location() {
            Some(Location::Line(n)) => Some(n),
            _ => None,
        }
    }

    /// The byte offset in a binary input the error is about, if any.
    pub fn byte_offset(&self) -> Option<u64> {
        match self.location() {
            Some(Location::Byte(n)) => Some(n),
            _ => None,
        }
    }
}
