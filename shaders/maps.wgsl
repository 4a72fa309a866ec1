// Difference maps and their reductions (mirror of src/cwt/maps.rs).
//
// For each map m of the chunk: ΔW = others[m] − references[r(m)] (r(m) = m
// when pairwise, else 0), element by element over the map's n_scales × n
// values ([scale][sample]); optionally written to `maps`; and reduced to the
// largest |ΔW| with its flat index (scale · n + sample), over the whole map
// and over the rows [band_begin, band_end). Ties go to the smallest index,
// exactly as the CPU code does.
//
// Dispatch: one workgroup per map (x = map in chunk).

// Keep in sync with src/cwt/gpu/types.rs (`MapsParams`).
struct MapsParams {
    // Values per map: n_scales · n.
    map_len: u32,
    // Samples per row.
    n: u32,
    // Maps in this chunk.
    n_maps: u32,
    // 1: map m is compared with reference m; 0: with reference 0.
    pairwise: u32,
    // First row of the band.
    band_begin: u32,
    // One past the last row of the band.
    band_end: u32,
    // 1: write ΔW to `maps`.
    write_maps: u32,
    _pad: u32,
}

// Keep in sync with src/cwt/gpu/types.rs (`GpuPeak`).
struct Peak {
    // max |ΔW|.
    value: f32,
    // Flat index scale · n + sample.
    index: u32,
}

@group(0) @binding(0) var<uniform> params: MapsParams;
@group(0) @binding(1) var<storage, read> references: array<f32>;
@group(0) @binding(2) var<storage, read> others: array<f32>;
@group(0) @binding(3) var<storage, read_write> maps: array<f32>;
// [map][0: whole map, 1: band].
@group(0) @binding(4) var<storage, read_write> peaks: array<Peak>;

const WG: u32 = 256u;

var<workgroup> full_v: array<f32, WG>;
var<workgroup> full_i: array<u32, WG>;
var<workgroup> band_v: array<f32, WG>;
var<workgroup> band_i: array<u32, WG>;

// True when (v2, i2) beats (v1, i1): larger value, or equal value at a smaller index.
fn beats(v1: f32, i1: u32, v2: f32, i2: u32) -> bool {
    return v2 > v1 || (v2 == v1 && i2 < i1);
}

@compute @workgroup_size(256)
fn diff_reduce(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let m = wg.x;
    let len = params.map_len;
    let base = m * len;
    var ref_base = 0u;
    if (params.pairwise == 1u) {
        ref_base = base;
    }
    let band_lo = params.band_begin * params.n;
    let band_hi = params.band_end * params.n;

    var fv = 0.0;
    var fi = 0u;
    var bv = 0.0;
    var bi = band_lo;
    for (var i = lid; i < len; i += WG) {
        let d = others[base + i] - references[ref_base + i];
        if (params.write_maps == 1u) {
            maps[base + i] = d;
        }
        let a = abs(d);
        if (a > fv) {
            fv = a;
            fi = i;
        }
        if (i >= band_lo && i < band_hi && a > bv) {
            bv = a;
            bi = i;
        }
    }
    full_v[lid] = fv;
    full_i[lid] = fi;
    band_v[lid] = bv;
    band_i[lid] = bi;
    workgroupBarrier();
    for (var stride = WG / 2u; stride > 0u; stride /= 2u) {
        if (lid < stride) {
            let o = lid + stride;
            if (beats(full_v[lid], full_i[lid], full_v[o], full_i[o])) {
                full_v[lid] = full_v[o];
                full_i[lid] = full_i[o];
            }
            if (beats(band_v[lid], band_i[lid], band_v[o], band_i[o])) {
                band_v[lid] = band_v[o];
                band_i[lid] = band_i[o];
            }
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        peaks[2u * m] = Peak(full_v[0], full_i[0]);
        peaks[2u * m + 1u] = Peak(band_v[0], band_i[0]);
    }
}
