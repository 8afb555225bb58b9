//! `ibrod-validation --section microscale`: the Stokes limit and thermal
//! fluctuations (issue #25), each row against a literature value or a
//! deterministic measurement of the same model:
//!
//! 1. the Stokes limit (ρ = 0) against an inertial run at Re ≪ 1;
//! 2. the inertial fluctuating fluid's equipartition, shell by shell;
//! 3. the Brownian motion of a short stiff rod in both limits against kT
//!    times the rigid-body mobility of the same rod in the same box;
//! 4. the equipartition of the same rod's bending and twisting modes;
//! 5. the thrust of a rigid helix turned about its axis against
//!    resistive-force theory.
//!
//! The rows that take minutes are cached in `<work>/microscale/*.json` and
//! reused when the budget that made them is the same.

use crate::budget::Microscale;
use crate::driven;
use crate::open_rods::tirado_gammas;
use crate::report::{Section, Verdict, builtin, cached_one};
use anyhow::{Context, Result, bail};
use glam::{DMat3, DQuat, DVec3};
use ibrod::fluid::delta::KernelShape;
use ibrod::fluid::noise::mode_dofs;
use ibrod::fluid::{
    Advection, Backend, CpuFluid, FluidBackend, FluidParams, Grid, RodCoupling, RodVelocity,
    Thermal,
};
use ibrod::rod::Rod;
use ibrod::run::Schedule;
use ibrod::scene::{Integrator, Scene};
use ibrod::session::Session;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

// ---------------------------------------------------------------------------
// Small dense linear algebra.

pub type Mat = Vec<Vec<f64>>;

fn zeros(n: usize, m: usize) -> Mat {
    vec![vec![0.0; m]; n]
}

fn matmul(a: &[Vec<f64>], b: &[Vec<f64>]) -> Mat {
    let p = b.first().map_or(0, |r| r.len());
    let mut c = zeros(a.len(), p);
    for (ci, ai) in c.iter_mut().zip(a) {
        for (aik, bk) in ai.iter().zip(b) {
            if *aik != 0.0 {
                for (cij, bkj) in ci.iter_mut().zip(bk) {
                    *cij += aik * bkj;
                }
            }
        }
    }
    c
}

fn transpose(a: &[Vec<f64>]) -> Mat {
    let m = a.first().map_or(0, |r| r.len());
    (0..m).map(|j| a.iter().map(|r| r[j]).collect()).collect()
}

/// oᵀ A o.
fn quad(a: &[Vec<f64>], o: &[f64]) -> f64 {
    a.iter()
        .zip(o)
        .map(|(row, oi)| oi * row.iter().zip(o).map(|(x, y)| x * y).sum::<f64>())
        .sum()
}

/// oᵀ A (a row vector).
fn vec_mat(o: &[f64], a: &[Vec<f64>]) -> Vec<f64> {
    let m = a.first().map_or(0, |r| r.len());
    let mut out = vec![0.0; m];
    for (oi, row) in o.iter().zip(a) {
        if *oi != 0.0 {
            for (x, v) in out.iter_mut().zip(row) {
                *x += oi * v;
            }
        }
    }
    out
}

/// Cholesky factor L (lower) of a symmetric positive-definite matrix
/// (symmetrised first).
fn cholesky(a: &[Vec<f64>]) -> Result<Mat> {
    let n = a.len();
    let mut l = zeros(n, n);
    for i in 0..n {
        for j in 0..=i {
            let dot: f64 = l[i][..j].iter().zip(&l[j][..j]).map(|(x, y)| x * y).sum();
            let s = 0.5 * (a[i][j] + a[j][i]) - dot;
            if i == j {
                if s <= 0.0 {
                    bail!("mobility not positive definite at row {i} ({s:e})");
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Ok(l)
}

/// Solve L Lᵀ y = b.
fn cholesky_solve(l: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
    let n = l.len();
    let mut y = b.to_vec();
    for i in 0..n {
        let s: f64 = (0..i).map(|k| l[i][k] * y[k]).sum();
        y[i] = (y[i] - s) / l[i][i];
    }
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| l[k][i] * y[k]).sum();
        y[i] = (y[i] - s) / l[i][i];
    }
    y
}

/// Gauss–Jordan inverse of a small matrix (partial pivoting).
fn invert(a: &[Vec<f64>]) -> Mat {
    let n = a.len();
    let mut m: Mat = a
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let mut row = r.clone();
            row.extend((0..n).map(|j| f64::from(u8::from(i == j))));
            row
        })
        .collect();
    for col in 0..n {
        let p = (col..n)
            .max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))
            .unwrap_or(col);
        m.swap(col, p);
        let pivot = m[col].clone();
        let d = pivot[col];
        for (i, row) in m.iter_mut().enumerate() {
            if i == col {
                for v in row.iter_mut() {
                    *v /= d;
                }
            } else {
                let f = row[col] / d;
                if f != 0.0 {
                    for (v, pv) in row.iter_mut().zip(&pivot) {
                        *v -= f * pv;
                    }
                }
            }
        }
    }
    m.into_iter().map(|r| r[n..].to_vec()).collect()
}

/// The largest eigenvalue of a symmetric positive semi-definite matrix, by
/// power iteration.
fn largest_eigenvalue(a: &[Vec<f64>]) -> f64 {
    let n = a.len();
    let mut v: Vec<f64> = (0..n).map(|i| 1.0 + 0.1 * (i % 7) as f64).collect();
    let mut lam = 0.0;
    for _ in 0..500 {
        let w = vec_mat(&v, a);
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 {
            return 0.0;
        }
        let next = norm / v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v = w.into_iter().map(|x| x / norm).collect();
        if (next - lam).abs() <= 1e-10 * next {
            return next;
        }
        lam = next;
    }
    lam
}

/// The smallest eigenvalue of a symmetric positive-definite matrix, by
/// inverse iteration.
fn smallest_eigenvalue(a: &[Vec<f64>]) -> Result<f64> {
    let l = cholesky(a)?;
    let n = a.len();
    let mut v: Vec<f64> = (0..n).map(|i| 1.0 + 0.37 * (i % 5) as f64).collect();
    let mut lam = f64::NAN;
    for _ in 0..300 {
        let w = cholesky_solve(&l, &v);
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        v = w.into_iter().map(|x| x / norm).collect();
        let next = quad(a, &v);
        if (next - lam).abs() <= 1e-10 * next {
            return Ok(next);
        }
        lam = next;
    }
    Ok(lam)
}

// ---------------------------------------------------------------------------
// Mobilities of point sets in the Stokes limit.

/// The grand mobility of points `x` (point loads → point velocities) in
/// the Stokes limit (one steady solve per column, 6l solves): rows and
/// columns [F₀…F_{l−1}, T₀…T_{l−1}] → [U₀…, W₀…], three per point. A unit
/// point load is the density 1/Δs (each point spreads Δs of it). The mean
/// flow is zero (the Stokes limit holds mode 0).
pub fn grand_mobility(grid: Grid, viscosity: f64, x: &[DVec3], ds: f64, c: f64) -> Result<Mat> {
    let l = x.len();
    let mut fluid = stokes_fluid(grid, viscosity)?;
    let zero = vec![DVec3::ZERO; l];
    let mut out: Vec<RodVelocity> = Vec::new();
    let mut columns = Vec::with_capacity(6 * l);
    for col in 0..6 * l {
        let (k, a) = ((col % (3 * l)) / 3, col % 3);
        let mut load = zero.clone();
        load[k][a] = 1.0 / ds;
        let (f, t) = if col < 3 * l {
            (&load, &zero)
        } else {
            (&zero, &load)
        };
        fluid.step(&[coupling(x, f, t, ds, c)], &mut out)?;
        let v = &out[0];
        let column: Vec<f64> = v.u.iter().chain(&v.w).flat_map(|p| p.to_array()).collect();
        columns.push(column);
    }
    Ok(transpose(&columns))
}

fn stokes_fluid(grid: Grid, viscosity: f64) -> Result<CpuFluid> {
    CpuFluid::try_new(FluidParams {
        grid,
        density: 0.0,
        viscosity,
        dt: 1.0,
        advection: Advection::Off,
        thermal: None,
    })
}

fn coupling<'a>(
    x: &'a [DVec3],
    f: &'a [DVec3],
    t: &'a [DVec3],
    ds: f64,
    c: f64,
) -> RodCoupling<'a> {
    RodCoupling {
        positions: x,
        force: f,
        torque: t,
        ds,
        delta_width: c,
        kernel: KernelShape::default(),
    }
}

/// Σ: the point velocities [U; W] (6l rows) of the six unit rigid motions
/// (V_x, V_y, V_z, Ω_x, Ω_y, Ω_z) about `centre`: U_k = V + Ω × r_k,
/// W_k = Ω.
fn rigid_motions(x: &[DVec3], centre: DVec3) -> Mat {
    let l = x.len();
    let mut s = zeros(6 * l, 6);
    for (k, p) in x.iter().enumerate() {
        let r = *p - centre;
        for b in 0..3 {
            s[3 * k + b] = (0..6)
                .map(|j| {
                    if j < 3 {
                        f64::from(u8::from(j == b))
                    } else {
                        DVec3::AXES[j - 3].cross(r)[b]
                    }
                })
                .collect();
            s[3 * l + 3 * k + b] = (0..6).map(|j| f64::from(u8::from(j == b + 3))).collect();
        }
    }
    s
}

/// A rigid body made of the points: its 6 × 6 resistance R = Σᵀ M⁻¹ Σ
/// (the total force and the torque about the centre that a holder
/// applies for a unit rigid motion), its mobility N = R⁻¹, and the point
/// loads M⁻¹ Σ of each unit motion (6l × 6).
pub struct Rigid {
    pub resistance: Mat,
    pub mobility: Mat,
    pub loads: Mat,
}

/// The grand mobility of a δ rod is singular (loads that spread to no
/// force at all exist when Δs < the kernel's support), but those loads
/// carry no net force or torque, so the rigid motions lie in its range and
/// R = Σᵀ M⁺ Σ is well defined. It is taken with M + ε·max(diag M)·I,
/// ε = 1e-12 (R changes by less than 1e-9 relative between ε = 1e-8 and
/// 1e-14 on the rods here).
pub fn rigid(m: &[Vec<f64>], x: &[DVec3], centre: DVec3) -> Result<Rigid> {
    rigid_eps(m, x, centre, 1e-12)
}

/// [`rigid`] with the regularisation ε·max(diag M) given.
pub fn rigid_eps(m: &[Vec<f64>], x: &[DVec3], centre: DVec3, eps: f64) -> Result<Rigid> {
    let scale = (0..m.len()).map(|i| m[i][i]).fold(0.0, f64::max);
    let mut reg = m.to_vec();
    for (i, row) in reg.iter_mut().enumerate() {
        row[i] += eps * scale;
    }
    let l = cholesky(&reg)?;
    let s = rigid_motions(x, centre);
    let n = m.len();
    let mut loads = zeros(n, 6);
    for j in 0..6 {
        let b: Vec<f64> = s.iter().map(|r| r[j]).collect();
        for (row, y) in loads.iter_mut().zip(cholesky_solve(&l, &b)) {
            row[j] = y;
        }
    }
    let r = matmul(&transpose(&s), &loads);
    let inv = invert(&r);
    let mobility = (0..6)
        .map(|i| (0..6).map(|j| 0.5 * (inv[i][j] + inv[j][i])).collect())
        .collect();
    Ok(Rigid {
        resistance: r,
        mobility,
        loads,
    })
}

// ---------------------------------------------------------------------------
// The linearised overdamped rod.

/// The stiffness of a rod about its present state, K = −∂(point loads)/∂q
/// with q = (X_k, θ_k) (θ_k a small rotation of triad k, D ← R(θ) D as the
/// step turns it): the point loads the rod hands the fluid (density × Δs)
/// by central differences, one point and component at a time. Rows and
/// columns as in [`grand_mobility`].
pub fn rod_stiffness(rod: &Rod) -> Mat {
    let l = rod.x.len();
    let n = 6 * l;
    let eps = 1e-6 * rod.ds;
    let loads = |r: &Rod| -> Vec<f64> {
        let ld = r.loads();
        let mut v = vec![0.0; n];
        for p in 0..l {
            for b in 0..3 {
                v[3 * p + b] = ld.force[p][b] * r.ds;
                v[3 * l + 3 * p + b] = ld.torque[p][b] * r.ds;
            }
        }
        v
    };
    let mut k = zeros(n, n);
    for col in 0..n {
        let (plus, minus) = perturbed(rod, col, eps);
        let (lp, lm) = (loads(&plus), loads(&minus));
        for (row, (a, b)) in k.iter_mut().zip(lp.iter().zip(&lm)) {
            // The loads restore: K is positive semi-definite.
            row[col] = -(a - b) / (2.0 * eps);
        }
    }
    k
}

/// The rod with generalised coordinate `col` moved by ±eps.
fn perturbed(rod: &Rod, col: usize, eps: f64) -> (Rod, Rod) {
    let l = rod.x.len();
    let (p, a) = ((col % (3 * l)) / 3, col % 3);
    let mut plus = rod.clone();
    let mut minus = rod.clone();
    if col < 3 * l {
        plus.x[p][a] += eps;
        minus.x[p][a] -= eps;
    } else {
        let th = DVec3::AXES[a] * eps;
        plus.triad[p] = DMat3::from_quat(DQuat::from_scaled_axis(th)) * plus.triad[p];
        minus.triad[p] = DMat3::from_quat(DQuat::from_scaled_axis(-th)) * minus.triad[p];
    }
    (plus, minus)
}

/// The orthonormal cosine modes φ_n(j) = √((2 − δ_n0)/J) cos(πn(j + ½)/J)
/// of J half points, n = 0…J−1.
pub fn cosine_modes(j: usize) -> Mat {
    (0..j)
        .map(|n| {
            let a = if n == 0 { 1.0 } else { 2.0 };
            (0..j)
                .map(|k| {
                    (a / j as f64).sqrt() * (PI * n as f64 * (k as f64 + 0.5) / j as f64).cos()
                })
                .collect()
        })
        .collect()
}

/// The strains' mode amplitudes c_{i,n} = Σ_j φ_n(j) (Ω_i − Ω0_i)(j),
/// i = 1, 2, 3 (bend about D¹, D², twist), flattened i-major.
fn strain_modes(rod: &Rod, basis: &[Vec<f64>]) -> Vec<f64> {
    let om: Vec<DVec3> = rod
        .curvature_strains()
        .into_iter()
        .map(|k| k - rod.intrinsic)
        .collect();
    let mut out = Vec::with_capacity(3 * basis.len());
    for i in 0..3 {
        for phi in basis {
            out.push(phi.iter().zip(&om).map(|(p, o)| p * o[i]).sum());
        }
    }
    out
}

/// ∂c_{i,n}/∂q at the rod's state (rows: modes, columns: q).
fn strain_jacobian(rod: &Rod, basis: &[Vec<f64>]) -> Mat {
    let n = 6 * rod.x.len();
    let eps = 1e-6 * rod.ds;
    let rows = 3 * basis.len();
    let mut s = zeros(rows, n);
    for col in 0..n {
        let (plus, minus) = perturbed(rod, col, eps);
        let (a, b) = (strain_modes(&plus, basis), strain_modes(&minus, basis));
        for (row, (x, y)) in s.iter_mut().zip(a.iter().zip(&b)) {
            row[col] = (x - y) / (2.0 * eps);
        }
    }
    s
}

/// The linearised overdamped rod under the step's Euler–Maruyama update:
/// q_{n+1} = A q_n + ξ_n, A = I − Δt M K, ⟨ξξᵀ⟩ = 2kTΔt M (M, K at one
/// configuration; the drift kT ∂·M is left out, it is nearly zero in a
/// periodic box).
pub struct LinearRod {
    a: Mat,
    q: Mat,
    /// Σ_{j<2^p} A^j Q A^jᵀ: the covariance 2^p steps from a fixed start.
    /// Its internal part has converged to the stationary one; its rigid
    /// part grows as 2^p Q and drops out of every observable of the
    /// strains and of every difference q_{n+m} − q_n.
    c: Mat,
}

impl LinearRod {
    pub fn new(m: &[Vec<f64>], k: &[Vec<f64>], dt: f64, kt: f64) -> LinearRod {
        let n = m.len();
        let mk = matmul(m, k);
        let a: Mat = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| f64::from(u8::from(i == j)) - dt * mk[i][j])
                    .collect()
            })
            .collect();
        let q: Mat = m
            .iter()
            .map(|r| r.iter().map(|v| 2.0 * kt * dt * v).collect())
            .collect();
        let (mut ap, mut c) = (a.clone(), q.clone());
        // 2^16 steps: the slowest internal mode here relaxes by 1 − 0.015
        // a step, e^{−980} after them.
        for _ in 0..16 {
            let acat = matmul(&matmul(&ap, &c), &transpose(&ap));
            for (ci, ai) in c.iter_mut().zip(&acat) {
                for (x, y) in ci.iter_mut().zip(ai) {
                    *x += y;
                }
            }
            ap = matmul(&ap, &ap);
        }
        LinearRod { a, q, c }
    }

    /// ⟨(oᵀ(q_{n+m} − q_n))²⟩ for m = 1…`lags`, for each observable row o.
    pub fn msd(&self, obs: &[Vec<f64>], lags: usize) -> Vec<Vec<f64>> {
        obs.iter()
            .map(|o| {
                let mut out = Vec::with_capacity(lags);
                let mut oam = o.clone();
                let mut noise = 0.0;
                for _ in 0..lags {
                    // Σ_{j<m} oᵀA^j Q A^jᵀo, then oᵀA^m.
                    noise += quad(&self.q, &oam);
                    oam = vec_mat(&oam, &self.a);
                    let d: Vec<f64> = oam.iter().zip(o).map(|(a, b)| a - b).collect();
                    out.push(quad(&self.c, &d) + noise);
                }
                out
            })
            .collect()
    }

    /// The stationary ⟨(oᵀq)²⟩ of an observable of the internal modes.
    pub fn variance(&self, o: &[f64]) -> f64 {
        quad(&self.c, o)
    }

    /// The stationary ⟨(oᵀq_{n+1})(oᵀq_n)⟩ = oᵀ A C o.
    pub fn lag_one(&self, o: &[f64]) -> f64 {
        let oa = vec_mat(o, &self.a);
        let co: Vec<f64> = self
            .c
            .iter()
            .map(|r| r.iter().zip(o).map(|(x, y)| x * y).sum())
            .collect();
        oa.iter().zip(&co).map(|(x, y)| x * y).sum()
    }
}

// ---------------------------------------------------------------------------
// Estimates.

/// A value and its standard error. NaN (a lag window longer than the run's
/// blocks) is cached as null: JSON has no NaN, and a row that could not be
/// read back would be recomputed every time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Est {
    #[serde(with = "nan_as_null")]
    pub value: f64,
    #[serde(with = "nan_as_null")]
    pub err: f64,
}

mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

impl Est {
    fn ratio(self, to: f64) -> Est {
        Est {
            value: self.value / to,
            err: self.err / to,
        }
    }

    /// |self − reference| in combined standard errors.
    fn sigmas(self, reference: Est) -> f64 {
        (self.value - reference.value).abs() / self.err.hypot(reference.err)
    }
}

/// Mean and standard error of the mean of independent values.
fn mean_est(v: &[f64]) -> Est {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    Est {
        value: mean,
        err: (var / n).sqrt(),
    }
}

fn fmt_est(e: Est, digits: usize) -> String {
    format!("{:.digits$} ± {:.digits$}", e.value, e.err)
}

/// Mean of d(x_{i+m}, x_i) over the windows that start in [from, to).
fn msd_window<T>(x: &[T], m: usize, from: usize, to: usize, d: impl Fn(&T, &T) -> f64) -> f64 {
    if m == 0 {
        return 0.0;
    }
    let to = to.min(x.len().saturating_sub(m));
    if to <= from {
        return f64::NAN;
    }
    (from..to).map(|i| d(&x[i + m], &x[i])).sum::<f64>() / (to - from) as f64
}

// ---------------------------------------------------------------------------
// Row 1: the Stokes limit against a small-Re inertial run.

/// Settling speeds of the Stokes-limit and inertial runs at some steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settle {
    pub cells: usize,
    pub end: f64,
    pub density: f64,
    pub dt: f64,
    pub steps: Vec<u64>,
    pub stokes: Vec<f64>,
    pub inertial: Vec<f64>,
    /// −⟨U_z⟩ of one steady Stokes solve under the initial loads (the
    /// free points under the weight: no elastic stress yet).
    pub steady_first: f64,
    pub box_len: f64,
    pub rod_len: f64,
    pub wall_s: f64,
}

/// Mean of −U_z over rod 0's points at the last step.
fn settling_speed(s: &Session) -> f64 {
    let u = &s.sim.rods[0].last_velocity.u;
    -u.iter().map(|v| v.z).sum::<f64>() / u.len().max(1) as f64
}

fn settle(b: &Microscale, backend: &Backend) -> Result<Settle> {
    let t0 = Instant::now();
    let mut base = builtin("sediment-broadside", Some(b.settle_end), b.settle_cells)?;
    base.fluid.advection = Advection::Off;
    let total = base.steps();
    let mut steps: Vec<u64> = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000]
        .into_iter()
        .filter(|s| *s < total)
        .collect();
    steps.push(total);
    let run = |density: f64| -> Result<Vec<f64>> {
        let mut sc = base.clone();
        sc.fluid.density = density;
        let mut s = Session::detached(&sc, backend, Schedule::NEVER)?;
        let mut out = Vec::new();
        for &n in &steps {
            crate::open_rods::advance(&mut s, n, "settling")?;
            out.push(settling_speed(&s));
        }
        Ok(out)
    };
    let stokes = run(0.0)?;
    let inertial = run(b.settle_density)?;
    let setup = base.resolved().build_rods().remove(0);
    let mut loads = setup.rod.loads();
    if let Some(d) = &setup.drive {
        d.apply(&setup.rod, 0.0, &mut loads, &mut Vec::new());
    }
    let mut fluid = stokes_fluid(base.grid(), base.fluid.viscosity)?;
    let mut out = Vec::new();
    let c = setup.delta_width;
    fluid.step(
        &[coupling(
            &setup.rod.x,
            &loads.force,
            &loads.torque,
            setup.rod.ds,
            c,
        )],
        &mut out,
    )?;
    let u = &out[0].u;
    let steady_first = -u.iter().map(|v| v.z).sum::<f64>() / u.len() as f64;
    Ok(Settle {
        cells: base.domain.cells,
        end: b.settle_end,
        density: b.settle_density,
        dt: base.time.dt,
        steps,
        stokes,
        inertial,
        steady_first,
        box_len: base.domain.length,
        rod_len: base.rod[0].straight().map_or(f64::NAN, |s| s.length),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

// ---------------------------------------------------------------------------
// Row 2: the fluid's equipartition.

/// One shell of the fluid's kinetic-energy spectrum: the modes with
/// λ = λ(mx) + λ(my) + λ(mz) in [lo, hi) (λ the 7-point Laplacian's
/// symbol), their degrees of freedom, and the mean energy per degree of
/// freedom over kT/2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shell {
    pub lo: f64,
    pub hi: f64,
    /// Mean λ of the shell's degrees of freedom.
    pub lam: f64,
    pub dofs: f64,
    pub ratio: Est,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Equipartition {
    pub n: usize,
    pub density: f64,
    pub dt: f64,
    pub kt: f64,
    pub samples: usize,
    pub blocks: usize,
    pub shells: Vec<Shell>,
    pub total: Est,
    pub total_dofs: f64,
    /// Correlation of successive samples of the lowest shell's energy.
    pub lag1: f64,
    pub wall_s: f64,
}

/// A fluctuating inertial fluid with no rods (ρ > 0, Crank–Nicolson
/// viscosity, μ = 1, h = 1): kinetic energy by shells of λ, sampled every
/// step after a burn-in, errors by block averaging.
pub fn fluid_equipartition(
    n: usize,
    density: f64,
    dt: f64,
    shells: usize,
    samples: usize,
    blocks: usize,
) -> Result<Equipartition> {
    use ibrod::fluid::cpu::spectral::{Fft3, symbols};
    let t0 = Instant::now();
    let kt = 1.0;
    let grid = Grid::new(n, n as f64);
    let h = grid.h();
    let mut fluid = CpuFluid::try_new(FluidParams {
        grid,
        density,
        viscosity: 1.0,
        dt,
        advection: Advection::Off,
        thermal: Some(Thermal { kt, seed: 25 }),
    })?;
    let mut fft = Fft3::new(n);
    let (_, lam) = symbols(&grid);
    let lam_max = 12.0 / (h * h);
    let nh = n / 2 + 1;
    // Shell and weight of every stored mode of the half spectrum (index
    // mx·N² + my·N + mz): 1 in the planes mx = 0, N/2, which hold both
    // members of each conjugate pair, 2 elsewhere (the mode and its
    // unstored conjugate).
    let mut shell_of = vec![0usize; nh * n * n];
    let mut weight = vec![0.0; nh * n * n];
    let mut dofs = vec![0.0; shells];
    let mut lam_sum = vec![0.0; shells];
    for mx in 0..nh {
        let pair = if mx == 0 || 2 * mx == n { 1.0 } else { 2.0 };
        for my in 0..n {
            for mz in 0..n {
                let i = mx * n * n + my * n + mz;
                let l = lam[mx] + lam[my] + lam[mz];
                let s = ((l / lam_max * shells as f64) as usize).min(shells - 1);
                shell_of[i] = s;
                weight[i] = pair;
                let d = pair * mode_dofs(n, [mx, my, mz]);
                dofs[s] += d;
                lam_sum[s] += d * l;
            }
        }
    }
    let total_dofs: f64 = dofs.iter().sum();
    let burn = 200;
    let mut series: Vec<Vec<f64>> = vec![Vec::with_capacity(samples); shells];
    let mut out = Vec::new();
    let mut real = vec![0.0; grid.len()];
    let mut spec = vec![Default::default(); fft.spectrum_len()];
    let scale = 0.5 * density * h.powi(3) / (n as f64).powi(3);
    for step in 0..burn + samples {
        fluid.set_noise_step(Some(step as u64));
        fluid.step(&[], &mut out)?;
        if step < burn {
            continue;
        }
        let mut by = vec![0.0; shells];
        for c in 0..3 {
            real.copy_from_slice(&fluid.velocity().c[c]);
            fft.forward(&mut real, &mut spec);
            for (i, z) in spec.iter().enumerate() {
                by[shell_of[i]] += weight[i] * scale * z.norm_sqr();
            }
        }
        for (s, e) in series.iter_mut().zip(by) {
            s.push(e);
        }
    }
    let est_of = |v: &[f64], d: f64| -> Est {
        let len = v.len() / blocks;
        let means: Vec<f64> = (0..blocks)
            .map(|b| v[b * len..(b + 1) * len].iter().sum::<f64>() / len as f64 / (0.5 * kt * d))
            .collect();
        mean_est(&means)
    };
    let rows = (0..shells)
        .filter(|&s| dofs[s] > 0.0)
        .map(|s| Shell {
            lo: lam_max * s as f64 / shells as f64,
            hi: lam_max * (s + 1) as f64 / shells as f64,
            lam: lam_sum[s] / dofs[s],
            dofs: dofs[s],
            ratio: est_of(&series[s], dofs[s]),
        })
        .collect();
    let total: Vec<f64> = (0..samples)
        .map(|i| series.iter().map(|v| v[i]).sum())
        .collect();
    let slow = &series[0];
    let mean = slow.iter().sum::<f64>() / slow.len() as f64;
    let var: f64 = slow.iter().map(|v| (v - mean).powi(2)).sum();
    let cov: f64 = slow.windows(2).map(|w| (w[0] - mean) * (w[1] - mean)).sum();
    Ok(Equipartition {
        n,
        density,
        dt,
        kt,
        samples,
        blocks,
        shells: rows,
        total: est_of(&total, total_dofs),
        total_dofs,
        lag1: cov / var,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

// ---------------------------------------------------------------------------
// Rows 3 and 4: a Brownian rod.

/// The Brownian rod's scene: a straight rod of `points` points and
/// contour length `length` along x at the box's centre (c = h = 1, μ = 1),
/// in a box of `cells` nodes a side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RodBath {
    pub cells: usize,
    pub points: usize,
    pub length: f64,
    pub density: f64,
    pub dt: f64,
    pub kt: f64,
    pub seed: u64,
    pub bend: f64,
    pub twist: f64,
    pub shear: f64,
    pub stretch: f64,
}

impl RodBath {
    pub fn scene(&self, steps: u64) -> Result<Scene> {
        self.scene_with(steps, Integrator::default())
    }

    /// The scene under `integrator` (the `[thermal]` key; only a
    /// non-default one is written, so the default scene is unchanged).
    pub fn scene_with(&self, steps: u64, integrator: Integrator) -> Result<Scene> {
        let integrator = if integrator.is_default() {
            String::new()
        } else {
            format!("integrator = \"{}\"\n", integrator.name())
        };
        let text = format!(
            r#"name = "brownian rod"
[domain]
length = {:?}
cells = {}
[fluid]
density = {:?}
viscosity = 1.0
advection = "off"
[time]
dt = {:?}
end = {:?}
[thermal]
kT = {:?}
seed = {}
{integrator}[[rod]]
shape = "straight"
points = {}
length = {:?}
direction = [1.0, 0.0, 0.0]
bend_modulus = {:?}
twist_modulus = {:?}
shear_modulus = {:?}
stretch_modulus = {:?}
"#,
            self.cells as f64,
            self.cells,
            self.density,
            self.dt,
            steps.max(1) as f64 * self.dt,
            self.kt,
            self.seed,
            self.points,
            self.length,
            self.bend,
            self.twist,
            self.shear,
            self.stretch
        );
        Scene::from_toml(&text, "brownian-rod.toml").context("the Brownian rod's scene")
    }

    pub fn ds(&self) -> f64 {
        self.length / (self.points - 1) as f64
    }

    fn rod(&self) -> Result<Rod> {
        Ok(self.scene(1)?.resolved().build_rods().remove(0).rod)
    }

    fn grid(&self) -> Grid {
        Grid::new(self.cells, self.cells as f64)
    }
}

/// The body frame of a straight rod: columns b1, b2, e, with e the unit
/// end-to-end vector and b1 the middle point's D¹ made normal to e.
pub fn body_frame(rod: &Rod) -> DMat3 {
    let l = rod.x.len();
    let e = (rod.x[l - 1] - rod.x[0]).normalize();
    let d1 = rod.triad[l / 2].x_axis;
    let b1 = (d1 - d1.dot(e) * e)
        .try_normalize()
        .unwrap_or_else(|| e.any_orthonormal_vector());
    DMat3::from_cols(b1, e.cross(b1), e)
}

/// What a Brownian run recorded at every step n = 0…steps.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    pub dt: f64,
    /// The points' centre.
    pub centre: Vec<DVec3>,
    /// Σ of the centre's steps in the body frame at each step's start
    /// (b1, b2, e components).
    pub body: Vec<DVec3>,
    /// The unit end-to-end vector.
    pub axis: Vec<DVec3>,
    /// Σ Δt ⟨W⟩·e: the spin angle (⟨W⟩ the points' mean).
    pub spin: Vec<f64>,
    /// The strains' mode amplitudes ([`strain_modes`]).
    pub modes: Vec<Vec<f64>>,
    pub wall_s: f64,
}

/// Run `bath` for `steps` steps on `backend` under `integrator`,
/// recording every step.
pub fn brownian(
    bath: &RodBath,
    steps: u64,
    integrator: Integrator,
    backend: &Backend,
) -> Result<Trajectory> {
    let t0 = Instant::now();
    let scene = bath.scene_with(steps, integrator)?;
    let mut s = Session::detached(&scene, backend, Schedule::NEVER)?;
    let basis = cosine_modes(bath.points - 1);
    let cap = steps as usize + 1;
    let mut t = Trajectory {
        dt: bath.dt,
        centre: Vec::with_capacity(cap),
        body: Vec::with_capacity(cap),
        axis: Vec::with_capacity(cap),
        spin: Vec::with_capacity(cap),
        modes: Vec::with_capacity(cap),
        wall_s: 0.0,
    };
    let centre = |r: &Rod| r.x.iter().copied().sum::<DVec3>() / r.x.len() as f64;
    let axis = |r: &Rod| (r.x[r.x.len() - 1] - r.x[0]).normalize();
    {
        let r = &s.sim.rods[0].rod;
        t.centre.push(centre(r));
        t.body.push(DVec3::ZERO);
        t.axis.push(axis(r));
        t.spin.push(0.0);
        t.modes.push(strain_modes(r, &basis));
    }
    for n in 1..=steps {
        let frame = body_frame(&s.sim.rods[0].rod);
        let e = frame.z_axis;
        crate::open_rods::advance(&mut s, n, "the Brownian rod")?;
        let sim_rod = &s.sim.rods[0];
        let r = &sim_rod.rod;
        let w = &sim_rod.last_velocity.w;
        let mean_w = w.iter().copied().sum::<DVec3>() / w.len() as f64;
        let c = centre(r);
        let step = frame.transpose() * (c - t.centre[t.centre.len() - 1]);
        t.body.push(t.body[t.body.len() - 1] + step);
        t.centre.push(c);
        t.axis.push(axis(r));
        t.spin
            .push(t.spin[t.spin.len() - 1] + bath.dt * mean_w.dot(e));
        t.modes.push(strain_modes(r, &basis));
    }
    t.wall_s = t0.elapsed().as_secs_f64();
    Ok(t)
}

/// The five diffusion coefficients of the rod: D_t (trace/3), D∥, D⊥,
/// D_r⊥ (of the axis), D_spin.
pub const DIFFUSION: [&str; 5] = ["D_t (trace/3)", "D∥", "D⊥", "D_r⊥", "D_spin"];

/// The five coefficients from the growth of the mean square displacements
/// between lags m1 < m2 (steps), block by block (`blocks` contiguous
/// blocks; the error is their scatter): |Δx|²/6 of the centre, (ΔQ_e)²/2
/// and (ΔQ_b1² + ΔQ_b2²)/4 of the body-frame sums, −½ ln(1 − ⟨|Δe|²⟩/2) of
/// the axis (⟨|e(t) − e(0)|²⟩ = 2(1 − e^{−2D_r t}) for a rigid rod), Δφ²/2
/// of the spin angle.
pub fn diffusion(t: &Trajectory, m1: usize, m2: usize, blocks: usize) -> [Est; 5] {
    let n = t.centre.len();
    let len = n / blocks;
    let tau = (m2 - m1) as f64 * t.dt;
    let mut v: [Vec<f64>; 5] = Default::default();
    let sq = |a: &DVec3, b: &DVec3| (*a - *b).length_squared();
    for b in 0..blocks {
        let (from, to) = (b * len, (b + 1) * len);
        let grow = |f: &dyn Fn(usize) -> f64| f(m2) - f(m1);
        v[0].push(grow(&|m| msd_window(&t.centre, m, from, to, sq)) / (6.0 * tau));
        let par = |a: &DVec3, b: &DVec3| (a.z - b.z).powi(2);
        let perp = |a: &DVec3, b: &DVec3| (a.x - b.x).powi(2) + (a.y - b.y).powi(2);
        v[1].push(grow(&|m| msd_window(&t.body, m, from, to, par)) / (2.0 * tau));
        v[2].push(grow(&|m| msd_window(&t.body, m, from, to, perp)) / (4.0 * tau));
        let f = |m: usize| -0.5 * (1.0 - 0.5 * msd_window(&t.axis, m, from, to, sq)).ln();
        v[3].push((f(m2) - f(m1)) / tau);
        let p = |a: &f64, b: &f64| (a - b).powi(2);
        v[4].push(grow(&|m| msd_window(&t.spin, m, from, to, p)) / (2.0 * tau));
    }
    v.map(|x| mean_est(&x))
}

/// Each mode's energy over kT/2, after `skip` steps, by blocks: bend (Ω1
/// and Ω2 together) and twist (Ω3), n = 0…J−1; the plain average of
/// ½Δs a c² and the midpoint one, ½Δs a ½(c_n² + c_n c_{n+1}), which has
/// no time-step bias for the linearised rod (see [`RodReference`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModeEnergies {
    pub bend: Vec<Est>,
    pub twist: Vec<Est>,
    pub bend_mid: Vec<Est>,
    pub twist_mid: Vec<Est>,
}

impl ModeEnergies {
    /// The midpoint estimates' range over the modes, "lo–hi".
    fn span(v: &[Est]) -> String {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), e| {
                (a.min(e.value), b.max(e.value))
            });
        format!("{lo:.3}–{hi:.3}")
    }

    fn range_bend(&self) -> String {
        Self::span(&self.bend_mid)
    }

    fn range_twist(&self) -> String {
        Self::span(&self.twist_mid)
    }
}

fn mode_energies(t: &Trajectory, bath: &RodBath, skip: usize, blocks: usize) -> ModeEnergies {
    let j = bath.points - 1;
    let ds = bath.ds();
    let data = &t.modes[skip.min(t.modes.len())..];
    let len = (data.len() - 1) / blocks;
    let half_kt = 0.5 * bath.kt;
    let per_block = |f: &dyn Fn(&[f64], &[f64]) -> f64| -> Est {
        let v: Vec<f64> = (0..blocks)
            .map(|b| {
                (b * len..(b + 1) * len)
                    .map(|i| f(&data[i], &data[i + 1]))
                    .sum::<f64>()
                    / len as f64
            })
            .collect();
        mean_est(&v)
    };
    let mut e = ModeEnergies::default();
    for n in 0..j {
        let (b1, b2, tw) = (n, j + n, 2 * j + n);
        let kb = 0.25 * ds * bath.bend / half_kt;
        let kw = 0.5 * ds * bath.twist / half_kt;
        e.bend
            .push(per_block(&|m, _| kb * (m[b1].powi(2) + m[b2].powi(2))));
        e.twist.push(per_block(&|m, _| kw * m[tw].powi(2)));
        e.bend_mid.push(per_block(&|m, p| {
            0.5 * kb * (m[b1].powi(2) + m[b1] * p[b1] + m[b2].powi(2) + m[b2] * p[b2])
        }));
        e.twist_mid.push(per_block(&|m, p| {
            0.5 * kw * (m[tw].powi(2) + m[tw] * p[tw])
        }));
    }
    e
}

/// A rotation taking x to `e` and turning about e by `psi`.
fn orientation(e: DVec3, psi: f64) -> DQuat {
    DQuat::from_axis_angle(e, psi) * DQuat::from_rotation_arc(DVec3::X, e)
}

/// A deterministic sequence in [0, 1) (SplitMix64).
struct Uniform(u64);

impl Uniform {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The rod of `bath` turned to a uniformly random orientation and moved by
/// a uniformly random offset within one cell: configuration `k` of a
/// fixed sequence.
fn configuration(rod: &Rod, centre: DVec3, u: &mut Uniform) -> Rod {
    let z = 2.0 * u.next() - 1.0;
    let phi = 2.0 * PI * u.next();
    let e = DVec3::new(
        (1.0 - z * z).sqrt() * phi.cos(),
        (1.0 - z * z).sqrt() * phi.sin(),
        z,
    );
    let q = orientation(e, 2.0 * PI * u.next());
    let shift = DVec3::new(u.next(), u.next(), u.next());
    let rot = DMat3::from_quat(q);
    let mut r = rod.clone();
    for (x, d) in r.x.iter_mut().zip(r.triad.iter_mut()) {
        *x = centre + shift + rot * (*x - centre);
        *d = rot * *d;
    }
    r
}

/// kT times the rigid rod's mobility (the five coefficients), averaged over
/// uniformly random orientations and offsets within a cell (the
/// configurations a long run visits): mean ± standard error of the mean,
/// and the configurations' standard deviation; and the linearised
/// flexible rod's coefficients over each lag window, and its mode
/// energies under the step's Euler–Maruyama update (over the first
/// `model_configs` configurations).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RodReference {
    pub bath: RodBath,
    pub configs: usize,
    pub rigid: [Est; 5],
    pub spread: [f64; 5],
    pub model_configs: usize,
    pub windows: Vec<(usize, usize)>,
    /// [window][coefficient]
    pub model: Vec<[f64; 5]>,
    /// kT N averaged over the model's configurations: its long-lag limit.
    pub model_limit: [f64; 5],
    /// Euler–Maruyama's ⟨E⟩/(kT/2) of each bend and twist mode.
    pub model_bend: Vec<f64>,
    pub model_twist: Vec<f64>,
    /// The largest |E_mid/(kT/2) − 1| of the midpoint estimator in the
    /// linear model (0 up to round-off: it is exact there).
    pub worst_mid: f64,
    /// Slowest and fastest internal relaxation rate × Δt of the linear
    /// model at the first configuration.
    pub rates: (f64, f64),
    pub wall_s: f64,
}

fn rod_reference(
    bath: &RodBath,
    configs: usize,
    model_configs: usize,
    windows: &[(usize, usize)],
) -> Result<RodReference> {
    let t0 = Instant::now();
    let rod0 = bath.rod()?;
    let l = rod0.x.len();
    let n = 6 * l;
    let centre = rod0.x.iter().copied().sum::<DVec3>() / l as f64;
    let grid = bath.grid();
    let basis = cosine_modes(l - 1);
    let j = l - 1;
    let mut u = Uniform(0x5EED_2025);
    let mut vals: [Vec<f64>; 5] = Default::default();
    let lags = windows.iter().map(|w| w.1).max().unwrap_or(1);
    let mut model = vec![[0.0; 5]; windows.len()];
    let mut model_bend = vec![0.0; j];
    let mut model_twist = vec![0.0; j];
    let mut rates = (f64::NAN, f64::NAN);
    let mut worst_mid: f64 = 0.0;
    for k in 0..configs {
        let rod = configuration(&rod0, centre, &mut u);
        let c = rod.x.iter().copied().sum::<DVec3>() / l as f64;
        let m = grand_mobility(grid, 1.0, &rod.x, rod.ds, 1.0)?;
        let rg = rigid(&m, &rod.x, c)?;
        let frame = body_frame(&rod);
        let e = frame.z_axis;
        let nb = &rg.mobility;
        let at = |a: DVec3, b: DVec3, off: usize| -> f64 {
            (0..3)
                .map(|i| {
                    (0..3)
                        .map(|jj| a[i] * nb[off + i][off + jj] * b[jj])
                        .sum::<f64>()
                })
                .sum()
        };
        let tr_v = nb[0][0] + nb[1][1] + nb[2][2];
        let tr_w = nb[3][3] + nb[4][4] + nb[5][5];
        let par = at(e, e, 0);
        let spin = at(e, e, 3);
        let coef = [
            tr_v / 3.0,
            par,
            0.5 * (tr_v - par),
            0.5 * (tr_w - spin),
            spin,
        ];
        for (v, x) in vals.iter_mut().zip(coef) {
            v.push(bath.kt * x);
        }
        if k >= model_configs {
            continue;
        }
        let stiff = rod_stiffness(&rod);
        let lin = LinearRod::new(&m, &stiff, bath.dt, bath.kt);
        if k == 0 {
            rates = internal_rates(&m, &stiff, &rod.x, bath.dt)?;
        }
        // Observables, linear in q: the centre (x, y, z; e; b1, b2), the
        // axis' components along b1, b2, the spin (mean θ·e).
        let len0 = (rod.x[l - 1] - rod.x[0]).length();
        let centre_along = |d: DVec3| -> Vec<f64> {
            let mut o = vec![0.0; n];
            for p in 0..l {
                for a in 0..3 {
                    o[3 * p + a] = d[a] / l as f64;
                }
            }
            o
        };
        let axis_along = |d: DVec3| -> Vec<f64> {
            let mut o = vec![0.0; n];
            for a in 0..3 {
                o[3 * (l - 1) + a] = d[a] / len0;
                o[a] = -d[a] / len0;
            }
            o
        };
        let mut spin_o = vec![0.0; n];
        for p in 0..l {
            for a in 0..3 {
                spin_o[3 * l + 3 * p + a] = e[a] / l as f64;
            }
        }
        let obs = vec![
            centre_along(DVec3::X),
            centre_along(DVec3::Y),
            centre_along(DVec3::Z),
            centre_along(e),
            centre_along(frame.x_axis),
            centre_along(frame.y_axis),
            axis_along(frame.x_axis),
            axis_along(frame.y_axis),
            spin_o,
        ];
        let msd = lin.msd(&obs, lags);
        for (w, row) in windows.iter().zip(model.iter_mut()) {
            let g = |i: usize| -> f64 {
                let a = if w.0 == 0 { 0.0 } else { msd[i][w.0 - 1] };
                msd[i][w.1 - 1] - a
            };
            let tau = (w.1 - w.0) as f64 * bath.dt;
            let d = [
                (g(0) + g(1) + g(2)) / (6.0 * tau),
                g(3) / (2.0 * tau),
                (g(4) + g(5)) / (4.0 * tau),
                (g(6) + g(7)) / (4.0 * tau),
                g(8) / (2.0 * tau),
            ];
            for (x, y) in row.iter_mut().zip(d) {
                *x += y / model_configs as f64;
            }
        }
        let s = strain_jacobian(&rod, &basis);
        let half = 0.5 * bath.kt;
        for nn in 0..j {
            let bend =
                0.25 * rod.ds * bath.bend * (lin.variance(&s[nn]) + lin.variance(&s[j + nn]));
            let twist = 0.5 * rod.ds * bath.twist * lin.variance(&s[2 * j + nn]);
            model_bend[nn] += bend / half / model_configs as f64;
            model_twist[nn] += twist / half / model_configs as f64;
            let mid = |o: &[f64]| 0.5 * (lin.variance(o) + lin.lag_one(o));
            let bend = 0.25 * rod.ds * bath.bend * (mid(&s[nn]) + mid(&s[j + nn]));
            let twist = 0.5 * rod.ds * bath.twist * mid(&s[2 * j + nn]);
            worst_mid = worst_mid
                .max((bend / half - 1.0).abs())
                .max((twist / half - 1.0).abs());
        }
    }
    let rigid: [Est; 5] = std::array::from_fn(|i| mean_est(&vals[i]));
    let spread: [f64; 5] = std::array::from_fn(|i| rigid[i].err * (configs as f64).sqrt());
    let mc = model_configs.min(configs).max(1);
    let model_limit: [f64; 5] =
        std::array::from_fn(|i| vals[i][..mc].iter().sum::<f64>() / mc as f64);
    Ok(RodReference {
        bath: *bath,
        configs,
        rigid,
        spread,
        model_configs,
        windows: windows.to_vec(),
        model,
        model_limit,
        model_bend,
        model_twist,
        worst_mid,
        rates,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The slowest and fastest internal relaxation rates × Δt of a rod at
/// points `x`: the nonzero eigenvalues of M K, those of the symmetric
/// A = Lᵀ K L with M = L Lᵀ. The fastest by power iteration; the slowest by
/// inverse iteration on A + λ_max Y Yᵀ, Y an orthonormal basis of A's null
/// space L⁻¹Σ (the rigid motions, K Σ = 0), which lifts those six out of
/// the way.
fn internal_rates(m: &[Vec<f64>], k: &[Vec<f64>], x: &[DVec3], dt: f64) -> Result<(f64, f64)> {
    let n = m.len();
    let scale = (0..n).map(|i| m[i][i]).fold(0.0, f64::max);
    let mut reg = m.to_vec();
    for (i, row) in reg.iter_mut().enumerate() {
        row[i] += 1e-12 * scale;
    }
    let l = cholesky(&reg)?;
    let a = matmul(&transpose(&l), &matmul(k, &l));
    let top = largest_eigenvalue(&a);
    // Y = L⁻¹ Σ, orthonormalised.
    let centre = x.iter().copied().sum::<DVec3>() / x.len() as f64;
    let sigma = rigid_motions(x, centre);
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for j in 0..6 {
        let mut y: Vec<f64> = sigma.iter().map(|r| r[j]).collect();
        for i in 0..n {
            let s: f64 = (0..i).map(|p| l[i][p] * y[p]).sum();
            y[i] = (y[i] - s) / l[i][i];
        }
        for b in &basis {
            let d: f64 = y.iter().zip(b).map(|(p, q)| p * q).sum();
            for (p, q) in y.iter_mut().zip(b) {
                *p -= d * q;
            }
        }
        let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > 0.0 {
            basis.push(y.into_iter().map(|v| v / norm).collect());
        }
    }
    let mut lifted = a.clone();
    for (i, row) in lifted.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v += top * basis.iter().map(|b| b[i] * b[j]).sum::<f64>();
        }
    }
    let lc = cholesky(&lifted)?;
    let mut v: Vec<f64> = (0..n).map(|i| 1.0 + 0.37 * (i % 5) as f64).collect();
    let mut slow = f64::NAN;
    for _ in 0..200 {
        let w = cholesky_solve(&lc, &v);
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        v = w.into_iter().map(|x| x / norm).collect();
        let next = quad(&a, &v);
        if (next - slow).abs() <= 1e-10 * next {
            slow = next;
            break;
        }
        slow = next;
    }
    Ok((slow * dt, top * dt))
}

/// One Brownian run's measurements.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BrownianRow {
    pub bath: RodBath,
    /// Rows cached before the integrator could be chosen ran the default.
    #[serde(default)]
    pub integrator: Integrator,
    pub steps: u64,
    pub blocks: usize,
    pub windows: Vec<(usize, usize)>,
    /// [window][coefficient]
    pub d: Vec<[Est; 5]>,
    pub energies: ModeEnergies,
    /// The root-mean-square bend and twist angle per segment,
    /// √⟨(Ω_1 Δs)²⟩ (= that of Ω_2) and √⟨(Ω_3 Δs)²⟩, rad.
    pub rms_angle: (f64, f64),
    pub wall_s: f64,
}

fn brownian_row(
    bath: &RodBath,
    steps: u64,
    integrator: Integrator,
    windows: &[(usize, usize)],
    blocks: usize,
    backend: &Backend,
) -> Result<BrownianRow> {
    let t = brownian(bath, steps, integrator, backend)?;
    let d = windows
        .iter()
        .map(|w| diffusion(&t, w.0, w.1, blocks))
        .collect();
    let skip = (steps as usize / 50).max(1);
    let energies = mode_energies(&t, bath, skip, blocks);
    let j = bath.points - 1;
    let basis_sum = |range: std::ops::Range<usize>| -> f64 {
        // Σ_n c_n² = Σ_j Ω(j)² (orthonormal modes): the mean squared strain.
        let data = &t.modes[skip..];
        data.iter()
            .map(|m| m[range.clone()].iter().map(|c| c * c).sum::<f64>())
            .sum::<f64>()
            / (data.len() * j) as f64
    };
    let ds = bath.ds();
    let bend_rms = (0.5 * basis_sum(0..2 * j)).sqrt() * ds;
    let twist_rms = basis_sum(2 * j..3 * j).sqrt() * ds;
    Ok(BrownianRow {
        bath: *bath,
        integrator,
        steps,
        blocks,
        windows: windows.to_vec(),
        d,
        energies,
        rms_angle: (bend_rms, twist_rms),
        wall_s: t.wall_s,
    })
}

// ---------------------------------------------------------------------------
// Row 5: a rigid helix turned about its axis.

/// The helix of row 5: radius R, pitch λ, turns, c = h = 1, Δs ≈ c,
/// axis z at the box's centre.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HelixShape {
    pub radius: f64,
    pub pitch: f64,
    pub turns: f64,
    pub points: usize,
}

impl HelixShape {
    fn scene(&self, cells: usize) -> Result<Scene> {
        let text = format!(
            r#"name = "rigid helix"
[domain]
length = {:?}
cells = {cells}
[fluid]
density = 0.0
viscosity = 1.0
[time]
dt = 1.0
end = 1.0
[[rod]]
name = "helix"
shape = "helix"
radius = {:?}
pitch = {:?}
turns = {:?}
points = {}
axis = [0.0, 0.0, 1.0]
bend_modulus = 1.0
twist_modulus = 1.0
shear_modulus = 1.0
stretch_modulus = 1.0
"#,
            cells as f64, self.radius, self.pitch, self.turns, self.points
        );
        Scene::from_toml(&text, "rigid-helix.toml").context("the helix scene")
    }

    fn rod(&self, cells: usize) -> Result<Rod> {
        Ok(self.scene(cells)?.resolved().build_rods().remove(0).rod)
    }
}

/// A point of the helix axis: X₀ + R D¹₀ (D¹ is the inward normal).
fn helix_axis_point(rod: &Rod, radius: f64) -> DVec3 {
    rod.x[0] + radius * rod.triad[0].x_axis
}

/// The rigid helix in one box: the holder's axial force per unit rotation
/// rate (B), its axial drag (A) and axial torque per rate (D), about a
/// point of the axis, and the volume flux per unit rate through the disc
/// of radius R and 2R and the whole cross-section at the helix's middle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HelixBox {
    pub cells: usize,
    pub a: f64,
    pub b: f64,
    pub d: f64,
    /// The whole 6 × 6 resistance about the axis point.
    pub resistance: Mat,
    pub flux: [f64; 3],
    /// The largest eigenvalue of the points' translational and rotational
    /// mobility blocks (for the clamp run's stiffness).
    pub lambda_max: (f64, f64),
    /// When asked for: the grand mobility's smallest and largest
    /// eigenvalue, and B with the regularisation ε = 1e-4 (the load
    /// patterns the fluid moves less than 1e-4 of the most left out).
    pub conditioning: Option<(f64, f64, f64)>,
}

/// The rigid helix rod in one box: `axis` a point of its axis (along z),
/// `c` its δ width, on `grid`, turned by `phase` about the axis.
fn rod_box(
    rod: &Rod,
    axis: DVec3,
    radius: f64,
    c: f64,
    grid: Grid,
    phase: f64,
    conditioning: bool,
) -> Result<HelixBox> {
    let mut rod = rod.clone();
    let q = DQuat::from_rotation_z(phase);
    for (x, d) in rod.x.iter_mut().zip(rod.triad.iter_mut()) {
        *x = axis + q * (*x - axis);
        *d = DMat3::from_quat(q) * *d;
    }
    let l = rod.x.len();
    let cells = grid.n;
    let hh = grid.h();
    let m = grand_mobility(grid, 1.0, &rod.x, rod.ds, c)?;
    let rg = rigid(&m, &rod.x, axis)?;
    let r = &rg.resistance;
    // The flow of the unit rotation Ω_z (the holder's loads of column 5).
    let mut f = vec![DVec3::ZERO; l];
    let mut t = vec![DVec3::ZERO; l];
    for k in 0..l {
        for a in 0..3 {
            f[k][a] = rg.loads[3 * k + a][5] / rod.ds;
            t[k][a] = rg.loads[3 * l + 3 * k + a][5] / rod.ds;
        }
    }
    let mut fluid = stokes_fluid(grid, 1.0)?;
    let mut out = Vec::new();
    fluid.step(&[coupling(&rod.x, &f, &t, rod.ds, c)], &mut out)?;
    let w = &fluid.velocity().c[2];
    let centre = rod.x.iter().copied().sum::<DVec3>() / l as f64;
    let kz = ((centre.z / hh).round() as usize) % cells;
    let mut flux = [0.0; 3];
    for j in 0..cells {
        for i in 0..cells {
            let rr = (i as f64 * hh - axis.x).hypot(j as f64 * hh - axis.y);
            let v = w[grid.index(i, j, kz)] * hh * hh;
            if rr < radius {
                flux[0] += v;
            }
            if rr < 2.0 * radius {
                flux[1] += v;
            }
            flux[2] += v;
        }
    }
    let block = |off: usize| -> Mat {
        (0..3 * l)
            .map(|i| (0..3 * l).map(|j| m[off + i][off + j]).collect())
            .collect()
    };
    Ok(HelixBox {
        cells,
        a: r[2][2],
        b: r[2][5],
        d: r[5][5],
        resistance: r.clone(),
        flux,
        lambda_max: (
            largest_eigenvalue(&block(0)),
            largest_eigenvalue(&block(3 * l)),
        ),
        conditioning: if conditioning {
            Some((
                smallest_eigenvalue(&m)?,
                largest_eigenvalue(&m),
                rigid_eps(&m, &rod.x, axis, 1e-4)?.resistance[2][5],
            ))
        } else {
            None
        },
    })
}

/// A helix held at every point (position and triad) by a stiff spring to
/// targets that turn rigidly about its axis: the clamps' summed axial force
/// and torque about the axis, / ω.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClampRun {
    pub steps: u64,
    pub dt: f64,
    pub stiffness: (f64, f64),
    /// Mean axial force / ω over the last 5% of the steps, and its range
    /// over the second half.
    pub force: f64,
    pub force_range: (f64, f64),
    /// Torque about the axis / ω over the last 5%.
    pub torque: f64,
    pub wall_s: f64,
}

/// [`ClampRun`] of `scene`'s helix rod `rod` (its clamps replaced by one at
/// every point, its motor by targets moved through the session before each
/// step), at rate `spin`, for `steps` steps of the scene's Δt.
fn held_run(
    scene: &Scene,
    rod: &Rod,
    axis: DVec3,
    spin: f64,
    c: f64,
    steps: u64,
) -> Result<ClampRun> {
    let t0 = Instant::now();
    let dt = scene.time.dt;
    let l = rod.x.len();
    let m = grand_mobility(scene.grid(), scene.fluid.viscosity, &rod.x, rod.ds, c)?;
    let block = |off: usize| -> Mat {
        (0..3 * l)
            .map(|i| (0..3 * l).map(|j| m[off + i][off + j]).collect())
            .collect()
    };
    // Three quarters of the explicit limit 2/(Δt λ_max) of the points'
    // collective modes, within the scene's own limits for one point
    // (6πμc/Δt and 8πμc³/Δt).
    let mu = scene.fluid.viscosity;
    let k = (1.5 / (dt * largest_eigenvalue(&block(0)))).min(0.9 * 6.0 * PI * mu * c / dt);
    let kr =
        (1.5 / (dt * largest_eigenvalue(&block(3 * l)))).min(0.9 * 8.0 * PI * mu * c.powi(3) / dt);
    let mut held = scene.clone();
    held.time.end = steps.max(1) as f64 * dt;
    held.rod[0].clamp = (0..l)
        .map(|j| ibrod::scene::ClampSpec {
            at: ibrod::scene::ClampAt::Index(j),
            stiffness: k,
            rotational_stiffness: kr,
            spin: 0.0,
            spin_axis: None,
            spin_center: None,
        })
        .collect();
    let mut s = Session::detached(&held, &Backend::cpu(), Schedule::NEVER)?;
    let (x0, d0) = (rod.x.clone(), rod.triad.clone());
    let mut forces = Vec::new();
    let mut torques = Vec::new();
    for n in 0..steps {
        let q = DQuat::from_rotation_z(spin * n as f64 * dt);
        let rot = DMat3::from_quat(q);
        if let Some(d) = s.sim.rods[0].drive.as_mut() {
            for (j, cl) in d.clamps.iter_mut().enumerate() {
                cl.target_x = axis + q * (x0[j] - axis);
                cl.target_triad = rot * d0[j];
            }
        }
        crate::open_rods::advance(&mut s, n + 1, "the held helix")?;
        if 2 * n >= steps {
            let r = &s.sim.rods[0];
            let f: DVec3 = r.clamp_loads.iter().map(|cl| cl.force).sum();
            let tq: f64 = r
                .clamp_loads
                .iter()
                .zip(&r.rod.x)
                .map(|(cl, x)| ((*x - axis).cross(cl.force) + cl.torque).z)
                .sum();
            forces.push(f.z / spin);
            torques.push(tq / spin);
        }
    }
    let tail = (forces.len() / 20).max(1);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    Ok(ClampRun {
        steps,
        dt,
        stiffness: (k, kr),
        force: mean(&forces[forces.len() - tail..]),
        force_range: forces
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            }),
        torque: mean(&torques[torques.len() - tail..]),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// Rigid drag per loaded length (l·Δs) of a straight δ rod (c = h = 1,
/// Δs = c) across and along its axis, in one box.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RodDrag {
    pub cells: usize,
    pub perp: f64,
    pub par: f64,
}

/// The radius a of the Tirado–García de la Torre cylinder of length L
/// whose drag per length is ζ: across (`perp`) ζ = 4πμ/(ln p + γ⊥(p)),
/// along ζ = 2πμ/(ln p + γ∥(p)), p = L/2a (bisection in p ≥ 2, their
/// table's range).
pub fn tirado_radius(length: f64, zeta: f64, perp: bool) -> f64 {
    let target = if perp { 4.0 * PI } else { 2.0 * PI } / zeta;
    let f = |p: f64| {
        let (gp, gl) = tirado_gammas(p);
        p.ln() + if perp { gp } else { gl }
    };
    let lo = 2.0f64;
    if f(lo) >= target {
        return length / (2.0 * lo);
    }
    length / (2.0 * crate::numeric::bisect(lo, 1e12, true, |p| f(p) < target))
}

/// Resistive-force theory of a helix (lit25 §5): A, |B|, D from the drag
/// per length (ξ⊥, ξ∥), the contour length Λ, radius R and the angle θ
/// between the tangent and the axis.
pub fn rft(xi_perp: f64, xi_par: f64, contour: f64, radius: f64, theta: f64) -> (f64, f64, f64) {
    let (s, c) = theta.sin_cos();
    (
        contour * (xi_par * c * c + xi_perp * s * s),
        contour * radius * s * c * (xi_perp - xi_par),
        contour * radius * radius * (xi_par * s * s + xi_perp * c * c),
    )
}

/// Lighthill's coefficients (as coded in lit25 §5): ξ⊥ = 4πμ/(ln(2q/a) + ½),
/// ξ∥ = 2πμ/ln(2q/a), 2q = 0.18 × the contour length of one turn.
pub fn lighthill(turn_length: f64, a: f64) -> (f64, f64) {
    let lg = (0.18 * turn_length / a).ln();
    (4.0 * PI / (lg + 0.5), 2.0 * PI / lg)
}

/// Gray & Hancock's (lit25 §5, Caldag & Yesilyurt's form, a the filament
/// radius): ξ⊥ = 4πμ/(ln(2λ/a) + ½), ξ∥ = 2πμ/(ln(2λ/a) − ½).
pub fn gray_hancock(pitch: f64, a: f64) -> (f64, f64) {
    let lg = (2.0 * pitch / a).ln();
    (4.0 * PI / (lg + 0.5), 2.0 * PI / (lg - 0.5))
}

/// A helix's rigid resistance on a ladder of grids (each at two phases)
/// and the straight rod of the same filament (δ width and Δs) whose drag
/// gives the filament's translational radius.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HelixLadder {
    pub radius: f64,
    pub pitch: f64,
    pub turns: f64,
    pub points: usize,
    pub ds: f64,
    pub c: f64,
    /// The grid spacing of every box.
    pub h: f64,
    /// Each grid at the helix's starting phase and turned by π/4 about
    /// its axis (a periodic box is not axisymmetric).
    pub boxes: Vec<(HelixBox, HelixBox)>,
    pub rod_points: usize,
    pub rods: Vec<RodDrag>,
}

/// The ladder of a helix rod built on `cells`³ grids of spacing `h` by
/// `rod_at(cells)` (centred in its box), and of its straight rod of
/// `rod_points` points on `rod_cells`³.
#[allow(clippy::too_many_arguments)]
fn helix_ladder(
    shape: (f64, f64, f64),
    c: f64,
    h: f64,
    cells: &[usize],
    rod_at: &dyn Fn(usize) -> Result<Rod>,
    rod_cells: &[usize],
    rod_points: usize,
) -> Result<HelixLadder> {
    let (radius, pitch, turns) = shape;
    let mut boxes = Vec::new();
    let mut ds = f64::NAN;
    let mut points = 0;
    for &n in cells {
        let t1 = Instant::now();
        let rod = rod_at(n)?;
        ds = rod.ds;
        points = rod.x.len();
        let axis = helix_axis_point(&rod, radius);
        let grid = Grid::new(n, n as f64 * h);
        boxes.push((
            rod_box(&rod, axis, radius, c, grid, 0.0, boxes.is_empty())?,
            rod_box(&rod, axis, radius, c, grid, 0.25 * PI, false)?,
        ));
        log::info!(
            "  microscale: helix resistance at {n}³ ({:.1} s)",
            t1.elapsed().as_secs_f64()
        );
    }
    let mut rods = Vec::new();
    for &n in rod_cells {
        let (perp, _) = driven::rigid_drag(n, h, rod_points, ds, DVec3::Z, 1.0)?;
        let (par, _) = driven::rigid_drag(n, h, rod_points, ds, DVec3::X, 1.0)?;
        rods.push(RodDrag {
            cells: n,
            perp,
            par,
        });
    }
    Ok(HelixLadder {
        radius,
        pitch,
        turns,
        points,
        ds,
        c,
        h,
        boxes,
        rod_points,
        rods,
    })
}

/// The slender helix of row 5 (h = c = 1): its ladder, and the helix held
/// at every point turned a quarter turn over `b.clamp_steps` steps on the
/// first grid, with the rigid resistance at that run's last phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlenderRow {
    pub ladder: HelixLadder,
    pub held: ClampRun,
    pub held_rigid: HelixBox,
    pub wall_s: f64,
}

fn helix_row(h: &HelixShape, b: &Microscale) -> Result<SlenderRow> {
    let t0 = Instant::now();
    let ladder = helix_ladder(
        (h.radius, h.pitch, h.turns),
        1.0,
        1.0,
        &b.helix_cells,
        &|n| h.rod(n),
        &b.rod_cells,
        17,
    )?;
    let first = b.helix_cells[0];
    let scene = h.scene(first)?;
    let rod = h.rod(first)?;
    let axis = helix_axis_point(&rod, h.radius);
    let steps = b.clamp_steps;
    let spin = 0.5 * PI / (steps.max(1) as f64 * scene.time.dt);
    let held = held_run(&scene, &rod, axis, spin, 1.0, steps)?;
    let held_rigid = rod_box(&rod, axis, h.radius, 1.0, scene.grid(), 0.5 * PI, false)?;
    Ok(SlenderRow {
        ladder,
        held,
        held_rigid,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The built-in `flagellum` run: its clamp's load over the last fifth of
/// the run, and the rigid helix in the same box at the run's last phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlagellumRow {
    pub end: f64,
    pub dt: f64,
    pub cells: usize,
    pub box_len: f64,
    pub spin: f64,
    pub status: String,
    /// The distance across the axis (x, y) between the axis point
    /// X₀ + R D¹₀ and the clamp's spin_center.
    pub axis_offset: f64,
    /// Mean axial clamp force and its range, / ω, over the last fifth.
    pub force: f64,
    pub force_range: (f64, f64),
    /// The clamp's torque about the axis / ω, over the last fifth.
    pub torque: f64,
    /// The same force / ω at half the run (how steady it is).
    pub force_half: f64,
    /// The run's last shape: the points' mean distance from the axis, its
    /// axial extent, and how far the free end lags, in azimuth, behind
    /// where a rigid turn would have put it (rad).
    pub end_radius: f64,
    pub end_extent: f64,
    pub tip_lag: f64,
    pub rigid_end: HelixBox,
    /// The scene's bend modulus, and the filament's rigid drag per length
    /// across (the straight rod's, extrapolated to an unbounded fluid).
    pub bend: f64,
    pub zeta_perp: f64,
    /// The same helix held at every point to targets turning rigidly at the
    /// scene's ω, and the rigid resistance at that run's last phase.
    pub held: ClampRun,
    pub held_rigid: HelixBox,
    /// The rigid helix in the run's box at more phases about its axis
    /// (with the ladder's first grid's 0 and π/4).
    pub phases: Vec<(f64, HelixBox)>,
    pub ladder: HelixLadder,
    pub wall_s: f64,
}

fn flagellum_scene(cells: usize, end: Option<f64>) -> Result<Scene> {
    let (_, mut s) = Scene::load("flagellum")?;
    let h = s.domain.length / s.domain.cells as f64;
    s.domain.cells = cells;
    s.domain.length = cells as f64 * h;
    if let Some(e) = end {
        s.time.end = e;
    }
    Ok(s)
}

fn flagellum_row(b: &Microscale, work: &Path) -> Result<FlagellumRow> {
    let t0 = Instant::now();
    let (_, base) = Scene::load("flagellum")?;
    let mut scene = base.clone();
    if let Some(e) = b.flagellum_end {
        scene.time.end = e;
    }
    let dir = work.join("flagellum");
    log::info!(
        "validate: flagellum to t = {} s in {}",
        scene.time.end,
        dir.display()
    );
    let stop = ibrod::run::Control::new();
    let run = ibrod::studies::sweep::run_or_reuse(
        &scene,
        "flagellum",
        &dir,
        &Backend::cpu(),
        &stop,
        &mut |_| {},
    )?;
    let resolved = scene.resolved();
    let spec = &resolved.rod[0];
    let shape = spec
        .helix()
        .context("the flagellum scene's rod is a helix")?;
    let (radius, pitch, turns) = (shape.radius, shape.pitch, shape.turns);
    let clamp = spec.clamp.first().context("the flagellum scene's clamp")?;
    let spin = clamp.spin;
    let setup = resolved.build_rods().remove(0);
    let c = setup.delta_width;
    let rod = setup.rod;
    let axis = helix_axis_point(&rod, radius);
    let centre = clamp.spin_center.map_or(axis, DVec3::from);
    let csv = dir.join("diagnostics.csv");
    let col = |n: &str| ibrod::output::plot::read_column(&csv, n).unwrap_or_default();
    let (time, fx, fy, fz, tz) = (
        col("time"),
        col("clamp0_fx"),
        col("clamp0_fy"),
        col("clamp0_fz"),
        col("clamp0_tz"),
    );
    let end = scene.time.end;
    let x0 = rod.x[0];
    // The clamp's torque about the axis: its own plus (X − A) × F, X on the
    // circle its target rides.
    let about_axis = |i: usize| -> f64 {
        let q = DQuat::from_rotation_z(spin * time[i]);
        let r = q * (x0 - axis);
        tz[i] + r.x * fy[i] - r.y * fx[i]
    };
    let late: Vec<usize> = (0..time.len()).filter(|&i| time[i] >= 0.8 * end).collect();
    let mean = |f: &dyn Fn(usize) -> f64, idx: &[usize]| {
        idx.iter().map(|&i| f(i)).sum::<f64>() / idx.len().max(1) as f64
    };
    let half: Vec<usize> = (0..time.len())
        .filter(|&i| (time[i] - 0.5 * end).abs() <= 0.1 * end)
        .collect();
    let f_of = |i: usize| fz[i] / spin;
    let range = late
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &i| {
            (a.min(f_of(i)), b.max(f_of(i)))
        });
    let h = scene.domain.length / scene.domain.cells as f64;
    let rigid_end = rod_box(&rod, axis, radius, c, scene.grid(), spin * end, false)?;
    let (end_radius, end_extent, tip_lag) = match &run.last {
        Some((x, _)) => {
            let r = x
                .iter()
                .map(|p| (*p - axis).truncate().length())
                .sum::<f64>()
                / x.len() as f64;
            let (lo, hi) = x
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.z), b.max(p.z))
                });
            let l = x.len() - 1;
            let rigid = DQuat::from_rotation_z(spin * end) * (rod.x[l] - axis);
            let now = x[l] - axis;
            let lag = (rigid.y.atan2(rigid.x) - now.y.atan2(now.x) + PI).rem_euclid(2.0 * PI) - PI;
            (r, hi - lo, lag)
        }
        None => (f64::NAN, f64::NAN, f64::NAN),
    };
    let held = held_run(&scene, &rod, axis, spin, c, b.clamp_steps)?;
    let held_rigid = rod_box(
        &rod,
        axis,
        radius,
        c,
        scene.grid(),
        spin * held.steps as f64 * held.dt,
        false,
    )?;
    let ladder = helix_ladder(
        (radius, pitch, turns),
        c,
        h,
        &b.flagellum_cells,
        &|n| {
            Ok(flagellum_scene(n, None)?
                .resolved()
                .build_rods()
                .remove(0)
                .rod)
        },
        &b.flagellum_rod_cells,
        (4.0 / rod.ds).round() as usize + 1,
    )?;
    let mp: Vec<(f64, f64)> = ladder
        .rods
        .iter()
        .map(|r| (r.cells as f64, 1.0 / r.perp))
        .collect();
    let mut phases = Vec::new();
    for k in [1.0, 3.0, 4.0, 5.0] {
        let ph = k * PI / 8.0;
        phases.push((ph, rod_box(&rod, axis, radius, c, scene.grid(), ph, false)?));
    }
    Ok(FlagellumRow {
        phases,
        bend: spec.bend_modulus,
        zeta_perp: 1.0 / extrapolate(&mp),
        end,
        dt: scene.time.dt,
        cells: scene.domain.cells,
        box_len: scene.domain.length,
        spin,
        status: run.result.status.to_string(),
        axis_offset: (axis - centre).truncate().length(),
        force: mean(&f_of, &late),
        force_range: range,
        torque: mean(&|i| about_axis(i) / spin, &late),
        force_half: mean(&f_of, &half),
        end_radius,
        end_extent,
        tip_lag,
        rigid_end,
        held,
        held_rigid,
        ladder,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The resistance in an unbounded fluid from those on the grids: the
/// mobility N = R⁻¹ (mean of the two phases) is linear in 1/box up to
/// O(box⁻³) (a force's periodic images move the body by a uniform ∝
/// F/(μ·box), the next lattice term is ∝ box⁻³: H. Hasimoto, J. Fluid
/// Mech. 5, 317 (1959)), so N is extrapolated through the two largest
/// grids and inverted. Also returned: the same from the two smallest (the
/// extrapolation's sensitivity).
fn helix_unbounded(boxes: &[(HelixBox, HelixBox)]) -> (Mat, Mat) {
    let mob = |b: &(HelixBox, HelixBox)| -> Mat {
        let (p, q) = (invert(&b.0.resistance), invert(&b.1.resistance));
        (0..6)
            .map(|i| (0..6).map(|j| 0.5 * (p[i][j] + q[i][j])).collect())
            .collect()
    };
    let pair = |i: usize, j: usize| -> Mat {
        let (bi, bj) = (boxes[i].0.cells as f64, boxes[j].0.cells as f64);
        let (ni, nj) = (mob(&boxes[i]), mob(&boxes[j]));
        let n: Mat = (0..6)
            .map(|r| {
                (0..6)
                    .map(|c| (bj * nj[r][c] - bi * ni[r][c]) / (bj - bi))
                    .collect()
            })
            .collect();
        invert(&n)
    };
    let k = boxes.len();
    if k < 2 {
        let r = invert(&mob(&boxes[0]));
        return (r.clone(), r);
    }
    (pair(k - 2, k - 1), pair(0, 1))
}

/// Linear in 1/box through the two largest boxes, at 1/box = 0.
fn extrapolate(pts: &[(f64, f64)]) -> f64 {
    match pts {
        [.., (b1, z1), (b2, z2)] => (b2 * z2 - b1 * z1) / (b2 - b1),
        [(_, z)] => *z,
        [] => f64::NAN,
    }
}

// ---------------------------------------------------------------------------
// The section.

/// The Brownian rod of rows 3 and 4 (the Stokes-limit run; the inertial
/// one differs in ρ and seed).
pub const BATH: RodBath = RodBath {
    cells: 16,
    points: 5,
    length: 4.0,
    density: 0.0,
    dt: 0.1,
    kt: 1.0,
    seed: 1,
    bend: 700.0,
    twist: 1200.0,
    shear: 550.0,
    stretch: 420.0,
};

/// ρ of the inertial Brownian run: the slowest fluid mode then relaxes in
/// ρ(B/2π)²/μ = 1.9 (19 steps); at ρ = 0.05 the same rod's explicit
/// springs went unstable against Crank–Nicolson's barely damped high
/// modes within 50 steps.
pub const INERTIAL_DENSITY: f64 = 0.3;

/// Lag windows (m1, m2) in steps.
pub const WINDOWS: [(usize, usize); 6] = [(0, 1), (1, 5), (5, 20), (20, 60), (60, 180), (100, 300)];

/// The helix of row 5.
pub const HELIX: HelixShape = HelixShape {
    radius: 6.0,
    pitch: 30.0,
    turns: 1.0,
    points: 49,
};

fn sig(v: f64) -> String {
    if !v.is_finite() {
        "–".into()
    } else if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e5) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

pub fn run(b: &Microscale, work: &Path, backend: &Backend) -> Result<Section> {
    let _ = backend;
    let dir = work.join("microscale");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let cpu = Backend::cpu();
    let started = Instant::now();
    let mut md = String::new();
    let mut verdicts: Vec<Verdict> = Vec::new();
    let _ = writeln!(
        md,
        "## Microscale: the Stokes limit and thermal fluctuations\n"
    );
    let _ = writeln!(
        md,
        "Regenerate this section alone with `cargo run --release -p ibrod-validation -- --section microscale \
         --backend cpu`. Rows 1–5 run on the f64 CPU backend whatever `--backend` says, row 6 on the GPU backend when there is an adapter (the Stokes limit's solve and the noise of \
         docs/numerics.md §21); rows 2–5 are in nondimensional units (μ = 1, h = 1, kT = 1 unless stated). The rows are \
         cached in `{}` and reused while the budget that made them is unchanged.\n",
        dir.display()
    );

    // Row 1.
    let key = format!(
        "v1 {:?} {} {}",
        b.settle_cells, b.settle_end, b.settle_density
    );
    let st = cached_one(&dir, "settle", &key, || settle(b, &cpu))?;
    row_settle(&mut md, &mut verdicts, &st);

    // Row 2.
    let key = format!(
        "v1 {} {} {} {}",
        b.fluid_cells, b.fluid_dt, b.fluid_samples, b.fluid_blocks
    );
    let eq = cached_one(&dir, "fluid", &key, || {
        fluid_equipartition(
            b.fluid_cells,
            1.0,
            b.fluid_dt,
            8,
            b.fluid_samples,
            b.fluid_blocks,
        )
    })?;
    row_fluid(&mut md, &mut verdicts, &eq);

    // Rows 3 and 4.
    let key = format!("v1 {BATH:?} {} {} {WINDOWS:?}", b.configs, b.model_configs);
    let reference = cached_one(&dir, "rod-reference", &key, || {
        rod_reference(&BATH, b.configs, b.model_configs, &WINDOWS)
    })?;
    let inertial_bath = RodBath {
        density: INERTIAL_DENSITY,
        seed: 2,
        ..BATH
    };
    // v2: the drift without the random finite difference.
    let key = format!(
        "v2 {BATH:?} {} {} {WINDOWS:?}",
        b.brownian_steps, b.brownian_blocks
    );
    let stokes = cached_one(&dir, "brownian-stokes", &key, || {
        brownian_row(
            &BATH,
            b.brownian_steps,
            Integrator::EulerMaruyama,
            &WINDOWS,
            b.brownian_blocks,
            &cpu,
        )
    })?;
    let key = format!(
        "v1 {inertial_bath:?} {} {} {WINDOWS:?}",
        b.inertial_steps, b.brownian_blocks
    );
    let inertial = cached_one(&dir, "brownian-inertial", &key, || {
        brownian_row(
            &inertial_bath,
            b.inertial_steps,
            Integrator::EulerMaruyama,
            &WINDOWS,
            b.brownian_blocks,
            &cpu,
        )
    })?;
    row_brownian(&mut md, &mut verdicts, &reference, &stokes, &inertial);
    // Row 4's second Stokes-limit run: Leimkuhler–Matthews, whose plain
    // averages need no midpoint estimator.
    let lm_bath = RodBath { seed: 3, ..BATH };
    let key = format!(
        "v2 {lm_bath:?} leimkuhler-matthews {} {} {WINDOWS:?}",
        b.lm_steps, b.brownian_blocks
    );
    let lm = cached_one(&dir, "brownian-stokes-lm", &key, || {
        brownian_row(
            &lm_bath,
            b.lm_steps,
            Integrator::LeimkuhlerMatthews,
            &WINDOWS,
            b.brownian_blocks,
            &cpu,
        )
    })?;
    row_modes(&mut md, &mut verdicts, &reference, &stokes, &lm, &inertial);

    // Row 5.
    // The shipped scene is part of the key: a change to it reruns the row.
    let (_, shipped) = Scene::load("flagellum")?;
    let key = format!(
        "v7 {:?} {:?} {:?} {} {shipped:?}",
        b.flagellum_end, b.flagellum_cells, b.flagellum_rod_cells, b.clamp_steps
    );
    let fl = cached_one(&dir, "flagellum", &key, || flagellum_row(b, &dir))?;
    let key = format!(
        "v5 {HELIX:?} {:?} {:?} {}",
        b.helix_cells, b.rod_cells, b.clamp_steps
    );
    let hx = cached_one(&dir, "helix", &key, || helix_row(&HELIX, b))?;
    row_flagellum(&mut md, &mut verdicts, &fl, &hx);

    // Row 6: the same Stokes-limit run on the f32 GPU backend, over as
    // many steps: statistics over long times, where the short-trajectory
    // comparisons of the GPU tests say nothing.
    let adapters = ibrod::device::list_adapters();
    let only_gl = adapters
        .first()
        .is_some_and(|a| a.backend.eq_ignore_ascii_case("gl"))
        && !std::env::var("IBROD_LONG_GL").is_ok_and(|v| v.trim() == "1");
    match adapters.first().map(|a| a.line()) {
        Some(line) if only_gl => {
            let _ = writeln!(
                md,
                "### 6. The Brownian rod on the GPU backend\n\nNot run: the only adapter is OpenGL ({line}), \
                 about ten times slower than Vulkan lavapipe for this many steps (IBROD_LONG_GL=1 runs it).\n"
            );
            verdicts.push((
                None,
                "Brownian rod on the GPU backend: not run, the only adapter is OpenGL.".into(),
            ));
        }
        Some(line) => {
            let line = &line;
            let gpu_bath = RodBath { seed: 4, ..BATH };
            let key = format!(
                "v2 {gpu_bath:?} {} {} {WINDOWS:?} {line}",
                b.gpu_steps, b.brownian_blocks
            );
            let gpu = cached_one(&dir, "brownian-stokes-gpu", &key, || {
                brownian_row(
                    &gpu_bath,
                    b.gpu_steps,
                    Integrator::EulerMaruyama,
                    &WINDOWS,
                    b.brownian_blocks,
                    &Backend::gpu(),
                )
            })?;
            row_gpu(&mut md, &mut verdicts, &reference, &stokes, &gpu, line);
        }
        None => {
            let _ = writeln!(
                md,
                "### 6. The Brownian rod on the GPU backend\n\nNot run: no GPU adapter (not even a software one) \
                 was found when this section was made.\n"
            );
            verdicts.push((
                None,
                "Brownian rod on the GPU backend: not run, no GPU adapter.".into(),
            ));
        }
    }

    let _ = writeln!(
        md,
        "Machine: {}. Wall time of the rows when they ran: settling {:.0} s, fluid {:.0} s, rigid reference \
         {:.0} s, Brownian runs {:.0} s, {:.0} s and {:.0} s, flagellum {:.0} s; this invocation {:.0} s.\n",
        ibrod::studies::bench::machine_description(),
        st.wall_s,
        eq.wall_s,
        reference.wall_s,
        stokes.wall_s,
        inertial.wall_s,
        lm.wall_s,
        fl.wall_s + hx.wall_s,
        started.elapsed().as_secs_f64()
    );
    Ok(Section {
        markdown: md,
        verdicts,
    })
}

fn row_settle(md: &mut String, verdicts: &mut Vec<Verdict>, st: &Settle) {
    let last = st.stokes.len() - 1;
    let (us, ui) = (st.stokes[last], st.inertial[last]);
    let rel = (ui - us).abs() / us;
    let re = st.density * us * st.rod_len;
    let t_rod = st.density * st.rod_len.powi(2);
    let t_box = st.density * st.box_len.powi(2);
    let at = |n: u64| {
        st.steps
            .iter()
            .position(|s| *s == n)
            .map_or(f64::NAN, |i| st.inertial[i])
    };
    let _ = writeln!(md, "### 1. The Stokes limit\n");
    let _ = writeln!(
        md,
        "(a) `sediment-broadside` ({}³, box {} cm, a stiff rod of L = {} cm under f = 0.1 dyne/cm, μ = 1 P, \
         advection off) run with `fluid.density = 0` (the Stokes limit: one steady solve μLu = ∇p − f a step, \
         no uⁿ, the mean flow held at zero) and the same scene at ρ = {} g/cm³, both to t = {} s (Δt = {} s). \
         The inertial run's Reynolds number Re = ρUL/μ = {} and its viscous times ρL²/μ = {} s (rod) and \
         ρB²/μ = {} s (box) are short against the run: it has {:.0} box viscous times to forget its start. \
         Mean settling speed −⟨U_z⟩ of the points after each step (cm/s):\n",
        st.cells,
        st.box_len,
        st.rod_len,
        st.density,
        st.end,
        st.dt,
        sig(re),
        sig(t_rod),
        sig(t_box),
        st.end / t_box
    );
    let _ = writeln!(
        md,
        "| step | t (s) | Stokes limit (ρ = 0) | ρ = {} | ρ = {} / Stokes |",
        st.density, st.density
    );
    let _ = writeln!(md, "|---:|---:|---:|---:|---:|");
    for (i, n) in st.steps.iter().enumerate() {
        let _ = writeln!(
            md,
            "| {n} | {} | {:.6} | {:.6} | {:.4} |",
            sig(*n as f64 * st.dt),
            st.stokes[i],
            st.inertial[i],
            st.inertial[i] / st.stokes[i]
        );
    }
    let first = st.stokes[0] / st.steady_first;
    let _ = writeln!(
        md,
        "\nThe Stokes run has no ramp: its first step moves the points at {:.12} of the speed that one steady \
         Stokes solve gives under the same initial loads ({:.6} cm/s: the free points under the weight, before \
         any elastic stress), where the inertial run starts from rest at {:.3} of it and catches up over its \
         viscous times ({:.3} after 10 steps, {:.3} after 20). Both then slow to the same {:.6} cm/s as the \
         elastic stresses build up and the rod comes to move rigidly (an elastic relaxation time, not a viscous \
         one; section *Driven rods* compares that speed with the rigid rod's mobility). At t = {} s the two \
         differ by **{:.1e}** relative, at Re = {}.\n",
        first,
        st.steady_first,
        st.inertial[0] / st.steady_first,
        at(10) / st.steady_first,
        at(20) / st.steady_first,
        us,
        st.end,
        rel,
        sig(re)
    );
    let _ = writeln!(
        md,
        "(b) The drag rows of the section *Open rods* are now single Stokes-limit solves (`fluid.density = 0`, \
         mean flow zero), no longer one step of the inertial scheme with a large Δt; they were not rerun for \
         this section.\n"
    );
    verdicts.push((
        Some(rel < 1e-3 && (first - 1.0).abs() < 1e-9),
        format!(
            "Stokes limit: a settling stiff rod at ρ = 0 moves from its first step at the steady Stokes speed of its \
             loads ({:.1e} apart; the inertial run starts at {:.2} of it), and settles {:.1e} (relative) apart from \
             the same scene at ρ = {} (Re = {}) after {:.0} box viscous times.",
            (first - 1.0).abs(),
            st.inertial[0] / st.steady_first,
            rel,
            st.density,
            sig(re),
            st.end / t_box
        ),
    ));
}

fn row_fluid(md: &mut String, verdicts: &mut Vec<Verdict>, eq: &Equipartition) {
    let nu = 1.0 / eq.density;
    let lam_max = 12.0;
    let _ = writeln!(
        md,
        "### 2. Fluid equipartition (inertial, Crank–Nicolson)\n"
    );
    let _ = writeln!(
        md,
        "A fluctuating fluid with no rods: {n}³ nodes, h = 1, ρ = μ = kT = 1, Δt = {} (νΔtλ_max/2 = {}), \
         advection off, the noise of docs/numerics.md §21; {} samples, one a step after 200 steps of burn-in. \
         The kinetic energy of mode m is ½ρh³|û(m)|²/N³ (each stored mode of the half spectrum outside the \
         planes mx = 0, N/2 counted twice, for its conjugate); summed over shells of λ = λ(mx) + λ(my) + λ(mz), \
         λ(m) = (4/h²) sin²(πm/N) the 7-point Laplacian's symbol, and divided by the shell's degrees of \
         freedom times kT/2. Degrees of freedom: 2 at each projected mode (the two components normal to g(m)), \
         3 at the 7 unprojected modes with every index in {{0, N/2}} (g = 0 there), 0 at the mean (no noise; \
         the fluid's momentum is conserved): 2N³ + 5 = {} in all, counted mode by mode here: {:.0}.\n",
        eq.dt,
        0.5 * nu * eq.dt * lam_max,
        eq.samples,
        2 * eq.n.pow(3) + 5,
        eq.total_dofs,
        n = eq.n
    );
    let _ = writeln!(
        md,
        "Reference: kT/2 per degree of freedom, the Gibbs–Boltzmann equilibrium that a discretisation with a \
         discrete fluctuation–dissipation balance reproduces (F. Balboa Usabiaga, J. B. Bell, R. \
         Delgado-Buscalioni, A. Donev, T. G. Fai, B. E. Griffith & C. S. Peskin, \"Staggered schemes for \
         fluctuating hydrodynamics\", Multiscale Model. Simul. 10, 1369 (2012): the schemes \"reproduce the \
         correct equilibrium covariances of the fluctuating fields\", abstract at \
         https://documents.pub/document/staggered-schemes-for-fluctuating-hydrodynamics-staggered-schemes-for-fluctuating.html; \
         S. Delong, B. E. Griffith, E. Vanden-Eijnden & A. Donev, \"Temporal integrators for fluctuating \
         hydrodynamics\", Phys. Rev. E 87, 033302 (2013): \"numerical solutions should approximate the \
         Gibbs-Boltzmann equilibrium distribution, and ideally this will hold even for large time step sizes\", \
         abstract at https://m.moam.info/download/temporal-integrators-for-fluctuating-hydrodynamics_5b7b6870097c47a3548b457d.html). \
         Error bars: the standard error of the mean of {} blocks of {} consecutive samples (block averaging \
         absorbs the time correlation: the lowest shell's energy has a lag-one autocorrelation of {:.3}). \
         Last column: backward Euler (θ = 1) with the same noise would hold a mode at 1/(1 + νΔtλ/2) of kT/2 \
         (the stationary variance of its mode recursion u' = (u + noise)/(1 + νΔtλ), a derivation), shown at the \
         shell's mean λ; Crank–Nicolson (θ = ½), which ibrod uses when the fluid fluctuates with inertia, has \
         no such factor.\n",
        eq.blocks,
        eq.samples / eq.blocks,
        eq.lag1
    );
    let _ = writeln!(
        md,
        "| shell λh² | mean λh² | degrees of freedom | ⟨E⟩ / (dofs·kT/2) | deviation / σ | backward Euler at this Δt |"
    );
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|");
    let mut worst: f64 = 0.0;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &eq.shells {
        let dev = (s.ratio.value - 1.0) / s.ratio.err;
        worst = worst.max(dev.abs());
        lo = lo.min(s.ratio.value);
        hi = hi.max(s.ratio.value);
        let _ = writeln!(
            md,
            "| [{:.1}, {:.1}) | {:.3} | {:.0} | {} | {:+.2} | {:.3} |",
            s.lo,
            s.hi,
            s.lam,
            s.dofs,
            fmt_est(s.ratio, 4),
            dev,
            1.0 / (1.0 + 0.5 * nu * eq.dt * s.lam)
        );
    }
    let tdev = (eq.total.value - 1.0) / eq.total.err;
    let _ = writeln!(
        md,
        "| all | | {:.0} | {} | {:+.2} | |\n",
        eq.total_dofs,
        fmt_est(eq.total, 4),
        tdev
    );
    let be_low = 1.0 / (1.0 + 0.5 * nu * eq.dt * eq.shells.last().map_or(lam_max, |s| s.lam));
    verdicts.push((
        Some(worst < 3.0 && tdev.abs() < 3.0),
        format!(
            "Fluid equipartition ({}³, ρ = μ = kT = 1, Δt = {}, Crank–Nicolson): {} shells of λ hold {:.4}–{:.4} of \
             kT/2 per degree of freedom (each within {:.1} σ), all 2N³ + 5 = {:.0} together {}; backward Euler would \
             hold the highest shell at {:.3}.",
            eq.n,
            eq.dt,
            eq.shells.len(),
            lo,
            hi,
            worst,
            eq.total_dofs,
            fmt_est(eq.total, 4),
            be_low
        ),
    ));
}

/// The first window (from the second) where the linearised rod is within
/// 1% of its long-lag limit, per coefficient.
fn plateau(r: &RodReference) -> [usize; 5] {
    std::array::from_fn(|i| {
        (1..r.windows.len())
            .find(|&w| (r.model[w][i] / r.model_limit[i] - 1.0).abs() < 0.01)
            .unwrap_or(r.windows.len() - 1)
    })
}

fn row_brownian(
    md: &mut String,
    verdicts: &mut Vec<Verdict>,
    r: &RodReference,
    st: &BrownianRow,
    inr: &BrownianRow,
) {
    let b = &r.bath;
    let _ = writeln!(md, "### 3. Brownian motion of a stiff rod, both limits\n");
    let _ = writeln!(
        md,
        "A straight rod of {} points, L = {} (Δs = c = h = 1), in a periodic box of {n}³ nodes (edge {n}), μ = 1, \
         kT = {}, Δt = {}, moduli a1 = a2 = {}, a3 = {}, b1 = b2 = {}, b3 = {}: the internal relaxation rates of \
         the linearised rod (eigenvalues of M K, M the grand mobility below, K = −∂loads/∂q by finite \
         differences) times Δt lie in [{:.4}, {:.3}] (the explicit update is stable below 2), so the internal \
         modes relax within about {:.0} steps. Two runs of {} steps: the **Stokes limit** (ρ = 0: the noise \
         gives the points' velocities the covariance 2kT M/Δt, Euler–Maruyama; the drift kT ∂·M is one \
         deterministic dipole solve for its spreading part and the step's draw sampled at the midpoint \
         q + ½ΔtU₁ for its interpolation part, docs/numerics.md §21, src/run/drift.rs) and an **inertial** fluid (ρ = {}, Crank–Nicolson viscosity, \
         advection off; the slowest fluid mode relaxes in ρ(B/2π)²/μ = {:.1} ({:.0} steps) and the rod-scale \
         time ρL²/μ is {:.1}, both short against the plateau windows; a lower ρ is not stable with these \
         moduli: Crank–Nicolson's high modes are barely damped at νΔtλ ≫ 1 and the explicit rod with them went \
         unstable at ρ = 0.05 within 50 steps).\n",
        b.points,
        b.length,
        b.kt,
        b.dt,
        b.bend,
        b.twist,
        b.shear,
        b.stretch,
        r.rates.0,
        r.rates.1,
        3.0 / r.rates.0,
        st.steps,
        inr.bath.density,
        inr.bath.density * (b.cells as f64 / (2.0 * PI)).powi(2),
        inr.bath.density * (b.cells as f64 / (2.0 * PI)).powi(2) / b.dt,
        inr.bath.density * b.length * b.length,
        n = b.cells
    );
    let _ = writeln!(
        md,
        "*Measured*: D_t from ⟨|Δx_c|²⟩ = 6 D_t t (x_c the points' centre); D∥ and D⊥ from the centre's steps \
         summed in the body frame (e the unit end-to-end vector, b1 from the middle triad): ⟨ΔQ_e²⟩ = 2D∥t, \
         ⟨ΔQ_b1² + ΔQ_b2²⟩ = 4D⊥t; D_r⊥ from ⟨|e(t) − e(0)|²⟩ = 2(1 − e^{{−2D_r t}}) (⟨e(t)·e(0)⟩ = e^{{−2D_r t}}, \
         lit25 §4, https://infinitelexicon.pages.dev/Rotationsdiffusion); D_spin from ⟨Δφ²⟩ = 2D_spin t, \
         φ = Σ Δt ⟨W⟩·e the spin angle (⟨W⟩ the points' mean). Each from the growth of its mean square \
         displacement between two lags m1 < m2 (steps), D = [MSD(m2) − MSD(m1)]/(2d(m2 − m1)Δt), which drops \
         the offset that the internal modes' relaxation leaves; error bars: the standard error over {} \
         contiguous blocks of the run (block averaging over non-overlapping temporal blocks, lit25 §4, not the \
         correlated lag points).\n",
        st.blocks
    );
    let _ = writeln!(
        md,
        "*Reference*: D = kT × mobility (D = kT/ξ, lit25 §4 after Tirado & García de la Torre, J. Chem. Phys. 71, \
         2581 (1979)) with the **rigid-body** mobility N = (Σᵀ M⁺ Σ)⁻¹ of the same {} points in the same box: M \
         the grand mobility (point forces and torques → U and W, {} steady Stokes solves), Σ the rigid motions \
         (U_k = V + Ω × r_k, W_k = Ω about the centre); the free points' mobility would be the lag-1 values \
         below. N depends on the rod's orientation and place on the grid, so it is averaged over {} uniformly \
         random orientations and offsets within a cell (what a long run visits): mean ± its standard error, \
         the configurations' spread in brackets. *Model*: the linearised rod under the step's Euler–Maruyama \
         update, q_{{n+1}} = (I − ΔtMK) q_n + ξ_n, ⟨ξξᵀ⟩ = 2kTΔt M, averaged over the first {} configurations; its \
         MSD over each window follows from its stationary covariance (a derivation): it gives the free points' \
         value at lag 1 and tends to kT N exactly at long lags. The *plateau* window of each coefficient is the \
         first where the model is within 1% of that limit.\n",
        b.points,
        6 * b.points,
        r.configs,
        r.model_configs
    );
    let pl = plateau(r);
    let _ = writeln!(
        md,
        "| coefficient | kT⟨N⟩, rigid, same box | window (steps) | Stokes limit | / rigid | inertial (ρ = {}) | / rigid |",
        inr.bath.density
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    let mut worst = [0.0f64; 2];
    for i in 0..5 {
        let w = pl[i];
        let refv = r.rigid[i];
        let (a, c) = (st.d[w][i], inr.d[w][i]);
        worst[0] = worst[0].max(a.sigmas(refv));
        worst[1] = worst[1].max(c.sigmas(refv));
        let _ = writeln!(
            md,
            "| {} | {:.6} ± {:.6} ({:.6}) | {}–{} | {} | {} | {} | {} |",
            DIFFUSION[i],
            refv.value,
            refv.err,
            r.spread[i],
            r.windows[w].0,
            r.windows[w].1,
            fmt_est(a, 6),
            fmt_est(a.ratio(refv.value), 3),
            fmt_est(c, 6),
            fmt_est(c.ratio(refv.value), 3)
        );
    }
    let _ = writeln!(
        md,
        "\nLargest deviation from the rigid reference, in combined standard errors: {:.1} (Stokes limit), {:.1} \
         (inertial). The lag dependence (run, and in brackets the linearised model, Stokes limit):\n",
        worst[0], worst[1]
    );
    let _ = writeln!(md, "| window (steps) | {} |", DIFFUSION.join(" | "));
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for (w, win) in r.windows.iter().enumerate() {
        let cells: Vec<String> = (0..5)
            .map(|i| format!("{} ({:.5})", fmt_est(st.d[w][i], 5), r.model[w][i]))
            .collect();
        let _ = writeln!(md, "| {}–{} | {} |", win.0, win.1, cells.join(" | "));
    }
    let _ = writeln!(
        md,
        "| rigid (long-lag limit) | {} |",
        (0..5)
            .map(|i| format!("{:.5}", r.rigid[i].value))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(
        md,
        "\nThe inertial run over the same windows (its short lags carry the fluid's memory as well):\n"
    );
    let _ = writeln!(md, "| window (steps) | {} |", DIFFUSION.join(" | "));
    let _ = writeln!(md, "|---|---|---|---|---|---|");
    for (w, win) in r.windows.iter().enumerate() {
        let cells: Vec<String> = (0..5).map(|i| fmt_est(inr.d[w][i], 5)).collect();
        let _ = writeln!(md, "| {}–{} | {} |", win.0, win.1, cells.join(" | "));
    }
    let _ = writeln!(md);
    for (k, (name, row)) in [("Stokes limit (ρ = 0)", st), ("inertial (ρ = 0.3)", inr)]
        .into_iter()
        .enumerate()
    {
        let list: Vec<String> = (0..5)
            .map(|i| {
                format!(
                    "{} {}",
                    DIFFUSION[i].split(' ').next().unwrap_or(""),
                    fmt_est(row.d[pl[i]][i].ratio(r.rigid[i].value), 3)
                )
            })
            .collect();
        verdicts.push((
            Some(worst[k] < 3.0),
            format!(
                "Brownian rod, {name}, {} steps: D / (kT × rigid-body mobility, same box) = {} (within {:.1} σ).",
                row.steps,
                list.join(", "),
                worst[k]
            ),
        ));
    }
}

/// The Stokes-limit Brownian rod on the GPU backend (its own seed) against
/// the same rigid reference as the CPU run, and against the CPU run itself.
fn row_gpu(
    md: &mut String,
    verdicts: &mut Vec<Verdict>,
    r: &RodReference,
    cpu: &BrownianRow,
    gpu: &BrownianRow,
    adapter: &str,
) {
    let pl = plateau(r);
    let _ = writeln!(md, "### 6. The Brownian rod on the GPU backend\n");
    let _ = writeln!(
        md,
        "The Stokes-limit run of row 3 on the f32 GPU backend ({adapter}), {} steps with its own seed (so its \
         errors are independent of the CPU run's), the same windows and {} blocks. The GPU draws its noise in \
         its solve kernel from the same Philox stream as the CPU; the two runs' seeds differ here on purpose, so \
         the comparison is of statistics, not of trajectories (those are compared step by step in the GPU \
         tests). Wall time {:.0} s against the CPU run's {:.0} s.\n",
        gpu.steps, gpu.blocks, gpu.wall_s, cpu.wall_s
    );
    let _ = writeln!(
        md,
        "| coefficient | kT⟨N⟩, rigid | window | GPU | GPU / rigid | CPU / rigid | GPU − CPU (σ) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    let (mut worst_ref, mut worst_cpu) = (0.0f64, 0.0f64);
    let mut list = Vec::new();
    for i in 0..5 {
        let w = pl[i];
        let refv = r.rigid[i];
        let (g, c) = (gpu.d[w][i], cpu.d[w][i]);
        worst_ref = worst_ref.max(g.sigmas(refv));
        worst_cpu = worst_cpu.max(g.sigmas(c));
        list.push(format!(
            "{} {}",
            DIFFUSION[i].split(' ').next().unwrap_or(""),
            fmt_est(g.ratio(refv.value), 3)
        ));
        let _ = writeln!(
            md,
            "| {} | {:.6} ± {:.6} | {}–{} | {} | {} | {} | {:.1} |",
            DIFFUSION[i],
            refv.value,
            refv.err,
            r.windows[w].0,
            r.windows[w].1,
            fmt_est(g, 6),
            fmt_est(g.ratio(refv.value), 3),
            fmt_est(c.ratio(refv.value), 3),
            g.sigmas(c)
        );
    }
    let (eb, et) = (&gpu.energies, &cpu.energies);
    let _ = writeln!(
        md,
        "\nLargest deviation of the GPU run from the rigid reference: {worst_ref:.1} combined standard errors; from \
         the CPU run: {worst_cpu:.1}. The root-mean-square bend and twist angle per segment: GPU {:.5} and {:.5} \
         rad, CPU {:.5} and {:.5} rad; the modes' midpoint energies / (kT/2), GPU bend {} and twist {}, CPU {} \
         and {}.\n",
        gpu.rms_angle.0,
        gpu.rms_angle.1,
        cpu.rms_angle.0,
        cpu.rms_angle.1,
        eb.range_bend(),
        eb.range_twist(),
        et.range_bend(),
        et.range_twist()
    );
    verdicts.push((
        Some(worst_ref < 3.0 && worst_cpu < 3.0),
        format!(
            "Brownian rod on the GPU backend (Stokes limit, {} steps, {adapter}): D / (kT × rigid-body mobility) = {} \
             (within {worst_ref:.1} σ of the reference, {worst_cpu:.1} σ of the CPU run).",
            gpu.steps,
            list.join(", ")
        ),
    ));
}

fn row_modes(
    md: &mut String,
    verdicts: &mut Vec<Verdict>,
    r: &RodReference,
    st: &BrownianRow,
    lm: &BrownianRow,
    inr: &BrownianRow,
) {
    let b = &st.bath;
    let (e, el, ei) = (&st.energies, &lm.energies, &inr.energies);
    let _ = writeln!(
        md,
        "### 4. Equipartition of the rod's bending and twisting modes\n"
    );
    let _ = writeln!(
        md,
        "The rod of row 3 in the Stokes limit at kT = {} (row 3's run, {} steps, after its first 2%): the \
         strains Ω_i − Ω0_i ((46)–(48): i = 1, 2 bend, 3 twist) at \
         the {} half points (src/rod/elastic.rs, `curvature_strains`) projected on the orthonormal cosine modes \
         φ_n(j) = √((2 − δ_n0)/J) cos(πn(j + ½)/J), n = 0…{}. The bend and twist energy ½Δs Σ_i a_i Σ_j Ω_i(j)² is \
         ½Δs Σ_i a_i Σ_n c_(i,n)² exactly, so in the harmonic limit each mode holds kT/2 (the Gibbs–Boltzmann \
         distribution, which the overdamped scheme samples: S. Delong et al., J. Chem. Phys. 140, 134110 (2014), \
         lit25 §3). Harmonic here: kTΔs/a1 = {:.1e} and kTΔs/a3 = {:.1e}; the run's root-mean-square angle per \
         segment is {:.3} rad in bend (each of Ω1, Ω2) and {:.3} rad in twist. Bend: Ω1 and Ω2 averaged. \
         *Plain*: ⟨½Δs a c²⟩/(kT/2). *EM*: the same for the linearised rod of row 3 under the step's \
         Euler–Maruyama update, whose stationary covariance C = ACAᵀ + 2kTΔtM over-fluctuates each of its \
         eigenmodes by 1/(1 − λΔt/2) (a derivation). *Midpoint*: ⟨½Δs a ½(c_n² + c_n c_(n+1))⟩/(kT/2) (c_n and \
         c_(n+1) at successive steps), whose expectation is exactly kT/2 for the linearised rod at any stable Δt \
         (a derivation: with M = LLᵀ, S = LᵀKL and y = L⁻¹q, the stationary C_y = 2kT[S(2 − ΔtS)]⁻¹, and \
         ½(C_y + ½(AC_y + C_yA)) = kT S⁻¹; in the model above |E_mid/(kT/2) − 1| ≤ {:.0e}). *LM*: the plain \
         average of a second Stokes-limit run under `thermal.integrator = \"leimkuhler-matthews\"` ({} steps, its \
         own seed), whose step adds ½(ξ_n + ξ_(n+1)): for the linearised rod each eigenmode of S then has the \
         variance s²/(2(1 − a)) = kT/λ exactly (a = 1 − λΔt, s² = 2kTΔt; a derivation), so it should read 1 with \
         no estimator. The linear model holds M fixed; the runs' M moves with the rod, and the drift kT ∂·M is \
         what keeps the distribution Gibbs–Boltzmann then, so these columns test the drift as well. The \
         inertial run (row 3, kT = {}) has no drift; its values are for comparison, without a discrete \
         prediction (Crank–Nicolson with the explicit rod).\n",
        b.kt,
        st.steps,
        b.points - 1,
        b.points - 2,
        b.kt * b.ds() / b.bend,
        b.kt * b.ds() / b.twist,
        st.rms_angle.0,
        st.rms_angle.1,
        r.worst_mid.max(1e-16),
        lm.steps,
        inr.bath.kt
    );
    let _ = writeln!(
        md,
        "| n | bend plain | bend EM | bend midpoint | bend LM | twist plain | twist EM | twist midpoint | twist LM | inertial bend plain, midpoint | inertial twist plain, midpoint |"
    );
    let _ = writeln!(md, "|---:|---|---:|---|---|---|---:|---|---|---|---|");
    let one = Est {
        value: 1.0,
        err: 0.0,
    };
    let exact = |v: f64| Est { value: v, err: 0.0 };
    let (mut worst_mid, mut worst_em, mut worst_lm) = (0.0f64, 0.0f64, 0.0f64);
    for n in 0..e.bend.len() {
        let (pb, pt) = (exact(r.model_bend[n]), exact(r.model_twist[n]));
        worst_mid = worst_mid
            .max(e.bend_mid[n].sigmas(one))
            .max(e.twist_mid[n].sigmas(one));
        worst_em = worst_em
            .max(e.bend[n].sigmas(pb))
            .max(e.twist[n].sigmas(pt));
        worst_lm = worst_lm
            .max(el.bend[n].sigmas(one))
            .max(el.twist[n].sigmas(one));
        let _ = writeln!(
            md,
            "| {n} | {} | {:.4} | {} | {} | {} | {:.4} | {} | {} | {}, {} | {}, {} |",
            fmt_est(e.bend[n], 4),
            r.model_bend[n],
            fmt_est(e.bend_mid[n], 4),
            fmt_est(el.bend[n], 4),
            fmt_est(e.twist[n], 4),
            r.model_twist[n],
            fmt_est(e.twist_mid[n], 4),
            fmt_est(el.twist[n], 4),
            fmt_est(ei.bend[n], 3),
            fmt_est(ei.bend_mid[n], 3),
            fmt_est(ei.twist[n], 3),
            fmt_est(ei.twist_mid[n], 3)
        );
    }
    let range = |v: &[Est]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x.value), b.max(x.value))
            })
    };
    let (m0, m1) = range(&[e.bend_mid.clone(), e.twist_mid.clone()].concat());
    let (l0, l1) = range(&[el.bend.clone(), el.twist.clone()].concat());
    let _ = writeln!(
        md,
        "\nLargest deviation of the midpoint energies from kT/2: {worst_mid:.1} σ; of the plain ones from the \
         EM prediction: {worst_em:.1} σ; of the Leimkuhler–Matthews run's plain ones from kT/2: {worst_lm:.1} σ. \
         Wall time of the LM run {:.0} s for {} steps ({:.2} ms a step) against the EM run's {:.0} s for {} \
         ({:.2} ms); an LM step makes 4 solves, an EM step 3.\n",
        lm.wall_s,
        lm.steps,
        1e3 * lm.wall_s / lm.steps as f64,
        st.wall_s,
        st.steps,
        1e3 * st.wall_s / st.steps as f64
    );
    verdicts.push((
        Some(worst_mid < 3.0 && worst_em < 3.0 && worst_lm < 3.0),
        format!(
            "Rod equipartition (Stokes limit, kT = {}, {} bend and {} twist modes): Euler–Maruyama's midpoint energies \
             {m0:.3}–{m1:.3} of kT/2 (within {worst_mid:.1} σ), its plain averages follow the predicted excess of up \
             to {:.0}% (within {worst_em:.1} σ); Leimkuhler–Matthews's plain averages {l0:.3}–{l1:.3} (within \
             {worst_lm:.1} σ of 1).",
            b.kt,
            e.bend.len(),
            e.twist.len(),
            100.0 * (r.model_bend.iter().chain(&r.model_twist).fold(0.0f64, |a, v| a.max(*v)) - 1.0),
        ),
    ));
}

/// The box ladder's table, the filament radius and the RFT table of one
/// helix; returns |B| in an unbounded fluid and ours / RFT for B with each
/// coefficient set and radius.
fn ladder_tables(
    md: &mut String,
    hx: &HelixLadder,
    boxes: bool,
) -> (f64, Vec<(String, f64, f64)>, f64) {
    let lt = (2.0 * PI * hx.radius).hypot(hx.pitch);
    let theta = (2.0 * PI * hx.radius).atan2(hx.pitch);
    let contour = hx.points as f64 * hx.ds;
    let axial = hx.pitch * hx.turns;
    let (mut ainf, mut binf, mut dinf) = (f64::NAN, f64::NAN, f64::NAN);
    if boxes {
        let _ = writeln!(
            md,
            "| grid | box / axial length | A (phase 0; π/4) | B | D | flux r < R | flux r < 2R | flux, whole section |"
        );
        let _ = writeln!(md, "|---|---:|---|---|---|---:|---:|---:|");
        for (a, q) in &hx.boxes {
            let _ = writeln!(
                md,
                "| {}³ | {:.2} | {}; {} | {}; {} | {}; {} | {} | {} | {:.1e} |",
                a.cells,
                a.cells as f64 * hx.h / axial,
                sig(a.a),
                sig(q.a),
                sig(a.b),
                sig(q.b),
                sig(a.d),
                sig(q.d),
                sig(a.flux[0]),
                sig(a.flux[1]),
                a.flux[2]
            );
        }
        let (rinf, _) = helix_unbounded(&hx.boxes);
        (ainf, binf, dinf) = (rinf[2][2], rinf[2][5], rinf[5][5]);
        let _ = writeln!(
            md,
            "| ∞ (N ∝ 1/box through the two largest grids) | | {} | {} | {} | | | |\n",
            sig(ainf),
            sig(binf),
            sig(dinf)
        );
        if hx.boxes.len() > 1 {
            let (b0, q0) = &hx.boxes[hx.boxes.len() - 1];
            let (b1, q1) = &hx.boxes[hx.boxes.len() - 2];
            let _ = writeln!(
                md,
                "Between the two largest grids |B| falls by {:.0}% and the flux through r < R changes by {:+.0}%: \
             the box still matters at these sizes. The flux through the helix has the sign of B (the helix pushes \
             the fluid the way the holder's force on it points).\n",
                100.0 * (1.0 - (b0.b + q0.b) / (b1.b + q1.b)),
                100.0 * (b0.flux[0] / b1.flux[0] - 1.0)
            );
        }
    }
    let l_rod = hx.rod_points as f64 * hx.ds;
    let mp: Vec<(f64, f64)> = hx
        .rods
        .iter()
        .map(|r| (r.cells as f64, 1.0 / r.perp))
        .collect();
    let ml: Vec<(f64, f64)> = hx
        .rods
        .iter()
        .map(|r| (r.cells as f64, 1.0 / r.par))
        .collect();
    let (zpi, zli) = (1.0 / extrapolate(&mp), 1.0 / extrapolate(&ml));
    let (a_perp, a_par) = (
        tirado_radius(l_rod, zpi, true),
        tirado_radius(l_rod, zli, false),
    );
    let _ = writeln!(
        md,
        "The filament's own translational radius: the radius of the Tirado–García de la Torre cylinder (lit25 §4, \
         their Table I) with the rigid drag per length of a straight δ rod of the same c = {} and Δs = {:.4}, {} \
         points (L = l·Δs = {:.3}; rigid motion with its torques, as in *Driven rods*): {}; 1/ζ extrapolated in \
         1/box, ζ⊥ = {:.4} and ζ∥ = {:.4}, so a⊥ = {:.3} and a∥ = {:.3} (a true cylinder would give one radius; \
         the δ rod's two differ, so both are used). θ = {:.1}°, Λ = l·Δs = {:.3}, one turn's contour {:.3}; \
         R/a⊥ = {:.1}, λ/a⊥ = {:.1}, ln(2q/a⊥) = {:.2}, ln(2λ/a⊥) = {:.2}.\n",
        hx.c,
        hx.ds,
        hx.rod_points,
        l_rod,
        hx.rods
            .iter()
            .map(|r| format!("{}³ ζ⊥ = {:.4}, ζ∥ = {:.4}", r.cells, r.perp, r.par))
            .collect::<Vec<_>>()
            .join("; "),
        zpi,
        zli,
        a_perp,
        a_par,
        theta.to_degrees(),
        contour,
        lt,
        hx.radius / a_perp,
        hx.pitch / a_perp,
        (0.18 * lt / a_perp).ln(),
        (2.0 * hx.pitch / a_perp).ln()
    );
    let _ = writeln!(
        md,
        "| RFT coefficients | a | ξ⊥ | ξ∥ | A | \\|B\\| | D | ours (∞) / RFT: A, \\|B\\|, D |"
    );
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|---:|---|");
    let mut ratios = Vec::new();
    for (name, a, (xp, xl)) in [
        ("Lighthill", a_perp, lighthill(lt, a_perp)),
        ("Lighthill", a_par, lighthill(lt, a_par)),
        ("Gray & Hancock", a_perp, gray_hancock(hx.pitch, a_perp)),
        ("Gray & Hancock", a_par, gray_hancock(hx.pitch, a_par)),
    ] {
        let (ra, rb, rd) = rft(xp, xl, contour, hx.radius, theta);
        let valid = xp > 0.0 && xl > 0.0;
        let theirs = if boxes {
            format!("{:.3}, {:.3}, {:.3}", ainf / ra, binf.abs() / rb, dinf / rd)
        } else {
            "–".to_string()
        };
        ratios.push((name.to_string(), a, if valid { rb } else { f64::NAN }));
        if valid {
            let _ = writeln!(
                md,
                "| {name} | {a:.3} | {xp:.4} | {xl:.4} | {} | {} | {} | {theirs} |",
                sig(ra),
                sig(rb),
                sig(rd)
            );
        } else {
            let _ = writeln!(
                md,
                "| {name} | {a:.3} | {xp:.4} | {xl:.4} | – | – | – | – (a log argument below 1: not slender enough for these coefficients) |"
            );
        }
    }
    let _ = writeln!(md);
    (binf.abs(), ratios, a_perp)
}

/// The grid-0 conditioning sentence of a ladder.
fn conditioning_text(hx: &HelixLadder) -> (String, f64) {
    let b0 = &hx.boxes[0].0;
    match b0.conditioning {
        Some((lo, hi, b4)) => (
            format!(
                "on {}³ the grand mobility's eigenvalues span {:.1e}, and leaving out the load patterns the fluid \
                 moves less than 1e-4 of the most (regularisation ε = 1e-4) moves B from {} to {}",
                b0.cells,
                hi / lo,
                sig(b0.b),
                sig(b4)
            ),
            lo,
        ),
        None => (String::new(), f64::NAN),
    }
}

fn row_flagellum(md: &mut String, verdicts: &mut Vec<Verdict>, fl: &FlagellumRow, sl: &SlenderRow) {
    let lf = &fl.ladder;
    let hx = &sl.ladder;
    let _ = writeln!(
        md,
        "### 5. Flagellum thrust against resistive-force theory\n"
    );
    let _ = writeln!(
        md,
        "A helix turned rigidly about its axis at rate ω with no translation (a held propeller): the holder \
         supplies the axial force F = Bω and the torque N = Dω (lit25 §5; E. M. Purcell, PNAS 94, 11307 (1997), \
         Fig. 1: F = Av + Bω, N = Cv + Dω). Resistive-force theory (lit25 §5, derived there and matching two \
         public codes): A = Λ(ξ∥cos²θ + ξ⊥sin²θ), |B| = ΛR sinθ cosθ (ξ⊥ − ξ∥), D = ΛR²(ξ∥sin²θ + ξ⊥cos²θ), θ \
         the angle between the tangent and the axis (tan θ = 2πR/λ), Λ = l·Δs the loaded contour length (each \
         point spreads Δs). Coefficients, as coded in lit25 §5: **Lighthill** (1976) ξ⊥ = 4πμ/(ln(2q/a) + ½), \
         ξ∥ = 2πμ/ln(2q/a), 2q = 0.18 × the contour length of one turn; **Gray & Hancock** ξ⊥ = 4πμ/(ln(2λ/a) + \
         ½), ξ∥ = 2πμ/(ln(2λ/a) − ½) (Caldag & Yesilyurt's form, a the filament radius), with a the δ \
         filament's own translational radius. *Rigid resistance*: R = Σᵀ M⁺ Σ of the helix's δ points (6l \
         steady solves a grid), B = R(F_z, Ω_z), A = R(F_z, V_z), D = R(N_z, Ω_z) about a point of the axis, at \
         the helix's starting phase and turned by π/4 (a periodic box is not axisymmetric); *unbounded*: the \
         mobility N = R⁻¹ (mean of the two phases) is linear in 1/box up to O(box⁻³) (a force's periodic \
         images move the body uniformly by ∝ F/(μ·box), the next lattice term is ∝ box⁻³: H. Hasimoto, J. \
         Fluid Mech. 5, 317 (1959)), so N is extrapolated through the two largest grids and inverted. *Held*: \
         the helix with a clamp at every point (`[[rod.clamp]]`, position and triad) whose targets turn rigidly \
         about the axis, moved through the session before each step; the clamps' summed force and torque over \
         the last 5% of the steps (k, k_θ: three quarters of the explicit limit 2/(Δt λ_max) of the points' \
         collective modes, or 0.9 of the scene's one-point limit). *Flux*: the volume flux per unit ω through \
         the disc r < R and r < 2R about the axis and through the whole cross-section, in the plane through the \
         helix's middle (no literature value was found for it; the whole cross-section carries none, to \
         round-off: with the mean flow held at zero a periodic box has no net flux, so what the helix pumps \
         through itself returns outside it).\n"
    );
    let _ = writeln!(md, "#### The built-in `flagellum` scene\n");
    let ratio = fl.force / fl.rigid_end.b;
    let ratio_t = fl.torque / fl.rigid_end.d;
    let held = &fl.held;
    let ratio_h = held.force / fl.held_rigid.b;
    let _ = writeln!(
        md,
        "`flagellum` as shipped: a helix of R = {} cm, λ = {} cm, {} turns, {} points (Δs = {:.4} cm = {:.3} c, \
         c = h = {} cm), bend and twist moduli {}, μ = 1 P, Stokes limit, {}³ box of {} cm, its first point held \
         by a motor clamp turning at ω = {} rad/s about the helix axis (`spin_axis`, `spin_center`: the base \
         point rides the circle about the axis; the axis through X₀ + R D¹₀ passes {:.1e} cm from the scene's \
         spin_center), run to t = {} s (Δt = {} s; {}). The clamp's axial force (`clamp0_fz`) and its torque \
         about the axis (`clamp0_tz` + (X₀ − A) × F) over the last fifth of the run; the held helix over {} \
         steps; the rigid resistance of the same helix in the same box at each run's last phase:\n",
        lf.radius,
        lf.pitch,
        lf.turns,
        lf.points,
        lf.ds,
        lf.ds / lf.c,
        lf.c,
        fl.bend,
        fl.cells,
        fl.box_len,
        fl.spin,
        fl.axis_offset,
        fl.end,
        fl.dt,
        fl.status,
        held.steps
    );
    let _ = writeln!(
        md,
        "| per unit ω | motor run (clamp columns) | held at every point | rigid resistance | motor / rigid | held / rigid |"
    );
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|");
    let _ = writeln!(
        md,
        "| axial force (dyne·s) | {} (last fifth {} … {}; at half the run {}) | {} | {} | {:.4} | {:.4} |",
        sig(fl.force),
        sig(fl.force_range.0),
        sig(fl.force_range.1),
        sig(fl.force_half),
        sig(held.force),
        sig(fl.rigid_end.b),
        ratio,
        ratio_h
    );
    let _ = writeln!(
        md,
        "| torque about the axis (dyne·cm·s) | {} | {} | {} | {:.4} | {:.4} |\n",
        sig(fl.torque),
        sig(held.torque),
        sig(fl.rigid_end.d),
        ratio_t,
        held.torque / fl.held_rigid.d
    );
    let (cond, _) = conditioning_text(lf);
    let lf_len = lf.points as f64 * lf.ds;
    let mut ph: Vec<(f64, &HelixBox)> = vec![(0.0, &lf.boxes[0].0), (0.25 * PI, &lf.boxes[0].1)];
    ph.extend(fl.phases.iter().map(|(p, b)| (*p, b)));
    ph.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (bmin, bmax) = ph
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, x)| {
            (a.min(x.b), b.max(x.b))
        });
    let (dmin, dmax) = ph
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, x)| {
            (a.min(x.d), b.max(x.d))
        });
    let _ = writeln!(
        md,
        "The rigid resistance of this helix in this box depends strongly on where it sits on the grid: turned \
         about its axis by the phases below, its thrust B ranges over [{}, {}] (a factor {:.1}) while its torque \
         D stays within [{}, {}]:\n",
        sig(bmin),
        sig(bmax),
        bmin / bmax,
        sig(dmin),
        sig(dmax)
    );
    let _ = writeln!(
        md,
        "| phase (rad) | {} |",
        ph.iter()
            .map(|(p, _)| format!("{p:.3}"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(md, "|---|{}", "---:|".repeat(ph.len()));
    let _ = writeln!(
        md,
        "| B (dyne·s) | {} |",
        ph.iter()
            .map(|(_, b)| sig(b.b))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(
        md,
        "| D (dyne·cm·s) | {} |\n",
        ph.iter()
            .map(|(_, b)| sig(b.d))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(
        md,
        "The helix's radius is R = {:.0}h and its kernel reaches 2c = {:.1}R from each point; the thrust is the \
         small difference of two drags (ξ⊥ − ξ∥), so it depends on where the helix sits on the grid (the phases \
         above) while the torque hardly does ({}). Held rigidly at every point, the helix carries {:.3} of the \
         rigid resistance's thrust at its last phase (its loads build over the run's steps rather than being \
         solved for). Turned by its motor at one point, the elastic helix carries {:.3} of it, {:.0}% more than \
         held: the shipped helix deforms under its drag (at the end its points lie {} cm from the axis on \
         average, it spans {} cm along the axis, {} at the start, its free end lags {:.2} rad behind a rigid \
         turn; ζ⊥ωL⁴/A = {:.0} with ζ⊥ the filament's drag per length below and L = {:.2} cm). Resistive-force \
         theory for this helix, with its filament's own radius (a shape the local theory hardly fits: R/a ≈ \
         1):\n",
        lf.radius / lf.h,
        2.0 * lf.c / lf.radius,
        cond,
        ratio_h,
        ratio,
        100.0 * ((fl.force / held.force) - 1.0),
        sig(fl.end_radius),
        sig(fl.end_extent),
        sig(lf.pitch * lf.turns),
        fl.tip_lag,
        fl.zeta_perp * fl.spin * lf_len.powi(4) / fl.bend,
        lf_len
    );
    let (_, rf, af) = ladder_tables(md, lf, false);
    let run_rft: Vec<String> = rf
        .iter()
        .filter(|r| r.2.is_finite())
        .map(|(n, a, rb)| format!("{n} (a = {a:.3}) {:.2}", fl.force.abs() / rb))
        .collect();
    let _ = writeln!(
        md,
        "The motor run's thrust |F_z|/ω = {} (in its {} cm box, the periodic images change a helix's thrust by tens of \
         percent at this box size, see the slender helix) over these: {}. The shipped scene measures its own δ helix's clamp \
         force and motor torque, not a thrust to set against resistive-force theory; the slender helix below \
         does that.\n",
        sig(fl.force.abs()),
        fl.box_len,
        run_rft.join(", ")
    );
    let _ = writeln!(md, "#### A slender helix\n");
    let (cond_s, _) = conditioning_text(hx);
    let sh = &sl.held;
    let ratio_s = sh.force / sl.held_rigid.b;
    let _ = writeln!(
        md,
        "The shipped flagellum's filament is also fat against its helix (R/a⊥ = {:.1}), so resistive-force \
         theory's local drag hardly applies to it. A slenderer helix, R = {}, λ = {}, {} turn, {} points \
         (Δs = {:.4} ≈ c = h = 1), μ = 1: {}. Held at every point and turned a quarter turn in {} steps \
         (Δt = {}) on {}³, its clamps carry {} ω of axial force against the rigid resistance's {} ω at that \
         phase (ratio {:.4}), and {} ω of torque against {} ω.\n",
        lf.radius / af,
        hx.radius,
        hx.pitch,
        hx.turns,
        hx.points,
        hx.ds,
        cond_s,
        sh.steps,
        sh.dt,
        hx.boxes[0].0.cells,
        sig(sh.force),
        sig(sl.held_rigid.b),
        ratio_s,
        sig(sh.torque),
        sig(sl.held_rigid.d)
    );
    let (bs, rs, _) = ladder_tables(md, hx, true);
    let _ = writeln!(
        md,
        "Caveats (lit25 §5): Lighthill's coefficients were fitted for force-free swimming without a load, and a \
         held helix is the infinite-load limit, where they are least accurate (Htet & Lauga, \"Load-dependent \
         resistive-force theory for helical filaments\", arXiv 2503.20520, abstract); resistive-force theory \
         leaves out the hydrodynamic interaction between distant parts of the filament, which the rotating, \
         non-translating helices of Rodenborn, Chen, Swinney, Liu & Zhang (PNAS 2013) were built to measure \
         (their numbers were not reachable); neither filament here is slender (ln(2q/a) of order 1–2), so the \
         local coefficients themselves are rough; and the δ rod's points also turn (W_k = Ω), a rotational drag \
         resistive-force theory does not have, which adds to D rather than to B.\n"
    );
    verdicts.push((
        Some((ratio_s - 1.0).abs() < 0.02),
        format!(
            "A slender helix (Δs = c) held at every point and turned about its axis ({}³, {} steps): clamp axial \
             force / rigid resistance at the same phase = {:.4}.",
            hx.boxes[0].0.cells, sh.steps, ratio_s
        ),
    ));
    verdicts.push((
        None,
        format!(
            "flagellum (built-in scene, motor about the helix axis, {}³, to t = {} s, {}): clamp thrust |F_z|/ω = {} \
             and motor torque {} per unit ω; the same helix held rigidly at every point {}; its rigid resistance B \
             ranges over [{}, {}] with its phase on the grid (R = {:.0}h, Δs = {:.2} c): the thrust is not resolved \
             at this size, the torque is (D within [{}, {}]).",
            fl.cells,
            fl.end,
            fl.status,
            sig(fl.force.abs()),
            sig(fl.torque),
            sig(held.force.abs()),
            sig(bmin),
            sig(bmax),
            lf.radius / lf.h,
            lf.ds / lf.c,
            sig(dmin),
            sig(dmax)
        ),
    ));
    let fmt_r = |ours: f64, r: &[(String, f64, f64)]| {
        r.iter()
            .map(|(n, a, rb)| {
                format!(
                    "{n} (a = {a:.3}) {}",
                    if rb.is_finite() {
                        format!("{:.3}", ours / rb)
                    } else {
                        "–".into()
                    }
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    verdicts.push((
        None,
        format!(
            "Slender helix (R = {}, λ = {}, Δs = c) turned about its axis, rigid resistance for an unbounded fluid: \
             thrust |B| = {} per unit ω; ours / resistive-force theory {}.",
            hx.radius,
            hx.pitch,
            sig(bs),
            fmt_r(bs, &rs)
        ),
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// For one Ornstein–Uhlenbeck mode under Euler–Maruyama the plain
    /// variance is 2kT/(k(2 − a)), a = λΔt, and the midpoint estimator
    /// ½(⟨x²⟩ + ⟨x_n x_{n+1}⟩) is kT/k exactly.
    #[test]
    fn euler_maruyama_midpoint_estimator_is_exact_for_a_linear_mode() {
        let (m, k, dt, kt) = (0.3, 2.0, 0.5, 1.7);
        let lin = LinearRod::new(&[vec![m]], &[vec![k]], dt, kt);
        let a = m * k * dt;
        let var = lin.variance(&[1.0]);
        assert!(
            (var - 2.0 * kt / (k * (2.0 - a))).abs() < 1e-12 * var,
            "{var}"
        );
        let mid = 0.5 * (var + lin.lag_one(&[1.0]));
        assert!((mid - kt / k).abs() < 1e-12, "{mid}");
        // Its MSD tends to 2⟨x²⟩ at long lags.
        let msd = lin.msd(&[vec![1.0]], 200);
        assert!((msd[0][199] - 2.0 * var).abs() < 1e-9);
    }

    #[test]
    fn cosine_modes_are_orthonormal() {
        let b = cosine_modes(6);
        for (i, p) in b.iter().enumerate() {
            for (j, q) in b.iter().enumerate() {
                let dot: f64 = p.iter().zip(q).map(|(a, b)| a * b).sum();
                assert!(
                    (dot - f64::from(u8::from(i == j))).abs() < 1e-12,
                    "{i} {j} {dot}"
                );
            }
        }
    }

    /// The Tirado–García de la Torre inversion recovers the radius that
    /// made the drag.
    #[test]
    fn tirado_radius_inverts_the_cylinder_drag() {
        for a in [0.2, 0.6, 1.5] {
            let (perp, par) = crate::open_rods::cylinder_drag(17.0, a, 1.0);
            assert!((tirado_radius(17.0, perp, true) - a).abs() < 1e-9 * a);
            assert!((tirado_radius(17.0, par, false) - a).abs() < 1e-9 * a);
        }
    }

    /// RFT: no thrust when ξ⊥ = ξ∥; A and D of a helix wound flat
    /// (θ = π/2) are those of a ring moving along its axis and turning
    /// about it.
    #[test]
    fn resistive_force_theory_limits() {
        let (a, b, d) = rft(2.0, 2.0, 10.0, 1.5, 0.7);
        assert!(b.abs() < 1e-12 && (a - 20.0).abs() < 1e-12 && (d - 45.0).abs() < 1e-12);
        let (a, _, d) = rft(3.0, 1.0, 10.0, 2.0, 0.5 * PI);
        assert!((a - 30.0).abs() < 1e-9 && (d - 40.0).abs() < 1e-9);
    }

    /// A single point is its own rigid body: about the point, N = M.
    #[test]
    fn rigid_mobility_of_one_point_is_its_grand_mobility() {
        let x = [DVec3::new(8.3, 7.9, 8.1)];
        let m = grand_mobility(Grid::new(16, 16.0), 1.0, &x, 1.0, 1.0).unwrap();
        let r = rigid(&m, &x, x[0]).unwrap();
        for i in 0..6 {
            for j in 0..6 {
                let want = 0.5 * (m[i][j] + m[j][i]);
                assert!((r.mobility[i][j] - want).abs() < 1e-8 * m[0][0], "{i} {j}");
            }
        }
    }
}
