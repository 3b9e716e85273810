//! Range checks of every scenario value, and the container shape they need
//! (to tell whether the object starts strictly inside the container).

use super::{ContainerKind, Dof, Field, Geometry, Ramp, Scenario, ScenarioError};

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

/// The container as a closed curve centred at the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContainerShape {
    /// Circle of radius `r`.
    Circle {
        /// Radius.
        r: f64,
    },
    /// Ellipse with semi-axes `a` (along x) and `b` (along y).
    Ellipse {
        /// Semi-axis along x.
        a: f64,
        /// Semi-axis along y.
        b: f64,
    },
    /// Square of half-side `h` with corners rounded to radius `c`.
    RoundedSquare {
        /// Half-side.
        h: f64,
        /// Corner radius.
        c: f64,
    },
}

impl ContainerShape {
    /// The shape a geometry section describes, checking that exactly the
    /// keys of its kind are given and in range.
    pub fn from_geometry(g: &Geometry) -> Result<Self, ScenarioError> {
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
        let shape = match g.container {
            ContainerKind::Circle => {
                let r = g.radius.unwrap_or_default();
                check("geometry.radius", r, &LENGTH)?;
                ContainerShape::Circle { r }
            }
            ContainerKind::Ellipse => {
                let [a, b] = g.semi_axes.unwrap_or_default();
                check("geometry.semi_axes[0]", a, &LENGTH)?;
                check("geometry.semi_axes[1]", b, &LENGTH)?;
                ContainerShape::Ellipse { a, b }
            }
            ContainerKind::RoundedSquare => {
                let h = g.half_side.unwrap_or_default();
                let c = g.corner_radius.unwrap_or_default();
                check("geometry.half_side", h, &LENGTH)?;
                check("geometry.corner_radius", c, &Range::closed(0.0, h))?;
                ContainerShape::RoundedSquare { h, c }
            }
        };
        Ok(shape)
    }

    /// Signed distance from `p` to the curve: positive inside, negative
    /// outside.
    pub fn signed_distance(&self, p: [f64; 2]) -> f64 {
        match *self {
            ContainerShape::Circle { r } => r - p[0].hypot(p[1]),
            ContainerShape::RoundedSquare { h, c } => {
                // Exact signed distance of a rounded box.
                let qx = p[0].abs() - (h - c);
                let qy = p[1].abs() - (h - c);
                let outside = qx.max(0.0).hypot(qy.max(0.0));
                let inside = qx.max(qy).min(0.0);
                -(outside + inside - c)
            }
            ContainerShape::Ellipse { a, b } => ellipse_signed_distance(a, b, p),
        }
    }

    /// The largest distance from the origin to the curve.
    pub fn max_extent(&self) -> f64 {
        match *self {
            ContainerShape::Circle { r } => r,
            ContainerShape::Ellipse { a, b } => a.max(b),
            ContainerShape::RoundedSquare { h, c } => (h - c) * std::f64::consts::SQRT_2 + c,
        }
    }

    /// Short description such as `circle:2`, `ellipse:2.2x1.8`,
    /// `rounded_square:1.9r0.2`.
    pub fn describe(&self) -> String {
        match *self {
            ContainerShape::Circle { r } => format!("circle:{r}"),
            ContainerShape::Ellipse { a, b } => format!("ellipse:{a}x{b}"),
            ContainerShape::RoundedSquare { h, c } => format!("rounded_square:{h}r{c}"),
        }
    }
}

/// Distance from `p` to the ellipse `x^2/a^2 + y^2/b^2 = 1`, signed positive
/// inside: the nearest point is found by a fine angular scan refined by
/// Newton on the parametric angle.
fn ellipse_signed_distance(a: f64, b: f64, p: [f64; 2]) -> f64 {
    let d2 = |t: f64| (a * t.cos() - p[0]).powi(2) + (b * t.sin() - p[1]).powi(2);
    let n = 720;
    let mut best = (0.0, f64::INFINITY);
    for i in 0..n {
        let t = std::f64::consts::TAU * i as f64 / n as f64;
        let v = d2(t);
        if v < best.1 {
            best = (t, v);
        }
    }
    let mut t = best.0;
    for _ in 0..20 {
        // f(t) = d/dt (d2/2), f'(t) = d2/dt2 (d2/2)
        let (s, c) = t.sin_cos();
        let f = (a * c - p[0]) * (-a * s) + (b * s - p[1]) * (b * c);
        let fp = a * a * s * s - (a * c - p[0]) * a * c + b * b * c * c - (b * s - p[1]) * b * s;
        if fp <= 0.0 {
            break;
        }
        let step = f / fp;
        t -= step;
        if step.abs() < 1e-15 {
            break;
        }
    }
    let dist = d2(t).min(best.1).sqrt();
    let inside = (p[0] / a).powi(2) + (p[1] / b).powi(2) < 1.0;
    if inside { dist } else { -dist }
}

/// The gap between the object (a disc of radius `a` at `centre`) and the
/// container wall: negative when the object crosses the wall.
pub fn signed_gap(shape: &ContainerShape, centre: [f64; 2], a: f64) -> f64 {
    shape.signed_distance(centre) - a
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
        let shape = ContainerShape::from_geometry(g)?;
        check("geometry.object_radius", g.object_radius, &LENGTH)?;
        let gap = signed_gap(&shape, g.object_centre, g.object_radius);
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
        int_check("discretisation.k", d.k, 2, 6)?;
        int_check("discretisation.n_theta", d.n_theta, 4, 1024)?;
        int_check("discretisation.n_r", d.n_r, 1, 256)?;
        check(
            "discretisation.grading",
            d.grading,
            &Range::closed(1.0, 100.0),
        )?;
        check("discretisation.dt", d.dt, &Range::positive(10.0))?;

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

        let out = &self.output;
        if !out.fields.contains(&Field::D) {
            return Err(out_of_range(
                "output.fields",
                format!("{:?}", out.fields),
                "must include \"d\" (tracking reads D)",
                "a list of \"d\", \"u\", \"p\" including \"d\"",
            ));
        }
        Ok(())
    }
}
