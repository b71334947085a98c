//! The audit chain (`operations.md` §6): the decisions, and the track
//! receipts and master-data versions the service answers from
//! ([`entry`]).
//!
//! A decision is one [`DecisionRecord`] (inputs, data versions,
//! configuration, model and software version, results, actor, request id).
//! Every entry is stored as RFC 8785 canonical JSON with a sequence number
//! and two hashes ([`link`]):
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
pub mod entry;
pub mod link;
pub mod merkle;
pub mod product_entry;
pub mod radar_source;
pub mod record;

pub use entry::{ChainEntry, EntryIndex, EntryKind, StoredEntry};
pub use link::{
    DecisionIndex, GENESIS_HASH, StoredDecision, link_hash, link_hash_canonical, record_time,
};
pub use record::{DecisionKind, DecisionRecord, RecordError, VerdictName};

use serde::Serialize;

/// The first broken link found by [`verify_links`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BrokenLink {
    pub seq: i64,
    pub reason: String,
}

/// Check consecutive stored chain entries, continuing from `last`, the
/// `(seq, hash)` of the last verified link (`(0, GENESIS_HASH)` at the
/// start), which advances over every intact link. Stops at the first broken
/// one.
pub fn verify_links(last: &mut (i64, String), links: &[StoredEntry]) -> Result<(), BrokenLink> {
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
        let entry = ChainEntry::from_stored(&d.record).map_err(|e| broken(e.to_string()))?;
        if EntryIndex::from(&entry) != d.index {
            return Err(broken("indexed columns differ from the record".into()));
        }
        *last = (d.seq, d.hash.clone());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::canonical::{canonical_json, sha256_hex};
    use crate::ops::evaluate::Recommendation;
    use record::Verdict;
    use serde_json::{Value, json};
    use uuid::Uuid;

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

    fn chain(n: usize) -> Vec<StoredEntry> {
        let mut prev = GENESIS_HASH.to_string();
        (1..=n as i64)
            .map(|seq| {
                let r = record(&format!("S{seq}"), Recommendation::Stop);
                let hash = link_hash(seq, &prev, &r);
                let d = StoredEntry {
                    seq,
                    index: DecisionIndex::from(&r).into(),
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
        c[1].index.recommendation = Some(VerdictName::Continue);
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
