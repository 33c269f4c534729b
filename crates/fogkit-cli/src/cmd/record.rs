//! `fogkit record`: serial frames from a serial port, decoded as they
//! arrive, to CSV (and the raw bytes to a file), until `--duration`,
//! Ctrl-C/SIGTERM/SIGHUP or the port hanging up.
//!
//! # Design
//!
//! * **The port** is opened with the `serialport` crate (`TTYPort`, no
//!   libudev): 8 data bits, no parity, 1 stop bit, no flow control, raw
//!   mode, exclusive (`TIOCEXCL`), at `--baud`; the baud rate the port
//!   reports back must be within [`BAUD_TOLERANCE`] of the one asked for
//!   (a driver that rounds to its nearest rate is otherwise accepted
//!   silently). Reads wait at most [`READ_TIMEOUT`], so the reading thread
//!   sees a stop within that time even on a silent line.
//! * **Reading** is on a thread of its own ([`pump`]), which hands every
//!   piece it reads, in order, over an unbounded channel: a slow disk on
//!   the writing side never leaves bytes in the kernel's buffer long enough
//!   to overrun it (at 38400 baud a 4 KiB tty buffer is full in about 1 s).
//!   `crate::follow::Feed` is not used: it ends a stream at once on a stop,
//!   dropping what it has read but not yet handed over, and treats the
//!   port's read timeout as an error.
//! * **At a stop** (Ctrl-C, SIGTERM, SIGHUP, `--duration`; [`Stop`]) the
//!   reading thread reads what the kernel holds for the port at that moment
//!   (`TIOCINQ`) and ends; the main thread decodes and writes everything
//!   it was handed. Nothing that was received before the stop is lost:
//!   every frame whose bytes had arrived is in the CSV, and `--raw` holds
//!   every byte read, in order.
//! * **A hang-up ends the recording like a stop**: a read that returns end
//!   of file or fails (a pseudo-terminal whose other side closed gives
//!   `POLLHUP`, then `EIO`; an unplugged USB adapter `EIO`/`ENODEV`) is the
//!   end of the port, not an error: the outputs are completed and the exit
//!   code is 0; STATS.json has `stopped_by: "hang-up"` and the read error
//!   in `hang_up`. The kernel discards a pseudo-terminal's unread input
//!   when its other side closes, so bytes in flight at that moment are not
//!   seen by any reader.
//! * **Writing**: the main thread decodes each piece as it arrives
//!   ([`FrameDecoder::push`]), writes the whole rows to `-o` (the CSV of
//!   `fogkit decode`: `index`, then the fields, shared code) and the piece
//!   to `--raw`, both in place ([`Output::create_live`]: `tail -f` shows
//!   them), flushed every [`FLUSH`] while bytes come. At the end the
//!   decoder is finished (a truncated tail counted), the last rows written,
//!   STATS.json written, all outputs committed together. A second signal
//!   aborts and removes them (exit 128 + signal).

use crate::cleanup::{self, Stop};
use crate::cmd::decode::{csv_header, stats_counts, write_row};
use crate::error::{CliError, CliResult};
use crate::output::{Output, Pending};
use fogkit::frames::{self, FrameDecoder, FrameStats};
use serde_json::json;
use serialport::{SerialPort, TTYPort};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::time::{Duration, Instant};

const AFTER_HELP: &str = "\
The port is opened 8N1 (8 data bits, no parity, 1 stop bit), no flow control, raw, and
exclusively; --baud must be a positive integer the port accepts. Frames (--frame) as in
`fogkit decode --help`: kvh1750, dsp3000, or a SPEC.toml file.

While it runs: every valid frame is decoded as its bytes arrive and written to OUT.csv
(`index`, then the frame's fields, as `fogkit decode` writes them), and every byte read to
RAW.bin, in order; both are written in place and flushed about 4 times a second, so
`tail -f OUT.csv` follows them. A status line on standard error (when it is a terminal,
not with -q) shows frames, frames/s, bad checksums, resyncs and bytes skipped.

How it ends (all normal ends, exit 0): after --duration S (wall-clock seconds), on Ctrl-C
(SIGINT), SIGTERM or SIGHUP, or when the port hangs up (end of file or a read error: a
USB adapter unplugged, the other side of a pseudo-terminal closed). What was received
before then is decoded, a frame cut short by the end is counted as a truncated tail, the
last rows are written (never half a row), STATS.json is written and a one-line summary
printed (not with -q). A second Ctrl-C aborts without outputs (exit 130).

STATS.json: frames, bad_checksum, resyncs, bytes_skipped, counter_gaps, truncated_tail,
malformed_lines, bytes (as `fogkit decode`), then port, baud, frame, duration_s and
stopped_by (SIGINT, SIGTERM, SIGHUP, --duration, hang-up, output closed).

Examples:
  fogkit record --port /dev/ttyUSB0 --baud 38400 --frame kvh1750 -o rec.csv --stats stats.json --raw rec.bin
  fogkit record --port /dev/ttyS0 --baud 38400 --frame examples/frames/fog38400.toml -o rec.csv --duration 3600
  fogkit record --port /dev/ttyUSB0 --baud 115200 --frame dsp3000 -o - | fogkit compensate --follow - --column rate --sample-rate 100 -o out.csv";

/// Arguments of `fogkit record`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// The serial port: a terminal device (/dev/ttyUSB0, /dev/ttyS0, a pseudo-terminal).
    #[arg(long, value_name = "PATH")]
    pub port: String,
    /// The line's speed in bits per second (e.g. 38400).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub baud: String,
    /// The frame format: kvh1750, dsp3000, or a SPEC.toml file.
    #[arg(long, value_name = "kvh1750|dsp3000|SPEC.toml")]
    pub frame: String,
    /// The decoded CSV, written as frames arrive (`-`: standard output).
    #[arg(short, long, value_name = "OUT.csv")]
    pub output: PathBuf,
    /// Write the counts as JSON here at the end.
    #[arg(long, value_name = "STATS.json")]
    pub stats: Option<PathBuf>,
    /// Write every byte read from the port here, in order, as it arrives.
    #[arg(long, value_name = "RAW.bin")]
    pub raw: Option<PathBuf>,
    /// Stop after S seconds (wall-clock time from the opening of the port).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// No status line and no summary on standard error.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The longest a read of the port waits for bytes.
pub const READ_TIMEOUT: Duration = Duration::from_millis(50);

/// How often the live outputs are flushed (and the status line redrawn)
/// while bytes come.
pub const FLUSH: Duration = Duration::from_millis(250);

/// The largest relative difference between the baud rate asked for and the
/// one the port reports (a UART tolerates a few percent).
pub const BAUD_TOLERANCE: f64 = 0.02;

/// Bytes per read of the port.
const PIECE: usize = 4096;

/// What the reading thread hands over.
enum Msg {
    /// The next bytes read, in order.
    Bytes(Vec<u8>),
    /// The port hung up (end of file, or the read error); the thread ends.
    HangUp(String),
}

/// The validated settings, before anything is opened.
struct Settings {
    baud: u32,
    duration: Option<Duration>,
}

impl Args {
    fn settings(&self) -> CliResult<Settings> {
        let b = self.baud.trim();
        let baud = match b.parse::<u32>() {
            Ok(n) if n > 0 => n,
            _ => {
                return Err(CliError::input(format!(
                "--baud: expected a positive integer (bits per second, e.g. 38400), found \"{}\"",
                fogkit::io::escape_input(&self.baud)
            )))
            }
        };
        let duration = self
            .duration
            .map(|d| {
                if !(d.is_finite() && d > 0.0) {
                    return Err(CliError::input(format!(
                        "--duration: expected a positive number of seconds, found {d}"
                    )));
                }
                Duration::try_from_secs_f64(d)
                    .map_err(|_| CliError::input(format!("--duration: {d} seconds is too long")))
            })
            .transpose()?;
        let mut seen: Vec<(&Path, &str)> = Vec::new();
        for (p, flag) in [
            (Some(self.output.as_path()), "-o"),
            (self.stats.as_deref(), "--stats"),
            (self.raw.as_deref(), "--raw"),
        ] {
            let Some(p) = p else { continue };
            if let Some((_, other)) = seen.iter().find(|(q, _)| *q == p) {
                return Err(CliError::input(format!(
                    "{}: given to both {other} and {flag}: give each output its own file",
                    p.display()
                )));
            }
            seen.push((p, flag));
        }
        Ok(Settings { baud, duration })
    }
}

/// Validate everything that can be without opening a file or the port
/// (for the argument fuzz harness).
pub(crate) fn check(args: &Args) -> CliResult {
    args.settings()?;
    frames::decoder(&args.frame).map_err(CliError::input)?;
    Ok(())
}

/// Open `path` as a serial port at `baud`, 8N1, no flow control.
fn open_port(path: &str, baud: u32) -> CliResult<TTYPort> {
    use std::os::unix::fs::FileTypeExt;
    let shown = fogkit::io::escape_input(path);
    let meta = std::fs::metadata(path).map_err(|e| {
        CliError::input(format!(
            "{shown}: cannot open serial port: {}",
            crate::output::io_message(&e)
        ))
    })?;
    let ft = meta.file_type();
    if !ft.is_char_device() {
        let what = if ft.is_dir() {
            "a directory"
        } else if ft.is_file() {
            "a regular file (to decode a capture, use fogkit decode)"
        } else if ft.is_fifo() {
            "a FIFO (to decode a stream, use fogkit decode -)"
        } else if ft.is_socket() {
            "a socket"
        } else {
            "not a device"
        };
        return Err(CliError::input(format!(
            "{shown}: not a serial port: {what}"
        )));
    }
    let port = serialport::new(path, baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(READ_TIMEOUT)
        .open_native()
        .map_err(|e| {
            let why = match e.kind() {
                // ENOTTY, as nix or libc word it
                _ if e.description.contains("Inappropriate ioctl")
                    || e.description.contains("Not a typewriter") =>
                {
                    "not a terminal device".to_string()
                }
                serialport::ErrorKind::NoDevice => {
                    format!("{} (in use by another program?)", e.description)
                }
                _ => e.description.clone(),
            };
            CliError::input(format!(
                "{shown}: cannot open serial port at {baud} baud: {why}"
            ))
        })?;
    if let Ok(actual) = port.baud_rate() {
        let off = (f64::from(actual) - f64::from(baud)).abs() / f64::from(baud);
        if off > BAUD_TOLERANCE {
            return Err(CliError::input(format!(
                "{shown}: the port refused --baud {baud}: it set {actual} baud"
            )));
        }
    }
    Ok(port)
}

/// The reading thread: read the port until a stop or a hang-up, handing
/// every piece over in order; at a stop, first read what the kernel holds.
fn pump(mut port: TTYPort, tx: &Sender<Msg>, stop: &Stop) {
    let mut buf = vec![0u8; PIECE];
    loop {
        if stop.is_set() {
            drain(&mut port, tx, &mut buf);
            return;
        }
        match port.read(&mut buf) {
            Ok(0) => {
                let _ = tx.send(Msg::HangUp("end of file".into()));
                return;
            }
            Ok(n) => {
                if tx.send(Msg::Bytes(buf[..n].to_vec())).is_err() {
                    return;
                }
            }
            Err(e) if is_wait(&e) => {}
            Err(e) => {
                let _ = tx.send(Msg::HangUp(e.to_string()));
                return;
            }
        }
    }
}

/// A read that found nothing yet (the timeout) or was interrupted.
fn is_wait(e: &std::io::Error) -> bool {
    use std::io::ErrorKind as K;
    matches!(e.kind(), K::TimedOut | K::WouldBlock | K::Interrupted)
}

/// At a stop: read the bytes the kernel holds for the port now (not what
/// arrives after), then end.
fn drain(port: &mut TTYPort, tx: &Sender<Msg>, buf: &mut [u8]) {
    let Ok(held) = port.bytes_to_read() else {
        return;
    };
    let mut left = held as usize;
    while left > 0 {
        let want = left.min(buf.len());
        match port.read(&mut buf[..want]) {
            Ok(0) => return,
            Ok(n) => {
                left -= n;
                if tx.send(Msg::Bytes(buf[..n].to_vec())).is_err() {
                    return;
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(_) => return,
        }
    }
}

/// Why the recording ended.
enum Ended {
    Stop,
    HangUp(String),
    OutputClosed,
}

/// The live outputs and the decoder, on the main thread.
struct Sink {
    decoder: Box<dyn FrameDecoder>,
    out: Output,
    out_closed: bool,
    raw: Option<Output>,
    rows: Vec<f64>,
    text: Vec<u8>,
    index: u64,
    dirty: bool,
}

impl Sink {
    /// Write `bytes` to `--raw`, decode them, write the whole rows.
    fn take(&mut self, bytes: &[u8]) -> CliResult {
        if let Some(r) = &mut self.raw {
            r.write_all(bytes)?;
        }
        self.rows.clear();
        self.decoder.push(bytes, &mut self.rows);
        self.dirty = true;
        self.write_rows()
    }

    /// The end: finish the decoder, write its last rows.
    fn finish(&mut self) -> CliResult {
        self.rows.clear();
        self.decoder.finish(&mut self.rows);
        self.write_rows()
    }

    fn write_rows(&mut self) -> CliResult {
        let nf = self.decoder.fields().len();
        if self.rows.is_empty() {
            return Ok(());
        }
        self.text.clear();
        for row in self.rows.chunks_exact(nf) {
            write_row(&mut self.text, self.index, row);
            self.index += 1;
        }
        self.write_out()
    }

    /// The rows' text to `-o`; a reader closing standard output ends the
    /// recording (the other outputs are still completed).
    fn write_out(&mut self) -> CliResult {
        if self.out_closed {
            return Ok(());
        }
        match self.out.write_all(&self.text) {
            Err(e) if e.code == 0 => {
                self.out_closed = true;
                Ok(())
            }
            r => r,
        }
    }

    fn flush(&mut self) -> CliResult {
        if !self.dirty {
            return Ok(());
        }
        self.dirty = false;
        if !self.out_closed {
            match self.out.flush() {
                Err(e) if e.code == 0 => self.out_closed = true,
                r => r?,
            }
        }
        if let Some(r) = &mut self.raw {
            r.flush()?;
        }
        Ok(())
    }
}

/// The status line's text.
fn status(s: &FrameStats, rate: f64) -> String {
    format!(
        "{} frames, {:.1} frames/s, {} bad checksums, {} resyncs, {} bytes skipped, {} bytes",
        s.frames, rate, s.bad_checksum, s.resyncs, s.bytes_skipped, s.bytes_in
    )
}

/// Run `fogkit record`.
pub fn run(args: Args) -> CliResult {
    let settings = args.settings()?;
    let decoder = frames::decoder(&args.frame).map_err(CliError::input)?;
    let format = decoder.name().to_string();
    let port_name = args.port.clone();
    let shown_port = fogkit::io::escape_input(&port_name);
    let port = open_port(&port_name, settings.baud)?;

    let mut out = Output::create_live(&args.output)?;
    let raw = args.raw.as_deref().map(Output::create_live).transpose()?;
    let stats_out = args.stats.as_deref().map(Output::create).transpose()?;
    out.write_all(csv_header(decoder.fields()).as_bytes())?;
    out.flush()?;

    let stop = cleanup::stop_on_signal(args.quiet).with_deadline(settings.duration);
    let started = Instant::now();
    let (tx, rx) = mpsc::channel::<Msg>();
    let st = stop.clone();
    std::thread::Builder::new()
        .name("fogkit-record".into())
        .spawn(move || pump(port, &tx, &st))
        .map_err(|e| CliError::input(format!("cannot start the reading thread: {e}")))?;

    let bar = crate::progress::status_line(args.quiet);
    let mut sink = Sink {
        decoder,
        out,
        out_closed: false,
        raw,
        rows: Vec::new(),
        text: Vec::new(),
        index: 0,
        dirty: false,
    };
    let ended = record_loop(&rx, &mut sink, &stop, &bar)?;
    sink.finish()?;
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    let stats = sink.decoder.stats().clone();

    let stopped_by = match &ended {
        Ended::HangUp(_) => "hang-up".to_string(),
        Ended::OutputClosed => "output closed".to_string(),
        Ended::Stop => match stop.signal() {
            Some(sig) => sig.to_string(),
            None => "--duration".to_string(),
        },
    };
    if let Ended::HangUp(why) = &ended {
        if !args.quiet {
            eprintln!(
                "note: fogkit record: {shown_port}: the port hung up ({why}): the recording ends there"
            );
        }
    }
    if stats.frames == 0 && stats.bytes_in > 0 {
        eprintln!(
            "warning: {shown_port}: no valid {format} frame in {} bytes ({}): check --baud and --frame",
            stats.bytes_in,
            stats.summary()
        );
    }

    let mut pending = Pending::default();
    if let Some(mut s) = stats_out {
        let mut j = stats_counts(&stats);
        j["port"] = json!(port_name);
        j["baud"] = json!(settings.baud);
        j["frame"] = json!(format);
        j["duration_s"] = json!(elapsed);
        j["stopped_by"] = json!(stopped_by);
        if let Ended::HangUp(why) = &ended {
            j["hang_up"] = json!(why);
        }
        let mut text = serde_json::to_string_pretty(&j).expect("stats serialise");
        text.push('\n');
        s.write_all(text.as_bytes())?;
        pending.finish(s)?;
    }
    if let Some(r) = sink.raw.take() {
        pending.finish(r)?;
    }
    pending.finish(sink.out)?;
    pending.commit()?;

    if !args.quiet {
        let o = args.output.to_string_lossy();
        let mut wrote = vec![if o == "-" {
            "standard output".to_string()
        } else {
            o.into_owned()
        }];
        for p in [&args.stats, &args.raw].into_iter().flatten() {
            wrote.push(p.to_string_lossy().into_owned());
        }
        eprintln!(
            "fogkit record: {shown_port} at {} baud: {format}: {} in {} bytes over {} s, until {stopped_by}; wrote {}",
            settings.baud,
            stats.summary(),
            stats.bytes_in,
            fogkit::io::sig(elapsed, 3),
            wrote.join(", ")
        );
    }
    Ok(())
}

/// Take the pieces as they come until the reading thread ends; flush and
/// redraw the status line every [`FLUSH`].
fn record_loop(
    rx: &Receiver<Msg>,
    sink: &mut Sink,
    stop: &Stop,
    bar: &indicatif::ProgressBar,
) -> CliResult<Ended> {
    let mut ended = Ended::Stop;
    let mut last_flush = Instant::now();
    // (time, frames) a second or two back, for the rate
    let mut window: std::collections::VecDeque<(Instant, u64)> = Default::default();
    loop {
        match rx.recv_timeout(FLUSH) {
            Ok(Msg::Bytes(b)) => sink.take(&b)?,
            Ok(Msg::HangUp(why)) => ended = Ended::HangUp(why),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        if sink.out_closed && !matches!(ended, Ended::OutputClosed) {
            ended = Ended::OutputClosed;
            stop.request();
        }
        let now = Instant::now();
        if now.duration_since(last_flush) >= FLUSH {
            last_flush = now;
            sink.flush()?;
            let frames = sink.decoder.stats().frames;
            window.push_back((now, frames));
            while window.len() > 2 && now.duration_since(window[0].0) > Duration::from_secs(2) {
                window.pop_front();
            }
            let (t0, f0) = window[0];
            let dt = now.duration_since(t0).as_secs_f64();
            let rate = if dt > 0.0 {
                (frames - f0) as f64 / dt
            } else {
                0.0
            };
            bar.set_message(status(sink.decoder.stats(), rate));
        }
    }
    Ok(ended)
}
