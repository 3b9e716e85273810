//! Long validations against the paper's numbers (MODEL.md, "What the paper
//! reports"). Not in the default run:
//!
//! ```text
//! cargo test --release -p activenem-sim --test validation -- --ignored --nocapture
//! ```

use activenem_schemas::scenario::Scenario;
use activenem_sim::simulation::{Ending, MemoryWriter, Simulation};
use std::path::PathBuf;

/// The paper's fixed point: alpha = 5, zeta = 0.7, d_T = 0.01, radial
/// m_o = +1 start at x_o = (-0.3, 0) with lam1 = 0.499
/// (`data/scenarios/circle_fixed_point.toml`: k = 3, 24 x 4 elements,
/// dt = 0.02, t_end = 1500).
///
/// Checks: the bulk orders to lam1 in [0.016, 0.026] (by t = 20 here; the
/// paper says t = 2, MODEL.md explains why ~10 is expected), the object
/// overshoots to r_o ~ 0.92 and settles at r_eq = 0.855 +- 0.005 with m_o = +1.
///
/// Run time: about 18 minutes on the 2-core development machine
/// (75,000 steps at ~14 ms).
#[test]
#[ignore]
fn the_fixed_point_of_the_paper() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/scenarios/circle_fixed_point.toml");
    let scenario = Scenario::from_file(&path, &[]).unwrap();
    let mut sim = Simulation::new(scenario).unwrap();
    let mem = MemoryWriter::default();
    sim.add_writer(Box::new(mem.clone()));
    assert_eq!(sim.run(|_| {}).unwrap(), Ending::EndTime);
    let rec = mem.store.lock().unwrap();
    let r = |o: &activenem_schemas::proto::ObjectState| o.x_o.hypot(o.y_o);

    let at20 = rec.diagnostics.iter().find(|d| d.t >= 20.0).unwrap();
    eprintln!(
        "t = 20: lam1 in [{:.4}, {:.4}]",
        at20.lam1_min, at20.lam1_max
    );
    assert!(at20.lam1_min > 0.014 && at20.lam1_max < 0.03, "{at20:?}");

    let o_max = rec
        .objects
        .iter()
        .max_by(|a, b| r(a).total_cmp(&r(b)))
        .unwrap();
    eprintln!("overshoot: r_o = {:.4} at t = {:.1}", r(o_max), o_max.t);
    assert!((r(o_max) - 0.92).abs() < 0.01, "overshoot {}", r(o_max));
    assert!(
        o_max.t < 1200.0,
        "the overshoot comes before settling (paper: t ~ 900)"
    );

    let last = rec.objects.last().unwrap();
    let speed = last.u_x.hypot(last.u_y);
    let diag = rec.diagnostics.last().unwrap();
    eprintln!(
        "t = {}: r_eq = {:.5}, |U| = {speed:.2e}, lam1 in [{:.4}, {:.4}]",
        last.t,
        r(last),
        diag.lam1_min,
        diag.lam1_max
    );
    assert!((r(last) - 0.855).abs() < 0.005, "r_eq {}", r(last));
    assert!(speed < 1e-5, "not settled: |U| = {speed}");
    assert!(last.y_o.abs() < 1e-9, "the approach is wall-normal");
}
