//! `activenem closure`, `activenem homogeneous` and `activenem bench closure`.

use activenem_sim::closure::homogeneous::equilibrium;
use activenem_sim::closure::{ClosureKind, evaluate_one};
use anyhow::{Context, bail};
use std::io::{BufRead, Write};
use std::process::ExitCode;

/// Arguments of `activenem closure`.
#[derive(Debug, clap::Args)]
pub struct ClosureArgs {
    /// Closure: bingham (exact), bingham-halley, bingham-series5,
    /// bingham-bessel (reference), quadratic (S = D D), fitted-6, fitted-12.
    #[arg(long, default_value = "bingham")]
    pub model: String,
}

/// Reads `{"d11":..,"d12":..}` lines on stdin, writes one JSON line each with
/// `b`, `lam1` and the lab-frame `s1111, s1112, s1122, s1222, s2222`. A bad
/// line gets a JSON line `{"line": N, "error": "..."}` and a non-zero exit.
pub fn closure(args: ClosureArgs) -> anyhow::Result<ExitCode> {
    let kind = ClosureKind::from_name(&args.model).with_context(|| {
        format!(
            "--model {}: unknown closure (allowed: {})",
            args.model,
            ClosureKind::ALL
                .map(|k| activenem_sim::closure::Closure::name(&k))
                .join(", ")
        )
    })?;
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    let mut failures = 0;
    for (i, line) in stdin.lock().lines().enumerate() {
        let line = line.context("reading stdin")?;
        if line.trim().is_empty() {
            continue;
        }
        let parsed: Result<(f64, f64), String> = serde_json::from_str::<serde_json::Value>(&line)
            .map_err(|e| format!("not JSON: {e}"))
            .and_then(|v| {
                let get = |k: &str| {
                    v.get(k)
                        .and_then(serde_json::Value::as_f64)
                        .ok_or_else(|| format!("missing number `{k}`"))
                };
                Ok((get("d11")?, get("d12")?))
            });
        let result =
            parsed.and_then(|(d11, d12)| evaluate_one(kind, d11, d12).map_err(|e| e.to_string()));
        match result {
            Ok(e) => writeln!(
                out,
                "{}",
                serde_json::json!({"b": e.b, "lam1": e.lam1, "s1111": e.s1111, "s1112": e.s1112,
                    "s1122": e.s1122, "s1222": e.s1222, "s2222": e.s2222, "iterations": e.iters})
            )?,
            Err(e) => {
                failures += 1;
                writeln!(out, "{}", serde_json::json!({"line": i + 1, "error": e}))?;
            }
        }
    }
    if failures > 0 {
        bail!("{failures} input lines could not be evaluated");
    }
    Ok(ExitCode::SUCCESS)
}

/// Arguments of `activenem homogeneous`.
#[derive(Debug, clap::Args)]
pub struct HomogeneousArgs {
    /// Steric alignment zeta (>= 0).
    #[arg(long)]
    pub zeta: f64,
    /// Rotational diffusion d_R (> 0).
    #[arg(long = "d-r", default_value_t = 0.02)]
    pub d_r: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The stable homogeneous, flow-free equilibrium of the D equation.
pub fn homogeneous(args: HomogeneousArgs) -> anyhow::Result<ExitCode> {
    let e = equilibrium(args.zeta, args.d_r)
        .with_context(|| format!("--zeta {} --d-r {}", args.zeta, args.d_r))?;
    if args.json {
        println!(
            "{}",
            serde_json::json!({"zeta": args.zeta, "d_r": args.d_r, "lam1_star": e.lam1_star,
                "b_star": e.b_star, "isotropic_stable": e.isotropic_stable,
                "isotropic_growth_rate": e.isotropic_growth_rate,
                "order_growth_rate": e.order_growth_rate, "zeta_threshold": e.zeta_threshold})
        );
    } else {
        println!("zeta = {}, d_R = {}", args.zeta, args.d_r);
        println!("  stable lam1*              {:.10}", e.lam1_star);
        println!("  Bingham b*                {:.10}", e.b_star);
        println!(
            "  isotropy (D = I/2)        {} (growth rate zeta - 4 d_R = {:.6}; threshold zeta = {:.6})",
            if e.isotropic_stable {
                "stable"
            } else {
                "unstable"
            },
            e.isotropic_growth_rate,
            e.zeta_threshold
        );
        println!("  relaxation rate at lam1*  {:.6}", e.order_growth_rate);
    }
    Ok(ExitCode::SUCCESS)
}

/// `activenem bench closure`: the speed-against-accuracy table and chart.
pub fn bench_closure(out: &std::path::Path) -> anyhow::Result<ExitCode> {
    let rows = activenem_sim::closure::bench::bench_table();
    println!(
        "{:<16} {:>9} {:>9} {:>14} {:>10} {:>10} {:>12} {:>14}",
        "closure",
        "ns cold",
        "ns warm",
        "ns warm Newton",
        "iter cold",
        "iter warm",
        "max abs err",
        "rel err small"
    );
    for r in &rows {
        println!(
            "{:<16} {:>9.1} {:>9.1} {:>14.1} {:>10.2} {:>10.2} {:>12.2e} {:>14.2e}",
            r.closure,
            r.ns_cold,
            r.ns_warm,
            r.ns_warm_newton,
            r.iters_cold,
            r.iters_warm,
            r.max_abs_err,
            r.max_rel_err_small
        );
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    for p in super::stages::closure_chart(&rows, &out.join("closure_work_precision"))? {
        println!("chart: {}", p.display());
    }
    Ok(ExitCode::SUCCESS)
}
