//! One validation claim and how its measured value is judged.

use serde::Serialize;
use serde_json::{Value, json};

/// How a measured value is compared with its reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Check {
    /// `|measured - reference| <= tolerance`.
    Absolute {
        /// The reference value.
        reference: f64,
        /// The admissible absolute difference.
        tolerance: f64,
    },
    /// `|measured - reference| <= tolerance * |reference|`.
    Relative {
        /// The reference value.
        reference: f64,
        /// The admissible relative difference.
        tolerance: f64,
    },
    /// `measured >= bound`.
    AtLeast(f64),
    /// `measured <= bound`.
    AtMost(f64),
}

impl Check {
    fn name(&self) -> &'static str {
        match self {
            Self::Absolute { .. } => "absolute",
            Self::Relative { .. } => "relative",
            Self::AtLeast(_) => "at_least",
            Self::AtMost(_) => "at_most",
        }
    }

    fn reference(&self) -> f64 {
        match *self {
            Self::Absolute { reference, .. } | Self::Relative { reference, .. } => reference,
            Self::AtLeast(b) | Self::AtMost(b) => b,
        }
    }

    fn tolerance(&self) -> f64 {
        match *self {
            Self::Absolute { tolerance, .. } | Self::Relative { tolerance, .. } => tolerance,
            Self::AtLeast(_) | Self::AtMost(_) => 0.0,
        }
    }

    /// Whether `measured` passes; a non-finite value never does.
    pub fn passes(&self, measured: f64) -> bool {
        measured.is_finite()
            && match *self {
                Self::Absolute { reference, tolerance } => (measured - reference).abs() <= tolerance,
                Self::Relative { reference, tolerance } => (measured - reference).abs() <= tolerance * reference.abs(),
                Self::AtLeast(b) => measured >= b,
                Self::AtMost(b) => measured <= b,
            }
    }

    fn describe(&self) -> String {
        match *self {
            Self::Absolute { reference, tolerance } => format!("{} ± {}", fmt(reference), fmt(tolerance)),
            Self::Relative { reference, tolerance } => format!("{} ± {}%", fmt(reference), fmt(100.0 * tolerance)),
            Self::AtLeast(b) => format!("≥ {}", fmt(b)),
            Self::AtMost(b) => format!("≤ {}", fmt(b)),
        }
    }
}

/// A number for the table: plain for ordinary magnitudes, scientific otherwise.
pub(crate) fn fmt(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&x.abs()) {
        format!("{:.4}", x).trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        format!("{x:.3e}")
    }
}

/// One reproduced claim, as it appears in `report.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Claim {
    /// Stable identifier, e.g. `stereo.parallel.spacing`.
    pub id: String,
    /// The paper it comes from (e.g. `I`) or `closed form`.
    pub paper: String,
    /// What is asserted.
    pub statement: String,
    /// The reference value (or bound).
    pub reference: f64,
    /// The value measured here.
    pub measured: f64,
    /// The tolerance (zero for a bound).
    pub tolerance: f64,
    /// The verdict.
    pub pass: bool,
    /// The check kind, the source of the reference, and supporting figures.
    pub details: Value,
}

impl Claim {
    /// A claim judged by `check` on `measured`. `source` says where the reference comes from.
    pub fn new(id: &str, paper: &str, statement: &str, source: &str, check: Check, measured: f64) -> Self {
        Self {
            id: id.to_owned(),
            paper: paper.to_owned(),
            statement: statement.to_owned(),
            reference: check.reference(),
            measured,
            tolerance: check.tolerance(),
            pass: check.passes(measured),
            details: json!({ "check": check.name(), "criterion": check.describe(), "reference_source": source }),
        }
    }

    /// Adds supporting figures under `details`.
    #[must_use]
    pub fn with(mut self, key: &str, value: Value) -> Self {
        if let Value::Object(map) = &mut self.details {
            map.insert(key.to_owned(), value);
        }
        self
    }

    /// The criterion in words, for the table.
    pub fn criterion(&self) -> &str {
        self.details.get("criterion").and_then(Value::as_str).unwrap_or("")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_judge_as_stated() {
        assert!(Check::Absolute { reference: 1.0, tolerance: 0.1 }.passes(1.05));
        assert!(!Check::Absolute { reference: 1.0, tolerance: 0.1 }.passes(1.2));
        assert!(Check::Relative { reference: -2.0, tolerance: 0.05 }.passes(-2.09));
        assert!(!Check::Relative { reference: -2.0, tolerance: 0.05 }.passes(-2.2));
        assert!(Check::AtLeast(1.8).passes(1.8) && !Check::AtLeast(1.8).passes(1.79));
        assert!(Check::AtMost(0.0).passes(0.0) && !Check::AtMost(0.0).passes(1e-300));
        assert!(!Check::AtMost(1.0).passes(f64::NAN));
    }
}
