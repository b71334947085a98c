//! The links of the chain: the hash of each link over its predecessor,
//! the queryable columns of a stored decision, and the time format of
//! records.

use crate::audit::record::{DecisionKind, DecisionRecord, RecordError, VerdictName};
use crate::canonical::{canonical_json, sha256_hex};
use crate::ids::{LineId, RadarId, SectionId, VortexId};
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

/// Render a time as the records keep it: RFC 3339, UTC.
pub fn record_time(t: OffsetDateTime) -> String {
    t.format(&Rfc3339).expect("UTC times format")
}
