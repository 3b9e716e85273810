//! Long validations against the paper's numbers (docs/model.md, "What the paper
//! reports"). Not in the default run:
//!
//! ```text
//! cargo test --release -p activenem-sim --test validation -- --ignored --nocapture
//! ```

use activenem_schemas::scenario::Scenario;
use activenem_sim::simulation::{Ending, MemoryWriter, Schedule, Simulation};
use std::path::PathBuf;

/// The paper's fixed point: alpha = 5, zeta = 0.7, d_T = 0.01, radial
/// m_o = +1 start at x_o = (-0.3, 0) with lam1 = 0.499
/// (`data/scenarios/circle_fixed_point.toml`: k = 4, 16 x 3 elements,
/// dt = 0.2, t_end = 1500, the configuration `activenem study recommend`
/// finds for r_eq to 1e-4).
///
/// Checks: the bulk orders to lam1 in [0.016, 0.026] (by t = 20 here; the
/// paper says t = 2, docs/model.md explains why ~10 is expected), the object
/// overshoots to r_o ~ 0.92 and settles at r_eq = 0.855 +- 0.005 with m_o = +1.
///
/// Run time: 26 s on the 2-core development machine with three other
/// runs on it (7,500 steps, 2026-12-21).
#[test]
#[ignore]
fn the_fixed_point_of_the_paper() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/scenarios/circle_fixed_point.toml");
    let scenario = Scenario::from_file(&path, &[]).unwrap();
    let mut sim = Simulation::new(scenario).unwrap();
    let mem = MemoryWriter::new(Schedule::of(&sim.scenario));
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

/// Wall-ward total force on the held object (fluid on object, projected on
/// the unit vector from the container centre to the object centre) for
/// every recorded object state of a held run to `t_end`.
fn held_force(file: &str, t_end: f64) -> Vec<(f64, f64)> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../data/scenarios")
        .join(file);
    let sets = vec![format!("run.t_end={t_end}")];
    let scenario = Scenario::from_file(&path, &sets).unwrap();
    let mut sim = Simulation::new(scenario).unwrap();
    let mem = MemoryWriter::new(Schedule::of(&sim.scenario));
    sim.add_writer(Box::new(mem.clone()));
    assert_eq!(sim.run(|_| {}).unwrap(), Ending::EndTime);
    let rec = mem.store.lock().unwrap();
    rec.objects
        .iter()
        .map(|o| {
            let r = o.x_o.hypot(o.y_o);
            let (ex, ey) = (o.x_o / r, o.y_o / r);
            let fx = o.force_pressure_x + o.force_viscous_x + o.force_active_x;
            let fy = o.force_pressure_y + o.force_viscous_y + o.force_active_y;
            (o.t, fx * ex + fy * ey)
        })
        .collect()
}

fn window_stats(f: &[(f64, f64)], t0: f64, t1: f64) -> (f64, f64) {
    let w: Vec<f64> = f
        .iter()
        .filter(|(t, _)| *t >= t0 && *t < t1)
        .map(|p| p.1)
        .collect();
    let n = w.len() as f64;
    let mean = w.iter().sum::<f64>() / n;
    let var = w.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Object held fixed at r_o = 0.85 (`circle_held_r085.toml`, k = 3,
/// 24 x 4, dt = 0.1) from the radial start: the m_o = +1 state is steady.
/// Measured to t = 1500 at dt = 0.02 (`activenem run
/// data/scenarios/circle_held_r085.toml --set run.t_end=1500 --set
/// discretisation.dt=0.02`, 2026-12-15): wall-ward force +2.95 +- 0.41 over
/// [200, 400), +0.414 +- 0.021 over [800, 1000), +0.3731 +- 6.2e-4 over
/// [1200, 1500) (towards the wall, as it must be below r_eq = 0.853 of the
/// free object, and decaying to a constant); m_o = +1 and no defects
/// throughout; max lam1 0.098 at the end. At the scene's dt = 0.1 this
/// test's run gives +0.41409 +- 2.1e-2 and +0.37314 +- 6.2e-4.
///
/// Run time: 56 s on the 2-core machine with three other runs on it
/// (15,000 steps, 2026-12-21).
#[test]
#[ignore]
fn held_at_0_85_the_radial_state_is_steady() {
    let f = held_force("circle_held_r085.toml", 1500.0);
    let (m1, s1) = window_stats(&f, 800.0, 1000.0);
    let (m2, s2) = window_stats(&f, 1200.0, 1500.0);
    eprintln!("force [800,1000): {m1:.5} +- {s1:.2e}; [1200,1500): {m2:.5} +- {s2:.2e}");
    assert!(s2 < 2e-3, "still fluctuating: std {s2}");
    assert!(s2 < s1 / 10.0, "not settling: {s1} -> {s2}");
    assert!((m2 - 0.373).abs() < 0.02, "force {m2}");
}

/// Object held fixed at r_o = 0.86 (`circle_held_r086.toml`): the paper's
/// threshold, unsteady. What we see at k = 3, 24 x 4, dt = 0.02 (measured
/// to t = 1500 like the r_o = 0.85 run): the same approach until t ~ 600
/// (wall-ward force +2.54 over [200, 400), +0.61 over [400, 600)), then the
/// m_o = +1 state does not hold: the force swings through zero to -10.7 by
/// t = 800 (away from the wall) and at t = 765 the tracker sees m_o drop to
/// +1/2 and the wall's charge by 1/2 at once (the defect crosses the
/// 0.14-wide gap within one output interval); the new m_o = +1/2 state then
/// settles slowly (-14.69 +- 0.035 over [1200, 1500)). Asserted: the force
/// leaves the r_o = 0.85 branch (changes sign and falls below -5) where the
/// 0.85 run stays positive. The test's own run to t = 1000: +2.539 over
/// [200, 400), first negative at t = 577, minimum -14.04.
///
/// Run time: about 2 minutes (50,000 steps).
#[test]
#[ignore]
fn held_at_0_86_the_radial_state_does_not_hold() {
    let f = held_force("circle_held_r086.toml", 1000.0);
    let (m0, _) = window_stats(&f, 200.0, 400.0);
    let min = f.iter().map(|p| p.1).fold(f64::MAX, f64::min);
    let t_cross = f.iter().find(|p| p.0 > 100.0 && p.1 < 0.0).map(|p| p.0);
    eprintln!("force [200,400): {m0:.4}; min {min:.3}; first negative at t = {t_cross:?}");
    assert!(m0 > 0.0, "the approach: {m0}");
    assert!(min < -5.0, "the radial state held: min force {min}");
}
