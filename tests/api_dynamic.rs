//! The dynamic check over HTTP on both backends (`operations.md` §3): the
//! quasi-static answer comes first; the check runs in the background and
//! stores an escalation linked to the decision it amends, which then governs
//! the section's status; replay reproduces it; the chain stays valid.
//!
//! The scenario is chosen so that the two criteria disagree (numbers from
//! `tornado-guard rtri` and `tornado-guard simulate` with the shipped
//! commuter car, flat ground): with V_d = 27 m/s the RTRI equation gives
//! D_HBN = 0.844 at 120 km/h (worst direction), under D_ops = 0.85, so the
//! quasi-static answer is CONTINUE; the passing Burgers–Rott vortex (R_c
//! 30 m, c_t 0.4, ψ = 70°, y = 15 m) gives D_max ≈ 0.80 already at
//! V_max = 25.3 m/s, and D_max grows about with V_max², so at 27 m/s it is
//! well above 0.85 and the check must escalate. With the restriction
//! minimum at 110 km/h and steps of 20 km/h there is no lower speed to try,
//! so the escalation is STOP (the RESTRICT search is tested, with the same
//! scenario, in tests/ops_dynamic.rs; each simulated case costs seconds).

mod common;

use common::dynamic::{D_OPS, config, load, track};
use common::{TestApp, TestDb, assert_declared};
use serde_json::{Value, json};
use std::time::Duration;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use tornado_guard::access::Role;

on_both_backends!(dynamic_check_escalates_after_the_quasi_static_answer);

async fn get(app: &TestApp, token: &str, path: &str) -> Value {
    let r = app.get(path).bearer_auth(token).send().await.unwrap();
    assert_eq!(r.status(), 200, "{path}");
    r.json().await.unwrap()
}

/// Poll the check until it is no longer queued or running.
async fn finished(app: &TestApp, token: &str, href: &str) -> Value {
    for _ in 0..2400 {
        let check = get(app, token, href).await;
        if !matches!(check["state"].as_str(), Some("queued" | "running")) {
            return check;
        }
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
    panic!("the dynamic check did not finish in 600 s");
}

async fn dynamic_check_escalates_after_the_quasi_static_answer(db: &TestDb) {
    let app = TestApp::spawn_deciding(db, config()).await;
    load(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let operator = app.token(Role::Operator).await;
    let auditor = app.token(Role::Auditor).await;
    let track = track();

    // The quasi-static answer, stored and returned first.
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&track)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let answer: Value = r.json().await.unwrap();
    let section = &answer["sections"][0];
    assert_eq!(section["section_id"], "DY-01");
    assert_eq!(section["evaluation"]["recommendation"], "CONTINUE");
    let d_hbn = section["evaluation"]["rolling_stock"][0]["d_hbn_line_speed"]
        .as_f64()
        .unwrap();
    assert!(
        (d_hbn - 0.8443).abs() < 1e-3,
        "D_HBN(27 m/s, 120 km/h) = {d_hbn}"
    );
    let original = section["decision_id"].as_str().unwrap().to_string();
    let reference = &answer["dynamic_check"];
    assert_eq!(reference["state"], "queued");
    let href = reference["href"].as_str().unwrap().to_string();

    // A retry returns the same answer and names the same check.
    let retry: Value = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&track)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(retry["dynamic_check"]["id"], reference["id"]);

    let check = finished(&app, &operator, &href).await;
    assert_declared(
        "GET",
        "/v1/dynamic-checks/{id}",
        200,
        Some("application/json"),
    );
    assert_eq!(check["state"], "done", "{check}");
    assert_eq!(check["overdue"], false);
    assert_eq!(check["sections_total"], 1);
    assert_eq!(check["unchecked"], json!([]));
    let result = &check["sections"][0];
    assert_eq!(result["complete"], true);
    assert_eq!(result["escalated"], true);
    assert!((result["vortex"]["v_max_ms"].as_f64().unwrap() - 27.0).abs() < 1e-12);
    assert!((result["vortex"]["c_t"].as_f64().unwrap() - 0.4).abs() < 1e-12);
    let d_max = result["d_max"].as_f64().unwrap();
    assert!(d_max >= D_OPS, "D_max at 120 km/h = {d_max}");
    // Every case at 120 km/h: both directions × 5 passing distances.
    let cases = result["cases"].as_array().unwrap();
    let at = |v: f64| {
        cases
            .iter()
            .filter(move |c| c["train_speed_kmh"] == json!(v))
    };
    assert_eq!(at(120.0).count(), 10);
    let mut psis: Vec<f64> = at(120.0).map(|c| c["psi_deg"].as_f64().unwrap()).collect();
    psis.dedup();
    assert_eq!(psis, vec![70.0, -110.0]);
    assert_eq!(cases.len(), 10, "no lower speed level exists");
    let expected = json!({"recommendation": "STOP"});
    assert_eq!(result["recommendation"], expected);

    // Stored as a decision that amends the quasi-static one.
    let escalation = &check["escalations"][0];
    assert_eq!(escalation["amends"], original.as_str());
    let id = escalation["decision_id"].as_str().unwrap();
    let stored = get(&app, &auditor, &format!("/v1/decisions/{id}")).await;
    let record = &stored["record"];
    assert_eq!(record["kind"], "escalation");
    assert_eq!(record["amends"], original.as_str());
    assert_eq!(record["recommendation"], expected["recommendation"]);
    assert_eq!(record["inputs"]["track"]["vortex_id"], "D-1");
    // The record is stored in RFC 8785 form (70.0 is written 70).
    let canonical: Value =
        serde_json::from_str(&tornado_guard::canonical::canonical_json(result).unwrap()).unwrap();
    assert_eq!(record["assessment"]["dynamic"], canonical);

    // The escalation governs the section during the window.
    let start =
        OffsetDateTime::parse(section["window"]["start"].as_str().unwrap(), &Rfc3339).unwrap();
    let at_t = (start + time::Duration::seconds(60))
        .format(&Rfc3339)
        .unwrap();
    let status = get(
        &app,
        &operator,
        &format!("/v1/sections/DY-01/status?at={}", at_t.replace('+', "%2B")),
    )
    .await;
    assert_eq!(status["governing"]["decision_id"], id);
    assert_eq!(status["governing"]["kind"], "escalation");
    assert_eq!(status["recommendation"], expected["recommendation"]);
    assert_eq!(status["covering"].as_array().unwrap().len(), 2);

    // Replay re-runs the simulations from the stored inputs.
    let r = app
        .post(&format!("/v1/decisions/{id}/replay"))
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let replay: Value = r.json().await.unwrap();
    assert_eq!(replay["identical"], true, "{replay}");

    // Releasing the quasi-static decision also ends the escalation stored before it.
    let r = app
        .post(&format!("/v1/decisions/{original}/release"))
        .bearer_auth(&dispatcher)
        .json(&json!({"reason": "vortex seen to weaken by the line patrol"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let after = (OffsetDateTime::now_utc() + time::Duration::seconds(2))
        .format(&Rfc3339)
        .unwrap();
    let status = get(
        &app,
        &operator,
        &format!("/v1/sections/DY-01/status?at={}", after.replace('+', "%2B")),
    )
    .await;
    let covering = status["covering"].as_array().unwrap();
    assert_eq!(covering.len(), 2);
    assert!(
        covering.iter().all(|d| !d["released_by"].is_null()),
        "{status}"
    );
    assert!(status["governing"].is_null());

    let verify = get(&app, &auditor, "/v1/audit/verify").await;
    assert_eq!(verify["status"], "intact", "{verify}");
}
