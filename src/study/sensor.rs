//! The accelerometer a pass is recorded with: noise given by its one-sided
//! spectral density (white, optionally rising as 1/f below a corner) and an
//! ADC that quantises what the sensor sees (the acceleration plus 1 g where
//! the sensor senses gravity, as a MEMS or a phone does) and clips at its
//! full-scale range. Named presets carry datasheet figures
//! (`docs/detection.md` gives each with its source).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::dist::normal_pair;
use crate::error::{Error, Result};
use crate::physics::beam::G;

/// One µg in m/s² (with the project's g, [`G`]).
pub const MICRO_G: f64 = 1e-6 * G;

/// Named sensors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SensorPreset {
    /// A MEMS accelerometer of the ADXL355 class: 25 µg/√Hz, 20-bit ADC,
    /// ±2.048 g, senses gravity.
    Mems,
    /// A seismic piezoelectric accelerometer (PCB 393B04 class) on a 24-bit
    /// logger at ±5 g: 0.02 µg/√Hz white with a 1/f rise below 225 Hz
    /// (0.3 µg/√Hz at 1 Hz); blind at DC, so it does not see gravity.
    Piezo,
    /// A smartphone's MEMS (Bosch BMI160 class): 180 µg/√Hz, 16-bit ADC,
    /// ±8 g, senses gravity.
    Phone,
}

impl SensorPreset {
    /// Every preset, in the order of [`SensorPreset::name`].
    pub const ALL: [SensorPreset; 3] =
        [SensorPreset::Mems, SensorPreset::Piezo, SensorPreset::Phone];

    /// Parses a preset name; `key` names it in errors.
    pub fn parse(s: &str, key: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| Error::invalid(key, s, "must be mems, piezo or phone"))
    }

    /// The name as written in study files.
    pub fn name(self) -> &'static str {
        match self {
            SensorPreset::Mems => "mems",
            SensorPreset::Piezo => "piezo",
            SensorPreset::Phone => "phone",
        }
    }

    /// The preset's model.
    pub fn model(self) -> SensorModel {
        match self {
            SensorPreset::Mems => SensorModel {
                density_ug: 25.0,
                corner_hz: 0.0,
                bits: 20,
                range_g: 2.048,
                gravity: true,
            },
            SensorPreset::Piezo => SensorModel {
                density_ug: 0.02,
                corner_hz: 225.0,
                bits: 24,
                range_g: 5.0,
                gravity: false,
            },
            SensorPreset::Phone => SensorModel {
                density_ug: 180.0,
                corner_hz: 0.0,
                bits: 16,
                range_g: 8.0,
                gravity: true,
            },
        }
    }
}

/// A sensor and its ADC.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SensorModel {
    /// White noise density ρ (µg/√Hz, one-sided).
    pub density_ug: f64,
    /// 1/f corner f_c (Hz): S(f) = ρ²·(1 + f_c/f); 0 for white noise.
    pub corner_hz: f64,
    /// ADC bits (0: no quantisation).
    pub bits: u32,
    /// Full-scale range ±(g).
    pub range_g: f64,
    /// Whether the sensor reads a + 1 g.
    pub gravity: bool,
}

impl SensorModel {
    /// A preset with any of its figures replaced, validated.
    pub fn build(
        preset: Option<SensorPreset>,
        density: Option<f64>,
        corner: Option<f64>,
        bits: Option<i64>,
        range: Option<f64>,
        gravity: Option<bool>,
    ) -> Result<Self> {
        let base = preset.map(SensorPreset::model).unwrap_or(SensorModel {
            density_ug: 0.0,
            corner_hz: 0.0,
            bits: 0,
            range_g: 16.0,
            gravity: true,
        });
        let key = |k: &str| format!("montecarlo.variability.sensor-{k}");
        let density_ug = density.unwrap_or(base.density_ug);
        if !(density_ug.is_finite() && (0.0..=10_000.0).contains(&density_ug)) {
            return Err(Error::invalid(
                key("density"),
                density_ug,
                "must be in [0, 10000] µg/√Hz",
            ));
        }
        let corner_hz = corner.unwrap_or(base.corner_hz);
        if !(corner_hz.is_finite() && (0.0..=10_000.0).contains(&corner_hz)) {
            return Err(Error::invalid(
                key("corner"),
                corner_hz,
                "must be in [0, 10000] Hz",
            ));
        }
        let b = bits.unwrap_or(i64::from(base.bits));
        if !(0..=32).contains(&b) || (1..8).contains(&b) {
            return Err(Error::invalid(
                key("bits"),
                b,
                "must be 0 (no ADC) or an integer in [8, 32]",
            ));
        }
        let range_g = range.unwrap_or(base.range_g);
        if !(range_g.is_finite() && range_g > 0.0 && range_g <= 1000.0) {
            return Err(Error::invalid(
                key("range"),
                range_g,
                "must be in (0, 1000] g",
            ));
        }
        let gravity = gravity.unwrap_or(base.gravity);
        if gravity && b > 0 && range_g <= 1.0 {
            return Err(Error::invalid(
                key("range"),
                range_g,
                "must exceed 1 g for a sensor that senses gravity (it reads a + 1 g)",
            ));
        }
        Ok(SensorModel {
            density_ug,
            corner_hz,
            bits: b as u32,
            range_g,
            gravity,
        })
    }

    /// Rms (m/s²) of the white part of the noise at sampling rate `fs`
    /// (Hz): ρ·√(fs/2), the density integrated up to Nyquist.
    pub fn white_rms(&self, fs: f64) -> f64 {
        self.density_ug * MICRO_G * (0.5 * fs).sqrt()
    }

    /// The ADC step (m/s²): 2·range/2^bits; 0 without an ADC.
    pub fn step(&self) -> f64 {
        if self.bits == 0 {
            0.0
        } else {
            2.0 * self.range_g * G / 2f64.powi(self.bits as i32)
        }
    }

    /// Records `x` (m/s², sampled at `fs` Hz) through the sensor: adds its
    /// noise (from `seed`), then quantises and clips what it sees.
    pub fn record(&self, x: &mut [f64], fs: f64, seed: u64) {
        if self.density_ug > 0.0 {
            add_density_noise(x, self.white_rms(fs), self.corner_hz, fs, seed);
        }
        let q = self.step();
        if q > 0.0 {
            let off = if self.gravity { G } else { 0.0 };
            let full = self.range_g * G;
            for v in x.iter_mut() {
                let seen = (*v + off).clamp(-full, full - q);
                *v = (seen / q).round() * q - off;
            }
        }
    }
}

/// Adds noise of one-sided PSD σ²/(fs/2)·(1 + f_c/f) to `x`: white of rms
/// `sigma` plus, when `corner_hz > 0`, a 1/f part shaped in one FFT of
/// another white draw (the DC bin is 0: a record has no noise mean).
fn add_density_noise(x: &mut [f64], sigma: f64, corner_hz: f64, fs: f64, seed: u64) {
    let n = x.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut white = |m: usize| -> Vec<f64> {
        let mut w = Vec::with_capacity(m + 1);
        while w.len() < m {
            let (a, b) = normal_pair(&mut rng);
            w.push(a);
            w.push(b);
        }
        w.truncate(m);
        w
    };
    let w = white(n);
    for (v, e) in x.iter_mut().zip(&w) {
        *v += sigma * e;
    }
    if corner_hz <= 0.0 || n < 4 {
        return;
    }
    let mut c = white(n);
    let fwd = crate::dsp::plans::forward(n);
    let inv = crate::dsp::plans::inverse(n);
    let mut spec = fwd.make_output_vec();
    if fwd.process(&mut c, &mut spec).is_err() {
        return;
    }
    let df = fs / n as f64;
    for (b, s) in spec.iter_mut().enumerate() {
        *s *= if b == 0 {
            0.0
        } else {
            (corner_hz / (b as f64 * df)).sqrt()
        };
    }
    let last = spec.len() - 1;
    spec[last].im = 0.0;
    let mut out = inv.make_output_vec();
    if inv.process(&mut spec, &mut out).is_err() {
        return;
    }
    let scale = sigma / n as f64;
    for (v, e) in x.iter_mut().zip(&out) {
        *v += scale * e;
    }
}
