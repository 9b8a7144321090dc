//! The LP relaxation at the nodes of the branch and bound: `microlp`'s dual simplex, re-solved
//! from the parent's basis after each fixing.
//!
//! The relaxation of a node is `$\min c^\top x$` subject to `$\sum_{s \ni t} x_s \ge k_t$`,
//! `$\sum_{s \in G} x_s \le 1$` and `$0 \le x \le 1$` over the candidates the root left free;
//! branching fixes one variable at 0 or 1 (`microlp::Solution::fix_var`), which keeps the basis
//! dual feasible, so that a child costs a few dual simplex pivots rather than a solve.

use std::time::Instant;

use microlp::{ComparisonOp, OptimizationDirection, Solution, Variable};

use crate::lagrange::{Fix, Node, Problem};

/// The LP of a node's subtree: a variable per candidate the root left free.
pub(crate) struct Relaxation {
    /// The LP's variable per candidate (`None` for those the root fixed).
    var: Vec<Option<Variable>>,
    /// The candidates the root fixed in.
    ones: Vec<bool>,
    /// Their cost.
    fixed_cost: f64,
}

/// A relaxation solved, or why not.
pub(crate) enum Solved {
    /// Its optimum.
    Optimal(Box<Solution>),
    /// No fractional plan meets the node's fixings.
    Infeasible,
    /// The time limit came first.
    Interrupted,
}

impl Relaxation {
    /// The relaxation below `root` (its free candidates, the demand and groups it leaves), solved
    /// by `deadline`.
    pub(crate) fn new(p: &Problem, root: &Node, deadline: Instant) -> (Self, Solved) {
        let mut lp = microlp::Problem::new(OptimizationDirection::Minimize);
        let var: Vec<Option<Variable>> =
            (0..p.n()).map(|s| (root.fix[s] == Fix::Free).then(|| lp.add_var(p.cost[s], (0.0, 1.0)))).collect();
        for (t, row) in p.rows.iter().enumerate() {
            let k = root.need[t];
            if k > 0 {
                let e: Vec<(Variable, f64)> = row.iter().filter_map(|&s| var[s as usize]).map(|v| (v, 1.0)).collect();
                lp.add_constraint(&e[..], ComparisonOp::Ge, f64::from(k));
            }
        }
        for (g, members) in p.groups.iter().enumerate() {
            let e: Vec<(Variable, f64)> = members.iter().filter_map(|&s| var[s as usize]).map(|v| (v, 1.0)).collect();
            if root.open[g] && e.len() > 1 {
                lp.add_constraint(&e[..], ComparisonOp::Le, 1.0);
            }
        }
        lp.set_time_limit(deadline.saturating_duration_since(Instant::now()));
        let ones = root.fix.iter().map(|f| *f == Fix::One).collect();
        let relax = Self { var, ones, fixed_cost: root.fixed_cost };
        let solved = Self::outcome(lp.solve());
        (relax, solved)
    }

    fn outcome(o: Result<microlp::SolveOutcome, microlp::Error>) -> Solved {
        match o {
            Ok(o) => match o.into_solution() {
                Ok(sol) => Solved::Optimal(Box::new(sol)),
                Err(_) => Solved::Interrupted,
            },
            Err(microlp::Error::Infeasible) => Solved::Infeasible,
            // A numerical failure proves nothing: the node is kept open.
            Err(_) => Solved::Interrupted,
        }
    }

    /// The relaxation of `sol`'s node with candidate `s` fixed at `value` (0 or 1), re-solved
    /// from `sol`'s basis.
    pub(crate) fn fix(&self, sol: Solution, s: usize, value: f64) -> Solved {
        match self.var[s] {
            Some(v) => Self::outcome(sol.fix_var(v, value)),
            None => Solved::Optimal(Box::new(sol)),
        }
    }

    /// The node's bound: the LP's optimum and the root's fixed cost.
    pub(crate) fn bound(&self, sol: &Solution) -> f64 {
        self.fixed_cost + sol.objective()
    }

    /// The LP's value of every candidate (those the root fixed at theirs).
    pub(crate) fn values(&self, sol: &Solution) -> Vec<f64> {
        self.var
            .iter()
            .zip(&self.ones)
            .map(|(v, &one)| v.map_or(f64::from(u8::from(one)), |v| sol.var_value_raw(v).clamp(0.0, 1.0)))
            .collect()
    }

    /// Whether candidate `s` has a variable (the root left it free).
    pub(crate) fn free(&self, s: usize) -> bool {
        self.var[s].is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Demand, Instance};

    /// Three targets, each covered by two of three candidates (an odd cycle), and a fourth
    /// target only candidate 3 covers.
    fn cycle() -> Problem {
        Problem::new(&Instance {
            targets: 4,
            covers: vec![vec![0, 1], vec![1, 2], vec![0, 2], vec![3]],
            demand: Demand::Uniform(1),
            cost: None,
            conflicts: vec![],
        })
    }

    fn solved(s: Solved) -> Box<Solution> {
        match s {
            Solved::Optimal(sol) => sol,
            Solved::Infeasible => panic!("infeasible"),
            Solved::Interrupted => panic!("interrupted"),
        }
    }

    #[test]
    fn the_relaxation_and_its_fixings() {
        let p = cycle();
        let deadline = Instant::now() + std::time::Duration::from_secs(10);
        let (relax, root) = Relaxation::new(&p, &Node::root(&p), deadline);
        let root = solved(root);
        // ½ on each of the cycle's candidates, and candidate 3.
        assert!((relax.bound(&root) - 2.5).abs() < 1e-9, "{}", relax.bound(&root));
        let x = relax.values(&root);
        assert!(x[..3].iter().all(|v| (v - 0.5).abs() < 1e-9) && (x[3] - 1.0).abs() < 1e-9, "{x:?}");
        // Either fixing of a cycle candidate closes the gap to the integer optimum, 3.
        for value in [0.0, 1.0] {
            let child = solved(relax.fix((*root).clone(), 0, value));
            assert!((relax.bound(&child) - 3.0).abs() < 1e-9, "x0 = {value}: {}", relax.bound(&child));
            assert!((relax.values(&child)[0] - value).abs() < 1e-9);
        }
        // The control: candidate 3 out leaves target 3 uncovered.
        assert!(matches!(relax.fix(*root, 3, 0.0), Solved::Infeasible));
    }

    #[test]
    fn candidates_the_root_fixed_keep_their_values() {
        let p = cycle();
        let mut root = Node::root(&p);
        assert!(root.include(&p, 3));
        root.exclude(2);
        let deadline = Instant::now() + std::time::Duration::from_secs(10);
        let (relax, sol) = Relaxation::new(&p, &root, deadline);
        let sol = solved(sol);
        // Without candidate 2, candidates 0 and 1 are both needed; candidate 3's cost is fixed.
        assert!((relax.bound(&sol) - 3.0).abs() < 1e-9, "{}", relax.bound(&sol));
        assert_eq!(relax.values(&sol).iter().map(|v| v.round()).collect::<Vec<_>>(), vec![1.0, 1.0, 0.0, 1.0]);
        assert!(!relax.free(2) && !relax.free(3) && relax.free(0));
        // Fixing a candidate the root fixed changes nothing.
        let same = solved(relax.fix(*sol, 3, 0.0));
        assert!((relax.bound(&same) - 3.0).abs() < 1e-9);
    }
}
