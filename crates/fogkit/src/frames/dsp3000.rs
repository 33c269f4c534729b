//! The KVH DSP-3000's ASCII output: lines `<rate> <status>\r\n` (the
//! line rules are in the [module doc](super)).

use super::{FrameDecoder, FrameStats};

/// The longest valid line, bytes, `\r\n` included; a longer one is
/// malformed (and is not buffered past this length).
pub const MAX_LINE: usize = 80;
/// The columns.
pub const FIELDS: [&str; 2] = ["rate", "status"];

/// One line for `rate` and `good` (status 1) or fault (status 0):
/// `rate` in shortest round-trip form.
///
/// # Examples
/// ```
/// assert_eq!(fogkit::frames::dsp3000::encode(-0.125, true), b"-0.125 1\r\n");
/// ```
pub fn encode(rate: f64, good: bool) -> Vec<u8> {
    let mut b = Vec::with_capacity(28);
    crate::io::write::push_f64(&mut b, rate);
    b.extend_from_slice(if good { b" 1\r\n" } else { b" 0\r\n" });
    b
}

/// The decoder of DSP-3000 lines.
#[derive(Debug, Clone)]
pub struct Dsp3000Decoder {
    names: Vec<String>,
    /// The current line so far (at most [`MAX_LINE`] bytes kept).
    line: Vec<u8>,
    /// Bytes of the current line so far (may exceed what is kept).
    line_len: u64,
    /// Input offset of the current line's first byte.
    line_at: u64,
    stats: FrameStats,
    skipped_since: bool,
    offsets: Vec<u64>,
}

impl Default for Dsp3000Decoder {
    fn default() -> Self {
        Self::new()
    }
}

/// The rate and status of a line without its `\n`, if it is valid.
fn parse_line(l: &[u8]) -> Option<(f64, f64)> {
    let l = l.strip_suffix(b"\r").unwrap_or(l);
    let blank = |b: &u8| *b == b' ' || *b == b'\t';
    let mut toks = l.split(blank).filter(|t| !t.is_empty());
    let rate = toks.next()?;
    let status = toks.next()?;
    if toks.next().is_some() {
        return None;
    }
    let status = match status {
        b"0" => 0.0,
        b"1" => 1.0,
        _ => return None,
    };
    let rate = crate::io::parse_f64(rate).filter(|r| r.is_finite())?;
    Some((rate, status))
}

impl Dsp3000Decoder {
    /// A decoder at the start of a stream.
    pub fn new() -> Self {
        Dsp3000Decoder {
            names: FIELDS.iter().map(|s| s.to_string()).collect(),
            line: Vec::with_capacity(MAX_LINE),
            line_len: 0,
            line_at: 0,
            stats: FrameStats::default(),
            skipped_since: false,
            offsets: Vec::new(),
        }
    }

    /// The current line is complete (`\n` included): decode or skip it.
    fn end_line(&mut self, out: &mut Vec<f64>) -> usize {
        let len = self.line_len;
        let parsed = if len as usize <= MAX_LINE {
            parse_line(&self.line[..self.line.len() - 1])
        } else {
            None
        };
        let n = match parsed {
            Some((rate, status)) => {
                out.push(rate);
                out.push(status);
                self.stats.frames += 1;
                if self.skipped_since {
                    self.stats.resyncs += 1;
                    self.skipped_since = false;
                }
                self.offsets.push(self.line_at);
                1
            }
            None => {
                self.stats.malformed_lines += 1;
                self.stats.bytes_skipped += len;
                self.skipped_since = true;
                0
            }
        };
        self.line_at += len;
        self.line_len = 0;
        self.line.clear();
        n
    }

    fn add(&mut self, part: &[u8]) {
        self.line_len += part.len() as u64;
        let room = (MAX_LINE + 1).saturating_sub(self.line.len());
        self.line.extend_from_slice(&part[..part.len().min(room)]);
    }
}

impl FrameDecoder for Dsp3000Decoder {
    fn fields(&self) -> &[String] {
        &self.names
    }

    fn push(&mut self, bytes: &[u8], out: &mut Vec<f64>) -> usize {
        self.offsets.clear();
        self.stats.bytes_in += bytes.len() as u64;
        let mut n = 0;
        let mut rest = bytes;
        while let Some(i) = rest.iter().position(|&b| b == b'\n') {
            let (line, tail) = rest.split_at(i + 1);
            if self.line.is_empty() && line.len() <= MAX_LINE {
                // the usual case: a whole line inside `bytes`, no copy
                self.line_len = line.len() as u64;
                let parsed = parse_line(&line[..line.len() - 1]);
                if let Some((rate, status)) = parsed {
                    out.push(rate);
                    out.push(status);
                    self.stats.frames += 1;
                    if self.skipped_since {
                        self.stats.resyncs += 1;
                        self.skipped_since = false;
                    }
                    self.offsets.push(self.line_at);
                    self.line_at += self.line_len;
                    self.line_len = 0;
                    n += 1;
                } else {
                    self.add_skipped_line();
                }
            } else {
                self.add(line);
                n += self.end_line(out);
            }
            rest = tail;
        }
        self.add(rest);
        n
    }

    fn finish(&mut self, _out: &mut Vec<f64>) -> usize {
        self.offsets.clear();
        if self.line_len > 0 {
            self.stats.truncated_tail += 1;
            self.stats.bytes_skipped += self.line_len;
            self.line_at += self.line_len;
            self.line_len = 0;
            self.line.clear();
        }
        self.skipped_since = false;
        0
    }

    fn stats(&self) -> &FrameStats {
        &self.stats
    }

    fn name(&self) -> &str {
        "dsp3000"
    }

    fn frame_offsets(&self) -> &[u64] {
        &self.offsets
    }
}

impl Dsp3000Decoder {
    /// A whole malformed line seen in place (length in `line_len`).
    fn add_skipped_line(&mut self) {
        self.stats.malformed_lines += 1;
        self.stats.bytes_skipped += self.line_len;
        self.skipped_since = true;
        self.line_at += self.line_len;
        self.line_len = 0;
    }
}
