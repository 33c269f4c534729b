//! Replays the committed corpus of the argument fuzz target
//! (`fuzz/corpus/cli_args/`, NUL-separated argument lists) through the
//! same harness (`fogkit_cli::check_args`): no panic, and every error
//! one line of at most 1000 bytes.

use std::ffi::OsString;
use std::os::unix::ffi::OsStrExt;
use std::path::Path;

#[test]
fn argument_corpus_replays() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/cli_args");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").path())
        .collect();
    files.sort();
    assert!(files.len() >= 20, "only {} corpus files", files.len());
    for p in files {
        let data = std::fs::read(&p).expect("corpus file");
        let argv: Vec<OsString> = if data.is_empty() {
            Vec::new()
        } else {
            data.split(|b| *b == 0)
                .map(|a| std::ffi::OsStr::from_bytes(a).to_os_string())
                .collect()
        };
        let r = std::panic::catch_unwind(|| fogkit_cli::check_args(&argv));
        match r {
            Ok(Ok(())) => {}
            Ok(Err(msg)) => panic!("{}: bad error message {msg:?}", p.display()),
            Err(_) => panic!("{}: the harness panicked (see above)", p.display()),
        }
    }
}
