//! Studies: a study file run as stages, each in its own module.
//!
//! [`spec::Study`] (a validated, expanded study file; [`preflight`] checks
//! it against the physics and the memory budget once) → [`jobs`] (scenario ×
//! run, seeds) → [`simulate`] (crossings in parallel, bridge models cached;
//! what it delivers is a [`signals::SignalPlan`])
//! → [`reduce`] (signals batched through a CWT backend by [`transform`];
//! ΔW, [`indicators`], Monte-Carlo accumulation and [`stats`]) → [`sink`]
//! (per-scenario maps, `result.json`, resume) and [`output`] (summary,
//! heatmaps, Monte-Carlo tables, manifest), with [`plot`] for PNG pictures.
//! [`runner`] only wires them; [`results`] holds the plain result types.
//! A study can be cut into [`shard`]s computed by separate processes (each
//! folder with one writer, [`lock`]) and rebuilt by [`merge`].

pub mod bound;
pub mod budget;
pub mod dist;
pub mod indicators;
pub mod jobs;
pub mod lock;
pub mod merge;
pub mod output;
pub mod paired;
pub mod passes;
pub mod plot;
pub mod pod;
pub mod preflight;
pub mod prior;
pub mod reduce;
pub mod results;
pub mod runner;
pub mod sensor;
pub mod shard;
pub mod signals;
pub mod simulate;
pub mod sink;
pub mod spec;
pub mod stats;
pub mod transform;
