//! The crate's vehicle of a kind with its default parameters, as the
//! tests that drive several kinds build it.

use driveby::physics::vehicle::{Vehicle, VehicleKind, VehicleSpec};

/// `kind` with every parameter at its default.
pub fn vehicle(kind: VehicleKind) -> Vehicle {
    VehicleSpec {
        kind: Some(kind),
        ..Default::default()
    }
    .build("")
    .unwrap()
}
