//! What the store keeps of webhook subscriptions (issue 16,
//! `docs/events.md`): a receiver's URL and filters, its signing secret,
//! its cursor in the event log (the events table is the outbox), its retry
//! state and the lease of the instance delivering to it; and each
//! delivery attempt. Times are kept as Unix milliseconds (UTC).

use crate::store::event_model::EventFilter;
use time::OffsetDateTime;

/// A subscription as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Subscription {
    pub id: String,
    pub url: String,
    pub filter: EventFilter,
    /// The HMAC-SHA256 key of the signatures.
    pub secret: String,
    /// Every event passing the filter with an id at most this is delivered.
    pub delivered_through: i64,
    pub created_at: OffsetDateTime,
    /// Consecutive failed attempts at the event after the cursor.
    pub attempts: i64,
    /// Since when deliveries fail; None when the last attempt succeeded.
    pub failing_since: Option<OffsetDateTime>,
    /// When it was marked failing (its `subscription.failing` event): its
    /// deliveries had failed for `--webhook-failing-after-s`; None when it
    /// is not failing.
    pub marked_failing_at: Option<OffsetDateTime>,
    /// No attempt before this time.
    pub next_attempt_at: OffsetDateTime,
}

/// A subscription to create or change. On creation the store keeps
/// `secret` and `delivered_through`; a change keeps the stored ones.
#[derive(Debug, Clone)]
pub struct SubscriptionWrite {
    pub id: String,
    pub url: String,
    pub filter: EventFilter,
    pub secret: String,
    pub now: OffsetDateTime,
}

/// One POST of one event to a subscription's URL.
#[derive(Debug, Clone, PartialEq)]
pub struct DeliveryAttempt {
    pub event_id: i64,
    /// 1 for the first attempt at this event, then 2, 3, …
    pub attempt: i64,
    pub attempted_at: OffsetDateTime,
    pub duration_ms: i64,
    /// The receiver's HTTP status; None when there was no response.
    pub status_code: Option<i64>,
    /// Why it failed; None when delivered (a 2xx).
    pub error: Option<String>,
    /// When the next attempt is due; None when delivered.
    pub next_attempt_at: Option<OffsetDateTime>,
}

impl DeliveryAttempt {
    pub fn delivered(&self) -> bool {
        self.error.is_none()
    }
}

/// A lease on a subscription: the instance `owner` delivers to it, alone,
/// until `until` (extended by each recorded attempt).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lease {
    pub owner: uuid::Uuid,
    pub until: OffsetDateTime,
}

/// Unix milliseconds of a time.
pub fn unix_ms(t: OffsetDateTime) -> i64 {
    (t.unix_timestamp_nanos() / 1_000_000) as i64
}

/// The time of Unix milliseconds (the epoch for one out of range).
pub fn from_unix_ms(ms: i64) -> OffsetDateTime {
    OffsetDateTime::from_unix_timestamp_nanos(i128::from(ms) * 1_000_000)
        .unwrap_or(OffsetDateTime::UNIX_EPOCH)
}
