//! Damage anywhere (VBI-2D's damage cases): a list of stiffness losses at
//! one element, over a length with its ends anywhere, a change of a
//! support's restraints, or a tabulated EJ(x); and the element stiffness
//! matrices of the beam that carries them.
//!
//! Text form (CLI `--damage`, repeatable; study key `damage`, items
//! separated by `;`), positions in m or as `"aL/b"`:
//!
//! * `element:X:S` — the element at X (the one containing X, or starting
//!   there at a node) loses the fraction S of its EJ;
//! * `interval:A:B:S` — EJ × (1 − S) on A ≤ x ≤ B, ends anywhere;
//! * `support:X:V[:R]` — the support at X gets vertical restraint V (and
//!   rotational R; omitted: unchanged), each `rigid`, `free` or a stiffness;
//! * `ej:FILE.csv` — EJ(x) (N m²) tabulated in columns `x_m, ej_nm2`,
//!   linear between rows; a repeated x is a jump. It replaces the uniform
//!   EJ and must cover the bridge.
//!
//! Losses multiply: EJ(x) = EJ_0(x) · Π (1 − S_k) over the items covering
//! x, where EJ_0 is the table if given, else the uniform EJ. An element
//! the items cover only in part, or under a table, is integrated exactly:
//! `k_e = ∫ EJ(x) B(x)ᵀ B(x) dx` with `B = N''` (linear in x), by
//! three-point Gauss–Legendre on each piece between breakpoints (exact for
//! the cubic integrand). Otherwise the closed-form matrix of MODEL.md §2
//! is used, so the one-element rule gives the same matrices as before.

use std::path::Path;
use std::sync::Arc;

use super::position::parse_position;
use super::supports::{Restraint, Support};
use crate::error::{in_range_open, Error, Result};

/// Most damage items on one bridge.
pub const MAX_ITEMS: usize = 256;
/// Most rows of an EJ(x) table.
pub const MAX_TABLE_ROWS: usize = 1_000_000;

/// One damage item.
#[derive(Debug, Clone, PartialEq)]
pub enum DamageItem {
    /// The element at `position` (m) loses `severity` (–) of its EJ.
    Element {
        /// Position (m).
        position: f64,
        /// Fraction of EJ lost, in [0, 1).
        severity: f64,
    },
    /// EJ reduced by `severity` on `from ≤ x ≤ to` (m).
    Interval {
        /// Start (m).
        from: f64,
        /// End (m).
        to: f64,
        /// Fraction of EJ lost, in [0, 1).
        severity: f64,
    },
    /// The support at `position` (m) gets new restraints (`None`: unchanged).
    Support {
        /// Position of an existing support (m).
        position: f64,
        /// New vertical restraint.
        vertical: Option<Restraint>,
        /// New rotational restraint.
        rotational: Option<Restraint>,
    },
    /// EJ(x) from a table.
    Profile(Arc<EjProfile>),
}

/// A tabulated EJ(x): rows `(x_m, ej_nm2)`, x non-decreasing (a value may
/// repeat once, a jump), linear between rows.
#[derive(Clone, PartialEq)]
pub struct EjProfile {
    /// Where it came from, for messages.
    pub name: String,
    /// SHA-256 of the rows (x and EJ as little-endian f64).
    pub sha256: String,
    x: Vec<f64>,
    ej: Vec<f64>,
}

impl std::fmt::Debug for EjProfile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "EjProfile {{ name: {:?}, rows: {}, sha256: {} }}",
            self.name,
            self.x.len(),
            self.sha256
        )
    }
}

impl EjProfile {
    /// Reads a CSV with columns `x_m, ej_nm2`.
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::io::read_input_text(path, "EJ table", 60 * MAX_TABLE_ROWS as u64)?;
        let name = path.display().to_string();
        let t = crate::csv::parse_csv(&text, &name, &["x_m".into(), "ej_nm2".into()])?;
        let mut cols = t.columns.into_iter();
        let x = cols.next().unwrap_or_default();
        let ej = cols.next().unwrap_or_default();
        Self::from_rows(&name, x, ej)
    }

    /// [`EjProfile::load`] for a file named by the option or key `field`:
    /// every failure, a missing file included, is bad input naming it.
    pub fn load_for(path: &Path, field: &str) -> Result<Arc<Self>> {
        Self::load(path).map(Arc::new).map_err(|e| match e {
            Error::Io { path, source } => {
                Error::Input(format!("{field}: {}: {source}", path.display()))
            }
            Error::Input(m) => Error::Input(format!("{field}: {m}")),
            other => other,
        })
    }

    /// Checks and keeps rows: 2 to [`MAX_TABLE_ROWS`], x finite and
    /// non-decreasing with no value three times, EJ within the beam's range.
    pub fn from_rows(name: &str, x: Vec<f64>, ej: Vec<f64>) -> Result<Self> {
        use sha2::Digest;
        let (lo, hi) = super::limits::EJ_RANGE;
        if x.len() != ej.len() || x.len() < 2 || x.len() > MAX_TABLE_ROWS {
            return Err(Error::Input(format!(
                "{name}: {} positions and {} EJ values; an EJ table needs 2 to {MAX_TABLE_ROWS} rows of each",
                x.len(),
                ej.len()
            )));
        }
        for (i, w) in x.windows(2).enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[1] >= w[0]) {
                return Err(Error::Input(format!(
                    "{name}: x_m must not decrease: row {} has {} after {}",
                    i + 2,
                    w[1],
                    w[0]
                )));
            }
        }
        for (i, w) in x.windows(3).enumerate() {
            if w[0] == w[2] {
                return Err(Error::Input(format!(
                    "{name}: x_m = {} on three rows from row {} (a jump is two rows)",
                    w[0],
                    i + 1
                )));
            }
        }
        if let Some((i, v)) = ej
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v >= lo && **v <= hi))
        {
            return Err(Error::Input(format!(
                "{name}: ej_nm2 = {v} on row {} (must be in [{lo:e}, {hi:e}] N m^2)",
                i + 1
            )));
        }
        let mut h = sha2::Sha256::new();
        for v in x.iter().chain(&ej) {
            h.update(v.to_le_bytes());
        }
        Ok(EjProfile {
            name: name.into(),
            sha256: format!("{:x}", h.finalize()),
            x,
            ej,
        })
    }

    /// First and last position (m).
    pub fn range(&self) -> (f64, f64) {
        (self.x[0], self.x[self.x.len() - 1])
    }

    /// EJ (N m²) at `x` inside a piece between breakpoints (no jump at `x`).
    fn at(&self, x: f64) -> f64 {
        let n = self.x.len();
        let i = self.x.partition_point(|&v| v <= x).clamp(1, n - 1) - 1;
        let (x0, x1) = (self.x[i], self.x[i + 1]);
        if x1 <= x0 {
            return self.ej[i + 1];
        }
        let t = ((x - x0) / (x1 - x0)).clamp(0.0, 1.0);
        self.ej[i] + t * (self.ej[i + 1] - self.ej[i])
    }
}

impl DamageItem {
    /// Parses one item (see the module documentation); `length` (m) turns
    /// `"aL/b"` into metres, `load` reads an EJ table by name.
    pub fn parse(
        s: &str,
        length: f64,
        field: &str,
        load: &dyn Fn(&str) -> Result<Arc<EjProfile>>,
    ) -> Result<Self> {
        let s = s.trim();
        let (kind, rest) = s.split_once(':').unwrap_or((s, ""));
        let parts: Vec<&str> = rest.split(':').map(str::trim).collect();
        let pos = |t: &str| parse_position(t, length, field);
        let sev = |t: &str| -> Result<f64> {
            let v: f64 = t
                .parse()
                .map_err(|_| Error::invalid(field, s, "severity must be a number in [0, 1)"))?;
            in_range_open(&format!("{field} severity"), v, 0.0, 1.0)
        };
        let form = |want: &str| Error::invalid(field, s, format!("must be {want}"));
        Ok(match kind.trim() {
            "element" if parts.len() == 2 => DamageItem::Element {
                position: pos(parts[0])?,
                severity: sev(parts[1])?,
            },
            "element" => return Err(form("element:X:S")),
            "interval" if parts.len() == 3 => DamageItem::Interval {
                from: pos(parts[0])?,
                to: pos(parts[1])?,
                severity: sev(parts[2])?,
            },
            "interval" => return Err(form("interval:A:B:S")),
            "support" if parts.len() == 2 || parts.len() == 3 => DamageItem::Support {
                position: pos(parts[0])?,
                vertical: Some(Restraint::parse(parts[1], &format!("{field} vertical"))?),
                rotational: match parts.get(2) {
                    Some(r) => Some(Restraint::parse(r, &format!("{field} rotational"))?),
                    None => None,
                },
            },
            "support" => return Err(form("support:X:V[:R]")),
            "ej" if !rest.trim().is_empty() => DamageItem::Profile(load(rest.trim())?),
            _ => {
                return Err(form(
                    "element:X:S, interval:A:B:S, support:X:V[:R] or ej:FILE.csv",
                ))
            }
        })
    }

    /// Parses a `;`-separated list (empty text or `none`: no damage).
    pub fn parse_list(
        s: &str,
        length: f64,
        field: &str,
        load: &dyn Fn(&str) -> Result<Arc<EjProfile>>,
    ) -> Result<Vec<Self>> {
        if s.trim().is_empty() || s.trim() == "none" {
            return Ok(Vec::new());
        }
        s.split(';')
            .filter(|p| !p.trim().is_empty())
            .map(|p| Self::parse(p, length, field, load))
            .collect()
    }

    /// Identity of the item as bits, for caches keyed by the beam.
    pub fn key_bits(&self, out: &mut Vec<u64>) {
        let r = |r: Option<Restraint>| match r {
            None => [0, 0],
            Some(Restraint::Free) => [1, 0],
            Some(Restraint::Rigid) => [2, 0],
            Some(Restraint::Spring(k)) => [3, k.to_bits()],
        };
        match self {
            DamageItem::Element { position, severity } => {
                out.extend([10, position.to_bits(), severity.to_bits()])
            }
            DamageItem::Interval { from, to, severity } => {
                out.extend([11, from.to_bits(), to.to_bits(), severity.to_bits()])
            }
            DamageItem::Support {
                position,
                vertical,
                rotational,
            } => {
                out.extend([12, position.to_bits()]);
                out.extend(r(*vertical));
                out.extend(r(*rotational));
            }
            DamageItem::Profile(p) => {
                out.push(13);
                out.extend(
                    p.sha256
                        .as_bytes()
                        .chunks(8)
                        .map(|c| c.iter().fold(0u64, |a, &b| a << 8 | b as u64)),
                );
            }
        }
    }
}

/// Checks a damage list on a bridge `length` m long whose (healthy)
/// supports are `supports`; `field` names it in errors.
pub fn validate(
    items: &[DamageItem],
    length: f64,
    supports: &[Support],
    field: &str,
) -> Result<()> {
    if items.len() > MAX_ITEMS {
        return Err(Error::invalid(
            field,
            items.len(),
            format!("at most {MAX_ITEMS} damage items"),
        ));
    }
    let on = |x: f64, what: &str| -> Result<()> {
        if x.is_finite() && (0.0..=length).contains(&x) {
            Ok(())
        } else {
            Err(Error::invalid(
                format!("{field} {what}"),
                x,
                format!("must lie on the bridge, in [0, {length}] m"),
            ))
        }
    };
    let mut tables = 0;
    for it in items {
        match it {
            DamageItem::Element { position, severity } => {
                on(*position, "position")?;
                in_range_open(&format!("{field} severity"), *severity, 0.0, 1.0)?;
            }
            DamageItem::Interval { from, to, severity } => {
                on(*from, "start")?;
                on(*to, "end")?;
                if to <= from {
                    return Err(Error::invalid(
                        format!("{field} end"),
                        to,
                        format!("must be greater than the start {from} m"),
                    ));
                }
                in_range_open(&format!("{field} severity"), *severity, 0.0, 1.0)?;
            }
            DamageItem::Support { position, .. } => {
                if !supports
                    .iter()
                    .any(|s| (s.position - position).abs() <= 1e-9 * length)
                {
                    return Err(Error::invalid(
                        format!("{field} support"),
                        position,
                        format!(
                            "names no support; the supports are at {:?} m",
                            supports.iter().map(|s| s.position).collect::<Vec<_>>()
                        ),
                    ));
                }
            }
            DamageItem::Profile(p) => {
                tables += 1;
                let (a, b) = p.range();
                if a > 0.0 || b < length {
                    return Err(Error::invalid(
                        format!("{field} ej"),
                        &p.name,
                        format!("covers x = {a}..{b} m; it must cover the bridge, 0..{length} m"),
                    ));
                }
            }
        }
    }
    if tables > 1 {
        return Err(Error::invalid(
            format!("{field} ej"),
            tables,
            "at most one EJ table",
        ));
    }
    Ok(())
}

/// The supports with the list's support changes applied.
pub fn apply_to_supports(items: &[DamageItem], supports: &[Support], length: f64) -> Vec<Support> {
    let mut out = supports.to_vec();
    for it in items {
        if let DamageItem::Support {
            position,
            vertical,
            rotational,
        } = it
        {
            for s in out
                .iter_mut()
                .filter(|s| (s.position - position).abs() <= 1e-9 * length)
            {
                if let Some(v) = vertical {
                    s.vertical = *v;
                }
                if let Some(r) = rotational {
                    s.rotational = *r;
                }
            }
        }
    }
    out
}

/// Element stiffness matrix k_e (N/m, N, N m) of a uniform element, MODEL.md §2.
pub fn uniform_element_stiffness(ej: f64, l: f64) -> [[f64; 4]; 4] {
    let c = ej / (l * l * l);
    let l2 = l * l;
    [
        [12.0 * c, 6.0 * l * c, -12.0 * c, 6.0 * l * c],
        [6.0 * l * c, 4.0 * l2 * c, -6.0 * l * c, 2.0 * l2 * c],
        [-12.0 * c, -6.0 * l * c, 12.0 * c, -6.0 * l * c],
        [6.0 * l * c, 2.0 * l2 * c, -6.0 * l * c, 4.0 * l2 * c],
    ]
}

/// Second derivatives N''(ξ) of the Hermitian shape functions (1/m, –) on
/// an element of length l.
fn curvatures(xi: f64, l: f64) -> [f64; 4] {
    let l2 = l * l;
    [
        (12.0 * xi - 6.0) / l2,
        (6.0 * xi - 4.0) / l,
        (6.0 - 12.0 * xi) / l2,
        (6.0 * xi - 2.0) / l,
    ]
}

/// Three-point Gauss–Legendre nodes and weights on [−1, 1].
const GAUSS3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// Where an element sits and what loads its stiffness.
pub struct ElementSite<'a> {
    /// Element index.
    pub index: usize,
    /// Left end (m).
    pub start: f64,
    /// Length l (m).
    pub length: f64,
    /// Uniform EJ of the beam (N m²).
    pub ej: f64,
    /// Severity of the single-element damage (`BeamSpec::damage`) if it is this element.
    pub legacy: Option<f64>,
    /// "The element at x" of the beam.
    pub element_at: &'a dyn Fn(f64) -> usize,
}

/// Stiffness matrix of one element under the damage list `items`.
pub fn element_stiffness(site: &ElementSite, items: &[DamageItem]) -> [[f64; 4]; 4] {
    let (e, xa, l) = (site.index, site.start, site.length);
    let xb = xa + l;
    let tol = 1e-9 * l;
    let mut factor = 1.0;
    let mut table: Option<&EjProfile> = None;
    let mut partial = false;
    let mut breaks: Vec<f64> = Vec::new();
    let covers = |from: f64, to: f64| from <= xa + tol && to >= xb - tol;
    for it in items {
        match it {
            DamageItem::Element { position, severity } if (site.element_at)(*position) == e => {
                factor *= 1.0 - severity;
            }
            DamageItem::Interval { from, to, severity } => {
                if covers(*from, *to) {
                    factor *= 1.0 - severity;
                } else if *to > xa + tol && *from < xb - tol {
                    partial = true;
                    breaks.extend([*from, *to]);
                }
            }
            DamageItem::Profile(p) => {
                table = Some(p);
                breaks.extend(p.x.iter().copied());
            }
            _ => {}
        }
    }
    if !partial && table.is_none() {
        // The closed form, with the single-element rule's expression unchanged.
        let ej = match site.legacy {
            Some(s) => site.ej * (1.0 - s),
            None => site.ej,
        };
        return uniform_element_stiffness(if factor == 1.0 { ej } else { ej * factor }, l);
    }
    if let Some(s) = site.legacy {
        factor *= 1.0 - s;
    }
    breaks.retain(|&x| x > xa + tol && x < xb - tol);
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let mut pts = vec![xa];
    pts.extend(breaks);
    pts.push(xb);
    // Partial intervals are constant on each piece: test them at its middle.
    let ej_at = |x: f64, mid: f64| {
        let mut f = factor;
        for it in items {
            if let DamageItem::Interval { from, to, severity } = it {
                if !covers(*from, *to) && *from <= mid && mid <= *to {
                    f *= 1.0 - severity;
                }
            }
        }
        table.map_or(site.ej, |t| t.at(x)) * f
    };
    // k_e = closed form at a reference EJ + ∫ (EJ(x) − EJ_ref) BᵀB: exact
    // either way, and an element whose EJ is constant (a table equal to an
    // element loss) gets the closed-form matrix bit for bit.
    let centre = xa + 0.5 * l;
    let piece = pts
        .windows(2)
        .find(|w| w[0] <= centre && centre <= w[1])
        .map_or(centre, |w| 0.5 * (w[0] + w[1]));
    let ej_ref = ej_at(centre, piece);
    let mut k = uniform_element_stiffness(ej_ref, l);
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mid = 0.5 * (a + b);
        let half = 0.5 * (b - a);
        for (g, wg) in GAUSS3 {
            let x = mid + half * g;
            let d = ej_at(x, mid) - ej_ref;
            if d == 0.0 {
                continue;
            }
            let bb = curvatures((x - xa) / l, l);
            let wt = wg * half * d;
            for i in 0..4 {
                for j in 0..4 {
                    k[i][j] += wt * bb[i] * bb[j];
                }
            }
        }
    }
    k
}
