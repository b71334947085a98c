//! The radar rule applied to a simulated tornado: a radar that sees it with
//! probability p, places it with a Gaussian position error σ (each axis) at
//! a lead time before it first reaches the line, and the service's own
//! decision rule ([`crate::ops::assess::assess_memoised`]) turning that one
//! vortex track into STOP / RESTRICT / CONTINUE and a window per section.
//!
//! - The track carries the true motion, core radius and profile, and V_max
//!   rounded up to the next 1 m/s (the radar's resolution; it lets sections
//!   share RTRI results across tornadoes of one reported V_max). The
//!   service's V_d = V_max·(1 + vmax_uncertainty) is then above the true
//!   peak wind.
//! - Detection time t_det = max(0, t_first − lead), t_first the earliest
//!   danger on the line (else the closest approach of the path to the line).
//! - A train on a section in danger during [t₀, t₁] is **protected** when
//!   the section's recommendation is STOP or RESTRICT, was issued at least
//!   `reaction_s` before t₀, and its window [t_det + τ_in − lead_margin,
//!   t_det + τ_out + hold] covers [t₀, t₁]. Protected by a STOP: no train
//!   runs there. Protected by a RESTRICT to v_r: trains run at v_r, with
//!   the danger of U_cr(v_r). Unprotected: as without the rule. The rule
//!   therefore never adds a train to a danger it did not have, and a
//!   RESTRICT is only protective where U_cr(v_r) keeps the danger smaller.
//! - Cost of each STOP/RESTRICT, per year: [`Traffic::stop_train_minutes`],
//!   [`Traffic::restrict_train_minutes`] over the part of the window after
//!   t_det. A **false alarm** is a STOP or RESTRICT of a section the tornado
//!   brings no danger at line speed.

use crate::ops::assess::{IndexedNetwork, assess_memoised};
use crate::ops::config::DecisionConfig;
use crate::ops::evaluate::{EvaluationMemo, Recommendation};
use crate::ops::geo::Enu;
use crate::ops::track::{Motion, Position, TrackStatus, VortexTrack};
use crate::risk::crossing::PlacedTornado;
use crate::risk::exposure::Traffic;
use crate::risk::line_model::LineModel;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::sync::Mutex;
use time::OffsetDateTime;

/// The radar that feeds the rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RadarModel {
    /// p, probability a tornado is detected (e.g. 0.83, a hit rate).
    #[schema(minimum = 0, maximum = 1, default = 0.83)]
    pub detection_probability: f64,
    /// σ of the detected centre, m, each axis.
    #[schema(minimum = 0, maximum = 20000, default = 500)]
    pub position_error_m: f64,
    /// Lead time before the tornado first reaches the line, s.
    #[schema(minimum = 0, maximum = 3600, default = 600)]
    pub lead_time_s: f64,
    /// A decision protects trains only this long after it is issued, s.
    #[schema(minimum = 0, maximum = 1800, default = 120)]
    pub reaction_s: f64,
}

impl Default for RadarModel {
    fn default() -> Self {
        RadarModel {
            detection_probability: 0.83,
            position_error_m: 500.0,
            lead_time_s: 600.0,
            reaction_s: 120.0,
        }
    }
}

/// What the rule decided for one section and when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionDecision {
    pub recommendation: Recommendation,
    /// The decision window, s after touchdown, starting no earlier than t_det.
    pub start_s: f64,
    pub end_s: f64,
    pub issued_s: f64,
}

impl SectionDecision {
    /// Whether it protects trains from a danger during [t0, t1] (see module doc).
    pub fn protects(&self, t0: f64, t1: f64, reaction_s: f64) -> bool {
        self.recommendation != Recommendation::Continue
            && self.issued_s <= t0 - reaction_s
            && self.start_s <= t0
            && self.end_s >= t1
    }

    /// Train-minutes of STOP and of RESTRICT this decision costs.
    pub fn cost(&self, traffic: &Traffic, length_m: f64, line_kmh: f64) -> (f64, f64) {
        let w = (self.end_s - self.start_s).max(0.0);
        match self.recommendation {
            Recommendation::Stop => (traffic.stop_train_minutes(w), 0.0),
            Recommendation::Restrict { speed_kmh } => (
                0.0,
                traffic.restrict_train_minutes(w, length_m, speed_kmh, line_kmh),
            ),
            Recommendation::Continue => (0.0, 0.0),
        }
    }
}

/// The service's decision rule with its network, and RTRI results shared by
/// tornadoes of the same reported V_max (results are the same with or
/// without them, bit for bit: `assess_memoised`).
pub struct Rule<'a> {
    pub radar: RadarModel,
    pub config: &'a DecisionConfig,
    pub network: &'a IndexedNetwork,
    memos: Mutex<HashMap<u64, EvaluationMemo>>,
}

impl<'a> Rule<'a> {
    pub fn new(radar: RadarModel, config: &'a DecisionConfig, network: &'a IndexedNetwork) -> Self {
        Rule {
            radar,
            config,
            network,
            memos: Mutex::new(HashMap::new()),
        }
    }

    /// Whether a track detected at `at` (the centre, plane) can reach the
    /// line: its predicted path over the horizon, widened by the largest
    /// corridor radius, meets the line's box.
    pub fn may_reach(&self, line: &LineModel, tornado: &PlacedTornado, at: Enu) -> bool {
        let c = self.config;
        let ahead = PlacedTornado {
            start: at,
            vortex: crate::risk::params::VortexParams {
                length_m: tornado.vortex.v_m_ms * c.horizon_s,
                ..tornado.vortex
            },
        };
        let wind = tornado.vortex.reach(c.wind_of_concern_ms).max(1.0);
        let margin = c.position_uncertainty_m + c.uncertainty_growth_ms * c.horizon_s + 2.0 * wind;
        let b = ahead.bbox();
        let l = line.bbox;
        l[0] - margin <= b[2]
            && b[0] <= l[2] + margin
            && l[1] - margin <= b[3]
            && b[1] <= l[3] + margin
    }

    /// The decisions of the service for the track of `tornado` seen at
    /// `t_det` at `seen` (plane), keyed by section id.
    pub fn decide(
        &self,
        line: &LineModel,
        tornado: &PlacedTornado,
        t_det: f64,
        seen: Enu,
    ) -> HashMap<String, SectionDecision> {
        let v = tornado.vortex;
        let reported = v.v_max_ms.ceil();
        let p = line.position(seen);
        let observed_at = OffsetDateTime::UNIX_EPOCH + time::Duration::seconds_f64(t_det.floor());
        let track = VortexTrack {
            radar_id: crate::ids::RadarId("risk-radar".into()),
            vortex_id: crate::ids::VortexId("simulated".into()),
            observed_at,
            centre: Position {
                lat_deg: p.lat_deg,
                lon_deg: p.lon_deg,
            },
            motion: Motion {
                speed_ms: v.v_m_ms,
                heading_deg: v.heading_deg,
            },
            v_max_ms: Some(reported),
            v_max_upper_ms: None,
            core_radius_m: Some(v.core_radius_m),
            model: Some(v.model),
            path: Vec::new(),
            status: TrackStatus::Active,
            dynamic_check: None,
            motion_unknown_up_to_ms: None,
        };
        let key = reported.to_bits();
        let memo = self.memos.lock().map(|mut m| m.remove(&key)).ok().flatten();
        let (assessment, memo) =
            assess_memoised(&track, self.network, self.config, memo.unwrap_or_default());
        if let Ok(mut m) = self.memos.lock() {
            m.insert(key, memo);
        }
        let t_obs = t_det.floor();
        assessment
            .sections
            .into_iter()
            .map(|s| {
                let start = (t_obs + s.window.tau_in_s - self.config.lead_margin_s).max(t_obs);
                let end = t_obs + s.window.tau_out_s + self.config.hold_s;
                let d = SectionDecision {
                    recommendation: s.evaluation.recommendation,
                    start_s: start,
                    end_s: end,
                    issued_s: t_obs,
                };
                (s.section_id, d)
            })
            .collect()
    }
}
