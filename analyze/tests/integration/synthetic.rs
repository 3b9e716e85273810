//! The per-run analysis on synthetic trajectories with known answers.

use super::common_synth;

use activenem_analyze::{AnalyzeParams, Outcome, RunSeries, analyze_series};
use common_synth::*;
use std::f64::consts::TAU;

fn p() -> AnalyzeParams {
    AnalyzeParams::default()
}

#[test]
fn limit_cycle_period_and_amplitude_with_noise() {
    for (period, amp, angle, sigma, seed) in [
        (300.0, 0.7, 0.0, 0.01, 1),
        (230.0, 0.55, 0.6, 0.02, 2),
        (410.0, 0.8, 2.2, 0.005, 3),
    ] {
        let s = oscillation(period, amp, angle, sigma, 9000.0, 1.0, seed);
        let a = analyze_series(&s, &[], None, &p());
        println!("T {period} A {amp}: {a:?}");
        assert_eq!(a.label, Outcome::LimitCycle, "{}", a.evidence);
        let (t, ts) = (a.period.unwrap(), a.period_std.unwrap());
        let (am, ams) = (a.amplitude.unwrap(), a.amplitude_std.unwrap());
        println!(
            "  period {t:.4} ± {ts:.4} (err {:.4}), amplitude {am:.5} ± {ams:.5} (err {:.5}), {} cycles",
            t - period,
            am - amp,
            a.cycles
        );
        // The stated uncertainty (std over cycles) covers the truth.
        assert!(
            (t - period).abs() <= 2.0 * ts,
            "period {t} ± {ts} vs {period}"
        );
        assert!(
            (am - amp).abs() <= 2.0 * ams,
            "amplitude {am} ± {ams} vs {amp}"
        );
        // And it is small: a fraction of a percent.
        assert!(ts < 0.01 * period && ams < 0.02 * amp);
        // The axis is found.
        let dot = (a.axis[0] * angle.cos() + a.axis[1] * angle.sin()).abs();
        assert!(dot > 0.999, "axis {:?}", a.axis);
        assert!(a.settle_time.unwrap() < 0.1 * 9000.0);
        assert_eq!(a.events_per_cycle, Some(0.0));
    }
}

#[test]
fn limit_cycle_after_a_chaotic_start_settles_late() {
    let chaos = logistic_trajectory(3000.0, 1.0, 15.0);
    let osc = oscillation(300.0, 0.7, 0.0, 0.0, 6000.0, 1.0, 7);
    let mut s = RunSeries::default();
    // Join: chaos up to t = 3000, then the oscillation from its phase 0.
    for i in 0..chaos.len() {
        s.t.push(chaos.t[i]);
        s.x.push(chaos.x[i]);
        s.y.push(chaos.y[i]);
    }
    for i in 1..osc.len() {
        s.t.push(3000.0 + osc.t[i]);
        s.x.push(osc.x[i]);
        s.y.push(osc.y[i]);
    }
    let s = RunSeries::from_positions(s.t, s.x, s.y);
    // Events: two per cycle during the oscillation.
    let events: Vec<f64> = (0..40).map(|k| 3000.0 + 75.0 + 150.0 * k as f64).collect();
    let a = analyze_series(&s, &events, None, &p());
    println!("{a:?}");
    assert_eq!(a.label, Outcome::LimitCycle, "{}", a.evidence);
    let settle = a.settle_time.unwrap();
    assert!((2900.0..3400.0).contains(&settle), "settled at {settle}");
    assert!((a.events_per_cycle.unwrap() - 2.0).abs() < 0.2);
}

#[test]
fn damped_approach_is_a_fixed_point() {
    let s = damped_approach(0.3, 0.855, 150.0, 4000.0, 1.0);
    let a = analyze_series(&s, &[], None, &p());
    println!("{a:?}");
    assert_eq!(a.label, Outcome::FixedPoint, "{}", a.evidence);
    assert!((a.r_eq.unwrap() - 0.855).abs() < 1e-4);
    assert!(a.r_eq_drift.unwrap().abs() < 1e-4);
    assert_eq!(a.m_o, Some(1.0));
    let settle = a.settle_time.unwrap();
    assert!(settle > 300.0 && settle < 2000.0, "settled at {settle}");
}

/// A run that ends while the object still creeps in, as the fixed-point run
/// at the paper's resolution does (r_o = r_eq + 0.07 e^(-t/47), the decay
/// time measured there; 2.7e-3 of drift over the last half, 1.2e-4 left at
/// the end): the window test fails, the exponential-approach test
/// extrapolates r_eq.
#[test]
fn a_run_ending_during_the_exponential_approach_is_a_fixed_point() {
    let (r_eq, amp, tau) = (0.855, 0.07, 47.0);
    let t: Vec<f64> = (0..=300).map(|i| i as f64).collect();
    let x: Vec<f64> = t.iter().map(|t| -(r_eq + amp * (-t / tau).exp())).collect();
    let mut s = RunSeries::from_positions(t.clone(), x, vec![0.0; t.len()]);
    s.u_x = t.iter().map(|t| amp / tau * (-t / tau).exp()).collect();
    s.u_y = vec![0.0; t.len()];
    let r = s.r();
    let n = r.len();
    assert!((r[n - 1] - r[n / 2]).abs() > p().r_tol, "not a late start");
    let a = analyze_series(&s, &[], None, &p());
    println!("{a:?}");
    assert_eq!(a.label, Outcome::FixedPoint, "{}", a.evidence);
    let found = a.r_eq.unwrap();
    assert!((found - r_eq).abs() < 1e-9, "r_eq {found}");
    assert!((a.r_eq_drift.unwrap() - (r_eq - r[n - 1])).abs() < 1e-9);
    // Still moving at a constant speed below speed_tol: not a fixed point.
    let slow = RunSeries::from_positions(
        (0..2000).map(|i| i as f64).collect(),
        (0..2000).map(|i| 0.5 + 1e-5 * i as f64).collect(),
        vec![0.0; 2000],
    );
    let b = analyze_series(&slow, &[], None, &p());
    assert_ne!(b.label, Outcome::FixedPoint, "{}", b.evidence);
}

#[test]
fn logistic_and_lorenz_are_chaotic() {
    let s = logistic_trajectory(6000.0, 1.0, 20.0);
    let a = analyze_series(&s, &[], None, &p());
    println!("logistic: {a:?}");
    assert_eq!(a.label, Outcome::Chaotic, "{}", a.evidence);
    let s = lorenz_trajectory(6000.0, 1.0, 10.0);
    let a = analyze_series(&s, &[], None, &p());
    println!("lorenz: {a:?}");
    assert_eq!(a.label, Outcome::Chaotic, "{}", a.evidence);
    assert!(a.period.is_none() && a.r_eq.is_none());
}

#[test]
fn epicycle_is_precessing() {
    let (w1, w2) = (TAU / 400.0, -TAU / 90.0);
    let s = epicycle(0.6, 0.25, w1, w2, 8000.0, 1.0);
    let a = analyze_series(&s, &[], None, &p());
    println!("{a:?}");
    assert_eq!(a.label, Outcome::Precessing, "{}", a.evidence);
    let t_true = TAU / (w1 - w2);
    let (t, ts) = (a.period.unwrap(), a.period_std.unwrap());
    println!(
        "period {t} ± {ts} (true {t_true}); amplitude {:?}",
        a.amplitude
    );
    assert!((t - t_true).abs() <= (2.0 * ts).max(1e-3 * t_true));
    assert!((a.amplitude.unwrap() - 0.85).abs() < 2e-3);
}

#[test]
fn circular_orbit_is_precessing() {
    let s = epicycle(0.6, 0.0, TAU / 500.0, 0.0, 6000.0, 1.0);
    let a = analyze_series(&s, &[], None, &p());
    assert_eq!(a.label, Outcome::Precessing, "{}", a.evidence);
    assert!((a.period.unwrap() - 500.0).abs() < 1.0);
}

#[test]
fn too_short_runs_are_transient() {
    // 1.5 periods of an oscillation.
    let s = oscillation(300.0, 0.7, 0.0, 0.0, 450.0, 1.0, 4);
    let a = analyze_series(&s, &[], None, &p());
    assert_eq!(a.label, Outcome::Transient, "{}", a.evidence);
    // A handful of samples.
    let s = damped_approach(0.3, 0.855, 150.0, 10.0, 1.0);
    let a = analyze_series(&s, &[], None, &p());
    assert_eq!(a.label, Outcome::Transient, "{}", a.evidence);
    // Still approaching.
    let s = damped_approach(0.3, 0.855, 150.0, 300.0, 0.5);
    let a = analyze_series(&s, &[], None, &p());
    assert_eq!(a.label, Outcome::Transient, "{}", a.evidence);
    // Nothing at all.
    let a = analyze_series(&RunSeries::default(), &[], None, &p());
    assert_eq!(a.label, Outcome::Transient);
}

fn still(n: usize) -> RunSeries {
    let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut s = RunSeries::from_positions(t, vec![0.4; n], vec![0.1; n]);
    s.u_x = vec![0.0; n];
    s.u_y = vec![0.0; n];
    s
}

#[test]
fn isotropic_field() {
    let mut s = still(500);
    s.lam1_min = vec![0.4995; 500];
    s.lam1_max = vec![0.5; 500];
    s.u_max = vec![0.0; 500];
    let a = analyze_series(&s, &[], None, &p());
    assert_eq!(a.label, Outcome::Isotropic, "{}", a.evidence);
}

#[test]
fn no_flow_is_quiescent() {
    let mut s = still(500);
    s.u_max = vec![1e-9; 500];
    let a = analyze_series(&s, &[], None, &p());
    assert_eq!(a.label, Outcome::Quiescent, "{}", a.evidence);
    // With flow it is a fixed point instead, and without u recorded too.
    s.u_max = vec![0.05; 500];
    assert_eq!(
        analyze_series(&s, &[], None, &p()).label,
        Outcome::FixedPoint
    );
    s.u_max = vec![f64::NAN; 500];
    let a = analyze_series(&s, &[], None, &p());
    assert_eq!(a.label, Outcome::FixedPoint);
    assert!(a.evidence.contains("not recorded"));
}

#[test]
fn deterministic() {
    let s = oscillation(300.0, 0.7, 0.3, 0.01, 6000.0, 1.0, 9);
    let a = analyze_series(&s, &[], None, &p());
    let b = analyze_series(&s, &[], None, &p());
    assert_eq!(a, b);
}

#[test]
fn period_doubled_spirograph_is_precessing_with_the_double_period() {
    // r_o alternates between high and low peaks (every other pass reaches
    // the maximum), the direction precesses slowly; never near the centre.
    let n = 12001;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.5).collect();
    let r = |t: f64| 0.55 + 0.2 * (TAU * t / 100.0).cos() + 0.06 * (TAU * t / 200.0).cos();
    let th = |t: f64| TAU * t / 1500.0;
    let x = t.iter().map(|&t| r(t) * th(t).cos()).collect();
    let y = t.iter().map(|&t| r(t) * th(t).sin()).collect();
    let s = RunSeries::from_positions(t, x, y);
    let a = analyze_series(&s, &[], None, &p());
    println!("{a:?}");
    assert_eq!(a.label, Outcome::Precessing, "{}", a.evidence);
    assert!(a.evidence.contains("period doubled"), "{}", a.evidence);
    assert!((a.period.unwrap() - 200.0).abs() < 0.5, "{:?}", a.period);
    assert!(
        (a.amplitude.unwrap() - 0.81).abs() < 2e-3,
        "{:?}",
        a.amplitude
    );
}
