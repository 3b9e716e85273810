//! Fourth-moment closures `S = <pppp>` from the orientation tensor `D = <pp>`.
//!
//! # The maths
//!
//! `D` is 2x2, symmetric, trace 1, with eigenvalues `0 <= lam1 <= lam2 = 1 - lam1`.
//! Callers pass `D11, D12` only (`D22 = 1 - D11`), so the trace is 1 by
//! construction; [`OrientationTensor::from_full`] checks a full 2x2.
//!
//! In the eigenframe of `D` (major axis first, angle `t` from it) the Bingham
//! distribution is `Psi ~ exp(b cos 2t)`, and the fully symmetric `S` has three
//! distinct nonzero components
//!
//! ```text
//! A = S'1111 = <cos^4>,  B = S'2222 = <sin^4>,  C = S'1122 = <cos^2 sin^2>,
//! A + C = lam2,  B + C = lam1,
//! ```
//!
//! so, given `D`, one number (`C`) determines the closure: `C = s/(4b)` for
//! Bingham (`s = 1 - 2 lam1`), `C = lam1 lam2 h(lam1)` for the fitted
//! approximants. In the lab frame (director angle `theta`, `c = cos theta`,
//! `s_ = sin theta`)
//!
//! ```text
//! S1111 = A c^4 + 6 C c^2 s_^2 + B s_^4        S2222 = A s_^4 + 6 C c^2 s_^2 + B c^4
//! S1122 = C + c^2 s_^2 (A + B - 6 C)
//! S1112 = c s_ [A c^2 - B s_^2 - 3 C cos 2theta]   S1222 = c s_ [A s_^2 - B c^2 + 3 C cos 2theta]
//! ```
//!
//! with `cos 2theta = (D11 - D22)/s`, `sin 2theta = 2 D12 / s` taken from `D`
//! directly (no `atan2`), and `c^2`, `s_^2` from the half-angle formulas
//! written without cancellation (`s_^2 = sin^2 2theta / (2 (1 + cos 2theta))`
//! when `cos 2theta >= 0`). Only two lab components are independent given `D`:
//! `S1111 + S1122 = D11`, `S1112 + S1222 = D12`, `S1122 + S2222 = D22`.
//!
//! The contractions the equations need follow. For symmetric `E`,
//! `(S:E)_ij = S_ijkl E_kl`; for a fully symmetric `S`,
//!
//! ```text
//! D.D - S:D = C (D11 - D22, 2 D12; 2 D12, D22 - D11)        (exact, traceless)
//! ```
//!
//! (in the eigenframe it is `diag(lam2^2 - A lam2 - C lam1, ...) = C s diag(1, -1)`),
//! so the active term never suffers cancellation.
//!
//! `lam1` is computed from `det D / lam2` with an error-free product for
//! `D12^2`, so its *relative* accuracy is a few ulps of the given `D11, D12`.
//! Note that a lab-frame `D` near alignment only determines `lam1` to about
//! `1e-16` absolute (rounding of `D11 ~ 1`); [`bingham::eigen`] takes `lam1`
//! directly when full relative accuracy of the tiny components matters.
//!
//! # The closures
//!
//! * [`Bingham`]: exact (see [`bingham`] for the branches). Measured against an
//!   independent quadrature in `tests/closure_bingham.rs` over `lam1` in
//!   `[1e-8, 1/2]`: absolute error `<= 2.5e-15` (eigenframe) and `2.7e-15`
//!   (lab frame, all angles); relative error `<= 2.1e-12` in every component,
//!   the tiny `B ~ 3 lam1^2` included (the worst is `B = lam1 - C` just above
//!   the alignment switch, where the subtraction costs a factor `1/(3 lam1)`).
//! * [`Quadratic`]: `S_ijkl = D_ij D_kl` (not fully symmetric: `S1212 = D12^2`
//!   differs from `S1122 = D11 D22`; exact only for `D = pp`).
//! * [`Fitted`]: `C = lam1 lam2 h(lam1)` with `h` a degree-6 or degree-12
//!   polynomial interpolating the exact `C/(lam1 lam2)` at Chebyshev-Lobatto
//!   points in `lam1 in [0, 1/2]` (`h(0) = 1`, `h(1/2) = 1/2` exactly). Stated
//!   and tested bound on the absolute error of every eigenframe component:
//!   [`Fitted::ERROR_BOUND_6`] and [`Fitted::ERROR_BOUND_12`].
//!
//! # Stability where methods fail
//!
//! **Newton near alignment.** `g(b) = 1 - I1/I0 ~ 1/(2b)`: its slope
//! `~ -1/(2b^2)` vanishes as `lam1 -> 0`. Newton in `b` then behaves like the
//! reciprocal iteration: from below it at most doubles `b` per step (from a cold
//! `b = 1` to `lam1 = 1e-8`, `b = 2.5e7`, that is ~25 steps), and from above a
//! step overshoots to negative `b`. The code therefore (a) never runs Newton for
//! `lam1 < 2e-3`: the alignment series is closed-form there; (b) clamps every
//! iterate to `[2^-5, 2^7)`, which brackets every middle-branch root (after the
//! first step `g` convex means the iterates rise monotonically to the root);
//! (c) cold-starts from Banerjee's `b ~ s (2 - s^2)/(1 - s^2)`; (d) returns
//! [`ClosureError::NoConvergence`] if `max_iter` is exceeded. Measured
//! iterations (test `newton_iterations_against_lam1`, 201 `lam1` over the
//! Newton branch `[2e-3, 0.484]`):
//!
//! | start | Newton | Halley ([`Solver::Halley`]) |
//! |---|---|---|
//! | warm (`b` of a `lam1` off by relative `1e-3`) | 3 everywhere | 2 |
//! | cold (Banerjee guess) | 2 (near isotropy) to 4 (`lam1 ~ 0.007-0.2`) | <= 3 |
//! | worst start (far end of the bracket, `0`, `-1`, `inf`, `1e300`) | 4 (near isotropy) to 13 (`lam1 = 2e-3`) | - |
//!
//! The worst-start count grows as `lam1 -> 0` exactly as the reciprocal
//! iteration predicts (one doubling of `b` per step); without the alignment
//! series and the clamp it would be ~25 at `lam1 = 1e-8`, or divergence. Near isotropy `g` is nearly linear (`1 - b/2`) and
//! Newton is fast, but `b ~ 2s` is ill-defined relative to itself, so the
//! isotropy series takes over for `s < 1/32`.
//!
//! **The quadratic closure and negative `lam1`.** In continuous time neither
//! closure lets `lam1` cross 0 in the homogeneous or shear problem: for the
//! quadratic closure the Jeffery part gives `D(t) = F D0 F^T / tr(...)` (a
//! congruence, which keeps `D` positive semi-definite), and the active and
//! diffusive parts give `dlam1/dt = s (2 d_R - 4 zeta lam1 lam2)`, positive at
//! `lam1 = 0`. What fails is explicit time stepping: the quadratic relaxation
//! rate `4 zeta s lam2` is larger than Bingham's, so one forward-Euler step of
//! the homogeneous problem from `lam1 = 1/4` with `zeta = 8`, `dt = 0.1`
//! overshoots to `lam1 = -0.048` (Bingham: `0.080`). The quadratic closure's
//! own isotropic-nematic threshold is `zeta = 2 d_R`, not `4 d_R`, and near
//! the threshold its ordered state is too ordered (`zeta = 0.1`:
//! `lam1* = 0.113` against Bingham's `0.205`; at `zeta = 8` they agree to 0.3%). In every such case the next closure call
//! returns [`ClosureError::NegativeLam1`] (beyond a `1e-13` rounding
//! tolerance, within which `lam1` is clamped to 0): the caller must stop or
//! shorten the step; nothing produces NaN. Tests: `quadratic_*` in
//! `tests/closure_alternatives.rs`.
//!
//! **Explicit stages near perfect alignment (any closure).** The rods'
//! manifold `lam1 = 0` is the circle `|D - I/2| = 1/2` in `(D11, D12)`; an
//! explicit stage moves along a straight line and leaves the circle by about
//! `(dt |dD/dt|)^2`. In simple shear (`g = 0.8`, RK4, `dt = 1e-3`, from
//! `lam1 = 1e-9`) a stage reaches `lam1 = -1.2e-7`, and the default 1e-13
//! tolerance turns that into [`ClosureError::NegativeLam1`]. A caller that
//! integrates near-perfect rods sets [`BinghamParams::lam1_tol`] above that
//! excursion (the clamped closure is then `S = pppp`); with `1e-6` the run
//! follows Jeffery's `cot phi = cot phi0 + g t` to `1e-7` (test
//! `rod_in_shear_follows_jeffery`).
//!
//! # Speed
//!
//! [`bench::bench_table`] (ns per evaluation, the fastest of ten runs, on
//! this 2-core machine *while other builds ran*, so +-30%; workload of 2048
//! `D`s, half with `lam1` log-spaced over `[1e-8, 1/2]`; "Newton branch" =
//! only `lam1` in `[2e-3, 0.484]`, where every Bingham call iterates):
//!
//! | closure | cold | warm | warm, Newton branch | max abs error vs Bingham |
//! |---|---|---|---|---|
//! | `bingham` (Newton, default) | 75 | 62 | 80 | (5e-16 vs the Bessel path) |
//! | `bingham-halley` | 65 | 50 | 62 | |
//! | `bingham-series5` | 76 | 71 | 73 | |
//! | `bingham-bessel` (reference) | 151 | 131 | 178 | |
//! | `quadratic` | 10 | 10 | 10 | 0.125 |
//! | `fitted-6` | 26 | 26 | 26 | 3.6e-4 |
//! | `fitted-12` | 30 | 30 | 32 | 4.5e-5 |
//!
//! About 25 ns of every fully symmetric closure is the lab-frame part (a
//! square root, two divisions, the error-free `det D`, the rotation); each
//! Newton iteration adds ~18 ns. The target has no FMA, so the polynomials are
//! evaluated by Estrin's scheme. [`Solver::Halley`] is the fastest exact
//! option (2 evaluations warm); [`Solver::Series5`] needs only 1-2 but its
//! derivative chain costs as much as an evaluation.

mod error;
#[allow(dead_code)]
mod tables;

pub mod bench;
pub mod bessel;
pub mod bingham;
pub mod homogeneous;

pub use bingham::{BinghamParams, EigenMoment, RatioMethod, Solver};
pub use error::ClosureError;

use bessel::estrin;
use tables::{FIT_H6, FIT_H6_ERR, FIT_H12, FIT_H12_ERR};

/// A symmetric 2x2 tensor `(xx, xy; xy, yy)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sym2 {
    /// `(1, 1)` component.
    pub xx: f64,
    /// `(1, 2) = (2, 1)` component.
    pub xy: f64,
    /// `(2, 2)` component.
    pub yy: f64,
}

impl Sym2 {
    /// Builds from components.
    #[inline]
    pub const fn new(xx: f64, xy: f64, yy: f64) -> Self {
        Self { xx, xy, yy }
    }
}

/// Lab-frame components of a fourth-order tensor with the symmetries
/// `S_ijkl = S_jikl = S_klij`.
///
/// For a fully symmetric `S` (Bingham, fitted) `s1212 == s1122`; the
/// quadratic closure's `S_ijkl = D_ij D_kl` has `s1212 = D12^2` instead.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FourthMoment {
    /// `S_1111`.
    pub s1111: f64,
    /// `S_1112`.
    pub s1112: f64,
    /// `S_1122`.
    pub s1122: f64,
    /// `S_1212`.
    pub s1212: f64,
    /// `S_1222`.
    pub s1222: f64,
    /// `S_2222`.
    pub s2222: f64,
}

impl FourthMoment {
    /// `(S:E)_ij = S_ijkl E_kl` for symmetric `E`.
    #[inline]
    pub fn colon(&self, e: Sym2) -> Sym2 {
        let e12 = 2.0 * e.xy;
        Sym2 {
            xx: self.s1111 * e.xx + self.s1112 * e12 + self.s1122 * e.yy,
            xy: self.s1112 * e.xx + self.s1212 * e12 + self.s1222 * e.yy,
            yy: self.s1122 * e.xx + self.s1222 * e12 + self.s2222 * e.yy,
        }
    }
}

/// Everything one closure evaluation returns at one point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Moment {
    /// The input `D` (`yy = 1 - xx`).
    pub d: Sym2,
    /// Smaller eigenvalue of `D`.
    pub lam1: f64,
    /// Bingham parameter, for warm starts. Exact for [`Bingham`]; for the
    /// other closures, the `b` their `C` corresponds to (fitted) or Banerjee's
    /// estimate (quadratic), still a good warm start.
    pub b: f64,
    /// Newton iterations spent (0 for closed forms).
    pub iters: u32,
    /// Lab-frame fourth moment.
    pub s: FourthMoment,
    /// `D.D - S:D` (traceless for fully symmetric closures).
    pub dd_minus_sd: Sym2,
}

impl Moment {
    /// `S:E` for a symmetric `E`.
    #[inline]
    pub fn s_colon(&self, e: Sym2) -> Sym2 {
        self.s.colon(e)
    }

    /// `S:D`.
    #[inline]
    pub fn s_colon_d(&self) -> Sym2 {
        self.s.colon(self.d)
    }

    /// `[s1111, s1112, s1122, s1222, s2222]`.
    #[inline]
    pub fn components(&self) -> [f64; 5] {
        let s = &self.s;
        [s.s1111, s.s1112, s.s1122, s.s1222, s.s2222]
    }
}

/// A validated trace-1 symmetric `D`, stored as `(D11, D12)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationTensor {
    /// `D11`.
    pub d11: f64,
    /// `D12 = D21`.
    pub d12: f64,
}

impl OrientationTensor {
    /// From `D11, D12` (`D22 = 1 - D11`: trace 1 by construction). Checks only
    /// finiteness; positivity is checked by the closures.
    pub fn new(d11: f64, d12: f64) -> Result<Self, ClosureError> {
        if !(d11.is_finite() && d12.is_finite()) {
            return Err(ClosureError::NonFinite { d11, d12 });
        }
        Ok(Self { d11, d12 })
    }

    /// From a full 2x2 `[[d11, d12], [d21, d22]]`: checks finiteness, symmetry
    /// and trace 1 to absolute tolerance `tol`, and `lam1 >= -tol`.
    pub fn from_full(
        d11: f64,
        d12: f64,
        d21: f64,
        d22: f64,
        tol: f64,
    ) -> Result<Self, ClosureError> {
        if !(d11.is_finite() && d12.is_finite() && d21.is_finite() && d22.is_finite()) {
            return Err(ClosureError::NonFinite { d11, d12 });
        }
        if (d12 - d21).abs() > tol {
            return Err(ClosureError::NotSymmetric { d12, d21 });
        }
        let trace = d11 + d22;
        if (trace - 1.0).abs() > tol {
            return Err(ClosureError::Trace { trace });
        }
        let d12 = 0.5 * (d12 + d21);
        let (lam1, _) = lab_frame(d11, d12)?;
        if lam1 < -tol {
            return Err(ClosureError::NegativeLam1 { lam1 });
        }
        Ok(Self { d11, d12 })
    }

    /// Smaller eigenvalue (unclamped; an error only for non-finite fields,
    /// which the constructors exclude).
    pub fn lam1(&self) -> Result<f64, ClosureError> {
        lab_frame(self.d11, self.d12).map(|x| x.0)
    }
}

/// Rotation data of the eigenframe: `cos^2 theta`, `sin^2 theta`,
/// `cos theta sin theta`, `cos 2 theta`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    /// `cos^2 theta`.
    pub cc: f64,
    /// `sin^2 theta`.
    pub ss: f64,
    /// `cos theta sin theta`.
    pub cs: f64,
    /// `cos 2 theta`.
    pub cos2: f64,
}

/// Veltkamp split of `a` into two 26-bit halves.
#[inline(always)]
fn split(a: f64) -> (f64, f64) {
    let c = 134_217_729.0 * a; // 2^27 + 1
    let hi = c - (c - a);
    (hi, a - hi)
}

/// Dekker's error-free product: `a b = p + e` exactly (barring overflow).
#[inline(always)]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// `lam1` (unclamped, may be slightly negative from rounding) and the
/// eigenframe rotation of `D = (d11, d12; d12, 1 - d11)`.
#[inline]
pub fn lab_frame(d11: f64, d12: f64) -> Result<(f64, Rotation), ClosureError> {
    if !(d11.is_finite() && d12.is_finite()) {
        return Err(ClosureError::NonFinite { d11, d12 });
    }
    let d22 = 1.0 - d11;
    let dm = d11 - d22;
    let q = dm * dm + 4.0 * d12 * d12;
    let sr = q.sqrt();
    // det D = d11 d22 - d12^2 from error-free products (Dekker; no FMA needed),
    // so lam1 keeps its relative accuracy however small it is
    let (p1, e1) = two_prod(d11, d22);
    let (p2, e2) = two_prod(d12, d12);
    let det = (p1 - p2) + (e1 - e2);
    // lam1 = det / lam2, lam2 = (1 + sr)/2
    let lam1 = 2.0 * det / (1.0 + sr);
    if sr == 0.0 {
        return Ok((
            lam1,
            Rotation {
                cc: 1.0,
                ss: 0.0,
                cs: 0.0,
                cos2: 1.0,
            },
        ));
    }
    // Half angles without cancellation and with one division:
    // with w = sr + |dm|, the smaller of cos^2, sin^2 is 2 d12^2 / (sr w),
    // cos 2theta = dm / sr = dm w / (sr w), cos sin = d12 / sr.
    let w = sr + dm.abs();
    let inv = 1.0 / (sr * w);
    let small = 2.0 * d12 * d12 * inv;
    let (cc, ss) = if dm >= 0.0 {
        (1.0 - small, small)
    } else {
        (small, 1.0 - small)
    };
    let cos2 = dm * w * inv;
    let cs = d12 * w * inv;
    Ok((lam1, Rotation { cc, ss, cs, cos2 }))
}

/// Lab-frame components of the fully symmetric `S` with eigenframe
/// components `a = S'1111`, `bb = S'2222`, `c = S'1122`.
#[inline]
pub fn rotate(a: f64, bb: f64, c: f64, r: &Rotation) -> FourthMoment {
    let m = r.cc * r.ss;
    let c6m = 6.0 * c * m;
    let s1122 = c + m * (a + bb - 6.0 * c);
    let c3 = 3.0 * c * r.cos2;
    FourthMoment {
        s1111: a * r.cc * r.cc + c6m + bb * r.ss * r.ss,
        s1112: r.cs * (a * r.cc - bb * r.ss - c3),
        s1122,
        s1212: s1122,
        s1222: r.cs * (a * r.ss - bb * r.cc + c3),
        s2222: a * r.ss * r.ss + c6m + bb * r.cc * r.cc,
    }
}

/// `D.D - S:D` for a fully symmetric `S` with eigenframe `S'1122 = c`.
#[inline]
fn active_term(d11: f64, d12: f64, c: f64) -> Sym2 {
    let dm = 2.0 * d11 - 1.0;
    Sym2 {
        xx: c * dm,
        xy: 2.0 * c * d12,
        yy: -c * dm,
    }
}

#[inline]
fn assemble(d11: f64, d12: f64, e: &EigenMoment, r: &Rotation) -> Moment {
    Moment {
        d: Sym2::new(d11, d12, 1.0 - d11),
        lam1: e.lam1,
        b: e.b,
        iters: e.iters,
        s: rotate(e.a, e.bb, e.c, r),
        dd_minus_sd: active_term(d11, d12, e.c),
    }
}

/// A fourth-moment closure.
///
/// Implementations are pure functions of their input (same bits in, same
/// bits out), allocation-free, and return a typed error instead of NaN.
pub trait Closure {
    /// Short name, for tables and charts.
    fn name(&self) -> &'static str;

    /// Evaluates at `D = (d11, d12; d12, 1 - d11)`. `b_warm` is the previous
    /// `b` at this point (`f64::NAN` or `0.0` for a cold start); closures
    /// without an iteration ignore it.
    fn eval(&self, d11: f64, d12: f64, b_warm: f64) -> Result<Moment, ClosureError>;

    /// Evaluates at many points: `b` holds the warm starts on entry and the new
    /// `b` on exit. Stops at the first error. Slices must have equal lengths
    /// (the shortest one wins otherwise).
    fn eval_slice(
        &self,
        d11: &[f64],
        d12: &[f64],
        b: &mut [f64],
        out: &mut [Moment],
    ) -> Result<(), ClosureError> {
        for (((&x, &y), bw), o) in d11.iter().zip(d12).zip(b.iter_mut()).zip(out.iter_mut()) {
            *o = self.eval(x, y, *bw)?;
            *bw = o.b;
        }
        Ok(())
    }
}

/// The exact Bingham closure (see [`bingham`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Bingham {
    /// Solver parameters.
    pub params: BinghamParams,
}

impl Bingham {
    /// With explicit parameters.
    pub fn with_params(params: BinghamParams) -> Self {
        Self { params }
    }
}

impl Closure for Bingham {
    fn name(&self) -> &'static str {
        match (self.params.ratio, self.params.solver) {
            (RatioMethod::Table, Solver::Newton) => "bingham",
            (RatioMethod::Table, Solver::Halley) => "bingham-halley",
            (RatioMethod::Table, Solver::Series5) => "bingham-series5",
            (RatioMethod::Bessel, _) => "bingham-bessel",
        }
    }

    #[inline]
    fn eval(&self, d11: f64, d12: f64, b_warm: f64) -> Result<Moment, ClosureError> {
        let (lam1, r) = lab_frame(d11, d12)?;
        let e = bingham::eigen(lam1, b_warm, &self.params)?;
        Ok(assemble(d11, d12, &e, &r))
    }
}

/// The quadratic closure `S_ijkl = D_ij D_kl`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic {
    /// Rounding tolerance for `lam1 < 0` (as [`BinghamParams::lam1_tol`]).
    pub lam1_tol: f64,
}

impl Default for Quadratic {
    fn default() -> Self {
        Self { lam1_tol: 1e-13 }
    }
}

impl Closure for Quadratic {
    fn name(&self) -> &'static str {
        "quadratic"
    }

    #[inline]
    fn eval(&self, d11: f64, d12: f64, _b_warm: f64) -> Result<Moment, ClosureError> {
        let (lam1, _) = lab_frame(d11, d12)?;
        let lam1 = bingham::check_lam1(lam1, self.lam1_tol)?;
        let d22 = 1.0 - d11;
        let dd = d11 * d11 + 2.0 * d12 * d12 + d22 * d22;
        let s = 1.0 - 2.0 * lam1;
        let b = if lam1 > 0.0 {
            s * (2.0 - s * s) / (4.0 * lam1 * (1.0 - lam1))
        } else {
            f64::INFINITY
        };
        Ok(Moment {
            d: Sym2::new(d11, d12, d22),
            lam1,
            b,
            iters: 0,
            s: FourthMoment {
                s1111: d11 * d11,
                s1112: d11 * d12,
                s1122: d11 * d22,
                s1212: d12 * d12,
                s1222: d12 * d22,
                s2222: d22 * d22,
            },
            dd_minus_sd: Sym2 {
                xx: d11 * d11 + d12 * d12 - d11 * dd,
                xy: d12 - d12 * dd,
                yy: d22 * d22 + d12 * d12 - d22 * dd,
            },
        })
    }
}

/// Degree of a [`Fitted`] approximant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FitDegree {
    /// Degree 6 (absolute error <= [`Fitted::ERROR_BOUND_6`]).
    D6,
    /// Degree 12 (absolute error <= [`Fitted::ERROR_BOUND_12`]).
    #[default]
    D12,
}

/// Fitted approximant of the Bingham map: `S'1122 = lam1 lam2 h(lam1)`, `h` a
/// polynomial in `4 lam1 - 1` (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fitted {
    /// Polynomial degree.
    pub degree: FitDegree,
    /// Rounding tolerance for `lam1 < 0`.
    pub lam1_tol: f64,
}

impl Default for Fitted {
    fn default() -> Self {
        Self::new(FitDegree::D12)
    }
}

impl Fitted {
    /// Stated bound on the absolute error of every eigenframe component of the
    /// degree-6 fit against exact Bingham, over `lam1 in [0, 1/2]` (measured
    /// at 50 digits on 1001 points: 3.57e-4; the lab-frame components err by
    /// at most twice this).
    pub const ERROR_BOUND_6: f64 = 4.0e-4;
    /// As [`Self::ERROR_BOUND_6`] for degree 12 (measured 4.47e-5).
    pub const ERROR_BOUND_12: f64 = 5.0e-5;

    /// A fit of the given degree with the default tolerance.
    pub fn new(degree: FitDegree) -> Self {
        Self {
            degree,
            lam1_tol: 1e-13,
        }
    }

    /// The generator's measured max error of this fit's eigenframe components.
    pub fn measured_error(&self) -> f64 {
        match self.degree {
            FitDegree::D6 => FIT_H6_ERR,
            FitDegree::D12 => FIT_H12_ERR,
        }
    }

    /// Eigenframe kernel from `lam1`.
    #[inline]
    pub fn eigen(&self, lam1: f64) -> Result<EigenMoment, ClosureError> {
        let lam1 = bingham::check_lam1(lam1, self.lam1_tol)?;
        let lam2 = 1.0 - lam1;
        let t = 4.0 * lam1 - 1.0;
        let h = match self.degree {
            FitDegree::D6 => estrin(&FIT_H6, t),
            FitDegree::D12 => estrin(&FIT_H12, t),
        };
        let c = lam1 * lam2 * h;
        let s = 1.0 - 2.0 * lam1;
        Ok(EigenMoment {
            lam1,
            b: if c > 0.0 {
                s / (4.0 * c)
            } else {
                f64::INFINITY
            },
            a: lam2 - c,
            bb: lam1 - c,
            c,
            iters: 0,
        })
    }
}

impl Closure for Fitted {
    fn name(&self) -> &'static str {
        match self.degree {
            FitDegree::D6 => "fitted-6",
            FitDegree::D12 => "fitted-12",
        }
    }

    #[inline]
    fn eval(&self, d11: f64, d12: f64, _b_warm: f64) -> Result<Moment, ClosureError> {
        let (lam1, r) = lab_frame(d11, d12)?;
        let e = self.eigen(lam1)?;
        Ok(assemble(d11, d12, &e, &r))
    }
}

/// The closure a run evaluates at its quadrature points
/// (`physics.closure`): one of the closures above, dispatched per point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModelClosure {
    /// The exact Bingham closure.
    Bingham(Bingham),
    /// A polynomial fit of it.
    Fitted(Fitted),
    /// `S = D D`.
    Quadratic(Quadratic),
}

impl ModelClosure {
    /// The closure of `model`, the exact one solved by `solver`.
    pub fn of(model: activenem_schemas::scenario::ClosureModel, solver: Solver) -> Self {
        use activenem_schemas::scenario::ClosureModel as M;
        match model {
            M::Bingham => ModelClosure::Bingham(Bingham::with_params(BinghamParams {
                solver,
                ..BinghamParams::default()
            })),
            M::Fitted12 => ModelClosure::Fitted(Fitted::new(FitDegree::D12)),
            M::Fitted6 => ModelClosure::Fitted(Fitted::new(FitDegree::D6)),
            M::Quadratic => ModelClosure::Quadratic(Quadratic::default()),
        }
    }
}

impl Closure for ModelClosure {
    fn name(&self) -> &'static str {
        match self {
            ModelClosure::Bingham(c) => c.name(),
            ModelClosure::Fitted(c) => c.name(),
            ModelClosure::Quadratic(c) => c.name(),
        }
    }

    #[inline]
    fn eval(&self, d11: f64, d12: f64, b_warm: f64) -> Result<Moment, ClosureError> {
        match self {
            ModelClosure::Bingham(c) => c.eval(d11, d12, b_warm),
            ModelClosure::Fitted(c) => c.eval(d11, d12, b_warm),
            ModelClosure::Quadratic(c) => c.eval(d11, d12, b_warm),
        }
    }
}

/// The closures by name, for the CLI and the bench table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ClosureKind {
    /// [`Bingham`] with the tabulated ratio (the production closure).
    #[default]
    Bingham,
    /// [`Bingham`] with Halley's method on the tabulated ratio.
    BinghamHalley,
    /// [`Bingham`] with the fifth-order series step ([`Solver::Series5`]).
    BinghamSeries5,
    /// [`Bingham`] with Newton on the scaled Bessel series (reference).
    BinghamBessel,
    /// [`Quadratic`].
    Quadratic,
    /// [`Fitted`] of degree 6.
    Fitted6,
    /// [`Fitted`] of degree 12.
    Fitted12,
}

impl ClosureKind {
    /// All kinds.
    pub const ALL: [ClosureKind; 7] = [
        ClosureKind::Bingham,
        ClosureKind::BinghamHalley,
        ClosureKind::BinghamSeries5,
        ClosureKind::BinghamBessel,
        ClosureKind::Quadratic,
        ClosureKind::Fitted6,
        ClosureKind::Fitted12,
    ];

    /// Parses a name as printed by [`Closure::name`].
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl Closure for ClosureKind {
    fn name(&self) -> &'static str {
        match self {
            ClosureKind::Bingham => "bingham",
            ClosureKind::BinghamHalley => "bingham-halley",
            ClosureKind::BinghamSeries5 => "bingham-series5",
            ClosureKind::BinghamBessel => "bingham-bessel",
            ClosureKind::Quadratic => "quadratic",
            ClosureKind::Fitted6 => "fitted-6",
            ClosureKind::Fitted12 => "fitted-12",
        }
    }

    #[inline]
    fn eval(&self, d11: f64, d12: f64, b_warm: f64) -> Result<Moment, ClosureError> {
        match self {
            ClosureKind::Bingham => Bingham::default().eval(d11, d12, b_warm),
            ClosureKind::BinghamHalley => Bingham::with_params(BinghamParams {
                solver: Solver::Halley,
                ..BinghamParams::default()
            })
            .eval(d11, d12, b_warm),
            ClosureKind::BinghamSeries5 => Bingham::with_params(BinghamParams {
                solver: Solver::Series5,
                ..BinghamParams::default()
            })
            .eval(d11, d12, b_warm),
            ClosureKind::BinghamBessel => Bingham::with_params(BinghamParams {
                ratio: RatioMethod::Bessel,
                ..BinghamParams::default()
            })
            .eval(d11, d12, b_warm),
            ClosureKind::Quadratic => Quadratic::default().eval(d11, d12, b_warm),
            ClosureKind::Fitted6 => Fitted::new(FitDegree::D6).eval(d11, d12, b_warm),
            ClosureKind::Fitted12 => Fitted::new(FitDegree::D12).eval(d11, d12, b_warm),
        }
    }
}

/// One evaluation, flattened for printing: `b`, `lam1` and the five lab-frame
/// components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Bingham parameter (see [`Moment::b`]).
    pub b: f64,
    /// Smaller eigenvalue.
    pub lam1: f64,
    /// `S_1111`.
    pub s1111: f64,
    /// `S_1112`.
    pub s1112: f64,
    /// `S_1122`.
    pub s1122: f64,
    /// `S_1222`.
    pub s1222: f64,
    /// `S_2222`.
    pub s2222: f64,
    /// Newton iterations (cold start).
    pub iters: u32,
}

/// Evaluates one `D = (d11, d12; d12, 1 - d11)` with the chosen closure, cold.
pub fn evaluate_one(kind: ClosureKind, d11: f64, d12: f64) -> Result<Evaluation, ClosureError> {
    let m = kind.eval(d11, d12, f64::NAN)?;
    Ok(Evaluation {
        b: m.b,
        lam1: m.lam1,
        s1111: m.s.s1111,
        s1112: m.s.s1112,
        s1122: m.s.s1122,
        s1222: m.s.s1222,
        s2222: m.s.s2222,
        iters: m.iters,
    })
}
