//! Dynamic-check rows on SQLite: decoding, and every change of a check as
//! a compare-and-set on its state (`Store::advance_dynamic_check`,
//! `Store::claim_dynamic_check`, `Store::append_escalation`), each in a
//! `BEGIN IMMEDIATE` transaction (the write lock serialises them with every
//! append). Migration `20261219000200` refuses any change to a final state
//! in the database as well.

use super::chain;
use super::rows::{SortableTime, sortable};
use crate::audit::{DecisionRecord, StoredDecision};
use crate::store::model::{DynamicCheckRow, DynamicCheckState, StoreError};
use crate::store::shared::{decisions_of, prepare_decisions};
use sqlx::{Row, Sqlite, SqlitePool, Transaction};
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
        lease_until: row.try_get("lease_until")?,
        report: row.try_get("report")?,
    })
}

/// A write transaction: `BEGIN IMMEDIATE` takes the write lock at once.
async fn write_tx(pool: &SqlitePool) -> Result<Transaction<'static, Sqlite>, StoreError> {
    Ok(pool.begin_with("BEGIN IMMEDIATE").await?)
}

/// Run `query` in a write transaction; whether it changed one row.
async fn one_row(
    pool: &SqlitePool,
    query: sqlx::query::Query<'_, Sqlite, sqlx::sqlite::SqliteArguments>,
) -> Result<bool, StoreError> {
    let mut tx = write_tx(pool).await?;
    let done = query.execute(&mut *tx).await?.rows_affected();
    tx.commit().await?;
    Ok(done == 1)
}

pub(super) async fn insert(pool: &SqlitePool, row: &DynamicCheckRow) -> Result<(), StoreError> {
    let query = sqlx::query(
        "INSERT INTO dynamic_checks (id, radar_id, vortex_id, observed_at, state, created_at, updated_at, deadline, lease_until, report) \
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(row.id.to_string())
    .bind(&row.radar_id)
    .bind(&row.vortex_id)
    .bind(SortableTime(row.observed_at))
    .bind(row.state.as_str())
    .bind(SortableTime(row.created_at))
    .bind(SortableTime(row.updated_at))
    .bind(SortableTime(row.deadline))
    .bind(sortable(row.lease_until))
    .bind(&row.report);
    match one_row(pool, query).await? {
        true => Ok(()),
        false => Err(StoreError::Internal(format!(
            "dynamic check {} not inserted",
            row.id
        ))),
    }
}

/// The compare-and-set of a step, and its event (when given) in the same
/// transaction: appended only when the step is stored.
pub(super) async fn advance(
    pool: &SqlitePool,
    row: &DynamicCheckRow,
    from: DynamicCheckState,
    event: Option<&crate::store::event_model::NewEvent>,
) -> Result<bool, StoreError> {
    if !from.may_become(row.state) {
        return Err(StoreError::Internal(format!(
            "a dynamic check does not go from {} to {}",
            from.as_str(),
            row.state.as_str()
        )));
    }
    let query = sqlx::query(
        "UPDATE dynamic_checks SET state = ?, updated_at = ?, report = ? WHERE id = ? AND state = ?",
    )
    .bind(row.state.as_str())
    .bind(SortableTime(row.updated_at))
    .bind(&row.report)
    .bind(row.id.to_string())
    .bind(from.as_str());
    let mut tx = write_tx(pool).await?;
    let stored = query.execute(&mut *tx).await?.rows_affected() == 1;
    if stored && let Some(event) = event {
        super::events::insert_events(&mut tx, std::slice::from_ref(event)).await?;
    }
    tx.commit().await?;
    Ok(stored)
}

pub(super) async fn renew(
    pool: &SqlitePool,
    id: Uuid,
    until: OffsetDateTime,
) -> Result<bool, StoreError> {
    let query = sqlx::query(
        "UPDATE dynamic_checks SET lease_until = ? WHERE id = ? AND state IN ('queued', 'running')",
    )
    .bind(SortableTime(until))
    .bind(id.to_string());
    one_row(pool, query).await
}

pub(super) async fn overdue(
    pool: &SqlitePool,
    deadline_before: OffsetDateTime,
    lease_before: OffsetDateTime,
) -> Result<Vec<DynamicCheckRow>, StoreError> {
    sqlx::query(
        "SELECT * FROM dynamic_checks WHERE state IN ('queued', 'running') \
         AND (deadline < ? OR lease_until < ?) ORDER BY deadline, id",
    )
    .bind(SortableTime(deadline_before))
    .bind(SortableTime(lease_before))
    .fetch_all(pool)
    .await?
    .iter()
    .map(check_from_row)
    .collect()
}

/// The claim of an interrupted check ([`crate::store::shared::CLAIM_DYNAMIC_CHECK`])
/// and its event (when given) in the same write transaction: appended only
/// by the caller whose claim is stored.
pub(super) async fn claim(
    pool: &SqlitePool,
    row: &DynamicCheckRow,
    seen: &DynamicCheckRow,
    event: Option<&crate::store::event_model::NewEvent>,
) -> Result<bool, StoreError> {
    let query = sqlx::query(crate::store::shared::CLAIM_DYNAMIC_CHECK)
        .bind(row.state.as_str())
        .bind(SortableTime(row.updated_at))
        .bind(&row.report)
        .bind(row.id.to_string())
        .bind(SortableTime(seen.updated_at))
        .bind(sortable(seen.lease_until));
    let mut tx = write_tx(pool).await?;
    let claimed = query.execute(&mut *tx).await?.rows_affected() == 1;
    if claimed && let Some(event) = event {
        super::events::insert_events(&mut tx, std::slice::from_ref(event)).await?;
    }
    tx.commit().await?;
    Ok(claimed)
}

/// The escalation appended if check `check_id` is still live, in one
/// write transaction.
pub(super) async fn append_escalation(
    pool: &SqlitePool,
    record: &DecisionRecord,
    check_id: Uuid,
    at: OffsetDateTime,
) -> Result<Option<StoredDecision>, StoreError> {
    let mut tx = write_tx(pool).await?;
    let live = sqlx::query(
        "UPDATE dynamic_checks SET updated_at = ? WHERE id = ? AND state IN ('queued', 'running')",
    )
    .bind(SortableTime(at))
    .bind(check_id.to_string())
    .execute(&mut *tx)
    .await?
    .rows_affected();
    if live != 1 {
        tx.rollback().await?;
        return Ok(None);
    }
    let records = std::slice::from_ref(record);
    let stored = chain::append_entries(&mut tx, prepare_decisions(records)).await?;
    tx.commit().await?;
    Ok(decisions_of(stored, 1)?.pop())
}
