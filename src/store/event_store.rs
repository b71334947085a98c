//! The [`EventStore`] trait: the event log (issue 16), a part of every
//! [`crate::store::Store`]. Decision, escalation, release and track events
//! are written by the store itself in the transaction that appends their
//! chain entries (no decision without its events, no event without its
//! decision); the others through these methods.

use crate::store::event_model::{EventFilter, NewEvent, StatusReport, StoredEvent};
use crate::store::model::StoreError;
use async_trait::async_trait;
use time::OffsetDateTime;

/// The event log.
#[async_trait]
pub trait EventStore: Send + Sync {
    /// Append `event` under the lock that serialises chain appends (so ids
    /// are commit order); None, and nothing written, when its dedupe key
    /// is stored already.
    async fn append_event(&self, event: &NewEvent) -> Result<Option<StoredEvent>, StoreError>;

    /// Up to `limit` events with id > `after` that pass `filter`, by id.
    async fn events_after(
        &self,
        after: i64,
        filter: &EventFilter,
        limit: i64,
    ) -> Result<Vec<StoredEvent>, StoreError>;

    /// The newest event's id (0 when there is none).
    async fn last_event_id(&self) -> Result<i64, StoreError>;

    /// Report a section's status: in one transaction under the append lock,
    /// compare it with the status last reported for the section and, when
    /// it differs and was computed from at least as much of the chain and
    /// for a time at least as late, append a `section.status_changed`
    /// event and store the report (of instances racing, one appends).
    async fn report_status(&self, report: &StatusReport)
    -> Result<Option<StoredEvent>, StoreError>;

    /// The sections whose status may change at or after `now`: those with
    /// a recommendation or escalation whose window has not ended, and
    /// those whose last reported status names a decision; with the chain's
    /// last seq read first.
    async fn status_candidates(
        &self,
        now: OffsetDateTime,
    ) -> Result<(i64, Vec<crate::ids::SectionId>), StoreError>;

    /// A receiver told whenever events may have been appended (on
    /// PostgreSQL through `LISTEN/NOTIFY`, so by any instance). A wake-up
    /// says only "read the table": content is always read from it.
    fn event_wakeups(&self) -> tokio::sync::watch::Receiver<u64>;
}
