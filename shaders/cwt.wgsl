// Morlet CWT by direct convolution (MODEL.md §8), f32, for a chunk of
// signals and a chunk of scales.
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
// computes TILE consecutive outputs of one (signal, scale) row; it walks the
// kernel in blocks of TAPS taps and stages the matching signal segment
// (TILE + TAPS − 1 samples) and kernel block in workgroup memory.

// Keep in sync with src/cwt/gpu/types.rs (`CwtParams`).
struct CwtParams {
    // Samples per signal (and per output row).
    n: u32,
    // Signals in this chunk (the z extent of the dispatch).
    n_signals: u32,
    // Index of the chunk's first scale in `scales`.
    scale_begin: u32,
    // Scales in this chunk (the y extent of the dispatch).
    n_scales: u32,
}

// Keep in sync with src/cwt/gpu/types.rs (`ScaleInfo`).
struct ScaleInfo {
    // First tap of this scale's differenced kernel in `kernels`.
    offset: u32,
    // Taps of the differenced kernel: L + 1.
    taps: u32,
    // lo + 1: output k reads x[k + shift − j].
    shift: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: CwtParams;
@group(0) @binding(1) var<storage, read> scales: array<ScaleInfo>;
@group(0) @binding(2) var<storage, read> kernels: array<f32>;
// [signal][sample], n_signals × n.
@group(0) @binding(3) var<storage, read> signals: array<f32>;
// [signal][scale in chunk][sample], n_signals × n_scales × n.
@group(0) @binding(4) var<storage, read_write> coefs: array<f32>;

const WG: u32 = 64u;
// Outputs per invocation, WG apart (conflict-free workgroup-memory reads).
const R: u32 = 4u;
const TILE: u32 = 256u; // WG · R
const TAPS: u32 = 256u;
const SEG: u32 = 511u; // TILE + TAPS − 1

var<workgroup> xs: array<f32, SEG>;
var<workgroup> gs: array<f32, TAPS>;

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
            xs[i] = v;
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
        for (var jj = 0u; jj < count; jj++) {
            let g = gs[jj];
            // Output k = k0 + lid + r·WG reads x[k + shift − j0 − jj],
            // which is xs[lid + r·WG + TAPS − 1 − jj].
            let b = lid + TAPS - 1u - jj;
            acc0 = fma(xs[b], g, acc0);
            acc1 = fma(xs[b + WG], g, acc1);
            acc2 = fma(xs[b + 2u * WG], g, acc2);
            acc3 = fma(xs[b + 3u * WG], g, acc3);
        }
        workgroupBarrier();
    }

    let row = (wg.z * params.n_scales + wg.y) * n;
    let k = k0 + lid;
    if (k < n) {
        coefs[row + k] = acc0;
    }
    if (k + WG < n) {
        coefs[row + k + WG] = acc1;
    }
    if (k + 2u * WG < n) {
        coefs[row + k + 2u * WG] = acc2;
    }
    if (k + 3u * WG < n) {
        coefs[row + k + 3u * WG] = acc3;
    }
}
