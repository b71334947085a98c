//! Webhook deliveries end to end (issue 16, `docs/events.md`): the real
//! `tornado-guard serve` binary in child processes delivers the event log
//! to an axum receiver in the test, on 127.0.0.1.
//!
//! - A receiver that answers 500 to its first three requests, then 204,
//!   gets every event after recovery, in increasing id order, each once
//!   after de-duplication by `Tornado-Guard-Event-Id`, each body the event
//!   as the log serves it and signed: the test recomputes the signature
//!   with the `hmac` and `sha2` crates from the documented scheme, not
//!   with the service's code. The three failures are listed as attempts.
//! - The service SIGKILLed while a delivery is in flight (the receiver
//!   holds the request; the event is committed, its cursor not moved, the
//!   lease held) delivers after restart, once the dead lease expires.
//! - Two instances on one PostgreSQL never deliver to one subscription
//!   concurrently and deliver each event once.
//! - A receiver that always fails, with a short `--webhook-failing-after-s`:
//!   the subscription is marked failing at the first failed attempt that
//!   age after its first failure, and one `subscription.failing` event on
//!   the log says so (not another at the later failures); once the
//!   receiver answers again one `subscription.recovered` follows. Neither
//!   is delivered to a webhook, not even to a subscription of every type;
//!   the event's error, unlike the deliveries view's, omits the URL.
//! - A refused subscription (not http(s), credentials, a bad filter, a
//!   type no webhook delivers, not an administrator) is a 4xx naming the
//!   field and writes nothing.
//!
//! The events come from the shipped crossing track (`data/tracks/
//! crossing-bridge.json`, fictional sample data) over the sample line,
//! submitted through an in-process service on the same database.

mod common;

use axum::body::Bytes;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use common::child::Child;
use common::{TestApp, TestDb, load_sample_data, track_now};
use hmac::{Hmac, Mac};
use serde_json::{Value, json};
use sha2::Sha256;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tornado_guard::access::Role;
use tornado_guard::store::{EventFilter, EventType};

on_both_backends!(
    a_failing_receiver_gets_every_event_after_recovery,
    a_subscription_failing_for_the_age_is_reported_once,
    a_failing_event_does_not_show_the_url,
    a_killed_instance_delivers_after_restart,
    a_refused_subscription_writes_nothing,
);

const TRACK: &str = include_str!("../data/tracks/crossing-bridge.json");

/// The types the subscriptions take: those a track writes at once (the
/// time-driven ones come later and are not needed here).
const TYPES: [&str; 2] = ["decision.created", "track.received"];

/// One request the receiver got.
#[derive(Debug, Clone)]
struct Received {
    path: String,
    event_id: i64,
    signature: String,
    body: Bytes,
    answered: u16,
}

/// How the receiver answers.
#[derive(Default)]
struct Behaviour {
    /// Answer 500 to this many more requests.
    failures_left: u32,
    /// Answer 500 to every request on these paths.
    failing_paths: Vec<String>,
    /// Hold every request without answering.
    hang: bool,
    /// Requests being handled now, per path, and the most at once.
    in_flight: BTreeMap<String, u32>,
    most_in_flight: u32,
}

#[derive(Clone, Default)]
struct Receiver {
    received: Arc<Mutex<Vec<Received>>>,
    behaviour: Arc<Mutex<Behaviour>>,
}

impl Receiver {
    /// Serve on 127.0.0.1; the base URL.
    async fn start(&self) -> String {
        let app = axum::Router::new()
            .route("/{hook}", axum::routing::post(receive))
            .with_state(self.clone());
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        tokio::spawn(async move { axum::serve(listener, app).await.unwrap() });
        format!("http://{addr}")
    }

    fn received(&self) -> Vec<Received> {
        self.received.lock().unwrap().clone()
    }

    /// The ids of the events answered 2xx on `path`, first delivery of each
    /// (the receiver's de-duplication), in the order they arrived.
    fn accepted(&self, path: &str) -> Vec<i64> {
        let mut ids: Vec<i64> = Vec::new();
        for r in self.received() {
            if r.path == path && r.answered < 300 && !ids.contains(&r.event_id) {
                ids.push(r.event_id);
            }
        }
        ids
    }

    /// Wait until the events accepted on `path` begin with `expected`
    /// (later events, e.g. of the lost-vortex watch, may follow).
    async fn wait_for(&self, path: &str, expected: &[i64], wait: Duration) {
        let deadline = tokio::time::Instant::now() + wait;
        while !self.accepted(path).starts_with(expected) {
            assert!(
                tokio::time::Instant::now() < deadline,
                "expected {expected:?} at {path}, got {:?}",
                self.accepted(path)
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
}

async fn receive(
    State(receiver): State<Receiver>,
    axum::extract::Path(hook): axum::extract::Path<String>,
    headers: HeaderMap,
    body: Bytes,
) -> StatusCode {
    let path = format!("/{hook}");
    let (hang, fail) = {
        let mut b = receiver.behaviour.lock().unwrap();
        let n = b.in_flight.entry(path.clone()).or_default();
        *n += 1;
        let now = *n;
        b.most_in_flight = b.most_in_flight.max(now);
        let fail = if b.failing_paths.contains(&path) {
            true
        } else {
            let fail = b.failures_left > 0;
            b.failures_left = b.failures_left.saturating_sub(1);
            fail
        };
        (b.hang, fail)
    };
    if hang {
        std::future::pending::<()>().await;
    }
    // A receiver doing some work: widens any window for a concurrent delivery.
    tokio::time::sleep(Duration::from_millis(20)).await;
    let status = if fail {
        StatusCode::INTERNAL_SERVER_ERROR
    } else {
        StatusCode::NO_CONTENT
    };
    let header = |name: &str| headers[name].to_str().unwrap().to_string();
    receiver.received.lock().unwrap().push(Received {
        path: path.clone(),
        event_id: header("tornado-guard-event-id").parse().unwrap(),
        signature: header("tornado-guard-signature"),
        body,
        answered: status.as_u16(),
    });
    *receiver
        .behaviour
        .lock()
        .unwrap()
        .in_flight
        .get_mut(&path)
        .unwrap() -= 1;
    status
}

/// The documented check, written from `docs/events.md` with the `hmac`
/// and `sha2` crates: `t=<s>,v1=<hex HMAC-SHA256(secret, "<t>." + body)>`,
/// the timestamp within 5 minutes of now.
fn signature_valid(secret: &str, header: &str, body: &[u8]) -> bool {
    let parts: BTreeMap<&str, &str> = header
        .split(',')
        .filter_map(|p| p.split_once('='))
        .collect();
    let t: i64 = parts["t"].parse().unwrap();
    let now = time::OffsetDateTime::now_utc().unix_timestamp();
    let mut mac = Hmac::<Sha256>::new_from_slice(secret.as_bytes()).unwrap();
    mac.update(format!("{t}.").as_bytes());
    mac.update(body);
    let v1 = hex::decode(parts["v1"]).unwrap();
    (now - t).abs() <= 300 && mac.verify_slice(&v1).is_ok()
}

/// The real binary on `db` with short webhook intervals (and `extra`).
fn start_instance(db: &TestDb, extra: &[(&str, &str)]) -> Child {
    let mut env = vec![
        ("TG_WEBHOOK_TICK_MS", "100"),
        ("TG_WEBHOOK_RETRY_BASE_MS", "100"),
        ("TG_WEBHOOK_RETRY_MAX_S", "1"),
        ("TG_WEBHOOK_TIMEOUT_S", "1"),
        ("TG_WEBHOOK_LEASE_S", "2"),
    ];
    env.extend_from_slice(extra);
    Child::start(db.url(), &env)
}

/// Create subscription `id` to `url`; its secret.
async fn subscribe(app: &TestApp, admin: &str, id: &str, url: &str) -> String {
    let r = app
        .client
        .put(app.url(&format!("/v1/subscriptions/{id}")))
        .bearer_auth(admin)
        .json(&json!({"url": url, "types": TYPES, "line": "coastal"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let created: Value = r.json().await.unwrap();
    assert_eq!(created["delivered_through"], 0);
    created["secret"].as_str().unwrap().to_string()
}

/// Submit the crossing track observed `ago_s` seconds ago; the ids of the
/// events the subscriptions take, read from the log.
async fn submit_track(app: &TestApp, ago_s: i64) -> Vec<i64> {
    let dispatcher = app.token(Role::Dispatcher).await;
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&track_now(TRACK, ago_s))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    subscribed_events(app).await.into_keys().collect()
}

/// The stored events the subscriptions take, by id, as the log serves them.
async fn subscribed_events(app: &TestApp) -> BTreeMap<i64, Value> {
    let operator = app.token(Role::Operator).await;
    let page: Value = app
        .get(&format!(
            "/v1/events?line=coastal&types={}&limit=1000",
            TYPES.join(",")
        ))
        .bearer_auth(&operator)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    page["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (e["id"].as_i64().unwrap(), e.clone()))
        .collect()
}

async fn a_failing_receiver_gets_every_event_after_recovery(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let admin = app.token(Role::Admin).await;
    let receiver = Receiver::default();
    receiver.behaviour.lock().unwrap().failures_left = 3;
    let base = receiver.start().await;
    let secret = subscribe(&app, &admin, "dispatch", &format!("{base}/dispatch")).await;
    let _instance = start_instance(db, &[]);
    let expected = submit_track(&app, 5).await;
    assert!(expected.len() >= 2, "the track writes events: {expected:?}");
    receiver
        .wait_for("/dispatch", &expected, Duration::from_secs(20))
        .await;
    let accepted = receiver.accepted("/dispatch");
    assert!(accepted.is_sorted(), "in id order: {accepted:?}");

    let received = receiver.received();
    // The first three requests failed, all of the first event (order: no
    // later event is tried before it is delivered).
    let failed: Vec<i64> = received
        .iter()
        .filter(|r| r.answered == 500)
        .map(|r| r.event_id)
        .collect();
    assert_eq!(failed, vec![expected[0]; 3]);
    // Every delivery is signed and carries the event as the log serves it.
    let stored = subscribed_events(&app).await;
    for r in &received {
        assert!(
            signature_valid(&secret, &r.signature, &r.body),
            "event {}: {}",
            r.event_id,
            r.signature
        );
        let body: Value = serde_json::from_slice(&r.body).unwrap();
        assert_eq!(body, stored[&r.event_id], "event {}", r.event_id);
    }
    // A signature over another body, or with another secret, is refused
    // by the same check (so it can fail).
    let first = &received[0];
    assert!(!signature_valid(&secret, &first.signature, b"{}"));
    assert!(!signature_valid(
        "whsec_other",
        &first.signature,
        &first.body
    ));

    // The attempts are recorded: newest first, the three failures last,
    // each with the receiver's status and a next attempt after it.
    let page: Value = app
        .get("/v1/subscriptions/dispatch/deliveries?limit=1000")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let attempts = page["deliveries"].as_array().unwrap();
    let oldest: Vec<&Value> = attempts.iter().rev().take(4).collect();
    for (n, a) in oldest.iter().take(3).enumerate() {
        assert_eq!(a["event_id"], expected[0]);
        assert_eq!(a["attempt"], n as i64 + 1);
        assert_eq!(a["status_code"], 500);
        assert_eq!(a["delivered"], false);
        // As times: RFC 3339 texts drop trailing zeros, so "…:29.1Z" sorts
        // after "…:29.15Z" as text.
        assert!(time_of(&a["next_attempt_at"]) > time_of(&a["attempted_at"]));
    }
    assert_eq!(oldest[3]["delivered"], true);
    assert_eq!(oldest[3]["attempt"], 4);
    let sub: Value = app
        .get("/v1/subscriptions/dispatch")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert!(sub["delivered_through"].as_i64().unwrap() >= *expected.last().unwrap());
    assert_eq!(sub["attempts"], 0);
    assert!(sub.get("secret").is_none(), "the secret is shown once");
}

/// The age after which the instance of the test marks a failing
/// subscription failing (`TG_WEBHOOK_FAILING_AFTER_S`), s.
const FAILING_AFTER_S: f64 = 1.5;

/// GET `path` as `token`; the JSON answer.
async fn get_json(app: &TestApp, token: &str, path: &str) -> Value {
    let r = app.get(path).bearer_auth(token).send().await.unwrap();
    assert_eq!(r.status(), 200, "{path}");
    r.json().await.unwrap()
}

/// The subscriptions' health events on the log, in id order.
async fn health_events(app: &TestApp, operator: &str) -> Vec<Value> {
    let path = "/v1/events?types=subscription.failing,subscription.recovered&limit=1000";
    get_json(app, operator, path).await["events"]
        .as_array()
        .unwrap()
        .clone()
}

/// Poll until `done` holds for the health events (at most 30 s); them.
async fn wait_health(app: &TestApp, operator: &str, done: impl Fn(&[Value]) -> bool) -> Vec<Value> {
    let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
    loop {
        let events = health_events(app, operator).await;
        if done(&events) {
            return events;
        }
        assert!(tokio::time::Instant::now() < deadline, "{events:?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

fn time_of(v: &Value) -> time::OffsetDateTime {
    let text = v.as_str().unwrap_or_else(|| panic!("not a time: {v}"));
    time::OffsetDateTime::parse(text, &time::format_description::well_known::Rfc3339).unwrap()
}

async fn a_subscription_failing_for_the_age_is_reported_once(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let admin = app.token(Role::Admin).await;
    let operator = app.token(Role::Operator).await;
    let receiver = Receiver::default();
    receiver.behaviour.lock().unwrap().failing_paths = vec!["/dispatch".into()];
    let base = receiver.start().await;
    subscribe(&app, &admin, "dispatch", &format!("{base}/dispatch")).await;
    // A subscription of every type, to a receiver that answers: it gets
    // the track's events but never the health events.
    let r = app
        .client
        .put(app.url("/v1/subscriptions/everything"))
        .bearer_auth(&admin)
        .json(&json!({"url": format!("{base}/everything")}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let age = FAILING_AFTER_S.to_string();
    let _instance = start_instance(db, &[("TG_WEBHOOK_FAILING_AFTER_S", &age)]);
    let expected = submit_track(&app, 5).await;

    let events = wait_health(&app, &operator, |e| !e.is_empty()).await;
    let failing = events[0].clone();
    assert_eq!(failing["type"], "subscription.failing", "{failing}");
    // Retries go on at the cap (1 s here): wait for two more failed
    // attempts, then there is still the one event.
    let attempts_of = |page: &Value| page["deliveries"].as_array().unwrap().clone();
    let deliveries = "/v1/subscriptions/dispatch/deliveries?limit=1000";
    let marked_at = attempts_of(&get_json(&app, &admin, deliveries).await).len();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
    while attempts_of(&get_json(&app, &admin, deliveries).await).len() < marked_at + 2 {
        assert!(tokio::time::Instant::now() < deadline, "retries stopped");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert_eq!(health_events(&app, &operator).await, vec![failing.clone()]);

    // The payload, from the attempts as the deliveries view lists them
    // (oldest first here): stuck at the track's first event, failing since
    // the first failed attempt, marked by the first attempt at least the
    // age after it, with that attempt's count and error.
    let mut attempts = attempts_of(&get_json(&app, &admin, deliveries).await);
    attempts.reverse();
    assert!(attempts.iter().all(|a| a["delivered"] == false));
    assert!(attempts.iter().all(|a| a["event_id"] == expected[0]));
    let since = time_of(&attempts[0]["attempted_at"]);
    let age = time::Duration::seconds_f64(FAILING_AFTER_S);
    let marking = attempts
        .iter()
        .position(|a| time_of(&a["attempted_at"]) - since >= age)
        .unwrap();
    let marker = &attempts[marking];
    assert_eq!(
        time_of(&failing["effective_at"]),
        time_of(&marker["attempted_at"])
    );
    let p = &failing["payload"];
    assert_eq!(p["subscription_id"], "dispatch");
    assert_eq!(p["event_id"], expected[0]);
    assert_eq!(time_of(&p["failing_since"]), since);
    assert_eq!(p["attempts"], marker["attempt"]);
    assert_eq!(p["attempts"], marking as i64 + 1);
    assert_eq!(p["last_error"], marker["error"]);
    assert_eq!(
        p["last_error"],
        "the receiver answered 500 Internal Server Error"
    );
    let sub = get_json(&app, &admin, "/v1/subscriptions/dispatch").await;
    assert_eq!(sub["state"], "failing", "{sub}");
    assert_eq!(time_of(&sub["failing_since"]), since);

    // The subscription of every type moves past the health event without
    // receiving it.
    let failing_id = failing["id"].as_i64().unwrap();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
    while app
        .store
        .subscription("everything")
        .await
        .unwrap()
        .unwrap()
        .delivered_through
        < failing_id
    {
        assert!(tokio::time::Instant::now() < deadline, "cursor stuck");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }

    // The receiver answers again: every event is delivered, and one
    // `subscription.recovered` says so, with the failed attempts before.
    receiver.behaviour.lock().unwrap().failing_paths.clear();
    receiver
        .wait_for("/dispatch", &expected, Duration::from_secs(30))
        .await;
    let events = wait_health(&app, &operator, |e| e.len() >= 2).await;
    assert_eq!(events.len(), 2, "{events:?}");
    assert_eq!(events[0], failing);
    let recovered = &events[1];
    assert_eq!(recovered["type"], "subscription.recovered", "{recovered}");
    let attempts = attempts_of(&get_json(&app, &admin, deliveries).await);
    let failed = attempts.iter().filter(|a| a["delivered"] == false).count();
    let delivered_first = attempts
        .iter()
        .rev()
        .find(|a| a["delivered"] == true)
        .unwrap();
    let p = &recovered["payload"];
    assert_eq!(p["subscription_id"], "dispatch");
    assert_eq!(p["event_id"], expected[0]);
    assert_eq!(time_of(&p["failing_since"]), since);
    assert_eq!(p["attempts"], failed as i64);
    assert_eq!(p["last_error"], Value::Null);
    assert_eq!(
        time_of(&recovered["effective_at"]),
        time_of(&delivered_first["attempted_at"])
    );
    let sub = get_json(&app, &admin, "/v1/subscriptions/dispatch").await;
    assert_eq!(sub["state"], "delivering", "{sub}");
    assert_eq!(sub["failing_since"], Value::Null);

    // Neither health event reached a receiver.
    let health_ids = [failing_id, recovered["id"].as_i64().unwrap()];
    for r in receiver.received() {
        assert!(
            !health_ids.contains(&r.event_id),
            "{} at {}",
            r.event_id,
            r.path
        );
        let body: Value = serde_json::from_slice(&r.body).unwrap();
        assert!(!body["type"].as_str().unwrap().starts_with("subscription."));
    }
    assert!(
        !receiver.accepted("/everything").is_empty(),
        "the subscription of every type got the track's events"
    );
}

/// A receiver that cannot be reached, at a URL carrying a token: the
/// deliveries view (administrators) shows the connection error with the
/// URL, the `subscription.failing` event (every event reader) the same
/// error without it.
async fn a_failing_event_does_not_show_the_url(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let admin = app.token(Role::Admin).await;
    let operator = app.token(Role::Operator).await;
    // A port nothing listens on: bound, then closed.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let url = format!("http://127.0.0.1:{port}/hook?token=tok-4f9a");
    subscribe(&app, &admin, "dispatch", &url).await;
    let age = FAILING_AFTER_S.to_string();
    let _instance = start_instance(db, &[("TG_WEBHOOK_FAILING_AFTER_S", &age)]);
    submit_track(&app, 5).await;
    let events = wait_health(&app, &operator, |e| !e.is_empty()).await;
    let last_error = events[0]["payload"]["last_error"].as_str().unwrap();
    let deliveries = "/v1/subscriptions/dispatch/deliveries?limit=1";
    let page = get_json(&app, &admin, deliveries).await;
    let recorded = page["deliveries"][0]["error"].as_str().unwrap();
    assert!(recorded.contains("tok-4f9a"), "{recorded}");
    assert!(!last_error.contains("tok-4f9a"), "{last_error}");
    assert!(!last_error.contains(&port.to_string()), "{last_error}");
    assert!(
        last_error.starts_with("error sending request"),
        "{last_error}"
    );
}

async fn a_killed_instance_delivers_after_restart(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let admin = app.token(Role::Admin).await;
    let receiver = Receiver::default();
    receiver.behaviour.lock().unwrap().hang = true;
    let base = receiver.start().await;
    let secret = subscribe(&app, &admin, "dispatch", &format!("{base}/dispatch")).await;
    // A long timeout: the request is still held when the instance dies.
    let mut first = start_instance(
        db,
        &[("TG_WEBHOOK_TIMEOUT_S", "8"), ("TG_WEBHOOK_LEASE_S", "9")],
    );
    let expected = submit_track(&app, 5).await;
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while receiver
        .behaviour
        .lock()
        .unwrap()
        .in_flight
        .get("/dispatch")
        != Some(&1)
    {
        assert!(std::time::Instant::now() < deadline, "no delivery started");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    first.kill();
    let sub = app.store.subscription("dispatch").await.unwrap().unwrap();
    assert_eq!(
        sub.delivered_through, 0,
        "nothing was delivered before the kill"
    );
    assert!(receiver.accepted("/dispatch").is_empty());

    receiver.behaviour.lock().unwrap().hang = false;
    // The dead instance's lease (9 s from its claim, just before the kill)
    // must expire before another instance takes the subscription over.
    let started = std::time::Instant::now();
    let _second = start_instance(db, &[]);
    receiver
        .wait_for("/dispatch", &expected, Duration::from_secs(20))
        .await;
    assert!(receiver.accepted("/dispatch").is_sorted());
    assert!(
        started.elapsed() > Duration::from_secs(6),
        "delivered after {:?}: before the dead lease expired",
        started.elapsed()
    );
    for r in receiver.received() {
        assert!(signature_valid(&secret, &r.signature, &r.body));
    }
}

async fn a_refused_subscription_writes_nothing(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    let admin = app.token(Role::Admin).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let put = |token: &str, id: &str, body: Value| {
        app.client
            .put(app.url(&format!("/v1/subscriptions/{id}")))
            .bearer_auth(token)
            .json(&body)
            .send()
    };
    for (body, pointer) in [
        (json!({"url": "ftp://dispatch.example/hook"}), "/url"),
        (json!({"url": "file:///etc/passwd"}), "/url"),
        (json!({"url": "http://user:pw@127.0.0.1/hook"}), "/url"),
        (json!({"url": "not a url"}), "/url"),
        (
            json!({"url": "http://127.0.0.1/hook", "line": "no such/line"}),
            "/line",
        ),
        // On the event log only: no webhook delivers it (docs/events.md).
        (
            json!({"url": "http://127.0.0.1/hook", "types": ["decision.created", "subscription.failing"]}),
            "/types/1",
        ),
    ] {
        let r = put(&admin, "dispatch", body.clone()).await.unwrap();
        assert_eq!(r.status(), 422, "{body}");
        let problem: Value = r.json().await.unwrap();
        assert_eq!(problem["errors"][0]["pointer"], pointer, "{body}");
    }
    let r = put(&admin, "bad id!", json!({"url": "http://127.0.0.1/hook"}))
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let r = put(
        &dispatcher,
        "dispatch",
        json!({"url": "http://127.0.0.1/hook"}),
    )
    .await
    .unwrap();
    assert_eq!(r.status(), 403);
    assert!(app.store.subscriptions().await.unwrap().is_empty());
    let r = app
        .get("/v1/subscriptions/dispatch")
        .bearer_auth(&admin)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 404);
}

/// Two instances on one PostgreSQL: each subscription is delivered by one
/// at a time (the receiver never holds two requests of one subscription)
/// and each event reaches each subscription once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_instances_do_not_deliver_twice() {
    let Some(db) = TestDb::postgres().await else {
        return;
    };
    let app = TestApp::spawn(&db).await;
    load_sample_data(&app).await;
    let admin = app.token(Role::Admin).await;
    let receiver = Receiver::default();
    let base = receiver.start().await;
    let hooks = ["a", "b", "c", "d"];
    for hook in hooks {
        subscribe(&app, &admin, hook, &format!("{base}/{hook}")).await;
    }
    let _one = start_instance(&db, &[]);
    let _two = start_instance(&db, &[]);
    let mut expected = Vec::new();
    for ago_s in [30, 20, 10] {
        expected = submit_track(&app, ago_s).await;
    }
    for hook in hooks {
        receiver
            .wait_for(&format!("/{hook}"), &expected, Duration::from_secs(20))
            .await;
    }
    let mut per_event: BTreeMap<(String, i64), usize> = BTreeMap::new();
    for r in receiver.received() {
        *per_event.entry((r.path, r.event_id)).or_default() += 1;
    }
    assert!(
        per_event.values().all(|&n| n == 1),
        "some event delivered twice: {per_event:?}"
    );
    for hook in hooks {
        assert!(receiver.accepted(&format!("/{hook}")).is_sorted());
    }
    assert_eq!(receiver.behaviour.lock().unwrap().most_in_flight, 1);
    // The filter is the one the subscriptions were given.
    let stored = app.store.subscription("a").await.unwrap().unwrap();
    assert_eq!(
        stored.filter,
        EventFilter {
            line_id: Some("coastal".to_string().into()),
            section_id: None,
            types: vec![EventType::DecisionCreated, EventType::TrackReceived],
        }
    );
}
