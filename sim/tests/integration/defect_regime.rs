//! The defect regime's regression: `circle_chaotic_x05` on its former
//! layout (k = 3, 24 x 4, grading 2), from its checkpoint at t = 260
//! (`data/regression/circle_chaotic_x05_24x4_t260.mcap`; how it was made:
//! `data/regression/README.md`), through the defect formation at
//! t ~ 270 that stopped it on an interpolant's dip.

use activenem_schemas::recording::Recording;
use activenem_schemas::scenario::Scenario;
use activenem_sim::simulation::{Ending, MemoryWriter, Schedule, SimError, Simulation};
use activenem_sim::step::StepError;
use std::path::PathBuf;

fn resumed(sets: &[&str]) -> (Simulation, MemoryWriter) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../data/regression/circle_chaotic_x05_24x4_t260.mcap");
    let rec = Recording::open(&path).unwrap();
    let mut all = vec!["run.t_end=275", "run.output_interval=0.5"];
    all.extend_from_slice(sets);
    let sets: Vec<String> = all.iter().map(|s| s.to_string()).collect();
    let scenario = Scenario::from_toml_str(&rec.config.scenario_toml, &sets).unwrap();
    let mut sim = Simulation::new(scenario).unwrap();
    sim.restore(rec.last_checkpoint.as_ref().unwrap()).unwrap();
    let mem = MemoryWriter::new(Schedule::of(&sim.scenario));
    sim.add_writer(Box::new(mem.clone()));
    (sim, mem)
}

/// With the closure taken at the nearest physical D where the interpolant
/// dips between nodes (`dips = "project"`, the default), the run goes
/// through t = 275: every node stays in [0, 1/2] at every step (the nodal
/// guard), the closure only ever sees D in [0, 1/2], and the dips it
/// projects are interpolation errors of at most 1e-2. With
/// `dips = "stop"` the same state stops on the dip, as every run on this
/// layout did.
#[test]
fn circle_chaotic_x05_runs_through_its_former_stop() {
    let (mut sim, mem) = resumed(&[]);
    assert_eq!(sim.run(|_| {}).unwrap(), Ending::EndTime);
    let store = mem.store.lock().unwrap();
    let diags = &store.diagnostics;
    assert_eq!(diags.last().unwrap().t, 275.0);
    let lam1_min = diags
        .iter()
        .map(|d| d.lam1_min)
        .fold(f64::INFINITY, f64::min);
    let lam1_max = diags.iter().map(|d| d.lam1_max).fold(0.0, f64::max);
    let dip = diags
        .iter()
        .map(|d| d.lam1_min_quadrature)
        .fold(f64::INFINITY, f64::min);
    let projected: u64 = diags.iter().map(|d| d.projected_points).sum();
    println!(
        "t = 260 to 275: nodal lam1 in [{lam1_min:.3e}, {lam1_max:.3}], deepest dip {dip:.3e}, {projected} projected point evaluations"
    );
    assert!(
        lam1_min >= -1e-12 && lam1_max <= 0.5,
        "{lam1_min} {lam1_max}"
    );
    assert!(
        projected > 0,
        "the window holds the dips that stopped the run"
    );
    assert!(dip > -1e-2, "a dip of {dip}");

    let (mut stop, _) = resumed(&["discretisation.solver.dips=\"stop\""]);
    let err = stop.run(|_| {}).unwrap_err();
    println!("with dips = \"stop\": {err}");
    assert!(
        matches!(
            err,
            SimError::Step {
                error: StepError::Closure { .. },
                ..
            }
        ),
        "{err}"
    );
}
