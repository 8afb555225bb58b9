//! The f64 CPU backend: spread (53), advect and solve (57)-(58),
//! interpolate (59)-(60). The oracle for every GPU kernel.

pub mod coupling;
pub mod spectral;

use crate::fluid::{FluidBackend, FluidSummary, RodCoupling, RodVelocity};
use crate::fluid::{FluidParams, VectorField};
use coupling::{interpolate, spread};
use rayon::prelude::*;
use spectral::{SpectralSolver, build_rhs};

pub struct CpuFluid {
    pub params: FluidParams,
    /// u^n
    pub u: VectorField,
    /// Whether (57) includes the upwind advection term (on by default; off
    /// only to test the linear (Stokes) part on its own).
    pub advection: bool,
    solver: SpectralSolver,
    /// f_b, then (in place) the right-hand side r of (57).
    fb: VectorField,
}

impl CpuFluid {
    pub fn new(params: FluidParams) -> Self {
        let u = VectorField::zeros(&params.grid);
        let fb = VectorField::zeros(&params.grid);
        let solver = SpectralSolver::new(&params);
        CpuFluid {
            params,
            u,
            advection: true,
            solver,
            fb,
        }
    }

    /// The current velocity u^n.
    pub fn velocity(&self) -> &VectorField {
        &self.u
    }

    /// Replaces u^n (initial conditions, checkpoints, tests). The field is
    /// taken as given: it is not projected.
    pub fn set_velocity(&mut self, u: VectorField) -> anyhow::Result<()> {
        let len = self.params.grid.len();
        anyhow::ensure!(
            u.c.iter().all(|c| c.len() == len),
            "velocity components must have N³ = {len} values"
        );
        self.u = u;
        Ok(())
    }

    /// f_b as spread by the last `spread_rods`. `advance` overwrites it
    /// with the right-hand side r of (57), so it is meaningful only between
    /// the two.
    pub fn body_force(&self) -> &VectorField {
        &self.fb
    }

    /// Zeroes f_b and spreads every rod into it, in order.
    pub fn spread_rods(&mut self, rods: &[RodCoupling<'_>]) -> anyhow::Result<()> {
        let plane = self.params.grid.n * self.params.grid.n;
        for c in &mut self.fb.c {
            c.par_chunks_mut(plane).for_each(|p| p.fill(0.0));
        }
        for rod in rods {
            spread(&self.params.grid, rod, &mut self.fb)?;
        }
        Ok(())
    }

    /// u^n → u^{n+1} under the current f_b.
    pub fn advance(&mut self) {
        build_rhs(&self.params, &self.u, &mut self.fb, self.advection);
        self.solver.solve(&mut self.fb, &mut self.u);
    }
}

impl FluidBackend for CpuFluid {
    fn describe(&self) -> String {
        format!("cpu (f64, {} threads)", rayon::current_num_threads())
    }

    fn step(&mut self, rods: &[RodCoupling<'_>], out: &mut Vec<RodVelocity>) -> anyhow::Result<()> {
        self.spread_rods(rods)?;
        self.advance();
        out.resize_with(rods.len(), RodVelocity::default);
        for (rod, o) in rods.iter().zip(out.iter_mut()) {
            interpolate(
                &self.params.grid,
                &self.u,
                rod.positions,
                rod.delta_width,
                o,
            )?;
        }
        Ok(())
    }

    fn download_velocity(&self) -> anyhow::Result<VectorField> {
        Ok(self.u.clone())
    }

    fn upload_velocity(&mut self, v: &VectorField) -> anyhow::Result<()> {
        self.set_velocity(v.clone())
    }

    fn precision(&self) -> crate::fluid::Precision {
        crate::fluid::Precision::F64
    }

    fn bytes_per_step(&self) -> u64 {
        let n = self.params.grid.n as u64;
        let n3 = n * n * n;
        let spec = (n / 2 + 1) * n * n * 16;
        // rhs: read u and f_b, write r (f64); 3 forward and 3 inverse real
        // FFTs, each reading and writing its field and half spectrum once per
        // axis pass; the solve reads and writes the spectra once.
        3 * (3 * 8 * n3) + 3 * 2 * (8 * n3 + 3 * spec) + 3 * 2 * spec
    }

    fn summary(&self) -> FluidSummary {
        let n = self.params.grid.n;
        let plane = n * n;
        let [ux, uy, uz] = &self.u.c;
        // Per-plane partial sums, combined serially: the total is the same
        // however rayon schedules the planes.
        let parts: Vec<(f64, f64)> = ux
            .par_chunks(plane)
            .zip(uy.par_chunks(plane))
            .zip(uz.par_chunks(plane))
            .map(|((x, y), z)| {
                let mut e = 0.0;
                let mut m: f64 = 0.0;
                for i in 0..x.len() {
                    let s = x[i] * x[i] + y[i] * y[i] + z[i] * z[i];
                    e += s;
                    m = m.max(s);
                }
                (e, m)
            })
            .collect();
        let (e, m) = parts
            .iter()
            .fold((0.0, 0.0f64), |(e, m), &(pe, pm)| (e + pe, m.max(pm)));
        FluidSummary {
            kinetic_energy: 0.5 * self.params.density * e * self.params.grid.h().powi(3),
            max_speed: m.sqrt(),
        }
    }
}
