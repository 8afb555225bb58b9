//! The regularised δ of (36): δ_c(x) = c⁻³ φ(x₁/c) φ(x₂/c) φ(x₃/c), 4-point φ.

/// The 4-point φ of (36).
pub fn phi(r: f64) -> f64 {
    let _ = r;
    todo!()
}
