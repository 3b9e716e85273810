//! `activenem check`: parse and validate scenarios, print them resolved.

use super::{DEFAULT_SCENARIO, ScenarioArgs};
use activenem_schemas::scenario::Scenario;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `activenem check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Scenario files (TOML); none checks the embedded default.
    pub scenarios: Vec<PathBuf>,
    /// Print only `ok` lines, not the resolved scenarios.
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub scenario_args: ScenarioArgs,
}

/// Checks every file; fails if any is invalid.
pub fn check(args: CheckArgs) -> anyhow::Result<ExitCode> {
    if args.scenarios.is_empty() {
        let s = Scenario::from_toml_str(DEFAULT_SCENARIO, &args.scenario_args.sets)
            .context("the embedded default scenario")?;
        print!(
            "{}",
            if args.quiet {
                "ok: embedded default\n".into()
            } else {
                s.to_toml()
            }
        );
        return Ok(ExitCode::SUCCESS);
    }
    let mut failed = 0;
    for path in &args.scenarios {
        match Scenario::from_file(path, &args.scenario_args.sets) {
            Ok(_) if args.quiet => println!("ok: {}", path.display()),
            Ok(s) => {
                if args.scenarios.len() > 1 {
                    println!("# {}", path.display());
                }
                print!("{}", s.to_toml());
            }
            Err(e) => {
                eprintln!("error: {}: {e}", path.display());
                failed += 1;
            }
        }
    }
    if failed > 0 {
        anyhow::bail!(
            "{failed} of {} scenario files are invalid",
            args.scenarios.len()
        );
    }
    Ok(ExitCode::SUCCESS)
}
