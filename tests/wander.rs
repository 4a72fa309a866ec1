//! Wheel-path wander (issue 23): the road under each wheel is the track at
//! the pass's lateral offset y of one isotropic road surface per run
//! ([`driveby::physics::road`]). Against oracles written here: every track
//! keeps the class PSD exactly, tracks are plane-wave shifts of each other,
//! two tracks Δy apart have the isotropic cross-spectrum ρ K₁(ρ) of an n⁻²
//! class (Kamash & Robson 1978) over many seeds, with K₁ computed here from
//! its integral representation; and a study's drawn offsets reach the road
//! the solver consumes.

use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{simulate_driven, SolverKind};
use driveby::physics::road::{RoadClass, RoadProfile, RoadSpec};
use driveby::study::jobs::{crossing_jobs, Job};
use driveby::study::simulate::{simulate_one, BridgeCache};
use driveby::study::spec::Study;
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

/// K₁(x) = ∫₀^∞ e^{−x cosh t} cosh t dt (Abramowitz & Stegun 9.6.24), by
/// the trapezoid rule at h = 2e-3 up to where the integrand is below
/// e^{−60}: the integrand is smooth and decays doubly exponentially, so
/// the rule converges far below the tolerances used here.
fn bessel_k1(x: f64) -> f64 {
    let t_max = (60.0 / x).max(1.0).acosh() + 1.0;
    let h = 2e-3;
    let n = (t_max / h).ceil() as usize;
    let f = |t: f64| (-x * t.cosh()).exp() * t.cosh();
    let mut s = 0.5 * (f(0.0) + f(n as f64 * h));
    for i in 1..n {
        s += f(i as f64 * h);
    }
    s * h
}

/// The isotropic n⁻² surface's normalised cross-spectrum between tracks
/// Δy apart at spatial frequency n: ρ K₁(ρ), ρ = 2π n Δy (1 at ρ = 0).
fn isotropic(n: f64, dy: f64) -> f64 {
    let rho = std::f64::consts::TAU * n * dy.abs();
    if rho == 0.0 {
        1.0
    } else {
        rho * bessel_k1(rho)
    }
}

#[test]
fn k1_matches_the_tables() {
    // Abramowitz & Stegun Table 9.8 (e^x K₁(x) there, converted).
    for (x, want) in [
        (0.5, 1.656_441_120),
        (1.0, 0.601_907_230_2),
        (2.0, 0.139_865_881_8),
        (5.0, 0.004_044_613_445),
    ] {
        let got = bessel_k1(x);
        // The tables' 10 significant digits.
        assert!(
            (got / want - 1.0).abs() < 1e-9,
            "K1({x}) = {got}, want {want}"
        );
    }
}

fn class_a(seed: u64, track: f64) -> RoadSpec {
    RoadSpec {
        class: Some(RoadClass::A),
        seed,
        track,
        ..Default::default()
    }
}

/// The harmonics of one period of a synthetic road (one period's samples
/// through a forward real FFT), and the period's grid spacing (m).
fn harmonics(spec: &RoadSpec) -> (Vec<Complex<f64>>, f64) {
    let road = RoadProfile::new(spec);
    let (r, dx) = road.samples().expect("a synthetic road");
    let mut buf = r.to_vec();
    let fwd = RealFftPlanner::<f64>::new().plan_fft_forward(buf.len());
    let mut x = fwd.make_output_vec();
    fwd.process(&mut buf, &mut x).unwrap();
    (x, dx)
}

/// Every track of the surface has exactly the single track's amplitude at
/// every harmonic (so the class PSD, not only on average), and the track
/// at 2a is the track at a shifted once more: harmonic k of the track at y
/// is that at 0 times e^{iθ_k y}, a plane wave. Bound 1e-9 relative to the
/// largest harmonic (rounding of two FFTs of 16384 points).
#[test]
fn every_track_keeps_the_class_psd_and_is_a_plane_wave_shift() {
    let (x0, _) = harmonics(&class_a(3, 0.0));
    let (xa, _) = harmonics(&class_a(3, 0.37));
    let (x2a, _) = harmonics(&class_a(3, 0.74));
    let (xb, _) = harmonics(&class_a(3, -1.2));
    let top = x0.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let (mut moved, mut band) = (0, 0);
    for k in 0..x0.len() {
        for other in [&xa, &x2a, &xb] {
            assert!(
                (other[k].norm() - x0[k].norm()).abs() <= 1e-9 * top,
                "k = {k}"
            );
        }
        if x0[k].norm() > 1e-6 * top {
            band += 1;
            let sa = xa[k] / x0[k];
            let s2a = x2a[k] / x0[k];
            assert!((sa * sa - s2a).norm() < 1e-8, "k = {k}: {sa} {s2a}");
            if (sa - 1.0).norm() > 1e-3 {
                moved += 1;
            }
        }
    }
    // The offset tracks are other tracks, not the same one: nearly every
    // harmonic of the band moved (a few have |u| ≈ 0).
    assert!(moved * 10 > band * 9, "{moved} of {band}");
    // The track at y = 0 is the single-track road bit for bit.
    let single = RoadProfile::new(&class_a(3, 0.0));
    let plain = RoadProfile::new(&RoadSpec {
        class: Some(RoadClass::A),
        seed: 3,
        ..Default::default()
    });
    assert_eq!(single.samples().unwrap().0, plain.samples().unwrap().0);
}

/// Two tracks Δy apart have the isotropic cross-spectrum over the ensemble:
/// the mean over 300 seeds of Re(X_k(Δy) X_k(0)*)/|X_k(0)|² (= cos θ_k,
/// amplitudes being exact) over a band of 21 harmonics (±0.05 cycle/m)
/// equals the band mean of ρ K₁(ρ), within 4 standard errors: the
/// per-sample variance of cos(ρu) is ((1 + 2ρK₁(2ρ))/2 − (ρK₁(ρ))²),
/// averaged over the band, over the 6300 samples. Bands at 0.1–3 cycle/m
/// and Δy = 0.1, 0.25, 0.6 m span ρ = 0.06–11: the whole decay from full
/// coherence to none.
#[test]
fn tracks_apart_have_the_isotropic_cross_spectrum() {
    let seeds = 300u64;
    let offsets = [0.1, 0.25, 0.6];
    let centres = [0.1, 0.3, 0.6, 1.0, 2.0, 3.0];
    let period = class_a(0, 0.0).period();
    let half_band = 10usize;
    // sums[offset][centre] = Σ cos θ over seeds and band harmonics.
    let mut sums = vec![vec![0.0; centres.len()]; offsets.len()];
    for seed in 0..seeds {
        let (x0, _) = harmonics(&class_a(seed, 0.0));
        for (i, &dy) in offsets.iter().enumerate() {
            let (x1, _) = harmonics(&class_a(seed, dy));
            for (j, &nc) in centres.iter().enumerate() {
                let kc = (nc * period).round() as usize;
                for k in kc - half_band..=kc + half_band {
                    sums[i][j] += (x1[k] * x0[k].conj()).re / x0[k].norm_sqr();
                }
            }
        }
    }
    let samples = (seeds as usize * (2 * half_band + 1)) as f64;
    for (i, &dy) in offsets.iter().enumerate() {
        for (j, &nc) in centres.iter().enumerate() {
            let kc = (nc * period).round() as usize;
            let ks = kc - half_band..=kc + half_band;
            let band = |f: &dyn Fn(f64) -> f64| {
                ks.clone().map(|k| f(k as f64 / period)).sum::<f64>() / (2 * half_band + 1) as f64
            };
            let want = band(&|n| isotropic(n, dy));
            let var = band(&|n| (1.0 + isotropic(n, 2.0 * dy)) / 2.0 - isotropic(n, dy).powi(2));
            let se = (var / samples).sqrt();
            let got = sums[i][j] / samples;
            eprintln!("Δy = {dy} m, n = {nc} cycle/m: {got:.4}, ρK1(ρ) {want:.4}, se {se:.4}");
            assert!(
                (got - want).abs() <= 4.0 * se,
                "Δy = {dy} m, n = {nc} cycle/m: {got:.4} against ρK1(ρ) = {want:.4} (se {se:.4})"
            );
        }
    }
}

/// A study's wander: each pass's offset is drawn with σ_y (clamped at 3σ,
/// campaign offset on the monitoring groups only), and the pass's axle
/// signal is the crossing simulated directly on the track at that offset,
/// bit for bit, not the single-track one (with the load it also draws); the road the solver consumed
/// under each wheel is that track over the whole record.
#[test]
fn drawn_offsets_reach_the_road_under_each_wheel() {
    let s = Study::parse(
        r#"
[base]
bridge = "15"
speed = 2.0
road = "A"
[montecarlo]
runs = 2
seed = 9
passes = 64
[montecarlo.variability]
wander = 0.25
wander-campaign = 0.1
mass = 0.05
[output]
channels = ["axle1"]
maps = false
"#,
        "t",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let jobs = crossing_jobs(
        &s,
        Job {
            scenario: 0,
            run: 0,
        },
    );
    let y: Vec<f64> = jobs.iter().map(|j| j.draw.wander).collect();
    assert!(y.iter().all(|v| v.abs() <= 3.0 * 0.35 + 1e-12));
    // The reference groups (0, 2) carry the per-pass spread only.
    let refs: Vec<f64> = y[..64].iter().chain(&y[128..192]).copied().collect();
    let sd = (refs.iter().map(|v| v * v).sum::<f64>() / refs.len() as f64).sqrt();
    assert!((sd / 0.25 - 1.0).abs() < 0.2, "σ_y {sd}");
    let mean_of = |g: usize| y[64 * g..64 * (g + 1)].iter().sum::<f64>() / 64.0;
    // The campaign shift: groups 1 and 3 share one offset, absent from 0 and 2.
    let shift = mean_of(1) - mean_of(0);
    assert!((shift - (mean_of(3) - mean_of(2))).abs() < 0.15, "{shift}");

    // Its own stream: independent of the other sources' draws (|r| < 0.3
    // over 256 passes; |r| ≈ 1 from a shared stream).
    let m: Vec<f64> = jobs.iter().map(|j| j.draw.mass_factor - 1.0).collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let m_refs: Vec<f64> = m[..64].iter().chain(&m[128..192]).copied().collect();
    let r = dot(&refs, &m_refs) / (dot(&refs, &refs) * dot(&m_refs, &m_refs)).sqrt();
    assert!(r.abs() < 0.3, "wander and mass draws correlate: r = {r}");

    let job = &jobs[65];
    assert!(job.draw.wander.abs() > 0.05);
    let mut cache = BridgeCache::default();
    cache.prepare(std::slice::from_ref(job)).unwrap();
    let bridge: &BridgeModel = cache.get(&job.setup.beam);
    let got = simulate_one(bridge, job, &s.signal_plan()).unwrap().signals;
    let vehicle = job.setup.vehicle.build("").unwrap();
    assert_ne!(job.draw.mass_factor, 1.0);
    let driven = vehicle.with_load(job.draw.mass_factor, job.draw.inertia_factor);
    let mut spec = job.setup.crossing.clone();
    spec.road.seed = job.road_seed.unwrap();
    spec.road.track = job.draw.wander;
    let c = simulate_driven(bridge, &driven, &spec, 0.0, SolverKind::Modal).unwrap();
    let want: Vec<f32> = c.axle_acc[0].iter().map(|&v| v as f32).collect();
    assert_eq!(got[0], want);
    spec.road.track = 0.0;
    let single = simulate_driven(bridge, &driven, &spec, 0.0, SolverKind::Modal).unwrap();
    assert_ne!(single.axle_acc[0], c.axle_acc[0]);
    // The road under each wheel, over the whole record, is the track at y.
    spec.road.track = job.draw.wander;
    let track = RoadProfile::new(&spec.road);
    let offsets: Vec<f64> = vehicle.axles.iter().map(|a| a.offset).collect();
    let mut differs = 0.0f64;
    for (i, off) in offsets.iter().enumerate() {
        for (n, &x) in c.x_front.iter().enumerate() {
            let (r, _) = track.eval(x - off);
            assert!((c.road[i][n] - r).abs() <= 1e-15, "axle {i} sample {n}");
            differs = differs.max((c.road[i][n] - single.road[i][n]).abs());
        }
    }
    assert!(differs > 1e-4, "{differs}");
}

/// Wander on a road with nothing beside the track is refused, naming the key.
#[test]
fn wander_needs_a_road_class() {
    for road in ["smooth", "step:5:0.01"] {
        let e = Study::parse(
            &format!(
                "[base]\nbridge = \"15\"\nroad = \"{road}\"\n[montecarlo]\nruns = 2\nseed = 1\nsnr-db = 40.0\n[montecarlo.variability]\nwander = 0.2\n"
            ),
            "t",
        )
        .map(|_| ())
        .unwrap_err()
        .to_string();
        assert!(e.contains("montecarlo.variability.wander"), "{road}: {e}");
    }
    let e = Study::parse(
        "[base]\nbridge = \"15\"\nroad = \"A\"\n[montecarlo]\nruns = 2\nseed = 1\n[montecarlo.variability]\nwander = 0.7\n",
        "t",
    )
    .map(|_| ())
    .unwrap_err()
    .to_string();
    assert!(e.contains("montecarlo.variability.wander"), "{e}");
}
