//! Simply supported Euler–Bernoulli beam discretised by Hermitian finite
//! elements with consistent mass (MODEL.md §2, paper Eq. 3), its presets
//! (paper Table 1 and the laboratory beam of §7), damage (§6) and its exact
//! modal basis, from which Rayleigh damping (paper Eq. 4) is diagonal.

use nalgebra::{DMatrix, DVector};

use super::damage::{self, DamageItem, ElementSite};
use super::supports::{self, Restraint, Support};
use crate::error::{in_range, in_range_open, Error, Result};

pub use super::limits::{EJ_RANGE, MAX_ELEMENTS, MU_RANGE, SPAN_RANGE};

/// Gravity (m/s²).
pub const G: f64 = 9.81;

/// Default number of elements. With 30 elements the first three natural
/// frequencies of every preset are within 0.01 % of the converged FE values
/// and of the analytic `f_n` (tested); 10 already meet 0.1 %.
pub const DEFAULT_ELEMENTS: usize = 30;

/// The named bridge presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// 15 m span of Table 1.
    Span15,
    /// 25 m span of Table 1.
    Span25,
    /// 35 m span of Table 1.
    Span35,
    /// The laboratory beam of MODEL.md §7 (5.4 m steel section).
    Lab,
    /// Span, EJ and µ given by the user.
    Custom,
}

impl Preset {
    /// Parses a preset name as used on the command line and in study files.
    pub fn parse(name: &str, field: &str) -> Result<Self> {
        Ok(match name {
            "15" => Preset::Span15,
            "25" => Preset::Span25,
            "35" => Preset::Span35,
            "lab" => Preset::Lab,
            "custom" => Preset::Custom,
            _ => {
                return Err(Error::invalid(
                    field,
                    name,
                    "must be one of 15, 25, 35, lab, custom",
                ))
            }
        })
    }
}

/// Laboratory beam (MODEL.md §7): steel density (kg/m³).
pub const LAB_DENSITY: f64 = 7800.0;
/// Laboratory beam cross-section area (m²).
pub const LAB_AREA: f64 = 6.7e-3;
/// Laboratory beam bending stiffness (N m²).
pub const LAB_EJ: f64 = 115_400.0;
/// Laboratory beam span (m).
pub const LAB_SPAN: f64 = 5.4;
/// Mass added at midspan in scenarios C and ABCDE (kg).
pub const LAB_MIDSPAN_MASS: f64 = 17.8;

/// Local stiffness loss (Damage Type 1): the element under `position` loses
/// `severity` of its EJ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damage {
    /// Position along the span (m); the element containing it, or the one starting there at a node.
    pub position: f64,
    /// Fraction of EJ lost, in [0, 1).
    pub severity: f64,
}

/// Everything that defines a bridge model.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamSpec {
    /// Span L (m).
    pub span: f64,
    /// Bending stiffness EJ (N m²).
    pub ej: f64,
    /// Mass per unit length µ (kg/m).
    pub mu: f64,
    /// Number of equal elements.
    pub elements: usize,
    /// Rayleigh damping ratio ξ of the first two modes (–), e.g. 0.03 (Damage Type 2 varies it).
    pub damping: f64,
    /// Optional Type 1 damage.
    pub damage: Option<Damage>,
    /// Lumped masses (position m, mass kg) added to the deflection DOF of the nearest node.
    pub point_masses: Vec<(f64, f64)>,
    /// Supports, each at a node; empty: rigid pins at both ends (the simply
    /// supported span of the paper). See [`super::supports`].
    pub supports: Vec<Support>,
    /// Damage list, on top of the single-element `damage` (see [`super::damage`]).
    pub damages: Vec<DamageItem>,
}

impl BeamSpec {
    /// A preset's span, EJ and µ with default elements and 3 % damping (1.6 % for `lab`).
    /// `Custom` needs [`BeamSpec::custom`].
    pub fn preset(p: Preset) -> Result<Self> {
        let (span, ej, mu, damping) = match p {
            Preset::Span15 => (15.0, 1.846e10, 28_125.0, 0.03),
            Preset::Span25 => (25.0, 4.865e10, 18_358.0, 0.03),
            Preset::Span35 => (35.0, 1.196e11, 21_752.0, 0.03),
            Preset::Lab => (LAB_SPAN, LAB_EJ, LAB_DENSITY * LAB_AREA, 0.016),
            Preset::Custom => {
                return Err(Error::invalid(
                    "--bridge",
                    "custom",
                    "custom needs --span, --ej and --mu",
                ))
            }
        };
        let elements = if p == Preset::Lab {
            36
        } else {
            DEFAULT_ELEMENTS
        };
        Ok(BeamSpec {
            span,
            ej,
            mu,
            elements,
            damping,
            damage: None,
            point_masses: Vec::new(),
            supports: Vec::new(),
            damages: Vec::new(),
        })
    }

    /// A user-defined beam.
    pub fn custom(span: f64, ej: f64, mu: f64) -> Self {
        BeamSpec {
            span,
            ej,
            mu,
            elements: DEFAULT_ELEMENTS,
            damping: 0.03,
            damage: None,
            point_masses: Vec::new(),
            supports: Vec::new(),
            damages: Vec::new(),
        }
    }

    /// Makes the beam continuous over consecutive `spans` (m): its length
    /// becomes their sum, with a rigid pin at every span end, and the fewest
    /// equal elements, at least [`DEFAULT_ELEMENTS`] per span, that put
    /// every support on a node (two equal spans: 60). Where no count up to
    /// [`MAX_ELEMENTS`] does, validation names the support off the nodes.
    pub fn with_spans(mut self, spans: &[f64]) -> Self {
        let (sup, length) = supports::pins_for_spans(spans);
        let first = DEFAULT_ELEMENTS * spans.len();
        self.elements = (first..=MAX_ELEMENTS.max(first))
            .find(|&n| {
                let l = length / n as f64;
                sup.iter()
                    .all(|s| ((s.position / l) - (s.position / l).round()).abs() <= 1e-6)
            })
            .unwrap_or(first);
        self.span = length;
        self.supports = sup;
        self
    }

    /// The supports in effect: the given ones, or pins at both ends; with
    /// `damaged`, the damage list's support changes applied.
    pub fn supports_in_effect(&self, damaged: bool) -> Vec<Support> {
        let base = if self.supports.is_empty() {
            vec![Support::pin(0.0), Support::pin(self.span)]
        } else {
            self.supports.clone()
        };
        if damaged {
            damage::apply_to_supports(&self.damages, &base, self.span)
        } else {
            base
        }
    }

    /// Whether the beam is the paper's simply supported span: rigid pins at
    /// both ends and nowhere else (the analytic `f_n` hold for it).
    pub fn is_simply_supported(&self) -> bool {
        self.supports.is_empty()
            || self.supports_in_effect(false) == [Support::pin(0.0), Support::pin(self.span)]
    }

    /// Whether any damage (single-element or list) is given.
    pub fn is_damaged(&self) -> bool {
        self.damage.is_some() || !self.damages.is_empty()
    }

    /// Identity bits of the supports and the damage list (empty when none), for caches.
    pub fn extra_key_bits(&self) -> Vec<u64> {
        let mut v = Vec::new();
        for s in &self.supports {
            v.push(20);
            v.push(s.position.to_bits());
            for r in [s.vertical, s.rotational] {
                v.extend(match r {
                    Restraint::Free => [1, 0],
                    Restraint::Rigid => [2, 0],
                    Restraint::Spring(k) => [3, k.to_bits()],
                });
            }
        }
        for d in &self.damages {
            d.key_bits(&mut v);
        }
        v
    }

    /// Element length l (m).
    pub fn element_length(&self) -> f64 {
        self.span / self.elements as f64
    }

    /// Index of "the element at x": the element containing x, or the one
    /// starting at x when x is a node (the last element for x = L).
    pub fn element_at(&self, x: f64) -> usize {
        let l = self.element_length();
        let r = x / l;
        // A position within 1e-9 element lengths of a node counts as that node.
        let idx = (r + 1e-9).floor();
        (idx.max(0.0) as usize).min(self.elements - 1)
    }

    /// Start and end (m) of the damaged element (single-element damage), or
    /// of the one local loss (an element or an interval) of a damage list
    /// holding nothing else; `None` otherwise (no damage, or several).
    pub fn damaged_element_range(&self) -> Option<(f64, f64)> {
        let l = self.element_length();
        let element = |x: f64| {
            let e = self.element_at(x) as f64;
            (e * l, (e + 1.0) * l)
        };
        match (self.damage, self.damages.as_slice()) {
            (Some(d), []) => Some(element(d.position)),
            (None, [DamageItem::Element { position, .. }]) => Some(element(*position)),
            (None, [DamageItem::Interval { from, to, .. }]) => Some((*from, *to)),
            _ => self.damage.map(|d| element(d.position)),
        }
    }

    /// Checks every parameter; `prefix` names the fields (e.g. `--` or `bridge.`).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        in_range(
            &format!("{prefix}span"),
            self.span,
            SPAN_RANGE.0,
            SPAN_RANGE.1,
            "m",
        )?;
        in_range(
            &format!("{prefix}ej"),
            self.ej,
            EJ_RANGE.0,
            EJ_RANGE.1,
            "N m^2",
        )?;
        in_range(
            &format!("{prefix}mu"),
            self.mu,
            MU_RANGE.0,
            MU_RANGE.1,
            "kg/m",
        )?;
        if !(2..=MAX_ELEMENTS).contains(&self.elements) {
            return Err(Error::invalid(
                format!("{prefix}elements"),
                self.elements,
                format!("must be an integer in [2, {MAX_ELEMENTS}]"),
            ));
        }
        in_range_open(&format!("{prefix}damping"), self.damping, 0.0, 1.0)?;
        if let Some(d) = self.damage {
            let name = format!("{prefix}damage-at");
            if !(d.position.is_finite() && d.position >= 0.0 && d.position <= self.span) {
                return Err(Error::invalid(
                    name,
                    d.position,
                    format!("must lie on the span, in [0, {}] m", self.span),
                ));
            }
            in_range_open(&format!("{prefix}severity"), d.severity, 0.0, 1.0)?;
        }
        let l = self.element_length();
        let healthy = self.supports_in_effect(false);
        supports::check(&healthy, self.span, l, &format!("{prefix}support"))?;
        damage::validate(
            &self.damages,
            self.span,
            &healthy,
            &format!("{prefix}damage"),
        )?;
        supports::check(
            &self.supports_in_effect(true),
            self.span,
            l,
            &format!("{prefix}damage support"),
        )?;
        for &(x, m) in &self.point_masses {
            if !(x.is_finite() && (0.0..=self.span).contains(&x)) {
                return Err(Error::invalid(
                    format!("{prefix}point-mass position"),
                    x,
                    format!("must lie on the span, in [0, {}] m", self.span),
                ));
            }
            super::limits::check_point_mass(&format!("{prefix}point-mass"), m, self.span, self.mu)?;
        }
        Ok(())
    }

    /// Analytic natural frequency f_n = (n²π/2L²)·√(EJ/µ) (Hz) of the uniform healthy beam.
    pub fn analytic_frequency(&self, n: usize) -> f64 {
        let n = n as f64;
        n * n * std::f64::consts::PI / (2.0 * self.span * self.span) * (self.ej / self.mu).sqrt()
    }
}

/// Hermitian shape functions N1…N4 at ξ = (x − x_e)/l of an element of length l (MODEL.md §2).
pub fn shape_functions(xi: f64, l: f64) -> [f64; 4] {
    let x2 = xi * xi;
    let x3 = x2 * xi;
    [
        1.0 - 3.0 * x2 + 2.0 * x3,
        l * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        l * (x3 - x2),
    ]
}

/// Element consistent mass matrix m_e (kg, kg m, kg m²).
fn element_mass(mu: f64, l: f64) -> [[f64; 4]; 4] {
    let c = mu * l / 420.0;
    let l2 = l * l;
    [
        [156.0 * c, 22.0 * l * c, 54.0 * c, -13.0 * l * c],
        [22.0 * l * c, 4.0 * l2 * c, 13.0 * l * c, -3.0 * l2 * c],
        [54.0 * c, 13.0 * l * c, 156.0 * c, -22.0 * l * c],
        [-13.0 * l * c, -3.0 * l2 * c, -22.0 * l * c, 4.0 * l2 * c],
    ]
}

/// Assembled beam: free-DOF stiffness and mass matrices plus the DOF map.
///
/// Full DOFs: node i has deflection `2i` and rotation `2i+1`; rigid
/// restraints remove their DOFs (the default pins: deflection at nodes 0
/// and `n_e`), springs add to the diagonal of K.
#[derive(Debug, Clone)]
pub struct AssembledBeam {
    /// Stiffness on the free DOFs.
    pub k: DMatrix<f64>,
    /// Consistent mass (plus lumped masses) on the free DOFs.
    pub m: DMatrix<f64>,
    /// For each full DOF, its free index (None at the supports).
    pub free_index: Vec<Option<usize>>,
}

/// Assembles K and M of a validated spec; `damaged` selects whether the
/// damage (single-element and list, support changes included) is applied.
pub fn assemble(spec: &BeamSpec, damaged: bool) -> AssembledBeam {
    let ne = spec.elements;
    let l = spec.element_length();
    let nfull = 2 * (ne + 1);
    let sup = spec.supports_in_effect(damaged);
    let node_of = |x: f64| ((x / l).round() as usize).min(ne);
    let mut fixed = vec![false; nfull];
    for s in &sup {
        let n = node_of(s.position);
        fixed[2 * n] |= s.vertical == Restraint::Rigid;
        fixed[2 * n + 1] |= s.rotational == Restraint::Rigid;
    }
    let mut free_index = vec![None; nfull];
    let mut nfree = 0;
    for (d, slot) in free_index.iter_mut().enumerate() {
        if !fixed[d] {
            *slot = Some(nfree);
            nfree += 1;
        }
    }
    let damaged_el = if damaged {
        spec.damage
            .map(|d| (spec.element_at(d.position), d.severity))
    } else {
        None
    };
    let items: &[DamageItem] = if damaged { &spec.damages } else { &[] };
    let element_at = |x: f64| spec.element_at(x);
    let mut k = DMatrix::zeros(nfree, nfree);
    let mut m = DMatrix::zeros(nfree, nfree);
    let me = element_mass(spec.mu, l);
    for e in 0..ne {
        let site = ElementSite {
            index: e,
            start: e as f64 * l,
            length: l,
            ej: spec.ej,
            legacy: match damaged_el {
                Some((de, s)) if de == e => Some(s),
                _ => None,
            },
            element_at: &element_at,
        };
        let ke = damage::element_stiffness(&site, items);
        for a in 0..4 {
            let Some(ga) = free_index[2 * e + a] else {
                continue;
            };
            for b in 0..4 {
                let Some(gb) = free_index[2 * e + b] else {
                    continue;
                };
                k[(ga, gb)] += ke[a][b];
                m[(ga, gb)] += me[a][b];
            }
        }
    }
    for s in &sup {
        let n = node_of(s.position);
        for (d, r) in [(2 * n, s.vertical), (2 * n + 1, s.rotational)] {
            if let (Restraint::Spring(ks), Some(g)) = (r, free_index[d]) {
                k[(g, g)] += ks;
            }
        }
    }
    for &(x, mass) in &spec.point_masses {
        let node = (x / l).round() as usize;
        if let Some(g) = free_index[2 * node.min(ne)] {
            m[(g, g)] += mass;
        }
    }
    AssembledBeam { k, m, free_index }
}

/// Generalised eigen-decomposition K φ = ω² M φ: circular frequencies (rad/s)
/// ascending, and M-orthonormal mode shapes as columns (free DOFs). A mass
/// matrix that is not positive definite (unreachable within the validated
/// ranges, kept as an error rather than a panic) is reported with the
/// assembled size.
pub fn modes(beam: &AssembledBeam) -> Result<(Vec<f64>, DMatrix<f64>)> {
    let n = beam.k.nrows();
    let not_pd = || {
        Error::invalid(
            "bridge",
            format!("{n} free DOFs"),
            "its mass matrix is not positive definite (check mu, the elements and the point masses)",
        )
    };
    let chol = beam.m.clone().cholesky().ok_or_else(not_pd)?;
    let l = chol.l();
    let linv = l.clone().try_inverse().ok_or_else(not_pd)?;
    let a = &linv * &beam.k * linv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let omegas: Vec<f64> = order
        .iter()
        .map(|&i| eig.eigenvalues[i].max(0.0).sqrt())
        .collect();
    let linv_t = linv.transpose();
    let mut phi = DMatrix::zeros(n, n);
    for (c, &i) in order.iter().enumerate() {
        let v: DVector<f64> = &linv_t * eig.eigenvectors.column(i);
        phi.set_column(c, &v);
    }
    Ok((omegas, phi))
}

/// Rayleigh coefficients (α in 1/s, β in s) giving ratio ξ at ω1 and ω2 (rad/s), paper Eq. 4.
pub fn rayleigh(xi: f64, w1: f64, w2: f64) -> (f64, f64) {
    (2.0 * xi * w1 * w2 / (w1 + w2), 2.0 * xi / (w1 + w2))
}

/// Natural frequencies (Hz), ascending, of the (possibly damaged) beam.
pub fn natural_frequencies(spec: &BeamSpec) -> Result<Vec<f64>> {
    let (w, _) = modes(&assemble(spec, true))?;
    Ok(w.iter().map(|w| w / (2.0 * std::f64::consts::PI)).collect())
}
