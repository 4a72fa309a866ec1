//! Wilson-θ time integration (MODEL.md §4) of the coupled vehicle–bridge
//! system (MODEL.md §3), in two interchangeable forms:
//!
//! * [`ModalSolver`], the fast one. The beam is written in its exact modal
//!   basis (all modes: a change of basis, not a truncation), where mass is the
//!   identity and stiffness and Rayleigh damping are diagonal. The time-varying
//!   coupling adds one rank-one term per axle, so each step's
//!   `K̂ u_τ = R̂` is solved with a Woodbury-style elimination: a dense
//!   `(vehicle DOFs + axles)²` system plus O(modes) vector work. Nothing is
//!   factorised during the crossing.
//! * [`DenseSolver`], the textbook one: assemble the full coupled `K̂` in
//!   physical coordinates every step and LU-factorise it. Kept as the
//!   reference the fast solver is tested against and as the bench baseline.
//!
//! Wilson-θ is linear, so both give the same answer to rounding.
//!
//! Equations (upwards positive, from static equilibrium), axle `i` at `x_i`,
//! modal shape `u_i = Φᵀ N(x_i)`, relative displacement `ρ_i = e_i v − u_iᵀ q`,
//! road `r_i`, `ṙ_i = c r'(x_i)`, suspension force
//! `F_i = k_i (ρ_i − r_i) + c_i (ρ̇_i − ṙ_i)`:
//! `M_v v̈ + C_int v̇ + K_int v + Σ e_iᵀ F_i = 0` and
//! `q̈ + (α + βΩ²) q̇ + Ω² q = Σ u_i (F_i − P_i)`.

use nalgebra::DMatrix;

use super::bridge::BridgeModel;
use super::vehicle::{Vehicle, MAX_AXLES, MAX_DOF};

/// Wilson's θ (MODEL.md §4); θ ≥ 1.37 makes the method unconditionally stable.
pub const THETA: f64 = 1.421;

/// Integration constants for step Δt (MODEL.md §4).
#[derive(Debug, Clone, Copy)]
pub struct Coefs {
    /// Step Δt (s).
    pub dt: f64,
    /// θ.
    pub theta: f64,
    /// τ = θΔt (s).
    pub tau: f64,
    pub(crate) a0: f64,
    pub(crate) a1: f64,
    pub(crate) a2: f64,
    pub(crate) a3: f64,
    pub(crate) a4: f64,
    pub(crate) a5: f64,
    pub(crate) a6: f64,
    pub(crate) a7: f64,
    pub(crate) a8: f64,
}

impl Coefs {
    /// Constants for step `dt` (s) and θ = [`THETA`].
    pub fn new(dt: f64) -> Self {
        let theta = THETA;
        let tau = theta * dt;
        let a0 = 6.0 / (tau * tau);
        let a1 = 3.0 / tau;
        let a2 = 2.0 * a1;
        Coefs {
            dt,
            theta,
            tau,
            a0,
            a1,
            a2,
            a3: tau / 2.0,
            a4: a0 / theta,
            a5: -a2 / theta,
            a6: 1.0 - 3.0 / theta,
            a7: dt / 2.0,
            a8: dt * dt / 6.0,
        }
    }
}

/// Per mode j of `bridge` (padded to its stride): the inverse of the
/// Wilson-θ effective modal stiffness, 1 / (ω_j² + a0 + a1·c_j) (s²), and the
/// modal damping c_j (1/s) it uses. Shared by every modal solver.
pub fn modal_diagonal(bridge: &BridgeModel, co: &Coefs) -> (Vec<f64>, Vec<f64>) {
    let np = bridge.stride();
    let mut d_inv = vec![0.0; np];
    let mut cq = vec![0.0; np];
    for j in 0..bridge.n_modes() {
        let w = bridge.omega[j];
        cq[j] = bridge.modal_damping[j];
        d_inv[j] = 1.0 / (w * w + co.a0 + co.a1 * cq[j]);
    }
    (d_inv, cq)
}

/// Where each axle is and what road it sees, at one instant.
#[derive(Debug, Clone, Copy, Default)]
pub struct AxleInput {
    /// Position along the bridge (m), 0 at the entry; off the bridge outside [0, L].
    pub x: f64,
    /// Road elevation r (m).
    pub r: f64,
    /// Road elevation rate ṙ = c r'(x) (m/s).
    pub rdot: f64,
}

/// Inputs of one step: the axles at t + Δt and at t + τ.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepInput {
    /// Axles at the end of the step, t + Δt.
    pub next: [AxleInput; MAX_AXLES],
    /// Axles at the collocation time t + θΔt.
    pub tau: [AxleInput; MAX_AXLES],
}

/// What the solver reports at the current time.
#[derive(Debug, Clone, Copy, Default)]
pub struct Observation {
    /// Vehicle displacements, velocities and accelerations.
    pub v: [f64; MAX_DOF],
    /// Vehicle velocities.
    pub vd: [f64; MAX_DOF],
    /// Vehicle accelerations.
    pub vdd: [f64; MAX_DOF],
    /// Suspension force F_i (N, upwards on the bridge / downwards on the vehicle).
    pub suspension_force: [f64; MAX_AXLES],
}

/// The common interface of both solvers.
pub trait CoupledSolver {
    /// Advances the state from t to t + Δt.
    fn step(&mut self, input: &StepInput);
    /// The state at the current time.
    fn observe(&self) -> Observation;
    /// Bridge deflection (m) and acceleration (m/s²) at `x` (m).
    fn bridge_response(&self, x: f64) -> (f64, f64);
}

/// Solves the small dense system `a x = b` (n ≤ 6) in place by Gaussian
/// elimination without pivoting: the coupled Wilson matrix in (v, ρ) has the
/// vehicle's `K + a0 M + a1 C` and `I + G S` (G, S ≥ 0) on its diagonal
/// blocks, with positive Schur complements, so no pivot vanishes.
#[inline(always)]
fn solve_small<const N: usize>(a: &mut [[f64; N]; N], b: &mut [f64; N], n: usize) {
    for col in 0..n {
        let inv = 1.0 / a[col][col];
        for r in col + 1..n {
            let f = a[r][col] * inv;
            for c in col + 1..n {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    for r in (0..n).rev() {
        let mut s = b[r];
        for c in r + 1..n {
            s -= a[r][c] * b[c];
        }
        b[r] = s / a[r][r];
    }
}

const SMALL: usize = MAX_DOF + MAX_AXLES;

/// Marks a vehicle dimension known only at run time in [`ModalSolver`]'s step.
const DYN: usize = usize::MAX;

/// Vehicle part of the state and its constant Wilson matrix.
#[derive(Debug, Clone)]
struct VehicleState {
    nv: usize,
    na: usize,
    v: [f64; MAX_DOF],
    vd: [f64; MAX_DOF],
    vdd: [f64; MAX_DOF],
    /// `K_int + a0 M_v + a1 C_int`.
    a_v: [[f64; MAX_DOF]; MAX_DOF],
    /// s_i = k_i + a1 c_i.
    s: [f64; MAX_AXLES],
    /// Road force on the vehicle at t per axle, k_i r_i + c_i ṙ_i (N).
    road_force: [f64; MAX_AXLES],
}

impl VehicleState {
    fn new(
        veh: &Vehicle,
        co: &Coefs,
        v0: [f64; MAX_DOF],
        vd0: [f64; MAX_DOF],
        vdd0: [f64; MAX_DOF],
    ) -> Self {
        let nv = veh.n_dof;
        let mut a_v = [[0.0; MAX_DOF]; MAX_DOF];
        for (i, row) in a_v.iter_mut().enumerate().take(nv) {
            for (j, x) in row.iter_mut().enumerate().take(nv) {
                *x = veh.k_int[i][j] + co.a0 * veh.mass[i][j] + co.a1 * veh.c_int[i][j];
            }
        }
        let mut s = [0.0; MAX_AXLES];
        for (i, a) in veh.axles.iter().enumerate() {
            s[i] = a.k + co.a1 * a.c;
        }
        VehicleState {
            nv,
            na: veh.axles.len(),
            v: v0,
            vd: vd0,
            vdd: vdd0,
            a_v,
            s,
            road_force: [0.0; MAX_AXLES],
        }
    }
}

/// Initial vehicle acceleration consistent with the equations of motion for
/// a vehicle at `v0` with zero velocity on a rigid road (bridge at rest).
pub fn initial_acceleration(
    veh: &Vehicle,
    v0: &[f64; MAX_DOF],
    road: &[AxleInput],
) -> [f64; MAX_DOF] {
    let mut out = [0.0; MAX_DOF];
    for i in 0..veh.n_dof {
        let mut f = 0.0;
        for j in 0..veh.n_dof {
            f -= veh.k_int[i][j] * v0[j];
        }
        for (a, inp) in veh.axles.iter().zip(road) {
            let rho: f64 = (0..veh.n_dof).map(|j| a.e[j] * v0[j]).sum();
            f -= a.e[i] * (a.k * (rho - inp.r) + a.c * (-inp.rdot));
        }
        out[i] = f / veh.mass[i][i];
    }
    out
}

/// SIMD width the hot loops are written for (f64 lanes); mode vectors are padded to it.
const LANES: usize = 4;

/// The fast modal solver (see the module documentation).
pub struct ModalSolver<'a> {
    bridge: &'a BridgeModel,
    veh: &'a Vehicle,
    co: Coefs,
    /// Mode count padded to a multiple of [`LANES`]; padding modes stay zero.
    np: usize,
    /// 1 / (ω_j² + a0 + a1 (α + βω_j²)); 0 on padding.
    d_inv: Vec<f64>,
    /// Modal damping α + βω_j²; 0 on padding.
    cq: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// Modal shapes (np each, [`MAX_AXLES`] slots) at t, t + Δt and t + τ; absent axles stay zero.
    u_cur: Vec<f64>,
    u_next: Vec<f64>,
    u_tau: Vec<f64>,
    /// Whether each slot of `u_cur`/`u_next`/`u_tau` is known to be all zeros (skips refilling).
    zero_cur: [bool; MAX_AXLES],
    zero_next: [bool; MAX_AXLES],
    zero_tau: [bool; MAX_AXLES],
    base: Vec<f64>,
    vs: VehicleState,
    /// Total downward force on the bridge at t per axle, P_i + k_i r_i + c_i ṙ_i (N).
    bridge_force: [f64; MAX_AXLES],
    /// True once an axle has been on the bridge (before that the bridge is at rest).
    bridge_active: bool,
    /// Bridge deflection and velocity under each axle at the current time (m, m/s).
    w_axle: [(f64, f64); MAX_AXLES],
    obs: Observation,
    /// Use the AVX2 build of the step (chosen once, at construction).
    #[cfg(target_arch = "x86_64")]
    avx2: bool,
}

#[inline(always)]
fn hsum(a: [f64; LANES]) -> f64 {
    (a[0] + a[1]) + (a[2] + a[3])
}

impl<'a> ModalSolver<'a> {
    /// A solver at rest: the bridge undeformed, the vehicle at `v0` with zero
    /// velocity, axles as given at the initial time.
    pub fn new(
        bridge: &'a BridgeModel,
        veh: &'a Vehicle,
        dt: f64,
        v0: [f64; MAX_DOF],
        start: &[AxleInput; MAX_AXLES],
    ) -> Self {
        let co = Coefs::new(dt);
        let np = bridge.stride();
        let (d_inv, cq) = modal_diagonal(bridge, &co);
        let na = veh.axles.len();
        let vdd0 = initial_acceleration(veh, &v0, &start[..na]);
        let vs = VehicleState::new(veh, &co, v0, [0.0; MAX_DOF], vdd0);
        let mut s = ModalSolver {
            bridge,
            veh,
            co,
            np,
            d_inv,
            cq,
            q: vec![0.0; np],
            qd: vec![0.0; np],
            qdd: vec![0.0; np],
            u_cur: vec![0.0; MAX_AXLES * np],
            u_next: vec![0.0; MAX_AXLES * np],
            u_tau: vec![0.0; MAX_AXLES * np],
            zero_cur: [false; MAX_AXLES],
            zero_next: [false; MAX_AXLES],
            zero_tau: [false; MAX_AXLES],
            base: vec![0.0; np],
            vs,
            bridge_force: [0.0; MAX_AXLES],
            bridge_active: false,
            w_axle: [(0.0, 0.0); MAX_AXLES],
            obs: Observation::default(),
            #[cfg(target_arch = "x86_64")]
            avx2: std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma"),
        };
        for (i, a) in veh.axles.iter().enumerate() {
            let inp = start[i];
            s.bridge_active |= shape::<false>(
                bridge,
                inp.x,
                &mut s.u_cur[i * np..(i + 1) * np],
                &mut s.zero_cur[i],
            );
            s.vs.road_force[i] = a.k * inp.r + a.c * inp.rdot;
            s.bridge_force[i] = a.static_load + s.vs.road_force[i];
        }
        s.refresh_observation(start);
        s
    }

    #[inline(always)]
    fn refresh_observation(&mut self, axles: &[AxleInput; MAX_AXLES]) {
        self.obs.v = self.vs.v;
        self.obs.vd = self.vs.vd;
        self.obs.vdd = self.vs.vdd;
        for (i, a) in self.veh.axles.iter().enumerate() {
            let (wq, wqd) = self.w_axle[i];
            let ev: f64 = (0..self.vs.nv).map(|k| a.e[k] * self.vs.v[k]).sum();
            let evd: f64 = (0..self.vs.nv).map(|k| a.e[k] * self.vs.vd[k]).sum();
            self.obs.suspension_force[i] =
                a.k * (ev - wq - axles[i].r) + a.c * (evd - wqd - axles[i].rdot);
        }
    }

    /// One Wilson-θ step; `inline(always)` so each CPU-feature build below gets its own copy.
    #[inline(always)]
    ///
    /// `NV`/`NA` are the vehicle DOFs and axles when known at compile time
    /// (the common vehicles get their own unrolled copy), or [`DYN`].
    fn step_impl<const USE_AVX: bool, const NV: usize, const NA: usize>(
        &mut self,
        input: &StepInput,
    ) {
        let co = self.co;
        let np = self.np;
        let nv = if NV == DYN { self.vs.nv } else { NV };
        let na = if NA == DYN { self.vs.na } else { NA };
        let theta = co.theta;
        // Axle shapes and loads at t+Δt and t+τ.
        let mut any_on = false;
        let mut road_next = [0.0; MAX_AXLES];
        let mut bforce_next = [0.0; MAX_AXLES];
        let veh = self.veh;
        let axles = &veh.axles[..na];
        for (i, a) in axles.iter().enumerate() {
            let slot = i * np..(i + 1) * np;
            any_on |= shape_pair::<USE_AVX>(
                self.bridge,
                [input.next[i].x, input.tau[i].x],
                [&mut self.u_next[slot.clone()], &mut self.u_tau[slot]],
                [&mut self.zero_next[i], &mut self.zero_tau[i]],
            );
            road_next[i] = a.k * input.next[i].r + a.c * input.next[i].rdot;
            bforce_next[i] = a.static_load + road_next[i];
        }
        let active = self.bridge_active || any_on;
        self.bridge_active = active;

        // w = a1 u + 2u̇ + a3 ü and g = a0 u + a2 u̇ + 2ü for the vehicle.
        let vs = &self.vs;
        let mut wv = [0.0; MAX_DOF];
        let mut gv = [0.0; MAX_DOF];
        for k in 0..nv {
            wv[k] = co.a1 * vs.v[k] + 2.0 * vs.vd[k] + co.a3 * vs.vdd[k];
            gv[k] = co.a0 * vs.v[k] + co.a2 * vs.vd[k] + 2.0 * vs.vdd[k];
        }

        // One fused pass over the modes: base_q, and the dot products
        // u_i·w_q, u_i·D⁻¹ base, G_ij = u_i·D⁻¹u_j (absent axles are zero vectors).
        let mut uw = [0.0; MAX_AXLES];
        let mut ub = [0.0; MAX_AXLES];
        let mut g = [[0.0; MAX_AXLES]; MAX_AXLES];
        if active {
            let fc0 = -(1.0 - theta) * self.bridge_force[0];
            let fc1 = -(1.0 - theta) * self.bridge_force[1];
            let fn0 = -theta * bforce_next[0];
            let fn1 = -theta * bforce_next[1];
            let (uc0, uc1) = self.u_cur.split_at(np);
            let (un0, un1) = self.u_next.split_at(np);
            let (ut0, ut1) = self.u_tau.split_at(np);
            let r = RhsPass {
                q: &self.q[..np],
                qd: &self.qd[..np],
                qdd: &self.qdd[..np],
                cq: &self.cq[..np],
                dinv: &self.d_inv[..np],
                uc: [&uc0[..np], &uc1[..np]],
                un: [&un0[..np], &un1[..np]],
                ut: [&ut0[..np], &ut1[..np]],
                fc: [fc0, fc1],
                fnx: [fn0, fn1],
            };
            let sums = if USE_AVX {
                rhs_pass_avx(&co, &r, &mut self.base[..np])
            } else {
                rhs_pass(&co, &r, &mut self.base[..np])
            };
            uw = [sums[0], sums[1]];
            ub = [sums[2], sums[3]];
            g = [[sums[4], sums[5]], [sums[5], sums[6]]];
        }

        // δ_i = e_i w_v − u_i·w_q ; R̂_v ; the small system in (v_τ, ρ).
        let mut delta = [0.0; MAX_AXLES];
        let mut a = [[0.0; SMALL]; SMALL];
        let mut rhs = [0.0; SMALL];
        for r in 0..nv {
            let mut b = 0.0;
            for k in 0..nv {
                b += veh.mass[r][k] * gv[k] + veh.c_int[r][k] * wv[k];
                a[r][k] = vs.a_v[r][k];
            }
            rhs[r] = b;
        }
        for (i, ax) in axles.iter().enumerate() {
            let ew: f64 = (0..nv).map(|k| ax.e[k] * wv[k]).sum();
            delta[i] = ew - uw[i];
            let road_tau = (1.0 - theta) * vs.road_force[i] + theta * road_next[i];
            for r in 0..nv {
                rhs[r] += ax.e[r] * (road_tau + ax.c * delta[i]);
                a[r][nv + i] = vs.s[i] * ax.e[r];
            }
        }
        for j in 0..na {
            let row = nv + j;
            let mut h = ub[j];
            for i in 0..na {
                h -= axles[i].c * delta[i] * g[j][i];
                a[row][nv + i] = g[j][i] * vs.s[i];
            }
            a[row][nv + j] += 1.0;
            for k in 0..nv {
                a[row][k] = -axles[j].e[k];
            }
            rhs[row] = -h;
        }
        solve_small(&mut a, &mut rhs, nv + na);

        // Vehicle update.
        let vs = &mut self.vs;
        for k in 0..nv {
            let vt = rhs[k];
            let acc = co.a4 * (vt - vs.v[k]) + co.a5 * vs.vd[k] + co.a6 * vs.vdd[k];
            let vel = vs.vd[k] + co.a7 * (acc + vs.vdd[k]);
            let dis = vs.v[k] + co.dt * vs.vd[k] + co.a8 * (acc + 2.0 * vs.vdd[k]);
            vs.vdd[k] = acc;
            vs.vd[k] = vel;
            vs.v[k] = dis;
        }
        vs.road_force[..na].copy_from_slice(&road_next[..na]);

        // Bridge update: q_τ = D⁻¹(base + Σ (s_i ρ_i − c_i δ_i) u_i), then
        // Wilson, fused with the deflection and velocity under each axle at t+Δt.
        if active {
            let coef: [f64; MAX_AXLES] = std::array::from_fn(|i| {
                if i < na {
                    vs.s[i] * rhs[nv + i] - axles[i].c * delta[i]
                } else {
                    0.0
                }
            });
            let (ut0, ut1) = self.u_tau.split_at(np);
            let (un0, un1) = self.u_next.split_at(np);
            let u = UpdatePass {
                ut: [&ut0[..np], &ut1[..np]],
                un: [&un0[..np], &un1[..np]],
                base: &self.base[..np],
                dinv: &self.d_inv[..np],
                coef,
            };
            let (q, qd, qdd) = (&mut self.q[..np], &mut self.qd[..np], &mut self.qdd[..np]);
            let w = if USE_AVX {
                update_pass_avx(&co, &u, q, qd, qdd)
            } else {
                update_pass(&co, &u, q, qd, qdd)
            };
            self.w_axle = [(w[0], w[2]), (w[1], w[3])];
        }
        std::mem::swap(&mut self.u_cur, &mut self.u_next);
        std::mem::swap(&mut self.zero_cur, &mut self.zero_next);
        self.bridge_force = bforce_next;
        self.refresh_observation(&input.next);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn step_avx2(&mut self, input: &StepInput) {
        self.step_dispatch::<true>(input)
    }

    /// Picks the compile-time specialisation for this vehicle's shape.
    #[inline(always)]
    fn step_dispatch<const USE_AVX: bool>(&mut self, input: &StepInput) {
        match (self.vs.nv, self.vs.na) {
            (2, 2) => self.step_impl::<USE_AVX, 2, 2>(input),
            (1, 1) => self.step_impl::<USE_AVX, 1, 1>(input),
            (0, 1) => self.step_impl::<USE_AVX, 0, 1>(input),
            _ => self.step_impl::<USE_AVX, DYN, DYN>(input),
        }
    }
}

/// Modal shape u = Φᵀ N(x) of an axle at `x` (m) into `out` (stride long), true when on the bridge;
/// `zero` tracks whether `out` already holds zeros, so an axle off the bridge costs nothing.
///
/// The hot kernels below come in a scalar and an AVX2+FMA form that perform
/// the same IEEE operations in the same order, fused multiply-adds included
/// (`f64::mul_add` in the scalar form), so both give bit-identical results.
#[inline(always)]
fn shape<const USE_AVX: bool>(
    bridge: &BridgeModel,
    x: f64,
    out: &mut [f64],
    zero: &mut bool,
) -> bool {
    match bridge.shape_rows(x) {
        None => {
            if !*zero {
                out.fill(0.0);
                *zero = true;
            }
            false
        }
        Some((nv, rows)) => {
            *zero = false;
            let np = out.len();
            assert!(rows.len() == 4 * np && np.is_multiple_of(LANES));
            #[cfg(target_arch = "x86_64")]
            if USE_AVX {
                use std::arch::x86_64::*;
                // SAFETY: AVX2 and FMA detected at run time (USE_AVX only from
                // `step_avx2`); loads/stores stay within `rows` (4·np) and `out` (np).
                unsafe {
                    let k = _mm256_set1_pd;
                    let (n0, n1, n2, n3) = (k(nv[0]), k(nv[1]), k(nv[2]), k(nv[3]));
                    let p = rows.as_ptr();
                    for c in (0..np / LANES).map(|k| k * LANES) {
                        let mut v = _mm256_mul_pd(n0, _mm256_loadu_pd(p.add(c)));
                        v = _mm256_fmadd_pd(n1, _mm256_loadu_pd(p.add(np + c)), v);
                        v = _mm256_fmadd_pd(n2, _mm256_loadu_pd(p.add(2 * np + c)), v);
                        v = _mm256_fmadd_pd(n3, _mm256_loadu_pd(p.add(3 * np + c)), v);
                        _mm256_storeu_pd(out.as_mut_ptr().add(c), v);
                    }
                }
                return true;
            }
            let (r0, rest) = rows.split_at(np);
            let (r1, rest) = rest.split_at(np);
            let (r2, r3) = rest.split_at(np);
            for j in 0..np {
                out[j] = nv[3].mul_add(
                    r3[j],
                    nv[2].mul_add(r2[j], nv[1].mul_add(r1[j], nv[0] * r0[j])),
                );
            }
            true
        }
    }
}

/// Modal shapes at two positions (t + Δt and t + τ). When both lie in the
/// same element (nearly every step) the four Φ rows are read once for both.
#[inline(always)]
fn shape_pair<const USE_AVX: bool>(
    bridge: &BridgeModel,
    x: [f64; 2],
    out: [&mut [f64]; 2],
    zero: [&mut bool; 2],
) -> bool {
    let [o0, o1] = out;
    let [z0, z1] = zero;
    match (bridge.shape_rows(x[0]), bridge.shape_rows(x[1])) {
        (Some((n0, r0)), Some((n1, r1))) if std::ptr::eq(r0, r1) => {
            *z0 = false;
            *z1 = false;
            let np = o0.len();
            assert!(r0.len() == 4 * np && o1.len() == np && np.is_multiple_of(LANES));
            #[cfg(target_arch = "x86_64")]
            if USE_AVX {
                use std::arch::x86_64::*;
                // SAFETY: AVX2 and FMA detected at run time (USE_AVX only from
                // `step_avx2`); loads/stores stay within `r0` (4·np) and the outputs (np).
                unsafe {
                    let k = _mm256_set1_pd;
                    let a = [k(n0[0]), k(n0[1]), k(n0[2]), k(n0[3])];
                    let b = [k(n1[0]), k(n1[1]), k(n1[2]), k(n1[3])];
                    let p = r0.as_ptr();
                    for c in (0..np / LANES).map(|k| k * LANES) {
                        let rows = [
                            _mm256_loadu_pd(p.add(c)),
                            _mm256_loadu_pd(p.add(np + c)),
                            _mm256_loadu_pd(p.add(2 * np + c)),
                            _mm256_loadu_pd(p.add(3 * np + c)),
                        ];
                        let mut va = _mm256_mul_pd(a[0], rows[0]);
                        let mut vb = _mm256_mul_pd(b[0], rows[0]);
                        for m in 1..4 {
                            va = _mm256_fmadd_pd(a[m], rows[m], va);
                            vb = _mm256_fmadd_pd(b[m], rows[m], vb);
                        }
                        _mm256_storeu_pd(o0.as_mut_ptr().add(c), va);
                        _mm256_storeu_pd(o1.as_mut_ptr().add(c), vb);
                    }
                }
                return true;
            }
            let (q0, rest) = r0.split_at(np);
            let (q1, rest) = rest.split_at(np);
            let (q2, q3) = rest.split_at(np);
            for j in 0..np {
                o0[j] = n0[3].mul_add(
                    q3[j],
                    n0[2].mul_add(q2[j], n0[1].mul_add(q1[j], n0[0] * q0[j])),
                );
                o1[j] = n1[3].mul_add(
                    q3[j],
                    n1[2].mul_add(q2[j], n1[1].mul_add(q1[j], n1[0] * q0[j])),
                );
            }
            true
        }
        _ => {
            let a = shape::<USE_AVX>(bridge, x[0], o0, z0);
            let b = shape::<USE_AVX>(bridge, x[1], o1, z1);
            a | b
        }
    }
}

/// Inputs of the first fused pass over the modes (all slices `np` long).
struct RhsPass<'s> {
    q: &'s [f64],
    qd: &'s [f64],
    qdd: &'s [f64],
    cq: &'s [f64],
    dinv: &'s [f64],
    uc: [&'s [f64]; 2],
    un: [&'s [f64]; 2],
    ut: [&'s [f64]; 2],
    fc: [f64; 2],
    fnx: [f64; 2],
}

/// Writes `base` and returns `[u0·w, u1·w, u0·D⁻¹b, u1·D⁻¹b, G00, G01, G11]`.
#[inline(always)]
fn rhs_pass(co: &Coefs, r: &RhsPass, base: &mut [f64]) -> [f64; 7] {
    let np = base.len();
    let mut acc = [[0.0f64; LANES]; 7];
    for c in (0..np / LANES).map(|k| k * LANES) {
        for l in 0..LANES {
            let j = c + l;
            let (q, qd, qdd) = (r.q[j], r.qd[j], r.qdd[j]);
            let w = co.a3.mul_add(qdd, 2.0f64.mul_add(qd, co.a1 * q));
            let gq = 2.0f64.mul_add(qdd, co.a2.mul_add(qd, co.a0 * q));
            let mut b = r.cq[j].mul_add(w, gq);
            b = r.fc[0].mul_add(r.uc[0][j], b);
            b = r.fc[1].mul_add(r.uc[1][j], b);
            b = r.fnx[0].mul_add(r.un[0][j], b);
            b = r.fnx[1].mul_add(r.un[1][j], b);
            base[j] = b;
            let (t0, t1, dj) = (r.ut[0][j], r.ut[1][j], r.dinv[j]);
            acc[0][l] = t0.mul_add(w, acc[0][l]);
            acc[1][l] = t1.mul_add(w, acc[1][l]);
            let db = dj * b;
            acc[2][l] = t0.mul_add(db, acc[2][l]);
            acc[3][l] = t1.mul_add(db, acc[3][l]);
            let d0 = dj * t0;
            acc[4][l] = t0.mul_add(d0, acc[4][l]);
            acc[5][l] = t1.mul_add(d0, acc[5][l]);
            acc[6][l] = t1.mul_add(dj * t1, acc[6][l]);
        }
    }
    acc.map(hsum)
}

/// Inputs of the update pass.
struct UpdatePass<'s> {
    ut: [&'s [f64]; 2],
    un: [&'s [f64]; 2],
    base: &'s [f64],
    dinv: &'s [f64],
    coef: [f64; MAX_AXLES],
}

/// Solves for q_τ, applies the Wilson update and returns
/// `[u0'·q, u1'·q, u0'·q̇, u1'·q̇]` with the shapes `u'` at t + Δt.
#[inline(always)]
fn update_pass(
    co: &Coefs,
    u: &UpdatePass,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) -> [f64; 4] {
    let np = q.len();
    let mut acc = [[0.0f64; LANES]; 4];
    for c in (0..np / LANES).map(|k| k * LANES) {
        for l in 0..LANES {
            let j = c + l;
            let qt =
                u.dinv[j] * u.coef[1].mul_add(u.ut[1][j], u.coef[0].mul_add(u.ut[0][j], u.base[j]));
            let (q0, qd0, qdd0) = (q[j], qd[j], qdd[j]);
            let a = co.a6.mul_add(qdd0, co.a5.mul_add(qd0, co.a4 * (qt - q0)));
            let v = co.a7.mul_add(a + qdd0, qd0);
            let d = co
                .a8
                .mul_add(2.0f64.mul_add(qdd0, a), co.dt.mul_add(qd0, q0));
            qdd[j] = a;
            qd[j] = v;
            q[j] = d;
            acc[0][l] = u.un[0][j].mul_add(d, acc[0][l]);
            acc[1][l] = u.un[1][j].mul_add(d, acc[1][l]);
            acc[2][l] = u.un[0][j].mul_add(v, acc[2][l]);
            acc[3][l] = u.un[1][j].mul_add(v, acc[3][l]);
        }
    }
    acc.map(hsum)
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn rhs_pass_avx(co: &Coefs, r: &RhsPass, base: &mut [f64]) -> [f64; 7] {
    use std::arch::x86_64::*;
    let np = base.len();
    assert!(
        [r.q, r.qd, r.qdd, r.cq, r.dinv, r.uc[0], r.uc[1], r.un[0], r.un[1], r.ut[0], r.ut[1]]
            .iter()
            .all(|s| s.len() == np)
    );
    assert!(np.is_multiple_of(LANES));
    // SAFETY: only called from `step_avx2` (AVX2 and FMA detected at run time);
    // every load and store is within slices of length `np`, a multiple of 4.
    const ACC: usize = 7;
    unsafe {
        let ld = |s: &[f64], c: usize| _mm256_loadu_pd(s.as_ptr().add(c));
        let k = _mm256_set1_pd;
        let (a0, a1, a2, a3, two) = (k(co.a0), k(co.a1), k(co.a2), k(co.a3), k(2.0));
        let (fc0, fc1, fn0, fn1) = (k(r.fc[0]), k(r.fc[1]), k(r.fnx[0]), k(r.fnx[1]));
        let mut acc = [_mm256_setzero_pd(); 7];
        let mul = |a, b| _mm256_mul_pd(a, b);
        let fma = |a, b, c| _mm256_fmadd_pd(a, b, c);
        for c in (0..np / LANES).map(|k| k * LANES) {
            let (q, qd, qdd) = (ld(r.q, c), ld(r.qd, c), ld(r.qdd, c));
            let w = fma(a3, qdd, fma(two, qd, mul(a1, q)));
            let gq = fma(two, qdd, fma(a2, qd, mul(a0, q)));
            let mut b = fma(ld(r.cq, c), w, gq);
            b = fma(fc0, ld(r.uc[0], c), b);
            b = fma(fc1, ld(r.uc[1], c), b);
            b = fma(fn0, ld(r.un[0], c), b);
            b = fma(fn1, ld(r.un[1], c), b);
            _mm256_storeu_pd(base.as_mut_ptr().add(c), b);
            let (t0, t1, dj) = (ld(r.ut[0], c), ld(r.ut[1], c), ld(r.dinv, c));
            acc[0] = fma(t0, w, acc[0]);
            acc[1] = fma(t1, w, acc[1]);
            let db = mul(dj, b);
            acc[2] = fma(t0, db, acc[2]);
            acc[3] = fma(t1, db, acc[3]);
            let d0 = mul(dj, t0);
            acc[4] = fma(t0, d0, acc[4]);
            acc[5] = fma(t1, d0, acc[5]);
            acc[6] = fma(t1, mul(dj, t1), acc[6]);
        }
        let mut out = [0.0; ACC];
        for (o, v) in out.iter_mut().zip(acc) {
            let mut a = [0.0; LANES];
            _mm256_storeu_pd(a.as_mut_ptr(), v);
            *o = hsum(a);
        }
        out
    }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn update_pass_avx(
    co: &Coefs,
    u: &UpdatePass,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) -> [f64; 4] {
    use std::arch::x86_64::*;
    let np = q.len();
    assert!(
        [u.ut[0], u.ut[1], u.un[0], u.un[1], u.base, u.dinv, qd, qdd]
            .iter()
            .all(|s| s.len() == np)
    );
    assert!(np.is_multiple_of(LANES));
    // SAFETY: as in `rhs_pass_avx`.
    const ACC: usize = 4;
    unsafe {
        let ld = |s: &[f64], c: usize| _mm256_loadu_pd(s.as_ptr().add(c));
        let k = _mm256_set1_pd;
        let (a4, a5, a6, a7, a8, dt, two) = (
            k(co.a4),
            k(co.a5),
            k(co.a6),
            k(co.a7),
            k(co.a8),
            k(co.dt),
            k(2.0),
        );
        let (c0, c1) = (k(u.coef[0]), k(u.coef[1]));
        let mul = |a, b| _mm256_mul_pd(a, b);
        let fma = |a, b, c| _mm256_fmadd_pd(a, b, c);
        let mut acc = [_mm256_setzero_pd(); 4];
        for c in (0..np / LANES).map(|k| k * LANES) {
            let qt = mul(
                ld(u.dinv, c),
                fma(c1, ld(u.ut[1], c), fma(c0, ld(u.ut[0], c), ld(u.base, c))),
            );
            let (q0, qd0, qdd0) = (ld(q, c), ld(qd, c), ld(qdd, c));
            let a = fma(a6, qdd0, fma(a5, qd0, mul(a4, _mm256_sub_pd(qt, q0))));
            let v = fma(a7, _mm256_add_pd(a, qdd0), qd0);
            let d = fma(a8, fma(two, qdd0, a), fma(dt, qd0, q0));
            _mm256_storeu_pd(qdd.as_mut_ptr().add(c), a);
            _mm256_storeu_pd(qd.as_mut_ptr().add(c), v);
            _mm256_storeu_pd(q.as_mut_ptr().add(c), d);
            let (n0, n1) = (ld(u.un[0], c), ld(u.un[1], c));
            acc[0] = fma(n0, d, acc[0]);
            acc[1] = fma(n1, d, acc[1]);
            acc[2] = fma(n0, v, acc[2]);
            acc[3] = fma(n1, v, acc[3]);
        }
        let mut out = [0.0; ACC];
        for (o, v) in out.iter_mut().zip(acc) {
            let mut a = [0.0; LANES];
            _mm256_storeu_pd(a.as_mut_ptr(), v);
            *o = hsum(a);
        }
        out
    }
}

#[cfg(not(target_arch = "x86_64"))]
use {rhs_pass as rhs_pass_avx, update_pass as update_pass_avx};

impl CoupledSolver for ModalSolver<'_> {
    fn step(&mut self, input: &StepInput) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: AVX2 and FMA were detected at run time when the solver was built.
            unsafe { self.step_avx2(input) };
            return;
        }
        self.step_dispatch::<false>(input)
    }

    fn observe(&self) -> Observation {
        self.obs
    }

    fn bridge_response(&self, x: f64) -> (f64, f64) {
        (
            self.bridge.modal_dot(x, &self.q),
            self.bridge.modal_dot(x, &self.qdd),
        )
    }
}

/// The dense reference: full coupled matrices in physical coordinates,
/// assembled and LU-factorised every step (MODEL.md §3–4 as written).
pub struct DenseSolver<'a> {
    bridge: &'a BridgeModel,
    veh: &'a Vehicle,
    co: Coefs,
    /// State (v, w_free) and its rates.
    u: Vec<f64>,
    ud: Vec<f64>,
    udd: Vec<f64>,
    kb: DMatrix<f64>,
    mb: DMatrix<f64>,
    cb: DMatrix<f64>,
    cur: [AxleInput; MAX_AXLES],
}

impl<'a> DenseSolver<'a> {
    /// Same initial state as [`ModalSolver::new`].
    pub fn new(
        bridge: &'a BridgeModel,
        veh: &'a Vehicle,
        dt: f64,
        v0: [f64; MAX_DOF],
        start: &[AxleInput; MAX_AXLES],
    ) -> Self {
        let nv = veh.n_dof;
        let nb = bridge.n_modes();
        let mut u = vec![0.0; nv + nb];
        u[..nv].copy_from_slice(&v0[..nv]);
        let vdd0 = initial_acceleration(veh, &v0, &start[..veh.axles.len()]);
        let mut udd = vec![0.0; nv + nb];
        udd[..nv].copy_from_slice(&vdd0[..nv]);
        DenseSolver {
            bridge,
            veh,
            co: Coefs::new(dt),
            u,
            ud: vec![0.0; nv + nb],
            udd,
            kb: bridge.assembled.k.clone(),
            mb: bridge.assembled.m.clone(),
            cb: bridge.damping_matrix(),
            cur: *start,
        }
    }

    /// Coupled K, C (at axle positions `ax`) and the load vector R.
    fn system(&self, ax: &[AxleInput; MAX_AXLES]) -> (DMatrix<f64>, DMatrix<f64>, Vec<f64>) {
        let nv = self.veh.n_dof;
        let nb = self.bridge.n_modes();
        let nt = nv + nb;
        let mut k = DMatrix::zeros(nt, nt);
        let mut c = DMatrix::zeros(nt, nt);
        let mut r = vec![0.0; nt];
        for i in 0..nv {
            for j in 0..nv {
                k[(i, j)] = self.veh.k_int[i][j];
                c[(i, j)] = self.veh.c_int[i][j];
            }
        }
        k.view_mut((nv, nv), (nb, nb)).copy_from(&self.kb);
        c.view_mut((nv, nv), (nb, nb)).copy_from(&self.cb);
        for (a, inp) in self.veh.axles.iter().zip(ax) {
            let nvec = self.bridge.location_vector(inp.x);
            // Generalised coordinates of the suspension's lower end: -N on the bridge DOFs.
            let mut l = vec![0.0; nt];
            l[..nv].copy_from_slice(&a.e[..nv]);
            for (j, nj) in nvec.iter().enumerate() {
                l[nv + j] = -nj;
            }
            for p in 0..nt {
                if l[p] == 0.0 {
                    continue;
                }
                for qq in 0..nt {
                    k[(p, qq)] += a.k * l[p] * l[qq];
                    c[(p, qq)] += a.c * l[p] * l[qq];
                }
            }
            let road = a.k * inp.r + a.c * inp.rdot;
            for p in 0..nv {
                r[p] += a.e[p] * road;
            }
            for (j, nj) in nvec.iter().enumerate() {
                r[nv + j] -= nj * (a.static_load + road);
            }
        }
        (k, c, r)
    }

    fn mass(&self) -> DMatrix<f64> {
        let nv = self.veh.n_dof;
        let nb = self.bridge.n_modes();
        let mut m = DMatrix::zeros(nv + nb, nv + nb);
        m.view_mut((0, 0), (nv, nv))
            .copy_from(&self.veh.mass_matrix());
        m.view_mut((nv, nv), (nb, nb)).copy_from(&self.mb);
        m
    }
}

impl CoupledSolver for DenseSolver<'_> {
    fn step(&mut self, input: &StepInput) {
        let co = self.co;
        let nt = self.u.len();
        let (_, _, r_cur) = self.system(&self.cur);
        let (_, _, r_next) = self.system(&input.next);
        let (k_tau, c_tau, _) = self.system(&input.tau);
        let m = self.mass();
        let khat = &k_tau + &m * co.a0 + &c_tau * co.a1;
        let mut rhat = nalgebra::DVector::zeros(nt);
        let g = nalgebra::DVector::from_fn(nt, |i, _| {
            co.a0 * self.u[i] + co.a2 * self.ud[i] + 2.0 * self.udd[i]
        });
        let w = nalgebra::DVector::from_fn(nt, |i, _| {
            co.a1 * self.u[i] + 2.0 * self.ud[i] + co.a3 * self.udd[i]
        });
        for i in 0..nt {
            rhat[i] = r_cur[i] + co.theta * (r_next[i] - r_cur[i]);
        }
        rhat += &m * g + &c_tau * w;
        let ut = khat.lu().solve(&rhat).expect("K̂ is non-singular");
        for i in 0..nt {
            let acc = co.a4 * (ut[i] - self.u[i]) + co.a5 * self.ud[i] + co.a6 * self.udd[i];
            let vel = self.ud[i] + co.a7 * (acc + self.udd[i]);
            let dis = self.u[i] + co.dt * self.ud[i] + co.a8 * (acc + 2.0 * self.udd[i]);
            self.udd[i] = acc;
            self.ud[i] = vel;
            self.u[i] = dis;
        }
        self.cur = input.next;
    }

    fn observe(&self) -> Observation {
        let nv = self.veh.n_dof;
        let mut o = Observation::default();
        o.v[..nv].copy_from_slice(&self.u[..nv]);
        o.vd[..nv].copy_from_slice(&self.ud[..nv]);
        o.vdd[..nv].copy_from_slice(&self.udd[..nv]);
        for (i, a) in self.veh.axles.iter().enumerate() {
            let nvec = self.bridge.location_vector(self.cur[i].x);
            let wq: f64 = nvec.iter().zip(&self.u[nv..]).map(|(a, b)| a * b).sum();
            let wqd: f64 = nvec.iter().zip(&self.ud[nv..]).map(|(a, b)| a * b).sum();
            let ev: f64 = (0..nv).map(|k| a.e[k] * self.u[k]).sum();
            let evd: f64 = (0..nv).map(|k| a.e[k] * self.ud[k]).sum();
            o.suspension_force[i] =
                a.k * (ev - wq - self.cur[i].r) + a.c * (evd - wqd - self.cur[i].rdot);
        }
        o
    }

    fn bridge_response(&self, x: f64) -> (f64, f64) {
        let nv = self.veh.n_dof;
        let nvec = self.bridge.location_vector(x);
        let d = nvec.iter().zip(&self.u[nv..]).map(|(a, b)| a * b).sum();
        let acc = nvec.iter().zip(&self.udd[nv..]).map(|(a, b)| a * b).sum();
        (d, acc)
    }
}
