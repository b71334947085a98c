//! The constants of the RTRI equation's modules (a leaf, re-exported by
//! [`super`], so that the modules below `rtri` do not import their parent).

/// Standard gravity (m/s²).
pub const G: f64 = 9.80665;
/// Default air density ρ (kg/m³), `physics.md` §4.
pub const AIR_DENSITY_KG_M3: f64 = 1.225;
/// The name every output carries.
pub const MODEL_NAME: &str = "RTRI detailed equation (reconstructed)";
