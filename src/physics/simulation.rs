//! The encounter simulation of the 42-DOF model (`physics.md` §3, §6,
//! `vehicle-model.md` §2): settle, ramp, pass.
//!
//! 1. The vehicle starts in its gravity equilibrium (solved, not guessed).
//! 2. Settle: the loads of the encounter's start position L(t_start) are
//!    ramped in by a raised cosine over [`SETTLE_RAMP_S`], then held for
//!    [`SETTLE_HOLD_S`] (`physics.md` §3: ≥ 3 s, ≥ 2 s).
//! 3. Pass: the strip-integrated loads L(t) of the encounter, t from
//!    t_start to t_end of its window ([`TimeWindow`]); t = 0 is closest approach.
//!
//! The response (D, lift-off, bump stops, body motion) is tracked over the
//! pass only; the wheel-load filter runs from the first step, so it enters
//! the pass settled. D_S is the same model under a steady uniform wind of
//! V_max at 90° from the side of the encounter's dominant load (the sign of
//! F_S at its largest |F_S| over the pass), the train at V_v; DAF = D_max / D_S.
//!
//! The loads are tabulated once per integration step on the pass grid and
//! interpolated (cubic Hermite, Catmull–Rom tangents) at the RK4 mid-stages
//! and sub-steps: exact at the grid points, fourth-order accurate between.
//!
//! A numerical failure (non-finite state, runaway, equilibrium) is an
//! [`EncounterError::Numerical`], never a D. Pure: no I/O.

use crate::physics::MODEL_VERSION;
use crate::physics::aero::{Loads, StripCar, strip_count};
use crate::physics::coefficients::{CoefficientSet, FieldError, Structure};
use crate::physics::data_quality::DataQuality;
use crate::physics::encounter::{Encounter, TimeWindow};
use crate::physics::load_series::MAX_STRIPS;
use crate::physics::response::{DMetrics, FILTER_DESCRIPTION, Interval, ResponseTracker};
use crate::physics::rolling_stock::RollingStock;
use crate::physics::vehicle::bodies::State;
use crate::physics::vehicle::equilibrium::Equilibrium;
use crate::physics::vehicle::integrate::{
    self, Method, REFINE_LOAD_FRACTION, Settings, check_state, raised_cosine, rk4_step, sample,
};
use crate::physics::vehicle::stability::{self, StepLimit};
use crate::physics::vehicle::{Vehicle, VehicleError};
use crate::physics::wind_field::UniformWind;
use serde::Serialize;

/// Default RK4 step, s (see `docs/vehicle-model.md`: |ΔD_max| against h/4).
pub const DEFAULT_STEP_S: f64 = 1e-3;
/// Step of a standing car, s: below the regularisation speed V_r the creep
/// makes the wheelset spin mode stiff (λ ≈ 1.3×10⁴ s⁻¹, RK4 limit ≈ 0.2 ms,
/// `docs/vehicle-model.md` §2); λ falls as 1/V above V_r.
pub const STANDING_STEP_S: f64 = 1e-4;

/// The default step for a train at `speed` m/s: 0.1 ms × max(V, V_r)/V_r
/// (half the creep mode's RK4 limit), at most [`DEFAULT_STEP_S`] (reached
/// at 20 m/s for V_r = 2 m/s). At 1 ms a standing car's D_S was 0.0046 off
/// the 0.2 ms value; at 120 km/h 1 ms is within 2e-4 of h/4.
pub fn default_step(speed: f64, regularisation_speed: f64) -> f64 {
    capped_step(speed, regularisation_speed, DEFAULT_STEP_S)
}

/// The step rule of [`default_step`] with another cap: 0.1 ms ×
/// max(V, V_r)/V_r, at most `cap` s (the parameter study caps at 2 ms).
pub fn capped_step(speed: f64, regularisation_speed: f64, cap: f64) -> f64 {
    let v_r = regularisation_speed.max(1e-3);
    (STANDING_STEP_S * speed.max(v_r) / v_r).min(cap)
}

/// Default sub-steps of a step near or in a lift-off (0.1 ms at the default step).
pub const DEFAULT_EVENT_SUBSTEPS: usize = 10;
/// Settle: raised-cosine ramp of the start loads, then hold (`physics.md` §3:
/// ≥ 3 s, ≥ 2 s). Longer than the minimum: the shipped commuter car's
/// lateral/roll mode against the bump stop (≈ 0.7 Hz) is lightly damped
/// (ζ ≈ 3 %), and after a 3 s ramp and 2 s hold its transient still added
/// ≈ 1.6 % to D_max of a constant wind (`docs/vehicle-model.md`).
pub const SETTLE_RAMP_S: f64 = 5.0;
pub const SETTLE_HOLD_S: f64 = 10.0;
/// D_S: after the same ramp and hold, D of the filtered wheel loads is
/// averaged over this long (several periods of the slowest mode).
pub const STEADY_AVERAGE_S: f64 = 5.0;
/// The pass of a steady encounter (|u_rel| < 0.5 m/s): the start loads held this long.
pub const STEADY_PASS_S: f64 = STEADY_AVERAGE_S;
/// Largest step accepted for any car, s. The car's own RK4 stability limit
/// at its speed ([`stability::rk4_step_limit`], 2.448 ms for the shipped
/// commuter car at 120 km/h, 0.155 ms standing) refuses more before the run
/// starts.
pub const MAX_STEP_S: f64 = 0.01;
/// The default step is at most this share of the car's stability limit.
/// The speed rule is 0.64 (commuter car) and 0.66 (Shinkansen car) of the
/// shipped cars' limits from standing to 72 km/h (both scale with
/// max(V, V_r)), and less above, so it stands for them; a car with a lower
/// limit gets two thirds of it.
pub const DEFAULT_STEP_SHARE: f64 = 2.0 / 3.0;
/// Longest simulated time (settle + pass) one request may ask for, s.
pub const MAX_SIMULATED_S: f64 = 300.0;
/// Most integration steps (encounter and steady run together), about 10 s of one core.
pub const MAX_STEPS: usize = 2_000_000;
/// Points of the decimated time series: at most this many + 1 (every step of a shorter pass).
pub const SERIES_POINTS: usize = 2_000;

/// How to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncounterSettings {
    /// RK4 step h, s; `None`: [`default_step`] for the train's speed.
    pub step_s: Option<f64>,
    /// Sub-steps of a step that starts with a wheel load below 10 % of P₀.
    pub event_substeps: usize,
    /// Return the decimated time series.
    pub include_series: bool,
    /// The largest run accepted.
    pub limits: RunLimits,
}

impl Default for EncounterSettings {
    fn default() -> Self {
        Self {
            step_s: None,
            event_substeps: DEFAULT_EVENT_SUBSTEPS,
            include_series: false,
            limits: RunLimits::default(),
        }
    }
}

/// The largest run a simulation accepts: a longer one is refused before it
/// starts. The default ([`MAX_SIMULATED_S`], [`MAX_STEPS`]) bounds a request
/// to the service; offline studies may allow more.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunLimits {
    /// Settle + pass, s.
    pub max_simulated_s: f64,
    /// Integration steps of the encounter and the steady run together.
    pub max_steps: usize,
}

impl Default for RunLimits {
    fn default() -> Self {
        Self {
            max_simulated_s: MAX_SIMULATED_S,
            max_steps: MAX_STEPS,
        }
    }
}

/// Why there is no result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EncounterError {
    /// Bad input, each error with the JSON pointer of its field in the
    /// request (`/vehicle/…`, `/encounter/…`, `/coefficients/…`, `/structure`, `/dt_s`).
    #[error("invalid input: {}", crate::physics::coefficients::join_errors(.0))]
    Invalid(Vec<FieldError>),
    /// The model failed numerically: never a D (`vehicle-model.md` §2).
    #[error("numerical failure: {0}")]
    Numerical(#[from] VehicleError),
    /// The caller's progress callback asked to stop.
    #[error("cancelled at {fraction:.0}% of the simulation", fraction = .0 * 100.0)]
    Cancelled(f64),
}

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
    /// The worse of the vehicle's and the coefficients' ([`DataQuality::combined`]):
    /// `measured` only when both are measured.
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

fn side_of(wheel: usize) -> Side {
    if wheel.is_multiple_of(2) {
        Side::Left
    } else {
        Side::Right
    }
}

/// Loads tabulated at t₀ + k·h, interpolated by cubic Hermite with
/// Catmull–Rom tangents (one-sided at the ends), constant outside.
struct LoadTable {
    t0: f64,
    h: f64,
    values: Vec<[f64; 5]>,
}

impl LoadTable {
    fn at(&self, t: f64) -> Loads {
        let n = self.values.len();
        let x = (t - self.t0) / self.h;
        if n == 1 || x <= 0.0 {
            return Loads::from_array(self.values[0]);
        }
        if x >= (n - 1) as f64 {
            return Loads::from_array(self.values[n - 1]);
        }
        let k = x.floor() as usize;
        let s = x - k as f64;
        if s == 0.0 {
            return Loads::from_array(self.values[k]);
        }
        let (p0, p1) = (&self.values[k], &self.values[k + 1]);
        let prev = if k > 0 { &self.values[k - 1] } else { p0 };
        let next = if k + 2 < n { &self.values[k + 2] } else { p1 };
        let (dp, dn) = (
            if k > 0 { 2.0 } else { 1.0 },
            if k + 2 < n { 2.0 } else { 1.0 },
        );
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        Loads::from_array(std::array::from_fn(|i| {
            let m0 = (p1[i] - prev[i]) / dp;
            let m1 = (next[i] - p0[i]) / dn;
            h00 * p0[i] + h10 * m0 + h01 * p1[i] + h11 * m1
        }))
    }
}

/// The load input of the whole run on the simulation clock τ ≥ 0: settle
/// (ramped start loads, then held) for τ < `settle`, then the pass table at
/// t = t_start + (τ − settle).
struct RunLoads<'a> {
    table: &'a LoadTable,
    settle: f64,
}

impl RunLoads<'_> {
    fn at(&self, tau: f64) -> Loads {
        if tau < self.settle {
            Loads::from_array(self.table.values[0]).scaled(raised_cosine(tau, 0.0, SETTLE_RAMP_S))
        } else {
            self.table.at(self.table.t0 + (tau - self.settle))
        }
    }
}

/// D_S (`physics.md` §6): from the gravity equilibrium, the steady loads
/// ramped in and held as in the settle, then D of the filtered wheel loads
/// averaged over [`STEADY_AVERAGE_S`]; each metric, the worse side.
fn steady_reference(
    step: f64,
    vehicle: &Vehicle,
    equilibrium: &State,
    loads: &Loads,
    settings: &EncounterSettings,
) -> Result<DMetrics, VehicleError> {
    let hold_end = SETTLE_RAMP_S + SETTLE_HOLD_S;
    let run = Settings {
        method: Method::Rk4,
        step,
        duration: hold_end + STEADY_AVERAGE_S,
        average_from: Some(hold_end),
        trace_every: 0,
        event_substeps: settings.event_substeps,
    };
    let input = |t: f64| loads.scaled(raised_cosine(t, 0.0, SETTLE_RAMP_S));
    integrate::simulate(vehicle, equilibrium, &input, &run)?
        .response
        .settled()
        .ok_or_else(|| VehicleError::Settings("no averaging samples".into()))
}

/// Checked inputs: the model, the coefficient set and the kinematics.
pub(super) struct Prepared<'a> {
    pub(super) vehicle: Vehicle,
    pub(super) coefficients: &'a CoefficientSet,
    structure: Structure,
    pub(super) kin: crate::physics::encounter::Kinematics,
    pub(super) strips: usize,
}

/// Validate the inputs of an encounter run (every error with its JSON
/// pointer) and build the model at the train's speed.
pub(super) fn prepare<'a>(
    stock: &'a RollingStock,
    encounter: &Encounter,
    structure: Structure,
    coefficients: Option<&'a CoefficientSet>,
    settings: &EncounterSettings,
) -> Result<Prepared<'a>, EncounterError> {
    let mut errors: Vec<FieldError> = stock
        .validate()
        .into_iter()
        .map(|e| e.under("/vehicle"))
        .collect();
    let kin = match encounter.kinematics() {
        Ok(k) => Some(k),
        Err(e) => {
            errors.extend(e.into_iter().map(|f| f.under("/encounter")));
            None
        }
    };
    let set = match coefficients {
        Some(set) => {
            if let Err(e) = set.validate() {
                errors.extend(e.into_iter().map(|f| f.under("/coefficients")));
            }
            Some(set)
        }
        None => {
            let set = stock.coefficients(structure);
            if set.is_none() {
                errors.push(FieldError::new(
                    "/structure",
                    format!(
                        "the vehicle has no aerodynamic coefficients for `{}`; give `coefficients`",
                        structure.as_str()
                    ),
                ));
            }
            set
        }
    };
    let h = settings.step_s.unwrap_or(DEFAULT_STEP_S);
    if !(h.is_finite() && h > 0.0 && h <= MAX_STEP_S) {
        errors.push(FieldError::new(
            "/dt_s",
            format!("must be a finite number > 0 and <= {MAX_STEP_S}"),
        ));
    }
    if !(1..=100).contains(&settings.event_substeps) {
        errors.push(FieldError::new("/event_substeps", "must be in 1..=100"));
    }
    let (Some(kin), Some(set)) = (kin, set) else {
        return Err(EncounterError::Invalid(errors));
    };
    if !errors.is_empty() {
        return Err(EncounterError::Invalid(errors));
    }
    let strips = strip_count(set.reference_length_m, encounter.core_radius_m);
    if strips > MAX_STRIPS {
        return Err(EncounterError::Invalid(vec![FieldError::new(
            "/encounter/core_radius_m",
            format!("too small for this car: more than {MAX_STRIPS} strips of at most R_c/10"),
        )]));
    }
    let vehicle = Vehicle::from_rolling_stock(stock)
        .and_then(|v| v.with_speed(encounter.train_speed_kmh / 3.6))
        .map_err(|e| EncounterError::Invalid(vec![FieldError::new("/vehicle", e.to_string())]))?
        .with_load_reference_height(set.moment_reference_height_m);
    Ok(Prepared {
        vehicle,
        coefficients: set,
        structure: coefficients.map_or(structure, |s| s.structure),
        kin,
        strips,
    })
}

/// The RK4 step of a run and the car's stability limit at its speed
/// ([`stability::rk4_step_limit`]): the `chosen` step, refused at `/dt_s`
/// beyond the limit, or the speed rule [`default_step`] held within
/// [`DEFAULT_STEP_SHARE`] of the limit.
fn run_step(
    chosen: Option<f64>,
    vehicle: &Vehicle,
    eq: &Equilibrium,
    train_speed_kmh: f64,
) -> Result<(f64, StepLimit), EncounterError> {
    let limit = stability::rk4_step_limit(vehicle, eq).ok_or(VehicleError::Eigenvalues)?;
    let Some(h) = chosen else {
        let rule = default_step(
            vehicle.speed(),
            vehicle.parameters().contact.regularisation_speed_m_per_s,
        );
        return Ok((rule.min(DEFAULT_STEP_SHARE * limit.max_step_s), limit));
    };
    if h > limit.max_step_s {
        return Err(EncounterError::Invalid(vec![FieldError::new(
            "/dt_s",
            format!(
                "{:.3} ms is beyond this car's RK4 stability limit at {train_speed_kmh} km/h, \
                 {:.3} ms (set by {}): RK4 would return finite but wrong wheel loads",
                h * 1e3,
                limit.max_step_s * 1e3,
                limit.mode()
            ),
        )]));
    }
    Ok((h, limit))
}

/// Simulate `encounter` with the rolling stock `vehicle`: the coefficient
/// set is `coefficients` when given, else the vehicle's set for `structure`.
pub fn simulate_encounter(
    vehicle: &RollingStock,
    encounter: &Encounter,
    structure: Structure,
    coefficients: Option<&CoefficientSet>,
    settings: &EncounterSettings,
) -> Result<EncounterResult, EncounterError> {
    simulate_encounter_with_progress(
        vehicle,
        encounter,
        structure,
        coefficients,
        settings,
        &mut |_| true,
    )
}

/// [`simulate_encounter`], calling `progress(fraction done)` about every 1 %
/// of the steps; returning false stops with [`EncounterError::Cancelled`].
pub fn simulate_encounter_with_progress(
    stock: &RollingStock,
    encounter: &Encounter,
    structure: Structure,
    coefficients: Option<&CoefficientSet>,
    settings: &EncounterSettings,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<EncounterResult, EncounterError> {
    let p = prepare(stock, encounter, structure, coefficients, settings)?;
    let set = p.coefficients;
    let vehicle = &p.vehicle;
    let eq = vehicle.static_equilibrium()?;
    let (h, limit) = run_step(settings.step_s, vehicle, &eq, encounter.train_speed_kmh)?;
    let car = StripCar::new(set, encounter.air_density_kg_m3, p.strips);
    let steady = p.kin.is_steady();
    let window = p.kin.time_window(&car);
    let (t_start, pass) = if steady {
        (0.0, STEADY_PASS_S)
    } else {
        (window.t_start, window.t_end - window.t_start)
    };
    let settle = SETTLE_RAMP_S + SETTLE_HOLD_S;
    let n_settle = (settle / h).round() as usize;
    let n_pass = (pass / h).ceil() as usize;
    let steady_steps = ((SETTLE_RAMP_S + SETTLE_HOLD_S + STEADY_AVERAGE_S) / h).round() as usize;
    let total_steps = n_settle + n_pass + steady_steps;
    let simulated = settle + pass;
    let RunLimits {
        max_simulated_s,
        max_steps,
    } = settings.limits;
    if simulated > max_simulated_s || total_steps > max_steps {
        return Err(EncounterError::Invalid(vec![FieldError::new(
            if simulated > max_simulated_s {
                "/encounter"
            } else {
                "/dt_s"
            },
            format!(
                "the run would simulate {simulated:.1} s in {total_steps} steps (with the steady \
                 reference); at most {max_simulated_s} s and {max_steps} steps"
            ),
        )]));
    }
    let settle = n_settle as f64 * h; // on the step grid
    // the pass grid: t_start + k h, k = 0..=n_pass
    let values: Vec<[f64; 5]> = (0..=n_pass)
        .map(|k| {
            let t = if steady { 0.0 } else { t_start + k as f64 * h };
            p.kin.loads(&car, t).to_array()
        })
        .collect();
    let table = LoadTable {
        t0: t_start,
        h,
        values,
    };
    let input = RunLoads {
        table: &table,
        settle,
    };

    let p0 = eq.wheel_loads();
    let mut tracker = ResponseTracker::new(p0, h, None);
    let every = n_pass.div_ceil(SERIES_POINTS).max(1);
    let mut series = Vec::new();
    let mut y = eq.state;
    check_state(0.0, &y)?;
    let (mut f, mut snap) = vehicle.derivative(&y, &input.at(0.0));
    let n = n_settle + n_pass;
    let report_every = (total_steps / 100).max(1);
    let loads_fn = |tau: f64| input.at(tau);
    for i in 0..=n {
        let tau = i as f64 * h;
        let t = t_start + (tau - settle);
        if i == n_settle {
            tracker.start_window();
        }
        tracker.push(&sample(t, &y, &snap));
        if i >= n_settle && settings.include_series && (i - n_settle).is_multiple_of(every) {
            let l = input.at(tau);
            let loads = snap.contacts.map(|c| c.normal);
            series.push(SeriesPoint {
                t_s: t,
                wheel_loads_n: loads.to_vec(),
                d: (0..8).map(|w| 1.0 - loads[w] / p0[w]).collect(),
                f_s_n: l.f_s,
                f_l_n: l.f_l,
                m_r_nm: l.m_r,
                m_y_nm: l.m_y,
                m_z_nm: l.m_z,
                body_roll_rad: y[3],
                body_lateral_m: y[1],
            });
        }
        if i == n {
            break;
        }
        if i % report_every == 0 && !progress(i as f64 / total_steps as f64) {
            return Err(EncounterError::Cancelled(i as f64 / total_steps as f64));
        }
        let near_event = snap
            .contacts
            .iter()
            .zip(&p0)
            .any(|(c, p)| c.normal < REFINE_LOAD_FRACTION * p);
        let parts = if near_event {
            settings.event_substeps
        } else {
            1
        };
        let hs = h / parts as f64;
        for j in 0..parts {
            let ts = tau + j as f64 * hs;
            let (mut y1, _) = rk4_step(vehicle, &loads_fn, ts, &y, (&f, &snap), hs);
            vehicle.rebase_spin(&mut y1);
            check_state(t_start + (ts + hs - settle), &y1)?;
            vehicle.check_spin(t_start + (ts + hs - settle), &y1)?;
            (f, snap) = vehicle.derivative(&y1, &input.at(ts + hs));
            y = y1;
        }
    }
    let response = tracker.finish();

    // D_S: the steady uniform wind of V_max at 90° from the dominant side
    let dominant = table
        .values
        .iter()
        .map(|v| v[0])
        .fold(0.0_f64, |a, fs| if fs.abs() > a.abs() { fs } else { a });
    // F_S > 0 (toward the left) comes from a wind from the right (β = +90°)
    let wind_from = if dominant >= 0.0 {
        Side::Right
    } else {
        Side::Left
    };
    let beta = if dominant >= 0.0 { 90.0_f64 } else { -90.0 };
    let wind = UniformWind::from_direction(encounter.v_max_ms, beta.to_radians());
    let steady_loads = car.loads(&wind, p.kin.train_speed, 0.0);
    let d_s = steady_reference(h, vehicle, &eq.state, &steady_loads, settings)?;
    progress(1.0);

    let daf = (d_s.wheel > 0.0 && d_s.bogie > 0.0 && d_s.side > 0.0)
        .then(|| integrate::amplification(&response.d_max_filtered, &d_s).into());
    let worst = (0..8)
        .max_by(|&a, &b| {
            response.wheels[a]
                .d_max_filtered
                .total_cmp(&response.wheels[b].d_max_filtered)
        })
        .unwrap_or(0);
    let events: Vec<LiftOffEvent> = response
        .wheels
        .iter()
        .enumerate()
        .flat_map(|(w, r)| {
            r.lift_offs.iter().map(move |i: &Interval| LiftOffEvent {
                axle: w / 2 + 1,
                side: side_of(w),
                start_s: i.start,
                end_s: i.end,
                duration_s: i.duration(),
            })
        })
        .collect();
    let occurred = !events.is_empty();
    let lift_off = LiftOff {
        occurred,
        wording: occurred.then_some("wheel lift"),
        longest_s: events.iter().map(|e| e.duration_s).fold(0.0, f64::max),
        events,
    };
    Ok(EncounterResult {
        model_version: MODEL_VERSION,
        data_quality: stock.data_quality.combined(set.data_quality),
        vehicle_id: stock.id.clone(),
        coefficients_id: set.id.clone(),
        structure: p.structure,
        filter: FILTER_DESCRIPTION,
        method: "classical RK4, fixed step",
        step_s: h,
        step_limit_s: limit.max_step_s,
        event_substeps: settings.event_substeps,
        strips: p.strips,
        train_speed_kmh: encounter.train_speed_kmh,
        steady,
        window,
        settle_s: settle,
        simulated_s: settle + n_pass as f64 * h,
        steps: n + steady_steps,
        d_max: DMax {
            filtered: response.d_max_filtered.into(),
            unfiltered: response.d_max.into(),
            side: side_of(worst),
            t_s: response.wheels[worst].t_max_filtered,
            filtered_by_side: response.sides_filtered.map(DValues::from),
            unfiltered_by_side: response.sides.map(DValues::from),
        },
        d_s: SteadyReference {
            d: d_s.into(),
            wind_speed_ms: encounter.v_max_ms,
            wind_from,
            wind_direction_deg: beta,
            train_speed_kmh: encounter.train_speed_kmh,
            loads: steady_loads,
        },
        daf,
        lift_off,
        wheels: response
            .wheels
            .iter()
            .enumerate()
            .map(|(w, r)| WheelResult {
                axle: w / 2 + 1,
                side: side_of(w),
                static_load_n: p0[w],
                min_load_n: r.min_load,
                d_max: r.d_max,
                d_max_filtered: r.d_max_filtered,
                t_max_filtered_s: r.t_max_filtered,
                lift_off_s: r.lift_off_duration + 0.0, // an empty sum is −0.0
            })
            .collect(),
        bump_stops: (0..2)
            .map(|b| BumpStopResult {
                bogie: b + 1,
                max_deflection_m: response.bump_stop_max_deflection[b],
                contacts: response.bump_stop_contacts[b]
                    .iter()
                    .map(|i| [i.start, i.end])
                    .collect(),
            })
            .collect(),
        body_roll_max_rad: response.body_roll_max,
        body_lateral_max_m: response.body_lateral_max,
        series: settings.include_series.then_some(series),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 0.1 ms × max(V, V_r)/V_r capped at 1 ms (the rule of [`default_step`]).
    #[test]
    fn default_step_follows_the_creep_stiffness() {
        assert_eq!(default_step(0.0, 2.0), 1e-4);
        assert_eq!(default_step(1.0, 2.0), 1e-4);
        assert!((default_step(10.0, 2.0) - 5e-4).abs() < 1e-15);
        assert_eq!(default_step(120.0 / 3.6, 2.0), DEFAULT_STEP_S);
    }

    /// The step of a run stays within the car's RK4 stability limit: a
    /// chosen step is kept up to the limit and refused at `/dt_s` beyond it,
    /// naming the limit; the default is the speed rule, and for a car whose
    /// limit is below the rule (here ten times the creep coefficients, so ten
    /// times the creep mode's decay rate) two thirds of that limit.
    #[test]
    fn run_step_keeps_within_the_cars_limit() {
        let stock: RollingStock = serde_json::from_str(include_str!(
            "../../data/rolling-stock/commuter-lead-car.json"
        ))
        .unwrap();
        let at = |params: crate::physics::vehicle::parameters::ModelParameters| {
            let car = Vehicle::new(params)
                .unwrap()
                .with_speed(120.0 / 3.6)
                .unwrap();
            let eq = car.static_equilibrium().unwrap();
            move |chosen| run_step(chosen, &car, &eq, 120.0)
        };
        let params =
            crate::physics::vehicle::parameters::ModelParameters::from_rolling_stock(&stock)
                .unwrap();
        let shipped = at(params.clone());
        let (h, limit) = shipped(None).unwrap();
        assert_eq!(h, DEFAULT_STEP_S);
        assert!((limit.max_step_s - 2.448e-3).abs() < 1e-6, "{limit:?}");
        assert_eq!(shipped(Some(2.4e-3)).unwrap().0, 2.4e-3);
        match shipped(Some(2.5e-3)) {
            Err(EncounterError::Invalid(e)) => {
                assert_eq!(e[0].pointer, "/dt_s");
                assert!(
                    e[0].message.contains("limit at 120 km/h, 2.448 ms"),
                    "{}",
                    e[0].message
                );
            }
            other => panic!("expected a refusal, got {other:?}"),
        }
        let mut stiff = params;
        stiff.contact.longitudinal_creep_n *= 10.0;
        stiff.contact.lateral_creep_n *= 10.0;
        let (h, limit) = at(stiff)(None).unwrap();
        assert!(limit.max_step_s < 1.5 * DEFAULT_STEP_S / 2.0, "{limit:?}");
        assert_eq!(h, DEFAULT_STEP_SHARE * limit.max_step_s);
    }

    /// The Catmull–Rom Hermite interpolant reproduces a cubic's grid values
    /// exactly and a quadratic everywhere in the interior (its tangents are
    /// exact central differences of a quadratic).
    #[test]
    fn load_table_interpolation() {
        let q = |t: f64| 3.0 + 2.0 * t - 0.5 * t * t;
        let table = LoadTable {
            t0: -1.0,
            h: 0.25,
            values: (0..=8).map(|k| [q(-1.0 + 0.25 * k as f64); 5]).collect(),
        };
        for t in [-0.6, -0.1, 0.0, 0.33, 0.5] {
            assert!((table.at(t).f_s - q(t)).abs() < 1e-12, "t = {t}");
        }
        assert_eq!(table.at(-5.0).f_s, q(-1.0));
        assert_eq!(table.at(5.0).f_s, q(1.0));
    }
}
