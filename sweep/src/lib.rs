//! Parameter sweeps: grids, initial-condition ensembles and continuation
//! chains of activenem runs, on this machine or on a Slurm cluster. The
//! CLI (`activenem sweep`) parses, calls these and prints.
//!
//! - [`spec`]: the sweep file and its expansion into a [`spec::Plan`] of
//!   points, each with its resolved scenario.
//! - [`manifest`]: the sweep folder's files: the plan, one status file per
//!   point (written atomically), and `manifest.parquet`.
//! - [`local`]: a pool of `activenem sweep task` processes on this machine.
//! - [`slurm`]: a job array (and one job per chain link) through `sbatch`.
//!
//! The sweep folder holds `sweep.toml` (the file as given), `sweep_plan.json`
//! (every point with its resolved scenario), `runs/<name>/` (one run folder
//! per point, with `sweep_status.json` and `sweep.log`), `manifest.parquet`
//! (one row per point) and, for Slurm, `slurm/`.

pub mod local;
pub mod manifest;
pub mod slurm;
pub mod spec;
