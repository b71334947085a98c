//! The decision rules of `operations.md` §3 and §5, pure: the result of one
//! rolling stock type on one curvature case of a section, the worst case of
//! a type, the most restrictive type of a section, and the standing check.
//!
//! [`section_with`] and [`standing_with`] take the per-case computation as a
//! function, so that [`evaluate_section`] and [`standing_safe`] (which
//! compute every case afresh) and the [`Evaluator`](crate::ops::evaluate::Evaluator)
//! (which remembers cases) apply the same rules, through the same code.

use crate::ops::config::DecisionConfig;
use crate::ops::evaluate::recommendation::{
    Curvature, Recommendation, SectionEvaluation, StockRef, StockResult,
};
use crate::ops::evaluate::solver::{CaseSolver, Solver, solver};
use crate::ops::line::SectionProperties;
use crate::physics::coefficients::Structure;
use crate::physics::rolling_stock::RollingStock;
use crate::physics::rtri::{DValue, SpeedCheck, steps_below};

/// Evaluate a section: `stock` holds, for each id the section names, the
/// stored type or None when it is missing. `design_wind_ms` is V_d, None
/// when the track has no V_max.
pub fn evaluate_section(
    section: &SectionProperties,
    stock: &[StockRef<'_>],
    design_wind_ms: Option<f64>,
    config: &DecisionConfig,
) -> SectionEvaluation {
    section_with(section, stock, design_wind_ms, |vehicle, v_d, curvature| {
        let mut s = section_solver(section, vehicle, v_d, curvature, config);
        running_case(&mut s, section, vehicle, curvature, config)
    })
}

/// Would a train standing in the section be safe at `v_d` for every type
/// that runs there (D_HBN(V_d, 0) < D_ops)? Tunnels are; missing data is not.
pub fn standing_safe(
    section: &SectionProperties,
    stock: &[StockRef<'_>],
    v_d: f64,
    config: &DecisionConfig,
) -> bool {
    standing_with(section, stock, Some(v_d), |vehicle, v_d, curvature| {
        let mut s = section_solver(section, vehicle, v_d, curvature, config);
        standing_case(&mut s)
    })
}

/// The solver of one case of the section: `vehicle` on its structure and
/// `curvature` at V_d `v_d`, against `config`'s D_ops.
fn section_solver(
    section: &SectionProperties,
    vehicle: &RollingStock,
    v_d: f64,
    curvature: Curvature,
    config: &DecisionConfig,
) -> Solver {
    solver(
        vehicle,
        section.structure.kind,
        curvature,
        v_d,
        config.d_ops,
    )
}

/// Tunnels are sheltered (`operations.md` §5): nothing is computed for them.
pub fn sheltered(section: &SectionProperties) -> bool {
    section.structure.kind == Structure::Tunnel
}

/// The curvature cases the rules evaluate in a section: those of
/// [`SectionProperties::curvature_cases`], none in a tunnel.
pub fn curvatures(section: &SectionProperties) -> Vec<Curvature> {
    if sheltered(section) {
        return Vec::new();
    }
    section
        .curvature_cases()
        .into_iter()
        .map(|(radius, cant)| Curvature::new(radius, cant))
        .collect()
}

/// The recommendation for a section (`operations.md` §3, §5), with
/// `running(vehicle, v_d, curvature)` the result of one type on one
/// curvature case ([`running_case`] on that case's solver). Tunnels are
/// CONTINUE; no rolling stock, no V_d, a type that is not stored or whose
/// gauge is refused ([`gauge_refusal`]) is STOP;
/// otherwise each type's worst curvature case, and the most restrictive type
/// governs.
pub fn section_with(
    section: &SectionProperties,
    stock: &[StockRef<'_>],
    design_wind_ms: Option<f64>,
    mut running: impl FnMut(&RollingStock, f64, Curvature) -> StockResult,
) -> SectionEvaluation {
    if sheltered(section) {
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
    let Some(v_d) = design_wind_ms else {
        return fail_safe("the track has no v_max_ms: the design wind speed is unknown");
    };
    let results: Vec<StockResult> = stock
        .iter()
        .map(|(id, vehicle)| match vehicle {
            None => StockResult::failed(id, format!("rolling stock `{id}` is not stored")),
            Some(v) => match gauge_refusal(section, v) {
                Some(reason) => StockResult::failed(id, reason),
                None => marked(
                    section,
                    worst_case(section, |curvature| running(v, v_d, curvature)),
                ),
            },
        })
        .collect();
    combine(results)
}

/// Why `vehicle` may not be evaluated on `section` for its gauge, if so: the
/// section states a gauge and the type states another or none (unknown is
/// not "fits": `physics::rolling_stock::RollingStock::gauge_mm`). A section
/// that states no gauge (documents before issue 15) checks nothing.
pub fn gauge_refusal(section: &SectionProperties, vehicle: &RollingStock) -> Option<String> {
    let gauge = section.gauge_mm?;
    match vehicle.gauge_mm {
        Some(g) if g == gauge => None,
        Some(g) => Some(format!(
            "rolling stock `{}` runs on {g} mm gauge, the section is {gauge} mm: not evaluated",
            vehicle.id
        )),
        None => Some(format!(
            "rolling stock `{}` states no gauge_mm, the section is {gauge} mm: not evaluated as if it fitted",
            vehicle.id
        )),
    }
}

/// A result on a section with estimated or assumed values says so: its
/// `section_data_quality` is `estimated` and a reason names the values. A
/// section without them is left as it was (its records keep their bytes).
/// Done here, not in the per-case computation, because the evaluator's memo
/// shares a case between sections of equal structure and curvature.
fn marked(section: &SectionProperties, mut result: StockResult) -> StockResult {
    if let Some(p) = &section.provenance
        && let Some(quality) = p.data_quality()
    {
        result.section_data_quality = Some(quality);
        result.reasons.push(format!(
            "the section's data is {quality}: {} ({})",
            p.summary(),
            p.source
        ));
    }
    result
}

/// Whether a standing train is safe at V_d for every type of the section,
/// with `standing(vehicle, v_d, curvature)` the check of one case
/// ([`standing_case`] on its solver). Tunnels are; no V_d, no rolling stock,
/// a type that is not stored or whose gauge is refused is not.
pub fn standing_with(
    section: &SectionProperties,
    stock: &[StockRef<'_>],
    design_wind_ms: Option<f64>,
    mut standing: impl FnMut(&RollingStock, f64, Curvature) -> bool,
) -> bool {
    if sheltered(section) {
        return true;
    }
    let Some(v_d) = design_wind_ms else {
        return false;
    };
    !stock.is_empty()
        && stock.iter().all(|(_, vehicle)| {
            vehicle.is_some_and(|v| {
                gauge_refusal(section, v).is_none()
                    && curvatures(section)
                        .into_iter()
                        .all(|curvature| standing(v, v_d, curvature))
            })
        })
}

/// D_HBN(V_d, 0) < D_ops on one case, finite; false when the case cannot be
/// evaluated.
pub fn standing_case(solver: &mut Solver) -> bool {
    solver.as_mut().is_ok_and(|s| {
        let d = s.check(0.0).worst.d;
        d.value().is_finite() && d.value() < s.d_ops()
    })
}

/// The worst curvature case of the section for one type: the first of the
/// most restrictive, in the section's order.
fn worst_case(
    section: &SectionProperties,
    mut case: impl FnMut(Curvature) -> StockResult,
) -> StockResult {
    let mut worst: Option<StockResult> = None;
    for curvature in curvatures(section) {
        let result = case(curvature);
        let replace = worst.as_ref().is_none_or(|w| {
            result
                .recommendation
                .is_more_restrictive_than(&w.recommendation)
        });
        if replace {
            worst = Some(result);
        }
    }
    worst.expect("a section has at least one curvature case")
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
            if b.recommendation.is_more_restrictive_than(&a.recommendation) {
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
/// D_HBN < D_ops, checked for the slower trains too; STOP on a case that
/// cannot be evaluated or a number that fails (§5).
pub fn running_case(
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
    let mut reasons = Vec::new();
    let recommendation = speed_search(s, line, config, &mut reasons);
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
        d_hbn_line_speed: Some(line.worst.d.value()),
        d_hbn_recommended: Some(at_recommended.worst.d.value()),
        u_cr_line_speed_ms: s.critical_wind(line_speed),
        u_cr_recommended_ms: s.critical_wind(recommended_speed),
        u_cr_standstill_ms: s.critical_wind(0.0),
        worst_direction_deg: Some(at_recommended.worst.direction_deg),
        wind_side: Some(at_recommended.worst.wind_side),
        standing_safe: standing.safe,
        curvature: Some(curvature),
        reasons,
        data_quality: Some(vehicle.data_quality),
        section_data_quality: None,
    };
    fail_safe_on_numbers(
        &mut result,
        &[line.worst.d, at_recommended.worst.d, standing.worst.d],
    );
    result
}

/// `operations.md` §3 at the check `line` of the line speed: CONTINUE when
/// it is safe; else RESTRICT to the highest safe 5 km/h step below it if that
/// is at least `restrict_min`; else STOP. The reason is pushed to `reasons`.
fn speed_search(
    s: &mut CaseSolver,
    line: SpeedCheck,
    config: &DecisionConfig,
    reasons: &mut Vec<String>,
) -> Recommendation {
    let line_speed = line.train_speed_kmh;
    if line.safe {
        reasons.push(format!(
            "D_HBN < {} at line speed {line_speed} km/h",
            config.d_ops
        ));
        return Recommendation::Continue;
    }
    match steps_below(line_speed, config.speed_step_kmh).find(|&v| s.is_safe(v)) {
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
    }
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
pub(super) mod tests {
    use super::*;
    use crate::ops::line::{CurvePiece, StructureSpec};
    use crate::physics::data_quality::DataQuality;
    use crate::physics::rtri::{self, RtriCase};
    use std::cmp::Ordering;

    pub(in crate::ops::evaluate) fn commuter() -> RollingStock {
        RollingStock::from_json(include_str!(
            "../../../data/rolling-stock/commuter-lead-car.json"
        ))
        .unwrap()
    }

    pub(in crate::ops::evaluate) fn section(kind: Structure, speed: f64) -> SectionProperties {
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
            gauge_mm: None,
            provenance: None,
        }
    }

    pub(in crate::ops::evaluate) fn stock() -> Vec<StockRef<'static>> {
        static COMMUTER: std::sync::OnceLock<RollingStock> = std::sync::OnceLock::new();
        vec![("commuter-lead-car", Some(COMMUTER.get_or_init(commuter)))]
    }

    /// The evaluation of a `section(kind, 120 km/h)` with the commuter car
    /// at V_d = `wind_ms` under the default configuration.
    fn evaluate_at_120(kind: Structure, wind_ms: f64) -> SectionEvaluation {
        evaluate_section(
            &section(kind, 120.0),
            &stock(),
            Some(wind_ms),
            &DecisionConfig::default(),
        )
    }

    /// Weak wind: CONTINUE. validation.md §3: D(20 m/s, 90°, V = 0) = 0.1879,
    /// far below 0.8, and D at the worst direction is of the same order.
    #[test]
    fn weak_wind_continues() {
        let e = evaluate_at_120(Structure::Flat, 15.0);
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
        let e = evaluate_at_120(Structure::Flat, 33.0);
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
        let e = evaluate_at_120(Structure::Bridge, 60.0);
        assert_eq!(e.recommendation, Recommendation::Stop);
        assert!(!e.standing_safe);
    }

    #[test]
    fn tunnels_are_sheltered() {
        let e = evaluate_at_120(Structure::Tunnel, 80.0);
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

    /// A section that states its gauge refuses a type of another gauge and
    /// one of no stated gauge (STOP, not standing-safe, with the reason); a
    /// type of its gauge is evaluated as on a section that states none.
    #[test]
    fn a_gauge_mismatch_or_an_unknown_gauge_is_stop() {
        let config = DecisionConfig::default();
        let mut s = section(Structure::Flat, 120.0);
        let plain = evaluate_section(&s, &stock(), Some(15.0), &config);
        assert_eq!(plain.recommendation, Recommendation::Continue);
        s.gauge_mm = Some(1067);
        let same = evaluate_section(&s, &stock(), Some(15.0), &config);
        assert_eq!(same, plain);
        s.gauge_mm = Some(1435);
        let other = evaluate_section(&s, &stock(), Some(15.0), &config);
        assert_eq!(other.recommendation, Recommendation::Stop);
        assert!(other.reasons[0].contains("runs on 1067 mm gauge, the section is 1435 mm"));
        assert!(!standing_safe(&s, &stock(), 15.0, &config));
        let mut unknown = commuter();
        unknown.gauge_mm = None;
        let refs: Vec<StockRef<'_>> = vec![("commuter-lead-car", Some(&unknown))];
        s.gauge_mm = Some(1067);
        let e = evaluate_section(&s, &refs, Some(15.0), &config);
        assert_eq!(e.recommendation, Recommendation::Stop);
        assert!(
            e.reasons[0].contains("states no gauge_mm"),
            "{:?}",
            e.reasons
        );
        s.gauge_mm = None;
        assert_eq!(evaluate_section(&s, &refs, Some(15.0), &config), plain);
    }

    /// A section with derived values marks each result `estimated` and names
    /// them; without, the result has no such field (records keep their bytes).
    #[test]
    fn estimated_sections_say_so() {
        use crate::ops::line_provenance::{Basis, DerivedValue, Provenance};
        let config = DecisionConfig::default();
        let mut s = section(Structure::Flat, 120.0);
        let plain = evaluate_section(&s, &stock(), Some(15.0), &config);
        assert_eq!(plain.rolling_stock[0].section_data_quality, None);
        let json = serde_json::to_string(&plain.rolling_stock[0]).unwrap();
        assert!(!json.contains("section_data_quality"), "{json}");
        s.provenance = Some(Provenance {
            source: "OpenStreetMap".into(),
            source_ids: vec![],
            derived: vec![DerivedValue {
                pointer: "/curves".into(),
                basis: Basis::Estimated,
                rule: "circle fit".into(),
            }],
        });
        let e = evaluate_section(&s, &stock(), Some(15.0), &config);
        let r = &e.rolling_stock[0];
        assert_eq!(r.section_data_quality, Some(DataQuality::Estimated));
        assert_eq!(r.recommendation, plain.rolling_stock[0].recommendation);
        assert!(r.reasons.last().unwrap().contains("/curves (estimated)"));
    }
}
