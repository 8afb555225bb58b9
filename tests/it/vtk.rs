//! ParaView files read back (through vtkio's XML reader) to what was written.

use glam::{DMat3, DVec3};
use ibrod::output::vtk::{PvdWriter, RodSnapshot, vorticity, write_field_vti, write_rod_vtp};
use std::f64::consts::PI;
use std::path::Path;
use vtkio::model::{Attribute, Attributes, DataSet, ElementType, Extent, IOBuffer, Piece, Vtk};

use crate::common;

fn import(path: &Path) -> Vtk {
    Vtk::import(path).unwrap_or_else(|e| panic!("vtkio cannot read {}: {e}", path.display()))
}

fn inline<P: Clone + std::fmt::Debug>(pieces: &[Piece<P>]) -> P {
    assert_eq!(pieces.len(), 1);
    match &pieces[0] {
        Piece::Inline(p) => (**p).clone(),
        other => panic!("expected an inline piece, got {other:?}"),
    }
}

fn f64s(buf: &IOBuffer) -> Vec<f64> {
    match buf {
        IOBuffer::F64(v) => v.clone(),
        other => panic!("expected f64 data, got {:?}", other.scalar_type()),
    }
}

fn f32s(buf: &IOBuffer) -> Vec<f32> {
    match buf {
        IOBuffer::F32(v) => v.clone(),
        other => panic!("expected f32 data, got {:?}", other.scalar_type()),
    }
}

fn array<'a>(attrs: &'a [Attribute], name: &str) -> Option<(&'a ElementType, &'a IOBuffer)> {
    attrs.iter().find_map(|a| match a {
        Attribute::DataArray(d) if d.name == name => Some((&d.elem, &d.data)),
        _ => None,
    })
}

fn vec3s(attrs: &Attributes, name: &str) -> Vec<DVec3> {
    let (elem, data) = array(&attrs.point, name).unwrap_or_else(|| panic!("no point data {name}"));
    assert_eq!(elem.num_comp(), 3, "{name} components");
    f64s(data)
        .chunks(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]))
        .collect()
}

fn cell_scalars(attrs: &Attributes, name: &str) -> Vec<f64> {
    let (elem, data) = array(&attrs.cell, name).unwrap_or_else(|| panic!("no cell data {name}"));
    assert_eq!(elem.num_comp(), 1, "{name} components");
    f64s(data)
}

struct ReadRod {
    x: Vec<DVec3>,
    lines: (Vec<u64>, Vec<u64>),
    data: Attributes,
}

fn read_rod(path: &Path) -> ReadRod {
    let DataSet::PolyData { pieces, .. } = import(path).data else {
        panic!("not PolyData");
    };
    let p = inline(&pieces);
    ReadRod {
        x: f64s(&p.points)
            .chunks(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect(),
        lines: p.lines.expect("no lines").into_xml(),
        data: p.data,
    }
}

#[test]
fn closed_rod_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rod.vtp");
    let (l, r) = (32, 0.7);
    // D1 turns twice about the tangent D3 on the way round, from e_r to e_z.
    let (x, triad) = common::ring(l, r, DVec3::ZERO, |phi, er| {
        let theta = 2.0 * phi;
        theta.cos() * er + theta.sin() * DVec3::Z
    });
    let u: Vec<DVec3> = (0..l)
        .map(|k| DVec3::new(k as f64 * 0.1, -1.0 / 3.0, 1e-7))
        .collect();
    let w: Vec<DVec3> = (0..l).map(|k| DVec3::new(PI, k as f64, -2.5)).collect();
    let ds = 2.0 * PI * r / l as f64;
    let rod = RodSnapshot {
        x: &x,
        triad: &triad,
        u: Some(&u),
        w: Some(&w),
        ds,
        closed: true,
    };
    write_rod_vtp(&path, &rod).unwrap();
    assert!(!dir.path().join("rod.vtp.tmp").exists());
    let got = read_rod(&path);

    // f64 binary arrays: exact.
    assert_eq!(got.x, x);
    let cols = |f: fn(&DMat3) -> DVec3| triad.iter().map(f).collect::<Vec<_>>();
    assert_eq!(vec3s(&got.data, "D1"), cols(|t| t.x_axis));
    assert_eq!(vec3s(&got.data, "D2"), cols(|t| t.y_axis));
    assert_eq!(vec3s(&got.data, "D3"), cols(|t| t.z_axis));
    assert_eq!(vec3s(&got.data, "U"), u);
    assert_eq!(vec3s(&got.data, "W"), w);

    // l two-point line cells, the last closing the loop.
    let (conn, offsets) = got.lines;
    let want_conn: Vec<u64> = (0..l as u64)
        .flat_map(|k| [k, (k + 1) % l as u64])
        .collect();
    assert_eq!(conn, want_conn);
    assert_eq!(offsets, (1..=l as u64).map(|c| 2 * c).collect::<Vec<_>>());

    // Chord 2 r sin(π/l) over Δs = 2π r / l.
    let stretch = cell_scalars(&got.data, "stretch");
    assert_eq!(stretch.len(), l);
    let want = l as f64 / PI * (PI / l as f64).sin() - 1.0;
    for s in &stretch {
        assert!((s - want).abs() < 1e-14, "stretch {s} vs {want}");
    }

    // Twist by the documented formula, recomputed from the triads.
    let twist = cell_scalars(&got.data, "twist");
    assert_eq!(twist.len(), l);
    for k in 0..l {
        let (a, b) = (&triad[k], &triad[(k + 1) % l]);
        let d2 = (a.y_axis + b.y_axis).normalize();
        let want = (b.x_axis - a.x_axis).dot(d2) / ds;
        assert!(
            (twist[k] - want).abs() < 1e-12,
            "twist[{k}] {} vs {want}",
            twist[k]
        );
    }
    // (e_r, e_z) is twist-free along a planar circle, and D1 turns from e_r
    // towards e_z = −D2(θ = 0), i.e. negatively about D3, twice in length 2πr:
    // the twist is −2/r; the discrete value is within 2% at l = 32.
    for t in &twist {
        assert!(
            (t + 2.0 / r).abs() < 0.02 * 2.0 / r,
            "twist {t} vs {}",
            -2.0 / r
        );
    }
}

#[test]
fn open_straight_rod_has_exact_stretch_and_twist() {
    // Along z with spacing 0.11 for Δs = 0.1, D1 rotating by α about D3 = e_z
    // per segment: stretch = 0.1 and twist = 2 sin(α/2)/Δs exactly, since
    // (D1_{k+1} − D1_k) · (D2_k + D2_{k+1})/|·| = 2 sin(α/2).
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("straight.vtp");
    let (l, alpha, ds) = (5, 0.3, 0.1);
    let x: Vec<DVec3> = (0..l)
        .map(|k| DVec3::new(0.0, 0.0, 0.11 * k as f64))
        .collect();
    let triad: Vec<DMat3> = (0..l)
        .map(|k| {
            let a = alpha * k as f64;
            DMat3::from_cols(
                DVec3::new(a.cos(), a.sin(), 0.0),
                DVec3::new(-a.sin(), a.cos(), 0.0),
                DVec3::Z,
            )
        })
        .collect();
    let rod = RodSnapshot {
        x: &x,
        triad: &triad,
        u: None,
        w: None,
        ds,
        closed: false,
    };
    write_rod_vtp(&path, &rod).unwrap();
    let got = read_rod(&path);
    assert_eq!(got.x, x);
    assert_eq!(got.lines.0, vec![0, 1, 1, 2, 2, 3, 3, 4]);
    // Without values U and W are written as zeros (a rod at rest).
    assert_eq!(vec3s(&got.data, "U"), vec![DVec3::ZERO; l]);
    assert_eq!(vec3s(&got.data, "W"), vec![DVec3::ZERO; l]);
    let stretch = cell_scalars(&got.data, "stretch");
    let twist = cell_scalars(&got.data, "twist");
    assert_eq!((stretch.len(), twist.len()), (l - 1, l - 1));
    for s in stretch {
        assert!((s - 0.1).abs() < 1e-12, "stretch {s}");
    }
    let want = 2.0 * (alpha / 2.0).sin() / ds;
    for t in twist {
        assert!((t - want).abs() < 1e-12, "twist {t} vs {want}");
    }
}

#[test]
fn rod_with_mismatched_lengths_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let x = [DVec3::ZERO, DVec3::X];
    let triad = [DMat3::IDENTITY];
    let rod = RodSnapshot {
        x: &x,
        triad: &triad,
        u: None,
        w: None,
        ds: 1.0,
        closed: false,
    };
    let err = write_rod_vtp(&dir.path().join("bad.vtp"), &rod).unwrap_err();
    assert!(err.to_string().contains("triads"), "{err}");
}

fn field(n: usize, f: impl Fn(usize, usize, usize, usize) -> f64) -> [Vec<f64>; 3] {
    std::array::from_fn(|c| {
        let mut v = vec![0.0; n * n * n];
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    v[i + n * (j + n * k)] = f(c, i, j, k);
                }
            }
        }
        v
    })
}

#[test]
fn field_reads_back_at_f32_precision() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fluid.vti");
    let (n, length) = (4, 2.0);
    let vel = field(n, |c, i, j, k| {
        (1.0 + c as f64) * (0.3 * i as f64 + 1.1 * j as f64 - 0.7 * k as f64).sin()
    });
    let vor = field(n, |c, i, j, k| {
        1e3 * c as f64 + 100.0 * i as f64 + 10.0 * j as f64 + k as f64 + 1.0 / 3.0
    });
    write_field_vti(&path, n, length, &vel, &vor).unwrap();

    let DataSet::ImageData {
        extent,
        origin,
        spacing,
        pieces,
        ..
    } = import(&path).data
    else {
        panic!("not ImageData");
    };
    assert_eq!(extent, Extent::Ranges([0..=3, 0..=3, 0..=3]));
    assert_eq!(origin, [0.0; 3]);
    assert_eq!(spacing, [0.5; 3]);
    let piece = inline(&pieces);
    let get = |name| {
        let (elem, data) = array(&piece.data.point, name).unwrap();
        assert_eq!(elem.num_comp(), 3);
        let v = f32s(data);
        assert_eq!(v.len(), 3 * n * n * n);
        v
    };
    let (v, w) = (get("velocity"), get("vorticity"));
    for (i, j, k) in [(0, 0, 0), (1, 2, 3), (3, 0, 1), (3, 3, 3), (2, 1, 0)] {
        let p = i + n * (j + n * k);
        for c in 0..3 {
            for (got, want) in [(v[3 * p + c], vel[c][p]), (w[3 * p + c], vor[c][p])] {
                assert_eq!(got, want as f32, "({i},{j},{k}) component {c}");
                assert!((got as f64 - want).abs() <= 1e-7 * want.abs().max(1.0));
            }
        }
    }
}

#[test]
fn vorticity_is_the_exact_central_difference_curl() {
    // u = (sin(a y), cos(b z), sin(a x) + cos(b y)), a = 2π/L, b = 4π/L.
    // Central differences give G0 sin(a s) = (sin(a h)/h) cos(a s) and
    // G0 cos(b s) = −(sin(b h)/h) sin(b s), so with ca = sin(ah)/h, cb = sin(bh)/h:
    // ω = (cb (sin(b z) − sin(b y)), −ca cos(a x), −ca cos(a y)).
    let (n, length) = (8, 2.5);
    let h = length / n as f64;
    let (a, b) = (2.0 * PI / length, 4.0 * PI / length);
    let (ca, cb) = ((a * h).sin() / h, (b * h).sin() / h);
    let pos = |i: usize| i as f64 * h;
    let u = field(n, |c, i, j, k| {
        let (x, y, z) = (pos(i), pos(j), pos(k));
        match c {
            0 => (a * y).sin(),
            1 => (b * z).cos(),
            _ => (a * x).sin() + (b * y).cos(),
        }
    });
    let want = field(n, |c, i, j, k| {
        let (x, y, z) = (pos(i), pos(j), pos(k));
        match c {
            0 => cb * ((b * z).sin() - (b * y).sin()),
            1 => -ca * (a * x).cos(),
            _ => -ca * (a * y).cos(),
        }
    });
    let got = vorticity(n, length, &u);
    let mut max_err: f64 = 0.0;
    for c in 0..3 {
        for p in 0..n * n * n {
            max_err = max_err.max((got[c][p] - want[c][p]).abs());
        }
    }
    assert!(max_err < 1e-12, "max error {max_err:e}");
    // The curl is not trivially zero: the ω_z amplitude is ca ≈ 2.40.
    assert!(got[2].iter().fold(0.0f64, |m, v| m.max(v.abs())) > 2.0);
}

/// (timestep, file) of each DataSet line, read with plain string search.
fn read_pvd(path: &Path) -> Vec<(f64, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(r#"<VTKFile type="Collection""#));
    assert!(text.trim_end().ends_with("</VTKFile>"));
    let attr = |line: &str, name: &str| {
        let start = line.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
        let len = line[start..].find('"').unwrap();
        line[start..start + len].to_owned()
    };
    text.lines()
        .filter(|l| l.trim_start().starts_with("<DataSet"))
        .map(|l| (attr(l, "timestep").parse().unwrap(), attr(l, "file")))
        .collect()
}

#[test]
fn pvd_lists_files_in_order_and_resume_drops_later_entries() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rod.pvd");
    let mut pvd = PvdWriter::new(&path).unwrap();
    assert!(
        read_pvd(&path).is_empty(),
        "a new collection is valid and empty"
    );
    let times = [0.0, 0.1, 0.30000000000000004, 1.5];
    for (s, t) in times.iter().enumerate() {
        pvd.add(*t, &format!("rod/{s:08}.vtp")).unwrap();
        // After every add the file is complete and lists everything so far.
        assert_eq!(read_pvd(&path).len(), s + 1);
    }
    assert!(!dir.path().join("rod.pvd.tmp").exists());
    let want: Vec<(f64, String)> = times
        .iter()
        .enumerate()
        .map(|(s, t)| (*t, format!("rod/{s:08}.vtp")))
        .collect();
    assert_eq!(read_pvd(&path), want, "times round-trip exactly");

    // Resume from t = 0.30000000000000004: the entry at 1.5 goes.
    let mut resumed = PvdWriter::open_existing(&path, 0.30000000000000004).unwrap();
    assert_eq!(resumed.entries(), &want[..3]);
    assert_eq!(read_pvd(&path), want[..3], "the file is rewritten at once");
    resumed.add(0.4, "rod/a&b.vtp").unwrap();
    let got = read_pvd(&path);
    assert_eq!(got.len(), 4);
    assert_eq!(
        got[3],
        (0.4, "rod/a&amp;b.vtp".to_owned()),
        "file names are XML-escaped"
    );
    let again = PvdWriter::open_existing(&path, f64::INFINITY).unwrap();
    assert_eq!(again.entries()[3], (0.4, "rod/a&b.vtp".to_owned()));

    // A resumed run whose collection is missing starts an empty one.
    let fresh = PvdWriter::open_existing(dir.path().join("none.pvd"), 1.0).unwrap();
    assert!(fresh.entries().is_empty());
    assert!(read_pvd(&dir.path().join("none.pvd")).is_empty());
}

/// The step-0 snapshot of a real run (written before the fluid has moved,
/// with no rod velocity yet) has U and W like every later one, all zeros,
/// and the step-100 one has non-zero U.
#[test]
fn step_zero_vtp_of_a_run_has_zero_u_and_w() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_ibrod"))
        .args([
            "run",
            "quick",
            "--backend",
            "cpu",
            "--steps",
            "100",
            "--out",
        ])
        .arg(&out)
        .env("XDG_RUNTIME_DIR", "/tmp")
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "ibrod run failed: {}",
        String::from_utf8_lossy(&status.stderr)
    );
    let first = read_rod(&out.join("rod").join("00000000.vtp"));
    let l = first.x.len();
    assert_eq!(l, 100);
    for name in ["U", "W"] {
        assert_eq!(vec3s(&first.data, name), vec![DVec3::ZERO; l], "{name}");
    }
    let later = read_rod(&out.join("rod").join("00000100.vtp"));
    let u = vec3s(&later.data, "U");
    assert_eq!(u.len(), l);
    assert!(
        u.iter().any(|v| v.length() > 0.0),
        "U at step 100 is all zero"
    );
}
