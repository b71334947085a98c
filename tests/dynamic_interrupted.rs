//! Dynamic checks interrupted by a stopped instance (issue 13,
//! "Fail-safe"), on both backends: a check left `running` past its
//! deadline, or with its lease run out, by an instance that died (its row
//! as that instance last wrote it) is marked failed by another instance on
//! the same database — once, however many sweep at the same time — and its
//! report says so; a check within its deadline and lease, or finished, is
//! left alone; its `dynamic_check.finished` event is on the log once.
//! (`tests/dynamic_killed.rs` kills a real server mid-check.)

mod common;

use common::{TestApp, TestDb};
use serde_json::{Value, json};
use time::{Duration, OffsetDateTime};
use tornado_guard::access::Role;
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::service::Service;
use tornado_guard::service::dynamic::interrupted::INTERRUPTED_GRACE_S;
use tornado_guard::store::{self, DynamicCheckRow, DynamicCheckState, now_utc_millis};

on_both_backends!(an_interrupted_check_ends_failed_once);

/// A check as a dead instance left it: `state`, registered `age_s` ago
/// with a 600 s budget, two sections not reached yet.
fn left_behind(state: DynamicCheckState, age_s: i64) -> DynamicCheckRow {
    let created = now_utc_millis() - Duration::seconds(age_s);
    let report = json!({
        "sections_total": 2, "simulations": 0, "sections": [], "escalations": [],
        "unchecked": ["CL-04", "CL-05"], "error": null
    });
    DynamicCheckRow {
        id: uuid::Uuid::new_v4(),
        radar_id: "R1".into(),
        vortex_id: "V1".into(),
        observed_at: created,
        state,
        created_at: created,
        updated_at: created + Duration::seconds(5),
        deadline: created + Duration::seconds(600),
        lease_until: None,
        report: report.to_string(),
    }
}

async fn an_interrupted_check_ends_failed_once(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let operator = app.token(Role::Operator).await;
    // Past its deadline by more than the grace: interrupted.
    let dead = left_behind(DynamicCheckState::Running, 600 + INTERRUPTED_GRACE_S + 30);
    // Within its deadline: another instance may still be running it.
    let alive = left_behind(DynamicCheckState::Running, 100);
    // Within its deadline, but its lease ran out: its instance stopped.
    let mut unleased = left_behind(DynamicCheckState::Queued, 100);
    unleased.lease_until = Some(now_utc_millis() - Duration::seconds(5));
    // Within its deadline and its lease.
    let mut leased = left_behind(DynamicCheckState::Running, 100);
    leased.lease_until = Some(now_utc_millis() + Duration::seconds(300));
    // Finished before its deadline passed.
    let mut done = left_behind(DynamicCheckState::Done, 900);
    done.report = done.report.replace("[\"CL-04\",\"CL-05\"]", "[]");
    for row in [&dead, &alive, &unleased, &leased, &done] {
        app.store.insert_dynamic_check(row).await.unwrap();
    }

    // Two other instances sweep at once: one claims the dead check.
    let a = Service::new(
        store::connect(db.url()).await.unwrap(),
        DecisionConfig::default(),
    );
    let b = Service::new(
        store::connect(db.url()).await.unwrap(),
        DecisionConfig::default(),
    );
    let now = now_utc_millis();
    let (ca, cb) = tokio::join!(
        a.fail_interrupted_checks(now),
        b.fail_interrupted_checks(now)
    );
    let mut claimed: Vec<_> = ca.unwrap().into_iter().chain(cb.unwrap()).collect();
    claimed.sort();
    let mut expected = vec![dead.id, unleased.id];
    expected.sort();
    assert_eq!(claimed, expected, "exactly one instance claims each, once");

    let get = |id: uuid::Uuid| {
        let r = app
            .get(&format!("/v1/dynamic-checks/{id}"))
            .bearer_auth(&operator)
            .send();
        async move {
            let r = r.await.unwrap();
            assert_eq!(r.status(), 200);
            r.json::<Value>().await.unwrap()
        }
    };
    let v = get(dead.id).await;
    assert_eq!(v["state"], "failed", "{v}");
    assert_eq!(v["overdue"], false, "a final state is not overdue");
    let error = v["error"].as_str().unwrap();
    assert!(error.starts_with("failed: interrupted"), "{error}");
    assert!(error.contains("2 unchecked sections stand"), "{error}");
    assert!(error.contains("after its deadline"), "{error}");
    assert_eq!(v["unchecked"], json!(["CL-04", "CL-05"]));
    let v = get(unleased.id).await;
    assert_eq!(v["state"], "failed", "{v}");
    let error = v["error"].as_str().unwrap();
    assert!(
        error.starts_with("failed: interrupted: still queued after its lease ran out"),
        "{error}"
    );
    assert_eq!(get(alive.id).await["state"], "running");
    assert_eq!(get(leased.id).await["state"], "running");
    assert_eq!(get(done.id).await["state"], "done");

    // Each claimed check's end is on the event log once, although two
    // instances raced to claim it, in the shape of the runner's end: state
    // failed, the reason as the check's report has it (read above through
    // the API), and the counts of the report the dead instance left
    // (`left_behind`: 2 sections, none checked, no escalation).
    let finished = finished_events(&app, &operator).await;
    for check in [&dead, &unleased] {
        let of_check: Vec<&Value> = finished
            .iter()
            .filter(|e| e["payload"]["check_id"] == check.id.to_string())
            .collect();
        assert_eq!(of_check.len(), 1, "one finished event: {finished:?}");
        let view = get(check.id).await;
        let e = of_check[0];
        assert_eq!(e["type"], "dynamic_check.finished");
        assert_eq!(e["effective_at"], view["updated_at"], "when it was claimed");
        let expected = json!({
            "check_id": check.id.to_string(),
            "radar_id": "R1",
            "vortex_id": "V1",
            "observed_at": view["observed_at"],
            "state": "failed",
            "sections_checked": 0,
            "sections_total": 2,
            "escalations": 0,
            "error": view["error"],
        });
        assert_eq!(e["payload"], expected, "{e}");
    }
    assert_eq!(finished.len(), 2, "no event for a check left alone");

    // A later sweep finds nothing more.
    let later = now + Duration::seconds(10);
    assert!(a.fail_interrupted_checks(later).await.unwrap().is_empty());
    // The checks still within their deadline are failed once past it.
    let past = OffsetDateTime::now_utc() + Duration::seconds(600 + INTERRUPTED_GRACE_S);
    let mut late = b.fail_interrupted_checks(past).await.unwrap();
    late.sort();
    let mut expected = vec![alive.id, leased.id];
    expected.sort();
    assert_eq!(late, expected);
    assert_eq!(finished_events(&app, &operator).await.len(), 4);
}

/// The `dynamic_check.finished` events of the log, in id order.
async fn finished_events(app: &TestApp, operator: &str) -> Vec<Value> {
    let page: Value = app
        .get("/v1/events?types=dynamic_check.finished&limit=1000")
        .bearer_auth(operator)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    page["events"].as_array().unwrap().clone()
}
