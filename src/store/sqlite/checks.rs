//! Dynamic-check rows on SQLite: decoding, and the overdue checks another
//! instance may claim (`Store::overdue_dynamic_checks`,
//! `Store::claim_dynamic_check`).

use super::rows::SortableTime;
use crate::store::model::{DynamicCheckRow, DynamicCheckState, StoreError};
use sqlx::{Row, SqlitePool};
use time::OffsetDateTime;
use uuid::Uuid;

pub(super) fn check_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<DynamicCheckRow, StoreError> {
    Ok(DynamicCheckRow {
        id: Uuid::parse_str(&row.try_get::<String, _>("id")?)
            .map_err(|e| StoreError::Internal(e.to_string()))?,
        radar_id: row.try_get("radar_id")?,
        vortex_id: row.try_get("vortex_id")?,
        observed_at: row.try_get("observed_at")?,
        state: DynamicCheckState::parse(&row.try_get::<String, _>("state")?)?,
        created_at: row.try_get("created_at")?,
        updated_at: row.try_get("updated_at")?,
        deadline: row.try_get("deadline")?,
        report: row.try_get("report")?,
    })
}

pub(super) async fn overdue(
    pool: &SqlitePool,
    deadline_before: OffsetDateTime,
) -> Result<Vec<DynamicCheckRow>, StoreError> {
    sqlx::query(
        "SELECT * FROM dynamic_checks WHERE state IN ('queued', 'running') AND deadline < ? ORDER BY deadline, id",
    )
    .bind(SortableTime(deadline_before))
    .fetch_all(pool)
    .await?
    .iter()
    .map(check_from_row)
    .collect()
}

pub(super) async fn claim(
    pool: &SqlitePool,
    row: &DynamicCheckRow,
    seen_updated_at: OffsetDateTime,
) -> Result<bool, StoreError> {
    let done = sqlx::query(
        "UPDATE dynamic_checks SET state = ?, updated_at = ?, report = ? \
         WHERE id = ? AND state IN ('queued', 'running') AND updated_at = ?",
    )
    .bind(row.state.as_str())
    .bind(SortableTime(row.updated_at))
    .bind(&row.report)
    .bind(row.id.to_string())
    .bind(SortableTime(seen_updated_at))
    .execute(pool)
    .await?
    .rows_affected();
    Ok(done == 1)
}
