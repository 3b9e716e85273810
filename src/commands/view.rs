//! `activenem view`: replay a recording in Rerun (feature `rerun`).

use std::path::Path;
use std::process::ExitCode;

/// Replays `recording` (with the track tables in `tables`, if given) into
/// `save` or a spawned viewer.
#[cfg(feature = "rerun")]
pub fn view(
    recording: &Path,
    tables: Option<&Path>,
    save: Option<&Path>,
    spawn: bool,
) -> anyhow::Result<ExitCode> {
    use activenem_view::rrd::{Sink, ViewOptions, replay};
    let sink = match (save, spawn) {
        (Some(p), false) => Sink::Save(p.to_path_buf()),
        (None, true) => Sink::Spawn,
        (Some(_), true) => anyhow::bail!("--save and --spawn exclude each other; choose one"),
        (None, false) => {
            // The default: a .rrd next to the recording.
            Sink::Save(recording.with_extension("rrd"))
        }
    };
    let run = activenem_view::Run::open(recording, tables)?;
    for w in &run.warnings {
        eprintln!("warning: {w}");
    }
    let summary = replay(&run, &sink, &ViewOptions::default())?;
    println!("{summary}");
    Ok(ExitCode::SUCCESS)
}

/// Without the `rerun` feature: says how to build it and exits 3.
#[cfg(not(feature = "rerun"))]
pub fn view(
    _recording: &Path,
    _tables: Option<&Path>,
    _save: Option<&Path>,
    _spawn: bool,
) -> anyhow::Result<ExitCode> {
    eprintln!(
        "activenem view: Rerun replay has not been built into this binary; \
         rebuild with `cargo build --release --features rerun` (the first such build takes tens of minutes: docs/performance.md)"
    );
    Ok(ExitCode::from(super::NOT_BUILT))
}
