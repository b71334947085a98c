//! Status over time, supersession, out-of-order scans, stale tracks, manual
//! release, the decision list and replay, over HTTP on both backends.

mod common;

use common::{TestApp, TestDb, assert_declared, load_sample_data, track_now};
use serde_json::{Value, json};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use tornado_guard::access::Role;

fn time_of(v: &Value) -> OffsetDateTime {
    OffsetDateTime::parse(v.as_str().unwrap(), &Rfc3339).unwrap()
}

/// The entry of section `id` in a track answer.
fn section<'a>(answer: &'a Value, id: &str) -> &'a Value {
    answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["section_id"] == id)
        .unwrap()
}

fn at(t: OffsetDateTime) -> String {
    t.format(&Rfc3339).unwrap().replace('+', "%2B")
}

struct Scene {
    app: TestApp,
    dispatcher: String,
    operator: String,
    auditor: String,
}

async fn scene(db: &TestDb) -> Scene {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let operator = app.token(Role::Operator).await;
    let auditor = app.token(Role::Auditor).await;
    Scene {
        app,
        dispatcher,
        operator,
        auditor,
    }
}

impl Scene {
    async fn submit(&self, track: &Value) -> Value {
        let r = self
            .app
            .post("/v1/vortex-tracks")
            .bearer_auth(&self.dispatcher)
            .json(track)
            .send()
            .await
            .unwrap();
        assert!(r.status().is_success(), "{}", r.status());
        r.json().await.unwrap()
    }

    async fn status(&self, section: &str, t: Option<OffsetDateTime>) -> Value {
        let q = t.map(|t| format!("?at={}", at(t))).unwrap_or_default();
        self.get(&format!("/v1/sections/{section}/status{q}")).await
    }

    /// `POST /v1/decisions/{id}/release` with `token` and `reason`.
    async fn release(&self, token: &str, id: &str, reason: &str) -> reqwest::Response {
        self.app
            .post(&format!("/v1/decisions/{id}/release"))
            .bearer_auth(token)
            .json(&json!({ "reason": reason }))
            .send()
            .await
            .unwrap()
    }

    async fn get(&self, path: &str) -> Value {
        let r = self
            .app
            .get(path)
            .bearer_auth(&self.operator)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        r.json().await.unwrap()
    }
}

on_both_backends!(
    status_over_time,
    supersession_and_out_of_order,
    release_ends_a_decision,
    list_and_replay,
    stale_tracks_are_flagged,
    dissipation_ends_decisions_after_the_hold,
    status_as_the_service_knew_it
);

/// `as_of`: the status as the service knew it at a time. Two scans of one
/// vortex and a release; asked at the same `at`, the status changes with
/// what had been stored by `as_of` — nothing before the first scan, the first
/// scan's STOP before the second (which then does not supersede it), the
/// second scan's decision after it, released after the release. Without
/// `as_of` everything stored counts.
async fn status_as_the_service_knew_it(db: &TestDb) {
    let s = scene(db).await;
    let pause = || tokio::time::sleep(std::time::Duration::from_millis(20));
    let before = OffsetDateTime::now_utc();
    pause().await;
    let first = s
        .submit(&track_now(
            include_str!("../data/tracks/crossing-bridge.json"),
            60,
        ))
        .await;
    pause().await;
    let after_first = OffsetDateTime::now_utc();
    pause().await;
    let mut weaker = track_now(include_str!("../data/tracks/crossing-bridge.json"), 0);
    weaker["v_max_ms"] = json!(16.0);
    let second = s.submit(&weaker).await;
    let (d1, d2) = (section(&first, "CL-05"), section(&second, "CL-05"));
    let t =
        OffsetDateTime::now_utc().max(time_of(&d2["window"]["start"])) + time::Duration::seconds(1);
    let scene = &s;
    let known = move |k: OffsetDateTime| {
        let path = format!("/v1/sections/CL-05/status?at={}&as_of={}", at(t), at(k));
        async move { scene.get(&path).await }
    };

    let nothing = known(before).await;
    assert_eq!(nothing["covering"], json!([]), "{nothing}");
    assert_eq!(nothing["recommendation"], Value::Null);
    assert_eq!(time_of(&nothing["as_of"]), before);

    let then = known(after_first).await;
    assert_eq!(
        then["governing"]["decision_id"], d1["decision_id"],
        "{then}"
    );
    assert_eq!(then["recommendation"], "STOP");
    assert_eq!(then["covering"].as_array().unwrap().len(), 1);
    assert_eq!(then["covering"][0]["superseded"], false);

    let everything = s.status("CL-05", Some(t)).await;
    assert_eq!(everything["governing"]["decision_id"], d2["decision_id"]);
    assert_eq!(everything["as_of"], Value::Null);

    pause().await;
    let after_second = OffsetDateTime::now_utc();
    pause().await;
    let id = d2["decision_id"].as_str().unwrap();
    let r = s
        .release(
            &s.dispatcher,
            id,
            "track confirmed clear by the line patrol",
        )
        .await;
    assert_eq!(r.status(), 201);
    let unreleased = known(after_second).await;
    assert_eq!(unreleased["governing"]["decision_id"], d2["decision_id"]);
    let released = s.status("CL-05", Some(t)).await;
    let covering = released["covering"].as_array().unwrap();
    let d2_now = covering
        .iter()
        .find(|c| c["decision_id"] == d2["decision_id"])
        .unwrap();
    assert!(d2_now["released_by"].is_string(), "{released}");
    assert_ne!(released["governing"]["decision_id"], d2["decision_id"]);
}

/// operations.md §4: a scan reporting the vortex dissipated supersedes the
/// active scans; its decisions end at observation + hold, earlier than the
/// active scan's windows, and after that the sections are clear.
async fn dissipation_ends_decisions_after_the_hold(db: &TestDb) {
    let s = scene(db).await;
    let hold = time::Duration::seconds(1800); // operations.md default
    let mut active = track_now(include_str!("../data/tracks/dissipating.json"), 120);
    active["status"] = json!("active");
    let first = s.submit(&active).await;
    let dissipated = s
        .submit(&track_now(
            include_str!("../data/tracks/dissipating.json"),
            0,
        ))
        .await;
    let observed = time_of(&dissipated["observed_at"]);
    let sections = dissipated["sections"].as_array().unwrap();
    assert!(
        !sections.is_empty(),
        "the dissipating track reaches the line"
    );
    for x in sections {
        // τ_out ≥ 0, so min(observed + τ_out + hold, observed + hold) = observed + hold.
        assert_eq!(time_of(&x["window"]["end"]), observed + hold, "{x}");
        assert!(
            x["evaluation"]["reasons"]
                .as_array()
                .unwrap()
                .iter()
                .any(|r| r.as_str().unwrap().contains("dissipated"))
        );
    }
    let x = &sections[0];
    let id = x["section_id"].as_str().unwrap();
    let earlier = first["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|y| y["section_id"] == *id)
        .expect("the active scan reached the same section");
    let active_end = time_of(&earlier["window"]["end"]);
    assert!(
        active_end > observed + hold,
        "the active window lasts longer"
    );
    // During the dissipated scan's window it governs; the active scan is superseded.
    let during = time_of(&x["window"]["start"]).max(observed) + time::Duration::seconds(1);
    let status = s.status(id, Some(during)).await;
    assert_eq!(status["governing"]["decision_id"], x["decision_id"]);
    assert!(
        status["covering"]
            .as_array()
            .unwrap()
            .iter()
            .any(|d| d["decision_id"] == earlier["decision_id"] && d["superseded"] == true)
    );
    // From observation + hold on, nothing governs, though the active window
    // would still be open.
    for t in [observed + hold, active_end - time::Duration::seconds(1)] {
        let status = s.status(id, Some(t)).await;
        assert!(status["recommendation"].is_null(), "{t}: {status}");
    }
}

/// Before the window: nothing; during: the stored recommendation; after: nothing.
async fn status_over_time(db: &TestDb) {
    let s = scene(db).await;
    let answer = s
        .submit(&track_now(
            include_str!("../data/tracks/crossing-bridge.json"),
            5,
        ))
        .await;
    let bridge = section(&answer, "CL-05").clone();
    let (start, end) = (
        time_of(&bridge["window"]["start"]),
        time_of(&bridge["window"]["end"]),
    );
    let during = s
        .status("CL-05", Some(start + time::Duration::seconds(1)))
        .await;
    assert_declared(
        "GET",
        "/v1/sections/{id}/status",
        200,
        Some("application/json"),
    );
    assert_eq!(
        during["recommendation"],
        bridge["evaluation"]["recommendation"]
    );
    assert_eq!(during["governing"]["decision_id"], bridge["decision_id"]);
    assert!(
        s.status("CL-05", Some(start - time::Duration::seconds(1)))
            .await["recommendation"]
            .is_null()
    );
    assert!(
        s.status("CL-05", Some(end)).await["recommendation"].is_null(),
        "the window ends at its end"
    );
    // The line view has every section of the line in km order.
    let r = s
        .app
        .get("/v1/status?line=coastal")
        .bearer_auth(&s.operator)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let line: Value = r.json().await.unwrap();
    let ids: Vec<&str> = line["sections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["section_id"].as_str().unwrap())
        .collect();
    assert_eq!(ids.len(), 20);
    assert_eq!(ids[0], "CL-01");
    let r = s
        .app
        .get("/v1/status?line=nowhere")
        .bearer_auth(&s.operator)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
    // Admins do not read status; nobody without a token does.
    let admin = s.app.token(Role::Admin).await;
    assert_eq!(
        s.app
            .get("/v1/sections/CL-05/status")
            .bearer_auth(&admin)
            .send()
            .await
            .unwrap()
            .status(),
        403
    );
    assert_eq!(
        s.app
            .get("/v1/sections/CL-05/status")
            .send()
            .await
            .unwrap()
            .status(),
        401
    );
}

/// A newer scan supersedes the vortex's earlier decisions; an older scan
/// received later is stored but supersedes nothing.
async fn supersession_and_out_of_order(db: &TestDb) {
    let s = scene(db).await;
    let first = s
        .submit(&track_now(
            include_str!("../data/tracks/crossing-bridge.json"),
            60,
        ))
        .await;
    // The next scan: the vortex has weakened to 16 m/s (V_d 17.6 m/s).
    let mut weaker = track_now(include_str!("../data/tracks/crossing-bridge.json"), 0);
    weaker["v_max_ms"] = json!(16.0);
    let second = s.submit(&weaker).await;
    let bridge2 = section(&second, "CL-05").clone();
    let now = OffsetDateTime::now_utc();
    let st = s
        .status(
            "CL-05",
            Some(now.max(time_of(&bridge2["window"]["start"])) + time::Duration::seconds(1)),
        )
        .await;
    assert_eq!(
        st["governing"]["decision_id"], bridge2["decision_id"],
        "the newest scan governs: {st}"
    );
    let old_id = section(&first, "CL-05")["decision_id"].clone();
    let old = st["covering"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["decision_id"] == old_id);
    if let Some(old) = old {
        assert_eq!(old["superseded"], true);
    }
    // An older scan arriving now: stored, flagged, and it governs nothing.
    let late = s
        .submit(&track_now(
            include_str!("../data/tracks/crossing-bridge.json"),
            30,
        ))
        .await;
    assert_eq!(late["older_than_stored_scan"], true);
    let st2 = s
        .status(
            "CL-05",
            Some(now.max(time_of(&bridge2["window"]["start"])) + time::Duration::seconds(1)),
        )
        .await;
    assert_eq!(st2["governing"]["decision_id"], bridge2["decision_id"]);
}

async fn release_ends_a_decision(db: &TestDb) {
    let s = scene(db).await;
    let answer = s
        .submit(&track_now(
            include_str!("../data/tracks/crossing-bridge.json"),
            5,
        ))
        .await;
    let bridge = section(&answer, "CL-05").clone();
    let id = bridge["decision_id"].as_str().unwrap();
    let during = time_of(&bridge["window"]["start"]).max(OffsetDateTime::now_utc())
        + time::Duration::seconds(30);
    assert!(!s.status("CL-05", Some(during)).await["recommendation"].is_null());
    // Only dispatchers release, with a reason.
    let r = s.release(&s.operator, id, "x").await;
    assert_eq!(r.status(), 403);
    let r = s.release(&s.dispatcher, id, " ").await;
    assert_eq!(r.status(), 422);
    let r = s
        .release(&s.dispatcher, id, "patrol confirmed the vortex passed")
        .await;
    assert_eq!(r.status(), 201);
    assert_declared(
        "POST",
        "/v1/decisions/{id}/release",
        201,
        Some("application/json"),
    );
    let release: Value = r.json().await.unwrap();
    assert_eq!(release["record"]["kind"], "release");
    assert_eq!(release["record"]["amends"], id);
    let st = s.status("CL-05", Some(during)).await;
    assert!(st["recommendation"].is_null(), "released: {st}");
    let covering = st["covering"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["decision_id"] == id)
        .unwrap()
        .clone();
    assert_eq!(covering["released_by"], release["record"]["id"]);
    // Before the release was made, the decision still stood.
    let r = s.release(&s.dispatcher, id, "again").await;
    assert_eq!(r.status(), 409);
    let v: Value = s
        .app
        .get("/v1/audit/verify")
        .bearer_auth(&s.auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(v["status"], "intact");
}

async fn list_and_replay(db: &TestDb) {
    let s = scene(db).await;
    let answer = s
        .submit(&track_now(
            include_str!("../data/tracks/crossing-bridge.json"),
            5,
        ))
        .await;
    let n = answer["sections"].as_array().unwrap().len();
    // Filters and cursor pagination.
    let page: Value = s
        .app
        .get("/v1/decisions?section=CL-05")
        .bearer_auth(&s.auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_declared("GET", "/v1/decisions", 200, Some("application/json"));
    assert_eq!(page["decisions"].as_array().unwrap().len(), 1);
    let mut seen = 0;
    let mut cursor = String::new();
    loop {
        let p: Value = s
            .app
            .get(&format!("/v1/decisions?vortex=V-0001&limit=2{cursor}"))
            .bearer_auth(&s.auditor)
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        seen += p["decisions"].as_array().unwrap().len();
        match p["next_cursor"].as_i64() {
            Some(c) => cursor = format!("&cursor={c}"),
            None => break,
        }
    }
    assert_eq!(seen, n);
    let r = s
        .app
        .get("/v1/decisions?recommendation=MAYBE")
        .bearer_auth(&s.auditor)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_eq!(
        r.json::<Value>().await.unwrap()["errors"][0]["pointer"],
        "/query/recommendation"
    );
    // Replay from the stored inputs is identical, for every decision.
    for section in answer["sections"].as_array().unwrap() {
        let id = section["decision_id"].as_str().unwrap();
        let r = s
            .app
            .post(&format!("/v1/decisions/{id}/replay"))
            .bearer_auth(&s.auditor)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        let report: Value = r.json().await.unwrap();
        assert_eq!(report["identical"], true, "{report}");
    }
    assert_declared(
        "POST",
        "/v1/decisions/{id}/replay",
        200,
        Some("application/json"),
    );
    // Master data changed since: the replay still uses the stored versions.
    let admin = s.app.token(Role::Admin).await;
    let r = s
        .app
        .get("/v1/lines/coastal")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap();
    let etag = r.headers()["etag"].to_str().unwrap().to_string();
    let mut line: Value = r.json::<Value>().await.unwrap()["line"].clone();
    line["features"][4]["properties"]["line_speed_kmh"] = json!(60.0);
    let r = s
        .app
        .client
        .put(s.app.url("/v1/lines/coastal"))
        .bearer_auth(&admin)
        .header("if-match", etag)
        .json(&line)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let id = answer["sections"][0]["decision_id"].as_str().unwrap();
    let report: Value = s
        .app
        .post(&format!("/v1/decisions/{id}/replay"))
        .bearer_auth(&s.auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(report["identical"], true);
    // Operators may not replay.
    let r = s
        .app
        .post(&format!("/v1/decisions/{id}/replay"))
        .bearer_auth(&s.operator)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 403);
}

/// A vortex whose newest scan is 5 minutes old (> 3 min) is flagged stale;
/// its decisions still stand.
async fn stale_tracks_are_flagged(db: &TestDb) {
    let s = scene(db).await;
    let answer = s
        .submit(&track_now(
            include_str!("../data/tracks/crossing-bridge.json"),
            300,
        ))
        .await;
    let bridge = section(&answer, "CL-05").clone();
    let t = time_of(&bridge["window"]["start"]).max(OffsetDateTime::now_utc())
        + time::Duration::seconds(1);
    let st = s.status("CL-05", Some(t)).await;
    assert!(!st["recommendation"].is_null());
    let stale = st["stale_tracks"].as_array().unwrap();
    assert_eq!(stale.len(), 1, "{st}");
    assert_eq!(stale[0]["vortex_id"], "V-0001");
    assert!(stale[0]["age_s"].as_f64().unwrap() >= 300.0);
}
