//! Stokes solve: closed forms, manufactured solutions, resistance, free body.

use activenem_sim::geometry::Container;
use activenem_sim::stokes::resistance_matrix;
use std::f64::consts::PI;

#[test]
fn concentric_drag_and_torque() {
    let (a, r) = (1.0f64, 2.0f64);
    let drag = 4.0 * PI / ((r / a).ln() - (r * r - a * a) / (r * r + a * a));
    let torque = 4.0 * PI * a * a * r * r / (r * r - a * a);
    for &(k, nt, nr) in &[(4, 8, 2), (6, 8, 3), (6, 12, 4), (7, 12, 4)] {
        let res =
            resistance_matrix(Container::Circle { r }, a, [0.0, 0.0], k, nt, nr, 1.0).unwrap();
        let m = res.matrix;
        println!(
            "k={k} nt={nt} nr={nr} dofs={} Rxx rel err {:.3e} Ryy {:.3e} Rtt {:.3e} off {:.1e} {:.1e} resid {:.1e}",
            res.n_dofs,
            (m[0][0] - drag).abs() / drag,
            (m[1][1] - drag).abs() / drag,
            (m[2][2] - torque).abs() / torque,
            m[0][1],
            m[0][2],
            res.residual
        );
    }
    let res = resistance_matrix(Container::Circle { r }, a, [0.0, 0.0], 7, 12, 4, 1.0).unwrap();
    let m = res.matrix;
    assert!((m[0][0] - drag).abs() / drag < 1e-10);
    assert!((m[1][1] - drag).abs() / drag < 1e-10);
    assert!((m[2][2] - torque).abs() / torque < 1e-10);
}
