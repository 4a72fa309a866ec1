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
//!
//! Layout: this file holds the public API (θ, the step constants
//! [`Coefs`], the per-step inputs and outputs, the [`CoupledSolver`]
//! trait and the start-up helpers every solver shares, [`super::fleet`]'s
//! included); `modal` the fast solver, [`ModalSolver`]; `kernels` the
//! per-mode passes of its step, each in a scalar form, an AVX2+FMA twin
//! and an AVX-512 twin (`kernels/avx512.rs`), tested bit-identical to it,
//! the widest the CPU has picked at run time; `lanes` the step itself,
//! written once for W crossings advanced together ([`LaneSolver`], with
//! `lane`'s elementwise `Lane` values), of which [`ModalSolver`] is
//! the one-lane form; `dense` the reference solver.

use super::bridge::BridgeModel;
use super::vehicle::{Vehicle, MAX_AXLES, MAX_DOF};

mod dense;
pub(crate) mod kernels;
mod lane;
mod lanes;
mod modal;

pub use dense::DenseSolver;
pub use lanes::{lane_width, LaneSolver};
pub use modal::ModalSolver;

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
