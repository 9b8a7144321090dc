//! Qualitative factors: linguistic terms through membership functions, and ordinal panel
//! ratings summarised per item.
//!
//! A triangular membership `$(a, b, c)$` rises linearly from 0 at `$a$` to 1 at `$b$` and falls to
//! 0 at `$c$`; a trapezoid `$(a, b, c, d)$` is 1 on `$[b, c]$`. A linguistic variable is a set of
//! labelled terms over one universe (e.g. *sharpness* ∈ [0, 1] with *blurred*, *soft*, *sharp*);
//! a term a person gives becomes a network input as the centroid of its membership function,
//! and a crisp value becomes the vector of its membership degrees.

use imss_core::check;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A membership function.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Membership {
    /// Triangle `a ≤ b ≤ c`.
    Triangular(f64, f64, f64),
    /// Trapezoid `a ≤ b ≤ c ≤ d`.
    Trapezoidal(f64, f64, f64, f64),
}

impl Membership {
    /// Checks the breakpoints.
    ///
    /// # Errors
    /// Non-finite or unordered breakpoints.
    pub fn validate(&self) -> Result<()> {
        let v: Vec<f64> = match *self {
            Self::Triangular(a, b, c) => vec![a, b, c],
            Self::Trapezoidal(a, b, c, d) => vec![a, b, c, d],
        };
        check::all_finite("membership", v.iter())?;
        if v.windows(2).any(|w| w[0] > w[1]) {
            return Err(Error::Undefined {
                quantity: "membership",
                reason: format!("breakpoints {v:?} are not ordered"),
            });
        }
        Ok(())
    }

    /// The degree of membership of `x`, in `[0, 1]`.
    pub fn degree(&self, x: f64) -> f64 {
        let (a, b, c, d) = match *self {
            Self::Triangular(a, b, c) => (a, b, b, c),
            Self::Trapezoidal(a, b, c, d) => (a, b, c, d),
        };
        if x < a || x > d {
            0.0
        } else if x < b {
            (x - a) / (b - a)
        } else if x <= c {
            1.0
        } else {
            (d - x) / (d - c)
        }
    }

    /// The centroid `$\int x \mu(x)\,dx / \int \mu(x)\,dx$`.
    pub fn centroid(&self) -> f64 {
        match *self {
            Self::Triangular(a, b, c) => (a + b + c) / 3.0,
            Self::Trapezoidal(a, b, c, d) => {
                // Split into a rising triangle, a rectangle and a falling triangle.
                let parts = [
                    (0.5 * (b - a), (a + 2.0 * b) / 3.0),
                    (c - b, 0.5 * (b + c)),
                    (0.5 * (d - c), (2.0 * c + d) / 3.0),
                ];
                let area: f64 = parts.iter().map(|p| p.0).sum();
                if area == 0.0 { b } else { parts.iter().map(|p| p.0 * p.1).sum::<f64>() / area }
            }
        }
    }
}

/// A labelled term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Term {
    /// The word, e.g. `"soft"`.
    pub label: String,
    /// Its membership function.
    pub membership: Membership,
}

/// A linguistic variable: named terms over one universe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinguisticVariable {
    /// The variable's name.
    pub name: String,
    /// Its terms.
    pub terms: Vec<Term>,
}

impl LinguisticVariable {
    /// A variable from `(label, membership)` pairs.
    ///
    /// # Errors
    /// No terms; an invalid membership; a repeated label.
    pub fn new(name: &str, terms: &[(&str, Membership)]) -> Result<Self> {
        check::non_empty("terms", terms)?;
        for (i, (label, m)) in terms.iter().enumerate() {
            m.validate()?;
            if terms[..i].iter().any(|(l, _)| l == label) {
                return Err(Error::Undefined { quantity: "variable", reason: format!("term `{label}` appears twice") });
            }
        }
        Ok(Self {
            name: name.to_owned(),
            terms: terms.iter().map(|(l, m)| Term { label: (*l).to_owned(), membership: *m }).collect(),
        })
    }

    /// Three evenly spread triangular terms over `[lo, hi]` (low, medium, high, with the outer
    /// ones as shoulders).
    ///
    /// # Errors
    /// `lo ≥ hi`, non-finite bounds, or not exactly three labels.
    pub fn three(name: &str, labels: [&str; 3], lo: f64, hi: f64) -> Result<Self> {
        check::finite("lo", lo)?;
        check::finite("hi", hi)?;
        if lo >= hi {
            return Err(Error::Undefined { quantity: "variable", reason: format!("empty universe [{lo}, {hi}]") });
        }
        let mid = 0.5 * (lo + hi);
        Self::new(
            name,
            &[
                (labels[0], Membership::Trapezoidal(lo, lo, lo, mid)),
                (labels[1], Membership::Triangular(lo, mid, hi)),
                (labels[2], Membership::Trapezoidal(mid, hi, hi, hi)),
            ],
        )
    }

    /// The membership degrees of a crisp value in every term.
    pub fn fuzzify(&self, x: f64) -> Vec<f64> {
        self.terms.iter().map(|t| t.membership.degree(x)).collect()
    }

    /// The term with the highest membership of `x` (the first on ties).
    pub fn describe(&self, x: f64) -> &str {
        let d = self.fuzzify(x);
        let i = (0..d.len()).fold(0, |b, i| if d[i] > d[b] { i } else { b });
        &self.terms[i].label
    }

    /// The crisp value a term stands for: its centroid.
    ///
    /// # Errors
    /// An unknown label.
    pub fn centroid(&self, label: &str) -> Result<f64> {
        self.terms.iter().find(|t| t.label == label).map(|t| t.membership.centroid()).ok_or_else(|| Error::Undefined {
            quantity: "term",
            reason: format!("`{label}` is not a term of `{}`", self.name),
        })
    }
}

/// An ordinal rating scale, e.g. 1–5.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scale {
    /// Lowest rating.
    pub min: f64,
    /// Highest rating.
    pub max: f64,
}

/// A panel's ratings of one item, summarised.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PanelSummary {
    /// Mean rating (the panel's score of the item).
    pub mean: f64,
    /// Standard deviation across raters (`N − 1`).
    pub spread: f64,
    /// Number of raters.
    pub raters: usize,
}

impl PanelSummary {
    /// The standard uncertainty of the mean, spread / √N.
    pub fn uncertainty(&self) -> f64 {
        self.spread / (self.raters as f64).sqrt()
    }
}

impl Scale {
    /// Summarises `ratings` of one item.
    ///
    /// # Errors
    /// No ratings; a non-finite rating; a rating outside the scale.
    pub fn summarise(&self, ratings: &[f64]) -> Result<PanelSummary> {
        check::non_empty("ratings", ratings)?;
        check::all_finite("ratings", ratings.iter())?;
        if let Some(&value) = ratings.iter().find(|&&r| r < self.min || r > self.max) {
            return Err(Error::RatingOutOfScale { value, min: self.min, max: self.max });
        }
        let n = ratings.len() as f64;
        let mean = ratings.iter().sum::<f64>() / n;
        let spread = if ratings.len() > 1 {
            (ratings.iter().map(|r| (r - mean) * (r - mean)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        Ok(PanelSummary { mean, spread, raters: ratings.len() })
    }
}
