//! Optimal assignment (the Hungarian method, O(k³) for k = max(agents, tasks)).
//!
//! Rows are agents, columns tasks; `None` means the agent cannot do the
//! task. Each agent gets at most one task and each task at most one agent.
//! The objective is lexicographic: first assign as many tasks as possible,
//! preferring higher `priority` when there are more tasks than agents, then
//! minimise the total cost. It is solved exactly by padding the matrix to a
//! square with a "leave unassigned" cost of `UNASSIGNED * (1 + priority)`
//! per task, far above any real cost.

// The potentials formulation reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

/// Cost of leaving a task unassigned, per unit of (1 + priority).
pub const UNASSIGNED: f64 = 1e7;
/// Cost standing for "cannot".
const INFEASIBLE: f64 = 1e12;

/// Returns, for each agent (row), the task (column) it gets.
pub fn assign(costs: &[Vec<Option<f64>>], priorities: &[u8]) -> Vec<Option<usize>> {
    let n = costs.len();
    let m = priorities.len();
    if n == 0 || m == 0 {
        return vec![None; n];
    }
    let k = n.max(m);
    // a[i][j], 1-based for the classic potentials formulation.
    let mut a = vec![vec![0.0f64; k + 1]; k + 1];
    for (i, row) in a.iter_mut().enumerate().skip(1) {
        for (j, cell) in row.iter_mut().enumerate().skip(1) {
            let (r, c) = (i - 1, j - 1);
            *cell = if c >= m {
                0.0 // a dummy task: an agent left idle costs nothing
            } else if r >= n {
                UNASSIGNED * (1.0 + f64::from(priorities[c]))
            } else {
                match costs[r].get(c).copied().flatten() {
                    Some(x) if x.is_finite() => x,
                    _ => INFEASIBLE,
                }
            };
        }
    }
    let mut u = vec![0.0f64; k + 1];
    let mut v = vec![0.0f64; k + 1];
    let mut p = vec![0usize; k + 1]; // p[j] = row matched to column j
    let mut way = vec![0usize; k + 1];
    for i in 1..=k {
        p[0] = i;
        let mut j0 = 0usize;
        let mut minv = vec![f64::INFINITY; k + 1];
        let mut used = vec![false; k + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0usize;
            for j in 1..=k {
                if !used[j] {
                    let cur = a[i0][j] - u[i0] - v[j];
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
            for j in 0..=k {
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
    let mut out = vec![None; n];
    for j in 1..=k {
        let (r, c) = (p[j].wrapping_sub(1), j - 1);
        if r < n
            && c < m
            && costs[r]
                .get(c)
                .copied()
                .flatten()
                .is_some_and(f64::is_finite)
        {
            out[r] = Some(c);
        }
    }
    out
}

/// Total cost of an assignment.
pub fn total_cost(costs: &[Vec<Option<f64>>], assignment: &[Option<usize>]) -> f64 {
    assignment
        .iter()
        .enumerate()
        .filter_map(|(r, c)| c.and_then(|c| costs[r][c]))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn objective(costs: &[Vec<Option<f64>>], pr: &[u8], a: &[Option<usize>]) -> f64 {
        let assigned: Vec<usize> = a.iter().flatten().copied().collect();
        let left: f64 = (0..pr.len())
            .filter(|c| !assigned.contains(c))
            .map(|c| UNASSIGNED * (1.0 + f64::from(pr[c])))
            .sum();
        total_cost(costs, a) + left
    }

    #[test]
    fn hand_computed_3x3() {
        // Greedy (row by row, cheapest) picks 1 + 5 + 9 = 15; the
        // optimum is row 0 → 1, row 1 → 2, row 2 → 0: 2 + 9 + 3 = 14.
        let c = vec![
            vec![Some(1.0), Some(2.0), Some(8.0)],
            vec![Some(4.0), Some(5.0), Some(9.0)],
            vec![Some(3.0), Some(9.0), Some(9.0)],
        ];
        let a = assign(&c, &[5, 5, 5]);
        assert_eq!(a, vec![Some(1), Some(2), Some(0)]);
        assert_eq!(total_cost(&c, &a), 14.0);
    }

    #[test]
    fn infeasible_pairs_are_never_used() {
        let c = vec![vec![None, Some(1.0)], vec![None, Some(2.0)]];
        let a = assign(&c, &[5, 5]);
        assert_eq!(a.iter().flatten().count(), 1);
        assert_eq!(a[0], Some(1));
    }

    #[test]
    fn more_tasks_than_agents_keeps_the_high_priority_ones() {
        let c = vec![vec![Some(1.0), Some(50.0)]];
        assert_eq!(assign(&c, &[1, 9]), vec![Some(1)]);
    }

    #[test]
    fn matches_brute_force_on_random_batches() {
        let mut seed: u64 = 7;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            (seed >> 33) as f64 / (1u64 << 31) as f64
        };
        for trial in 0..300 {
            let n = 1 + (rnd() * 8.0) as usize;
            let m = 1 + (rnd() * 8.0) as usize;
            let costs: Vec<Vec<Option<f64>>> = (0..n)
                .map(|_| {
                    (0..m)
                        .map(|_| {
                            if rnd() < 0.2 {
                                None
                            } else {
                                Some((rnd() * 100.0).round())
                            }
                        })
                        .collect()
                })
                .collect();
            let pr: Vec<u8> = (0..m).map(|_| 1 + (rnd() * 9.0) as u8).collect();
            let a = assign(&costs, &pr);
            let got = objective(&costs, &pr, &a);
            let mut best = f64::INFINITY;
            brute(
                &costs,
                &pr,
                0,
                &mut vec![false; m],
                &mut vec![None; n],
                &mut best,
            );
            assert!((got - best).abs() < 1e-6, "trial {trial}: {got} vs {best}");
        }
    }

    fn brute(
        c: &[Vec<Option<f64>>],
        pr: &[u8],
        r: usize,
        used: &mut Vec<bool>,
        cur: &mut Vec<Option<usize>>,
        best: &mut f64,
    ) {
        if r == c.len() {
            *best = best.min(objective(c, pr, cur));
            return;
        }
        cur[r] = None;
        brute(c, pr, r + 1, used, cur, best);
        for j in 0..pr.len() {
            if c[r][j].is_some() && !used[j] {
                used[j] = true;
                cur[r] = Some(j);
                brute(c, pr, r + 1, used, cur, best);
                used[j] = false;
            }
        }
        cur[r] = None;
    }
}
