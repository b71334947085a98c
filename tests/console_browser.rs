//! The operator console (issue 18) in headless Chromium against the real
//! service: sign in, a track submitted through the API turns the crossing
//! sections STOP / RESTRICT on the page without reload, a section's D_HBN
//! and reasons, the time slider opening a window, a release by a
//! dispatcher, no release button for an operator, the auditor's chain
//! verification and replay, a tablet width, a lost connection.
//!
//! Every expected value comes from the API's own answers (the track answer,
//! `GET /v1/sections/{id}/status`), never from the page.
//! `CONSOLE_SCREENSHOTS=docs/console` writes the screenshots into the docs.

#[path = "console_browser/assets.rs"]
mod assets;
#[path = "console_browser/browser.rs"]
mod browser;
mod common;

use browser::Browser;
use common::{TestApp, TestDb, load_sample_data, track_now};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use tornado_guard::access::Role;

fn time_of(v: &Value) -> OffsetDateTime {
    OffsetDateTime::parse(v.as_str().unwrap(), &Rfc3339).unwrap()
}

/// The text the page shows for a recommendation (as `table.js` writes it).
fn shown(recommendation: &Value, speed_kmh: &Value) -> String {
    match (recommendation.as_str(), speed_kmh.as_f64()) {
        (None, _) => "clear".into(),
        (Some("RESTRICT"), Some(v)) => format!("RESTRICT {v} km/h"),
        (Some(r), _) => r.to_string(),
    }
}

/// Every table row's status text, by section id.
const ROW_STATUSES: &str = "const out = {}; \
    for (const tr of document.querySelectorAll('#sections tbody tr')) \
      out[tr.dataset.section] = tr.cells[3].textContent.trim(); \
    return out;";

/// The sample track `crossing-bridge.json` observed now, moved 2.6 km west
/// of the Okawa bridge (CL-05) so that its corridor reaches the line within
/// the lead margin: the decisions' windows start at once.
fn near_track() -> Value {
    let mut t = track_now(include_str!("../data/tracks/crossing-bridge.json"), 0);
    t["centre"] = json!({"lat_deg": 38.775, "lon_deg": 139.789});
    t
}

struct Scene {
    app: TestApp,
    dispatcher: String,
    operator: String,
    auditor: String,
}

async fn sign_in(b: &Browser, token: &str, role: &str) {
    b.type_into("#token", token).await;
    b.click("#signin-button").await;
    b.wait_text("#who", |t| t.ends_with(&format!("({role})")))
        .await;
    b.wait_text("#live", |t| t.starts_with("live")).await;
}

async fn sign_out(b: &Browser) {
    b.click("#sign-out").await;
    b.wait_text("#signin-error", |t| t == "Signed out.").await;
}

async fn status_of(s: &Scene, section: &str) -> Value {
    s.app
        .get(&format!("/v1/sections/{section}/status"))
        .bearer_auth(&s.operator)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

/// Submit the track; wait until the page shows every section the answer
/// made active as the answer says, and every other section clear.
async fn live_update(b: &Browser, s: &Scene) -> Value {
    let r = s
        .app
        .post("/v1/vortex-tracks")
        .bearer_auth(&s.dispatcher)
        .json(&near_track())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let answer: Value = r.json().await.unwrap();
    let now = OffsetDateTime::now_utc();
    let mut expected = BTreeMap::new();
    for sec in answer["sections"].as_array().unwrap() {
        let e = &sec["evaluation"];
        let text = shown(&e["recommendation"], &e["speed_kmh"]);
        if time_of(&sec["window"]["start"]) <= now {
            expected.insert(sec["section_id"].as_str().unwrap().to_string(), text);
        }
    }
    let values: Vec<&String> = expected.values().collect();
    assert!(values.iter().any(|v| *v == "STOP"), "{expected:?}");
    assert!(
        values.iter().any(|v| v.starts_with("RESTRICT")),
        "{expected:?}"
    );
    let in_answer: Vec<&str> = answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["section_id"].as_str().unwrap())
        .collect();
    b.wait_for("the crossing sections' statuses", ROW_STATUSES, |rows| {
        rows.as_object().is_some_and(|rows| {
            rows.len() == 20
                && rows.iter().all(|(id, text)| match expected.get(id) {
                    Some(want) => text == want.as_str(),
                    None => in_answer.contains(&id.as_str()) || text == "clear",
                })
        })
    })
    .await;
    // The map labels say the same, in words.
    for (id, want) in &expected {
        let css = format!("text.label[data-section=\"{id}\"]");
        b.wait_text(&css, |t| t == format!("{id} {want}")).await;
    }
    answer
}

/// Filter the table by status, then sort it by status: the rows shown are
/// those the answer made STOP, and STOP sorts first.
async fn table_filter_and_sort(b: &Browser, answer: &Value) {
    // Active now: re-read at every poll (a window may open meanwhile).
    let stops = || -> Vec<String> {
        let now = OffsetDateTime::now_utc();
        answer["sections"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|x| x["evaluation"]["recommendation"] == "STOP")
            .filter(|x| time_of(&x["window"]["start"]) <= now)
            .map(|x| x["section_id"].as_str().unwrap().to_string())
            .collect()
    };
    let visible = "return [...document.querySelectorAll('#sections tbody tr')]\
        .filter((tr) => !tr.hidden).map((tr) => tr.dataset.section);";
    let filter = b
        .client
        .find(fantoccini::Locator::Css("#filter-status"))
        .await
        .unwrap();
    filter.select_by_value("STOP").await.unwrap();
    b.wait_for("the STOP rows only", visible, |v| v == &json!(stops()))
        .await;
    filter.select_by_value("").await.unwrap();
    b.wait_for("every row again", visible, |v| {
        v.as_array().is_some_and(|rows| rows.len() == 20)
    })
    .await;
    b.click("th button[data-sort=\"status\"]").await;
    let first = "return document.querySelector('#sections tbody tr').dataset.status;";
    b.wait_for("STOP sorted first", first, |v| v == "STOP")
        .await;
    b.click("th button[data-sort=\"km\"]").await;
}

/// The first active section of the answer recommending `verdict`.
fn first<'a>(answer: &'a Value, verdict: &str) -> &'a Value {
    let now = OffsetDateTime::now_utc();
    answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| {
            x["evaluation"]["recommendation"] == verdict && time_of(&x["window"]["start"]) <= now
        })
        .unwrap()
}

/// Open a RESTRICT section: its D_HBN, reasons, decision id and audit hash.
async fn section_panel(b: &Browser, answer: &Value) {
    let sec = first(answer, "RESTRICT");
    let id = sec["section_id"].as_str().unwrap();
    b.click(&format!("#sections tr[data-section=\"{id}\"]"))
        .await;
    b.wait_text("#panel-title", |t| t.starts_with(id)).await;
    let stock = &sec["evaluation"]["rolling_stock"][0];
    let rs = stock["rolling_stock_id"].as_str().unwrap();
    let d_line = format!("{:.3}", stock["d_hbn_line_speed"].as_f64().unwrap());
    let d_rec = format!("{:.3}", stock["d_hbn_recommended"].as_f64().unwrap());
    let cell = |class: &str| format!("#stock td.{class}[data-rolling-stock=\"{rs}\"]");
    b.wait_text(&cell("d-hbn-line"), |t| t == d_line).await;
    // "0.799 (45 km/h)": the value, then the speed it is at.
    b.wait_text(&cell("d-hbn-rec"), |t| t.starts_with(&format!("{d_rec} ")))
        .await;
    let reason = sec["evaluation"]["reasons"][0].as_str().unwrap();
    b.wait_text("#reasons", |t| t.contains(reason)).await;
    let hash = sec["audit_hash"].as_str().unwrap();
    b.wait_text("#audit-hash", |t| t == hash).await;
    let decision = sec["decision_id"].as_str().unwrap();
    b.wait_text("#decision-id", |t| t == decision).await;
}

/// Move the slider past the earliest window end: that section is clear
/// there (the service's `status?at=` says so too), and again at "now".
async fn time_slider(b: &Browser, s: &Scene, answer: &Value) {
    let now = OffsetDateTime::now_utc();
    let sec = answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|x| time_of(&x["window"]["start"]) <= now)
        .min_by_key(|x| time_of(&x["window"]["end"]))
        .unwrap();
    let id = sec["section_id"].as_str().unwrap();
    let end = time_of(&sec["window"]["end"]);
    let minutes = ((end - now).whole_seconds() / 60 + 2) as u64;
    assert!(
        minutes <= 60,
        "the window ends beyond the slider: {minutes} min"
    );
    let at = (end + time::Duration::seconds(1)).format(&Rfc3339).unwrap();
    let later: Value = s
        .app
        .get(&format!(
            "/v1/sections/{id}/status?at={}",
            at.replace('+', "%2B")
        ))
        .bearer_auth(&s.operator)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(later["recommendation"], Value::Null, "{later}");
    let before = shown(
        &sec["evaluation"]["recommendation"],
        &sec["evaluation"]["speed_kmh"],
    );
    let row = format!("#sections tr[data-section=\"{id}\"] td:nth-child(4)");
    b.wait_text(&row, |t| t == before).await;
    b.js(
        "const s = document.getElementById('slider'); s.value = arguments[0]; \
         s.dispatchEvent(new Event('input'));",
        vec![json!(minutes)],
    )
    .await;
    b.wait_text("#slider-time", |t| {
        t.starts_with(&format!("now + {minutes} min"))
    })
    .await;
    b.wait_text(&row, |t| t == "clear").await;
    b.shot("slider").await;
    b.click("#now").await;
    b.wait_text(&row, |t| t == before).await;
}

/// Release a STOP section's decision as dispatcher, after the confirmation.
async fn release(b: &Browser, s: &Scene, answer: &Value) {
    let sec = first(answer, "STOP");
    let id = sec["section_id"].as_str().unwrap();
    b.click(&format!("#sections tr[data-section=\"{id}\"]"))
        .await;
    b.wait_text("#decision-id", |t| {
        t == sec["decision_id"].as_str().unwrap()
    })
    .await;
    assert!(b.displayed("#release").await);
    b.type_into(
        "#release-reason",
        "vortex dissipated, confirmed by the line patrol",
    )
    .await;
    b.click("#release").await;
    b.wait_for(
        "the confirmation",
        "return document.getElementById('confirm').open;",
        |v| v == &json!(true),
    )
    .await;
    b.shot("release-confirm").await;
    b.click("#confirm-ok").await;
    b.wait_text("#release-result", |t| t.starts_with("Released"))
        .await;
    let after = status_of(s, id).await;
    assert_ne!(after["recommendation"], "STOP", "{after}");
    let want = shown(&after["recommendation"], &after["speed_kmh"]);
    let row = format!("#sections tr[data-section=\"{id}\"] td:nth-child(4)");
    b.wait_text(&row, |t| t == want).await;
}

/// An operator sees the section but no release control.
async fn operator_view(b: &Browser, s: &Scene, answer: &Value) {
    sign_out(b).await;
    sign_in(b, &s.operator, "operator").await;
    let sec = first(answer, "RESTRICT");
    let id = sec["section_id"].as_str().unwrap();
    b.click(&format!("#sections tr[data-section=\"{id}\"]"))
        .await;
    b.wait_text("#decision-id", |t| {
        t == sec["decision_id"].as_str().unwrap()
    })
    .await;
    assert!(
        !b.displayed("#release").await,
        "an operator has no release button"
    );
    assert!(!b.displayed("#release-reason").await);
    b.wait_text("#may", |t| t.starts_with("Operator")).await;
    b.shot("operator").await;
}

/// The auditor verifies the chain and replays a decision.
async fn auditor_view(b: &Browser, s: &Scene, answer: &Value) {
    sign_out(b).await;
    sign_in(b, &s.auditor, "auditor").await;
    b.click("#verify").await;
    b.wait_text("#verify-result", |t| t.starts_with("Chain intact"))
        .await;
    let sec = first(answer, "RESTRICT");
    let id = sec["section_id"].as_str().unwrap();
    b.click(&format!("#sections tr[data-section=\"{id}\"]"))
        .await;
    b.wait_text("#decision-id", |t| {
        t == sec["decision_id"].as_str().unwrap()
    })
    .await;
    b.click("#replay").await;
    b.wait_text("#replay-result", |t| t.starts_with("Replay identical"))
        .await;
    b.shot("auditor").await;
}

async fn scene(db: &TestDb) -> Scene {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let operator = app.token(Role::Operator).await;
    let auditor = app.token(Role::Auditor).await;
    Scene {
        app,
        dispatcher,
        operator,
        auditor,
    }
}

async fn console_scenario(db: &TestDb, screenshots: bool) {
    let Some(b) = Browser::start(screenshots).await else {
        return;
    };
    let mut s = scene(db).await;
    b.client.goto(&s.app.url("/console")).await.unwrap();
    b.viewport(1280, 800).await;
    b.wait_text("#signin-title", |t| t == "Sign in").await;
    b.shot("sign-in").await;
    sign_in(&b, &s.dispatcher, "dispatcher").await;
    let answer = live_update(&b, &s).await;
    b.shot("live-stop-restrict").await;
    table_filter_and_sort(&b, &answer).await;
    section_panel(&b, &answer).await;
    b.shot("section-panel").await;
    time_slider(&b, &s, &answer).await;
    release(&b, &s, &answer).await;
    b.shot("released").await;
    operator_view(&b, &s, &answer).await;
    auditor_view(&b, &s, &answer).await;
    b.viewport(820, 1180).await;
    b.wait_text("#live", |t| t.starts_with("live")).await;
    b.shot("tablet").await;
    b.viewport(1280, 800).await;
    s.app.shutdown().await;
    b.wait_text("#live", |t| t.starts_with("connection lost"))
        .await;
    b.shot("connection-lost").await;
    b.close().await;
}

/// The scenario on SQLite (with screenshots), then on PostgreSQL when
/// configured: one after the other, one browser at a time.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn console_in_chromium() {
    eprintln!("console scenario on SQLite");
    console_scenario(&TestDb::sqlite(), true).await;
    if let Some(db) = TestDb::postgres().await {
        eprintln!("console scenario on PostgreSQL");
        console_scenario(&db, false).await;
    }
}

#[tokio::test]
async fn console_assets_are_served_as_declared() {
    assets::served_as_declared().await;
}

#[test]
fn console_calls_only_declared_endpoints() {
    assets::calls_only_declared_endpoints();
}
