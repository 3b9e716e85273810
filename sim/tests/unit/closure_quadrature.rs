//! Independent quadrature of the Bingham distribution `exp(b cos 2t)`, used
//! by the other closure tests (included with `#[path]`) and checked here
//! against closed forms. Uses no Bessel identities: only sums of positive
//! terms.

#![allow(dead_code)]

/// `[<sin^2>, <sin^4>, <sin^2 cos^2>, <cos^4>]` under `exp(b cos 2t)`.
///
/// `b < 2000`: periodic trapezoid on `[0, pi)` (the integrands are
/// pi-periodic; aliasing error ~ exp(-N^2/(2b)) = e^-262 at worst).
/// `b >= 2000`: `t = atan(u)`, `u = v / sqrt(2b)`, trapezoid in `v` on
/// `[-20, 20]`: the weight becomes `exp(-v^2/(1 + v^2/(2b)))`, Gaussian-like;
/// the omitted tails are below `e^-360`.
pub fn moments(b: f64) -> [f64; 4] {
    moments_with(b, b < 2000.0)
}

/// [`moments`] with the method chosen by the caller.
pub fn moments_with(b: f64, periodic: bool) -> [f64; 4] {
    let mut w = [0.0f64; 5];
    if periodic {
        let n: i32 = 1024;
        // nodes in [-pi/2, pi/2): sin(t) near t = pi would lose digits to the
        // rounding of pi
        for k in -(n / 2)..(n / 2) {
            let t = std::f64::consts::PI * (k as f64) / (n as f64);
            let (s, c) = t.sin_cos();
            let (s2, c2) = (s * s, c * c);
            let wt = (-2.0 * b * s2).exp(); // exp(b (cos 2t - 1))
            w[0] += wt;
            w[1] += wt * s2;
            w[2] += wt * s2 * s2;
            w[3] += wt * s2 * c2;
            w[4] += wt * c2 * c2;
        }
    } else {
        let h = 0.1;
        let m = 200;
        for k in -m..=m {
            let v = h * k as f64;
            let a = v * v / (2.0 * b);
            let s2 = a / (1.0 + a);
            let c2 = 1.0 / (1.0 + a);
            let wt = (-v * v / (1.0 + a)).exp() / (1.0 + a);
            w[0] += wt;
            w[1] += wt * s2;
            w[2] += wt * s2 * s2;
            w[3] += wt * s2 * c2;
            w[4] += wt * c2 * c2;
        }
    }
    [w[1] / w[0], w[2] / w[0], w[3] / w[0], w[4] / w[0]]
}

/// The `b` with `<sin^2>_b = lam1`, by bisection on `log b` (quadrature only).
pub fn b_of_lam1(lam1: f64) -> f64 {
    if lam1 >= 0.5 {
        return 0.0;
    }
    let (mut lo, mut hi) = (-40.0f64, 40.0f64); // ln b
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if moments(mid.exp())[0] > lam1 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).exp()
}

/// Eigenframe `(A, B, C) = (<cos^4>, <sin^4>, <sin^2 cos^2>)` at `lam1`.
pub fn eigen_abc(lam1: f64) -> (f64, f64, f64, f64) {
    let b = b_of_lam1(lam1);
    let m = moments(b);
    (m[3], m[1], m[2], b)
}

/// Full 4-index rotation of the eigenframe tensor (A, B, C) to director angle
/// `theta`: returns `[S1111, S1112, S1122, S1222, S2222]`.
pub fn rotate_full(a: f64, bb: f64, c: f64, theta: f64) -> [f64; 5] {
    let mut s = [[[[0.0f64; 2]; 2]; 2]; 2];
    s[0][0][0][0] = a;
    s[1][1][1][1] = bb;
    for &(i, j, k, l) in &[
        (0, 0, 1, 1),
        (1, 1, 0, 0),
        (0, 1, 0, 1),
        (0, 1, 1, 0),
        (1, 0, 0, 1),
        (1, 0, 1, 0),
    ] {
        s[i][j][k][l] = c;
    }
    let (sn, cs) = theta.sin_cos();
    let r = [[cs, -sn], [sn, cs]];
    let comp = |i: usize, j: usize, k: usize, l: usize| {
        let mut acc = 0.0;
        for p in 0..2 {
            for q in 0..2 {
                for u in 0..2 {
                    for v in 0..2 {
                        acc += r[i][p] * r[j][q] * r[k][u] * r[l][v] * s[p][q][u][v];
                    }
                }
            }
        }
        acc
    };
    [
        comp(0, 0, 0, 0),
        comp(0, 0, 0, 1),
        comp(0, 0, 1, 1),
        comp(0, 1, 1, 1),
        comp(1, 1, 1, 1),
    ]
}

#[test]
fn quadrature_isotropic_and_gaussian_limits() {
    let m = moments(0.0);
    assert!((m[0] - 0.5).abs() < 1e-15);
    assert!((m[1] - 0.375).abs() < 1e-15);
    assert!((m[2] - 0.125).abs() < 1e-15);
    // huge b: <sin^2> -> 1/(4b) + 1/(16 b^2), <sin^4> -> 3/(16 b^2)
    let b = 1e7;
    let m = moments(b);
    assert!((m[0] / (0.25 / b + 1.0 / (16.0 * b * b)) - 1.0).abs() < 1e-12);
    assert!((m[1] / (3.0 / (16.0 * b * b)) - 1.0).abs() < 1e-6);
    // the two quadratures agree where they switch
    let lo = moments_with(2000.0, true);
    let hi = moments_with(2000.0, false);
    for k in 0..4 {
        assert!(
            (lo[k] / hi[k] - 1.0).abs() < 1e-12,
            "{k}: {} vs {}",
            lo[k],
            hi[k]
        );
    }
}
