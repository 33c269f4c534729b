//! The decoder of fixed-length binary frames ([`FrameSpec`]): header
//! search, checksum, fields, counter (the rules are in the module doc).

use crc::{Crc, Table, CRC_16_IBM_3740, CRC_32_MPEG_2};

use super::spec::{ChecksumKind, Endian, FieldType, FrameSpec};
use super::{FrameDecoder, FrameStats};

/// CRC-32/MPEG-2, slice-by-16 tables (a frame's CRC is most of the decoding
/// work).
static CRC32_MPEG2: Crc<u32, Table<16>> = Crc::<u32, Table<16>>::new(&CRC_32_MPEG_2);
/// CRC-16/IBM-3740 ("CCITT-FALSE").
static CRC16_CCITT: Crc<u16, Table<16>> = Crc::<u16, Table<16>>::new(&CRC_16_IBM_3740);

/// The checksum of `bytes`.
pub(crate) fn checksum_of(kind: ChecksumKind, bytes: &[u8]) -> u32 {
    match kind {
        ChecksumKind::Sum8 => bytes.iter().fold(0u8, |a, &b| a.wrapping_add(b)) as u32,
        ChecksumKind::Sum8Mod255 => (bytes.iter().map(|&b| b as u64).sum::<u64>() % 255) as u32,
        ChecksumKind::Xor8 => bytes.iter().fold(0u8, |a, &b| a ^ b) as u32,
        ChecksumKind::Crc16Ccitt => CRC16_CCITT.checksum(bytes) as u32,
        ChecksumKind::Crc32Mpeg2 => CRC32_MPEG2.checksum(bytes),
    }
}

/// How one field is read.
#[derive(Debug, Clone, Copy)]
struct Plan {
    offset: usize,
    ty: FieldType,
    big: bool,
    scale: Option<f64>,
}

#[inline(always)]
fn arr<const N: usize>(f: &[u8], at: usize) -> [u8; N] {
    let mut a = [0u8; N];
    a.copy_from_slice(&f[at..at + N]);
    a
}

impl Plan {
    /// The raw value, as f64 (exact for every type).
    #[inline(always)]
    fn raw(&self, f: &[u8]) -> f64 {
        let o = self.offset;
        macro_rules! num {
            ($t:ty, $n:literal) => {{
                let a = arr::<$n>(f, o);
                f64::from(if self.big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                })
            }};
        }
        match self.ty {
            FieldType::I8 => f64::from(f[o] as i8),
            FieldType::U8 => f64::from(f[o]),
            FieldType::I16 => num!(i16, 2),
            FieldType::U16 => num!(u16, 2),
            FieldType::I32 => num!(i32, 4),
            FieldType::U32 => num!(u32, 4),
            FieldType::F32 => num!(f32, 4),
            FieldType::F64 => {
                let a = arr::<8>(f, o);
                if self.big {
                    f64::from_be_bytes(a)
                } else {
                    f64::from_le_bytes(a)
                }
            }
        }
    }

    #[inline(always)]
    fn value(&self, f: &[u8]) -> f64 {
        match self.scale {
            Some(s) => self.raw(f) * s,
            None => self.raw(f),
        }
    }
}

/// A decoder of the frames of a [`FrameSpec`] (built by
/// [`FrameSpec::decoder`]; `kvh1750` is one).
#[derive(Debug, Clone)]
pub struct SpecDecoder {
    spec: FrameSpec,
    names: Vec<String>,
    plan: Vec<Plan>,
    /// Bytes kept from earlier pushes: the start of a possible frame.
    buf: Vec<u8>,
    /// Input offset of `buf[0]`.
    base: u64,
    stats: FrameStats,
    /// Bytes were skipped since the last frame (or the start).
    skipped_since: bool,
    last_counter: Option<u64>,
    offsets: Vec<u64>,
}

impl SpecDecoder {
    /// A decoder of `spec`'s frames (the spec is taken as valid: see
    /// [`FrameSpec::parse`]).
    pub fn new(spec: FrameSpec) -> Self {
        let plan = spec
            .fields
            .iter()
            .map(|f| Plan {
                offset: f.offset,
                ty: f.ty,
                big: f.endian == Endian::Big,
                scale: f.scale,
            })
            .collect();
        SpecDecoder {
            names: spec.field_names(),
            plan,
            spec,
            buf: Vec::new(),
            base: 0,
            stats: FrameStats::default(),
            skipped_since: false,
            last_counter: None,
            offsets: Vec::new(),
        }
    }

    /// The spec.
    pub fn spec(&self) -> &FrameSpec {
        &self.spec
    }

    #[inline]
    fn checksum_ok(&self, f: &[u8]) -> bool {
        let Some(c) = &self.spec.checksum else {
            return true;
        };
        let v = checksum_of(c.kind, &f[c.range.clone()]);
        let at = c.at;
        let stored = match (c.kind.size(), c.endian) {
            (1, _) => f[at] as u32,
            (2, Endian::Big) => u16::from_be_bytes(arr(f, at)) as u32,
            (2, Endian::Little) => u16::from_le_bytes(arr(f, at)) as u32,
            (_, Endian::Big) => u32::from_be_bytes(arr(f, at)),
            (_, Endian::Little) => u32::from_le_bytes(arr(f, at)),
        };
        v == stored
    }

    /// Decode the frames of `d` (whose first byte is at input offset
    /// `base`); returns how many bytes were decided (consumed as frames or
    /// skipped) and the frames appended.
    fn scan(&mut self, d: &[u8], base: u64, out: &mut Vec<f64>) -> (usize, usize) {
        // (taken out of `self` while `self` counts; put back below)
        let header = std::mem::take(&mut self.spec.header);
        let h = &header[..];
        let hl = h.len();
        let len = self.spec.length;
        let mut pos = 0;
        let mut frames = 0;
        out.reserve(d.len() / len * self.plan.len());
        loop {
            let left = d.len() - pos;
            if left < hl {
                // keep a tail that could be the start of a header
                while pos < d.len() && d[pos..] != h[..d.len() - pos] {
                    self.skip(1);
                    pos += 1;
                }
                break;
            }
            if d[pos..pos + hl] != *h {
                // skip to the next byte that could start a header
                // (none: no header can start in the rest of `d` either)
                let n = d[pos + 1..]
                    .iter()
                    .position(|&b| b == h[0])
                    .map_or(left, |k| k + 1);
                self.skip(n as u64);
                pos += n;
                continue;
            }
            if left < len {
                break;
            }
            let f = &d[pos..pos + len];
            if self.checksum_ok(f) {
                // (one capacity check per frame, not one per field)
                out.extend(self.plan.iter().map(|p| p.value(f)));
                self.accept(f, base + pos as u64);
                frames += 1;
                pos += len;
            } else {
                self.stats.bad_checksum += 1;
                self.skip(1);
                pos += 1;
            }
        }
        self.spec.header = header;
        (pos, frames)
    }

    #[inline]
    fn skip(&mut self, n: u64) {
        self.stats.bytes_skipped += n;
        self.skipped_since = true;
    }

    #[inline]
    fn accept(&mut self, f: &[u8], offset: u64) {
        self.stats.frames += 1;
        if self.skipped_since {
            self.stats.resyncs += 1;
            self.skipped_since = false;
        }
        if let Some(c) = &self.spec.counter {
            let v = self.plan[c.field].raw(f) as u64;
            if let Some(p) = self.last_counter {
                if v != (p + 1) % c.modulus {
                    self.stats.counter_gaps += 1;
                }
            }
            self.last_counter = Some(v);
        }
        self.offsets.push(offset);
    }
}

impl FrameDecoder for SpecDecoder {
    fn fields(&self) -> &[String] {
        &self.names
    }

    fn push(&mut self, bytes: &[u8], out: &mut Vec<f64>) -> usize {
        self.offsets.clear();
        self.stats.bytes_in += bytes.len() as u64;
        let mut frames = 0;
        let mut bytes = bytes;
        if !self.buf.is_empty() {
            // finish the kept frame start with at most one frame's worth of
            // the new bytes, then go on in `bytes` itself (no copy)
            let take = bytes.len().min(self.spec.length);
            let mut buf = std::mem::take(&mut self.buf);
            let kept = buf.len();
            buf.extend_from_slice(&bytes[..take]);
            let (used, n) = self.scan(&buf, self.base, out);
            frames += n;
            if used < kept {
                // the new bytes were too few to decide the kept start: keep
                // what is still undecided (all the new bytes are in `buf`)
                buf.drain(..used);
                self.base += used as u64;
                self.buf = buf;
                return frames;
            }
            bytes = &bytes[used - kept..];
            self.base += used as u64;
            buf.clear();
            self.buf = buf;
        }
        let (used, n) = self.scan(bytes, self.base, out);
        frames += n;
        self.base += used as u64;
        self.buf.extend_from_slice(&bytes[used..]);
        frames
    }

    fn finish(&mut self, _out: &mut Vec<f64>) -> usize {
        self.offsets.clear();
        if !self.buf.is_empty() {
            self.stats.truncated_tail += 1;
            self.stats.bytes_skipped += self.buf.len() as u64;
            self.base += self.buf.len() as u64;
            self.buf.clear();
        }
        self.skipped_since = false;
        self.last_counter = None;
        0
    }

    fn stats(&self) -> &FrameStats {
        &self.stats
    }

    fn name(&self) -> &str {
        &self.spec.name
    }

    fn default_field(&self) -> &str {
        &self.names[self.spec.default_field]
    }

    fn sample_rate_hz(&self) -> Option<f64> {
        self.spec.sample_rate_hz
    }

    fn frame_offsets(&self) -> &[u64] {
        &self.offsets
    }
}
