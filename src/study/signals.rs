//! What the simulate stage delivers and a study reads: the [`Channel`]s a
//! study can transform, the measurement [`Noise`] and the [`SignalPlan`]
//! that joins them. A leaf: the spec builds a plan, the simulate stage
//! follows it, neither imports the other for it.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::study::indicators::Indicator;

/// Signals a study can transform: three measured (the vehicle above each
/// axle, the bridge at midspan) and six derived from the measured axle
/// signals, noise included, with the vehicle's known (nominal) parameters
/// ([`crate::physics::contact_point`], [`crate::physics::apparent_profile`]).
/// Every channel is on the common position grid of the nominal pass
/// (position-synchronous sampling, or sinc resampling for a pass whose
/// speed changes); the three `profile` channels are displacements (m)
/// locked to position, the others accelerations (m/s²).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Channel {
    /// Vehicle acceleration above the front axle.
    Axle1,
    /// Vehicle acceleration above the rear axle.
    Axle2,
    /// Bridge midspan acceleration.
    Midspan,
    /// Contact-point acceleration under the front wheel (reconstructed).
    Contact1,
    /// Contact-point acceleration under the rear wheel (reconstructed).
    Contact2,
    /// Axle residual: rear contact point minus the front one delayed by
    /// wheelbase/speed (the road common to both wheel paths cancels).
    Residual,
    /// Apparent profile under the front wheel (m): road plus deflection.
    Profile1,
    /// Apparent profile under the rear wheel (m).
    Profile2,
    /// Rear minus front apparent profile at the same position (m).
    ProfileResidual,
    /// Front-axle acceleration re-synthesised at the nominal speed from
    /// the apparent profiles (m/s²): locked to position, weighted as the axle.
    Locked1,
    /// The same for the rear axle (m/s²).
    Locked2,
}

impl Channel {
    /// Every channel, in the order of [`Channel::name`]'s table.
    pub const ALL: [Channel; 11] = [
        Channel::Axle1,
        Channel::Axle2,
        Channel::Midspan,
        Channel::Contact1,
        Channel::Contact2,
        Channel::Residual,
        Channel::Profile1,
        Channel::Profile2,
        Channel::ProfileResidual,
        Channel::Locked1,
        Channel::Locked2,
    ];

    /// The `summary.csv` column that estimates the damage location on this
    /// channel, as its `location_estimate` column names it: on the vehicle's
    /// accelerations (`axle1`, `axle2`, and `locked1`, `locked2`, which are
    /// weighted as the axle) the band envelope's maximum lags the damage by
    /// the vehicle's ringing, so the half-maximum onset (`onset_location_m`);
    /// on the channels without the vehicle's dynamics (contact points,
    /// residual, apparent profiles) and at midspan, the envelope's maximum
    /// (`location_m`). docs/studies.md, "The location estimates".
    pub fn location_estimate(self) -> Indicator {
        match self {
            Channel::Axle1 | Channel::Axle2 | Channel::Locked1 | Channel::Locked2 => {
                Indicator::OnsetLocation
            }
            _ => Indicator::Location,
        }
    }

    /// Whether it is a position-locked axle (`locked1`, `locked2`).
    pub fn locked_axle(self) -> bool {
        matches!(self, Channel::Locked1 | Channel::Locked2)
    }

    /// Parses a channel name; `key` names it in errors.
    pub fn parse(s: &str, key: &str) -> Result<Self> {
        Channel::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                Error::invalid(
                    key,
                    s,
                    "must be axle1, axle2, midspan, contact1, contact2, residual, profile1, profile2, profile_residual, locked1 or locked2",
                )
            })
    }

    /// The name as written in files.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Axle1 => "axle1",
            Channel::Axle2 => "axle2",
            Channel::Midspan => "midspan",
            Channel::Contact1 => "contact1",
            Channel::Contact2 => "contact2",
            Channel::Residual => "residual",
            Channel::Profile1 => "profile1",
            Channel::Profile2 => "profile2",
            Channel::ProfileResidual => "profile_residual",
            Channel::Locked1 => "locked1",
            Channel::Locked2 => "locked2",
        }
    }

    /// Whether the channel needs a two-axle vehicle.
    pub fn needs_two_axles(self) -> bool {
        matches!(
            self,
            Channel::Axle2
                | Channel::Contact2
                | Channel::Residual
                | Channel::Profile2
                | Channel::ProfileResidual
                | Channel::Locked2
        )
    }

    /// Whether the channel is reconstructed with the vehicle's dynamics.
    pub fn derived(self) -> bool {
        matches!(
            self,
            Channel::Contact1
                | Channel::Contact2
                | Channel::Residual
                | Channel::Profile1
                | Channel::Profile2
                | Channel::ProfileResidual
                | Channel::Locked1
                | Channel::Locked2
        )
    }

    /// Whether the channel is an apparent profile (a displacement locked to
    /// position, [`crate::physics::apparent_profile`]).
    pub fn is_profile(self) -> bool {
        matches!(
            self,
            Channel::Profile1 | Channel::Profile2 | Channel::ProfileResidual
        )
    }

    /// Distance behind the front axle (m) of the point whose position the
    /// channel's time axis follows: the rear axle for its channels and the
    /// residual (which is in the rear wheel's time), else the front axle.
    pub fn axle_offset(self, wheelbase: f64) -> f64 {
        if self.needs_two_axles() {
            wheelbase
        } else {
            0.0
        }
    }
}

/// Measurement noise added to every measured signal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Noise {
    /// Standard deviation `std(x)·10^(−snr/20)` (dB).
    SnrDb(f64),
    /// Fixed rms (m/s²).
    Rms(f64),
}

/// What the simulate stage delivers: the channels and the noise.
#[derive(Debug, Clone)]
pub struct SignalPlan {
    /// Study channels.
    pub channels: Vec<Channel>,
    /// Noise, if any.
    pub noise: Option<Noise>,
}
