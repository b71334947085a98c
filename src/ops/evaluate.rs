//! The recommendation for one section (`operations.md` §3, §5): the RTRI
//! detailed equation for each rolling stock type that runs there, at the
//! design wind speed and the worst wind direction, over every curvature case
//! of the section; the most restrictive result governs.
//!
//! Fail-safe: a section without rolling stock, a type without coefficients
//! for the structure, a track without V_max, an unstable suspension or a
//! non-finite value is STOP with a reason naming what was missing.
//!
//! An [`Evaluator`] remembers every (rolling stock type, structure, curve,
//! line speed) case it has computed for one design wind speed, so that the
//! many sections of a network that share their attributes run each RTRI
//! search once; the results are the same values, cloned.

use crate::ops::config::DecisionConfig;
use crate::ops::line::SectionProperties;
use crate::physics::coefficients::Structure;
use crate::physics::rolling_stock::RollingStock;
use crate::physics::rtri::{self, DValue, RtriCase, SpeedCheck, WindSide, WorstD, steps_below};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::{HashMap, HashSet};
use utoipa::ToSchema;

/// What trains may do in a section during its window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "recommendation", rename_all = "SCREAMING_SNAKE_CASE")]
pub enum Recommendation {
    /// No train may be in the section; trains outside are held outside.
    Stop,
    /// Trains may run at no more than `speed_kmh`.
    Restrict { speed_kmh: f64 },
    /// Trains may run at line speed.
    Continue,
}

impl Recommendation {
    /// STOP, RESTRICT or CONTINUE.
    pub fn as_str(&self) -> &'static str {
        match self {
            Recommendation::Stop => "STOP",
            Recommendation::Restrict { .. } => "RESTRICT",
            Recommendation::Continue => "CONTINUE",
        }
    }

    pub fn speed_kmh(&self) -> Option<f64> {
        match self {
            Recommendation::Restrict { speed_kmh } => Some(*speed_kmh),
            _ => None,
        }
    }

    /// Greater is more restrictive: STOP > RESTRICT (lower speed more) > CONTINUE.
    pub fn severity_cmp(&self, other: &Recommendation) -> Ordering {
        fn rank(r: &Recommendation) -> (u8, f64) {
            match r {
                Recommendation::Continue => (0, 0.0),
                Recommendation::Restrict { speed_kmh } => (1, -speed_kmh),
                Recommendation::Stop => (2, 0.0),
            }
        }
        let (a, b) = (rank(self), rank(other));
        a.0.cmp(&b.0).then(a.1.total_cmp(&b.1))
    }

    /// The more restrictive of two.
    pub fn most_restrictive(self, other: Recommendation) -> Recommendation {
        if other.severity_cmp(&self) == Ordering::Greater {
            other
        } else {
            self
        }
    }
}

/// The curvature a result was computed for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Curvature {
    /// None on straight track.
    pub radius_m: Option<f64>,
    pub cant_m: f64,
}

impl Curvature {
    /// From a curvature case of [`SectionProperties::curvature_cases`]
    /// (radius ∞ on straight track).
    fn new(radius: f64, cant: f64) -> Self {
        Curvature {
            radius_m: radius.is_finite().then_some(radius),
            cant_m: cant,
        }
    }
}

/// The RTRI result for one rolling stock type in one section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StockResult {
    pub rolling_stock_id: String,
    #[serde(flatten)]
    pub recommendation: Recommendation,
    /// The speed the type was evaluated at as "line speed": the section's
    /// line speed, or the type's maximum if lower.
    pub evaluated_line_speed_kmh: Option<f64>,
    /// D_HBN(V_d, line speed) at the worst direction; None when not computed.
    pub d_hbn_line_speed: Option<f64>,
    /// D_HBN(V_d, recommended speed); for STOP, at standstill.
    pub d_hbn_recommended: Option<f64>,
    /// U_cr (D = 1) at the worst direction, m/s, at line speed, at the
    /// recommended speed and standing. None: above the search range.
    pub u_cr_line_speed_ms: Option<f64>,
    pub u_cr_recommended_ms: Option<f64>,
    pub u_cr_standstill_ms: Option<f64>,
    /// β of D_HBN at the recommended speed (degrees from the heading).
    pub worst_direction_deg: Option<f64>,
    #[schema(value_type = Option<String>)]
    pub wind_side: Option<WindSide>,
    /// D_HBN(V_d, 0) < D_ops: a train standing here would be safe.
    pub standing_safe: bool,
    /// The curvature case that governs.
    pub curvature: Option<Curvature>,
    /// Why the result is what it is, in words.
    pub reasons: Vec<String>,
    /// `representative` or `measured`.
    pub data_quality: Option<crate::physics::data_quality::DataQuality>,
}

impl StockResult {
    fn failed(id: &str, reason: String) -> Self {
        StockResult {
            rolling_stock_id: id.to_string(),
            recommendation: Recommendation::Stop,
            evaluated_line_speed_kmh: None,
            d_hbn_line_speed: None,
            d_hbn_recommended: None,
            u_cr_line_speed_ms: None,
            u_cr_recommended_ms: None,
            u_cr_standstill_ms: None,
            worst_direction_deg: None,
            wind_side: None,
            standing_safe: false,
            curvature: None,
            reasons: vec![reason],
            data_quality: None,
        }
    }
}

/// The recommendation for a section with the results it rests on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SectionEvaluation {
    #[serde(flatten)]
    pub recommendation: Recommendation,
    /// The rolling stock type whose result governs (None when no type was evaluated).
    pub governing_rolling_stock: Option<String>,
    /// Every type's standing check passed.
    pub standing_safe: bool,
    pub reasons: Vec<String>,
    pub rolling_stock: Vec<StockResult>,
}

/// D as a number for reports; an unstable suspension is +∞ and reported in words.
fn d_number(d: DValue) -> f64 {
    d.value()
}

/// One rolling stock id a section names, with its stored type (None when
/// it is not stored).
pub type StockRef<'a> = (&'a str, Option<&'a RollingStock>);

/// Evaluate a section: `stock` holds, for each id the section names, the
/// stored type or None when it is missing. `design_wind_ms` is V_d, None
/// when the track has no V_max.
pub fn evaluate_section(
    section: &SectionProperties,
    stock: &[StockRef<'_>],
    design_wind_ms: Option<f64>,
    config: &DecisionConfig,
) -> SectionEvaluation {
    Evaluator::new(design_wind_ms, config).section(section, stock)
}

/// Would a train standing in the section be safe at `v_d` for every type
/// that runs there (D_HBN(V_d, 0) < D_ops)? Tunnels are; missing data is not.
pub fn standing_safe(
    section: &SectionProperties,
    stock: &[StockRef<'_>],
    v_d: f64,
    config: &DecisionConfig,
) -> bool {
    Evaluator::new(Some(v_d), config).standing_safe(section, stock)
}

/// One rolling stock type on one structure and curvature case: what a
/// result depends on besides the design wind and the configuration, which
/// an [`Evaluator`] holds fixed. Floats by their bits: equal keys are equal
/// inputs, exactly.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct CaseKey {
    rolling_stock_id: String,
    structure: Structure,
    radius_bits: u64,
    cant_bits: u64,
}

impl CaseKey {
    fn new(vehicle: &RollingStock, structure: Structure, radius: f64, cant: f64) -> Self {
        CaseKey {
            rolling_stock_id: vehicle.id.clone(),
            structure,
            radius_bits: radius.to_bits(),
            cant_bits: cant.to_bits(),
        }
    }
}

/// The case results an [`Evaluator`] computed, to hand to a later
/// evaluator for the same design wind speed, configuration and rolling
/// stock (the caller keys it on those).
#[derive(Debug, Clone, Default)]
pub struct EvaluationMemo {
    /// Results at a section line speed (by its bits).
    cases: HashMap<(CaseKey, u64), StockResult>,
    /// Each case's solver, with the checks computed on it.
    solvers: HashMap<CaseKey, Solver>,
}

impl EvaluationMemo {
    /// How many results and case solvers are remembered.
    pub fn len(&self) -> usize {
        self.cases.len() + self.solvers.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Evaluates sections at one design wind speed under one configuration,
/// remembering each case's result.
///
/// A rolling stock id must name the same vehicle in every call on one
/// evaluator (as in one network snapshot): the memo is keyed on the id.
pub struct Evaluator<'a> {
    design_wind_ms: Option<f64>,
    config: &'a DecisionConfig,
    memo: EvaluationMemo,
}

impl<'a> Evaluator<'a> {
    /// An evaluator for V_d `design_wind_ms` (None: the track has no V_max).
    pub fn new(design_wind_ms: Option<f64>, config: &'a DecisionConfig) -> Self {
        Self::resume(design_wind_ms, config, EvaluationMemo::default())
    }

    /// An evaluator that starts from the results in `memo`, which must have
    /// been computed for the same V_d, configuration and rolling stock.
    pub fn resume(
        design_wind_ms: Option<f64>,
        config: &'a DecisionConfig,
        memo: EvaluationMemo,
    ) -> Self {
        Evaluator {
            design_wind_ms,
            config,
            memo,
        }
    }

    /// The results computed so far.
    pub fn into_memo(self) -> EvaluationMemo {
        self.memo
    }

    /// The recommendation for a section, as [`evaluate_section`].
    pub fn section(
        &mut self,
        section: &SectionProperties,
        stock: &[StockRef<'_>],
    ) -> SectionEvaluation {
        if section.structure.kind == Structure::Tunnel {
            return SectionEvaluation {
                recommendation: Recommendation::Continue,
                governing_rolling_stock: None,
                standing_safe: true,
                reasons: vec!["sheltered: the section is entirely in tunnel".into()],
                rolling_stock: Vec::new(),
            };
        }
        if stock.is_empty() {
            return fail_safe("no rolling stock is assigned to the section");
        }
        let Some(v_d) = self.design_wind_ms else {
            return fail_safe("the track has no v_max_ms: the design wind speed is unknown");
        };
        let results: Vec<StockResult> = stock
            .iter()
            .map(|(id, vehicle)| match vehicle {
                None => StockResult::failed(id, format!("rolling stock `{id}` is not stored")),
                Some(v) => self.stock(section, v, v_d),
            })
            .collect();
        combine(results)
    }

    /// Whether a standing train is safe at V_d, as [`standing_safe`]; false
    /// without a design wind speed.
    pub fn standing_safe(&mut self, section: &SectionProperties, stock: &[StockRef<'_>]) -> bool {
        if section.structure.kind == Structure::Tunnel {
            return true;
        }
        let Some(v_d) = self.design_wind_ms else {
            return false;
        };
        !stock.is_empty()
            && stock.iter().all(|(_, vehicle)| {
                vehicle.as_ref().is_some_and(|v| {
                    section
                        .curvature_cases()
                        .into_iter()
                        .all(|(radius, cant)| self.standing_case(section, v, v_d, radius, cant))
                })
            })
    }

    fn standing_case(
        &mut self,
        section: &SectionProperties,
        vehicle: &RollingStock,
        v_d: f64,
        radius: f64,
        cant: f64,
    ) -> bool {
        let key = CaseKey::new(vehicle, section.structure.kind, radius, cant);
        let d_ops = self.config.d_ops;
        let solver = self.memo.solvers.entry(key).or_insert_with(|| {
            solver(
                vehicle,
                section.structure.kind,
                Curvature::new(radius, cant),
                v_d,
                d_ops,
            )
        });
        solver.as_mut().is_ok_and(|s| {
            let d = s.check(0.0).worst.d;
            d.value().is_finite() && d.value() < d_ops
        })
    }

    /// Compute, in parallel on rayon's pool, one task per case solver, what
    /// is not remembered yet of the running cases of `running` (a section and
    /// one type that runs there) and of the standing checks of `standing`,
    /// so that the [`Evaluator::section`] and [`Evaluator::standing_safe`]
    /// calls that follow find them all. Each result is computed as those
    /// calls would compute it, so the results are the same, bit for bit;
    /// only the wall time changes.
    pub fn prefetch<'s>(
        &mut self,
        running: impl IntoIterator<Item = (&'s SectionProperties, &'s RollingStock)>,
        standing: impl IntoIterator<Item = (&'s SectionProperties, &'s RollingStock)>,
    ) {
        let Some(v_d) = self.design_wind_ms else {
            return;
        };
        let mut work: HashMap<CaseKey, SolverWork<'s>> = HashMap::new();
        let mut seen = HashSet::new();
        for (section, vehicle) in running {
            for (radius, cant) in open_curvature_cases(section) {
                let key = running_key(section, vehicle, radius, cant);
                if !self.memo.cases.contains_key(&key) && seen.insert(key.clone()) {
                    let curvature = Curvature::new(radius, cant);
                    work.entry(key.0.clone())
                        .or_insert_with(|| SolverWork::new(vehicle, section, curvature))
                        .running
                        .push(RunningCase {
                            key,
                            section,
                            curvature,
                        });
                }
            }
        }
        for (section, vehicle) in standing {
            for (radius, cant) in open_curvature_cases(section) {
                let key = CaseKey::new(vehicle, section.structure.kind, radius, cant);
                if !self.memo.solvers.contains_key(&key) {
                    work.entry(key).or_insert_with(|| {
                        SolverWork::new(vehicle, section, Curvature::new(radius, cant))
                    });
                }
            }
        }
        let work: Vec<_> = work
            .into_iter()
            .map(|(key, w)| (self.memo.solvers.remove(&key), key, w))
            .collect();
        let config = self.config;
        let done: Vec<_> = work
            .into_par_iter()
            .map(|(found, key, w)| {
                let mut solver = found.unwrap_or_else(|| {
                    solver(w.vehicle, w.structure, w.curvature, v_d, config.d_ops)
                });
                if let Ok(s) = &mut solver {
                    s.check(0.0);
                }
                let results: Vec<_> = w
                    .running
                    .into_iter()
                    .map(|c| {
                        let r = evaluate_running(
                            &mut solver,
                            c.section,
                            w.vehicle,
                            c.curvature,
                            config,
                        );
                        (c.key, r)
                    })
                    .collect();
                (key, solver, results)
            })
            .collect();
        for (key, solver, results) in done {
            self.memo.solvers.insert(key, solver);
            self.memo.cases.extend(results);
        }
    }

    /// The worst curvature case of the section for one type.
    fn stock(
        &mut self,
        section: &SectionProperties,
        vehicle: &RollingStock,
        v_d: f64,
    ) -> StockResult {
        let mut worst: Option<StockResult> = None;
        for (radius, cant) in section.curvature_cases() {
            let key = running_key(section, vehicle, radius, cant);
            let curvature = Curvature::new(radius, cant);
            if !self.memo.cases.contains_key(&key) {
                let d_ops = self.config.d_ops;
                let solver = self.memo.solvers.entry(key.0.clone()).or_insert_with(|| {
                    solver(vehicle, section.structure.kind, curvature, v_d, d_ops)
                });
                let result = evaluate_running(solver, section, vehicle, curvature, self.config);
                self.memo.cases.insert(key.clone(), result);
            }
            let result = &self.memo.cases[&key];
            let replace = worst.as_ref().is_none_or(|w| {
                result.recommendation.severity_cmp(&w.recommendation) == Ordering::Greater
            });
            if replace {
                worst = Some(result.clone());
            }
        }
        worst.expect("a section has at least one curvature case")
    }
}

/// The curvature cases of a section outside tunnels (a tunnel is
/// sheltered: nothing is computed for it).
fn open_curvature_cases(section: &SectionProperties) -> Vec<(f64, f64)> {
    if section.structure.kind == Structure::Tunnel {
        return Vec::new();
    }
    section.curvature_cases()
}

/// What one prefetch task computes on one case solver: the solver's
/// inputs and the running cases (sections and their line speeds) to
/// evaluate on it.
struct SolverWork<'s> {
    vehicle: &'s RollingStock,
    structure: Structure,
    curvature: Curvature,
    running: Vec<RunningCase<'s>>,
}

impl<'s> SolverWork<'s> {
    fn new(vehicle: &'s RollingStock, section: &SectionProperties, curvature: Curvature) -> Self {
        SolverWork {
            vehicle,
            structure: section.structure.kind,
            curvature,
            running: Vec::new(),
        }
    }
}

/// A running case to compute: its memo key and the section with its line
/// speed.
struct RunningCase<'s> {
    key: (CaseKey, u64),
    section: &'s SectionProperties,
    curvature: Curvature,
}

/// One rolling stock type on one structure and curvature case at one V_d:
/// the prepared RTRI case with every speed check and critical wind computed
/// on it. Sections that differ only in line speed share it, and with it
/// their checks below the line speed.
#[derive(Debug, Clone)]
struct CaseSolver {
    case: RtriCase,
    v_d: f64,
    d_ops: f64,
    /// D_HBN(V_d, v) at the worst direction, by the bits of v (km/h).
    checks: HashMap<u64, SpeedCheck>,
    /// U_cr (D = 1) at the worst direction, m/s, by the bits of v (km/h).
    critical: HashMap<u64, Option<f64>>,
    /// The worst direction of the last check computed, where the next
    /// speed is tried first.
    hint: Option<WorstD>,
}

/// A case's solver, or the reason the case cannot be evaluated.
type Solver = Result<CaseSolver, String>;

/// The solver of `vehicle` on `structure` and `curvature` at V_d `v_d`.
fn solver(
    vehicle: &RollingStock,
    structure: Structure,
    curvature: Curvature,
    v_d: f64,
    d_ops: f64,
) -> Solver {
    let id = vehicle.id.as_str();
    let geometry = match curvature.radius_m {
        Some(r) => rtri::Section::curve(r.abs(), curvature.cant_m),
        None => rtri::Section::STRAIGHT,
    };
    if let Some(e) = geometry.validate(vehicle.contact_half_distance_m).first() {
        return Err(format!("curve unusable for `{id}`: {}", e.message));
    }
    let case = RtriCase::new(vehicle, structure, geometry)
        .map_err(|e| format!("rolling stock `{id}`: {e}"))?;
    Ok(CaseSolver {
        case,
        v_d,
        d_ops,
        checks: HashMap::new(),
        critical: HashMap::new(),
        hint: None,
    })
}

impl CaseSolver {
    /// D_HBN(V_d, `kmh`) at the worst direction, against D_ops.
    fn check(&mut self, kmh: f64) -> SpeedCheck {
        if let Some(c) = self.checks.get(&kmh.to_bits()) {
            return *c;
        }
        let c = self.case.speed_check(self.v_d, kmh, self.d_ops);
        self.hint = Some(c.worst);
        self.checks.insert(kmh.to_bits(), c);
        c
    }

    /// `check(kmh).safe`, with less work where the speed is unsafe: D at or
    /// above D_ops at the last check's worst grid direction proves it
    /// ([`RtriCase::exceeds_on_grid`]), without the full search.
    fn is_safe(&mut self, kmh: f64) -> bool {
        if let Some(c) = self.checks.get(&kmh.to_bits()) {
            return c.safe;
        }
        let proven_unsafe = self.hint.is_some_and(|h| {
            self.case.exceeds_on_grid(
                self.v_d,
                kmh / 3.6,
                h.direction_deg,
                h.wind_side,
                self.d_ops,
            )
        });
        !proven_unsafe && self.check(kmh).safe
    }

    /// U_cr at D = 1 and the worst direction for a train at `kmh`.
    fn critical_wind(&mut self, kmh: f64) -> Option<f64> {
        let case = &self.case;
        *self.critical.entry(kmh.to_bits()).or_insert_with(|| {
            case.worst_direction(kmh / 3.6, 1.0)
                .critical_wind
                .speed_ms()
        })
    }
}

/// The memo key of a running case: the type's case and the section's line speed.
fn running_key(
    section: &SectionProperties,
    vehicle: &RollingStock,
    radius: f64,
    cant: f64,
) -> (CaseKey, u64) {
    (
        CaseKey::new(vehicle, section.structure.kind, radius, cant),
        section.line_speed_kmh.to_bits(),
    )
}

fn fail_safe(reason: &str) -> SectionEvaluation {
    SectionEvaluation {
        recommendation: Recommendation::Stop,
        governing_rolling_stock: None,
        standing_safe: false,
        reasons: vec![reason.to_string()],
        rolling_stock: Vec::new(),
    }
}

/// The most restrictive type governs; the first of equals, in the section's order.
fn combine(results: Vec<StockResult>) -> SectionEvaluation {
    let governing = results
        .iter()
        .reduce(|a, b| {
            if b.recommendation.severity_cmp(&a.recommendation) == Ordering::Greater {
                b
            } else {
                a
            }
        })
        .expect("at least one rolling stock type");
    SectionEvaluation {
        recommendation: governing.recommendation,
        governing_rolling_stock: Some(governing.rolling_stock_id.clone()),
        standing_safe: results.iter().all(|r| r.standing_safe),
        reasons: governing.reasons.clone(),
        rolling_stock: results.clone(),
    }
}

/// The result of one type on one curvature case of a section (`operations.md`
/// §3): the line speed, else the highest 5 km/h step below it with
/// D_HBN < D_ops, checked for the slower trains too.
fn evaluate_running(
    solver: &mut Solver,
    section: &SectionProperties,
    vehicle: &RollingStock,
    curvature: Curvature,
    config: &DecisionConfig,
) -> StockResult {
    let id = vehicle.id.as_str();
    let s = match solver {
        Ok(s) => s,
        Err(reason) => return StockResult::failed(id, reason.clone()),
    };
    let line_speed = section.line_speed_kmh.min(vehicle.max_speed_kmh);
    let line = s.check(line_speed);
    let allowed = if line.safe {
        Some(line_speed)
    } else {
        steps_below(line_speed, config.speed_step_kmh).find(|&v| s.is_safe(v))
    };
    let mut reasons = Vec::new();
    let recommendation = match allowed {
        Some(_) if line.safe => {
            reasons.push(format!(
                "D_HBN < {} at line speed {line_speed} km/h",
                config.d_ops
            ));
            Recommendation::Continue
        }
        Some(speed_kmh) if speed_kmh >= config.restrict_min_kmh => {
            reasons.push(format!(
                "D_HBN ≥ {} at line speed; < {} at {speed_kmh} km/h",
                config.d_ops, config.d_ops
            ));
            Recommendation::Restrict { speed_kmh }
        }
        Some(speed_kmh) => {
            reasons.push(format!(
                "the highest safe speed {speed_kmh} km/h is below the restriction minimum {} km/h",
                config.restrict_min_kmh
            ));
            Recommendation::Stop
        }
        None => {
            reasons.push(format!("D_HBN ≥ {} even at standstill", config.d_ops));
            Recommendation::Stop
        }
    };
    let recommendation = slower_speeds_safe(s, line_speed, recommendation, config, &mut reasons);
    if line_speed < section.line_speed_kmh {
        reasons.push(format!(
            "evaluated at the type's maximum speed {line_speed} km/h"
        ));
    }
    let recommended_speed = recommendation.speed_kmh().unwrap_or(match recommendation {
        Recommendation::Continue => line_speed,
        _ => 0.0,
    });
    let at_recommended = s.check(recommended_speed);
    let standing = s.check(0.0);
    let mut result = StockResult {
        rolling_stock_id: id.to_string(),
        recommendation,
        evaluated_line_speed_kmh: Some(line_speed),
        d_hbn_line_speed: Some(d_number(line.worst.d)),
        d_hbn_recommended: Some(d_number(at_recommended.worst.d)),
        u_cr_line_speed_ms: s.critical_wind(line_speed),
        u_cr_recommended_ms: s.critical_wind(recommended_speed),
        u_cr_standstill_ms: s.critical_wind(0.0),
        worst_direction_deg: Some(at_recommended.worst.direction_deg),
        wind_side: Some(at_recommended.worst.wind_side),
        standing_safe: standing.safe,
        curvature: Some(curvature),
        reasons,
        data_quality: Some(vehicle.data_quality),
    };
    fail_safe_on_numbers(
        &mut result,
        &[line.worst.d, at_recommended.worst.d, standing.worst.d],
    );
    result
}

/// A permitted speed must be safe for every train running at or below it,
/// not only at it: on canted curves D_HBN is not monotone in the running
/// speed (the cant helps at some speeds and not at others), so a speed that
/// is safe can lie above one that is not. Every 5 km/h step from the
/// restriction minimum up to the permitted speed is checked; the permitted
/// speed is lowered below the first unsafe step, or the section is STOP when
/// the restriction minimum itself is unsafe.
fn slower_speeds_safe(
    solver: &mut CaseSolver,
    line_speed: f64,
    recommendation: Recommendation,
    config: &DecisionConfig,
    reasons: &mut Vec<String>,
) -> Recommendation {
    let top = match recommendation {
        Recommendation::Continue => line_speed,
        Recommendation::Restrict { speed_kmh } => speed_kmh,
        Recommendation::Stop => return recommendation,
    };
    let step = config.speed_step_kmh;
    let mut v = (config.restrict_min_kmh / step).ceil() * step;
    let mut highest_safe: Option<f64> = None;
    while v < top {
        if !solver.is_safe(v) {
            reasons.push(format!(
                "D_HBN ≥ {} at {v} km/h, below the otherwise safe {top} km/h: slower trains would be at risk",
                config.d_ops
            ));
            return match highest_safe {
                Some(speed_kmh) => Recommendation::Restrict { speed_kmh },
                None => Recommendation::Stop,
            };
        }
        highest_safe = Some(v);
        v += step;
    }
    recommendation
}

/// An unstable suspension or a non-finite D never yields CONTINUE or RESTRICT.
fn fail_safe_on_numbers(result: &mut StockResult, ds: &[DValue]) {
    if ds.iter().any(|d| matches!(d, DValue::UnstableSuspension)) {
        result.recommendation = Recommendation::Stop;
        result.standing_safe = false;
        result
            .reasons
            .push("the suspension is statically unstable (D = ∞)".into());
    } else if ds.iter().any(|d| !d.value().is_finite()) {
        result.recommendation = Recommendation::Stop;
        result.standing_safe = false;
        result
            .reasons
            .push("numerical failure: a non-finite D".into());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ops::line::{CurvePiece, StructureSpec};

    fn commuter() -> RollingStock {
        RollingStock::from_json(include_str!(
            "../../data/rolling-stock/commuter-lead-car.json"
        ))
        .unwrap()
    }

    fn section(kind: Structure, speed: f64) -> SectionProperties {
        SectionProperties {
            name: "s".into(),
            km_start: 0.0,
            km_end: 1.0,
            line_speed_kmh: speed,
            structure: StructureSpec {
                kind,
                height_m: matches!(kind, Structure::Embankment | Structure::Bridge).then_some(10.0),
            },
            windbreak: false,
            curves: vec![],
            rolling_stock: vec!["commuter-lead-car".into()],
        }
    }

    fn stock() -> Vec<StockRef<'static>> {
        static COMMUTER: std::sync::OnceLock<RollingStock> = std::sync::OnceLock::new();
        vec![("commuter-lead-car", Some(COMMUTER.get_or_init(commuter)))]
    }

    #[test]
    fn severity_order() {
        use Recommendation::*;
        assert_eq!(
            Stop.severity_cmp(&Restrict { speed_kmh: 25.0 }),
            Ordering::Greater
        );
        assert_eq!(
            Restrict { speed_kmh: 30.0 }.severity_cmp(&Restrict { speed_kmh: 60.0 }),
            Ordering::Greater
        );
        assert_eq!(
            Continue.most_restrictive(Restrict { speed_kmh: 60.0 }),
            Restrict { speed_kmh: 60.0 }
        );
    }

    /// Weak wind: CONTINUE. validation.md §3: D(20 m/s, 90°, V = 0) = 0.1879,
    /// far below 0.8, and D at the worst direction is of the same order.
    #[test]
    fn weak_wind_continues() {
        let e = evaluate_section(
            &section(Structure::Flat, 120.0),
            &stock(),
            Some(15.0),
            &DecisionConfig::default(),
        );
        assert_eq!(e.recommendation, Recommendation::Continue);
        assert!(e.standing_safe);
        let r = &e.rolling_stock[0];
        assert!(r.d_hbn_line_speed.unwrap() < 0.8);
        // U_cr at standstill, worst direction: 44.93 m/s (validation.md §3)
        assert!(
            (r.u_cr_standstill_ms.unwrap() - 44.93).abs() < 0.05,
            "{r:?}"
        );
    }

    /// V_d = 33 m/s at 120 km/h on flat ground: D at 90° alone is above 0.87
    /// at 30 m/s (validation.md §3), so line speed fails; standing, D(33) is
    /// about 0.5 < 0.8, so a restricted speed exists. The restricted speed is
    /// the highest 5 km/h step whose D_HBN is below 0.8.
    #[test]
    fn strong_wind_restricts_to_a_5_kmh_step() {
        let config = DecisionConfig::default();
        let e = evaluate_section(
            &section(Structure::Flat, 120.0),
            &stock(),
            Some(33.0),
            &config,
        );
        let Recommendation::Restrict { speed_kmh } = e.recommendation else {
            panic!("expected RESTRICT, got {e:?}");
        };
        assert_eq!(speed_kmh % 5.0, 0.0);
        assert!(speed_kmh >= config.restrict_min_kmh && speed_kmh < 120.0);
        let r = &e.rolling_stock[0];
        assert!(r.d_hbn_line_speed.unwrap() >= 0.8);
        assert!(r.d_hbn_recommended.unwrap() < 0.8);
        // one step faster is not safe
        let case = RtriCase::new(&commuter(), Structure::Flat, rtri::Section::STRAIGHT).unwrap();
        assert!(!case.speed_check(33.0, speed_kmh + 5.0, 0.8).safe);
        assert_eq!(
            e.governing_rolling_stock.as_deref(),
            Some("commuter-lead-car")
        );
    }

    #[test]
    fn extreme_wind_stops_and_standing_is_unsafe() {
        let e = evaluate_section(
            &section(Structure::Bridge, 120.0),
            &stock(),
            Some(60.0),
            &DecisionConfig::default(),
        );
        assert_eq!(e.recommendation, Recommendation::Stop);
        assert!(!e.standing_safe);
    }

    #[test]
    fn tunnels_are_sheltered() {
        let e = evaluate_section(
            &section(Structure::Tunnel, 120.0),
            &stock(),
            Some(80.0),
            &DecisionConfig::default(),
        );
        assert_eq!(e.recommendation, Recommendation::Continue);
        assert!(e.reasons[0].contains("sheltered"));
    }

    /// operations.md §5: missing data is STOP with a reason naming it.
    #[test]
    fn missing_data_stops_with_the_reason() {
        let c = DecisionConfig::default();
        let flat = section(Structure::Flat, 120.0);
        let e = evaluate_section(&flat, &[], Some(15.0), &c);
        assert_eq!(e.recommendation, Recommendation::Stop);
        assert!(e.reasons[0].contains("no rolling stock"));
        let e = evaluate_section(&flat, &stock(), None, &c);
        assert_eq!(e.recommendation, Recommendation::Stop);
        assert!(e.reasons[0].contains("v_max_ms"));
        let e = evaluate_section(&flat, &[("ghost", None)], Some(15.0), &c);
        assert_eq!(e.recommendation, Recommendation::Stop);
        assert!(e.reasons[0].contains("ghost"));
        let mut no_bridge = commuter();
        no_bridge.aerodynamics.remove(&Structure::Bridge);
        let e = evaluate_section(
            &section(Structure::Bridge, 120.0),
            &[("c", Some(&no_bridge))],
            Some(15.0),
            &c,
        );
        assert_eq!(e.recommendation, Recommendation::Stop);
        assert!(e.reasons[0].contains("bridge"), "{:?}", e.reasons);
    }

    /// A curve adds a case; the worse one governs and is named.
    #[test]
    fn the_worse_curvature_case_governs() {
        let c = DecisionConfig::default();
        let mut s = section(Structure::Flat, 85.0);
        s.curves = vec![CurvePiece {
            km_start: Some(0.2),
            km_end: Some(0.6),
            radius_m: 400.0,
            cant_m: 0.105,
        }];
        let e = evaluate_section(&s, &stock(), Some(30.0), &c);
        let straight = evaluate_section(&section(Structure::Flat, 85.0), &stock(), Some(30.0), &c);
        assert!(e.recommendation.severity_cmp(&straight.recommendation) != Ordering::Less);
        assert!(e.rolling_stock[0].curvature.is_some());
    }

    /// On R 400 m / 105 mm at V_d = 31.9 m/s (a V_max of 29 m/s), D_HBN is
    /// below 0.8 at 70 km/h but not at 35 km/h (computed with this code): the
    /// plain downward search would permit 70 km/h and endanger a train
    /// running at 35. The permitted speed must be safe at every step from the
    /// restriction minimum up to it.
    #[test]
    fn permitted_speed_is_safe_for_slower_trains_too() {
        let c = DecisionConfig::default();
        let mut s = section(Structure::Flat, 120.0);
        s.curves = vec![CurvePiece {
            km_start: None,
            km_end: None,
            radius_m: 400.0,
            cant_m: 0.105,
        }];
        let case = RtriCase::new(
            &commuter(),
            Structure::Flat,
            rtri::Section::curve(400.0, 0.105),
        )
        .unwrap();
        let u = 31.9;
        let e = evaluate_section(&s, &stock(), Some(u), &c);
        match e.recommendation {
            Recommendation::Stop => {}
            Recommendation::Restrict { speed_kmh } => {
                let mut v = c.restrict_min_kmh;
                while v <= speed_kmh {
                    assert!(
                        case.speed_check(u, v, c.d_ops).safe,
                        "unsafe at {v} km/h under RESTRICT {speed_kmh}"
                    );
                    v += c.speed_step_kmh;
                }
            }
            Recommendation::Continue => panic!("CONTINUE at {u} m/s on this curve"),
        }
        // and the plain safe-speed search alone would have allowed more
        let plain = case
            .safe_speed(u, c.d_ops, 120.0, 5.0)
            .allowed_speed_kmh()
            .unwrap_or(0.0);
        assert!(e.recommendation.speed_kmh().unwrap_or(0.0) <= plain);
    }

    /// Prefetching computes every running case and standing check of the
    /// sections given (here a curve with its straight rest, on several
    /// structures and speeds, and a tunnel, which has none), in parallel, to
    /// the same values the one-by-one evaluation gives; the evaluations
    /// after it compute nothing.
    #[test]
    fn prefetched_cases_equal_the_ones_computed_in_turn() {
        let c = DecisionConfig::default();
        let vehicle = commuter();
        let mut curved = section(Structure::Embankment, 95.0);
        curved.curves = vec![CurvePiece {
            km_start: Some(0.2),
            km_end: Some(0.6),
            radius_m: -600.0,
            cant_m: 0.08,
        }];
        let sections = [
            curved,
            section(Structure::Flat, 120.0),
            section(Structure::Bridge, 85.0),
            section(Structure::Flat, 120.0),
            section(Structure::Tunnel, 120.0),
        ];
        let mut one_by_one = Evaluator::new(Some(32.0), &c);
        let expected: Vec<_> = sections
            .iter()
            .map(|s| one_by_one.section(s, &stock()))
            .collect();

        let mut prefetched = Evaluator::new(Some(32.0), &c);
        prefetched.prefetch(sections.iter().map(|s| (s, &vehicle)), []);
        assert_eq!(prefetched.memo.cases.len(), 4);
        let got: Vec<_> = sections
            .iter()
            .map(|s| prefetched.section(s, &stock()))
            .collect();
        assert_eq!(prefetched.memo.cases.len(), 4);
        assert_eq!(got, expected);

        // standing checks alone: one solver per curvature case and structure
        let standing: Vec<bool> = sections
            .iter()
            .map(|s| one_by_one.standing_safe(s, &stock()))
            .collect();
        let mut prefetched = Evaluator::new(Some(32.0), &c);
        prefetched.prefetch([], sections.iter().map(|s| (s, &vehicle)));
        assert_eq!(prefetched.memo.solvers.len(), 4);
        let got: Vec<bool> = sections
            .iter()
            .map(|s| prefetched.standing_safe(s, &stock()))
            .collect();
        assert_eq!(prefetched.memo.solvers.len(), 4);
        assert_eq!(got, standing);
    }

    /// The unsafe shortcut never changes a verdict: at winds around the
    /// limit, on straight track and on a canted curve, `is_safe` at every
    /// 5 km/h step (tried on the worst direction of the check before it)
    /// equals the full search's verdict, and it does take the shortcut.
    #[test]
    fn unsafe_shortcut_agrees_with_the_full_search() {
        let vehicle = commuter();
        let mut shortcuts = 0;
        for u in [25.0, 30.0, 35.0, 40.0] {
            for curvature in [
                Curvature::new(f64::INFINITY, 0.0),
                Curvature::new(-400.0, 0.105),
            ] {
                let make = || solver(&vehicle, Structure::Bridge, curvature, u, 0.85).unwrap();
                let (mut fast, mut full) = (make(), make());
                fast.check(130.0);
                for k in (0..=26).rev() {
                    let v = k as f64 * 5.0;
                    let before = fast.checks.len();
                    assert_eq!(
                        fast.is_safe(v),
                        full.check(v).safe,
                        "U {u}, {curvature:?}, {v} km/h"
                    );
                    shortcuts += usize::from(fast.checks.len() == before && v != 130.0);
                }
            }
        }
        assert!(shortcuts > 0);
    }
}
