//! The outputs of `driveby compare`, staged and committed as one set
//! ([`crate::io::commit`]; a failure leaves the folder as it was):
//!
//! * `summary.csv`: one row per comparison (`current_1` …, `current_mean`)
//!   and channel: `comparison,channel,records`, then every map indicator of
//!   the study table ([`Indicator::MAP`], same names and units as a study's
//!   `summary.csv`), then `max_abs_z` and `z_location_m` (the
//!   `location_m` rule — envelope peak, or two-wheel on the contact
//!   channels — on the z-score map);
//! * `maps/<comparison>_<channel>.npy`: ΔW `[rows × grid]` (f32), and
//!   `….z.npy` its z-scores (≥ 2 baseline records);
//!   `maps/baseline_mean_<channel>.npy`, `maps/baseline_spread_<channel>.npy`;
//! * `compare.json`: the axes (grid, scales, frequencies, band), the
//!   settings and every record's rate, entry time and speeds;
//! * `pictures/current_mean_<channel>.png` (|ΔW| by the channel's axle
//!   position in m) and `….z.png` (|z|), each marked (magenta) at its own
//!   location estimate.

use std::io::Write;
use std::path::Path;

use super::{CompareResult, CompareSpec, Crossing};
use crate::error::{Error, Result};
use crate::io::commit::{Commit, Staging};
use crate::io::{stage_npy, OutputSet};
use crate::study::indicators::Indicator;
use crate::study::lock::{DirLock, LOCK_FILE};
use crate::study::plot::{map_png_labelled, MapPicture};

/// The format version of `compare.json`: raised when a field changes
/// meaning or is removed.
pub const FORMAT: u32 = 1;

/// A channel name as a file-name part.
fn file_part(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The `summary.csv` text.
pub fn summary_csv(r: &CompareResult) -> String {
    let mut head = vec!["comparison", "channel", "records"];
    head.extend(Indicator::MAP.iter().map(|i| i.column()));
    head.push("max_abs_z");
    head.push("z_location_m");
    let mut s = head.join(",") + "\n";
    for c in &r.comparisons {
        let mut row = vec![
            c.name.clone(),
            r.channels[c.channel].name.clone(),
            c.records.len().to_string(),
        ];
        for i in Indicator::MAP {
            row.push(
                i.of_map(&c.indicators)
                    .map_or(String::new(), |v| v.to_string()),
            );
        }
        row.push(if c.max_abs_z.is_nan() {
            String::new()
        } else {
            c.max_abs_z.to_string()
        });
        row.push(
            c.z_indicators
                .map_or(String::new(), |z| z.location_m.to_string()),
        );
        s += &(row.join(",") + "\n");
    }
    s
}

fn record_json(role: &str, c: &Crossing) -> serde_json::Value {
    serde_json::json!({
        "role": role,
        "file": c.name,
        "fs_in_hz": c.fs_in,
        "entry_s": c.aligned.entry_s,
        "samples_at_common_rate": c.aligned.x_front.len(),
        "mean_speed_m_s": c.aligned.mean_speed,
        "speed_min_m_s": c.aligned.speed_range.0,
        "speed_max_m_s": c.aligned.speed_range.1,
    })
}

/// The records, as (what, path): the inputs no output may replace.
fn inputs(spec: &CompareSpec) -> Vec<(String, std::path::PathBuf)> {
    spec.baseline
        .iter()
        .map(|f| ("--baseline record".to_string(), f.path.clone()))
        .chain(
            spec.current
                .iter()
                .map(|f| ("--current record".to_string(), f.path.clone())),
        )
        .collect()
}

/// Refuses, before any record is read, a record inside `dir` at a name
/// compare writes (`maps/`, `pictures/`, `summary.csv`, `compare.json`);
/// [`write`] checks every target again at its commit, by inode too.
pub fn refuse_inputs(spec: &CompareSpec, dir: &Path) -> Result<()> {
    crate::io::commit::refuse_inputs_at(dir, &inputs(spec), &is_compare_output)
}

/// Whether `compare` writes a file at `rel` in its output folder.
fn is_compare_output(rel: &Path) -> bool {
    let mut parts = rel.components();
    let first = parts.next().and_then(|c| c.as_os_str().to_str());
    match (first, parts.next()) {
        (Some(f), Some(_)) => ["maps", "pictures", crate::io::commit::STAGING_DIR].contains(&f),
        (Some(f), None) => ["summary.csv", "compare.json", LOCK_FILE].contains(&f),
        _ => false,
    }
}

/// Writes every output of `r` into `dir` (created if missing) as one set
/// ([`crate::io::commit`]): staged, then committed with `compare.json` as
/// its record, replacing the earlier comparison's files; a failure leaves
/// `dir` as it was.
pub fn write(spec: &CompareSpec, r: &CompareResult, dir: &Path) -> Result<()> {
    let inputs = inputs(spec);
    // Two channels whose names differ only where a file name cannot hold
    // them (`a.b`, `a_b`) would write the same maps.
    for (i, a) in r.channels.iter().enumerate() {
        if let Some(b) = r.channels[..i]
            .iter()
            .find(|b| file_part(&b.name) == file_part(&a.name))
        {
            return Err(Error::invalid(
                "--channel",
                &a.name,
                format!(
                    "writes the same map files as channel {} (maps/…_{}.npy): name channels with letters, digits, '-' and '_' so that they differ",
                    b.name,
                    file_part(&a.name)
                ),
            ));
        }
    }
    crate::io::commit::refuse_inputs_at(dir, &inputs, &is_compare_output)?;
    let created = !dir.exists();
    let lock = DirLock::acquire(dir, &[])?;
    let staging = Staging::open(dir)?;
    let result = staging.clear().and_then(|()| {
        let json = stage(spec, r, staging.root())?;
        let commit = Commit {
            record: "compare.json",
            kept: Vec::new(),
            earlier: crate::io::commit::listed(dir, "compare.json"),
            inputs: inputs.clone(),
            hidden: &[],
        };
        staging.commit(commit, |files| {
            let mut json = json;
            json["files"] = serde_json::json!(files);
            let text = serde_json::to_string_pretty(&json).expect("json");
            crate::io::write_atomic(&staging.root().join("compare.json"), |w| {
                w.write_all(text.as_bytes())
            })
        })
    });
    if result.is_err() {
        let _ = staging.clear();
    }
    drop(lock);
    if result.is_err() && created {
        let _ = std::fs::remove_dir(dir);
    }
    result
}

/// Writes every output but the record into the staging folder `root`;
/// returns the record (`compare.json`) to write once the set's files are
/// known.
fn stage(spec: &CompareSpec, r: &CompareResult, root: &Path) -> Result<serde_json::Value> {
    let maps_dir = root.join("maps");
    let pics = root.join("pictures");
    for d in [root, &maps_dir, &pics] {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
    }
    let mut set = OutputSet::default();
    let a = &r.axes;
    let shape = [a.scales.len(), a.n];
    let summary = summary_csv(r);
    set.stage(&root.join("summary.csv"), |w| {
        w.write_all(summary.as_bytes())
    })?;
    for (c, st) in r.baseline_stats.iter().enumerate() {
        let ch = file_part(&r.channels[c].name);
        let mean: Vec<f32> = st.mean.iter().map(|&v| v as f32).collect();
        let spread: Vec<f32> = st.spread.iter().map(|&v| v as f32).collect();
        stage_npy(
            &mut set,
            &maps_dir.join(format!("baseline_mean_{ch}.npy")),
            &shape,
            &mean,
        )?;
        stage_npy(
            &mut set,
            &maps_dir.join(format!("baseline_spread_{ch}.npy")),
            &shape,
            &spread,
        )?;
    }
    for c in &r.comparisons {
        let chs = &r.channels[c.channel];
        let ch = file_part(&chs.name);
        let stem = format!("{}_{ch}", c.name);
        stage_npy(
            &mut set,
            &maps_dir.join(format!("{stem}.npy")),
            &shape,
            &c.delta,
        )?;
        if let Some(z) = &c.z {
            stage_npy(&mut set, &maps_dir.join(format!("{stem}.z.npy")), &shape, z)?;
        }
        if c.name != "current_mean" {
            continue;
        }
        let geo = a.geometry(spec.kernel, chs);
        let subtitle = format!(
            "mean of {} current vs mean of {} baseline crossings, {} ({} m span)",
            r.current.len(),
            r.baseline.len(),
            chs.name,
            spec.span_m
        );
        let mut pictures = vec![(
            stem.clone(),
            &c.delta,
            "|ΔW|",
            "ΔW: current mean − baseline mean",
            c.indicators,
        )];
        if let (Some(z), Some(zi)) = (&c.z, c.z_indicators) {
            pictures.push((
                format!("{stem}.z"),
                z,
                "|z|",
                "z-score of the current mean against the baseline spread",
                zi,
            ));
        }
        for (file, data, label, title, ind) in pictures {
            let p = MapPicture {
                data,
                scales: &a.scales,
                kernel: spec.kernel,
                n: a.n,
                fs: a.fs,
                speed: geo.speed,
                axle_offset: geo.axle_offset,
                by_position: true,
                title,
                subtitle: &subtitle,
                element: None,
                marker: Some((ind.location_m, ind.band_peak_position_m)),
                marker_label: if file.ends_with(".z") {
                    "z_location_m (summary.csv)"
                } else {
                    "location_m (summary.csv)"
                },
            };
            map_png_labelled(&pics.join(format!("{file}.png")), &p, label)?;
        }
    }
    let records: Vec<serde_json::Value> = r
        .baseline
        .iter()
        .map(|c| record_json("baseline", c))
        .chain(r.current.iter().map(|c| record_json("current", c)))
        .collect();
    let json = serde_json::json!({
        "format_version": FORMAT,
        "grid": {
            "quantity": "front-axle position (m from the left support)",
            "x0_m": a.x0_m, "dx_m": a.dx_m, "n": a.n,
            "note": "time columns of summary.csv are grid positions divided by the mean speed dx·fs (s from entry)",
        },
        "rows": { "scales_samples": a.scales, "frequencies_hz": a.frequencies_hz,
                  "band_rows_note": "per channel, under channels" },
        "fs_hz": a.fs,
        "wavelet": spec.kernel.wavelet.name(),
        "precision": spec.kernel.precision.get(),
        "span_m": spec.span_m,
        "vehicle_length_m": spec.vehicle_length_m,
        "margin_before_m": spec.margin_before_m,
        "margin_after_m": spec.margin_after_m,
        "offset": spec.offset.name(),
        "units": spec.layout.units.name(),
        "normalize": "each cut signal divided by its population standard deviation, as the studies",
        "spread_floor_relative": spec.spread_floor,
        "spread_floor": r.baseline_stats.iter().map(|s| s.floor).collect::<Vec<_>>(),
        "z": "z = ΔW / (spread · √(1/n + 1/n_baseline)), n = 1 per crossing, n_current for the mean; needs >= 2 baseline records",
        "channels": r.channels.iter().map(|c| serde_json::json!({
            "name": c.name, "axle_offset_m": c.axle_offset_m,
            "band_rows": [c.band.start, c.band.end], "band_hz": [Some(c.band_hz[0]), c.band_hz[1].is_finite().then_some(c.band_hz[1])],
            "derived": c.derived,
            "locked": c.locked,
            "on_grid": c.on_grid,
        })).collect::<Vec<_>>(),
        "vehicle": spec.vehicle.as_ref().map(|v| serde_json::json!({
            "name": v.name,
            "axle_offsets_m": v.axles.iter().map(|a| a.offset).collect::<Vec<_>>(),
            "frequencies_hz": v.frequencies_hz(),
            "contact_cutoff_hz": spec.contact_cutoff_hz(),
            "contact_point": "A_c = W(f) H(w)^-1 A per FFT bin of the mirror-extended aligned record (docs/detection.md); W = 1 to the cutoff, raised cosine to 0 at 1.5 x",
            "normalize": "each contact channel divided by the baseline records' mean standard deviation of it over the bridge",
            "location": "two-wheel joint envelope sqrt(e1(x) e2(x)) of the contact channels' band-peak rows",
        })),
        "bridge_hz": spec.bridge_hz,
        "interpolators": {
            "resampling_and_rows_to_position": "Kaiser-windowed sinc (beta 8, 16 zero crossings, cutoff 0.9 x the lower Nyquist frequency): error < 2e-4 of the amplitude below 0.75 x cutoff, gain < 2e-4 above 1.25 x cutoff",
            "position_time": "piecewise linear, error <= h^2/8 max|x''|",
        },
        "records": records,
    });
    set.commit()?;
    Ok(json)
}
