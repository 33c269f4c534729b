//! `fogkit batch`: many recordings from a manifest, one summary row each
//! (CLI.md, section `batch`), on rayon's threads.
//!
//! * The manifest is CSV with a header. `path` is required (relative paths
//!   are relative to the manifest's folder); `id` is optional (default: the
//!   file name without its extension); any reading option may be a column,
//!   named like its flag with `_` or `-` (`scale`, `sample_rate`, `column`,
//!   `unit`, `format`, `delimiter`, `decimal_comma`, `time_column`,
//!   `time_unit`, `missing`, `frame`). An empty cell means "not given": the
//!   command line's `--scale`, `--sample-rate`, `--unit`, `--format` and
//!   `--column` then apply. An unknown column is an error for the whole
//!   batch (a typo would otherwise be ignored on every row).
//! * One row per manifest row, in manifest order: `id, path, status,
//!   error, unit, gaps, missing_values`, then the figures of
//!   [`fogkit::fleet::COLUMNS`] (empty where not known). A recording that
//!   fails (a missing file, a bad cell, a duplicate id, a bad option) gets
//!   `status` `error` and the one-line message; the others go on. The exit
//!   code is 1 when any recording failed (the summary is written), else 0.
//! * While it runs, the rows done are appended to `SUMMARY.csv.partial`
//!   (flushed per row): an interrupted batch keeps them, and `--resume`
//!   reuses every `ok` row of it and of an existing SUMMARY.csv with the
//!   same id and path (their text as it was written, so the numbers are
//!   the same to the bit) and runs the rest. The summary itself is written
//!   atomically at the end, and the partial file removed.
//! * `--out-dir DIR`: each recording's `DIR/<id>.json` (the summary row as
//!   JSON, the reading notes, and the noise-term fit as `allan --json`
//!   gives it), each written atomically as soon as it is done.

use crate::cmd::compensate::DetrendKind;
use crate::error::{CliError, CliResult};
use crate::input::{InputArgs, Opened};
use crate::output::{Output, Pending};
use fogkit::fleet::{characterise, COLUMNS};
use fogkit::io::write::fmt_f64;
use fogkit::io::{ColumnSel, Format, Missing};
use fogkit::pipeline::PipelineConfig;
use fogkit::units::RateUnit;
use rayon::prelude::*;
use serde_json::{json, Map, Value};
use std::collections::HashMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};

const AFTER_HELP: &str = "\
Manifest (CSV with a header; `path` required, any reading option may be a column):
  id,path,scale,sample_rate
  g01,logs/g01.csv,34000,
  g02,logs/g02.f64,34000,1000

Examples:
  fogkit batch fleet.csv -o summary.csv
  fogkit batch fleet.csv -o summary.csv --out-dir per-gyro --resume
  fogkit batch fleet.csv -o summary.csv --scale 34000 --jobs 2

Exit code 1 when any recording failed (its row says why); 2 for a bad manifest.";

/// Arguments of `fogkit batch`.
#[derive(clap::Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct Args {
    /// The manifest (CSV with a header; `path` required).
    #[arg(value_name = "MANIFEST.csv")]
    pub manifest: PathBuf,
    /// The summary, one row per manifest row (`-`: standard output; not with --resume).
    #[arg(short, long, value_name = "SUMMARY.csv")]
    pub output: PathBuf,
    /// Write each recording's figures and noise-term fit to DIR/<id>.json.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Reuse the `ok` rows of an existing SUMMARY.csv (and of an interrupted
    /// run's SUMMARY.csv.partial) with the same id and path; run the rest.
    #[arg(long)]
    pub resume: bool,
    /// Recordings processed at once [default: the number of cores].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Default scale factor D for `lsb` rows, LSB per deg/s.
    #[arg(long, value_name = "LSB_PER_DEG_S", allow_negative_numbers = true)]
    pub scale: Option<f64>,
    /// Default sample rate, Hz, for rows without a time column.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub sample_rate: Option<f64>,
    /// Default unit of the rate column [default: lsb].
    #[arg(long, value_name = "lsb|deg/s|deg/h|rad/s")]
    pub unit: Option<RateUnit>,
    /// Default input format (default: by extension, as for one recording).
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<Format>,
    /// Default rate column: a header name or a 1-based index.
    #[arg(long, value_name = "NAME|N")]
    pub column: Option<ColumnSel>,
    /// Detrending method of the compensation (as in compensate).
    #[arg(long, value_enum, default_value = "segmented")]
    pub detrend: DetrendKind,
    /// Segment length for segmented and lsq detrending, samples (at least 4).
    #[arg(long, value_name = "N", default_value_t = 1500)]
    pub segment: usize,
    /// No progress bar and no summary line on standard error.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The reading options a manifest column may set.
const OPTION_COLUMNS: &[&str] = &[
    "format",
    "delimiter",
    "decimal_comma",
    "column",
    "time_column",
    "time_unit",
    "sample_rate",
    "unit",
    "scale",
    "missing",
    "frame",
];

/// The summary's first columns, before the figures.
const LEAD: &[&str] = &[
    "id",
    "path",
    "status",
    "error",
    "unit",
    "gaps",
    "missing_values",
];

/// The figures that are counts (integers in the JSON).
const COUNTS: &[&str] = &[
    "samples",
    "outliers",
    "outliers_positive",
    "outliers_negative",
];

/// One manifest row.
#[derive(Debug, Clone)]
struct Entry {
    /// 1-based line of the manifest.
    line: u64,
    id: String,
    /// As written in the manifest.
    path: String,
    /// Resolved against the manifest's folder.
    resolved: PathBuf,
    /// The manifest's folder.
    base: PathBuf,
    /// Option column → cell (non-empty cells only).
    options: Vec<(String, String)>,
    /// Why the row cannot run (a duplicate id, a bad id), found up front.
    invalid: Option<String>,
}

/// A finished row: its cells in summary order.
type Cells = Vec<String>;

/// Run `fogkit batch`.
pub fn run(args: Args) -> CliResult {
    if args.resume && args.output.as_os_str() == "-" {
        return Err(CliError::input(
            "--resume needs a summary file to resume from, not standard output",
        ));
    }
    if args.jobs == Some(0) {
        return Err(CliError::input("--jobs: expected at least 1"));
    }
    let cfg = crate::cmd::report::default_pipeline(args.detrend, args.segment)?;
    let entries = read_manifest(&args.manifest)?;
    let out_dir = args
        .out_dir
        .as_deref()
        .map(crate::output::OutDir::check)
        .transpose()?;
    let header: Vec<String> = LEAD.iter().chain(COLUMNS).map(|s| s.to_string()).collect();
    let partial_path = partial_of(&args.output);
    let reused = if args.resume {
        reusable(&args.output, &partial_path, &header)?
    } else {
        HashMap::new()
    };
    let mut out = Output::create(&args.output)?;
    let mut pending = Pending::default();
    if let Some(d) = &out_dir {
        let (_, guard) = d.create()?;
        pending.add_dirs(guard);
    }
    // the journal of rows done, kept if the run is interrupted
    let mut partial = match args.output.as_os_str() == "-" {
        true => None,
        false => Some(Journal::create(&partial_path, &header)?),
    };
    let mut done: Vec<Option<Cells>> = vec![None; entries.len()];
    let mut todo = Vec::new();
    for (k, e) in entries.iter().enumerate() {
        match reused.get(&(e.id.clone(), e.path.clone())) {
            Some(cells) if e.invalid.is_none() => done[k] = Some(cells.clone()),
            _ => todo.push(k),
        }
    }
    let n_reused = entries.len() - todo.len();
    if let Some(j) = &mut partial {
        for c in done.iter().flatten() {
            j.append(c)?;
        }
    }
    let pb = crate::progress::items_bar(entries.len() as u64, "batch", args.quiet);
    pb.set_position(n_reused as u64);
    let jobs = args.jobs.unwrap_or_else(rayon::current_num_threads);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("fogkit-batch-{i}"))
        .build()
        .map_err(|e| CliError::input(format!("--jobs: cannot start {jobs} threads: {e}")))?;
    let defaults = Defaults::of(&args);
    let (tx, rx) = std::sync::mpsc::channel::<(usize, Cells, Option<Value>)>();
    let writer_result = std::thread::scope(|s| {
        let entries = &entries;
        let cfg = &cfg;
        let defaults = &defaults;
        let todo = &todo;
        s.spawn(move || {
            pool.install(|| {
                todo.par_iter().for_each_with(tx, |tx, &k| {
                    let (cells, detail) = run_one(&entries[k], defaults, cfg);
                    let _ = tx.send((k, cells, detail));
                });
            })
        });
        // this thread records the rows as they come
        let mut result = Ok(());
        for (k, cells, detail) in rx {
            if result.is_err() {
                continue;
            }
            result = (|| {
                if let (Some(d), Some(detail)) = (&args.out_dir, detail) {
                    write_detail(d, &entries[k].id, &detail)?;
                }
                if let Some(j) = &mut partial {
                    j.append(&cells)?;
                }
                done[k] = Some(cells);
                pb.inc(1);
                Ok::<(), CliError>(())
            })();
        }
        result
    });
    pb.finish_and_clear();
    writer_result?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&header).map_err(csv_err)?;
    let mut failed = 0;
    for c in done.iter() {
        let c = c.as_ref().expect("every row is done");
        failed += usize::from(c[2] != "ok");
        w.write_record(c).map_err(csv_err)?;
    }
    let text = w.into_inner().map_err(|e| csv_err(e.into_error()))?;
    out.write_all(&text)?;
    pending.finish(out)?;
    pending.commit()?;
    if partial.is_some() {
        let _ = std::fs::remove_file(&partial_path);
    }
    if !args.quiet {
        eprintln!(
            "fogkit batch: {} recordings: {} ok, {failed} failed{}; wrote {}",
            entries.len(),
            entries.len() - failed,
            if n_reused > 0 {
                format!(" ({n_reused} reused)")
            } else {
                String::new()
            },
            if args.output.as_os_str() == "-" {
                "standard output".to_string()
            } else {
                args.output.display().to_string()
            }
        );
    }
    if failed > 0 {
        return Err(CliError {
            code: 1,
            msg: format!(
                "{failed} of {} recordings failed (status error in the summary)",
                entries.len()
            ),
        });
    }
    Ok(())
}

fn csv_err(e: impl std::fmt::Display) -> CliError {
    CliError::input(format!("summary: {e}"))
}

/// `SUMMARY.csv.partial` beside the summary.
fn partial_of(output: &Path) -> PathBuf {
    let mut s = output.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

/// The manifest's rows, checked: the header, the ids.
fn read_manifest(path: &Path) -> CliResult<Vec<Entry>> {
    let shown = path.display().to_string();
    let text = std::fs::read(path).map_err(|e| {
        CliError::input(format!(
            "{shown}: cannot open: {}",
            crate::output::io_message(&e)
        ))
    })?;
    let mut r = csv::ReaderBuilder::new()
        .flexible(false)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(&text[..]);
    let header: Vec<String> = r
        .headers()
        .map_err(|e| manifest_err(&shown, &e))?
        .iter()
        .map(|h| h.to_ascii_lowercase().replace('-', "_"))
        .collect();
    let col = |name: &str| header.iter().position(|h| h == name);
    let path_col = col("path").ok_or_else(|| {
        CliError::input(format!(
            "{shown}:1: no `path` column: expected a header naming `path` (and optionally `id` \
             and reading options: {})",
            OPTION_COLUMNS.join(", ")
        ))
    })?;
    for (i, h) in header.iter().enumerate() {
        if h != "path" && h != "id" && !OPTION_COLUMNS.contains(&h.as_str()) {
            return Err(CliError::input(format!(
                "{shown}:1: unknown column `{h}` (column {}): expected path, id, or a reading \
                 option: {}",
                i + 1,
                OPTION_COLUMNS.join(", ")
            )));
        }
    }
    if let Some(dup) = header
        .iter()
        .enumerate()
        .find(|(i, h)| header[..*i].contains(h))
    {
        return Err(CliError::input(format!(
            "{shown}:1: column `{}` appears twice",
            dup.1
        )));
    }
    let id_col = col("id");
    let base = crate::output::parent_dir(path);
    let mut entries = Vec::new();
    let mut seen: HashMap<String, u64> = HashMap::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| manifest_err(&shown, &e))?;
        let line = rec.position().map_or(0, |p| p.line());
        let cell = |i: usize| rec.get(i).unwrap_or("").to_string();
        let p = cell(path_col);
        let mut invalid = None;
        if p.is_empty() {
            invalid = Some(format!("{shown}:{line}: empty path"));
        }
        let resolved = {
            let q = PathBuf::from(&p);
            if q.is_absolute() || p == "-" || base == Path::new(".") {
                q
            } else {
                base.join(q)
            }
        };
        let id = match id_col.map(cell).filter(|s| !s.is_empty()) {
            Some(id) => id,
            None => Path::new(&p)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
        };
        if invalid.is_none() {
            if id.is_empty() || id.starts_with('.') || id.contains(['/', '\\']) {
                invalid = Some(format!(
                    "{shown}:{line}: id `{id}`: expected a name without `/` or `\\` that does not start with `.` (it names the --out-dir file)"
                ));
            } else if let Some(first) = seen.get(&id) {
                invalid = Some(format!(
                    "{shown}:{line}: duplicate id `{id}` (line {first} has it): give each row its own id"
                ));
            } else {
                seen.insert(id.clone(), line);
            }
        }
        if p == "-" && invalid.is_none() {
            invalid = Some(format!(
                "{shown}:{line}: path `-`: a batch reads files, not standard input"
            ));
        }
        let options = header
            .iter()
            .enumerate()
            .filter(|(_, h)| OPTION_COLUMNS.contains(&h.as_str()))
            .map(|(i, h)| (h.clone(), cell(i)))
            .filter(|(_, v)| !v.is_empty())
            .collect();
        entries.push(Entry {
            line,
            id,
            path: p,
            resolved,
            base: base.clone(),
            options,
            invalid,
        });
    }
    if entries.is_empty() {
        return Err(CliError::input(format!(
            "{shown}: no recordings: expected a header and at least one row"
        )));
    }
    Ok(entries)
}

fn manifest_err(shown: &str, e: &csv::Error) -> CliError {
    let line = e
        .position()
        .map_or(String::new(), |p| format!(":{}", p.line()));
    let what = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("expected {expected_len} fields (as the header), found {len}"),
        csv::ErrorKind::Utf8 { .. } => "expected UTF-8 text".to_string(),
        _ => e.to_string(),
    };
    CliError::input(format!("{shown}{line}: {what}"))
}

/// The command line's defaults for the option columns.
struct Defaults {
    scale: Option<f64>,
    sample_rate: Option<f64>,
    unit: Option<RateUnit>,
    format: Option<Format>,
    column: Option<ColumnSel>,
}

impl Defaults {
    fn of(a: &Args) -> Self {
        Defaults {
            scale: a.scale,
            sample_rate: a.sample_rate,
            unit: a.unit,
            format: a.format,
            column: a.column.clone(),
        }
    }
}

/// The reading flags of one row: the defaults, then its cells.
fn input_args(e: &Entry, d: &Defaults) -> Result<InputArgs, String> {
    let mut a = InputArgs {
        input: e.resolved.clone(),
        format: d.format,
        delimiter: None,
        decimal_comma: false,
        column: d.column.clone(),
        time_column: None,
        time_unit: None,
        sample_rate: d.sample_rate,
        unit: d.unit.unwrap_or(RateUnit::Lsb {
            scale_lsb_per_deg_s: None,
        }),
        scale: d.scale,
        missing: None,
        frame: None,
        read_from: None,
    };
    for (k, v) in &e.options {
        let bad = |what: &str, err: String| {
            format!("column `{k}`: expected {what}, found \"{v}\" ({err})")
        };
        let num = |what: &str| v.parse::<f64>().map_err(|x| bad(what, x.to_string()));
        match k.as_str() {
            "format" => {
                a.format = Some(
                    v.parse::<Format>()
                        .map_err(|x| bad("a format", x.to_string()))?,
                )
            }
            "delimiter" => a.delimiter = Some(v.clone()),
            "decimal_comma" => {
                a.decimal_comma = match v.to_ascii_lowercase().as_str() {
                    "true" | "yes" | "1" => true,
                    "false" | "no" | "0" => false,
                    _ => return Err(bad("true or false", "not a boolean".into())),
                }
            }
            "column" => {
                a.column = Some(
                    v.parse::<ColumnSel>()
                        .map_err(|x| bad("a column", x.to_string()))?,
                )
            }
            "time_column" => a.time_column = Some(v.clone()),
            "frame" => {
                // a spec file, like `path`, is relative to the manifest
                let builtin = fogkit::frames::BUILT_IN
                    .iter()
                    .any(|b| b.eq_ignore_ascii_case(v));
                a.frame = Some(match (builtin, Path::new(v).is_absolute()) {
                    (false, false) if e.base != Path::new(".") => {
                        e.base.join(v).to_string_lossy().into_owned()
                    }
                    _ => v.clone(),
                });
            }
            "time_unit" => a.time_unit = Some(v.clone()),
            "sample_rate" => a.sample_rate = Some(num("a sample rate in Hz")?),
            "unit" => a.unit = v.parse::<RateUnit>().map_err(|x| bad("a unit", x))?,
            "scale" => a.scale = Some(num("a scale factor in LSB per deg/s")?),
            "missing" => {
                a.missing = Some(
                    v.parse::<Missing>()
                        .map_err(|x| bad("skip or interpolate", x.to_string()))?,
                )
            }
            _ => unreachable!("checked with the header"),
        }
    }
    Ok(a)
}

/// Run one recording: its summary cells, and the detail for --out-dir.
fn run_one(e: &Entry, d: &Defaults, cfg: &PipelineConfig) -> (Cells, Option<Value>) {
    let error_row = |msg: String| {
        let mut c: Cells = vec![e.id.clone(), e.path.clone(), "error".into(), msg];
        c.resize(LEAD.len() + COLUMNS.len(), String::new());
        (c, None)
    };
    if let Some(msg) = &e.invalid {
        return error_row(msg.clone());
    }
    let at = |m: String| format!("line {}: {m}", e.line);
    let args = match input_args(e, d) {
        Ok(a) => a,
        Err(m) => return error_row(at(m)),
    };
    match figures(&args, cfg) {
        Ok((cells, detail)) => {
            let mut c: Cells = vec![e.id.clone(), e.path.clone(), "ok".into(), String::new()];
            c.extend(cells);
            let mut obj = Map::new();
            obj.insert("id".into(), json!(e.id));
            obj.insert("path".into(), json!(e.path));
            obj.insert("unit".into(), json!(c[4]));
            for (k, v) in LEAD.iter().zip(&c).skip(5) {
                obj.insert((*k).into(), json!(v.parse::<u64>().unwrap_or(0)));
            }
            for (k, v) in detail.0 {
                // counts as integers, figures as numbers
                let v = match v {
                    Some(x) if COUNTS.contains(&k) => json!(x as u64),
                    Some(x) => json!(x),
                    None => Value::Null,
                };
                obj.insert(k.into(), v);
            }
            obj.insert("read".into(), detail.1);
            obj.insert("fit".into(), detail.2);
            (c, Some(Value::Object(obj)))
        }
        Err(m) => error_row(m.msg),
    }
}

/// The detail of one recording: the named figures, the read notes, the fit.
type Detail = (Vec<(&'static str, Option<f64>)>, Value, Value);

/// Read and characterise one recording.
fn figures(args: &InputArgs, cfg: &PipelineConfig) -> CliResult<(Cells, Detail)> {
    let mut opened = Opened::open(args, true)?;
    if args.sample_rate.is_none() && !opened.has_time() {
        return Err(CliError::input(format!(
            "{}: no sample rate: give a sample_rate column (or --sample-rate) or a time column",
            opened.name()
        )));
    }
    let (values, _times) = opened.read_all()?;
    let read = opened.finish_with(false);
    let name = opened.name();
    let fs = opened
        .sample_rate()
        .ok_or_else(|| CliError::input(format!("{name}: cannot tell the sample rate")))?;
    let unit = opened.unit();
    let f = characterise(&values, fs, cfg).map_err(|e| CliError::input(format!("{name}: {e}")))?;
    let to_deg_h = unit.to_deg_h();
    let cols = f.columns(to_deg_h);
    let summary = opened.summary();
    let mut cells: Cells = vec![
        opened.unit_label(),
        summary.gaps.to_string(),
        (summary.skipped + summary.interpolated).to_string(),
    ];
    cells.extend(cols.iter().map(|(_, v)| v.map_or(String::new(), fmt_f64)));
    let fit = crate::cmd::fit::fit(f.terms.clone(), to_deg_h).json;
    Ok((cells, (cols, read, fit)))
}

/// Write DIR/<id>.json atomically.
fn write_detail(dir: &Path, id: &str, detail: &Value) -> CliResult {
    let path = dir.join(format!("{id}.json"));
    let mut out = Output::create(&path)?;
    let text = serde_json::to_string_pretty(detail)
        .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    out.write_all(text.as_bytes())?;
    out.write_all(b"\n")?;
    let mut p = Pending::default();
    p.finish(out)?;
    p.commit()
}

/// The rows of a previous run that can be reused: `ok` rows of SUMMARY.csv
/// and of SUMMARY.csv.partial with the current header, by (id, path).
fn reusable(
    output: &Path,
    partial: &Path,
    header: &[String],
) -> CliResult<HashMap<(String, String), Cells>> {
    let mut map = HashMap::new();
    for p in [output, partial] {
        let Ok(text) = std::fs::read(p) else {
            continue;
        };
        let shown = p.display().to_string();
        let mut r = csv::ReaderBuilder::new()
            .flexible(true)
            .from_reader(&text[..]);
        let h: Vec<String> = r
            .headers()
            .map_err(|e| manifest_err(&shown, &e))?
            .iter()
            .map(str::to_string)
            .collect();
        if h != header {
            return Err(CliError::input(format!(
                "{shown}: --resume: its columns are not this version's summary columns: \
                 remove it (or run without --resume)"
            )));
        }
        for rec in r.records() {
            // a partial file may end in a half-written row (an interrupted
            // run): that row is run again
            let Ok(rec) = rec else { continue };
            if rec.len() != header.len() || rec.get(2) != Some("ok") {
                continue;
            }
            let cells: Cells = rec.iter().map(str::to_string).collect();
            map.insert((cells[0].clone(), cells[1].clone()), cells);
        }
    }
    Ok(map)
}

/// SUMMARY.csv.partial: the rows done, appended and flushed one by one.
struct Journal {
    file: std::fs::File,
    shown: String,
}

impl Journal {
    fn create(path: &Path, header: &[String]) -> CliResult<Self> {
        let shown = path.display().to_string();
        let file = std::fs::File::create(path).map_err(|e| {
            CliError::input(format!(
                "{shown}: cannot write the progress file: {}",
                crate::output::io_message(&e)
            ))
        })?;
        let mut j = Journal { file, shown };
        j.append(header)?;
        Ok(j)
    }

    fn append(&mut self, cells: &[String]) -> CliResult {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(cells).map_err(csv_err)?;
        let line = w.into_inner().map_err(|e| csv_err(e.into_error()))?;
        self.file
            .write_all(&line)
            .and_then(|()| self.file.flush())
            .map_err(|e| {
                CliError::input(format!(
                    "{}: cannot write the progress file: {}",
                    self.shown,
                    crate::output::io_message(&e)
                ))
            })
    }
}
