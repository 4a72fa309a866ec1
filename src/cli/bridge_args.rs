//! Bridge options shared by `driveby modes` and `driveby simulate`.

use crate::error::{in_range_open, non_negative, Error, Result};
use crate::physics::beam::{BeamSpec, Damage, Preset};

/// Bridge model options.
#[derive(Debug, Clone, clap::Args)]
pub struct BridgeArgs {
    /// Bridge preset: 15, 25, 35 (paper Table 1), lab (MODEL.md §7) or custom.
    #[arg(long, default_value = "15")]
    pub bridge: String,
    /// Span L (m); required for custom, overrides a preset otherwise.
    #[arg(long)]
    pub span: Option<f64>,
    /// Bending stiffness EJ (N m²); required for custom.
    #[arg(long)]
    pub ej: Option<f64>,
    /// Mass per unit length µ (kg/m); required for custom.
    #[arg(long)]
    pub mu: Option<f64>,
    /// Number of finite elements (default 30; 36 for lab).
    #[arg(long)]
    pub elements: Option<usize>,
    /// Damage Type 1: position (m) of the damaged element.
    #[arg(long = "damage-at")]
    pub damage_at: Option<f64>,
    /// Damage Type 1: fraction of EJ lost, in [0, 1).
    #[arg(long)]
    pub severity: Option<f64>,
    /// Rayleigh damping ratio ξ of modes 1–2 (default 0.03; 0.016 for lab).
    #[arg(long = "bridge-damping")]
    pub bridge_damping: Option<f64>,
    /// Mass added at midspan (kg), e.g. 17.8 for lab scenarios C and ABCDE.
    #[arg(long = "midspan-mass")]
    pub midspan_mass: Option<f64>,
}

impl BridgeArgs {
    /// Validated beam specification.
    pub fn to_spec(&self) -> Result<BeamSpec> {
        let preset = Preset::parse(&self.bridge, "--bridge")?;
        let mut spec = if preset == Preset::Custom {
            let need = |name: &str, v: Option<f64>| {
                v.ok_or_else(|| Error::invalid(name, "(missing)", "required with --bridge custom"))
            };
            BeamSpec::custom(
                need("--span", self.span)?,
                need("--ej", self.ej)?,
                need("--mu", self.mu)?,
            )
        } else {
            let mut s = BeamSpec::preset(preset)?;
            if let Some(v) = self.span {
                s.span = v;
            }
            if let Some(v) = self.ej {
                s.ej = v;
            }
            if let Some(v) = self.mu {
                s.mu = v;
            }
            s
        };
        if let Some(n) = self.elements {
            spec.elements = n;
        }
        if let Some(xi) = self.bridge_damping {
            spec.damping = in_range_open("--bridge-damping", xi, 0.0, 1.0)?;
        }
        spec.damage = match (self.damage_at, self.severity) {
            (Some(position), Some(severity)) => Some(Damage { position, severity }),
            (None, None) => None,
            (Some(_), None) => {
                return Err(Error::invalid(
                    "--severity",
                    "(missing)",
                    "required with --damage-at",
                ))
            }
            (None, Some(s)) => {
                return Err(Error::invalid(
                    "--damage-at",
                    "(missing)",
                    format!("required with --severity {s}"),
                ))
            }
        };
        if let Some(m) = self.midspan_mass {
            spec.point_masses
                .push((spec.span / 2.0, non_negative("--midspan-mass", m, "kg")?));
        }
        // Field names in errors are the CLI options.
        spec.validate("--").map_err(|e| match e {
            Error::Invalid {
                name,
                value,
                allowed,
            } => Error::Invalid {
                name: name.replace("--damping", "--bridge-damping"),
                value,
                allowed,
            },
            other => other,
        })?;
        Ok(spec)
    }
}
