//! Track-level metrics: OSPA⁽²⁾ (Beard, Vo & Vo 2017) and label continuity.

use std::collections::{BTreeMap, BTreeSet};

use imss_core::nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::assignment::assign;
use crate::error::Result;

/// A labelled point of a track at one time step: a true target's identity, or an estimate's
/// label.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackPoint<const D: usize> {
    /// The identity or label.
    pub id: u64,
    /// The position.
    pub x: SVector<f64, D>,
}

/// OSPA⁽²⁾ at every step over a sliding window of `window` steps: OSPA (order `p`, cut-off `c`)
/// between the sets of tracks alive in the window, with the base distance between two tracks
/// ```math
/// \tilde d^{(c)}(x, y) = \Big(\frac{1}{|T|} \sum_{t \in T} d^{(c)}(x_t, y_t)^p\Big)^{1/p},
/// ```
/// `T` the steps where either track exists, `$d^{(c)} = \min(c, \lVert x_t - y_t\rVert)$` when both
/// exist and `c` when one does.
///
/// # Errors
/// `c ≤ 0`, `p < 1`, `window == 0`, or sequences of different lengths.
pub fn ospa2<const D: usize>(
    truth: &[Vec<TrackPoint<D>>],
    est: &[Vec<TrackPoint<D>>],
    c: f64,
    p: f64,
    window: usize,
) -> Result<Vec<f64>> {
    super::ospa::check_params(c, p)?;
    imss_core::check::positive("window", window as f64)?;
    if truth.len() != est.len() {
        return Err(
            imss_core::Error::DimensionMismatch { field: "est", expected: truth.len(), found: est.len() }.into()
        );
    }
    let index = |steps: &[Vec<TrackPoint<D>>], lo: usize, hi: usize| -> BTreeMap<u64, Vec<Option<SVector<f64, D>>>> {
        let mut m: BTreeMap<u64, Vec<Option<SVector<f64, D>>>> = BTreeMap::new();
        for (k, step) in steps[lo..hi].iter().enumerate() {
            for tp in step {
                m.entry(tp.id).or_insert_with(|| vec![None; hi - lo])[k] = Some(tp.x);
            }
        }
        m
    };
    let cp = c.powf(p);
    let mut out = Vec::with_capacity(truth.len());
    for k in 0..truth.len() {
        let lo = (k + 1).saturating_sub(window);
        let (a, b) = (index(truth, lo, k + 1), index(est, lo, k + 1));
        let (small, large) = if a.len() <= b.len() { (&a, &b) } else { (&b, &a) };
        let (m, n) = (small.len(), large.len());
        if n == 0 {
            out.push(0.0);
            continue;
        }
        let mut cost = Vec::with_capacity(m * n);
        for x in small.values() {
            for y in large.values() {
                let (mut sum, mut count) = (0.0, 0usize);
                for (xt, yt) in x.iter().zip(y) {
                    match (xt, yt) {
                        (Some(u), Some(v)) => sum += (u - v).norm().min(c).powf(p),
                        (None, None) => continue,
                        _ => sum += cp,
                    }
                    count += 1;
                }
                cost.push(if count == 0 { 0.0 } else { sum / count as f64 });
            }
        }
        let rows = assign(&cost, m, n);
        let loc: f64 = rows.iter().enumerate().map(|(i, &j)| cost[i * n + j]).sum();
        out.push(((loc + cp * (n - m) as f64) / n as f64).powf(1.0 / p));
    }
    Ok(out)
}

/// Label continuity of the estimates with respect to the true targets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelStats {
    /// Distinct labels among all estimates (false ones included).
    pub distinct_labels: usize,
    /// Distinct labels that were ever assigned to a true target.
    pub labels_on_truth: usize,
    /// Times a target's assigned label differed from the one it had before.
    pub switches: usize,
    /// Times a target's track broke (tracked, then not, then tracked again).
    pub fragmentations: usize,
    /// Per true target, the labels it was assigned, in order of first use.
    pub per_target: BTreeMap<u64, Vec<u64>>,
}

/// Label switches and fragmentations: at every step targets and estimates are matched by an
/// optimal assignment on distance, pairs farther than `gate` left unmatched.
///
/// # Errors
/// A non-positive gate, or sequences of different lengths.
pub fn label_statistics<const D: usize>(
    truth: &[Vec<TrackPoint<D>>],
    est: &[Vec<TrackPoint<D>>],
    gate: f64,
) -> Result<LabelStats> {
    imss_core::check::positive("gate", gate)?;
    if truth.len() != est.len() {
        return Err(
            imss_core::Error::DimensionMismatch { field: "est", expected: truth.len(), found: est.len() }.into()
        );
    }
    let mut last: BTreeMap<u64, u64> = BTreeMap::new();
    let mut tracked_prev: BTreeMap<u64, bool> = BTreeMap::new();
    let mut ever: BTreeSet<u64> = BTreeSet::new();
    let (mut switches, mut fragmentations) = (0, 0);
    let mut per_target: BTreeMap<u64, Vec<u64>> = BTreeMap::new();
    let mut all = BTreeSet::new();
    for (xs, ys) in truth.iter().zip(est) {
        all.extend(ys.iter().map(|y| y.id));
        let (rows, cols, transposed) = if xs.len() <= ys.len() { (xs, ys, false) } else { (ys, xs, true) };
        let big = 10.0 * gate;
        let cost: Vec<f64> = rows.iter().flat_map(|r| cols.iter().map(move |c| (r.x - c.x).norm().min(big))).collect();
        let a = assign(&cost, rows.len(), cols.len());
        let mut matched: BTreeMap<u64, u64> = BTreeMap::new();
        for (i, &j) in a.iter().enumerate() {
            if cost[i * cols.len() + j] <= gate {
                let (t, e) = if transposed { (cols[j].id, rows[i].id) } else { (rows[i].id, cols[j].id) };
                matched.insert(t, e);
            }
        }
        for x in xs {
            let now = matched.get(&x.id).copied();
            let was = tracked_prev.get(&x.id).copied().unwrap_or(false);
            if let Some(l) = now {
                if let Some(prev) = last.get(&x.id) {
                    if *prev != l {
                        switches += 1;
                    }
                    if !was {
                        fragmentations += 1;
                    }
                }
                last.insert(x.id, l);
                ever.insert(l);
                let labels = per_target.entry(x.id).or_default();
                if !labels.contains(&l) {
                    labels.push(l);
                }
            }
            tracked_prev.insert(x.id, now.is_some());
        }
    }
    Ok(LabelStats { distinct_labels: all.len(), labels_on_truth: ever.len(), switches, fragmentations, per_target })
}
