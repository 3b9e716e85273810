//! `activenem bench step`: wall time per time step against resolution, split
//! into its parts, and (with `--stability`) the largest stable time step.

use super::DEFAULT_SCENARIO;
use super::in_situ::InSitu;
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::scenario::Scenario;
use activenem_sim::simulation::bench::{StepBenchRow, bench_step, largest_stable_dt};
use anyhow::Context;
use std::process::ExitCode;

/// Options of `activenem bench step`.
#[derive(Debug, Clone)]
pub struct StepBenchOptions {
    /// Timed steps per resolution.
    pub steps: u64,
    /// Also bisect the largest stable dt at two resolutions.
    pub stability: bool,
    /// Scenario overrides applied to the embedded default before the
    /// resolution of each row.
    pub sets: Vec<String>,
}

/// One row of the table: k, n_theta, n_r, grading, ray clustering,
/// contact clustering.
type Row = (u32, u32, u32, f64, f64, f64);

/// The resolutions of the table. k = 3 on 32 x 4 is the paper's resolution
/// (5,186 unknowns against its 4,880); k = 3 on 24 x 4 with grading 2 is
/// the shipped default, and 24 x 8 with grading 1, ray clustering 0.6 and
/// contact clustering 0.3 the chaotic scenes' layout (its cost against the
/// default row is the layout's share, the row without contact clustering
/// the contact map's).
const RESOLUTIONS: [Row; 9] = [
    (2, 32, 4, 2.0, 0.0, 0.0),
    (3, 24, 4, 2.0, 0.0, 0.0),
    (3, 32, 4, 2.0, 0.0, 0.0),
    (3, 32, 6, 2.0, 0.0, 0.0),
    (3, 24, 8, 1.0, 0.6, 0.0),
    (3, 24, 8, 1.0, 0.6, 0.3),
    (4, 24, 4, 2.0, 0.0, 0.0),
    (3, 48, 8, 2.0, 0.0, 0.0),
    (5, 24, 4, 2.0, 0.0, 0.0),
];

fn scenario(sets: &[String], row: Row) -> anyhow::Result<Scenario> {
    let (k, n_theta, n_r, grading, clustering, contact) = row;
    let mut all = vec![
        format!("discretisation.grading={grading:?}"),
        format!("discretisation.ray_clustering={clustering:?}"),
        format!("discretisation.contact_clustering={contact:?}"),
    ];
    all.extend_from_slice(sets);
    all.push(format!("discretisation.k={k}"));
    all.push(format!("discretisation.n_theta={n_theta}"));
    all.push(format!("discretisation.n_r={n_r}"));
    Scenario::from_toml_str(DEFAULT_SCENARIO, &all).context("the bench scenario")
}

fn ms(s: f64) -> f64 {
    s * 1e3
}

fn print_row(r: &StepBenchRow, grading: f64, clustering: f64, contact: f64) {
    let p = &r.parts;
    println!(
        "{:>2} {:>4}x{:<2} {:>4} {:>4} {:>4} {:>6} {:>6} {:>7.2} | {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>5.2} {:>6.3} | {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>5.2} {:>6.3} | {:>6.3} {:>7.3}",
        r.k,
        r.n_theta,
        r.n_r,
        grading,
        clustering,
        contact,
        r.nodes,
        r.total_dofs,
        ms(r.per_step()),
        ms(p.closure),
        ms(p.stokes_geometry),
        ms(p.stokes_assembly),
        ms(p.stokes_factor),
        ms(p.stokes_solve),
        p.gmres_iterations,
        p.stokes_refactors,
        ms(p.explicit),
        ms(p.d_geometry),
        ms(p.d_assembly),
        ms(p.d_factor),
        ms(p.d_solve),
        p.d_iterations,
        p.d_refactors,
        ms(r.output),
        ms(r.probe),
    );
}

/// `activenem bench step`.
pub fn bench_step_cmd(opts: &StepBenchOptions) -> anyhow::Result<ExitCode> {
    if opts.steps == 0 {
        anyhow::bail!("--steps must be at least 1 (got 0)");
    }
    println!(
        "wall ms per time step of the embedded default scenario (alpha = 5, zeta = 0.7, radial start), {} steps after 20 warm-up steps",
        opts.steps
    );
    println!(
        "{:>2} {:>7} {:>4} {:>4} {:>4} {:>6} {:>6} {:>7} | {:>6} {:>6} {:>6} {:>6} {:>6} {:>5} {:>6} | {:>6} {:>6} {:>6} {:>6} {:>6} {:>5} {:>6} | {:>6} {:>7}",
        "k",
        "mesh",
        "grad",
        "clus",
        "cont",
        "nodes",
        "DOFs",
        "step",
        "clos",
        "S.geo",
        "S.asm",
        "S.fac",
        "S.sol",
        "GMRES",
        "refac",
        "D.expl",
        "D.geo",
        "D.asm",
        "D.fac",
        "D.sol",
        "PCG",
        "refac",
        "output",
        "defects"
    );
    for row in RESOLUTIONS {
        let s = scenario(&opts.sets, row)?;
        let d = &s.discretisation;
        let mut observer = InSitu::new(MeshTopology::o_grid(d.k, d.n_theta, d.n_r));
        let r = bench_step(&s, 20, opts.steps, Some(&mut observer))?;
        print_row(&r, row.3, row.4, row.5);
    }
    println!(
        "grad: radial grading; clus: ray clustering toward the far side (discretisation.ray_clustering); cont: contact clustering (discretisation.contact_clustering). DOFs: Stokes unknowns (velocity, 3 rigid, pressure) + D11 + D12. S.*: Stokes geometry, assembly (element data at the quadrature points; the matrix only on steps that factor), factorization, solve (GMRES on the matrix-free operator preconditioned by an older factorization, or triangular solves after a new one); GMRES: iterations per step; refac: fraction of steps that factored (--set discretisation.solver.stokes_reuse=false factors every step, to compare); D.*: explicit right-hand side, geometry, assembly and Cholesky (only on steps that factor), solves (PCG preconditioned by an older Cholesky factorization, or triangular solves after a new one); PCG: iterations per step; refac: fraction of D solves that factored (--set discretisation.solver.d_reuse=false factors every step); output: frame through the MCAP writer amortised over the output interval; defects: in-situ defect detection (the tracker's detector on the last state) amortised over run.defect_every steps (--set run.defect_every=N)."
    );
    if opts.stability {
        println!();
        println!(
            "largest stable dt over t = 20 from the radial start (lam1 = 0.499), bisection to 5%:"
        );
        println!(
            "{:>2} {:>7} {:>8} | {:>12} {:>12}",
            "k", "mesh", "alpha", "stable dt", "unstable dt"
        );
        for (k, nt, nr) in [(3, 24, 4), (3, 32, 6)] {
            for alpha in [5.0, 0.0] {
                let mut sets = opts.sets.clone();
                sets.push(format!("physics.alpha={alpha}"));
                let s = scenario(&sets, (k, nt, nr, 2.0, 0.0, 0.0))?;
                let (a, b) = largest_stable_dt(&s, 20.0, 0.02, 1.28, 0.05)?;
                println!(
                    "{:>2} {:>4}x{:<2} {:>8.1} | {:>12.4} {:>12.4}",
                    k, nt, nr, alpha, a, b
                );
            }
        }
        println!(
            "alpha = 0 has no flow: if its limit equals alpha = 5's, the explicit reaction (alignment, closure, rotational diffusion) terms limit dt, not advection."
        );
    }
    Ok(ExitCode::SUCCESS)
}
