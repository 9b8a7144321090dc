//! The baseline: ridge linear regression on standardised inputs,
//! `$\hat\beta = (X^\top X + \alpha I)^{-1} X^\top y$` (the intercept is not penalised).

use imss_core::check;
use imss_core::nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::train::{Scaler, check_set};

/// Ridge regression settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ridge {
    /// The penalty `$\alpha \ge 0$`.
    pub alpha: f64,
}

/// A fitted linear model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearModel {
    /// Input standardisation.
    pub inputs: Scaler,
    /// Coefficients on the standardised inputs.
    pub coefficients: Vec<f64>,
    /// Intercept.
    pub intercept: f64,
}

impl Ridge {
    /// Fits to the rows of `x` and `y`.
    ///
    /// # Errors
    /// A negative penalty; shapes that disagree; fewer than two samples; non-finite values; a
    /// singular system (collinear inputs with `α = 0`).
    pub fn fit(&self, x: &DMatrix<f64>, y: &DVector<f64>) -> Result<LinearModel> {
        check::non_negative("alpha", self.alpha)?;
        check_set(x, y)?;
        let inputs = Scaler::fit(x);
        let xs = inputs.apply(x);
        let ym = y.mean();
        let yc = y.map(|v| v - ym);
        let mut a = xs.tr_mul(&xs);
        for i in 0..a.nrows() {
            a[(i, i)] += self.alpha.max(1e-12);
        }
        let beta = a
            .cholesky()
            .ok_or_else(|| Error::Undefined {
                quantity: "ridge solution",
                reason: "the normal equations are singular".into(),
            })?
            .solve(&xs.tr_mul(&yc));
        Ok(LinearModel { inputs, coefficients: beta.as_slice().to_vec(), intercept: ym })
    }
}

impl LinearModel {
    /// Predictions for the rows of `x`.
    ///
    /// # Errors
    /// A wrong column count; non-finite inputs.
    pub fn predict(&self, x: &DMatrix<f64>) -> Result<DVector<f64>> {
        if x.ncols() != self.coefficients.len() {
            return Err(Error::Shape { field: "inputs", expected: self.coefficients.len(), found: x.ncols() });
        }
        check::all_finite("inputs", x.iter())?;
        Ok(self.inputs.apply(x) * DVector::from_column_slice(&self.coefficients)
            + DVector::from_element(x.nrows(), self.intercept))
    }
}
