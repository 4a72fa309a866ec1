//! The validated plan of a study: [`Study`] and its [`Scenario`]s, built
//! once from the file by [`Study::parse_in`] (schema → sweep expansion →
//! resolved crossings), and read, never rebuilt, by the stages.

use std::path::{Path, PathBuf};

use super::montecarlo::{check_runs, validate_mc, MonteCarloPlan};
use super::resolve::{input_err, CrossingSetup, RoadFiles};
use super::schema::{OutputSpec, Params, StudyFile};
use super::{output, sweep, transform};
use crate::cwt::KernelSpec;
use crate::error::{Error, Result};
use crate::study::signals::Channel;

/// One scenario of the expanded study.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Index in the expansion (0-based).
    pub index: usize,
    /// Directory name, `s0000` …
    pub id: String,
    /// Case label (empty without `[[case]]`).
    pub case: String,
    /// Swept values, by key, printed as in the file.
    pub swept: Vec<(String, String)>,
    /// Swept values as numbers where they are numeric (for heatmaps).
    pub swept_num: Vec<Option<f64>>,
    /// The merged parameters of the tested crossing.
    pub params: Params,
    /// The tested (damaged / differently damped) crossing.
    pub test: CrossingSetup,
    /// The reference crossing.
    pub reference: CrossingSetup,
    /// How the scenario's passes differ: `[montecarlo.variability]` with
    /// its case's `variability` table over it (all off without Monte-Carlo).
    pub variability: super::variability::VariabilityPlan,
}

impl Scenario {
    /// A human-readable label: case and swept values.
    pub fn label(&self) -> String {
        let mut parts: Vec<String> = Vec::new();
        if !self.case.is_empty() {
            parts.push(self.case.clone());
        }
        parts.extend(self.swept.iter().map(|(k, v)| format!("{k}={v}")));
        if parts.is_empty() {
            "base".into()
        } else {
            parts.join(", ")
        }
    }
}

/// A validated, expanded study.
#[derive(Debug, Clone)]
pub struct Study {
    /// Study name (file stem unless given).
    pub name: String,
    /// Free text.
    pub description: String,
    /// SHA-256 of the file's bytes (hex).
    pub hash: String,
    /// The file's text.
    pub source: String,
    /// Swept keys, in expansion order.
    pub axes: Vec<String>,
    /// Whether cases exist.
    pub has_cases: bool,
    /// Scenarios in expansion order.
    pub scenarios: Vec<Scenario>,
    /// Monte-Carlo block, validated.
    pub montecarlo: Option<MonteCarloPlan>,
    /// The wavelet and precision of the transform (`transform.wavelet`,
    /// `transform.precision`).
    pub kernel: KernelSpec,
    /// Transform frequencies (Hz), in row order.
    pub frequencies: Vec<f64>,
    /// Transform scales (samples) at each scenario's fs: stored per fs in the runner.
    pub explicit_scales: Option<Vec<f64>>,
    /// Normalise signals by their standard deviation.
    pub normalize: bool,
    /// Band override (Hz).
    pub band_hz: Option<[f64; 2]>,
    /// Channels.
    pub channels: Vec<Channel>,
    /// Output options.
    pub output: OutputSpec,
    /// The files the study reads, (what, path): the study file itself (when
    /// loaded from one), its road files and EJ tables. No output may
    /// replace one ([`crate::io::commit`]).
    pub inputs: Vec<(String, PathBuf)>,
}

/// Longest study name (characters): it names the default output folder
/// `out/<name>/` and the Slurm jobs.
pub const MAX_NAME_LEN: usize = 100;

/// Refuses a study `name` that is not a safe file name. The name becomes
/// the default output folder `out/<name>/`, so `.` or `..` would put the
/// results in `out/` or the working folder, and a separator, control
/// character or space would leave the folder or break the generated Slurm
/// scripts: only ASCII letters, digits, `-`, `_` and `.` are allowed, 1 to
/// [`MAX_NAME_LEN`] of them, not `.` or `..`.
pub fn check_name(name: &str) -> Result<()> {
    let rule = if name.is_empty() {
        Some("must not be empty".to_string())
    } else if name == "." || name == ".." {
        Some("must not be '.' or '..': the name is the default output folder out/<name>/".into())
    } else if name.chars().count() > MAX_NAME_LEN {
        Some(format!("must be at most {MAX_NAME_LEN} characters"))
    } else if !name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
    {
        Some(
            "must be ASCII letters, digits, '-', '_' or '.' only (no path separators, spaces or control characters): it is the default output folder out/<name>/".into(),
        )
    } else {
        None
    };
    match rule {
        Some(r) => Err(Error::invalid("name", name.escape_debug(), r)),
        None => Ok(()),
    }
}

impl Study {
    /// Reads and validates a study file.
    pub fn load(path: &Path) -> Result<Study> {
        Study::load_with_runs(path, None)
    }

    /// As [`Study::load`], with `montecarlo.runs` replaced by `runs` when
    /// given (the CLI's `--runs`, e.g. to run a shipped study small): the
    /// file's text is rewritten, so the study hash, the scenario hashes and
    /// the manifest record the override.
    pub fn load_with_runs(path: &Path, runs: Option<i64>) -> Result<Study> {
        let bytes = crate::io::read_input(path, "study file", crate::io::MAX_STUDY_BYTES)?;
        // A study file is TOML, which is UTF-8: other bytes are the user's
        // mistake (exit 2), not an I/O failure.
        let text = String::from_utf8(bytes).map_err(|e| {
            Error::Input(format!(
                "{}: not a UTF-8 text file (invalid byte at offset {}): a study file is TOML, in UTF-8",
                path.display(),
                e.utf8_error().valid_up_to()
            ))
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "study".into());
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let mut study = Study::from_text_with_runs(text, &stem, dir, runs)?;
        study
            .inputs
            .insert(0, ("the study file".to_string(), path.to_path_buf()));
        Ok(study)
    }

    /// A study from its TOML `text` (named `default_name` where it has no
    /// `name`; road and EJ files relative to `dir`), with `montecarlo.runs`
    /// replaced by `runs` as [`Study::load_with_runs`] does: the one parse
    /// and validation behind study files and studies built in Python.
    pub fn from_text_with_runs(
        mut text: String,
        default_name: &str,
        dir: &Path,
        runs: Option<i64>,
    ) -> Result<Study> {
        if let Some(runs) = runs {
            check_runs("--runs", runs)?;
            let mut table: toml::Table =
                toml::from_str(&text).map_err(|e| input_err("study file", e))?;
            match table.get_mut("montecarlo") {
                Some(toml::Value::Table(mc)) => {
                    mc.insert("runs".into(), toml::Value::Integer(runs));
                }
                _ => {
                    return Err(Error::invalid(
                        "--runs",
                        runs,
                        "needs a study with a [montecarlo] block",
                    ))
                }
            }
            text = toml::to_string(&table).map_err(|e| Error::Input(format!("internal: {e}")))?;
        }
        Study::parse_in(&text, default_name, dir)
    }

    /// Parses and validates study text; `default_name` is used when the file
    /// has no `name`; road files are relative to the current folder.
    pub fn parse(text: &str, default_name: &str) -> Result<Study> {
        Study::parse_in(text, default_name, Path::new("."))
    }

    /// As [`Study::parse`], with road files relative to `dir`.
    pub fn parse_in(text: &str, default_name: &str, dir: &Path) -> Result<Study> {
        let roads = RoadFiles::new(dir);
        use sha2::Digest;
        let file: StudyFile = toml::from_str(text).map_err(|e| input_err("study file", e))?;
        let hash = format!("{:x}", sha2::Sha256::digest(text.as_bytes()));
        let name = file.name.clone().unwrap_or_else(|| default_name.into());
        check_name(&name)?;
        Params::from_table(&file.base, "base")?;
        let reference_table = file.reference.clone().unwrap_or_else(|| {
            let mut t = toml::Table::new();
            t.insert("severity".into(), toml::Value::Float(0.0));
            t.insert("damage".into(), toml::Value::String("none".into()));
            t
        });
        Params::from_table(&reference_table, "reference")?;

        let axes = sweep::axes(&file.sweep)?;
        let cases = sweep::cases(&file.case, &file.sweep)?;
        let total = sweep::count(&axes, cases.len())?;

        let montecarlo = match &file.montecarlo {
            None => None,
            Some(mc) => Some(validate_mc(mc)?),
        };
        let output = file.output.clone();
        let channels = output::channels(&output, &file.sweep)?;

        let t = &file.transform;
        let transform = transform::validate(t)?;

        let axis_names: Vec<String> = axes.iter().map(|(k, _)| k.clone()).collect();
        let mut scenarios = Vec::with_capacity(total);
        for point in sweep::points(&file.base, &cases, &axes) {
            let (label, case) = point.case;
            let mut table = point.table;
            let case_variability = table.remove("variability");
            let variability = match (&montecarlo, &case_variability) {
                (None, Some(_)) => {
                    return Err(Error::invalid(
                        format!("case {label:?}.variability"),
                        "(table)",
                        "needs a [montecarlo] block",
                    ))
                }
                (None, None) => super::variability::VariabilityPlan::default(),
                (Some(m), None) => m.variability.clone(),
                (Some(m), Some(v)) => {
                    let key = format!("case {label:?}.variability");
                    let over = super::variability::case_spec(v, &key)?;
                    let spec = m.variability_spec.overlay(&over)?;
                    super::variability::validate(&spec, m.speed_jitter).map_err(|e| match e {
                        Error::Invalid {
                            name,
                            value,
                            allowed,
                        } => Error::Invalid {
                            name: format!("{name} (case {label:?})"),
                            value,
                            allowed,
                        },
                        other => other,
                    })?
                }
            };
            let n = scenarios.len();
            let name_of = |k: &str| -> String {
                if file.sweep.contains_key(k) {
                    format!("sweep.{k} (scenario s{n:04})")
                } else if case.contains_key(k) {
                    format!("case {label:?}.{k}")
                } else {
                    format!("base.{k}")
                }
            };
            let params = Params::from_table(&table, "scenario")?;
            let test = params.resolve(&name_of, &roads)?;
            let mut rtable = table.clone();
            for (k, v) in &reference_table {
                rtable.insert(k.clone(), v.clone());
            }
            let rparams = Params::from_table(&rtable, "reference")?;
            let ref_name_of = |k: &str| -> String {
                if reference_table.contains_key(k) {
                    format!("reference.{k}")
                } else {
                    name_of(k)
                }
            };
            let reference = rparams.resolve(&ref_name_of, &roads)?;
            let varies = montecarlo
                .as_ref()
                .is_some_and(|m| m.has_noise() || variability.any());
            let paired = montecarlo
                .as_ref()
                .is_some_and(|m| m.pairing == super::Pairing::Paired);
            if paired && !varies {
                return Err(Error::invalid(
                    "montecarlo.snr-db",
                    "missing",
                    format!(
                        "a paired study needs noise (snr-db or noise-rms), speed-jitter or a variability source{}: without either the healthy-vs-healthy reference distribution is identically zero",
                        if label.is_empty() { String::new() } else { format!(" (case {label:?})") }
                    ),
                ));
            }
            if variability.wander.on()
                && (test.crossing.road.class.is_none() || reference.crossing.road.class.is_none())
            {
                return Err(Error::invalid(
                    "montecarlo.variability.wander",
                    variability.wander.pass.max(variability.wander.campaign),
                    format!(
                        "needs a synthetic road class A..H{}: a smooth road, a road file or a shape is one track with nothing beside it",
                        if label.is_empty() { String::new() } else { format!(" (case {label:?})") }
                    ),
                ));
            }
            if let Some(t) = &variability.traffic {
                check_traffic(t, &variability, &test, &reference, label)?;
            }
            if montecarlo.is_some() && !varies && test.crossing.road.class.is_none() {
                let (key, value) = match &params.road_file {
                    Some(f) => ("road-file", f.clone()),
                    None => (
                        "road",
                        params.road.clone().unwrap_or_else(|| "smooth".into()),
                    ),
                };
                return Err(Error::invalid(
                    name_of(key),
                    value,
                    "a [montecarlo] block needs a road class A..H, measurement noise or speed jitter (realisations of a smooth road, or of a road from file, are otherwise all the same)",
                ));
            }
            scenarios.push(Scenario {
                index: n,
                id: format!("s{n:04}"),
                case: label.clone(),
                swept: point.swept,
                swept_num: point.swept_num,
                params,
                test,
                reference,
                variability,
            });
        }
        Ok(Study {
            name,
            description: file.description,
            hash,
            source: text.to_string(),
            axes: axis_names,
            has_cases: !file.case.is_empty(),
            scenarios,
            montecarlo,
            kernel: transform.kernel,
            frequencies: transform.frequencies,
            explicit_scales: transform.explicit_scales,
            normalize: t.normalize,
            band_hz: t.band_hz,
            channels,
            output,
            inputs: roads
                .read()
                .into_iter()
                .map(|p| ("a road file or EJ table of the study".to_string(), p))
                .collect(),
        })
    }

    /// Scales (samples) at sampling rate `fs` (Hz), in row order.
    pub fn scales(&self, fs: f64) -> Vec<f64> {
        match &self.explicit_scales {
            Some(s) => s.clone(),
            None => self
                .frequencies
                .iter()
                .map(|&f| self.kernel.frequency_to_scale(f, fs))
                .collect(),
        }
    }

    /// Highest transform frequency (Hz) at sampling rate `fs` (Hz).
    pub fn max_frequency(&self, fs: f64) -> f64 {
        self.scales(fs)
            .iter()
            .map(|&s| self.kernel.scale_to_frequency(s, fs))
            .fold(0.0, f64::max)
    }

    /// The contact-point reconstruction's low-pass corner (Hz) at `fs`:
    /// [`crate::physics::contact_point::CUTOFF_OVER_FMAX`] × the highest
    /// transform frequency, at most 0.45·fs.
    pub fn contact_cutoff_hz(&self, fs: f64) -> f64 {
        crate::physics::contact_point::cutoff_hz(self.max_frequency(fs), fs)
    }

    /// The apparent profiles' high-pass cut (cycles/m) for a scenario of
    /// nominal speed `speed` (m/s) sampled at `fs` (Hz):
    /// `output.profile-highpass`, or half the lowest transform frequency
    /// at that speed (the transform runs over the position grid, where a
    /// frequency f in Hz at the nominal speed c is the wavenumber f/c).
    pub fn profile_cut(&self, speed: f64, fs: f64) -> f64 {
        self.output.profile_highpass.unwrap_or_else(|| {
            let f_min = self
                .scales(fs)
                .iter()
                .map(|&s| self.kernel.scale_to_frequency(s, fs))
                .fold(f64::INFINITY, f64::min);
            crate::physics::apparent_profile::default_cut(f_min, speed)
        })
    }

    /// The Monte-Carlo tests, passes-major, then channel, then indicator:
    /// test `t = (k·channels + c)·indicators + i`.
    pub fn mc_tests(&self) -> Vec<crate::study::results::McTest> {
        let Some(m) = &self.montecarlo else {
            return Vec::new();
        };
        let mut v = Vec::new();
        for (ki, &k) in m.passes.iter().enumerate() {
            for (c, ch) in self.channels.iter().enumerate() {
                for &ind in &m.indicators {
                    v.push(crate::study::results::McTest {
                        channel: ch.name(),
                        channel_index: c,
                        indicator: ind,
                        passes_index: ki,
                        passes: k,
                    });
                }
            }
        }
        v
    }

    /// What the simulate stage delivers for this study.
    pub fn signal_plan(&self) -> crate::study::signals::SignalPlan {
        crate::study::signals::SignalPlan {
            channels: self.channels.clone(),
            noise: self.montecarlo.as_ref().and_then(|m| {
                m.snr_db
                    .map(crate::study::signals::Noise::SnrDb)
                    .or(m.noise_rms.map(crate::study::signals::Noise::Rms))
            }),
        }
    }

    /// Number of crossings the study simulates.
    pub fn crossings(&self) -> usize {
        self.scenarios.len() * self.crossings_per_scenario()
    }

    /// Crossings per scenario: 2, or 4 × K per Monte-Carlo run (two
    /// independent healthy references, the damaged and the healthy test,
    /// each K passes).
    pub fn crossings_per_scenario(&self) -> usize {
        match &self.montecarlo {
            None => 2,
            Some(mc) => 4 * mc.max_passes() * mc.runs,
        }
    }
}

/// Other traffic must fit the passes: constant speed (a pass whose speed
/// changes runs on the modal solver alone), and every other vehicle at or
/// before the entry when the record starts (the bridge starts at rest), for
/// the fastest pass the speed draws allow (clamped at 3σ).
fn check_traffic(
    t: &super::variability::OtherTraffic,
    v: &super::variability::VariabilityPlan,
    test: &super::CrossingSetup,
    reference: &super::CrossingSetup,
    label: &str,
) -> Result<()> {
    let case = if label.is_empty() {
        String::new()
    } else {
        format!(" (case {label:?})")
    };
    if v.speed_change.on() {
        return Err(Error::invalid(
            "montecarlo.variability.traffic",
            t.probability,
            format!("cannot be combined with speed-change{case}: a pass with other traffic runs at constant speed"),
        ));
    }
    for setup in [test, reference] {
        let c = setup.crossing.speed;
        let fastest = c + 3.0 * (v.speed_jitter + v.speed_campaign);
        let mut spec = setup.crossing.clone();
        spec.speed = fastest;
        let lead = t.speed.unwrap_or(c) * spec.approach_length() / fastest;
        if t.gap.1 > lead {
            return Err(Error::invalid(
                "montecarlo.variability.traffic-gap",
                format!("[{}, {}]", t.gap.0, t.gap.1),
                format!(
                    "max must be <= {lead:.3} m{case}: the other vehicle must be at or before the entry when the record starts (its speed x the approach time, {:.3} m of approach at up to {fastest} m/s); lengthen the approach or put it behind",
                    spec.approach_length()
                ),
            ));
        }
    }
    Ok(())
}
