//! Containers against closed forms.

use activenem_sim::geometry::{Container, norm};
use std::f64::consts::PI;

fn dir(phi: f64) -> [f64; 2] {
    [phi.cos(), phi.sin()]
}

#[test]
fn circle_ray_normal_curvature() {
    let c = Container::Circle { r: 2.0 };
    let p = [0.7, -0.3];
    for i in 0..64 {
        let e = dir(2.0 * PI * i as f64 / 64.0 + 0.1);
        let h = c.ray(p, e);
        assert!((norm(h.point) - 2.0).abs() < 1e-14);
        assert!(h.t > 0.0);
        let n = h.normal;
        assert!((n[0] - h.point[0] / 2.0).abs() < 1e-14 && (n[1] - h.point[1] / 2.0).abs() < 1e-14);
        assert!((c.curvature(h.point) - 0.5).abs() < 1e-15);
    }
    // from the centre the distance is R
    assert!((c.ray_distance([0.0, 0.0], dir(1.234)) - 2.0).abs() < 1e-15);
    assert!((c.signed_distance([0.5, 0.0]) - 1.5).abs() < 1e-15);
    assert!(c.contains([1.9, 0.0]) && !c.contains([2.1, 0.0]));
    assert!((c.gap([0.855, 0.0], 1.0) - 0.145).abs() < 1e-14);
}

#[test]
fn ellipse_closed_forms() {
    let (a, b) = (2.2, 1.8);
    let c = Container::Ellipse { a, b };
    for i in 0..50 {
        let phi = 2.0 * PI * i as f64 / 50.0;
        let t = c.ray_distance([0.0, 0.0], dir(phi));
        let exact = a * b / ((b * phi.cos()).powi(2) + (a * phi.sin()).powi(2)).sqrt();
        assert!((t - exact).abs() < 1e-13, "{t} {exact}");
        // parametric point: normal and curvature
        let th = phi;
        let x = [a * th.cos(), b * th.sin()];
        let n = c.normal(x);
        let tang = [-a * th.sin(), b * th.cos()];
        assert!((n[0] * tang[0] + n[1] * tang[1]).abs() < 1e-14);
        assert!((norm(n) - 1.0).abs() < 1e-14 && n[0] * x[0] + n[1] * x[1] > 0.0);
        let kappa = a * b / ((a * th.sin()).powi(2) + (b * th.cos()).powi(2)).powf(1.5);
        assert!((c.curvature(x) - kappa).abs() < 1e-13);
    }
    // off-centre ray lands on the ellipse
    let p = [0.9, 0.4];
    for i in 0..37 {
        let h = c.ray(p, dir(0.3 + i as f64));
        let v = (h.point[0] / a).powi(2) + (h.point[1] / b).powi(2);
        assert!((v - 1.0).abs() < 1e-14);
    }
    // signed distance: on the axes it is closed form
    assert!((c.signed_distance([1.0, 0.0]) - 1.2).abs() < 1e-12);
    assert!((c.signed_distance([0.0, 0.5]) - 1.3).abs() < 1e-12);
    // generic point: distance equals distance to the closest sampled point
    let q = [1.1, 0.7];
    let mut dmin = f64::INFINITY;
    for i in 0..200000 {
        let th = 2.0 * PI * i as f64 / 200000.0;
        dmin = dmin.min(norm([a * th.cos() - q[0], b * th.sin() - q[1]]));
    }
    assert!((c.signed_distance(q) - dmin).abs() < 1e-9);
    assert!(!c.contains([2.3, 0.0]) && c.signed_distance([2.3, 0.0]) < 0.0);
}

#[test]
fn rounded_square_closed_forms() {
    let (h, r) = (1.9, 0.3);
    let c = Container::RoundedSquare { h, c: r };
    // flat sides from the centre
    for i in 0..20 {
        let phi = -0.6 + 1.2 * i as f64 / 19.0; // |tan| < 0.685 < (h-c)/h
        let t = c.ray_distance([0.0, 0.0], dir(phi));
        assert!((t - h / phi.cos()).abs() < 1e-13);
        let hit = c.ray([0.0, 0.0], dir(phi));
        assert_eq!(hit.normal, [1.0, 0.0]);
        assert_eq!(c.curvature(hit.point), 0.0);
    }
    // diagonal: corner arc
    let t = c.ray_distance([0.0, 0.0], dir(PI / 4.0));
    let exact = (h - r) * 2f64.sqrt() + r;
    assert!((t - exact).abs() < 1e-13);
    let hit = c.ray([0.0, 0.0], dir(PI / 4.0));
    assert!((hit.normal[0] - 0.5f64.sqrt()).abs() < 1e-14);
    assert!((c.curvature(hit.point) - 1.0 / r).abs() < 1e-14);
    // any ray from an interior point ends on the boundary: signed distance 0
    let p = [1.2, -0.8];
    for i in 0..200 {
        let hit = c.ray(p, dir(2.0 * PI * i as f64 / 200.0));
        assert!(c.signed_distance(hit.point).abs() < 1e-13);
    }
    assert!((c.signed_distance([1.0, 0.0]) - 0.9).abs() < 1e-14);
    assert!((c.signed_distance([1.6, 1.6]) - (r - norm([0.0, 0.0]))).abs() < 1e-14);
}

#[test]
fn ray_derivatives_match_finite_differences() {
    let cs = [
        Container::PAPER_CIRCLE,
        Container::PAPER_ELLIPSE,
        Container::PAPER_SQUARE,
    ];
    let h = 1e-6;
    for c in cs {
        for (p, phi) in [
            ([0.3, 0.2], 0.4),
            ([-0.5, 0.6], 2.5),
            ([0.6, -0.6], -0.75),
            ([0.1, 0.0], 0.0),
        ] {
            let e = dir(phi);
            let hit = c.ray(p, e);
            for d in 0..2 {
                let mut pp = p;
                let mut pm = p;
                pp[d] += h;
                pm[d] -= h;
                let fd = (c.ray_distance(pp, e) - c.ray_distance(pm, e)) / (2.0 * h);
                assert!(
                    (fd - hit.dt_dp[d]).abs() < 1e-7,
                    "{c:?} {fd} {}",
                    hit.dt_dp[d]
                );
            }
            let fd =
                (c.ray_distance(p, dir(phi + h)) - c.ray_distance(p, dir(phi - h))) / (2.0 * h);
            assert!(
                (fd - hit.dt_dphi).abs() < 1e-7,
                "{c:?} {fd} {}",
                hit.dt_dphi
            );
        }
    }
}
