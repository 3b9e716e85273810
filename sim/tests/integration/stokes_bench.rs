//! The timing table (ignored by default; run with
//! `cargo test --release -p activenem-sim --test stokes_bench -- --ignored --nocapture`).

use activenem_sim::stokes::{bench_stokes, bench_stokes_default};

#[test]
fn bench_small_row_runs() {
    let r = bench_stokes(2, 16, 2, 1).unwrap();
    assert!(r.n_dofs > 0 && r.residual < 1e-10 && r.ldlt_fallbacks == 0);
}

#[test]
#[ignore]
fn print_bench_table() {
    println!("k n_theta n_r n_dofs nnz assembly_ms factor_ms solve_ms total_ms residual fallbacks");
    for r in bench_stokes_default(7).unwrap() {
        println!(
            "{} {} {} {} {} {:.3} {:.3} {:.3} {:.3} {:.1e} {}",
            r.k,
            r.n_theta,
            r.n_r,
            r.n_dofs,
            r.nnz,
            r.assembly_ms,
            r.factor_ms,
            r.solve_ms,
            r.assembly_ms + r.factor_ms + r.solve_ms,
            r.residual,
            r.ldlt_fallbacks
        );
    }
}
