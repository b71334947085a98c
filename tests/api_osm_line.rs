//! The line imported from the Liechtenstein extract (`tests/fixtures/osm/`,
//! © OpenStreetMap contributors, ODbL 1.0) in the service, on both
//! backends: `PUT /v1/lines/{id}` takes the importer's document unchanged,
//! and a vortex crossing the line near the Rhine bridge is evaluated with
//! the bridges governing, every result saying that the section's data is
//! estimated; a 1067 mm car on the 1435 mm line is STOP for its gauge.

mod common;

use common::{TestApp, TestDb, track_now};
use serde_json::Value;
use std::path::Path;
use tornado_guard::access::Role;
use tornado_guard::import::osm::document::{ImportOptions, import};
use tornado_guard::import::osm::read::read_file;
use tornado_guard::import::osm::sections::{SectionOptions, source};

/// The Liechtenstein line as `line import-osm … --default-speed-kmh 100
/// --rolling-stock ID` writes it.
fn imported_line(line_id: &str, rolling_stock: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/osm/liechtenstein-2013-08-03.osm.pbf");
    let ways = read_file(&path).unwrap();
    let options = ImportOptions {
        filters: vec![],
        bbox: None,
        name: Some(format!("Feldkirch–Buchs ({rolling_stock})")),
        sections: SectionOptions {
            line_id: line_id.into(),
            max_section_m: 2000.0,
            default_speed_kmh: Some(100.0),
            default_gauge_mm: None,
            rolling_stock: vec![rolling_stock.into()],
            source: source("liechtenstein-2013-08-03.osm.pbf"),
        },
    };
    serde_json::to_value(import(&ways, &options).unwrap().line).unwrap()
}

async fn put(app: &TestApp, token: &str, path: &str, body: &Value) -> u16 {
    let r = app
        .client
        .put(app.url(path))
        .bearer_auth(token)
        .json(body)
        .send()
        .await
        .unwrap();
    r.status().as_u16()
}

on_both_backends!(imported_line_is_served_and_evaluated);

async fn imported_line_is_served_and_evaluated(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let admin = app.token(Role::Admin).await;
    for (id, text) in [
        (
            "shinkansen-car",
            include_str!("../data/rolling-stock/shinkansen-car.json"),
        ),
        (
            "commuter-lead-car",
            include_str!("../data/rolling-stock/commuter-lead-car.json"),
        ),
    ] {
        let body: Value = serde_json::from_str(text).unwrap();
        assert_eq!(
            put(&app, &admin, &format!("/v1/rolling-stock/{id}"), &body).await,
            201
        );
    }
    let line = imported_line("fk", "shinkansen-car");
    assert_eq!(put(&app, &admin, "/v1/lines/fk", &line).await, 201);
    let got: Value = app
        .get("/v1/lines/fk")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(got["line"], line, "served as imported");
    let narrow = imported_line("fk-narrow", "commuter-lead-car");
    assert_eq!(put(&app, &admin, "/v1/lines/fk-narrow", &narrow).await, 201);

    let dispatcher = app.token(Role::Dispatcher).await;
    let track = track_now(include_str!("fixtures/osm/track-crossing-rhine.json"), 5);
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&track)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let answer: Value = r.json().await.unwrap();
    let sections = answer["sections"].as_array().unwrap();
    let (wide, narrow): (Vec<&Value>, Vec<&Value>) =
        sections.iter().partition(|s| s["line"]["id"] == "fk");
    let structure = |s: &Value| {
        let id = s["section_id"].as_str().unwrap();
        let f = line["features"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["id"] == id)
            .unwrap();
        f["properties"]["structure"]["kind"]
            .as_str()
            .unwrap()
            .to_string()
    };
    let bridges: Vec<f64> = wide
        .iter()
        .filter(|s| structure(s) == "bridge")
        .map(|s| severity(s))
        .collect();
    let flats: Vec<f64> = wide
        .iter()
        .filter(|s| structure(s) == "flat")
        .map(|s| severity(s))
        .collect();
    // The corridor covers the bridges of the line's south-western end, the
    // Rhine bridge (fk-1-028) among them (docs/lines.md shows them): each is
    // more restricted than any flat section.
    assert!(bridges.len() >= 5, "{bridges:?}");
    assert!(!flats.is_empty());
    let least_bridge = bridges.iter().copied().fold(f64::INFINITY, f64::min);
    let most_flat = flats.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(
        least_bridge > most_flat,
        "bridges {bridges:?}, flat {flats:?}"
    );
    for s in &wide {
        for r in s["evaluation"]["rolling_stock"].as_array().unwrap() {
            assert_eq!(
                r["section_data_quality"], "estimated",
                "{}",
                s["section_id"]
            );
            assert_eq!(r["data_quality"], "representative");
        }
    }
    // The stored record says it too.
    let auditor = app.token(Role::Auditor).await;
    let id = wide[0]["decision_id"].as_str().unwrap();
    let d: Value = app
        .get(&format!("/v1/decisions/{id}"))
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let stored = &d["record"]["assessment"]["section"]["evaluation"]["rolling_stock"][0];
    assert_eq!(stored["section_data_quality"], "estimated");
    // The 1067 mm commuter car on the 1435 mm line: STOP, for its gauge.
    assert_eq!(narrow.len(), wide.len());
    for s in narrow {
        assert_eq!(s["evaluation"]["recommendation"], "STOP");
        let reason = s["evaluation"]["reasons"][0].as_str().unwrap();
        assert!(
            reason.contains("1067 mm gauge, the section is 1435 mm"),
            "{reason}"
        );
    }
}

/// Greater is more restrictive: CONTINUE 0, RESTRICT 1000 − speed, STOP 2000.
fn severity(s: &Value) -> f64 {
    let e = &s["evaluation"];
    match e["recommendation"].as_str().unwrap() {
        "CONTINUE" => 0.0,
        "RESTRICT" => 1000.0 - e["speed_kmh"].as_f64().unwrap(),
        "STOP" => 2000.0,
        other => panic!("{other}"),
    }
}
