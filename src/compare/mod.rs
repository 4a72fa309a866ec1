//! `driveby compare`: measured crossings in, the same ΔW maps and
//! indicators as a simulated study out.
//!
//! Pipeline (docs/compare.md has the worked example):
//! 1. [`record`]: read each record (CSV or `.npy`), check it (time strictly
//!    increasing, no gaps, rate ≥ 2·f_max, units, forward motion) and
//!    convert it to m/s².
//! 2. [`align`]: remove the offset (mean or 1 g), anti-alias filter and
//!    resample **in time** to the common rate, cut to the bridge window with
//!    its margins.
//! 3. With a vehicle model (`--vehicle`): the contact-point accelerations
//!    of its wheels reconstructed from the aligned axle channels
//!    ([`crate::physics::contact_point`]; in time, so a speed that varies
//!    within the crossing does not matter), channels `contact1`, `contact2`…
//! 4. Transform in time, normalised as the studies do (each measured signal
//!    divided by its standard deviation over the bridge, [`window_std`]; a
//!    contact channel by the baseline's mean of it), through
//!    [`crate::study::transform`].
//! 5. Carry each map onto the common front-axle position grid
//!    ([`align::map_to_grid`]) covering the bridge, `[0, span + vehicle
//!    length]`, one grid point per common sample at the mean speed.
//! 6. [`maps`]: the baseline's mean map and crossing-to-crossing spread;
//!    ΔW of each current crossing and of the current mean against the
//!    baseline mean; z-scores against the spread; indicators by
//!    [`crate::study::indicators::compute`]; with two contact channels the
//!    location is the two-wheel one, [`indicators::joint_location`], on the
//!    position grid.
//!
//! Nothing here writes files except [`output::write`], which stages every
//! output and commits them together.

pub mod align;
pub mod locked;
pub mod maps;
pub mod output;
pub mod profile;
pub mod record;
pub mod synth;

use std::ops::Range;

use crate::cwt::maps::{peak_abs, scale_band};
use crate::cwt::KernelSpec;
use crate::error::{Error, Result};
use crate::physics::contact_point;
use crate::physics::vehicle::Vehicle;
use crate::study::indicators::{self, Indicators, MapGeometry};
use crate::study::reduce::contact_band_rule;
use crate::study::transform::{BackendChoice, Transformer};
use align::{Aligned, Offset, Window};
use record::{Layout, RecordFile, MAX_RECORDS};

/// Largest position grid (points).
pub const MAX_GRID: usize = 1_000_000;
/// Largest total of map values held at once (f32): 2 GiB.
pub const MAX_MAP_VALUES: usize = 1 << 29;

/// Everything `driveby compare` needs, validated by [`CompareSpec::check`].
#[derive(Debug, Clone)]
pub struct CompareSpec {
    /// What the records' columns are.
    pub layout: Layout,
    /// Healthy crossings.
    pub baseline: Vec<RecordFile>,
    /// Crossings to judge.
    pub current: Vec<RecordFile>,
    /// Span L (m).
    pub span_m: f64,
    /// Front-to-rear axle distance (m): the window ends when the rear axle leaves.
    pub vehicle_length_m: f64,
    /// Margin before entry (m).
    pub margin_before_m: f64,
    /// Margin after the rear axle leaves (m).
    pub margin_after_m: f64,
    /// Common sampling rate (Hz).
    pub rate_hz: f64,
    /// Wavelet and precision.
    pub kernel: KernelSpec,
    /// Pseudo-frequencies of the rows (Hz).
    pub frequencies_hz: Vec<f64>,
    /// Band (Hz) of the band indicators; `None`: every row.
    pub band_hz: Option<[f64; 2]>,
    /// Offset removed from every channel.
    pub offset: Offset,
    /// Floor of the spread, as a fraction of the RMS of the baseline mean map.
    pub spread_floor: f64,
    /// Transform backend.
    pub backend: BackendChoice,
    /// The vehicle's model, for the contact-point channels (its axles are
    /// the layout's channels, in order); `None`: measured channels only.
    pub vehicle: Option<Vehicle>,
    /// Band (Hz) of the contact-point channels; `None`: [`contact_band_rule`].
    pub contact_band_hz: Option<[f64; 2]>,
    /// The bridge's first natural frequency (Hz), where known: caps the
    /// contact band at half of it.
    pub bridge_hz: Option<f64>,
}

/// Largest distance (m) between a channel's axle offset and the vehicle
/// model's axle it stands for.
pub const AXLE_OFFSET_TOLERANCE_M: f64 = 0.01;

/// Longest `--vehicle-length`, `--margin` or `--margin-after` (m).
pub const MAX_LENGTH_M: f64 = 1000.0;

impl CompareSpec {
    /// Checks counts and ranges (names the option in errors).
    pub fn check(&self) -> Result<()> {
        for (key, files) in [("--baseline", &self.baseline), ("--current", &self.current)] {
            if files.is_empty() || files.len() > MAX_RECORDS {
                return Err(Error::invalid(
                    key,
                    format!("{} records", files.len()),
                    format!("must be 1 to {MAX_RECORDS} records"),
                ));
            }
        }
        let (lo, hi) = crate::physics::limits::SPAN_RANGE;
        crate::error::in_range("--span", self.span_m, lo, hi, "m")?;
        // Lengths along the road: a vehicle, a margin of road before or
        // after the bridge; beyond MAX_LENGTH_M they are mistakes (1e300 m
        // was accepted and met the records' coverage check instead).
        for (key, v) in [
            ("--vehicle-length", self.vehicle_length_m),
            ("--margin", self.margin_before_m),
            ("--margin-after", self.margin_after_m),
        ] {
            crate::error::in_range(key, v, 0.0, MAX_LENGTH_M, "m")?;
        }
        crate::error::in_range("--rate", self.rate_hz, 1.0, 1e4, "Hz")?;
        crate::error::in_range_open("--spread-floor", self.spread_floor, 1e-12, 1.0)?;
        if self.layout.channels.is_empty() {
            return Err(Error::invalid(
                "--channel",
                "none",
                "give at least one channel",
            ));
        }
        for c in &self.layout.channels {
            crate::error::non_negative("--channel (axle offset)", c.axle_offset_m, "m")?;
        }
        let f_max = self.f_max();
        crate::cwt::check_nyquist("--rate", &self.rate_hz.to_string(), f_max, self.rate_hz)?;
        if let Some(f) = self.bridge_hz {
            crate::error::in_range("--bridge-hz", f, 1e-3, 1e4, "Hz")?;
        }
        if let Some(v) = &self.vehicle {
            if v.n_dof == 0 {
                return Err(Error::invalid(
                    "--vehicle",
                    &v.name,
                    "the contact-point channels need a vehicle with dynamics (not a moving force)",
                ));
            }
            let ch = &self.layout.channels;
            if ch.len() != v.axles.len() {
                return Err(Error::invalid(
                    "--channel",
                    format!("{} channels", ch.len()),
                    format!(
                        "with --vehicle {} give one channel per axle ({}), front first",
                        v.name,
                        v.axles.len()
                    ),
                ));
            }
            for (c, a) in ch.iter().zip(&v.axles) {
                if (c.axle_offset_m - a.offset).abs() > AXLE_OFFSET_TOLERANCE_M {
                    return Err(Error::invalid(
                        "--channel",
                        format!("{}:{}", c.name, c.axle_offset_m),
                        format!(
                            "its axle offset must be the vehicle's ({} m behind the front axle, \
                             within {AXLE_OFFSET_TOLERANCE_M} m)",
                            a.offset
                        ),
                    ));
                }
            }
        } else if self.contact_band_hz.is_some() || self.bridge_hz.is_some() {
            return Err(Error::invalid(
                if self.bridge_hz.is_some() {
                    "--bridge-hz"
                } else {
                    "--contact-band-hz"
                },
                "given",
                "applies to the contact-point channels only: give --vehicle",
            ));
        }
        // A channel's axle lies on the vehicle: the window ends when the
        // rear axle (--vehicle-length behind the front) leaves, so an axle
        // further back would leave the bridge after the window ends.
        for c in &self.layout.channels {
            if c.axle_offset_m > self.vehicle_length_m {
                return Err(Error::invalid(
                    "--channel",
                    format!("{}:{}", c.name, crate::error::num(c.axle_offset_m)),
                    format!(
                        "its axle offset must be 0 to --vehicle-length = {} m (the front-to-rear axle distance)",
                        self.vehicle_length_m
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Low-pass corner (Hz) of the contact-point reconstruction.
    pub fn contact_cutoff_hz(&self) -> f64 {
        contact_point::cutoff_hz(self.f_max(), self.rate_hz)
    }

    /// Highest frequency asked for (Hz).
    pub fn f_max(&self) -> f64 {
        self.frequencies_hz.iter().cloned().fold(0.0, f64::max)
    }

    /// The window every record is cut to.
    pub fn window(&self) -> Window {
        Window {
            before_m: self.margin_before_m,
            length_m: self.span_m + self.vehicle_length_m,
            after_m: self.margin_after_m,
        }
    }
}

/// A channel of the maps: a measured one, or a contact point reconstructed
/// from all of them.
#[derive(Debug, Clone, PartialEq)]
pub struct MapChannel {
    /// `axle1_acc` … as in the records, or `contact1` ….
    pub name: String,
    /// Distance of its axle behind the front axle (m).
    pub axle_offset_m: f64,
    /// Rows of its band.
    pub band: Range<usize>,
    /// Its band (Hz).
    pub band_hz: [f64; 2],
    /// Reconstructed with the vehicle's model (not a record's column).
    pub derived: bool,
    /// A position-locked axle ([`locked`]).
    pub locked: bool,
    /// Made and transformed on the position grid: the locked axles and the
    /// apparent profiles ([`profile`]).
    pub on_grid: bool,
}

/// A record after reading and alignment, with its map on the grid.
#[derive(Debug, Clone)]
pub struct Crossing {
    /// The file.
    pub name: String,
    /// Input sampling rate (Hz).
    pub fs_in: f64,
    /// The aligned record.
    pub aligned: Aligned,
    /// Per map channel ([`CompareResult::channels`]): the map on the
    /// position grid, `[rows × grid]`.
    pub maps: Vec<Vec<f32>>,
}

/// The common axes of the maps.
#[derive(Debug, Clone)]
pub struct Axes {
    /// Front-axle position of grid point 0 (m): always 0, the entry.
    pub x0_m: f64,
    /// Grid step (m): mean speed / common rate.
    pub dx_m: f64,
    /// Grid points.
    pub n: usize,
    /// Scales (samples at the common rate), one per row.
    pub scales: Vec<f64>,
    /// The rows' pseudo-frequencies (Hz).
    pub frequencies_hz: Vec<f64>,
    /// Common rate (Hz).
    pub fs: f64,
    /// Bridge span (m): locations are clamped to [0, span].
    pub span_m: f64,
}

impl Axes {
    /// The grid's front-axle positions (m).
    pub fn grid(&self) -> Vec<f64> {
        (0..self.n)
            .map(|j| self.x0_m + j as f64 * self.dx_m)
            .collect()
    }

    /// Geometry for [`indicators::compute`] on a grid map of channel `ch`
    /// (its axle `ch.axle_offset_m` behind the front axle): grid sample `j`
    /// stands for time `j / fs` at the nominal speed `dx·fs`, so positions
    /// come out as `j·dx` (front axle) and `j·dx − offset` (the channel's
    /// axle), and the rows' frequencies stay those of the temporal scales.
    pub fn geometry(&self, kernel: KernelSpec, ch: &MapChannel) -> MapGeometry<'_> {
        MapGeometry {
            kernel,
            scales: &self.scales,
            n: self.n,
            fs: self.fs,
            speed: self.dx_m * self.fs,
            axle_offset: ch.axle_offset_m - self.x0_m,
            band: ch.band.clone(),
            span: self.span_m,
        }
    }
}

/// One comparison: a ΔW map against the baseline mean, its z-scores and indicators.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// `current_1` …, or `current_mean`.
    pub name: String,
    /// The records it is made of.
    pub records: Vec<String>,
    /// Channel index in [`CompareResult::channels`].
    pub channel: usize,
    /// ΔW `[rows × grid]`.
    pub delta: Vec<f32>,
    /// z-scores `[rows × grid]` (≥ 2 baseline records).
    pub z: Option<Vec<f32>>,
    /// Indicators of ΔW.
    pub indicators: Indicators,
    /// max |z| (NaN without z).
    pub max_abs_z: f64,
    /// Indicators of the z-score map (the same rules on |z| instead of |ΔW|).
    pub z_indicators: Option<Indicators>,
}

/// What `driveby compare` computed.
#[derive(Debug, Clone)]
pub struct CompareResult {
    /// The axes.
    pub axes: Axes,
    /// The map channels: the layout's, then the contact points.
    pub channels: Vec<MapChannel>,
    /// Baseline crossings.
    pub baseline: Vec<Crossing>,
    /// Current crossings.
    pub current: Vec<Crossing>,
    /// Per channel: baseline mean map and its spread (floored).
    pub baseline_stats: Vec<maps::MeanSpread>,
    /// The comparisons, per current crossing then the current mean, each per channel.
    pub comparisons: Vec<Comparison>,
}

/// Population standard deviation (numpy `std`, ddof = 0) of the samples of
/// `s` whose front-axle position lies on the bridge, `[0, length_m]`: the
/// studies normalise the signal of the crossing itself, so the margins do
/// not change the scale.
pub fn window_std(s: &[f64], x_front: &[f64], length_m: f64) -> f64 {
    let on: Vec<f64> = s
        .iter()
        .zip(x_front)
        .filter(|(_, &x)| (0.0..=length_m).contains(&x))
        .map(|(&v, _)| v)
        .collect();
    let n = on.len() as f64;
    let mean = on.iter().sum::<f64>() / n;
    (on.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt()
}

/// A record read: its name, input rate (Hz), alignment to the window, and
/// with a vehicle model its alignment from the lead-in on (the locked
/// channels').
type Read = (String, f64, Aligned, Option<Aligned>);

/// A record's derived signals and every map channel's standard deviation
/// over the bridge.
struct Prepared {
    contact: Vec<Vec<f64>>,
    locked: Vec<Vec<f64>>,
    profiles: Vec<Vec<f64>>,
    std: Vec<f64>,
}

/// Reads, aligns, transforms and compares (no files written).
pub fn compare(spec: &CompareSpec) -> Result<CompareResult> {
    spec.check()?;
    let f_max = spec.f_max();
    let window = spec.window();
    let read_all = |files: &[RecordFile]| -> Result<Vec<(String, f64, Aligned)>> {
        files
            .iter()
            .map(|f| {
                let rec = record::read(f, &spec.layout, f_max, spec.span_m)?;
                let a = align::align(&rec, spec.rate_hz, &window, spec.offset)?;
                if a.mean_speed.is_nan() || a.mean_speed > record::MAX_SPEED {
                    return Err(Error::Input(format!(
                        "{}: the front axle crosses at a mean {:e} m/s: at most {} m/s (360 km/h); check the record's time and position columns (or --sample-rate)",
                        rec.name,
                        a.mean_speed,
                        record::MAX_SPEED
                    )));
                }
                Ok((rec.name, rec.fs, a))
            })
            .collect()
    };
    let base_read = read_all(&spec.baseline)?;
    let cur_read = read_all(&spec.current)?;
    let all = base_read.len() + cur_read.len();
    let mean_speed = base_read
        .iter()
        .chain(&cur_read)
        .map(|(_, _, a)| a.mean_speed)
        .sum::<f64>()
        / all as f64;
    let dx = mean_speed / spec.rate_hz;
    let n = (window.length_m / dx).round() as usize + 1;
    let rows = spec.frequencies_hz.len();
    if !(crate::physics::crossing::MIN_SAMPLES..=MAX_GRID).contains(&n) {
        return Err(Error::Unsupported(format!(
            "the position grid would have {n} points (span + vehicle length {} m at {dx} m): \
             it must have {} to {MAX_GRID}",
            window.length_m,
            crate::physics::crossing::MIN_SAMPLES
        )));
    }
    let nch = spec.layout.channels.len();
    let values = (all + 2 * cur_read.len() + 4) * nch * rows * n;
    if values > MAX_MAP_VALUES {
        return Err(Error::Unsupported(format!(
            "{all} records × {nch} channels × {rows} rows × {n} grid points is more than \
             the {MAX_MAP_VALUES} map values driveby compare holds: use fewer records or frequencies"
        )));
    }
    let scales: Vec<f64> = spec
        .frequencies_hz
        .iter()
        .map(|&f| spec.kernel.frequency_to_scale(f, spec.rate_hz))
        .collect();
    let band_rows = |hz: Option<[f64; 2]>, key: &str| -> Result<(Range<usize>, [f64; 2])> {
        Ok(match hz {
            Some([lo, hi]) => (
                scale_band(&spec.kernel, &scales, spec.rate_hz, lo, hi, key)?,
                [lo, hi],
            ),
            None => (0..rows, [0.0, f64::INFINITY]),
        })
    };
    let (band, band_hz) = band_rows(spec.band_hz, "--band-hz")?;
    let mut channels: Vec<MapChannel> = spec
        .layout
        .channels
        .iter()
        .map(|c| MapChannel {
            name: c.name.clone(),
            axle_offset_m: c.axle_offset_m,
            band: band.clone(),
            band_hz,
            derived: false,
            locked: false,
            on_grid: false,
        })
        .collect();
    if let Some(v) = &spec.vehicle {
        // One derived channel per axle: `prefix1`, `prefix2`, ….
        let derived = |name: String, axle_offset_m: f64, band: &Range<usize>, band_hz, kind| {
            let (locked, on_grid) = kind;
            MapChannel {
                name,
                axle_offset_m,
                band: band.clone(),
                band_hz,
                derived: true,
                locked,
                on_grid,
            }
        };
        let per_axle = |prefix: &str, band: &Range<usize>, band_hz: [f64; 2], kind| {
            v.axles
                .iter()
                .enumerate()
                .map(|(i, a)| derived(format!("{prefix}{}", i + 1), a.offset, band, band_hz, kind))
                .collect::<Vec<_>>()
        };
        let hz = spec
            .contact_band_hz
            .or_else(|| contact_band_rule(&v.frequencies_hz(), spec.bridge_hz));
        let (contact_band, contact_hz) = band_rows(hz, "--contact-band-hz")?;
        channels.extend(per_axle(
            "contact",
            &contact_band,
            contact_hz,
            (false, false),
        ));
        // The position-locked axles, in the measured channels' band: they
        // are weighted as the axles are.
        channels.extend(per_axle("locked", &band, band_hz, (true, true)));
        // The apparent profiles and their residual (in the rear wheel's
        // position, as the studies'), in the measured channels' band.
        channels.extend(per_axle("profile", &band, band_hz, (false, true)));
        if v.axles.len() == 2 {
            channels.push(derived(
                "profile_residual".into(),
                v.wheelbase(),
                &band,
                band_hz,
                (false, true),
            ));
        }
    }
    let nch = channels.len();
    let values = (all + 2 * cur_read.len() + 4) * nch * rows * n;
    if values > MAX_MAP_VALUES {
        return Err(Error::Unsupported(format!(
            "{all} records × {nch} channels × {rows} rows × {n} grid points is more than \
             the {MAX_MAP_VALUES} map values driveby compare holds: use fewer records or frequencies"
        )));
    }
    // With a vehicle model: each record aligned over all of it (up to
    // locked::MAX_LEAD_M before and after the window), its first sample on
    // a grid point, for the locked channels. The file is read again rather
    // than held since the first reading: a record may be up to 1 GiB.
    let lead_align = |files: &[RecordFile], v: Vec<(String, f64, Aligned)>| -> Result<Vec<Read>> {
        files
            .iter()
            .zip(v)
            .map(|(f, (name, fs, a))| {
                let lead = match spec.vehicle {
                    Some(_) => {
                        let rec = record::read(f, &spec.layout, f_max, spec.span_m)?;
                        let w = locked::whole_window(&rec.x_front, &window, dx);
                        Some(align::align(&rec, spec.rate_hz, &w, spec.offset)?)
                    }
                    None => None,
                };
                Ok((name, fs, a, lead))
            })
            .collect()
    };
    let base = lead_align(&spec.baseline, base_read)?;
    let cur = lead_align(&spec.current, cur_read)?;
    let axes = Axes {
        x0_m: 0.0,
        dx_m: dx,
        n,
        frequencies_hz: spec.frequencies_hz.clone(),
        scales,
        fs: spec.rate_hz,
        span_m: spec.span_m,
    };
    let grid = axes.grid();
    // Every map channel's signal (m/s²) of every record: the measured ones,
    // then the contact points reconstructed from them (in time), then the
    // locked axles (on the grid).
    let cutoff = spec.contact_cutoff_hz();
    // Per record: the contact points and locked axles reconstructed from
    // its measured channels (none without a vehicle model), and every map
    // channel's standard deviation over the bridge, each computed once.
    // The apparent profiles' high-pass (cycles/m), the studies' rule at the
    // comparison's mean speed.
    let profile_cut = crate::physics::apparent_profile::default_cut(
        spec.frequencies_hz
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
        mean_speed,
    );
    let prepare = |(name, _, a, lead): &Read| -> Result<Prepared> {
        let (contact, locked, profiles) = match (&spec.vehicle, lead) {
            (Some(v), Some(lead)) => {
                let slices: Vec<&[f64]> = a.signals.iter().map(|x| x.as_slice()).collect();
                let contact = contact_point::contact_point_response(v, &slices, a.fs, cutoff)
                    .map_err(|e| Error::Input(format!("{name}: contact points: {e}")))?;
                let locked = locked::locked_on_grid(v, lead, cutoff, dx, n)
                    .map_err(|e| Error::Input(format!("{name}: locked axles: {e}")))?;
                let profiles = profile::profiles_on_grid(v, a, cutoff, dx, n, profile_cut)
                    .map_err(|e| Error::Input(format!("{name}: apparent profiles: {e}")))?;
                (contact, locked, profiles)
            }
            _ => (Vec::new(), Vec::new(), Vec::new()),
        };
        let std = a
            .signals
            .iter()
            .chain(&contact)
            .map(|s| window_std(s, &a.x_front, window.length_m))
            .chain(
                locked
                    .iter()
                    .chain(&profiles)
                    .map(|s| window_std(s, &grid, window.length_m)),
            )
            .collect();
        Ok(Prepared {
            contact,
            locked,
            profiles,
            std,
        })
    };
    let prepare_all = |v: &[Read]| -> Result<Vec<Prepared>> { v.iter().map(prepare).collect() };
    let base_prep = prepare_all(&base)?;
    let cur_prep = prepare_all(&cur)?;
    // Normalisation: a measured channel by its own standard deviation over
    // the bridge (the studies' rule); a derived channel by the baseline's
    // mean of it, one scale for every record (each by its own would carry
    // the change of its level into ΔW; the studies scale by the reference's).
    let common: Vec<f64> = (0..nch)
        .map(|c| base_prep.iter().map(|p| p.std[c]).sum::<f64>() / base_prep.len() as f64)
        .collect();
    let mut transformer = Transformer::new(spec.backend)?;
    let mut to_maps = |v: Vec<Read>, prep: Vec<Prepared>| -> Result<Vec<Crossing>> {
        v.into_iter()
            .zip(prep)
            .map(|((name, fs_in, aligned, _), p)| {
                let mut maps = Vec::with_capacity(nch);
                let in_time = aligned.signals.iter().chain(&p.contact);
                for (c, s) in in_time.chain(&p.locked).chain(&p.profiles).enumerate() {
                    let sd = if channels[c].derived { common[c] } else { p.std[c] };
                    if sd.is_nan() || sd <= 0.0 {
                        return Err(Error::Input(format!(
                            "{name}: channel '{}' is constant over the bridge: it cannot be normalised",
                            channels[c].name
                        )));
                    }
                    let x: Vec<f32> = s.iter().map(|&v| (v / sd) as f32).collect();
                    let len = x.len();
                    let mut w = vec![0.0f32; rows * len];
                    transformer
                        .transform(spec.kernel, len, &axes.scales, &x, false, &mut w)
                        .map_err(|e| {
                            Error::Input(format!("{name}: channel '{}': {e}", channels[c].name))
                        })?;
                    // A locked axle or a profile is on the grid already: grid
                    // sample j is time j/fs at the nominal speed dx·fs.
                    maps.push(if channels[c].on_grid {
                        w
                    } else {
                        align::map_to_grid(&w, rows, &aligned, &grid)
                    });
                }
                Ok(Crossing {
                    name,
                    fs_in,
                    aligned,
                    maps,
                })
            })
            .collect()
    };
    let baseline = to_maps(base, base_prep)?;
    let current = to_maps(cur, cur_prep)?;
    let mut baseline_stats = Vec::with_capacity(nch);
    let mut comparisons = Vec::new();
    let mut per_channel = Vec::with_capacity(nch);
    for c in 0..nch {
        let b: Vec<&[f32]> = baseline.iter().map(|x| x.maps[c].as_slice()).collect();
        let k: Vec<&[f32]> = current.iter().map(|x| x.maps[c].as_slice()).collect();
        let stats = maps::mean_spread(&b, spec.spread_floor);
        let cm = maps::mean_spread(&k, spec.spread_floor).mean;
        per_channel.push((stats, cm));
    }
    let nb = baseline.len() as f64;
    let nc = current.len() as f64;
    let compare_one = |name: String, records: Vec<String>, c: usize, map: &[f64], n_avg: f64| {
        let (stats, _) = &per_channel[c];
        let delta = maps::difference(map, &stats.mean);
        // z against the spread of the difference: a mean of n_avg crossings
        // minus the mean of nb, each crossing with the baseline's spread.
        let z = (baseline.len() >= 2)
            .then(|| maps::z_scores(&delta, &stats.spread, (1.0 / n_avg + 1.0 / nb).sqrt()));
        let max_abs_z = z.as_ref().map_or(f64::NAN, |z| {
            z.iter().fold(0.0f32, |m, v| m.max(v.abs())) as f64
        });
        let geo = axes.geometry(spec.kernel, &channels[c]);
        let indicators = indicators::compute(&delta, &geo);
        let z_indicators = z.as_ref().map(|z| indicators::compute(z, &geo));
        Comparison {
            z_indicators,
            name,
            records,
            channel: c,
            delta,
            z,
            indicators,
            max_abs_z,
        }
    };
    let mut add =
        |name: String, records: Vec<String>, maps_of: &dyn Fn(usize) -> Vec<f64>, n_avg| {
            let first = comparisons.len();
            for c in 0..nch {
                comparisons.push(compare_one(
                    name.clone(),
                    records.clone(),
                    c,
                    &maps_of(c),
                    n_avg,
                ));
            }
            for locked in [false, true] {
                two_wheel_location(&mut comparisons[first..], &channels, &axes, spec, locked);
            }
        };
    for (i, cr) in current.iter().enumerate() {
        add(
            format!("current_{}", i + 1),
            vec![cr.name.clone()],
            &|c| cr.maps[c].iter().map(|&v| v as f64).collect(),
            1.0,
        );
    }
    let names: Vec<String> = current.iter().map(|x| x.name.clone()).collect();
    add(
        "current_mean".into(),
        names,
        &|c| per_channel[c].1.clone(),
        nc,
    );
    for (stats, _) in per_channel {
        baseline_stats.push(stats);
    }
    Ok(CompareResult {
        axes,
        channels,
        baseline,
        current,
        baseline_stats,
        comparisons,
    })
}

/// With the contact points (or, `locked`, the locked axles) of a two-axle
/// vehicle, sets both channels' location (of ΔW and of z) to the two-wheel estimate
/// [`indicators::joint_location`] on the grid: the front wheel's band row at
/// grid point `j`, the rear wheel's at `j + wheelbase/dx` (the rear wheel at
/// the same place), each the row of its own band peak, as in the studies.
fn two_wheel_location(
    group: &mut [Comparison],
    channels: &[MapChannel],
    axes: &Axes,
    spec: &CompareSpec,
    locked: bool,
) {
    let Some(v) = spec.vehicle.as_ref().filter(|v| v.axles.len() == 2) else {
        return;
    };
    let contact: Vec<usize> = (0..channels.len())
        .filter(|&c| {
            let ch = &channels[c];
            ch.derived && ch.locked == locked && (locked || !ch.on_grid)
        })
        .collect();
    let [c1, c2] = contact[..] else {
        return;
    };
    let tau = v.wheelbase() / axes.dx_m;
    let rows = axes.scales.len();
    let n = axes.n;
    // The row of the map's band peak: (its values, its index).
    fn row_of<'a>(m: &'a [f32], rows: usize, n: usize, band: &Range<usize>) -> (&'a [f32], usize) {
        let r = peak_abs(m, rows, n, band.clone()).map_or(band.start, |p| p.scale_index);
        (&m[r * n..(r + 1) * n], r)
    }
    let geo = axes.geometry(spec.kernel, &channels[c1]);
    let joint = |a: &[f32], b: &[f32]| {
        let front = row_of(a, rows, n, &channels[c1].band);
        let rear = row_of(b, rows, n, &channels[c2].band);
        indicators::joint_location(front, rear, tau, &geo)
    };
    let (i1, i2) = (
        group.iter().position(|g| g.channel == c1),
        group.iter().position(|g| g.channel == c2),
    );
    let (Some(i1), Some(i2)) = (i1, i2) else {
        return;
    };
    if let Some(j) = joint(&group[i1].delta, &group[i2].delta) {
        group[i1].indicators.set_location(j);
        group[i2].indicators.set_location(j);
    }
    let zj = match (&group[i1].z, &group[i2].z) {
        (Some(a), Some(b)) => joint(a, b),
        _ => None,
    };
    if let Some(j) = zj {
        for i in [i1, i2] {
            if let Some(zi) = group[i].z_indicators.as_mut() {
                zi.set_location(j);
            }
        }
    }
}
