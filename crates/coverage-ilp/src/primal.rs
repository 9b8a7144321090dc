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

/// Row-weighting local search from a plan below a node (after Gao, Weise & Li's RWLS for set
/// covering, 2015, extended to demands `$k_t$`, costs and groups): below the best plan's cost
/// it swaps a chosen candidate out (the least weighted loss per cost, not the one just added)
/// and a candidate in that serves a random short target (the most weighted gain per cost,
/// sharing no group with the plan, not the one just removed), and raises the weight of every target still short; each time the plan covers
/// everything it is the new best, and the candidate of least loss leaves.
///
/// The search is resumable: [`LocalSearch::run`] continues it for a number of iterations, so
/// that the branch and bound can give it a share of its time. The losses and gains are kept
/// up to date as the plan changes ([`Scores`]), so that an iteration costs the rows of the two
/// candidates it moves, not a pass over every candidate.
pub(crate) struct LocalSearch {
    node: Node,
    state: Scores,
    /// The cost to beat.
    upper: f64,
    last_in: usize,
    last_out: usize,
    stream: Stream,
}

impl LocalSearch {
    /// The search below `node` from the plan `x` (its candidates fixed out dropped, those
    /// fixed in added), for plans cheaper than `upper`.
    pub(crate) fn new(p: &Problem, node: Node, x: &[bool], upper: f64) -> Self {
        let x: Vec<bool> = x.iter().zip(&node.fix).map(|(&x, f)| *f == Fix::One || (x && *f == Fix::Free)).collect();
        let state = Scores::of(p, &node, &x);
        Self {
            node,
            state,
            upper,
            last_in: usize::MAX,
            last_out: usize::MAX,
            stream: Stream::new(0x2545_F491_4F6C_DD1D),
        }
    }

    /// `iterations` more steps (fewer when `deadline` passes): the cheapest plan found in them
    /// when it is cheaper than every plan before.
    pub(crate) fn run(&mut self, p: &Problem, iterations: usize, deadline: Instant) -> Option<(f64, Vec<bool>)> {
        let mut found = None;
        let state = &mut self.state;
        for i in 0..iterations {
            if i % 256 == 255 && Instant::now() >= deadline {
                break;
            }
            if state.short.len() == 0 {
                if state.cost < self.upper - 1e-9 {
                    self.upper = state.cost;
                    found = Some((state.cost, state.x.clone()));
                }
                // Below the best again: the candidate of least loss leaves.
                let Some(s) = state.least_loss(p, usize::MAX) else { break };
                state.set(p, s, false);
                self.last_out = s;
                continue;
            }
            if let Some(s) = state.least_loss(p, self.last_in) {
                state.set(p, s, false);
                self.last_out = s;
            }
            let t = state.short.nth((self.stream.next() >> 33) as usize % state.short.len());
            if let Some(s) = state.most_gain(p, &self.node, t, self.last_out) {
                state.set(p, s, true);
                self.last_in = s;
            }
            // Still short after the swap: heavier.
            state.weigh_short(p);
        }
        found
    }

    /// The cost the search must beat.
    pub(crate) fn upper(&self) -> f64 {
        self.upper
    }
}

/// The local search's plan with its weighted scores: per target its cover, weight and whether
/// it is short; per candidate in the plan its loss (the weights of the targets it alone keeps
/// at their demand, `$\sum_{t \in S_s,\ \mathrm{cover}_t \le k_t} w_t$`), per candidate out of it
/// its gain (the weights of the short targets it serves, `$\sum_{t \in S_s,\ \mathrm{cover}_t <
/// k_t} w_t$`).
struct Scores {
    x: Vec<bool>,
    cost: f64,
    tally: Tally,
    weight: Vec<f64>,
    score: Vec<f64>,
    /// The free candidates in the plan.
    chosen: Vec<usize>,
    /// Each candidate's place in `chosen`.
    place: Vec<usize>,
    short: Ranked,
}

impl Scores {
    fn of(p: &Problem, node: &Node, x: &[bool]) -> Self {
        let tally = Tally::of(p, x);
        let mut short = Ranked::new(p.rows.len());
        for t in (0..p.rows.len()).filter(|&t| tally.cover[t] < p.demand[t]) {
            short.insert(t);
        }
        let chosen: Vec<usize> = (0..p.n()).filter(|&s| x[s] && node.fix[s] == Fix::Free).collect();
        let mut place = vec![usize::MAX; p.n()];
        for (i, &s) in chosen.iter().enumerate() {
            place[s] = i;
        }
        let mut state = Self {
            x: x.to_vec(),
            cost: p.cost_of(x),
            tally,
            weight: vec![1.0; p.rows.len()],
            score: vec![0.0; p.n()],
            chosen,
            place,
            short,
        };
        for s in 0..p.n() {
            state.score[s] = state.rescore(p, s);
        }
        state
    }

    /// Whether target `t` counts in the score of a candidate in the plan (`on`) or out of it.
    fn counts(&self, p: &Problem, t: usize, on: bool) -> bool {
        if on { self.tally.cover[t] <= p.demand[t] } else { self.tally.cover[t] < p.demand[t] }
    }

    /// `s`'s score from its targets.
    fn rescore(&self, p: &Problem, s: usize) -> f64 {
        let on = self.x[s];
        p.cols[s].iter().map(|&t| t as usize).filter(|&t| self.counts(p, t, on)).map(|t| self.weight[t]).sum()
    }

    /// Puts the free candidate `s` into the plan (`on`) or takes it out, with every score its
    /// targets' new covers change.
    fn set(&mut self, p: &Problem, s: usize, on: bool) {
        for &t in &p.cols[s] {
            let t = t as usize;
            let before: [bool; 2] = [self.counts(p, t, false), self.counts(p, t, true)];
            if on {
                self.tally.cover[t] += 1
            } else {
                self.tally.cover[t] -= 1
            }
            let after: [bool; 2] = [self.counts(p, t, false), self.counts(p, t, true)];
            if before != after {
                for &o in &p.rows[t] {
                    let o = o as usize;
                    let i = usize::from(self.x[o]);
                    if o != s && before[i] != after[i] {
                        self.score[o] += if after[i] { self.weight[t] } else { -self.weight[t] };
                    }
                }
            }
            if before[0] != after[0] {
                if after[0] { self.short.insert(t) } else { self.short.remove(t) }
            }
        }
        for &g in &p.in_groups[s] {
            if on { self.tally.used[g as usize] += 1 } else { self.tally.used[g as usize] -= 1 }
        }
        self.x[s] = on;
        if on {
            self.cost += p.cost[s];
            self.place[s] = self.chosen.len();
            self.chosen.push(s);
        } else {
            self.cost -= p.cost[s];
            let i = self.place[s];
            self.chosen.swap_remove(i);
            if let Some(&moved) = self.chosen.get(i) {
                self.place[moved] = i;
            }
            self.place[s] = usize::MAX;
        }
        self.score[s] = self.rescore(p, s);
    }

    /// The chosen free candidate of least loss per cost other than `avoid` (the lowest index
    /// among equals).
    fn least_loss(&self, p: &Problem, avoid: usize) -> Option<usize> {
        let ratio = |s: usize| self.score[s] / p.cost[s].max(1e-9);
        self.chosen
            .iter()
            .copied()
            .filter(|&s| s != avoid)
            .min_by(|&a, &b| ratio(a).total_cmp(&ratio(b)).then(a.cmp(&b)))
    }

    /// The free candidate out of the plan that serves `t` with the most gain per cost, is not
    /// `avoid` and shares no group with the plan (the lowest index among equals).
    fn most_gain(&self, p: &Problem, node: &Node, t: usize, avoid: usize) -> Option<usize> {
        let ratio = |s: usize| self.score[s] / p.cost[s].max(1e-9);
        p.rows[t]
            .iter()
            .map(|&s| s as usize)
            .filter(|&s| !self.x[s] && node.fix[s] == Fix::Free && s != avoid)
            .filter(|&s| p.in_groups[s].iter().all(|&g| self.tally.used[g as usize] == 0))
            .max_by(|&a, &b| ratio(a).total_cmp(&ratio(b)).then(b.cmp(&a)))
    }

    /// Raises the weight of every short target by one, and with it every score that counts it
    /// (a short target counts for every candidate that covers it, in the plan or out).
    fn weigh_short(&mut self, p: &Problem) {
        for &t in self.short.members() {
            self.weight[t] += 1.0;
            for &o in &p.rows[t] {
                self.score[o as usize] += 1.0;
            }
        }
    }
}

/// A set of targets that gives its `i`-th smallest member in logarithmic time (a Fenwick tree
/// of memberships): the local search draws a short target by its rank among the short ones.
struct Ranked {
    tree: Vec<u32>,
    member: Vec<bool>,
    /// The members in no order, and each member's place there.
    list: Vec<usize>,
    place: Vec<usize>,
}

impl Ranked {
    fn new(size: usize) -> Self {
        Self { tree: vec![0; size + 1], member: vec![false; size], list: Vec::new(), place: vec![usize::MAX; size] }
    }

    fn len(&self) -> usize {
        self.list.len()
    }

    fn add(&mut self, t: usize, on: bool) {
        if self.member[t] == on {
            return;
        }
        self.member[t] = on;
        if on {
            self.place[t] = self.list.len();
            self.list.push(t);
        } else {
            let i = self.place[t];
            self.list.swap_remove(i);
            if let Some(&moved) = self.list.get(i) {
                self.place[moved] = i;
            }
        }
        let mut i = t + 1;
        while i < self.tree.len() {
            if on {
                self.tree[i] += 1
            } else {
                self.tree[i] -= 1
            }
            i += i & i.wrapping_neg();
        }
    }

    fn insert(&mut self, t: usize) {
        self.add(t, true);
    }

    fn remove(&mut self, t: usize) {
        self.add(t, false);
    }

    /// The member of rank `i` (from 0; `i < len`).
    fn nth(&self, i: usize) -> usize {
        let mut pos = 0;
        let mut left = i as u32 + 1;
        let mut step = (self.tree.len() - 1).next_power_of_two();
        while step > 0 {
            let next = pos + step;
            if next < self.tree.len() && self.tree[next] < left {
                pos = next;
                left -= self.tree[next];
            }
            step >>= 1;
        }
        pos
    }

    /// The members, in no particular order.
    fn members(&self) -> &[usize] {
        &self.list
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The scores kept up to date equal the scores computed afresh, the short set is the
    /// targets below their demand (its ranks in increasing order), and the plans found are
    /// feasible and cheaper than the start.
    #[test]
    fn local_search_keeps_its_scores_and_finds_cheaper_plans() {
        let inst = crate::presets::scaling(5.0, 2, 2).expect("a preset");
        let p = Problem::new(&inst);
        let start = vec![true; p.n()];
        let everything = p.cost_of(&start);
        let mut ls = LocalSearch::new(&p, Node::root(&p), &start, everything);
        let deadline = Instant::now() + std::time::Duration::from_secs(60);
        let mut last = everything;
        for _ in 0..20 {
            if let Some((cost, x)) = ls.run(&p, 500, deadline) {
                assert!(cost < last && p.feasible(&x) && (p.cost_of(&x) - cost).abs() < 1e-9);
                last = cost;
            }
            let st = &ls.state;
            for s in 0..p.n() {
                assert_eq!(st.score[s], st.rescore(&p, s), "candidate {s}");
            }
            let short: Vec<usize> = (0..p.rows.len()).filter(|&t| st.tally.cover[t] < p.demand[t]).collect();
            let ranked: Vec<usize> = (0..st.short.len()).map(|i| st.short.nth(i)).collect();
            assert_eq!(ranked, short);
            assert!((st.cost - p.cost_of(&st.x)).abs() < 1e-9);
        }
        assert!(last < everything);
    }
}
