//! Sink: everything a study writes per scenario — the kept maps of run 0
//! (`.npy`, `.png`), Monte-Carlo histograms and `runs.csv`, and `result.json`
//! (written last: a scenario is finished when it exists) — and the resume
//! state read back from those files: finished scenarios, and for an
//! unfinished Monte-Carlo scenario its `partial.json` (the runs done so far),
//! and for a shard its `part.json` per scenario (its share of the runs). Study-wide tables and the manifest are
//! in [`super::output`], pictures in [`super::plot`]. Every file is atomic.

use std::path::Path;

use super::bound::Bound;
use super::output;
use super::plot;
use super::reduce::{ChannelMaps, JobMaps, ScenarioAcc};
use super::results::ScenarioResult;
use super::spec::{Scenario, Study};
use crate::error::{Error, Result};

/// Finished scenarios on disk whose `result.json` carries the expected hash:
/// per scenario, its stored result, or `None` when it must be computed.
pub fn finished(
    study: &Study,
    scenarios_dir: &Path,
    hashes: &[String],
) -> Vec<Option<ScenarioResult>> {
    study
        .scenarios
        .iter()
        .zip(hashes)
        .map(|(s, h)| {
            let p = scenarios_dir.join(&s.id).join("result.json");
            let text = std::fs::read_to_string(&p).ok()?;
            let mut r = serde_json::from_str::<ScenarioResult>(&text).ok()?;
            if r.hash != *h {
                return None;
            }
            if study.montecarlo.as_ref().is_some_and(|m| m.bound) {
                // Written before result.json: a finished scenario has it.
                let p = scenarios_dir.join(&s.id).join(BOUND);
                let b: Bounds = serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok()?;
                (b.hash == r.hash).then_some(())?;
                r.bounds = b.bounds;
            }
            Some(r)
        })
        .collect()
}

/// The linear bound of a finished Monte-Carlo scenario ([`Bounds`]).
pub const BOUND: &str = "bound.json";

/// What `bound.json` holds: the scenario's hash and its bounds per (channel, K).
#[derive(serde::Serialize, serde::Deserialize)]
struct Bounds {
    hash: String,
    bounds: Vec<Bound>,
}

/// The resume file of an unfinished scenario (its runs so far).
pub const PARTIAL: &str = "partial.json";
/// A shard's finished share of a scenario (its runs of it), read by the merge.
pub const PART: &str = "part.json";

/// What `partial.json` and `part.json` hold: the scenario's hash and its accumulator.
#[derive(serde::Serialize, serde::Deserialize)]
struct Saved {
    hash: String,
    acc: ScenarioAcc,
}

/// The format version of `partial.json` and `part.json` (sealed records,
/// [`crate::io::sealed`]).
pub const ACC_FORMAT: u32 = 1;

/// Saves a scenario's accumulator into `dir/file` ([`PARTIAL`] or [`PART`]),
/// sealed with its format version and content digest.
pub fn write_acc(dir: &Path, file: &str, hash: &str, acc: &ScenarioAcc) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    crate::io::sealed::write(
        &dir.join(file),
        ACC_FORMAT,
        &Saved {
            hash: hash.to_string(),
            acc: acc.clone(),
        },
        false,
    )
}

/// The accumulator saved in `dir/file`: `Ok(None)` where there is none or
/// it is of another scenario hash (stale), `Err` saying why where it is
/// damaged ([`crate::io::sealed::read`]).
pub fn read_acc(
    dir: &Path,
    file: &str,
    hash: &str,
) -> std::result::Result<Option<ScenarioAcc>, String> {
    let saved: Option<Saved> = crate::io::sealed::read(&dir.join(file), ACC_FORMAT)?;
    Ok(saved.filter(|p| p.hash == hash).map(|p| p.acc))
}

/// Removes `dir/file` if it exists.
pub fn remove(dir: &Path, file: &str) -> Result<()> {
    match std::fs::remove_file(dir.join(file)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::io(dir.join(file), e)),
        _ => Ok(()),
    }
}

/// The axes of a scenario's maps, written beside them by [`write_maps`].
pub const MAPS_AXES: &str = "maps.json";

/// The format of [`MAPS_AXES`]: raised when a field changes meaning or is removed.
pub const MAPS_AXES_FORMAT: u32 = 1;

/// The map files [`write_maps`] writes, by name.
fn is_map_file(name: &str) -> bool {
    name == MAPS_AXES
        || ["dw-", "w-reference-", "w-test-"]
            .iter()
            .any(|p| name.starts_with(p))
            && (name.ends_with(".npy") || name.ends_with(".png"))
}

/// Copies the map files of `from` (a shard's scenario folder) into `to`,
/// byte for byte and atomically, in name order; returns how many.
pub fn copy_maps(from: &Path, to: &Path) -> Result<usize> {
    let mut names: Vec<String> = match std::fs::read_dir(from) {
        Ok(rd) => rd
            .filter_map(|e| e.ok())
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| is_map_file(n))
            .collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(Error::io(from, e)),
    };
    names.sort();
    if !names.is_empty() {
        std::fs::create_dir_all(to).map_err(|e| Error::io(to, e))?;
    }
    for n in &names {
        let bytes = std::fs::read(from.join(n)).map_err(|e| Error::io(from.join(n), e))?;
        crate::io::write_atomic(&to.join(n), |w| {
            use std::io::Write;
            w.write_all(&bytes)
        })?;
    }
    Ok(names.len())
}

/// Writes the maps a study keeps of one run (`dw-<channel>`, and with
/// `coefficient-maps` `w-reference-…`/`w-test-…`), as `.npy` and, with
/// `pictures`, `.png`, into `dir`, and their axes into [`MAPS_AXES`].
pub fn write_maps(study: &Study, s: &Scenario, dir: &Path, maps: &JobMaps) -> Result<()> {
    let kept = |m: &&ChannelMaps| m.test.diff.is_some() || m.test.coefficients.is_some();
    if !maps.channels.iter().any(|m| kept(&m)) {
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let (scales, n, ns) = (&maps.scales[..], maps.n, maps.scales.len());
    let fs = s.test.crossing.fs;
    write_map_axes(study, s, dir, maps, &kept)?;
    for m in maps.channels.iter().filter(kept) {
        let mut files: Vec<(&str, &[f32], bool)> = Vec::new();
        if let Some(d) = &m.test.diff {
            files.push(("dw", d, true));
        }
        if let Some((wr, wt)) = &m.test.coefficients {
            files.push(("w-reference", wr, false));
            files.push(("w-test", wt, false));
        }
        for (kind, data, is_diff) in files {
            let stem = format!("{}-{}", kind, m.channel.name());
            let npy = dir.join(format!("{stem}.npy"));
            crate::io::write_npy(&npy, &[ns, n], data)?;
            if !study.output.pictures {
                continue;
            }
            let what = if is_diff {
                "|ΔW|"
            } else if kind == "w-reference" {
                "|W| reference"
            } else {
                "|W|"
            };
            let title = format!("{} {}: {} of {}", study.name, s.id, what, m.channel.name());
            let ind = &m.indicators;
            // The marker draws the channel's location estimate (the column
            // its summary row names in `location_estimate`).
            let estimate = m.channel.location_estimate();
            let marker_label = format!("{} (summary.csv)", estimate.column());
            plot::map_png(
                &dir.join(format!("{stem}.png")),
                &plot::MapPicture {
                    data,
                    scales,
                    kernel: study.kernel,
                    n,
                    fs,
                    speed: s.test.crossing.speed,
                    axle_offset: m.axle_offset,
                    by_position: study.output.x_axis == "position",
                    title: &title,
                    subtitle: &s.label(),
                    element: s.test.beam.damaged_element_range(),
                    marker: match estimate.of_map(ind) {
                        Some(x) if is_diff && s.test.beam.damage.is_some() => {
                            Some((x, ind.band_peak_position_m - m.axle_offset))
                        }
                        _ => None,
                    },
                    marker_label: &marker_label,
                },
            )?;
        }
    }
    Ok(())
}

/// [`MAPS_AXES`]: what each map file of the scenario holds and its axes, in
/// `compare.json`'s words (`grid`, `rows.scales_samples`,
/// `rows.frequencies_hz`), so that a reader needs no file-name rules.
fn write_map_axes(
    study: &Study,
    s: &Scenario,
    dir: &Path,
    maps: &JobMaps,
    kept: &dyn Fn(&&ChannelMaps) -> bool,
) -> Result<()> {
    let fs = s.test.crossing.fs;
    let speed = s.test.crossing.speed;
    let mut files: Vec<serde_json::Value> = Vec::new();
    for m in maps.channels.iter().filter(kept) {
        let mut kinds = Vec::new();
        if m.test.diff.is_some() {
            kinds.push((
                "dw",
                "ΔW = W(test) − W(reference): the transform of the difference of the normalised signals",
            ));
        }
        if m.test.coefficients.is_some() {
            kinds.push(("w-reference", "W of the reference crossing"));
            kinds.push(("w-test", "W of the tested crossing"));
        }
        for (kind, what) in kinds {
            let file = format!("{}-{}.npy", kind, m.channel.name());
            // A later K's map of the same channel replaces the file, as here.
            files.retain(|f| f["file"] != file.as_str());
            files.push(serde_json::json!({
                "file": file,
                "kind": kind,
                "holds": what,
                "channel": m.channel.name(),
                "axle_offset_m": m.axle_offset,
                "passes": m.passes,
                "shape": [maps.scales.len(), maps.n],
                "dtype": "float32",
            }));
        }
    }
    let json = serde_json::json!({
        "format_version": MAPS_AXES_FORMAT,
        "scenario": s.id,
        "label": s.label(),
        "grid": {
            "quantity": "time (s) from the front axle's entry onto the bridge",
            "t0_s": 0.0,
            "dt_s": 1.0 / fs,
            "n": maps.n,
            "fs_hz": fs,
            "speed_m_s": speed,
            "position": "front-axle position x = speed_m_s · t (m from the entry); a channel's axle is axle_offset_m behind it",
        },
        "rows": {
            "scales_samples": maps.scales,
            "frequencies_hz": maps
                .scales
                .iter()
                .map(|&a| study.kernel.scale_to_frequency(a, fs))
                .collect::<Vec<_>>(),
        },
        "wavelet": study.kernel.wavelet.name(),
        "precision": study.kernel.precision.get(),
        "maps": files,
    });
    crate::io::write_atomic(&dir.join(MAPS_AXES), |w| {
        use std::io::Write;
        let text = serde_json::to_string_pretty(&json).expect("JSON of plain values");
        writeln!(w, "{text}")
    })
}

/// Writes a finished scenario into `dir`: Monte-Carlo histograms and
/// `runs.csv`, then `result.json`, which marks it finished.
pub fn write_scenario(
    study: &Study,
    s: &Scenario,
    dir: &Path,
    acc: &ScenarioAcc,
    res: &ScenarioResult,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    if let Some(plan) = &study.montecarlo {
        // One histogram per channel: its first indicator at the largest K
        // (the headline test of summary.csv).
        let tests = study.mc_tests();
        for (c, ch) in study.channels.iter().enumerate() {
            let Some(t) = tests
                .iter()
                .rposition(|t| t.channel_index == c && t.indicator == plan.indicators[0])
            else {
                continue;
            };
            let st = &res.montecarlo[t].stats;
            if study.output.pictures {
                plot::histogram_png(
                    &dir.join(format!("histogram-{}.png", ch.name())),
                    &acc.h0[t],
                    &acc.h1[t],
                    st.threshold,
                    &format!(
                        "{} {}: {} {}, K = {}",
                        study.name,
                        s.id,
                        plan.indicators[0],
                        ch.name(),
                        tests[t].passes
                    ),
                    &format!(
                        "{}; PD {:.3} [{:.3}, {:.3}] at PFA {} (held out {:.3}), AUC {:.3} [{:.3}, {:.3}]",
                        s.label(),
                        st.pd,
                        st.pd_lo,
                        st.pd_hi,
                        plan.false_alarm,
                        st.pfa,
                        st.auc,
                        st.auc_lo,
                        st.auc_hi
                    ),
                )?;
            }
        }
        output::write_runs_csv(
            &dir.join("runs.csv"),
            study,
            &acc.seeds,
            &acc.h0,
            &acc.h1,
            &acc.loc,
        )?;
        if output::draws_passes(study, s) {
            output::write_passes_csv(&dir.join("passes.csv"), study, s.index, acc.seeds.len())?;
        }
    }
    if study.montecarlo.as_ref().is_some_and(|m| m.bound) {
        let doc = Bounds {
            hash: res.hash.clone(),
            bounds: res.bounds.clone(),
        };
        let json = serde_json::to_string_pretty(&doc)
            .map_err(|e| Error::Input(format!("internal: {e}")))?;
        crate::io::write_atomic(&dir.join(BOUND), |w| {
            use std::io::Write;
            w.write_all(json.as_bytes())
        })?;
    }
    let json =
        serde_json::to_string_pretty(res).map_err(|e| Error::Input(format!("internal: {e}")))?;
    let path = dir.join("result.json");
    crate::io::write_atomic(&path, |w| {
        use std::io::Write;
        w.write_all(json.as_bytes())
    })?;
    // The scenario is finished: its partial state is no longer needed.
    remove(dir, PARTIAL)
}
