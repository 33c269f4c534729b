//! Frame specs: the TOML description of a fixed-length binary frame.

use std::fmt;
use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use super::binary::{checksum_of, SpecDecoder};
use super::FrameError;

/// The type of a field's raw value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FieldType {
    /// Signed 8-bit.
    I8,
    /// Unsigned 8-bit.
    U8,
    /// Signed 16-bit.
    I16,
    /// Unsigned 16-bit.
    U16,
    /// Signed 32-bit.
    I32,
    /// Unsigned 32-bit.
    U32,
    /// IEEE 754 binary32 (widened exactly to f64).
    F32,
    /// IEEE 754 binary64.
    F64,
}

impl FieldType {
    /// Every type, as named in a spec.
    pub const ALL: [FieldType; 8] = [
        FieldType::I8,
        FieldType::U8,
        FieldType::I16,
        FieldType::U16,
        FieldType::I32,
        FieldType::U32,
        FieldType::F32,
        FieldType::F64,
    ];

    /// Size in bytes.
    pub fn size(self) -> usize {
        match self {
            FieldType::I8 | FieldType::U8 => 1,
            FieldType::I16 | FieldType::U16 => 2,
            FieldType::I32 | FieldType::U32 | FieldType::F32 => 4,
            FieldType::F64 => 8,
        }
    }

    /// The name in a spec: `i8` … `f64`.
    pub fn name(self) -> &'static str {
        match self {
            FieldType::I8 => "i8",
            FieldType::U8 => "u8",
            FieldType::I16 => "i16",
            FieldType::U16 => "u16",
            FieldType::I32 => "i32",
            FieldType::U32 => "u32",
            FieldType::F32 => "f32",
            FieldType::F64 => "f64",
        }
    }

    /// Whether the type is an integer.
    pub fn is_integer(self) -> bool {
        !matches!(self, FieldType::F32 | FieldType::F64)
    }

    /// Whether the type is an unsigned integer.
    pub fn is_unsigned(self) -> bool {
        matches!(self, FieldType::U8 | FieldType::U16 | FieldType::U32)
    }
}

impl fmt::Display for FieldType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Byte order of a multi-byte value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Endian {
    /// Most significant byte first (network order; the default).
    #[default]
    Big,
    /// Least significant byte first.
    Little,
}

/// One decoded field.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSpec {
    /// The column name.
    pub name: String,
    /// Offset of its first byte in the frame.
    pub offset: usize,
    /// The raw type.
    pub ty: FieldType,
    /// Byte order.
    pub endian: Endian,
    /// The value is `raw × scale` (one rounding) when given, else `raw`.
    pub scale: Option<f64>,
}

impl FieldSpec {
    /// The bytes it occupies.
    pub fn bytes(&self) -> Range<usize> {
        self.offset..self.offset + self.ty.size()
    }
}

/// The checksum algorithms (definitions in the [module doc](super)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ChecksumKind {
    /// Sum of the bytes modulo 256.
    Sum8,
    /// Sum of the bytes modulo 255.
    Sum8Mod255,
    /// Exclusive or of the bytes.
    Xor8,
    /// CRC-16/IBM-3740 ("CCITT-FALSE").
    Crc16Ccitt,
    /// CRC-32/MPEG-2.
    Crc32Mpeg2,
}

impl ChecksumKind {
    /// Every kind, as named in a spec.
    pub const ALL: [ChecksumKind; 5] = [
        ChecksumKind::Sum8,
        ChecksumKind::Sum8Mod255,
        ChecksumKind::Xor8,
        ChecksumKind::Crc16Ccitt,
        ChecksumKind::Crc32Mpeg2,
    ];

    /// The name in a spec.
    pub fn name(self) -> &'static str {
        match self {
            ChecksumKind::Sum8 => "sum8",
            ChecksumKind::Sum8Mod255 => "sum8-mod255",
            ChecksumKind::Xor8 => "xor8",
            ChecksumKind::Crc16Ccitt => "crc16-ccitt",
            ChecksumKind::Crc32Mpeg2 => "crc32-mpeg2",
        }
    }

    /// Size of the stored value in bytes.
    pub fn size(self) -> usize {
        match self {
            ChecksumKind::Sum8 | ChecksumKind::Sum8Mod255 | ChecksumKind::Xor8 => 1,
            ChecksumKind::Crc16Ccitt => 2,
            ChecksumKind::Crc32Mpeg2 => 4,
        }
    }

    /// The checksum of `bytes`.
    ///
    /// # Examples
    /// ```
    /// use fogkit::frames::ChecksumKind;
    /// assert_eq!(ChecksumKind::Crc16Ccitt.compute(b"123456789"), 0x29B1);
    /// assert_eq!(ChecksumKind::Crc32Mpeg2.compute(b"123456789"), 0x0376_E6E7);
    /// assert_eq!(ChecksumKind::Sum8.compute(&[200, 100]), 44);
    /// ```
    pub fn compute(self, bytes: &[u8]) -> u32 {
        checksum_of(self, bytes)
    }
}

/// A frame's checksum: its kind, the bytes it covers, where it is stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Checksum {
    /// The algorithm.
    pub kind: ChecksumKind,
    /// The bytes covered (`start` included, `end` excluded).
    pub range: Range<usize>,
    /// Offset of the stored value.
    pub at: usize,
    /// Byte order of a stored CRC.
    pub endian: Endian,
}

impl Checksum {
    /// The bytes the stored value occupies.
    pub fn stored(&self) -> Range<usize> {
        self.at..self.at + self.kind.size()
    }
}

/// A frame counter: a field that counts frames modulo `modulus`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CounterSpec {
    /// The index of the counter field in [`FrameSpec::fields`].
    pub field: usize,
    /// The counter goes 0, 1, …, `modulus − 1`, 0, …
    pub modulus: u64,
}

/// A fixed-length binary frame format.
///
/// # The TOML format
///
/// ```toml
/// name = "fog38400"          # optional, for messages
/// length = 10                # bytes per frame, header included (1 to 65536)
/// header = [0xAA, 0x55]      # the bytes every frame starts with (at least one)
/// endian = "big"             # default byte order of the fields: "big" (default) or "little"
/// sample_rate = 100.0        # optional: frames per second (then --sample-rate is not needed)
/// default = "rate"           # optional: the field read as the rate (default: the first)
///
/// [[field]]                  # one per decoded column, in column order
/// name = "rate"              # not "index"; names are unique
/// offset = 2                 # first byte in the frame
/// type = "i32"               # i8 u8 i16 u16 i32 u32 f32 f64
/// endian = "little"          # optional, overrides the top-level endian
/// scale = 1e-4               # optional: value = raw × scale
///
/// [checksum]                 # optional: no table (or type = "none") means no checksum
/// type = "sum8"              # sum8 sum8-mod255 xor8 crc16-ccitt crc32-mpeg2 none
/// range = [0, 9]             # bytes covered, [start, end): here bytes 0 to 8
/// at = 9                     # where the checksum is stored
/// endian = "big"             # byte order of a stored CRC (default big)
///
/// [counter]                  # optional
/// field = "counter"          # an unsigned integer field without a scale
/// modulus = 256              # it counts 0 … modulus − 1 and wraps (2 to 2^32)
/// ```
///
/// Unknown keys are errors. A spec is valid when every field lies inside
/// the frame and overlaps neither the header, nor the stored checksum,
/// nor another field; the checksum's range is inside the frame, not
/// empty, and does not contain the stored checksum; the stored checksum
/// lies inside the frame; scales are finite and non-zero; the default
/// and counter fields exist. Errors name the file, the line and the key.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameSpec {
    /// A name for messages.
    pub name: String,
    /// Bytes per frame.
    pub length: usize,
    /// The header bytes.
    pub header: Vec<u8>,
    /// The fields, in column order.
    pub fields: Vec<FieldSpec>,
    /// The checksum, if any.
    pub checksum: Option<Checksum>,
    /// The frame counter, if any.
    pub counter: Option<CounterSpec>,
    /// The index of the default field.
    pub default_field: usize,
    /// Frames per second, if fixed.
    pub sample_rate_hz: Option<f64>,
}

/// The largest frame length a spec may give.
pub const MAX_LENGTH: usize = 65536;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    name: Option<Spanned<String>>,
    length: Spanned<i64>,
    header: Spanned<Vec<Spanned<i64>>>,
    endian: Option<Spanned<String>>,
    sample_rate: Option<Spanned<f64>>,
    default: Option<Spanned<String>>,
    #[serde(default)]
    field: Vec<Spanned<RawField>>,
    checksum: Option<Spanned<RawChecksum>>,
    counter: Option<Spanned<RawCounter>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawField {
    name: Spanned<String>,
    offset: Spanned<i64>,
    #[serde(rename = "type")]
    ty: Spanned<String>,
    endian: Option<Spanned<String>>,
    scale: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChecksum {
    #[serde(rename = "type")]
    ty: Spanned<String>,
    range: Option<Spanned<Vec<i64>>>,
    at: Option<Spanned<i64>>,
    endian: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCounter {
    field: Spanned<String>,
    modulus: Spanned<i64>,
}

/// Turns byte spans into line numbers and builds errors.
struct Ctx<'a> {
    text: &'a str,
    file: &'a str,
}

impl Ctx<'_> {
    fn line(&self, at: usize) -> usize {
        let at = at.min(self.text.len());
        self.text.as_bytes()[..at]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    fn err<T>(
        &self,
        span: Range<usize>,
        key: &str,
        message: impl Into<String>,
    ) -> Result<T, FrameError> {
        Err(FrameError::Spec {
            file: self.file.to_string(),
            line: self.line(span.start),
            key: Some(key.to_string()),
            message: message.into(),
        })
    }

    /// A TOML or deserialisation error: its line, and the key on that
    /// line (with the table it is in).
    fn toml_error(&self, e: &toml::de::Error) -> FrameError {
        let message = e
            .message()
            .split('\n')
            .next()
            .unwrap_or("")
            .trim()
            .to_string();
        let Some(span) = e.span() else {
            return FrameError::Spec {
                file: self.file.to_string(),
                line: 1,
                key: None,
                message: format!("invalid frame spec: {message}"),
            };
        };
        let line = self.line(span.start);
        let key = self.key_at(line);
        FrameError::Spec {
            file: self.file.to_string(),
            line,
            key,
            message: format!("invalid frame spec: {message}"),
        }
    }

    /// The key assigned on 1-based `line` (`table.key`), or the table a
    /// `[table]` line opens.
    fn key_at(&self, line: usize) -> Option<String> {
        let lines: Vec<&str> = self.text.lines().collect();
        let this = lines.get(line.checked_sub(1)?)?.trim();
        let table_of = |l: &str| -> Option<String> {
            let l = l.trim();
            let inner = l.strip_prefix('[')?;
            let inner = inner.trim_start_matches('[');
            let end = inner.find(']')?;
            Some(inner[..end].trim().to_string())
        };
        if this.starts_with('[') {
            return table_of(this);
        }
        let (k, _) = this.split_once('=')?;
        let k = k.trim().trim_matches('"');
        if k.is_empty() || k.starts_with('#') {
            return None;
        }
        let table = lines[..line - 1]
            .iter()
            .rev()
            .find_map(|l| l.trim().starts_with('[').then(|| table_of(l)).flatten());
        Some(match table {
            Some(t) => format!("{t}.{k}"),
            None => k.to_string(),
        })
    }
}

fn parse_endian(ctx: &Ctx, v: &Spanned<String>, key: &str) -> Result<Endian, FrameError> {
    match v.get_ref().to_ascii_lowercase().as_str() {
        "big" | "be" => Ok(Endian::Big),
        "little" | "le" => Ok(Endian::Little),
        other => ctx.err(
            v.span(),
            key,
            format!(
                "unknown byte order '{}': expected big or little",
                crate::io::escape_input(other)
            ),
        ),
    }
}

fn overlaps(a: &Range<usize>, b: &Range<usize>) -> bool {
    a.start < b.end && b.start < a.end
}

fn show(r: &Range<usize>) -> String {
    if r.end == r.start + 1 {
        format!("byte {}", r.start)
    } else {
        format!("bytes {}..{}", r.start, r.end)
    }
}

impl FrameSpec {
    /// Parse and validate a TOML spec (the format is above); `file` names
    /// it in messages.
    ///
    /// # Errors
    /// [`FrameError::Spec`] naming the line and key: invalid TOML, an
    /// unknown key or type, a field outside the frame, overlapping the
    /// header, the checksum or another field, a checksum range outside the
    /// frame...
    ///
    /// # Examples
    /// ```
    /// use fogkit::frames::FrameSpec;
    /// let spec = FrameSpec::parse(
    ///     "length = 4\nheader = [0xAA]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"i16\"\n\
    ///      [checksum]\ntype = \"xor8\"\nrange = [0, 3]\nat = 3\n",
    ///     "x.toml",
    /// )?;
    /// assert_eq!(spec.encode(&[-2.0]), [0xAA, 0xFF, 0xFE, 0xAA ^ 0xFF ^ 0xFE]);
    /// let e = FrameSpec::parse("length = 4\nheader = [0xAA]\n[[field]]\nname = \"x\"\noffset = 3\ntype = \"i16\"\n", "x.toml")
    ///     .unwrap_err();
    /// assert_eq!(e.to_string(), "x.toml:5: key 'field.offset': field 'x' (bytes 3..5) runs past the end of the 4-byte frame");
    /// # Ok::<(), fogkit::frames::FrameError>(())
    /// ```
    pub fn parse(toml_text: &str, file: &str) -> Result<FrameSpec, FrameError> {
        let ctx = Ctx {
            text: toml_text,
            file,
        };
        let raw: RawSpec = toml::from_str(toml_text).map_err(|e| ctx.toml_error(&e))?;
        let len = *raw.length.get_ref();
        if !(1..=MAX_LENGTH as i64).contains(&len) {
            return ctx.err(
                raw.length.span(),
                "length",
                format!("expected a frame length of 1 to {MAX_LENGTH} bytes, found {len}"),
            );
        }
        let length = len as usize;
        let mut header = Vec::new();
        for b in raw.header.get_ref() {
            let v = *b.get_ref();
            if !(0..=255).contains(&v) {
                return ctx.err(
                    b.span(),
                    "header",
                    format!("expected bytes 0 to 255 (0x00 to 0xFF), found {v}"),
                );
            }
            header.push(v as u8);
        }
        if header.is_empty() {
            return ctx.err(
                raw.header.span(),
                "header",
                "expected at least one header byte (frames are found by their header)",
            );
        }
        if header.len() >= length {
            return ctx.err(
                raw.header.span(),
                "header",
                format!(
                    "the {}-byte header leaves no room in the {length}-byte frame",
                    header.len()
                ),
            );
        }
        let endian = match &raw.endian {
            Some(e) => parse_endian(&ctx, e, "endian")?,
            None => Endian::Big,
        };
        let sample_rate_hz = match &raw.sample_rate {
            Some(r) if !(r.get_ref().is_finite() && *r.get_ref() > 0.0) => {
                return ctx.err(
                    r.span(),
                    "sample_rate",
                    format!("expected a positive number of Hz, found {}", r.get_ref()),
                )
            }
            r => r.as_ref().map(|r| *r.get_ref()),
        };
        if raw.field.is_empty() {
            return ctx.err(0..0, "field", "expected at least one [[field]]");
        }
        // the checksum first: fields must not overlap where it is stored
        let checksum = match &raw.checksum {
            None => None,
            Some(c) => {
                let c_span = c.span();
                let c = c.get_ref();
                let kind = match c.ty.get_ref().to_ascii_lowercase().as_str() {
                    "none" => None,
                    t => Some(
                        ChecksumKind::ALL
                            .into_iter()
                            .find(|k| k.name() == t)
                            .map_or_else(
                                || {
                                    ctx.err(
                                        c.ty.span(),
                                        "checksum.type",
                                        format!(
                                            "unknown checksum '{}': expected sum8, sum8-mod255, xor8, crc16-ccitt, crc32-mpeg2 or none",
                                            crate::io::escape_input(t)
                                        ),
                                    )
                                },
                                Ok,
                            )?,
                    ),
                };
                match kind {
                    None => None,
                    Some(kind) => {
                        let Some(at) = &c.at else {
                            return ctx.err(
                                c_span,
                                "checksum.at",
                                "missing: where the checksum is stored (its first byte)",
                            );
                        };
                        let a = *at.get_ref();
                        let stored_end = a.checked_add(kind.size() as i64).unwrap_or(i64::MAX);
                        if a < 0 || stored_end > length as i64 {
                            return ctx.err(
                                at.span(),
                                "checksum.at",
                                format!(
                                    "the {}-byte {} at byte {a} runs past the end of the {length}-byte frame",
                                    kind.size(),
                                    kind.name()
                                ),
                            );
                        }
                        let at_u = a as usize;
                        let range = match &c.range {
                            None => 0..at_u,
                            Some(r) => {
                                let v = r.get_ref();
                                let [s, e] = v[..] else {
                                    return ctx.err(
                                        r.span(),
                                        "checksum.range",
                                        format!("expected [start, end], found {} numbers", v.len()),
                                    );
                                };
                                if s < 0 || e > length as i64 || s >= e {
                                    return ctx.err(
                                        r.span(),
                                        "checksum.range",
                                        format!("[{s}, {e}] is not a non-empty range of bytes inside the {length}-byte frame (start included, end excluded)"),
                                    );
                                }
                                s as usize..e as usize
                            }
                        };
                        if range.is_empty() {
                            return ctx.err(
                                c_span,
                                "checksum.range",
                                "the checksum covers no bytes (give range = [start, end])",
                            );
                        }
                        let stored = at_u..at_u + kind.size();
                        if overlaps(&stored, &range) {
                            return ctx.err(
                                c.range.as_ref().map_or(at.span(), |r| r.span()),
                                "checksum.range",
                                format!(
                                    "the range {} contains the stored checksum ({})",
                                    show(&range),
                                    show(&stored)
                                ),
                            );
                        }
                        if overlaps(&stored, &(0..header.len())) {
                            return ctx.err(
                                at.span(),
                                "checksum.at",
                                format!(
                                    "the stored checksum ({}) overlaps the header",
                                    show(&stored)
                                ),
                            );
                        }
                        let endian = match &c.endian {
                            Some(e) => parse_endian(&ctx, e, "checksum.endian")?,
                            None => Endian::Big,
                        };
                        Some(Checksum {
                            kind,
                            range,
                            at: at_u,
                            endian,
                        })
                    }
                }
            }
        };
        let mut fields: Vec<FieldSpec> = Vec::new();
        for f in &raw.field {
            let f = f.get_ref();
            let name = f.name.get_ref().trim().to_string();
            let shown = crate::io::escape_input(&name);
            if name.is_empty()
                || name == "index"
                || name.contains(',')
                || name.contains(['\n', '\r', '"'])
            {
                return ctx.err(
                    f.name.span(),
                    "field.name",
                    format!("'{shown}' cannot be a column name (empty, 'index', or with a comma, quote or line break)"),
                );
            }
            if fields.iter().any(|g| g.name == name) {
                return ctx.err(
                    f.name.span(),
                    "field.name",
                    format!("a second field named '{shown}'"),
                );
            }
            let tyname = f.ty.get_ref().to_ascii_lowercase();
            let Some(ty) = FieldType::ALL.into_iter().find(|t| t.name() == tyname) else {
                return ctx.err(
                    f.ty.span(),
                    "field.type",
                    format!(
                        "unknown type '{}' for field '{shown}': expected i8, u8, i16, u16, i32, u32, f32 or f64",
                        crate::io::escape_input(f.ty.get_ref())
                    ),
                );
            };
            let off = *f.offset.get_ref();
            if off < 0 {
                return ctx.err(
                    f.offset.span(),
                    "field.offset",
                    format!("field '{shown}': expected an offset ≥ 0, found {off}"),
                );
            }
            let offset = off as usize;
            let bytes = offset..offset.saturating_add(ty.size());
            if bytes.end > length {
                return ctx.err(
                    f.offset.span(),
                    "field.offset",
                    format!(
                        "field '{shown}' ({}) runs past the end of the {length}-byte frame",
                        show(&bytes)
                    ),
                );
            }
            if overlaps(&bytes, &(0..header.len())) {
                return ctx.err(
                    f.offset.span(),
                    "field.offset",
                    format!(
                        "field '{shown}' ({}) overlaps the header ({})",
                        show(&bytes),
                        show(&(0..header.len()))
                    ),
                );
            }
            if let Some(c) = &checksum {
                if overlaps(&bytes, &c.stored()) {
                    return ctx.err(
                        f.offset.span(),
                        "field.offset",
                        format!(
                            "field '{shown}' ({}) overlaps the stored checksum ({})",
                            show(&bytes),
                            show(&c.stored())
                        ),
                    );
                }
            }
            if let Some(g) = fields.iter().find(|g| overlaps(&g.bytes(), &bytes)) {
                return ctx.err(
                    f.offset.span(),
                    "field.offset",
                    format!(
                        "field '{shown}' ({}) overlaps field '{}' ({})",
                        show(&bytes),
                        crate::io::escape_input(&g.name),
                        show(&g.bytes())
                    ),
                );
            }
            let endian = match &f.endian {
                Some(e) => parse_endian(&ctx, e, "field.endian")?,
                None => endian,
            };
            let scale = match &f.scale {
                Some(s) if !(s.get_ref().is_finite() && *s.get_ref() != 0.0) => {
                    return ctx.err(
                        s.span(),
                        "field.scale",
                        format!(
                            "field '{shown}': expected a finite, non-zero scale, found {}",
                            s.get_ref()
                        ),
                    )
                }
                s => s.as_ref().map(|s| *s.get_ref()),
            };
            fields.push(FieldSpec {
                name,
                offset,
                ty,
                endian,
                scale,
            });
        }
        let find = |n: &Spanned<String>, key: &str| -> Result<usize, FrameError> {
            let name = n.get_ref().trim();
            fields.iter().position(|f| f.name == name).map_or_else(
                || {
                    ctx.err(
                        n.span(),
                        key,
                        format!(
                            "no field '{}'; fields are: {}",
                            crate::io::escape_input(name),
                            fields
                                .iter()
                                .map(|f| f.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                },
                Ok,
            )
        };
        let default_field = match &raw.default {
            Some(d) => find(d, "default")?,
            None => 0,
        };
        let counter = match &raw.counter {
            None => None,
            Some(c) => {
                let c = c.get_ref();
                let i = find(&c.field, "counter.field")?;
                let f = &fields[i];
                if !f.ty.is_unsigned() || f.scale.is_some() {
                    return ctx.err(
                        c.field.span(),
                        "counter.field",
                        format!("the counter '{}' must be an unsigned integer field (u8, u16, u32) without a scale", crate::io::escape_input(&f.name)),
                    );
                }
                let m = *c.modulus.get_ref();
                if !(2..=1i64 << 32).contains(&m) {
                    return ctx.err(
                        c.modulus.span(),
                        "counter.modulus",
                        format!("expected a modulus of 2 to 2^32, found {m}"),
                    );
                }
                Some(CounterSpec {
                    field: i,
                    modulus: m as u64,
                })
            }
        };
        let name = raw
            .name
            .map_or_else(|| file.to_string(), |n| n.into_inner());
        Ok(FrameSpec {
            name,
            length,
            header,
            fields,
            checksum,
            counter,
            default_field,
            sample_rate_hz,
        })
    }

    /// A decoder for this format.
    pub fn decoder(&self) -> SpecDecoder {
        SpecDecoder::new(self.clone())
    }

    /// The field names, in column order.
    pub fn field_names(&self) -> Vec<String> {
        self.fields.iter().map(|f| f.name.clone()).collect()
    }

    /// One frame holding `values` (one per field, in order): the header,
    /// each field's raw value, the checksum; other bytes 0. A raw integer
    /// is `value / scale` rounded to the nearest integer and saturated to
    /// the type's range; a float is cast (f64 → f32 rounds). Decoding the
    /// frame gives `values` back when they are representable (integers
    /// within range, f32-exact values for f32 fields, and for scaled
    /// fields `raw × scale`). Test captures are made with it.
    ///
    /// # Panics
    /// If `values` does not hold one value per field.
    pub fn encode(&self, values: &[f64]) -> Vec<u8> {
        assert_eq!(values.len(), self.fields.len(), "one value per field");
        let mut f = vec![0u8; self.length];
        f[..self.header.len()].copy_from_slice(&self.header);
        for (spec, &v) in self.fields.iter().zip(values) {
            let raw = match spec.scale {
                Some(s) => v / s,
                None => v,
            };
            let be = spec.endian == Endian::Big;
            let b: Vec<u8> = match spec.ty {
                FieldType::I8 => (raw.round() as i8).to_be_bytes().to_vec(),
                FieldType::U8 => (raw.round() as u8).to_be_bytes().to_vec(),
                FieldType::I16 => pick(
                    be,
                    (raw.round() as i16).to_be_bytes(),
                    (raw.round() as i16).to_le_bytes(),
                ),
                FieldType::U16 => pick(
                    be,
                    (raw.round() as u16).to_be_bytes(),
                    (raw.round() as u16).to_le_bytes(),
                ),
                FieldType::I32 => pick(
                    be,
                    (raw.round() as i32).to_be_bytes(),
                    (raw.round() as i32).to_le_bytes(),
                ),
                FieldType::U32 => pick(
                    be,
                    (raw.round() as u32).to_be_bytes(),
                    (raw.round() as u32).to_le_bytes(),
                ),
                FieldType::F32 => pick(be, (raw as f32).to_be_bytes(), (raw as f32).to_le_bytes()),
                FieldType::F64 => pick(be, raw.to_be_bytes(), raw.to_le_bytes()),
            };
            f[spec.bytes()].copy_from_slice(&b);
        }
        if let Some(c) = &self.checksum {
            let v = checksum_of(c.kind, &f[c.range.clone()]);
            let be = c.endian == Endian::Big;
            let b: Vec<u8> = match c.kind.size() {
                1 => vec![v as u8],
                2 => pick(be, (v as u16).to_be_bytes(), (v as u16).to_le_bytes()),
                _ => pick(be, v.to_be_bytes(), v.to_le_bytes()),
            };
            f[c.stored()].copy_from_slice(&b);
        }
        f
    }
}

fn pick<const N: usize>(be: bool, b: [u8; N], l: [u8; N]) -> Vec<u8> {
    if be {
        b.to_vec()
    } else {
        l.to_vec()
    }
}
