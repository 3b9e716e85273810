//! Defect tracking: director field, winding numbers, defect cores, linking over
//! frames, event classification. Depends on `activenem-schemas`, never on the solver.
