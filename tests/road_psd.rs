//! ISO 8608 profiles: G_d(n0) of every class against the standard's table,
//! the Welch PSD of a generated profile follows G_d(n), its variance equals
//! the closed form ∫ G_d dn = G_d(n0) n0² (1/n_min − 1/n_max), one seed is one
//! road anchored at x = 0, and roads from file interpolate with a continuous slope.

use driveby::physics::road::{RoadClass, RoadProfile, RoadSpec};
use realfft::RealFftPlanner;

/// One-sided Welch PSD (m³ = m²/(cycle/m)) with a Hann window and 50 % overlap.
fn welch(x: &[f64], dx: f64, seg: usize) -> (Vec<f64>, Vec<f64>) {
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(seg);
    let win: Vec<f64> = (0..seg)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / seg as f64).cos())
        .collect();
    let u: f64 = win.iter().map(|w| w * w).sum();
    let mut psd = vec![0.0; seg / 2 + 1];
    let mut count = 0;
    let mut start = 0;
    let mut buf = fft.make_input_vec();
    let mut spec = fft.make_output_vec();
    while start + seg <= x.len() {
        for i in 0..seg {
            buf[i] = x[start + i] * win[i];
        }
        fft.process(&mut buf, &mut spec).unwrap();
        for (p, z) in psd.iter_mut().zip(&spec) {
            *p += z.norm_sqr();
        }
        count += 1;
        start += seg / 2;
    }
    let scale = dx / (u * count as f64);
    for (k, p) in psd.iter_mut().enumerate() {
        *p *= scale * if k == 0 || k == seg / 2 { 1.0 } else { 2.0 };
    }
    let n: Vec<f64> = (0..=seg / 2)
        .map(|k| k as f64 / (seg as f64 * dx))
        .collect();
    (n, psd)
}

/// ISO 8608:2016 Table 1 (Annex C), geometric mean of G_d(n0) per class at
/// n0 = 0.1 cycle/m, in 1e-6 m³: written here from the standard, not from the
/// code's formula.
const ISO8608_GD_N0: [(RoadClass, f64); 8] = [
    (RoadClass::A, 16.0),
    (RoadClass::B, 64.0),
    (RoadClass::C, 256.0),
    (RoadClass::D, 1024.0),
    (RoadClass::E, 4096.0),
    (RoadClass::F, 16384.0),
    (RoadClass::G, 65536.0),
    (RoadClass::H, 262144.0),
];

#[test]
fn class_values_are_the_standards_table() {
    for (class, gd) in ISO8608_GD_N0 {
        let got = class.gd_n0();
        // Exact in decimal; 1e-12 leaves room for the power's rounding.
        assert!(
            (got - gd * 1e-6).abs() <= 1e-12 * gd * 1e-6,
            "{class:?}: G_d(n0) = {got} m³, ISO 8608 gives {gd}e-6"
        );
        let spec = RoadSpec {
            class: Some(class),
            ..Default::default()
        };
        assert!((spec.psd(0.1) - gd * 1e-6).abs() <= 1e-12 * gd * 1e-6);
        // w = 2: one decade up in n is two decades down in G_d.
        assert!((spec.psd(1.0) - gd * 1e-8).abs() <= 1e-12 * gd * 1e-8);
    }
}

#[test]
fn profile_psd_follows_iso8608_and_variance_is_closed_form() {
    for (class, seed) in [(RoadClass::A, 1u64), (RoadClass::B, 2), (RoadClass::D, 3)] {
        let spec = RoadSpec {
            class: Some(class),
            seed,
            ..Default::default()
        };
        // One whole period, so the sample variance is exactly Σ A_k²/2.
        let prof = RoadProfile::new(&spec);
        let (r, dx) = prof.samples().expect("a synthetic road");
        assert!((r.len() as f64 * dx - spec.period()).abs() < 1e-9);
        let var: f64 = r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64;
        // The closed form from the standard's table value (not the code's).
        let gd = ISO8608_GD_N0.iter().find(|(c, _)| *c == class).unwrap().1 * 1e-6;
        let want = gd * 0.1 * 0.1 * (1.0 / spec.n_min - 1.0 / spec.n_max);
        assert!(
            (var - want).abs() / want < 1e-6,
            "{class:?}: variance {var} vs closed form {want}"
        );

        // Welch with 50 m segments: average the ratio PSD/G_d in octave bands 0.1–9.5 cycle/m.
        let (n, psd) = welch(r, dx, (50.0 / dx) as usize);
        let mut lo: f64 = 0.1;
        while lo < 9.0 {
            let hi = (lo * 2.0).min(9.5); // below n_max = 10 cycle/m, where the synthesis stops
            let ratios: Vec<f64> = n
                .iter()
                .zip(&psd)
                .filter(|(f, _)| **f >= lo && **f < hi)
                .map(|(f, p)| p / spec.psd(*f))
                .collect();
            let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
            // Deterministic amplitudes, random phases: the band ratio scatters by a few %
            // (window leakage of the steep n⁻² spectrum raises the lowest band slightly).
            assert!(
                (mean - 1.0).abs() < 0.15,
                "{class:?} band {lo}-{hi}: PSD/G_d = {mean}"
            );
            lo = hi;
        }
    }
}

#[test]
fn profile_interpolation_is_smooth_and_slope_consistent() {
    let spec = RoadSpec {
        class: Some(RoadClass::A),
        seed: 9,
        ..Default::default()
    };
    let prof = RoadProfile::new(&spec);
    // Central difference of r matches the returned slope r', on both sides of
    // x = 0 and across the period's seam.
    let h = 1e-5;
    for i in 0..1000 {
        let x = -119.0 + i as f64 * 0.317;
        let (_, d) = prof.eval(x);
        let fd = (prof.eval(x + h).0 - prof.eval(x - h).0) / (2.0 * h);
        assert!(
            (d - fd).abs() < 1e-4 * (1.0 + d.abs()),
            "x = {x}: slope {d} vs finite difference {fd}"
        );
    }
    assert_eq!(RoadProfile::smooth().eval(3.0), (0.0, 0.0));
}

/// One seed is one road, anchored at x = 0: it repeats with the period
/// L_p = max(2/n_min, 200 m), and it depends on nothing but (class, seed,
/// n_min, n_max).
#[test]
fn road_is_periodic_from_the_bridge_entry() {
    let spec = RoadSpec {
        class: Some(RoadClass::C),
        seed: 4,
        ..Default::default()
    };
    assert_eq!(spec.period(), 200.0);
    let wide = RoadSpec {
        n_min: 0.004,
        ..spec.clone()
    };
    assert_eq!(wide.period(), 500.0);
    let prof = RoadProfile::new(&spec);
    let (r, dx) = prof.samples().unwrap();
    for i in 0..400 {
        let x = -250.0 + i as f64 * 1.2345;
        let (a, sa) = prof.eval(x);
        let (b, sb) = prof.eval(x + spec.period());
        let (c, _) = prof.eval(x - 3.0 * spec.period());
        // Positions differ only in rounding (1e-13 m), far below 1e-12 of the rms.
        assert!((a - b).abs() < 1e-12 && (a - c).abs() < 1e-12, "x = {x}");
        assert!((sa - sb).abs() < 1e-9, "slope at x = {x}");
    }
    // Grid nodes from x = 0 are the samples themselves.
    for (k, want) in r.iter().enumerate().step_by(97) {
        assert_eq!(prof.eval(k as f64 * dx).0, *want);
    }
    // Another seed, another road; the same seed, the same road.
    let again = RoadProfile::new(&spec.clone());
    let other = RoadProfile::new(&RoadSpec { seed: 5, ..spec });
    assert_eq!(again.eval(3.3), prof.eval(3.3));
    assert_ne!(other.eval(3.3), prof.eval(3.3));
}

/// A road from file: the interpolant passes through the samples, its slope
/// is continuous and equals the derivative of the interpolated r, a cubic's
/// slope is recovered on an uneven grid to the parabola rule's accuracy, and
/// reading outside the samples is an error (and NaN).
#[test]
fn road_file_interpolates_with_a_continuous_slope() {
    use driveby::physics::road::RoadFile;
    use std::sync::Arc;
    // Uneven spacing 0.01…0.03 m over [-30, 40] m; r = a smooth sine.
    let mut x = vec![-30.0];
    let mut i = 0;
    while *x.last().unwrap() < 40.0 {
        let h = 0.01 + 0.02 * ((i * 7919) % 13) as f64 / 12.0;
        x.push(x.last().unwrap() + h);
        i += 1;
    }
    let f = |x: f64| 2e-3 * (2.0 * std::f64::consts::PI * x / 1.7).sin();
    let fd = |x: f64| {
        2e-3 * (2.0 * std::f64::consts::PI / 1.7) * (2.0 * std::f64::consts::PI * x / 1.7).cos()
    };
    let r: Vec<f64> = x.iter().map(|&x| f(x)).collect();
    let file = RoadFile::from_samples("sine.csv", x.clone(), r.clone()).unwrap();
    let spec = RoadSpec {
        file: Some(Arc::new(file)),
        ..Default::default()
    };
    let prof = RoadProfile::new(&spec);
    for (xi, ri) in x.iter().zip(&r) {
        // Exact but for the last node, which is the end of its cell (1 ulp).
        assert!((prof.eval(*xi).0 - ri).abs() <= 1e-18, "node {xi}");
    }
    let h = 1e-6;
    let peak_slope = 2e-3 * 2.0 * std::f64::consts::PI / 1.7;
    for k in 0..2000 {
        let q = -29.9 + k as f64 * 0.0349;
        let (v, d) = prof.eval(q);
        // Cubic Hermite with three-point slopes: O(h²) slope error, h ≤ 0.03 m
        // on a 1.7 m wave: (2π·0.03/1.7)² ≈ 1.2 %; value error O(h³) ≈ 0.1 %.
        assert!((v - f(q)).abs() < 2e-3 * 2e-3, "value at {q}");
        assert!(
            (d - fd(q)).abs() < 0.02 * peak_slope,
            "slope at {q}: {d} vs {}",
            fd(q)
        );
        let num = (prof.eval(q + h).0 - prof.eval(q - h).0) / (2.0 * h);
        assert!(
            (d - num).abs() < 1e-6 * peak_slope + 1e-4 * d.abs(),
            "slope consistency at {q}"
        );
    }
    // Slope continuous at the nodes: left and right limits agree.
    for xi in &x[1..x.len() - 1] {
        let (_, dl) = prof.eval(xi - 1e-12);
        let (_, dr) = prof.eval(xi + 1e-12);
        assert!((dl - dr).abs() < 1e-6 * peak_slope, "kink at {xi}");
    }
    assert!(prof.require(-30.0, 40.0).is_ok());
    let e = prof.require(-35.0, 41.0).unwrap_err().to_string();
    assert!(
        e.contains("sine.csv") && e.contains("[-35.000, -30.000)") && e.contains("41.000"),
        "{e}"
    );
    assert!(prof.eval(-31.0).0.is_nan() && prof.eval(x[x.len() - 1] + 0.1).1.is_nan());
    // Bad files are refused with the row named.
    assert!(
        RoadFile::from_samples("b.csv", vec![0.0, 1.0, 1.0], vec![0.0; 3])
            .unwrap_err()
            .to_string()
            .contains("row 3")
    );
    assert!(RoadFile::from_samples("b.csv", vec![0.0], vec![0.0]).is_err());
    assert!(RoadFile::from_samples("b.csv", vec![0.0, 1.0], vec![0.0, 50.0]).is_err());
}
