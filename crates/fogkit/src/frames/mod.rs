//! Serial frame decoders: the bytes a gyro sends over its wire, decoded
//! into rows of values, with a count of everything that could not be used.
//!
//! The decoders are push-based ([`FrameDecoder::push`]): a file, a pipe or
//! a serial port feeds them bytes split anywhere (a frame may straddle any
//! number of calls), and they append each complete, valid frame's values,
//! one `f64` per field, row-major. The result is the same for any split of
//! the input (a property test holds it). [`FrameReader`] feeds one from any
//! [`Read`]; [`crate::io::RecordingReader::from_frames`] makes a decoded
//! field the rate series of a recording.
//!
//! # Formats
//!
//! * **`kvh1750`** ([`kvh1750`]): 36-byte frames, big-endian:
//!
//!   | bytes  | content                                        | column      |
//!   |--------|------------------------------------------------|-------------|
//!   | 0–3    | header `FE 81 FF 55`                           |             |
//!   | 4–15   | f32 gyro x, y, z                               | `gyro_x` `gyro_y` `gyro_z` |
//!   | 16–27  | f32 accelerometer x, y, z                      | `accel_x` `accel_y` `accel_z` |
//!   | 28     | u8 status                                      | `status`    |
//!   | 29     | u8 sequence, 0–127 (a counter of modulus 128)  | `sequence`  |
//!   | 30–31  | i16 temperature                                | `temp`      |
//!   | 32–35  | CRC-32/MPEG-2 of bytes 0–31                    |             |
//!
//!   Values are as sent; an f32 is widened exactly to f64. The default
//!   field (the rate) is `gyro_z`.
//! * **`dsp3000`** ([`dsp3000`]): ASCII lines `<rate> <status>\r\n`,
//!   columns `rate,status` (status 1 good, 0 fault: a fault is kept as a
//!   column, never dropped). Exactly: a line is the bytes up to and
//!   including a `\n`; it is valid when, after removing the `\n`, one `\r`
//!   before it if there is one, and blanks (spaces and tabs) at both ends,
//!   it is two tokens separated by blanks: a finite decimal number (what
//!   [`crate::io::parse_f64`] reads) and `0` or `1`. A line longer than
//!   [`dsp3000::MAX_LINE`] bytes is malformed however it ends. Every
//!   other line is malformed: skipped and counted.
//! * **A TOML spec** ([`FrameSpec`]) for any other fixed-length binary
//!   frame: header, length, fields, checksum, counter. The format is
//!   written out at [`FrameSpec`]; `examples/frames/fog38400.toml` is an
//!   example. `kvh1750` is such a spec ([`kvh1750::spec`]).
//!
//! # Checksums
//!
//! The names of a spec's `checksum.type`, each over the bytes
//! `range = [start, end]` of the frame (`start` included, `end` excluded),
//! stored at byte `at` (multi-byte values in the checksum's `endian`):
//!
//! * `sum8`: the sum of the bytes modulo 256 (one byte);
//! * `sum8-mod255`: the sum of the bytes modulo 255 (one byte, 0–254);
//! * `xor8`: the exclusive or of the bytes (one byte);
//! * `crc16-ccitt`: CRC-16/IBM-3740, also called CRC-16/CCITT-FALSE
//!   (poly 0x1021, init 0xFFFF, no reflection, no final xor; check value
//!   of `"123456789"` 0x29B1), two bytes. This is what most embedded code
//!   calls "CRC-16 CCITT"; the reflected KERMIT variant (init 0, check
//!   0x2189) and XMODEM (init 0, check 0x31C3) are not it;
//! * `crc32-mpeg2`: CRC-32/MPEG-2 (poly 0x04C11DB7, init 0xFFFFFFFF, no
//!   reflection, no final xor; check value 0x0376E6E7), four bytes;
//! * `none`: no checksum (frames are found by their header alone).
//!
//! The CRCs are the `crc` crate's table-driven ones (its catalogue names
//! `CRC_16_IBM_3740` and `CRC_32_MPEG_2`); the unit tests check the check
//! values.
//!
//! # Resynchronisation and the counts ([`FrameStats`])
//!
//! A binary decoder scans its input for the header. At a position where
//! the header matches and a whole frame's bytes are there (a *candidate*),
//! it verifies the checksum: a valid candidate is a frame, decoded and
//! consumed (scanning goes on right after it); an invalid one is rejected
//! and scanning goes on at the *next byte* (so a real header inside a
//! failed candidate's bytes is still found). A position where the header
//! does not match is skipped one byte at a time. Decisions need the whole
//! candidate's bytes, so they do not depend on how the input is split.
//! The dsp3000 decoder works line by line instead. The counts, exactly:
//!
//! * `frames`: frames (valid lines) decoded and appended.
//! * `bad_checksum`: candidates rejected for their checksum. Every
//!   header match with a whole frame's length of bytes after it counts,
//!   including a header pattern inside the payload of a frame that failed
//!   (a failed frame may so count more than once). dsp3000: always 0.
//! * `bytes_skipped`: input bytes that are not part of a decoded frame
//!   (garbage, failed candidates, a truncated tail). After
//!   [`FrameDecoder::finish`], `bytes_in = frames × length +
//!   bytes_skipped` for binary frames, and `bytes_in` = the bytes of the
//!   valid lines + `bytes_skipped` for dsp3000.
//! * `resyncs`: frames decoded after at least one skipped byte since the
//!   previous frame (or since the start of the input): each time the
//!   decoder found its way back to a frame. Garbage at the start followed
//!   by frames is one resync; a truncated tail is none.
//! * `counter_gaps`: with a frame counter of modulus `M` (kvh1750:
//!   `sequence`, `M = 128`), a frame whose counter is not the previous
//!   decoded frame's plus 1 modulo `M`: one count per discontinuity,
//!   whatever the number of frames missing (a loss of a multiple of `M`
//!   frames is not seen). The first frame has no predecessor.
//! * `truncated_tail`: 1 if the input ends inside a possible frame: for
//!   binary frames, bytes left at [`finish`](FrameDecoder::finish) that
//!   begin with the header, or with the first bytes of it, but are
//!   shorter than a frame; for dsp3000, bytes after the last `\n`. Those
//!   bytes are counted in `bytes_skipped`. Otherwise 0.
//! * `malformed_lines` (dsp3000 only): lines that were not valid,
//!   counted one each (their bytes are in `bytes_skipped`).
//! * `bytes_in`: bytes pushed.
//!
//! A frame whose checksum fails is never accepted. A frame that passes
//! its checksum is: with an 8-bit checksum, a header pattern met while
//! scanning after a corruption passes by chance about once in 256 times
//! (sum8, xor8) and is then decoded as a frame, possibly hiding the real
//! frame it overlaps. CRC-32 makes that about 2⁻³² per candidate.
//!
//! # Examples
//! ```
//! use fogkit::frames::{self, kvh1750::{self, Kvh1750Frame}, FrameDecoder};
//! let f = Kvh1750Frame { gyro: [0.5, -0.25, 1e-3], sequence: 7, temp: 31, ..Default::default() };
//! let mut bytes = b"garbage".to_vec();
//! bytes.extend_from_slice(&kvh1750::encode(&f));
//! let mut d = frames::decoder("kvh1750")?;
//! let mut out = Vec::new();
//! // any split: here the frame straddles two pushes
//! d.push(&bytes[..20], &mut out);
//! d.push(&bytes[20..], &mut out);
//! d.finish(&mut out);
//! assert_eq!(d.fields()[2], "gyro_z");
//! assert_eq!(out[2], f64::from(1e-3f32));
//! assert_eq!(out[7], 7.0);
//! let s = d.stats();
//! assert_eq!((s.frames, s.resyncs, s.bytes_skipped), (1, 1, 7));
//! # Ok::<(), fogkit::frames::FrameError>(())
//! ```

use std::fmt;
use std::io::{self, Read};

mod binary;
pub mod dsp3000;
pub mod kvh1750;
mod spec;

pub use binary::SpecDecoder;
pub use spec::{Checksum, ChecksumKind, CounterSpec, Endian, FieldSpec, FieldType, FrameSpec};

/// A frame decoder: bytes in, rows of field values out, and counts of what
/// was dropped ([`FrameStats`]; the definitions are in the module doc).
pub trait FrameDecoder: Send {
    /// The decoded fields' names in order (the CSV columns after `index`).
    fn fields(&self) -> &[String];
    /// Feed bytes (any split: a frame may straddle calls); append each
    /// complete, valid frame's values (one f64 per field, row-major) to
    /// `out`; returns frames appended.
    fn push(&mut self, bytes: &[u8], out: &mut Vec<f64>) -> usize;
    /// End of input: count what is left as a truncated tail (and append
    /// any final frame); returns frames appended. The decoder may then be
    /// fed a new stream (its counts go on adding up).
    fn finish(&mut self, out: &mut Vec<f64>) -> usize;
    /// What has been counted so far.
    fn stats(&self) -> &FrameStats;
    /// The format's name for messages (`kvh1750`, `dsp3000`, a spec's
    /// `name`).
    fn name(&self) -> &str {
        "serial"
    }
    /// The field a recording reads as its rate when none is chosen
    /// (kvh1750: `gyro_z`; dsp3000: `rate`; a spec: its `default`, else its
    /// first field).
    fn default_field(&self) -> &str {
        &self.fields()[0]
    }
    /// The frame rate in Hz, when the format fixes it (a spec's
    /// `sample_rate`).
    fn sample_rate_hz(&self) -> Option<f64> {
        None
    }
    /// The input offsets of the first byte of each frame appended by the
    /// last [`push`](Self::push) or [`finish`](Self::finish), in order
    /// (for messages that name a frame's byte offset); empty for a decoder
    /// that does not keep them.
    fn frame_offsets(&self) -> &[u64] {
        &[]
    }
}

/// What a decoder counted (exact definitions in the [module doc](self)).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Frames decoded.
    pub frames: u64,
    /// Candidate frames rejected for their checksum.
    pub bad_checksum: u64,
    /// Frames decoded after skipped bytes.
    pub resyncs: u64,
    /// Input bytes not in any decoded frame.
    pub bytes_skipped: u64,
    /// Discontinuities of the frame counter.
    pub counter_gaps: u64,
    /// 1 if the input ended inside a frame, else 0.
    pub truncated_tail: u64,
    /// Malformed lines (dsp3000).
    pub malformed_lines: u64,
    /// Bytes pushed.
    pub bytes_in: u64,
}

impl FrameStats {
    /// `12 frames, 1 bad checksum, 2 resyncs, 40 bytes skipped, 1 counter
    /// gap, truncated tail`: the counts for a one-line summary (zero counts
    /// other than frames left out).
    ///
    /// # Examples
    /// ```
    /// let s = fogkit::frames::FrameStats { frames: 3, bad_checksum: 1, bytes_skipped: 36, ..Default::default() };
    /// assert_eq!(s.summary(), "3 frames, 1 bad checksum, 36 bytes skipped");
    /// ```
    pub fn summary(&self) -> String {
        let plural =
            |n: u64, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
        let mut parts = vec![plural(self.frames, "frame", "frames")];
        for (n, one, many) in [
            (self.bad_checksum, "bad checksum", "bad checksums"),
            (self.malformed_lines, "malformed line", "malformed lines"),
            (self.resyncs, "resync", "resyncs"),
            (self.bytes_skipped, "byte skipped", "bytes skipped"),
            (self.counter_gaps, "counter gap", "counter gaps"),
        ] {
            if n > 0 {
                parts.push(plural(n, one, many));
            }
        }
        if self.truncated_tail > 0 {
            parts.push("truncated tail".into());
        }
        parts.join(", ")
    }
}

/// An error making a decoder or reading frames. Every message names the
/// file (and for a spec the line and key, for reading the byte offset).
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// A frame name that is neither built in nor a `.toml` path.
    #[error(
        "unknown frame format '{}': expected kvh1750, dsp3000 or a SPEC.toml file",
        crate::io::escape_input(.name)
    )]
    Unknown {
        /// The name given.
        name: String,
    },
    /// A spec file that cannot be read.
    #[error("{file}: cannot open frame spec: {source}")]
    Open {
        /// The spec file.
        file: String,
        /// The cause.
        source: io::Error,
    },
    /// A spec that is not valid TOML, or not a valid frame.
    #[error("{file}:{line}: {}{message}", KeyPrefix(.key))]
    Spec {
        /// The spec file.
        file: String,
        /// The 1-based line of the offending key or value.
        line: usize,
        /// The key, with its table (`checksum.at`, `field.offset`), if
        /// the error is about one.
        key: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A read error on the input.
    #[error("{file}: byte {offset}: read error: {source}")]
    Io {
        /// The input.
        file: String,
        /// Its byte offset.
        offset: u64,
        /// The cause.
        source: io::Error,
    },
}

struct KeyPrefix<'a>(&'a Option<String>);

impl fmt::Display for KeyPrefix<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(k) => write!(f, "key '{}': ", crate::io::escape_input(k)),
            None => Ok(()),
        }
    }
}

/// The names of the built-in formats.
pub const BUILT_IN: [&str; 2] = ["kvh1750", "dsp3000"];

/// A decoder by name: `kvh1750`, `dsp3000` (case-insensitive), or the
/// path of a TOML spec (a name ending in `.toml`, or an existing file).
///
/// # Errors
/// [`FrameError::Unknown`] for another name, [`FrameError::Open`] for a
/// spec that cannot be read, [`FrameError::Spec`] for an invalid one.
///
/// # Examples
/// ```
/// let d = fogkit::frames::decoder("dsp3000")?;
/// assert_eq!(d.fields(), ["rate", "status"]);
/// assert!(fogkit::frames::decoder("kvh9999").is_err());
/// # Ok::<(), fogkit::frames::FrameError>(())
/// ```
pub fn decoder(name_or_spec_path: &str) -> Result<Box<dyn FrameDecoder>, FrameError> {
    let name = name_or_spec_path;
    if name.eq_ignore_ascii_case("kvh1750") {
        return Ok(Box::new(kvh1750::decoder()));
    }
    if name.eq_ignore_ascii_case("dsp3000") {
        return Ok(Box::new(dsp3000::Dsp3000Decoder::new()));
    }
    let path = std::path::Path::new(name);
    let is_toml = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    if is_toml || path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|source| FrameError::Open {
            file: name.to_string(),
            source,
        })?;
        let spec = FrameSpec::parse(&text, name)?;
        return Ok(Box::new(spec.decoder()));
    }
    Err(FrameError::Unknown {
        name: name.to_string(),
    })
}

/// Bytes per read of a [`FrameReader`] by default.
pub const READ_CHUNK: usize = 256 * 1024;

/// Decode frames from any [`Read`] in chunks.
///
/// # Examples
/// ```
/// use fogkit::frames::{self, FrameReader};
/// let data = b"0.5 1\r\n-0.25 0\r\nnoise\r\n";
/// let mut r = FrameReader::new(&data[..], "cap.txt", frames::decoder("dsp3000")?);
/// let rows = r.read_all()?;
/// assert_eq!(rows, [0.5, 1.0, -0.25, 0.0]);
/// assert_eq!(r.stats().malformed_lines, 1);
/// # Ok::<(), fogkit::frames::FrameError>(())
/// ```
pub struct FrameReader<R> {
    inner: R,
    name: String,
    decoder: Box<dyn FrameDecoder>,
    buf: Vec<u8>,
    eof: bool,
    bytes_read: u64,
    /// A `WouldBlock` read is a pause, not an error ([`set_pausable`](Self::set_pausable)).
    pausable: bool,
    paused: bool,
}

impl<R: Read> FrameReader<R> {
    /// A reader of `inner` through `decoder`; `name` is used in messages.
    pub fn new(inner: R, name: &str, decoder: Box<dyn FrameDecoder>) -> Self {
        Self::with_chunk(inner, name, decoder, READ_CHUNK)
    }

    /// [`new`](Self::new), reading `chunk` bytes at a time.
    pub fn with_chunk(inner: R, name: &str, decoder: Box<dyn FrameDecoder>, chunk: usize) -> Self {
        FrameReader {
            inner,
            name: name.to_string(),
            decoder,
            buf: vec![0; chunk.max(1)],
            eof: false,
            bytes_read: 0,
            pausable: false,
            paused: false,
        }
    }

    /// Read until at least one frame is decoded or the input ends, and
    /// append the frames to `out`; returns how many (0 only at the end,
    /// after the decoder's [`finish`](FrameDecoder::finish)).
    ///
    /// # Errors
    /// [`FrameError::Io`] for a read error (an interrupted read is
    /// retried).
    pub fn read_frames(&mut self, out: &mut Vec<f64>) -> Result<usize, FrameError> {
        loop {
            if self.eof {
                return Ok(0);
            }
            let n = loop {
                match self.inner.read(&mut self.buf) {
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(e) if e.kind() == io::ErrorKind::WouldBlock && self.pausable => {
                        self.paused = true;
                        return Ok(0);
                    }
                    Err(source) => {
                        return Err(FrameError::Io {
                            file: self.name.clone(),
                            offset: self.bytes_read,
                            source,
                        })
                    }
                    Ok(n) => break n,
                }
            };
            if n == 0 {
                self.eof = true;
                return Ok(self.decoder.finish(out));
            }
            self.bytes_read += n as u64;
            let k = self.decoder.push(&self.buf[..n], out);
            if k > 0 {
                return Ok(k);
            }
        }
    }

    /// Treat a read that fails with [`io::ErrorKind::WouldBlock`] as a
    /// pause (a live source with no bytes now): [`read_frames`](Self::read_frames)
    /// then returns 0 with [`paused`](Self::paused) set, and the next call
    /// reads on. Off by default (`WouldBlock` is then an I/O error).
    pub fn set_pausable(&mut self, on: bool) {
        self.pausable = on;
    }

    /// Whether the last [`read_frames`](Self::read_frames) stopped at a pause.
    pub fn paused(&self) -> bool {
        self.paused
    }

    /// Clear the pause (before the next read).
    pub fn resume(&mut self) {
        self.paused = false;
    }

    /// Read to the end: every frame's values, row-major.
    pub fn read_all(&mut self) -> Result<Vec<f64>, FrameError> {
        let mut out = Vec::new();
        while self.read_frames(&mut out)? > 0 {}
        Ok(out)
    }

    /// The decoder's fields.
    pub fn fields(&self) -> &[String] {
        self.decoder.fields()
    }

    /// The decoder's counts so far.
    pub fn stats(&self) -> &FrameStats {
        self.decoder.stats()
    }

    /// The decoder.
    pub fn decoder(&self) -> &dyn FrameDecoder {
        &*self.decoder
    }

    /// Bytes read from the input so far.
    pub fn bytes_read(&self) -> u64 {
        self.bytes_read
    }

    /// The name used in messages.
    pub fn name(&self) -> &str {
        &self.name
    }
}

#[cfg(test)]
mod tests;
