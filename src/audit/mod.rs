//! The audit chain of decisions (`operations.md` §6).
//!
//! A decision is one [`DecisionRecord`] (inputs, data versions,
//! configuration, model and software version, results, actor, request id).
//! It is stored as RFC 8785 canonical JSON with a sequence number and two
//! hashes:
//!
//! hash_n = SHA-256( JCS( {"prev_hash": hash_(n−1), "record": record_n, "seq": n} ) ),
//! hash_0 = 64 × "0".
//!
//! The queryable columns of a stored decision are derived from the record
//! (`DecisionIndex::from(&record)`); verification reads every stored record
//! as its type and re-derives them, so a column changed behind the
//! service's back is found like a changed record.
//!
//! Links only show that each entry follows the one before: a chain cut
//! short, or rewritten with every hash recomputed, still links up. The
//! [`merkle`] tree over the entries and the signed [`checkpoint`]s of its
//! root are what an auditor keeps to detect both.

pub mod checkpoint;
pub mod merkle;
pub mod record;

pub use record::{DecisionKind, DecisionRecord, RecordError, VerdictName};

use crate::canonical::{canonical_json, sha256_hex};
use crate::ids::{LineId, RadarId, SectionId, VortexId};
use serde::Serialize;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use uuid::Uuid;

/// The `prev_hash` of the first decision.
pub const GENESIS_HASH: &str = "0000000000000000000000000000000000000000000000000000000000000000";

/// The queryable fields of a decision, all taken from its record.
#[derive(Debug, Clone, PartialEq)]
pub struct DecisionIndex {
    pub id: Uuid,
    pub kind: DecisionKind,
    pub section_id: Option<SectionId>,
    pub line_id: Option<LineId>,
    pub radar_id: Option<RadarId>,
    pub vortex_id: Option<VortexId>,
    pub observed_at: Option<OffsetDateTime>,
    pub recommendation: VerdictName,
    pub speed_kmh: Option<f64>,
    pub window_start: Option<OffsetDateTime>,
    pub window_end: Option<OffsetDateTime>,
    /// The decision this one amends or releases.
    pub amends: Option<Uuid>,
    pub created_at: OffsetDateTime,
}

impl From<&DecisionRecord> for DecisionIndex {
    fn from(r: &DecisionRecord) -> Self {
        DecisionIndex {
            id: r.id,
            kind: r.kind(),
            section_id: r.subject.section_id.clone(),
            line_id: r.subject.line_id.clone(),
            radar_id: r.subject.radar_id.clone(),
            vortex_id: r.subject.vortex_id.clone(),
            observed_at: r.subject.observed_at,
            recommendation: r.verdict.name(),
            speed_kmh: r.verdict.speed_kmh(),
            window_start: r.window_start,
            window_end: r.window_end,
            amends: r.amends,
            created_at: r.created_at,
        }
    }
}

/// The hash of link `seq` of the chain over `record`.
pub fn link_hash(seq: i64, prev_hash: &str, record: &DecisionRecord) -> String {
    link_hash_canonical(seq, prev_hash, &record.canonical())
}

/// The hash of link `seq` of the chain over a record in canonical form:
/// SHA-256 of the canonical JSON of `{"prev_hash", "record", "seq"}`.
/// Canonical JSON nests: the envelope's form is its three members in key
/// order, each in its own canonical form, so the record is not serialised
/// again.
pub fn link_hash_canonical(seq: i64, prev_hash: &str, canonical_record: &str) -> String {
    let prev = canonical_json(&prev_hash).expect("strings serialise");
    let seq = canonical_json(&seq).expect("integers serialise");
    sha256_hex(format!(
        "{{\"prev_hash\":{prev},\"record\":{canonical_record},\"seq\":{seq}}}"
    ))
}

/// A stored decision as the store returns it.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredDecision {
    pub seq: i64,
    pub index: DecisionIndex,
    /// Canonical JSON of the record, as stored.
    pub record: String,
    pub prev_hash: String,
    pub hash: String,
}

impl StoredDecision {
    /// The typed record (exactly the stored text, or an error).
    pub fn read(&self) -> Result<DecisionRecord, RecordError> {
        DecisionRecord::from_stored(&self.record)
    }
}

/// The first broken link found by [`verify_links`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BrokenLink {
    pub seq: i64,
    pub reason: String,
}

/// Check consecutive stored decisions, continuing from `last`, the
/// `(seq, hash)` of the last verified link (`(0, GENESIS_HASH)` at the
/// start), which advances over every intact link. Stops at the first broken
/// one.
pub fn verify_links(last: &mut (i64, String), links: &[StoredDecision]) -> Result<(), BrokenLink> {
    for d in links {
        let broken = |reason: String| BrokenLink { seq: d.seq, reason };
        if d.seq != last.0 + 1 {
            return Err(broken(format!(
                "sequence gap: expected {}, found {}",
                last.0 + 1,
                d.seq
            )));
        }
        if d.prev_hash != last.1 {
            return Err(broken(
                "prev_hash does not match the previous link's hash".into(),
            ));
        }
        if link_hash_canonical(d.seq, &d.prev_hash, &d.record) != d.hash {
            return Err(broken("hash does not match the record".into()));
        }
        let record = d.read().map_err(|e| broken(e.to_string()))?;
        if DecisionIndex::from(&record) != d.index {
            return Err(broken("indexed columns differ from the record".into()));
        }
        *last = (d.seq, d.hash.clone());
    }
    Ok(())
}

/// Render a time as the records keep it: RFC 3339, UTC.
pub fn record_time(t: OffsetDateTime) -> String {
    t.format(&Rfc3339).expect("UTC times format")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::canonical::canonical_json;
    use crate::ops::evaluate::Recommendation;
    use record::Verdict;
    use serde_json::{Value, json};

    /// A real recommendation (`tests/golden/records/`) with a new id,
    /// section and verdict.
    fn record(section: &str, r: Recommendation) -> DecisionRecord {
        let text = include_str!("../../tests/golden/records/recommendation.json");
        let mut record = DecisionRecord::from_stored(text.trim_end()).unwrap();
        record.id = Uuid::new_v4();
        record.subject.section_id = Some(section.into());
        record.verdict = Verdict::Recommends(r);
        record
    }

    fn chain(n: usize) -> Vec<StoredDecision> {
        let mut prev = GENESIS_HASH.to_string();
        (1..=n as i64)
            .map(|seq| {
                let r = record(&format!("S{seq}"), Recommendation::Stop);
                let hash = link_hash(seq, &prev, &r);
                let d = StoredDecision {
                    seq,
                    index: DecisionIndex::from(&r),
                    record: r.canonical(),
                    prev_hash: prev.clone(),
                    hash: hash.clone(),
                };
                prev = hash;
                d
            })
            .collect()
    }

    #[test]
    fn an_intact_chain_verifies() {
        let c = chain(5);
        let mut last = (0, GENESIS_HASH.to_string());
        verify_links(&mut last, &c).unwrap();
        assert_eq!(last, (5, c[4].hash.clone()));
        // and in pages
        let mut last = (0, GENESIS_HASH.to_string());
        verify_links(&mut last, &c[..2]).unwrap();
        verify_links(&mut last, &c[2..]).unwrap();
        assert_eq!(last.0, 5);
    }

    #[test]
    fn each_kind_of_tampering_is_found_at_its_link() {
        let mut c = chain(4);
        c[2].record = c[2].record.replace(
            "\"recommendation\":\"STOP\"",
            "\"recommendation\":\"CONTINUE\"",
        );
        let mut last = (0, GENESIS_HASH.to_string());
        assert_eq!(verify_links(&mut last, &c).unwrap_err().seq, 3);
        assert_eq!(
            last,
            (2, c[1].hash.clone()),
            "progress up to the last intact link"
        );

        let mut c = chain(4);
        c[1].index.recommendation = VerdictName::Continue;
        let e = verify_links(&mut (0, GENESIS_HASH.into()), &c).unwrap_err();
        assert_eq!((e.seq, e.reason.contains("columns")), (2, true));

        let mut c = chain(4);
        c.remove(1);
        assert_eq!(
            verify_links(&mut (0, GENESIS_HASH.into()), &c)
                .unwrap_err()
                .seq,
            3
        );

        let mut c = chain(4);
        c[3].prev_hash = GENESIS_HASH.into();
        assert_eq!(
            verify_links(&mut (0, GENESIS_HASH.into()), &c)
                .unwrap_err()
                .seq,
            4
        );
    }

    /// A record whose text hashes right but is not exactly what the record
    /// type writes (a field it does not know) is a broken link: what the
    /// service would serve from it would differ from what the chain covers.
    #[test]
    fn a_record_the_type_does_not_write_is_broken() {
        let mut c = chain(2);
        let mut value: Value = serde_json::from_str(&c[1].record).unwrap();
        value["injected"] = json!("not part of a decision record");
        c[1].record = crate::canonical::canonical_value(&value);
        c[1].hash = link_hash_canonical(2, &c[1].prev_hash, &c[1].record);
        let e = verify_links(&mut (0, GENESIS_HASH.into()), &c).unwrap_err();
        assert_eq!(e.seq, 2);
        assert!(
            e.reason.contains("canonical form of a decision record"),
            "{}",
            e.reason
        );
    }

    /// The envelope built around the canonical record is the canonical
    /// form of the envelope as a JSON value.
    #[test]
    fn link_hash_canonical_equals_the_canonical_envelope() {
        let records = [
            canonical_json(&json!({"b": [1.5, 2e-7, "é\u{1}/"], "a": {"z": null, "y": 1e21}}))
                .unwrap(),
            "{}".to_string(),
        ];
        for (record, (seq, prev)) in records.iter().zip([
            (1, GENESIS_HASH.to_string()),
            (9_007_199_254_740_991, "ab\"c".repeat(3)),
        ]) {
            let value: Value = serde_json::from_str(record).unwrap();
            let envelope = json!({"prev_hash": prev, "record": value, "seq": seq});
            assert_eq!(
                link_hash_canonical(seq, &prev, record),
                sha256_hex(canonical_json(&envelope).unwrap())
            );
        }
    }

    #[test]
    fn link_hash_covers_sequence_and_predecessor() {
        let r = record("S1", Recommendation::Stop);
        assert_ne!(
            link_hash(1, GENESIS_HASH, &r),
            link_hash(2, GENESIS_HASH, &r)
        );
        assert_ne!(
            link_hash(1, GENESIS_HASH, &r),
            link_hash(1, &"1".repeat(64), &r)
        );
    }
}
