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
#[path = "console_browser/live.rs"]
mod live;
#[path = "console_browser/tiles.rs"]
mod tiles;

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
pub fn shown(recommendation: &Value, speed_kmh: &Value) -> String {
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
    scheduler: tokio::task::JoinHandle<()>,
    dispatcher: String,
    operator: String,
    auditor: String,
}

pub async fn sign_in(b: &Browser, token: &str, role: &str) {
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
    status_at(s, section, None).await
}

/// The service's status of `section` at `at` (None: now).
async fn status_at(s: &Scene, section: &str, at: Option<OffsetDateTime>) -> Value {
    let query = at
        .map(|t| format!("?at={}", t.format(&Rfc3339).unwrap().replace('+', "%2B")))
        .unwrap_or_default();
    s.app
        .get(&format!("/v1/sections/{section}/status{query}"))
        .bearer_auth(&s.operator)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap()
}

/// A track's answer and what the page must show for it.
pub struct Submitted {
    pub answer: Value,
    /// The sections it made active (window started), with their status text.
    pub active: BTreeMap<String, String>,
    /// When the answer came ([`live::now_ms`]).
    pub answered_ms: i64,
}

/// Submit the near track; wait until the page shows every section the
/// answer made active as the answer says (table and map label), and every
/// other section clear.
pub async fn submit_and_see(b: &Browser, app: &TestApp, dispatcher: &str) -> Submitted {
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(dispatcher)
        .json(&near_track())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let answer: Value = r.json().await.unwrap();
    let answered_ms = live::now_ms();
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
    Submitted {
        answer,
        active: expected,
        answered_ms,
    }
}

/// Submit the track on the streaming page: the crossing sections change
/// through the stream, within 2 s, with no status poll.
async fn live_update(b: &Browser, s: &Scene) -> Value {
    live::wait_streaming(b).await;
    live::forget_requests(b).await;
    let seen = submit_and_see(b, &s.app, &s.dispatcher).await;
    let ids: Vec<&String> = seen.active.keys().collect();
    live::came_through_stream(b, &ids, seen.answered_ms).await;
    seen.answer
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
    let minutes = (end - now).whole_seconds() / 60 + 2;
    assert!(
        minutes <= 60,
        "the window ends beyond the slider: {minutes} min"
    );
    let later = status_at(s, id, Some(end + time::Duration::seconds(1))).await;
    assert_eq!(later["recommendation"], Value::Null, "{later}");
    let before = shown(
        &sec["evaluation"]["recommendation"],
        &sec["evaluation"]["speed_kmh"],
    );
    let row = format!("#sections tr[data-section=\"{id}\"] td:nth-child(4)");
    b.wait_text(&row, |t| t == before).await;
    set_slider(b, minutes).await;
    b.wait_text(&row, |t| t == "clear").await;
    b.shot("slider").await;
    b.click("#now").await;
    b.wait_text(&row, |t| t == before).await;
}

/// A second vortex, 12 km west of CL-15 and moving east: its corridor
/// reaches the line minutes from now. A section clear now shows the
/// answer's STOP / RESTRICT with the slider a minute past the window's
/// start (as `status?at=` says too), and clear again at "now".
async fn window_opens(b: &Browser, s: &Scene) {
    let mut t = track_now(include_str!("../data/tracks/crossing-bridge.json"), 0);
    t["vortex_id"] = json!("V-0002");
    t["centre"] = json!({"lat_deg": 38.94, "lon_deg": 139.71});
    let r = s
        .app
        .post("/v1/vortex-tracks")
        .bearer_auth(&s.dispatcher)
        .json(&t)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let answer: Value = r.json().await.unwrap();
    let now = OffsetDateTime::now_utc();
    let sec = answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|x| x["evaluation"]["recommendation"] != "CONTINUE")
        .filter(|x| time_of(&x["window"]["start"]) > now + time::Duration::minutes(1))
        .min_by_key(|x| time_of(&x["window"]["start"]))
        .unwrap_or_else(|| panic!("no window opening later: {answer}"));
    let id = sec["section_id"].as_str().unwrap();
    let start = time_of(&sec["window"]["start"]);
    let minutes = (start - now).whole_seconds() / 60 + 2;
    let at = now + time::Duration::minutes(minutes);
    assert!(minutes <= 60, "the window opens beyond the slider");
    assert!(at < time_of(&sec["window"]["end"]), "{sec}");
    let want = shown(
        &sec["evaluation"]["recommendation"],
        &sec["evaluation"]["speed_kmh"],
    );
    let then = status_at(s, id, Some(at)).await;
    assert_eq!(shown(&then["recommendation"], &then["speed_kmh"]), want);
    let row = format!("#sections tr[data-section=\"{id}\"] td:nth-child(4)");
    b.wait_text(&row, |t| t == "clear").await;
    set_slider(b, minutes).await;
    b.wait_text(&row, |t| t == want).await;
    b.shot("window-opens").await;
    b.click("#now").await;
    b.wait_text(&row, |t| t == "clear").await;
}

/// Move the slider to `minutes` from now, as a pointer would.
async fn set_slider(b: &Browser, minutes: i64) {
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
}

/// The holding places marked H are the sections whose governing decision
/// says a standing train is safe there (`GET /v1/status`, then each
/// governing record's `standing_safe`).
async fn holding_places(b: &Browser, s: &Scene) {
    let line: Value = s
        .app
        .get("/v1/status?line=coastal")
        .bearer_auth(&s.operator)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let mut want = Vec::new();
    for sec in line["sections"].as_array().unwrap() {
        let g = &sec["governing"];
        if g.is_null() || g["kind"] == "release" {
            continue;
        }
        let d = g["decision_id"].as_str().unwrap();
        let record: Value = s
            .app
            .get(&format!("/v1/decisions/{d}"))
            .bearer_auth(&s.operator)
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if record["record"]["assessment"]["section"]["evaluation"]["standing_safe"] == true {
            want.push(sec["section_id"].clone());
        }
    }
    assert!(!want.is_empty(), "no holding place to see: {line}");
    b.wait_for(
        "the holding places",
        "return [...document.querySelectorAll('text.holding')]\
           .filter((t) => t.textContent === 'H').map((t) => t.dataset.section);",
        |v| v == &json!(want),
    )
    .await;
}

/// WebDriver key codes.
const TAB: &str = "\u{e004}";
const ENTER: &str = "\u{e007}";
const ESCAPE: &str = "\u{e00c}";
const ARROW_LEFT: &str = "\u{e012}";
const ARROW_RIGHT: &str = "\u{e014}";

async fn press(b: &Browser, key: &str) {
    let e = b.client.active_element().await.unwrap();
    e.send_keys(key).await.unwrap();
}

/// The focused element's id, or its section for a table row.
async fn focused(b: &Browser) -> Value {
    b.js(
        "const e = document.activeElement; return e.tagName === 'TR' ? `row ${e.dataset.section}` : e.id;",
        vec![],
    )
    .await
}

/// With the keyboard alone: Tab from the filters reaches the table rows;
/// Enter opens a row's panel and focuses it; Tab reaches its close button,
/// Enter on it closes the panel and gives the focus back to the row; Space
/// opens it again, Escape closes it. The slider moves with the arrow keys.
async fn keyboard(b: &Browser) {
    b.js("document.getElementById('filter-status').focus();", vec![])
        .await;
    let mut row = None;
    for _ in 0..12 {
        press(b, TAB).await;
        if let Some(r) = focused(b)
            .await
            .as_str()
            .and_then(|f| f.strip_prefix("row "))
        {
            row = Some(r.to_string());
            break;
        }
    }
    let id = row.expect("Tab reaches a table row");
    let on_row = json!(format!("row {id}"));
    press(b, ENTER).await;
    b.wait_text("#panel-title", |t| t.starts_with(&id)).await;
    b.wait_for(
        "the panel focused",
        "return document.activeElement.id;",
        |v| v == "panel",
    )
    .await;
    press(b, TAB).await;
    assert_eq!(focused(b).await, "panel-close");
    press(b, ENTER).await;
    assert!(!b.displayed("#panel").await);
    assert_eq!(focused(b).await, on_row);
    press(b, " ").await;
    b.wait_for(
        "the panel focused",
        "return document.activeElement.id;",
        |v| v == "panel",
    )
    .await;
    press(b, ESCAPE).await;
    assert!(!b.displayed("#panel").await);
    assert_eq!(focused(b).await, on_row);
    b.js("document.getElementById('slider').focus();", vec![])
        .await;
    press(b, ARROW_RIGHT).await;
    b.wait_text("#slider-time", |t| t.starts_with("now + 1 min"))
        .await;
    press(b, ARROW_LEFT).await;
    b.wait_text("#slider-time", |t| t == "now").await;
}

/// At the window's size the page needs no horizontal scrolling, and the
/// map and the table are on screen.
async fn fits(b: &Browser) {
    let v = b
        .js(
            "const inView = (id) => { const r = document.getElementById(id).getBoundingClientRect(); \
               return r.width > 0 && r.left >= 0 && r.right <= window.innerWidth && r.top < window.innerHeight; }; \
             return [document.documentElement.scrollWidth <= window.innerWidth, inView('map'), inView('sections')];",
            vec![],
        )
        .await;
    assert_eq!(v, json!([true, true, true]), "the page does not fit");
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
    let app = TestApp::spawn_with(db, live::config(), |r| r).await;
    let scheduler = live::scheduler(&app);
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let operator = app.token(Role::Operator).await;
    let auditor = app.token(Role::Auditor).await;
    Scene {
        app,
        scheduler,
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
    tiles::no_tiles(&b).await;
    let answer = live_update(&b, &s).await;
    b.shot("live-stop-restrict").await;
    fits(&b).await;
    table_filter_and_sort(&b, &answer).await;
    keyboard(&b).await;
    section_panel(&b, &answer).await;
    holding_places(&b, &s).await;
    b.shot("section-panel").await;
    time_slider(&b, &s, &answer).await;
    window_opens(&b, &s).await;
    release(&b, &s, &answer).await;
    b.shot("released").await;
    operator_view(&b, &s, &answer).await;
    auditor_view(&b, &s, &answer).await;
    b.viewport(820, 1180).await;
    b.wait_text("#live", |t| t.starts_with("live")).await;
    fits(&b).await;
    b.shot("tablet").await;
    b.viewport(1280, 800).await;
    let sec = first(&answer, "RESTRICT");
    let changed = (
        sec["section_id"].as_str().unwrap(),
        sec["decision_id"].as_str().unwrap(),
    );
    live::lost_and_resumed(
        &b,
        db,
        (&mut s.app, &mut s.scheduler),
        &s.dispatcher,
        changed,
    )
    .await;
    if screenshots {
        // Once: what the page does does not depend on the backend.
        live::polls_without_stream(&b).await;
        tiles::tiles_under_the_lines(&b).await;
    }
    s.scheduler.abort();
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
