//! The decision chain on both backends: appends link up, the tables are
//! append-only at the database level, tampering behind the service's back is
//! found at its link, concurrent appenders never fork the chain.

mod common;

use common::{TestApp, TestDb, assert_declared, decision_record, raw_execute};
use serde_json::Value;
use tornado_guard::access::Role;
use tornado_guard::audit::{DecisionRecord, GENESIS_HASH, VerdictName};
use tornado_guard::store;

on_both_backends!(
    appends_link_and_verify,
    database_refuses_changes,
    tampering_is_found,
    concurrent_appends_never_fork
);

async fn appends_link_and_verify(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let auditor = app.token(Role::Auditor).await;
    let r: Value = app
        .get("/v1/audit/verify")
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(r["status"], "intact");
    assert_eq!(r["verified"], 0);
    assert_eq!(r["last_hash"], GENESIS_HASH);

    let first = app
        .store
        .append_decisions(
            &[
                decision_record("S1", "STOP"),
                decision_record("S2", "CONTINUE"),
            ],
            None,
        )
        .await
        .unwrap();
    let second = app
        .store
        .append_decisions(&[decision_record("S1", "RESTRICT")], None)
        .await
        .unwrap();
    assert_eq!(first.iter().map(|d| d.seq).collect::<Vec<_>>(), vec![1, 2]);
    assert_eq!(first[0].prev_hash, GENESIS_HASH);
    assert_eq!(first[1].prev_hash, first[0].hash);
    assert_eq!(second[0].prev_hash, first[1].hash);

    let r = app
        .get("/v1/audit/verify")
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_declared("GET", "/v1/audit/verify", 200, Some("application/json"));
    let r: Value = r.json().await.unwrap();
    assert_eq!(r["status"], "intact");
    assert_eq!(r["verified"], 3);
    assert_eq!(r["last_hash"], second[0].hash);

    // Read one back in full.
    let id = first[0].index.id;
    let r = app
        .get(&format!("/v1/decisions/{id}"))
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let d: Value = r.json().await.unwrap();
    assert_eq!(d["seq"], 1);
    assert_eq!(d["record"]["recommendation"], "STOP");
    assert_eq!(d["record"]["section_id"], "S1");
    assert_eq!(d["record"]["kind"], "recommendation");
    let r = app
        .get(&format!("/v1/decisions/{}", uuid::Uuid::new_v4()))
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
    // Roles: admins do not read the audit chain.
    let admin = app.token(Role::Admin).await;
    assert_eq!(
        app.get("/v1/audit/verify")
            .bearer_auth(&admin)
            .send()
            .await
            .unwrap()
            .status(),
        403
    );
    assert_eq!(
        app.get(&format!("/v1/decisions/{id}"))
            .bearer_auth(&admin)
            .send()
            .await
            .unwrap()
            .status(),
        403
    );
}

async fn database_refuses_changes(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    app.store
        .append_decisions(&[decision_record("S1", "STOP")], None)
        .await
        .unwrap();
    for sql in [
        "UPDATE decisions SET recommendation = 'CONTINUE' WHERE seq = 1",
        "DELETE FROM decisions WHERE seq = 1",
    ] {
        let err = raw_execute(db, sql)
            .await
            .expect_err("the database refuses it");
        assert!(err.to_string().contains("append-only"), "{err}");
    }
    let d = app.store.entries_after(0, 10).await.unwrap();
    assert_eq!(d.len(), 1);
    assert_eq!(d[0].index.recommendation, Some(VerdictName::Stop));
}

async fn tampering_is_found(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let auditor = app.token(Role::Auditor).await;
    let records: Vec<DecisionRecord> = (0..4)
        .map(|i| decision_record(&format!("S{i}"), "STOP"))
        .collect();
    app.store.append_decisions(&records, None).await.unwrap();
    // Behind the service's back: lift the protection and alter link 3.
    let lift = match db {
        TestDb::Sqlite { .. } => "DROP TRIGGER decisions_no_update",
        TestDb::Postgres { .. } => "ALTER TABLE decisions DISABLE TRIGGER decisions_append_only",
    };
    raw_execute(db, lift).await.unwrap();
    let n = raw_execute(
        db,
        "UPDATE decisions SET record = replace(record, 'STOP', 'CONTINUE') WHERE seq = 3",
    )
    .await
    .unwrap();
    assert_eq!(n, 1);
    let r: Value = app
        .get("/v1/audit/verify")
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(r["status"], "broken");
    assert_eq!(r["verified"], 2);
    assert_eq!(r["first_broken"]["seq"], 3);
    // A column changed without the record is found too.
    raw_execute(
        db,
        "UPDATE decisions SET record = replace(record, 'CONTINUE', 'STOP') WHERE seq = 3",
    )
    .await
    .unwrap();
    raw_execute(
        db,
        "UPDATE decisions SET recommendation = 'CONTINUE' WHERE seq = 2",
    )
    .await
    .unwrap();
    let r: Value = app
        .get("/v1/audit/verify")
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(r["first_broken"]["seq"], 2);
    assert!(
        r["first_broken"]["reason"]
            .as_str()
            .unwrap()
            .contains("columns"),
        "{r}"
    );
}

async fn concurrent_appends_never_fork(db: &TestDb) {
    // Two independent stores stand for two service instances.
    let a = store::connect(db.url()).await.unwrap();
    a.migrate().await.unwrap();
    let b = store::connect(db.url()).await.unwrap();
    let task = |s: std::sync::Arc<dyn store::Store>, tag: &'static str| {
        tokio::spawn(async move {
            for i in 0..15 {
                s.append_decisions(
                    &[
                        decision_record(&format!("{tag}{i}"), "STOP"),
                        decision_record(&format!("{tag}{i}b"), "RESTRICT"),
                    ],
                    None,
                )
                .await
                .unwrap();
            }
        })
    };
    let (ra, rb) = tokio::join!(task(a.clone(), "A"), task(b.clone(), "B"));
    ra.unwrap();
    rb.unwrap();
    let all = a.entries_after(0, 1000).await.unwrap();
    assert_eq!(all.len(), 60);
    let mut last = (0, GENESIS_HASH.to_string());
    tornado_guard::audit::verify_links(&mut last, &all).expect("one unbroken chain");
    assert_eq!(last.0, 60);
    let ids: std::collections::BTreeSet<_> = all.iter().map(|d| d.index.id).collect();
    assert_eq!(ids.len(), 60, "no duplicate decisions");
}
