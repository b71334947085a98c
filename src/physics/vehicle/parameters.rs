//! Parameters of the 42-DOF model (`vehicle-model.md` §3).
//!
//! [`DynamicParameters`] (in [`super::dynamics`]) is the optional `dynamics`
//! field of a rolling stock type: inertias, dampers and contact data that the
//! RTRI equation does not need. [`ModelParameters`] is the resolved, validated set the model runs on:
//! the rolling stock fields plus the dynamic ones, with the bogie split into a
//! frame and two wheelsets (m_frame = m_T − 2 m_w, frame CG height from
//! m_T h_T = m_frame h_frame + 2 m_w r₀ so that the car is the RTRI car).

use super::dynamics::{ContactParameters, DynamicParameters, Inertia};
use crate::physics::rolling_stock::{RollingStock, SecondarySuspension};

/// Why a rolling stock cannot be modelled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParameterError {
    #[error("{field}: must be finite and positive, got {value}")]
    NotPositive { field: &'static str, value: f64 },
    #[error("{field}: must be finite and non-negative, got {value}")]
    Negative { field: &'static str, value: f64 },
    #[error("the 42-DOF model needs {expected} {what}, got {got}")]
    Count {
        what: &'static str,
        expected: u32,
        got: u32,
    },
    #[error("bogie_mass_kg ({bogie}) must exceed two wheelsets ({wheelsets})")]
    FrameMass { bogie: f64, wheelsets: f64 },
    #[error("frame CG height from m_T h_T = m_f h_f + 2 m_w r0 is {0} m, not above rail")]
    FrameHeight(f64),
    #[error(
        "stopper_stiffness_n_per_m ({stop}) must exceed the springs' lateral stiffness n2 k_y2 ({springs})"
    )]
    Stopper { stop: f64, springs: f64 },
}

/// Mass, principal inertia and design CG position of one rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyData {
    pub mass: f64,
    pub inertia: [f64; 3],
    /// Design CG position in the track frame (x forward from the car centre, y left, z above rail).
    pub design_position: [f64; 3],
}

/// The resolved parameter set the model runs on.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelParameters {
    pub body: BodyData,
    pub frames: [BodyData; 2],
    pub wheelsets: [BodyData; 4],
    /// b, half the lateral contact-point distance.
    pub contact_half_distance: f64,
    pub wheel_radius: f64,
    /// l_c, half the bogie centre distance.
    pub half_bogie_distance: f64,
    /// a, half the wheelbase.
    pub half_wheelbase: f64,
    /// Per axle box: stiffness (x, y, z), damping (x, y, z), b₁, h₁.
    pub primary_stiffness: [f64; 3],
    pub primary_damping: [f64; 3],
    pub primary_half_spacing: f64,
    pub primary_height: f64,
    /// Per air spring: stiffness, damping, b₂, h₂.
    pub secondary_stiffness: [f64; 3],
    pub secondary_damping: [f64; 3],
    pub secondary_half_spacing: f64,
    pub secondary_height: f64,
    /// δ_s, and the bump stop's own stiffness per bogie: (k_stop − n₂ k_y2)/2, so that
    /// beyond the clearance the car's total lateral secondary stiffness is k_stop as in
    /// the RTRI equation (`physics.md` §7 eq. 3).
    pub stopper_clearance: f64,
    pub stopper_stiffness_per_bogie: f64,
    pub anti_roll_stiffness: f64,
    pub contact: ContactParameters,
}

fn positive(field: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParameterError::NotPositive { field, value })
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParameterError::Negative { field, value })
    }
}

fn inertia(prefix: &'static str, i: &Inertia) -> Result<[f64; 3], ParameterError> {
    Ok([
        positive(prefix, i.xx_kg_m2)?,
        positive(prefix, i.yy_kg_m2)?,
        positive(prefix, i.zz_kg_m2)?,
    ])
}

/// The model has 8 axle-box springs and 4 air springs (`vehicle-model.md` §1).
fn check_counts(stock: &RollingStock) -> Result<(), ParameterError> {
    if stock.primary.count != 8 {
        return Err(ParameterError::Count {
            what: "axle-box springs",
            expected: 8,
            got: stock.primary.count,
        });
    }
    if stock.secondary.count != 4 {
        return Err(ParameterError::Count {
            what: "air springs",
            expected: 4,
            got: stock.secondary.count,
        });
    }
    Ok(())
}

/// m_frame = m_T − 2 m_w and the frame CG height from
/// m_T h_T = m_frame h_frame + 2 m_w r₀, both positive.
fn frame_mass_and_height(
    m_bogie: f64,
    m_ws: f64,
    r0: f64,
    h_bogie: f64,
) -> Result<(f64, f64), ParameterError> {
    let m_frame = m_bogie - 2.0 * m_ws;
    if m_frame <= 0.0 {
        return Err(ParameterError::FrameMass {
            bogie: m_bogie,
            wheelsets: 2.0 * m_ws,
        });
    }
    let h_frame = (m_bogie * h_bogie - 2.0 * m_ws * r0) / m_frame;
    if h_frame.is_nan() || h_frame <= 0.0 {
        return Err(ParameterError::FrameHeight(h_frame));
    }
    Ok((m_frame, h_frame))
}

/// k_y2 of one air spring and the stopper stiffness per bogie beyond the
/// air springs, (k_stop − n k_y2)/2; the lateral stopper must be stiffer
/// than the air springs together (n k_y2).
fn secondary_lateral_stiffness(s: &SecondarySuspension) -> Result<(f64, f64), ParameterError> {
    let k_stop = positive(
        "secondary.stopper_stiffness_n_per_m",
        s.stopper_stiffness_n_per_m,
    )?;
    let k_y2 = positive(
        "secondary.lateral_stiffness_n_per_m",
        s.lateral_stiffness_n_per_m,
    )?;
    let springs = f64::from(s.count) * k_y2;
    if k_stop <= springs {
        return Err(ParameterError::Stopper {
            stop: k_stop,
            springs,
        });
    }
    Ok((k_y2, (k_stop - springs) / 2.0))
}

/// The contact data positive; the dampers, tangential stiffness, conicity
/// and anti-roll stiffness non-negative.
fn check_contact_and_damping(dynamics: &DynamicParameters) -> Result<(), ParameterError> {
    let c = &dynamics.contact;
    for (field, v) in [
        (
            "contact.normal_stiffness_n_per_m",
            c.normal_stiffness_n_per_m,
        ),
        ("contact.friction", c.friction),
        ("contact.longitudinal_creep_n", c.longitudinal_creep_n),
        ("contact.lateral_creep_n", c.lateral_creep_n),
        (
            "contact.regularisation_speed_m_per_s",
            c.regularisation_speed_m_per_s,
        ),
        ("contact.flangeway_clearance_m", c.flangeway_clearance_m),
        (
            "contact.flange_stiffness_n_per_m",
            c.flange_stiffness_n_per_m,
        ),
    ] {
        positive(field, v)?;
    }
    for (field, v) in [
        (
            "contact.normal_damping_n_s_per_m",
            c.normal_damping_n_s_per_m,
        ),
        (
            "contact.tangential_stiffness_n_per_m",
            c.tangential_stiffness_n_per_m,
        ),
        ("contact.conicity", c.conicity),
        (
            "dynamics.primary_vertical_damping_n_s_per_m",
            dynamics.primary_vertical_damping_n_s_per_m,
        ),
        (
            "dynamics.secondary_vertical_damping_n_s_per_m",
            dynamics.secondary_vertical_damping_n_s_per_m,
        ),
        (
            "dynamics.secondary_lateral_damping_n_s_per_m",
            dynamics.secondary_lateral_damping_n_s_per_m,
        ),
        (
            "dynamics.anti_roll_stiffness_n_m_per_rad",
            dynamics.anti_roll_stiffness_n_m_per_rad,
        ),
    ] {
        non_negative(field, v)?;
    }
    Ok(())
}

impl ModelParameters {
    /// Resolve and validate: the rolling stock's own fields plus its `dynamics`
    /// (or the §3 defaults when absent).
    pub fn from_rolling_stock(stock: &RollingStock) -> Result<Self, ParameterError> {
        let default = DynamicParameters::default();
        let dynamics = stock.dynamics.as_ref().unwrap_or(&default);
        Self::new(stock, dynamics)
    }

    /// Resolve with explicit dynamic parameters.
    pub fn new(stock: &RollingStock, dynamics: &DynamicParameters) -> Result<Self, ParameterError> {
        let (p, s, c) = (&stock.primary, &stock.secondary, &dynamics.contact);
        check_counts(stock)?;
        let m_body = positive("body_mass_kg", stock.body_mass_kg)?;
        let m_bogie = positive("bogie_mass_kg", stock.bogie_mass_kg)?;
        let m_ws = positive("wheelset_mass_kg", stock.wheelset_mass_kg)?;
        let r0 = positive("wheel_radius_m", stock.wheel_radius_m)?;
        let h_body = positive("body_cg_height_m", stock.body_cg_height_m)?;
        let h_bogie = positive("bogie_cg_height_m", stock.bogie_cg_height_m)?;
        let (m_frame, h_frame) = frame_mass_and_height(m_bogie, m_ws, r0, h_bogie)?;
        let l_c = positive("bogie_centre_distance_m", stock.bogie_centre_distance_m)? / 2.0;
        let a = positive("wheelbase_m", stock.wheelbase_m)? / 2.0;
        let (k_y2, stopper_per_bogie) = secondary_lateral_stiffness(s)?;
        let frame_inertia = inertia("dynamics.frame_inertia", &dynamics.frame_inertia)?;
        let ws_inertia = inertia("dynamics.wheelset_inertia", &dynamics.wheelset_inertia)?;
        let frame = |x: f64| BodyData {
            mass: m_frame,
            inertia: frame_inertia,
            design_position: [x, 0.0, h_frame],
        };
        let wheelset = |x: f64| BodyData {
            mass: m_ws,
            inertia: ws_inertia,
            design_position: [x, 0.0, r0],
        };
        check_contact_and_damping(dynamics)?;
        Ok(Self {
            body: BodyData {
                mass: m_body,
                inertia: inertia("dynamics.body_inertia", &dynamics.body_inertia)?,
                design_position: [0.0, 0.0, h_body],
            },
            frames: [frame(l_c), frame(-l_c)],
            wheelsets: [
                wheelset(l_c + a),
                wheelset(l_c - a),
                wheelset(-l_c + a),
                wheelset(-l_c - a),
            ],
            contact_half_distance: positive(
                "contact_half_distance_m",
                stock.contact_half_distance_m,
            )?,
            wheel_radius: r0,
            half_bogie_distance: l_c,
            half_wheelbase: a,
            primary_stiffness: [
                positive(
                    "dynamics.primary_longitudinal_stiffness_n_per_m",
                    dynamics.primary_longitudinal_stiffness_n_per_m,
                )?,
                positive(
                    "primary.lateral_stiffness_n_per_m",
                    p.lateral_stiffness_n_per_m,
                )?,
                positive(
                    "primary.vertical_stiffness_n_per_m",
                    p.vertical_stiffness_n_per_m,
                )?,
            ],
            primary_damping: [0.0, 0.0, dynamics.primary_vertical_damping_n_s_per_m],
            primary_half_spacing: positive("primary.half_spacing_m", p.half_spacing_m)?,
            primary_height: positive("primary.height_m", p.height_m)?,
            secondary_stiffness: [
                positive(
                    "dynamics.secondary_longitudinal_stiffness_n_per_m",
                    dynamics.secondary_longitudinal_stiffness_n_per_m,
                )?,
                k_y2,
                positive(
                    "secondary.vertical_stiffness_n_per_m",
                    s.vertical_stiffness_n_per_m,
                )?,
            ],
            secondary_damping: [
                0.0,
                dynamics.secondary_lateral_damping_n_s_per_m,
                dynamics.secondary_vertical_damping_n_s_per_m,
            ],
            secondary_half_spacing: positive("secondary.half_spacing_m", s.half_spacing_m)?,
            secondary_height: positive("secondary.height_m", s.height_m)?,
            stopper_clearance: positive("secondary.stopper_clearance_m", s.stopper_clearance_m)?,
            stopper_stiffness_per_bogie: stopper_per_bogie,
            anti_roll_stiffness: dynamics.anti_roll_stiffness_n_m_per_rad,
            contact: c.clone(),
        })
    }

    /// The seven bodies in state order: car body, frames 0–1, wheelsets 0–3.
    pub fn bodies(&self) -> [BodyData; 7] {
        let (f, w) = (&self.frames, &self.wheelsets);
        [self.body, f[0], f[1], w[0], w[1], w[2], w[3]]
    }

    /// Multiply every stiffness (suspension, stop, contact) by `factor`: the rigid limit (V5).
    pub fn stiffened(&self, factor: f64) -> Self {
        let mut p = self.clone();
        p.primary_stiffness.iter_mut().for_each(|k| *k *= factor);
        p.secondary_stiffness.iter_mut().for_each(|k| *k *= factor);
        p.stopper_stiffness_per_bogie *= factor;
        p.anti_roll_stiffness *= factor;
        p.contact.normal_stiffness_n_per_m *= factor;
        p.contact.tangential_stiffness_n_per_m *= factor;
        p.contact.flange_stiffness_n_per_m *= factor;
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Partial `dynamics` JSON keeps the §3 defaults for the fields it omits.
    #[test]
    fn dynamics_json_defaults() {
        let d: DynamicParameters = serde_json::from_str(
            r#"{"secondary_vertical_damping_n_s_per_m": 20000, "contact": {"friction": 0.25}}"#,
        )
        .expect("parses");
        assert_eq!(d.secondary_vertical_damping_n_s_per_m, 20000.0);
        assert_eq!(d.contact.friction, 0.25);
        assert_eq!(d.contact.normal_stiffness_n_per_m, 1.0e9);
        assert_eq!(d.body_inertia, DynamicParameters::default().body_inertia);
        assert!(serde_json::from_str::<DynamicParameters>(r#"{"unknown": 1}"#).is_err());
    }
}
