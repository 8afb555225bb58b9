//! The Stockham GPU FFT against the CPU oracle `Fft3` (rustfft/realfft in
//! f64), on whatever adapter is present: lavapipe in CI. On a machine with
//! no adapter at all each test says SKIPPED on stderr and passes; with
//! `IBROD_REQUIRE_GPU=1` (CI) it fails instead.

use ibrod::device::GpuContext;
use ibrod::fluid::cpu::spectral::Fft3;
use ibrod::fluid::gpu::fft::{FftBuffers, GpuFft, Stamps};
use ibrod::fluid::gpu::stockham::StockhamFft;
use rustfft::num_complex::Complex64;
use std::sync::OnceLock;

use crate::common::{rel_err, rel_err_c, skip_without_gpu};

/// Held by every test: the adapter is shared, and on lavapipe's two CPU
/// threads concurrent tests would distort the printed timings.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

fn ctx() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| {
        GpuContext::open(None).unwrap_or_else(|e| panic!("GPU FFT tests need an adapter: {e:#}"))
    })
}

/// Deterministic pseudo-random numbers in [-1, 1).
fn random(len: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..len)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

struct Setup {
    real_in: [wgpu::Buffer; 3],
    spectrum: [wgpu::Buffer; 3],
    real_out: [wgpu::Buffer; 3],
    fft: StockhamFft,
}

fn storage(bytes: usize, label: &str) -> wgpu::Buffer {
    ctx().device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes as u64,
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn nh(n: usize) -> usize {
    n / 2 + 1
}

impl Setup {
    fn new(n: usize) -> Setup {
        Setup::with_grid_limit(n, u32::MAX)
    }

    fn with_grid_limit(n: usize, limit: u32) -> Setup {
        let real_in = std::array::from_fn(|_| storage(n * n * n * 4, "real_in"));
        let spectrum = std::array::from_fn(|_| storage(nh(n) * n * n * 8, "spectrum"));
        let real_out = std::array::from_fn(|_| storage(n * n * n * 4, "real_out"));
        let fft = StockhamFft::with_grid_limit(
            ctx(),
            n,
            FftBuffers {
                real_in: std::array::from_fn(|c| std::slice::from_ref(&real_in[c])),
                spectrum: std::array::from_fn(|c| std::slice::from_ref(&spectrum[c])),
                real_out: std::array::from_fn(|c| std::slice::from_ref(&real_out[c])),
            },
            limit,
        )
        .expect("StockhamFft::with_grid_limit");
        Setup {
            real_in,
            spectrum,
            real_out,
            fft,
        }
    }

    fn run(&self, forward: bool) {
        let c = ctx();
        let mut enc = c.device.create_command_encoder(&Default::default());
        if forward {
            self.fft.encode_forward(&mut enc, None);
        } else {
            self.fft.encode_inverse(&mut enc, None);
        }
        c.queue.submit([enc.finish()]);
        c.wait().unwrap();
        c.check().unwrap();
    }

    fn write_real(&self, comp: usize, x: &[f64]) {
        let v: Vec<f32> = x.iter().map(|&a| a as f32).collect();
        ctx()
            .queue
            .write_buffer(&self.real_in[comp], 0, bytemuck::cast_slice(&v));
    }

    /// `s` in the GPU layout m_x + (N/2+1)(m_y + N m_z).
    fn write_spectrum(&self, comp: usize, s: &[Complex64]) {
        let v: Vec<[f32; 2]> = s.iter().map(|z| [z.re as f32, z.im as f32]).collect();
        ctx()
            .queue
            .write_buffer(&self.spectrum[comp], 0, bytemuck::cast_slice(&v));
    }

    fn read_real(&self, comp: usize) -> Vec<f64> {
        let v: Vec<f32> = read(&self.real_out[comp]);
        v.into_iter().map(f64::from).collect()
    }

    fn read_spectrum(&self, comp: usize) -> Vec<Complex64> {
        let v: Vec<f32> = read(&self.spectrum[comp]);
        v.chunks(2)
            .map(|p| Complex64::new(p[0] as f64, p[1] as f64))
            .collect()
    }
}

fn read<T: bytemuck::Pod>(buf: &wgpu::Buffer) -> Vec<T> {
    let c = ctx();
    let staging = c.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read back"),
        size: buf.size(),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = c.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(buf, 0, &staging, 0, buf.size());
    c.queue.submit([enc.finish()]);
    staging.map_async(wgpu::MapMode::Read, .., |r| r.expect("map"));
    c.wait().unwrap();
    let out = bytemuck::cast_slice(&staging.get_mapped_range(..)).to_vec();
    staging.unmap();
    out
}

/// Index of mode (mx, my, mz) in the GPU layout and in `Fft3`'s.
fn gpu_index(n: usize, mx: usize, my: usize, mz: usize) -> usize {
    mx + nh(n) * (my + n * mz)
}
fn cpu_index(n: usize, mx: usize, my: usize, mz: usize) -> usize {
    mx * n * n + my * n + mz
}

fn to_gpu_layout(n: usize, cpu: &[Complex64]) -> Vec<Complex64> {
    let mut g = vec![Complex64::default(); cpu.len()];
    for mz in 0..n {
        for my in 0..n {
            for mx in 0..nh(n) {
                g[gpu_index(n, mx, my, mz)] = cpu[cpu_index(n, mx, my, mz)];
            }
        }
    }
    g
}

/// Forward transforms of three random components vs `Fft3`; returns the
/// worst relative error.
fn forward_error(n: usize) -> f64 {
    let s = Setup::new(n);
    let mut oracle = Fft3::new(n);
    let xs: Vec<Vec<f64>> = (0..3).map(|c| random(n * n * n, 11 + c as u64)).collect();
    for (c, x) in xs.iter().enumerate() {
        s.write_real(c, x);
    }
    s.run(true);
    let mut worst = 0.0f64;
    for (c, x) in xs.iter().enumerate() {
        let mut real = x.clone();
        let mut spec = vec![Complex64::default(); oracle.spectrum_len()];
        oracle.forward(&mut real, &mut spec);
        let e = rel_err_c(&s.read_spectrum(c), &to_gpu_layout(n, &spec));
        worst = worst.max(e);
    }
    println!("N = {n}: forward max relative error {worst:.3e}");
    worst
}

/// Inverse transforms of three random (not Hermitian) spectra vs `Fft3`,
/// which like the GPU drops the imaginary parts at m_x = 0, N/2 before the
/// complex-to-real step.
fn inverse_error(n: usize) -> f64 {
    let s = Setup::new(n);
    let mut oracle = Fft3::new(n);
    let len = oracle.spectrum_len();
    let specs: Vec<Vec<Complex64>> = (0..3)
        .map(|c| {
            let r = random(2 * len, 101 + c as u64);
            r.chunks(2).map(|p| Complex64::new(p[0], p[1])).collect()
        })
        .collect();
    for (c, sp) in specs.iter().enumerate() {
        s.write_spectrum(c, &to_gpu_layout(n, sp));
    }
    s.run(false);
    let mut worst = 0.0f64;
    for (c, sp) in specs.iter().enumerate() {
        let mut spec = sp.clone();
        let mut real = vec![0.0; n * n * n];
        oracle.inverse(&mut spec, &mut real);
        worst = worst.max(rel_err(&s.read_real(c), &real));
    }
    println!("N = {n}: inverse max relative error {worst:.3e}");
    worst
}

#[test]
fn forward_matches_rustfft() {
    if skip_without_gpu() {
        return;
    }
    let _serial = serial();
    // Measured on lavapipe: 8: 1.22e-7, 16: 1.61e-7, 32: 2.04e-7, 64: 2.01e-7.
    for (n, tol) in [(8, 1.2e-6), (16, 1.6e-6), (32, 2e-6), (64, 2e-6)] {
        let e = forward_error(n);
        assert!(e < tol, "N = {n}: forward error {e:.3e} >= {tol:.1e}");
    }
}

#[test]
fn inverse_matches_rustfft() {
    if skip_without_gpu() {
        return;
    }
    let _serial = serial();
    // Measured on lavapipe: 8: 1.22e-7, 16: 1.42e-7, 32: 2.03e-7.
    for (n, tol) in [(8, 1.2e-6), (16, 1.4e-6), (32, 2e-6)] {
        let e = inverse_error(n);
        assert!(e < tol, "N = {n}: inverse error {e:.3e} >= {tol:.1e}");
    }
}

#[test]
fn round_trip_is_n_cubed_times_identity() {
    if skip_without_gpu() {
        return;
    }
    let _serial = serial();
    // Measured on lavapipe: 8: 3.19e-7, 16: 5.34e-7, 32: 6.12e-7.
    for (n, tol) in [(8, 3e-6), (16, 5e-6), (32, 6e-6)] {
        let s = Setup::new(n);
        let xs: Vec<Vec<f64>> = (0..3).map(|c| random(n * n * n, 7 + c as u64)).collect();
        for (c, x) in xs.iter().enumerate() {
            s.write_real(c, x);
        }
        s.run(true);
        s.run(false);
        let scale = 1.0 / (n * n * n) as f64;
        let mut worst = 0.0f64;
        for (c, x) in xs.iter().enumerate() {
            let y: Vec<f64> = s.read_real(c).iter().map(|v| v * scale).collect();
            worst = worst.max(rel_err(&y, x));
        }
        println!("N = {n}: round trip max relative error {worst:.3e}");
        assert!(
            worst < tol,
            "N = {n}: round trip error {worst:.3e} >= {tol:.1e}"
        );
    }
}

/// x = cos(2π (a i + b j + c k)/N) has exactly one stored mode, at
/// (a, b, c) with value N³/2 (the conjugate partner (N-a, -b, -c) is not
/// stored when 0 < a < N/2), which checks the layout and the sign.
/// sin gives -i N³/2 there under e^{-2πi}.
#[test]
fn single_mode_gives_single_spike() {
    if skip_without_gpu() {
        return;
    }
    let _serial = serial();
    let n = 16;
    let s = Setup::new(n);
    let (a, b, c) = (3usize, 5usize, 14usize);
    let tp = 2.0 * std::f64::consts::PI / n as f64;
    let mut fields = [
        vec![0.0; n * n * n],
        vec![0.0; n * n * n],
        vec![0.0; n * n * n],
    ];
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let ph = tp * (a * i + b * j + c * k) as f64;
                let idx = i + n * (j + n * k);
                fields[0][idx] = ph.cos();
                fields[1][idx] = ph.sin();
                fields[2][idx] = 1.0;
            }
        }
    }
    for (comp, f) in fields.iter().enumerate() {
        s.write_real(comp, f);
    }
    s.run(true);
    let n3 = (n * n * n) as f64;
    let spike = gpu_index(n, a, b, c);
    let expect = [
        (spike, Complex64::new(n3 / 2.0, 0.0)),
        (spike, Complex64::new(0.0, -n3 / 2.0)),
        (0, Complex64::new(n3, 0.0)),
    ];
    for (comp, (at, want)) in expect.into_iter().enumerate() {
        let got = s.read_spectrum(comp);
        for (i, z) in got.iter().enumerate() {
            let target = if i == at { want } else { Complex64::default() };
            assert!(
                (z - target).norm() < 1e-3 * n3,
                "component {comp}: mode {i} is {z}, expected {target} (spike at {at})"
            );
        }
    }
}

#[test]
fn rejects_unsupported_sizes() {
    if skip_without_gpu() {
        return;
    }
    let _serial = serial();
    let dummy = storage(16, "dummy");
    let bufs = || FftBuffers {
        real_in: [std::slice::from_ref(&dummy); 3],
        spectrum: [std::slice::from_ref(&dummy); 3],
        real_out: [std::slice::from_ref(&dummy); 3],
    };
    for n in [0usize, 4, 12, 24, 2048] {
        let err = StockhamFft::new(ctx(), n, bufs())
            .err()
            .unwrap_or_else(|| panic!("N = {n} accepted"))
            .to_string();
        assert!(err.contains("power of two"), "N = {n}: {err}");
    }
    // A supported N with buffers too small names the buffer.
    let err = StockhamFft::new(ctx(), 8, bufs())
        .err()
        .expect("small buffers accepted");
    assert!(err.to_string().contains("real_in[0]"), "{err}");
}

/// Forward + inverse of the three components timed by timestamps: the
/// stamps are in order, each transform takes time, and both together fit in
/// the host's wall time around the submission (the per-phase numbers of a
/// whole step are `ibrod bench`'s job). Measured on lavapipe (best of 3):
/// N = 32 forward 6.7 ms + inverse 6.5 ms; N = 64 119 ms + 116 ms.
#[test]
fn timing_forward_inverse() {
    if skip_without_gpu() {
        return;
    }
    let _serial = serial();
    let c = ctx();
    if !c.timestamps {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED timing_forward_inverse: adapter {} has no timestamp queries",
            c.summary.name
        );
        return;
    }
    for n in [32usize, 64] {
        let s = Setup::new(n);
        let set = c.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("fft timing"),
            ty: wgpu::QueryType::Timestamp,
            count: 4,
        });
        let resolve = c.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("resolve"),
            size: 32,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let mut best = [f64::INFINITY; 3];
        for rep in 0..4 {
            let mut enc = c.device.create_command_encoder(&Default::default());
            let st = |b, e| {
                Some(Stamps {
                    set: &set,
                    begin: b,
                    end: e,
                })
            };
            s.fft.encode_forward(&mut enc, st(0, 1));
            s.fft.encode_inverse(&mut enc, st(2, 3));
            enc.resolve_query_set(&set, 0..4, &resolve, 0);
            let wall = std::time::Instant::now();
            c.queue.submit([enc.finish()]);
            c.wait().unwrap();
            let wall_ms = wall.elapsed().as_secs_f64() * 1e3;
            c.check().unwrap();
            let t: Vec<u64> = read(&resolve);
            assert!(
                t[0] < t[1] && t[1] <= t[2] && t[2] < t[3],
                "N = {n}: timestamps out of order or empty phases: {t:?}"
            );
            let p = c.queue.get_timestamp_period() as f64 * 1e-6;
            let ms = [
                (t[1] - t[0]) as f64 * p,
                (t[3] - t[2]) as f64 * p,
                (t[3] - t[0]) as f64 * p,
            ];
            assert!(
                ms[2] <= wall_ms,
                "N = {n}: forward {:.3} ms + inverse {:.3} ms, stamped span {:.3} ms, \
                 host wall {wall_ms:.3} ms",
                ms[0],
                ms[1],
                ms[2]
            );
            if rep > 0 {
                for i in 0..3 {
                    best[i] = best[i].min(ms[i]);
                }
            }
        }
        println!(
            "N = {n} on {}: 3 forward {:.3} ms, 3 inverse {:.3} ms, forward+inverse {:.3} ms (best of 3)",
            c.summary.name, best[0], best[1], best[2]
        );
    }
}

#[test]
fn two_d_grid_and_determinism() {
    if skip_without_gpu() {
        return;
    }
    let _serial = serial();
    let n = 16;
    let x = random(n * n * n, 5);
    let run = |limit: u32| {
        let s = Setup::with_grid_limit(n, limit);
        s.write_real(0, &x);
        s.run(true);
        let spec: Vec<f32> = read(&s.spectrum[0]);
        s.run(false);
        (spec, read::<f32>(&s.real_out[0]))
    };
    let reference = run(u32::MAX);
    assert_eq!(run(u32::MAX), reference, "two runs differ");
    // 1D workgroup counts here: x 4, y and z 5; limit 2 gives 2 x 2 and
    // 2 x 3 grids, limit 3 gives 2 x 2 and 3 x 2 (one masked workgroup).
    for limit in [2, 3] {
        assert_eq!(run(limit), reference, "grid limit {limit} differs");
    }
}

/// N = 128 and 256 (radix 8-8-2 and 8-8-4 lines, batches of 4 strided
/// lines): too slow for every CI run on lavapipe; run with `--ignored`.
#[test]
#[ignore]
fn larger_sizes() {
    if skip_without_gpu() {
        return;
    }
    let _serial = serial();
    // Measured on lavapipe: forward 128: 2.12e-7, 256: 2.15e-7;
    // inverse 128: 2.09e-7, 256: 2.24e-7.
    for n in [128, 256] {
        let e = forward_error(n);
        assert!(e < 3e-6, "N = {n}: forward error {e:.3e}");
        let e = inverse_error(n);
        assert!(e < 3e-6, "N = {n}: inverse error {e:.3e}");
    }
}

/// One dispatch of `shader` (fft_lines or fft_real_x, unsplit) with the
/// given parameters over `lines.div_ceil(batch)` workgroups.
fn dispatch_lines(shader: &str, p: ibrod::fluid::gpu::stockham::Params, bind: &[&wgpu::Buffer]) {
    use ibrod::fluid::gpu::{registry, shaders};
    use wgpu::util::DeviceExt;
    let c = ctx();
    let pipeline = shaders::pipeline(c, registry::shader_named(shader).unwrap()).unwrap();
    let uniform = c
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::bytes_of(&p),
            usage: wgpu::BufferUsages::UNIFORM,
        });
    let mut entries = vec![wgpu::BindGroupEntry {
        binding: 0,
        resource: uniform.as_entire_binding(),
    }];
    for (i, b) in bind.iter().enumerate() {
        entries.push(wgpu::BindGroupEntry {
            binding: 1 + i as u32,
            resource: b.as_entire_binding(),
        });
    }
    let group = c.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(shader),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut enc = c.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(p.lines.div_ceil(p.batch), 1, 1);
    }
    c.queue.submit([enc.finish()]);
    c.check().unwrap();
}

/// e^{-2πi m/N}, m in 0..N, from f64, as StockhamFft builds it.
fn twiddles(n: usize) -> wgpu::Buffer {
    use wgpu::util::DeviceExt;
    let tw: Vec<[f32; 2]> = (0..n)
        .map(|m| {
            let a = -2.0 * std::f64::consts::PI * m as f64 / n as f64;
            [a.cos() as f32, a.sin() as f32]
        })
        .collect();
    ctx()
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("twiddles"),
            contents: bytemuck::cast_slice(&tw),
            usage: wgpu::BufferUsages::STORAGE,
        })
}

/// The kernels' N = 1024 paths, line by line: a 1024³ grid (36 GiB) does
/// not fit this machine, but its passes are the line kernels at these
/// lengths (fft_lines at L = 1024, batch 1; fft_real_x at M = 512),
/// checked here on a few lines against rustfft and realfft in f64.
#[test]
fn n_1024_line_kernels_match_rustfft() {
    if skip_without_gpu() {
        return;
    }
    let _serial = serial();
    use ibrod::fluid::gpu::stockham::Params;
    let n = 1024usize;
    let lines = 6usize;
    let tw = twiddles(n);
    // fft_lines: line l's element j at l + lines·j (stride `lines`), both
    // directions.
    let x: Vec<Complex64> = random(2 * n * lines, 5)
        .chunks(2)
        .map(|p| Complex64::new(p[0], p[1]))
        .collect();
    let mut planner = rustfft::FftPlanner::<f64>::new();
    for inverse in [false, true] {
        let host: Vec<[f32; 2]> = x.iter().map(|z| [z.re as f32, z.im as f32]).collect();
        let data = storage(8 * n * lines, "lines");
        ctx()
            .queue
            .write_buffer(&data, 0, bytemuck::cast_slice(&host));
        let p = Params {
            len: n as u32,
            batch: 1,
            lines: lines as u32,
            nh: lines as u32,
            stride: lines as u32,
            outer: 0,
            tw_step: 1,
            inverse: inverse as u32,
        };
        dispatch_lines("fft_lines", p, &[&tw, &data]);
        let got: Vec<[f32; 2]> = read(&data);
        let plan = if inverse {
            planner.plan_fft_inverse(n)
        } else {
            planner.plan_fft_forward(n)
        };
        let (mut want, mut have) = (Vec::new(), Vec::new());
        for l in 0..lines {
            let mut line: Vec<Complex64> = (0..n).map(|j| x[l + lines * j]).collect();
            plan.process(&mut line);
            want.extend(line);
            have.extend((0..n).map(|j| {
                let v = got[l + lines * j];
                Complex64::new(v[0] as f64, v[1] as f64)
            }));
        }
        let e = rel_err_c(&have, &want);
        println!("fft_lines at L = 1024 (inverse {inverse}): rel error {e:.2e}");
        // f32 at N = 1024; the 3-D transforms measure 2.2e-7 at 256.
        assert!(e < 3e-6, "L = 1024, inverse {inverse}: {e:.3e}");
    }

    // fft_real_x forward at N = 1024 (M = 512 complex, the half-length
    // trick): `lines` real rows in, N/2 + 1 modes each out.
    let xr = random(n * lines, 9);
    let real = storage(4 * n * lines, "real");
    let host: Vec<f32> = xr.iter().map(|&v| v as f32).collect();
    ctx()
        .queue
        .write_buffer(&real, 0, bytemuck::cast_slice(&host));
    let spec = storage(8 * (n / 2 + 1) * lines, "spec");
    let p = Params {
        len: (n / 2) as u32,
        batch: 1,
        lines: lines as u32,
        nh: (n / 2 + 1) as u32,
        stride: 0,
        outer: 0,
        tw_step: 2,
        inverse: 0,
    };
    dispatch_lines("fft_real_x", p, &[&tw, &real, &spec]);
    let got: Vec<[f32; 2]> = read(&spec);
    let r2c = realfft::RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let (mut want, mut have) = (Vec::new(), Vec::new());
    for l in 0..lines {
        let mut row = xr[l * n..(l + 1) * n].to_vec();
        let mut out = r2c.make_output_vec();
        r2c.process(&mut row, &mut out).unwrap();
        want.extend(out);
        have.extend((0..=n / 2).map(|k| {
            let v = got[l * (n / 2 + 1) + k];
            Complex64::new(v[0] as f64, v[1] as f64)
        }));
    }
    let e = rel_err_c(&have, &want);
    println!("fft_real_x at N = 1024: rel error {e:.2e}");
    assert!(e < 3e-6, "real x pass at N = 1024: {e:.3e}");
    // And back (unnormalised): N times the rows.
    let back = storage(4 * n * lines, "real back");
    dispatch_lines(
        "fft_real_x",
        Params { inverse: 1, ..p },
        &[&tw, &back, &spec],
    );
    let got: Vec<f32> = read(&back);
    let have: Vec<f64> = got.iter().map(|&v| v as f64 / n as f64).collect();
    let e = rel_err(&have, &xr);
    println!("fft_real_x inverse at N = 1024: rel error {e:.2e}");
    assert!(e < 3e-6, "inverse real x pass at N = 1024: {e:.3e}");
}
