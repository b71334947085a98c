//! The dynamic check of `operations.md` §3: the 42-DOF encounter simulation
//! of `physics::simulation` run for a section whose quasi-static answer is
//! CONTINUE or RESTRICT, to see whether the passing vortex itself (not only
//! a steady wind of the same speed) keeps D_max under D_ops.
//!
//! For each rolling stock type of the section, both directions of travel
//! and each passing distance y over [−R_c, +R_c]:
//! - the vortex is the track's model and core radius (defaults: Burgers–Rott,
//!   30 m), V_max = V_d and c_t = V_m / V_d, rotating counter-clockwise
//!   (`physics.md` §1: σ = +1 unless the input says otherwise; a track has no
//!   rotation field);
//! - ψ is the direction from which the vortex approaches, from the train's
//!   heading, positive to its right (`physics.md` §2), from the section's
//!   heading where the vortex passes closest and the path's heading there,
//!   rounded to the degree (a radar heading is not finer);
//! - the running speed is the recommended speed (the type's maximum if lower).
//!
//! A section is confirmed when every case gives D_max < D_ops. Otherwise the
//! check escalates: every speed step from `restrict_min` upward is simulated
//! until one fails, and the highest speed below it whose every step passed is
//! the new RESTRICT, or STOP when none passed. A numerical failure counts as
//! a failed case. The result is the more restrictive of the quasi-static and
//! the dynamic answer: the check never relaxes a recommendation.
//!
//! Pure: the caller supplies the clock (`keep_going`) and stores the results.

use crate::ops::assess::{Network, SectionAssessment, TrackAssessment, predicted_path};
use crate::ops::config::DecisionConfig;
use crate::ops::corridor::PredictedPath;
use crate::ops::evaluate::Recommendation;
use crate::ops::geo::{Enu, LocalFrame, bearing, point_segment_distance};
use crate::ops::line::Section;
use crate::ops::track::VortexTrack;
use crate::physics::coefficients::Structure;
use crate::physics::encounter::Encounter;
use crate::physics::rolling_stock::RollingStock;
use crate::physics::simulation::{EncounterError, EncounterSettings, simulate_encounter};
use crate::physics::vortex::VortexModel;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use utoipa::ToSchema;

/// The vortex as the dynamic check simulates it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DynamicVortex {
    #[schema(value_type = String)]
    pub model: VortexModel,
    pub core_radius_m: f64,
    /// V_max of the simulation: the design wind speed V_d.
    pub v_max_ms: f64,
    /// c_t = V_m / V_d, at most 1.
    pub c_t: f64,
    /// σ: +1 counter-clockwise seen from above.
    pub rotation: i32,
}

impl DynamicVortex {
    /// The simulated vortex of a track with translation speed `v_m` (m/s)
    /// and design wind speed `v_d`.
    pub fn new(model: VortexModel, core_radius_m: f64, v_d: f64, v_m: f64) -> Self {
        Self {
            model,
            core_radius_m,
            v_max_ms: v_d,
            c_t: (v_m / v_d).clamp(0.0, 1.0),
            rotation: 1,
        }
    }

    /// The passing distances y_k = R_c (−1 + 2k/(n−1)), k = 0…n−1.
    pub fn passing_offsets(&self, n: usize) -> Vec<f64> {
        let n = n.max(2);
        (0..n)
            .map(|k| self.core_radius_m * (-1.0 + 2.0 * k as f64 / (n - 1) as f64))
            .collect()
    }
}

/// ψ, degrees in (−180, 180], for a train heading `train_heading_deg` and a
/// vortex moving toward `vortex_heading_deg` (both clockwise from north).
///
/// `physics.md` §2: the vortex velocity in the car frame (x̂ ahead, ŷ left)
/// is m̂ = (−cos ψ, sin ψ). With the train's heading unit vector f and left
/// vector l in east–north, m̂·x̂ = cos(h − β) and m̂·ŷ = sin(β − h), hence
/// ψ = atan2(sin(β − h), −cos(h − β)).
pub fn approach_angle_deg(train_heading_deg: f64, vortex_heading_deg: f64) -> f64 {
    let d = (train_heading_deg - vortex_heading_deg).to_radians();
    let psi = d.sin().atan2(-d.cos()).to_degrees();
    if psi <= -180.0 { psi + 360.0 } else { psi }
}

/// The heading (degrees clockwise from north, in the km direction of the
/// polyline) of the section's segment nearest the vortex centre over the
/// passage τ ∈ [τ_in, τ_out], sampled every second.
pub fn section_heading_deg(
    polyline: &[Enu],
    path: &PredictedPath,
    tau_in: f64,
    tau_out: f64,
) -> f64 {
    let steps = ((tau_out - tau_in).max(0.0).ceil() as usize).max(1);
    let mut best = (f64::INFINITY, 0usize);
    for k in 0..=steps {
        let c = path.at(tau_in + (tau_out - tau_in) * k as f64 / steps as f64);
        for (i, w) in polyline.windows(2).enumerate() {
            let d = point_segment_distance(c, w[0], w[1]);
            if d < best.0 {
                best = (d, i);
            }
        }
    }
    if polyline.len() < 2 {
        return 0.0;
    }
    bearing(polyline[best.1], polyline[best.1 + 1]).to_degrees()
}

/// The vortex's heading over the passage, degrees clockwise from north, from
/// the path's displacement between τ_in and τ_out (`fallback_deg` when the
/// path does not move there).
pub fn path_heading_deg(path: &PredictedPath, tau_in: f64, tau_out: f64, fallback_deg: f64) -> f64 {
    let (a, b) = (path.at(tau_in), path.at(tau_out.max(tau_in + 1.0)));
    if a.dist(b) < 1e-6 {
        fallback_deg
    } else {
        bearing(a, b).to_degrees()
    }
}

/// The direction a train runs on the section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// In the direction of increasing km.
    KmUp,
    KmDown,
}

/// What one simulated case gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum CaseOutcome {
    Simulated {
        /// Filtered worst-wheel D_max (`physics.md` §6); 1 means wheel lift.
        d_max: f64,
        /// D_S of a steady wind of V_max at the same speed.
        d_s: f64,
        /// D_max / D_S; None when D_S ≤ 0.
        daf: Option<f64>,
        lift_off: bool,
    },
    /// The model failed numerically: counted as unsafe.
    Failed { reason: String },
    /// The case could not be posed (data missing, pass too long) or the
    /// budget ran out: it neither confirms nor escalates by itself.
    NotSimulated { reason: String },
}

impl CaseOutcome {
    /// Some(true) safe, Some(false) unsafe, None not known.
    fn safe(&self, d_ops: f64) -> Option<bool> {
        match self {
            CaseOutcome::Simulated { d_max, .. } => Some(d_max.is_finite() && *d_max < d_ops),
            CaseOutcome::Failed { .. } => Some(false),
            CaseOutcome::NotSimulated { .. } => None,
        }
    }
}

/// One simulated encounter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DynamicCase {
    pub rolling_stock_id: String,
    pub direction: Direction,
    pub psi_deg: f64,
    pub y_m: f64,
    pub train_speed_kmh: f64,
    #[serde(flatten)]
    pub outcome: CaseOutcome,
}

/// What the check needs of one section.
#[derive(Debug, Clone)]
pub struct SectionInput<'a> {
    pub section_id: String,
    pub structure: Structure,
    pub line_speed_kmh: f64,
    /// Heading of the km direction where the vortex passes, degrees.
    pub heading_deg: f64,
    /// Heading of the vortex there, degrees.
    pub vortex_heading_deg: f64,
    pub quasi_static: Recommendation,
    pub rolling_stock: Vec<&'a RollingStock>,
}

/// The dynamic result of one section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SectionCheck {
    pub section_id: String,
    pub quasi_static: Recommendation,
    /// The more restrictive of the quasi-static and the dynamic answer.
    pub recommendation: Recommendation,
    /// `recommendation` is more restrictive than `quasi_static`.
    pub escalated: bool,
    /// Every case needed for the answer was simulated.
    pub complete: bool,
    /// The largest D_max and DAF at the recommended speed (simulated cases).
    pub d_max: Option<f64>,
    pub daf: Option<f64>,
    pub vortex: DynamicVortex,
    pub cases: Vec<DynamicCase>,
    pub reasons: Vec<String>,
}

/// The simulated vortex of an assessed track; None when the track has no
/// design wind speed (its sections are all STOP).
pub fn vortex_of(track: &VortexTrack, assessment: &TrackAssessment) -> Option<DynamicVortex> {
    let v_d = assessment.design_wind_speed_ms?;
    Some(DynamicVortex::new(
        assessment.corridor.model,
        assessment.corridor.core_radius_m,
        v_d,
        track.motion.speed_ms,
    ))
}

/// The sections of `assessment` that need the check (CONTINUE or RESTRICT
/// outside tunnels), soonest window first, each with its master data.
pub fn sections_to_check<'a, 'n>(
    network: &'n Network,
    assessment: &'a TrackAssessment,
) -> Vec<(&'a SectionAssessment, &'n Section)> {
    let mut order: Vec<_> = assessment.sections.iter().collect();
    order.sort_by_key(|s| s.window.start);
    order
        .into_iter()
        .filter(|s| s.evaluation.recommendation != Recommendation::Stop)
        .filter_map(|s| {
            let line = network.lines.iter().find(|l| l.version.id == s.line.id)?;
            let section = line.line.features.iter().find(|f| f.id == s.section_id)?;
            (section.properties.structure.kind != Structure::Tunnel).then_some((s, section))
        })
        .collect()
}

/// The check's inputs for every section of [`sections_to_check`], in its order.
pub fn section_inputs<'n>(
    track: &VortexTrack,
    network: &'n Network,
    assessment: &TrackAssessment,
) -> Vec<SectionInput<'n>> {
    let frame = LocalFrame::new(track.centre.into());
    let path = predicted_path(track, &frame);
    sections_to_check(network, assessment)
        .into_iter()
        .map(|(s, section)| {
            let polyline = frame.project_lon_lat(&section.geometry.coordinates);
            let (tau_in, tau_out) = (s.window.tau_in_s, s.window.tau_out_s);
            let rolling_stock = section
                .properties
                .rolling_stock
                .iter()
                .filter_map(|id| network.rolling_stock.get(id).map(|(_, v)| v))
                .collect();
            SectionInput {
                section_id: s.section_id.clone(),
                structure: section.properties.structure.kind,
                line_speed_kmh: s.line_speed_kmh,
                heading_deg: section_heading_deg(&polyline, &path, tau_in, tau_out),
                vortex_heading_deg: path_heading_deg(
                    &path,
                    tau_in,
                    tau_out,
                    track.motion.heading_deg,
                ),
                quasi_static: s.evaluation.recommendation,
                rolling_stock,
            }
        })
        .collect()
}

/// Runs cases, remembering equal ones (same type, structure, ψ, y and
/// speed) across the sections of one track.
pub struct Simulator {
    vortex: DynamicVortex,
    config: DecisionConfig,
    memo: HashMap<(String, Structure, i64, u64, u64), CaseOutcome>,
    /// Simulations run (memo hits excluded).
    pub simulations: usize,
}

impl Simulator {
    pub fn new(vortex: DynamicVortex, config: &DecisionConfig) -> Self {
        Self {
            vortex,
            config: config.clone(),
            memo: HashMap::new(),
            simulations: 0,
        }
    }

    fn settings(&self) -> EncounterSettings {
        EncounterSettings {
            step_s: self.config.dynamic_step_s,
            span: self.config.dynamic_span,
            ..EncounterSettings::default()
        }
    }

    fn run(
        &mut self,
        stock: &RollingStock,
        structure: Structure,
        psi_deg: f64,
        y_m: f64,
        speed_kmh: f64,
    ) -> CaseOutcome {
        let key = (
            stock.id.clone(),
            structure,
            psi_deg as i64,
            y_m.to_bits(),
            speed_kmh.to_bits(),
        );
        if let Some(hit) = self.memo.get(&key) {
            return hit.clone();
        }
        let encounter = Encounter {
            model: self.vortex.model,
            core_radius_m: self.vortex.core_radius_m,
            v_max_ms: self.vortex.v_max_ms,
            c_t: Some(self.vortex.c_t),
            v_m_ms: None,
            train_speed_kmh: speed_kmh,
            psi_deg,
            y_m,
            rotation: self.vortex.rotation,
            air_density_kg_m3: crate::physics::encounter::DEFAULT_AIR_DENSITY,
        };
        self.simulations += 1;
        let outcome = match simulate_encounter(stock, &encounter, structure, None, &self.settings())
        {
            Ok(r) => CaseOutcome::Simulated {
                d_max: r.d_max.filtered.wheel,
                d_s: r.d_s.d.wheel,
                daf: r.daf.map(|d| d.wheel),
                lift_off: r.lift_off.occurred,
            },
            Err(EncounterError::Numerical(e)) => CaseOutcome::Failed {
                reason: format!("the vehicle model failed numerically: {e}"),
            },
            Err(e) => CaseOutcome::NotSimulated {
                reason: e.to_string(),
            },
        };
        self.memo.insert(key, outcome.clone());
        outcome
    }
}

/// The cases of one speed level and whether it passed: Some(true) every case
/// safe, Some(false) one unsafe (the level stops there when `stop_early`),
/// None some case unknown and none unsafe.
struct Level {
    cases: Vec<DynamicCase>,
    safe: Option<bool>,
}

fn run_level(
    input: &SectionInput<'_>,
    speed_kmh: f64,
    sim: &mut Simulator,
    keep_going: &mut dyn FnMut() -> bool,
    stop_early: bool,
) -> Level {
    let offsets = sim.vortex.passing_offsets(sim.config.dynamic_offsets);
    let mut cases = Vec::new();
    let mut safe = Some(true);
    for stock in &input.rolling_stock {
        let speed = speed_kmh.min(stock.max_speed_kmh);
        for (direction, heading) in [
            (Direction::KmUp, input.heading_deg),
            (Direction::KmDown, input.heading_deg + 180.0),
        ] {
            let psi = approach_angle_deg(heading, input.vortex_heading_deg).round();
            for &y in &offsets {
                let outcome = if keep_going() {
                    sim.run(stock, input.structure, psi, y, speed)
                } else {
                    CaseOutcome::NotSimulated {
                        reason: "the dynamic check's time budget ran out".into(),
                    }
                };
                match outcome.safe(sim.config.d_ops) {
                    Some(false) => safe = Some(false),
                    None if safe == Some(true) => safe = None,
                    _ => {}
                }
                cases.push(DynamicCase {
                    rolling_stock_id: stock.id.clone(),
                    direction,
                    psi_deg: psi,
                    y_m: y,
                    train_speed_kmh: speed,
                    outcome,
                });
                if stop_early && safe == Some(false) {
                    return Level { cases, safe };
                }
            }
        }
    }
    Level { cases, safe }
}

/// The worst D_max and DAF of simulated cases.
fn worst(cases: &[DynamicCase]) -> (Option<f64>, Option<f64>) {
    let mut d_max: Option<f64> = None;
    let mut daf: Option<f64> = None;
    for c in cases {
        if let CaseOutcome::Simulated {
            d_max: d, daf: a, ..
        } = &c.outcome
        {
            d_max = Some(d_max.map_or(*d, |m| m.max(*d)));
            if let Some(a) = a {
                daf = Some(daf.map_or(*a, |m| m.max(*a)));
            }
        }
    }
    (d_max, daf)
}

/// The dynamic check of one section. STOP sections are returned unchanged.
pub fn check_section(
    input: &SectionInput<'_>,
    sim: &mut Simulator,
    keep_going: &mut dyn FnMut() -> bool,
) -> SectionCheck {
    let mut check = SectionCheck {
        section_id: input.section_id.clone(),
        quasi_static: input.quasi_static,
        recommendation: input.quasi_static,
        escalated: false,
        complete: true,
        d_max: None,
        daf: None,
        vortex: sim.vortex,
        cases: Vec::new(),
        reasons: Vec::new(),
    };
    let top = match input.quasi_static {
        Recommendation::Stop => {
            check.reasons.push("already STOP: nothing to check".into());
            return check;
        }
        Recommendation::Restrict { speed_kmh } => speed_kmh,
        Recommendation::Continue => input.line_speed_kmh,
    };
    let d_ops = sim.config.d_ops;
    let level = run_level(input, top, sim, keep_going, false);
    (check.d_max, check.daf) = worst(&level.cases);
    check.cases = level.cases;
    match level.safe {
        Some(true) => {
            check
                .reasons
                .push(format!("D_max < {d_ops} in every case at {top} km/h"));
            return check;
        }
        None => {
            check.complete = false;
            check.reasons.push(format!(
                "not every case at {top} km/h could be simulated and none reached D_max ≥ {d_ops}: the quasi-static decision stands"
            ));
            return check;
        }
        Some(false) => check.reasons.push(format!("D_max ≥ {d_ops} at {top} km/h")),
    }
    let dynamic = escalate(input, top, sim, keep_going, &mut check);
    check.recommendation = input.quasi_static.most_restrictive(dynamic);
    check.escalated = check.recommendation != input.quasi_static;
    check
}

/// The highest speed below `top` whose every step from `restrict_min` up
/// passes, as RESTRICT, or STOP. A step that cannot be simulated ends the
/// search at the last step that passed.
fn escalate(
    input: &SectionInput<'_>,
    top: f64,
    sim: &mut Simulator,
    keep_going: &mut dyn FnMut() -> bool,
    check: &mut SectionCheck,
) -> Recommendation {
    let step = sim.config.speed_step_kmh;
    let d_ops = sim.config.d_ops;
    let mut v = (sim.config.restrict_min_kmh / step).ceil() * step;
    let mut highest_safe = None;
    while v < top {
        let level = run_level(input, v, sim, keep_going, true);
        check.cases.extend(level.cases);
        match level.safe {
            Some(true) => highest_safe = Some(v),
            Some(false) => {
                check.reasons.push(format!("D_max ≥ {d_ops} at {v} km/h"));
                break;
            }
            None => {
                check.complete = false;
                check.reasons.push(format!(
                    "the cases at {v} km/h could not all be simulated: no higher speed is permitted"
                ));
                break;
            }
        }
        v += step;
    }
    match highest_safe {
        Some(speed_kmh) => {
            check.reasons.push(format!(
                "D_max < {d_ops} at every step from {} to {speed_kmh} km/h",
                sim.config.restrict_min_kmh
            ));
            Recommendation::Restrict { speed_kmh }
        }
        None => {
            check.reasons.push(format!(
                "no speed from the restriction minimum {} km/h keeps D_max < {d_ops}",
                sim.config.restrict_min_kmh
            ));
            Recommendation::Stop
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn approach_angle_follows_physics_md() {
        // Vortex moving opposite the train: it comes head-on, ψ = 0.
        assert!(approach_angle_deg(0.0, 180.0).abs() < 1e-12);
        // Train north, vortex moving west: it crosses from the right to the left, ψ = +90°.
        assert!((approach_angle_deg(0.0, 270.0) - 90.0).abs() < 1e-12);
        // Moving east: from the left, −90°.
        assert!((approach_angle_deg(0.0, 90.0) + 90.0).abs() < 1e-12);
        // Same direction as the train: from behind, 180°.
        assert!((approach_angle_deg(30.0, 30.0) - 180.0).abs() < 1e-12);
        // The other direction of travel sees the vortex from the opposite side.
        for (b, h) in [(10.0, 250.0), (123.0, 4.0), (300.0, 310.0)] {
            let a = approach_angle_deg(b, h);
            let r = approach_angle_deg(b + 180.0, h);
            let diff = (a - r).rem_euclid(360.0);
            assert!((diff - 180.0).abs() < 1e-9, "{a} {r}");
        }
    }

    #[test]
    fn offsets_span_the_core_evenly() {
        let v = DynamicVortex::new(VortexModel::BurgersRott, 30.0, 33.0, 13.2);
        assert_eq!(v.passing_offsets(5), vec![-30.0, -15.0, 0.0, 15.0, 30.0]);
        assert!((v.c_t - 0.4).abs() < 1e-12);
        assert_eq!(
            DynamicVortex::new(VortexModel::Rankine, 30.0, 20.0, 25.0).c_t,
            1.0
        );
    }

    #[test]
    fn heading_is_that_of_the_segment_the_vortex_passes() {
        // An L-shaped section: east 1 km, then north 1 km. A vortex moving
        // north along x = 1200 m, inside the disc from y = 300 to 800 m,
        // passes closest to the northbound leg.
        let line = [
            Enu::new(0.0, 0.0),
            Enu::new(1000.0, 0.0),
            Enu::new(1000.0, 1000.0),
        ];
        let path = PredictedPath::straight(Enu::new(1200.0, -2000.0), 20.0, 0.0);
        let h = section_heading_deg(&line, &path, 115.0, 140.0);
        assert!(h.abs() < 1e-9, "{h}");
        let path = PredictedPath::straight(Enu::new(500.0, -2000.0), 20.0, 0.0);
        let h = section_heading_deg(&line, &path, 50.0, 120.0);
        assert!((h - 90.0).abs() < 1e-9, "{h}");
        assert!((path_heading_deg(&path, 0.0, 10.0, 77.0)).abs() < 1e-9);
    }

    #[test]
    fn unknown_cases_never_confirm_and_failures_are_unsafe() {
        let failed = CaseOutcome::Failed { reason: "x".into() };
        let unknown = CaseOutcome::NotSimulated { reason: "x".into() };
        assert_eq!(failed.safe(0.8), Some(false));
        assert_eq!(unknown.safe(0.8), None);
        let at = |d_max| CaseOutcome::Simulated {
            d_max,
            d_s: 0.5,
            daf: None,
            lift_off: false,
        };
        assert_eq!(at(0.79).safe(0.8), Some(true));
        assert_eq!(at(0.8).safe(0.8), Some(false));
        assert_eq!(at(f64::NAN).safe(0.8), Some(false));
    }
}
