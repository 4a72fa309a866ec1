// Morlet CWT by FFT (MODEL.md §8), f32: the FFT path of the GPU planner
// (src/cwt/gpu/fft.rs), the same convolution as shaders/cwt.wgsl,
//   out[b] = Σ_k e[k] · x[b + s − k]   (x = 0 outside [0, n)),
// evaluated per block of an FFT group of the plan (src/cwt/plan.rs: single
// block, or overlap-save blocks of P outputs from x[j·P − A .. j·P − A + M)).
//
// Two entry points, one bind group:
// * `forward`: one workgroup per (block, signal): the block's M samples
//   (real, zero outside the signal) → its complex spectrum X (M values),
//   written once and shared by every scale of the group.
// * `scales`: one workgroup per (scale pair, block, signal): Z = X · C with
//   C = Ka + i·Kb the pair's packed kernel spectra (1/M folded in, computed
//   on the host in f64), inverse FFT as conj(FFT(conj Z)); since both
//   results are real, Re z is scale a's block and Im z scale b's.
//
// The FFT (src/cwt/gpu/fft_stages.rs): two or three Stockham stages of radix
// up to 64; each invocation holds one stage's butterflies in registers and
// runs them as unrolled register DFTs. The first stage takes its inputs from
// the caller's registers, the last leaves its outputs there, so between them
// the values pass through workgroup memory once per inner stage boundary.
// Stage with span p, radix R, butterfly i (0 … M/R − 1), k = i mod p:
//   u_r = x[i + r·M/R] · w^(r·k),  w = e^(−2πi/(p·R)),  y = DFT_R(u),
//   x'[(i − k)·R + k + r·p] = y_r.
// Twiddles between stages come from a table e^(−2πi t/M), t = 0 … M − 1,
// computed on the host in f64 (WGSL's sin/cos are only 2^-11 accurate); those
// inside the register DFTs are literals.
//
// The host replaces the part between GENERATED BEGIN and GENERATED END with
// the size's constants, register DFTs and `fft()` (`shader_source` in
// src/cwt/gpu/fft.rs); the part below is the instance for M = 64, for naga.

// Keep in sync with src/cwt/gpu/types.rs (`FftParams`).
struct FftParams {
    // Samples per signal.
    n: u32,
    // Signals in this chunk (the z extent of `scales`, the y extent of `forward`).
    n_signals: u32,
    // Blocks per signal.
    blocks: u32,
    // Outputs per block P.
    block_outputs: u32,
    // Input lead A: block j starts at sample j·P − A.
    lead: u32,
    // First entry of this dispatch in `pairs`.
    pair_begin: u32,
    // Rows per signal in `coefs` (the chunk's scales).
    out_rows: u32,
    // Plan row of `coefs` row 0 (the chunk's first scale).
    row_begin: u32,
}

// Keep in sync with src/cwt/gpu/types.rs (`FftPair`).
struct FftPair {
    // First complex value of the pair's packed spectrum in `kspec`.
    spectrum: u32,
    // Plan row of scale a (Re of the result).
    row_a: u32,
    // Plan row of scale b (Im of the result); NO_ROW when the pair has one scale.
    row_b: u32,
    _pad: u32,
}

const NO_ROW: u32 = 0xffffffffu;

// 1/√2, for the eighth roots of unity.
const SQRT1_2: f32 = 0.70710678118654752;

@group(0) @binding(0) var<uniform> params: FftParams;
// e^(−2πi t/M), t = 0 … M − 1, as (re, im).
@group(0) @binding(1) var<storage, read> twiddles: array<vec2<f32>>;
// [signal][sample], n_signals × n.
@group(0) @binding(2) var<storage, read> signals: array<f32>;
// [signal][block][k], n_signals × blocks × M.
@group(0) @binding(3) var<storage, read_write> spectra: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> pairs: array<FftPair>;
// Per pair, M values Ka[k] + i·Kb[k].
@group(0) @binding(5) var<storage, read> kspec: array<vec2<f32>>;
// [signal][row][sample], n_signals × out_rows × n.
@group(0) @binding(6) var<storage, read_write> coefs: array<f32>;

var<workgroup> buf: array<vec2<f32>, M>;

fn cmul(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

// GENERATED BEGIN by src/cwt/gpu/fft_stages.rs (`generated_wgsl`) for M = 64: stages [8, 8].
// FFT size.
const M: u32 = 64u;
// Invocations per workgroup: M over the largest radix.
const WG: u32 = 8u;
// Complex values per invocation: the largest radix.
const RV: u32 = 8u;
// Radix of the first stage (register v = b·R_FIRST + r holds input lid + b·WG + r·M/R_FIRST).
const R_FIRST: u32 = 8u;
// Radix of the last stage (register v = b·R_LAST + r holds output lid + b·WG + r·M/R_LAST).
const R_LAST: u32 = 8u;

// Forward DFT of 8 values in registers: radix-2 decimation in time,
// inputs loaded bit-reversed, outputs in natural order.
fn dft8(a: array<vec2<f32>, 8>) -> array<vec2<f32>, 8> {
    var x: array<vec2<f32>, 8>;
    x[0] = a[0];
    x[1] = a[4];
    x[2] = a[2];
    x[3] = a[6];
    x[4] = a[1];
    x[5] = a[5];
    x[6] = a[3];
    x[7] = a[7];
    var t: vec2<f32>;
    t = x[1]; x[1] = x[0] - t; x[0] = x[0] + t;
    t = x[3]; x[3] = x[2] - t; x[2] = x[2] + t;
    t = x[5]; x[5] = x[4] - t; x[4] = x[4] + t;
    t = x[7]; x[7] = x[6] - t; x[6] = x[6] + t;
    t = x[2]; x[2] = x[0] - t; x[0] = x[0] + t;
    t = vec2<f32>(x[3].y, -x[3].x); x[3] = x[1] - t; x[1] = x[1] + t;
    t = x[6]; x[6] = x[4] - t; x[4] = x[4] + t;
    t = vec2<f32>(x[7].y, -x[7].x); x[7] = x[5] - t; x[5] = x[5] + t;
    t = x[4]; x[4] = x[0] - t; x[0] = x[0] + t;
    t = SQRT1_2 * vec2<f32>(x[5].x + x[5].y, x[5].y - x[5].x); x[5] = x[1] - t; x[1] = x[1] + t;
    t = vec2<f32>(x[6].y, -x[6].x); x[6] = x[2] - t; x[2] = x[2] + t;
    t = SQRT1_2 * vec2<f32>(x[7].y - x[7].x, -x[7].x - x[7].y); x[7] = x[3] - t; x[3] = x[3] + t;
    return x;
}

// The forward FFT of the M values spread over the workgroup's registers
// (`u`, see R_FIRST) into its registers (see R_LAST). Uses `buf`; every
// invocation of the workgroup must call it.
fn fft(lid: u32, u0: array<vec2<f32>, RV>) -> array<vec2<f32>, RV> {
    var u = u0;
    // Stage 0: radix 8, span 1.
    {
        let i = lid + 0u;
        let y = dft8(array<vec2<f32>, 8>(u[0], u[1], u[2], u[3], u[4], u[5], u[6], u[7]));
        let j = i * 8u;
        buf[j + 0u] = y[0];
        buf[j + 1u] = y[1];
        buf[j + 2u] = y[2];
        buf[j + 3u] = y[3];
        buf[j + 4u] = y[4];
        buf[j + 5u] = y[5];
        buf[j + 6u] = y[6];
        buf[j + 7u] = y[7];
    }
    workgroupBarrier();
    // Stage 1: radix 8, span 8.
    u[0] = buf[lid + 0u];
    u[1] = buf[lid + 8u];
    u[2] = buf[lid + 16u];
    u[3] = buf[lid + 24u];
    u[4] = buf[lid + 32u];
    u[5] = buf[lid + 40u];
    u[6] = buf[lid + 48u];
    u[7] = buf[lid + 56u];
    {
        let i = lid + 0u;
        let k = i & 7u;
        let ts = k * 1u;
        let y = dft8(array<vec2<f32>, 8>(u[0], cmul(u[1], twiddles[1u * ts]), cmul(u[2], twiddles[2u * ts]), cmul(u[3], twiddles[3u * ts]), cmul(u[4], twiddles[4u * ts]), cmul(u[5], twiddles[5u * ts]), cmul(u[6], twiddles[6u * ts]), cmul(u[7], twiddles[7u * ts])));
        u[0] = y[0];
        u[1] = y[1];
        u[2] = y[2];
        u[3] = y[3];
        u[4] = y[4];
        u[5] = y[5];
        u[6] = y[6];
        u[7] = y[7];
    }
    return u;
}
// GENERATED END

// Register v of the first stage holds input lid + b·WG + r·M/R_FIRST
// (v = b·R_FIRST + r); of the last stage, output lid + b·WG + r·M/R_LAST.
fn input_index(lid: u32, v: u32) -> u32 {
    return lid + (v / R_FIRST) * WG + (v % R_FIRST) * (M / R_FIRST);
}

fn output_index(lid: u32, v: u32) -> u32 {
    return lid + (v / R_LAST) * WG + (v % R_LAST) * (M / R_LAST);
}

@compute @workgroup_size(WG)
fn forward(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let n = params.n;
    let block = wg.x;
    let sig = wg.y;
    let start = i32(block * params.block_outputs) - i32(params.lead);
    var u: array<vec2<f32>, RV>;
    for (var v = 0u; v < RV; v++) {
        let xi = start + i32(input_index(lid, v));
        var s = 0.0;
        if (xi >= 0 && xi < i32(n)) {
            s = signals[sig * n + u32(xi)];
        }
        u[v] = vec2<f32>(s, 0.0);
    }
    let y = fft(lid, u);
    let base = (sig * params.blocks + block) * M;
    for (var v = 0u; v < RV; v++) {
        spectra[base + output_index(lid, v)] = y[v];
    }
}

@compute @workgroup_size(WG)
fn scales(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let n = params.n;
    let pair = pairs[params.pair_begin + wg.x];
    let block = wg.y;
    let sig = wg.z;
    let xs = (sig * params.blocks + block) * M;
    var u: array<vec2<f32>, RV>;
    for (var v = 0u; v < RV; v++) {
        let t = input_index(lid, v);
        let z = cmul(spectra[xs + t], kspec[pair.spectrum + t]);
        u[v] = vec2<f32>(z.x, -z.y);
    }
    let y = fft(lid, u);
    let b0 = block * params.block_outputs;
    // A chunk of scales holds rows row_begin … row_begin + out_rows − 1; a
    // pair may have one row (or none) there.
    let in_a = pair.row_a >= params.row_begin && pair.row_a - params.row_begin < params.out_rows;
    let has_b = pair.row_b != NO_ROW && pair.row_b >= params.row_begin
        && pair.row_b - params.row_begin < params.out_rows;
    var row_a = 0u;
    if (in_a) {
        row_a = (sig * params.out_rows + pair.row_a - params.row_begin) * n;
    }
    var row_b = 0u;
    if (has_b) {
        row_b = (sig * params.out_rows + pair.row_b - params.row_begin) * n;
    }
    for (var v = 0u; v < RV; v++) {
        let t = output_index(lid, v);
        let b = b0 + t;
        if (t < params.block_outputs && b < n) {
            // The inverse is the conjugate of the forward FFT of conj Z.
            if (in_a) {
                coefs[row_a + b] = y[v].x;
            }
            if (has_b) {
                coefs[row_b + b] = -y[v].y;
            }
        }
    }
}
