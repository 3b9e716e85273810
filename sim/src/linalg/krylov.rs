//! Right-preconditioned GMRES with preallocated storage (no allocation per
//! solve), for the Stokes system with a factorization of a nearby matrix as
//! the preconditioner.

/// Restarted GMRES workspace for systems of size `n` with at most `m`
/// Arnoldi vectors per cycle.
pub(crate) struct Gmres {
    n: usize,
    m: usize,
    /// Arnoldi basis, `(m + 1) n`.
    v: Vec<f64>,
    /// Preconditioned directions `M^-1 v_j`, `m n`.
    z: Vec<f64>,
    /// Hessenberg matrix, column-major `(m + 1) x m`.
    h: Vec<f64>,
    cs: Vec<f64>,
    sn: Vec<f64>,
    g: Vec<f64>,
    w: Vec<f64>,
}

/// What a GMRES solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GmresInfo {
    /// Matrix-vector products (and preconditioner applications).
    pub iterations: usize,
    /// `|b - A x| / |b|` at the end (the Arnoldi estimate when a cycle
    /// converged, else the true residual).
    pub residual: f64,
    /// Whether `residual <= tol`.
    pub converged: bool,
}

/// `sum a_i b_i` (also the D system's PCG).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

impl Gmres {
    pub(crate) fn new(n: usize, m: usize) -> Self {
        Self {
            n,
            m,
            v: vec![0.0; (m + 1) * n],
            z: vec![0.0; m * n],
            h: vec![0.0; (m + 1) * m],
            cs: vec![0.0; m],
            sn: vec![0.0; m],
            g: vec![0.0; m + 1],
            w: vec![0.0; n],
        }
    }

    /// Solves `A x = b` from the initial guess in `x`, with `apply(v, out)`
    /// computing `out = A v` and `precond(v)` replacing `v` by `M^-1 v`;
    /// stops when the residual (the Arnoldi estimate within a cycle, the
    /// true one at a cycle's start) is below `tol |b|` or after
    /// `max_cycles` cycles of `m` iterations.
    pub(crate) fn solve(
        &mut self,
        b: &[f64],
        x: &mut [f64],
        tol: f64,
        max_cycles: usize,
        mut apply: impl FnMut(&[f64], &mut [f64]),
        mut precond: impl FnMut(&mut [f64]),
    ) -> GmresInfo {
        let (n, m) = (self.n, self.m);
        let bn = norm(b).max(f64::MIN_POSITIVE);
        let mut its = 0;
        for _ in 0..max_cycles.max(1) {
            // r = b - A x into v_0
            apply(x, &mut self.w);
            for i in 0..n {
                self.v[i] = b[i] - self.w[i];
            }
            let beta = norm(&self.v[..n]);
            let res = beta / bn;
            if res <= tol {
                return GmresInfo {
                    iterations: its,
                    residual: res,
                    converged: true,
                };
            }
            for vi in &mut self.v[..n] {
                *vi /= beta;
            }
            self.g.fill(0.0);
            self.g[0] = beta;
            let mut k_used = 0;
            for j in 0..m {
                // z_j = M^-1 v_j; w = A z_j
                let (vj, _) = self.v[j * n..].split_at(n);
                let zj = &mut self.z[j * n..(j + 1) * n];
                zj.copy_from_slice(vj);
                precond(zj);
                apply(zj, &mut self.w);
                its += 1;
                // modified Gram-Schmidt
                for i in 0..=j {
                    let vi = &self.v[i * n..(i + 1) * n];
                    let hij = dot(&self.w, vi);
                    self.h[j * (m + 1) + i] = hij;
                    for (wk, &vk) in self.w.iter_mut().zip(vi) {
                        *wk -= hij * vk;
                    }
                }
                let hn = norm(&self.w);
                self.h[j * (m + 1) + j + 1] = hn;
                if hn > 0.0 {
                    let vn = &mut self.v[(j + 1) * n..(j + 2) * n];
                    for (a, &wk) in vn.iter_mut().zip(&self.w) {
                        *a = wk / hn;
                    }
                }
                // previous rotations, then a new one
                let col = &mut self.h[j * (m + 1)..(j + 1) * (m + 1)];
                for i in 0..j {
                    let (a, c) = (col[i], col[i + 1]);
                    col[i] = self.cs[i] * a + self.sn[i] * c;
                    col[i + 1] = -self.sn[i] * a + self.cs[i] * c;
                }
                let (a, c) = (col[j], col[j + 1]);
                let r = a.hypot(c);
                let (cs, sn) = if r == 0.0 { (1.0, 0.0) } else { (a / r, c / r) };
                self.cs[j] = cs;
                self.sn[j] = sn;
                col[j] = r;
                col[j + 1] = 0.0;
                self.g[j + 1] = -sn * self.g[j];
                self.g[j] *= cs;
                k_used = j + 1;
                if self.g[j + 1].abs() / bn <= tol || hn == 0.0 {
                    break;
                }
            }
            // The Arnoldi estimate of |b - A x| after the update (the true
            // residual in exact arithmetic: right preconditioning keeps the
            // unpreconditioned residual, x = x_0 + Z y and A Z = V H).
            let estimate = self.g[k_used].abs() / bn;
            // y = H^-1 g (upper triangular), x += Z y
            for i in (0..k_used).rev() {
                let mut s = self.g[i];
                for l in i + 1..k_used {
                    s -= self.h[l * (m + 1) + i] * self.g[l];
                }
                self.g[i] = s / self.h[i * (m + 1) + i];
            }
            for l in 0..k_used {
                let yl = self.g[l];
                for (xi, &zi) in x.iter_mut().zip(&self.z[l * n..(l + 1) * n]) {
                    *xi += yl * zi;
                }
            }
            // The estimate is accepted without the extra operator
            // application a true residual costs (the unit test
            // `the_arnoldi_estimate_is_the_true_residual` bounds the
            // difference by 1e-14); otherwise the next cycle (or the check
            // below) computes the true residual. Stopping at the tolerance
            // itself rather than a tenth of it (needed while the true
            // residual decided) saves 0.28 of 2.11 iterations per step in
            // steps 20 to 320 of the default scenario at 32 x 4.
            if estimate <= tol {
                return GmresInfo {
                    iterations: its,
                    residual: estimate,
                    converged: true,
                };
            }
        }
        apply(x, &mut self.w);
        let r2: f64 = b
            .iter()
            .zip(&self.w)
            .map(|(bi, wi)| (bi - wi) * (bi - wi))
            .sum();
        let res = r2.sqrt() / bn;
        GmresInfo {
            iterations: its,
            residual: res,
            converged: res <= tol,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A nonsymmetric, diagonally dominant test matrix (dense, row-major)
    /// with a deterministic pseudo-random pattern.
    fn matrix(n: usize) -> Vec<f64> {
        let mut a = vec![0.0; n * n];
        let mut s: u64 = 12345;
        for i in 0..n {
            for j in 0..n {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let r = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                a[i * n + j] = if i == j {
                    4.0 + i as f64 * 0.01
                } else {
                    r * 0.2
                };
            }
        }
        a
    }

    /// The residual GMRES reports when it accepts its own Arnoldi estimate
    /// is the true `|b - A x| / |b|` to rounding (1e-14 here), and the true
    /// residual is below the tolerance to that rounding, so skipping the
    /// extra operator application loses nothing.
    #[test]
    fn the_arnoldi_estimate_is_the_true_residual() {
        let n = 60;
        let a = matrix(n);
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() + 0.1).collect();
        let apply = |v: &[f64], out: &mut [f64]| {
            for i in 0..n {
                out[i] = dot(&a[i * n..(i + 1) * n], v);
            }
        };
        // a rough preconditioner: the inverse of a perturbed diagonal
        let precond = |v: &mut [f64]| {
            for (i, vi) in v.iter_mut().enumerate() {
                *vi /= a[i * n + i] * (1.0 + 0.3 * ((i % 7) as f64 / 7.0 - 0.5));
            }
        };
        for tol in [1e-6, 1e-10, 1e-13] {
            let mut g = Gmres::new(n, 40);
            let mut x = vec![0.0; n];
            let info = g.solve(&b, &mut x, tol, 1, apply, precond);
            assert!(info.converged, "{info:?}");
            assert!(info.iterations > 3, "{info:?}");
            let mut ax = vec![0.0; n];
            apply(&x, &mut ax);
            let true_res = b
                .iter()
                .zip(&ax)
                .map(|(bi, ai)| (bi - ai) * (bi - ai))
                .sum::<f64>()
                .sqrt()
                / norm(&b);
            assert!(true_res <= tol + 1e-14, "tol {tol:e}: true {true_res:e}");
            assert!(
                (true_res - info.residual).abs() < 1e-14,
                "tol {tol:e}: true {true_res:e} against the estimate {:e}",
                info.residual
            );
        }
    }
}
