#![no_main]
#[path = "../harness/readers.rs"]
mod readers;

libfuzzer_sys::fuzz_target!(|data: &[u8]| readers::text_dialect(data));
