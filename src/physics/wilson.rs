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
    a0: f64,
    a1: f64,
    a2: f64,
    a3: f64,
    a4: f64,
    a5: f64,
    a6: f64,
    a7: f64,
    a8: f64,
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
/// elimination with partial pivoting.
#[inline]
fn solve_small<const N: usize>(a: &mut [[f64; N]; N], b: &mut [f64; N], n: usize) {
    for col in 0..n {
        let mut p = col;
        for r in col + 1..n {
            if a[r][col].abs() > a[p][col].abs() {
                p = r;
            }
        }
        a.swap(col, p);
        b.swap(col, p);
        let d = a[col][col];
        for r in col + 1..n {
            let f = a[r][col] / d;
            if f != 0.0 {
                for c in col..n {
                    a[r][c] -= f * a[col][c];
                }
                b[r] -= f * b[col];
            }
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

/// The fast modal solver (see the module documentation).
pub struct ModalSolver<'a> {
    bridge: &'a BridgeModel,
    veh: &'a Vehicle,
    co: Coefs,
    n: usize,
    /// 1 / (ω_j² + a0 + a1 (α + βω_j²)).
    d_inv: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    /// Modal shapes at t (per axle, n each), then at t + Δt, then at t + τ.
    u_cur: Vec<f64>,
    u_next: Vec<f64>,
    u_tau: Vec<f64>,
    on_cur: [bool; MAX_AXLES],
    base: Vec<f64>,
    vs: VehicleState,
    /// Total downward force on the bridge at t per axle, P_i + k_i r_i + c_i ṙ_i (N).
    bridge_force: [f64; MAX_AXLES],
    /// True once an axle has been on the bridge (before that the bridge is at rest).
    bridge_active: bool,
    obs: Observation,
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
        let n = bridge.n_modes();
        let d_inv = bridge
            .omega
            .iter()
            .zip(&bridge.modal_damping)
            .map(|(w, c)| 1.0 / (w * w + co.a0 + co.a1 * c))
            .collect();
        let na = veh.axles.len();
        let vdd0 = initial_acceleration(veh, &v0, &start[..na]);
        let vs = VehicleState::new(veh, &co, v0, [0.0; MAX_DOF], vdd0);
        let mut s = ModalSolver {
            bridge,
            veh,
            co,
            n,
            d_inv,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            u_cur: vec![0.0; MAX_AXLES * n],
            u_next: vec![0.0; MAX_AXLES * n],
            u_tau: vec![0.0; MAX_AXLES * n],
            on_cur: [false; MAX_AXLES],
            base: vec![0.0; n],
            vs,
            bridge_force: [0.0; MAX_AXLES],
            bridge_active: false,
            obs: Observation::default(),
        };
        for (i, a) in veh.axles.iter().enumerate() {
            let inp = start[i];
            s.on_cur[i] = bridge.modal_shape(inp.x, &mut s.u_cur[i * n..(i + 1) * n]);
            s.vs.road_force[i] = a.k * inp.r + a.c * inp.rdot;
            s.bridge_force[i] = a.static_load + s.vs.road_force[i];
            s.bridge_active |= s.on_cur[i];
        }
        s.refresh_observation(start);
        s
    }

    fn refresh_observation(&mut self, axles: &[AxleInput; MAX_AXLES]) {
        let n = self.n;
        self.obs.v = self.vs.v;
        self.obs.vd = self.vs.vd;
        self.obs.vdd = self.vs.vdd;
        for (i, a) in self.veh.axles.iter().enumerate() {
            let (mut wq, mut wqd) = (0.0, 0.0);
            if self.on_cur[i] {
                let u = &self.u_cur[i * n..(i + 1) * n];
                for j in 0..n {
                    wq += u[j] * self.q[j];
                    wqd += u[j] * self.qd[j];
                }
            }
            let ev: f64 = (0..self.vs.nv).map(|k| a.e[k] * self.vs.v[k]).sum();
            let evd: f64 = (0..self.vs.nv).map(|k| a.e[k] * self.vs.vd[k]).sum();
            self.obs.suspension_force[i] =
                a.k * (ev - wq - axles[i].r) + a.c * (evd - wqd - axles[i].rdot);
        }
    }
}

impl CoupledSolver for ModalSolver<'_> {
    fn step(&mut self, input: &StepInput) {
        let co = self.co;
        let n = self.n;
        let (nv, na) = (self.vs.nv, self.vs.na);
        let theta = co.theta;
        // Axle shapes and loads at t+Δt and t+τ.
        let mut on_tau = [false; MAX_AXLES];
        let mut on_next = [false; MAX_AXLES];
        let mut road_next = [0.0; MAX_AXLES];
        let mut bforce_next = [0.0; MAX_AXLES];
        for (i, a) in self.veh.axles.iter().enumerate() {
            on_next[i] = self
                .bridge
                .modal_shape(input.next[i].x, &mut self.u_next[i * n..(i + 1) * n]);
            on_tau[i] = self
                .bridge
                .modal_shape(input.tau[i].x, &mut self.u_tau[i * n..(i + 1) * n]);
            road_next[i] = a.k * input.next[i].r + a.c * input.next[i].rdot;
            bforce_next[i] = a.static_load + road_next[i];
        }
        let active = self.bridge_active || on_tau.iter().chain(&on_next).any(|&b| b);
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
        // u_i·w_q, u_i·D⁻¹ base, G_ij = u_i·D⁻¹u_j.
        let mut uw = [0.0; MAX_AXLES];
        let mut ub = [0.0; MAX_AXLES];
        let mut g = [[0.0; MAX_AXLES]; MAX_AXLES];
        if active {
            let fc: [f64; MAX_AXLES] =
                std::array::from_fn(|i| -(1.0 - theta) * self.bridge_force[i]);
            let fnx: [f64; MAX_AXLES] = std::array::from_fn(|i| -theta * bforce_next[i]);
            let (q, qd, qdd) = (&self.q, &self.qd, &self.qdd);
            let cq = &self.bridge.modal_damping;
            let dinv = &self.d_inv;
            let base = &mut self.base;
            let uc = &self.u_cur;
            let un = &self.u_next;
            let ut = &self.u_tau;
            if na == 2 {
                let (uc0, uc1) = uc.split_at(n);
                let (un0, un1) = un.split_at(n);
                let (ut0, ut1) = ut.split_at(n);
                for j in 0..n {
                    let w = co.a1 * q[j] + 2.0 * qd[j] + co.a3 * qdd[j];
                    let gq = co.a0 * q[j] + co.a2 * qd[j] + 2.0 * qdd[j];
                    let b = gq
                        + cq[j] * w
                        + fc[0] * uc0[j]
                        + fc[1] * uc1[j]
                        + fnx[0] * un0[j]
                        + fnx[1] * un1[j];
                    base[j] = b;
                    let (t0, t1) = (ut0[j], ut1[j]);
                    uw[0] += t0 * w;
                    uw[1] += t1 * w;
                    let db = dinv[j] * b;
                    ub[0] += t0 * db;
                    ub[1] += t1 * db;
                    let d0 = dinv[j] * t0;
                    g[0][0] += t0 * d0;
                    g[0][1] += t1 * d0;
                    g[1][1] += t1 * dinv[j] * t1;
                }
                g[1][0] = g[0][1];
            } else {
                for j in 0..n {
                    let w = co.a1 * q[j] + 2.0 * qd[j] + co.a3 * qdd[j];
                    let gq = co.a0 * q[j] + co.a2 * qd[j] + 2.0 * qdd[j];
                    let mut b = gq + cq[j] * w;
                    for i in 0..na {
                        b += fc[i] * uc[i * n + j] + fnx[i] * un[i * n + j];
                    }
                    base[j] = b;
                    let db = dinv[j] * b;
                    for i in 0..na {
                        let ti = ut[i * n + j];
                        uw[i] += ti * w;
                        ub[i] += ti * db;
                        for k in 0..na {
                            g[i][k] += ti * dinv[j] * ut[k * n + j];
                        }
                    }
                }
            }
        }

        // δ_i = e_i w_v − u_i·w_q ; R̂_v ; the small system in (v_τ, ρ).
        let veh = self.veh;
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
        for (i, ax) in veh.axles.iter().enumerate() {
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
                h -= veh.axles[i].c * delta[i] * g[j][i];
                a[row][nv + i] = g[j][i] * vs.s[i];
            }
            a[row][nv + j] += 1.0;
            for k in 0..nv {
                a[row][k] = -veh.axles[j].e[k];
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

        // Bridge update: q_τ = D⁻¹(base + Σ (s_i ρ_i − c_i δ_i) u_i), then Wilson.
        if active {
            let coef: [f64; MAX_AXLES] = std::array::from_fn(|i| {
                if i < na {
                    vs.s[i] * rhs[nv + i] - veh.axles[i].c * delta[i]
                } else {
                    0.0
                }
            });
            let (q, qd, qdd) = (&mut self.q, &mut self.qd, &mut self.qdd);
            let ut = &self.u_tau;
            let base = &self.base;
            let dinv = &self.d_inv;
            for j in 0..n {
                let mut b = base[j];
                for (i, c) in coef.iter().enumerate().take(na) {
                    b += c * ut[i * n + j];
                }
                let qt = dinv[j] * b;
                let acc = co.a4 * (qt - q[j]) + co.a5 * qd[j] + co.a6 * qdd[j];
                let vel = qd[j] + co.a7 * (acc + qdd[j]);
                let dis = q[j] + co.dt * qd[j] + co.a8 * (acc + 2.0 * qdd[j]);
                qdd[j] = acc;
                qd[j] = vel;
                q[j] = dis;
            }
        }
        std::mem::swap(&mut self.u_cur, &mut self.u_next);
        self.on_cur = on_next;
        self.bridge_force = bforce_next;
        self.refresh_observation(&input.next);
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
