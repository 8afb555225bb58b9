//! Distances in the periodic box: every search (points within a rod,
//! between rods, segments, passages) takes the minimum image, and equals
//! the all-pairs definition bit for bit; the start-up check and the run's
//! diagnostics see rods that meet across a face of the box.

use crate::common::Rng;
use glam::DVec3;
use ibrod::rod::cells::min_image;
use ibrod::rod::contact::{Strand, min_segment_distance, passages};
use ibrod::rod::topology::{min_distance_across, min_distance_between, self_distance};
use ibrod::scene::Scene;

/// The definition: all pairs, each difference folded to its nearest image.
fn by_definition(x: &[DVec3], skip: usize, closed: bool, l: f64) -> f64 {
    let n = x.len();
    let mut m = f64::INFINITY;
    for i in 0..n {
        for j in i + 1..n {
            let d = j - i;
            let d = if closed { d.min(n - d) } else { d };
            if d > skip {
                m = m.min(min_image(x[i] - x[j], Some(l)).length_squared());
            }
        }
    }
    m.sqrt()
}

/// A random walk of `n` steps of ~`step` that wanders across the box's
/// faces (coordinates below 0 and beyond L, as a moving rod's are).
fn walk(rng: &mut Rng, n: usize, step: f64, start: DVec3) -> Vec<DVec3> {
    let mut p = start;
    (0..n)
        .map(|_| {
            p += step * rng.vec();
            p
        })
        .collect()
}

#[test]
fn self_distance_in_the_minimum_image_equals_the_definition_bitwise() {
    let mut rng = Rng(7);
    // Boxes from a few cubes across (every cube a neighbour) to many.
    for &l in &[0.5, 1.0, 2.0, 4.0, 10.0] {
        for &closed in &[true, false] {
            for skip in [1, 4, 10] {
                let x = walk(&mut rng, 300, 0.05, DVec3::splat(l - 0.2));
                let want = by_definition(&x, skip, closed, l);
                let got = self_distance(&x, skip, closed, Some(l));
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "L = {l}, closed {closed}, skip {skip}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn distances_between_rods_see_the_image_across_the_face() {
    let l = 10.0;
    let line = |z: f64| -> Vec<DVec3> {
        (0..100)
            .map(|k| DVec3::new(1.0 + 0.05 * k as f64, 5.0, z))
            .collect()
    };
    // 0.2 cm apart through the face z = 0 ≡ L.
    let (a, b) = (line(0.1), line(l - 0.1));
    let d = min_distance_between(&a, &b, Some(l));
    assert!((d - 0.2).abs() < 1e-12, "{d}");
    assert!((min_distance_between(&a, &b, None) - (l - 0.2)).abs() < 1e-12);
    let across = min_distance_across(&[&a, &b], Some(l));
    assert_eq!(across.to_bits(), d.to_bits());
    // The same place, one box length apart.
    let c = line(0.1 + l);
    assert_eq!(min_distance_between(&a, &c, Some(l)), 0.0);
    // Random rods: the cell lists against all pairs in the minimum image.
    let mut rng = Rng(11);
    for &l in &[1.0, 3.0, 10.0] {
        let a = walk(&mut rng, 200, 0.04, DVec3::splat(0.05));
        let b = walk(&mut rng, 150, 0.04, DVec3::splat(l - 0.05));
        let mut want = f64::INFINITY;
        for p in &a {
            for q in &b {
                want = want.min(min_image(*p - *q, Some(l)).length_squared());
            }
        }
        let want = want.sqrt();
        assert_eq!(
            min_distance_between(&a, &b, Some(l)).to_bits(),
            want.to_bits(),
            "L = {l}"
        );
        assert_eq!(
            min_distance_across(&[&a, &b], Some(l)).to_bits(),
            want.to_bits(),
            "L = {l}"
        );
    }
}

fn strands(xs: &[Vec<DVec3>]) -> Vec<Strand<'_>> {
    xs.iter().map(|x| Strand { x, closed: false }).collect()
}

#[test]
fn segments_and_passages_across_the_face_are_seen_as_mid_box() {
    let l = 4.0;
    // Rod a along x at height z, rod b along y at height w: crossed.
    let along_x = |z: f64| -> Vec<DVec3> {
        (0..21)
            .map(|k| DVec3::new(1.05 + 0.1 * k as f64, 2.0, z))
            .collect()
    };
    let along_y = |z: f64| -> Vec<DVec3> {
        (0..21)
            .map(|k| DVec3::new(2.0, 1.05 + 0.1 * k as f64, z))
            .collect()
    };
    let open = |x: &[DVec3]| -> Vec<DVec3> { x.to_vec() };
    let pair = |a: &'_ [DVec3], b: &'_ [DVec3]| -> Vec<Vec<DVec3>> { vec![open(a), open(b)] };
    for (what, base) in [("mid-box", 2.0), ("across z = 0", 0.0)] {
        // b sits 0.05 below a (in the image, across the face), then 0.05 above.
        let a = along_x(base + 0.02);
        let b0 = along_y(base - 0.03 + if base == 0.0 { l } else { 0.0 });
        let b1 = along_y(base + 0.07 + if base == 0.0 { l } else { 0.0 });
        let (before, after) = (pair(&a, &b0), pair(&a, &b1));
        let (before, after) = (strands(&before), strands(&after));
        let gap = min_segment_distance(&before, 1, Some(l));
        assert!((gap - 0.05).abs() < 1e-9, "{what}: gap {gap}");
        let found = passages(&before, &after, 1, Some(l));
        assert_eq!(found.len(), 1, "{what}: {found:?}");
        assert!((found[0].gap_before - 0.05).abs() < 1e-9, "{what}");
    }
}

fn two_rods(z_a: f64, z_b: f64) -> String {
    let rod = |name: &str, z: f64| {
        format!(
            r#"
[[rod]]
name = "{name}"
shape = "straight"
points = 21
length = 2.0
center = [2.0, 2.0, {z}]
direction = [1.0, 0.0, 0.0]
bend_modulus = 1.0
twist_modulus = 1.0
shear_modulus = 300.0
stretch_modulus = 300.0
"#
        )
    };
    format!(
        "name = \"images\"\n[domain]\nlength = 4.0\ncells = 16\n[fluid]\ndensity = 1.0\nviscosity = 1.0\n\
         [time]\ndt = 0.001\nend = 0.01\n{}{}",
        rod("a", z_a),
        rod("b", z_b)
    )
}

#[test]
fn rods_that_start_together_across_the_box_are_refused() {
    // One box length apart: the same place. 0.1 cm apart across z = 0.
    for (z_a, z_b) in [(0.0, 4.0), (0.05, 3.95)] {
        let err = Scene::from_toml(&two_rods(z_a, z_b), "images.toml")
            .err()
            .unwrap_or_else(|| panic!("rods at z = {z_a} and {z_b} were accepted"))
            .to_string();
        assert!(err.contains("start") && err.contains("apart"), "{err}");
    }
    // Half a box apart is fine.
    Scene::from_toml(&two_rods(1.0, 3.0), "images.toml").unwrap();
}

#[test]
fn the_run_measures_the_distance_between_rods_across_the_face() {
    // 0.5 cm apart across z = 0 (h = 0.25, c = h): accepted, and the
    // diagnostics' min_distance is 0.5, not the 3.5 of the plain difference.
    let scene = Scene::from_toml(&two_rods(0.25, 3.75), "images.toml").unwrap();
    let fluid = scene.open_fluid(&ibrod::fluid::Backend::cpu()).unwrap();
    let sim = ibrod::run::Simulation::new(&scene, fluid);
    let d = sim.diagnostics().min_distance;
    assert!((d - 0.5).abs() < 1e-9, "{d}");
}
