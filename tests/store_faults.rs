//! Storage faults are 503s and log lines, never a crash or a 200 (issue 13,
//! storage and power loss), on both backends.
//!
//! Fault injection that works as root on any filesystem (permission bits do
//! not stop root, and `chattr +i` needs a filesystem that has it):
//!
//! - SQLite, writes refused: the rollback journal's path (`…-journal`) is a
//!   dangling symlink into a directory that does not exist. Reads still
//!   work (a missing journal is not a hot one); every write transaction
//!   must create the journal and fails with `SQLITE_CANTOPEN`.
//! - SQLite, reads refused too: the journal's path is a directory. Every
//!   read checks for a hot journal, finds one it cannot open, and fails.
//! - PostgreSQL, writes refused: `ALTER DATABASE … SET
//!   default_transaction_read_only = on` and the service's sessions ended,
//!   so that its pool reconnects into read-only sessions.
//! - PostgreSQL, reads refused too: `ALTER DATABASE … ALLOW_CONNECTIONS
//!   false` and the sessions ended.

mod common;

use common::child::Child;
use common::{TestApp, TestDb, load_sample_data, track_now};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::time::Duration;
use tornado_guard::access::Role;

/// What a fault takes away.
#[derive(Clone, Copy)]
enum Fault {
    /// Writes fail, reads work.
    Writes,
    /// Reads and writes fail.
    Everything,
}

fn journal_of(url: &str) -> PathBuf {
    PathBuf::from(format!("{}-journal", url.trim_start_matches("sqlite:")))
}

/// Inject `fault` into the test database.
async fn inject(db: &TestDb, fault: Fault) {
    match db {
        TestDb::Sqlite { url, .. } => {
            let journal = journal_of(url);
            let _ = std::fs::remove_file(&journal);
            match fault {
                Fault::Writes => {
                    let nowhere = journal.with_file_name("no-such-directory").join("journal");
                    std::os::unix::fs::symlink(nowhere, &journal).unwrap();
                }
                Fault::Everything => std::fs::create_dir(&journal).unwrap(),
            }
        }
        TestDb::Postgres {
            admin_url, name, ..
        } => {
            let alter = match fault {
                Fault::Writes => {
                    format!("ALTER DATABASE {name} SET default_transaction_read_only = on")
                }
                Fault::Everything => format!("ALTER DATABASE {name} ALLOW_CONNECTIONS false"),
            };
            admin(admin_url, &alter).await;
            end_sessions(admin_url, name).await;
        }
    }
}

/// Undo every fault.
async fn repair(db: &TestDb) {
    match db {
        TestDb::Sqlite { url, .. } => {
            let journal = journal_of(url);
            if journal.is_dir() {
                std::fs::remove_dir(&journal).unwrap();
            } else {
                let _ = std::fs::remove_file(&journal);
            }
        }
        TestDb::Postgres {
            admin_url, name, ..
        } => {
            admin(
                admin_url,
                &format!("ALTER DATABASE {name} ALLOW_CONNECTIONS true"),
            )
            .await;
            admin(
                admin_url,
                &format!("ALTER DATABASE {name} RESET default_transaction_read_only"),
            )
            .await;
            end_sessions(admin_url, name).await;
        }
    }
}

async fn admin(admin_url: &str, sql: &str) {
    use sqlx::Connection;
    let mut c = sqlx::PgConnection::connect(admin_url).await.unwrap();
    sqlx::raw_sql(sqlx::AssertSqlSafe(sql.to_string()))
        .execute(&mut c)
        .await
        .unwrap();
}

async fn end_sessions(admin_url: &str, name: &str) {
    admin(
        admin_url,
        &format!(
            "SELECT pg_terminate_backend(pid) FROM pg_stat_activity \
             WHERE datname = '{name}' AND pid <> pg_backend_pid()"
        ),
    )
    .await;
}

/// The status of `GET path` (with `token`), asserting a 503 is problem+json
/// that says to retry.
async fn status_of(app: &TestApp, path: &str, token: Option<&str>) -> u16 {
    let mut request = app.get(path);
    if let Some(t) = token {
        request = request.bearer_auth(t);
    }
    let r = request.send().await.unwrap();
    let status = r.status().as_u16();
    if status == 503 {
        assert_retry_problem(r).await;
    }
    status
}

async fn assert_retry_problem(r: reqwest::Response) {
    assert_eq!(r.status(), 503);
    assert!(r.headers().contains_key("retry-after"), "{:?}", r.headers());
    assert_eq!(
        r.headers()["content-type"].to_str().unwrap(),
        "application/problem+json"
    );
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["status"], 503);
    assert!(body["detail"].as_str().unwrap().contains("retry"), "{body}");
}

/// Readiness with a pool that may still hold a session from before the
/// fault or the repair: the answer once it settles (PostgreSQL's pool
/// replaces a terminated session on its next use).
async fn settled_readiness(app: &TestApp, want: u16) -> u16 {
    let mut status = 0;
    for _ in 0..20 {
        status = status_of(app, "/readyz", None).await;
        if status == want {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    status
}

on_both_backends!(
    not_ready_while_writes_fail,
    a_write_that_fails_is_a_503_and_stores_nothing,
    a_read_that_fails_is_a_503
);

/// `/readyz` answers 503 while the database answers reads but refuses
/// writes, and 200 again once it takes them.
async fn not_ready_while_writes_fail(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let auditor = app.token(Role::Auditor).await;
    assert_eq!(status_of(&app, "/readyz", None).await, 200);
    inject(db, Fault::Writes).await;
    assert_eq!(settled_readiness(&app, 503).await, 503);
    // Not ready again on every ask, not once.
    for _ in 0..3 {
        assert_eq!(status_of(&app, "/readyz", None).await, 503);
    }
    // Reads still work: the 503 is the write probe's, not a lost database.
    assert_eq!(status_of(&app, "/v1/decisions", Some(&auditor)).await, 200);
    assert_eq!(status_of(&app, "/healthz", None).await, 200);
    repair(db).await;
    assert_eq!(settled_readiness(&app, 200).await, 200);
}

/// A track submitted while writes fail is a 503 problem that says to
/// retry; nothing of it is stored, so the same track later is a new
/// submission (201), not a retry of a stored one.
async fn a_write_that_fails_is_a_503_and_stores_nothing(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let auditor = app.token(Role::Auditor).await;
    let mut track = track_now(include_str!("../data/tracks/crossing-bridge.json"), 5);
    track["vortex_id"] = json!("V-fault");
    inject(db, Fault::Writes).await;
    settled_readiness(&app, 503).await;
    for _ in 0..2 {
        let r = app
            .post("/v1/vortex-tracks")
            .bearer_auth(&dispatcher)
            .json(&track)
            .send()
            .await
            .unwrap();
        assert_retry_problem(r).await;
    }
    repair(db).await;
    assert_eq!(settled_readiness(&app, 200).await, 200);
    let entries = app.store.entries_after(0, 100).await.unwrap();
    let stored: Vec<_> = entries
        .into_iter()
        .filter_map(|e| e.into_decision())
        .collect();
    assert!(stored.is_empty(), "{stored:?}");
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&track)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    assert_eq!(status_of(&app, "/v1/decisions", Some(&auditor)).await, 200);
}

/// A read that fails (the database gone for reads too) is a 503 problem
/// that says to retry, on a query and on readiness; the service answers
/// again once the fault is gone.
async fn a_read_that_fails_is_a_503(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let auditor = app.token(Role::Auditor).await;
    assert_eq!(status_of(&app, "/v1/decisions", Some(&auditor)).await, 200);
    inject(db, Fault::Everything).await;
    assert_eq!(settled_readiness(&app, 503).await, 503);
    for path in [
        "/v1/decisions",
        "/v1/audit/verify",
        "/v1/sections/CL-01/status",
    ] {
        assert_eq!(status_of(&app, path, Some(&auditor)).await, 503, "{path}");
    }
    assert_eq!(status_of(&app, "/healthz", None).await, 200);
    repair(db).await;
    assert_eq!(settled_readiness(&app, 200).await, 200);
    assert_eq!(status_of(&app, "/v1/decisions", Some(&auditor)).await, 200);
}

/// WAL mode kept its index in the `-shm` file mapped into memory, and a
/// fault on that mapping (the file made immutable while the server ran)
/// killed the process with SIGBUS. Now the real binary on SQLite maps none
/// of the database's files: after writes there is no `-shm` or `-wal` file
/// and no mapping of anything in the database's directory. Faults while it
/// runs (writes refused, then reads too) are 503s that say to retry and an
/// ERROR log line; the process stays up and serves again once the fault is
/// gone. The tokens are written by this test's own connection while the
/// server runs: a second process can use the file.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sqlite_server_maps_no_database_file_and_outlives_faults() {
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite:{}", dir.path().join("t.db").display());
    let db = TestDb::Sqlite {
        _dir: tempfile::tempdir().unwrap(),
        url: url.clone(),
    };
    let mut child = Child::start(&url, &[]);
    let store = tornado_guard::store::connect(&url).await.unwrap();
    let (record, admin) = tornado_guard::store::new_token("admin", Role::Admin);
    store.insert_token(&record).await.unwrap();
    let client = reqwest::Client::new();
    let base = child.base.clone();
    let put = |id: &str, body: &str| {
        client
            .put(format!("{base}/v1/rolling-stock/{id}"))
            .bearer_auth(&admin)
            .json(&serde_json::from_str::<Value>(body).unwrap())
            .send()
    };
    let commuter = include_str!("../data/rolling-stock/commuter-lead-car.json");
    let shinkansen = include_str!("../data/rolling-stock/shinkansen-car.json");
    assert_eq!(
        put("commuter-lead-car", commuter).await.unwrap().status(),
        201
    );
    let ready = || client.get(format!("{base}/readyz")).send();
    assert_eq!(ready().await.unwrap().status(), 200);

    for suffix in ["-shm", "-wal"] {
        let f = dir.path().join(format!("t.db{suffix}"));
        assert!(!f.exists(), "{} exists", f.display());
    }
    let maps = std::fs::read_to_string(format!("/proc/{}/maps", child.process.id())).unwrap();
    let here = dir.path().to_str().unwrap();
    let mapped: Vec<&str> = maps.lines().filter(|l| l.contains(here)).collect();
    assert!(mapped.is_empty(), "mapped: {mapped:?}");

    for fault in [Fault::Writes, Fault::Everything] {
        while child.log.try_recv().is_ok() {} // what was logged before the fault
        inject(&db, fault).await;
        assert_retry_problem(ready().await.unwrap()).await;
        let r = put("shinkansen-car", shinkansen).await.unwrap();
        assert_retry_problem(r).await;
        assert!(child.alive(), "the server died");
        let error = child.next_error().expect("an ERROR log line");
        assert!(error["error"].is_string(), "the cause is logged: {error}");
        repair(&db).await;
        assert_eq!(ready().await.unwrap().status(), 200);
    }
    assert_eq!(
        put("shinkansen-car", shinkansen).await.unwrap().status(),
        201
    );
    assert!(child.alive());
}
