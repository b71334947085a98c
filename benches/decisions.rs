//! Decisions at network scale (issue 7): one vortex track against a
//! synthetic network of 10 000 sections and 5 rolling stock types, over HTTP
//! on the real service, on SQLite and (with `TEST_POSTGRES_URL`) PostgreSQL;
//! then section and line status queries per second with concurrent clients.
//!
//! ```console
//! cargo bench --bench decisions                       # SQLite only
//! TEST_POSTGRES_URL=postgres://postgres@127.0.0.1:5432/postgres \
//!   cargo bench --bench decisions -- --tracks 100 --status-seconds 5 --clients 8
//! ```
//!
//! The network, the rolling stock and the tracks are generated from fixed
//! seeds, so every run submits the same inputs. Nothing here is asserted:
//! the figures go to `BENCHMARKS.md`.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{TestApp, TestDb};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde_json::{Value, json};
use std::collections::BTreeSet;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use tornado_guard::access::Role;
use tornado_guard::ops::assess::{IndexedNetwork, assess_memoised};
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::ops::track::VortexTrack;
use tornado_guard::service::network::load_network;

/// Lines in the synthetic network; every fourth is a high-speed line.
const LINES: usize = 40;
/// Sections per line (40 × 250 = 10 000).
const SECTIONS_PER_LINE: usize = 250;
/// Section length, km.
const SECTION_KM: f64 = 0.4;
/// Distance between neighbouring lines, degrees of latitude (≈ 0.94 km).
const LINE_SPACING_DEG: f64 = 0.0085;
/// South-west corner of the network.
const ORIGIN: (f64, f64) = (139.0, 35.0);
/// Vortices the submitted tracks belong to (each scanned several times).
const VORTICES: usize = 10;

/// What to run.
struct Options {
    tracks: usize,
    status_seconds: f64,
    clients: usize,
}

impl Options {
    /// `--tracks N`, `--status-seconds S`, `--clients C`; anything else
    /// (cargo passes `--bench`) is ignored.
    fn from_args() -> Options {
        let mut o = Options {
            tracks: 100,
            status_seconds: 5.0,
            clients: 8,
        };
        let args: Vec<String> = std::env::args().collect();
        for w in args.windows(2) {
            match w[0].as_str() {
                "--tracks" => o.tracks = w[1].parse().expect("--tracks N"),
                "--status-seconds" => o.status_seconds = w[1].parse().expect("--status-seconds S"),
                "--clients" => o.clients = w[1].parse().expect("--clients C"),
                _ => {}
            }
        }
        o
    }
}

/// The shipped vehicle `file` with a new id and some parameters changed.
fn derived_stock(file: &str, id: &str, changes: Value) -> Value {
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
fn rolling_stock() -> Vec<Value> {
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
fn structure(rng: &mut StdRng, high_speed: bool) -> Value {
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
fn curve(rng: &mut StdRng, high_speed: bool, km: (f64, f64)) -> Option<(Value, f64)> {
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
fn section_stock(rng: &mut StdRng, high_speed: bool) -> Vec<&'static str> {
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
fn line(k: usize) -> Value {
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
fn v_max(vortex: usize, scan: usize) -> f64 {
    26.0 + (vortex % 4) as f64 + [0.0, 1.0, 0.0, -1.0][scan % 4]
}

/// Scan `scan` of vortex `vortex`, observed just now: the vortices start at
/// spread-out places over the network and move north-east, one scan ≈ a
/// minute of motion further.
fn track(run: &str, vortex: usize, scan: usize) -> Value {
    let mut rng = StdRng::seed_from_u64(11_000 + vortex as u64);
    let lon = ORIGIN.0 + 0.15 + 0.08 * vortex as f64 + rng.random_range(-0.01..0.01);
    let lat = ORIGIN.1 + 0.18 + rng.random_range(-0.02..0.02);
    let (speed, heading) = (12.0, 60.0_f64);
    let moved_m = speed * 60.0 * scan as f64;
    let lat = lat + moved_m * heading.to_radians().cos() / 111_000.0;
    let lon = lon + moved_m * heading.to_radians().sin() / (111_320.0 * lat.to_radians().cos());
    let observed = OffsetDateTime::now_utc().replace_millisecond(0).unwrap()
        - time::Duration::seconds(1)
        + time::Duration::milliseconds(scan as i64);
    json!({
        "radar_id": "bench-radar",
        "vortex_id": format!("{run}-V{vortex:02}"),
        "observed_at": observed.format(&Rfc3339).unwrap(),
        "centre": {"lat_deg": lat, "lon_deg": lon},
        "motion": {"speed_ms": speed, "heading_deg": heading},
        "v_max_ms": v_max(vortex, scan),
        "core_radius_m": 40.0,
        "model": "burgers_rott",
        "status": "active",
    })
}

/// `q`-quantile of sorted samples (nearest rank).
fn quantile(sorted: &[Duration], q: f64) -> Duration {
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// PUT the rolling stock and the lines; returns the time taken.
async fn load_master_data(app: &TestApp) -> Duration {
    let admin = app.token(Role::Admin).await;
    let start = Instant::now();
    for v in rolling_stock() {
        let id = v["id"].as_str().unwrap().to_string();
        let r = app
            .client
            .put(app.url(&format!("/v1/rolling-stock/{id}")))
            .bearer_auth(&admin)
            .json(&v)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201, "{}", r.text().await.unwrap());
    }
    for k in 0..LINES {
        let r = app
            .client
            .put(app.url(&format!("/v1/lines/bench-{k:02}")))
            .bearer_auth(&admin)
            .json(&line(k))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201, "{}", r.text().await.unwrap());
    }
    start.elapsed()
}

/// Where the time of one assessment goes, outside HTTP: loading the master
/// data, indexing it, assessing one track without and with the RTRI results
/// of an earlier assessment at the same V_d, checking the versions.
async fn profile(app: &TestApp) {
    let config = DecisionConfig::default();
    let t: VortexTrack = serde_json::from_value(track("profile", 0, 0)).unwrap();
    for _ in 0..3 {
        let start = Instant::now();
        let network = load_network(app.store.as_ref()).await.unwrap();
        let loaded = start.elapsed();
        let indexed = IndexedNetwork::new(network);
        let built = start.elapsed();
        let (a, memo) = assess_memoised(&t, &indexed, &config, Default::default());
        let cold = start.elapsed();
        let cases = memo.len();
        assess_memoised(&t, &indexed, &config, memo);
        let warm = start.elapsed();
        app.store.current_master_versions().await.unwrap();
        println!(
            "  profile: load_network {:.1} ms, index {:.1} ms, assess {:.1} ms ({} sections, {} holding places, {cases} distinct RTRI cases), again with those cases {:.1} ms; current_master_versions {:.2} ms",
            ms(loaded),
            ms(built - loaded),
            ms(cold - built),
            a.sections.len(),
            a.holding_places.len(),
            ms(warm - cold),
            ms(start.elapsed() - warm),
        );
    }
}

/// Latencies of the submitted tracks, split by whether their V_max was new
/// to the service (no earlier RTRI result to reuse) or seen before.
#[derive(Default)]
struct Latencies {
    all: Vec<Duration>,
    new_v_max: Vec<Duration>,
    seen_v_max: Vec<Duration>,
}

/// Submit `n` distinct tracks one after another; latency of each over HTTP.
/// `seen` holds the V_max values (bits) submitted before.
async fn submit_tracks(
    app: &TestApp,
    run: &str,
    n: usize,
    seen: &mut BTreeSet<u64>,
) -> (Latencies, BTreeSet<String>) {
    let dispatcher = app.token(Role::Dispatcher).await;
    let mut latencies = Latencies::default();
    let mut hit = BTreeSet::new();
    let mut counts = Vec::with_capacity(n);
    for i in 0..n {
        let (vortex, scan) = (i % VORTICES, i / VORTICES);
        let body = track(run, vortex, scan);
        let start = Instant::now();
        let r = app
            .post("/v1/vortex-tracks")
            .bearer_auth(&dispatcher)
            .json(&body)
            .send()
            .await
            .unwrap();
        let status = r.status();
        let answer: Value = r.json().await.unwrap();
        let took = start.elapsed();
        assert_eq!(status, 201, "{answer}");
        latencies.all.push(took);
        if seen.insert(v_max(vortex, scan).to_bits()) {
            latencies.new_v_max.push(took);
        } else {
            latencies.seen_v_max.push(took);
        }
        let sections = answer["sections"].as_array().unwrap();
        counts.push(sections.len());
        hit.extend(
            sections
                .iter()
                .map(|s| s["section_id"].as_str().unwrap().to_string()),
        );
    }
    counts.sort_unstable();
    println!(
        "  sections per track: min {}, median {}, max {}; {} distinct sections hit",
        counts[0],
        counts[counts.len() / 2],
        counts[counts.len() - 1],
        hit.len()
    );
    (latencies, hit)
}

/// p50 / p99 / max / mean of some latencies, in words.
fn summary(mut samples: Vec<Duration>) -> String {
    if samples.is_empty() {
        return "none".into();
    }
    samples.sort_unstable();
    format!(
        "p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms, mean {:.1} ms",
        ms(quantile(&samples, 0.5)),
        ms(quantile(&samples, 0.99)),
        ms(samples[samples.len() - 1]),
        ms(samples.iter().sum::<Duration>()) / samples.len() as f64
    )
}

/// GET `paths` round-robin from `clients` concurrent clients for `seconds`;
/// answers per second.
async fn queries_per_second(
    app: &TestApp,
    paths: Vec<String>,
    clients: usize,
    seconds: f64,
) -> f64 {
    let operator = app.token(Role::Operator).await;
    let paths = Arc::new(paths);
    let done = Arc::new(AtomicU64::new(0));
    let deadline = Instant::now() + Duration::from_secs_f64(seconds);
    let start = Instant::now();
    let tasks: Vec<_> = (0..clients)
        .map(|c| {
            let (paths, done, operator) = (paths.clone(), done.clone(), operator.clone());
            let (client, base) = (app.client.clone(), app.url(""));
            tokio::spawn(async move {
                let mut i = c;
                while Instant::now() < deadline {
                    let r = client
                        .get(format!("{base}{}", paths[i % paths.len()]))
                        .bearer_auth(&operator)
                        .send()
                        .await
                        .unwrap();
                    assert_eq!(r.status(), 200);
                    r.bytes().await.unwrap();
                    done.fetch_add(1, Ordering::Relaxed);
                    i += clients;
                }
            })
        })
        .collect();
    for t in tasks {
        t.await.unwrap();
    }
    done.load(Ordering::Relaxed) as f64 / start.elapsed().as_secs_f64()
}

/// The whole benchmark on one database.
async fn run(name: &str, db: &TestDb, options: &Options) {
    println!("== {name}");
    let app = TestApp::spawn(db).await;
    let took = load_master_data(&app).await;
    println!(
        "  master data: {LINES} lines × {SECTIONS_PER_LINE} sections, 5 rolling stock types, loaded in {:.1} s",
        took.as_secs_f64()
    );
    profile(&app).await;
    // warm-up: connections, caches, page cache
    let mut seen = BTreeSet::new();
    submit_tracks(&app, "warmup", 3, &mut seen).await;
    let (latencies, hit) = submit_tracks(&app, "bench", options.tracks, &mut seen).await;
    println!(
        "  POST /v1/vortex-tracks, {} tracks one at a time: {}",
        latencies.all.len(),
        summary(latencies.all)
    );
    println!(
        "    V_max new to the service ({} tracks): {}",
        latencies.new_v_max.len(),
        summary(latencies.new_v_max)
    );
    println!(
        "    V_max seen before ({} tracks): {}",
        latencies.seen_v_max.len(),
        summary(latencies.seen_v_max)
    );
    let sections: Vec<String> = hit
        .iter()
        .map(|s| format!("/v1/sections/{s}/status"))
        .collect();
    let qps = queries_per_second(&app, sections, options.clients, options.status_seconds).await;
    println!(
        "  GET /v1/sections/{{id}}/status ({} clients, {} hit sections): {qps:.0} /s",
        options.clients,
        hit.len()
    );
    let lines: BTreeSet<String> = hit
        .iter()
        .map(|s| format!("/v1/status?line=bench-{}", &s[1..3]))
        .collect();
    let lines: Vec<String> = lines.into_iter().collect();
    let qps =
        queries_per_second(&app, lines.clone(), options.clients, options.status_seconds).await;
    println!(
        "  GET /v1/status?line= ({} clients, {} hit lines of {SECTIONS_PER_LINE} sections): {qps:.1} /s",
        options.clients,
        lines.len()
    );
}

fn main() {
    let options = Options::from_args();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("runtime");
    runtime.block_on(async {
        let sqlite = TestDb::sqlite();
        run("SQLite (temp file)", &sqlite, &options).await;
        if let Some(pg) = TestDb::postgres().await {
            run("PostgreSQL (fresh database)", &pg, &options).await;
        }
    });
}
