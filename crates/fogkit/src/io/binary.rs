//! Raw binary samples: decoding and a streaming element source.

use std::io::Read;

use super::source::{read_some, BUF_SIZE};
use super::{BinaryFormat, Location, ReadError};

fn arr<const N: usize>(c: &[u8]) -> [u8; N] {
    let mut a = [0u8; N];
    a.copy_from_slice(c);
    a
}

/// Decode whole elements of `bytes` (a multiple of the element size; any
/// remainder is ignored) and append them to `out` as f64 (exact: every
/// format widens losslessly).
///
/// # Examples
/// ```
/// use fogkit::io::{decode_binary, BinaryFormat};
/// let mut out = Vec::new();
/// decode_binary(BinaryFormat::I16Be, &[0xFF, 0xFE, 0x01, 0x00], &mut out);
/// assert_eq!(out, [-2.0, 256.0]);
/// ```
pub fn decode_binary(format: BinaryFormat, bytes: &[u8], out: &mut Vec<f64>) {
    use BinaryFormat::*;
    out.reserve(bytes.len() / format.size());
    match format {
        F64Le => out.extend(bytes.chunks_exact(8).map(|c| f64::from_le_bytes(arr(c)))),
        F64Be => out.extend(bytes.chunks_exact(8).map(|c| f64::from_be_bytes(arr(c)))),
        F32Le => out.extend(
            bytes
                .chunks_exact(4)
                .map(|c| f64::from(f32::from_le_bytes(arr(c)))),
        ),
        F32Be => out.extend(
            bytes
                .chunks_exact(4)
                .map(|c| f64::from(f32::from_be_bytes(arr(c)))),
        ),
        I32Le => out.extend(
            bytes
                .chunks_exact(4)
                .map(|c| f64::from(i32::from_le_bytes(arr(c)))),
        ),
        I32Be => out.extend(
            bytes
                .chunks_exact(4)
                .map(|c| f64::from(i32::from_be_bytes(arr(c)))),
        ),
        I16Le => out.extend(
            bytes
                .chunks_exact(2)
                .map(|c| f64::from(i16::from_le_bytes(arr(c)))),
        ),
        I16Be => out.extend(
            bytes
                .chunks_exact(2)
                .map(|c| f64::from(i16::from_be_bytes(arr(c)))),
        ),
    }
}

/// A streaming source of binary elements.
pub(crate) struct BinarySource<R> {
    file: String,
    inner: R,
    format: BinaryFormat,
    buf: Vec<u8>,
    start: usize,
    end: usize,
    eof: bool,
    /// Stream offset of `buf[start]`.
    offset: u64,
    bytes_read: u64,
    total: Option<u64>,
    /// `WouldBlock` from the source is a pause, not an error.
    pausable: bool,
    /// The source paused: no more reads until [`BinarySource::resume`].
    paused: bool,
}

impl<R: Read> BinarySource<R> {
    /// Check the size (when known) or read ahead until there is one element
    /// or the end, so empty inputs fail here.
    pub(crate) fn new(
        inner: R,
        file: &str,
        format: BinaryFormat,
        total: Option<u64>,
    ) -> Result<Self, ReadError> {
        let mut s = BinarySource {
            file: file.to_string(),
            inner,
            format,
            buf: vec![0; BUF_SIZE],
            start: 0,
            end: 0,
            eof: false,
            offset: 0,
            bytes_read: 0,
            total,
            pausable: false,
            paused: false,
        };
        let es = format.size() as u64;
        if let Some(size) = total {
            if size == 0 {
                return Err(s.empty());
            }
            if size % es != 0 {
                return Err(ReadError::TrailingBytes {
                    file: s.file,
                    size,
                    format,
                    offset: size - size % es,
                });
            }
        }
        while s.end < format.size() && !s.eof {
            s.refill()?;
        }
        if s.end == 0 {
            return Err(s.empty());
        }
        Ok(s)
    }

    fn empty(&self) -> ReadError {
        ReadError::Empty {
            file: self.file.clone(),
            expected: "at least one sample",
        }
    }

    pub(crate) fn format(&self) -> BinaryFormat {
        self.format
    }

    /// Stream offset of the next element.
    pub(crate) fn offset(&self) -> u64 {
        self.offset
    }

    pub(crate) fn bytes_read(&self) -> u64 {
        self.bytes_read
    }

    pub(crate) fn total_bytes(&self) -> Option<u64> {
        self.total
    }

    /// Treat `WouldBlock` from the source as a pause.
    pub(crate) fn set_pausable(&mut self, on: bool) {
        self.pausable = on;
    }

    /// Whether the source paused since the last [`BinarySource::resume`].
    pub(crate) fn paused(&self) -> bool {
        self.paused
    }

    /// Read from the source again after a pause.
    pub(crate) fn resume(&mut self) {
        self.paused = false;
    }

    /// Append up to `max` elements to `out`; 0 means end of stream.
    /// Trailing bytes at the end of the stream are an error.
    pub(crate) fn read(&mut self, out: &mut Vec<f64>, max: usize) -> Result<usize, ReadError> {
        let es = self.format.size();
        let mut got = 0;
        while got < max {
            let avail = (self.end - self.start) / es;
            if avail == 0 {
                if self.eof {
                    if self.end > self.start {
                        return Err(ReadError::TrailingBytes {
                            file: self.file.clone(),
                            size: self.offset + (self.end - self.start) as u64,
                            format: self.format,
                            offset: self.offset,
                        });
                    }
                    break;
                }
                if self.paused {
                    // a partial element waits for its other bytes
                    break;
                }
                self.refill()?;
                continue;
            }
            let k = avail.min(max - got);
            let bytes = k * es;
            decode_binary(self.format, &self.buf[self.start..self.start + bytes], out);
            self.start += bytes;
            self.offset += bytes as u64;
            got += k;
        }
        Ok(got)
    }

    fn refill(&mut self) -> Result<(), ReadError> {
        if self.start > 0 {
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        if self.paused {
            return Ok(());
        }
        match read_some(&mut self.inner, &mut self.buf[self.end..]) {
            Ok(0) => self.eof = true,
            Ok(n) => {
                self.end += n;
                self.bytes_read += n as u64;
            }
            Err(e) if self.pausable && e.kind() == std::io::ErrorKind::WouldBlock => {
                self.paused = true
            }
            Err(source) => {
                return Err(ReadError::Io {
                    file: self.file.clone(),
                    at: Location::Byte(self.offset + (self.end - self.start) as u64),
                    source,
                })
            }
        }
        Ok(())
    }
}
