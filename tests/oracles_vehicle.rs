//! Vehicle-side oracles (MODEL.md §1, §3, §4, §7): the suspension damper's
//! road input, the interaction (contact) forces, the asymmetric laboratory
//! vehicles, and the half-car on a rough road against an independent coupled
//! modal solution. Every expected value is computed here from MODEL.md's
//! equations and tables, with parameters written in this file; nothing is
//! compared against numbers the engine printed earlier.

use std::f64::consts::PI;
use std::sync::Arc;

use driveby::physics::beam::{BeamSpec, Preset};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{parked, simulate, Crossing, CrossingSpec};
use driveby::physics::road::{RoadClass, RoadFile, RoadProfile, RoadSpec};
use driveby::physics::vehicle::{Vehicle, VehicleKind, VehicleSpec};

/// Gravity (m/s²), MODEL.md.
const GRAV: f64 = 9.81;
/// Paper half-car (MODEL.md §1).
const HC_MASS: f64 = 18_000.0;
const HC_INERTIA: f64 = 103_840.0;
const HC_K: f64 = 1.42e6;
const HC_C: f64 = 1.0e4;
const HC_D: f64 = 2.375;
/// Laboratory vehicles (MODEL.md §7, Table 2): axle masses (kg), K (N/m), C (N s/m).
const TABLE2: [([f64; 2], [f64; 2], [f64; 2]); 3] = [
    ([7.9, 13.445], [2680.0, 4570.0], [16.006, 27.762]),
    ([7.9, 13.445], [4290.0, 7310.0], [13.991, 35.112]),
    ([8.355, 17.530], [2700.0, 5940.0], [18.023, 65.829]),
];
/// Laboratory axle spacing (m).
const LAB_S: f64 = 0.4;
/// Output rate of every crossing here (Hz); 1/FS is a whole number of RK4 steps.
const FS: f64 = 200.0;
/// RK4 step of the independent solutions (s): 500 steps per output sample.
const H_RK4: f64 = 1e-5;

fn rel_l2(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

fn rms(a: &[f64]) -> f64 {
    (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt()
}

fn mean(a: &[f64]) -> f64 {
    a.iter().sum::<f64>() / a.len() as f64
}

fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// One wheel of the independent vehicle model: `offset` behind the front
/// axle, spring `k`, dashpot `c`, top point `e·v`, static load `p` (N, down).
struct RefAxle {
    offset: f64,
    k: f64,
    c: f64,
    e: [f64; 2],
    p: f64,
}

/// The independent vehicle: diagonal mass, DOFs measured from static
/// equilibrium, every stiffness and damping passing through the axles.
struct RefCar {
    n: usize,
    mass: [f64; 2],
    axles: Vec<RefAxle>,
}

impl RefCar {
    fn sprung_mass(m: f64, k: f64, c: f64) -> Self {
        RefCar {
            n: 1,
            mass: [m, 0.0],
            axles: vec![RefAxle {
                offset: 0.0,
                k,
                c,
                e: [1.0, 0.0],
                p: m * GRAV,
            }],
        }
    }

    /// Half-car with lever arms a_1 = +D1, a_2 = −D2 and P_1 = m g D2/(D1+D2),
    /// P_2 = m g D1/(D1+D2) (MODEL.md §1).
    fn half_car(m: f64, inertia: f64, k: [f64; 2], c: [f64; 2], d: [f64; 2]) -> Self {
        let wb = d[0] + d[1];
        RefCar {
            n: 2,
            mass: [m, inertia],
            axles: vec![
                RefAxle {
                    offset: 0.0,
                    k: k[0],
                    c: c[0],
                    e: [1.0, d[0]],
                    p: m * GRAV * d[1] / wb,
                },
                RefAxle {
                    offset: wb,
                    k: k[1],
                    c: c[1],
                    e: [1.0, -d[1]],
                    p: m * GRAV * d[0] / wb,
                },
            ],
        }
    }

    fn paper(c: f64) -> Self {
        Self::half_car(HC_MASS, HC_INERTIA, [HC_K; 2], [c; 2], [HC_D; 2])
    }

    /// Static state on rigid ground displaced by `r_i`: K_v v0 = Σ k_i e_iᵀ r_i.
    fn static_on_road(&self, r: &[f64]) -> [f64; 2] {
        let n = self.n;
        let kv = nalgebra::DMatrix::from_fn(n, n, |i, j| {
            self.axles.iter().map(|a| a.k * a.e[i] * a.e[j]).sum()
        });
        let rhs = nalgebra::DVector::from_fn(n, |i, _| {
            self.axles
                .iter()
                .zip(r)
                .map(|(a, r)| a.k * a.e[i] * r)
                .sum()
        });
        let sol = kv.lu().solve(&rhs).expect("K_v is non-singular");
        let mut out = [0.0; 2];
        out[..n].copy_from_slice(sol.as_slice());
        out
    }
}

/// Simply supported beam in analytic sine modes φ_j = sin(jπx/L), modal mass
/// µL/2, modal damping α + βω_j² from Rayleigh on the analytic ω_1, ω_2.
struct RefBeam {
    span: f64,
    mu: f64,
    omega: Vec<f64>,
    damp: Vec<f64>,
}

impl RefBeam {
    fn new(span: f64, ej: f64, mu: f64, xi: f64, n_modes: usize) -> Self {
        assert!(n_modes <= MAX_MODES);
        let omega: Vec<f64> = (1..=n_modes)
            .map(|j| (j as f64 * PI / span).powi(2) * (ej / mu).sqrt())
            .collect();
        let (w1, w2) = (omega[0], omega[1]);
        let (alpha, beta) = (2.0 * xi * w1 * w2 / (w1 + w2), 2.0 * xi / (w1 + w2));
        let damp = omega.iter().map(|w| alpha + beta * w * w).collect();
        RefBeam {
            span,
            mu,
            omega,
            damp,
        }
    }

    /// sin(jπx/L), j = 1..n, by the Chebyshev recurrence.
    fn shapes(&self, x: f64, out: &mut [f64; MAX_MODES]) {
        let a = PI * x / self.span;
        let (s1, c2) = (a.sin(), 2.0 * a.cos());
        let (mut prev, mut cur) = (0.0, s1);
        for o in out.iter_mut().take(self.omega.len()) {
            *o = cur;
            let next = c2 * cur - prev;
            prev = cur;
            cur = next;
        }
    }
}

const MAX_MODES: usize = 32;

/// The responses of the independent solution at the engine's sample times.
struct RefRecord {
    axle_acc: Vec<Vec<f64>>,
    /// F_i − P_i (N, upwards on the bridge).
    contact: Vec<Vec<f64>>,
    mid_disp: Vec<f64>,
}

/// The coupled problem of MODEL.md §1 and §3 written independently: state
/// [v, v̇, q, q̇]; suspension force F_i = k_i(e_i·v − z_i) + c_i(e_i·v̇ − ż_i)
/// with z_i = w(x_i) + r(x_i), ż_i = ẇ(x_i) + c r'(x_i) (no convective term);
/// M v̈ = −Σ e_iᵀ F_i; q̈_j + (α+βω_j²) q̇_j + ω_j² q_j = (2/µL) Σ φ_j(x_i)(F_i − P_i)
/// for axles on the span. Without a beam the ground is rigid (w = 0).
struct RefModel<'a> {
    car: &'a RefCar,
    beam: Option<&'a RefBeam>,
    speed: f64,
    road: &'a dyn Fn(f64) -> (f64, f64),
}

impl RefModel<'_> {
    fn n_modes(&self) -> usize {
        self.beam.map_or(0, |b| b.omega.len())
    }

    /// Derivative of the state; returns the suspension forces F_i.
    fn rhs(&self, t: f64, s: &[f64], ds: &mut [f64]) -> [f64; 2] {
        let nv = self.car.n;
        let nm = self.n_modes();
        let (v, rest) = s.split_at(nv);
        let (vd, rest) = rest.split_at(nv);
        let (q, qd) = rest.split_at(nm);
        let mut f = [0.0; 2];
        let mut phi = [[0.0; MAX_MODES]; 2];
        let mut on = [false; 2];
        for (i, a) in self.car.axles.iter().enumerate() {
            let x = self.speed * t - a.offset;
            let (r, slope) = (self.road)(x);
            let (mut w, mut wd) = (0.0, 0.0);
            if let Some(b) = self.beam {
                if (0.0..=b.span).contains(&x) {
                    on[i] = true;
                    b.shapes(x, &mut phi[i]);
                    for j in 0..nm {
                        w += phi[i][j] * q[j];
                        wd += phi[i][j] * qd[j];
                    }
                }
            }
            let rho: f64 = (0..nv).map(|k| a.e[k] * v[k]).sum();
            let rhod: f64 = (0..nv).map(|k| a.e[k] * vd[k]).sum();
            f[i] = a.k * (rho - w - r) + a.c * (rhod - wd - self.speed * slope);
        }
        for k in 0..nv {
            ds[k] = vd[k];
            let force: f64 = self
                .car
                .axles
                .iter()
                .zip(&f)
                .map(|(a, fi)| -a.e[k] * fi)
                .sum();
            ds[nv + k] = force / self.car.mass[k];
        }
        if let Some(b) = self.beam {
            let g = 2.0 / (b.mu * b.span);
            for j in 0..nm {
                let mut load = 0.0;
                for (i, a) in self.car.axles.iter().enumerate() {
                    if on[i] {
                        load += phi[i][j] * (f[i] - a.p);
                    }
                }
                ds[2 * nv + j] = qd[j];
                ds[2 * nv + nm + j] = -b.damp[j] * qd[j] - b.omega[j].powi(2) * q[j] + g * load;
            }
        }
        f
    }

    /// RK4 at step `h` from t0 = −n_pre/fs, vehicle in static equilibrium on
    /// the road with zero velocity, bridge at rest; samples at k/fs, k = 0..n_out.
    fn run(&self, n_pre: usize, n_out: usize, h: f64) -> RefRecord {
        let nv = self.car.n;
        let nm = self.n_modes();
        let na = self.car.axles.len();
        let every = (1.0 / (FS * h)).round() as usize;
        assert!((every as f64 * h * FS - 1.0).abs() < 1e-12);
        let skip = n_pre * every;
        let time = |step: usize| (step as f64 - skip as f64) * h;
        let t0 = time(0);
        let r0: Vec<f64> = self
            .car
            .axles
            .iter()
            .map(|a| (self.road)(self.speed * t0 - a.offset).0)
            .collect();
        let v0 = self.car.static_on_road(&r0);
        let n = 2 * nv + 2 * nm;
        let mut s = vec![0.0; n];
        s[..nv].copy_from_slice(&v0[..nv]);
        let mut rec = RefRecord {
            axle_acc: vec![Vec::with_capacity(n_out); na],
            contact: vec![Vec::with_capacity(n_out); na],
            mid_disp: Vec::with_capacity(n_out),
        };
        let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
        );
        let mut step = 0usize;
        loop {
            let t = time(step);
            if step >= skip && (step - skip).is_multiple_of(every) {
                let f = self.rhs(t, &s, &mut k1);
                for (i, a) in self.car.axles.iter().enumerate() {
                    let acc: f64 = (0..nv).map(|k| a.e[k] * k1[nv + k]).sum();
                    rec.axle_acc[i].push(acc);
                    rec.contact[i].push(f[i] - a.p);
                }
                let mid = match self.beam {
                    Some(b) => {
                        let mut phi = [0.0; MAX_MODES];
                        b.shapes(b.span / 2.0, &mut phi);
                        (0..nm).map(|j| phi[j] * s[2 * nv + j]).sum()
                    }
                    None => 0.0,
                };
                rec.mid_disp.push(mid);
                if rec.mid_disp.len() == n_out {
                    return rec;
                }
            }
            self.rhs(t, &s, &mut k1);
            for i in 0..n {
                tmp[i] = s[i] + 0.5 * h * k1[i];
            }
            self.rhs(t + 0.5 * h, &tmp, &mut k2);
            for i in 0..n {
                tmp[i] = s[i] + 0.5 * h * k2[i];
            }
            self.rhs(t + 0.5 * h, &tmp, &mut k3);
            for i in 0..n {
                tmp[i] = s[i] + h * k3[i];
            }
            self.rhs(t + h, &tmp, &mut k4);
            for i in 0..n {
                s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            step += 1;
        }
    }
}

/// Samples of the approach before t = 0, as the engine counts them.
fn n_pre(approach: f64, speed: f64) -> usize {
    (approach / speed * FS).ceil() as usize
}

/// A road file sampled every `dx` (m) from the start of the approach (rear
/// axle at t0) to beyond the front axle's last position, with 5 cm margins.
fn road_file(
    name: &str,
    approach: f64,
    span: f64,
    wheelbase: f64,
    dx: f64,
    r: impl Fn(f64) -> f64,
) -> Arc<RoadFile> {
    let lo = -approach - wheelbase - 0.05;
    let hi = span + wheelbase + 0.05;
    let n = ((hi - lo) / dx).ceil() as usize + 1;
    let x: Vec<f64> = (0..n).map(|k| lo + k as f64 * dx).collect();
    let rs: Vec<f64> = x.iter().map(|&x| r(x)).collect();
    Arc::new(RoadFile::from_samples(name, x, rs).unwrap())
}

fn file_road(file: Arc<RoadFile>) -> RoadSpec {
    RoadSpec {
        file: Some(file),
        ..Default::default()
    }
}

fn halfcar(damping: f64) -> Vehicle {
    VehicleSpec {
        kind: Some(VehicleKind::HalfCar),
        damping: Some(damping),
        ..Default::default()
    }
    .build("--")
    .unwrap()
}

fn lab(i: usize) -> Vehicle {
    let kind = [VehicleKind::LabV1, VehicleKind::LabV2, VehicleKind::LabV3][i];
    VehicleSpec {
        kind: Some(kind),
        ..Default::default()
    }
    .build("--")
    .unwrap()
}

/// Table 2 row i: total mass, D1 = s·m2/m, D2 = s·m1/m (centre of gravity
/// placed by the axle masses, MODEL.md §7).
fn lab_geometry(i: usize) -> (f64, [f64; 2]) {
    let (ms, _, _) = TABLE2[i];
    let m = ms[0] + ms[1];
    (m, [LAB_S * ms[1] / m, LAB_S * ms[0] / m])
}

/// One road case of the damper oracle: elevation r(x) (m) and slope r'(x).
struct Road {
    name: &'static str,
    f: Box<dyn Fn(f64) -> (f64, f64)>,
}

/// A sinusoid of amplitude `amp` (m) and wavelength `lambda` (m) everywhere,
/// plus a cosine bump of height `bump` (m) and length `lb` (m) starting at `xb`.
fn sine_and_bump(amp: f64, lambda: f64, bump: f64, xb: f64, lb: f64) -> impl Fn(f64) -> (f64, f64) {
    move |x: f64| {
        let k = 2.0 * PI / lambda;
        let (mut r, mut d) = (amp * (k * x).sin(), amp * k * (k * x).cos());
        if (xb..=xb + lb).contains(&x) {
            let kb = 2.0 * PI / lb;
            r += bump / 2.0 * (1.0 - (kb * (x - xb)).cos());
            d += bump / 2.0 * kb * (kb * (x - xb)).sin();
        }
        (r, d)
    }
}

/// **Suspension damper, rigid bridge.** A sprung mass with 10 % damping and
/// the paper half-car with C = 1e4 and C = 1e5 N s/m per axle drive at 5 m/s
/// over roads given as files (1 mm samples): a sinusoid at the vehicle's
/// resonance (c/λ = f_n) and cosine bumps on the bridge. The bridge is the
/// 15 m beam with EJ × 1e6, so its deflection is negligible (checked against
/// the road with `mid_disp`). Oracle: the vehicle's own equations
/// M v̈ + Σ e_iᵀ[k_i(e_i v − r_i) + c_i(e_i v̇ − ṙ_i)] = 0 with r_i = r(x_i(t)),
/// ṙ_i = c r'(x_i(t)) from the analytic road function, integrated by RK4
/// (h = 1e-5 s) from static equilibrium on the road at t0 = −approach/c. Axle
/// accelerations and suspension forces F_i = contact_i + P_i over the whole
/// record agree (relative L2) and the error falls as Δt halves. Also the road
/// the engine consumed is r(x_i) at the recorded positions. A model that
/// uses −ṙ in the damper fails (the road-rate input changes sign).
#[test]
fn suspension_damper_against_rigid_ground_ode() {
    let c = 5.0;
    let approach = 6.0;
    let mut spec = BeamSpec::preset(Preset::Span15).unwrap();
    spec.ej *= 1e6;
    let bridge = BridgeModel::new(&spec);
    let span = spec.span;

    // Sprung mass 5750 kg on 1.595e6 N/m: f_n = 2.65 Hz; C = 2e4 is ζ = 10.4 %.
    let (sm_m, sm_k, sm_c): (f64, f64, f64) = (5750.0, 1.595e6, 2.0e4);
    let zeta = sm_c / (2.0 * (sm_k * sm_m).sqrt());
    assert!((zeta - 0.104).abs() < 0.001, "ζ = {zeta}");
    let f_sm = (sm_k / sm_m).sqrt() / (2.0 * PI);
    let sm = VehicleSpec {
        kind: Some(VehicleKind::SprungMass),
        mass: Some(sm_m),
        stiffness: Some(sm_k),
        damping: Some(sm_c),
        ..Default::default()
    }
    .build("--")
    .unwrap();
    // Paper half-car: bounce 2.00 Hz, pitch 1.98 Hz. The bumps' edges, where
    // r'' jumps, lie halfway between output samples (every c/fs = 25 mm):
    // there the file's central-difference slope errs by c·dx·|Δr''|/4 (5e-4
    // m/s at 2 mm), which C/m turns into 3e-3 m/s² of acceleration at a
    // sample sitting on an edge (measured with edges at 5.000 m), an error
    // of the road file, not of the engine.
    let cases: Vec<(&str, Vehicle, RefCar, Road)> = vec![
        (
            "sprung mass C=2e4, resonant sine 3 mm",
            sm,
            RefCar::sprung_mass(sm_m, sm_k, sm_c),
            Road {
                name: "sine",
                f: Box::new(sine_and_bump(3e-3, c / f_sm, 0.0, 0.0, 1.0)),
            },
        ),
        (
            "half-car C=1e4, 2 Hz sine 3 mm + 10 mm cosine bump",
            halfcar(HC_C),
            RefCar::paper(HC_C),
            Road {
                name: "sine+bump",
                f: Box::new(sine_and_bump(3e-3, c / 2.0, 10e-3, 5.0125, 1.0)),
            },
        ),
        (
            "half-car C=1e5, 2 Hz sine 3 mm + 10 mm cosine bump",
            halfcar(1e5),
            RefCar::paper(1e5),
            Road {
                name: "sine+bump",
                f: Box::new(sine_and_bump(3e-3, c / 2.0, 10e-3, 5.0125, 1.0)),
            },
        ),
        (
            "half-car C=1e5, 20 mm cosine bump only",
            halfcar(1e5),
            RefCar::paper(1e5),
            Road {
                name: "bump",
                f: Box::new(sine_and_bump(0.0, 1.0, 20e-3, 3.0125, 1.5)),
            },
        ),
    ];
    let mut failures = Vec::new();
    for (label, veh, rc, road) in &cases {
        let wb = veh.wheelbase();
        let file = road_file(road.name, approach, span, wb, 1e-3, |x| (road.f)(x).0);
        let run = |dt: f64| {
            simulate(
                &bridge,
                veh,
                &CrossingSpec {
                    speed: c,
                    dt,
                    fs: FS,
                    approach: Some(approach),
                    road: file_road(file.clone()),
                    ..Default::default()
                },
            )
            .unwrap()
        };
        let outs: Vec<Crossing> = [1e-3, 5e-4, 2.5e-4].into_iter().map(run).collect();
        let n_out = outs[0].t.len();
        let reference = RefModel {
            car: rc,
            beam: None,
            speed: c,
            road: &road.f,
        }
        .run(n_pre(approach, c), n_out, H_RK4);
        let na = rc.axles.len();
        // The engine consumed r(x_i) and c r'(x_i) at the recorded positions.
        // 1 mm Hermite cells with central-difference slopes: |Δr| measured
        // ≤ 1e-16 m (samples fall on knots) and |Δṙ| ≤ 1.1e-6 m/s, the
        // c·r'''dx²/6 slope error of the bump. A wrong position or speed
        // would show as |Δr| ~ mm, so 1e-9 m and 1e-5 m/s are generous.
        let last = outs.last().unwrap();
        let (mut dr, mut drd) = (0.0f64, 0.0f64);
        for (i, a) in rc.axles.iter().enumerate() {
            for (k, &t) in last.t.iter().enumerate() {
                let (r, s) = (road.f)(c * t - a.offset);
                dr = dr.max((last.road[i][k] - r).abs());
                drd = drd.max((last.road_rate[i][k] - c * s).abs());
            }
        }
        let mut errs = Vec::new();
        for o in &outs {
            let mut worst = 0.0f64;
            for i in 0..na {
                let ea = rel_l2(&o.axle_acc[i], &reference.axle_acc[i]);
                let f: Vec<f64> = o.contact_force[i]
                    .iter()
                    .map(|x| x + rc.axles[i].p)
                    .collect();
                let fr: Vec<f64> = reference.contact[i]
                    .iter()
                    .map(|x| x + rc.axles[i].p)
                    .collect();
                let ef = rel_l2(&f, &fr);
                worst = worst.max(ea).max(ef);
            }
            errs.push(worst);
        }
        // Bridge deflection against the road the wheels see.
        let road_amp = max_abs(&last.road[0]);
        let w_rel = max_abs(&last.mid_disp) / road_amp;
        eprintln!(
            "damper, {label}: worst rel L2 (axle acc, F_i) at dt 1e-3/5e-4/2.5e-4: \
             {:.2e} {:.2e} {:.2e}; |w_mid|/|r| = {w_rel:.1e}; road |Δr| {dr:.1e} m, |Δṙ| {drd:.1e} m/s",
            errs[0], errs[1], errs[2]
        );
        // All cases run before any assertion, so a failure shows every case.
        let road_ok = dr < 1e-9 && drd < 1e-5;
        if !road_ok {
            failures.push(format!("{label}: road consumed {dr} {drd}"));
        }
        // Static deflection under the half-car ~7e-10 m against mm of road.
        let rigid = w_rel < 1e-6;
        if !rigid {
            failures.push(format!("{label}: bridge not rigid, {w_rel}"));
        }
        // Wilson-θ is second order: each halving measured to cut the error
        // 3.9–4.2×; 3× allows for the floor of the road file (its slope error
        // c·r'''dx²/6 times C is ~1e-6 of F at 1 mm; at 2 mm it was 3e-5 and
        // stalled the C = 1e5 case). The finest errors measured 7e-6..3.1e-5.
        let converging = errs[1] < errs[0] / 3.0 && errs[2] < errs[1] / 3.0;
        if !converging {
            failures.push(format!("{label}: not converging {errs:?}"));
        }
        let within = errs[2] < TOL_DAMPER;
        if !within {
            failures.push(format!("{label}: {errs:?} above {TOL_DAMPER}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
/// 3× the largest error measured at Δt = 2.5e-4 s (3.08e-5, the sprung mass).
const TOL_DAMPER: f64 = 1e-4;

/// **Parked vehicles' interaction forces.** The paper half-car on the 15 m
/// beam and the laboratory vehicles V1–V3 on the laboratory beam, parked
/// (damped suspensions, 60 s), press on the bridge with contact forces
/// F_i − P_i = −P_i: at rest the vehicle's equations force F_i = 0 (its K_v is
/// non-singular). P_1 = m g D2/(D1+D2), P_2 = m g D1/(D1+D2), with the lab
/// vehicles' centre of gravity placed by the Table 2 axle masses, so that
/// P_i = m_i g from Table 2 written here (not the engine's static loads).
#[test]
fn parked_contact_forces_equal_static_axle_loads() {
    let b15 = BeamSpec::preset(Preset::Span15).unwrap();
    let bridge15 = BridgeModel::new(&b15);
    let blab = BeamSpec::preset(Preset::Lab).unwrap();
    let bridge_lab = BridgeModel::new(&blab);
    let mut cases: Vec<(String, &BridgeModel, Vehicle, [f64; 2], f64)> = Vec::new();
    let wb = 2.0 * HC_D;
    cases.push((
        "halfcar".into(),
        &bridge15,
        halfcar(HC_C),
        [HC_MASS * GRAV * HC_D / wb, HC_MASS * GRAV * HC_D / wb],
        b15.span / 2.0 + HC_D,
    ));
    for (i, (ms, _, _)) in TABLE2.iter().enumerate() {
        let (m, d) = lab_geometry(i);
        let p = [m * GRAV * d[1] / LAB_S, m * GRAV * d[0] / LAB_S];
        // The centre of gravity by the axle masses: P_i = m_i g.
        assert!((p[0] - ms[0] * GRAV).abs() < 1e-9 && (p[1] - ms[1] * GRAV).abs() < 1e-9);
        cases.push((
            format!("lab-v{}", i + 1),
            &bridge_lab,
            lab(i),
            p,
            blab.span / 2.0 + d[0],
        ));
    }
    for (name, bridge, veh, p, x_front) in &cases {
        let out = parked(bridge, veh, *x_front, 60.0, 1e-3).unwrap();
        let err: Vec<f64> = (0..2)
            .map(|i| (out.contact_force[i] + p[i]).abs() / p[i])
            .collect();
        eprintln!(
            "parked {name}: contact {:?} N vs −P {:?} N, rel err {:.1e} {:.1e}",
            out.contact_force, p, err[0], err[1]
        );
        // Residual motion after 60 s: the slowest decay is the lab beam's
        // 1.6 % at 2.53 Hz, e^(−0.016·15.9·60) ≈ 2e-7 of the start-up;
        // measured 6e-15 (half-car), 4.5e-9, 1.5e-7, 9e-11 (V1–V3).
        assert!(
            err[0] < TOL_PARKED && err[1] < TOL_PARKED,
            "{name}: {err:?}"
        );
        assert!(
            out.contact_force.iter().all(|f| *f < 0.0),
            "{name}: not downwards"
        );
    }
}
/// 7× the largest error measured (lab-v2, 1.5e-7); the swapped split errs by 0.7.
const TOL_PARKED: f64 = 1e-6;

/// **Interaction forces in motion: the body's balances.** The paper half-car
/// and the quarter-car on a class A road. With DOFs measured from static
/// equilibrium, F_i = contact_i + P_i and MODEL.md §1: m ÿ = −Σ F_i,
/// I θ̈ = −Σ a_i F_i (Σ a_i P_i = 0), so −Σ contact_i = W + m ÿ_s and
/// Σ a_i contact_i = −I θ̈ (a_1 = D1, a_2 = −D2); for the quarter-car the
/// internal suspension cancels: −contact = (m_s + m_u) g + m_s ÿ_s + m_u ÿ_u.
/// Wilson-θ balances at t + θΔt, not at the samples, so the residual at the
/// samples is O(Δt²): it must fall as Δt halves and be small against the
/// force fluctuation. The mean contact force is ≈ −P_i (downwards).
#[test]
fn contact_forces_balance_body_in_motion() {
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let road = RoadSpec {
        class: Some(RoadClass::A),
        seed: 5,
        ..Default::default()
    };
    let run = |veh: &Vehicle, dt: f64| {
        simulate(
            &bridge,
            veh,
            &CrossingSpec {
                speed: 10.0,
                dt,
                fs: FS,
                road: road.clone(),
                ..Default::default()
            },
        )
        .unwrap()
    };
    let dts = [1e-3, 5e-4, 2.5e-4];

    // Half-car.
    let hc = halfcar(HC_C);
    let (m, inertia, w) = (HC_MASS, HC_INERTIA, HC_MASS * GRAV);
    let p_hc = [w / 2.0, w / 2.0];
    let mut res = Vec::new();
    for &dt in &dts {
        let o = run(&hc, dt);
        let sum: Vec<f64> = (0..o.t.len())
            .map(|k| o.contact_force[0][k] + o.contact_force[1][k])
            .collect();
        let mom: Vec<f64> = (0..o.t.len())
            .map(|k| HC_D * o.contact_force[0][k] - HC_D * o.contact_force[1][k])
            .collect();
        let rf: Vec<f64> = (0..o.t.len())
            .map(|k| -sum[k] - w - m * o.dof_acc[0][k])
            .collect();
        let rm: Vec<f64> = (0..o.t.len())
            .map(|k| mom[k] + inertia * o.dof_acc[1][k])
            .collect();
        let ms = mean(&sum);
        let fluct: Vec<f64> = sum.iter().map(|x| x - ms).collect();
        let ef = rms(&rf) / rms(&fluct);
        let em = rms(&rm) / rms(&mom);
        let means = [mean(&o.contact_force[0]), mean(&o.contact_force[1])];
        let mean_err = (0..2)
            .map(|i| (means[i] + p_hc[i]).abs() / p_hc[i])
            .fold(0.0, f64::max);
        eprintln!(
            "half-car balance dt {dt:.1e}: force residual {ef:.2e}, moment residual {em:.2e} \
             (of the fluctuation); mean contact {means:?} vs −P {:.0} (rel {mean_err:.1e})",
            p_hc[0]
        );
        // The mean dynamic wheel load over one crossing of a class A road is
        // measured 2.6e-3 of P; 0.01 (and a flipped sign, error 2) fails.
        assert!(mean_err < 0.01, "mean contact force {means:?}");
        res.push((ef, em));
    }
    // Measured to fall 3.8–4.0× per halving (O(Δt²)); 3× asserted.
    for k in 1..res.len() {
        assert!(
            res[k].0 < res[k - 1].0 / 3.0 && res[k].1 < res[k - 1].1 / 3.0,
            "half-car residuals not falling with Δt: {res:?}"
        );
    }
    assert!(
        res[2].0 < TOL_BALANCE_HC && res[2].1 < TOL_BALANCE_HC,
        "half-car: {res:?}"
    );

    // Quarter-car: defaults of vehicle.rs (4500 kg on 5e5 N/m over 500 kg on a 2e6 N/m tyre).
    let qc = VehicleSpec {
        kind: Some(VehicleKind::QuarterCar),
        ..Default::default()
    }
    .build("--")
    .unwrap();
    let (qms, qmu) = (4500.0, 500.0);
    assert_eq!((qc.mass[0][0], qc.mass[1][1]), (qms, qmu));
    let wq = (qms + qmu) * GRAV;
    let mut resq = Vec::new();
    for &dt in &dts {
        let o = run(&qc, dt);
        let cf = &o.contact_force[0];
        let r: Vec<f64> = (0..o.t.len())
            .map(|k| -cf[k] - wq - qms * o.dof_acc[0][k] - qmu * o.dof_acc[1][k])
            .collect();
        let mc = mean(cf);
        let fluct: Vec<f64> = cf.iter().map(|x| x - mc).collect();
        let e = rms(&r) / rms(&fluct);
        let mean_err = (mc + wq).abs() / wq;
        eprintln!(
            "quarter-car balance dt {dt:.1e}: residual {e:.2e} of the fluctuation; \
             mean contact {mc:.1} vs −W {:.1} (rel {mean_err:.1e})",
            -wq
        );
        // Measured 1.2e-3 of W.
        assert!(mean_err < 0.01, "quarter-car mean contact {mc}");
        resq.push(e);
    }
    // Measured to fall 4.0× per halving; 3× asserted.
    assert!(
        resq[1] < resq[0] / 3.0 && resq[2] < resq[1] / 3.0,
        "quarter-car residual not falling: {resq:?}"
    );
    assert!(resq[2] < TOL_BALANCE_QC, "quarter-car: {resq:?}");
}
/// Half-car balance residual at Δt = 2.5e-4 s, of the force (moment)
/// fluctuation: measured 3.1e-6 (4.8e-6); 4× margin.
const TOL_BALANCE_HC: f64 = 2e-5;
/// Quarter-car (11 Hz wheel hop, larger (ωΔt)²): measured 7.9e-5; 4× margin.
const TOL_BALANCE_QC: f64 = 3e-4;

/// **Asymmetric laboratory vehicles.** Static axle loads P_i = m_i g from
/// the Table 2 axle masses, and both natural frequencies as the roots of
/// det(K − ω²M) = 0 with M = diag(m, I) (I the vehicle's pitch inertia),
/// K = [[k1+k2, k1D1 − k2D2], [k1D1 − k2D2, k1D1² + k2D2²]], D1 = s m2/m,
/// D2 = s m1/m: m I ω⁴ − (m K22 + I K11) ω² + (K11 K22 − K12²) = 0.
#[test]
fn lab_vehicles_loads_and_coupled_frequencies() {
    for (i, (ms, ks, _)) in TABLE2.iter().enumerate() {
        let v = lab(i);
        let (m, d) = lab_geometry(i);
        let inertia = v.mass[1][1];
        assert!((v.mass[0][0] - m).abs() < 1e-12, "lab-v{}: mass", i + 1);
        for (a, (axle, mi)) in v.axles.iter().zip(ms).enumerate() {
            let want = mi * GRAV;
            let got = axle.static_load;
            assert!(
                (got - want).abs() / want < 1e-12,
                "lab-v{} axle {}: static load {got} vs m_i g = {want}",
                i + 1,
                a + 1
            );
        }
        let k11 = ks[0] + ks[1];
        let k12 = ks[0] * d[0] - ks[1] * d[1];
        let k22 = ks[0] * d[0] * d[0] + ks[1] * d[1] * d[1];
        let (qa, qb, qc) = (m * inertia, m * k22 + inertia * k11, k11 * k22 - k12 * k12);
        let disc = (qb * qb - 4.0 * qa * qc).sqrt();
        let want = [
            ((qb - disc) / (2.0 * qa)).sqrt() / (2.0 * PI),
            ((qb + disc) / (2.0 * qa)).sqrt() / (2.0 * PI),
        ];
        let got = v.frequencies_hz();
        let err = (0..2)
            .map(|j| (got[j] - want[j]).abs() / want[j])
            .fold(0.0, f64::max);
        eprintln!(
            "lab-v{}: frequencies {got:?} vs det(K − ω²M) = 0 {want:?} (rel {err:.1e}); K12 = {k12:.3}",
            i + 1
        );
        // Both are double-precision eigen-solutions of the same 2×2 problem:
        // measured ~1e-15; 1e-9 is rounding with margin.
        assert!(err < 1e-9, "lab-v{}: {got:?} vs {want:?}", i + 1);
    }
}

/// **Half-car on a rough road against an independent coupled solution.** A
/// class A profile (seed 11) sampled every 5 mm into a road file; the paper
/// half-car crosses the 15 m beam (3 % Rayleigh damping) at 5 m/s after a
/// 10 m approach. Oracle: the beam in 20 analytic sine modes (modal mass
/// µL/2, Rayleigh α, β on the analytic ω_1, ω_2), the half-car's 2 DOFs,
/// z_i = w(x_i) + r(x_i), ż_i = ẇ(x_i) + c r'(x_i) with r, r' read from the
/// same file profile, RK4 at 1e-5 s from the vehicle in static equilibrium on
/// the road at t0 = −10 m / c and the bridge at rest. Midspan deflection and
/// both axles' accelerations and contact forces over the record (relative L2).
#[test]
fn halfcar_rough_road_against_independent_coupled_solution() {
    let spec = BeamSpec::preset(Preset::Span15).unwrap();
    let bridge = BridgeModel::new(&spec);
    let (c, approach) = (5.0, 10.0);
    let veh = halfcar(HC_C);
    let wb = veh.wheelbase();
    let class_a = RoadProfile::new(&RoadSpec {
        class: Some(RoadClass::A),
        seed: 11,
        ..Default::default()
    });
    let file = road_file("class-A-seed-11", approach, spec.span, wb, 5e-3, |x| {
        class_a.eval(x).0
    });
    let road_spec = file_road(file);
    let profile = RoadProfile::new(&road_spec);
    let road = move |x: f64| profile.eval(x);
    let run = |dt: f64| {
        simulate(
            &bridge,
            &veh,
            &CrossingSpec {
                speed: c,
                dt,
                fs: FS,
                approach: Some(approach),
                road: road_spec.clone(),
                ..Default::default()
            },
        )
        .unwrap()
    };
    let dts = [5e-4, 2.5e-4, 1.25e-4];
    let outs: Vec<Crossing> = dts.iter().map(|&dt| run(dt)).collect();
    let n_out = outs[0].t.len();
    let car = RefCar::paper(HC_C);
    let beam = RefBeam::new(spec.span, spec.ej, spec.mu, spec.damping, 20);
    let reference = RefModel {
        car: &car,
        beam: Some(&beam),
        speed: c,
        road: &road,
    }
    .run(n_pre(approach, c), n_out, H_RK4);
    let mut worst = Vec::new();
    for (o, dt) in outs.iter().zip(dts) {
        let ed = rel_l2(&o.mid_disp, &reference.mid_disp);
        let ea: Vec<f64> = (0..2)
            .map(|i| rel_l2(&o.axle_acc[i], &reference.axle_acc[i]))
            .collect();
        let ef: Vec<f64> = (0..2)
            .map(|i| {
                let p = car.axles[i].p;
                let a: Vec<f64> = o.contact_force[i].iter().map(|x| x + p).collect();
                let b: Vec<f64> = reference.contact[i].iter().map(|x| x + p).collect();
                rel_l2(&a, &b)
            })
            .collect();
        eprintln!(
            "rough half-car vs modal RK4, dt {dt:.2e}: midspan {ed:.2e}, axle acc {:.2e} {:.2e}, \
             F_i {:.2e} {:.2e}",
            ea[0], ea[1], ef[0], ef[1]
        );
        worst.push([ed, ea[0], ea[1], ef[0], ef[1]]);
    }
    // The vehicle errors are Wilson-θ's: measured to fall 3.9–4.0× per
    // halving; 3× asserted. The midspan error reaches its floor (FE beam vs
    // 20 analytic modes, ~5e-6) at the last halving, so only the first is.
    for k in 1..worst.len() {
        assert!(
            worst[k][1..]
                .iter()
                .zip(&worst[k - 1][1..])
                .all(|(a, b)| *a < b / 3.0),
            "vehicle errors not converging: {worst:?}"
        );
    }
    assert!(worst[1][0] < worst[0][0] / 2.0, "midspan: {worst:?}");
    let fin = worst.last().unwrap();
    assert!(fin[0] < TOL_ROUGH_DISP, "midspan {fin:?}");
    assert!(
        fin[1..].iter().all(|e| *e < TOL_ROUGH_VEH),
        "vehicle {fin:?}"
    );
}
/// Midspan at Δt = 1.25e-4 s: measured 4.8e-6 (the modal floor); 4× margin.
const TOL_ROUGH_DISP: f64 = 2e-5;
/// Axle accelerations and F_i at Δt = 1.25e-4 s: measured ≤ 8.3e-6; 4× margin.
const TOL_ROUGH_VEH: f64 = 3e-5;
