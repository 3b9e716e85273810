//! Homogeneous (space-independent) dynamics of `D`, with an optional uniform
//! simple shear `G = [[0, g], [0, 0]]` (`G_ij = du_i/dx_j`):
//!
//! ```text
//! dD/dt = G.D + D.G^T - 2 S:E + 4 zeta (D.D - S:D) - 4 d_R (D - I/2),
//! E = (G + G^T)/2.
//! ```
//!
//! Flow-free (`g = 0`) and fully symmetric `S`, `D.D - S:D = 2 C (D - I/2)`
//! (see [`crate::closure`]), so `Q = D - I/2` only changes its length:
//!
//! ```text
//! dQ/dt = (8 zeta C(lam1) - 4 d_R) Q,
//! ```
//!
//! with `C = S'1122`. Isotropy (`C = 1/8`) grows at rate `zeta - 4 d_R`: it
//! loses stability at `zeta = 4 d_R`. Above, the ordered equilibrium solves
//! `C(lam1*) = d_R / (2 zeta)`; with Bingham `C = s/(4b)` decreases
//! monotonically in `b`, so the root is unique and stable.

use super::bingham::{self, BinghamParams};
use super::{Closure, ClosureError, Sym2};

/// Parameters of the homogeneous problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomogeneousParams {
    /// Steric alignment `zeta`.
    pub zeta: f64,
    /// Rotational diffusion `d_R`.
    pub d_r: f64,
    /// Shear rate `g` of `G = [[0, g], [0, 0]]`.
    pub shear: f64,
}

impl Default for HomogeneousParams {
    fn default() -> Self {
        Self {
            zeta: 0.7,
            d_r: 0.02,
            shear: 0.0,
        }
    }
}

/// `dD/dt` (as `dD11/dt`, `dD12/dt`) and the `b` found on the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rate {
    /// `dD11/dt` (`dD22/dt = -dD11/dt`).
    pub d11: f64,
    /// `dD12/dt`.
    pub d12: f64,
    /// Bingham parameter at the evaluation point (warm start for the next).
    pub b: f64,
}

/// Right-hand side of the homogeneous `D` equation at `D = (d11, d12)`.
#[inline]
pub fn rhs<C: Closure + ?Sized>(
    closure: &C,
    d11: f64,
    d12: f64,
    b_warm: f64,
    p: &HomogeneousParams,
) -> Result<Rate, ClosureError> {
    let m = closure.eval(d11, d12, b_warm)?;
    let g = p.shear;
    let se = m.s_colon(Sym2::new(0.0, 0.5 * g, 0.0));
    let a = m.dd_minus_sd;
    let z4 = 4.0 * p.zeta;
    let r4 = 4.0 * p.d_r;
    Ok(Rate {
        d11: 2.0 * g * d12 - 2.0 * se.xx + z4 * a.xx - r4 * (d11 - 0.5),
        d12: g * (1.0 - d11) - 2.0 * se.xy + z4 * a.xy - r4 * d12,
        b: m.b,
    })
}

/// One classical RK4 step of size `dt`; `b` is the warm start (updated).
pub fn step_rk4<C: Closure + ?Sized>(
    closure: &C,
    d: (f64, f64),
    b: &mut f64,
    dt: f64,
    p: &HomogeneousParams,
) -> Result<(f64, f64), ClosureError> {
    let k1 = rhs(closure, d.0, d.1, *b, p)?;
    let k2 = rhs(
        closure,
        d.0 + 0.5 * dt * k1.d11,
        d.1 + 0.5 * dt * k1.d12,
        k1.b,
        p,
    )?;
    let k3 = rhs(
        closure,
        d.0 + 0.5 * dt * k2.d11,
        d.1 + 0.5 * dt * k2.d12,
        k2.b,
        p,
    )?;
    let k4 = rhs(closure, d.0 + dt * k3.d11, d.1 + dt * k3.d12, k3.b, p)?;
    *b = k1.b;
    Ok((
        d.0 + dt / 6.0 * (k1.d11 + 2.0 * k2.d11 + 2.0 * k3.d11 + k4.d11),
        d.1 + dt / 6.0 * (k1.d12 + 2.0 * k2.d12 + 2.0 * k3.d12 + k4.d12),
    ))
}

/// One forward-Euler step (used to show where explicit steps overshoot).
pub fn step_euler<C: Closure + ?Sized>(
    closure: &C,
    d: (f64, f64),
    b: &mut f64,
    dt: f64,
    p: &HomogeneousParams,
) -> Result<(f64, f64), ClosureError> {
    let k = rhs(closure, d.0, d.1, *b, p)?;
    *b = k.b;
    Ok((d.0 + dt * k.d11, d.1 + dt * k.d12))
}

/// The stable homogeneous flow-free state for the Bingham closure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomogeneousEquilibrium {
    /// Smaller eigenvalue of the stable state (`1/2` when isotropy is stable).
    pub lam1_star: f64,
    /// Its Bingham parameter (`0` at isotropy).
    pub b_star: f64,
    /// Whether the isotropic state is (linearly or, at the threshold,
    /// nonlinearly) stable: `zeta <= 4 d_R`.
    pub isotropic_stable: bool,
    /// Linear growth rate of `D - I/2` at isotropy: `zeta - 4 d_R`.
    pub isotropic_growth_rate: f64,
    /// Linear growth rate of a change of the order `s = 1 - 2 lam1` at the
    /// stable state (negative; perturbations of the director angle are
    /// neutral). Equals `isotropic_growth_rate` when isotropy is stable.
    pub order_growth_rate: f64,
    /// The threshold `zeta_c = 4 d_R`.
    pub zeta_threshold: f64,
}

/// Stable homogeneous equilibrium of the flow-free Bingham dynamics.
///
/// Solves `C(lam1*) = d_R / (2 zeta)` by bisection on `lam1` (to the last
/// bit), with the exact closure.
pub fn equilibrium(zeta: f64, d_r: f64) -> Result<HomogeneousEquilibrium, ClosureError> {
    if !zeta.is_finite() || zeta < 0.0 {
        return Err(ClosureError::InvalidParameter {
            name: "zeta",
            value: zeta,
        });
    }
    if !d_r.is_finite() || d_r <= 0.0 {
        return Err(ClosureError::InvalidParameter {
            name: "d_r",
            value: d_r,
        });
    }
    let zeta_c = 4.0 * d_r;
    let iso_rate = zeta - zeta_c;
    if zeta <= zeta_c {
        return Ok(HomogeneousEquilibrium {
            lam1_star: 0.5,
            b_star: 0.0,
            isotropic_stable: true,
            isotropic_growth_rate: iso_rate,
            order_growth_rate: iso_rate,
            zeta_threshold: zeta_c,
        });
    }
    let kappa = d_r / (2.0 * zeta);
    let p = BinghamParams::default();
    let (mut lo, mut hi) = (0.0_f64, 0.5_f64);
    let mut b = f64::NAN;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let e = bingham::eigen(mid, b, &p)?;
        b = e.b;
        if e.c < kappa {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let lam1 = 0.5 * (lo + hi);
    let e = bingham::eigen(lam1, b, &p)?;
    // dC/dlam1 with C = s/(4b), db/dlam1 = 2 / g'(b)
    let (_, dg) = super::bessel::g_bessel(e.b);
    let s = 1.0 - 2.0 * lam1;
    let order_rate = if e.b > 0.0 && dg < 0.0 {
        let dc = -0.5 / e.b - s / (4.0 * e.b * e.b) * (2.0 / dg);
        -4.0 * zeta * s * dc
    } else {
        // lam1* rounded to 1/2: the threshold itself
        iso_rate
    };
    Ok(HomogeneousEquilibrium {
        lam1_star: lam1,
        b_star: e.b,
        isotropic_stable: false,
        isotropic_growth_rate: iso_rate,
        order_growth_rate: order_rate,
        zeta_threshold: zeta_c,
    })
}
