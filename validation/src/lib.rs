//! The harness that writes VALIDATION.md: every row reruns a scene or a
//! steady solve with the current ibrod and states the literature value
//! beside ours. It is a workspace member of its own so the product carries
//! none of its runs or prose; `report` is what its sections share.
//!
//! - `budget`: how large each study is, full or smoke;
//! - `validate`: the whole report (Michell, Figures 3–9, lengths,
//!   convergence) and `--section` regeneration;
//! - `crossings`, `table4`, `placement`: why Figures 6/9 and Table 4
//!   differ from the paper;
//! - `open_rods`, `driven`: drags, twist relaxation, settling;
//!   `whirling`: the twirling→whirling transition from growth rates;
//!   `flexible_u`: the weakly flexible U predicted from the model itself;
//!   `twist_modes`: the twist relaxation resolved into the rod's own modes;
//!   `line_drag`: the δ line's own radius for each motion;
//! - `contact`: steric contact on the cases that cross without it;
//! - `microscale`: the Stokes limit and thermal fluctuations (issue #25).
//! - `numeric`: the symmetric eigensolver and bisection the studies share.
//! - `dna_ring`, `ring_mc`: the DNA minicircle's twist and writhe against a
//!   Monte Carlo of the same discrete energy.

pub mod budget;
pub mod contact;
pub mod crossings;
pub mod dna_ring;
pub mod driven;
pub mod flexible_u;
pub mod line_drag;
pub mod microscale;
pub mod numeric;
pub mod open_rods;
pub mod placement;
pub mod report;
pub mod ring_mc;
pub mod table4;
pub mod twist_modes;
pub mod validate;
pub mod whirling;
