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
#[path = "network/mod.rs"]
mod network;

use common::{TestApp, TestDb};
use network::{LINES, SECTIONS_PER_LINE, VORTICES, track, v_max};
use serde_json::Value;
use std::collections::BTreeSet;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use tornado_guard::access::Role;
use tornado_guard::ops::assess::{IndexedNetwork, assess_memoised};
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::ops::track::VortexTrack;
use tornado_guard::service::network::load_network;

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
    network::load_master_data(&app.client, &app.url(""), &admin).await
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
/// answers per second and the latency of each answer (sent to body read).
async fn queries_per_second(
    app: &TestApp,
    paths: Vec<String>,
    clients: usize,
    seconds: f64,
) -> (f64, Vec<Duration>) {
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
                let (mut i, mut took) = (c, Vec::new());
                while Instant::now() < deadline {
                    let sent = Instant::now();
                    let r = client
                        .get(format!("{base}{}", paths[i % paths.len()]))
                        .bearer_auth(&operator)
                        .send()
                        .await
                        .unwrap();
                    assert_eq!(r.status(), 200);
                    r.bytes().await.unwrap();
                    took.push(sent.elapsed());
                    done.fetch_add(1, Ordering::Relaxed);
                    i += clients;
                }
                took
            })
        })
        .collect();
    let mut latencies = Vec::new();
    for t in tasks {
        latencies.extend(t.await.unwrap());
    }
    let qps = done.load(Ordering::Relaxed) as f64 / start.elapsed().as_secs_f64();
    (qps, latencies)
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
    let (qps, took) =
        queries_per_second(&app, sections, options.clients, options.status_seconds).await;
    println!(
        "  GET /v1/sections/{{id}}/status ({} clients, {} hit sections): {qps:.0} /s; {}",
        options.clients,
        hit.len(),
        summary(took)
    );
    let lines: BTreeSet<String> = hit
        .iter()
        .map(|s| format!("/v1/status?line=bench-{}", &s[1..3]))
        .collect();
    let lines: Vec<String> = lines.into_iter().collect();
    let (qps, took) =
        queries_per_second(&app, lines.clone(), options.clients, options.status_seconds).await;
    println!(
        "  GET /v1/status?line= ({} clients, {} hit lines of {SECTIONS_PER_LINE} sections): {qps:.1} /s; {}",
        options.clients,
        lines.len(),
        summary(took)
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
