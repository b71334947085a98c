//! A database written by the service before the typed decision record
//! (commit 7507d63; `tests/fixtures/legacy-db/make.sh` says how) is served
//! by this one unchanged: its chain verifies, every recommendation and an
//! escalation replay identical, a retry of an old track gets its stored
//! answer, and the status, decision list and dynamic check read from it.
//! Its receipts and master-data versions, stored before they were chain
//! entries, are brought under the chain when the service migrates.
//!
//! Expected values come from the fixture itself: its chain length and the
//! answers the old service gave (`make.sh` writes the database only; the
//! decisions in it are what the old code decided).

mod common;

use common::{TestApp, TestDb};
use serde_json::Value;
use tornado_guard::access::Role;
use tornado_guard::audit::{ChainEntry, DecisionKind};
use tornado_guard::ops::config::DecisionConfig;

fn fixture() -> TestDb {
    TestDb::sqlite_from_gzip(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/legacy-db/tg.db.gz"
    )))
}

async fn get(app: &TestApp, token: &str, path: &str) -> Value {
    let r = app.get(path).bearer_auth(token).send().await.unwrap();
    let status = r.status();
    if status != 200 {
        panic!("{path}: {status} {}", r.text().await.unwrap());
    }
    r.json().await.unwrap()
}

#[tokio::test]
async fn the_chain_of_an_old_database_verifies_and_replays_identical() {
    let db = fixture();
    let app = TestApp::spawn_deciding(&db, DecisionConfig::default()).await;
    let auditor = app.token(Role::Auditor).await;
    let verify = get(&app, &auditor, "/v1/audit/verify").await;
    let entries = app.store.entries_after(0, 10_000).await.unwrap();
    let all = common::stored_decisions(app.store.as_ref(), 0, 10_000).await;
    assert_eq!(verify["status"], "intact", "{verify}");
    assert_eq!(verify["verified"], entries.len() as i64);
    // The old receipts and master-data versions were brought under the
    // chain when the service migrated: one backfilled entry each, after
    // the old decisions, and verification checked each against its entry.
    let backfilled: Vec<_> = entries[all.len()..]
        .iter()
        .map(|e| e.read().unwrap())
        .collect();
    let tracks = backfilled
        .iter()
        .filter(|e| matches!(e, ChainEntry::Track(t) if t.backfilled))
        .count();
    let masters = backfilled
        .iter()
        .filter(|e| matches!(e, ChainEntry::MasterData(m) if m.backfilled))
        .count();
    assert_eq!(tracks + masters, backfilled.len());
    assert_eq!(verify["receipts_checked"], tracks as u64, "{verify}");
    assert_eq!(
        verify["master_versions_checked"], masters as u64,
        "{verify}"
    );
    assert!(tracks > 0 && masters > 0, "{verify}");
    let kinds = |k: DecisionKind| all.iter().filter(|d| d.index.kind == k).count();
    assert!(kinds(DecisionKind::Recommendation) > 10);
    assert_eq!(kinds(DecisionKind::Escalation), 2);
    assert_eq!(kinds(DecisionKind::Release), 2);
    // Every recommendation; of the escalations the first only (each
    // replays its section's 42-DOF check, seconds a case at test opt-level).
    let first_escalation = all
        .iter()
        .find(|d| d.index.kind == DecisionKind::Escalation)
        .map(|d| d.index.id);
    for d in &all {
        let id = d.index.id;
        if d.index.kind == DecisionKind::Escalation && Some(id) != first_escalation {
            continue;
        }
        let r = app
            .post(&format!("/v1/decisions/{id}/replay"))
            .bearer_auth(&auditor)
            .send()
            .await
            .unwrap();
        if d.index.kind == DecisionKind::Release {
            assert_eq!(r.status(), 409, "a release has nothing to replay");
            continue;
        }
        assert_eq!(r.status(), 200);
        let replay: Value = r.json().await.unwrap();
        assert_eq!(replay["identical"], true, "decision {id}: {replay}");
    }
}

#[tokio::test]
async fn old_answers_statuses_and_checks_are_served() {
    let db = fixture();
    let app = TestApp::spawn(&db).await;
    let all = common::stored_decisions(app.store.as_ref(), 0, 10_000).await;
    let operator = app.token(Role::Operator).await;
    // Each section's status inside the window of its first decision, as the
    // service knew it right after that decision.
    for d in all
        .iter()
        .filter(|d| d.index.kind == DecisionKind::Recommendation)
    {
        let section = d.index.section_id.as_deref().unwrap();
        let at = tornado_guard::audit::record_time(d.index.window_start.unwrap());
        let as_of = tornado_guard::audit::record_time(d.index.created_at);
        let status = get(
            &app,
            &operator,
            &format!("/v1/sections/{section}/status?at={at}&as_of={as_of}"),
        )
        .await;
        let covering = status["covering"].as_array().unwrap();
        assert!(
            covering
                .iter()
                .any(|c| c["decision_id"] == d.index.id.to_string()),
            "{status}"
        );
    }
    let page = get(&app, &operator, "/v1/decisions?limit=500").await;
    assert_eq!(page["decisions"].as_array().unwrap().len(), all.len());
    // The dynamic check of the old database, and its escalation.
    let escalation = all
        .iter()
        .find(|d| d.index.kind == DecisionKind::Escalation)
        .unwrap();
    let record = escalation.read().unwrap();
    let tornado_guard::audit::record::RecordBody::Escalation {
        dynamic_check_id, ..
    } = record.body
    else {
        panic!("not an escalation");
    };
    let check = get(
        &app,
        &operator,
        &format!("/v1/dynamic-checks/{dynamic_check_id}"),
    )
    .await;
    assert_eq!(check["state"], "done");
    assert_eq!(
        check["escalations"][0]["decision_id"],
        escalation.index.id.to_string()
    );
}

/// A retry of an old track is answered from its stored receipt: the same
/// decisions, with their chain hashes.
#[tokio::test]
async fn a_retry_of_an_old_track_gets_the_stored_answer() {
    let db = fixture();
    // The fixture's tracks are in the past: a clock-skew window that admits
    // them, so that the retry reaches the receipt.
    let config = DecisionConfig {
        max_clock_skew_s: 1e9,
        ..DecisionConfig::default()
    };
    let app = TestApp::spawn_deciding(&db, config).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let all = common::stored_decisions(app.store.as_ref(), 0, 10_000).await;
    let first = &all[0];
    let record = first.read().unwrap();
    let track = &record.inputs().unwrap().track;
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(track)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["idempotent-replay"], "true");
    let answer: Value = r.json().await.unwrap();
    let section = answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["decision_id"] == first.index.id.to_string())
        .unwrap();
    assert_eq!(section["audit_hash"], first.hash);
}

/// The status display rows of the old decisions are written when the
/// service migrates (they predate migration 20261219000100), and the
/// one-query status read served from them equals the recomputation
/// (`line_status_recomputed`, the reference) at the window start of each
/// old decision.
#[tokio::test]
async fn old_statuses_are_read_in_one_query_as_recomputed() {
    use tornado_guard::ids::{LineId, SectionId};
    use tornado_guard::service::status::When;
    use tornado_guard::service::status::current_statuses;
    use tornado_guard::service::{Actor, Service};
    let db = fixture();
    let app = TestApp::spawn(&db).await;
    let config = DecisionConfig::default();
    let stale_after_s = config.stale_after_s;
    let service = Service::new(app.store.clone(), config);
    let auditor = Actor {
        token_id: uuid::Uuid::nil(),
        role: Role::Auditor,
        request_id: None,
    };
    let all = common::stored_decisions(app.store.as_ref(), 0, 10_000).await;
    let mut times: Vec<_> = all
        .iter()
        .filter(|d| d.index.kind != DecisionKind::Release)
        .map(|d| {
            (
                d.index.line_id.clone().unwrap(),
                d.index.window_start.unwrap(),
            )
        })
        .collect();
    times.dedup();
    assert!(!times.is_empty());
    for (line, at) in times.into_iter().take(20) {
        let line = LineId::from(line.as_str());
        let when = When::new(Some(at), None);
        let reference = service
            .line_status_recomputed(&auditor, &line, when)
            .await
            .unwrap()
            .sections;
        let sections: Vec<SectionId> = reference.iter().map(|s| s.section_id.clone()).collect();
        let mut fast = current_statuses(app.store.as_ref(), &sections, &line, at, stale_after_s)
            .await
            .unwrap()
            .expect("served from the display rows written at migrate");
        // The stale tracks' ages are taken at "now", which moves between
        // the reads: equal within a minute, then set aside.
        for (s, r) in fast.iter_mut().zip(&reference) {
            for (t, u) in s.stale_tracks.iter_mut().zip(&r.stale_tracks) {
                assert!((t.age_s - u.age_s).abs() < 60.0);
                t.age_s = u.age_s;
            }
        }
        assert_eq!(fast, reference, "line {line} at {at}");
        assert!(reference.iter().any(|s| !s.covering.is_empty()));
    }
}
