//! The table of `activenem validate`: each number the paper reports beside
//! the one a run gives, with the tolerance and the verdict.
//!
//! The checks live in `data/reference/paper.json` under `checks`: each names
//! the case it is read from (a run of `data/validation/suite.toml`, or the
//! sharply aligned model), the observable, the paper's value (a key of the
//! same file, so every number is stored once), the tolerance on
//! `|ours - paper|` (or, for a check with `"compare": "beyond"`, the least
//! `|ours - paper|` that passes: the paper says the value is *not* its
//! number, as for an unsteady force), the sentence or figure of the paper it comes from, and,
//! where this code is known to differ, why. Every value of the table comes
//! from the runs' tables ([`observe_run`]), never typed in.

use crate::error::AnalyzeError;
use activenem_schemas::tables::{
    EventRow, ObjectRow, SummaryRow, ValidationRow, read_table, table_path,
};
use std::path::Path;

/// The paper's reference values, as stored.
const PAPER_JSON: &str = include_str!("../../data/reference/paper.json");

/// One number to compare. A check whose paper value is a range `[lo, hi]`
/// (the axis of a figure whose data the paper does not give) compares with
/// its middle within half its width: it passes inside the range.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// Its id.
    pub id: String,
    /// What is compared, in words.
    pub quantity: String,
    /// The case it is read from.
    pub case: String,
    /// The observable ([`observe_run`]'s names, or `aligned_r_eq`).
    pub observable: String,
    /// The paper's value.
    pub paper: f64,
    /// The largest `|ours - paper|` that passes (with `beyond`, the
    /// smallest that does not fail).
    pub tolerance: f64,
    /// The check passes when `|ours - paper| > tolerance`: the paper states
    /// the value is not `paper` (`"compare": "beyond"` in paper.json).
    pub beyond: bool,
    /// Why this code differs, where it is known to.
    pub differs: Option<String>,
    /// The value this code is known to give instead (its converged one),
    /// within `tolerance`; without it, any value beyond the tolerance of a
    /// check with `differs` is the known difference (an outcome that
    /// depends on the perturbation).
    pub differs_value: Option<f64>,
    /// The sentence or figure of the paper.
    pub source: String,
}

/// The value at a dotted key (`fixed_point.r_eq`; a number indexes an
/// array: `r_eq_dependence.alpha_0_to_6.1`).
fn lookup<'a>(v: &'a serde_json::Value, key: &str) -> Option<&'a serde_json::Value> {
    key.split('.').try_fold(v, |v, k| match k.parse::<usize>() {
        Ok(i) if v.is_array() => v.get(i),
        _ => v.get(k),
    })
}

/// The checks of `data/reference/paper.json`, their paper values looked up.
pub fn checks() -> Result<Vec<Check>, String> {
    let v: serde_json::Value =
        serde_json::from_str(PAPER_JSON).map_err(|e| format!("paper.json: {e}"))?;
    let list = v
        .get("checks")
        .and_then(|c| c.as_array())
        .ok_or("paper.json: no `checks` list")?;
    list.iter()
        .map(|c| {
            let text = |k: &str| -> Result<String, String> {
                c.get(k)
                    .and_then(|s| s.as_str())
                    .map(str::to_string)
                    .ok_or_else(|| format!("paper.json: a check without `{k}`: {c}"))
            };
            let key = text("paper")?;
            let found = lookup(&v, &key);
            // a number, or a range [lo, hi] (a figure's axis): its middle,
            // passed within half its width
            let (paper, half) = match found.and_then(serde_json::Value::as_array) {
                Some(r) => match (
                    r.first().and_then(|x| x.as_f64()),
                    r.get(1).and_then(|x| x.as_f64()),
                ) {
                    (Some(lo), Some(hi)) if r.len() == 2 && lo <= hi => {
                        (0.5 * (lo + hi), Some(0.5 * (hi - lo)))
                    }
                    _ => {
                        return Err(format!(
                            "paper.json: check {}: `{key}` is not a range [lo, hi]",
                            c["id"]
                        ));
                    }
                },
                None => (
                    found.and_then(serde_json::Value::as_f64).ok_or_else(|| {
                        format!("paper.json: check {}: no number at `{key}`", c["id"])
                    })?,
                    None,
                ),
            };
            let tolerance = match half {
                Some(h) => h,
                None => c
                    .get("tolerance")
                    .and_then(serde_json::Value::as_f64)
                    .filter(|t| t.is_finite() && *t >= 0.0)
                    .ok_or_else(|| {
                        format!("paper.json: check {}: tolerance >= 0 missing", c["id"])
                    })?,
            };
            let beyond = match c.get("compare").map(|v| v.as_str()) {
                None | Some(Some("within")) => false,
                Some(Some("beyond")) => true,
                Some(other) => {
                    return Err(format!(
                        "paper.json: check {}: compare = {other:?}, allowed \"within\" (the default) or \"beyond\"",
                        c["id"]
                    ));
                }
            };
            if beyond && half.is_some() {
                return Err(format!(
                    "paper.json: check {}: a range is compared within, not beyond",
                    c["id"]
                ));
            }
            Ok(Check {
                id: text("id")?,
                quantity: text("quantity")?,
                case: text("case")?,
                observable: text("observable")?,
                paper,
                tolerance,
                beyond,
                differs: c
                    .get("differs")
                    .and_then(|s| s.as_str())
                    .map(str::to_string),
                differs_value: c.get("differs_value").and_then(serde_json::Value::as_f64),
                source: text("source")?,
            })
        })
        .collect()
}

/// A value read from a run, or why there is none.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Observed {
    /// The value.
    pub value: Option<f64>,
    /// Its uncertainty.
    pub uncertainty: Option<f64>,
    /// Why there is no value.
    pub missing: Option<String>,
}

impl Observed {
    /// A value with an optional uncertainty.
    pub fn of(value: f64, uncertainty: Option<f64>) -> Self {
        Self {
            value: Some(value),
            uncertainty,
            missing: None,
        }
    }

    /// No value, and why.
    pub fn none(why: impl Into<String>) -> Self {
        Self {
            value: None,
            uncertainty: None,
            missing: Some(why.into()),
        }
    }
}

/// The observables [`observe_run`] reads.
pub const OBSERVABLES: [&str; 12] = [
    "r_eq",
    "m_o",
    "settle_time",
    "period",
    "amplitude",
    "events_per_cycle",
    "limit_cycle",
    "fixed_point",
    "precessing",
    "r_o_max",
    "lam1_max_end",
    "lam1_min_end",
];

/// The observables read at a time: `r_o_at:T`, `angle_at:T`, `m_o_at:T`,
/// `u_max_at:T`, `f_r_at:T`, `defects_at:T`, `events_by:T`; and over the
/// run's last W time units: `f_r_spread:W` (the largest minus the smallest
/// wall-ward force there: 0 for a steady force). Each takes a number after
/// the colon.
pub const TIMED: [&str; 8] = [
    "r_o_at:",
    "angle_at:",
    "m_o_at:",
    "u_max_at:",
    "f_r_at:",
    "defects_at:",
    "events_by:",
    "f_r_spread:",
];

/// The force on the object along the outward radius through its centre
/// (the wall-ward force), or why a frame has none.
fn wall_ward_force(r: &ObjectRow) -> Result<f64, &'static str> {
    match (r.f_x, r.f_y) {
        (Some(fx), Some(fy)) if r.r > 0.0 => Ok((fx * r.x + fy * r.y) / r.r),
        (Some(_), Some(_)) => Err("the object is at the centre: no radial direction"),
        _ => Err("the object table has no force (no /object messages)"),
    }
}

/// Observable `name` of the run folder `dir`, from its `summary` table
/// (its last row: the window that ends the run; the outcome's numbers: `r_eq` with its drift, `m_o`, `settle_time`,
/// `period` and `amplitude` with their spread over settled cycles,
/// `events_per_cycle`, `limit_cycle`, `fixed_point` and `precessing`: 1 if
/// the run is labelled so, else 0) and its `object` table (`r_o_max`: the largest r_o of
/// the run, `lam1_max_end` and `lam1_min_end`: the largest and smallest
/// lam1 of its last frame (lam1 = 1/2 everywhere: isotropic), `r_o_at:T`:
/// r_o at the frame nearest time T, within 1, `angle_at:T` the polar angle
/// of the object's centre folded by the mirrors x -> -x and y -> -y
/// (atan2(|y|, |x|) in degrees, 0 to 90: in the square 0 is a face's
/// centre and 45 a corner, in the ellipse 0 the end of the major axis and
/// 90 of the minor), `m_o_at:T` its m_o,
/// `u_max_at:T` its largest fluid speed, `f_r_at:T` the force on the
/// object along the outward radius, `defects_at:T` the number of +-1/2
/// defects in the bulk, `f_r_spread:W` the range of that force over the
/// frames of the run's last W time units) and its `events` table (`events_by:T`: the number
/// of defect events at times up to T).
pub fn observe_run(name: &str, dir: &Path) -> Result<Observed, AnalyzeError> {
    if let Some((what, t)) = TIMED
        .iter()
        .find_map(|p| name.strip_prefix(p).map(|t| (*p, t)))
    {
        let t: f64 = t.parse().map_err(|_| {
            AnalyzeError::Observable(format!("`{name}`: not a number after the colon"))
        })?;
        let (rows, _) = read_table::<ObjectRow>(&table_path::<ObjectRow>(dir))?;
        if what == "f_r_spread:" {
            let Some(last) = rows.last() else {
                return Ok(Observed::none("the object table is empty"));
            };
            if !(t > 0.0 && t.is_finite()) || rows[0].t > last.t - t {
                return Ok(Observed::none(format!(
                    "the run's frames span {} to {}: no window of {t} at its end",
                    rows[0].t, last.t
                )));
            }
            let mut range = (f64::INFINITY, f64::NEG_INFINITY);
            for r in rows.iter().filter(|r| r.t >= last.t - t) {
                match wall_ward_force(r) {
                    Ok(f) => range = (range.0.min(f), range.1.max(f)),
                    Err(why) => return Ok(Observed::none(format!("t = {}: {why}", r.t))),
                }
            }
            return Ok(Observed::of(range.1 - range.0, None));
        }
        if what == "events_by:" {
            // counted only where the run's frames reach T
            if rows.last().is_none_or(|r| r.t < t - 1.0) {
                return Ok(Observed::none(format!("the run does not reach t = {t}")));
            }
            let (events, _) = read_table::<EventRow>(&table_path::<EventRow>(dir))?;
            let n = events.iter().filter(|e| e.t <= t).count();
            return Ok(Observed::of(n as f64, None));
        }
        return Ok(
            match rows
                .iter()
                .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            {
                Some(r) if (r.t - t).abs() <= 1.0 => match what {
                    "r_o_at:" => Observed::of(r.r, None),
                    "angle_at:" if r.r == 0.0 => {
                        Observed::none("the object is at the centre: no polar angle")
                    }
                    "angle_at:" => Observed::of(r.y.abs().atan2(r.x.abs()).to_degrees(), None),
                    "m_o_at:" => Observed::of(r.m_o, None),
                    "u_max_at:" => Observed::of(r.u_max, None),
                    "defects_at:" => Observed::of(f64::from(r.n_plus + r.n_minus), None),
                    _ => match wall_ward_force(r) {
                        Ok(f) => Observed::of(f, None),
                        Err(why) => Observed::none(why),
                    },
                },
                _ => Observed::none(format!("the run has no frame within 1 of t = {t}")),
            },
        );
    }
    if ["r_o_max", "lam1_max_end", "lam1_min_end"].contains(&name) {
        let (rows, _) = read_table::<ObjectRow>(&table_path::<ObjectRow>(dir))?;
        let Some(last) = rows.last() else {
            return Ok(Observed::none("the object table is empty"));
        };
        return Ok(Observed::of(
            match name {
                "r_o_max" => rows.iter().map(|r| r.r).fold(f64::MIN, f64::max),
                "lam1_max_end" => last.lam1_max,
                _ => last.lam1_min,
            },
            None,
        ));
    }
    // a ramped run is analysed in windows: the outcome is the last one's
    let (rows, _) = read_table::<SummaryRow>(&table_path::<SummaryRow>(dir))?;
    let Some(s) = rows.last() else {
        return Ok(Observed::none("the summary table is empty"));
    };
    let label = &s.label;
    let pick = |v: Option<f64>, u: Option<f64>| match v {
        Some(v) => Observed::of(v, u),
        None => Observed::none(format!("the run is labelled {label}")),
    };
    Ok(match name {
        "r_eq" => pick(s.r_eq, s.r_eq_drift.map(f64::abs)),
        "m_o" => pick(s.m_o, None),
        "settle_time" => pick(s.settle_time, None),
        "period" => pick(s.period, s.period_std),
        "amplitude" => pick(s.amplitude, s.amplitude_std),
        "events_per_cycle" => pick(s.events_per_cycle, None),
        "limit_cycle" | "fixed_point" | "precessing" => {
            Observed::of(f64::from(u8::from(label == name)), None)
        }
        other => {
            return Err(AnalyzeError::Observable(format!(
                "unknown observable `{other}` (known: {})",
                OBSERVABLES.join(", ")
            )));
        }
    })
}

/// The row of `check` given what was observed.
pub fn row(check: &Check, observed: &Observed) -> ValidationRow {
    // v passes against k: within the tolerance, or beyond it for `beyond`
    let known = |v: f64, k: f64| ((v - k).abs() <= check.tolerance) != check.beyond;
    let (status, note) = match observed.value {
        None => ("missing", observed.missing.clone()),
        Some(v) if known(v, check.paper) => ("pass", None),
        Some(v) => match (&check.differs, check.differs_value) {
            (Some(why), None) => ("differs", Some(why.clone())),
            (Some(why), Some(k)) if known(v, k) => ("differs", Some(why.clone())),
            (Some(_), Some(k)) => (
                "fail",
                Some(format!(
                    "neither the paper's value nor this code's known {k}"
                )),
            ),
            (None, _) => ("fail", None),
        },
    };
    ValidationRow {
        id: check.id.clone(),
        quantity: check.quantity.clone(),
        case_id: check.case.clone(),
        paper: check.paper,
        ours: observed.value,
        uncertainty: observed.uncertainty,
        tolerance: check.tolerance,
        compare: if check.beyond { "beyond" } else { "within" }.into(),
        status: status.into(),
        note,
        source: check.source.clone(),
    }
}

/// `v` to 9 decimals, without the float noise of a computed middle or half
/// width (0.025000000000000022 is 0.025).
pub fn short(v: f64) -> String {
    format!("{}", (v * 1e9).round() / 1e9)
}

/// A row's tolerance as the table prints it: `> t` for a check that passes
/// beyond it (its `compare` is `beyond`).
fn tolerance(r: &ValidationRow) -> String {
    match r.compare.as_str() {
        "beyond" => format!("> {}", short(r.tolerance)),
        _ => short(r.tolerance),
    }
}

/// The table as Markdown, one row per check.
pub fn markdown(rows: &[ValidationRow]) -> String {
    let mut s = String::from(
        "| check | quantity | case | paper | ours | +- | tolerance | verdict | note | source |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    let num = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.6}"));
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | **{}** | {} | {} |\n",
            r.id,
            r.quantity,
            r.case_id,
            short(r.paper),
            num(r.ours),
            r.uncertainty.map_or("".to_string(), |u| format!("{u:.2e}")),
            tolerance(r),
            r.status,
            r.note.as_deref().unwrap_or(""),
            r.source.replace('|', "\\|"),
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The timed observables read the frame nearest T (within 1): r_o, m_o
    /// and the largest fluid speed of the run's own object table.
    #[test]
    fn timed_observables_read_the_nearest_frame() {
        use activenem_schemas::tables::{TableMeta, write_table};
        let dir = tempfile::tempdir().unwrap();
        let row = |frame: u64, r: f64, m_o: f64, u_max: f64| ObjectRow {
            frame,
            t: frame as f64,
            x: r,
            y: 0.0,
            r,
            u_x: 0.0,
            u_y: 0.0,
            omega: 0.0,
            m_o,
            m_wall: 1.0,
            lam1_max: 0.1,
            lam1_min: 0.0,
            u_max,
            n_plus: 0,
            n_minus: 0,
            n_other: 0,
            f_x: Some(2.0 * r),
            f_y: Some(0.0),
        };
        let mut rows = [
            row(0, 0.3, 1.0, 0.01),
            row(1, 0.4, 0.5, 0.02),
            row(2, 0.5, 0.0, 0.03),
        ];
        (rows[1].n_plus, rows[1].n_minus) = (2, 3);
        rows[2].lam1_min = 0.02;
        // frame 1 at polar angle -120 degrees, its force still 2 r outward
        let (sin, cos) = (-120f64).to_radians().sin_cos();
        (rows[1].x, rows[1].y) = (0.4 * cos, 0.4 * sin);
        (rows[1].f_x, rows[1].f_y) = (Some(0.8 * cos), Some(0.8 * sin));
        write_table(
            &table_path::<ObjectRow>(dir.path()),
            &rows,
            &TableMeta::new("", ""),
        )
        .unwrap();
        let event = |t: f64| EventRow {
            t,
            frame: Some(t.ceil() as u64),
            kind: "pair_formation".into(),
            place: "bulk".into(),
            track_a: Some(1),
            track_b: Some(2),
            x: 0.0,
            y: 0.0,
            dm_o: 0.0,
            dm_wall: 0.0,
            balanced: true,
            travel: None,
            why: None,
            t_before: Some(t - 1.0),
        };
        write_table(
            &table_path::<EventRow>(dir.path()),
            &[event(0.5), event(1.5), event(2.0)],
            &TableMeta::new("", ""),
        )
        .unwrap();
        let value = |name: &str| observe_run(name, dir.path()).unwrap().value;
        assert_eq!(value("u_max_at:1"), Some(0.02));
        assert_eq!(value("u_max_at:1.4"), Some(0.02));
        assert_eq!(value("r_o_at:2"), Some(0.5));
        assert_eq!(value("m_o_at:0"), Some(1.0));
        // f = (2 r, 0) at x_o = (r, 0): radial force 2 r
        assert_eq!(value("f_r_at:2"), Some(1.0));
        // the run's largest r_o; its last frame's largest and smallest lam1
        assert_eq!(value("r_o_max"), Some(0.5));
        assert_eq!(value("lam1_max_end"), Some(0.1));
        assert_eq!(value("lam1_min_end"), Some(0.02));
        // the polar angle folded by the two mirrors: -120 degrees is 60
        assert!((value("angle_at:1").unwrap() - 60.0).abs() < 1e-12);
        assert_eq!(value("angle_at:2"), Some(0.0));
        let far = observe_run("u_max_at:5", dir.path()).unwrap();
        assert_eq!(far.value, None);
        assert!(far.missing.unwrap().contains("no frame within 1 of t = 5"));
        // the bulk's +-1/2 defects of the frame; the events up to T, T
        // included
        assert_eq!(value("defects_at:1"), Some(5.0));
        assert_eq!(value("defects_at:2"), Some(0.0));
        assert_eq!(value("events_by:1"), Some(1.0));
        assert_eq!(value("events_by:2"), Some(3.0));
        let beyond = observe_run("events_by:4", dir.path()).unwrap();
        assert_eq!(beyond.value, None);
        assert!(beyond.missing.unwrap().contains("does not reach t = 4"));
        // the force's range over the last W: frames 1 and 2 (0.8, 1.0) for
        // W = 1, all three (0.6 to 1.0) for W = 2; no window longer than
        // the run
        let spread = |w: &str| value(&format!("f_r_spread:{w}")).unwrap();
        assert!((spread("1") - 0.2).abs() < 1e-12);
        assert!((spread("2") - 0.4).abs() < 1e-12);
        let long = observe_run("f_r_spread:3", dir.path()).unwrap();
        assert_eq!(long.value, None);
        assert!(long.missing.unwrap().contains("no window of 3"));
    }

    /// Every check of paper.json reads: a known observable, a paper value
    /// found at its key (so no number is typed twice), a source.
    #[test]
    fn every_check_of_the_reference_file_is_complete() {
        let c = checks().unwrap();
        assert!(c.len() >= 6, "{c:?}");
        for k in &c {
            assert!(
                OBSERVABLES.contains(&k.observable.as_str())
                    || k.observable == "aligned_r_eq"
                    || TIMED.iter().any(|p| k
                        .observable
                        .strip_prefix(p)
                        .is_some_and(|t| t.parse::<f64>().is_ok())),
                "{k:?}"
            );
            assert!(!k.source.is_empty() && k.paper.is_finite(), "{k:?}");
        }
        let r_eq = c.iter().find(|k| k.id == "fixed_point.r_eq").unwrap();
        assert_eq!(r_eq.paper, 0.85527);
        // a range: [0.815, 0.865] is 0.84 +- 0.025
        let a0 = c.iter().find(|k| k.id == "alpha_to_0.r_o").unwrap();
        assert!((a0.paper - 0.84).abs() < 1e-12 && (a0.tolerance - 0.025).abs() < 1e-12);
    }

    /// A ramped run's summary has a row per window: the outcome is the
    /// last window's (the first, still on the ramp, is transient).
    #[test]
    fn the_outcome_of_a_windowed_run_is_its_last_windows() {
        use activenem_schemas::tables::{TableMeta, write_table};
        let dir = tempfile::tempdir().unwrap();
        let row = |label: &str, start: f64, period: Option<f64>| SummaryRow {
            run: "r".into(),
            container: "circle:2".into(),
            alpha: 5.0,
            beta: 0.5,
            zeta: 0.7,
            d_t: 0.01,
            d_r: 0.02,
            x0: 0.1,
            y0: 0.0,
            label: label.into(),
            window_start: start,
            window_end: start + 500.0,
            period,
            period_std: period.map(|_| 1.25),
            amplitude: None,
            amplitude_std: None,
            r_eq: None,
            r_eq_drift: None,
            m_o: Some(0.0),
            settle_time: None,
            events_per_cycle: None,
            evidence: String::new(),
        };
        let rows = [
            row("transient", 0.0, None),
            row("limit_cycle", 500.0, Some(437.95)),
        ];
        write_table(
            &table_path::<SummaryRow>(dir.path()),
            &rows,
            &TableMeta::new("", ""),
        )
        .unwrap();
        assert_eq!(
            observe_run("limit_cycle", dir.path()).unwrap(),
            Observed::of(1.0, None)
        );
        assert_eq!(
            observe_run("period", dir.path()).unwrap(),
            Observed::of(437.95, Some(1.25))
        );
        assert!(matches!(
            observe_run("speed", dir.path()),
            Err(AnalyzeError::Observable(_))
        ));
    }

    /// Verdicts: within the tolerance passes, beyond it fails, or differs
    /// when the check says why, and a missing value says why it is missing.
    #[test]
    fn verdicts_follow_the_tolerance() {
        let mut k = Check {
            id: "x".into(),
            quantity: "q".into(),
            case: "c".into(),
            observable: "r_eq".into(),
            paper: 1.0,
            tolerance: 0.01,
            beyond: false,
            differs: None,
            differs_value: None,
            source: "s".into(),
        };
        assert_eq!(row(&k, &Observed::of(1.009, None)).status, "pass");
        assert_eq!(row(&k, &Observed::of(1.011, None)).status, "fail");
        k.differs = Some("known".into());
        let r = row(&k, &Observed::of(1.011, None));
        assert_eq!(
            (r.status.as_str(), r.note.as_deref()),
            ("differs", Some("known"))
        );
        k.differs_value = Some(1.05);
        assert_eq!(row(&k, &Observed::of(1.055, None)).status, "differs");
        assert_eq!(row(&k, &Observed::of(1.2, None)).status, "fail");
        let r = row(&k, &Observed::none("labelled chaotic"));
        assert_eq!(
            (r.status.as_str(), r.note.as_deref()),
            ("missing", Some("labelled chaotic"))
        );
        // beyond: the paper says the value is not its number (an unsteady
        // force's spread is not 0)
        let k = Check {
            paper: 0.0,
            beyond: true,
            differs: None,
            differs_value: None,
            ..k
        };
        assert_eq!(row(&k, &Observed::of(0.5, None)).status, "pass");
        assert_eq!(row(&k, &Observed::of(0.005, None)).status, "fail");
        let r = row(&k, &Observed::of(0.5, None));
        assert_eq!(r.compare, "beyond");
        assert!(markdown(&[r]).contains("| > 0.01 |"));
    }
}
