//! The labelled GM-PHD recursion: predict, update (one or several sensors), reduce, extract.
#![allow(non_snake_case)]

use std::collections::BTreeSet;

use imss_core::nalgebra::{DMatrix, SMatrix, SVector};
use imss_core::{Gaussian, MeasurementModel, MotionModel, check};
use serde::{Deserialize, Serialize};

use crate::component::{Component, Estimate, Label};
use crate::consider::{self, Bias, Considered};
use crate::error::{Error, Result};
use crate::params::{Deletion, GmPhdConfig};
use crate::sensor::Sensor;

/// What one sensor update found, for measurement-driven birth and diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct UpdateReport {
    /// Per measurement, the share `$\sum_j w_j(z)$` explained by components that were not
    /// birth terms of this scan (in `[0, 1]`; low values mark measurements of new targets).
    pub explained: Vec<f64>,
    /// Component–measurement pairs that passed the gate.
    pub gated_pairs: usize,
    /// Per component before the update (in the order of [`GmPhd::components`]), the
    /// measurement nearest to it in the metric of its innovation covariance `$S$` and its
    /// normalised innovation squared `$\nu^\top S^{-1} \nu$` (the NIS, with the consider
    /// terms of [`GmPhd::update_considering`]); `None` when no measurement came near.
    pub nearest: Vec<Option<(usize, f64)>>,
}

/// A lost track whose label may be given back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct LostTrack<const S: usize> {
    label: Label,
    mean: SVector<f64, S>,
    cov: SMatrix<f64, S, S>,
    age: usize,
    /// Reported at its prediction (confirmed when lost, and its deletion rule has not fired).
    #[serde(default)]
    coasting: bool,
}

/// Everything a filter carries from one scan to the next, apart from its configuration, motion
/// model and static birth terms: the components, the label counter, the labels extracted and
/// confirmed so far, the lost tracks whose labels may be given back. A checkpoint
/// ([`GmPhd::state`], [`GmPhd::restore`]): a filter restored from the state of another with
/// the same configuration continues exactly as that one would have.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterState<const S: usize> {
    pending: Vec<(f64, Gaussian<S>)>,
    components: Vec<Component<S>>,
    next_label: u64,
    time: Option<f64>,
    extracted: BTreeSet<Label>,
    last_estimates: Vec<Estimate<S>>,
    lost: Vec<LostTrack<S>>,
    hits: std::collections::BTreeMap<Label, usize>,
    split_from: std::collections::BTreeMap<Label, Label>,
    /// Per label, whether it was extracted in each of its last 64 scans (bit 0 the last).
    #[serde(default)]
    history: std::collections::BTreeMap<Label, u64>,
    /// The track numbers users see, per label, and the last one given.
    #[serde(default)]
    shown: std::collections::BTreeMap<Label, u64>,
    #[serde(default)]
    last_shown: u64,
}

impl<const S: usize> FilterState<S> {
    /// Every label the state holds: its components' (and their twins'), the lost tracks',
    /// the labels extracted so far and the last estimates'. A filter restored from this state
    /// reports no other label below [`FilterState::last_label`].
    pub fn labels(&self) -> BTreeSet<Label> {
        self.components
            .iter()
            .flat_map(|c| std::iter::once(c.label).chain(c.twin))
            .chain(self.lost.iter().map(|l| l.label))
            .chain(self.extracted.iter().copied())
            .chain(self.last_estimates.iter().map(|e| e.label))
            .collect()
    }

    /// The last label issued (0 before the first): every label issued later is above it.
    pub fn last_label(&self) -> Label {
        Label(self.next_label)
    }
}

/// A labelled Gaussian-mixture PHD filter over `S`-dimensional states.
///
/// The recursion per scan is [`GmPhd::predict`] (or [`GmPhd::predict_to`]), one
/// [`GmPhd::update`] per sensor (the iterated-corrector multi-sensor PHD), [`GmPhd::reduce`]
/// and [`GmPhd::extract`]; [`GmPhd::step`] does all four for one sensor.
///
/// # Example
/// ```
/// use gmphd::{Clutter, ConstantVelocity, GmPhd, GmPhdParams, ProcessNoise, Sensor};
/// use gmphd::imss_core::{Gaussian, LinearMeasurement, SensorId};
/// use gmphd::nalgebra::{Matrix2, Matrix2x4, Matrix4, Vector2, Vector4};
///
/// let motion = ConstantVelocity::<4>::new(ProcessNoise::DiscreteAcceleration(1.0))?;
/// let birth = vec![(0.1, Gaussian::new(Vector4::zeros(), Matrix4::from_diagonal(&Vector4::new(100.0, 4.0, 100.0, 4.0)))?)];
/// let mut filter = GmPhd::new(GmPhdParams::default().check()?, motion, birth)?;
/// let h = Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
/// let camera = Sensor::new(
///     SensorId(0),
///     LinearMeasurement::new(h, Matrix2::identity())?,
///     0.95,
///     Clutter::uniform(2.0, Vector2::new(-50.0, -50.0), Vector2::new(50.0, 50.0))?,
/// )?;
/// for k in 0..20 {
///     let t = k as f64;
///     let z = vec![Vector2::new(1.0 * t, 0.5 * t)]; // one target moving at (1, 0.5) m/s
///     let estimates = filter.step(t, &camera, &z)?;
///     if k > 3 {
///         assert_eq!(estimates.len(), 1);
///     }
/// }
/// # Ok::<(), gmphd::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct GmPhd<const S: usize, T> {
    cfg: GmPhdConfig,
    motion: T,
    birth: Vec<(f64, Gaussian<S>)>,
    state: FilterState<S>,
}

impl<const S: usize, T: MotionModel<S>> GmPhd<S, T> {
    /// A filter with static birth terms `(weight, Gaussian)` added at every scan.
    ///
    /// # Errors
    /// [`Error::EmptyBirth`] with no birth terms unless measurement-driven birth is enabled; a
    /// birth weight that is negative or non-finite.
    pub fn new(cfg: GmPhdConfig, motion: T, birth: Vec<(f64, Gaussian<S>)>) -> Result<Self> {
        if birth.is_empty() && !cfg.measurement_driven_birth {
            return Err(Error::EmptyBirth);
        }
        for (w, _) in &birth {
            check::non_negative("birth.weight", *w)?;
        }
        Ok(Self {
            cfg,
            motion,
            birth,
            state: FilterState {
                pending: Vec::new(),
                components: Vec::new(),
                next_label: 0,
                time: None,
                extracted: BTreeSet::new(),
                last_estimates: Vec::new(),
                lost: Vec::new(),
                hits: std::collections::BTreeMap::new(),
                split_from: std::collections::BTreeMap::new(),
                history: std::collections::BTreeMap::new(),
                shown: std::collections::BTreeMap::new(),
                last_shown: 0,
            },
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GmPhdConfig {
        &self.cfg
    }

    /// The current components.
    pub fn components(&self) -> &[Component<S>] {
        &self.state.components
    }

    /// The expected number of targets, `$\hat N = \sum_i w_i$`.
    pub fn cardinality(&self) -> f64 {
        self.state.components.iter().map(|c| c.weight).sum()
    }

    /// The time of the last prediction, if any.
    pub fn time(&self) -> Option<f64> {
        self.state.time
    }

    /// The filter's state between scans (see [`FilterState`]).
    pub fn state(&self) -> FilterState<S> {
        self.state.clone()
    }

    /// Puts the filter in a saved state (from [`GmPhd::state`], perhaps read back from a
    /// file).
    ///
    /// # Errors
    /// [`Error::State`] for a state no filter could have been in: non-finite or negative
    /// weights, non-finite means or covariances or time, a label at or beyond the counter.
    pub fn restore(&mut self, state: FilterState<S>) -> Result<()> {
        let finite = |m: &[f64]| m.iter().all(|v| v.is_finite());
        let bad = |field, reason| Err(Error::State { field, reason });
        if state.time.is_some_and(|t| !t.is_finite()) {
            return bad("time", "not finite");
        }
        for c in &state.components {
            if !(c.weight.is_finite()
                && c.weight >= 0.0
                && finite(c.mean.as_slice())
                && finite(c.cov.as_slice())
                && c.consider.is_finite())
            {
                return bad("components", "a non-finite or negative weight, mean or covariance");
            }
        }
        if !state.pending.iter().all(|(w, _)| w.is_finite() && *w >= 0.0)
            || !state.lost.iter().all(|l| finite(l.mean.as_slice()) && finite(l.cov.as_slice()))
            || !state.last_estimates.iter().all(|e| finite(e.mean.as_slice()) && finite(e.cov.as_slice()))
        {
            return bad(
                "pending, lost or last_estimates",
                "a birth term, lost track or estimate with non-finite values",
            );
        }
        if state.labels().into_iter().any(|l| l > state.last_label()) {
            return bad("labels", "a label beyond the label counter");
        }
        self.state = state;
        Ok(())
    }

    fn fresh_label(&mut self) -> Label {
        self.state.next_label += 1;
        Label(self.state.next_label)
    }

    /// Adds birth terms for the next scan only (measurement-driven birth).
    ///
    /// # Errors
    /// A negative or non-finite weight.
    pub fn add_births(&mut self, births: impl IntoIterator<Item = (f64, Gaussian<S>)>) -> Result<()> {
        for (w, g) in births {
            check::non_negative("birth.weight", w)?;
            self.state.pending.push((w, g));
        }
        Ok(())
    }

    /// Predicts to time `t`: `$w \leftarrow p_S w$`, `$m \leftarrow F m$`,
    /// `$P \leftarrow F P F^\top + Q$`; then appends the birth terms with fresh labels. The first
    /// call only sets the clock (and adds births).
    ///
    /// # Errors
    /// [`imss_core::Error::NonMonotonicTime`] when `t` does not follow the previous time.
    pub fn predict_to(&mut self, t: f64) -> Result<()> {
        check::finite("t", t)?;
        let dt = match self.state.time {
            None => 0.0,
            Some(prev) if t > prev => t - prev,
            Some(prev) => {
                return Err(imss_core::Error::NonMonotonicTime { field: "t", index: 0, earlier: prev, later: t }.into());
            }
        };
        self.state.time = Some(t);
        self.advance(dt);
        Ok(())
    }

    /// Predicts by an interval `dt` (see [`GmPhd::predict_to`]).
    ///
    /// # Errors
    /// A negative or non-finite `dt`.
    pub fn predict(&mut self, dt: f64) -> Result<()> {
        check::non_negative("dt", dt)?;
        self.state.time = Some(self.state.time.unwrap_or(0.0) + dt);
        self.advance(dt);
        Ok(())
    }

    fn advance(&mut self, dt: f64) {
        if dt > 0.0 {
            let (F, Q) = (self.motion.transition(dt), self.motion.process_noise(dt));
            let ps = self.cfg.survival;
            for c in &mut self.state.components {
                c.weight *= ps;
                predict_moments(&F, &Q, &mut c.mean, &mut c.cov);
                consider::predicted(&mut c.consider, &F);
            }
            for l in &mut self.state.lost {
                predict_moments(&F, &Q, &mut l.mean, &mut l.cov);
                l.age += 1;
            }
            for e in &mut self.state.last_estimates {
                predict_moments(&F, &Q, &mut e.mean, &mut e.cov);
            }
            let memory = self.cfg.label_memory;
            self.state.lost.retain(|l| l.age <= memory || l.coasting);
        }
        let births: Vec<(f64, Gaussian<S>)> = self.birth.iter().cloned().chain(self.state.pending.drain(..)).collect();
        for (w, g) in births {
            let label = self.fresh_label();
            self.state.components.push(Component {
                weight: w,
                mean: *g.mean(),
                cov: *g.cov(),
                label,
                twin: None,
                undetected_birth: true,
                consider: Default::default(),
            });
        }
    }

    /// The PHD update with one sensor's measurements (Vo & Ma 2006, Prop. 2), linearised at each
    /// component for a nonlinear model, with the Joseph-form covariance update
    /// `$P^+ = (I - KH) P (I - KH)^\top + K R K^\top$`:
    /// ```math
    /// w_j(z) = \frac{p_D w_j q_j(z)}{\kappa(z) + p_D \sum_l w_l q_l(z)},\qquad
    /// q_j(z) = \mathcal N(z; h(m_j), H P_j H^\top + R).
    /// ```
    /// Call it once per sensor for a multi-sensor scan (the iterated corrector).
    ///
    /// # Errors
    /// A non-finite measurement.
    pub fn update<const M: usize, H: MeasurementModel<S, M>>(
        &mut self,
        sensor: &Sensor<S, M, H>,
        measurements: &[SVector<f64, M>],
    ) -> Result<UpdateReport> {
        self.update_inner(sensor, measurements, None, None)
    }

    /// [`GmPhd::update`] where each measurement brings its own noise covariance `$R_z$` (a
    /// position fix with the covariance of its solver, as RFID fixes do), replacing the model's.
    ///
    /// # Errors
    /// A non-finite measurement; a covariance that is not symmetric positive definite; a
    /// different number of covariances and measurements.
    pub fn update_with_noise<const M: usize, H: MeasurementModel<S, M>>(
        &mut self,
        sensor: &Sensor<S, M, H>,
        measurements: &[SVector<f64, M>],
        noise: &[SMatrix<f64, M, M>],
    ) -> Result<UpdateReport> {
        let noise = checked_noise(noise, measurements.len())?;
        self.update_inner(sensor, measurements, Some(&noise), None)
    }

    /// [`GmPhd::update_with_noise`] by a source whose errors hold a static `bias` besides the
    /// white noise `$R_z$` of each measurement: `$z = h(x) + G_z \beta + v$`, `maps` giving
    /// each measurement's `$G_z$` (`$M \times n_b$`). The filter considers the bias (Schmidt's
    /// consider filter, see [`Bias`]): each component keeps its cross-covariance with it, and
    /// the innovation covariance, gain and posterior covariance account for it, so that a
    /// source watched for many scans does not make the tracks over-confident.
    ///
    /// # Errors
    /// As [`GmPhd::update_with_noise`]; a different number of maps and measurements; a map
    /// of the wrong shape or with non-finite values ([`Error::Bias`]).
    pub fn update_considering<const M: usize, H: MeasurementModel<S, M>>(
        &mut self,
        sensor: &Sensor<S, M, H>,
        measurements: &[SVector<f64, M>],
        noise: &[SMatrix<f64, M, M>],
        bias: &Bias,
        maps: &[DMatrix<f64>],
    ) -> Result<UpdateReport> {
        let noise = checked_noise(noise, measurements.len())?;
        consider::check_maps::<M>(bias, maps, measurements.len())?;
        self.update_inner(sensor, measurements, Some(&noise), Some(Considered::new(bias, maps)))
    }

    fn update_inner<const M: usize, H: MeasurementModel<S, M>>(
        &mut self,
        sensor: &Sensor<S, M, H>,
        measurements: &[SVector<f64, M>],
        noise: Option<&[SMatrix<f64, M, M>]>,
        bias: Option<Considered<'_>>,
    ) -> Result<UpdateReport> {
        for z in measurements {
            check::all_finite("measurement", z.iter())?;
        }
        let n_z = measurements.len();
        // Measurements sorted on their first coordinate, for the spatial pre-gate.
        let mut order: Vec<usize> = (0..n_z).collect();
        order.sort_by(|&a, &b| measurements[a][0].total_cmp(&measurements[b][0]));
        let sorted0: Vec<f64> = order.iter().map(|&i| measurements[i][0]).collect();

        // Detection terms: (measurement, from a birth term of this scan, component).
        let mut detected: Vec<(usize, bool, Component<S>)> = Vec::new();
        let mut missed = Vec::with_capacity(self.state.components.len());
        let mut gated_pairs = 0;
        let mut nearest = Vec::with_capacity(self.state.components.len());
        // Each detection of a birth term is a different candidate target: it gets a label of
        // its own, so that two targets born from one term never share (and swap) a label.
        let mut next_label = self.state.next_label;
        // Each component is moved into its missed-detection term once its detection terms are
        // formed (no copy of its cross-covariances).
        let components = std::mem::take(&mut self.state.components);
        for c in components {
            let p_d = sensor.detection.at(&c.mean);
            nearest.push(None);
            'detect: {
                if p_d == 0.0 || n_z == 0 {
                    break 'detect;
                }
                let z_pred = sensor.model.predict_measurement(&c.mean);
                let Hj = sensor.model.jacobian(&c.mean);
                // The model's noise serves every measurement only without per-measurement noise
                // or a considered bias.
                let model = (noise.is_none() && bias.is_none())
                    .then(|| Innovation::new(&c, &Hj, &sensor.model.noise(&c.mean)))
                    .flatten();
                // The pre-gate needs one innovation covariance for all measurements.
                let (lo, hi) = match (self.cfg.gate, &model) {
                    (Some(g), Some(innovation)) => {
                        let half = (g * innovation.S[(0, 0)]).sqrt();
                        (
                            sorted0.partition_point(|v| *v < z_pred[0] - half),
                            sorted0.partition_point(|v| *v <= z_pred[0] + half),
                        )
                    }
                    _ => (0, n_z),
                };
                for &zi in &order[lo..hi] {
                    let own;
                    let innovation = match (noise, &bias) {
                        (_, Some(b)) => {
                            let r = noise.map_or_else(|| sensor.model.noise(&c.mean), |rs| rs[zi]);
                            own = Innovation::considering(&c, &Hj, &r, b.bias, &b.maps[zi], &b.products[zi].1);
                            own.as_ref()
                        }
                        (Some(rs), None) => {
                            own = Innovation::new(&c, &Hj, &rs[zi]);
                            own.as_ref()
                        }
                        (None, None) => model.as_ref(),
                    };
                    let Some(innovation) = innovation else { continue };
                    let nu = measurements[zi] - z_pred;
                    let d2 = nu.dot(&innovation.chol.solve(&nu));
                    let nearer = nearest.last().is_some_and(|slot| slot.is_none_or(|(_, best)| d2 < best));
                    // A measurement whose updated covariance is not positive definite is passed
                    // over, for the nearest as for the terms.
                    if self.cfg.gate.is_some_and(|g| d2 > g) {
                        if nearer
                            && innovation.admits(&c, &Hj)
                            && let Some(slot) = nearest.last_mut()
                        {
                            *slot = Some((zi, d2));
                        }
                        continue;
                    }
                    let Some(gain) = innovation.gain(&c, &Hj) else { continue };
                    if let (true, Some(slot)) = (nearer, nearest.last_mut()) {
                        *slot = Some((zi, d2));
                    }
                    gated_pairs += 1;
                    let weight = p_d * c.weight * (innovation.log_norm - 0.5 * d2).exp();
                    let label = if c.undetected_birth {
                        next_label += 1;
                        Label(next_label)
                    } else {
                        c.label
                    };
                    let map = bias.as_ref().map(|b| (b.bias, &b.products[zi].0));
                    let term = Component {
                        weight,
                        mean: c.mean + gain.K * nu,
                        cov: gain.P,
                        label,
                        twin: c.twin,
                        undetected_birth: false,
                        consider: consider::updated(&c.consider, &gain.K, &Hj, map),
                    };
                    detected.push((zi, c.undetected_birth, term));
                }
            }
            if p_d < 1.0 {
                missed.push(Component { weight: c.weight * (1.0 - p_d), ..c });
            }
        }
        self.state.next_label = next_label;
        // Normalise per measurement.
        let mut denom: Vec<f64> = measurements.iter().map(|z| sensor.clutter.intensity(z)).collect();
        for (zi, _, d) in &detected {
            denom[*zi] += d.weight;
        }
        let mut explained = vec![0.0; n_z];
        for (zi, from_birth, d) in &mut detected {
            d.weight = if denom[*zi] > 0.0 { d.weight / denom[*zi] } else { 0.0 };
            if !*from_birth {
                explained[*zi] += d.weight;
            }
        }
        missed.extend(detected.into_iter().map(|(_, _, d)| d).filter(|d| d.weight > 0.0 && d.weight.is_finite()));
        self.state.components = missed;
        Ok(UpdateReport { explained, gated_pairs, nearest })
    }

    /// Drops undetected birth terms (unless configured to keep them), prunes components below
    /// `T`, merges those within `U` of the heaviest (the merged component keeps the heaviest
    /// member's label), and keeps the `J_max` heaviest.
    pub fn reduce(&mut self) {
        let cfg = self.cfg;
        let mut comps: Vec<Component<S>> = std::mem::take(&mut self.state.components)
            .into_iter()
            .filter(|c| cfg.keep_undetected_births || !c.undetected_birth)
            .filter(|c| c.weight >= cfg.prune)
            .collect();
        for c in &mut comps {
            c.undetected_birth = false;
        }
        comps.sort_by(|a, b| b.weight.total_cmp(&a.weight));
        let inverses: Vec<Option<SMatrix<f64, S, S>>> =
            comps.iter().map(|c| c.cov.cholesky().map(|ch| ch.inverse())).collect();
        let mut used = vec![false; comps.len()];
        let mut merged = Vec::new();
        for j in 0..comps.len() {
            if used[j] {
                continue;
            }
            let lead = &comps[j];
            let (mut w, mut wm) = (0.0, SVector::<f64, S>::zeros());
            let mut members = Vec::new();
            for i in j..comps.len() {
                if used[i] {
                    continue;
                }
                let d = comps[i].mean - lead.mean;
                let close = i == j || inverses[i].is_some_and(|inv| d.dot(&(inv * d)) <= cfg.merge);
                if close {
                    used[i] = true;
                    w += comps[i].weight;
                    wm += comps[i].mean * comps[i].weight;
                    members.push(i);
                }
            }
            let mean = wm / w;
            let mut cov = SMatrix::<f64, S, S>::zeros();
            for &i in &members {
                let d = mean - comps[i].mean;
                cov += (comps[i].cov + d * d.transpose()) * comps[i].weight;
            }
            cov /= w;
            let weight = cfg.max_merged_weight.map_or(w, |cap| w.min(cap));
            // The merged-away label of another track rides along as the twin, so that both
            // labels survive when two targets pass close to each other.
            let twin = lead.twin.or_else(|| {
                members
                    .iter()
                    .find(|&&i| comps[i].label != lead.label && comps[i].weight > cfg.extract)
                    .map(|&i| comps[i].label)
            });
            let consider = consider::merged::<S>(members.iter().map(|&i| (comps[i].weight, &comps[i].consider)), w);
            merged.push(Component {
                weight,
                mean,
                cov: (cov + cov.transpose()) * 0.5,
                label: lead.label,
                twin,
                undetected_birth: false,
                consider,
            });
        }
        merged.truncate(cfg.cap);
        self.state.components = merged;
    }

    /// Extracts estimates: every component heavier than the extraction threshold, repeated
    /// `round(w)` times. Labels are made unique (of two components with one label the lighter
    /// takes its twin or a fresh one); a label that was not extracted in the last scan takes
    /// back the label of a longer-lived track lost in the last [`GmPhdParams::label_memory`](crate::GmPhdParams::label_memory)
    /// scans when it appears where that track was predicted (label-discontinuity handling);
    /// an estimate is `confirmed` once its label has been extracted
    /// [`GmPhdParams::confirm`](crate::GmPhdParams::confirm) times (within
    /// [`GmPhdParams::confirm_within`](crate::GmPhdParams::confirm_within) scans, if set); a
    /// confirmed track that is not extracted **coasts**, reported at its prediction with
    /// [`Estimate::coasting`] until [`GmPhdParams::deletion`](crate::GmPhdParams::deletion)
    /// fires; and confirmed estimates carry a compact [`Estimate::track`] number.
    pub fn extract(&mut self) -> Vec<Estimate<S>> {
        let mut idx: Vec<usize> =
            (0..self.state.components.len()).filter(|&i| self.state.components[i].weight > self.cfg.extract).collect();
        idx.sort_by(|&a, &b| self.state.components[b].weight.total_cmp(&self.state.components[a].weight));
        let mut seen = BTreeSet::new();
        let mut split_off = BTreeSet::new();
        for &i in &idx {
            if !seen.insert(self.state.components[i].label) {
                // A duplicate takes its twin label if free (two targets separating after a
                // merge); otherwise it split off this scan (clutter near a track, or a new
                // target beside it): it gets a fresh label and is reported only once it holds
                // its own weight in a later scan.
                let l = match self.state.components[i].twin {
                    Some(t) if !seen.contains(&t) => t,
                    _ => {
                        split_off.insert(i);
                        let fresh = self.fresh_label();
                        self.state.split_from.insert(fresh, self.state.components[i].label);
                        fresh
                    }
                };
                self.state.components[i].label = l;
                self.state.components[i].twin = None;
                seen.insert(l);
            }
        }
        idx.retain(|i| !split_off.contains(i));
        // A split-off that outlives the label it split from takes that label back (the sibling
        // that kept it was the spurious one).
        for &i in &idx {
            let l = self.state.components[i].label;
            if let Some(&from) = self.state.split_from.get(&l) {
                if !seen.contains(&from) {
                    seen.remove(&l);
                    seen.insert(from);
                    self.state.components[i].label = from;
                    self.state.split_from.remove(&l);
                }
            }
        }
        // Tracks extracted last scan and not now join the lost ones (already predicted to now).
        for prev in std::mem::take(&mut self.state.last_estimates) {
            if !seen.contains(&prev.label) && !self.state.lost.iter().any(|l| l.label == prev.label) {
                let coasting = prev.confirmed;
                self.state.lost.push(LostTrack { label: prev.label, mean: prev.mean, cov: prev.cov, age: 0, coasting });
            }
        }
        if self.cfg.label_memory > 0 {
            let gate = self.cfg.relabel_gate.unwrap_or_else(|| chi2_999(S));
            for &i in &idx {
                let c = &self.state.components[i];
                let own = self.state.hits.get(&c.label).copied().unwrap_or(0);
                // Only new, returning or tentative tracks may take an older label.
                if self.state.extracted.contains(&c.label) && own >= self.cfg.confirm {
                    continue;
                }
                let best = self
                    .state
                    .lost
                    .iter()
                    .enumerate()
                    .filter(|(_, l)| l.label != c.label && !seen.contains(&l.label))
                    .filter(|(_, l)| {
                        let h = self.state.hits.get(&l.label).copied().unwrap_or(0);
                        h > own && h >= self.cfg.confirm
                    })
                    .filter_map(|(k, l)| {
                        let d = c.mean - l.mean;
                        let inv = (c.cov + l.cov).cholesky()?.inverse();
                        let d2 = d.dot(&(inv * d));
                        (d2 <= gate).then_some((k, d2))
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                if let Some((k, _)) = best {
                    let old = self.state.lost.remove(k).label;
                    let from = self.state.components[i].label;
                    seen.remove(&from);
                    seen.insert(old);
                    let gained = self.state.hits.remove(&from).unwrap_or(0);
                    *self.state.hits.entry(old).or_insert(0) += gained;
                    self.state.components[i].label = old;
                }
            }
        }
        let mut out = Vec::new();
        let mut extracted_now = BTreeSet::new();
        for &i in &idx {
            let copies = (self.state.components[i].weight.round() as usize).max(1);
            if copies >= 2 && self.state.components[i].twin.is_none() {
                self.state.components[i].twin = Some(self.fresh_label());
            }
            let c = self.state.components[i].clone();
            for k in 0..copies {
                let label = match (k, c.twin) {
                    (0, _) => c.label,
                    (1, Some(t)) => t,
                    _ => self.fresh_label(),
                };
                extracted_now.insert(label);
                let history = self.state.history.entry(label).or_insert(0);
                *history = (*history << 1) | 1;
                let in_window = self.cfg.confirm_within.map(|n| (*history & window(n)).count_ones() as usize);
                let hits = self.state.hits.entry(label).or_insert(0);
                *hits = match in_window {
                    // M-of-N: the count confirms only within the window; once confirmed, it stays.
                    Some(w) if *hits < self.cfg.confirm => {
                        if w >= self.cfg.confirm {
                            self.cfg.confirm
                        } else {
                            (*hits + 1).min(self.cfg.confirm - 1)
                        }
                    }
                    _ => *hits + 1,
                };
                let confirmed = *hits >= self.cfg.confirm;
                out.push(Estimate {
                    label,
                    mean: c.mean,
                    cov: c.cov,
                    weight: c.weight,
                    confirmed,
                    coasting: false,
                    track: None,
                });
            }
        }
        for (label, history) in &mut self.state.history {
            if !extracted_now.contains(label) {
                *history <<= 1;
            }
        }
        // Returning tracks are no longer lost.
        let now: BTreeSet<Label> = out.iter().map(|e| e.label).collect();
        self.state.lost.retain(|l| !now.contains(&l.label));
        self.state.extracted = now;
        self.state.last_estimates.clone_from(&out);
        // Confirmed tracks not extracted coast until their deletion rule fires.
        let components = &self.state.components;
        for l in self.state.lost.iter_mut().filter(|l| l.coasting) {
            let weight: f64 = components.iter().filter(|c| c.label == l.label).map(|c| c.weight).sum();
            l.coasting = match self.cfg.deletion {
                Deletion::Misses { max } => l.age < max,
                Deletion::MOfN { m, n } => {
                    (self.state.history.get(&l.label).copied().unwrap_or(0) & window(n)).count_ones() as usize >= m
                }
                Deletion::Weight { min } => weight >= min,
            };
            if l.coasting {
                out.push(Estimate {
                    label: l.label,
                    mean: l.mean,
                    cov: l.cov,
                    weight,
                    confirmed: true,
                    coasting: true,
                    track: None,
                });
            }
        }
        // Track numbers for users, in the order tracks are first reported confirmed.
        for e in out.iter_mut().filter(|e| e.confirmed) {
            let next = self.state.last_shown + 1;
            let n = *self.state.shown.entry(e.label).or_insert(next);
            self.state.last_shown = self.state.last_shown.max(n);
            e.track = Some(n);
        }
        // Forget the history of labels that no component or lost track carries any more.
        let alive: BTreeSet<Label> = self
            .state
            .components
            .iter()
            .flat_map(|c| [Some(c.label), c.twin])
            .flatten()
            .chain(self.state.lost.iter().map(|l| l.label))
            .collect();
        self.state.hits.retain(|l, _| alive.contains(l));
        self.state.split_from.retain(|l, _| alive.contains(l));
        self.state.history.retain(|l, _| alive.contains(l));
        self.state.shown.retain(|l, _| alive.contains(l));
        for e in &mut self.state.last_estimates {
            e.track = self.state.shown.get(&e.label).copied();
        }
        out
    }

    /// One scan with one sensor: [`GmPhd::predict_to`] `t`, [`GmPhd::update`],
    /// [`GmPhd::reduce`], [`GmPhd::extract`].
    ///
    /// # Errors
    /// As [`GmPhd::predict_to`] and [`GmPhd::update`].
    pub fn step<const M: usize, H: MeasurementModel<S, M>>(
        &mut self,
        t: f64,
        sensor: &Sensor<S, M, H>,
        measurements: &[SVector<f64, M>],
    ) -> Result<Vec<Estimate<S>>> {
        self.predict_to(t)?;
        self.update(sensor, measurements)?;
        self.reduce();
        Ok(self.extract())
    }
}

/// The innovation of one component under one measurement noise: what gating and weighting
/// need. The gain and the updated covariance ([`Innovation::gain`]) are formed only for a
/// measurement that needs them.
struct Innovation<const S: usize, const M: usize> {
    S: SMatrix<f64, M, M>,
    chol: imss_core::nalgebra::Cholesky<f64, imss_core::nalgebra::Const<M>>,
    log_norm: f64,
    R: SMatrix<f64, M, M>,
    /// Under a considered bias, the gain's `$C G^\top$`.
    CG: Option<SMatrix<f64, S, M>>,
}

/// The Kalman gain and updated covariance of one component under one measurement.
struct Gain<const S: usize, const M: usize> {
    K: SMatrix<f64, S, M>,
    P: SMatrix<f64, S, S>,
}

impl<const S: usize, const M: usize> Innovation<S, M> {
    /// `None` when the innovation covariance is not positive definite.
    fn new(c: &Component<S>, H: &SMatrix<f64, M, S>, R: &SMatrix<f64, M, M>) -> Option<Self> {
        let S_ = H * c.cov * H.transpose() + R;
        let S_ = (S_ + S_.transpose()) * 0.5;
        Self::of(S_, *R, None)
    }

    /// The same under a considered bias of map `G` (see [`Bias`]; `GBG` its `$G B G^\top$`):
    /// `$S$` with the consider terms. `None` when `$S$` is not positive definite.
    fn considering(
        c: &Component<S>,
        H: &SMatrix<f64, M, S>,
        R: &SMatrix<f64, M, M>,
        bias: &Bias,
        G: &DMatrix<f64>,
        GBG: &DMatrix<f64>,
    ) -> Option<Self> {
        let (extra, CG) = consider::innovation_terms(&c.consider, H, bias, G, GBG);
        let S_ = H * c.cov * H.transpose() + R + extra;
        let S_ = (S_ + S_.transpose()) * 0.5;
        Self::of(S_, *R, Some(CG))
    }

    fn of(S_: SMatrix<f64, M, M>, R: SMatrix<f64, M, M>, CG: Option<SMatrix<f64, S, M>>) -> Option<Self> {
        let chol = S_.cholesky()?;
        let log_det = 2.0 * chol.l_dirty().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        let log_norm = -0.5 * (M as f64) * (2.0 * core::f64::consts::PI).ln() - 0.5 * log_det;
        Some(Self { S: S_, chol, log_norm, R, CG })
    }

    /// Whether [`Innovation::gain`] is defined, without forming it where it always is (no
    /// considered bias).
    fn admits(&self, c: &Component<S>, H: &SMatrix<f64, M, S>) -> bool {
        self.CG.is_none() || self.gain(c, H).is_some()
    }

    /// The gain and updated covariance: `$K = P H^\top S^{-1}$` and the Joseph form
    /// `$(I - K H) P (I - K H)^\top + K R K^\top$`; under a considered bias
    /// `$K = (P H^\top + C G^\top) S^{-1}$`, `$P^+ = P - K S K^\top$`, and `None` when `$P^+$` is
    /// not positive definite.
    fn gain(&self, c: &Component<S>, H: &SMatrix<f64, M, S>) -> Option<Gain<S, M>> {
        match &self.CG {
            None => {
                let K = c.cov * H.transpose() * self.chol.inverse();
                let IKH = SMatrix::<f64, S, S>::identity() - K * H;
                let P = IKH * c.cov * IKH.transpose() + K * self.R * K.transpose();
                Some(Gain { K, P: (P + P.transpose()) * 0.5 })
            }
            Some(CG) => {
                let K = (c.cov * H.transpose() + CG) * self.chol.inverse();
                let P = c.cov - K * self.S * K.transpose();
                let P = (P + P.transpose()) * 0.5;
                P.cholesky()?;
                Some(Gain { K, P })
            }
        }
    }
}

/// One noise covariance per measurement, each symmetric positive definite.
fn checked_noise<const M: usize>(noise: &[SMatrix<f64, M, M>], measurements: usize) -> Result<Vec<SMatrix<f64, M, M>>> {
    if noise.len() != measurements {
        return Err(
            imss_core::Error::DimensionMismatch { field: "noise", expected: measurements, found: noise.len() }.into()
        );
    }
    Ok(noise.iter().map(|r| imss_core::validate_covariance("noise", *r)).collect::<imss_core::Result<Vec<_>>>()?)
}

/// The bits of the last `n` scans of a history (`n ≤ 64`).
fn window(n: usize) -> u64 {
    if n >= 64 { u64::MAX } else { (1u64 << n) - 1 }
}

/// χ² quantile at 99.9 % for `dof` degrees of freedom (Wilson–Hilferty; within 1 % for
/// `dof ≥ 2`).
fn chi2_999(dof: usize) -> f64 {
    let k = dof.max(1) as f64;
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + 3.090_232 * a.sqrt()).powi(3)
}

/// The Kalman prediction of a mean and covariance, `$m \leftarrow F m$`,
/// `$P \leftarrow F P F^\top + Q$`, exactly symmetrised.
fn predict_moments<const S: usize>(
    F: &SMatrix<f64, S, S>,
    Q: &SMatrix<f64, S, S>,
    mean: &mut SVector<f64, S>,
    cov: &mut SMatrix<f64, S, S>,
) {
    *mean = F * *mean;
    let P = F * *cov * F.transpose() + Q;
    *cov = (P + P.transpose()) * 0.5;
}
