// Shared synthetic signals for the analyze tests (included with `mod`).
#![allow(dead_code, missing_docs)]

use activenem_analyze::RunSeries;
use std::f64::consts::TAU;

/// Deterministic normal deviates (xorshift64* and Box-Muller).
pub struct Noise(u64);

impl Noise {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }
}

/// An oscillation through the centre along the axis at `angle`, of period
/// `period` and peak |r_s| = `amp`, with a third harmonic (sinusoid-like)
/// and position noise `sigma`; `t` from 0 to `t_end` in steps `dt`.
pub fn oscillation(
    period: f64,
    amp: f64,
    angle: f64,
    sigma: f64,
    t_end: f64,
    dt: f64,
    seed: u64,
) -> RunSeries {
    let mut noise = Noise::new(seed);
    let shape = |t: f64| {
        let p = TAU * t / period;
        p.sin() - 0.12 * (3.0 * p).sin()
    };
    // Peak of the shape, numerically.
    let peak = (0..100_000)
        .map(|i| shape(period * i as f64 / 100_000.0).abs())
        .fold(0.0, f64::max);
    let n = (t_end / dt).round() as usize + 1;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let (mut x, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for &ti in &t {
        let s = amp * shape(ti) / peak;
        x.push(s * angle.cos() + sigma * noise.normal());
        y.push(s * angle.sin() + sigma * noise.normal());
    }
    RunSeries::from_positions(t, x, y)
}

/// x + i y = A e^{i w1 t} + B e^{i w2 t}: an epicycle (spirograph).
pub fn epicycle(a: f64, b: f64, w1: f64, w2: f64, t_end: f64, dt: f64) -> RunSeries {
    let n = (t_end / dt).round() as usize + 1;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let x = t
        .iter()
        .map(|t| a * (w1 * t).cos() + b * (w2 * t).cos())
        .collect();
    let y = t
        .iter()
        .map(|t| a * (w1 * t).sin() + b * (w2 * t).sin())
        .collect();
    RunSeries::from_positions(t, x, y)
}

/// A damped approach to r_eq along the negative x axis, with an overshoot.
pub fn damped_approach(r0: f64, r_eq: f64, tau: f64, t_end: f64, dt: f64) -> RunSeries {
    let n = (t_end / dt).round() as usize + 1;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let r: Vec<f64> = t
        .iter()
        .map(|t| r_eq + (r0 - r_eq) * (-t / tau).exp() * (TAU * t / (6.0 * tau)).cos())
        .collect();
    let x: Vec<f64> = r.iter().map(|r| -r).collect();
    let y = vec![0.0; n];
    let mut s = RunSeries::from_positions(t.clone(), x, y);
    // Exact velocity.
    s.u_x = t
        .iter()
        .map(|t| {
            let w = TAU / (6.0 * tau);
            let e = (r0 - r_eq) * (-t / tau).exp();
            -(e * (-(1.0 / tau) * (w * t).cos() - w * (w * t).sin()))
        })
        .collect();
    s.u_y = vec![0.0; n];
    s.m_o = vec![1.0; n];
    s
}

/// A trajectory driven by the logistic map at r = 3.9: a new target every
/// `hop` time units, linearly interpolated.
pub fn logistic_trajectory(t_end: f64, dt: f64, hop: f64) -> RunSeries {
    let n = (t_end / dt).round() as usize + 1;
    let hops = (t_end / hop).ceil() as usize + 2;
    let mut l = 0.3141;
    let mut m = 0.2718;
    let mut pts = Vec::with_capacity(hops);
    for _ in 0..hops {
        l = 3.9 * l * (1.0 - l);
        m = 3.9 * m * (1.0 - m);
        pts.push((0.8 * (2.0 * l - 1.0), 0.3 * (2.0 * m - 1.0)));
    }
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for &ti in &t {
        let k = (ti / hop).floor() as usize;
        let f = ti / hop - k as f64;
        x.push(pts[k].0 + f * (pts[k + 1].0 - pts[k].0));
        y.push(pts[k].1 + f * (pts[k + 1].1 - pts[k].1));
    }
    RunSeries::from_positions(t, x, y)
}

/// A trajectory driven by the Lorenz system (sigma 10, rho 28, beta 8/3),
/// x and y scaled into the unit disc, slowed by `slow`.
pub fn lorenz_trajectory(t_end: f64, dt: f64, slow: f64) -> RunSeries {
    let n = (t_end / dt).round() as usize + 1;
    let (mut a, mut b, mut c) = (1.0f64, 1.0f64, 20.0f64);
    let h = dt / slow / 20.0;
    let mut t = Vec::with_capacity(n);
    let (mut x, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        t.push(i as f64 * dt);
        x.push(a / 25.0);
        y.push(b / 35.0);
        for _ in 0..20 {
            // RK2 (midpoint)
            let f = |a: f64, b: f64, c: f64| {
                (10.0 * (b - a), a * (28.0 - c) - b, a * b - 8.0 / 3.0 * c)
            };
            let k1 = f(a, b, c);
            let k2 = f(a + 0.5 * h * k1.0, b + 0.5 * h * k1.1, c + 0.5 * h * k1.2);
            a += h * k2.0;
            b += h * k2.1;
            c += h * k2.2;
        }
    }
    RunSeries::from_positions(t, x, y)
}
