//! Tornado risk runs over HTTP on both backends (issue 19, `docs/risk.md`):
//! a run asked for with `POST /v1/risk/runs` is queued, claimed by one
//! instance's worker through the database and computed in the background;
//! its recorded inputs given to `tornado-guard risk run` give the same
//! `sections.csv`, byte for byte (the expected value is the CLI's own
//! output, not a number written here). A run claimed by an instance that
//! then died is taken over once its lease has run out. Roles and the
//! instance's bound on N are enforced, and a refused run writes nothing.

mod common;

use common::{TestApp, TestDb, assert_declared, load_sample_data, raw_execute};
use serde_json::{Value, json};
use std::time::Duration;
use tornado_guard::access::Role;
use tornado_guard::config::ServiceConfig;
use tornado_guard::store::now_utc_millis;

on_both_backends!(
    a_run_over_http_equals_the_cli,
    a_dead_instances_run_is_taken_over
);

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Short intervals, so that the test takes seconds; two threads (the CLI
/// below runs on its default pool: results do not depend on threads).
fn config(lease_s: f64) -> ServiceConfig {
    let mut c = ServiceConfig::default();
    c.risk.risk_record = format!("{ROOT}/tests/fixtures/spc/1950-2018-torn-aspath.zip").into();
    c.risk.risk_poll_s = 0.1;
    c.risk.risk_lease_s = lease_s;
    c.risk.risk_threads = 2;
    c.risk.risk_max_tornadoes = 20_000;
    c
}

/// A small run of the sample line under the Oklahoma climatology, with the rule.
fn request() -> Value {
    json!({
        "line_id": "coastal",
        "region": {"state": "OK"},
        "tornadoes": 4096,
        "seed": 7,
        "traffic": {"trains_per_hour": 6, "train_length_m": 250},
        "radar": {"detection_probability": 0.83, "lead_time_s": 300}
    })
}

async fn get(app: &TestApp, token: &str, path: &str) -> reqwest::Response {
    app.get(path).bearer_auth(token).send().await.unwrap()
}

/// Poll run `href` until it is done or failed.
async fn finished(app: &TestApp, token: &str, href: &str) -> Value {
    for _ in 0..600 {
        let run: Value = get(app, token, href).await.json().await.unwrap();
        if !matches!(run["state"].as_str(), Some("queued" | "running")) {
            return run;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("the risk run did not finish in 60 s");
}

/// `tornado-guard risk run` over the recorded inputs of `run`; its `sections.csv`.
fn cli_csv(run: &Value) -> String {
    let dir = tempfile::tempdir().unwrap();
    let inputs = &run["inputs"];
    let config = dir.path().join("config.json");
    let decisions = dir.path().join("decisions.json");
    std::fs::write(&config, inputs["config"].to_string()).unwrap();
    std::fs::write(&decisions, inputs["decisions"].to_string()).unwrap();
    let out = dir.path().join("out");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
        .current_dir(ROOT)
        .args(["risk", "run", "--state", "OK", "--quiet"])
        .args(["--line", "data/lines/coastal-line.json", "--rolling-stock"])
        .args([
            "data/rolling-stock/commuter-lead-car.json",
            "data/rolling-stock/shinkansen-car.json",
        ])
        .arg("--config")
        .arg(&config)
        .arg("--decisions")
        .arg(&decisions)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    std::fs::read_to_string(out.join("sections.csv")).unwrap()
}

async fn a_run_over_http_equals_the_cli(db: &TestDb) {
    let app = TestApp::spawn_with_risk_worker(db, config(3.0)).await;
    load_sample_data(&app).await;
    let admin = app.token(Role::Admin).await;
    let auditor = app.token(Role::Auditor).await;

    // Refused, and nothing written: roles, the instance's bound, an
    // unknown line, a year range backwards.
    for role in [Role::Operator, Role::Dispatcher, Role::Auditor] {
        let token = app.token(role).await;
        let r = app
            .post("/v1/risk/runs")
            .bearer_auth(&token)
            .json(&request())
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 403, "{role}");
    }
    for (field, value, status, pointer) in [
        ("tornadoes", json!(20_001), 422, "/tornadoes"),
        ("to_year", json!(1949), 422, "/to_year"),
        ("line_id", json!("no-such-line"), 404, ""),
    ] {
        let mut body = request();
        body[field] = value;
        let r = app
            .post("/v1/risk/runs")
            .bearer_auth(&admin)
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), status, "{field}");
        assert_declared(
            "post",
            "/v1/risk/runs",
            status,
            Some("application/problem+json"),
        );
        let problem: Value = r.json().await.unwrap();
        if !pointer.is_empty() {
            assert_eq!(problem["errors"][0]["pointer"], pointer, "{problem}");
        }
    }
    assert_eq!(raw_execute(db, "DELETE FROM risk_runs").await.unwrap(), 0);

    let r = app
        .post("/v1/risk/runs")
        .bearer_auth(&admin)
        .json(&request())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    assert_declared("post", "/v1/risk/runs", 202, Some("application/json"));
    let href = r.headers()["location"].to_str().unwrap().to_owned();
    let queued: Value = r.json().await.unwrap();
    assert_eq!(queued["state"], "queued");
    assert_eq!(queued["inputs"]["line"]["id"], "coastal");
    assert_eq!(
        queued["inputs"]["record"]["sha256"].as_str().unwrap().len(),
        64
    );

    let run = finished(&app, &auditor, &href).await;
    assert_eq!(run["state"], "done", "{run}");
    assert_eq!(run["tornadoes_done"], 4096);
    assert_eq!(run["progress"], 1.0);
    assert_eq!(run["attempts"], 1);
    assert_eq!(run["result"]["sections"].as_array().unwrap().len(), 20);
    let line = &run["result"]["line_overturn"];
    assert!(line["ci95_low"].as_f64() <= line["per_year"].as_f64());

    let r = get(&app, &auditor, &format!("{href}/sections.csv")).await;
    assert_eq!(r.status(), 200);
    assert_declared(
        "get",
        "/v1/risk/runs/{id}/sections.csv",
        200,
        Some("text/csv"),
    );
    let csv = r.text().await.unwrap();
    assert_eq!(csv, cli_csv(&run), "the endpoint and the CLI differ");

    let operator = app.token(Role::Operator).await;
    assert_eq!(get(&app, &operator, &href).await.status(), 403);
    let unknown = format!("/v1/risk/runs/{}", uuid::Uuid::new_v4());
    assert_eq!(get(&app, &admin, &unknown).await.status(), 404);
}

async fn a_dead_instances_run_is_taken_over(db: &TestDb) {
    // An instance without a worker queues the run; a "dead" instance
    // claims it with a lease of 1 s and never renews it.
    let lease_s = 1.0;
    let front = TestApp::spawn_with(db, config(lease_s), |r| r).await;
    load_sample_data(&front).await;
    let admin = front.token(Role::Admin).await;
    let r = front
        .post("/v1/risk/runs")
        .bearer_auth(&admin)
        .json(&request())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let href = r.headers()["location"].to_str().unwrap().to_owned();
    let now = now_utc_millis();
    let lease = time::Duration::seconds_f64(lease_s);
    let claimed = front
        .store
        .claim_risk_run("dead", now, now + lease)
        .await
        .unwrap();
    assert_eq!(claimed.unwrap().attempts, 1);
    // Held: nobody else may claim it before the lease runs out.
    assert!(
        front
            .store
            .claim_risk_run("other", now, now + lease)
            .await
            .unwrap()
            .is_none()
    );

    // A second instance with a worker takes it over after the lease.
    let worker = TestApp::spawn_with_risk_worker(db, config(lease_s)).await;
    let run = finished(&worker, &admin, &href).await;
    assert_eq!(run["state"], "done", "{run}");
    assert_eq!(run["attempts"], 2);
    // The dead instance's late result is refused.
    let end = tornado_guard::store::RiskRunEnd::Failed {
        error: "late".into(),
    };
    let id = uuid::Uuid::parse_str(run["id"].as_str().unwrap()).unwrap();
    assert!(
        !front
            .store
            .finish_risk_run(id, "dead", &end, now_utc_millis())
            .await
            .unwrap()
    );
    assert_eq!(finished(&worker, &admin, &href).await["state"], "done");
}
