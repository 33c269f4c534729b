//! The IEEE-952 noise terms of an Allan curve, as FIT.json and as lines
//! for the plot (a thin adapter over `fogkit::allan::fit`).

use fogkit::allan::fit::{NoiseTerms, TermKind};
use serde_json::Value;

/// The fitted terms: the FIT.json object and the fit itself (for the plot).
pub struct FitOut {
    /// FIT.json content (noise-term keys, bounds, `unsupported`, `fit_method`).
    pub json: Value,
    /// The fit, in input units; None when it could not be made.
    pub terms: Option<NoiseTerms>,
    /// Every warning about the record and the fit (FIT.json `warnings`),
    /// set by the command.
    pub warnings: Vec<String>,
}

/// FIT.json's noise-term part of a fit (or of why none could be made);
/// the values are in gyro units when `to_deg_h` is known, else in input
/// units (keys then end in `_input_units`).
pub fn fit(fitted: Result<NoiseTerms, String>, to_deg_h: Option<f64>) -> FitOut {
    FitOut {
        json: fogkit::report::fit_terms_json(&fitted, to_deg_h),
        terms: fitted.ok(),
        warnings: Vec::new(),
    }
}

impl FitOut {
    /// σ(τ) of each supported term at `taus`, in the curve's (input) units,
    /// from the library's model (IEEE 952 Annex C), and the whole fitted
    /// model when there is more than one term.
    pub fn term_lines(&self, taus: &[f64]) -> Vec<(String, Vec<f64>)> {
        let Some(t) = &self.terms else {
            return Vec::new();
        };
        let mut out: Vec<(String, Vec<f64>)> = TermKind::ALL
            .iter()
            .zip(&t.coefficients)
            .filter(|(k, _)| t.term(**k).value().is_some())
            .map(|(k, c)| {
                let line = taus.iter().map(|&tau| (c * k.basis(tau)).sqrt()).collect();
                (format!("{} (slope {})", k.name(), k.slope()), line)
            })
            .collect();
        if out.len() > 1 {
            out.push((
                "fitted model".to_string(),
                taus.iter().map(|&tau| t.model_dev(tau)).collect(),
            ));
        }
        out
    }
}
