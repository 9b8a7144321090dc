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
    /// `measured > bound`: a strict "must beat", which a tie fails.
    Above(f64),
    /// `measured < bound`: a strict "must stay below", which a tie fails.
    Below(f64),
}

impl Check {
    fn name(&self) -> &'static str {
        match self {
            Self::Absolute { .. } => "absolute",
            Self::Relative { .. } => "relative",
            Self::AtLeast(_) => "at_least",
            Self::AtMost(_) => "at_most",
            Self::Above(_) => "above",
            Self::Below(_) => "below",
        }
    }

    fn reference(&self) -> f64 {
        match *self {
            Self::Absolute { reference, .. } | Self::Relative { reference, .. } => reference,
            Self::AtLeast(b) | Self::AtMost(b) | Self::Above(b) | Self::Below(b) => b,
        }
    }

    fn tolerance(&self) -> f64 {
        match *self {
            Self::Absolute { tolerance, .. } | Self::Relative { tolerance, .. } => tolerance,
            Self::AtLeast(_) | Self::AtMost(_) | Self::Above(_) | Self::Below(_) => 0.0,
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
                Self::Above(b) => measured > b,
                Self::Below(b) => measured < b,
            }
    }

    fn describe(&self) -> String {
        match *self {
            Self::Absolute { reference, tolerance } => format!("{} ± {}", fmt(reference), fmt(tolerance)),
            Self::Relative { reference, tolerance } => format!("{} ± {}%", fmt(reference), fmt(100.0 * tolerance)),
            Self::AtLeast(b) => format!("≥ {}", fmt(b)),
            Self::AtMost(b) => format!("≤ {}", fmt(b)),
            Self::Above(b) => format!("> {}", fmt(b)),
            Self::Below(b) => format!("< {}", fmt(b)),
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

/// A claim's negative control: the same measurement on a deliberately broken model, input or
/// implementation (one a real bug could produce), judged by the same check. It must fail:
/// a claim whose control passes cannot fail, and is itself a failed claim.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Control {
    /// What was broken.
    pub broken: String,
    /// The value the broken run measured.
    pub measured: f64,
    /// Whether the broken run passed the claim's check (it must not).
    pub pass: bool,
}

/// One reproduced claim, as it appears in `report.json`.
///
/// Its verdict needs three things: the measured value passes the check ([`Claim::holds`]),
/// a [`Control`] was run ([`Claim::control`]) and failed that same check, and a sampling
/// claim ([`Claim::samples`]) drew at least one sample.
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
    /// Whether the measured value passes the check (the verdict also needs a failed control).
    pub holds: bool,
    /// The verdict.
    pub pass: bool,
    /// The check kind, the source of the reference, the control (`details.control`) and
    /// supporting figures.
    pub details: Value,
    #[serde(skip)]
    check: Check,
    #[serde(skip)]
    control: Option<Control>,
    #[serde(skip)]
    samples: Option<usize>,
}

impl Claim {
    /// A claim judged by `check` on `measured`. `source` says where the reference comes from.
    /// It fails until its control is added with [`Claim::control`].
    pub fn new(id: &str, paper: &str, statement: &str, source: &str, check: Check, measured: f64) -> Self {
        let mut claim = Self {
            id: id.to_owned(),
            paper: paper.to_owned(),
            statement: statement.to_owned(),
            reference: check.reference(),
            measured,
            tolerance: check.tolerance(),
            holds: false,
            pass: false,
            details: json!({ "check": check.name(), "criterion": check.describe(), "reference_source": source }),
            check,
            control: None,
            samples: None,
        };
        claim.judge();
        claim
    }

    /// Adds supporting figures under `details`.
    #[must_use]
    pub fn with(mut self, key: &str, value: Value) -> Self {
        if let Value::Object(map) = &mut self.details {
            map.insert(key.to_owned(), value);
        }
        self
    }

    /// The negative control: `measured` is what the same measurement gave on the model
    /// broken as `broken` says. It is judged by this claim's check and must fail it.
    #[must_use]
    pub fn control(mut self, broken: &str, measured: f64) -> Self {
        let control = Control { broken: broken.to_owned(), measured, pass: self.check.passes(measured) };
        let details = json!(control);
        self.control = Some(control);
        self.judge();
        self.with("control", details)
    }

    /// Records a Monte Carlo or sampling claim's sample count; a claim of zero samples fails.
    #[must_use]
    pub fn samples(mut self, n: usize) -> Self {
        self.samples = Some(n);
        self.judge();
        self.with("samples", json!(n))
    }

    /// The control, once added.
    pub fn the_control(&self) -> Option<&Control> {
        self.control.as_ref()
    }

    /// Why the claim fails, when it does.
    pub fn failure(&self) -> Option<&'static str> {
        if self.samples == Some(0) {
            Some("no samples")
        } else if !self.holds {
            Some("the measured value fails the check")
        } else {
            match &self.control {
                None => Some("no negative control"),
                Some(c) if c.pass => Some("cannot fail: its control passes"),
                Some(_) => None,
            }
        }
    }

    fn judge(&mut self) {
        self.holds = self.check.passes(self.measured) && self.samples != Some(0);
        self.pass = self.holds && self.control.as_ref().is_some_and(|c| !c.pass);
        let failure = self.failure();
        if let Value::Object(map) = &mut self.details {
            match failure {
                Some(why) => map.insert("failure".to_owned(), json!(why)),
                None => map.remove("failure"),
            };
        }
    }

    /// The criterion in words, for the table.
    pub fn criterion(&self) -> &str {
        self.details.get("criterion").and_then(Value::as_str).unwrap_or("")
    }
}

/// The larger of `a` and `b`, NaN when either is: a fold of a run's worst value that a NaN
/// anywhere fails (`f64::max` would drop it).
pub fn worst(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) }
}

/// The smaller of `a` and `b`, NaN when either is (see [`worst`]).
pub fn least(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.min(b) }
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
        assert!(Check::Above(1.0).passes(1.0 + 1e-12) && !Check::Above(1.0).passes(1.0));
        assert!(Check::Below(1.0).passes(0.5) && !Check::Below(1.0).passes(1.0));
    }

    #[test]
    fn a_claim_needs_a_control_that_fails() {
        let c = || Claim::new("a.b", "I", "s", "r", Check::AtMost(1.0), 0.5);
        assert!(c().holds && !c().pass, "no control: fails");
        assert_eq!(c().failure(), Some("no negative control"));
        assert!(c().control("broken", 2.0).pass, "a control that fails: passes");
        let cannot = c().control("broken", 0.9);
        assert!(!cannot.pass && cannot.failure() == Some("cannot fail: its control passes"));
        assert_eq!(cannot.details["control"]["pass"], json!(true));
        assert!(!c().control("broken", 2.0).samples(0).pass, "zero samples fail");
        let nan = Claim::new("a.b", "I", "s", "r", Check::AtMost(1.0), f64::NAN).control("broken", 2.0);
        assert!(!nan.pass);
    }

    #[test]
    fn folds_keep_nan() {
        assert!(worst(1.0, f64::NAN).is_nan() && worst(f64::NAN, 1.0).is_nan());
        assert!(least(1.0, f64::NAN).is_nan());
        assert_eq!([1.0, 3.0, 2.0].into_iter().fold(0.0, worst), 3.0);
    }
}
