//! The service foundation over HTTP, on SQLite and PostgreSQL: health,
//! readiness, auth, problem+json, request ids, the OpenAPI contract,
//! graceful shutdown.

mod common;

use common::{TestApp, TestDb, assert_declared};
use reqwest::StatusCode;
use serde_json::{Value, json};
use tornado_guard::access::Role;
use tornado_guard::config::ServiceConfig;

const PROBLEM: &str = "application/problem+json";

/// Assert a problem+json response with `status`; return its body.
async fn problem(response: reqwest::Response, status: StatusCode) -> Value {
    assert_eq!(response.status(), status);
    let ct = response.headers()["content-type"]
        .to_str()
        .unwrap()
        .to_string();
    assert_eq!(ct, PROBLEM);
    let request_id = response.headers()["x-request-id"]
        .to_str()
        .unwrap()
        .to_string();
    let body: Value = response.json().await.unwrap();
    assert_eq!(body["status"], status.as_u16());
    assert!(body["type"].as_str().unwrap().starts_with("https://"));
    assert!(body["title"].is_string());
    assert_eq!(
        body["request_id"], request_id,
        "problem carries the request id"
    );
    body
}

on_both_backends!(
    health_and_readiness,
    readiness_fails_when_database_is_gone,
    auth_roles,
    problem_json_for_bad_bodies,
    unknown_route_and_wrong_method,
    request_ids,
    metrics_count_requests,
);

async fn health_and_readiness(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let r = app.get("/healthz").send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert_declared("GET", "/healthz", 200, Some("application/json"));
    assert_eq!(r.json::<Value>().await.unwrap()["status"], "ok");
    let r = app.get("/readyz").send().await.unwrap();
    assert_eq!(r.status(), 200);
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["status"], "ready");
    assert_eq!(
        body["migrations"].as_array().unwrap().len(),
        migration_count()
    );
}

fn migration_count() -> usize {
    std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/migrations/sqlite"))
        .unwrap()
        .count()
}

async fn readiness_fails_when_database_is_gone(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    assert_eq!(app.get("/readyz").send().await.unwrap().status(), 200);
    match db {
        TestDb::Postgres { .. } => db.drop_now().await,
        TestDb::Sqlite { .. } => app.store.close().await,
    }
    let body = problem(
        app.get("/readyz").send().await.unwrap(),
        StatusCode::SERVICE_UNAVAILABLE,
    )
    .await;
    assert_declared("GET", "/readyz", 503, Some(PROBLEM));
    // 5xx bodies never carry internals such as SQL or driver messages.
    let text = body.to_string().to_lowercase();
    assert!(!text.contains("sqlx") && !text.contains("pool"), "{text}");
    // Liveness is independent of the database.
    assert_eq!(app.get("/healthz").send().await.unwrap().status(), 200);
}

async fn auth_roles(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    // No token: 401 with WWW-Authenticate.
    let r = app.get("/v1/whoami").send().await.unwrap();
    assert_eq!(
        r.headers()["www-authenticate"],
        "Bearer realm=\"tornado-guard\""
    );
    problem(r, StatusCode::UNAUTHORIZED).await;
    assert_declared("GET", "/v1/whoami", 401, Some(PROBLEM));
    // Unknown token: 401.
    let r = app
        .get("/v1/whoami")
        .bearer_auth("tg_not-a-token")
        .send()
        .await
        .unwrap();
    problem(r, StatusCode::UNAUTHORIZED).await;
    // Wrong scheme: 401.
    let r = app
        .get("/v1/whoami")
        .header("authorization", "Basic dTpw")
        .send()
        .await
        .unwrap();
    problem(r, StatusCode::UNAUTHORIZED).await;
    // Every role authenticates and is told who it is.
    for role in Role::ALL {
        let token = app.token(role).await;
        let r = app
            .get("/v1/whoami")
            .bearer_auth(&token)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        assert_eq!(r.json::<Value>().await.unwrap()["role"], role.as_str());
    }
    // Wrong role: 403; right role: 200.
    let operator = app.token(Role::Operator).await;
    let r = app
        .get("/v1/tokens")
        .bearer_auth(&operator)
        .send()
        .await
        .unwrap();
    let body = problem(r, StatusCode::FORBIDDEN).await;
    assert!(body["detail"].as_str().unwrap().contains("operator"));
    assert_declared("GET", "/v1/tokens", 403, Some(PROBLEM));
    let admin = app.token(Role::Admin).await;
    let r = app
        .get("/v1/tokens")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let listed: Value = r.json().await.unwrap();
    assert!(listed.as_array().unwrap().len() >= 6);
    assert!(
        !listed.to_string().contains(&admin),
        "the token itself is never listed"
    );
    // A token created through the API works; once revoked it does not.
    let r = app
        .post("/v1/tokens")
        .bearer_auth(&admin)
        .json(&json!({"name": "dispatch system A", "role": "dispatcher"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    assert_declared("POST", "/v1/tokens", 201, Some("application/json"));
    let created: Value = r.json().await.unwrap();
    let token = created["token"].as_str().unwrap().to_string();
    let r = app
        .get("/v1/whoami")
        .bearer_auth(&token)
        .send()
        .await
        .unwrap();
    assert_eq!(r.json::<Value>().await.unwrap()["role"], "dispatcher");
    let id = uuid::Uuid::parse_str(created["id"].as_str().unwrap()).unwrap();
    assert!(
        app.store
            .revoke_token(id, tornado_guard::store::now_utc_millis())
            .await
            .unwrap()
    );
    let r = app
        .get("/v1/whoami")
        .bearer_auth(&token)
        .send()
        .await
        .unwrap();
    problem(r, StatusCode::UNAUTHORIZED).await;
    // Health endpoints need no token.
    assert_eq!(app.get("/healthz").send().await.unwrap().status(), 200);
    assert_eq!(app.get("/readyz").send().await.unwrap().status(), 200);
}

async fn problem_json_for_bad_bodies(db: &TestDb) {
    let config = ServiceConfig {
        body_limit_bytes: 2048,
        ..ServiceConfig::default()
    };
    let app = TestApp::spawn_with(db, config, |r| r).await;
    let admin = app.token(Role::Admin).await;
    let before = app.store.list_tokens().await.unwrap().len();
    let post = || app.post("/v1/tokens").bearer_auth(&admin);

    // Malformed JSON: 400.
    let r = post()
        .header("content-type", "application/json")
        .body("{\"name\": ")
        .send()
        .await
        .unwrap();
    problem(r, StatusCode::BAD_REQUEST).await;
    assert_declared("POST", "/v1/tokens", 400, Some(PROBLEM));
    // Wrong content type: 415.
    let r = post()
        .header("content-type", "text/plain")
        .body("{}")
        .send()
        .await
        .unwrap();
    problem(r, StatusCode::UNSUPPORTED_MEDIA_TYPE).await;
    assert_declared("POST", "/v1/tokens", 415, Some(PROBLEM));
    // Unknown field: 422 naming it.
    let r = post()
        .json(&json!({"name": "x", "role": "admin", "rol": 1}))
        .send()
        .await
        .unwrap();
    let body = problem(r, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert!(
        body["errors"][0]["detail"]
            .as_str()
            .unwrap()
            .contains("rol"),
        "{body}"
    );
    assert_declared("POST", "/v1/tokens", 422, Some(PROBLEM));
    // Wrong value: 422 with the field's pointer.
    let r = post()
        .json(&json!({"name": "x", "role": "superuser"}))
        .send()
        .await
        .unwrap();
    let body = problem(r, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_eq!(body["errors"][0]["pointer"], "/role");
    // Validation after parsing: 422 with the pointer.
    let r = post()
        .json(&json!({"name": "  ", "role": "admin"}))
        .send()
        .await
        .unwrap();
    let body = problem(r, StatusCode::UNPROCESSABLE_ENTITY).await;
    assert_eq!(body["errors"][0]["pointer"], "/name");
    // Oversized body: 413.
    let big = json!({"name": "x".repeat(4096), "role": "admin"});
    let r = post().json(&big).send().await.unwrap();
    problem(r, StatusCode::PAYLOAD_TOO_LARGE).await;
    assert_declared("POST", "/v1/tokens", 413, Some(PROBLEM));
    // Bad input wrote nothing.
    assert_eq!(app.store.list_tokens().await.unwrap().len(), before);
}

async fn unknown_route_and_wrong_method(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let body = problem(
        app.get("/v1/no-such-thing").send().await.unwrap(),
        StatusCode::NOT_FOUND,
    )
    .await;
    assert!(
        body["detail"]
            .as_str()
            .unwrap()
            .contains("/v1/no-such-thing")
    );
    let r = app.client.delete(app.url("/healthz")).send().await.unwrap();
    assert!(r.headers().contains_key("allow"));
    problem(r, StatusCode::METHOD_NOT_ALLOWED).await;
}

async fn request_ids(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    // Generated when absent.
    let r = app.get("/healthz").send().await.unwrap();
    let generated = r.headers()["x-request-id"].to_str().unwrap().to_string();
    assert!(uuid::Uuid::parse_str(&generated).is_ok());
    // Kept when the client sends one, in the header and in error bodies.
    let r = app
        .get("/v1/whoami")
        .header("x-request-id", "dispatch-42")
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["x-request-id"], "dispatch-42");
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["request_id"], "dispatch-42");
}

async fn metrics_count_requests(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    problem(
        app.get("/metrics").send().await.unwrap(),
        StatusCode::UNAUTHORIZED,
    )
    .await;
    let token = app.token(Role::Operator).await;
    app.get("/healthz").send().await.unwrap();
    app.get("/healthz").send().await.unwrap();
    let text = app
        .get("/metrics")
        .bearer_auth(&token)
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        text.contains(
            r#"tornado_guard_http_requests_total{method="GET",route="/healthz",status="200"} 2"#
        ),
        "{text}"
    );
    assert!(text.contains("tornado_guard_http_request_duration_seconds_bucket"));
}

/// The served document is the committed contract (`tornado-guard openapi >
/// openapi/openapi.json` regenerates it after a reviewed change).
#[tokio::test]
async fn openapi_served_equals_committed() {
    let db = TestDb::sqlite();
    let app = TestApp::spawn(&db).await;
    let r = app.get("/v1/openapi.json").send().await.unwrap();
    assert_eq!(r.status(), 200);
    let served = r.text().await.unwrap();
    let committed =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json"))
            .unwrap();
    assert!(
        served == committed,
        "openapi/openapi.json is stale: run `cargo run -- openapi > openapi/openapi.json` and review the diff"
    );
    let doc: Value = serde_json::from_str(&served).unwrap();
    assert!(doc["openapi"].as_str().unwrap().starts_with("3.1"));
}

/// Every operation declares its error responses as problem+json, and every
/// authenticated operation declares 401.
#[test]
fn openapi_declares_errors_as_problems() {
    let doc = common::committed_openapi();
    for (path, ops) in doc["paths"].as_object().unwrap() {
        for (method, op) in ops.as_object().unwrap() {
            for (status, response) in op["responses"].as_object().unwrap() {
                if status.starts_with('4') || status.starts_with('5') {
                    assert!(
                        response["content"][PROBLEM].is_object(),
                        "{method} {path} {status} is not declared as problem+json"
                    );
                }
            }
            if op.get("security").is_some() {
                assert!(
                    op["responses"]["401"].is_object(),
                    "{method} {path} lacks 401"
                );
            }
        }
    }
}

/// Every operation the contract declares is routed: it never gets the
/// fallback's 404 or a 405.
#[tokio::test]
async fn every_declared_operation_is_routed() {
    let db = TestDb::sqlite();
    let app = TestApp::spawn(&db).await;
    let doc = common::committed_openapi();
    for (path, ops) in doc["paths"].as_object().unwrap() {
        let concrete = path.replace("{id}", "x");
        for method in ops.as_object().unwrap().keys() {
            let m = reqwest::Method::from_bytes(method.to_ascii_uppercase().as_bytes()).unwrap();
            let r = app
                .client
                .request(m, app.url(&concrete))
                .send()
                .await
                .unwrap();
            let status = r.status();
            let body = r.text().await.unwrap();
            assert_ne!(status, StatusCode::METHOD_NOT_ALLOWED, "{method} {path}");
            assert!(
                !body.contains("no route for"),
                "{method} {path} is declared but not routed"
            );
        }
    }
}

/// Graceful shutdown lets an in-flight request finish, then stops.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn graceful_shutdown_finishes_in_flight_requests() {
    let db = TestDb::sqlite();
    let slow = || async {
        tokio::time::sleep(std::time::Duration::from_millis(600)).await;
        "done"
    };
    let mut app = TestApp::spawn_with(&db, ServiceConfig::default(), |r| {
        r.route("/test/slow", axum::routing::get(slow))
    })
    .await;
    let url = app.url("/test/slow");
    let client = app.client.clone();
    let in_flight = tokio::spawn(async move { client.get(url).send().await });
    tokio::time::sleep(std::time::Duration::from_millis(150)).await;
    let started = std::time::Instant::now();
    app.shutdown().await;
    let response = in_flight
        .await
        .unwrap()
        .expect("in-flight request answered");
    assert_eq!(response.status(), 200);
    assert_eq!(response.text().await.unwrap(), "done");
    assert!(started.elapsed() >= std::time::Duration::from_millis(300));
    // After shutdown, nothing listens.
    assert!(app.get("/healthz").send().await.is_err());
}

/// The real binary: `serve` on a fresh SQLite file answers /healthz and
/// /v1/openapi.json, and exits cleanly on SIGTERM.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn binary_serves_and_stops_on_sigterm() {
    use std::io::{BufRead, BufReader};
    let dir = tempfile::tempdir().unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
        .args(["serve", "--listen", "127.0.0.1:0", "--log-format", "json"])
        .current_dir(dir.path())
        .env_remove("DATABASE_URL")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let mut address = None;
    let mut log = Vec::new();
    while address.is_none() {
        let line = rx
            .recv_timeout(std::time::Duration::from_secs(30))
            .expect("server logs its address");
        let v: Value = serde_json::from_str(&line).expect("JSON log lines");
        if v["message"] == "listening" {
            address = Some(v["address"].as_str().unwrap().to_string());
        }
        log.push(v);
    }
    let config_line = log
        .iter()
        .find(|v| v["message"] == "effective configuration")
        .unwrap();
    assert_eq!(config_line["database_url"], "sqlite:tornado-guard.db");
    let base = format!("http://{}", address.unwrap());
    let r = reqwest::get(format!("{base}/healthz")).await.unwrap();
    assert_eq!(r.status(), 200);
    let r = reqwest::get(format!("{base}/v1/openapi.json"))
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert!(
        dir.path().join("tornado-guard.db").exists(),
        "default SQLite file created"
    );
    let kill = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert!(status.success(), "clean exit on SIGTERM: {status:?}");
}
