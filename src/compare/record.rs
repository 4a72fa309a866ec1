//! Reading measured records: CSV (header row) or `.npy` files holding a
//! time base, the vehicle's motion and the axle channels, converted to SI
//! and checked before any work. Every refusal names the file and the row or
//! channel; all are [`Error::Input`] / [`Error::Invalid`] (exit code 2).

use std::path::{Path, PathBuf};

use crate::csv::parse_csv;
use crate::dsp::interp;
use crate::error::{num, Error, Result};

/// Standard gravity (m/s²), the `g` of records in g.
pub const G0: f64 = 9.80665;
/// Most records of one role (baseline or current).
pub const MAX_RECORDS: usize = 500;
/// Most samples (rows) of one record.
pub const MAX_ROWS: usize = 10_000_000;
/// Largest record file read (bytes).
pub const MAX_FILE_BYTES: u64 = 1 << 30;
/// A step longer than this multiple of the record's median step is a gap.
pub const GAP_FACTOR: f64 = 1.5;

/// Units of the acceleration channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Units {
    /// m/s².
    MetresPerSecond2,
    /// Standard gravities (× 9.80665 m/s²).
    G,
}

impl Units {
    /// Parses `m/s2` (also `m/s^2`, `m/s²`) or `g`; `key` names the field.
    pub fn parse(s: &str, key: &str) -> Result<Self> {
        match s.trim() {
            "m/s2" | "m/s^2" | "m/s²" => Ok(Units::MetresPerSecond2),
            "g" => Ok(Units::G),
            other => Err(Error::invalid(key, other, "must be m/s2 or g")),
        }
    }

    /// The factor to m/s².
    pub fn to_si(self) -> f64 {
        match self {
            Units::MetresPerSecond2 => 1.0,
            Units::G => G0,
        }
    }

    /// Its spelling.
    pub fn name(self) -> &'static str {
        match self {
            Units::MetresPerSecond2 => "m/s2",
            Units::G => "g",
        }
    }
}

/// Where a record's time comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum TimeBase {
    /// A time column (s).
    Column(String),
    /// Sample index at a fixed rate (Hz): t = row / fs.
    Rate(f64),
}

/// How the vehicle's front-axle position along the bridge is known.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// A column of front-axle position (m from the bridge's left support).
    Position(String),
    /// A column of speed (m/s), integrated (trapezoid) from the record's entry time.
    Speed(String),
    /// Entry and exit times of the front axle per record, constant speed
    /// between them (an assumption, stated in the outputs).
    EntryExit,
}

/// One acceleration channel to read.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    /// Column name (without a unit tag).
    pub name: String,
    /// Distance of the channel's axle behind the front axle (m).
    pub axle_offset_m: f64,
}

/// What the columns of every record are.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Time base.
    pub time: TimeBase,
    /// Motion.
    pub motion: Motion,
    /// Acceleration channels.
    pub channels: Vec<ChannelSpec>,
    /// Units of the channels.
    pub units: Units,
}

/// Fastest vehicle a record may describe (m/s, 360 km/h, as
/// `physics::limits::SPEED_RANGE`): a speed column or entry and exit times
/// beyond it are a mistake, and would blow the position grid up.
pub const MAX_SPEED: f64 = crate::physics::limits::SPEED_RANGE.1;
/// Slowest constant speed entry and exit times may give (m/s).
pub const MIN_SPEED: f64 = crate::physics::limits::SPEED_RANGE.0;

/// One record file and, where the layout needs them, its front axle's
/// entry and exit times (s, on the record's clock).
#[derive(Debug, Clone, PartialEq)]
pub struct RecordFile {
    /// The file.
    pub path: PathBuf,
    /// Front-axle entry time (s).
    pub entry_s: Option<f64>,
    /// Front-axle exit time (s), front axle at the far support.
    pub exit_s: Option<f64>,
}

impl RecordFile {
    /// Parses `FILE[@ENTRY[:EXIT]]` (times in s on the record's clock); the
    /// last `@` separates the times. `key` names the option in errors.
    pub fn parse(s: &str, key: &str) -> Result<Self> {
        let Some((file, times)) = s.rsplit_once('@') else {
            return Ok(RecordFile {
                path: PathBuf::from(s),
                entry_s: None,
                exit_s: None,
            });
        };
        let bad = || Error::invalid(key, s, "must be FILE, FILE@ENTRY or FILE@ENTRY:EXIT (s)");
        let num = |v: &str| -> Result<f64> {
            let x: f64 = v.trim().parse().map_err(|_| bad())?;
            if x.is_finite() {
                Ok(x)
            } else {
                Err(bad())
            }
        };
        let (entry, exit) = match times.split_once(':') {
            Some((a, b)) => (num(a)?, Some(num(b)?)),
            None => (num(times)?, None),
        };
        if let Some(x) = exit {
            if x <= entry {
                return Err(Error::invalid(key, s, "EXIT must be after ENTRY"));
            }
        }
        Ok(RecordFile {
            path: PathBuf::from(file),
            entry_s: Some(entry),
            exit_s: exit,
        })
    }
}

/// A record read and converted: times (s, strictly increasing, no gaps),
/// front-axle position (m, non-decreasing), channels (m/s²).
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The file, for messages.
    pub name: String,
    /// Time of each sample (s, the record's clock).
    pub t: Vec<f64>,
    /// Front-axle position at each sample (m from the left support).
    pub x_front: Vec<f64>,
    /// One signal per layout channel (m/s²).
    pub channels: Vec<Vec<f64>>,
    /// Sampling rate (Hz): 1 / the median step.
    pub fs: f64,
}

/// Splits a header name into (name, unit tag): `axle1_acc [g]` → (`axle1_acc`, `g`).
fn split_unit(h: &str) -> (String, Option<String>) {
    let h = h.trim();
    if let Some(open) = h.rfind('[') {
        if h.ends_with(']') {
            return (
                h[..open].trim().to_string(),
                Some(h[open + 1..h.len() - 1].trim().to_string()),
            );
        }
    }
    (h.to_string(), None)
}

/// The columns a layout reads, in order: time (if a column), the motion
/// column (if any), the channels. `.npy` records hold exactly these.
pub fn columns_of(layout: &Layout) -> Vec<String> {
    let mut c = Vec::new();
    if let TimeBase::Column(n) = &layout.time {
        c.push(n.clone());
    }
    match &layout.motion {
        Motion::Position(n) | Motion::Speed(n) => c.push(n.clone()),
        Motion::EntryExit => {}
    }
    c.extend(layout.channels.iter().map(|ch| ch.name.clone()));
    c
}

/// Reads the raw columns of a file (CSV or `.npy`), checking units tags in
/// a CSV header against `layout.units`.
fn read_columns(file: &Path, layout: &Layout) -> Result<Vec<Vec<f64>>> {
    let name = file.display().to_string();
    let bytes = crate::io::read_input(file, "record", MAX_FILE_BYTES)?;
    let want = columns_of(layout);
    let is_npy = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    if is_npy {
        let npy = npyz::NpyFile::new(&bytes[..])
            .map_err(|e| Error::Input(format!("{name}: not a .npy file: {e}")))?;
        let shape: Vec<u64> = npy.shape().to_vec();
        if shape.len() != 2 || shape[1] as usize != want.len() {
            return Err(Error::Input(format!(
                "{name}: a .npy record must be a 2-D array [rows × {}] with the columns {}; found shape {shape:?}",
                want.len(),
                want.join(", ")
            )));
        }
        if npy.order() != npyz::Order::C {
            return Err(Error::Input(format!(
                "{name}: a .npy record must be C-ordered (fortran_order = False)"
            )));
        }
        let rows = shape[0] as usize;
        if rows > MAX_ROWS {
            return Err(Error::Input(format!(
                "{name}: {rows} rows is more than the {MAX_ROWS} a record may have"
            )));
        }
        let descr = npy.dtype().descr();
        let flat: Vec<f64> = if descr.contains("f8") {
            npy.into_vec::<f64>()
        } else if descr.contains("f4") {
            npy.into_vec::<f32>()
                .map(|v| v.into_iter().map(f64::from).collect())
        } else {
            return Err(Error::Input(format!(
                "{name}: dtype {descr} is not float64 or float32"
            )));
        }
        .map_err(|e| Error::Input(format!("{name}: {e}")))?;
        let ncol = want.len();
        let mut cols = vec![Vec::with_capacity(rows); ncol];
        for (k, v) in flat.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::Input(format!(
                    "{name}: row {}: column {} '{}' is not a finite number",
                    k / ncol + 1,
                    k % ncol + 1,
                    want[k % ncol]
                )));
            }
            cols[k % ncol].push(*v);
        }
        return Ok(cols);
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        Error::Input(format!(
            "{name}: a CSV record is UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })?;
    let header_line = text
        .trim_start_matches('\u{feff}')
        .lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("");
    let header: Vec<(String, Option<String>, String)> = header_line
        .split(',')
        .map(|h| {
            let raw = h.trim().trim_matches('"').to_string();
            let (n, u) = split_unit(&raw);
            (n, u, raw)
        })
        .collect();
    let mut select = Vec::new();
    for w in &want {
        let Some((_, unit, raw)) = header.iter().find(|(n, _, _)| n == w) else {
            let names: Vec<&str> = header.iter().map(|h| h.0.as_str()).collect();
            return Err(Error::Input(format!(
                "{name}: no column '{w}' (columns: {})",
                names.join(", ")
            )));
        };
        if let (Some(u), true) = (unit, layout.channels.iter().any(|c| &c.name == w)) {
            let given = Units::parse(u, "unit").map_err(|_| {
                Error::Input(format!(
                    "{name}: channel '{w}': unit [{u}] is not m/s2 or g"
                ))
            })?;
            if given != layout.units {
                return Err(Error::Input(format!(
                    "{name}: channel '{w}' is in {} but the records are read as {} (--units): mixed units are refused",
                    given.name(),
                    layout.units.name()
                )));
            }
        }
        select.push(raw.clone());
    }
    let lines = text.lines().filter(|l| !l.trim().is_empty()).count();
    if lines > MAX_ROWS + 1 {
        return Err(Error::Input(format!(
            "{name}: {} rows is more than the {MAX_ROWS} a record may have",
            lines - 1
        )));
    }
    Ok(parse_csv(&text, &name, &select)?.columns)
}

/// Reads and checks one record: strictly increasing time without gaps, a
/// sampling rate of at least `2·f_max` (Hz), a front-axle position that never
/// decreases, and the channels in `layout.units`, converted to m/s².
/// `span_m` (m) turns entry and exit times into positions.
pub fn read(file: &RecordFile, layout: &Layout, f_max: f64, span_m: f64) -> Result<Record> {
    let name = file.path.display().to_string();
    let mut cols = read_columns(&file.path, layout)?.into_iter();
    let rows = cols.as_slice().first().map_or(0, |c| c.len());
    if rows < 8 {
        return Err(Error::Input(format!(
            "{name}: {rows} rows: a record needs at least 8"
        )));
    }
    let t: Vec<f64> = match &layout.time {
        TimeBase::Column(_) => cols.next().expect("time column"),
        TimeBase::Rate(fs) => (0..rows).map(|k| k as f64 / fs).collect(),
    };
    if let Err(k) = interp::check_increasing(&t) {
        return Err(Error::Input(format!(
            "{name}: row {}: time {} s is not after the previous row's {} s (time must increase)",
            k + 1,
            t[k],
            t[k - 1]
        )));
    }
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    if let Some(k) = t.windows(2).position(|w| w[1] - w[0] > GAP_FACTOR * median) {
        return Err(Error::Input(format!(
            "{name}: rows {}–{}: a gap of {} s in time ({} s to {} s; the median step is {median} s)",
            k + 1,
            k + 2,
            t[k + 1] - t[k],
            t[k],
            t[k + 1]
        )));
    }
    let fs = 1.0 / median;
    if fs < 2.0 * f_max {
        return Err(Error::Input(format!(
            "{name}: sampling rate {fs} Hz is below twice the highest frequency asked for (2 × {f_max} Hz)"
        )));
    }
    let span_needed = |what: &str| {
        Error::Input(format!(
            "{name}: the {what} needs the record's front-axle entry time: give the file as {name}@ENTRY[:EXIT] (s)"
        ))
    };
    let x_front: Vec<f64> = match &layout.motion {
        Motion::Position(col) => {
            let x = cols.next().expect("position column");
            if let Some(k) = x.windows(2).position(|w| w[1] < w[0]) {
                return Err(Error::Input(format!(
                    "{name}: row {}: position '{col}' decreases ({} m after {} m): the vehicle must drive forwards",
                    k + 2,
                    x[k + 1],
                    x[k]
                )));
            }
            x
        }
        Motion::Speed(col) => {
            let v = cols.next().expect("speed column");
            if let Some(k) = v.iter().position(|&s| s <= 0.0) {
                return Err(Error::Input(format!(
                    "{name}: row {}: speed '{col}' is {} m/s: it must be > 0",
                    k + 1,
                    v[k]
                )));
            }
            if let Some(k) = v.iter().position(|&s| s.is_nan() || s > MAX_SPEED) {
                return Err(Error::Input(format!(
                    "{name}: row {}: speed '{col}' is {} m/s: it must be at most {MAX_SPEED} m/s (360 km/h)",
                    k + 1,
                    num(v[k])
                )));
            }
            let entry = file.entry_s.ok_or_else(|| span_needed("speed channel"))?;
            let mut x = vec![0.0; rows];
            for k in 1..rows {
                x[k] = x[k - 1] + 0.5 * (v[k] + v[k - 1]) * (t[k] - t[k - 1]);
            }
            let x_entry = interp::linear(&t, &x, entry);
            x.iter_mut().for_each(|v| *v -= x_entry);
            x
        }
        Motion::EntryExit => {
            let entry = file
                .entry_s
                .ok_or_else(|| span_needed("layout (no position or speed channel)"))?;
            let exit = file.exit_s.ok_or_else(|| {
                Error::Input(format!(
                    "{name}: without a position or speed channel the record needs its entry and exit times: give it as {name}@ENTRY:EXIT (s)"
                ))
            })?;
            // Constant speed span / (exit − entry) between entry and exit:
            // a vehicle's (at most 360 km/h), so that the times cannot put
            // the positions out of f64's range or the grid out of bounds.
            let speed = span_m / (exit - entry);
            if !(MIN_SPEED..=MAX_SPEED).contains(&speed) {
                return Err(Error::invalid(
                    format!("{name}@ENTRY:EXIT"),
                    format!("{name}@{}:{}", num(entry), num(exit)),
                    format!(
                        "the front-axle speed span / (EXIT − ENTRY) = {speed:e} m/s must be {MIN_SPEED} to \
                         {MAX_SPEED} m/s: EXIT − ENTRY {} to {} s for the {span_m} m span",
                        span_m / MAX_SPEED,
                        span_m / MIN_SPEED
                    ),
                ));
            }
            // Times far off the record's clock are a mistake (a record that
            // stops short of the exit by a sample or two is legitimate).
            let (t0, t1) = (t[0], t[rows - 1]);
            let (lo, hi) = (t0 - (t1 - t0), t1 + (t1 - t0));
            if !(entry >= lo && exit <= hi) {
                return Err(Error::invalid(
                    format!("{name}@ENTRY:EXIT"),
                    format!("{name}@{}:{}", num(entry), num(exit)),
                    format!(
                        "the entry and exit times must lie near the record's clock ({t0} to {t1} s): within {lo} to {hi} s"
                    ),
                ));
            }
            t.iter()
                .map(|&s| span_m * (s - entry) / (exit - entry))
                .collect()
        }
    };
    if let Some(k) = x_front.iter().position(|x| !x.is_finite()) {
        return Err(Error::Input(format!(
            "{name}: row {}: the front-axle position is {} m: positions must be finite",
            k + 1,
            x_front[k]
        )));
    }
    let mut channels = Vec::with_capacity(layout.channels.len());
    for _ in &layout.channels {
        let c = cols.next().expect("channel column");
        channels.push(c.into_iter().map(|v| v * layout.units.to_si()).collect());
    }
    Ok(Record {
        name,
        t,
        x_front,
        channels,
        fs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_file_specs_parse() {
        let r = RecordFile::parse("a@b.csv@1.5:9", "--current").unwrap();
        assert_eq!(r.path, PathBuf::from("a@b.csv"));
        assert_eq!((r.entry_s, r.exit_s), (Some(1.5), Some(9.0)));
        assert_eq!(RecordFile::parse("x.csv", "k").unwrap().entry_s, None);
        assert!(RecordFile::parse("x.csv@3:1", "--current").is_err());
        assert!(RecordFile::parse("x.csv@q", "--current")
            .unwrap_err()
            .to_string()
            .contains("--current"));
        assert_eq!(split_unit("a [g]"), ("a".into(), Some("g".into())));
        assert_eq!(split_unit("a"), ("a".into(), None));
    }
}
