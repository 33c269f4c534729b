//! Unit tests of the decoders on hand-built frames: check values, layouts,
//! and the exact counts of the module doc.

use super::dsp3000::Dsp3000Decoder;
use super::kvh1750::{self, Kvh1750Frame};
use super::*;

/// A frame whose bytes hold no 0xFE outside the header (so a scan after a
/// corruption meets no false header start) unless `payload_header`.
fn kvh(seq: u8) -> Kvh1750Frame {
    Kvh1750Frame {
        gyro: [0.5, -0.25, 1e-3 * seq as f32],
        accel: [9.81, 0.0, -1.0],
        status: 0x77,
        sequence: seq,
        temp: 25,
    }
}

fn kvh_bytes(seqs: &[u8]) -> Vec<u8> {
    seqs.iter()
        .flat_map(|&s| kvh1750::encode(&kvh(s)))
        .collect()
}

/// Decode all of `data` in one push; rows and stats.
fn decode(d: &mut dyn FrameDecoder, data: &[u8]) -> (Vec<f64>, FrameStats) {
    let mut out = Vec::new();
    let a = d.push(data, &mut out);
    let b = d.finish(&mut out);
    assert_eq!(out.len(), (a + b) * d.fields().len());
    (out, d.stats().clone())
}

fn stats(
    frames: u64,
    bad: u64,
    resyncs: u64,
    skipped: u64,
    gaps: u64,
    tail: u64,
    bytes: usize,
) -> FrameStats {
    FrameStats {
        frames,
        bad_checksum: bad,
        resyncs,
        bytes_skipped: skipped,
        counter_gaps: gaps,
        truncated_tail: tail,
        malformed_lines: 0,
        bytes_in: bytes as u64,
    }
}

fn no_fe_after_header(b: &[u8]) -> bool {
    !b[4..].contains(&0xFE)
}

#[test]
fn check_values() {
    assert_eq!(ChecksumKind::Crc32Mpeg2.compute(b"123456789"), 0x0376_E6E7);
    assert_eq!(ChecksumKind::Crc16Ccitt.compute(b"123456789"), 0x29B1);
    assert_eq!(ChecksumKind::Sum8.compute(b"123456789"), 477 % 256);
    assert_eq!(ChecksumKind::Sum8Mod255.compute(b"123456789"), 477 % 255);
    assert_eq!(ChecksumKind::Xor8.compute(b"123456789"), 0x31);
    assert_eq!(ChecksumKind::Sum8Mod255.compute(&[255, 255, 1]), 1);
}

#[test]
fn kvh1750_layout_and_values() {
    let f = Kvh1750Frame {
        gyro: [1.5, -2.0, 0.1],
        accel: [f32::MAX, f32::MIN_POSITIVE, -0.0],
        status: 0x81,
        sequence: 127,
        temp: -300,
    };
    let b = kvh1750::encode(&f);
    assert_eq!(b[..4], [0xFE, 0x81, 0xFF, 0x55]);
    assert_eq!(b[12..16], 0.1f32.to_be_bytes());
    assert_eq!(b[28], 0x81);
    assert_eq!(b[29], 127);
    assert_eq!(b[30..32], (-300i16).to_be_bytes());
    let crc = ChecksumKind::Crc32Mpeg2.compute(&b[..32]);
    assert_eq!(b[32..], crc.to_be_bytes());
    // the spec's own encoder writes the same bytes
    assert_eq!(kvh1750::spec().encode(&f.values()), b);
    let mut d = decoder("kvh1750").unwrap();
    assert_eq!(d.fields(), kvh1750::FIELDS);
    assert_eq!(d.default_field(), "gyro_z");
    let (out, s) = decode(&mut *d, &b);
    assert_eq!(out, f.values());
    assert_eq!(out[2], 0.10000000149011612, "f32 widened exactly");
    assert_eq!(s, stats(1, 0, 0, 0, 0, 0, 36));
}

#[test]
fn kvh1750_garbage_before_between_and_after() {
    let frames = kvh_bytes(&[0, 1, 2]);
    assert!(frames.chunks(36).all(no_fe_after_header));
    let mut data = b"\x00\x81\xff\x55hello".to_vec(); // 9 bytes, no 0xFE
    data.extend_from_slice(&frames[..72]);
    data.extend_from_slice(b"xyz");
    data.extend_from_slice(&frames[72..]);
    data.extend_from_slice(b"tail"); // no header prefix: not a truncated frame
    let mut d = kvh1750::decoder();
    let (out, s) = decode(&mut d, &data);
    assert_eq!(out.len(), 27);
    assert_eq!(s, stats(3, 0, 2, 9 + 3 + 4, 0, 0, data.len()));
}

#[test]
fn kvh1750_truncated_frame_in_the_middle() {
    let f = kvh_bytes(&[0, 1, 2]);
    let mut data = f[..36].to_vec();
    data.extend_from_slice(&f[36..56]); // frame 1 cut after 20 bytes
    data.extend_from_slice(&f[72..]);
    let (out, s) = decode(&mut kvh1750::decoder(), &data);
    assert_eq!(out[7], 0.0);
    assert_eq!(out[16], 2.0);
    // the cut frame is a candidate (36 bytes follow its header) that fails
    assert_eq!(s, stats(2, 1, 1, 20, 1, 0, data.len()));
}

#[test]
fn kvh1750_truncated_tail() {
    let f = kvh_bytes(&[0, 1]);
    for (cut, tail) in [(10usize, 1u64), (1, 1), (2, 1), (4, 1), (35, 1)] {
        let data = &f[..36 + cut];
        let (_, s) = decode(&mut kvh1750::decoder(), data);
        assert_eq!(
            s,
            stats(1, 0, 0, cut as u64, 0, tail, data.len()),
            "cut {cut}"
        );
    }
    // a tail that is not a header prefix is garbage, not a truncated frame
    let mut data = f[..36].to_vec();
    data.extend_from_slice(&[0xFE, 0x81, 0x00]);
    let (_, s) = decode(&mut kvh1750::decoder(), &data);
    assert_eq!(s, stats(1, 0, 0, 3, 0, 0, data.len()));
}

#[test]
fn kvh1750_bad_crc_and_header_in_payload() {
    let mut a = kvh(0);
    a.gyro[0] = f32::from_bits(0xFE81_FF55); // the header pattern, in the payload
    let mut data = kvh1750::encode(&a).to_vec();
    data.extend_from_slice(&kvh_bytes(&[1]));
    // intact: the pattern inside frame 0 is never looked at
    let (out, s) = decode(&mut kvh1750::decoder(), &data);
    assert_eq!(
        out[0].to_bits(),
        f64::from(f32::from_bits(0xFE81_FF55)).to_bits()
    );
    assert_eq!(s, stats(2, 0, 0, 0, 0, 0, 72));
    // frame 0's CRC broken: its candidate fails, then the pattern at byte 4
    // is a second candidate (spanning into frame 1) that fails too
    let mut bad = data.clone();
    bad[33] ^= 0x10;
    assert!(!bad[8..36].contains(&0xFE) || bad[8..36].windows(4).all(|w| w != kvh1750::HEADER));
    let (out, s) = decode(&mut kvh1750::decoder(), &bad);
    assert_eq!(out[7], 1.0);
    assert_eq!(s, stats(1, 2, 1, 36, 0, 0, 72));
}

#[test]
fn kvh1750_bad_crc_one_frame() {
    let mut data = kvh_bytes(&[5, 6, 7]);
    data[36 + 10] ^= 0x01; // a payload bit of frame 6
    let (out, s) = decode(&mut kvh1750::decoder(), &data);
    assert_eq!((out[7], out[16]), (5.0, 7.0));
    assert_eq!(s, stats(2, 1, 1, 36, 1, 0, data.len()));
    // a broken header: no candidate at all
    let mut data = kvh_bytes(&[5, 6, 7]);
    data[37] ^= 0x01;
    let (_, s) = decode(&mut kvh1750::decoder(), &data);
    assert_eq!(s, stats(2, 0, 1, 36, 1, 0, data.len()));
}

#[test]
fn kvh1750_counter_wraps_and_gaps() {
    let (_, s) = decode(&mut kvh1750::decoder(), &kvh_bytes(&[126, 127, 0, 1]));
    assert_eq!(s.counter_gaps, 0);
    // 3 → 5 (one lost), 5 → 5 (a repeat), 5 → 0 (four lost): three gaps
    let (_, s) = decode(&mut kvh1750::decoder(), &kvh_bytes(&[2, 3, 5, 5, 0]));
    assert_eq!(s.counter_gaps, 3);
    // a loss of exactly 128 frames is not seen
    let (_, s) = decode(&mut kvh1750::decoder(), &kvh_bytes(&[9, 10]));
    assert_eq!(s.counter_gaps, 0);
}

#[test]
fn any_split_gives_the_same_rows_and_counts() {
    let mut data = b"junk\xfe\x81".to_vec();
    data.extend_from_slice(&kvh_bytes(&[0, 1, 2, 3]));
    data[4 + 36 + 36 + 12] ^= 0x40; // frame 2 bad
    data.extend_from_slice(&kvh_bytes(&[4])[..30]);
    let whole = decode(&mut kvh1750::decoder(), &data);
    for step in [1, 2, 3, 7, 35, 36, 37, 100] {
        let mut d = kvh1750::decoder();
        let mut out = Vec::new();
        let mut offsets = Vec::new();
        for c in data.chunks(step) {
            d.push(c, &mut out);
            offsets.extend_from_slice(d.frame_offsets());
        }
        d.finish(&mut out);
        assert_eq!((out, d.stats().clone()), whole, "step {step}");
        assert_eq!(offsets, [6, 42, 114], "step {step}");
    }
    assert_eq!(whole.1, stats(3, 1, 2, 6 + 36 + 30, 1, 1, data.len()));
}

#[test]
fn dsp3000_lines() {
    let data = b"0.5 1\r\n-1.25e-3 0\r\n  7 1  \r\nbanner v1.2\r\n3 2\r\n\r\n4 1\n12.5 1\r\n9 1";
    let mut d = Dsp3000Decoder::new();
    assert_eq!(d.fields(), ["rate", "status"]);
    let (out, s) = decode(&mut d, data);
    assert_eq!(
        out,
        [0.5, 1.0, -1.25e-3, 0.0, 7.0, 1.0, 4.0, 1.0, 12.5, 1.0]
    );
    let skipped = b"banner v1.2\r\n3 2\r\n\r\n".len() + 3;
    assert_eq!(
        s,
        FrameStats {
            frames: 5,
            resyncs: 1,
            bytes_skipped: skipped as u64,
            truncated_tail: 1,
            malformed_lines: 3,
            bytes_in: data.len() as u64,
            ..Default::default()
        }
    );
    // any split
    for step in [1, 2, 5, 13] {
        let mut d = Dsp3000Decoder::new();
        let mut o = Vec::new();
        let mut offsets = Vec::new();
        for c in data.chunks(step) {
            d.push(c, &mut o);
            offsets.extend_from_slice(d.frame_offsets());
        }
        d.finish(&mut o);
        assert_eq!((o, d.stats().clone()), (out.clone(), s.clone()));
        assert_eq!(offsets, [0, 7, 19, 48, 52]);
    }
}

#[test]
fn dsp3000_malformed_and_long_lines() {
    let long = format!("{} 1\r\n", "1".repeat(200));
    let mut data = long.clone().into_bytes();
    data.extend_from_slice(b"nan 1\r\n1 1 1\r\n0x10 1\r\n2 1\r\n");
    let (out, s) = decode(&mut Dsp3000Decoder::new(), &data);
    assert_eq!(out, [2.0, 1.0]);
    assert_eq!(s.malformed_lines, 4);
    assert_eq!(s.bytes_skipped, data.len() as u64 - 5);
    assert_eq!((s.resyncs, s.truncated_tail), (1, 0));
    for step in [1, 3, 64] {
        let mut d = Dsp3000Decoder::new();
        let mut o = Vec::new();
        for c in data.chunks(step) {
            d.push(c, &mut o);
        }
        d.finish(&mut o);
        assert_eq!(d.stats(), &s);
    }
    assert_eq!(dsp3000::encode(1e-7, false), b"1e-7 0\r\n");
}

fn spec_err(text: &str) -> String {
    FrameSpec::parse(text, "s.toml").unwrap_err().to_string()
}

const GOOD: &str = "length = 6\nheader = [0xAA, 0x55]\n\
[[field]]\nname = \"x\"\noffset = 2\ntype = \"i16\"\n\
[checksum]\ntype = \"sum8\"\nrange = [0, 5]\nat = 5\n";

#[test]
fn spec_errors_name_line_and_key() {
    assert!(FrameSpec::parse(GOOD, "s.toml").is_ok());
    let cases: &[(&str, &str)] = &[
        ("length = 6\nheader = [0xAA\n", "s.toml:2: key 'header': invalid frame spec"),
        ("lenght = 6\nheader = [1]\n", "s.toml:1: key 'lenght': invalid frame spec: unknown field `lenght`"),
        ("length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"i24\"\n", "s.toml:6: key 'field.type': unknown type 'i24' for field 'x'"),
        ("length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 4\ntype = \"i32\"\n", "s.toml:5: key 'field.offset': field 'x' (bytes 4..8) runs past the end of the 6-byte frame"),
        ("length = 6\nheader = [1, 2]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"u8\"\n", "s.toml:5: key 'field.offset': field 'x' (byte 1) overlaps the header (bytes 0..2)"),
        ("length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"u8\"\n[checksum]\ntype = \"crc16-ccitt\"\nrange = [0, 9]\nat = 4\n", "s.toml:9: key 'checksum.range': [0, 9] is not a non-empty range of bytes inside the 6-byte frame"),
        ("length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"u8\"\n[checksum]\ntype = \"crc16-ccitt\"\nrange = [0, 5]\nat = 4\n", "s.toml:9: key 'checksum.range': the range bytes 0..5 contains the stored checksum (bytes 4..6)"),
        ("length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"u8\"\n[checksum]\ntype = \"crc32-mpeg2\"\nat = 3\n", "s.toml:9: key 'checksum.at': the 4-byte crc32-mpeg2 at byte 3 runs past the end of the 6-byte frame"),
        ("length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"u8\"\n[checksum]\ntype = \"md5\"\n", "s.toml:8: key 'checksum.type': unknown checksum 'md5'"),
        ("length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"u16\"\n[[field]]\nname = \"y\"\noffset = 2\ntype = \"u8\"\n", "s.toml:9: key 'field.offset': field 'y' (byte 2) overlaps field 'x' (bytes 1..3)"),
        ("length = 6\nheader = [1]\ndefault = \"z\"\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"u8\"\n", "s.toml:3: key 'default': no field 'z'; fields are: x"),
        ("length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = 1\ntype = \"f32\"\n[counter]\nfield = \"x\"\nmodulus = 16\n", "s.toml:8: key 'counter.field': the counter 'x' must be an unsigned integer field"),
        ("length = 6\nheader = [300]\n", "s.toml:2: key 'header': expected bytes 0 to 255"),
        ("length = 0\nheader = [1]\n", "s.toml:1: key 'length': expected a frame length of 1 to 65536 bytes, found 0"),
        ("length = 6\nheader = [1]\n[[field]]\nname = \"x\"\noffset = \"two\"\ntype = \"u8\"\n", "s.toml:5: key 'field.offset': invalid frame spec: invalid type"),
        ("length = 6\nheader = [1]\n[[field]]\nname = \"index\"\noffset = 1\ntype = \"u8\"\n", "s.toml:4: key 'field.name': 'index' cannot be a column name"),
    ];
    for (text, want) in cases {
        let e = spec_err(text);
        assert!(e.starts_with(want), "{text:?}\n got: {e}\nwant: {want}");
        assert!(!e.contains('\n'), "{e}");
    }
}

#[test]
fn spec_decodes_what_it_encodes_for_every_type_and_checksum() {
    for kind in [
        "sum8",
        "sum8-mod255",
        "xor8",
        "crc16-ccitt",
        "crc32-mpeg2",
        "none",
    ] {
        for endian in ["big", "little"] {
            let text = format!(
                "length = 32\nheader = [0x10, 0x02]\nendian = \"{endian}\"\n\
                 [[field]]\nname = \"a\"\noffset = 2\ntype = \"i8\"\n\
                 [[field]]\nname = \"b\"\noffset = 3\ntype = \"u8\"\n\
                 [[field]]\nname = \"c\"\noffset = 4\ntype = \"i16\"\n\
                 [[field]]\nname = \"d\"\noffset = 6\ntype = \"u16\"\n\
                 [[field]]\nname = \"e\"\noffset = 8\ntype = \"i32\"\nscale = 0.5\n\
                 [[field]]\nname = \"f\"\noffset = 12\ntype = \"u32\"\n\
                 [[field]]\nname = \"g\"\noffset = 16\ntype = \"f32\"\nendian = \"little\"\n\
                 [[field]]\nname = \"h\"\noffset = 20\ntype = \"f64\"\n\
                 [checksum]\ntype = \"{kind}\"\nrange = [2, 28]\nat = 28\nendian = \"{endian}\"\n"
            );
            let spec = FrameSpec::parse(&text, "t.toml").unwrap();
            let v = [
                -128.0,
                255.0,
                -32768.0,
                65535.0,
                -1.5,
                4294967295.0,
                0.25,
                -1e300,
            ];
            let mut data = spec.encode(&v);
            data.extend(spec.encode(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]));
            let (out, s) = decode(&mut spec.decoder(), &data);
            assert_eq!(out[..8], v, "{kind} {endian}");
            assert_eq!(out[8..], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
            assert_eq!(s.frames, 2);
            if kind != "none" {
                data[9] ^= 4;
                let (_, s) = decode(&mut spec.decoder(), &data);
                assert_eq!((s.frames, s.bad_checksum), (1, 1), "{kind} {endian}");
            }
        }
    }
}

#[test]
fn example_spec_fog38400() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/frames/fog38400.toml"
    );
    let mut d = decoder(path).unwrap();
    assert_eq!(d.fields(), ["rate", "temp", "counter"]);
    assert_eq!(d.default_field(), "rate");
    assert_eq!(d.sample_rate_hz(), Some(200.0));
    let spec = FrameSpec::parse(&std::fs::read_to_string(path).unwrap(), path).unwrap();
    assert_eq!(spec.length, 10);
    // rate 0.012345 deg/s = raw 12345, 23.5 degC = raw 2350, counters 254, 255, 0
    let mut data = Vec::new();
    for c in [254.0, 255.0, 0.0] {
        data.extend(spec.encode(&[0.012345, 23.5, c]));
    }
    assert_eq!(
        data[..10],
        [0xAA, 0x55, 0, 0, 0x30, 0x39, 0x09, 0x2E, 254, {
            let s: u32 = [0u32, 0, 0x30, 0x39, 0x09, 0x2E, 254].iter().sum();
            (s % 256) as u8
        }]
    );
    let (out, s) = decode(&mut *d, &data);
    assert_eq!(out[..3], [12345.0 * 1e-6, 2350.0 * 0.01, 254.0]);
    assert_eq!(s, stats(3, 0, 0, 0, 0, 0, 30));
}

#[test]
fn decoder_names() {
    assert!(decoder("KVH1750").is_ok());
    let e = decoder("kvh").err().unwrap().to_string();
    assert_eq!(
        e,
        "unknown frame format 'kvh': expected kvh1750, dsp3000 or a SPEC.toml file"
    );
    let e = decoder("/nonexistent/x.toml").err().unwrap().to_string();
    assert!(
        e.starts_with("/nonexistent/x.toml: cannot open frame spec: "),
        "{e}"
    );
}

#[test]
fn reader_reads_in_chunks() {
    let data = kvh_bytes(&[0, 1, 2, 3, 4]);
    let mut r = FrameReader::with_chunk(&data[..], "x", Box::new(kvh1750::decoder()), 7);
    let mut out = Vec::new();
    let mut calls = 0;
    while r.read_frames(&mut out).unwrap() > 0 {
        calls += 1;
    }
    assert_eq!(calls, 5);
    assert_eq!(out.len(), 45);
    assert_eq!(r.bytes_read(), 180);
    assert_eq!(r.stats().frames, 5);
}
