//! Branch and bound over Lagrangian bounds: the exact covering solver of [`Backend::SetCover`].
//!
//! The root's bound comes from a long subgradient ascent ([`crate::lagrange`]), run with the
//! primal heuristic ([`crate::primal`]) every few steps; reduced-cost fixing against the
//! incumbent then removes candidates for good. The search is depth first: at each node a short
//! ascent from its parent's multipliers bounds it, the node is pruned once its bound reaches
//! the incumbent's cost (less one for integral costs), fixings by reduced cost follow, and the
//! node branches on the candidate whose averaged subproblem value is nearest ½, the child with
//! the candidate in first. The row-weighting local search ([`primal::LocalSearch`]) starts from
//! the root's best plan and continues for a while every few dozen nodes, so that a search
//! that runs long gives a growing share to finding the plan its proof needs. The plan is
//! proven optimal when no node is left; at the time limit the best plan is returned with the
//! lowest bound of the nodes still open.
//!
//! [`Backend::SetCover`]: crate::Backend::SetCover

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::lagrange::{Ascent, Fix, Multipliers, Node, Problem, Steps, ascend, fix_by_reduced_cost};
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

/// The root's ascent.
const ROOT: Steps = Steps { max: 4000, lambda: 1.0, patience: 40 };
/// Each node's ascent: short, from the parent's multipliers (150 steps rather than 400 tripled
/// the node rate and proved the scaling family's 7 m, k = 2 instance in 28 s rather than more
/// than 60; with 100 the bounds were too weak to prove it within 60 s).
const NODE: Steps = Steps { max: 150, lambda: 0.3, patience: 10 };
/// Iterations of the root's local search.
const LOCAL_SEARCH: usize = 20_000;
/// The local search continues every this many nodes of the branch and bound, for
/// [`LOCAL_CHUNK`] iterations: about a third of the search's time on the scaling family, where
/// the branch and bound alone did not find the 7 m, k = 2 instance's optimum in 60 s (its
/// proof from there takes 11 s) and the local search did after 142 000 iterations.
const LOCAL_EVERY: usize = 64;
/// Iterations of each continuation of the local search.
const LOCAL_CHUNK: usize = 10_000;
/// Rounds of [`refine`].
const REFINE_ROUNDS: usize = 24;
/// Each refining round's ascent.
const REFINE: Steps = Steps { max: 300, lambda: 0.5, patience: 15 };
/// The root runs the heuristic every this many visits (each visit is ten steps).
const ROOT_HEURISTIC: usize = 2;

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
    let mut nodes = 0;
    let mut last_report = began;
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
    nodes += 1;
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
    if root_ascent.closed || root_bound >= p.prune_at(upper) {
        return done(best, nodes, report);
    }
    if !fix_by_reduced_cost(p, &mut root, root_ascent.bound, &root_ascent.reduced, upper) || root.starved(p) {
        return done(best, nodes, report);
    }
    // Depth first: each entry is a node, its parent's multipliers and its parent's bound.
    let mut stack: Vec<(Node, Multipliers, f64)> = Vec::new();
    // The lowest bound of the nodes waiting and `current`'s, never below the root's.
    let lowest = |stack: &[(Node, Multipliers, f64)], current: f64| {
        stack.iter().map(|e| e.2).fold(current, f64::min).max(root_bound)
    };
    branch(p, root, root_ascent, root_bound, &mut stack, &mut |x| {
        offer(p, Some((p.cost_of(&x), x)), &mut best, &mut upper);
    });
    while let Some((mut node, m, parent)) = stack.pop() {
        if Instant::now() >= deadline {
            stack.push((node, m, parent));
            let last = progress(&best, lowest(&stack, f64::INFINITY), nodes, stack.len());
            report(&last);
            return Searched { plan: best, bound: last.bound, finished: false };
        }
        if parent >= p.prune_at(upper) || node.starved(p) {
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
        let ascent = ascend(p, &node, m, &mut upper, NODE, deadline, &mut |_, _| {});
        let improved = offer(p, ascent.plan.clone(), &mut best, &mut upper)
            | offer(
                p,
                primal::plan(p, &node, &ascent.best.u, upper, 2.0 * p.max_cost, deadline),
                &mut best,
                &mut upper,
            );
        let bound = ascent.bound.max(parent);
        if improved || last_report.elapsed().as_secs_f64() >= 0.5 {
            last_report = Instant::now();
            report(&progress(&best, lowest(&stack, bound), nodes, stack.len()));
        }
        if ascent.closed || bound >= p.prune_at(upper) {
            continue;
        }
        if !fix_by_reduced_cost(p, &mut node, ascent.bound, &ascent.reduced, upper) || node.starved(p) {
            continue;
        }
        branch(p, node, ascent, bound, &mut stack, &mut |x| {
            offer(p, Some((p.cost_of(&x), x)), &mut best, &mut upper);
        });
    }
    done(best, nodes, report)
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

/// Pushes `node`'s two children, with its `ascent`'s multipliers and `bound` (the candidate out,
/// then in, so that the one with it in is searched first); a node with nothing left free is a
/// plan, offered to `leaf`.
fn branch(
    p: &Problem,
    node: Node,
    ascent: Ascent,
    bound: f64,
    stack: &mut Vec<(Node, Multipliers, f64)>,
    leaf: &mut dyn FnMut(Vec<bool>),
) {
    let Ascent { average, reduced, best: m, .. } = ascent;
    let free = (0..p.n()).filter(|&s| node.fix[s] == Fix::Free);
    // The most fractional averaged value; ties (and an integral average) by the most negative
    // reduced cost.
    let pick = free.max_by(|&a, &b| {
        let frac = |s: usize| average[s].min(1.0 - average[s]);
        frac(a).total_cmp(&frac(b)).then(reduced[b].total_cmp(&reduced[a])).then(b.cmp(&a))
    });
    let Some(s) = pick else {
        leaf(node.fix.iter().map(|f| *f == Fix::One).collect());
        return;
    };
    let mut out = node.clone();
    out.exclude(s);
    stack.push((out, m.clone(), bound));
    let mut with = node;
    if with.include(p, s) {
        stack.push((with, m, bound));
    }
}
