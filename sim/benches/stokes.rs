//! Criterion bench of one Stokes step (assemble + numeric LU + solve).

use activenem_sim::geometry::Container;
use activenem_sim::mesh::Mesh;
use activenem_sim::stokes::{Forcing, RigidDof, StokesSolver};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("stokes_step");
    g.sample_size(20);
    for &(k, nt, nr) in &[(2usize, 64usize, 8usize), (3, 48, 6), (4, 32, 4)] {
        let mesh = Mesh::new(Container::PAPER_CIRCLE, 1.0, k, nt, nr, 2.0).expect("mesh");
        let mut s = StokesSolver::new(mesh, None, [0.5, 0.2]).expect("solver");
        s.set_rigid([RigidDof::Free; 3]);
        let nq = s.n_quadrature();
        let sf: Vec<f64> = (0..3 * nq).map(|i| ((i % 3) as f64) * 0.1 + 0.05).collect();
        let f = Forcing {
            beta: 0.0,
            s: None,
            sigma_f: Some(&sf),
            body: None,
        };
        s.assemble_and_solve(&f).expect("solve");
        let name = format!("k{k}_nt{nt}_nr{nr}_dofs{}", s.n_dofs());
        g.bench_function(name, |b| {
            b.iter(|| s.assemble_and_solve(&f).expect("solve"));
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
