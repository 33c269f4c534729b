//! The reading flags of `CLI.md` ("Reading a recording") as a user gives
//! them, checked and turned into [`ReadOptions`] with the flag named in
//! each message: shared by the `fogkit` tool and the Python package, so
//! that both accept and refuse the same options with the same words.

use super::{parse_delimiter, ColumnSel, Format, Missing, ReadOptions, TimeColumn, TimeUnit};
use crate::units::RateUnit;

/// The reading flags, unparsed where the CLI takes text.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadFlags {
    /// The input path as text (`-` for standard input): picks the format
    /// by extension and names the input in messages.
    pub path: String,
    /// `--format`.
    pub format: Option<Format>,
    /// `--delimiter`: one character or `tab`.
    pub delimiter: Option<String>,
    /// `--decimal-comma`.
    pub decimal_comma: bool,
    /// `--column`.
    pub column: Option<ColumnSel>,
    /// `--time-column`: a name, a 1-based index or `none`.
    pub time_column: Option<String>,
    /// `--time-unit`: `s`, `ms`, `us` or `ns`.
    pub time_unit: Option<String>,
    /// `--sample-rate`, Hz.
    pub sample_rate: Option<f64>,
    /// `--missing`.
    pub missing: Option<Missing>,
    /// `--frame`: serial frames (a decoder name or a spec path) instead of
    /// a recording's text or binary samples.
    pub frame: Option<String>,
}

impl ReadFlags {
    /// The reader options these flags give (with the CLI's
    /// [`RATE_TOLERANCE`](super::RATE_TOLERANCE)), or the one-line error
    /// naming the flag at fault.
    ///
    /// # Examples
    /// ```
    /// use fogkit::io::ReadFlags;
    /// let f = ReadFlags { path: "rec.f64".into(), decimal_comma: true, ..ReadFlags::default() };
    /// assert!(f.read_options().unwrap_err().starts_with("--decimal-comma is for text input"));
    /// ```
    pub fn read_options(&self) -> Result<ReadOptions, String> {
        if let Some(r) = self.sample_rate {
            if !(r.is_finite() && r > 0.0) {
                return Err(format!(
                    "--sample-rate: expected a positive number of Hz, found {r}"
                ));
            }
        }
        let time_column = match self.time_column.as_deref() {
            None => TimeColumn::Auto,
            Some("none") => TimeColumn::Off,
            Some(s) => TimeColumn::Column(s.parse::<ColumnSel>().map_err(|e| {
                format!("--time-column: expected a column name, a 1-based index or none: {e}")
            })?),
        };
        let delimiter = self
            .delimiter
            .as_deref()
            .map(parse_delimiter)
            .transpose()
            .map_err(|e| format!("--delimiter: {e}"))?;
        let time_unit = self
            .time_unit
            .as_deref()
            .map(str::parse::<TimeUnit>)
            .transpose()
            .map_err(|e| format!("--time-unit: {e}"))?;
        if let Some(frame) = &self.frame {
            for (given, flag) in [
                (self.format.is_some(), "--format"),
                (delimiter.is_some(), "--delimiter"),
                (self.decimal_comma, "--decimal-comma"),
                (self.time_unit.is_some(), "--time-unit"),
                (
                    !matches!(time_column, TimeColumn::Auto | TimeColumn::Off),
                    "--time-column",
                ),
            ] {
                if given {
                    return Err(format!(
                        "{flag} cannot be used with --frame {}: serial frames are decoded from \
                         raw bytes and carry no time (give one of --frame and {flag})",
                        super::escape_input(frame)
                    ));
                }
            }
            return Ok(ReadOptions {
                column: self.column.clone(),
                time_column: TimeColumn::Off,
                sample_rate_hz: self.sample_rate,
                missing: self.missing.unwrap_or(Missing::Error),
                ..ReadOptions::default()
            });
        }
        let format = self.format.unwrap_or_else(|| Format::from_path(&self.path));
        if let Format::Binary(b) = format {
            for (given, flag) in [
                (delimiter.is_some(), "--delimiter"),
                (self.decimal_comma, "--decimal-comma"),
                (self.time_unit.is_some(), "--time-unit"),
            ] {
                if given {
                    return Err(format!(
                        "{flag} is for text input, but {} is read as {b} binary \
                         (give --format csv|tsv if it is text)",
                        self.path
                    ));
                }
            }
        }
        if self.decimal_comma {
            let comma = match delimiter {
                Some(d) => d == b',',
                None => format == Format::Csv,
            };
            if comma {
                return Err(
                    "--decimal-comma needs a delimiter other than ',': give --delimiter ';' \
                     (as a European Excel writes CSV), or --format tsv for whitespace-separated text"
                        .to_string(),
                );
            }
        }
        Ok(ReadOptions {
            delimiter,
            decimal_comma: self.decimal_comma,
            time_unit: time_unit.unwrap_or_default(),
            format: self.format,
            column: self.column.clone(),
            time_column,
            sample_rate_hz: self.sample_rate,
            rate_tolerance: Some(super::RATE_TOLERANCE),
            missing: self.missing.unwrap_or(Missing::Error),
            ..ReadOptions::default()
        })
    }
}

/// The rate unit of `--unit` with `--scale` (the scale factor D for LSB
/// input; ignored for physical units), or the one-line error for a scale
/// that is zero or not finite.
///
/// # Examples
/// ```
/// use fogkit::io::rate_unit;
/// use fogkit::units::RateUnit;
/// let u = rate_unit(RateUnit::Lsb { scale_lsb_per_deg_s: None }, Some(34000.0)).unwrap();
/// assert_eq!(u, RateUnit::Lsb { scale_lsb_per_deg_s: Some(34000.0) });
/// assert!(rate_unit(u, Some(0.0)).is_err());
/// ```
pub fn rate_unit(unit: RateUnit, scale: Option<f64>) -> Result<RateUnit, String> {
    if let Some(d) = scale {
        if !(d.is_finite() && d != 0.0) {
            return Err(format!(
                "--scale: expected a non-zero LSB per deg/s, found {d}"
            ));
        }
    }
    Ok(match unit {
        RateUnit::Lsb { .. } => RateUnit::Lsb {
            scale_lsb_per_deg_s: scale,
        },
        u => u,
    })
}
