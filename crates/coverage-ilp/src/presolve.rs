//! Presolve: reductions that shrink a covering instance without changing its optimum.
//!
//! Repeated until nothing changes:
//! - a target with demand 0 is dropped;
//! - a candidate that covers no remaining target is dropped;
//! - a **dominated target** `$t_1$` is dropped when every candidate covering some other target
//!   `$t_2$` also covers `$t_1$` and `$k_{t_1} \le k_{t_2}$` (covering `$t_2$` enough covers `$t_1$`);
//! - when every demand is at most 1, a **dominated candidate** `$s$` is dropped when another
//!   candidate `$r$` covers everything `$s$` covers, costs no more, and every mount group holding
//!   `$r$` also holds `$s$` (so `$r$` can replace `$s$` in any plan without breaking a group).
//!
//! Ties (identical rows or columns) keep the lowest index. With demands above 1 candidate
//! dominance is not applied: a plan may need both `$s$` and `$r$`.

use std::time::Instant;

use crate::error::Result;
use crate::instance::{Demand, Instance};

/// A reduced instance and the way back to the original.
#[derive(Debug, Clone, PartialEq)]
pub struct Presolved {
    /// The reduced instance.
    pub instance: Instance,
    /// For each reduced candidate, its index in the original instance.
    pub candidates: Vec<usize>,
    /// For each reduced target, its index in the original instance.
    pub targets: Vec<usize>,
}

impl Presolved {
    /// Maps a plan of the reduced instance back to original candidate indices (sorted).
    pub fn lift(&self, selected: &[usize]) -> Vec<usize> {
        let mut out: Vec<usize> = selected.iter().map(|&s| self.candidates[s]).collect();
        out.sort_unstable();
        out
    }
}

/// A fixed-size bit set.
#[derive(Clone, PartialEq)]
struct Bits(Vec<u64>);

impl Bits {
    fn new(n: usize) -> Self {
        Self(vec![0; n.div_ceil(64)])
    }
    fn set(&mut self, i: usize) {
        self.0[i / 64] |= 1 << (i % 64);
    }
    fn subset_of(&self, other: &Self) -> bool {
        self.0.iter().zip(&other.0).all(|(a, b)| a & !b == 0)
    }
}

fn is_sorted_subset(a: &[usize], b: &[usize]) -> bool {
    a.iter().all(|x| b.binary_search(x).is_ok())
}

/// Applies the reductions to `inst`.
///
/// # Errors
/// An invalid instance ([`crate::Error::BadInstance`]).
pub fn presolve(inst: &Instance) -> Result<Presolved> {
    presolve_until(inst, None)
}

/// [`presolve`], stopping the reductions (with those made so far, each valid on its own) once
/// `deadline` has passed.
pub(crate) fn presolve_until(inst: &Instance, deadline: Option<Instant>) -> Result<Presolved> {
    inst.validate()?;
    let late = || deadline.is_some_and(|d| Instant::now() >= d);
    let (n, m) = (inst.covers.len(), inst.targets);
    let mut alive_t: Vec<bool> = (0..m).map(|t| inst.demand.of(t) > 0).collect();
    let mut alive_c = vec![true; n];
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (g, members) in inst.conflicts.iter().enumerate() {
        for &s in members {
            groups[s as usize].push(g);
        }
    }
    for g in &mut groups {
        g.sort_unstable();
        g.dedup();
    }
    while !late() {
        let mut changed = false;
        // Rows: targets covered by each live candidate, over live targets.
        let rows: Vec<Bits> = inst
            .covers
            .iter()
            .map(|c| {
                let mut b = Bits::new(m);
                c.iter().filter(|&&t| alive_t[t as usize]).for_each(|&t| b.set(t as usize));
                b
            })
            .collect();
        let row_len: Vec<usize> =
            inst.covers.iter().map(|c| c.iter().filter(|&&t| alive_t[t as usize]).count()).collect();
        for s in 0..n {
            if alive_c[s] && row_len[s] == 0 {
                alive_c[s] = false;
                changed = true;
            }
        }
        // Columns: live candidates covering each target, as bits and as lists.
        let mut cols: Vec<Bits> = (0..m).map(|_| Bits::new(n)).collect();
        let mut col_list: Vec<Vec<usize>> = vec![Vec::new(); m];
        for (s, c) in inst.covers.iter().enumerate().filter(|(s, _)| alive_c[*s]) {
            for &t in c {
                cols[t as usize].set(s);
                col_list[t as usize].push(s);
            }
        }
        // Target dominance: t2 dominates t1 when cols[t2] ⊆ cols[t1]. Every candidate of t2
        // then covers t1, so the t1 worth testing are the targets of t2's candidate with the
        // fewest live targets.
        for t2 in 0..m {
            if late() {
                break;
            }
            if !alive_t[t2] {
                continue;
            }
            let Some(&pivot) = col_list[t2].iter().min_by_key(|&&s| row_len[s]) else { continue };
            for &t1 in &inst.covers[pivot] {
                let t1 = t1 as usize;
                if t1 == t2 || !alive_t[t1] || inst.demand.of(t1) > inst.demand.of(t2) {
                    continue;
                }
                let tie = t1 < t2 && cols[t1] == cols[t2] && inst.demand.of(t1) == inst.demand.of(t2);
                if !tie && cols[t2].subset_of(&cols[t1]) {
                    alive_t[t1] = false;
                    changed = true;
                }
            }
        }
        let simple = (0..m).filter(|&t| alive_t[t]).all(|t| inst.demand.of(t) <= 1);
        if simple {
            // Candidate dominance: r dominates s when rows[s] ⊆ rows[r]; r then covers s's
            // live target with the fewest live candidates.
            let rows_now = |s: usize| inst.covers[s].iter().map(|&t| t as usize).filter(|&t| alive_t[t]);
            for s in 0..n {
                if late() {
                    break;
                }
                if !alive_c[s] {
                    continue;
                }
                let Some(pivot) = rows_now(s).min_by_key(|&t| col_list[t].len()) else { continue };
                let dominated = col_list[pivot].iter().any(|&r| {
                    r != s
                        && alive_c[r]
                        && inst.cost_of(r) <= inst.cost_of(s)
                        && rows[s].subset_of(&rows[r])
                        && is_sorted_subset(&groups[r], &groups[s])
                        && !(s < r
                            && rows[s] == rows[r]
                            && inst.cost_of(r) == inst.cost_of(s)
                            && groups[r] == groups[s])
                });
                if dominated {
                    alive_c[s] = false;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    let targets: Vec<usize> = (0..m).filter(|&t| alive_t[t]).collect();
    let candidates: Vec<usize> = (0..n).filter(|&s| alive_c[s]).collect();
    let mut new_t = vec![u32::MAX; m];
    for (i, &t) in targets.iter().enumerate() {
        new_t[t] = i as u32;
    }
    let mut new_c = vec![u32::MAX; n];
    for (i, &s) in candidates.iter().enumerate() {
        new_c[s] = i as u32;
    }
    let covers = candidates
        .iter()
        .map(|&s| inst.covers[s].iter().map(|&t| new_t[t as usize]).filter(|&t| t != u32::MAX).collect())
        .collect();
    let demand = match &inst.demand {
        Demand::Uniform(k) => Demand::Uniform(*k),
        Demand::PerTarget(v) => Demand::PerTarget(targets.iter().map(|&t| v[t]).collect()),
    };
    let cost = inst.cost.as_ref().map(|c| candidates.iter().map(|&s| c[s]).collect());
    let conflicts = inst
        .conflicts
        .iter()
        .map(|g| g.iter().map(|&s| new_c[s as usize]).filter(|&s| s != u32::MAX).collect::<Vec<u32>>())
        .filter(|g| g.len() > 1)
        .collect();
    Ok(Presolved {
        instance: Instance { targets: targets.len(), covers, demand, cost, conflicts },
        candidates,
        targets,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominated_rows_and_columns_go() {
        // Target 1 is covered whenever target 0 is (cands(0) = {0} ⊆ cands(1) = {0, 1}); candidate 2
        // covers a subset of candidate 0's targets.
        let inst = Instance {
            targets: 3,
            covers: vec![vec![0, 1, 2], vec![1], vec![2]],
            demand: Demand::Uniform(1),
            cost: None,
            conflicts: vec![],
        };
        let p = presolve(&inst).expect("valid");
        assert_eq!(p.candidates, vec![0]);
        assert_eq!(p.instance.targets, 1);
        assert_eq!(p.lift(&[0]), vec![0]);
    }

    #[test]
    fn a_conflict_keeps_the_dominated_candidate() {
        // Candidate 0 covers less than 1, but 1 shares a mount with 2, the only cover of target 2:
        // the plan must be {0, 2}.
        let inst = Instance {
            targets: 3,
            covers: vec![vec![0], vec![0, 1], vec![1, 2]],
            demand: Demand::Uniform(1),
            cost: None,
            conflicts: vec![vec![1, 2]],
        };
        let p = presolve(&inst).expect("valid");
        assert_eq!(p.candidates, vec![0, 2]);
        let full = crate::brute_force(&inst).expect("small").expect("feasible");
        let reduced = crate::brute_force(&p.instance).expect("small").expect("feasible");
        assert_eq!(full.0, reduced.0);
        assert_eq!(p.lift(&reduced.1), full.1);
    }
}
