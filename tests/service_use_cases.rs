//! The use cases called directly, without HTTP, as the CLI and other
//! adapters call them: submit the sample crossing track, read a section's
//! status, release a decision, list and verify, on a real SQLite file and a
//! real PostgreSQL database.
//!
//! Expected values: the sample track `data/tracks/crossing-bridge.json` on
//! the sample line gives STOP at the bridge CL-05 (README, "Try the decision
//! service"); the roles are those of `operations.md` §7.

mod common;

use common::TestDb;
use tornado_guard::access::Role;
use tornado_guard::ids::SectionId;
use tornado_guard::ops::config::DecisionConfig;
use tornado_guard::ops::evaluate::RecommendationName;
use tornado_guard::ops::track::VortexTrack;
use tornado_guard::service::decisions::{ChainStatus, DecisionQuery};
use tornado_guard::service::status::When;
use tornado_guard::service::submit::Submitted;
use tornado_guard::service::{Actor, Service, ServiceError};
use tornado_guard::store;

on_both_backends!(the_use_cases_run_without_http);

fn actor(role: Role) -> Actor {
    Actor {
        token_id: uuid::Uuid::new_v4(),
        role,
        request_id: Some("service-test".into()),
    }
}

/// The sample crossing track, observed now.
fn crossing_track() -> VortexTrack {
    let mut track: serde_json::Value =
        serde_json::from_str(include_str!("../data/tracks/crossing-bridge.json")).unwrap();
    let now = time::OffsetDateTime::now_utc()
        .replace_nanosecond(0)
        .unwrap();
    tornado_guard::cli::retime::retime(&mut track, now).unwrap();
    serde_json::from_value(track).unwrap()
}

async fn the_use_cases_run_without_http(db: &TestDb) {
    let store = store::connect(db.url()).await.unwrap();
    store.migrate().await.unwrap();
    tornado_guard::demo::load(store.as_ref()).await.unwrap();
    let service = Service::new(store, DecisionConfig::default());
    let (dispatcher, operator) = (actor(Role::Dispatcher), actor(Role::Operator));

    // Only a dispatcher submits; the refusal writes nothing.
    let refused = service.submit_track(&operator, crossing_track()).await;
    assert!(matches!(
        refused,
        Err(ServiceError::Forbidden {
            role: Role::Operator,
            ..
        })
    ));
    let Submitted::Created(answer) = service
        .submit_track(&dispatcher, crossing_track())
        .await
        .unwrap()
    else {
        panic!("a new track is created");
    };
    let bridge = answer
        .sections
        .iter()
        .find(|s| s.assessment.section_id == "CL-05")
        .expect("the bridge is affected");
    assert_eq!(bridge.assessment.evaluation.recommendation.as_str(), "STOP");
    assert_eq!(bridge.audit_hash.len(), 64);

    // Its status inside the window is that STOP; a release ends it.
    let at = When::new(Some(bridge.assessment.window.start), None);
    let section = SectionId::from("CL-05");
    let status = service
        .section_status(&operator, &section, at)
        .await
        .unwrap();
    assert_eq!(status.recommendation, Some(RecommendationName::Stop));
    let release = service
        .release(&dispatcher, bridge.decision_id, "checked on site")
        .await
        .unwrap();
    let record: serde_json::Value = serde_json::from_str(release.record.get()).unwrap();
    assert_eq!(record["amends"], bridge.decision_id.to_string());
    let after = When::new(None, None);
    let status = service
        .section_status(&operator, &section, after)
        .await
        .unwrap();
    assert!(
        status
            .covering
            .iter()
            .all(|c| c.decision_id != bridge.decision_id || c.released_by.is_some())
    );

    // An invalid input names the field relative to the use case's input.
    let bad = DecisionQuery {
        limit: Some(0),
        ..DecisionQuery::default()
    };
    match service.list_decisions(&operator, &bad).await {
        Err(ServiceError::Invalid(errors)) => assert_eq!(errors[0].pointer, "/limit"),
        other => panic!("expected an invalid limit, got {other:?}"),
    }
    let page = service
        .list_decisions(&operator, &DecisionQuery::default())
        .await
        .unwrap();
    assert_eq!(page.decisions.len(), answer.sections.len() + 1);
    let auditor = actor(Role::Auditor);
    let chain = service.verify_chain(&auditor).await.unwrap();
    assert_eq!(chain.status, ChainStatus::Intact);
    // The decisions and the release, the track's entry, and one entry per
    // master-data version the demo loaded.
    assert_eq!(chain.receipts_checked, 1);
    assert!(chain.master_versions_checked > 0);
    assert_eq!(
        chain.verified,
        answer.sections.len() as i64 + 1 + 1 + chain.master_versions_checked as i64
    );
}
