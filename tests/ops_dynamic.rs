//! The dynamic check's escalation search (`ops::dynamic`, `operations.md`
//! §3) with real 42-DOF simulations of the shipped commuter car.
//!
//! The scenario is that of tests/api_dynamic.rs: Burgers–Rott, R_c 30 m,
//! V_d 27 m/s, c_t 0.4, a northbound section with the vortex moving toward
//! 250° (ψ = 70° northbound, −110° southbound), flat ground, D_ops 0.85. The
//! expected outcome is this product's own measurement (docs/decisions.md):
//! D_max 0.874 at 120 km/h (y = +15 m), every case under 0.85 at 100 km/h
//! (largest 0.732). The invariants checked with it do not depend on it.

use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::ops::dynamic::{
    CaseOutcome, DynamicVortex, SectionInput, Simulator, check_section,
};
use tornado_guard::ops::evaluate::Recommendation;
use tornado_guard::physics::coefficients::Structure;
use tornado_guard::physics::rolling_stock::RollingStock;
use tornado_guard::physics::vortex::VortexModel;

fn car() -> RollingStock {
    RollingStock::from_json(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap()
}

#[test]
fn an_unsafe_line_speed_escalates_to_the_highest_speed_whose_steps_all_pass() {
    let config = DecisionConfig {
        d_ops: 0.85,
        restrict_min_kmh: 100.0,
        speed_step_kmh: 20.0,
        dynamic_step_s: Some(0.002),
        ..DecisionConfig::default()
    };
    let car = car();
    let input = SectionInput {
        section_id: "S".into(),
        structure: Structure::Flat,
        line_speed_kmh: 120.0,
        heading_deg: 0.0,
        vortex_heading_deg: 250.0,
        quasi_static: Recommendation::Continue,
        rolling_stock: vec![&car],
    };
    let vortex = DynamicVortex::new(VortexModel::BurgersRott, 30.0, 27.0, 10.8);
    let mut sim = Simulator::new(vortex, &config);
    let check = check_section(&input, &mut sim, &mut || true);
    assert!(check.complete);
    assert!(check.escalated);
    assert_eq!(
        check.recommendation,
        Recommendation::Restrict { speed_kmh: 100.0 }
    );
    let d_max = |speed: f64| {
        check
            .cases
            .iter()
            .filter(|c| c.train_speed_kmh == speed)
            .map(|c| match c.outcome {
                CaseOutcome::Simulated { d_max, .. } => d_max,
                _ => panic!("every case is simulated: {c:?}"),
            })
            .fold(f64::NEG_INFINITY, f64::max)
    };
    assert!((d_max(120.0) - 0.874).abs() < 0.01, "{}", d_max(120.0));
    assert!(d_max(100.0) < 0.85 && (d_max(100.0) - 0.732).abs() < 0.01);
    assert_eq!(
        check.cases.len(),
        20,
        "two levels × 2 directions × 5 offsets"
    );
    assert_eq!(sim.simulations, 20);
    // Equal cases are not simulated again: a second section with the same
    // heading costs nothing and gives the same answer.
    let again = check_section(&input, &mut sim, &mut || true);
    assert_eq!(sim.simulations, 20);
    assert_eq!(again, check);
}

#[test]
fn stop_is_left_alone_and_an_exhausted_budget_never_confirms() {
    let config = DecisionConfig::default();
    let car = car();
    let mut input = SectionInput {
        section_id: "S".into(),
        structure: Structure::Flat,
        line_speed_kmh: 120.0,
        heading_deg: 0.0,
        vortex_heading_deg: 250.0,
        quasi_static: Recommendation::Stop,
        rolling_stock: vec![&car],
    };
    let vortex = DynamicVortex::new(VortexModel::BurgersRott, 30.0, 27.0, 10.8);
    let mut sim = Simulator::new(vortex, &config);
    let check = check_section(&input, &mut sim, &mut || true);
    assert_eq!(check.recommendation, Recommendation::Stop);
    assert!(check.cases.is_empty());
    // No time left: nothing is simulated and the quasi-static answer stands,
    // marked incomplete.
    input.quasi_static = Recommendation::Restrict { speed_kmh: 60.0 };
    let check = check_section(&input, &mut sim, &mut || false);
    assert_eq!(sim.simulations, 0);
    assert!(!check.complete && !check.escalated);
    assert_eq!(check.recommendation, input.quasi_static);
    assert_eq!(check.cases.len(), 10);
}
