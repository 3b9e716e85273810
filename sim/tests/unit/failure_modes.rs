//! The short names a failed run is charted by (`SimError::mode`): each
//! guard its own, so a stability map says which guard tripped.

use activenem_sim::closure::ClosureError;
use activenem_sim::simulation::SimError;
use activenem_sim::step::StepError;

fn step(error: StepError) -> SimError {
    SimError::Step {
        t: 16.0,
        step: 32,
        error,
    }
}

#[test]
fn each_guard_has_its_own_failure_mode() {
    let at = |error| StepError::Closure {
        error,
        x: 0.1,
        y: 0.2,
        from_object: 0.3,
        from_wall: 0.4,
    };
    let node = |lam1| StepError::Unphysical {
        lam1,
        x: 0.1,
        y: 0.2,
        from_object: 0.3,
        from_wall: 0.4,
    };
    let cases = [
        (node(-2.6e-3), "lam1 guard (node)"),
        (node(f64::NAN), "NaN"),
        (
            at(ClosureError::NegativeLam1 { lam1: -1e-9 }),
            "lam1 guard (quadrature point)",
        ),
        (
            at(ClosureError::NonFinite {
                d11: f64::NAN,
                d12: 0.0,
            }),
            "NaN",
        ),
        (
            StepError::Contact {
                gap: 1e-4,
                min_gap: 2e-4,
                x: 0.99,
                y: 0.0,
            },
            "contact",
        ),
    ];
    for (error, mode) in cases {
        let e = step(error);
        assert_eq!(e.mode(), mode, "{e}");
        assert_eq!(e.t(), Some(16.0));
    }
    let setup = SimError::Setup("no mesh".into());
    assert_eq!((setup.mode(), setup.t()), ("setup", None));
}
