//! A track whose parts disagree (`operations.md` §5, issue 13) over HTTP on
//! both backends: the outside tester's case, a path point an hour ahead
//! somewhere else that the motion does not go, was answered 201 with no
//! section. It is now assessed on the union of what each part predicts:
//! the sections on the motion and those at the path point, each naming the
//! disagreement, none CONTINUE, stored, shown by the status and replayed
//! identical.

mod common;

use common::{TestApp, TestDb, load_sample_data, track_now};
use serde_json::{Value, json};
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use tornado_guard::access::Role;

on_both_backends!(
    a_path_the_motion_does_not_go_is_assessed_on_both,
    out_of_order_and_absurd_times_are_assessed_not_refused
);

/// The sample crossing track (moving east across the bridge CL-05) with
/// one path point `ahead_s` after the observation at (39.000797,
/// 139.837113), a vertex of section CL-18 (`data/lines/coastal-line.json`),
/// about 27 km north-north-east of the centre, where the motion (east) does
/// not go.
fn disagreeing(ahead_s: i64) -> Value {
    let mut track = track_now(include_str!("../data/tracks/crossing-bridge.json"), 5);
    let observed = OffsetDateTime::parse(track["observed_at"].as_str().unwrap(), &Rfc3339).unwrap();
    let at = observed + time::Duration::seconds(ahead_s);
    track["path"] =
        json!([{"at": at.format(&Rfc3339).unwrap(), "lat_deg": 39.000797, "lon_deg": 139.837113}]);
    track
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

fn section_ids(answer: &Value) -> Vec<String> {
    answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["section_id"].as_str().unwrap().to_string())
        .collect()
}

async fn a_path_the_motion_does_not_go_is_assessed_on_both(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let auditor = app.token(Role::Auditor).await;
    let operator = app.token(Role::Operator).await;
    // What the motion alone reaches: the same track without a path (another
    // vortex id, so that it is not superseded).
    let mut motion_only = track_now(include_str!("../data/tracks/crossing-bridge.json"), 5);
    motion_only["vortex_id"] = json!("V-motion-only");
    let on_motion = section_ids(&submit(&app, &dispatcher, &motion_only).await);
    assert!(on_motion.contains(&"CL-05".to_string()), "{on_motion:?}");

    let answer = submit(&app, &dispatcher, &disagreeing(3600)).await;
    let ids = section_ids(&answer);
    for id in &on_motion {
        assert!(
            ids.contains(id),
            "{id} on the motion is missing from {ids:?}"
        );
    }
    assert!(
        ids.contains(&"CL-18".to_string()),
        "the path point's section: {ids:?}"
    );
    // The issues: beyond the horizon (3600 s > 900 s), and the path toward
    // it is far from the motion at the horizon.
    let kinds: Vec<&str> = answer["data_issues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        ["path_beyond_horizon", "path_unreachable"],
        "{answer}"
    );
    assert_eq!(answer["data_issues"][0]["pointer"], "/path/0");
    assert!(
        answer["corridor"]["path"]
            .as_str()
            .unwrap()
            .contains("disagree")
    );
    for s in answer["sections"].as_array().unwrap() {
        let id = &s["section_id"];
        assert_ne!(s["evaluation"]["recommendation"], "CONTINUE", "{id}");
        assert_eq!(s["data_issues"], answer["data_issues"], "{id}");
        let reason = s["evaluation"]["reasons"][0].as_str().unwrap();
        assert!(
            reason.starts_with("track parts disagree: path point 0 is 3600 s after"),
            "{id}: {reason}"
        );
    }
    // The section at the path point is held for the whole horizon (its
    // time is not usable): the window opens at the observation − lead
    // margin and τ_out is the horizon.
    let cl18 = answer["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["section_id"] == "CL-18")
        .unwrap();
    assert_eq!(cl18["window"]["tau_in_s"], 0.0);
    assert_eq!(cl18["window"]["tau_out_s"], 900.0);
    assert!(cl18["window"]["closest_m"].as_f64().unwrap() < 1e-6);

    // Stored with the issue, replayed identical, shown by the status.
    let id = cl18["decision_id"].as_str().unwrap();
    let d: Value = app
        .get(&format!("/v1/decisions/{id}"))
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let stored = &d["record"]["assessment"]["section"];
    assert_eq!(stored["data_issues"], answer["data_issues"]);
    assert_eq!(d["record"]["inputs"]["config"]["track_parts_rule"], true);
    let replay: Value = app
        .post(&format!("/v1/decisions/{id}/replay"))
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(replay["identical"], true, "{replay}");
    let status: Value = app
        .get("/v1/sections/CL-18/status")
        .bearer_auth(&operator)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(
        status["recommendation"],
        cl18["evaluation"]["recommendation"]
    );
    assert!(
        status["governing"]["reasons"][0]
            .as_str()
            .unwrap()
            .starts_with("track parts disagree"),
        "{status}"
    );
    let verify: Value = app
        .get("/v1/audit/verify")
        .bearer_auth(&auditor)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(verify["status"], "intact");
}

async fn out_of_order_and_absurd_times_are_assessed_not_refused(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    // 100 years ahead (36 525 days): beyond the horizon, a disc at the point.
    let mut far = disagreeing(36_525 * 86_400);
    far["vortex_id"] = json!("V-far");
    let answer = submit(&app, &dispatcher, &far).await;
    let ids = section_ids(&answer);
    assert!(
        ids.contains(&"CL-05".to_string()) && ids.contains(&"CL-18".to_string()),
        "{ids:?}"
    );
    assert_eq!(answer["data_issues"][0]["kind"], "path_beyond_horizon");
    // Out of time order and before the observation: assessed (was 422).
    let mut unordered = disagreeing(600);
    let observed =
        OffsetDateTime::parse(unordered["observed_at"].as_str().unwrap(), &Rfc3339).unwrap();
    let at = |s: i64| {
        (observed + time::Duration::seconds(s))
            .format(&Rfc3339)
            .unwrap()
    };
    unordered["vortex_id"] = json!("V-unordered");
    unordered["path"].as_array_mut().unwrap().extend([
        json!({"at": at(300), "lat_deg": 38.775, "lon_deg": 139.76}),
        json!({"at": at(-60), "lat_deg": 38.775, "lon_deg": 139.72}),
    ]);
    let answer = submit(&app, &dispatcher, &unordered).await;
    let kinds: Vec<&str> = answer["data_issues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["kind"].as_str().unwrap())
        .collect();
    for kind in ["path_out_of_order", "path_before_observation"] {
        assert!(kinds.contains(&kind), "{kind} in {kinds:?}");
    }
    assert!(section_ids(&answer).contains(&"CL-05".to_string()));
    // A path coordinate out of range is still refused, naming it.
    let mut bad = disagreeing(600);
    bad["path"][0]["lon_deg"] = json!(181.0);
    let r = app
        .post("/v1/vortex-tracks")
        .bearer_auth(&dispatcher)
        .json(&bad)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["errors"][0]["pointer"], "/path/0/lon_deg");
}
