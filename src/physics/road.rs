//! Road profiles: smooth, ISO 8608 classes A–H synthesised from a seed
//! (MODEL.md §5), samples read from a file, or a deterministic shape for
//! verification (a step, a ramp, a sine; [`RoadShape`]).
//!
//! A synthetic road is a function of (class, seed, n_min, n_max) and the
//! position x alone, with x = 0 at the bridge entry: a sum of cosines
//! `r(x) = Σ_k A_k cos(2π n_k x + φ_k)` on the harmonics `n_k = k/L_p` of one
//! fixed period `L_p = max(2/n_min, 200 m)`, anchored at x = 0 and repeating
//! over long approaches. Speed, approach, vehicle and record length do not
//! enter, so one seed is one road. It is evaluated over one period on a fine
//! grid by an inverse real FFT (with its exact slope), then read by cubic
//! Hermite interpolation. `A_k² / 2` is the integral of `G_d(n)` over the
//! harmonic's band, so the profile's variance equals the closed form `∫ G_d dn`.
//!
//! The profile is one track of an isotropic road surface (Dodds & Robson
//! 1973, J. Sound Vib. 31(2); Kamash & Robson 1978, J. Sound Vib. 57(1)):
//! harmonic k is a plane wave `A_k cos(2π (n_k x + m_k y) + φ_k)` whose
//! lateral wavenumber `m_k = n_k u_k` is drawn from the isotropic surface's
//! conditional density `p(u) = (1 + u²)^{-3/2} / 2` (u = s/√(1 − s²), s
//! uniform on (−1, 1)), from a ChaCha stream of its own. So the track at
//! lateral offset y ([`RoadSpec::track`], m) has exactly the class PSD at
//! every y, and two tracks Δy apart have, over the ensemble, the isotropic
//! cross-spectrum of an n⁻² class, `G(n, Δy)/G(n) = ρ K₁(ρ)`, ρ = 2π n Δy.
//! The surface's 2-D spectrum is the isotropic κ⁻³ one on the strip
//! n_min ≤ |n_x| ≤ n_max with the lateral wavenumber unbounded: that strip
//! is the low-n limit an n⁻² class needs in two dimensions (an annulus
//! κ ≥ n_min would leak variance below n_min into every track). The track
//! at y = 0 is the single-track road, bit for bit (no lateral draw is made).
//! The tyre's width, which averages the surface across its contact patch,
//! is not modelled.
//!
//! A road from file (`x_m, r_m`, any increasing spacing) is read by a C¹
//! cubic Hermite interpolant; reading it outside its samples is an error
//! ([`RoadProfile::require`]) and yields NaN, never a frozen value.

use std::path::Path;
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{positive, Error, Result};

/// Reference spatial frequency n0 (cycle/m) of ISO 8608.
pub const N0: f64 = 0.1;
/// Waviness exponent w of ISO 8608.
pub const WAVINESS: f64 = 2.0;
/// Default lowest spatial frequency (cycle/m).
pub const DEFAULT_N_MIN: f64 = 0.01;
/// Default highest spatial frequency (cycle/m).
pub const DEFAULT_N_MAX: f64 = 10.0;

/// ISO 8608 roughness class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum RoadClass {
    /// Very good.
    A,
    /// Good.
    B,
    /// Average.
    C,
    /// Poor.
    D,
    /// Very poor.
    E,
    /// F.
    F,
    /// G.
    G,
    /// H.
    H,
}

impl RoadClass {
    /// Geometric-mean G_d(n0) of the class (m³).
    pub fn gd_n0(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }

    /// The class's letter.
    pub fn letter(self) -> char {
        (b'A' + self as u8) as char
    }

    /// Parses `A`…`H` (case-insensitive).
    pub fn parse(s: &str, field: &str) -> Result<Self> {
        const ALL: [RoadClass; 8] = [
            RoadClass::A,
            RoadClass::B,
            RoadClass::C,
            RoadClass::D,
            RoadClass::E,
            RoadClass::F,
            RoadClass::G,
            RoadClass::H,
        ];
        let up = s.trim().to_ascii_uppercase();
        ALL.into_iter()
            .find(|c| up.len() == 1 && up.starts_with(c.letter()))
            .ok_or_else(|| Error::invalid(field, s, ROAD_CHOICES))
    }
}

/// What a road may be, for messages.
pub const ROAD_CHOICES: &str =
    "must be smooth, an ISO 8608 class A..H, step:X:H, ramp:X1:X2:H or sine:WAVELENGTH:AMPLITUDE (m)";

/// Largest height or amplitude of a road shape (m).
pub const MAX_SHAPE_HEIGHT: f64 = 1.0;
/// Wavelength range of a sine road (m): 1 cm to 10 km.
pub const SINE_WAVELENGTH_RANGE: (f64, f64) = (0.01, 1e4);
/// Largest |position| of a step or ramp (m, from the bridge entry).
pub const MAX_SHAPE_POSITION: f64 = 1e5;

/// A deterministic road for verification, x from the bridge entry (m),
/// r upwards (m), flat (r = 0) where not stated otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RoadShape {
    /// r = 0 for x < `at`, `height` from there on (slope 0: the rate term of
    /// an ideal step is a Dirac pulse, which the damper does not see).
    Step {
        /// Position of the step (m).
        at: f64,
        /// Height (m; negative: a drop).
        height: f64,
    },
    /// r rising linearly from 0 at `from` to `height` at `to`, constant after.
    Ramp {
        /// Start (m).
        from: f64,
        /// End (m).
        to: f64,
        /// Height at the end (m).
        height: f64,
    },
    /// r = `amplitude` · sin(2π x / `wavelength`) everywhere.
    Sine {
        /// Wavelength (m).
        wavelength: f64,
        /// Amplitude (m).
        amplitude: f64,
    },
}

impl RoadShape {
    /// Parses `step:X:H`, `ramp:X1:X2:H` or `sine:WAVELENGTH:AMPLITUDE`
    /// (m); `None` for any other text (a class or `smooth`).
    pub fn parse(s: &str, field: &str) -> Result<Option<Self>> {
        let t = s.trim();
        let Some((kind, rest)) = t.split_once(':') else {
            return Ok(None);
        };
        let nums: Vec<f64> = rest
            .split(':')
            .map(|p| p.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| Error::invalid(field, s, ROAD_CHOICES))?;
        let shape = match (kind.trim(), nums.as_slice()) {
            ("step", &[at, height]) => RoadShape::Step { at, height },
            ("ramp", &[from, to, height]) => RoadShape::Ramp { from, to, height },
            ("sine", &[wavelength, amplitude]) => RoadShape::Sine {
                wavelength,
                amplitude,
            },
            _ => return Err(Error::invalid(field, s, ROAD_CHOICES)),
        };
        shape.validate(field)?;
        Ok(Some(shape))
    }

    /// Checks heights, positions and wavelength; `field` names it in errors.
    pub fn validate(&self, field: &str) -> Result<()> {
        let height = |h: f64, what: &str| {
            crate::error::in_range(
                &format!("{field} {what}"),
                h,
                -MAX_SHAPE_HEIGHT,
                MAX_SHAPE_HEIGHT,
                "m",
            )
        };
        let pos = |x: f64, what: &str| {
            crate::error::in_range(
                &format!("{field} {what}"),
                x,
                -MAX_SHAPE_POSITION,
                MAX_SHAPE_POSITION,
                "m",
            )
        };
        match *self {
            RoadShape::Step { at, height: h } => {
                pos(at, "position")?;
                height(h, "height")?;
            }
            RoadShape::Ramp {
                from,
                to,
                height: h,
            } => {
                pos(from, "start")?;
                pos(to, "end")?;
                if to <= from {
                    return Err(Error::invalid(
                        format!("{field} end"),
                        to,
                        format!("must be greater than the start {from} m"),
                    ));
                }
                height(h, "height")?;
            }
            RoadShape::Sine {
                wavelength,
                amplitude,
            } => {
                let (lo, hi) = SINE_WAVELENGTH_RANGE;
                crate::error::in_range(&format!("{field} wavelength"), wavelength, lo, hi, "m")?;
                height(amplitude, "amplitude")?;
            }
        }
        Ok(())
    }

    /// Elevation (m) and slope (–) at x (m).
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        match *self {
            RoadShape::Step { at, height } => (if x >= at { height } else { 0.0 }, 0.0),
            RoadShape::Ramp { from, to, height } => {
                if x < from {
                    (0.0, 0.0)
                } else if x > to {
                    (height, 0.0)
                } else {
                    let g = height / (to - from);
                    (g * (x - from), g)
                }
            }
            RoadShape::Sine {
                wavelength,
                amplitude,
            } => {
                let k = std::f64::consts::TAU / wavelength;
                let (s, c) = (k * x).sin_cos();
                (amplitude * s, amplitude * k * c)
            }
        }
    }
}

/// Shortest period of a synthetic road (m).
pub const MIN_PERIOD: f64 = 200.0;
/// Largest grid of one synthetic period (points): bounds memory to ~40 MB.
pub const MAX_GRID: usize = 1 << 20;
/// Largest number of samples in a road file.
pub const MAX_FILE_POINTS: usize = 10_000_000;
/// Largest road elevation accepted from a file (m).
pub const MAX_FILE_ELEVATION: f64 = 10.0;

/// A road profile given as samples `(x_m, r_m)`, x relative to the bridge
/// entry (m), strictly increasing; r upwards (m).
#[derive(Clone, PartialEq)]
pub struct RoadFile {
    /// Where it came from, for messages.
    pub name: String,
    /// SHA-256 of the samples (x and r as little-endian f64), so hashes of
    /// studies change when the file's content does.
    pub sha256: String,
    x: Vec<f64>,
    r: Vec<f64>,
}

impl std::fmt::Debug for RoadFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "RoadFile {{ name: {:?}, points: {}, sha256: {} }}",
            self.name,
            self.x.len(),
            self.sha256
        )
    }
}

impl RoadFile {
    /// Reads a CSV with columns `x_m, r_m` (other columns ignored).
    pub fn load(path: &Path) -> Result<Self> {
        // ~40 bytes a row at most for MAX_FILE_POINTS rows.
        let text = crate::io::read_input_text(path, "road file", 40 * MAX_FILE_POINTS as u64)?;
        let name = path.display().to_string();
        let t = crate::csv::parse_csv(&text, &name, &["x_m".into(), "r_m".into()])?;
        let mut cols = t.columns.into_iter();
        let x = cols.next().unwrap_or_default();
        let r = cols.next().unwrap_or_default();
        Self::from_samples(&name, x, r)
    }

    /// Checks and keeps samples: at least 2, x strictly increasing and
    /// finite, |r| ≤ [`MAX_FILE_ELEVATION`].
    pub fn from_samples(name: &str, x: Vec<f64>, r: Vec<f64>) -> Result<Self> {
        use sha2::Digest;
        if x.len() != r.len() {
            return Err(Error::Input(format!(
                "{name}: {} positions but {} elevations",
                x.len(),
                r.len()
            )));
        }
        if x.len() < 2 || x.len() > MAX_FILE_POINTS {
            return Err(Error::Input(format!(
                "{name}: {} samples; a road file needs 2 to {MAX_FILE_POINTS}",
                x.len()
            )));
        }
        for (i, w) in x.windows(2).enumerate() {
            if !w[0].is_finite() || !w[1].is_finite() || w[1] <= w[0] {
                return Err(Error::Input(format!(
                    "{name}: x_m must increase strictly: row {} has {} after {}",
                    i + 2,
                    w[1],
                    w[0]
                )));
            }
        }
        if let Some((i, v)) = r
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && v.abs() <= MAX_FILE_ELEVATION))
        {
            return Err(Error::Input(format!(
                "{name}: r_m = {v} on row {} (must be a finite elevation within ±{MAX_FILE_ELEVATION} m)",
                i + 1
            )));
        }
        let mut h = sha2::Sha256::new();
        for v in x.iter().chain(&r) {
            h.update(v.to_le_bytes());
        }
        Ok(RoadFile {
            name: name.into(),
            sha256: format!("{:x}", h.finalize()),
            x,
            r,
        })
    }

    /// First and last position (m).
    pub fn range(&self) -> (f64, f64) {
        (self.x[0], self.x[self.x.len() - 1])
    }
}

/// The road under the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSpec {
    /// ISO class, or `None` for a smooth road (or a road from file).
    pub class: Option<RoadClass>,
    /// Seed of the random phases.
    pub seed: u64,
    /// Lowest spatial frequency (cycle/m).
    pub n_min: f64,
    /// Highest spatial frequency (cycle/m).
    pub n_max: f64,
    /// A profile from file instead of a class.
    pub file: Option<Arc<RoadFile>>,
    /// A deterministic shape instead of a class or a file.
    pub shape: Option<RoadShape>,
    /// Lateral offset y (m) of the wheel path on the isotropic surface of a
    /// synthetic class (module docs); 0 is the single-track road.
    pub track: f64,
}

impl Default for RoadSpec {
    fn default() -> Self {
        RoadSpec {
            class: None,
            seed: 0,
            n_min: DEFAULT_N_MIN,
            n_max: DEFAULT_N_MAX,
            file: None,
            shape: None,
            track: 0.0,
        }
    }
}

/// Largest lateral wheel-path offset |y| (m): a lane is about 3.5 m wide.
pub const MAX_TRACK: f64 = 2.0;

/// ChaCha stream of the lateral wavenumbers (the phases use stream 0).
const LATERAL_STREAM: u64 = 1;

/// The ratio u = m/n of a harmonic's lateral to its longitudinal
/// wavenumber on an isotropic n⁻² surface, from a uniform `q` on [0, 1):
/// the inverse of the CDF (1 + u/√(1 + u²))/2 of p(u) = (1 + u²)^{-3/2}/2.
pub fn lateral_ratio(q: f64) -> f64 {
    let s = (2.0 * q - 1.0).clamp(-1.0 + f64::EPSILON, 1.0 - f64::EPSILON);
    s / (1.0 - s * s).sqrt()
}

impl RoadSpec {
    /// Checks the frequency band and the grid size it implies; `prefix`
    /// names the fields (`--` on the CLI).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        positive(&format!("{prefix}n-min"), self.n_min, "cycle/m")?;
        positive(&format!("{prefix}n-max"), self.n_max, "cycle/m")?;
        if self.n_max <= self.n_min || self.n_max > 100.0 {
            return Err(Error::invalid(
                format!("{prefix}n-max"),
                self.n_max,
                format!("must be in ({}, 100] cycle/m", self.n_min),
            ));
        }
        if self.class.is_some() && grid_points(self.period(), self.n_max) > MAX_GRID {
            return Err(Error::invalid(
                format!("{prefix}n-min"),
                self.n_min,
                format!(
                    "with n-max = {} cycle/m must be >= {:.3e} cycle/m (the road's period 2/n-min, \
                     sampled 8 times per shortest wavelength, may hold at most {MAX_GRID} points)",
                    self.n_max,
                    16.0 * self.n_max / MAX_GRID as f64
                ),
            ));
        }
        if let (Some(c), Some(f)) = (self.class, &self.file) {
            return Err(Error::invalid(
                format!("{prefix}road-file"),
                &f.name,
                format!("cannot be combined with road class {}", c.letter()),
            ));
        }
        if !(self.track.is_finite() && self.track.abs() <= MAX_TRACK) {
            return Err(Error::invalid(
                format!("{prefix}track"),
                self.track,
                format!(
                    "must be in [-{MAX_TRACK}, {MAX_TRACK}] m (the wheel path's lateral offset)"
                ),
            ));
        }
        if self.track != 0.0 && self.class.is_none() {
            return Err(Error::invalid(
                format!("{prefix}track"),
                self.track,
                "needs a synthetic road class (A-H): a smooth road, a road file or a shape is one track",
            ));
        }
        if let Some(sh) = &self.shape {
            sh.validate(&format!("{prefix}road"))?;
            if self.class.is_some() || self.file.is_some() {
                return Err(Error::invalid(
                    format!("{prefix}road"),
                    format!("{sh:?}"),
                    "a road shape cannot be combined with a road class or a road file",
                ));
            }
        }
        Ok(())
    }

    /// Whether the road is anything but smooth.
    pub fn is_rough(&self) -> bool {
        self.class.is_some() || self.file.is_some() || self.shape.is_some()
    }

    /// Period L_p of a synthetic road (m): max(2/n_min, 200 m), so the
    /// harmonic spacing 1/L_p is at most n_min/2.
    pub fn period(&self) -> f64 {
        (2.0 / self.n_min).max(MIN_PERIOD)
    }

    /// Displacement PSD G_d(n) (m³) of the class at spatial frequency n (cycle/m).
    pub fn psd(&self, n: f64) -> f64 {
        self.class
            .map_or(0.0, |c| c.gd_n0() * (n / N0).powf(-WAVINESS))
    }

    /// Closed-form variance ∫ G_d(n) dn over [n_min, n_max] (m²).
    pub fn variance(&self) -> f64 {
        self.class
            .map_or(0.0, |c| band_integral(c.gd_n0(), self.n_min, self.n_max))
    }
}

/// Grid points of one period: at least 8 per shortest wavelength, a power of two.
fn grid_points(period: f64, n_max: f64) -> usize {
    let want = (8.0 * n_max * period).ceil();
    if want > (1u64 << 40) as f64 {
        return usize::MAX;
    }
    (want as usize).next_power_of_two()
}

/// ∫_a^b G0 (n/n0)^-2 dn = G0 n0² (1/a − 1/b) (m²).
fn band_integral(g0: f64, a: f64, b: f64) -> f64 {
    g0 * N0 * N0 * (1.0 / a - 1.0 / b)
}

/// The cubic Hermite polynomial `c0 + c1 t + c2 t² + c3 t³`, t ∈ [0, 1], on
/// a cell of width h with end values r0, r1 and end slopes d0, d1 (per metre).
fn hermite(r0: f64, r1: f64, d0: f64, d1: f64, h: f64) -> [f64; 4] {
    let (d0, d1) = (d0 * h, d1 * h);
    [
        r0,
        d0,
        3.0 * (r1 - r0) - 2.0 * d0 - d1,
        2.0 * (r0 - r1) + d0 + d1,
    ]
}

/// ⌊s⌋, bit for bit `f64::floor` (the sign of zero and NaN included), without
/// the libm call the x86-64 baseline makes for it (it has no rounding
/// instruction): four per coupled step under the axles.
#[inline(always)]
fn floor(s: f64) -> f64 {
    // Below 2⁵² in magnitude the truncation to i64 is exact and representable.
    if s.abs() < 4_503_599_627_370_496.0 {
        let t = (s as i64) as f64;
        (if t > s { t - 1.0 } else { t }).copysign(s)
    } else {
        s.floor()
    }
}

/// Value and derivative (per unit t) of a Hermite cell at t.
#[inline]
fn cell_eval(c: &[f64; 4], t: f64) -> (f64, f64) {
    let [c0, c1, c2, c3] = *c;
    (
        c0 + t * (c1 + t * (c2 + t * c3)),
        c1 + t * (2.0 * c2 + t * 3.0 * c3),
    )
}

#[derive(Debug, Clone)]
enum Shape {
    Smooth,
    /// One period on a uniform grid from x = 0: samples, spacing (m), cells.
    Periodic {
        r: Vec<f64>,
        dx: f64,
        cells: Vec<[f64; 4]>,
    },
    /// Samples from file: positions (m) and one cell per interval.
    Sampled {
        x: Vec<f64>,
        cells: Vec<[f64; 4]>,
        name: String,
    },
    /// A deterministic shape.
    Analytic(RoadShape),
}

/// A profile ready to be read with [`RoadProfile::eval`].
#[derive(Debug, Clone)]
pub struct RoadProfile {
    shape: Shape,
}

/// Synthesised profiles each thread keeps ([`RoadProfile::shared`]).
const CACHED_ROADS: usize = 4;
/// Largest synthesised grid kept (cells of 40 B: ~10 MB per profile), so
/// the cache holds at most ~40 MB per thread.
const CACHED_GRID: usize = 1 << 18;

impl RoadProfile {
    /// [`RoadProfile::new`], shared between the crossings one thread runs:
    /// a synthesised profile made for an equal spec (class, seed, band,
    /// track) is reused. The passes of a Monte-Carlo run share one road, and
    /// its synthesis was 5 % of a `detection-roughness` crossing (perf, issue
    /// 25); the synthesis is deterministic in the spec, so a reused profile
    /// has the bits of a new one. Smooth roads, shapes and road files are
    /// not cached (they cost nothing to make, or are shared already).
    pub fn shared(spec: &RoadSpec) -> Arc<RoadProfile> {
        type Cache = std::collections::VecDeque<(RoadSpec, Arc<RoadProfile>)>;
        thread_local! {
            static CACHE: std::cell::RefCell<Cache> = const { std::cell::RefCell::new(Cache::new()) };
        }
        let synthetic = spec.class.is_some() && spec.file.is_none() && spec.shape.is_none();
        if !synthetic || grid_points(spec.period(), spec.n_max) > CACHED_GRID {
            return Arc::new(Self::new(spec));
        }
        CACHE.with(|c| {
            if let Some((_, p)) = c.borrow().iter().find(|(k, _)| k == spec) {
                return p.clone();
            }
            let p = Arc::new(Self::new(spec));
            let mut c = c.borrow_mut();
            if c.len() == CACHED_ROADS {
                c.pop_front();
            }
            c.push_back((spec.clone(), p.clone()));
            p
        })
    }

    /// A smooth road: r = 0 everywhere.
    pub fn smooth() -> Self {
        RoadProfile {
            shape: Shape::Smooth,
        }
    }

    /// The profile of a (validated) spec. Smooth roads cost nothing.
    pub fn new(spec: &RoadSpec) -> Self {
        if let Some(f) = &spec.file {
            return Self::from_file(f);
        }
        if let Some(sh) = spec.shape {
            return RoadProfile {
                shape: Shape::Analytic(sh),
            };
        }
        match spec.class {
            None => Self::smooth(),
            Some(class) => Self::synthesise(spec, class),
        }
    }

    fn synthesise(spec: &RoadSpec, class: RoadClass) -> Self {
        let lp = spec.period();
        let npts = grid_points(lp, spec.n_max).min(MAX_GRID);
        let dx = lp / npts as f64;
        let dn = 1.0 / lp;
        let k_min = (spec.n_min / dn).round().max(1.0) as usize;
        let k_max = ((spec.n_max / dn).round() as usize).min(npts / 2 - 1);
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        let mut lateral = (spec.track != 0.0).then(|| {
            let mut l = ChaCha8Rng::seed_from_u64(spec.seed);
            l.set_stream(LATERAL_STREAM);
            l
        });
        // Plans are cached per size, so a study's crossings plan once per thread.
        let c2r = crate::dsp::plans::inverse(npts);
        let mut spec_r = c2r.make_input_vec();
        let mut spec_d = c2r.make_input_vec();
        let g0 = class.gd_n0();
        for k in k_min..=k_max {
            let n = k as f64 * dn;
            let lo = (n - dn / 2.0).max(spec.n_min);
            let hi = (n + dn / 2.0).min(spec.n_max);
            let amp = (2.0 * band_integral(g0, lo, hi)).sqrt();
            let mut phase = rng.random::<f64>() * std::f64::consts::TAU;
            if let Some(l) = lateral.as_mut() {
                // The plane wave's phase at the track's offset: 2π m_k y.
                let m = n * lateral_ratio(l.random::<f64>());
                phase += std::f64::consts::TAU * m * spec.track;
            }
            // c2r computes Σ X_k e^{+2πikm/N} with Hermitian symmetry: X_k = A/2 e^{iφ}.
            let z = realfft::num_complex::Complex::from_polar(amp / 2.0, phase);
            spec_r[k] = z;
            spec_d[k] = z * realfft::num_complex::Complex::new(0.0, std::f64::consts::TAU * n);
        }
        let mut r = c2r.make_output_vec();
        let mut dr = c2r.make_output_vec();
        c2r.process(&mut spec_r, &mut r)
            .expect("sizes from the plan");
        c2r.process(&mut spec_d, &mut dr)
            .expect("sizes from the plan");
        let cells = (0..npts)
            .map(|m| {
                let m1 = (m + 1) % npts;
                hermite(r[m], r[m1], dr[m], dr[m1], dx)
            })
            .collect();
        RoadProfile {
            shape: Shape::Periodic { r, dx, cells },
        }
    }

    fn from_file(f: &RoadFile) -> Self {
        let (x, r) = (&f.x, &f.r);
        let n = x.len();
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        let del: Vec<f64> = r
            .windows(2)
            .zip(&h)
            .map(|(w, h)| (w[1] - w[0]) / h)
            .collect();
        // Slopes: the derivative of the parabola through three neighbours
        // (central difference on a uniform grid), one-sided at the ends.
        let d: Vec<f64> = (0..n)
            .map(|i| {
                if i == 0 {
                    del[0]
                } else if i == n - 1 {
                    del[n - 2]
                } else {
                    (h[i - 1] * del[i] + h[i] * del[i - 1]) / (h[i - 1] + h[i])
                }
            })
            .collect();
        let cells = (0..n - 1)
            .map(|i| hermite(r[i], r[i + 1], d[i], d[i + 1], h[i]))
            .collect();
        RoadProfile {
            shape: Shape::Sampled {
                x: x.clone(),
                cells,
                name: f.name.clone(),
            },
        }
    }

    /// Checks that the profile covers positions `[lo, hi]` (m); synthetic
    /// and smooth roads cover every position. The error names the file,
    /// its range and the missing range.
    pub fn require(&self, lo: f64, hi: f64) -> Result<()> {
        let Shape::Sampled { x, name, .. } = &self.shape else {
            return Ok(());
        };
        let (a, b) = (x[0], x[x.len() - 1]);
        if lo >= a && hi <= b {
            return Ok(());
        }
        let mut missing = Vec::new();
        if lo < a {
            missing.push(format!("[{lo:.3}, {a:.3}) m"));
        }
        if hi > b {
            missing.push(format!("({b:.3}, {hi:.3}] m"));
        }
        Err(Error::Input(format!(
            "{name}: the road profile covers x = {a:.3}..{b:.3} m, but the axles travel over \
             {lo:.3}..{hi:.3} m (x = 0 at the bridge entry); missing {}",
            missing.join(" and ")
        )))
    }

    /// Elevation r(x) (m) and slope r'(x) (–) at position x (m, bridge entry
    /// at 0). NaN outside a file's samples.
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        match &self.shape {
            Shape::Smooth => (0.0, 0.0),
            Shape::Analytic(sh) => sh.eval(x),
            Shape::Periodic { dx, cells, .. } => {
                let s = x / dx;
                let f = floor(s);
                // Within one period of the entry, either side (the approach
                // and the bridge: nearly every call), the cell needs no 64-bit
                // division on the step's path; `rem_euclid` gives the same.
                let (i, n) = (f as i64, cells.len() as i64);
                let m = match i {
                    _ if (0..n).contains(&i) => i,
                    _ if (-n..0).contains(&i) => i + n,
                    _ => i.rem_euclid(n),
                } as usize;
                let (v, d) = cell_eval(&cells[m], s - f);
                (v, d / dx)
            }
            Shape::Sampled { x: xs, cells, .. } => {
                let n = xs.len();
                if !(x >= xs[0] && x <= xs[n - 1]) {
                    return (f64::NAN, f64::NAN);
                }
                let i = xs.partition_point(|&v| v <= x).clamp(1, n - 1) - 1;
                let h = xs[i + 1] - xs[i];
                let (v, d) = cell_eval(&cells[i], (x - xs[i]) / h);
                (v, d / h)
            }
        }
    }

    /// One period's grid samples (m) and their spacing (m) of a synthetic
    /// road, from x = 0; `None` for other roads.
    pub fn samples(&self) -> Option<(&[f64], f64)> {
        match &self.shape {
            Shape::Periodic { r, dx, .. } => Some((r, *dx)),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::floor;

    /// `floor` is `f64::floor` bit for bit: integers, halves, values just
    /// off integers, ±0, the 2⁵² edge, huge values, infinities and NaN.
    #[test]
    fn floor_is_f64_floor_bit_for_bit() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.3,
            -0.3,
            1.0,
            -1.0,
            2.5,
            -2.5,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            -4_503_599_627_370_497.0,
            1e300,
            -1e300,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for k in -3000..3000 {
            let x = k as f64 * 0.37;
            xs.extend([x, x.next_up(), x.next_down(), (k as f64).next_down()]);
        }
        for x in xs {
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "x = {x:e}");
        }
    }
}
