//! Tolerances and switches of the analysis, with defaults suited to the
//! paper's runs (lengths in units of the object radius, times in the
//! model's units).

/// Tolerances the outcome labels are decided with. Every label's evidence
/// string quotes the ones it met.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyzeParams {
    /// Fraction of the run (at its end) the label is decided on.
    pub window_fraction: f64,
    /// Length (time units) of the window at the run's end the label is
    /// decided on, instead of `window_fraction` (0: use the fraction).
    pub window_length: f64,
    /// Fewer samples than this in the window: `transient`.
    pub min_samples: usize,
    /// Fewer settled cycles than this: not periodic (and, with fewer cycles
    /// of any kind, `transient`).
    pub min_cycles: usize,
    /// Object speed below which it is at rest.
    pub speed_tol: f64,
    /// Largest excursion and drift of r_o over the window of a fixed point.
    pub r_tol: f64,
    /// Largest relative deviation of a cycle's period from the settled period.
    pub period_tol: f64,
    /// Largest relative deviation of a cycle's amplitude from the settled one.
    pub amplitude_tol: f64,
    /// A cycle passes through the centre when its smallest r_o is below
    /// this fraction of the amplitude.
    pub centre_tol: f64,
    /// Largest fluid speed of a quiescent run.
    pub u_tol: f64,
    /// Isotropic when lam1_min stays above 1/2 minus this.
    pub iso_tol: f64,
    /// The settled cycles must cover at least this fraction of the window.
    pub settled_fraction: f64,
    /// Number of windows a ramp (continuation run) is cut into.
    pub ramp_windows: usize,
    /// Whether to draw plots.
    pub plots: bool,
}

impl Default for AnalyzeParams {
    fn default() -> Self {
        Self {
            window_fraction: 0.5,
            window_length: 0.0,
            min_samples: 20,
            min_cycles: 3,
            speed_tol: 2e-4,
            r_tol: 2e-3,
            period_tol: 0.05,
            amplitude_tol: 0.05,
            centre_tol: 0.1,
            u_tol: 1e-5,
            iso_tol: 0.02,
            settled_fraction: 0.5,
            ramp_windows: 8,
            plots: true,
        }
    }
}
