//! The vehicle parameter options shared by `driveby simulate` and
//! `driveby compare` (each command names the model with its own `--vehicle`).

use crate::physics::vehicle::{VehicleKind, VehicleSpec};

/// Overrides of a vehicle model's parameters (defaults: the model's).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct VehicleArgs {
    /// Moving force P (N), moving-force only.
    #[arg(long)]
    pub force: Option<f64>,
    /// Mass (kg): sprung mass, or a lab vehicle's total mass.
    #[arg(long)]
    pub mass: Option<f64>,
    /// Pitch inertia (kg m²).
    #[arg(long)]
    pub inertia: Option<f64>,
    /// Suspension stiffness of every axle (N/m); 1.42e8 gives the paper's 20 Hz half-car.
    #[arg(long)]
    pub stiffness: Option<f64>,
    /// Suspension damping of every axle (N s/m).
    #[arg(long = "suspension-damping")]
    pub suspension_damping: Option<f64>,
    /// Half-car axle distance to the centre of gravity, both axles (m).
    #[arg(long = "axle-distance")]
    pub axle_distance: Option<f64>,
    /// Unsprung (wheel) mass (kg): quarter-car; per axle for halfcar/lab (with a tyre).
    #[arg(long = "unsprung-mass")]
    pub unsprung_mass: Option<f64>,
    /// Tyre stiffness (N/m): quarter-car, or halfcar/lab with an unsprung mass.
    #[arg(long = "tyre-stiffness")]
    pub tyre_stiffness: Option<f64>,
    /// Tyre damping (N s/m): quarter-car, or halfcar/lab with an unsprung mass.
    #[arg(long = "tyre-damping")]
    pub tyre_damping: Option<f64>,
}

impl VehicleArgs {
    /// The vehicle of model `kind` with these overrides (validated by
    /// [`VehicleSpec::build`]).
    pub fn spec(&self, kind: VehicleKind) -> VehicleSpec {
        VehicleSpec {
            kind: Some(kind),
            force: self.force,
            mass: self.mass,
            inertia: self.inertia,
            stiffness: self.stiffness,
            damping: self.suspension_damping,
            axle_distance: self.axle_distance,
            unsprung_mass: self.unsprung_mass,
            tyre_stiffness: self.tyre_stiffness,
            tyre_damping: self.tyre_damping,
        }
    }

    /// Whether any override is given.
    pub fn any(&self) -> bool {
        let v = self.spec(VehicleKind::HalfCar);
        v != VehicleSpec {
            kind: Some(VehicleKind::HalfCar),
            ..Default::default()
        }
    }
}
