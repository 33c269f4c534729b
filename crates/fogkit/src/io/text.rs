//! [`TextRows`]: rows of a CSV or whitespace-separated recording, with
//! numeric access to any column.

use std::io::{self, Read};

use super::error::cell_text;
use super::number::{parse_f64, parse_fast, parse_fast_prefix, parse_slow};
use super::source::{open_input, read_some, DynRead, BUF_SIZE};
use super::{ColumnSel, Dialect, Format, Location, ReadError, ReadOptions, Sep};

/// Lines longer than this are refused (most likely a binary file read as
/// text), so a missing newline cannot make the buffer grow without bound.
const MAX_LINE: usize = 64 * 1024 * 1024;

const BOM: &[u8] = b"\xEF\xBB\xBF";

/// Bytes kept after the end of the data in the buffer, so that the number
/// parser may load whole 8-byte words past the end of a field.
const SLACK: usize = 16;

/// A streaming reader of the rows of a text recording.
///
/// It skips comment lines (first non-blank character `#`) and blank lines,
/// detects a header (a first line with a field that is neither empty nor a
/// number), and checks that every row has as many fields as the first one.
/// Cells are parsed only when asked for ([`Row::number`]), so reading a few
/// columns of a wide file costs little. Memory use is one read buffer
/// (grown only for lines longer than it).
///
/// This is the lower layer: [`RecordingReader`](super::RecordingReader)
/// reads a rate and a time column on top of it; commands that need other
/// columns (some of them sparse, like a turntable `pos` that is empty while
/// it turns) use it directly.
///
/// # Examples
/// ```
/// use fogkit::io::{ColumnSel, Format, TextRows};
/// let data = b"rate,pos\n1.5,0\n1.6,\n1.7,90\n";
/// let mut rows = TextRows::new(&data[..], "rec.csv", Format::Csv)?;
/// let pos = rows.find(&ColumnSel::Name("pos".into()))?;
/// let mut got = Vec::new();
/// while let Some(row) = rows.next_row()? {
///     got.push(row.number(pos)?);
/// }
/// assert_eq!(got, [Some(0.0), None, Some(90.0)]);
/// # Ok::<(), fogkit::io::ReadError>(())
/// ```
pub struct TextRows<R = DynRead> {
    file: String,
    inner: R,
    dialect: Dialect,
    /// What the first line suggests when the file does not split as
    /// expected (another delimiter), for the messages.
    hint: Option<&'static str>,
    buf: Vec<u8>,
    /// Start of the unread bytes in `buf`.
    start: usize,
    /// End of the valid bytes in `buf`.
    end: usize,
    /// Bytes from `start` to `scan` are known to hold no newline.
    scan: usize,
    eof: bool,
    /// Number of the last line taken from the buffer.
    line_no: u64,
    bytes_read: u64,
    total: Option<u64>,
    columns: Vec<String>,
    has_header: bool,
    /// Field spans of the current row, in `buf` coordinates.
    spans: Vec<(usize, usize)>,
    /// The first data row, split during construction, not yet returned.
    pending: bool,
    /// A read failing with `WouldBlock` is a pause of the source, not an
    /// error ([`RecordingReader::set_pausable`](super::RecordingReader::set_pausable)).
    pausable: bool,
    /// The source paused: no more reads until [`TextRows::resume`].
    paused: bool,
}

/// One row of a [`TextRows`]: its line number and its fields.
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    file: &'a str,
    line: u64,
    buf: &'a [u8],
    spans: &'a [(usize, usize)],
    columns: &'a [String],
    has_header: bool,
    dialect: Dialect,
    hint: Option<&'static str>,
}

impl<'a> Row<'a> {
    /// The file name used in messages.
    pub fn file(&self) -> &'a str {
        self.file
    }

    /// The 1-based line number of the row in the file.
    pub fn line(&self) -> u64 {
        self.line
    }

    /// The number of fields (always the number of columns).
    pub fn len(&self) -> usize {
        self.spans.len()
    }

    /// Whether the row has no fields (never true: rows have at least one).
    pub fn is_empty(&self) -> bool {
        self.spans.is_empty()
    }

    /// The raw text of field `i` (0-based), without surrounding spaces and
    /// quotes; `None` past the last field.
    pub fn field(&self, i: usize) -> Option<&'a [u8]> {
        self.spans.get(i).map(|&(a, b)| &self.buf[a..b])
    }

    /// Field `i` (0-based) as a number: `None` for an empty cell (or `i`
    /// past the last field), an error naming the line and column for text
    /// that is not a number. `nan` and `inf` are numbers here, and so are
    /// the missing-value words of [`is_missing_token`] (`NA`, `N/A`, ...),
    /// read as NaN; checking finiteness is the caller's business.
    #[inline]
    pub fn number(&self, i: usize) -> Result<Option<f64>, ReadError> {
        match self.cell(i) {
            Cell::Num(v) => Ok(Some(v)),
            Cell::Empty => Ok(None),
            Cell::Bad => Err(self.bad_number(i)),
        }
    }

    /// Field `i` parsed, with a small return value for hot loops.
    #[inline]
    pub(crate) fn cell(&self, i: usize) -> Cell {
        match self.spans.get(i) {
            Some(&span) => parse_cell(self.buf, span, self.dialect.decimal_comma),
            None => Cell::Empty,
        }
    }

    /// The error for field `i` not being a number.
    #[cold]
    #[inline(never)]
    pub(crate) fn bad_number(&self, i: usize) -> ReadError {
        let found = self.field(i).unwrap_or_default();
        ReadError::BadNumber {
            file: self.file.to_string(),
            line: self.line,
            column: label(self.columns, self.has_header, i),
            found: cell_text(found),
            hint: cell_hint(found, self.dialect).or(self.hint),
        }
    }
}

/// The words read as a missing value (NaN), besides an empty cell and
/// `nan` (which is a number): `NA`, `N/A`, `#N/A` (what Excel writes for
/// a failed formula) and `NULL`, in any case.
///
/// # Examples
/// ```
/// use fogkit::io::is_missing_token;
/// assert!(is_missing_token(b"NA") && is_missing_token(b"n/a") && is_missing_token(b"#N/A"));
/// assert!(!is_missing_token(b"nan") && !is_missing_token(b"") && !is_missing_token(b"NAB"));
/// ```
pub fn is_missing_token(s: &[u8]) -> bool {
    const WORDS: [&[u8]; 4] = [b"na", b"n/a", b"#n/a", b"null"];
    s.len() <= 4 && WORDS.iter().any(|w| w.eq_ignore_ascii_case(s))
}

/// A cell that the fast parser did not take: the correctly rounded
/// parser, a decimal comma, a missing-value word, or bad.
#[inline(never)]
fn cell_slow(s: &[u8], decimal_comma: bool) -> Cell {
    let v = if decimal_comma {
        parse_decimal_comma(s)
    } else {
        // the fast parser has said no already
        parse_slow(s)
    };
    match v {
        Some(v) => Cell::Num(v),
        None => cell_not_number(s),
    }
}

/// A cell that the number parser refused: a missing-value word, or bad.
#[cold]
#[inline(never)]
fn cell_not_number(s: &[u8]) -> Cell {
    if is_missing_token(s) {
        Cell::Num(f64::NAN)
    } else {
        Cell::Bad
    }
}

/// The longest number read with a decimal comma (longer is not a number).
const MAX_DECIMAL_COMMA: usize = 64;

/// `s` as a number with `,` read as `.` (at most one of either).
fn parse_decimal_comma(s: &[u8]) -> Option<f64> {
    if s.len() > MAX_DECIMAL_COMMA {
        return None;
    }
    let mut b = [0u8; MAX_DECIMAL_COMMA];
    let mut points = 0;
    for (d, &c) in b.iter_mut().zip(s) {
        *d = if c == b',' { b'.' } else { c };
        points += usize::from(*d == b'.');
    }
    if points > 1 {
        return None;
    }
    parse_f64(&b[..s.len()])
}

/// Hint: another delimiter.
pub(crate) const HINT_SEMICOLON: &str =
    "is the file ';'-separated? give --delimiter ';' (and --decimal-comma for numbers written 0,5)";
/// Hint: a time column found by its name that does not hold numbers.
pub(crate) const HINT_AUTO_TIME: &str =
    "taken as the time column by its name: give --time-column none to ignore it";
/// Hint: tabs.
pub(crate) const HINT_TAB: &str =
    "is the file tab-separated? give --format tsv (or --delimiter tab)";
/// Hint: a decimal comma with another delimiter.
pub(crate) const HINT_DECIMAL_COMMA: &str =
    "numbers written with a decimal comma? give --decimal-comma";
/// Hint: a decimal comma in a comma-separated file (only quoted).
pub(crate) const HINT_COMMA_CSV: &str =
    "numbers written with a decimal comma? give --decimal-comma with the file's delimiter, e.g. --delimiter ';'";

/// What a cell that is not a number suggests about the reading options.
fn cell_hint(cell: &[u8], d: Dialect) -> Option<&'static str> {
    if d.sep != Sep::Byte(b';') && cell.contains(&b';') {
        return Some(HINT_SEMICOLON);
    }
    if matches!(d.sep, Sep::Byte(c) if c != b'\t') && cell.contains(&b'\t') {
        return Some(HINT_TAB);
    }
    if !d.decimal_comma && cell.contains(&b',') && parse_decimal_comma(cell).is_some() {
        return Some(if d.sep == Sep::Byte(b',') {
            HINT_COMMA_CSV
        } else {
            HINT_DECIMAL_COMMA
        });
    }
    None
}

/// What the first line suggests: a line that splits into more fields by
/// `;` or a tab than by the delimiter in use.
fn line_hint(line: &[u8], d: Dialect) -> Option<&'static str> {
    let fields = |sep: Sep| {
        let mut v = Vec::new();
        split(line, 0, line.len(), sep, &mut v);
        v.len()
    };
    let now = fields(d.sep);
    if d.sep != Sep::Byte(b';') && line.contains(&b';') && fields(Sep::Byte(b';')) > now {
        return Some(HINT_SEMICOLON);
    }
    if matches!(d.sep, Sep::Byte(c) if c != b'\t')
        && line.contains(&b'\t')
        && fields(Sep::Blanks) > now
    {
        return Some(HINT_TAB);
    }
    None
}

/// Bytes at the start of a text input that are checked for binary data.
const SNIFF: usize = 4096;

/// Why the start of an input is not text, if it is not: a UTF-16
/// byte-order mark, a NUL byte, or more than a quarter of control bytes
/// (other than tab, CR, LF) and invalid UTF-8. Returns the offset and the
/// reason.
fn not_text(head: &[u8]) -> Option<(u64, &'static str)> {
    if head.starts_with(b"\xFF\xFE") || head.starts_with(b"\xFE\xFF") {
        return Some((0, "utf16"));
    }
    if let Some(p) = head.iter().position(|&b| b == 0) {
        return Some((p as u64, "a NUL byte"));
    }
    if head.len() < 16 {
        return None;
    }
    let control = head
        .iter()
        .filter(|&&b| (b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r')) || b == 0x7F)
        .count();
    let invalid = String::from_utf8_lossy(head)
        .chars()
        .filter(|&c| c == char::REPLACEMENT_CHARACTER)
        .count();
    (4 * (control + invalid) > head.len()).then_some((0, "mostly control bytes and invalid UTF-8"))
}

/// A parsed cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Cell {
    /// A number (possibly non-finite).
    Num(f64),
    /// An empty cell.
    Empty,
    /// Text that is not a number.
    Bad,
}

/// The cell `buf[a..b]` (a trimmed, unquoted field) parsed: the one
/// definition of a cell's value, for rows and for blocks.
#[inline]
fn parse_cell(buf: &[u8], (a, b): (usize, usize), decimal_comma: bool) -> Cell {
    if a == b {
        return Cell::Empty;
    }
    let s = &buf[a..b];
    // the default path is the fast parser alone; anything it does not
    // take (long mantissas, `nan`, a decimal comma, `NA`, bad text) goes
    // to one call out of the loop
    match parse_fast(s) {
        Some(v) => Cell::Num(v),
        None => cell_slow(s, decimal_comma),
    }
}

/// What a column of a [`Block`] must hold; a cell that does not is left
/// to the row path, which reports it (or accepts it) exactly as it does
/// for any row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Want {
    /// Any number (non-finite ones too) or an empty cell (NaN).
    NumberOrEmpty,
    /// A finite number.
    Finite,
    /// A finite number or an empty cell (NaN).
    FiniteOrEmpty,
}

/// Rows parsed in bulk by [`TextRows::next_block`]: each wanted column's
/// values and each row's line number. Every row satisfies its columns'
/// [`Want`]s and, for the increasing column, is greater than the one
/// before it.
#[derive(Debug, Default)]
pub(crate) struct Block {
    /// One vector per wanted column, in the order asked for.
    pub cols: Vec<Vec<f64>>,
    /// The 1-based line number of each row.
    pub lines: Vec<u64>,
    /// The text (first 32 bytes) of the increasing column's cell in the
    /// block's last row, for the "not increasing" message of a later row.
    pub last_inc_text: Vec<u8>,
}

impl Block {
    /// The number of rows.
    pub fn len(&self) -> usize {
        self.lines.len()
    }
}

/// The read buffer's size in block parsing.
const BLOCK_BUF_SIZE: usize = 1 << 20;

/// At most about this many rows per block (by the bytes per line seen so
/// far): a block's columns are held twice while it is joined, so short
/// lines (a one-column file) must not make it large in memory.
const MAX_BLOCK_ROWS: usize = 1 << 16;

/// Bytes of complete lines below which a block is parsed on one thread.
const PAR_MIN_BYTES: usize = 64 * 1024;

/// Where a piece of a block stopped early: the first row the row path
/// must read.
#[derive(Debug, Clone, Copy)]
struct Stop {
    /// Byte offset of its line in the buffer.
    at: usize,
    /// The line number before it.
    line: u64,
}

/// One thread's share of a block.
#[derive(Debug, Default)]
pub(crate) struct Piece {
    cols: Vec<Vec<f64>>,
    lines: Vec<u64>,
    /// Lines in the piece (data, blank and comment lines) before `stop`, or
    /// all of them.
    lines_seen: u64,
    stop: Option<Stop>,
    /// First and last increasing values accepted.
    first_inc: Option<f64>,
    last_inc: Option<f64>,
    /// The last accepted increasing cell's span.
    last_inc_span: (usize, usize),
}

/// What the parsing of a piece needs to know about the file.
#[derive(Clone, Copy)]
struct Layout<'w> {
    dialect: Dialect,
    ncols: usize,
    want: &'w [(usize, Want)],
    /// Index into `want` of the column that must increase.
    inc: Option<usize>,
    /// The increasing column's values are divided by this (a time unit's
    /// ticks per second) before they are compared and kept, as the row
    /// path does.
    inc_div: f64,
}

/// Parse the complete lines `buf[s..e]` (the last one may lack its `\n`
/// only at the end of the input), numbered from `first_line`: the same
/// line handling, splitting and cell parsing as the row path, stopping at
/// the first row it would not accept (a ragged row, a cell against its
/// [`Want`], a non-increasing value).
fn parse_piece(buf: &[u8], s: usize, e: usize, first_line: u64, lay: Layout, p: &mut Piece) {
    p.cols.resize_with(lay.want.len(), Vec::new);
    for c in &mut p.cols {
        c.clear();
    }
    p.lines.clear();
    p.stop = None;
    p.first_inc = None;
    p.last_inc = None;
    let mut spans = Vec::with_capacity(lay.ncols);
    let mut line = first_line - 1;
    let mut i = s;
    // One column and no order to check: a line that the fast number parser
    // takes whole (no separator, space, quote, comment or decimal comma can
    // be in it) is the row's one cell, just as the loop below would split
    // and parse it, and always a finite number. The first other line ends
    // this loop and the one below goes on from it.
    if lay.ncols == 1 && lay.want.len() == 1 && lay.inc.is_none() {
        // (one scan: the number's end is its line's where `\n`, `\r\n` or
        // the end follows it, `parse_fast_prefix` stopping at neither)
        let col = &mut p.cols[0];
        while i < e {
            let Some((v, len)) = parse_fast_prefix(&buf[i..e]) else {
                break;
            };
            let end = i + len;
            let next = if end == e {
                e + 1
            } else if buf[end] == b'\n' {
                end + 1
            } else if buf[end] == b'\r' && end + 1 < e && buf[end + 1] == b'\n' {
                end + 2
            } else {
                break;
            };
            debug_assert!(v.is_finite());
            col.push(v);
            line += 1;
            p.lines.push(line);
            i = next;
        }
    }
    let plain = PlainRows::of(lay);
    if let Some(pr) = &plain {
        i = pr.take(buf, i, e, lay, p, &mut line);
    }
    // one pass over the bytes for lines and fields where the separator
    // allows it (see `Structural`; not from past `e`, where a last line
    // without `\n` leaves `i`); else a line at a time
    let start_pass = |i: usize| match lay.dialect.sep {
        Sep::Byte(d) if Structural::fits(d) && i < e => Some(Structural::new(buf, i, e, d)),
        _ => None,
    };
    let mut one_pass = start_pass(i);
    // after a row of this loop, the plain rows go back to `PlainRows::take`; a
    // try that takes fewer than PLAIN_RUN_MIN rows waits twice as many rows
    // as the one before (at most PLAIN_RETRY_MAX), so that rows it does not
    // take are seldom parsed twice
    let (mut wait, mut waited) = (1usize, 0usize);
    while i < e {
        let ls = i;
        let stop = Stop { at: ls, line };
        line += 1;
        if let Some(st) = &mut one_pass {
            let (le, next) = st.line(ls, &mut spans);
            i = next;
            if (le == ls || is_blank(buf[ls]) || buf[ls] == b'#') && skippable(&buf[ls..le]) {
                continue;
            }
            if !st.plain(&spans) {
                // quotes or padding: the row path's splitter decides
                split(buf, ls, le, lay.dialect.sep, &mut spans);
            }
        } else {
            let nl = find_byte(&buf[i..e], b'\n').map_or(e, |k| i + k);
            let mut le = nl;
            if le > ls && buf[le - 1] == b'\r' {
                le -= 1;
            }
            i = nl + 1;
            if skippable(&buf[ls..le]) {
                continue;
            }
            split(buf, ls, le, lay.dialect.sep, &mut spans);
        }
        let mut ok = spans.len() == lay.ncols;
        // check every wanted cell before pushing any, so that a stopped
        // row leaves the columns the same length
        let n0 = p.lines.len();
        if ok {
            for (k, &(ci, want)) in lay.want.iter().enumerate() {
                let mut v = match (parse_cell(buf, spans[ci], lay.dialect.decimal_comma), want) {
                    (Cell::Num(v), Want::NumberOrEmpty) => v,
                    (Cell::Num(v), _) if v.is_finite() => v,
                    (Cell::Empty, Want::NumberOrEmpty | Want::FiniteOrEmpty) => f64::NAN,
                    _ => {
                        ok = false;
                        break;
                    }
                };
                if Some(k) == lay.inc {
                    if lay.inc_div != 1.0 {
                        v /= lay.inc_div;
                    }
                    if p.last_inc.is_some_and(|last| v <= last) {
                        ok = false;
                        break;
                    }
                }
                p.cols[k].push(v);
            }
        }
        if !ok {
            for c in &mut p.cols {
                c.truncate(n0);
            }
            p.stop = Some(stop);
            p.lines_seen = stop.line + 1 - first_line;
            return;
        }
        if let Some(k) = lay.inc {
            let v = p.cols[k][n0];
            p.first_inc.get_or_insert(v);
            p.last_inc = Some(v);
            p.last_inc_span = spans[lay.want[k].0];
        }
        p.lines.push(line);
        if let Some(pr) = plain.as_ref().filter(|_| i < e) {
            waited += 1;
            if waited >= wait {
                waited = 0;
                let rows = p.lines.len();
                let j = pr.take(buf, i, e, lay, p, &mut line);
                if j > i {
                    i = j;
                    one_pass = start_pass(i);
                }
                wait = if p.lines.len() - rows >= PLAIN_RUN_MIN {
                    1
                } else {
                    (2 * wait).min(PLAIN_RETRY_MAX)
                };
            }
        }
    }
    p.lines_seen = line + 1 - first_line;
}

/// The most rows [`parse_piece`]'s general loop handles between two tries
/// of [`PlainRows::take`].
const PLAIN_RETRY_MAX: usize = 1024;

/// The rows a try of [`PlainRows::take`] from the general loop must take
/// for the next try to come after the next row.
const PLAIN_RUN_MIN: usize = 16;

/// The most columns [`PlainRows`] takes.
const PLAIN_MAX_COLS: usize = 64;

/// What [`PlainRows::take`] parses: the rows of `buf[i..e]` from `i` on
/// (numbered after `line`) that are plain, field by field without a split.
/// Each wanted cell is a number the fast parser takes whole, ended by the
/// delimiter or (the last field) the line's `\n` or `\r\n`; each other
/// cell any bytes without the delimiter or `\n`, with no quote at its start
/// and no padding at its ends; the increasing column increasing. Such a row
/// is what the loop of [`parse_piece`] makes of it: the same spans (no
/// quote, padding, comment or blank line for its splitter to see), the
/// same cells (a wanted one a finite number), the same checks. It stops at
/// the first other line (the loop goes on from there) and returns where.
/// Only for a byte delimiter that cannot be part of a number (so a
/// number's end is its field's), without a decimal comma.
struct PlainRows {
    delim: u8,
    /// Each column's index into the layout's wanted columns, or
    /// `usize::MAX`.
    want_of: [usize; PLAIN_MAX_COLS],
}

impl PlainRows {
    /// `None` where `lay`'s rows are never plain in this sense: one column
    /// (the one-column loop's), no byte delimiter or one that can be part
    /// of a number, a decimal comma, too many columns, none wanted, or a
    /// cell feeding two wanted columns.
    fn of(lay: Layout) -> Option<Self> {
        let Sep::Byte(delim) = lay.dialect.sep else {
            return None;
        };
        if lay.ncols < 2
            || !Structural::fits(delim)
            || b"0123456789+-.eE".contains(&delim)
            || lay.dialect.decimal_comma
            || lay.ncols > PLAIN_MAX_COLS
            || lay.want.is_empty()
        {
            return None;
        }
        let mut want_of = [usize::MAX; PLAIN_MAX_COLS];
        for (k, &(c, _)) in lay.want.iter().enumerate() {
            if c >= lay.ncols || want_of[c] != usize::MAX {
                return None;
            }
            want_of[c] = k;
        }
        Some(PlainRows { delim, want_of })
    }

    /// The plain rows from `i` on (the type's docs); where they stop.
    #[inline(never)]
    fn take(
        &self,
        buf: &[u8],
        mut i: usize,
        e: usize,
        lay: Layout,
        p: &mut Piece,
        line: &mut u64,
    ) -> usize {
        let (d, want_of, nw) = (self.delim, &self.want_of, lay.want.len());
        let mut vals = [0.0f64; PLAIN_MAX_COLS];
        // (the piece's running values in locals, written back once)
        let (mut last_inc, mut last_span, mut ln) = (p.last_inc, p.last_inc_span, *line);
        'rows: while i < e {
            if matches!(buf[i], b'#' | b' ' | b'\t' | b'\n' | b'\r' | b'"') {
                break;
            }
            let mut at = i;
            let mut inc_span = (0, 0);
            let mut next = e;
            for (c, &k) in want_of[..lay.ncols].iter().enumerate() {
                let fs = at;
                let fe = if k != usize::MAX {
                    let Some((v, len)) = parse_fast_prefix(&buf[fs..e]) else {
                        break 'rows;
                    };
                    vals[k] = v;
                    fs + len
                } else {
                    find_either(&buf[fs..e], d, b'\n').map_or(e, |q| fs + q)
                };
                // the field's end, and where the next field or line starts
                let cell_end = if c + 1 < lay.ncols {
                    if fe >= e || buf[fe] != d {
                        break 'rows;
                    }
                    at = fe + 1;
                    fe
                } else if fe < e && buf[fe] == b'\n' {
                    next = fe + 1;
                    if k == usize::MAX && fe > fs && buf[fe - 1] == b'\r' {
                        fe - 1
                    } else {
                        fe
                    }
                } else if k != usize::MAX && fe + 1 < e && buf[fe] == b'\r' && buf[fe + 1] == b'\n'
                {
                    next = fe + 2;
                    fe
                } else {
                    // (a last line without `\n`: the loop's)
                    break 'rows;
                };
                if k == usize::MAX && !plain_cell(buf, (fs, cell_end), d) {
                    break 'rows;
                }
                if Some(k) == lay.inc {
                    inc_span = (fs, cell_end);
                }
            }
            if let Some(k) = lay.inc {
                let mut v = vals[k];
                if lay.inc_div != 1.0 {
                    v /= lay.inc_div;
                }
                match last_inc {
                    Some(last) if v <= last => break,
                    None => p.first_inc = Some(v),
                    Some(_) => {}
                }
                vals[k] = v;
                last_inc = Some(v);
                last_span = inc_span;
            }
            for (col, &v) in p.cols.iter_mut().zip(&vals[..nw]) {
                col.push(v);
            }
            ln += 1;
            p.lines.push(ln);
            i = next;
        }
        (p.last_inc, p.last_inc_span, *line) = (last_inc, last_span, ln);
        i
    }
}

/// The delimiters and newlines of `buf[s..e]` found in one pass, eight
/// bytes at a time (an exact zero-byte mask of `word ^ byte×8` for each of
/// the two bytes), for [`parse_piece`]: a line's fields are the spans
/// between them, with no second scan of the line for its fields.
///
/// It gives the row path's spans (`split_delim` on the line cut at `\n`,
/// without its `\r`) whenever every field is [`plain`](Self::plain): no
/// quote and no padding at its ends; otherwise the caller re-splits the
/// line with the row path's splitter. Held by the property tests of
/// `tests/block_parse.rs` (blocks against rows).
struct Structural<'b> {
    buf: &'b [u8],
    end: usize,
    /// Start of the word of `mask`.
    base: usize,
    /// One high bit per matching byte of the word at `base` not yet taken.
    mask: u64,
    delim: u8,
}

impl<'b> Structural<'b> {
    /// Whether `delim` can be split this way: not a byte that the row
    /// path treats otherwise (a pad, a quote, the comment or line bytes).
    fn fits(delim: u8) -> bool {
        !matches!(delim, b' ' | b'"' | b'#' | b'\n' | b'\r')
    }

    fn new(buf: &'b [u8], s: usize, e: usize, delim: u8) -> Self {
        let mut st = Structural {
            buf,
            end: e,
            base: s,
            mask: 0,
            delim,
        };
        st.mask = st.load(s);
        st
    }

    /// High bit of each byte of the word at `at` (within `end`) that is
    /// the delimiter or `\n`.
    #[inline(always)]
    fn load(&self, at: usize) -> u64 {
        const LO: u64 = 0x0101_0101_0101_0101;
        const M: u64 = 0x7f7f_7f7f_7f7f_7f7f;
        // exact: the high bit of a byte is set iff the byte is zero
        let zeros = |x: u64| !(((x & M).wrapping_add(M)) | x | M);
        let n = self.end - at;
        let mut a = [0u8; 8];
        if n >= 8 {
            a.copy_from_slice(&self.buf[at..at + 8]);
        } else {
            a[..n].copy_from_slice(&self.buf[at..self.end]);
        }
        let w = u64::from_le_bytes(a);
        let m = zeros(w ^ (LO * u64::from(self.delim))) | zeros(w ^ (LO * u64::from(b'\n')));
        if n >= 8 {
            m
        } else {
            m & ((1u64 << (8 * n)) - 1)
        }
    }

    /// The next delimiter or newline at or after the current position.
    #[inline(always)]
    fn next(&mut self) -> Option<usize> {
        while self.mask == 0 {
            self.base += 8;
            if self.base >= self.end {
                return None;
            }
            self.mask = self.load(self.base);
        }
        let p = self.base + (self.mask.trailing_zeros() / 8) as usize;
        self.mask &= self.mask - 1;
        Some(p)
    }

    /// The fields of the line starting at `ls` (at the current position)
    /// into `spans`; returns the line's end (before its `\r\n` or `\n`)
    /// and the start of the next line.
    #[inline(always)]
    fn line(&mut self, ls: usize, spans: &mut Vec<(usize, usize)>) -> (usize, usize) {
        spans.clear();
        let mut fs = ls;
        let (mut le, next) = loop {
            match self.next() {
                Some(p) if self.buf[p] == b'\n' => break (p, p + 1),
                Some(p) => {
                    spans.push((fs, p));
                    fs = p + 1;
                }
                None => break (self.end, self.end),
            }
        };
        // (the byte before the last field is a delimiter or the line's
        // start, so a `\r` that ends the line is always in that field)
        if le > fs && self.buf[le - 1] == b'\r' {
            le -= 1;
        }
        spans.push((fs, le));
        (le, next)
    }

    /// Whether no field starts with a quote and none has padding at its
    /// ends (the row path's splitter would trim or unquote it).
    #[inline(always)]
    fn plain(&self, spans: &[(usize, usize)]) -> bool {
        spans
            .iter()
            .all(|&span| plain_cell(self.buf, span, self.delim))
    }
}

/// Whether the cell `buf[a..b]` of a line delimited by `delim` has no
/// quote at its start and no padding at its ends (a space, or a tab where
/// the delimiter is not one): a cell the row path's splitter leaves as it
/// is.
#[inline(always)]
fn plain_cell(buf: &[u8], (a, b): (usize, usize), delim: u8) -> bool {
    let pad = |c: u8| c == b' ' || (c == b'\t' && delim != b'\t');
    a == b || !(pad(buf[a]) || buf[a] == b'"' || pad(buf[b - 1]))
}

/// How a column is named in messages: its header name, or its 1-based
/// number in a headerless file.
fn label(columns: &[String], has_header: bool, i: usize) -> ColumnSel {
    match (has_header, columns.get(i)) {
        (true, Some(n)) => ColumnSel::Name(n.clone()),
        _ => ColumnSel::Index(i + 1),
    }
}

/// Position of the first `needle` in `hay`, eight bytes at a time (the
/// classic "has a zero byte" test on `word ^ needle×8`).
#[inline]
pub(crate) fn find_byte(hay: &[u8], needle: u8) -> Option<usize> {
    find_either(hay, needle, needle)
}

/// Position of the first byte of `hay` that is `a` or `b`, eight bytes at a
/// time (as [`find_byte`], on both needles' words).
#[inline]
pub(crate) fn find_either(hay: &[u8], a: u8, b: u8) -> Option<usize> {
    const LO: u64 = 0x0101_0101_0101_0101;
    const HI: u64 = 0x8080_8080_8080_8080;
    let zero = |w: u64| w.wrapping_sub(LO) & !w & HI;
    let (ra, rb) = (LO * u64::from(a), LO * u64::from(b));
    let mut chunks = hay.chunks_exact(8);
    let mut base = 0;
    for c in chunks.by_ref() {
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(c);
        let w = u64::from_le_bytes(bytes);
        let z = zero(w ^ ra) | zero(w ^ rb);
        if z != 0 {
            // The lowest flagged byte of each test is a true match, so the
            // lowest of both is the first match.
            return Some(base + (z.trailing_zeros() / 8) as usize);
        }
        base += 8;
    }
    chunks
        .remainder()
        .iter()
        .position(|&c| c == a || c == b)
        .map(|p| base + p)
}

#[inline]
fn is_blank(b: u8) -> bool {
    b == b' ' || b == b'\t'
}

/// Whether a line is blank or a comment.
fn skippable(line: &[u8]) -> bool {
    match line.iter().find(|&&b| !is_blank(b)) {
        None => true,
        Some(&b) => b == b'#',
    }
}

/// Split a line `buf[s..e]` into field spans with separator `sep`: a
/// small dispatcher, inlined into the row loop, over one function per
/// separator (so the comma's keeps its constant and its own frame).
#[inline(always)]
fn split(buf: &[u8], s: usize, e: usize, sep: Sep, spans: &mut Vec<(usize, usize)>) {
    match sep {
        Sep::Byte(b',') => split_csv(buf, s, e, spans),
        Sep::Byte(d) => split_other(buf, s, e, d, spans),
        Sep::Blanks => split_ws(buf, s, e, spans),
    }
}

/// Split a CSV line `buf[s..e]` into field spans (trimmed, unquoted).
#[inline(never)]
fn split_csv(buf: &[u8], s: usize, e: usize, spans: &mut Vec<(usize, usize)>) {
    split_delim(buf, s, e, b',', spans)
}

/// [`split_delim`] with another delimiter than the comma.
#[inline(never)]
fn split_other(buf: &[u8], s: usize, e: usize, delim: u8, spans: &mut Vec<(usize, usize)>) {
    split_delim(buf, s, e, delim, spans)
}

/// Split a line `buf[s..e]` separated by `delim` into field spans
/// (trimmed of spaces, and of tabs unless the delimiter is a tab;
/// unquoted), CSV-style.
#[inline(always)]
fn split_delim(buf: &[u8], s: usize, e: usize, delim: u8, spans: &mut Vec<(usize, usize)>) {
    let pad = |b: u8| b == b' ' || (b == b'\t' && delim != b'\t');
    spans.clear();
    let mut i = s;
    loop {
        while i < e && pad(buf[i]) {
            i += 1;
        }
        if i < e && buf[i] == b'"' {
            let fs = i + 1;
            let mut j = fs;
            let fe;
            loop {
                match buf[j..e].iter().position(|&b| b == b'"') {
                    None => {
                        // Unterminated quote: the field runs to the end.
                        fe = e;
                        j = e;
                        break;
                    }
                    Some(p) => {
                        let q = j + p;
                        if q + 1 < e && buf[q + 1] == b'"' {
                            j = q + 2;
                        } else {
                            fe = q;
                            j = q + 1;
                            break;
                        }
                    }
                }
            }
            while j < e && buf[j] != delim {
                j += 1;
            }
            spans.push((fs, fe));
            i = j;
        } else {
            let fs = i;
            i = find_byte(&buf[i..e], delim).map_or(e, |p| i + p);
            let mut fe = i;
            while fe > fs && pad(buf[fe - 1]) {
                fe -= 1;
            }
            spans.push((fs, fe));
        }
        if i >= e {
            break;
        }
        i += 1; // the delimiter
    }
}

/// Split a whitespace-separated line `buf[s..e]` into field spans
/// (surrounding double quotes removed).
#[inline(never)]
fn split_ws(buf: &[u8], s: usize, e: usize, spans: &mut Vec<(usize, usize)>) {
    spans.clear();
    let mut i = s;
    loop {
        while i < e && is_blank(buf[i]) {
            i += 1;
        }
        if i >= e {
            break;
        }
        let fs = i;
        while i < e && !is_blank(buf[i]) {
            i += 1;
        }
        if i - fs >= 2 && buf[fs] == b'"' && buf[i - 1] == b'"' {
            spans.push((fs + 1, i - 1));
        } else {
            spans.push((fs, i));
        }
    }
}

impl TextRows<DynRead> {
    /// Open a text recording; `path` `-` is standard input (named
    /// `<stdin>` in messages). `format` `None` picks CSV or whitespace by
    /// extension ([`Format::from_path`]).
    ///
    /// Reads up to the first data row, so an empty or header-only file is
    /// an error here.
    pub fn open(path: &str, format: Option<Format>) -> Result<Self, ReadError> {
        let format = format.unwrap_or_else(|| Format::from_path(path));
        if let Format::Binary(b) = format {
            return Err(ReadError::BadOption {
                file: super::display_name(path),
                message: format!("expected a text format (csv or tsv), got {b}"),
            });
        }
        let o = open_input(path)?;
        let mut r = Self::with_size(o.reader, &o.name, Dialect::of(format), o.size);
        r.start_reading()?;
        Ok(r)
    }

    /// Open a text recording with the text options of `opts`: its format
    /// (`None`: by extension), [`delimiter`](ReadOptions::delimiter) and
    /// [`decimal_comma`](ReadOptions::decimal_comma) (the other options
    /// are the [`RecordingReader`](super::RecordingReader)'s).
    ///
    /// # Errors
    /// As [`open`](Self::open), and [`ReadError::BadOption`] for a binary
    /// format or a decimal comma with a comma delimiter.
    pub fn open_with(path: &str, opts: &ReadOptions) -> Result<Self, ReadError> {
        let format = opts.format.unwrap_or_else(|| Format::from_path(path));
        let dialect = text_dialect(&super::display_name(path), format, opts)?;
        let o = open_input(path)?;
        let mut r = Self::with_size(o.reader, &o.name, dialect, o.size);
        r.start_reading()?;
        Ok(r)
    }
}

/// The dialect of a text format, or the error for a binary one or a bad
/// combination of options.
pub(crate) fn text_dialect(
    file: &str,
    format: Format,
    opts: &ReadOptions,
) -> Result<Dialect, ReadError> {
    if let Format::Binary(b) = format {
        return Err(ReadError::BadOption {
            file: file.to_string(),
            message: format!("expected a text format (csv or tsv), got {b}"),
        });
    }
    Dialect::new(format, opts).map_err(|message| ReadError::BadOption {
        file: file.to_string(),
        message,
    })
}

impl<R: Read> TextRows<R> {
    /// Read a text recording from any reader; `name` is used in messages.
    /// `format` must be [`Format::Csv`] or [`Format::Tsv`].
    ///
    /// Reads up to the first data row, so an empty or header-only input is
    /// an error here.
    pub fn new(reader: R, name: &str, format: Format) -> Result<Self, ReadError> {
        if let Format::Binary(b) = format {
            return Err(ReadError::BadOption {
                file: name.to_string(),
                message: format!("expected a text format (csv or tsv), got {b}"),
            });
        }
        let mut r = Self::with_size(reader, name, Dialect::of(format), None);
        r.start_reading()?;
        Ok(r)
    }

    /// [`new`](Self::new) with the text options of `opts` (see
    /// [`open_with`](TextRows::open_with)); without `opts.format` the
    /// format comes from `name`'s extension.
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::{ReadOptions, TextRows};
    /// let opts = ReadOptions { delimiter: Some(b';'), decimal_comma: true, ..Default::default() };
    /// let mut rows = TextRows::new_with(&b"t;rate\n0;228,5\n"[..], "x.csv", &opts)?;
    /// assert_eq!(rows.columns(), ["t", "rate"]);
    /// assert_eq!(rows.next_row()?.unwrap().number(1)?, Some(228.5));
    /// # Ok::<(), fogkit::io::ReadError>(())
    /// ```
    pub fn new_with(reader: R, name: &str, opts: &ReadOptions) -> Result<Self, ReadError> {
        let format = opts.format.unwrap_or_else(|| Format::from_path(name));
        let dialect = text_dialect(name, format, opts)?;
        let mut r = Self::with_size(reader, name, dialect, None);
        r.start_reading()?;
        Ok(r)
    }

    pub(crate) fn with_size(reader: R, name: &str, dialect: Dialect, total: Option<u64>) -> Self {
        TextRows {
            file: name.to_string(),
            inner: reader,
            dialect,
            hint: None,
            buf: vec![0; BUF_SIZE + SLACK],
            start: 0,
            end: 0,
            scan: 0,
            eof: false,
            line_no: 0,
            bytes_read: 0,
            total,
            columns: Vec::new(),
            has_header: false,
            spans: Vec::new(),
            pending: false,
            pausable: false,
            paused: false,
        }
    }

    /// Treat `WouldBlock` from the source as a pause (see
    /// [`RecordingReader::set_pausable`](super::RecordingReader::set_pausable)).
    pub(crate) fn set_pausable(&mut self, on: bool) {
        self.pausable = on;
    }

    /// Whether the source paused since the last [`TextRows::resume`]: the
    /// rows it gave are taken, a partial last line waits for its newline.
    pub(crate) fn paused(&self) -> bool {
        self.paused
    }

    /// Read from the source again after a pause.
    pub(crate) fn resume(&mut self) {
        self.paused = false;
    }

    /// Read the header (if any) and the first data row.
    pub(crate) fn start_reading(&mut self) -> Result<(), ReadError> {
        // what the first read gives (a whole buffer for a file), not more:
        // reading ahead would move a read error before the first line
        if self.end == 0 && !self.eof {
            self.refill()?;
        }
        if let Some((offset, why)) = not_text(&self.buf[..self.end.min(SNIFF)]) {
            return Err(ReadError::NotText {
                file: self.file.clone(),
                offset,
                utf16: why == "utf16",
                reason: why,
            });
        }
        let (s, e) = loop {
            match self.next_line()? {
                None => {
                    return Err(ReadError::Empty {
                        file: self.file.clone(),
                        expected: "a header or at least one sample",
                    })
                }
                // a lone CR inside the first line: CR-only line endings,
                // the whole input would read as one line
                Some((s, e)) if self.buf[s..e].contains(&b'\r') => {
                    return Err(ReadError::CrLineEndings {
                        file: self.file.clone(),
                        line: self.line_no,
                    })
                }
                Some((s, e)) if skippable(&self.buf[s..e]) => continue,
                Some(r) => break r,
            }
        };
        self.split(s, e);
        self.hint = line_hint(&self.buf[s..e], self.dialect);
        let dc = self.dialect.decimal_comma;
        let header = self.spans.iter().any(|&(a, b)| {
            let f = &self.buf[a..b];
            a < b
                && !is_missing_token(f)
                && if dc {
                    parse_decimal_comma(f).is_none()
                } else {
                    parse_f64(f).is_none()
                }
        });
        if !header {
            self.columns = (1..=self.spans.len()).map(|i| i.to_string()).collect();
            self.pending = true;
            return Ok(());
        }
        self.has_header = true;
        self.columns = self
            .spans
            .iter()
            .enumerate()
            .map(|(i, &(a, b))| {
                let raw = String::from_utf8_lossy(&self.buf[a..b]).replace("\"\"", "\"");
                let name = raw.trim_matches(|c: char| c == '"' || c.is_whitespace());
                if name.is_empty() {
                    (i + 1).to_string()
                } else {
                    name.to_string()
                }
            })
            .collect();
        let header_line = self.line_no;
        if self.next_data_row()? {
            self.pending = true;
            Ok(())
        } else {
            Err(ReadError::HeaderOnly {
                file: self.file.clone(),
                line: header_line,
                hint: self.hint,
            })
        }
    }

    /// The file name used in messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Column names: the header's, or `1`, `2`, ... without a header.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Whether the file has a header line.
    pub fn has_header(&self) -> bool {
        self.has_header
    }

    /// What the first line suggests when the file does not split as
    /// expected (e.g. `;` in a file read as CSV), for messages.
    pub(crate) fn hint(&self) -> Option<&'static str> {
        self.hint
    }

    /// Bytes read from the input so far (for progress).
    pub fn bytes_read(&self) -> u64 {
        self.bytes_read
    }

    /// The input's size, when it is a regular file opened by path.
    pub fn total_bytes(&self) -> Option<u64> {
        self.total
    }

    /// Bytes of the input taken as lines so far (read, less what waits in
    /// the buffer).
    pub(crate) fn bytes_consumed(&self) -> u64 {
        self.bytes_read - (self.end - self.start) as u64
    }

    /// The 0-based index of a column, or an error listing the columns.
    ///
    /// A name matches a header name exactly (the first such); without a
    /// header the names are `1`, `2`, ...
    pub fn find(&self, sel: &ColumnSel) -> Result<usize, ReadError> {
        let found = match sel {
            ColumnSel::Name(n) => self.columns.iter().position(|c| c == n),
            ColumnSel::Index(i) => (*i >= 1 && *i <= self.columns.len()).then(|| i - 1),
        };
        found.ok_or_else(|| ReadError::NoColumn {
            file: self.file.clone(),
            column: sel.clone(),
            columns: self.columns.clone(),
            hint: self.hint,
        })
    }

    /// How column `i` (0-based) is named in messages: `'name'` with a
    /// header, its 1-based number without.
    pub fn label(&self, i: usize) -> ColumnSel {
        label(&self.columns, self.has_header, i)
    }

    /// The next data row, or `None` at the end of the input.
    ///
    /// # Errors
    /// [`ReadError::Ragged`] for a row with a different number of fields,
    /// [`ReadError::Io`] when reading fails.
    pub fn next_row(&mut self) -> Result<Option<Row<'_>>, ReadError> {
        if self.pending {
            self.pending = false;
        } else if !self.next_data_row()? {
            return Ok(None);
        }
        Ok(Some(Row {
            file: &self.file,
            line: self.line_no,
            buf: &self.buf,
            spans: &self.spans,
            columns: &self.columns,
            has_header: self.has_header,
            dialect: self.dialect,
            hint: self.hint,
        }))
    }

    /// Read the next data row into `spans`; `false` at end of input.
    fn next_data_row(&mut self) -> Result<bool, ReadError> {
        loop {
            let Some((s, e)) = self.next_line()? else {
                return Ok(false);
            };
            if skippable(&self.buf[s..e]) {
                continue;
            }
            self.split(s, e);
            if self.spans.len() != self.columns.len() {
                return Err(ReadError::Ragged {
                    file: self.file.clone(),
                    line: self.line_no,
                    expected: self.columns.len(),
                    found: self.spans.len(),
                    hint: self.hint,
                });
            }
            return Ok(true);
        }
    }

    /// Parse the rows in the buffer in bulk, on rayon's threads when there
    /// are many: the columns `want` (0-based index and what it must hold),
    /// `inc` the index into `want` of a column that must increase (after
    /// `prev_inc`, the value of the row before). Returns the number of rows
    /// in `out` (the increasing column divided by `inc_div`, as the row path
    /// divides a time column by its unit); 0 means "read the next row with [`next_row`](Self::next_row)":
    /// the first data row not yet returned, a row the block does not accept
    /// (a ragged row, a cell against its `Want`, a value not increasing:
    /// the row path reports it, or reads it when it is fine there, e.g. a
    /// comment), a line longer than the buffer, or the end of the input.
    /// Rows are the same, with the same line numbers, as the row path
    /// gives.
    pub(crate) fn next_block(
        &mut self,
        want: &[(usize, Want)],
        (inc, inc_div): (Option<usize>, f64),
        prev_inc: Option<f64>,
        out: &mut Block,
        pieces: &mut Vec<Piece>,
    ) -> Result<usize, ReadError> {
        out.cols.resize_with(want.len(), Vec::new);
        for c in &mut out.cols {
            c.clear();
        }
        out.lines.clear();
        if self.pending {
            return Ok(0);
        }
        // blocks of BLOCK_BUF_SIZE: few enough that waking the threads is
        // cheap against parsing one
        if self.buf.len() < BLOCK_BUF_SIZE + SLACK {
            self.buf.resize(BLOCK_BUF_SIZE + SLACK, 0);
        }
        // a full buffer's worth of lines
        let cap = self.buf.len() - SLACK;
        if !self.eof && self.end - self.start < cap / 2 {
            self.refill()?;
        }
        let region_end = match self.buf[self.start..self.end]
            .iter()
            .rposition(|&b| b == b'\n')
        {
            _ if self.eof => self.end,
            Some(k) => self.start + k + 1,
            None => return Ok(0),
        };
        let (s, mut e) = (self.start, region_end);
        if s == e {
            return Ok(0);
        }
        // bounded in rows, by the bytes per line so far (the lines before
        // this block; at least 2 bytes, a digit and its newline)
        let per_line = (self.bytes_consumed() / self.line_no.max(1)).max(2) as usize;
        let cap_bytes = per_line.saturating_mul(MAX_BLOCK_ROWS);
        if e - s > cap_bytes {
            if let Some(j) = find_byte(&self.buf[s + cap_bytes..e], b'\n') {
                e = s + cap_bytes + j + 1;
            }
        }
        let lay = Layout {
            dialect: self.dialect,
            ncols: self.columns.len(),
            want,
            inc,
            inc_div,
        };
        // piece boundaries just after a newline
        let n_pieces = if e - s < PAR_MIN_BYTES {
            1
        } else {
            rayon::current_num_threads().clamp(1, 8)
        };
        let mut bounds = vec![s];
        for k in 1..n_pieces {
            let target = (s + (e - s) * k / n_pieces).max(*bounds.last().expect("non-empty"));
            match find_byte(&self.buf[target..e], b'\n') {
                Some(j) if target + j + 1 < e => bounds.push(target + j + 1),
                _ => break,
            }
        }
        bounds.push(e);
        let n_pieces = bounds.len() - 1;
        pieces.resize_with(n_pieces, Piece::default);
        // the pieces' columns are reserved here, on the calling thread, for
        // the rows their bytes should hold (so that the parsing threads
        // seldom allocate: memory allocated there stays in their own
        // arenas and adds to the peak)
        for (k, p) in pieces[..n_pieces].iter_mut().enumerate() {
            let rows = (bounds[k + 1] - bounds[k]) / per_line + 16;
            p.cols.resize_with(want.len(), Vec::new);
            for c in p.cols.iter_mut() {
                c.clear();
                c.reserve(rows);
            }
            p.lines.clear();
            p.lines.reserve(rows);
        }
        // each piece numbers its lines from 1; the join adds the lines
        // before it
        let buf = &self.buf[..];
        if n_pieces == 1 {
            parse_piece(buf, s, e, 1, lay, &mut pieces[0]);
        } else {
            // the calling thread parses the first piece itself (it would
            // only wait otherwise), rayon's threads the others
            let (first, rest) = pieces[..n_pieces].split_at_mut(1);
            let bounds = &bounds;
            rayon::in_place_scope(|sc| {
                for (k, p) in rest.iter_mut().enumerate() {
                    sc.spawn(move |_| parse_piece(buf, bounds[k + 1], bounds[k + 2], 1, lay, p));
                }
                parse_piece(buf, bounds[0], bounds[1], 1, lay, &mut first[0]);
            });
        }
        // join the pieces in order, up to the first one that stopped (or
        // whose first value does not follow the one before)
        let mut prev = prev_inc;
        let mut last_span = None;
        let mut stop: Option<Stop> = None;
        let mut base = self.line_no;
        for (k, p) in pieces[..n_pieces].iter().enumerate() {
            if let (Some(a), Some(b)) = (prev, p.first_inc) {
                if b <= a {
                    // the row path reads the piece's first row (or the
                    // blank and comment lines before it)
                    stop = Some(Stop {
                        at: bounds[k],
                        line: base,
                    });
                    break;
                }
            }
            for (o, c) in out.cols.iter_mut().zip(&p.cols) {
                o.extend_from_slice(c);
            }
            out.lines.extend(p.lines.iter().map(|l| l + base));
            if p.last_inc.is_some() {
                prev = p.last_inc;
                last_span = Some(p.last_inc_span);
            }
            if let Some(st) = p.stop {
                stop = Some(Stop {
                    line: st.line + base,
                    ..st
                });
                break;
            }
            base += p.lines_seen;
        }
        if let Some((a, b)) = last_span {
            out.last_inc_text.clear();
            out.last_inc_text
                .extend_from_slice(&self.buf[a..b.min(a + 32)]);
        }
        match stop {
            Some(st) => {
                self.start = st.at;
                self.line_no = st.line;
            }
            None => {
                self.start = e;
                self.line_no = base;
            }
        }
        self.scan = self.start;
        Ok(out.len())
    }

    #[inline]
    fn split(&mut self, s: usize, e: usize) {
        split(&self.buf, s, e, self.dialect.sep, &mut self.spans);
    }

    /// The next physical line as a range of `buf` (without `\n`, `\r\n`
    /// or, on line 1, a byte-order mark). Valid until the next call.
    fn next_line(&mut self) -> Result<Option<(usize, usize)>, ReadError> {
        loop {
            if let Some(p) = find_byte(&self.buf[self.scan..self.end], b'\n') {
                let nl = self.scan + p;
                let s = self.start;
                self.start = nl + 1;
                self.scan = self.start;
                return Ok(Some(self.finish_line(s, nl)));
            }
            self.scan = self.end;
            if self.eof {
                if self.start < self.end {
                    let (s, e) = (self.start, self.end);
                    self.start = e;
                    return Ok(Some(self.finish_line(s, e)));
                }
                return Ok(None);
            }
            if self.paused {
                // a partial line waits for its newline (or the end)
                return Ok(None);
            }
            self.refill()?;
        }
    }

    fn finish_line(&mut self, mut s: usize, mut e: usize) -> (usize, usize) {
        self.line_no += 1;
        if e > s && self.buf[e - 1] == b'\r' {
            e -= 1;
        }
        if self.line_no == 1 && self.buf[s..e].starts_with(BOM) {
            s += BOM.len();
        }
        (s, e)
    }

    /// Move the unread bytes to the front and read more.
    fn refill(&mut self) -> Result<(), ReadError> {
        if self.start > 0 {
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.scan -= self.start;
            self.start = 0;
        }
        if self.end == self.buf.len() - SLACK {
            if self.buf.len() >= MAX_LINE {
                return Err(ReadError::Io {
                    file: self.file.clone(),
                    at: Location::Line(self.line_no + 1),
                    source: io::Error::new(
                        io::ErrorKind::InvalidData,
                        "line longer than 64 MiB (is this a binary file? \
                         give its --format, e.g. f64le)",
                    ),
                });
            }
            let n = (self.buf.len() - SLACK) * 2 + SLACK;
            self.buf.resize(n, 0);
        }
        if self.paused {
            return Ok(());
        }
        let cap = self.buf.len() - SLACK;
        match read_some(&mut self.inner, &mut self.buf[self.end..cap]) {
            Ok(0) => self.eof = true,
            Ok(n) => {
                self.end += n;
                self.bytes_read += n as u64;
            }
            Err(e) if self.pausable && e.kind() == io::ErrorKind::WouldBlock => self.paused = true,
            Err(source) => {
                return Err(ReadError::Io {
                    file: self.file.clone(),
                    at: Location::Line(self.line_no + 1),
                    source,
                })
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn find_byte_agrees_with_position() {
        let hay: Vec<u8> = (0..200u32).map(|i| (i * 37 % 11) as u8).collect();
        for start in 0..40 {
            for len in 0..60 {
                let h = &hay[start..start + len];
                for needle in 0..12u8 {
                    assert_eq!(
                        find_byte(h, needle),
                        h.iter().position(|&b| b == needle),
                        "{start} {len} {needle}"
                    );
                }
            }
        }
        assert_eq!(find_byte(b"\x80\x81\n", b'\n'), Some(2));
        assert_eq!(
            find_byte(b"\x01\x00\x0a\x0b\xff\xfe\x0a\x00\x0a", b'\n'),
            Some(2)
        );
    }

    #[test]
    fn find_either_agrees_with_position() {
        // bytes 0..12 and the high bytes the borrow of the zero test meets
        let hay: Vec<u8> = (0..200u32)
            .map(|i| match i % 13 {
                11 => 0x80,
                12 => 0xff,
                _ => (i * 37 % 11) as u8,
            })
            .collect();
        for start in 0..40 {
            for len in 0..60 {
                let h = &hay[start..start + len];
                for a in 0..12u8 {
                    for b in [0u8, 3, 10, 11, 0x80, 0xff] {
                        assert_eq!(
                            find_either(h, a, b),
                            h.iter().position(|&c| c == a || c == b),
                            "{start} {len} {a} {b}"
                        );
                    }
                }
            }
        }
    }

    fn csv(line: &str) -> Vec<String> {
        let mut spans = Vec::new();
        let b = line.as_bytes();
        split_csv(b, 0, b.len(), &mut spans);
        spans.iter().map(|&(a, e)| line[a..e].to_string()).collect()
    }

    fn ws(line: &str) -> Vec<String> {
        let mut spans = Vec::new();
        let b = line.as_bytes();
        split_ws(b, 0, b.len(), &mut spans);
        spans.iter().map(|&(a, e)| line[a..e].to_string()).collect()
    }

    #[test]
    fn csv_splitting() {
        assert_eq!(csv("1,2,3"), ["1", "2", "3"]);
        assert_eq!(csv(" 1 , 2 ,3 "), ["1", "2", "3"]);
        assert_eq!(csv("1,,3"), ["1", "", "3"]);
        assert_eq!(csv("1,2,"), ["1", "2", ""]);
        assert_eq!(csv(",1"), ["", "1"]);
        assert_eq!(csv("x"), ["x"]);
        assert_eq!(csv("\"12,5\",3"), ["12,5", "3"]);
        assert_eq!(csv(" \"a\"\"b\" , c"), ["a\"\"b", "c"]);
        assert_eq!(csv("\"open,1"), ["open,1"]);
        assert_eq!(csv("\"\""), [""]);
    }

    fn delim(line: &str, d: u8) -> Vec<String> {
        let mut spans = Vec::new();
        let b = line.as_bytes();
        split(b, 0, b.len(), Sep::Byte(d), &mut spans);
        spans.iter().map(|&(a, e)| line[a..e].to_string()).collect()
    }

    #[test]
    fn delimiter_splitting() {
        assert_eq!(delim("0;228,5;25", b';'), ["0", "228,5", "25"]);
        assert_eq!(delim(" 0 ;\t1 ;", b';'), ["0", "1", ""]);
        assert_eq!(delim("\"a;b\";c", b';'), ["a;b", "c"]);
        assert_eq!(delim("1|2", b'|'), ["1", "2"]);
        // a tab delimiter: tabs separate (empty cells), spaces pad
        assert_eq!(delim("1\t\t 3 ", b'\t'), ["1", "", "3"]);
        assert_eq!(delim("t\trate", b'\t'), ["t", "rate"]);
    }

    #[test]
    fn one_pass_lines_match_the_row_splitter() {
        let text: &[u8] = b"1,2,3\n,,\n\r\n4,5\r\na b,c\t,d\n\"q,r\",s\n#c,1\n\n7,\r\n8";
        for d in [b',', b';', b'\t'] {
            let buf: Vec<u8> = text
                .iter()
                .map(|&b| if b == b',' { d } else { b })
                .collect();
            let mut st = Structural::new(&buf, 0, buf.len(), d);
            let (mut i, mut fast, mut rows) = (0, Vec::new(), Vec::new());
            let mut lines = 0;
            while i < buf.len() {
                let (le, next) = st.line(i, &mut fast);
                // the row path: cut at `\n`, drop the `\r`, split
                let nl = buf[i..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(buf.len(), |k| i + k);
                let le_row = if nl > i && buf[nl - 1] == b'\r' {
                    nl - 1
                } else {
                    nl
                };
                assert_eq!((le, next), (le_row, (nl + 1).min(buf.len())), "line at {i}");
                split_delim(&buf, i, le_row, d, &mut rows);
                if st.plain(&fast) {
                    assert_eq!(fast, rows, "line at {i} with {:?}", d as char);
                } else {
                    assert_ne!(fast, rows, "only lines the splitters disagree on re-split");
                }
                i = next;
                lines += 1;
            }
            assert_eq!(lines, 10);
        }
    }

    #[test]
    fn decimal_comma_numbers() {
        assert_eq!(parse_decimal_comma(b"0,5"), Some(0.5));
        assert_eq!(parse_decimal_comma(b"-228,25"), Some(-228.25));
        assert_eq!(parse_decimal_comma(b"1,5e3"), Some(1500.0));
        assert_eq!(parse_decimal_comma(b"2.5"), Some(2.5));
        assert_eq!(parse_decimal_comma(b"12"), Some(12.0));
        assert_eq!(parse_decimal_comma(b"1.234,5"), None);
        assert_eq!(parse_decimal_comma(b"1,2,3"), None);
        assert_eq!(parse_decimal_comma(b","), None);
        assert_eq!(parse_decimal_comma("9".repeat(65).as_bytes()), None);
        // the same bits as the point
        for s in ["0,1", "236,2571", "-0,000135", "1,7976931348623157e308"] {
            let p = s.replace(',', ".");
            assert_eq!(
                parse_decimal_comma(s.as_bytes()).map(f64::to_bits),
                p.parse::<f64>().ok().map(f64::to_bits),
                "{s}"
            );
        }
        assert!(matches!(cell_slow(b"NA", true), Cell::Num(v) if v.is_nan()));
        assert_eq!(cell_slow(b"x,5", true), Cell::Bad);
        assert_eq!(cell_slow(b"0,5", true), Cell::Num(0.5));
        assert_eq!(cell_slow(b"0,5", false), Cell::Bad);
        assert_eq!(
            cell_slow(b"12345678901234567890", false),
            Cell::Num(1.2345678901234567e19)
        );
    }

    #[test]
    fn missing_words() {
        for w in ["NA", "na", "N/A", "n/a", "#N/A", "NULL", "null"] {
            assert!(is_missing_token(w.as_bytes()), "{w}");
            assert!(matches!(cell_not_number(w.as_bytes()), Cell::Num(v) if v.is_nan()));
        }
        for w in ["", "nan", "N", "NAN", "none", "NA1", "#NA", "-"] {
            assert!(!is_missing_token(w.as_bytes()), "{w}");
        }
    }

    #[test]
    fn binary_is_not_text() {
        assert_eq!(not_text(b"t,rate\n0,1\n"), None);
        // Latin-1 in a header (one invalid byte) is still text
        assert_eq!(not_text(b"t,rate,temp \xB0C\n0,1,25\n"), None);
        assert_eq!(not_text(b"1\n2\x00\n").map(|x| x.0), Some(3));
        assert_eq!(not_text(b"\xFF\xFEt\x00,\x00").map(|x| x.1), Some("utf16"));
        // f64le of 1.5, 2.5, ... has NULs; random bytes without NULs are
        // mostly invalid UTF-8 and control bytes
        let mut x: u32 = 7;
        let noise: Vec<u8> = (0..512)
            .map(|_| {
                x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                ((x >> 24) as u8).max(1)
            })
            .collect();
        assert!(not_text(&noise).is_some());
        let mut bytes = Vec::new();
        for i in 0..64 {
            bytes.extend_from_slice(&(i as f64 + 0.5).to_le_bytes());
        }
        assert!(not_text(&bytes).is_some());
    }

    #[test]
    fn first_line_hints() {
        let csv = Dialect::of(Format::Csv);
        let ws = Dialect::of(Format::Tsv);
        assert_eq!(line_hint(b"t;rate;temp", csv), Some(HINT_SEMICOLON));
        assert_eq!(line_hint(b"0;228,5;25", csv), Some(HINT_SEMICOLON));
        assert_eq!(line_hint(b"t\trate", csv), Some(HINT_TAB));
        assert_eq!(line_hint(b"t,rate", csv), None);
        assert_eq!(line_hint(b"t;rate", ws), Some(HINT_SEMICOLON));
        assert_eq!(line_hint(b"a;b,c;d,e", csv), None);
        assert_eq!(cell_hint(b"0;228;25", csv), Some(HINT_SEMICOLON));
        assert_eq!(cell_hint(b"12,5", csv), Some(HINT_COMMA_CSV));
        let semi = Dialect {
            sep: Sep::Byte(b';'),
            decimal_comma: false,
        };
        assert_eq!(cell_hint(b"12,5", semi), Some(HINT_DECIMAL_COMMA));
        assert_eq!(cell_hint(b"x", semi), None);
    }

    #[test]
    fn whitespace_splitting() {
        assert_eq!(ws("1 2\t3"), ["1", "2", "3"]);
        assert_eq!(ws("  1 \t\t 2   "), ["1", "2"]);
        assert_eq!(ws("\"t\" \"rate\""), ["t", "rate"]);
        assert_eq!(ws(""), Vec::<String>::new());
    }

    #[test]
    fn lines_across_tiny_reads() {
        // A reader that returns one byte per call exercises refill.
        struct OneByte<'a>(&'a [u8]);
        impl Read for OneByte<'_> {
            fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
                if self.0.is_empty() || out.is_empty() {
                    return Ok(0);
                }
                out[0] = self.0[0];
                self.0 = &self.0[1..];
                Ok(1)
            }
        }
        let data = b"\xEF\xBB\xBFt,rate\r\n0,1\r\n\r\n# c\r\n1,2";
        let mut rows = TextRows::new(OneByte(data), "x", Format::Csv).unwrap();
        assert_eq!(rows.columns(), ["t", "rate"]);
        let mut got = Vec::new();
        while let Some(r) = rows.next_row().unwrap() {
            got.push((r.line(), r.number(0).unwrap(), r.number(1).unwrap()));
        }
        assert_eq!(got, [(2, Some(0.0), Some(1.0)), (5, Some(1.0), Some(2.0))]);
    }
}
