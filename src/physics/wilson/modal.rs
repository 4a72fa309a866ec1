//! The fast coupled solver, [`ModalSolver`] (see the parent module): the
//! bridge in its exact modal basis, each step's coupled system reduced by a
//! Woodbury-style elimination to a dense `(vehicle DOFs + axles)²` system
//! plus the per-mode passes of [`super::kernels`]. It is the one-lane form
//! of [`super::lanes::LaneSolver`], which holds the state and the step, so
//! a crossing alone and a crossing in a lane of W run the same code.

use super::lanes::LaneSolver;
use super::{AxleInput, CoupledSolver, Observation, StepInput};
use crate::physics::bridge::BridgeModel;
use crate::physics::vehicle::{Vehicle, MAX_AXLES, MAX_DOF};

/// The fast modal solver (see the module documentation).
pub struct ModalSolver<'a> {
    lane: LaneSolver<'a, 1>,
}

impl<'a> ModalSolver<'a> {
    /// A solver at rest: the bridge undeformed, the vehicle at `v0` with zero
    /// velocity, axles as given at the initial time.
    ///
    /// # Panics
    /// If the vehicle has no axle or more than [`MAX_AXLES`] (every
    /// vehicle the crate builds has one or two).
    pub fn new(
        bridge: &'a BridgeModel,
        veh: &'a Vehicle,
        dt: f64,
        v0: [f64; MAX_DOF],
        start: &[AxleInput; MAX_AXLES],
    ) -> Self {
        let lane = LaneSolver::new([bridge], [veh], [dt], [v0], &[*start])
            .expect("a vehicle with one or two axles");
        ModalSolver { lane }
    }

    /// Forces the build of the step (for the tests that compare builds);
    /// one the CPU lacks is replaced by the widest it has.
    #[cfg(test)]
    fn with_simd(self, simd: super::kernels::Simd) -> Self {
        ModalSolver {
            lane: self.lane.with_simd(simd),
        }
    }
}

impl CoupledSolver for ModalSolver<'_> {
    fn step(&mut self, input: &StepInput) {
        self.lane.step(std::array::from_ref(input))
    }

    fn observe(&self) -> Observation {
        self.lane.observe(0)
    }

    fn bridge_response(&self, x: f64) -> (f64, f64) {
        self.lane.bridge_response(0, x)
    }
}

#[cfg(test)]
mod tests {
    use super::super::kernels::{self, Simd};
    use super::*;

    /// The three builds of the step (scalar, AVX2, AVX-512) give the same
    /// crossing bit for bit: a lab half-car over a damaged 15 m beam whose
    /// 30 elements give 60 modes (a four-wide tail after seven eight-wide
    /// blocks), on a rough road, from the approach (bridge at rest) to off
    /// the far end. Builds the CPU lacks are replaced by the widest it has.
    #[test]
    fn every_build_of_the_step_gives_the_same_bits() {
        use crate::physics::vehicle::lab_vehicle;
        let bridge = BridgeModel::damaged_15m();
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
