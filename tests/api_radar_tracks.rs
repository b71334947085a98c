//! Tracks made from real NEXRAD products are tracks the service takes:
//! `radar tracks --retime` of the KLOT MDA pair (`tests/fixtures/nexrad/`),
//! circulation 442 as the 04:22:17 and the 04:27:31 scans saw it, posted
//! in scan order to `POST /v1/vortex-tracks` on both backends: 201 each,
//! the second scan the same vortex id.
mod common;

use common::{TestApp, TestDb, load_sample_data};
use serde_json::Value;
use std::path::PathBuf;
use tornado_guard::access::Role;
use tornado_guard::cli::radar::{TracksArgs, tracks};

on_both_backends!(retimed_radar_tracks_are_accepted);

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/nexrad")
        .join(name)
}

async fn retimed_radar_tracks_are_accepted(db: &TestDb) {
    let app = TestApp::spawn(db).await;
    load_sample_data(&app).await;
    let dispatcher = app.token(Role::Dispatcher).await;
    let args = TracksArgs {
        files: vec![
            fixture("LOT_NMD_2021_06_21_04_22_17"),
            fixture("LOT_NMD_2021_06_21_04_27_31"),
        ],
        retime: true,
        config: None,
    };
    let now = time::OffsetDateTime::now_utc()
        .replace_millisecond(0)
        .unwrap();
    let all = tracks(&args, now).unwrap();
    assert_eq!(all.len(), 25 + 31);
    let circulation: Vec<&Value> = all
        .iter()
        .filter(|t| t["vortex_id"] == "nexrad:LOT:mda:442")
        .collect();
    assert_eq!(circulation.len(), 2);
    for (i, track) in circulation.into_iter().enumerate() {
        let r = app
            .post("/v1/vortex-tracks")
            .bearer_auth(&dispatcher)
            .header("x-request-id", format!("radar-{i}"))
            .json(track)
            .send()
            .await
            .unwrap();
        let status = r.status();
        let body: Value = r.json().await.unwrap();
        assert_eq!(status, 201, "{body}");
        assert_eq!(body["vortex_id"], "nexrad:LOT:mda:442", "{body}");
    }
}
