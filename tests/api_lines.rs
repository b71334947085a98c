//! Lines and sections over HTTP on both backends: validation as a whole,
//! atomic versioned writes, ETag / If-Match, section lookup.

mod common;

use common::{TestApp, TestDb, assert_declared};
use serde_json::{Value, json};
use tornado_guard::access::Role;
use tornado_guard::store::MasterKind;

const PROBLEM: &str = "application/problem+json";

/// A section running north from (lon0, 38.90) for as long as its km range
/// (111.02 km per degree of latitude there), so that its chainage agrees
/// with its geometry.
fn section(id: &str, km: (f64, f64), lon0: f64) -> Value {
    let lat1 = 38.90 + (km.1 - km.0) / 111.02;
    json!({
        "type": "Feature",
        "id": id,
        "geometry": {"type": "LineString", "coordinates": [[lon0, 38.90], [lon0, lat1]]},
        "properties": {
            "name": format!("section {id}"),
            "km_start": km.0, "km_end": km.1,
            "line_speed_kmh": 120.0,
            "structure": {"kind": "bridge", "height_m": 12.0},
            "windbreak": false,
            "curves": [{"km_start": km.0, "km_end": km.0 + 0.5, "radius_m": 400.0, "cant_m": 0.105}],
            "rolling_stock": ["commuter-lead-car"]
        }
    })
}

fn line(sections: Vec<Value>) -> Value {
    json!({"type": "FeatureCollection", "name": "Test line", "fictional": true, "features": sections})
}

/// Rolling stock must exist before a line names it: store the shipped one
/// through the API, as an administrator would.
async fn store_rolling_stock(app: &TestApp, id: &str) {
    assert_eq!(id, "commuter-lead-car");
    let admin = app.token(Role::Admin).await;
    let body: Value =
        serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap();
    let r = app
        .client
        .put(app.url("/v1/rolling-stock/commuter-lead-car"))
        .bearer_auth(&admin)
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
}

on_both_backends!(
    versioned_writes_with_etags,
    validation_as_a_whole,
    sections_belong_to_one_line,
    roles_for_master_data,
    rolling_stock_documents,
);

async fn versioned_writes_with_etags(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    store_rolling_stock(&app, "commuter-lead-car").await;
    let admin = app.token(Role::Admin).await;
    let doc = line(vec![
        section("T-01", (0.0, 1.2), 139.80),
        section("T-02", (1.2, 3.0), 139.81),
    ]);

    let r = app
        .client
        .put(app.url("/v1/lines/test"))
        .bearer_auth(&admin)
        .json(&doc)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    assert_declared("PUT", "/v1/lines/{id}", 201, Some("application/json"));
    let etag1 = r.headers()["etag"].to_str().unwrap().to_string();
    let created: Value = r.json().await.unwrap();
    assert_eq!(created["version"], 1);
    assert_eq!(
        etag1,
        format!("\"{}\"", created["content_hash"].as_str().unwrap())
    );

    // GET gives the same version and ETag, and the document as sent.
    let r = app
        .get("/v1/lines/test")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["etag"].to_str().unwrap(), etag1);
    let got: Value = r.json().await.unwrap();
    assert_eq!(got["line"], doc);

    // The same document again, with If-Match: unchanged, still version 1.
    let r = app
        .client
        .put(app.url("/v1/lines/test"))
        .bearer_auth(&admin)
        .header("if-match", &etag1)
        .json(&doc)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.json::<Value>().await.unwrap()["version"], 1);

    // A change without If-Match: 428; with a stale one: 412.
    let mut changed = doc.clone();
    changed["features"][1]["properties"]["line_speed_kmh"] = json!(95);
    let r = app
        .client
        .put(app.url("/v1/lines/test"))
        .bearer_auth(&admin)
        .json(&changed)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 428);
    assert_eq!(r.headers()["content-type"], PROBLEM);
    assert_declared("PUT", "/v1/lines/{id}", 428, Some(PROBLEM));
    let r = app
        .client
        .put(app.url("/v1/lines/test"))
        .bearer_auth(&admin)
        .header("if-match", "\"0000\"")
        .json(&changed)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 412);
    assert_declared("PUT", "/v1/lines/{id}", 412, Some(PROBLEM));

    // With the current ETag: version 2, a new ETag; the old version is kept.
    let r = app
        .client
        .put(app.url("/v1/lines/test"))
        .bearer_auth(&admin)
        .header("if-match", &etag1)
        .json(&changed)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let etag2 = r.headers()["etag"].to_str().unwrap().to_string();
    assert_ne!(etag1, etag2);
    assert_eq!(r.json::<Value>().await.unwrap()["version"], 2);
    let old = app
        .store
        .master_by_hash(MasterKind::Line, "test", etag1.trim_matches('"'))
        .await
        .unwrap()
        .unwrap();
    assert_eq!(old.version, 1);
    assert_eq!(
        tornado_guard::canonical::sha256_hex(&old.body),
        old.content_hash,
        "hash covers the stored bytes"
    );

    // The section is served from the current line version.
    let r = app
        .get("/v1/sections/T-02")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let s: Value = r.json().await.unwrap();
    assert_eq!(s["line_id"], "test");
    assert_eq!(s["line_version"], 2);
    assert_eq!(s["section"]["properties"]["line_speed_kmh"], 95.0);
    let r = app
        .get("/v1/sections/nope")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
    assert_declared("GET", "/v1/sections/{id}", 404, Some(PROBLEM));

    let list: Value = app
        .get("/v1/lines")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list.as_array().unwrap().len(), 1);
    assert_eq!(list[0]["version"], 2);
}

async fn validation_as_a_whole(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    store_rolling_stock(&app, "commuter-lead-car").await;
    let admin = app.token(Role::Admin).await;
    let mut bad = line(vec![
        section("T-01", (0.0, 1.2), 139.80),
        section("T-02", (1.0, 3.0), 139.81),
    ]);
    bad["features"][0]["geometry"]["coordinates"] = json!([[139.8, 38.9]]);
    bad["features"][1]["properties"]["rolling_stock"] = json!(["commuter-lead-car", "ghost-train"]);
    let r = app
        .client
        .put(app.url("/v1/lines/test"))
        .bearer_auth(&admin)
        .json(&bad)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_declared("PUT", "/v1/lines/{id}", 422, Some(PROBLEM));
    let body: Value = r.json().await.unwrap();
    let pointers: Vec<&str> = body["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["pointer"].as_str().unwrap())
        .collect();
    assert!(
        pointers.contains(&"/features/0/geometry/coordinates"),
        "{pointers:?}"
    );
    assert!(
        pointers.contains(&"/features/1/properties/km_start"),
        "{pointers:?}"
    );
    // Unknown rolling stock is checked once the document itself is valid.
    let mut unknown_stock = line(vec![section("T-01", (0.0, 1.2), 139.80)]);
    unknown_stock["features"][0]["properties"]["rolling_stock"] = json!(["ghost-train"]);
    let r = app
        .client
        .put(app.url("/v1/lines/test"))
        .bearer_auth(&admin)
        .json(&unknown_stock)
        .send()
        .await
        .unwrap();
    let body: Value = r.json().await.unwrap();
    assert_eq!(
        body["errors"][0]["pointer"],
        "/features/0/properties/rolling_stock/0"
    );
    // Unknown fields are named.
    let mut extra = line(vec![section("T-01", (0.0, 1.2), 139.80)]);
    extra["features"][0]["properties"]["speed"] = json!(1);
    let r = app
        .client
        .put(app.url("/v1/lines/test"))
        .bearer_auth(&admin)
        .json(&extra)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let body: Value = r.json().await.unwrap();
    assert!(
        body["errors"][0]["pointer"]
            .as_str()
            .unwrap()
            .starts_with("/features/0/properties"),
        "{body}"
    );
    // A bad path id.
    let r = app
        .client
        .put(app.url("/v1/lines/bad%20id"))
        .bearer_auth(&admin)
        .json(&line(vec![section("T-01", (0.0, 1.2), 139.80)]))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    // Nothing was written.
    assert!(
        app.store
            .list_current_master(MasterKind::Line)
            .await
            .unwrap()
            .is_empty()
    );
    assert!(
        app.store
            .section_line(&"T-01".into())
            .await
            .unwrap()
            .is_none()
    );
}

async fn sections_belong_to_one_line(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    store_rolling_stock(&app, "commuter-lead-car").await;
    let admin = app.token(Role::Admin).await;
    let a = line(vec![section("X-01", (0.0, 1.0), 139.80)]);
    let r = app
        .client
        .put(app.url("/v1/lines/a"))
        .bearer_auth(&admin)
        .json(&a)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let b = line(vec![
        section("Y-01", (0.0, 1.0), 139.90),
        section("X-01", (1.0, 2.0), 139.91),
    ]);
    let r = app
        .client
        .put(app.url("/v1/lines/b"))
        .bearer_auth(&admin)
        .json(&b)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 409);
    assert_declared("PUT", "/v1/lines/{id}", 409, Some(PROBLEM));
    // Atomic: line b was not created, Y-01 belongs to nobody.
    assert!(
        app.store
            .current_master(MasterKind::Line, "b")
            .await
            .unwrap()
            .is_none()
    );
    assert!(
        app.store
            .section_line(&"Y-01".into())
            .await
            .unwrap()
            .is_none()
    );
    assert_eq!(
        app.store
            .section_line(&"X-01".into())
            .await
            .unwrap()
            .as_deref(),
        Some("a")
    );
}

async fn roles_for_master_data(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    store_rolling_stock(&app, "commuter-lead-car").await;
    let doc = line(vec![section("T-01", (0.0, 1.2), 139.80)]);
    for role in [Role::Dispatcher, Role::Operator, Role::Auditor] {
        let token = app.token(role).await;
        let r = app
            .client
            .put(app.url("/v1/lines/test"))
            .bearer_auth(&token)
            .json(&doc)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 403, "{role} may not write master data");
    }
    let admin = app.token(Role::Admin).await;
    let r = app
        .client
        .put(app.url("/v1/lines/test"))
        .bearer_auth(&admin)
        .json(&doc)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    for role in Role::ALL {
        let token = app.token(role).await;
        let r = app
            .get("/v1/lines/test")
            .bearer_auth(&token)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "{role} reads master data");
    }
    let r = app.get("/v1/lines/test").send().await.unwrap();
    assert_eq!(r.status(), 401);
}

async fn rolling_stock_documents(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let admin = app.token(Role::Admin).await;
    let operator = app.token(Role::Operator).await;
    let shinkansen: Value =
        serde_json::from_str(include_str!("../data/rolling-stock/shinkansen-car.json")).unwrap();
    let put = |id: &str, body: &Value| {
        app.client
            .put(app.url(&format!("/v1/rolling-stock/{id}")))
            .bearer_auth(&admin)
            .json(body)
    };
    // Bad values are named, and nothing is written.
    let mut bad = shinkansen.clone();
    bad["body_mass_kg"] = json!(-1.0);
    bad["secondary"]["lateral_stiffness_n_per_m"] = json!(0.0);
    let r = put("shinkansen-car", &bad).send().await.unwrap();
    assert_eq!(r.status(), 422);
    assert_declared("PUT", "/v1/rolling-stock/{id}", 422, Some(PROBLEM));
    let body: Value = r.json().await.unwrap();
    let pointers: Vec<&str> = body["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["pointer"].as_str().unwrap())
        .collect();
    assert!(pointers.contains(&"/body_mass_kg"), "{pointers:?}");
    assert!(
        pointers.contains(&"/secondary/lateral_stiffness_n_per_m"),
        "{pointers:?}"
    );
    let r = put("other-id", &shinkansen).send().await.unwrap();
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["errors"][0]["pointer"], "/id");
    // An id that is no plain path segment (hidden, or `..` in a store's
    // eyes) is refused at the path, whatever the body says.
    let mut hidden = shinkansen.clone();
    hidden["id"] = json!(".hidden");
    let r = put(".hidden", &hidden).send().await.unwrap();
    assert_eq!(r.status(), 422);
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["errors"][0]["pointer"], "/path/id");
    assert!(
        app.store
            .list_current_master(MasterKind::RollingStock)
            .await
            .unwrap()
            .is_empty()
    );
    // Created, read back identically by any role.
    let r = put("shinkansen-car", &shinkansen).send().await.unwrap();
    assert_eq!(r.status(), 201);
    assert_declared(
        "PUT",
        "/v1/rolling-stock/{id}",
        201,
        Some("application/json"),
    );
    let etag = r.headers()["etag"].to_str().unwrap().to_string();
    let r = app
        .get("/v1/rolling-stock/shinkansen-car")
        .bearer_auth(&operator)
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["etag"].to_str().unwrap(), etag);
    let got: Value = r.json().await.unwrap();
    assert_eq!(got["rolling_stock"], shinkansen);
    let list: Value = app
        .get("/v1/rolling-stock")
        .bearer_auth(&operator)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list[0]["id"], "shinkansen-car");
    // Operators may not write.
    let r = app
        .client
        .put(app.url("/v1/rolling-stock/shinkansen-car"))
        .bearer_auth(&operator)
        .json(&shinkansen)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 403);
}
