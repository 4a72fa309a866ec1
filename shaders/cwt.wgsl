// Morlet CWT by direct convolution (MODEL.md §8), f32, for a chunk of
// signals and a run of entries of the scale table (the plan's direct scales;
// each entry names its output row, so the FFT path of shaders/fft.wgsl can
// fill the other rows of the same buffer).
//
// For scale a with PyWavelets filter h (L taps), the §8 result is
//   out[k] = −√a · (conv[k + lo + 1] − conv[k + lo]),  conv = x ∗ h (full),
// lo = ⌊(L − 2)/2⌋. The host folds −√a and the difference into one
// "differenced kernel" g[j] = −√a · (h[j] − h[j−1]), j = 0 … L (h[−1] = h[L] = 0),
// so that
//   out[k] = Σ_j x[k + shift − j] · g[j],  shift = lo + 1,
// with x = 0 outside [0, n). This is what the shader computes.
//
// Dispatch: workgroup (tile, scale in chunk, signal in chunk). A workgroup
// computes TILE consecutive outputs of one (signal, scale) row, R consecutive
// ones per invocation; it walks the kernel in blocks of TAPS taps and stages
// the matching signal segment (TILE + TAPS − 1 samples) and kernel block in
// workgroup memory.

// Keep in sync with src/cwt/gpu/types.rs (`CwtParams`).
struct CwtParams {
    // Samples per signal (and per output row).
    n: u32,
    // Signals in this chunk (the z extent of the dispatch).
    n_signals: u32,
    // Index of the chunk's first scale in `scales`.
    scale_begin: u32,
    // Scales in this dispatch (the y extent of the dispatch).
    n_scales: u32,
    // Rows per signal in `coefs` (the chunk's scales).
    out_rows: u32,
    // Plan row of `coefs` row 0 (the chunk's first scale).
    row_begin: u32,
    _pad0: u32,
    _pad1: u32,
}

// Keep in sync with src/cwt/gpu/types.rs (`ScaleInfo`).
struct ScaleInfo {
    // First tap of this scale's differenced kernel in `kernels`.
    offset: u32,
    // Taps of the differenced kernel: L + 1.
    taps: u32,
    // lo + 1: output k reads x[k + shift − j].
    shift: u32,
    // Plan row of this scale (its row in `coefs` is row − row_begin).
    row: u32,
}

@group(0) @binding(0) var<uniform> params: CwtParams;
@group(0) @binding(1) var<storage, read> scales: array<ScaleInfo>;
@group(0) @binding(2) var<storage, read> kernels: array<f32>;
// [signal][sample], n_signals × n.
@group(0) @binding(3) var<storage, read> signals: array<f32>;
// [signal][row][sample], n_signals × out_rows × n.
@group(0) @binding(4) var<storage, read_write> coefs: array<f32>;

const WG: u32 = 64u;
// Consecutive outputs per invocation, kept as a sliding window in registers:
// one workgroup-memory load feeds R fused multiply-adds.
const R: u32 = 4u;
const TILE: u32 = 256u; // WG · R
const TAPS: u32 = 256u;
const SEG: u32 = 511u; // TILE + TAPS − 1
// SEG plus one pad word per 32 (see `pad`).
const SEG_PADDED: u32 = 527u;

var<workgroup> xs: array<f32, SEG_PADDED>;
var<workgroup> gs: array<f32, TAPS>;

// Workgroup-memory address of segment sample i: one pad word every 32, so
// that invocations reading R = 4 apart hit distinct banks.
fn pad(i: u32) -> u32 {
    return i + (i >> 5u);
}

@compute @workgroup_size(64)
fn cwt(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let n = params.n;
    let k0 = wg.x * TILE;
    let info = scales[params.scale_begin + wg.y];
    let sig_base = wg.z * n;

    // Taps that touch the tile: some k in [k0, k0 + TILE) has
    // 0 ≤ k + shift − j < n, i.e. k0 + shift + 1 − n ≤ j < k0 + TILE + shift.
    let j_end = min(info.taps, k0 + TILE + info.shift);
    var j_begin = 0u;
    if (k0 + info.shift + 1u > n) {
        j_begin = k0 + info.shift + 1u - n;
    }

    // This invocation's outputs: k = k0 + R·lid + r, r = 0 … R − 1. Output
    // k + r at tap j0 + jj reads segment sample b0 + r − jj.
    let b0 = R * lid + TAPS - 1u;
    var acc0 = 0.0;
    var acc1 = 0.0;
    var acc2 = 0.0;
    var acc3 = 0.0;
    for (var j0 = j_begin; j0 < j_end; j0 += TAPS) {
        // Signal segment: x[seg0 + i], i = 0 … SEG − 1, with
        // seg0 = k0 + shift − (j0 + TAPS − 1).
        let seg0 = i32(k0 + info.shift) - i32(j0 + TAPS - 1u);
        for (var i = lid; i < SEG; i += WG) {
            let xi = seg0 + i32(i);
            var v = 0.0;
            if (xi >= 0 && xi < i32(n)) {
                v = signals[sig_base + u32(xi)];
            }
            xs[pad(i)] = v;
        }
        for (var i = lid; i < TAPS; i += WG) {
            let j = j0 + i;
            var g = 0.0;
            if (j < j_end) {
                g = kernels[info.offset + j];
            }
            gs[i] = g;
        }
        workgroupBarrier();
        let count = min(TAPS, j_end - j0);
        // Window w_r = segment sample b0 + r − jj; each step loads only w_0.
        var w1 = xs[pad(b0 + 1u)];
        var w2 = xs[pad(b0 + 2u)];
        var w3 = xs[pad(b0 + 3u)];
        for (var jj = 0u; jj < count; jj++) {
            let g = gs[jj];
            let w0 = xs[pad(b0 - jj)];
            acc0 = fma(w0, g, acc0);
            acc1 = fma(w1, g, acc1);
            acc2 = fma(w2, g, acc2);
            acc3 = fma(w3, g, acc3);
            w3 = w2;
            w2 = w1;
            w1 = w0;
        }
        workgroupBarrier();
    }

    let row = (wg.z * params.out_rows + info.row - params.row_begin) * n;
    let k = k0 + R * lid;
    if (k < n) {
        coefs[row + k] = acc0;
    }
    if (k + 1u < n) {
        coefs[row + k + 1u] = acc1;
    }
    if (k + 2u < n) {
        coefs[row + k + 2u] = acc2;
    }
    if (k + 3u < n) {
        coefs[row + k + 3u] = acc3;
    }
}
