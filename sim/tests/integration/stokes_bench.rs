//! The Stokes bench's smallest row runs and solves to round-off (the timing
//! table itself is `activenem bench stokes`, not a test).

use activenem_sim::stokes::bench_stokes;

#[test]
fn bench_small_row_runs() {
    let r = bench_stokes(2, 16, 2, 1).unwrap();
    assert!(r.n_dofs > 0 && r.residual < 1e-10 && r.ldlt_fallbacks == 0);
}
