//! The f64 CPU backend.

use super::{FluidParams, VectorField};
use crate::backend::{FluidBackend, FluidSummary, RodCoupling, RodVelocity};

pub struct CpuFluid {
    pub params: FluidParams,
    /// u^n
    pub u: VectorField,
}

impl CpuFluid {
    pub fn new(params: FluidParams) -> Self {
        let u = VectorField::zeros(&params.grid);
        CpuFluid { params, u }
    }
}

impl FluidBackend for CpuFluid {
    fn describe(&self) -> String {
        format!("cpu (f64, {} threads)", rayon::current_num_threads())
    }
    fn step(&mut self, rods: &[RodCoupling<'_>], out: &mut Vec<RodVelocity>) -> anyhow::Result<()> {
        let _ = (rods, out);
        todo!()
    }
    fn summary(&self) -> FluidSummary {
        todo!()
    }
}
