//! `fogkit demo`: the main job on a built-in default. Simulates a recording
//! like the paper's, compensates it with the paper's settings, writes every
//! file into a directory and prints the paper's Table 1 and the slopes.

use super::compensate::{self, DespikeMethod, DetrendKind, OutputFormat};
use super::simulate::{self, SimFormat};
use crate::error::CliResult;
use crate::input::InputArgs;
use crate::output;
use fogkit::despike::HampelConfig;
use fogkit::detrend::{DetrendMethod, Detrender};
use fogkit::io::{ReadOptions, RecordingReader};
use fogkit::sim::SimConfig;
use fogkit::units::RateUnit;
use fogkit::Stage;
use std::path::{Path, PathBuf};

/// Arguments of `fogkit demo`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  fogkit demo\n  fogkit demo --out /tmp/fog --seed 7")]
pub struct Args {
    /// Directory for the recording, the outputs and the figures.
    #[arg(long, value_name = "DIR", default_value = "fogkit-demo")]
    pub out: PathBuf,
    /// Seed of the simulated recording.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

macro_rules! say {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($out, $($arg)*);
    }};
}

/// Run `fogkit demo`.
pub fn run(args: Args) -> CliResult {
    let dir = &args.out;
    // nothing is in place until everything is: the recording, the outputs
    // and the figures are renamed together at the end (and the directory
    // is removed again if the run fails)
    let mut pending = output::Pending::default();
    pending.add_dirs(output::create_dir(dir)?);
    let sim = SimConfig {
        seed: args.seed,
        ..SimConfig::paper()
    };
    let rec = dir.join("recording.csv");
    let truth = dir.join("truth.csv");
    pending.add(simulate::simulate(
        &sim,
        &rec,
        Some(truth.as_path()),
        SimFormat::Csv,
        true,
    )?);
    let staged = |p: &Path, pending: &output::Pending| {
        pending
            .temp_of(p)
            .map_or_else(|| p.to_path_buf(), Path::to_path_buf)
    };
    let cargs = compensate::Args {
        input: InputArgs {
            input: rec.clone(),
            format: None,
            delimiter: None,
            decimal_comma: false,
            column: None,
            time_column: None,
            time_unit: None,
            sample_rate: None,
            unit: RateUnit::Lsb {
                scale_lsb_per_deg_s: None,
            },
            scale: Some(sim.scale_lsb_per_deg_s),
            missing: None,
            frame: None,
            read_from: Some(staged(&rec, &pending)),
        },
        output: dir.join("compensated.csv"),
        report: Some(dir.join("report.json")),
        plot: Some(dir.to_path_buf()),
        truth: Some(staged(&truth, &pending)),
        output_format: OutputFormat::Csv,
        despike: DespikeMethod::Hampel,
        despike_window: HampelConfig::default().window,
        despike_threshold: HampelConfig::default().threshold,
        despike_block: HampelConfig::default().block_len,
        despike_passes: fogkit::pipeline::DEFAULT_DESPIKE_PASSES,
        detrend: DetrendKind::Segmented,
        segment: 1500,
        smooth: "sg5".into(),
        passes: 1,
        follow: false,
        duration: None,
        quiet: true,
    };
    let mut outcome = compensate::compensate(&cargs)?;
    let mut out = String::new();
    let r = &outcome.report;
    let n = r["samples"].as_u64().unwrap_or(0);
    say!(out,
        "fogkit demo: simulated a paper-like record (open-loop FOG, {} LSB/(deg/s), {} Hz, {} samples, seed {})",
        sim.scale_lsb_per_deg_s, sim.sample_rate_hz, n, sim.seed
    );
    let stages: Vec<&str> = r["stages"]
        .as_array()
        .map(|a| a.iter().filter_map(|s| s.as_str()).collect())
        .unwrap_or_default();
    say!(out, "and compensated it: {}", stages.join(" -> "));
    for st in &stages {
        say!(out, "  {st:<24} {}", compensate::explain_stage(st));
    }
    out.push('\n');
    let k = r["raw_deg_h"]["mean"]
        .as_f64()
        .map(|m| m / r["raw"]["mean"].as_f64().unwrap_or(f64::NAN));
    say!(
        out,
        "Table 1, mean and variance before and after compensation (LSB; variance unbiased, n - 1)"
    );
    say!(
        out,
        "  {:<7} {:>10} {:>11} {:>8} {:>8} {:>11}",
        "",
        "mean",
        "variance",
        "min",
        "max",
        "mean deg/h"
    );
    for (name, key) in [("before", "raw"), ("after", "compensated")] {
        let g = |f: &str| r[key][f].as_f64().unwrap_or(f64::NAN);
        say!(
            out,
            "  {name:<7} {:>10.4} {:>11.4} {:>8.1} {:>8.1} {:>11.4}",
            g("mean"),
            g("variance"),
            g("min"),
            g("max"),
            k.map_or(f64::NAN, |k| g("mean") * k)
        );
    }
    let vr = r["variance_reduction"].as_f64().unwrap_or(f64::NAN);
    say!(
        out,
        "  variance reduced {vr:.1}x; outliers flagged and replaced: {} ({} up, {} down)",
        r["outliers"],
        r["outliers_positive"],
        r["outliers_negative"]
    );
    out.push('\n');
    let slopes: Vec<String> = r["segments"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|s| format!("{:.6}", s["slope"].as_f64().unwrap_or(f64::NAN)))
                .collect()
        })
        .unwrap_or_default();
    say!(
        out,
        "Segment slopes K (LSB/sample, {}-sample segments): {}",
        1500,
        slopes.join(", ")
    );
    // the classic slope and the trend error against the simulator's truth
    let comp = dir.join("compensated.csv");
    let segs: Vec<(usize, usize, f64)> = r["segments"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| {
                    Some((
                        s["start"].as_u64()? as usize,
                        s["len"].as_u64()? as usize,
                        s["slope"].as_f64()?,
                    ))
                })
                .collect()
        })
        .unwrap_or_default();
    if let Ok(cmp) = trend_errors(
        &staged(&truth, &pending),
        &staged(&comp, &outcome.pending),
        &segs,
    ) {
        say!(
            out,
            "Classic average-point slope K (LSB/sample): {:.6}",
            cmp.classic_slope
        );
        say!(
            out,
            "RMS of estimated minus true trend (LSB): segmented {:.3}, classic {:.3}",
            cmp.rms_segmented,
            cmp.rms_classic
        );
        if cmp.rms_segmented > cmp.rms_classic {
            say!(
                out,
                "  segmented is worse here: the drift within a segment (RMS {:.2} LSB per 1500 samples) is below what a \
                 1500-sample average-point slope resolves at this noise (its error: RMS {:.2} LSB per segment); \
                 use --detrend classic (or a longer --segment) for such records",
                cmp.drift_per_segment,
                cmp.slope_noise_per_segment
            );
        }
        say!(
            out,
            "Spikes in the truth: {} samples; flagged: {} of them, {} clean samples flagged",
            cmp.spike_samples,
            cmp.spikes_flagged,
            cmp.clean_flagged
        );
    }
    out.push('\n');
    say!(out, "Wrote into {}:", dir.display());
    for f in [
        "recording.csv",
        "truth.csv",
        "compensated.csv",
        "report.json",
        "fig1_raw.png",
        "fig2_trend.png",
        "fig3_compensated.png",
        "fig4_overlay.png",
    ] {
        say!(out, "  {}", dir.join(f).display());
    }
    say!(out, "  (and each figure as .svg)");
    // a standard output that cannot be written fails the run before
    // anything is in place; a closed pipe does not
    crate::output::print_stdout(&out)?;
    pending.add(std::mem::take(&mut outcome.pending));
    pending.commit()
}

struct TrendErrors {
    /// RMS over the segments of the true trend's change across one
    /// segment (its average-point slope × length), LSB.
    drift_per_segment: f64,
    /// RMS over the segments of the estimated minus the true slope, times
    /// the segment length: what one average-point slope resolves, LSB.
    slope_noise_per_segment: f64,
    classic_slope: f64,
    rms_segmented: f64,
    rms_classic: f64,
    spike_samples: usize,
    spikes_flagged: usize,
    clean_flagged: usize,
}

fn column(path: &Path, name: &str) -> Result<Vec<f64>, fogkit::io::ReadError> {
    let opts = ReadOptions {
        column: Some(fogkit::io::ColumnSel::Name(name.into())),
        ..ReadOptions::default()
    };
    Ok(RecordingReader::open(&path.to_string_lossy(), &opts)?
        .read_all()?
        .values)
}

/// Compare the compensated output with the simulator's truth; `segs` are
/// the report's segments (start, length, slope).
fn trend_errors(
    truth: &Path,
    comp: &Path,
    segs: &[(usize, usize, f64)],
) -> Result<TrendErrors, fogkit::io::ReadError> {
    let true_trend = column(truth, "trend")?;
    // per segment: the true trend's change, and the estimate's error
    let (mut drift, mut err, mut m) = (0.0, 0.0, 0usize);
    for &(s, len, k) in segs {
        if len >= 2 && s + len <= true_trend.len() {
            let kt = fogkit::detrend::average_point_slope(&true_trend[s..s + len]);
            drift += (kt * len as f64).powi(2);
            err += ((k - kt) * len as f64).powi(2);
            m += 1;
        }
    }
    let m = m.max(1) as f64;
    let (drift_per_segment, slope_noise_per_segment) = ((drift / m).sqrt(), (err / m).sqrt());
    let spike = column(truth, "spike")?;
    let est_trend = column(comp, "trend")?;
    let outlier = column(comp, "outlier")?;
    let despiked = column(comp, "despiked")?;
    let mut classic = Detrender::new(DetrendMethod::Classic).expect("classic is valid");
    let cl = classic.run(&despiked);
    let classic_slope = classic.segments().first().map_or(0.0, |s| s.slope);
    // trends are compared after removing their means (a detrender keeps the level)
    let rms = |est: &[f64]| {
        let n = est.len().min(true_trend.len()) as f64;
        let mt = true_trend.iter().sum::<f64>() / n;
        let me = est.iter().sum::<f64>() / n;
        (est.iter()
            .zip(&true_trend)
            .map(|(e, t)| ((e - me) - (t - mt)).powi(2))
            .sum::<f64>()
            / n)
            .sqrt()
    };
    let cl_trend: Vec<f64> = cl.iter().map(|d| d.trend).collect();
    let spike_samples = spike.iter().filter(|&&s| s != 0.0).count();
    let spikes_flagged = spike
        .iter()
        .zip(&outlier)
        .filter(|(&s, &o)| s != 0.0 && o != 0.0)
        .count();
    let clean_flagged = spike
        .iter()
        .zip(&outlier)
        .filter(|(&s, &o)| s == 0.0 && o != 0.0)
        .count();
    Ok(TrendErrors {
        drift_per_segment,
        slope_noise_per_segment,
        classic_slope,
        rms_segmented: rms(&est_trend),
        rms_classic: rms(&cl_trend),
        spike_samples,
        spikes_flagged,
        clean_flagged,
    })
}
