//! The weakly flexible U of a rod settling broadside, predicted from the
//! model itself: the linearised steady problem with the rod's own
//! force-and-torque mobility and its discrete elasticity.
//!
//! A settling rod whose shape no longer changes moves rigidly: every point
//! at the same U, no triad turning. So the loads it applies to the fluid
//! are U times the rigid loads (f_j, n_j) of [`crate::driven::rigid_loads`],
//! and the rod's elastic loads make up the difference from its weight:
//! F_el + f_g = U f, N_el = U n. To first order in the deflection the
//! elastic loads are J q, J the Jacobian of the discrete loads (51)–(52)
//! at the straight rod, q the points' displacements and the triads' turns
//! in the plane of the U, and the loads are those of the straight rod. J
//! is −Δs⁻¹ times the Hessian of the energy (9): symmetric, with the rigid
//! translation and turn as its null space, which the balanced right-hand
//! side leaves alone. The U's depth is then linear in f/A, and its
//! coefficient in B = fL³/A is what a run at small B must approach.

use crate::driven::RigidLoads;
use crate::numeric::symmetric_eigen;
use anyhow::{Result, bail};
use glam::DMat3;
use ibrod::rod::Rod;

/// Perturbation of the Jacobian's central differences, cm and rad.
const EPS: f64 = 1e-6;

/// (F_el·z, N_el·y) at every point of `rod`, in that order.
fn plane_loads(rod: &Rod) -> Vec<f64> {
    let l = rod.loads();
    l.force
        .iter()
        .map(|f| f.z)
        .chain(l.torque.iter().map(|n| n.y))
        .collect()
}

/// The Jacobian of `plane_loads` in (z of each point, turn of each triad
/// about y), symmetrised (its asymmetry is the differences' O(ε²)).
pub fn plane_jacobian(rod: &Rod) -> Vec<Vec<f64>> {
    let l = rod.points();
    let mut j = vec![vec![0.0; 2 * l]; 2 * l];
    for c in 0..2 * l {
        let at = |e: f64| {
            let mut r = rod.clone();
            if c < l {
                r.x[c].z += e;
            } else {
                r.triad[c - l] = DMat3::from_rotation_y(e) * r.triad[c - l];
            }
            plane_loads(&r)
        };
        let (p, m) = (at(EPS), at(-EPS));
        for (row, (a, b)) in j.iter_mut().zip(p.iter().zip(&m)) {
            row[c] = (a - b) / (2.0 * EPS);
        }
    }
    // Symmetrise: (J + Jᵀ)/2.
    let t: Vec<Vec<f64>> = (0..2 * l)
        .map(|b| j.iter().map(|row| row[b]).collect())
        .collect();
    j.iter()
        .zip(&t)
        .map(|(r, c)| r.iter().zip(c).map(|(x, y)| 0.5 * (x + y)).collect())
        .collect()
}

/// The predicted U: depth (mean height of the two ends − height of the
/// middle point)/L per unit B = fL³/A, and the settling speed, for `rod`
/// (straight along x, body force density −f z with half at the ends, as
/// `rod::drive` applies it) settling along −z with the rigid loads `rigid`
/// (computed along e = −z, torque about a = x × e = y).
pub fn u_coefficient(rod: &Rod, f: f64, rigid: &RigidLoads) -> Result<(f64, f64)> {
    let l = rod.points();
    if rigid.force.len() != l {
        bail!("rigid loads for {} points, rod has {l}", rigid.force.len());
    }
    let len = (l - 1) as f64 * rod.ds;
    let bend = rod.material.a2;
    // Weight density along z, trapezoid ends.
    let fg: Vec<f64> = (0..l)
        .map(|i| if i == 0 || i + 1 == l { -0.5 * f } else { -f })
        .collect();
    // Fluid loads at speed U along −z: force −U f_j z, torque U n_j y.
    // Σ F_el = 0 exactly (the internal forces telescope), so the weight
    // fixes U.
    let u = -fg.iter().sum::<f64>() / rigid.force.iter().sum::<f64>();
    let rhs: Vec<f64> = (0..l)
        .map(|i| -u * rigid.force[i] - fg[i])
        .chain((0..l).map(|i| u * rigid.torque[i]))
        .collect();
    let j = plane_jacobian(rod);
    let (vals, vecs) = symmetric_eigen(&j);
    let top = vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut q = vec![0.0; 2 * l];
    let mut null_load = 0.0f64;
    for (k, &lam) in vals.iter().enumerate() {
        let proj: f64 = (0..2 * l).map(|i| vecs[i][k] * rhs[i]).sum();
        if lam.abs() < 1e-9 * top {
            // A rigid mode: a balanced load has no component on it.
            null_load = null_load.max(proj.abs());
            continue;
        }
        for (qi, row) in q.iter_mut().zip(&vecs) {
            *qi += proj / lam * row[k];
        }
    }
    let scale = rhs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if null_load > 1e-6 * scale * (2.0 * l as f64).sqrt() {
        bail!("the settling loads are not balanced: {null_load:.3e} on a rigid mode");
    }
    let depth = (0.5 * (q[0] + q[l - 1]) - q[l / 2]) / len;
    let b = f * len.powi(3) / bend;
    Ok((depth / b, u))
}
