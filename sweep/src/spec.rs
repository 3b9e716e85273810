//! Sweep files: a base scenario, axes and an optional continuation chain,
//! expanded into a plan of points, each with its resolved scenario.
//!
//! ```toml
//! name = "alpha_scan"                 # [default: the file's stem]
//! base = "circle_fixed_point_smoke.toml"  # path, relative to this file
//! # or an inline base scenario: [scenario] with its sections as
//! # [scenario.physics], [scenario.run], ...
//! set = ["run.t_end=2"]               # overrides applied to every point
//! combine = "cross"                   # "cross" (every combination) or "zip"
//!
//! [[axis]]
//! key = "physics.alpha"
//! values = [4.8, 5.0]
//!
//! [[axis]]
//! key = "initial.seed"
//! range = { start = 1, stop = 4 }     # 1, 2, 3, 4; or num = N / step = S
//!
//! [chain]                             # continuation: each link resumes
//! key = "physics.zeta"                # from the previous link's checkpoint
//! values = [0.7, 0.65, 0.6]
//! duration = 2.0                      # simulated time per further link
//!
//! [slurm]
//! partition = "main"
//! time = "00:30:00"
//! mem = "2G"
//! account = "myproject"
//! cpus_per_task = 2
//! ```

use activenem_schemas::scenario::{Scenario, apply_override};
use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How axes combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// Every combination of the axes' values (the first axis varies slowest).
    #[default]
    Cross,
    /// The i-th values of every axis together (axes of equal length).
    Zip,
}

/// A range of values: `start..=stop` by `step`, or `num` points.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    /// First value.
    pub start: toml::Value,
    /// Last value (included when the steps land on it).
    pub stop: toml::Value,
    /// Spacing [default: 1 for integers].
    pub step: Option<f64>,
    /// Number of linearly spaced values, both ends included.
    pub num: Option<usize>,
}

/// One axis: a scenario key and its values.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Dotted scenario key, e.g. `physics.alpha`, `geometry.object_centre`,
    /// `initial.seed`.
    pub key: String,
    /// The values, as TOML values.
    pub values: Option<Vec<toml::Value>>,
    /// Or a range.
    pub range: Option<RangeSpec>,
}

/// A continuation chain.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainSpec {
    /// The key that changes from link to link.
    pub key: String,
    /// Its values, in order.
    pub values: Option<Vec<toml::Value>>,
    /// Or a range.
    pub range: Option<RangeSpec>,
    /// Simulated time each link after the first adds [default: the base
    /// scenario's run.t_end]. The first link runs to run.t_end.
    pub duration: Option<f64>,
}

/// Slurm options of a sweep file (flags override them).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlurmSpec {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time` (Slurm format: minutes, or HH:MM:SS, or D-HH:MM:SS).
    pub time: Option<String>,
    /// `--mem` (Slurm format, e.g. 2G; per node).
    pub mem: Option<String>,
    /// `--account`.
    pub account: Option<String>,
    /// `--cpus-per-task`.
    pub cpus_per_task: Option<u32>,
    /// Further `#SBATCH` options, e.g. `["--qos=short"]`.
    #[serde(default)]
    pub extra: Vec<String>,
}

/// The sweep file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Sweep name.
    pub name: Option<String>,
    /// Base scenario file, relative to the sweep file.
    pub base: Option<PathBuf>,
    /// Inline base scenario.
    pub scenario: Option<toml::Table>,
    /// Overrides for every point.
    #[serde(default)]
    pub set: Vec<String>,
    /// How axes combine.
    #[serde(default)]
    pub combine: Combine,
    /// The axes.
    #[serde(default)]
    pub axis: Vec<AxisSpec>,
    /// Continuation chain.
    pub chain: Option<ChainSpec>,
    /// Slurm options.
    #[serde(default)]
    pub slurm: SlurmSpec,
}

/// One point of the plan: one run folder.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Point {
    /// Deterministic run name (the folder under `runs/`).
    pub name: String,
    /// The axis values of this point: (key, TOML value).
    pub params: Vec<(String, String)>,
    /// Position in its chain (0 for the first link); `None` outside chains.
    pub step: Option<u32>,
    /// Name of the chain (the grid part of the name); `None` outside chains.
    pub chain: Option<String>,
    /// The previous link, whose checkpoint this one resumes from.
    pub prev: Option<String>,
    /// The resolved scenario (TOML), or the error that rejected it.
    pub scenario: Result<String, String>,
}

/// The expanded sweep.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Plan {
    /// Sweep name.
    pub name: String,
    /// The axis keys (manifest columns), the chain key last.
    pub keys: Vec<String>,
    /// Every point, chains in link order.
    pub points: Vec<Point>,
    /// Slurm options from the file.
    pub slurm: SlurmSpec,
}

impl Plan {
    /// The point called `name`.
    pub fn point(&self, name: &str) -> Option<&Point> {
        self.points.iter().find(|p| p.name == name)
    }

    /// The first invalid point's error, naming the point and the key.
    pub fn first_invalid(&self) -> Option<String> {
        self.points.iter().find_map(|p| {
            p.scenario
                .as_ref()
                .err()
                .map(|e| format!("point {}: {e}", p.name))
        })
    }
}

fn round_sig(v: f64) -> f64 {
    format!("{v:.12e}").parse().unwrap_or(v)
}

fn expand_range(key: &str, r: &RangeSpec) -> anyhow::Result<Vec<toml::Value>> {
    use toml::Value;
    let num = |v: &Value, what: &str| -> anyhow::Result<f64> {
        match v {
            Value::Integer(i) => Ok(*i as f64),
            Value::Float(f) if f.is_finite() => Ok(*f),
            _ => bail!("{key}: range.{what} = {v} is not allowed (allowed: a finite number)"),
        }
    };
    let (a, b) = (num(&r.start, "start")?, num(&r.stop, "stop")?);
    let ints = matches!((&r.start, &r.stop), (Value::Integer(_), Value::Integer(_)))
        && r.num.is_none()
        && r.step.is_none_or(|s| s.fract() == 0.0);
    let vals: Vec<f64> = match (r.num, r.step) {
        (Some(_), Some(_)) => bail!("{key}: give range.num or range.step, not both"),
        (Some(n), None) => {
            if !(1..=100_000).contains(&n) {
                bail!("{key}: range.num = {n} is not allowed (allowed: 1..=100000)");
            }
            if n == 1 {
                vec![a]
            } else {
                (0..n)
                    .map(|i| round_sig(a + (b - a) * i as f64 / (n - 1) as f64))
                    .collect()
            }
        }
        (None, step) => {
            let s = match step {
                Some(s) => s,
                None if ints => 1.0,
                None => bail!(
                    "{key}: a range of floats needs range.num (points) or range.step (spacing)"
                ),
            };
            if !(s.is_finite() && s > 0.0) {
                bail!("{key}: range.step = {s} is not allowed (allowed: a finite number > 0)");
            }
            if b < a {
                bail!(
                    "{key}: range.stop = {b} is below range.start = {a} (allowed: stop >= start)"
                );
            }
            let n = ((b - a) / s + 1e-9).floor() as usize + 1;
            if n > 100_000 {
                bail!("{key}: the range has {n} values (allowed: at most 100000)");
            }
            (0..n).map(|i| round_sig(a + s * i as f64)).collect()
        }
    };
    Ok(vals
        .into_iter()
        .map(|v| {
            if ints {
                Value::Integer(v as i64)
            } else {
                Value::Float(v)
            }
        })
        .collect())
}

fn axis_values(
    key: &str,
    values: &Option<Vec<toml::Value>>,
    range: &Option<RangeSpec>,
) -> anyhow::Result<Vec<toml::Value>> {
    let v = match (values, range) {
        (Some(v), None) => v.clone(),
        (None, Some(r)) => expand_range(key, r)?,
        (Some(_), Some(_)) => bail!("axis {key}: give `values` or `range`, not both"),
        (None, None) => bail!("axis {key}: give `values = [...]` or `range = {{...}}`"),
    };
    if v.is_empty() {
        bail!("axis {key}: no values");
    }
    Ok(v)
}

/// A value as it appears in a run name: `4.8`, `-0.3,0`, `radial`.
fn name_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Array(a) => a.iter().map(name_value).collect::<Vec<_>>().join(","),
        other => other.to_string(),
    }
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "=.,+-_".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Short names of keys for run names: the last component, or the whole key
/// (dots as `_`) where two keys share their last component.
fn short_names(keys: &[String]) -> Vec<String> {
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    keys.iter()
        .map(|k| {
            let l = last(k);
            if keys.iter().filter(|o| last(o) == l).count() > 1 {
                k.replace('.', "_")
            } else {
                l
            }
        })
        .collect()
}

fn override_arg(key: &str, v: &toml::Value) -> String {
    format!("{key}={v}")
}

/// Resolves the scenario of one point: base + sweep sets + the point's values.
fn resolve(base: &str, sets: &[String], extra: &[String]) -> Result<String, String> {
    let all: Vec<String> = sets.iter().chain(extra).cloned().collect();
    Scenario::from_toml_str(base, &all)
        .map(|s| s.to_toml())
        .map_err(|e| e.to_string())
}

/// Reads a sweep file and expands it. Structural errors (unknown keys,
/// missing base, bad ranges) are returned; a point whose scenario does not
/// validate carries its error in [`Point::scenario`].
pub fn load(path: &Path) -> anyhow::Result<Plan> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read sweep file {}", path.display()))?;
    let file: SweepFile = toml::from_str(&text)
        .with_context(|| format!("sweep file {} is not valid", path.display()))?;
    let stem = path
        .file_stem()
        .map_or_else(|| "sweep".to_string(), |s| s.to_string_lossy().into_owned());
    let dir = path.parent().unwrap_or(Path::new("."));
    expand(&file, &stem, dir)
}

/// The most runs one sweep may hold (grid points times chain links).
pub const MAX_RUNS: usize = 100_000;

/// Expands a parsed sweep file (`dir` resolves a relative `base`).
pub fn expand(file: &SweepFile, default_name: &str, dir: &Path) -> anyhow::Result<Plan> {
    let base = match (&file.base, &file.scenario) {
        (Some(p), None) => {
            let p = if p.is_absolute() {
                p.clone()
            } else {
                dir.join(p)
            };
            std::fs::read_to_string(&p)
                .with_context(|| format!("base: cannot read scenario file {}", p.display()))?
        }
        (None, Some(t)) => toml::to_string(t).context("the inline [scenario]")?,
        (Some(_), Some(_)) => bail!("give `base = \"FILE\"` or an inline [scenario], not both"),
        (None, None) => activenem_schemas::scenario::DEFAULT_SCENARIO.to_string(),
    };
    // the base with the sweep's own overrides must be valid on its own
    Scenario::from_toml_str(&base, &file.set).context("the base scenario with `set`")?;
    let name = file
        .name
        .clone()
        .unwrap_or_else(|| default_name.to_string());
    if name.is_empty() || sanitize(&name) != name {
        bail!("name = {name:?} is not allowed (allowed: letters, digits and = . , + - _)");
    }

    let mut keys = Vec::new();
    let mut axes = Vec::new();
    for a in &file.axis {
        check_key(&a.key)?;
        if keys.contains(&a.key) {
            bail!("axis {}: the key appears twice", a.key);
        }
        keys.push(a.key.clone());
        axes.push(axis_values(&a.key, &a.values, &a.range)?);
    }
    // grid points: lists of (axis index, value)
    let grid: Vec<Vec<toml::Value>> = match file.combine {
        _ if axes.is_empty() => vec![vec![]],
        Combine::Zip => {
            let n = axes[0].len();
            if let Some((i, a)) = axes.iter().enumerate().find(|(_, a)| a.len() != n) {
                bail!(
                    "combine = \"zip\": axis {} has {} values, axis {} has {n} (allowed: equal lengths)",
                    keys[i],
                    a.len(),
                    keys[0]
                );
            }
            (0..n)
                .map(|i| axes.iter().map(|a| a[i].clone()).collect())
                .collect()
        }
        Combine::Cross => {
            // the size first (saturating), so a huge grid is refused
            // before any of it is built
            let n = axes.iter().fold(1usize, |n, a| n.saturating_mul(a.len()));
            if n > MAX_RUNS {
                bail!("the sweep has {n} points (allowed: at most {MAX_RUNS})");
            }
            let mut out: Vec<Vec<toml::Value>> = vec![vec![]];
            for a in &axes {
                out = out
                    .into_iter()
                    .flat_map(|p| {
                        a.iter().map(move |v| {
                            let mut q = p.clone();
                            q.push(v.clone());
                            q
                        })
                    })
                    .collect();
            }
            out
        }
    };
    let chain = match &file.chain {
        Some(c) => {
            check_key(&c.key)?;
            if keys.contains(&c.key) {
                bail!("chain {}: the key is also an axis", c.key);
            }
            let v = axis_values(&c.key, &c.values, &c.range)?;
            let runs = grid.len().saturating_mul(v.len());
            if runs > MAX_RUNS {
                bail!(
                    "chain {}: {} links for each of {} points make {runs} runs (allowed: at most {MAX_RUNS})",
                    c.key,
                    v.len(),
                    grid.len()
                );
            }
            if let Some(d) = c.duration
                && !(d.is_finite() && d > 0.0)
            {
                bail!("chain.duration = {d} is not allowed (allowed: a finite time > 0)");
            }
            Some((c, v))
        }
        None => None,
    };
    let mut all_keys = keys.clone();
    if let Some((c, _)) = &chain {
        all_keys.push(c.key.clone());
    }
    let shorts = short_names(&all_keys);

    let mut points = Vec::new();
    for values in grid {
        let mut params: Vec<(String, String)> = Vec::new();
        let mut sets = Vec::new();
        let mut label = Vec::new();
        for ((k, v), s) in keys.iter().zip(&values).zip(&shorts) {
            params.push((k.clone(), v.to_string()));
            sets.push(override_arg(k, v));
            label.push(format!("{s}={}", name_value(v)));
        }
        let group = sanitize(&label.join("_"));
        match &chain {
            None => {
                let name = if group.is_empty() {
                    "base".to_string()
                } else {
                    group
                };
                let scenario = resolve(&base, &file.set, &sets);
                points.push(Point {
                    name,
                    params,
                    step: None,
                    chain: None,
                    prev: None,
                    scenario,
                });
            }
            Some((c, cvals)) => {
                let t_end = Scenario::from_toml_str(&base, &file.set)?.run.t_end;
                let duration = c.duration.unwrap_or(t_end);
                let short = shorts.last().expect("the chain key is in the list");
                let mut prev: Option<String> = None;
                for (k, v) in cvals.iter().enumerate() {
                    let link = sanitize(&format!("{k:03}_{short}={}", name_value(v)));
                    let name = if group.is_empty() {
                        link
                    } else {
                        format!("{group}_{link}")
                    };
                    let mut p = params.clone();
                    p.push((c.key.clone(), v.to_string()));
                    let mut s = sets.clone();
                    s.push(override_arg(&c.key, v));
                    s.push(format!(
                        "run.t_end={}",
                        round_sig(t_end + duration * k as f64)
                    ));
                    let scenario = resolve(&base, &file.set, &s);
                    points.push(Point {
                        name: name.clone(),
                        params: p,
                        step: Some(k as u32),
                        chain: Some(if group.is_empty() {
                            "chain".into()
                        } else {
                            group.clone()
                        }),
                        prev: prev.clone(),
                        scenario,
                    });
                    prev = Some(name);
                }
            }
        }
    }
    let mut seen = std::collections::HashSet::new();
    for p in &points {
        if !seen.insert(p.name.clone()) {
            bail!(
                "two points share the run name {} (axis values that print alike); make the values distinct",
                p.name
            );
        }
    }
    Ok(Plan {
        name,
        keys: all_keys,
        points,
        slurm: file.slurm.clone(),
    })
}

/// Rejects keys that are not `section.key` (the scenario check names
/// unknown ones when the points are resolved).
fn check_key(key: &str) -> anyhow::Result<()> {
    let mut t = toml::Table::new();
    apply_override(&mut t, &format!("{key}=0")).with_context(|| format!("axis key {key:?}"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> anyhow::Result<Plan> {
        let f: SweepFile = toml::from_str(text)?;
        expand(&f, "t", Path::new("."))
    }

    /// Two 100,000-point axes (10^10 points) and a 100,000-link chain over
    /// two points are refused by their sizes, before anything is built
    /// (the grid of 10^10 points aborted on allocation after 25 s).
    #[test]
    fn huge_grids_and_chains_are_refused_before_they_are_built() {
        let e = plan(
            "[[axis]]\nkey = \"physics.alpha\"\nrange = { start = 4, stop = 6, num = 100000 }\n\
             [[axis]]\nkey = \"physics.zeta\"\nrange = { start = 0.5, stop = 1.5, num = 100000 }\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("10000000000 points") && e.contains("at most 100000"),
            "{e}"
        );
        let e = plan(
            "[[axis]]\nkey = \"physics.alpha\"\nvalues = [4.8, 5.0]\n\
             [chain]\nkey = \"physics.zeta\"\nrange = { start = 0.5, stop = 1.5, num = 100000 }\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("200000 runs") && e.contains("at most 100000"),
            "{e}"
        );
    }

    #[test]
    fn cross_zip_ranges_and_names() {
        let p = plan(
            "[[axis]]\nkey = \"physics.alpha\"\nvalues = [4.8, 5.0]\n\
             [[axis]]\nkey = \"initial.seed\"\nrange = { start = 1, stop = 2 }\n",
        )
        .unwrap();
        let names: Vec<_> = p.points.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "alpha=4.8_seed=1",
                "alpha=4.8_seed=2",
                "alpha=5_seed=1",
                "alpha=5_seed=2"
            ]
        );
        assert!(p.points.iter().all(|p| p.scenario.is_ok()));
        let p = plan(
            "combine = \"zip\"\n[[axis]]\nkey = \"physics.alpha\"\nrange = { start = 4.8, stop = 5.0, num = 3 }\n\
             [[axis]]\nkey = \"geometry.object_centre\"\nvalues = [[-0.3, 0.0], [0.5, 0.0], [0.0, 0.1]]\n",
        )
        .unwrap();
        let names: Vec<_> = p.points.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "alpha=4.8_object_centre=-0.3,0",
                "alpha=4.9_object_centre=0.5,0",
                "alpha=5_object_centre=0,0.1"
            ]
        );
        let step = plan(
            "[[axis]]\nkey = \"physics.alpha\"\nrange = { start = 4.8, stop = 5.0, step = 0.1 }\n",
        )
        .unwrap();
        assert_eq!(step.points.len(), 3);
        assert_eq!(step.points[2].params[0].1, "5.0");
    }

    #[test]
    fn bad_values_name_the_key() {
        let p = plan("[[axis]]\nkey = \"discretisation.k\"\nvalues = [2, 9]\n").unwrap();
        let e = p.first_invalid().unwrap();
        assert!(
            e.contains("k=9") && e.contains("discretisation.k = 9"),
            "{e}"
        );
        let e = plan("[[axis]]\nkey = \"physics.nope\"\nvalues = [1]\n").unwrap();
        assert!(e.first_invalid().unwrap().contains("physics.nope"));
        let e = plan("combine = \"zip\"\n[[axis]]\nkey = \"physics.alpha\"\nvalues = [1, 2]\n[[axis]]\nkey = \"physics.zeta\"\nvalues = [1]\n")
            .unwrap_err();
        assert!(e.to_string().contains("physics.zeta"), "{e}");
    }

    #[test]
    fn chains_link_in_order_with_growing_end_times() {
        let p = plan(
            "set = [\"run.t_end=2\"]\n[chain]\nkey = \"physics.zeta\"\nvalues = [0.7, 0.65, 0.6]\nduration = 1.0\n",
        )
        .unwrap();
        let names: Vec<_> = p.points.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["000_zeta=0.7", "001_zeta=0.65", "002_zeta=0.6"]);
        assert_eq!(p.points[2].prev.as_deref(), Some("001_zeta=0.65"));
        let s = Scenario::from_toml_str(p.points[2].scenario.as_ref().unwrap(), &[]).unwrap();
        assert_eq!((s.run.t_end, s.physics.zeta), (4.0, 0.6));
    }
}
