//! The frame decoders' fuzz harness, shared by the cargo-fuzz targets
//! (`fuzz/fuzz_targets/frames_*.rs`) and the corpus replay test
//! (`crates/fogkit/tests/fuzz_corpus.rs`): whatever the bytes, a decoder
//! does not panic, decodes the same rows and counts however the input is
//! split (the first byte of a corpus file chooses the split), keeps its
//! byte balance, and every binary frame it decodes passes its checksum
//! (re-encoding the row gives bytes that are in the input).

use fogkit::frames::dsp3000::Dsp3000Decoder;
use fogkit::frames::{kvh1750, FrameDecoder, FrameSpec};

/// The spec of `frames_spec`: a short frame with a one-byte header and
/// an 8-bit checksum, so that random bytes often hold valid frames.
pub const SPEC: &str = "length = 6\nheader = [0xA5]\n\
    [[field]]\nname = \"v\"\noffset = 1\ntype = \"i16\"\n\
    [[field]]\nname = \"n\"\noffset = 3\ntype = \"u8\"\n\
    [[field]]\nname = \"s\"\noffset = 4\ntype = \"i8\"\nscale = 0.5\n\
    [checksum]\ntype = \"xor8\"\nrange = [0, 5]\nat = 5\n\
    [counter]\nfield = \"n\"\nmodulus = 200\n";

/// Decode `data` whole and in pieces of `step` bytes; the two agree.
fn run(make: &dyn Fn() -> Box<dyn FrameDecoder>, step: usize, data: &[u8]) -> Vec<f64> {
    let mut a = make();
    let mut whole = Vec::new();
    a.push(data, &mut whole);
    a.finish(&mut whole);
    let mut b = make();
    let mut split = Vec::new();
    for c in data.chunks(step.max(1)) {
        b.push(c, &mut split);
    }
    b.finish(&mut split);
    let eq = |x: &[f64], y: &[f64]| {
        x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())
    };
    assert!(eq(&whole, &split), "rows differ for a split of {step}");
    assert_eq!(a.stats(), b.stats(), "counts differ for a split of {step}");
    let s = a.stats();
    assert_eq!(s.bytes_in, data.len() as u64);
    assert_eq!(whole.len() as u64, s.frames * a.fields().len() as u64);
    assert!(s.resyncs <= s.frames && s.truncated_tail <= 1);
    whole
}

/// kvh1750: the first byte chooses the split, the rest is the capture.
pub fn kvh1750(data: &[u8]) {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let rows = run(&|| Box::new(kvh1750::decoder()), sel as usize + 1, rest);
    let s = kvh1750::decoder().spec().clone();
    assert_eq!(rows.len() % 9, 0);
    // (a NaN's payload may not survive f32 → f64 → f32: those rows are
    // checked by the counts only)
    for r in rows.chunks(9).filter(|r| !r.iter().any(|v| v.is_nan())) {
        let b = s.encode(r);
        assert!(
            rest.windows(36).any(|w| w == b),
            "a decoded frame that is not in the input"
        );
    }
    let n = rows.len() as u64 / 9;
    let mut d = kvh1750::decoder();
    let mut out = Vec::new();
    d.push(rest, &mut out);
    d.finish(&mut out);
    assert_eq!(d.stats().bytes_in, n * 36 + d.stats().bytes_skipped);
}

/// dsp3000: the first byte chooses the split, the rest is the capture.
pub fn dsp3000(data: &[u8]) {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let rows = run(&|| Box::new(Dsp3000Decoder::new()), sel as usize + 1, rest);
    for r in rows.chunks(2) {
        assert!(r[0].is_finite() && (r[1] == 0.0 || r[1] == 1.0));
    }
}

/// A spec: the first byte chooses the split; the rest is the capture,
/// decoded with [`SPEC`]; and the rest, as text, is also parsed as a spec
/// (an error must be one line naming the file; a valid spec decodes the
/// capture).
pub fn spec(data: &[u8]) {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let s = FrameSpec::parse(SPEC, "fuzz.toml").expect("the harness spec is valid");
    let rows = run(&|| Box::new(s.decoder()), sel as usize + 1, rest);
    for r in rows.chunks(3) {
        let b = s.encode(r);
        assert!(
            rest.windows(6).any(|w| w == b),
            "a decoded frame that is not in the input"
        );
    }
    if let Ok(text) = std::str::from_utf8(rest) {
        match FrameSpec::parse(text, "fuzz.toml") {
            Ok(user) => {
                run(&|| Box::new(user.decoder()), sel as usize + 1, rest);
            }
            Err(e) => {
                let m = e.to_string();
                assert!(!m.contains('\n') && m.len() <= 1000, "message: {m:?}");
                assert!(m.starts_with("fuzz.toml"), "message: {m:?}");
            }
        }
    }
}
