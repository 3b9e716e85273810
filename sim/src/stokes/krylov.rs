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
    /// `|b - A x| / |b|` at the end (true residual).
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
    /// stops when the true residual is below `tol |b|` or after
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
                if self.g[j + 1].abs() / bn <= 0.1 * tol || hn == 0.0 {
                    break;
                }
            }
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
