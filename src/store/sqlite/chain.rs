//! The SQLite side of the audit chain: appending entries under the write
//! lock, finding the entry that covers a receipt or a master-data version,
//! and bringing receipts and versions stored before they were entries under
//! the chain (`audit::entry`).

use crate::audit::entry::document_key;
use crate::audit::{DecisionRecord, StoredDecision, StoredEntry};
use crate::store::model::{
    CoverageCheck, MasterKind, MasterRecord, ReceiptKey, StoreError, TrackReceipt,
};
use crate::store::radar::{RadarProductRow, backfilled_entry};
use crate::store::shared::{
    APPEND_BATCH, PreparedEntry, StatusDisplayRow, backfill_entries, check_masters,
    check_receipt_page, decisions_of, display_rows, link_entries, lost_key, pair_receipts,
    prepare_entry, take_displays, verified_master,
};
use crate::store::sqlite::rows::{
    CURRENT_MASTER, DECISION_COLUMNS, SortableTime, entry_from_row, master_from_row,
    receipt_from_row, sortable,
};
use sqlx::{Row as _, SqliteConnection};

use time::OffsetDateTime;

/// Append `prepared` after the chain's last link, in one batch of INSERTs
/// on `conn` (inside a `BEGIN IMMEDIATE` transaction: the write lock
/// serialises appends).
pub(super) async fn append_entries(
    conn: &mut SqliteConnection,
    mut prepared: Vec<PreparedEntry>,
) -> Result<Vec<StoredEntry>, StoreError> {
    let displays = take_displays(&mut prepared);
    let last: Option<(i64, String)> =
        sqlx::query_as("SELECT seq, hash FROM decisions ORDER BY seq DESC LIMIT 1")
            .fetch_optional(&mut *conn)
            .await?;
    let stored = link_entries(prepared, last);
    for batch in stored.chunks(APPEND_BATCH) {
        let mut q = sqlx::QueryBuilder::<sqlx::Sqlite>::new(
            "INSERT INTO decisions (seq, id, kind, section_id, line_id, radar_id, vortex_id, observed_at, \
             recommendation, speed_kmh, window_start, window_end, amends, created_at, record, prev_hash, hash, document) ",
        );
        q.push_values(batch, |mut row, d| {
            let i = &d.index;
            row.push_bind(d.seq)
                .push_bind(i.id.to_string())
                .push_bind(i.kind.as_str())
                .push_bind(&i.section_id)
                .push_bind(&i.line_id)
                .push_bind(&i.radar_id)
                .push_bind(&i.vortex_id)
                .push_bind(sortable(i.observed_at))
                .push_bind(i.recommendation.map(|r| r.as_str()))
                .push_bind(i.speed_kmh)
                .push_bind(sortable(i.window_start))
                .push_bind(sortable(i.window_end))
                .push_bind(i.amends.map(|u| u.to_string()))
                .push_bind(SortableTime(i.created_at))
                .push_bind(&d.record)
                .push_bind(&d.prev_hash)
                .push_bind(&d.hash)
                .push_bind(&i.document);
        });
        // Not kept in the connection's statement cache: a batch's text
        // varies with its size (see docs/storage.md, "Memory").
        q.build().persistent(false).execute(&mut *conn).await?;
    }
    insert_displays(conn, &stored, displays).await?;
    super::events::insert_events(conn, &crate::store::entry_events::entry_events(&stored)?).await?;
    Ok(stored)
}

/// The track entry of a track identity.
pub(super) async fn track_entry(
    conn: &mut SqliteConnection,
    receipt: &TrackReceipt,
) -> Result<Option<StoredEntry>, StoreError> {
    sqlx::query(sqlx::AssertSqlSafe(format!(
        "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'track' \
         AND radar_id = ? AND vortex_id = ? AND observed_at = ?"
    )))
    .bind(&receipt.radar_id)
    .bind(&receipt.vortex_id)
    .bind(SortableTime(receipt.observed_at))
    .fetch_optional(&mut *conn)
    .await?
    .map(|row| entry_from_row(&row))
    .transpose()
}

/// The master-data entries of the given versions of documents of `kind`.
pub(super) async fn master_entries(
    conn: &mut SqliteConnection,
    kind: MasterKind,
    versions: impl Iterator<Item = (&str, i64)>,
) -> Result<Vec<StoredEntry>, StoreError> {
    let keys: Vec<String> = versions
        .map(|(id, v)| document_key(kind.as_str(), id, v))
        .collect();
    let mut found = Vec::with_capacity(keys.len());
    for chunk in keys.chunks(APPEND_BATCH) {
        let mut q = sqlx::QueryBuilder::<sqlx::Sqlite>::new(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'master_data' AND document IN ("
        ));
        let mut list = q.separated(", ");
        for key in chunk {
            list.push_bind(key);
        }
        q.push(")");
        for row in q.build().persistent(false).fetch_all(&mut *conn).await? {
            found.push(entry_from_row(&row)?);
        }
    }
    Ok(found)
}

/// Append an entry for every receipt and master-data version that has
/// none (stored before they were entries), oldest first, in one
/// transaction; how many. Run when the service migrates.
pub(super) async fn backfill(conn: &mut SqliteConnection) -> Result<usize, StoreError> {
    let receipts = sqlx::query(
        "SELECT t.* FROM vortex_tracks t WHERE NOT EXISTS (SELECT 1 FROM decisions d \
         WHERE d.kind = 'track' AND d.radar_id = t.radar_id AND d.vortex_id = t.vortex_id \
         AND d.observed_at = t.observed_at) ORDER BY t.received_at",
    )
    .fetch_all(&mut *conn)
    .await?
    .iter()
    .map(receipt_from_row)
    .collect::<Result<Vec<_>, _>>()?;
    let mut masters = Vec::new();
    for row in sqlx::query(
        "SELECT m.kind, m.id, m.version, m.content_hash, m.body, m.created_at, m.created_by \
         FROM master_data m WHERE NOT EXISTS (SELECT 1 FROM decisions d WHERE d.kind = 'master_data' \
         AND d.document = m.kind || '/' || m.id || '/' || m.version) ORDER BY m.created_at",
    )
    .fetch_all(&mut *conn)
    .await?
    {
        use sqlx::Row;
        masters.push((
            MasterKind::parse(&row.try_get::<String, _>("kind")?)?,
            master_from_row(&row)?,
        ));
    }
    let entries = backfill_entries(&receipts, &masters);
    let n = entries.len();
    if n > 0 {
        append_entries(conn, entries.iter().map(prepare_entry).collect()).await?;
    }
    Ok(n)
}

/// The newest observation time of a vortex among its track entries (see
/// `Store::newest_scan`).
pub(super) async fn newest_scan(
    conn: &mut SqliteConnection,
    radar_id: &str,
    vortex_id: &str,
    observed_by: Option<OffsetDateTime>,
    received_by: Option<OffsetDateTime>,
) -> Result<Option<OffsetDateTime>, StoreError> {
    Ok(sqlx::query_scalar(
        "SELECT MAX(observed_at) FROM decisions WHERE kind = 'track' AND radar_id = ? AND vortex_id = ? \
         AND observed_at <= COALESCE(?, observed_at) AND created_at <= COALESCE(?, created_at)",
    )
    .bind(radar_id)
    .bind(vortex_id)
    .bind(sortable(observed_by))
    .bind(sortable(received_by))
    .fetch_one(&mut *conn)
    .await?)
}

/// Up to `limit` receipts after `after` in identity order, each with its
/// track entry, checked (see `Store::check_receipts`).
pub(super) async fn check_receipts(
    conn: &mut SqliteConnection,
    after: Option<&ReceiptKey>,
    limit: i64,
) -> Result<CoverageCheck, StoreError> {
    let rows = sqlx::query(
        "SELECT * FROM vortex_tracks WHERE ? IS NULL OR (radar_id, vortex_id, observed_at) > (?, ?, ?) \
         ORDER BY radar_id, vortex_id, observed_at LIMIT ?",
    )
    .bind(after.is_some().then_some(1))
    .bind(after.map(|k| k.radar_id.as_str()))
    .bind(after.map(|k| k.vortex_id.as_str()))
    .bind(after.map(|k| SortableTime(k.observed_at)))
    .bind(limit)
    .fetch_all(&mut *conn)
    .await?;
    let receipts = rows
        .iter()
        .map(receipt_from_row)
        .collect::<Result<Vec<_>, _>>()?;
    let entries = match (receipts.first(), receipts.last()) {
        (Some(first), Some(last)) => track_entries_between(conn, first, last).await?,
        _ => Vec::new(),
    };
    let mut check = check_receipt_page(pair_receipts(receipts, entries), limit);
    if after.is_none() {
        check.faults.extend(receipts_missing(conn).await?);
    }
    Ok(check)
}

/// The track entries whose identity lies between those of `first` and
/// `last` (inclusive, in identity order): a page of receipts' entries.
async fn track_entries_between(
    conn: &mut SqliteConnection,
    first: &TrackReceipt,
    last: &TrackReceipt,
) -> Result<Vec<StoredEntry>, StoreError> {
    sqlx::query(sqlx::AssertSqlSafe(format!(
        "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'track' \
         AND (radar_id, vortex_id, observed_at) >= (?, ?, ?) \
         AND (radar_id, vortex_id, observed_at) <= (?, ?, ?)"
    )))
    .bind(&first.radar_id)
    .bind(&first.vortex_id)
    .bind(SortableTime(first.observed_at))
    .bind(&last.radar_id)
    .bind(&last.vortex_id)
    .bind(SortableTime(last.observed_at))
    .fetch_all(&mut *conn)
    .await?
    .iter()
    .map(entry_from_row)
    .collect()
}

/// Track entries whose receipt is no longer stored, named.
async fn receipts_missing(conn: &mut SqliteConnection) -> Result<Vec<String>, StoreError> {
    let missing: Vec<(String, String, OffsetDateTime)> = sqlx::query_as(
        "SELECT d.radar_id, d.vortex_id, d.observed_at FROM decisions d WHERE d.kind = 'track' \
         AND NOT EXISTS (SELECT 1 FROM vortex_tracks t WHERE t.radar_id = d.radar_id \
         AND t.vortex_id = d.vortex_id AND t.observed_at = d.observed_at) ORDER BY d.seq LIMIT ?",
    )
    .bind(100i64)
    .fetch_all(&mut *conn)
    .await?;
    Ok(missing
        .into_iter()
        .map(|(radar, vortex, observed)| {
            format!(
                "track receipt ({radar}, {vortex}, {}): its chain entry has no stored receipt",
                crate::audit::record_time(observed)
            )
        })
        .collect())
}

/// Every master-data version and every master-data entry, checked against
/// each other (see `Store::check_master_versions`).
pub(super) async fn check_master_versions(
    conn: &mut SqliteConnection,
) -> Result<CoverageCheck, StoreError> {
    use sqlx::Row;
    let mut versions = Vec::new();
    for row in sqlx::query(
        "SELECT kind, id, version, content_hash, body, created_at, created_by FROM master_data \
         ORDER BY kind, id, version",
    )
    .fetch_all(&mut *conn)
    .await?
    {
        versions.push((
            MasterKind::parse(&row.try_get::<String, _>("kind")?)?,
            master_from_row(&row)?,
        ));
    }
    let entries = sqlx::query(sqlx::AssertSqlSafe(format!(
        "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'master_data'"
    )))
    .fetch_all(&mut *conn)
    .await?
    .iter()
    .map(entry_from_row)
    .collect::<Result<Vec<_>, _>>()?;
    Ok(check_masters(versions, entries))
}

/// Append the lost-vortex decisions whose key (their subject's radar,
/// vortex, observation time and section) is not stored yet, with their
/// keys, on `conn` (inside the transaction that holds the chain's write
/// lock): idempotent across instances. The appended ones, in order.
pub(super) async fn append_lost(
    conn: &mut SqliteConnection,
    records: &[DecisionRecord],
    prepared: Vec<PreparedEntry>,
) -> Result<Vec<StoredDecision>, StoreError> {
    let mut fresh = Vec::new();
    let mut keys = Vec::new();
    for (record, p) in records.iter().zip(prepared) {
        let key = lost_key(record)?;
        let taken: Option<i64> = sqlx::query_scalar(
            "SELECT 1 FROM lost_vortex_sections WHERE radar_id = ? AND vortex_id = ? \
             AND observed_at = ? AND section_id = ?",
        )
        .bind(&key.0)
        .bind(&key.1)
        .bind(SortableTime(key.2))
        .bind(&key.3)
        .fetch_optional(&mut *conn)
        .await?;
        if taken.is_none() && !keys.contains(&key) {
            keys.push(key);
            fresh.push((record.id, p));
        }
    }
    let ids: Vec<_> = fresh.iter().map(|(id, _)| *id).collect();
    let n = fresh.len();
    let stored = append_entries(conn, fresh.into_iter().map(|(_, p)| p).collect()).await?;
    for ((radar, vortex, observed_at, section), id) in keys.iter().zip(ids) {
        sqlx::query(
            "INSERT INTO lost_vortex_sections (radar_id, vortex_id, observed_at, section_id, decision_id) \
             VALUES (?, ?, ?, ?, ?)",
        )
        .bind(radar)
        .bind(vortex)
        .bind(SortableTime(*observed_at))
        .bind(section)
        .bind(id.to_string())
        .execute(&mut *conn)
        .await?;
    }
    decisions_of(stored, n)
}

/// The current version of a document, checked against its chain entry.
pub(super) async fn current_master_on(
    conn: &mut SqliteConnection,
    kind: MasterKind,
    id: &str,
) -> Result<Option<MasterRecord>, StoreError> {
    let Some(record) = sqlx::query(CURRENT_MASTER)
        .bind(kind.as_str())
        .bind(id)
        .fetch_optional(&mut *conn)
        .await?
        .map(|row| master_from_row(&row))
        .transpose()?
    else {
        return Ok(None);
    };
    checked_master(conn, kind, record).await.map(Some)
}

/// A master-data version as read, checked against its chain entry.
pub(super) async fn checked_master(
    conn: &mut SqliteConnection,
    kind: MasterKind,
    record: MasterRecord,
) -> Result<MasterRecord, StoreError> {
    let versions = std::iter::once((record.id.as_str(), record.version));
    let entries = master_entries(conn, kind, versions).await?;
    verified_master(kind, record, entries.first())
}

/// Write the display rows of the recommendations and escalations among
/// `stored` (just appended, `displays` in the same order) on `conn`.
async fn insert_displays(
    conn: &mut SqliteConnection,
    stored: &[StoredEntry],
    displays: Vec<Option<String>>,
) -> Result<(), StoreError> {
    for batch in display_rows(stored, displays).chunks(APPEND_BATCH) {
        insert_display_rows(conn, batch).await?;
    }
    Ok(())
}

/// INSERT `rows` (at most [`APPEND_BATCH`]) into `status_display`.
pub(super) async fn insert_display_rows(
    conn: &mut SqliteConnection,
    rows: &[StatusDisplayRow],
) -> Result<(), StoreError> {
    if rows.is_empty() {
        return Ok(());
    }
    let mut q =
        sqlx::QueryBuilder::<sqlx::Sqlite>::new("INSERT INTO status_display (seq, hash, display) ");
    q.push_values(rows, |mut b, r| {
        b.push_bind(r.seq).push_bind(&r.hash).push_bind(&r.display);
    });
    q.build().persistent(false).execute(&mut *conn).await?;
    Ok(())
}

/// The `(seq, hash)` of the chain entries with `after` < seq ≤ `up_to`, in
/// chain order.
pub(super) async fn hashes(
    pool: &sqlx::SqlitePool,
    after: i64,
    up_to: i64,
) -> Result<Vec<(i64, String)>, StoreError> {
    Ok(
        sqlx::query_as("SELECT seq, hash FROM decisions WHERE seq > ? AND seq <= ? ORDER BY seq")
            .bind(after)
            .bind(up_to)
            .fetch_all(pool)
            .await?,
    )
}

/// Append an entry for every product stored before products were chain
/// entries, oldest first, on `conn` (in the migration's write
/// transaction); how many.
pub(super) async fn backfill_products(conn: &mut SqliteConnection) -> Result<usize, StoreError> {
    let rows = sqlx::query(
        "SELECT p.* FROM radar_products p WHERE NOT EXISTS (SELECT 1 FROM decisions d \
         WHERE d.kind = 'radar_product' AND d.document = 'radar_product/' || p.sha256) \
         ORDER BY p.received_at, p.sha256",
    )
    .fetch_all(&mut *conn)
    .await?
    .iter()
    .map(product_from_row)
    .collect::<Result<Vec<_>, _>>()?;
    let entries = rows
        .iter()
        .map(|r| backfilled_entry(r).map(|e| prepare_entry(&e)))
        .collect::<Result<Vec<_>, _>>()?;
    let n = entries.len();
    if n > 0 {
        append_entries(conn, entries).await?;
    }
    Ok(n)
}

pub(super) fn product_from_row(
    row: &sqlx::sqlite::SqliteRow,
) -> Result<RadarProductRow, StoreError> {
    Ok(RadarProductRow {
        sha256: row.try_get("sha256")?,
        product: row.try_get("product")?,
        product_code: code(row.try_get("product_code")?)?,
        radar_id: row.try_get("radar_id")?,
        volume_scan_time: row.try_get("volume_scan_time")?,
        mapping_config: row.try_get("mapping_config")?,
        retimed_by_s: row.try_get("retimed_by_s")?,
        received_at: row.try_get("received_at")?,
    })
}

fn code(stored: i32) -> Result<i16, StoreError> {
    i16::try_from(stored).map_err(|e| StoreError::Internal(format!("product_code {stored}: {e}")))
}
