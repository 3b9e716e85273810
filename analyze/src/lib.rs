//! Analysis of tracked runs: outcome labels, periods, amplitudes, fixed points,
//! parameter studies and plots. Depends on `activenem-schemas`, never on the solver.
