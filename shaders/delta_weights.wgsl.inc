// The δ weights of one rod point, shared by spread.wgsl and
// interpolate.wgsl (WGSL has no includes: src/fluid/gpu/shaders.rs appends this
// file to each, and tests/shaders.rs validates that same joined source). It
// uses the including shader's `p` (fields support, h, h_over_c, inv_c) and
// the generated constants WG and MAX_GROWN (delta::MAX_SUPPORT + 2).

var<workgroup> a: array<array<f32, MAX_GROWN>, 3>; // δ weights per axis (0 on the padding nodes)
var<workgroup> b: array<array<f32, MAX_GROWN>, 3>; // their central difference G0

// The 4-point φ of (36).
fn phi(r: f32) -> f32 {
    let x = abs(r);
    if x <= 1.0 {
        return (3.0 - 2.0 * x + sqrt(max(1.0 + 4.0 * x - 4.0 * x * x, 0.0))) * 0.125;
    }
    if x < 2.0 {
        return (5.0 - 2.0 * x - sqrt(max(-7.0 + 12.0 * x - 4.0 * x * x, 0.0))) * 0.125;
    }
    return 0.0;
}

// δ weight of grown-support node t (node first - 1 + t) along one axis.
fn weight(t: i32, t0: f32) -> f32 {
    if t < 1 || t > i32(p.support) {
        return 0.0;
    }
    return phi((f32(t - 1) - t0) * p.h_over_c) * p.inv_c;
}

// Fill a (δ) and b (G0 δ) for the point with offsets `frac`; the caller
// then needs a workgroupBarrier.
fn fill_weights(frac: vec4<f32>, lid: u32) {
    let grown = p.support + 2u;
    let inv_2h = 0.5 / p.h;
    for (var q = lid; q < 3u * grown; q += WG) {
        let d = q / grown;
        let t = i32(q % grown);
        let t0 = frac[d];
        a[d][t] = weight(t, t0);
        b[d][t] = (weight(t + 1, t0) - weight(t - 1, t0)) * inv_2h;
    }
}
