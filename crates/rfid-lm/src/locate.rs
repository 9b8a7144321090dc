//! Locating one tag from its readings by Levenberg–Marquardt, with a robust start.
//!
//! The weighted residuals `$r_i(x) = (h_i(x) - \mathrm{RSS}_i)/\sigma_i$` with
//! `$h_i(x) = P_0 - 10 n \log_{10}(\lVert x - a_i\rVert/d_0)$` have the Jacobian
//! ```math
//! \frac{\partial r_i}{\partial x} = -\frac{10 n}{\sigma_i \ln 10}\,\frac{x - a_i}{\lVert x - a_i\rVert^2},
//! ```
//! and the fix's covariance is `$(J^\top J)^{-1}$` at the solution. The cost surface has local
//! minima (from the room centre a plain solve ends in the wrong basin for a share of tags), so
//! the default start tries the RSS-weighted centroid of the readers, the lateration solution
//! and a 3 × 3 grid over the readers' extent, and keeps the lowest cost.

use imss_core::nalgebra::{Const, DVector, Dyn, OMatrix, Point3, SMatrix, SVector};
use imss_core::{ReaderId, RssReading, TagId, check};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::radio::{Layout, PathLoss};
use crate::robust::{Loss, RobustConfig};
use imss_lm::{LeastSquaresProblem, LevenbergMarquardt, Minimization, Termination};

/// The most IRLS rounds of a robust fit (each a Levenberg–Marquardt solve from the last point).
const MAX_IRLS: usize = 50;

/// The tolerance the solves from [`Start::Robust`]'s starts stop at
/// ([`LevenbergMarquardt::coarsened`]): which start leads to the lowest minimum is clear long
/// before that minimum is known to the solver's own tolerances, to which the winner is then
/// solved on. On three ten-minute care-home evenings (18 099 fixes of 11 starts each) this
/// took the fixes' residual evaluations from 3.48 M to 2.79 M, and every fix stayed within
/// 6.6 µm of the full solves' (two beyond 1 µm); at `1e-4`, five fixes ended in another
/// minimum.
pub const COARSE_TOLERANCE: f64 = 1e-6;

/// Where the solver starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start<const N: usize> {
    /// A fixed point (e.g. the room centre): the plain solver.
    Point(SVector<f64, N>),
    /// The readers' centroid weighted by `$10^{\mathrm{RSS}_i / (10 n)}$` (`$\propto 1/d_i$`).
    WeightedCentroid,
    /// Two starts, the weighted centroid and the lateration solution (linear least squares on
    /// the ranges `$\hat d_i = d_0 10^{(P_0 - \mathrm{RSS}_i)/(10 n)}$`), then a `grid`-per-axis
    /// grid of starts over the readers' extent; each solved to [`COARSE_TOLERANCE`], and the
    /// lowest cost's solved on to the solver's own tolerances.
    Robust {
        /// Starts per axis.
        grid: usize,
    },
}

/// A tag position with its covariance and the solver's report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fix<const N: usize> {
    /// The tag.
    pub tag: TagId,
    /// Time of the readings.
    pub time: f64,
    /// Position (the first `N` coordinates).
    pub position: SVector<f64, N>,
    /// Covariance `$(J^\top W J)^{-1}$` of the position (`W = I` for the plain fit), times
    /// [`Fix::inflation`].
    pub covariance: SMatrix<f64, N, N>,
    /// Final cost `$\sum_i \rho(u_i)$` over the readings kept (`$\tfrac12 \sum u_i^2$` for the
    /// plain fit), in units of σ².
    pub cost: f64,
    /// Why the (winning) solve stopped.
    pub termination: Termination,
    /// Solver starts used.
    pub starts: usize,
    /// Readings used (after any rejection).
    pub readings: usize,
    /// Readings rejected as outliers ([`RobustParams::reject_above`](crate::RobustParams::reject_above)).
    #[serde(default)]
    pub rejected: usize,
    /// The factor the covariance was inflated by (1 when the residuals agree with the model;
    /// [`RobustParams::inflate_at`](crate::RobustParams::inflate_at)).
    #[serde(default = "one")]
    pub inflation: f64,
    /// Solving for `z` (`N = 3`) with every reader at one height, no reading tells the two
    /// sides of the readers' plane apart (the mirror image has the same cost): the fix was then
    /// kept on the room's side of it (see [`Localiser`]), an assumption, not a measurement.
    #[serde(default)]
    pub side_assumed: bool,
}

fn one() -> f64 {
    1.0
}

/// Solves for tag positions with a fixed layout.
///
/// A *flat* layout, every reader at one height `h`, cannot tell a tag below its plane from its
/// mirror image above it. Solving for `z` (`N = 3`) without [`Localiser::with_bounds`], the
/// localiser then keeps the tag on the room's side: the readers hang above the room, whose
/// floor is `z = 0`, so `$z \in [0, h]$` (or `$[h, h + 2.5\,\mathrm m]$` for readers at or
/// below the floor). The starts lie there too (the centroid at mid-height, a lateration in
/// `x, y` with `z` from the ranges, the grid over that range), and the fix says so
/// ([`Fix::side_assumed`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Localiser<const N: usize> {
    layout: Layout,
    fixed: Point3<f64>,
    solver: LevenbergMarquardt,
    start: Start<N>,
    bounds: Option<(SVector<f64, N>, SVector<f64, N>)>,
    robust: RobustConfig,
    /// The inflation's χ² quantile at the robust fit's level, by degrees of freedom (one per
    /// reader at most; `None` where there is none to take).
    inflation_quantiles: Vec<Option<f64>>,
}

/// The χ² quantiles `$\chi^2_{1-\alpha}(\nu)$` of `robust`'s inflation for `$\nu$` up to
/// `readers`, formed once (a fix would otherwise invert the χ² distribution each time).
fn inflation_quantiles(robust: &RobustConfig, readers: usize) -> Vec<Option<f64>> {
    (0..=readers)
        .map(|dof| robust.inflate_at.filter(|_| dof > 0).and_then(|a| gmphd::chi2_quantile(1.0 - a, dof).ok()))
        .collect()
}

/// A reader's position and model with the power it measured.
type Observation = (Point3<f64>, PathLoss, f64);

struct RssProblem<'a, const N: usize> {
    obs: &'a [Observation],
    fixed: Point3<f64>,
    /// `$\sqrt{w_i}$` per reading (a round of IRLS); empty for the plain fit.
    sqrt_w: &'a [f64],
}

impl<const N: usize> RssProblem<'_, N> {
    fn point(&self, x: &SVector<f64, N>) -> Point3<f64> {
        let mut p = self.fixed;
        for k in 0..N {
            p[k] = x[k];
        }
        p
    }

    /// The standardised residuals `$u_i = (h_i(x) - \mathrm{RSS}_i)/\sigma_i$`, unweighted.
    fn standardised(&self, x: &SVector<f64, N>) -> Vec<f64> {
        let p = self.point(x);
        self.obs.iter().map(|(a, m, rss)| (m.mean_rss((p - a).norm()) - rss) / m.sigma().max(1e-3)).collect()
    }

    fn weight(&self, i: usize) -> f64 {
        self.sqrt_w.get(i).copied().unwrap_or(1.0)
    }
}

impl<const N: usize> LeastSquaresProblem<Const<N>> for RssProblem<'_, N> {
    fn residual_count(&self) -> usize {
        self.obs.len()
    }
    fn residuals(&self, x: &SVector<f64, N>, r: &mut DVector<f64>) {
        let p = self.point(x);
        for (i, (a, m, rss)) in self.obs.iter().enumerate() {
            r[i] = self.weight(i) * (m.mean_rss((p - a).norm()) - rss) / m.sigma().max(1e-3);
        }
    }
    fn jacobian(&self, x: &SVector<f64, N>, j: &mut OMatrix<f64, Dyn, Const<N>>) {
        let p = self.point(x);
        for (i, (a, m, _)) in self.obs.iter().enumerate() {
            let d = p - a;
            let d2 = d.norm_squared().max(m.min_distance().powi(2));
            let s = -10.0 * self.weight(i) * m.exponent() / (std::f64::consts::LN_10 * m.sigma().max(1e-3) * d2);
            for k in 0..N {
                j[(i, k)] = s * d[k];
            }
        }
    }
}

impl<const N: usize> Localiser<N> {
    /// A localiser for the first `N` coordinates (2: `x, y` at a known tag height; 3: `x, y, z`),
    /// with the robust start.
    ///
    /// # Errors
    /// `N` not 2 or 3; a non-finite tag height.
    pub fn new(layout: Layout, tag_height: f64) -> Result<Self> {
        if !(2..=3).contains(&N) {
            return Err(imss_core::Error::DimensionMismatch { field: "unknowns", expected: 3, found: N }.into());
        }
        check::finite("tag_height", tag_height)?;
        let robust = RobustConfig::default();
        Ok(Self {
            inflation_quantiles: inflation_quantiles(&robust, layout.readers().len()),
            layout,
            fixed: Point3::new(0.0, 0.0, tag_height),
            solver: LevenbergMarquardt::default(),
            start: Start::Robust { grid: 3 },
            bounds: None,
            robust,
        })
    }

    /// The same localiser with another start.
    #[must_use]
    pub fn with_start(self, start: Start<N>) -> Self {
        Self { start, ..self }
    }

    /// The same localiser searching only inside the box `[lo, hi]` (the room): the fix is the
    /// best position in the room, never a better-fitting one behind a wall.
    ///
    /// # Errors
    /// Non-finite bounds or `hi ≤ lo` on an axis.
    pub fn with_bounds(self, lo: SVector<f64, N>, hi: SVector<f64, N>) -> Result<Self> {
        check::all_finite("bounds", lo.iter().chain(hi.iter()))?;
        for k in 0..N {
            check::positive("bounds.extent", hi[k] - lo[k])?;
        }
        Ok(Self { bounds: Some((lo, hi)), ..self })
    }

    /// The same localiser with a robust fit ([`crate::robust`]): a loss, outlier rejection
    /// and covariance inflation. The default is the plain least-squares fit.
    #[must_use]
    pub fn with_robust(self, robust: RobustConfig) -> Self {
        Self { inflation_quantiles: inflation_quantiles(&robust, self.layout.readers().len()), robust, ..self }
    }

    /// The same localiser with other solver settings.
    #[must_use]
    pub fn with_solver(self, solver: LevenbergMarquardt) -> Self {
        Self { solver, ..self }
    }

    /// The layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    fn observations(&self, readings: &[RssReading]) -> Result<(TagId, f64, Vec<Observation>)> {
        let first = readings.first().ok_or(Error::TooFewReadings { readings: 0, unknowns: N })?;
        let mut obs = Vec::with_capacity(readings.len());
        let mut seen: Vec<ReaderId> = Vec::new();
        for r in readings {
            if r.tag() != first.tag() {
                return Err(imss_core::Error::Invalid {
                    field: "readings",
                    reason: "readings of more than one tag".into(),
                }
                .into());
            }
            if seen.contains(&r.reader()) {
                return Err(imss_core::Error::Invalid {
                    field: "readings",
                    reason: format!("reader {} appears twice", r.reader().0),
                }
                .into());
            }
            seen.push(r.reader());
            let reader = self.layout.reader(r.reader())?;
            obs.push((reader.position, reader.model, r.rss_dbm()));
        }
        if obs.len() < N {
            return Err(Error::TooFewReadings { readings: obs.len(), unknowns: N });
        }
        Ok((first.tag(), first.time(), obs))
    }

    /// The RSS-weighted centroid of the readers that heard the tag.
    fn centroid(obs: &[Observation]) -> SVector<f64, N> {
        let (mut sum, mut w_sum) = (SVector::<f64, N>::zeros(), 0.0);
        for (a, m, rss) in obs {
            let w = 10f64.powf((rss - m.p0()) / (10.0 * m.exponent()));
            sum += SVector::<f64, N>::from_fn(|k, _| a[k]) * w;
            w_sum += w;
        }
        if w_sum > 0.0 && sum.iter().all(|v| v.is_finite()) {
            sum / w_sum
        } else {
            SVector::from_fn(|k, _| obs.iter().map(|o| o.0[k]).sum::<f64>() / obs.len() as f64)
        }
    }

    /// Locates one tag from its readings (one per reader, all of the same tag).
    ///
    /// # Errors
    /// No readings or fewer than `N` ([`Error::TooFewReadings`]); an unknown reader; readings
    /// of several tags or a reader twice.
    pub fn locate(&self, readings: &[RssReading]) -> Result<Fix<N>> {
        let (tag, time, obs) = self.observations(readings)?;
        let problem = RssProblem::<N> { obs: &obs, fixed: self.fixed, sqrt_w: &[] };
        // A flat layout solved for z: the room's side of the readers' plane.
        let side = if self.bounds.is_none() { self.room_side() } else { None };
        let side_box = side.map(|(lo, hi)| {
            let at = |z: f64, inf: f64| SVector::<f64, N>::from_fn(|k, _| if k == 2 { z } else { inf });
            (at(lo, f64::NEG_INFINITY), at(hi, f64::INFINITY))
        });
        let bounds = self.bounds.as_ref().or(side_box.as_ref()).map(|(lo, hi)| (lo, hi));
        let solve = |x0: SVector<f64, N>| self.solver.minimize_in(&problem, x0, bounds);
        // The multi-start's solves stop at coarse tolerances; the winner is solved on to the
        // solver's own.
        let coarse = self.solver.coarsened(COARSE_TOLERANCE);
        let explore = |x0: SVector<f64, N>| coarse.minimize_in(&problem, x0, bounds);
        let centroid = || {
            let mut c = Self::centroid(&obs);
            if let Some((lo, hi)) = side {
                c[2] = 0.5 * (lo + hi);
            }
            c
        };
        let (best, starts) = match self.start {
            Start::Point(p) => (solve(p), 1),
            Start::WeightedCentroid => (solve(centroid()), 1),
            Start::Robust { grid } => {
                let mut first = explore(centroid());
                let mut tried = 1;
                let lateration = match side {
                    Some(range) => self.lateration_flat(&obs, range),
                    None => self.lateration(&obs),
                };
                if let Some(x0) = lateration {
                    let second = explore(x0);
                    tried += 1;
                    if second.cost < first.cost {
                        first = second;
                    }
                }
                let (best, starts) = if grid == 0 {
                    (first, tried)
                } else {
                    let (lo, hi) = self.extent(side);
                    let mut best = first;
                    let mut starts = tried;
                    let levels = grid.max(1);
                    let total = levels.pow(N as u32);
                    for idx in 0..total {
                        let x0 = SVector::<f64, N>::from_fn(|k, _| {
                            let i = (idx / levels.pow(k as u32)) % levels;
                            lo[k] + (hi[k] - lo[k]) * (i as f64 + 0.5) / levels as f64
                        });
                        let s = explore(x0);
                        starts += 1;
                        if s.cost < best.cost {
                            best = s;
                        }
                    }
                    (best, starts)
                };
                (solve(best.x), starts)
            }
        };
        let fit = self.refine(obs, best, bounds)?;
        let covariance = fit
            .information
            .try_inverse()
            .map(|c| c * fit.inflation)
            .unwrap_or_else(|| SMatrix::<f64, N, N>::identity() * f64::INFINITY);
        Ok(Fix {
            tag,
            time,
            position: fit.x,
            covariance,
            cost: fit.cost,
            termination: fit.termination,
            starts,
            readings: fit.readings,
            rejected: fit.rejected,
            inflation: fit.inflation,
            side_assumed: side.is_some(),
        })
    }

    /// The robust part of a fit ([`crate::robust`]), from the plain fit's best solve `plain`:
    /// IRLS under the loss, rejection of the worst reading while beyond the threshold, then the
    /// information `$J^\top W J$`, the cost `$\sum \rho(u_i)$` and the inflation at the end.
    fn refine(
        &self,
        mut obs: Vec<Observation>,
        plain: Minimization<Const<N>>,
        bounds: Option<(&SVector<f64, N>, &SVector<f64, N>)>,
    ) -> Result<Refined<N>> {
        let settings = &*self.robust;
        let loss = settings.loss;
        let (mut x, mut termination) = (plain.x, plain.termination);
        let mut rejected = 0;
        let problem = |obs: &[Observation], sqrt_w: &[f64], x: &SVector<f64, N>| {
            let p = RssProblem::<N> { obs, fixed: self.fixed, sqrt_w };
            self.solver.minimize_in(&p, *x, bounds)
        };
        let residuals = |obs: &[Observation], x: &SVector<f64, N>| {
            RssProblem::<N> { obs, fixed: self.fixed, sqrt_w: &[] }.standardised(x)
        };
        loop {
            if loss != Loss::Squared {
                for _ in 0..MAX_IRLS {
                    let sqrt_w: Vec<f64> = residuals(&obs, &x).iter().map(|&u| loss.weight(u).sqrt()).collect();
                    let next = problem(&obs, &sqrt_w, &x);
                    let moved = (next.x - x).norm();
                    (x, termination) = (next.x, next.termination);
                    if moved <= 1e-9 * (1.0 + x.norm()) {
                        break;
                    }
                }
            }
            let Some(threshold) = settings.reject_above else { break };
            if obs.len() <= N + 1 {
                break;
            }
            let u = residuals(&obs, &x);
            let (worst, size) =
                u.iter().enumerate().fold((0, 0.0), |b, (i, v)| if v.abs() > b.1 { (i, v.abs()) } else { b });
            if size <= threshold {
                break;
            }
            obs.remove(worst);
            rejected += 1;
            let next = problem(&obs, &[], &x);
            (x, termination) = (next.x, next.termination);
        }
        let u = residuals(&obs, &x);
        let w: Vec<f64> = u.iter().map(|&v| loss.weight(v)).collect();
        let sqrt_w: Vec<f64> = w.iter().map(|v| v.sqrt()).collect();
        let mut j = OMatrix::<f64, Dyn, Const<N>>::zeros(obs.len());
        RssProblem::<N> { obs: &obs, fixed: self.fixed, sqrt_w: &sqrt_w }.jacobian(&x, &mut j);
        let chi2: f64 = u.iter().zip(&w).map(|(u, w)| w * u * u).sum();
        let dof = obs.len().saturating_sub(N);
        let quantile = |alpha: f64| match self.inflation_quantiles.get(dof).copied().flatten() {
            Some(q) => Ok(q),
            None => gmphd::chi2_quantile(1.0 - alpha, dof),
        };
        let inflation = match settings.inflate_at {
            Some(alpha) if dof > 0 && chi2 > quantile(alpha)? => {
                // s² on ν = m − N degrees of freedom, and the Student-t's ν/(ν − 2): the
                // covariance of the error when σ² itself is estimated from the residuals.
                let nu = dof as f64;
                chi2 / nu * if dof > 2 { nu / (nu - 2.0) } else { 1.0 }
            }
            _ => 1.0,
        };
        Ok(Refined {
            x,
            information: j.tr_mul(&j),
            cost: u.iter().map(|&v| loss.rho(v)).sum(),
            termination,
            readings: obs.len(),
            rejected,
            inflation,
        })
    }

    /// The readers' common height, when every reader sits within 1 mm of one.
    fn flat_height(&self) -> Option<f64> {
        let rs = self.layout.readers();
        let (lo, hi) =
            rs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(r.position.z), b.max(r.position.z)));
        (hi - lo <= 1e-3).then_some(0.5 * (lo + hi))
    }

    /// Solving for `z` with a flat layout: the `z` range on the room's side of the readers'
    /// plane (see [`Localiser`]).
    fn room_side(&self) -> Option<(f64, f64)> {
        if N != 3 {
            return None;
        }
        let h = self.flat_height()?;
        Some(if h > 0.0 { (0.0, h) } else { (h, h + 2.5) })
    }

    /// The lateration start of a flat layout solved for `z`: the squared-range differences do
    /// not involve `z` (every reader at one height), so they give `x, y` ([`laterate`] in two
    /// unknowns); then `z` from the mean of the ranges' remaining vertical parts, on the room's
    /// side `range`. `None` when the readers are collinear.
    fn lateration_flat(&self, obs: &[Observation], range: (f64, f64)) -> Option<SVector<f64, N>> {
        let xy = laterate::<2>(obs, &self.fixed)?;
        let h = obs[0].0.z;
        let vertical2 = obs.iter().map(|o| range2(o) - (xy.x - o.0.x).powi(2) - (xy.y - o.0.y).powi(2)).sum::<f64>()
            / obs.len() as f64;
        let dz = vertical2.max(0.0).sqrt();
        // Towards the room: down from readers above it, up from readers at or below the floor.
        let z = if range.1 == h { h - dz } else { h + dz };
        let z = z.clamp(range.0, range.1);
        let x = SVector::<f64, N>::from_fn(|k, _| match k {
            0 => xy.x,
            1 => xy.y,
            _ => z,
        });
        x.iter().all(|v| v.is_finite()).then_some(x)
    }

    /// The lateration start ([`laterate`] in the `N` unknowns).
    fn lateration(&self, obs: &[Observation]) -> Option<SVector<f64, N>> {
        laterate::<N>(obs, &self.fixed)
    }

    /// The search box: the bounds if set, else the readers' bounding box, its `z` range the
    /// room's `side` of a flat layout when there is one ([`Localiser::room_side`]).
    fn extent(&self, side: Option<(f64, f64)>) -> (SVector<f64, N>, SVector<f64, N>) {
        if let Some(b) = self.bounds {
            return b;
        }
        let rs = self.layout.readers();
        let lo = SVector::<f64, N>::from_fn(|k, _| rs.iter().map(|r| r.position[k]).fold(f64::INFINITY, f64::min));
        let hi = SVector::<f64, N>::from_fn(|k, _| rs.iter().map(|r| r.position[k]).fold(f64::NEG_INFINITY, f64::max));
        // A flat layout (all readers at one height) solved for z: the room's side of them.
        if let Some((a, b)) = side {
            let lo = SVector::from_fn(|k, _| if k == 2 { a } else { lo[k] });
            let hi = SVector::from_fn(|k, _| if k == 2 { b } else { hi[k] });
            return (lo, hi);
        }
        // Readers on one line in a coordinate still need an extent in it.
        let hi = SVector::from_fn(|k, _| if hi[k] - lo[k] < 1e-6 { lo[k] + 1.0 } else { hi[k] });
        (lo, hi)
    }
}

/// A fit after its robust part ([`Localiser::refine`]).
struct Refined<const N: usize> {
    x: SVector<f64, N>,
    information: SMatrix<f64, N, N>,
    cost: f64,
    termination: Termination,
    readings: usize,
    rejected: usize,
    inflation: f64,
}

/// The squared range of an observation, from the inverted path loss:
/// `$\hat d^2 = \big(d_0 10^{(P_0 - \mathrm{RSS})/(10 n)}\big)^2$`.
fn range2((_, m, rss): &Observation) -> f64 {
    (m.d0() * 10f64.powf((m.p0() - rss) / (10.0 * m.exponent()))).powi(2)
}

/// Lateration in the first `M` coordinates: the linear least-squares position from the
/// differences of the squared-range equations, the coordinates beyond `M` known (`fixed`) and
/// moved to the right-hand side. `None` when there are too few readers or they are collinear
/// in the unknowns.
fn laterate<const M: usize>(obs: &[Observation], fixed: &Point3<f64>) -> Option<SVector<f64, M>> {
    if obs.len() <= M {
        return None;
    }
    let (a0, d0) = (obs[0].0, range2(&obs[0]));
    let (mut ata, mut atb) = (SMatrix::<f64, M, M>::zeros(), SVector::<f64, M>::zeros());
    for o in &obs[1..] {
        let a = o.0;
        let row = SVector::<f64, M>::from_fn(|k, _| 2.0 * (a[k] - a0[k]));
        // ‖a‖² − ‖a0‖² − (d² − d0²), minus the known coordinates' share.
        let mut rhs = a.coords.norm_squared() - a0.coords.norm_squared() - (range2(o) - d0);
        for k in M..3 {
            rhs -= 2.0 * (a[k] - a0[k]) * fixed[k];
        }
        ata += row * row.transpose();
        atb += row * rhs;
    }
    let x = ata.try_inverse()? * atb;
    x.iter().all(|v| v.is_finite()).then_some(x)
}
