//! The arrays the per-run analysis works on: the object table's columns and
//! the event times, independent of any file.

/// Time series of one run (or one window of it), sorted by time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunSeries {
    /// Time.
    pub t: Vec<f64>,
    /// Object centre x.
    pub x: Vec<f64>,
    /// Object centre y.
    pub y: Vec<f64>,
    /// Object velocity x (NaN where unknown: then differenced from x).
    pub u_x: Vec<f64>,
    /// Object velocity y.
    pub u_y: Vec<f64>,
    /// Object charge m_o.
    pub m_o: Vec<f64>,
    /// Smallest lam1 over the nodes.
    pub lam1_min: Vec<f64>,
    /// Largest lam1 over the nodes.
    pub lam1_max: Vec<f64>,
    /// Largest fluid speed (NaN when not recorded).
    pub u_max: Vec<f64>,
    /// Number of +1/2 defects.
    pub n_plus: Vec<f64>,
    /// Number of -1/2 defects.
    pub n_minus: Vec<f64>,
}

impl RunSeries {
    /// A series from positions only: velocities by central differences,
    /// charges 0, lam1 of a well aligned nematic (0.02..0.1), flow 1.
    pub fn from_positions(t: Vec<f64>, x: Vec<f64>, y: Vec<f64>) -> Self {
        let n = t.len();
        let u_x = differentiate(&t, &x);
        let u_y = differentiate(&t, &y);
        Self {
            t,
            x,
            y,
            u_x,
            u_y,
            m_o: vec![0.0; n],
            lam1_min: vec![0.02; n],
            lam1_max: vec![0.1; n],
            u_max: vec![1.0; n],
            n_plus: vec![0.0; n],
            n_minus: vec![0.0; n],
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Distance of the object centre from the container centre.
    pub fn r(&self) -> Vec<f64> {
        self.x
            .iter()
            .zip(&self.y)
            .map(|(x, y)| x.hypot(*y))
            .collect()
    }

    /// Object speed; where the recorded velocity is not finite, the
    /// difference quotient of the position.
    pub fn speed(&self) -> Vec<f64> {
        let dx = differentiate(&self.t, &self.x);
        let dy = differentiate(&self.t, &self.y);
        (0..self.len())
            .map(|i| {
                let (ux, uy) = (self.u_x[i], self.u_y[i]);
                if ux.is_finite() && uy.is_finite() {
                    ux.hypot(uy)
                } else {
                    dx[i].hypot(dy[i])
                }
            })
            .collect()
    }

    /// The samples with `t0 <= t <= t1`.
    pub fn slice_time(&self, t0: f64, t1: f64) -> Self {
        let idx: Vec<usize> = (0..self.len())
            .filter(|&i| self.t[i] >= t0 && self.t[i] <= t1)
            .collect();
        let pick = |v: &Vec<f64>| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
        Self {
            t: pick(&self.t),
            x: pick(&self.x),
            y: pick(&self.y),
            u_x: pick(&self.u_x),
            u_y: pick(&self.u_y),
            m_o: pick(&self.m_o),
            lam1_min: pick(&self.lam1_min),
            lam1_max: pick(&self.lam1_max),
            u_max: pick(&self.u_max),
            n_plus: pick(&self.n_plus),
            n_minus: pick(&self.n_minus),
        }
    }
}

/// Derivative of `v(t)` by central differences (one-sided at the ends);
/// zeros for fewer than two samples.
pub fn differentiate(t: &[f64], v: &[f64]) -> Vec<f64> {
    let n = t.len();
    if n < 2 {
        return vec![0.0; n];
    }
    (0..n)
        .map(|i| {
            let (a, b) = if i == 0 {
                (0, 1)
            } else if i == n - 1 {
                (n - 2, n - 1)
            } else {
                (i - 1, i + 1)
            };
            let dt = t[b] - t[a];
            if dt > 0.0 { (v[b] - v[a]) / dt } else { 0.0 }
        })
        .collect()
}

/// One defect event: its time, kind and place (as in the events table).
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time.
    pub t: f64,
    /// pair_formation, pair_annihilation, object_emission, ...
    pub kind: String,
    /// bulk, object or wall.
    pub place: String,
}
