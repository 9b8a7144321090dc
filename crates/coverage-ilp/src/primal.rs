//! The primal heuristic: a Lagrangian greedy with redundancy removal (after Caprara, Fischetti
//! & Toth 1999).
//!
//! From multipliers `$u$`, each free candidate `$s$` not blocked by a chosen one's group is
//! scored by its reduced cost over the targets it still serves, `$\gamma_s = c_s - \sum_{t \in
//! S_s,\, n_t > 0} u_t$`, and the number of them, `$\mu_s$`: `$\gamma_s / \mu_s$` when
//! `$\gamma_s > 0$`, `$\gamma_s \mu_s$` otherwise; the lowest score is taken, provided every
//! target still in need keeps enough unblocked candidates (a one-step look-ahead over the
//! groups). The plan is then pruned: chosen candidates, the costliest first, are dropped while
//! the rest still meet every demand, and improved by exchanges of two chosen candidates for one
//! cheaper candidate ([`exchange`]). The root's best plan is then the start of a row-weighting
//! local search ([`local_search`]).

use std::time::Instant;

use crate::lagrange::{Fix, Node, Problem};

/// A plan built from multipliers `u` below `node`, with its cost; `None` when the greedy gets
/// stuck or `deadline` passes.
pub(crate) fn greedy(p: &Problem, node: &Node, u: &[f64], deadline: Instant) -> Option<(f64, Vec<bool>)> {
    let n = p.n();
    let mut need = node.need.clone();
    let mut x: Vec<bool> = node.fix.iter().map(|f| *f == Fix::One).collect();
    let mut blocked: Vec<bool> = node.fix.iter().map(|f| *f != Fix::Free).collect();
    // Unblocked candidates per target.
    let mut avail: Vec<u32> =
        p.rows.iter().map(|r| r.iter().filter(|&&s| !blocked[s as usize]).count() as u32).collect();
    let mut left: usize = need.iter().filter(|&&k| k > 0).count();
    while left > 0 {
        if Instant::now() >= deadline {
            return None;
        }
        let mut order: Vec<(f64, usize)> = (0..n)
            .filter(|&s| !blocked[s])
            .filter_map(|s| {
                let mut gamma = p.cost[s];
                let mut mu = 0u32;
                for &t in &p.cols[s] {
                    if need[t as usize] > 0 {
                        gamma -= u[t as usize];
                        mu += 1;
                    }
                }
                (mu > 0).then(|| (if gamma > 0.0 { gamma / f64::from(mu) } else { gamma * f64::from(mu) }, s))
            })
            .collect();
        if order.is_empty() {
            return None;
        }
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        // Choosing s blocks the other members of its groups: every target in need must keep
        // enough unblocked candidates.
        let safe = |s: usize| {
            let mut others: Vec<usize> = p.in_groups[s]
                .iter()
                .flat_map(|&g| p.groups[g as usize].iter().map(|&o| o as usize))
                .filter(|&o| o != s && !blocked[o])
                .collect();
            others.sort_unstable();
            others.dedup();
            let mut lost: Vec<u32> = others.iter().flat_map(|&o| p.cols[o].iter().copied()).collect();
            lost.sort_unstable();
            lost.chunk_by(|a, b| a == b).all(|run| {
                let t = run[0] as usize;
                let mine = u32::from(p.cols[s].contains(&run[0]));
                need[t].saturating_sub(mine) <= avail[t] - run.len() as u32 - mine
            })
        };
        let s = order.iter().map(|&(_, s)| s).find(|&s| safe(s)).unwrap_or(order[0].1);
        x[s] = true;
        let mut block = |o: usize, blocked: &mut Vec<bool>| {
            if !blocked[o] {
                blocked[o] = true;
                for &t in &p.cols[o] {
                    avail[t as usize] -= 1;
                }
            }
        };
        block(s, &mut blocked);
        for &g in &p.in_groups[s] {
            for &o in &p.groups[g as usize] {
                block(o as usize, &mut blocked);
            }
        }
        for &t in &p.cols[s] {
            let k = &mut need[t as usize];
            if *k > 0 {
                *k -= 1;
                if *k == 0 {
                    left -= 1;
                }
            }
        }
        if need.iter().zip(&avail).any(|(&k, &a)| k > a) {
            return None;
        }
    }
    prune(p, node, &mut x);
    Some((p.cost_of(&x), x))
}

/// [`greedy`], then [`exchange`] when the greedy plan comes within `margin` of `upper` (the
/// exchanges cost far more than the greedy, and rarely bring a poor plan below the incumbent).
pub(crate) fn plan(
    p: &Problem,
    node: &Node,
    u: &[f64],
    upper: f64,
    margin: f64,
    deadline: Instant,
) -> Option<(f64, Vec<bool>)> {
    let (cost, mut x) = greedy(p, node, u, deadline)?;
    if cost < upper + margin {
        exchange(p, node, &mut x, deadline);
        prune(p, node, &mut x);
        return Some((p.cost_of(&x), x));
    }
    Some((cost, x))
}

/// Drops chosen free candidates, the costliest first, while every demand stays met.
pub(crate) fn prune(p: &Problem, node: &Node, x: &mut [bool]) {
    let mut have = vec![0u32; p.rows.len()];
    for s in (0..p.n()).filter(|&s| x[s]) {
        for &t in &p.cols[s] {
            have[t as usize] += 1;
        }
    }
    let mut chosen: Vec<usize> = (0..p.n()).filter(|&s| x[s] && node.fix[s] == Fix::Free).collect();
    chosen.sort_by(|&a, &b| p.cost[b].total_cmp(&p.cost[a]).then(p.cols[a].len().cmp(&p.cols[b].len())));
    for s in chosen {
        if p.cols[s].iter().all(|&t| have[t as usize] > p.demand[t as usize]) {
            x[s] = false;
            for &t in &p.cols[s] {
                have[t as usize] -= 1;
            }
        }
    }
}

/// Improves the plan `x` below `node` by exchanges of two chosen free candidates for one
/// cheaper candidate that covers what they alone covered and shares no group with the rest,
/// until none is left (a 2-for-1 local search; the plan stays feasible throughout).
pub(crate) fn exchange(p: &Problem, node: &Node, x: &mut [bool], deadline: Instant) {
    let m = p.rows.len();
    let mut tally = Tally::of(p, x);
    // Per target: how many of the pair cover it, and whether it is short without them.
    let mut hits = vec![0u32; m];
    let mut is_short = vec![false; m];
    'search: loop {
        let chosen: Vec<usize> = (0..p.n()).filter(|&s| x[s] && node.fix[s] == Fix::Free).collect();
        for (i, &a) in chosen.iter().enumerate() {
            if Instant::now() >= deadline {
                return;
            }
            for &b in &chosen[i + 1..] {
                for &t in p.cols[a].iter().chain(&p.cols[b]) {
                    hits[t as usize] += 1;
                }
                let mut short: Vec<u32> = Vec::new();
                for &t in p.cols[a].iter().chain(&p.cols[b]) {
                    let t = t as usize;
                    if !is_short[t] && tally.cover[t] - hits[t] < p.demand[t] {
                        is_short[t] = true;
                        short.push(t as u32);
                    }
                }
                let budget = p.cost[a] + p.cost[b];
                // One more cover must do for each short target, and the newcomer must cover all.
                let one_more =
                    short.iter().all(|&t| tally.cover[t as usize] - hits[t as usize] + 1 >= p.demand[t as usize]);
                let fits = |c: usize| {
                    !x[c]
                        && node.fix[c] == Fix::Free
                        && p.cost[c] < budget - 1e-12
                        && p.cols[c].iter().filter(|&&t| is_short[t as usize]).count() == short.len()
                        && p.in_groups[c].iter().all(|&g| {
                            let freed = u32::from(p.in_groups[a].contains(&g)) + u32::from(p.in_groups[b].contains(&g));
                            tally.used[g as usize] == freed
                        })
                };
                // Both redundant: both go; else the cheapest fitting cover of the first short one.
                let found = match short.first() {
                    None => Some(None),
                    Some(_) if !one_more => None,
                    Some(&t) => p.rows[t as usize]
                        .iter()
                        .map(|&c| c as usize)
                        .filter(|&c| fits(c))
                        .min_by(|&c, &d| p.cost[c].total_cmp(&p.cost[d]))
                        .map(Some),
                };
                for &t in p.cols[a].iter().chain(&p.cols[b]) {
                    hits[t as usize] = 0;
                    is_short[t as usize] = false;
                }
                if let Some(add) = found {
                    for (s, on) in [(a, false), (b, false)].into_iter().chain(add.map(|c| (c, true))) {
                        tally.set(p, x, s, on);
                    }
                    continue 'search;
                }
            }
        }
        break;
    }
}

/// Row-weighting local search from the plan `x` below `node` (after Gao et al.'s RWLS for set
/// covering, 2015, extended to demands `$k_t$`, costs and groups): below the best plan's cost
/// it swaps a chosen candidate out (the least weighted loss per cost, not the one just added)
/// and a candidate in that serves a random short target (the most weighted gain per cost,
/// sharing no group with the plan, not the one just removed), and raises the weight of every
/// target still short; each time the plan covers everything it is the new best, and the
/// candidate of least loss leaves. Returns the best plan found when it is cheaper than `x`.
pub(crate) fn local_search(
    p: &Problem,
    node: &Node,
    x: &[bool],
    iterations: usize,
    deadline: Instant,
) -> Option<(f64, Vec<bool>)> {
    let n = p.n();
    let mut x = x.to_vec();
    let mut tally = Tally::of(p, &x);
    let mut weight = vec![1.0f64; p.rows.len()];
    let mut cost = p.cost_of(&x);
    let start = cost;
    let mut best: Option<(f64, Vec<bool>)> = None;
    let (mut last_in, mut last_out) = (usize::MAX, usize::MAX);
    let mut stream = Stream::new(0x2545_F491_4F6C_DD1D);
    // The weighted loss of taking s out.
    let loss = |s: usize, cover: &[u32], weight: &[f64]| -> f64 {
        p.cols[s].iter().filter(|&&t| cover[t as usize] <= p.demand[t as usize]).map(|&t| weight[t as usize]).sum()
    };
    let out_of = |x: &[bool], cover: &[u32], weight: &[f64], avoid: usize| {
        (0..n).filter(|&s| x[s] && node.fix[s] == Fix::Free && s != avoid).min_by(|&a, &b| {
            let (la, lb) = (loss(a, cover, weight) / p.cost[a].max(1e-9), loss(b, cover, weight) / p.cost[b].max(1e-9));
            la.total_cmp(&lb).then(a.cmp(&b))
        })
    };
    // The targets short of their demand.
    let short_of = |cover: &[u32]| -> Vec<usize> { (0..p.rows.len()).filter(|&t| cover[t] < p.demand[t]).collect() };
    let mut short = short_of(&tally.cover);
    for i in 0..iterations {
        if i % 256 == 255 && Instant::now() >= deadline {
            break;
        }
        if short.is_empty() {
            if cost < best.as_ref().map_or(start, |b| b.0) - 1e-9 {
                best = Some((cost, x.clone()));
            }
            // Below the best again: the candidate of least loss leaves.
            let Some(s) = out_of(&x, &tally.cover, &weight, usize::MAX) else { break };
            tally.set(p, &mut x, s, false);
            cost -= p.cost[s];
            last_out = s;
            short = short_of(&tally.cover);
            continue;
        }
        if let Some(s) = out_of(&x, &tally.cover, &weight, last_in) {
            tally.set(p, &mut x, s, false);
            cost -= p.cost[s];
            last_out = s;
        }
        let cover = &tally.cover;
        let after = short_of(cover);
        let t = after[(stream.next() >> 33) as usize % after.len()];
        let gain = |s: usize| -> f64 {
            p.cols[s].iter().filter(|&&t| cover[t as usize] < p.demand[t as usize]).map(|&t| weight[t as usize]).sum()
        };
        let add = p.rows[t]
            .iter()
            .map(|&s| s as usize)
            .filter(|&s| !x[s] && node.fix[s] == Fix::Free && s != last_out)
            .filter(|&s| p.in_groups[s].iter().all(|&g| tally.used[g as usize] == 0))
            .max_by(|&a, &b| {
                (gain(a) / p.cost[a].max(1e-9)).total_cmp(&(gain(b) / p.cost[b].max(1e-9))).then(b.cmp(&a))
            });
        if let Some(s) = add {
            tally.set(p, &mut x, s, true);
            cost += p.cost[s];
            last_in = s;
        }
        // Still short after the swap: heavier, and the next step's short targets.
        short = short_of(&tally.cover);
        for &t in &short {
            weight[t] += 1.0;
        }
    }
    best
}

/// How many times a plan covers each target and uses each group.
struct Tally {
    cover: Vec<u32>,
    used: Vec<u32>,
}

impl Tally {
    /// The counts of the plan `x`.
    fn of(p: &Problem, x: &[bool]) -> Self {
        let mut tally = Self { cover: vec![0; p.rows.len()], used: vec![0; p.groups.len()] };
        for s in (0..p.n()).filter(|&s| x[s]) {
            tally.count(p, s, true);
        }
        tally
    }

    /// Puts `s` into the plan `x` (`on`) or takes it out, with the counts.
    fn set(&mut self, p: &Problem, x: &mut [bool], s: usize, on: bool) {
        x[s] = on;
        self.count(p, s, on);
    }

    fn count(&mut self, p: &Problem, s: usize, on: bool) {
        for &t in &p.cols[s] {
            if on { self.cover[t as usize] += 1 } else { self.cover[t as usize] -= 1 }
        }
        for &g in &p.in_groups[s] {
            if on { self.used[g as usize] += 1 } else { self.used[g as usize] -= 1 }
        }
    }
}

/// The solver's pseudo-random stream (Knuth's MMIX linear congruential generator), fixed so
/// that a solve gives the same plan every run.
pub(crate) struct Stream(u64);

impl Stream {
    /// The stream from `seed`.
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next state.
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        self.0
    }
}
