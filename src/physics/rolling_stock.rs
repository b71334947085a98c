//! Rolling stock parameters: one vehicle description for the RTRI equation
//! (`physics.md` §7) and the 42-DOF model (`vehicle-model.md`).
//!
//! Field names follow `reference-data.md` §1: SI units, unit-suffixed names.

use crate::physics::coefficients::{CoefficientSet, Structure};
use crate::physics::vehicle::parameters::DynamicParameters;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Secondary suspension (air springs between body and bogie frames).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SecondarySuspension {
    /// n₂, air springs per car.
    pub count: u32,
    /// k_y2 per spring.
    pub lateral_stiffness_n_per_m: f64,
    /// k_z2 per spring.
    pub vertical_stiffness_n_per_m: f64,
    /// b₂, half the lateral spacing of the springs.
    pub half_spacing_m: f64,
    /// h₂ above rail top.
    pub height_m: f64,
    /// δ_s, lateral bump-stop free clearance.
    pub stopper_clearance_m: f64,
    /// k_stop, bump-stop stiffness (per car).
    pub stopper_stiffness_n_per_m: f64,
}

/// Primary suspension (axle-box springs between bogie frames and wheelsets).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrimarySuspension {
    /// n₁, axle-box springs per car.
    pub count: u32,
    /// k_y1 per spring.
    pub lateral_stiffness_n_per_m: f64,
    /// k_z1 per spring.
    pub vertical_stiffness_n_per_m: f64,
    /// b₁, half the lateral spacing of the springs.
    pub half_spacing_m: f64,
    /// h₁ above rail top.
    pub height_m: f64,
}

/// Body lateral vibration coefficient α(V) = α₀ + α₁·V[km/h] (acceleration / g).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vibration {
    pub alpha0: f64,
    pub alpha1_per_kmh: f64,
}

/// A rolling stock type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollingStock {
    pub id: String,
    pub name: String,
    /// `measured` or `representative` (`reference-data.md`).
    pub data_quality: String,
    /// m_B.
    pub body_mass_kg: f64,
    /// m_T, one bogie frame including its two wheelsets.
    pub bogie_mass_kg: f64,
    /// Part of `bogie_mass_kg` carried by each wheelset.
    pub wheelset_mass_kg: f64,
    /// h_B above rail top.
    pub body_cg_height_m: f64,
    /// h_T above rail top (frame and wheelsets).
    pub bogie_cg_height_m: f64,
    /// b, half the lateral distance between the wheel–rail contact points.
    pub contact_half_distance_m: f64,
    pub wheel_radius_m: f64,
    pub bogie_centre_distance_m: f64,
    pub wheelbase_m: f64,
    pub body_length_m: f64,
    pub body_width_m: f64,
    pub body_height_m: f64,
    pub max_speed_kmh: f64,
    pub secondary: SecondarySuspension,
    pub primary: PrimarySuspension,
    pub vibration: Vibration,
    /// Aerodynamic coefficient sets keyed by structure.
    pub aerodynamics: BTreeMap<Structure, CoefficientSet>,
    /// Extra parameters of the 42-DOF model; `vehicle-model.md` §3 defaults when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics: Option<DynamicParameters>,
}
