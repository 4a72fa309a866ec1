//! The study file (TOML): schema, defaults, sweep expansion and validation,
//! in parts that follow the path of a study file to its validated plan:
//!
//! * [`schema`]: the file as written (serde types only, unknown keys denied);
//! * [`sweep`]: the `[sweep]` axes and `[[case]]` groups, expanded;
//! * [`resolve`]: one scenario's parameters → the physics specs;
//! * [`transform`], [`output`], [`montecarlo`]: the other tables, validated;
//! * [`plan`]: the validated [`Study`], built once by [`Study::parse_in`],
//!   which the stages read and never rebuild. The checks that need the
//!   physics (work bound, Nyquist, bands, memory) are the preflight's
//!   ([`crate::study::preflight`]).
//!
//! A study is data. Its sections:
//!
//! * top level: `name`, `description`;
//! * `[base]`: one scenario as flat scalar parameters ([`Params`]);
//! * `[sweep]`: axes, each a base key with a list of values or a range
//!   `{ start, stop, step }` / `{ start, stop, count }`; the Cartesian
//!   product is run (axes in alphabetical order, the last varying fastest);
//! * `[[case]]`: optional named groups of overrides (a `label` plus base
//!   keys), crossed with the sweep (cases vary slowest);
//! * `[reference]`: overrides that turn a scenario into its reference
//!   crossing (default `severity = 0`: the healthy bridge);
//! * `[montecarlo]`: road realisations per scenario ([`MonteCarlo`]);
//! * `[transform]`: wavelet, frequencies or scales, normalisation, band;
//! * `[output]`: channels, maps, pictures, heatmap.
//!
//! Every key is checked; an error names the key, the value and what is
//! allowed (see `docs/studies.md`).

pub mod montecarlo;
pub mod output;
pub mod plan;
pub mod resolve;
pub mod schema;
pub mod sweep;
pub mod transform;
pub mod variability;

pub use super::signals::Channel;
pub use montecarlo::{MonteCarloPlan, Pairing, BOOTSTRAP_RANGE, MAX_PASSES, RUNS_RANGE};
pub use plan::{Scenario, Study};
pub use resolve::{CrossingSetup, RoadFiles};
pub use schema::{
    param_keys, FrequencySpec, HeatmapSpec, MonteCarlo, OneOrMany, OutputSpec, Params, Position,
    SpanList, TransformSpec,
};
pub use sweep::MAX_SCENARIOS;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_parse() {
        let p = |s: &str| Position::Text(s.into()).metres(16.0, "k");
        assert_eq!(p("L/2").unwrap(), 8.0);
        assert_eq!(p("5L/8").unwrap(), 10.0);
        assert_eq!(p("0.25L").unwrap(), 4.0);
        assert_eq!(p("3.5").unwrap(), 3.5);
        assert!(p("half").is_err());
    }

    #[test]
    fn sweep_expands_cartesian() {
        let s = Study::parse(
            "[base]\nspeed = 2\n[sweep]\nbridge = [\"15\", \"25\"]\nseverity = { start = 0.1, stop = 0.3, step = 0.1 }\n",
            "t",
        )
        .unwrap();
        assert_eq!(s.scenarios.len(), 6);
        assert_eq!(s.scenarios[1].swept[1].1, "0.2");
        assert_eq!(s.scenarios[3].test.beam.span, 25.0);
    }
}
