//! `fogkit simulate`: synthetic FOG recordings with ground truth.

use crate::error::{CliError, CliResult};
use crate::output::{Output, Pending};
use fogkit::io::write::append_f64;
use fogkit::sim::{SimConfig, SimFlags, SimSample, Simulator};
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
The model is the paper's eq. 1 in LSB: rate = D*w_ie*cos(L)*cos(heading + pos) + bias
+ trend + noise + spike, quantised to whole LSB (without a preset, with --preset paper|fog,
or with --quantize; the rounding error is put into `noise`).

Without --preset: the paper's gyro at rest in a quiet lab, the defaults shown with each
flag: 34000 LSB/(deg/s), bias 11.98 deg/h, ARW 0.004 deg/sqrt(h), bias instability
0.02 deg/h, no rate random walk, whole LSB, at 30.25 deg N with the axis north, 100 Hz;
no temperature drift and no spikes (add --drift 20 --spikes-per-min 24 --spike-amplitude
500, or use --preset paper for the paper's disturbed record). --duration is required.
Preset `ideal`: the Earth rate alone (no bias, noise, drift, spikes or quantisation),
90 s, to see what one flag adds. TRUTH.csv has every component
(t,true_rate,bias,trend,noise,spike, in LSB). The same seed gives the same file on
every machine. Preset `paper`: 34000 LSB/(deg/s), bias stability 0.08 deg/h (std of
10 s means), temperature drift with alternating slopes, disturbance spikes, 100 Hz,
90 s (9000 samples, like the paper's record) unless given.

Sensor models for testing the noise-term fit: --filter smooths the sensor's signal
before quantisation (every truth column but `spike` is then the filtered component,
still summing to rate; the disturbance spikes are the output's, 1-3 samples wide); --quantum rounds the output to multiples of DEG_S*scale LSB (instead of whole
LSB); --flicker-span 100 lets the bias instability go on beyond the record, so that
its Allan floor stays flat to the end. Preset `mems`: output in deg/s (scale 1),
ARW 2 deg/sqrt(h), B 25 deg/h, RRW 50 deg/h/sqrt(h), bias 720 deg/h, lowpass:40,
quantum 0.05 deg/s, flicker span 100, 100 Hz, 10000 s (10^6 samples); short-tau
Allan slope -0.45 over 0.01-0.1 s. Preset `fog`: 34000 LSB/(deg/s), ARW 0.005
deg/sqrt(h), B 0.05 deg/h, RRW 0.02 deg/h/sqrt(h), bias 11.98 deg/h, lowpass:10,
whole LSB, flicker span 100, 100 Hz, 10800 s.

Outputs: -o and --truth are renamed into place together at the end; a failed or
  interrupted run leaves neither. If the reader closes standard output (| head), the rest of
  the record is discarded and --truth is still finished (exit 0 only if it is).

Examples:
  fogkit simulate --preset paper --seed 1 -o rec.csv --truth truth.csv
  fogkit simulate --preset mems -o mems.csv
  fogkit simulate --preset fog --duration 3600 --filter ma:5 -o fog.csv
  fogkit simulate --duration 10800 --sample-rate 100 --arw 0.005 --bias-instability 0.05 \\
      --rrw 0.02 --scale 34000 --seed 3 -o static.csv
  fogkit simulate --preset paper --positions 0,90,180,270 --dwell 60 --turn 5 -o 4pos.csv
  fogkit simulate --preset paper --rotate 6 --duration 240 -o spin.csv";

/// Arguments of `fogkit simulate`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// Start from a preset (explicit flags override its values). Without one: the paper's
    /// gyro at rest, the [default: ...] shown with each flag.
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// Record length, seconds (default: the preset's, or the positions' total).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Sample rate, Hz [default: 100].
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub sample_rate: Option<f64>,
    /// PRNG seed.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Output CSV (`t,rate[,temp][,pos]`); `-` is standard output.
    #[arg(short, long, default_value = "-")]
    pub output: PathBuf,
    /// Write the ground truth here (`t,true_rate,bias,trend,noise,spike`).
    #[arg(long, value_name = "TRUTH.csv")]
    pub truth: Option<PathBuf>,
    /// `csv`, or `f64le`: only the rate column as raw little-endian f64.
    #[arg(long, value_enum, default_value = "csv")]
    pub output_format: SimFormat,
    /// Latitude, degrees [default: 30.25, Hangzhou].
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub lat: Option<f64>,
    /// Heading of the sensitive axis from north, degrees [default: 0].
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub heading: Option<f64>,
    /// Scale factor D, LSB per deg/s [default: 34000].
    #[arg(long, value_name = "LSB_PER_DEG_S", allow_negative_numbers = true)]
    pub scale: Option<f64>,
    /// Constant bias (zero offset), deg/h [default: 11.98; ideal: 0].
    #[arg(long, value_name = "DEG_H", allow_hyphen_values = true)]
    pub bias: Option<f64>,
    /// Angle random walk N, deg/sqrt(h) [default: 0.004; ideal: 0].
    #[arg(long, value_name = "DEG_SQRT_H", allow_negative_numbers = true)]
    pub arw: Option<f64>,
    /// Bias instability B (IEEE 952; the Allan floor is 0.664 B), deg/h [default: 0.02;
    /// ideal: 0].
    #[arg(long, value_name = "DEG_H", allow_negative_numbers = true)]
    pub bias_instability: Option<f64>,
    /// Rate random walk K, deg/h/sqrt(h) [default: 0].
    #[arg(long, value_name = "DEG_H_SQRT_H", allow_negative_numbers = true)]
    pub rrw: Option<f64>,
    /// Peak slope of the temperature drift, deg/h per hour [default: 0; paper: 20].
    #[arg(long, value_name = "DEG_H_PER_H", allow_hyphen_values = true)]
    pub drift: Option<f64>,
    /// Period of the temperature cycle that drives the drift, seconds [default: 30].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub drift_period: Option<f64>,
    /// Disturbance spikes per minute [default: 0; paper: 24].
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub spikes_per_min: Option<f64>,
    /// Typical spike height, LSB [default: 0; paper: 500].
    #[arg(long, value_name = "LSB", allow_negative_numbers = true)]
    pub spike_amplitude: Option<f64>,
    /// Turntable positions, degrees (comma-separated).
    #[arg(
        long,
        value_name = "DEG,DEG,...",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub positions: Option<Vec<f64>>,
    /// Time at rest at each position, seconds.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub dwell: Option<f64>,
    /// Time to turn between positions, seconds.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub turn: Option<f64>,
    /// Continuous rotation of the turntable, deg/s (`pos` on every sample;
    /// not with --positions).
    #[arg(
        long,
        value_name = "DEG_S",
        allow_negative_numbers = true,
        conflicts_with = "positions"
    )]
    pub rotate: Option<f64>,
    /// Tilt of the sensitive axis out of the horizontal plane, degrees: the
    /// turns then show in the output (about sin(tilt) of the turn rate).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub axis_tilt: Option<f64>,
    /// Do not quantise the output (neither whole LSB nor a --quantum).
    #[arg(long, conflicts_with = "quantize")]
    pub no_quantize: bool,
    /// Quantise the output to whole LSB (the default, and the paper and fog
    /// presets do); replaces a preset's --quantum.
    #[arg(long)]
    pub quantize: bool,
    /// Output step, deg/s: round the output to multiples of DEG_S*scale LSB
    /// (the mems preset: 0.05). Replaces whole-LSB quantisation.
    #[arg(long, value_name = "DEG_S", allow_negative_numbers = true)]
    pub quantum: Option<f64>,
    /// The sensor's internal filter before quantisation: `none`, `ma:HZ` (a
    /// moving average of L = round(0.443*fs/HZ) samples) or `lowpass:HZ` (a
    /// first-order low-pass); HZ the -3 dB bandwidth, below fs/2.
    #[arg(long, value_name = "none|ma:HZ|lowpass:HZ")]
    pub filter: Option<String>,
    /// Bias instability beyond the record: the slowest Gauss-Markov process
    /// of the comb has a correlation time of at least FACTOR x the duration
    /// (default 1; the mems and fog presets: 100), in [1, 1e6].
    #[arg(long, value_name = "FACTOR", allow_negative_numbers = true)]
    pub flicker_span: Option<f64>,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Presets.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// The paper's gyro and record (docs/METHOD.md): drift and spikes, 90 s.
    Paper,
    /// The Earth rate alone: no bias, noise, drift, spikes or quantisation.
    Ideal,
    /// A MEMS-like gyro in deg/s: filtered, 0.05 deg/s steps, 10^4 s.
    Mems,
    /// A FOG-like gyro: the paper's scale, mild filter, whole LSB, 3 h.
    Fog,
}

/// Output formats of `simulate`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimFormat {
    /// CSV `t,rate[,temp][,pos]`.
    Csv,
    /// Raw little-endian f64 of the rate column.
    F64le,
}

impl Args {
    /// The simulator configuration the flags describe
    /// ([`fogkit::sim::SimFlags`]).
    pub fn config(&self) -> CliResult<SimConfig> {
        self.flags().config().map_err(CliError::input)
    }

    /// The flags as the library checks them.
    pub fn flags(&self) -> SimFlags {
        SimFlags {
            preset: self.preset.map(|p| match p {
                Preset::Paper => fogkit::sim::Preset::Paper,
                Preset::Ideal => fogkit::sim::Preset::Ideal,
                Preset::Mems => fogkit::sim::Preset::Mems,
                Preset::Fog => fogkit::sim::Preset::Fog,
            }),
            duration: self.duration,
            sample_rate: self.sample_rate,
            seed: self.seed,
            lat: self.lat,
            heading: self.heading,
            scale: self.scale,
            bias: self.bias,
            arw: self.arw,
            bias_instability: self.bias_instability,
            rrw: self.rrw,
            drift: self.drift,
            drift_period: self.drift_period,
            spikes_per_min: self.spikes_per_min,
            spike_amplitude: self.spike_amplitude,
            positions: self.positions.clone(),
            dwell: self.dwell,
            turn: self.turn,
            rotate: self.rotate,
            axis_tilt: self.axis_tilt,
            no_quantize: self.no_quantize,
            quantize: self.quantize,
            quantum: self.quantum,
            filter: self.filter.clone(),
            flicker_span: self.flicker_span,
        }
    }
}

/// Run `fogkit simulate`.
pub fn run(args: Args) -> CliResult {
    let cfg = args.config()?;
    simulate(
        &cfg,
        &args.output,
        args.truth.as_deref(),
        args.output_format,
        args.quiet,
    )?
    .commit()
}

/// Write a simulated record (and its truth) to temporary files, ready to
/// be renamed into place.
pub fn simulate(
    cfg: &SimConfig,
    output: &Path,
    truth: Option<&Path>,
    fmt: SimFormat,
    quiet: bool,
) -> CliResult<Pending> {
    let mut sim = Simulator::new(cfg).map_err(CliError::input)?;
    let mut out = Output::create(output)?;
    let mut tout = truth.map(Output::create).transpose()?;
    if let Some(t) = tout.as_mut() {
        // a reader closing standard output early must not cost the other
        // file: the rest of that stream is discarded, the other is finished
        out.keep_going_if_closed();
        t.keep_going_if_closed();
    }
    let has_temp = sim.has_temp();
    let has_pos = sim.has_pos();
    let total = cfg.len();
    let pb = crate::progress::items_bar(total, "simulating", quiet || total < 5_000_000);
    let mut buf = Vec::with_capacity(1 << 20);
    let mut tbuf = Vec::with_capacity(1 << 20);
    if fmt == SimFormat::Csv {
        buf.extend_from_slice(b"t,rate");
        if has_temp {
            buf.extend_from_slice(b",temp");
        }
        if has_pos {
            buf.extend_from_slice(b",pos");
        }
        buf.push(b'\n');
    }
    if tout.is_some() {
        tbuf.extend_from_slice(b"t,true_rate,bias,trend,noise,spike\n");
    }
    let mut chunk: Vec<SimSample> = Vec::with_capacity(1 << 16);
    loop {
        chunk.clear();
        let n = sim.fill(&mut chunk, 1 << 16);
        if n == 0 {
            break;
        }
        for s in &chunk {
            match fmt {
                SimFormat::Csv => {
                    append_f64(&mut buf, s.t);
                    buf.push(b',');
                    append_f64(&mut buf, s.rate);
                    if has_temp {
                        buf.push(b',');
                        if let Some(v) = s.temp {
                            append_f64(&mut buf, v);
                        }
                    }
                    if has_pos {
                        buf.push(b',');
                        if let Some(v) = s.pos {
                            append_f64(&mut buf, v);
                        }
                    }
                    buf.push(b'\n');
                }
                SimFormat::F64le => buf.extend_from_slice(&s.rate.to_le_bytes()),
            }
            if tout.is_some() {
                for (k, v) in [s.t, s.true_rate, s.bias, s.trend, s.noise, s.spike]
                    .into_iter()
                    .enumerate()
                {
                    if k > 0 {
                        tbuf.push(b',');
                    }
                    append_f64(&mut tbuf, v);
                }
                tbuf.push(b'\n');
            }
        }
        out.write_all(&buf)?;
        buf.clear();
        if let Some(t) = tout.as_mut() {
            t.write_all(&tbuf)?;
            tbuf.clear();
        }
        pb.inc(n as u64);
    }
    pb.finish_and_clear();
    let mut pending = Pending::default();
    if let Some(t) = tout {
        pending.finish(t)?;
    }
    pending.finish(out)?;
    Ok(pending)
}
