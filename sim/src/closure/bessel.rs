//! Exponentially scaled modified Bessel functions `e^-x I_n(x)` (n = 0, 1, 2)
//! and the ratio `g(b) = 1 - I1(b)/I0(b) = 2 lam1(b)` that the Bingham closure
//! inverts.
//!
//! Two evaluations of `g` live here:
//!
//! * [`g_bessel`]: from the scaled Bessel functions themselves: the power
//!   series (all terms positive, so no cancellation, for `x <= 25`) and, above,
//!   the large-argument series of `g` in `1/b` obtained from the Riccati
//!   equation `r' = 1 - r/b - r^2` of `r = I1/I0` (exact rational coefficients,
//!   see `gen_tables.py`). Relative error up to ~5e-14 (`I0 - I1` cancels
//!   by a factor `~2b` below `b = 25`), and slow (up to ~70 terms).
//! * [`g_table`]: the hot path: 96 pieces of degree-10 polynomials (8 per
//!   octave of `b` over `[2^-5, 2^7)`), Chebyshev interpolants of `g` computed
//!   at 50 digits by `gen_tables.py`; worst relative error `2.0e-16` against
//!   50-digit `g`. One piece is found from the exponent and top mantissa bits
//!   of `b`, so the lookup has no search and no branch.

use super::tables::{G_ASY, TAB, TAB_OCT_HI, TAB_OCT_LO};

/// Above this argument the asymptotic series are used (their smallest term is
/// about `e^{-2x}`, far below rounding there).
const X_ASY: f64 = 25.0;

/// Smallest `b` covered by [`g_table`].
pub const TABLE_B_MIN: f64 = 0.03125;
/// Largest `b` covered by [`g_table`] (just below `2^7`).
pub const TABLE_B_MAX: f64 = 127.999_999_999_999_98;

/// Power series of `I_n(x)` for `n = 0, 1, 2` (all terms positive), unscaled.
fn series(x: f64) -> [f64; 3] {
    let y = 0.25 * x * x;
    // term_n(k) = (x/2)^n y^k / (k! (k+n)!)
    let half = 0.5 * x;
    let mut t0 = 1.0;
    let mut t1 = half;
    let mut t2 = 0.5 * half * half;
    let (mut s0, mut s1, mut s2) = (t0, t1, t2);
    let mut k = 1.0_f64;
    while k < 200.0 {
        t0 *= y / (k * k);
        t1 *= y / (k * (k + 1.0));
        t2 *= y / (k * (k + 2.0));
        s0 += t0;
        s1 += t1;
        s2 += t2;
        if t0 < 1e-18 * s0 && t2 < 1e-18 * s2 {
            break;
        }
        k += 1.0;
    }
    [s0, s1, s2]
}

/// Hankel's large-argument series of `e^-x I_nu(x) sqrt(2 pi x)`.
fn hankel(nu: f64, x: f64) -> f64 {
    let mu = 4.0 * nu * nu;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1.0_f64;
    while k < 60.0 {
        let odd = 2.0 * k - 1.0;
        let next = -term * (mu - odd * odd) / (k * 8.0 * x);
        if next.abs() > term.abs() {
            break;
        }
        term = next;
        sum += term;
        if term.abs() < 1e-18 * sum.abs() {
            break;
        }
        k += 1.0;
    }
    sum
}

/// Scaled Bessel functions `[e^-x I0(x), e^-x I1(x), e^-x I2(x)]` for `x >= 0`.
///
/// Relative accuracy of a few ulps. Negative or non-finite `x` gives
/// non-finite output; callers validate first.
pub fn i012e(x: f64) -> [f64; 3] {
    if x <= X_ASY {
        let e = (-x).exp();
        let s = series(x);
        [s[0] * e, s[1] * e, s[2] * e]
    } else {
        let f = 1.0 / (2.0 * std::f64::consts::PI * x).sqrt();
        [f * hankel(0.0, x), f * hankel(1.0, x), f * hankel(2.0, x)]
    }
}

/// `e^-x I0(x)` for `x >= 0`.
pub fn i0e(x: f64) -> f64 {
    i012e(x)[0]
}

/// `e^-x I1(x)` for `x >= 0`.
pub fn i1e(x: f64) -> f64 {
    i012e(x)[1]
}

/// `e^-x I2(x)` for `x >= 0`.
pub fn i2e(x: f64) -> f64 {
    i012e(x)[2]
}

/// Estrin evaluation of `sum c[k] x^k` for a fixed-size coefficient array:
/// pairs `c[2i] + c[2i+1] x`, then pairs of those with `x^2`, and so on. The
/// same value as Horner to rounding, with a dependency chain of
/// `~log2(N)` multiply-adds instead of `N` (the target has no FMA). Fully
/// unrolled by the compiler for constant `N`.
#[inline(always)]
pub(crate) fn estrin<const N: usize>(c: &[f64; N], x: f64) -> f64 {
    let mut buf = *c;
    let mut n = N;
    let mut xp = x;
    while n > 1 {
        let half = n / 2;
        for i in 0..half {
            buf[i] = buf[2 * i] + buf[2 * i + 1] * xp;
        }
        if n % 2 == 1 {
            buf[half] = buf[n - 1];
            n = half + 1;
        } else {
            n = half;
        }
        xp *= xp;
    }
    buf[0]
}

/// Horner evaluation of `sum c[k] x^k`.
#[inline(always)]
pub(crate) fn horner(c: &[f64], x: f64) -> f64 {
    let mut acc = 0.0_f64;
    for &v in c.iter().rev() {
        acc = acc * x + v;
    }
    acc
}

/// `g(b) = 1 - I1(b)/I0(b)` and `dg/db`, from the scaled Bessel functions
/// (`b <= 25`) or the large-`b` series of `g` in `1/b` (`b > 25`).
///
/// Valid for every `b > 0`; `g = 2 lam1`. The derivative comes from the Riccati
/// equation `dg/db = -(1 - r/b - r^2)`, `r = 1 - g`, written as
/// `-(g (2 - g) - r/b)`.
pub fn g_bessel(b: f64) -> (f64, f64) {
    let g = if b <= X_ASY {
        let i = i012e(b);
        // 1 - I1/I0 = (I0 - I1)/I0; I0 - I1 loses at most ~b ulps here.
        (i[0] - i[1]) / i[0]
    } else {
        let x = 1.0 / b;
        x * horner(&G_ASY, x)
    };
    let r = 1.0 - g;
    (g, -(g * (2.0 - g) - r / b))
}

/// `g(b) = 1 - I1(b)/I0(b)` and `dg/db` from the piecewise-polynomial table.
///
/// `b` must lie in `[TABLE_B_MIN, TABLE_B_MAX]` (callers clamp); outside, the
/// nearest piece is extrapolated (never out of bounds). Worst relative error
/// of `g` is `2.0e-16`. The polynomial is evaluated by Estrin's scheme (short
/// dependency chains: the target has no FMA), and `dg/db` comes from the
/// Riccati equation, `-(g (2 - g) - (1 - g)/b)`, whose `1/b` is computed
/// while the polynomial is (relative error about `b` ulps, harmless in Newton).
#[inline(always)]
pub fn g_table(b: f64) -> (f64, f64) {
    let inv_b = 1.0 / b;
    let g = g_table_value(b);
    (g, -(g * (2.0 - g) - (1.0 - g) * inv_b))
}

/// `g(b)` alone from the table (see [`g_table`]).
#[inline(always)]
pub fn g_table_value(b: f64) -> f64 {
    let bits = b.to_bits();
    let expo = ((bits >> 52) & 0x7ff) as i32 - 1023;
    let oct = (expo.clamp(TAB_OCT_LO, TAB_OCT_HI - 1) - TAB_OCT_LO) as usize;
    let sub = ((bits >> 49) & 7) as usize;
    let row = &TAB[(oct * 8 + sub).min(TAB.len() - 1)];
    let t = (b - row[0]) * row[1];
    let c = &row[2..13];
    let t2 = t * t;
    let t4 = t2 * t2;
    let t8 = t4 * t4;
    let p01 = c[0] + c[1] * t;
    let p23 = c[2] + c[3] * t;
    let p45 = c[4] + c[5] * t;
    let p67 = c[6] + c[7] * t;
    let p89 = c[8] + c[9] * t;
    let p0_3 = p01 + p23 * t2;
    let p4_7 = p45 + p67 * t2;
    let p8_10 = p89 + c[10] * t2;
    (p0_3 + p4_7 * t4) + p8_10 * t8
}
