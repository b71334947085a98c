//! What the event log keeps (issue 16, `docs/events.md`): an append-only
//! list of what changed, each event with a strictly increasing id that is
//! also commit order (ids are assigned under the lock that serialises
//! chain appends), a type, the time it takes effect, the time it was
//! recorded and a payload naming the ids an integrator fetches details by.

use crate::ids::{LineId, RadarId, SectionId, VortexId};
use serde::{Deserialize, Serialize};
use time::OffsetDateTime;
use utoipa::ToSchema;
use uuid::Uuid;

/// The kinds of event, by their wire names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
pub enum EventType {
    /// A recommendation (quasi-static, or the lost-vortex watch's) stored.
    #[serde(rename = "decision.created")]
    DecisionCreated,
    /// The dynamic check stored a more restrictive amendment.
    #[serde(rename = "decision.escalated")]
    DecisionEscalated,
    /// A dispatcher released a decision.
    #[serde(rename = "decision.released")]
    DecisionReleased,
    /// A section's status (recommendation, speed, governing decision) changed.
    #[serde(rename = "section.status_changed")]
    SectionStatusChanged,
    /// A vortex with decisions in force has had no scan for `stale_after_s`.
    #[serde(rename = "vortex.stale")]
    VortexStale,
    /// A dynamic check stored progress.
    #[serde(rename = "dynamic_check.progress")]
    DynamicCheckProgress,
    /// A dynamic check ended (done, refused or failed).
    #[serde(rename = "dynamic_check.finished")]
    DynamicCheckFinished,
    /// A vortex track was received and its decisions stored.
    #[serde(rename = "track.received")]
    TrackReceived,
    /// A webhook subscription's deliveries have failed for the configured
    /// age (`--webhook-failing-after-s`): it is marked failing. On the log
    /// only, never delivered to a webhook.
    #[serde(rename = "subscription.failing")]
    SubscriptionFailing,
    /// A failing subscription's deliveries go on again. On the log only,
    /// never delivered to a webhook.
    #[serde(rename = "subscription.recovered")]
    SubscriptionRecovered,
}

impl EventType {
    pub const ALL: [EventType; 10] = [
        EventType::DecisionCreated,
        EventType::DecisionEscalated,
        EventType::DecisionReleased,
        EventType::SectionStatusChanged,
        EventType::VortexStale,
        EventType::DynamicCheckProgress,
        EventType::DynamicCheckFinished,
        EventType::TrackReceived,
        EventType::SubscriptionFailing,
        EventType::SubscriptionRecovered,
    ];

    /// The wire and stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            EventType::DecisionCreated => "decision.created",
            EventType::DecisionEscalated => "decision.escalated",
            EventType::DecisionReleased => "decision.released",
            EventType::SectionStatusChanged => "section.status_changed",
            EventType::VortexStale => "vortex.stale",
            EventType::DynamicCheckProgress => "dynamic_check.progress",
            EventType::DynamicCheckFinished => "dynamic_check.finished",
            EventType::TrackReceived => "track.received",
            EventType::SubscriptionFailing => "subscription.failing",
            EventType::SubscriptionRecovered => "subscription.recovered",
        }
    }

    /// Whether webhooks deliver events of this type. The subscriptions'
    /// own health events are on the log only (stream and pages): a
    /// receiver's failure is not reported to receivers, so no failing
    /// subscription feeds events about itself to itself or to another.
    pub fn delivered_by_webhooks(self) -> bool {
        !matches!(
            self,
            EventType::SubscriptionFailing | EventType::SubscriptionRecovered
        )
    }

    /// The type a stored or requested name names.
    pub fn parse(name: &str) -> Option<EventType> {
        EventType::ALL.into_iter().find(|t| t.as_str() == name)
    }
}

/// An event to append; the store assigns its id.
#[derive(Debug, Clone, PartialEq)]
pub struct NewEvent {
    pub event_type: EventType,
    pub effective_at: OffsetDateTime,
    pub recorded_at: OffsetDateTime,
    /// For the `line` filter.
    pub line_id: Option<LineId>,
    /// For the `section` filter.
    pub section_id: Option<SectionId>,
    /// An event with a key stored already is not appended again (so that
    /// instances racing to report the same fact append it once).
    pub dedupe_key: Option<String>,
    /// JSON of the payload.
    pub payload: String,
}

/// A stored event.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredEvent {
    pub id: i64,
    pub event: NewEvent,
}

/// Which events a reader wants; every given field must match.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EventFilter {
    pub line_id: Option<LineId>,
    pub section_id: Option<SectionId>,
    /// Empty: every type.
    pub types: Vec<EventType>,
}

impl EventFilter {
    /// Whether `e` passes the filter.
    pub fn admits(&self, e: &NewEvent) -> bool {
        (self.types.is_empty() || self.types.contains(&e.event_type))
            && self
                .line_id
                .as_ref()
                .is_none_or(|l| e.line_id.as_ref() == Some(l))
            && self
                .section_id
                .as_ref()
                .is_none_or(|s| e.section_id.as_ref() == Some(s))
    }

    /// The filter a webhook delivers by: this one, without the types
    /// webhooks never deliver ([`EventType::delivered_by_webhooks`]); an
    /// empty list (every type) becomes every delivered type. None when no
    /// type is left (nothing to deliver).
    pub fn for_webhooks(&self) -> Option<EventFilter> {
        let types: Vec<EventType> = if self.types.is_empty() {
            EventType::ALL.to_vec()
        } else {
            self.types.clone()
        };
        let types: Vec<EventType> = types
            .into_iter()
            .filter(|t| t.delivered_by_webhooks())
            .collect();
        (!types.is_empty()).then(|| EventFilter {
            types,
            ..self.clone()
        })
    }
}

/// A section's status as last reported by a `section.status_changed`
/// event (the scheduler compares the computed status with it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReportedStatus {
    /// STOP, RESTRICT or CONTINUE; null: no decision in force.
    pub recommendation: Option<crate::ops::evaluate::RecommendationName>,
    pub speed_kmh: Option<f64>,
    /// The governing decision; null when none is in force.
    pub governing_decision_id: Option<Uuid>,
}

/// A status change to report, if the stored report allows it.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusReport {
    pub section_id: SectionId,
    pub line_id: LineId,
    pub status: ReportedStatus,
    /// The chain's last seq read before the status was computed: a report
    /// computed from less of the chain than the stored one is refused.
    pub chain_seq: i64,
    /// The time the status was computed for: an earlier one is refused.
    pub computed_at: OffsetDateTime,
    /// When the governing decision came into force: the later of its
    /// window start and its storing. When that lies after the stored
    /// report's time, the change took effect then (a window opening
    /// between two passes); otherwise at the end of the window of the
    /// decision governing before, if that lies there, else at
    /// `computed_at` (a release, a newer scan: within one pass).
    pub governing_from: Option<OffsetDateTime>,
    pub recorded_at: OffsetDateTime,
}

/// Payload of `decision.created`, `decision.escalated` and
/// `decision.released`: the decision's chain identity and index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DecisionEventPayload {
    /// Fetch it at `/v1/decisions/{decision_id}`.
    pub decision_id: Uuid,
    /// Its hash in the audit chain.
    pub audit_hash: String,
    /// Its position in the chain.
    pub chain_seq: i64,
    #[schema(value_type = Option<String>)]
    pub section_id: Option<SectionId>,
    #[schema(value_type = Option<String>)]
    pub line_id: Option<LineId>,
    #[schema(value_type = Option<String>)]
    pub radar_id: Option<RadarId>,
    #[schema(value_type = Option<String>)]
    pub vortex_id: Option<VortexId>,
    #[serde(with = "time::serde::rfc3339::option")]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub observed_at: Option<OffsetDateTime>,
    /// STOP, RESTRICT, CONTINUE or RELEASE.
    pub recommendation: Option<crate::audit::VerdictName>,
    pub speed_kmh: Option<f64>,
    #[serde(with = "time::serde::rfc3339::option")]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub window_start: Option<OffsetDateTime>,
    #[serde(with = "time::serde::rfc3339::option")]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub window_end: Option<OffsetDateTime>,
    /// An escalation: the decision it amends; a release: the decision it
    /// releases.
    pub amends: Option<Uuid>,
}

/// Payload of `track.received`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TrackEventPayload {
    /// The track's chain entry.
    pub track_entry_id: Uuid,
    pub audit_hash: String,
    pub chain_seq: i64,
    #[schema(value_type = String)]
    pub radar_id: RadarId,
    #[schema(value_type = String)]
    pub vortex_id: VortexId,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub observed_at: OffsetDateTime,
    /// The decisions stored for it, one per affected section.
    pub decision_ids: Vec<Uuid>,
}

/// Payload of `section.status_changed`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StatusChangedPayload {
    #[schema(value_type = String)]
    pub section_id: SectionId,
    #[schema(value_type = String)]
    pub line_id: LineId,
    /// The status reported before (all null: none reported yet).
    pub old: ReportedStatus,
    pub new: ReportedStatus,
    /// The chain's last seq the new status was computed from.
    pub chain_seq: i64,
}

/// Payload of `vortex.stale`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct VortexStalePayload {
    #[schema(value_type = String)]
    pub radar_id: RadarId,
    #[schema(value_type = String)]
    pub vortex_id: VortexId,
    /// The observation time of its newest scan.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub newest_scan_at: OffsetDateTime,
}

/// Payload of `dynamic_check.progress` and `dynamic_check.finished`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DynamicCheckEventPayload {
    /// Fetch it at `/v1/dynamic-checks/{check_id}`.
    pub check_id: Uuid,
    #[schema(value_type = String)]
    pub radar_id: RadarId,
    #[schema(value_type = String)]
    pub vortex_id: VortexId,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub observed_at: OffsetDateTime,
    /// queued, running, done, refused or failed.
    pub state: String,
    /// Sections checked so far.
    pub sections_checked: usize,
    /// Sections the check covers.
    pub sections_total: usize,
    /// Escalations stored so far (each also a `decision.escalated`).
    pub escalations: usize,
    /// Why the check was refused or failed (its report's `error`, e.g.
    /// `failed: interrupted: …` for a check whose instance stopped); null
    /// while it runs and when it is done.
    pub error: Option<String>,
}

/// Payload of `subscription.failing` and `subscription.recovered` (on the
/// log only, never delivered to a webhook).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SubscriptionEventPayload {
    /// Read it at `/v1/subscriptions/{subscription_id}` (administrators).
    pub subscription_id: String,
    /// `subscription.failing`: the event its deliveries are stuck at (no
    /// later one is sent before it); `subscription.recovered`: the event
    /// whose delivery succeeded (or the cursor moved over it when no event
    /// left passes the filters).
    pub event_id: i64,
    /// Since when its deliveries fail (the first failed attempt in a row).
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub failing_since: OffsetDateTime,
    /// Failed attempts in a row, up to and including the last one.
    pub attempts: i64,
    /// `subscription.failing`: why the last attempt failed (the receiver's
    /// status, or the connection error without the URL); null on
    /// `subscription.recovered`.
    pub last_error: Option<String>,
}
