//! Small numerical tools on sampled signals: moments, straight-line fits,
//! principal axes, mean crossings with hysteresis, refined peaks.

/// Mean of the finite values (NaN if none).
pub fn mean(v: &[f64]) -> f64 {
    let (s, n) = v
        .iter()
        .filter(|x| x.is_finite())
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

/// Sample standard deviation of the finite values (0 for fewer than two).
pub fn std_dev(v: &[f64]) -> f64 {
    let m = mean(v);
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.len() < 2 {
        return 0.0;
    }
    (f.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (f.len() - 1) as f64).sqrt()
}

/// Median of the finite values (NaN if none).
pub fn median(v: &[f64]) -> f64 {
    let mut f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        return f64::NAN;
    }
    f.sort_by(f64::total_cmp);
    let n = f.len();
    if n % 2 == 1 {
        f[n / 2]
    } else {
        0.5 * (f[n / 2 - 1] + f[n / 2])
    }
}

/// Largest finite value (NaN if none).
pub fn max_finite(v: &[f64]) -> f64 {
    v.iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::max)
}

/// Smallest finite value (NaN if none).
pub fn min_finite(v: &[f64]) -> f64 {
    v.iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::NAN, f64::min)
}

/// Least-squares line `v = a + b t`: returns `(a, b)`; `b = 0` when the
/// times do not vary.
pub fn line_fit(t: &[f64], v: &[f64]) -> (f64, f64) {
    let tm = mean(t);
    let vm = mean(v);
    let (mut stt, mut stv) = (0.0, 0.0);
    for (ti, vi) in t.iter().zip(v) {
        stt += (ti - tm).powi(2);
        stv += (ti - tm) * (vi - vm);
    }
    let b = if stt > 0.0 { stv / stt } else { 0.0 };
    (vm - b * tm, b)
}

/// Principal axes of the points `(x, y)` about their mean: the unit
/// direction of largest variance, and the variances along it and across.
pub fn principal_axis(x: &[f64], y: &[f64]) -> ([f64; 2], f64, f64) {
    let (mx, my) = (mean(x), mean(y));
    let n = x.len().max(1) as f64;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (xi, yi) in x.iter().zip(y) {
        let (dx, dy) = (xi - mx, yi - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let (sxx, sxy, syy) = (sxx / n, sxy / n, syy / n);
    let tr = sxx + syy;
    let disc = ((sxx - syy).powi(2) / 4.0 + sxy * sxy).sqrt();
    let (l1, l2) = (tr / 2.0 + disc, tr / 2.0 - disc);
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let mut e = [theta.cos(), theta.sin()];
    // Deterministic sign: the axis points into x >= 0 (or y > 0 on x = 0).
    if e[0] < 0.0 || (e[0] == 0.0 && e[1] < 0.0) {
        e = [-e[0], -e[1]];
    }
    (e, l1, l2.max(0.0))
}

/// Times where `v` crosses `level` upward, with hysteresis `h`: a crossing
/// counts once the signal has gone from below `level - h` to above
/// `level + h`. Each time is the root of a straight line fitted to the
/// samples in that band (so noise averages out).
pub fn upward_crossings(t: &[f64], v: &[f64], level: f64, h: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut last_low: Option<usize> = None;
    let mut armed = false;
    for i in 0..v.len() {
        if !v[i].is_finite() {
            continue;
        }
        if v[i] < level - h {
            last_low = Some(i);
            armed = true;
        } else if v[i] > level + h && armed {
            let lo = last_low.unwrap_or(0);
            let (a, b) = line_fit(&t[lo..=i], &v[lo..=i]);
            let root = if b > 0.0 {
                ((level - a) / b).clamp(t[lo], t[i])
            } else {
                0.5 * (t[lo] + t[i])
            };
            out.push(root);
            armed = false;
        }
    }
    out
}

/// The largest value of `v` over `t0 <= t < t1` (`t` sorted ascending),
/// refined by a least-squares
/// parabola through the samples within `half_width` of the largest sample:
/// returns `(time, value)`, or `None` without samples there.
pub fn refined_max(t: &[f64], v: &[f64], t0: f64, t1: f64, half_width: f64) -> Option<(f64, f64)> {
    // `t` is sorted: the cycle's samples are a contiguous range.
    let (lo, hi) = (
        t.partition_point(|&x| x < t0),
        t.partition_point(|&x| x < t1),
    );
    let idx: Vec<usize> = (lo..hi).filter(|&i| v[i].is_finite()).collect();
    // Centre on the largest local mean (over a third of the half width), so
    // that one noisy sample does not pull the fit off the peak. Two
    // pointers keep this linear in the number of samples.
    let w = half_width / 3.0;
    let (mut a, mut b, mut sum) = (0usize, 0usize, 0.0f64);
    let smooth: Vec<f64> = idx
        .iter()
        .map(|&i| {
            while b < idx.len() && t[idx[b]] <= t[i] + w {
                sum += v[idx[b]];
                b += 1;
            }
            while t[idx[a]] < t[i] - w {
                sum -= v[idx[a]];
                a += 1;
            }
            sum / (b - a) as f64
        })
        .collect();
    let best = (0..idx.len()).max_by(|&a, &b| smooth[a].total_cmp(&smooth[b]))?;
    let imax = idx[best];
    let (tc, vc) = (t[imax], smooth[best]);
    let near: Vec<usize> = idx
        .iter()
        .copied()
        .filter(|&i| (t[i] - tc).abs() <= half_width)
        .collect();
    if near.len() < 5 {
        return Some((tc, vc));
    }
    // Fit v = c0 + c1 s + c2 s^2 with s = t - tc by the normal equations.
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for &i in &near {
        let s = t[i] - tc;
        let p = [1.0, s, s * s];
        for a in 0..3 {
            for b in 0..3 {
                m[a][b] += p[a] * p[b];
            }
            r[a] += p[a] * v[i];
        }
    }
    let c = solve3(m, r)?;
    if c[2] >= 0.0 {
        return Some((tc, vc));
    }
    let s = (-c[1] / (2.0 * c[2])).clamp(-half_width, half_width);
    Some((tc + s, c[0] + c[1] * s + c[2] * s * s))
}

/// Solves a 3x3 system by Gaussian elimination with partial pivoting.
fn solve3(mut m: [[f64; 3]; 3], mut r: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let piv = (col..3).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[piv][col].abs() < 1e-300 {
            return None;
        }
        m.swap(col, piv);
        r.swap(col, piv);
        for row in col + 1..3 {
            let f = m[row][col] / m[col][col];
            let pivot_row = m[col];
            for (a, b) in m[row].iter_mut().zip(pivot_row.iter()).skip(col) {
                *a -= f * b;
            }
            r[row] -= f * r[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let s: f64 = (row + 1..3).map(|k| m[row][k] * x[k]).sum();
        x[row] = (r[row] - s) / m[row][row];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossings_of_a_sine() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 0.1).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|t| (t * std::f64::consts::TAU / 10.0).sin())
            .collect();
        let c = upward_crossings(&t, &v, 0.0, 0.3);
        assert_eq!(c.len(), 9);
        for (k, ck) in c.iter().enumerate() {
            assert!((ck - 10.0 * (k + 1) as f64).abs() < 1e-2, "{ck}");
        }
    }

    #[test]
    fn parabola_peak() {
        let t: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let v: Vec<f64> = t.iter().map(|t| 2.0 - (t - 40.3).powi(2) / 100.0).collect();
        let (tp, vp) = refined_max(&t, &v, 0.0, 100.0, 10.0).unwrap();
        assert!((tp - 40.3).abs() < 1e-9 && (vp - 2.0).abs() < 1e-12);
    }

    #[test]
    fn axis_of_a_diagonal() {
        let x: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let (e, l1, l2) = principal_axis(&x, &x);
        assert!((e[0] - e[1]).abs() < 1e-12 && l1 > 0.0 && l2 < 1e-9);
    }
}
