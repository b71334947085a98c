//! The result of an encounter simulation (serialised as the API's and the
//! CLI's JSON).

use super::settings::Span;
use crate::physics::aero::Loads;
use crate::physics::coefficients::Structure;
use crate::physics::data_quality::DataQuality;
use crate::physics::encounter::TimeWindow;
use crate::physics::response::DMetrics;
use serde::Serialize;

/// D of one side or the worse side: the worst wheel, the worse bogie
/// average, the side average (`physics.md` §6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DValues {
    pub wheel: f64,
    pub bogie: f64,
    pub side: f64,
}

impl From<DMetrics> for DValues {
    fn from(d: DMetrics) -> Self {
        Self {
            wheel: d.wheel,
            bogie: d.bogie,
            side: d.side,
        }
    }
}

/// A car side: `left` or `right` in the direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

/// D_max over the pass, the worse side, metric by metric.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct DMax {
    /// Wheel loads low-pass filtered (`filter`): the D_max of `physics.md` §6.
    pub filtered: DValues,
    pub unfiltered: DValues,
    /// The side of the filtered worst wheel (the windward side).
    pub side: Side,
    /// Time of the filtered worst wheel's maximum, s (t = 0: closest approach).
    pub t_s: f64,
    /// Per side, [left, right].
    pub filtered_by_side: [DValues; 2],
    pub unfiltered_by_side: [DValues; 2],
}

/// D_S: the steady-wind reference (`physics.md` §6).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SteadyReference {
    /// Settled, time-averaged D of the filtered wheel loads, the worse side.
    pub d: DValues,
    /// Uniform wind speed: the encounter's V_max, m/s.
    pub wind_speed_ms: f64,
    /// The side the wind blows from (that of the encounter's dominant side force).
    pub wind_from: Side,
    /// Wind direction from the train's heading, positive toward its right (±90°).
    pub wind_direction_deg: f64,
    pub train_speed_kmh: f64,
    /// The steady loads at the reference point.
    pub loads: Loads,
    /// How D_S was found.
    pub method: SteadyMethod,
}

/// How D_S was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SteadyMethod {
    /// The steady loads ramped in, held and D averaged (`physics.md` §6).
    SettledRun,
    /// The car's equilibrium under the steady loads ([`super::Span::Trimmed`]).
    Equilibrium,
    /// The car does not stand the steady wind: its steady state under the
    /// steady loads has no solution and the settled run left the model's
    /// range (a runaway). D_S = 1 (wheel lift); the encounter's own D_max,
    /// a passing vortex being shorter than a steady wind, stands.
    Overturned,
}

/// One lift-off of one wheel (unfiltered wheel load zero).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LiftOffEvent {
    /// Axle 1–4 from the front.
    pub axle: usize,
    pub side: Side,
    pub start_s: f64,
    pub end_s: f64,
    pub duration_s: f64,
}

/// Lift-off over the pass: D = 1 is reported as "wheel lift", never D > 1.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct LiftOff {
    pub occurred: bool,
    /// `wheel lift` when a wheel lifted off, else null.
    pub wording: Option<&'static str>,
    /// Longest single lift-off, s.
    pub longest_s: f64,
    pub events: Vec<LiftOffEvent>,
}

/// One wheel over the pass.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct WheelResult {
    pub axle: usize,
    pub side: Side,
    /// P₀, N.
    pub static_load_n: f64,
    pub min_load_n: f64,
    pub d_max: f64,
    pub d_max_filtered: f64,
    pub t_max_filtered_s: f64,
    pub lift_off_s: f64,
}

/// One bogie's lateral bump stop over the pass.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct BumpStopResult {
    /// 1 front, 2 rear.
    pub bogie: usize,
    /// Signed largest lateral secondary deflection, m.
    pub max_deflection_m: f64,
    /// Contact intervals [start_s, end_s].
    pub contacts: Vec<[f64; 2]>,
}

/// One point of the decimated time series (pass only).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SeriesPoint {
    pub t_s: f64,
    /// Unfiltered wheel loads, N, wheel index 2·(axle − 1) + (0 left, 1 right).
    pub wheel_loads_n: Vec<f64>,
    /// D per wheel (unfiltered), same order.
    pub d: Vec<f64>,
    pub f_s_n: f64,
    pub f_l_n: f64,
    pub m_r_nm: f64,
    pub m_y_nm: f64,
    pub m_z_nm: f64,
    pub body_roll_rad: f64,
    pub body_lateral_m: f64,
}

impl SeriesPoint {
    /// CSV column names, in the order of [`SeriesPoint::csv_values`].
    pub fn csv_columns() -> Vec<String> {
        let mut c = vec!["t_s".to_string()];
        for kind in ["p", "d"] {
            for axle in 1..=4 {
                for side in ["l", "r"] {
                    c.push(format!(
                        "{kind}{axle}{side}{}",
                        if kind == "p" { "_n" } else { "" }
                    ));
                }
            }
        }
        c.extend(
            [
                "f_s_n",
                "f_l_n",
                "m_r_nm",
                "m_y_nm",
                "m_z_nm",
                "body_roll_rad",
                "body_lateral_m",
            ]
            .map(String::from),
        );
        c
    }

    pub fn csv_values(&self) -> Vec<String> {
        let mut v = vec![self.t_s.to_string()];
        v.extend(self.wheel_loads_n.iter().map(f64::to_string));
        v.extend(self.d.iter().map(f64::to_string));
        v.extend(
            [
                self.f_s_n,
                self.f_l_n,
                self.m_r_nm,
                self.m_y_nm,
                self.m_z_nm,
                self.body_roll_rad,
                self.body_lateral_m,
            ]
            .map(|x| x.to_string()),
        );
        v
    }
}

/// The result of one encounter simulation.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct EncounterResult {
    pub model_version: &'static str,
    /// The worse of the vehicle's and the coefficients' quality
    /// (`DataQuality::combined`): `measured` only when both are measured.
    pub data_quality: DataQuality,
    pub vehicle_id: String,
    pub coefficients_id: String,
    pub structure: Structure,
    /// The wheel-load filter of the filtered D.
    pub filter: &'static str,
    pub method: &'static str,
    pub step_s: f64,
    /// The car's RK4 stability limit at its speed, s (`step_s` is at most this).
    pub step_limit_s: f64,
    pub event_substeps: usize,
    pub strips: usize,
    pub train_speed_kmh: f64,
    /// True when |u_rel| < 0.5 m/s: the start loads settled and held.
    pub steady: bool,
    pub window: TimeWindow,
    /// The whole window or its trimmed span.
    pub span: Span,
    /// The pass simulated: its first and last time, s (t = 0: closest approach).
    pub pass_s: [f64; 2],
    /// The run ended here, s, before the end of the pass: the car left the
    /// model's range (a runaway) while a wheel was off the rail, i.e. it was
    /// overturning. Everything in the result holds up to then, the lift-off
    /// with its wording "wheel lift" included. Absent: the pass ran to its
    /// end. A runaway with every wheel on the rail is an error, never a
    /// result.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ended_s: Option<f64>,
    /// Settle before the pass: ramp + hold, s.
    pub settle_s: f64,
    /// Simulated time of the encounter run, settle + pass, s.
    pub simulated_s: f64,
    /// Integration steps of the encounter and of the steady run.
    pub steps: usize,
    pub d_max: DMax,
    pub d_s: SteadyReference,
    /// DAF = D_max (filtered) / D_S, metric by metric; null when a D_S ≤ 0.
    pub daf: Option<DValues>,
    pub lift_off: LiftOff,
    pub wheels: Vec<WheelResult>,
    pub bump_stops: Vec<BumpStopResult>,
    /// Signed largest body roll (rad, the body's rotation about x̂, right-handed:
    /// positive raises the left side) and lateral CG displacement (m, positive toward the left).
    pub body_roll_max_rad: f64,
    pub body_lateral_max_m: f64,
    /// Decimated series of the pass (with `include_series`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<Vec<SeriesPoint>>,
}

/// The side of wheel index 2·(axle − 1) + (0 left, 1 right).
pub(super) fn side_of(wheel: usize) -> Side {
    if wheel.is_multiple_of(2) {
        Side::Left
    } else {
        Side::Right
    }
}
