//! The vkfft-rs GPU FFT (src/fluid/gpu/vkfft.rs) against an f64 rustfft oracle on
//! the project's layouts. Runs on whatever adapter wgpu finds — Mesa
//! lavapipe in CI. On a machine with no adapter at all each test says
//! SKIPPED on stderr and passes; with `IBROD_REQUIRE_GPU=1` (CI) it fails.

use ibrod::device::GpuContext;
use ibrod::fluid::gpu::buffers::STORAGE;
use ibrod::fluid::gpu::fft::{FftBuffers, GpuFft, Stamps};
use ibrod::fluid::gpu::vkfft::VkFft;
use rustfft::FftPlanner;
use rustfft::num_complex::Complex64;

use crate::common::{Rng, rel_err, rel_err_c, skip_without_gpu};

fn context() -> GpuContext {
    GpuContext::open(None).unwrap_or_else(|e| {
        panic!("GPU tests need an adapter (install mesa-vulkan-drivers for lavapipe): {e:#}")
    })
}

/// The three components' buffers and a plan bound to them.
struct Setup {
    ctx: GpuContext,
    n: usize,
    real_in: [wgpu::Buffer; 3],
    spectrum: [wgpu::Buffer; 3],
    real_out: [wgpu::Buffer; 3],
}

fn half(n: usize) -> usize {
    (n / 2 + 1) * n * n
}

impl Setup {
    fn new(n: usize) -> Setup {
        let ctx = context();
        let make = |label: &str, size: usize| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage: STORAGE,
                mapped_at_creation: false,
            })
        };
        let n3 = n * n * n;
        Setup {
            real_in: std::array::from_fn(|_| make("real_in", 4 * n3)),
            spectrum: std::array::from_fn(|_| make("spectrum", 8 * half(n))),
            real_out: std::array::from_fn(|_| make("real_out", 4 * n3)),
            n,
            ctx,
        }
    }

    fn bufs(&self) -> FftBuffers<'_> {
        FftBuffers {
            real_in: std::array::from_fn(|c| std::slice::from_ref(&self.real_in[c])),
            spectrum: std::array::from_fn(|c| std::slice::from_ref(&self.spectrum[c])),
            real_out: std::array::from_fn(|c| std::slice::from_ref(&self.real_out[c])),
        }
    }

    fn fft(&self) -> VkFft {
        VkFft::new(&self.ctx, self.n, self.bufs()).expect("vkfft plan")
    }

    fn upload_real(&self, c: usize, x: &[f64]) {
        let v: Vec<f32> = x.iter().map(|&a| a as f32).collect();
        self.ctx
            .queue
            .write_buffer(&self.real_in[c], 0, bytemuck::cast_slice(&v));
    }

    fn upload_spectrum(&self, c: usize, s: &[Complex64]) {
        let v: Vec<f32> = s.iter().flat_map(|z| [z.re as f32, z.im as f32]).collect();
        self.ctx
            .queue
            .write_buffer(&self.spectrum[c], 0, bytemuck::cast_slice(&v));
    }

    fn download(&self, b: &wgpu::Buffer) -> Vec<f32> {
        let staging = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: b.size(),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(b, 0, &staging, 0, b.size());
        self.ctx.queue.submit([enc.finish()]);
        staging.map_async(wgpu::MapMode::Read, .., |r| r.expect("map"));
        self.ctx.wait().expect("wait");
        let v = bytemuck::cast_slice(&staging.get_mapped_range(..)).to_vec();
        staging.unmap();
        v
    }

    fn spectrum(&self, c: usize) -> Vec<Complex64> {
        self.download(&self.spectrum[c])
            .chunks(2)
            .map(|p| Complex64::new(p[0] as f64, p[1] as f64))
            .collect()
    }

    fn real_out(&self, c: usize) -> Vec<f64> {
        self.download(&self.real_out[c])
            .iter()
            .map(|&a| a as f64)
            .collect()
    }

    fn run(&self, fft: &VkFft, forward: bool, inverse: bool) {
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        if forward {
            fft.encode_forward(&mut enc, None);
        }
        if inverse {
            fft.encode_inverse(&mut enc, None);
        }
        self.ctx.queue.submit([enc.finish()]);
        self.ctx.wait().expect("wait");
        self.ctx.check().expect("device errors");
    }
}

/// Full 3-D DFT in f64 (x fastest), sign -1 forward / +1 inverse, unnormalised.
fn dft3(n: usize, data: &mut [Complex64], forward: bool) {
    let mut planner = FftPlanner::<f64>::new();
    let plan = if forward {
        planner.plan_fft_forward(n)
    } else {
        planner.plan_fft_inverse(n)
    };
    let mut line = vec![Complex64::new(0.0, 0.0); n];
    for stride in [1, n, n * n] {
        for base in 0..n * n * n {
            // `base` is the first element of a line along this axis.
            if (base / stride) % n != 0 {
                continue;
            }
            for (t, l) in line.iter_mut().enumerate() {
                *l = data[base + t * stride];
            }
            plan.process(&mut line);
            for (t, l) in line.iter().enumerate() {
                data[base + t * stride] = *l;
            }
        }
    }
}

/// Half spectrum (m_x in 0..=N/2, m_x fastest) of a real field, in f64.
fn half_spectrum(n: usize, x: &[f64]) -> Vec<Complex64> {
    let mut full: Vec<Complex64> = x.iter().map(|&a| Complex64::new(a, 0.0)).collect();
    dft3(n, &mut full, true);
    let h = n / 2 + 1;
    let mut out = Vec::with_capacity(half(n));
    for mz in 0..n {
        for my in 0..n {
            for mx in 0..h {
                out.push(full[mx + n * (my + n * mz)]);
            }
        }
    }
    out
}

const SIZES: [usize; 3] = [8, 16, 32];

#[test]
fn forward_matches_f64_dft() {
    if skip_without_gpu() {
        return;
    }
    for n in SIZES {
        let s = Setup::new(n);
        let fft = s.fft();
        assert_eq!(fft.name(), "vkfft");
        let mut rng = Rng(n as u64);
        let x: [Vec<f64>; 3] = std::array::from_fn(|_| rng.values(n * n * n));
        for (c, xc) in x.iter().enumerate() {
            s.upload_real(c, xc);
        }
        s.run(&fft, true, false);
        for (c, xc) in x.iter().enumerate() {
            let want = half_spectrum(n, xc);
            let err = rel_err_c(&s.spectrum(c), &want);
            println!("forward N={n} component {c}: max rel err {err:.2e}");
            // Measured on lavapipe: ≤ 4.9e-7 over N = 8, 16, 32 (grows with N).
            assert!(err < 5e-6, "forward N={n} c={c}: rel err {err:e}");
        }
    }
}

#[test]
fn inverse_matches_f64_dft() {
    if skip_without_gpu() {
        return;
    }
    for n in SIZES {
        let s = Setup::new(n);
        let fft = s.fft();
        let mut rng = Rng(100 + n as u64);
        let x: [Vec<f64>; 3] = std::array::from_fn(|_| rng.values(n * n * n));
        for (c, xc) in x.iter().enumerate() {
            s.upload_spectrum(c, &half_spectrum(n, xc));
        }
        s.run(&fft, false, true);
        let n3 = (n * n * n) as f64;
        for (c, xc) in x.iter().enumerate() {
            let want: Vec<f64> = xc.iter().map(|a| a * n3).collect();
            let err = rel_err(&s.real_out(c), &want);
            println!("inverse N={n} component {c}: max rel err {err:.2e}");
            // Measured on lavapipe: ≤ 6.4e-7 over N = 8, 16, 32 (grows with N).
            assert!(err < 6e-6, "inverse N={n} c={c}: rel err {err:e}");
        }
    }
}

#[test]
fn round_trip_is_n_cubed() {
    if skip_without_gpu() {
        return;
    }
    for n in SIZES {
        let s = Setup::new(n);
        let fft = s.fft();
        let mut rng = Rng(200 + n as u64);
        let x: [Vec<f64>; 3] = std::array::from_fn(|_| rng.values(n * n * n));
        // Twice, so stale scratch from the first run would show in the second.
        for round in 0..2 {
            for (c, xc) in x.iter().enumerate() {
                let scaled: Vec<f64> = xc.iter().map(|a| a * (round + 1) as f64).collect();
                s.upload_real(c, &scaled);
            }
            s.run(&fft, true, true);
            let n3 = (n * n * n) as f64;
            for (c, xc) in x.iter().enumerate() {
                let want: Vec<f64> = xc.iter().map(|a| a * n3 * (round + 1) as f64).collect();
                let err = rel_err(&s.real_out(c), &want);
                println!("round trip N={n} component {c} round {round}: max rel err {err:.2e}");
                // Measured on lavapipe: ≤ 6.6e-7 over N = 8, 16, 32, equal
                // in both rounds.
                assert!(err < 7e-6, "round trip N={n} c={c}: rel err {err:e}");
            }
        }
    }
}

#[test]
fn single_mode_lands_at_its_index() {
    if skip_without_gpu() {
        return;
    }
    let n = 16;
    let s = Setup::new(n);
    let fft = s.fft();
    // A different mode per component, asymmetric so swapped axes show.
    let modes = [(1usize, 2usize, 3usize), (3, 0, 5), (0, 7, 1)];
    for (c, &(a, b, k)) in modes.iter().enumerate() {
        let mut x = vec![0.0; n * n * n];
        for z in 0..n {
            for y in 0..n {
                for i in 0..n {
                    let ph =
                        2.0 * std::f64::consts::PI * ((a * i + b * y + k * z) as f64) / n as f64;
                    x[i + n * (y + n * z)] = ph.cos();
                }
            }
        }
        s.upload_real(c, &x);
    }
    s.run(&fft, true, false);
    let n3 = (n * n * n) as f64;
    let h = n / 2 + 1;
    for (c, &(a, b, k)) in modes.iter().enumerate() {
        let spec = s.spectrum(c);
        // cos → N³/2 at +m and at −m; for m_x = 0 both live in the half
        // spectrum (at (0, b, k) and (0, −b, −k)).
        let idx = |mx: usize, my: usize, mz: usize| mx + h * (my + n * mz);
        let mut want = vec![Complex64::new(0.0, 0.0); half(n)];
        want[idx(a, b, k)] += n3 / 2.0;
        if a == 0 {
            want[idx(0, (n - b) % n, (n - k) % n)] += n3 / 2.0;
        }
        let err = rel_err_c(&spec, &want);
        let peak = spec[idx(a, b, k)];
        println!(
            "mode {:?} component {c}: peak {peak}, max rel err {err:.2e}",
            (a, b, k)
        );
        // Measured on lavapipe: ≤ 4.1e-8.
        assert!(err < 4e-7, "mode {:?}: rel err {err:e}", (a, b, k));
    }
}

#[test]
fn n_256_fails_naming_the_dispatch_limit() {
    if skip_without_gpu() {
        return;
    }
    let ctx = context();
    let tiny = |label| {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: 16,
            usage: STORAGE,
            mapped_at_creation: false,
        })
    };
    let b: Vec<wgpu::Buffer> = (0..9).map(|_| tiny("tiny")).collect();
    let bufs = FftBuffers {
        real_in: std::array::from_fn(|c| std::slice::from_ref(&b[c])),
        spectrum: std::array::from_fn(|c| std::slice::from_ref(&b[3 + c])),
        real_out: std::array::from_fn(|c| std::slice::from_ref(&b[6 + c])),
    };
    assert!(ctx.limits.max_compute_workgroups_per_dimension < 65536);
    let err = match VkFft::new(&ctx, 256, bufs) {
        Ok(_) => panic!("N = 256 planned, but vkfft-rs needs 65536 workgroups in x"),
        Err(e) => format!("{e:#}"),
    };
    println!("{err}");
    assert!(
        err.contains("max_compute_workgroups_per_dimension") && err.contains("65536"),
        "unclear error: {err}"
    );
}

/// Forward and inverse 32³ transforms timed by timestamps: the stamps are in
/// order, each transform takes time, and the stamped span fits in the host's
/// wall time around the submission. Measured on lavapipe (best of 4):
/// forward 22.9 ms, inverse 18.5 ms.
#[test]
fn timing_32_from_timestamps() {
    if skip_without_gpu() {
        return;
    }
    let n = 32;
    let s = Setup::new(n);
    let fft = s.fft();
    let mut rng = Rng(7);
    for c in 0..3 {
        s.upload_real(c, &rng.values(n * n * n));
    }
    if !s.ctx.timestamps {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED timing_32_from_timestamps: adapter {} has no timestamp queries",
            s.ctx.summary.name
        );
        return;
    }
    let set = s.ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
        label: Some("vkfft stamps"),
        ty: wgpu::QueryType::Timestamp,
        count: 4,
    });
    let resolve = s.ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("resolve"),
        size: 32,
        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let period = s.ctx.queue.get_timestamp_period() as f64;
    let (mut best_f, mut best_i) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..4 {
        let mut enc = s.ctx.device.create_command_encoder(&Default::default());
        let st = |begin| Stamps {
            set: &set,
            begin,
            end: begin + 1,
        };
        fft.encode_forward(&mut enc, Some(st(0)));
        fft.encode_inverse(&mut enc, Some(st(2)));
        enc.resolve_query_set(&set, 0..4, &resolve, 0);
        let wall = std::time::Instant::now();
        s.ctx.queue.submit([enc.finish()]);
        // The download waits for the transforms before it maps.
        let t: Vec<u64> = bytemuck::cast_slice(&s.download(&resolve)).to_vec();
        let wall_ms = wall.elapsed().as_secs_f64() * 1e3;
        s.ctx.check().expect("device errors");
        assert!(
            t[0] < t[1] && t[1] <= t[2] && t[2] < t[3],
            "timestamps out of order or empty phases: {t:?}"
        );
        let (f, i) = (
            (t[1] - t[0]) as f64 * period * 1e-6,
            (t[3] - t[2]) as f64 * period * 1e-6,
        );
        let span = (t[3] - t[0]) as f64 * period * 1e-6;
        assert!(
            span <= wall_ms,
            "forward {f:.3} ms + inverse {i:.3} ms, stamped span {span:.3} ms, host wall \
             {wall_ms:.3} ms"
        );
        best_f = best_f.min(f);
        best_i = best_i.min(i);
    }
    println!(
        "vkfft 32³ × 3 components on {}: forward {best_f:.3} ms, inverse {best_i:.3} ms \
         (best of 4; {} + {} dispatches per component)",
        s.ctx.summary.name,
        fft.passes_per_component(true),
        fft.passes_per_component(false)
    );
}

/// Mixed-radix (12 = 2²·3) and prime (17, vkfft-rs's Rader/Bluestein paths)
/// grids also run; the simulator does not require powers of two.
#[test]
fn non_power_of_two_sizes() {
    if crate::common::skip_long_gpu_test() {
        return;
    }
    for n in [12, 17] {
        let s = Setup::new(n);
        let fft = s.fft();
        let mut rng = Rng(300 + n as u64);
        let x: [Vec<f64>; 3] = std::array::from_fn(|_| rng.values(n * n * n));
        for (c, xc) in x.iter().enumerate() {
            s.upload_real(c, xc);
        }
        s.run(&fft, true, false);
        for (c, xc) in x.iter().enumerate() {
            let err = rel_err_c(&s.spectrum(c), &half_spectrum(n, xc));
            println!("forward N={n} component {c}: max rel err {err:.2e}");
            // Measured on lavapipe: ≤ 2.6e-7 (N = 17).
            assert!(err < 3e-6, "forward N={n} c={c}: rel err {err:e}");
        }
        s.run(&fft, false, true);
        let n3 = (n * n * n) as f64;
        for (c, xc) in x.iter().enumerate() {
            let want: Vec<f64> = xc.iter().map(|a| a * n3).collect();
            let err = rel_err(&s.real_out(c), &want);
            println!("round trip N={n} component {c}: max rel err {err:.2e}");
            // Measured on lavapipe: ≤ 7.5e-7 (N = 17).
            assert!(err < 8e-6, "round trip N={n} c={c}: rel err {err:e}");
        }
    }
}
