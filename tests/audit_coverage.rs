//! What the service answers from storage besides the decisions — a retry's
//! stored answer (the track receipt) and the master data — is covered by
//! the audit chain (`operations.md` §6): changed in the database behind the
//! service's back, it is refused with 503 and never served, and the chain
//! verification names it. A receipt slipped in without a chain entry
//! supersedes nothing.
//!
//! The attacks are those an outside tester ran with database access: the
//! append-only triggers dropped first, as someone with full access would.

mod common;

use common::{TestApp, TestDb, load_sample_data, raw_execute, track_now};
use serde_json::Value;
use tornado_guard::access::Role;

on_both_backends!(
    a_changed_receipt_is_not_served,
    a_changed_master_body_is_not_used,
    a_receipt_without_an_entry_supersedes_nothing
);

/// Lift every append-only trigger of `table` (what an attacker with full
/// access to the database does first).
async fn lift_triggers(db: &TestDb, table: &str) {
    match db {
        TestDb::Sqlite { url, .. } => {
            use sqlx::Connection;
            let mut c = sqlx::SqliteConnection::connect(url).await.unwrap();
            let names: Vec<String> = sqlx::query_scalar(
                "SELECT name FROM sqlite_master WHERE type = 'trigger' AND tbl_name = ?",
            )
            .bind(table)
            .fetch_all(&mut c)
            .await
            .unwrap();
            for name in names {
                raw_execute(db, &format!("DROP TRIGGER {name}"))
                    .await
                    .unwrap();
            }
        }
        TestDb::Postgres { .. } => {
            raw_execute(db, &format!("ALTER TABLE {table} DISABLE TRIGGER USER"))
                .await
                .unwrap();
        }
    }
}

/// A SQL string literal.
fn literal(s: &str) -> String {
    format!("'{}'", s.replace('\'', "''"))
}

struct Scene {
    app: TestApp,
    dispatcher: String,
    auditor: String,
}

async fn scene(db: &TestDb) -> Scene {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let auditor = app.token(Role::Auditor).await;
    Scene {
        app,
        dispatcher,
        auditor,
    }
}

impl Scene {
    async fn submit(&self, track: &Value) -> reqwest::Response {
        self.app
            .post("/v1/vortex-tracks")
            .bearer_auth(&self.dispatcher)
            .json(track)
            .send()
            .await
            .unwrap()
    }

    async fn verify(&self) -> Value {
        let r = self
            .app
            .get("/v1/audit/verify")
            .bearer_auth(&self.auditor)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        r.json().await.unwrap()
    }

    /// The section's status at `at` (RFC 3339).
    async fn status(&self, section: &str, at: &str) -> Value {
        let at = at.replace('+', "%2B");
        let r = self
            .app
            .get(&format!("/v1/sections/{section}/status?at={at}"))
            .bearer_auth(&self.auditor)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        r.json().await.unwrap()
    }
}

/// 503 problem+json saying the stored data does not match the chain.
async fn assert_refused(r: reqwest::Response) {
    assert_eq!(r.status(), 503);
    let problem: Value = r.json().await.unwrap();
    assert!(
        problem["detail"]
            .as_str()
            .unwrap()
            .contains("does not match the audit chain"),
        "{problem}"
    );
}

/// The tester's attack: the stored answer of a track rewritten from STOP to
/// CONTINUE. Before, the retry was answered with it while the verification
/// said intact.
async fn a_changed_receipt_is_not_served(db: &TestDb) {
    let s = scene(db).await;
    let track = track_now(include_str!("../data/tracks/crossing-bridge.json"), 0);
    let first = s.submit(&track).await;
    assert_eq!(first.status(), 201);
    let first: Value = first.json().await.unwrap();
    assert!(
        first.to_string().contains("\"STOP\""),
        "the scene has a STOP"
    );
    let intact = s.verify().await;
    assert_eq!(intact["status"], "intact", "{intact}");
    assert_eq!(intact["receipts_checked"], 1);

    lift_triggers(db, "vortex_tracks").await;
    let changed = raw_execute(
        db,
        "UPDATE vortex_tracks SET response = replace(response, '\"STOP\"', '\"CONTINUE\"')",
    )
    .await
    .unwrap();
    assert_eq!(changed, 1);

    assert_refused(s.submit(&track).await).await;
    let broken = s.verify().await;
    assert_eq!(broken["status"], "broken", "{broken}");
    assert_eq!(broken["first_broken"], Value::Null, "the links still hold");
    let faults = broken["coverage_faults"].as_array().unwrap();
    assert_eq!(faults.len(), 1, "{broken}");
    let fault = faults[0].as_str().unwrap();
    assert!(
        fault.contains("track receipt") && fault.contains("response differs"),
        "{fault}"
    );
}

/// The tester's other attack: a line's body changed in place, so that new
/// tracks were assessed on it while citing the old content hash; and the
/// same with the content hash recomputed. Either way the line is not read.
async fn a_changed_master_body_is_not_used(db: &TestDb) {
    let s = scene(db).await;
    lift_triggers(db, "master_data").await;
    let admin = s.app.token(Role::Admin).await;
    let line = |s: &Scene| s.app.get("/v1/lines/coastal").bearer_auth(&admin).send();
    assert_eq!(line(&s).await.unwrap().status(), 200);

    // The body alone: it no longer hashes to its content hash.
    raw_execute(
        db,
        "UPDATE master_data SET body = replace(body, '\"line_speed_kmh\":', '\"line_speed_kmh\":1') \
         WHERE kind = 'line' AND id = 'coastal'",
    )
    .await
    .unwrap();
    assert_refused(line(&s).await.unwrap()).await;
    let track = track_now(include_str!("../data/tracks/crossing-bridge.json"), 0);
    assert_refused(s.submit(&track).await).await;
    let broken = s.verify().await;
    assert_eq!(broken["status"], "broken", "{broken}");
    let faults = broken["coverage_faults"].to_string();
    assert!(
        faults.contains("master data line/coastal/1: body differs"),
        "{faults}"
    );

    // Body and hash together: the hash differs from the chain entry's.
    let body = "{\"id\":\"coastal\",\"weakened\":true}";
    let hash = tornado_guard::canonical::sha256_hex(body);
    raw_execute(
        db,
        &format!(
            "UPDATE master_data SET body = {}, content_hash = {} WHERE kind = 'line' AND id = 'coastal'",
            literal(body),
            literal(&hash)
        ),
    )
    .await
    .unwrap();
    assert_refused(line(&s).await.unwrap()).await;
    let faults = s.verify().await["coverage_faults"].to_string();
    assert!(
        faults.contains("master data line/coastal/1: content_hash differs"),
        "{faults}"
    );
}

/// A receipt inserted for a newer scan of the vortex, without its chain
/// entry: before, it superseded the vortex's decisions (its STOPs stopped
/// counting). Now supersession reads the chain's track entries, so the
/// status is unchanged, and the verification names the stray receipt.
async fn a_receipt_without_an_entry_supersedes_nothing(db: &TestDb) {
    let s = scene(db).await;
    let track = track_now(include_str!("../data/tracks/crossing-bridge.json"), 60);
    let answer: Value = s.submit(&track).await.json().await.unwrap();
    // The bridge is STOP (tests/api_status.rs); its status inside its window.
    let bridge = answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["section_id"] == "CL-05")
        .unwrap();
    let section = "CL-05";
    let parse = |v: &Value| {
        time::OffsetDateTime::parse(
            v.as_str().unwrap(),
            &time::format_description::well_known::Rfc3339,
        )
        .unwrap()
    };
    let at = (parse(&bridge["window"]["start"]).max(time::OffsetDateTime::now_utc())
        + time::Duration::seconds(1))
    .format(&time::format_description::well_known::Rfc3339)
    .unwrap();
    let before = s.status(section, &at).await;
    assert_eq!(before["recommendation"], "STOP", "{before}");
    let newer = track_now(include_str!("../data/tracks/crossing-bridge.json"), 0);
    let radar = track["radar_id"].as_str().unwrap();
    let vortex = track["vortex_id"].as_str().unwrap();
    let observed = newer["observed_at"].as_str().unwrap();
    let observed = match db {
        // SQLite compares the store's fixed-width UTC text.
        TestDb::Sqlite { .. } => observed.replace('Z', ".000000000Z"),
        TestDb::Postgres { .. } => observed.to_string(),
    };
    raw_execute(
        db,
        &format!(
            "INSERT INTO vortex_tracks (radar_id, vortex_id, observed_at, body_hash, body, response, received_at) \
             VALUES ({}, {}, {}, 'x', '{{}}', '{{\"sections\":[]}}', {})",
            literal(radar),
            literal(vortex),
            literal(&observed),
            literal(&observed),
        ),
    )
    .await
    .unwrap();

    let after = s.status(section, &at).await;
    assert_eq!(after["covering"], before["covering"], "nothing superseded");
    assert_eq!(after["recommendation"], before["recommendation"]);
    let broken = s.verify().await;
    assert_eq!(broken["status"], "broken", "{broken}");
    let faults = broken["coverage_faults"].to_string();
    assert!(faults.contains("has no chain entry"), "{faults}");
}
