//! The time scheme alone (`activenem_sim::step::sbdf2`), on ODEs with
//! exact solutions: the stepper's scheme, so its order is the runs' order.

use activenem_sim::step::sbdf2::{extrapolated, mass_argument, mass_coefficient, position};

/// `y' = lam y + mu y` with `lam y` implicit and `mu y` explicit, as the D
/// equation treats diffusion and the rest; exact `y0 exp((lam + mu) t)`.
/// Returns the relative error at `t_end` after `n` steps.
fn imex_error(lam: f64, mu: f64, t_end: f64, n: usize) -> f64 {
    let dt = t_end / n as f64;
    let (mut y, mut y_prev) = (1.0f64, 1.0f64);
    let mut has_prev = false;
    for _ in 0..n {
        // (c0 / dt - lam) y^(n+1) = mass_argument + extrapolated(mu y)
        let rhs =
            mass_argument(y, y_prev, dt, has_prev) + extrapolated(mu * y, mu * y_prev, has_prev);
        let next = rhs / (mass_coefficient(has_prev) / dt - lam);
        y_prev = y;
        y = next;
        has_prev = true;
    }
    let exact = ((lam + mu) * t_end).exp();
    (y - exact).abs() / exact
}

/// `x' = cos t` (u explicit, as the object's position), exact `sin t`.
fn position_error(t_end: f64, n: usize) -> f64 {
    let dt = t_end / n as f64;
    let (mut x, mut x_prev, mut u_prev) = (0.0f64, 0.0f64, 1.0f64);
    let mut has_prev = false;
    for i in 0..n {
        let u = (i as f64 * dt).cos();
        let next = position(x, x_prev, u, u_prev, dt, has_prev);
        (x_prev, x, u_prev) = (x, next, u);
        has_prev = true;
    }
    (x - t_end.sin()).abs()
}

/// The observed order from errors at n and 2n steps.
fn order(e1: f64, e2: f64) -> f64 {
    (e1 / e2).log2()
}

#[test]
fn sbdf2_is_second_order_on_a_split_linear_ode() {
    // A stiff implicit part and an explicit growth or decay, as in the D
    // equation (diffusion implicit, activity and flow explicit), to
    // (lam + mu) t_end = -4.5 or -1.3. Orders measured between 200, 400 and
    // 800 steps: 2.015 and 2.007, 2.002 and 2.001.
    for (lam, mu, t_end) in [(-5.0, 0.5, 1.0), (-1.0, -0.3, 1.0), (-20.0, 2.0, 0.25)] {
        let e: Vec<f64> = [200, 400, 800]
            .iter()
            .map(|&n| imex_error(lam, mu, t_end, n))
            .collect();
        for w in e.windows(2) {
            let p = order(w[0], w[1]);
            assert!(
                (p - 2.0).abs() < 0.02,
                "lam {lam} mu {mu}: order {p} ({e:?})"
            );
        }
    }
}

#[test]
fn the_object_position_update_is_second_order() {
    // Orders between 400, 800 and 1600 steps to t = 3: 2.041 and 2.021
    // (the first-order start's share shrinking as dt falls).
    let e: Vec<f64> = [400, 800, 1600]
        .iter()
        .map(|&n| position_error(3.0, n))
        .collect();
    for w in e.windows(2) {
        let p = order(w[0], w[1]);
        assert!((p - 2.0).abs() < 0.05, "order {p} ({e:?})");
    }
}

#[test]
fn the_start_is_imex_euler_and_one_step_of_it_is_first_order_accurate() {
    // One BDF1 step from y0 = 1: y1 = (1/dt + mu) / (1/dt - lam), local
    // error O(dt^2): halving dt divides it by 4.
    let one = |dt: f64| {
        let (lam, mu) = (-2.0, 0.5);
        let y1 = (mass_argument(1.0, f64::NAN, dt, false) + extrapolated(mu, f64::NAN, false))
            / (mass_coefficient(false) / dt - lam);
        (y1 - ((lam + mu) * dt).exp()).abs()
    };
    let p = order(one(0.01), one(0.005));
    assert!((p - 2.0).abs() < 0.05, "local order {p}");
    // the start ignores the level n - 1 it does not have (NaN above)
    assert!(one(0.01).is_finite());
    assert_eq!(mass_coefficient(true), 1.5);
}
