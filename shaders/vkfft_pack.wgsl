// Moves a real N³ field in and out of the complex-shaped layout that
// vkfft-rs's 3D R2C/C2R programs use at their real boundary: one vec2 per
// real sample, imaginary part zero (src/fluid/gpu/vkfft.rs).
//
// `main` packs `real` into `cplx` (before the forward transform); `unpack`
// takes the real parts of `cplx` into `real` (after the inverse). The count
// is arrayLength(&real): the host binds exactly N³ f32. Workgroups may be
// folded into 2-D past the per-dimension limit (kernels::fold).

@group(0) @binding(0) var<storage, read_write> real: array<f32>;
@group(0) @binding(1) var<storage, read_write> cplx: array<vec2<f32>>;

// WG is generated into this source from Rust (vkfft::PACK_WG).

fn linear(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * WG;
}

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = linear(gid, groups);
    if (i < arrayLength(&real)) {
        cplx[i] = vec2<f32>(real[i], 0.0);
    }
}

@compute @workgroup_size(WG)
fn unpack(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = linear(gid, groups);
    if (i < arrayLength(&real)) {
        real[i] = cplx[i].x;
    }
}
