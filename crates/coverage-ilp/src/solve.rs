//! Solving the covering instance: greedy (the thesis's baseline and our warm start), integer
//! linear programming (our own covering branch and bound by default, `microlp` through `good_lp`,
//! HiGHS with the `highs` feature), a budget variant, and brute force for tiny instances.
//!
//! ```math
//! \min \sum_s c_s x_s \quad\text{s.t.}\quad \sum_{s \ni t} x_s \ge k_t\ \ \forall t,\qquad
//! \sum_{s \in G} x_s \le 1\ \ \forall \text{ mount groups } G,\qquad x_s \in \{0, 1\}.
//! ```

use good_lp::{
    Constraint, Expression, ProblemVariables, ResolutionError, Solution as _, SolverModel, Variable,
    WithInitialSolution, WithMipGap, WithTimeLimit, constraint, variable,
};
use std::time::{Duration, Instant};

use imss_core::{Checked, Validate, check};
use serde::{Deserialize, Serialize};

use crate::branch::{Progress, search};
use crate::error::{Error, Result};
use crate::instance::{Instance, transpose};
use crate::lagrange::Problem;
use crate::presolve::presolve_until;

/// How a solve ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Status {
    /// Proven optimal.
    Optimal,
    /// Feasible, stopped by the time limit, with the relative gap to the LP-relaxation bound.
    Feasible {
        /// `$(\text{objective} - \lceil \text{bound} \rceil) / \text{objective}$`.
        gap: f64,
    },
    /// No plan exists; the targets no candidate set can cover (empty when only the mount
    /// groups of several targets together make it infeasible).
    Infeasible {
        /// Targets with fewer covering candidates than their demand, or (demand up to
        /// [`PACKING_CHECK`]) with no `$k_t$` covering candidates free of a shared mount.
        uncoverable: Vec<usize>,
    },
}

/// A solved plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solution {
    /// How it ended.
    pub status: Status,
    /// Chosen candidates.
    pub selected: Vec<usize>,
    /// Their total cost.
    pub objective: f64,
    /// The greedy plan's cost (`None` when greedy finds none).
    pub greedy: Option<f64>,
    /// A proven lower bound on any plan's cost: the plan's own cost when optimal; else the
    /// LP relaxation's (`good_lp` backends) or the search's lowest open bound
    /// ([`Backend::SetCover`]).
    pub bound: f64,
}

/// The targets that no plan can cover enough: fewer covering candidates than their demand, or
/// (for demands up to [`PACKING_CHECK`]) no `$k_t$` of them free of a shared mount group.
pub(crate) fn uncoverable(inst: &Instance) -> Vec<usize> {
    let rows = transpose(&inst.covers, inst.targets);
    let groups = transpose(&inst.conflicts, inst.covers.len());
    (0..inst.targets)
        .filter(|&t| {
            let k = inst.demand.of(t);
            rows[t].len() < k as usize || (k <= PACKING_CHECK && !packable(&rows[t], &groups, k as usize))
        })
        .collect()
}

/// The largest demand for which the infeasibility diagnosis ([`Status::Infeasible`]) checks
/// the mount groups: a depth-first search for `$k_t$` covering candidates that share no group,
/// cut off after a hundred thousand steps (which counts as found).
pub const PACKING_CHECK: u32 = 3;
/// The packing search's cut-off (steps).
const PACKING_WORK: usize = 100_000;

/// Whether `k` of the candidates `cands` share no group pairwise (depth-first, cut off after
/// [`PACKING_WORK`] steps, which counts as yes).
fn packable(cands: &[u32], groups: &[Vec<u32>], k: usize) -> bool {
    fn clash(groups: &[Vec<u32>], a: u32, b: u32) -> bool {
        groups[a as usize].iter().any(|g| groups[b as usize].contains(g))
    }
    fn dfs(cands: &[u32], groups: &[Vec<u32>], chosen: &mut Vec<u32>, from: usize, k: usize, work: &mut usize) -> bool {
        if chosen.len() == k {
            return true;
        }
        for i in from..cands.len() {
            *work += 1;
            if *work > PACKING_WORK {
                return true;
            }
            if cands.len() - i < k - chosen.len() {
                return false;
            }
            let c = cands[i];
            if chosen.iter().all(|&o| !clash(groups, o, c)) {
                chosen.push(c);
                if dfs(cands, groups, chosen, i + 1, k, work) {
                    return true;
                }
                chosen.pop();
            }
        }
        false
    }
    dfs(cands, groups, &mut Vec::with_capacity(k), 0, k, &mut 0)
}

/// The greedy plan: repeatedly the candidate with the most still-needed coverage per cost,
/// among those whose choice leaves every still-needed target enough unblocked candidates (a
/// one-step look-ahead over the mount conflicts). `None` when it gets stuck.
pub fn greedy(inst: &Instance) -> Option<Vec<usize>> {
    let n = inst.covers.len();
    let mut need: Vec<u32> = (0..inst.targets).map(|t| inst.demand.of(t)).collect();
    let mut blocked = vec![false; n];
    let mut avail = vec![0u32; inst.targets];
    for c in &inst.covers {
        for &t in c {
            avail[t as usize] += 1;
        }
    }
    // The candidates blocked by choosing `s` (its conflict groups, itself included).
    let blocks = |s: usize, blocked: &[bool]| -> Vec<usize> {
        let mut v: Vec<usize> = inst
            .conflicts
            .iter()
            .filter(|g| g.contains(&(s as u32)))
            .flatten()
            .map(|&o| o as usize)
            .filter(|&o| !blocked[o])
            .collect();
        v.push(s);
        v.sort_unstable();
        v.dedup();
        v
    };
    let mut chosen = Vec::new();
    while need.iter().any(|&k| k > 0) {
        let mut order: Vec<(usize, f64)> = (0..n)
            .filter(|&s| !blocked[s])
            .map(|s| {
                (
                    s,
                    inst.covers[s].iter().filter(|&&t| need[t as usize] > 0).count() as f64
                        / inst.cost_of(s).max(1e-12),
                )
            })
            .filter(|(_, g)| *g > 0.0)
            .collect();
        order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let safe = order.iter().map(|&(s, _)| s).find(|&s| {
            let mut lost = vec![0u32; inst.targets];
            for o in blocks(s, &blocked) {
                if o != s {
                    for &t in &inst.covers[o] {
                        lost[t as usize] += 1;
                    }
                }
            }
            let covers_s: Vec<bool> = {
                let mut v = vec![false; inst.targets];
                for &t in &inst.covers[s] {
                    v[t as usize] = true;
                }
                v
            };
            // After choosing s: remaining need ≤ remaining available (excluding s itself).
            (0..inst.targets).all(|t| {
                let still = need[t].saturating_sub(u32::from(covers_s[t]));
                let left = avail[t] - lost[t] - u32::from(covers_s[t]);
                still <= left
            })
        });
        let s = safe.or_else(|| order.first().map(|&(s, _)| s))?;
        for o in blocks(s, &blocked) {
            blocked[o] = true;
            for &t in &inst.covers[o] {
                avail[t as usize] -= 1;
            }
        }
        chosen.push(s);
        for &t in &inst.covers[s] {
            need[t as usize] = need[t as usize].saturating_sub(1);
        }
    }
    Some(chosen)
}

/// The solver of the covering problem.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Backend {
    /// The pure-Rust `microlp` (branch and bound over a dual simplex) through `good_lp`; always
    /// available (the crate's docs compare the three on [`presets::scaling`]).
    ///
    /// [`presets::scaling`]: crate::presets::scaling
    Microlp,
    /// Our own exact covering solver: at the root, Lagrangian bounds by the volume algorithm,
    /// a Lagrangian greedy with exchanges, refining and a row-weighting local search for plans,
    /// and reduced-cost fixing; below it, depth-first branch and bound with the LP's bound at
    /// every node and reliability branching; pure Rust, always available, and the only
    /// backend that reports its progress ([`solve_observed`]). Models that are not covering
    /// problems (the budget variant, the moving pairs' assignment) go to `microlp` under this
    /// choice. The default: the fastest of the three on the scaling family's hardest instances.
    #[default]
    SetCover,
    /// HiGHS (C++, feature `highs`) through `good_lp`, run to a zero relative gap.
    #[cfg(feature = "highs")]
    Highs,
}

impl Backend {
    /// The backend for a general integer program: itself, or `microlp` for [`Backend::SetCover`].
    pub(crate) fn general(self) -> Self {
        match self {
            Self::SetCover => Self::Microlp,
            other => other,
        }
    }
}

/// How [`solve_with`] runs (checked by [`SolveParams::check`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolveParams {
    /// Wall-clock limit of the MIP solve (s).
    pub time_limit: f64,
    /// The solver.
    pub backend: Backend,
    /// Apply [`presolve`](crate::presolve()) reductions first.
    pub presolve: bool,
    /// Start the MIP from greedy's plan and bound it by greedy's cost (the default). Without
    /// it the MIP starts cold, so that its plan is no better than greedy's by construction
    /// (for comparing the two).
    #[serde(default = "warm_by_default")]
    pub warm_start: bool,
}

fn warm_by_default() -> bool {
    true
}

/// Checked solve parameters (from [`SolveParams::check`]); reads as [`SolveParams`].
pub type SolveConfig = Checked<SolveParams>;

impl Default for SolveParams {
    fn default() -> Self {
        Self { time_limit: 60.0, backend: Backend::default(), presolve: true, warm_start: true }
    }
}

impl SolveParams {
    /// The default parameters with another time limit.
    pub fn within(time_limit: f64) -> Self {
        Self { time_limit, ..Self::default() }
    }

    /// Checks the parameters.
    ///
    /// # Errors
    /// A time limit that is not positive or exceeds [`MAX_TIME_LIMIT`].
    pub fn check(self) -> Result<SolveConfig> {
        Checked::new(self)
    }
}

impl Validate for SolveParams {
    type Error = Error;
    fn validate(&self) -> Result<()> {
        check::positive("time_limit", self.time_limit)?;
        check::in_range("time_limit", self.time_limit, 0.0, MAX_TIME_LIMIT)?;
        Ok(())
    }
}

fn model(inst: &Instance, binary: bool) -> (ProblemVariables, Vec<Variable>) {
    let mut vars = ProblemVariables::new();
    let xs = (0..inst.covers.len())
        .map(|_| vars.add(if binary { variable().binary() } else { variable().min(0.0).max(1.0) }))
        .collect();
    (vars, xs)
}

/// Per target, the sum of the variables of the candidates covering it.
fn covering(inst: &Instance, xs: &[Variable]) -> Vec<Expression> {
    let mut out: Vec<Expression> = vec![Expression::from(0.0); inst.targets];
    for (s, c) in inst.covers.iter().enumerate() {
        for &t in c {
            out[t as usize] += xs[s];
        }
    }
    out
}

/// At most one candidate per mount group.
fn conflict_rows(inst: &Instance, xs: &[Variable]) -> Vec<Constraint> {
    inst.conflicts
        .iter()
        .map(|g| {
            let e: Expression = g.iter().map(|&s| xs[s as usize]).sum();
            constraint!(e <= 1.0)
        })
        .collect()
}

fn constraints(inst: &Instance, xs: &[Variable]) -> Vec<Constraint> {
    let covering = covering(inst, xs);
    let mut out: Vec<Constraint> =
        covering.into_iter().enumerate().map(|(t, e)| constraint!(e >= f64::from(inst.demand.of(t)))).collect();
    out.extend(conflict_rows(inst, xs));
    out
}

/// A model ready for a backend.
pub(crate) struct Milp {
    pub(crate) vars: ProblemVariables,
    pub(crate) objective: Expression,
    pub(crate) maximise: bool,
    pub(crate) constraints: Vec<Constraint>,
    pub(crate) start: Option<Vec<(Variable, f64)>>,
    /// When the objective takes only integer values: an upper bound on any incumbent's value,
    /// which lets a relative gap below `$1/U$` prove optimality.
    pub(crate) integral_upper: Option<f64>,
    /// The variables whose values are returned.
    pub(crate) read: Vec<Variable>,
}

/// The values of `read` and whether optimality was proven; `None` when infeasible.
pub(crate) type Outcome = Option<(Vec<f64>, bool)>;

fn run_with<S>(backend: &'static str, mut solver: S, milp: Milp, time_limit: f64) -> Result<Outcome>
where
    S: good_lp::Solver,
    S::Model: SolverModel<Error = ResolutionError> + WithTimeLimit + WithInitialSolution + WithMipGap,
{
    let Milp { vars, objective, maximise, constraints, start, integral_upper, read } = milp;
    let unsolved = if maximise { vars.maximise(objective) } else { vars.minimise(objective) };
    let mut p = solver.create_model(unsolved).with_time_limit(time_limit);
    // An integral objective is optimal once incumbent − bound < 1: stop at that relative gap.
    let integral = integral_upper.filter(|u| *u >= 1.0);
    if let Some(u) = integral {
        p = p.with_mip_gap((0.99 / u) as f32).map_err(|e| Error::Solver { backend, message: e.to_string() })?;
    }
    if let Some(start) = start {
        p = p.with_initial_solution(start);
    }
    for c in constraints {
        p = p.with(c);
    }
    match p.solve() {
        Ok(sol) => {
            let optimal = match sol.status() {
                good_lp::SolutionStatus::Optimal => true,
                good_lp::SolutionStatus::GapLimit => integral.is_some(),
                good_lp::SolutionStatus::TimeLimit => false,
            };
            Ok(Some((read.iter().map(|&v| sol.value(v)).collect(), optimal)))
        }
        Err(ResolutionError::Infeasible) => Ok(None),
        Err(ResolutionError::Other(m)) if m.contains("Time limit") => Err(Error::TimeLimit),
        Err(e) => Err(Error::Solver { backend, message: e.to_string() }),
    }
}

/// Solves `milp` with `backend` within `time_limit` seconds of wall-clock time.
///
/// The solver checks its limit only now and then (microlp not before its first pivots, which
/// on a large instance take seconds), so it runs on its own thread: at the limit, plus
/// [`GRACE`], the call returns [`Error::TimeLimit`] and the thread, told the same limit, ends
/// at its next check.
pub(crate) fn run(backend: Backend, milp: Milp, time_limit: f64) -> Result<Outcome> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(run_now(backend, milp, time_limit));
    });
    match rx.recv_timeout(Duration::from_secs_f64(time_limit) + GRACE) {
        Ok(outcome) => outcome,
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => Err(Error::TimeLimit),
        Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => Err(Error::SolverPanicked),
    }
}

/// How long past its limit a solver may take to answer before its run is abandoned.
pub const GRACE: Duration = Duration::from_millis(100);

fn run_now(backend: Backend, milp: Milp, time_limit: f64) -> Result<Outcome> {
    match backend.general() {
        Backend::SetCover | Backend::Microlp => run_with("microlp", good_lp::microlp, milp, time_limit),
        #[cfg(feature = "highs")]
        Backend::Highs => run_with(
            "highs",
            |p| {
                let mut m = good_lp::highs(p).set_threads(1).set_option("mip_rel_gap", 0.0);
                m.set_verbose(false);
                m
            },
            milp,
            time_limit,
        ),
    }
}

/// The LP-relaxation bound (a lower bound on any plan's cost).
fn relaxation(inst: &Instance, backend: Backend, time_limit: f64) -> Result<f64> {
    let (vars, xs) = model(inst, false);
    let objective: Expression = xs.iter().enumerate().map(|(s, &x)| inst.cost_of(s) * x).sum();
    let milp = Milp {
        vars,
        objective,
        maximise: false,
        constraints: constraints(inst, &xs),
        start: None,
        integral_upper: None,
        read: xs.clone(),
    };
    Ok(match run(backend, milp, time_limit)? {
        Some((x, true)) => x.iter().enumerate().map(|(s, v)| inst.cost_of(s) * v).sum(),
        // A relaxation stopped before its optimum bounds nothing.
        Some((_, false)) => return Err(Error::TimeLimit),
        None => f64::INFINITY,
    })
}

fn cost(inst: &Instance, sel: &[usize]) -> f64 {
    sel.iter().map(|&s| inst.cost_of(s)).sum()
}

/// Minimises the plan's cost by ILP within `time_limit` seconds, warm-started from greedy, with
/// presolve and the default backend (see [`solve_with`]).
///
/// # Errors
/// An invalid instance; a non-positive time limit; a solver failure.
pub fn solve(inst: &Instance, time_limit: f64) -> Result<Solution> {
    solve_with(inst, &SolveParams::within(time_limit).check()?)
}

/// Minimises the plan's cost by ILP: infeasibility is diagnosed first (the targets with fewer
/// covering candidates than their demand), then the instance is presolved (optional), the
/// LP-relaxation bound computed, and the MIP solved warm-started from greedy.
///
/// # Errors
/// An invalid instance; a solver failure.
pub fn solve_with(inst: &Instance, opts: &SolveConfig) -> Result<Solution> {
    solve_observed(inst, opts, &mut |_| {})
}

/// [`solve_with`], with `report` shown the search's progress (incumbent, bound, nodes) at every
/// better plan and about every half second, when the backend is [`Backend::SetCover`] (the
/// `good_lp` backends report nothing while they run).
///
/// # Errors
/// As [`solve_with`].
pub fn solve_observed(inst: &Instance, opts: &SolveConfig, report: &mut dyn FnMut(&Progress)) -> Result<Solution> {
    inst.validate()?;
    // One limit for every phase together: presolve, the relaxation and the MIP.
    let start = Instant::now();
    let deadline = start + Duration::from_secs_f64(opts.time_limit);
    let left = || deadline.saturating_duration_since(Instant::now()).as_secs_f64();
    let missing = uncoverable(inst);
    // Greedy's plan of the original instance: reported, the fallback when the MIP finds no plan
    // in time, and the answer where a time-limited MIP stops above it.
    let greedy_plan = greedy(inst);
    let greedy_cost = greedy_plan.as_ref().map(|sel| cost(inst, sel));
    let infeasible = |uncoverable, bound| Solution {
        status: Status::Infeasible { uncoverable },
        selected: Vec::new(),
        objective: f64::NAN,
        greedy: greedy_cost,
        bound,
    };
    if !missing.is_empty() {
        return Ok(infeasible(missing, f64::INFINITY));
    }
    // Presolve may take a tenth of the limit, the relaxation a third of what is left.
    let reduced = if opts.presolve {
        Some(presolve_until(inst, Some(start + Duration::from_secs_f64(opts.time_limit / 10.0)))?)
    } else {
        None
    };
    let work = reduced.as_ref().map_or(inst, |p| &p.instance);
    let integral = (0..work.covers.len()).all(|s| work.cost_of(s).fract() == 0.0);
    let fallback = |bound: f64| -> Result<Solution> {
        let Some(selected) = greedy_plan.clone() else { return Err(Error::TimeLimit) };
        let value = cost(inst, &selected);
        Ok(Solution {
            status: Status::Feasible { gap: gap(value, bound, integral) },
            selected,
            objective: value,
            greedy: greedy_cost,
            bound,
        })
    };
    if opts.backend == Backend::SetCover {
        let problem = Problem::new(work);
        let start = opts.warm_start.then(|| greedy(work)).flatten().map(|sel| {
            let mut x = vec![false; problem.n()];
            sel.iter().for_each(|&s| x[s] = true);
            (problem.cost_of(&x), x)
        });
        let searched = search(&problem, start, deadline, report);
        let bound = searched.bound.max(dual_bound(work));
        return match (searched.plan, searched.finished) {
            (None, true) => Ok(infeasible(Vec::new(), f64::INFINITY)),
            (None, false) => fallback(bound),
            (Some((_, x)), finished) => {
                let chosen: Vec<usize> = (0..x.len()).filter(|&s| x[s]).collect();
                let selected = reduced.as_ref().map_or_else(|| chosen.clone(), |p| p.lift(&chosen));
                let value = cost(inst, &selected);
                let status =
                    if finished { Status::Optimal } else { Status::Feasible { gap: gap(value, bound, integral) } };
                Ok(Solution {
                    status,
                    selected,
                    objective: value,
                    greedy: greedy_cost,
                    bound: if finished { value } else { bound },
                })
            }
        };
    }
    // Out of time, the bound falls back to a dual-feasible one computed in one pass.
    let grace = GRACE.as_secs_f64();
    let bound = match relaxation(work, opts.backend, (left() / 3.0 - grace).max(1e-3)) {
        Ok(b) => b.max(dual_bound(work)),
        Err(Error::TimeLimit) => dual_bound(work),
        Err(e) => return Err(e),
    };
    if bound == f64::INFINITY {
        return Ok(infeasible(Vec::new(), bound));
    }
    if left() <= 0.0 {
        return fallback(bound);
    }
    let (vars, xs) = model(work, true);
    let objective: Expression = xs.iter().enumerate().map(|(s, &x)| work.cost_of(s) * x).sum();
    let warm = if opts.warm_start { greedy(work) } else { None };
    let upper =
        warm.as_ref().map_or_else(|| (0..work.covers.len()).map(|s| work.cost_of(s)).sum(), |sel| cost(work, sel));
    let start =
        warm.map(|sel| xs.iter().enumerate().map(|(s, &x)| (x, f64::from(u8::from(sel.contains(&s))))).collect());
    let milp = Milp {
        vars,
        objective,
        maximise: false,
        constraints: constraints(work, &xs),
        start,
        integral_upper: integral.then_some(upper),
        read: xs.clone(),
    };
    let (values, optimal) = match run(opts.backend, milp, (left() - grace).max(1e-3)) {
        Ok(Some(v)) => v,
        Ok(None) => return Ok(infeasible(Vec::new(), bound)),
        Err(Error::TimeLimit) => return fallback(bound),
        Err(e) => return Err(e),
    };
    let chosen: Vec<usize> = values.iter().enumerate().filter(|(_, v)| **v > 0.5).map(|(s, _)| s).collect();
    let selected = reduced.as_ref().map_or_else(|| chosen.clone(), |p| p.lift(&chosen));
    let value = cost(inst, &selected);
    // The MIP's plan, or greedy's where it is cheaper (a time-limited MIP may stop above it).
    let (selected, value) = match (greedy_plan, greedy_cost) {
        (Some(plan), Some(g)) if !optimal && g < value => (plan, g),
        _ => (selected, value),
    };
    let status = if optimal { Status::Optimal } else { Status::Feasible { gap: gap(value, bound, integral) } };
    Ok(Solution { status, selected, objective: value, greedy: greedy_cost, bound })
}

/// A lower bound on any plan's cost from a dual-feasible point of the LP relaxation:
/// `$y_t = \min_{s \ni t} c_s / |S_s|$` gives `$\sum_{t \in S_s} y_t \le c_s$` for every
/// candidate, so `$\sum_t k_t y_t$` bounds the optimum (weak duality; the bounds `$x_s \le 1$`
/// and the mount groups only add multipliers that may be 0).
fn dual_bound(inst: &Instance) -> f64 {
    let mut y = vec![f64::INFINITY; inst.targets];
    for (s, c) in inst.covers.iter().enumerate() {
        let share = inst.cost_of(s) / c.len().max(1) as f64;
        for &t in c {
            y[t as usize] = y[t as usize].min(share);
        }
    }
    y.iter().enumerate().filter(|(_, v)| v.is_finite()).map(|(t, v)| f64::from(inst.demand.of(t)) * v).sum()
}

/// The largest time limit accepted (s): a day.
pub const MAX_TIME_LIMIT: f64 = 86_400.0;

/// The proven relative gap of a plan of cost `value` over the lower bound `bound` (rounded up
/// when every cost is `integral`: any plan's cost is then an integer).
pub(crate) fn gap(value: f64, bound: f64, integral: bool) -> f64 {
    let bound = if integral { (bound - 1e-9).ceil() } else { bound };
    if value > 0.0 { (value - bound).max(0.0) / value } else { 0.0 }
}

/// The cheapest plan by enumeration of all subsets (for checking on tiny instances).
///
/// # Errors
/// More than 22 candidates (the enumeration would not finish).
pub fn brute_force(inst: &Instance) -> Result<Option<(f64, Vec<usize>)>> {
    inst.validate()?;
    let n = inst.covers.len();
    if n > 22 {
        return Err(crate::instance::bad("covers", format!("brute force is for at most 22 candidates, not {n}")));
    }
    let mut best: Option<(f64, Vec<usize>)> = None;
    for mask in 0u32..(1u32 << n) {
        let sel: Vec<usize> = (0..n).filter(|s| mask & (1 << s) != 0).collect();
        let cost: f64 = sel.iter().map(|&s| inst.cost_of(s)).sum();
        if best.as_ref().is_some_and(|b| b.0 <= cost) {
            continue;
        }
        if inst.conflicts.iter().any(|g| g.iter().filter(|&&s| mask & (1 << s) != 0).count() > 1) {
            continue;
        }
        let mut have = vec![0u32; inst.targets];
        for &s in &sel {
            for &t in &inst.covers[s] {
                have[t as usize] += 1;
            }
        }
        if (0..inst.targets).all(|t| have[t] >= inst.demand.of(t)) {
            best = Some((cost, sel));
        }
    }
    Ok(best)
}

/// What the budget variant covers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Covered {
    /// The share of targets covered at least once.
    pub share: f64,
    /// The chosen candidates.
    pub selected: Vec<usize>,
    /// Whether the solver proved the share the largest possible (else the time limit stopped it).
    pub optimal: bool,
}

/// The budget variant: the largest share of targets covered (at least once) by at most
/// `budget` candidates, with the default backend.
///
/// # Errors
/// As [`solve`].
pub fn max_coverage(inst: &Instance, budget: usize, time_limit: f64) -> Result<Covered> {
    max_coverage_with(inst, budget, &SolveParams { presolve: false, ..SolveParams::within(time_limit) }.check()?)
}

/// The budget variant with explicit options (`presolve` is ignored: its reductions assume full
/// coverage).
///
/// ```math
/// \max \sum_t y_t \quad\text{s.t.}\quad y_t \le \sum_{s \ni t} x_s,\quad \sum_s x_s \le N,\quad
/// \sum_{s \in G} x_s \le 1,\quad x, y \in \{0, 1\}.
/// ```
///
/// # Errors
/// As [`solve_with`].
pub fn max_coverage_with(inst: &Instance, budget: usize, opts: &SolveConfig) -> Result<Covered> {
    inst.validate()?;
    let (mut vars, xs) = model(inst, true);
    let ys: Vec<Variable> = (0..inst.targets).map(|_| vars.add(variable().binary())).collect();
    let objective: Expression = ys.iter().copied().sum();
    let mut rows: Vec<Constraint> =
        covering(inst, &xs).into_iter().enumerate().map(|(t, e)| constraint!(ys[t] <= e)).collect();
    let total: Expression = xs.iter().copied().sum();
    rows.push(constraint!(total <= budget as f64));
    rows.extend(conflict_rows(inst, &xs));
    let milp = Milp {
        vars,
        objective,
        maximise: true,
        constraints: rows,
        start: None,
        integral_upper: None,
        read: xs.clone(),
    };
    let (values, optimal) =
        run(opts.backend, milp, opts.time_limit)?.ok_or(Error::InfeasibleByConstruction { model: "budget" })?;
    let selected: Vec<usize> = values.iter().enumerate().filter(|(_, v)| **v > 0.5).map(|(s, _)| s).collect();
    let mut hit = vec![false; inst.targets];
    for &s in &selected {
        for &t in &inst.covers[s] {
            hit[t as usize] = true;
        }
    }
    let covered = hit.iter().filter(|h| **h).count();
    Ok(Covered { share: covered as f64 / inst.targets.max(1) as f64, selected, optimal })
}
