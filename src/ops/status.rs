//! A section's status at a time (`operations.md` §4): the most restrictive
//! of the decisions that are active then, across all vortices.
//!
//! A decision is active at t when its window covers t, no newer scan of its
//! vortex was observed by t (supersession), and no release of it was made by
//! t. The caller gathers those facts from the store; this module decides.

use crate::ids::{LineId, RadarId, RollingStockId, SectionId, VortexId};
use crate::ops::evaluate::{Recommendation, RecommendationName};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use time::OffsetDateTime;
use utoipa::ToSchema;
use uuid::Uuid;

/// What a decision is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DecisionKind {
    /// The quasi-static recommendation for a section from a vortex track,
    /// or the lost-vortex watch's (`operations.md` §4; its record's body
    /// says `lost_vortex`).
    Recommendation,
    /// A more restrictive amendment from the dynamic check.
    Escalation,
    /// A dispatcher's manual release of a decision.
    Release,
}

impl DecisionKind {
    pub const ALL: [DecisionKind; 3] = [
        DecisionKind::Recommendation,
        DecisionKind::Escalation,
        DecisionKind::Release,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            DecisionKind::Recommendation => "recommendation",
            DecisionKind::Escalation => "escalation",
            DecisionKind::Release => "release",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        DecisionKind::ALL.into_iter().find(|k| k.as_str() == s)
    }
}

/// One decision covering the queried time, with what the store knows of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CoveringDecision {
    pub decision_id: Uuid,
    /// `recommendation` (quasi-static, or a lost vortex's) or `escalation`
    /// (from the dynamic check).
    pub kind: DecisionKind,
    /// For an escalation, the decision it amends.
    pub amends: Option<Uuid>,
    #[serde(flatten)]
    pub recommendation: Recommendation,
    #[schema(value_type = String)]
    pub radar_id: RadarId,
    #[schema(value_type = String)]
    pub vortex_id: VortexId,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub observed_at: OffsetDateTime,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub window_start: OffsetDateTime,
    /// Null for a lost vortex's decision: it lasts until a newer scan of
    /// the vortex supersedes it or a dispatcher releases it.
    #[serde(with = "time::serde::rfc3339::option")]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub window_end: Option<OffsetDateTime>,
    #[schema(value_type = Option<String>)]
    pub governing_rolling_stock: Option<RollingStockId>,
    pub reasons: Vec<String>,
    /// A newer scan of the vortex was observed by the queried time.
    pub superseded: bool,
    /// The decision was released by then (the release's id).
    pub released_by: Option<Uuid>,
}

impl CoveringDecision {
    pub fn is_active(&self) -> bool {
        !self.superseded && self.released_by.is_none()
    }
}

/// A vortex with active decisions whose newest scan is old.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct StaleTrack {
    #[schema(value_type = String)]
    pub radar_id: RadarId,
    #[schema(value_type = String)]
    pub vortex_id: VortexId,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub newest_scan_at: OffsetDateTime,
    pub age_s: f64,
}

/// The status of one section at one time.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SectionStatus {
    #[schema(value_type = String)]
    pub section_id: SectionId,
    #[schema(value_type = String)]
    pub line_id: LineId,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub at: OffsetDateTime,
    /// The knowledge time asked for: only what was stored by then counts;
    /// null: everything stored.
    #[serde(with = "time::serde::rfc3339::option")]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub as_of: Option<OffsetDateTime>,
    /// STOP, RESTRICT or CONTINUE from the governing decision; null when no
    /// decision is active (tornado-guard restricts nothing there).
    pub recommendation: Option<RecommendationName>,
    pub speed_kmh: Option<f64>,
    /// The most restrictive active decision.
    pub governing: Option<CoveringDecision>,
    /// Every decision whose window covers the time, active or not.
    pub covering: Vec<CoveringDecision>,
    /// Vortices of active decisions whose newest scan is older than
    /// `stale_after_s`: their decisions stand, but the track is not fresh.
    pub stale_tracks: Vec<StaleTrack>,
    /// The dynamic check of the governing decision's track, as it stands
    /// for this section; null when there is none, and under `as_of` (a
    /// check's row keeps no history, so its state then is not known).
    pub dynamic_check: Option<GoverningCheck>,
}

/// The dynamic check (`operations.md` §3) of a section's governing
/// decision, for that section.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct GoverningCheck {
    /// The check (`GET /v1/dynamic-checks/{id}`).
    pub check_id: Uuid,
    pub state: CheckState,
    /// Why it failed or is incomplete; null when running, complete or not
    /// needed.
    pub reason: Option<String>,
}

/// Where the dynamic check stands for one section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CheckState {
    /// Queued or running, this section not yet done: the quasi-static
    /// decision stands, not yet confirmed.
    Running,
    /// Ended before this section was done (e.g. its instance was killed and
    /// another marked it failed, or it was refused): the quasi-static
    /// decision stands unconfirmed.
    Failed,
    /// Done without every case of this section simulated, or ended before
    /// reaching it: the decision stands, not confirmed in full.
    Incomplete,
    /// Every case of this section was simulated.
    Complete,
    /// The check does not examine this section (STOP already, or a tunnel).
    NotNeeded,
}

/// The most restrictive active decision (the earliest of equals, in chain order).
pub fn governing(covering: &[CoveringDecision]) -> Option<&CoveringDecision> {
    covering
        .iter()
        .filter(|d| d.is_active())
        .fold(None, |best, d| match best {
            Some(b) if d.recommendation.severity_cmp(&b.recommendation) != Ordering::Greater => {
                Some(b)
            }
            _ => Some(d),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn d(rec: Recommendation, superseded: bool, released: bool) -> CoveringDecision {
        let t = OffsetDateTime::UNIX_EPOCH;
        CoveringDecision {
            decision_id: Uuid::new_v4(),
            kind: DecisionKind::Recommendation,
            amends: None,
            recommendation: rec,
            radar_id: "R".into(),
            vortex_id: "V".into(),
            observed_at: t,
            window_start: t,
            window_end: Some(t),
            governing_rolling_stock: None,
            reasons: vec![],
            superseded,
            released_by: released.then(Uuid::new_v4),
        }
    }

    #[test]
    fn the_most_restrictive_active_decision_governs() {
        use Recommendation::*;
        let c = vec![
            d(Restrict { speed_kmh: 60.0 }, false, false),
            d(Stop, true, false),
            d(Restrict { speed_kmh: 40.0 }, false, false),
            d(Stop, false, true),
            d(Continue, false, false),
        ];
        assert_eq!(
            governing(&c).unwrap().recommendation,
            Restrict { speed_kmh: 40.0 }
        );
        assert!(
            governing(&c[1..2]).is_none(),
            "superseded decisions do not count"
        );
        assert!(governing(&[]).is_none());
    }
}
