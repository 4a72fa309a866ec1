//! Bridge options shared by `driveby modes` and `driveby simulate`.

use crate::error::{in_range_open, non_negative, Error, Result};
use crate::physics::beam::{BeamSpec, Damage, Preset};

/// Bridge model options.
#[derive(Debug, Clone, clap::Args)]
pub struct BridgeArgs {
    /// Bridge preset: 15, 25, 35 (paper Table 1), lab (MODEL.md §7) or custom.
    #[arg(long, default_value = "15")]
    pub bridge: String,
    /// Span L (m); required for custom (unless --spans gives the spans),
    /// overrides a preset otherwise.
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
    /// Continuous bridge: span lengths (m), comma-separated, e.g. 15,15; the
    /// preset's EJ and µ, a rigid pin at every span end, 30 elements per span.
    #[arg(long, value_delimiter = ',', conflicts_with = "span")]
    pub spans: Vec<f64>,
    /// A support X[:V[:R]] (repeatable; replaces the default pins): position
    /// (m or aL/b, on a node), vertical and rotational restraint, each rigid,
    /// free or a stiffness (N/m, N m/rad); default V rigid, R free.
    #[arg(long = "support", value_name = "X[:V[:R]]")]
    pub supports: Vec<String>,
    /// A damage item (repeatable): element:X:S, interval:A:B:S,
    /// support:X:V[:R] or ej:FILE.csv (columns x_m, ej_nm2); see docs/bridges.md.
    #[arg(long = "damage", value_name = "ITEM")]
    pub damages: Vec<String>,
}

impl BridgeArgs {
    /// Validated beam specification.
    pub fn to_spec(&self) -> Result<BeamSpec> {
        let preset = Preset::parse(&self.bridge, "--bridge")?;
        let mut spec = if preset == Preset::Custom {
            let need = |name: &str, v: Option<f64>| {
                v.ok_or_else(|| Error::invalid(name, "(missing)", "required with --bridge custom"))
            };
            // --spans sets the length (with_spans below), in place of --span.
            let span = match self.spans.is_empty() {
                true => need("--span", self.span)?,
                false => self.spans.iter().sum(),
            };
            BeamSpec::custom(span, need("--ej", self.ej)?, need("--mu", self.mu)?)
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
        if !self.spans.is_empty() {
            crate::physics::supports::check_spans(&self.spans, "--spans")?;
            spec = spec.with_spans(&self.spans);
        }
        if let Some(n) = self.elements {
            spec.elements = n;
        }
        if !self.supports.is_empty() {
            let len = spec.span;
            let pos = |t: &str| crate::physics::position::parse_position(t, len, "--support");
            spec.supports = self
                .supports
                .iter()
                .map(|s| crate::physics::supports::Support::parse(s, "--support", &pos))
                .collect::<Result<_>>()?;
        }
        let load = |name: &str| {
            crate::physics::damage::EjProfile::load_for(std::path::Path::new(name), "--damage")
        };
        for d in &self.damages {
            spec.damages
                .extend(crate::physics::damage::DamageItem::parse_list(
                    d, spec.span, "--damage", &load,
                )?);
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
                // The command line's one point mass is --midspan-mass.
                name: name
                    .replace("--damping", "--bridge-damping")
                    .replace("--point-mass", "--midspan-mass"),
                value,
                allowed,
            },
            other => other,
        })?;
        Ok(spec)
    }
}
