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

fn cmul(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x);
}

// e^{∓2πi u/N}: the table entry, conjugated for the inverse.
fn twiddle(u: u32) -> vec2<f32> {
    let w = tw[u];
    return select(w, vec2<f32>(w.x, -w.y), p.inverse != 0u);
}

// Multiplication by e^{∓iπ/2} = ∓i (forward -i, inverse +i).
fn rot(v: vec2<f32>) -> vec2<f32> {
    let s = select(-1.0, 1.0, p.inverse != 0u);
    return s * vec2<f32>(-v.y, v.x);
}

// The 4-point DFT in the transform's direction.
fn dft4(a0: vec2<f32>, a1: vec2<f32>, a2: vec2<f32>, a3: vec2<f32>) -> array<vec2<f32>, 4> {
    let s0 = a0 + a2;
    let d0 = a0 - a2;
    let s1 = a1 + a3;
    let d1 = rot(a1 - a3);
    return array<vec2<f32>, 4>(s0 + s1, d0 + d1, s0 - s1, d0 - d1);
}

// One radix-8 Stockham stage from sh[src..] to sh[HALF - src..]: sub-transforms
// of size ns become size 8 ns. Two 4-point DFTs of the even and odd inputs,
// combined with the powers of e^{∓iπ/4}.
fn radix8(lid: u32, src: u32, ns: u32) {
    let len = p.len;
    let q8 = len / 8u;
    let cnt = p.batch * q8;
    let dst = HALF - src;
    let tstep = (len / (8u * ns)) * p.tw_step;
    let r = 0.70710678118654752;
    for (var q = lid; q < cnt; q += WG) {
        let b = q / q8;
        let j = q - b * q8;
        let i0 = src + b * len + j;
        let k = j & (ns - 1u);
        let u = k * tstep;
        let e = dft4(sh[i0],
                     cmul(sh[i0 + 2u * q8], twiddle(2u * u)),
                     cmul(sh[i0 + 4u * q8], twiddle(4u * u)),
                     cmul(sh[i0 + 6u * q8], twiddle(6u * u)));
        let od = dft4(cmul(sh[i0 + q8], twiddle(u)),
                      cmul(sh[i0 + 3u * q8], twiddle(3u * u)),
                      cmul(sh[i0 + 5u * q8], twiddle(5u * u)),
                      cmul(sh[i0 + 7u * q8], twiddle(7u * u)));
        // W8^1 v = (v + rot v)/sqrt 2, W8^2 v = rot v, W8^3 v = rot(W8^1 v).
        let o1 = r * (od[1] + rot(od[1]));
        let o2 = rot(od[2]);
        let o3 = rot(r * (od[3] + rot(od[3])));
        let o = dst + b * len + (j - k) * 8u + k;
        sh[o] = e[0] + od[0];
        sh[o + ns] = e[1] + o1;
        sh[o + 2u * ns] = e[2] + o2;
        sh[o + 3u * ns] = e[3] + o3;
        sh[o + 4u * ns] = e[0] - od[0];
        sh[o + 5u * ns] = e[1] - o1;
        sh[o + 6u * ns] = e[2] - o2;
        sh[o + 7u * ns] = e[3] - o3;
    }
}

// One radix-4 Stockham stage from sh[src..] to sh[HALF - src..]: sub-transforms
// of size ns become size 4 ns.
fn radix4(lid: u32, src: u32, ns: u32) {
    let len = p.len;
    let q4 = len / 4u;
    let cnt = p.batch * q4;
    let dst = HALF - src;
    let tstep = (len / (4u * ns)) * p.tw_step;
    for (var q = lid; q < cnt; q += WG) {
        let b = q / q4;
        let j = q - b * q4;
        let base = b * len;
        let k = j & (ns - 1u);
        let u = k * tstep;
        let a0 = sh[src + base + j];
        let a1 = cmul(sh[src + base + j + q4], twiddle(u));
        let a2 = cmul(sh[src + base + j + 2u * q4], twiddle(2u * u));
        let a3 = cmul(sh[src + base + j + 3u * q4], twiddle(3u * u));
        let x = dft4(a0, a1, a2, a3);
        let o = dst + base + (j - k) * 4u + k;
        sh[o] = x[0];
        sh[o + ns] = x[1];
        sh[o + 2u * ns] = x[2];
        sh[o + 3u * ns] = x[3];
    }
}

// One radix-2 Stockham stage (the last one when log2 L = 1 mod 3).
fn radix2(lid: u32, src: u32, ns: u32) {
    let len = p.len;
    let h = len / 2u;
    let cnt = p.batch * h;
    let dst = HALF - src;
    let tstep = (len / (2u * ns)) * p.tw_step;
    for (var q = lid; q < cnt; q += WG) {
        let b = q / h;
        let j = q - b * h;
        let base = b * len;
        let k = j & (ns - 1u);
        let a0 = sh[src + base + j];
        let a1 = cmul(sh[src + base + j + h], twiddle(k * tstep));
        let o = dst + base + (j - k) * 2u + k;
        sh[o] = a0 + a1;
        sh[o + ns] = a0 - a1;
    }
}

// All stages; the data starts in sh[0..] and the result's offset is returned.
fn stages(lid: u32) -> u32 {
    var src = 0u;
    var ns = 1u;
    loop {
        if 8u * ns > p.len {
            break;
        }
        radix8(lid, src, ns);
        workgroupBarrier();
        src = HALF - src;
        ns = 8u * ns;
    }
    if 4u * ns <= p.len {
        radix4(lid, src, ns);
        workgroupBarrier();
        src = HALF - src;
        ns = 4u * ns;
    }
    if ns < p.len {
        radix2(lid, src, ns);
        workgroupBarrier();
        src = HALF - src;
    }
    return src;
}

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
