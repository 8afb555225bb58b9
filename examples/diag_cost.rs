//! What one row of diagnostics.csv costs in its three rod terms (Tw, Wr,
//! minimum self-distance) as the rod grows, and the O(l²) self-distance
//! loop the cell list replaced, for comparison.
//!
//!     cargo run --release --example diag_cost [POINTS ...]
//!
//! Default points: 10000 100000. The rod is the quick scene's perturbed
//! p = 5 ring (radius 2.5) at l points, the skip of the minimum distance
//! is the run loop's ⌈4c/Δs⌉ with c = 2Δs (the paper's Δs ≈ h/2, c = h), 8.
//! Distances are taken in the quick scene's 10 cm periodic box.

use ibrod::rod::topology::{min_distance, min_distance_exhaustive, twist, writhe};
use ibrod::rod::{Material, TwistedRing};
use std::time::Instant;

/// Median wall time in ms of `reps` calls (at least one), and the last value.
fn time(reps: usize, mut f: impl FnMut() -> f64) -> (f64, f64) {
    let mut ms = Vec::new();
    let mut v = 0.0;
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        v = std::hint::black_box(f());
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    ms.sort_by(f64::total_cmp);
    (ms[ms.len() / 2], v)
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("arguments are point counts"))
        .collect();
    let sizes = if sizes.is_empty() {
        vec![10_000, 100_000]
    } else {
        sizes
    };
    let skip = 8;
    println!(
        "{} threads; ms per diagnostic row (median); skip = {skip}",
        rayon::current_num_threads()
    );
    println!(
        "{:>9} {:>10} {:>12} {:>14} {:>18}",
        "points", "twist", "writhe", "min_distance", "O(l²) min_dist"
    );
    for l in sizes {
        let ring = TwistedRing::paper(2.5, l, 5, 0.1, glam::DVec3::splat(5.0));
        let rod = ring.build(Material::isotropic(0.3, 0.2, 54.0, 54.0));
        let reps = if l <= 20_000 { 5 } else { 1 };
        let (tw, _) = time(20, || twist(&rod));
        let (wr, _) = time(reps, || writhe(&rod.x));
        let (md, d) = time(20, || min_distance(&rod.x, skip, Some(10.0)));
        // The old loop only where it finishes in seconds.
        let brute = if l <= 20_000 {
            let (ms, e) = time(1, || min_distance_exhaustive(&rod.x, skip, Some(10.0)));
            assert_eq!(e.to_bits(), d.to_bits(), "cell list and O(l²) loop differ");
            format!("{ms:.1}")
        } else {
            "-".into()
        };
        println!("{l:>9} {tw:>10.2} {wr:>12.1} {md:>14.2} {brute:>18}");
    }
}
