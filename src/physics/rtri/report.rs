//! Requests and results of the RTRI computations, shared by the CLI
//! (`tornado-guard rtri`) and the HTTP API: a request deserialises with
//! unknown fields rejected, [`RtriRequest::validate`] names every bad field
//! by JSON pointer, and the result serialises to exactly what the CLI prints.

use super::constants::{AIR_DENSITY_KG_M3, MODEL_NAME};
use super::critical::CriticalWind;
use super::equation::{Condition, DValue, RtriCase, SuspensionModel, Terms};
use super::section::{Section, WindSide};
use crate::physics::MODEL_VERSION;
use crate::physics::coefficients::{FieldError, Structure};
use crate::physics::data_quality::DataQuality;
use crate::physics::rolling_stock::RollingStock;
use serde::{Deserialize, Serialize};

fn default_structure() -> Structure {
    Structure::Flat
}
fn default_d_limit() -> f64 {
    1.0
}
fn default_air_density() -> f64 {
    AIR_DENSITY_KG_M3
}
fn default_step_kmh() -> f64 {
    10.0
}

/// Upper bound accepted for wind speeds (m/s): the U_cr search range.
const MAX_WIND_INPUT_MS: f64 = super::critical::MAX_WIND_MS;

/// D with its terms and U_cr for one vehicle, structure, section and point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RtriRequest {
    pub vehicle: RollingStock,
    #[serde(default = "default_structure")]
    pub structure: Structure,
    /// Omit for straight track.
    #[serde(default)]
    pub curve_radius_m: Option<f64>,
    #[serde(default)]
    #[schema(minimum = 0.0)]
    pub cant_m: f64,
    /// U, m/s.
    #[schema(minimum = 0.0, maximum = 150.0)]
    pub wind_speed_ms: f64,
    /// V, km/h.
    #[schema(minimum = 0.0, maximum = 1000.0)]
    pub train_speed_kmh: f64,
    /// β, degrees in [0, 180] from the heading (90: pure crosswind); 90 by
    /// default. Not together with `worst_direction`.
    #[serde(default)]
    #[schema(minimum = 0.0, maximum = 180.0)]
    pub direction_deg: Option<f64>,
    /// Evaluate D at the direction that maximises it.
    #[serde(default)]
    pub worst_direction: bool,
    /// D_lim for the critical wind speed; 1 (windward wheel unloaded).
    #[serde(default = "default_d_limit")]
    #[schema(exclusive_minimum = 0.0, maximum = 1.0)]
    pub d_limit: f64,
    #[serde(default = "default_air_density")]
    #[schema(exclusive_minimum = 0.0, maximum = 2.0)]
    pub air_density_kg_m3: f64,
}

/// The characteristic wind curve: U_cr against running speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CurveRequest {
    pub vehicle: RollingStock,
    #[serde(default = "default_structure")]
    pub structure: Structure,
    #[serde(default)]
    pub curve_radius_m: Option<f64>,
    #[serde(default)]
    #[schema(minimum = 0.0)]
    pub cant_m: f64,
    #[serde(default = "default_d_limit")]
    #[schema(exclusive_minimum = 0.0, maximum = 1.0)]
    pub d_limit: f64,
    #[serde(default = "default_air_density")]
    #[schema(exclusive_minimum = 0.0, maximum = 2.0)]
    pub air_density_kg_m3: f64,
    /// Speed step of the curve, km/h (the vehicle's maximum speed is always included).
    #[serde(default = "default_step_kmh")]
    #[schema(minimum = 1.0, maximum = 100.0)]
    pub step_kmh: f64,
}

/// What every result says about its model and data.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct CaseInfo {
    /// "RTRI detailed equation (reconstructed)".
    pub model: &'static str,
    pub model_version: &'static str,
    pub vehicle_id: String,
    /// The vehicle's `data_quality` (`representative` for the shipped sets).
    pub data_quality: DataQuality,
    pub structure: Structure,
    pub coefficient_set_id: String,
    pub coefficient_data_quality: DataQuality,
    pub curve_radius_m: Option<f64>,
    pub cant_m: f64,
    pub d_limit: f64,
    pub air_density_kg_m3: f64,
}

/// D on one wind side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SideD {
    pub wind_side: WindSide,
    pub d: DValue,
}

/// How the direction of `d` was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DirectionMode {
    /// As requested (default 90°).
    Given,
    /// The direction (and wind side) that maximises D at this wind speed.
    WorstForD,
}

/// The same point by the rigid car and by Kunieda's formula.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Comparison {
    /// Detailed equation with rigid suspension, same direction and side.
    pub rigid_d: DValue,
    pub rigid_critical_wind_speed_ms: Option<f64>,
    /// Kunieda (1972), wind normal to the car at U, y_G = 0.
    pub kunieda_d: f64,
}

/// Result of an [`RtriRequest`].
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct RtriReport {
    #[serde(flatten)]
    pub info: CaseInfo,
    pub wind_speed_ms: f64,
    pub train_speed_kmh: f64,
    /// β at which `d` is evaluated.
    pub direction_deg: f64,
    pub direction_mode: DirectionMode,
    /// The (worse) wind side `d` is reported for.
    pub wind_side: WindSide,
    /// D, or `"infinity"` for an unstable suspension (see `terms.suspension`).
    pub d: DValue,
    pub terms: Terms,
    /// D on each wind side at `direction_deg`.
    pub d_by_side: Vec<SideD>,
    /// U_cr at D = d_limit, minimised over direction and wind side
    /// (0 when D ≥ d_limit without wind, null above 150 m/s).
    pub critical_wind_speed_ms: Option<f64>,
    pub critical_wind: CriticalWind,
    pub worst_direction_deg: f64,
    pub worst_wind_side: WindSide,
    /// U_cr at `direction_deg` (worse side).
    pub critical_wind_speed_at_direction_ms: Option<f64>,
    pub critical_wind_at_direction: CriticalWind,
    pub comparison: Comparison,
}

/// One point of the characteristic wind curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct CurvePoint {
    pub train_speed_kmh: f64,
    /// U_cr at β = 90° (worse side).
    pub critical_wind_speed_90_ms: Option<f64>,
    /// U_cr at the worst direction and side.
    pub critical_wind_speed_ms: Option<f64>,
    pub worst_direction_deg: f64,
    pub worst_wind_side: WindSide,
}

/// Result of a [`CurveRequest`].
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct CurveReport {
    #[serde(flatten)]
    pub info: CaseInfo,
    pub max_speed_kmh: f64,
    pub step_kmh: f64,
    pub points: Vec<CurvePoint>,
}

/// The fields both requests share: the case they describe.
struct CaseInputs<'a> {
    vehicle: &'a RollingStock,
    structure: Structure,
    section: Section,
    d_limit: f64,
    air_density: f64,
}

impl CaseInputs<'_> {
    /// Checks shared by both requests.
    fn validate(&self) -> Vec<FieldError> {
        let (vehicle, structure) = (self.vehicle, self.structure);
        let mut errors: Vec<FieldError> = vehicle
            .validate()
            .into_iter()
            .map(|e| e.under("/vehicle"))
            .collect();
        if errors.is_empty() {
            if vehicle.coefficients(structure).is_none() {
                errors.push(FieldError::new(
                    "/structure",
                    format!(
                        "vehicle `{}` has no coefficient set for `{structure}`",
                        vehicle.id
                    ),
                ));
            }
            errors.extend(self.section.validate(vehicle.contact_half_distance_m));
        }
        if !(self.d_limit.is_finite() && self.d_limit > 0.0 && self.d_limit <= 1.0) {
            errors.push(FieldError::new("/d_limit", "must be in (0, 1]"));
        }
        let rho = self.air_density;
        if !(rho.is_finite() && rho > 0.0 && rho <= 2.0) {
            errors.push(FieldError::new(
                "/air_density_kg_m3",
                "must be in (0, 2] kg/m³",
            ));
        }
        errors
    }

    /// The case of a validated request.
    fn case(&self) -> RtriCase {
        RtriCase::new(self.vehicle, self.structure, self.section)
            .expect("validated: the vehicle, the section and the set for the structure")
            .with_air_density(self.air_density)
    }

    /// What the result says about its model and data.
    fn info(&self) -> CaseInfo {
        let set = self
            .vehicle
            .coefficients(self.structure)
            .expect("validated: the vehicle has a set for the structure");
        CaseInfo {
            model: MODEL_NAME,
            model_version: MODEL_VERSION,
            vehicle_id: self.vehicle.id.clone(),
            data_quality: self.vehicle.data_quality,
            structure: self.structure,
            coefficient_set_id: set.id.clone(),
            coefficient_data_quality: set.data_quality,
            curve_radius_m: self.section.curve_radius_m,
            cant_m: self.section.cant_m,
            d_limit: self.d_limit,
            air_density_kg_m3: self.air_density,
        }
    }
}

/// The lowest U_cr over the section's wind sides at one direction.
fn critical_over_sides(
    case: &RtriCase,
    direction_deg: f64,
    train_speed_ms: f64,
    d_limit: f64,
) -> (CriticalWind, WindSide) {
    case.section()
        .wind_sides()
        .iter()
        .map(|&side| {
            let c = case.critical_wind_speed(direction_deg, train_speed_ms, side, d_limit);
            (c, side)
        })
        .reduce(|a, b| {
            if b.0.ordering_ms() < a.0.ordering_ms() {
                b
            } else {
                a
            }
        })
        .expect("a section has at least one wind side")
}

fn non_negative(errors: &mut Vec<FieldError>, pointer: &str, v: f64, max: f64) {
    if !(v.is_finite() && (0.0..=max).contains(&v)) {
        errors.push(FieldError::new(pointer, format!("must be in [0, {max}]")));
    }
}

/// The case methods of a request with the case fields (`vehicle`,
/// `structure`, `curve_radius_m`, `cant_m`, `d_limit`,
/// `air_density_kg_m3`, declared alike in each): one definition for
/// [`RtriRequest`] and [`CurveRequest`].
macro_rules! case_request {
    ($($request:ty),*) => {$(
        impl $request {
            pub fn section(&self) -> Section {
                Section {
                    curve_radius_m: self.curve_radius_m,
                    cant_m: self.cant_m,
                }
            }

            /// The case fields of the request.
            fn inputs(&self) -> CaseInputs<'_> {
                CaseInputs {
                    vehicle: &self.vehicle,
                    structure: self.structure,
                    section: self.section(),
                    d_limit: self.d_limit,
                    air_density: self.air_density_kg_m3,
                }
            }

            /// The case of a valid request, or every problem with it.
            fn valid_case(&self) -> Result<RtriCase, Vec<FieldError>> {
                let errors = self.validate();
                if !errors.is_empty() {
                    return Err(errors);
                }
                Ok(self.inputs().case())
            }
        }
    )*};
}

case_request!(RtriRequest, CurveRequest);

impl RtriRequest {
    /// Every problem with the request, by JSON pointer; empty when valid.
    pub fn validate(&self) -> Vec<FieldError> {
        let mut errors = self.inputs().validate();
        non_negative(
            &mut errors,
            "/wind_speed_ms",
            self.wind_speed_ms,
            MAX_WIND_INPUT_MS,
        );
        non_negative(
            &mut errors,
            "/train_speed_kmh",
            self.train_speed_kmh,
            1000.0,
        );
        if let Some(beta) = self.direction_deg {
            non_negative(&mut errors, "/direction_deg", beta, 180.0);
            if self.worst_direction {
                errors.push(FieldError::new(
                    "/worst_direction",
                    "give either `direction_deg` or `worst_direction`, not both",
                ));
            }
        }
        errors
    }

    /// Validate and compute the report.
    pub fn run(&self) -> Result<RtriReport, Vec<FieldError>> {
        let case = self.valid_case()?;
        let v = self.train_speed_kmh / 3.6;
        let (direction_deg, mode) = if self.worst_direction {
            let worst = case.worst_d(self.wind_speed_ms, v);
            (worst.direction_deg, DirectionMode::WorstForD)
        } else {
            (self.direction_deg.unwrap_or(90.0), DirectionMode::Given)
        };
        let evaluations: Vec<_> = case
            .section()
            .wind_sides()
            .iter()
            .map(|&wind_side| {
                case.evaluate(&Condition {
                    wind_speed_ms: self.wind_speed_ms,
                    direction_deg,
                    train_speed_ms: v,
                    wind_side,
                })
            })
            .collect();
        let worse = *evaluations
            .iter()
            .reduce(|a, b| if b.d.value() > a.d.value() { b } else { a })
            .expect("a section has at least one wind side");
        let side = worse.condition.wind_side;
        let worst = case.worst_direction(v, self.d_limit);
        let (at_direction, _) = critical_over_sides(&case, direction_deg, v, self.d_limit);
        let rigid = case.clone().with_suspension(SuspensionModel::Rigid);
        Ok(RtriReport {
            info: self.inputs().info(),
            wind_speed_ms: self.wind_speed_ms,
            train_speed_kmh: self.train_speed_kmh,
            direction_deg,
            direction_mode: mode,
            wind_side: side,
            d: worse.d,
            terms: worse.terms,
            d_by_side: evaluations
                .iter()
                .map(|e| SideD {
                    wind_side: e.condition.wind_side,
                    d: e.d,
                })
                .collect(),
            critical_wind_speed_ms: worst.critical_wind.speed_ms(),
            critical_wind: worst.critical_wind,
            worst_direction_deg: worst.direction_deg,
            worst_wind_side: worst.wind_side,
            critical_wind_speed_at_direction_ms: at_direction.speed_ms(),
            critical_wind_at_direction: at_direction,
            comparison: Comparison {
                rigid_d: rigid.evaluate(&worse.condition).d,
                rigid_critical_wind_speed_ms: rigid
                    .critical_wind_speed(direction_deg, v, side, self.d_limit)
                    .speed_ms(),
                kunieda_d: case.kunieda_d(self.wind_speed_ms, v, side),
            },
        })
    }
}

impl CurveRequest {
    /// Every problem with the request, by JSON pointer; empty when valid.
    pub fn validate(&self) -> Vec<FieldError> {
        let mut errors = self.inputs().validate();
        if !(self.step_kmh.is_finite() && self.step_kmh >= 1.0 && self.step_kmh <= 100.0) {
            errors.push(FieldError::new("/step_kmh", "must be in [1, 100] km/h"));
        }
        errors
    }

    /// The running speeds of the curve: 0, step, 2·step, … and the maximum.
    fn speeds_kmh(&self) -> Vec<f64> {
        let max = self.vehicle.max_speed_kmh;
        let n = (max / self.step_kmh).floor() as usize;
        let mut speeds: Vec<f64> = (0..=n).map(|k| k as f64 * self.step_kmh).collect();
        if speeds.last().is_some_and(|&v| v < max) {
            speeds.push(max);
        }
        speeds
    }

    /// Validate and compute the characteristic wind curve.
    pub fn run(&self) -> Result<CurveReport, Vec<FieldError>> {
        let case = self.valid_case()?;
        let points = self
            .speeds_kmh()
            .into_iter()
            .map(|kmh| {
                let v = kmh / 3.6;
                let worst = case.worst_direction(v, self.d_limit);
                let (at90, _) = critical_over_sides(&case, 90.0, v, self.d_limit);
                CurvePoint {
                    train_speed_kmh: kmh,
                    critical_wind_speed_90_ms: at90.speed_ms(),
                    critical_wind_speed_ms: worst.critical_wind.speed_ms(),
                    worst_direction_deg: worst.direction_deg,
                    worst_wind_side: worst.wind_side,
                }
            })
            .collect();
        Ok(CurveReport {
            info: self.inputs().info(),
            max_speed_kmh: self.vehicle.max_speed_kmh,
            step_kmh: self.step_kmh,
            points,
        })
    }
}
