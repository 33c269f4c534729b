//! The [`Stage`] trait: one implementation serves streaming and batch.
//!
//! A stage is pushed input samples in chunks of any size. It emits the
//! outputs that are final (that no later input can change) and holds the
//! rest; [`Stage::finish`] marks the end of input and emits the tail.
//! Batch processing is "push everything, then finish", so batch output *is*
//! streaming output: the two cannot disagree.
//!
//! Every stage emits exactly one output per input sample, in input order.

/// The most passes a repeated stage accepts ([`Smoother`](crate::savgol::Smoother)'s
/// smoothing passes, [`HampelPasses`](crate::despike::HampelPasses)'
/// despiking passes).
///
/// Each pass is a stage of its own with its buffers (a Hampel pass holds
/// its scale block, about 12 kB by default), so memory and time grow with
/// the count. A hundred passes is far beyond any useful count — a Hampel
/// filter stops changing a record after a few passes, and a hundred sg5
/// passes already leave only the lowest frequencies — while a huge count
/// would only exhaust memory.
pub const MAX_PASSES: usize = 100;

/// A signal-processing stage with a bounded look-ahead.
pub trait Stage {
    /// What the stage emits per input sample.
    type Out: Copy;

    /// Push `input`; append every output that is now final to `out`.
    fn push(&mut self, input: &[f64], out: &mut Vec<Self::Out>);

    /// End of input: append the remaining outputs to `out`. After `finish`
    /// the stage is back in its initial state and may be reused.
    fn finish(&mut self, out: &mut Vec<Self::Out>);

    /// The most samples the stage holds back before it can emit one
    /// (its look-ahead), in samples.
    fn lookahead(&self) -> usize;

    /// A short label for reports, e.g. `smooth:sg5:1`.
    fn label(&self) -> String;

    /// Batch helper: push all of `input`, finish, return the outputs.
    fn run(&mut self, input: &[f64]) -> Vec<Self::Out> {
        let mut out = Vec::with_capacity(input.len());
        self.push(input, &mut out);
        self.finish(&mut out);
        out
    }
}

/// Anything a stage emits that carries the processed value forward to the
/// next stage of a chain.
pub trait Sample: Copy {
    /// The value that the next stage receives.
    fn value(&self) -> f64;
}

impl Sample for f64 {
    fn value(&self) -> f64 {
        *self
    }
}

/// Push `input` into `stage` in chunks of the given sizes (cycled), then
/// finish. Used by tests to show that chunking does not change output.
pub fn run_chunked<S: Stage>(stage: &mut S, input: &[f64], chunks: &[usize]) -> Vec<S::Out> {
    let mut out = Vec::with_capacity(input.len());
    let mut pos = 0;
    let mut k = 0;
    while pos < input.len() {
        let c = if chunks.is_empty() {
            input.len()
        } else {
            chunks[k % chunks.len()].max(1)
        };
        let end = (pos + c).min(input.len());
        stage.push(&input[pos..end], &mut out);
        pos = end;
        k += 1;
    }
    stage.finish(&mut out);
    out
}
