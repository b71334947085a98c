//! Pure physics: no I/O, no async, no database types.
//!
//! The pipeline, one module a stage: vortex profile → wind field and relative
//! wind → aerodynamic loads → encounter geometry and load history → vehicle
//! response → criterion (D).
//! Beside it, the quasi-static RTRI detailed equation.

pub mod aero;
pub mod coefficients;
pub mod data_quality;
pub mod encounter;
pub mod input;
pub mod load_series;
pub mod plausible;
pub mod quasi_static;
pub mod response;
pub mod rolling_stock;
pub mod rtri;
pub mod simulation;
pub mod vehicle;
pub mod vortex;
pub mod wind_field;

/// Version of the physical model; recorded with every result.
///
/// 0.2.0: the 42-DOF model holds a running car at its speed (the train's
/// traction) and re-bases wheelset spin angles (`docs/vehicle-model.md`,
/// "Long runs"); 0.1.0 let the car coast under a side wind and ran away in
/// long runs.
pub const MODEL_VERSION: &str = "tornado-guard-physics/0.2.0";
