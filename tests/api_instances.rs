//! Two service instances on one PostgreSQL (the production deployment):
//! concurrent submissions keep one unbroken chain and never duplicate a
//! decision, including the same track sent to both at once.

mod common;

use common::{TestApp, TestDb, load_sample_data, track_now};
use serde_json::{Value, json};
use std::collections::BTreeSet;
use tornado_guard::access::Role;

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn two_instances_keep_one_chain() {
    let Some(db) = TestDb::postgres().await else {
        return;
    };
    let a = TestApp::spawn(&db).await;
    let b = TestApp::spawn(&db).await;
    load_sample_data(&a).await;
    let dispatcher = a.token(Role::Dispatcher).await;
    let auditor = a.token(Role::Auditor).await;

    // Distinct vortices, half through each instance, all at once; and the
    // same track through both instances at once.
    let mut tracks = Vec::new();
    for i in 0..6 {
        let mut t = track_now(include_str!("../data/tracks/crossing-bridge.json"), i);
        t["vortex_id"] = json!(format!("V-{i}"));
        tracks.push(t);
    }
    let twin = track_now(include_str!("../data/tracks/parallel.json"), 0);
    let submit = |app: &TestApp, t: Value| {
        let (client, url, token) = (
            app.client.clone(),
            app.url("/v1/vortex-tracks"),
            dispatcher.clone(),
        );
        tokio::spawn(async move {
            let r = client
                .post(url)
                .bearer_auth(token)
                .json(&t)
                .send()
                .await
                .unwrap();
            let status = r.status().as_u16();
            (status, r.json::<Value>().await.unwrap())
        })
    };
    let mut handles = Vec::new();
    for (i, t) in tracks.into_iter().enumerate() {
        handles.push(submit(if i % 2 == 0 { &a } else { &b }, t));
    }
    handles.push(submit(&a, twin.clone()));
    handles.push(submit(&b, twin));
    let mut answers = Vec::new();
    for h in handles {
        answers.push(h.await.unwrap());
    }
    for (status, body) in &answers {
        assert!(*status == 201 || *status == 200, "{status}: {body}");
    }
    // The twin: one 201 and one retry (200) with the same decisions.
    let (twin_a, twin_b) = (&answers[6], &answers[7]);
    assert_eq!(
        [twin_a.0, twin_b.0].iter().filter(|s| **s == 201).count(),
        1,
        "{} {}",
        twin_a.0,
        twin_b.0
    );
    assert_eq!(twin_a.1["sections"], twin_b.1["sections"]);

    // One chain, every returned decision stored exactly once.
    let v: Value = b
        .get("/v1/audit/verify")
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(v["status"], "intact", "{v}");
    let returned: BTreeSet<String> = answers
        .iter()
        .flat_map(|(_, body)| {
            body["sections"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s["decision_id"].as_str().unwrap().to_string())
        })
        .collect();
    let stored = a.store.decisions_after(0, 10_000).await.unwrap();
    let stored_ids: BTreeSet<String> = stored.iter().map(|d| d.index.id.to_string()).collect();
    assert_eq!(stored.len(), stored_ids.len(), "no duplicate decisions");
    assert_eq!(
        returned, stored_ids,
        "every returned decision is stored, nothing else is"
    );
    assert_eq!(v["verified"].as_u64().unwrap() as usize, stored.len());
}
