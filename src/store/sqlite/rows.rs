//! How the SQLite store writes times and reads rows: the fixed-width time
//! text that makes text order time order, and the decoding of token,
//! master-data, receipt and chain-entry rows.

use crate::audit::{EntryIndex, EntryKind, StoredDecision, StoredEntry};
use crate::store::model::{MasterRecord, StoreError, TokenRecord, TrackReceipt};
use crate::store::shared::{decision_of, parse_role, parse_verdict};
use sqlx::Row;
use time::{OffsetDateTime, UtcOffset};
use uuid::Uuid;

/// A time as this store writes it and compares it: UTC, RFC 3339 with exactly
/// nine fractional digits (`2026-12-13T10:00:00.120000000Z`).
///
/// SQLite compares text byte by byte, so `<`, `MAX` and `ORDER BY` on a time
/// column are the time order only if every value has the same width and
/// offset. sqlx's own encoding of `OffsetDateTime` (RFC 3339) trims trailing
/// zeros: `10:00:00Z` sorted after `10:00:00.5Z` and `10:00:00.12Z` after
/// `10:00:00.123Z`. Every time this store binds goes through this type;
/// migration `20261213000005` rewrote the values written before it.
#[derive(Debug, Clone, Copy)]
pub(super) struct SortableTime(pub(super) OffsetDateTime);

/// The fixed-width format of [`SortableTime`].
pub(super) const SORTABLE_TIME: &[time::format_description::BorrowedFormatItem<'static>] = time::macros::format_description!(
    "[year]-[month]-[day]T[hour]:[minute]:[second].[subsecond digits:9]Z"
);

impl sqlx::Type<sqlx::Sqlite> for SortableTime {
    fn type_info() -> sqlx::sqlite::SqliteTypeInfo {
        <OffsetDateTime as sqlx::Type<sqlx::Sqlite>>::type_info()
    }
}

impl sqlx::Encode<'_, sqlx::Sqlite> for SortableTime {
    fn encode_by_ref(
        &self,
        buf: &mut <sqlx::Sqlite as sqlx::Database>::ArgumentBuffer,
    ) -> Result<sqlx::encode::IsNull, sqlx::error::BoxDynError> {
        let text = self.0.to_offset(UtcOffset::UTC).format(SORTABLE_TIME)?;
        sqlx::Encode::<sqlx::Sqlite>::encode(text, buf)
    }
}

/// [`SortableTime`] of an optional time (SQL NULL stays NULL).
pub(super) fn sortable(t: Option<OffsetDateTime>) -> Option<SortableTime> {
    t.map(SortableTime)
}

pub(super) fn token_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<TokenRecord, StoreError> {
    let id: String = row.try_get("id")?;
    Ok(TokenRecord {
        id: Uuid::parse_str(&id).map_err(|e| StoreError::Internal(e.to_string()))?,
        name: row.try_get("name")?,
        role: parse_role(&row.try_get::<String, _>("role")?)?,
        token_hash: row.try_get("token_hash")?,
        created_at: row.try_get("created_at")?,
        revoked_at: row.try_get("revoked_at")?,
    })
}

pub(super) fn master_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<MasterRecord, StoreError> {
    let created_by: String = row.try_get("created_by")?;
    Ok(MasterRecord {
        id: row.try_get("id")?,
        version: row.try_get("version")?,
        content_hash: row.try_get("content_hash")?,
        body: row.try_get("body")?,
        created_at: row.try_get("created_at")?,
        created_by: Uuid::parse_str(&created_by)
            .map_err(|e| StoreError::Internal(e.to_string()))?,
    })
}

pub(super) fn entry_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<StoredEntry, StoreError> {
    Ok(StoredEntry {
        seq: row.try_get("seq")?,
        index: index_from_row(row)?,
        record: row.try_get("record")?,
        prev_hash: row.try_get("prev_hash")?,
        hash: row.try_get("hash")?,
    })
}

/// The indexed columns of a chain entry row.
pub(super) fn index_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<EntryIndex, StoreError> {
    let parse_uuid =
        |s: String| Uuid::parse_str(&s).map_err(|e| StoreError::Internal(e.to_string()));
    let kind: String = row.try_get("kind")?;
    Ok(EntryIndex {
        id: parse_uuid(row.try_get("id")?)?,
        kind: EntryKind::parse(&kind)
            .ok_or_else(|| StoreError::Internal(format!("unknown entry kind `{kind}`")))?,
        section_id: row.try_get("section_id")?,
        line_id: row.try_get("line_id")?,
        radar_id: row.try_get("radar_id")?,
        vortex_id: row.try_get("vortex_id")?,
        observed_at: row.try_get("observed_at")?,
        recommendation: row
            .try_get::<Option<String>, _>("recommendation")?
            .as_deref()
            .map(parse_verdict)
            .transpose()?,
        speed_kmh: row.try_get("speed_kmh")?,
        window_start: row.try_get("window_start")?,
        window_end: row.try_get("window_end")?,
        amends: row
            .try_get::<Option<String>, _>("amends")?
            .map(parse_uuid)
            .transpose()?,
        created_at: row.try_get("created_at")?,
        document: row.try_get("document")?,
    })
}

pub(super) fn decision_from_row(
    row: &sqlx::sqlite::SqliteRow,
) -> Result<StoredDecision, StoreError> {
    decision_of(entry_from_row(row)?)
}

pub(super) fn receipt_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<TrackReceipt, StoreError> {
    Ok(TrackReceipt {
        radar_id: row.try_get("radar_id")?,
        vortex_id: row.try_get("vortex_id")?,
        observed_at: row.try_get("observed_at")?,
        body_hash: row.try_get("body_hash")?,
        body: row.try_get("body")?,
        response: row.try_get("response")?,
        received_at: row.try_get("received_at")?,
    })
}

pub(super) const DECISION_COLUMNS: &str = "seq, id, kind, section_id, line_id, radar_id, vortex_id, observed_at, \
     recommendation, speed_kmh, window_start, window_end, amends, created_at, record, prev_hash, hash, document";

pub(super) const CURRENT_MASTER: &str = "SELECT id, version, content_hash, body, created_at, created_by FROM master_data \
     WHERE kind = ? AND id = ? ORDER BY version DESC LIMIT 1";
