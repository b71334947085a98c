//! The page's live updates in the browser: a change comes through the
//! event stream (not a status poll) within 2 s, a lost connection is shown,
//! and the page resumes with `Last-Event-ID` without missing a change made
//! while it was down; a service without the stream is polled instead.

use crate::browser::Browser;
use crate::common::{TestApp, TestDb};
use serde_json::{Value, json};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tornado_guard::config::ServiceConfig;
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::service::Service;
use tornado_guard::service::status_events::spawn_status_scheduler;

/// The service of this test: the default, with a short shutdown grace (the
/// page's event stream is a request that never ends: a shutdown waits the
/// whole grace for it) and heartbeats every 0.5 s (a stream re-reads the
/// store at each: one whose store is closed ends within that).
pub fn config() -> ServiceConfig {
    ServiceConfig {
        shutdown_grace_s: 0.2,
        event_heartbeat_s: 0.5,
        ..ServiceConfig::default()
    }
}

/// The section-status scheduler `serve` runs beside the HTTP service
/// (`docs/events.md`; `TestApp` runs none), on `app`'s database, with a
/// short tick.
pub fn scheduler(app: &TestApp) -> tokio::task::JoinHandle<()> {
    spawn_status_scheduler(
        Service::new(app.store.clone(), DecisionConfig::default()),
        Duration::from_millis(100),
    )
}

/// The bound: a change appears on the page within 2 s.
const LIVE_BOUND_MS: i64 = 2000;

/// Milliseconds since the Unix epoch (the page's `Date.now()` clock: the
/// browser runs on this machine).
pub fn now_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_millis() as i64
}

/// Wait until the page reads the event stream (its own connection state).
pub async fn wait_streaming(b: &Browser) {
    b.wait_for(
        "the page on the event stream",
        "return document.getElementById('live').dataset.state;",
        |v| v == "streaming",
    )
    .await;
}

/// Forget the page's requests so far (the Resource Timing buffer), so that
/// [`requests`] lists only those made from now on.
pub async fn forget_requests(b: &Browser) {
    b.js(
        "performance.setResourceTimingBufferSize(100000); performance.clearResourceTimings();",
        vec![],
    )
    .await;
}

/// Path and query of every request the page made since [`forget_requests`]
/// and has finished (the open event stream is not among them).
pub async fn requests(b: &Browser) -> Vec<String> {
    let v = b
        .js(
            "return performance.getEntriesByType('resource')\
               .map((e) => { const u = new URL(e.name); return u.pathname + u.search; });",
            vec![],
        )
        .await;
    serde_json::from_value(v).unwrap()
}

/// The updates of `sections` came through the event stream: the page still
/// says 'streaming', it made no `GET /v1/status` (the poll) since
/// `forget_requests` but read each of them alone, each row changed within
/// 2 s of `answered_ms` (the page stamps a row when it draws it), and its
/// event list holds each one's `decision.created` and, once the scheduler
/// reports it, `section.status_changed`.
pub async fn came_through_stream(b: &Browser, sections: &[&String], answered_ms: i64) {
    let state = b
        .js(
            "return document.getElementById('live').dataset.state;",
            vec![],
        )
        .await;
    assert_eq!(state, "streaming");
    let made = requests(b).await;
    assert!(
        !made.iter().any(|r| r.starts_with("/v1/status")),
        "a status poll happened: {made:?}"
    );
    for id in sections {
        let read = format!("/v1/sections/{id}/status");
        assert!(made.contains(&read), "{read} not requested: {made:?}");
        let shown = b
            .js(
                "return Number(document.querySelector(`#sections tr[data-section=\"${arguments[0]}\"]`).dataset.shownAt);",
                vec![json!(id)],
            )
            .await;
        let latency = shown.as_i64().unwrap() - answered_ms;
        eprintln!("  {id} drawn {latency} ms after the track was answered");
        assert!(latency <= LIVE_BOUND_MS, "{id}: {latency} ms");
        // The decision's event came first (the page read the section on
        // it); the scheduler's status change follows within its tick.
        for kind in ["decision.created", "section.status_changed"] {
            b.wait_for(
                &format!("{kind} of {id} listed"),
                &format!(
                    "return document.querySelector('#events li[data-type=\"{kind}\"][data-section=\"{id}\"]') !== null;"
                ),
                |v| v == true,
            )
            .await;
        }
    }
}

/// The ids of the page's event list, oldest first.
async fn listed_events(b: &Browser) -> Vec<i64> {
    let v = b
        .js(
            "return [...document.querySelectorAll('#events li')].map((li) => Number(li.dataset.eventId)).reverse();",
            vec![],
        )
        .await;
    serde_json::from_value(v).unwrap()
}

/// The events after `after` in `app`'s log (a JSON page).
async fn events_after(app: &TestApp, token: &str, after: i64) -> Vec<Value> {
    let page: Value = app
        .get(&format!("/v1/events?after={after}&limit=1000"))
        .bearer_auth(token)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    page["events"].as_array().unwrap().clone()
}

/// Stop the page's service: the page says the connection is lost. While it
/// is down, another instance on the same database releases `decision` (of
/// `section`). The service comes back where it was: the page resumes the
/// stream with `Last-Event-ID`, shows the release's status change, and its
/// event list holds every event committed meanwhile, each once, in order.
pub async fn lost_and_resumed(
    b: &Browser,
    db: &TestDb,
    (app, app_scheduler): (&mut TestApp, &mut tokio::task::JoinHandle<()>),
    dispatcher: &str,
    (section, decision): (&str, &str),
) {
    // The log's newest event before the loss (the log is short here).
    let before = events_after(app, dispatcher, 0).await;
    let seen = before.last().map_or(0, |e| e["id"].as_i64().unwrap());
    let addr = app.addr;
    app_scheduler.abort();
    app.shutdown().await;
    // As a process that ends: the streams its connections still serve end
    // with the store (a server future dropped after the grace leaves its
    // connection tasks running in this test's runtime).
    app.store.close().await;
    b.wait_text("#live", |t| t.starts_with("connection lost"))
        .await;
    b.wait_for(
        "the banner",
        "return !document.getElementById('banner').hidden;",
        |v| v == true,
    )
    .await;
    b.shot("connection-lost").await;
    let mut other = TestApp::spawn_with(db, config(), |r| r).await;
    let other_scheduler = scheduler(&other);
    let r = other
        .post(&format!("/v1/decisions/{decision}/release"))
        .bearer_auth(dispatcher)
        .json(&json!({"reason": "released while the console was disconnected"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    // The other instance's scheduler reports the section's new status.
    let start = Instant::now();
    let missed = loop {
        let events = events_after(&other, dispatcher, seen).await;
        let changed = events
            .iter()
            .any(|e| e["type"] == "section.status_changed" && e["section_id"] == section);
        if changed {
            break events;
        }
        assert!(start.elapsed() < Duration::from_secs(10), "{events:?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    let after: Value = other
        .get(&format!("/v1/sections/{section}/status"))
        .bearer_auth(dispatcher)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    other_scheduler.abort();
    other.shutdown().await;
    *app = TestApp::spawn_at(db, config(), addr).await;
    *app_scheduler = scheduler(app);
    wait_streaming(b).await;
    let want = crate::shown(&after["recommendation"], &after["speed_kmh"]);
    let row = format!("#sections tr[data-section=\"{section}\"] td:nth-child(4)");
    b.wait_text(&row, |t| t == want).await;
    let listed = listed_events(b).await;
    assert!(
        listed.windows(2).all(|w| w[0] < w[1]),
        "each event once, in order: {listed:?}"
    );
    for e in &missed {
        let id = e["id"].as_i64().unwrap();
        assert!(listed.contains(&id), "event {id} missed: {listed:?}");
    }
}

/// A service without the event stream (a layer answers 404 on
/// `/v1/events`, as a build without it would): the page polls, says so,
/// and still shows a track's sections without reload.
pub async fn polls_without_stream(b: &Browser) {
    use axum::http::StatusCode;
    use axum::response::IntoResponse;
    let db = TestDb::sqlite();
    let app = TestApp::spawn_with(&db, config(), |r| {
        r.layer(axum::middleware::from_fn(
            |req: axum::extract::Request, next: axum::middleware::Next| async move {
                if req.uri().path() == "/v1/events" {
                    return StatusCode::NOT_FOUND.into_response();
                }
                next.run(req).await
            },
        ))
    })
    .await;
    crate::common::load_sample_data(&app).await;
    let dispatcher = app.token(tornado_guard::access::Role::Dispatcher).await;
    b.client.goto(&app.url("/console")).await.unwrap();
    crate::sign_in(b, &dispatcher, "dispatcher").await;
    b.wait_text("#live", |t| t.starts_with("live: polling"))
        .await;
    crate::submit_and_see(b, &app, &dispatcher).await;
}
