//! Road profiles: smooth, or ISO 8608 classes A–H synthesised from a seed
//! (MODEL.md §5). A profile is a sum of cosines
//! `r(x) = Σ_k A_k cos(2π n_k x + φ_k)` on harmonics `n_k = k/L_p` of a
//! periodic length `L_p`, evaluated on a fine grid by one inverse real FFT
//! (with its exact slope), then read by cubic Hermite interpolation.
//! `A_k² / 2` is the integral of `G_d(n)` over the harmonic's band, so the
//! profile's variance equals the closed form `∫ G_d dn` exactly.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use realfft::RealFftPlanner;

use crate::error::{positive, Error, Result};

/// Reference spatial frequency n0 (cycle/m) of ISO 8608.
pub const N0: f64 = 0.1;
/// Waviness exponent w of ISO 8608.
pub const WAVINESS: f64 = 2.0;
/// Default lowest spatial frequency (cycle/m).
pub const DEFAULT_N_MIN: f64 = 0.01;
/// Default highest spatial frequency (cycle/m).
pub const DEFAULT_N_MAX: f64 = 10.0;

/// ISO 8608 roughness class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum RoadClass {
    /// Very good.
    A,
    /// Good.
    B,
    /// Average.
    C,
    /// Poor.
    D,
    /// Very poor.
    E,
    /// F.
    F,
    /// G.
    G,
    /// H.
    H,
}

impl RoadClass {
    /// Geometric-mean G_d(n0) of the class (m³).
    pub fn gd_n0(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }

    /// The class's letter.
    pub fn letter(self) -> char {
        (b'A' + self as u8) as char
    }

    /// Parses `A`…`H` (case-insensitive).
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        const ALL: [RoadClass; 8] = [
            RoadClass::A,
            RoadClass::B,
            RoadClass::C,
            RoadClass::D,
            RoadClass::E,
            RoadClass::F,
            RoadClass::G,
            RoadClass::H,
        ];
        let up = s.trim().to_ascii_uppercase();
        ALL.into_iter()
            .find(|c| up.len() == 1 && up.starts_with(c.letter()))
            .ok_or_else(|| Error::invalid(field, s, "must be smooth or an ISO 8608 class A..H"))
    }
}

/// The road under the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadSpec {
    /// ISO class, or `None` for a smooth road.
    pub class: Option<RoadClass>,
    /// Seed of the random phases.
    pub seed: u64,
    /// Lowest spatial frequency (cycle/m).
    pub n_min: f64,
    /// Highest spatial frequency (cycle/m).
    pub n_max: f64,
}

impl Default for RoadSpec {
    fn default() -> Self {
        RoadSpec {
            class: None,
            seed: 0,
            n_min: DEFAULT_N_MIN,
            n_max: DEFAULT_N_MAX,
        }
    }
}

impl RoadSpec {
    /// Checks the frequency band.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        positive(&format!("{prefix}n-min"), self.n_min, "cycle/m")?;
        positive(&format!("{prefix}n-max"), self.n_max, "cycle/m")?;
        if self.n_max <= self.n_min || self.n_max > 100.0 {
            return Err(Error::invalid(
                format!("{prefix}n-max"),
                self.n_max,
                format!("must be in ({}, 100] cycle/m", self.n_min),
            ));
        }
        Ok(())
    }

    /// Displacement PSD G_d(n) (m³) of the class at spatial frequency n (cycle/m).
    pub fn psd(&self, n: f64) -> f64 {
        self.class
            .map_or(0.0, |c| c.gd_n0() * (n / N0).powf(-WAVINESS))
    }

    /// Closed-form variance ∫ G_d(n) dn over [n_min, n_max] (m²).
    pub fn variance(&self) -> f64 {
        self.class
            .map_or(0.0, |c| band_integral(c.gd_n0(), self.n_min, self.n_max))
    }
}

/// ∫_a^b G0 (n/n0)^-2 dn = G0 n0² (1/a − 1/b) (m²).
fn band_integral(g0: f64, a: f64, b: f64) -> f64 {
    g0 * N0 * N0 * (1.0 / a - 1.0 / b)
}

/// A sampled profile, read with [`RoadProfile::eval`].
#[derive(Debug, Clone)]
pub struct RoadProfile {
    x0: f64,
    dx: f64,
    r: Vec<f64>,
    /// Per grid cell, the cubic Hermite polynomial `c0 + c1 t + c2 t² + c3 t³`, t ∈ [0, 1].
    cells: Vec<[f64; 4]>,
}

impl RoadProfile {
    /// A smooth road: r = 0 everywhere.
    pub fn smooth() -> Self {
        RoadProfile {
            x0: 0.0,
            dx: 1.0,
            r: Vec::new(),
            cells: Vec::new(),
        }
    }

    /// Synthesises the profile for positions `[x_from, x_to]` (m, bridge
    /// entry at 0). Smooth roads cost nothing.
    pub fn generate(spec: &RoadSpec, x_from: f64, x_to: f64) -> Self {
        let Some(class) = spec.class else {
            return Self::smooth();
        };
        let needed = (x_to - x_from).max(1.0);
        // Period: a multiple of 200 m; harmonic spacing 1/L_p ≤ n_min/2.
        let base = (2.0 / spec.n_min).max(200.0);
        let lp = base * (needed / base).ceil();
        // Grid: at least 8 points per shortest wavelength, a power of two.
        let npts = ((8.0 * spec.n_max * lp).ceil() as usize).next_power_of_two();
        let dx = lp / npts as f64;
        let dn = 1.0 / lp;
        let k_min = (spec.n_min / dn).round().max(1.0) as usize;
        let k_max = ((spec.n_max / dn).round() as usize).min(npts / 2 - 1);
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        thread_local! {
            // Plans are cached per size, so a study's crossings plan once per thread.
            static PLANNER: std::cell::RefCell<RealFftPlanner<f64>> = std::cell::RefCell::new(RealFftPlanner::new());
        }
        let c2r = PLANNER.with(|p| p.borrow_mut().plan_fft_inverse(npts));
        let mut spec_r = c2r.make_input_vec();
        let mut spec_d = c2r.make_input_vec();
        let g0 = class.gd_n0();
        for k in k_min..=k_max {
            let n = k as f64 * dn;
            let lo = (n - dn / 2.0).max(spec.n_min);
            let hi = (n + dn / 2.0).min(spec.n_max);
            let amp = (2.0 * band_integral(g0, lo, hi)).sqrt();
            let phase = rng.random::<f64>() * std::f64::consts::TAU;
            // c2r computes Σ X_k e^{+2πikm/N} with Hermitian symmetry: X_k = A/2 e^{iφ}.
            let z = realfft::num_complex::Complex::from_polar(amp / 2.0, phase);
            spec_r[k] = z;
            spec_d[k] = z * realfft::num_complex::Complex::new(0.0, std::f64::consts::TAU * n);
        }
        let mut r = c2r.make_output_vec();
        let mut dr = c2r.make_output_vec();
        c2r.process(&mut spec_r, &mut r)
            .expect("sizes from the plan");
        c2r.process(&mut spec_d, &mut dr)
            .expect("sizes from the plan");
        // Keep only the part that is used (plus one cell either side).
        let used = (((x_to - x_from) / dx).ceil() as usize + 3).min(npts);
        r.truncate(used);
        dr.truncate(used);
        let cells = r
            .windows(2)
            .zip(dr.windows(2))
            .map(|(rw, dw)| {
                let (r0, r1, d0, d1) = (rw[0], rw[1], dw[0] * dx, dw[1] * dx);
                [
                    r0,
                    d0,
                    3.0 * (r1 - r0) - 2.0 * d0 - d1,
                    2.0 * (r0 - r1) + d0 + d1,
                ]
            })
            .collect();
        RoadProfile {
            x0: x_from - dx,
            dx,
            r,
            cells,
        }
    }

    /// Elevation r(x) (m) and slope r'(x) (–) at position x (m).
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        if self.cells.is_empty() {
            return (0.0, 0.0);
        }
        let s = ((x - self.x0) / self.dx).max(0.0);
        let m = (s as usize).min(self.cells.len() - 1);
        let t = (s - m as f64).min(1.0);
        let [c0, c1, c2, c3] = self.cells[m];
        let val = c0 + t * (c1 + t * (c2 + t * c3));
        let der = (c1 + t * (2.0 * c2 + t * 3.0 * c3)) / self.dx;
        (val, der)
    }

    /// The grid samples (m) and their spacing (m), for spectral checks.
    pub fn samples(&self) -> (&[f64], f64) {
        (&self.r, self.dx)
    }
}
