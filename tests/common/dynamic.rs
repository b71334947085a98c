//! The dynamic-check scenario of `tests/api_dynamic.rs` (whose module doc
//! gives where its numbers come from): one straight flat section where the
//! quasi-static answer is CONTINUE and the dynamic check escalates to STOP
//! after ten simulated cases (seconds each in a test build).

use super::TestApp;
use serde_json::{Value, json};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use tornado_guard::access::Role;
use tornado_guard::ops::config::DecisionConfig;

/// D_ops of this test: the scenario above sits between the two criteria.
pub const D_OPS: f64 = 0.85;

pub fn config() -> DecisionConfig {
    DecisionConfig {
        d_ops: D_OPS,
        // No speed step between the restriction minimum and line speed.
        restrict_min_kmh: 110.0,
        speed_step_kmh: 20.0,
        dynamic_step_s: Some(0.002),
        ..DecisionConfig::default()
    }
}

/// One straight north–south section, 2.2 km, flat, 120 km/h.
pub fn line() -> Value {
    json!({
        "type": "FeatureCollection",
        "name": "Dynamic test line",
        "features": [{
            "type": "Feature",
            "id": "DY-01",
            "geometry": {"type": "LineString", "coordinates": [[139.8, 38.70], [139.8, 38.72]]},
            "properties": {
                "name": "North – South",
                "km_start": 0.0, "km_end": 2.2,
                "line_speed_kmh": 120.0,
                "structure": {"kind": "flat"},
                "rolling_stock": ["commuter-lead-car"]
            }
        }]
    })
}

/// A vortex 2 km east of the section moving toward 250°: for a northbound
/// train ψ = 70° (`physics.md` §2), for a southbound one −110°.
pub fn track() -> Value {
    let now = OffsetDateTime::now_utc().replace_millisecond(0).unwrap();
    json!({
        "radar_id": "dyn-radar",
        "vortex_id": "D-1",
        "observed_at": now.format(&Rfc3339).unwrap(),
        "centre": {"lat_deg": 38.71, "lon_deg": 139.823},
        "motion": {"speed_ms": 10.8, "heading_deg": 250.0},
        "v_max_ms": 24.5,
        "v_max_upper_ms": 27.0,
        "core_radius_m": 30.0,
        "model": "burgers_rott",
        "dynamic_check": true
    })
}

pub async fn load(app: &TestApp) {
    let admin = app.token(Role::Admin).await;
    let car: Value = serde_json::from_str(include_str!(
        "../../data/rolling-stock/commuter-lead-car.json"
    ))
    .unwrap();
    for (path, body) in [
        ("/v1/rolling-stock/commuter-lead-car", car),
        ("/v1/lines/dyn", line()),
    ] {
        let r = app
            .client
            .put(app.url(path))
            .bearer_auth(&admin)
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201, "{path}");
    }
}
