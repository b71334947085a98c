//! The dynamic parameters of a rolling stock type (`vehicle-model.md` §3):
//! the optional `dynamics` field of [`crate::physics::rolling_stock::RollingStock`],
//! inertias, dampers and contact data that the RTRI equation does not need,
//! with the `vehicle-model.md` §3 defaults, and the plausible range of each
//! ([`DynamicParameters::validate`], `docs/input-ranges.md`).
//! [`super::parameters::ModelParameters`] resolves it.

use crate::physics::coefficients::FieldError;
use crate::physics::plausible::{self as p, Plausible};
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
    #[schema(minimum = 1.0e7, maximum = 1.0e11)]
    pub normal_stiffness_n_per_m: f64,
    /// c_H, normal damping per wheel.
    #[schema(minimum = 0.0, maximum = 1.0e7)]
    pub normal_damping_n_s_per_m: f64,
    /// μ, friction coefficient (creep saturation).
    #[schema(minimum = 0.01, maximum = 1.0)]
    pub friction: f64,
    /// f₁₁, longitudinal Kalker creep coefficient per wheel at the static load.
    #[schema(minimum = 1.0e5, maximum = 1.0e8)]
    pub longitudinal_creep_n: f64,
    /// f₂₂, lateral Kalker creep coefficient per wheel at the static load.
    #[schema(minimum = 1.0e5, maximum = 1.0e8)]
    pub lateral_creep_n: f64,
    /// Friction-limited tangential spring per wheel used below the regularisation speed.
    #[schema(minimum = 0.0, maximum = 1.0e9)]
    pub tangential_stiffness_n_per_m: f64,
    /// Below this speed the creep law is regularised (creep damping f/V capped, tangential spring on).
    #[schema(minimum = 0.01, maximum = 10.0)]
    pub regularisation_speed_m_per_s: f64,
    /// λ, tread conicity (narrow gauge 1/40).
    #[schema(minimum = 0.0, maximum = 0.5)]
    pub conicity: f64,
    /// Flangeway clearance: free lateral wheelset play before flange contact.
    #[schema(minimum = 0.001, maximum = 0.03)]
    pub flangeway_clearance_m: f64,
    /// Flange contact spring beyond the clearance.
    #[schema(minimum = 1.0e5, maximum = 1.0e10)]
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
    #[schema(schema_with = body_inertia_schema)]
    pub body_inertia: Inertia,
    #[schema(schema_with = frame_inertia_schema)]
    pub frame_inertia: Inertia,
    /// Wheelset inertia (I_xx = I_zz, I_yy about the axle).
    #[schema(schema_with = wheelset_inertia_schema)]
    pub wheelset_inertia: Inertia,
    /// Axle-box longitudinal stiffness k_x1, per box.
    #[schema(minimum = 1.0e4, maximum = 1.0e9)]
    pub primary_longitudinal_stiffness_n_per_m: f64,
    /// Axle-box vertical damper, per box.
    #[schema(minimum = 0.0, maximum = 1.0e6)]
    pub primary_vertical_damping_n_s_per_m: f64,
    /// Air-spring longitudinal stiffness k_x2, per spring.
    #[schema(minimum = 1.0e3, maximum = 1.0e8)]
    pub secondary_longitudinal_stiffness_n_per_m: f64,
    /// Air-spring vertical damping, per spring.
    #[schema(minimum = 0.0, maximum = 1.0e6)]
    pub secondary_vertical_damping_n_s_per_m: f64,
    /// Secondary lateral damper, per air spring.
    #[schema(minimum = 0.0, maximum = 1.0e6)]
    pub secondary_lateral_damping_n_s_per_m: f64,
    /// Anti-roll bar torsional stiffness per bogie (0: none).
    #[schema(minimum = 0.0, maximum = 1.0e8)]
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

fn body_inertia_schema() -> utoipa::openapi::Schema {
    p::BODY_INERTIA_KG_M2.inertia_schema("Principal moments of inertia of the car body.")
}

fn frame_inertia_schema() -> utoipa::openapi::Schema {
    p::FRAME_INERTIA_KG_M2.inertia_schema("Principal moments of inertia of a bogie frame.")
}

fn wheelset_inertia_schema() -> utoipa::openapi::Schema {
    p::WHEELSET_INERTIA_KG_M2.inertia_schema("Wheelset inertia (I_xx = I_zz, I_yy about the axle).")
}

/// Pushes a [`FieldError`] under `prefix` for each value outside its range.
struct Ranges<'a> {
    prefix: &'a str,
    errors: Vec<FieldError>,
}

impl Ranges<'_> {
    fn within(&mut self, field: &str, range: &Plausible, v: f64) {
        if !range.contains(v) {
            let pointer = format!("{}/{field}", self.prefix);
            self.errors.push(FieldError::new(pointer, range.message()));
        }
    }
}

impl Inertia {
    /// Each moment within `range`, and the three principal moments of a
    /// rigid body satisfying the triangle inequality (I_a + I_b ≥ I_c for
    /// every order: I_xx + I_yy = ∫(x² + y² + 2z²) dm ≥ I_zz = ∫(x² + y²) dm),
    /// with a relative tolerance of 1e-9 for a thin body's equality.
    fn check(&self, r: &mut Ranges<'_>, name: &str, range: &Plausible) {
        let moments = [
            ("xx_kg_m2", self.xx_kg_m2),
            ("yy_kg_m2", self.yy_kg_m2),
            ("zz_kg_m2", self.zz_kg_m2),
        ];
        for (field, v) in moments {
            r.within(&format!("{name}/{field}"), range, v);
        }
        if moments.iter().any(|(_, v)| !range.contains(*v)) {
            return;
        }
        for (i, (field, v)) in moments.iter().enumerate() {
            let others = moments[(i + 1) % 3].1 + moments[(i + 2) % 3].1;
            if *v > others * (1.0 + 1e-9) {
                r.errors.push(FieldError::new(
                    format!("{}/{name}/{field}", r.prefix),
                    format!(
                        "{v} exceeds the sum of the other two principal moments ({others}): \
                         no rigid body has such inertia (triangle inequality)"
                    ),
                ));
            }
        }
    }
}

impl ContactParameters {
    fn check(&self, r: &mut Ranges<'_>) {
        let fields: [(&str, &Plausible, f64); 10] = [
            (
                "normal_stiffness_n_per_m",
                &p::CONTACT_NORMAL_STIFFNESS_N_PER_M,
                self.normal_stiffness_n_per_m,
            ),
            (
                "normal_damping_n_s_per_m",
                &p::CONTACT_NORMAL_DAMPING_N_S_PER_M,
                self.normal_damping_n_s_per_m,
            ),
            ("friction", &p::FRICTION, self.friction),
            (
                "longitudinal_creep_n",
                &p::CREEP_N,
                self.longitudinal_creep_n,
            ),
            ("lateral_creep_n", &p::CREEP_N, self.lateral_creep_n),
            (
                "tangential_stiffness_n_per_m",
                &p::TANGENTIAL_STIFFNESS_N_PER_M,
                self.tangential_stiffness_n_per_m,
            ),
            (
                "regularisation_speed_m_per_s",
                &p::REGULARISATION_SPEED_M_PER_S,
                self.regularisation_speed_m_per_s,
            ),
            ("conicity", &p::CONICITY, self.conicity),
            (
                "flangeway_clearance_m",
                &p::FLANGEWAY_CLEARANCE_M,
                self.flangeway_clearance_m,
            ),
            (
                "flange_stiffness_n_per_m",
                &p::FLANGE_STIFFNESS_N_PER_M,
                self.flange_stiffness_n_per_m,
            ),
        ];
        for (field, range, v) in fields {
            r.within(&format!("contact/{field}"), range, v);
        }
    }
}

impl DynamicParameters {
    /// Every value outside its plausible range, and every inertia no rigid
    /// body has, at its JSON pointer under `prefix` (e.g. `/dynamics`).
    pub fn validate(&self, prefix: &str) -> Vec<FieldError> {
        let mut r = Ranges {
            prefix,
            errors: Vec::new(),
        };
        self.body_inertia
            .check(&mut r, "body_inertia", &p::BODY_INERTIA_KG_M2);
        self.frame_inertia
            .check(&mut r, "frame_inertia", &p::FRAME_INERTIA_KG_M2);
        self.wheelset_inertia
            .check(&mut r, "wheelset_inertia", &p::WHEELSET_INERTIA_KG_M2);
        let fields: [(&str, &Plausible, f64); 6] = [
            (
                "primary_longitudinal_stiffness_n_per_m",
                &p::PRIMARY_LONGITUDINAL_STIFFNESS_N_PER_M,
                self.primary_longitudinal_stiffness_n_per_m,
            ),
            (
                "primary_vertical_damping_n_s_per_m",
                &p::DAMPING_N_S_PER_M,
                self.primary_vertical_damping_n_s_per_m,
            ),
            (
                "secondary_longitudinal_stiffness_n_per_m",
                &p::SECONDARY_LONGITUDINAL_STIFFNESS_N_PER_M,
                self.secondary_longitudinal_stiffness_n_per_m,
            ),
            (
                "secondary_vertical_damping_n_s_per_m",
                &p::DAMPING_N_S_PER_M,
                self.secondary_vertical_damping_n_s_per_m,
            ),
            (
                "secondary_lateral_damping_n_s_per_m",
                &p::DAMPING_N_S_PER_M,
                self.secondary_lateral_damping_n_s_per_m,
            ),
            (
                "anti_roll_stiffness_n_m_per_rad",
                &p::ANTI_ROLL_STIFFNESS_N_M_PER_RAD,
                self.anti_roll_stiffness_n_m_per_rad,
            ),
        ];
        for (field, range, v) in fields {
            r.within(field, range, v);
        }
        self.contact.check(&mut r);
        r.errors
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pointers(d: &DynamicParameters) -> Vec<String> {
        d.validate("/dynamics")
            .into_iter()
            .map(|e| e.pointer)
            .collect()
    }

    /// The defaults of `vehicle-model.md` §3 and the Manchester benchmark
    /// vehicle's inertias (vehicle-model.md §3) are plausible.
    #[test]
    fn the_reference_parameters_are_plausible() {
        assert!(pointers(&DynamicParameters::default()).is_empty());
        let manchester = DynamicParameters {
            body_inertia: Inertia {
                xx_kg_m2: 56_800.0,
                yy_kg_m2: 1_970_000.0,
                zz_kg_m2: 1_970_000.0,
            },
            primary_longitudinal_stiffness_n_per_m: 31.391e6,
            ..DynamicParameters::default()
        };
        assert!(pointers(&manchester).is_empty());
    }

    /// An inertia whose largest moment exceeds the sum of the other two
    /// (here I_zz = 7.5e5 > 3.0e4 + 1.0e5) is refused at that moment.
    #[test]
    fn inertias_obey_the_triangle_inequality() {
        let mut d = DynamicParameters::default();
        d.body_inertia.yy_kg_m2 = 1.0e5;
        assert_eq!(pointers(&d), ["/dynamics/body_inertia/zz_kg_m2"]);
        let mut d = DynamicParameters::default();
        d.wheelset_inertia.yy_kg_m2 = 1500.0;
        assert_eq!(pointers(&d), ["/dynamics/wheelset_inertia/yy_kg_m2"]);
    }

    /// Negative stiffness or damping, NaN, and 1e308 are refused at their field.
    #[test]
    fn out_of_range_values_are_refused_at_their_pointer() {
        let mut d = DynamicParameters::default();
        d.contact.normal_stiffness_n_per_m = -1.0e9;
        d.contact.friction = f64::NAN;
        d.secondary_lateral_damping_n_s_per_m = -1.0;
        d.frame_inertia.xx_kg_m2 = 1e308;
        assert_eq!(
            pointers(&d),
            [
                "/dynamics/frame_inertia/xx_kg_m2",
                "/dynamics/secondary_lateral_damping_n_s_per_m",
                "/dynamics/contact/normal_stiffness_n_per_m",
                "/dynamics/contact/friction",
            ]
        );
    }
}
