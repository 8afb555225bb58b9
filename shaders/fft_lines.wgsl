// FftLines: complex line FFTs of length L = N along y or z of the half
// spectra, in place. A workgroup loads `batch` whole lines into workgroup
// memory (adjacent lines first, so strided loads of neighbouring m_x are
// coalesced), runs Stockham autosort stages (radix 4, one radix-2 stage to
// finish odd log2 L) ping-ponging between two halves of `sh`, and writes the
// lines back. Forward e^{-2πi mj/L}, inverse e^{+2πi mj/L}, unnormalised.
// Line `l` (0..lines) starts at (l % nh) + (l / nh) * outer; its elements
// are `stride` apart. Twiddles come from an f32 table tw[m] = e^{-2πi m/N}
// built in f64 on the host; this kernel reads it with step tw_step = N/L.

struct Params {
    len: u32,      // line length L (power of two, 4..=512)
    batch: u32,    // lines per workgroup; batch * len <= HALF
    lines: u32,    // number of lines
    nh: u32,       // N/2 + 1
    stride: u32,   // element stride along a line
    outer: u32,    // start offset per unit of l / nh
    tw_step: u32,  // N / L
    inverse: u32,  // 0 forward, 1 inverse
}

const WG: u32 = 64u;
const HALF: u32 = 1024u;

@group(0) @binding(0) var<uniform> p: Params;
@group(0) @binding(1) var<storage, read> tw: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> data: array<vec2<f32>>;

var<workgroup> sh: array<vec2<f32>, 2048>;

// Appends fft_stages.wgsl.inc (the shared Stockham stages).

fn address(line: u32, pos: u32) -> u32 {
    return (line % p.nh) + (line / p.nh) * p.outer + pos * p.stride;
}

@compute @workgroup_size(64)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) lid: u32,
        @builtin(num_workgroups) nwg: vec3<u32>) {
    let line0 = (wid.x + wid.y * nwg.x) * p.batch;
    let len = p.len;
    let total = p.batch * len;
    for (var e = lid; e < total; e += WG) {
        let b = e % p.batch;
        let pos = e / p.batch;
        let line = line0 + b;
        var v = vec2<f32>(0.0, 0.0);
        if line < p.lines {
            v = data[address(line, pos)];
        }
        sh[b * len + pos] = v;
    }
    workgroupBarrier();
    let r = stages(lid);
    for (var e = lid; e < total; e += WG) {
        let b = e % p.batch;
        let pos = e / p.batch;
        let line = line0 + b;
        if line < p.lines {
            data[address(line, pos)] = sh[r + b * len + pos];
        }
    }
}
