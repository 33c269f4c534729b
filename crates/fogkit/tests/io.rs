//! Integration tests of `fogkit::io`: readers, error messages, writers.

use std::io::{self, Read};
use std::path::PathBuf;

use fogkit::io::write::{push_f64, CsvWriter, F64LeWriter};
use fogkit::io::{
    read_all, BinaryFormat, ColumnSel, Format, Location, Missing, ReadError, ReadOptions,
    RecordingReader, TextRows, TimeColumn,
};
use proptest::prelude::*;

fn fixture(name: &str) -> String {
    let p: PathBuf = [env!("CARGO_MANIFEST_DIR"), "tests", "fixtures", "io", name]
        .iter()
        .collect();
    p.to_string_lossy().into_owned()
}

/// A file in the test's temporary directory with the given bytes.
fn temp_file(name: &str, bytes: &[u8]) -> String {
    let dir: PathBuf = [env!("CARGO_TARGET_TMPDIR"), "fogkit-io-tests"]
        .iter()
        .collect();
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p.to_string_lossy().into_owned()
}

fn opts() -> ReadOptions {
    ReadOptions::default()
}

fn with_missing(m: Missing) -> ReadOptions {
    ReadOptions {
        missing: m,
        ..ReadOptions::default()
    }
}

/// Read all of `data` (named `name`) and return the recording.
fn read_bytes(
    data: &[u8],
    name: &str,
    o: &ReadOptions,
) -> Result<fogkit::io::Recording, ReadError> {
    RecordingReader::new(data, name, o)?.read_all()
}

fn err_bytes(data: &[u8], name: &str, o: &ReadOptions) -> ReadError {
    match read_bytes(data, name, o) {
        Ok(r) => panic!("expected an error, read {} samples", r.values.len()),
        Err(e) => e,
    }
}

/// `t,rate` rows for t = 0, 0.01, ... with rate = i.
fn t_rate_csv(n: usize) -> String {
    let mut s = String::from("t,rate\n");
    for i in 0..n {
        s.push_str(&format!("{},{}\n", i as f64 / 100.0, i));
    }
    s
}

// ---------------------------------------------------------------- errors

#[test]
fn error_cannot_open() {
    let e = read_all("no-such-dir/rec.csv", &opts()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "no-such-dir/rec.csv: cannot open: No such file or directory (os error 2)"
    );
    assert!(matches!(e, ReadError::Open { .. }));
    assert_eq!(e.file(), "no-such-dir/rec.csv");
}

#[test]
fn error_empty_file() {
    for data in [
        &b""[..],
        b"\n\n",
        b"# only a comment\n\n  # another\n",
        b"\xEF\xBB\xBF",
    ] {
        let e = err_bytes(data, "rec.csv", &opts());
        assert_eq!(
            e.to_string(),
            "rec.csv: empty file: expected a header or at least one sample"
        );
    }
    let p = temp_file("empty.csv", b"");
    let e = read_all(&p, &opts()).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("{p}: empty file: expected a header or at least one sample")
    );
    let e = err_bytes(
        b"",
        "rec.bin",
        &ReadOptions {
            format: Some(Format::Binary(BinaryFormat::F64Le)),
            ..opts()
        },
    );
    assert_eq!(
        e.to_string(),
        "rec.bin: empty file: expected at least one sample"
    );
    let p = temp_file("empty.bin", b"");
    let e = read_all(
        &p,
        &ReadOptions {
            format: Some(Format::Binary(BinaryFormat::I16Le)),
            ..opts()
        },
    )
    .unwrap_err();
    assert!(matches!(e, ReadError::Empty { .. }), "{e}");
}

#[test]
fn error_header_only() {
    let e = err_bytes(b"t,rate\n", "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:1: header only: expected at least one sample after it"
    );
    assert_eq!(e.line(), Some(1));
    let e = err_bytes(b"# c\n\nt,rate\n# trailing comment\n\n", "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:3: header only: expected at least one sample after it"
    );
}

#[test]
fn error_ragged_row() {
    let mut s = String::from("t,rate,temp\n");
    for i in 0..15 {
        s.push_str(&format!("{i},1,2\n"));
    }
    s.push_str("15,1\n"); // line 17
    let e = err_bytes(s.as_bytes(), "rec.csv", &opts());
    assert_eq!(e.to_string(), "rec.csv:17: expected 3 fields, found 2");
    assert!(matches!(
        e,
        ReadError::Ragged {
            line: 17,
            expected: 3,
            found: 2,
            ..
        }
    ));
    // Too many fields too, and whitespace files.
    let e = err_bytes(
        b"1 2\n3 4 5\n",
        "rec.dat",
        &ReadOptions {
            column: Some(ColumnSel::Index(1)),
            ..opts()
        },
    );
    assert_eq!(e.to_string(), "rec.dat:2: expected 2 fields, found 3");
}

#[test]
fn error_bad_number_with_line_and_column() {
    let mut s = String::from("t,rate\n");
    for i in 0..1040 {
        s.push_str(&format!("{},{}\n", i, i));
    }
    s.push_str("1040,\"12,5\"\n"); // line 1042
    let e = err_bytes(s.as_bytes(), "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:1042: column 'rate': expected a number, found \"12,5\" \
         (numbers written with a decimal comma? give --decimal-comma with the file's \
         delimiter, e.g. --delimiter ';')"
    );
    assert_eq!(e.location(), Some(Location::Line(1042)));
    // The same in a whitespace file, where 12,5 is one field.
    let e = err_bytes(b"rate\n1\n12,5\n", "rec.tsv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.tsv:3: column 'rate': expected a number, found \"12,5\" \
         (numbers written with a decimal comma? give --decimal-comma)"
    );
    // Headerless: the column is named by its number.
    let e = err_bytes(
        b"1,2\n3,x\n",
        "rec.csv",
        &ReadOptions {
            column: Some(ColumnSel::Index(2)),
            ..opts()
        },
    );
    assert_eq!(
        e.to_string(),
        "rec.csv:2: column 2: expected a number, found \"x\""
    );
    // A bad cell in the time column.
    let e = err_bytes(b"t,rate\n0,1\nnoon,2\n", "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:3: column 't': expected a number, found \"noon\""
    );
}

#[test]
fn error_non_finite_names_the_first() {
    let mut s = String::from("t,rate\n");
    for i in 0..15 {
        s.push_str(&format!("{i},1\n"));
    }
    s.push_str("15,nan\n16,inf\n"); // line 17, 18
    let e = err_bytes(s.as_bytes(), "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:17: column 'rate': non-finite value \"nan\" (use --missing skip|interpolate)"
    );
    let e = err_bytes(b"t,rate\n0,1\n1,\n", "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:3: column 'rate': empty cell, expected a number (use --missing skip|interpolate)"
    );
    let e = err_bytes(b"rate\n-inf\n", "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:2: column 'rate': non-finite value \"-inf\" (use --missing skip|interpolate)"
    );
    // Binary: byte offset of the element.
    let mut b = Vec::new();
    for v in [1.0, 2.0, f64::NAN, f64::INFINITY] {
        b.extend_from_slice(&f64::to_le_bytes(v));
    }
    let e = err_bytes(
        &b,
        "rec.bin",
        &ReadOptions {
            format: Some(Format::Binary(BinaryFormat::F64Le)),
            ..opts()
        },
    );
    assert_eq!(
        e.to_string(),
        "rec.bin: byte 16: non-finite value \"NaN\" (use --missing skip|interpolate)"
    );
    assert_eq!(e.byte_offset(), Some(16));
}

#[test]
fn error_no_column_lists_columns() {
    let data = b"t,rate,temp\n0,1,2\n";
    let e = err_bytes(
        data,
        "rec.csv",
        &ReadOptions {
            column: Some(ColumnSel::Name("foo".into())),
            ..opts()
        },
    );
    assert_eq!(
        e.to_string(),
        "rec.csv: no column 'foo'; columns are: t, rate, temp"
    );
    let e = err_bytes(
        data,
        "rec.csv",
        &ReadOptions {
            column: Some(ColumnSel::Index(7)),
            ..opts()
        },
    );
    assert_eq!(
        e.to_string(),
        "rec.csv: no column 7; columns are: t, rate, temp"
    );
    let e = err_bytes(
        data,
        "rec.csv",
        &ReadOptions {
            column: Some(ColumnSel::Index(0)),
            ..opts()
        },
    );
    assert_eq!(
        e.to_string(),
        "rec.csv: no column 0; columns are: t, rate, temp"
    );
    let e = err_bytes(
        data,
        "rec.csv",
        &ReadOptions {
            time_column: TimeColumn::Column(ColumnSel::Name("time".into())),
            ..opts()
        },
    );
    assert_eq!(
        e.to_string(),
        "rec.csv: no column 'time'; columns are: t, rate, temp"
    );
    // Default rule with several columns and no `rate`.
    let e = err_bytes(b"t,x,y\n0,1,2\n", "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv: no column 'rate' and 3 columns to choose from \
         (pick one with --column NAME|N); columns are: t, x, y"
    );
    let e = err_bytes(b"1,2\n3,4\n", "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv: no column 'rate' and 2 columns to choose from \
         (pick one with --column NAME|N); columns are: 1, 2"
    );
    // Binary has one column, `1`.
    let e = err_bytes(
        &[0; 8],
        "rec.bin",
        &ReadOptions {
            format: Some(Format::Binary(BinaryFormat::F64Le)),
            column: Some(ColumnSel::Name("rate".into())),
            ..opts()
        },
    );
    assert_eq!(e.to_string(), "rec.bin: no column 'rate'; columns are: 1");
}

#[test]
fn error_trailing_bytes_file_and_stream() {
    let bytes = vec![0u8; 1003];
    let o = ReadOptions {
        format: Some(Format::Binary(BinaryFormat::F64Le)),
        ..opts()
    };
    let want = "size 1003 bytes is not a multiple of the f64le element size 8 \
                (3 trailing bytes at offset 1000)";
    // A file: caught at open, from its size.
    let p = temp_file("rec1003.bin", &bytes);
    let e = RecordingReader::open(&p, &o).err().unwrap();
    assert_eq!(e.to_string(), format!("{p}: {want}"));
    assert_eq!(e.byte_offset(), Some(1000));
    // A stream: caught at its end, after the whole elements.
    let mut r = RecordingReader::new(&bytes[..], "rec.bin", &o).unwrap();
    let (mut v, mut t) = (Vec::new(), Vec::new());
    let mut got = 0;
    let e = loop {
        match r.read_chunk(&mut v, &mut t, 7) {
            Ok(0) => panic!("no error at the end"),
            Ok(n) => got += n,
            Err(e) => break e,
        }
    };
    assert_eq!(e.to_string(), format!("rec.bin: {want}"));
    assert!(got <= 125);
    // i16: one odd byte.
    let e = err_bytes(
        &[1, 0, 2],
        "x.i16",
        &ReadOptions {
            format: Some(Format::Binary(BinaryFormat::I16Be)),
            ..opts()
        },
    );
    assert_eq!(
        e.to_string(),
        "x.i16: size 3 bytes is not a multiple of the i16be element size 2 \
         (1 trailing bytes at offset 2)"
    );
}

#[test]
fn error_time_not_increasing() {
    let mut s = String::from("t,rate\n");
    for i in 0..227 {
        s.push_str(&format!("{:.2},1\n", 0.01 * i as f64 + 0.02));
    }
    // Lines 2..=228 hold 0.02..=2.28, line 229 2.30, line 230 steps back.
    s.push_str("2.30,1\n2.29,1\n");
    let e = err_bytes(s.as_bytes(), "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:230: time column 't' is not increasing: 2.29 after 2.30"
    );
    // Equal timestamps are not increasing either.
    let e = err_bytes(b"t,rate\n0,1\n0.0,2\n", "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:3: time column 't' is not increasing: 0.0 after 0"
    );
}

#[test]
fn error_bad_time_values() {
    let e = err_bytes(b"t,rate\n0,1\n,2\n", "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:3: time column 't': expected a finite timestamp, found an empty cell"
    );
    // Even with --missing skip: timestamps must be finite.
    let e = err_bytes(
        b"t,rate\n0,1\nnan,2\n",
        "rec.csv",
        &with_missing(Missing::Skip),
    );
    assert_eq!(
        e.to_string(),
        "rec.csv:3: time column 't': expected a finite timestamp, found \"nan\""
    );
}

#[test]
fn error_io_variant() {
    struct Failing(usize);
    impl Read for Failing {
        fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
            if self.0 == 0 {
                return Err(io::Error::other("device unplugged"));
            }
            self.0 -= 1;
            let line = b"1\n";
            buf[..2].copy_from_slice(line);
            Ok(2)
        }
    }
    let mut r = RecordingReader::new(Failing(3), "port", &opts()).unwrap();
    let e = r.read_all().unwrap_err();
    assert_eq!(e.to_string(), "port:4: read error: device unplugged");
    assert!(matches!(e, ReadError::Io { .. }));
}

#[test]
fn error_bad_options() {
    let e = err_bytes(
        b"rate\n1\n",
        "rec.csv",
        &ReadOptions {
            sample_rate_hz: Some(-1.0),
            ..opts()
        },
    );
    assert_eq!(
        e.to_string(),
        "rec.csv: sample rate must be a positive number of Hz, got -1"
    );
    let e = err_bytes(
        &[0; 8],
        "rec.bin",
        &ReadOptions {
            format: Some(Format::Binary(BinaryFormat::F64Le)),
            time_column: TimeColumn::Column(ColumnSel::Name("t".into())),
            ..opts()
        },
    );
    assert!(matches!(e, ReadError::BadOption { .. }), "{e}");
}

#[test]
fn error_all_missing() {
    for m in [Missing::Skip, Missing::Interpolate] {
        let e = err_bytes(b"rate\nnan\n\n\"\"\ninf\n", "rec.csv", &with_missing(m));
        assert_eq!(
            e.to_string(),
            "rec.csv: column 'rate': no finite value to keep or interpolate from \
             (3 non-finite values)"
        );
    }
}

// ------------------------------------------------------------- text input

#[test]
fn fixture_with_comments_header_and_time() {
    let rec = read_all(&fixture("basic.csv"), &opts()).unwrap();
    assert_eq!(rec.values, [100.0, 101.0, 99.5, -3.0]);
    assert_eq!(rec.times, Some(vec![0.0, 0.01, 0.02, 0.03]));
    assert_eq!(rec.summary.samples, 4);
    assert_eq!(rec.summary.rows, 4);
    assert_eq!(rec.summary.gaps, 0);
    let r = RecordingReader::open(&fixture("basic.csv"), &opts()).unwrap();
    assert_eq!(r.columns(), ["t", "rate", "temp"]);
    assert_eq!(r.rate_column(), "rate");
    assert_eq!(r.time_column(), Some("t"));
    assert!(r.has_time());
    assert_eq!(r.format(), Format::Csv);
    assert_eq!(
        r.total_bytes(),
        Some(std::fs::metadata(fixture("basic.csv")).unwrap().len())
    );
}

#[test]
fn line_numbers_count_comments_and_blank_lines() {
    // Row with -3 is line 9 of basic.csv; make it bad and check the line.
    let text = std::fs::read_to_string(fixture("basic.csv")).unwrap();
    let bad = text.replace("-3", "x");
    let e = err_bytes(bad.as_bytes(), "basic.csv", &opts());
    assert_eq!(
        e.to_string(),
        "basic.csv:9: column 'rate': expected a number, found \"x\""
    );
}

#[test]
fn bom_crlf_and_quoted_header() {
    let rec = read_all(&fixture("bom_crlf.csv"), &opts()).unwrap();
    assert_eq!(rec.values, [1.5, 2.5, 3.5]);
    assert_eq!(rec.times, Some(vec![0.0, 0.5, 1.0]));
    let r = RecordingReader::open(&fixture("bom_crlf.csv"), &opts()).unwrap();
    assert_eq!(r.columns(), ["t", "rate"]);
    // The same bytes from memory, and a BOM before a numeric first line.
    let rec = read_bytes(b"\xEF\xBB\xBF1.25\r\n2\r\n", "<stdin>", &opts()).unwrap();
    assert_eq!(rec.values, [1.25, 2.0]);
}

#[test]
fn header_detection() {
    // Numeric first line: no header, columns 1, 2.
    let data = b"0.5,10\n1.5,11\n";
    let r = RecordingReader::new(
        &data[..],
        "rec.csv",
        &ReadOptions {
            column: Some(ColumnSel::Index(2)),
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(r.columns(), ["1", "2"]);
    assert!(!r.has_time());
    let rec = read_bytes(
        data,
        "rec.csv",
        &ReadOptions {
            column: Some(ColumnSel::Index(2)),
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(rec.values, [10.0, 11.0]);
    // Empty cells and nan/inf are numeric-looking: still no header.
    let rec = read_bytes(
        b",nan\n1,2\n",
        "rec.csv",
        &ReadOptions {
            column: Some(ColumnSel::Index(1)),
            missing: Missing::Skip,
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(rec.values, [1.0]);
    assert_eq!(rec.summary.skipped, 1);
    // One non-numeric field makes a header; surrounding quotes and spaces go.
    let rows = TextRows::new(&b" \"t\" ,rate , \"temp C\"\n0,1,2\n"[..], "x", Format::Csv).unwrap();
    assert!(rows.has_header());
    assert_eq!(rows.columns(), ["t", "rate", "temp C"]);
    // An empty header name is named by its number.
    let rows = TextRows::new(&b",rate\n0,1\n"[..], "x", Format::Csv).unwrap();
    assert_eq!(rows.columns(), ["1", "rate"]);
}

#[test]
fn whitespace_formats_by_extension_and_explicit() {
    let rec = read_all(&fixture("spaces.dat"), &opts()).unwrap();
    assert_eq!(rec.values, [10.0, 11.0, 12.0]);
    assert_eq!(rec.times, Some(vec![0.0, 0.1, 0.2]));
    let r = RecordingReader::open(&fixture("spaces.dat"), &opts()).unwrap();
    assert_eq!(r.columns(), ["t", "rate", "temp"]);
    assert_eq!(r.format(), Format::Tsv);
    let rec = read_all(&fixture("rate_only.tsv"), &opts()).unwrap();
    assert_eq!(rec.values, [12.5, -0.25, 1000.0]);
    assert_eq!(rec.times, None);
    let rec = read_all(
        &fixture("noheader.txt"),
        &ReadOptions {
            column: Some(ColumnSel::Index(2)),
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(rec.values, [10.0, 20.0, 30.0]);
    // Explicit format beats the extension: the same tab data named .csv.
    let tabbed = b"t\trate\n0\t5\n1\t6\n";
    // As CSV it is one column named "t\trate" holding "0\t5".
    let e = err_bytes(tabbed, "rec.csv", &opts());
    assert!(matches!(e, ReadError::BadNumber { line: 2, .. }), "{e}");
    let rec = read_bytes(
        tabbed,
        "rec.csv",
        &ReadOptions {
            format: Some(Format::Tsv),
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(rec.values, [5.0, 6.0]);
    // .txt from a file path, with unknown extension meaning CSV.
    let p = temp_file("rec.txt", b"rate  t\n1 0\n2 1\n");
    assert_eq!(read_all(&p, &opts()).unwrap().values, [1.0, 2.0]);
    let p = temp_file("rec.log", b"t,rate\n0,3\n1,4\n");
    assert_eq!(read_all(&p, &opts()).unwrap().values, [3.0, 4.0]);
}

#[test]
fn column_by_name_and_index() {
    let data = b"t,rate,temp\n0,1,20\n1,2,21\n";
    for sel in [ColumnSel::Name("temp".into()), ColumnSel::Index(3)] {
        let mut r = RecordingReader::new(
            &data[..],
            "rec.csv",
            &ReadOptions {
                column: Some(sel),
                ..opts()
            },
        )
        .unwrap();
        assert_eq!(r.rate_column(), "temp");
        let rec = r.read_all().unwrap();
        assert_eq!(rec.values, [20.0, 21.0]);
        assert_eq!(rec.times, Some(vec![0.0, 1.0]));
    }
    // Picked by number, named in errors by its header name.
    let e = err_bytes(
        b"t,rate,temp\n0,1,hot\n",
        "rec.csv",
        &ReadOptions {
            column: Some(ColumnSel::Index(3)),
            ..opts()
        },
    );
    assert_eq!(
        e.to_string(),
        "rec.csv:2: column 'temp': expected a number, found \"hot\""
    );
    assert_eq!("3".parse::<ColumnSel>(), Ok(ColumnSel::Index(3)));
    assert_eq!(
        "temp".parse::<ColumnSel>(),
        Ok(ColumnSel::Name("temp".into()))
    );
    assert!("0".parse::<ColumnSel>().is_err());
}

#[test]
fn default_rate_column_rules() {
    // `rate` wins wherever it is.
    let rec = read_bytes(b"x,rate\n5,1\n6,2\n", "rec.csv", &opts()).unwrap();
    assert_eq!(rec.values, [1.0, 2.0]);
    // One column: that one, header or not.
    let rec = read_bytes(b"gyro\n5\n6\n", "rec.csv", &opts()).unwrap();
    assert_eq!(rec.values, [5.0, 6.0]);
    let rec = read_bytes(b"5\n6\n", "rec.csv", &opts()).unwrap();
    assert_eq!(rec.values, [5.0, 6.0]);
    // Otherwise an error listing the columns (tested above).
}

#[test]
fn time_column_default_off_and_explicit() {
    let data = b"time,t,rate\n10,0,1\n20,1,2\n";
    let rec = read_bytes(data, "rec.csv", &opts()).unwrap();
    assert_eq!(rec.times, Some(vec![0.0, 1.0]));
    let rec = read_bytes(
        data,
        "rec.csv",
        &ReadOptions {
            time_column: TimeColumn::Off,
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(rec.times, None);
    let rec = read_bytes(
        data,
        "rec.csv",
        &ReadOptions {
            time_column: TimeColumn::Column(ColumnSel::Name("time".into())),
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(rec.times, Some(vec![10.0, 20.0]));
    // No `t`, but `time`: found by its name (issue 9), and checked.
    let e = err_bytes(b"time,rate\n5,1\n4,2\n", "rec.csv", &opts());
    assert_eq!(
        e.to_string(),
        "rec.csv:3: time column 'time' is not increasing: 4 after 5"
    );
    // None of the names: no time column, and no time checks.
    let rec = read_bytes(b"T,rate\n5,1\n4,2\n", "rec.csv", &opts()).unwrap();
    assert_eq!(rec.times, None);
    // Headerless: no default time column, but one can be asked for.
    let rec = read_bytes(
        b"0,5\n1,6\n",
        "rec.csv",
        &ReadOptions {
            column: Some(ColumnSel::Index(2)),
            time_column: TimeColumn::Column(ColumnSel::Index(1)),
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(rec.times, Some(vec![0.0, 1.0]));
    // The time column cannot be the rate column.
    let e = err_bytes(
        b"t,rate\n0,1\n",
        "rec.csv",
        &ReadOptions {
            time_column: TimeColumn::Column(ColumnSel::Name("rate".into())),
            ..opts()
        },
    );
    assert!(matches!(e, ReadError::BadOption { .. }), "{e}");
}

#[test]
fn gaps_are_counted_and_reported() {
    // Nominal interval = first interval, 0.01 s.
    let data = b"t,rate\n0,1\n0.01,1\n0.02,1\n0.05,1\n0.06,1\n0.07,1\n0.10,1\n0.11,1\n";
    let rec = read_bytes(data, "rec.csv", &opts()).unwrap();
    let s = &rec.summary;
    assert_eq!(s.gaps, 2);
    let g = s.first_gap.unwrap();
    assert_eq!(g.line, 5);
    assert_eq!((g.from_s, g.to_s), (0.02, 0.05));
    assert!((g.interval_s() - 0.03).abs() < 1e-12);
    assert_eq!(s.nominal_interval_s, Some(0.01));
    assert_eq!(s.first_time_s, Some(0.0));
    assert_eq!(s.last_time_s, Some(0.11));
    assert_eq!(rec.values.len(), 8);
    let notes = s.notes();
    assert_eq!(notes.len(), 1);
    assert!(
        notes[0].starts_with("2 gaps in the timestamps"),
        "{}",
        notes[0]
    );
    assert_eq!(
        notes[0],
        "2 gaps in the timestamps (intervals > 1.5 × 0.01 s); \
         the first at line 5: 0.03 s after t = 0.02 s"
    );
    // At 40 Hz (nominal 0.025 s, gaps > 0.0375 s) there is none.
    let rec = read_bytes(
        data,
        "rec.csv",
        &ReadOptions {
            sample_rate_hz: Some(40.0),
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(rec.summary.gaps, 0);
    assert_eq!(rec.summary.nominal_interval_s, Some(0.025));
    // At 200 Hz (nominal 0.005 s) every interval is a gap.
    let rec = read_bytes(
        data,
        "rec.csv",
        &ReadOptions {
            sample_rate_hz: Some(200.0),
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(rec.summary.gaps, 7);
    assert_eq!(rec.summary.first_gap.unwrap().line, 3);
    // No gaps in a regular record.
    let rec = read_bytes(t_rate_csv(1000).as_bytes(), "rec.csv", &opts()).unwrap();
    assert_eq!(rec.summary.gaps, 0);
    assert!(rec.summary.notes().is_empty());
    let dt = rec.summary.mean_interval_s().unwrap();
    assert!((dt - 0.01).abs() < 1e-12);
}

// -------------------------------------------------------------- time base

/// `t,rate` at `fs` Hz for `secs` s, timestamps written as the simulator
/// writes them (shortest round trip of i/fs) plus `jitter(i)`, rows whose
/// index is in `drop` left out.
fn timed_csv(
    fs: f64,
    secs: f64,
    drop: std::ops::Range<usize>,
    jitter: impl Fn(usize) -> f64,
) -> String {
    let n = (secs * fs).round() as usize;
    let mut s = String::from("t,rate\n");
    for i in (0..n).filter(|i| !drop.contains(i)) {
        let mut b = Vec::new();
        push_f64(&mut b, i as f64 / fs + jitter(i));
        s.push_str(std::str::from_utf8(&b).unwrap());
        s.push_str(&format!(",{}\n", i % 7));
    }
    s
}

/// ±1e-6 s, deterministic.
fn jitter_1us(i: usize) -> f64 {
    let x = (i as u64)
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 1e-6
}

#[test]
fn one_gap_does_not_move_the_sample_period() {
    // 90 s at 100 Hz with 100 rows (1 s) left out in the middle: today's
    // record average (last − first)/(n − 1) is 1.1 % long.
    let data = timed_csv(100.0, 90.0, 4500..4600, |_| 0.0);
    let rec = read_bytes(data.as_bytes(), "g.csv", &opts()).unwrap();
    let s = &rec.summary;
    assert_eq!(rec.values.len(), 8900);
    assert_eq!(s.gaps, 1);
    let g = s.first_gap.unwrap();
    assert_eq!((g.line, g.from_s, g.to_s), (4502, 44.99, 46.0));
    assert_eq!(s.nominal_interval_s, Some(0.01));
    assert_eq!(s.median_interval_s, Some(0.01));
    assert_eq!(s.nominal_intervals, 8999);
    assert_eq!(s.time_interval_s(), Some(0.01));
    assert_eq!(1.0 / s.time_interval_s().unwrap(), 100.0);
    assert!(
        s.mean_interval_s().unwrap() > 0.0101,
        "the record average is long"
    );
    assert_eq!(
        s.notes(),
        ["1 gaps in the timestamps (intervals > 1.5 × 0.01 s); \
          the first at line 4502: 1.01 s after t = 44.99 s"]
    );
    // read in chunks: the same summary
    let (_, _, cs) = chunked(data.as_bytes(), &opts(), &[1000, 1, 4097]);
    assert_eq!(&cs, s);
    // the same with the gap among the first MEDIAN_INTERVALS intervals
    let data = timed_csv(100.0, 90.0, 1000..1100, |_| 0.0);
    let s = read_bytes(data.as_bytes(), "g.csv", &opts())
        .unwrap()
        .summary;
    assert_eq!((s.gaps, s.first_gap.unwrap().line), (1, 1002));
    assert_eq!(s.time_rate_hz(), Some(100.0));
    // and in a short record (the median of all intervals)
    let data = timed_csv(100.0, 20.0, 1000..1100, |_| 0.0);
    let s = read_bytes(data.as_bytes(), "g.csv", &opts())
        .unwrap()
        .summary;
    assert_eq!(s.gaps, 1);
    // 19.99 s / 1999: the timestamps' rounding shows; the rate is tidied
    assert!((s.time_interval_s().unwrap() / 0.01 - 1.0).abs() < 1e-15);
    assert_eq!(s.time_rate_hz(), Some(100.0));
    assert_eq!(1.0 / s.time_rate_hz().unwrap(), 0.01);
}

#[test]
fn jittered_timestamps_give_the_nominal_rate() {
    for (drop, secs) in [(0..0, 90.0), (4500..4600, 90.0), (500..600, 20.0)] {
        let data = timed_csv(100.0, secs, drop.clone(), jitter_1us);
        let s = read_bytes(data.as_bytes(), "j.csv", &opts())
            .unwrap()
            .summary;
        let fs = s.time_rate_hz().unwrap();
        assert!((fs / 100.0 - 1.0).abs() < 1e-6, "{drop:?}: {fs} Hz");
        assert!((fs - 100.0).abs() < 1e-5, "{drop:?}: {fs} Hz");
        assert_ne!(fs, 100.0, "jitter is not tidied away");
        let m = s.median_interval_s.unwrap();
        assert!((m / 0.01 - 1.0).abs() < 1e-6, "{drop:?}: median {m}");
        assert_eq!(s.gaps, u64::from(!drop.is_empty()), "{drop:?}");
    }
}

#[test]
fn epoch_timestamps_give_the_nominal_rate() {
    // Unix-epoch seconds: their binary rounding (2.4e-7 s) is much larger
    // than at t = 0, and is allowed for.
    let mut d = String::from("t,rate\n");
    for i in (0..9000).filter(|i| !(4500..4600).contains(i)) {
        d.push_str(&format!("{},1\n", 1.7e9 + i as f64 / 100.0));
    }
    let s = read_bytes(d.as_bytes(), "e.csv", &opts()).unwrap().summary;
    assert_eq!(s.gaps, 1);
    assert_eq!(s.time_rate_hz(), Some(100.0));
}

#[test]
fn long_records_use_the_median_of_the_first_intervals() {
    use fogkit::io::MEDIAN_INTERVALS;
    // exactly MEDIAN_INTERVALS intervals, and one more
    for n in [MEDIAN_INTERVALS + 1, MEDIAN_INTERVALS + 2] {
        let s = read_bytes(t_rate_csv(n).as_bytes(), "r.csv", &opts())
            .unwrap()
            .summary;
        assert_eq!(s.nominal_intervals, n as u64 - 1);
        assert_eq!(s.time_rate_hz(), Some(100.0), "{n}");
        assert_eq!(s.gaps, 0);
    }
    // the first intervals at 100 Hz, then four times as many at 1 kHz: the
    // nominal interval of the first ones fits too few to be the record's
    let mut d = String::from("t,rate\n");
    let k = MEDIAN_INTERVALS + 1;
    for i in 0..k {
        d.push_str(&format!("{},1\n", i as f64 / 100.0));
    }
    let t0 = (k - 1) as f64 / 100.0;
    for i in 1..=4 * k {
        d.push_str(&format!("{},1\n", t0 + i as f64 / 1000.0));
    }
    let e = err_bytes(d.as_bytes(), "two.csv", &opts());
    assert!(matches!(e, ReadError::IrregularTime { .. }), "{e}");
    let last = 1 + k as u64 + 4 * k as u64;
    assert_eq!(e.line(), Some(last));
    assert_eq!(
        e.to_string(),
        format!(
            "two.csv:{last}: time column 't' has no steady interval: 0.01 s, \
             the median of the first {MEDIAN_INTERVALS} intervals, fits only \
             {MEDIAN_INTERVALS} of {}; give --time-column none --sample-rate HZ",
            MEDIAN_INTERVALS + 4 * k
        )
    );
}

#[test]
fn a_given_rate_is_checked_against_the_time_column() {
    let checked = |hz: f64| ReadOptions {
        sample_rate_hz: Some(hz),
        rate_tolerance: Some(fogkit::io::RATE_TOLERANCE),
        ..opts()
    };
    let long = timed_csv(100.0, 90.0, 4500..4600, |_| 0.0);
    let short = timed_csv(100.0, 2.0, 50..60, |_| 0.0);
    // disagreement: an error at the line where the median is known
    for (hz, pct) in [(50.0, "50"), (200.0, "100"), (98.9, "1.1")] {
        let e = err_bytes(long.as_bytes(), "g.csv", &checked(hz));
        assert!(matches!(e, ReadError::RateMismatch { .. }), "{e}");
        assert_eq!(e.file(), "g.csv");
        let line = fogkit::io::MEDIAN_INTERVALS as u64 + 2;
        assert_eq!(e.line(), Some(line));
        assert_eq!(
            e.to_string(),
            format!(
                "g.csv:{line}: time column 't' gives 100 Hz (median interval 0.01 s), \
                 but --sample-rate gives {hz} Hz ({pct} % apart, more than 1 %): \
                 drop --sample-rate to use the time column, or fix it \
                 (--time-column none ignores the timestamps)"
            )
        );
        // a short record: at its last line
        let e = err_bytes(short.as_bytes(), "s.csv", &checked(hz));
        assert_eq!(e.line(), Some(191), "{e}");
    }
    // agreement within 1 %: the given rate is the nominal interval
    for hz in [100.0, 100.99, 99.01] {
        let s = read_bytes(long.as_bytes(), "g.csv", &checked(hz))
            .unwrap()
            .summary;
        assert_eq!(s.nominal_interval_s, Some(1.0 / hz));
        assert_eq!(s.median_interval_s, Some(0.01));
        assert_eq!(s.time_rate_hz(), Some(100.0));
        assert_eq!(s.gaps, 1);
    }
    // without a time column nothing is compared
    let r = read_bytes(
        long.as_bytes(),
        "g.csv",
        &ReadOptions {
            time_column: TimeColumn::Off,
            ..checked(50.0)
        },
    )
    .unwrap();
    assert_eq!(r.times, None);
    // a bad tolerance
    let e = err_bytes(
        short.as_bytes(),
        "s.csv",
        &ReadOptions {
            rate_tolerance: Some(-1.0),
            ..checked(100.0)
        },
    );
    assert!(matches!(e, ReadError::BadOption { .. }), "{e}");
}

#[test]
fn stdin_like_reading_from_bytes() {
    let data = t_rate_csv(10);
    let mut r = RecordingReader::new(data.as_bytes(), "<stdin>", &opts()).unwrap();
    assert_eq!(r.file(), "<stdin>");
    assert_eq!(r.format(), Format::Csv);
    assert_eq!(r.total_bytes(), None);
    let rec = r.read_all().unwrap();
    assert_eq!(rec.values, (0..10).map(f64::from).collect::<Vec<_>>());
    assert_eq!(r.bytes_read(), data.len() as u64);
    // Errors name the stream.
    let e = err_bytes(b"rate\nx\n", "<stdin>", &opts());
    assert_eq!(
        e.to_string(),
        "<stdin>:2: column 'rate': expected a number, found \"x\""
    );
}

// --------------------------------------------------------- missing values

#[test]
fn missing_skip_counts_and_values() {
    let data = b"t,rate\n0,1\n1,nan\n2,3\n3,\n4,inf\n5,6\n";
    let rec = read_bytes(data, "rec.csv", &with_missing(Missing::Skip)).unwrap();
    assert_eq!(rec.values, [1.0, 3.0, 6.0]);
    assert_eq!(rec.times, Some(vec![0.0, 2.0, 5.0]));
    assert_eq!(rec.summary.skipped, 3);
    assert_eq!(rec.summary.interpolated, 0);
    assert_eq!(rec.summary.samples, 3);
    assert_eq!(rec.summary.rows, 6);
    assert_eq!(rec.summary.notes(), ["skipped 3 non-finite values"]);
}

#[test]
fn missing_interpolate_by_index_and_by_time() {
    // By index (no time column), with leading and trailing runs.
    let data = b"rate\nnan\n\n2\nnan\nnan\nnan\n6\ninf\n7\nnan\n";
    let rec = read_bytes(data, "rec.csv", &with_missing(Missing::Interpolate)).unwrap();
    // blank line 3 is skipped as a blank line, not an empty cell.
    assert_eq!(rec.values, [2.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.5, 7.0, 7.0]);
    assert_eq!(rec.summary.interpolated, 6);
    assert_eq!(rec.summary.samples, 9);
    // Empty cells count in a two-column CSV.
    let data = b"t,rate\n0,\n1,10\n2,\n3,\n5,40\n6,\n";
    let rec = read_bytes(data, "rec.csv", &with_missing(Missing::Interpolate)).unwrap();
    // Leading run → 10; t=2, 3 between (1,10) and (5,40) by time → 17.5, 25;
    // trailing → 40.
    assert_eq!(rec.values, [10.0, 10.0, 17.5, 25.0, 40.0, 40.0]);
    assert_eq!(rec.times, Some(vec![0.0, 1.0, 2.0, 3.0, 5.0, 6.0]));
    assert_eq!(rec.summary.gaps, 1);
    assert_eq!(rec.summary.interpolated, 4);
    assert_eq!(rec.summary.notes()[0], "interpolated 4 non-finite values");
}

#[test]
fn missing_in_binary_input() {
    let vals = [f64::NAN, 1.0, f64::NAN, f64::NAN, 4.0, f64::INFINITY];
    let mut b = Vec::new();
    for v in vals {
        b.extend_from_slice(&v.to_be_bytes());
    }
    let o = |m| ReadOptions {
        format: Some(Format::Binary(BinaryFormat::F64Be)),
        missing: m,
        ..opts()
    };
    let rec = read_bytes(&b, "x.bin", &o(Missing::Skip)).unwrap();
    assert_eq!(rec.values, [1.0, 4.0]);
    assert_eq!(rec.summary.skipped, 4);
    let rec = read_bytes(&b, "x.bin", &o(Missing::Interpolate)).unwrap();
    assert_eq!(rec.values, [1.0, 1.0, 2.0, 3.0, 4.0, 4.0]);
    assert_eq!(rec.summary.interpolated, 4);
    assert_eq!(rec.times, None);
    let e = err_bytes(&b, "x.bin", &o(Missing::Error));
    assert_eq!(e.byte_offset(), Some(0));
}

// ------------------------------------------------------------ binary input

fn expected_binary() -> Vec<(BinaryFormat, Vec<f64>)> {
    let text = std::fs::read_to_string(fixture("binary_values.txt")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let mut it = l.split_whitespace();
            let f = match it.next().unwrap().parse::<Format>().unwrap() {
                Format::Binary(b) => b,
                other => panic!("not binary: {other}"),
            };
            (f, it.map(|x| x.parse::<f64>().unwrap()).collect())
        })
        .collect()
}

#[test]
fn every_binary_format_matches_numpy() {
    let all = expected_binary();
    assert_eq!(all.len(), 8);
    for (f, want) in all {
        let path = fixture(&format!("binary_{f}.bin"));
        let o = ReadOptions {
            format: Some(Format::Binary(f)),
            ..opts()
        };
        let rec = read_all(&path, &o).unwrap();
        let got: Vec<u64> = rec.values.iter().map(|v| v.to_bits()).collect();
        let want_bits: Vec<u64> = want.iter().map(|v| v.to_bits()).collect();
        assert_eq!(got, want_bits, "{f}");
        assert_eq!(rec.summary.rows, want.len() as u64);
        // From a stream in small chunks too.
        let bytes = std::fs::read(&path).unwrap();
        let mut r = RecordingReader::new(&bytes[..], "s", &o).unwrap();
        assert_eq!(r.columns(), ["1"]);
        let (mut v, mut t) = (Vec::new(), Vec::new());
        let mut all = Vec::new();
        while r.read_chunk(&mut v, &mut t, 3).unwrap() > 0 {
            assert!(v.len() <= 3 && t.is_empty());
            all.extend_from_slice(&v);
        }
        assert_eq!(
            all.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            want_bits
        );
    }
    // Negative integers, both byte orders, by hand.
    let mut out = Vec::new();
    fogkit::io::decode_binary(BinaryFormat::I32Le, &(-34000i32).to_le_bytes(), &mut out);
    fogkit::io::decode_binary(BinaryFormat::I32Be, &(-7i32).to_be_bytes(), &mut out);
    fogkit::io::decode_binary(BinaryFormat::I16Le, &(-1i16).to_le_bytes(), &mut out);
    fogkit::io::decode_binary(BinaryFormat::F32Be, &(-0.5f32).to_be_bytes(), &mut out);
    assert_eq!(out, [-34000.0, -7.0, -1.0, -0.5]);
}

#[test]
fn format_names_parse() {
    for b in BinaryFormat::ALL {
        assert_eq!(b.name().parse::<Format>(), Ok(Format::Binary(b)));
    }
    assert_eq!("CSV".parse::<Format>(), Ok(Format::Csv));
    assert_eq!("tsv".parse::<Format>(), Ok(Format::Tsv));
    assert!("f16le".parse::<Format>().is_err());
    assert_eq!(Format::from_path("a.TSV"), Format::Tsv);
    assert_eq!(Format::from_path("a.txt"), Format::Tsv);
    assert_eq!(Format::from_path("a.bin"), Format::Csv);
    assert_eq!("interpolate".parse::<Missing>(), Ok(Missing::Interpolate));
}

// ----------------------------------------------------------- TextRows

#[test]
fn text_rows_reads_several_sparse_columns() {
    let data = b"t,rate,pos\n0,1.5,0\n0.1,1.6,\n0.2,1.7,\n0.3,1.8,90\n";
    let mut rows = TextRows::new(&data[..], "nf.csv", Format::Csv).unwrap();
    let rate = rows.find(&ColumnSel::Name("rate".into())).unwrap();
    let pos = rows.find(&ColumnSel::Name("pos".into())).unwrap();
    assert_eq!(rows.label(pos), ColumnSel::Name("pos".into()));
    let mut got = Vec::new();
    while let Some(row) = rows.next_row().unwrap() {
        got.push((
            row.line(),
            row.number(rate).unwrap(),
            row.number(pos).unwrap(),
        ));
    }
    assert_eq!(
        got,
        [
            (2, Some(1.5), Some(0.0)),
            (3, Some(1.6), None),
            (4, Some(1.7), None),
            (5, Some(1.8), Some(90.0))
        ]
    );
    let mut rows = TextRows::new(&b"rate,pos\n1,x\n"[..], "nf.csv", Format::Csv).unwrap();
    let row = rows.next_row().unwrap().unwrap();
    assert_eq!(
        row.number(1).unwrap_err().to_string(),
        "nf.csv:2: column 'pos': expected a number, found \"x\""
    );
    assert_eq!(row.field(1), Some(&b"x"[..]));
}

// ------------------------------------------------------- chunked reading

fn chunked(
    data: &[u8],
    o: &ReadOptions,
    sizes: &[usize],
) -> (Vec<f64>, Vec<f64>, fogkit::io::ReadSummary) {
    let mut r = RecordingReader::new(data, "rec.csv", o).unwrap();
    let (mut v, mut t) = (Vec::new(), Vec::new());
    let (mut av, mut at) = (Vec::new(), Vec::new());
    let mut k = 0;
    loop {
        let max = sizes[k % sizes.len()];
        k += 1;
        let n = r.read_chunk(&mut v, &mut t, max).unwrap();
        assert_eq!(n, v.len());
        assert!(n <= max);
        if n == 0 {
            break;
        }
        if r.has_time() {
            assert_eq!(t.len(), n);
        }
        av.extend_from_slice(&v);
        at.extend_from_slice(&t);
    }
    (av, at, r.summary().clone())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn chunked_equals_read_all(
        cells in proptest::collection::vec(prop_oneof![
            3 => (-1e6f64..1e6).prop_map(Some),
            1 => Just(None),
        ], 1..400),
        sizes in proptest::collection::vec(1usize..50, 1..6),
        with_time in any::<bool>(),
        mode in prop_oneof![Just(Missing::Skip), Just(Missing::Interpolate)],
    ) {
        prop_assume!(cells.iter().any(|c| c.is_some()));
        let mut s = String::from(if with_time { "t,rate\n" } else { "rate\n" });
        for (i, c) in cells.iter().enumerate() {
            if with_time {
                s.push_str(&format!("{},", i as f64 * 0.5));
            }
            match c {
                Some(x) => s.push_str(&format!("{x}\n")),
                None => s.push_str("nan\n"),
            }
        }
        let o = with_missing(mode);
        let all = read_bytes(s.as_bytes(), "rec.csv", &o).unwrap();
        let (v, t, summary) = chunked(s.as_bytes(), &o, &sizes);
        prop_assert_eq!(&v, &all.values);
        prop_assert_eq!(all.times.clone().unwrap_or_default(), t);
        prop_assert_eq!(&summary, &all.summary);
        let missing = cells.iter().filter(|c| c.is_none()).count() as u64;
        match mode {
            Missing::Skip => {
                prop_assert_eq!(summary.skipped, missing);
                prop_assert_eq!(v.len() as u64, cells.len() as u64 - missing);
            }
            _ => {
                prop_assert_eq!(summary.interpolated, missing);
                prop_assert_eq!(v.len(), cells.len());
                for (x, c) in v.iter().zip(&cells) {
                    if let Some(c) = c {
                        prop_assert_eq!(x, c);
                    }
                }
            }
        }
    }

    #[test]
    fn csv_writer_round_trips_random_bits(bits in proptest::collection::vec(any::<u64>(), 1..200)) {
        let vals: Vec<f64> = bits.into_iter().map(f64::from_bits).filter(|v| v.is_finite()).collect();
        prop_assume!(!vals.is_empty());
        let mut w = CsvWriter::new(Vec::new());
        w.header(&["index", "rate"]).unwrap();
        for (i, &v) in vals.iter().enumerate() {
            w.field_u64(i as u64);
            w.field_f64(v);
            w.end_row().unwrap();
        }
        let bytes = w.finish().unwrap();
        let rec = read_bytes(&bytes, "out.csv", &opts()).unwrap();
        let got: Vec<u64> = rec.values.iter().map(|v| v.to_bits()).collect();
        let want: Vec<u64> = vals.iter().map(|v| v.to_bits()).collect();
        prop_assert_eq!(got, want);
    }
}

#[test]
fn f64le_writer_round_trips() {
    let vals: Vec<f64> = (0..100_000)
        .map(|i| (i as f64 * 0.37).sin() * 1e3)
        .collect();
    let mut w = F64LeWriter::new(Vec::new());
    w.write(&vals[..12345]).unwrap();
    w.write(&vals[12345..]).unwrap();
    let bytes = w.finish().unwrap();
    assert_eq!(bytes.len(), vals.len() * 8);
    let rec = read_bytes(
        &bytes,
        "out.bin",
        &ReadOptions {
            format: Some(Format::Binary(BinaryFormat::F64Le)),
            ..opts()
        },
    )
    .unwrap();
    assert_eq!(rec.values, vals);
}

#[test]
fn shortest_numbers() {
    let mut b = Vec::new();
    for x in [236.0, -3.0, 0.1, 1e21, 1.5e-7, 34000.0, -0.0] {
        push_f64(&mut b, x);
        b.push(b',');
    }
    assert_eq!(
        String::from_utf8(b).unwrap(),
        "236,-3,0.1,1e21,1.5e-7,34000,-0,"
    );
}

#[test]
fn long_records_stream_with_bounded_chunks() {
    // 200k rows through small chunks: values and summary as expected.
    let data = t_rate_csv(200_000);
    let (v, t, s) = chunked(data.as_bytes(), &opts(), &[4096, 1, 777]);
    assert_eq!(v.len(), 200_000);
    assert_eq!(v[199_999], 199_999.0);
    assert_eq!(t[123_456], 1234.56);
    assert_eq!(s.samples, 200_000);
    assert_eq!(s.gaps, 0);
}

/// Issue 7 item 6: a record that cannot be held is
/// `ReadError::OutOfMemory` with the samples and bytes needed, not an
/// abort (a sparse 1 TiB file: no machine grants the 1 TiB buffer).
#[cfg(target_os = "linux")]
#[test]
fn read_all_of_a_record_larger_than_memory_is_an_error() {
    let path = PathBuf::from(temp_file("huge.f64", b""));
    let f = std::fs::File::options().write(true).open(&path).unwrap();
    if f.set_len(1 << 40).is_err() {
        return; // the file system has no sparse files this large
    }
    drop(f);
    let o = ReadOptions {
        format: Some(Format::Binary(BinaryFormat::F64Le)),
        sample_rate_hz: Some(100.0),
        ..ReadOptions::default()
    };
    let e = read_all(path.to_str().unwrap(), &o).unwrap_err();
    std::fs::remove_file(&path).unwrap();
    match &e {
        ReadError::OutOfMemory {
            samples,
            bytes,
            exact,
            ..
        } => {
            assert_eq!(*samples, 1 << 37);
            assert_eq!(*bytes, 1 << 40);
            assert!(*exact);
        }
        other => panic!("expected OutOfMemory, got {other}"),
    }
    let m = e.to_string();
    assert!(m.contains("huge.f64"), "{m}");
    assert!(
        m.contains("137438953472 samples need 1.1 TB (1099511627776 bytes)"),
        "{m}"
    );
}
