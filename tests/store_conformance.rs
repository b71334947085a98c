//! The same storage scenarios against both backends.

mod common;

use common::TestDb;
use sqlx::Connection;
use sqlx::migrate::Migrator;
use sqlx::sqlite::SqliteConnectOptions;
use std::collections::BTreeSet;
use std::str::FromStr;
use tornado_guard::access::{Role, hash_token};
use tornado_guard::audit::{GENESIS_HASH, link_hash_canonical, verify_links};
use tornado_guard::canonical::sha256_hex;
use tornado_guard::store::{
    self, DecisionFilter, DynamicCheckState, MasterKind, MasterVersion, MasterWrite, Store,
    StoreError, new_token, now_utc_millis,
};

on_both_backends!(
    migrations_apply_once_and_are_current,
    tokens_round_trip,
    duplicate_token_hash_conflicts,
    dynamic_checks_are_written_then_updated,
    current_master_versions_name_the_newest_of_each,
    releases_of_finds_the_releases_of_any_of_the_ids,
    times_compare_as_instants
);

/// Every change of a dynamic check is a compare-and-set on its stored
/// state (issue 13: a late runner overwrote "failed"): queued → running →
/// done | failed; a final state never changes, by the store (false, nothing
/// written) or by SQL (the trigger of migration 20261219000200); the lease
/// is renewed only while the check is live; an escalation of an ended
/// check is refused and nothing is appended.
async fn dynamic_checks_are_written_then_updated(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    let now = now_utc_millis();
    let row = store::DynamicCheckRow {
        id: uuid::Uuid::new_v4(),
        radar_id: "R".into(),
        vortex_id: "V".into(),
        observed_at: now - time::Duration::seconds(3),
        state: DynamicCheckState::Queued,
        created_at: now,
        updated_at: now,
        deadline: now + time::Duration::seconds(600),
        lease_until: Some(now + time::Duration::seconds(30)),
        report: "{}".into(),
    };
    assert_eq!(s.dynamic_check(row.id).await.unwrap(), None);
    s.insert_dynamic_check(&row).await.unwrap();
    assert_eq!(s.dynamic_check(row.id).await.unwrap().as_ref(), Some(&row));
    assert!(
        s.insert_dynamic_check(&row).await.is_err(),
        "never replaced"
    );
    let lease = now + time::Duration::seconds(40);
    let step = |state, secs, report: &str| store::DynamicCheckRow {
        state,
        updated_at: now + time::Duration::seconds(secs),
        report: report.into(),
        lease_until: Some(lease),
        ..row.clone()
    };
    // The step's event is appended in the step's transaction: with the
    // stored step, never with a refused one.
    let event = |row: &store::DynamicCheckRow| store::NewEvent {
        event_type: store::EventType::DynamicCheckProgress,
        effective_at: row.updated_at,
        recorded_at: row.updated_at,
        line_id: None,
        section_id: None,
        dedupe_key: None,
        payload: "{}".into(),
    };
    let events_before = s.last_event_id().await.unwrap();
    let running = step(DynamicCheckState::Running, 1, r#"{"sections_total":1}"#);
    assert!(
        s.advance_dynamic_check(&running, DynamicCheckState::Queued, Some(&event(&running)))
            .await
            .unwrap()
    );
    // A writer that still believes the check queued loses.
    let refused = step(DynamicCheckState::Refused, 2, "{}");
    assert!(
        !s.advance_dynamic_check(&refused, DynamicCheckState::Queued, Some(&event(&refused)))
            .await
            .unwrap()
    );
    let appended = s
        .events_after(events_before, &store::EventFilter::default(), 10)
        .await
        .unwrap();
    assert_eq!(appended.len(), 1, "one event, the stored step's");
    assert_eq!(appended[0].event.effective_at, running.updated_at);
    assert!(s.renew_dynamic_check_lease(row.id, lease).await.unwrap());
    let stored = s.dynamic_check(row.id).await.unwrap().unwrap();
    assert_eq!(stored.state, DynamicCheckState::Running);
    assert_eq!(stored.updated_at, running.updated_at);
    assert_eq!(stored.report, running.report);
    assert_eq!(stored.lease_until, Some(lease));
    assert_eq!(
        (stored.deadline, stored.created_at),
        (row.deadline, row.created_at)
    );

    let failed = step(DynamicCheckState::Failed, 3, r#"{"error":"failed"}"#);
    assert!(
        s.advance_dynamic_check(&failed, DynamicCheckState::Running, None)
            .await
            .unwrap()
    );
    // Failed is final: a late runner's progress, end or lease is refused.
    for late in [DynamicCheckState::Running, DynamicCheckState::Done] {
        let late = step(late, 4, r#"{"late":true}"#);
        assert!(
            !s.advance_dynamic_check(&late, DynamicCheckState::Running, None)
                .await
                .unwrap()
        );
    }
    assert!(!s.renew_dynamic_check_lease(row.id, lease).await.unwrap());
    let done = step(DynamicCheckState::Done, 4, "{}");
    assert!(
        s.advance_dynamic_check(&done, DynamicCheckState::Failed, None)
            .await
            .is_err(),
        "a transition out of a final state is not even tried"
    );
    // A claim of an ended check is refused, and appends no event with it.
    let events_before = s.last_event_id().await.unwrap();
    assert!(
        !s.claim_dynamic_check(&done, &stored, Some(&event(&done)))
            .await
            .unwrap()
    );
    assert_eq!(s.last_event_id().await.unwrap(), events_before);
    let escalation = common::decision_record("S1", "STOP");
    let appended = s.append_escalation(&escalation, row.id, now).await.unwrap();
    assert!(
        appended.is_none(),
        "the escalation of an ended check is refused"
    );
    assert!(
        s.decision(escalation.id).await.unwrap().is_none(),
        "nothing appended"
    );
    assert_eq!(
        s.dynamic_check(row.id).await.unwrap().unwrap(),
        failed.clone()
    );
    // Not by SQL either, and unknown states are refused by the schema.
    let sql = "UPDATE dynamic_checks SET state = 'done'";
    assert!(
        common::raw_execute(db, sql).await.is_err(),
        "final by trigger"
    );
    assert_eq!(s.dynamic_check(row.id).await.unwrap().unwrap(), failed);
    let other = store::DynamicCheckRow {
        id: uuid::Uuid::new_v4(),
        ..row.clone()
    };
    s.insert_dynamic_check(&other).await.unwrap();
    let unknown = "UPDATE dynamic_checks SET state = 'maybe' WHERE state = 'queued'";
    assert!(common::raw_execute(db, unknown).await.is_err());
    // A live check's escalation is appended.
    let appended = s
        .append_escalation(&escalation, other.id, now)
        .await
        .unwrap();
    assert_eq!(appended.unwrap().index.id, escalation.id);
}

async fn migrations_apply_once_and_are_current(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    let before = s.migration_state().await.unwrap();
    assert!(before.applied.is_empty());
    assert!(!before.is_current());
    s.migrate().await.unwrap();
    s.migrate().await.unwrap();
    let after = s.migration_state().await.unwrap();
    assert!(after.is_current(), "{after:?}");
    assert_eq!(after.applied, after.known);
}

async fn tokens_round_trip(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    let (record, token) = new_token("conformance", Role::Auditor);
    s.insert_token(&record).await.unwrap();
    let found = s.token_by_hash(&hash_token(&token)).await.unwrap().unwrap();
    assert_eq!(found, record, "stored exactly, timestamps included");
    assert!(
        s.token_by_hash(&hash_token("other"))
            .await
            .unwrap()
            .is_none()
    );
    assert_eq!(s.list_tokens().await.unwrap(), vec![record.clone()]);
    let at = now_utc_millis();
    assert!(s.revoke_token(record.id, at).await.unwrap());
    assert!(
        !s.revoke_token(record.id, at).await.unwrap(),
        "revoking twice does nothing"
    );
    let revoked = s.token_by_hash(&record.token_hash).await.unwrap().unwrap();
    assert_eq!(revoked.revoked_at, Some(at));
}

async fn duplicate_token_hash_conflicts(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    let (a, _) = new_token("a", Role::Admin);
    s.insert_token(&a).await.unwrap();
    let mut b = new_token("b", Role::Admin).0;
    b.token_hash = a.token_hash.clone();
    assert!(matches!(
        s.insert_token(&b).await,
        Err(StoreError::Conflict(_))
    ));
}

/// Store version `n` of a document whose body is `{"n": n}`; its hash.
async fn put(s: &dyn Store, kind: MasterKind, id: &str, n: i64, expected: Option<&str>) -> String {
    let body = format!("{{\"n\":{n}}}");
    let hash = tornado_guard::canonical::sha256_hex(&body);
    s.put_master(&MasterWrite {
        kind,
        id,
        body: &body,
        content_hash: &hash,
        expected_hash: expected,
        section_ids: &[],
        created_at: now_utc_millis(),
        created_by: uuid::Uuid::new_v4(),
    })
    .await
    .unwrap();
    hash
}

/// The newest version of every document of both kinds, without bodies,
/// sorted by kind then id bytewise (upper case before lower, `-` before
/// letters), whatever the database's collation.
async fn current_master_versions_name_the_newest_of_each(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    assert!(s.current_master_versions().await.unwrap().is_empty());
    let b1 = put(s.as_ref(), MasterKind::Line, "b", 1, None).await;
    let b2 = put(s.as_ref(), MasterKind::Line, "b", 2, Some(&b1)).await;
    let a1 = put(s.as_ref(), MasterKind::Line, "a-x", 1, None).await;
    let upper = put(s.as_ref(), MasterKind::Line, "Z", 1, None).await;
    let stock = put(s.as_ref(), MasterKind::RollingStock, "a", 1, None).await;
    let v = |kind, id: &str, version, hash: &str| MasterVersion {
        kind,
        id: id.into(),
        version,
        content_hash: hash.into(),
    };
    assert_eq!(
        s.current_master_versions().await.unwrap(),
        vec![
            v(MasterKind::Line, "Z", 1, &upper),
            v(MasterKind::Line, "a-x", 1, &a1),
            v(MasterKind::Line, "b", 2, &b2),
            v(MasterKind::RollingStock, "a", 1, &stock),
        ]
    );
    // The same as the current records' versions.
    let lines = s.list_current_master(MasterKind::Line).await.unwrap();
    let b = lines.iter().find(|r| r.id == "b").unwrap();
    assert_eq!((b.version, b.content_hash.as_str()), (2, b2.as_str()));
}

/// The releases among many decisions in one query, in chain order.
async fn releases_of_finds_the_releases_of_any_of_the_ids(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    let (a, b) = (
        common::decision_record("S1", "STOP"),
        common::decision_record("S2", "STOP"),
    );
    let stored = s
        .append_decisions(&[a.clone(), b.clone(), common::release_record(&a)], None)
        .await
        .unwrap();
    let id = |d: &tornado_guard::audit::StoredDecision| d.index.id;
    assert!(s.releases_of(&[]).await.unwrap().is_empty());
    assert!(s.releases_of(&[id(&stored[1])]).await.unwrap().is_empty());
    let found = s
        .releases_of(&[id(&stored[1]), id(&stored[0])])
        .await
        .unwrap();
    assert_eq!(found, vec![stored[2].clone()]);
    assert_eq!(
        s.release_of(id(&stored[0])).await.unwrap(),
        Some(stored[2].clone())
    );
}

/// A UTC time on 2026-12-13 at `hh:mm:ss` plus `ms` milliseconds.
fn at(hms: (u8, u8, u8), ms: u16) -> time::OffsetDateTime {
    time::macros::datetime!(2026-12-13 00:00 UTC)
        .replace_time(time::Time::from_hms_milli(hms.0, hms.1, hms.2, ms).unwrap())
}

/// Every time comparison of the store (covering windows, the newest scan,
/// the bounds of a decision list, a receipt's identity) is the order of the
/// instants, on times whose RFC 3339 texts differ in width: a whole second
/// (`10:00:00Z`), `.5`, `.12` and `.123`. SQLite compares text; with
/// sqlx's trimmed encoding each assertion below failed (session 5: a window
/// starting on a whole second was not covering half a second later).
async fn times_compare_as_instants(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    let window = |start: time::OffsetDateTime, end: time::OffsetDateTime| {
        let mut r = common::decision_record("S1", "STOP");
        r.window_start = Some(start);
        r.window_end = Some(end);
        r.created_at = end;
        r
    };
    let whole = window(at((10, 0, 0), 0), at((10, 0, 1), 0));
    let short = window(at((10, 0, 2), 0), at((10, 0, 2), 123));
    let stored = s.append_decisions(&[whole, short], None).await.unwrap();
    let covering = |t| {
        let s = s.clone();
        async move {
            let found = s.section_decisions_covering(&"S1".into(), t).await.unwrap();
            found.iter().map(|d| d.seq).collect::<Vec<_>>()
        }
    };
    assert_eq!(covering(at((10, 0, 0), 500)).await, vec![stored[0].seq]);
    assert_eq!(covering(at((10, 0, 1), 0)).await, Vec::<i64>::new());
    assert_eq!(covering(at((10, 0, 2), 120)).await, vec![stored[1].seq]);
    assert_eq!(covering(at((10, 0, 2), 123)).await, Vec::<i64>::new());

    let listed = |from, to| {
        let s = s.clone();
        async move {
            let filter = DecisionFilter {
                from,
                to,
                ..DecisionFilter::default()
            };
            let found = s.list_decisions(&filter, 0, 10).await.unwrap();
            found.iter().map(|d| d.seq).collect::<Vec<_>>()
        }
    };
    let (first, second) = (stored[0].seq, stored[1].seq);
    assert_eq!(
        listed(Some(at((10, 0, 0), 500)), None).await,
        vec![first, second]
    );
    assert_eq!(listed(Some(at((10, 0, 2), 120)), None).await, vec![second]);
    assert_eq!(listed(None, Some(at((10, 0, 1), 500))).await, vec![first]);
    assert_eq!(listed(None, Some(at((10, 0, 2), 120))).await, vec![first]);

    let scans = [
        common::receipt_with_entry(at((10, 0, 0), 0), at((10, 0, 1), 0)),
        common::receipt_with_entry(at((10, 0, 0), 500), at((10, 0, 1), 120)),
        common::receipt_with_entry(at((10, 0, 0), 120), at((10, 0, 1), 500)),
    ];
    for (r, e) in &scans {
        s.append_decisions(&[], Some((r, e))).await.unwrap();
    }
    let newest = |observed_by, received_by| {
        let s = s.clone();
        async move {
            s.newest_scan(&"R1".into(), &"V1".into(), observed_by, received_by)
                .await
                .unwrap()
        }
    };
    assert_eq!(newest(None, None).await, Some(at((10, 0, 0), 500)));
    assert_eq!(
        newest(Some(at((10, 0, 0), 123)), None).await,
        Some(at((10, 0, 0), 120))
    );
    assert_eq!(
        newest(None, Some(at((10, 0, 1), 123))).await,
        Some(at((10, 0, 0), 500))
    );
    assert_eq!(
        newest(None, Some(at((10, 0, 1), 100))).await,
        Some(at((10, 0, 0), 0))
    );
    for (r, _) in &scans {
        let found = s
            .track_receipt(&"R1".into(), &"V1".into(), r.observed_at)
            .await
            .unwrap()
            .unwrap();
        assert_eq!(&found, r);
    }
}

/// The last migration before times were written in one fixed width.
const BEFORE_SORTABLE_TIMES: i64 = 20261213000004;

/// Migration `20261213000005` rewrites the times an earlier SQLite store
/// wrote (sqlx's RFC 3339, trailing zeros trimmed) into the fixed width: every
/// instant is kept, the comparisons are then those of the instants, the audit
/// chain still verifies and the append-only triggers are back.
#[tokio::test]
async fn sqlite_times_written_before_are_rewritten() {
    let db = TestDb::sqlite();
    let mut record = common::decision_record("S1", "STOP");
    record.window_end = Some(at((10, 0, 2), 500));
    {
        let options = SqliteConnectOptions::from_str(db.url())
            .unwrap()
            .create_if_missing(true);
        let pool = sqlx::SqlitePool::connect_with(options).await.unwrap();
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/migrations/sqlite");
        let migrator = Migrator::new(std::path::Path::new(dir)).await.unwrap();
        migrator.run_to(BEFORE_SORTABLE_TIMES, &pool).await.unwrap();
        let hash = link_hash_canonical(1, GENESIS_HASH, &record.canonical());
        sqlx::query(
            "INSERT INTO decisions (seq, id, kind, section_id, line_id, radar_id, vortex_id, observed_at, \
             recommendation, speed_kmh, window_start, window_end, amends, created_at, record, prev_hash, hash) \
             VALUES (1, ?, 'recommendation', 'S1', 'test', 'R1', 'V1', '2026-12-13T10:00:00Z', 'STOP', NULL, \
             '2026-12-13T10:00:00Z', '2026-12-13T10:00:02.5Z', NULL, '2026-12-13T10:00:01Z', ?, ?, ?)",
        )
        .bind(record.id.to_string())
        .bind(record.canonical())
        .bind(GENESIS_HASH)
        .bind(hash)
        .execute(&pool)
        .await
        .unwrap();
        sqlx::query(
            "INSERT INTO vortex_tracks (radar_id, vortex_id, observed_at, body_hash, body, response, received_at) VALUES \
             ('R1', 'V1', '2026-12-13T10:00:00Z', ?, '{\"n\":0}', '{}', '2026-12-13T10:00:01Z'), \
             ('R1', 'V1', '2026-12-13T10:00:00.5Z', ?, '{\"n\":1}', '{}', '2026-12-13T10:00:01.12Z')",
        )
        .bind(sha256_hex("{\"n\":0}"))
        .bind(sha256_hex("{\"n\":1}"))
        .execute(&pool)
        .await
        .unwrap();
        pool.close().await;
    }
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    assert!(s.migration_state().await.unwrap().is_current());

    let covering = s
        .section_decisions_covering(&"S1".into(), at((10, 0, 0), 500))
        .await
        .unwrap();
    assert_eq!(covering.len(), 1, "a window that began on a whole second");
    assert_eq!(covering[0].index.window_end, Some(at((10, 0, 2), 500)));
    let newest = s
        .newest_scan(&"R1".into(), &"V1".into(), None, None)
        .await
        .unwrap();
    assert_eq!(newest, Some(at((10, 0, 0), 500)));
    let known = s
        .newest_scan(&"R1".into(), &"V1".into(), None, Some(at((10, 0, 1), 100)))
        .await;
    assert_eq!(known.unwrap(), Some(at((10, 0, 0), 0)));
    let receipt = s
        .track_receipt(&"R1".into(), &"V1".into(), at((10, 0, 0), 0))
        .await
        .unwrap();
    assert_eq!(receipt.unwrap().body_hash, sha256_hex("{\"n\":0}"));
    let chain = s.entries_after(0, 10).await.unwrap();
    assert_eq!(
        chain.len(),
        3,
        "the decision and the two receipts' backfilled entries"
    );
    verify_links(&mut (0, GENESIS_HASH.into()), &chain).unwrap();

    let texts = "SELECT observed_at FROM decisions UNION ALL SELECT window_start FROM decisions \
                 UNION ALL SELECT window_end FROM decisions UNION ALL SELECT created_at FROM decisions \
                 UNION ALL SELECT observed_at FROM vortex_tracks UNION ALL SELECT received_at FROM vortex_tracks";
    // A UNION's columns are named after its first SELECT's.
    let texts = format!("SELECT observed_at FROM ({texts}) WHERE observed_at IS NOT NULL");
    let mut c = sqlx::SqliteConnection::connect(db.url()).await.unwrap();
    let texts: Vec<String> = sqlx::query_scalar(sqlx::AssertSqlSafe(texts))
        .fetch_all(&mut c)
        .await
        .unwrap();
    // The decision's four times, the two backfilled track entries'
    // observation and creation times, the receipts' two times each.
    assert_eq!(texts.len(), 4 + 2 * 2 + 2 * 2);
    for t in &texts {
        assert!(t.len() == 30 && t.ends_with('Z'), "not fixed-width: {t}");
    }
    let tamper = common::raw_execute(&db, "UPDATE decisions SET recommendation = 'CONTINUE'");
    assert!(tamper.await.is_err(), "decisions are append-only again");
    let tamper = common::raw_execute(&db, "UPDATE vortex_tracks SET body = '[]'");
    assert!(tamper.await.is_err(), "vortex tracks are append-only again");
}

/// `migrations/sqlite/` and `migrations/postgres/` hold the same versions.
#[test]
fn migration_folders_are_mirrored() {
    let versions = |dir: &str| -> BTreeSet<String> {
        std::fs::read_dir(format!("{}/migrations/{dir}", env!("CARGO_MANIFEST_DIR")))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    };
    let sqlite = versions("sqlite");
    assert!(!sqlite.is_empty());
    assert_eq!(sqlite, versions("postgres"));
}

/// An unsupported URL scheme is refused with a clear message.
#[tokio::test]
async fn unknown_scheme_is_refused() {
    let err = store::connect("mysql://x@y/z").await.err().unwrap();
    assert!(err.to_string().contains("unsupported database URL scheme"));
}
