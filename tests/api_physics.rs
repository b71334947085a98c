//! The physics over HTTP answers exactly what the library (and so the CLI)
//! computes, and rejects bad input with a 422 naming the field.

mod common;

use common::{TestApp, TestDb, assert_declared};
use serde_json::{Value, json};
use tornado_guard::access::Role;
use tornado_guard::physics::coefficients::CoefficientSet;
use tornado_guard::physics::encounter::Encounter;
use tornado_guard::physics::load_series::{DEFAULT_DT, load_series};

const PROBLEM: &str = "application/problem+json";

fn table2() -> Value {
    serde_json::from_str(include_str!("../data/encounters/table2.json")).unwrap()
}

fn shipped_flat() -> CoefficientSet {
    serde_json::from_str(include_str!(
        "../data/coefficients/commuter-lead-car-flat.json"
    ))
    .unwrap()
}

async fn app() -> (TestApp, String, TestDb) {
    let db = TestDb::sqlite();
    let app = TestApp::spawn(&db).await;
    let token = app.token(Role::Operator).await;
    (app, token, db)
}

/// Same numbers as the library for the shipped Table 2 encounter.
#[tokio::test]
async fn loads_endpoint_matches_the_library() {
    let (app, token, _db) = app().await;
    let r = app
        .post("/v1/physics/loads")
        .bearer_auth(&token)
        .json(&json!({"encounter": table2()}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_declared("POST", "/v1/physics/loads", 200, Some("application/json"));
    let served: Value = r.json().await.unwrap();
    let encounter: Encounter = serde_json::from_value(table2()).unwrap();
    let expected =
        serde_json::to_value(load_series(&encounter, &shipped_flat(), DEFAULT_DT).unwrap())
            .unwrap();
    assert_eq!(served, expected);
    // t = 0 is sampled exactly, and Case A's F_S there is 30.023 kN
    // (validation.md §2, with 80 strips; the strip rule gives 20 here, which
    // converges to within 0.05 %).
    let at0 = served["series"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["t_s"] == 0.0)
        .unwrap();
    assert!(
        (at0["f_s_n"].as_f64().unwrap() - 30_023.0).abs() < 15.0,
        "{at0}"
    );

    // With an explicit set and step.
    let bridge: Value = serde_json::from_str(include_str!(
        "../data/coefficients/commuter-lead-car-bridge.json"
    ))
    .unwrap();
    let r = app
        .post("/v1/physics/loads")
        .bearer_auth(&token)
        .json(&json!({"encounter": table2(), "coefficients": bridge, "dt_s": 0.05}))
        .send()
        .await
        .unwrap();
    let served: Value = r.json().await.unwrap();
    assert_eq!(served["coefficients_id"], "commuter-lead-car-bridge");
    assert_eq!(served["dt_s"], 0.05);
}

#[tokio::test]
async fn loads_endpoint_names_bad_fields() {
    let (app, token, _db) = app().await;
    let cases = [
        (json!({"core_radius_m": -5.0}), "/encounter/core_radius_m"),
        (json!({"c_t": 1.5}), "/encounter/c_t"),
        (json!({"v_max_ms": -1.0}), "/encounter/v_max_ms"),
        (json!({"model": "fujita"}), "/encounter/model"),
        (json!({"speed": 3}), "/encounter"),
    ];
    for (patch, pointer) in cases {
        let mut e = table2();
        for (k, v) in patch.as_object().unwrap() {
            e[k] = v.clone();
        }
        let r = app
            .post("/v1/physics/loads")
            .bearer_auth(&token)
            .json(&json!({"encounter": e}))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 422, "{patch}");
        assert_eq!(r.headers()["content-type"], PROBLEM);
        let body: Value = r.json().await.unwrap();
        let p = body["errors"][0]["pointer"].as_str().unwrap();
        assert!(
            p.starts_with(pointer),
            "{patch}: {p} does not start with {pointer}"
        );
    }
    // Both c_t and v_m: the encounter names the conflict.
    let mut e = table2();
    e["v_m_ms"] = json!(12.0);
    let r = app
        .post("/v1/physics/loads")
        .bearer_auth(&token)
        .json(&json!({"encounter": e}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    // A non-finite number cannot be written in JSON; an overflowing one is refused.
    let r = app.post("/v1/physics/loads").bearer_auth(&token).header("content-type", "application/json")
        .body(r#"{"encounter": {"model": "rankine", "core_radius_m": 1e999, "v_max_ms": 30, "c_t": 0.5, "train_speed_kmh": 0, "psi_deg": 0, "y_m": 0}}"#)
        .send().await.unwrap();
    assert!(r.status() == 422 || r.status() == 400, "{}", r.status());
    // Bad step.
    let r = app
        .post("/v1/physics/loads")
        .bearer_auth(&token)
        .json(&json!({"encounter": table2(), "dt_s": 0.0}))
        .send()
        .await
        .unwrap();
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["errors"][0]["pointer"], "/dt_s");
    assert_declared("POST", "/v1/physics/loads", 422, Some(PROBLEM));
    // No token.
    assert_eq!(
        app.post("/v1/physics/loads")
            .json(&json!({"encounter": table2()}))
            .send()
            .await
            .unwrap()
            .status(),
        401
    );
}

fn commuter() -> Value {
    serde_json::from_str(include_str!("../data/rolling-stock/commuter-lead-car.json")).unwrap()
}

/// validation.md §3: D(30 m/s, 90°, 120 km/h) = 0.8734 and U_cr(90°, 120 km/h)
/// = 33.62 m/s for the shipped commuter car on flat ground; the endpoint gives
/// the library's report exactly, with the vehicle inline or by stored id.
#[tokio::test]
async fn rtri_endpoint_matches_the_library_and_the_spec() {
    let (app, token, _db) = app().await;
    let request = json!({"vehicle": commuter(), "wind_speed_ms": 30.0, "train_speed_kmh": 120.0});
    let r = app
        .post("/v1/physics/rtri")
        .bearer_auth(&token)
        .json(&request)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_declared("POST", "/v1/physics/rtri", 200, Some("application/json"));
    let served: Value = r.json().await.unwrap();
    let expected: tornado_guard::physics::rtri::report::RtriRequest =
        serde_json::from_value(request.clone()).unwrap();
    assert_eq!(
        served,
        serde_json::to_value(expected.run().unwrap()).unwrap()
    );
    assert!(
        (served["d"].as_f64().unwrap() - 0.8734).abs() < 5e-5,
        "{}",
        served["d"]
    );
    // U_cr at the worst direction 31.25 m/s at 67.2°, at 90° 33.62 m/s
    assert!((served["critical_wind_speed_ms"].as_f64().unwrap() - 31.25).abs() < 5e-3);
    assert!((served["worst_direction_deg"].as_f64().unwrap() - 67.2).abs() < 0.05);
    assert!(
        (served["critical_wind_speed_at_direction_ms"]
            .as_f64()
            .unwrap()
            - 33.62)
            .abs()
            < 5e-3
    );

    // By stored id.
    let admin = app.token(Role::Admin).await;
    let r = app
        .client
        .put(app.url("/v1/rolling-stock/commuter-lead-car"))
        .bearer_auth(&admin)
        .json(&commuter())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let by_id =
        json!({"vehicle_id": "commuter-lead-car", "wind_speed_ms": 30.0, "train_speed_kmh": 120.0});
    let r: Value = app
        .post("/v1/physics/rtri")
        .bearer_auth(&token)
        .json(&by_id)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(r, served);

    // The characteristic curve.
    let r = app
        .post("/v1/physics/rtri/curve")
        .bearer_auth(&token)
        .json(&json!({"vehicle_id": "commuter-lead-car"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_declared(
        "POST",
        "/v1/physics/rtri/curve",
        200,
        Some("application/json"),
    );
    let curve: Value = r.json().await.unwrap();
    let expected: tornado_guard::physics::rtri::report::CurveRequest =
        serde_json::from_value(json!({"vehicle": commuter()})).unwrap();
    assert_eq!(
        curve,
        serde_json::to_value(expected.run().unwrap()).unwrap()
    );
}

#[tokio::test]
async fn rtri_endpoint_names_bad_fields() {
    let (app, token, _db) = app().await;
    let post = |body: Value| {
        app.post("/v1/physics/rtri")
            .bearer_auth(&token)
            .json(&body)
            .send()
    };
    let r = post(json!({"vehicle": commuter(), "wind_speed_ms": -3.0, "train_speed_kmh": 120.0}))
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_eq!(
        r.json::<Value>().await.unwrap()["errors"][0]["pointer"],
        "/wind_speed_ms"
    );
    let mut heavy = commuter();
    heavy["body_mass_kg"] = json!(-1.0);
    let r = post(json!({"vehicle": heavy, "wind_speed_ms": 30.0, "train_speed_kmh": 120.0}))
        .await
        .unwrap();
    let body: Value = r.json().await.unwrap();
    assert!(
        body["errors"].to_string().contains("/vehicle/body_mass_kg"),
        "{body}"
    );
    let r = post(json!({"vehicle_id": "ghost", "wind_speed_ms": 30.0, "train_speed_kmh": 120.0}))
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_eq!(
        r.json::<Value>().await.unwrap()["errors"][0]["pointer"],
        "/vehicle_id"
    );
    let r = post(
        json!({"vehicle": commuter(), "wind_speed_ms": 30.0, "train_speed_kmh": 120.0, "gust": 1}),
    )
    .await
    .unwrap();
    assert_eq!(r.status(), 422);
    let r = app
        .post("/v1/physics/rtri")
        .bearer_auth(&token)
        .body("{}")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 415);
    assert_declared("POST", "/v1/physics/rtri", 422, Some(PROBLEM));
}

/// The encounter simulation over HTTP is the library's result for the
/// shipped Table 2 encounter and commuter car, inline or by stored id, with
/// and without the series (every role may ask: here the operator).
#[tokio::test]
async fn encounters_endpoint_matches_the_library() {
    use tornado_guard::physics::coefficients::Structure;
    use tornado_guard::physics::simulation::{EncounterSettings, simulate_encounter};
    let (app, token, _db) = app().await;
    let body = json!({"vehicle": commuter(), "encounter": table2(), "dt_s": 0.002});
    let r = app
        .post("/v1/physics/encounters")
        .bearer_auth(&token)
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_declared(
        "POST",
        "/v1/physics/encounters",
        200,
        Some("application/json"),
    );
    let served: Value = r.json().await.unwrap();
    let stock = serde_json::from_value(commuter()).unwrap();
    let encounter: Encounter = serde_json::from_value(table2()).unwrap();
    let settings = EncounterSettings {
        step_s: Some(0.002),
        ..Default::default()
    };
    let library = simulate_encounter(&stock, &encounter, Structure::Flat, None, &settings).unwrap();
    assert_eq!(served, serde_json::to_value(&library).unwrap());
    assert_eq!(served["d_max"]["filtered"]["wheel"], 1.0);
    assert_eq!(served["lift_off"]["wording"], "wheel lift");
    assert!(served.get("series").is_none());

    // by stored id, with the decimated series
    let admin = app.token(Role::Admin).await;
    let r = app
        .client
        .put(app.url("/v1/rolling-stock/commuter-lead-car"))
        .bearer_auth(&admin)
        .json(&commuter())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let by_id = json!({"vehicle_id": "commuter-lead-car", "encounter": table2(), "dt_s": 0.002,
        "structure": "flat", "include_series": true});
    let r: Value = app
        .post("/v1/physics/encounters")
        .bearer_auth(&token)
        .json(&by_id)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let series = r["series"].as_array().unwrap();
    assert!(!series.is_empty() && series.len() <= 2001);
    let mut without = r.clone();
    without.as_object_mut().unwrap().remove("series");
    assert_eq!(without, served);
}

/// Bad input is a 422 naming the field in the request body; a numerical
/// failure (a step beyond RK4's stability limit) is a 422, never a D.
#[tokio::test]
async fn encounters_endpoint_names_bad_fields() {
    let (app, token, _db) = app().await;
    let post = |body: Value| {
        app.post("/v1/physics/encounters")
            .bearer_auth(&token)
            .json(&body)
            .send()
    };
    let pointers = |v: &Value| -> Vec<String> {
        v["errors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["pointer"].as_str().unwrap().to_string())
            .collect()
    };
    let mut encounter = table2();
    encounter["core_radius_m"] = json!(-1.0);
    let r = post(json!({"vehicle": commuter(), "encounter": encounter}))
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_eq!(r.headers()["content-type"], PROBLEM);
    assert_eq!(
        pointers(&r.json().await.unwrap()),
        ["/encounter/core_radius_m"]
    );
    assert_declared("POST", "/v1/physics/encounters", 422, Some(PROBLEM));

    let r = post(json!({"vehicle": commuter(), "encounter": table2(), "structure": "tunnel"}))
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_eq!(pointers(&r.json().await.unwrap()), ["/structure"]);

    let r = post(json!({"vehicle": commuter(), "encounter": table2(), "dt_s": 1e-6}))
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_eq!(pointers(&r.json().await.unwrap()), ["/dt_s"]);

    // Beyond the car's RK4 stability limit (2.448 ms at 120 km/h) and within
    // the 10 ms bound of any car: refused before the run, at /dt_s.
    let r = post(json!({"vehicle": commuter(), "encounter": table2(), "dt_s": 0.005}))
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let problem: Value = r.json().await.unwrap();
    assert_eq!(pointers(&problem), ["/dt_s"]);
    assert!(
        problem
            .to_string()
            .contains("stability limit at 120 km/h, 2.448 ms"),
        "{problem}"
    );

    let r = post(json!({"vehicle_id": "ghost", "encounter": table2()}))
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    assert_eq!(pointers(&r.json().await.unwrap()), ["/vehicle_id"]);
}
