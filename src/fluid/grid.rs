//! The periodic grid and the fields on it.
//!
//! Storage layout, used everywhere (CPU and GPU): x-fastest,
//! `index(i, j, k) = i + N * (j + N * k)`, node (i, j, k) at (i h, j h, k h).
//! Velocity is collocated; vector fields are stored as three scalar fields.

/// The periodic cube: N nodes per direction, edge L, h = L / N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub n: usize,
    pub length: f64,
}

impl Grid {
    pub fn new(n: usize, length: f64) -> Self {
        Grid { n, length }
    }
    pub fn h(&self) -> f64 {
        self.length / self.n as f64
    }
    pub fn len(&self) -> usize {
        self.n * self.n * self.n
    }
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// x-fastest linear index; arguments are taken mod N.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        let n = self.n;
        (i % n) + n * ((j % n) + n * (k % n))
    }
}

/// Physical and numerical parameters of the fluid solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidParams {
    pub grid: Grid,
    /// ρ
    pub density: f64,
    /// μ
    pub viscosity: f64,
    /// Δt
    pub dt: f64,
    /// The form of ρ (u·∇) u in (57).
    pub advection: crate::fluid::Advection,
}

/// A collocated vector field as three scalar fields in the grid layout.
#[derive(Clone, Debug, PartialEq)]
pub struct VectorField {
    pub c: [Vec<f64>; 3],
}

impl VectorField {
    pub fn zeros(grid: &Grid) -> Self {
        VectorField {
            c: [
                vec![0.0; grid.len()],
                vec![0.0; grid.len()],
                vec![0.0; grid.len()],
            ],
        }
    }
}
