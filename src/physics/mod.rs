//! Pure physics: no I/O, no async, no database types.
//!
//! The pipeline, one module a stage: vortex profile → encounter geometry and
//! relative wind → aerodynamic loads → vehicle response → criterion (D).
//! Beside it, the quasi-static RTRI detailed equation.

pub mod coefficients;
pub mod response;
pub mod rolling_stock;
pub mod vehicle;

/// Version of the physical model; recorded with every result.
pub const MODEL_VERSION: &str = "tornado-guard-physics/0.1.0";
