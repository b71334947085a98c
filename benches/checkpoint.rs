//! What a signed checkpoint and the Merkle proofs cost on a long chain
//! (issue 13, "checkpoints and proofs are O(n) per call"), over HTTP to the
//! real service on SQLite and PostgreSQL:
//!
//! ```console
//! TEST_POSTGRES_URL=postgres://postgres@127.0.0.1:5432/postgres \
//!   cargo bench --profile test --bench checkpoint -- --entries 20000
//! ```
//!
//! The chain gets `--entries` decisions (the golden recommendation record,
//! appended through the store in batches), then, timed at the client up to
//! the parsed answer: the first checkpoint after start (it reads and
//! hashes every entry, as every call did before the block cache), then 20
//! checkpoints, 20 inclusion proofs of random entries and 20 consistency
//! proofs from random sizes, each after one more appended batch of 10
//! entries (so each call sees a new head). Nothing is asserted; the figures
//! go to `BENCHMARKS.md`.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{TestApp, TestDb, decision_record};
use std::time::{Duration, Instant};
use tornado_guard::access::Role;
use tornado_guard::config::ServiceConfig;

fn entries_arg() -> usize {
    let args: Vec<String> = std::env::args().collect();
    args.windows(2)
        .find(|w| w[0] == "--entries")
        .map(|w| w[1].parse().expect("--entries N"))
        .unwrap_or(20_000)
}

async fn append(app: &TestApp, n: usize) {
    for start in (0..n).step_by(1000) {
        let records: Vec<_> = (start..n.min(start + 1000))
            .map(|i| decision_record(&format!("S{i}"), "STOP"))
            .collect();
        app.store.append_decisions(&records, None).await.unwrap();
    }
}

async fn timed_get(app: &TestApp, token: &str, path: &str) -> (Duration, serde_json::Value) {
    let t = Instant::now();
    let r = app.get(path).bearer_auth(token).send().await.unwrap();
    assert_eq!(r.status().as_u16(), 200, "{path}");
    let body = r.json().await.unwrap();
    (t.elapsed(), body)
}

fn report(what: &str, mut samples: Vec<Duration>) {
    samples.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "{what}: n = {}, p50 {:.1} ms, max {:.1} ms",
        samples.len(),
        ms(samples[samples.len() / 2]),
        ms(*samples.last().unwrap())
    );
}

async fn run(name: &str, db: &TestDb, entries: usize) {
    let config = ServiceConfig {
        checkpoint_key: Some(
            tornado_guard::audit::checkpoint::private_key_pem(&[42u8; 32]).to_string(),
        ),
        ..ServiceConfig::default()
    };
    let app = TestApp::spawn_with(db, config, |r| r).await;
    let auditor = app.token(Role::Auditor).await;
    let t = Instant::now();
    append(&app, entries).await;
    println!(
        "{name}: {entries} entries appended in {:.1} s",
        t.elapsed().as_secs_f64()
    );
    let (cold, _) = timed_get(&app, &auditor, "/v1/audit/checkpoint").await;
    report(
        &format!("{name}: first checkpoint (every entry)"),
        vec![cold],
    );
    let ids: Vec<_> = app
        .store
        .entries_after(0, entries as i64)
        .await
        .unwrap()
        .into_iter()
        .map(|e| e.into_decision().expect("a decision").index.id)
        .collect();
    let (mut checkpoints, mut inclusions, mut consistencies) = (vec![], vec![], vec![]);
    for i in 0..20usize {
        append(&app, 10).await;
        let size = entries + 10 * (i + 1);
        checkpoints.push(timed_get(&app, &auditor, "/v1/audit/checkpoint").await.0);
        let pick = (i * 7919 + 13) % entries;
        let path = format!(
            "/v1/audit/proof/inclusion?decision={}&tree_size={size}",
            ids[pick]
        );
        inclusions.push(timed_get(&app, &auditor, &path).await.0);
        let path = format!("/v1/audit/proof/consistency?from={}&to={size}", pick + 1);
        consistencies.push(timed_get(&app, &auditor, &path).await.0);
    }
    report(&format!("{name}: checkpoint, cached blocks"), checkpoints);
    report(&format!("{name}: inclusion proof"), inclusions);
    report(&format!("{name}: consistency proof"), consistencies);
}

fn main() {
    let entries = entries_arg();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        run("SQLite", &TestDb::sqlite(), entries).await;
        if let Some(pg) = TestDb::postgres().await {
            run("PostgreSQL", &pg, entries).await;
        }
    });
}
