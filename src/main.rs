//! The `activenem` command line: parse, call a stage, print.
//!
//! Exit codes: 0 success; 1 an error (bad input, failed run); 2 bad command
//! line; 3 the requested stage is not in this build; 130 interrupted;
//! 141 the reader of the output went away.

mod commands;

use clap::Parser;
use commands::Cli;
use std::process::ExitCode;

/// Exit code when the reader of our output went away: 128 + SIGPIPE, as a
/// Unix tool killed by the signal reports.
const BROKEN_PIPE: i32 = 141;

/// A print to a closed stdout or stderr (`activenem validate --list | head`)
/// panics in Rust's print macros; stop quietly instead, as a Unix tool
/// does. Every other panic keeps the default report.
fn quiet_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let p = info.payload();
        let msg = p
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| p.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to std") && msg.contains("Broken pipe") {
            std::process::exit(BROKEN_PIPE);
        }
        default(info);
    }));
}

fn main() -> ExitCode {
    quiet_on_broken_pipe();
    let cli = Cli::parse();
    // The whole command runs on a rayon worker thread: a parallel loop
    // started there runs on this thread and the other worker, instead of
    // putting the main thread to sleep and waking it at every loop (a few
    // hundred context switches per time step; `activenem bench step` at
    // k = 3 on 24 x 4 went from about 5.5 to 4 ms per step).
    match rayon::scope(|_| commands::dispatch(cli)) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            // a malformed --set is a bad command line (exit 2, as clap's
            // own parse errors); every other failure is 1
            let bad_override = e.chain().any(|c| {
                matches!(
                    c.downcast_ref::<activenem_schemas::scenario::ScenarioError>(),
                    Some(activenem_schemas::scenario::ScenarioError::BadOverride { .. })
                )
            });
            ExitCode::from(if bad_override { 2 } else { 1 })
        }
    }
}
