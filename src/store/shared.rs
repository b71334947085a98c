//! What both dialects compute the same way: the chain links of appended
//! decisions, the `If-Match` precondition, and the names they store.

use crate::access::Role;
use crate::audit::DecisionRecord;
use crate::ids::{RadarId, SectionId, VortexId};
use crate::store::model::{MasterRecord, MasterVersion, MasterWrite, StoreError};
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

/// A decision ready to append: its index and the canonical form of its record.
pub(super) struct PreparedDecision {
    index: crate::audit::DecisionIndex,
    canonical: String,
}

/// Index and canonical JSON of each record, in parallel (rayon): the
/// records of one track are hundreds of kilobytes of JSON.
pub(super) fn prepare_decisions(records: &[DecisionRecord]) -> Vec<PreparedDecision> {
    use rayon::prelude::*;
    records
        .par_iter()
        .map(|record| PreparedDecision {
            index: crate::audit::DecisionIndex::from(record),
            canonical: record.canonical(),
        })
        .collect()
}

/// Rows per INSERT statement when appending decisions (17 parameters a
/// row, well inside both databases' limits on bound parameters).
pub(super) const APPEND_BATCH: usize = 100;

/// Link `prepared` onto the chain after its last link `last` (seq, hash;
/// None for an empty chain): each decision gets the next seq and the hash
/// of its link over the previous one.
pub(super) fn link_decisions(
    prepared: Vec<PreparedDecision>,
    last: Option<(i64, String)>,
) -> Vec<crate::audit::StoredDecision> {
    let (mut seq, mut prev) = last.unwrap_or((0, crate::audit::GENESIS_HASH.to_string()));
    prepared
        .into_iter()
        .map(|d| {
            seq += 1;
            let hash = crate::audit::link_hash_canonical(seq, &prev, &d.canonical);
            crate::audit::StoredDecision {
                seq,
                index: d.index,
                record: d.canonical,
                prev_hash: std::mem::replace(&mut prev, hash.clone()),
                hash,
            }
        })
        .collect()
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

/// The SQL condition (over `decisions d`) of a recommendation or
/// escalation of a scan still in force at the bound time `{at}`: its window
/// ends after it or never, and no release ends it.
pub(super) fn in_force_sql(at: &str) -> String {
    format!(
        "d.kind IN ('recommendation', 'escalation') AND (d.window_end IS NULL OR d.window_end > {at}) \
         AND NOT EXISTS (SELECT 1 FROM decisions r WHERE r.kind = 'release' AND r.amends = d.id)"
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
