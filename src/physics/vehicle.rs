//! Vehicle models (MODEL.md §1 and §7): a moving constant force, a 1-DOF
//! sprung mass, the paper's 2-DOF half-car and the three laboratory vehicles.
//!
//! All share one linear form: vehicle DOFs `v` (≤ [`MAX_DOF`]) with mass,
//! internal stiffness and damping matrices, and axles whose suspension spring
//! `k_i` and dashpot `c_i` connect the point `e_i·v` of the vehicle to the
//! surface under the wheel. Displacements are measured from static
//! equilibrium, upwards positive; the static axle loads `P_i` act downwards on
//! the bridge.

use nalgebra::{DMatrix, SMatrix};

use super::beam::G;
use crate::error::{in_range, non_negative, positive, Error, Result};

/// Largest number of vehicle DOFs.
pub const MAX_DOF: usize = 4;
/// Largest number of axles.
pub const MAX_AXLES: usize = 2;

/// One axle (wheel contact) of a vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axle {
    /// Distance behind the front axle (m).
    pub offset: f64,
    /// Suspension stiffness K_i (N/m).
    pub k: f64,
    /// Suspension damping C_i (N s/m).
    pub c: f64,
    /// Static load P_i on the surface (N, acting downwards).
    pub static_load: f64,
    /// Row mapping vehicle DOFs to the suspension's top point: `e_i·v` (m).
    pub e: [f64; MAX_DOF],
}

impl Axle {
    /// The acceleration (m/s²) of the suspension's top point from the
    /// vehicle's DOF accelerations `vdd` (one per DOF): `e_i·v̈`, the axle
    /// channel (paper Eq. 2).
    pub fn acceleration(&self, vdd: &[f64]) -> f64 {
        vdd.iter().zip(&self.e).map(|(a, e)| e * a).sum()
    }
}

/// A vehicle in the common linear form.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Name for outputs (`halfcar`, `lab-v1`, …).
    pub name: String,
    /// Number of DOFs (0 for a moving force).
    pub n_dof: usize,
    /// Mass matrix (kg, kg m²), top-left `n_dof × n_dof` used.
    pub mass: [[f64; MAX_DOF]; MAX_DOF],
    /// Internal stiffness not passing through the axles (N/m); zero for the paper's vehicles.
    pub k_int: [[f64; MAX_DOF]; MAX_DOF],
    /// Internal damping (N s/m).
    pub c_int: [[f64; MAX_DOF]; MAX_DOF],
    /// The axles, front first.
    pub axles: Vec<Axle>,
}

impl Vehicle {
    /// Total static weight (N).
    pub fn weight(&self) -> f64 {
        self.axles.iter().map(|a| a.static_load).sum()
    }

    /// Distance from the front to the rear axle (m).
    pub fn wheelbase(&self) -> f64 {
        self.axles.iter().map(|a| a.offset).fold(0.0, f64::max)
    }

    /// Full stiffness on rigid ground, `K_int + Σ k_i e_iᵀe_i` (paper's K_v).
    pub fn stiffness_on_ground(&self) -> DMatrix<f64> {
        self.assemble(|v| &v.k_int, |a| a.k)
    }

    /// Full damping on rigid ground, `C_int + Σ c_i e_iᵀe_i` (paper's C_v).
    pub fn damping_on_ground(&self) -> DMatrix<f64> {
        self.assemble(|v| &v.c_int, |a| a.c)
    }

    /// Mass matrix as a dense `n_dof × n_dof` matrix.
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n_dof, self.n_dof, |i, j| self.mass[i][j])
    }

    fn assemble(
        &self,
        internal: impl Fn(&Self) -> &[[f64; MAX_DOF]; MAX_DOF],
        coef: impl Fn(&Axle) -> f64,
    ) -> DMatrix<f64> {
        let n = self.n_dof;
        let int = internal(self);
        DMatrix::from_fn(n, n, |i, j| {
            int[i][j]
                + self
                    .axles
                    .iter()
                    .map(|a| coef(a) * a.e[i] * a.e[j])
                    .sum::<f64>()
        })
    }

    /// Undamped natural frequencies on rigid ground (Hz), ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        if self.n_dof == 0 {
            return Vec::new();
        }
        let m = self.mass_matrix();
        let k = self.stiffness_on_ground();
        // M is diagonal positive for every model here: symmetric scaling M^-1/2 K M^-1/2.
        let s = DMatrix::from_fn(self.n_dof, self.n_dof, |i, j| {
            k[(i, j)] / (m[(i, i)] * m[(j, j)]).sqrt()
        });
        let mut w: Vec<f64> = s
            .symmetric_eigenvalues()
            .iter()
            .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect();
        w.sort_by(f64::total_cmp);
        w
    }
}

/// Named vehicle models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VehicleKind {
    /// A constant force P moving across (no dynamics).
    MovingForce,
    /// One mass on a spring and dashpot (1 DOF).
    SprungMass,
    /// The paper's 2-DOF half-car (bounce and pitch).
    HalfCar,
    /// Laboratory vehicle V1 (MODEL.md §7, Table 2).
    LabV1,
    /// Laboratory vehicle V2.
    LabV2,
    /// Laboratory vehicle V3.
    LabV3,
    /// Quarter-car: sprung mass on a suspension over an unsprung (axle) mass on a tyre (2 DOF).
    QuarterCar,
}

impl VehicleKind {
    /// Parses a vehicle name as on the command line and in study files.
    pub fn parse(name: &str, field: &str) -> Result<Self> {
        Ok(match name {
            "moving-force" => VehicleKind::MovingForce,
            "sprung-mass" => VehicleKind::SprungMass,
            "halfcar" => VehicleKind::HalfCar,
            "lab-v1" => VehicleKind::LabV1,
            "lab-v2" => VehicleKind::LabV2,
            "lab-v3" => VehicleKind::LabV3,
            "quarter-car" => VehicleKind::QuarterCar,
            _ => {
                return Err(Error::invalid(
                    field,
                    name,
                    "must be one of moving-force, sprung-mass, halfcar, lab-v1, lab-v2, lab-v3, quarter-car",
                ))
            }
        })
    }

    /// The name as written in files.
    pub fn name(self) -> &'static str {
        match self {
            VehicleKind::MovingForce => "moving-force",
            VehicleKind::SprungMass => "sprung-mass",
            VehicleKind::HalfCar => "halfcar",
            VehicleKind::LabV1 => "lab-v1",
            VehicleKind::LabV2 => "lab-v2",
            VehicleKind::LabV3 => "lab-v3",
            VehicleKind::QuarterCar => "quarter-car",
        }
    }
}

/// Upper bounds of the vehicle parameters: a hundred times the heaviest road
/// vehicles and stiffest suspensions, so no user value is refused that
/// means something, while 1e300 (which turned every sample NaN) is.
pub mod limits {
    /// Any mass (kg).
    pub const MASS: f64 = 1e6;
    /// Pitch inertia (kg m²).
    pub const INERTIA: f64 = 1e8;
    /// Any stiffness (N/m): the 20 Hz half-car uses 1.42e8.
    pub const STIFFNESS: f64 = 1e10;
    /// Any damping (N s/m).
    pub const DAMPING: f64 = 1e8;
    /// A moving force (N).
    pub const FORCE: f64 = 1e8;
    /// Half-car axle distance to the centre of gravity (m).
    pub const AXLE_DISTANCE: f64 = 20.0;
}

/// Paper half-car defaults (MODEL.md §1).
pub mod paper {
    /// Sprung mass m_s (kg).
    pub const MASS: f64 = 18_000.0;
    /// Pitch inertia I_s (kg m²).
    pub const INERTIA: f64 = 103_840.0;
    /// Suspension stiffness per axle (N/m).
    pub const STIFFNESS: f64 = 1.42e6;
    /// Suspension damping per axle (N s/m).
    pub const DAMPING: f64 = 1.0e4;
    /// Axle distance to the centre of gravity, both axles (m).
    pub const AXLE_DISTANCE: f64 = 2.375;
}

/// Laboratory vehicle data (MODEL.md §7, Table 2): axle masses (kg), stiffness
/// (N/m), damping (N s/m) front/rear, and the tabulated pitch frequency (Hz).
pub struct LabVehicleData {
    /// Masses carried by axle 1 and 2 (kg).
    pub masses: [f64; 2],
    /// Suspension stiffness K1, K2 (N/m).
    pub k: [f64; 2],
    /// Suspension damping C1, C2 (N s/m).
    pub c: [f64; 2],
    /// Table 2 bounce frequency (Hz).
    pub bounce_hz: f64,
    /// Table 2 pitch frequency (Hz), used to fix the pitch inertia.
    pub pitch_hz: f64,
}

/// Axle spacing of the laboratory vehicles (m).
pub const LAB_AXLE_SPACING: f64 = 0.4;

/// Table 2 rows for V1, V2, V3.
pub const LAB_VEHICLES: [LabVehicleData; 3] = [
    LabVehicleData {
        masses: [7.9, 13.445],
        k: [2680.0, 4570.0],
        c: [16.006, 27.762],
        bounce_hz: 2.93,
        pitch_hz: 4.24,
    },
    LabVehicleData {
        masses: [7.9, 13.445],
        k: [4290.0, 7310.0],
        c: [13.991, 35.112],
        bounce_hz: 3.62,
        pitch_hz: 5.35,
    },
    LabVehicleData {
        masses: [8.355, 17.530],
        k: [2700.0, 5940.0],
        c: [18.023, 65.829],
        bounce_hz: 2.91,
        pitch_hz: 3.62,
    },
];

/// User-facing vehicle choice with optional overrides (CLI and study files).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VehicleSpec {
    /// The model; `None` means `halfcar`.
    pub kind: Option<VehicleKind>,
    /// Moving force P (N, downwards), `moving-force` only.
    pub force: Option<f64>,
    /// Mass (kg): the sprung mass of `sprung-mass`/`halfcar`, total mass of a lab vehicle.
    pub mass: Option<f64>,
    /// Pitch inertia I_s (kg m²).
    pub inertia: Option<f64>,
    /// Suspension stiffness of every axle (N/m).
    pub stiffness: Option<f64>,
    /// Suspension damping of every axle (N s/m).
    pub damping: Option<f64>,
    /// Half-car axle distance to the centre of gravity, both axles (m).
    pub axle_distance: Option<f64>,
    /// Unsprung (axle and wheel) mass (kg): the quarter-car's, or each axle's of a half-car/lab vehicle given wheels.
    pub unsprung_mass: Option<f64>,
    /// Tyre stiffness (N/m): quarter-car, or halfcar/lab with an unsprung mass.
    pub tyre_stiffness: Option<f64>,
    /// Tyre damping (N s/m): quarter-car, or halfcar/lab with an unsprung mass.
    pub tyre_damping: Option<f64>,
}

/// Quarter-car defaults: a heavy-vehicle corner with a 1.5 Hz body and an
/// 11 Hz wheel-hop mode.
pub mod quarter {
    /// Sprung mass (kg).
    pub const MASS: f64 = 4500.0;
    /// Unsprung mass (kg).
    pub const UNSPRUNG_MASS: f64 = 500.0;
    /// Suspension stiffness (N/m).
    pub const STIFFNESS: f64 = 5.0e5;
    /// Suspension damping (N s/m).
    pub const DAMPING: f64 = 1.0e4;
    /// Tyre stiffness (N/m).
    pub const TYRE_STIFFNESS: f64 = 2.0e6;
    /// Tyre damping (N s/m).
    pub const TYRE_DAMPING: f64 = 0.0;
}

fn half_car(name: &str, m: f64, inertia: f64, k: [f64; 2], c: [f64; 2], d: [f64; 2]) -> Vehicle {
    let mut mass = [[0.0; MAX_DOF]; MAX_DOF];
    mass[0][0] = m;
    mass[1][1] = inertia;
    let wb = d[0] + d[1];
    let p = [m * G * d[1] / wb, m * G * d[0] / wb];
    let axles = vec![
        Axle {
            offset: 0.0,
            k: k[0],
            c: c[0],
            static_load: p[0],
            e: [1.0, d[0], 0.0, 0.0],
        },
        Axle {
            offset: wb,
            k: k[1],
            c: c[1],
            static_load: p[1],
            e: [1.0, -d[1], 0.0, 0.0],
        },
    ];
    Vehicle {
        name: name.into(),
        n_dof: 2,
        mass,
        k_int: [[0.0; MAX_DOF]; MAX_DOF],
        c_int: [[0.0; MAX_DOF]; MAX_DOF],
        axles,
    }
}

/// A 2-DOF half-car (bounce, pitch) given a wheel under each axle: DOFs
/// (y_s, θ_s, y_w1, y_w2). Each suspension (k_i, c_i) becomes internal,
/// between the body point above axle i and wheel i of mass `m_u` (kg),
/// which stands on a tyre of stiffness `k_t` (N/m) and damping `c_t`
/// (N s/m), the new contact spring. Axle loads grow by m_u g.
pub fn with_wheels(v: Vehicle, m_u: f64, k_t: f64, c_t: f64) -> Vehicle {
    let nb = v.n_dof;
    let mut out = v.clone();
    out.n_dof = nb + v.axles.len();
    for (i, a) in v.axles.iter().enumerate() {
        let w = nb + i;
        out.mass[w][w] = m_u;
        // b = e_body − e_wheel: suspension extension is b·v.
        let mut b = a.e;
        b[w] = -1.0;
        for p in 0..out.n_dof {
            for q in 0..out.n_dof {
                out.k_int[p][q] += a.k * b[p] * b[q];
                out.c_int[p][q] += a.c * b[p] * b[q];
            }
        }
        let mut e = [0.0; MAX_DOF];
        e[w] = 1.0;
        out.axles[i] = Axle {
            offset: a.offset,
            k: k_t,
            c: c_t,
            static_load: a.static_load + m_u * G,
            e,
        };
    }
    out
}

impl Vehicle {
    /// The vehicle carrying another load: body mass × `mass_factor`, pitch
    /// inertia × `inertia_factor` (half-cars), the axles' static loads
    /// following the body's weight in the same shares; wheels, springs and
    /// dampers unchanged. A moving force scales its force. Body DOFs are
    /// the first: bounce (and pitch on a two-axle body), then one wheel per
    /// axle where the vehicle has wheels (a quarter-car, a half-car given
    /// unsprung masses).
    pub fn with_load(&self, mass_factor: f64, inertia_factor: f64) -> Vehicle {
        let mut v = self.clone();
        if self.n_dof == 0 {
            for a in v.axles.iter_mut() {
                a.static_load *= mass_factor;
            }
            return v;
        }
        let na = self.axles.len();
        let wheeled = (self.n_dof == 4 && na == 2) || (self.n_dof == 2 && na == 1);
        let nb = if wheeled { self.n_dof - na } else { self.n_dof };
        for (i, a) in v.axles.iter_mut().enumerate() {
            let wheel = if wheeled {
                self.mass[nb + i][nb + i] * G
            } else {
                0.0
            };
            a.static_load = wheel + (a.static_load - wheel) * mass_factor;
        }
        v.mass[0][0] *= mass_factor;
        if nb == 2 {
            v.mass[1][1] *= inertia_factor;
        }
        v
    }
}

/// Pitch inertia (kg m²) that gives an uncoupled pitch frequency `f` (Hz):
/// I = Σ K_i D_i² / (2πf)².
pub fn inertia_for_pitch(k: [f64; 2], d: [f64; 2], f: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f;
    (k[0] * d[0] * d[0] + k[1] * d[1] * d[1]) / (w * w)
}

/// A laboratory vehicle as a half-car: total mass Σ m_i, centre of gravity
/// placed by the axle masses (D1 = s·m2/m, D2 = s·m1/m), and the pitch
/// inertia chosen so the uncoupled pitch frequency is Table 2's.
pub fn lab_vehicle(index: usize) -> Vehicle {
    let v = &LAB_VEHICLES[index];
    let m = v.masses[0] + v.masses[1];
    let d = [
        LAB_AXLE_SPACING * v.masses[1] / m,
        LAB_AXLE_SPACING * v.masses[0] / m,
    ];
    let inertia = inertia_for_pitch(v.k, d, v.pitch_hz);
    half_car(&format!("lab-v{}", index + 1), m, inertia, v.k, v.c, d)
}

impl VehicleSpec {
    /// Builds and validates the vehicle; `prefix` names fields in errors.
    pub fn build(&self, prefix: &str) -> Result<Vehicle> {
        let kind = self.kind.unwrap_or(VehicleKind::HalfCar);
        // At most `max` (see [`limits`]), and > 0 (or, for dampers, >= 0).
        let bounded = |name: &str, v: Option<f64>, max: f64, unit: &str, zero_ok: bool| {
            v.map(|x| {
                let key = format!("{prefix}{name}");
                if zero_ok {
                    non_negative(&key, x, unit)?;
                } else {
                    positive(&key, x, unit)?;
                }
                in_range(&key, x, 0.0, max, unit)
            })
            .transpose()
        };
        let chk =
            |name: &str, v: Option<f64>, max: f64, unit: &str| bounded(name, v, max, unit, false);
        let chk0 =
            |name: &str, v: Option<f64>, max: f64, unit: &str| bounded(name, v, max, unit, true);
        let force = chk("force", self.force, limits::FORCE, "N")?;
        let mass = chk("mass", self.mass, limits::MASS, "kg")?;
        let inertia = chk("inertia", self.inertia, limits::INERTIA, "kg m^2")?;
        let stiffness = chk("stiffness", self.stiffness, limits::STIFFNESS, "N/m")?;
        let damping = chk0("suspension-damping", self.damping, limits::DAMPING, "N s/m")?;
        let axle_distance = chk(
            "axle-distance",
            self.axle_distance,
            limits::AXLE_DISTANCE,
            "m",
        )?;
        let unsprung = chk("unsprung-mass", self.unsprung_mass, limits::MASS, "kg")?;
        let tyre_k = chk(
            "tyre-stiffness",
            self.tyre_stiffness,
            limits::STIFFNESS,
            "N/m",
        )?;
        let tyre_c = chk0("tyre-damping", self.tyre_damping, limits::DAMPING, "N s/m")?;
        let wheeled = matches!(
            kind,
            VehicleKind::HalfCar | VehicleKind::LabV1 | VehicleKind::LabV2 | VehicleKind::LabV3
        );
        if wheeled {
            // Unsprung masses come with their tyres: both or neither.
            match (unsprung, tyre_k) {
                (Some(_), None) => {
                    return Err(Error::invalid(
                        format!("{prefix}tyre-stiffness"),
                        "(missing)",
                        format!(
                            "required with {prefix}unsprung-mass for vehicle {}",
                            kind.name()
                        ),
                    ))
                }
                (None, Some(k)) => {
                    return Err(Error::invalid(
                        format!("{prefix}unsprung-mass"),
                        "(missing)",
                        format!(
                            "required with {prefix}tyre-stiffness {k} for vehicle {}",
                            kind.name()
                        ),
                    ))
                }
                (None, None) if tyre_c.is_some() => {
                    return Err(Error::invalid(
                        format!("{prefix}tyre-damping"),
                        tyre_c.unwrap_or_default(),
                        format!(
                            "needs {prefix}unsprung-mass and {prefix}tyre-stiffness for vehicle {}",
                            kind.name()
                        ),
                    ))
                }
                _ => {}
            }
        }
        let wheels = |v: Vehicle| match (unsprung, tyre_k) {
            (Some(m), Some(k)) if wheeled => with_wheels(v, m, k, tyre_c.unwrap_or(0.0)),
            _ => v,
        };
        if kind != VehicleKind::QuarterCar && !wheeled {
            for (name, v) in [
                ("unsprung-mass", unsprung),
                ("tyre-stiffness", tyre_k),
                ("tyre-damping", tyre_c),
            ] {
                if let Some(x) = v {
                    return Err(Error::invalid(
                        format!("{prefix}{name}"),
                        x,
                        format!("does not apply to vehicle {}", kind.name()),
                    ));
                }
            }
        }
        let unused = |name: &str, v: Option<f64>| -> Result<()> {
            match v {
                Some(x) => Err(Error::invalid(
                    format!("{prefix}{name}"),
                    x,
                    format!("does not apply to vehicle {}", kind.name()),
                )),
                None => Ok(()),
            }
        };
        Ok(match kind {
            VehicleKind::MovingForce => {
                unused("mass", mass)?;
                unused("inertia", inertia)?;
                unused("stiffness", stiffness)?;
                unused("suspension-damping", damping)?;
                unused("axle-distance", axle_distance)?;
                let p = force.unwrap_or(paper::MASS * G);
                Vehicle {
                    name: kind.name().into(),
                    n_dof: 0,
                    mass: [[0.0; MAX_DOF]; MAX_DOF],
                    k_int: [[0.0; MAX_DOF]; MAX_DOF],
                    c_int: [[0.0; MAX_DOF]; MAX_DOF],
                    axles: vec![Axle {
                        offset: 0.0,
                        k: 0.0,
                        c: 0.0,
                        static_load: p,
                        e: [0.0; MAX_DOF],
                    }],
                }
            }
            VehicleKind::SprungMass => {
                unused("force", force)?;
                unused("inertia", inertia)?;
                unused("axle-distance", axle_distance)?;
                let m = mass.unwrap_or(5750.0);
                let mut mm = [[0.0; MAX_DOF]; MAX_DOF];
                mm[0][0] = m;
                Vehicle {
                    name: kind.name().into(),
                    n_dof: 1,
                    mass: mm,
                    k_int: [[0.0; MAX_DOF]; MAX_DOF],
                    c_int: [[0.0; MAX_DOF]; MAX_DOF],
                    axles: vec![Axle {
                        offset: 0.0,
                        k: stiffness.unwrap_or(1.595e6),
                        c: damping.unwrap_or(0.0),
                        static_load: m * G,
                        e: [1.0, 0.0, 0.0, 0.0],
                    }],
                }
            }
            VehicleKind::HalfCar => {
                unused("force", force)?;
                let k = stiffness.unwrap_or(paper::STIFFNESS);
                let c = damping.unwrap_or(paper::DAMPING);
                let d = axle_distance.unwrap_or(paper::AXLE_DISTANCE);
                wheels(half_car(
                    kind.name(),
                    mass.unwrap_or(paper::MASS),
                    inertia.unwrap_or(paper::INERTIA),
                    [k, k],
                    [c, c],
                    [d, d],
                ))
            }
            VehicleKind::QuarterCar => {
                unused("force", force)?;
                unused("inertia", inertia)?;
                unused("axle-distance", axle_distance)?;
                let (ms, mu) = (
                    mass.unwrap_or(quarter::MASS),
                    unsprung.unwrap_or(quarter::UNSPRUNG_MASS),
                );
                let ks = stiffness.unwrap_or(quarter::STIFFNESS);
                let cs = damping.unwrap_or(quarter::DAMPING);
                let mut mm = [[0.0; MAX_DOF]; MAX_DOF];
                mm[0][0] = ms;
                mm[1][1] = mu;
                let mut k_int = [[0.0; MAX_DOF]; MAX_DOF];
                let mut c_int = [[0.0; MAX_DOF]; MAX_DOF];
                k_int[0][0] = ks;
                k_int[1][1] = ks;
                k_int[0][1] = -ks;
                k_int[1][0] = -ks;
                c_int[0][0] = cs;
                c_int[1][1] = cs;
                c_int[0][1] = -cs;
                c_int[1][0] = -cs;
                Vehicle {
                    name: kind.name().into(),
                    n_dof: 2,
                    mass: mm,
                    k_int,
                    c_int,
                    // The tyre is the contact spring; "axle acceleration" is the unsprung mass's.
                    axles: vec![Axle {
                        offset: 0.0,
                        k: tyre_k.unwrap_or(quarter::TYRE_STIFFNESS),
                        c: tyre_c.unwrap_or(quarter::TYRE_DAMPING),
                        static_load: (ms + mu) * G,
                        e: [0.0, 1.0, 0.0, 0.0],
                    }],
                }
            }
            VehicleKind::LabV1 | VehicleKind::LabV2 | VehicleKind::LabV3 => {
                unused("force", force)?;
                unused("axle-distance", axle_distance)?;
                let idx = match kind {
                    VehicleKind::LabV1 => 0,
                    VehicleKind::LabV2 => 1,
                    _ => 2,
                };
                let mut v = lab_vehicle(idx);
                if let Some(m) = mass {
                    let scale = m / v.mass[0][0];
                    v.mass[0][0] = m;
                    v.mass[1][1] *= scale;
                    for a in &mut v.axles {
                        a.static_load *= scale;
                    }
                }
                if let Some(i) = inertia {
                    v.mass[1][1] = i;
                }
                for a in &mut v.axles {
                    if let Some(k) = stiffness {
                        a.k = k;
                    }
                    if let Some(c) = damping {
                        a.c = c;
                    }
                }
                wheels(v)
            }
        })
    }
}

/// Static state on rigid ground displaced by `r_i` under each axle (m):
/// solves `K_v v = Σ k_i e_iᵀ r_i`, so the suspension starts unstressed.
pub fn static_state_on_road(v: &Vehicle, road: &[f64]) -> [f64; MAX_DOF] {
    let mut out = [0.0; MAX_DOF];
    if v.n_dof == 0 {
        return out;
    }
    let k = v.stiffness_on_ground();
    let mut kk = SMatrix::<f64, MAX_DOF, MAX_DOF>::identity();
    let mut rhs = SMatrix::<f64, MAX_DOF, 1>::zeros();
    for i in 0..v.n_dof {
        for j in 0..v.n_dof {
            kk[(i, j)] = k[(i, j)];
        }
        rhs[i] = v
            .axles
            .iter()
            .zip(road)
            .map(|(a, r)| a.k * a.e[i] * r)
            .sum();
    }
    if let Some(sol) = kk.lu().solve(&rhs) {
        out[..v.n_dof].copy_from_slice(&sol.as_slice()[..v.n_dof]);
    }
    out
}
