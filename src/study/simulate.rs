//! Simulate: crossing jobs → signals at fs, per study channel, in parallel
//! (rayon), with measurement noise where the study asks for it. Bridge models
//! are built once per distinct beam, keyed by the exact bits of its
//! specification, and shared by every crossing on it.

use std::collections::HashMap;
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::jobs::channel_noise_seed;
use super::jobs::CrossingJob;
use super::results::LiftInfo;
use super::spec::Channel;
use crate::error::{Error, Result};
use crate::physics::beam::BeamSpec;
use crate::physics::bridge::BridgeModel;
use crate::physics::crossing::{simulate, Crossing};

/// Identity of a beam: every field of its [`BeamSpec`], floats by their bits.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct BridgeKey(Vec<u64>);

impl BridgeKey {
    /// The key of a beam.
    pub fn of(b: &BeamSpec) -> Self {
        let mut v = vec![
            b.span.to_bits(),
            b.ej.to_bits(),
            b.mu.to_bits(),
            b.elements as u64,
            b.damping.to_bits(),
        ];
        match b.damage {
            Some(d) => v.extend([1, d.position.to_bits(), d.severity.to_bits()]),
            None => v.push(0),
        }
        for &(x, m) in &b.point_masses {
            v.extend([x.to_bits(), m.to_bits()]);
        }
        v.extend(b.extra_key_bits());
        BridgeKey(v)
    }
}

/// Bridge models built so far, by beam.
#[derive(Default)]
pub struct BridgeCache {
    models: HashMap<BridgeKey, Arc<BridgeModel>>,
}

impl BridgeCache {
    /// Builds (in parallel) the models the jobs need that are not cached yet.
    pub fn prepare(&mut self, jobs: &[CrossingJob]) -> Result<()> {
        let mut missing: Vec<(BridgeKey, &BeamSpec)> = Vec::new();
        for j in jobs {
            let k = BridgeKey::of(&j.setup.beam);
            if !self.models.contains_key(&k) && !missing.iter().any(|(x, _)| *x == k) {
                missing.push((k, &j.setup.beam));
            }
        }
        let built: Vec<(BridgeKey, Arc<BridgeModel>)> = missing
            .into_par_iter()
            .map(|(k, b)| Ok((k, Arc::new(BridgeModel::try_new(b)?))))
            .collect::<Result<_>>()?;
        self.models.extend(built);
        Ok(())
    }

    /// The model of a beam that [`BridgeCache::prepare`] has seen.
    pub fn get(&self, beam: &BeamSpec) -> &Arc<BridgeModel> {
        &self.models[&BridgeKey::of(beam)]
    }
}

/// Signals of one simulated crossing, per study channel, f32.
pub struct Simulated {
    /// One signal per channel (m/s²).
    pub signals: Vec<Vec<f32>>,
    /// Lift-off facts.
    pub lift: LiftInfo,
    /// Integration step used (s).
    pub dt: f64,
}

/// Simulates every job in parallel, in job order; `done` is called after each.
pub fn simulate_all(
    bridges: &BridgeCache,
    jobs: &[CrossingJob],
    channels: &[Channel],
    snr_db: Option<f64>,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Simulated>> {
    jobs.par_iter()
        .map(|j| {
            let s = simulate_one(bridges.get(&j.setup.beam), j, channels, snr_db);
            done();
            s
        })
        .collect()
}

/// Simulates one crossing job and extracts the study channels.
pub fn simulate_one(
    bridge: &BridgeModel,
    j: &CrossingJob,
    channels: &[Channel],
    snr_db: Option<f64>,
) -> Result<Simulated> {
    let vehicle = j.setup.vehicle.build("")?;
    let mut spec = j.setup.crossing.clone();
    if let Some(s) = j.road_seed {
        spec.road.seed = s;
    }
    let c: Crossing = simulate(bridge, &vehicle, &spec)?;
    let mut signals = Vec::with_capacity(channels.len());
    for (k, ch) in channels.iter().enumerate() {
        let src: &[f64] = match ch {
            Channel::Axle1 => &c.axle_acc[0],
            Channel::Axle2 => c.axle_acc.get(1).ok_or_else(|| {
                Error::invalid(
                    "output.channels",
                    "axle2",
                    format!("vehicle {} has one axle", vehicle.name),
                )
            })?,
            Channel::Midspan => &c.mid_acc,
        };
        let mut x: Vec<f64> = src.to_vec();
        if let (Some(snr), Some(seed)) = (snr_db, j.noise_seed) {
            add_noise(&mut x, snr, channel_noise_seed(seed, k));
        }
        signals.push(x.iter().map(|&v| v as f32).collect());
    }
    let lift = LiftInfo {
        min_wheel_load_n: c
            .min_wheel_load
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min),
        liftoff: c.liftoff.iter().map(|l| (l.axle + 1, l.time)).collect(),
    };
    Ok(Simulated {
        signals,
        lift,
        dt: c.dt,
    })
}

/// Adds white Gaussian noise with standard deviation `std(x)·10^(−snr/20)`.
pub fn add_noise(x: &mut [f64], snr_db: f64, seed: u64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let sd = (x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
    let sigma = sd * 10f64.powf(-snr_db / 20.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut i = 0;
    while i < x.len() {
        // Box–Muller: two independent standard normals per pair of uniforms.
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let th = std::f64::consts::TAU * u2;
        x[i] += sigma * r * th.cos();
        if i + 1 < x.len() {
            x[i + 1] += sigma * r * th.sin();
        }
        i += 2;
    }
}
