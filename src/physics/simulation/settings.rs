//! The settings, limits and errors of an encounter simulation.

use crate::physics::coefficients::join_errors;
use crate::physics::input::InputError;
use crate::physics::vehicle::VehicleError;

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
/// at its speed ([`crate::physics::vehicle::stability::rk4_step_limit`], 2.448 ms for the shipped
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

/// How much of the encounter a run simulates.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    utoipa::ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Span {
    /// `physics.md` §3 as written, the reference: the settle on the start
    /// loads (ramp [`SETTLE_RAMP_S`], hold [`SETTLE_HOLD_S`]), the whole
    /// window ±X₀, and D_S by its own settled run.
    #[default]
    Full,
    /// The dynamic check's span: the run starts from the car following the
    /// loads quasi-statically (its steady state under them, moving with
    /// them) where they first differ from their window-start value
    /// by more than [`TRIM_LOAD_FRACTION`] of their scale, and ends
    /// [`TRIM_TAIL_S`] after they last differ from their window-end value by
    /// as much; D_S is the equilibrium under the steady loads (the settled
    /// run when that equilibrium cannot be solved). `docs/vehicle-model.md`
    /// "Trimmed span" gives its agreement with [`Span::Full`].
    Trimmed,
}

/// [`Span::Trimmed`]: the share of a load's scale (its peak magnitude over
/// the core passage, `Kinematics::load_scale`) by which the loads must
/// differ from their window-start (window-end) value for the run to start
/// (end); before, the car follows slowly varying loads quasi-statically.
/// Chosen by `benches/dynamic_case.rs` (`docs/vehicle-model.md` "Trimmed
/// span"): with the following start, 0.1 kept |ΔD_max| ≤ 6.9e-4 of the
/// full run over its 31 computed cases, 0.2 let two of 21 reach 1.5e-3 and
/// 2.4e-3.
pub const TRIM_LOAD_FRACTION: f64 = 0.1;
/// [`Span::Trimmed`]: simulated after the loads last differ from their
/// window-end value, s: the free motion after the pass, about two periods
/// of the slowest lightly damped mode (≈ 0.7 Hz, `SETTLE_RAMP_S`).
pub const TRIM_TAIL_S: f64 = 3.0;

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
    /// The whole encounter ([`Span::Full`]) or its trimmed span.
    pub span: Span,
}

impl Default for EncounterSettings {
    fn default() -> Self {
        Self {
            step_s: None,
            event_substeps: DEFAULT_EVENT_SUBSTEPS,
            include_series: false,
            limits: RunLimits::default(),
            span: Span::Full,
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
    /// Bad input, each error naming its input and the JSON pointer of the
    /// field within it ([`InputError`]).
    #[error("invalid input: {}", join_errors(.0))]
    Invalid(Vec<InputError>),
    /// The model failed numerically: never a D (`vehicle-model.md` §2).
    #[error("numerical failure: {0}")]
    Numerical(#[from] VehicleError),
    /// The caller's progress callback asked to stop.
    #[error("cancelled at {fraction:.0}% of the simulation", fraction = .0 * 100.0)]
    Cancelled(f64),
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
}
