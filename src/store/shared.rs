//! What both dialects compute the same way: the chain links of appended
//! entries, the check of receipts and master data against their entries,
//! the entries that bring older ones under the chain, the `If-Match`
//! precondition, and the names they store.

use crate::access::Role;
use crate::audit::entry::{MasterEntry, MasterFields, ReceiptFields, TrackEntry, document_key};
use crate::audit::{ChainEntry, DecisionRecord, EntryIndex, StoredDecision, StoredEntry};
use crate::store::model::{
    CoverageCheck, MasterKind, MasterRecord, MasterVersion, MasterWrite, ReceiptKey, StoreError,
    TrackReceipt,
};

/// How long a silent store's `store_heartbeat` row is kept: the write probe
/// removes older rows, so the table holds about one row per store that ran
/// in the last day.
pub(super) const HEARTBEAT_KEPT: time::Duration = time::Duration::days(1);
use crate::ids::{RadarId, SectionId, VortexId};
use time::OffsetDateTime;

/// Sort versions by kind, then id (bytewise), then version: the order
/// [`Store::current_master_versions`] promises, whatever the database's
/// collation.
pub(super) fn sorted(mut versions: Vec<MasterVersion>) -> Vec<MasterVersion> {
    versions.sort();
    versions
}

/// Check a write's precondition against the current version (`If-Match`
/// semantics: updating an existing document needs its current hash).
pub(super) fn check_precondition(
    current: Option<&MasterRecord>,
    write: &MasterWrite<'_>,
) -> Result<(), StoreError> {
    match (current, write.expected_hash) {
        (None, None) => Ok(()),
        (None, Some(_)) => Err(StoreError::PreconditionFailed(format!(
            "{} `{}` does not exist",
            write.kind.as_str(),
            write.id
        ))),
        (Some(c), None) => Err(StoreError::PreconditionRequired(format!(
            "{} `{}` exists (version {}): send If-Match with its ETag",
            write.kind.as_str(),
            write.id,
            c.version
        ))),
        (Some(c), Some(e)) if c.content_hash == e => Ok(()),
        (Some(c), Some(_)) => Err(StoreError::PreconditionFailed(format!(
            "{} `{}` has changed: the current version is {}",
            write.kind.as_str(),
            write.id,
            c.version
        ))),
    }
}

/// A chain entry ready to append: its index, its canonical form and, for a
/// recommendation or escalation, its status display (JSON).
pub(super) struct PreparedEntry {
    index: EntryIndex,
    canonical: String,
    display: Option<String>,
}

/// Index and canonical JSON of each record, in parallel (rayon): the
/// records of one track are hundreds of kilobytes of JSON.
pub(super) fn prepare_decisions(records: &[DecisionRecord]) -> Vec<PreparedEntry> {
    use rayon::prelude::*;
    records
        .par_iter()
        .map(|record| PreparedEntry {
            index: crate::audit::DecisionIndex::from(record).into(),
            canonical: record.canonical(),
            display: record.status_display().map(|d| d.to_json()),
        })
        .collect()
}

/// Index and canonical JSON of one entry.
pub(super) fn prepare_entry(entry: &ChainEntry) -> PreparedEntry {
    PreparedEntry {
        index: EntryIndex::from(entry),
        canonical: entry.canonical(),
        display: match entry {
            ChainEntry::Decision(record) => record.status_display().map(|d| d.to_json()),
            _ => None,
        },
    }
}

/// The status displays of `prepared`, in order, taken out before linking.
pub(super) fn take_displays(prepared: &mut [PreparedEntry]) -> Vec<Option<String>> {
    prepared.iter_mut().map(|p| p.display.take()).collect()
}

/// A `status_display` row: a decision's seq, its chain hash and its
/// display (JSON).
pub(super) struct StatusDisplayRow {
    pub(super) seq: i64,
    pub(super) hash: String,
    pub(super) display: String,
}

impl StatusDisplayRow {
    /// The rows of stored `(seq, hash, record)` triples; a record that does
    /// not read as a decision record gets none (a status of its section is
    /// then computed the reference way, which reports it).
    pub(super) fn from_records(page: Vec<(i64, String, String)>) -> Vec<StatusDisplayRow> {
        use rayon::prelude::*;
        page.into_par_iter()
            .filter_map(|(seq, hash, record)| {
                let display = DecisionRecord::from_stored(&record)
                    .ok()?
                    .status_display()?;
                Some(StatusDisplayRow {
                    seq,
                    hash,
                    display: display.to_json(),
                })
            })
            .collect()
    }
}

/// The display rows of entries just linked (`displays` in their order).
pub(super) fn display_rows(
    stored: &[StoredEntry],
    displays: Vec<Option<String>>,
) -> Vec<StatusDisplayRow> {
    stored
        .iter()
        .zip(displays)
        .filter_map(|(e, display)| {
            Some(StatusDisplayRow {
                seq: e.seq,
                hash: e.hash.clone(),
                display: display?,
            })
        })
        .collect()
}

/// The statement of `Store::status_rows`, given the dialect's condition
/// on `d.section_id` (one bound list of sections) and its placeholder of
/// the time `from`. The recommendations and escalations of the sections
/// whose window has not ended by `from` (no window_end, or window_end >
/// `from`), by `decisions_by_section`; for each, the first newer and the
/// newest track entry of its vortex, by the partial index
/// `decisions_one_track_entry`; its first release and an escalation's
/// amended decision's first release, by `decisions_by_amends`; its display
/// row, only when it carries the entry's hash. One text per dialect, so the
/// statement is prepared once per connection.
pub(super) fn status_rows_sql(in_sections: &str, from: &str) -> String {
    format!(
        "WITH c AS (SELECT d.seq, d.id, d.kind, d.section_id, d.line_id, d.radar_id, d.vortex_id, \
         d.observed_at, d.recommendation, d.speed_kmh, d.window_start, d.window_end, d.amends, \
         d.created_at, d.document, d.hash, \
         (SELECT MIN(t.observed_at) FROM decisions t WHERE t.kind = 'track' AND t.radar_id = d.radar_id \
          AND t.vortex_id = d.vortex_id AND t.observed_at > d.observed_at) AS superseded_from, \
         (SELECT MAX(t.observed_at) FROM decisions t WHERE t.kind = 'track' AND t.radar_id = d.radar_id \
          AND t.vortex_id = d.vortex_id) AS newest_scan, \
         (SELECT MIN(r.seq) FROM decisions r WHERE r.kind = 'release' AND r.amends = d.id) AS release_seq, \
         (SELECT MIN(r.seq) FROM decisions r WHERE r.kind = 'release' AND d.kind = 'escalation' \
          AND r.amends = d.amends) AS amended_release_seq \
         FROM decisions d WHERE d.kind IN ('recommendation', 'escalation') AND {in_sections} \
         AND (d.window_end IS NULL OR d.window_end > {from})) \
         SELECT c.*, r.id AS release_id, r.created_at AS release_at, a.id AS amended_release_id, \
         a.created_at AS amended_release_at, s.display FROM c \
         LEFT JOIN decisions r ON r.seq = c.release_seq \
         LEFT JOIN decisions a ON a.seq = c.amended_release_seq \
         LEFT JOIN status_display s ON s.seq = c.seq AND s.hash = c.hash ORDER BY c.seq"
    )
}

/// The claim of an interrupted dynamic check, one text for both backends
/// (`$N` placeholders): `$1` state, `$2` update time, `$3` report, `$4`
/// id; only while it is still live and unchanged since it was read (`$5`
/// its update time, `$6` its lease), so of instances racing one claims it
/// and a runner still storing progress or renewing its lease wins.
pub(super) const CLAIM_DYNAMIC_CHECK: &str = "UPDATE dynamic_checks SET state = $1, updated_at = $2, \
     report = $3 WHERE id = $4 AND state IN ('queued', 'running') AND updated_at = $5 \
     AND lease_until IS NOT DISTINCT FROM $6";

/// Rows per INSERT statement when appending entries (18 parameters a
/// row, well inside both databases' limits on bound parameters).
pub(super) const APPEND_BATCH: usize = 100;

/// Link `prepared` onto the chain after its last link `last` (seq, hash;
/// None for an empty chain): each entry gets the next seq and the hash
/// of its link over the previous one.
pub(super) fn link_entries(
    prepared: Vec<PreparedEntry>,
    last: Option<(i64, String)>,
) -> Vec<StoredEntry> {
    let (mut seq, mut prev) = last.unwrap_or((0, crate::audit::GENESIS_HASH.to_string()));
    prepared
        .into_iter()
        .map(|d| {
            seq += 1;
            let hash = crate::audit::link_hash_canonical(seq, &prev, &d.canonical);
            StoredEntry {
                seq,
                index: d.index,
                record: d.canonical,
                prev_hash: std::mem::replace(&mut prev, hash.clone()),
                hash,
            }
        })
        .collect()
}

/// The first `n` linked entries as the decisions they are.
pub(super) fn decisions_of(
    linked: Vec<StoredEntry>,
    n: usize,
) -> Result<Vec<StoredDecision>, StoreError> {
    linked.into_iter().take(n).map(decision_of).collect()
}

/// A stored entry that must be a decision (a query that selects decision
/// kinds only).
pub(super) fn decision_of(entry: StoredEntry) -> Result<StoredDecision, StoreError> {
    let seq = entry.seq;
    entry
        .into_decision()
        .ok_or_else(|| StoreError::Internal(format!("chain entry {seq} is not a decision")))
}

/// The SQL list of the decision kinds, for `kind IN (...)`.
pub(super) const DECISION_KINDS: &str = "('recommendation', 'escalation', 'release')";

/// The entry of a master-data version just written.
pub(super) fn master_entry(write: &MasterWrite<'_>, version: i64) -> ChainEntry {
    ChainEntry::MasterData(MasterEntry {
        id: uuid::Uuid::new_v4(),
        created_at: write.created_at,
        document_kind: write.kind.as_str().to_string(),
        document_id: write.id.to_string(),
        version,
        content_hash: write.content_hash.to_string(),
        created_by: write.created_by,
        backfilled: false,
    })
}

/// A receipt as read, after checking it against its chain entry; an
/// integrity error (logged by whoever answers) when it has none or differs.
pub(super) fn verified_receipt(
    receipt: TrackReceipt,
    entry: Option<StoredEntry>,
) -> Result<TrackReceipt, StoreError> {
    let identity = || {
        format!(
            "track receipt ({}, {}, {})",
            receipt.radar_id,
            receipt.vortex_id,
            crate::audit::record_time(receipt.observed_at)
        )
    };
    let entry =
        entry.ok_or_else(|| StoreError::Integrity(format!("{} has no chain entry", identity())))?;
    let ChainEntry::Track(t) = entry
        .read()
        .map_err(|e| StoreError::Integrity(format!("{}: {e}", identity())))?
    else {
        return Err(StoreError::Integrity(format!(
            "{}: its entry is not a track",
            identity()
        )));
    };
    t.check(&ReceiptFields {
        radar_id: &receipt.radar_id,
        vortex_id: &receipt.vortex_id,
        observed_at: receipt.observed_at,
        received_at: receipt.received_at,
        body_hash: &receipt.body_hash,
        body: &receipt.body,
        response: &receipt.response,
    })
    .map_err(|e| StoreError::Integrity(format!("{}: {e}", identity())))?;
    Ok(receipt)
}

/// A master-data version as read, after checking it against its chain
/// entry (see [`verified_receipt`]).
pub(super) fn verified_master(
    kind: MasterKind,
    record: MasterRecord,
    entry: Option<&StoredEntry>,
) -> Result<MasterRecord, StoreError> {
    let key = document_key(kind.as_str(), &record.id, record.version);
    let fault = |what: String| StoreError::Integrity(format!("master data {key}: {what}"));
    let entry = entry.ok_or_else(|| fault("no chain entry".into()))?;
    let ChainEntry::MasterData(m) = entry.read().map_err(|e| fault(e.to_string()))? else {
        return Err(fault("its entry is not a master-data entry".into()));
    };
    m.check(&MasterFields {
        document_kind: kind.as_str(),
        document_id: &record.id,
        version: record.version,
        content_hash: &record.content_hash,
        body: &record.body,
        created_at: record.created_at,
        created_by: record.created_by,
    })
    .map_err(fault)?;
    Ok(record)
}

/// Pair each master-data version with its entry (by document key) and
/// verify it.
pub(super) fn verified_masters(
    kind: MasterKind,
    records: Vec<MasterRecord>,
    entries: Vec<StoredEntry>,
) -> Result<Vec<MasterRecord>, StoreError> {
    let by_key = by_document(entries);
    records
        .into_iter()
        .map(|r| {
            let key = document_key(kind.as_str(), &r.id, r.version);
            verified_master(kind, r, by_key.get(&key))
        })
        .collect()
}

/// Master-data entries by their `document` key.
fn by_document(entries: Vec<StoredEntry>) -> std::collections::HashMap<String, StoredEntry> {
    entries
        .into_iter()
        .filter_map(|e| e.index.document.clone().map(|k| (k, e)))
        .collect()
}

/// An entry for a receipt stored before receipts were chain entries: it
/// attests the receipt as found now. The decisions it lists are those its
/// stored answer names.
pub(super) fn backfilled_track_entry(receipt: &TrackReceipt) -> ChainEntry {
    let decisions = serde_json::from_str::<serde_json::Value>(&receipt.response)
        .ok()
        .and_then(|v| {
            v.get("sections")?.as_array().map(|sections| {
                sections
                    .iter()
                    .filter_map(|s| s.get("decision_id")?.as_str()?.parse().ok())
                    .collect()
            })
        })
        .unwrap_or_default();
    ChainEntry::Track(TrackEntry {
        id: uuid::Uuid::new_v4(),
        created_at: receipt.received_at,
        radar_id: receipt.radar_id.clone(),
        vortex_id: receipt.vortex_id.clone(),
        observed_at: receipt.observed_at,
        track_hash: receipt.body_hash.clone(),
        response_hash: crate::canonical::sha256_hex(&receipt.response),
        decisions,
        actor: None,
        request_id: None,
        backfilled: true,
    })
}

/// An entry for a master-data version stored before versions were chain
/// entries (see [`backfilled_track_entry`]).
pub(super) fn backfilled_master_entry(kind: MasterKind, record: &MasterRecord) -> ChainEntry {
    ChainEntry::MasterData(MasterEntry {
        id: uuid::Uuid::new_v4(),
        created_at: record.created_at,
        document_kind: kind.as_str().to_string(),
        document_id: record.id.clone(),
        version: record.version,
        content_hash: record.content_hash.clone(),
        created_by: record.created_by,
        backfilled: true,
    })
}

/// The unchained receipts and master-data versions as entries, oldest
/// first, so the backfill appends them in the order they were stored.
pub(super) fn backfill_entries(
    receipts: &[TrackReceipt],
    masters: &[(MasterKind, MasterRecord)],
) -> Vec<ChainEntry> {
    let mut timed: Vec<(time::OffsetDateTime, ChainEntry)> = receipts
        .iter()
        .map(|r| (r.received_at, backfilled_track_entry(r)))
        .chain(
            masters
                .iter()
                .map(|(k, m)| (m.created_at, backfilled_master_entry(*k, m))),
        )
        .collect();
    timed.sort_by_key(|(t, _)| *t);
    timed.into_iter().map(|(_, e)| e).collect()
}

/// The key of a lost-vortex decision: its subject's radar, vortex,
/// observation time and section.
pub(super) fn lost_key(
    record: &DecisionRecord,
) -> Result<(RadarId, VortexId, OffsetDateTime, SectionId), StoreError> {
    let s = &record.subject;
    match (&s.radar_id, &s.vortex_id, s.observed_at, &s.section_id) {
        (Some(r), Some(v), Some(t), Some(section)) => {
            Ok((r.clone(), v.clone(), t, section.clone()))
        }
        _ => Err(StoreError::Internal(format!(
            "lost-vortex decision {} lacks its radar, vortex, observation time or section",
            record.id
        ))),
    }
}

/// The query of [`crate::store::Store::unseen_vortices`], with the
/// backend's placeholders for "seen before" (`{seen_before}`) and "at"
/// (`{at}`): each (radar, vortex, newest scan) whose newest scan is older
/// than `seen_before` and has a decision in force at `at` (a
/// recommendation or escalation whose window ends after `at` or never, and
/// that no release ends).
///
/// It starts from the decisions in force (index `decisions_in_force`,
/// migration `20261225004000`), not from every track entry: a pass of the
/// lost-vortex watch costs what is in force, not the whole history. Each
/// candidate's newest scan is one probe of the partial unique index
/// `decisions_one_track_entry`.
pub(super) fn unseen_vortices_sql(seen_before: &str, at: &str) -> String {
    let in_force = |window: &str| {
        format!(
            "SELECT d.id, d.radar_id, d.vortex_id, d.observed_at FROM decisions d \
             WHERE d.kind IN ('recommendation', 'escalation') AND d.window_end {window}"
        )
    };
    // The two halves of "the window ends after `at` or never" are two
    // ranges of the index; an OR of them is a scan of the whole index.
    format!(
        "WITH f AS ({} UNION ALL {}) \
         SELECT DISTINCT f.radar_id, f.vortex_id, f.observed_at FROM f \
         WHERE f.observed_at < {seen_before} \
         AND NOT EXISTS (SELECT 1 FROM decisions r WHERE r.kind = 'release' AND r.amends = f.id) \
         AND f.observed_at = (SELECT MAX(t.observed_at) FROM decisions t WHERE t.kind = 'track' \
           AND t.radar_id = f.radar_id AND t.vortex_id = f.vortex_id) \
         ORDER BY f.radar_id, f.vortex_id",
        in_force("IS NULL"),
        in_force(&format!("> {at}")),
    )
}

pub(super) fn parse_verdict(stored: &str) -> Result<crate::audit::VerdictName, StoreError> {
    crate::audit::VerdictName::parse(stored)
        .ok_or_else(|| StoreError::Internal(format!("unknown stored recommendation `{stored}`")))
}

pub(super) fn parse_role(stored: &str) -> Result<Role, StoreError> {
    Role::parse(stored)
        .ok_or_else(|| StoreError::Internal(format!("unknown stored role `{stored}`")))
}

/// Check every master-data version against its entry and every entry
/// against its version (a version deleted, or an entry with no version).
pub(super) fn check_masters(
    versions: Vec<(MasterKind, MasterRecord)>,
    entries: Vec<StoredEntry>,
) -> CoverageCheck {
    let mut by_key = by_document(entries);
    let mut check = CoverageCheck::default();
    for (kind, record) in versions {
        check.checked += 1;
        let key = document_key(kind.as_str(), &record.id, record.version);
        let entry = by_key.remove(&key);
        if let Err(e) = verified_master(kind, record, entry.as_ref()) {
            check.faults.push(e.to_string());
        }
    }
    let mut orphans: Vec<String> = by_key.into_keys().collect();
    orphans.sort();
    check.faults.extend(
        orphans
            .into_iter()
            .map(|k| format!("master data {k}: its chain entry has no stored version")),
    );
    check
}

/// Each receipt of a page with the track entry of its identity (None when
/// the chain has none): the entries of the whole page are read in one
/// statement, over the page's key range, and paired here.
pub(super) fn pair_receipts(
    receipts: Vec<TrackReceipt>,
    entries: Vec<StoredEntry>,
) -> Vec<(TrackReceipt, Option<StoredEntry>)> {
    let mut by_key: std::collections::HashMap<_, StoredEntry> = entries
        .into_iter()
        .filter_map(|e| {
            let i = &e.index;
            let key = (i.radar_id.clone()?, i.vortex_id.clone()?, i.observed_at?);
            Some((key, e))
        })
        .collect();
    receipts
        .into_iter()
        .map(|r| {
            let key = (r.radar_id.clone(), r.vortex_id.clone(), r.observed_at);
            let entry = by_key.remove(&key);
            (r, entry)
        })
        .collect()
}

/// Check a page of receipts, each with its entry; `limit` tells whether
/// the page was full (so there may be more).
pub(super) fn check_receipt_page(
    page: Vec<(TrackReceipt, Option<StoredEntry>)>,
    limit: i64,
) -> CoverageCheck {
    let full = page.len() as i64 >= limit;
    let mut check = CoverageCheck::default();
    for (receipt, entry) in page {
        check.checked += 1;
        let key = ReceiptKey {
            radar_id: receipt.radar_id.clone(),
            vortex_id: receipt.vortex_id.clone(),
            observed_at: receipt.observed_at,
        };
        if let Err(e) = verified_receipt(receipt, entry) {
            check.faults.push(e.to_string());
        }
        check.last = full.then_some(key);
    }
    check
}
