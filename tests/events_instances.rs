//! Two instances on one database report each time-driven status change
//! once (issue 16): two schedulers, each on its own store (its own pool,
//! as two processes would have), race on every pass; the store appends a
//! `section.status_changed` only where the computed status differs from
//! the one last reported, under the append lock. A change reported twice
//! would show as two events for one section with the same `old`.
//!
//! The sample line and the shipped crossing track (`data/tracks/
//! crossing-bridge.json`, fictional sample data of this repository); the
//! lead margin is shortened so that the latest window opens 3 s after
//! submission (a probe run on a fresh database measures the window starts
//! with the default lead).

mod common;

use common::{TestApp, TestDb, load_sample_data, track_now};
use serde_json::Value;
use std::collections::BTreeMap;
use std::time::Duration;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use tornado_guard::access::Role;
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::service::Service;
use tornado_guard::service::status_events::spawn_status_scheduler;

on_both_backends!(each_time_driven_change_is_reported_once);

const TRACK: &str = include_str!("../data/tracks/crossing-bridge.json");

fn time_of(v: &Value) -> OffsetDateTime {
    OffsetDateTime::parse(v.as_str().unwrap(), &Rfc3339).unwrap()
}

async fn submit(app: &TestApp, track: &Value) -> Value {
    let dispatcher = app.token(Role::Dispatcher).await;
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(track)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    r.json().await.unwrap()
}

/// Each section's window start in an answer.
fn window_starts(answer: &Value) -> BTreeMap<String, OffsetDateTime> {
    answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                s["section_id"].as_str().unwrap().to_string(),
                time_of(&s["window"]["start"]),
            )
        })
        .collect()
}

async fn each_time_driven_change_is_reported_once(db: &TestDb) {
    let probe_db = TestDb::sqlite();
    let probe = TestApp::spawn(&probe_db).await;
    load_sample_data(&probe).await;
    let track = track_now(TRACK, 0);
    let observed = time_of(&track["observed_at"]);
    let latest = window_starts(&submit(&probe, &track).await)
        .into_values()
        .max()
        .unwrap();
    let base = DecisionConfig::default();
    let decisions = DecisionConfig {
        lead_margin_s: base.lead_margin_s + (latest - observed).as_seconds_f64() - 3.0,
        ..base
    };

    let app = TestApp::spawn_deciding(db, decisions.clone()).await;
    load_sample_data(&app).await;
    let mut schedulers = Vec::new();
    for _ in 0..2 {
        let store = tornado_guard::store::connect(db.url()).await.unwrap();
        let service = Service::new(store, decisions.clone());
        schedulers.push(spawn_status_scheduler(service, Duration::from_millis(50)));
    }
    let track = track_now(TRACK, 0);
    let starts = window_starts(&submit(&app, &track).await);
    let last = *starts.values().max().unwrap();
    assert!(last > OffsetDateTime::now_utc(), "a window opens later");
    let wait = (last - OffsetDateTime::now_utc()).as_seconds_f64() + 2.0;
    tokio::time::sleep(Duration::from_secs_f64(wait)).await;
    for s in schedulers {
        s.abort();
    }

    let operator = app.token(Role::Operator).await;
    let page: Value = app
        .get("/v1/events?types=section.status_changed&limit=1000")
        .bearer_auth(&operator)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let mut by_section: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    for e in page["events"].as_array().unwrap() {
        by_section
            .entry(e["section_id"].as_str().unwrap().to_string())
            .or_default()
            .push(e.clone());
    }
    // Every section whose window opened: one change, effective at its start.
    let opened: Vec<&String> = starts.keys().collect();
    assert_eq!(by_section.keys().collect::<Vec<_>>(), opened, "{page}");
    for (section, events) in &by_section {
        assert_eq!(events.len(), 1, "{section}: {events:?}");
        assert!(events[0]["payload"]["old"]["recommendation"].is_null());
        assert!(!events[0]["payload"]["new"]["recommendation"].is_null());
    }
    let latest_section = starts.iter().find(|(_, t)| **t == last).unwrap().0;
    let e = &by_section[latest_section][0];
    assert_eq!(time_of(&e["effective_at"]), last, "the time-driven change");
}
