//! `fogkit record` (issue 10) through a pseudo-terminal pair made here
//! (`serialport::TTYPort::pair`, no external program): the port is the
//! slave's path at 38400 baud, and a writer thread plays a capture into the
//! master. Checked: the CSV is `fogkit decode` of the same bytes row for
//! row, `--raw` holds every byte, STATS.json is exact; with 1 % of the
//! bytes corrupted every intact frame is recovered and no other; Ctrl-C,
//! `--duration` and a hang-up are normal ends; bad inputs fail with one
//! line, exit 2 and no output.
//!
//! A pseudo-terminal passes bytes as fast as they are written, whatever its
//! baud setting: the writer paces itself to 38400 baud 8N1 (3840 bytes/s)
//! where a test says so, else it writes as fast as the pty takes them.
//! No timing is asserted: waits have generous timeouts that only turn a
//! hang into a failure, and each stop comes after the bytes it must see
//! are in `--raw` (written by `record` as it reads them).

use super::common::*;
use fogkit::frames::kvh1750::{self, Kvh1750Frame};
use fogkit::frames::{self, FrameDecoder, FrameSpec, FrameStats};
use serialport::{SerialPort, TTYPort};
use std::fs;
use std::io::Write;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Generous bound on any wait (a hang fails the test instead of stalling).
const HANG: Duration = Duration::from_secs(120);

/// 38400 baud, 8N1: ten bits per byte.
const BYTES_PER_S_38400: f64 = 3840.0;

const SPEC: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/frames/fog38400.toml"
);

/// A pseudo-terminal pair: (master, slave, the slave's path). The test
/// keeps the slave open (so the pty lives until the test drops it) but
/// never reads it. Fails, never skips, if no pty can be made.
///
/// `TTYPort::pair` opens both without close-on-exec, so every process
/// spawned later (the `fogkit` under test among them) would inherit them
/// and hold the pty open: the master would never hang up. Both are
/// replaced at once by close-on-exec duplicates (`try_clone_native` uses
/// `F_DUPFD_CLOEXEC`). A process that another test spawns in the
/// microseconds between can still inherit the originals; it then only
/// delays a hang-up until it exits.
fn pty() -> (TTYPort, TTYPort, String) {
    let (master, slave) = TTYPort::pair().unwrap_or_else(|e| {
        panic!(
            "cannot create a pseudo-terminal pair (the fogkit record tests need /dev/ptmx \
             and devpts): {e}"
        )
    });
    let cloexec = |p: TTYPort| p.try_clone_native().expect("duplicate the pty descriptor");
    let (mut master, slave) = (cloexec(master), cloexec(slave));
    let name = slave
        .name()
        .expect("the slave pseudo-terminal has a path (TTYPort::name)");
    master
        .set_timeout(Duration::from_secs(2))
        .expect("master timeout");
    (master, slave, name)
}

fn spawn(dir: &Path, args: &[&str]) -> Child {
    Command::new(assert_cmd::cargo::cargo_bin("fogkit"))
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fogkit starts")
}

/// Wait for the child (killed after [`HANG`]); its exit code and stderr.
fn finish(mut c: Child) -> (Option<i32>, String) {
    let t0 = Instant::now();
    loop {
        if c.try_wait().expect("wait").is_some() {
            break;
        }
        if t0.elapsed() > HANG {
            let _ = c.kill();
            panic!("fogkit record did not end");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = c.wait_with_output().expect("output");
    (
        out.status.code(),
        String::from_utf8(out.stderr).expect("UTF-8"),
    )
}

fn signal_to(c: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &c.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(ok.success());
}

/// Wait until `cond` holds (failing after [`HANG`]; a child that exits
/// first fails at once, with its stderr).
fn wait_for(what: &str, child: &mut Child, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        if let Some(st) = child.try_wait().expect("wait") {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut e, &mut err);
            }
            panic!("fogkit record ended ({st}) while waiting for {what}: {err}");
        }
        assert!(t0.elapsed() < HANG, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn file_len(p: &Path) -> u64 {
    fs::metadata(p).map(|m| m.len()).unwrap_or(0)
}

fn data_rows(path: &Path) -> usize {
    fs::read(path)
        .map(|b| b.iter().filter(|&&c| c == b'\n').count().saturating_sub(1))
        .unwrap_or(0)
}

/// Irregular piece sizes (1 to ~200 bytes), deterministic.
fn pieces(len: usize, seed: u64) -> Vec<usize> {
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    let mut at = 0;
    while at < len {
        let x = rng.next_u64();
        let k = match x % 3 {
            0 => 1 + (x >> 8) as usize % 7,
            1 => 1 + (x >> 8) as usize % 50,
            _ => 1 + (x >> 8) as usize % 200,
        };
        let k = k.min(len - at);
        out.push(k);
        at += k;
    }
    out
}

/// How the writer plays a capture.
#[derive(Clone, Copy)]
enum Pace {
    /// 3840 bytes/s (38400 baud 8N1), in irregular pieces.
    Baud38400,
    /// As fast as the pty takes them, in irregular pieces.
    Fast,
}

/// Play `data` into the master on a thread, in irregular pieces; stops
/// early when `halt` is set. The thread gives the master back (so the test
/// decides when the pty hangs up).
fn play(
    mut master: TTYPort,
    data: Vec<u8>,
    pace: Pace,
    seed: u64,
    halt: Arc<AtomicBool>,
) -> std::thread::JoinHandle<TTYPort> {
    std::thread::spawn(move || {
        let t0 = Instant::now();
        let mut at = 0;
        for k in pieces(data.len(), seed) {
            if halt.load(Ordering::SeqCst) {
                break;
            }
            if let Pace::Baud38400 = pace {
                let due = t0 + Duration::from_secs_f64(at as f64 / BYTES_PER_S_38400);
                if let Some(w) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(w);
                }
            }
            let mut piece = &data[at..at + k];
            while !piece.is_empty() {
                match master.write(piece) {
                    Ok(n) => piece = &piece[n..],
                    Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {
                        if halt.load(Ordering::SeqCst) {
                            return master;
                        }
                    }
                    Err(e) => panic!("writing the pty master: {e}"),
                }
            }
            at += k;
        }
        let _ = master.flush();
        master
    })
}

/// Start `fogkit record` on `port` at 38400 baud with `extra` flags, and
/// wait until it has opened the port (its CSV header is there).
fn start(dir: &Path, port: &str, frame: &str, extra: &[&str]) -> Child {
    let mut args = vec![
        "record", "--port", port, "--baud", "38400", "--frame", frame, "-o", "out.csv",
    ];
    args.extend_from_slice(extra);
    let mut c = spawn(dir, &args);
    let out = dir.join("out.csv");
    wait_for("the CSV header", &mut c, || {
        fs::read(&out).is_ok_and(|b| b.contains(&b'\n'))
    });
    c
}

/// The library's decode of `bytes`: rows (row-major) and counts.
fn lib_decode(frame: &str, bytes: &[u8]) -> (Vec<f64>, FrameStats, usize) {
    let mut d = frames::decoder(frame).unwrap();
    let mut rows = Vec::new();
    d.push(bytes, &mut rows);
    d.finish(&mut rows);
    let nf = d.fields().len();
    (rows, d.stats().clone(), nf)
}

/// STATS.json's counts against the library's.
fn check_stats(j: &serde_json::Value, s: &FrameStats) {
    for (k, v) in [
        ("frames", s.frames),
        ("bad_checksum", s.bad_checksum),
        ("resyncs", s.resyncs),
        ("bytes_skipped", s.bytes_skipped),
        ("counter_gaps", s.counter_gaps),
        ("truncated_tail", s.truncated_tail),
        ("malformed_lines", s.malformed_lines),
        ("bytes", s.bytes_in),
    ] {
        assert_eq!(j[k].as_u64(), Some(v), "STATS.json {k}: {j}");
    }
}

/// The CSV's values against the library's rows, bit for bit.
fn check_rows(csv: &Csv, rows: &[f64], nf: usize) {
    assert_eq!(csv.rows.len() * nf, rows.len(), "rows in the CSV");
    for (i, (row, want)) in csv.rows.iter().zip(rows.chunks_exact(nf)).enumerate() {
        assert_eq!(row[0], i.to_string());
        for (cell, v) in row[1..].iter().zip(want) {
            let got: f64 = cell.parse().expect("a number");
            assert_eq!(got.to_bits(), v.to_bits(), "row {i}: {cell} for {v:?}");
        }
    }
}

/// `fogkit decode raw.bin` gives out.csv byte for byte, and its STATS.json
/// the same counts as record's.
fn check_against_decode(dir: &Path, frame: &str) -> serde_json::Value {
    ok(
        dir,
        &[
            "decode",
            "raw.bin",
            "--frame",
            frame,
            "-o",
            "decoded.csv",
            "--stats",
            "decoded.json",
            "-q",
        ],
    );
    assert!(
        fs::read(dir.join("out.csv")).unwrap() == fs::read(dir.join("decoded.csv")).unwrap(),
        "record's CSV differs from fogkit decode of its --raw"
    );
    let rec = json(&dir.join("stats.json"));
    let dec = json(&dir.join("decoded.json"));
    for k in [
        "frames",
        "bad_checksum",
        "resyncs",
        "bytes_skipped",
        "counter_gaps",
        "truncated_tail",
        "malformed_lines",
        "bytes",
    ] {
        assert_eq!(rec[k], dec[k], "STATS.json {k}: record {rec}, decode {dec}");
    }
    rec
}

/// `n` kvh1750 frames, sequence counting from `seq0`.
fn kvh_frames(n: usize, seed: u64, seq0: usize) -> Vec<Kvh1750Frame> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|i| Kvh1750Frame {
            gyro: [
                (rng.normal() * 1e-4) as f32,
                (rng.normal() * 1e-4) as f32,
                (1e-3 + rng.normal() * 1e-5) as f32,
            ],
            accel: [0.01, -0.02, -9.81 + (rng.normal() * 1e-3) as f32],
            status: if i % 97 == 5 { 0x70 } else { 0x77 },
            sequence: ((seq0 + i) % 128) as u8,
            temp: 20 + (i / 100) as i16,
        })
        .collect()
}

fn kvh_capture(f: &[Kvh1750Frame]) -> Vec<u8> {
    f.iter().flat_map(kvh1750::encode).collect()
}

const KVH_STATS: &[&str] = &["--stats", "stats.json", "--raw", "raw.bin"];

#[test]
fn clean_capture_in_pieces_then_ctrl_c() {
    let d = tmp();
    let (master, slave, port) = pty();
    let f = kvh_frames(300, 1, 0);
    let mut cap = kvh_capture(&f);
    let half = 150 * kvh1750::FRAME_LEN + 11; // the second half starts mid-frame
    cap.extend_from_slice(&kvh1750::encode(&kvh_frames(1, 9, 300)[0])[..17]); // a truncated tail
    let mut c = start(d.path(), &port, "kvh1750", KVH_STATS);
    let halt = Arc::new(AtomicBool::new(false));
    // the first half, paced at 38400 baud; its rows are in the CSV (flushed
    // live) while the writer pauses
    let master = play(
        master,
        cap[..half].to_vec(),
        Pace::Baud38400,
        2,
        halt.clone(),
    )
    .join()
    .unwrap();
    let out = d.path().join("out.csv");
    wait_for("150 rows in the CSV while the line is idle", &mut c, || {
        data_rows(&out) >= 150
    });
    assert_eq!(data_rows(&out), 150, "no row for a frame not yet complete");
    let master = play(master, cap[half..].to_vec(), Pace::Baud38400, 3, halt)
        .join()
        .unwrap();
    let raw = d.path().join("raw.bin");
    wait_for("every byte in --raw", &mut c, || {
        file_len(&raw) == cap.len() as u64
    });
    signal_to(&c, "-INT");
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert!(err.contains("until SIGINT"), "summary: {err}");
    assert_eq!(fs::read(&raw).unwrap(), cap, "--raw is every byte written");
    let s = check_against_decode(d.path(), "kvh1750");
    let want = serde_json::json!({
        "frames": 300, "bad_checksum": 0, "resyncs": 0, "bytes_skipped": 17,
        "counter_gaps": 0, "truncated_tail": 1, "malformed_lines": 0,
        "bytes": cap.len(),
    });
    for (k, v) in want.as_object().unwrap() {
        assert_eq!(&s[k], v, "STATS.json {k}: {s}");
    }
    assert_eq!(s["port"], port.as_str());
    assert_eq!(s["baud"], 38400);
    assert_eq!(s["frame"], "kvh1750");
    assert_eq!(s["stopped_by"], "SIGINT");
    assert!(s["duration_s"].as_f64().unwrap() > 0.0, "{s}");
    let values: Vec<f64> = f.iter().flat_map(|x| x.values()).collect();
    check_rows(&Csv::read(&out), &values, 9);
    drop((master, slave));
}

#[test]
fn ctrl_c_while_bytes_flow_loses_no_frame_read() {
    let d = tmp();
    let (master, slave, port) = pty();
    let f = kvh_frames(2000, 4, 0);
    let cap = kvh_capture(&f);
    let mut c = start(d.path(), &port, "kvh1750", KVH_STATS);
    let halt = Arc::new(AtomicBool::new(false));
    let writer = play(master, cap.clone(), Pace::Baud38400, 5, halt.clone());
    let out = d.path().join("out.csv");
    wait_for("rows arriving", &mut c, || data_rows(&out) >= 60);
    // stopped in the middle of the stream (most likely inside a frame)
    signal_to(&c, "-INT");
    let (code, err) = finish(c);
    halt.store(true, Ordering::SeqCst);
    let master = writer.join().unwrap();
    assert_eq!(code, Some(0), "stderr: {err}");
    let raw = fs::read(d.path().join("raw.bin")).unwrap();
    assert!(
        raw.len() < cap.len(),
        "stopped before the end of the capture"
    );
    assert_eq!(
        raw[..],
        cap[..raw.len()],
        "--raw is what was sent, in order"
    );
    // every frame whose bytes were read is in the CSV
    let s = check_against_decode(d.path(), "kvh1750");
    let whole = raw.len() / kvh1750::FRAME_LEN;
    assert_eq!(s["frames"].as_u64(), Some(whole as u64), "{s}");
    let tail = raw.len() % kvh1750::FRAME_LEN;
    assert_eq!(s["truncated_tail"].as_u64(), Some(u64::from(tail > 0)));
    let values: Vec<f64> = f[..whole].iter().flat_map(|x| x.values()).collect();
    check_rows(&Csv::read(&out), &values, 9);
    drop((master, slave));
}

/// What was done to a capture: the corrupted bytes, and for each original
/// frame whether its bytes are intact.
struct Corrupted {
    bytes: Vec<u8>,
    intact: Vec<bool>,
    flips: usize,
    drops: usize,
    inserts: usize,
}

/// Corrupt 1 % of the bytes (deterministic): each byte with probability
/// 1/100 is bit-flipped, dropped, or has a random byte inserted before it
/// (one third each). A frame is intact when none of its bytes is flipped
/// or dropped and nothing is inserted between its bytes.
fn corrupt(clean: &[u8], frame_len: usize, seed: u64) -> Corrupted {
    let mut rng = Rng::new(seed);
    let mut c = Corrupted {
        bytes: Vec::with_capacity(clean.len() + clean.len() / 50),
        intact: vec![true; clean.len().div_ceil(frame_len)],
        flips: 0,
        drops: 0,
        inserts: 0,
    };
    for (p, &b) in clean.iter().enumerate() {
        let fr = p / frame_len;
        if !rng.next_u64().is_multiple_of(100) {
            c.bytes.push(b);
            continue;
        }
        let r = rng.next_u64();
        match r % 3 {
            0 => {
                c.bytes.push(b ^ (1 << ((r >> 8) % 8)));
                c.intact[fr] = false;
                c.flips += 1;
            }
            1 => {
                c.intact[fr] = false;
                c.drops += 1;
            }
            _ => {
                c.bytes.push((r >> 16) as u8);
                c.bytes.push(b);
                if p % frame_len != 0 {
                    c.intact[fr] = false;
                }
                c.inserts += 1;
            }
        }
    }
    c
}

/// The target of issue 10: through the pty at 38400 baud (paced) with 1 %
/// of the bytes corrupted, every intact frame is recovered and no other,
/// the counts are those of the library's decode of the same bytes, and no
/// frame is lost at Ctrl-C (sent once the last byte is in --raw).
#[test]
fn one_percent_corrupted_at_38400_every_intact_frame_recovered() {
    let d = tmp();
    let (master, slave, port) = pty();
    let n = 1000;
    let f = kvh_frames(n, 11, 0);
    let clean = kvh_capture(&f);
    let c = corrupt(&clean, kvh1750::FRAME_LEN, 12);
    let intact: Vec<Kvh1750Frame> = f
        .iter()
        .zip(&c.intact)
        .filter(|(_, &ok)| ok)
        .map(|(x, _)| *x)
        .collect();
    let events = c.flips + c.drops + c.inserts;
    assert!(
        (250..=450).contains(&events),
        "about 1 % of {} bytes corrupted: {events}",
        clean.len()
    );
    // the library, on the same bytes: exactly the intact frames
    let (lib_rows, lib_stats, nf) = lib_decode("kvh1750", &c.bytes);
    let want: Vec<f64> = intact.iter().flat_map(|x| x.values()).collect();
    assert!(
        lib_rows == want,
        "the library decodes exactly the intact frames"
    );

    let mut child = start(d.path(), &port, "kvh1750", KVH_STATS);
    let halt = Arc::new(AtomicBool::new(false));
    let t0 = Instant::now();
    let master = play(master, c.bytes.clone(), Pace::Baud38400, 13, halt)
        .join()
        .unwrap();
    let played_s = t0.elapsed().as_secs_f64();
    let raw = d.path().join("raw.bin");
    wait_for("every byte in --raw", &mut child, || {
        file_len(&raw) == c.bytes.len() as u64
    });
    signal_to(&child, "-INT");
    let (code, err) = finish(child);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert_eq!(fs::read(&raw).unwrap(), c.bytes, "--raw is every byte");
    let csv = Csv::read(&d.path().join("out.csv"));
    // every row is an intact frame (so none with a bad checksum), every
    // intact frame is a row, in order
    check_rows(&csv, &want, nf);
    let s = json(&d.path().join("stats.json"));
    check_stats(&s, &lib_stats);
    assert_eq!(s["stopped_by"], "SIGINT");
    check_against_decode(d.path(), "kvh1750");
    eprintln!(
        "record at 38400 baud (paced, {played_s:.1} s): {n} frames ({} bytes) played, \
         {events} bytes corrupted ({} bit flips, {} dropped, {} inserted) → {} bytes sent, \
         {} frames intact, {} recovered; STATS {}",
        clean.len(),
        c.flips,
        c.drops,
        c.inserts,
        c.bytes.len(),
        intact.len(),
        csv.rows.len(),
        serde_json::to_string(&s).unwrap()
    );
    drop((master, slave));
}

#[test]
fn duration_ends_it() {
    let d = tmp();
    let (master, slave, port) = pty();
    let mut text = String::new();
    for i in 0..200 {
        text.push_str(&format!("{} {}\r\n", num(i as f64 * 0.25 - 7.0), i % 2));
    }
    let mut c = spawn(
        d.path(),
        &[
            "record",
            "--port",
            &port,
            "--baud",
            "38400",
            "--frame",
            "dsp3000",
            "-o",
            "out.csv",
            "--stats",
            "stats.json",
            "--raw",
            "raw.bin",
            "--duration",
            "2",
        ],
    );
    let out = d.path().join("out.csv");
    wait_for("the CSV header", &mut c, || file_len(&out) > 0);
    let halt = Arc::new(AtomicBool::new(false));
    let master = play(master, text.into_bytes(), Pace::Fast, 21, halt)
        .join()
        .unwrap();
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    let s = check_against_decode(d.path(), "dsp3000");
    assert_eq!(s["stopped_by"], "--duration");
    let raw = fs::read(d.path().join("raw.bin")).unwrap();
    let (rows, stats, nf) = lib_decode("dsp3000", &raw);
    check_stats(&s, &stats);
    check_rows(&Csv::read(&out), &rows, nf);
    drop((master, slave));
}

#[test]
fn hang_up_ends_it() {
    let d = tmp();
    let (master, slave, port) = pty();
    let f = kvh_frames(200, 31, 100);
    let mut cap = b"\x55\xFE\x81".to_vec();
    cap.extend(kvh_capture(&f));
    let mut c = start(d.path(), &port, "kvh1750", KVH_STATS);
    let halt = Arc::new(AtomicBool::new(false));
    let master = play(master, cap.clone(), Pace::Fast, 32, halt)
        .join()
        .unwrap();
    let raw = d.path().join("raw.bin");
    wait_for("every byte in --raw", &mut c, || {
        file_len(&raw) == cap.len() as u64
    });
    // the writer's side closes: the pty hangs up
    drop((master, slave));
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert!(err.contains("hung up"), "{err}");
    let s = check_against_decode(d.path(), "kvh1750");
    assert_eq!(s["stopped_by"], "hang-up");
    assert!(s["hang_up"].is_string(), "{s}");
    assert_eq!(s["frames"], 200);
    assert_eq!(s["resyncs"], 1);
    assert_eq!(s["bytes_skipped"], 3);
    let values: Vec<f64> = f.iter().flat_map(|x| x.values()).collect();
    check_rows(&Csv::read(&d.path().join("out.csv")), &values, 9);
}

#[test]
fn dsp3000_capture() {
    let d = tmp();
    let (master, slave, port) = pty();
    let mut text = String::new();
    for i in 0..400 {
        match i {
            57 => text.push_str("noise ** 1\r\n"),
            58 => text.push_str("1e999 1\r\n"),
            _ => text.push_str(&format!(
                "{} {}\r\n",
                num((i as f64 * 0.37).sin() * 3.0),
                u8::from(i % 50 != 3)
            )),
        }
    }
    text.push_str("0.125"); // cut short
    let cap = text.into_bytes();
    let mut c = start(d.path(), &port, "dsp3000", KVH_STATS);
    let halt = Arc::new(AtomicBool::new(false));
    let master = play(master, cap.clone(), Pace::Fast, 41, halt)
        .join()
        .unwrap();
    let raw = d.path().join("raw.bin");
    wait_for("every byte in --raw", &mut c, || {
        file_len(&raw) == cap.len() as u64
    });
    signal_to(&c, "-INT");
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    assert_eq!(fs::read(&raw).unwrap(), cap);
    let s = check_against_decode(d.path(), "dsp3000");
    let (rows, stats, nf) = lib_decode("dsp3000", &cap);
    assert_eq!(
        (stats.frames, stats.malformed_lines, stats.truncated_tail),
        (398, 2, 1)
    );
    check_stats(&s, &stats);
    let csv = Csv::read(&d.path().join("out.csv"));
    assert_eq!(csv.header.join(","), "index,rate,status");
    check_rows(&csv, &rows, nf);
    drop((master, slave));
}

#[test]
fn toml_spec_capture() {
    let d = tmp();
    let (master, slave, port) = pty();
    let spec = FrameSpec::parse(&fs::read_to_string(SPEC).unwrap(), SPEC).unwrap();
    let mut cap = Vec::new();
    let mut want = Vec::new();
    for i in 0..600u32 {
        if i == 300 {
            continue; // a lost frame: a counter gap
        }
        let v = [
            f64::from(i as i32 - 250) * 1e-6 * 37.0,
            25.0 + f64::from(i % 7) * 0.01,
            f64::from(i % 256),
        ];
        let b = spec.encode(&v);
        if i == 100 {
            let mut bad = b.clone();
            bad[4] ^= 0x10; // a bad checksum
            cap.extend_from_slice(&bad);
            continue;
        }
        cap.extend_from_slice(&b);
        // the decoded values (scaled raw integers), as the library gives them
        let mut dec = spec.decoder();
        let mut row = Vec::new();
        dec.push(&b, &mut row);
        assert_eq!(row.len(), 3);
        want.extend(row);
    }
    let mut c = start(d.path(), &port, SPEC, KVH_STATS);
    let halt = Arc::new(AtomicBool::new(false));
    let master = play(master, cap.clone(), Pace::Baud38400, 51, halt)
        .join()
        .unwrap();
    let raw = d.path().join("raw.bin");
    wait_for("every byte in --raw", &mut c, || {
        file_len(&raw) == cap.len() as u64
    });
    signal_to(&c, "-TERM");
    let (code, err) = finish(c);
    assert_eq!(code, Some(0), "stderr: {err}");
    let s = check_against_decode(d.path(), SPEC);
    assert_eq!(s["stopped_by"], "SIGTERM");
    assert_eq!(s["frame"], "fog38400");
    let (rows, stats, _) = lib_decode(SPEC, &cap);
    assert_eq!(rows, want);
    assert_eq!((stats.frames, stats.bad_checksum), (598, 1));
    assert_eq!(stats.counter_gaps, 2); // after the bad frame, after the lost one
    check_stats(&s, &stats);
    let csv = Csv::read(&d.path().join("out.csv"));
    assert_eq!(csv.header.join(","), "index,rate,temp,counter");
    check_rows(&csv, &want, 3);
    drop((master, slave));
}

#[test]
fn bad_inputs_one_line_exit_2_no_output() {
    let d = tmp();
    let (_master, _slave, port) = pty();
    write(d.path(), "cap.bin", [0u8; 64]);
    write(
        d.path(),
        "bad.toml",
        "name = \"x\"\nlength = 4\nheader = [0xAA\n",
    );
    let args = |port: &str, baud: &str, frame: &str| -> Vec<String> {
        [
            "record",
            "--port",
            port,
            "--baud",
            baud,
            "--frame",
            frame,
            "-o",
            "out.csv",
            "--stats",
            "stats.json",
            "--raw",
            "raw.bin",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            args("no-such-port", "38400", "kvh1750"),
            vec!["no-such-port: cannot open serial port", "No such file"],
        ),
        (
            args("/dev/ttyNOPE99", "38400", "kvh1750"),
            vec!["/dev/ttyNOPE99: cannot open serial port"],
        ),
        (
            args("cap.bin", "38400", "kvh1750"),
            vec!["cap.bin: not a serial port: a regular file"],
        ),
        (
            args(".", "38400", "kvh1750"),
            vec!["not a serial port: a directory"],
        ),
        (
            args("/dev/null", "38400", "kvh1750"),
            vec![
                "/dev/null: cannot open serial port",
                "not a terminal device",
            ],
        ),
        (args(&port, "abc", "kvh1750"), vec!["--baud", "\"abc\""]),
        (
            args(&port, "0", "kvh1750"),
            vec!["--baud", "positive integer"],
        ),
        (args(&port, "-9600", "kvh1750"), vec!["--baud"]),
        (args(&port, "38400.5", "kvh1750"), vec!["--baud"]),
        (args(&port, "99999999999", "kvh1750"), vec!["--baud"]),
        (
            args(&port, "38400", "kvh9999"),
            vec!["unknown frame format 'kvh9999'"],
        ),
        (args(&port, "38400", "bad.toml"), vec!["bad.toml:"]),
        (args(&port, "38400", "missing.toml"), vec!["missing.toml"]),
    ];
    for (a, needles) in &cases {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        bad(d.path(), &a, needles);
    }
    for dur in ["0", "-1", "nan"] {
        let mut a = args(&port, "38400", "kvh1750");
        a.extend(["--duration".to_string(), dur.to_string()]);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        bad(d.path(), &a, &["--duration"]);
    }
    // the same file for two outputs
    bad(
        d.path(),
        &[
            "record", "--port", &port, "--baud", "38400", "--frame", "kvh1750", "-o", "x.csv",
            "--raw", "x.csv",
        ],
        &["x.csv: given to both -o and --raw"],
    );
}

#[test]
fn help_has_an_example() {
    let d = tmp();
    let r = ok(d.path(), &["record", "--help"]);
    let text = r.stdout_str();
    let after = text.split("Examples:").nth(1).expect("Examples:");
    assert!(
        after
            .lines()
            .any(|l| l.trim_start().starts_with("fogkit record --port")),
        "{text}"
    );
}
