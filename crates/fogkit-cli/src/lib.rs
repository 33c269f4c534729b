//! The `fogkit` command-line tool as a library: a thin layer over the
//! `fogkit` library. Flags are parsed by clap into low-level args,
//! validated into the library's configurations, and run; errors become
//! one-line messages with the exit codes of CLI.md. The binary
//! (`src/main.rs`) calls [`main_entry`]; [`check_args`] is the argument
//! fuzz harness (`fuzz/`).

mod cleanup;
mod cmd;
mod error;
mod follow;
mod input;
mod output;
mod plot;
mod progress;
mod truth;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// fogkit: compensate and analyse fiber-optic gyroscope output.
#[derive(Parser, Debug)]
#[command(name = "fogkit", version, about, long_about = None, after_help = "Outputs: written to temporary files beside their targets and renamed together\nwhen all are complete; a replaced file keeps its mode. -o - and -o /dev/stdout write to\nstandard output in place. SIGINT/SIGTERM/SIGHUP remove the temporary files (exit\n130/143/129), except that the first ends `compensate --follow` and `record` normally. See README \"How outputs are written\".\n\nExamples:\n  fogkit demo\n  fogkit simulate --preset paper --seed 1 -o rec.csv --truth truth.csv\n  fogkit compensate rec.csv -o out.csv --report report.json --plot figs")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The paper's pipeline: despike → detrend → smooth.
    Compensate(cmd::compensate::Args),
    /// Synthetic FOG recordings with ground truth.
    Simulate(cmd::simulate::Args),
    /// Simulate a paper-like recording, compensate it, print Table 1.
    Demo(cmd::demo::Args),
    /// Noise characterisation: Allan family, confidence intervals, IEEE-952 terms.
    Allan(cmd::allan::Args),
    /// Mean, variance, min, max and bias stability.
    Stats(cmd::stats::Args),
    /// Heading from multi-position or continuous-rotation measurements.
    Northfind(cmd::northfind::Args),
    /// North-finder error budget of eq. 2: heading error per source, RSS, sigma against dwell.
    Budget(cmd::budget::Args),
    /// One-page HTML test report: record, Table 1, bias, Allan noise terms, figures.
    Report(cmd::report::Args),
    /// Many recordings from a manifest: one summary row each (Table 1, bias, noise terms).
    Batch(cmd::batch::Args),
    /// Serial frames (kvh1750, dsp3000, a TOML spec) from a raw capture to CSV.
    Decode(cmd::decode::Args),
    /// Serial frames from a serial port, decoded live to CSV (and the raw bytes), until Ctrl-C or --duration.
    Record(cmd::record::Args),
}

/// Run `fogkit` with the process's arguments; the exit code of CLI.md.
pub fn main_entry() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // help and version exit 0; usage errors keep clap's layout and exit 2
            let code = if e.use_stderr() { 2 } else { 0 };
            // help and version go to standard output: a failure there (a
            // full disk) is an error, a closed pipe is not
            let printed = e
                .print()
                .and_then(|()| std::io::Write::flush(&mut std::io::stdout()));
            if let Err(err) = printed {
                if !e.use_stderr() && err.kind() != std::io::ErrorKind::BrokenPipe {
                    eprintln!(
                        "error: standard output: cannot write: {}",
                        output::io_message(&err)
                    );
                    return ExitCode::from(2);
                }
            }
            return ExitCode::from(code);
        }
    };
    cleanup::install(match &cli.command {
        Command::Compensate(_) => "compensate",
        Command::Simulate(_) => "simulate",
        Command::Demo(_) => "demo",
        Command::Allan(_) => "allan",
        Command::Stats(_) => "stats",
        Command::Northfind(_) => "northfind",
        Command::Budget(_) => "budget",
        Command::Report(_) => "report",
        Command::Batch(_) => "batch",
        Command::Decode(_) => "decode",
        Command::Record(_) => "record",
    });
    // the global pool's threads by their own name (else each takes the
    // name of the thread that first used the pool, "fogkit-read" or
    // "fogkit-stages", which muddles per-thread profiles and `top -H`);
    // RAYON_NUM_THREADS still sets their number
    let _ = rayon::ThreadPoolBuilder::new()
        .thread_name(|i| format!("fogkit-pool-{i}"))
        .build_global();
    let r = match cli.command {
        Command::Compensate(a) => cmd::compensate::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Demo(a) => cmd::demo::run(a),
        Command::Allan(a) => cmd::allan::run(a),
        Command::Stats(a) => cmd::stats::run(a),
        Command::Northfind(a) => cmd::northfind::run(a),
        Command::Budget(a) => cmd::budget::run(a),
        Command::Report(a) => cmd::report::run(a),
        Command::Batch(a) => cmd::batch::run(a),
        Command::Decode(a) => cmd::decode::run(a),
        Command::Record(a) => cmd::record::run(a),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.code == 0 => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.msg);
            ExitCode::from(e.code)
        }
    }
}

/// The argument-parsing fuzz harness (`fuzz/fuzz_targets/cli_args.rs`, and
/// the corpus replay test): parse `argv` (without the program name) as
/// `fogkit` would and, when it parses, validate everything that can be
/// validated without reading or writing a file — the reading options and
/// unit, the pipeline (built, as `compensate` builds it), the simulator
/// configuration (and the simulator), the tau grid. It must not panic, and
/// every error must be one line of at most 1000 bytes; the first such
/// message that is not is returned as `Err`.
#[doc(hidden)]
pub fn check_args(argv: &[std::ffi::OsString]) -> Result<(), String> {
    let args = std::iter::once(std::ffi::OsString::from("fogkit")).chain(argv.iter().cloned());
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        // clap's own layout (usage errors may span lines, CLI.md)
        Err(e) => {
            let _ = e.render();
            return Ok(());
        }
    };
    let check = |r: Result<(), error::CliError>| match r {
        Ok(()) => Ok(()),
        Err(e) if e.msg.contains('\n') || e.msg.len() > 1000 => Err(e.msg),
        Err(_) => Ok(()),
    };
    let input = |i: &input::InputArgs| -> Result<(), error::CliError> {
        i.read_options()?;
        i.rate_unit()?;
        Ok(())
    };
    match &cli.command {
        Command::Compensate(a) => {
            check(input(&a.input))?;
            check(a.pipeline().and_then(|p| {
                fogkit::pipeline::Pipeline::new(&p)
                    .map(|_| ())
                    .map_err(error::CliError::input)
            }))?;
        }
        Command::Simulate(a) => check(a.config().and_then(|c| {
            fogkit::sim::Simulator::new(&c)
                .map(|_| ())
                .map_err(error::CliError::input)
        }))?,
        Command::Allan(a) => {
            check(input(&a.input))?;
            check(
                a.taus
                    .parse::<fogkit::allan::TauGrid>()
                    .map(|_| ())
                    .map_err(error::CliError::input),
            )?;
        }
        Command::Stats(a) => check(input(&a.input))?,
        Command::Northfind(a) => {
            check(input(&a.input))?;
            check(a.validate().map(|_| ()))?;
        }
        Command::Budget(a) => check(a.config().map(|_| ()))?,
        Command::Report(a) => {
            check(input(&a.input))?;
            check(a.latitude().map(|_| ()))?;
            check(a.pipeline().map(|_| ()))?;
        }
        Command::Batch(a) => {
            check(crate::cmd::report::default_pipeline(a.detrend, a.segment).map(|_| ()))?
        }
        Command::Decode(a) => check(
            fogkit::frames::decoder(&a.frame)
                .map(|_| ())
                .map_err(error::CliError::input),
        )?,
        Command::Record(a) => check(cmd::record::check(a))?,
        Command::Demo(_) => {}
    }
    Ok(())
}
