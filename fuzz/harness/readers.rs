//! The readers' fuzz harness, shared by the cargo-fuzz targets
//! (`fuzz/fuzz_targets/`) and the corpus replay test
//! (`crates/fogkit/tests/fuzz_corpus.rs`): whatever the bytes, reading
//! either gives finite samples, counted, or one error whose message is a
//! single bounded line that names the input. A panic, a hang or a
//! multi-line message is a failure.

use fogkit::io::{
    BinaryFormat, ColumnSel, Format, Missing, ReadOptions, RecordingReader, TimeColumn, TimeUnit,
};

/// The longest error message the harness accepts, in bytes.
pub const MAX_MESSAGE: usize = 1000;

/// Options chosen by the first byte, so one corpus file is one case.
fn text_options(sel: u8) -> (ReadOptions, &'static str) {
    let format = match sel & 3 {
        0 => None,
        1 => Some(Format::Csv),
        2 => Some(Format::Tsv),
        _ => Some(Format::Csv),
    };
    let column = match (sel >> 2) & 3 {
        0 => None,
        1 => Some(ColumnSel::Index(1)),
        2 => Some(ColumnSel::Name("rate".into())),
        _ => Some(ColumnSel::Index(2)),
    };
    let time_column = match (sel >> 4) & 1 {
        0 => TimeColumn::Auto,
        _ => TimeColumn::Off,
    };
    let missing = match (sel >> 5) & 3 {
        0 => Missing::Error,
        1 => Missing::Skip,
        _ => Missing::Interpolate,
    };
    let sample_rate_hz = if sel & 0x80 != 0 { Some(100.0) } else { None };
    let name = if sel & 1 == 1 { "fuzz.csv" } else { "fuzz.tsv" };
    (
        ReadOptions {
            format,
            column,
            time_column,
            sample_rate_hz,
            missing,
            ..ReadOptions::default()
        },
        name,
    )
}

/// Check one error message.
fn check_message(msg: &str, name: &str) {
    assert!(!msg.contains('\n'), "multi-line message: {msg:?}");
    assert!(
        msg.len() <= MAX_MESSAGE,
        "{} bytes: {:?}…",
        msg.len(),
        msg.chars().take(200).collect::<String>()
    );
    assert!(
        msg.contains(name),
        "message does not name the input: {msg:?}"
    );
}

/// Read `data` to the end, in chunks, and check the outcome.
fn read_through(data: &[u8], name: &str, opts: &ReadOptions) {
    let mut r = match RecordingReader::new(data, name, opts) {
        Ok(r) => r,
        Err(e) => return check_message(&e.to_string(), name),
    };
    let (mut v, mut t) = (Vec::new(), Vec::new());
    let mut total = 0u64;
    loop {
        match r.read_chunk(&mut v, &mut t, 1000) {
            Ok(0) => break,
            Ok(n) => {
                total += n as u64;
                assert!(v.iter().all(|x| x.is_finite()), "non-finite sample read");
                assert!(t.is_empty() || t.len() == v.len());
            }
            Err(e) => return check_message(&e.to_string(), name),
        }
    }
    let s = r.summary();
    // every sample read is in the output or counted
    assert_eq!(s.samples, total);
}

/// Text input: the first byte chooses the options, the rest is the file.
pub fn text(data: &[u8]) {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let (opts, name) = text_options(sel);
    read_through(rest, name, &opts);
}

/// Binary input: the first byte chooses the format and the missing-value
/// rule, the rest is the file.
pub fn binary(data: &[u8]) {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let missing = match (sel >> 3) & 3 {
        0 => Missing::Error,
        1 => Missing::Skip,
        _ => Missing::Interpolate,
    };
    let opts = ReadOptions {
        format: Some(Format::Binary(BinaryFormat::ALL[(sel & 7) as usize])),
        sample_rate_hz: Some(100.0),
        missing,
        ..ReadOptions::default()
    };
    read_through(rest, "fuzz.bin", &opts);
}

/// Text input with the text options of issue 9: the first byte chooses
/// the options as for [`text`], the second the delimiter, the decimal comma
/// and the time unit, the rest is the file. (Its own target, so that the
/// corpus of `read_text` keeps its meaning; the replay test also runs that
/// corpus through it.)
pub fn text_dialect(data: &[u8]) {
    let [sel, sel2, rest @ ..] = data else {
        return;
    };
    let (mut opts, name) = text_options(*sel);
    opts.delimiter = match sel2 & 3 {
        0 => None,
        1 => Some(b';'),
        2 => Some(b'\t'),
        _ => Some(b'|'),
    };
    // a decimal comma with a comma delimiter is an option error: fine too
    opts.decimal_comma = sel2 & 4 != 0;
    opts.time_unit = TimeUnit::ALL[((sel2 >> 3) & 3) as usize];
    read_through(rest, name, &opts);
}
