//! The paper's headline numbers beside a run's. The reference values live in
//! `data/reference/paper.json` (the source is named in the file); a run is
//! compared only when it is the paper's experiment: the same container,
//! object, physics and initial state, so the numbers mean the same thing.

use crate::classify::{Outcome, RunAnalysis};
use crate::series::RunSeries;
use activenem_schemas::scenario::{ContainerKind, InitialState, Scenario};

/// The paper's reference values, as stored.
const PAPER_JSON: &str = include_str!("../../data/reference/paper.json");

/// One quantity: the run's value beside the paper's.
#[derive(Debug, Clone, PartialEq)]
pub struct Headline {
    /// What is compared, with its unit or meaning.
    pub quantity: &'static str,
    /// The run's value (`None` when the run did not reach it).
    pub run: Option<f64>,
    /// The paper's value.
    pub paper: f64,
}

fn number(v: &serde_json::Value, path: &[&str]) -> Option<f64> {
    let mut v = v;
    for key in path {
        v = v.get(key)?;
    }
    v.as_f64()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

/// Whether `scenario` is the paper's fixed-point experiment (the circle of
/// radius 2 with an object of radius 1, its physics, the radial start at
/// `x_o = (-0.3, 0)` with `lam1 = 0.499`, the object free).
pub fn is_paper_fixed_point(scenario: &Scenario) -> bool {
    paper().is_some_and(|p| same_experiment(&p, scenario))
}

/// The stored reference values (`None` only if the embedded file were not
/// JSON, which the tests rule out).
fn paper() -> Option<serde_json::Value> {
    serde_json::from_str(PAPER_JSON).ok()
}

fn same_experiment(paper: &serde_json::Value, scenario: &Scenario) -> bool {
    let p = |k: &str| number(paper, &["fixed_point", "params", k]);
    let g = &scenario.geometry;
    let ph = &scenario.physics;
    let x0 = paper["fixed_point"]["params"]["x_o0"].as_array();
    let x0 = x0.and_then(|a| Some([a.first()?.as_f64()?, a.get(1)?.as_f64()?]));
    let same = |run: f64, key: &str| p(key).is_some_and(|v| close(run, v));
    g.container == ContainerKind::Circle
        && g.radius.is_some_and(|r| close(r, 2.0))
        && close(g.object_radius, 1.0)
        && x0.is_some_and(|x| close(g.object_centre[0], x[0]) && close(g.object_centre[1], x[1]))
        && same(ph.alpha, "alpha")
        && same(ph.zeta, "zeta")
        && same(ph.beta, "beta")
        && same(ph.d_t, "d_t")
        && same(ph.d_r, "d_r")
        && ph.ramp.alpha.is_none()
        && ph.ramp.zeta.is_none()
        && ph.ramp.d_t.is_none()
        && scenario.initial.state == InitialState::Radial
        && same(scenario.initial.lam1, "lam1")
        && !scenario.object.fixed
}

/// The fixed point's headline numbers beside the paper's, or nothing when
/// the run is not the paper's fixed-point experiment: r_eq, the object's
/// charge there, the overshoot (largest r_o) and the time the fixed point is
/// settled from.
pub fn fixed_point_headlines(
    scenario: &Scenario,
    series: &RunSeries,
    analysis: &RunAnalysis,
) -> Vec<Headline> {
    let Some(paper) = paper().filter(|p| same_experiment(p, scenario)) else {
        return Vec::new();
    };
    let fixed = analysis.label == Outcome::FixedPoint;
    let overshoot = (0..series.len())
        .map(|i| series.x[i].hypot(series.y[i]))
        .fold(None, |m: Option<f64>, r| Some(m.map_or(r, |m| m.max(r))));
    let rows = [
        (
            "r_eq (fixed point radius)",
            fixed.then_some(analysis.r_eq).flatten(),
            "r_eq",
        ),
        (
            "m_o (object charge there)",
            fixed.then_some(analysis.m_o).flatten(),
            "m_o",
        ),
        ("r_o max (the overshoot)", overshoot, "r_o_overshoot"),
        (
            "settled from t",
            fixed.then_some(analysis.settle_time).flatten(),
            "settle_time",
        ),
    ];
    rows.into_iter()
        .filter_map(|(quantity, run, key)| {
            Some(Headline {
                quantity,
                run,
                paper: number(&paper, &["fixed_point", key])?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEFAULT: &str = include_str!("../../data/scenarios/default.toml");

    #[test]
    fn the_default_scene_is_the_papers_fixed_point_and_others_are_not() {
        let s = Scenario::from_toml_str(DEFAULT, &[]).unwrap();
        assert!(is_paper_fixed_point(&s));
        let other = Scenario::from_toml_str(DEFAULT, &["physics.alpha=4".to_string()]).unwrap();
        assert!(!is_paper_fixed_point(&other));
    }

    #[test]
    fn the_paper_numbers_are_read_from_the_reference_file() {
        let s = Scenario::from_toml_str(DEFAULT, &[]).unwrap();
        let series = RunSeries::from_positions(vec![0.0, 1.0], vec![-0.3, 0.9], vec![0.0, 0.0]);
        let a = crate::analyze_series(&series, &[], None, &crate::AnalyzeParams::default());
        let h = fixed_point_headlines(&s, &series, &a);
        let paper: Vec<f64> = h.iter().map(|h| h.paper).collect();
        // data/reference/paper.json: r_eq 0.85527 (the paper's figure),
        // m_o +1 (radial), overshoot 0.92, settled by t ~ 1200.
        assert_eq!(paper, vec![0.85527, 1.0, 0.92, 1200.0]);
        assert_eq!(h[2].run, Some(0.9));
    }
}
