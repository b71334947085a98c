//! Two service instances on one PostgreSQL (the production deployment):
//! concurrent submissions keep one unbroken chain and never duplicate a
//! decision, including the same track sent to both at once; master data
//! changed through one instance is what the other's next track uses.

mod common;

use common::{TestApp, TestDb, load_sample_data, track_now};
use serde_json::{Value, json};
use std::collections::BTreeSet;
use time::format_description::well_known::Rfc3339;
use tornado_guard::access::Role;

on_both_backends!(
    master_data_changed_on_another_instance_is_used_next,
    what_one_instance_stores_is_in_the_others_status_at_once
);

/// PUT a changed copy of the document at `path` through `app`, with the
/// current ETag; returns the stored version's content hash.
async fn change(
    app: &TestApp,
    admin: &str,
    path: &str,
    member: &str,
    edit: impl FnOnce(&mut Value),
) -> String {
    let r = app.get(path).bearer_auth(admin).send().await.unwrap();
    let etag = r.headers()["etag"].to_str().unwrap().to_string();
    let mut doc = r.json::<Value>().await.unwrap()[member].clone();
    edit(&mut doc);
    let r = app
        .client
        .put(app.url(path))
        .bearer_auth(admin)
        .header("if-match", etag)
        .json(&doc)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let stored: Value = r.json().await.unwrap();
    assert_eq!(stored["version"], 2);
    stored["content_hash"].as_str().unwrap().to_string()
}

/// Submit the crossing track as vortex `vortex` through `app`; the
/// assessment of section CL-05 (the bridge).
async fn bridge_assessment(app: &TestApp, token: &str, vortex: &str) -> Value {
    let mut t = track_now(include_str!("../data/tracks/crossing-bridge.json"), 5);
    t["vortex_id"] = json!(vortex);
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(token)
        .json(&t)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let answer: Value = r.json().await.unwrap();
    answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["section_id"] == "CL-05")
        .expect("the bridge is affected")
        .clone()
}

/// Instance A keeps the parsed network between tracks; a line and a
/// rolling stock type changed through instance B are what A's next track
/// is assessed against and cites.
async fn master_data_changed_on_another_instance_is_used_next(db: &TestDb) {
    let a = TestApp::spawn(db).await;
    let b = TestApp::spawn(db).await;
    load_sample_data(&a).await;
    let dispatcher = a.token(Role::Dispatcher).await;
    let admin = b.token(Role::Admin).await;

    let before = bridge_assessment(&a, &dispatcher, "V-1").await;
    assert_eq!(before["line"]["version"], 1);
    assert_ne!(before["evaluation"]["recommendation"], "CONTINUE");
    // Again on the cached network: the same evaluation.
    let again = bridge_assessment(&a, &dispatcher, "V-2").await;
    assert_eq!(again["evaluation"], before["evaluation"]);

    let line_hash = change(&b, &admin, "/v1/lines/coastal", "line", |line| {
        let bridge = line["features"]
            .as_array_mut()
            .unwrap()
            .iter_mut()
            .find(|s| s["id"] == "CL-05")
            .unwrap();
        bridge["properties"]["structure"] = json!({"kind": "tunnel"});
    })
    .await;
    let tunnel = bridge_assessment(&a, &dispatcher, "V-3").await;
    assert_eq!(tunnel["line"]["version"], 2);
    assert_eq!(tunnel["line"]["content_hash"], line_hash.as_str());
    assert_eq!(tunnel["evaluation"]["recommendation"], "CONTINUE");
    assert!(
        tunnel["evaluation"]["reasons"][0]
            .as_str()
            .unwrap()
            .contains("sheltered")
    );

    // Back to a bridge (version 3), then a rolling stock change through B.
    change_back(&b, &admin).await;
    let stock_hash = change(
        &b,
        &admin,
        "/v1/rolling-stock/commuter-lead-car",
        "rolling_stock",
        |v| {
            v["max_speed_kmh"] = json!(90.0);
        },
    )
    .await;
    let slower = bridge_assessment(&a, &dispatcher, "V-4").await;
    assert_eq!(slower["line"]["version"], 3);
    assert_eq!(
        slower["rolling_stock"],
        json!([{"id": "commuter-lead-car", "version": 2, "content_hash": stock_hash}])
    );
    assert_eq!(
        slower["evaluation"]["rolling_stock"][0]["evaluated_line_speed_kmh"],
        90.0
    );
}

/// GET `path` through `app` as `token`: 200 and its JSON.
async fn get_json(app: &TestApp, token: &str, path: &str) -> Value {
    let r = app.get(path).bearer_auth(token).send().await.unwrap();
    assert_eq!(r.status(), 200, "{path}");
    r.json().await.unwrap()
}

/// Each instance keeps the line status facts it read while the chain's
/// head is unchanged (`service::status_cache`): B reads the line (its cache
/// then holds it from an hour ago on), A stores a track and then a release, and
/// B's very next line status and section status show each. Expected: the
/// decision and release ids A answered.
async fn what_one_instance_stores_is_in_the_others_status_at_once(db: &TestDb) {
    let a = TestApp::spawn(db).await;
    let b = TestApp::spawn(db).await;
    load_sample_data(&a).await;
    let dispatcher = a.token(Role::Dispatcher).await;
    let operator = b.token(Role::Operator).await;
    // From an hour ago: every later time is decided from B's kept facts.
    let earlier = query_time(time::OffsetDateTime::now_utc() - time::Duration::hours(1));
    let empty = get_json(
        &b,
        &operator,
        &format!("/v1/status?line=coastal&at={earlier}"),
    )
    .await;
    assert!(
        empty["sections"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s["governing"].is_null())
    );

    let bridge = bridge_assessment(&a, &dispatcher, "V-1").await;
    let at = query_time(time_of(&bridge["window"]["start"]) + time::Duration::seconds(1));
    let line_path = format!("/v1/status?line=coastal&at={at}");
    let line = get_json(&b, &operator, &line_path).await;
    let on_b = line["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["section_id"] == "CL-05");
    let on_b = on_b.expect("CL-05 in the line status");
    assert_eq!(
        on_b["governing"]["decision_id"], bridge["decision_id"],
        "{on_b}"
    );
    let section_path = format!("/v1/sections/CL-05/status?at={at}");
    let section = get_json(&b, &operator, &section_path).await;
    assert_eq!(section["governing"]["decision_id"], bridge["decision_id"]);

    let release = a
        .post(&format!(
            "/v1/decisions/{}/release",
            bridge["decision_id"].as_str().unwrap()
        ))
        .bearer_auth(&dispatcher)
        .json(&json!({"reason": "track lost: confirmed clear"}))
        .send()
        .await
        .unwrap();
    assert_eq!(release.status(), 201);
    let release: Value = release.json().await.unwrap();
    let line = get_json(&b, &operator, &line_path).await;
    let on_b = line["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["section_id"] == "CL-05");
    let on_b = on_b.unwrap();
    assert!(on_b["governing"].is_null(), "{on_b}");
    assert_eq!(
        on_b["covering"][0]["released_by"], release["record"]["id"],
        "{on_b}"
    );
}

/// The time of an RFC 3339 string value.
fn time_of(v: &Value) -> time::OffsetDateTime {
    time::OffsetDateTime::parse(v.as_str().unwrap(), &Rfc3339).unwrap()
}

/// `t` as a query parameter (RFC 3339, `+` escaped).
fn query_time(t: time::OffsetDateTime) -> String {
    t.format(&Rfc3339).unwrap().replace('+', "%2B")
}

/// Make CL-05 a bridge again, as shipped (line version 3).
async fn change_back(app: &TestApp, admin: &str) {
    let shipped: Value =
        serde_json::from_str(include_str!("../data/lines/coastal-line.json")).unwrap();
    let r = app
        .get("/v1/lines/coastal")
        .bearer_auth(admin)
        .send()
        .await
        .unwrap();
    let etag = r.headers()["etag"].to_str().unwrap().to_string();
    let r = app
        .client
        .put(app.url("/v1/lines/coastal"))
        .bearer_auth(admin)
        .header("if-match", etag)
        .json(&shipped)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.json::<Value>().await.unwrap()["version"], 3);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn two_instances_keep_one_chain() {
    let Some(db) = TestDb::postgres().await else {
        return;
    };
    let a = TestApp::spawn(&db).await;
    let b = TestApp::spawn(&db).await;
    load_sample_data(&a).await;
    let dispatcher = a.token(Role::Dispatcher).await;
    let auditor = a.token(Role::Auditor).await;

    // Distinct vortices, half through each instance, all at once; and the
    // same track through both instances at once.
    let mut tracks = Vec::new();
    for i in 0..6 {
        let mut t = track_now(include_str!("../data/tracks/crossing-bridge.json"), i);
        t["vortex_id"] = json!(format!("V-{i}"));
        tracks.push(t);
    }
    let twin = track_now(include_str!("../data/tracks/parallel.json"), 0);
    let submit = |app: &TestApp, t: Value| {
        let (client, url, token) = (
            app.client.clone(),
            app.url("/v1/vortex-tracks"),
            dispatcher.clone(),
        );
        tokio::spawn(async move {
            let r = client
                .post(url)
                .bearer_auth(token)
                .json(&t)
                .send()
                .await
                .unwrap();
            let status = r.status().as_u16();
            (status, r.json::<Value>().await.unwrap())
        })
    };
    let mut handles = Vec::new();
    for (i, t) in tracks.into_iter().enumerate() {
        handles.push(submit(if i % 2 == 0 { &a } else { &b }, t));
    }
    handles.push(submit(&a, twin.clone()));
    handles.push(submit(&b, twin));
    let mut answers = Vec::new();
    for h in handles {
        answers.push(h.await.unwrap());
    }
    for (status, body) in &answers {
        assert!(*status == 201 || *status == 200, "{status}: {body}");
    }
    // The twin: one 201 and one retry (200) with the same decisions.
    let (twin_a, twin_b) = (&answers[6], &answers[7]);
    assert_eq!(
        [twin_a.0, twin_b.0].iter().filter(|s| **s == 201).count(),
        1,
        "{} {}",
        twin_a.0,
        twin_b.0
    );
    assert_eq!(twin_a.1["sections"], twin_b.1["sections"]);

    // One chain, every returned decision stored exactly once.
    let v: Value = b
        .get("/v1/audit/verify")
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(v["status"], "intact", "{v}");
    let returned: BTreeSet<String> = answers
        .iter()
        .flat_map(|(_, body)| {
            body["sections"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s["decision_id"].as_str().unwrap().to_string())
        })
        .collect();
    let entries = a.store.entries_after(0, 10_000).await.unwrap();
    let chain_length = entries.len();
    let stored: Vec<_> = entries
        .into_iter()
        .filter_map(|e| e.into_decision())
        .collect();
    let stored_ids: BTreeSet<String> = stored.iter().map(|d| d.index.id.to_string()).collect();
    assert_eq!(stored.len(), stored_ids.len(), "no duplicate decisions");
    assert_eq!(
        returned, stored_ids,
        "every returned decision is stored, nothing else is"
    );
    // Every entry verified: the decisions, one entry per track received
    // and one per master-data version.
    assert_eq!(v["verified"].as_u64().unwrap() as usize, chain_length);
    assert_eq!(
        v["receipts_checked"].as_u64().unwrap() as usize,
        answers.len() - 1,
        "the twins are one track"
    );
}
