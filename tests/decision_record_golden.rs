//! The decision record keeps the bytes the chain already holds.
//!
//! `tests/golden/records/` holds three records the service wrote before the
//! record had a type (commit 7507d63, before the typed `DecisionRecord`), taken
//! from the database `tests/fixtures/legacy-db/` (`make.sh` there says how
//! it was written): a recommendation, the dynamic check's escalation of it,
//! and a dispatcher's release of that escalation, each as its canonical JSON
//! and with its link in the chain (`chain.json`). The expected bytes and
//! hashes are those files, written by the old code; nothing here computes
//! them.

use serde::Deserialize;
use tornado_guard::audit::record::{Author, DecisionRecord, RecordBody, TrackContext};
use tornado_guard::audit::{DecisionIndex, DecisionKind, link_hash_canonical};

const RECOMMENDATION: &str = include_str!("golden/records/recommendation.json");
const ESCALATION: &str = include_str!("golden/records/escalation.json");
const RELEASE: &str = include_str!("golden/records/release.json");
const CHAIN: &str = include_str!("golden/records/chain.json");

/// A golden record's place in the chain, as the old store wrote it.
#[derive(Deserialize)]
struct Link {
    kind: String,
    seq: i64,
    prev_hash: String,
    hash: String,
}

fn links() -> Vec<Link> {
    serde_json::from_str(CHAIN).unwrap()
}

fn golden() -> [(&'static str, &'static str); 3] {
    [
        ("recommendation", RECOMMENDATION.trim_end()),
        ("escalation", ESCALATION.trim_end()),
        ("release", RELEASE.trim_end()),
    ]
}

fn read(text: &str) -> DecisionRecord {
    DecisionRecord::from_stored(text).unwrap()
}

/// Each stored record reads as its type, writes back to the same bytes,
/// and hashes to the link the old store computed.
#[test]
fn each_kind_reads_and_writes_the_stored_bytes() {
    let links = links();
    for (kind, text) in golden() {
        let record = read(text);
        assert_eq!(record.kind().as_str(), kind);
        assert_eq!(record.canonical(), text, "{kind}: the same canonical bytes");
        let link = links.iter().find(|l| l.kind == kind).unwrap();
        assert_eq!(
            link_hash_canonical(link.seq, &link.prev_hash, &record.canonical()),
            link.hash,
            "{kind}: the same chain hash"
        );
        assert_eq!(DecisionIndex::from(&record).kind, record.kind());
    }
}

/// The recommendation constructor, given the parts of the stored
/// recommendation, writes its bytes.
#[test]
fn the_recommendation_constructor_writes_the_stored_bytes() {
    let stored = read(RECOMMENDATION.trim_end());
    let RecordBody::Recommendation { inputs, assessment } = &stored.body else {
        panic!("not a recommendation");
    };
    let ctx = TrackContext {
        track: &inputs.track,
        track_hash: &inputs.track_hash,
        design_wind_speed_ms: assessment.design_wind_speed_ms,
        corridor: &assessment.corridor,
        config: &inputs.config,
        author: &stored.actor,
        request_id: stored.request_id.as_deref(),
        at: stored.created_at,
        radar: inputs.radar.as_ref(),
    };
    let built = DecisionRecord::recommendation(stored.id, &assessment.section, &ctx);
    assert_eq!(built.canonical(), RECOMMENDATION.trim_end());
}

/// The escalation constructor, given the recommendation it amends and the
/// stored check result, writes the stored escalation's bytes; so does the
/// release constructor for the release of that escalation.
#[test]
fn the_escalation_and_release_constructors_write_the_stored_bytes() {
    let links = links();
    let hash_of = |kind: &str| links.iter().find(|l| l.kind == kind).unwrap().hash.clone();
    let recommendation = read(RECOMMENDATION.trim_end());
    let escalation = read(ESCALATION.trim_end());
    let RecordBody::Escalation {
        dynamic_check_id,
        assessment,
        ..
    } = &escalation.body
    else {
        panic!("not an escalation");
    };
    let built = DecisionRecord::escalation(
        escalation.id,
        &recommendation,
        &hash_of("recommendation"),
        *dynamic_check_id,
        &assessment.dynamic,
        escalation.created_at,
    )
    .unwrap();
    assert_eq!(built.canonical(), ESCALATION.trim_end());

    let release = read(RELEASE.trim_end());
    let RecordBody::Release { reason, .. } = &release.body else {
        panic!("not a release");
    };
    let Author::Token { .. } = release.actor else {
        panic!("a release is made by a token holder");
    };
    let built = DecisionRecord::release(
        release.id,
        &escalation,
        &hash_of("escalation"),
        reason,
        release.actor.clone(),
        release.request_id.as_deref(),
        release.created_at,
    );
    assert_eq!(built.canonical(), RELEASE.trim_end());
    assert_eq!(DecisionIndex::from(&built).kind, DecisionKind::Release);
}

/// A record that is not exactly what the type writes is refused, not read
/// in part: an unknown field, a RESTRICT without its speed.
#[test]
fn a_record_the_type_would_write_otherwise_is_refused() {
    let mut value: serde_json::Value = serde_json::from_str(RELEASE.trim_end()).unwrap();
    value["extra"] = "field".into();
    let text = tornado_guard::canonical::canonical_value(&value);
    assert!(DecisionRecord::from_stored(&text).is_err());

    let mut value: serde_json::Value = serde_json::from_str(ESCALATION.trim_end()).unwrap();
    value["recommendation"] = "RESTRICT".into();
    value["speed_kmh"] = serde_json::Value::Null;
    let text = tornado_guard::canonical::canonical_value(&value);
    let e = DecisionRecord::from_stored(&text).unwrap_err();
    assert!(e.to_string().contains("RESTRICT without speed_kmh"), "{e}");
}
