//! Test harness: the real service on port 0 over a fresh SQLite file or a
//! fresh PostgreSQL database (created per test, dropped afterwards).
//!
//! PostgreSQL tests run when `TEST_POSTGRES_URL` names a server
//! (e.g. `postgres://postgres@127.0.0.1:5432/postgres`); otherwise they say
//! they are skipped. Under CI (`CI` set) a missing URL is a failure.
#![allow(dead_code)]

pub mod child;
pub mod dynamic;

use std::net::SocketAddr;
use std::sync::Arc;
use tokio::sync::oneshot;
use tornado_guard::access::Role;
use tornado_guard::audit::DecisionRecord;
use tornado_guard::config::ServiceConfig;
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::store::{self, Store};

/// Which database a test runs on.
pub enum TestDb {
    Sqlite {
        _dir: tempfile::TempDir,
        url: String,
    },
    Postgres {
        admin_url: String,
        name: String,
        url: String,
    },
}

impl TestDb {
    pub fn sqlite() -> TestDb {
        let dir = tempfile::tempdir().expect("temp dir");
        let url = format!("sqlite:{}", dir.path().join("test.db").display());
        TestDb::Sqlite { _dir: dir, url }
    }

    /// A SQLite database holding a copy of `file` (a database file,
    /// gzip-compressed), in a temporary directory.
    pub fn sqlite_from_gzip(file: &std::path::Path) -> TestDb {
        use std::io::Read;
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("test.db");
        let mut bytes = Vec::new();
        flate2::read::GzDecoder::new(std::fs::File::open(file).expect("open the database file"))
            .read_to_end(&mut bytes)
            .expect("a gzip file");
        std::fs::write(&path, bytes).expect("write the database copy");
        let url = format!("sqlite:{}", path.display());
        TestDb::Sqlite { _dir: dir, url }
    }

    /// A fresh PostgreSQL database, or None (with a notice) when none is configured.
    pub async fn postgres() -> Option<TestDb> {
        let Ok(admin_url) = std::env::var("TEST_POSTGRES_URL") else {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI is set but TEST_POSTGRES_URL is not: PostgreSQL tests must run in CI"
            );
            eprintln!("SKIPPED: PostgreSQL test (set TEST_POSTGRES_URL to run it)");
            return None;
        };
        let name = format!("tg_test_{}", uuid::Uuid::new_v4().simple());
        let mut conn = connect_admin(&admin_url).await;
        sqlx::query(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
            .execute(&mut conn)
            .await
            .expect("create test database");
        let url = replace_db(&admin_url, &name);
        Some(TestDb::Postgres {
            admin_url,
            name,
            url,
        })
    }

    pub fn url(&self) -> &str {
        match self {
            TestDb::Sqlite { url, .. } | TestDb::Postgres { url, .. } => url,
        }
    }

    /// Drop a PostgreSQL test database now (terminating its connections).
    pub async fn drop_now(&self) {
        if let TestDb::Postgres {
            admin_url, name, ..
        } = self
        {
            drop_database(admin_url, name).await;
        }
    }
}

impl Drop for TestDb {
    fn drop(&mut self) {
        if let TestDb::Postgres {
            admin_url, name, ..
        } = self
        {
            let (admin_url, name) = (admin_url.clone(), name.clone());
            // Drop runs inside the test's runtime: use a thread with its own.
            let _ = std::thread::spawn(move || {
                tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()
                    .expect("runtime")
                    .block_on(drop_database(&admin_url, &name));
            })
            .join();
        }
    }
}

async fn connect_admin(admin_url: &str) -> sqlx::PgConnection {
    use sqlx::Connection;
    sqlx::PgConnection::connect(admin_url)
        .await
        .expect("connect to TEST_POSTGRES_URL")
}

async fn drop_database(admin_url: &str, name: &str) {
    let mut conn = connect_admin(admin_url).await;
    let _ = sqlx::query(sqlx::AssertSqlSafe(format!(
        "DROP DATABASE IF EXISTS {name} WITH (FORCE)"
    )))
    .execute(&mut conn)
    .await;
}

fn replace_db(url: &str, db: &str) -> String {
    let mut u = url::Url::parse(url).expect("TEST_POSTGRES_URL is a URL");
    u.set_path(db);
    u.to_string()
}

/// A running service.
pub struct TestApp {
    pub addr: SocketAddr,
    pub store: Arc<dyn Store>,
    pub client: reqwest::Client,
    shutdown: Option<oneshot::Sender<()>>,
    server: Option<tokio::task::JoinHandle<()>>,
}

impl TestApp {
    /// Start the service on `db` with the default configuration.
    pub async fn spawn(db: &TestDb) -> TestApp {
        Self::spawn_with(db, ServiceConfig::default(), |r| r).await
    }

    /// Start the service with a configuration and a hook on the router.
    pub async fn spawn_with(
        db: &TestDb,
        config: ServiceConfig,
        extend: impl FnOnce(axum::Router) -> axum::Router,
    ) -> TestApp {
        Self::spawn_full(db, config, Default::default(), extend, |_| ()).await
    }

    /// Start the service on `addr`: again where a stopped one listened, so
    /// that its clients (a browser page) reconnect to it.
    pub async fn spawn_at(db: &TestDb, config: ServiceConfig, addr: SocketAddr) -> TestApp {
        Self::launch(db, config, Default::default(), |r| r, |_| (), addr).await
    }

    /// Start the service with a decision-layer configuration.
    pub async fn spawn_deciding(db: &TestDb, decisions: DecisionConfig) -> TestApp {
        Self::spawn_full(db, ServiceConfig::default(), decisions, |r| r, |_| ()).await
    }

    /// Start the service with its risk-run worker (as `serve` does), which
    /// stops with the test's runtime.
    pub async fn spawn_with_risk_worker(db: &TestDb, config: ServiceConfig) -> TestApp {
        Self::spawn_full(
            db,
            config,
            Default::default(),
            |r| r,
            |state| {
                tornado_guard::service::risk_runs::worker::spawn_risk_worker(state.service.clone());
            },
        )
        .await
    }

    async fn spawn_full(
        db: &TestDb,
        config: ServiceConfig,
        decisions: DecisionConfig,
        extend: impl FnOnce(axum::Router) -> axum::Router,
        start: impl FnOnce(&tornado_guard::api::state::AppState),
    ) -> TestApp {
        let any_port = SocketAddr::from(([127, 0, 0, 1], 0));
        Self::launch(db, config, decisions, extend, start, any_port).await
    }

    /// Start the service on `addr`; `start` runs on its state before it
    /// listens (a background worker, as `serve` starts it).
    async fn launch(
        db: &TestDb,
        config: ServiceConfig,
        decisions: DecisionConfig,
        extend: impl FnOnce(axum::Router) -> axum::Router,
        start: impl FnOnce(&tornado_guard::api::state::AppState),
        addr: SocketAddr,
    ) -> TestApp {
        let store = store::connect(db.url()).await.expect("connect");
        store.migrate().await.expect("migrate");
        let grace = config.shutdown_grace();
        let state =
            tornado_guard::server::state_for(store.clone(), config, decisions).expect("state");
        start(&state);
        let router = extend(tornado_guard::server::app(state));
        let listener = tokio::net::TcpListener::bind(addr).await.unwrap();
        let addr = listener.local_addr().unwrap();
        let (tx, rx) = oneshot::channel::<()>();
        let server = tokio::spawn(async move {
            tornado_guard::server::serve(listener, router, grace, async {
                let _ = rx.await;
            })
            .await
            .expect("server runs");
        });
        TestApp {
            addr,
            store,
            client: reqwest::Client::new(),
            shutdown: Some(tx),
            server: Some(server),
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("http://{}{}", self.addr, path)
    }

    /// A new token with `role`, stored as the CLI would.
    pub async fn token(&self, role: Role) -> String {
        let (record, token) = store::new_token(&format!("test {role}"), role);
        self.store
            .insert_token(&record)
            .await
            .expect("insert token");
        token
    }

    pub fn get(&self, path: &str) -> reqwest::RequestBuilder {
        self.client.get(self.url(path))
    }

    pub fn post(&self, path: &str) -> reqwest::RequestBuilder {
        self.client.post(self.url(path))
    }

    /// Begin graceful shutdown and wait for the server to stop.
    pub async fn shutdown(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(server) = self.server.take() {
            server.await.expect("server task");
        }
    }
}

/// The committed OpenAPI document.
pub fn committed_openapi() -> serde_json::Value {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json"))
            .expect("openapi/openapi.json is committed");
    serde_json::from_str(&text).expect("openapi/openapi.json is JSON")
}

/// Assert that the contract declares `status` for `method path` (path as a
/// template, e.g. `/v1/sections/{id}`), and, for errors, problem+json.
pub fn assert_declared(method: &str, path: &str, status: u16, content_type: Option<&str>) {
    let doc = committed_openapi();
    let op = &doc["paths"][path][method.to_ascii_lowercase()];
    assert!(op.is_object(), "OpenAPI declares no {method} {path}");
    let response = &op["responses"][status.to_string()];
    assert!(
        response.is_object(),
        "OpenAPI declares no {status} for {method} {path}"
    );
    if let Some(ct) = content_type {
        let media = ct.split(';').next().unwrap().trim();
        let declared = response["content"]
            .as_object()
            .map(|c| {
                c.keys()
                    .any(|k| k.split(';').next().unwrap().trim() == media)
            })
            .unwrap_or(false);
        assert!(
            declared,
            "{method} {path} {status} does not declare {media}"
        );
    }
}

/// Run an async test body on SQLite and, when configured, PostgreSQL.
#[macro_export]
macro_rules! on_both_backends {
    ($($name:ident),* $(,)?) => {
        $(
            mod $name {
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                async fn sqlite() {
                    let db = $crate::common::TestDb::sqlite();
                    super::$name(&db).await;
                }
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                async fn postgres() {
                    if let Some(db) = $crate::common::TestDb::postgres().await {
                        super::$name(&db).await;
                    }
                }
            }
        )*
    };
}

/// Run SQL on the test database behind the service's back (tampering tests).
pub async fn raw_execute(db: &TestDb, sql: &str) -> Result<u64, sqlx::Error> {
    use sqlx::Connection;
    let sql = sqlx::AssertSqlSafe(sql.to_string());
    match db {
        TestDb::Sqlite { url, .. } => {
            let mut c = sqlx::SqliteConnection::connect(url).await?;
            Ok(sqlx::raw_sql(sql).execute(&mut c).await?.rows_affected())
        }
        TestDb::Postgres { url, .. } => {
            let mut c = sqlx::PgConnection::connect(url).await?;
            Ok(sqlx::raw_sql(sql).execute(&mut c).await?.rows_affected())
        }
    }
}

/// A recommendation for `section` stating `recommendation` (`STOP`,
/// `CONTINUE`, or `RESTRICT` at 45 km/h), about radar `R1`, vortex `V1`
/// observed at 2026-12-13T10:00:00Z, window 10:00:00Z–10:47:00Z, created
/// at 10:00:01Z on line `test`, with a new id: the golden recommendation of
/// `tests/golden/records/` (a real one) with that envelope.
pub fn decision_record(section: &str, recommendation: &str) -> DecisionRecord {
    use tornado_guard::audit::record::Verdict;
    use tornado_guard::ops::evaluate::Recommendation;
    let mut r = DecisionRecord::from_stored(GOLDEN_RECOMMENDATION.trim_end()).unwrap();
    r.id = uuid::Uuid::new_v4();
    r.subject.section_id = Some(section.into());
    r.subject.line_id = Some("test".into());
    r.subject.radar_id = Some("R1".into());
    r.subject.vortex_id = Some("V1".into());
    r.subject.observed_at = Some(time::macros::datetime!(2026-12-13 10:00 UTC));
    r.window_start = Some(time::macros::datetime!(2026-12-13 10:00 UTC));
    r.window_end = Some(time::macros::datetime!(2026-12-13 10:47 UTC));
    r.created_at = time::macros::datetime!(2026-12-13 10:00:01 UTC);
    r.verdict = Verdict::Recommends(match recommendation {
        "STOP" => Recommendation::Stop,
        "CONTINUE" => Recommendation::Continue,
        "RESTRICT" => Recommendation::Restrict { speed_kmh: 45.0 },
        other => panic!("not a recommendation: {other}"),
    });
    r
}

/// The release of `target` (as if its chain hash were 64 × `a`).
pub fn release_record(target: &DecisionRecord) -> DecisionRecord {
    DecisionRecord::release(
        uuid::Uuid::new_v4(),
        target,
        &"a".repeat(64),
        "test release",
        tornado_guard::audit::record::Author::Token {
            token_id: uuid::Uuid::nil(),
            role: Role::Dispatcher,
        },
        None,
        target.created_at,
    )
}

/// The canonical JSON of a recommendation the service wrote before the
/// record had a type (`tests/golden/records/README.md`).
pub const GOLDEN_RECOMMENDATION: &str = include_str!("../golden/records/recommendation.json");

/// Load the shipped rolling stock and sample line as an administrator.
pub async fn load_sample_data(app: &TestApp) {
    use serde_json::Value;
    let admin = app.token(Role::Admin).await;
    for (id, text) in [
        (
            "commuter-lead-car",
            include_str!("../../data/rolling-stock/commuter-lead-car.json"),
        ),
        (
            "shinkansen-car",
            include_str!("../../data/rolling-stock/shinkansen-car.json"),
        ),
    ] {
        let body: Value = serde_json::from_str(text).unwrap();
        let r = app
            .client
            .put(app.url(&format!("/v1/rolling-stock/{id}")))
            .bearer_auth(&admin)
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201);
    }
    let line: Value =
        serde_json::from_str(include_str!("../../data/lines/coastal-line.json")).unwrap();
    let r = app
        .client
        .put(app.url("/v1/lines/coastal"))
        .bearer_auth(&admin)
        .json(&line)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
}

/// A shipped track moved in time so that it was observed `ago_s` seconds
/// ago (its path moves with it).
pub fn track_now(text: &str, ago_s: i64) -> serde_json::Value {
    use time::OffsetDateTime;
    use time::format_description::well_known::Rfc3339;
    let mut t: serde_json::Value = serde_json::from_str(text).unwrap();
    let parse =
        |v: &serde_json::Value| OffsetDateTime::parse(v.as_str().unwrap(), &Rfc3339).unwrap();
    let now =
        OffsetDateTime::now_utc().replace_millisecond(0).unwrap() - time::Duration::seconds(ago_s);
    let shift = now - parse(&t["observed_at"]);
    t["observed_at"] = serde_json::json!(now.format(&Rfc3339).unwrap());
    if let Some(path) = t.get_mut("path").and_then(serde_json::Value::as_array_mut) {
        for p in path {
            p["at"] = serde_json::json!((parse(&p["at"]) + shift).format(&Rfc3339).unwrap());
        }
    }
    t
}

/// A receipt for a scan of radar `R1`, vortex `V1` as the track use case
/// stores one (a body whose hash is its `body_hash`), with the chain entry
/// that covers it (no decisions).
pub fn receipt_with_entry(
    observed_at: time::OffsetDateTime,
    received_at: time::OffsetDateTime,
) -> (
    tornado_guard::store::TrackReceipt,
    tornado_guard::audit::entry::TrackEntry,
) {
    use tornado_guard::canonical::sha256_hex;
    let body = format!("{{\"observed_at\":\"{observed_at}\"}}");
    let response = format!("{{\"sections\":[],\"received_at\":\"{received_at}\"}}");
    let entry = tornado_guard::audit::entry::TrackEntry {
        id: uuid::Uuid::new_v4(),
        created_at: received_at,
        radar_id: "R1".into(),
        vortex_id: "V1".into(),
        observed_at,
        track_hash: sha256_hex(&body),
        response_hash: sha256_hex(&response),
        decisions: Vec::new(),
        actor: None,
        request_id: None,
        backfilled: false,
    };
    let receipt = tornado_guard::store::TrackReceipt {
        radar_id: "R1".into(),
        vortex_id: "V1".into(),
        observed_at,
        body_hash: sha256_hex(&body),
        body,
        response,
        received_at,
    };
    (receipt, entry)
}

/// Up to `limit` chain entries after `after` that are decisions, in chain
/// order (the chain also holds track and master-data entries).
pub async fn stored_decisions(
    store: &dyn tornado_guard::store::Store,
    after: i64,
    limit: i64,
) -> Vec<tornado_guard::audit::StoredDecision> {
    let entries = store.entries_after(after, limit).await.unwrap();
    entries
        .into_iter()
        .filter_map(|e| e.into_decision())
        .collect()
}
