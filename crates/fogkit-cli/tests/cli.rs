//! Integration tests of the `fogkit` binary (one test binary, ripgrep
//! style): every flag of `compensate`, `simulate`, `demo`, `allan` (against
//! Stable32 and the simulator), `stats`, `budget`, `report` (with headless Chromium), `batch`, `decode` and `record` (through a pseudo-terminal), the output formats, and every
//! bad input of CLI.md with its exit code, its one-line message and the
//! absence of any output file.
//!
//! Inputs are generated into temporary directories; the commands run with
//! that directory as their working directory, so messages name the files
//! exactly as given.

mod cli {
    mod allan;
    mod bad_input;
    mod batch;
    mod budget;
    mod common;
    mod compensate;
    mod decode;
    mod demo;
    mod follow;
    mod fuzz_args;
    mod help;
    mod northfind;
    mod outputs;
    mod reading;
    mod record;
    mod report;
    mod simulate;
    mod stats;
}
