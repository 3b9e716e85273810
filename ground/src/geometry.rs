//! Containers: closed convex curves, star-shaped about every interior point.
//!
//! Each container answers ray queries from any interior point (the distance
//! along a unit direction to the wall, with its exact derivatives), gives the
//! unit outward normal and the curvature at a wall point, and a signed
//! distance to the wall (positive inside). [`Container::check`] is the one
//! validity test (finite positive sizes, `0 < c <= h` for the rounded
//! square); [`Container::describe`] and [`Container::parse`] are the text
//! form recordings and the CLI carry (`circle:2`, `ellipse:2.2x1.8`,
//! `rounded_square:1.9r0.2`).

use std::f64::consts::PI;

/// A 2-D point or vector.
pub type Vec2 = [f64; 2];

/// The container wall, centred at the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Container {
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
    /// Square of half-side `h` whose corners are rounded with radius `c`
    /// (`0 < c <= h`).
    RoundedSquare {
        /// Half-side.
        h: f64,
        /// Corner radius.
        c: f64,
    },
}

/// A container that is not one.
#[derive(Debug, Clone, PartialEq)]
pub enum GeometryError {
    /// A size outside its range.
    OutOfRange {
        /// Which size.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// A text form that is not `circle:R`, `ellipse:AxB` or
    /// `rounded_square:HrC`.
    Syntax {
        /// The text.
        spec: String,
    },
}

impl std::fmt::Display for GeometryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GeometryError::OutOfRange {
                name,
                value,
                allowed,
            } => write!(f, "container {name} = {value} is outside {allowed}"),
            GeometryError::Syntax { spec } => write!(
                f,
                "container `{spec}`: expected circle:R, ellipse:AxB or rounded_square:HrC \
                 (e.g. circle:2, ellipse:2.2x1.8, rounded_square:1.9r0.2)"
            ),
        }
    }
}

impl std::error::Error for GeometryError {}

/// Result of a ray query from an interior point `p` along unit direction `e`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance `t > 0` such that `p + t e` lies on the wall.
    pub t: f64,
    /// The wall point `p + t e`.
    pub point: Vec2,
    /// Unit outward normal at the wall point.
    pub normal: Vec2,
    /// Derivative of `t` with respect to the ray origin `p` (direction fixed):
    /// `-n / (n . e)`.
    pub dt_dp: Vec2,
    /// Derivative of `t` with respect to the ray angle `phi` for
    /// `e = (cos phi, sin phi)` (origin fixed): `-t (n . e_perp) / (n . e)`.
    pub dt_dphi: f64,
}

impl Container {
    /// The paper's containers: circle R = 2.
    pub const PAPER_CIRCLE: Container = Container::Circle { r: 2.0 };
    /// The paper's ellipse, semi-axes 2.2 x 1.8.
    pub const PAPER_ELLIPSE: Container = Container::Ellipse { a: 2.2, b: 1.8 };
    /// The paper's square 3.8 x 3.8, modelled with corner radius 0.2 (the
    /// shipped square scenes' value).
    pub const PAPER_SQUARE: Container = Container::RoundedSquare { h: 1.9, c: 0.2 };

    /// Checks that the sizes are finite and positive and, for the rounded
    /// square, that `0 < c <= h`; the error names the size, its value and
    /// the allowed range.
    pub fn check(&self) -> Result<(), GeometryError> {
        let positive = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(GeometryError::OutOfRange {
                    name,
                    value: v,
                    allowed: "a finite number > 0".into(),
                })
            }
        };
        match *self {
            Container::Circle { r } => positive("radius", r),
            Container::Ellipse { a, b } => {
                positive("semi-axis a", a)?;
                positive("semi-axis b", b)
            }
            Container::RoundedSquare { h, c } => {
                positive("half-side", h)?;
                if c.is_finite() && c > 0.0 && c <= h {
                    Ok(())
                } else {
                    Err(GeometryError::OutOfRange {
                        name: "corner radius",
                        value: c,
                        allowed: format!("(0, {h}] (0 < c <= the half-side)"),
                    })
                }
            }
        }
    }

    /// The largest distance from the origin to the wall.
    pub fn max_extent(&self) -> f64 {
        match *self {
            Container::Circle { r } => r,
            Container::Ellipse { a, b } => a.max(b),
            Container::RoundedSquare { h, c } => (h - c) * std::f64::consts::SQRT_2 + c,
        }
    }

    /// The text form: `circle:2`, `ellipse:2.2x1.8`, `rounded_square:1.9r0.2`
    /// (the inverse of [`Container::parse`]).
    pub fn describe(&self) -> String {
        match *self {
            Container::Circle { r } => format!("circle:{r}"),
            Container::Ellipse { a, b } => format!("ellipse:{a}x{b}"),
            Container::RoundedSquare { h, c } => format!("rounded_square:{h}r{c}"),
        }
    }

    /// Reads the text form of [`Container::describe`], then checks it.
    pub fn parse(spec: &str) -> Result<Self, GeometryError> {
        let bad = || GeometryError::Syntax {
            spec: spec.to_string(),
        };
        let (kind, size) = spec.split_once(':').ok_or_else(bad)?;
        let num = |s: &str| s.trim().parse::<f64>().map_err(|_| bad());
        let c = match kind.trim() {
            "circle" => Container::Circle { r: num(size)? },
            "ellipse" => {
                let (a, b) = size.split_once('x').ok_or_else(bad)?;
                Container::Ellipse {
                    a: num(a)?,
                    b: num(b)?,
                }
            }
            "rounded_square" => {
                let (h, c) = size.split_once('r').ok_or_else(bad)?;
                Container::RoundedSquare {
                    h: num(h)?,
                    c: num(c)?,
                }
            }
            _ => return Err(bad()),
        };
        c.check()?;
        Ok(c)
    }

    /// Distance from the interior point `p` along the unit direction `e` to
    /// the wall. `p` must be strictly inside.
    pub fn ray_distance(&self, p: Vec2, e: Vec2) -> f64 {
        match *self {
            Container::Circle { r } => {
                let pe = p[0] * e[0] + p[1] * e[1];
                let c = p[0] * p[0] + p[1] * p[1] - r * r; // < 0 inside
                far_root(1.0, 2.0 * pe, c)
            }
            Container::Ellipse { a, b } => {
                let (ia2, ib2) = (1.0 / (a * a), 1.0 / (b * b));
                let qa = e[0] * e[0] * ia2 + e[1] * e[1] * ib2;
                let qb = 2.0 * (p[0] * e[0] * ia2 + p[1] * e[1] * ib2);
                let qc = p[0] * p[0] * ia2 + p[1] * p[1] * ib2 - 1.0;
                far_root(qa, qb, qc)
            }
            Container::RoundedSquare { h, c } => {
                // Exit distance from the square |x|,|y| <= h.
                let mut t = f64::INFINITY;
                for d in 0..2 {
                    if e[d] > 0.0 {
                        t = t.min((h - p[d]) / e[d]);
                    } else if e[d] < 0.0 {
                        t = t.min((-h - p[d]) / e[d]);
                    }
                }
                let q = [p[0] + t * e[0], p[1] + t * e[1]];
                let m = h - c;
                if q[0].abs() <= m || q[1].abs() <= m {
                    return t;
                }
                // Corner: exit through the arc, the far root of the circle.
                let cc = [m * q[0].signum(), m * q[1].signum()];
                let d = [p[0] - cc[0], p[1] - cc[1]];
                let de = d[0] * e[0] + d[1] * e[1];
                far_root(1.0, 2.0 * de, d[0] * d[0] + d[1] * d[1] - c * c)
            }
        }
    }

    /// Full ray query: distance, wall point, normal and exact derivatives.
    pub fn ray(&self, p: Vec2, e: Vec2) -> RayHit {
        let t = self.ray_distance(p, e);
        let point = [p[0] + t * e[0], p[1] + t * e[1]];
        let normal = self.normal(point);
        let ne = normal[0] * e[0] + normal[1] * e[1];
        let nperp = -normal[0] * e[1] + normal[1] * e[0];
        RayHit {
            t,
            point,
            normal,
            dt_dp: [-normal[0] / ne, -normal[1] / ne],
            dt_dphi: -t * nperp / ne,
        }
    }

    /// Unit outward normal at a wall point `x` (from the nearest description
    /// of the wall; `x` is assumed on it).
    pub fn normal(&self, x: Vec2) -> Vec2 {
        match *self {
            Container::Circle { .. } => unit(x),
            Container::Ellipse { a, b } => unit([x[0] / (a * a), x[1] / (b * b)]),
            Container::RoundedSquare { h, c } => {
                let m = h - c;
                if x[0].abs() > m && x[1].abs() > m {
                    unit([x[0] - m * x[0].signum(), x[1] - m * x[1].signum()])
                } else if x[0].abs() - m > x[1].abs() - m {
                    [x[0].signum(), 0.0]
                } else {
                    [0.0, x[1].signum()]
                }
            }
        }
    }

    /// Curvature (positive, convex) at a wall point `x`.
    pub fn curvature(&self, x: Vec2) -> f64 {
        match *self {
            Container::Circle { r } => 1.0 / r,
            Container::Ellipse { a, b } => {
                let g = (x[0] * x[0] / a.powi(4) + x[1] * x[1] / b.powi(4)).sqrt();
                1.0 / (a * a * b * b * g * g * g)
            }
            Container::RoundedSquare { h, c } => {
                let m = h - c;
                if x[0].abs() > m && x[1].abs() > m {
                    1.0 / c
                } else {
                    0.0
                }
            }
        }
    }

    /// Signed distance from `x` to the wall: positive inside, negative
    /// outside.
    pub fn signed_distance(&self, x: Vec2) -> f64 {
        match *self {
            Container::Circle { r } => r - norm(x),
            Container::RoundedSquare { h, c } => {
                let m = h - c;
                let q = [x[0].abs() - m, x[1].abs() - m];
                let outside = norm([q[0].max(0.0), q[1].max(0.0)]);
                let inside = q[0].max(q[1]).min(0.0);
                -(outside + inside - c)
            }
            Container::Ellipse { a, b } => {
                let cp = self.closest_point_ellipse(a, b, x);
                let d = norm([x[0] - cp[0], x[1] - cp[1]]);
                let inside = x[0] * x[0] / (a * a) + x[1] * x[1] / (b * b) <= 1.0;
                if inside { d } else { -d }
            }
        }
    }

    fn closest_point_ellipse(&self, a: f64, b: f64, x: Vec2) -> Vec2 {
        // Dense sampling then Newton on the parameter.
        let n = 256;
        let mut best = (f64::INFINITY, 0.0);
        for i in 0..n {
            let th = 2.0 * PI * i as f64 / n as f64;
            let d2 = (a * th.cos() - x[0]).powi(2) + (b * th.sin() - x[1]).powi(2);
            if d2 < best.0 {
                best = (d2, th);
            }
        }
        let mut th = best.1;
        for _ in 0..40 {
            let (s, c) = th.sin_cos();
            // f = d/dth (1/2)|P - x|^2 = (P - x) . P'
            let px = a * c - x[0];
            let py = b * s - x[1];
            let f = px * (-a * s) + py * (b * c);
            let df = a * a * s * s + b * b * c * c + px * (-a * c) + py * (-b * s);
            if df.abs() < 1e-300 {
                break;
            }
            let step = f / df;
            th -= step.clamp(-0.1, 0.1);
            if step.abs() < 1e-15 {
                break;
            }
        }
        [a * th.cos(), b * th.sin()]
    }

    /// True if `x` is strictly inside.
    pub fn contains(&self, x: Vec2) -> bool {
        self.signed_distance(x) > 0.0
    }

    /// Gap between a circular object (centre `x_o`, radius `radius`) and the
    /// wall: the wall's signed distance at the centre minus the radius.
    /// Positive when the object fits without touching.
    pub fn gap(&self, x_o: Vec2, radius: f64) -> f64 {
        self.signed_distance(x_o) - radius
    }
}

/// Larger root of `qa t^2 + qb t + qc = 0` with `qa > 0`, `qc < 0`, computed
/// without cancellation.
fn far_root(qa: f64, qb: f64, qc: f64) -> f64 {
    let disc = (qb * qb - 4.0 * qa * qc).max(0.0).sqrt();
    if qb >= 0.0 {
        -2.0 * qc / (qb + disc)
    } else {
        (-qb + disc) / (2.0 * qa)
    }
}

/// Euclidean norm.
pub fn norm(x: Vec2) -> f64 {
    x[0].hypot(x[1])
}

/// Unit vector along `x`.
pub fn unit(x: Vec2) -> Vec2 {
    let n = norm(x);
    [x[0] / n, x[1] / n]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_text_form_round_trips_and_bad_sizes_are_named() {
        for c in [
            Container::PAPER_CIRCLE,
            Container::PAPER_ELLIPSE,
            Container::PAPER_SQUARE,
        ] {
            assert_eq!(Container::parse(&c.describe()), Ok(c));
        }
        assert_eq!(Container::PAPER_SQUARE.describe(), "rounded_square:1.9r0.2");
        let e = Container::parse("rounded_square:1.9r2.5").unwrap_err();
        assert!(e.to_string().contains("corner radius = 2.5"), "{e}");
        let e = Container::parse("circle:-1").unwrap_err();
        assert!(e.to_string().contains("radius = -1"), "{e}");
        assert!(matches!(
            Container::parse("disc:2"),
            Err(GeometryError::Syntax { .. })
        ));
        assert!(Container::RoundedSquare { h: 1.9, c: 0.0 }.check().is_err());
    }

    #[test]
    fn max_extent_is_the_farthest_wall_point() {
        // Sampled along 3600 rays from the origin: the largest ray distance
        // equals max_extent to the sampling resolution.
        for c in [
            Container::PAPER_CIRCLE,
            Container::PAPER_ELLIPSE,
            Container::PAPER_SQUARE,
        ] {
            let far = (0..3600)
                .map(|i| {
                    let phi = std::f64::consts::TAU * i as f64 / 3600.0;
                    c.ray_distance([0.0, 0.0], [phi.cos(), phi.sin()])
                })
                .fold(0.0, f64::max);
            assert!((far - c.max_extent()).abs() < 1e-9, "{c:?}: {far}");
        }
    }
}
