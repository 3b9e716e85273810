//! Minimum-cost assignment (the Hungarian method in its shortest augmenting
//! path form, O(n^2 m)), with gating: pairs whose cost is `f64::INFINITY`
//! are never matched.
//!
//! Gating is done by replacing forbidden costs with a large finite penalty
//! (bigger than any sum of allowed costs), so the optimum first maximises
//! the number of allowed pairs and then minimises their total cost; matched
//! pairs at the penalty are dropped afterwards.

/// Reusable work space for assignments.
#[derive(Debug, Clone, Default)]
pub struct Assignment {
    cost: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    p: Vec<usize>,
    way: Vec<usize>,
    minv: Vec<f64>,
    used: Vec<bool>,
    result: Vec<Option<usize>>,
}

impl Assignment {
    /// Empty work space.
    pub fn new() -> Self {
        Self::default()
    }

    /// Solves the assignment of `n_rows` rows to `n_cols` columns with cost
    /// `cost(r, c)` (`f64::INFINITY` forbids a pair; costs must be finite and
    /// non-negative otherwise). Returns for each row its column, if any.
    pub fn solve(
        &mut self,
        n_rows: usize,
        n_cols: usize,
        mut cost: impl FnMut(usize, usize) -> f64,
    ) -> &[Option<usize>] {
        self.result.clear();
        self.result.resize(n_rows, None);
        if n_rows == 0 || n_cols == 0 {
            return &self.result;
        }
        // square-or-wide problem of n <= m: transpose if needed
        let transpose = n_rows > n_cols;
        let (n, m) = if transpose {
            (n_cols, n_rows)
        } else {
            (n_rows, n_cols)
        };
        self.cost.clear();
        let mut finite_sum = 0.0;
        for a in 0..n {
            for b in 0..m {
                let c = if transpose { cost(b, a) } else { cost(a, b) };
                if c.is_finite() {
                    finite_sum += c.abs();
                }
                self.cost.push(c);
            }
        }
        let penalty = 1.0 + 2.0 * finite_sum;
        for c in &mut self.cost {
            if !c.is_finite() {
                *c = penalty;
            }
        }
        let inf = f64::INFINITY;
        self.u.clear();
        self.u.resize(n + 1, 0.0);
        self.v.clear();
        self.v.resize(m + 1, 0.0);
        self.p.clear();
        self.p.resize(m + 1, 0);
        self.way.clear();
        self.way.resize(m + 1, 0);
        for i in 1..=n {
            self.p[0] = i;
            let mut j0 = 0usize;
            self.minv.clear();
            self.minv.resize(m + 1, inf);
            self.used.clear();
            self.used.resize(m + 1, false);
            loop {
                self.used[j0] = true;
                let i0 = self.p[j0];
                let mut delta = inf;
                let mut j1 = 0usize;
                for j in 1..=m {
                    if !self.used[j] {
                        let cur = self.cost[(i0 - 1) * m + (j - 1)] - self.u[i0] - self.v[j];
                        if cur < self.minv[j] {
                            self.minv[j] = cur;
                            self.way[j] = j0;
                        }
                        if self.minv[j] < delta {
                            delta = self.minv[j];
                            j1 = j;
                        }
                    }
                }
                for j in 0..=m {
                    if self.used[j] {
                        self.u[self.p[j]] += delta;
                        self.v[j] -= delta;
                    } else {
                        self.minv[j] -= delta;
                    }
                }
                j0 = j1;
                if self.p[j0] == 0 {
                    break;
                }
            }
            loop {
                let j1 = self.way[j0];
                self.p[j0] = self.p[j1];
                j0 = j1;
                if j0 == 0 {
                    break;
                }
            }
        }
        for j in 1..=m {
            let i = self.p[j];
            if i == 0 {
                continue;
            }
            if self.cost[(i - 1) * m + (j - 1)] >= penalty {
                continue;
            }
            if transpose {
                self.result[j - 1] = Some(i - 1);
            } else {
                self.result[i - 1] = Some(j - 1);
            }
        }
        &self.result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(n: usize, m: usize, c: &[f64]) -> f64 {
        // best total over all injective maps rows -> columns (n <= m small)
        fn go(r: usize, n: usize, m: usize, c: &[f64], used: &mut Vec<bool>) -> f64 {
            if r == n {
                return 0.0;
            }
            let mut best = f64::INFINITY;
            for col in 0..m {
                if !used[col] {
                    used[col] = true;
                    best = best.min(c[r * m + col] + go(r + 1, n, m, c, used));
                    used[col] = false;
                }
            }
            best
        }
        go(0, n, m, c, &mut vec![false; m])
    }

    #[test]
    fn matches_brute_force() {
        let mut a = Assignment::new();
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for (n, m) in [(1, 1), (3, 3), (2, 5), (5, 5), (4, 6)] {
            for _ in 0..20 {
                let c: Vec<f64> = (0..n * m).map(|_| rnd()).collect();
                let r = a.solve(n, m, |i, j| c[i * m + j]).to_vec();
                let total: f64 = r
                    .iter()
                    .enumerate()
                    .map(|(i, j)| c[i * m + j.unwrap()])
                    .sum();
                assert!((total - brute(n, m, &c)).abs() < 1e-12);
                // transposed problem gives the same total
                let rt = a.solve(m, n, |i, j| c[j * m + i]).to_vec();
                let tt: f64 = rt
                    .iter()
                    .enumerate()
                    .filter_map(|(i, j)| j.map(|j| c[j * m + i]))
                    .sum();
                assert!((tt - total).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn gating_leaves_rows_unmatched() {
        let mut a = Assignment::new();
        let inf = f64::INFINITY;
        // row 0 may only take column 0; row 1 nothing
        let c = [1.0, inf, inf, inf];
        let r = a.solve(2, 2, |i, j| c[i * 2 + j]);
        assert_eq!(r, &[Some(0), None]);
        // the number of allowed pairs is maximised before the cost
        let c = [1.0, 0.1, inf, 5.0];
        let r = a.solve(2, 2, |i, j| c[i * 2 + j]);
        assert_eq!(r, &[Some(0), Some(1)]);
        assert!(a.solve(0, 3, |_, _| 0.0).is_empty());
        assert_eq!(a.solve(2, 0, |_, _| 0.0), &[None, None]);
    }
}
