//! The reconstructed RTRI detailed equation itself (`physics.md` §7, eq. 1–9):
//! one function, [`RtriCase::evaluate`], so that the verbatim published form
//! can replace it.

use super::constants::{AIR_DENSITY_KG_M3, G};
use super::section::{Section, WindSide};
use super::yaw_table::YawTable;
use crate::physics::coefficients::{CoefficientSet, FieldError, Structure};
use crate::physics::rolling_stock::RollingStock;
use serde::{Deserialize, Serialize};

/// Whether the car-body and bogie displacement through the suspension is
/// modelled (the detailed equation) or the car is rigid (for comparison).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SuspensionModel {
    Flexible,
    Rigid,
}

/// Why an RTRI case cannot be set up (the decision layer answers STOP).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CaseError {
    #[error("invalid vehicle: {}", crate::physics::coefficients::join_errors(.0))]
    InvalidVehicle(Vec<FieldError>),
    #[error("invalid section: {}", crate::physics::coefficients::join_errors(.0))]
    InvalidSection(Vec<FieldError>),
    #[error("vehicle `{vehicle}` has no aerodynamic coefficient set for structure `{structure}`")]
    NoCoefficients {
        vehicle: String,
        structure: Structure,
    },
}

/// A vehicle on one structure and section, prepared for repeated evaluation
/// of the RTRI equation: masses, heights and suspension rates per car, and
/// the coefficient set with its rolling moment referred to the track centre
/// at rail level.
#[derive(Debug, Clone)]
pub struct RtriCase {
    m_b: f64,
    m_t: f64,
    h_b: f64,
    h_t: f64,
    b: f64,
    /// n₂ k_y2
    lateral2: f64,
    stopper_clearance: f64,
    stopper_stiffness: f64,
    /// n₂ k_z2 b₂²
    roll2: f64,
    h2: f64,
    /// n₁ k_y1
    lateral1: f64,
    /// n₁ k_z1 b₁²
    roll1: f64,
    h1: f64,
    alpha0: f64,
    alpha1_per_kmh: f64,
    area: f64,
    height: f64,
    coefficients: CoefficientSet,
    /// `coefficients` prepared for fast lookup.
    yaw_table: YawTable,
    air_density: f64,
    section: Section,
    /// Track geometry for the outer (or straight) side and the inner side.
    track: [TrackGeometry; 2],
    suspension: SuspensionModel,
}

/// Leeward-signed curvature and cant angle of one wind side, with its trig.
#[derive(Debug, Clone, Copy)]
struct TrackGeometry {
    curvature: f64,
    theta: f64,
    sin_theta: f64,
    cos_theta: f64,
}

impl TrackGeometry {
    fn new(section: &Section, side: WindSide, b: f64) -> Self {
        let (curvature, theta) = section.signed_geometry(side, b);
        TrackGeometry {
            curvature,
            theta,
            sin_theta: theta.sin(),
            cos_theta: theta.cos(),
        }
    }
}

/// One evaluation point: wind speed U, the direction β it comes from
/// (degrees from the heading, 0 head wind, 90 from the windward side,
/// 180 tail wind), train speed V and wind side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Condition {
    pub wind_speed_ms: f64,
    pub direction_deg: f64,
    pub train_speed_ms: f64,
    pub wind_side: WindSide,
}

/// The wheel load reduction rate D, or the statement that the suspension is
/// statically unstable (D = +∞) — never a silent number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DValue {
    Finite(f64),
    /// A roll denominator of eq. (4) or (6) is ≤ 0.
    UnstableSuspension,
}

impl DValue {
    /// D as a number; +∞ for an unstable suspension (for comparisons).
    pub fn value(self) -> f64 {
        match self {
            DValue::Finite(d) => d,
            DValue::UnstableSuspension => f64::INFINITY,
        }
    }
}

/// In the API contract: a number, or the string `"infinity"`.
impl utoipa::PartialSchema for DValue {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{ObjectBuilder, OneOfBuilder, Type};
        OneOfBuilder::new()
            .item(ObjectBuilder::new().schema_type(Type::Number))
            .item(
                ObjectBuilder::new()
                    .schema_type(Type::String)
                    .enum_values(Some(["infinity"])),
            )
            .description(Some(
                "D, or \"infinity\" when the suspension is statically unstable",
            ))
            .into()
    }
}

impl utoipa::ToSchema for DValue {}

/// Serialised as the number, or the string `"infinity"` when unstable.
impl Serialize for DValue {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            DValue::Finite(d) => s.serialize_f64(*d),
            DValue::UnstableSuspension => s.serialize_str("infinity"),
        }
    }
}

/// The suspension stage whose roll equilibrium has no stable solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Eq. (4): n₂ k_z2 b₂² − W_B (h_B − h₂) ≤ 0.
    Secondary,
    /// Eq. (6): n₁ k_z1 b₁² − W_B (h_B − h₁) − 2 m_T g_n (h_T − h₁) ≤ 0.
    Primary,
}

/// Displacements of eq. (3)–(7) and the overturning moment of eq. (8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Displacements {
    /// y₂, secondary lateral shift (toward leeward positive).
    pub secondary_lateral_m: f64,
    /// |F_yB / (n₂ k_y2)| > δ_s: the lateral stopper is in contact.
    pub stopper_contact: bool,
    /// φ₂, body roll on the secondary suspension.
    pub secondary_roll_rad: f64,
    /// y₁, primary lateral shift.
    pub primary_lateral_m: f64,
    /// φ₁, roll on the primary suspension.
    pub primary_roll_rad: f64,
    /// Δy_B, body CG lateral offset.
    pub body_cg_shift_m: f64,
    /// Δy_T, bogie CG lateral offset.
    pub bogie_cg_shift_m: f64,
}

/// The suspension's part of the result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
#[serde(tag = "state", rename_all = "snake_case")]
pub enum SuspensionResponse {
    /// Rigid car: no displacement.
    Rigid { overturning_moment_nm: f64 },
    /// Eq. (3)–(8) solved.
    Flexible {
        #[serde(flatten)]
        displacements: Displacements,
        overturning_moment_nm: f64,
    },
    /// A roll denominator is ≤ 0: D = +∞.
    Unstable {
        stage: Stage,
        /// The non-positive denominator (N·m/rad).
        roll_denominator_nm: f64,
    },
}

/// Every intermediate term of one evaluation, SI units, signs toward leeward.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Terms {
    /// U_r.
    pub relative_wind_speed_ms: f64,
    /// ψ, yaw angle of the relative wind.
    pub yaw_angle_deg: f64,
    /// q = ½ ρ U_r².
    pub dynamic_pressure_pa: f64,
    /// C_S(ψ), C_L(ψ), C_M(ψ) (C_M about the track centre at rail level).
    pub c_s: f64,
    pub c_l: f64,
    pub c_m: f64,
    /// F_S = q A C_S.
    pub side_force_n: f64,
    /// F_L = q A C_L.
    pub lift_n: f64,
    /// M_R = q A H C_M about the track centre at rail level.
    pub rolling_moment_nm: f64,
    /// α(V) = α₀ + α₁ V[km/h].
    pub vibration_alpha: f64,
    /// θ, sin θ = C / (2b), signed for the wind side.
    pub cant_angle_deg: f64,
    /// a_u = (V²/R) cos θ − g sin θ, toward leeward.
    pub unbalanced_acceleration_ms2: f64,
    /// g_n = g cos θ + (V²/R) sin θ.
    pub normal_acceleration_ms2: f64,
    /// F_yB = m_B a_u + α m_B g + F_S, eq. (1).
    pub body_lateral_force_n: f64,
    /// W_B = m_B g_n − F_L, eq. (2).
    pub body_normal_load_n: f64,
    pub suspension: SuspensionResponse,
}

/// D with the terms it was computed from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Evaluation {
    pub condition: Condition,
    pub d: DValue,
    pub terms: Terms,
}

/// Loads and accelerations that every suspension stage needs.
struct Loading {
    f_s: f64,
    f_l: f64,
    m_r: f64,
    a_u: f64,
    g_n: f64,
    /// m_B a_u + α m_B g, the body's inertial lateral force.
    body_inertial: f64,
    f_yb: f64,
    w_b: f64,
}

impl RtriCase {
    /// Prepare `vehicle` on `structure` and `section`, flexible suspension,
    /// ρ = 1.225 kg/m³. The vehicle and the section are validated here, so
    /// every case evaluates on physical data.
    pub fn new(
        vehicle: &RollingStock,
        structure: Structure,
        section: Section,
    ) -> Result<Self, CaseError> {
        let errors = vehicle.validate();
        if !errors.is_empty() {
            return Err(CaseError::InvalidVehicle(errors));
        }
        let errors = section.validate(vehicle.contact_half_distance_m);
        if !errors.is_empty() {
            return Err(CaseError::InvalidSection(errors));
        }
        let set = vehicle
            .coefficients(structure)
            .ok_or_else(|| CaseError::NoCoefficients {
                vehicle: vehicle.id.clone(),
                structure,
            })?;
        let (s, p) = (&vehicle.secondary, &vehicle.primary);
        let rail_level = set.with_moment_reference(0.0);
        Ok(RtriCase {
            m_b: vehicle.body_mass_kg,
            m_t: vehicle.bogie_mass_kg,
            h_b: vehicle.body_cg_height_m,
            h_t: vehicle.bogie_cg_height_m,
            b: vehicle.contact_half_distance_m,
            lateral2: f64::from(s.count) * s.lateral_stiffness_n_per_m,
            stopper_clearance: s.stopper_clearance_m,
            stopper_stiffness: s.stopper_stiffness_n_per_m,
            roll2: f64::from(s.count) * s.vertical_stiffness_n_per_m * s.half_spacing_m.powi(2),
            h2: s.height_m,
            lateral1: f64::from(p.count) * p.lateral_stiffness_n_per_m,
            roll1: f64::from(p.count) * p.vertical_stiffness_n_per_m * p.half_spacing_m.powi(2),
            h1: p.height_m,
            alpha0: vehicle.vibration.alpha0,
            alpha1_per_kmh: vehicle.vibration.alpha1_per_kmh,
            area: set.reference_area_m2,
            height: set.reference_height_m,
            yaw_table: YawTable::new(&rail_level),
            coefficients: rail_level,
            air_density: AIR_DENSITY_KG_M3,
            section,
            track: [WindSide::TowardOuterRail, WindSide::TowardInnerRail]
                .map(|side| TrackGeometry::new(&section, side, vehicle.contact_half_distance_m)),
            suspension: SuspensionModel::Flexible,
        })
    }

    /// The same case with another suspension model.
    pub fn with_suspension(mut self, suspension: SuspensionModel) -> Self {
        self.suspension = suspension;
        self
    }

    /// The same case with another air density ρ (kg/m³).
    pub fn with_air_density(mut self, rho: f64) -> Self {
        self.air_density = rho;
        self
    }

    pub fn section(&self) -> &Section {
        &self.section
    }

    /// The coefficient set used, referred to rail level on the track centre.
    pub fn coefficients(&self) -> &CoefficientSet {
        &self.coefficients
    }

    pub fn air_density(&self) -> f64 {
        self.air_density
    }

    /// m = m_B + 2 m_T.
    pub(crate) fn car_mass(&self) -> f64 {
        self.m_b + 2.0 * self.m_t
    }

    /// h_G = (m_B h_B + 2 m_T h_T) / m, the whole car's CG height.
    pub(crate) fn car_cg_height(&self) -> f64 {
        (self.m_b * self.h_b + 2.0 * self.m_t * self.h_t) / self.car_mass()
    }

    pub(crate) fn contact_half_distance(&self) -> f64 {
        self.b
    }

    pub(crate) fn reference_area(&self) -> f64 {
        self.area
    }

    /// α(V) for a train speed in m/s (the coefficient is per km/h).
    pub(crate) fn vibration_alpha(&self, train_speed_ms: f64) -> f64 {
        self.alpha0 + self.alpha1_per_kmh * train_speed_ms * 3.6
    }

    /// The reconstructed RTRI detailed equation, `physics.md` §7:
    ///
    /// ```text
    /// U_r² = (V + U cos β)² + (U sin β)²,  ψ = atan2(U sin β, V + U cos β),  q = ½ ρ U_r²
    /// F_S = q A C_S(ψ),  F_L = q A C_L(ψ),  M_R = q A H C_M(ψ)
    /// sin θ = C/(2b),  a_u = (V²/R) cos θ − g sin θ,  g_n = g cos θ + (V²/R) sin θ
    /// (1) F_yB = m_B a_u + α m_B g + F_S          (2) W_B = m_B g_n − F_L
    /// (3) y₂ = F_yB/(n₂ k_y2), beyond δ_s: y₂ = sgn δ_s + (F_yB − sgn n₂ k_y2 δ_s)/k_stop
    /// (4) φ₂ = [(m_B a_u + α m_B g)(h_B − h₂) + (M_R − F_S h₂) + W_B y₂] / [n₂ k_z2 b₂² − W_B (h_B − h₂)]
    /// (5) y₁ = (F_yB + 2 m_T a_u)/(n₁ k_y1)
    /// (6) φ₁ = [(m_B a_u + α m_B g)(h_B − h₁) + 2 m_T a_u (h_T − h₁) + (M_R − F_S h₁)
    ///          + W_B (y₁ + y₂ + φ₂ (h_B − h₂)) + 2 m_T g_n y₁]
    ///          / [n₁ k_z1 b₁² − W_B (h_B − h₁) − 2 m_T g_n (h_T − h₁)]
    /// (7) Δy_B = y₁ + φ₁ (h_B − h₁) + y₂ + φ₂ (h_B − h₂),  Δy_T = y₁ + φ₁ (h_T − h₁)
    /// (8) M = (m_B a_u + α m_B g) h_B + 2 m_T a_u h_T + M_R + W_B Δy_B + 2 m_T g_n Δy_T
    /// (9) D = 1 − (m g_n − F_L)/(m g) + M/(b m g)
    /// ```
    ///
    /// A roll denominator ≤ 0 gives [`DValue::UnstableSuspension`]. With
    /// [`SuspensionModel::Rigid`], Δy_B = Δy_T = 0.
    pub fn evaluate(&self, c: &Condition) -> Evaluation {
        self.evaluate_with_trig(c, c.direction_deg.to_radians().sin_cos())
    }

    /// [`RtriCase::evaluate`] with (sin β, cos β) given, for searches that
    /// hold β fixed. Inlined so that callers using only D drop the rest.
    #[inline]
    pub(crate) fn evaluate_with_trig(&self, c: &Condition, sin_cos_beta: (f64, f64)) -> Evaluation {
        let (wind, coeff) = self.relative_wind(c, sin_cos_beta);
        let q = wind.dynamic_pressure_pa;
        let (f_s, f_l) = (q * self.area * coeff.c_s, q * self.area * coeff.c_l);
        let m_r = q * self.area * self.height * coeff.c_m;
        let track = self.track[usize::from(c.wind_side == WindSide::TowardInnerRail)];
        let centripetal = c.train_speed_ms.powi(2) * track.curvature;
        let a_u = centripetal * track.cos_theta - G * track.sin_theta;
        let g_n = G * track.cos_theta + centripetal * track.sin_theta;
        let alpha = self.vibration_alpha(c.train_speed_ms);
        let body_inertial = self.m_b * (a_u + alpha * G);
        let load = Loading {
            f_s,
            f_l,
            m_r,
            a_u,
            g_n,
            body_inertial,
            f_yb: body_inertial + f_s,
            w_b: self.m_b * g_n - f_l,
        };
        let suspension = self.suspension_response(&load);
        let d = match suspension {
            SuspensionResponse::Rigid {
                overturning_moment_nm: m,
            }
            | SuspensionResponse::Flexible {
                overturning_moment_nm: m,
                ..
            } => DValue::Finite(self.wheel_load_reduction(&load, m)),
            SuspensionResponse::Unstable { .. } => DValue::UnstableSuspension,
        };
        Evaluation {
            condition: *c,
            d,
            terms: Terms {
                relative_wind_speed_ms: wind.speed_ms,
                yaw_angle_deg: wind.yaw_rad.to_degrees(),
                dynamic_pressure_pa: q,
                c_s: coeff.c_s,
                c_l: coeff.c_l,
                c_m: coeff.c_m,
                side_force_n: f_s,
                lift_n: f_l,
                rolling_moment_nm: m_r,
                vibration_alpha: alpha,
                cant_angle_deg: track.theta.to_degrees(),
                unbalanced_acceleration_ms2: a_u,
                normal_acceleration_ms2: g_n,
                body_lateral_force_n: load.f_yb,
                body_normal_load_n: load.w_b,
                suspension,
            },
        }
    }

    /// Relative wind (speed, yaw, dynamic pressure) and the coefficients at its yaw.
    #[inline]
    fn relative_wind(
        &self,
        c: &Condition,
        (sin_beta, cos_beta): (f64, f64),
    ) -> (RelativeWind, crate::physics::coefficients::Coefficients) {
        let ux = c.train_speed_ms + c.wind_speed_ms * cos_beta;
        let uy = c.wind_speed_ms * sin_beta;
        let speed2 = ux * ux + uy * uy;
        // No relative wind: no load, and the yaw angle is taken as β.
        let yaw_rad = if speed2 > 0.0 {
            uy.atan2(ux)
        } else {
            c.direction_deg.to_radians()
        };
        let wind = RelativeWind {
            speed_ms: speed2.sqrt(),
            yaw_rad,
            dynamic_pressure_pa: 0.5 * self.air_density * speed2,
        };
        (wind, self.yaw_table.at(yaw_rad))
    }

    /// Eq. (3)–(8), or the rigid car.
    #[inline]
    fn suspension_response(&self, l: &Loading) -> SuspensionResponse {
        let rigid_moment = l.body_inertial * self.h_b + 2.0 * self.m_t * l.a_u * self.h_t + l.m_r;
        if self.suspension == SuspensionModel::Rigid {
            return SuspensionResponse::Rigid {
                overturning_moment_nm: rigid_moment,
            };
        }
        let (y2, stopper_contact) = self.secondary_lateral(l.f_yb);
        let den2 = self.roll2 - l.w_b * (self.h_b - self.h2);
        if den2 <= 0.0 {
            return SuspensionResponse::Unstable {
                stage: Stage::Secondary,
                roll_denominator_nm: den2,
            };
        }
        let phi2 =
            (l.body_inertial * (self.h_b - self.h2) + (l.m_r - l.f_s * self.h2) + l.w_b * y2)
                / den2;
        let bogie_inertial = 2.0 * self.m_t * l.a_u;
        let y1 = (l.f_yb + bogie_inertial) / self.lateral1;
        let den1 = self.roll1
            - l.w_b * (self.h_b - self.h1)
            - 2.0 * self.m_t * l.g_n * (self.h_t - self.h1);
        if den1 <= 0.0 {
            return SuspensionResponse::Unstable {
                stage: Stage::Primary,
                roll_denominator_nm: den1,
            };
        }
        let body_above_secondary = y2 + phi2 * (self.h_b - self.h2);
        let phi1 = (l.body_inertial * (self.h_b - self.h1)
            + bogie_inertial * (self.h_t - self.h1)
            + (l.m_r - l.f_s * self.h1)
            + l.w_b * (y1 + body_above_secondary)
            + 2.0 * self.m_t * l.g_n * y1)
            / den1;
        let body_cg_shift = y1 + phi1 * (self.h_b - self.h1) + body_above_secondary;
        let bogie_cg_shift = y1 + phi1 * (self.h_t - self.h1);
        SuspensionResponse::Flexible {
            displacements: Displacements {
                secondary_lateral_m: y2,
                stopper_contact,
                secondary_roll_rad: phi2,
                primary_lateral_m: y1,
                primary_roll_rad: phi1,
                body_cg_shift_m: body_cg_shift,
                bogie_cg_shift_m: bogie_cg_shift,
            },
            overturning_moment_nm: rigid_moment
                + l.w_b * body_cg_shift
                + 2.0 * self.m_t * l.g_n * bogie_cg_shift,
        }
    }

    /// Eq. (3): y₂ with the stopper kink, and whether the stopper is in contact.
    fn secondary_lateral(&self, f_yb: f64) -> (f64, bool) {
        let free = f_yb / self.lateral2;
        if free.abs() <= self.stopper_clearance {
            return (free, false);
        }
        let sgn = f_yb.signum();
        let y2 = sgn * self.stopper_clearance
            + (f_yb - sgn * self.lateral2 * self.stopper_clearance) / self.stopper_stiffness;
        (y2, true)
    }

    /// Eq. (9): D = 1 − (m g_n − F_L)/(m g) + M/(b m g).
    fn wheel_load_reduction(&self, l: &Loading, overturning_moment: f64) -> f64 {
        let mg = self.car_mass() * G;
        1.0 - (self.car_mass() * l.g_n - l.f_l) / mg + overturning_moment / (self.b * mg)
    }
}

/// Relative wind seen from the car.
struct RelativeWind {
    speed_ms: f64,
    yaw_rad: f64,
    dynamic_pressure_pa: f64,
}
