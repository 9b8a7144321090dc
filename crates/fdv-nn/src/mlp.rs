//! The multilayer perceptron: `$a_0 = x$`, `$a_l = \phi(W_l a_{l-1} + b_l)$` for the hidden layers
//! and a linear output `$f(x) = W_L a_{L-1} + b_L$`; its parameters flattened into one vector
//! `$\theta$` (per layer `$W_l$` row-major, then `$b_l$`) so that training sees a least-squares
//! problem in `$\theta$`. The Jacobian `$\partial f(x_i)/\partial\theta$` comes from
//! back-propagating a unit output gradient.

use imss_core::nalgebra::{DMatrix, DVector};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// A hidden-layer activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Activation {
    /// `$\tanh z$`, the classic choice for small regressors.
    #[default]
    Tanh,
    /// `$1/(1 + e^{-z})$`.
    Logistic,
    /// `$\max(0, z)$`.
    Relu,
    /// `$z$` (a linear network).
    Identity,
}

impl Activation {
    /// `$\phi(z)$`.
    pub fn apply(&self, z: f64) -> f64 {
        match self {
            Self::Tanh => z.tanh(),
            Self::Logistic => 1.0 / (1.0 + (-z).exp()),
            Self::Relu => z.max(0.0),
            Self::Identity => z,
        }
    }

    /// `$\phi'(z)$` from `$a = \phi(z)$` and `$z$`.
    fn derivative(&self, z: f64, a: f64) -> f64 {
        match self {
            Self::Tanh => 1.0 - a * a,
            Self::Logistic => a * (1.0 - a),
            Self::Relu => f64::from(u8::from(z > 0.0)),
            Self::Identity => 1.0,
        }
    }
}

/// The shape of a network: layer sizes `[inputs, hidden…, 1]` and the hidden activation.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Architecture {
    /// Layer sizes, inputs first, the single output last.
    pub sizes: Vec<usize>,
    /// The hidden layers' activation.
    pub activation: Activation,
}

impl Architecture {
    /// The number of parameters.
    pub fn parameters(&self) -> usize {
        self.sizes.windows(2).map(|w| w[1] * (w[0] + 1)).sum()
    }

    /// Which parameters are weights (decayed) rather than biases.
    pub fn weight_mask(&self) -> Vec<bool> {
        self.sizes
            .windows(2)
            .flat_map(|w| std::iter::repeat_n(true, w[0] * w[1]).chain(std::iter::repeat_n(false, w[1])))
            .collect()
    }

    /// Glorot-uniform weights and zero biases.
    pub fn initialise<R: Rng + ?Sized>(&self, rng: &mut R) -> DVector<f64> {
        let mut theta = Vec::with_capacity(self.parameters());
        for w in self.sizes.windows(2) {
            let limit = (6.0 / (w[0] + w[1]) as f64).sqrt();
            theta.extend((0..w[0] * w[1]).map(|_| rng.random_range(-limit..limit)));
            theta.extend(std::iter::repeat_n(0.0, w[1]));
        }
        DVector::from_vec(theta)
    }

    /// The layers' `(W, b)` views into `theta`: offsets and shapes.
    fn layers(&self) -> Vec<(usize, usize, usize)> {
        let mut at = 0;
        self.sizes
            .windows(2)
            .map(|w| {
                let l = (at, w[1], w[0]);
                at += w[1] * (w[0] + 1);
                l
            })
            .collect()
    }

    /// The outputs for the rows of `x` (samples × inputs).
    pub fn forward(&self, theta: &DVector<f64>, x: &DMatrix<f64>) -> DVector<f64> {
        let (acts, _) = self.activations(theta, x);
        output(&acts, x.nrows())
    }

    /// Per layer the activations `a_l` (samples × units) and pre-activations `z_l`.
    fn activations(&self, theta: &DVector<f64>, x: &DMatrix<f64>) -> (Vec<DMatrix<f64>>, Vec<DMatrix<f64>>) {
        let layers = self.layers();
        let mut acts = vec![x.clone()];
        let mut zs = Vec::with_capacity(layers.len());
        for (l, &(at, out, inp)) in layers.iter().enumerate() {
            let w = DMatrix::from_row_slice(out, inp, &theta.as_slice()[at..at + out * inp]);
            let b = &theta.as_slice()[at + out * inp..at + out * (inp + 1)];
            let mut z = &acts[l] * w.transpose();
            for mut row in z.row_iter_mut() {
                for (v, bj) in row.iter_mut().zip(b) {
                    *v += bj;
                }
            }
            let a = if l + 1 == layers.len() { z.clone() } else { z.map(|v| self.activation.apply(v)) };
            zs.push(z);
            acts.push(a);
        }
        (acts, zs)
    }

    /// The error signal of layer `l − 1` from layer `l`'s (`(at, out, inp)` its place in
    /// `theta`, `(z, a)` the pre-activations and activations of layer `l − 1`'s units):
    /// `$\delta_{l-1} = (\delta_l W_l) \odot \phi'(z_{l-1})$`, samples × units.
    fn back(
        &self,
        theta: &DVector<f64>,
        (at, out, inp): (usize, usize, usize),
        delta: &DMatrix<f64>,
        (z, a): (&DMatrix<f64>, &DMatrix<f64>),
    ) -> DMatrix<f64> {
        let w = DMatrix::from_row_slice(out, inp, &theta.as_slice()[at..at + out * inp]);
        let mut next = delta * w;
        next.zip_zip_apply(z, a, |v, z, a| *v *= self.activation.derivative(z, a));
        next
    }

    /// The outputs and the gradient `$\sum_i e_i\, \partial f(x_i)/\partial\theta$` of
    /// `$\tfrac12 \sum_i e_i^2$` for the residuals `e(f)` of the outputs (`$J^\top e$`
    /// without forming `$J$`: back-propagation of `e`, `$O(N W)$`).
    pub fn gradient(
        &self,
        theta: &DVector<f64>,
        x: &DMatrix<f64>,
        e: impl Fn(&DVector<f64>) -> DVector<f64>,
    ) -> (DVector<f64>, DVector<f64>) {
        let layers = self.layers();
        let (acts, zs) = self.activations(theta, x);
        let n = x.nrows();
        let f = output(&acts, n);
        let r = e(&f);
        let mut g = DVector::zeros(self.parameters());
        let mut delta = DMatrix::from_column_slice(n, 1, r.as_slice());
        for l in (0..layers.len()).rev() {
            let (at, out, inp) = layers[l];
            // ∂/∂W_l = δ_lᵀ a_{l−1} (row-major in θ), ∂/∂b_l = δ_lᵀ 1.
            let gw = delta.tr_mul(&acts[l]);
            for o in 0..out {
                for j in 0..inp {
                    g[at + o * inp + j] = gw[(o, j)];
                }
                g[at + out * inp + o] = delta.column(o).sum();
            }
            if l > 0 {
                delta = self.back(theta, (at, out, inp), &delta, (&zs[l - 1], &acts[l]));
            }
        }
        (f, g)
    }

    /// The outputs and the Jacobian `$\partial f(x_i)/\partial\theta$` (samples × parameters).
    pub fn jacobian(&self, theta: &DVector<f64>, x: &DMatrix<f64>) -> (DVector<f64>, DMatrix<f64>) {
        let mut jac = DMatrix::zeros(x.nrows(), self.parameters());
        let f = self.jacobian_into(theta, x, &mut jac);
        (f, jac)
    }

    /// [`Architecture::jacobian`] into `jac` (resized to samples × parameters if it is not),
    /// returning the outputs: a training loop keeps one buffer.
    pub fn jacobian_into(&self, theta: &DVector<f64>, x: &DMatrix<f64>, jac: &mut DMatrix<f64>) -> DVector<f64> {
        let layers = self.layers();
        let (acts, zs) = self.activations(theta, x);
        let n = x.nrows();
        if jac.shape() != (n, self.parameters()) {
            *jac = DMatrix::zeros(n, self.parameters());
        }
        // δ_L = 1 for every sample (linear single output).
        let mut delta = DMatrix::from_element(n, 1, 1.0);
        for l in (0..layers.len()).rev() {
            let (at, out, inp) = layers[l];
            let prev = &acts[l];
            // Column by column: each column of the Jacobian is a sample-wise product of two
            // columns (contiguous in memory), where row by row would stride by the sample count.
            for o in 0..out {
                let d = delta.column(o);
                for j in 0..inp {
                    let mut column = jac.column_mut(at + o * inp + j);
                    column.zip_zip_apply(&prev.column(j), &d, |v, p, d| *v = p * d);
                }
                jac.column_mut(at + out * inp + o).copy_from(&d);
            }
            if l > 0 {
                delta = self.back(theta, (at, out, inp), &delta, (&zs[l - 1], &acts[l]));
            }
        }
        output(&acts, n)
    }
}

/// The network's outputs: the last layer's single column (zeros for `n` samples without one).
fn output(acts: &[DMatrix<f64>], n: usize) -> DVector<f64> {
    acts.last().map(|a| a.column(0).into_owned()).unwrap_or_else(|| DVector::zeros(n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_gradient_is_the_jacobians_transpose_times_the_residuals() {
        let arch = Architecture { sizes: vec![3, 5, 2, 1], activation: Activation::Tanh };
        let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(4);
        let theta = arch.initialise(&mut rng).map(|v| v + 0.05);
        let x = DMatrix::from_fn(7, 3, |i, j| ((i * 5 + j) as f64 * 0.29).cos());
        let y = DVector::from_fn(7, |i, _| (i as f64 * 0.7).sin());
        let (f, jac) = arch.jacobian(&theta, &x);
        let (f2, g) = arch.gradient(&theta, &x, |f| f - &y);
        assert_eq!(f, f2);
        let want = jac.tr_mul(&(f - &y));
        assert!((g - &want).amax() < 1e-12 * want.amax().max(1.0));
    }

    #[test]
    fn the_jacobian_matches_central_differences() {
        for activation in [Activation::Tanh, Activation::Logistic, Activation::Identity] {
            let arch = Architecture { sizes: vec![3, 4, 2, 1], activation };
            let mut rng = rand_chacha::ChaCha12Rng::seed_from_u64(3);
            let theta = arch.initialise(&mut rng).map(|v| v + 0.1);
            let x = DMatrix::from_fn(5, 3, |i, j| ((i * 3 + j) as f64 * 0.37).sin());
            let (_, jac) = arch.jacobian(&theta, &x);
            for k in 0..arch.parameters() {
                let (mut p, mut m) = (theta.clone(), theta.clone());
                p[k] += 1e-6;
                m[k] -= 1e-6;
                let num = (arch.forward(&p, &x) - arch.forward(&m, &x)) / 2e-6;
                for i in 0..5 {
                    assert!((num[i] - jac[(i, k)]).abs() < 1e-7, "{activation:?} θ{k} sample {i}");
                }
            }
        }
    }
}
