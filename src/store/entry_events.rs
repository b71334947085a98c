//! The events of appended chain entries, as both backends write them in
//! the append's own transaction: a recommendation is `decision.created`,
//! an escalation `decision.escalated`, a release `decision.released`, a
//! track entry `track.received` (not one brought under the chain by the
//! backfill: that track was received before events existed). Master-data
//! and radar-product entries have no event (a product's tracks have theirs).

use crate::audit::{DecisionKind, EntryKind, StoredEntry};
use crate::store::event_model::{
    DecisionEventPayload, EventType, NewEvent, ReportedStatus, StatusChangedPayload, StatusReport,
    TrackEventPayload,
};
use crate::store::model::{StoreError, now_utc_millis};
use time::OffsetDateTime;
use tokio::sync::watch;

/// The events of `stored`, in chain order.
pub(super) fn entry_events(stored: &[StoredEntry]) -> Result<Vec<NewEvent>, StoreError> {
    let recorded_at = now_utc_millis();
    let mut events = Vec::new();
    for e in stored {
        let i = &e.index;
        let (event_type, payload) = match i.kind {
            EntryKind::MasterData | EntryKind::RadarProduct => continue,
            EntryKind::Track => match track_payload(e)? {
                Some(p) => (EventType::TrackReceived, to_json(&p)?),
                None => continue,
            },
            EntryKind::Decision(k) => (decision_type(k), to_json(&decision_payload(e))?),
        };
        events.push(NewEvent {
            event_type,
            effective_at: i.created_at,
            recorded_at,
            line_id: i.line_id.clone(),
            section_id: i.section_id.clone(),
            dedupe_key: None,
            payload,
        });
    }
    Ok(events)
}

fn decision_type(kind: DecisionKind) -> EventType {
    match kind {
        DecisionKind::Recommendation => EventType::DecisionCreated,
        DecisionKind::Escalation => EventType::DecisionEscalated,
        DecisionKind::Release => EventType::DecisionReleased,
    }
}

fn decision_payload(e: &StoredEntry) -> DecisionEventPayload {
    let i = &e.index;
    DecisionEventPayload {
        decision_id: i.id,
        audit_hash: e.hash.clone(),
        chain_seq: e.seq,
        section_id: i.section_id.clone(),
        line_id: i.line_id.clone(),
        radar_id: i.radar_id.clone(),
        vortex_id: i.vortex_id.clone(),
        observed_at: i.observed_at,
        recommendation: i.recommendation,
        speed_kmh: i.speed_kmh,
        window_start: i.window_start,
        window_end: i.window_end,
        amends: i.amends,
    }
}

/// A track entry's payload; None for a backfilled one.
fn track_payload(e: &StoredEntry) -> Result<Option<TrackEventPayload>, StoreError> {
    let crate::audit::ChainEntry::Track(entry) =
        e.read().map_err(|x| StoreError::Internal(x.to_string()))?
    else {
        return Err(StoreError::Internal(format!(
            "chain entry {} is indexed as a track but is not one",
            e.seq
        )));
    };
    Ok((!entry.backfilled).then(|| TrackEventPayload {
        track_entry_id: entry.id,
        audit_hash: e.hash.clone(),
        chain_seq: e.seq,
        radar_id: entry.radar_id,
        vortex_id: entry.vortex_id,
        observed_at: entry.observed_at,
        decision_ids: entry.decisions,
    }))
}

/// A section's stored report: the status, the chain seq and time it was
/// computed for, and the window end of the decision it names as governing.
pub(super) struct Reported {
    pub(super) status: ReportedStatus,
    pub(super) chain_seq: i64,
    pub(super) computed_at: OffsetDateTime,
    pub(super) governing_end: Option<OffsetDateTime>,
}

/// The `section.status_changed` event of `report` given the section's
/// stored report `before` (None: nothing reported, which reads as no
/// decision in force); None when the status is unchanged or the report
/// is older than the stored one. It takes effect when the governing
/// decision came into force if that lies after the stored report's time,
/// else at the window end of the decision governing before if that lies
/// after it, else when computed.
pub(super) fn status_event(
    report: &StatusReport,
    before: Option<Reported>,
) -> Result<Option<NewEvent>, StoreError> {
    let none = ReportedStatus {
        recommendation: None,
        speed_kmh: None,
        governing_decision_id: None,
    };
    let (old, since, governing_end) = match before {
        Some(b) if b.chain_seq > report.chain_seq || b.computed_at > report.computed_at => {
            return Ok(None);
        }
        Some(b) => (b.status, Some(b.computed_at), b.governing_end),
        None => (none, None, None),
    };
    if old == report.status {
        return Ok(None);
    }
    let between = |t: &OffsetDateTime| since.is_none_or(|s| *t > s) && *t <= report.computed_at;
    let effective_at = report
        .governing_from
        .filter(between)
        .or(governing_end.filter(between))
        .unwrap_or(report.computed_at);
    let payload = StatusChangedPayload {
        section_id: report.section_id.clone(),
        line_id: report.line_id.clone(),
        old,
        new: report.status.clone(),
        chain_seq: report.chain_seq,
    };
    Ok(Some(NewEvent {
        event_type: EventType::SectionStatusChanged,
        effective_at,
        recorded_at: report.recorded_at,
        line_id: Some(report.line_id.clone()),
        section_id: Some(report.section_id.clone()),
        dedupe_key: None,
        payload: to_json(&payload)?,
    }))
}

pub(super) fn to_json<T: serde::Serialize>(v: &T) -> Result<String, StoreError> {
    serde_json::to_string(v).map_err(|e| StoreError::Internal(e.to_string()))
}

/// The in-process side of the wake-ups ([`crate::store::EventStore::event_wakeups`]):
/// a counter bumped whenever events may have been appended.
#[derive(Debug)]
pub(super) struct Wakeups(watch::Sender<u64>);

impl Default for Wakeups {
    fn default() -> Self {
        Wakeups(watch::channel(0).0)
    }
}

impl Wakeups {
    pub(super) fn bump(&self) {
        self.0.send_modify(|n| *n = n.wrapping_add(1));
    }

    pub(super) fn subscribe(&self) -> watch::Receiver<u64> {
        self.0.subscribe()
    }
}
