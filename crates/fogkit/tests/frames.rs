//! Property tests of the frame decoders (issue 10 item 5): encode → decode
//! round trips for random frames of each format and any split of the
//! input; random corruption (bit flips, dropped and inserted bytes) never
//! panics, never yields a frame that was not sent (every decoded frame is
//! one of the encoded ones, in order), recovers every frame whose bytes
//! are intact and untouched by a corruption, with the exact counts of the
//! module doc where the corruption model fixes them.

use fogkit::frames::dsp3000::{self, Dsp3000Decoder};
use fogkit::frames::kvh1750::{self, Kvh1750Frame};
use fogkit::frames::{FrameDecoder, FrameSpec, FrameStats};
use proptest::prelude::*;

fn kvh_frame() -> impl Strategy<Value = Kvh1750Frame> {
    (
        prop::array::uniform3(any::<u32>()),
        prop::array::uniform3(-1e3f32..1e3),
        any::<u8>(),
        any::<i16>(),
    )
        .prop_map(|(g, accel, status, temp)| Kvh1750Frame {
            // any bit pattern that is a number (NaN bits are not equal to themselves)
            gyro: g.map(|b| {
                let v = f32::from_bits(b);
                if v.is_nan() {
                    0.0
                } else {
                    v
                }
            }),
            accel,
            status,
            sequence: 0,
            temp,
        })
}

/// Split `data` at the given fractions and feed it.
fn feed(d: &mut dyn FrameDecoder, data: &[u8], cuts: &[usize]) -> Vec<f64> {
    let mut out = Vec::new();
    let mut at = 0;
    let mut cuts: Vec<usize> = cuts.iter().map(|c| c % (data.len() + 1)).collect();
    cuts.sort_unstable();
    for c in cuts {
        d.push(&data[at..c.max(at)], &mut out);
        at = c.max(at);
    }
    d.push(&data[at..], &mut out);
    d.finish(&mut out);
    out
}

fn rows(out: &[f64], nf: usize) -> Vec<Vec<u64>> {
    out.chunks(nf)
        .map(|r| r.iter().map(|v| v.to_bits()).collect())
        .collect()
}

/// Is `sub` a subsequence of `all`?
fn subsequence<T: PartialEq>(sub: &[T], all: &[T]) -> bool {
    let mut it = all.iter();
    sub.iter().all(|s| it.any(|a| a == s))
}

/// The test spec: every integer type, a CRC-16, a counter of modulus 64.
const SPEC: &str = "length = 20\nheader = [0xA5, 0x5A, 0x17]\n\
    [[field]]\nname = \"a\"\noffset = 3\ntype = \"i32\"\nscale = 0.001\n\
    [[field]]\nname = \"b\"\noffset = 7\ntype = \"u16\"\nendian = \"little\"\n\
    [[field]]\nname = \"c\"\noffset = 9\ntype = \"i8\"\n\
    [[field]]\nname = \"n\"\noffset = 10\ntype = \"u8\"\n\
    [[field]]\nname = \"f\"\noffset = 11\ntype = \"f32\"\n\
    [checksum]\ntype = \"crc16-ccitt\"\nrange = [3, 18]\nat = 18\n\
    [counter]\nfield = \"n\"\nmodulus = 64\n";

/// One corruption of a frame.
#[derive(Debug, Clone)]
enum Damage {
    Flip(usize, u8),
    Drop(usize),
    Insert(usize, u8),
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (0usize..1000, 0u8..8).prop_map(|(p, b)| Damage::Flip(p, b)),
        (0usize..1000).prop_map(Damage::Drop),
        (0usize..1000, any::<u8>()).prop_map(|(p, b)| Damage::Insert(p, b)),
    ]
}

/// The capture of `encoded` frames with damage applied to the frames
/// `hits` name (a damaged frame is kept only between undamaged ones);
/// returns the bytes, the indices of the frames whose bytes are still
/// intact and contiguous, and the expected resync count: intact frames
/// that come right after bytes that are not part of an intact frame (a
/// byte inserted before or after a frame leaves the frame intact).
fn corrupt(encoded: &[Vec<u8>], hits: &[(usize, Damage)]) -> (Vec<u8>, Vec<usize>, u64) {
    let inserted = |f: &[u8], p: usize, b: u8| {
        let mut g = f.to_vec();
        g.insert(p % (f.len() + 1), b);
        g
    };
    let n = encoded.len();
    let mut dmg: Vec<Option<Damage>> = vec![None; n];
    for (i, d) in hits {
        let i = i % n;
        if (i == 0 || dmg[i - 1].is_none()) && (i + 1 == n || dmg[i + 1].is_none()) {
            dmg[i] = Some(d.clone());
        }
    }
    let mut out = Vec::new();
    let mut intact = Vec::new();
    let mut resyncs = 0;
    let mut junk = false;
    for (i, (f, d)) in encoded.iter().zip(&dmg).enumerate() {
        let mut frame_ok = |out: &mut Vec<u8>, junk: &mut bool| {
            out.extend_from_slice(f);
            intact.push(i);
            if *junk {
                resyncs += 1;
                *junk = false;
            }
        };
        match d {
            None => frame_ok(&mut out, &mut junk),
            // an inserted byte that leaves the frame's bytes whole: at
            // either end, or next to a copy of itself there (inserting
            // the header's FE after the first FE is inserting it before)
            Some(Damage::Insert(p, b)) if inserted(f, *p, *b)[1..] == f[..] => {
                out.push(*b);
                junk = true;
                frame_ok(&mut out, &mut junk);
            }
            Some(Damage::Insert(p, b)) if inserted(f, *p, *b)[..f.len()] == f[..] => {
                frame_ok(&mut out, &mut junk);
                out.push(*b);
                junk = true;
            }
            // a dropped byte that the next frame's first byte puts back
            // (the frame's bytes from it on are a run of that byte: kvh1750's
            // FE, or a spec frame whose CRC ends in its header's A5): the
            // frame reads whole and the next one loses its header byte;
            // not applied (the model keeps a damaged frame between intact
            // ones)
            Some(Damage::Drop(p))
                if {
                    let q = p % f.len();
                    let last = f[f.len() - 1];
                    f[q..f.len() - 1] == f[q + 1..]
                        && encoded.get(i + 1).is_some_and(|g| g[0] == last)
                } =>
            {
                frame_ok(&mut out, &mut junk)
            }
            Some(dm) => {
                let mut f = f.clone();
                match dm {
                    Damage::Flip(p, b) => {
                        let p = p % f.len();
                        f[p] ^= 1 << b;
                    }
                    Damage::Drop(p) => {
                        f.remove(p % f.len());
                    }
                    Damage::Insert(p, b) => f.insert(p % (f.len() + 1), *b),
                }
                out.extend_from_slice(&f);
                junk = true;
            }
        }
    }
    (out, intact, resyncs)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn kvh1750_round_trip_any_split(
        frames in prop::collection::vec(kvh_frame(), 1..40),
        cuts in prop::collection::vec(0usize..2000, 0..6),
    ) {
        let frames: Vec<Kvh1750Frame> = frames.into_iter().enumerate()
            .map(|(i, mut f)| { f.sequence = (i % 128) as u8; f }).collect();
        let data: Vec<u8> = frames.iter().flat_map(kvh1750::encode).collect();
        let mut d = kvh1750::decoder();
        let out = feed(&mut d, &data, &cuts);
        let want: Vec<f64> = frames.iter().flat_map(|f| f.values()).collect();
        prop_assert_eq!(rows(&out, 9), rows(&want, 9));
        prop_assert_eq!(d.stats(), &FrameStats { frames: frames.len() as u64, bytes_in: data.len() as u64, ..Default::default() });
    }

    #[test]
    fn spec_round_trip_any_split(
        raw in prop::collection::vec((any::<i32>(), any::<u16>(), any::<i8>(), -1e6f32..1e6), 1..40),
        cuts in prop::collection::vec(0usize..1000, 0..6),
    ) {
        let spec = FrameSpec::parse(SPEC, "t.toml").unwrap();
        let vals: Vec<[f64; 5]> = raw.iter().enumerate()
            .map(|(i, &(a, b, c, f))| [a as f64 * 0.001, b as f64, c as f64, (i % 64) as f64, f as f64])
            .collect();
        let data: Vec<u8> = vals.iter().flat_map(|v| spec.encode(v)).collect();
        let mut d = spec.decoder();
        let out = feed(&mut d, &data, &cuts);
        let want: Vec<f64> = vals.iter().flatten().copied().collect();
        prop_assert_eq!(rows(&out, 5), rows(&want, 5));
        prop_assert_eq!(d.stats().frames, vals.len() as u64);
        prop_assert_eq!(d.stats().counter_gaps, 0);
    }

    #[test]
    fn dsp3000_round_trip_any_split(
        lines in prop::collection::vec((-1e3f64..1e3, any::<bool>()), 1..60),
        cuts in prop::collection::vec(0usize..2000, 0..6),
    ) {
        let data: Vec<u8> = lines.iter().flat_map(|&(r, g)| dsp3000::encode(r, g)).collect();
        let mut d = Dsp3000Decoder::new();
        let out = feed(&mut d, &data, &cuts);
        let want: Vec<f64> = lines.iter().flat_map(|&(r, g)| [r, if g { 1.0 } else { 0.0 }]).collect();
        prop_assert_eq!(rows(&out, 2), rows(&want, 2));
        prop_assert_eq!(d.stats().frames, lines.len() as u64);
        prop_assert_eq!(d.stats().bytes_skipped, 0);
    }

    /// Damaged frames, each between intact ones: exactly the intact frames
    /// come out, in order; the counts follow (module doc).
    #[test]
    fn kvh1750_corruption_recovers_every_intact_frame(
        frames in prop::collection::vec(kvh_frame(), 2..60),
        hits in prop::collection::vec((0usize..60, damage()), 0..12),
        cuts in prop::collection::vec(0usize..3000, 0..4),
    ) {
        let frames: Vec<Kvh1750Frame> = frames.into_iter().enumerate()
            .map(|(i, mut f)| { f.sequence = (i % 128) as u8; f }).collect();
        let encoded: Vec<Vec<u8>> = frames.iter().map(|f| kvh1750::encode(f).to_vec()).collect();
        let (data, intact, resyncs) = corrupt(&encoded, &hits);
        let mut d = kvh1750::decoder();
        let out = feed(&mut d, &data, &cuts);
        let got = rows(&out, 9);
        let want: Vec<Vec<u64>> = intact.iter().map(|&i| frames[i].values().iter().map(|v| v.to_bits()).collect()).collect();
        // every intact frame is recovered, and nothing else (CRC-32: a false
        // frame would need a 2^-32 chance)
        prop_assert_eq!(&got, &want);
        let s = d.stats();
        prop_assert_eq!(s.bytes_skipped, (data.len() - 36 * intact.len()) as u64);
        prop_assert_eq!(s.bytes_in, data.len() as u64);
        prop_assert_eq!(s.resyncs, resyncs);
        // the counter jumps wherever an intact frame does not follow the one before
        let gaps = intact.windows(2).filter(|w| w[1] != w[0] + 1).count() as u64;
        prop_assert_eq!(s.counter_gaps, gaps);
        prop_assert!(s.truncated_tail <= 1);
        if data.len() >= 36 && data[data.len() - 36..] == encoded[encoded.len() - 1][..] {
            prop_assert_eq!(s.truncated_tail, 0);
        }
    }

    /// The same with the CRC-16 spec and a counter of modulus 64.
    #[test]
    fn spec_corruption_recovers_every_intact_frame(
        raw in prop::collection::vec((any::<i32>(), any::<u16>(), -1e6f32..1e6), 2..60),
        hits in prop::collection::vec((0usize..60, damage()), 0..12),
    ) {
        let spec = FrameSpec::parse(SPEC, "t.toml").unwrap();
        let vals: Vec<[f64; 5]> = raw.iter().enumerate()
            .map(|(i, &(a, b, f))| [a as f64 * 0.001, b as f64, -3.0, (i % 64) as f64, f as f64])
            .collect();
        let encoded: Vec<Vec<u8>> = vals.iter().map(|v| spec.encode(v)).collect();
        let (data, intact, _) = corrupt(&encoded, &hits);
        let mut d = spec.decoder();
        let out = feed(&mut d, &data, &[]);
        let got = rows(&out, 5);
        let all: Vec<Vec<u64>> = vals.iter().map(|v| v.iter().map(|x| x.to_bits()).collect()).collect();
        let want: Vec<Vec<u64>> = intact.iter().map(|&i| all[i].clone()).collect();
        // with a 16-bit CRC a damaged frame passes its check by chance
        // (2^-16 a damaged frame: about once in a hundred runs of these
        // cases); such a false frame was not sent, and it may take the
        // first bytes of the intact frame after it. Every other frame that
        // comes out was sent, in order, and every intact frame comes out
        // unless a false frame took it.
        let (real, false_frames): (Vec<Vec<u64>>, Vec<Vec<u64>>) =
            got.iter().cloned().partition(|g| all.contains(g));
        let damaged = (0..vals.len()).filter(|i| !intact.contains(i)).count();
        prop_assert!(false_frames.len() <= damaged);
        prop_assert!(subsequence(&real, &all));
        let missing = want.iter().filter(|w| !real.contains(w)).count();
        prop_assert!(missing <= false_frames.len(), "{} intact frames lost", missing);
        prop_assert_eq!(d.stats().frames, got.len() as u64);
        prop_assert_eq!(d.stats().bytes_skipped, (data.len() - 20 * got.len()) as u64);
    }

    /// Arbitrary bytes: no panic, the byte balance holds, and every frame
    /// decoded has a valid CRC (re-encoding it gives its bytes).
    #[test]
    fn arbitrary_bytes_never_panic(
        data in prop::collection::vec(any::<u8>(), 0..600),
        seeds in prop::collection::vec(kvh_frame(), 0..4),
    ) {
        let mut data = data;
        for (k, f) in seeds.iter().enumerate() {
            let at = (k * 97) % (data.len() + 1);
            let b = kvh1750::encode(f);
            data.splice(at..at, b.iter().copied());
        }
        let mut d = kvh1750::decoder();
        let out = feed(&mut d, &data, &[13, 101]);
        let s = d.stats().clone();
        prop_assert_eq!(s.bytes_in, data.len() as u64);
        prop_assert_eq!(s.bytes_in, s.frames * 36 + s.bytes_skipped);
        for r in out.chunks(9) {
            let f = Kvh1750Frame {
                gyro: [r[0] as f32, r[1] as f32, r[2] as f32],
                accel: [r[3] as f32, r[4] as f32, r[5] as f32],
                status: r[6] as u8,
                sequence: r[7] as u8,
                temp: r[8] as i16,
            };
            let b = kvh1750::encode(&f);
            prop_assert!(data.windows(36).any(|w| w == b), "a decoded frame that is not in the input");
        }
        let mut dd = Dsp3000Decoder::new();
        feed(&mut dd, &data, &[7]);
        let s = dd.stats();
        prop_assert!(s.bytes_skipped <= data.len() as u64);
    }
}
