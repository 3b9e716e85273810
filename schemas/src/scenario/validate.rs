//! Range checks of every scenario value, and the container shape they need
//! (to tell whether the object starts strictly inside the container).

use super::{ContainerKind, Dof, Field, Geometry, Ramp, Scenario, ScenarioError};
use activenem_ground::geometry::{Container, GeometryError};
use activenem_ground::ogrid::Resolution;

/// The most time steps one run may take.
const MAX_STEPS: f64 = 1e8;

/// Allowed ranges, as (lower, upper, lower inclusive, upper inclusive).
struct Range {
    lo: f64,
    hi: f64,
    lo_incl: bool,
    hi_incl: bool,
}

impl Range {
    const fn closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_incl: true,
            hi_incl: true,
        }
    }
    const fn positive(hi: f64) -> Self {
        Self {
            lo: 0.0,
            hi,
            lo_incl: false,
            hi_incl: true,
        }
    }
    fn contains(&self, v: f64) -> bool {
        let above = if self.lo_incl {
            v >= self.lo
        } else {
            v > self.lo
        };
        let below = if self.hi_incl {
            v <= self.hi
        } else {
            v < self.hi
        };
        v.is_finite() && above && below
    }
    fn describe(&self) -> String {
        format!(
            "{}{}, {}{}",
            if self.lo_incl { "[" } else { "(" },
            self.lo,
            self.hi,
            if self.hi_incl { "]" } else { ")" }
        )
    }
}

const ALPHA: Range = Range::closed(-100.0, 100.0);
const BETA: Range = Range::closed(0.0, 10.0);
const ZETA: Range = Range::closed(0.0, 100.0);
const DIFFUSIVITY: Range = Range::positive(10.0);
const LENGTH: Range = Range::positive(1e3);
const SPEED: Range = Range::closed(-10.0, 10.0);

fn check(key: &str, v: f64, range: &Range) -> Result<(), ScenarioError> {
    if range.contains(v) {
        Ok(())
    } else {
        Err(out_of_range(
            key,
            v,
            "outside the allowed range",
            &range.describe(),
        ))
    }
}

fn out_of_range(key: &str, v: impl ToString, reason: &str, allowed: &str) -> ScenarioError {
    ScenarioError::OutOfRange {
        key: key.to_string(),
        value: v.to_string(),
        reason: reason.to_string(),
        allowed: allowed.to_string(),
    }
}

fn missing(key: &str, container: &str) -> ScenarioError {
    ScenarioError::OutOfRange {
        key: key.to_string(),
        value: "(missing)".into(),
        reason: format!("required for container = \"{container}\""),
        allowed: "a positive number".into(),
    }
}

fn not_for(key: &str, container: &str) -> ScenarioError {
    ScenarioError::OutOfRange {
        key: key.to_string(),
        value: "(given)".into(),
        reason: format!("has no meaning for container = \"{container}\""),
        allowed: "omit it".into(),
    }
}

/// The container a geometry section describes, checking that exactly the
/// keys of its kind are given and in range (the sizes by
/// [`Container::check`], the one definition of a valid container).
pub fn container_of(g: &Geometry) -> Result<Container, ScenarioError> {
    let name = match g.container {
        ContainerKind::Circle => "circle",
        ContainerKind::Ellipse => "ellipse",
        ContainerKind::RoundedSquare => "rounded_square",
    };
    let given = [
        ("geometry.radius", g.radius.is_some()),
        ("geometry.semi_axes", g.semi_axes.is_some()),
        ("geometry.half_side", g.half_side.is_some()),
        ("geometry.corner_radius", g.corner_radius.is_some()),
    ];
    let needs: &[&str] = match g.container {
        ContainerKind::Circle => &["geometry.radius"],
        ContainerKind::Ellipse => &["geometry.semi_axes"],
        ContainerKind::RoundedSquare => &["geometry.half_side", "geometry.corner_radius"],
    };
    for (key, is_given) in given {
        match (needs.contains(&key), is_given) {
            (true, false) => return Err(missing(key, name)),
            (false, true) => return Err(not_for(key, name)),
            _ => {}
        }
    }
    let container = match g.container {
        ContainerKind::Circle => {
            let r = g.radius.unwrap_or_default();
            check("geometry.radius", r, &LENGTH)?;
            Container::Circle { r }
        }
        ContainerKind::Ellipse => {
            let [a, b] = g.semi_axes.unwrap_or_default();
            check("geometry.semi_axes[0]", a, &LENGTH)?;
            check("geometry.semi_axes[1]", b, &LENGTH)?;
            Container::Ellipse { a, b }
        }
        ContainerKind::RoundedSquare => {
            let h = g.half_side.unwrap_or_default();
            let c = g.corner_radius.unwrap_or_default();
            check("geometry.half_side", h, &LENGTH)?;
            Container::RoundedSquare { h, c }
        }
    };
    container.check().map_err(|e| {
        let key = match g.container {
            ContainerKind::Circle => "geometry.radius",
            ContainerKind::Ellipse => "geometry.semi_axes",
            ContainerKind::RoundedSquare => "geometry.corner_radius",
        };
        match e {
            GeometryError::OutOfRange { value, allowed, .. } => {
                out_of_range(key, value, "outside the allowed range", &allowed)
            }
            other => out_of_range(key, "?", &other.to_string(), "a valid container"),
        }
    })?;
    Ok(container)
}

fn check_ramp(key: &str, from: f64, ramp: &Ramp, range: &Range) -> Result<(), ScenarioError> {
    check(&format!("{key}.to"), ramp.to, range).map_err(|_| {
        out_of_range(
            &format!("{key}.to"),
            ramp.to,
            &format!("the ramp from {from} leaves the parameter's allowed range"),
            &range.describe(),
        )
    })?;
    check(
        &format!("{key}.t_start"),
        ramp.t_start,
        &Range::closed(0.0, 1e9),
    )?;
    if ramp.t_end <= ramp.t_start || !ramp.t_end.is_finite() {
        return Err(out_of_range(
            &format!("{key}.t_end"),
            ramp.t_end,
            "the ramp must end after it starts",
            &format!("({}, 1e9]", ramp.t_start),
        ));
    }
    Ok(())
}

impl Scenario {
    /// Checks every value against its allowed range; the first failure is
    /// returned, naming its key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let g = &self.geometry;
        let shape = container_of(g)?;
        check("geometry.object_radius", g.object_radius, &LENGTH)?;
        let gap = shape.gap(g.object_centre, g.object_radius);
        if gap <= 0.0 {
            return Err(out_of_range(
                "geometry.object_centre",
                format!("[{}, {}]", g.object_centre[0], g.object_centre[1]),
                &format!(
                    "the object (radius {}) is not strictly inside the container {} (gap {gap:.4})",
                    g.object_radius,
                    shape.describe()
                ),
                "centres whose object disc lies strictly inside the container",
            ));
        }

        let p = &self.physics;
        check("physics.alpha", p.alpha, &ALPHA)?;
        check("physics.beta", p.beta, &BETA)?;
        check("physics.zeta", p.zeta, &ZETA)?;
        check("physics.d_t", p.d_t, &DIFFUSIVITY)?;
        check("physics.d_r", p.d_r, &DIFFUSIVITY)?;
        if let Some(r) = &p.ramp.alpha {
            check_ramp("physics.ramp.alpha", p.alpha, r, &ALPHA)?;
        }
        if let Some(r) = &p.ramp.zeta {
            check_ramp("physics.ramp.zeta", p.zeta, r, &ZETA)?;
        }
        if let Some(r) = &p.ramp.d_t {
            check_ramp("physics.ramp.d_t", p.d_t, r, &DIFFUSIVITY)?;
        }

        let o = &self.object;
        for (key, dof) in [
            ("object.u_x", o.u_x),
            ("object.u_y", o.u_y),
            ("object.omega", o.omega),
        ] {
            if let Dof::Prescribed(v) = dof {
                check(key, v, &SPEED)?;
                if o.fixed && v != 0.0 {
                    return Err(out_of_range(
                        key,
                        v,
                        "contradicts object.fixed = true",
                        "\"free\", 0, or object.fixed = false",
                    ));
                }
            }
        }

        let i = &self.initial;
        check("initial.lam1", i.lam1, &Range::closed(0.0, 0.5))?;
        check("initial.angle", i.angle, &Range::closed(-1e3, 1e3))?;
        check("initial.noise", i.noise, &Range::closed(0.0, 1.0))?;
        if let Some(at) = i.at {
            if i.from.is_empty() {
                return Err(out_of_range(
                    "initial.at",
                    at,
                    "is the time of a frame of initial.from, which is not given",
                    "omit it, or give initial.from",
                ));
            }
            check("initial.at", at, &Range::closed(0.0, 1e12))?;
        }

        let d = &self.discretisation;
        let int_check = |key: &str, v: u32, lo: u32, hi: u32| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(out_of_range(
                    key,
                    v,
                    "outside the allowed range",
                    &format!("{lo}..={hi}"),
                ))
            }
        };
        Resolution::new(d.k as usize, d.n_theta as usize, d.n_r as usize)
            .validate()
            .map_err(|e| {
                out_of_range(
                    &format!("discretisation.{}", e.name),
                    e.value,
                    "outside the allowed range",
                    &format!("{}..={}", e.allowed.start(), e.allowed.end()),
                )
            })?;
        check(
            "discretisation.grading",
            d.grading,
            &Range::closed(1.0, 100.0),
        )?;
        check(
            "discretisation.ray_clustering",
            d.ray_clustering,
            &Range::closed(0.0, 0.9),
        )?;
        if d.ray_clustering > 0.0 && matches!(shape, Container::RoundedSquare { .. }) {
            return Err(out_of_range(
                "discretisation.ray_clustering",
                d.ray_clustering,
                "has no meaning for the rounded square, whose rays follow its side-arc junctions",
                "0 for container = \"rounded_square\"",
            ));
        }
        check(
            "discretisation.contact_clustering",
            d.contact_clustering,
            &Range::closed(0.0, 0.8),
        )?;
        if d.contact_clustering > 0.0 && !matches!(shape, Container::Circle { .. }) {
            return Err(out_of_range(
                "discretisation.contact_clustering",
                d.contact_clustering,
                "is defined for the circle only (its contact point lies along the object's offset)",
                "0 for this container",
            ));
        }
        check("discretisation.dt", d.dt, &Range::positive(10.0))?;
        let sv = &d.solver;
        let tol = Range::closed(1e-14, 1e-3);
        check("discretisation.solver.stokes_tol", sv.stokes_tol, &tol)?;
        check("discretisation.solver.d_tol", sv.d_tol, &tol)?;
        check(
            "discretisation.solver.node_dip_limit",
            sv.node_dip_limit,
            &Range::closed(0.0, 0.05),
        )?;
        int_check(
            "discretisation.solver.stokes_max_age",
            sv.stokes_max_age,
            1,
            1_000_000,
        )?;
        int_check(
            "discretisation.solver.d_max_age",
            sv.d_max_age,
            1,
            1_000_000,
        )?;
        int_check(
            "discretisation.solver.stokes_max_iterations",
            sv.stokes_max_iterations,
            1,
            1000,
        )?;
        int_check(
            "discretisation.solver.d_max_iterations",
            sv.d_max_iterations,
            1,
            1000,
        )?;

        let r = &self.run;
        check("run.t_end", r.t_end, &Range::positive(1e9))?;
        check(
            "run.output_interval",
            r.output_interval,
            &Range::positive(1e9),
        )?;
        check(
            "run.checkpoint_interval",
            r.checkpoint_interval,
            &Range::positive(1e9),
        )?;
        int_check("run.object_every", r.object_every, 1, 1_000_000)?;
        check(
            "run.stop.settle_speed",
            r.stop.settle_speed,
            &Range::closed(0.0, 10.0),
        )?;
        check(
            "run.stop.settle_window",
            r.stop.settle_window,
            &Range::positive(1e9),
        )?;
        check(
            "run.stop.wall_time",
            r.stop.wall_time,
            &Range::closed(0.0, 1e9),
        )?;
        check("run.stop.min_gap", r.stop.min_gap, &Range::positive(1.0))?;
        // sim stops at step 0 on a start closer to the wall than min_gap:
        // say so here
        if gap < r.stop.min_gap {
            return Err(out_of_range(
                "geometry.object_centre",
                format!("[{}, {}]", g.object_centre[0], g.object_centre[1]),
                &format!(
                    "the gap to the wall ({gap:.3e}) is below run.stop.min_gap = {}, so the run would stop at its first step",
                    r.stop.min_gap
                ),
                "centres with a gap of at least run.stop.min_gap (or a smaller run.stop.min_gap)",
            ));
        }
        // Times the run counts in steps: whole numbers of steps (a rounded
        // one would end or write at another time than the one asked for),
        // and a bounded number of them.
        for (key, v) in [
            ("run.t_end", r.t_end),
            ("run.output_interval", r.output_interval),
            ("run.checkpoint_interval", r.checkpoint_interval),
        ] {
            let n = v / d.dt;
            if (n - n.round()).abs() > 1e-9 * n.max(1.0) || n.round() < 1.0 {
                return Err(out_of_range(
                    key,
                    v,
                    &format!(
                        "is {n} steps of discretisation.dt = {}, not a whole number",
                        d.dt
                    ),
                    "a whole multiple of discretisation.dt",
                ));
            }
        }
        int_check("run.defect_every", r.defect_every, 0, 1_000_000)?;
        let steps = r.t_end / d.dt;
        if steps > MAX_STEPS {
            return Err(out_of_range(
                "run.t_end",
                r.t_end,
                &format!("makes {steps:.3e} steps of discretisation.dt = {}", d.dt),
                &format!("at most {MAX_STEPS:e} steps (about 2 days at 2 ms per step)"),
            ));
        }

        let out = &self.output;
        if !out.fields.contains(&Field::D) {
            return Err(out_of_range(
                "output.fields",
                format!("{:?}", out.fields),
                "must include \"d\" (tracking reads D)",
                "a list of \"d\", \"u\", \"p\" including \"d\"",
            ));
        }
        if out.directory.trim().is_empty() {
            return Err(out_of_range(
                "output.directory",
                format!("{:?}", out.directory),
                "is empty",
                "a folder path (default \"out\")",
            ));
        }
        Ok(())
    }
}
