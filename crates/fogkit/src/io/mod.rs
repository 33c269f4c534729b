//! Reading recordings and writing numbers.
//!
//! The readers follow `CLI.md`, "Reading a recording":
//!
//! * **Text**: CSV (comma) or TSV/whitespace (runs of tabs and spaces),
//!   chosen by [`ReadOptions::format`] or by extension ([`Format::from_path`]:
//!   `.csv` → CSV; `.tsv`, `.txt`, `.dat` → whitespace; `.f64`, `.f32`,
//!   `.i32`, `.i16` → little-endian binary; standard input and unknown
//!   extensions → CSV). Lines whose first non-blank character is `#`
//!   and blank lines are skipped. A first line with a field that is neither
//!   empty, nor a number, nor a missing-value word is a header; header
//!   names lose surrounding spaces and double quotes. CRLF line ends and a
//!   UTF-8 byte-order mark are fine.
//!   CSV fields may be double-quoted (`"12,5"` is one field; a quoted
//!   field cannot span lines). Whitespace-separated cells cannot be empty.
//!   Input whose first read holds a NUL byte, starts with a UTF-16
//!   byte-order mark, or is mostly control bytes and invalid UTF-8 is not
//!   text ([`ReadError::NotText`], which suggests `--format`).
//! * **Delimiter and decimal comma**: [`ReadOptions::delimiter`] splits
//!   any text format at that byte, CSV-style (empty and quoted fields);
//!   [`ReadOptions::decimal_comma`] reads `0,5` as 0.5, on its own path
//!   (the default parser is not slowed), and needs a delimiter other than
//!   a comma. The messages for a file that splits better at `;` or a tab,
//!   or holds numbers with a decimal comma, say which options to give.
//! * **Columns**: the rate column is [`ReadOptions::column`]; by default the
//!   column named `rate`, else the only column, else an error listing the
//!   columns. The time column is [`ReadOptions::time_column`]; by default
//!   the first of [`TIME_COLUMN_NAMES`] (`t`, `time`, `timestamp`, `t_s`)
//!   that the header has. Without a header the columns are called `1`,
//!   `2`, ... and are picked by number. Timestamps are in
//!   [`ReadOptions::time_unit`] (seconds by default) and converted to
//!   seconds; [`ReadSummary::time_unit_warning`] says when their median
//!   interval is implausible for that unit.
//! * **Binary**: [`BinaryFormat`], one sample per element, no header.
//! * **Missing values**: non-finite rate values (NaN, ±inf, empty cells,
//!   and the words of [`is_missing_token`]: `NA`, `N/A`, `#N/A`, `NULL`)
//!   are an error naming the first one unless [`Missing`] says to skip or
//!   interpolate them; the counts are in [`ReadSummary`].
//! * **Timestamps** must be finite and strictly increasing (else an error
//!   naming the line and both values). The nominal interval is the median
//!   of the intervals (of the first [`MEDIAN_INTERVALS`] in a longer
//!   record, checked at the end to fit most of them); an interval longer
//!   than [`ReadOptions::gap_factor`] × nominal is a gap, counted in the
//!   summary. The sample period ([`ReadSummary::time_interval_s`]) is the
//!   span divided by the number of nominal intervals in it, so gaps do not
//!   change it.
//!
//! Two layers: [`TextRows`] reads rows of any text recording and gives
//! `Option<f64>` cells of any columns (for commands that need several, some
//! of them sparse); [`RecordingReader`] reads the rate (and time) series of
//! a text or binary recording in chunks, with the checks above. Both stream:
//! memory use does not grow with the file (except while
//! [`Missing::Interpolate`] holds a run of missing values).
//!
//! Writers ([`write`](mod@write)): shortest round-trip numbers, a CSV writer, an f64le
//! writer.
//!
//! # Examples
//! ```
//! use fogkit::io::{ReadOptions, RecordingReader};
//! let data = b"# a comment\nt,rate\n0.0,10\n0.1,11\n0.2,12.5\n";
//! let mut r = RecordingReader::new(&data[..], "rec.csv", &ReadOptions::default())?;
//! assert!(r.has_time());
//! let rec = r.read_all()?;
//! assert_eq!(rec.values, [10.0, 11.0, 12.5]);
//! assert_eq!(rec.times, Some(vec![0.0, 0.1, 0.2]));
//! assert_eq!(rec.summary.samples, 3);
//! # Ok::<(), fogkit::io::ReadError>(())
//! ```

use std::fmt;
use std::str::FromStr;

mod binary;
mod error;
mod flags;
mod number;
mod recording;
mod source;
mod text;
pub mod write;

pub use binary::decode_binary;
pub use error::{
    escape_input, list_columns, quote_input, sig, Location, ReadError, MAX_LISTED_COLUMNS,
    MAX_LIST_BYTES, MAX_QUOTED_BYTES, MAX_QUOTED_CHARS,
};
pub use flags::{rate_unit, ReadFlags};
pub use number::parse_f64;
pub use recording::{
    read_all, Gap, ReadSummary, Recording, RecordingReader, MAX_PLAUSIBLE_INTERVAL_S,
    MEDIAN_INTERVALS, MIN_PLAUSIBLE_INTERVAL_S,
};
pub use text::{is_missing_token, Row, TextRows};

/// The relative tolerance the CLI allows between `--sample-rate` and the
/// rate a time column implies (1 %; see [`ReadOptions::rate_tolerance`]).
pub const RATE_TOLERANCE: f64 = 0.01;

/// Samples per chunk read by the `fogkit` tool's commands (and so the
/// chunks that [`Summary::of_chunks`](crate::stats::Summary::of_chunks)
/// merges to give `stats`' figures).
pub const READ_CHUNK: usize = 1 << 16;

/// The name used for standard input in messages (for the path `-`).
pub const STDIN_NAME: &str = "<stdin>";

/// A raw binary element format: one sample per element, no header.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BinaryFormat {
    /// IEEE 754 binary64, little-endian.
    F64Le,
    /// IEEE 754 binary32, little-endian (widened exactly to f64).
    F32Le,
    /// Two's-complement 32-bit integer, little-endian.
    I32Le,
    /// Two's-complement 16-bit integer, little-endian.
    I16Le,
    /// IEEE 754 binary64, big-endian.
    F64Be,
    /// IEEE 754 binary32, big-endian.
    F32Be,
    /// Two's-complement 32-bit integer, big-endian.
    I32Be,
    /// Two's-complement 16-bit integer, big-endian.
    I16Be,
}

impl BinaryFormat {
    /// Every format, in the order of `CLI.md`.
    pub const ALL: [BinaryFormat; 8] = [
        BinaryFormat::F64Le,
        BinaryFormat::F32Le,
        BinaryFormat::I32Le,
        BinaryFormat::I16Le,
        BinaryFormat::F64Be,
        BinaryFormat::F32Be,
        BinaryFormat::I32Be,
        BinaryFormat::I16Be,
    ];

    /// Element size in bytes.
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::BinaryFormat;
    /// assert_eq!(BinaryFormat::I16Be.size(), 2);
    /// assert_eq!(BinaryFormat::F64Le.size(), 8);
    /// ```
    pub fn size(self) -> usize {
        match self {
            BinaryFormat::F64Le | BinaryFormat::F64Be => 8,
            BinaryFormat::F32Le | BinaryFormat::F32Be => 4,
            BinaryFormat::I32Le | BinaryFormat::I32Be => 4,
            BinaryFormat::I16Le | BinaryFormat::I16Be => 2,
        }
    }

    /// Whether elements are floating point (and so may be non-finite).
    pub fn is_float(self) -> bool {
        matches!(
            self,
            BinaryFormat::F64Le | BinaryFormat::F64Be | BinaryFormat::F32Le | BinaryFormat::F32Be
        )
    }

    /// The name used on the command line, e.g. `f64le`.
    pub fn name(self) -> &'static str {
        match self {
            BinaryFormat::F64Le => "f64le",
            BinaryFormat::F32Le => "f32le",
            BinaryFormat::I32Le => "i32le",
            BinaryFormat::I16Le => "i16le",
            BinaryFormat::F64Be => "f64be",
            BinaryFormat::F32Be => "f32be",
            BinaryFormat::I32Be => "i32be",
            BinaryFormat::I16Be => "i16be",
        }
    }
}

impl fmt::Display for BinaryFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The format of a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Comma-separated text; fields may be double-quoted.
    Csv,
    /// Tab- or space-separated text: fields are separated by runs of tabs
    /// and spaces (so a cell cannot be empty).
    Tsv,
    /// Raw binary elements.
    Binary(BinaryFormat),
    /// Serial frames, decoded by a [`crate::frames::FrameDecoder`]
    /// (read with [`RecordingReader::from_frames`]; never chosen by
    /// extension or by name).
    Frames,
}

impl Format {
    /// The format implied by a path's extension (case-insensitive):
    /// `.csv` → CSV; `.tsv`, `.txt`, `.dat` → whitespace ([`Format::Tsv`]);
    /// `.f64`, `.f32`, `.i32`, `.i16` → little-endian binary of that type;
    /// standard input (`-`) and anything else → CSV.
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::{BinaryFormat, Format};
    /// assert_eq!(Format::from_path("run1.DAT"), Format::Tsv);
    /// assert_eq!(Format::from_path("run1.csv"), Format::Csv);
    /// assert_eq!(Format::from_path("run1.i16"), Format::Binary(BinaryFormat::I16Le));
    /// assert_eq!(Format::from_path("-"), Format::Csv);
    /// assert_eq!(Format::from_path("run1"), Format::Csv);
    /// ```
    pub fn from_path(path: &str) -> Format {
        let ext = std::path::Path::new(path)
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("tsv" | "txt" | "dat") => Format::Tsv,
            Some("f64") => Format::Binary(BinaryFormat::F64Le),
            Some("f32") => Format::Binary(BinaryFormat::F32Le),
            Some("i32") => Format::Binary(BinaryFormat::I32Le),
            Some("i16") => Format::Binary(BinaryFormat::I16Le),
            _ => Format::Csv,
        }
    }

    /// The name used on the command line (`csv`, `tsv`, `f64le`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Tsv => "tsv",
            Format::Binary(b) => b.name(),
            Format::Frames => "frames",
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Format {
    type Err = String;
    /// Parse `csv`, `tsv` (also `txt`, `whitespace`), or a binary format
    /// name, case-insensitively.
    ///
    /// ```
    /// use fogkit::io::{BinaryFormat, Format};
    /// assert_eq!("I16BE".parse::<Format>(), Ok(Format::Binary(BinaryFormat::I16Be)));
    /// assert!("xls".parse::<Format>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Self, String> {
        let l = s.to_ascii_lowercase();
        match l.as_str() {
            "csv" => return Ok(Format::Csv),
            "tsv" | "txt" | "whitespace" => return Ok(Format::Tsv),
            _ => {}
        }
        BinaryFormat::ALL
            .iter()
            .find(|b| b.name() == l)
            .map(|&b| Format::Binary(b))
            .ok_or_else(|| {
                format!(
                    "unknown format '{s}': expected csv, tsv, \
                     f64le, f32le, i32le, i16le, f64be, f32be, i32be or i16be"
                )
            })
    }
}

/// A column, by header name or by 1-based index.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum ColumnSel {
    /// The column whose header name is this (the first such).
    Name(String),
    /// The N-th column, counting from 1.
    Index(usize),
}

impl fmt::Display for ColumnSel {
    /// `'rate'` for a name (through [`escape_input`]: a name from a file
    /// cannot put control characters on the terminal), `2` for an index.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ColumnSel::Name(n) => write!(f, "'{}'", escape_input(n)),
            ColumnSel::Index(i) => write!(f, "{i}"),
        }
    }
}

impl FromStr for ColumnSel {
    type Err = String;
    /// All ASCII digits → [`ColumnSel::Index`], anything else (non-empty)
    /// → [`ColumnSel::Name`].
    ///
    /// ```
    /// use fogkit::io::ColumnSel;
    /// assert_eq!("2".parse::<ColumnSel>(), Ok(ColumnSel::Index(2)));
    /// assert_eq!("rate".parse::<ColumnSel>(), Ok(ColumnSel::Name("rate".into())));
    /// ```
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.trim();
        if s.is_empty() {
            return Err("empty column name: expected a name or a 1-based number".into());
        }
        if s.bytes().all(|b| b.is_ascii_digit()) {
            let i: usize = s
                .parse()
                .map_err(|_| format!("column number '{s}' is too large"))?;
            if i == 0 {
                return Err("column numbers start at 1, got 0".into());
            }
            Ok(ColumnSel::Index(i))
        } else {
            Ok(ColumnSel::Name(s.to_string()))
        }
    }
}

/// Which column holds timestamps.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum TimeColumn {
    /// The first of [`TIME_COLUMN_NAMES`] that the header has (and that is
    /// not the rate column); otherwise none.
    #[default]
    Auto,
    /// No time column, even if there is a `t`.
    Off,
    /// This column; an error if it does not exist.
    Column(ColumnSel),
}

/// The header names a time column is found by without a flag
/// ([`TimeColumn::Auto`]), in order of preference: the first that the
/// header has is taken. `t` must be lower-case (a capital `T` is more often
/// a temperature); the others match in any case (`Time`, `TIMESTAMP`).
pub const TIME_COLUMN_NAMES: [&str; 4] = ["t", "time", "timestamp", "t_s"];

/// Whether a header name is the automatic time column name `want` (one of
/// [`TIME_COLUMN_NAMES`]).
pub(crate) fn is_time_name(name: &str, want: &str) -> bool {
    if want == "t" {
        name == "t"
    } else {
        name.eq_ignore_ascii_case(want)
    }
}

/// The unit of a time column's timestamps; they are converted to seconds
/// as they are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TimeUnit {
    /// Seconds (the default).
    #[default]
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds.
    Ns,
}

impl TimeUnit {
    /// Every unit, largest first.
    pub const ALL: [TimeUnit; 4] = [TimeUnit::S, TimeUnit::Ms, TimeUnit::Us, TimeUnit::Ns];

    /// How many of this unit make a second (1, 10³, 10⁶, 10⁹): a timestamp
    /// in seconds is the value divided by this (one correctly rounded
    /// division, so `10` ms is exactly the f64 nearest 0.01 s).
    pub fn per_second(self) -> f64 {
        match self {
            TimeUnit::S => 1.0,
            TimeUnit::Ms => 1e3,
            TimeUnit::Us => 1e6,
            TimeUnit::Ns => 1e9,
        }
    }

    /// The name used on the command line: `s`, `ms`, `us`, `ns`.
    pub fn name(self) -> &'static str {
        match self {
            TimeUnit::S => "s",
            TimeUnit::Ms => "ms",
            TimeUnit::Us => "us",
            TimeUnit::Ns => "ns",
        }
    }
}

impl fmt::Display for TimeUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TimeUnit {
    type Err = String;
    /// `s`, `ms`, `us` (also `µs`) or `ns`, case-insensitively.
    ///
    /// ```
    /// use fogkit::io::TimeUnit;
    /// assert_eq!("MS".parse::<TimeUnit>(), Ok(TimeUnit::Ms));
    /// assert!("min".parse::<TimeUnit>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_lowercase().as_str() {
            "s" => Ok(TimeUnit::S),
            "ms" => Ok(TimeUnit::Ms),
            "us" | "µs" | "μs" => Ok(TimeUnit::Us),
            "ns" => Ok(TimeUnit::Ns),
            _ => Err(format!(
                "unknown time unit '{}': expected s, ms, us or ns",
                escape_input(s)
            )),
        }
    }
}

/// Parse a field delimiter as the command line gives it: one ASCII
/// character, or `tab` / `\t` for a tab. Refused: letters, digits and
/// the characters of numbers (`.`, `+`, `-`), the double quote, `#`
/// (comments), a space (use [`Format::Tsv`] for whitespace-separated
/// text), control characters other than tab, and anything longer.
///
/// # Examples
/// ```
/// use fogkit::io::parse_delimiter;
/// assert_eq!(parse_delimiter(";"), Ok(b';'));
/// assert_eq!(parse_delimiter("tab"), Ok(b'\t'));
/// assert_eq!(parse_delimiter("\\t"), Ok(b'\t'));
/// assert!(parse_delimiter(";;").is_err());
/// assert!(parse_delimiter("5").is_err());
/// ```
pub fn parse_delimiter(s: &str) -> Result<u8, String> {
    let shown = escape_input(s);
    let c = match s {
        "tab" | "TAB" | "\\t" | "\t" => return Ok(b'\t'),
        _ if s.chars().count() != 1 => {
            return Err(format!(
                "delimiter '{shown}': expected one character, e.g. ';' (or tab)"
            ))
        }
        _ => s.as_bytes()[0],
    };
    if !s.is_ascii() {
        return Err(format!("delimiter '{shown}': expected an ASCII character"));
    }
    let why = match c {
        b'\t' => return Ok(c),
        b' ' => "a space: use --format tsv for text separated by spaces",
        b'0'..=b'9' | b'.' | b'+' | b'-' => "it is part of numbers",
        b'a'..=b'z' | b'A'..=b'Z' => "letters are part of numbers (1e5, nan) and names",
        b'"' => "the double quote quotes fields",
        b'#' => "# starts a comment line",
        _ if c.is_ascii_control() => "a control character",
        _ => return Ok(c),
    };
    Err(format!("delimiter '{shown}' cannot be used: {why}"))
}

/// What to do with non-finite rate values (NaN, ±inf, empty cells).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Missing {
    /// Stop with an error naming the first one.
    #[default]
    Error,
    /// Drop them (and their timestamps); the count is reported.
    Skip,
    /// Fill each run linearly between the finite samples on either side
    /// (by time when there is a time column, else by index); a run at the
    /// start takes the first finite value, a run at the end the last one.
    /// The count is reported.
    Interpolate,
}

impl FromStr for Missing {
    type Err = String;
    /// `error`, `skip` or `interpolate`.
    ///
    /// ```
    /// use fogkit::io::Missing;
    /// assert_eq!("skip".parse::<Missing>(), Ok(Missing::Skip));
    /// ```
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "error" => Ok(Missing::Error),
            "skip" => Ok(Missing::Skip),
            "interpolate" => Ok(Missing::Interpolate),
            _ => Err(format!(
                "unknown value '{s}' for missing values: expected error, skip or interpolate"
            )),
        }
    }
}

/// How to read a recording. `Default` gives the `CLI.md` defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadOptions {
    /// The format; `None` picks it from the extension ([`Format::from_path`]).
    pub format: Option<Format>,
    /// The rate column; `None` for the default rule (`rate`, else the only
    /// column). Binary input has one column, `1`.
    pub column: Option<ColumnSel>,
    /// The time column (text only).
    pub time_column: TimeColumn,
    /// The sample rate in Hz, if known: without a time column it is the
    /// only time base; with one it sets the nominal interval 1/rate for gap
    /// detection (else the time column's median interval is nominal), and
    /// [`rate_tolerance`](Self::rate_tolerance) says how far the time
    /// column may disagree with it.
    pub sample_rate_hz: Option<f64>,
    /// With both [`sample_rate_hz`](Self::sample_rate_hz) and a time
    /// column: the largest relative difference accepted between the given
    /// rate and the one the time column's nominal (median) interval
    /// implies; beyond it reading fails with [`ReadError::RateMismatch`].
    /// `None` (the default) does not compare them: the given rate simply
    /// overrides the nominal interval. The CLI uses
    /// `Some(`[`RATE_TOLERANCE`]`)`.
    pub rate_tolerance: Option<f64>,
    /// What to do with non-finite rate values.
    pub missing: Missing,
    /// An interval longer than `gap_factor` × nominal is a gap (default 1.5).
    pub gap_factor: f64,
    /// The field delimiter of text input; `None`: the format's (a comma
    /// for CSV, runs of tabs and spaces for TSV). A delimiter splits like
    /// CSV does (fields may be empty or double-quoted), whatever the text
    /// format. See [`parse_delimiter`] for the characters allowed.
    pub delimiter: Option<u8>,
    /// Read numbers written with a decimal comma (`0,5` is 0.5; a point is
    /// still read as a decimal point, and there are no thousands
    /// separators). Needs a delimiter other than a comma
    /// ([`delimiter`](Self::delimiter), or TSV).
    pub decimal_comma: bool,
    /// The unit of the time column (converted to seconds as it is read).
    pub time_unit: TimeUnit,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            format: None,
            column: None,
            time_column: TimeColumn::Auto,
            sample_rate_hz: None,
            rate_tolerance: None,
            missing: Missing::Error,
            gap_factor: 1.5,
            delimiter: None,
            decimal_comma: false,
            time_unit: TimeUnit::S,
        }
    }
}

/// The separator of a text format with options: a byte, or runs of blanks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sep {
    /// Fields separated by this byte (CSV-style: empty and quoted fields).
    Byte(u8),
    /// Fields separated by runs of tabs and spaces.
    Blanks,
}

/// How the lines of a text recording are split and its cells read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Dialect {
    pub sep: Sep,
    pub decimal_comma: bool,
}

impl Dialect {
    /// The dialect of a text `format` with `opts`, or the message of a bad
    /// combination (a delimiter for binary input, a decimal comma with a
    /// comma delimiter).
    pub(crate) fn new(format: Format, opts: &ReadOptions) -> Result<Dialect, String> {
        let sep = match (format, opts.delimiter) {
            (Format::Binary(b), Some(_)) => {
                return Err(format!("--delimiter is for text input, not {b}"))
            }
            (Format::Binary(b), None) if opts.decimal_comma => {
                return Err(format!("--decimal-comma is for text input, not {b}"))
            }
            (_, Some(d)) => Sep::Byte(d),
            (Format::Tsv, None) => Sep::Blanks,
            _ => Sep::Byte(b','),
        };
        if opts.decimal_comma && sep == Sep::Byte(b',') {
            return Err("--decimal-comma needs a delimiter other than ',' \
                 (e.g. --delimiter ';', as a European Excel writes CSV)"
                .into());
        }
        Ok(Dialect {
            sep,
            decimal_comma: opts.decimal_comma,
        })
    }

    /// The default dialect of a text format.
    pub(crate) fn of(format: Format) -> Dialect {
        Dialect {
            sep: if format == Format::Tsv {
                Sep::Blanks
            } else {
                Sep::Byte(b',')
            },
            decimal_comma: false,
        }
    }
}

/// The name for messages of a path as given: `<stdin>` for `-`.
pub(crate) fn display_name(path: &str) -> String {
    if path == "-" {
        STDIN_NAME.to_string()
    } else {
        path.to_string()
    }
}
