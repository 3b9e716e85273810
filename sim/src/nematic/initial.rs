//! Initial orientation fields: `D = lam2 n n + lam1 (I - n n)` with
//! `n = (cos theta, sin theta)` and `theta` from the chosen pattern.
//!
//! Radial and circumferential states (`m_o = +1`, defect-free in the fluid)
//! are centred on the container's centre when it lies inside the object (the
//! paper's "axisymmetric about the container center" start), otherwise on the
//! object's centre. The half-charge states put a `+-1/2` structure on the
//! object: `theta = +-arg(z - x_o)/2`, whose jump by `pi` across the branch
//! cut is invisible in `D`.

use crate::geometry::Vec2;

/// A director pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitialField {
    /// Uniform director at this angle: `m_o = 0`.
    Uniform(f64),
    /// Radial: `m_o = +1`.
    Radial,
    /// Circumferential: `m_o = +1`.
    Circumferential,
    /// `+1/2` about the object.
    PlusHalf,
    /// `-1/2` about the object.
    MinusHalf,
    /// A smooth random director (a sum of random Fourier modes of the angle).
    Random(u64),
}

/// SplitMix64: a small, well-known, deterministic generator.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// The director angle of `field` at `x` for an object of radius `a` at `x_o`.
pub fn director_angle(field: InitialField, x: Vec2, x_o: Vec2, a: f64, modes: &[[f64; 4]]) -> f64 {
    let centre = if x_o[0].hypot(x_o[1]) < a {
        [0.0, 0.0]
    } else {
        x_o
    };
    let phi_c = (x[1] - centre[1]).atan2(x[0] - centre[0]);
    let phi_o = (x[1] - x_o[1]).atan2(x[0] - x_o[0]);
    match field {
        InitialField::Uniform(angle) => angle,
        InitialField::Radial => phi_c,
        InitialField::Circumferential => phi_c + std::f64::consts::FRAC_PI_2,
        InitialField::PlusHalf => 0.5 * phi_o,
        InitialField::MinusHalf => -0.5 * phi_o,
        InitialField::Random(_) => modes
            .iter()
            .map(|m| m[0] * (m[1] * x[0] + m[2] * x[1] + m[3]).sin())
            .sum(),
    }
}

/// Random Fourier modes `[amplitude, kx, ky, phase]` for a seed.
pub fn random_modes(seed: u64) -> Vec<[f64; 4]> {
    let mut s = seed;
    (0..8)
        .map(|_| {
            let amp = 2.0 * splitmix(&mut s);
            let kmag = 0.5 + 2.5 * splitmix(&mut s);
            let dir = std::f64::consts::TAU * splitmix(&mut s);
            let phase = std::f64::consts::TAU * splitmix(&mut s);
            [amp, kmag * dir.cos(), kmag * dir.sin(), phase]
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
/// Nodal `D11`, `D12` of `field` with smaller eigenvalue `lam1` at nodes
/// `(x, y)`, the director angle perturbed by at most `noise` radians:
/// `noise * sum_j a_j sin(k_j . x + phi_j) / sum_j a_j` with the modes of
/// [`random_modes`]`(seed)` (`noise = 0`: the pattern itself, bit for bit).
pub fn initial_d(
    field: InitialField,
    lam1: f64,
    noise: f64,
    seed: u64,
    x: &[f64],
    y: &[f64],
    x_o: Vec2,
    a: f64,
    d11: &mut [f64],
    d12: &mut [f64],
) {
    let modes = match field {
        InitialField::Random(s) => random_modes(s),
        _ => Vec::new(),
    };
    let pert = if noise > 0.0 {
        random_modes(seed)
    } else {
        Vec::new()
    };
    let norm: f64 = pert
        .iter()
        .map(|m| m[0])
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let s = 1.0 - 2.0 * lam1;
    for i in 0..x.len() {
        let mut th = director_angle(field, [x[i], y[i]], x_o, a, &modes);
        if noise > 0.0 {
            let p: f64 = pert
                .iter()
                .map(|m| m[0] * (m[1] * x[i] + m[2] * y[i] + m[3]).sin())
                .sum();
            th += noise * p / norm;
        }
        let (s2, c2) = (2.0 * th).sin_cos();
        // D = I/2 + (s/2) (cos 2th, sin 2th; sin 2th, -cos 2th)
        d11[i] = 0.5 + 0.5 * s * c2;
        d12[i] = 0.5 * s * s2;
    }
}
