//! `POST /v1/radar/nexrad-level3` on both backends, with the real products
//! of `tests/fixtures/nexrad/` (US National Weather Service data; see
//! `SOURCES.md` there for where each comes from and its licence).
//!
//! End to end: the KLOT MDA product of 2021-06-21 04:22:17, retimed to now,
//! against a line with one section placed 1.5 km ahead of circulation 442
//! (the scan's centre 41.13324° N, 89.86262° W, moving toward 080° at
//! 15.4 m/s with V_max 41.2 m/s: `docs/radar.md`, "The tracks of the KLOT
//! pair") and one section 600 km away, in Kansas. Circulation 442's answer
//! must hold STOP or RESTRICT for the first section; no track may affect
//! the second except with CONTINUE.

mod common;

use common::{TestApp, TestDb, raw_execute, stored_decisions};
use serde_json::{Value, json};
use tornado_guard::access::Role;
use tornado_guard::canonical::sha256_hex;

on_both_backends!(
    a_product_stops_the_section_under_its_circulation,
    a_damaged_product_is_refused_and_stores_nothing,
    an_empty_product_is_a_scan_that_found_nothing,
    only_dispatchers_post_products,
    a_changed_stored_product_is_not_served,
);

const ENDPOINT: &str = "/v1/radar/nexrad-level3";

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(format!(
        "{}/tests/fixtures/nexrad/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn klot() -> Vec<u8> {
    fixture("LOT_NMD_2021_06_21_04_22_17")
}

/// The line: IL-01 north–south 1.5 km east of circulation 442 (the way it
/// moves), 2.8 km long; KS-01 near Salina, Kansas, far from the radar, at
/// km 100 of the line (sections in km order).
fn line() -> Value {
    let section = |id: &str, km_start: f64, coordinates: Value| {
        json!({
            "type": "Feature",
            "id": id,
            "geometry": {"type": "LineString", "coordinates": coordinates},
            "properties": {
                "name": id,
                "km_start": km_start, "km_end": km_start + 2.8,
                "line_speed_kmh": 120.0,
                "structure": {"kind": "flat"},
                "rolling_stock": ["commuter-lead-car"]
            }
        })
    };
    json!({
        "type": "FeatureCollection",
        "name": "Radar test line",
        "features": [
            section("IL-01", 0.0, json!([[-89.8448, 41.1207], [-89.8448, 41.1459]])),
            section("KS-01", 100.0, json!([[-97.61, 38.83], [-97.61, 38.855]])),
        ]
    })
}

async fn load(app: &TestApp) {
    let admin = app.token(Role::Admin).await;
    let car: Value =
        serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap();
    for (path, body) in [
        ("/v1/rolling-stock/commuter-lead-car", car),
        ("/v1/lines/radar-test", line()),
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

/// Every (vortex, section, recommendation) of an answer.
fn verdicts(answer: &Value) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    for t in answer["tracks"].as_array().unwrap() {
        for s in t["sections"].as_array().unwrap() {
            out.push((
                t["vortex_id"].as_str().unwrap().to_string(),
                s["section_id"].as_str().unwrap().to_string(),
                s["evaluation"]["recommendation"]
                    .as_str()
                    .unwrap()
                    .to_string(),
            ));
        }
    }
    out
}

async fn a_product_stops_the_section_under_its_circulation(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let auditor = app.token(Role::Auditor).await;
    let product = klot();
    let sha = sha256_hex(&product);

    let (status, first) = post(&app, &dispatcher, "?retime=true", product.clone()).await;
    assert_eq!(status, 201, "{first}");
    assert_eq!(first["product_sha256"], sha.as_str());
    assert_eq!(first["product_code"], 141);
    assert_eq!(first["radar_id"], "nexrad:LOT");
    // 25 tracks: `docs/radar.md` ("The tracks of the KLOT pair").
    assert_eq!(first["tracks"].as_array().unwrap().len(), 25);
    let all = verdicts(&first);
    let under: Vec<&(String, String, String)> = all
        .iter()
        .filter(|(v, s, _)| v == "nexrad:LOT:mda:442" && s == "IL-01")
        .collect();
    assert_eq!(under.len(), 1, "{all:?}");
    assert!(
        ["STOP", "RESTRICT"].contains(&under[0].2.as_str()),
        "{all:?}"
    );
    assert!(
        all.iter().all(|(_, s, r)| s != "KS-01" || r == "CONTINUE"),
        "{all:?}"
    );
    let track = first["tracks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["vortex_id"] == "nexrad:LOT:mda:442")
        .unwrap();
    assert_eq!(track["radar"]["product_sha256"], sha.as_str());
    let decision = track["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["section_id"] == "IL-01")
        .unwrap()["decision_id"]
        .as_str()
        .unwrap()
        .to_string();

    // The decision record holds the product's hash and the mapping.
    let stored = stored_decisions(app.store.as_ref(), 0, 10_000).await;
    let record: Value = serde_json::from_str(
        &stored
            .iter()
            .find(|d| d.index.id.to_string() == decision)
            .unwrap()
            .record,
    )
    .unwrap();
    let radar = &record["inputs"]["radar"];
    assert_eq!(radar["product_sha256"], sha.as_str(), "{record}");
    assert_eq!(radar["product_code"], 141);
    assert_eq!(radar["volume_scan_time"], "2021-06-21T04:22:17Z");
    assert_eq!(radar["mapping"]["min_strength_rank"], 5);
    assert!(radar["retimed_by_s"].as_i64().unwrap() > 0);

    // The product's own chain entry, last of its ingest, names its 25
    // tracks and their track entries.
    let entry = product_entry(&app, &sha).await;
    let named = entry["tracks"].as_array().unwrap();
    assert_eq!(named.len(), 25, "{entry}");
    assert_eq!(entry["mapping"], radar["mapping"]);
    assert_eq!(entry["retimed_by_s"], radar["retimed_by_s"]);
    let track_entries: Vec<Value> = app
        .store
        .entries_after(0, 10_000)
        .await
        .unwrap()
        .iter()
        .map(|e| serde_json::from_str(&e.record).unwrap())
        .filter(|r: &Value| r["kind"] == "track")
        .collect();
    for n in named {
        assert!(
            track_entries
                .iter()
                .any(|t| t["id"] == n["track_entry"] && t["track_hash"] == n["track_hash"]),
            "{n}"
        );
    }

    // The same product again: the same answer, nothing written.
    let (status, again) = post(&app, &dispatcher, "?retime=true", product.clone()).await;
    assert_eq!(status, 200, "{again}");
    assert_eq!(again, first);
    let (status, plain) = post(&app, &dispatcher, "", product).await;
    assert_eq!((status, &plain), (200, &first));
    assert_eq!(
        stored_decisions(app.store.as_ref(), 0, 10_000).await.len(),
        stored.len()
    );

    // Replay: the stored product decoded and mapped again gives the track
    // and the decision.
    let r = app
        .post(&format!("/v1/decisions/{decision}/replay"))
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let report: Value = r.json().await.unwrap();
    assert_eq!(report["identical"], true, "{report}");
    assert_eq!(report["radar"]["product_sha256"], sha.as_str(), "{report}");
    assert_eq!(report["radar"]["track_reproduced"], true, "{report}");
    assert_eq!(
        report["radar"]["derived_track_hash"], track["track_hash"],
        "{report}"
    );
}

/// A cut and a changed product: 422 naming the block and byte, nothing
/// stored. The cut at 1000 bytes is `docs/radar.md`'s example (the message
/// header block at byte 38 states 8114 bytes).
async fn a_damaged_product_is_refused_and_stores_nothing(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let before = app.store.entries_after(0, 10_000).await.unwrap().len();
    let product = klot();
    // The message header follows the two header lines (each ended CR CR LF):
    // its first halfword is the message code (141); 1 is not the product's.
    let header_end = product
        .windows(3)
        .enumerate()
        .filter(|(_, w)| w == b"\r\r\n")
        .nth(1)
        .unwrap()
        .0
        + 3;
    let mut changed = product.clone();
    changed[header_end..header_end + 2].copy_from_slice(&1i16.to_be_bytes());
    for (body, block) in [
        (product[..1000].to_vec(), "message header block, byte 38"),
        (changed, "byte"),
        (Vec::new(), "byte 0"),
    ] {
        let sha = sha256_hex(&body);
        let (status, problem) = post(&app, &dispatcher, "?retime=true", body).await;
        assert_eq!(status, 422, "{problem}");
        let detail = problem.to_string();
        assert!(detail.contains(block), "{problem}");
        assert!(app.store.radar_product(&sha).await.unwrap().is_none());
    }
    assert_eq!(
        app.store.entries_after(0, 10_000).await.unwrap().len(),
        before
    );
    // Not retimed, a 2021 scan is far from the clock: refused, nothing stored.
    let (status, problem) = post(&app, &dispatcher, "", klot()).await;
    assert_eq!(status, 422, "{problem}");
    assert!(
        problem.to_string().contains("/tracks/0/observed_at"),
        "{problem}"
    );
    assert!(
        app.store
            .radar_product(&sha256_hex(klot()))
            .await
            .unwrap()
            .is_none()
    );
    let (status, problem) = post(&app, &dispatcher, "?retime=yes", klot()).await;
    assert_eq!(status, 422, "{problem}");
    assert!(problem.to_string().contains("/query/retime"), "{problem}");
    assert_eq!(
        app.store.entries_after(0, 10_000).await.unwrap().len(),
        before
    );
}

/// KBMX 2015-01-02 02:05 MDA has no circulation (`docs/radar.md`): 201
/// with no tracks, stored; again 200.
async fn an_empty_product_is_a_scan_that_found_nothing(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let product = fixture("KBMX_SDUS34_NMDBMX_201501020205");
    let (status, answer) = post(&app, &dispatcher, "", product.clone()).await;
    assert_eq!(status, 201, "{answer}");
    assert_eq!(answer["tracks"], json!([]));
    assert_eq!(answer["radar_id"], "nexrad:BMX");
    assert_eq!(answer["retimed_by_s"], 0);
    let stored = app
        .store
        .radar_product(&sha256_hex(&product))
        .await
        .unwrap();
    assert_eq!(stored.unwrap().0.product, product);
    // Its chain entry says the scan found nothing; verification covers it.
    let entry = product_entry(&app, &sha256_hex(&product)).await;
    assert_eq!(entry["tracks"], json!([]), "{entry}");
    assert_eq!(entry["product_code"], 141);
    let (status, again) = post(&app, &dispatcher, "", product).await;
    assert_eq!((status, again), (200, answer));
    let auditor = app.token(Role::Auditor).await;
    let verify: Value = app
        .get("/v1/audit/verify")
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(verify["status"], "intact", "{verify}");
    assert_eq!(verify["radar_products_checked"], 1, "{verify}");
}

/// The `radar_product` chain entry of the product with this SHA-256.
async fn product_entry(app: &TestApp, sha256: &str) -> Value {
    let entries = app.store.entries_after(0, 10_000).await.unwrap();
    let found: Vec<Value> = entries
        .iter()
        .map(|e| serde_json::from_str::<Value>(&e.record).unwrap())
        .filter(|r| r["kind"] == "radar_product" && r["product_sha256"] == sha256)
        .collect();
    assert_eq!(found.len(), 1, "{found:?}");
    found.into_iter().next().unwrap()
}

/// Dispatchers only (`operations.md` §7, as `POST /v1/vortex-tracks`);
/// no token 401; a body not declared octet-stream 415.
async fn only_dispatchers_post_products(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let product = fixture("KBMX_SDUS34_NMDBMX_201501020205");
    for (role, expected) in [
        (Role::Admin, 403),
        (Role::Auditor, 403),
        (Role::Operator, 403),
        (Role::Dispatcher, 201),
    ] {
        let token = app.token(role).await;
        let (status, body) = post(&app, &token, "", product.clone()).await;
        assert_eq!(status, expected, "{role:?}: {body}");
    }
    let r = app
        .post(ENDPOINT)
        .header("content-type", "application/octet-stream")
        .body(product.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 401);
    let dispatcher = app.token(Role::Dispatcher).await;
    let r = app
        .post(ENDPOINT)
        .bearer_auth(&dispatcher)
        .header("content-type", "application/json")
        .body(product)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 415);
}

/// Stored bytes changed behind the service's back (triggers lifted): the
/// product is not served, neither to a repeat nor to a replay.
async fn a_changed_stored_product_is_not_served(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let auditor = app.token(Role::Auditor).await;
    let (status, answer) = post(&app, &dispatcher, "?retime=true", klot()).await;
    assert_eq!(status, 201, "{answer}");
    let decision = answer["tracks"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|t| t["sections"].as_array().unwrap())
        .next()
        .expect("a section under circulation 442")["decision_id"]
        .as_str()
        .unwrap()
        .to_string();
    lift_triggers(db).await;
    let changed = raw_execute(db, &tamper_sql(db)).await.unwrap();
    assert_eq!(changed, 1);
    let (status, problem) = post(&app, &dispatcher, "?retime=true", klot()).await;
    assert_eq!(status, 503, "{problem}");
    assert!(problem.to_string().contains("audit chain"), "{problem}");
    let r = app
        .post(&format!("/v1/decisions/{decision}/replay"))
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 503);
    // Verification names the product whose row differs from its entry.
    let verify: Value = app
        .get("/v1/audit/verify")
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(verify["status"], "broken", "{verify}");
    let faults = verify["coverage_faults"].to_string();
    assert!(
        faults.contains(&format!(
            "radar product {}: product differs",
            sha256_hex(klot())
        )),
        "{verify}"
    );
}

/// The stored product without its last byte (on a BLOB or BYTEA both
/// `substr` and `substring` count bytes).
fn tamper_sql(db: &TestDb) -> String {
    match db {
        TestDb::Sqlite { .. } => {
            "UPDATE radar_products SET product = substr(product, 1, length(product) - 1)".into()
        }
        TestDb::Postgres { .. } => {
            "UPDATE radar_products SET product = substring(product from 1 for length(product) - 1)"
                .into()
        }
    }
}

async fn lift_triggers(db: &TestDb) {
    let statements: &[&str] = match db {
        TestDb::Sqlite { .. } => &[
            "DROP TRIGGER radar_products_no_update",
            "DROP TRIGGER radar_products_no_delete",
            "DROP TRIGGER radar_products_no_replace",
        ],
        TestDb::Postgres { .. } => &["ALTER TABLE radar_products DISABLE TRIGGER USER"],
    };
    for s in statements {
        raw_execute(db, s).await.unwrap();
    }
}
