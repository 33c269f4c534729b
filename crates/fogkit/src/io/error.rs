//! [`ReadError`]: the one error type of the readers.

use std::fmt;
use std::io;

use super::{BinaryFormat, ColumnSel, TimeUnit};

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
    /// Serial frames input in which the decoder found no valid frame.
    NoFrames {
        /// File name as given.
        file: String,
        /// The frame format's name.
        format: String,
        /// The bytes read.
        bytes: u64,
        /// The decoder's counts ([`crate::frames::FrameStats::summary`]).
        counts: String,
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
        /// What the header suggests, e.g. another delimiter.
        hint: Option<&'static str>,
    },
    /// Input read as text that is not text: it starts with a UTF-16
    /// byte-order mark, has a NUL byte, or is mostly control bytes and
    /// invalid UTF-8 (in its first 4 KiB): most likely a binary file.
    NotText {
        /// File name as given.
        file: String,
        /// Offset of the first offending byte (0 when it is the whole start).
        offset: u64,
        /// Whether it is UTF-16 text (a byte-order mark FF FE or FE FF).
        utf16: bool,
        /// What was found, e.g. "a NUL byte".
        reason: &'static str,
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
        /// What the first line suggests, e.g. another delimiter.
        hint: Option<&'static str>,
    },
    /// A cell of a selected column that is neither empty nor a number.
    BadNumber {
        /// File name as given.
        file: String,
        /// Line of the row.
        line: u64,
        /// The column, by header name or (headerless file) 1-based index.
        column: ColumnSel,
        /// The cell's text (escaped and capped when shown).
        found: String,
        /// What the cell suggests (another delimiter, a decimal comma).
        hint: Option<&'static str>,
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
        /// What the header suggests, e.g. another delimiter.
        hint: Option<&'static str>,
    },
    /// No rate column was asked for, there is no column named `rate` and
    /// more than one column to choose from.
    NoRateColumn {
        /// File name as given.
        file: String,
        /// The file's columns.
        columns: Vec<String>,
        /// What the header suggests, e.g. another delimiter.
        hint: Option<&'static str>,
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
    /// A cell of a column read beside the rate
    /// ([`RecordingReader::add_column`](super::RecordingReader::add_column))
    /// that is a non-finite number.
    NonFiniteCell {
        /// File name as given.
        file: String,
        /// Line of the row.
        line: u64,
        /// The column.
        column: ColumnSel,
        /// The cell's text.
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
        /// The unit the timestamps were read in.
        time_unit: TimeUnit,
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
    /// The whole record does not fit in memory: allocating its buffer
    /// failed (readers that hold the record, e.g.
    /// [`RecordingReader::read_all`](super::RecordingReader::read_all)).
    OutOfMemory {
        /// File name as given.
        file: String,
        /// Samples the buffer was to hold (for text input, those read so
        /// far and the next chunk: the record may be longer).
        samples: u64,
        /// Bytes those samples need (values, and timestamps with a time
        /// column).
        bytes: u64,
        /// Whether `samples` is the whole record (binary input of known
        /// size) rather than a lower bound.
        exact: bool,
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

/// A cell's text as read (invalid UTF-8 replaced); messages escape and
/// cap it when they print it ([`quote_input`]).
pub(crate) fn cell_text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The most characters of one name or value from the input that a message
/// shows ([`escape_input`]); the rest is counted, not shown.
pub const MAX_QUOTED_CHARS: usize = 200;

/// The most bytes one quoted item takes in a message once escaped: an
/// escape is up to ten bytes (`\u{e007f}`) and a character up to four, so
/// [`MAX_QUOTED_CHARS`] alone would not bound it.
pub const MAX_QUOTED_BYTES: usize = 240;

/// The most column names a message lists ([`list_columns`]); the rest are
/// counted.
pub const MAX_LISTED_COLUMNS: usize = 20;

/// The most bytes a column list takes in a message ([`list_columns`]);
/// the names that do not fit are counted with the rest. With two quoted
/// items and a list, a message stays well under 1000 bytes for a short
/// file name.
pub const MAX_LIST_BYTES: usize = 400;

/// Whether `c` is shown as an escape: control characters (C0, DEL, C1) and
/// the non-printing Unicode characters that can reorder, hide or break a
/// terminal line (format characters such as the bidirectional controls,
/// zero-width characters, the byte-order mark, line and paragraph
/// separators, tag characters).
fn non_printing(c: char) -> bool {
    c.is_control()
        || matches!(c as u32,
            0x00AD | 0x061C | 0x180E
            | 0x200B..=0x200F
            | 0x2028..=0x202E
            | 0x2060..=0x206F
            | 0xFEFF
            | 0xFFF9..=0xFFFB
            | 0x1D173..=0x1D17A
            | 0xE0000..=0xE007F)
}

fn escape_into(out: &mut String, s: &str, quote: Option<char>) {
    use fmt::Write as _;
    let start = out.len();
    let mut chars = s.chars().peekable();
    let mut taken = 0;
    while let Some(&c) = chars.peek() {
        if taken == MAX_QUOTED_CHARS || out.len() - start >= MAX_QUOTED_BYTES {
            break;
        }
        chars.next();
        taken += 1;
        if c == '\\' || Some(c) == quote {
            out.push('\\');
            out.push(c);
        } else if non_printing(c) {
            if (c as u32) < 0x100 {
                let _ = write!(out, "\\x{:02x}", c as u32);
            } else {
                let _ = write!(out, "\\u{{{:x}}}", c as u32);
            }
        } else {
            out.push(c);
        }
    }
    let more = chars.count();
    if more > 0 {
        let _ = write!(out, "… ({more} more characters)");
    }
}

/// A name or value from the input, safe to print in a one-line message:
/// control and non-printing characters as `\xNN` (below U+0100) or
/// `\u{NNNN}`, a backslash as `\\`, and at most [`MAX_QUOTED_CHARS`]
/// characters or [`MAX_QUOTED_BYTES`] bytes once escaped, the rest counted
/// as `… (N more characters)`. Every message
/// of [`ReadError`] (and [`ColumnSel`]'s `Display`) quotes input with it.
///
/// # Examples
/// ```
/// use fogkit::io::escape_input;
/// assert_eq!(escape_input("rate"), "rate");
/// assert_eq!(escape_input("\u{1b}[2J\u{7}x"), "\\x1b[2J\\x07x");
/// assert_eq!(escape_input("a\u{202e}b"), "a\\u{202e}b");
/// let long = "x".repeat(250);
/// assert_eq!(escape_input(&long), format!("{}… (50 more characters)", "x".repeat(200)));
/// ```
pub fn escape_input(s: &str) -> String {
    let mut out = String::with_capacity(s.len().min(4 * MAX_QUOTED_CHARS));
    escape_into(&mut out, s, None);
    out
}

/// [`escape_input`] in double quotes (a `"` inside escaped as `\"`), as
/// messages show cell texts: `"12,5"`.
///
/// # Examples
/// ```
/// use fogkit::io::quote_input;
/// assert_eq!(quote_input("12,5"), "\"12,5\"");
/// assert_eq!(quote_input("a\"b\n"), "\"a\\\"b\\x0a\"");
/// ```
pub fn quote_input(s: &str) -> String {
    let mut out = String::from("\"");
    escape_into(&mut out, s, Some('"'));
    out.push('"');
    out
}

/// The columns of a file for a message: the first [`MAX_LISTED_COLUMNS`]
/// names (fewer if they pass [`MAX_LIST_BYTES`]), each through
/// [`escape_input`], joined by `, `, then `… (N more)` for the rest.
///
/// # Examples
/// ```
/// use fogkit::io::list_columns;
/// let cols: Vec<String> = (1..=25).map(|i| format!("c{i}")).collect();
/// let l = list_columns(&cols);
/// assert!(l.starts_with("c1, c2, "));
/// assert!(l.ends_with("c20, … (5 more)"));
/// assert_eq!(list_columns(&["t".into(), "rate".into()]), "t, rate");
/// ```
pub fn list_columns(columns: &[String]) -> String {
    let mut out = String::new();
    let mut listed = 0;
    for c in columns.iter().take(MAX_LISTED_COLUMNS) {
        let name = escape_input(c);
        if listed > 0 && out.len() + 2 + name.len() > MAX_LIST_BYTES {
            break;
        }
        if listed > 0 {
            out.push_str(", ");
        }
        out.push_str(&name);
        listed += 1;
    }
    if columns.len() > listed {
        use fmt::Write as _;
        let _ = write!(out, ", … ({} more)", columns.len() - listed);
    }
    out
}

/// A byte count for people: `2.1 GB` (decimal units), `512 bytes`.
pub(crate) fn human_bytes(b: u64) -> String {
    const UNITS: [(&str, f64); 4] = [("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)];
    for (name, size) in UNITS {
        if b as f64 >= size {
            return format!("{} {name}", sig(b as f64 / size, 3));
        }
    }
    format!("{b} bytes")
}

/// `x` with at most `digits` significant digits, for human-readable
/// messages (`0.01`, `100`, `1.01`).
pub fn sig(x: f64, digits: i32) -> String {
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

/// A hint for a message: `; HINT` or nothing.
struct Hint<'a>(&'a Option<&'static str>);

impl fmt::Display for Hint<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(h) => write!(f, " ({h})"),
            None => Ok(()),
        }
    }
}

/// A time unit in words, for messages.
pub(crate) fn unit_words(u: TimeUnit) -> &'static str {
    match u {
        TimeUnit::S => "seconds",
        TimeUnit::Ms => "milliseconds",
        TimeUnit::Us => "microseconds",
        TimeUnit::Ns => "nanoseconds",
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
            NoFrames {
                file,
                format,
                bytes,
                counts,
            } => write!(
                f,
                "{file}: no valid {format} frame in {bytes} bytes ({counts}): is it a {format} capture?"
            ),
            CrLineEndings { file, line } => write!(
                f,
                "{file}:{line}: lines end in a lone CR (carriage return, classic Mac OS): expected LF or CRLF line endings; convert the file first, e.g. tr '\\r' '\\n' < IN > OUT"
            ),
            HeaderOnly { file, line, hint } => write!(
                f,
                "{file}:{line}: header only: expected at least one sample after it{}",
                Hint(hint)
            ),
            NotText {
                file,
                offset,
                utf16: true,
                ..
            } => write!(
                f,
                "{file}: byte {offset}: UTF-16 text (byte-order mark FF FE or FE FF): \
                 expected UTF-8 or ASCII text; save it as UTF-8 (Excel: CSV UTF-8), or \
                 convert it, e.g. iconv -f UTF-16 -t UTF-8 IN > OUT"
            ),
            NotText {
                file,
                offset,
                reason,
                ..
            } => write!(
                f,
                "{file}: byte {offset}: expected text, found {reason}: is it binary? \
                 give its --format (f64le|f32le|i32le|i16le|f64be|f32be|i32be|i16be), \
                 or name it .f64, .f32, .i32 or .i16 (little-endian)"
            ),
            Ragged {
                file,
                line,
                expected,
                found,
                hint,
            } => write!(
                f,
                "{file}:{line}: expected {expected} fields, found {found}{}",
                Hint(hint)
            ),
            BadNumber {
                file,
                line,
                column,
                found,
                hint,
            } => write!(
                f,
                "{file}:{line}: column {column}: expected a number, found {}{}",
                quote_input(found),
                Hint(hint)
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
                } else if super::is_missing_token(found.as_bytes()) {
                    write!(
                        f,
                        "{file}{at}:{col} missing value {}, expected a number \
                         (use --missing skip|interpolate)",
                        quote_input(found)
                    )
                } else {
                    write!(
                        f,
                        "{file}{at}:{col} non-finite value {} \
                         (use --missing skip|interpolate)",
                        quote_input(found)
                    )
                }
            }
            NoColumn {
                file,
                column,
                columns,
                hint,
            } => write!(
                f,
                "{file}: no column {column}; columns are: {}{}",
                list_columns(columns),
                Hint(hint)
            ),
            NoRateColumn {
                file,
                columns,
                hint,
            } => write!(
                f,
                "{file}: no column 'rate' and {} columns to choose from \
                 (pick one with --column NAME|N); columns are: {}{}",
                columns.len(),
                list_columns(columns),
                Hint(hint)
            ),
            NonFiniteCell {
                file,
                line,
                column,
                found,
            } => write!(
                f,
                "{file}:{line}: column {column}: expected a finite number or an empty cell, found {}",
                quote_input(found)
            ),
            BadTime {
                file,
                line,
                column,
                found,
            } => {
                let shown = if found.is_empty() {
                    "an empty cell".to_string()
                } else {
                    quote_input(found)
                };
                write!(
                    f,
                    "{file}:{line}: time column {column}: expected a finite timestamp, \
                     found {shown}"
                )
            }
            NotIncreasing {
                file,
                line,
                column,
                previous,
                found,
            } => write!(
                f,
                "{file}:{line}: time column {column} is not increasing: {} after {}",
                escape_input(found),
                escape_input(previous)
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
                time_unit,
            } => {
                write!(
                    f,
                    "{file}:{line}: time column {column} gives {} Hz (median interval {} s), \
                     but --sample-rate gives {} Hz ({} % apart, more than {} %): ",
                    sig(*time_hz, 6),
                    sig(1.0 / time_hz, 6),
                    sig(*given_hz, 6),
                    sig((given_hz / time_hz - 1.0).abs() * 100.0, 3),
                    sig(tolerance * 100.0, 6)
                )?;
                // timestamps in another unit: the rates are 10^3k apart
                let want = time_unit.per_second() * given_hz / time_hz;
                match TimeUnit::ALL
                    .into_iter()
                    .find(|u| (u.per_second() / want - 1.0).abs() < 0.01)
                {
                    Some(u) if u != *time_unit => write!(
                        f,
                        "are the timestamps in {}? give --time-unit {u}",
                        unit_words(u)
                    ),
                    _ => write!(
                        f,
                        "drop --sample-rate to use the time column, or fix it \
                         (--time-column none ignores the timestamps)"
                    ),
                }
            }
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
            OutOfMemory {
                file,
                samples,
                bytes,
                exact,
            } => write!(
                f,
                "{file}: not enough memory to hold the record: {samples} samples{} need {} \
                 ({bytes} bytes){}",
                if *exact { "" } else { " read so far" },
                human_bytes(*bytes),
                if *exact { "" } else { ", and it goes on" }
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
    /// let e = ReadError::HeaderOnly { file: "rec.csv".into(), line: 1, hint: None };
    /// assert_eq!(e.file(), "rec.csv");
    /// assert_eq!(e.line(), Some(1));
    /// ```
    pub fn file(&self) -> &str {
        use ReadError::*;
        match self {
            Open { file, .. }
            | Io { file, .. }
            | Empty { file, .. }
            | NoFrames { file, .. }
            | HeaderOnly { file, .. }
            | NotText { file, .. }
            | CrLineEndings { file, .. }
            | Ragged { file, .. }
            | BadNumber { file, .. }
            | NonFinite { file, .. }
            | NoColumn { file, .. }
            | NoRateColumn { file, .. }
            | BadTime { file, .. }
            | NonFiniteCell { file, .. }
            | NotIncreasing { file, .. }
            | TrailingBytes { file, .. }
            | NoFiniteSamples { file, .. }
            | RateMismatch { file, .. }
            | IrregularTime { file, .. }
            | OutOfMemory { file, .. }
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
            | NonFiniteCell { line, .. }
            | NotIncreasing { line, .. }
            | RateMismatch { line, .. }
            | IrregularTime { line, .. } => Some(Location::Line(*line)),
            TrailingBytes { offset, .. } | NotText { offset, .. } => Some(Location::Byte(*offset)),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::{ReadOptions, RecordingReader};

    fn open_err(data: &[u8]) -> String {
        match RecordingReader::new(data, "x.csv", &ReadOptions::default()) {
            Err(e) => e.to_string(),
            Ok(mut r) => r.read_all().expect_err("should fail").to_string(),
        }
    }

    /// Issue 7 item 9: a header can no longer clear the terminal or set
    /// its title through an error message.
    #[test]
    fn header_names_are_escaped() {
        let e = open_err(b"t,a,\x1b[2J\x1b]0;X\x07x\n0,1,2\n");
        assert!(!e.chars().any(|c| c.is_control()), "{e:?}");
        assert!(e.contains(r"\x1b[2J\x1b]0;X\x07x"), "{e}");
        let e = open_err("t,a,b\u{202e}c\u{200b}\n0,1,2\n".as_bytes());
        assert!(e.contains(r"b\u{202e}c\u{200b}"), "{e}");
        // a bad cell too, and a backslash stays unambiguous
        let e = open_err(b"rate\n1\n\x1b[31m\\\n");
        assert!(e.ends_with(r#"found "\x1b[31m\\""#), "{e}");
        // C1 controls and DEL
        assert_eq!(escape_input("a\u{9b}b\u{7f}"), r"a\x9bb\x7f");
    }

    /// A 5·10⁶-column header once gave a 44 MB error line: the list is the
    /// first 20 names and a count, each name at most 200 characters.
    #[test]
    fn column_lists_and_long_names_are_capped() {
        let mut data = String::from("t");
        for i in 0..5_000_000 {
            data.push_str(&format!(",c{i}"));
        }
        data.push_str("\n0");
        data.push_str(&",0".repeat(5_000_000));
        data.push('\n');
        let e = open_err(data.as_bytes());
        assert!(
            e.len() < 600,
            "{} bytes: {}",
            e.len(),
            &e[..600.min(e.len())]
        );
        assert!(e.contains("5000001 columns"), "{e}");
        assert!(e.ends_with("c18, … (4999981 more)"), "{e}");
        let long = "n".repeat(10_000);
        let e = open_err(format!("t,{long},b\n0,1,2\n").as_bytes());
        assert!(e.contains("… (9800 more characters)"), "{e}");
        assert!(e.len() < 400, "{e}");
        // a long cell as well
        let e = open_err(format!("rate\n1\n{}\n", "z".repeat(100_000)).as_bytes());
        assert!(e.ends_with("… (99800 more characters)\""), "{e}");
    }
}
