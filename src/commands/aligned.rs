//! `activenem aligned` (the sharply aligned model's force curve, `r_eq` and
//! its stability, with the four-curve plot) and `activenem bench aligned`.

use activenem_analyze::line_chart;
use activenem_sim::aligned::{
    AlignedModel, AlignedParams, AlignedState, Equilibrium, Resolution, WallForce,
};
use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Tolerance of the root finder on `r_eq`.
const R_EQ_TOL: f64 = 1e-9;

/// Arguments of `activenem aligned`.
#[derive(Debug, clap::Args)]
pub struct AlignedArgs {
    /// Active stress coefficient alpha (non-dimensional; > 0 contractile).
    #[arg(long, default_value_t = 4.8)]
    pub alpha: f64,
    /// Object offsets r_o from the container centre, START:STOP:STEP or one
    /// value (lengths in object radii, a = 1; the container radius is R = 2,
    /// so 0 <= r_o < R - a = 1). The object sits at (-r_o, 0).
    #[arg(
        long,
        value_name = "START:STOP:STEP",
        default_value = "0.83:0.92:0.005"
    )]
    pub ro: String,
    /// Director: radial (theta = arg w) or circumferential (theta = arg w +
    /// pi/2), both defect-free m_o = +1.
    #[arg(long, default_value = "radial", value_parser = ["radial", "circumferential"])]
    pub state: String,
    /// Element order k of the Stokes solve (2..=7).
    #[arg(long, default_value_t = 4)]
    pub k: usize,
    /// Elements around the object (>= 3).
    #[arg(long = "n-theta", default_value_t = 24)]
    pub n_theta: usize,
    /// Elements along each ray (>= 1).
    #[arg(long = "n-r", default_value_t = 4)]
    pub n_r: usize,
    /// Ratio of largest to smallest element along a ray (>= 1, no unit).
    #[arg(long, default_value_t = 2.0)]
    pub grading: f64,
    /// Print JSON instead of the table (default: off).
    #[arg(long)]
    pub json: bool,
    /// Folder for the plot aligned_forces.svg and .png.
    #[arg(short, long, value_name = "DIR", default_value = "out/aligned")]
    pub output: PathBuf,
}

/// Parses `START:STOP:STEP` (or one value) into offsets in `[0, max)`.
fn parse_offsets(spec: &str, max: f64) -> anyhow::Result<Vec<f64>> {
    let allowed = format!("offsets must lie in [0, {max}) (0 <= r_o < R - a)");
    let parts: Vec<&str> = spec.split(':').collect();
    let num = |s: &str| -> anyhow::Result<f64> {
        let v: f64 = s.trim().parse().map_err(|_| {
            anyhow::anyhow!("--ro {spec}: `{s}` is not a number (expected START:STOP:STEP)")
        })?;
        if v.is_finite() {
            Ok(v)
        } else {
            bail!("--ro {spec}: `{s}` is not finite")
        }
    };
    let (start, stop, step) = match parts.as_slice() {
        [one] => {
            let v = num(one)?;
            (v, v, 1.0)
        }
        [a, b, c] => (num(a)?, num(b)?, num(c)?),
        _ => bail!("--ro {spec}: expected START:STOP:STEP (e.g. 0.83:0.92:0.005) or one value"),
    };
    if step <= 0.0 {
        bail!("--ro {spec}: STEP must be > 0");
    }
    if stop < start {
        bail!("--ro {spec}: STOP must be >= START");
    }
    if start < 0.0 || stop >= max {
        bail!("--ro {spec}: {allowed}");
    }
    // the count as a float first: a tiny STEP gives more offsets than a
    // usize holds
    let count = ((stop - start) / step + 1e-9).floor() + 1.0;
    if count > 10_000.0 {
        bail!("--ro {spec}: {count:.3e} offsets; at most 10000");
    }
    let n = count as usize;
    Ok((0..n).map(|i| start + step * i as f64).collect())
}

/// The model for the command's arguments.
fn build(a: &AlignedArgs) -> anyhow::Result<AlignedModel> {
    if !a.alpha.is_finite() {
        bail!("--alpha {}: must be a finite number", a.alpha);
    }
    super::stages::check_resolution(a.k, a.n_theta, a.n_r)?;
    if !(a.grading.is_finite() && a.grading >= 1.0) {
        bail!("--grading {}: must be >= 1", a.grading);
    }
    let state = AlignedState::from_name(&a.state)
        .with_context(|| format!("--state {}: allowed radial, circumferential", a.state))?;
    Ok(AlignedModel::new(AlignedParams {
        alpha: a.alpha,
        state,
        resolution: Resolution {
            k: a.k,
            n_theta: a.n_theta,
            n_r: a.n_r,
            grading: a.grading,
        },
        ..AlignedParams::default()
    })?)
}

/// The stable equilibrium of `activenem aligned` with its defaults (alpha
/// = 4.8, radial, the default resolution and offsets), if there is one.
pub fn default_r_eq() -> anyhow::Result<Option<f64>> {
    use clap::{Args, FromArgMatches};
    let matches = AlignedArgs::augment_args(clap::Command::new("aligned"))
        .try_get_matches_from(["aligned"])?;
    let a = AlignedArgs::from_arg_matches(&matches)?;
    let mut m = build(&a)?;
    let offsets = parse_offsets(&a.ro, m.max_offset())?;
    let (_, eq) = solve(&mut m, &offsets)?;
    Ok(eq.iter().find(|e| e.stable).map(|e| e.r_eq))
}

/// The curve and its equilibria.
fn solve(
    m: &mut AlignedModel,
    offsets: &[f64],
) -> anyhow::Result<(Vec<WallForce>, Vec<Equilibrium>)> {
    let curve = m.force_curve(offsets)?;
    let eq = m.equilibria(&curve, R_EQ_TOL)?;
    Ok((curve, eq))
}

/// The paper's figure: pressure, pressure + viscous and active parts over
/// alpha, and the total (not divided by alpha, so its zero shows).
fn plot(curve: &[WallForce], alpha: f64, state: &str, stem: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let scale = if alpha != 0.0 { 1.0 / alpha } else { 1.0 };
    let series = |f: &dyn Fn(&WallForce) -> f64| curve.iter().map(|w| (w.r_o, f(w))).collect();
    let series = vec![
        (
            "total (not divided by alpha)".to_string(),
            series(&|w| w.total),
        ),
        (
            "(pressure + viscous) / alpha".to_string(),
            series(&|w| (w.pressure + w.viscous) * scale),
        ),
        (
            "pressure / alpha".to_string(),
            series(&|w| w.pressure * scale),
        ),
        (
            "active (alpha D) / alpha".to_string(),
            series(&|w| w.active * scale),
        ),
    ];
    Ok(line_chart(
        &series,
        "r_o",
        "wall-ward force on the object",
        &format!("sharply aligned model, {state}, alpha = {alpha}"),
        stem,
    )?)
}

/// `activenem aligned`.
pub fn aligned(a: AlignedArgs) -> anyhow::Result<ExitCode> {
    let mut m = build(&a)?;
    let offsets = parse_offsets(&a.ro, m.max_offset())?;
    let t = Instant::now();
    let (curve, eq) = solve(&mut m, &offsets)?;
    let seconds = t.elapsed().as_secs_f64();
    std::fs::create_dir_all(&a.output)
        .with_context(|| format!("creating {}", a.output.display()))?;
    let files = plot(&curve, a.alpha, &a.state, &a.output.join("aligned_forces"))?;
    let n_dofs = m.solver().n_dofs();
    if a.json {
        let rows: Vec<_> = curve
            .iter()
            .map(|f| {
                serde_json::json!({"r_o": f.r_o, "pressure": f.pressure, "viscous": f.viscous,
                    "active": f.active, "total": f.total, "surface_mismatch": f.surface_mismatch})
            })
            .collect();
        let eqs: Vec<_> = eq
            .iter()
            .map(|e| {
                serde_json::json!({"r_eq": e.r_eq, "slope": e.slope, "stable": e.stable,
                    "evaluations": e.evaluations})
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({"alpha": a.alpha, "state": a.state, "k": a.k, "n_theta": a.n_theta,
                "n_r": a.n_r, "grading": a.grading, "n_dofs": n_dofs, "rows": rows,
                "equilibria": eqs, "seconds": seconds,
                "plot": files.iter().map(|p| p.display().to_string()).collect::<Vec<_>>()})
        );
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "sharply aligned model, {} state, alpha = {}: wall-ward force of the fluid on the held object \
         (k = {}, {} x {} elements, {n_dofs} DOFs)",
        a.state, a.alpha, a.k, a.n_theta, a.n_r
    );
    println!(
        "{:>8} {:>12} {:>12} {:>12} {:>12}",
        "r_o", "pressure", "viscous", "active", "total"
    );
    for f in &curve {
        println!(
            "{:>8.4} {:>12.6} {:>12.6} {:>12.6} {:>12.6}",
            f.r_o, f.pressure, f.viscous, f.active, f.total
        );
    }
    if eq.is_empty() {
        println!("r_eq: the total does not change sign in the range");
    }
    for e in &eq {
        println!(
            "r_eq = {:.6}: {} (dF/dr_o = {:.4})",
            e.r_eq,
            if e.stable {
                "stable (restoring)"
            } else {
                "unstable"
            },
            e.slope
        );
    }
    println!("{} offsets and r_eq in {seconds:.3} s", curve.len());
    for p in &files {
        println!("plot: {}", p.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `activenem bench aligned`: the wall time of the default force curve (19
/// offsets, 0.83..0.92) and of its `r_eq`, median of 5, at the default
/// resolution.
pub fn bench_aligned() -> anyhow::Result<ExitCode> {
    let offsets: Vec<f64> = (0..=18).map(|i| 0.83 + 0.005 * i as f64).collect();
    let mut m = AlignedModel::new(AlignedParams::default())?;
    let (mut t_curve, mut t_root) = (Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..5 {
        let t = Instant::now();
        let curve = m.force_curve(&offsets)?;
        t_curve.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let eq = m.equilibria(&curve, R_EQ_TOL)?;
        t_root.push(t.elapsed().as_secs_f64());
        last = eq.first().copied();
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let r = Resolution::default();
    println!(
        "aligned model, default resolution (k = {}, {} x {}, {} DOFs):",
        r.k,
        r.n_theta,
        r.n_r,
        m.solver().n_dofs()
    );
    let (tc, tr) = (median(&mut t_curve), median(&mut t_root));
    println!(
        "  force curve, {} offsets     {:>8.1} ms ({:.1} ms per offset)",
        offsets.len(),
        1e3 * tc,
        1e3 * tc / offsets.len() as f64
    );
    if let Some(e) = last {
        println!(
            "  r_eq by Brent + slope      {:>8.1} ms ({} solves; r_eq = {:.7}, slope {:.3})",
            1e3 * tr,
            e.evaluations,
            e.r_eq,
            e.slope
        );
    }
    println!("  curve and r_eq             {:>8.1} ms", 1e3 * (tc + tr));
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::parse_offsets;

    #[test]
    fn offsets_parse_and_reject_bad_ranges() {
        let v = parse_offsets("0.83:0.92:0.005", 1.0).unwrap();
        assert_eq!(v.len(), 19);
        assert!((v[18] - 0.92).abs() < 1e-12);
        assert_eq!(parse_offsets("0.5", 1.0).unwrap(), vec![0.5]);
        for bad in [
            "0.8:1.0:0.01",
            "-0.1:0.5:0.1",
            "0.5:0.6:0",
            "0.5:0.6:-1",
            "0.6:0.5:0.1",
            "a:b:c",
            "1:2",
        ] {
            let e = parse_offsets(bad, 1.0).unwrap_err().to_string();
            assert!(e.starts_with("--ro"), "{bad}: {e}");
        }
    }
}
