//! The synthetic network of the decision benchmarks (issue 7): 40 lines ×
//! 250 sections, 5 rolling stock types derived from the shipped two, and
//! vortex tracks over it, all from fixed seeds; shared by
//! `benches/decisions.rs` and `benches/soak.rs`.
#![allow(dead_code)]

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::{Value, json};
use std::time::{Duration, Instant};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;

/// Lines in the synthetic network; every fourth is a high-speed line.
pub const LINES: usize = 40;
/// Sections per line (40 × 250 = 10 000).
pub const SECTIONS_PER_LINE: usize = 250;
/// Section length, km.
pub const SECTION_KM: f64 = 0.4;
/// Distance between neighbouring lines, degrees of latitude (≈ 0.94 km).
pub const LINE_SPACING_DEG: f64 = 0.0085;
/// South-west corner of the network.
pub const ORIGIN: (f64, f64) = (139.0, 35.0);
/// Vortices the submitted tracks belong to (each scanned several times).
pub const VORTICES: usize = 10;

/// The shipped vehicle `file` with a new id and some parameters changed.
pub fn derived_stock(file: &str, id: &str, changes: Value) -> Value {
    let path = format!(
        "{}/data/rolling-stock/{file}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["id"] = json!(id);
    v["name"] = json!(format!("{id} (benchmark variant of {file})"));
    for (k, x) in changes.as_object().unwrap() {
        v[k] = x.clone();
    }
    v
}

/// Three narrow-gauge and two standard-gauge types from the shipped two.
pub fn rolling_stock() -> Vec<Value> {
    vec![
        derived_stock("commuter-lead-car", "bench-commuter-tare", json!({})),
        derived_stock(
            "commuter-lead-car",
            "bench-commuter-loaded",
            json!({"body_mass_kg": 24000.0, "body_cg_height_m": 1.5}),
        ),
        derived_stock(
            "commuter-lead-car",
            "bench-limited-express",
            json!({"body_mass_kg": 26000.0, "body_cg_height_m": 1.45, "max_speed_kmh": 130.0,
                   "body_length_m": 20.5}),
        ),
        derived_stock("shinkansen-car", "bench-shinkansen", json!({})),
        derived_stock(
            "shinkansen-car",
            "bench-shinkansen-lead",
            json!({"body_mass_kg": 28000.0, "body_height_m": 3.5, "max_speed_kmh": 285.0}),
        ),
    ]
}

/// A structure drawn with weights that suit the kind of line.
pub fn structure(rng: &mut StdRng, high_speed: bool) -> Value {
    let kinds: &[(&str, u32)] = if high_speed {
        &[
            ("bridge", 50),
            ("tunnel", 25),
            ("embankment", 10),
            ("cutting", 10),
            ("flat", 5),
        ]
    } else {
        &[
            ("flat", 40),
            ("embankment", 20),
            ("cutting", 15),
            ("bridge", 15),
            ("tunnel", 10),
        ]
    };
    let mut pick = rng.random_range(0..kinds.iter().map(|k| k.1).sum::<u32>());
    let kind = kinds
        .iter()
        .find(|(_, w)| {
            let hit = pick < *w;
            pick = pick.saturating_sub(*w);
            hit
        })
        .unwrap()
        .0;
    match kind {
        "embankment" => json!({"kind": kind, "height_m": rng.random_range(3..=12) as f64}),
        "bridge" => json!({"kind": kind, "height_m": rng.random_range(5..=25) as f64}),
        _ => json!({"kind": kind}),
    }
}

/// A curve from the standard radii of the kind of line, with the cant for
/// the line speed (equilibrium cant, 5 mm steps, capped for the gauge), and
/// the speed the curve permits. None for straight track (65 %).
pub fn curve(rng: &mut StdRng, high_speed: bool, km: (f64, f64)) -> Option<(Value, f64)> {
    if rng.random_bool(0.65) {
        return None;
    }
    let (radii, gauge, cap, c_speed): (&[f64], f64, f64, f64) = if high_speed {
        (&[2500.0, 3000.0, 4000.0, 5000.0, 6000.0], 1.5, 0.2, 4.3)
    } else {
        (
            &[300.0, 400.0, 500.0, 600.0, 800.0, 1000.0, 1200.0, 1600.0],
            1.12,
            0.105,
            4.3,
        )
    };
    let radius = radii[rng.random_range(0..radii.len())];
    let speed_limit = (c_speed * radius.sqrt() / 5.0).floor() * 5.0;
    let v = speed_limit / 3.6;
    let cant = ((gauge * v * v / (9.81 * radius) * 0.6 / 0.005).round() * 0.005).min(cap);
    let signed = if rng.random_bool(0.5) {
        radius
    } else {
        -radius
    };
    let piece = if rng.random_bool(0.5) {
        json!({"radius_m": signed, "cant_m": cant})
    } else {
        let (a, b) = km;
        json!({"km_start": a + 0.25 * (b - a), "km_end": a + 0.75 * (b - a),
               "radius_m": signed, "cant_m": cant})
    };
    Some((piece, speed_limit))
}

/// 1–3 (narrow gauge) or 1–2 (standard gauge) of the types, in catalogue order.
pub fn section_stock(rng: &mut StdRng, high_speed: bool) -> Vec<&'static str> {
    let pool: &[&str] = if high_speed {
        &["bench-shinkansen", "bench-shinkansen-lead"]
    } else {
        &[
            "bench-commuter-tare",
            "bench-commuter-loaded",
            "bench-limited-express",
        ]
    };
    loop {
        let chosen: Vec<&str> = pool
            .iter()
            .copied()
            .filter(|_| rng.random_bool(0.5))
            .collect();
        if !chosen.is_empty() {
            return chosen;
        }
    }
}

/// Line `k` of the synthetic network: east–west, gently wavy.
pub fn line(k: usize) -> Value {
    let mut rng = StdRng::seed_from_u64(7_000 + k as u64);
    let high_speed = k % 4 == 3;
    let base_speed: f64 = if high_speed {
        [240.0, 260.0, 275.0, 285.0][rng.random_range(0..4)]
    } else {
        [95.0, 110.0, 120.0, 130.0][rng.random_range(0..4)]
    };
    let lat0 = ORIGIN.1 + k as f64 * LINE_SPACING_DEG;
    let m_lon = 111_320.0 * lat0.to_radians().cos();
    let point = |km: f64| {
        let lon = ORIGIN.0 + km * 1000.0 / m_lon;
        let lat = lat0 + 0.003 * (km / 7.0 + k as f64).sin();
        [(lon * 1e6).round() / 1e6, (lat * 1e6).round() / 1e6]
    };
    let features: Vec<Value> = (0..SECTIONS_PER_LINE)
        .map(|j| {
            let km = (j as f64 * SECTION_KM, (j + 1) as f64 * SECTION_KM);
            let structure = structure(&mut rng, high_speed);
            let curve = curve(&mut rng, high_speed, km);
            let speed = curve
                .as_ref()
                .map_or(base_speed, |(_, limit)| base_speed.min(*limit));
            json!({
                "type": "Feature",
                "id": format!("B{k:02}-{j:03}"),
                "geometry": {"type": "LineString",
                             "coordinates": [point(km.0), point(0.5 * (km.0 + km.1)), point(km.1)]},
                "properties": {
                    "name": format!("line {k} section {j}"),
                    "km_start": (km.0 * 1000.0).round() / 1000.0,
                    "km_end": (km.1 * 1000.0).round() / 1000.0,
                    "line_speed_kmh": speed,
                    "structure": structure,
                    "windbreak": rng.random_bool(0.1),
                    "curves": curve.map(|(c, _)| vec![c]).unwrap_or_default(),
                    "rolling_stock": section_stock(&mut rng, high_speed),
                }
            })
        })
        .collect();
    json!({"type": "FeatureCollection", "name": format!("benchmark line {k}"),
           "fictional": true, "features": features})
}

/// V_max of a scan, m/s: each vortex has its own, and successive scans
/// vary it by a metre per second (radar estimates repeat their values).
pub fn v_max(vortex: usize, scan: usize) -> f64 {
    26.0 + (vortex % 4) as f64 + [0.0, 1.0, 0.0, -1.0][scan % 4]
}

/// Scan `scan` of vortex `vortex`, observed just now: the vortices start at
/// spread-out places over the network and move north-east, one scan ≈ a
/// minute of motion further.
pub fn track(run: &str, vortex: usize, scan: usize) -> Value {
    let observed = OffsetDateTime::now_utc().replace_millisecond(0).unwrap()
        - time::Duration::seconds(1)
        + time::Duration::milliseconds(scan as i64);
    let mut body = track_at(run, vortex, SPEED_MS * 60.0 * scan as f64, observed);
    body["v_max_ms"] = json!(v_max(vortex, scan));
    body
}

/// The vortices' translation speed, m/s.
pub const SPEED_MS: f64 = 12.0;

/// A scan of vortex `vortex` (its start place as in [`track`]) observed at
/// `observed`, `moved_m` metres along its heading from its start, active.
pub fn track_at(run: &str, vortex: usize, moved_m: f64, observed: OffsetDateTime) -> Value {
    let mut rng = StdRng::seed_from_u64(11_000 + vortex as u64);
    let lon = ORIGIN.0 + 0.15 + 0.08 * vortex as f64 + rng.random_range(-0.01..0.01);
    let lat = ORIGIN.1 + 0.18 + rng.random_range(-0.02..0.02);
    let heading = 60.0_f64;
    let lat = lat + moved_m * heading.to_radians().cos() / 111_000.0;
    let lon = lon + moved_m * heading.to_radians().sin() / (111_320.0 * lat.to_radians().cos());
    json!({
        "radar_id": "bench-radar",
        "vortex_id": format!("{run}-V{vortex:02}"),
        "observed_at": observed.format(&Rfc3339).unwrap(),
        "centre": {"lat_deg": lat, "lon_deg": lon},
        "motion": {"speed_ms": SPEED_MS, "heading_deg": heading},
        "v_max_ms": v_max(vortex, 0),
        "core_radius_m": 40.0,
        "model": "burgers_rott",
        "status": "active",
    })
}

/// PUT the rolling stock and the lines at `base` with the administrator
/// token `admin`; returns the time taken.
pub async fn load_master_data(client: &reqwest::Client, base: &str, admin: &str) -> Duration {
    let start = Instant::now();
    for v in rolling_stock() {
        let id = v["id"].as_str().unwrap().to_string();
        let r = client
            .put(format!("{base}/v1/rolling-stock/{id}"))
            .bearer_auth(admin)
            .json(&v)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201, "{}", r.text().await.unwrap());
    }
    for k in 0..LINES {
        let r = client
            .put(format!("{base}/v1/lines/bench-{k:02}"))
            .bearer_auth(admin)
            .json(&line(k))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201, "{}", r.text().await.unwrap());
    }
    start.elapsed()
}
