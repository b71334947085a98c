//! A TVS product with a detection through `POST /v1/radar/nexrad-level3`
//! on both backends, with and without the storm-tracking product of its
//! scan. The TVS product is the real KBMX 2015-01-02 02:05:28 one with a
//! TVS added in storm cell B4 (`support/tvs_fixture.rs`); the storm-tracking
//! product is the real KBMX one of that scan, unchanged, whose cell B4
//! moves from 263° at 61 kt, i.e. toward 083° at 31.4 m/s.
//!
//! The line, placed from the TVS's position (the geodesic from the radar,
//! 33.172° N 86.770° W, along azimuth atan2(−95, −87) for hypot(−95, −87)
//! km: the fixture's packet 12): AHEAD, 3 km north–south across the path
//! 5 km from the TVS toward 083° (where B4 carries it within three
//! minutes); BEHIND, the same 12 km from it toward 263°, where a vortex
//! moving with B4 never goes.
//!
//! Expected, from `operations.md` §2.2 and the default `DecisionConfig`
//! (horizon 900 s, r₀ 500 m, σ 3 m/s) and `RadarTrackConfig` (u = 35 m/s):
//! with the companion the corridor follows the path and widens to
//! r_wind + 500 + 3 × 900 = r_wind + 3 200 m; AHEAD is STOP (no V_max),
//! BEHIND outside it (B4's forecasts beyond the horizon, at 30–60 min, are
//! named as data issues and held as fixed discs, all east of the TVS). Without, the corridor is the disc r_wind + 500 +
//! (3 + 35) × 900 = r_wind + 34 700 m about the TVS: both STOP, each
//! decision naming `motion_unknown`.

mod common;
#[path = "support/tvs_fixture.rs"]
mod tvs_fixture;

use common::{TestApp, TestDb};
use geographiclib_rs::{DirectGeodesic, Geodesic};
use serde_json::{Value, json};
use tornado_guard::access::Role;
use tornado_guard::canonical::sha256_hex;
use tvs_fixture::{COMPANION, b4, fixture};

on_both_backends!(
    a_tvs_with_its_storm_cell_stops_the_line_under_its_path,
    a_tvs_without_its_storm_cell_has_the_wide_corridor,
);

const ENDPOINT: &str = "/v1/radar/nexrad-level3";
const RADAR: (f64, f64) = (33.172, -86.77);

/// A point `s` m from (lat, lon) along azimuth `az`.
fn toward((lat, lon): (f64, f64), az: f64, s: f64) -> (f64, f64) {
    Geodesic::wgs84().direct(lat, lon, az, s)
}

fn tvs_centre() -> (f64, f64) {
    let (x, y) = (-95.0f64, -87.0f64);
    toward(
        RADAR,
        x.atan2(y).to_degrees().rem_euclid(360.0),
        x.hypot(y) * 1000.0,
    )
}

/// A 3 km north–south section centred at `at`.
fn section(id: &str, km_start: f64, at: (f64, f64)) -> Value {
    let (n, s) = (toward(at, 0.0, 1500.0), toward(at, 180.0, 1500.0));
    json!({
        "type": "Feature",
        "id": id,
        "geometry": {"type": "LineString", "coordinates": [[n.1, n.0], [s.1, s.0]]},
        "properties": {
            "name": id,
            "km_start": km_start, "km_end": km_start + 3.0,
            "line_speed_kmh": 120.0,
            "structure": {"kind": "flat"},
            "rolling_stock": ["commuter-lead-car"]
        }
    })
}

async fn load(app: &TestApp) {
    let admin = app.token(Role::Admin).await;
    let car: Value =
        serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap();
    let centre = tvs_centre();
    let line = json!({
        "type": "FeatureCollection",
        "name": "TVS test line",
        "features": [
            section("AHEAD", 0.0, toward(centre, 83.0, 5000.0)),
            section("BEHIND", 100.0, toward(centre, 263.0, 12_000.0)),
        ]
    });
    for (path, body) in [
        ("/v1/rolling-stock/commuter-lead-car", car),
        ("/v1/lines/tvs-test", line),
    ] {
        let r = app
            .client
            .put(app.url(path))
            .bearer_auth(&admin)
            .json(&body)
            .send()
            .await
            .unwrap();
        let status = r.status();
        assert_eq!(status, 201, "{path}: {}", r.text().await.unwrap());
    }
}

async fn post(app: &TestApp, token: &str, query: &str, body: Vec<u8>) -> (u16, Value) {
    let r = app
        .post(&format!("{ENDPOINT}{query}"))
        .bearer_auth(token)
        .header("content-type", "application/octet-stream")
        .body(body)
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    let text = r.text().await.unwrap();
    (
        status,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
    )
}

/// The product's one track, its sections' recommendations by section id.
fn the_track(answer: &Value) -> (&Value, Vec<(String, String)>) {
    let tracks = answer["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 1, "{answer}");
    let t = &tracks[0];
    assert_eq!(t["vortex_id"], "nexrad:BMX:tvs:B4", "{t}");
    let sections = t["sections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            (
                s["section_id"].as_str().unwrap().to_owned(),
                s["evaluation"]["recommendation"]
                    .as_str()
                    .unwrap()
                    .to_owned(),
            )
        })
        .collect();
    (t, sections)
}

fn issues(t: &Value) -> Vec<String> {
    t["data_issues"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|i| i["kind"].as_str().unwrap().to_owned())
        .collect()
}

async fn a_tvs_with_its_storm_cell_stops_the_line_under_its_path(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let sti = fixture(COMPANION);
    let (status, answer) = post(&app, &dispatcher, "", sti.clone()).await;
    assert_eq!((status, &answer["tracks"]), (201, &json!([])), "{answer}");

    let (status, answer) = post(&app, &dispatcher, "?retime=true", b4()).await;
    assert_eq!(status, 201, "{answer}");
    let (t, sections) = the_track(&answer);
    assert_eq!(t["radar"]["companion_sha256"], sha256_hex(&sti), "{t}");
    // No `motion_unknown`; B4's 30, 45 and 60 min forecasts lie beyond the
    // 900 s horizon, which `operations.md` §5 names (as for an MDA
    // circulation with its storm cell's forecasts).
    assert_eq!(issues(t), ["path_beyond_horizon"; 3], "{t}");
    let r_max = t["corridor"]["max_radius_m"].as_f64().unwrap();
    let r_wind = t["corridor"]["wind_radius_m"].as_f64().unwrap();
    assert!((r_max - (r_wind + 3200.0)).abs() < 1e-6, "{t}");
    assert_eq!(sections, [("AHEAD".to_owned(), "STOP".to_owned())], "{t}");
    let ahead = &t["sections"][0];
    assert!(
        ahead["window"]["closest_m"].as_f64().unwrap() < 100.0,
        "{ahead}"
    );

    // Replay: the stored TVS product mapped again with its recorded
    // companion gives the same track and decision.
    let auditor = app.token(Role::Auditor).await;
    let decision = ahead["decision_id"].as_str().unwrap();
    let r = app
        .post(&format!("/v1/decisions/{decision}/replay"))
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let report: Value = r.json().await.unwrap();
    assert_eq!(report["identical"], true, "{report}");
    assert_eq!(report["radar"]["track_reproduced"], true, "{report}");
    // The same product again: the stored answer.
    let (status, again) = post(&app, &dispatcher, "?retime=true", b4()).await;
    assert_eq!((status, &again), (200, &answer));
}

async fn a_tvs_without_its_storm_cell_has_the_wide_corridor(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let (status, answer) = post(&app, &dispatcher, "?retime=true", b4()).await;
    assert_eq!(status, 201, "{answer}");
    let (t, mut sections) = the_track(&answer);
    assert!(t["radar"].get("companion_sha256").is_none(), "{t}");
    assert_eq!(issues(t), ["motion_unknown"], "{t}");
    let r_max = t["corridor"]["max_radius_m"].as_f64().unwrap();
    let r_wind = t["corridor"]["wind_radius_m"].as_f64().unwrap();
    assert!((r_max - (r_wind + 34_700.0)).abs() < 1e-6, "{t}");
    sections.sort();
    assert_eq!(
        sections,
        [
            ("AHEAD".to_owned(), "STOP".to_owned()),
            ("BEHIND".to_owned(), "STOP".to_owned())
        ],
        "{t}"
    );
    for s in t["sections"].as_array().unwrap() {
        let kinds: Vec<&str> = s["data_issues"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i["kind"].as_str().unwrap())
            .collect();
        assert_eq!(kinds, ["motion_unknown"], "{s}");
    }
}
