//! Passes that differ (issue 23): the speed that changes within a pass,
//! the load, the bridge temperature and the sensor, each against an
//! oracle written here; and the apparent profile, the channel locked to
//! position, against the road and the static deflection it must equal.

use driveby::physics::apparent_profile::apparent_profile;
use driveby::physics::beam::{BeamSpec, G};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::contact_point::window;
use driveby::physics::crossing::{simulate_driven, simulate_with, CrossingSpec, SolverKind};
use driveby::physics::road::{RoadProfile, RoadSpec};
use driveby::physics::vehicle::{VehicleKind, VehicleSpec};
use driveby::study::jobs::{crossing_jobs, CrossingJob, Job};
use driveby::study::sensor::{SensorModel, SensorPreset};
use driveby::study::simulate::{simulate_one, BridgeCache};
use driveby::study::spec::Study;
use realfft::RealFftPlanner;

fn study(text: &str) -> Study {
    Study::parse(text, "t").unwrap_or_else(|e| panic!("{e}"))
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// A zero-phase low-pass on the position grid (spacing `dx` m): the
/// reconstruction's raised-cosine window at `k_per_m` cycles/m, applied to
/// the mirror-extended record as the reconstruction applies it.
fn lowpass(z: &[f64], dx: f64, k_per_m: f64) -> Vec<f64> {
    let n = z.len();
    let mut buf: Vec<f64> = z.iter().chain(z.iter().rev()).copied().collect();
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(2 * n);
    let inv = planner.plan_fft_inverse(2 * n);
    let mut s = fwd.make_output_vec();
    fwd.process(&mut buf, &mut s).unwrap();
    let dk = 1.0 / (2 * n) as f64 / dx;
    for (b, x) in s.iter_mut().enumerate() {
        *x *= window(b as f64 * dk, k_per_m, 1.0 / dx);
    }
    let last = s.len() - 1;
    s[0].im = 0.0;
    s[last].im = 0.0;
    let mut out = inv.make_output_vec();
    inv.process(&mut s, &mut out).unwrap();
    out.truncate(n);
    out.iter_mut().for_each(|v| *v /= (2 * n) as f64);
    out
}

/// The apparent-profile filter chain applied to an oracle on the position
/// grid: a low-pass (for a constant-speed pass the reconstruction's, a
/// fixed wavenumber `cutoff_hz/speed` cycles/m, as every pass's corner
/// scales with its fs), then the profile's own high-pass.
fn through_filters(z: &[f64], dx: f64, lowpass_per_m: f64, cut: f64) -> Vec<f64> {
    apparent_profile(&lowpass(z, dx, lowpass_per_m), dx, cut).unwrap()
}

/// The crossing jobs of run 0 of the study's first scenario.
fn run0_jobs(study: &Study) -> Vec<CrossingJob> {
    crossing_jobs(
        study,
        Job {
            scenario: 0,
            run: 0,
        },
    )
}

fn simulated(study: &Study, job: &CrossingJob) -> Vec<Vec<f32>> {
    let mut cache = BridgeCache::default();
    cache.prepare(std::slice::from_ref(job)).unwrap();
    simulate_one(cache.get(&job.setup.beam), job, &study.signal_plan())
        .unwrap()
        .signals
}

/// A study on a rigid bridge (EJ = 1e14 N m²) over a class A road at
/// 2 m/s, passes at entry speeds σ = 0.1 m/s apart whose speed changes by
/// σ = 4 % over the bridge, recording `channels`: the study, run 0's
/// crossing jobs, and the nominal pass (2 m/s, constant, 100 Hz) made from
/// the first.
fn rigid_passes(channels: &[&str]) -> (Study, Vec<CrossingJob>, CrossingJob) {
    let list: Vec<String> = channels.iter().map(|c| format!("{c:?}")).collect();
    let s = study(&format!(
        r#"
[base]
span = 15.0
ej = 1e14
mu = 28125.0
speed = 2.0
road = "A"
[montecarlo]
runs = 2
seed = 5
speed-jitter = 0.1
indicator = "band_rms_diff"
[montecarlo.variability]
speed-change = 0.04
[transform]
frequencies = {{ min = 0.5, max = 10.0, count = 8 }}
[output]
channels = [{}]
maps = false
"#,
        list.join(", ")
    ));
    let jobs = run0_jobs(&s);
    let mut nominal = jobs[0].clone();
    nominal.draw.accel = 0.0;
    nominal.draw.speed_change = 0.0;
    nominal.draw.speed = 2.0;
    nominal.setup.crossing.speed = 2.0;
    nominal.setup.crossing.fs = 100.0;
    nominal.cutoff_hz = s.contact_cutoff_hz(100.0);
    (s, jobs, nominal)
}

/// On a rigid bridge (EJ = 1e14 N m²: 7e-8 m under the half-car, against
/// a class A road's millimetres) the apparent profile under the front
/// wheel is the road r(x) the wheel rolls over, through the same filters.
/// Checked for the nominal pass and for passes at other entry speeds
/// (σ = 0.1 m/s about 2 m/s) whose speed changes (σ = 4 % over the
/// bridge, resampled to position), so the channel is locked to position
/// whatever the pass's speed. An accelerating pass's reconstruction
/// low-pass is in Hz, i.e. at a wavenumber that drifts with its speed:
/// both sides are low-passed again at 4 cycles/m, below it at every
/// speed of the pass. Bound: rms error ≤ 1 % of the filtered road's rms
/// over the record less 1 m at each end (the reconstruction's inverse
/// filter and the resampler's kernel are one-sided there); measured
/// 1.2e-3 at constant speed, 0.3–1.2e-3 accelerating.
#[test]
fn apparent_profile_on_a_rigid_bridge_is_the_road_at_every_speed() {
    let (s, mut jobs, nominal) = rigid_passes(&["profile1", "axle1"]);
    jobs.insert(0, nominal);
    let mut checked = 0;
    for j in jobs.iter().take(5) {
        let sig = simulated(&s, j);
        let dx = j.nominal.0 / j.nominal.1;
        let mut road = j.setup.crossing.road.clone();
        road.seed = j.road_seed.unwrap();
        let r = RoadProfile::new(&road);
        let n = sig[0].len();
        let z: Vec<f64> = (0..n).map(|k| r.eval(k as f64 * dx).0).collect();
        let got: Vec<f64> = sig[0].iter().map(|&v| v as f64).collect();
        let (got, want) = if j.draw.accel == 0.0 {
            let lowpass = j.cutoff_hz / j.draw.speed;
            (got, through_filters(&z, dx, lowpass, j.profile_cut))
        } else {
            (
                lowpass(&got, dx, 4.0),
                through_filters(&z, dx, 4.0, j.profile_cut),
            )
        };
        let m = (1.0 / dx).round() as usize;
        let err: Vec<f64> = (m..n - m).map(|k| got[k] - want[k]).collect();
        let rel = rms(&err) / rms(&want[m..n - m]);
        eprintln!(
            "speed {:.4} m/s, change {:+.4}: rms error {:.3e} of the road's",
            j.draw.speed, j.draw.speed_change, rel
        );
        assert!(rel < 0.01, "{rel}");
        checked += 1;
    }
    assert_eq!(checked, 5);
}

/// On a flexible bridge with a smooth road at a crawl (0.5 m/s), the
/// apparent profile under the front wheel is the static deflection under
/// it: with the half-car's axle loads P₁ at x and P₂ at x − b, the
/// simply supported beam's influence line w(x; a) = P·a²(L−a)²/(3EJL)
/// at the load, and P·b'x(L² − b'² − x²)/(6EJL) elsewhere (b' = L − a,
/// x on the near side), summed over the loads on the span. Through the
/// same filters (a cut of 0.02 cycles/m passes the deflection's 30 m
/// wavelength). Bound: rms error ≤ 3 % of the deflection's filtered rms
/// over the bridge less 1 m at each end (the FE beam's discretisation
/// of 30 elements and the dynamic part at 0.5 m/s); measured 0.16 %.
#[test]
fn apparent_profile_at_a_crawl_is_the_static_deflection() {
    let (span, ej, mu) = (15.0, 1.846e10, 28125.0);
    let s = study(&format!(
        r#"
[base]
span = {span}
ej = {ej}
mu = {mu}
speed = 0.5
fs = 50.0
approach = 0.0
[transform]
frequencies = {{ min = 0.5, max = 5.0, count = 8 }}
[output]
channels = ["profile1"]
maps = false
profile-highpass = 0.02
"#
    ));
    let jobs = run0_jobs(&s);
    let j = &jobs[0];
    let sig = simulated(&s, j);
    let v = j.setup.vehicle.build("").unwrap();
    let b = v.wheelbase();
    let (p1, p2) = (v.axles[0].static_load, v.axles[1].static_load);
    let defl_at = |x: f64, a: f64, p: f64| -> f64 {
        if !(0.0..=span).contains(&a) || !(0.0..=span).contains(&x) {
            return 0.0;
        }
        // Point load p at a; deflection at x (downwards positive).
        let (a, x) = if x <= a { (a, x) } else { (span - a, span - x) };
        let bb = span - a;
        p * bb * x * (span * span - bb * bb - x * x) / (6.0 * ej * span)
    };
    let dx = j.nominal.0 / j.nominal.1;
    let n = sig[0].len();
    let z: Vec<f64> = (0..n)
        .map(|k| {
            let x = k as f64 * dx;
            -(defl_at(x, x, p1) + defl_at(x, x - b, p2))
        })
        .collect();
    let lowpass = s.contact_cutoff_hz(j.nominal.1) / j.nominal.0;
    let want = through_filters(&z, dx, lowpass, j.profile_cut);
    let got: Vec<f64> = sig[0].iter().map(|&v| v as f64).collect();
    let m = (1.0 / dx).round() as usize;
    let end = ((span - 1.0) / dx) as usize;
    let err: Vec<f64> = (m..end).map(|k| got[k] - want[k]).collect();
    let rel = rms(&err) / rms(&want[m..end]);
    eprintln!("static deflection: rms error {rel:.3e}");
    assert!(rel < 0.03, "{rel}");
}

/// A uniform EJ factor (a temperature) scales every ω by √f and keeps the
/// shapes: equal to a fresh eigen-solve of the scaled beam, damaged, with
/// its Rayleigh damping (2ξω) recomputed, to 1e-9; and a crossing on the
/// shortcut equals one on the fresh model to 1e-9 of its rms.
#[test]
fn temperature_shortcut_equals_a_fresh_model() {
    let mut spec = BeamSpec::custom(15.0, 1.846e10, 28125.0);
    spec.elements = 20;
    spec.damping = 0.03;
    spec.damage = Some(driveby::physics::beam::Damage {
        position: 7.5,
        severity: 0.3,
    });
    let f = 1.0 - 0.004 * 12.0;
    let shortcut = BridgeModel::new(&spec).with_stiffness_factor(f).unwrap();
    let mut scaled = spec.clone();
    scaled.ej *= f;
    let fresh = BridgeModel::new(&scaled);
    for (a, b) in shortcut.omega.iter().zip(&fresh.omega) {
        assert!((a / b - 1.0).abs() < 1e-9, "{a} {b}");
    }
    for (a, b) in shortcut.modal_damping.iter().zip(&fresh.modal_damping) {
        assert!((a / b - 1.0).abs() < 1e-9, "{a} {b}");
    }
    let veh = VehicleSpec::default().build("").unwrap();
    let cs = CrossingSpec {
        speed: 5.0,
        road: RoadSpec {
            class: Some(driveby::physics::road::RoadClass::A),
            seed: 3,
            ..Default::default()
        },
        ..Default::default()
    };
    let a = simulate_with(&shortcut, &veh, &cs, SolverKind::Modal).unwrap();
    let b = simulate_with(&fresh, &veh, &cs, SolverKind::Modal).unwrap();
    let d: Vec<f64> = a.axle_acc[0]
        .iter()
        .zip(&b.axle_acc[0])
        .map(|(x, y)| x - y)
        .collect();
    assert!(rms(&d) <= 1e-9 * rms(&b.axle_acc[0]), "{}", rms(&d));
    let dm: Vec<f64> = a
        .mid_disp
        .iter()
        .zip(&b.mid_disp)
        .map(|(x, y)| x - y)
        .collect();
    assert!(rms(&dm) <= 1e-9 * rms(&b.mid_disp));
}

/// The modal solver driven with a constant acceleration equals the dense
/// reference (refactorised every step) and, without an approach, the
/// general fleet solver that accelerates over the whole record: to 1e-6
/// of the axle signal's rms (the three differ in rounding only), on a
/// class A road over a damaged bridge, 2 → 2.2 m/s.
#[test]
fn accelerating_crossing_matches_the_dense_and_fleet_solvers() {
    let mut spec = BeamSpec::custom(15.0, 1.846e10, 28125.0);
    spec.elements = 10;
    spec.damage = Some(driveby::physics::beam::Damage {
        position: 5.0,
        severity: 0.4,
    });
    let bridge = BridgeModel::new(&spec);
    let veh = VehicleSpec::default().build("").unwrap();
    let cs = CrossingSpec {
        speed: 2.0,
        approach: Some(0.0),
        road: RoadSpec {
            class: Some(driveby::physics::road::RoadClass::A),
            seed: 9,
            ..Default::default()
        },
        ..Default::default()
    };
    let travel = 15.0 + veh.wheelbase();
    let accel = (2.2f64 * 2.2 - 4.0) / (2.0 * travel);
    let modal = simulate_driven(&bridge, &veh, &cs, accel, SolverKind::Modal).unwrap();
    let dense = simulate_driven(&bridge, &veh, &cs, accel, SolverKind::Dense).unwrap();
    let fleet = simulate_driven(&bridge, &veh, &cs, accel, SolverKind::Fleet).unwrap();
    assert_eq!(modal.t.len(), dense.t.len());
    assert_eq!(modal.t.len(), fleet.t.len());
    let scale = rms(&modal.axle_acc[0]);
    for other in [&dense, &fleet] {
        let d: Vec<f64> = modal.axle_acc[0]
            .iter()
            .zip(&other.axle_acc[0])
            .map(|(x, y)| x - y)
            .collect();
        assert!(rms(&d) < 1e-6 * scale, "{} of {scale}", rms(&d));
    }
    // The positions it recorded are the drive's: x = c t + a t²/2.
    let k = modal.t.len() - 1;
    let t = modal.t[k];
    assert!((modal.x_front[k] - (2.0 * t + 0.5 * accel * t * t)).abs() < 1e-12);
    assert!(modal.x_front[k] <= travel + 1e-9);
    // accel = 0 is the constant-speed crossing, bit for bit.
    let c0 = simulate_driven(&bridge, &veh, &cs, 0.0, SolverKind::Modal).unwrap();
    let c1 = simulate_with(&bridge, &veh, &cs, SolverKind::Modal).unwrap();
    assert_eq!(c0, c1);
}

/// A pass whose speed changes by 1e-6 over the bridge is resampled to
/// the position grid with the windowed sinc; it equals the exact
/// position-synchronous record of the constant-speed pass within 1e-3 of
/// the signal's rms away from the ends (the kernel is one-sided in its
/// last half-width), and within 3 % at the ends.
#[test]
fn resampling_to_position_agrees_with_the_exact_grid_at_zero_acceleration() {
    let s = study(
        r#"
[base]
bridge = "15"
speed = 2.0
road = "A"
[montecarlo]
runs = 2
seed = 1
snr-db = 200.0
[transform]
frequencies = { min = 0.5, max = 10.0, count = 8 }
[output]
channels = ["axle1", "contact1", "profile1"]
maps = false
"#,
    );
    let jobs = run0_jobs(&s);
    let exact = simulated(&s, &jobs[0]);
    let mut tiny = jobs[0].clone();
    let travel = 15.0 + 4.75;
    tiny.draw.speed_change = 1e-6;
    tiny.draw.accel = 4.0 * ((1.0f64 + 1e-6).powi(2) - 1.0) / (2.0 * travel);
    let resampled = simulated(&s, &tiny);
    for (c, (a, b)) in exact.iter().zip(&resampled).enumerate() {
        assert_eq!(a.len(), b.len(), "channel {c}");
        let a: Vec<f64> = a.iter().map(|&v| v as f64).collect();
        let b: Vec<f64> = b.iter().map(|&v| v as f64).collect();
        let n = a.len();
        let scale = rms(&a);
        let d: Vec<f64> = (50..n - 50).map(|k| a[k] - b[k]).collect();
        assert!(
            rms(&d) < 1e-3 * scale,
            "channel {c}: {} of {scale}",
            rms(&d)
        );
    }
}

/// The body load: `with_load` equals the vehicle built with the scaled
/// mass and inertia (static loads by the same statics), with and without
/// wheels.
#[test]
fn a_loaded_vehicle_is_the_vehicle_built_heavier() {
    for wheels in [false, true] {
        let base = VehicleSpec {
            kind: Some(VehicleKind::HalfCar),
            mass: Some(18_000.0),
            inertia: Some(5e4),
            unsprung_mass: wheels.then_some(700.0),
            tyre_stiffness: wheels.then_some(3.5e6),
            ..Default::default()
        };
        let heavier = VehicleSpec {
            mass: Some(18_000.0 * 1.07),
            inertia: Some(5e4 * 0.95),
            ..base.clone()
        };
        let got = base.build("").unwrap().with_load(1.07, 0.95);
        let want = heavier.build("").unwrap();
        assert_eq!(got.n_dof, want.n_dof);
        for i in 0..got.n_dof {
            for k in 0..got.n_dof {
                assert!((got.mass[i][k] - want.mass[i][k]).abs() <= 1e-9 * want.mass[0][0]);
            }
        }
        for (a, b) in got.axles.iter().zip(&want.axles) {
            assert!((a.static_load / b.static_load - 1.0).abs() < 1e-12);
        }
        assert!((got.weight() - want.weight()).abs() < 1e-6 * want.weight());
    }
}

/// Noise by density: a white sensor's noise has rms ρ·√(fs/2) at the
/// pass's own fs (±3 % over 2e5 samples: the standard error of an rms is
/// 1/√(2n) = 0.16 %), and a 1/f corner adds ρ²·f_c/f below it (the power
/// in 0.5–1 Hz against that in 20–40 Hz, a ratio of
/// (1 + f_c·ln2/0.5)/(1 + f_c·ln2/20) for f_c = 5 Hz, within 15 %).
#[test]
fn sensor_noise_has_its_density() {
    let m = SensorModel::build(
        None,
        Some(100.0),
        Some(0.0),
        Some(0),
        Some(8.0),
        Some(false),
    )
    .unwrap();
    for fs in [100.0, 512.0] {
        let mut x = vec![0.0; 200_000];
        m.record(&mut x, fs, 3);
        let want = 100.0e-6 * G * (fs / 2.0f64).sqrt();
        assert!((rms(&x) / want - 1.0).abs() < 0.03, "{} {want}", rms(&x));
    }
    let fc = 5.0;
    let m =
        SensorModel::build(None, Some(100.0), Some(fc), Some(0), Some(8.0), Some(false)).unwrap();
    let fs = 100.0;
    let n = 1 << 18;
    let mut x = vec![0.0; n];
    m.record(&mut x, fs, 4);
    let mut planner = RealFftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(n);
    let mut s = fwd.make_output_vec();
    fwd.process(&mut x, &mut s).unwrap();
    let df = fs / n as f64;
    let band = |lo: f64, hi: f64| -> f64 {
        s.iter()
            .enumerate()
            .filter(|(b, _)| (lo..hi).contains(&(*b as f64 * df)))
            .map(|(_, c)| c.norm_sqr())
            .sum::<f64>()
    };
    let got = band(0.5, 1.0) / band(20.0, 40.0);
    // ∫ (1 + fc/f) df over each band.
    let want = (0.5 + fc * 2f64.ln()) / (20.0 + fc * 2f64.ln());
    assert!((got / want - 1.0).abs() < 0.15, "{got} {want}");
}

/// Quantisation: the ADC's step is 2·range/2^bits; what the sensor reads
/// (a + 1 g where it senses gravity) is a whole number of steps, the
/// error is uniform (rms q/√12 within 3 %) and it clips at full scale.
#[test]
fn the_adc_quantises_what_the_sensor_sees() {
    // ±2.5 g: 1 g is 819.2 steps, so reading a instead of a + 1 g shows.
    let m = SensorModel::build(None, Some(0.0), None, Some(12), Some(2.5), Some(true)).unwrap();
    let q = 5.0 * G / 4096.0;
    assert!((m.step() - q).abs() < 1e-15);
    let src: Vec<f64> = (0..100_000)
        .map(|k| 3.0 * (k as f64 * 0.001).sin())
        .collect();
    let mut x = src.clone();
    m.record(&mut x, 100.0, 1);
    for v in &x {
        let steps = (v + G) / q;
        assert!((steps - steps.round()).abs() < 1e-6, "{steps}");
    }
    let err: Vec<f64> = x.iter().zip(&src).map(|(a, b)| a - b).collect();
    assert!(
        (rms(&err) / (q / 12f64.sqrt()) - 1.0).abs() < 0.03,
        "{}",
        rms(&err)
    );
    let mut big = vec![30.0, -40.0];
    m.record(&mut big, 100.0, 1);
    let top = ((2.5 * G - q) / q).round() * q - G;
    assert!((big[0] - top).abs() < 1e-9, "{}", big[0]);
    assert!((big[1] - (-2.5 * G - G)).abs() < 1e-9, "{}", big[1]);
    // The presets name their datasheet figures.
    let mems = SensorPreset::Mems.model();
    assert_eq!((mems.density_ug, mems.bits), (25.0, 20));
}

/// The draws: `passes.csv` is what the seed rule gives; a campaign offset
/// is one value shared by every pass of the monitoring groups (1, 3) and
/// absent from the baselines (0, 2); per-pass speed changes spread with
/// their σ (±15 % over 1024 draws, the 3σ clamp aside); a temperature is
/// uniform within T₀ ± range and sets EJ by 1 + κ(T − T₀).
#[test]
fn draws_follow_the_seed_rule() {
    let s = study(
        r#"
[base]
bridge = "15"
speed = 2.0
road = "A"
[montecarlo]
runs = 2
seed = 11
passes = 64
snr-db = 40.0
[montecarlo.variability]
speed-change = 0.02
mass-campaign = 0.05
temperature = 5.0
temperature-coefficient = -0.004
[output]
channels = ["axle1"]
"#,
    );
    let jobs: Vec<CrossingJob> = (0..4)
        .flat_map(|r| {
            crossing_jobs(
                &s,
                Job {
                    scenario: 0,
                    run: r,
                },
            )
        })
        .collect();
    let changes: Vec<f64> = jobs.iter().map(|j| j.draw.speed_change).collect();
    let sd = rms(&changes);
    assert!((sd / 0.02 - 1.0).abs() < 0.15, "{sd}");
    for run in jobs.chunks(4 * 64) {
        let m: Vec<f64> = run.iter().map(|j| j.draw.mass_factor).collect();
        for (g, grp) in m.chunks(64).enumerate() {
            if g == 1 || g == 3 {
                assert!(grp.iter().all(|&v| v == grp[0]) && grp[0] != 1.0);
            } else {
                assert!(grp.iter().all(|&v| v == 1.0));
            }
        }
        assert_eq!(m[64], m[3 * 64]);
    }
    for j in &jobs {
        let t = j.draw.temperature.unwrap();
        assert!((5.0..=15.0).contains(&t));
        assert!((j.draw.ej_factor - (1.0 - 0.004 * (t - 10.0))).abs() < 1e-15);
        // v_exit = v(1 + δ) over span + wheelbase.
        let v2 = j.draw.speed * j.draw.speed + 2.0 * j.draw.accel * (15.0 + 4.75);
        assert!((v2.sqrt() / (j.draw.speed * (1.0 + j.draw.speed_change)) - 1.0).abs() < 1e-12);
    }
    let again = crossing_jobs(
        &s,
        Job {
            scenario: 0,
            run: 1,
        },
    );
    assert_eq!(again[5].draw, jobs[4 * 64 + 5].draw);
}

/// Bad variability input is refused with the key, the value and the range.
#[test]
fn bad_variability_keys_are_refused() {
    let base = "[base]\nbridge = \"15\"\nroad = \"A\"\n[montecarlo]\nruns = 2\nseed = 1\nsnr-db = 40.0\n[montecarlo.variability]\n";
    for (line, key) in [
        ("speed-change = -0.1", "montecarlo.variability.speed-change"),
        ("mass = 0.5", "montecarlo.variability.mass"),
        ("temperature = 12.0", "montecarlo.variability.temperature"),
        ("sensor = \"laser\"", "montecarlo.variability.sensor"),
        ("sensor-bits = 4", "montecarlo.variability.sensor-bits"),
        (
            "sensor = \"mems\"\nsensor-range = 0.5",
            "montecarlo.variability.sensor-range",
        ),
        ("wobble = 1", "wobble"),
    ] {
        let e = Study::parse(&format!("{base}{line}\n"), "t")
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{line}: {e}");
    }
}

/// The position-locked axle channel at the nominal speed, without
/// variability: the measured axle signal itself (approach included, as
/// the channel takes it), through the reconstruction's low-pass twice
/// (the inverse's and the forward filter's), over the whole record, its
/// start included: both axles over
/// a class A road, so the joint two-axle transfer is exercised. Bound:
/// rms error ≤ 1e-6 of the axle's rms (the signals are f32, 6e-8);
/// measured 2.6e-8.
#[test]
fn the_locked_axle_at_the_nominal_speed_is_the_axle() {
    let s = study(
        r#"
[base]
bridge = "15"
speed = 2.0
road = "A"
[montecarlo]
runs = 2
seed = 3
snr-db = 200.0
[transform]
frequencies = { min = 0.5, max = 10.0, count = 8 }
[output]
channels = ["axle1", "axle2", "locked1", "locked2"]
maps = false
"#,
    );
    let jobs = run0_jobs(&s);
    let j = &jobs[0];
    let sig = simulated(&s, j);
    let dx = j.nominal.0 / j.nominal.1;
    let lp = j.cutoff_hz / j.draw.speed;
    // The sensor's whole record, approach included, as the vehicle drove it.
    let mut cache = BridgeCache::default();
    cache.prepare(std::slice::from_ref(j)).unwrap();
    let mut spec = j.setup.crossing.clone();
    spec.road.seed = j.road_seed.unwrap();
    let vehicle = j.setup.vehicle.build("").unwrap();
    let c = simulate_with(cache.get(&j.setup.beam), &vehicle, &spec, SolverKind::Modal).unwrap();
    let lead = c.approach_axle_acc[0].len();
    assert!(lead as f64 * dx > 10.0, "{lead} approach samples");
    for (a, l) in [(0, 2), (1, 3)] {
        let whole: Vec<f64> = c.approach_axle_acc[a]
            .iter()
            .chain(&c.axle_acc[a])
            .copied()
            .collect();
        let want = lowpass(&lowpass(&whole, dx, lp), dx, lp)[lead..].to_vec();
        let got: Vec<f64> = sig[l].iter().map(|&v| v as f64).collect();
        let n = got.len();
        let err: Vec<f64> = (0..n).map(|k| got[k] - want[k]).collect();
        let rel = rms(&err) / rms(&want);
        eprintln!("locked{}: rms error {rel:.3e} of the axle's", a + 1);
        assert!(rel < 1e-6, "{rel}");
    }
}

/// On a rigid bridge (as in the apparent-profile test) every pass's locked
/// channel is the nominal pass's axle signal, whatever its speed: passes
/// at other entry speeds (σ = 0.1 m/s about 2 m/s) whose speed changes
/// (σ = 4 % over the bridge), against the nominal pass's axle through the
/// same two low-passes. The axle channel of the same passes, against the
/// same oracle, shows what the locking removes. Bound: rms error ≤ 3 % of
/// the oracle's over the record less 1 m at each end (what is left of the
/// vehicle's entry state after the approach, and the resampler's one-sided
/// kernel at the ends), and ≤ 1/20 of the axle channel's error; measured
/// 0.13–1.3 % against the axle channel's 36–66 % (6 % off the speed
/// gives 1.3 %, the start's share decaying over the first metres).
#[test]
fn the_locked_axle_is_the_nominal_axle_at_every_speed() {
    let (s, jobs, nominal) = rigid_passes(&["locked1", "axle1"]);
    let dx = 0.02;
    let lp = nominal.cutoff_hz / 2.0;
    let axle0: Vec<f64> = simulated(&s, &nominal)[1]
        .iter()
        .map(|&v| v as f64)
        .collect();
    let want = lowpass(&lowpass(&axle0, dx, lp), dx, lp);
    let n = want.len();
    let m = (1.0 / dx).round() as usize;
    let rel = |x: &[f32], w: &[f64]| {
        let e: Vec<f64> = (m..n - m).map(|k| x[k] as f64 - w[k]).collect();
        rms(&e) / rms(&w[m..n - m])
    };
    for j in jobs.iter().take(4) {
        let sig = simulated(&s, j);
        let locked = rel(&sig[0], &want);
        let axle = rel(&sig[1], &axle0);
        eprintln!(
            "speed {:.4} m/s, change {:+.4}: locked error {locked:.3e}, axle error {axle:.3e}",
            j.draw.speed, j.draw.speed_change
        );
        assert!(locked < 0.03 && locked < 0.05 * axle, "{locked} vs {axle}");
    }
}

/// The curvature formula Z″ = (z̈ − a·ż/v)/v² against a surface known in
/// position, Z(x) = sin(kx) with k = 2π/1.3 m⁻¹, under a vehicle speeding
/// up from 2 m/s at 0.5 m/s² (z(t) = Z(x(t)), ż and z̈ by the chain rule),
/// over a frame whose second half is the first reversed with its velocity
/// negated, as the mirror extension leaves it: every sample within 1e-12
/// of −k²·sin(kx) (the velocity term is up to a/(v²k) = 2.6 % of the
/// curvature here, so a lost or sign-flipped term fails by far).
#[test]
fn the_curvature_on_the_grid_is_the_surface_s() {
    use driveby::physics::locked::curvature;
    let (k, v0, a0, fs, n) = (std::f64::consts::TAU / 1.3, 2.0, 0.5, 100.0, 400);
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let x: Vec<f64> = t.iter().map(|&t| v0 * t + 0.5 * a0 * t * t).collect();
    let v: Vec<f64> = t.iter().map(|&t| v0 + a0 * t).collect();
    let zd: Vec<f64> = (0..n).map(|i| k * (k * x[i]).cos() * v[i]).collect();
    let zdd: Vec<f64> = (0..n)
        .map(|i| -k * k * (k * x[i]).sin() * v[i] * v[i] + k * (k * x[i]).cos() * a0)
        .collect();
    let acc: Vec<f64> = zdd.iter().chain(zdd.iter().rev()).copied().collect();
    let vel: Vec<f64> = zd
        .iter()
        .copied()
        .chain(zd.iter().rev().map(|u| -u))
        .collect();
    let c = curvature(&acc, &vel, &v, &vec![a0; n]);
    for (i, got) in c.iter().enumerate() {
        let m = if i < n { i } else { 2 * n - 1 - i };
        let want = -k * k * (k * x[m]).sin();
        assert!((got - want).abs() < 1e-12, "sample {i}: {got} vs {want}");
    }
}

/// `driveby compare --vehicle`'s apparent profile of a measured record
/// ([`driveby::compare::profile::profiles_on_grid`]): on a rigid bridge it
/// is the road under the front wheel, through the same filters, for the
/// nominal pass and for passes at other speeds whose speed changes within
/// the crossing (the record's own x(t) carries it to the grid), as the
/// studies' channel above. The record is the crossing's axle signals with
/// their positions, as a logger would give them. Bound as above: rms error
/// ≤ 1 % of the filtered road's rms over the record less 1 m at each end.
#[test]
fn compare_apparent_profile_on_a_rigid_bridge_is_the_road() {
    let (_, mut jobs, nominal) = rigid_passes(&["profile1"]);
    jobs.insert(0, nominal);
    let mut cache = BridgeCache::default();
    cache.prepare(&jobs[..5]).unwrap();
    for j in jobs.iter().take(5) {
        let bridge = cache.get(&j.setup.beam);
        let v = j.setup.vehicle.build("").unwrap();
        let mut spec = j.setup.crossing.clone();
        spec.road.seed = j.road_seed.unwrap();
        let c = simulate_driven(bridge, &v, &spec, j.draw.accel, SolverKind::Modal).unwrap();
        let length = 15.0 + v.wheelbase();
        let record = driveby::compare::align::Aligned {
            fs: spec.fs,
            x_front: c.x_front.clone(),
            signals: c.axle_acc.clone(),
            t0: 0.0,
            entry_s: 0.0,
            mean_speed: length / c.t[c.t.len() - 1],
            speed_range: (j.draw.speed, j.draw.speed),
        };
        let dx = j.nominal.0 / j.nominal.1;
        let n = (length / dx).floor() as usize + 1;
        let got = driveby::compare::profile::profiles_on_grid(
            &v,
            &record,
            j.cutoff_hz,
            dx,
            n,
            j.profile_cut,
        )
        .unwrap();
        assert_eq!(got.len(), 3, "profile1, profile2, profile_residual");
        let r = RoadProfile::new(&spec.road);
        let z: Vec<f64> = (0..n).map(|k| r.eval(k as f64 * dx).0).collect();
        let (got, want) = if j.draw.accel == 0.0 {
            (
                got[0].clone(),
                through_filters(&z, dx, j.cutoff_hz / j.draw.speed, j.profile_cut),
            )
        } else {
            (
                lowpass(&got[0], dx, 4.0),
                through_filters(&z, dx, 4.0, j.profile_cut),
            )
        };
        let m = (1.0 / dx).round() as usize;
        let err: Vec<f64> = (m..n - m).map(|k| got[k] - want[k]).collect();
        let rel = rms(&err) / rms(&want[m..n - m]);
        eprintln!(
            "compare: speed {:.4} m/s, change {:+.4}: rms error {:.3e} of the road's",
            j.draw.speed, j.draw.speed_change, rel
        );
        assert!(rel < 0.01, "{rel}");
    }
}
