//! Running the points of a study: one encounter simulation per point
//! ([`Runner`]), in parallel on every core with the results delivered in
//! input order ([`run_in_order`]).

use crate::physics::aero::{StripCar, strip_count};
use crate::physics::coefficients::Structure;
use crate::physics::encounter::DEFAULT_AIR_DENSITY;
use crate::physics::quasi_static::{QuasiStatic, quasi_static_response};
use crate::physics::rolling_stock::RollingStock;
use crate::physics::rtri::{Condition, RtriCase, Section, WindSide};
use crate::physics::simulation::{
    DEFAULT_EVENT_SUBSTEPS, EncounterError, EncounterResult, EncounterSettings, RunLimits, Side,
    Span, capped_step, simulate_encounter,
};
use crate::physics::vehicle::Vehicle;
use crate::study::grid::{Point, PointKey};
use crate::study::row::{Row, RunInputs, RunStatus};
use rayon::iter::{ParallelBridge, ParallelIterator};
use std::collections::{BTreeMap, HashMap};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The study's largest RK4 step, s. The step of a point is the encounter
/// simulation's speed rule 0.1 ms × max(V_v, V_r)/V_r (half the RK4 limit
/// of the creep mode) capped here instead of at the simulation's 1 ms: at
/// 120 km/h that is 1.67 ms; `BENCHMARKS.md` measured |ΔD_max| ≤ 4.3e-4
/// against h/4 at 2 ms for the Table 2 encounter.
pub const STUDY_MAX_STEP_S: f64 = 2e-3;

/// The study's largest run: ten times the service's step budget (about two
/// minutes of one core) and 1 000 s simulated, so that a standing train in a
/// large vortex (Figure 9 at R_c = 80 m: 2.6 million steps of 0.1 ms)
/// is simulated instead of refused. Slower encounters are still refused
/// (c_t → 0 makes the pass arbitrarily long) and their rows say so.
pub const STUDY_LIMITS: RunLimits = RunLimits {
    max_simulated_s: 1_000.0,
    max_steps: 20_000_000,
};

/// How the study runs each simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSettings {
    /// Cap of the speed-dependent step, s.
    pub max_step_s: f64,
    /// Sub-steps near and in a lift-off.
    pub event_substeps: usize,
    /// The largest run simulated.
    pub limits: RunLimits,
}

impl Default for RunSettings {
    fn default() -> Self {
        Self {
            max_step_s: STUDY_MAX_STEP_S,
            event_substeps: DEFAULT_EVENT_SUBSTEPS,
            limits: STUDY_LIMITS,
        }
    }
}

/// Why a study cannot start.
#[derive(Debug, thiserror::Error)]
pub enum RunnerError {
    #[error("the vehicle: {0}")]
    Vehicle(String),
    #[error("the RTRI case: {0}")]
    Rtri(String),
}

/// Simulates points with one vehicle on one structure; remembers every row
/// it produced or was given, so that a point shared by several figures is
/// simulated once.
pub struct Runner {
    stock: RollingStock,
    structure: Structure,
    rtri: RtriCase,
    settings: RunSettings,
    regularisation_speed: f64,
    coefficients_id: String,
    memo: Mutex<HashMap<PointKey, Row>>,
    simulated: AtomicUsize,
}

impl Runner {
    /// A runner for `stock` on straight track of `structure`.
    pub fn new(
        stock: RollingStock,
        structure: Structure,
        settings: RunSettings,
    ) -> Result<Runner, RunnerError> {
        let vehicle =
            Vehicle::from_rolling_stock(&stock).map_err(|e| RunnerError::Vehicle(e.to_string()))?;
        let regularisation_speed = vehicle.parameters().contact.regularisation_speed_m_per_s;
        let section = Section {
            curve_radius_m: None,
            cant_m: 0.0,
        };
        let rtri = RtriCase::new(&stock, structure, section)
            .map_err(|e| RunnerError::Rtri(e.to_string()))?;
        let coefficients_id = stock
            .coefficients(structure)
            .map(|c| c.id.clone())
            .ok_or_else(|| {
                RunnerError::Vehicle(format!("no coefficients for `{}`", structure.as_str()))
            })?;
        Ok(Runner {
            stock,
            structure,
            rtri,
            settings,
            regularisation_speed,
            coefficients_id,
            memo: Mutex::new(HashMap::new()),
            simulated: AtomicUsize::new(0),
        })
    }

    pub fn stock(&self) -> &RollingStock {
        &self.stock
    }

    pub fn structure(&self) -> Structure {
        self.structure
    }

    pub fn settings(&self) -> RunSettings {
        self.settings
    }

    /// Distinct points with a row (simulated or read back).
    pub fn distinct(&self) -> usize {
        self.memo.lock().expect("memo lock").len()
    }

    /// Simulations run by this runner.
    pub fn simulated(&self) -> usize {
        self.simulated.load(Ordering::Relaxed)
    }

    /// The RK4 step of a point (see [`STUDY_MAX_STEP_S`]).
    pub fn step(&self, p: &Point) -> f64 {
        capped_step(
            p.train_speed_kmh / 3.6,
            self.regularisation_speed,
            self.settings.max_step_s,
        )
    }

    /// The input columns of a point's row.
    pub fn inputs(&self, p: &Point) -> Row {
        Row::inputs(
            p,
            &RunInputs {
                vehicle: self.stock.id.clone(),
                coefficients: self.coefficients_id.clone(),
                structure: self.structure,
                step_s: self.step(p),
            },
        )
    }

    /// Remember a row (read back from a CSV) as the result of its point.
    pub fn remember(&self, row: &Row) {
        let mut memo = self.memo.lock().expect("memo lock");
        memo.insert(row.point().key(), row.clone());
    }

    /// The row of a point: remembered, or simulated now.
    pub fn row(&self, p: &Point) -> Row {
        let key = p.key();
        if let Some(r) = self.memo.lock().expect("memo lock").get(&key) {
            return r.clone();
        }
        let row = self.simulate(p);
        self.memo
            .lock()
            .expect("memo lock")
            .insert(key, row.clone());
        row
    }

    /// Simulate one point: the encounter simulation (D_max, D_S, DAF,
    /// lift-off) and the RTRI equation at U = V_max (D_HBN).
    pub fn simulate(&self, p: &Point) -> Row {
        self.simulated.fetch_add(1, Ordering::Relaxed);
        let row = self.inputs(p);
        let settings = EncounterSettings {
            step_s: Some(row.step_s),
            event_substeps: self.settings.event_substeps,
            include_series: false,
            limits: self.settings.limits,
            span: Span::Full,
        };
        match simulate_encounter(&self.stock, &p.encounter(), self.structure, None, &settings) {
            Ok(r) => {
                let qs = quasi_static_response(&self.stock, &p.encounter(), self.structure, None);
                self.fill(row, p, &r, qs)
            }
            Err(e) => self.with_window(row.failed(e.to_string()), p),
        }
    }

    /// A failed row with the encounter's relative speed and window (what
    /// the simulation would have run), so that a failure's time can be
    /// placed in the run.
    fn with_window(&self, mut row: Row, p: &Point) -> Row {
        let (Ok(kin), Some(set)) = (
            p.encounter().kinematics(),
            self.stock.coefficients(self.structure),
        ) else {
            return row;
        };
        let strips = strip_count(set.reference_length_m, p.core_radius_m);
        let car = StripCar::new(set, DEFAULT_AIR_DENSITY, strips);
        let window = kin.time_window(&car);
        row.relative_speed_ms = Some(kin.relative_speed());
        row.window_x0_m = Some(window.x0);
        row.window_within_tolerance = Some(window.within_tolerance);
        row
    }

    /// The row of a simulated point: the encounter's result `r`, D_HBN, and
    /// the quasi-static response `qs` with DAF's two factors.
    fn fill(
        &self,
        mut row: Row,
        p: &Point,
        r: &EncounterResult,
        qs: Result<QuasiStatic, EncounterError>,
    ) -> Row {
        let train = p.train_speed_kmh / 3.6;
        let hbn = self.rtri.d(&Condition {
            wind_speed_ms: p.v_max_ms,
            direction_deg: 90.0,
            train_speed_ms: train,
            wind_side: WindSide::Straight,
        });
        let worst = self.rtri.worst_d(p.v_max_ms, train);
        let finite = |d: f64| d.is_finite().then_some(d);
        let kin = p.encounter().kinematics().ok();
        row.status = RunStatus::Ok;
        row.d_max = Some(r.d_max.filtered.wheel);
        row.d_s = Some(r.d_s.d.wheel);
        row.daf = r.daf.map(|d| d.wheel);
        row.d_max_bogie = Some(r.d_max.filtered.bogie);
        row.d_max_side = Some(r.d_max.filtered.side);
        row.d_max_unfiltered = Some(r.d_max.unfiltered.wheel);
        row.d_s_bogie = Some(r.d_s.d.bogie);
        row.d_s_side = Some(r.d_s.d.side);
        row.lift_off = Some(r.lift_off.occurred);
        row.lift_off_longest_s = Some(r.lift_off.longest_s);
        row.t_d_max_s = Some(r.d_max.t_s);
        row.windward = Some(
            match r.d_max.side {
                Side::Left => "left",
                Side::Right => "right",
            }
            .into(),
        );
        row.d_hbn = finite(hbn);
        row.d_hbn_worst = finite(worst.d.value());
        row.d_hbn_worst_direction_deg = Some(worst.direction_deg);
        match qs {
            Ok(qs) => {
                let d_max = r.d_max.filtered.wheel;
                row.d_qs = Some(qs.d_max);
                row.t_d_qs_s = Some(qs.t_s);
                row.load_factor = (r.d_s.d.wheel > 0.0).then(|| qs.d_max / r.d_s.d.wheel);
                row.dynamic_factor = (qs.d_max > 0.0).then(|| d_max / qs.d_max);
            }
            Err(e) => row.quasi_static_error = e.to_string(),
        }
        row.relative_speed_ms = kin.map(|k| k.relative_speed());
        row.window_x0_m = Some(r.window.x0);
        row.window_within_tolerance = Some(r.window.within_tolerance);
        row.simulated_s = Some(r.simulated_s);
        row.steps = Some(r.steps as u64);
        row
    }
}

/// Apply `work` to every item on rayon's pool (all cores unless
/// `RAYON_NUM_THREADS` says otherwise) and hand each result to `emit` in
/// input order, as soon as it and every earlier one are done. Items are
/// taken in order (`par_bridge`), so few results wait. An error of `emit`
/// stops the run: items not yet started are skipped.
pub fn run_in_order<T, R, E>(
    items: &[T],
    work: impl Fn(&T) -> R + Sync,
    mut emit: impl FnMut(usize, R) -> Result<(), E>,
) -> Result<(), E>
where
    T: Sync,
    R: Send,
{
    let stop = AtomicBool::new(false);
    let (tx, rx) = std::sync::mpsc::channel::<(usize, R)>();
    std::thread::scope(|scope| {
        let (stop, work) = (&stop, &work);
        scope.spawn(move || {
            items
                .iter()
                .enumerate()
                .par_bridge()
                .for_each_with(tx, |tx, (i, item)| {
                    if !stop.load(Ordering::Relaxed) {
                        // the receiver is gone only after an emit error
                        let _ = tx.send((i, work(item)));
                    }
                });
        });
        let mut waiting = BTreeMap::new();
        let mut next = 0;
        for (i, r) in rx {
            waiting.insert(i, r);
            while let Some(r) = waiting.remove(&next) {
                if let Err(e) = emit(next, r) {
                    stop.store(true, Ordering::Relaxed);
                    return Err(e);
                }
                next += 1;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Results arrive in input order whatever order the work finishes in
    /// (later items are made faster than earlier ones).
    #[test]
    fn results_are_emitted_in_input_order() {
        let items: Vec<u64> = (0..40).collect();
        let mut seen = Vec::new();
        run_in_order(
            &items,
            |&i| {
                std::thread::sleep(std::time::Duration::from_millis((40 - i) % 7));
                i * i
            },
            |index, r| {
                seen.push((index, r));
                Ok::<(), ()>(())
            },
        )
        .unwrap();
        let want: Vec<(usize, u64)> = (0..40).map(|i| (i as usize, i * i)).collect();
        assert_eq!(seen, want);
    }

    /// An error of the sink stops the run and is returned; nothing after it is emitted.
    #[test]
    fn an_emit_error_stops_the_run() {
        let items: Vec<u32> = (0..1000).collect();
        let mut emitted = 0;
        let r = run_in_order(
            &items,
            |&i| i,
            |i, _| {
                emitted += 1;
                if i == 5 { Err("disk full") } else { Ok(()) }
            },
        );
        assert_eq!(r, Err("disk full"));
        assert_eq!(emitted, 6);
    }

    /// The step rule: 0.1 ms standing, 1.67 ms at 120 km/h (V_r = 2 m/s), 2 ms cap.
    #[test]
    fn step_follows_the_speed_rule_with_the_study_cap() {
        let stock: RollingStock = serde_json::from_str(include_str!(
            "../../data/rolling-stock/commuter-lead-car.json"
        ))
        .unwrap();
        let runner = Runner::new(stock, Structure::Flat, RunSettings::default()).unwrap();
        let at = |v: f64| {
            runner.step(&Point {
                train_speed_kmh: v,
                ..Point::default()
            })
        };
        assert_eq!(at(0.0), 1e-4);
        assert!((at(120.0) - 1e-4 * (120.0 / 3.6) / 2.0).abs() < 1e-15);
        assert_eq!(at(300.0), STUDY_MAX_STEP_S);
    }
}
