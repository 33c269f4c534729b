//! fogkit: compensation and noise analysis of fiber-optic gyroscope (FOG)
//! output.
//!
//! The pipeline of the paper (see `PAPER.md`): Hampel despiking
//! ([`despike`]), segmented average-point detrending ([`detrend`]) and the
//! five-point quadratic smoother ([`savgol`]), each a [`stage::Stage`] so
//! that streaming and batch give the same numbers; a simulator with ground
//! truth ([`sim`]); readers for recordings ([`io`]); summary statistics
//! ([`stats`]), the Allan-deviation family ([`allan`]) and the north-finder
//! error budget ([`budget`]).

#[macro_use]
mod simd;

pub mod allan;
pub mod bigbuf;
pub mod budget;
pub mod despike;
pub mod detrend;
pub mod fleet;
pub mod frames;
pub mod io;
pub mod north;
pub mod pipeline;
#[cfg(feature = "json")]
pub mod report;
pub mod savgol;
pub mod segment;
pub mod sim;
pub mod stage;
pub mod stats;
pub mod units;

pub use stage::{Sample, Stage};
