//! One module per subcommand, each with its clap `Args` and `run`.

pub mod allan;
pub mod batch;
pub mod budget;
pub mod compensate;
pub mod decode;
pub mod demo;
pub mod fit;
pub mod northfind;
pub mod record;
pub mod report;
pub mod simulate;
pub mod stats;

/// A number for JSON outputs: null when not finite (JSON has no NaN).
pub(crate) fn finite(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::Value::Null
    }
}
