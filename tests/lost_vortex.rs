//! Stale and lost vortices (`operations.md` §4), on both backends: the
//! service's watch is run pass by pass at chosen times (the injected clock
//! of `Service::watch_vortices`) over the database a running service
//! answers from, so status, release, replay and verification are read over
//! HTTP.
//!
//! The scene: the shipped crossing track with V_max 20 m/s (V_d 22 m/s,
//! where some sections it crosses are CONTINUE and others RESTRICT: the
//! test checks the scene has both), observed 420 s ago, so that it is
//! stale (> `stale_after` = 180 s) and lost (> `lost_after` = 2 × 180 s,
//! the defaults) at the real clock, while still within the ±600 s a
//! submission may be from the server clock.

mod common;

use common::{TestApp, TestDb, load_sample_data, track_now};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::sync::Arc;
use time::format_description::well_known::Rfc3339;
use time::{Duration, OffsetDateTime};
use tornado_guard::access::Role;
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::service::Service;
use tornado_guard::store;

on_both_backends!(
    a_lost_vortex_holds_its_sections_and_never_continues,
    two_instances_write_a_loss_once
);

const CROSSING: &str = include_str!("../data/tracks/crossing-bridge.json");

fn time_of(v: &Value) -> OffsetDateTime {
    OffsetDateTime::parse(v.as_str().unwrap(), &Rfc3339).unwrap()
}

struct Scene {
    app: TestApp,
    dispatcher: String,
    auditor: String,
    /// The answer to the scan, and its observation time.
    answer: Value,
    observed_at: OffsetDateTime,
}

/// The service with the sample data and the crossing track, observed 420 s
/// ago, submitted as vortex `L-1`.
async fn scene(db: &TestDb) -> Scene {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let auditor = app.token(Role::Auditor).await;
    let mut track = track_now(CROSSING, 420);
    track["vortex_id"] = json!("L-1");
    track["v_max_ms"] = json!(20.0);
    let answer = submit(&app, &dispatcher, &track).await;
    let observed_at = time_of(&track["observed_at"]);
    Scene {
        app,
        dispatcher,
        auditor,
        answer,
        observed_at,
    }
}

async fn submit(app: &TestApp, token: &str, track: &Value) -> Value {
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(token)
        .json(track)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    r.json().await.unwrap()
}

impl Scene {
    async fn replay(&self, id: &str) -> Value {
        let r = self
            .app
            .post(&format!("/v1/decisions/{id}/replay"))
            .bearer_auth(&self.auditor)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
        r.json().await.unwrap()
    }

    async fn get(&self, path: &str) -> Value {
        let r = self
            .app
            .get(path)
            .bearer_auth(&self.auditor)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "{path}");
        r.json().await.unwrap()
    }

    /// The recommendation and speed of each section of the scan's answer.
    fn answered(&self) -> BTreeMap<String, (String, Value)> {
        self.answer["sections"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| {
                (
                    s["section_id"].as_str().unwrap().to_string(),
                    (
                        s["evaluation"]["recommendation"]
                            .as_str()
                            .unwrap()
                            .to_string(),
                        s["evaluation"]["speed_kmh"].clone(),
                    ),
                )
            })
            .collect()
    }

    /// Every lost-vortex decision of vortex L-1, by section (each section
    /// must have at most one).
    async fn lost_decisions(&self) -> BTreeMap<String, Value> {
        let page = self.get("/v1/decisions?vortex=L-1&limit=500").await;
        let mut out = BTreeMap::new();
        for d in page["decisions"].as_array().unwrap() {
            let r = &d["record"];
            if r["kind"] == "lost_vortex" {
                let section = r["section_id"].as_str().unwrap().to_string();
                assert!(
                    out.insert(section.clone(), d.clone()).is_none(),
                    "two lost-vortex decisions for {section}"
                );
            }
        }
        out
    }
}

fn service(store: Arc<dyn tornado_guard::store::Store>) -> Service {
    Service::new(store, DecisionConfig::default())
}

/// The whole life of one loss: stale alarm once, then lost; every section
/// of the scan held at least at its restriction (CONTINUE → STOP, RESTRICT
/// and STOP kept) with the reason; a section the grown corridor reaches
/// later gets STOP; replay reproduces a lost decision; a release ends one
/// section's and the watch does not write it again; a new scan supersedes
/// the rest; the chain verifies.
async fn a_lost_vortex_holds_its_sections_and_never_continues(db: &TestDb) {
    let s = scene(db).await;
    let watch = service(s.app.store.clone());
    let t0 = s.observed_at;
    let answered = s.answered();
    let reason = format!(
        "vortex lost: no scan since {}",
        t0.format(&Rfc3339).unwrap()
    );

    // 300 s after the scan: stale (alarm once), not lost: nothing written.
    let pass = watch
        .watch_vortices(t0 + Duration::seconds(300))
        .await
        .unwrap();
    assert_eq!((pass.stale.len(), pass.alarmed.len()), (1, 1));
    assert!(pass.lost.is_empty() && pass.stored.is_empty());
    let again = watch
        .watch_vortices(t0 + Duration::seconds(310))
        .await
        .unwrap();
    assert_eq!(
        (again.stale.len(), again.alarmed.len()),
        (1, 0),
        "one alarm per staleness"
    );
    assert!(s.lost_decisions().await.is_empty());

    // 420 s: lost. Every section of the scan (and any the corridor grown to
    // 430 s reaches) has one lost-vortex decision.
    let lost_at = t0 + Duration::seconds(420);
    let pass = watch.watch_vortices(lost_at).await.unwrap();
    assert_eq!(pass.lost.len(), 1);
    assert!(pass.failed.is_empty(), "{:?}", pass.failed);
    let lost = s.lost_decisions().await;
    assert_eq!(lost.len(), pass.stored.len());
    let names: Vec<&str> = answered.values().map(|(r, _)| r.as_str()).collect();
    assert!(
        names.contains(&"CONTINUE"),
        "the scene needs a CONTINUE: {names:?}"
    );
    assert!(
        names.contains(&"RESTRICT"),
        "the scene needs a RESTRICT: {names:?}"
    );
    for (section, (was, speed)) in &answered {
        let r = &lost[section]["record"];
        let expected = if was == "CONTINUE" {
            "STOP"
        } else {
            was.as_str()
        };
        assert_eq!(r["recommendation"], expected, "{section} was {was}");
        assert_eq!(
            r["speed_kmh"].as_f64(),
            speed.as_f64(),
            "{section}: a RESTRICT keeps its speed"
        );
        assert_eq!(r["assessment"]["reasons"][0], reason.as_str());
        assert!(r["window_end"].is_null(), "open until a scan or a release");
        assert_eq!(time_of(&r["window_start"]), lost_at);
        assert!(r["actor"]["lost_vortex_watch"].is_string());
    }
    // The status of a CONTINUE section is now STOP, for that reason.
    let (cont, _) = answered.iter().find(|(_, (r, _))| r == "CONTINUE").unwrap();
    let at = (lost_at + Duration::seconds(1)).format(&Rfc3339).unwrap();
    let status_path = format!("/v1/sections/{cont}/status?at={}", at.replace('+', "%2B"));
    let st = s.get(&status_path).await;
    assert_eq!(st["recommendation"], "STOP", "{st}");
    assert_eq!(st["governing"]["reasons"][0], reason.as_str());
    assert!(st["governing"]["window_end"].is_null());
    // A later pass at the same loss writes nothing again.
    let pass = watch
        .watch_vortices(lost_at + Duration::seconds(10))
        .await
        .unwrap();
    assert!(
        pass.stored.is_empty(),
        "{} written twice",
        pass.stored.len()
    );

    // Two hours on, the grown corridor (r₀ + σ·Δ = 500 m + 3 m/s × 7200 s)
    // reaches sections the scan's corridor did not: STOP.
    let pass = watch.watch_vortices(t0 + Duration::hours(2)).await.unwrap();
    let lost = s.lost_decisions().await;
    let new: Vec<&String> = lost.keys().filter(|k| !answered.contains_key(*k)).collect();
    assert!(!new.is_empty() && new.len() == pass.stored.len(), "{new:?}");
    for k in &new {
        let r = &lost[*k]["record"];
        assert_eq!(r["recommendation"], "STOP");
        assert!(
            r["inputs"]["lost"].is_null(),
            "inputs hold track and config only"
        );
        assert!(
            r["lost"]["kept"].is_null(),
            "no decision of the scan was kept"
        );
        assert!(r["assessment"]["inside"].as_bool().unwrap());
    }

    // Replay reproduces a lost decision from its stored inputs.
    let id = lost[cont]["record"]["id"].as_str().unwrap();
    let replay = s.replay(id).await;
    assert_eq!(replay["identical"], true, "{replay}");
    let new_id = lost[new[0]]["record"]["id"].as_str().unwrap();
    let replay = s.replay(new_id).await;
    assert_eq!(replay["identical"], true, "{replay}");

    // A dispatcher releases the new section's lost decision: it ends, and
    // the watch does not write it again for this loss.
    let r = s
        .app
        .post(&format!("/v1/decisions/{new_id}/release"))
        .bearer_auth(&s.dispatcher)
        .json(&json!({"reason": "line walked and clear"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let pass = watch
        .watch_vortices(t0 + Duration::hours(2) + Duration::seconds(10))
        .await
        .unwrap();
    assert!(pass.stored.is_empty());
    let later = (t0 + Duration::hours(2) + Duration::seconds(20))
        .format(&Rfc3339)
        .unwrap();
    let st = s
        .get(&format!(
            "/v1/sections/{}/status?at={}",
            new[0],
            later.replace('+', "%2B")
        ))
        .await;
    assert!(st["recommendation"].is_null(), "released: {st}");

    // A new scan of the vortex supersedes the lost decisions.
    let mut track = track_now(CROSSING, 0);
    track["vortex_id"] = json!("L-1");
    track["v_max_ms"] = json!(20.0);
    submit(&s.app, &s.dispatcher, &track).await;
    let st = s.get(&format!("/v1/sections/{cont}/status")).await;
    let lost_entry = st["covering"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["reasons"][0] == reason.as_str())
        .expect("the lost decision still covers the section");
    assert_eq!(lost_entry["superseded"], true, "{st}");
    assert_ne!(st["governing"]["reasons"][0], reason.as_str());
    let pass = watch.watch_vortices(store::now_utc_millis()).await.unwrap();
    assert!(pass.lost.is_empty() && pass.stored.is_empty());

    let verify = s.get("/v1/audit/verify").await;
    assert_eq!(verify["status"], "intact", "{verify}");
}

/// Two instances on one database run the watch at the same time: the loss
/// is written once (the key is checked in the append transaction), and the
/// chain verifies.
async fn two_instances_write_a_loss_once(db: &TestDb) {
    let s = scene(db).await;
    let a = service(store::connect(db.url()).await.unwrap());
    let b = service(store::connect(db.url()).await.unwrap());
    let at = s.observed_at + Duration::seconds(420);
    let (pa, pb) = tokio::join!(a.watch_vortices(at), b.watch_vortices(at));
    let (pa, pb) = (pa.unwrap(), pb.unwrap());
    assert!(pa.failed.is_empty() && pb.failed.is_empty());
    let lost = s.lost_decisions().await;
    assert!(lost.len() >= s.answered().len());
    assert_eq!(pa.stored.len() + pb.stored.len(), lost.len());
    let verify = s.get("/v1/audit/verify").await;
    assert_eq!(verify["status"], "intact", "{verify}");
}
