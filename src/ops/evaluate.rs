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
use crate::physics::rtri::{self, DValue, RtriCase, SafeSpeedOutcome, WindSide};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::HashMap;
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
    pub data_quality: Option<String>,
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

/// Evaluate a section: `stock` holds, for each id the section names, the
/// stored type or None when it is missing. `design_wind_ms` is V_d, None
/// when the track has no V_max.
pub fn evaluate_section(
    section: &SectionProperties,
    stock: &[(String, Option<RollingStock>)],
    design_wind_ms: Option<f64>,
    config: &DecisionConfig,
) -> SectionEvaluation {
    Evaluator::new(design_wind_ms, config).section(section, stock)
}

/// Would a train standing in the section be safe at `v_d` for every type
/// that runs there (D_HBN(V_d, 0) < D_ops)? Tunnels are; missing data is not.
pub fn standing_safe(
    section: &SectionProperties,
    stock: &[(String, Option<RollingStock>)],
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
    /// D_HBN(V_d, 0) < D_ops.
    standing: HashMap<CaseKey, bool>,
}

impl EvaluationMemo {
    /// How many cases are remembered.
    pub fn len(&self) -> usize {
        self.cases.len() + self.standing.len()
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
        stock: &[(String, Option<RollingStock>)],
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
    pub fn standing_safe(
        &mut self,
        section: &SectionProperties,
        stock: &[(String, Option<RollingStock>)],
    ) -> bool {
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
        let config = self.config;
        *self.memo.standing.entry(key).or_insert_with(|| {
            let geometry = if radius.is_finite() {
                rtri::Section::curve(radius.abs(), cant)
            } else {
                rtri::Section::STRAIGHT
            };
            geometry
                .validate(vehicle.contact_half_distance_m)
                .is_empty()
                && RtriCase::new(vehicle, section.structure.kind, geometry).is_ok_and(|case| {
                    let d = case.speed_check(v_d, 0.0, config.d_ops).worst.d;
                    d.value().is_finite() && d.value() < config.d_ops
                })
        })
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
            let key = (
                CaseKey::new(vehicle, section.structure.kind, radius, cant),
                section.line_speed_kmh.to_bits(),
            );
            let config = self.config;
            let result = self.memo.cases.entry(key).or_insert_with(|| {
                let curvature = Curvature {
                    radius_m: radius.is_finite().then_some(radius),
                    cant_m: cant,
                };
                evaluate_case(section, vehicle, v_d, curvature, config)
            });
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

fn evaluate_case(
    section: &SectionProperties,
    vehicle: &RollingStock,
    v_d: f64,
    curvature: Curvature,
    config: &DecisionConfig,
) -> StockResult {
    let id = vehicle.id.as_str();
    let geometry = match curvature.radius_m {
        Some(r) => rtri::Section::curve(r.abs(), curvature.cant_m),
        None => rtri::Section::STRAIGHT,
    };
    if let Some(e) = geometry.validate(vehicle.contact_half_distance_m).first() {
        return StockResult::failed(id, format!("curve unusable for `{id}`: {}", e.message));
    }
    let case = match RtriCase::new(vehicle, section.structure.kind, geometry) {
        Ok(c) => c,
        Err(e) => return StockResult::failed(id, format!("rolling stock `{id}`: {e}")),
    };
    let line_speed = section.line_speed_kmh.min(vehicle.max_speed_kmh);
    let safe = case.safe_speed(v_d, config.d_ops, line_speed, config.speed_step_kmh);
    let standing = case.speed_check(v_d, 0.0, config.d_ops);
    let mut reasons = Vec::new();
    let recommendation = match safe.outcome {
        SafeSpeedOutcome::LineSpeedSafe => {
            reasons.push(format!(
                "D_HBN < {} at line speed {line_speed} km/h",
                config.d_ops
            ));
            Recommendation::Continue
        }
        SafeSpeedOutcome::Restricted { speed_kmh, .. } if speed_kmh >= config.restrict_min_kmh => {
            reasons.push(format!(
                "D_HBN ≥ {} at line speed; < {} at {speed_kmh} km/h",
                config.d_ops, config.d_ops
            ));
            Recommendation::Restrict { speed_kmh }
        }
        SafeSpeedOutcome::Restricted { speed_kmh, .. } => {
            reasons.push(format!(
                "the highest safe speed {speed_kmh} km/h is below the restriction minimum {} km/h",
                config.restrict_min_kmh
            ));
            Recommendation::Stop
        }
        SafeSpeedOutcome::NoSafeSpeed => {
            reasons.push(format!("D_HBN ≥ {} even at standstill", config.d_ops));
            Recommendation::Stop
        }
    };
    let recommendation =
        slower_speeds_safe(&case, v_d, line_speed, recommendation, config, &mut reasons);
    if line_speed < section.line_speed_kmh {
        reasons.push(format!(
            "evaluated at the type's maximum speed {line_speed} km/h"
        ));
    }
    let recommended_speed = recommendation.speed_kmh().unwrap_or(match recommendation {
        Recommendation::Continue => line_speed,
        _ => 0.0,
    });
    let at_recommended = safe
        .checks
        .iter()
        .find(|c| c.train_speed_kmh == recommended_speed)
        .copied()
        .unwrap_or_else(|| case.speed_check(v_d, recommended_speed, config.d_ops));
    let u_cr = |kmh: f64| {
        case.worst_direction(kmh / 3.6, 1.0)
            .critical_wind
            .speed_ms()
    };
    let mut result = StockResult {
        rolling_stock_id: id.to_string(),
        recommendation,
        evaluated_line_speed_kmh: Some(line_speed),
        d_hbn_line_speed: Some(d_number(safe.checks[0].worst.d)),
        d_hbn_recommended: Some(d_number(at_recommended.worst.d)),
        u_cr_line_speed_ms: u_cr(line_speed),
        u_cr_recommended_ms: u_cr(recommended_speed),
        u_cr_standstill_ms: u_cr(0.0),
        worst_direction_deg: Some(at_recommended.worst.direction_deg),
        wind_side: Some(at_recommended.worst.wind_side),
        standing_safe: standing.safe,
        curvature: Some(curvature),
        reasons,
        data_quality: Some(vehicle.data_quality.clone()),
    };
    fail_safe_on_numbers(
        &mut result,
        &[
            safe.checks[0].worst.d,
            at_recommended.worst.d,
            standing.worst.d,
        ],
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
    case: &RtriCase,
    v_d: f64,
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
        if !case.speed_check(v_d, v, config.d_ops).safe {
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

    fn stock() -> Vec<(String, Option<RollingStock>)> {
        vec![("commuter-lead-car".into(), Some(commuter()))]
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
        let e = evaluate_section(&flat, &[("ghost".into(), None)], Some(15.0), &c);
        assert_eq!(e.recommendation, Recommendation::Stop);
        assert!(e.reasons[0].contains("ghost"));
        let mut no_bridge = commuter();
        no_bridge.aerodynamics.remove(&Structure::Bridge);
        let e = evaluate_section(
            &section(Structure::Bridge, 120.0),
            &[("c".into(), Some(no_bridge))],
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
}
