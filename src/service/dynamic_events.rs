//! The events of the dynamic check and of the stale-track alarm (issue
//! 16): `dynamic_check.progress` after each stored step of a check,
//! `dynamic_check.finished` when it ends, `vortex.stale` once per
//! staleness of a vortex (its dedupe key is the vortex and its newest
//! scan, so instances racing append it once).
//!
//! A check's event is appended in the transaction that stores its step
//! (`Store::advance_dynamic_check`): no step without its event, no event
//! without its step. `vortex.stale` reports no stored state: the watch
//! computes staleness from the stored scans on every pass and appends the
//! event with its dedupe key, so a pass after a crash (or another
//! instance's) appends an event a crashed pass did not; a failure to
//! append it is logged and retried by the next pass.

use crate::store::{
    DynamicCheckEventPayload, DynamicCheckRow, EventType, NewEvent, Store, UnseenVortex,
    VortexStalePayload, now_utc_millis,
};

/// How far a check is: sections checked, of how many, escalations
/// stored, and why it was refused or failed (its report's `error`).
pub struct CheckCounts {
    pub checked: usize,
    pub total: usize,
    pub escalations: usize,
    pub error: Option<String>,
}

/// The event of a check's step `row` (to be stored with it): the runner's
/// steps, and the end of a check marked failed as interrupted
/// (`Service::fail_interrupted_checks`), which has the same shape.
pub fn step_event(row: &DynamicCheckRow, counts: CheckCounts) -> NewEvent {
    let payload = DynamicCheckEventPayload {
        check_id: row.id,
        radar_id: row.radar_id.clone(),
        vortex_id: row.vortex_id.clone(),
        observed_at: row.observed_at,
        state: row.state.as_str().to_string(),
        sections_checked: counts.checked,
        sections_total: counts.total,
        escalations: counts.escalations,
        error: counts.error,
    };
    let event_type = if row.state.is_final() {
        EventType::DynamicCheckFinished
    } else {
        EventType::DynamicCheckProgress
    };
    new_event(event_type, row.updated_at, None, &payload)
}

/// Append a `vortex.stale` event for each of `stale` not reported in its
/// current staleness.
pub async fn report_stale(store: &dyn Store, stale: &[UnseenVortex]) {
    for v in stale {
        let payload = VortexStalePayload {
            radar_id: v.radar_id.clone(),
            vortex_id: v.vortex_id.clone(),
            newest_scan_at: v.newest_scan,
        };
        let key = format!(
            "vortex.stale/{}/{}/{}",
            v.radar_id,
            v.vortex_id,
            crate::audit::record_time(v.newest_scan)
        );
        append(
            store,
            EventType::VortexStale,
            now_utc_millis(),
            Some(key),
            &payload,
        )
        .await;
    }
}

fn new_event<T: serde::Serialize>(
    event_type: EventType,
    effective_at: time::OffsetDateTime,
    dedupe_key: Option<String>,
    payload: &T,
) -> NewEvent {
    NewEvent {
        event_type,
        effective_at,
        recorded_at: now_utc_millis(),
        line_id: None,
        section_id: None,
        dedupe_key,
        payload: serde_json::to_string(payload).expect("a payload serialises"),
    }
}

async fn append<T: serde::Serialize>(
    store: &dyn Store,
    event_type: EventType,
    effective_at: time::OffsetDateTime,
    dedupe_key: Option<String>,
    payload: &T,
) {
    let event = new_event(event_type, effective_at, dedupe_key, payload);
    if let Err(e) = store.append_event(&event).await {
        tracing::error!(event = event_type.as_str(), error = %e, "event not appended");
    }
}
