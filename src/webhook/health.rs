//! A subscription's health events (issue 16, `docs/events.md`): when its
//! deliveries have failed for `--webhook-failing-after-s` it is marked
//! failing and `subscription.failing` says so; the next delivery (or the
//! cursor moving past the event it was stuck at) clears the mark and
//! `subscription.recovered` says so. The store appends each in the
//! transaction that records the attempt changing the mark, so once per
//! failing spell, whichever instance holds the lease.
//!
//! Both are on the event log only (the SSE stream and the JSON pages):
//! webhooks never deliver them ([`crate::store::EventType::delivered_by_webhooks`]),
//! so a failing receiver is never sent news of its own failure, and no
//! failing subscription feeds events to itself or to another one.

use crate::store::{
    EventType, NewEvent, Subscription, SubscriptionEventPayload, now_utc_millis, unix_ms,
};
use time::OffsetDateTime;

/// What the store is told with a failed attempt at `event_id` made at
/// `at` (the `attempts`-th in a row, the error `error`, without the
/// receiver's URL): `subscription.failing` when `sub`, not marked yet, has
/// failed since at least `failing_after` before `at`; None otherwise.
pub fn failing_event(
    sub: &Subscription,
    event_id: i64,
    at: OffsetDateTime,
    attempts: i64,
    error: Option<String>,
    failing_after: std::time::Duration,
) -> Option<NewEvent> {
    let since = sub.failing_since.unwrap_or(at);
    let failed_for = (at - since).max(time::Duration::ZERO).unsigned_abs();
    if sub.marked_failing_at.is_some() || failed_for < failing_after {
        return None;
    }
    let payload = SubscriptionEventPayload {
        subscription_id: sub.id.clone(),
        event_id,
        failing_since: since,
        attempts,
        last_error: error,
    };
    event(EventType::SubscriptionFailing, sub, since, at, &payload)
}

/// What the store is told with a delivery of `event_id` at `at` (or the
/// cursor moved to it): `subscription.recovered` when `sub` is marked
/// failing; None otherwise.
pub fn recovered_event(sub: &Subscription, event_id: i64, at: OffsetDateTime) -> Option<NewEvent> {
    sub.marked_failing_at?;
    let since = sub.failing_since.unwrap_or(at);
    let payload = SubscriptionEventPayload {
        subscription_id: sub.id.clone(),
        event_id,
        failing_since: since,
        attempts: sub.attempts,
        last_error: None,
    };
    event(EventType::SubscriptionRecovered, sub, since, at, &payload)
}

/// The event, effective at `at`; its dedupe key names the subscription
/// and its failing spell (a second append of the same change is skipped).
/// None, logged, when the payload does not serialise (a time beyond RFC
/// 3339's years): the attempt is recorded without it.
fn event(
    event_type: EventType,
    sub: &Subscription,
    since: OffsetDateTime,
    at: OffsetDateTime,
    payload: &SubscriptionEventPayload,
) -> Option<NewEvent> {
    let payload = serde_json::to_string(payload)
        .inspect_err(|e| {
            tracing::error!(subscription = %sub.id, event = event_type.as_str(), error = %e,
                "subscription health event not serialised; not appended");
        })
        .ok()?;
    Some(NewEvent {
        event_type,
        effective_at: at,
        recorded_at: now_utc_millis(),
        line_id: None,
        section_id: None,
        dedupe_key: Some(format!(
            "{}/{}/{}",
            event_type.as_str(),
            sub.id,
            unix_ms(since)
        )),
        payload,
    })
}
