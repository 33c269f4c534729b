//! `fogkit decode`: serial frames (a raw capture) to CSV, with the counts
//! of what could not be used.

use crate::error::{CliError, CliResult};
use crate::output::{Output, Pending, TextPiece};
use fogkit::frames::{self, FrameDecoder, FrameStats};
use fogkit::io::write::{IndexDigits, FIELD_TEXT_MAX, INDEX_DIGITS};
use serde_json::json;
use std::io::Read;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Frames (--frame):
  kvh1750    36-byte binary frames, header FE 81 FF 55, CRC-32/MPEG-2; columns
             gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z,status,sequence,temp
             (f32 values widened exactly to f64; sequence counts 0..127)
  dsp3000    ASCII lines '<rate> <status>\\r\\n'; columns rate,status (1 good, 0 fault)
  SPEC.toml  any fixed-length binary frame: header, length, fields, checksum,
             counter (format: README \"Serial frames\"; example
             examples/frames/fog38400.toml)

The CSV has `index` (0, 1, ... over the decoded frames), then the frame's fields,
in shortest round-trip form. Bytes that are not part of a valid frame are skipped
and counted: frames whose checksum fails are never written. STATS.json has
frames, bad_checksum, resyncs, bytes_skipped, counter_gaps, truncated_tail,
malformed_lines and bytes (the definitions: README \"Serial frames\").
Input without any valid frame is an error.

Examples:
  fogkit decode cap.bin --frame kvh1750 -o cap.csv --stats stats.json
  cat /dev/ttyUSB0 | fogkit decode - --frame dsp3000 -o -
  fogkit decode cap.bin --frame examples/frames/fog38400.toml -o cap.csv";

/// Arguments of `fogkit decode`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// The raw capture (`-`: standard input).
    #[arg(value_name = "INPUT")]
    pub input: PathBuf,
    /// The frame format: kvh1750, dsp3000, or a SPEC.toml file.
    #[arg(long, value_name = "kvh1750|dsp3000|SPEC.toml")]
    pub frame: String,
    /// Output CSV (`-`: standard output).
    #[arg(short, long, default_value = "-")]
    pub output: PathBuf,
    /// Write the counts as JSON here.
    #[arg(long, value_name = "STATS.json")]
    pub stats: Option<PathBuf>,
    /// No summary line on standard error.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Bytes read and decoded at a time. (1 MiB rather than 4: the batches'
/// rows and text stay in the caches, the pipeline fills and drains
/// sooner, peak RSS 78 → 25 MB; BENCHMARKS.md, "Frame decoding (#10)".)
const BATCH_BYTES: usize = 1 << 20;

/// Rows per formatting piece (one rayon task; about 14 per batch).
const PIECE_ROWS: usize = 2048;

/// One decoded batch: rows (row-major) and the decoder's counts after it.
struct Batch {
    rows: Vec<f64>,
    stats: FrameStats,
    end: bool,
}

/// Run `fogkit decode`.
pub fn run(args: Args) -> CliResult {
    let decoder = frames::decoder(&args.frame).map_err(CliError::input)?;
    let path = args.input.to_string_lossy().into_owned();
    let name = if path == "-" {
        fogkit::io::STDIN_NAME.to_string()
    } else {
        path.clone()
    };
    let input: Box<dyn Read + Send> = if path == "-" {
        Box::new(std::io::stdin())
    } else {
        let f = std::fs::File::open(&args.input)
            .map_err(|e| CliError::input(format!("{name}: cannot open: {e}")))?;
        if f.metadata().is_ok_and(|m| m.is_dir()) {
            return Err(CliError::input(format!(
                "{name}: cannot open: is a directory"
            )));
        }
        Box::new(f)
    };
    let mut out = Output::create(&args.output)?;
    let mut stats_out = args.stats.as_deref().map(Output::create).transpose()?;
    if stats_out.is_some() {
        out.keep_going_if_closed();
    }
    let fields = decoder.fields().to_vec();
    let format = decoder.name().to_string();
    let nf = fields.len();
    out.write_all(csv_header(&fields).as_bytes())?;

    // reading and decoding on their own thread, a batch or two ahead
    let (tx, rx) = std::sync::mpsc::sync_channel::<Result<Batch, CliError>>(2);
    // and the row buffers come back to it for reuse (fresh ones would be
    // fresh pages: page faults and cache misses)
    let (back_tx, back_rx) = std::sync::mpsc::sync_channel::<Vec<f64>>(4);
    let reader_name = name.clone();
    let reader = std::thread::Builder::new()
        .name("fogkit-decode".into())
        .spawn(move || decode_batches(input, decoder, &reader_name, &tx, &back_rx))
        .map_err(|e| CliError::input(format!("cannot start the reading thread: {e}")))?;

    let mut index: u64 = 0;
    let mut pieces: Vec<TextPiece> = Vec::new();
    let mut spare: Vec<TextPiece> = Vec::new();
    let mut stats = FrameStats::default();
    let mut result = Ok(());
    loop {
        let batch = match rx.recv() {
            Ok(Ok(b)) => b,
            Ok(Err(e)) => {
                result = Err(e);
                break;
            }
            Err(_) => break,
        };
        let n = batch.rows.len() / nf;
        // format this batch on rayon's threads while the previous one is
        // written here (the output is not Send: it stays on this thread)
        let mut next = std::mem::take(&mut spare);
        let prev = std::mem::take(&mut pieces);
        let mut write_result = Ok(());
        rayon::in_place_scope(|s| {
            s.spawn(|_| format_rows(&batch.rows, nf, index, &mut next));
            for p in &prev {
                if write_result.is_ok() {
                    write_result = out.write_all(p.bytes());
                }
            }
        });
        spare = prev;
        pieces = next;
        index += n as u64;
        stats = batch.stats;
        let _ = back_tx.try_send(batch.rows);
        if let Err(e) = write_result {
            result = Err(e);
            break;
        }
        if batch.end {
            break;
        }
    }
    drop(rx);
    let _ = reader.join();
    result?;
    for p in &pieces {
        out.write_all(p.bytes())?;
    }
    if stats.frames == 0 {
        return Err(CliError::input(fogkit::io::ReadError::NoFrames {
            file: name,
            format,
            bytes: stats.bytes_in,
            counts: stats.summary(),
        }));
    }
    let mut pending = Pending::default();
    if let Some(mut s) = stats_out.take() {
        let j = stats_json(&name, &format, &stats);
        let mut text = serde_json::to_string_pretty(&j).expect("stats serialise");
        text.push('\n');
        s.write_all(text.as_bytes())?;
        pending.finish(s)?;
    }
    pending.finish(out)?;
    pending.commit()?;
    if !args.quiet {
        let o = args.output.to_string_lossy();
        let mut wrote = vec![if o == "-" {
            "standard output".to_string()
        } else {
            o.into_owned()
        }];
        if let Some(p) = &args.stats {
            wrote.push(p.to_string_lossy().into_owned());
        }
        eprintln!(
            "fogkit decode: {name}: {format}: {} in {} bytes; wrote {}",
            stats.summary(),
            stats.bytes_in,
            wrote.join(", ")
        );
    }
    Ok(())
}

/// The decoded CSV's header line: `index`, then the fields (shared with
/// `fogkit record`).
pub(crate) fn csv_header(fields: &[String]) -> String {
    let mut head = String::from("index");
    for f in fields {
        head.push(',');
        head.push_str(f);
    }
    head.push('\n');
    head
}

/// The STATS.json object: the CLI.md keys first.
pub(crate) fn stats_json(name: &str, format: &str, s: &FrameStats) -> serde_json::Value {
    let mut j = stats_counts(s);
    j["input"] = json!(name);
    j["frame"] = json!(format);
    j
}

/// The counts of STATS.json, in order: the CLI.md keys, then
/// `malformed_lines` and `bytes` (shared with `fogkit record`, which adds
/// its own keys after them).
pub(crate) fn stats_counts(s: &FrameStats) -> serde_json::Value {
    json!({
        "frames": s.frames,
        "bad_checksum": s.bad_checksum,
        "resyncs": s.resyncs,
        "bytes_skipped": s.bytes_skipped,
        "counter_gaps": s.counter_gaps,
        "truncated_tail": s.truncated_tail,
        "malformed_lines": s.malformed_lines,
        "bytes": s.bytes_in,
    })
}

/// The reading thread: read, decode, send batches (the last one with
/// `end`), or the read error; the rows of batches done come `back`.
fn decode_batches(
    mut input: Box<dyn Read + Send>,
    mut decoder: Box<dyn FrameDecoder>,
    name: &str,
    tx: &std::sync::mpsc::SyncSender<Result<Batch, CliError>>,
    back: &std::sync::mpsc::Receiver<Vec<f64>>,
) {
    let mut buf = vec![0u8; BATCH_BYTES];
    let mut offset: u64 = 0;
    loop {
        // fill the buffer (a pipe gives less per read)
        let mut got = 0;
        let mut eof = false;
        while got < buf.len() {
            match input.read(&mut buf[got..]) {
                Ok(0) => {
                    eof = true;
                    break;
                }
                Ok(k) => got += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    let _ = tx.send(Err(CliError::input(format!(
                        "{name}: byte {}: read error: {e}",
                        offset + got as u64
                    ))));
                    return;
                }
            }
        }
        offset += got as u64;
        let mut rows = back.try_recv().unwrap_or_default();
        rows.clear();
        decoder.push(&buf[..got], &mut rows);
        if eof {
            decoder.finish(&mut rows);
        }
        let b = Batch {
            rows,
            stats: decoder.stats().clone(),
            end: eof,
        };
        if tx.send(Ok(b)).is_err() || eof {
            return;
        }
    }
}

/// The CSV rows of `rows` (`nf` values each, the first with index
/// `first`), formatted in pieces on rayon's threads; `pieces` are reused.
fn format_rows(rows: &[f64], nf: usize, first: u64, pieces: &mut Vec<TextPiece>) {
    let n = rows.len() / nf;
    let k = n.div_ceil(PIECE_ROWS);
    pieces.resize_with(k, TextPiece::default);
    use rayon::prelude::*;
    pieces.par_iter_mut().enumerate().for_each(|(p, out)| {
        let lo = p * PIECE_ROWS;
        let hi = ((p + 1) * PIECE_ROWS).min(n);
        // room for every row at its longest
        let text = &mut out.room((hi - lo) * row_max(nf))[..];
        let mut at = 0;
        let mut index = IndexDigits::new(first + lo as u64);
        for j in lo..hi {
            at += put_row(&mut text[at..], &index, &rows[j * nf..(j + 1) * nf]);
            index.next();
        }
        out.set_len(at);
    });
}

/// One CSV row: the index, then the values (the row-at-a-time entry
/// point, for callers that format rows one by one, as `fogkit record`
/// does; `format_rows` counts the index up in an [`IndexDigits`] instead).
#[inline]
pub(crate) fn write_row(out: &mut Vec<u8>, index: u64, values: &[f64]) {
    let at = out.len();
    out.resize(at + row_max(values.len()), 0);
    let n = put_row(&mut out[at..], &IndexDigits::new(index), values);
    out.truncate(at + n);
}

/// The longest row of `nf` values: the index, the fields (a comma and a
/// value each), the line end.
const fn row_max(nf: usize) -> usize {
    INDEX_DIGITS + nf * FIELD_TEXT_MAX + 1
}

/// One row (the index from its digits, `values`, the line end) at the
/// start of `dst` (at least [`row_max`]`(values.len())` bytes); its length.
#[inline]
fn put_row(dst: &mut [u8], index: &IndexDigits, values: &[f64]) -> usize {
    let dst = &mut dst[..row_max(values.len())];
    let mut n = index.put(dst);
    n += fogkit::io::write::put_fields(&mut dst[n..], values);
    dst[n] = b'\n';
    n + 1
}

/// A value in the form of [`fogkit::io::write::push_f64`], with integers
/// (status bytes, counters, temperatures) written by the integer path.
#[allow(dead_code)]
#[inline]
fn push_value(out: &mut Vec<u8>, v: f64) {
    let mut b = [0u8; fogkit::io::write::F64_TEXT_MAX];
    let n = put_value(&mut b, v);
    out.extend_from_slice(&b[..n]);
}

/// [`push_value`] written at the start of `dst` (at least
/// [`fogkit::io::write::F64_TEXT_MAX`] bytes); its length.
#[inline]
fn put_value(dst: &mut [u8], v: f64) -> usize {
    // |v| < 1e15: where ryu writes an integer as digits with `.0` (stripped)
    if v.abs() < 1e15 && v == (v as i64) as f64 && !(v == 0.0 && v.is_sign_negative()) {
        fogkit::io::write::put_i64(dst, v as i64)
    } else {
        fogkit::io::write::put_f64(dst, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The integer path writes what `push_f64` writes.
    #[test]
    fn integers_as_push_f64_writes_them() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            127.0,
            -32768.0,
            4294967295.0,
            999999999999999.0,
            1e15,
            1e16,
            -1e15,
            0.5,
            f64::NAN,
            f64::INFINITY,
            1e-300,
            123456789012345.0,
        ] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            push_value(&mut a, v);
            fogkit::io::write::push_f64(&mut b, v);
            assert_eq!(
                String::from_utf8(a).unwrap(),
                String::from_utf8(b).unwrap(),
                "{v}"
            );
        }
    }

    /// The row formatter against the per-value path: index digits counted
    /// up across 9 → 10 → ... and from odd starts, long rows, pieces of
    /// any length, buffers reused (holding longer old text).
    #[test]
    fn rows_as_the_per_value_path_writes_them() {
        let reference = |rows: &[f64], nf: usize, first: u64| {
            let mut s = Vec::new();
            for (j, r) in rows.chunks(nf).enumerate() {
                fogkit::io::write::push_u64(&mut s, first + j as u64);
                for &v in r {
                    s.push(b',');
                    fogkit::io::write::push_f64(&mut s, v);
                }
                s.push(b'\n');
            }
            s
        };
        let mut x: u64 = 12345;
        for (nf, first, n) in [
            (9, 0, 20_000),
            (1, 9, 200),
            (2, 99_990, 30),
            (40, 999_999_999_999_990, 25),
            (25, u64::MAX - 30, 31),
            (3, 0, 0),
        ] {
            let rows: Vec<f64> = (0..nf * n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    match x % 3 {
                        0 => f32::from_bits((x >> 32) as u32) as f64,
                        1 => f64::from_bits(x),
                        _ => (x >> 54) as f64 - 512.0,
                    }
                })
                .collect();
            let mut pieces = Vec::new();
            format_rows(&rows, nf, first, &mut pieces);
            let got: Vec<u8> = pieces.iter().flat_map(TextPiece::bytes).copied().collect();
            // and again in the same (now used) buffers
            format_rows(&rows, nf, first, &mut pieces);
            let again: Vec<u8> = pieces.iter().flat_map(TextPiece::bytes).copied().collect();
            assert!(
                again == reference(&rows, nf, first),
                "reused: nf {nf} first {first}"
            );
            let want = reference(&rows, nf, first);
            assert!(got == want, "nf {nf} first {first}");
            let mut one = Vec::new();
            for (j, r) in rows.chunks(nf).enumerate() {
                write_row(&mut one, first + j as u64, r);
            }
            assert!(one == want, "write_row: nf {nf} first {first}");
        }
    }
}
