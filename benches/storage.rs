//! What durable storage costs (issue 13, power loss), with the latency of
//! each operation and the operations per second, one at a time:
//!
//! ```console
//! TEST_POSTGRES_URL=postgres://postgres@127.0.0.1:5432/postgres \
//!   cargo bench --profile test --bench storage -- --tracks 200 --commits 200
//! ```
//!
//! - Track submissions over HTTP to the real service (in-process, as
//!   `tests/common` starts it) on SQLite and PostgreSQL: the shipped sample
//!   line and rolling stock, the shipped `crossing-bridge.json` track
//!   observed 5 s ago under a new vortex id each time (so each is stored,
//!   not a retry), timed at the client up to the parsed answer.
//! - SQLite commits under each journal setting, side by side on the same
//!   disk at the same time: one `BEGIN IMMEDIATE` transaction of 200 rows
//!   of 6 kB (≈ 1.2 MB, the size of the decisions and receipt of a track
//!   reaching ≈ 200 sections of the 10 000-section network of
//!   `benches/decisions.rs`). WAL runs as the store ran before issue 13
//!   (automatic checkpoints off, a PASSIVE checkpoint every second in the
//!   background); TRUNCATE + FULL is the store's setting now.
//!
//! The work that is not storage (assessment, JSON) is the same under every
//! setting, so the test profile is enough to compare them; the figures go
//! to `BENCHMARKS.md`, nothing is asserted.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{TestApp, TestDb, load_sample_data, track_now};
use serde_json::json;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use std::time::{Duration, Instant};
use tornado_guard::access::Role;

/// Rows per timed SQLite commit, and their size.
const ROWS_PER_COMMIT: usize = 200;
const ROW_BYTES: usize = 6_000;

struct Options {
    tracks: usize,
    commits: usize,
}

impl Options {
    /// `--tracks N`, `--commits N`; anything else (cargo passes `--bench`) is ignored.
    fn from_args() -> Options {
        let mut o = Options {
            tracks: 200,
            commits: 200,
        };
        let args: Vec<String> = std::env::args().collect();
        for w in args.windows(2) {
            match w[0].as_str() {
                "--tracks" => o.tracks = w[1].parse().expect("--tracks N"),
                "--commits" => o.commits = w[1].parse().expect("--commits N"),
                _ => {}
            }
        }
        o
    }
}

/// p50, p99 and max of `samples` (nearest rank), and the count per second
/// of their sum.
fn summary(what: &str, mut samples: Vec<Duration>) {
    samples.sort();
    let rank =
        |p: f64| samples[((p * samples.len() as f64).ceil() as usize).clamp(1, samples.len()) - 1];
    let total: Duration = samples.iter().sum();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "{what}: n = {}, p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms, {:.1} /s",
        samples.len(),
        ms(rank(0.50)),
        ms(rank(0.99)),
        ms(*samples.last().unwrap()),
        samples.len() as f64 / total.as_secs_f64()
    );
}

async fn tracks(db: &TestDb, n: usize) -> Vec<Duration> {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let token = app.token(Role::Dispatcher).await;
    let mut samples = Vec::with_capacity(n);
    for i in 0..n + 3 {
        let mut t = track_now(include_str!("../data/tracks/crossing-bridge.json"), 5);
        t["vortex_id"] = json!(format!("bench-{}-{i}", uuid::Uuid::new_v4().simple()));
        let start = Instant::now();
        let r = app
            .post("/v1/vortex-tracks")
            .bearer_auth(&token)
            .json(&t)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 201, "{}", r.text().await.unwrap());
        let _: serde_json::Value = r.json().await.unwrap();
        if i >= 3 {
            samples.push(start.elapsed());
        }
    }
    samples
}

/// `n` commits of [`ROWS_PER_COMMIT`] rows on a fresh SQLite file opened
/// with `journal` and `synchronous`.
async fn sqlite_commits(
    journal: SqliteJournalMode,
    synchronous: SqliteSynchronous,
    n: usize,
) -> Vec<Duration> {
    let dir = tempfile::tempdir().unwrap();
    let wal = matches!(journal, SqliteJournalMode::Wal);
    let mut options = SqliteConnectOptions::new()
        .filename(dir.path().join("bench.db"))
        .create_if_missing(true)
        .journal_mode(journal)
        .synchronous(synchronous)
        .busy_timeout(Duration::from_secs(5));
    if wal {
        options = options.pragma("wal_autocheckpoint", "0");
    }
    let pool = SqlitePoolOptions::new()
        .max_connections(2)
        .connect_with(options)
        .await
        .unwrap();
    sqlx::query("CREATE TABLE rows (id INTEGER PRIMARY KEY, body TEXT NOT NULL)")
        .execute(&pool)
        .await
        .unwrap();
    let checkpointer = wal.then(|| {
        let pool = pool.clone();
        tokio::spawn(async move {
            let mut ticks = tokio::time::interval(Duration::from_secs(1));
            loop {
                ticks.tick().await;
                let _ = sqlx::query("PRAGMA wal_checkpoint(PASSIVE)")
                    .execute(&pool)
                    .await;
            }
        })
    });
    let body = "x".repeat(ROW_BYTES);
    let mut samples = Vec::with_capacity(n);
    for _ in 0..n {
        let start = Instant::now();
        let mut tx = pool.begin_with("BEGIN IMMEDIATE").await.unwrap();
        let mut q = sqlx::QueryBuilder::<sqlx::Sqlite>::new("INSERT INTO rows (body) ");
        q.push_values(0..ROWS_PER_COMMIT, |mut row, _| {
            row.push_bind(&body);
        });
        q.build().execute(&mut *tx).await.unwrap();
        tx.commit().await.unwrap();
        samples.push(start.elapsed());
    }
    if let Some(c) = checkpointer {
        c.abort();
    }
    pool.close().await;
    samples
}

fn main() {
    let o = Options::from_args();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let sqlite = TestDb::sqlite();
        summary("SQLite: track submission", tracks(&sqlite, o.tracks).await);
        for (name, journal, synchronous) in [
            (
                "WAL, NORMAL (before)",
                SqliteJournalMode::Wal,
                SqliteSynchronous::Normal,
            ),
            ("WAL, FULL", SqliteJournalMode::Wal, SqliteSynchronous::Full),
            (
                "TRUNCATE, FULL (now)",
                SqliteJournalMode::Truncate,
                SqliteSynchronous::Full,
            ),
            (
                "DELETE, EXTRA",
                SqliteJournalMode::Delete,
                SqliteSynchronous::Extra,
            ),
        ] {
            summary(
                &format!("SQLite commit of 1.2 MB, {name}"),
                sqlite_commits(journal, synchronous, o.commits).await,
            );
        }
        if let Some(pg) = TestDb::postgres().await {
            summary("PostgreSQL: track submission", tracks(&pg, o.tracks).await);
        }
    });
}
