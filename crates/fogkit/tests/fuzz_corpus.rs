//! Replays the committed fuzz corpus (`fuzz/corpus/<target>/`) through the
//! same harnesses the cargo-fuzz targets run (`fuzz/harness/readers.rs`,
//! `fuzz/harness/frames.rs`):
//! what the fuzzer found, or what was seeded by hand, stays fixed.

#[path = "../../../fuzz/harness/readers.rs"]
mod readers;

#[path = "../../../fuzz/harness/frames.rs"]
mod frames;

use std::path::Path;

fn replay(target: &str, run: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut n = 0;
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for p in entries {
        let data = std::fs::read(&p).expect("corpus file");
        let r = std::panic::catch_unwind(|| run(&data));
        assert!(
            r.is_ok(),
            "{}: the harness failed (see the panic above)",
            p.display()
        );
        n += 1;
    }
    assert!(n >= 10, "{target}: only {n} corpus files");
}

#[test]
fn text_corpus_replays() {
    replay("read_text", readers::text);
}

/// The text corpus again, through the harness with the text options of
/// issue 9 (delimiter, decimal comma, time unit: the second byte picks
/// them), and a few European files.
#[test]
fn text_corpus_replays_with_text_options() {
    replay("read_text", readers::text_dialect);
    for case in [
        &b"\x00\x05t;rate\n0;1,5\n0,01;2,5\n"[..],
        b"\x00\x01t;rate\n0;1,5\n",
        b"\x00\x06t\trate\n0\t1,5\n\t\n",
        b"\x60\x0ftime|rate\n0|NA\n10|2\n20|#N/A\n",
        b"\x00\x18timestamp,rate\n0,1\n1e7,2\n",
    ] {
        readers::text_dialect(case);
    }
}

#[test]
fn binary_corpus_replays() {
    replay("read_binary", readers::binary);
}

#[test]
fn frames_kvh1750_corpus_replays() {
    replay("frames_kvh1750", frames::kvh1750);
}

#[test]
fn frames_dsp3000_corpus_replays() {
    replay("frames_dsp3000", frames::dsp3000);
}

#[test]
fn frames_spec_corpus_replays() {
    replay("frames_spec", frames::spec);
    // the other decoders' corpora through the spec harness too
    replay("frames_kvh1750", frames::spec);
    replay("frames_dsp3000", frames::spec);
}
