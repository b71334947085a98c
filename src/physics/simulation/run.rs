//! The two runs of an encounter simulation: the encounter run (settle, then
//! pass) through the one integrator loop ([`integrate::integrate`]) with a
//! [`PassObserver`], and the steady reference D_S.

use super::load_table::{LoadTable, RunLoads};
use super::prepare::{Plan, Prepared};
use super::result::{SeriesPoint, Side, SteadyMethod, SteadyReference};
use super::settings::{
    EncounterError, EncounterSettings, SERIES_POINTS, SETTLE_HOLD_S, SETTLE_RAMP_S,
    STEADY_AVERAGE_S, Span,
};
use crate::physics::aero::{Loads, StripCar};
use crate::physics::encounter::Encounter;
use crate::physics::response::{DMetrics, Response, ResponseTracker};
use crate::physics::vehicle::bodies::State;
use crate::physics::vehicle::equilibrium::{self, Equilibrium};
use crate::physics::vehicle::integrate::{self, Grid, Method, Settings, StepObserver, sample};
use crate::physics::vehicle::{Snapshot, Vehicle, VehicleError};
use crate::physics::wind_field::UniformWind;

/// The observer of the encounter run, on the simulation clock τ (settle
/// from τ = 0, pass from τ = settle at t = t_start): tracks the response
/// from the pass's first point (the wheel-load filter from the first step),
/// records the decimated series, and reports progress.
struct PassObserver<'a, 'p> {
    input: &'a RunLoads<'a>,
    plan: &'a Plan,
    p0: [f64; 8],
    /// Record a series point every this many pass steps (with `include_series`).
    every: usize,
    include_series: bool,
    /// Report progress every this many steps.
    report_every: usize,
    tracker: ResponseTracker,
    series: Vec<SeriesPoint>,
    progress: &'p mut dyn FnMut(f64) -> bool,
}

impl StepObserver for PassObserver<'_, '_> {
    type Error = EncounterError;

    fn observe(
        &mut self,
        i: usize,
        tau: f64,
        y: &State,
        snap: &Snapshot,
    ) -> Result<(), EncounterError> {
        let (n_settle, t) = (self.plan.n_settle, self.time(tau));
        if i == n_settle {
            self.tracker.start_window();
        }
        self.tracker.push(&sample(t, y, snap));
        if i >= n_settle && self.include_series && (i - n_settle).is_multiple_of(self.every) {
            self.series
                .push(series_point(t, &self.input.at(tau), y, snap, &self.p0));
        }
        let total = self.plan.total_steps();
        if i < self.plan.run_steps()
            && i.is_multiple_of(self.report_every)
            && !(self.progress)(i as f64 / total as f64)
        {
            return Err(EncounterError::Cancelled(i as f64 / total as f64));
        }
        Ok(())
    }

    /// t = t_start + (τ − settle): t = 0 is closest approach.
    fn time(&self, tau: f64) -> f64 {
        self.plan.t_start + (tau - self.plan.settle)
    }
}

/// One point of the series: wheel loads, D = 1 − P/P₀ per wheel, the loads
/// and the body's roll and lateral position.
fn series_point(t: f64, l: &Loads, y: &State, snap: &Snapshot, p0: &[f64; 8]) -> SeriesPoint {
    let loads = snap.contacts.map(|c| c.normal);
    SeriesPoint {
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
    }
}

/// The step of the difference that gives a trimmed run's starting velocity
/// (`equilibrium::following_state`), s: short against the loads' time scale
/// R_c / V_r ≥ 0.2 s, long against the equilibrium's round-off.
const FOLLOW_DELTA_S: f64 = 0.01;

/// The encounter run from `start`: [`Span::Full`], the gravity equilibrium
/// `eq`, settle on the start loads, then the pass of `table`;
/// [`Span::Trimmed`], the equilibrium under the table's first loads, then the
/// pass. The response over the pass (D against P₀ of `eq`) and the
/// decimated series (empty without `include_series`); a runaway during the
/// pass with a wheel off the rail ends the run there ([`Pass::ended_s`]),
/// any other failure is the error.
pub(super) fn run_pass(
    vehicle: &Vehicle,
    eq: &Equilibrium,
    table: &LoadTable,
    plan: &Plan,
    settings: &EncounterSettings,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<Pass, EncounterError> {
    let input = RunLoads {
        table,
        settle: plan.settle,
    };
    let p0 = eq.wheel_loads();
    let loaded;
    let start = match plan.span {
        Span::Full => eq,
        Span::Trimmed => {
            let follow = |tau: f64| table.at(table.t0 + tau);
            loaded = equilibrium::following_state(vehicle, &follow, FOLLOW_DELTA_S)?;
            &loaded
        }
    };
    let mut observer = PassObserver {
        input: &input,
        plan,
        p0,
        every: plan.n_pass.div_ceil(SERIES_POINTS).max(1),
        include_series: settings.include_series,
        report_every: (plan.total_steps() / 100).max(1),
        tracker: ResponseTracker::new(p0, plan.h, None),
        series: Vec::new(),
        progress,
    };
    observer.tracker.settle_filters(&start.wheel_loads());
    let grid = Grid {
        method: Method::Rk4,
        step: plan.h,
        steps: plan.run_steps(),
        event_substeps: settings.event_substeps,
        static_loads: p0,
    };
    let loads = |tau: f64| input.at(tau);
    let run = integrate::integrate(vehicle, &start.state, &loads, &grid, &mut observer);
    let ended_s = match run {
        Ok(_) => None,
        // the runaway's t is the encounter time (`StepObserver::time`)
        Err(EncounterError::Numerical(VehicleError::Runaway { t, .. }))
            if t >= plan.t_start && observer.tracker.lifted_now() =>
        {
            Some(t)
        }
        Err(e) => return Err(e),
    };
    Ok(Pass {
        response: observer.tracker.finish(),
        series: observer.series,
        ended_s,
    })
}

/// What [`run_pass`] gives.
pub(super) struct Pass {
    pub(super) response: Response,
    pub(super) series: Vec<SeriesPoint>,
    /// The time the run ended before the end of the pass, s: the car left
    /// the model's range (a runaway) with a wheel off the rail, i.e. while
    /// overturning; the response holds up to then.
    pub(super) ended_s: Option<f64>,
}

/// D_S and its wind (`physics.md` §6): a steady uniform wind of V_max at
/// 90° from the side of the encounter's dominant load (the sign of F_S at
/// its largest |F_S| over the pass table), the train at V_v.
pub(super) fn steady_reference(
    p: &Prepared<'_>,
    eq: &Equilibrium,
    car: &StripCar,
    table: &LoadTable,
    encounter: &Encounter,
    h: f64,
    settings: &EncounterSettings,
) -> Result<(SteadyReference, DMetrics), VehicleError> {
    let dominant = table
        .values
        .iter()
        .map(|v| v[0])
        .fold(0.0_f64, |a, fs| if fs.abs() > a.abs() { fs } else { a });
    // F_S > 0 (toward the left) comes from a wind from the right (β = +90°)
    let (wind_from, beta) = if dominant >= 0.0 {
        (Side::Right, 90.0_f64)
    } else {
        (Side::Left, -90.0)
    };
    let wind = UniformWind::from_direction(encounter.v_max_ms, beta.to_radians());
    let loads = car.loads(&wind, p.kin.train_speed, 0.0);
    let solve = || equilibrium::steady_state(&p.vehicle, &loads);
    // the full span solves the steady state only to tell an overturn
    let trimmed = (settings.span == Span::Trimmed).then(solve);
    let (d, method) = match trimmed {
        Some(Ok(steady)) => (
            equilibrium_d(&steady.wheel_loads(), &eq.wheel_loads()),
            SteadyMethod::Equilibrium,
        ),
        unsolved => match steady_d(h, &p.vehicle, &eq.state, &loads, settings) {
            Ok(d) => (d, SteadyMethod::SettledRun),
            Err(VehicleError::Runaway { .. })
                if unsolved.map_or_else(|| solve().is_err(), |r| r.is_err()) =>
            {
                (DMetrics::uniform(1.0), SteadyMethod::Overturned)
            }
            Err(e) => return Err(e),
        },
    };
    let reference = SteadyReference {
        d: d.into(),
        wind_speed_ms: encounter.v_max_ms,
        wind_from,
        wind_direction_deg: beta,
        train_speed_kmh: encounter.train_speed_kmh,
        loads,
        method,
    };
    Ok((reference, d))
}

/// D of a steady state from its wheel loads P against P₀: D = 1 − P/P₀
/// per wheel (the filter passes a constant unchanged), the worse side.
fn equilibrium_d(loads: &[f64; 8], p0: &[f64; 8]) -> DMetrics {
    DMetrics::worse_side(&std::array::from_fn(|w| 1.0 - loads[w] / p0[w]))
}

/// D_S (`physics.md` §6): from the gravity equilibrium, the steady loads
/// ramped in and held as in the settle, then D of the filtered wheel loads
/// averaged over [`STEADY_AVERAGE_S`]; each metric, the worse side.
fn steady_d(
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
    integrate::settled_d(vehicle, equilibrium, loads, SETTLE_RAMP_S, &run)
}
