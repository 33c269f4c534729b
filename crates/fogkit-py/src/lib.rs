//! `fogkit._fogkit`: the Python package's extension module, a thin layer
//! over the `fogkit` library (no numerics here).
//!
//! Each function takes numpy arrays and the keyword arguments of the
//! matching `fogkit` command, named as its flags (`--despike-window` is
//! `despike_window`) with the same defaults; it validates them as the CLI
//! does (the library's [`ReadFlags`], [`SimFlags`], [`PipelineError::flag`]
//! give the same one-line messages), runs the same library calls with the
//! GIL released, and returns numpy arrays and the CLI's JSON documents
//! ([`fogkit::report`]) as dicts. Errors are `ValueError` with the CLI's
//! message (without its `error: ` prefix).
//!
//! Input arrays ([`series`]): a C-contiguous float64 array in native byte
//! order is read in place (no copy); other integer and floating arrays
//! (and sequences numpy turns into them) are converted to float64 with one
//! copy; boolean, complex, object, string and datetime arrays, and arrays
//! that are not one-dimensional, are refused.

use fogkit::allan::checks::RecordChecks;
use fogkit::allan::curve::{allan_curve_finite, fit_record};
use fogkit::allan::dev::{
    checked_phase, checked_phase_dev_only, deviation_finite, FinitePhase, PhaseError,
};
use fogkit::allan::taus::ALL_TAUS_MAX_SAMPLES;
use fogkit::allan::{DataKind, DevKind, TauGrid};
use fogkit::despike::HampelConfig;
use fogkit::detrend::DetrendMethod;
use fogkit::io::{ColumnSel, Format, Missing, ReadFlags, RecordingReader};
use fogkit::pipeline::{Columns, Pipeline, PipelineConfig};
use fogkit::report::{
    bias_figures, compensate_report, fit_file_json, fit_terms_json, non_finite_error, stats_json,
    CompensateContext, CompensateTally, FitContext, WindowStat,
};
use fogkit::savgol::SavGol;
use fogkit::sim::{Preset, SimFlags, Simulator};
use fogkit::stats::{bias_stability, window_len, Summary};
use fogkit::units::RateUnit;
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use pyo3::IntoPyObjectExt;
use serde_json::Value;

/// The name of an array input in messages (the CLI names its file).
const ARRAY_NAME: &str = "<array>";

/// A `ValueError` with this message.
fn err(msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(msg.to_string())
}

/// The argument `x` as a one-dimensional float64 array that can be read
/// as a slice: the array itself when it is C-contiguous float64 in native
/// byte order (no copy), else a float64 copy of an integer or floating
/// array; anything else is a `ValueError`.
fn series<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    arg: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    if let Ok(a) = x.downcast::<PyArray1<f64>>() {
        if a.is_c_contiguous() {
            return Ok(a.clone());
        }
    }
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (x,)).map_err(|e| {
        err(format!(
            "{arg}: expected a one-dimensional numeric array, and numpy cannot make an array of it: {e}"
        ))
    })?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    let dtype = arr.getattr("dtype")?;
    let dtype_s = dtype.str()?.to_string();
    if ndim != 1 {
        let shape = arr.getattr("shape")?.str()?.to_string();
        return Err(err(format!(
            "{arg}: expected a one-dimensional array, found {ndim} dimensions (shape {shape}); \
             give one column, e.g. x[:, 0] or x.ravel()"
        )));
    }
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        let what = match kind.as_str() {
            "b" => "boolean",
            "c" => "complex",
            "O" => "object",
            "U" | "S" => "string",
            "M" | "m" => "datetime",
            _ => "non-numeric",
        };
        return Err(err(format!(
            "{arg}: expected an integer or floating array (converted to float64), found dtype {dtype_s} ({what})"
        )));
    }
    let conv = np.call_method1("ascontiguousarray", (arr, "float64"))?;
    Ok(conv.downcast_into::<PyArray1<f64>>()?)
}

/// serde_json's value as the Python object json.loads would give
/// (objects in key order).
fn to_py(py: Python<'_>, v: &Value) -> PyResult<PyObject> {
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_py_any(py)?,
        Value::Number(n) => {
            if let Some(i) = n.as_u64() {
                i.into_py_any(py)?
            } else if let Some(i) = n.as_i64() {
                i.into_py_any(py)?
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_py_any(py)?
            }
        }
        Value::String(s) => s.into_py_any(py)?,
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(to_py(py, x)?)?;
            }
            l.into_any().unbind()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// `unit` and `scale` as the CLI's `--unit`/`--scale`.
fn rate_unit(unit: &str, scale: Option<f64>) -> PyResult<RateUnit> {
    let u: RateUnit = unit.parse().map_err(|e| err(format!("--unit: {e}")))?;
    fogkit::io::rate_unit(u, scale).map_err(err)
}

/// `--sample-rate` given to an array function: positive and finite.
fn check_rate(sample_rate: Option<f64>) -> PyResult<()> {
    ReadFlags {
        sample_rate,
        ..ReadFlags::default()
    }
    .read_options()
    .map(|_| ())
    .map_err(err)
}

/// The first sample that is not finite, as the error an array gives.
fn check_finite(x: &[f64]) -> PyResult<()> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(err(format!(
            "{ARRAY_NAME}: sample {i} is not finite ({}): drop or fill missing values first \
             (fogkit.read(..., missing=\"skip\"|\"interpolate\") does it for a file)",
            x[i]
        ))),
    }
}

/// Read a recording: any file the `fogkit` tool reads, with its reading
/// options.
///
/// Text (CSV, TSV/whitespace, `#` comments, a header line, a time column
/// found by name) or raw binary (`format="f64le"` ... `"i16be"`, or by the
/// extensions .f64 .f32 .i32 .i16); the options are the CLI's reading
/// flags (``fogkit COMMAND --help``) with the same names and defaults.
///
/// Returns a dict: ``rate`` (float64 array), ``t`` (float64 array of
/// seconds, or None without a time column), ``sample_rate_hz`` (the given
/// rate, else the time column's, else None), ``input``, ``format``,
/// ``columns``, ``rate_column``, ``time_column``, ``extra`` (a dict of the
/// ``extra`` columns asked for by name, read in the same pass, NaN for an
/// empty cell: e.g. ``extra=["pos"]`` for ``northfind``) and
/// ``input_report`` (the
/// ``input_report`` of the CLI's JSON outputs: rows, skipped and
/// interpolated values, gaps, notes, warnings).
///
/// Raises ValueError with the CLI's one-line message (file and line, or
/// byte offset) on bad input; a time column whose median interval is
/// implausible for a gyro in its unit (the CLI's warning, naming the
/// ``time_unit`` to try) gives a UserWarning.
///
/// Examples
/// --------
/// >>> rec = fogkit.read("static.csv", column="rate")          # doctest: +SKIP
/// >>> rec["rate"].shape, rec["sample_rate_hz"]                # doctest: +SKIP
/// ((1080000,), 100.0)
/// >>> raw = fogkit.read("rec.f64", sample_rate=1000.0)        # doctest: +SKIP
#[pyfunction]
#[pyo3(signature = (path, *, format=None, delimiter=None, decimal_comma=false, column=None,
    time_column=None, time_unit=None, sample_rate=None, missing=None, extra=None))]
#[allow(clippy::too_many_arguments)]
fn read(
    py: Python<'_>,
    path: std::path::PathBuf,
    format: Option<&str>,
    delimiter: Option<String>,
    decimal_comma: bool,
    column: Option<&Bound<'_, PyAny>>,
    time_column: Option<&Bound<'_, PyAny>>,
    time_unit: Option<String>,
    sample_rate: Option<f64>,
    missing: Option<&str>,
    extra: Option<Vec<String>>,
) -> PyResult<PyObject> {
    let path_s = path.to_string_lossy().into_owned();
    let extra = extra.unwrap_or_default();
    let format = format
        .map(str::parse::<Format>)
        .transpose()
        .map_err(|e| err(format!("--format: {e}")))?;
    let column = match column {
        None => None,
        Some(c) => Some(if let Ok(i) = c.extract::<usize>() {
            ColumnSel::Index(i)
        } else {
            c.extract::<String>()?
                .parse::<ColumnSel>()
                .map_err(|e| err(format!("--column: {e}")))?
        }),
    };
    let time_column = match time_column {
        None => None,
        Some(c) => Some(match c.extract::<usize>() {
            Ok(i) => i.to_string(),
            Err(_) => c.extract::<String>()?,
        }),
    };
    let missing = missing
        .map(str::parse::<Missing>)
        .transpose()
        .map_err(|e| err(format!("--missing: {e}")))?;
    let flags = ReadFlags {
        path: path_s.clone(),
        format,
        delimiter,
        decimal_comma,
        column,
        time_column,
        time_unit,
        sample_rate,
        missing,
        frame: None,
    };
    let opts = flags.read_options().map_err(err)?;
    let result = py.allow_threads(|| -> Result<_, String> {
        let file = std::fs::File::open(&path).map_err(|e| format!("{path_s}: cannot open: {e}"))?;
        let mut r = RecordingReader::new(file, &path_s, &opts).map_err(|e| e.to_string())?;
        for c in &extra {
            r.add_column(&ColumnSel::Name(c.clone()))
                .map_err(|e| e.to_string())?;
        }
        let meta = (
            r.file().to_string(),
            r.format().name().to_string(),
            r.columns().to_vec(),
            r.rate_column().to_string(),
            r.time_column().map(str::to_string),
        );
        let rec = r.read_all().map_err(|e| e.to_string())?;
        Ok((meta, rec, r.take_columns()))
    });
    let ((name, fmt, columns, rate_col, time_col), rec, extra_values) = result.map_err(err)?;
    let fs = sample_rate.or_else(|| rec.summary.time_rate_hz());
    // what the CLI prints as `warning: FILE: ...` (an implausible time unit)
    if let Some(w) = rec.summary.time_unit_warning() {
        let msg = std::ffi::CString::new(format!("{name}: {w}")).unwrap_or_default();
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyUserWarning>(),
            &msg,
            1,
        )?;
    }
    let d = PyDict::new(py);
    d.set_item("rate", PyArray1::from_vec(py, rec.values))?;
    match rec.times {
        Some(t) => d.set_item("t", PyArray1::from_vec(py, t))?,
        None => d.set_item("t", py.None())?,
    }
    d.set_item("sample_rate_hz", fs)?;
    d.set_item("input", name)?;
    d.set_item("format", fmt)?;
    d.set_item("columns", columns)?;
    d.set_item("rate_column", rate_col)?;
    d.set_item("time_column", time_col)?;
    let ex = PyDict::new(py);
    for (c, v) in extra.iter().zip(extra_values) {
        ex.set_item(c, PyArray1::from_vec(py, v))?;
    }
    d.set_item("extra", ex)?;
    d.set_item(
        "input_report",
        to_py(py, &fogkit::report::read_summary_json(&rec.summary, None))?,
    )?;
    Ok(d.into_any().unbind())
}

/// The paper's pipeline, despike → detrend → smooth, as ``fogkit
/// compensate``.
///
/// Keyword arguments are the command's flags with the same defaults:
/// ``despike`` ("hampel" or "none"), ``despike_window`` (odd, >= 3),
/// ``despike_threshold`` (robust sigmas, 1.4826 x MAD), ``despike_block``
/// (samples per MAD block), ``despike_passes`` (1 to 100), ``detrend``
/// ("segmented", "classic", "lsq" or "none"), ``segment`` (samples),
/// ``smooth`` ("sg5", "sg:W:P" or "none"), ``passes`` (1 to 100), and for
/// the report ``sample_rate`` (Hz: slopes per second), ``unit``
/// ("lsb", "deg/s", "deg/h", "rad/s") and ``scale`` (LSB per deg/s): with a
/// known unit the report has Table 1 in deg/h too.
///
/// Returns ``(columns, report)``: ``columns`` a dict of arrays of the
/// input's length, ``raw`` (the input itself when it is contiguous
/// float64), ``despiked``, ``trend``, ``detrended``, ``compensated``
/// (float64) and ``outlier`` (bool), the columns of OUT.csv; ``report``
/// the dict of ``compensate --report`` (report.json), the same keys and
/// numbers (``input`` is "<array>", ``input_report`` None).
///
/// Examples
/// --------
/// >>> import numpy as np, fogkit
/// >>> x = 100.0 + 0.01 * np.arange(3000.0)
/// >>> x[1234] += 500.0
/// >>> cols, rep = fogkit.compensate(x, sample_rate=100.0)
/// >>> bool(cols["outlier"][1234]), rep["outliers"]
/// (True, 1)
/// >>> rep["stages"]
/// ['despike:hampel:15:4.5', 'detrend:segmented:1500', 'smooth:sg5:1']
#[pyfunction]
#[pyo3(signature = (x, *, sample_rate=None, unit="lsb", scale=None, despike="hampel",
    despike_window=15, despike_threshold=4.5, despike_block=1500, despike_passes=1,
    detrend="segmented", segment=1500, smooth="sg5", passes=1))]
#[allow(clippy::too_many_arguments)]
fn compensate<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    sample_rate: Option<f64>,
    unit: &str,
    scale: Option<f64>,
    despike: &str,
    despike_window: usize,
    despike_threshold: f64,
    despike_block: usize,
    despike_passes: usize,
    detrend: &str,
    segment: usize,
    smooth: &str,
    passes: usize,
) -> PyResult<(Bound<'py, PyDict>, PyObject)> {
    let despike = match despike {
        "none" => None,
        "hampel" => Some((
            HampelConfig {
                window: despike_window,
                threshold: despike_threshold,
                block_len: despike_block,
                ..HampelConfig::default()
            },
            despike_passes,
        )),
        s => {
            return Err(err(format!(
                "--despike: expected hampel or none, found {s:?}"
            )))
        }
    };
    let detrend = match detrend {
        "none" => None,
        "classic" => Some(DetrendMethod::Classic),
        "segmented" => Some(DetrendMethod::Segmented(segment)),
        "lsq" => Some(DetrendMethod::LeastSquares(segment)),
        s => {
            return Err(err(format!(
                "--detrend: expected segmented, classic, lsq or none, found {s:?}"
            )))
        }
    };
    let smooth = match smooth {
        "none" => None,
        s => Some((
            s.parse::<SavGol>()
                .map_err(|e| err(format!("--smooth: {e}")))?,
            passes,
        )),
    };
    let cfg = PipelineConfig {
        despike,
        detrend,
        smooth,
    };
    let mut pipeline = Pipeline::new(&cfg).map_err(|e| err(format!("{}: {e}", e.flag())))?;
    check_rate(sample_rate)?;
    let unit = rate_unit(unit, scale)?;
    let raw = series(py, x, "x")?;
    let view = raw.readonly();
    let xs = view.as_slice()?;
    check_finite(xs)?;
    let run = py.allow_threads(|| -> Result<(Columns, CompensateTally), String> {
        // the whole record's columns but `raw`, appended piece by piece
        let mut cols = Columns::default();
        let mut tally = CompensateTally::default();
        pipeline.run_pieces(xs, fogkit::io::READ_CHUNK, |piece| {
            if let Some(e) = non_finite_error(ARRAY_NAME, piece) {
                return Err(e);
            }
            tally.add_columns(piece);
            // (not `raw`: the input array itself is the raw column)
            cols.despiked.extend_from_slice(&piece.despiked);
            cols.trend.extend_from_slice(&piece.trend);
            cols.detrended.extend_from_slice(&piece.detrended);
            cols.compensated.extend_from_slice(&piece.compensated);
            cols.outlier.extend_from_slice(&piece.outlier);
            Ok(())
        })?;
        if tally.count() == 0 {
            return Err(format!("{ARRAY_NAME}: no samples"));
        }
        Ok((cols, tally))
    });
    let (
        Columns {
            despiked,
            trend,
            detrended,
            compensated,
            outlier,
            ..
        },
        tally,
    ) = run.map_err(err)?;
    let report = compensate_report(
        &tally,
        &CompensateContext {
            input: ARRAY_NAME,
            unit,
            sample_rate_hz: sample_rate,
            segments: pipeline.segments(),
            stages: pipeline.labels(),
            input_report: Value::Null,
        },
    );
    drop(view);
    let d = PyDict::new(py);
    d.set_item("raw", raw)?;
    d.set_item("despiked", PyArray1::from_vec(py, despiked))?;
    d.set_item("trend", PyArray1::from_vec(py, trend))?;
    d.set_item("detrended", PyArray1::from_vec(py, detrended))?;
    d.set_item("compensated", PyArray1::from_vec(py, compensated))?;
    d.set_item("outlier", PyArray1::from_vec(py, outlier))?;
    Ok((d, to_py(py, &report)?))
}

/// One recording's figures, as one row of `fogkit batch`'s summary
/// (`fogkit::fleet`): a dict of the summary's figure columns in order,
/// floats (counts as ints), None where not known.
///
/// >>> import numpy as np, fogkit
/// >>> x = 100 + np.random.default_rng(1).normal(size=50_000)
/// >>> f = fogkit.characterise(x, 100.0, unit="deg/h")
/// >>> f["samples"], round(f["bias_deg_h"])
/// (50000, 100)
#[pyfunction]
#[pyo3(signature = (x, sample_rate, *, unit="lsb", scale=None, detrend="segmented", segment=1500))]
fn characterise<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    sample_rate: f64,
    unit: &str,
    scale: Option<f64>,
    detrend: &str,
    segment: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let detrend = match detrend {
        "none" => None,
        "classic" => Some(DetrendMethod::Classic),
        "segmented" => Some(DetrendMethod::Segmented(segment)),
        "lsq" => Some(DetrendMethod::LeastSquares(segment)),
        s => {
            return Err(err(format!(
                "--detrend: expected segmented, classic, lsq or none, found {s:?}"
            )))
        }
    };
    let cfg = PipelineConfig {
        detrend,
        ..PipelineConfig::default()
    };
    Pipeline::new(&cfg).map_err(|e| err(format!("--segment: {e}")))?;
    check_rate(Some(sample_rate))?;
    let unit = rate_unit(unit, scale)?;
    let arr = series(py, x, "x")?;
    let view = arr.readonly();
    let xs = view.as_slice()?;
    check_finite(xs)?;
    let figures = py
        .allow_threads(|| fogkit::fleet::characterise(xs, sample_rate, &cfg))
        .map_err(|e| err(format!("{ARRAY_NAME}: {e}")))?;
    let d = PyDict::new(py);
    for (k, v) in figures.columns(unit.to_deg_h()) {
        match v {
            Some(v)
                if matches!(
                    k,
                    "samples" | "outliers" | "outliers_positive" | "outliers_negative"
                ) =>
            {
                d.set_item(k, v as u64)?
            }
            Some(v) => d.set_item(k, v)?,
            None => d.set_item(k, py.None())?,
        }
    }
    Ok(d)
}

/// `--ci`: strictly between 0 and 1.
fn check_ci(ci: f64) -> PyResult<()> {
    if !(ci > 0.0 && ci < 1.0) {
        return Err(err(format!(
            "--ci: expected a confidence level strictly between 0 and 1, found {ci}"
        )));
    }
    Ok(())
}

/// `--data`.
fn data_kind(data: &str) -> PyResult<DataKind> {
    match data {
        "rate" => Ok(DataKind::Rate),
        "angle" => Ok(DataKind::Angle),
        s => Err(err(format!("--data: expected rate or angle, found {s:?}"))),
    }
}

/// The phase (integrated angle) of a record as `fogkit allan` forms it
/// ([`checked_phase`]: the input itself for angle data; without what only
/// the bounds use where `dev_only`), with the CLI's messages.
fn phase_of(x: &[f64], kind: DataKind, fs: f64, dev_only: bool) -> Result<FinitePhase<'_>, String> {
    use fogkit::io::write::fmt_f64;
    let tau0 = 1.0 / fs;
    let phase = if dev_only {
        checked_phase_dev_only(x, kind, tau0)
    } else {
        checked_phase(x, kind, tau0)
    };
    phase.map_err(|e| match e {
        PhaseError::NonFinite { index } => format!("{ARRAY_NAME}: sample {index} is not finite"),
        PhaseError::NoMemory { len } => format!(
            "{ARRAY_NAME}: not enough memory for the phase of {len} samples: {} bytes more \
             are needed beside the record",
            len as u64 * 8
        ),
        PhaseError::Overflow { index, value } => format!(
            "{ARRAY_NAME}: the integrated angle overflows f64 at sample {index} ({value}): the sum of rate × sample period ({} s, --sample-rate {}) exceeds about 1.8e308; expected a larger sample rate or smaller values",
            fmt_f64(tau0),
            fmt_f64(fs)
        ),
    })
}

/// The Allan-deviation family with confidence bounds, as ``fogkit allan``
/// prints its curve (CURVE.csv).
///
/// ``x`` holds rate samples (``data="rate"``, allantools' "freq") or
/// integrated angle (``data="angle"``, "phase", read in place without a
/// copy) at ``sample_rate`` Hz. ``dev`` is one of oadev, adev, mdev, hdev,
/// ohdev, tdev, totdev; ``taus`` a grid: "octave" (m = 1, 2, 4, ...),
/// "decade" (1, 2, 4 x 10^k), "all" (every m; refused beyond 50 000
/// samples unless ``force=True``), "log:N" (N log-spaced m per decade), or
/// taus in seconds "T1,T2,..." (each rounded to a whole m); ``ci`` the
/// confidence level of the bounds (default 0.683, Stable32's).
///
/// Returns a dict of arrays keyed like CURVE.csv's columns: ``tau`` (s),
/// ``m``, ``n`` (number of terms), ``alpha`` (the noise type identified at
/// that tau and used for the bounds), ``dev``, ``lo``, ``hi``: the CLI's
/// numbers to the last bit. With ``ci=None`` only the deviation is
/// computed (no noise identification, no bounds: about 2.5x faster, what
/// allantools' functions compute): ``tau``, ``m``, ``n``, ``dev``.
///
/// Examples
/// --------
/// >>> import numpy as np, fogkit
/// >>> x = np.random.default_rng(1).normal(size=100_000)
/// >>> c = fogkit.allan(x, 100.0)
/// >>> list(c)
/// ['tau', 'm', 'n', 'alpha', 'dev', 'lo', 'hi']
/// >>> c["tau"][:3]
/// array([0.01, 0.02, 0.04])
/// >>> bool(abs(c["dev"][0] - 1.0) < 0.01)      # white noise: sigma at tau0
/// True
#[pyfunction]
#[pyo3(signature = (x, sample_rate, *, dev="oadev", taus="octave", data="rate", ci=Some(0.683), force=false),
    text_signature = "(x, sample_rate, *, dev='oadev', taus='octave', data='rate', ci=0.683, force=False)")]
#[allow(clippy::too_many_arguments)]
fn allan<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    sample_rate: f64,
    dev: &str,
    taus: &str,
    data: &str,
    ci: Option<f64>,
    force: bool,
) -> PyResult<Bound<'py, PyDict>> {
    if let Some(ci) = ci {
        check_ci(ci)?;
    }
    let grid: TauGrid = taus.parse().map_err(|e| err(format!("--taus: {e}")))?;
    let kind: DevKind = dev.parse().map_err(|e| err(format!("--dev: {e}")))?;
    let data_kind = data_kind(data)?;
    check_rate(Some(sample_rate))?;
    let arr = series(py, x, "x")?;
    let view = arr.readonly();
    let xs = view.as_slice()?;
    let n = xs.len();
    if grid == TauGrid::All && n > ALL_TAUS_MAX_SAMPLES && !force {
        return Err(err(format!(
            "{ARRAY_NAME}: --taus all on {n} samples computes about {} taus, each a pass over the whole record (the time grows with the square of its length: minutes beyond 10^5 samples); use --taus log:N (e.g. log:100) or add --force to run it anyway (limit without --force: {ALL_TAUS_MAX_SAMPLES} samples)",
            n / 2
        )));
    }
    let tau0 = 1.0 / sample_rate;
    let (points, bounded) = py
        .allow_threads(|| -> Result<_, String> {
            let ms = grid
                .factors(kind, n, data_kind, tau0)
                .map_err(|e| format!("{ARRAY_NAME}: {e}"))?;
            let phase = phase_of(xs, data_kind, sample_rate, ci.is_none())?;
            let at = |e: fogkit::allan::AllanError| format!("{ARRAY_NAME}: {e}");
            Ok(match ci {
                Some(ci) => {
                    let rows = allan_curve_finite(kind, &phase, tau0, &ms, ci).map_err(at)?;
                    (rows.iter().map(|r| r.point).collect::<Vec<_>>(), Some(rows))
                }
                None => (deviation_finite(kind, &phase, tau0, &ms).map_err(at)?, None),
            })
        })
        .map_err(err)?;
    drop(view);
    let d = PyDict::new(py);
    let f = |v: Vec<f64>| PyArray1::from_vec(py, v);
    let i = |v: Vec<i64>| PyArray1::from_vec(py, v);
    d.set_item("tau", f(points.iter().map(|p| p.tau).collect()))?;
    d.set_item("m", i(points.iter().map(|p| p.m as i64).collect()))?;
    d.set_item("n", i(points.iter().map(|p| p.n as i64).collect()))?;
    match bounded {
        Some(rows) => {
            d.set_item("alpha", i(rows.iter().map(|r| r.alpha as i64).collect()))?;
            d.set_item("dev", f(points.iter().map(|p| p.dev).collect()))?;
            d.set_item("lo", f(rows.iter().map(|r| r.lo).collect()))?;
            d.set_item("hi", f(rows.iter().map(|r| r.hi).collect()))?;
        }
        None => d.set_item("dev", f(points.iter().map(|p| p.dev).collect()))?,
    }
    Ok(d)
}

/// The IEEE-952 noise terms and bias figures of a record: the content of
/// ``fogkit allan --json FIT.json`` as a dict.
///
/// The terms (``quantization_deg``, ``arw_deg_sqrt_h``,
/// ``bias_instability_deg_h``, ``rrw_deg_h_sqrt_h``, ``rate_ramp_deg_h2``,
/// each with ``_lo``/``_hi`` 95 % bounds, or None with the reason under
/// ``unsupported``) are fitted to the overlapping Allan deviation on the
/// fit's own grid (``fit_grid``); ``fit_goodness``, ``warnings`` (spiky or
/// smoothed record, taus left out, model misses), the bias and GJB bias
/// stability (10 s, 100 s) in deg/h and input units. A known unit is
/// needed: ``unit`` "deg/s", "deg/h", "rad/s", or "lsb" with ``scale``
/// (LSB per deg/s). ``dev`` and ``ci`` are the printed curve's settings,
/// recorded in the dict as the CLI records them (the fit does not use them).
///
/// Examples
/// --------
/// >>> rec, truth = fogkit.simulate(preset="fog", duration=3600, seed=3)
/// >>> fit = fogkit.fit_noise(rec["rate"], 100.0, scale=34000)
/// >>> round(fit["arw_deg_sqrt_h"], 4)                         # doctest: +SKIP
/// 0.005
#[pyfunction]
#[pyo3(signature = (x, sample_rate, *, data="rate", unit="lsb", scale=None, dev="oadev", ci=0.683))]
#[allow(clippy::too_many_arguments)]
fn fit_noise<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    sample_rate: f64,
    data: &str,
    unit: &str,
    scale: Option<f64>,
    dev: &str,
    ci: f64,
) -> PyResult<PyObject> {
    check_ci(ci)?;
    let kind: DevKind = dev.parse().map_err(|e| err(format!("--dev: {e}")))?;
    let data_kind = data_kind(data)?;
    let unit = rate_unit(unit, scale)?;
    let to_deg_h = unit.to_deg_h();
    if to_deg_h.is_none() {
        return Err(err("--json: noise terms and bias in deg/h need a known unit: give --scale LSB_PER_DEG_S for lsb input, or --unit deg/s|deg/h|rad/s"));
    }
    check_rate(Some(sample_rate))?;
    let arr = series(py, x, "x")?;
    let view = arr.readonly();
    let xs = view.as_slice()?;
    let fs = sample_rate;
    let tau0 = 1.0 / fs;
    let doc = py
        .allow_threads(|| -> Result<Value, String> {
            let n = xs.len();
            let (bias, checks) = match data_kind {
                DataKind::Rate => (bias_figures(xs, fs, to_deg_h), RecordChecks::of(xs)),
                DataKind::Angle => {
                    let rate: Vec<f64> = xs.windows(2).map(|w| (w[1] - w[0]) / tau0).collect();
                    (bias_figures(&rate, fs, to_deg_h), RecordChecks::of(&rate))
                }
            };
            // (the fit's curve has no noise identification)
            let phase = phase_of(xs, data_kind, fs, true)?;
            let fitted = fit_record(&phase, tau0)
                .map(|f| f.terms)
                .map_err(|e| e.to_string());
            let mut warnings = checks.warnings();
            if let Ok(t) = &fitted {
                warnings.extend(t.warnings.iter().cloned());
            }
            let terms = fit_terms_json(&fitted, to_deg_h);
            Ok(fit_file_json(
                Some(&terms),
                &FitContext {
                    warnings: &warnings,
                    dev: kind,
                    samples: n,
                    sample_rate_hz: fs,
                    ci,
                    bias: Some(&bias),
                    input_report: Value::Null,
                },
            ))
        })
        .map_err(err)?;
    drop(view);
    to_py(py, &doc)
}

/// Mean, variance, min, max and GJB bias stability: the dict of ``fogkit
/// stats --json``.
///
/// ``window`` are the bias-stability windows in seconds (default 10 and
/// 100): the standard deviation (n - 1) of the means of consecutive,
/// non-overlapping windows (a partial last window is not used); each needs
/// ``sample_rate``. With a known unit (``unit`` "deg/s", "deg/h", "rad/s",
/// or "lsb" with ``scale``) every figure is in deg/h too. The figures are
/// the CLI's to the last bit (the summary is merged over the CLI's
/// 65536-sample reading chunks).
///
/// Examples
/// --------
/// >>> import numpy as np, fogkit
/// >>> s = fogkit.stats(np.arange(10.0), sample_rate=1.0, window=[2])
/// >>> s["mean"], s["variance"], s["bias_stability"][0]["windows"]
/// (4.5, 9.166666666666666, 5)
#[pyfunction]
#[pyo3(signature = (x, sample_rate=None, *, window=vec![10.0, 100.0], unit="lsb", scale=None),
    text_signature = "(x, sample_rate=None, *, window=(10.0, 100.0), unit='lsb', scale=None)")]
fn stats<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    sample_rate: Option<f64>,
    window: Vec<f64>,
    unit: &str,
    scale: Option<f64>,
) -> PyResult<PyObject> {
    for &w in &window {
        if !(w.is_finite() && w > 0.0) {
            return Err(err(format!(
                "--window: expected positive seconds, found {w}"
            )));
        }
    }
    let unit = rate_unit(unit, scale)?;
    check_rate(sample_rate)?;
    let arr = series(py, x, "x")?;
    let view = arr.readonly();
    let xs = view.as_slice()?;
    check_finite(xs)?;
    if xs.is_empty() {
        return Err(err(format!("{ARRAY_NAME}: no samples")));
    }
    let fs = sample_rate;
    let doc = py.allow_threads(|| {
        let s = Summary::of_chunks(xs, fogkit::io::READ_CHUNK);
        let windows: Vec<WindowStat> = window
            .iter()
            .map(|&w| {
                let (bs, reason) = match fs {
                    None => (
                        None,
                        Some("no sample rate: give --sample-rate HZ or a time column"),
                    ),
                    Some(fs) => {
                        let n = window_len(w, fs);
                        if n == 0 {
                            (None, Some("window shorter than one sample"))
                        } else {
                            match bias_stability(xs, n) {
                                Some(v) => (Some(v), None),
                                None => (None, Some("fewer than two whole windows in the record")),
                            }
                        }
                    }
                };
                WindowStat {
                    window_s: w,
                    bias_stability: bs,
                    unsupported: reason,
                }
            })
            .collect();
        stats_json(ARRAY_NAME, unit, fs, &s, &windows, Value::Null)
    });
    drop(view);
    to_py(py, &doc)
}

/// A synthetic FOG recording with its ground truth, as ``fogkit
/// simulate`` writes it (the same seed gives the same numbers, on every
/// machine and from the CLI).
///
/// Keyword arguments are the command's flags with the same defaults and
/// units (``fogkit simulate --help``): ``preset`` ("paper", "ideal",
/// "mems", "fog"; without one, the paper's gyro at rest, and ``duration``
/// is required), ``duration`` (s), ``sample_rate`` (Hz), ``seed``, ``lat``,
/// ``heading`` (deg), ``scale`` (LSB per deg/s), ``bias`` (deg/h), ``arw``
/// (deg/sqrt(h)), ``bias_instability`` (deg/h), ``rrw`` (deg/h/sqrt(h)),
/// ``drift`` (deg/h per hour), ``drift_period`` (s), ``spikes_per_min``,
/// ``spike_amplitude`` (LSB), ``positions`` (deg), ``dwell``, ``turn`` (s),
/// ``rotate`` (deg/s), ``axis_tilt`` (deg), ``quantize``, ``no_quantize``,
/// ``quantum`` (deg/s), ``filter`` ("none", "ma:HZ", "lowpass:HZ"),
/// ``flicker_span``.
///
/// Returns ``(record, truth)``: ``record`` a dict of arrays ``t``,
/// ``rate`` and, when simulated, ``temp`` and ``pos`` (NaN while turning),
/// the columns of OUT.csv; ``truth`` a dict of arrays ``t``,
/// ``true_rate``, ``bias``, ``trend``, ``noise``, ``spike`` (TRUTH.csv).
///
/// Examples
/// --------
/// >>> import fogkit
/// >>> rec, truth = fogkit.simulate(preset="paper", seed=1)
/// >>> rec["rate"].shape
/// (9000,)
/// >>> sorted(truth)
/// ['bias', 'noise', 'spike', 't', 'trend', 'true_rate']
#[pyfunction]
#[pyo3(signature = (*, preset=None, duration=None, sample_rate=None, seed=1, lat=None,
    heading=None, scale=None, bias=None, arw=None, bias_instability=None, rrw=None, drift=None,
    drift_period=None, spikes_per_min=None, spike_amplitude=None, positions=None, dwell=None,
    turn=None, rotate=None, axis_tilt=None, quantize=false, no_quantize=false, quantum=None,
    filter=None, flicker_span=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    preset: Option<&str>,
    duration: Option<f64>,
    sample_rate: Option<f64>,
    seed: u64,
    lat: Option<f64>,
    heading: Option<f64>,
    scale: Option<f64>,
    bias: Option<f64>,
    arw: Option<f64>,
    bias_instability: Option<f64>,
    rrw: Option<f64>,
    drift: Option<f64>,
    drift_period: Option<f64>,
    spikes_per_min: Option<f64>,
    spike_amplitude: Option<f64>,
    positions: Option<Vec<f64>>,
    dwell: Option<f64>,
    turn: Option<f64>,
    rotate: Option<f64>,
    axis_tilt: Option<f64>,
    quantize: bool,
    no_quantize: bool,
    quantum: Option<f64>,
    filter: Option<String>,
    flicker_span: Option<f64>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let preset = preset
        .map(str::parse::<Preset>)
        .transpose()
        .map_err(|e| err(format!("--preset: {e}")))?;
    // what clap refuses for the CLI
    if rotate.is_some() && positions.is_some() {
        return Err(err("--rotate cannot be used with --positions"));
    }
    if quantize && no_quantize {
        return Err(err("--no-quantize cannot be used with --quantize"));
    }
    let flags = SimFlags {
        preset,
        duration,
        sample_rate,
        seed,
        lat,
        heading,
        scale,
        bias,
        arw,
        bias_instability,
        rrw,
        drift,
        drift_period,
        spikes_per_min,
        spike_amplitude,
        positions,
        dwell,
        turn,
        rotate,
        axis_tilt,
        no_quantize,
        quantize,
        quantum,
        filter,
        flicker_span,
    };
    let cfg = flags.config().map_err(err)?;
    type Cols = [Vec<f64>; 10];
    let (cols, has_temp, has_pos) = py
        .allow_threads(|| -> Result<(Cols, bool, bool), String> {
            let mut sim = Simulator::new(&cfg).map_err(|e| e.to_string())?;
            let n = usize::try_from(cfg.len()).unwrap_or(usize::MAX);
            let (has_temp, has_pos) = (sim.has_temp(), sim.has_pos());
            let mut cols: Cols = Default::default();
            for c in cols.iter_mut() {
                c.try_reserve_exact(n)
                    .map_err(|_| format!("not enough memory for {n} simulated samples"))?;
            }
            let mut chunk = Vec::with_capacity(1 << 16);
            loop {
                chunk.clear();
                if sim.fill(&mut chunk, 1 << 16) == 0 {
                    break;
                }
                for s in &chunk {
                    let v = [
                        s.t,
                        s.rate,
                        s.temp.unwrap_or(f64::NAN),
                        s.pos.unwrap_or(f64::NAN),
                        s.t,
                        s.true_rate,
                        s.bias,
                        s.trend,
                        s.noise,
                        s.spike,
                    ];
                    for (c, x) in cols.iter_mut().zip(v) {
                        c.push(x);
                    }
                }
            }
            Ok((cols, has_temp, has_pos))
        })
        .map_err(err)?;
    let [t, rate, temp, pos, tt, true_rate, b, trend, noise, spike] = cols;
    let rec = PyDict::new(py);
    rec.set_item("t", PyArray1::from_vec(py, t))?;
    rec.set_item("rate", PyArray1::from_vec(py, rate))?;
    if has_temp {
        rec.set_item("temp", PyArray1::from_vec(py, temp))?;
    }
    if has_pos {
        rec.set_item("pos", PyArray1::from_vec(py, pos))?;
    }
    let truth = PyDict::new(py);
    for (k, v) in [
        ("t", tt),
        ("true_rate", true_rate),
        ("bias", b),
        ("trend", trend),
        ("noise", noise),
        ("spike", spike),
    ] {
        truth.set_item(k, PyArray1::from_vec(py, v))?;
    }
    Ok((rec, truth))
}

/// The error budget of a north-finder (the paper's eq. 2): the dict of
/// ``fogkit budget --json``.
///
/// The heading error in degrees of each source through the method's
/// estimator (``contributions_deg``: ``bias``, ``scale_factor``,
/// ``latitude``, ``disturbance``, ``noise``; None where unbounded) and
/// their root-sum-square ``rss_deg``, at latitude ``lat`` and heading
/// ``heading`` (deg) for ``method`` "two" (0/180), "four" (0/90/180/270) or
/// "multi" (``positions`` equally spaced); the errors ``bias_error``
/// (deg/h), ``scale_error`` (ppm), ``lat_error`` (deg), ``disturbance``
/// (deg/h during one dwell). With ``noise`` (the FIT.json dict that
/// ``fit_noise`` returns, or a path to a FIT.json) and ``dwell`` (s), the
/// noise term at that dwell, ``sigma_vs_dwell`` (30 to 3600 s) and
/// ``best_dwell_s``. Keyword arguments and defaults are the CLI's flags.
///
/// Examples
/// --------
/// >>> import fogkit
/// >>> b = fogkit.budget(30.25, method="two", heading=45.0, scale_error=100.0)
/// >>> round(b["contributions_deg"]["scale_factor"], 5)
/// 0.00573
#[pyfunction]
#[pyo3(signature = (lat, *, heading=45.0, method="four", positions=8, bias_error=0.0,
    scale_error=0.0, lat_error=0.0, disturbance=0.0, noise=None, dwell=None))]
#[allow(clippy::too_many_arguments)]
fn budget(
    py: Python<'_>,
    lat: f64,
    heading: f64,
    method: &str,
    positions: usize,
    bias_error: f64,
    scale_error: f64,
    lat_error: f64,
    disturbance: f64,
    noise: Option<&Bound<'_, PyAny>>,
    dwell: Option<f64>,
) -> PyResult<PyObject> {
    let errors = fogkit::budget::Errors {
        bias_deg_h: bias_error,
        scale_ppm: scale_error,
        lat_deg: lat_error,
        disturbance_deg_h: disturbance,
    };
    let (setup, errors) = fogkit::report::budget_setup(
        method,
        positions,
        heading,
        lat,
        errors,
        noise.is_some(),
        dwell,
    )
    .map_err(err)?;
    // the FIT.json: a dict (through json.dumps) or a file
    let fit = match noise {
        None => None,
        Some(n) if n.is_instance_of::<PyDict>() => {
            let text: String = py.import("json")?.call_method1("dumps", (n,))?.extract()?;
            let v: Value = serde_json::from_str(&text)
                .map_err(|e| err(format!("<dict>: malformed FIT.json: {e}")))?;
            Some(("<dict>".to_string(), v))
        }
        Some(n) => {
            let path: std::path::PathBuf = n.extract()?;
            let shown = path.display().to_string();
            let text = std::fs::read_to_string(&path)
                .map_err(|e| err(format!("{shown}: cannot read FIT.json: {e}")))?;
            let v: Value = serde_json::from_str(&text).map_err(|e| {
                err(format!(
                    "{shown}: malformed FIT.json: line {}, column {}: {e}",
                    e.line(),
                    e.column()
                ))
            })?;
            Some((shown, v))
        }
    };
    let model = match &fit {
        Some((shown, v)) => Some(fogkit::report::noise_model_from_fit(v, shown).map_err(err)?),
        None => None,
    };
    let noise = match (&fit, model, dwell) {
        (Some((shown, _)), Some((model, notes)), Some(dwell_s)) => {
            Some(fogkit::report::BudgetNoise {
                source: shown,
                dwell_s,
                model,
                notes,
            })
        }
        _ => None,
    };
    let doc = fogkit::report::budget_json(&setup, &errors, noise).map_err(err)?;
    to_py(py, &doc)
}

/// The heading from multi-position or continuous-rotation measurements:
/// the dict of ``fogkit northfind --json``.
///
/// ``x`` are the rate samples, ``lat`` the site latitude (deg). The
/// turntable angles are either ``pos``, the angle of each sample in
/// degrees (NaN while turning; the simulator's ``pos`` column), or
/// ``positions``, the angles visited in order (a list, or "A,B,..."),
/// the dwells then found from the rate (which needs ``sample_rate``; the
/// first ``settle`` seconds after each turn are skipped). ``t`` are the
/// sample times in seconds (default: i / sample_rate). ``method`` is
/// "auto", "two", "four" or "multi"; the unit must be known (``unit``
/// "deg/s", "deg/h", "rad/s", or "lsb" with ``scale``). Keyword arguments
/// and defaults are the CLI's flags; the model and the keys (``heading_deg``,
/// ``sigma_deg``, ``bias``, ``earth_rate_h``, ``positions``, ...) are
/// described in ``fogkit northfind --help``.
///
/// Examples
/// --------
/// >>> import fogkit
/// >>> rec, _ = fogkit.simulate(preset="paper", heading=37.0, positions=[0, 90, 180, 270], dwell=60, turn=5)
/// >>> h = fogkit.northfind(rec["rate"], lat=30.25, pos=rec["pos"], t=rec["t"], scale=34000)
/// >>> bool(abs(h["heading_deg"] - 37.0) < 3 * h["sigma_deg"] + 0.5), h["method"]
/// (True, 'four')
#[pyfunction]
#[pyo3(signature = (x, *, lat, pos=None, positions=None, t=None, sample_rate=None,
    method="auto", settle=2.0, unit="lsb", scale=None))]
#[allow(clippy::too_many_arguments)]
fn northfind<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    lat: f64,
    pos: Option<&Bound<'py, PyAny>>,
    positions: Option<&Bound<'py, PyAny>>,
    t: Option<&Bound<'py, PyAny>>,
    sample_rate: Option<f64>,
    method: &str,
    settle: f64,
    unit: &str,
    scale: Option<f64>,
) -> PyResult<PyObject> {
    fogkit::report::north_lat(lat).map_err(err)?;
    let unit = rate_unit(unit, scale)?;
    let method: fogkit::north::Method =
        method.parse().map_err(|e| err(format!("--method: {e}")))?;
    let positions_text: Option<String> = match positions {
        None => None,
        Some(p) => Some(match p.extract::<String>() {
            Ok(s) => s,
            Err(_) => p
                .extract::<Vec<f64>>()?
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(","),
        }),
    };
    let (cfg, positions) = fogkit::report::north_setup(
        ARRAY_NAME,
        lat,
        unit,
        method,
        settle,
        positions_text.as_deref(),
    )
    .map_err(err)?;
    check_rate(sample_rate)?;
    let arr = series(py, x, "x")?;
    let view = arr.readonly();
    let xs = view.as_slice()?;
    check_finite(xs)?;
    if xs.is_empty() {
        return Err(err(format!("{ARRAY_NAME}: no samples")));
    }
    let pos_arr = pos.map(|p| series(py, p, "pos")).transpose()?;
    let pos_view = pos_arr.as_ref().map(|a| a.readonly());
    let pos_s = pos_view.as_ref().map(|v| v.as_slice()).transpose()?;
    if let Some(p) = pos_s {
        if p.len() != xs.len() {
            return Err(err(format!(
                "{ARRAY_NAME}: {} values of 'pos' for {} rate samples",
                p.len(),
                xs.len()
            )));
        }
    }
    let t_arr = t.map(|a| series(py, a, "t")).transpose()?;
    let t_view = t_arr.as_ref().map(|a| a.readonly());
    let t_s = t_view.as_ref().map(|v| v.as_slice()).transpose()?;
    if let Some(tt) = t_s {
        if tt.len() != xs.len() {
            return Err(err(format!(
                "{ARRAY_NAME}: {} times for {} rate samples",
                tt.len(),
                xs.len()
            )));
        }
    }
    let flip = unit.to_deg_h().is_some_and(|k| k < 0.0);
    let doc = py
        .allow_threads(|| -> Result<Value, String> {
            let flipped: Vec<f64>;
            let rate: &[f64] = if flip {
                flipped = xs.iter().map(|v| -v).collect();
                &flipped
            } else {
                xs
            };
            let own_t: Vec<f64>;
            let times: &[f64] = match (t_s, sample_rate) {
                (Some(tt), _) => tt,
                (None, Some(fs)) => {
                    own_t = (0..xs.len()).map(|i| i as f64 / fs).collect();
                    &own_t
                }
                (None, None) => {
                    own_t = (0..xs.len()).map(|i| i as f64).collect();
                    &own_t
                }
            };
            let (h, detected) = fogkit::report::north_heading(
                ARRAY_NAME,
                rate,
                times,
                pos_s,
                positions.as_deref(),
                sample_rate,
                &cfg,
                settle,
                flip,
            )?;
            Ok(fogkit::report::north_json(
                ARRAY_NAME,
                xs.len(),
                &unit.to_string(),
                cfg.deg_h_per_unit,
                cfg.lat_deg,
                &h,
                detected.as_deref(),
                times,
                Value::Null,
            ))
        })
        .map_err(err)?;
    to_py(py, &doc)
}

/// Whether `x` would be read in place (no copy) by the package's
/// functions: a one-dimensional, C-contiguous float64 array in native byte
/// order.
///
/// Examples
/// --------
/// >>> import numpy as np, fogkit
/// >>> fogkit.is_zero_copy(np.zeros(4)), fogkit.is_zero_copy(np.zeros(4, np.float32))
/// (True, False)
#[pyfunction]
fn is_zero_copy(x: &Bound<'_, PyAny>) -> bool {
    x.downcast::<PyArray1<f64>>()
        .is_ok_and(|a| a.is_c_contiguous())
}

/// fogkit: compensation and noise analysis of fiber-optic gyroscope output
/// on numpy arrays (the Rust library of the `fogkit` tool).
#[pymodule]
fn _fogkit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(compensate, m)?)?;
    m.add_function(wrap_pyfunction!(characterise, m)?)?;
    m.add_function(wrap_pyfunction!(allan, m)?)?;
    m.add_function(wrap_pyfunction!(fit_noise, m)?)?;
    m.add_function(wrap_pyfunction!(stats, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(budget, m)?)?;
    m.add_function(wrap_pyfunction!(northfind, m)?)?;
    m.add_function(wrap_pyfunction!(is_zero_copy, m)?)?;
    Ok(())
}
