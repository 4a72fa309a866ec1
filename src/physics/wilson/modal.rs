//! The fast coupled solver, [`ModalSolver`] (see the parent module): the
//! bridge in its exact modal basis, each step's coupled system reduced by a
//! Woodbury-style elimination to a dense `(vehicle DOFs + axles)²` system
//! plus the per-mode passes of [`super::kernels`]. Here live its state, the
//! small dense solve, the axle shapes' bookkeeping (which slots are known
//! zeros) and the step itself, built once scalar and once for AVX2+FMA.

use super::kernels::{self, RhsPass, Simd, UpdatePass};
use super::{initial_acceleration, modal_diagonal, AxleInput, Coefs, CoupledSolver};
use super::{Observation, StepInput};
use crate::physics::bridge::BridgeModel;
use crate::physics::vehicle::{Vehicle, MAX_AXLES, MAX_DOF};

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
    back_substitute(a, b, n);
}

/// The back substitution of [`solve_small`] on its upper triangle.
#[inline(always)]
fn back_substitute<const N: usize>(a: &[[f64; N]; N], b: &mut [f64; N], n: usize) {
    for r in (0..n).rev() {
        let mut s = b[r];
        for c in r + 1..n {
            s -= a[r][c] * b[c];
        }
        b[r] = s / a[r][r];
    }
}

/// [`solve_small`]'s elimination done once, for a matrix that does not
/// change: the coupled matrix while no axle has reached the bridge (G = 0,
/// the approach, a third of a typical crossing's steps). Each solve applies
/// the stored multipliers and upper triangle with the same operations in the
/// same order as `solve_small`, so the solution is bit-identical (tested).
#[derive(Debug, Clone)]
struct Eliminated<const N: usize> {
    /// Multiplier of row `col` subtracted from row `r`, at `[r][col]`.
    f: [[f64; N]; N],
    /// The upper triangle after elimination.
    u: [[f64; N]; N],
}

impl<const N: usize> Eliminated<N> {
    fn new(mut a: [[f64; N]; N], n: usize) -> Self {
        let mut f = [[0.0; N]; N];
        for col in 0..n {
            let inv = 1.0 / a[col][col];
            for r in col + 1..n {
                let m = a[r][col] * inv;
                f[r][col] = m;
                for c in col + 1..n {
                    a[r][c] -= m * a[col][c];
                }
            }
        }
        Eliminated { f, u: a }
    }

    /// Solves in place for `b`; `n` is the size given to [`Eliminated::new`].
    #[inline(always)]
    fn solve(&self, b: &mut [f64; N], n: usize) {
        for col in 0..n {
            for r in col + 1..n {
                b[r] -= self.f[r][col] * b[col];
            }
        }
        back_substitute(&self.u, b, n);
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

/// The fast modal solver (see the module documentation).
pub struct ModalSolver<'a> {
    bridge: &'a BridgeModel,
    veh: &'a Vehicle,
    co: Coefs,
    /// Mode count padded to a multiple of [`kernels::scalar::LANES`]; padding modes stay zero.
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
    /// The coupled small system while the bridge is at rest (G = 0), eliminated once.
    at_rest: Eliminated<SMALL>,
    /// Total downward force on the bridge at t per axle, P_i + k_i r_i + c_i ṙ_i (N).
    bridge_force: [f64; MAX_AXLES],
    /// True once an axle has been on the bridge (before that the bridge is at rest).
    bridge_active: bool,
    /// Bridge deflection and velocity under each axle at the current time (m, m/s).
    w_axle: [(f64, f64); MAX_AXLES],
    obs: Observation,
    /// The build of the step to run ([`kernels::detect`], once, at construction).
    simd: Simd,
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
        let (nv, g0) = (veh.n_dof, [[0.0; MAX_AXLES]; MAX_AXLES]);
        let at_rest = Eliminated::new(coupled_matrix(nv, na, &vs, &veh.axles, &g0), nv + na);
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
            at_rest,
            bridge_force: [0.0; MAX_AXLES],
            bridge_active: false,
            w_axle: [(0.0, 0.0); MAX_AXLES],
            obs: Observation::default(),
            simd: kernels::detect(),
        };
        for (i, a) in veh.axles.iter().enumerate() {
            let inp = start[i];
            s.bridge_active |= shape::<{ kernels::SCALAR }>(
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
    fn step_impl<const SIMD: Simd, const NV: usize, const NA: usize>(&mut self, input: &StepInput) {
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
            any_on |= shape_pair::<SIMD>(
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
            let sums = kernels::rhs::<SIMD>(&co, &r, &mut self.base[..np]);
            uw = [sums[0], sums[1]];
            ub = [sums[2], sums[3]];
            g = [[sums[4], sums[5]], [sums[5], sums[6]]];
        }

        // δ_i = e_i w_v − u_i·w_q ; R̂_v ; the small system in (v_τ, ρ).
        let mut delta = [0.0; MAX_AXLES];
        let mut rhs = [0.0; SMALL];
        for r in 0..nv {
            let mut b = 0.0;
            for k in 0..nv {
                b += veh.mass[r][k] * gv[k] + veh.c_int[r][k] * wv[k];
            }
            rhs[r] = b;
        }
        for (i, ax) in axles.iter().enumerate() {
            let ew: f64 = (0..nv).map(|k| ax.e[k] * wv[k]).sum();
            delta[i] = ew - uw[i];
            let road_tau = (1.0 - theta) * vs.road_force[i] + theta * road_next[i];
            for r in 0..nv {
                rhs[r] += ax.e[r] * (road_tau + ax.c * delta[i]);
            }
        }
        for j in 0..na {
            let mut h = ub[j];
            for i in 0..na {
                h -= axles[i].c * delta[i] * g[j][i];
            }
            rhs[nv + j] = -h;
        }
        if active {
            let mut a = coupled_matrix(nv, na, vs, axles, &g);
            solve_small(&mut a, &mut rhs, nv + na);
        } else {
            self.at_rest.solve(&mut rhs, nv + na);
        }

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
            let w = kernels::update::<SIMD>(&co, &u, q, qd, qdd);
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
        self.step_dispatch::<{ kernels::AVX2 }>(input)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn step_avx512(&mut self, input: &StepInput) {
        self.step_dispatch::<{ kernels::AVX512 }>(input)
    }

    /// Forces the build of the step (for the tests that compare builds);
    /// one the CPU lacks is replaced by the widest it has.
    #[cfg(test)]
    fn with_simd(mut self, simd: Simd) -> Self {
        self.simd = simd.min(kernels::detect());
        self
    }

    /// Picks the compile-time specialisation for this vehicle's shape.
    #[inline(always)]
    fn step_dispatch<const SIMD: Simd>(&mut self, input: &StepInput) {
        match (self.vs.nv, self.vs.na) {
            (2, 2) => self.step_impl::<SIMD, 2, 2>(input),
            (1, 1) => self.step_impl::<SIMD, 1, 1>(input),
            (0, 1) => self.step_impl::<SIMD, 0, 1>(input),
            _ => self.step_impl::<SIMD, DYN, DYN>(input),
        }
    }
}

/// The coupled Wilson matrix of the small system in (v_τ, ρ): the vehicle's
/// `K + a0 M + a1 C`, the suspension columns `s_i e_i`, and the axle rows
/// `−e_j` and `δ_ij + G_ji s_i` (G = u_j·D⁻¹u_i).
#[inline(always)]
fn coupled_matrix(
    nv: usize,
    na: usize,
    vs: &VehicleState,
    axles: &[crate::physics::vehicle::Axle],
    g: &[[f64; MAX_AXLES]; MAX_AXLES],
) -> [[f64; SMALL]; SMALL] {
    let mut a = [[0.0; SMALL]; SMALL];
    for r in 0..nv {
        a[r][..nv].copy_from_slice(&vs.a_v[r][..nv]);
    }
    for (i, ax) in axles.iter().enumerate().take(na) {
        for r in 0..nv {
            a[r][nv + i] = vs.s[i] * ax.e[r];
        }
    }
    for j in 0..na {
        let row = nv + j;
        for i in 0..na {
            a[row][nv + i] = g[j][i] * vs.s[i];
        }
        a[row][nv + j] += 1.0;
        for k in 0..nv {
            a[row][k] = -axles[j].e[k];
        }
    }
    a
}

/// Modal shape u = Φᵀ N(x) of an axle at `x` (m) into `out` (stride long), true when on the bridge;
/// `zero` tracks whether `out` already holds zeros, so an axle off the bridge costs nothing.
#[inline(always)]
fn shape<const SIMD: Simd>(bridge: &BridgeModel, x: f64, out: &mut [f64], zero: &mut bool) -> bool {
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
            kernels::shape::<SIMD>(nv, rows, out);
            true
        }
    }
}

/// Modal shapes at two positions (t + Δt and t + τ). When both lie in the
/// same element (nearly every step) the four Φ rows are read once for both.
#[inline(always)]
fn shape_pair<const SIMD: Simd>(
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
            kernels::shape_pair::<SIMD>(n0, n1, r0, o0, o1);
            true
        }
        _ => {
            let a = shape::<SIMD>(bridge, x[0], o0, z0);
            let b = shape::<SIMD>(bridge, x[1], o1, z1);
            a | b
        }
    }
}

impl CoupledSolver for ModalSolver<'_> {
    fn step(&mut self, input: &StepInput) {
        #[cfg(target_arch = "x86_64")]
        match self.simd {
            // SAFETY: AVX-512F, AVX2 and FMA were detected at run time when the solver was built.
            kernels::AVX512 => return unsafe { self.step_avx512(input) },
            // SAFETY: AVX2 and FMA were detected at run time when the solver was built.
            kernels::AVX2 => return unsafe { self.step_avx2(input) },
            _ => {}
        }
        self.step_dispatch::<{ kernels::SCALAR }>(input)
    }

    fn observe(&self) -> Observation {
        self.obs
    }

    fn bridge_response(&self, x: f64) -> (f64, f64) {
        self.bridge.modal_dot_pair(x, &self.q, &self.qdd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The once-eliminated solve gives `solve_small`'s bits, on diagonally
    /// dominant matrices of every size the solver uses (1 … SMALL) and many
    /// right-hand sides each; an operation reordered in either fails it.
    #[test]
    fn eliminated_solve_is_solve_small_bit_for_bit() {
        let mut seed = 0x2012_u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for n in 1..=SMALL {
            let mut a = [[0.0; SMALL]; SMALL];
            for (r, row) in a.iter_mut().enumerate().take(n) {
                for x in row.iter_mut().take(n) {
                    *x = next() * 1e3;
                }
                row[r] += 4e3;
            }
            let once = Eliminated::new(a, n);
            for _ in 0..50 {
                let mut b = [0.0; SMALL];
                for x in b.iter_mut().take(n) {
                    *x = next() * 1e5;
                }
                let (mut want, mut got) = (b, b);
                solve_small(&mut a.clone(), &mut want, n);
                once.solve(&mut got, n);
                assert_eq!(want.map(f64::to_bits), got.map(f64::to_bits), "n = {n}");
            }
        }
    }

    /// The three builds of the step (scalar, AVX2, AVX-512) give the same
    /// crossing bit for bit: a lab half-car over a damaged 15 m beam whose
    /// 30 elements give 60 modes (a four-wide tail after seven eight-wide
    /// blocks), on a rough road, from the approach (bridge at rest) to off
    /// the far end. Builds the CPU lacks are replaced by the widest it has.
    #[test]
    fn every_build_of_the_step_gives_the_same_bits() {
        use crate::physics::beam::{BeamSpec, Damage, Preset};
        use crate::physics::vehicle::lab_vehicle;
        let mut spec = BeamSpec::preset(Preset::Span15).unwrap();
        spec.damage = Some(Damage {
            position: 7.6,
            severity: 0.3,
        });
        let bridge = BridgeModel::new(&spec);
        assert!(bridge.stride() % 8 == 4, "stride {}", bridge.stride());
        let veh = lab_vehicle(0);
        let dt = 1e-3;
        let at = |t: f64| -> [AxleInput; MAX_AXLES] {
            let mut out = [AxleInput::default(); MAX_AXLES];
            for (i, a) in veh.axles.iter().enumerate() {
                let x = -1.0 + 3.0 * t - a.offset;
                out[i] = AxleInput {
                    x,
                    r: 1e-3 * (1.7 * x).sin(),
                    rdot: 3.0 * 1.7e-3 * (1.7 * x).cos(),
                };
            }
            out
        };
        let run = |simd: Simd| {
            let mut s =
                ModalSolver::new(&bridge, &veh, dt, [0.0; MAX_DOF], &at(0.0)).with_simd(simd);
            let mut trace = Vec::new();
            for k in 1..=6000 {
                let t = k as f64 * dt;
                s.step(&StepInput {
                    next: at(t),
                    tau: at(t - dt + super::super::THETA * dt),
                });
                let o = s.observe();
                trace.extend(o.vdd.iter().chain(&o.suspension_force).map(|v| v.to_bits()));
                trace.push(s.bridge_response(7.5).1.to_bits());
            }
            trace
        };
        let scalar = run(kernels::SCALAR);
        assert_eq!(scalar, run(kernels::AVX2), "AVX2 build");
        assert_eq!(scalar, run(kernels::AVX512), "AVX-512 build");
    }
}
