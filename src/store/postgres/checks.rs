//! Dynamic-check rows on PostgreSQL: decoding, and the overdue checks
//! another instance may claim (`Store::overdue_dynamic_checks`,
//! `Store::claim_dynamic_check`; the conditional UPDATE lets one instance
//! win).

use crate::store::model::{DynamicCheckRow, DynamicCheckState, StoreError};
use sqlx::{PgPool, Row};
use time::OffsetDateTime;

pub(super) fn check_from_row(row: &sqlx::postgres::PgRow) -> Result<DynamicCheckRow, StoreError> {
    Ok(DynamicCheckRow {
        id: row.try_get("id")?,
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
    pool: &PgPool,
    deadline_before: OffsetDateTime,
) -> Result<Vec<DynamicCheckRow>, StoreError> {
    sqlx::query(
        "SELECT * FROM dynamic_checks WHERE state IN ('queued', 'running') AND deadline < $1 ORDER BY deadline, id",
    )
    .bind(deadline_before)
    .fetch_all(pool)
    .await?
    .iter()
    .map(check_from_row)
    .collect()
}

pub(super) async fn claim(
    pool: &PgPool,
    row: &DynamicCheckRow,
    seen_updated_at: OffsetDateTime,
) -> Result<bool, StoreError> {
    let done = sqlx::query(
        "UPDATE dynamic_checks SET state = $1, updated_at = $2, report = $3 \
         WHERE id = $4 AND state IN ('queued', 'running') AND updated_at = $5",
    )
    .bind(row.state.as_str())
    .bind(row.updated_at)
    .bind(&row.report)
    .bind(row.id)
    .bind(seen_updated_at)
    .execute(pool)
    .await?
    .rows_affected();
    Ok(done == 1)
}
