//! A pausable source ([`RecordingReader::set_pausable`]): whatever the
//! pieces the bytes arrive in and wherever the source pauses (inside a
//! line, inside a binary element, inside a CRLF), the samples, timestamps
//! and summary are those of reading the same bytes in one go; a partial
//! line is never delivered before its newline.

use fogkit::io::{BinaryFormat, Format, Missing, ReadOptions, RecordingReader};
use proptest::prelude::*;
use std::cell::Cell;
use std::io::{self, Read};
use std::rc::Rc;

/// Gives `data` in the pieces `cuts` says, answering `WouldBlock` before
/// each piece whose flag is set.
struct Pieces {
    data: Vec<u8>,
    pos: usize,
    cuts: Vec<(usize, bool)>,
    k: usize,
    blocked: bool,
    /// Pauses only once armed (construction never pauses).
    armed: Rc<Cell<bool>>,
}

impl Pieces {
    fn new(data: &[u8], cuts: Vec<(usize, bool)>) -> (Self, Rc<Cell<bool>>) {
        let armed = Rc::new(Cell::new(false));
        let p = Pieces {
            data: data.to_vec(),
            pos: 0,
            cuts,
            k: 0,
            blocked: false,
            armed: armed.clone(),
        };
        (p, armed)
    }
}

impl Read for Pieces {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.pos == self.data.len() {
            return Ok(0);
        }
        let (len, pause) = self.cuts[self.k % self.cuts.len()];
        if pause && !self.blocked && self.armed.get() {
            self.blocked = true;
            return Err(io::ErrorKind::WouldBlock.into());
        }
        self.blocked = false;
        self.k += 1;
        let n = len.max(1).min(buf.len()).min(self.data.len() - self.pos);
        buf[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

type Read3 = (Vec<f64>, Vec<f64>, fogkit::io::ReadSummary);

fn batch(data: &[u8], opts: &ReadOptions) -> Read3 {
    let mut r = RecordingReader::new(data, "x", opts).expect("opens");
    let rec = r.read_all().expect("reads");
    (rec.values, rec.times.unwrap_or_default(), rec.summary)
}

/// Read through pauses; also checks that no value is delivered before the
/// bytes of its line (element) have all arrived.
fn paused(data: &[u8], opts: &ReadOptions, cuts: Vec<(usize, bool)>, max: usize) -> Read3 {
    let (src, armed) = Pieces::new(data, cuts);
    let mut r = RecordingReader::new(src, "x", opts).expect("opens");
    r.set_pausable(true);
    armed.set(true);
    let (mut v, mut t) = (Vec::new(), Vec::new());
    let (mut all_v, mut all_t) = (Vec::new(), Vec::new());
    let mut pauses = 0;
    loop {
        let n = r.read_chunk(&mut v, &mut t, max).expect("reads");
        all_v.extend_from_slice(&v);
        all_t.extend_from_slice(&t);
        if n == 0 && !r.paused() {
            break;
        }
        pauses += r.paused() as usize;
        assert!(pauses < 1_000_000, "makes progress");
    }
    (all_v, all_t, r.summary().clone())
}

fn text(n: usize, crlf: bool, seed: u64) -> Vec<u8> {
    let mut s = String::from("# a comment\nt,rate\n");
    let mut x = seed | 1;
    for i in 0..n {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let v = (x % 20_001) as f64 / 7.0 - 1000.0;
        if i % 97 == 13 {
            s.push_str("# note\n");
        }
        let cell = if i % 41 == 5 {
            String::new()
        } else {
            format!("{v}")
        };
        s.push_str(&format!("{},{cell}", i as f64 * 0.01));
        s.push_str(if crlf { "\r\n" } else { "\n" });
    }
    s.into_bytes()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn text_through_pauses_is_batch(
        n in 1usize..3000,
        crlf in any::<bool>(),
        seed in any::<u64>(),
        cuts in prop::collection::vec((1usize..400, any::<bool>()), 1..20),
        max in 1usize..5000,
        missing in 0usize..2,
    ) {
        let opts = ReadOptions {
            missing: [Missing::Interpolate, Missing::Skip][missing],
            ..ReadOptions::default()
        };
        let data = text(n, crlf, seed);
        prop_assert_eq!(paused(&data, &opts, cuts, max), batch(&data, &opts));
    }

    #[test]
    fn binary_through_pauses_is_batch(
        n in 1usize..5000,
        cuts in prop::collection::vec((1usize..100, any::<bool>()), 1..20),
        max in 1usize..5000,
    ) {
        let opts = ReadOptions {
            format: Some(Format::Binary(BinaryFormat::F64Le)),
            ..ReadOptions::default()
        };
        let data: Vec<u8> = (0..n)
            .flat_map(|i| ((i as f64).sin() * 1e3).to_le_bytes())
            .collect();
        prop_assert_eq!(paused(&data, &opts, cuts, max), batch(&data, &opts));
    }
}

/// A line is delivered only once its newline has arrived.
#[test]
fn partial_line_waits_for_its_newline() {
    let (src, armed) = Pieces::new(
        b"rate\n1\n2\n34\n",
        vec![(7, false), (3, true), (100, true)],
    );
    let mut r = RecordingReader::new(src, "x", &ReadOptions::default()).unwrap();
    r.set_pausable(true);
    armed.set(true);
    let (mut v, mut t) = (Vec::new(), Vec::new());
    let mut got = Vec::new();
    // "rate\n1\n" then "2\n3": the "3" has no newline yet
    while got.len() < 2 {
        r.read_chunk(&mut v, &mut t, 10).unwrap();
        got.extend_from_slice(&v);
    }
    assert_eq!(got, [1.0, 2.0]);
    assert!(r.paused(), "paused with the partial line held");
    // then "4\n" and the end of input
    loop {
        let n = r.read_chunk(&mut v, &mut t, 10).unwrap();
        got.extend_from_slice(&v);
        if n == 0 && !r.paused() {
            break;
        }
    }
    assert_eq!(got, [1.0, 2.0, 34.0]);
}

/// Without `set_pausable`, `WouldBlock` stays an error (a non-blocking
/// standard input must not read as an early end).
#[test]
fn would_block_is_an_error_unless_pausable() {
    let (src, armed) = Pieces::new(b"rate\n1\n2\n", vec![(7, false), (3, true)]);
    armed.set(true);
    let mut r = RecordingReader::new(src, "x.csv", &ReadOptions::default()).unwrap();
    let e = r.read_all().unwrap_err().to_string();
    assert!(e.starts_with("x.csv:"), "{e}");
}
