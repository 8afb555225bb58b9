//! The Lagrangian side: a closed Kirchhoff rod with triads (f64, glam).
//! Knows nothing of grids. Equation numbers are the paper's.
//!
//! Triads are stored as `DMat3` whose columns are D¹, D², D³
//! (`x_axis = D¹`, `y_axis = D²`, `z_axis = D³`), so Σ_α D^α_{k+1}(D^α_k)^T
//! of (40) is `triad[k+1] * triad[k].transpose()`.

pub mod elastic;
pub mod shapes;
pub mod topology;

use glam::{DMat3, DVec3};

pub use elastic::Loads;
pub use shapes::TwistedRing;

/// Elastic moduli of (7)-(8): bend a1, a2, twist a3, shear b1, b2, stretch b3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub a1: f64,
    pub a2: f64,
    pub a3: f64,
    pub b1: f64,
    pub b2: f64,
    pub b3: f64,
}

impl Material {
    /// An isotropic rod as in the paper: a1 = a2 = bend, b1 = b2 = shear, b3 = stretch.
    pub fn isotropic(bend: f64, twist: f64, shear: f64, stretch: f64) -> Self {
        Material {
            a1: bend,
            a2: bend,
            a3: twist,
            b1: shear,
            b2: shear,
            b3: stretch,
        }
    }
}

/// A closed rod: l points, indices mod l.
#[derive(Clone, Debug, PartialEq)]
pub struct Rod {
    /// X_k, unwrapped.
    pub x: Vec<DVec3>,
    /// Columns D¹_k, D²_k, D³_k.
    pub triad: Vec<DMat3>,
    /// Δs = unstressed length / l.
    pub ds: f64,
    pub material: Material,
}
