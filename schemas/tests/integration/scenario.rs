//! Scenario parsing, overrides and validation: every rejection names its key,
//! its value and the allowed range.

use activenem_schemas::scenario::{
    Container, ContainerKind, Dof, InitialState, Scenario, ScenarioError,
};
use std::path::PathBuf;

fn scenarios_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/scenarios")
}

fn parse(text: &str, sets: &[&str]) -> Result<Scenario, ScenarioError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(text, &sets)
}

/// Asserts that `text` with `sets` is rejected with a message containing all
/// of `needles` (the key, the value, the allowed range).
fn rejects(text: &str, sets: &[&str], needles: &[&str]) {
    let err = parse(text, sets)
        .expect_err("should be rejected")
        .to_string();
    for n in needles {
        assert!(err.contains(n), "message {err:?} lacks {n:?}");
    }
}

#[test]
fn empty_file_gives_defaults_that_validate() {
    let s = parse("", &[]).unwrap();
    assert_eq!(s.physics.alpha, 5.0);
    assert_eq!(s.physics.beta, 0.5);
    assert_eq!(s.geometry.container, ContainerKind::Circle);
    assert_eq!(s.container(), Container::Circle { r: 2.0 });
    assert_eq!(s.object.dofs(), [Dof::Free; 3]);
}

#[test]
fn every_scene_file_parses_and_validates_and_has_a_smoke_variant() {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(scenarios_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let s = Scenario::from_file(&path, &[])
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(
                s.name,
                path.file_stem().unwrap().to_str().unwrap(),
                "{}: name must match the file",
                path.display()
            );
            assert!(
                !s.description.is_empty(),
                "{}: no description",
                path.display()
            );
            // the resolved TOML parses back to the same scenario
            assert_eq!(Scenario::from_toml_str(&s.to_toml(), &[]).unwrap(), s);
            names.push(s.name);
        }
    }
    assert!(
        names.len() >= 25,
        "expected the 12 scenes, their smoke variants and the default"
    );
    for n in &names {
        if n != "default" && !n.ends_with("_smoke") {
            assert!(
                names.contains(&format!("{n}_smoke")),
                "{n} has no smoke variant"
            );
        }
    }
    for n in names.iter().filter(|n| n.ends_with("_smoke")) {
        let s = Scenario::from_file(&scenarios_dir().join(format!("{n}.toml")), &[]).unwrap();
        assert!(s.run.t_end <= 10.0, "{n}: a smoke run must be short");
    }
}

#[test]
fn overrides_apply_to_any_key() {
    let s = parse(
        "",
        &[
            "physics.alpha=4.8",
            "geometry.object_centre=[0.5, 0]",
            "initial.state=uniform",
            "object.u_x=0.001",
            "object.omega=\"free\"",
            "discretisation.k=4",
            "physics.ramp.zeta.to=1.0",
            "physics.ramp.zeta.t_start=10",
            "physics.ramp.zeta.t_end=20",
        ],
    )
    .unwrap();
    assert_eq!(s.physics.alpha, 4.8);
    assert_eq!(s.geometry.object_centre, [0.5, 0.0]);
    assert_eq!(s.initial.state, InitialState::Uniform);
    assert_eq!(s.object.u_x, Dof::Prescribed(0.001));
    assert_eq!(s.object.omega, Dof::Free);
    assert_eq!(s.discretisation.k, 4);
    assert_eq!(s.physics.at(15.0).zeta, 0.85);
    assert_eq!(s.physics.at(0.0).zeta, 0.7);
    assert_eq!(s.physics.at(100.0).zeta, 1.0);
}

#[test]
fn malformed_overrides_are_rejected() {
    rejects(
        "",
        &["physics.alpha"],
        &["--set physics.alpha", "section.key=value"],
    );
    rejects("", &["=3"], &["key is empty"]);
    rejects(
        "[physics]\nalpha = 5\n",
        &["physics.alpha.x=3"],
        &["physics.alpha", "not a section"],
    );
    rejects(
        "",
        &["physics.alpha.x=3"],
        &["physics.alpha", "expected a value, found a table"],
    );
    rejects("", &["physics.alfa=3"], &["physics.alfa", "alpha, beta"]);
}

#[test]
fn unknown_keys_are_named_with_the_allowed_ones() {
    rejects(
        "[physics]\nalfa = 1\n",
        &[],
        &["physics.alfa", "alpha, beta, zeta, d_t, d_r"],
    );
    rejects(
        "[phisics]\nalpha = 1\n",
        &[],
        &["`phisics`", "geometry, physics"],
    );
    rejects(
        "[run.stop]\nspeed = 1\n",
        &[],
        &["run.stop.speed", "settle_speed"],
    );
    rejects(
        "[physics.ramp.alpha]\nto = 1\nt_start = 0\nt_end = 1\nslope = 2\n",
        &[],
        &["physics.ramp.alpha.slope", "to, t_start, t_end"],
    );
    rejects(
        "[physics.ramp.beta]\nto = 1\n",
        &[],
        &["physics.ramp.beta", "alpha, zeta, d_t"],
    );
}

#[test]
fn nan_and_infinite_numbers_are_rejected() {
    rejects(
        "[physics]\nalpha = nan\n",
        &[],
        &["physics.alpha", "NaN", "finite"],
    );
    rejects(
        "[physics]\nzeta = inf\n",
        &[],
        &["physics.zeta", "inf", "finite"],
    );
    rejects(
        "[geometry]\nobject_centre = [0.1, -inf]\n",
        &[],
        &["geometry.object_centre[1]", "finite"],
    );
    rejects(
        "",
        &["discretisation.dt=nan"],
        &["discretisation.dt", "finite"],
    );
}

#[test]
fn non_positive_diffusivities_steps_and_times_are_rejected() {
    rejects("[physics]\nd_t = 0\n", &[], &["physics.d_t = 0", "(0, 10]"]);
    rejects(
        "[physics]\nd_t = -0.01\n",
        &[],
        &["physics.d_t = -0.01", "(0, 10]"],
    );
    rejects(
        "[physics]\nd_r = 0.0\n",
        &[],
        &["physics.d_r = 0", "(0, 10]"],
    );
    rejects(
        "[discretisation]\ndt = 0\n",
        &[],
        &["discretisation.dt = 0", "(0, 10]"],
    );
    rejects(
        "[discretisation]\ndt = -1\n",
        &[],
        &["discretisation.dt = -1"],
    );
    rejects(
        "[run]\nt_end = 0\n",
        &[],
        &["run.t_end = 0", "(0, 1000000000]"],
    );
    rejects("[run]\nt_end = -5\n", &[], &["run.t_end = -5"]);
    rejects(
        "[run]\noutput_interval = 0\n",
        &[],
        &["run.output_interval = 0"],
    );
}

#[test]
fn element_order_outside_2_to_7_is_rejected() {
    rejects(
        "[discretisation]\nk = 1\n",
        &[],
        &["discretisation.k = 1", "2..=7"],
    );
    rejects(
        "[discretisation]\nk = 8\n",
        &[],
        &["discretisation.k = 8", "2..=7"],
    );
    for k in 2..=7 {
        parse(&format!("[discretisation]\nk = {k}\n"), &[]).unwrap();
    }
    rejects(
        "[discretisation]\nn_theta = 2\n",
        &[],
        &["discretisation.n_theta = 2", "4..=1024"],
    );
    rejects(
        "[discretisation]\nn_r = 0\n",
        &[],
        &["discretisation.n_r = 0", "1..=256"],
    );
    rejects(
        "[discretisation]\ngrading = 0.5\n",
        &[],
        &["discretisation.grading = 0.5", "[1, 100]"],
    );
    rejects(
        "[discretisation]\nray_clustering = 0.95\n",
        &[],
        &["discretisation.ray_clustering = 0.95", "[0, 0.9]"],
    );
    rejects(
        "[geometry]\ncontainer = \"rounded_square\"\nhalf_side = 1.9\ncorner_radius = 0.2\nobject_centre = [0.3, 0.0]\n[discretisation]\nray_clustering = 0.5\n",
        &[],
        &["discretisation.ray_clustering = 0.5", "rounded square"],
    );
    parse("[discretisation]\nray_clustering = 0.9\n", &[]).unwrap();
    rejects(
        "[discretisation]\ncontact_clustering = 0.85\n",
        &[],
        &["discretisation.contact_clustering = 0.85", "[0, 0.8]"],
    );
    rejects(
        "[geometry]\ncontainer = \"ellipse\"\nsemi_axes = [2.2, 1.8]\n[discretisation]\ncontact_clustering = 0.3\n",
        &[],
        &["discretisation.contact_clustering = 0.3", "circle only"],
    );
    parse("[discretisation]\ncontact_clustering = 0.3\n", &[]).unwrap();
    rejects(
        "[discretisation.solver]\nnode_dip_limit = 0.2\n",
        &[],
        &["discretisation.solver.node_dip_limit = 0.2", "[0, 0.05]"],
    );
    rejects(
        "[discretisation.solver]\ndips = \"maybe\"\n",
        &[],
        &["discretisation.solver.dips", "maybe"],
    );
}

#[test]
fn object_must_start_strictly_inside_the_container() {
    // circle R = 2, a = 1: |x_o| < 1
    rejects(
        "[geometry]\nobject_centre = [1.0, 0.0]\n",
        &[],
        &[
            "geometry.object_centre = [1, 0]",
            "not strictly inside",
            "circle:2",
        ],
    );
    rejects(
        "[geometry]\nobject_centre = [0.8, 0.8]\n",
        &[],
        &["geometry.object_centre"],
    );
    parse("[geometry]\nobject_centre = [0.99, 0.0]\n", &[]).unwrap();
    // inside, but closer to the wall than run.stop.min_gap (0.005): sim
    // would stop at step 0, so check says so
    rejects(
        "[geometry]\nobject_centre = [0.998, 0.0]\n",
        &[],
        &[
            "geometry.object_centre = [0.998, 0]",
            "run.stop.min_gap = 0.005",
        ],
    );
    parse(
        "[geometry]\nobject_centre = [0.998, 0.0]\n[run.stop]\nmin_gap = 1e-3\n",
        &[],
    )
    .unwrap();
    // ellipse 2.2 x 1.8: along y the limit is 0.8, along x 1.2 (minus the curvature effect)
    let ellipse = "[geometry]\ncontainer = \"ellipse\"\nsemi_axes = [2.2, 1.8]\n";
    parse(&format!("{ellipse}object_centre = [0.0, 0.79]\n"), &[]).unwrap();
    rejects(
        &format!("{ellipse}object_centre = [0.0, 0.81]\n"),
        &[],
        &["geometry.object_centre", "ellipse:2.2x1.8"],
    );
    // rounded square, half-side 1.9, corner 0.2: along x the limit is 0.9
    let square =
        "[geometry]\ncontainer = \"rounded_square\"\nhalf_side = 1.9\ncorner_radius = 0.2\n";
    parse(&format!("{square}object_centre = [0.89, 0.0]\n"), &[]).unwrap();
    rejects(
        &format!("{square}object_centre = [0.91, 0.0]\n"),
        &[],
        &["geometry.object_centre", "rounded_square:1.9r0.2"],
    );
    // and the container keys must match the kind
    // a kind without its size keys gets the paper's container
    let e = parse("[geometry]\ncontainer = \"ellipse\"\n", &[]).unwrap();
    assert_eq!(e.container(), Container::Ellipse { a: 2.2, b: 1.8 });
    rejects(
        "[geometry]\ncontainer = \"ellipse\"\nradius = 2.0\n",
        &[],
        &["geometry.radius", "no meaning for container = \"ellipse\""],
    );
    rejects(
        "[geometry]\ncontainer = \"rounded_square\"\nradius = 2.0\nhalf_side = 1.9\n",
        &[],
        &["geometry.radius"],
    );
    rejects(
        "[geometry]\ncontainer = \"rounded_square\"\nhalf_side = 1.9\n",
        &["geometry.radius=2"],
        &["geometry.radius"],
    );
    // the corner radius is checked by the one container check: 0 < c <= h
    for c in ["0", "2.5"] {
        rejects(
            square,
            &[&format!("geometry.corner_radius={c}")],
            &["geometry.corner_radius", c, "(0, 1.9]"],
        );
    }
}

/// Work a run cannot do, refused before it starts: more nodes than memory
/// holds (inside every count's range), more than 1e8 steps, and times that
/// are not whole numbers of steps (they would be rounded to another time).
#[test]
fn runs_too_large_or_off_the_step_grid_are_refused() {
    rejects(
        "",
        &[
            "discretisation.k=6",
            "discretisation.n_theta=1024",
            "discretisation.n_r=256",
        ],
        &["discretisation.nodes", "9443328", "1..=400000"],
    );
    rejects(
        "",
        &["discretisation.dt=1e-12"],
        &["run.t_end", "steps", "at most 1e8"],
    );
    rejects(
        "",
        &["discretisation.dt=0.1", "run.t_end=1.05"],
        &[
            "run.t_end = 1.05",
            "10.5",
            "whole multiple of discretisation.dt",
        ],
    );
    rejects(
        "",
        &["discretisation.dt=0.04", "run.output_interval=0.25"],
        &["run.output_interval = 0.25", "6.25"],
    );
    parse("", &["discretisation.dt=0.05", "run.output_interval=0.25"]).unwrap();
}

#[test]
fn solver_settings_are_validated_keys_with_the_measured_defaults() {
    let s = parse("", &[]).unwrap();
    let sv = &s.discretisation.solver;
    assert!(sv.stokes_reuse && sv.d_reuse);
    assert_eq!((sv.stokes_tol, sv.d_tol), (1e-8, 1e-10));
    assert_eq!((sv.stokes_max_age, sv.d_max_age), (200, 200));
    // recorded in the resolved scenario, and read back the same
    let again = Scenario::from_toml_str(&s.to_toml(), &[]).unwrap();
    assert_eq!(again.discretisation.solver, *sv);
    let s = parse(
        "[discretisation.solver]\nclosure = \"newton\"\nfactorization = \"simplicial\"\n",
        &["discretisation.solver.d_reuse=false"],
    )
    .unwrap();
    assert!(!s.discretisation.solver.d_reuse);
    rejects(
        "",
        &["discretisation.solver.stokes_tol=0.1"],
        &["discretisation.solver.stokes_tol", "0.1"],
    );
    rejects(
        "",
        &["discretisation.solver.d_max_iterations=0"],
        &["discretisation.solver.d_max_iterations", "1..=1000"],
    );
    rejects(
        "[discretisation.solver]\nreuse = true\n",
        &[],
        &["discretisation.solver.reuse", "stokes_reuse"],
    );
    rejects(
        "",
        &["discretisation.k=8"],
        &["discretisation.k", "8", "2..=7"],
    );
}

#[test]
fn ramps_that_leave_the_allowed_range_are_rejected() {
    rejects(
        "[physics.ramp.d_t]\nto = -0.001\nt_start = 0\nt_end = 100\n",
        &[],
        &["physics.ramp.d_t.to = -0.001", "leaves", "(0, 10]"],
    );
    rejects(
        "[physics.ramp.zeta]\nto = -1\nt_start = 0\nt_end = 100\n",
        &[],
        &["physics.ramp.zeta.to = -1", "[0, 100]"],
    );
    rejects(
        "[physics.ramp.alpha]\nto = 1000\nt_start = 0\nt_end = 100\n",
        &[],
        &["physics.ramp.alpha.to = 1000", "[-100, 100]"],
    );
    rejects(
        "[physics.ramp.alpha]\nto = 4\nt_start = 100\nt_end = 50\n",
        &[],
        &["physics.ramp.alpha.t_end = 50", "end after it starts"],
    );
    rejects(
        "[physics.ramp.alpha]\nto = 4\nt_start = -1\nt_end = 50\n",
        &[],
        &["physics.ramp.alpha.t_start = -1"],
    );
}

#[test]
fn other_ranges_and_types() {
    rejects(
        "[initial]\nlam1 = 0.6\n",
        &[],
        &["initial.lam1 = 0.6", "[0, 0.5]"],
    );
    rejects(
        "[initial]\nnoise = 2\n",
        &[],
        &["initial.noise = 2", "[0, 1]"],
    );
    rejects(
        "[initial]\nstate = \"spiral\"\n",
        &[],
        &["initial.state", "spiral"],
    );
    rejects(
        "[physics]\nalpha = \"five\"\n",
        &[],
        &["physics.alpha", "five"],
    );
    rejects("[object]\nu_x = \"loose\"\n", &[], &["object.u_x", "free"]);
    rejects(
        "[object]\nfixed = true\nu_x = 0.1\n",
        &[],
        &["object.u_x = 0.1", "object.fixed"],
    );
    rejects(
        "[object]\nomega = 100\n",
        &[],
        &["object.omega = 100", "[-10, 10]"],
    );
    rejects(
        "[output]\nfields = [\"u\"]\n",
        &[],
        &["output.fields", "\"d\""],
    );
    rejects("[output]\nfields = [\"q\"]\n", &[], &["output.fields"]);
    rejects("[run.stop]\nmin_gap = 0\n", &[], &["run.stop.min_gap = 0"]);
    rejects("[physics]\nalpha = ", &[], &["not valid TOML"]);
}

#[test]
fn container_signed_distance_matches_closed_forms() {
    let c = Container::Circle { r: 2.0 };
    assert!((c.signed_distance([0.3, 0.4]) - 1.5).abs() < 1e-15);
    let e = Container::Ellipse { a: 2.2, b: 1.8 };
    assert!((e.signed_distance([0.0, 0.0]) - 1.8).abs() < 1e-12);
    // nearest point from (0.5, 0): minimise 1.6 c^2 - 2.2 c + 3.49 over c = cos t
    assert!((e.signed_distance([0.5, 0.0]) - 2.73375f64.sqrt()).abs() < 1e-12);
    assert!((e.signed_distance([0.0, 2.0]) + 0.2).abs() < 1e-12);
    let s = Container::RoundedSquare { h: 1.9, c: 0.2 };
    assert!((s.signed_distance([0.5, 0.0]) - 1.4).abs() < 1e-15);
    // on a straight side, then towards the corner arc centred at (1.7, 1.7)
    assert!((s.signed_distance([1.6, 1.6]) - 0.3).abs() < 1e-12);
    let corner = 0.2 - (2.0f64 * 0.01).sqrt();
    assert!((s.signed_distance([1.8, 1.8]) - corner).abs() < 1e-12);
    assert!(s.signed_distance([1.89, 1.89]) < 0.0);
    assert!((c.gap([0.5, 0.0], 1.0) - 0.5).abs() < 1e-15);
}
