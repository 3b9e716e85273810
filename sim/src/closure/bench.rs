//! Speed and accuracy of each closure, as data for `activenem bench closure`.
//!
//! [`bench_table`] times every [`ClosureKind`] over the same set of `D`s
//! (lam1 log-spaced over `[1e-8, 1/2]` and uniform over `[0, 1/2]`, director
//! angles spread over `[0, pi)`), cold (`b_warm = NaN`) and warm (`b_warm`
//! the exact `b` of a `lam1` off by relative `1e-3`, a typical time-step
//! change), with `std::time::Instant` and `std::hint::black_box`; and
//! measures each closure's error against the exact Bingham closure.

use std::hint::black_box;
use std::time::{Duration, Instant};

use super::bingham::{self, BinghamParams, RatioMethod};
use super::{Closure, ClosureKind};

/// One row of the speed/accuracy table.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRow {
    /// Closure name ([`Closure::name`]).
    pub closure: &'static str,
    /// Nanoseconds per evaluation, cold start.
    pub ns_cold: f64,
    /// Nanoseconds per evaluation, warm start.
    pub ns_warm: f64,
    /// Nanoseconds per warm evaluation on the Newton branch only
    /// (`lam1` uniform in `[2e-3, (1 - 1/32)/2]`, where every Bingham call
    /// iterates: the worst case).
    pub ns_warm_newton: f64,
    /// Mean Newton iterations per evaluation, cold.
    pub iters_cold: f64,
    /// Mean Newton iterations per evaluation, warm.
    pub iters_warm: f64,
    /// Max absolute error of the five lab-frame components against exact
    /// Bingham (for the Bingham rows: against the other Bingham evaluation).
    pub max_abs_err: f64,
    /// Max relative error of the smallest eigenframe component
    /// `S'2222 ~ 3 lam1^2` over the `lam1` grid.
    pub max_rel_err_small: f64,
}

/// Settings of [`bench_table_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchParams {
    /// Number of `D`s in the workload.
    pub points: usize,
    /// Wall time of each timing (ten runs of a tenth of it; the fastest counts).
    pub min_time: Duration,
}

impl Default for BenchParams {
    fn default() -> Self {
        Self {
            points: 2048,
            min_time: Duration::from_millis(200),
        }
    }
}

/// The workload: `(d11, d12, lam1)` triples.
pub fn workload(points: usize) -> Vec<(f64, f64, f64)> {
    let n = points.max(2);
    (0..n)
        .map(|k| {
            let u = k as f64 / (n - 1) as f64;
            let lam1 = if k % 2 == 0 {
                (10f64.powf(-8.0 + 8.0 * u) * 0.5).min(0.5)
            } else {
                0.5 * u
            };
            let theta = std::f64::consts::PI * ((k as f64 * 0.618_033_988_749_894_9) % 1.0);
            let (d11, d12) = d_of(lam1, theta);
            (d11, d12, lam1)
        })
        .collect()
}

/// `D = R diag(lam2, lam1) R^T` for director angle `theta`, as `(d11, d12)`.
pub fn d_of(lam1: f64, theta: f64) -> (f64, f64) {
    let s = 1.0 - 2.0 * lam1;
    let (s2, c2) = (2.0 * theta).sin_cos();
    (0.5 + 0.5 * s * c2, 0.5 * s * s2)
}

/// Nanoseconds per evaluation: calibrates a repetition count filling a tenth
/// of `min_time`, then takes the fastest of ten such runs (robust against
/// other load on the machine).
fn time_per_eval<F: FnMut() -> f64>(mut f: F, evals: usize, min_time: Duration) -> f64 {
    let slice = min_time / 10;
    let mut reps = 1u64;
    loop {
        let t0 = Instant::now();
        for _ in 0..reps {
            black_box(f());
        }
        if t0.elapsed() >= slice || reps > (1 << 40) {
            break;
        }
        reps *= 2;
    }
    let mut best = f64::INFINITY;
    for _ in 0..10 {
        let t0 = Instant::now();
        for _ in 0..reps {
            black_box(f());
        }
        best = best.min(t0.elapsed().as_secs_f64());
    }
    best * 1e9 / (reps as f64 * evals as f64)
}

/// [`bench_table_with`] at the default settings.
pub fn bench_table() -> Vec<BenchRow> {
    bench_table_with(&BenchParams::default())
}

/// Times and checks every [`ClosureKind`].
pub fn bench_table_with(params: &BenchParams) -> Vec<BenchRow> {
    let work = workload(params.points);
    let exact = super::Bingham::default();
    let reference = super::Bingham::with_params(BinghamParams {
        ratio: RatioMethod::Bessel,
        ..BinghamParams::default()
    });
    // warm starts: exact b at lam1 (1 - 1e-3), same angle
    let warm: Vec<f64> = work
        .iter()
        .map(|&(_, _, l)| {
            bingham::eigen(l * (1.0 - 1e-3), f64::NAN, &BinghamParams::default())
                .map(|e| e.b)
                .unwrap_or(f64::NAN)
        })
        .collect();
    let cold = vec![f64::NAN; work.len()];
    let d11: Vec<f64> = work.iter().map(|w| w.0).collect();
    let d12: Vec<f64> = work.iter().map(|w| w.1).collect();
    // the Newton-branch workload
    let n_mid = params.points.max(2);
    let (lo, hi) = (bingham::LAM1_ALIGN, 0.5 * (1.0 - bingham::S_ISO));
    let mid: Vec<(f64, f64, f64)> = (0..n_mid)
        .map(|k| {
            let l = lo + (hi - lo) * ((k as f64 * 0.618_033_988_749_894_9) % 1.0);
            let theta = std::f64::consts::PI * ((k as f64 * 0.414_213_562_373_095) % 1.0);
            let (a, b) = d_of(l, theta);
            let bw = bingham::eigen(l * (1.0 - 1e-3), f64::NAN, &BinghamParams::default())
                .map(|e| e.b)
                .unwrap_or(f64::NAN);
            (a, b, bw)
        })
        .collect();

    ClosureKind::ALL
        .iter()
        .map(|kind| {
            let run = |bw: &[f64]| -> f64 {
                let mut acc = 0.0;
                for i in 0..d11.len() {
                    if let Ok(m) = kind.eval(black_box(d11[i]), black_box(d12[i]), black_box(bw[i]))
                    {
                        acc += m.s.s1111 + m.dd_minus_sd.xy;
                    }
                }
                acc
            };
            let ns_cold = time_per_eval(|| run(&cold), d11.len(), params.min_time);
            let ns_warm = time_per_eval(|| run(&warm), d11.len(), params.min_time);
            let ns_warm_newton = time_per_eval(
                || {
                    let mut acc = 0.0;
                    for &(a, b, bw) in &mid {
                        if let Ok(m) = kind.eval(black_box(a), black_box(b), black_box(bw)) {
                            acc += m.s.s1111 + m.dd_minus_sd.xy;
                        }
                    }
                    acc
                },
                mid.len(),
                params.min_time,
            );
            let mut it_c = 0u64;
            let mut it_w = 0u64;
            let mut max_abs = 0.0_f64;
            for i in 0..d11.len() {
                let mc = kind.eval(d11[i], d12[i], cold[i]);
                let mw = kind.eval(d11[i], d12[i], warm[i]);
                let r = if matches!(
                    kind,
                    ClosureKind::Bingham | ClosureKind::BinghamHalley | ClosureKind::BinghamSeries5
                ) {
                    reference.eval(d11[i], d12[i], f64::NAN)
                } else {
                    exact.eval(d11[i], d12[i], f64::NAN)
                };
                if let (Ok(mc), Ok(mw), Ok(r)) = (mc, mw, r) {
                    it_c += u64::from(mc.iters);
                    it_w += u64::from(mw.iters);
                    for (a, b) in mc.components().iter().zip(r.components()) {
                        max_abs = max_abs.max((a - b).abs());
                    }
                } else {
                    max_abs = f64::INFINITY;
                }
            }
            // relative error of the tiny component on an aligned grid (angle 0)
            let mut max_rel = 0.0_f64;
            for k in 0..=80 {
                let l = 1e-8 * 10f64.powf(k as f64 / 80.0 * (0.5e8f64).log10());
                let d11a = 1.0 - l.min(0.5);
                let l_eff = 1.0 - d11a;
                let e = bingham::eigen(l_eff, f64::NAN, &BinghamParams::default());
                let m = kind.eval(d11a, 0.0, f64::NAN);
                if let (Ok(e), Ok(m)) = (e, m) {
                    max_rel = max_rel.max(((m.s.s2222 - e.bb) / e.bb).abs());
                }
            }
            let n = d11.len() as f64;
            BenchRow {
                closure: kind.name(),
                ns_cold,
                ns_warm,
                ns_warm_newton,
                iters_cold: it_c as f64 / n,
                iters_warm: it_w as f64 / n,
                max_abs_err: max_abs,
                max_rel_err_small: max_rel,
            }
        })
        .collect()
}
