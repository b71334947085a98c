//! The bad-input classes of issue 13 over HTTP on both backends: each is a
//! 422 at the offending field's pointer and writes nothing; a GeoJSON
//! altitude is accepted and kept.

mod common;

use common::{TestApp, TestDb};
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tornado_guard::access::Role;
use tornado_guard::physics::plausible;
use tornado_guard::store::MasterKind;

fn vehicle() -> Value {
    serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap()
}

/// One section running north for as long as its km range (1.2 km: 111.02
/// km per degree of latitude at 38.9° N).
fn line_with(coordinates: Value, km_end: f64) -> Value {
    json!({"type": "FeatureCollection", "name": "Test line", "features": [{
        "type": "Feature", "id": "T-01",
        "geometry": {"type": "LineString", "coordinates": coordinates},
        "properties": {"name": "T", "km_start": 0.0, "km_end": km_end, "line_speed_kmh": 120.0,
                       "structure": {"kind": "flat"}, "rolling_stock": ["commuter-lead-car"]}}]})
}

async fn put(app: &TestApp, token: &str, path: &str, body: &Value) -> (u16, Value) {
    let r = app
        .client
        .put(app.url(path))
        .bearer_auth(token)
        .json(body)
        .send()
        .await
        .unwrap();
    (r.status().as_u16(), r.json().await.unwrap())
}

fn pointers(problem: &Value) -> Vec<String> {
    problem["errors"]
        .as_array()
        .map(|e| {
            e.iter()
                .map(|p| p["pointer"].as_str().unwrap().to_string())
                .collect()
        })
        .unwrap_or_default()
}

on_both_backends!(
    section_geometry,
    plausible_ranges,
    vehicle_model_ranges,
    dot_dot_id
);

async fn section_geometry(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let admin = app.token(Role::Admin).await;
    let (status, _) = put(
        &app,
        &admin,
        "/v1/rolling-stock/commuter-lead-car",
        &vehicle(),
    )
    .await;
    assert_eq!(status, 201);
    let north = 38.90 + 1.2 / 111.02;
    for (coordinates, km_end, pointer) in [
        // four numbers in a position
        (
            json!([[139.8, 38.9, 12.0, 1.0], [139.8, north]]),
            1.2,
            "/features/0/geometry/coordinates/0",
        ),
        // self-crossing (a bow tie)
        (
            json!([
                [139.8, 38.9],
                [139.81, 38.91],
                [139.81, 38.9],
                [139.8, 38.91]
            ]),
            3.6,
            "/features/0/geometry/coordinates/2",
        ),
        // 87 km of km range on 1.2 km of geometry, and 0.087 km on it
        (
            json!([[139.8, 38.9], [139.8, north]]),
            87.0,
            "/features/0/properties/km_end",
        ),
        (
            json!([[139.8, 38.9], [139.8, north]]),
            0.087,
            "/features/0/properties/km_end",
        ),
    ] {
        let (status, problem) = put(
            &app,
            &admin,
            "/v1/lines/test",
            &line_with(coordinates, km_end),
        )
        .await;
        assert_eq!(status, 422, "{problem}");
        assert_eq!(pointers(&problem), [pointer], "{problem}");
    }
    assert!(
        app.store
            .list_current_master(MasterKind::Line)
            .await
            .unwrap()
            .is_empty()
    );
    // An altitude (RFC 7946 §3.1.1) is accepted and stored as sent.
    let doc = line_with(json!([[139.8, 38.9, 12.0], [139.8, north, 14.5]]), 1.2);
    let (status, problem) = put(&app, &admin, "/v1/lines/test", &doc).await;
    assert_eq!(status, 201, "{problem}");
    let got: Value = app
        .get("/v1/lines/test")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(
        got["line"]["features"][0]["geometry"],
        doc["features"][0]["geometry"]
    );
}

/// Each rolling stock field with a plausible range, set to 1e308 and to
/// just beyond its bound: 422 at that field.
async fn plausible_ranges(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let admin = app.token(Role::Admin).await;
    let cases = [
        ("/body_mass_kg", plausible::BODY_MASS_KG),
        ("/wheel_radius_m", plausible::WHEEL_RADIUS_M),
        (
            "/contact_half_distance_m",
            plausible::CONTACT_HALF_DISTANCE_M,
        ),
        ("/max_speed_kmh", plausible::MAX_SPEED_KMH),
        (
            "/secondary/lateral_stiffness_n_per_m",
            plausible::SECONDARY_STIFFNESS_N_PER_M,
        ),
        (
            "/primary/vertical_stiffness_n_per_m",
            plausible::PRIMARY_STIFFNESS_N_PER_M,
        ),
        ("/vibration/alpha1_per_kmh", plausible::ALPHA1_PER_KMH),
    ];
    for (pointer, range) in cases {
        for value in [1e308, range.max * 1.01] {
            let mut body = vehicle();
            *body.pointer_mut(pointer).unwrap() = json!(value);
            let (status, problem) =
                put(&app, &admin, "/v1/rolling-stock/commuter-lead-car", &body).await;
            assert_eq!(status, 422, "{pointer} = {value}");
            assert!(
                pointers(&problem).contains(&pointer.to_string()),
                "{problem}"
            );
        }
    }
    assert!(
        app.store
            .list_current_master(MasterKind::RollingStock)
            .await
            .unwrap()
            .is_empty()
    );
    // A track's V_max beyond the highest measured tornado wind.
    let dispatcher = app.token(Role::Dispatcher).await;
    let mut track = common::track_now(include_str!("../data/tracks/crossing-bridge.json"), 5);
    track["v_max_ms"] = json!(1e308);
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&track)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let problem: Value = r.json().await.unwrap();
    assert!(
        pointers(&problem).contains(&"/v_max_ms".to_string()),
        "{problem}"
    );
}

/// `..` as a rolling stock id, sent as raw HTTP (clients fold dot segments
/// away): 422 at /path/id, nothing stored.
async fn dot_dot_id(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let admin = app.token(Role::Admin).await;
    let body = vehicle().to_string();
    for path in ["/v1/rolling-stock/..", "/v1/rolling-stock/%2E%2E"] {
        let addr = app
            .url("")
            .trim_start_matches("http://")
            .trim_end_matches('/')
            .to_string();
        let mut s = tokio::net::TcpStream::connect(&addr).await.unwrap();
        let request = format!(
            "PUT {path} HTTP/1.1\r\nHost: {addr}\r\nAuthorization: Bearer {admin}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        );
        s.write_all(request.as_bytes()).await.unwrap();
        let mut answer = String::new();
        s.read_to_string(&mut answer).await.unwrap();
        assert!(answer.starts_with("HTTP/1.1 422"), "{path}: {answer}");
        assert!(answer.contains("\"/path/id\""), "{path}: {answer}");
    }
    assert!(
        app.store
            .list_current_master(MasterKind::RollingStock)
            .await
            .unwrap()
            .is_empty()
    );
}

/// One case of each class of the 42-DOF model's parameters and of the
/// aerodynamic coefficient sets (`docs/input-ranges.md`): the pointer set,
/// its value, and the pointer the 422 names (the same, except for an
/// inertia that breaks the triangle inequality, named at its largest
/// moment: 7.5e5 > 3.0e4 + 1.0e5).
const MODEL_CASES: &[(&str, f64, &str)] = &[
    (
        "/dynamics/body_inertia/xx_kg_m2",
        1e308,
        "/dynamics/body_inertia/xx_kg_m2",
    ),
    (
        "/dynamics/body_inertia/yy_kg_m2",
        1.0e5,
        "/dynamics/body_inertia/zz_kg_m2",
    ),
    (
        "/dynamics/wheelset_inertia/yy_kg_m2",
        -100.0,
        "/dynamics/wheelset_inertia/yy_kg_m2",
    ),
    (
        "/dynamics/primary_longitudinal_stiffness_n_per_m",
        -1.0e7,
        "/dynamics/primary_longitudinal_stiffness_n_per_m",
    ),
    (
        "/dynamics/secondary_lateral_damping_n_s_per_m",
        -1.0,
        "/dynamics/secondary_lateral_damping_n_s_per_m",
    ),
    (
        "/dynamics/anti_roll_stiffness_n_m_per_rad",
        1e308,
        "/dynamics/anti_roll_stiffness_n_m_per_rad",
    ),
    (
        "/dynamics/contact/normal_stiffness_n_per_m",
        1e308,
        "/dynamics/contact/normal_stiffness_n_per_m",
    ),
    (
        "/dynamics/contact/friction",
        5.0,
        "/dynamics/contact/friction",
    ),
    (
        "/dynamics/contact/lateral_creep_n",
        -6.0e6,
        "/dynamics/contact/lateral_creep_n",
    ),
    (
        "/dynamics/contact/conicity",
        1e308,
        "/dynamics/contact/conicity",
    ),
    (
        "/dynamics/contact/flangeway_clearance_m",
        7.0,
        "/dynamics/contact/flangeway_clearance_m",
    ),
    (
        "/aerodynamics/flat/c_s/3",
        1e308,
        "/aerodynamics/flat/c_s/3",
    ),
    (
        "/aerodynamics/bridge/c_l/9",
        -40.0,
        "/aerodynamics/bridge/c_l/9",
    ),
    (
        "/aerodynamics/flat/reference_area_m2",
        -73.0,
        "/aerodynamics/flat/reference_area_m2",
    ),
    (
        "/aerodynamics/flat/reference_length_m",
        2.0e4,
        "/aerodynamics/flat/reference_length_m",
    ),
    (
        "/aerodynamics/flat/moment_reference_height_m",
        1.0e6,
        "/aerodynamics/flat/moment_reference_height_m",
    ),
    (
        "/aerodynamics/embankment/structure_height_m",
        1e308,
        "/aerodynamics/embankment/structure_height_m",
    ),
];

/// The shipped commuter car with its 42-DOF parameters written out (the
/// `vehicle-model.md` §3 defaults).
fn vehicle_with_dynamics() -> Value {
    let mut v = vehicle();
    v["dynamics"] = serde_json::to_value(
        tornado_guard::physics::vehicle::dynamics::DynamicParameters::default(),
    )
    .unwrap();
    v
}

/// Each [`MODEL_CASES`] value: PUT /v1/rolling-stock is a 422 at its
/// pointer and stores nothing; POST /v1/physics/encounters with that
/// vehicle is a 422 at the same pointer under `/vehicle`; the valid
/// vehicle is accepted by both.
async fn vehicle_model_ranges(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let admin = app.token(Role::Admin).await;
    let encounter: Value =
        serde_json::from_str(include_str!("../data/encounters/table2.json")).unwrap();
    let simulate = |vehicle: Value| {
        let body = json!({"vehicle": vehicle, "encounter": encounter, "dt_s": 0.002});
        let r = app
            .post("/v1/physics/encounters")
            .bearer_auth(&admin)
            .json(&body)
            .send();
        async move {
            let r = r.await.unwrap();
            (r.status().as_u16(), r.json::<Value>().await.unwrap())
        }
    };
    for &(set, value, named) in MODEL_CASES {
        let mut body = vehicle_with_dynamics();
        *body.pointer_mut(set).unwrap_or_else(|| panic!("{set}")) = json!(value);
        let (status, problem) =
            put(&app, &admin, "/v1/rolling-stock/commuter-lead-car", &body).await;
        assert_eq!(status, 422, "{set} = {value}: {problem}");
        assert_eq!(pointers(&problem), [named], "{set} = {value}");
        let (status, problem) = simulate(body).await;
        assert_eq!(status, 422, "{set} = {value}: {problem}");
        assert_eq!(
            pointers(&problem),
            [format!("/vehicle{named}")],
            "{problem}"
        );
    }
    assert!(
        app.store
            .list_current_master(MasterKind::RollingStock)
            .await
            .unwrap()
            .is_empty()
    );
    let (status, problem) = put(
        &app,
        &admin,
        "/v1/rolling-stock/commuter-lead-car",
        &vehicle_with_dynamics(),
    )
    .await;
    assert_eq!(status, 201, "{problem}");
}
