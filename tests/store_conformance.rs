//! The same storage scenarios against both backends.

mod common;

use common::TestDb;
use std::collections::BTreeSet;
use tornado_guard::access::{Role, hash_token};
use tornado_guard::store::{self, StoreError, new_token, now_utc_millis};

on_both_backends!(
    migrations_apply_once_and_are_current,
    tokens_round_trip,
    duplicate_token_hash_conflicts,
    dynamic_checks_are_written_then_updated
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
