//! Vortex tracks over HTTP on both backends: assessed, stored, answered;
//! idempotent retries, conflicts, clock skew, fail-safe rules.

mod common;

use common::{TestApp, TestDb, assert_declared, load_sample_data, track_now};
use serde_json::{Value, json};
use tornado_guard::access::Role;

const PROBLEM: &str = "application/problem+json";

on_both_backends!(
    crossing_track_is_assessed_stored_and_answered,
    retries_conflicts_and_rejections,
    fail_safe_rules
);

async fn crossing_track_is_assessed_stored_and_answered(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let auditor = app.token(Role::Auditor).await;
    let track = track_now(include_str!("../data/tracks/crossing-bridge.json"), 5);
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .header("x-request-id", "scan-1")
        .json(&track)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    assert_declared("POST", "/v1/vortex-tracks", 201, Some("application/json"));
    let answer: Value = r.json().await.unwrap();
    assert!((answer["design_wind_speed_ms"].as_f64().unwrap() - 35.2).abs() < 1e-9);
    let sections = answer["sections"].as_array().unwrap();
    let bridge = sections
        .iter()
        .find(|s| s["section_id"] == "CL-05")
        .expect("bridge affected");
    assert_ne!(bridge["evaluation"]["recommendation"], "CONTINUE");
    assert_eq!(bridge["line"]["id"], "coastal");
    assert_eq!(bridge["audit_hash"].as_str().unwrap().len(), 64);
    // Every recommendation returned is stored, with its inputs.
    for s in sections {
        let id = s["decision_id"].as_str().unwrap();
        let d: Value = app
            .get(&format!("/v1/decisions/{id}"))
            .bearer_auth(&auditor)
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        assert_eq!(d["hash"], s["audit_hash"]);
        let rec = &d["record"];
        assert_eq!(rec["section_id"], s["section_id"]);
        assert_eq!(rec["recommendation"], s["evaluation"]["recommendation"]);
        assert_eq!(rec["inputs"]["track"]["vortex_id"], "V-0001");
        assert_eq!(rec["inputs"]["config"]["d_ops"], 0.8);
        assert_eq!(rec["request_id"], "scan-1");
        assert_eq!(rec["actor"]["role"], "dispatcher");
        assert!(
            rec["model"]["criterion"]
                .as_str()
                .unwrap()
                .contains("reconstructed")
        );
    }
    let v: Value = app
        .get("/v1/audit/verify")
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(v["status"], "intact");
    // The chain: the three master-data versions loaded, the track's
    // decisions, its track entry.
    assert_eq!(
        v["verified"].as_u64().unwrap() as usize,
        3 + sections.len() + 1
    );
    assert_eq!(v["receipts_checked"], 1);
    assert_eq!(v["master_versions_checked"], 3);
}

async fn retries_conflicts_and_rejections(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let track = track_now(include_str!("../data/tracks/parallel.json"), 10);
    let first = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&track)
        .send()
        .await
        .unwrap();
    assert_eq!(first.status(), 201);
    let first: Value = first.json().await.unwrap();
    let stored = app.store.entries_after(0, 1000).await.unwrap().len();
    // A retry: the stored answer, nothing written twice.
    let retry = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&track)
        .send()
        .await
        .unwrap();
    assert_eq!(retry.status(), 200);
    assert_eq!(retry.headers()["idempotent-replay"], "true");
    assert_declared("POST", "/v1/vortex-tracks", 200, Some("application/json"));
    assert_eq!(retry.json::<Value>().await.unwrap(), first);
    assert_eq!(
        app.store.entries_after(0, 1000).await.unwrap().len(),
        stored
    );
    // Same identity, different body: 409, nothing written.
    let mut other = track.clone();
    other["v_max_ms"] = json!(29.0);
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&other)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 409);
    assert_declared("POST", "/v1/vortex-tracks", 409, Some(PROBLEM));
    assert_eq!(
        app.store.entries_after(0, 1000).await.unwrap().len(),
        stored
    );
    // Clock skew beyond ±10 min: 422 naming observed_at.
    let old = track_now(include_str!("../data/tracks/parallel.json"), 3600);
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&old)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["errors"][0]["pointer"], "/observed_at");
    // Invalid fields are named; the dynamic check is refused, not ignored.
    let mut bad = track_now(include_str!("../data/tracks/parallel.json"), 0);
    bad["centre"]["lat_deg"] = json!(123.0);
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&bad)
        .send()
        .await
        .unwrap();
    assert_eq!(
        r.json::<Value>().await.unwrap()["errors"][0]["pointer"],
        "/centre/lat_deg"
    );
    // A label with a control character is refused the same way on both
    // backends (a NUL was stored by SQLite and made PostgreSQL answer 503).
    for (field, label) in [("radar_id", "R\u{0}1"), ("vortex_id", "V\n1")] {
        let mut bad = track_now(include_str!("../data/tracks/parallel.json"), 0);
        bad[field] = json!(label);
        let r = app
            .post("/v1/vortex-tracks")
            .bearer_auth(&dispatcher)
            .json(&bad)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 422, "{field}");
        let body: Value = r.json().await.unwrap();
        assert_eq!(body["errors"][0]["pointer"], format!("/{field}"));
    }
    // Only dispatchers submit.
    for role in [Role::Operator, Role::Admin, Role::Auditor] {
        let token = app.token(role).await;
        let r = app
            .post("/v1/vortex-tracks")
            .bearer_auth(&token)
            .json(&track)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 403, "{role}");
    }
    assert_eq!(
        app.store.entries_after(0, 1000).await.unwrap().len(),
        stored,
        "rejections wrote nothing"
    );
}

async fn fail_safe_rules(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    // A track that misses the line: stored, no section affected.
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&track_now(include_str!("../data/tracks/missing.json"), 0))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    assert!(
        r.json::<Value>().await.unwrap()["sections"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    // No V_max: every reached section but the tunnel is STOP, saying why.
    let mut no_vmax = track_now(include_str!("../data/tracks/crossing-bridge.json"), 0);
    no_vmax.as_object_mut().unwrap().remove("v_max_ms");
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&no_vmax)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let answer: Value = r.json().await.unwrap();
    assert!(answer["design_wind_speed_ms"].is_null());
    let sections = answer["sections"].as_array().unwrap();
    assert!(!sections.is_empty());
    for s in sections.iter().filter(|s| s["section_id"] != "CL-10") {
        assert_eq!(
            s["evaluation"]["recommendation"], "STOP",
            "{}",
            s["section_id"]
        );
        assert!(s["evaluation"]["reasons"].to_string().contains("v_max_ms"));
    }
    // A write that fails (a trigger refusing inserts, behind the service's
    // back): 503, no recommendation, nothing stored; the retry succeeds.
    let (fail, unfail) = match db {
        TestDb::Sqlite { .. } => (
            "CREATE TRIGGER fail_insert BEFORE INSERT ON decisions BEGIN SELECT RAISE(ABORT, 'disk full'); END;",
            "DROP TRIGGER fail_insert",
        ),
        TestDb::Postgres { .. } => (
            "CREATE FUNCTION fail_insert() RETURNS trigger LANGUAGE plpgsql AS $$ BEGIN RAISE EXCEPTION 'disk full'; END; $$; \
             CREATE TRIGGER fail_insert BEFORE INSERT ON decisions FOR EACH ROW EXECUTE FUNCTION fail_insert();",
            "DROP TRIGGER fail_insert ON decisions",
        ),
    };
    common::raw_execute(db, fail).await.unwrap();
    let parallel = track_now(include_str!("../data/tracks/parallel.json"), 0);
    let before = app.store.entries_after(0, 1000).await.unwrap().len();
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&parallel)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 503);
    assert_declared("POST", "/v1/vortex-tracks", 503, Some(PROBLEM));
    let body: Value = r.json().await.unwrap();
    assert!(body.get("sections").is_none());
    assert!(
        !body.to_string().contains("disk full"),
        "no internals: {body}"
    );
    assert_eq!(
        app.store.entries_after(0, 1000).await.unwrap().len(),
        before
    );
    let t =
        serde_json::from_value::<tornado_guard::ops::track::VortexTrack>(parallel.clone()).unwrap();
    assert!(
        app.store
            .track_receipt(&t.radar_id, &t.vortex_id, t.observed_at)
            .await
            .unwrap()
            .is_none()
    );
    common::raw_execute(db, unfail).await.unwrap();
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&parallel)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201, "the dispatch system's retry goes through");
    // The database gone: 503 and no recommendation.
    app.store.close().await;
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&track_now(include_str!("../data/tracks/parallel.json"), 0))
        .send()
        .await
        .unwrap();
    // the token lookup itself needs the database: either way no recommendation
    assert_eq!(r.status(), 503);
    assert_eq!(r.headers()["content-type"], PROBLEM);
    assert!(r.json::<Value>().await.unwrap().get("sections").is_none());
}
