//! `activenem track`, `activenem analyze`, `activenem resistance` and the
//! benches of the track and Stokes stages.

use super::safety::{FolderLock, INTERRUPTED, interrupt_flag};
use activenem_analyze::{AnalyzeParams, WorkPrecisionPoint, analyze_runs, work_precision_chart};
use activenem_ground::ogrid::Resolution;
use activenem_sim::geometry::Container;
use activenem_sim::mesh::Mesh;
use activenem_sim::stokes::{bench_stokes_default, resistance_on};
use activenem_track::{TrackParams, track_recording_until};
use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Tracks `recording` into `out` (default: its folder), with its in-situ
/// observations unless `frames_only`; prints the summary.
pub fn track(recording: &Path, out: Option<&Path>, frames_only: bool) -> anyhow::Result<ExitCode> {
    let dir = out.map_or_else(
        || {
            recording
                .parent()
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
        },
        Path::to_path_buf,
    );
    let _lock = FolderLock::take(&dir)?;
    let stop = interrupt_flag();
    let params = TrackParams {
        in_situ: !frames_only,
        ..TrackParams::default()
    };
    match track_recording_until(recording, &dir, &params, &stop) {
        Ok(summary) => {
            println!("{summary}");
            Ok(ExitCode::SUCCESS)
        }
        Err(e @ activenem_track::TrackError::Interrupted { .. }) => {
            eprintln!("{e}");
            Ok(ExitCode::from(INTERRUPTED))
        }
        Err(e) => Err(e.into()),
    }
}

/// Analyses run folders into `out` (default: the single run's folder, or
/// ./analysis for many), each label decided on the last `window` time
/// units if given.
pub fn analyze(
    runs: &[PathBuf],
    out: Option<&Path>,
    window: Option<f64>,
) -> anyhow::Result<ExitCode> {
    let mut params = AnalyzeParams::default();
    if let Some(w) = window {
        if !(w.is_finite() && w > 0.0) {
            bail!("--window = {w}: the window length must be a finite time > 0");
        }
        params.window_length = w;
    }
    let dir = match (out, runs) {
        (Some(d), _) => d.to_path_buf(),
        (None, [one]) => one.clone(),
        (None, _) => PathBuf::from("analysis"),
    };
    let _lock = FolderLock::take(&dir)?;
    let report = analyze_runs(runs, &dir, &params)?;
    for r in &report.rows {
        println!(
            "{:<28} {:<12} T {:>10} amplitude {:>8} r_eq {:>8}  [{:.0}, {:.0}]",
            r.run,
            r.label,
            r.period.map_or("-".into(), |v| format!("{v:.2}")),
            r.amplitude.map_or("-".into(), |v| format!("{v:.4}")),
            r.r_eq.map_or("-".into(), |v| format!("{v:.4}")),
            r.window_start,
            r.window_end
        );
    }
    println!("summary: {}", report.summary_path.display());
    println!("report:  {}", report.report_path.display());
    Ok(ExitCode::SUCCESS)
}

/// Parses `circle:R`, `ellipse:AxB`, `rounded_square:HrC` (the text form
/// of [`Container::describe`]), naming the flag in the error.
pub fn parse_container(spec: &str) -> anyhow::Result<Container> {
    Container::parse(spec).map_err(|e| anyhow::anyhow!("--container: {e}"))
}

/// Arguments of `activenem resistance`.
#[derive(Debug, clap::Args)]
pub struct ResistanceArgs {
    /// Container: circle:R, ellipse:AxB or rounded_square:HrC.
    #[arg(long, default_value = "circle:2")]
    pub container: String,
    /// Object offset r_o >= 0 along x (object centre at (-r_o, 0), as in the
    /// paper); a negative value gets the range error, not a parse error.
    #[arg(long, default_value_t = 0.855, allow_negative_numbers = true)]
    pub ro: f64,
    /// Object radius a.
    #[arg(long, default_value_t = 1.0)]
    pub radius: f64,
    /// Element order k (2..=7).
    #[arg(long, default_value_t = 4)]
    pub k: usize,
    /// Elements around the object.
    #[arg(long = "n-theta", default_value_t = 32)]
    pub n_theta: usize,
    /// Elements along each ray.
    #[arg(long = "n-r", default_value_t = 6)]
    pub n_r: usize,
    /// Ratio of largest to smallest element along a ray (>= 1).
    #[arg(long, default_value_t = 2.0)]
    pub grading: f64,
    /// Ray clustering toward the far side (0..=0.9; circle and ellipse),
    /// as `discretisation.ray_clustering`.
    #[arg(long = "ray-clustering", default_value_t = 0.0)]
    pub ray_clustering: f64,
    /// Fraction of the rays gathered at the contact point (0..=0.8; circle),
    /// as `discretisation.contact_clustering`.
    #[arg(long = "contact-clustering", default_value_t = 0.0)]
    pub contact_clustering: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// The 3x3 resistance matrix (force and torque per unit U_x, U_y, Omega).
pub fn resistance(a: ResistanceArgs) -> anyhow::Result<ExitCode> {
    let container = parse_container(&a.container)?;
    check_resolution(a.k, a.n_theta, a.n_r)?;
    if !(a.ro.is_finite() && a.ro >= 0.0) {
        bail!("--ro {}: must be a finite offset >= 0", a.ro);
    }
    let r = Mesh::new(container, a.radius, a.k, a.n_theta, a.n_r, a.grading)
        .and_then(|m| m.with_ray_clustering(a.ray_clustering))
        .and_then(|m| m.with_contact_clustering(a.contact_clustering))
        .map_err(anyhow::Error::from)
        .and_then(|m| Ok(resistance_on(m, [-a.ro, 0.0])?))
        .with_context(|| format!("--container {} --ro {}", a.container, a.ro))?;
    if a.json {
        println!(
            "{}",
            serde_json::json!({"container": a.container, "ro": a.ro, "k": a.k, "n_theta": a.n_theta,
                "n_r": a.n_r, "n_dofs": r.n_dofs, "matrix": r.matrix, "residual": r.residual})
        );
    } else {
        println!(
            "resistance at r_o = {} in {} (k = {}, {} x {} elements, {} DOFs); rows F_x, F_y, T; columns U_x, U_y, Omega",
            a.ro, a.container, a.k, a.n_theta, a.n_r, r.n_dofs
        );
        for row in &r.matrix {
            println!("  {:>16.9} {:>16.9} {:>16.9}", row[0], row[1], row[2]);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `activenem bench track`.
pub fn bench_track() -> anyhow::Result<ExitCode> {
    let report = activenem_track::bench::bench_track(2.0)?;
    println!("{report}");
    Ok(ExitCode::SUCCESS)
}

/// `activenem bench stokes`: assembly, factorization and solve against DOFs,
/// and the time stepper's solve that reuses an older factorization.
pub fn bench_stokes() -> anyhow::Result<ExitCode> {
    println!(
        "{:>3} {:>7} {:>4} {:>8} {:>12} {:>10} {:>9} {:>9} | {:>9} {:>6}",
        "k",
        "n_theta",
        "n_r",
        "DOFs",
        "assembly ms",
        "factor ms",
        "solve ms",
        "total ms",
        "reuse ms",
        "GMRES"
    );
    for r in bench_stokes_default(5)? {
        println!(
            "{:>3} {:>7} {:>4} {:>8} {:>12.2} {:>10.2} {:>9.2} {:>9.2} | {:>9.2} {:>6.1}",
            r.k,
            r.n_theta,
            r.n_r,
            r.n_dofs,
            r.assembly_ms,
            r.factor_ms,
            r.solve_ms,
            r.assembly_ms + r.factor_ms + r.solve_ms,
            r.reuse_ms,
            r.reuse_iterations
        );
    }
    println!(
        "total: assemble + factor + solve (every solve factors). reuse: one time step's solve as the stepper does it (element data, then GMRES on the matrix-free operator preconditioned by an older factorization, refactoring after 200 solves or 10 iterations), the mean over a run of 400 solves (fewer above 5,000 unknowns, at least 20) with the object moving 2e-4 per step along an arc of radius 0.02 and S oscillating by 10%, refactorizations included, with the mean GMRES iterations."
    );
    Ok(ExitCode::SUCCESS)
}

/// The closure speed-against-accuracy chart from the bench table.
pub fn closure_chart(
    rows: &[activenem_sim::closure::bench::BenchRow],
    stem: &Path,
) -> anyhow::Result<Vec<PathBuf>> {
    let points: Vec<WorkPrecisionPoint> = rows
        .iter()
        .map(|r| WorkPrecisionPoint {
            method: r.closure.to_string(),
            cost: r.ns_warm * 1e-9,
            // exact closures are compared with another exact evaluation:
            // their error is rounding; floor it so it shows on a log axis
            error: r.max_abs_err.max(1e-16),
            failure: None,
        })
        .collect();
    Ok(work_precision_chart(
        &points,
        "closures: max error against warm time per evaluation",
        stem,
    )?)
}

/// Checks `--k`, `--n-theta`, `--n-r` against the ranges every stage
/// accepts ([`Resolution`]), naming the flag.
pub fn check_resolution(k: usize, n_theta: usize, n_r: usize) -> anyhow::Result<()> {
    Resolution::new(k, n_theta, n_r).validate().map_err(|e| {
        let flag = match e.name {
            "n_theta" => "--n-theta",
            "n_r" => "--n-r",
            "k" => "--k",
            _ => "--k, --n-theta and --n-r make",
        };
        anyhow::anyhow!(
            "{flag} {}: allowed {}..={}",
            e.value,
            e.allowed.start(),
            e.allowed.end()
        )
    })
}
