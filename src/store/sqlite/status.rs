//! The SQLite side of status reads (issue 20): the covering decisions of
//! some sections with the facts their status depends on, in one statement
//! (`Store::status_rows`), and the backfill at migrate of the display
//! rows written beside each decision (`status_display`).

use crate::store::model::{ReleaseFact, StatusRow, StoreError};
use crate::store::shared::{APPEND_BATCH, StatusDisplayRow, status_rows_sql};
use crate::store::sqlite::chain::insert_display_rows;
use crate::store::sqlite::rows::{SortableTime, index_from_row};
use sqlx::{Row, SqliteConnection};
use std::sync::LazyLock;
use time::OffsetDateTime;
use uuid::Uuid;

/// The statement of [`status_rows`]: the sections as one JSON array.
static STATUS_ROWS: LazyLock<String> =
    LazyLock::new(|| status_rows_sql("d.section_id IN (SELECT value FROM json_each(?))", "?"));

/// The rows of [`status_rows_sql`] for `sections` from `from`, in chain order.
pub(super) async fn status_rows(
    pool: &sqlx::SqlitePool,
    sections: &[crate::ids::SectionId],
    from: OffsetDateTime,
) -> Result<Vec<StatusRow>, StoreError> {
    let list: Vec<&str> = sections.iter().map(|s| s.as_str()).collect();
    let list = serde_json::to_string(&list).map_err(|e| StoreError::Internal(e.to_string()))?;
    sqlx::query(STATUS_ROWS.as_str())
        .bind(list)
        .bind(SortableTime(from))
        .fetch_all(pool)
        .await?
        .iter()
        .map(status_row)
        .collect()
}

fn status_row(row: &sqlx::sqlite::SqliteRow) -> Result<StatusRow, StoreError> {
    let release = |id: &str, at: &str| -> Result<Option<ReleaseFact>, StoreError> {
        let Some(id) = row.try_get::<Option<String>, _>(id)? else {
            return Ok(None);
        };
        Ok(Some(ReleaseFact {
            id: Uuid::parse_str(&id).map_err(|e| StoreError::Internal(e.to_string()))?,
            created_at: row.try_get(at)?,
        }))
    };
    Ok(StatusRow {
        seq: row.try_get("seq")?,
        index: index_from_row(row)?
            .decision()
            .ok_or_else(|| StoreError::Internal("a status row that is not a decision".into()))?,
        superseded_from: row.try_get("superseded_from")?,
        newest_scan: row.try_get("newest_scan")?,
        release: release("release_id", "release_at")?,
        amended_release: release("amended_release_id", "amended_release_at")?,
        display: row.try_get("display")?,
    })
}

/// Write the display row of every recommendation and escalation that has
/// none (stored before migration 20261219000100), in pages by seq; how
/// many. A record that does not read gets none: its status is read the
/// reference way, which reports it.
pub(super) async fn backfill_displays(conn: &mut SqliteConnection) -> Result<usize, StoreError> {
    let (mut after, mut written) = (0i64, 0);
    loop {
        let page: Vec<(i64, String, String)> = sqlx::query_as(
            "SELECT d.seq, d.hash, d.record FROM decisions d \
             WHERE d.seq > ? AND d.kind IN ('recommendation', 'escalation') \
             AND NOT EXISTS (SELECT 1 FROM status_display s WHERE s.seq = d.seq) \
             ORDER BY d.seq LIMIT ?",
        )
        .bind(after)
        .bind(APPEND_BATCH as i64)
        .fetch_all(&mut *conn)
        .await?;
        let Some(last) = page.last().map(|p| p.0) else {
            if written > 0 {
                tracing::info!(decisions = written, "status display rows written");
            }
            return Ok(written);
        };
        after = last;
        let rows = StatusDisplayRow::from_records(page);
        insert_display_rows(conn, &rows).await?;
        written += rows.len();
    }
}

/// The `status_display` rows with `after` < seq ≤ `up_to`, in seq order.
pub(super) async fn status_displays(
    pool: &sqlx::SqlitePool,
    after: i64,
    up_to: i64,
) -> Result<Vec<(i64, String, String)>, StoreError> {
    Ok(sqlx::query_as(
        "SELECT seq, hash, display FROM status_display WHERE seq > ? AND seq <= ? ORDER BY seq",
    )
    .bind(after)
    .bind(up_to)
    .fetch_all(pool)
    .await?)
}
