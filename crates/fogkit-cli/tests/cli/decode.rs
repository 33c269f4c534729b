//! `fogkit decode` and `--frame` on the reading commands (issue 10): exact
//! values and counts of generated captures, and every bad input.

use super::common::*;
use fogkit::frames::kvh1750::{self, Kvh1750Frame};
use fogkit::frames::FrameSpec;
use std::fs;

const SPEC: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/frames/fog38400.toml"
);

/// `n` frames with gyro rates from the test signal (in LSB-like units),
/// sequence counting from 0.
fn frames(n: usize, seed: u64) -> Vec<Kvh1750Frame> {
    let x = signal(n, seed, &[n / 3, n / 2]);
    let mut rng = Rng::new(seed + 1);
    (0..n)
        .map(|i| Kvh1750Frame {
            gyro: [
                (rng.normal() * 1e-4) as f32,
                (rng.normal() * 1e-4) as f32,
                x[i] as f32,
            ],
            accel: [0.01, -0.02, -9.81 + (rng.normal() * 1e-3) as f32],
            status: if i == 7 { 0x70 } else { 0x77 },
            sequence: (i % 128) as u8,
            temp: 20 + (i / 100) as i16,
        })
        .collect()
}

fn capture(f: &[Kvh1750Frame]) -> Vec<u8> {
    f.iter().flat_map(kvh1750::encode).collect()
}

/// The decoded CSV's rows as numbers, checked against `want` bit for bit.
fn check_rows(csv: &Csv, want: &[Kvh1750Frame]) {
    assert_eq!(
        csv.header.join(","),
        "index,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z,status,sequence,temp"
    );
    assert_eq!(csv.rows.len(), want.len());
    for (i, (row, f)) in csv.rows.iter().zip(want).enumerate() {
        assert_eq!(row[0], i.to_string());
        for (cell, v) in row[1..].iter().zip(f.values()) {
            let got: f64 = cell.parse().expect("a number");
            assert_eq!(got.to_bits(), v.to_bits(), "row {i}: {cell} for {v:?}");
        }
    }
}

#[test]
fn decode_kvh1750_exact_values_and_counts() {
    let d = tmp();
    let f = frames(3000, 1);
    let mut cap = b"\x00\x81boot".to_vec(); // 6 bytes of garbage
    let mut kept = Vec::new();
    for (i, fr) in f.iter().enumerate() {
        let mut b = kvh1750::encode(fr);
        if i == 1000 {
            b[20] ^= 0x04; // a bad CRC
        } else {
            kept.push(*fr);
        }
        cap.extend_from_slice(&b);
    }
    cap.extend_from_slice(&kvh1750::encode(&f[0])[..17]); // a truncated tail
    write(d.path(), "cap.bin", &cap);
    let r = ok(
        d.path(),
        &[
            "decode",
            "cap.bin",
            "--frame",
            "kvh1750",
            "-o",
            "out.csv",
            "--stats",
            "stats.json",
        ],
    );
    check_rows(&Csv::read(&d.path().join("out.csv")), &kept);
    let s = json(&d.path().join("stats.json"));
    assert_eq!(s["frames"], 2999);
    assert_eq!(
        s["bad_checksum"].as_u64().unwrap(),
        1 + extra_candidates(&cap, 6 + 36 * 1000)
    );
    assert_eq!(s["resyncs"], 2);
    assert_eq!(s["bytes_skipped"], 6 + 36 + 17);
    assert_eq!(s["counter_gaps"], 1);
    assert_eq!(s["truncated_tail"], 1);
    assert_eq!(s["bytes"], cap.len());
    assert!(
        r.stderr
            .starts_with("fogkit decode: cap.bin: kvh1750: 2999 frames"),
        "{}",
        r.stderr
    );
    assert_eq!(r.stderr.lines().count(), 1);
    // standard input to standard output, quietly: the same CSV
    let r = run_stdin(d.path(), &["decode", "-", "--frame", "kvh1750", "-q"], &cap);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stderr.is_empty());
    assert_eq!(r.stdout, fs::read(d.path().join("out.csv")).unwrap());
}

/// Header patterns inside the failed frame at `at` (each a further
/// failed candidate), so the expected count is exact for any data.
fn extra_candidates(cap: &[u8], at: usize) -> u64 {
    (at + 1..at + 36)
        .filter(|&p| cap.len() >= p + 36 && cap[p..p + 4] == kvh1750::HEADER)
        .count() as u64
}

#[test]
fn decode_dsp3000_and_a_spec() {
    let d = tmp();
    let text = "12.5 1\r\n-0.03125 0\r\ngarbage\r\n1e-7 1\r\n";
    write(d.path(), "dsp.txt", text);
    ok(
        d.path(),
        &[
            "decode", "dsp.txt", "--frame", "dsp3000", "-o", "dsp.csv", "--stats", "s.json", "-q",
        ],
    );
    assert_eq!(
        fs::read_to_string(d.path().join("dsp.csv")).unwrap(),
        "index,rate,status\n0,12.5,1\n1,-0.03125,0\n2,1e-7,1\n"
    );
    let s = json(&d.path().join("s.json"));
    assert_eq!(
        (
            s["frames"].as_u64(),
            s["malformed_lines"].as_u64(),
            s["resyncs"].as_u64()
        ),
        (Some(3), Some(1), Some(1))
    );
    assert_eq!(s["bytes_skipped"], 9);

    let spec = FrameSpec::parse(&fs::read_to_string(SPEC).unwrap(), SPEC).unwrap();
    let mut cap = Vec::new();
    for i in 0..300 {
        cap.extend(spec.encode(&[(i as f64 - 150.0) * 1e-3, 23.5, (i % 256) as f64]));
    }
    write(d.path(), "fog.bin", &cap);
    ok(
        d.path(),
        &[
            "decode", "fog.bin", "--frame", SPEC, "-o", "fog.csv", "--stats", "f.json", "-q",
        ],
    );
    let csv = Csv::read(&d.path().join("fog.csv"));
    assert_eq!(csv.header, ["index", "rate", "temp", "counter"]);
    assert_eq!(csv.col("rate")[0], -150000.0 * 1e-6);
    assert_eq!(csv.col("temp")[5], 2350.0 * 0.01);
    assert_eq!(json(&d.path().join("f.json"))["counter_gaps"], 0);
    // the spec gives the sample rate: no --sample-rate needed
    let r = ok(
        d.path(),
        &[
            "stats", "fog.bin", "--frame", SPEC, "--unit", "deg/s", "--json", "-q",
        ],
    );
    let j: serde_json::Value = serde_json::from_str(&r.stdout_str()).unwrap();
    assert_eq!(j["samples"], 300, "{j}");
}

#[test]
fn compensate_frames_equals_compensating_the_decoded_csv() {
    let d = tmp();
    let f = frames(6000, 3);
    write(d.path(), "cap.bin", capture(&f));
    ok(
        d.path(),
        &[
            "decode", "cap.bin", "--frame", "kvh1750", "-o", "dec.csv", "-q",
        ],
    );
    ok(
        d.path(),
        &[
            "compensate",
            "cap.bin",
            "--frame",
            "kvh1750",
            "--sample-rate",
            "1000",
            "-o",
            "a.csv",
            "--report",
            "a.json",
            "-q",
        ],
    );
    ok(
        d.path(),
        &[
            "compensate",
            "dec.csv",
            "--column",
            "gyro_z",
            "--sample-rate",
            "1000",
            "-o",
            "b.csv",
            "-q",
        ],
    );
    assert_eq!(
        fs::read(d.path().join("a.csv")).unwrap(),
        fs::read(d.path().join("b.csv")).unwrap()
    );
    let rep = json(&d.path().join("a.json"));
    assert_eq!(rep["input_report"]["frames"]["frames"], 6000);
    // another field by --column
    ok(
        d.path(),
        &[
            "compensate",
            "cap.bin",
            "--frame",
            "kvh1750",
            "--column",
            "accel_z",
            "--sample-rate",
            "1000",
            "-o",
            "c.csv",
            "-q",
        ],
    );
    ok(
        d.path(),
        &[
            "compensate",
            "dec.csv",
            "--column",
            "accel_z",
            "--sample-rate",
            "1000",
            "-o",
            "e.csv",
            "-q",
        ],
    );
    assert_eq!(
        fs::read(d.path().join("c.csv")).unwrap(),
        fs::read(d.path().join("e.csv")).unwrap()
    );
}

#[test]
fn decode_and_frame_bad_inputs() {
    let d = tmp();
    write(d.path(), "cap.bin", capture(&frames(50, 5)));
    write(d.path(), "noise.bin", vec![0x5Au8; 1000]);
    write(d.path(), "bad.toml", "length = 10\nheader = [0xAA, 0x55\n");
    write(d.path(), "over.toml", "length = 10\nheader = [0xAA, 0x55]\n[[field]]\nname = \"rate\"\noffset = 8\ntype = \"i32\"\n");
    write(
        d.path(),
        "key.toml",
        "length = 10\nheader = [0xAA]\nlenght = 3\n",
    );
    bad(
        d.path(),
        &["decode", "cap.bin", "--frame", "kvh1751", "-o", "o.csv"],
        &["unknown frame format 'kvh1751'", "kvh1750, dsp3000"],
    );
    bad(
        d.path(),
        &[
            "compensate",
            "cap.bin",
            "--frame",
            "nope",
            "--sample-rate",
            "1000",
            "-o",
            "o.csv",
        ],
        &["unknown frame format 'nope'"],
    );
    bad(
        d.path(),
        &["decode", "cap.bin", "--frame", "bad.toml", "-o", "o.csv"],
        &["bad.toml:2: key 'header': invalid frame spec"],
    );
    bad(
        d.path(),
        &["decode", "cap.bin", "--frame", "key.toml", "-o", "o.csv"],
        &["key.toml:3: key 'lenght'", "unknown field"],
    );
    bad(d.path(), &["decode", "cap.bin", "--frame", "over.toml", "-o", "o.csv", "--stats", "s.json"], &["over.toml:5: key 'field.offset': field 'rate' (bytes 8..12) runs past the end of the 10-byte frame"]);
    bad(
        d.path(),
        &[
            "stats",
            "cap.bin",
            "--frame",
            "over.toml",
            "--sample-rate",
            "1000",
        ],
        &["over.toml:5"],
    );
    bad(
        d.path(),
        &[
            "decode",
            "cap.bin",
            "--frame",
            "missing.toml",
            "-o",
            "o.csv",
        ],
        &["missing.toml: cannot open frame spec"],
    );
    bad(d.path(), &["compensate", "cap.bin", "--frame", "kvh1750", "--column", "gyro_w", "--sample-rate", "1000", "-o", "o.csv"], &["cap.bin: no column 'gyro_w'", "columns are: gyro_x, gyro_y, gyro_z, accel_x, accel_y, accel_z, status, sequence, temp"]);
    bad(
        d.path(),
        &[
            "allan",
            "cap.bin",
            "--frame",
            "kvh1750",
            "--format",
            "f32be",
            "--sample-rate",
            "1000",
            "-o",
            "o.csv",
        ],
        &["--format cannot be used with --frame kvh1750"],
    );
    bad(
        d.path(),
        &["compensate", "cap.bin", "--frame", "kvh1750", "-o", "o.csv"],
        &["cap.bin: --frame kvh1750: serial frames carry no time: give --sample-rate"],
    );
    bad(
        d.path(),
        &[
            "decode",
            "noise.bin",
            "--frame",
            "kvh1750",
            "-o",
            "o.csv",
            "--stats",
            "s.json",
        ],
        &["noise.bin: no valid kvh1750 frame in 1000 bytes (0 frames, 1000 bytes skipped)"],
    );
    bad(
        d.path(),
        &[
            "stats",
            "noise.bin",
            "--frame",
            "dsp3000",
            "--sample-rate",
            "10",
        ],
        &["noise.bin: no valid dsp3000 frame in 1000 bytes"],
    );
    bad(
        d.path(),
        &["decode", "absent.bin", "--frame", "kvh1750", "-o", "o.csv"],
        &["absent.bin: cannot open"],
    );
}

#[test]
fn frame_flag_is_documented() {
    let d = tmp();
    for cmd in ["compensate", "allan", "stats", "northfind", "report"] {
        let r = ok(d.path(), &[cmd, "--help"]);
        assert!(
            r.stdout_str()
                .contains("--frame <kvh1750|dsp3000|SPEC.toml>"),
            "{cmd}"
        );
    }
    let r = ok(d.path(), &["decode", "--help"]);
    let t = r.stdout_str();
    assert!(
        t.contains("Examples:") && t.contains("fogkit decode cap.bin --frame kvh1750"),
        "{t}"
    );
}

/// The fast row formatter of `decode` writes byte for byte what the simple
/// per-value path (`fmt_f64` for every value, `index` in decimal) writes,
/// on awkward values: random f32 bit patterns (subnormals, NaN, ±inf,
/// huge and tiny magnitudes), ±0, powers of ten, integers, values where
/// the notation switches, and enough rows that the index crosses 9→10,
/// 99→100, ..., 99999→100000 inside and across batches.
#[test]
fn decode_bytes_equal_the_per_value_reference() {
    let d = tmp();
    let mut x: u64 = 0x2545_F491_4F6C_DD1D;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let special = [
        0.0f32,
        -0.0,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::MAX,
        f32::MIN,
        f32::MIN_POSITIVE,
        f32::from_bits(1),
        f32::from_bits(0x8000_0001),
        1e-5,
        9.99999e-6,
        1e16,
        9.999999e15,
        1e21,
        -9.81,
        0.1,
        16777217.0,
        123456.0,
        -1.0,
    ];
    let n = 300_000;
    let f: Vec<Kvh1750Frame> = (0..n)
        .map(|i| {
            let mut v = [0f32; 6];
            for (k, v) in v.iter_mut().enumerate() {
                let r = rnd();
                *v = match (i + k) % 4 {
                    0 => f32::from_bits(r as u32),
                    1 => special[(r % special.len() as u64) as usize],
                    2 => (r % 20001) as f32 - 10000.0,
                    _ => ((r >> 11) as f64 / (1u64 << 53) as f64 * 2e-3 - 1e-3) as f32,
                };
            }
            Kvh1750Frame {
                gyro: [v[0], v[1], v[2]],
                accel: [v[3], v[4], v[5]],
                status: (rnd() % 256) as u8,
                sequence: (i % 128) as u8,
                temp: (rnd() % 65536) as u16 as i16,
            }
        })
        .collect();
    write(d.path(), "cap.bin", capture(&f));
    ok(
        d.path(),
        &[
            "decode", "cap.bin", "--frame", "kvh1750", "-o", "out.csv", "-q",
        ],
    );
    let mut want =
        String::from("index,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z,status,sequence,temp\n");
    for (i, fr) in f.iter().enumerate() {
        want.push_str(&i.to_string());
        for v in fr.values() {
            want.push(',');
            want.push_str(&fogkit::io::write::fmt_f64(v));
        }
        want.push('\n');
    }
    let got = fs::read(d.path().join("out.csv")).unwrap();
    if got != want.as_bytes() {
        let got = String::from_utf8_lossy(&got);
        let (g, w): (Vec<_>, Vec<_>) = (got.lines().collect(), want.lines().collect());
        let i = g
            .iter()
            .zip(&w)
            .position(|(a, b)| a != b)
            .unwrap_or(g.len().min(w.len()));
        panic!(
            "line {i} differs ({} vs {} lines):\n got  {:?}\n want {:?}",
            g.len(),
            w.len(),
            g.get(i),
            w.get(i)
        );
    }
}
