//! Read the event log (issue 16, `docs/events.md`): a page of events after
//! an id, and waiting for the next ones (the SSE stream). Operators,
//! dispatchers and auditors read it.

use crate::access::Role;
use crate::ids::{LineId, SectionId};
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::store::{EventFilter, EventType, StoredEvent};
use serde::Serialize;
use std::time::Duration;
use time::OffsetDateTime;
use utoipa::ToSchema;

/// Roles that read events.
pub const EVENT_READERS: [Role; 3] = [Role::Operator, Role::Dispatcher, Role::Auditor];

/// Most events in one page.
pub const MAX_PAGE: i64 = 1000;

/// An event as it is served (a JSON page item, or an SSE `data:` line).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct EventView {
    /// Strictly increasing, in commit order; the SSE `id:` (resume with
    /// `Last-Event-ID` or `?after=`).
    pub id: i64,
    #[serde(rename = "type")]
    pub event_type: EventType,
    /// When what it reports takes effect.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub effective_at: OffsetDateTime,
    /// When the service recorded it.
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub recorded_at: OffsetDateTime,
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<String>)]
    pub line_id: Option<LineId>,
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<String>)]
    pub section_id: Option<SectionId>,
    /// The ids an integrator fetches details by; its shape is the type's.
    #[schema(value_type = EventPayload)]
    pub payload: serde_json::Value,
}

/// The payload of an event, by its type.
#[derive(Debug, Serialize, ToSchema)]
#[serde(untagged)]
pub enum EventPayload {
    /// `decision.created`, `decision.escalated`, `decision.released`.
    Decision(crate::store::DecisionEventPayload),
    /// `track.received`.
    Track(crate::store::TrackEventPayload),
    /// `section.status_changed`.
    StatusChanged(crate::store::StatusChangedPayload),
    /// `vortex.stale`.
    VortexStale(crate::store::VortexStalePayload),
    /// `dynamic_check.progress`, `dynamic_check.finished`.
    DynamicCheck(crate::store::DynamicCheckEventPayload),
    /// `subscription.failing`, `subscription.recovered` (on the log only:
    /// no webhook delivers them).
    Subscription(crate::store::SubscriptionEventPayload),
}

impl EventView {
    pub fn from_stored(e: &StoredEvent) -> Result<Self, ServiceError> {
        Ok(EventView {
            id: e.id,
            event_type: e.event.event_type,
            effective_at: e.event.effective_at,
            recorded_at: e.event.recorded_at,
            line_id: e.event.line_id.clone(),
            section_id: e.event.section_id.clone(),
            payload: serde_json::from_str(&e.event.payload).map_err(ServiceError::internal)?,
        })
    }
}

/// A page of events.
#[derive(Debug, Serialize, ToSchema)]
pub struct EventPage {
    pub events: Vec<EventView>,
    /// The id to ask `?after=` for next (the last id of this page, or
    /// `after` when the page is empty).
    pub next_after: i64,
}

impl Service {
    /// The filter of a request: a line, a section, a comma-separated list
    /// of type names (pointer `/types` when one is unknown).
    pub fn event_filter(
        &self,
        line: Option<String>,
        section: Option<String>,
        types: Option<&str>,
    ) -> Result<EventFilter, ServiceError> {
        for (pointer, id) in [("/line", &line), ("/section", &section)] {
            if id.as_deref().is_some_and(|i| !crate::ids::valid_id(i)) {
                return Err(ServiceError::invalid(pointer, "not a valid id"));
            }
        }
        let types = types
            .unwrap_or_default()
            .split(',')
            .filter(|t| !t.is_empty())
            .map(|t| {
                EventType::parse(t).ok_or_else(|| {
                    ServiceError::invalid("/types", format!("unknown event type `{t}`"))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(EventFilter {
            line_id: line.map(LineId::from),
            section_id: section.map(SectionId::from),
            types,
        })
    }

    /// Up to `limit` (1 to [`MAX_PAGE`]) events after id `after` passing `filter`.
    pub async fn events_page(
        &self,
        actor: &Actor,
        after: i64,
        filter: &EventFilter,
        limit: i64,
    ) -> Result<EventPage, ServiceError> {
        actor.require(&EVENT_READERS)?;
        if !(1..=MAX_PAGE).contains(&limit) {
            return Err(ServiceError::invalid(
                "/limit",
                format!("must be 1 to {MAX_PAGE}"),
            ));
        }
        check_after(after)?;
        let events = self
            .store
            .events_after(after, filter, limit)
            .await?
            .iter()
            .map(EventView::from_stored)
            .collect::<Result<Vec<_>, _>>()?;
        let next_after = events.last().map_or(after, |e| e.id);
        Ok(EventPage { events, next_after })
    }

    /// The events after `after` passing `filter`, waiting up to `wait` for
    /// at least one: woken by the store when events may have been appended
    /// (any instance on PostgreSQL), and reading the table on every
    /// wake-up and at the end of `wait` (so a missed wake-up loses
    /// nothing). Empty when none came.
    pub async fn next_events(
        &self,
        after: i64,
        filter: &EventFilter,
        wait: Duration,
    ) -> Result<Vec<EventView>, ServiceError> {
        let mut wakeups = self.store.event_wakeups();
        let deadline = tokio::time::Instant::now() + wait;
        loop {
            wakeups.borrow_and_update();
            let events = self.store.events_after(after, filter, MAX_PAGE).await?;
            if !events.is_empty() {
                return events.iter().map(EventView::from_stored).collect();
            }
            match tokio::time::timeout_at(deadline, wakeups.changed()).await {
                Ok(Ok(())) => continue,
                Ok(Err(_)) | Err(_) => {
                    let events = self.store.events_after(after, filter, MAX_PAGE).await?;
                    return events.iter().map(EventView::from_stored).collect();
                }
            }
        }
    }
}

/// An `after` cursor is an event id or 0: the rule for `?after=` whether a
/// page starts from it or a `Last-Event-ID` wins over it.
pub fn check_after(after: i64) -> Result<(), ServiceError> {
    if after < 0 {
        return Err(ServiceError::invalid("/after", "must be 0 or more"));
    }
    Ok(())
}
