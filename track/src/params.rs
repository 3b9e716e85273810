//! Parameters of the tracker.

/// How defects are linked across frames and how events are classified.
/// Lengths are in the model's units (object radius 1), times in its time.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackParams {
    /// Largest distance a defect may move per unit time; a defect further
    /// than [`TrackParams::reach`] of the interval from every defect of the
    /// previous observation starts a new track.
    pub max_speed: f64,
    /// Births (deaths) of opposite charge closer than this in one frame form a
    /// pair formation (annihilation).
    pub pair_distance: f64,
    /// A boundary role is open to a lone birth or death at least this close
    /// to the object surface or the wall (farther, up to `max_speed` times
    /// the interval); also the cost of a half-defect across the gap.
    pub boundary_distance: f64,
    /// Newton's tolerance on `|D - I/2|` at a core.
    pub core_tolerance: f64,
    /// Link the recording's in-situ observations (`/defects`) between its
    /// frames; false: the frames alone.
    pub in_situ: bool,
}

impl Default for TrackParams {
    fn default() -> Self {
        Self {
            max_speed: 1.0,
            pair_distance: 0.5,
            boundary_distance: 0.3,
            core_tolerance: 1e-12,
            in_situ: true,
        }
    }
}

impl TrackParams {
    /// How far a defect may move within `interval`: `max_speed x interval`,
    /// and at least `boundary_distance`. The floor is for short intervals
    /// (in-situ observations): near its creation or annihilation a defect
    /// moves as the square root of the time from it, faster than any fixed
    /// speed over a short enough interval (a -1/2 moves 0.105 in the 0.1
    /// after its pair formed in the run of `tests/cli/in_situ.rs`, whose
    /// events all balance with this floor).
    pub fn reach(&self, interval: f64) -> f64 {
        (self.max_speed * interval.abs()).max(self.boundary_distance)
    }

    /// Checks that every parameter is finite and positive.
    pub fn check(&self) -> Result<(), String> {
        for (name, v) in [
            ("max_speed", self.max_speed),
            ("pair_distance", self.pair_distance),
            ("boundary_distance", self.boundary_distance),
            ("core_tolerance", self.core_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} must be finite and positive"));
            }
        }
        Ok(())
    }
}
