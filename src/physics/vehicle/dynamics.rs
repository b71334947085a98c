//! The dynamic parameters of a rolling stock type (`vehicle-model.md` §3):
//! the optional `dynamics` field of [`crate::physics::rolling_stock::RollingStock`],
//! inertias, dampers and contact data that the RTRI equation does not need,
//! with the `vehicle-model.md` §3 defaults. A leaf: the description only;
//! [`super::parameters::ModelParameters`] resolves it.

use serde::{Deserialize, Serialize};

/// Principal moments of inertia about the body's own axes (x forward, y left, z up).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Inertia {
    pub xx_kg_m2: f64,
    pub yy_kg_m2: f64,
    pub zz_kg_m2: f64,
}

/// Wheel–rail contact data (`vehicle-model.md` §1, contact).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ContactParameters {
    /// k_H, linearised normal (Hertz) stiffness per wheel.
    pub normal_stiffness_n_per_m: f64,
    /// c_H, normal damping per wheel.
    pub normal_damping_n_s_per_m: f64,
    /// μ, friction coefficient (creep saturation).
    pub friction: f64,
    /// f₁₁, longitudinal Kalker creep coefficient per wheel at the static load.
    pub longitudinal_creep_n: f64,
    /// f₂₂, lateral Kalker creep coefficient per wheel at the static load.
    pub lateral_creep_n: f64,
    /// Friction-limited tangential spring per wheel used below the regularisation speed.
    pub tangential_stiffness_n_per_m: f64,
    /// Below this speed the creep law is regularised (creep damping f/V capped, tangential spring on).
    pub regularisation_speed_m_per_s: f64,
    /// λ, tread conicity (narrow gauge 1/40).
    pub conicity: f64,
    /// Flangeway clearance: free lateral wheelset play before flange contact.
    pub flangeway_clearance_m: f64,
    /// Flange contact spring beyond the clearance.
    pub flange_stiffness_n_per_m: f64,
}

impl Default for ContactParameters {
    /// `vehicle-model.md` §1 contact values.
    fn default() -> Self {
        Self {
            normal_stiffness_n_per_m: 1.0e9,
            normal_damping_n_s_per_m: 1.0e5,
            friction: 0.3,
            longitudinal_creep_n: 7.0e6,
            lateral_creep_n: 6.0e6,
            tangential_stiffness_n_per_m: 5.0e6,
            regularisation_speed_m_per_s: 2.0,
            conicity: 1.0 / 40.0,
            flangeway_clearance_m: 0.007,
            flange_stiffness_n_per_m: 5.0e7,
        }
    }
}

/// The dynamic parameters beyond the RTRI ones (`vehicle-model.md` §3 defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicParameters {
    pub body_inertia: Inertia,
    pub frame_inertia: Inertia,
    /// Wheelset inertia (I_xx = I_zz, I_yy about the axle).
    pub wheelset_inertia: Inertia,
    /// Axle-box longitudinal stiffness k_x1, per box.
    pub primary_longitudinal_stiffness_n_per_m: f64,
    /// Axle-box vertical damper, per box.
    pub primary_vertical_damping_n_s_per_m: f64,
    /// Air-spring longitudinal stiffness k_x2, per spring.
    pub secondary_longitudinal_stiffness_n_per_m: f64,
    /// Air-spring vertical damping, per spring.
    pub secondary_vertical_damping_n_s_per_m: f64,
    /// Secondary lateral damper, per air spring.
    pub secondary_lateral_damping_n_s_per_m: f64,
    /// Anti-roll bar torsional stiffness per bogie (0: none).
    pub anti_roll_stiffness_n_m_per_rad: f64,
    pub contact: ContactParameters,
}

impl Default for DynamicParameters {
    /// `vehicle-model.md` §3, commuter lead car [M].
    fn default() -> Self {
        Self {
            body_inertia: Inertia {
                xx_kg_m2: 3.0e4,
                yy_kg_m2: 7.5e5,
                zz_kg_m2: 7.5e5,
            },
            frame_inertia: Inertia {
                xx_kg_m2: 1800.0,
                yy_kg_m2: 1600.0,
                zz_kg_m2: 3000.0,
            },
            wheelset_inertia: Inertia {
                xx_kg_m2: 700.0,
                yy_kg_m2: 100.0,
                zz_kg_m2: 700.0,
            },
            primary_longitudinal_stiffness_n_per_m: 10.0e6,
            primary_vertical_damping_n_s_per_m: 10.0e3,
            secondary_longitudinal_stiffness_n_per_m: 0.18e6,
            secondary_vertical_damping_n_s_per_m: 15.0e3,
            secondary_lateral_damping_n_s_per_m: 20.0e3,
            anti_roll_stiffness_n_m_per_rad: 0.0,
            contact: ContactParameters::default(),
        }
    }
}
