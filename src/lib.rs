//! ibrod: the generalized immersed boundary method for Kirchhoff rods with
//! twist and bend in a viscous incompressible fluid (Lim, Ferent, Wang &
//! Peskin, SIAM J. Sci. Comput. 2008; equation numbers are the paper's).
//!
//! Data flows one way each step: rod loads (CPU, f64) → fluid backend
//! (spread, solve, interpolate) → rod update. See `../shared/DESIGN.md`.

pub mod backend;
pub mod bench;
pub mod checkdt;
pub mod checkpoint;
pub mod converge;
pub mod fluid;
pub mod gpu;
pub mod movie;
pub mod observers;
pub mod output;
pub mod plot;
pub mod render;
pub mod rod;
pub mod scene;
pub mod sim;
pub mod sweep;
pub mod validate;
pub mod vtk;

pub use backend::{FluidBackend, RodCoupling, RodVelocity};
