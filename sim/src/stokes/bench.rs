//! Timing of the per-step Stokes work: assemble, numeric factorization,
//! solve.

use super::{Forcing, Result, RigidDof, StokesSolver};
use crate::geometry::Container;
use crate::mesh::Mesh;
use std::time::Instant;

/// One timing row.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRow {
    /// Element order.
    pub k: usize,
    /// Elements around.
    pub n_theta: usize,
    /// Elements along each ray.
    pub n_r: usize,
    /// Unknowns of the linear system.
    pub n_dofs: usize,
    /// Nonzeros of the matrix.
    pub nnz: usize,
    /// Assembly (element kernels + scatter), milliseconds (median).
    pub assembly_ms: f64,
    /// Numeric LU refactorization, milliseconds (median).
    pub factor_ms: f64,
    /// Triangular solves, one refinement step and post-processing,
    /// milliseconds (median).
    pub solve_ms: f64,
    /// Relative residual of the last solve.
    pub residual: f64,
    /// A time step's solve with [`crate::stokes::Reuse::default`]: element
    /// data plus GMRES on the matrix-free operator preconditioned by an
    /// older factorization, over a run of [`reuse_steps`] solves (the
    /// object moving 2e-4 per step along an arc of radius 0.02 and `S`
    /// oscillating by 10% over 314 steps), milliseconds per solve (mean,
    /// including the refactorizations the reuse policy makes).
    pub reuse_ms: f64,
    /// Mean GMRES iterations of those solves.
    pub reuse_iterations: f64,
    /// Times the LDL^T factorization failed its check and LU was used.
    pub ldlt_fallbacks: usize,
}

/// Solves in the reuse run of a system with `n_dofs` unknowns: 400 up to
/// 5,000 unknowns (two refactorizations at the default maximum age of 200),
/// fewer for the large systems, at least 20.
pub fn reuse_steps(n_dofs: usize) -> usize {
    (2_000_000 / n_dofs.max(1)).clamp(20, 400)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// A smooth anisotropic viscosity `S` (`amp` times the fourth moments of
/// the director at angle `0.7 x + 0.4 y`) and active stress (its second
/// moments) at the quadrature points of `s`: the bench's forcing, also used
/// by tests that need a non-trivial matrix.
pub fn sample_forcing(s: &StokesSolver, amp: f64) -> (Vec<f64>, Vec<f64>) {
    let nq = s.n_quadrature();
    let xq = s.quadrature_points();
    let mut sv = vec![0.0; 5 * nq];
    let mut sf = vec![0.0; 3 * nq];
    for q in 0..nq {
        let th = 0.7 * xq[2 * q] + 0.4 * xq[2 * q + 1];
        let (c, si) = (th.cos(), th.sin());
        let m4 = [
            c.powi(4),
            c.powi(3) * si,
            c * c * si * si,
            c * si.powi(3),
            si.powi(4),
        ];
        for (o, v) in sv[5 * q..5 * q + 5].iter_mut().zip(m4) {
            *o = amp * v;
        }
        sf[3 * q..3 * q + 3].copy_from_slice(&[c * c, c * si, si * si]);
    }
    (sv, sf)
}

/// Time `reps` assemble / factor / solve cycles of a free object with an
/// anisotropic viscosity and an active stress, circle container R = 2,
/// object a = 1 at (0.5, 0.2).
pub fn bench_stokes(k: usize, n_theta: usize, n_r: usize, reps: usize) -> Result<BenchRow> {
    let mesh = Mesh::new(Container::PAPER_CIRCLE, 1.0, k, n_theta, n_r, 2.0)?;
    let mut s = StokesSolver::new(mesh, None, [0.5, 0.2])?;
    s.set_rigid([RigidDof::Free; 3]);
    let (sv, sf) = sample_forcing(&s, 1.0);
    let f = Forcing {
        beta: 1.0,
        s: Some(&sv),
        sigma_f: Some(&sf),
        body: None,
    };
    let mut svi = sv.clone();
    // warm-up (first numeric factorization allocates)
    s.assemble_and_solve(&f)?;
    let (mut ta, mut tf, mut ts) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..reps.max(1) {
        let t0 = Instant::now();
        s.assemble(&f)?;
        let t1 = Instant::now();
        s.factor()?;
        let t2 = Instant::now();
        s.solve()?;
        let t3 = Instant::now();
        ta.push((t1 - t0).as_secs_f64() * 1e3);
        tf.push((t2 - t1).as_secs_f64() * 1e3);
        ts.push((t3 - t2).as_secs_f64() * 1e3);
    }
    let (residual, ldlt_fallbacks) = (s.relative_residual(), s.ldlt_fallbacks());
    // The time stepper's regime: reuse the factorization over a run of
    // solves, the object moving and S changing a little every step (not
    // along a straight line: the quadratic GMRES start would be exact), and
    // factor afresh when Reuse::default says so (after 200 solves or 10
    // GMRES iterations): the mean includes those refactorizations.
    s.set_reuse(Some(super::Reuse::default()));
    s.assemble_and_solve(&f)?;
    let mut its = 0usize;
    let x0 = s.position();
    let steps = reuse_steps(s.n_dofs());
    let t0 = Instant::now();
    for i in 1..=steps {
        // a smooth path that no low-order extrapolation follows exactly:
        // an arc of radius 0.02 at 2e-4 per step, S oscillating by 10%
        let a = 0.01 * i as f64;
        let x = [x0[0] + 0.02 * a.sin(), x0[1] + 0.02 * (1.0 - a.cos())];
        s.set_position(x)?;
        let amp = 1.0 + 0.1 * (2.0 * a).sin();
        for (o, v) in svi.iter_mut().zip(&sv) {
            *o = amp * v;
        }
        let fi = Forcing { s: Some(&svi), ..f };
        s.assemble(&fi)?;
        s.solve()?;
        its += s.last_iterations();
    }
    let reuse_ms = t0.elapsed().as_secs_f64() * 1e3 / steps as f64;
    Ok(BenchRow {
        k,
        n_theta,
        n_r,
        n_dofs: s.n_dofs(),
        nnz: s.nnz(),
        assembly_ms: median(&mut ta),
        factor_ms: median(&mut tf),
        solve_ms: median(&mut ts),
        residual,
        ldlt_fallbacks,
        reuse_ms,
        reuse_iterations: its as f64 / steps as f64,
    })
}

/// The default table: k = 2..5, meshes from about 2,000 to about 50,000
/// unknowns.
pub fn bench_stokes_default(reps: usize) -> Result<Vec<BenchRow>> {
    let cases = [
        (2, 32, 6),
        (2, 64, 8),
        (2, 128, 16),
        (2, 256, 24),
        (3, 32, 4),
        (3, 48, 6),
        (3, 96, 12),
        (3, 160, 18),
        (4, 16, 4),
        (4, 32, 4),
        (4, 64, 8),
        (4, 128, 12),
        (5, 16, 3),
        (5, 24, 4),
        (5, 48, 8),
        (5, 96, 12),
    ];
    cases
        .iter()
        .map(|&(k, nt, nr)| bench_stokes(k, nt, nr, reps))
        .collect()
}
