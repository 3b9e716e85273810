//! The `activenem` command line: parse, call a stage, print.
//!
//! Exit codes: 0 success; 1 an error (bad input, failed run); 2 bad command
//! line; 3 the requested stage has not been built yet.

mod commands;

use clap::Parser;
use commands::Cli;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match commands::dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
