//! Branch and bound for covering problems: the exact solver of [`Backend::SetCover`].
//!
//! **The root.** A long subgradient ascent of the Lagrangian ([`crate::lagrange`]) bounds the
//! problem, with the primal heuristic ([`crate::primal`]) run every few steps, refining around
//! the best plan, and the row-weighting local search ([`primal::LocalSearch`]); reduced-cost
//! fixing against the incumbent then removes candidates for good.
//!
//! **The nodes.** Below the root every node is bounded by its LP relaxation ([`crate::lp`]),
//! re-solved by the dual simplex from its parent's basis after one fixing. The search is depth
//! first, the child with the candidate in first; a node is pruned once its bound reaches the
//! incumbent's cost (less one for integral costs), and a node whose LP optimum is integral
//! holds its subtree's best plan. The candidate to branch on is chosen by reliability branching
//! (Achterberg, Koch & Martin 2005): pseudo-costs (Bénichou et al. 1971), the mean gain of a
//! child's bound per unit its LP value moved, ranked by the product score `$\max(\psi^-_s
//! x_s, \epsilon) \max(\psi^+_s (1 - x_s), \epsilon)$`; while a leading candidate's
//! pseudo-costs rest on fewer than [`RELIABLE`] observations a side, both its children's LPs
//! are solved to score it (strong branching), and the chosen candidate's children keep them.
//! The local search continues for a while every few dozen nodes, so that a search that runs
//! long gives a growing share to finding the plan its proof needs. The plan is proven optimal
//! when no node is left; at the time limit the best plan is returned with the lowest bound of
//! the nodes still open.
//!
//! Lagrangian bounds at the nodes (a short ascent from the parent's multipliers, branching on
//! the averaged subproblem solution) were this solver's first search: about a tenth of the
//! LP's time a node, but so much weaker that the scaling family's 10 m, two-tilt, k = 1
//! instance took 38 096 nodes and 253 s to prove with reliability branching, where the LP's
//! bound proves it in 419 nodes (the crate's docs give the times).
//!
//! [`Backend::SetCover`]: crate::Backend::SetCover

use std::time::Instant;

use microlp::Solution;
use serde::{Deserialize, Serialize};

use crate::lagrange::{Ascent, Fix, Multipliers, Node, Problem, Steps, ascend, fix_by_reduced_cost};
use crate::lp::{Relaxation, Solved};
use crate::primal;

/// The state of a running solve, as [`solve_observed`](crate::solve_observed) reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Seconds since the solve began.
    pub elapsed: f64,
    /// The best plan's cost so far (`∞` before the first).
    pub incumbent: f64,
    /// The proven lower bound on any plan's cost.
    pub bound: f64,
    /// Nodes of the search bounded so far.
    pub nodes: usize,
    /// Nodes waiting.
    pub open: usize,
}

/// How the search ended.
#[derive(Debug, Clone)]
pub(crate) struct Searched {
    /// The best plan and its cost.
    pub(crate) plan: Option<(f64, Vec<bool>)>,
    /// The proven lower bound (the plan's cost when optimal; `∞` when no plan exists).
    pub(crate) bound: f64,
    /// Whether the search finished (optimal, or no plan).
    pub(crate) finished: bool,
}

/// The root's ascent (its bound stops improving well within 2000 steps on the scaling family;
/// the 14 m, one-tilt, k = 2 instance reached 4000 steps without a better bound).
const ROOT: Steps = Steps { max: 2000, lambda: 1.0, patience: 40 };
/// Iterations of the root's local search.
const LOCAL_SEARCH: usize = 20_000;
/// The local search continues every this many nodes of the branch and bound, for
/// [`LOCAL_CHUNK`] iterations: on the scaling family's 7 m, two-tilt, k = 2 instance the root
/// finds a plan of 32 and the local search the optimum 31.
const LOCAL_EVERY: usize = 64;
/// Iterations of each continuation of the local search.
const LOCAL_CHUNK: usize = 10_000;
/// Rounds of [`refine`] (24 rounds took 5.4 s on the 14 m, one-tilt, k = 2 instance and found
/// no better plan than 8 do on the scaling family).
const REFINE_ROUNDS: usize = 8;
/// Each refining round's ascent.
const REFINE: Steps = Steps { max: 300, lambda: 0.5, patience: 15 };
/// The root runs the heuristic every this many visits (each visit is ten steps).
const ROOT_HEURISTIC: usize = 2;
/// Candidates scored by strong branching at a node, at most (on the scaling family's 10 m,
/// two-tilt, k = 1 instance 2, 3, 4, 6 and 8 took 771, 733, 419, 527 and 443 nodes, and 4 the
/// least time there and on the 14 m, one-tilt, k = 2 one).
const STRONG_CANDIDATES: usize = 4;
/// Observations a side after which a candidate's pseudo-costs are trusted (with strong
/// branching on eight candidates, two took 406, 380 and 672 nodes on the scaling family's 7 m
/// k = 2, 10 m k = 1 and 14 m k = 2 instances with two, two and one tilts, against one's 384,
/// 444 and 982, and longer on each).
const RELIABLE: u32 = 1;
/// An LP value this far from 0 and 1 is fractional.
const FRACTIONAL: f64 = 1e-6;

/// Finds a cheapest plan of `p`, starting from `start` (a plan, if one is known), until
/// `deadline`; `report` sees the progress at every new plan and about every half second.
pub(crate) fn search(
    p: &Problem,
    start: Option<(f64, Vec<bool>)>,
    deadline: Instant,
    report: &mut dyn FnMut(&Progress),
) -> Searched {
    let began = Instant::now();
    let mut best = start;
    let mut upper = best.as_ref().map_or(p.everything, |(c, _)| *c);
    let mut root = Node::root(p);
    if root.starved(p) {
        return Searched { plan: None, bound: f64::INFINITY, finished: true };
    }
    // The root.
    let mut visits = 0;
    let root_ascent = {
        let best_ref = &mut best;
        let root_ref = &root;
        ascend(p, root_ref, Multipliers::start(p), &mut upper, ROOT, deadline, &mut |m, upper| {
            visits += 1;
            if visits % ROOT_HEURISTIC == 0 {
                offer(p, primal::plan(p, root_ref, &m.u, *upper, f64::INFINITY, deadline), best_ref, upper);
            }
        })
    };
    offer(p, root_ascent.plan.clone(), &mut best, &mut upper);
    offer(p, primal::plan(p, &root, &root_ascent.best.u, upper, f64::INFINITY, deadline), &mut best, &mut upper);
    refine(p, &root, &root_ascent, &mut best, &mut upper, deadline);
    // The local search from the best plan, continued during the branch and bound.
    let mut local = best.as_ref().map(|(c, x)| primal::LocalSearch::new(p, Node::root(p), x, *c));
    if let Some(ls) = local.as_mut()
        && root_ascent.bound < p.prune_at(upper)
    {
        offer(p, ls.run(p, LOCAL_SEARCH, deadline), &mut best, &mut upper);
    }
    let root_bound = root_ascent.bound;
    let mut nodes = 1;
    // The lowest bound over the open nodes, and no higher than the best plan (what the closed
    // nodes hold costs at least as much).
    let progress = |best: &Option<(f64, Vec<bool>)>, bound: f64, nodes: usize, open: usize| {
        let incumbent = best.as_ref().map_or(f64::INFINITY, |(c, _)| *c);
        Progress { elapsed: began.elapsed().as_secs_f64(), incumbent, bound: bound.min(incumbent), nodes, open }
    };
    report(&progress(&best, root_bound, nodes, 0));
    let done = |best: Option<(f64, Vec<bool>)>, nodes: usize, report: &mut dyn FnMut(&Progress)| {
        let bound = best.as_ref().map_or(f64::INFINITY, |(c, _)| *c);
        report(&progress(&best, bound, nodes, 0));
        Searched { plan: best, bound, finished: true }
    };
    let stopped =
        |best: Option<(f64, Vec<bool>)>, bound: f64, nodes: usize, open: usize, report: &mut dyn FnMut(&Progress)| {
            let last = progress(&best, bound, nodes, open);
            report(&last);
            Searched { plan: best, bound: last.bound, finished: false }
        };
    if root_ascent.closed || root_bound >= p.prune_at(upper) {
        return done(best, nodes, report);
    }
    if !fix_by_reduced_cost(p, &mut root, root_ascent.bound, &root_ascent.reduced, upper) || root.starved(p) {
        return done(best, nodes, report);
    }
    // The nodes, depth first.
    let (relax, solved) = Relaxation::new(p, &root, deadline);
    let sol = match solved {
        Solved::Optimal(sol) => sol,
        Solved::Infeasible => return done(best, nodes, report),
        Solved::Interrupted => return stopped(best, root_bound, nodes, 1, report),
    };
    // The lowest bound of the nodes waiting and `current`'s, never below the root's.
    let lowest = |stack: &[Open], current: f64| stack.iter().map(|e| e.parent).fold(current, f64::min).max(root_bound);
    let mut pseudo = PseudoCosts::new(p.n());
    let mut last_report = Instant::now();
    // The root is bounded again, by its LP: it counts once.
    nodes -= 1;
    let mut stack = vec![Open { sol, fix: None, parent: root_bound, made: None }];
    while let Some(open) = stack.pop() {
        if Instant::now() >= deadline {
            let bound = lowest(&stack, open.parent);
            return stopped(best, bound, nodes, stack.len() + 1, report);
        }
        let Open { sol, fix, parent, made } = open;
        if parent >= p.prune_at(upper) {
            continue;
        }
        nodes += 1;
        if nodes % LOCAL_EVERY == 0 {
            // The local search's share; restarted from the incumbent when the search found a
            // better plan than it has.
            if local.as_ref().is_none_or(|ls| ls.upper() > upper)
                && let Some((c, x)) = best.as_ref()
            {
                local = Some(primal::LocalSearch::new(p, Node::root(p), x, *c));
            }
            if let Some(ls) = local.as_mut()
                && offer(p, ls.run(p, LOCAL_CHUNK, deadline), &mut best, &mut upper)
            {
                last_report = Instant::now();
                report(&progress(&best, lowest(&stack, parent), nodes, stack.len()));
            }
        }
        let sol = match fix {
            None => sol,
            Some((s, value)) => match relax.fix(*sol, s, value) {
                Solved::Optimal(sol) => sol,
                Solved::Infeasible => continue,
                Solved::Interrupted => return stopped(best, lowest(&stack, parent), nodes, stack.len() + 1, report),
            },
        };
        let bound = relax.bound(&sol).max(parent);
        if let Some(made) = made {
            pseudo.observe(made, bound - parent);
        }
        if last_report.elapsed().as_secs_f64() >= 0.5 {
            last_report = Instant::now();
            report(&progress(&best, lowest(&stack, bound), nodes, stack.len()));
        }
        if bound >= p.prune_at(upper) {
            continue;
        }
        let x = relax.values(&sol);
        let Some((s, children)) = choose(p, &relax, &sol, &x, bound, upper, &mut pseudo, deadline) else {
            // An integral optimum: the subtree's best plan.
            let plan: Vec<bool> = x.iter().map(|&v| v > 0.5).collect();
            if offer(p, Some((p.cost_of(&plan), plan)), &mut best, &mut upper) {
                last_report = Instant::now();
                report(&progress(&best, lowest(&stack, bound), nodes, stack.len()));
            }
            continue;
        };
        // The candidate out, then in, so that the child with it in is searched first.
        match children {
            Some(children) => {
                for child in children {
                    match child {
                        Solved::Optimal(sol) => stack.push(Open { sol, fix: None, parent: bound, made: None }),
                        Solved::Infeasible => {}
                        Solved::Interrupted => {
                            return stopped(best, lowest(&stack, bound), nodes, stack.len() + 1, report);
                        }
                    }
                }
            }
            None => {
                let made = |up: bool| Some(Made { s, up, moved: if up { 1.0 - x[s] } else { x[s] } });
                stack.push(Open { sol: sol.clone(), fix: Some((s, 0.0)), parent: bound, made: made(false) });
                stack.push(Open { sol, fix: Some((s, 1.0)), parent: bound, made: made(true) });
            }
        }
    }
    done(best, nodes, report)
}

/// A node waiting in the search: its parent's relaxation, the fixing that makes it (none when
/// the relaxation is already its own), its parent's bound and the branching that made it (to
/// be observed in the pseudo-costs).
struct Open {
    sol: Box<Solution>,
    fix: Option<(usize, f64)>,
    parent: f64,
    made: Option<Made>,
}

/// The candidate to branch on at a node whose LP optimum `sol` (bound `bound`) takes the
/// values `x`: the best pseudo-cost score among the fractional values, the leading
/// [`STRONG_CANDIDATES`] of them scored by both children's LPs while their pseudo-costs are not
/// reliable, with the chosen candidate's children when they were solved (down, then up);
/// `None` when no value is fractional.
#[allow(clippy::too_many_arguments)]
fn choose(
    p: &Problem,
    relax: &Relaxation,
    sol: &Solution,
    x: &[f64],
    bound: f64,
    upper: f64,
    pseudo: &mut PseudoCosts,
    deadline: Instant,
) -> Option<(usize, Option<[Solved; 2]>)> {
    let frac = |s: usize| x[s].min(1.0 - x[s]);
    let mut scored: Vec<(f64, usize)> =
        (0..p.n()).filter(|&s| relax.free(s) && frac(s) > FRACTIONAL).map(|s| (pseudo.score(s, x[s]), s)).collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let &(score, s) = scored.first()?;
    let mut chosen = (score, s, None);
    for &(_, s) in scored.iter().take(STRONG_CANDIDATES) {
        if pseudo.reliable(s) || Instant::now() >= deadline {
            continue;
        }
        let children = [relax.fix(sol.clone(), s, 0.0), relax.fix(sol.clone(), s, 1.0)];
        let mut gains = [0.0; 2];
        for (side, (gain, child)) in gains.iter_mut().zip(&children).enumerate() {
            *gain = match child {
                Solved::Optimal(c) => relax.bound(c).max(bound) - bound,
                // No plan on that side: a gain to the threshold (the child is pruned).
                Solved::Infeasible => (p.prune_at(upper) - bound).max(0.0),
                Solved::Interrupted => 0.0,
            };
            let moved = if side == 0 { x[s] } else { 1.0 - x[s] };
            pseudo.observe(Made { s, up: side == 1, moved }, *gain);
        }
        let score = gains[0].max(SCORE_FLOOR) * gains[1].max(SCORE_FLOOR);
        if score > chosen.0 || chosen.1 == s {
            chosen = (score, s, Some(children));
        }
    }
    Some((chosen.1, chosen.2))
}

/// The floor of each side's gain in the product score, so that a side without a gain still
/// orders the candidates by the other.
const SCORE_FLOOR: f64 = 1e-6;

/// A branching: the candidate, the child's side, and how far the side moved its LP value
/// (`$x_s$` down, `$1 - x_s$` up).
#[derive(Debug, Clone, Copy)]
struct Made {
    s: usize,
    up: bool,
    moved: f64,
}

/// Pseudo-costs (Bénichou et al. 1971): per candidate and side, the mean gain of the child's
/// bound over its parent's per unit of its LP value moved.
struct PseudoCosts {
    /// Gain sums per candidate: down, up.
    sum: Vec<[f64; 2]>,
    /// Observations per candidate: down, up.
    count: Vec<[u32; 2]>,
    /// Gain sums and observations over all candidates, per side (the estimate of a candidate
    /// not observed yet).
    total: [(f64, u32); 2],
}

impl PseudoCosts {
    fn new(n: usize) -> Self {
        Self { sum: vec![[0.0; 2]; n], count: vec![[0; 2]; n], total: [(0.0, 0); 2] }
    }

    /// Records a child's bound gain over its parent's.
    fn observe(&mut self, made: Made, gain: f64) {
        if made.moved < 1e-6 {
            return;
        }
        let side = usize::from(made.up);
        let per = gain.max(0.0) / made.moved;
        self.sum[made.s][side] += per;
        self.count[made.s][side] += 1;
        self.total[side].0 += per;
        self.total[side].1 += 1;
    }

    /// The estimated gain per unit of candidate `s` on `side`.
    fn per_unit(&self, s: usize, side: usize) -> f64 {
        let n = self.count[s][side];
        if n > 0 {
            self.sum[s][side] / f64::from(n)
        } else if self.total[side].1 > 0 {
            self.total[side].0 / f64::from(self.total[side].1)
        } else {
            1.0
        }
    }

    /// Whether both sides of `s` rest on [`RELIABLE`] observations.
    fn reliable(&self, s: usize) -> bool {
        self.count[s].iter().all(|&c| c >= RELIABLE)
    }

    /// The product score (Achterberg 2007) of branching on `s` at LP value `x`.
    fn score(&self, s: usize, x: f64) -> f64 {
        let down = self.per_unit(s, 0) * x;
        let up = self.per_unit(s, 1) * (1.0 - x);
        down.max(SCORE_FLOOR) * up.max(SCORE_FLOOR)
    }
}

/// Refining (after Caprara, Fischetti & Toth's column fixing): keeps a share of the
/// incumbent's candidates, those with the lowest reduced costs and a few at random, fixed in,
/// bounds the rest by a short ascent with the heuristic at every visit, and repeats with the
/// share growing from ⅕ to ⅘ over the rounds (a large-neighbourhood search around the best
/// plan).
fn refine(
    p: &Problem,
    root: &Node,
    ascent: &Ascent,
    best: &mut Option<(f64, Vec<bool>)>,
    upper: &mut f64,
    deadline: Instant,
) {
    let mut stream = primal::Stream::new(0x9E37_79B9_7F4A_7C15);
    let mut unit = || (stream.next() >> 11) as f64 / (1u64 << 53) as f64;
    for round in 0..REFINE_ROUNDS {
        if Instant::now() >= deadline || ascent.bound >= p.prune_at(*upper) {
            return;
        }
        let Some((_, plan)) = best.as_ref() else { return };
        let share = 0.2 + 0.6 * round as f64 / (REFINE_ROUNDS - 1) as f64;
        let mut chosen: Vec<(f64, usize)> = (0..p.n())
            .filter(|&s| plan[s] && root.fix[s] == Fix::Free)
            .map(|s| (ascent.reduced[s] + unit() * 0.5, s))
            .collect();
        chosen.sort_by(|a, b| a.0.total_cmp(&b.0));
        let keep = (share * chosen.len() as f64).round() as usize;
        let mut node = root.clone();
        if !chosen.iter().take(keep).all(|&(_, s)| node.include(p, s)) || node.starved(p) {
            continue;
        }
        let found = ascend(p, &node, ascent.best.clone(), upper, REFINE, deadline, &mut |m, upper| {
            offer(p, primal::plan(p, &node, &m.u, *upper, f64::INFINITY, deadline), best, upper);
        });
        offer(p, found.plan, best, upper);
    }
}

/// Keeps `plan` when it is feasible and cheaper than `best`, lowering `upper`; whether it was kept.
fn offer(p: &Problem, plan: Option<(f64, Vec<bool>)>, best: &mut Option<(f64, Vec<bool>)>, upper: &mut f64) -> bool {
    match plan {
        Some((cost, x)) if best.as_ref().is_none_or(|(c, _)| cost < *c) && p.feasible(&x) => {
            *upper = upper.min(cost);
            *best = Some((cost, x));
            true
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pseudo_costs_average_the_gains_per_unit_moved() {
        let mut pc = PseudoCosts::new(3);
        // Before any observation every estimate is one.
        assert_eq!((pc.per_unit(0, 0), pc.per_unit(0, 1)), (1.0, 1.0));
        pc.observe(Made { s: 0, up: false, moved: 0.5 }, 1.0);
        pc.observe(Made { s: 0, up: false, moved: 0.25 }, 1.0);
        pc.observe(Made { s: 1, up: true, moved: 0.5 }, 0.5);
        // Candidate 0 down: 2 and 4 a unit; a negative gain counts as none.
        assert!((pc.per_unit(0, 0) - 3.0).abs() < 1e-12);
        pc.observe(Made { s: 1, up: true, moved: 0.5 }, -1.0);
        assert!((pc.per_unit(1, 1) - 0.5).abs() < 1e-12);
        // Unobserved sides take the mean of the side's observations.
        assert!((pc.per_unit(2, 0) - 3.0).abs() < 1e-12 && (pc.per_unit(0, 1) - 0.5).abs() < 1e-12);
        assert!(!pc.reliable(0) && !pc.reliable(2));
        pc.observe(Made { s: 0, up: true, moved: 0.5 }, 1.0);
        assert!(pc.reliable(0));
        // The product score (candidate 0 up: 2 a unit), and its floor for a side without gain.
        assert!((pc.score(0, 0.5) - (3.0 * 0.5) * (2.0 * 0.5)).abs() < 1e-12, "{}", pc.score(0, 0.5));
        let mut flat = PseudoCosts::new(1);
        flat.observe(Made { s: 0, up: false, moved: 0.5 }, 0.0);
        flat.observe(Made { s: 0, up: true, moved: 0.5 }, 2.0);
        assert!((flat.score(0, 0.5) - SCORE_FLOOR * 2.0).abs() < 1e-15);
        // A move of nothing is not observed.
        flat.observe(Made { s: 0, up: false, moved: 0.0 }, 5.0);
        assert_eq!(flat.count[0][0], 1);
    }
}
