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
//   on the host in f64), inverse FFT in workgroup memory; since both
//   results are real, Re z is scale a's block and Im z scale b's.
//
// The FFT: Stockham autosort, radix 8 (then one radix-4 or radix-2 stage
// when log2 M is not a multiple of 3), in place in workgroup memory: every
// invocation reads all its butterflies' inputs into registers, a barrier,
// then writes the outputs.
// Stage with span p (1, 8, 64, …), butterfly i (0 … M/R − 1), k = i mod p:
//   u_r = x[i + r·M/R] · w^(r·k),  w = e^(∓2πi/(p·R)),  y = DFT_R(u),
//   x'[(i − k)·R + k + r·p] = y_r.
// Twiddles come from a table e^(−2πi t/M), t = 0 … M − 1, computed on the host
// in f64 (WGSL's sin/cos are only 2^-11 accurate).
//
// The host substitutes the four `const` lines marked TEMPLATE with the
// group's size (src/cwt/gpu/fft.rs, `shader_source`); the values below are
// one valid instance, for naga.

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

// TEMPLATE: FFT size (a power of two, 16 … 8192).
const M: u32 = 2048u;
// TEMPLATE: invocations per workgroup, min(256, M / 8).
const WG: u32 = 256u;
// TEMPLATE: radix-8 stages ⌊log2 M / 3⌋.
const R8_STAGES: u32 = 3u;
// TEMPLATE: radix-4 stages after them: 1 when log2 M mod 3 = 2, else 0.
const R4_STAGES: u32 = 1u;

// Complex values held per invocation: M / WG.
const RV: u32 = M / WG;
// Radix-8 butterflies per invocation and stage.
const BF8: u32 = M / (8u * WG);
// Radix-4 butterflies per invocation and stage.
const BF4: u32 = M / (4u * WG);
// True when a final radix-2 stage follows (log2 M mod 3 = 1).
const HAS_R2: bool = (1u << (3u * R8_STAGES + 2u * R4_STAGES)) != M;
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

// w^t of the size-M table, conjugated for the inverse.
fn twiddle(t: u32, inverse: bool) -> vec2<f32> {
    let w = twiddles[t];
    if (inverse) {
        return vec2<f32>(w.x, -w.y);
    }
    return w;
}

// v · (∓i): forward −i, inverse +i.
fn rot(v: vec2<f32>, inverse: bool) -> vec2<f32> {
    if (inverse) {
        return vec2<f32>(-v.y, v.x);
    }
    return vec2<f32>(v.y, -v.x);
}

// v · e^(∓2πi/8) = v · (1 ∓ i)/√2.
fn w8(v: vec2<f32>, inverse: bool) -> vec2<f32> {
    if (inverse) {
        return SQRT1_2 * vec2<f32>(v.x - v.y, v.x + v.y);
    }
    return SQRT1_2 * vec2<f32>(v.x + v.y, v.y - v.x);
}

// The 4-point DFT of (b0, b1, b2, b3), forward or inverse.
fn dft4(b0: vec2<f32>, b1: vec2<f32>, b2: vec2<f32>, b3: vec2<f32>, inverse: bool) -> array<vec2<f32>, 4> {
    let s02 = b0 + b2;
    let d02 = b0 - b2;
    let s13 = b1 + b3;
    let r13 = rot(b1 - b3, inverse);
    return array<vec2<f32>, 4>(s02 + s13, d02 + r13, s02 - s13, d02 - r13);
}

// The FFT of `buf` (unnormalised), forward (e^−) or inverse (e^+). Expects
// `buf` complete (a barrier before the call); leaves it complete.
fn fft(lid: u32, inverse: bool) {
    var u: array<vec2<f32>, RV>;
    var p = 1u;
    for (var s = 0u; s < R8_STAGES; s++) {
        for (var b = 0u; b < BF8; b++) {
            let i = lid + b * WG;
            for (var r = 0u; r < 8u; r++) {
                u[8u * b + r] = buf[i + r * (M / 8u)];
            }
        }
        workgroupBarrier();
        // w^(r·k) with w = e^(−2πi/(8p)) is table entry r·k·M/(8p).
        let ts8 = M / (8u * p);
        for (var b = 0u; b < BF8; b++) {
            let i = lid + b * WG;
            let k = i & (p - 1u);
            var a: array<vec2<f32>, 8>;
            a[0] = u[8u * b];
            for (var r = 1u; r < 8u; r++) {
                a[r] = cmul(u[8u * b + r], twiddle(r * k * ts8, inverse));
            }
            // 8 = 2 × 4: DFT4 of the even and the odd inputs, then
            // y[m] = E[m] + ω^m O[m], y[m + 4] = E[m] − ω^m O[m].
            let e = dft4(a[0], a[2], a[4], a[6], inverse);
            let o = dft4(a[1], a[3], a[5], a[7], inverse);
            let o1 = w8(o[1], inverse);
            let o2 = rot(o[2], inverse);
            let o3 = rot(w8(o[3], inverse), inverse);
            let j = ((i - k) << 3u) + k;
            buf[j] = e[0] + o[0];
            buf[j + p] = e[1] + o1;
            buf[j + 2u * p] = e[2] + o2;
            buf[j + 3u * p] = e[3] + o3;
            buf[j + 4u * p] = e[0] - o[0];
            buf[j + 5u * p] = e[1] - o1;
            buf[j + 6u * p] = e[2] - o2;
            buf[j + 7u * p] = e[3] - o3;
        }
        workgroupBarrier();
        p *= 8u;
    }
    for (var s = 0u; s < R4_STAGES; s++) {
        for (var b = 0u; b < BF4; b++) {
            let i = lid + b * WG;
            for (var r = 0u; r < 4u; r++) {
                u[4u * b + r] = buf[i + r * (M / 4u)];
            }
        }
        workgroupBarrier();
        // w^(r·k) with w = e^(−2πi/(4p)) is table entry r·k·M/(4p).
        let ts = M / (4u * p);
        for (var b = 0u; b < BF4; b++) {
            let i = lid + b * WG;
            let k = i & (p - 1u);
            let a0 = u[4u * b];
            let a1 = cmul(u[4u * b + 1u], twiddle(k * ts, inverse));
            let a2 = cmul(u[4u * b + 2u], twiddle(2u * k * ts, inverse));
            let a3 = cmul(u[4u * b + 3u], twiddle(3u * k * ts, inverse));
            let s02 = a0 + a2;
            let d02 = a0 - a2;
            let s13 = a1 + a3;
            let d13 = a1 - a3;
            // ∓i · d13: forward −i, inverse +i.
            var rot = vec2<f32>(d13.y, -d13.x);
            if (inverse) {
                rot = -rot;
            }
            let j = ((i - k) << 2u) + k;
            buf[j] = s02 + s13;
            buf[j + p] = d02 + rot;
            buf[j + 2u * p] = s02 - s13;
            buf[j + 3u * p] = d02 - rot;
        }
        workgroupBarrier();
        p *= 4u;
    }
    if (HAS_R2) {
        // p = M/2: k = i, outputs i and i + M/2, twiddle w^k with w = e^(∓2πi/M).
        for (var b = 0u; b < 2u * BF4; b++) {
            let i = lid + b * WG;
            u[2u * b] = buf[i];
            u[2u * b + 1u] = buf[i + M / 2u];
        }
        workgroupBarrier();
        for (var b = 0u; b < 2u * BF4; b++) {
            let i = lid + b * WG;
            let a0 = u[2u * b];
            let a1 = cmul(u[2u * b + 1u], twiddle(i, inverse));
            buf[i] = a0 + a1;
            buf[i + M / 2u] = a0 - a1;
        }
        workgroupBarrier();
    }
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
    for (var t = lid; t < M; t += WG) {
        let xi = start + i32(t);
        var v = 0.0;
        if (xi >= 0 && xi < i32(n)) {
            v = signals[sig * n + u32(xi)];
        }
        buf[t] = vec2<f32>(v, 0.0);
    }
    workgroupBarrier();
    fft(lid, false);
    let base = (sig * params.blocks + block) * M;
    for (var t = lid; t < M; t += WG) {
        spectra[base + t] = buf[t];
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
    for (var t = lid; t < M; t += WG) {
        buf[t] = cmul(spectra[xs + t], kspec[pair.spectrum + t]);
    }
    workgroupBarrier();
    fft(lid, true);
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
    for (var t = lid; t < params.block_outputs; t += WG) {
        let b = b0 + t;
        if (b < n) {
            let z = buf[t];
            if (in_a) {
                coefs[row_a + b] = z.x;
            }
            if (has_b) {
                coefs[row_b + b] = z.y;
            }
        }
    }
}
