//! Beam supports: at any node, a vertical and a rotational restraint, each
//! free, an elastic spring or rigid (VBI-2D's boundary conditions). A
//! bridge given as several spans gets a rigid pin at each span end.
//!
//! Text form (CLI `--support`, study key `supports`, damage `support:`):
//! `X[:V[:R]]` with X the position (m, or `"aL/b"`), V the vertical and R
//! the rotational restraint, each `rigid`, `free` or a stiffness (N/m,
//! N m/rad). Omitted: V rigid, R free (a pin).

use crate::error::{Error, Result};

/// Largest spring stiffness of a support (N/m or N m/rad): 1e5 times the
/// stiffest preset's 48EJ/L³ (2.6e8 N/m), where a spring is rigid to 1e-5.
pub const MAX_SPRING: f64 = 1e15;
/// Smallest spring stiffness (N/m or N m/rad): below it the rigid-body
/// modes of a beam on springs fall under 1e-4 Hz and the eigen-solve
/// cannot tell them from zero.
pub const MIN_SPRING: f64 = 1e-3;
/// Most supports on one bridge.
pub const MAX_SUPPORTS: usize = 64;
/// Most spans of a bridge given as spans.
pub const MAX_SPANS: usize = 16;

/// How a support restrains one DOF of its node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Restraint {
    /// Not restrained.
    Free,
    /// An elastic spring (N/m vertical, N m/rad rotational).
    Spring(f64),
    /// Fully restrained: the DOF is removed.
    Rigid,
}

impl Restraint {
    /// Parses `rigid`, `free` or a stiffness; `field` names it in errors.
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        match s.trim() {
            "rigid" => Ok(Restraint::Rigid),
            "free" => Ok(Restraint::Free),
            t => {
                let k: f64 = t.parse().map_err(|_| {
                    Error::invalid(
                        field,
                        t,
                        "must be rigid, free or a stiffness (N/m or N m/rad)",
                    )
                })?;
                Restraint::spring(k, field)
            }
        }
    }

    /// A spring of stiffness `k`, checked against [`MIN_SPRING`]..[`MAX_SPRING`].
    pub fn spring(k: f64, field: &str) -> Result<Self> {
        crate::error::in_range(field, k, MIN_SPRING, MAX_SPRING, "(N/m or N m/rad)")?;
        Ok(Restraint::Spring(k))
    }

    /// Whether the DOF is restrained at all.
    pub fn restrains(self) -> bool {
        self != Restraint::Free
    }

    fn text(self) -> String {
        match self {
            Restraint::Free => "free".into(),
            Restraint::Rigid => "rigid".into(),
            Restraint::Spring(k) => format!("{k:e}"),
        }
    }
}

/// One support at a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Support {
    /// Position (m from the left end); must fall on a node.
    pub position: f64,
    /// Restraint of the deflection DOF.
    pub vertical: Restraint,
    /// Restraint of the rotation DOF.
    pub rotational: Restraint,
}

impl Support {
    /// A rigid pin: deflection restrained, rotation free.
    pub fn pin(position: f64) -> Self {
        Support {
            position,
            vertical: Restraint::Rigid,
            rotational: Restraint::Free,
        }
    }

    /// Parses `X[:V[:R]]`; `position` turns the X text into metres.
    pub fn parse(s: &str, field: &str, position: &dyn Fn(&str) -> Result<f64>) -> Result<Self> {
        let parts: Vec<&str> = s.split(':').collect();
        if parts.is_empty() || parts.len() > 3 || parts[0].trim().is_empty() {
            return Err(Error::invalid(
                field,
                s,
                "must be X[:V[:R]]: position (m), vertical and rotational restraint (rigid, free or a stiffness)",
            ));
        }
        Ok(Support {
            position: position(parts[0])?,
            vertical: match parts.get(1) {
                Some(v) => Restraint::parse(v, &format!("{field} vertical"))?,
                None => Restraint::Rigid,
            },
            rotational: match parts.get(2) {
                Some(r) => Restraint::parse(r, &format!("{field} rotational"))?,
                None => Restraint::Free,
            },
        })
    }

    /// The text form, as [`Support::parse`] reads it.
    pub fn text(&self) -> String {
        format!(
            "{}:{}:{}",
            self.position,
            self.vertical.text(),
            self.rotational.text()
        )
    }
}

/// Checks a list of span lengths (m): 1 to [`MAX_SPANS`], each within the
/// beam's span range.
pub fn check_spans(spans: &[f64], field: &str) -> Result<()> {
    if spans.is_empty() || spans.len() > MAX_SPANS {
        return Err(Error::invalid(
            field,
            spans.len(),
            format!("must list 1 to {MAX_SPANS} spans"),
        ));
    }
    let (lo, hi) = super::limits::SPAN_RANGE;
    for &s in spans {
        crate::error::in_range(field, s, lo, hi, "m")?;
    }
    // The spans' total is the beam's length, held to the same range: named
    // here, as the spans the user gave, not as a length they never gave.
    let total: f64 = spans.iter().sum();
    if total > hi {
        return Err(Error::invalid(
            field,
            spans
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(","),
            format!("the total length {total} m must be in [{lo}, {hi}] m"),
        ));
    }
    Ok(())
}

/// Rigid pins at the ends of consecutive spans (m): the supports of a
/// continuous bridge, and its total length (m).
pub fn pins_for_spans(spans: &[f64]) -> (Vec<Support>, f64) {
    let mut x = 0.0;
    let mut out = vec![Support::pin(0.0)];
    for s in spans {
        x += s;
        out.push(Support::pin(x));
    }
    (out, x)
}

/// Checks supports on a beam of `length` m with nodes every `l` m: each
/// on a distinct node, and together holding the beam (two vertical
/// restraints, or one vertical and one rotational). Returns the node of each.
pub fn check(supports: &[Support], length: f64, l: f64, field: &str) -> Result<Vec<usize>> {
    if supports.len() > MAX_SUPPORTS {
        return Err(Error::invalid(
            field,
            supports.len(),
            format!("at most {MAX_SUPPORTS} supports"),
        ));
    }
    let mut nodes = Vec::with_capacity(supports.len());
    for s in supports {
        let x = s.position;
        if !(x.is_finite() && (0.0..=length).contains(&x)) {
            return Err(Error::invalid(
                format!("{field} position"),
                x,
                format!("must lie on the bridge, in [0, {length}] m"),
            ));
        }
        let r = x / l;
        let node = r.round();
        if (r - node).abs() > 1e-6 {
            return Err(Error::invalid(
                format!("{field} position"),
                x,
                format!(
                    "must fall on a node: the {} elements are {l} m long (change the elements or the position)",
                    (length / l).round()
                ),
            ));
        }
        let node = node as usize;
        if nodes.contains(&node) {
            return Err(Error::invalid(
                format!("{field} position"),
                x,
                "has two supports at one node",
            ));
        }
        nodes.push(node);
    }
    let vertical = supports.iter().filter(|s| s.vertical.restrains()).count();
    let rotational = supports.iter().filter(|s| s.rotational.restrains()).count();
    if !(vertical >= 2 || (vertical == 1 && rotational >= 1)) {
        return Err(Error::invalid(
            field,
            supports
                .iter()
                .map(Support::text)
                .collect::<Vec<_>>()
                .join(";"),
            "must hold the beam: two vertical restraints, or one vertical and one rotational",
        ));
    }
    Ok(nodes)
}
