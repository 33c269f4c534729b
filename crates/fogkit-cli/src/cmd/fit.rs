//! The IEEE-952 noise terms of an Allan curve, as FIT.json and as lines
//! for the plot (a thin adapter over `fogkit::allan::fit`).

use super::finite;
use fogkit::allan::fit::{NoiseTerms, Term, TermKind};
use serde_json::{json, Map, Value};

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
    let mut obj = Map::new();
    let mut unsupported = Map::new();
    let key_and_factor = |k: TermKind| match to_deg_h {
        Some(d) => (k.key().to_string(), k.to_gyro_units(d)),
        None => (format!("{}_input_units", k.key()), 1.0),
    };
    match &fitted {
        Err(e) => {
            for k in TermKind::ALL {
                let (key, _) = key_and_factor(k);
                for suffix in ["", "_lo", "_hi"] {
                    obj.insert(format!("{key}{suffix}"), Value::Null);
                }
                unsupported.insert(key, json!(format!("no fit: {e}")));
            }
        }
        Ok(t) => {
            for k in TermKind::ALL {
                let (key, f) = key_and_factor(k);
                match t.term(k) {
                    Term::Supported {
                        value,
                        lo,
                        hi,
                        dominant_taus_s,
                    } => {
                        obj.insert(key.clone(), json!(value * f));
                        obj.insert(format!("{key}_lo"), json!(lo * f));
                        let hi = if hi.is_finite() {
                            json!(hi * f)
                        } else {
                            Value::Null
                        };
                        obj.insert(format!("{key}_hi"), hi);
                        obj.insert(format!("{key}_dominant_taus_s"), json!(dominant_taus_s));
                    }
                    Term::Unsupported { reason } => {
                        obj.insert(key.clone(), Value::Null);
                        obj.insert(format!("{key}_lo"), Value::Null);
                        obj.insert(format!("{key}_hi"), Value::Null);
                        unsupported.insert(key, json!(reason));
                    }
                }
            }
            let factor = fogkit::allan::fit::bias_instability_factor();
            obj.insert("bias_instability_factor".into(), json!(factor));
            obj.insert("fit_method".into(), json!(t.fit_method));
            let goodness = match &t.goodness {
                Some(g) => json!({
                    "reduced_chi2": finite(g.reduced_chi2),
                    "worst_ratio": finite(g.worst_ratio),
                    "worst_ratio_tau_s": g.worst_ratio_tau_s,
                    "tau_min_s": g.tau_min_s,
                    "tau_max_s": g.tau_max_s,
                    "points": g.points,
                    "excluded_short": g.excluded_short,
                    "missed": g.missed,
                    "tolerance": fogkit::allan::fit::MODEL_TOLERANCE,
                }),
                None => Value::Null,
            };
            obj.insert("fit_goodness".into(), goodness);
        }
    }
    obj.insert("unsupported".into(), Value::Object(unsupported));
    FitOut {
        json: Value::Object(obj),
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
