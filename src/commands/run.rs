//! `activenem run`: every stage on one scenario, into one run folder.

use super::{DEFAULT_SCENARIO, ScenarioArgs};
use activenem_schemas::SCHEMA_VERSION;
use activenem_schemas::mesh::MeshTopology;
use activenem_schemas::proto;
use activenem_schemas::recording::RecordingWriter;
use activenem_schemas::scenario::Scenario;
use anyhow::{Context, bail};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `activenem run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario file (TOML) [default: the embedded default scenario, see
    /// `activenem check`].
    pub scenario: Option<PathBuf>,
    /// Run folder [default: out/<scenario name>]. It receives scenario.toml
    /// (resolved), run.mcap, the Parquet tables and report.md.
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Replace an existing run in the run folder (otherwise refused, so
    /// nothing already written is lost).
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub scenario_args: ScenarioArgs,
}

/// The stages `run` chains, and whether each is built in this version.
const STAGES: &[(&str, bool, &str)] = &[
    (
        "check",
        true,
        "scenario parsed and validated; scenario.toml written",
    ),
    (
        "record",
        true,
        "run.mcap with the config and the mesh topology",
    ),
    ("sim", false, "time stepping (issue 10)"),
    ("track", false, "defect tables (issue 5)"),
    ("analyze", false, "outcome labels and report (issue 6)"),
];

/// Loads the scenario, writes the run folder, runs the stages built so far.
pub fn run(args: RunArgs) -> anyhow::Result<ExitCode> {
    let sets = &args.scenario_args.sets;
    let scenario = match &args.scenario {
        Some(path) => Scenario::from_file(path, sets)?,
        None => Scenario::from_toml_str(DEFAULT_SCENARIO, sets)
            .context("the embedded default scenario")?,
    };
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    let mcap_path = dir.join("run.mcap");
    if mcap_path.exists() && !args.force {
        bail!(
            "{} already exists; pass --force to replace it, or -o another folder",
            mcap_path.display()
        );
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let resolved = scenario.to_toml();
    std::fs::write(dir.join("scenario.toml"), &resolved)
        .with_context(|| format!("writing {}", dir.join("scenario.toml").display()))?;

    let config = proto::RunConfig {
        schema_version: SCHEMA_VERSION,
        code_version: env!("CARGO_PKG_VERSION").into(),
        scenario_toml: resolved,
        scenario_name: scenario.name.clone(),
    };
    let d = &scenario.discretisation;
    let topology = MeshTopology::o_grid(d.k, d.n_theta, d.n_r);
    let mut writer = RecordingWriter::create(&mcap_path, &config)?;
    writer.write_topology(&topology.to_proto(
        &scenario.container().describe(),
        scenario.geometry.object_radius,
    ))?;
    writer.finish()?;

    println!("run folder: {}", dir.display());
    println!(
        "scenario:   {} ({} nodes, k = {}, {} x {} elements)",
        scenario.name,
        topology.n_nodes(),
        d.k,
        d.n_theta,
        d.n_r
    );
    for (stage, built, what) in STAGES {
        println!(
            "  {:<8} {}  {what}",
            stage,
            if *built { "done     " } else { "not built" }
        );
    }
    Ok(ExitCode::SUCCESS)
}
