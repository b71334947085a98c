//! Dynamic-check rows on PostgreSQL: decoding, and every change of a check
//! as a compare-and-set on its state (`Store::advance_dynamic_check`,
//! `Store::claim_dynamic_check`, `Store::append_escalation`: a conditional
//! UPDATE, so of instances racing one wins). Migration `20261219000200`
//! refuses any change to a final state in the database as well.

use super::chain::{append_entries, lock_chain};
use crate::audit::{DecisionRecord, StoredDecision};
use crate::store::model::{DynamicCheckRow, DynamicCheckState, StoreError};
use crate::store::shared::{decisions_of, prepare_decisions};
use sqlx::{PgPool, Row};
use time::OffsetDateTime;
use uuid::Uuid;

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
        lease_until: row.try_get("lease_until")?,
        report: row.try_get("report")?,
    })
}

pub(super) async fn insert(pool: &PgPool, row: &DynamicCheckRow) -> Result<(), StoreError> {
    sqlx::query(
        "INSERT INTO dynamic_checks (id, radar_id, vortex_id, observed_at, state, created_at, updated_at, deadline, lease_until, report) \
         VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10)",
    )
    .bind(row.id)
    .bind(&row.radar_id)
    .bind(&row.vortex_id)
    .bind(row.observed_at)
    .bind(row.state.as_str())
    .bind(row.created_at)
    .bind(row.updated_at)
    .bind(row.deadline)
    .bind(row.lease_until)
    .bind(&row.report)
    .execute(pool)
    .await?;
    Ok(())
}

/// The compare-and-set of a step, and its event (when given) in the same
/// transaction, under the chain's lock (event ids are commit order):
/// appended only when the step is stored.
pub(super) async fn advance(
    pool: &PgPool,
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
    let mut tx = pool.begin().await?;
    if event.is_some() {
        lock_chain(&mut tx).await?;
    }
    let stored = sqlx::query(
        "UPDATE dynamic_checks SET state = $1, updated_at = $2, report = $3 WHERE id = $4 AND state = $5",
    )
    .bind(row.state.as_str())
    .bind(row.updated_at)
    .bind(&row.report)
    .bind(row.id)
    .bind(from.as_str())
    .execute(&mut *tx)
    .await?
    .rows_affected()
        == 1;
    if stored && let Some(event) = event {
        super::events::insert_events(&mut tx, std::slice::from_ref(event)).await?;
    }
    tx.commit().await?;
    Ok(stored)
}

pub(super) async fn renew(
    pool: &PgPool,
    id: Uuid,
    until: OffsetDateTime,
) -> Result<bool, StoreError> {
    let done = sqlx::query(
        "UPDATE dynamic_checks SET lease_until = $1 WHERE id = $2 AND state IN ('queued', 'running')",
    )
    .bind(until)
    .bind(id)
    .execute(pool)
    .await?
    .rows_affected();
    Ok(done == 1)
}

pub(super) async fn overdue(
    pool: &PgPool,
    deadline_before: OffsetDateTime,
    lease_before: OffsetDateTime,
) -> Result<Vec<DynamicCheckRow>, StoreError> {
    sqlx::query(
        "SELECT * FROM dynamic_checks WHERE state IN ('queued', 'running') \
         AND (deadline < $1 OR lease_until < $2) ORDER BY deadline, id",
    )
    .bind(deadline_before)
    .bind(lease_before)
    .fetch_all(pool)
    .await?
    .iter()
    .map(check_from_row)
    .collect()
}

/// The claim of an interrupted check ([`crate::store::shared::CLAIM_DYNAMIC_CHECK`])
/// and its event (when given) in the same transaction, under the chain's
/// lock (event ids are commit order; taken first, as every append does):
/// appended only by the caller whose claim is stored.
pub(super) async fn claim(
    pool: &PgPool,
    row: &DynamicCheckRow,
    seen: &DynamicCheckRow,
    event: Option<&crate::store::event_model::NewEvent>,
) -> Result<bool, StoreError> {
    let mut tx = pool.begin().await?;
    if event.is_some() {
        lock_chain(&mut tx).await?;
    }
    let claimed = sqlx::query(crate::store::shared::CLAIM_DYNAMIC_CHECK)
        .bind(row.state.as_str())
        .bind(row.updated_at)
        .bind(&row.report)
        .bind(row.id)
        .bind(seen.updated_at)
        .bind(seen.lease_until)
        .execute(&mut *tx)
        .await?
        .rows_affected()
        == 1;
    if claimed && let Some(event) = event {
        super::events::insert_events(&mut tx, std::slice::from_ref(event)).await?;
    }
    tx.commit().await?;
    Ok(claimed)
}

/// The escalation appended if check `check_id` is still live, in one
/// transaction holding the chain's lock (then the check's row).
pub(super) async fn append_escalation(
    pool: &PgPool,
    record: &DecisionRecord,
    check_id: Uuid,
    at: OffsetDateTime,
) -> Result<Option<StoredDecision>, StoreError> {
    let mut tx = pool.begin().await?;
    lock_chain(&mut tx).await?;
    let live = sqlx::query(
        "UPDATE dynamic_checks SET updated_at = $1 WHERE id = $2 AND state IN ('queued', 'running')",
    )
    .bind(at)
    .bind(check_id)
    .execute(&mut *tx)
    .await?
    .rows_affected();
    if live != 1 {
        tx.rollback().await?;
        return Ok(None);
    }
    let records = std::slice::from_ref(record);
    let stored = append_entries(&mut tx, prepare_decisions(records)).await?;
    tx.commit().await?;
    Ok(decisions_of(stored, 1)?.pop())
}
