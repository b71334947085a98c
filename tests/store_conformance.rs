//! The same storage scenarios against both backends.

mod common;

use common::TestDb;
use std::collections::BTreeSet;
use tornado_guard::access::{Role, hash_token};
use tornado_guard::store::{
    self, MasterKind, MasterVersion, MasterWrite, Store, StoreError, new_token, now_utc_millis,
};

on_both_backends!(
    migrations_apply_once_and_are_current,
    tokens_round_trip,
    duplicate_token_hash_conflicts,
    dynamic_checks_are_written_then_updated,
    current_master_versions_name_the_newest_of_each,
    releases_of_finds_the_releases_of_any_of_the_ids
);

async fn dynamic_checks_are_written_then_updated(db: &TestDb) {
    let s = store::connect(db.url()).await.unwrap();
    s.migrate().await.unwrap();
    let now = now_utc_millis();
    let mut row = store::DynamicCheckRow {
        id: uuid::Uuid::new_v4(),
        radar_id: "R".into(),
        vortex_id: "V".into(),
        observed_at: now - time::Duration::seconds(3),
        state: "queued".into(),
        created_at: now,
        updated_at: now,
        deadline: now + time::Duration::seconds(600),
        report: "{}".into(),
    };
    assert_eq!(s.dynamic_check(row.id).await.unwrap(), None);
    s.put_dynamic_check(&row).await.unwrap();
    assert_eq!(s.dynamic_check(row.id).await.unwrap().as_ref(), Some(&row));
    // An update replaces state, time and report; identity and deadline stay.
    let first = row.clone();
    row.state = "done".into();
    row.updated_at = now + time::Duration::seconds(5);
    row.report = r#"{"sections_total":1}"#.into();
    row.deadline = now;
    s.put_dynamic_check(&row).await.unwrap();
    let stored = s.dynamic_check(row.id).await.unwrap().unwrap();
    assert_eq!(stored.state, "done");
    assert_eq!(stored.updated_at, row.updated_at);
    assert_eq!(stored.report, row.report);
    assert_eq!(stored.deadline, first.deadline);
    assert_eq!(stored.created_at, first.created_at);
    // Unknown states are refused by the schema.
    row.state = "maybe".into();
    assert!(s.put_dynamic_check(&row).await.is_err());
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
    let release = |target: &serde_json::Value| {
        let mut r = common::decision_record("S1", "RELEASE");
        r["kind"] = "release".into();
        r["amends"] = target["id"].clone();
        r["window_start"] = serde_json::Value::Null;
        r["window_end"] = serde_json::Value::Null;
        r
    };
    let stored = s
        .append_decisions(&[a.clone(), b.clone(), release(&a)], None)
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
