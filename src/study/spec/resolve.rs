//! A scenario's parameters resolved into what the physics consumes: the
//! defaults filled in, every value checked and named by the study key it
//! came from ([`Params::resolve`]); road and EJ files read once each.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::schema::{Params, Position, SpanList};
use crate::error::{Error, Result};
use crate::physics::beam::{BeamSpec, Damage, Preset};
use crate::physics::crossing::CrossingSpec;
use crate::physics::road::{RoadClass, RoadFile, RoadSpec};
use crate::physics::vehicle::{VehicleKind, VehicleSpec};

/// A fully resolved crossing: what the physics needs.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossingSetup {
    /// The bridge.
    pub beam: BeamSpec,
    /// The vehicle.
    pub vehicle: VehicleSpec,
    /// Speed, sampling, road.
    pub crossing: CrossingSpec,
}

/// Road files named by a study, read once each and resolved against the
/// study file's folder.
pub struct RoadFiles {
    base: PathBuf,
    cache: std::cell::RefCell<BTreeMap<PathBuf, Arc<RoadFile>>>,
    /// Every file read (road files and EJ tables): the study's inputs.
    read: std::cell::RefCell<std::collections::BTreeSet<PathBuf>>,
}

impl RoadFiles {
    /// Resolves relative names against `base`.
    pub fn new(base: &Path) -> Self {
        RoadFiles {
            base: base.to_path_buf(),
            cache: Default::default(),
            read: Default::default(),
        }
    }

    /// The EJ(x) table `name`, relative to the study's folder; errors name the study key.
    fn ej_profile(&self, name: &str, key: &str) -> Result<Arc<crate::physics::damage::EjProfile>> {
        let path = self.base.join(name);
        self.read.borrow_mut().insert(path.clone());
        crate::physics::damage::EjProfile::load_for(&path, key)
    }

    /// The files read so far (road files and EJ tables), in path order.
    pub fn read(&self) -> Vec<PathBuf> {
        self.read.borrow().iter().cloned().collect()
    }

    /// The file `name` (read on first use); errors name the study key.
    fn get(&self, name: &str, key: &str) -> Result<Arc<RoadFile>> {
        if name.trim().is_empty() {
            return Err(Error::invalid(
                key,
                "\"\"",
                "must name a CSV file with columns x_m, r_m",
            ));
        }
        let path = self.base.join(name);
        self.read.borrow_mut().insert(path.clone());
        if let Some(f) = self.cache.borrow().get(&path) {
            return Ok(f.clone());
        }
        let f = Arc::new(RoadFile::load(&path).map_err(|e| match e {
            Error::Io { path, source } => {
                Error::Input(format!("{key}: {}: {source}", path.display()))
            }
            Error::Input(m) => Error::Input(format!("{key}: {m}")),
            other => other,
        })?);
        self.cache.borrow_mut().insert(path, f.clone());
        Ok(f)
    }
}

pub(super) fn input_err(section: &str, e: impl std::fmt::Display) -> Error {
    let msg = e.to_string();
    let msg = msg.trim().replace('\n', " ");
    Error::Input(format!("{section}: {msg}"))
}

impl Params {
    /// Deserialises a table of parameters; `section` names it in errors.
    pub fn from_table(t: &toml::Table, section: &str) -> Result<Self> {
        toml::Value::Table(t.clone())
            .try_into::<Params>()
            .map_err(|e| input_err(section, e))
    }

    /// Resolves the defaults into physics specs. `name_of` maps a key to the
    /// name used in errors (e.g. `base.speed` or `sweep.speed`).
    pub fn resolve(
        &self,
        name_of: &dyn Fn(&str) -> String,
        roads: &RoadFiles,
    ) -> Result<CrossingSetup> {
        let preset_name = self.bridge.clone().unwrap_or_else(|| "15".into());
        let preset = Preset::parse(&preset_name, &name_of("bridge"))?;
        let spans = self.span_list(name_of)?;
        let mut beam = if preset == Preset::Custom {
            let need = |v: Option<f64>, k: &str| {
                v.ok_or_else(|| {
                    Error::invalid(
                        name_of(k),
                        "missing",
                        "bridge = \"custom\" needs span (or spans), ej and mu",
                    )
                })
            };
            // `spans` sets the length (with_spans below), in place of `span`.
            let span = match &spans {
                Some(list) => list.iter().sum(),
                None => need(self.span, "span")?,
            };
            BeamSpec::custom(span, need(self.ej, "ej")?, need(self.mu, "mu")?)
        } else {
            let mut b = BeamSpec::preset(preset)?;
            if let Some(s) = self.span {
                b.span = s;
            }
            if let Some(v) = self.ej {
                b.ej = v;
            }
            if let Some(v) = self.mu {
                b.mu = v;
            }
            b
        };
        if let Some(list) = spans {
            crate::physics::supports::check_spans(&list, &name_of("spans"))?;
            beam = beam.with_spans(&list);
        }
        if let Some(e) = self.elements {
            let max = crate::physics::beam::MAX_ELEMENTS as i64;
            if !(2..=max).contains(&e) {
                return Err(Error::invalid(
                    name_of("elements"),
                    e,
                    format!("must be an integer in [2, {max}]"),
                ));
            }
            beam.elements = e as usize;
        }
        if let Some(d) = self.damping {
            beam.damping = d;
        }
        crate::error::positive(&name_of("span"), beam.span, "m")?;
        let severity = self.severity.unwrap_or(0.0);
        if !(severity.is_finite() && (0.0..1.0).contains(&severity)) {
            return Err(Error::invalid(
                name_of("severity"),
                severity,
                "must be in [0, 1)",
            ));
        }
        let at_key = name_of("damage-at");
        let at = self
            .damage_at
            .clone()
            .unwrap_or(Position::Text("L/2".into()))
            .metres(beam.span, &at_key)?;
        if !(at.is_finite() && at >= 0.0 && at <= beam.span) {
            return Err(Error::invalid(
                at_key,
                at,
                format!("must lie on the span, in [0, {}] m", beam.span),
            ));
        }
        if severity > 0.0 {
            beam.damage = Some(Damage {
                position: at,
                severity,
            });
        }
        let pm = self.point_mass.unwrap_or(0.0);
        if !(pm.is_finite() && pm >= 0.0) {
            return Err(Error::invalid(name_of("point-mass"), pm, "must be >= 0 kg"));
        }
        if pm > 0.0 {
            crate::physics::limits::check_point_mass(
                &name_of("point-mass"),
                pm,
                beam.span,
                beam.mu,
            )?;
        }
        // The position is checked whenever it is given, even with no mass
        // (a mistake there is a mistake whatever the mass).
        if pm > 0.0 || self.point_mass_at.is_some() {
            let key = name_of("point-mass-at");
            let x = self
                .point_mass_at
                .clone()
                .unwrap_or(Position::Text("L/2".into()))
                .metres(beam.span, &key)?;
            if !(x.is_finite() && x >= 0.0 && x <= beam.span) {
                return Err(Error::invalid(
                    key,
                    x,
                    format!("must lie on the span, in [0, {}] m", beam.span),
                ));
            }
            if pm > 0.0 {
                beam.point_masses.push((x, pm));
            }
        }
        if let Some(t) = &self.supports {
            let key = name_of("supports");
            let len = beam.span;
            let pos = |p: &str| crate::physics::position::parse_position(p, len, &key);
            beam.supports = t
                .split(';')
                .filter(|p| !p.trim().is_empty())
                .map(|p| crate::physics::supports::Support::parse(p, &key, &pos))
                .collect::<Result<_>>()?;
        }
        if let Some(t) = &self.damage {
            let key = name_of("damage");
            let load = |n: &str| roads.ej_profile(n, &key);
            beam.damages =
                crate::physics::damage::DamageItem::parse_list(t, beam.span, &key, &load)?;
        }
        beam.validate("").map_err(|e| rename(e, name_of))?;

        let kind = match &self.vehicle {
            Some(v) => Some(VehicleKind::parse(v, &name_of("vehicle"))?),
            None => None,
        };
        let vehicle = VehicleSpec {
            kind,
            force: self.force,
            mass: self.mass,
            inertia: self.inertia,
            stiffness: self.stiffness,
            damping: self.suspension_damping,
            axle_distance: self.axle_distance,
            unsprung_mass: self.unsprung_mass,
            tyre_stiffness: self.tyre_stiffness,
            tyre_damping: self.tyre_damping,
        };
        vehicle.build("").map_err(|e| rename(e, name_of))?;

        let shape = match self.road.as_deref() {
            Some(s) => crate::physics::road::RoadShape::parse(s, &name_of("road"))?,
            None => None,
        };
        let class = match self.road.as_deref() {
            None | Some("smooth") => None,
            Some(_) if shape.is_some() => None,
            Some(s) => Some(RoadClass::parse(s, &name_of("road"))?),
        };
        let seed = self.road_seed.unwrap_or(0);
        if seed < 0 {
            return Err(Error::invalid(name_of("road-seed"), seed, "must be >= 0"));
        }
        let mut road = RoadSpec {
            class,
            shape,
            seed: seed as u64,
            ..RoadSpec::default()
        };
        if let Some(v) = self.n_min {
            road.n_min = v;
        }
        if let Some(v) = self.n_max {
            road.n_max = v;
        }
        if let Some(f) = &self.road_file {
            road.file = Some(roads.get(f, &name_of("road-file"))?);
        }
        let fs = self.fs.unwrap_or(crate::physics::crossing::DEFAULT_FS);
        let crossing = CrossingSpec {
            speed: self.speed.unwrap_or(2.0),
            dt: self
                .dt
                .unwrap_or_else(|| crate::physics::crossing::default_dt(fs)),
            fs,
            approach: self.approach,
            road,
            contact: match &self.contact {
                Some(c) => crate::physics::crossing::Contact::parse(c, &name_of("contact"))?,
                None => Default::default(),
            },
        };
        crossing.validate("").map_err(|e| rename(e, name_of))?;
        Ok(CrossingSetup {
            beam,
            vehicle,
            crossing,
        })
    }

    /// The span lengths (m) of `spans`, parsed (not yet checked against the
    /// span limits); `span` may not be given with them.
    fn span_list(&self, name_of: &dyn Fn(&str) -> String) -> Result<Option<Vec<f64>>> {
        let Some(sp) = &self.spans else {
            return Ok(None);
        };
        let key = name_of("spans");
        if let Some(l) = self.span {
            return Err(Error::invalid(
                name_of("span"),
                l,
                format!("cannot be given with {key} (the spans set the length)"),
            ));
        }
        let list = match sp {
            SpanList::One(x) => vec![*x],
            SpanList::List(v) => v.clone(),
            SpanList::Text(t) => t
                .split(',')
                .map(|p| {
                    p.trim().parse::<f64>().map_err(|_| {
                        Error::invalid(&key, t, "must be span lengths (m) separated by commas")
                    })
                })
                .collect::<Result<_>>()?,
        };
        Ok(Some(list))
    }
}

/// Renames the field of an [`Error::Invalid`] from a physics name to a study key.
fn rename(e: Error, name_of: &dyn Fn(&str) -> String) -> Error {
    match e {
        Error::Invalid {
            name,
            value,
            allowed,
        } => {
            let key = match name.as_str() {
                "point-mass position" => "point-mass-at",
                n if n.starts_with("support") => "supports",
                n if n.starts_with("damage ") => "damage",
                other => other,
            };
            Error::Invalid {
                name: name_of(key),
                value,
                allowed,
            }
        }
        other => other,
    }
}
