//! Solving the covering instance: greedy (the thesis's baseline and our warm start), integer
//! linear programming through `good_lp` (pure-Rust `microlp` by default), a budget variant, and
//! brute force for tiny instances.
//!
//! ```math
//! \min \sum_s c_s x_s \quad\text{s.t.}\quad \sum_{s \ni t} x_s \ge k_t\ \ \forall t,\qquad
//! \sum_{s \in G} x_s \le 1\ \ \forall \text{ mount groups } G,\qquad x_s \in \{0, 1\}.
//! ```

use good_lp::{
    Expression, ProblemVariables, Solution as _, SolverModel, Variable, WithInitialSolution, WithTimeLimit, constraint,
    variable,
};
use imss_core::check;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::instance::Instance;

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
    /// conflicts make it infeasible).
    Infeasible {
        /// Targets with fewer covering candidates than their demand.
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
    /// The LP-relaxation lower bound.
    pub bound: f64,
}

fn uncoverable(inst: &Instance) -> Vec<usize> {
    let mut count = vec![0u32; inst.targets];
    for c in &inst.covers {
        for &t in c {
            count[t as usize] += 1;
        }
    }
    (0..inst.targets).filter(|&t| count[t] < inst.demand.of(t)).collect()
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

fn constraints(inst: &Instance, xs: &[Variable]) -> Vec<good_lp::Constraint> {
    let covering = covering(inst, xs);
    let mut out: Vec<good_lp::Constraint> =
        covering.into_iter().enumerate().map(|(t, e)| constraint!(e >= f64::from(inst.demand.of(t)))).collect();
    for g in &inst.conflicts {
        let e: Expression = g.iter().map(|&s| xs[s as usize]).sum();
        out.push(constraint!(e <= 1.0));
    }
    out
}

/// The LP-relaxation bound (a lower bound on any plan's cost).
fn relaxation(inst: &Instance) -> Result<f64> {
    let (vars, xs) = model(inst, false);
    let objective: Expression = xs.iter().enumerate().map(|(s, &x)| inst.cost_of(s) * x).sum();
    let mut p = vars.minimise(objective.clone()).using(good_lp::microlp);
    for c in constraints(inst, &xs) {
        p = p.with(c);
    }
    match p.solve() {
        Ok(sol) => Ok(sol.eval(&objective)),
        Err(good_lp::ResolutionError::Infeasible) => Ok(f64::INFINITY),
        Err(e) => Err(Error::Solver(e.to_string())),
    }
}

/// Minimises the plan's cost by ILP within `time_limit` seconds, warm-started from greedy.
///
/// # Errors
/// An invalid instance; a non-positive time limit; a solver failure.
pub fn solve(inst: &Instance, time_limit: f64) -> Result<Solution> {
    inst.validate()?;
    check::positive("time_limit", time_limit)?;
    let missing = uncoverable(inst);
    let g = greedy(inst);
    let greedy_cost = g.as_ref().map(|sel| sel.iter().map(|&s| inst.cost_of(s)).sum::<f64>());
    if !missing.is_empty() {
        return Ok(Solution {
            status: Status::Infeasible { uncoverable: missing },
            selected: Vec::new(),
            objective: f64::NAN,
            greedy: greedy_cost,
            bound: f64::INFINITY,
        });
    }
    let bound = relaxation(inst)?;
    let (vars, xs) = model(inst, true);
    let objective: Expression = xs.iter().enumerate().map(|(s, &x)| inst.cost_of(s) * x).sum();
    let mut p = vars.minimise(objective.clone()).using(good_lp::microlp).with_time_limit(time_limit);
    if let Some(sel) = &g {
        p = p.with_initial_solution(xs.iter().enumerate().map(|(s, &x)| (x, if sel.contains(&s) { 1.0 } else { 0.0 })));
    }
    for c in constraints(inst, &xs) {
        p = p.with(c);
    }
    let sol = match p.solve() {
        Ok(s) => s,
        Err(good_lp::ResolutionError::Infeasible) => {
            return Ok(Solution {
                status: Status::Infeasible { uncoverable: Vec::new() },
                selected: Vec::new(),
                objective: f64::NAN,
                greedy: greedy_cost,
                bound,
            });
        }
        Err(e) => return Err(Error::Solver(e.to_string())),
    };
    let selected: Vec<usize> = xs.iter().enumerate().filter(|(_, x)| sol.value(**x) > 0.5).map(|(s, _)| s).collect();
    let value: f64 = selected.iter().map(|&s| inst.cost_of(s)).sum();
    let status = match sol.status() {
        good_lp::SolutionStatus::Optimal => Status::Optimal,
        _ => Status::Feasible { gap: if value > 0.0 { (value - (bound - 1e-9).ceil()).max(0.0) / value } else { 0.0 } },
    };
    Ok(Solution { status, selected, objective: value, greedy: greedy_cost, bound })
}

/// The cheapest plan by enumeration of all subsets (for checking on tiny instances).
///
/// # Errors
/// More than 22 candidates (the enumeration would not finish).
pub fn brute_force(inst: &Instance) -> Result<Option<(f64, Vec<usize>)>> {
    inst.validate()?;
    let n = inst.covers.len();
    if n > 22 {
        return Err(Error::BadInstance(format!("brute force is for at most 22 candidates, not {n}")));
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

/// The budget variant: the largest share of targets covered (at least once) by at most
/// `budget` candidates.
///
/// # Errors
/// As [`solve`].
pub fn max_coverage(inst: &Instance, budget: usize, time_limit: f64) -> Result<(f64, Vec<usize>)> {
    inst.validate()?;
    check::positive("time_limit", time_limit)?;
    let (mut vars, xs) = model(inst, true);
    let ys: Vec<Variable> = (0..inst.targets).map(|_| vars.add(variable().binary())).collect();
    let objective: Expression = ys.iter().copied().sum();
    let mut p = vars.maximise(objective).using(good_lp::microlp).with_time_limit(time_limit);
    let covering = covering(inst, &xs);
    for (t, e) in covering.into_iter().enumerate() {
        p = p.with(constraint!(ys[t] <= e));
    }
    let total: Expression = xs.iter().copied().sum();
    p = p.with(constraint!(total <= budget as f64));
    for g in &inst.conflicts {
        let e: Expression = g.iter().map(|&s| xs[s as usize]).sum();
        p = p.with(constraint!(e <= 1.0));
    }
    let sol = p.solve().map_err(|e| Error::Solver(e.to_string()))?;
    let selected: Vec<usize> = xs.iter().enumerate().filter(|(_, x)| sol.value(**x) > 0.5).map(|(s, _)| s).collect();
    let covered = ys.iter().filter(|y| sol.value(**y) > 0.5).count();
    Ok((covered as f64 / inst.targets.max(1) as f64, selected))
}
