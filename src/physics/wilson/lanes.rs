//! The modal solver's step for W crossings advanced together, one per
//! lane ([`LaneSolver`]); [`super::ModalSolver`] is its one-lane form.
//!
//! What is batched: every per-step operation that does not loop over the
//! modes — the vehicle's Wilson vectors, the right-hand side of the small
//! system, its assembly and elimination (`solve_small`), the vehicle
//! update and the suspension forces — is written once with [`Lane`]
//! values, so W crossings share each instruction (the step's AVX2 and
//! AVX-512 builds, picked at run time, pack the lanes four or eight to a
//! register; the engine runs four, [`lane_width`]), and the W latency
//! chains of the small solve run side by side. What is not: the per-mode passes
//! (shapes, right-hand side, update) run lane after lane with the
//! [`super::kernels`], already four or eight modes per instruction; the
//! road and drive under the axles are each lane's caller's.
//!
//! Each lane carries its own bridge (its own modal frequencies and damping:
//! a pass at another temperature), vehicle parameters, road, speed, step
//! Δt (a pass at another speed is sampled at its own fs) and step count
//! (the caller feeds each lane its own inputs), and performs exactly the
//! one-lane step's operations in the same order, so every lane is
//! bit-identical to the crossing run alone, whatever its neighbours.
//! Lanes share the vehicle's shape (DOFs and axles).

use super::kernels::{self, RhsPass, Simd, UpdatePass};
use super::lane::Lane;
use super::{
    initial_acceleration, modal_diagonal, AxleInput, Coefs, Observation, StepInput, THETA,
};
use crate::error::{Error, Result};
use crate::physics::bridge::BridgeModel;
use crate::physics::vehicle::{Vehicle, MAX_AXLES, MAX_DOF};

/// How many crossings this CPU advances together in a [`LaneSolver`]: 4
/// (one AVX2 register of f64) with AVX2+FMA, AVX-512F or not, and 1
/// otherwise. Eight lanes, one AVX-512 register, were measured slower
/// than four on the Zen 5 this was tuned on (355–363 against 418–421
/// crossings/s per thread, BENCHMARKS.md): the eight lanes' modal states
/// and inputs no longer fit the L1 cache beside the small system's
/// eight-wide arrays.
pub fn lane_width() -> usize {
    if kernels::detect() >= kernels::AVX2 {
        4
    } else {
        1
    }
}

/// Size of the small coupled system: vehicle DOFs and axle relative displacements.
const SMALL: usize = MAX_DOF + MAX_AXLES;

/// Marks a vehicle dimension known only at run time in [`LaneSolver`]'s step.
const DYN: usize = usize::MAX;

type Square<const W: usize> = [[Lane<W>; SMALL]; SMALL];

/// Solves the small dense system `a x = b` (n ≤ 6) in place, lane by
/// lane, by Gaussian elimination without pivoting: the coupled Wilson
/// matrix in (v, ρ) has the vehicle's `K + a0 M + a1 C` and `I + G S`
/// (G, S ≥ 0) on its diagonal blocks, with positive Schur complements, so
/// no pivot vanishes.
#[inline(always)]
fn solve_small<const W: usize>(a: &mut Square<W>, b: &mut [Lane<W>; SMALL], n: usize) {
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
fn back_substitute<const W: usize>(a: &Square<W>, b: &mut [Lane<W>; SMALL], n: usize) {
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
struct Eliminated<const W: usize> {
    /// Multiplier of row `col` subtracted from row `r`, at `[r][col]`.
    f: Square<W>,
    /// The upper triangle after elimination.
    u: Square<W>,
}

impl<const W: usize> Eliminated<W> {
    fn new(mut a: Square<W>, n: usize) -> Self {
        let mut f = [[Lane::zero(); SMALL]; SMALL];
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
    fn solve(&self, b: &mut [Lane<W>; SMALL], n: usize) {
        for col in 0..n {
            for r in col + 1..n {
                b[r] -= self.f[r][col] * b[col];
            }
        }
        back_substitute(&self.u, b, n);
    }
}

/// The vehicles' part of the state and their constant Wilson matrices,
/// one lane per crossing.
#[derive(Debug, Clone)]
struct VehicleLanes<const W: usize> {
    nv: usize,
    na: usize,
    v: [Lane<W>; MAX_DOF],
    vd: [Lane<W>; MAX_DOF],
    vdd: [Lane<W>; MAX_DOF],
    /// `K_int + a0 M_v + a1 C_int`.
    a_v: [[Lane<W>; MAX_DOF]; MAX_DOF],
    /// Mass matrix M_v and internal damping C_int.
    mass: [[Lane<W>; MAX_DOF]; MAX_DOF],
    c_int: [[Lane<W>; MAX_DOF]; MAX_DOF],
    /// Per axle: e_i, k_i, c_i, P_i and s_i = k_i + a1 c_i.
    e: [[Lane<W>; MAX_DOF]; MAX_AXLES],
    k: [Lane<W>; MAX_AXLES],
    c: [Lane<W>; MAX_AXLES],
    s: [Lane<W>; MAX_AXLES],
    /// Road force on the vehicle at t per axle, k_i r_i + c_i ṙ_i (N).
    road_force: [Lane<W>; MAX_AXLES],
    /// Suspension force F_i at the current time (N).
    suspension_force: [Lane<W>; MAX_AXLES],
}

impl<const W: usize> VehicleLanes<W> {
    fn new(
        vehs: [&Vehicle; W],
        co: &[Coefs; W],
        v0: &[[f64; MAX_DOF]; W],
        vdd0: [[f64; MAX_DOF]; W],
    ) -> Self {
        let z = Lane::zero();
        let mut s = VehicleLanes {
            nv: vehs[0].n_dof,
            na: vehs[0].axles.len(),
            v: [z; MAX_DOF],
            vd: [z; MAX_DOF],
            vdd: [z; MAX_DOF],
            a_v: [[z; MAX_DOF]; MAX_DOF],
            mass: [[z; MAX_DOF]; MAX_DOF],
            c_int: [[z; MAX_DOF]; MAX_DOF],
            e: [[z; MAX_DOF]; MAX_AXLES],
            k: [z; MAX_AXLES],
            c: [z; MAX_AXLES],
            s: [z; MAX_AXLES],
            road_force: [z; MAX_AXLES],
            suspension_force: [z; MAX_AXLES],
        };
        for (l, veh) in vehs.iter().enumerate() {
            let co = &co[l];
            for i in 0..MAX_DOF {
                s.v[i].0[l] = v0[l][i];
                s.vdd[i].0[l] = vdd0[l][i];
                for j in 0..MAX_DOF {
                    s.mass[i][j].0[l] = veh.mass[i][j];
                    s.c_int[i][j].0[l] = veh.c_int[i][j];
                    if i < s.nv && j < s.nv {
                        s.a_v[i][j].0[l] =
                            veh.k_int[i][j] + co.a0 * veh.mass[i][j] + co.a1 * veh.c_int[i][j];
                    }
                }
            }
            for (i, a) in veh.axles.iter().enumerate() {
                for k in 0..MAX_DOF {
                    s.e[i][k].0[l] = a.e[k];
                }
                s.k[i].0[l] = a.k;
                s.c[i].0[l] = a.c;
                s.s[i].0[l] = a.k + co.a1 * a.c;
            }
        }
        s
    }
}

/// The integration constants ([`Coefs`]) the vehicles' part of the step
/// uses, lane `l` holding lane `l`'s, so that each lane multiplies by its
/// own Δt's constants exactly as the scalar step does.
#[derive(Debug, Clone, Copy)]
struct LaneCoefs<const W: usize> {
    dt: Lane<W>,
    a0: Lane<W>,
    a1: Lane<W>,
    a2: Lane<W>,
    a3: Lane<W>,
    a4: Lane<W>,
    a5: Lane<W>,
    a6: Lane<W>,
    a7: Lane<W>,
    a8: Lane<W>,
}

impl<const W: usize> LaneCoefs<W> {
    fn new(co: &[Coefs; W]) -> Self {
        let f = |g: fn(&Coefs) -> f64| Lane(std::array::from_fn(|l| g(&co[l])));
        LaneCoefs {
            dt: f(|c| c.dt),
            a0: f(|c| c.a0),
            a1: f(|c| c.a1),
            a2: f(|c| c.a2),
            a3: f(|c| c.a3),
            a4: f(|c| c.a4),
            a5: f(|c| c.a5),
            a6: f(|c| c.a6),
            a7: f(|c| c.a7),
            a8: f(|c| c.a8),
        }
    }
}

/// One lane's bridge part: its modal state, the axles' modal shapes and
/// the loads on the bridge.
struct Modes<'a> {
    bridge: &'a BridgeModel,
    /// Mode count padded to a multiple of the kernels' width; padding modes stay zero.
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
    /// Static loads P_i (N).
    static_load: [f64; MAX_AXLES],
    /// Total downward force on the bridge at t per axle, P_i + k_i r_i + c_i ṙ_i (N).
    bridge_force: [f64; MAX_AXLES],
    /// True once an axle has been on the bridge (before that the bridge is at rest).
    bridge_active: bool,
    /// Bridge deflection and velocity under each axle at the current time (m, m/s).
    w_axle: [(f64, f64); MAX_AXLES],
}

/// W crossings, each over its own bridge with its own step, by vehicles of the same
/// shape, advanced together (see the module documentation).
pub struct LaneSolver<'a, const W: usize> {
    /// Each lane's integration constants (its own step Δt) …
    co: [Coefs; W],
    /// … and the same, lane-wise, for the vehicles' part of the step (made
    /// once from `co`, as the step reads it every step).
    lc: LaneCoefs<W>,
    modes: [Modes<'a>; W],
    vs: VehicleLanes<W>,
    /// The coupled small system while the bridge is at rest (G = 0), eliminated once.
    at_rest: Eliminated<W>,
    /// Lanes taken out of the stepping ([`LaneSolver::retire`]).
    retired: [bool; W],
    /// The build of the step to run ([`kernels::detect`], once, at construction).
    simd: Simd,
}

impl<'a, const W: usize> LaneSolver<'a, W> {
    /// W solvers at rest, lane `l` on `bridges[l]` with `vehicles[l]` at
    /// `v0[l]` with zero velocity, its axles as in `start[l]`, stepping by
    /// `dt[l]` (s). The vehicles must have the same DOFs and axles.
    pub fn new(
        bridges: [&'a BridgeModel; W],
        vehicles: [&Vehicle; W],
        dt: [f64; W],
        v0: [[f64; MAX_DOF]; W],
        start: &[[AxleInput; MAX_AXLES]; W],
    ) -> Result<Self> {
        let (nv, na) = (vehicles[0].n_dof, vehicles[0].axles.len());
        if let Some(v) = vehicles
            .iter()
            .find(|v| v.n_dof != nv || v.axles.len() != na)
        {
            return Err(Error::invalid(
                "lane vehicles",
                &v.name,
                format!("every lane's vehicle needs {nv} DOFs and {na} axles, as lane 0's"),
            ));
        }
        if na == 0 || na > MAX_AXLES {
            return Err(Error::invalid("vehicle axles", na, "must be 1 or 2"));
        }
        let co = dt.map(Coefs::new);
        let vdd0: [[f64; MAX_DOF]; W] =
            std::array::from_fn(|l| initial_acceleration(vehicles[l], &v0[l], &start[l][..na]));
        let mut vs = VehicleLanes::new(vehicles, &co, &v0, vdd0);
        // Road force on each vehicle at the start, k_i r_i + c_i ṙ_i (N).
        let road0: [[f64; MAX_AXLES]; W] = std::array::from_fn(|l| {
            let mut f = [0.0; MAX_AXLES];
            for (i, a) in vehicles[l].axles.iter().enumerate() {
                let inp = start[l][i];
                f[i] = a.k * inp.r + a.c * inp.rdot;
                vs.road_force[i].0[l] = f[i];
            }
            f
        });
        let g0 = [[Lane::zero(); MAX_AXLES]; MAX_AXLES];
        let at_rest = Eliminated::new(coupled_matrix(nv, na, &vs, &g0), nv + na);
        let modes = std::array::from_fn(|l| {
            let bridge = bridges[l];
            let np = bridge.stride();
            let (d_inv, cq) = modal_diagonal(bridge, &co[l]);
            let mut m = Modes {
                bridge,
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
                static_load: [0.0; MAX_AXLES],
                bridge_force: [0.0; MAX_AXLES],
                bridge_active: false,
                w_axle: [(0.0, 0.0); MAX_AXLES],
            };
            for (i, a) in vehicles[l].axles.iter().enumerate() {
                let inp = start[l][i];
                m.bridge_active |= shape::<{ kernels::SCALAR }>(
                    bridge,
                    inp.x,
                    &mut m.u_cur[i * np..(i + 1) * np],
                    &mut m.zero_cur[i],
                );
                m.static_load[i] = a.static_load;
                m.bridge_force[i] = a.static_load + road0[l][i];
            }
            m
        });
        let mut s = LaneSolver {
            co,
            lc: LaneCoefs::new(&co),
            modes,
            vs,
            at_rest,
            retired: [false; W],
            simd: kernels::detect(),
        };
        s.refresh_suspension(start);
        Ok(s)
    }

    /// Suspension forces at the current time from the vehicle state, the
    /// bridge under each axle and the road `axles` (per lane).
    #[inline(always)]
    fn refresh_suspension(&mut self, axles: &[[AxleInput; MAX_AXLES]; W]) {
        let vs = &mut self.vs;
        for i in 0..vs.na {
            let (mut wq, mut wqd, mut r, mut rdot) =
                (Lane::zero(), Lane::zero(), Lane::zero(), Lane::zero());
            for l in 0..W {
                (wq.0[l], wqd.0[l]) = self.modes[l].w_axle[i];
                r.0[l] = axles[l][i].r;
                rdot.0[l] = axles[l][i].rdot;
            }
            // `Sum` for f64 starts from −0.0; so do these.
            let (mut ev, mut evd) = (Lane::splat(-0.0), Lane::splat(-0.0));
            for k in 0..vs.nv {
                ev += vs.e[i][k] * vs.v[k];
                evd += vs.e[i][k] * vs.vd[k];
            }
            vs.suspension_force[i] = vs.k[i] * (ev - wq - r) + vs.c[i] * (evd - wqd - rdot);
        }
    }

    /// Takes lane `l` out of the stepping: from the next step on its modal
    /// passes (the per-mode work) are skipped and what it reports is
    /// meaningless. For a lane whose record has ended, or one that only
    /// pads a group; the other lanes are not affected.
    pub fn retire(&mut self, l: usize) {
        self.retired[l] = true;
    }

    /// What lane `l` reports at the current time.
    pub fn observe(&self, l: usize) -> Observation {
        let vs = &self.vs;
        let mut o = Observation::default();
        for k in 0..MAX_DOF {
            o.v[k] = vs.v[k].0[l];
            o.vd[k] = vs.vd[k].0[l];
            o.vdd[k] = vs.vdd[k].0[l];
        }
        for i in 0..vs.na {
            o.suspension_force[i] = vs.suspension_force[i].0[l];
        }
        o
    }

    /// Lane `l`'s bridge deflection (m) and acceleration (m/s²) at `x` (m).
    pub fn bridge_response(&self, l: usize, x: f64) -> (f64, f64) {
        let m = &self.modes[l];
        m.bridge.modal_dot_pair(x, &m.q, &m.qdd)
    }

    /// Advances every lane from t to t + Δt, lane `l` with `input[l]`.
    pub fn step(&mut self, input: &[StepInput; W]) {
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

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn step_avx2(&mut self, input: &[StepInput; W]) {
        self.step_dispatch::<{ kernels::AVX2 }>(input)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn step_avx512(&mut self, input: &[StepInput; W]) {
        self.step_dispatch::<{ kernels::AVX512 }>(input)
    }

    /// Forces the build of the step (for the tests that compare builds);
    /// one the CPU lacks is replaced by the widest it has.
    #[cfg(test)]
    pub(super) fn with_simd(mut self, simd: Simd) -> Self {
        self.simd = simd.min(kernels::detect());
        self
    }

    /// Picks the compile-time specialisation for this vehicle's shape.
    #[inline(always)]
    fn step_dispatch<const SIMD: Simd>(&mut self, input: &[StepInput; W]) {
        match (self.vs.nv, self.vs.na) {
            (2, 2) => self.step_impl::<SIMD, 2, 2>(input),
            (1, 1) => self.step_impl::<SIMD, 1, 1>(input),
            (0, 1) => self.step_impl::<SIMD, 0, 1>(input),
            _ => self.step_impl::<SIMD, DYN, DYN>(input),
        }
    }

    /// One Wilson-θ step of every lane; `inline(always)` so each
    /// CPU-feature build above gets its own copy. `NV`/`NA` are the
    /// vehicle DOFs and axles when known at compile time (the common
    /// vehicles get their own unrolled copy), or [`DYN`].
    #[inline(always)]
    fn step_impl<const SIMD: Simd, const NV: usize, const NA: usize>(
        &mut self,
        input: &[StepInput; W],
    ) {
        let (co, lc) = (self.co, self.lc);
        let nv = if NV == DYN { self.vs.nv } else { NV };
        let na = if NA == DYN { self.vs.na } else { NA };
        let theta = THETA;

        // Per lane: axle shapes and loads at t+Δt and t+τ, and the fused
        // pass over the modes: base_q, and the dot products u_i·w_q,
        // u_i·D⁻¹ base, G_ij = u_i·D⁻¹u_j (absent axles are zero vectors).
        let mut road_next = [Lane::<W>::zero(); MAX_AXLES];
        let mut bforce_next = [[0.0; MAX_AXLES]; W];
        let mut active = [false; W];
        let mut uw = [Lane::<W>::zero(); MAX_AXLES];
        let mut ub = [Lane::<W>::zero(); MAX_AXLES];
        let mut g = [[Lane::<W>::zero(); MAX_AXLES]; MAX_AXLES];
        for l in 0..W {
            if self.retired[l] {
                continue;
            }
            let m = &mut self.modes[l];
            let np = m.np;
            let inp = &input[l];
            let mut any_on = false;
            for i in 0..na {
                let slot = i * np..(i + 1) * np;
                any_on |= shape_pair::<SIMD>(
                    m.bridge,
                    [inp.next[i].x, inp.tau[i].x],
                    [&mut m.u_next[slot.clone()], &mut m.u_tau[slot]],
                    [&mut m.zero_next[i], &mut m.zero_tau[i]],
                );
                let rn = self.vs.k[i].0[l] * inp.next[i].r + self.vs.c[i].0[l] * inp.next[i].rdot;
                road_next[i].0[l] = rn;
                bforce_next[l][i] = m.static_load[i] + rn;
            }
            active[l] = m.bridge_active || any_on;
            m.bridge_active = active[l];
            if active[l] {
                let fc0 = -(1.0 - theta) * m.bridge_force[0];
                let fc1 = -(1.0 - theta) * m.bridge_force[1];
                let fn0 = -theta * bforce_next[l][0];
                let fn1 = -theta * bforce_next[l][1];
                let (uc0, uc1) = m.u_cur.split_at(np);
                let (un0, un1) = m.u_next.split_at(np);
                let (ut0, ut1) = m.u_tau.split_at(np);
                let r = RhsPass {
                    q: &m.q[..np],
                    qd: &m.qd[..np],
                    qdd: &m.qdd[..np],
                    cq: &m.cq[..np],
                    dinv: &m.d_inv[..np],
                    uc: [&uc0[..np], &uc1[..np]],
                    un: [&un0[..np], &un1[..np]],
                    ut: [&ut0[..np], &ut1[..np]],
                    fc: [fc0, fc1],
                    fnx: [fn0, fn1],
                };
                let sums = kernels::rhs::<SIMD>(&co[l], &r, &mut m.base[..np]);
                uw[0].0[l] = sums[0];
                uw[1].0[l] = sums[1];
                ub[0].0[l] = sums[2];
                ub[1].0[l] = sums[3];
                g[0][0].0[l] = sums[4];
                g[0][1].0[l] = sums[5];
                g[1][0].0[l] = sums[5];
                g[1][1].0[l] = sums[6];
            }
        }
        let any_active = active.iter().any(|&a| a);

        // Every lane at once: w = a1 u + 2u̇ + a3 ü and g = a0 u + a2 u̇ + 2ü
        // for the vehicle; δ_i = e_i w_v − u_i·w_q ; R̂_v ; the small
        // system in (v_τ, ρ).
        let vs = &self.vs;
        let mut wv = [Lane::<W>::zero(); MAX_DOF];
        let mut gv = [Lane::<W>::zero(); MAX_DOF];
        for k in 0..nv {
            wv[k] = lc.a1 * vs.v[k] + 2.0 * vs.vd[k] + lc.a3 * vs.vdd[k];
            gv[k] = lc.a0 * vs.v[k] + lc.a2 * vs.vd[k] + 2.0 * vs.vdd[k];
        }
        let mut delta = [Lane::<W>::zero(); MAX_AXLES];
        let mut rhs = [Lane::<W>::zero(); SMALL];
        for r in 0..nv {
            let mut b = Lane::zero();
            for k in 0..nv {
                b += vs.mass[r][k] * gv[k] + vs.c_int[r][k] * wv[k];
            }
            rhs[r] = b;
        }
        for i in 0..na {
            // `Sum` for f64 starts from −0.0; so does this.
            let mut ew = Lane::splat(-0.0);
            for k in 0..nv {
                ew += vs.e[i][k] * wv[k];
            }
            delta[i] = ew - uw[i];
            let road_tau = (1.0 - theta) * vs.road_force[i] + theta * road_next[i];
            for r in 0..nv {
                rhs[r] += vs.e[i][r] * (road_tau + vs.c[i] * delta[i]);
            }
        }
        for j in 0..na {
            let mut h = ub[j];
            for i in 0..na {
                h -= vs.c[i] * delta[i] * g[j][i];
            }
            rhs[nv + j] = -h;
        }
        // A lane at rest has G = 0, so its coupled matrix is the one
        // eliminated at construction and either solve gives its bits.
        if any_active {
            let mut a = coupled_matrix(nv, na, vs, &g);
            solve_small(&mut a, &mut rhs, nv + na);
        } else {
            self.at_rest.solve(&mut rhs, nv + na);
        }

        // Vehicle update.
        let vs = &mut self.vs;
        for k in 0..nv {
            let vt = rhs[k];
            let acc = lc.a4 * (vt - vs.v[k]) + lc.a5 * vs.vd[k] + lc.a6 * vs.vdd[k];
            let vel = vs.vd[k] + lc.a7 * (acc + vs.vdd[k]);
            let dis = vs.v[k] + lc.dt * vs.vd[k] + lc.a8 * (acc + 2.0 * vs.vdd[k]);
            vs.vdd[k] = acc;
            vs.vd[k] = vel;
            vs.v[k] = dis;
        }
        vs.road_force[..na].copy_from_slice(&road_next[..na]);
        let coefs: [Lane<W>; MAX_AXLES] = std::array::from_fn(|i| {
            if i < na {
                vs.s[i] * rhs[nv + i] - vs.c[i] * delta[i]
            } else {
                Lane::zero()
            }
        });

        // Per lane, the bridge update: q_τ = D⁻¹(base + Σ (s_i ρ_i − c_i δ_i) u_i),
        // then Wilson, fused with the deflection and velocity under each axle at t+Δt.
        for l in 0..W {
            if self.retired[l] {
                continue;
            }
            let m = &mut self.modes[l];
            let np = m.np;
            if active[l] {
                let (ut0, ut1) = m.u_tau.split_at(np);
                let (un0, un1) = m.u_next.split_at(np);
                let u = UpdatePass {
                    ut: [&ut0[..np], &ut1[..np]],
                    un: [&un0[..np], &un1[..np]],
                    base: &m.base[..np],
                    dinv: &m.d_inv[..np],
                    coef: [coefs[0].0[l], coefs[1].0[l]],
                };
                let (q, qd, qdd) = (&mut m.q[..np], &mut m.qd[..np], &mut m.qdd[..np]);
                let w = kernels::update::<SIMD>(&co[l], &u, q, qd, qdd);
                m.w_axle = [(w[0], w[2]), (w[1], w[3])];
            }
            std::mem::swap(&mut m.u_cur, &mut m.u_next);
            std::mem::swap(&mut m.zero_cur, &mut m.zero_next);
            m.bridge_force = bforce_next[l];
        }
        let next: [[AxleInput; MAX_AXLES]; W] = std::array::from_fn(|l| input[l].next);
        self.refresh_suspension(&next);
    }
}

/// The coupled Wilson matrix of the small system in (v_τ, ρ): the vehicle's
/// `K + a0 M + a1 C`, the suspension columns `s_i e_i`, and the axle rows
/// `−e_j` and `δ_ij + G_ji s_i` (G = u_j·D⁻¹u_i).
#[inline(always)]
fn coupled_matrix<const W: usize>(
    nv: usize,
    na: usize,
    vs: &VehicleLanes<W>,
    g: &[[Lane<W>; MAX_AXLES]; MAX_AXLES],
) -> Square<W> {
    let mut a = [[Lane::zero(); SMALL]; SMALL];
    for r in 0..nv {
        a[r][..nv].copy_from_slice(&vs.a_v[r][..nv]);
    }
    for i in 0..na {
        for r in 0..nv {
            a[r][nv + i] = vs.s[i] * vs.e[i][r];
        }
    }
    for j in 0..na {
        let row = nv + j;
        for i in 0..na {
            a[row][nv + i] = g[j][i] * vs.s[i];
        }
        a[row][nv + j] += Lane::splat(1.0);
        for k in 0..nv {
            a[row][k] = -vs.e[j][k];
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
            let mut a = [[Lane::<2>::zero(); SMALL]; SMALL];
            for (r, row) in a.iter_mut().enumerate().take(n) {
                for x in row.iter_mut().take(n) {
                    *x = Lane([next() * 1e3, next() * 1e3]);
                }
                row[r] += Lane::splat(4e3);
            }
            let once = Eliminated::new(a, n);
            for _ in 0..50 {
                let mut b = [Lane::<2>::zero(); SMALL];
                for x in b.iter_mut().take(n) {
                    *x = Lane([next() * 1e5, next() * 1e5]);
                }
                let (mut want, mut got) = (b, b);
                solve_small(&mut a.clone(), &mut want, n);
                once.solve(&mut got, n);
                let bits = |v: [Lane<2>; SMALL]| v.map(|x| x.0.map(f64::to_bits));
                assert_eq!(bits(want), bits(got), "n = {n}");
            }
        }
    }
}
