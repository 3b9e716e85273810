//! Integration tests of the analysis: synthetic series, files and plots.

mod common_synth;
mod files;
mod plots;
mod synthetic;
