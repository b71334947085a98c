//! The audit chain of decisions (`operations.md` §6).
//!
//! A decision is one JSON record (inputs, data versions, configuration, model
//! and software version, results, actor, request id). It is stored as RFC 8785
//! canonical JSON with a sequence number and two hashes:
//!
//! hash_n = SHA-256( JCS( {"prev_hash": hash_(n−1), "record": record_n, "seq": n} ) ),
//! hash_0 = 64 × "0".
//!
//! The queryable columns of a stored decision are derived from the record
//! ([`DecisionIndex::from_record`]); verification re-derives them, so a column
//! changed behind the service's back is found like a changed record.

use crate::canonical::{canonical_json, canonical_value, sha256_hex};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use time::OffsetDateTime;
use time::format_description::well_known::Rfc3339;
use uuid::Uuid;

/// The `prev_hash` of the first decision.
pub const GENESIS_HASH: &str = "0000000000000000000000000000000000000000000000000000000000000000";

/// What a decision is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DecisionKind {
    /// The quasi-static recommendation for a section from a vortex track.
    Recommendation,
    /// A more restrictive amendment from the dynamic check.
    Escalation,
    /// A dispatcher's manual release of a decision.
    Release,
}

impl DecisionKind {
    pub fn as_str(self) -> &'static str {
        match self {
            DecisionKind::Recommendation => "recommendation",
            DecisionKind::Escalation => "escalation",
            DecisionKind::Release => "release",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        [Self::Recommendation, Self::Escalation, Self::Release]
            .into_iter()
            .find(|k| k.as_str() == s)
    }
}

/// The queryable fields of a decision, all taken from its record.
#[derive(Debug, Clone, PartialEq)]
pub struct DecisionIndex {
    pub id: Uuid,
    pub kind: DecisionKind,
    pub section_id: Option<String>,
    pub line_id: Option<String>,
    pub radar_id: Option<String>,
    pub vortex_id: Option<String>,
    pub observed_at: Option<OffsetDateTime>,
    /// STOP, RESTRICT, CONTINUE, or RELEASE.
    pub recommendation: String,
    pub speed_kmh: Option<f64>,
    pub window_start: Option<OffsetDateTime>,
    pub window_end: Option<OffsetDateTime>,
    /// The decision this one amends or releases.
    pub amends: Option<Uuid>,
    pub created_at: OffsetDateTime,
}

/// Why a record cannot be indexed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("decision record field `{field}`: {problem}")]
pub struct RecordError {
    pub field: &'static str,
    pub problem: String,
}

fn field_err(field: &'static str, problem: impl Into<String>) -> RecordError {
    RecordError {
        field,
        problem: problem.into(),
    }
}

fn opt_str(record: &Value, field: &'static str) -> Result<Option<String>, RecordError> {
    match record.get(field) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::String(s)) => Ok(Some(s.clone())),
        Some(_) => Err(field_err(field, "must be a string")),
    }
}

fn opt_time(record: &Value, field: &'static str) -> Result<Option<OffsetDateTime>, RecordError> {
    opt_str(record, field)?
        .map(|s| OffsetDateTime::parse(&s, &Rfc3339).map_err(|e| field_err(field, e.to_string())))
        .transpose()
}

fn opt_uuid(record: &Value, field: &'static str) -> Result<Option<Uuid>, RecordError> {
    opt_str(record, field)?
        .map(|s| Uuid::parse_str(&s).map_err(|e| field_err(field, e.to_string())))
        .transpose()
}

impl DecisionIndex {
    /// Derive the index from a record's top-level fields.
    pub fn from_record(record: &Value) -> Result<Self, RecordError> {
        let id = opt_uuid(record, "id")?.ok_or_else(|| field_err("id", "missing"))?;
        let kind = opt_str(record, "kind")?
            .and_then(|k| DecisionKind::parse(&k))
            .ok_or_else(|| field_err("kind", "missing or unknown"))?;
        let recommendation = opt_str(record, "recommendation")?
            .ok_or_else(|| field_err("recommendation", "missing"))?;
        let speed_kmh = match record.get("speed_kmh") {
            None | Some(Value::Null) => None,
            Some(v) => Some(
                v.as_f64()
                    .ok_or_else(|| field_err("speed_kmh", "must be a number"))?,
            ),
        };
        Ok(DecisionIndex {
            id,
            kind,
            section_id: opt_str(record, "section_id")?,
            line_id: opt_str(record, "line_id")?,
            radar_id: opt_str(record, "radar_id")?,
            vortex_id: opt_str(record, "vortex_id")?,
            observed_at: opt_time(record, "observed_at")?,
            recommendation,
            speed_kmh,
            window_start: opt_time(record, "window_start")?,
            window_end: opt_time(record, "window_end")?,
            amends: opt_uuid(record, "amends")?,
            created_at: opt_time(record, "created_at")?
                .ok_or_else(|| field_err("created_at", "missing"))?,
        })
    }
}

/// The hash of link `seq` of the chain: SHA-256 of the canonical JSON of
/// `{"prev_hash", "record", "seq"}`.
pub fn link_hash(seq: i64, prev_hash: &str, record: &Value) -> String {
    link_hash_canonical(seq, prev_hash, &canonical_value(record))
}

/// [`link_hash`] of a record already in canonical form. Canonical JSON
/// nests: the envelope's form is its three members in key order, each in
/// its own canonical form, so the record is not serialised again.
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
        let record: Value = serde_json::from_str(&d.record)
            .map_err(|e| broken(format!("record is not JSON: {e}")))?;
        if canonical_value(&record) != d.record {
            return Err(broken("record is not in canonical form".into()));
        }
        if link_hash_canonical(d.seq, &d.prev_hash, &d.record) != d.hash {
            return Err(broken("hash does not match the record".into()));
        }
        match DecisionIndex::from_record(&record) {
            Ok(index) if index == d.index => {}
            Ok(_) => return Err(broken("indexed columns differ from the record".into())),
            Err(e) => return Err(broken(e.to_string())),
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
    use serde_json::json;

    fn record(id: Uuid, rec: &str) -> Value {
        json!({"id": id.to_string(), "kind": "recommendation", "section_id": "S1",
               "recommendation": rec, "speed_kmh": null, "created_at": "2026-12-13T10:00:00Z",
               "window_start": "2026-12-13T10:00:00Z", "window_end": "2026-12-13T10:45:00Z",
               "results": {"d_hbn": 0.91}})
    }

    fn chain(n: usize) -> Vec<StoredDecision> {
        let mut prev = GENESIS_HASH.to_string();
        (1..=n as i64)
            .map(|seq| {
                let r = record(Uuid::new_v4(), "STOP");
                let hash = link_hash(seq, &prev, &r);
                let d = StoredDecision {
                    seq,
                    index: DecisionIndex::from_record(&r).unwrap(),
                    record: canonical_json(&r).unwrap(),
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
        c[2].record = c[2].record.replace("STOP", "CONTINUE");
        let mut last = (0, GENESIS_HASH.to_string());
        assert_eq!(verify_links(&mut last, &c).unwrap_err().seq, 3);
        assert_eq!(
            last,
            (2, c[1].hash.clone()),
            "progress up to the last intact link"
        );

        let mut c = chain(4);
        c[1].index.recommendation = "CONTINUE".into();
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

    /// The envelope built around the canonical record is the canonical
    /// form of the envelope as a JSON value.
    #[test]
    fn link_hash_canonical_equals_the_canonical_envelope() {
        let records = [
            crate::canonical::canonical_json(
                &json!({"b": [1.5, 2e-7, "é\u{1}/"], "a": {"z": null, "y": 1e21}}),
            )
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
        let r = record(Uuid::nil(), "STOP");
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
