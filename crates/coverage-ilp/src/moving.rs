//! Moving cameras (Paper V): the stereo pairs ride the rail and follow the people, so a few
//! pairs can cover a whole path that a fixed plan would need many more for. The plan keeps
//! coverage at every step while minimising the rail movement between steps (the thesis's
//! camera-movement constraint).
//!
//! The number of physical pairs is `$N = \max_t n_t$`, the largest per-step optimum. Step 0
//! installs an optimal plan of that step (padded to `$N$` with pairs from later steps' optima).
//! Each later step solves an assignment ILP: `$y_{js} = 1$` when physical pair `$j$` takes
//! candidate `$s$` (the candidates covering some target of the step, plus where the pairs stand),
//! ```math
//! \min \sum_{j,s} m_{js}\, y_{js} \quad\text{s.t.}\quad \sum_s y_{js} = 1\ \forall j,\quad
//! \sum_j y_{js} \le 1\ \forall s,\quad \sum_{s \ni t} \sum_j y_{js} \ge k\ \forall t,\quad
//! \sum_{s \in G} \sum_j y_{js} \le 1\ \forall G,
//! ```
//! where `$m_{js}$` is the rail distance both cameras of pair `$j$` travel to reach `$s$` (the
//! better of the two ways of matching cameras to mounts). Pan and tilt changes are free; pairs
//! passing each other on the rail are not modelled.

use good_lp::{Expression, ProblemVariables, constraint, variable};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::instance::{Built, Planner};
use crate::presets::Position;
use crate::rail::{Mount, StereoCandidate};
use crate::solve::{Milp, SolveConfig, Status, run, solve_with};

/// One step of a moving-camera plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MovingStep {
    /// The step's instance (its targets only; the same mounts and candidates at every step).
    pub built: Built,
    /// The candidate each physical pair holds at this step.
    pub pairs: Vec<usize>,
    /// The rail distance travelled into this step (m).
    pub movement: f64,
    /// The fewest pairs that could cover this step alone.
    pub minimum: usize,
}

/// A plan for a sequence of person positions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MovingPlan {
    /// The steps.
    pub steps: Vec<MovingStep>,
    /// Total rail movement (m).
    pub movement: f64,
}

impl MovingPlan {
    /// The number of physical pairs.
    pub fn pairs(&self) -> usize {
        self.steps.first().map_or(0, |s| s.pairs.len())
    }
}

impl Planner {
    /// The rail distance both cameras travel to move a pair from candidate `a` to `b`.
    pub fn pair_movement(&self, mounts: &[Mount], a: &StereoCandidate, b: &StereoCandidate) -> f64 {
        let (first, second) = self.pair_travel(mounts, a, b);
        first + second
    }

    /// The rail distance each camera of a pair travels from candidate `a` to `b`, with the
    /// cameras matched to `b`'s mounts the way that travels least in all.
    pub fn pair_travel(&self, mounts: &[Mount], a: &StereoCandidate, b: &StereoCandidate) -> (f64, f64) {
        let d = |i: usize, j: usize| self.rail.distance(&self.space, &mounts[i], &mounts[j]);
        let straight = (d(a.mounts.0, b.mounts.0), d(a.mounts.1, b.mounts.1));
        let crossed = (d(a.mounts.0, b.mounts.1), d(a.mounts.1, b.mounts.0));
        if straight.0 + straight.1 <= crossed.0 + crossed.1 { straight } else { crossed }
    }

    /// The least rail movement that takes pairs standing at `from` to any arrangement holding
    /// every candidate of `to` (pairs not needed stay where they are), by enumeration of the
    /// assignments; `None` when `to` has more candidates than there are pairs or more than 8
    /// pairs are involved.
    pub fn replan_movement(&self, built: &Built, from: &[usize], to: &[usize]) -> Option<f64> {
        if to.len() > from.len() || from.len() > 8 {
            return None;
        }
        let cands = &built.candidates;
        let mut best = f64::INFINITY;
        let mut used = vec![false; from.len()];
        fn go(
            k: usize,
            to: &[usize],
            cost: f64,
            used: &mut [bool],
            best: &mut f64,
            step: &dyn Fn(usize, usize) -> f64,
        ) {
            if cost >= *best {
                return;
            }
            if k == to.len() {
                *best = cost;
                return;
            }
            for j in 0..used.len() {
                if !used[j] {
                    used[j] = true;
                    go(k + 1, to, cost + step(j, to[k]), used, best, step);
                    used[j] = false;
                }
            }
        }
        let step = |j: usize, s: usize| self.pair_movement(&built.mounts, &cands[from[j]], &cands[s]);
        go(0, to, 0.0, &mut used, &mut best, &step);
        Some(best)
    }

    /// Plans the pairs along `path` (per step, the positions of the people then) with coverage
    /// demand `k`, minimising rail movement.
    ///
    /// # Errors
    /// An empty path; invalid positions; a step no plan can cover
    /// ([`Error::UncoverableStep`]); solver failures.
    pub fn plan_moving(&self, path: &[Vec<Position>], k: u32, opts: &SolveConfig) -> Result<MovingPlan> {
        if path.is_empty() {
            return Err(imss_core::Error::Empty { field: "path" }.into());
        }
        let mut builts = Vec::with_capacity(path.len());
        let mut optima = Vec::with_capacity(path.len());
        for (t, people) in path.iter().enumerate() {
            let built = self.build(self.targets(people)?, k)?;
            let sol = solve_with(&built.instance, opts)?;
            if let Status::Infeasible { uncoverable } = sol.status {
                return Err(Error::UncoverableStep { step: t, targets: uncoverable });
            }
            optima.push(sol.selected);
            builts.push(built);
        }
        let n = optima.iter().map(Vec::len).max().unwrap_or(0);
        let first = &builts[0];
        let mut pairs = optima[0].clone();
        let disjoint = |held: &[usize], s: usize| {
            let c = &first.candidates[s];
            held.iter().all(|&h| {
                let o = &first.candidates[h];
                ![o.mounts.0, o.mounts.1].contains(&c.mounts.0) && ![o.mounts.0, o.mounts.1].contains(&c.mounts.1)
            })
        };
        for s in optima.iter().skip(1).flatten().copied().chain(0..first.candidates.len()) {
            if pairs.len() >= n {
                break;
            }
            if disjoint(&pairs, s) {
                pairs.push(s);
            }
        }
        let minimum = optima[0].len();
        let mut steps = vec![MovingStep { built: builts[0].clone(), pairs: pairs.clone(), movement: 0.0, minimum }];
        for (t, built) in builts.into_iter().enumerate().skip(1) {
            let (next, movement) = match self.follow(&built, &pairs, false, opts)? {
                Some(found) => found,
                None => self
                    .follow(&built, &pairs, true, opts)?
                    .ok_or(Error::UncoverableStep { step: t, targets: vec![] })?,
            };
            pairs = next;
            steps.push(MovingStep { built, pairs: pairs.clone(), movement, minimum: optima[t].len() });
        }
        let movement = steps.iter().map(|s| s.movement).sum();
        Ok(MovingPlan { steps, movement })
    }

    /// One assignment step: where the pairs standing at `held` go to cover `built`'s targets,
    /// choosing among the covering candidates (or, with `all`, every candidate, for when the
    /// idle pairs must make room); `None` when no assignment exists.
    fn follow(
        &self,
        built: &Built,
        held: &[usize],
        all: bool,
        opts: &SolveConfig,
    ) -> Result<Option<(Vec<usize>, f64)>> {
        let inst = &built.instance;
        let mut a = Assignment::new(self, built, held, all);
        for (t, e) in std::mem::take(&mut a.cover).into_iter().enumerate() {
            a.rows.push(constraint!(e >= f64::from(inst.demand.of(t))));
        }
        a.solve(Expression::from(0.0), opts)
    }

    /// Where the pairs standing at `held` go to cover as many of `built`'s targets as they can
    /// (each to its demand), and among such arrangements the one of least rail movement: the
    /// assignment ILP above with the coverage rows made soft,
    /// ```math
    /// \min \sum_{j,s} m_{js}\, y_{js} - W \sum_t w_t\, c_t \quad\text{s.t.}\quad
    /// c_t \le \sum_{s \ni t} \sum_j y_{js},\quad 0 \le c_t \le k_t ,
    /// ```
    /// with `$w_t = 1$` and `$W$` larger than any movement, so coverage comes first (see
    /// [`Planner::retarget_weighted`] for other trade-offs), and a change of
    /// pose that travels nothing (a new pan or tilt) costing [`CHANGE`] metres, so pairs that
    /// need not change stay as they are. This is the step a tracker takes in a loop: the people
    /// it tracks are the targets, and some may be out of reach.
    ///
    /// # Errors
    /// No pairs held; a held index out of range ([`Error::BadInstance`]); more pairs than the
    /// mounts can hold apart ([`Error::NoArrangement`]), or a solver failure.
    pub fn retarget(&self, built: &Built, held: &[usize], opts: &SolveConfig) -> Result<Retarget> {
        // W: more than both cameras of every pair could travel (half the rail loop each).
        let w = 1.0 + held.len() as f64 * self.rail.loop_length(&self.space);
        self.retarget_weighted(built, held, &vec![w; built.instance.targets], opts)
    }

    /// [`Planner::retarget`] with a worth per target, in metres of rail travel: the objective is
    /// `$\sum m_{js} y_{js} - \sum_t w_t c_t$` (`$W = 1$`). A worth above any possible movement
    /// puts a target first; a small one trades coverage against travel (e.g. the tracked
    /// people at 1000 m each and each free-floor point at a few centimetres, so that pairs not
    /// needed for a person keep watching for new ones without wandering for every point).
    ///
    /// # Errors
    /// As [`Planner::retarget`]; weights that are not positive and finite, or not one per
    /// target.
    pub fn retarget_weighted(
        &self,
        built: &Built,
        held: &[usize],
        weights: &[f64],
        opts: &SolveConfig,
    ) -> Result<Retarget> {
        if held.is_empty() {
            return Err(imss_core::Error::Empty { field: "held" }.into());
        }
        if let Some(&s) = held.iter().find(|&&s| s >= built.candidates.len()) {
            return Err(crate::instance::bad("held", format!("candidate {s} of {}", built.candidates.len())));
        }
        let inst = &built.instance;
        if weights.len() != inst.targets {
            return Err(crate::instance::bad(
                "weights",
                format!("{} weights for {} targets", weights.len(), inst.targets),
            ));
        }
        for &w in weights {
            imss_core::check::positive("weights", w)?;
        }
        let mut a = Assignment::new(self, built, held, false);
        a.change = CHANGE;
        let mut reward = Expression::from(0.0);
        for (t, e) in std::mem::take(&mut a.cover).into_iter().enumerate() {
            let c = a.vars.add(variable().min(0.0).max(f64::from(inst.demand.of(t))));
            a.rows.push(constraint!(c <= e));
            reward += weights[t] * c;
        }
        let (pairs, movement) = a.solve(-reward, opts)?.ok_or(Error::NoArrangement { pairs: held.len() })?;
        let mut count = vec![0u32; inst.targets];
        pairs.iter().flat_map(|&s| &inst.covers[s]).for_each(|&t| count[t as usize] += 1);
        let covered = (0..inst.targets).filter(|&t| count[t] >= inst.demand.of(t)).count();
        Ok(Retarget { pairs, movement, covered })
    }
}

/// What [`Planner::retarget`] charges for changing a pair's pose without rail travel (m).
pub const CHANGE: f64 = 1e-3;

/// The outcome of [`Planner::retarget`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Retarget {
    /// The candidate each pair takes, in the order of `held`.
    pub pairs: Vec<usize>,
    /// The rail distance travelled (m).
    pub movement: f64,
    /// Targets covered to their demand.
    pub covered: usize,
}

/// The assignment model shared by [`Planner::plan_moving`]'s steps and [`Planner::retarget`]:
/// `$y_{js}$` binaries, one candidate per pair, one pair per candidate, one pose per mount, and
/// per target the expression of how many chosen candidates cover it.
struct Assignment<'a> {
    planner: &'a Planner,
    built: &'a Built,
    held: &'a [usize],
    pool: Vec<usize>,
    vars: ProblemVariables,
    y: Vec<Vec<good_lp::Variable>>,
    rows: Vec<good_lp::Constraint>,
    cover: Vec<Expression>,
    /// The cost of any change of candidate, on top of the travel.
    change: f64,
}

impl<'a> Assignment<'a> {
    fn new(planner: &'a Planner, built: &'a Built, held: &'a [usize], all: bool) -> Self {
        let inst = &built.instance;
        let mut pool: Vec<usize> = (0..inst.covers.len()).filter(|&s| all || !inst.covers[s].is_empty()).collect();
        pool.extend_from_slice(held);
        pool.sort_unstable();
        pool.dedup();
        let at: std::collections::HashMap<usize, usize> = pool.iter().enumerate().map(|(i, &s)| (s, i)).collect();
        let mut vars = ProblemVariables::new();
        let y: Vec<Vec<good_lp::Variable>> =
            held.iter().map(|_| pool.iter().map(|_| vars.add(variable().binary())).collect()).collect();
        let taken = |i: usize| -> Expression { y.iter().map(|row| row[i]).sum() };
        let mut rows = Vec::new();
        for row in &y {
            let e: Expression = row.iter().copied().sum();
            rows.push(constraint!(e == 1.0));
        }
        for i in 0..pool.len() {
            rows.push(constraint!(taken(i) <= 1.0));
        }
        let mut cover: Vec<Expression> = vec![Expression::from(0.0); inst.targets];
        for (i, &s) in pool.iter().enumerate() {
            for &t in &inst.covers[s] {
                cover[t as usize] += taken(i);
            }
        }
        for g in &inst.conflicts {
            let e: Expression = g.iter().filter_map(|s| at.get(&(*s as usize))).map(|&i| taken(i)).sum();
            rows.push(constraint!(e <= 1.0));
        }
        Self { planner, built, held, pool, vars, y, rows, cover, change: 0.0 }
    }

    /// The movement of pair `j` to candidate `s`.
    fn movement(&self, j: usize, s: usize) -> f64 {
        let c = &self.built.candidates;
        self.planner.pair_movement(&self.built.mounts, &c[self.held[j]], &c[s])
    }

    /// The objective's cost of pair `j` taking candidate `s`.
    fn cost(&self, j: usize, s: usize) -> f64 {
        self.movement(j, s) + if s == self.held[j] { 0.0 } else { self.change }
    }

    /// Solves `movement + extra`; the candidate per pair and the movement, `None` when
    /// infeasible.
    fn solve(mut self, extra: Expression, opts: &SolveConfig) -> Result<Option<(Vec<usize>, f64)>> {
        let objective: Expression = (0..self.held.len())
            .flat_map(|j| self.pool.iter().enumerate().map(move |(i, &s)| (j, i, s)))
            .map(|(j, i, s)| self.cost(j, s) * self.y[j][i])
            .sum::<Expression>()
            + extra;
        let read: Vec<good_lp::Variable> = self.y.iter().flatten().copied().collect();
        let n = self.pool.len();
        let milp = Milp {
            vars: std::mem::take(&mut self.vars),
            objective,
            maximise: false,
            constraints: std::mem::take(&mut self.rows),
            start: None,
            integral_upper: None,
            read,
        };
        let Some((values, _)) = run(opts.backend, milp, opts.time_limit)? else {
            return Ok(None);
        };
        let next: Vec<usize> = (0..self.held.len())
            .map(|j| {
                let row = &values[j * n..(j + 1) * n];
                let i = (0..n).max_by(|&a, &b| row[a].total_cmp(&row[b])).unwrap_or(0);
                self.pool[i]
            })
            .collect();
        let movement = (0..self.held.len()).map(|j| self.movement(j, next[j])).sum();
        Ok(Some((next, movement)))
    }
}
