//! The stages of the device FFT (`shaders/fft.wgsl`): the radices per size,
//! the in-register DFTs and the generated WGSL of both, with the f64 mirror
//! that runs the same schedule.
//!
//! A size-`M` FFT runs in two to four Stockham stages of radix up to 16
//! (32 at 8192 points): 512 = 8 · 8 · 8, 2048 = 16 · 16 · 8 ([`Schedule`]).
//! Each invocation holds one stage's butterflies in registers and evaluates
//! each as an unrolled radix-2 DFT with literal twiddles ([`register_dft`]);
//! only the twiddles between stages come from the size-`M` table. The first
//! stage reads its inputs from the caller's registers and the last one
//! leaves its outputs there, so workgroup memory is crossed only at the
//! boundaries between stages: twice at 2048 points, with two barriers (the
//! radix-8 kernel this replaces made five passes and ten barriers).
//!
//! Stage `s` with radix `R` and span `p` (1, R₀, R₀R₁, …), butterfly
//! `i = 0 … M/R − 1`, `k = i mod p`:
//!   `u_r = x[i + r·M/R] · w^(r·k)`, `w = e^(−2πi/(p·R))`, `y = DFT_R(u)`,
//!   `x'[(i − k)·R + k + r·p] = y_r`.
//! The kernel computes forward FFTs only; an inverse is `conj(FFT(conj z))`.

use std::fmt::Write;

use realfft::num_complex::Complex;

/// log2 of the largest radix of one stage (up to 8192 points, where a
/// radix-32 stage keeps the workgroup within [`MAX_WORKGROUP`]). Radix 16,
/// 32 and 64 ran equally fast on the software adapter (2048 points:
/// 16·16·8 vs 64·32, BENCHMARKS.md); 16 keeps 32 floats per invocation in
/// registers, which leaves a real card room for more workgroups per core.
pub const MAX_RADIX_LOG2: u32 = 4;

/// Invocations per workgroup at most (WebGPU's default limit).
pub const MAX_WORKGROUP: usize = 256;

/// How one FFT size runs: its stage radices and the invocations per workgroup.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Schedule {
    /// FFT size M (a power of two ≥ 16).
    pub m: usize,
    /// Radix per stage, first stage first, the largest first.
    pub radices: Vec<usize>,
}

impl Schedule {
    /// The schedule of size `m` (a power of two ≥ 16): log2 m split as
    /// evenly as possible into stages of at most [`MAX_RADIX_LOG2`] bits,
    /// fewer bits per stage for small sizes so that a workgroup keeps at
    /// least 8 invocations (the software adapter's SIMD width) from 32
    /// points up, more for large ones so that it keeps at most
    /// [`MAX_WORKGROUP`].
    pub fn new(m: usize) -> Self {
        debug_assert!(m.is_power_of_two() && m >= 16);
        let l = m.trailing_zeros();
        let cap = MAX_RADIX_LOG2
            .min(l.saturating_sub(3).max(2))
            .max(l.saturating_sub(MAX_WORKGROUP.trailing_zeros()));
        let stages = l.div_ceil(cap);
        let radices = (0..stages)
            .map(|s| 1usize << (l / stages + u32::from(s < l % stages)))
            .collect();
        Schedule { m, radices }
    }

    /// Invocations per workgroup: M over the largest radix (every
    /// invocation holds one butterfly of the first stage).
    pub fn workgroup(&self) -> usize {
        self.m / self.radices[0]
    }

    /// Complex values per invocation: the largest radix.
    pub fn per_invocation(&self) -> usize {
        self.radices[0]
    }
}

/// One twiddle of a register DFT, by kind (the trivial ones cost no multiply).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Twiddle {
    /// 1.
    One,
    /// −i.
    MinusI,
    /// e^(−iπ/4) = (1 − i)/√2.
    Eighth,
    /// e^(−3iπ/4) = (−1 − i)/√2.
    ThreeEighths,
    /// e^(−2πi·t/len) with its f64 value.
    General(Complex<f64>),
}

impl Twiddle {
    /// e^(−2πi·t/len), `t < len/2`.
    fn of(t: usize, len: usize) -> Self {
        if t == 0 {
            Twiddle::One
        } else if 4 * t == len {
            Twiddle::MinusI
        } else if 8 * t == len {
            Twiddle::Eighth
        } else if 8 * t == 3 * len {
            Twiddle::ThreeEighths
        } else {
            Twiddle::General(root(t, len))
        }
    }

    fn value(self) -> Complex<f64> {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        match self {
            Twiddle::One => Complex::new(1.0, 0.0),
            Twiddle::MinusI => Complex::new(0.0, -1.0),
            Twiddle::Eighth => Complex::new(s, -s),
            Twiddle::ThreeEighths => Complex::new(-s, -s),
            Twiddle::General(w) => w,
        }
    }
}

/// One radix-2 butterfly on register slots `a`, `b`:
/// `t = x[b]·w; x[b] = x[a] − t; x[a] = x[a] + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterfly {
    pub a: usize,
    pub b: usize,
    pub w: Twiddle,
}

/// `j` with its low `bits` bits reversed.
fn bit_reverse(j: usize, bits: u32) -> usize {
    j.reverse_bits() >> (usize::BITS - bits)
}

/// The forward DFT of `r` values (a power of two ≥ 2) as radix-2
/// decimation-in-time butterflies on slots loaded in bit-reversed order
/// (slot `j` holds input `bit_reverse(j)`); the outputs end in natural order.
pub fn register_dft(r: usize) -> Vec<Butterfly> {
    debug_assert!(r.is_power_of_two() && r >= 2);
    let mut out = Vec::with_capacity(r / 2 * r.trailing_zeros() as usize);
    let mut len = 2;
    while len <= r {
        for start in (0..r).step_by(len) {
            for j in 0..len / 2 {
                out.push(Butterfly {
                    a: start + j,
                    b: start + j + len / 2,
                    w: Twiddle::of(j, len),
                });
            }
        }
        len *= 2;
    }
    out
}

/// f64 mirror of the generated `dft{r}` (the same butterflies in the same
/// order), in place on `x` (`r` values).
pub fn mirror_register_dft(x: &mut [Complex<f64>]) {
    let r = x.len();
    let bits = r.trailing_zeros();
    let mut s: Vec<Complex<f64>> = (0..r).map(|j| x[bit_reverse(j, bits)]).collect();
    for bf in register_dft(r) {
        let t = s[bf.b] * bf.w.value();
        s[bf.b] = s[bf.a] - t;
        s[bf.a] += t;
    }
    x.copy_from_slice(&s);
}

/// CPU mirror of `fft()` in `shaders/fft.wgsl`: the unnormalised FFT of
/// `buf` (a power of two ≥ 16 long) by the stages of [`Schedule::new`],
/// forward (`e^−`) or inverse (`e^+`, as `conj(FFT(conj z))`), with the
/// table `tw` of [`twiddles`].
pub fn mirror_fft(buf: &mut [Complex<f64>], inverse: bool, tw: &[Complex<f64>]) {
    let m = buf.len();
    debug_assert!(m.is_power_of_two() && m >= 16 && tw.len() == m);
    if inverse {
        buf.iter_mut().for_each(|v| *v = v.conj());
    }
    let mut u = vec![Complex::new(0.0, 0.0); m];
    let mut y = Vec::new();
    let mut p = 1;
    for &r in &Schedule::new(m).radices {
        u.copy_from_slice(buf);
        let (q, ts) = (m / r, m / (r * p));
        for i in 0..q {
            let k = i % p;
            y.clear();
            y.extend((0..r).map(|j| u[i + j * q] * tw[j * k * ts]));
            mirror_register_dft(&mut y);
            let base = (i - k) * r + k;
            for (j, v) in y.iter().enumerate() {
                buf[base + j * p] = *v;
            }
        }
        p *= r;
    }
    if inverse {
        buf.iter_mut().for_each(|v| *v = v.conj());
    }
}

/// `e^(−2πi t/n)` in f64: every twiddle of the device FFT, the table's and
/// the register DFTs' literals.
pub fn root(t: usize, n: usize) -> Complex<f64> {
    let a = -2.0 * std::f64::consts::PI * t as f64 / n as f64;
    Complex::new(a.cos(), a.sin())
}

/// `e^(−2πi t/m)`, `t = 0 … m − 1`, in f64 (the shader gets it rounded to f32).
pub fn twiddles(m: usize) -> Vec<Complex<f64>> {
    (0..m).map(|t| root(t, m)).collect()
}

/// The loop header over an invocation's registers that
/// [`unroll_register_loops`] unrolls.
pub const REGISTER_LOOP: &str = "for (var v = 0u; v < RV; v++) {";

/// `src` with every loop `for (var v = 0u; v < RV; v++) { … }` (its
/// closing brace at the header's indentation) replaced by `rv` blocks
/// `{ let v = 0u; … }`, … so that every register index is a constant (the
/// software adapter's compiler keeps indexed arrays in memory otherwise).
pub fn unroll_register_loops(src: &str, rv: usize) -> crate::error::Result<String> {
    let mut out = String::with_capacity(src.len() * 2);
    let mut lines = src.lines();
    while let Some(line) = lines.next() {
        if line.trim() != REGISTER_LOOP {
            out.push_str(line);
            out.push('\n');
            continue;
        }
        let indent = &line[..line.len() - line.trim_start().len()];
        let close = format!("{indent}}}");
        let mut body = Vec::new();
        loop {
            match lines.next() {
                Some(l) if l == close => break,
                Some(l) => body.push(l),
                None => {
                    return Err(crate::error::Error::Backend(format!(
                        "shaders/fft.wgsl: `{REGISTER_LOOP}` without its closing brace"
                    )))
                }
            }
        }
        for v in 0..rv {
            let _ = writeln!(out, "{indent}{{\n{indent}    let v = {v}u;");
            for l in &body {
                out.push_str(l);
                out.push('\n');
            }
            let _ = writeln!(out, "{close}");
        }
    }
    Ok(out)
}

/// Marks the start of the generated part of `shaders/fft.wgsl`.
pub const GENERATED_BEGIN: &str = "// GENERATED BEGIN";
/// Marks its end.
pub const GENERATED_END: &str = "// GENERATED END";

/// An f64 as a WGSL abstract-float literal (17 significant digits: the
/// conversion to f32 then rounds once).
fn lit(v: f64) -> String {
    format!("{v:.17e}")
}

/// The WGSL of the forward register DFT of `r` values, `fn dft{r}`.
fn emit_register_dft(out: &mut String, r: usize) {
    let bits = r.trailing_zeros();
    let _ = writeln!(
        out,
        "// Forward DFT of {r} values in registers: radix-2 decimation in time,\n\
         // inputs loaded bit-reversed, outputs in natural order.\n\
         fn dft{r}(a: array<vec2<f32>, {r}>) -> array<vec2<f32>, {r}> {{\n    var x: array<vec2<f32>, {r}>;"
    );
    for j in 0..r {
        let _ = writeln!(out, "    x[{j}] = a[{}];", bit_reverse(j, bits));
    }
    let _ = writeln!(out, "    var t: vec2<f32>;");
    for Butterfly { a, b, w } in register_dft(r) {
        let t = match w {
            Twiddle::One => format!("x[{b}]"),
            Twiddle::MinusI => format!("vec2<f32>(x[{b}].y, -x[{b}].x)"),
            Twiddle::Eighth => {
                format!("SQRT1_2 * vec2<f32>(x[{b}].x + x[{b}].y, x[{b}].y - x[{b}].x)")
            }
            Twiddle::ThreeEighths => {
                format!("SQRT1_2 * vec2<f32>(x[{b}].y - x[{b}].x, -x[{b}].x - x[{b}].y)")
            }
            Twiddle::General(c) => {
                format!("cmul(x[{b}], vec2<f32>({}, {}))", lit(c.re), lit(c.im))
            }
        };
        let _ = writeln!(
            out,
            "    t = {t}; x[{b}] = x[{a}] - t; x[{a}] = x[{a}] + t;"
        );
    }
    let _ = writeln!(out, "    return x;\n}}\n");
}

/// The generated part of `shaders/fft.wgsl` for size `m`: the size
/// constants, one register DFT per radix and `fft()`, every stage unrolled.
pub fn generated_wgsl(m: usize) -> String {
    let sch = Schedule::new(m);
    let (wg, rv) = (sch.workgroup(), sch.per_invocation());
    let (first, last) = (sch.radices[0], sch.radices[sch.radices.len() - 1]);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{GENERATED_BEGIN} by src/cwt/gpu/fft_stages.rs (`generated_wgsl`) for M = {m}: stages {:?}.\n\
         // FFT size.\nconst M: u32 = {m}u;\n\
         // Invocations per workgroup: M over the largest radix.\nconst WG: u32 = {wg}u;\n\
         // Complex values per invocation: the largest radix.\nconst RV: u32 = {rv}u;\n\
         // Radix of the first stage (register v = b·R_FIRST + r holds input lid + b·WG + r·M/R_FIRST).\n\
         const R_FIRST: u32 = {first}u;\n\
         // Radix of the last stage (register v = b·R_LAST + r holds output lid + b·WG + r·M/R_LAST).\n\
         const R_LAST: u32 = {last}u;\n",
        sch.radices
    );
    let mut radices = sch.radices.clone();
    radices.sort_unstable();
    radices.dedup();
    for &r in &radices {
        emit_register_dft(&mut out, r);
    }
    let _ = writeln!(
        out,
        "// The forward FFT of the M values spread over the workgroup's registers\n\
         // (`u`, see R_FIRST) into its registers (see R_LAST). Uses `buf`; every\n\
         // invocation of the workgroup must call it.\n\
         fn fft(lid: u32, u0: array<vec2<f32>, RV>) -> array<vec2<f32>, RV> {{\n    var u = u0;"
    );
    let mut p = 1;
    let n_stages = sch.radices.len();
    for (s, &r) in sch.radices.iter().enumerate() {
        let q = m / r;
        let per = rv / r; // butterflies per invocation
        let _ = writeln!(out, "    // Stage {s}: radix {r}, span {p}.");
        if s > 0 {
            // Load this stage's inputs from `buf` (the previous stage's store
            // is complete after its barrier).
            for b in 0..per {
                for j in 0..r {
                    let _ = writeln!(
                        out,
                        "    u[{}] = buf[lid + {}u];",
                        b * r + j,
                        b * wg + j * q
                    );
                }
            }
            if s + 1 < n_stages {
                let _ = writeln!(out, "    workgroupBarrier();");
            }
        }
        for b in 0..per {
            let _ = writeln!(out, "    {{\n        let i = lid + {}u;", b * wg);
            if p > 1 {
                let _ = writeln!(
                    out,
                    "        let k = i & {}u;\n        let ts = k * {}u;",
                    p - 1,
                    m / (r * p)
                );
            }
            let args: Vec<String> = (0..r)
                .map(|j| {
                    let v = b * r + j;
                    if p == 1 || j == 0 {
                        format!("u[{v}]")
                    } else {
                        format!("cmul(u[{v}], twiddles[{j}u * ts])")
                    }
                })
                .collect();
            let _ = writeln!(
                out,
                "        let y = dft{r}(array<vec2<f32>, {r}>({}));",
                args.join(", ")
            );
            if s + 1 < n_stages {
                let base = if p == 1 {
                    format!("i * {r}u")
                } else {
                    format!("(i - k) * {r}u + k")
                };
                let _ = writeln!(out, "        let j = {base};");
                for j in 0..r {
                    let _ = writeln!(out, "        buf[j + {}u] = y[{j}];", j * p);
                }
            } else {
                for j in 0..r {
                    let _ = writeln!(out, "        u[{}] = y[{j}];", b * r + j);
                }
            }
            let _ = writeln!(out, "    }}");
        }
        if s + 1 < n_stages {
            let _ = writeln!(out, "    workgroupBarrier();");
        }
        p *= r;
    }
    let _ = writeln!(out, "    return u;\n}}\n{GENERATED_END}");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive_dft(x: &[Complex<f64>], inverse: bool) -> Vec<Complex<f64>> {
        let m = x.len();
        let sign = if inverse { 1.0 } else { -1.0 };
        (0..m)
            .map(|k| {
                x.iter()
                    .enumerate()
                    .fold(Complex::new(0.0, 0.0), |acc, (t, &v)| {
                        let a = sign * 2.0 * std::f64::consts::PI * ((k * t) % m) as f64 / m as f64;
                        acc + v * Complex::new(a.cos(), a.sin())
                    })
            })
            .collect()
    }

    fn max_err(a: &[Complex<f64>], b: &[Complex<f64>]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(g, w)| (g - w).norm())
            .fold(0.0, f64::max)
    }

    fn signal(m: usize) -> Vec<Complex<f64>> {
        (0..m)
            .map(|t| Complex::new((t as f64 * 0.37).sin() + 0.1, (t as f64 * 1.3).cos()))
            .collect()
    }

    #[test]
    fn register_dfts_are_the_dft() {
        for r in [2usize, 4, 8, 16, 32, 64] {
            let x = signal(r);
            let mut got = x.clone();
            mirror_register_dft(&mut got);
            let err = max_err(&got, &naive_dft(&x, false));
            assert!(err < 1e-12 * r as f64, "r {r}: {err}");
        }
    }

    #[test]
    fn mirror_fft_is_the_dft_at_every_size() {
        let mut m = 16;
        while m <= 8192 {
            let x = signal(m);
            let tw = twiddles(m);
            for inverse in [false, true] {
                let mut got = x.clone();
                mirror_fft(&mut got, inverse, &tw);
                let want = if m <= 2048 {
                    naive_dft(&x, inverse)
                } else {
                    // The naive DFT is O(m²): compare against rustfft.
                    let mut v = x.clone();
                    let mut planner = rustfft::FftPlanner::<f64>::new();
                    if inverse {
                        planner.plan_fft_inverse(m).process(&mut v);
                    } else {
                        planner.plan_fft_forward(m).process(&mut v);
                    }
                    v
                };
                let err = max_err(&got, &want);
                assert!(err < 1e-11 * m as f64, "m {m} inverse {inverse}: {err}");
            }
            m *= 2;
        }
    }

    #[test]
    fn schedules_split_the_bits_evenly() {
        let radices = |m| Schedule::new(m).radices;
        assert_eq!(radices(16), [4, 4]);
        assert_eq!(radices(32), [4, 4, 2]);
        assert_eq!(radices(64), [8, 8]);
        assert_eq!(radices(128), [16, 8]);
        assert_eq!(radices(512), [8, 8, 8]);
        assert_eq!(radices(2048), [16, 16, 8]);
        assert_eq!(radices(4096), [16, 16, 16]);
        assert_eq!(radices(8192), [32, 16, 16]);
        let mut m = 16;
        while m <= 8192 {
            let s = Schedule::new(m);
            assert_eq!(s.radices.iter().product::<usize>(), m);
            assert!(s.radices.windows(2).all(|w| w[0] >= w[1]));
            assert!(s.per_invocation() <= 1 << MAX_RADIX_LOG2 || m > 4096);
            assert!(s.workgroup() >= 8 || m < 32, "m {m}");
            assert!(s.workgroup() <= MAX_WORKGROUP, "m {m}");
            m *= 2;
        }
    }

    #[test]
    fn literal_twiddles_carry_full_precision() {
        // 17 significant digits round-trip an f64 exactly.
        let w = Twiddle::of(3, 64).value();
        assert_eq!(lit(w.re).parse::<f64>().unwrap(), w.re);
        assert_eq!(Twiddle::of(16, 64), Twiddle::MinusI);
        assert_eq!(Twiddle::of(8, 64), Twiddle::Eighth);
        assert_eq!(Twiddle::of(24, 64), Twiddle::ThreeEighths);
        for (t, len) in [(16, 64), (8, 64), (24, 64), (0, 8)] {
            let a = -2.0 * std::f64::consts::PI * t as f64 / len as f64;
            let want = Complex::new(a.cos(), a.sin());
            assert!((Twiddle::of(t, len).value() - want).norm() < 1e-15);
        }
    }
}
