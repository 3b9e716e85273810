//! Checkpoints by component: each stateful part of the stepper writes and
//! reads its own named arrays ([`Part`]), next to each other, so a new
//! field is one edit in one place; [`Checkpointed`] is what a whole solver
//! offers the [`crate::simulation::Simulation`]. The format is the
//! recording's `Checkpoint` message: named `arrays` (fields) and `scalars`
//! (short vectors). A resumed run restores every part and is bit for bit
//! the uninterrupted one (test
//! `restart_from_a_checkpoint_is_bit_for_bit` and the CLI's resume tests).

use super::{DPreconditioner, PreconditionerSource, State, StokesMemory};
use activenem_schemas::proto;

/// A checkpoint being written.
pub struct Writer<'a> {
    c: &'a mut proto::Checkpoint,
}

impl<'a> Writer<'a> {
    /// Writes into `c` (its `arrays` and `scalars`).
    pub fn new(c: &'a mut proto::Checkpoint) -> Self {
        Self { c }
    }

    /// A field (a long array).
    pub fn array(&mut self, name: &str, values: &[f64]) {
        self.c.arrays.push(proto::NamedArray {
            name: name.into(),
            values: values.to_vec(),
        });
    }

    /// A short vector or a number.
    pub fn scalars(&mut self, name: &str, values: &[f64]) {
        self.c.scalars.push(proto::NamedArray {
            name: name.into(),
            values: values.to_vec(),
        });
    }
}

/// A checkpoint being read; every error names the entry.
pub struct Reader<'a> {
    c: &'a proto::Checkpoint,
}

fn find<'a>(list: &'a [proto::NamedArray], name: &str) -> Option<&'a [f64]> {
    list.iter().find(|a| a.name == name).map(|a| &a.values[..])
}

impl<'a> Reader<'a> {
    /// Reads `c`.
    pub fn new(c: &'a proto::Checkpoint) -> Self {
        Self { c }
    }

    /// Whether the field `name` is present.
    pub fn has_array(&self, name: &str) -> bool {
        find(&self.c.arrays, name).is_some()
    }

    /// The field `name`.
    pub fn array(&self, name: &str) -> Result<Vec<f64>, String> {
        self.optional_array(name)
            .ok_or_else(|| format!("no array `{name}`"))
    }

    /// The field `name`, if present.
    pub fn optional_array(&self, name: &str) -> Option<Vec<f64>> {
        find(&self.c.arrays, name).map(<[f64]>::to_vec)
    }

    /// The short vector `name` with exactly `N` entries, if present.
    pub fn optional_scalars<const N: usize>(&self, name: &str) -> Result<Option<[f64; N]>, String> {
        match find(&self.c.scalars, name) {
            None => Ok(None),
            Some(v) => v
                .try_into()
                .map(Some)
                .map_err(|_| format!("`{name}` has {} values, expected {N}", v.len())),
        }
    }

    /// The short vector `name` with exactly `N` entries.
    pub fn scalars<const N: usize>(&self, name: &str) -> Result<[f64; N], String> {
        self.optional_scalars(name)?
            .ok_or_else(|| format!("no scalar `{name}`"))
    }
}

/// A part of the solver's state that writes and reads its own entries.
pub trait Part: Sized {
    /// Writes the part.
    fn save(&self, w: &mut Writer<'_>);
    /// Reads the part (`None` when the checkpoint holds none: the part is
    /// optional solver memory, absent before it first exists).
    fn read(r: &Reader<'_>) -> Result<Option<Self>, String>;
}

/// A solver that saves and restores its whole state through its parts.
pub trait Checkpointed {
    /// Writes every part of the current state into `c`.
    fn save(&self, c: &mut proto::Checkpoint);
    /// Restores every part from `c` (after checking they fit).
    fn restore(&mut self, c: &proto::Checkpoint) -> Result<(), String>;
}

impl Part for State {
    fn save(&self, w: &mut Writer<'_>) {
        w.array("d", &self.d);
        w.array("d_prev", &self.d_prev);
        w.array("b_prev", &self.b_prev);
        w.array("b_warm", &self.b_warm);
        w.scalars("x_o", &self.x_o);
        w.scalars("x_o_prev", &self.x_o_prev);
        w.scalars("u_prev", &self.u_prev);
        w.scalars("has_prev", &[if self.has_prev { 1.0 } else { 0.0 }]);
    }

    fn read(r: &Reader<'_>) -> Result<Option<Self>, String> {
        Ok(Some(State {
            t: r.c.t,
            step: r.c.step,
            x_o: r.scalars("x_o")?,
            x_o_prev: r.scalars("x_o_prev")?,
            u_prev: r.scalars("u_prev")?,
            d: r.array("d")?,
            d_prev: r.array("d_prev")?,
            b_prev: r.array("b_prev")?,
            b_warm: r.array("b_warm")?,
            has_prev: r.scalars::<1>("has_prev")?[0] == 1.0,
        }))
    }
}

impl Part for StokesMemory {
    fn save(&self, w: &mut Writer<'_>) {
        w.array("stokes_solution", &self.solution);
        if let Some(p) = &self.previous {
            w.array("stokes_previous_solution", p);
        }
        if let Some(o) = &self.older {
            w.array("stokes_older_solution", o);
        }
        w.scalars("stokes_residual", &[self.residual]);
        w.scalars("stokes_iterations", &[self.iterations as f64]);
        if let Some((src, age)) = &self.preconditioner {
            w.array("stokes_pre_s", &src.s);
            w.scalars("stokes_pre_x_o", &src.x_o);
            w.scalars("stokes_pre_beta", &[src.beta]);
            w.scalars("stokes_pre_age", &[*age as f64]);
        }
    }

    fn read(r: &Reader<'_>) -> Result<Option<Self>, String> {
        let Some(solution) = r.optional_array("stokes_solution") else {
            return Ok(None);
        };
        let preconditioner = match r.optional_array("stokes_pre_s") {
            Some(s) => Some((
                PreconditionerSource {
                    s,
                    x_o: r.scalars("stokes_pre_x_o")?,
                    beta: r.scalars::<1>("stokes_pre_beta")?[0],
                },
                r.scalars::<1>("stokes_pre_age")?[0] as u64,
            )),
            None => None,
        };
        Ok(Some(StokesMemory {
            solution,
            previous: r.optional_array("stokes_previous_solution"),
            older: r.optional_array("stokes_older_solution"),
            residual: r.scalars::<1>("stokes_residual")?[0],
            iterations: r.scalars::<1>("stokes_iterations")?[0] as usize,
            preconditioner,
        }))
    }
}

impl Part for DPreconditioner {
    fn save(&self, w: &mut Writer<'_>) {
        w.scalars(
            "d_pre",
            &[self.x_o[0], self.x_o[1], self.c, self.d, self.age as f64],
        );
    }

    fn read(r: &Reader<'_>) -> Result<Option<Self>, String> {
        Ok(r.optional_scalars::<5>("d_pre")?
            .map(|[x, y, c, d, age]| DPreconditioner {
                x_o: [x, y],
                c,
                d,
                age: age as u64,
            }))
    }
}

impl Checkpointed for super::Stepper {
    fn save(&self, c: &mut proto::Checkpoint) {
        let mut w = Writer::new(c);
        self.state.save(&mut w);
        if let Some(m) = self.stokes_memory() {
            m.save(&mut w);
        }
        if let Some(d) = self.d_older() {
            w.array("d_older", d);
        }
        if let Some(b) = self.b_older() {
            w.array("b_older", b);
        }
        if let Some(p) = self.d_preconditioner() {
            p.save(&mut w);
        }
    }

    fn restore(&mut self, c: &proto::Checkpoint) -> Result<(), String> {
        let r = Reader::new(c);
        let state = State::read(&r)?.ok_or("no state")?;
        self.set_state(state).map_err(|e| e.to_string())?;
        // The optional memory: without it the resumed run factors (or
        // starts its extrapolations) afresh at its first step.
        if let Some(m) = StokesMemory::read(&r)? {
            self.restore_stokes_memory(m).map_err(|e| e.to_string())?;
        }
        if let Some(v) = r.optional_array("b_older") {
            self.restore_b_older(&v).map_err(|e| e.to_string())?;
        }
        if let Some(v) = r.optional_array("d_older") {
            self.restore_d_older(&v).map_err(|e| e.to_string())?;
        }
        if let Some(p) = DPreconditioner::read(&r)? {
            self.restore_d_preconditioner(p)
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}
