//! Criterion bench of one full time step (closure, the Stokes solve, the D
//! explicit terms, geometry, assembly, Cholesky and solves) of the
//! embedded default scenario (alpha = 5, zeta = 0.7, radial start) at three
//! resolutions, the last (k = 3 on 32 x 4) the paper's. `activenem bench step` prints the same step split into its
//! parts.

use activenem_schemas::scenario::Scenario;
use activenem_sim::simulation::{Simulation, params_at};
use criterion::{Criterion, criterion_group};

const DEFAULT: &str = include_str!("../../data/scenarios/default.toml");

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("time_step");
    g.sample_size(30);
    for (k, nt, nr) in [(2usize, 32usize, 4usize), (3, 24, 4), (3, 32, 4)] {
        let over = [
            format!("discretisation.k={k}"),
            format!("discretisation.n_theta={nt}"),
            format!("discretisation.n_r={nr}"),
        ];
        let sc = Scenario::from_toml_str(DEFAULT, &over).expect("default scenario");
        let mut sim = Simulation::new(sc.clone()).expect("simulation");
        let dt = sim.stepper.dt();
        let mut step = move || {
            let t = sim.stepper.state.t;
            let p = params_at(&sim.scenario, t);
            let d_t = params_at(&sim.scenario, t + dt).d_t;
            sim.stepper.advance(&p, d_t).expect("step");
        };
        // the first steps pay the symbolic analyses
        for _ in 0..20 {
            step();
        }
        let name = format!("k{k}_{nt}x{nr}");
        g.bench_function(name, |b| b.iter(&mut step));
    }
    g.finish();
}

criterion_group!(benches, bench);

/// As `criterion_main!`, with the benches on a rayon worker thread, as
/// `activenem` runs its commands (see its `main`): parallel loops then do
/// not put the calling thread to sleep and wake it every time.
fn main() {
    rayon::scope(|_| benches());
    Criterion::default().configure_from_args().final_summary();
}
