//! The `[montecarlo]` block validated into a [`MonteCarloPlan`]: runs,
//! seed, pairing, noise, passes, indicators, bootstrap, false-alarm rate.

use serde::Serialize;

use super::schema::{MonteCarlo, OneOrMany};
use super::variability::{self, VariabilityPlan};
use crate::error::{Error, Result};
use crate::study::indicators::Indicator;

/// Pairing of Monte-Carlo road profiles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Pairing {
    /// Reference and test crossings of a run share one profile.
    Paired,
    /// Every crossing has its own profile.
    Independent,
}

/// Validated Monte-Carlo block.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarloPlan {
    /// Realisations per scenario.
    pub runs: usize,
    /// Master seed.
    pub seed: u64,
    /// Pairing.
    pub pairing: Pairing,
    /// SNR (dB) of the added noise, if any.
    pub snr_db: Option<f64>,
    /// Rms (m/s²) of the added noise, if any (exclusive with `snr_db`).
    pub noise_rms: Option<f64>,
    /// False-alarm rate.
    pub false_alarm: f64,
    /// The indicators whose distributions are tested.
    pub indicators: Vec<Indicator>,
    /// Repeat passes per hypothesis, ascending (nested subsets).
    pub passes: Vec<usize>,
    /// Pass-to-pass speed standard deviation (m/s).
    pub speed_jitter: f64,
    /// Bootstrap resamples.
    pub bootstrap: usize,
    /// Whether the linear bound ([`crate::study::bound`]) is computed.
    pub bound: bool,
    /// How passes differ ([`super::variability`]), study-wide; a
    /// scenario's own is [`crate::study::spec::Scenario::variability`].
    pub variability: VariabilityPlan,
    /// The table as written, which a `[[case]]`'s table overlays.
    #[serde(skip)]
    pub variability_spec: super::variability::VariabilitySpec,
}

/// Most repeat passes per hypothesis.
pub const MAX_PASSES: usize = 64;

impl MonteCarloPlan {
    /// Whether white measurement noise is added (by SNR or rms).
    pub fn has_noise(&self) -> bool {
        self.snr_db.is_some() || self.noise_rms.is_some()
    }

    /// The largest K.
    pub fn max_passes(&self) -> usize {
        *self.passes.last().expect("validated non-empty")
    }
}

/// Bootstrap resamples allowed (`montecarlo.bootstrap`, `driveby paired --bootstrap`).
pub const BOOTSTRAP_RANGE: std::ops::RangeInclusive<i64> = 100..=100_000;

/// Monte-Carlo runs per scenario allowed (`montecarlo.runs`, `--runs`).
pub const RUNS_RANGE: std::ops::RangeInclusive<i64> = 2..=1_000_000;

/// Checks a Monte-Carlo run count; `key` names the field or option.
pub(super) fn check_runs(key: &str, runs: i64) -> Result<()> {
    if RUNS_RANGE.contains(&runs) {
        Ok(())
    } else {
        Err(Error::invalid(
            key,
            runs,
            format!(
                "must be an integer in [{}, {}]",
                RUNS_RANGE.start(),
                RUNS_RANGE.end()
            ),
        ))
    }
}

pub(super) fn validate_mc(mc: &MonteCarlo) -> Result<MonteCarloPlan> {
    check_runs("montecarlo.runs", mc.runs)?;
    if mc.seed < 0 {
        return Err(Error::invalid(
            "montecarlo.seed",
            mc.seed,
            "must be an integer >= 0",
        ));
    }
    let pairing = match mc.pairing.as_str() {
        "paired" => Pairing::Paired,
        "independent" => Pairing::Independent,
        other => {
            return Err(Error::invalid(
                "montecarlo.pairing",
                other,
                "must be paired or independent",
            ))
        }
    };
    if let Some(s) = mc.snr_db {
        if !(s.is_finite() && (-20.0..=200.0).contains(&s)) {
            return Err(Error::invalid(
                "montecarlo.snr-db",
                s,
                "must be in [-20, 200] dB",
            ));
        }
    }
    if let Some(r) = mc.noise_rms {
        if !(r.is_finite() && r > 0.0 && r <= 100.0) {
            return Err(Error::invalid(
                "montecarlo.noise-rms",
                r,
                "must be in (0, 100] m/s²",
            ));
        }
        if mc.snr_db.is_some() {
            return Err(Error::invalid(
                "montecarlo.noise-rms",
                r,
                "give snr-db or noise-rms, not both",
            ));
        }
    }
    if !(mc.speed_jitter.is_finite() && (0.0..=5.0).contains(&mc.speed_jitter)) {
        return Err(Error::invalid(
            "montecarlo.speed-jitter",
            mc.speed_jitter,
            "must be in [0, 5] m/s",
        ));
    }
    let variability_spec = mc.variability.clone().unwrap_or_default();
    let variability = variability::validate(&variability_spec, mc.speed_jitter)?;
    let passes: Vec<i64> = mc.passes.as_ref().map_or(vec![1], OneOrMany::to_vec);
    if passes.is_empty()
        || passes
            .iter()
            .any(|&k| !(1..=MAX_PASSES as i64).contains(&k))
    {
        return Err(Error::invalid(
            "montecarlo.passes",
            format!("{passes:?}"),
            format!("must be integers in [1, {MAX_PASSES}] (at least one)"),
        ));
    }
    let mut passes: Vec<usize> = passes.into_iter().map(|k| k as usize).collect();
    passes.sort_unstable();
    passes.dedup();
    let bootstrap = mc.bootstrap.unwrap_or(1000);
    if !BOOTSTRAP_RANGE.contains(&bootstrap) {
        return Err(Error::invalid(
            "montecarlo.bootstrap",
            bootstrap,
            format!(
                "must be an integer in [{}, {}]",
                BOOTSTRAP_RANGE.start(),
                BOOTSTRAP_RANGE.end()
            ),
        ));
    }
    if !(mc.false_alarm > 0.0 && mc.false_alarm < 1.0) {
        return Err(Error::invalid(
            "montecarlo.false-alarm",
            mc.false_alarm,
            "must be in (0, 1)",
        ));
    }
    let names: Vec<String> = mc.indicator.to_vec();
    let mut indicators = Vec::new();
    for n in &names {
        let i = Indicator::parse(n, "montecarlo.indicator")?;
        if !i.testable() {
            return Err(Error::invalid(
                "montecarlo.indicator",
                n,
                "must be peak_abs_diff, band_peak_abs_diff or band_rms_diff",
            ));
        }
        if !indicators.contains(&i) {
            indicators.push(i);
        }
    }
    if indicators.is_empty() {
        return Err(Error::invalid(
            "montecarlo.indicator",
            "[]",
            "must name at least one indicator",
        ));
    }
    Ok(MonteCarloPlan {
        runs: mc.runs as usize,
        seed: mc.seed as u64,
        pairing,
        snr_db: mc.snr_db,
        noise_rms: mc.noise_rms,
        false_alarm: mc.false_alarm,
        indicators,
        passes,
        speed_jitter: mc.speed_jitter,
        bootstrap: bootstrap as usize,
        bound: mc.bound.unwrap_or(true),
        variability,
        variability_spec,
    })
}
