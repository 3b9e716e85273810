//! The keys every section takes, and the walk that rejects anything else
//! (and any NaN or infinite number) with the full dotted key.

use super::ScenarioError;

/// Keys allowed in each section; `*` matches any child name.
const SECTIONS: &[(&str, &[&str])] = &[
    (
        "",
        &[
            "name",
            "description",
            "geometry",
            "physics",
            "object",
            "initial",
            "discretisation",
            "run",
            "output",
        ],
    ),
    (
        "geometry",
        &[
            "container",
            "radius",
            "semi_axes",
            "half_side",
            "corner_radius",
            "object_radius",
            "object_centre",
        ],
    ),
    (
        "physics",
        &["alpha", "beta", "zeta", "d_t", "d_r", "closure", "ramp"],
    ),
    ("physics.ramp", &["alpha", "zeta", "d_t"]),
    ("physics.ramp.*", &["to", "t_start", "t_end"]),
    ("object", &["fixed", "u_x", "u_y", "omega"]),
    (
        "initial",
        &["state", "lam1", "angle", "seed", "noise", "from", "at"],
    ),
    (
        "discretisation",
        &[
            "k",
            "n_theta",
            "n_r",
            "grading",
            "ray_clustering",
            "contact_clustering",
            "dt",
            "solver",
        ],
    ),
    (
        "discretisation.solver",
        &[
            "closure",
            "stokes_reuse",
            "stokes_tol",
            "stokes_max_age",
            "stokes_max_iterations",
            "d_reuse",
            "d_tol",
            "d_max_age",
            "d_max_iterations",
            "factorization",
            "dips",
            "node_dip_limit",
        ],
    ),
    (
        "run",
        &[
            "t_end",
            "output_interval",
            "checkpoint_interval",
            "object_every",
            "defect_every",
            "stop",
        ],
    ),
    (
        "run.stop",
        &["settle_speed", "settle_window", "wall_time", "min_gap"],
    ),
    ("output", &["fields", "directory"]),
];

fn allowed(section: &str) -> Option<&'static [&'static str]> {
    let wildcard = match section.rsplit_once('.') {
        Some((parent, _)) => format!("{parent}.*"),
        None => String::new(),
    };
    SECTIONS
        .iter()
        .find(|(name, _)| *name == section)
        .or_else(|| SECTIONS.iter().find(|(name, _)| *name == wildcard))
        .map(|(_, keys)| *keys)
}

fn join(section: &str, key: &str) -> String {
    if section.is_empty() {
        key.to_string()
    } else {
        format!("{section}.{key}")
    }
}

/// Rejects unknown keys and non-finite floats anywhere in the table.
pub(super) fn check_keys(table: &toml::Table) -> Result<(), ScenarioError> {
    walk_table(table, "")
}

fn walk_table(table: &toml::Table, section: &str) -> Result<(), ScenarioError> {
    let keys = allowed(section).unwrap_or(&[]);
    for (key, value) in table {
        let full = join(section, key);
        if !keys.contains(&key.as_str()) {
            return Err(ScenarioError::UnknownKey {
                key: full,
                section: section.to_string(),
                allowed: keys.join(", "),
            });
        }
        walk_value(value, &full)?;
    }
    Ok(())
}

fn walk_value(value: &toml::Value, full: &str) -> Result<(), ScenarioError> {
    match value {
        toml::Value::Table(t) if allowed(full).is_some() => walk_table(t, full),
        toml::Value::Table(_) => Err(ScenarioError::Type {
            key: full.to_string(),
            message: "expected a value, found a table".into(),
        }),
        toml::Value::Float(f) if !f.is_finite() => Err(ScenarioError::OutOfRange {
            key: full.to_string(),
            value: f.to_string(),
            reason: "not a finite number".into(),
            allowed: "finite numbers".into(),
        }),
        toml::Value::Array(items) => items
            .iter()
            .enumerate()
            .try_for_each(|(i, v)| walk_value(v, &format!("{full}[{i}]"))),
        _ => Ok(()),
    }
}
