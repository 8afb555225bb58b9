//! Topology and geometry diagnostics of a closed rod: twist, writhe, link,
//! minimum self-distance.
//!
//! Writhe and linking numbers use the exact Gauss integral over pairs of
//! straight segments (the solid-angle idea of Klenin & Langowski,
//! Biopolymers 54 (2000) 307), so for polygons they carry no quadrature error.
//! With the discrete twist below (geodesic parallel transport between
//! segments) Tw + Wr is an integer up to round-off, which is what lets the
//! diagnostics detect a self-crossing (a jump of ±2 in Lk).

use super::Rod;
use super::elastic::half_triad;
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Unit tangents of the segments k → k+1 of the closed polygon `x`.
fn segment_tangents(x: &[DVec3]) -> impl Iterator<Item = DVec3> + '_ {
    let l = x.len();
    (0..l).map(move |k| (x[(k + 1) % l] - x[k]).normalize())
}

/// Minimal rotation taking unit `t0` to unit `t1`, applied to `v`
/// (Rodrigues with the unnormalised axis b = t0 × t1, so there is no 0/0 when
/// t0 ≈ t1). Undefined for t1 = -t0 (a cusp), which a resolved rod never has.
fn transport(t0: DVec3, t1: DVec3, v: DVec3) -> DVec3 {
    let b = t0.cross(t1);
    let c = t0.dot(t1);
    c * v + b.cross(v) + b * (b.dot(v) / (1.0 + c))
}

/// Tw from the triads (D¹ projected normal to the centreline, parallel transported).
///
/// Per segment k+1/2 the reference vector is D¹_{k+1/2} of (42) projected
/// normal to the segment tangent; Tw is (1/2π) Σ of the signed angles (about
/// the new tangent) from the transported previous vector to the current one.
pub fn twist(rod: &Rod) -> f64 {
    let l = rod.points();
    if l < 3 {
        return 0.0;
    }
    let t: Vec<DVec3> = segment_tangents(&rod.x).collect();
    let u: Vec<DVec3> = (0..l)
        .map(|k| {
            let d1 = half_triad(&rod.triad[k], &rod.triad[(k + 1) % l]).x_axis;
            (d1 - d1.dot(t[k]) * t[k]).normalize()
        })
        .collect();
    let mut sum = 0.0;
    for k in 0..l {
        let km = if k == 0 { l - 1 } else { k - 1 };
        let v = transport(t[km], t[k], u[km]);
        sum += v.cross(u[k]).dot(t[k]).atan2(v.dot(u[k]));
    }
    sum / (2.0 * PI)
}

/// Signed solid angle of the triangle (a, b, c) seen from the origin,
/// positive when a·(b × c) > 0 (Van Oosterom & Strackee, IEEE Trans. Biomed.
/// Eng. 30 (1983) 125). An atan2 form: accurate also for nearly flat
/// triangles, where an asin/acos of a normal dot product would lose half the
/// digits.
fn triangle_solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let num = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * num.atan2(den)
}

/// Gauss integral (1/4π) ∫∫ (r1 - r2)·(dr1 × dr2)/|r1 - r2|³ over the straight
/// segments p1→p2 and p3→p4, exactly.
///
/// As in Klenin & Langowski, the integrand is the solid-angle element of the
/// parallelogram {r2 - r1} spanned by the two segments, so the integral is that
/// parallelogram's signed solid angle seen from the origin over 4π. With
/// r2 - r1 = (p3 - p1) + v (p4 - p3) - u (p2 - p1) its boundary, positively
/// oriented in (u, v), is r13 → r23 → r24 → r14; it is split into two
/// triangles whose solid angles are taken in the well-conditioned atan2 form
/// (instead of their asin sum), which keeps near-coplanar pairs at round-off.
pub fn gauss_segment_pair(p1: DVec3, p2: DVec3, p3: DVec3, p4: DVec3) -> f64 {
    let r13 = p3 - p1;
    let r14 = p4 - p1;
    let r23 = p3 - p2;
    let r24 = p4 - p2;
    (triangle_solid_angle(r13, r23, r24) + triangle_solid_angle(r13, r24, r14)) / (4.0 * PI)
}

/// Rows are summed in index order after the parallel map: rayon's own
/// `sum` reduces in a schedule-dependent order, which would break the
/// bitwise run-to-run determinism the diagnostics promise (docs/numerics.md §13).
fn ordered_sum(rows: &[f64]) -> f64 {
    rows.iter().sum()
}

/// Gauss linking number of two disjoint closed polygons (exact per segment
/// pair; an integer up to round-off).
pub fn linking_number(a: &[DVec3], b: &[DVec3]) -> f64 {
    let (la, lb) = (a.len(), b.len());
    let rows: Vec<f64> = (0..la)
        .into_par_iter()
        .map(|i| {
            let (p1, p2) = (a[i], a[(i + 1) % la]);
            (0..lb)
                .map(|j| gauss_segment_pair(p1, p2, b[j], b[(j + 1) % lb]))
                .sum::<f64>()
        })
        .collect();
    ordered_sum(&rows)
}

/// Wr of the closed polygon `x` (discrete Gauss integral).
///
/// Exact Gauss double integral of the polygon: 2 Σ_{i<j} over non-adjacent
/// segment pairs (adjacent pairs are coplanar and contribute 0). O(l²),
/// parallel over rows.
pub fn writhe(x: &[DVec3]) -> f64 {
    let l = x.len();
    if l < 4 {
        return 0.0;
    }
    let rows: Vec<f64> = (0..l)
        .into_par_iter()
        .map(|i| {
            let (p1, p2) = (x[i], x[(i + 1) % l]);
            // j from i+2 up to the segment before i-1 (cyclically), each pair once.
            let jmax = if i == 0 { l - 1 } else { l };
            (i + 2..jmax)
                .map(|j| gauss_segment_pair(p1, p2, x[j], x[(j + 1) % l]))
                .sum::<f64>()
        })
        .collect();
    2.0 * ordered_sum(&rows)
}

/// Lk = Tw + Wr. For a smooth enough rod an integer up to round-off; the
/// twisted ring (13)-(22) has Lk = p.
pub fn link(rod: &Rod) -> f64 {
    twist(rod) + writhe(&rod.x)
}

/// Minimum |X_i - X_j| over pairs whose index distance (mod l) exceeds `skip`.
/// Returns +∞ when no such pair exists.
pub fn min_distance(x: &[DVec3], skip: usize) -> f64 {
    let l = x.len();
    (0..l)
        .into_par_iter()
        .map(|i| {
            let mut m = f64::INFINITY;
            for j in i + 1..l {
                let d = (j - i).min(l - (j - i));
                if d > skip {
                    m = m.min(x[i].distance_squared(x[j]));
                }
            }
            m
        })
        .reduce(|| f64::INFINITY, f64::min)
        .sqrt()
}

/// A topology change between two states of the same rod: Lk is an integer
/// for a closed framed curve and changes only when the curve passes through
/// itself, by ±2 per crossing (docs/numerics.md §11). Returns the change in Lk,
/// rounded, when it is not zero. Rounding tolerates the small non-integer
/// part a discretised Tw + Wr carries (below 1e-6 in practice).
pub fn crossing(link_before: f64, link_after: f64) -> Option<i64> {
    if !(link_before.is_finite() && link_after.is_finite()) {
        return None;
    }
    let jump = (link_after - link_before).round() as i64;
    (jump != 0).then_some(jump)
}
