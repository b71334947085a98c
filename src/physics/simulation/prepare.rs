//! Before an encounter run: the inputs checked, the model built at the
//! train's speed, its RK4 step chosen within its stability limit, and the
//! run's grid planned and bounded.

use super::load_table::LoadTable;
use super::settings::{
    DEFAULT_STEP_S, DEFAULT_STEP_SHARE, EncounterError, EncounterSettings, MAX_STEP_S, RunLimits,
    SETTLE_HOLD_S, SETTLE_RAMP_S, STEADY_AVERAGE_S, STEADY_PASS_S, Span, default_step,
};
use super::trim::trimmed_span;
use crate::physics::aero::{StripCar, strip_count};
use crate::physics::coefficients::{CoefficientSet, Structure};
use crate::physics::encounter::{Encounter, Kinematics, TimeWindow};
use crate::physics::input::{Input, InputError};
use crate::physics::load_series::MAX_STRIPS;
use crate::physics::rolling_stock::RollingStock;
use crate::physics::vehicle::equilibrium::Equilibrium;
use crate::physics::vehicle::stability::{self, StepLimit};
use crate::physics::vehicle::{Vehicle, VehicleError};

/// Checked inputs: the model, the coefficient set and the kinematics.
pub(in crate::physics) struct Prepared<'a> {
    pub(in crate::physics) vehicle: Vehicle,
    pub(in crate::physics) coefficients: &'a CoefficientSet,
    pub(super) structure: Structure,
    pub(in crate::physics) kin: Kinematics,
    pub(in crate::physics) strips: usize,
}

/// Validate the inputs of an encounter run (every error with its input and
/// the JSON pointer within it) and build the model at the train's speed.
pub(in crate::physics) fn prepare<'a>(
    stock: &'a RollingStock,
    encounter: &Encounter,
    structure: Structure,
    coefficients: Option<&'a CoefficientSet>,
    settings: &EncounterSettings,
) -> Result<Prepared<'a>, EncounterError> {
    let mut errors: Vec<InputError> = InputError::all(Input::Vehicle, stock.validate()).collect();
    let kin = encounter
        .kinematics()
        .map_err(|e| errors.extend(InputError::all(Input::Encounter, e)))
        .ok();
    let set = coefficient_set(stock, structure, coefficients, &mut errors);
    check_settings(settings, &mut errors);
    let (Some(kin), Some(set)) = (kin, set) else {
        return Err(EncounterError::Invalid(errors));
    };
    if !errors.is_empty() {
        return Err(EncounterError::Invalid(errors));
    }
    let strips = strip_count(set.reference_length_m, encounter.core_radius_m);
    if strips > MAX_STRIPS {
        return Err(EncounterError::Invalid(vec![InputError::new(
            Input::Encounter,
            "/core_radius_m",
            format!("too small for this car: more than {MAX_STRIPS} strips of at most R_c/10"),
        )]));
    }
    let vehicle = Vehicle::from_rolling_stock(stock)
        .and_then(|v| v.with_speed(encounter.train_speed_kmh / 3.6))
        .map_err(|e| {
            EncounterError::Invalid(vec![InputError::new(Input::Vehicle, "", e.to_string())])
        })?
        .with_load_reference_height(set.moment_reference_height_m);
    Ok(Prepared {
        vehicle,
        coefficients: set,
        structure: coefficients.map_or(structure, |s| s.structure),
        kin,
        strips,
    })
}

/// The coefficient set of the run: `coefficients` (validated) when given,
/// else the vehicle's set for `structure`; a missing or invalid set is
/// added to `errors`.
fn coefficient_set<'a>(
    stock: &'a RollingStock,
    structure: Structure,
    coefficients: Option<&'a CoefficientSet>,
    errors: &mut Vec<InputError>,
) -> Option<&'a CoefficientSet> {
    if let Some(set) = coefficients {
        if let Err(e) = set.validate() {
            errors.extend(InputError::all(Input::Coefficients, e));
        }
        return Some(set);
    }
    let set = stock.coefficients(structure);
    if set.is_none() {
        errors.push(InputError::new(
            Input::Structure,
            "",
            format!(
                "the vehicle has no aerodynamic coefficients for `{}`; give `coefficients`",
                structure.as_str()
            ),
        ));
    }
    set
}

/// The step (0 < h ≤ [`MAX_STEP_S`]) and the event sub-steps (1..=100).
fn check_settings(settings: &EncounterSettings, errors: &mut Vec<InputError>) {
    let h = settings.step_s.unwrap_or(DEFAULT_STEP_S);
    if !(h.is_finite() && h > 0.0 && h <= MAX_STEP_S) {
        errors.push(InputError::new(
            Input::Step,
            "",
            format!("must be a finite number > 0 and <= {MAX_STEP_S}"),
        ));
    }
    if !(1..=100).contains(&settings.event_substeps) {
        errors.push(InputError::new(
            Input::EventSubsteps,
            "",
            "must be in 1..=100",
        ));
    }
}

/// The RK4 step of a run and the car's stability limit at its speed
/// ([`stability::rk4_step_limit`]): the `chosen` step, refused as
/// [`Input::Step`] beyond the limit, or the speed rule [`default_step`] held
/// within [`DEFAULT_STEP_SHARE`] of the limit.
pub(super) fn run_step(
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
        return Err(EncounterError::Invalid(vec![InputError::new(
            Input::Step,
            "",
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

/// The grid of a run of step h: settle (ramp + hold) on the step grid, then
/// the pass t_start + k h, k = 0..=n_pass (the start loads held for
/// [`STEADY_PASS_S`] when the encounter is steady), then the steady
/// reference run (ramp + hold + average). [`Span::Trimmed`]: no settle (the
/// run starts from the equilibrium under the loads at t_start), the pass
/// over the trimmed span, and no steady run planned (D_S is an equilibrium).
pub(super) struct Plan {
    pub(super) span: Span,
    pub(super) h: f64,
    pub(super) steady: bool,
    pub(super) window: TimeWindow,
    pub(super) t_start: f64,
    pub(super) n_settle: usize,
    pub(super) n_pass: usize,
    pub(super) steady_steps: usize,
    /// Settle on the step grid, n_settle·h, s.
    pub(super) settle: f64,
}

impl Plan {
    /// The grid of `kin` on `car` at step `h`, refused beyond `limits`: as
    /// [`Input::Encounter`] when it simulates too long, else as [`Input::Step`].
    pub(super) fn new(
        kin: &Kinematics,
        car: &StripCar,
        h: f64,
        limits: &RunLimits,
        span: Span,
    ) -> Result<Self, EncounterError> {
        let steady = kin.is_steady();
        let window = kin.time_window(car);
        let (t_start, pass) = match (steady, span) {
            (true, _) => (0.0, STEADY_PASS_S),
            (false, Span::Full) => (window.t_start, window.t_end - window.t_start),
            (false, Span::Trimmed) => {
                let (a, b) = trimmed_span(kin, car, &window);
                (a, b - a)
            }
        };
        let (settle, steady_run) = match span {
            Span::Full => (
                SETTLE_RAMP_S + SETTLE_HOLD_S,
                SETTLE_RAMP_S + SETTLE_HOLD_S + STEADY_AVERAGE_S,
            ),
            Span::Trimmed => (0.0, 0.0),
        };
        let n_settle = (settle / h).round() as usize;
        let n_pass = (pass / h).ceil() as usize;
        let steady_steps = (steady_run / h).round() as usize;
        let total_steps = n_settle + n_pass + steady_steps;
        let simulated = settle + pass;
        let RunLimits {
            max_simulated_s,
            max_steps,
        } = *limits;
        if simulated > max_simulated_s || total_steps > max_steps {
            return Err(EncounterError::Invalid(vec![InputError::new(
                if simulated > max_simulated_s {
                    Input::Encounter
                } else {
                    Input::Step
                },
                "",
                format!(
                    "the run would simulate {simulated:.1} s in {total_steps} steps (with the \
                     steady reference); at most {max_simulated_s} s and {max_steps} steps"
                ),
            )]));
        }
        Ok(Self {
            span,
            h,
            steady,
            window,
            t_start,
            n_settle,
            n_pass,
            steady_steps,
            settle: n_settle as f64 * h,
        })
    }

    /// Steps of the encounter run (settle + pass).
    pub(super) fn run_steps(&self) -> usize {
        self.n_settle + self.n_pass
    }

    /// Steps of the encounter run and the steady reference together.
    pub(super) fn total_steps(&self) -> usize {
        self.run_steps() + self.steady_steps
    }

    /// The loads of the pass grid t_start + k h, k = 0..=n_pass (all at
    /// t = 0 for a steady encounter).
    pub(super) fn load_table(&self, kin: &Kinematics, car: &StripCar) -> LoadTable {
        let values = (0..=self.n_pass)
            .map(|k| {
                let t = if self.steady {
                    0.0
                } else {
                    self.t_start + k as f64 * self.h
                };
                kin.loads(car, t).to_array()
            })
            .collect();
        LoadTable {
            t0: self.t_start,
            h: self.h,
            values,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::vehicle::parameters::ModelParameters;

    /// The step of a run stays within the car's RK4 stability limit: a
    /// chosen step is kept up to the limit and refused as the step beyond it,
    /// naming the limit; the default is the speed rule, and for a car whose
    /// limit is below the rule (here ten times the creep coefficients, so ten
    /// times the creep mode's decay rate) two thirds of that limit.
    #[test]
    fn run_step_keeps_within_the_cars_limit() {
        let stock: RollingStock = serde_json::from_str(include_str!(
            "../../../data/rolling-stock/commuter-lead-car.json"
        ))
        .unwrap();
        let at = |params: ModelParameters| {
            let car = Vehicle::new(params)
                .unwrap()
                .with_speed(120.0 / 3.6)
                .unwrap();
            let eq = car.static_equilibrium().unwrap();
            move |chosen| run_step(chosen, &car, &eq, 120.0)
        };
        let params = ModelParameters::from_rolling_stock(&stock).unwrap();
        let shipped = at(params.clone());
        let (h, limit) = shipped(None).unwrap();
        assert_eq!(h, DEFAULT_STEP_S);
        assert!((limit.max_step_s - 2.448e-3).abs() < 1e-6, "{limit:?}");
        assert_eq!(shipped(Some(2.4e-3)).unwrap().0, 2.4e-3);
        match shipped(Some(2.5e-3)) {
            Err(EncounterError::Invalid(e)) => {
                assert_eq!((e[0].input, e[0].error.pointer.as_str()), (Input::Step, ""));
                assert!(
                    e[0].error.message.contains("limit at 120 km/h, 2.448 ms"),
                    "{}",
                    e[0].error.message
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
}
