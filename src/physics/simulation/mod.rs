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
//! [`EncounterError::Numerical`], never a D. Pure: no I/O.//!
//! The steps, one module each: [`prepare`] (inputs checked, model built,
//! step and grid planned), the loads on the run's clock (`load_table`), the
//! runs through the one integrator loop of [`crate::physics::vehicle::integrate`]
//! (`run`), and the result (`metrics`, [`result`]).

mod load_table;
mod metrics;
mod prepare;
pub mod result;
mod run;
pub mod settings;
mod trim;

pub(in crate::physics) use prepare::prepare;
pub use result::{
    BumpStopResult, DMax, DValues, EncounterResult, LiftOff, LiftOffEvent, SeriesPoint, Side,
    SteadyMethod, SteadyReference, WheelResult,
};
pub use settings::{
    DEFAULT_EVENT_SUBSTEPS, DEFAULT_STEP_S, DEFAULT_STEP_SHARE, EncounterError, EncounterSettings,
    MAX_SIMULATED_S, MAX_STEP_S, MAX_STEPS, RunLimits, SERIES_POINTS, SETTLE_HOLD_S, SETTLE_RAMP_S,
    STANDING_STEP_S, STEADY_AVERAGE_S, STEADY_PASS_S, Span, TRIM_LOAD_FRACTION, TRIM_TAIL_S,
    capped_step, default_step,
};

use crate::physics::aero::StripCar;
use crate::physics::coefficients::{CoefficientSet, Structure};
use crate::physics::encounter::Encounter;
use crate::physics::rolling_stock::RollingStock;
use metrics::{Outcome, encounter_result};
use prepare::{Plan, run_step};
use run::{run_pass, steady_reference};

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
///
/// The steps: prepare (check, build the model at V_v, its gravity
/// equilibrium, the RK4 step within its stability limit, the grid within
/// [`RunLimits`]), tabulate the pass loads, run settle + pass, run the
/// steady reference D_S, and assemble the result.
pub fn simulate_encounter_with_progress(
    stock: &RollingStock,
    encounter: &Encounter,
    structure: Structure,
    coefficients: Option<&CoefficientSet>,
    settings: &EncounterSettings,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<EncounterResult, EncounterError> {
    let p = prepare(stock, encounter, structure, coefficients, settings)?;
    let eq = p.vehicle.static_equilibrium()?;
    let (h, limit) = run_step(settings.step_s, &p.vehicle, &eq, encounter.train_speed_kmh)?;
    let car = StripCar::new(p.coefficients, encounter.air_density_kg_m3, p.strips);
    let plan = Plan::new(&p.kin, &car, h, &settings.limits, settings.span)?;
    let table = plan.load_table(&p.kin, &car);
    let pass = run_pass(&p.vehicle, &eq, &table, &plan, settings, progress)?;
    let (d_s, d_s_metrics) = steady_reference(&p, &eq, &car, &table, encounter, h, settings)?;
    progress(1.0);
    let outcome = Outcome {
        response: pass.response,
        series: pass.series,
        ended_s: pass.ended_s,
        d_s,
        d_s_metrics,
        static_loads: eq.wheel_loads(),
    };
    Ok(encounter_result(
        stock,
        &p,
        &plan,
        &limit,
        settings,
        encounter.train_speed_kmh,
        outcome,
    ))
}
