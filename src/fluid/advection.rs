//! Which difference form the nonlinear term ρ (u·∇) u of (57) takes.
//!
//! The paper's is upwind (docs/numerics.md §6): first order in h, with a
//! numerical viscosity of about ρ|u|h/2. Central differences (G⁰ of the
//! paper) are second order but not dissipative; `off` drops the term (Stokes
//! flow with the ρ ∂u/∂t of (57) kept), for rods in creeping flow. The two
//! alternatives exist so a study can measure what the upwind form costs in
//! accuracy, and so creeping-flow scenes skip a term they do not need.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Advection {
    /// u_α G±_α u with G+ (55) where u_α < 0 and G- (56) where u_α > 0: the paper's.
    #[default]
    #[serde(rename = "upwind")]
    Upwind,
    /// u_α G⁰_α u, the central difference of the paper's G⁰.
    #[serde(rename = "central")]
    Central,
    /// No u·∇u term.
    #[serde(rename = "off")]
    Off,
}

impl Advection {
    pub const NAMES: &'static str = "\"upwind\" (the paper's), \"central\" or \"off\"";

    pub fn is_upwind(&self) -> bool {
        *self == Advection::Upwind
    }

    pub fn name(&self) -> &'static str {
        match self {
            Advection::Upwind => "upwind",
            Advection::Central => "central",
            Advection::Off => "off",
        }
    }

    /// The code the GPU kernels switch on (rhs_terms.wgsl.inc).
    pub fn gpu_code(&self) -> u32 {
        match self {
            Advection::Upwind => 0,
            Advection::Central => 1,
            Advection::Off => 2,
        }
    }

    /// The form a scene key names, or None.
    pub fn parse(s: &str) -> Option<Advection> {
        [Advection::Upwind, Advection::Central, Advection::Off]
            .into_iter()
            .find(|a| a.name() == s)
    }
}
