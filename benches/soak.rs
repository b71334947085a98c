//! The soak (issue 13 "Load", issue 20): the real `tornado-guard serve`
//! binary in a child process on the synthetic network of
//! `benches/decisions.rs` (40 lines × 250 sections, 5 rolling stock types),
//! `--clients` concurrent clients for `--minutes` minutes: `--writers` of
//! them submit tracks, each of a new vortex, as fast as they are answered;
//! the others read line and section statuses in turn. Every minute it
//! samples the server's resident memory (`VmRSS` of /proc/PID/status) and
//! the database's size on disk and prints one row of a table: requests and
//! p50 / p99 latency of each kind, the mean number of covering decisions a
//! line status lists, RSS, database size.
//!
//! ```console
//! cargo bench --bench soak -- --minutes 10                  # SQLite
//! TEST_POSTGRES_URL=postgres://postgres@127.0.0.1:5432/postgres \
//!   cargo bench --bench soak -- --minutes 3 --postgres      # PostgreSQL
//! ```
//!
//! `--steady` makes the load a steady state instead: each writer keeps
//! `--population` vortices alive, rescans them in turn (each scan moved
//! along its heading by the time since its first), sends the `--lifetime`-th
//! scan of each as `dissipated` and replaces it by a new vortex; the server
//! runs with `--hold-s 60`, so a dissipated vortex's decisions end a minute
//! after its last scan. What a line status covers then stops growing, and
//! what still grows in memory is retention, not the working set:
//!
//! ```console
//! cargo bench --bench soak -- --minutes 10 --steady
//! ```
//!
//! Nothing is asserted: the figures go to `BENCHMARKS.md`.

#[path = "../tests/common/mod.rs"]
mod common;
#[path = "network/mod.rs"]
mod network;

use common::TestDb;
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use time::OffsetDateTime;
use tornado_guard::access::Role;

/// What to run.
struct Options {
    minutes: f64,
    clients: usize,
    writers: usize,
    postgres: bool,
    /// `Some((population, lifetime))` for the steady state.
    steady: Option<(usize, usize)>,
}

impl Options {
    /// `--minutes M`, `--clients C`, `--writers W`, `--postgres`; anything
    /// else (cargo passes `--bench`) is ignored.
    fn from_args() -> Options {
        let mut o = Options {
            minutes: 10.0,
            clients: 8,
            writers: 2,
            postgres: false,
            steady: None,
        };
        let (mut population, mut lifetime) = (4, 8);
        let args: Vec<String> = std::env::args().collect();
        for (i, a) in args.iter().enumerate() {
            let next = || args.get(i + 1).map(String::as_str).unwrap_or("");
            match a.as_str() {
                "--minutes" => o.minutes = next().parse().expect("--minutes M"),
                "--clients" => o.clients = next().parse().expect("--clients C"),
                "--writers" => o.writers = next().parse().expect("--writers W"),
                "--postgres" => o.postgres = true,
                "--steady" => o.steady = Some((0, 0)),
                "--population" => population = next().parse().expect("--population P"),
                "--lifetime" => lifetime = next().parse().expect("--lifetime L"),
                _ => {}
            }
        }
        o.steady = o.steady.map(|_| (population, lifetime));
        assert!(o.writers < o.clients, "--writers must leave readers");
        o
    }
}

/// The server binary in a child process, killed when dropped.
struct Server {
    process: std::process::Child,
    base: String,
}

impl Server {
    /// `tornado-guard serve` on `url` with the extra arguments `args`.
    fn start(url: &str, args: &[&str]) -> Server {
        let mut process = std::process::Command::new(env!("CARGO_BIN_EXE_tornado-guard"))
            .args(["serve", "--listen", "127.0.0.1:0", "--log-format", "json"])
            .args(args)
            .env("DATABASE_URL", url)
            .env("RUST_LOG", "warn,tornado_guard::cli::serve=info")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("start tornado-guard serve");
        let stderr = process.stderr.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel::<String>();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                let v: Value = serde_json::from_str(&line).unwrap_or(Value::Null);
                if v["message"] == "listening" {
                    let _ = tx.send(v["address"].as_str().unwrap_or("").to_string());
                } else if v["level"] == "ERROR" {
                    eprintln!("server: {line}");
                }
            }
        });
        let address = rx
            .recv_timeout(Duration::from_secs(120))
            .expect("the server logs its address");
        Server {
            process,
            base: format!("http://{address}"),
        }
    }

    /// The server's resident set, MB (VmRSS).
    fn rss_mb(&self) -> f64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.process.id()))
            .unwrap_or_default();
        status
            .lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
            .map_or(f64::NAN, |kb| kb / 1024.0)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.process.kill();
        let _ = self.process.wait();
    }
}

/// Latencies (ms) and other samples of one minute.
#[derive(Default)]
struct Minute {
    tracks: Vec<f64>,
    lines: Vec<f64>,
    sections: Vec<f64>,
    covering: Vec<usize>,
    failures: usize,
}

/// p50 / p99 of some latencies, ms, nearest rank.
fn p50_p99(samples: &mut [f64]) -> (f64, f64) {
    if samples.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    samples.sort_by(f64::total_cmp);
    let q =
        |q: f64| samples[((q * samples.len() as f64).ceil() as usize).clamp(1, samples.len()) - 1];
    (q(0.5), q(0.99))
}

/// Bytes of the database's files on disk (SQLite: the file and its
/// journal); None for PostgreSQL.
fn db_size_mb(db: &TestDb) -> Option<f64> {
    let TestDb::Sqlite { url, .. } = db else {
        return None;
    };
    let path = url.trim_start_matches("sqlite:");
    let size = |p: String| std::fs::metadata(p).map_or(0, |m| m.len());
    Some(
        (size(path.to_string()) + size(format!("{path}-journal")) + size(format!("{path}-wal")))
            as f64
            / 1e6,
    )
}

/// Submit `body` as a dispatcher and note the latency (or a failure).
async fn submit(
    client: &reqwest::Client,
    base: &str,
    token: &str,
    body: &Value,
    sink: &Mutex<Minute>,
) {
    let start = Instant::now();
    let r = client
        .post(format!("{base}/v1/vortex-tracks"))
        .bearer_auth(token)
        .json(body)
        .send()
        .await;
    let ok = matches!(&r, Ok(r) if r.status() == 201);
    if let Ok(r) = r {
        let _ = r.bytes().await;
    }
    let took = start.elapsed().as_secs_f64() * 1e3;
    let mut m = sink.lock().unwrap();
    if ok {
        m.tracks.push(took)
    } else {
        m.failures += 1
    }
}

/// One writer: submit a track of a new vortex, again and again.
async fn writer(
    client: reqwest::Client,
    base: String,
    token: String,
    w: usize,
    sink: Arc<Mutex<Minute>>,
    deadline: Instant,
) {
    let mut i = 0;
    while Instant::now() < deadline {
        let body = network::track(
            &format!("soak-w{w}-{i}"),
            (w * 7 + i) % network::VORTICES,
            0,
        );
        submit(&client, &base, &token, &body, &sink).await;
        i += 1;
    }
}

/// A vortex of the steady state: its id, its place among the network's
/// start places, its first scan and the scans sent.
struct Living {
    run: String,
    place: usize,
    born: OffsetDateTime,
    scans: usize,
}

/// One writer of the steady state: `population` vortices rescanned in
/// turn; the `lifetime`-th scan of each says it dissipated, and a new
/// vortex takes its place.
async fn steady_writer(
    client: reqwest::Client,
    base: String,
    token: String,
    w: usize,
    (population, lifetime): (usize, usize),
    sink: Arc<Mutex<Minute>>,
    deadline: Instant,
) {
    let mut born = 0;
    let newborn = |born: &mut usize| {
        *born += 1;
        Living {
            run: format!("steady-w{w}-{born}"),
            place: (w * 7 + *born) % network::VORTICES,
            born: OffsetDateTime::now_utc(),
            scans: 0,
        }
    };
    let mut alive: Vec<Living> = (0..population).map(|_| newborn(&mut born)).collect();
    for k in (0..population).cycle() {
        if Instant::now() >= deadline {
            break;
        }
        let v = &mut alive[k];
        let now = OffsetDateTime::now_utc().replace_millisecond(0).unwrap()
            + time::Duration::milliseconds(v.scans as i64);
        let moved_m = network::SPEED_MS * (now - v.born).as_seconds_f64().max(0.0);
        let mut body = network::track_at(&v.run, v.place, moved_m, now);
        v.scans += 1;
        if v.scans == lifetime {
            body["status"] = "dissipated".into();
        }
        submit(&client, &base, &token, &body, &sink).await;
        if v.scans == lifetime {
            *v = newborn(&mut born);
        }
    }
}

/// One reader: a line status, then a section status of that line, in turn
/// over the lines.
async fn reader(
    client: reqwest::Client,
    base: String,
    token: String,
    c: usize,
    sink: Arc<Mutex<Minute>>,
    deadline: Instant,
) {
    let mut k = c;
    while Instant::now() < deadline {
        let line = k % network::LINES;
        let start = Instant::now();
        let r = client
            .get(format!("{base}/v1/status?line=bench-{line:02}"))
            .bearer_auth(&token)
            .send()
            .await;
        let body: Option<Value> = match r {
            Ok(r) if r.status() == 200 => r.json().await.ok(),
            _ => None,
        };
        let took = start.elapsed().as_secs_f64() * 1e3;
        let covering = body.as_ref().map(|b| {
            b["sections"].as_array().map_or(0, |s| {
                s.iter()
                    .map(|s| s["covering"].as_array().map_or(0, Vec::len))
                    .sum()
            })
        });
        {
            let mut m = sink.lock().unwrap();
            match covering {
                Some(n) => {
                    m.lines.push(took);
                    m.covering.push(n)
                }
                None => m.failures += 1,
            }
        }
        let section = format!("B{line:02}-{:03}", (k * 37) % network::SECTIONS_PER_LINE);
        let start = Instant::now();
        let r = client
            .get(format!("{base}/v1/sections/{section}/status"))
            .bearer_auth(&token)
            .send()
            .await;
        let ok = matches!(&r, Ok(r) if r.status() == 200);
        if let Ok(r) = r {
            let _ = r.bytes().await;
        }
        let took = start.elapsed().as_secs_f64() * 1e3;
        let mut m = sink.lock().unwrap();
        if ok {
            m.sections.push(took)
        } else {
            m.failures += 1
        }
        k += 1;
    }
}

/// Print one row of the table for `m` and empty it.
fn report(minute: usize, m: &mut Minute, server: &Server, db: &TestDb) {
    let (t50, t99) = p50_p99(&mut m.tracks);
    let (l50, l99) = p50_p99(&mut m.lines);
    let (s50, s99) = p50_p99(&mut m.sections);
    let covering = m.covering.iter().sum::<usize>() as f64 / m.covering.len().max(1) as f64;
    let size = db_size_mb(db).map_or("-".to_string(), |s| format!("{s:.0}"));
    println!(
        "| {minute:>3} | {:>6} | {t50:>7.0} | {t99:>7.0} | {:>6} | {l50:>7.1} | {l99:>7.1} | {:>7} | {s50:>6.1} | {s99:>6.1} | {covering:>8.0} | {:>4} | {:>7.1} | {size:>7} |",
        m.tracks.len(),
        m.lines.len(),
        m.sections.len(),
        m.failures,
        server.rss_mb()
    );
    *m = Minute::default();
}

async fn soak(db: &TestDb, o: &Options) {
    let store = tornado_guard::store::connect(db.url()).await.unwrap();
    store.migrate().await.unwrap();
    let server = match o.steady {
        Some(_) => Server::start(db.url(), &["--hold-s", "60"]),
        None => Server::start(db.url(), &[]),
    };
    let mut tokens = Vec::new();
    for role in [Role::Admin, Role::Dispatcher, Role::Operator] {
        let (record, token) = tornado_guard::store::new_token("soak", role);
        store.insert_token(&record).await.unwrap();
        tokens.push(token);
    }
    let client = reqwest::Client::new();
    network::load_master_data(&client, &server.base, &tokens[0]).await;
    println!(
        "  server pid {}, RSS after master data {:.1} MB",
        server.process.id(),
        server.rss_mb()
    );
    println!(
        "| min | tracks | trk p50 | trk p99 | lines  | line p50 | line p99 | sections | sec p50 | sec p99 | covering | fail | RSS MB | DB MB |"
    );
    println!(
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    );
    let sink = Arc::new(Mutex::new(Minute::default()));
    let deadline = Instant::now() + Duration::from_secs_f64(o.minutes * 60.0);
    let mut tasks = Vec::new();
    for c in 0..o.clients {
        let (client, base, sink) = (client.clone(), server.base.clone(), sink.clone());
        let token = tokens[1].clone();
        tasks.push(if c < o.writers {
            match o.steady {
                Some(steady) => tokio::spawn(steady_writer(
                    client, base, token, c, steady, sink, deadline,
                )),
                None => tokio::spawn(writer(client, base, token, c, sink, deadline)),
            }
        } else {
            tokio::spawn(reader(client, base, tokens[2].clone(), c, sink, deadline))
        });
    }
    let mut minute = 0;
    while Instant::now() < deadline {
        tokio::time::sleep(Duration::from_secs(60).min(deadline - Instant::now())).await;
        minute += 1;
        report(minute, &mut sink.lock().unwrap(), &server, db);
    }
    for t in tasks {
        t.await.unwrap();
    }
    tokio::time::sleep(Duration::from_secs(10)).await;
    println!("  RSS after 10 s idle: {:.1} MB", server.rss_mb());
}

fn main() {
    let o = Options::from_args();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("runtime");
    runtime.block_on(async {
        if o.postgres {
            let db = TestDb::postgres()
                .await
                .expect("TEST_POSTGRES_URL names a server");
            println!(
                "== PostgreSQL, {} min, {} clients ({} writers), steady state (population, lifetime): {:?}",
                o.minutes, o.clients, o.writers, o.steady
            );
            soak(&db, &o).await;
        } else {
            let db = TestDb::sqlite();
            println!(
                "== SQLite, {} min, {} clients ({} writers), steady state (population, lifetime): {:?}",
                o.minutes, o.clients, o.writers, o.steady
            );
            soak(&db, &o).await;
        }
    });
}
