//! The headless renderer, checked on the pixels it produces. Needs an adapter
//! (lavapipe or llvmpipe through GL will do); on a machine with none each
//! test says SKIPPED on stderr and passes, and with `IBROD_REQUIRE_GPU=1`
//! (CI) it fails instead.

use glam::{DMat3, DVec2, DVec3};
use ibrod::device::GpuContext;
use ibrod::render::{
    Frame, LABEL_ORIGIN, Renderer, RodView, Style, TOP_MARGIN, ViewKind, save_png,
};
use image::RgbaImage;
use std::f64::consts::TAU;
use std::process::Command;
use std::time::Instant;

use crate::common;
use crate::common::skip_without_gpu;

const W: u32 = 400;
const H: u32 = 200;
const L: f64 = 10.0;
const RING_RADIUS: f64 = 2.5;

fn ctx() -> GpuContext {
    GpuContext::open(None).unwrap_or_else(|e| {
        panic!("render tests need a GPU adapter (lavapipe is enough) and found none: {e:#}")
    })
}

/// The twisted equilibrium ring centred at the box centre: D3 tangent,
/// D1 turning `twists` times about it from +z, D2 = D3 × D1.
fn ring(n: usize, twists: f64) -> (Vec<DVec3>, Vec<DMat3>) {
    common::ring(n, RING_RADIUS, DVec3::splat(0.5 * L), |phi, er| {
        let a = twists * phi;
        a.cos() * DVec3::Z + a.sin() * er
    })
}

fn px(img: &RgbaImage, x: u32, y: u32) -> [u8; 3] {
    let p = img.get_pixel(x, y).0;
    [p[0], p[1], p[2]]
}

/// How far a pixel is from the background colour (sum of channel differences).
fn ink(img: &RgbaImage, x: u32, y: u32, bg: [u8; 3]) -> u32 {
    let p = px(img, x, y);
    (0..3).map(|c| p[c].abs_diff(bg[c]) as u32).sum()
}

fn is_red(p: [u8; 3]) -> bool {
    p[0] > 170 && p[1] < 90 && p[2] < 90
}

fn is_stripe(p: [u8; 3]) -> bool {
    p[0] > 150 && p[1] > 120 && p[2] < 100 && p[0] as i32 - p[2] as i32 > 100
}

/// The documented top-view mapping (camera module docs), written out here
/// independently of the renderer's code.
fn top_scale() -> f64 {
    f64::from((W / 2).min(H)) / (L * (1.0 + 2.0 * TOP_MARGIN))
}

fn top_pixel(p: DVec3) -> DVec2 {
    let s = top_scale();
    DVec2::new(
        f64::from(W / 2) / 2.0 + (p.x - 0.5 * L) * s,
        f64::from(H) / 2.0 - (p.y - 0.5 * L) * s,
    )
}

/// Along 72 rays from `centre`, the ink-weighted mean distance of the
/// non-background pixels within 70 px: the centreline radius of a ring's
/// silhouette (the tube is the only ink there). Returns the mean over rays
/// and the worst ray's distance from `want`.
fn ring_radius(img: &RgbaImage, centre: DVec2, want: f64, bg: [u8; 3]) -> (f64, f64) {
    let mut radii = Vec::new();
    for k in 0..72 {
        let a = TAU * k as f64 / 72.0;
        let dir = DVec2::new(a.cos(), a.sin());
        let (mut wsum, mut rsum) = (0.0, 0.0);
        for step in 0..(70 * 4) {
            let rr = step as f64 * 0.25;
            let p = centre + rr * dir;
            let v = ink(img, p.x as u32, p.y as u32, bg) as f64;
            wsum += v;
            rsum += v * rr;
        }
        assert!(wsum > 0.0, "ray {k} sees no rod");
        radii.push(rsum / wsum);
    }
    let mean = radii.iter().sum::<f64>() / radii.len() as f64;
    let worst = radii.iter().map(|r| (r - want).abs()).fold(0.0, f64::max);
    (mean, worst)
}

#[test]
fn ring_top_view_is_a_circle_of_the_expected_radius() {
    if skip_without_gpu() {
        return;
    }
    let ctx = ctx();
    let mut r = Renderer::new(&ctx, W, H).unwrap();
    let (x, q) = ring(100, 3.0);
    let frame = Frame::new(L, 0.0).with_rod(RodView::closed(&x, &q));
    let img = r.render(&frame).unwrap();
    assert_eq!(img.dimensions(), (W, H));
    let bg = Style::default().background;

    let centre = top_pixel(DVec3::splat(0.5 * L));
    let want_r = RING_RADIUS * top_scale();
    let helper = r.project(ViewKind::Top, L, DVec3::splat(0.5 * L)).unwrap();
    assert!((helper - centre).length() < 1e-9, "{helper} vs {centre}");
    assert_eq!(centre, DVec2::new(100.0, 100.0));
    eprintln!("expected ring radius {want_r:.3} px about {centre}");

    let (mean, worst) = ring_radius(&img, centre, want_r, bg);
    eprintln!("measured ring radius: mean {mean:.3} px, worst ray off by {worst:.3} px");
    assert!(
        (mean - want_r).abs() < 1.0,
        "mean radius {mean} vs {want_r}"
    );
    assert!(worst < 2.0, "a ray is {worst} px off the expected circle");

    // Background, exactly, away from the tube (inside the ring and between
    // the ring and the box edges).
    let tube_px = frame.tube_radius() * top_scale();
    let (lx, ly, lw, lh) = r.label_rect(&frame);
    let mut checked = 0;
    for y in 0..H {
        for xx in 0..W / 2 {
            if xx < lx + lw && y < ly + lh {
                continue; // the time label
            }
            let d = (DVec2::new(f64::from(xx) + 0.5, f64::from(y) + 0.5) - centre).length();
            if d < want_r - tube_px - 3.0 || (d > want_r + tube_px + 3.0 && d < 80.0) {
                assert_eq!(
                    px(&img, xx, y),
                    bg,
                    "background expected at ({xx}, {y}), d = {d:.1}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 10_000, "{checked}");

    // The stripe shows on the rod in both views, and so does the tube colour.
    let count = |x0: u32, x1: u32, f: &dyn Fn([u8; 3]) -> bool| {
        (0..H)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| f(px(&img, x, y)))
            .count()
    };
    let stripe_left = count(0, W / 2, &is_stripe);
    let stripe_right = count(W / 2, W, &is_stripe);
    let blue = count(0, W / 2, &|p| p[2] > 120 && p[2] as i32 - p[0] as i32 > 60);
    eprintln!(
        "stripe pixels: left {stripe_left}, right {stripe_right}; blue tube pixels left {blue}"
    );
    assert!(stripe_left >= 30 && stripe_right >= 30);
    assert!(blue >= 200);
    // No tracers in this frame: no red.
    assert_eq!(count(0, W, &is_red), 0);

    // Deterministic.
    assert_eq!(
        img,
        r.render(&frame).unwrap(),
        "two renders of one frame differ"
    );
}

#[test]
fn twisted_ring_of_the_crate_renders_at_its_equilibrium_radius() {
    if skip_without_gpu() {
        return;
    }
    let ctx = ctx();
    let mut r = Renderer::new(&ctx, W, H).unwrap();
    let rod = ibrod::rod::TwistedRing::paper(RING_RADIUS, 100, 3, 0.0, DVec3::splat(0.5 * L))
        .build(ibrod::rod::Material::isotropic(0.3, 0.2, 54.0, 54.0));
    // (18): the equilibrium radius is r0 cos β, slightly under r0.
    let r1 = (rod.x[0] - DVec3::splat(0.5 * L)).length();
    let img = r.render(&Frame::new(L, 0.0).with_rod(&rod)).unwrap();
    let want = r1 * top_scale();
    let (mean, worst) = ring_radius(
        &img,
        top_pixel(DVec3::splat(0.5 * L)),
        want,
        Style::default().background,
    );
    eprintln!(
        "TwistedRing r1 = {r1:.4}: expected {want:.3} px, mean {mean:.3}, worst ray {worst:.3}"
    );
    assert!((mean - want).abs() < 1.0 && worst < 2.0);
}

#[test]
fn tracers_show_as_red_dots_with_trails() {
    if skip_without_gpu() {
        return;
    }
    let ctx = ctx();
    let mut r = Renderer::new(&ctx, W, H).unwrap();
    let tracers = [DVec3::new(2.0, 2.0, 5.0), DVec3::new(8.0, 3.0, 2.0)];
    let trails = vec![
        (0..10)
            .map(|k| DVec3::new(2.0 + 0.2 * f64::from(10 - k), 2.0, 5.0))
            .collect::<Vec<_>>(),
        // Wraps across the periodic box: no line across the box.
        vec![DVec3::new(0.2, 3.0, 2.0), DVec3::new(9.8, 3.0, 2.0)],
    ];
    let frame = Frame::new(L, 0.0).with_tracers(&tracers, &trails);
    let img = r.render(&frame).unwrap();
    for t in &tracers {
        let p = top_pixel(*t);
        let c = px(&img, p.x as u32, p.y as u32);
        assert!(is_red(c), "tracer at {t} -> {p}: {c:?}");
        let o = r.project(ViewKind::Oblique, L, *t).unwrap();
        let c = px(&img, o.x as u32, o.y as u32);
        assert!(is_red(c), "oblique tracer at {t} -> {o}: {c:?}");
    }
    // The trail runs in +x from the first tracer, fading: tinted red, lighter
    // further back.
    let near = top_pixel(DVec3::new(2.4, 2.0, 5.0));
    let far = top_pixel(DVec3::new(3.8, 2.0, 5.0));
    let a = px(&img, near.x as u32, near.y as u32);
    let b = px(&img, far.x as u32, far.y as u32);
    eprintln!("trail pixel near the tracer {a:?}, far back {b:?}");
    assert!(a[0] > 200 && a[1] < 200 && a[1] == a[2], "{a:?}");
    assert!(
        b[1] > a[1] && b[1] < 255,
        "trail should fade: {a:?} then {b:?}"
    );
    // The wrapped trail draws nothing between x = 1 and x = 9 at y = 3.
    let mid = top_pixel(DVec3::new(5.0, 3.0, 2.0));
    assert_eq!(
        px(&img, mid.x as u32, mid.y as u32),
        Style::default().background
    );
}

#[test]
fn time_label_changes_its_corner_only() {
    if skip_without_gpu() {
        return;
    }
    let ctx = ctx();
    let mut r = Renderer::new(&ctx, W, H).unwrap();
    let (x, q) = ring(60, 1.0);
    let a = r
        .render(&Frame::new(L, 1.0).with_rod(RodView::closed(&x, &q)))
        .unwrap();
    let frame_b = Frame::new(L, 23.45).with_rod(RodView::closed(&x, &q));
    assert_eq!(frame_b.label(), "t = 23.45 s");
    let b = r.render(&frame_b).unwrap();
    let (lx, ly, lw, lh) = r.label_rect(&frame_b);
    let mut changed = 0;
    for (xx, y, p) in a.enumerate_pixels() {
        if p != b.get_pixel(xx, y) {
            assert!(
                xx >= lx && xx < lx + lw && y >= ly && y < ly + lh,
                "pixel ({xx}, {y}) outside the label changed"
            );
            changed += 1;
        }
    }
    let black = (ly..ly + lh)
        .flat_map(|y| (lx..lx + lw).map(move |x| (x, y)))
        .filter(|&(x, y)| px(&b, x, y) == [0, 0, 0])
        .count();
    eprintln!("label rect {lw}×{lh} at ({lx}, {ly}); {changed} pixels changed, {black} black");
    assert!(changed > 50, "{changed}");
    assert!(black > 200, "{black}");
    assert_eq!(LABEL_ORIGIN, (8, 8));
}

#[test]
fn bad_sizes_are_clear_errors() {
    if skip_without_gpu() {
        return;
    }
    let ctx = ctx();
    let max = ctx.limits.max_texture_dimension_2d;
    for (w, h) in [(0, 100), (100, 0), (1, 100), (max + 1, 10), (10, max + 1)] {
        let e = Renderer::new(&ctx, w, h).err().expect("should fail");
        let msg = format!("{e:#}");
        assert!(
            msg.contains(&format!("cannot render {w}×{h}")) && msg.contains(&max.to_string()),
            "{msg}"
        );
    }
    // A frame that does not make sense is refused before drawing.
    let mut r = Renderer::new(&ctx, 64, 32).unwrap();
    let (x, q) = ring(10, 0.0);
    let e = r
        .render(&Frame::new(L, 0.0).with_rod(RodView::closed(&x, &q[..5])))
        .unwrap_err();
    assert!(format!("{e}").contains("10 positions but 5 triads"), "{e}");
    let e = r.render(&Frame::new(0.0, 0.0)).unwrap_err();
    assert!(format!("{e}").contains("box length"), "{e}");
}

/// A figure-eight-like closed curve that crosses over itself, as a buckled
/// supercoiled ring looks, with D1 turning about the tangent.
fn figure_eight(n: usize) -> (Vec<DVec3>, Vec<DMat3>) {
    let c = DVec3::splat(0.5 * L);
    let at = |th: f64| c + DVec3::new(3.2 * th.sin(), 1.8 * (2.0 * th).sin(), 1.0 * th.cos());
    let mut x = Vec::new();
    let mut q = Vec::new();
    for k in 0..n {
        let th = TAU * k as f64 / n as f64;
        let p = at(th);
        let t = (at(th + 1e-4) - at(th - 1e-4)).normalize();
        let n0 = (DVec3::Z - DVec3::Z.dot(t) * t).normalize();
        let phi = 5.0 * th;
        let d1 = phi.cos() * n0 + phi.sin() * t.cross(n0);
        x.push(p);
        q.push(DMat3::from_cols(d1, t.cross(d1), t));
    }
    (x, q)
}

#[test]
fn sample_png_of_a_buckled_rod() {
    if skip_without_gpu() {
        return;
    }
    let ctx = ctx();
    let mut r = Renderer::with_default_size(&ctx).unwrap();
    let (x, q) = figure_eight(240);
    let tracers: Vec<DVec3> = (0..6)
        .map(|k| {
            let a = TAU * f64::from(k) / 6.0;
            DVec3::new(5.0 + 4.0 * a.cos(), 5.0 + 4.0 * a.sin(), 2.0 + f64::from(k))
        })
        .collect();
    let trails: Vec<Vec<DVec3>> = tracers
        .iter()
        .map(|t| {
            (1..=30)
                .rev()
                .map(|j| {
                    let d = DVec3::new(5.0 - t.x, 5.0 - t.y, 0.0).normalize();
                    let side = DVec3::new(-d.y, d.x, 0.0);
                    *t + 0.04 * f64::from(j) * side + 0.002 * f64::from(j * j) * d
                })
                .collect()
        })
        .collect();
    let frame = Frame::new(L, 12.34)
        .with_rod(RodView::closed(&x, &q))
        .with_tracers(&tracers, &trails);
    let img = r.render(&frame).unwrap();
    let t0 = Instant::now();
    let again = r.render(&frame).unwrap();
    let dt = t0.elapsed();
    eprintln!(
        "one {}×{} frame on {}: {:.1} ms",
        img.width(),
        img.height(),
        ctx.summary.name,
        dt.as_secs_f64() * 1e3
    );
    assert_eq!(img, again);
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("render_sample.png");
    save_png(&img, &png).unwrap();
    let back = image::open(&png).unwrap().to_rgba8();
    assert_eq!(back, img, "PNG round trip");

    let glyphs = Frame::new(L, 3.0)
        .with_rod(RodView::closed(&x, &q))
        .with_glyphs(true);
    let mut small = Renderer::new(&ctx, 640, 320).unwrap();
    small
        .render_png(&glyphs, tmp.path().join("render_sample_glyphs.png"))
        .unwrap();
}

/// Where the child run of `both_views_are_drawn_on_the_gl_adapter` writes
/// its frame; set only in that child.
const GL_FRAME: &str = "IBROD_TEST_GL_FRAME";

/// Pixels of tube colour (blue) in columns x0..x1.
fn tube_pixels(img: &RgbaImage, x0: u32, x1: u32) -> usize {
    (0..img.height())
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let p = px(img, x, y);
            p[2] > 120 && p[2] as i32 - p[0] as i32 > 60
        })
        .count()
}

/// On the OpenGL adapter (llvmpipe through GL: what a machine without a
/// Vulkan driver has) both views are drawn, and the frame matches this
/// process's adapter. The test runs itself again with the Vulkan drivers
/// hidden (`VK_ICD_FILENAMES=/nonexistent`), so the child can only find GL.
#[test]
fn both_views_are_drawn_on_the_gl_adapter() {
    if skip_without_gpu() {
        return;
    }
    let (x, q) = ring(100, 3.0);
    let frame = Frame::new(L, 1.5).with_rod(RodView::closed(&x, &q));
    if let Some(out) = std::env::var_os(GL_FRAME) {
        let ctx = ctx();
        assert_eq!(ctx.summary.backend, "Gl", "{}", ctx.summary.line());
        let img = Renderer::new(&ctx, W, H).unwrap().render(&frame).unwrap();
        save_png(&img, out).unwrap();
        return;
    }

    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("gl.png");
    let o = Command::new(std::env::current_exe().unwrap())
        // Its name in this binary is the module path's tail and the fn name.
        .arg(format!(
            "{}::both_views_are_drawn_on_the_gl_adapter",
            module_path!().split_once("::").map_or("", |(_, m)| m)
        ))
        .arg("--exact")
        .args(["--nocapture", "--test-threads=1"])
        .env("VK_ICD_FILENAMES", "/nonexistent")
        .env("VK_DRIVER_FILES", "/nonexistent")
        .env_remove("WGPU_BACKEND")
        .env_remove("IBROD_ADAPTER")
        .env(GL_FRAME, &png)
        .output()
        .unwrap();
    let child = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "the GL child failed:\n{child}");
    if !png.exists() {
        // The child found no adapter at all with Vulkan hidden and said so.
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED both_views_are_drawn_on_the_gl_adapter: no OpenGL adapter (install \
             libegl-mesa0 and libgl1-mesa-dri)"
        );
        return;
    }
    let gl = image::open(&png).unwrap().to_rgba8();
    assert_eq!(gl.dimensions(), (W, H));

    // The bug this guards: the left (top) view came back fully transparent.
    let clear = gl.pixels().filter(|p| p.0[3] != 255).count();
    assert_eq!(clear, 0, "{clear} pixels of the GL frame are not opaque");
    let (left, right) = (tube_pixels(&gl, 0, W / 2), tube_pixels(&gl, W / 2, W));
    // Measured on llvmpipe through GL: 713 in the top view, 186 in the
    // oblique one (the ring seen from 30° above is a thin ellipse).
    eprintln!("GL frame: {left} tube pixels in the top view, {right} in the oblique view");
    assert!(left >= 100 && right >= 100, "left {left}, right {right}");

    // The same frame on this process's adapter (lavapipe through Vulkan
    // where it is installed).
    let ctx = ctx();
    let here = Renderer::new(&ctx, W, H).unwrap().render(&frame).unwrap();
    let diffs: Vec<u8> = gl
        .pixels()
        .zip(here.pixels())
        .map(|(a, b)| (0..4).map(|c| a.0[c].abs_diff(b.0[c])).max().unwrap())
        .collect();
    let differing = diffs.iter().filter(|&&d| d > 0).count();
    let worst = diffs.iter().copied().max().unwrap();
    eprintln!(
        "GL vs {}: {differing} of {} pixels differ, by at most {worst}",
        ctx.summary.line(),
        diffs.len()
    );
    // Measured, GL against lavapipe through Vulkan: 1 of 80 000 pixels
    // differs, by 1 in one channel.
    assert!(
        differing <= diffs.len() / 1000 && worst <= 16,
        "{differing} pixels differ, by up to {worst}"
    );
}

/// `ibrod render` on a snapshot with a non-finite value names the file and
/// the point.
#[test]
fn render_names_the_snapshot_with_a_non_finite_point() {
    if skip_without_gpu() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let o = common::ibrod()
        .args(["run", "quick", "--backend", "cpu", "--steps", "2", "--out"])
        .arg(&run)
        .output()
        .unwrap();
    common::succeeded(&o);
    let csv = run.join("rod/00000002.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    // Line 5 is point 3; its y becomes NaN.
    let bad: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 4 {
                let mut v: Vec<&str> = l.split(',').collect();
                v[1] = "NaN";
                v.join(",")
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(&csv, bad.join("\n") + "\n").unwrap();
    let o = common::ibrod()
        .args(["render", run.to_str().unwrap(), "--size", "64x32", "--out"])
        .arg(tmp.path().join("frames"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains(&csv.display().to_string()) && err.contains("point 3 is not finite"),
        "{err}"
    );
}

/// Two open rods in one frame: both are drawn, each ends at its end point
/// (a cap, no closing segment back to its first point).
#[test]
fn open_rods_are_drawn_with_ends_and_no_closing_segment() {
    if skip_without_gpu() {
        return;
    }
    let ctx = ctx();
    let mut r = Renderer::new(&ctx, W, H).unwrap();
    // A half circle (open: its two ends 4 cm apart, nothing between them)
    // and a straight rod along x below it.
    let half: Vec<DVec3> = (0..60)
        .map(|k| {
            let a = std::f64::consts::PI * k as f64 / 59.0;
            DVec3::new(5.0 + 2.0 * a.cos(), 5.0 + 2.0 * a.sin(), 5.0)
        })
        .collect();
    let line: Vec<DVec3> = (0..30)
        .map(|k| DVec3::new(3.0 + 4.0 * k as f64 / 29.0, 2.0, 5.0))
        .collect();
    let frame_of = |x: &[DVec3]| -> Vec<DMat3> { ibrod::rod::frame_along(x, false) };
    let (qh, ql) = (frame_of(&half), frame_of(&line));
    let frame = Frame::new(L, 0.0)
        .with_rod(RodView {
            positions: &half,
            triads: &qh,
            closed: false,
        })
        .with_rod(RodView {
            positions: &line,
            triads: &ql,
            closed: false,
        });
    let img = r.render(&frame).unwrap();
    let bg = Style::default().background;
    let at = |p: DVec3| {
        let q = top_pixel(p);
        ink(&img, q.x as u32, q.y as u32, bg)
    };
    // Both rods are drawn: the top of the arc and the middle of the line.
    assert!(at(DVec3::new(5.0, 7.0, 5.0)) > 100, "the arc");
    assert!(at(DVec3::new(5.0, 2.0, 5.0)) > 100, "the straight rod");
    // No closing segment across the arc's open side, nothing past the
    // line's ends (tube radius 0.1 cm; 0.5 cm beyond is clear).
    assert_eq!(
        at(DVec3::new(5.0, 5.0, 5.0)),
        0,
        "a closing segment was drawn"
    );
    assert_eq!(
        at(DVec3::new(2.5, 2.0, 5.0)),
        0,
        "ink before the line's start"
    );
    assert_eq!(at(DVec3::new(7.5, 2.0, 5.0)), 0, "ink past the line's end");
    // The end caps: the tube reaches its end points.
    let (a, b) = (
        at(DVec3::new(3.05, 2.0, 5.0)),
        at(DVec3::new(6.95, 2.0, 5.0)),
    );
    // Measured 238 at both ends (a full tube pixel).
    eprintln!("ink at the ends: {a} {b}");
    assert!(a > 30 && b > 30, "{a} {b}");
}
