//! The free-decay oracle shared by `oracles_beam.rs` and
//! `oracles_traffic.rs`: damping ratio and frequency of a damped sinusoid
//! from its extrema.

use std::f64::consts::PI;

/// Damping ratio and undamped circular frequency (rad/s) of a damped
/// sinusoid plus a constant, sampled at `dt`, from its extrema in `[t0, t1]`.
///
/// For `y = s + C e^(−σt) cos(ω_d t − φ)` the extrema fall every half damped
/// period and `|e_k − s| ∝ e^(−σ t_k)`, so the peak-to-peak differences
/// `d_k = |e_(k+1) − e_k|` satisfy `ln d_k = const − k δ/2` exactly whatever `s`:
/// the static offset drops out. δ (log decrement per cycle) and T_d come from
/// least-squares lines through `ln d_k` and `t_k` against k; then
/// `ξ = δ/√(4π² + δ²)` and `ω = 2π/(T_d √(1 − ξ²))`.
pub fn log_decrement(y: &[f64], dt: f64, t0: f64, t1: f64) -> (f64, f64) {
    let (i0, i1) = ((t0 / dt) as usize, ((t1 / dt) as usize).min(y.len() - 1));
    let mut ext = Vec::new(); // (time, value) of each extremum, parabola-refined
    for i in i0.max(1)..i1 {
        let (a, b, c) = (y[i - 1], y[i], y[i + 1]);
        if (b - a) * (c - b) < 0.0 {
            let den = a - 2.0 * b + c;
            let off = 0.5 * (a - c) / den;
            ext.push(((i as f64 + 1.0 + off) * dt, b - 0.25 * (a - c) * off));
        }
    }
    let d: Vec<(f64, f64)> = ext
        .windows(2)
        .map(|w| (w[0].0, (w[1].1 - w[0].1).abs().ln()))
        .collect();
    assert!(
        d.len() >= 10,
        "only {} extrema in [{t0}, {t1}] s",
        ext.len()
    );
    let n = d.len() as f64;
    let km = (n - 1.0) / 2.0;
    let sxx: f64 = (0..d.len()).map(|k| (k as f64 - km).powi(2)).sum();
    let slope = |f: &dyn Fn(&(f64, f64)) -> f64| -> f64 {
        let m = d.iter().map(f).sum::<f64>() / n;
        d.iter()
            .enumerate()
            .map(|(k, v)| (k as f64 - km) * (f(v) - m))
            .sum::<f64>()
            / sxx
    };
    let delta = -2.0 * slope(&|v| v.1);
    let td = 2.0 * slope(&|v| v.0);
    let xi = delta / (4.0 * PI * PI + delta * delta).sqrt();
    (xi, 2.0 * PI / (td * (1.0 - xi * xi).sqrt()))
}
