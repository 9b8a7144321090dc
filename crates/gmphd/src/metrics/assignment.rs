//! Optimal assignment (linear sum assignment) by shortest augmenting paths.

/// The minimum-cost assignment of the rows of an `n × m` cost matrix (row-major, `n ≤ m`) to
/// distinct columns: returns, per row, its column. Shortest augmenting paths with potentials
/// (the Jonker–Volgenant / Hungarian method), `O(n² m)`; costs must be finite.
///
/// # Example
/// ```
/// let cost = [4.0, 1.0, 3.0, 2.0, 0.0, 5.0, 3.0, 2.0, 2.0];
/// assert_eq!(gmphd::assign(&cost, 3, 3), vec![1, 0, 2]);
/// ```
///
/// # Panics
/// If `cost.len() != n * m` or `n > m` (callers in this crate guarantee both).
pub fn assign(cost: &[f64], n: usize, m: usize) -> Vec<usize> {
    assert!(n <= m && cost.len() == n * m, "assign needs n ≤ m and an n × m matrix");
    if n == 0 {
        return Vec::new();
    }
    // 1-based arrays as in the classic formulation; column 0 is the virtual start.
    let inf = f64::INFINITY;
    let (mut u, mut v) = (vec![0.0; n + 1], vec![0.0; m + 1]);
    let mut p = vec![0usize; m + 1]; // p[j]: row assigned to column j
    let mut way = vec![0usize; m + 1];
    let mut minv = vec![inf; m + 1];
    let mut used = vec![false; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        minv.iter_mut().for_each(|x| *x = inf);
        used.iter_mut().for_each(|x| *x = false);
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let (mut delta, mut j1) = (inf, 0);
            for j in 1..=m {
                if !used[j] {
                    let cur = cost[(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut rows = vec![0usize; n];
    for j in 1..=m {
        if p[j] != 0 {
            rows[p[j] - 1] = j - 1;
        }
    }
    rows
}

/// [`assign`] for any shape: the optimal pairs `(row, column)` of an `n × m` cost matrix
/// (row-major), `min(n, m)` of them, in increasing row order.
pub(crate) fn assign_pairs(cost: &[f64], n: usize, m: usize) -> Vec<(usize, usize)> {
    if n <= m {
        return assign(cost, n, m).into_iter().enumerate().collect();
    }
    let transposed: Vec<f64> = (0..m).flat_map(|j| (0..n).map(move |i| cost[i * m + j])).collect();
    let mut pairs: Vec<(usize, usize)> =
        assign(&transposed, m, n).into_iter().enumerate().map(|(j, i)| (i, j)).collect();
    pairs.sort_unstable();
    pairs
}

#[cfg(test)]
mod tests {
    use super::assign;

    fn brute(cost: &[f64], n: usize, m: usize) -> f64 {
        fn rec(cost: &[f64], n: usize, m: usize, i: usize, used: &mut Vec<bool>) -> f64 {
            if i == n {
                return 0.0;
            }
            let mut best = f64::INFINITY;
            for j in 0..m {
                if !used[j] {
                    used[j] = true;
                    best = best.min(cost[i * m + j] + rec(cost, n, m, i + 1, used));
                    used[j] = false;
                }
            }
            best
        }
        rec(cost, n, m, 0, &mut vec![false; m])
    }

    #[test]
    fn matches_brute_force_on_small_matrices() {
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in 0..6 {
            for m in n..7 {
                for _ in 0..20 {
                    let cost: Vec<f64> = (0..n * m).map(|_| (next() * 10.0).floor()).collect();
                    let a = assign(&cost, n, m);
                    let total: f64 = a.iter().enumerate().map(|(i, &j)| cost[i * m + j]).sum();
                    assert_eq!(total, brute(&cost, n, m));
                    let mut cols = a.clone();
                    cols.sort_unstable();
                    cols.dedup();
                    assert_eq!(cols.len(), n, "columns distinct");
                }
            }
        }
    }
}
