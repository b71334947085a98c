//! The 42-DOF dynamic model on the worst crossings of a run, reported
//! beside the quasi-static estimate (not folded into it: a few simulations
//! cannot carry a probability over 10⁶ tornadoes).
//!
//! One adapter, [`simulate_crossing`], calls the model only through its
//! public entry point [`simulate_encounter`]: the crossing's vortex (model,
//! R_c, V_max, V_m), the section's line speed, ψ from the bearing of the
//! section's segment nearest the path and the vortex heading
//! ([`approach_angle_deg`]), y = +max(closest distance, 0.6 R_c) (the side
//! where the swirl adds, `physics.md` §3; 0.6 R_c the paper's worst passing
//! distance), for a rolling stock of the section on its structure.

use crate::ops::dynamic::approach_angle_deg;
use crate::ops::geo::bearing;
use crate::physics::coefficients::Structure;
use crate::physics::encounter::Encounter;
use crate::physics::rolling_stock::RollingStock;
use crate::physics::simulation::{EncounterSettings, simulate_encounter};
use crate::risk::line_model::SectionModel;
use crate::risk::tally::WorstCrossing;
use serde::Serialize;

/// What the dynamic model says of one crossing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DynamicCrossing {
    pub tornado_index: u64,
    pub section_id: String,
    pub v_max_ms: f64,
    pub core_radius_m: f64,
    pub psi_deg: f64,
    pub y_m: f64,
    pub train_speed_kmh: f64,
    /// Quasi-static: peak wind − U_cr, m/s.
    pub margin_ms: f64,
    /// 42-DOF D_max (filtered wheel metric), or the reason it failed.
    pub d_max: Option<f64>,
    pub wheel_lift: Option<bool>,
    pub error: Option<String>,
}

/// Simulate `worst` on `section` with `vehicle` on `structure`.
pub fn simulate_crossing(
    worst: &WorstCrossing,
    section: &SectionModel,
    vehicle: &RollingStock,
    structure: Structure,
) -> DynamicCrossing {
    let t = worst.tornado;
    let (a, b) = (t.start, t.end());
    let seg = section
        .points
        .windows(2)
        .min_by(|p, q| {
            let d = |w: &[crate::ops::geo::Enu]| {
                crate::ops::geo::segment_segment_distance(a, b, w[0], w[1])
            };
            d(p).total_cmp(&d(q))
        })
        .map(|w| (w[0], w[1]));
    let (p0, p1) = seg.unwrap_or((section.points[0], section.points[0]));
    let train_heading = bearing(p0, p1).to_degrees();
    let psi = approach_angle_deg(train_heading, t.vortex.heading_deg);
    // a train meets a crossing vortex at a passing distance set by its
    // timing: the worse side (y > 0, where the swirl adds to the relative
    // wind, physics.md §3), at the closest distance of the path but no
    // closer than the paper's worst, 0.6 R_c
    let y = worst
        .closest_m
        .max(0.6 * t.vortex.core_radius_m)
        .min(10_000.0);
    let encounter = Encounter {
        model: t.vortex.model,
        core_radius_m: t.vortex.core_radius_m,
        v_max_ms: t.vortex.v_max_ms,
        c_t: None,
        v_m_ms: Some(t.vortex.v_m_ms),
        train_speed_kmh: section.line_speed_kmh,
        psi_deg: psi,
        y_m: y,
        rotation: 1,
        air_density_kg_m3: crate::physics::encounter::DEFAULT_AIR_DENSITY,
    };
    let result = simulate_encounter(
        vehicle,
        &encounter,
        structure,
        None,
        &EncounterSettings::default(),
    );
    let (d_max, wheel_lift, error) = match result {
        Ok(r) => (
            Some(r.d_max.filtered.wheel),
            Some(r.lift_off.occurred),
            None,
        ),
        Err(e) => (None, None, Some(e.to_string())),
    };
    DynamicCrossing {
        tornado_index: worst.index,
        section_id: section.id.clone(),
        v_max_ms: t.vortex.v_max_ms,
        core_radius_m: t.vortex.core_radius_m,
        psi_deg: psi,
        y_m: encounter.y_m,
        train_speed_kmh: section.line_speed_kmh,
        margin_ms: worst.margin_ms,
        d_max,
        wheel_lift,
        error,
    }
}
