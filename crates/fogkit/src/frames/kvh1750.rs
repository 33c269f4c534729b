//! The KVH 1750 IMU's 36-byte binary frame (layout in the
//! [module doc](super)): a [`FrameSpec`], and [`encode`] to make captures.

use super::binary::checksum_of;
use super::spec::{Checksum, ChecksumKind, CounterSpec, Endian, FieldSpec, FieldType, FrameSpec};
use super::SpecDecoder;

/// Bytes per frame.
pub const FRAME_LEN: usize = 36;
/// The header.
pub const HEADER: [u8; 4] = [0xFE, 0x81, 0xFF, 0x55];
/// The sequence counter's modulus (it counts 0 … 127).
pub const SEQUENCE_MODULUS: u8 = 128;
/// The columns, in order.
pub const FIELDS: [&str; 9] = [
    "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z", "status", "sequence", "temp",
];
/// The default field (the rate).
pub const DEFAULT_FIELD: &str = "gyro_z";

/// One frame's content.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kvh1750Frame {
    /// Gyro x, y, z (as sent).
    pub gyro: [f32; 3],
    /// Accelerometer x, y, z (as sent).
    pub accel: [f32; 3],
    /// Status byte.
    pub status: u8,
    /// Sequence number, 0–127 (encoded as given).
    pub sequence: u8,
    /// Temperature (as sent).
    pub temp: i16,
}

impl Kvh1750Frame {
    /// The decoded row: the values of [`FIELDS`] in order.
    pub fn values(&self) -> [f64; 9] {
        [
            f64::from(self.gyro[0]),
            f64::from(self.gyro[1]),
            f64::from(self.gyro[2]),
            f64::from(self.accel[0]),
            f64::from(self.accel[1]),
            f64::from(self.accel[2]),
            f64::from(self.status),
            f64::from(self.sequence),
            f64::from(self.temp),
        ]
    }
}

/// The 36 bytes of `frame`, CRC included: written out byte by byte (not
/// through [`spec`]), so that the tests check the spec against it.
///
/// # Examples
/// ```
/// use fogkit::frames::kvh1750::{encode, Kvh1750Frame, HEADER};
/// let b = encode(&Kvh1750Frame { gyro: [1.0, 0.0, 0.0], sequence: 5, temp: -2, ..Default::default() });
/// assert_eq!(b[..4], HEADER);
/// assert_eq!(b[4..8], 1.0f32.to_be_bytes());
/// assert_eq!((b[29], b[30], b[31]), (5, 0xFF, 0xFE));
/// ```
pub fn encode(frame: &Kvh1750Frame) -> [u8; FRAME_LEN] {
    let mut b = [0u8; FRAME_LEN];
    b[..4].copy_from_slice(&HEADER);
    for (i, v) in frame.gyro.iter().chain(frame.accel.iter()).enumerate() {
        b[4 + 4 * i..8 + 4 * i].copy_from_slice(&v.to_be_bytes());
    }
    b[28] = frame.status;
    b[29] = frame.sequence;
    b[30..32].copy_from_slice(&frame.temp.to_be_bytes());
    let crc = checksum_of(ChecksumKind::Crc32Mpeg2, &b[..32]);
    b[32..].copy_from_slice(&crc.to_be_bytes());
    b
}

/// The format as a [`FrameSpec`].
pub fn spec() -> FrameSpec {
    let mut fields = Vec::new();
    for (i, name) in FIELDS[..6].iter().enumerate() {
        fields.push(FieldSpec {
            name: name.to_string(),
            offset: 4 + 4 * i,
            ty: FieldType::F32,
            endian: Endian::Big,
            scale: None,
        });
    }
    for (name, offset, ty) in [
        ("status", 28, FieldType::U8),
        ("sequence", 29, FieldType::U8),
        ("temp", 30, FieldType::I16),
    ] {
        fields.push(FieldSpec {
            name: name.to_string(),
            offset,
            ty,
            endian: Endian::Big,
            scale: None,
        });
    }
    FrameSpec {
        name: "kvh1750".into(),
        length: FRAME_LEN,
        header: HEADER.to_vec(),
        fields,
        checksum: Some(Checksum {
            kind: ChecksumKind::Crc32Mpeg2,
            range: 0..32,
            at: 32,
            endian: Endian::Big,
        }),
        counter: Some(CounterSpec {
            field: 7,
            modulus: SEQUENCE_MODULUS as u64,
        }),
        default_field: 2,
        sample_rate_hz: None,
    }
}

/// A kvh1750 decoder.
pub fn decoder() -> SpecDecoder {
    SpecDecoder::new(spec())
}
