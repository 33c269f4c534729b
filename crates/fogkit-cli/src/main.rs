//! The `fogkit` binary: everything is in the `fogkit_cli` library.

fn main() -> std::process::ExitCode {
    fogkit_cli::main_entry()
}
