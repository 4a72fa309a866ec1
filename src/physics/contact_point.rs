//! Contact-point response (Yang et al. 2018) and the axle residual: the
//! acceleration of the surface under each wheel, reconstructed from the
//! measured axle accelerations and the vehicle's known linear model.
//!
//! # Model
//! The vehicle is linear and time-invariant ([`Vehicle`]'s common form):
//! `M v̈ + C_g v̇ + K_g v = Σ_i e_iᵀ (k_i z_i + c_i ż_i)`, with `K_g`, `C_g`
//! its on-ground stiffness and damping, `z_i` the contact-point
//! displacement (road plus bridge deflection under wheel `i`) and the
//! measured axle acceleration `a_i = e_i·v̈`. In the frequency domain, with
//! `D(ω) = K_g − ω² M + iω C_g` and `Λ(ω) = diag(k_i + iω c_i)`,
//!
//! `A(ω) = H(ω) A_c(ω)`,  `H(ω) = E D(ω)⁻¹ Eᵀ Λ(ω)`,
//!
//! where `A_c = −ω² Z` are the contact-point accelerations and `E` stacks
//! the rows `e_i`. driveby inverts the `n_axles × n_axles` matrix `H` at
//! every frequency of the record's FFT: each axle responds to both wheels on
//! a coupled half-car, so the inversion is joint, not per axle (for one
//! body DOF per axle it is Yang's `a_c = a + ä/ω_v²`, with damping).
//! `H(0) = I`, and `|H⁻¹|` grows like ω (like ω² without suspension
//! damping), so the inverse is band-limited: multiplied by a low-pass window
//! `W(f)` = 1 up to `cutoff_hz`, a raised-cosine fall to 0 at
//! `min(1.5·cutoff_hz, fs/2)`.
//!
//! # Assumptions
//! The vehicle's parameters are known exactly; the wheels keep contact (linear model); the record is the vehicle's
//! response over the whole window. The record is mirror-extended to twice
//! its length before the FFT, so the ends meet continuously; the result is
//! exact for a response band-limited below `cutoff_hz` up to edge effects
//! within about `2/cutoff_hz` s of each end (measured in
//! `tests/contact_point.rs`: relative rms error ≤ 4e-5 beyond them). Where
//! the measured DOFs are not the body's (a vehicle with unsprung masses:
//! the axle channel is the wheel), the body modes become poles of the
//! inverse, and the start effect decays with their time constant (1.8 s
//! for the paper half-car on wheels): give such records a few seconds of
//! approach. The speed does not enter: the inversion is in time, so a
//! speed that varies within the record (real crossings) is reconstructed
//! as well (tested from 2 to 3 m/s and back within 8 s: relative rms error ≤ 5e-5); only
//! the axle residual's delay assumes a constant speed.
//!
//! # Axle residual
//! The rear wheel passes at time `t` where the front wheel was at
//! `t − τ`, `τ = wheelbase / speed`: `residual(t) = a_c,2(t) − a_c,1(t − τ)`
//! cancels the road common to both wheel paths and keeps what changed
//! between the two passages (the bridge's motion). The delay is applied in
//! the same FFT as a phase shift `e^{−iωτ}`, i.e. the ideal band-limited
//! fractional-delay interpolator: exact for a signal band-limited below
//! the window (a pure shift when `τ·fs` is whole). Before `τ` the rear wheel
//! is on the approach and the front wheel's record does not reach back: the
//! residual is 0 there.

use nalgebra::{Complex, DMatrix};

use super::vehicle::Vehicle;
use crate::dsp::mirror::{self, inverse};
use crate::error::{Error, Result};

/// Default low-pass corner of the reconstruction relative to the highest
/// transform frequency asked for: the map sees nothing above it, and the
/// inverse would only amplify noise there.
pub const CUTOFF_OVER_FMAX: f64 = 1.2;

/// The reconstruction's low-pass corner (Hz) for a map whose highest
/// frequency is `f_max_hz`, sampled at `fs` Hz: [`CUTOFF_OVER_FMAX`] ×
/// `f_max_hz`, at most 0.45 × `fs` (below Nyquist, room for the fall).
pub fn cutoff_hz(f_max_hz: f64, fs: f64) -> f64 {
    (CUTOFF_OVER_FMAX * f_max_hz).min(0.45 * fs)
}

/// `H(ω)` of one vehicle: axle accelerations from contact-point
/// accelerations, `na × na`. The vehicle's matrices are assembled once and
/// reused for every frequency of a record.
pub struct Transfer<'a> {
    v: &'a Vehicle,
    m: DMatrix<f64>,
    k: DMatrix<f64>,
    c: DMatrix<f64>,
}

impl<'a> Transfer<'a> {
    /// The transfer of `v`; a vehicle without dynamics is refused.
    pub fn new(v: &'a Vehicle) -> Result<Self> {
        if v.n_dof == 0 || v.axles.is_empty() {
            return Err(Error::invalid(
                "vehicle",
                &v.name,
                "the contact-point response needs a vehicle with dynamics (not a moving force)",
            ));
        }
        Ok(Transfer {
            v,
            m: v.mass_matrix(),
            k: v.stiffness_on_ground(),
            c: v.damping_on_ground(),
        })
    }

    /// `H(ω)` at circular frequency `omega` (rad/s).
    pub fn at(&self, omega: f64) -> Result<DMatrix<Complex<f64>>> {
        let (v, n, na) = (self.v, self.v.n_dof, self.v.axles.len());
        let d = DMatrix::from_fn(n, n, |i, j| {
            Complex::new(
                self.k[(i, j)] - omega * omega * self.m[(i, j)],
                omega * self.c[(i, j)],
            )
        });
        let rhs = DMatrix::from_fn(n, na, |p, i| {
            let a = &v.axles[i];
            Complex::new(a.e[p] * a.k, a.e[p] * a.c * omega)
        });
        let x = d.lu().solve(&rhs).ok_or_else(|| singular(v, omega))?;
        Ok(DMatrix::from_fn(na, na, |i, j| {
            (0..n)
                .map(|p| x[(p, j)] * v.axles[i].e[p])
                .sum::<Complex<f64>>()
        }))
    }
}

fn singular(v: &Vehicle, omega: f64) -> Error {
    Error::invalid(
        "vehicle",
        &v.name,
        format!(
            "its response matrix is singular at {:.3} Hz: the contact points cannot be reconstructed",
            omega / std::f64::consts::TAU
        ),
    )
}

/// The low-pass window `W(f)` of the reconstruction.
pub fn window(f: f64, cutoff_hz: f64, fs: f64) -> f64 {
    let stop = (1.5 * cutoff_hz).min(0.5 * fs);
    if f <= cutoff_hz {
        1.0
    } else if f >= stop {
        0.0
    } else {
        let u = (f - cutoff_hz) / (stop - cutoff_hz);
        0.5 * (1.0 + (std::f64::consts::PI * u).cos())
    }
}

/// Validates the inputs shared by the reconstructions.
fn check(v: &Vehicle, axle_acc: &[&[f64]], fs: f64, cutoff_hz: f64) -> Result<usize> {
    if axle_acc.len() != v.axles.len() {
        return Err(Error::invalid(
            "axle signals",
            axle_acc.len(),
            format!("vehicle {} has {} axles", v.name, v.axles.len()),
        ));
    }
    let n = axle_acc[0].len();
    if n < 2 || axle_acc.iter().any(|a| a.len() != n) {
        return Err(Error::invalid(
            "axle signals",
            n,
            "need at least 2 samples each, all of one length",
        ));
    }
    if !(fs.is_finite() && fs > 0.0) {
        return Err(Error::invalid("fs", fs, "must be > 0 Hz"));
    }
    if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < 0.5 * fs) {
        return Err(Error::invalid(
            "contact cutoff",
            cutoff_hz,
            format!("must be in (0, fs/2 = {}) Hz", 0.5 * fs),
        ));
    }
    Ok(n)
}

/// `W(f)·H(ω)⁻¹` at every bin of a record's FFT, for one vehicle, sampling
/// rate, record length and cutoff: what [`ContactSpectra::new`] applies,
/// computed once and shared by the passes and crossings that have the same
/// four (a Monte-Carlo study's every pass, the reference and the test).
struct InverseTable {
    /// Per bin, `None` where the window is 0, else the window and the
    /// `na × na` inverse, row-major.
    bins: Vec<Option<(f64, Vec<Complex<f64>>)>>,
}

/// What an [`InverseTable`] depends on, as bits: the vehicle's matrices
/// and axles (everything [`Transfer`] reads), fs, the FFT size, the cutoff.
#[derive(PartialEq)]
struct TableKey(Vec<u64>);

impl TableKey {
    fn new(v: &Vehicle, t: &Transfer<'_>, fs: f64, big: usize, cutoff_hz: f64) -> Self {
        let mut bits = vec![fs.to_bits(), big as u64, cutoff_hz.to_bits()];
        bits.extend([v.n_dof as u64, v.axles.len() as u64]);
        for m in [&t.m, &t.k, &t.c] {
            bits.extend(m.iter().map(|x| x.to_bits()));
        }
        for a in &v.axles {
            bits.extend(a.e.iter().map(|x| x.to_bits()));
            bits.extend([a.k.to_bits(), a.c.to_bits()]);
        }
        TableKey(bits)
    }
}

/// Inverse tables kept per thread, most recent last (a pass needs at most
/// two record lengths: the bridge record and the locked axles' longer one).
const TABLES_KEPT: usize = 4;

impl InverseTable {
    /// The table of `v` for `bins` bins of an FFT of `big` points at `fs`
    /// Hz, from this thread's cache or computed (then cached). An error
    /// (a singular `H`) is not cached.
    fn shared(
        v: &Vehicle,
        fs: f64,
        big: usize,
        bins: usize,
        cutoff_hz: f64,
    ) -> Result<std::rc::Rc<InverseTable>> {
        use std::cell::RefCell;
        use std::rc::Rc;
        type Cache = RefCell<Vec<(TableKey, Rc<InverseTable>)>>;
        thread_local! {
            static TABLES: Cache = const { RefCell::new(Vec::new()) };
        }
        let transfer = Transfer::new(v)?;
        let key = TableKey::new(v, &transfer, fs, big, cutoff_hz);
        let hit = TABLES.with(|c| {
            let mut c = c.borrow_mut();
            let i = c.iter().position(|(k, _)| *k == key)?;
            let entry = c.remove(i);
            let table = entry.1.clone();
            c.push(entry);
            Some(table)
        });
        if let Some(t) = hit {
            return Ok(t);
        }
        let df = fs / big as f64;
        let bins = (0..bins)
            .map(|b| {
                let f = b as f64 * df;
                let w = window(f, cutoff_hz, fs);
                if w == 0.0 {
                    return Ok(None);
                }
                let h = transfer.at(std::f64::consts::TAU * f)?;
                let hinv = h
                    .try_inverse()
                    .ok_or_else(|| singular(v, std::f64::consts::TAU * f))?;
                let na = hinv.nrows();
                Ok(Some((
                    w,
                    (0..na * na).map(|k| hinv[(k / na, k % na)]).collect(),
                )))
            })
            .collect::<Result<_>>()?;
        let table = Rc::new(InverseTable { bins });
        TABLES.with(|c| {
            let mut c = c.borrow_mut();
            if c.len() == TABLES_KEPT {
                c.remove(0);
            }
            c.push((key, table.clone()));
        });
        Ok(table)
    }
}

/// The windowed contact-point spectra of one record, mirror-extended to
/// `2n` samples, one per axle: computed once per pass and shared by every
/// channel made from them ([`ContactSpectra::response`], the residual, the
/// displacements).
pub struct ContactSpectra {
    n: usize,
    spectra: Vec<Vec<Complex<f64>>>,
}

impl ContactSpectra {
    /// The spectra of `axle_acc` (m/s², one slice per axle of `v`, at `fs`
    /// Hz), inverted through `W·H⁻¹` below `cutoff_hz` (module docs).
    pub fn new(v: &Vehicle, axle_acc: &[&[f64]], fs: f64, cutoff_hz: f64) -> Result<Self> {
        let n = check(v, axle_acc, fs, cutoff_hz)?;
        let mut spectra: Vec<Vec<Complex<f64>>> = axle_acc
            .iter()
            .map(|a| mirror::spectrum(a))
            .collect::<Result<_>>()?;
        let bins = spectra[0].len();
        let na = axle_acc.len();
        let table = InverseTable::shared(v, fs, 2 * n, bins, cutoff_hz)?;
        for (b, entry) in table.bins.iter().enumerate() {
            let Some((w, hinv)) = entry else {
                for s in spectra.iter_mut() {
                    s[b] = Complex::new(0.0, 0.0);
                }
                continue;
            };
            let a: Vec<Complex<f64>> = spectra.iter().map(|s| s[b]).collect();
            for (i, s) in spectra.iter_mut().enumerate() {
                s[b] = (0..na)
                    .map(|j| hinv[i * na + j] * a[j])
                    .sum::<Complex<f64>>()
                    * *w;
            }
        }
        Ok(ContactSpectra { n, spectra })
    }

    /// Contact-point accelerations (m/s²), one per axle
    /// ([`contact_point_response`]).
    pub fn response(&self) -> Result<Vec<Vec<f64>>> {
        self.spectra
            .iter()
            .map(|s| inverse(s.clone(), self.n))
            .collect()
    }

    /// The axle residual (m/s²) of a two-axle `v` at `speed` m/s
    /// ([`axle_residual`]); `fs` the record's sampling rate (Hz).
    pub fn residual(&self, v: &Vehicle, fs: f64, speed: f64) -> Result<Vec<f64>> {
        check_residual(v, speed)?;
        if self.spectra.len() != 2 {
            return Err(Error::invalid(
                "axle signals",
                self.spectra.len(),
                "the axle residual needs the two axles' records",
            ));
        }
        let n = self.n;
        let tau = v.wheelbase() / speed;
        let big = 2 * n;
        let df = fs / big as f64;
        let res: Vec<Complex<f64>> = self.spectra[1]
            .iter()
            .zip(&self.spectra[0])
            .enumerate()
            .map(|(b, (&rear, &front))| {
                let phase = -std::f64::consts::TAU * b as f64 * df * tau;
                rear - front * Complex::new(phase.cos(), phase.sin())
            })
            .collect();
        let mut out = inverse(res, n)?;
        let start = ((tau * fs).ceil() as usize).min(n);
        out[..start].iter_mut().for_each(|x| *x = 0.0);
        Ok(out)
    }

    /// Contact-point displacements (m, up to a line), one per axle
    /// ([`contact_point_displacement`]); `fs` in Hz.
    pub fn displacement(&self, fs: f64) -> Result<Vec<Vec<f64>>> {
        let n = self.n;
        let df = fs / (2 * n) as f64;
        self.spectra
            .iter()
            .map(|s| {
                let b0 = s[0].re / (2 * n) as f64;
                let mut z = inverse(per_bin(s.clone(), df, |x, w| -x / (w * w)), n)?;
                for (k, v) in z.iter_mut().enumerate() {
                    let t = k as f64 / fs;
                    *v += 0.5 * b0 * t * t;
                }
                Ok(z)
            })
            .collect()
    }
}

/// The residual's own inputs: a two-axle vehicle, a speed > 0 (m/s).
fn check_residual(v: &Vehicle, speed: f64) -> Result<()> {
    if v.axles.len() != 2 {
        return Err(Error::invalid(
            "vehicle",
            &v.name,
            "the axle residual needs a two-axle vehicle",
        ));
    }
    if !(speed.is_finite() && speed > 0.0) {
        return Err(Error::invalid("speed", speed, "must be > 0 m/s"));
    }
    Ok(())
}

/// The windowed contact-point spectra (see [`ContactSpectra`]) as
/// `(n, spectra)`.
fn contact_spectra(
    v: &Vehicle,
    axle_acc: &[&[f64]],
    fs: f64,
    cutoff_hz: f64,
) -> Result<(usize, Vec<Vec<Complex<f64>>>)> {
    let c = ContactSpectra::new(v, axle_acc, fs, cutoff_hz)?;
    Ok((c.n, c.spectra))
}

/// A spectrum (bins `df` Hz apart) with its DC bin set to 0 and every
/// other bin `x` at circular frequency ω replaced by `f(x, ω)`: the
/// integrations in the FFT (÷ iω once, ÷ −ω² twice).
fn per_bin(
    mut s: Vec<Complex<f64>>,
    df: f64,
    f: impl Fn(Complex<f64>, f64) -> Complex<f64>,
) -> Vec<Complex<f64>> {
    s[0] = Complex::new(0.0, 0.0);
    for (b, x) in s.iter_mut().enumerate().skip(1) {
        *x = f(*x, std::f64::consts::TAU * b as f64 * df);
    }
    s
}

/// Contact-point accelerations (m/s²), one per axle, from the measured
/// axle accelerations `axle_acc` (m/s², one slice per axle, sampled at `fs`
/// Hz), band-limited at `cutoff_hz` (module docs).
pub fn contact_point_response(
    v: &Vehicle,
    axle_acc: &[&[f64]],
    fs: f64,
    cutoff_hz: f64,
) -> Result<Vec<Vec<f64>>> {
    ContactSpectra::new(v, axle_acc, fs, cutoff_hz)?.response()
}

/// Per axle: contact-point accelerations (m/s²) and velocities (m/s) over
/// a periodic frame ([`contact_point_motion`]).
pub type ContactMotion = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// Contact-point accelerations (m/s²) and velocities (m/s, up to a
/// constant), one pair per axle, over the whole periodic frame of the
/// mirror-extended record (2n samples: the record, then the filtered
/// mirror image, which is not the record reversed, the inverse filter not
/// being zero-phase). The velocity is the acceleration integrated in the
/// same FFT, V = A_c/(iω) at every bin but DC, and the mean acceleration
/// b₀ is left out of it (in the periodic frame it is a line with a jump at
/// the wrap); it enters the curvature only as a constant times a/v³. What
/// the position-locked axles consume ([`super::locked`]): they apply a
/// second filter in the same frame, so the first filter's start effect
/// (module docs) cancels where the two are inverses.
pub fn contact_point_motion(
    v: &Vehicle,
    axle_acc: &[&[f64]],
    fs: f64,
    cutoff_hz: f64,
) -> Result<ContactMotion> {
    let (n, spectra) = contact_spectra(v, axle_acc, fs, cutoff_hz)?;
    let df = fs / (2 * n) as f64;
    let mut acc = Vec::with_capacity(spectra.len());
    let mut vel = Vec::with_capacity(spectra.len());
    for s in spectra {
        let u = per_bin(s.clone(), df, |x, w| x / Complex::new(0.0, w));
        vel.push(mirror::inverse(u, 2 * n)?);
        acc.push(mirror::inverse(s, 2 * n)?);
    }
    Ok((acc, vel))
}

/// Contact-point displacements (m, up to a constant and a slope, the
/// integration constants), one per axle: the contact-point accelerations
/// of [`contact_point_response`] integrated twice in the same FFT of the
/// mirror-extended record, Z = −A_c/ω² at every bin but DC, and the
/// record's mean acceleration b₀ integrated exactly as b₀t²/2 (the even
/// extension of z has kinks at the ends; their periodic Green's function
/// is that quadratic plus a line). Exact, then, up to a line: the apparent
/// profile ([`super::apparent_profile`]) removes the least-squares line and
/// high-passes in cycles per metre; a low cut here would leave periodic
/// terms whose line the detrending would turn into leakage at the ends.
pub fn contact_point_displacement(
    v: &Vehicle,
    axle_acc: &[&[f64]],
    fs: f64,
    cutoff_hz: f64,
) -> Result<Vec<Vec<f64>>> {
    ContactSpectra::new(v, axle_acc, fs, cutoff_hz)?.displacement(fs)
}

/// The axle residual (m/s²): rear contact-point acceleration minus the
/// front one delayed by wheelbase/speed (module docs); `speed` in m/s.
pub fn axle_residual(
    v: &Vehicle,
    axle_acc: &[&[f64]],
    fs: f64,
    speed: f64,
    cutoff_hz: f64,
) -> Result<Vec<f64>> {
    check_residual(v, speed)?;
    ContactSpectra::new(v, axle_acc, fs, cutoff_hz)?.residual(v, fs, speed)
}
