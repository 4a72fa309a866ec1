//! The `[montecarlo.variability]` table validated into a
//! [`VariabilityPlan`]: how the passes of a Monte-Carlo run differ, as real
//! passes do. Every source is off by default; each has a per-pass spread
//! and a *campaign offset* (one draw per run shared by every pass of the
//! monitoring groups, the tests, against the baseline groups, the
//! references). The draws themselves follow the seed rule of
//! [`crate::study::jobs`]; the sensor model is [`crate::study::sensor`].

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::study::sensor::{SensorModel, SensorPreset};

/// The table as written (all keys optional, kebab-case).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct VariabilitySpec {
    /// Standard deviation (m/s) of each pass's speed about the nominal one,
    /// replacing `montecarlo.speed-jitter` (in a `[[case]]`'s table).
    pub speed_jitter: Option<f64>,
    /// Standard deviation (m/s) of the monitoring campaign's speed offset
    /// (the per-pass spread is `montecarlo.speed-jitter`).
    pub speed_campaign: Option<f64>,
    /// Standard deviation of each pass's relative speed change over the
    /// bridge, (exit − entry)/entry (–), as a constant acceleration.
    pub speed_change: Option<f64>,
    /// Standard deviation of the campaign's relative speed change (–).
    pub speed_change_campaign: Option<f64>,
    /// Relative standard deviation of the vehicle's body mass per pass (–).
    pub mass: Option<f64>,
    /// Relative standard deviation of the campaign's body-mass offset (–).
    pub mass_campaign: Option<f64>,
    /// Relative standard deviation of the pitch inertia per pass (–).
    pub inertia: Option<f64>,
    /// Relative standard deviation of the campaign's pitch-inertia offset (–).
    pub inertia_campaign: Option<f64>,
    /// Standard deviation (m) of each pass's lateral wheel-path offset on
    /// the run's isotropic road surface ([`crate::physics::road`]).
    pub wander: Option<f64>,
    /// Standard deviation (m) of the campaign's lateral offset.
    pub wander_campaign: Option<f64>,
    /// Probability (–) that another vehicle is on the bridge during a pass
    /// (in the adjacent lane, same direction: the beam takes every lane).
    pub traffic: Option<f64>,
    /// The other vehicle's model name (default `halfcar`, the paper's truck).
    pub traffic_vehicle: Option<String>,
    /// The other vehicle's speed (m/s; default the scenario's nominal).
    pub traffic_speed: Option<f64>,
    /// Range `[min, max]` (m) of the other vehicle's front axle relative to
    /// the instrumented one's when it enters the bridge (positive ahead),
    /// uniform.
    pub traffic_gap: Option<Vec<f64>>,
    /// Half-range (°C) of each pass's bridge temperature, uniform about
    /// `temperature-ref`.
    pub temperature: Option<f64>,
    /// Half-range (°C) of the campaign's temperature offset, uniform.
    pub temperature_campaign: Option<f64>,
    /// Reference temperature T₀ (°C) at which EJ is the bridge's.
    pub temperature_ref: Option<f64>,
    /// κ (1/°C): EJ(T) = EJ₀·(1 + κ·(T − T₀)).
    pub temperature_coefficient: Option<f64>,
    /// Sensor preset: `mems`, `piezo` or `phone` (docs/detection.md).
    pub sensor: Option<String>,
    /// Noise density ρ (µg/√Hz), replacing the preset's.
    pub sensor_density: Option<f64>,
    /// 1/f corner (Hz) of the noise: S(f) = ρ²·(1 + f_c/f).
    pub sensor_corner: Option<f64>,
    /// ADC resolution (bits), 0 for none.
    pub sensor_bits: Option<i64>,
    /// Full-scale range ±(g).
    pub sensor_range: Option<f64>,
    /// Whether the sensor senses gravity (a MEMS or phone does: it reads a + 1 g).
    pub sensor_gravity: Option<bool>,
}

/// A source's per-pass spread and campaign offset (both 0: off).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Spread {
    /// Per-pass spread (the source's unit).
    pub pass: f64,
    /// Campaign-offset spread (the source's unit).
    pub campaign: f64,
}

impl Spread {
    /// Whether either spread is on.
    pub fn on(&self) -> bool {
        self.pass > 0.0 || self.campaign > 0.0
    }
}

/// Default κ (1/°C): f ∝ √EJ, so κ = 2·(df/f)/dT; with df/f ≈ −0.2 %/°C
/// above freezing, the order of the Z24 bridge's first modes (Peeters &
/// De Roeck 2001, Earthquake Eng. Struct. Dyn. 30(2), 149–171: about
/// 3.9 → 3.8 Hz over 0 → 30 °C is −0.1 %/°C for mode 1, up to −0.3 %/°C
/// for higher modes), κ = −0.004/°C.
pub const DEFAULT_KAPPA: f64 = -0.004;

/// Largest wheel-path wander σ (m). Ordinary traffic wanders with σ of
/// about 0.25 m (the AASHTO Mechanistic-Empirical Pavement Design Guide's
/// default traffic-wander standard deviation is 10 in = 0.254 m, NCHRP
/// 1-37A 2004, from lateral-position measurements of trucks); a test driver
/// holding a line wanders less (no measurement cited: 0.05–0.1 m assumed).
pub const MAX_WANDER: f64 = 0.5;

/// Default reference temperature T₀ (°C).
pub const DEFAULT_T0: f64 = 10.0;

/// Other traffic on the bridge during some passes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OtherTraffic {
    /// Probability per pass (–), in (0, 1].
    pub probability: f64,
    /// The other vehicle's model (parsed once, here).
    #[serde(serialize_with = "kind_name")]
    pub vehicle: crate::physics::vehicle::VehicleKind,
    /// Its speed (m/s), or the scenario's nominal.
    pub speed: Option<f64>,
    /// Range of its front axle's position (m) when the instrumented
    /// vehicle's front axle enters, positive ahead.
    pub gap: (f64, f64),
}

/// Writes a vehicle model by its name, as study files give it.
fn kind_name<S: serde::Serializer>(
    k: &crate::physics::vehicle::VehicleKind,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(k.name())
}

/// Largest |gap| (m) of other traffic.
pub const MAX_TRAFFIC_GAP: f64 = 1000.0;

/// Validated variability.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct VariabilityPlan {
    /// Per-pass speed σ (m/s): `montecarlo.speed-jitter` or the case's.
    pub speed_jitter: f64,
    /// Speed campaign offset (m/s; the per-pass σ is `speed-jitter`).
    pub speed_campaign: f64,
    /// Relative speed change over the bridge (–).
    pub speed_change: Spread,
    /// Relative body mass (–).
    pub mass: Spread,
    /// Relative pitch inertia (–).
    pub inertia: Spread,
    /// Lateral wheel-path offsets (m).
    pub wander: Spread,
    /// Temperature half-ranges (°C).
    pub temperature: Spread,
    /// Other traffic, if any.
    pub traffic: Option<OtherTraffic>,
    /// T₀ (°C).
    pub temperature_ref: f64,
    /// κ (1/°C).
    pub kappa: f64,
    /// Sensor model, if any.
    pub sensor: Option<SensorModel>,
}

impl VariabilityPlan {
    /// Whether any source varies the passes (the sensor counts: its noise
    /// differs pass to pass).
    pub fn any(&self) -> bool {
        self.speed_jitter > 0.0
            || self.speed_campaign > 0.0
            || self.speed_change.on()
            || self.mass.on()
            || self.inertia.on()
            || self.wander.on()
            || self.traffic.is_some()
            || self.temperature.on()
            || self.sensor.is_some()
    }

    /// The EJ factor 1 + κ·(T − T₀) at temperature `t` (°C).
    pub fn ej_factor(&self, t: f64) -> f64 {
        1.0 + self.kappa * (t - self.temperature_ref)
    }
}

fn spread(key: &str, v: Option<f64>, max: f64, unit: &str) -> Result<f64> {
    match v {
        None => Ok(0.0),
        Some(x) if x.is_finite() && (0.0..=max).contains(&x) => Ok(x),
        Some(x) => Err(Error::invalid(
            format!("montecarlo.variability.{key}"),
            x,
            format!("must be in [0, {max}] {unit}"),
        )),
    }
}

impl VariabilitySpec {
    /// This table with every key that `over` sets replaced by its value
    /// (a `[[case]]`'s table over the study's).
    pub fn overlay(&self, over: &VariabilitySpec) -> Result<VariabilitySpec> {
        let internal = |e: String| Error::Input(format!("internal: {e}"));
        let mut base = toml::Table::try_from(self).map_err(|e| internal(e.to_string()))?;
        let top = toml::Table::try_from(over).map_err(|e| internal(e.to_string()))?;
        for (k, v) in top {
            base.insert(k, v);
        }
        toml::Value::Table(base)
            .try_into()
            .map_err(|e: toml::de::Error| internal(e.to_string()))
    }
}

/// Validates the table; `speed_jitter` is `montecarlo.speed-jitter` (m/s),
/// the per-pass speed σ unless the table sets its own.
pub fn validate(v: &VariabilitySpec, speed_jitter: f64) -> Result<VariabilityPlan> {
    let speed_jitter = match v.speed_jitter {
        None => speed_jitter,
        Some(x) => spread("speed-jitter", Some(x), 5.0, "m/s")?,
    };
    let rel = |key: &str, x: Option<f64>| spread(key, x, 0.2, "(a relative spread, 0.2 = 20 %)");
    let speed_campaign = spread("speed-campaign", v.speed_campaign, 5.0, "m/s")?;
    let speed_change = Spread {
        pass: spread(
            "speed-change",
            v.speed_change,
            0.1,
            "(relative, 0.1 = 10 %)",
        )?,
        campaign: spread(
            "speed-change-campaign",
            v.speed_change_campaign,
            0.1,
            "(relative, 0.1 = 10 %)",
        )?,
    };
    let mass = Spread {
        pass: rel("mass", v.mass)?,
        campaign: rel("mass-campaign", v.mass_campaign)?,
    };
    let inertia = Spread {
        pass: rel("inertia", v.inertia)?,
        campaign: rel("inertia-campaign", v.inertia_campaign)?,
    };
    let wander = Spread {
        pass: spread("wander", v.wander, MAX_WANDER, "m")?,
        campaign: spread("wander-campaign", v.wander_campaign, MAX_WANDER, "m")?,
    };
    if 3.0 * (wander.pass + wander.campaign) > crate::physics::road::MAX_TRACK {
        return Err(Error::invalid(
            "montecarlo.variability.wander",
            wander.pass,
            format!(
                "3 × (wander + wander-campaign) = {} m must stay within {} m of the nominal wheel path (draws are clamped to 3 sigma)",
                3.0 * (wander.pass + wander.campaign),
                crate::physics::road::MAX_TRACK
            ),
        ));
    }
    let traffic = other_traffic(v)?;
    let temperature = Spread {
        pass: spread("temperature", v.temperature, 30.0, "°C")?,
        campaign: spread("temperature-campaign", v.temperature_campaign, 30.0, "°C")?,
    };
    let t0 = v.temperature_ref.unwrap_or(DEFAULT_T0);
    if !(t0.is_finite() && (0.0..=50.0).contains(&t0)) {
        return Err(Error::invalid(
            "montecarlo.variability.temperature-ref",
            t0,
            "must be in [0, 50] °C",
        ));
    }
    let lowest = t0 - temperature.pass - temperature.campaign;
    if temperature.on() && lowest <= 0.0 {
        return Err(Error::invalid(
            "montecarlo.variability.temperature",
            temperature.pass,
            format!(
                "temperature-ref − temperature − temperature-campaign = {lowest} °C: the range must stay above freezing (frequencies are bilinear about 0 °C, Z24)"
            ),
        ));
    }
    let kappa = v.temperature_coefficient.unwrap_or(DEFAULT_KAPPA);
    if !(kappa.is_finite() && (-0.02..=0.02).contains(&kappa)) {
        return Err(Error::invalid(
            "montecarlo.variability.temperature-coefficient",
            kappa,
            "must be in [-0.02, 0.02] per °C",
        ));
    }
    let span = temperature.pass + temperature.campaign;
    if temperature.on() && (1.0 - kappa.abs() * span) < 0.5 {
        return Err(Error::invalid(
            "montecarlo.variability.temperature-coefficient",
            kappa,
            format!("with ±{span} °C it would take EJ below half its value"),
        ));
    }
    let preset = v
        .sensor
        .as_deref()
        .map(|s| SensorPreset::parse(s, "montecarlo.variability.sensor"))
        .transpose()?;
    let explicit = v.sensor_density.is_some()
        || v.sensor_corner.is_some()
        || v.sensor_bits.is_some()
        || v.sensor_range.is_some()
        || v.sensor_gravity.is_some();
    let sensor = if preset.is_some() || explicit {
        Some(SensorModel::build(
            preset,
            v.sensor_density,
            v.sensor_corner,
            v.sensor_bits,
            v.sensor_range,
            v.sensor_gravity,
        )?)
    } else {
        None
    };
    Ok(VariabilityPlan {
        speed_jitter,
        speed_campaign,
        speed_change,
        mass,
        inertia,
        wander,
        temperature,
        traffic,
        temperature_ref: t0,
        kappa,
        sensor,
    })
}

/// The `traffic*` keys: none unless `traffic` > 0, which needs `traffic-gap`.
fn other_traffic(v: &VariabilitySpec) -> Result<Option<OtherTraffic>> {
    let key = |k: &str| format!("montecarlo.variability.{k}");
    let p = spread("traffic", v.traffic, 1.0, "(a probability)")?;
    if p == 0.0 {
        for (k, set) in [
            ("traffic-vehicle", v.traffic_vehicle.is_some()),
            ("traffic-speed", v.traffic_speed.is_some()),
            ("traffic-gap", v.traffic_gap.is_some()),
        ] {
            if set {
                return Err(Error::invalid(
                    key(k),
                    "(set)",
                    "applies only with traffic > 0 (the probability of another vehicle per pass)",
                ));
            }
        }
        return Ok(None);
    }
    let vehicle = crate::physics::vehicle::VehicleKind::parse(
        v.traffic_vehicle.as_deref().unwrap_or("halfcar"),
        &key("traffic-vehicle"),
    )?;
    if let Some(c) = v.traffic_speed {
        let (lo, hi) = crate::physics::crossing::SPEED_RANGE;
        crate::error::in_range(&key("traffic-speed"), c, lo, hi, "m/s")?;
    }
    let gap = match v.traffic_gap.as_deref() {
        Some(&[a, b])
            if a.is_finite() && b.is_finite() && a <= b && a.abs().max(b.abs()) <= MAX_TRAFFIC_GAP =>
        {
            (a, b)
        }
        Some(g) => {
            return Err(Error::invalid(
                key("traffic-gap"),
                format!("{g:?}"),
                format!("must be [min, max] m with min <= max, both within ±{MAX_TRAFFIC_GAP} m (positive ahead)"),
            ))
        }
        None => {
            return Err(Error::invalid(
                key("traffic-gap"),
                "(missing)",
                "required with traffic > 0: [min, max] m, the other vehicle's front axle relative to the instrumented one's at its entry (positive ahead)",
            ))
        }
    };
    Ok(Some(OtherTraffic {
        probability: p,
        vehicle,
        speed: v.traffic_speed,
        gap,
    }))
}

/// A `[[case]]`'s `variability` table read as a [`VariabilitySpec`];
/// `key` names it in errors.
pub fn case_spec(v: &toml::Value, key: &str) -> Result<VariabilitySpec> {
    v.clone()
        .try_into()
        .map_err(|e: toml::de::Error| Error::invalid(key, "(table)", e.message().to_string()))
}
