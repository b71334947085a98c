//! Events pushed to dispatch (issue 16): how long from a track's
//! submission to its `track.received` event at a connected SSE client
//! (p50 / p99 over `--tracks` tracks, one at a time, each of a new vortex),
//! and how many events per second the webhook worker delivers to a local
//! receiver (the backlog those tracks wrote, one subscription, every type).
//!
//! The in-process service (`tests/common`) on a fresh SQLite file and, with
//! `TEST_POSTGRES_URL`, on PostgreSQL; the sample line and the shipped
//! crossing track (fictional sample data).
//!
//! ```console
//! TEST_POSTGRES_URL=postgres://postgres@127.0.0.1:5432/postgres \
//!   cargo bench --profile test --bench events -- --tracks 100
//! ```
//!
//! Nothing is asserted: the figures go to `BENCHMARKS.md`.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{TestApp, TestDb, load_sample_data, track_now};
use serde_json::json;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use tornado_guard::access::Role;

const TRACK: &str = include_str!("../data/tracks/crossing-bridge.json");

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let tracks = args
        .iter()
        .position(|a| a == "--tracks")
        .and_then(|i| args.get(i + 1))
        .map_or(100, |n| n.parse().expect("--tracks N"));
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    runtime.block_on(async {
        run("sqlite", &TestDb::sqlite(), tracks).await;
        if let Some(db) = TestDb::postgres().await {
            run("postgres", &db, tracks).await;
        }
    });
}

async fn run(backend: &str, db: &TestDb, tracks: usize) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let (admin, dispatcher, operator) = (
        app.token(Role::Admin).await,
        app.token(Role::Dispatcher).await,
        app.token(Role::Operator).await,
    );
    let delivered = Arc::new(AtomicU64::new(0));
    let receiver = start_receiver(delivered.clone()).await;
    let r = app
        .client
        .put(app.url("/v1/subscriptions/bench"))
        .bearer_auth(&admin)
        .json(&json!({"url": receiver}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let created: serde_json::Value = r.json().await.unwrap();
    let cursor = created["delivered_through"].as_i64().unwrap();

    let mut stream = app
        .get("/v1/events?types=track.received")
        .bearer_auth(&operator)
        .header("accept", "text/event-stream")
        .send()
        .await
        .unwrap();
    let mut buffer = String::new();
    let mut latencies = Vec::with_capacity(tracks);
    for i in 0..tracks {
        let mut track = track_now(TRACK, 5);
        let vortex = format!("V-bench-{i}");
        track["vortex_id"] = json!(vortex);
        let started = Instant::now();
        let r = app
            .post("/v1/vortex-tracks")
            .bearer_auth(&dispatcher)
            .json(&track)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201);
        loop {
            if let Some(end) = buffer.find("\n\n") {
                let block: String = buffer.drain(..end + 2).collect();
                if block.contains(&format!("\"vortex_id\":\"{vortex}\"")) {
                    break;
                }
                continue;
            }
            let chunk = stream
                .chunk()
                .await
                .unwrap()
                .expect("the stream stays open");
            buffer.push_str(&String::from_utf8_lossy(&chunk));
        }
        latencies.push(started.elapsed());
    }
    latencies.sort();
    let pct = |p: f64| latencies[((latencies.len() - 1) as f64 * p).round() as usize];
    println!(
        "{backend}: track submission → track.received at an SSE client, {tracks} tracks: p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        pct(0.5).as_secs_f64() * 1e3,
        pct(0.99).as_secs_f64() * 1e3,
        latencies.last().unwrap().as_secs_f64() * 1e3,
    );

    let backlog = (app.store.last_event_id().await.unwrap() - cursor) as u64;
    let config = tornado_guard::config::WebhookConfig {
        webhook_tick_ms: 100,
        ..Default::default()
    };
    let started = Instant::now();
    let worker = tornado_guard::webhook::spawn(app.store.clone(), config).unwrap();
    while delivered.load(Ordering::Relaxed) < backlog {
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let elapsed = started.elapsed();
    worker.abort();
    println!(
        "{backend}: webhook delivery of a {backlog}-event backlog to a local receiver: {:.2} s, {:.0} events/s",
        elapsed.as_secs_f64(),
        backlog as f64 / elapsed.as_secs_f64()
    );
}

/// An axum receiver on 127.0.0.1 answering 204 and counting; its URL.
async fn start_receiver(delivered: Arc<AtomicU64>) -> String {
    let app = axum::Router::new().route(
        "/hook",
        axum::routing::post(move |_body: axum::body::Bytes| {
            let delivered = delivered.clone();
            async move {
                delivered.fetch_add(1, Ordering::Relaxed);
                axum::http::StatusCode::NO_CONTENT
            }
        }),
    );
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });
    format!("http://{addr}/hook")
}
