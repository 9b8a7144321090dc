//! The Lagrangian bound of a covering problem with mount groups, and reduced-cost fixing.
//!
//! For `$\min c^\top x$` subject to `$\sum_{s \ni t} x_s \ge k_t$` (targets), `$\sum_{s \in G}
//! x_s \le 1$` (mount groups) and `$x \in \{0,1\}^n$`, both row sets are relaxed with multipliers
//! `$u \ge 0$` and `$v \ge 0$`:
//! ```math
//! L(u, v) = \sum_t k_t u_t - \sum_G v_G + \sum_s \min(0, r_s), \qquad
//! r_s = c_s - \sum_{t \in S_s} u_t + \sum_{G \ni s} v_G,
//! ```
//! a lower bound on every plan's cost for every `$u, v \ge 0$` (weak duality); its maximum over
//! `$u, v$` is the LP relaxation's value. `$L$` is maximised by the volume algorithm (Barahona &
//! Anbil 2000), a subgradient method (Held, Wolfe & Crowder 1974) that steps from the best
//! multipliers along the violation of the averaged subproblem solution `$\bar x \leftarrow
//! \alpha x + (1 - \alpha) \bar x$` (with `$x_s = [r_s < 0]$`): `$g_t = k_t - \sum_{s \ni t}
//! \bar x_s$`, `$h_G = \sum_{s \in G} \bar x_s - 1$`, step `$\lambda (T - L) / \lVert (g, h)
//! \rVert^2$` towards a target `$T$` a little above the bound and never above the incumbent's
//! cost. `$\lambda$` grows by a tenth after an improving step whose new subgradient still points
//! along the step, and shrinks to two thirds after a run of steps without improvement.
//! Components that would push a zero multiplier below zero are dropped from the step
//! (Beasley's projection, 1990). The bound and reduced costs serve the root of the branch and
//! bound ([`crate::branch`]); its nodes are bounded by the LP ([`crate::lp`]).
//!
//! **Reduced-cost fixing**: forcing `$x_s$` against the subproblem's choice raises the bound by
//! `$|r_s|$`, so a candidate with `$L + |r_s|$` at or above the prune threshold takes the
//! subproblem's value in every better plan.

use std::time::Instant;

use crate::instance::transpose;

/// A candidate's state at a node of the search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Fix {
    /// Free.
    Free,
    /// In the plan.
    One,
    /// Out of the plan.
    Zero,
}

/// A covering problem in the solver's form: columns, rows and groups as index lists.
#[derive(Debug, Clone)]
pub(crate) struct Problem {
    /// Cost per candidate.
    pub(crate) cost: Vec<f64>,
    /// Targets per candidate.
    pub(crate) cols: Vec<Vec<u32>>,
    /// Candidates per target.
    pub(crate) rows: Vec<Vec<u32>>,
    /// Demand per target.
    pub(crate) demand: Vec<u32>,
    /// Candidates per mount group.
    pub(crate) groups: Vec<Vec<u32>>,
    /// Mount groups per candidate.
    pub(crate) in_groups: Vec<Vec<u32>>,
    /// Whether every cost is an integer (any plan's cost is then an integer).
    pub(crate) integral: bool,
    /// All costs together, and one: more than any plan costs, the incumbent's cost until a
    /// plan is known (a bound beyond it proves that no plan exists).
    pub(crate) everything: f64,
}

impl Problem {
    /// The solver's form of `inst` (assumed valid).
    pub(crate) fn new(inst: &crate::Instance) -> Self {
        let n = inst.covers.len();
        let cost: Vec<f64> = (0..n).map(|s| inst.cost_of(s)).collect();
        let integral = cost.iter().all(|c| c.fract() == 0.0);
        let mut groups = inst.conflicts.clone();
        groups.extend(triangles(&transpose(&inst.conflicts, n)));
        let everything = cost.iter().sum::<f64>() + 1.0;
        Self {
            everything,
            cost,
            cols: inst.covers.clone(),
            rows: transpose(&inst.covers, inst.targets),
            demand: (0..inst.targets).map(|t| inst.demand.of(t)).collect(),
            in_groups: transpose(&groups, n),
            groups,
            integral,
        }
    }

    /// Number of candidates.
    pub(crate) fn n(&self) -> usize {
        self.cost.len()
    }

    /// The cost of the plan `x`.
    pub(crate) fn cost_of(&self, x: &[bool]) -> f64 {
        x.iter().zip(&self.cost).filter(|(x, _)| **x).map(|(_, c)| c).sum()
    }

    /// The bound at or above which a node cannot hold a plan cheaper than `upper`.
    pub(crate) fn prune_at(&self, upper: f64) -> f64 {
        if self.integral { upper - 1.0 + 1e-6 } else { upper - 1e-9 * upper.abs().max(1.0) }
    }

    /// Whether `x` covers every target enough and respects every group (stopping at the first
    /// short target, which a subproblem's solution usually has).
    pub(crate) fn feasible(&self, x: &[bool]) -> bool {
        let covered = self
            .rows
            .iter()
            .zip(&self.demand)
            .all(|(r, &k)| k == 0 || r.iter().filter(|&&s| x[s as usize]).take(k as usize).count() == k as usize);
        covered && self.groups.iter().all(|g| g.iter().filter(|&&s| x[s as usize]).count() <= 1)
    }
}

/// The clique rows that the mount groups imply beyond themselves: where candidates join the
/// groups `$a, b$`, `$b, c$` and `$a, c$` (two mounts each, as a stereo pair does), any two of
/// them share a group, so at most one of them is chosen. The groups alone allow ½ on each of
/// three such pairs (an odd cycle); the clique row cuts that point off.
fn triangles(in_groups: &[Vec<u32>]) -> Vec<Vec<u32>> {
    use std::collections::BTreeMap;
    let mut pairs: BTreeMap<(u32, u32), Vec<u32>> = BTreeMap::new();
    for (s, gs) in in_groups.iter().enumerate() {
        if let [a, b] = gs[..]
            && a != b
        {
            pairs.entry((a.min(b), a.max(b))).or_default().push(s as u32);
        }
    }
    let mut next: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    for &(a, b) in pairs.keys() {
        next.entry(a).or_default().push(b);
    }
    let mut out = Vec::new();
    for (&(a, b), ab) in &pairs {
        for &c in next.get(&b).map_or(&[][..], |v| &v[..]) {
            if let (Some(bc), Some(ac)) = (pairs.get(&(b, c)), pairs.get(&(a, c))) {
                let mut clique: Vec<u32> = ab.iter().chain(bc).chain(ac).copied().collect();
                clique.sort_unstable();
                out.push(clique);
            }
        }
    }
    out
}

/// A node's view of the problem: its fixings, the demand they leave and the groups still open.
#[derive(Debug, Clone)]
pub(crate) struct Node {
    /// Each candidate's state.
    pub(crate) fix: Vec<Fix>,
    /// Demand left per target after the fixed-in candidates.
    pub(crate) need: Vec<u32>,
    /// Whether a group holds no fixed-in candidate yet (its row is still relaxed).
    pub(crate) open: Vec<bool>,
    /// The cost of the fixed-in candidates.
    pub(crate) fixed_cost: f64,
}

impl Node {
    /// The root: nothing fixed.
    pub(crate) fn root(p: &Problem) -> Self {
        Self { fix: vec![Fix::Free; p.n()], need: p.demand.clone(), open: vec![true; p.groups.len()], fixed_cost: 0.0 }
    }

    /// Fixes `s` out of the plan.
    pub(crate) fn exclude(&mut self, s: usize) {
        if self.fix[s] == Fix::Free {
            self.fix[s] = Fix::Zero;
        }
    }

    /// Fixes `s` into the plan, and every other member of its groups out; `false` when `s`
    /// was fixed out.
    pub(crate) fn include(&mut self, p: &Problem, s: usize) -> bool {
        match self.fix[s] {
            Fix::One => return true,
            Fix::Zero => return false,
            Fix::Free => {}
        }
        self.fix[s] = Fix::One;
        self.fixed_cost += p.cost[s];
        for &t in &p.cols[s] {
            let k = &mut self.need[t as usize];
            *k = k.saturating_sub(1);
        }
        for &g in &p.in_groups[s] {
            self.open[g as usize] = false;
            for &o in &p.groups[g as usize] {
                if o as usize != s {
                    self.exclude(o as usize);
                }
            }
        }
        true
    }

    /// Whether some target's demand exceeds its free candidates (no plan below this node).
    pub(crate) fn starved(&self, p: &Problem) -> bool {
        p.rows
            .iter()
            .zip(&self.need)
            .any(|(r, &k)| k > 0 && r.iter().filter(|&&s| self.fix[s as usize] == Fix::Free).count() < k as usize)
    }
}

/// Multipliers of the target rows (`u`) and the group rows (`v`).
#[derive(Debug, Clone)]
pub(crate) struct Multipliers {
    pub(crate) u: Vec<f64>,
    pub(crate) v: Vec<f64>,
}

impl Multipliers {
    /// The dual-feasible start `$u_t = \min_{s \ni t} c_s / |S_s|$`, `$v = 0$`.
    pub(crate) fn start(p: &Problem) -> Self {
        let u = p
            .rows
            .iter()
            .map(|r| {
                r.iter()
                    .map(|&s| p.cost[s as usize] / p.cols[s as usize].len().max(1) as f64)
                    .fold(f64::INFINITY, f64::min)
            })
            .map(|u| if u.is_finite() { u } else { 0.0 })
            .collect();
        Self { u, v: vec![0.0; p.groups.len()] }
    }
}

/// One evaluation of the Lagrangian at a node.
#[derive(Debug, Clone)]
pub(crate) struct Evaluation {
    /// `$L(u, v)$`.
    pub(crate) bound: f64,
    /// Reduced cost per candidate (meaningful for the free ones).
    pub(crate) reduced: Vec<f64>,
    /// The subproblem's solution (fixed-in candidates included).
    pub(crate) x: Vec<bool>,
}

/// Evaluates `$L$` at `m` for `node` (fixed candidates at their values).
pub(crate) fn evaluate(p: &Problem, node: &Node, m: &Multipliers) -> Evaluation {
    let mut bound = node.fixed_cost;
    for (t, &k) in node.need.iter().enumerate() {
        bound += f64::from(k) * m.u[t];
    }
    for (g, &open) in node.open.iter().enumerate() {
        if open {
            bound -= m.v[g];
        }
    }
    let mut reduced = vec![0.0; p.n()];
    let mut x = vec![false; p.n()];
    for s in 0..p.n() {
        match node.fix[s] {
            Fix::One => x[s] = true,
            Fix::Zero => {}
            Fix::Free => {
                let mut r = p.cost[s];
                for &t in &p.cols[s] {
                    if node.need[t as usize] > 0 {
                        r -= m.u[t as usize];
                    }
                }
                for &g in &p.in_groups[s] {
                    if node.open[g as usize] {
                        r += m.v[g as usize];
                    }
                }
                reduced[s] = r;
                if r < 0.0 {
                    x[s] = true;
                    bound += r;
                }
            }
        }
    }
    Evaluation { bound, reduced, x }
}

/// What an ascent found.
#[derive(Debug, Clone)]
pub(crate) struct Ascent {
    /// The best bound.
    pub(crate) bound: f64,
    /// Its multipliers.
    pub(crate) best: Multipliers,
    /// Its reduced costs.
    pub(crate) reduced: Vec<f64>,
    /// The cheapest plan among the subproblem's solutions that were feasible, with its cost.
    pub(crate) plan: Option<(f64, Vec<bool>)>,
    /// Whether the bound proved the node: it reaches the prune threshold for the incumbent.
    pub(crate) closed: bool,
}

/// Settings of one ascent.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Steps {
    /// The most steps.
    pub(crate) max: usize,
    /// The first step's `$\lambda$`.
    pub(crate) lambda: f64,
    /// Steps without a better bound before `$\lambda$` shrinks to two thirds.
    pub(crate) patience: usize,
}

/// Maximises `$L$` at `node` from `m` by the volume algorithm's steps, stopping at `deadline`,
/// when `$\lambda$` becomes negligible, or when the bound reaches the threshold for `upper`.
/// `visit` sees every ten steps' best multipliers (the primal heuristic runs there) and may
/// lower `upper`.
pub(crate) fn ascend(
    p: &Problem,
    node: &Node,
    m: Multipliers,
    upper: &mut f64,
    steps: Steps,
    deadline: Instant,
    visit: &mut dyn FnMut(&Multipliers, &mut f64),
) -> Ascent {
    let first = evaluate(p, node, &m);
    let mut average: Vec<f64> = first.x.iter().map(|&x| f64::from(u8::from(x))).collect();
    let mut best = Ascent { bound: first.bound, best: m, reduced: first.reduced.clone(), plan: None, closed: false };
    let mut lambda = steps.lambda;
    let mut reds = 0;
    let mut eval = first;
    let (mut g, mut h, mut gn, mut hn) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for step in 0..steps.max {
        // A feasible subproblem solution is a plan.
        if p.feasible(&eval.x) {
            let cost = p.cost_of(&eval.x);
            *upper = upper.min(cost);
            if best.plan.as_ref().is_none_or(|(c, _)| cost < *c) {
                best.plan = Some((cost, eval.x.clone()));
            }
        }
        if best.bound >= p.prune_at(*upper) {
            best.closed = true;
            break;
        }
        // The direction: the averaged solution's violation, projected at the best multipliers.
        subgradient(p, node, &average, &best.best, &mut g, &mut h);
        let norm: f64 = g.iter().chain(&h).map(|v| v * v).sum();
        if norm < 1e-12 {
            break;
        }
        // Polyak's step towards the incumbent, but never past 5 % (and one) above the bound: a
        // far target (a poor plan) overshoots into useless multipliers. Without a plan, the
        // target doubles the bound: were the relaxation infeasible, the bound grows without
        // limit, and its passing `everything` proves it.
        let reach = if *upper >= p.everything { best.bound.abs() + 1.0 } else { 0.05 * best.bound.abs() + 1.0 };
        let target = upper.min(best.bound + reach);
        let size = lambda * (target - best.bound).max(1e-9) / norm;
        let m = Multipliers {
            u: best.best.u.iter().zip(&g).map(|(u, gt)| (u + size * gt).max(0.0)).collect(),
            v: best.best.v.iter().zip(&h).map(|(v, gh)| (v + size * gh).max(0.0)).collect(),
        };
        eval = evaluate(p, node, &m);
        for (a, &x) in average.iter_mut().zip(&eval.x) {
            *a = (1.0 - ALPHA) * *a + ALPHA * f64::from(u8::from(x));
        }
        if eval.bound > best.bound + 1e-9 * best.bound.abs().max(1.0) {
            // A serious step; green (λ grows) when the new point's subgradient still points
            // along the step.
            let along: f64 = {
                let x: Vec<f64> = eval.x.iter().map(|&x| f64::from(u8::from(x))).collect();
                subgradient(p, node, &x, &m, &mut gn, &mut hn);
                gn.iter().zip(&g).chain(hn.iter().zip(&h)).map(|(a, b)| a * b).sum()
            };
            if along >= 0.0 {
                lambda = (lambda * 1.1).min(2.0);
            }
            best.bound = eval.bound;
            best.best = m;
            best.reduced = eval.reduced.clone();
            reds = 0;
        } else {
            reds += 1;
            if reds >= steps.patience {
                lambda *= 0.66;
                reds = 0;
                if lambda < 1e-4 {
                    break;
                }
            }
        }
        if step % 10 == 9 {
            visit(&best.best, upper);
            if Instant::now() >= deadline {
                break;
            }
        }
    }
    best.closed |= best.bound >= p.prune_at(*upper);
    best
}

/// The volume algorithm's averaging weight of each new subproblem solution.
const ALPHA: f64 = 0.1;

/// The subgradient at a (possibly fractional) `x`: demand minus coverage per target, use minus
/// one per open group, without the components that would push a zero multiplier of `m` below
/// zero (Beasley's projection).
fn subgradient(p: &Problem, node: &Node, x: &[f64], m: &Multipliers, g: &mut Vec<f64>, h: &mut Vec<f64>) {
    g.clear();
    g.extend(node.need.iter().map(|&k| f64::from(k)));
    h.clear();
    h.extend(node.open.iter().map(|&open| if open { -1.0 } else { 0.0 }));
    for s in (0..p.n()).filter(|&s| x[s] > 0.0 && node.fix[s] == Fix::Free) {
        for &t in &p.cols[s] {
            g[t as usize] -= x[s];
        }
        for &gr in &p.in_groups[s] {
            if node.open[gr as usize] {
                h[gr as usize] += x[s];
            }
        }
    }
    for (t, gt) in g.iter_mut().enumerate() {
        if node.need[t] == 0 || (m.u[t] <= 0.0 && *gt < 0.0) {
            *gt = 0.0;
        }
    }
    for (gr, gh) in h.iter_mut().enumerate() {
        if m.v[gr] <= 0.0 && *gh < 0.0 {
            *gh = 0.0;
        }
    }
}

/// Reduced-cost fixing at `node` from an ascent's bound and reduced costs against the
/// incumbent `upper`: a free candidate whose flip would lift the bound past the threshold keeps
/// the subproblem's value. Returns `false` when a fixing contradicts another (the node holds
/// no better plan).
pub(crate) fn fix_by_reduced_cost(p: &Problem, node: &mut Node, bound: f64, reduced: &[f64], upper: f64) -> bool {
    let threshold = p.prune_at(upper);
    let mut ones = Vec::new();
    for (s, (fix, &r)) in node.fix.iter_mut().zip(reduced).enumerate() {
        if *fix != Fix::Free {
            continue;
        }
        if r >= 0.0 && bound + r >= threshold {
            *fix = Fix::Zero;
        } else if r < 0.0 && bound - r >= threshold {
            ones.push(s);
        }
    }
    ones.into_iter().all(|s| node.include(p, s))
}
