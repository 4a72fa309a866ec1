//! Wilson-θ for several vehicles on one bridge, with any number of axles
//! and optionally unilateral wheel contact (issue 16).
//!
//! The same equations and elimination as [`super::wilson::ModalSolver`]
//! (see there), written for vectors of vehicles and axles instead of the
//! fixed one-vehicle, two-axle form that the fast path keeps:
//!
//! * the beam in its exact modal basis (mass I, stiffness and damping
//!   diagonal), each axle a rank-one coupling through `u_i = Φᵀ N(x_i)`;
//! * per step, the small dense system in (all vehicle DOFs, one relative
//!   displacement per axle) and O(axles × modes) vector work. The axle
//!   Gram matrix `G_ij = u_iᵀ D⁻¹ u_j` is read from `H = Φ D⁻¹ Φᵀ` on the
//!   full DOFs (built once per crossing) as `N_iᵀ H N_j` (16 products a
//!   pair), so no step costs modes × axles²;
//! * **unilateral contact** (optional): an axle whose wheel load
//!   `P_i − F_i` would turn negative leaves the road: its tyre spring and
//!   damper are removed from the system and the vehicle carries its share
//!   of weight `P_i` alone, until the wheel comes back down into the road
//!   (spring force compressive again). A step that ends with a wheel in a
//!   state its contact law forbids is undone and taken again with the
//!   state switched, so no recorded wheel load is negative: the law, not
//!   a clamp of the output, keeps it so.

use super::bridge::BridgeModel;
use super::vehicle::{Vehicle, MAX_DOF};
use super::wilson::kernels::{self, Simd};
use super::wilson::{initial_acceleration, modal_diagonal, AxleInput, Coefs};

/// One axle as the solver sees it.
#[derive(Debug, Clone)]
struct AxleRef {
    /// Its vehicle.
    veh: usize,
    /// `A⁻¹ e_iᵀ` of its vehicle's Wilson block.
    ae: [f64; MAX_DOF],
    /// First vehicle DOF of its vehicle in the stacked state.
    off: usize,
    /// DOFs of its vehicle.
    n: usize,
    k: f64,
    c: f64,
    /// Static load P (N, downwards).
    p: f64,
    e: [f64; MAX_DOF],
}

/// One vehicle's constant Wilson blocks.
#[derive(Debug, Clone)]
struct VehBlock {
    off: usize,
    n: usize,
    mass: [[f64; MAX_DOF]; MAX_DOF],
    c_int: [[f64; MAX_DOF]; MAX_DOF],
    /// `(K_int + a0 M + a1 C_int)⁻¹`, constant over the run.
    ainv: [[f64; MAX_DOF]; MAX_DOF],
}

/// The state that a step changes, kept to undo a step.
#[derive(Debug, Clone, Default)]
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    v: Vec<f64>,
    vd: Vec<f64>,
    vdd: Vec<f64>,
    w_axle: Vec<(f64, f64)>,
    active: bool,
}

/// Per-step work vectors, allocated once (a step allocates nothing).
#[derive(Debug, Clone, Default)]
struct Scratch {
    s_eff: Vec<f64>,
    c_eff: Vec<f64>,
    veh_tau: Vec<f64>,
    fc: Vec<f64>,
    fnx: Vec<f64>,
    wv: Vec<f64>,
    gv: Vec<f64>,
    uw: Vec<f64>,
    ub: Vec<f64>,
    g: Vec<f64>,
    delta: Vec<f64>,
}

/// The multi-vehicle solver (see the module documentation).
pub struct FleetSolver<'a> {
    bridge: &'a BridgeModel,
    co: Coefs,
    np: usize,
    d_inv: Vec<f64>,
    cq: Vec<f64>,
    /// `H = Φ D⁻¹ Φᵀ` by full DOF, row-major.
    h: Vec<f64>,
    nfull: usize,
    veh: Vec<VehBlock>,
    ax: Vec<AxleRef>,
    nv: usize,
    st: State,
    saved: State,
    /// Shapes at t + Δt and t + τ, `np` per axle; the element under each.
    u_next: Vec<f64>,
    u_tau: Vec<f64>,
    u_cur: Vec<f64>,
    loc_next: Vec<Option<(usize, [f64; 4])>>,
    loc_tau: Vec<Option<(usize, [f64; 4])>>,
    loc_cur: Vec<Option<(usize, [f64; 4])>>,
    /// Axle inputs at t.
    cur: Vec<AxleInput>,
    /// Whether each wheel touches the road.
    contact: Vec<bool>,
    unilateral: bool,
    // Scratch.
    wq: Vec<f64>,
    base: Vec<f64>,
    db: Vec<f64>,
    small: Vec<f64>,
    rhs: Vec<f64>,
    yv: Vec<f64>,
    sc: Scratch,
    saved_cur: Vec<AxleInput>,
    /// The build of the step to run ([`kernels::detect`], once, at construction).
    simd: Simd,
}

/// Wilson vectors `w = a1 u + 2u̇ + a3 ü` and `g = a0 u + a2 u̇ + 2ü`.
#[inline(always)]
fn wg(co: &Coefs, u: f64, ud: f64, udd: f64) -> (f64, f64) {
    (
        co.a1 * u + 2.0 * ud + co.a3 * udd,
        co.a0 * u + co.a2 * ud + 2.0 * udd,
    )
}

/// Wilson update of one DOF from its value at τ.
#[inline(always)]
fn advance(co: &Coefs, ut: f64, u: &mut f64, ud: &mut f64, udd: &mut f64) {
    let acc = co.a4 * (ut - *u) + co.a5 * *ud + co.a6 * *udd;
    let vel = *ud + co.a7 * (acc + *udd);
    let dis = *u + co.dt * *ud + co.a8 * (acc + 2.0 * *udd);
    *udd = acc;
    *ud = vel;
    *u = dis;
}

#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four partial sums: vectorisable, and deterministic (fixed order).
    let mut s = [0.0; 4];
    for (ca, cb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for l in 0..4 {
            s[l] += ca[l] * cb[l];
        }
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

impl<'a> FleetSolver<'a> {
    /// A solver at rest: bridge undeformed, each vehicle at its `v0` (stacked
    /// in vehicle order) with zero velocity, axles (all vehicles' axles in
    /// order, front first) at `start`, every wheel on the road.
    pub fn new(
        bridge: &'a BridgeModel,
        vehicles: &[&Vehicle],
        dt: f64,
        v0: &[[f64; MAX_DOF]],
        start: &[AxleInput],
        unilateral: bool,
    ) -> Self {
        let co = Coefs::new(dt);
        let np = bridge.stride();
        let (d_inv, cq) = modal_diagonal(bridge, &co);
        let nfull = bridge.full_dofs();
        let mut h = vec![0.0; nfull * nfull];
        let mut scaled = vec![0.0; np];
        for d1 in 0..nfull {
            let r1 = bridge.phi_row(d1);
            for j in 0..np {
                scaled[j] = r1[j] * d_inv[j];
            }
            for d2 in d1..nfull {
                let v = dot(&scaled, bridge.phi_row(d2));
                h[d1 * nfull + d2] = v;
                h[d2 * nfull + d1] = v;
            }
        }
        let mut veh = Vec::new();
        let mut ax = Vec::new();
        let mut st = State::default();
        let mut off = 0;
        let mut a_idx = 0;
        for (vi, v) in vehicles.iter().enumerate() {
            let nvd = v.n_dof;
            let mut a_v = [[0.0; MAX_DOF]; MAX_DOF];
            for i in 0..nvd {
                for j in 0..nvd {
                    a_v[i][j] = v.k_int[i][j] + co.a0 * v.mass[i][j] + co.a1 * v.c_int[i][j];
                }
            }
            let inv = nalgebra::DMatrix::from_fn(nvd, nvd, |i, j| a_v[i][j])
                .try_inverse()
                .expect("K + a0 M + a1 C of a vehicle is positive definite");
            let mut ainv = [[0.0; MAX_DOF]; MAX_DOF];
            for i in 0..nvd {
                for j in 0..nvd {
                    ainv[i][j] = inv[(i, j)];
                }
            }
            veh.push(VehBlock {
                off,
                n: nvd,
                mass: v.mass,
                c_int: v.c_int,
                ainv,
            });
            let na = v.axles.len();
            let vdd0 = initial_acceleration(v, &v0[vi], &start[a_idx..a_idx + na]);
            st.v.extend_from_slice(&v0[vi][..nvd]);
            st.vd.extend(std::iter::repeat_n(0.0, nvd));
            st.vdd.extend_from_slice(&vdd0[..nvd]);
            for a in &v.axles {
                let mut ae = [0.0; MAX_DOF];
                for i in 0..nvd {
                    ae[i] = (0..nvd).map(|j| ainv[i][j] * a.e[j]).sum();
                }
                ax.push(AxleRef {
                    veh: vi,
                    ae,
                    off,
                    n: nvd,
                    k: a.k,
                    c: a.c,
                    p: a.static_load,
                    e: a.e,
                });
            }
            a_idx += na;
            off += nvd;
        }
        let na = ax.len();
        st.q = vec![0.0; np];
        st.qd = vec![0.0; np];
        st.qdd = vec![0.0; np];
        st.w_axle = vec![(0.0, 0.0); na];
        let m = off + na;
        let mut s = FleetSolver {
            bridge,
            co,
            np,
            d_inv,
            cq,
            h,
            nfull,
            veh,
            ax,
            nv: off,
            saved: st.clone(),
            st,
            u_next: vec![0.0; na * np],
            u_tau: vec![0.0; na * np],
            u_cur: vec![0.0; na * np],
            loc_next: vec![None; na],
            loc_tau: vec![None; na],
            loc_cur: vec![None; na],
            cur: start.to_vec(),
            contact: vec![true; na],
            unilateral,
            wq: vec![0.0; np],
            base: vec![0.0; np],
            db: vec![0.0; np],
            small: vec![0.0; na * na],
            rhs: vec![0.0; m],
            yv: vec![0.0; off],
            sc: Scratch {
                s_eff: vec![0.0; na],
                c_eff: vec![0.0; na],
                veh_tau: vec![0.0; na],
                fc: vec![0.0; na],
                fnx: vec![0.0; na],
                wv: vec![0.0; off],
                gv: vec![0.0; off],
                uw: vec![0.0; na],
                ub: vec![0.0; na],
                g: vec![0.0; na * na],
                delta: vec![0.0; na],
            },
            saved_cur: start.to_vec(),
            simd: kernels::detect(),
        };
        for i in 0..na {
            s.loc_cur[i] = Self::fill_shape(bridge, start[i].x, &mut s.u_cur[i * np..(i + 1) * np]);
            s.st.active |= s.loc_cur[i].is_some();
        }
        s
    }

    /// `u = Φᵀ N(x)` into `out`; the element and shape values, `None` off the bridge.
    #[inline(always)]
    fn fill_shape(bridge: &BridgeModel, x: f64, out: &mut [f64]) -> Option<(usize, [f64; 4])> {
        // One look-up gives the element and its shape values; its four Φ
        // rows (DOFs 2e … 2e + 3) are what `shape_rows` would return.
        let Some((e, nv)) = bridge.element_under(x) else {
            out.fill(0.0);
            return None;
        };
        let rows = [0, 1, 2, 3].map(|k| bridge.phi_row(2 * e + k));
        let cols = rows[0].iter().zip(rows[1]).zip(rows[2]).zip(rows[3]);
        for (o, (((r0, r1), r2), r3)) in out.iter_mut().zip(cols) {
            *o = nv[0] * r0 + nv[1] * r1 + nv[2] * r2 + nv[3] * r3;
        }
        Some((e, nv))
    }

    /// Number of axles.
    pub fn axles(&self) -> usize {
        self.ax.len()
    }

    /// Whether each wheel touches the road.
    pub fn contact(&self) -> &[bool] {
        &self.contact
    }

    /// Stacked vehicle displacements, velocities and accelerations.
    pub fn vehicle_state(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.st.v, &self.st.vd, &self.st.vdd)
    }

    /// Bridge deflection (m) and acceleration (m/s²) at `x` (m).
    pub fn bridge_response(&self, x: f64) -> (f64, f64) {
        (
            self.bridge.modal_dot(x, &self.st.q),
            self.bridge.modal_dot(x, &self.st.qdd),
        )
    }

    /// The linear suspension (tyre) force law of axle `i` at the current
    /// time, `k(ρ − w − r) + c(ρ̇ − ẇ − ṙ)` (N), and its spring part.
    fn law(&self, i: usize) -> (f64, f64) {
        let a = &self.ax[i];
        let (wq, wqd) = self.st.w_axle[i];
        let ev: f64 = (0..a.n).map(|k| a.e[k] * self.st.v[a.off + k]).sum();
        let evd: f64 = (0..a.n).map(|k| a.e[k] * self.st.vd[a.off + k]).sum();
        let spring = a.k * (ev - wq - self.cur[i].r);
        (spring + a.c * (evd - wqd - self.cur[i].rdot), spring)
    }

    /// Suspension force F_i of axle `i` (N): the linear law in contact, the
    /// static load P_i (zero wheel load) in flight.
    pub fn suspension_force(&self, i: usize) -> f64 {
        if self.contact[i] {
            self.law(i).0
        } else {
            self.ax[i].p
        }
    }

    /// Advances from t to t + Δt; `next` and `tau` hold every axle at t + Δt
    /// and t + τ. With unilateral contact, returns the axles whose contact
    /// state changed in this step (empty otherwise).
    pub fn step(&mut self, next: &[AxleInput], tau: &[AxleInput]) -> Vec<usize> {
        if !self.unilateral {
            self.step_once(next, tau);
            return Vec::new();
        }
        self.saved.clone_from(&self.st);
        self.saved_cur.copy_from_slice(&self.cur);
        let before = self.contact.clone();
        self.step_once(next, tau);
        let wrong: Vec<usize> = (0..self.ax.len())
            .filter(|&i| !self.consistent(i))
            .collect();
        if !wrong.is_empty() {
            // Undo and take the step again with the switched wheels.
            self.st.clone_from(&self.saved);
            self.cur.copy_from_slice(&self.saved_cur);
            std::mem::swap(&mut self.u_cur, &mut self.u_next);
            std::mem::swap(&mut self.loc_cur, &mut self.loc_next);
            for &i in &wrong {
                self.contact[i] = !self.contact[i];
            }
            self.step_once(next, tau);
            // A wheel that touches and leaves within one step has no state
            // right for the whole step: it takes the state its law gives at
            // the step's end (released if pulled, on the road if pressed),
            // so that no wheel is ever pulled by the road.
            for i in 0..self.ax.len() {
                if !self.consistent(i) {
                    self.contact[i] = !self.contact[i];
                }
            }
        }
        (0..self.ax.len())
            .filter(|&i| self.contact[i] != before[i])
            .collect()
    }

    /// Whether axle `i`'s contact state agrees with its law now: on the
    /// road with a load ≥ 0, or off it and not pressed into it.
    fn consistent(&self, i: usize) -> bool {
        let (f, spring) = self.law(i);
        let p = self.ax[i].p;
        if self.contact[i] {
            p - f >= 0.0
        } else {
            !(p - spring > 0.0 && p - f > 0.0)
        }
    }

    /// One step from the current contact states, by the build picked at
    /// construction: the step's loops are plain f64 arithmetic (no
    /// `mul_add`, and Rust never contracts a multiply and an add into an
    /// FMA nor reorders a sum), so the AVX2 and AVX-512 builds perform the
    /// same IEEE operations in the same order as the baseline one, on wider
    /// registers where the compiler packs them, and give the same bits
    /// (tested below).
    fn step_once(&mut self, next: &[AxleInput], tau: &[AxleInput]) {
        #[cfg(target_arch = "x86_64")]
        match self.simd {
            // SAFETY: AVX-512F, AVX2 and FMA were detected at run time when the solver was built.
            kernels::AVX512 => return unsafe { self.step_once_avx512(next, tau) },
            // SAFETY: AVX2 and FMA were detected at run time when the solver was built.
            kernels::AVX2 => return unsafe { self.step_once_avx2(next, tau) },
            _ => {}
        }
        self.step_once_impl(next, tau)
    }

    /// [`FleetSolver::step_once`] compiled for AVX2 and FMA.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn step_once_avx2(&mut self, next: &[AxleInput], tau: &[AxleInput]) {
        self.step_once_impl(next, tau)
    }

    /// [`FleetSolver::step_once`] compiled for AVX-512F (with AVX2 and FMA).
    ///
    /// # Safety
    /// The CPU must have AVX-512F, AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    unsafe fn step_once_avx512(&mut self, next: &[AxleInput], tau: &[AxleInput]) {
        self.step_once_impl(next, tau)
    }

    /// Forces the build of the step (for the test that compares builds);
    /// one the CPU lacks is replaced by the widest it has.
    #[cfg(test)]
    fn with_simd(mut self, simd: Simd) -> Self {
        self.simd = simd.min(kernels::detect());
        self
    }

    /// The step itself; `inline(always)` so each build above gets its own copy.
    #[inline(always)]
    fn step_once_impl(&mut self, next: &[AxleInput], tau: &[AxleInput]) {
        let co = self.co;
        let np = self.np;
        let na = self.ax.len();
        let nv = self.nv;
        let theta = co.theta;
        let bridge = self.bridge;
        let mut any_on = false;
        for i in 0..na {
            let sl = i * np..(i + 1) * np;
            self.loc_next[i] = Self::fill_shape(bridge, next[i].x, &mut self.u_next[sl.clone()]);
            self.loc_tau[i] = Self::fill_shape(bridge, tau[i].x, &mut self.u_tau[sl]);
            any_on |= self.loc_next[i].is_some() || self.loc_tau[i].is_some();
        }
        let active = self.st.active || any_on;
        self.st.active = active;

        // Loads of the step's contact states at t and t + Δt: on the vehicle
        // (e_iᵀ times it on the right-hand side) and on the bridge.
        let load = |a: &AxleRef, on: bool, inp: &AxleInput| -> (f64, f64) {
            if on {
                let road = a.k * inp.r + a.c * inp.rdot;
                (road, a.p + road)
            } else {
                (-a.p, 0.0)
            }
        };
        let mut sc = std::mem::take(&mut self.sc);
        let Scratch {
            s_eff,
            c_eff,
            veh_tau,
            fc,
            fnx,
            wv,
            gv,
            uw,
            ub,
            g,
            delta,
        } = &mut sc;
        for (i, a) in self.ax.iter().enumerate() {
            let on = self.contact[i];
            let (vc, bc) = load(a, on, &self.cur[i]);
            let (vn, bn) = load(a, on, &next[i]);
            veh_tau[i] = (1.0 - theta) * vc + theta * vn;
            fc[i] = -(1.0 - theta) * bc;
            fnx[i] = -theta * bn;
            (s_eff[i], c_eff[i]) = if on {
                (a.k + co.a1 * a.c, a.c)
            } else {
                (0.0, 0.0)
            };
        }

        // Vehicle Wilson vectors.
        for k in 0..nv {
            (wv[k], gv[k]) = wg(&co, self.st.v[k], self.st.vd[k], self.st.vdd[k]);
        }

        // Bridge pass: base = C_q w_q + g_q + Σ (fc u_cur + fn u_next); u_i·w_q; u_i·D⁻¹ base; G.
        uw.fill(0.0);
        ub.fill(0.0);
        g.fill(0.0);
        if active {
            // The per-mode loops walk zipped slices, so that they have no
            // bounds checks and the compiler packs them.
            let st = &self.st;
            let modes = self.wq[..np]
                .iter_mut()
                .zip(&mut self.base[..np])
                .zip(&self.cq[..np])
                .zip(&st.q[..np])
                .zip(&st.qd[..np])
                .zip(&st.qdd[..np]);
            for (((((wq, b), cq), q), qd), qdd) in modes {
                let (w, gq) = wg(&co, *q, *qd, *qdd);
                *wq = w;
                *b = cq * w + gq;
            }
            for i in 0..na {
                let sl = i * np..(i + 1) * np;
                // The loads read once, before the loops (else the compiler
                // reloads them per mode, as a store to `base` might change them).
                let (f_cur, f_next) = (fc[i], fnx[i]);
                if self.loc_cur[i].is_some() {
                    for (b, u) in self.base.iter_mut().zip(&self.u_cur[sl.clone()]) {
                        *b += f_cur * u;
                    }
                }
                if self.loc_next[i].is_some() {
                    for (b, u) in self.base.iter_mut().zip(&self.u_next[sl]) {
                        *b += f_next * u;
                    }
                }
            }
            let scaled = self.d_inv[..np].iter().zip(&self.base[..np]);
            for (db, (di, b)) in self.db[..np].iter_mut().zip(scaled) {
                *db = di * b;
            }
            for i in 0..na {
                let Some((ei, ni)) = self.loc_tau[i] else {
                    continue;
                };
                let u = &self.u_tau[i * np..(i + 1) * np];
                uw[i] = dot(u, &self.wq);
                ub[i] = dot(u, &self.db);
                for j in 0..=i {
                    let Some((ej, nj)) = self.loc_tau[j] else {
                        continue;
                    };
                    let mut s = 0.0;
                    for (p, &np_) in ni.iter().enumerate() {
                        let row = &self.h[(2 * ei + p) * self.nfull + 2 * ej..];
                        s += np_
                            * (nj[0] * row[0] + nj[1] * row[1] + nj[2] * row[2] + nj[3] * row[3]);
                    }
                    g[i * na + j] = s;
                    g[j * na + i] = s;
                }
            }
        }

        // The coupled system in (v_τ, ρ), vehicle blocks eliminated first:
        // v_b = A_b⁻¹ (r_b − Σ_{i∈b} s_i e_iᵀ ρ_i) leaves one row per axle,
        // (I + (G + E A⁻¹ Eᵀ) S) ρ = −h + E A⁻¹ r, whose matrix is
        // I + (PSD)(diagonal ≥ 0): Gaussian elimination without pivoting
        // never meets a zero pivot. Cost: O(Σ n_b²) + O(axles³).
        let rhs = &mut self.rhs;
        let (rv, rr) = rhs.split_at_mut(nv);
        for b in &self.veh {
            for r in 0..b.n {
                let mut acc = 0.0;
                for k in 0..b.n {
                    acc += b.mass[r][k] * gv[b.off + k] + b.c_int[r][k] * wv[b.off + k];
                }
                rv[b.off + r] = acc;
            }
        }
        for (i, x) in self.ax.iter().enumerate() {
            let ew: f64 = (0..x.n).map(|k| x.e[k] * wv[x.off + k]).sum();
            delta[i] = ew - uw[i];
            for r in 0..x.n {
                rv[x.off + r] += x.e[r] * (veh_tau[i] + c_eff[i] * delta[i]);
            }
        }
        let yv = &mut self.yv;
        for b in &self.veh {
            for r in 0..b.n {
                yv[b.off + r] = (0..b.n).map(|k| b.ainv[r][k] * rv[b.off + k]).sum();
            }
        }
        let a = &mut self.small;
        for j in 0..na {
            let xj = &self.ax[j];
            let mut hj = ub[j];
            for i in 0..na {
                hj -= c_eff[i] * delta[i] * g[j * na + i];
                let xi = &self.ax[i];
                let mut p = g[j * na + i];
                if xi.veh == xj.veh {
                    p += (0..xj.n).map(|k| xj.e[k] * xi.ae[k]).sum::<f64>();
                }
                a[j * na + i] = p * s_eff[i];
            }
            a[j * na + j] += 1.0;
            let ey: f64 = (0..xj.n).map(|k| xj.e[k] * yv[xj.off + k]).sum();
            rr[j] = ey - hj;
        }
        for col in 0..na {
            let inv = 1.0 / a[col * na + col];
            for r in col + 1..na {
                let f = a[r * na + col] * inv;
                if f == 0.0 {
                    continue;
                }
                for c in col + 1..na {
                    a[r * na + c] -= f * a[col * na + c];
                }
                rr[r] -= f * rr[col];
            }
        }
        for r in (0..na).rev() {
            let mut s = rr[r];
            for c in r + 1..na {
                s -= a[r * na + c] * rr[c];
            }
            rr[r] = s / a[r * na + r];
        }
        for (i, x) in self.ax.iter().enumerate() {
            for k in 0..x.n {
                yv[x.off + k] -= s_eff[i] * x.ae[k] * rr[i];
            }
        }
        for k in 0..nv {
            let st = &mut self.st;
            advance(&co, yv[k], &mut st.v[k], &mut st.vd[k], &mut st.vdd[k]);
        }

        if active {
            // q_τ = D⁻¹(base + Σ (s_i ρ_i − c_i δ_i) u_i), then Wilson.
            for i in 0..na {
                if self.loc_tau[i].is_none() {
                    continue;
                }
                let coef = s_eff[i] * rr[i] - c_eff[i] * delta[i];
                for (b, u) in self.base.iter_mut().zip(&self.u_tau[i * np..(i + 1) * np]) {
                    *b += coef * u;
                }
            }
            let st = &mut self.st;
            let states = st.q[..np]
                .iter_mut()
                .zip(&mut st.qd[..np])
                .zip(&mut st.qdd[..np]);
            let scaled = self.d_inv[..np].iter().zip(&self.base[..np]);
            for (((q, qd), qdd), (di, b)) in states.zip(scaled) {
                advance(&co, di * b, q, qd, qdd);
            }
            for i in 0..na {
                st.w_axle[i] = match self.loc_next[i] {
                    Some(_) => {
                        let u = &self.u_next[i * np..(i + 1) * np];
                        (dot(u, &st.q), dot(u, &st.qd))
                    }
                    None => (0.0, 0.0),
                };
            }
        }
        std::mem::swap(&mut self.u_cur, &mut self.u_next);
        std::mem::swap(&mut self.loc_cur, &mut self.loc_next);
        self.cur.copy_from_slice(next);
        self.sc = sc;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::vehicle::{with_wheels, VehicleKind, VehicleSpec};

    /// The three builds of the fleet step (baseline, AVX2, AVX-512) give
    /// the same crossing bit for bit: the paper half-car and a wheeled
    /// 4-DOF half-car 9 m behind it over a damaged 15 m beam (60 modes), on
    /// a rough road, from the approach (bridge at rest) to off the far end,
    /// with linear and with unilateral contact (a road rough enough that
    /// wheels leave it, so steps are undone and taken again). Builds the
    /// CPU lacks are replaced by the widest it has.
    #[test]
    fn every_build_of_the_fleet_step_gives_the_same_bits() {
        let bridge = BridgeModel::damaged_15m();
        let build = |k| {
            VehicleSpec {
                kind: Some(k),
                ..Default::default()
            }
            .build("")
            .unwrap()
        };
        let front = build(VehicleKind::HalfCar);
        let back = with_wheels(build(VehicleKind::HalfCar), 700.0, 1.75e6, 2e3);
        let vehicles = [&front, &back];
        let entry = [-1.0, -10.0];
        let dt = 1e-3;
        for (amplitude, unilateral) in [(2e-3, false), (2.5e-2, true)] {
            let at = |t: f64| -> Vec<AxleInput> {
                let mut out = Vec::new();
                for (v, x0) in vehicles.iter().zip(entry) {
                    for a in &v.axles {
                        let x = x0 + 8.0 * t - a.offset;
                        out.push(AxleInput {
                            x,
                            r: amplitude * (1.7 * x).sin(),
                            rdot: 8.0 * 1.7 * amplitude * (1.7 * x).cos(),
                        });
                    }
                }
                out
            };
            let v0: Vec<[f64; MAX_DOF]> = vec![[0.0; MAX_DOF]; 2];
            let run = |simd: Simd| {
                let mut s = FleetSolver::new(&bridge, &vehicles, dt, &v0, &at(0.0), unilateral)
                    .with_simd(simd);
                let (mut trace, mut switches) = (Vec::new(), 0);
                for k in 1..=4000 {
                    let t = k as f64 * dt;
                    switches += s
                        .step(&at(t), &at(t - dt + crate::physics::wilson::THETA * dt))
                        .len();
                    let (v, vd, vdd) = s.vehicle_state();
                    trace.extend(v.iter().chain(vd).chain(vdd).map(|x| x.to_bits()));
                    trace.extend(s.st.q.iter().chain(&s.st.qdd).map(|x| x.to_bits()));
                }
                (trace, switches)
            };
            let scalar = run(kernels::SCALAR);
            if unilateral {
                assert!(scalar.1 > 0, "no wheel left the road");
            }
            assert_eq!(
                scalar,
                run(kernels::AVX2),
                "AVX2 build, unilateral {unilateral}"
            );
            assert_eq!(
                scalar,
                run(kernels::AVX512),
                "AVX-512 build, unilateral {unilateral}"
            );
        }
    }
}
