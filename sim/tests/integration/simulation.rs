//! The `Simulation`: determinism, bit-for-bit restart, the smoke scenes,
//! second-order convergence in time, the guards, and the Stokes reuse
//! against a factorization at every step.

use activenem_schemas::scenario::Scenario;
use activenem_sim::simulation::{Ending, MemoryWriter, Schedule, SimError, Simulation};
use std::path::PathBuf;

fn scenarios() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/scenarios")
}

fn coarse(sets: &[&str]) -> Scenario {
    let mut all = vec![
        "discretisation.k=3",
        "discretisation.n_theta=12",
        "discretisation.n_r=2",
        "discretisation.dt=0.05",
        "run.t_end=1",
        "run.output_interval=0.25",
        "run.checkpoint_interval=0.5",
        "initial.lam1=0.2",
    ];
    all.extend_from_slice(sets);
    let sets: Vec<String> = all.iter().map(|s| s.to_string()).collect();
    Scenario::from_file(&scenarios().join("circle_fixed_point.toml"), &sets).unwrap()
}

fn run(s: Scenario) -> (MemoryWriter, Ending) {
    let mut sim = Simulation::from_scenario(s).unwrap();
    let mem = MemoryWriter::new(Schedule::of(&sim.scenario));
    sim.add_writer(Box::new(mem.clone()));
    let ending = sim.run(|_| {}).unwrap();
    (mem, ending)
}

/// Each writer gets the records its own schedule asks for: a writer with
/// frames every other output interval and no object states gets every
/// second frame of one on the run config's schedule, the same bytes, and
/// both get the final checkpoint.
#[test]
fn writers_keep_their_own_schedules() {
    let mut sim = Simulation::new(coarse(&[])).unwrap();
    let all = MemoryWriter::new(Schedule::of(&sim.scenario));
    let run_schedule = all.schedule;
    let sparse = MemoryWriter::new(Schedule {
        frame_every: 2 * run_schedule.frame_every,
        object_every: u64::MAX,
        checkpoint_every: u64::MAX,
        probe_every: 0,
    });
    sim.add_writer(Box::new(all.clone()));
    sim.add_writer(Box::new(sparse.clone()));
    sim.run(|_| {}).unwrap();
    let (a, b) = (all.store.lock().unwrap(), sparse.store.lock().unwrap());
    assert_eq!(a.frames.len(), 5, "t = 0, 0.25, ..., 1");
    let every_other: Vec<_> = a.frames.iter().step_by(2).cloned().collect();
    assert_eq!(b.frames, every_other);
    assert_eq!(b.frames.len(), 3);
    // step 0 is a multiple of every interval: the sparse writer's only
    // object state; the run's writer has one every step (object_every 1)
    assert_eq!(b.objects.len(), 1);
    assert_eq!(a.objects.len(), 21);
    // checkpoints: step 0 (a multiple of every interval) and the end
    assert_eq!(b.checkpoints.len(), 2);
    assert_eq!(b.checkpoints[0], a.checkpoints[0]);
    assert_eq!(b.checkpoints[1], *a.checkpoints.last().unwrap());
    assert!(a.finished && b.finished);
    // probes: every run.defect_every steps (default 5) for the run's
    // writer, step 0 and the last step (20) among them; none for the other
    assert_eq!(a.probes, [0, 5, 10, 15, 20]);
    assert!(b.probes.is_empty());
}

/// Everything recorded but the wall time per step is bit-identical.
#[test]
fn the_same_scenario_gives_bit_identical_output() {
    let (a, _) = run(coarse(&[]));
    let (b, _) = run(coarse(&[]));
    let (mut a, mut b) = (
        a.store.lock().unwrap().clone(),
        b.store.lock().unwrap().clone(),
    );
    assert_eq!(a.frames.len(), 5);
    assert!(a.finished);
    // the only field that is not a function of the scenario: wall time
    for d in a.diagnostics.iter_mut().chain(b.diagnostics.iter_mut()) {
        d.wall_seconds_per_step = 0.0;
    }
    assert_eq!(a, b);
}

#[test]
fn restart_from_a_checkpoint_is_bit_for_bit() {
    let (whole, _) = run(coarse(&["run.t_end=2"]));
    let (first, ending) = run(coarse(&["run.t_end=1"]));
    assert_eq!(ending, Ending::EndTime);
    let ck = first
        .store
        .lock()
        .unwrap()
        .checkpoints
        .last()
        .unwrap()
        .clone();
    assert_eq!(ck.step, 20);
    let mut sim = Simulation::new(coarse(&["run.t_end=2"])).unwrap();
    sim.restore(&ck).unwrap();
    let rest = MemoryWriter::new(Schedule::of(&sim.scenario));
    sim.add_writer(Box::new(rest.clone()));
    sim.run(|_| {}).unwrap();
    let (whole, rest) = (
        whole.store.lock().unwrap().clone(),
        rest.store.lock().unwrap().clone(),
    );
    let tail: Vec<_> = whole
        .frames
        .iter()
        .filter(|f| f.step >= ck.step)
        .cloned()
        .collect();
    assert_eq!(tail.len(), 5);
    assert_eq!(rest.frames, tail, "frames after the restart differ");
    let tail: Vec<_> = whole
        .objects
        .iter()
        .filter(|o| o.step >= ck.step)
        .copied()
        .collect();
    assert_eq!(rest.objects, tail);
    // and a checkpoint with another dt is refused
    let mut other = Simulation::new(coarse(&[
        "discretisation.dt=0.025",
        "run.checkpoint_interval=0.5",
    ]))
    .unwrap();
    assert!(matches!(other.restore(&ck), Err(SimError::Checkpoint(_))));
    // and one whose time is not step x dt (NaN, or edited)
    for t in [f64::NAN, f64::INFINITY, ck.t + 0.5] {
        let mut bad = ck.clone();
        bad.t = t;
        let mut sim = Simulation::new(coarse(&["run.t_end=2"])).unwrap();
        let err = sim.restore(&bad).unwrap_err().to_string();
        assert!(err.contains("is not step 20"), "{t}: {err}");
    }
}

/// The stored reference observables of the smoke scenes.
fn smoke_reference_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/reference/smoke.json")
}

/// Every smoke scene (`data/scenarios/*_smoke.toml`) run to its end, with
/// its observables at the end: the object centre and velocity, and the
/// smallest and largest lam1 over the nodes.
fn smoke_observables() -> Vec<(String, [f64; 6])> {
    let mut out = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(scenarios())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_stem().unwrap().to_str().unwrap().ends_with("_smoke"))
        .collect();
    paths.sort();
    for p in paths {
        let name = p.file_stem().unwrap().to_str().unwrap().to_string();
        let s = Scenario::from_file(&p, &[]).unwrap();
        let t_end = s.run.t_end;
        let (mem, ending) = run(s);
        assert_eq!(ending, Ending::EndTime, "{name}");
        let rec = mem.store.lock().unwrap();
        let last = rec.frames.last().unwrap();
        assert!((last.t - t_end).abs() < 1e-9, "{name}: ended at {}", last.t);
        assert!(
            rec.diagnostics
                .iter()
                .all(|d| d.lam1_min >= 0.0 && d.lam1_max <= 0.5),
            "{name}"
        );
        let o = rec.objects.last().unwrap();
        let d = rec.diagnostics.last().unwrap();
        out.push((name, [o.x_o, o.y_o, o.u_x, o.u_y, d.lam1_min, d.lam1_max]));
    }
    out
}

const SMOKE_KEYS: [&str; 6] = ["x_o", "y_o", "u_x", "u_y", "lam1_min", "lam1_max"];

/// Every smoke scene runs to its end with D physical, and its observables
/// match the stored ones (`data/reference/smoke.json`: this code's own
/// results, a regression reference, not a physical one; written by the
/// ignored test `bless_smoke_references` when a change of the numerics is
/// meant, and the change said in its commit) to 1e-8 relative, far above
/// round-off and far below any change of scheme, tolerance or resolution.
#[test]
fn every_smoke_scenario_runs_and_matches_its_stored_observables() {
    let text = std::fs::read_to_string(smoke_reference_path()).unwrap();
    let refs: serde_json::Value = serde_json::from_str(&text).unwrap();
    let got = smoke_observables();
    assert!(got.len() >= 12, "{} smoke scenes", got.len());
    for (name, values) in &got {
        let want = &refs["scenes"][name];
        assert!(want.is_object(), "{name}: no stored reference");
        for (key, v) in SMOKE_KEYS.iter().zip(values) {
            let w = want[key].as_f64().unwrap();
            let tol = 1e-8 * w.abs().max(1e-6);
            assert!(
                (v - w).abs() <= tol,
                "{name}.{key}: {v:e} against the stored {w:e}"
            );
        }
    }
}

/// Writes `data/reference/smoke.json` from this build (run with
/// `cargo test --release -p activenem-sim --test integration -- --ignored bless_smoke_references`).
#[test]
#[ignore]
fn bless_smoke_references() {
    let mut scenes = serde_json::Map::new();
    for (name, values) in smoke_observables() {
        let m: serde_json::Map<String, serde_json::Value> = SMOKE_KEYS
            .iter()
            .zip(values)
            .map(|(k, v)| (k.to_string(), serde_json::json!(v)))
            .collect();
        scenes.insert(name, serde_json::Value::Object(m));
    }
    let doc = serde_json::json!({
        "source": "activenem's own results for the smoke scenes (data/scenarios/*_smoke.toml) at their t_end: a regression reference, written by the ignored test bless_smoke_references in sim/tests/integration/simulation.rs",
        "observables": "x_o, y_o, u_x, u_y of the last object state; lam1_min, lam1_max of the last diagnostics",
        "scenes": scenes,
    });
    let text = serde_json::to_string_pretty(&doc).unwrap() + "\n";
    let path = smoke_reference_path();
    let tmp = path.with_extension("json.tmp");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, &path).unwrap();
}

/// Object position at t = 1 for dt = 0.04, 0.02, 0.01, 0.005: successive
/// differences fall fourfold (SBDF2 with a BDF1 start step).
#[test]
fn object_position_converges_at_second_order_in_time() {
    let x_at = |dt: f64| {
        let s = coarse(&[
            &format!("discretisation.dt={dt}"),
            "run.output_interval=1",
            "run.checkpoint_interval=1",
        ]);
        let (mem, _) = run(s);
        let f = mem.store.lock().unwrap().frames.last().unwrap().clone();
        assert!((f.t - 1.0).abs() < 1e-12);
        f.x_o
    };
    let xs: Vec<f64> = [0.04, 0.02, 0.01, 0.005]
        .iter()
        .map(|&dt| x_at(dt))
        .collect();
    let d: Vec<f64> = xs.windows(2).map(|w| (w[0] - w[1]).abs()).collect();
    let orders: Vec<f64> = d.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("x_o(1) = {xs:?}\ndifferences {d:?}\norders {orders:?}");
    assert!((orders.last().unwrap() - 2.0).abs() < 0.2, "{orders:?}");
}

#[test]
fn an_unstable_step_stops_the_run_with_a_diagnostic_and_closed_output() {
    let mut sim = Simulation::new(coarse(&[
        "discretisation.dt=3",
        "physics.zeta=8",
        "run.t_end=60",
        "run.output_interval=3",
        "run.checkpoint_interval=3",
    ]))
    .unwrap();
    let mem = MemoryWriter::new(Schedule::of(&sim.scenario));
    sim.add_writer(Box::new(mem.clone()));
    let err = sim.run(|_| {}).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, SimError::Step { .. }), "{msg}");
    assert!(msg.contains("at t = "), "{msg}");
    let rec = mem.store.lock().unwrap();
    assert!(rec.finished, "writers are closed on failure");
    assert!(!rec.frames.is_empty());
}

/// Spatial self-convergence of the object velocity U_x at t = 1 (dt = 0.05
/// fixed, so the time-discrete solution is the limit), against a reference
/// at k = 5 on 24 x 4: raising k on the 12 x 2 mesh converges
/// exponentially, refining the mesh at k = 2 converges at about k + 1.
/// Measured (this test's stderr, 2026-12-15): reference 7.2720e-4;
/// p-errors 4.9e-5, 2.8e-6, 9.5e-7, 1.6e-7 for k = 2..5; h-errors at k = 2
/// 4.9e-5, 6.8e-7, 3.2e-8 (12 x 2, 24 x 4, 48 x 8: orders 6.2, 4.4, above
/// the asymptotic k + 1 = 3 on these coarse meshes).
#[test]
fn object_velocity_converges_under_k_and_mesh_refinement() {
    let u_at = |k: u32, nt: u32, nr: u32| {
        let s = coarse(&[
            &format!("discretisation.k={k}"),
            &format!("discretisation.n_theta={nt}"),
            &format!("discretisation.n_r={nr}"),
            "run.output_interval=1",
            "run.checkpoint_interval=1",
        ]);
        let (mem, _) = run(s);
        let o = *mem.store.lock().unwrap().objects.last().unwrap();
        assert!((o.t - 1.0).abs() < 1e-12);
        o.u_x
    };
    let reference = u_at(5, 24, 4);
    // p-refinement on 12 x 2
    let ep: Vec<f64> = (2..=5)
        .map(|k| (u_at(k, 12, 2) - reference).abs())
        .collect();
    // h-refinement at k = 2
    let eh: Vec<f64> = [(12, 2), (24, 4), (48, 8)]
        .iter()
        .map(|&(nt, nr)| (u_at(2, nt, nr) - reference).abs())
        .collect();
    let orders_h: Vec<f64> = eh.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("U_x(1) reference (k = 5, 24 x 4) {reference:e}");
    eprintln!("  errors under k = 2..5 on 12 x 2: {ep:?}");
    eprintln!("  errors under h at k = 2: {eh:?}, orders {orders_h:?}");
    for w in ep.windows(2) {
        assert!(w[1] < w[0] / 2.5, "no exponential convergence in k: {ep:?}");
    }
    assert!(ep[3] < 1e-3 * reference.abs(), "{ep:?}");
    for o in &orders_h {
        assert!(*o > 2.7, "h-orders {orders_h:?}: {eh:?}");
    }
}

/// The step bench's parts are positive and add up to at most the measured
/// wall time per step; the production time step is stable over t = 1 and a
/// hundredfold one is not.
#[test]
fn step_bench_splits_the_step_and_stability_trials_tell_stable_from_unstable() {
    use activenem_sim::simulation::bench::{Trial, bench_step, stability_trial};
    let s = coarse(&[]);
    let row = bench_step(&s, 2, 5, None).unwrap();
    let p = row.parts;
    for (name, v) in [
        ("closure", p.closure),
        ("stokes assembly", p.stokes_assembly),
        ("stokes solve", p.stokes_solve),
        ("explicit", p.explicit),
        ("d solve", p.d_solve),
    ] {
        assert!(v > 0.0, "{name} = {v}");
    }
    // After the first steps the Stokes solves reuse the factorization of
    // step 0 with GMRES, and the D solves theirs with PCG (a few iterations
    // each), so none of the timed ones factors.
    assert_eq!(p.stokes_refactors, 0.0);
    assert_eq!(p.stokes_factor, 0.0);
    assert_eq!(p.d_refactors, 0.0);
    assert_eq!((p.d_assembly, p.d_factor), (0.0, 0.0));
    assert!(
        (1.0..=10.0).contains(&p.d_iterations),
        "{} PCG iterations per step",
        p.d_iterations
    );
    assert!(
        (1.0..=10.0).contains(&p.gmres_iterations),
        "{} GMRES iterations per step",
        p.gmres_iterations
    );
    assert!(
        p.total() <= row.wall * 1.001,
        "{} > {}",
        p.total(),
        row.wall
    );
    assert!(row.output > 0.0);
    assert_eq!(row.total_dofs, row.stokes_dofs + 2 * row.nodes);
    assert_eq!(stability_trial(&s, 0.05, 1.0).unwrap(), Trial::Stable);
    assert_eq!(stability_trial(&s, 5.0, 10.0).unwrap(), Trial::Unstable);
}

/// The time stepper's Stokes solves reuse an older factorization as a GMRES
/// preconditioner to the relative residual `Reuse::default().tol` (1e-8),
/// and its D solves theirs as a PCG preconditioner (to 1e-10); over 300
/// steps of the default scene (k = 3, 24 x 4, dt = 0.1, the fast transient
/// from lam1 = 0.499) the object centre stays within 1e-9 and D within
/// 1e-8 of factorizations at every step (measured 1.4e-10 and 7.7e-10; with
/// tolerances 1e-10 and 1e-12, 2e-12 and 5e-12; over t = 1000 of the main
/// job the default tolerances move r_o by 2.1e-8 from those, and the
/// time-discretisation error is 2e-5 at this dt).
#[test]
fn reused_factorizations_follow_fresh_ones_at_every_step() {
    use activenem_sim::simulation::params_at;
    let run = |reuse: bool| {
        // The scenario's solver keys, as a user sets them.
        let sets: Vec<String> = if reuse {
            Vec::new()
        } else {
            vec![
                "discretisation.solver.stokes_reuse=false".into(),
                "discretisation.solver.d_reuse=false".into(),
            ]
        };
        let sc = Scenario::from_file(&scenarios().join("default.toml"), &sets).unwrap();
        let mut sim = Simulation::new(sc).unwrap();
        let dt = sim.stepper.dt();
        let mut gmres = 0;
        for _ in 0..300 {
            let t = sim.stepper.state.t;
            let p = params_at(&sim.scenario, t);
            let d_t = params_at(&sim.scenario, t + dt).d_t;
            sim.stepper.advance(&p, d_t).unwrap();
            gmres += sim.stepper.stokes.last_iterations();
        }
        let t = sim.stepper.timings();
        (
            sim.stepper.state.clone(),
            gmres,
            t.d_iterations,
            t.d_refactors,
        )
    };
    let ((a, its, pcg, _), (b, none, pcg_none, refac)) = (run(true), run(false));
    assert_eq!(
        (none, pcg_none),
        (0, 0.0),
        "without reuse every solve factors"
    );
    assert_eq!(refac, 300.0);
    assert!(its > 300, "GMRES ran on most steps ({its} iterations)");
    assert!(pcg > 300.0, "PCG ran on most steps ({pcg} iterations)");
    let dx = (a.x_o[0] - b.x_o[0]).hypot(a.x_o[1] - b.x_o[1]);
    let dd =
        a.d.iter()
            .zip(&b.d)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
    println!(
        "{its} GMRES and {pcg} PCG iterations in 300 steps; |dx_o| = {dx:.2e}, max |dD| = {dd:.2e}"
    );
    assert!(dx < 1e-9, "object centre differs by {dx:.2e}");
    assert!(dd < 1e-8, "D differs by {dd:.2e}");
}

/// `physics.closure` chooses the closure the run evaluates: the fits of the
/// Bingham closure follow the exact one to within their stated error
/// bounds (the degree-12 fit closer than the degree-6 one), and S = D D,
/// which is exact only for perfectly aligned D, departs the most. On the
/// coarse scene (lam1 = 0.2 start, t = 1) the largest change of a nodal D
/// component was 1.1e-5 (fitted-12), 1.5e-4 (fitted-6) and 3.4e-2
/// (quadratic); of r_o, 3.0e-8, 2.1e-7 and 2.3e-5.
#[test]
fn the_closure_model_is_a_scenario_parameter() {
    use activenem_sim::closure::Fitted;
    let last = |model: &str| {
        let (mem, ending) = run(coarse(&[&format!("physics.closure=\"{model}\"")]));
        assert_eq!(ending, Ending::EndTime, "{model}");
        let store = mem.store.lock().unwrap();
        let f = store.frames.last().unwrap().clone();
        (f, *store.objects.last().unwrap())
    };
    let (exact, exact_object) = last("bingham");
    let change = |model: &str| {
        let (f, o) = last(model);
        let dd = f
            .d11
            .iter()
            .zip(&exact.d11)
            .chain(f.d12.iter().zip(&exact.d12))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let dr = (o.x_o.hypot(o.y_o) - exact_object.x_o.hypot(exact_object.y_o)).abs();
        (dd, dr)
    };
    let (f12, f6, quadratic) = (change("fitted-12"), change("fitted-6"), change("quadratic"));
    eprintln!(
        "max |D - D_bingham| and |r_o - r_o,bingham| at t = 1: fitted-12 {f12:?}, fitted-6 {f6:?}, quadratic {quadratic:?}"
    );
    assert!(f12.0 > 0.0 && f12.0 < Fitted::ERROR_BOUND_12, "{f12:?}");
    assert!(f6.0 > f12.0 && f6.0 < Fitted::ERROR_BOUND_6, "{f6:?}");
    assert!(quadratic.0 > 10.0 * f6.0, "{quadratic:?}");
}
