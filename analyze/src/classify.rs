//! The per-run analysis: from the object trajectory and charges to an
//! outcome label, its window and evidence, and the numbers the paper
//! reports (period and amplitude of limit cycles, r_eq of fixed points).
//!
//! A pure function on arrays ([`analyze_series`]); no files.
//!
//! The label is decided on a window at the end of the run, tested in this
//! order:
//!
//! 1. `transient`: fewer than `min_samples` samples in the window.
//! 2. `isotropic`: lam1_min stays within `iso_tol` of 1/2 over the window.
//! 3. `quiescent`: fluid speed u_max below `u_tol` and object speed below
//!    `speed_tol` over the window.
//! 4. `fixed_point`: object speed below `speed_tol`, r_o within `r_tol` of
//!    its mean and drifting less than `r_tol` over the window; or, for a run
//!    that ends while still creeping in, a trailing quarter of the run or
//!    more below `speed_tol` with an exponentially decaying radial speed
//!    whose remaining approach `u_r / lambda` is below `r_tol` (r_eq is
//!    then extrapolated).
//! 5. `limit_cycle`: the signed radius r_s (projection of the centre on the
//!    principal axis of the window's positions) is periodic: upward mean
//!    crossings cut it into cycles; at least `min_cycles` consecutive cycles
//!    up to the end (the settled cycles, covering `settled_fraction` of the
//!    window) have period and amplitude r_o^max within `period_tol`,
//!    `amplitude_tol` of the final ones; and every settled cycle passes
//!    through the centre (min r_o below `centre_tol` times the amplitude).
//! 6. `precessing`: r_o itself is periodic in that sense but never comes near
//!    the centre (the paper's spirograph); a period-doubled oscillation is
//!    accepted when pairs of cycles repeat. A circular orbit at constant r_o
//!    also counts, its period that of the angle.
//! 7. `chaotic`: at least `min_cycles` cycles in the window but none of the
//!    above; otherwise `transient` (still moving, too few cycles to decide).

use crate::params::AnalyzeParams;
use crate::series::RunSeries;
use crate::signal::{
    line_fit, max_finite, mean, median, min_finite, principal_axis, refined_max, std_dev,
    upward_crossings,
};
use std::fmt;

/// What a run ended in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Outcome {
    /// Object at rest near the wall with flow around it.
    FixedPoint,
    /// Periodic oscillation through the centre.
    LimitCycle,
    /// Periodic oscillation that misses the centre (spirograph).
    Precessing,
    /// No flow and the object at rest.
    Quiescent,
    /// lam1 -> 1/2 everywhere.
    Isotropic,
    /// Moving, but none of the above.
    Chaotic,
    /// Too short to decide.
    Transient,
}

impl Outcome {
    /// The label as stored in the summary table.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::FixedPoint => "fixed_point",
            Outcome::LimitCycle => "limit_cycle",
            Outcome::Precessing => "precessing",
            Outcome::Quiescent => "quiescent",
            Outcome::Isotropic => "isotropic",
            Outcome::Chaotic => "chaotic",
            Outcome::Transient => "transient",
        }
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The result of analysing one run (or one window of a continuation run).
#[derive(Debug, Clone, PartialEq)]
pub struct RunAnalysis {
    /// The outcome.
    pub label: Outcome,
    /// Start of the window the label was decided on.
    pub window_start: f64,
    /// End of that window.
    pub window_end: f64,
    /// Mean period over the settled cycles.
    pub period: Option<f64>,
    /// Standard deviation of the period over the settled cycles.
    pub period_std: Option<f64>,
    /// Mean amplitude r_o^max over the settled cycles.
    pub amplitude: Option<f64>,
    /// Its standard deviation over the settled cycles.
    pub amplitude_std: Option<f64>,
    /// Equilibrium radius of a fixed point (mean r_o over the window).
    pub r_eq: Option<f64>,
    /// Drift of r_o over the window (fitted slope times window length).
    pub r_eq_drift: Option<f64>,
    /// Object charge at the end of the window.
    pub m_o: Option<f64>,
    /// Time from which the outcome holds.
    pub settle_time: Option<f64>,
    /// Number of settled cycles.
    pub cycles: usize,
    /// Defect events per settled cycle.
    pub events_per_cycle: Option<f64>,
    /// Principal axis of the positions over the window.
    pub axis: [f64; 2],
    /// The tolerances met (or missed), as text.
    pub evidence: String,
}

impl RunAnalysis {
    fn new(label: Outcome, w0: f64, w1: f64, evidence: String) -> Self {
        Self {
            label,
            window_start: w0,
            window_end: w1,
            period: None,
            period_std: None,
            amplitude: None,
            amplitude_std: None,
            r_eq: None,
            r_eq_drift: None,
            m_o: None,
            settle_time: None,
            cycles: 0,
            events_per_cycle: None,
            axis: [1.0, 0.0],
            evidence,
        }
    }
}

/// One cycle of an oscillation: between two upward mean crossings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycle {
    /// Start (upward crossing).
    pub t_start: f64,
    /// End (next upward crossing).
    pub t_end: f64,
    /// Largest r_o in the cycle (parabola-refined).
    pub r_max: f64,
    /// Time of that maximum.
    pub t_max: f64,
    /// Smallest r_o in the cycle.
    pub r_min: f64,
}

impl Cycle {
    /// Duration.
    pub fn period(&self) -> f64 {
        self.t_end - self.t_start
    }
}

/// Cuts `signal` into cycles at its upward crossings of `level` (hysteresis
/// `h`) and measures r_o over each (`t` sorted ascending).
pub fn cycles_of(t: &[f64], signal: &[f64], r: &[f64], level: f64, h: f64) -> Vec<Cycle> {
    let c = upward_crossings(t, signal, level, h);
    c.windows(2)
        .filter_map(|w| {
            let half = (w[1] - w[0]) / 24.0;
            let (t_max, r_max) = refined_max(t, r, w[0], w[1], half)?;
            let (lo, hi) = (
                t.partition_point(|&x| x < w[0]),
                t.partition_point(|&x| x < w[1]),
            );
            let r_min = r[lo..hi].iter().copied().fold(f64::INFINITY, f64::min);
            Some(Cycle {
                t_start: w[0],
                t_end: w[1],
                r_max,
                t_max,
                r_min,
            })
        })
        .collect()
}

/// The settled tail of a cycle list: the longest run of cycles up to the
/// last whose period and amplitude are within tolerance of the median of the
/// last `min_cycles` (isolated single outliers allowed). Returns the index of
/// its first cycle (`len` if none).
fn settled_from(cycles: &[Cycle], p: &AnalyzeParams) -> usize {
    let n = cycles.len();
    let k = p.min_cycles.max(1);
    if n < k {
        return n;
    }
    let tail = &cycles[n - k..];
    let pr = median(&tail.iter().map(Cycle::period).collect::<Vec<_>>());
    let ar = median(&tail.iter().map(|c| c.r_max).collect::<Vec<_>>());
    let ok = |c: &Cycle| {
        (c.period() / pr - 1.0).abs() <= p.period_tol
            && (c.r_max / ar - 1.0).abs() <= p.amplitude_tol
    };
    // Walk back from the end; a single cycle out of tolerance between
    // settled ones (noise) does not end the settled tail, two in a row do,
    // and so do outliers closer than four cycles apart (an alternating
    // pattern is a doubled period, not noise).
    let mut i = n;
    let mut last_outlier: Option<usize> = None;
    while i > 0 {
        if ok(&cycles[i - 1]) {
            i -= 1;
        } else if i < n && i >= 2 && ok(&cycles[i - 2]) && last_outlier.is_none_or(|j| j >= i + 3) {
            last_outlier = Some(i - 1);
            i -= 2;
        } else {
            break;
        }
    }
    i
}

/// Merges consecutive pairs of cycles, aligned at the last (for period
/// doubling).
fn pairs(cycles: &[Cycle]) -> Vec<Cycle> {
    let n = cycles.len();
    let mut out: Vec<Cycle> = (0..n / 2)
        .map(|j| {
            let (a, b) = (cycles[n - 2 * j - 2], cycles[n - 2 * j - 1]);
            let (r_max, t_max) = if a.r_max >= b.r_max {
                (a.r_max, a.t_max)
            } else {
                (b.r_max, b.t_max)
            };
            Cycle {
                t_start: a.t_start,
                t_end: b.t_end,
                r_max,
                t_max,
                r_min: a.r_min.min(b.r_min),
            }
        })
        .collect();
    out.reverse();
    out
}

/// A periodic fit: the settled cycles and how they were grouped.
struct Periodic {
    settled: Vec<Cycle>,
    group: usize,
}

/// Whether the cycles settle into a periodic tail that covers enough of the
/// window `[w0, w1]` and lasts to its end.
fn periodic(cycles: &[Cycle], w0: f64, w1: f64, p: &AnalyzeParams) -> Option<Periodic> {
    for group in [1usize, 2] {
        let cs = if group == 1 {
            cycles.to_vec()
        } else {
            pairs(cycles)
        };
        let from = settled_from(&cs, p);
        let settled = &cs[from..];
        let in_window = settled.iter().filter(|c| c.t_end > w0).count();
        if settled.is_empty() || in_window < p.min_cycles {
            continue;
        }
        let period = mean(&settled.iter().map(Cycle::period).collect::<Vec<_>>());
        let start = settled[0].t_start.max(w0);
        let end = settled[settled.len() - 1].t_end;
        let covers = (end - start) >= p.settled_fraction * (w1 - w0);
        let lasts = w1 - end <= 1.5 * period;
        if covers && lasts {
            return Some(Periodic {
                settled: settled.to_vec(),
                group,
            });
        }
    }
    None
}

/// The fixed-point test for a run still creeping towards its fixed point
/// (see the module docs, rule 4): the trailing samples where the object
/// speed stays below `speed_tol`, at least `min_samples` of them and at
/// least a quarter of the run; over the later half of that tail the radial
/// speed `u_r = dr/dt` keeps one sign and `ln |u_r|` is a straight line
/// (correlation below -0.99) falling at rate `lambda`; then
/// `r_eq = r_last + u_r,last / lambda` and the label is `fixed_point` if
/// what is left of the approach, `|r_eq - r_last|`, is below `r_tol`.
fn exponential_approach(
    series: &RunSeries,
    speed_all: &[f64],
    r_all: &[f64],
    p: &AnalyzeParams,
) -> Option<RunAnalysis> {
    let n = series.len();
    let mut i0 = n;
    while i0 > 0 && speed_all[i0 - 1] < p.speed_tol {
        i0 -= 1;
    }
    let (t0, t_last) = (series.t.get(i0).copied()?, series.t[n - 1]);
    let run_length = t_last - series.t[0];
    if n - i0 < p.min_samples.max(4) || t_last - t0 < 0.25 * run_length {
        return None;
    }
    let h = i0 + (n - i0) / 2;
    let mut ts = Vec::with_capacity(n - h);
    let mut logs = Vec::with_capacity(n - h);
    let mut sign = 0.0;
    for (i, &r) in r_all.iter().enumerate().take(n).skip(h) {
        if r.is_nan() || r <= 0.0 {
            return None;
        }
        let ur = (series.x[i] * series.u_x[i] + series.y[i] * series.u_y[i]) / r;
        if !ur.is_finite() || ur == 0.0 {
            return None;
        }
        if sign == 0.0 {
            sign = ur.signum();
        } else if ur.signum() != sign {
            return None;
        }
        ts.push(series.t[i]);
        logs.push(ur.abs().ln());
    }
    let (_, slope) = line_fit(&ts, &logs);
    let corr = correlation(&ts, &logs);
    if !(slope < 0.0 && corr < -0.99) {
        return None;
    }
    let lambda = -slope;
    let r_last = r_all[n - 1];
    let ur_last = sign * logs[logs.len() - 1].exp();
    let r_eq = r_last + ur_last / lambda;
    let left = r_eq - r_last;
    if left.abs() >= p.r_tol {
        return None;
    }
    let mut a = RunAnalysis::new(
        Outcome::FixedPoint,
        t0,
        t_last,
        format!(
            "object speed < speed_tol {:.1e} since t = {t0:.4}; radial speed decays exponentially at rate {lambda:.4e} (ln|u_r| correlation {corr:.4}); r_eq = r_last + u_r/lambda, {left:.3e} from the last r_o (< r_tol {:.1e})",
            p.speed_tol, p.r_tol
        ),
    );
    a.r_eq = Some(r_eq);
    a.r_eq_drift = Some(left);
    a.settle_time = Some(t0);
    Some(a)
}

/// Pearson correlation of two equally long series (0 if either is flat).
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let (ma, mb) = (mean(a), mean(b));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        0.0
    }
}

/// Analyses one run. `series` is sorted by time; `event_times` are the
/// times of its defect events; `window` overrides the default window (the
/// last `window_fraction` of the run). Samples before the window are used
/// only to find when the outcome settled.
pub fn analyze_series(
    series: &RunSeries,
    event_times: &[f64],
    window: Option<(f64, f64)>,
    p: &AnalyzeParams,
) -> RunAnalysis {
    let n = series.len();
    if n == 0 {
        return RunAnalysis::new(Outcome::Transient, 0.0, 0.0, "no samples".into());
    }
    let (t_first, t_last) = (series.t[0], series.t[n - 1]);
    let length = if p.window_length > 0.0 {
        p.window_length.min(t_last - t_first)
    } else {
        p.window_fraction.clamp(0.0, 1.0) * (t_last - t_first)
    };
    let (w0, w1) = window.unwrap_or((t_last - length, t_last));
    let w = series.slice_time(w0, w1);
    let m_o = w.m_o.iter().rev().copied().find(|v| v.is_finite());
    let done = |mut a: RunAnalysis| {
        a.m_o = m_o;
        a
    };
    if w.len() < p.min_samples.max(2) {
        return done(RunAnalysis::new(
            Outcome::Transient,
            w0,
            w1,
            format!(
                "{} samples in window [{w0:.4}, {w1:.4}] < min_samples {}",
                w.len(),
                p.min_samples
            ),
        ));
    }
    let speed_all = series.speed();
    let speed: Vec<f64> = w.speed();
    let max_speed = max_finite(&speed);
    let r_all = series.r();
    let r = w.r();

    // Backward scan: the first time from which `ok` holds to the end.
    let settle = |ok: &dyn Fn(usize) -> bool| -> Option<f64> {
        let mut i = n;
        while i > 0 && ok(i - 1) {
            i -= 1;
        }
        (i < n).then(|| series.t[i])
    };

    // Isotropic.
    let lam_min = min_finite(&w.lam1_min);
    if lam_min.is_finite() && lam_min >= 0.5 - p.iso_tol {
        let mut a = RunAnalysis::new(
            Outcome::Isotropic,
            w0,
            w1,
            format!(
                "lam1_min >= {lam_min:.4} >= 1/2 - iso_tol {} over the window",
                p.iso_tol
            ),
        );
        a.settle_time = settle(&|i| series.lam1_min[i] >= 0.5 - p.iso_tol);
        return done(a);
    }

    // Quiescent.
    let u_all_finite = w.u_max.iter().all(|v| v.is_finite());
    let u_max = max_finite(&w.u_max);
    if u_all_finite && u_max < p.u_tol && max_speed < p.speed_tol {
        let mut a = RunAnalysis::new(
            Outcome::Quiescent,
            w0,
            w1,
            format!(
                "u_max <= {u_max:.3e} < u_tol {:.1e}; object speed <= {max_speed:.3e} < speed_tol {:.1e}",
                p.u_tol, p.speed_tol
            ),
        );
        a.settle_time = settle(&|i| series.u_max[i] < p.u_tol && speed_all[i] < p.speed_tol);
        return done(a);
    }

    // Fixed point.
    let r_eq = mean(&r);
    let (_, slope) = line_fit(&w.t, &r);
    let drift = slope * (w1 - w0);
    let excursion = r.iter().map(|v| (v - r_eq).abs()).fold(0.0, f64::max);
    if max_speed < p.speed_tol && drift.abs() < p.r_tol && excursion < p.r_tol {
        let mut a = RunAnalysis::new(
            Outcome::FixedPoint,
            w0,
            w1,
            format!(
                "object speed <= {max_speed:.3e} < speed_tol {:.1e}; |r_o - r_eq| <= {excursion:.3e} < r_tol {:.1e}; drift {drift:.3e}{}",
                p.speed_tol,
                p.r_tol,
                if u_all_finite {
                    format!("; u_max {u_max:.3e}")
                } else {
                    "; u_max not recorded".into()
                }
            ),
        );
        a.r_eq = Some(r_eq);
        a.r_eq_drift = Some(drift);
        a.settle_time =
            settle(&|i| speed_all[i] < p.speed_tol && (r_all[i] - r_eq).abs() < p.r_tol);
        return done(a);
    }

    // Fixed point approached exponentially: the run ended before r_o
    // stopped moving by r_tol over the window, but the object has been
    // slower than speed_tol for a while and its radial speed decays
    // exponentially, so the rest of the approach is `u_r / lambda`.
    if let Some(a) = exponential_approach(series, &speed_all, &r_all, p) {
        return done(a);
    }

    // Limit cycle: the signed radius along the principal axis.
    let (axis, var1, var2) = principal_axis(&w.x, &w.y);
    let s_all: Vec<f64> = series
        .x
        .iter()
        .zip(&series.y)
        .map(|(x, y)| x * axis[0] + y * axis[1])
        .collect();
    let s_w: Vec<f64> =
        w.x.iter()
            .zip(&w.y)
            .map(|(x, y)| x * axis[0] + y * axis[1])
            .collect();
    let s_cycles = cycles_of(&series.t, &s_all, &r_all, mean(&s_w), 0.3 * std_dev(&s_w));
    let count_in = |cs: &[Cycle]| cs.iter().filter(|c| c.t_start >= w0).count();
    let stats = |a: &mut RunAnalysis, fit: &Periodic| {
        let periods: Vec<f64> = fit.settled.iter().map(Cycle::period).collect();
        let amps: Vec<f64> = fit.settled.iter().map(|c| c.r_max).collect();
        a.period = Some(mean(&periods));
        a.period_std = Some(std_dev(&periods));
        a.amplitude = Some(mean(&amps));
        a.amplitude_std = Some(std_dev(&amps));
        a.cycles = fit.settled.len();
        let (s0, s1) = (
            fit.settled[0].t_start,
            fit.settled[fit.settled.len() - 1].t_end,
        );
        a.settle_time = Some(s0);
        let k = event_times.iter().filter(|&&t| t >= s0 && t < s1).count();
        a.events_per_cycle = Some(k as f64 / fit.settled.len() as f64);
        a.axis = axis;
    };
    let cv = |v: &[f64]| std_dev(v) / mean(v).abs();
    if let Some(fit) = periodic(&s_cycles, w0, w1, p) {
        let amp = mean(&fit.settled.iter().map(|c| c.r_max).collect::<Vec<_>>());
        let worst_min = fit.settled.iter().map(|c| c.r_min).fold(0.0, f64::max);
        if worst_min < p.centre_tol * amp {
            let periods: Vec<f64> = fit.settled.iter().map(Cycle::period).collect();
            let amps: Vec<f64> = fit.settled.iter().map(|c| c.r_max).collect();
            let mut a = RunAnalysis::new(
                Outcome::LimitCycle,
                w0,
                w1,
                format!(
                    "{} settled cycles{} of r_s along axis ({:.3}, {:.3}) (across/along spread {:.3}); period cv {:.2e} within period_tol {}; amplitude cv {:.2e} within amplitude_tol {}; every cycle passes the centre: min r_o <= {worst_min:.3e} < centre_tol {} x amplitude",
                    fit.settled.len(),
                    if fit.group == 2 {
                        " (period doubled)"
                    } else {
                        ""
                    },
                    axis[0],
                    axis[1],
                    (var2 / var1.max(1e-300)).sqrt(),
                    cv(&periods),
                    p.period_tol,
                    cv(&amps),
                    p.amplitude_tol,
                    p.centre_tol
                ),
            );
            stats(&mut a, &fit);
            return done(a);
        }
    }

    // Precessing: r_o periodic, never near the centre.
    let r_std = std_dev(&r);
    let r_cycles = cycles_of(&series.t, &r_all, &r_all, mean(&r), 0.3 * r_std);
    if let Some(fit) = periodic(&r_cycles, w0, w1, p) {
        let amp = mean(&fit.settled.iter().map(|c| c.r_max).collect::<Vec<_>>());
        let closest = fit
            .settled
            .iter()
            .map(|c| c.r_min)
            .fold(f64::INFINITY, f64::min);
        if closest >= p.centre_tol * amp {
            // Precession: the turn of the position between successive peaks.
            let angle_at = |tq: f64| {
                let i = series.t.partition_point(|&t| t < tq).min(n - 1);
                series.y[i].atan2(series.x[i])
            };
            let turns: Vec<f64> = fit
                .settled
                .windows(2)
                .map(|c| {
                    let d = angle_at(c[1].t_max) - angle_at(c[0].t_max);
                    (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                        - std::f64::consts::PI
                })
                .collect();
            let periods: Vec<f64> = fit.settled.iter().map(Cycle::period).collect();
            let amps: Vec<f64> = fit.settled.iter().map(|c| c.r_max).collect();
            let mut a = RunAnalysis::new(
                Outcome::Precessing,
                w0,
                w1,
                format!(
                    "{} settled cycles{} of r_o; period cv {:.2e} within period_tol {}; amplitude cv {:.2e} within amplitude_tol {}; misses the centre: min r_o {closest:.4} >= centre_tol {} x amplitude; precession {:.4} rad per cycle",
                    fit.settled.len(),
                    if fit.group == 2 {
                        " (period doubled)"
                    } else {
                        ""
                    },
                    cv(&periods),
                    p.period_tol,
                    cv(&amps),
                    p.amplitude_tol,
                    p.centre_tol,
                    mean(&turns)
                ),
            );
            stats(&mut a, &fit);
            return done(a);
        }
    }

    // A circular orbit: r_o constant, the angle turning steadily.
    if r_std < p.r_tol && drift.abs() < p.r_tol && r_eq > p.r_tol {
        let mut theta: Vec<f64> = w.x.iter().zip(&w.y).map(|(x, y)| y.atan2(*x)).collect();
        for i in 1..theta.len() {
            let d = theta[i] - theta[i - 1];
            theta[i] = theta[i - 1] + (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
        }
        let (_, omega) = line_fit(&w.t, &theta);
        let turns = omega.abs() * (w1 - w0) / std::f64::consts::TAU;
        if turns >= p.min_cycles as f64 {
            let mut a = RunAnalysis::new(
                Outcome::Precessing,
                w0,
                w1,
                format!(
                    "circular orbit: r_o std {r_std:.3e} < r_tol {:.1e}; {turns:.1} turns at angular velocity {omega:.4e}",
                    p.r_tol
                ),
            );
            a.period = Some(std::f64::consts::TAU / omega.abs());
            a.period_std = Some(0.0);
            a.amplitude = Some(r_eq);
            a.amplitude_std = Some(r_std);
            a.axis = axis;
            return done(a);
        }
    }

    let n_s = count_in(&s_cycles);
    let n_r = count_in(&r_cycles);
    let in_w =
        |cs: &[Cycle]| -> Vec<Cycle> { cs.iter().filter(|c| c.t_start >= w0).copied().collect() };
    let (sw, rw) = (in_w(&s_cycles), in_w(&r_cycles));
    let describe = |cs: &[Cycle]| {
        let periods: Vec<f64> = cs.iter().map(Cycle::period).collect();
        let amps: Vec<f64> = cs.iter().map(|c| c.r_max).collect();
        format!(
            "period cv {:.2e} (tol {}), amplitude cv {:.2e} (tol {})",
            cv(&periods),
            p.period_tol,
            cv(&amps),
            p.amplitude_tol
        )
    };
    if n_s.max(n_r) >= p.min_cycles {
        let mut a = RunAnalysis::new(
            Outcome::Chaotic,
            w0,
            w1,
            format!(
                "moving (max speed {max_speed:.3e} >= speed_tol {:.1e} or r_o excursion {excursion:.3e} >= r_tol {:.1e}); {n_s} cycles of r_s ({}) and {n_r} of r_o ({}) in the window, no settled periodic tail of {} cycles covering {} of it",
                p.speed_tol,
                p.r_tol,
                describe(&sw),
                describe(&rw),
                p.min_cycles,
                p.settled_fraction
            ),
        );
        a.axis = axis;
        return done(a);
    }
    let mut a = RunAnalysis::new(
        Outcome::Transient,
        w0,
        w1,
        format!(
            "still moving (max speed {max_speed:.3e} >= speed_tol {:.1e} or r_o drift {drift:.3e} / excursion {excursion:.3e} >= r_tol {:.1e}) with only {} cycles in the window < min_cycles {}",
            p.speed_tol,
            p.r_tol,
            n_s.max(n_r),
            p.min_cycles
        ),
    );
    a.axis = axis;
    done(a)
}
