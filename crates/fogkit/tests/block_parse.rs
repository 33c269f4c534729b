//! Text rows parsed in bulk and in parallel (`TextRows::next_block`, the
//! default) give exactly what the row-at-a-time path gives: the same
//! samples to the bit, timestamps, extra columns, summary, and the same
//! error, on records with every kind of irregular row, read in reads of
//! any size.

use std::io::Read;

use fogkit::io::{ColumnSel, Missing, ReadOptions, RecordingReader, TimeColumn, TimeUnit};
use proptest::prelude::*;

/// A reader that hands out its bytes in reads of the given sizes, in turn.
struct Chunky {
    data: Vec<u8>,
    at: usize,
    sizes: Vec<usize>,
    k: usize,
}

impl Read for Chunky {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let want = self.sizes[self.k % self.sizes.len()];
        self.k += 1;
        let n = want.min(buf.len()).min(self.data.len() - self.at);
        buf[..n].copy_from_slice(&self.data[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

/// One row of a generated record.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Normal,
    EmptyRate,
    NanRate,
    NaWord,
    BadRate,
    EmptyPos,
    NanPos,
    Blank,
    Comment,
    Ragged,
    RepeatTime,
    Gap,
    Crlf,
    /// The rate in double quotes.
    Quoted,
    /// Spaces around the rate, a tab before `pos`.
    Padded,
    /// A quoted rate with the delimiter inside (one field, not a number).
    QuotedDelim,
    /// A space-padded last field before `\r\n`.
    PaddedCrlf,
    /// An unterminated quote at the start: one field for the row path
    /// (ragged), three delimited pieces for a splitter that ignores quotes.
    OpenQuote,
    /// `pos` quoted with the delimiter inside (one field; when `pos` is not
    /// read, a cell of a column nobody parses).
    QuotedPos,
    /// The first field alone (ragged): where `t` is not read, a cell of a
    /// column nobody parses that ends at its line's end.
    Short,
    /// A repeated time with a quoted `pos` (a row for the general loop,
    /// out of order).
    RepeatQuotedPos,
}

fn kind() -> impl Strategy<Value = Kind> {
    prop_oneof![
        4000 => Just(Kind::Normal),
        3 => Just(Kind::EmptyRate),
        2 => Just(Kind::NanRate),
        2 => Just(Kind::NaWord),
        1 => Just(Kind::BadRate),
        200 => Just(Kind::EmptyPos),
        1 => Just(Kind::NanPos),
        2 => Just(Kind::Blank),
        2 => Just(Kind::Comment),
        1 => Just(Kind::Ragged),
        1 => Just(Kind::RepeatTime),
        3 => Just(Kind::Gap),
        2 => Just(Kind::Crlf),
        2 => Just(Kind::Quoted),
        2 => Just(Kind::Padded),
        1 => Just(Kind::QuotedDelim),
        1 => Just(Kind::PaddedCrlf),
        1 => Just(Kind::OpenQuote),
        1 => Just(Kind::QuotedPos),
        1 => Just(Kind::Short),
        1 => Just(Kind::RepeatQuotedPos),
    ]
}

/// How a record is written: comma CSV, whitespace, the European `;` with
/// decimal commas, or tab-delimited.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Style {
    Csv,
    Blanks,
    Euro,
    Tab,
}

/// A record with columns t, rate, pos in `style` (only the rate with
/// `one`: the kinds about t or pos are then normal rows, a ragged row has
/// a second field and an open quote is the rate's).
fn record(
    kinds: &[Kind],
    header: bool,
    style: Style,
    trailing_newline: bool,
    one: bool,
) -> Vec<u8> {
    let csv = style != Style::Blanks;
    let sep = match style {
        Style::Csv => ",",
        Style::Blanks => " ",
        Style::Euro => ";",
        Style::Tab => "\t",
    };
    let num = |x: String| {
        if style == Style::Euro {
            x.replace('.', ",")
        } else {
            x
        }
    };
    let mut s = String::new();
    if header {
        s.push_str(&if one {
            "rate".to_string()
        } else {
            ["t", "rate", "pos"].join(sep)
        });
        s.push('\n');
    }
    let mut t = 0.0f64;
    for (i, k) in kinds.iter().enumerate() {
        let rate = num(format!("{}", (i as f64 * 0.37).sin() * 100.0 + 12.5));
        let pos = format!("{}", (i / 500) * 90);
        let (mut tt, mut r, mut p, mut end) = (num(format!("{t}")), rate, pos, "\n".to_string());
        match k {
            Kind::Normal => {}
            Kind::EmptyRate if csv => r.clear(),
            Kind::EmptyRate => r = "nan".into(),
            Kind::NanRate => r = "NaN".into(),
            Kind::NaWord => r = "NA".into(),
            Kind::BadRate => r = "1.2.3".into(),
            Kind::EmptyPos if csv => p.clear(),
            Kind::EmptyPos => {}
            Kind::NanPos => p = "inf".into(),
            Kind::Blank => {
                s.push('\n');
                continue;
            }
            Kind::Comment => {
                s.push_str("# a comment, 1, 2\n");
                continue;
            }
            Kind::Ragged if one => r.push_str(&format!("{sep}7")),
            Kind::Ragged => p.push_str(&format!("{sep}7")),
            Kind::RepeatTime => tt = num(format!("{}", t - 0.01)),
            Kind::Gap => {
                t += 0.05;
                tt = num(format!("{t}"));
            }
            Kind::Crlf => end = "\r\n".into(),
            Kind::Quoted => r = format!("\"{r}\""),
            Kind::Padded if csv => {
                r = format!("  {r} ");
                p = format!("\t{p}");
            }
            Kind::Padded => {}
            Kind::QuotedDelim if csv => r = format!("\"{r}{sep}5\""),
            Kind::QuotedDelim => {}
            Kind::PaddedCrlf if csv => {
                p = format!("{p}  ");
                end = "\r\n".into();
            }
            Kind::PaddedCrlf => {}
            Kind::OpenQuote if csv && one => r = format!("\"{r}"),
            Kind::OpenQuote if csv => tt = format!("\"{tt}"),
            Kind::OpenQuote => {}
            Kind::QuotedPos if csv => p = format!("\"{p}{sep}5\""),
            Kind::QuotedPos => {}
            Kind::Short => {}
            Kind::RepeatQuotedPos if csv => {
                tt = num(format!("{}", t - 0.01));
                p = format!("\"{p}{sep}5\"");
            }
            Kind::RepeatQuotedPos => tt = num(format!("{}", t - 0.01)),
        }
        if one {
            s.push_str(&r);
        } else if matches!(k, Kind::Short) {
            s.push_str(&tt);
        } else {
            s.push_str(&[tt, r, p].join(sep));
        }
        s.push_str(&end);
        t += 0.01;
    }
    if !trailing_newline && s.ends_with('\n') {
        s.pop();
    }
    s.into_bytes()
}

/// The first `quiet` share of `kinds` made normal rows: a clean start of
/// random length, so that the first irregular row (the first gap, the
/// first error) may come after many blocks.
fn quiet_start(kinds: &mut [Kind], quiet: f64) {
    let q = (quiet * kinds.len() as f64) as usize;
    for k in &mut kinds[..q] {
        *k = Kind::Normal;
    }
}

/// The reading options of a record in `style`.
fn style_options(style: Style, missing: Missing) -> ReadOptions {
    ReadOptions {
        missing,
        delimiter: match style {
            Style::Euro => Some(b';'),
            Style::Tab => Some(b'\t'),
            _ => None,
        },
        decimal_comma: style == Style::Euro,
        ..ReadOptions::default()
    }
}

/// Samples, times and the extra column as bits, and the summary after
/// each chunk.
type Outcome = (Vec<u64>, Vec<u64>, Vec<u64>, String);

/// Everything a read gives, bit for bit, or its error message.
fn read(
    data: &[u8],
    sizes: &[usize],
    opts: &ReadOptions,
    pos: bool,
    blocks: bool,
    chunk: usize,
) -> Result<Outcome, String> {
    let src = Chunky {
        data: data.to_vec(),
        at: 0,
        sizes: sizes.to_vec(),
        k: 0,
    };
    let mut r = RecordingReader::new(src, "x.csv", opts).map_err(|e| e.to_string())?;
    r.set_block_parsing(blocks);
    if pos {
        r.add_column(&ColumnSel::Name("pos".into()))
            .map_err(|e| e.to_string())?;
    }
    let (mut vs, mut ts) = (Vec::new(), Vec::new());
    let (mut v, mut t) = (Vec::new(), Vec::new());
    let mut sums = Vec::new();
    loop {
        let n = r
            .read_chunk(&mut v, &mut t, chunk)
            .map_err(|e| e.to_string())?;
        if n == 0 {
            break;
        }
        // the summary is in step with the samples delivered
        sums.push(format!("{:?}", r.summary()));
        vs.extend(v.iter().map(|x| x.to_bits()));
        ts.extend(t.iter().map(|x| x.to_bits()));
    }
    let extra: Vec<u64> = r
        .take_columns()
        .into_iter()
        .flatten()
        .map(f64::to_bits)
        .collect();
    if pos {
        assert_eq!(extra.len(), vs.len(), "extra column aligned with samples");
    }
    sums.push(format!("{:?}", r.summary()));
    Ok((vs, ts, extra, sums.join("\n")))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn blocks_equal_rows(
        mut kinds in proptest::collection::vec(kind(), 1..12000),
        quiet in 0.0f64..1.0,
        header in any::<bool>(),
        style in prop_oneof![Just(Style::Csv), Just(Style::Blanks), Just(Style::Euro), Just(Style::Tab)],
        ms in any::<bool>(),
        trailing in any::<bool>(),
        sizes in prop_oneof![
            proptest::collection::vec(1usize..400_000, 1..6),
            proptest::collection::vec(1usize..5_000, 1..6),
        ],
        missing in prop_oneof![Just(Missing::Error), Just(Missing::Skip), Just(Missing::Interpolate)],
        time_off in any::<bool>(),
        pos in any::<bool>(),
        chunk in prop_oneof![Just(1usize << 16), 1usize..5000],
    ) {
        quiet_start(&mut kinds, quiet);
        let data = record(&kinds, header, style, trailing, false);
        let opts = ReadOptions {
            time_unit: if ms { TimeUnit::Ms } else { TimeUnit::S },
            time_column: if time_off || !header { TimeColumn::Off } else { TimeColumn::Auto },
            ..style_options(style, missing)
        };
        let pos = pos && header;
        let a = read(&data, &sizes, &opts, pos, true, chunk);
        let b = read(&data, &sizes, &opts, pos, false, chunk);
        prop_assert_eq!(a, b);
    }

    /// One-column records (the rate alone), which the bulk path reads a
    /// plain line at a time: the same as the row path.
    #[test]
    fn one_column_blocks_equal_rows(
        mut kinds in proptest::collection::vec(kind(), 1..12000),
        quiet in 0.0f64..1.0,
        header in any::<bool>(),
        style in prop_oneof![Just(Style::Csv), Just(Style::Blanks), Just(Style::Euro), Just(Style::Tab)],
        trailing in any::<bool>(),
        sizes in prop_oneof![
            proptest::collection::vec(1usize..400_000, 1..6),
            proptest::collection::vec(1usize..5_000, 1..6),
        ],
        missing in prop_oneof![Just(Missing::Error), Just(Missing::Skip), Just(Missing::Interpolate)],
        chunk in prop_oneof![Just(1usize << 16), 1usize..5000],
    ) {
        quiet_start(&mut kinds, quiet);
        let data = record(&kinds, header, style, trailing, true);
        let opts = style_options(style, missing);
        let a = read(&data, &sizes, &opts, false, true, chunk);
        let b = read(&data, &sizes, &opts, false, false, chunk);
        prop_assert_eq!(a, b);
    }
}

/// `data` read in 1 MiB reads and 65536-sample chunks, in blocks and row
/// by row: the same outcome both ways, which it returns.
fn same_both_ways(data: &[u8], opts: &ReadOptions, pos: bool) -> Result<Outcome, String> {
    let a = read(data, &[1 << 20], opts, pos, true, 1 << 16);
    let b = read(data, &[1 << 20], opts, pos, false, 1 << 16);
    assert_eq!(a, b);
    a
}

/// A large clean one-column record (the fast loop's case) with a few
/// irregular lines: the same both ways.
#[test]
fn large_one_column_record_same_both_ways() {
    let kinds: Vec<Kind> = (0..300_000)
        .map(|i| match i % 50_000 {
            7 => Kind::Comment,
            8 => Kind::Crlf,
            9 => Kind::Padded,
            10 => Kind::Blank,
            _ => Kind::Normal,
        })
        .collect();
    let data = record(&kinds, true, Style::Csv, true, true);
    let opts = ReadOptions::default();
    let a = same_both_ways(&data, &opts, false).unwrap();
    assert_eq!(a.0.len(), 300_000 - 12);
}

/// The plain case the targets are about, large enough for several
/// parallel pieces per block: the same samples, times and `pos`.
#[test]
fn large_clean_record_same_both_ways() {
    let kinds: Vec<Kind> = (0..200_000)
        .map(|i| {
            if i % 700 < 20 {
                Kind::EmptyPos
            } else {
                Kind::Normal
            }
        })
        .collect();
    let data = record(&kinds, true, Style::Csv, true, false);
    let opts = ReadOptions::default();
    let a = same_both_ways(&data, &opts, true).unwrap();
    assert_eq!(a.0.len(), 200_000);
}

/// Ragged rows of one field in a clean record whose first column (`t`) is
/// not read: the bulk path's scan of that column's cells must stop at the
/// line's end, as the row path's split does (the same rows, or the same
/// error).
#[test]
fn short_rows_of_an_unread_column_same_both_ways() {
    let kinds: Vec<Kind> = (0..200_000)
        .map(|i| {
            if i % 5_000 == 4_321 {
                Kind::Short
            } else {
                Kind::Normal
            }
        })
        .collect();
    let data = record(&kinds, true, Style::Csv, true, false);
    for missing in [Missing::Error, Missing::Skip] {
        let opts = ReadOptions {
            time_column: TimeColumn::Off,
            missing,
            ..ReadOptions::default()
        };
        let _ = same_both_ways(&data, &opts, true);
    }
}

/// A clean start, then a row out of time order that the bulk path's plain
/// loop leaves to the general one (its `pos` quoted): the same error both
/// ways, so the order check goes on across the two loops.
#[test]
fn order_is_checked_across_the_two_loops() {
    let kinds: Vec<Kind> = (0..50_000)
        .map(|i| {
            if i == 30_000 {
                Kind::RepeatQuotedPos
            } else {
                Kind::Normal
            }
        })
        .collect();
    let data = record(&kinds, true, Style::Csv, true, false);
    let opts = ReadOptions::default();
    let a = same_both_ways(&data, &opts, false);
    assert!(a.is_err(), "{a:?}");
}

/// A one-column record with a `\r\n` line and, after it in the same piece,
/// a bad value: the same error, line number and all, both ways (the fast
/// loop steps over the whole `\r\n`).
#[test]
fn one_column_crlf_then_error_same_both_ways() {
    let kinds: Vec<Kind> = (0..20_000)
        .map(|i| match i {
            5_000 => Kind::Crlf,
            6_000 => Kind::BadRate,
            _ => Kind::Normal,
        })
        .collect();
    let data = record(&kinds, true, Style::Csv, true, true);
    let opts = ReadOptions::default();
    let a = same_both_ways(&data, &opts, false);
    assert!(a.as_ref().is_err_and(|e| e.contains(":6002:")), "{a:?}");
}
