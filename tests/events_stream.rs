//! The event log over HTTP on both backends (issue 16): a client connected
//! to `GET /v1/events` as Server-Sent Events sees, in order and exactly
//! once, the events of a track that crosses a section (its decision, its
//! receipt), the window opening (the scheduler's `section.status_changed`,
//! effective at the decision's window start), the dynamic check's
//! escalation and a dispatcher's release; a client that disconnects and
//! reconnects with `Last-Event-ID` sees the same events, none twice; and
//! two schedulers on one database report each change once.
//!
//! The scenario is the dynamic check's of `tests/api_dynamic.rs`
//! (`tests/common/dynamic.rs`, whose module doc gives where its numbers
//! come from: quasi-static CONTINUE, escalated to STOP). The lead margin
//! is set so that the window opens a few seconds after submission: a probe
//! run on a fresh database measures the window start with the default
//! lead, and the real run shortens the lead by that much less 4 s.

mod common;

use common::dynamic::{config, load, track};
use common::{TestApp, TestDb};
use serde_json::{Value, json};
use std::time::Duration;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use tornado_guard::access::Role;
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::service::Service;
use tornado_guard::service::status_events::spawn_status_scheduler;

on_both_backends!(stream_sees_each_change_once_in_order);

fn time_of(v: &Value) -> OffsetDateTime {
    OffsetDateTime::parse(v.as_str().unwrap(), &Rfc3339).unwrap()
}

/// An open SSE response and what is left of its text.
struct Sse {
    response: reqwest::Response,
    buffer: String,
}

impl Sse {
    async fn open(app: &TestApp, token: &str, last_event_id: Option<i64>) -> Sse {
        let mut req = app
            .get("/v1/events")
            .bearer_auth(token)
            .header("accept", "text/event-stream");
        if let Some(id) = last_event_id {
            req = req.header("last-event-id", id.to_string());
        }
        let response = req.send().await.unwrap();
        assert_eq!(response.status(), 200);
        assert!(
            response.headers()["content-type"]
                .to_str()
                .unwrap()
                .starts_with("text/event-stream")
        );
        Sse {
            response,
            buffer: String::new(),
        }
    }

    /// The next event (`id:`, `event:`, `data:` lines; heartbeats skipped).
    async fn next(&mut self) -> Value {
        loop {
            if let Some(end) = self.buffer.find("\n\n") {
                let block: String = self.buffer.drain(..end + 2).collect();
                let mut id = None;
                let mut name = None;
                let mut data = None;
                for line in block.lines() {
                    if let Some(v) = line.strip_prefix("id:") {
                        id = Some(v.trim().parse::<i64>().unwrap());
                    } else if let Some(v) = line.strip_prefix("event:") {
                        name = Some(v.trim().to_string());
                    } else if let Some(v) = line.strip_prefix("data:") {
                        data = Some(serde_json::from_str::<Value>(v.trim()).unwrap());
                    }
                }
                let Some(data) = data else { continue };
                assert_eq!(Some(data["id"].as_i64().unwrap()), id, "id: line");
                assert_eq!(name.as_deref(), data["type"].as_str(), "event: line");
                return data;
            }
            let chunk = tokio::time::timeout(Duration::from_secs(600), self.response.chunk())
                .await
                .expect("an event within 600 s")
                .unwrap()
                .expect("the stream stays open");
            self.buffer.push_str(std::str::from_utf8(&chunk).unwrap());
        }
    }
}

/// The offset of the window start after the observation time with `decisions`.
async fn window_offset(decisions: DecisionConfig) -> time::Duration {
    let db = TestDb::sqlite();
    let app = TestApp::spawn_deciding(&db, decisions).await;
    load(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let mut t = track();
    t.as_object_mut().unwrap().remove("dynamic_check");
    let answer: Value = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&t)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    time_of(&answer["sections"][0]["window"]["start"]) - time_of(&t["observed_at"])
}

/// Whether `e` is a status change of DY-01 to `recommendation` (null: none).
fn change_to(e: &Value, recommendation: Value) -> bool {
    e["type"] == "section.status_changed" && e["payload"]["new"]["recommendation"] == recommendation
}

async fn stream_sees_each_change_once_in_order(db: &TestDb) {
    let base = config();
    let offset = window_offset(base.clone()).await;
    let decisions = DecisionConfig {
        lead_margin_s: base.lead_margin_s + offset.as_seconds_f64() - 4.0,
        ..base
    };
    let app = TestApp::spawn_deciding(db, decisions.clone()).await;
    load(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let operator = app.token(Role::Operator).await;
    let auditor = app.token(Role::Auditor).await;
    // The scheduler of a second instance on the same database.
    let scheduler = spawn_status_scheduler(
        Service::new(app.store.clone(), decisions),
        Duration::from_millis(100),
    );
    let mut whole = Sse::open(&app, &operator, None).await;
    let mut resumed = Sse::open(&app, &auditor, None).await;

    let t = track();
    let answer: Value = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&t)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let section = &answer["sections"][0];
    let original = section["decision_id"].as_str().unwrap().to_string();
    let window_start = time_of(&section["window"]["start"]);
    assert!(
        window_start > OffsetDateTime::now_utc(),
        "the window opens later"
    );

    // The first client reads on; the second leaves after three events.
    let mut seen = Vec::new();
    let mut before = Vec::new();
    for _ in 0..3 {
        before.push(resumed.next().await);
    }
    drop(resumed);
    let mut released = false;
    loop {
        let e = whole.next().await;
        seen.push(e.clone());
        if !released && e["type"] == "decision.escalated" {
            let r = app
                .post(&format!("/v1/decisions/{original}/release"))
                .bearer_auth(&dispatcher)
                .json(&json!({"reason": "vortex seen to weaken by the line patrol"}))
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), 201);
            released = true;
        }
        let finished = seen.iter().any(|e| e["type"] == "dynamic_check.finished");
        if released && finished && change_to(&e, Value::Null) {
            break;
        }
    }
    scheduler.abort();

    // In order, each once: strictly increasing ids.
    let ids: Vec<i64> = seen.iter().map(|e| e["id"].as_i64().unwrap()).collect();
    assert!(ids.windows(2).all(|w| w[0] < w[1]), "{ids:?}");
    let types: Vec<&str> = seen.iter().map(|e| e["type"].as_str().unwrap()).collect();
    let pos = |f: &dyn Fn(&Value) -> bool| seen.iter().position(f).unwrap_or(usize::MAX);
    let created = pos(&|e| e["type"] == "decision.created");
    let received = pos(&|e| e["type"] == "track.received");
    let opened = pos(&|e| change_to(e, json!("CONTINUE")));
    let escalated = pos(&|e| e["type"] == "decision.escalated");
    let stopped = pos(&|e| change_to(e, json!("STOP")));
    let release = pos(&|e| e["type"] == "decision.released");
    let ended = pos(&|e| change_to(e, Value::Null));
    assert!(created < received && received < seen.len(), "{types:?}");
    assert!(opened < stopped && escalated < stopped, "{types:?}");
    assert!(release < ended && ended == seen.len() - 1, "{types:?}");
    assert_eq!(seen[created]["payload"]["decision_id"], original.as_str());
    assert_eq!(seen[release]["payload"]["amends"], original.as_str());
    // The window opening takes effect at the window's start.
    assert_eq!(time_of(&seen[opened]["effective_at"]), window_start);
    // Status changes of DY-01 form one chain: each starts where the last
    // ended (a change reported twice would start where it ends).
    let changes: Vec<&Value> = seen
        .iter()
        .filter(|e| e["type"] == "section.status_changed")
        .collect();
    let mut last =
        json!({"recommendation": null, "speed_kmh": null, "governing_decision_id": null});
    for c in &changes {
        assert_eq!(c["payload"]["old"], last, "{changes:?}");
        assert_ne!(c["payload"]["old"], c["payload"]["new"]);
        last = c["payload"]["new"].clone();
    }

    // The second client reconnects after its third event: with the events
    // it saw before, exactly the first client's.
    let last_id = before.last().unwrap()["id"].as_i64().unwrap();
    let mut resumed = Sse::open(&app, &auditor, Some(last_id)).await;
    let mut after = Vec::new();
    while after.len() + before.len() < seen.len() {
        after.push(resumed.next().await);
    }
    before.extend(after);
    assert_eq!(before, seen);

    // The JSON pages hold the same events.
    let page: Value = app
        .get("/v1/events?after=0&limit=1000")
        .bearer_auth(&operator)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let events = page["events"].as_array().unwrap();
    assert_eq!(&events[..seen.len()], &seen[..]);
}
