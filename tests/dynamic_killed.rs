//! A dynamic check whose server is SIGKILLed mid-run (issue 13,
//! "Fail-safe"), with the real binary on both backends: the check of
//! `tests/common/dynamic.rs` (ten simulated cases, seconds each in a test
//! build, so the kill falls in the middle of it) is running when the
//! process is killed; the server restarted on the same database marks it
//! failed within seconds, because its lease (2 s here) is no longer renewed,
//! naming why, and writes its `dynamic_check.finished` event once; the
//! section keeps its quasi-static decision (the escalation the check
//! would have stored is not there: nothing half-written), nothing
//! stays "running", and the chain verifies. And a runner that is still
//! alive when another instance marks its check failed (cut off from the
//! database past its lease) stores nothing more: not its progress, not its
//! end, not the escalation it found.

mod common;

use common::child::Child;
use common::dynamic::{config, load, track};
use common::{TestApp, TestDb, stored_decisions};
use serde_json::{Value, json};
use std::time::{Duration, Instant};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use tornado_guard::access::Role;
use tornado_guard::store::{self, DynamicCheckState};

on_both_backends!(
    a_check_killed_mid_run_is_failed_after_the_restart,
    a_late_runner_cannot_overwrite_failed,
    a_running_check_does_not_hold_a_graceful_stop
);

/// The server's environment: the scenario's decision configuration, a
/// 2 s lease and a 1 s watch period (so the restarted server finds the
/// abandoned check at once).
fn environment() -> Vec<(&'static str, String)> {
    let c = config();
    vec![
        ("TG_D_OPS", c.d_ops.to_string()),
        ("TG_RESTRICT_MIN_KMH", c.restrict_min_kmh.to_string()),
        ("TG_SPEED_STEP_KMH", c.speed_step_kmh.to_string()),
        ("TG_DYNAMIC_STEP_S", c.dynamic_step_s.unwrap().to_string()),
        ("TG_DYNAMIC_LEASE_S", "2".into()),
        ("TG_LOST_WATCH_PERIOD_S", "1".into()),
    ]
}

fn start(db: &TestDb) -> Child {
    start_with(db, &[])
}

/// [`start`] with more environment.
fn start_with(db: &TestDb, more: &[(&'static str, String)]) -> Child {
    let mut env = environment();
    env.extend_from_slice(more);
    let env: Vec<(&str, &str)> = env.iter().map(|(k, v)| (*k, v.as_str())).collect();
    Child::start(db.url(), &env)
}

async fn get(client: &reqwest::Client, child: &Child, token: &str, path: &str) -> Value {
    let r = client
        .get(format!("{}{path}", child.base))
        .bearer_auth(token)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200, "{path}");
    r.json().await.unwrap()
}

async fn a_check_killed_mid_run_is_failed_after_the_restart(db: &TestDb) {
    // Master data and tokens, written through an in-process service.
    let mut setup = TestApp::spawn(db).await;
    load(&setup).await;
    let dispatcher = setup.token(Role::Dispatcher).await;
    let operator = setup.token(Role::Operator).await;
    let auditor = setup.token(Role::Auditor).await;
    setup.shutdown().await;

    let client = reqwest::Client::new();
    let mut first = start(db);
    let r = client
        .post(format!("{}/v1/vortex-tracks", first.base))
        .bearer_auth(&dispatcher)
        .json(&track())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let answer: Value = r.json().await.unwrap();
    let section = &answer["sections"][0];
    assert_eq!(section["evaluation"]["recommendation"], "CONTINUE");
    let original = section["decision_id"].clone();
    let href = answer["dynamic_check"]["href"]
        .as_str()
        .unwrap()
        .to_string();
    let id: uuid::Uuid = answer["dynamic_check"]["id"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();

    // Kill it while the check runs (a lease renewal in, no section done).
    let waited = Instant::now();
    loop {
        let check = get(&client, &first, &operator, &href).await;
        if check["state"] == "running" {
            break;
        }
        assert_eq!(check["state"], "queued", "{check}");
        assert!(waited.elapsed() < Duration::from_secs(60), "never ran");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let check = get(&client, &first, &operator, &href).await;
    assert_eq!(check["state"], "running", "still mid-run: {check}");
    assert_eq!(check["sections"], json!([]), "{check}");
    first.kill();
    let s = store::connect(db.url()).await.unwrap();
    let left = s.dynamic_check(id).await.unwrap().unwrap();
    assert_eq!(
        left.state,
        DynamicCheckState::Running,
        "as the kill left it"
    );

    // The restarted server marks it failed once its lease has run out.
    let second = start(db);
    let claimed = second.next_where(
        |l| {
            l["fields"]["message"] == "dynamic check interrupted: marked failed"
                || l["message"] == "dynamic check interrupted: marked failed"
        },
        Duration::from_secs(20),
    );
    let claimed = claimed.expect("the restarted server logs the interrupted check");
    assert!(claimed.to_string().contains(&id.to_string()), "{claimed}");
    let check = get(&client, &second, &operator, &href).await;
    assert_eq!(check["state"], "failed", "{check}");
    assert_eq!(check["overdue"], false, "{check}");
    let error = check["error"].as_str().unwrap();
    assert!(
        error.starts_with("failed: interrupted: still running after its lease ran out"),
        "{error}"
    );
    assert!(error.contains("1 unchecked sections stand"), "{error}");
    assert_eq!(check["unchecked"], json!(["DY-01"]));
    assert_eq!(check["escalations"], json!([]));
    // Its end is on the event log, once, as the runner's end would be:
    // state failed and the reason just read from the check itself.
    let path = "/v1/events?types=dynamic_check.finished&limit=1000";
    let page = get(&client, &second, &operator, path).await;
    let finished: Vec<&Value> = page["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["payload"]["check_id"] == id.to_string())
        .collect();
    assert_eq!(finished.len(), 1, "{page}");
    let payload = &finished[0]["payload"];
    assert_eq!(payload["state"], "failed", "{payload}");
    assert_eq!(payload["error"], error, "{payload}");
    assert_eq!(
        (&payload["sections_checked"], &payload["sections_total"]),
        (&json!(0), &check["sections_total"]),
        "{payload}"
    );

    // The section shows its quasi-static decision, alone: no escalation
    // was half-stored, and the failed check says it was not confirmed.
    let start_t =
        OffsetDateTime::parse(section["window"]["start"].as_str().unwrap(), &Rfc3339).unwrap();
    let at = (start_t + time::Duration::seconds(60))
        .format(&Rfc3339)
        .unwrap();
    let path = format!("/v1/sections/DY-01/status?at={}", at.replace('+', "%2B"));
    let status = get(&client, &second, &operator, &path).await;
    assert_eq!(status["governing"]["decision_id"], original, "{status}");
    assert_eq!(status["governing"]["kind"], "recommendation");
    assert_eq!(status["covering"].as_array().unwrap().len(), 1, "{status}");
    // ...and says that its check failed, which one and why: in the section
    // status and in each section of the line status.
    let failed = json!({"check_id": id.to_string(), "state": "failed", "reason": error});
    assert_eq!(status["dynamic_check"], failed, "{status}");
    let path = format!("/v1/status?line=dyn&at={}", at.replace('+', "%2B"));
    let line = get(&client, &second, &operator, &path).await;
    assert_eq!(line["sections"][0]["section_id"], "DY-01", "{line}");
    assert_eq!(line["sections"][0]["dynamic_check"], failed, "{line}");
    let verify = get(&client, &second, &auditor, "/v1/audit/verify").await;
    assert_eq!(verify["status"], "intact", "{verify}");
    // Nothing is left live.
    let now = store::now_utc_millis();
    let live =
        s.overdue_dynamic_checks(now + time::Duration::days(1), now + time::Duration::days(1));
    assert!(live.await.unwrap().is_empty(), "no check queued or running");
}

/// The check of the scenario runs in the server; while it runs, another
/// instance (this test's store connection) claims it as interrupted, as if
/// its lease had run out. The server's lease renewal finds the check ended
/// and its runner stops at the next case; the store refuses its result
/// (logged): the check stays failed with the claimant's report, and no
/// escalation is appended.
async fn a_late_runner_cannot_overwrite_failed(db: &TestDb) {
    let mut setup = TestApp::spawn(db).await;
    load(&setup).await;
    let dispatcher = setup.token(Role::Dispatcher).await;
    setup.shutdown().await;
    let server = start(db);
    let r = reqwest::Client::new()
        .post(format!("{}/v1/vortex-tracks", server.base))
        .bearer_auth(&dispatcher)
        .json(&track())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let answer: Value = r.json().await.unwrap();
    let id: uuid::Uuid = answer["dynamic_check"]["id"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    let s = store::connect(db.url()).await.unwrap();
    let waited = Instant::now();
    let seen = loop {
        let row = s.dynamic_check(id).await.unwrap().unwrap();
        if row.state == DynamicCheckState::Running {
            break row;
        }
        assert!(waited.elapsed() < Duration::from_secs(60), "never ran");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let claimed = store::DynamicCheckRow {
        state: DynamicCheckState::Failed,
        updated_at: store::now_utc_millis(),
        report: r#"{"sections_total":1,"simulations":0,"sections":[],"escalations":[],"unchecked":["DY-01"],"error":"failed: interrupted: by the test"}"#.into(),
        ..seen.clone()
    };
    assert!(s.claim_dynamic_check(&claimed, &seen, None).await.unwrap());

    let refused = server.next_where(
        |l| {
            l["message"]
                .as_str()
                .is_some_and(|m| m.starts_with("late dynamic check result refused"))
        },
        Duration::from_secs(300),
    );
    let refused = refused.expect("the runner's late result is refused and logged");
    assert!(refused.to_string().contains(&id.to_string()), "{refused}");
    assert_eq!(
        s.dynamic_check(id).await.unwrap().unwrap(),
        claimed,
        "failed stays as claimed"
    );
    let escalations: Vec<_> = stored_decisions(s.as_ref(), 0, 1000)
        .await
        .into_iter()
        .filter(|d| d.index.kind.as_str() == "escalation")
        .collect();
    assert!(escalations.is_empty(), "no late escalation is stored");
}

/// SIGTERM while the check's one section is being simulated (its ten cases
/// run on one blocking thread, seconds each in a test build): the server
/// stops within its shutdown grace (1 s here, once for the requests and
/// once for blocking work) instead of waiting for the cases, and exits
/// cleanly. The abandoned check is then failed like a killed one (above).
async fn a_running_check_does_not_hold_a_graceful_stop(db: &TestDb) {
    let mut setup = TestApp::spawn(db).await;
    load(&setup).await;
    let dispatcher = setup.token(Role::Dispatcher).await;
    let operator = setup.token(Role::Operator).await;
    setup.shutdown().await;

    let client = reqwest::Client::new();
    let mut server = start_with(db, &[("TG_SHUTDOWN_GRACE_S", "1".into())]);
    let r = client
        .post(format!("{}/v1/vortex-tracks", server.base))
        .bearer_auth(&dispatcher)
        .json(&track())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let answer: Value = r.json().await.unwrap();
    let href = answer["dynamic_check"]["href"]
        .as_str()
        .unwrap()
        .to_string();
    let waited = Instant::now();
    while get(&client, &server, &operator, &href).await["state"] != "running" {
        assert!(waited.elapsed() < Duration::from_secs(60), "never ran");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let check = get(&client, &server, &operator, &href).await;
    assert_eq!(check["sections"], json!([]), "mid-run: {check}");

    let asked = Instant::now();
    let status = server.terminate(Duration::from_secs(8));
    let status = status.unwrap_or_else(|| panic!("still running 8 s after SIGTERM"));
    assert!(status.success(), "clean exit: {status:?}");
    eprintln!(
        "stopped {:.1} s after SIGTERM",
        asked.elapsed().as_secs_f64()
    );
}
