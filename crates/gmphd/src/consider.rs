//! Static sensor biases the filter considers but does not estimate: Schmidt's consider
//! (Schmidt–Kalman) filter inside the GM-PHD update.
//!
//! A measurement of source `$j$` (a camera pair, whose calibration error is drawn once and
//! then stays) is `$z = h(x) + G_z \beta_j + v$`, with `$\beta_j \sim \mathcal N(0, B_j)$` the
//! source's bias, the same at every scan, `$G_z$` its map into measurement space at that
//! measurement, and `$v \sim \mathcal N(0, R_z)$` the noise that is new every scan. Treating
//! `$G_z \beta_j$` as white noise makes a filter over-confident: averaging `$n$` scans, it
//! claims `$(G B G^\top)/n$` where the truth is `$G B G^\top$`. Each component therefore
//! carries its cross-covariance `$C_j = \operatorname{Cov}(x, \beta_j)$` with every source it
//! has seen, and an update by source `$j$` uses
//! ```math
//! S = H P H^\top + H C_j G^\top + G C_j^\top H^\top + G B_j G^\top + R, \qquad
//! K = (P H^\top + C_j G^\top) S^{-1},
//! ```
//! ```math
//! P \leftarrow P - K S K^\top, \qquad
//! C_i \leftarrow C_i - K (H C_i + [i = j]\, G B_j) \ \text{for every source } i ,
//! ```
//! and the prediction `$C_i \leftarrow F C_i$` (the biases are static). The bias itself is
//! never updated (the consider filter: its prior `$B_j$` stays), so the covariances stay
//! honest however long the source watches. Merging averages the cross-covariances by weight,
//! births start uncorrelated with every bias, and an update without a bias (a sensor with
//! white errors) still carries each `$C_i$` through `$(I - K H) C_i$`.
//!
//! Reference: S. F. Schmidt, "Application of state-space methods to navigation problems",
//! Advances in Control Systems 3, 1966; the form above as in B. D. Tapley, B. E. Schutz and
//! G. H. Born, *Statistical Orbit Determination* (2004), §6.4 (the consider covariance), and
//! R. Zanetti, C. D'Souza, "Recursive implementations of the Schmidt-Kalman consider filter",
//! J. Astronaut. Sci. 60, 2013.

#![allow(non_snake_case)]

use std::collections::BTreeMap;

use imss_core::nalgebra::{DMatrix, DMatrixView, SMatrix, SVector};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::{Error, Result};

/// One source's static bias `$\beta_j \sim \mathcal N(0, B_j)$`: its id and its prior
/// covariance `$B_j$`, symmetric positive semi-definite.
#[derive(Debug, Clone, PartialEq)]
pub struct Bias {
    source: u32,
    cov: DMatrix<f64>,
}

impl Bias {
    /// The bias of `source` with prior covariance `cov` (`$n_b \times n_b$`).
    ///
    /// # Errors
    /// [`Error::Bias`] for an empty or non-square matrix, non-finite entries, an asymmetric
    /// matrix or a negative eigenvalue.
    pub fn new(source: u32, cov: DMatrix<f64>) -> Result<Self> {
        let bad = |reason: &'static str| Err(Error::Bias { reason });
        if cov.nrows() == 0 || cov.nrows() != cov.ncols() {
            return bad("the prior covariance must be square and not empty");
        }
        if cov.iter().any(|v| !v.is_finite()) {
            return bad("the prior covariance holds a non-finite value");
        }
        let scale = cov.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if (&cov - cov.transpose()).iter().any(|v| v.abs() > 1e-12 * scale.max(1e-300)) {
            return bad("the prior covariance is not symmetric");
        }
        if cov.clone().symmetric_eigenvalues().iter().any(|l| *l < -1e-12 * scale) {
            return bad("the prior covariance has a negative eigenvalue");
        }
        Ok(Self { source, cov })
    }

    /// The source's id.
    pub fn source(&self) -> u32 {
        self.source
    }

    /// The prior covariance `$B_j$`.
    pub fn cov(&self) -> &DMatrix<f64> {
        &self.cov
    }

    /// Its dimension `$n_b$`.
    pub fn dim(&self) -> usize {
        self.cov.nrows()
    }
}

/// One update's bias: the source's [`Bias`] and, per measurement, its map `$G_z$`
/// (`$M \times n_b$`) and the products every component's update takes of it,
/// `$G_z B_j$` and `$G_z B_j G_z^\top$`, formed once.
pub(crate) struct Considered<'a> {
    pub(crate) bias: &'a Bias,
    pub(crate) maps: &'a [DMatrix<f64>],
    /// Per measurement, `$G_z B_j$` and `$G_z B_j G_z^\top$`.
    pub(crate) products: Vec<(DMatrix<f64>, DMatrix<f64>)>,
}

impl<'a> Considered<'a> {
    /// The bias of an update whose measurements have the maps `maps`.
    pub(crate) fn new(bias: &'a Bias, maps: &'a [DMatrix<f64>]) -> Self {
        let products = maps
            .iter()
            .map(|G| {
                let GB = G * &bias.cov;
                let GBG = &GB * G.transpose();
                (GB, GBG)
            })
            .collect();
        Self { bias, maps, products }
    }
}

/// The cross-covariances `$C_i$` (`$S \times n_{b,i}$`) of a component with each source that
/// has updated it, side by side in one column-major buffer: every detection term of an update
/// clones them, one allocation for all the matrices (rather than one per source and a map's).
/// Serialised as a map from source to matrix.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct CrossCovariances<const S: usize> {
    /// Per source, in increasing order of its id: the id, its first column and its columns.
    sources: Vec<(u32, usize, usize)>,
    /// `$[C_{i_1} \ C_{i_2} \ \dots]$`, column-major with `S` rows.
    data: Vec<f64>,
}

impl<const S: usize> CrossCovariances<S> {
    /// Whether no source has updated the component.
    pub(crate) fn is_empty(&self) -> bool {
        self.sources.is_empty()
    }

    /// Whether every entry is finite.
    pub(crate) fn is_finite(&self) -> bool {
        self.data.iter().all(|v| v.is_finite())
    }

    /// Source `source`'s first column and columns.
    fn find(&self, source: u32) -> Option<(usize, usize)> {
        self.sources.iter().find(|(i, ..)| *i == source).map(|&(_, first, cols)| (first, cols))
    }

    /// `$C_j$` of source `source`, `None` while it has not updated the component.
    pub(crate) fn get(&self, source: u32) -> Option<DMatrixView<'_, f64>> {
        self.find(source).map(|(first, cols)| DMatrixView::from_slice(self.block(first, cols), S, cols))
    }

    /// The buffer's `cols` columns from column `first`, column-major.
    fn block(&self, first: usize, cols: usize) -> &[f64] {
        &self.data[first * S..(first + cols) * S]
    }

    /// The same with source `source` (`cols` columns) added as zeros, where it is not there.
    fn with_source(&self, source: u32, cols: usize) -> Self {
        if self.find(source).is_some() {
            return self.clone();
        }
        let at = self.sources.partition_point(|(i, ..)| *i < source);
        let split = self.sources.get(at).map_or(self.data.len(), |&(_, first, _)| first * S);
        let mut data = Vec::with_capacity(self.data.len() + cols * S);
        data.extend_from_slice(&self.data[..split]);
        data.resize(split + cols * S, 0.0);
        data.extend_from_slice(&self.data[split..]);
        let mut sources = self.sources.clone();
        for s in &mut sources[at..] {
            s.1 += cols;
        }
        sources.insert(at, (source, split / S, cols));
        Self { sources, data }
    }
}

impl<const S: usize> Serialize for CrossCovariances<S> {
    fn serialize<Z: Serializer>(&self, serializer: Z) -> std::result::Result<Z::Ok, Z::Error> {
        let map: BTreeMap<u32, DMatrix<f64>> = self
            .sources
            .iter()
            .map(|&(i, first, cols)| (i, DMatrix::from_column_slice(S, cols, self.block(first, cols))))
            .collect();
        map.serialize(serializer)
    }
}

impl<'de, const S: usize> Deserialize<'de> for CrossCovariances<S> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        let map = BTreeMap::<u32, DMatrix<f64>>::deserialize(deserializer)?;
        let mut out = Self::default();
        for (i, C) in map {
            if C.nrows() != S {
                return Err(serde::de::Error::custom(format!(
                    "the cross-covariance with source {i} has {} rows, not the state's {S}",
                    C.nrows()
                )));
            }
            out.sources.push((i, out.data.len() / S, C.ncols()));
            out.data.extend_from_slice(C.as_slice());
        }
        Ok(out)
    }
}

/// The consider terms of one component and one measurement: `$S$`'s bias part
/// `$H C_j G^\top + G C_j^\top H^\top + G B_j G^\top$` and the gain's `$C_j G^\top$`
/// (`GBG` is the measurement's `$G B_j G^\top$`).
pub(crate) fn innovation_terms<const S: usize, const M: usize>(
    cross: &CrossCovariances<S>,
    H: &SMatrix<f64, M, S>,
    bias: &Bias,
    G: &DMatrix<f64>,
    GBG: &DMatrix<f64>,
) -> (SMatrix<f64, M, M>, SMatrix<f64, S, M>) {
    // Small products by hand, on the stack: this runs for every component and measurement.
    let mut CG = SMatrix::<f64, S, M>::zeros();
    if let Some((first, cols)) = cross.find(bias.source) {
        for m in 0..M {
            for b in 0..cols {
                let (g, C) = (G[(m, b)], cross.block(first + b, 1));
                for s in 0..S {
                    CG[(s, m)] += C[s] * g;
                }
            }
        }
    }
    let HCG = H * CG;
    let bias_part = HCG + HCG.transpose() + SMatrix::<f64, M, M>::from_fn(|i, j| GBG[(i, j)]);
    (bias_part, CG)
}

/// The cross-covariances after an update of gain `K`: `$C_i - K (H C_i + [i = j] G B_j)$`
/// for every source `$i$` (`$j$` the update's source, when it has a bias, with the
/// measurement's `$G B_j$`).
pub(crate) fn updated<const S: usize, const M: usize>(
    cross: &CrossCovariances<S>,
    K: &SMatrix<f64, S, M>,
    H: &SMatrix<f64, M, S>,
    bias: Option<(&Bias, &DMatrix<f64>)>,
) -> CrossCovariances<S> {
    if cross.is_empty() && bias.is_none() {
        // The common case of a filter without biases: nothing to carry.
        return CrossCovariances::default();
    }
    let mut out = match bias {
        Some((b, _)) => cross.with_source(b.source, b.dim()),
        None => cross.clone(),
    };
    // Column by column: `$c \leftarrow c - K (H c + [i = j] (G B_j)_{:, k})$`.
    for e in 0..out.sources.len() {
        let (i, first, cols) = out.sources[e];
        let own = bias.filter(|(b, _)| b.source == i).map(|(_, GB)| GB);
        for k in 0..cols {
            let C = &mut out.data[(first + k) * S..(first + k + 1) * S];
            let mut v = SVector::<f64, M>::from_fn(|m, _| (0..S).map(|s| H[(m, s)] * C[s]).sum());
            if let Some(GB) = own {
                v += SVector::<f64, M>::from_fn(|m, _| GB[(m, k)]);
            }
            let Kv = K * v;
            for s in 0..S {
                C[s] -= Kv[s];
            }
        }
    }
    out
}

/// The cross-covariances after the prediction `$C_i \leftarrow F C_i$`.
pub(crate) fn predicted<const S: usize>(cross: &mut CrossCovariances<S>, F: &SMatrix<f64, S, S>) {
    for C in cross.data.chunks_exact_mut(S) {
        let c = F * SVector::<f64, S>::from_column_slice(C);
        C.copy_from_slice(c.as_slice());
    }
}

/// The weighted mean of several components' cross-covariances (a source a member has not
/// seen counts as uncorrelated; a member's matrix of another width than the first member's
/// with that source is left out).
pub(crate) fn merged<'a, const S: usize>(
    members: impl IntoIterator<Item = (f64, &'a CrossCovariances<S>)>,
    total: f64,
) -> CrossCovariances<S> {
    let members: Vec<(f64, &CrossCovariances<S>)> = members.into_iter().collect();
    let mut out = CrossCovariances::<S>::default();
    for (_, cross) in &members {
        for &(i, _, cols) in &cross.sources {
            if out.find(i).is_none() {
                out = out.with_source(i, cols);
            }
        }
    }
    for (w, cross) in members {
        let f = w / total;
        for &(i, first, cols) in &cross.sources {
            let Some((at, width)) = out.find(i) else { continue };
            if width == cols {
                for (a, c) in out.data[at * S..(at + cols) * S].iter_mut().zip(cross.block(first, cols)) {
                    *a += c * f;
                }
            }
        }
    }
    out
}

/// Checks one update's maps against its measurements: one `$M \times n_b$` map of finite
/// values per measurement.
pub(crate) fn check_maps<const M: usize>(bias: &Bias, maps: &[DMatrix<f64>], measurements: usize) -> Result<()> {
    if maps.len() != measurements {
        return Err(imss_core::Error::DimensionMismatch {
            field: "bias maps",
            expected: measurements,
            found: maps.len(),
        }
        .into());
    }
    for G in maps {
        if G.shape() != (M, bias.dim()) {
            return Err(Error::Bias { reason: "a bias map's shape is not measurement × bias dimension" });
        }
        if G.iter().any(|v| !v.is_finite()) {
            return Err(Error::Bias { reason: "a bias map holds a non-finite value" });
        }
    }
    Ok(())
}
