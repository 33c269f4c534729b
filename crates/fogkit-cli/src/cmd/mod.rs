//! One module per subcommand, each with its clap `Args` and `run`.

pub mod allan;
pub mod budget;
pub mod compensate;
pub mod demo;
pub mod fit;
pub mod northfind;
pub mod simulate;
pub mod stats;
