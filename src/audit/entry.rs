//! Every entry of the audit chain (`operations.md` §6): the decisions, and
//! what the service answers from storage besides them.
//!
//! The chain covers three kinds of entry:
//! - a **decision** ([`DecisionRecord`]: recommendation, escalation, release);
//! - a **track**: one vortex track received, with the hashes of its exact
//!   body and of the answer the service returned (the receipt a retry is
//!   answered from), and the decisions it produced. A track with no affected
//!   section is an entry too: it still supersedes the vortex's earlier scans;
//! - a **master-data version**: a line or rolling-stock document as stored,
//!   by content hash;
//! - a **radar product**: one NEXRAD Level-III product received, by SHA-256,
//!   with the tracks it yielded (none: the scan found nothing)
//!   ([`RadarProductEntry`]).
//!
//! The store keeps the receipt and the master-data body in their own tables
//! and checks them against their entry whenever it reads them
//! ([`TrackEntry::check`], [`MasterEntry::check`]); what does not match is
//! never served. An entry is hashed into the chain like a decision:
//! hash_n = SHA-256(JCS({"prev_hash", "record": entry_n, "seq"})).

use crate::audit::product_entry::RadarProductEntry;
use crate::audit::record::{Author, DecisionKind, DecisionRecord, RecordError, VerdictName};
use crate::canonical::sha256_hex;
use crate::ids::{LineId, RadarId, SectionId, VortexId};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use time::OffsetDateTime;
use uuid::Uuid;

/// One entry of the chain.
#[derive(Debug, Clone, PartialEq)]
pub enum ChainEntry {
    Decision(Box<DecisionRecord>),
    Track(TrackEntry),
    MasterData(MasterEntry),
    RadarProduct(RadarProductEntry),
}

/// The kind of a chain entry, as the `kind` column stores it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EntryKind {
    Decision(DecisionKind),
    Track,
    MasterData,
    RadarProduct,
}

impl EntryKind {
    /// The stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            EntryKind::Decision(k) => k.as_str(),
            EntryKind::Track => "track",
            EntryKind::MasterData => "master_data",
            EntryKind::RadarProduct => "radar_product",
        }
    }

    /// The kind a stored name denotes.
    pub fn parse(stored: &str) -> Option<EntryKind> {
        match stored {
            "track" => Some(EntryKind::Track),
            "master_data" => Some(EntryKind::MasterData),
            "radar_product" => Some(EntryKind::RadarProduct),
            other => DecisionKind::parse(other).map(EntryKind::Decision),
        }
    }
}

/// A vortex track received and the answer returned for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename = "track")]
pub struct TrackEntry {
    pub id: Uuid,
    /// When the service received the track (the receipt's `received_at`).
    #[serde(with = "time::serde::rfc3339")]
    pub created_at: OffsetDateTime,
    pub radar_id: RadarId,
    pub vortex_id: VortexId,
    #[serde(with = "time::serde::rfc3339")]
    pub observed_at: OffsetDateTime,
    /// SHA-256 of the track's canonical JSON (the receipt's body).
    pub track_hash: String,
    /// SHA-256 of the stored answer (the receipt's response text).
    pub response_hash: String,
    /// The decisions the track produced, in chain order.
    pub decisions: Vec<Uuid>,
    /// Who submitted it; None for a receipt stored before receipts were
    /// entries, brought under the chain at upgrade.
    pub actor: Option<Author>,
    pub request_id: Option<String>,
    /// The entry was appended at upgrade for a receipt stored earlier: it
    /// attests the receipt as it was then, not as it was first written.
    pub backfilled: bool,
}

/// A stored master-data version.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename = "master_data")]
pub struct MasterEntry {
    pub id: Uuid,
    /// The version's `created_at`.
    #[serde(with = "time::serde::rfc3339")]
    pub created_at: OffsetDateTime,
    /// `line` or `rolling_stock`.
    pub document_kind: String,
    pub document_id: String,
    pub version: i64,
    /// SHA-256 of the body (its RFC 8785 canonical JSON).
    pub content_hash: String,
    /// The token that wrote it.
    pub created_by: Uuid,
    /// See [`TrackEntry::backfilled`].
    pub backfilled: bool,
}

/// The fields of a stored receipt its entry vouches for.
pub struct ReceiptFields<'a> {
    pub radar_id: &'a str,
    pub vortex_id: &'a str,
    pub observed_at: OffsetDateTime,
    pub received_at: OffsetDateTime,
    pub body_hash: &'a str,
    pub body: &'a str,
    pub response: &'a str,
}

/// The fields of a stored master-data version its entry vouches for.
pub struct MasterFields<'a> {
    pub document_kind: &'a str,
    pub document_id: &'a str,
    pub version: i64,
    pub content_hash: &'a str,
    pub body: &'a str,
    pub created_at: OffsetDateTime,
    pub created_by: Uuid,
}

impl TrackEntry {
    /// Check a stored receipt against this entry: the same identity and
    /// times, a body that hashes to the entry's track hash and a response
    /// that hashes to its response hash. The first difference, named.
    pub fn check(&self, r: &ReceiptFields<'_>) -> Result<(), String> {
        let same = [
            ("radar_id", self.radar_id.as_str() == r.radar_id),
            ("vortex_id", self.vortex_id.as_str() == r.vortex_id),
            ("observed_at", self.observed_at == r.observed_at),
            ("received_at", self.created_at == r.received_at),
            ("body_hash", self.track_hash == r.body_hash),
            ("body", sha256_hex(r.body) == self.track_hash),
            ("response", sha256_hex(r.response) == self.response_hash),
        ];
        first_difference(&same)
    }
}

impl MasterEntry {
    /// Check a stored master-data version against this entry: the same
    /// document, version, hash, time and author, and a body that hashes to
    /// the content hash.
    pub fn check(&self, m: &MasterFields<'_>) -> Result<(), String> {
        let same = [
            ("kind", self.document_kind == m.document_kind),
            ("id", self.document_id == m.document_id),
            ("version", self.version == m.version),
            ("content_hash", self.content_hash == m.content_hash),
            ("body", sha256_hex(m.body) == self.content_hash),
            ("created_at", self.created_at == m.created_at),
            ("created_by", self.created_by == m.created_by),
        ];
        first_difference(&same)
    }

    /// The `document` column of this entry: what identifies the version.
    pub fn document_key(&self) -> String {
        document_key(&self.document_kind, &self.document_id, self.version)
    }
}

/// The `document` column of a master-data entry: `kind/id/version` (ids
/// cannot contain `/`, `ops::line::valid_id`).
pub fn document_key(kind: &str, id: &str, version: i64) -> String {
    format!("{kind}/{id}/{version}")
}

fn first_difference(same: &[(&str, bool)]) -> Result<(), String> {
    match same.iter().find(|(_, ok)| !ok) {
        None => Ok(()),
        Some((field, _)) => Err(format!("{field} differs from its audit-chain entry")),
    }
}

/// The queryable columns of any chain entry, all taken from the entry.
#[derive(Debug, Clone, PartialEq)]
pub struct EntryIndex {
    pub id: Uuid,
    pub kind: EntryKind,
    pub section_id: Option<SectionId>,
    pub line_id: Option<LineId>,
    pub radar_id: Option<RadarId>,
    pub vortex_id: Option<VortexId>,
    pub observed_at: Option<OffsetDateTime>,
    /// A decision's verdict; None for the other kinds.
    pub recommendation: Option<VerdictName>,
    pub speed_kmh: Option<f64>,
    pub window_start: Option<OffsetDateTime>,
    pub window_end: Option<OffsetDateTime>,
    pub amends: Option<Uuid>,
    pub created_at: OffsetDateTime,
    /// A master-data entry's [`document_key`].
    pub document: Option<String>,
}

impl From<&ChainEntry> for EntryIndex {
    fn from(entry: &ChainEntry) -> Self {
        match entry {
            ChainEntry::Decision(r) => crate::audit::link::DecisionIndex::from(r.as_ref()).into(),
            ChainEntry::Track(t) => EntryIndex {
                radar_id: Some(t.radar_id.clone()),
                vortex_id: Some(t.vortex_id.clone()),
                observed_at: Some(t.observed_at),
                ..EntryIndex::bare(t.id, EntryKind::Track, t.created_at)
            },
            ChainEntry::MasterData(m) => EntryIndex {
                document: Some(m.document_key()),
                ..EntryIndex::bare(m.id, EntryKind::MasterData, m.created_at)
            },
            ChainEntry::RadarProduct(p) => EntryIndex {
                radar_id: Some(p.radar_id.clone()),
                observed_at: Some(p.volume_scan_time),
                document: Some(p.document_key()),
                ..EntryIndex::bare(p.id, EntryKind::RadarProduct, p.created_at)
            },
        }
    }
}

impl From<crate::audit::link::DecisionIndex> for EntryIndex {
    fn from(d: crate::audit::link::DecisionIndex) -> Self {
        EntryIndex {
            id: d.id,
            kind: EntryKind::Decision(d.kind),
            section_id: d.section_id,
            line_id: d.line_id,
            radar_id: d.radar_id,
            vortex_id: d.vortex_id,
            observed_at: d.observed_at,
            recommendation: Some(d.recommendation),
            speed_kmh: d.speed_kmh,
            window_start: d.window_start,
            window_end: d.window_end,
            amends: d.amends,
            created_at: d.created_at,
            document: None,
        }
    }
}

impl EntryIndex {
    /// The index of an entry that is not a decision: its id, kind and time.
    fn bare(id: Uuid, kind: EntryKind, created_at: OffsetDateTime) -> Self {
        EntryIndex {
            id,
            kind,
            section_id: None,
            line_id: None,
            radar_id: None,
            vortex_id: None,
            observed_at: None,
            recommendation: None,
            speed_kmh: None,
            window_start: None,
            window_end: None,
            amends: None,
            created_at,
            document: None,
        }
    }

    /// A decision's index; None for an entry of another kind.
    pub fn decision(&self) -> Option<crate::audit::link::DecisionIndex> {
        let (EntryKind::Decision(kind), Some(recommendation)) = (self.kind, self.recommendation)
        else {
            return None;
        };
        Some(crate::audit::link::DecisionIndex {
            id: self.id,
            kind,
            section_id: self.section_id.clone(),
            line_id: self.line_id.clone(),
            radar_id: self.radar_id.clone(),
            vortex_id: self.vortex_id.clone(),
            observed_at: self.observed_at,
            recommendation,
            speed_kmh: self.speed_kmh,
            window_start: self.window_start,
            window_end: self.window_end,
            amends: self.amends,
            created_at: self.created_at,
        })
    }
}

impl ChainEntry {
    /// The entry as a JSON value.
    pub fn to_json(&self) -> Value {
        match self {
            ChainEntry::Decision(r) => r.to_json(),
            ChainEntry::Track(t) => serde_json::to_value(t).expect("track entries serialise"),
            ChainEntry::MasterData(m) => {
                serde_json::to_value(m).expect("master-data entries serialise")
            }
            ChainEntry::RadarProduct(p) => {
                serde_json::to_value(p).expect("radar-product entries serialise")
            }
        }
    }

    /// The RFC 8785 canonical JSON the chain hashes.
    pub fn canonical(&self) -> String {
        crate::canonical::canonical_value(&self.to_json())
    }

    /// Read a stored entry; like [`DecisionRecord::from_stored`], it must be
    /// exactly what its type writes.
    pub fn from_stored(canonical: &str) -> Result<Self, RecordError> {
        let kind = serde_json::from_str::<Value>(canonical)
            .map_err(|e| RecordError(e.to_string()))?
            .get("kind")
            .and_then(Value::as_str)
            .map(str::to_string);
        let entry = match kind.as_deref() {
            Some("track") => ChainEntry::Track(
                serde_json::from_str(canonical).map_err(|e| RecordError(e.to_string()))?,
            ),
            Some("master_data") => ChainEntry::MasterData(
                serde_json::from_str(canonical).map_err(|e| RecordError(e.to_string()))?,
            ),
            Some("radar_product") => ChainEntry::RadarProduct(
                serde_json::from_str(canonical).map_err(|e| RecordError(e.to_string()))?,
            ),
            _ => {
                return DecisionRecord::from_stored(canonical)
                    .map(|r| ChainEntry::Decision(Box::new(r)));
            }
        };
        if entry.canonical() != canonical {
            return Err(RecordError(
                "the stored text is not the canonical form of a chain entry".into(),
            ));
        }
        Ok(entry)
    }
}

/// A chain entry as the store returns it.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredEntry {
    pub seq: i64,
    pub index: EntryIndex,
    /// Canonical JSON of the entry, as stored.
    pub record: String,
    pub prev_hash: String,
    pub hash: String,
}

impl StoredEntry {
    /// The typed entry, after checking that its hash is the hash of its
    /// link (a row changed without recomputing it is refused here; one
    /// recomputed breaks the next link, which verification finds).
    pub fn read(&self) -> Result<ChainEntry, RecordError> {
        if crate::audit::link::link_hash_canonical(self.seq, &self.prev_hash, &self.record)
            != self.hash
        {
            return Err(RecordError(format!(
                "chain entry {}: hash does not match the entry",
                self.seq
            )));
        }
        ChainEntry::from_stored(&self.record)
    }

    /// The stored decision this entry is; None for another kind.
    pub fn into_decision(self) -> Option<crate::audit::link::StoredDecision> {
        Some(crate::audit::link::StoredDecision {
            index: self.index.decision()?,
            seq: self.seq,
            record: self.record,
            prev_hash: self.prev_hash,
            hash: self.hash,
        })
    }
}

impl From<crate::audit::link::StoredDecision> for StoredEntry {
    fn from(d: crate::audit::link::StoredDecision) -> Self {
        StoredEntry {
            seq: d.seq,
            index: d.index.into(),
            record: d.record,
            prev_hash: d.prev_hash,
            hash: d.hash,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use time::macros::datetime;

    fn receipt_parts() -> (String, String) {
        ("{\"radar_id\":\"R1\"}".into(), "{\"sections\":[]}".into())
    }

    fn track_entry() -> TrackEntry {
        let (body, response) = receipt_parts();
        TrackEntry {
            id: Uuid::nil(),
            created_at: datetime!(2026-12-13 10:00:01 UTC),
            radar_id: "R1".into(),
            vortex_id: "V1".into(),
            observed_at: datetime!(2026-12-13 10:00 UTC),
            track_hash: sha256_hex(&body),
            response_hash: sha256_hex(&response),
            decisions: vec![Uuid::from_u128(7)],
            actor: None,
            request_id: None,
            backfilled: false,
        }
    }

    fn master_entry() -> MasterEntry {
        MasterEntry {
            id: Uuid::nil(),
            created_at: datetime!(2026-12-13 09:00 UTC),
            document_kind: "line".into(),
            document_id: "coastal".into(),
            version: 2,
            content_hash: sha256_hex("{}"),
            created_by: Uuid::from_u128(1),
            backfilled: true,
        }
    }

    /// Each field a receipt's entry vouches for, changed alone, is named.
    #[test]
    fn a_receipt_differing_in_any_field_is_named() {
        let entry = track_entry();
        let (body, response) = receipt_parts();
        let good = || ReceiptFields {
            radar_id: "R1",
            vortex_id: "V1",
            observed_at: datetime!(2026-12-13 10:00 UTC),
            received_at: datetime!(2026-12-13 10:00:01 UTC),
            body_hash: &entry.track_hash,
            body: &body,
            response: &response,
        };
        entry.check(&good()).unwrap();
        let other_hash = sha256_hex("other");
        let cases: [(&str, ReceiptFields<'_>); 7] = [
            (
                "radar_id",
                ReceiptFields {
                    radar_id: "R2",
                    ..good()
                },
            ),
            (
                "vortex_id",
                ReceiptFields {
                    vortex_id: "V2",
                    ..good()
                },
            ),
            (
                "observed_at",
                ReceiptFields {
                    observed_at: datetime!(2026-12-13 10:00:01 UTC),
                    ..good()
                },
            ),
            (
                "received_at",
                ReceiptFields {
                    received_at: datetime!(2026-12-13 10:00:02 UTC),
                    ..good()
                },
            ),
            (
                "body_hash",
                ReceiptFields {
                    body_hash: &other_hash,
                    ..good()
                },
            ),
            (
                "body",
                ReceiptFields {
                    body: "{}",
                    ..good()
                },
            ),
            (
                "response",
                ReceiptFields {
                    response: "{\"sections\":[1]}",
                    ..good()
                },
            ),
        ];
        for (field, fields) in cases {
            assert_eq!(
                entry.check(&fields).unwrap_err(),
                format!("{field} differs from its audit-chain entry")
            );
        }
    }

    /// Each field a master-data entry vouches for, changed alone, is named.
    #[test]
    fn a_master_version_differing_in_any_field_is_named() {
        let entry = master_entry();
        let good = || MasterFields {
            document_kind: "line",
            document_id: "coastal",
            version: 2,
            content_hash: &entry.content_hash,
            body: "{}",
            created_at: datetime!(2026-12-13 09:00 UTC),
            created_by: Uuid::from_u128(1),
        };
        entry.check(&good()).unwrap();
        let other_hash = sha256_hex("[]");
        let cases: [(&str, MasterFields<'_>); 7] = [
            (
                "kind",
                MasterFields {
                    document_kind: "rolling_stock",
                    ..good()
                },
            ),
            (
                "id",
                MasterFields {
                    document_id: "inland",
                    ..good()
                },
            ),
            (
                "version",
                MasterFields {
                    version: 3,
                    ..good()
                },
            ),
            (
                "content_hash",
                MasterFields {
                    content_hash: &other_hash,
                    ..good()
                },
            ),
            (
                "body",
                MasterFields {
                    body: "[]",
                    ..good()
                },
            ),
            (
                "created_at",
                MasterFields {
                    created_at: datetime!(2026-12-13 09:00:01 UTC),
                    ..good()
                },
            ),
            (
                "created_by",
                MasterFields {
                    created_by: Uuid::from_u128(2),
                    ..good()
                },
            ),
        ];
        for (field, fields) in cases {
            assert_eq!(
                entry.check(&fields).unwrap_err(),
                format!("{field} differs from its audit-chain entry")
            );
        }
    }

    /// Entries read back as what was written, are indexed by what they
    /// cover, and text the types would not write is refused.
    #[test]
    fn entries_round_trip_and_refuse_foreign_text() {
        for entry in [
            ChainEntry::Track(track_entry()),
            ChainEntry::MasterData(master_entry()),
        ] {
            let text = entry.canonical();
            assert_eq!(ChainEntry::from_stored(&text).unwrap(), entry);
            let mut value: Value = serde_json::from_str(&text).unwrap();
            value["injected"] = Value::Bool(true);
            let foreign = crate::canonical::canonical_value(&value);
            assert!(ChainEntry::from_stored(&foreign).is_err());
        }
        let text = ChainEntry::Track(track_entry()).canonical();
        assert!(text.contains("\"kind\":\"track\""), "{text}");
        let index = EntryIndex::from(&ChainEntry::Track(track_entry()));
        assert_eq!(
            (index.kind, index.radar_id.as_deref(), index.recommendation),
            (EntryKind::Track, Some("R1"), None)
        );
        let index = EntryIndex::from(&ChainEntry::MasterData(master_entry()));
        assert_eq!(index.document.as_deref(), Some("line/coastal/2"));
        assert!(index.decision().is_none());
    }

    #[test]
    fn entry_kinds_parse_as_stored() {
        for kind in [
            EntryKind::Track,
            EntryKind::MasterData,
            EntryKind::RadarProduct,
            EntryKind::Decision(DecisionKind::Recommendation),
            EntryKind::Decision(DecisionKind::Escalation),
            EntryKind::Decision(DecisionKind::Release),
        ] {
            assert_eq!(EntryKind::parse(kind.as_str()), Some(kind));
        }
        assert_eq!(EntryKind::parse("receipt"), None);
    }
}
