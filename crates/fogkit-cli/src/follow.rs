//! Following an input like `tail -f` (`compensate --follow`): its bytes
//! are read on a thread of their own ([`Feed::spawn`]) and handed over a
//! bounded channel, so the command never blocks on the input for longer
//! than it chooses, and a stop ([`Stop`], set by Ctrl-C, SIGTERM or
//! `--duration`) is seen within [`WAKE`] even while the input is silent.
//!
//! * A regular file (named, or standard input redirected from one) is read
//!   from its beginning (like `tail -f -n +1`); at its end the thread polls
//!   every [`POLL`] for more. On a stop it reads on to the size the file
//!   had at that moment, then the input ends: the output is then the batch
//!   output of the file as it was when the stop came. A file that shrinks
//!   under the reader (truncated, rewritten) is an error.
//! * A pipe, FIFO, terminal or socket ends when its writer closes it, or at
//!   a stop (at once: what its writer sends after that is not read).
//! * At a stop, a row torn by it (a last line without its newline, part of
//!   a binary element) is dropped and counted ([`FollowRead`]).
//!
//! [`FollowRead`] turns a feed into the `Read` a
//! [`RecordingReader`](fogkit::io::RecordingReader) reads, pausing it
//! (`WouldBlock`, see
//! [`set_pausable`](fogkit::io::RecordingReader::set_pausable)) whenever
//! no bytes are waiting, so every complete row reaches the command at once.

use crate::cleanup::Stop;
use std::fs::File;
use std::io::{self, Read, Seek};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender};
use std::sync::Arc;
use std::time::Duration;

/// How often the end of a followed file is polled for more bytes.
pub const POLL: Duration = Duration::from_millis(50);

/// The longest a wait for bytes goes without looking at the stop request.
pub const WAKE: Duration = Duration::from_millis(20);

/// Bytes per read of the input.
const PIECE: usize = 1 << 16;

/// Pieces the reading thread may hold ready (1 MiB).
const AHEAD: usize = 16;

/// What the input is, for how its end is treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A regular file: its end is a pause; followed until a stop.
    File,
    /// A pipe, FIFO, terminal, socket or device: its end is the end.
    Stream,
}

/// What [`Feed::recv`] found.
#[derive(Debug)]
pub enum Piece {
    /// The next bytes of the input, in order (never empty).
    Bytes(Vec<u8>),
    /// Nothing within the wait: more may come.
    Idle,
    /// The input ended (its writer closed it, or the stop was honoured).
    End,
}

/// The bytes of an input, read on their own thread.
pub struct Feed {
    rx: Receiver<io::Result<Vec<u8>>>,
    kind: Kind,
    stop: Stop,
}

impl Feed {
    /// Read `file` on a new thread: as a followed file when it is a
    /// regular file (from its current offset), else as a stream. `stop`
    /// ends it as the module doc says.
    pub fn spawn(file: File, stop: &Stop) -> io::Result<Feed> {
        let kind = if file.metadata()?.is_file() {
            Kind::File
        } else {
            Kind::Stream
        };
        let (tx, rx) = mpsc::sync_channel(AHEAD);
        let st = stop.clone();
        std::thread::Builder::new()
            .name("fogkit-follow".into())
            .spawn(move || match kind {
                Kind::File => pump_file(file, &tx, &st),
                Kind::Stream => pump_stream(file, &tx),
            })?;
        Ok(Feed {
            rx,
            kind,
            stop: stop.clone(),
        })
    }

    /// The next bytes, waiting at most `timeout` for them. A stream ends
    /// at a stop; a file goes on to its size at the stop. Errors are the
    /// input's read errors (and a followed file's truncation), final.
    pub fn recv(&self, timeout: Duration) -> io::Result<Piece> {
        if self.kind == Kind::Stream && self.stop.is_set() {
            return Ok(Piece::End);
        }
        match self.rx.recv_timeout(timeout) {
            Ok(Ok(b)) => Ok(Piece::Bytes(b)),
            Ok(Err(e)) => Err(e),
            Err(RecvTimeoutError::Timeout) => Ok(Piece::Idle),
            Err(RecvTimeoutError::Disconnected) => Ok(Piece::End),
        }
    }
}

/// A regular file: read to its end, poll for more; on a stop, read to the
/// size it has then and end.
fn pump_file(mut file: File, tx: &SyncSender<io::Result<Vec<u8>>>, stop: &Stop) {
    let start = file.stream_position().unwrap_or(0);
    let mut offset = start;
    let mut limit: Option<u64> = None;
    let size = |f: &File| f.metadata().map(|m| m.len());
    loop {
        if limit.is_none() && stop.is_set() {
            match size(&file) {
                Ok(s) => limit = Some(s.max(offset)),
                Err(e) => {
                    let _ = tx.send(Err(e));
                    return;
                }
            }
        }
        let want = match limit {
            Some(l) if offset >= l => return,
            Some(l) => (l - offset).min(PIECE as u64) as usize,
            None => PIECE,
        };
        let mut buf = vec![0u8; want];
        match file.read(&mut buf) {
            Ok(0) => {
                match size(&file) {
                    Ok(s) if s < offset => {
                        let _ = tx.send(Err(io::Error::other(format!(
                            "the file was truncated while being followed: {s} bytes now, {} already read",
                            offset - start
                        ))));
                        return;
                    }
                    Ok(_) => {}
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        return;
                    }
                }
                if limit.is_some() {
                    // shorter than it was at the stop: what there is
                    return;
                }
                stop.sleep(POLL);
            }
            Ok(n) => {
                buf.truncate(n);
                offset += n as u64;
                if tx.send(Ok(buf)).is_err() {
                    // the command stopped reading
                    return;
                }
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => {
                let _ = tx.send(Err(e));
                return;
            }
        }
    }
}

/// A stream: read until its writer closes it (the channel then closes).
fn pump_stream<R: Read>(mut src: R, tx: &SyncSender<io::Result<Vec<u8>>>) {
    loop {
        let mut buf = vec![0u8; PIECE];
        match src.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => {
                buf.truncate(n);
                if tx.send(Ok(buf)).is_err() {
                    return;
                }
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => {
                let _ = tx.send(Err(e));
                return;
            }
        }
    }
}

/// Where a followed input may be cut: after a newline (text), or after a
/// whole element of this many bytes (binary).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cut {
    /// Text: whole lines.
    Line,
    /// Binary: whole elements of this size.
    Element(usize),
}

/// A [`Feed`] as a `Read`: when no bytes are waiting it answers
/// `WouldBlock` once — once [`FollowRead::pause_switch`] is on — so that a
/// pausable reader delivers the rows it has, and blocks on the next call
/// until bytes arrive or the input ends. `Ok(0)` only at the end.
///
/// Only whole lines (whole elements) are handed on: the bytes after the
/// last cut wait for the rest. When a pipe's writer closes it they are
/// handed on (the last line may lack its newline, as in any file); at a
/// stop they are dropped — a row torn by the timing of Ctrl-C is not data
/// — and counted ([`FollowRead::dropped`]).
pub struct FollowRead {
    feed: Feed,
    cut: Cut,
    cur: Vec<u8>,
    pos: usize,
    /// Received bytes after the last cut.
    held: Vec<u8>,
    pausable: Arc<AtomicBool>,
    paused: bool,
    ended: bool,
    dropped: Arc<std::sync::atomic::AtomicU64>,
}

impl FollowRead {
    /// Read `feed`, cutting it as `cut` says; blocking (never pausing)
    /// until the switch is set.
    pub fn new(feed: Feed, cut: Cut) -> Self {
        FollowRead {
            feed,
            cut,
            cur: Vec::new(),
            pos: 0,
            held: Vec::new(),
            pausable: Arc::default(),
            paused: false,
            ended: false,
            dropped: Arc::default(),
        }
    }

    /// The count of bytes dropped at a stop (an incomplete last line or
    /// element), readable once the input has ended.
    pub fn dropped(&self) -> Arc<std::sync::atomic::AtomicU64> {
        self.dropped.clone()
    }

    /// Take the bytes of `b` up to its last cut (after those held before)
    /// as the next to hand on; hold the rest. What is held never holds a
    /// whole line (element).
    fn take(&mut self, mut b: Vec<u8>) {
        let cut = match self.cut {
            Cut::Line => b.iter().rposition(|&c| c == b'\n').map(|k| k + 1),
            Cut::Element(es) => {
                let whole = (self.held.len() + b.len()) / es.max(1) * es.max(1);
                (whole > self.held.len()).then(|| whole - self.held.len())
            }
        };
        let Some(k) = cut else {
            self.held.extend_from_slice(&b);
            return;
        };
        let rest = b.split_off(k);
        if self.held.is_empty() {
            self.cur = b;
        } else {
            let mut c = std::mem::take(&mut self.held);
            c.extend_from_slice(&b);
            self.cur = c;
        }
        self.pos = 0;
        self.held = rest;
    }

    /// The input ended: hand on what is held (`natural`: its writer closed
    /// it) or drop it (a stop).
    fn end(&mut self, natural: bool) {
        self.ended = true;
        let held = std::mem::take(&mut self.held);
        if natural {
            self.cur = held;
            self.pos = 0;
        } else {
            self.dropped.fetch_add(held.len() as u64, Ordering::Relaxed);
        }
    }

    /// The switch that lets the reader pause: set it once the reader is
    /// built (construction reads the header and first row, blocking).
    pub fn pause_switch(&self) -> Arc<AtomicBool> {
        self.pausable.clone()
    }
}

impl Read for FollowRead {
    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        loop {
            if self.pos < self.cur.len() {
                let n = out.len().min(self.cur.len() - self.pos);
                out[..n].copy_from_slice(&self.cur[self.pos..self.pos + n]);
                self.pos += n;
                self.paused = false;
                return Ok(n);
            }
            if self.ended || out.is_empty() {
                return Ok(0);
            }
            let may_pause = !self.paused && self.pausable.load(Ordering::Relaxed);
            let wait = if may_pause { Duration::ZERO } else { WAKE };
            match self.feed.recv(wait)? {
                Piece::Bytes(b) => self.take(b),
                Piece::Idle if may_pause => {
                    self.paused = true;
                    return Err(io::ErrorKind::WouldBlock.into());
                }
                Piece::Idle => {}
                Piece::End => {
                    // a file ends only at a stop; a stream at a stop, or
                    // when its writer closes it
                    let natural = self.feed.kind == Kind::Stream && !self.feed.stop.is_set();
                    self.end(natural);
                }
            }
        }
    }
}

/// Standard input as a `File` (a duplicate of descriptor 0, sharing its
/// offset), so that a redirected file is followed as a file.
pub fn stdin_file() -> io::Result<File> {
    use std::os::fd::AsFd;
    Ok(File::from(io::stdin().as_fd().try_clone_to_owned()?))
}
