//! `activenem study precision` on the smoke fixed point: the time-step
//! family about dt = 0.125 (0.5, 0.25, 0.125, 0.0625) and a reference finer
//! in everything, to t = 20. The coarsest rung leaves the physical set at
//! t = 16 (measured with `activenem sim`), so the study charts a failure.

use super::{activenem, scenarios, stderr};
use activenem_schemas::tables::{ObjectRow, PrecisionRow, read_table};

/// `activenem study <command>` of the smoke fixed point about dt = 0.125,
/// to t = 20, one run at a time, with the families and flags given.
fn smoke<'a>(command: &'a str, families: &'a str, out: &'a str, flags: &[&'a str]) -> Vec<String> {
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    let mut args: Vec<String> = [
        "study",
        command,
        scene.to_str().unwrap(),
        "--families",
        families,
        "--set",
        "discretisation.dt=0.125",
        "--set",
        "run.t_end=20",
        "--set",
        "run.checkpoint_interval=10",
        "-j",
        "1",
        "-o",
        out,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.extend(flags.iter().map(|s| s.to_string()));
    args
}

/// Every rung is a row per observable with its cost and its error against
/// the reference run's value; the failed rung says how and when it failed;
/// a rerun reuses the finished runs and writes the same table; a family that does
/// not exist is refused by name.
#[test]
fn study_precision_charts_each_run_against_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("study");
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    let args = smoke(
        "precision",
        "dt",
        out.to_str().unwrap(),
        &[
            "--observable",
            "r_o_at:20",
            "--observable",
            "r_o_max",
            "--tol",
            "1e-3",
        ],
    );
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = activenem(&args, dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let (rows, _) = read_table::<PrecisionRow>(&out.join("precision.parquet")).unwrap();
    let rungs: Vec<(&str, &str, f64)> = rows
        .iter()
        .filter(|r| r.observable == "r_o_at:20")
        .map(|r| (r.family.as_str(), r.run.as_str(), r.dt))
        .collect();
    assert_eq!(
        rungs,
        [
            ("dt", "k2_12x2_dt0.5", 0.5),
            ("dt", "k2_12x2_dt0.25", 0.25),
            ("dt", "k2_12x2_dt0.125", 0.125),
            ("dt", "k2_12x2_dt0.0625", 0.0625),
            ("reference", "k3_24x4_dt0.0625", 0.0625),
        ]
    );
    assert_eq!(rows.len(), 10);
    let coarse = &rows[0];
    assert_eq!(coarse.state, "failed");
    assert_eq!(coarse.failure.as_deref(), Some("lam1 guard (node)"));
    assert_eq!(coarse.t_reached, Some(16.0));
    assert_eq!((coarse.value, coarse.error), (None, None));
    for r in &rows {
        assert!(r.sim_cpu_s.is_some_and(|c| c >= 0.0), "{r:?}");
        assert!(r.wall_s.is_some_and(|w| w > 0.0), "{r:?}");
        if r.state != "done" {
            continue;
        }
        let (objects, _) =
            read_table::<ObjectRow>(&out.join("runs").join(&r.run).join("object.parquet")).unwrap();
        // the values are the runs' own
        let value = if r.observable == "r_o_max" {
            objects.iter().map(|o| o.r).fold(f64::MIN, f64::max)
        } else {
            // the frame nearest t = 20
            objects
                .iter()
                .min_by(|a, b| (a.t - 20.0).abs().total_cmp(&(b.t - 20.0).abs()))
                .unwrap()
                .r
        };
        assert_eq!(r.value, Some(value), "{r:?}");
        let reference = rows
            .iter()
            .find(|x| x.family == "reference" && x.observable == r.observable)
            .unwrap()
            .value
            .unwrap();
        assert_eq!(r.reference, Some(reference));
        assert_eq!(r.error, Some((value - reference).abs()));
    }
    // k = 2 on 12 x 2 against k = 3 on 24 x 4: the spatial error (4.4e-4
    // in r_o at t = 20) bounds what a smaller dt can buy
    let errs: Vec<f64> = rows
        .iter()
        .filter(|r| r.observable == "r_o_at:20" && r.family == "dt")
        .skip(1)
        .map(|r| r.error.unwrap())
        .collect();
    assert!(errs.windows(2).all(|w| w[1] < w[0]), "{errs:?}");
    assert!(errs[2] > 0.9 * errs[0], "{errs:?}");
    for f in [
        "precision_r_o_at_20.png",
        "precision_r_o_at_20.svg",
        "precision_r_o_max.png",
    ] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 1000, "{f}");
    }
    let md = std::fs::read_to_string(out.join("precision.md")).unwrap();
    assert!(md.contains("failed: lam1 guard (node)"), "{md}");
    assert!(
        md.contains("The cheapest run within 1e-3 of the reference: k2_12x2_dt0.25"),
        "{md}"
    );
    // a rerun reuses every run
    let o = activenem(&args, dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("4 already done"), "{stdout}");
    let (again, _) = read_table::<PrecisionRow>(&out.join("precision.parquet")).unwrap();
    // (the failed rung is tried again, at a new cost)
    let key = |r: &PrecisionRow| (r.run.clone(), r.observable.clone(), r.value, r.error);
    assert_eq!(
        again.iter().map(key).collect::<Vec<_>>(),
        rows.iter().map(key).collect::<Vec<_>>()
    );
    assert_eq!(again[2..], rows[2..]);
    // bad input names the flag and the allowed values
    let o = activenem(
        &[
            "study",
            "precision",
            scene.to_str().unwrap(),
            "--families",
            "grading",
            "--list",
        ],
        dir.path(),
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o)
            .contains("`grading` is not a family (allowed: mesh, k, k-mesh, dt, closure, remedy)"),
        "{}",
        stderr(&o)
    );
}

/// `study recommend` picks the cheapest run within the tolerance, raises
/// its step to the largest of the `dt` family that moves the observable by
/// at most a tenth of the tolerance and what the run's error leaves of it,
/// runs that and reports it beside the
/// scene's own; without --tol it says what is missing.
#[test]
fn study_recommend_runs_the_cheapest_configuration_within_the_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rec");
    let (tol, o) = (1e-4, "r_o_at:20");
    let args = smoke(
        "recommend",
        "mesh,dt",
        out.to_str().unwrap(),
        &["--observable", o, "--tol", "1e-4"],
    );
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out_ = activenem(&args, dir.path());
    assert!(out_.status.success(), "{}", stderr(&out_));
    let (rows, _) = read_table::<PrecisionRow>(&out.join("precision.parquet")).unwrap();
    let done: Vec<&PrecisionRow> = rows.iter().filter(|r| r.state == "done").collect();
    // the rule, applied to the table by hand
    let best = done
        .iter()
        .filter(|r| r.family != "reference" && r.error.unwrap() <= tol)
        .min_by(|a, b| a.sim_cpu_s.unwrap().total_cmp(&b.sim_cpu_s.unwrap()))
        .unwrap();
    let dts: Vec<&&PrecisionRow> = done.iter().filter(|r| r.family == "dt").collect();
    let own = dts.iter().find(|r| r.dt == best.dt).unwrap().value.unwrap();
    let slack = tol - best.error.unwrap();
    let dt = dts
        .iter()
        .filter(|r| (r.value.unwrap() - own).abs() <= (tol / 10.0).min(slack))
        .map(|r| r.dt)
        .fold(best.dt, f64::max);
    let pick = format!("k{}_{}x{}_dt{dt}", best.k, best.n_theta, best.n_r);
    let md = std::fs::read_to_string(out.join("recommend.md")).unwrap();
    assert!(
        md.contains(&format!("| recommended | {pick} |")),
        "{pick}\n{md}"
    );
    assert!(md.contains("| the scene's own | k2_12x2_dt0.125 |"), "{md}");
    // the recommendation was run, and meets the tolerance
    let line = md.lines().find(|l| l.starts_with("| recommended")).unwrap();
    assert!(line.contains("| yes |"), "{line}");
    assert!(
        out.join("runs").join(&pick).join("object.parquet").exists(),
        "{pick}"
    );
    let args_no_tol: Vec<&str> = args
        .iter()
        .copied()
        .filter(|a| *a != "--tol" && *a != "1e-4")
        .collect();
    let o3 = activenem(&args_no_tol, dir.path());
    assert!(!o3.status.success());
    assert!(stderr(&o3).contains("needs --tol"), "{}", stderr(&o3));
}

/// `study stability` over zeta and dt on the smoke fixed point, each run to
/// t = 20: the explicit alignment terms stiffen with zeta, so the largest
/// step that runs through falls (1 at zeta = 0.5, 0.25 at 0.7, 0.125 at 2,
/// measured), and every stop is the nodal lam1 guard, at the time the run
/// reached; bad flags, keys and values are named before anything runs.
#[test]
fn study_stability_maps_where_runs_stop_and_how() {
    use activenem_schemas::tables::StabilityRow;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("stab");
    let scene = scenarios().join("circle_fixed_point_smoke.toml");
    let args = [
        "study",
        "stability",
        scene.to_str().unwrap(),
        "--over",
        "physics.zeta=0.5,0.7,2",
        "--dt",
        "0.125,0.25,0.5,1",
        "--t-end",
        "20",
        "-j",
        "1",
        "-o",
        out.to_str().unwrap(),
    ];
    let o = activenem(&args, dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let (rows, _) = read_table::<StabilityRow>(&out.join("stability.parquet")).unwrap();
    assert_eq!(rows.len(), 12);
    let largest = |zeta: f64| {
        rows.iter()
            .filter(|r| r.x == Some(zeta) && r.state == "done")
            .map(|r| r.dt)
            .fold(0.0, f64::max)
    };
    assert_eq!(
        [largest(0.5), largest(0.7), largest(2.0)],
        [1.0, 0.25, 0.125]
    );
    for r in &rows {
        assert_eq!(r.t_end, 20.0);
        match r.state.as_str() {
            "done" => assert_eq!(
                (r.failure.as_deref(), r.t_reached),
                (None, Some(20.0)),
                "{r:?}"
            ),
            _ => {
                assert_eq!(r.failure.as_deref(), Some("lam1 guard (node)"), "{r:?}");
                assert!(r.t_reached.unwrap() < 20.0, "{r:?}");
            }
        }
    }
    // the same stop as the precision study's dt = 0.5 rung: t = 16
    let r = rows
        .iter()
        .find(|r| r.x == Some(0.7) && r.dt == 0.5)
        .unwrap();
    assert_eq!(r.t_reached, Some(16.0));
    assert!(
        std::fs::metadata(out.join("stability_zeta.png"))
            .unwrap()
            .len()
            > 1000
    );
    let md = std::fs::read_to_string(out.join("stability.md")).unwrap();
    assert!(md.contains("- physics.zeta = 0.7: dt = 0.25"), "{md}");
    for (flag, value, says) in [
        ("--over", "physics.zeta", "expected KEY=V1,V2,..."),
        (
            "--dt",
            "0.1,-1",
            "--dt -1: every time step must be finite and > 0",
        ),
        ("--over", "physics.zetta=1,2", "unknown key `physics.zetta`"),
        ("--over", "physics.zeta=0.7,-1", "--over physics.zeta=-1"),
    ] {
        let mut bad: Vec<&str> = args.to_vec();
        let i = bad.iter().position(|a| *a == flag).unwrap();
        bad[i + 1] = value;
        bad.push("--list");
        let o = activenem(&bad, dir.path());
        assert!(!o.status.success());
        assert!(stderr(&o).contains(says), "{}", stderr(&o));
    }
}
