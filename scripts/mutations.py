#!/usr/bin/env python3
"""Deliberate physics and CWT mutations that the oracle tests must catch.

Each mutation below is applied on its own to a scratch copy of the working
tree (tracked and untracked-but-not-ignored files), the physics test binaries
are rebuilt and run, and the tests that fail are listed. A mutation that no
test catches is a hole in the oracles: the script then exits 1.

Every site a mutation touches is named (file, exact text, expected count); a
site that no longer matches makes the script stop, so it cannot silently test
nothing after a refactor.

It rebuilds once per mutation (incrementally, in its own target folder), so
it stays out of `.ci/run`. Usage:

    python3 scripts/mutations.py            # all mutations
    python3 scripts/mutations.py rdot-sign  # one, by name
    python3 scripts/mutations.py --list
    python3 scripts/mutations.py --check-sites  # every site still matches (no build)

Environment: MUTANTS_DIR (scratch copy, default $TMPDIR/driveby-mutants);
MUTANTS_TESTS (comma-separated test binaries instead of all of TESTS, for a
targeted run: a mutation is then only known caught by those; `lib` names
the crate's unit tests).
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The test binaries that hold the physics oracles.
TESTS = [
    "physics_oracles",
    "oracles_beam",
    "oracles_vehicle",
    "road_psd",
    "road_consumed",
    "oracles_supports",
    "oracles_traffic",
    "oracles_contact",
    "road_shapes",
    "cli_physics",
    "diff_maps",
    "cwt_golden",
    "contact_point",
    "compare_dsp",
    "compare",
    "gpu_vs_cpu",
    "oracles_wilson",
    "oracles_wheels",
    "stats_oracles",
    "study_keys",
    "pod",
    "bound",
    "variability",
    "wander",
    "traffic_pass",
    "lanes",
    # The crate's unit tests (the SIMD twins, the bit-for-bit rewrites).
    "lib",
]

# name -> (what it breaks, [(file, old, new, count)])
MUTATIONS = {
    "gaus2-sign": (
        "gaus2 with the textbook sign instead of PyWavelets' (-2(2t^2-1)e^-t^2)",
        [("src/cwt/wavelet.rs", "2 => -2.0 * (2.0 * p(2.0) - 1.0)", "2 => 2.0 * (2.0 * p(2.0) - 1.0)", 1)],
    ),
    "precision-ignored": (
        "the integrated table always has 2^12 points, whatever the precision",
        [(
            "src/cwt/wavelet.rs",
            "let x = grid(spec.wavelet.support(), spec.precision.table_len());",
            "let x = grid(spec.wavelet.support(), Precision::DEFAULT.table_len());",
            1,
        )],
    ),
    "gaus-support": (
        "gausN integrated over [-8, 8] (morl's support) instead of [-5, 5]",
        [("src/cwt/wavelet.rs", "Wavelet::Gaus(_) => (-5.0, 5.0),", "Wavelet::Gaus(_) => (-8.0, 8.0),", 1)],
    ),
    "psi-square-by-multiply": (
        "psi's powers folded into multiplications (t*t is not glibc's pow(t, 2))",
        [("src/cwt/wavelet.rs", "t.powf(std::hint::black_box(k))", "t.powf(k)", 1)],
    ),
    "damage-half-severity": (
        "Type 1 damage applied at half its severity (element stiffness)",
        [("src/physics/damage.rs", "Some(s) => site.ej * (1.0 - s),", "Some(s) => site.ej * (1.0 - 0.5 * s),", 1)],
    ),
    "rayleigh-beta-1pct": (
        "Rayleigh beta 1 % too large (mode 1's damping ratio 0.2 % off)",
        [("src/physics/beam.rs", "(2.0 * xi * w1 * w2 / (w1 + w2), 2.0 * xi / (w1 + w2))",
          "(2.0 * xi * w1 * w2 / (w1 + w2), 2.02 * xi / (w1 + w2))", 1)],
    ),
    "run-out-ignored": (
        "traffic: the --run-out ignored (the event ends when the last rear axle leaves)",
        [("src/physics/traffic.rs", "let leave = length + v.wheelbase() + self.run_out;",
          "let leave = length + v.wheelbase();", 1)],
    ),
    "example-no-run-out": (
        "compare worked example: records end at the exit again (the cut's end effect in the contact maps)",
        [("src/compare/synth.rs", "pub const EXAMPLE_RUN_OUT_M: f64 = 2.0;",
          "pub const EXAMPLE_RUN_OUT_M: f64 = 0.0;", 1)],
    ),
    "rayleigh-from-damaged": (
        "Rayleigh alpha, beta from the damaged beam instead of the healthy one",
        [
            (
                "src/physics/bridge.rs",
                "let (w_healthy, _) = beam::modes(&healthy)?;",
                "let (w_healthy, _) = beam::modes(&beam::assemble(spec, true))?;",
                1,
            )
        ],
    ),
    "force-sign": (
        "sign of the reported interaction force F - P",
        [
            (
                "src/physics/crossing.rs",
                "o.suspension_force[i] - vehicle.axles[i].static_load",
                "vehicle.axles[i].static_load - o.suspension_force[i]",
                1,
            )
        ],
    ),
    "rdot-sign": (
        "sign of the road rate r-dot in the suspension damper force "
        "(modal and dense solvers, initial acceleration, observed forces)",
        [
            ("src/physics/wilson/mod.rs", "a.c * (-inp.rdot)", "a.c * (inp.rdot)", 1),
            ("src/physics/wilson/lanes.rs", "a.k * inp.r + a.c * inp.rdot", "a.k * inp.r - a.c * inp.rdot", 1),
            ("src/physics/wilson/dense.rs", "a.k * inp.r + a.c * inp.rdot", "a.k * inp.r - a.c * inp.rdot", 1),
            ("src/physics/wilson/lanes.rs", "(evd - wqd - rdot)", "(evd - wqd + rdot)", 1),
            (
                "src/physics/wilson/lanes.rs",
                "inp.next[i].r + self.vs.c[i].0[l] * inp.next[i].rdot",
                "inp.next[i].r - self.vs.c[i].0[l] * inp.next[i].rdot",
                1,
            ),
            ("src/physics/wilson/dense.rs", "(evd - wqd - self.cur[i].rdot)", "(evd - wqd + self.cur[i].rdot)", 1),
        ],
    ),
    "theta-1.5": (
        "Wilson's theta 1.5 instead of 1.421 (still unconditionally stable; more numerical damping, longer period)",
        [("src/physics/wilson/mod.rs", "pub const THETA: f64 = 1.421;", "pub const THETA: f64 = 1.5;", 1)],
    ),
    "qc-tyre-damping-default": (
        "quarter-car: a given tyre damping replaced by the default (0)",
        [("src/physics/vehicle.rs", "c: tyre_c.unwrap_or(quarter::TYRE_DAMPING),", "c: quarter::TYRE_DAMPING,", 1)],
    ),
    "wheels-tyre-damping-default": (
        "half-car / lab vehicle given wheels: a given tyre damping replaced by the default (0)",
        [("src/physics/vehicle.rs", "with_wheels(v, m, k, tyre_c.unwrap_or(0.0))", "with_wheels(v, m, k, 0.0)", 1)],
    ),
    "lab-damping-override-ignored": (
        "lab vehicle: a given suspension damping ignored (Table 2's kept)",
        [("src/physics/vehicle.rs", "if let Some(c) = damping {\n                        a.c = c;",
          "if let Some(c) = damping {\n                        let _ = c;", 1)],
    ),
    "lab-stiffness-override-ignored": (
        "lab vehicle: a given suspension stiffness ignored (Table 2's kept)",
        [("src/physics/vehicle.rs", "if let Some(k) = stiffness {\n                        a.k = k;",
          "if let Some(k) = stiffness {\n                        let _ = k;", 1)],
    ),
    "lab-inertia-override-ignored": (
        "lab vehicle: a given pitch inertia ignored (the one fitted to Table 2's pitch frequency kept)",
        [("src/physics/vehicle.rs", "if let Some(i) = inertia {\n                    v.mass[1][1] = i;",
          "if let Some(i) = inertia {\n                    let _ = i;", 1)],
    ),
    "iso-class-ratio": (
        "ISO 8608 class ratio 4 -> 2 in gd_n0",
        [("src/physics/road.rs", "16e-6 * 4f64.powi(self as i32)", "16e-6 * 2f64.powi(self as i32)", 1)],
    ),
    "halfcar-load-split": (
        "half-car static load split between the axles swapped",
        [
            (
                "src/physics/vehicle.rs",
                "let p = [m * G * d[1] / wb, m * G * d[0] / wb];",
                "let p = [m * G * d[0] / wb, m * G * d[1] / wb];",
                1,
            )
        ],
    ),
    "road-file-slope": (
        "road-file interpolant: the three-point slope's weights swapped (wrong on uneven grids)",
        [
            (
                "src/physics/road.rs",
                "(h[i - 1] * del[i] + h[i] * del[i - 1])",
                "(h[i] * del[i] + h[i - 1] * del[i - 1])",
                1,
            )
        ],
    ),
    "support-spring-dropped": (
        "support springs not added to the beam's stiffness (issue 16)",
        [("src/physics/beam.rs", "k[(g, g)] += ks;", "k[(g, g)] += 0.0 * ks;", 1)],
    ),
    "support-rotation-not-clamped": (
        "a rigid rotational restraint leaves the rotation free",
        [
            (
                "src/physics/beam.rs",
                "fixed[2 * n + 1] |= s.rotational == Restraint::Rigid;",
                "fixed[2 * n + 1] |= false;",
                1,
            )
        ],
    ),
    "spans-interior-pins-dropped": (
        "a bridge given as spans gets pins at its two ends only",
        [
            (
                "src/physics/supports.rs",
                "        x += s;\n        out.push(Support::pin(x));",
                "        x += s;\n        if x >= spans.iter().sum::<f64>() {\n            out.push(Support::pin(x));\n        }",
                1,
            )
        ],
    ),
    "interval-partial-half": (
        "damage over a length: the loss in partly covered elements at half its severity",
        [("src/physics/damage.rs", "                    f *= 1.0 - severity;", "                    f *= 1.0 - 0.5 * severity;", 1)],
    ),
    "ej-table-step": (
        "EJ table read as steps (the row value) instead of linearly between rows",
        [
            (
                "src/physics/damage.rs",
                "self.ej[i] + t * (self.ej[i + 1] - self.ej[i])",
                "self.ej[i] + 0.0 * t * (self.ej[i + 1] - self.ej[i])",
                1,
            )
        ],
    ),
    "damage-list-element-shift": (
        "a damage list's element item hits the next element",
        [
            (
                "src/physics/damage.rs",
                "if (site.element_at)(*position) == e => {",
                "if (site.element_at)(*position) + 1 == e => {",
                1,
            )
        ],
    ),
    "sine-road-slope-sign": (
        "sine road shape: the slope r'(x) of the wrong sign",
        [("src/physics/road.rs", "(amplitude * s, amplitude * k * c)", "(amplitude * s, -amplitude * k * c)", 1)],
    ),
    "traffic-accel-half": (
        "traffic: the acceleration term of x(t) at half its value",
        [("src/physics/grid.rs", "0.5 * self.accel * t * t", "0.25 * self.accel * t * t", 1)],
    ),
    "traffic-rdot-no-speed": (
        "traffic: the road rate r' instead of v(t) r' under each axle",
        [("src/physics/traffic.rs", "rdot: c * slope,", "rdot: slope,", 1)],
    ),
    "fleet-gram-element": (
        "general solver: axle Gram matrix read at the wrong element for the second axle",
        [("src/physics/fleet.rs", "+ 2 * ej..];", "+ 2 * ei..];", 1)],
    ),
    "flight-weightless": (
        "unilateral contact: an airborne wheel's share of weight vanishes (no free fall)",
        [("src/physics/fleet.rs", "(-a.p, 0.0)", "(0.0, 0.0)", 1)],
    ),
    "contact-never-releases": (
        "unilateral contact: a pulled wheel stays on the road (the linear law)",
        [("src/physics/fleet.rs", "p - f >= 0.0", "p - f >= f64::NEG_INFINITY", 1)],
    ),
    "contact-delay-sign": (
        "the axle residual advances the front wheel instead of delaying it",
        [("src/physics/contact_point.rs", "let phase = -std::f64::consts::TAU * b as f64 * df * tau;", "let phase = std::f64::consts::TAU * b as f64 * df * tau;", 1)],
    ),
    "contact-damping-omega": (
        "the suspension dashpot enters the contact transfer without its iω",
        [("src/physics/contact_point.rs", "Complex::new(a.e[p] * a.k, a.e[p] * a.c * omega)", "Complex::new(a.e[p] * a.k, a.e[p] * a.c)", 1)],
    ),
    "contact-mass-sign": (
        "D(ω) = K + ω²M + iωC (inertia with the wrong sign)",
        [("src/physics/contact_point.rs", "self.k[(i, j)] - omega * omega * self.m[(i, j)]", "self.k[(i, j)] + omega * omega * self.m[(i, j)]", 1)],
    ),
    "contact-inverse-transposed": (
        "the inverse transfer matrix applied transposed (wrong axle coupling)",
        [("src/physics/contact_point.rs", "hinv[i * na + j] * a[j]", "hinv[j * na + i] * a[j]", 1)],
    ),
    "difference-sign": (
        "difference signal formed as reference - other (ΔW of the wrong sign)",
        [("src/cwt/maps.rs", ".map(|(a, b)| (a - b) as f32)", ".map(|(a, b)| (b - a) as f32)", 1)],
    ),
    "sinc-cutoff-halved": (
        "dsp: the sinc's argument uses f_c instead of 2 f_c (cutoff halved)",
        [("src/dsp/sinc.rs", "let u = 2.0 * self.cutoff_hz * d;", "let u = self.cutoff_hz * d;", 1)],
    ),
    "compare-constant-speed-grid": (
        "compare: map rows carried to position at the mean speed instead of through x(t)",
        [(
            "src/compare/align.rs",
            "let at = interp::linear_many(&a.x_front, &times, grid);",
            "let at: Vec<f64> = grid.iter().map(|x| (x - a.x_front[0]) / a.mean_speed).collect();",
            1,
        )],
    ),
    "compare-entry-swapped": (
        "compare: entry time read from the table t(x) the wrong way round",
        [("src/compare/align.rs", "let entry_s = interp::linear(x_w, t_w, 0.0);", "let entry_s = interp::linear(t_w, x_w, 0.0);", 1)],
    ),
    # Issue 15: contact-point channels in `driveby compare`.
    "joint-location-no-guard": (
        "joint location searched up to the supports (no cone-of-influence guard)",
        [("src/study/indicators.rs", "let guard = g.kernel.wavelet.coi_scales() * scale(front.1).max(scale(rear.1));", "let guard = 0.0 * scale(front.1).max(scale(rear.1));", 1)],
    ),
    "compare-joint-delay-halved": (
        "compare: the rear wheel's row read half a wheelbase behind instead of a whole one",
        [("src/compare/mod.rs", "let tau = v.wheelbase() / axes.dx_m;", "let tau = 0.5 * v.wheelbase() / axes.dx_m;", 1)],
    ),
    "contact-oracle-no-accel-term": (
        "the moving-wheel road acceleration without its x''·r' term (test oracle)",
        [("tests/contact_point.rs", "xd * xd * d2 + xdd * d1", "xd * xd * d2", 1)],
    ),
    # Issue 14, the GPU FFT path (caught by gpu_vs_cpu on lavapipe or a GPU).
    "fft-inverse-conj": (
        "fft.wgsl: the inverse FFT without its input conjugation (conj(FFT(conj z)) becomes conj(FFT(z)))",
        [("shaders/fft.wgsl", "u[v] = vec2<f32>(z.x, -z.y);", "u[v] = z;", 1)],
    ),
    "fft-output-index": (
        "fft.wgsl: the last stage's outputs placed with the first stage's stride M/R_FIRST",
        [("shaders/fft.wgsl", "return lid + (v / R_LAST) * WG + (v % R_LAST) * (M / R_LAST);",
          "return lid + (v / R_LAST) * WG + (v % R_LAST) * (M / R_FIRST);", 1)],
    ),
    "fft-stage-twiddle-stride": (
        "fft_stages.rs: the generated stages' twiddle stride M/(R·p) taken as M/(2R·p)",
        [("src/cwt/gpu/fft_stages.rs", "                    p - 1,\n                    m / (r * p)\n",
          "                    p - 1,\n                    m / (2 * r * p)\n", 1)],
    ),
    "fft-register-bitreverse": (
        "fft_stages.rs: the generated register DFTs load their inputs in natural order",
        [("src/cwt/gpu/fft_stages.rs", 'let _ = writeln!(out, "    x[{j}] = a[{}];", bit_reverse(j, bits));',
          'let _ = writeln!(out, "    x[{j}] = a[{}];", j);', 1)],
    ),
    "fft-register-eighth": (
        "fft_stages.rs: the generated register DFTs' e^(-iπ/4) conjugated",
        [("src/cwt/gpu/fft_stages.rs", 'format!("SQRT1_2 * vec2<f32>(x[{b}].x + x[{b}].y, x[{b}].y - x[{b}].x)")',
          'format!("SQRT1_2 * vec2<f32>(x[{b}].x - x[{b}].y, x[{b}].y + x[{b}].x)")', 1)],
    ),
    "fft-pair-packing": (
        "fft.rs: the pair spectrum packed as Ka - i·Kb (scale b's row negated)",
        [("src/cwt/gpu/fft.rs", "spectra.extend(ka.iter().zip(&kb).map(|(x, y)| x + i * y));",
          "spectra.extend(ka.iter().zip(&kb).map(|(x, y)| x - i * y));", 1)],
    ),
    "fft-kernel-lead": (
        "fft.rs: kernel taps rotated by +A instead of -A (overlap-save blocks misaligned)",
        [("src/cwt/gpu/fft.rs", "buf[(d - a).rem_euclid(m as isize) as usize].re = ek / m as f64;",
          "buf[(d + a).rem_euclid(m as isize) as usize].re = ek / m as f64;", 1)],
    ),
    "fft-mirror-inverse": (
        "fft_stages.rs: the CPU mirror's inverse FFT runs forward (no conjugations)",
        [("src/cwt/gpu/fft_stages.rs", "        buf.iter_mut().for_each(|v| *v = v.conj());\n",
          "        buf.iter_mut().for_each(|v| *v = *v);\n", 2)],
    ),
    # Issue 14 follow-up: reuse, timestamps, calibration (gpu_vs_cpu).
    "params-one-slot": (
        "bindings.rs: every dispatch of a chunk reads the parameter slot at offset 0",
        [("src/cwt/gpu/bindings.rs", "Ok(offset as u32)", "Ok(0)", 1)],
    ),
    "bind-cache-not-invalidated": (
        "backend/transfer.rs: a reallocated work buffer's bind groups are kept (stale groups, old buffers alive)",
        [("src/cwt/gpu/backend/transfer.rs", "if let Some(old) = self.buffers.insert(name, b.clone()) {\n            self.binds.forget(&old);",
          "if let Some(old) = self.buffers.insert(name, b.clone()) {\n            let _ = old;", 1)],
    ),
    "timestamp-unit": (
        "timestamps.rs: ticks x period taken as microseconds instead of nanoseconds",
        [("src/cwt/gpu/timestamps.rs", "ticks as f64 * period_ns as f64 * 1e-9", "ticks as f64 * period_ns as f64 * 1e-6", 1)],
    ),
    "timestamp-period-ignored": (
        "timestamps.rs: the queue's timestamp period ignored (1 ns per tick assumed)",
        [("src/cwt/gpu/timestamps.rs", "ticks_to_seconds(ticks, period_ns)", "ticks_to_seconds(ticks, 1.0)", 1)],
    ),
    "calibration-ignored": (
        "fft.rs: the device plan chooses with the stated constants whatever the calibration says",
        [("src/cwt/gpu/fft.rs", "cost::choose_with(&gpu_model_with(constants, max_fft), n, &lens);",
          "cost::choose_with(&gpu_model(max_fft), n, &lens);", 1)],
    ),
    "calibration-bound-unchecked": (
        "calibration/mod.rs: constants above 1e6 ns accepted",
        [("src/cwt/gpu/calibration/mod.rs", "v.is_finite() && v > 0.0 && v <= MAX_CONSTANT_NS", "v.is_finite() && v > 0.0", 1)],
    ),
    # Issue 29: statistics, compare's z and the study keys (stats_oracles, study_keys).
    "damping-key-ignored": (
        "study key damping (bridge damping ratio) ignored: the preset's ratio is used",
        [("src/study/spec/resolve.rs", "beam.damping = d;", "let _ = d;", 1)],
    ),
    "threshold-all-runs": (
        "stats: the threshold set on all runs' h0 instead of the even (threshold) half",
        [("src/study/stats.rs", "threshold(&thr_half, pfa)", "threshold(h0, pfa)", 1)],
    ),
    "bootstrap-threshold-fixed": (
        "stats: the bootstrap's PD uses the threshold half as it is, not the resampled one",
        [("src/study/stats.rs", "pds.push(frac_above(&a1, threshold(&t, pfa)));",
          "pds.push(frac_above(&a1, threshold(&thr_half, pfa)));", 1)],
    ),
    "z-no-baseline-term": (
        "compare: z over S*sqrt(1/n) instead of S*sqrt(1/n + 1/n_B) (the baseline mean's own spread dropped)",
        [("src/compare/mod.rs", "(1.0 / n_avg + 1.0 / nb).sqrt()", "(1.0 / n_avg).sqrt()", 1)],
    ),
    # Issue 24: POD and the linear bound.
    "pod-delta-sign": (
        "POD delta method: d(mu)/d(beta1) = +mu/beta1 instead of -mu/beta1",
        [("src/study/pod/fit.rs", "[-1.0 / b1, -mu / b1, 0.0]", "[-1.0 / b1, mu / b1, 0.0]", 1)],
    ),
    "pod-logit-is-probit": (
        "the hit/miss logit link evaluated as the probit (normal CDF)",
        [("src/study/pod/fit.rs", "Link::Logit => 1.0 / (1.0 + (-z).exp()),", "Link::Logit => dist::cdf(z),", 1)],
    ),
    "pod-threshold-quantile": (
        "POD decision threshold at the PFA quantile of h0 instead of 1 - PFA",
        [(
            "src/study/pod/analysis.rs",
            "stats::threshold(&h0_even, plan.false_alarm)",
            "stats::threshold(&h0_even, 1.0 - plan.false_alarm)",
            1,
        )],
    ),
    "bound-train-on-odd": (
        "the linear bound trained on the odd runs it is measured on",
        [(
            "src/study/bound.rs",
            "let (e0, e1) = (half(&f.h0, p, false), half(&f.h1, p, false));",
            "let (e0, e1) = (half(&f.h0, p, true), half(&f.h1, p, true));",
            1,
        )],
    ),
    # Issue 23: variability and the apparent profile.
    "temperature-damping-fixed": (
        "the EJ factor's shortcut keeps the Rayleigh alpha instead of scaling it by sqrt(f)",
        [("src/physics/bridge.rs", "out.rayleigh = (self.rayleigh.0 * r, self.rayleigh.1 / r);", "out.rayleigh = (self.rayleigh.0, self.rayleigh.1 / r);", 1)],
    ),
    "temperature-omega-linear": (
        "every omega scaled by f instead of sqrt(f)",
        [("src/physics/bridge.rs", "out.omega.iter_mut().for_each(|w| *w *= r);", "out.omega.iter_mut().for_each(|w| *w *= factor);", 1)],
    ),
    "accel-rdot-entry-speed": (
        "an accelerating axle's road rate uses the entry speed, not v(t)",
        [("src/physics/crossing.rs", "let (xf, v) = (drive.x(t), drive.v(t));", "let (xf, v) = (drive.x(t), drive.speed);", 1)],
    ),
    "profile-no-b0": (
        "the double integral drops the mean acceleration's b0 t^2/2",
        [("src/physics/contact_point.rs", "*v += 0.5 * b0 * t * t;", "*v += 0.0 * b0 * t * t;", 1)],
    ),
    "profile-no-time-detrend": (
        "the free line of the double integral left in time (removed in position only)",
        [("src/study/simulate.rs", "z.iter_mut().for_each(|z| detrend(z));", "z.iter_mut().for_each(|_| ());", 1)],
    ),
    "sensor-density-fs": (
        "the white noise rms by rho*sqrt(fs) instead of rho*sqrt(fs/2)",
        [("src/study/sensor.rs", "self.density_ug * MICRO_G * (0.5 * fs).sqrt()", "self.density_ug * MICRO_G * fs.sqrt()", 1)],
    ),
    "adc-no-gravity": (
        "the ADC quantises the acceleration without the 1 g the sensor sees",
        [("src/study/sensor.rs", "let off = if self.gravity { G } else { 0.0 };", "let off = 0.0;", 1)],
    ),
    "load-static-fixed": (
        "a loaded vehicle keeps its nominal axle loads",
        [("src/physics/vehicle.rs", "a.static_load = wheel + (a.static_load - wheel) * mass_factor;", "a.static_load = wheel + (a.static_load - wheel);", 1)],
    ),
    "campaign-on-baseline": (
        "the campaign offset added to the baseline groups too",
        [("src/study/jobs.rs", "let monitoring = g == 1 || g == 3;", "let monitoring = true;", 1)],
    ),
    "locked-no-speed-squared": (
        "the locked axles' contact accelerations c²·Z″ without c²",
        [("src/physics/locked.rs", "o[b] = s * (c2 * w);", "o[b] = s * w;", 1)],
    ),
    "curvature-over-v": (
        "the curvature divided by v instead of v²",
        [("src/physics/locked.rs", "(a - sign * accel[m] * u / v) / (v * v)", "(a - sign * accel[m] * u / v) / v", 1)],
    ),
    "curvature-mirror-sign": (
        "the mirror half's velocity not negated in the a·ż/v term",
        [("src/physics/locked.rs", "(a - sign * accel[m] * u / v) / (v * v)", "(a - accel[m] * u / v) / (v * v)", 1)],
    ),
    "frame-mirror-not-reversed": (
        "the mirror half carried to the grid but not reversed back",
        [("src/physics/locked.rs", "out.extend(map(&back).into_iter().rev());", "out.extend(map(&back));", 1)],
    ),
    "compare-lead-off-grid": (
        "a compare record's lead-in not put on a grid point",
        [("src/compare/locked.rs", "(d.min(MAX_LEAD_M) / dx).floor().max(0.0) * dx", "d.min(MAX_LEAD_M).max(0.0)", 1)],
    ),
    "locked-no-approach": (
        "the locked channels take the record from the entry (no approach)",
        [("src/study/simulate.rs", "let lead = c.approach_axle_acc.first().map_or(0, |a| a.len());", "let lead = 0;", 1)],
    ),
    # Issue 23: wheel-path wander on an isotropic surface.
    "wander-ratio-density": (
        "the lateral wavenumber ratio u = s/(1 - s^2) instead of s/sqrt(1 - s^2) (another surface, not isotropic)",
        [("src/physics/road.rs", "s / (1.0 - s * s).sqrt()", "s / (1.0 - s * s)", 1)],
    ),
    "wander-phase-half": (
        "the plane wave's lateral phase pi*m*y instead of 2*pi*m*y",
        [("src/physics/road.rs", "phase += std::f64::consts::TAU * m * spec.track;", "phase += std::f64::consts::PI * m * spec.track;", 1)],
    ),
    "wander-not-consumed": (
        "a pass's drawn wander never reaches its road",
        [("src/study/simulate.rs", "spec.road.track = draw.wander;", "", 1)],
    ),
    "wander-mass-stream": (
        "the wander draw reuses the body mass's stream (not independent)",
        [("src/study/jobs.rs", "wander: per(SRC_WANDER, v.wander.pass)", "wander: per(SRC_MASS, v.wander.pass)", 1)],
    ),
    # Issue 23: other traffic during a pass.
    "traffic-start-zero": (
        "the other vehicle starts at the entry whatever its drawn gap",
        [("src/study/simulate.rs", "                start: o.start,", "                start: 0.0 * o.start,", 1)],
    ),
    "traffic-presence-inverted": (
        "another vehicle present where the uniform is above the probability",
        [("src/study/jobs.rs", "(pass_uniform(mc.seed, r, SRC_TRAFFIC, g, p) + 1.0) < t.probability", "(pass_uniform(mc.seed, r, SRC_TRAFFIC, g, p) + 1.0) > t.probability", 1)],
    ),
    "traffic-gap-range": (
        "the gap drawn on [min, min + max] instead of [min, max]",
        [("src/study/jobs.rs", "t.gap.0 + (t.gap.1 - t.gap.0) * u", "t.gap.0 + t.gap.1 * u", 1)],
    ),
    "traffic-others-unloaded": (
        "the other vehicles' axles recorded but their load never reaching the bridge",
        [("src/physics/crossing.rs", ".chain(others.iter().map(|o| &o.vehicle))", ".chain(others.iter().map(|_| vehicle))", 1)],
    ),
    "compare-profile-no-detrend": (
        "compare's apparent profiles keep the double integral's free line",
        [("src/compare/profile.rs", "z.iter_mut().for_each(|z| detrend(z));", "z.iter_mut().for_each(|_| ());", 1)],
    ),
    "compare-profile-not-to-position": (
        "compare's apparent profiles taken sample by sample, not carried to the grid by x(t)",
        [("src/compare/profile.rs", "z.iter().map(|z| plan.apply(z)).collect();", "z.iter().map(|z| { let mut v = z.clone(); v.resize(n, 0.0); v }).collect();", 1)],
    ),
    # Issue 29: cargo-mutants' survivors, pinned since.
    "mc-moments-constant": (
        "h0/h1 mean and sd replaced by a constant (cargo-mutants survivor in mean_std)",
        [("src/study/stats.rs", "    (m, v.sqrt())\n}", "    (1.0, 1.0)\n}", 1)],
    ),
    "pd-counts-ties": (
        "PD and PFA count runs at the threshold as above it (cargo-mutants survivor in frac_above)",
        [("src/study/stats.rs", "x.iter().filter(|&&v| v > th).count()", "x.iter().filter(|&&v| v >= th).count()", 1)],
    ),
    "bootstrap-guard-and": (
        "the bootstrap's empty-input guard needing both hypotheses empty (NaN AUC for an empty h1; cargo-mutants survivor)",
        [("src/study/stats.rs", "    if h0.is_empty() || h1.is_empty() || thr_half.is_empty() {", "    if h0.is_empty() && h1.is_empty() || thr_half.is_empty() {", 1)],
    ),
    # Issue 25: the faster paths, each bit-identical to the one it replaces;
    # what catches them are the bit-for-bit unit tests (`lib`).
    "avx512-halves-swapped": (
        "AVX-512 dot products fed high half before low (the sums' order changes)",
        [("src/physics/wilson/kernels/avx512.rs", "for h in 0..2 {", "for h in [1, 0] {", 2)],
    ),
    "floor-sign-of-zero": (
        "road floor without the sign of zero (floor(-0.0) = +0.0)",
        [("src/physics/road.rs", "(if t > s { t - 1.0 } else { t }).copysign(s)", "(if t > s { t - 1.0 } else { t })", 1)],
    ),
    "approach-elimination-multiplier": (
        "the approach's once-eliminated system stores half its first multipliers",
        [("src/physics/wilson/lanes.rs", "                f[r][col] = m;", "                f[r][col] = if col == 0 { 0.5 * m } else { m };", 1)],
    ),
    "road-ahead-shifted": (
        "the road looked up one step ahead of the step it is for",
        [("src/physics/crossing.rs", "let t = grid.time(step + k);", "let t = grid.time(step + k + 1);", 1)],
    ),
    "inverse-table-key-without-stiffness": (
        "the shared contact-point inverse table keyed without the vehicle's stiffness",
        [("src/physics/contact_point.rs", "for m in [&t.m, &t.k, &t.c] {", "for m in [&t.m, &t.c] {", 1)],
    ),
    "inverse-table-key-without-cutoff": (
        "the shared contact-point inverse table keyed without the cutoff",
        [("src/physics/contact_point.rs", "let mut bits = vec![fs.to_bits(), big as u64, cutoff_hz.to_bits()];", "let mut bits = vec![fs.to_bits(), big as u64];", 1)],
    ),
    # Issue 28: the complex wavelets (MUTANTS_TESTS=lib,cwt_complex,cwt_golden).
    "complex-conjugate-dropped": (
        "the imaginary table without PyWavelets' conjugate",
        [("src/cwt/wavelet.rs", "                        -(acc * step)", "                        acc * step", 1)],
    ),
    "complex-params-not-float32": (
        "B and C used as given, not rounded to float32 as PyWavelets stores them",
        [("src/cwt/wavelet.rs", "f64::from(self.0 as f32)", "self.0", 1)],
    ),
    "complex-cf-unfolded": (
        "the complex centre frequency's argmax not folded to min(k, len - k)",
        [("src/cwt/wavelet.rs", "best.0.min(len - best.0)", "best.0", 1)],
    ),
    "cmor-norm-without-pi": (
        "the complex Morlet normalised by sqrt(B) instead of sqrt(pi B)",
        [("src/cwt/wavelet.rs", "let norm = (PI * fb).sqrt();", "let norm = fb.sqrt();", 1)],
    ),
    "fbsp-order-ignored": (
        "the B-spline's sinc raised to the power 1 whatever M",
        [("src/cwt/wavelet.rs", "let s = (u.sin() / u).powf(m);", "let s = u.sin() / u;", 1)],
    ),
    # Issue 25 item 3: crossings in SIMD lanes (MUTANTS_TESTS=lanes).
    "lanes-share-inputs-despite-offsets": (
        "a lane takes an earlier lane's road and drive inputs though its axle offsets differ",
        [("src/physics/lanes.rs", "    bits.extend(v.axles.iter().map(|x| x.offset.to_bits()));\n", "", 1)],
    ),
    "lanes-suspension-of-lane-0": (
        "every lane's suspension force uses lane 0's bridge deflection under the axle",
        [("src/physics/wilson/lanes.rs", "(wq.0[l], wqd.0[l]) = self.modes[l].w_axle[i];", "(wq.0[l], wqd.0[l]) = self.modes[0].w_axle[i];", 1)],
    ),
    "lanes-at-rest-while-lane-0-is": (
        "the once-eliminated at-rest system solves every lane while lane 0's bridge is at rest",
        [("src/physics/wilson/lanes.rs", "        if any_active {", "        if active[0] {", 1)],
    ),
    "lanes-identical-despite-bridge": (
        "a crossing is copied from an earlier one on another bridge model",
        [("src/physics/lanes.rs", "std::ptr::eq(a.job.bridge, b.job.bridge) && a.vehicle", "a.vehicle", 1)],
    ),
    "lanes-identical-despite-vehicle": (
        "a crossing is copied from an earlier one by another vehicle",
        [("src/physics/lanes.rs", "&& a.vehicle == b.vehicle && same_inputs", "&& same_inputs", 1)],
    ),
    "lanes-retired-a-step-early": (
        "a lane is retired (its modal passes skipped) one step before its record ends",
        [("src/physics/lanes.rs", "            if step == totals[l] {", "            if step + 1 == totals[l] {", 1)],
    ),
    "lanes-record-stops-a-step-early": (
        "a lane's record stops one step before its grid ends",
        [("src/physics/lanes.rs", "            if step <= totals[l] {\n                let s = &solver;", "            if step < totals[l] {\n                let s = &solver;", 1)],
    ),
    # Issue 25, the passes that differ: each lane its own step Δt, warm
    # bridges shared (MUTANTS_TESTS=lanes).
    "lanes-vehicle-steps-by-lane-0s-dt": (
        "every lane's vehicle part of the step uses lane 0's integration constants",
        [("src/physics/wilson/lanes.rs", "Lane(std::array::from_fn(|l| g(&co[l])))", "Lane(std::array::from_fn(|_| g(&co[0])))", 1)],
    ),
    "lanes-modes-step-by-lane-0s-dt": (
        "every lane's modal right-hand side pass uses lane 0's integration constants",
        [("src/physics/wilson/lanes.rs", "kernels::rhs::<SIMD>(&co[l], &r,", "kernels::rhs::<SIMD>(&co[0], &r,", 1)],
    ),
    "fleet-wide-build-differs": (
        "the fleet solver's AVX-512 build is another computation (its modal velocities nudged each step): MUTANTS_TESTS=lib",
        [("src/physics/fleet.rs", "kernels::AVX512 => return unsafe { self.step_once_avx512(next, tau) },", "kernels::AVX512 => {\n                self.st.qd[0] *= 1.0 + 1e-15;\n                return unsafe { self.step_once_avx512(next, tau) };\n            }", 1)],
    ),
    "fleet-shape-rows-shifted": (
        "the fleet solver's axle shape reads the element's Φ rows one DOF off (MUTANTS_TESTS=oracles_traffic,traffic_pass,oracles_contact)",
        [("src/physics/fleet.rs", "let rows = [0, 1, 2, 3].map(|k| bridge.phi_row(2 * e + k));", "let rows = [1, 2, 3, 4].map(|k| bridge.phi_row((2 * e + k).min(bridge.full_dofs() - 1)));", 1)],
    ),
    "fleet-loads-at-t-and-t-dt-swapped": (
        "the fleet solver's bridge loads at t and t + dt trade places (MUTANTS_TESTS=oracles_traffic,traffic_pass,oracles_contact)",
        [("src/physics/fleet.rs", "let (f_cur, f_next) = (fc[i], fnx[i]);", "let (f_cur, f_next) = (fnx[i], fc[i]);", 1)],
    ),
    "warm-bridge-shared-across-temperatures": (
        "passes at different temperatures share the first one's bridge model",
        [("src/study/simulate.rs", ".find(|(b, f, _)| std::ptr::eq(*b, bridge) && *f == bits)", ".find(|(b, _, _)| std::ptr::eq(*b, bridge))", 1)],
    ),
}


def copy_tree(dst):
    """Copies tracked and untracked-but-not-ignored files into dst (keeping dst/target)."""
    files = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    ).stdout.split(b"\0")
    for f in files:
        if not f:
            continue
        rel = f.decode()
        src = os.path.join(ROOT, rel)
        if not os.path.isfile(src):
            continue
        out = os.path.join(dst, rel)
        os.makedirs(os.path.dirname(out), exist_ok=True)
        with open(src, "rb") as a:
            data = a.read()
        if os.path.exists(out):
            with open(out, "rb") as b:
                if b.read() == data:
                    continue
        with open(out, "wb") as b:
            b.write(data)


def run_tests(dst):
    """Builds and runs the physics tests (or those MUTANTS_TESTS names,
    comma-separated, to narrow a run); returns (build ok, failed test
    names, log)."""
    cmd = ["cargo", "test", "--no-fail-fast", "--quiet"]
    narrow = [t for t in os.environ.get("MUTANTS_TESTS", "").split(",") if t]
    for t in narrow or TESTS:
        cmd += ["--lib"] if t == "lib" else ["--test", t]
    p = subprocess.run(cmd, cwd=dst, capture_output=True, text=True)
    log = p.stdout + p.stderr
    failed = sorted(set(re.findall(r"^test (\S+) \.\.\. FAILED", log, re.M)))
    # Failures listed in the summary block ("failures:\n    name").
    for block in re.findall(r"^failures:\n((?:    \S+\n)+)", log, re.M):
        failed = sorted(set(failed) | {l.strip() for l in block.splitlines() if l.strip()})
    built = "error[E" not in log and "could not compile" not in log
    return built, failed, log


def apply(dst, sites):
    saved = {}
    for path, old, new, count in sites:
        full = os.path.join(dst, path)
        text = saved.get(path)
        if text is None:
            with open(full) as f:
                text = f.read()
            saved[path] = text
        with open(full) as f:
            cur = f.read()
        n = cur.count(old)
        if n != count:
            raise SystemExit(f"mutation site changed: {path}: {old!r} found {n} times, expected {count}")
        with open(full, "w") as f:
            f.write(cur.replace(old, new))
    return saved


def restore(dst, saved):
    for path, text in saved.items():
        with open(os.path.join(dst, path), "w") as f:
            f.write(text)


def main(argv):
    if "--list" in argv:
        for k, (what, sites) in MUTATIONS.items():
            print(f"{k}: {what}")
            for path, old, new, count in sites:
                print(f"    {path} ({count}x): {old}  ->  {new}")
        return 0
    if "--check-sites" in argv:
        bad = []
        for k, (_, sites) in MUTATIONS.items():
            for path, old, _, count in sites:
                full = os.path.join(ROOT, path)
                n = open(full).read().count(old) if os.path.exists(full) else -1
                if n != count:
                    bad.append(f"{k}: {path}: {old!r} found {n} times, expected {count}")
        print("\n".join(bad) or f"all {len(MUTATIONS)} mutations' sites match")
        return 1 if bad else 0
    names = [a for a in argv if not a.startswith("-")] or list(MUTATIONS)
    for n in names:
        if n not in MUTATIONS:
            raise SystemExit(f"unknown mutation {n!r}; --list shows them")
    dst = os.environ.get("MUTANTS_DIR", os.path.join(tempfile.gettempdir(), "driveby-mutants"))
    os.makedirs(dst, exist_ok=True)
    copy_tree(dst)
    print(f"scratch copy: {dst}", flush=True)
    t0 = time.time()
    built, failed, log = run_tests(dst)
    if not built or failed:
        print(log[-4000:])
        raise SystemExit(f"baseline is not green (failed: {failed}); fix it first")
    print(f"baseline: green ({time.time() - t0:.0f} s)", flush=True)
    survivors = []
    for n in names:
        what, sites = MUTATIONS[n]
        saved = apply(dst, sites)
        try:
            t0 = time.time()
            built, failed, log = run_tests(dst)
        finally:
            restore(dst, saved)
        if not built:
            print(log[-3000:])
            raise SystemExit(f"{n}: the mutant does not compile; the mutation is malformed")
        status = "caught" if failed else "SURVIVED"
        print(f"{n}: {status} ({time.time() - t0:.0f} s) -- {what}", flush=True)
        for t in failed:
            print(f"    fails: {t}")
        if not failed:
            survivors.append(n)
    if survivors:
        print(f"survivors: {', '.join(survivors)}")
        return 1
    print("every mutation is caught")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
