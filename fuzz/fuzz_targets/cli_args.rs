#![no_main]
//! `fogkit`'s argument parsing and validation: the bytes are the argument
//! list, NUL-separated (see `fogkit_cli::check_args`).

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let argv: Vec<std::ffi::OsString> = data
        .split(|b| *b == 0)
        .map(|a| <std::ffi::OsStr as std::os::unix::ffi::OsStrExt>::from_bytes(a).to_os_string())
        .collect();
    if let Err(msg) = fogkit_cli::check_args(&argv) {
        panic!("bad error message: {msg:?}");
    }
});
