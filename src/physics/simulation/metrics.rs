//! The result of an encounter simulation from its two runs: D_max per
//! metric and side, DAF = D_max / D_S (`physics.md` §6, paper eq. 11),
//! lift-off events, per-wheel and bump-stop results, body motion.

use super::prepare::{Plan, Prepared};
use super::result::{
    BumpStopResult, DMax, DValues, EncounterResult, LiftOff, LiftOffEvent, SeriesPoint,
    SteadyReference, WheelResult, side_of,
};
use super::settings::EncounterSettings;
use crate::physics::MODEL_VERSION;
use crate::physics::response::{DMetrics, FILTER_DESCRIPTION, Interval, Response};
use crate::physics::rolling_stock::RollingStock;
use crate::physics::vehicle::integrate;
use crate::physics::vehicle::stability::StepLimit;

/// What the two runs produced.
pub(super) struct Outcome {
    pub(super) response: Response,
    pub(super) series: Vec<SeriesPoint>,
    /// The run ended early, overturning (`run::Pass::ended_s`).
    pub(super) ended_s: Option<f64>,
    pub(super) d_s: SteadyReference,
    pub(super) d_s_metrics: DMetrics,
    /// P₀ per wheel, N.
    pub(super) static_loads: [f64; 8],
}

/// The result of the run of `p` planned as `plan` with step limit `limit`.
pub(super) fn encounter_result(
    stock: &RollingStock,
    p: &Prepared<'_>,
    plan: &Plan,
    limit: &StepLimit,
    settings: &EncounterSettings,
    train_speed_kmh: f64,
    outcome: Outcome,
) -> EncounterResult {
    let Outcome {
        response,
        series,
        ended_s,
        d_s,
        d_s_metrics,
        static_loads,
    } = outcome;
    let daf = (d_s_metrics.wheel > 0.0 && d_s_metrics.bogie > 0.0 && d_s_metrics.side > 0.0)
        .then(|| integrate::amplification(&response.d_max_filtered, &d_s_metrics).into());
    EncounterResult {
        model_version: MODEL_VERSION,
        data_quality: stock.data_quality.combined(p.coefficients.data_quality),
        vehicle_id: stock.id.clone(),
        coefficients_id: p.coefficients.id.clone(),
        structure: p.structure,
        filter: FILTER_DESCRIPTION,
        method: "classical RK4, fixed step",
        step_s: plan.h,
        step_limit_s: limit.max_step_s,
        event_substeps: settings.event_substeps,
        strips: p.strips,
        train_speed_kmh,
        steady: plan.steady,
        window: plan.window,
        span: plan.span,
        pass_s: [plan.t_start, plan.t_start + plan.n_pass as f64 * plan.h],
        ended_s,
        settle_s: plan.settle,
        simulated_s: plan.settle + plan.n_pass as f64 * plan.h,
        steps: plan.total_steps(),
        d_max: d_max(&response),
        d_s,
        daf,
        lift_off: lift_off(&response),
        wheels: wheels(&response, &static_loads),
        bump_stops: bump_stops(&response),
        body_roll_max_rad: response.body_roll_max,
        body_lateral_max_m: response.body_lateral_max,
        series: settings.include_series.then_some(series),
    }
}

/// D_max, filtered and unfiltered, the worse side and per side; the side
/// and time of the filtered worst wheel.
fn d_max(response: &Response) -> DMax {
    let worst = (0..8)
        .max_by(|&a, &b| {
            response.wheels[a]
                .d_max_filtered
                .total_cmp(&response.wheels[b].d_max_filtered)
        })
        .unwrap_or(0);
    DMax {
        filtered: response.d_max_filtered.into(),
        unfiltered: response.d_max.into(),
        side: side_of(worst),
        t_s: response.wheels[worst].t_max_filtered,
        filtered_by_side: response.sides_filtered.map(DValues::from),
        unfiltered_by_side: response.sides.map(DValues::from),
    }
}

/// Every lift-off of every wheel; "wheel lift" when there is one.
fn lift_off(response: &Response) -> LiftOff {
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
    LiftOff {
        occurred,
        wording: occurred.then_some("wheel lift"),
        longest_s: events.iter().map(|e| e.duration_s).fold(0.0, f64::max),
        events,
    }
}

/// Each wheel's P₀, least load, D_max (unfiltered and filtered) and lift-off time.
fn wheels(response: &Response, static_loads: &[f64; 8]) -> Vec<WheelResult> {
    response
        .wheels
        .iter()
        .enumerate()
        .map(|(w, r)| WheelResult {
            axle: w / 2 + 1,
            side: side_of(w),
            static_load_n: static_loads[w],
            min_load_n: r.min_load,
            d_max: r.d_max,
            d_max_filtered: r.d_max_filtered,
            t_max_filtered_s: r.t_max_filtered,
            lift_off_s: r.lift_off_duration + 0.0, // an empty sum is −0.0
        })
        .collect()
}

/// Each bogie's largest lateral bump-stop deflection and its contacts.
fn bump_stops(response: &Response) -> Vec<BumpStopResult> {
    (0..2)
        .map(|b| BumpStopResult {
            bogie: b + 1,
            max_deflection_m: response.bump_stop_max_deflection[b],
            contacts: response.bump_stop_contacts[b]
                .iter()
                .map(|i| [i.start, i.end])
                .collect(),
        })
        .collect()
}
