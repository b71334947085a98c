//! `GET /v1/events`: the event log as JSON pages, or, with `Accept:
//! text/event-stream`, as Server-Sent Events: the events after
//! `Last-Event-ID` (or `?after=`) first, then live ones as they are
//! committed, with heartbeats ([`crate::service::events`], `docs/events.md`).

use crate::api::auth::Caller;
use crate::api::extract::ApiQuery;
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::service::Service;
use crate::service::events::{EventPage, EventView};
use crate::store::EventFilter;
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use std::collections::VecDeque;
use std::convert::Infallible;
use utoipa::IntoParams;

/// Filters and cursor of the event log.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct EventQuery {
    /// Only events after this id (a stream: unless `Last-Event-ID` says otherwise; default 0).
    #[param(minimum = 0)]
    pub after: Option<i64>,
    /// Page size, 1–1000 (default 100); a stream ends after this many
    /// events (default: it does not end).
    #[param(minimum = 1, maximum = 1000)]
    pub limit: Option<i64>,
    /// Only events of this line.
    #[param(pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")]
    pub line: Option<String>,
    /// Only events of this section.
    #[param(pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")]
    pub section: Option<String>,
    /// Only events of these types, comma-separated (`decision.created,section.status_changed`);
    /// an unknown name is a 422.
    #[param(value_type = Option<Vec<crate::store::EventType>>, style = Form, explode = false)]
    pub types: Option<String>,
}

/// The event log: a JSON page, or with `Accept: text/event-stream` a
/// stream (`id:` the event id, `event:` its type, `data:` the event as in
/// a page; `:` comment lines are heartbeats). A client resumes a stream
/// with `Last-Event-ID` and misses nothing and sees nothing twice: ids are
/// commit order. Operators, dispatchers and auditors.
#[utoipa::path(get, path = "/v1/events", tag = "events",
    security(("bearer" = [])),
    params(EventQuery,
        ("Last-Event-ID" = Option<i64>, Header, nullable = false, minimum = 0, description = "Resume after this id (SSE reconnection; a page too); it wins over `after`")),
    responses(
        (status = 200, description = "A page of events, or the stream", content(
            (EventPage = "application/json"),
            (String = "text/event-stream"),
        )),
        problem::BadQuery,
        problem::Unauthorized,
        problem::MayNotReadStatus,
        problem::InvalidFilter,
        problem::DbUnavailable,
    ))]
pub async fn get_events(
    caller: Caller,
    State(state): State<AppState>,
    headers: HeaderMap,
    ApiQuery(q): ApiQuery<EventQuery>,
) -> Result<Response, ApiError> {
    let service = &state.service;
    let filter = service
        .event_filter(q.line, q.section, q.types.as_deref())
        .map_err(|e| ApiError::from_service(e, "/query"))?;
    // Checked in both forms: a header the schema refuses is never ignored.
    let last_event_id = headers
        .get("last-event-id")
        .map(|v| {
            v.to_str()
                .ok()
                .and_then(|s| s.trim().parse::<i64>().ok())
                .filter(|n| *n >= 0)
                .ok_or_else(|| ApiError::bad_request("Last-Event-ID must be an event id"))
        })
        .transpose()?;
    let after = q.after.unwrap_or(0);
    crate::service::events::check_after(after).map_err(|e| ApiError::from_service(e, "/query"))?;
    let from = last_event_id.unwrap_or(after);
    if !wants_stream(&headers) {
        let page = service
            .events_page(&caller.actor(), from, &filter, q.limit.unwrap_or(100))
            .await
            .map_err(|e| ApiError::from_service(e, "/query"))?;
        return Ok(Json(page).into_response());
    }
    // The first page checks the role and the limit as a page would.
    service
        .events_page(&caller.actor(), from, &filter, q.limit.unwrap_or(1))
        .await
        .map_err(|e| ApiError::from_service(e, "/query"))?;
    let heartbeat = state.config.event_heartbeat();
    let stream = event_stream(service.clone(), from, filter, q.limit, heartbeat);
    Ok(Sse::new(stream)
        .keep_alive(KeepAlive::new().interval(heartbeat))
        .into_response())
}

/// Whether the client asked for the stream.
fn wants_stream(headers: &HeaderMap) -> bool {
    headers
        .get_all(header::ACCEPT)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .any(|v| v.contains("text/event-stream"))
}

struct Cursor {
    service: Service,
    after: i64,
    filter: EventFilter,
    left: Option<i64>,
    ready: VecDeque<EventView>,
    wait: std::time::Duration,
}

/// The events after `after`, then live, ending after `limit` events (if
/// given) or when the store fails (the client then reconnects with the
/// last id it saw).
fn event_stream(
    service: Service,
    after: i64,
    filter: EventFilter,
    limit: Option<i64>,
    wait: std::time::Duration,
) -> impl futures_util::Stream<Item = Result<Event, Infallible>> {
    let cursor = Cursor {
        service,
        after,
        filter,
        left: limit,
        ready: VecDeque::new(),
        wait,
    };
    futures_util::stream::unfold(cursor, |mut c| async move {
        if c.left == Some(0) {
            return None;
        }
        while c.ready.is_empty() {
            match c.service.next_events(c.after, &c.filter, c.wait).await {
                Ok(events) => c.ready.extend(events),
                Err(e) => {
                    tracing::warn!(error = %e, after = c.after, "event stream ended: the store failed");
                    return None;
                }
            }
        }
        let e = c.ready.pop_front()?;
        c.after = e.id;
        c.left = c.left.map(|n| n - 1);
        Some((Ok(sse_event(&e)), c))
    })
}

fn sse_event(e: &EventView) -> Event {
    Event::default()
        .id(e.id.to_string())
        .event(e.event_type.as_str())
        .data(serde_json::to_string(e).expect("an event serialises"))
}
