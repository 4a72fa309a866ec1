//! The bridge as the solver sees it: the exact modal basis of the FE beam
//! (all modes, no truncation), modal damping from Rayleigh coefficients of the
//! *healthy* beam, and fast evaluation of mode shapes under a moving axle.
//! Depends only on the [`BeamSpec`], so it is built once and shared (`Arc`)
//! across every crossing of a study.

use nalgebra::DMatrix;

use super::beam::{self, AssembledBeam, BeamSpec};
use crate::error::Result;

/// Whether the beam's stiffness matrix (healthy and damaged) is linear in
/// its EJ, so that a uniform EJ factor scales K: false with spring
/// supports, or a damage that sets absolute stiffness values.
pub fn stiffness_linear_in_ej(spec: &BeamSpec) -> bool {
    let mut doubled = spec.clone();
    doubled.ej *= 2.0;
    [false, true].into_iter().all(|damaged| {
        let a = beam::assemble(&doubled, damaged);
        let b = beam::assemble(spec, damaged);
        a.k.iter()
            .zip(b.k.iter())
            .all(|(a, b)| (a - 2.0 * b).abs() <= 1e-12 * a.abs())
    })
}

/// The error of a temperature on a beam whose K is not linear in EJ.
pub fn not_linear() -> crate::error::Error {
    crate::error::Error::invalid(
        "montecarlo.variability.temperature",
        "a beam with spring supports or absolute stiffness values",
        "a temperature (a uniform EJ factor) needs a beam whose stiffness is linear in EJ: no spring supports",
    )
}

/// Modal form of a bridge. With M-orthonormal modes Φ, `Φᵀ M Φ = I`,
/// `Φᵀ K Φ = Ω²` and `Φᵀ (αM + βK) Φ = αI + βΩ²`, so the beam is diagonal.
#[derive(Debug, Clone)]
pub struct BridgeModel {
    /// The specification it was built from.
    pub spec: BeamSpec,
    /// Circular natural frequencies ω_j (rad/s), ascending.
    pub omega: Vec<f64>,
    /// Modal damping coefficients 2ξ_jω_j = α + βω_j² (1/s).
    pub modal_damping: Vec<f64>,
    /// Rayleigh α (1/s) and β (s), from the healthy beam's first two modes.
    pub rayleigh: (f64, f64),
    /// Mode shapes by full DOF, row-major `[full_dof][stride]`; support rows
    /// and the padding beyond `n_modes` are zero.
    phi_rows: Vec<f64>,
    /// Number of modes (= free DOFs).
    n_modes: usize,
    /// Row stride: `n_modes` rounded up to a multiple of 4 for SIMD.
    stride: usize,
    /// The assembled (damaged) matrices, kept for the dense reference solver.
    pub assembled: AssembledBeam,
}

impl BridgeModel {
    /// Builds the modal model of a beam known to be valid (tests, presets);
    /// user input goes through [`BridgeModel::try_new`].
    ///
    /// # Panics
    /// When [`BridgeModel::try_new`] fails.
    pub fn new(spec: &BeamSpec) -> Self {
        Self::try_new(spec).expect("a valid beam specification")
    }

    /// Builds the modal model. Rayleigh α, β come from the healthy beam so
    /// that Type 1 damage changes stiffness alone: `C = αM + βK_damaged`.
    /// Numeric failures (a mass matrix that is not positive definite)
    /// become errors naming the bridge.
    pub fn try_new(spec: &BeamSpec) -> Result<Self> {
        let healthy = beam::assemble(spec, false);
        let (w_healthy, _) = beam::modes(&healthy)?;
        let rayleigh = beam::rayleigh(spec.damping, w_healthy[0], w_healthy[1]);
        let assembled = if spec.is_damaged() {
            beam::assemble(spec, true)
        } else {
            healthy
        };
        let (omega, phi) = beam::modes(&assembled)?;
        let n_modes = omega.len();
        let modal_damping = omega
            .iter()
            .map(|w| rayleigh.0 + rayleigh.1 * w * w)
            .collect();
        let nfull = assembled.free_index.len();
        let stride = n_modes.div_ceil(4) * 4;
        let mut phi_rows = vec![0.0; nfull * stride];
        for (d, fi) in assembled.free_index.iter().enumerate() {
            if let Some(f) = fi {
                for j in 0..n_modes {
                    phi_rows[d * stride + j] = phi[(*f, j)];
                }
            }
        }
        Ok(BridgeModel {
            spec: spec.clone(),
            omega,
            modal_damping,
            rayleigh,
            phi_rows,
            n_modes,
            stride,
            assembled,
        })
    }

    /// The same bridge with every bending stiffness scaled by `factor`
    /// (EJ → factor·EJ, e.g. a temperature: [`crate::study::variability`]),
    /// without an eigen-solve: K is linear in EJ while M is not touched, so
    /// the M-orthonormal mode shapes stay and every ω_j scales by √factor;
    /// the Rayleigh α, β are recomputed from the scaled healthy modes as a
    /// fresh model would (α → √f·α, β → β/√f, so 2ξ_jω_j → √f·2ξ_jω_j).
    /// Refused where K is not linear in EJ (spring supports, or damage that
    /// adds them): those need a fresh model.
    pub fn with_stiffness_factor(&self, factor: f64) -> Result<Self> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(crate::error::Error::invalid(
                "stiffness factor",
                factor,
                "must be finite and > 0",
            ));
        }
        if factor == 1.0 {
            return Ok(self.clone());
        }
        if !stiffness_linear_in_ej(&self.spec) {
            return Err(not_linear());
        }
        let r = factor.sqrt();
        let mut out = self.clone();
        out.spec.ej *= factor;
        out.omega.iter_mut().for_each(|w| *w *= r);
        out.rayleigh = (self.rayleigh.0 * r, self.rayleigh.1 / r);
        out.modal_damping = out
            .omega
            .iter()
            .map(|w| out.rayleigh.0 + out.rayleigh.1 * w * w)
            .collect();
        out.assembled.k *= factor;
        Ok(out)
    }

    /// Number of modes (free DOFs).
    pub fn n_modes(&self) -> usize {
        self.n_modes
    }

    /// Length of padded modal vectors (multiple of 4, ≥ [`Self::n_modes`]); entries past `n_modes` are zero.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Shape-function values at `x` and the four Φ rows (each [`Self::stride`]
    /// long, concatenated) of the element under it; `None` off the bridge.
    #[inline(always)]
    pub fn shape_rows(&self, x: f64) -> Option<([f64; 4], &[f64])> {
        if !(0.0..=self.spec.span).contains(&x) {
            return None;
        }
        let (e, nv) = self.locate(x);
        let s = self.stride;
        Some((nv, &self.phi_rows[2 * e * s..(2 * e + 4) * s]))
    }

    /// Element index and shape-function values under `x` (m); `None` off the bridge.
    #[inline]
    pub fn element_under(&self, x: f64) -> Option<(usize, [f64; 4])> {
        (0.0..=self.spec.span).contains(&x).then(|| self.locate(x))
    }

    /// The mode-shape row of full DOF `d` ([`Self::stride`] long; zero on a restrained DOF).
    pub fn phi_row(&self, d: usize) -> &[f64] {
        &self.phi_rows[d * self.stride..(d + 1) * self.stride]
    }

    /// Number of full DOFs (2 per node).
    pub fn full_dofs(&self) -> usize {
        self.assembled.free_index.len()
    }

    /// Span (m).
    pub fn span(&self) -> f64 {
        self.spec.span
    }

    /// Element index and shape-function values for a point at `x` (m) on the span.
    #[inline]
    pub fn locate(&self, x: f64) -> (usize, [f64; 4]) {
        let l = self.spec.element_length();
        let ne = self.spec.elements;
        let e = ((x / l) as usize).min(ne - 1);
        let xi = (x - e as f64 * l) / l;
        (e, beam::shape_functions(xi, l))
    }

    /// `N(x)ᵀ Φ y` for a modal vector `y` (length ≥ n_modes): the physical
    /// deflection (or acceleration) at `x` (m) of modal coordinates `y`; 0 off the bridge.
    #[inline]
    pub fn modal_dot(&self, x: f64, y: &[f64]) -> f64 {
        let n = self.n_modes;
        let s = self.stride;
        match self.shape_rows(x) {
            None => 0.0,
            Some((nv, rows)) => (0..4)
                .map(|k| {
                    nv[k]
                        * rows[k * s..k * s + n]
                            .iter()
                            .zip(y)
                            .map(|(a, b)| a * b)
                            .sum::<f64>()
                })
                .sum(),
        }
    }

    /// [`BridgeModel::modal_dot`] of two modal vectors at once (deflection and
    /// acceleration at one point), bit for bit: the eight row sums run in one
    /// loop, each in `modal_dot`'s order, so they overlap instead of waiting
    /// on each other's additions.
    #[inline]
    pub fn modal_dot_pair(&self, x: f64, y: &[f64], z: &[f64]) -> (f64, f64) {
        let n = self.n_modes;
        let s = self.stride;
        match self.shape_rows(x) {
            None => (0.0, 0.0),
            Some((nv, rows)) => {
                let (y, z) = (&y[..n], &z[..n]);
                let r: [&[f64]; 4] = std::array::from_fn(|k| &rows[k * s..k * s + n]);
                // `Sum` for f64 starts from −0.0; so do these.
                let (mut sy, mut sz) = ([-0.0f64; 4], [-0.0f64; 4]);
                for j in 0..n {
                    for k in 0..4 {
                        sy[k] += r[k][j] * y[j];
                        sz[k] += r[k][j] * z[j];
                    }
                }
                let (mut a, mut b) = (-0.0f64, -0.0f64);
                for k in 0..4 {
                    a += nv[k] * sy[k];
                    b += nv[k] * sz[k];
                }
                (a, b)
            }
        }
    }

    /// Full-DOF location vector N(x) on the free DOFs (dense), for the reference solver.
    pub fn location_vector(&self, x: f64) -> Vec<f64> {
        let nfree = self.n_modes;
        let mut v = vec![0.0; nfree];
        if (0.0..=self.spec.span).contains(&x) {
            let (e, nv) = self.locate(x);
            for (k, &nk) in nv.iter().enumerate() {
                if let Some(f) = self.assembled.free_index[2 * e + k] {
                    v[f] = nk;
                }
            }
        }
        v
    }

    /// Rayleigh damping matrix C = αM + βK on the free DOFs (N s/m).
    pub fn damping_matrix(&self) -> DMatrix<f64> {
        &self.assembled.m * self.rayleigh.0 + &self.assembled.k * self.rayleigh.1
    }

    /// Natural frequencies (Hz), ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega
            .iter()
            .map(|w| w / (2.0 * std::f64::consts::PI))
            .collect()
    }

    /// The 15 m preset with 30 % stiffness loss at 7.6 m (60 modes: a
    /// four-wide tail after seven eight-wide blocks), the beam the solvers'
    /// build-against-build tests step over.
    #[cfg(test)]
    pub(crate) fn damaged_15m() -> Self {
        let mut spec = BeamSpec::preset(beam::Preset::Span15).unwrap();
        spec.damage = Some(beam::Damage {
            position: 7.6,
            severity: 0.3,
        });
        BridgeModel::new(&spec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::beam::Preset;

    /// `modal_dot_pair` is two `modal_dot`s bit for bit, at nodes, inside
    /// elements, at both ends and off the bridge, on vectors of mixed signs
    /// and magnitudes and on all-(−0.0) ones (the sign of an empty-looking sum).
    #[test]
    fn modal_dot_pair_is_two_modal_dots_bit_for_bit() {
        let b = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
        let n = b.n_modes();
        let y: Vec<f64> = (0..n)
            .map(|j| ((j * 7 + 3) as f64).sin() * 10f64.powi(j as i32 % 5 - 2))
            .collect();
        let z: Vec<f64> = (0..n).map(|j| ((j * 5 + 1) as f64).cos() * 1e3).collect();
        let neg0 = vec![-0.0; n];
        for i in -3..=153 {
            let x = i as f64 * 0.1 + if i % 3 == 0 { 0.0 } else { 0.0371 };
            for (p, q) in [(&y, &z), (&neg0, &y), (&z, &neg0)] {
                let (a, c) = b.modal_dot_pair(x, p, q);
                assert_eq!(a.to_bits(), b.modal_dot(x, p).to_bits(), "x = {x}");
                assert_eq!(c.to_bits(), b.modal_dot(x, q).to_bits(), "x = {x}");
            }
        }
    }
}
