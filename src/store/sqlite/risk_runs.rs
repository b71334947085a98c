//! `risk_runs` on SQLite ([`RiskRuns`]): each change in a `BEGIN IMMEDIATE`
//! transaction (the write lock serialises the claims of one database).

use super::SqliteStore;
use super::rows::{SortableTime, sortable};
use crate::store::model::StoreError;
use crate::store::risk_runs::{RiskRunEnd, RiskRunRow, RiskRunState, RiskRuns, end_columns};
use async_trait::async_trait;
use sqlx::Row;
use time::OffsetDateTime;
use uuid::Uuid;

fn run_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<RiskRunRow, StoreError> {
    let uuid = |column: &str| -> Result<Uuid, StoreError> {
        Uuid::parse_str(&row.try_get::<String, _>(column)?)
            .map_err(|e| StoreError::Internal(format!("risk_runs.{column}: {e}")))
    };
    Ok(RiskRunRow {
        id: uuid("id")?,
        state: RiskRunState::parse(&row.try_get::<String, _>("state")?)?,
        inputs: row.try_get("inputs")?,
        tornadoes: row.try_get("tornadoes")?,
        tornadoes_done: row.try_get("tornadoes_done")?,
        owner: row.try_get("owner")?,
        lease_until: row.try_get("lease_until")?,
        attempts: row.try_get("attempts")?,
        result: row.try_get("result")?,
        sections_csv: row.try_get("sections_csv")?,
        error: row.try_get("error")?,
        created_by: uuid("created_by")?,
        created_at: row.try_get("created_at")?,
        updated_at: row.try_get("updated_at")?,
    })
}

#[async_trait]
impl RiskRuns for SqliteStore {
    async fn insert_risk_run(&self, r: &RiskRunRow) -> Result<(), StoreError> {
        sqlx::query(
            "INSERT INTO risk_runs (id, state, inputs, tornadoes, tornadoes_done, owner, lease_until, \
             attempts, result, sections_csv, error, created_by, created_at, updated_at) \
             VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(r.id.to_string())
        .bind(r.state.as_str())
        .bind(&r.inputs)
        .bind(r.tornadoes)
        .bind(r.tornadoes_done)
        .bind(&r.owner)
        .bind(sortable(r.lease_until))
        .bind(r.attempts)
        .bind(&r.result)
        .bind(&r.sections_csv)
        .bind(&r.error)
        .bind(r.created_by.to_string())
        .bind(SortableTime(r.created_at))
        .bind(SortableTime(r.updated_at))
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    async fn risk_run(&self, id: Uuid) -> Result<Option<RiskRunRow>, StoreError> {
        sqlx::query("SELECT * FROM risk_runs WHERE id = ?")
            .bind(id.to_string())
            .fetch_optional(&self.pool)
            .await?
            .as_ref()
            .map(run_from_row)
            .transpose()
    }

    async fn claim_risk_run(
        &self,
        owner: &str,
        now: OffsetDateTime,
        until: OffsetDateTime,
    ) -> Result<Option<RiskRunRow>, StoreError> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        let row = sqlx::query(
            "UPDATE risk_runs SET state = 'running', owner = ?, lease_until = ?, \
             attempts = attempts + 1, updated_at = ? \
             WHERE id = (SELECT id FROM risk_runs \
                 WHERE state = 'queued' OR (state = 'running' AND lease_until < ?) \
                 ORDER BY created_at, id LIMIT 1) \
             RETURNING *",
        )
        .bind(owner)
        .bind(SortableTime(until))
        .bind(SortableTime(now))
        .bind(SortableTime(now))
        .fetch_optional(&mut *tx)
        .await?;
        tx.commit().await?;
        row.as_ref().map(run_from_row).transpose()
    }

    async fn renew_risk_run(
        &self,
        id: Uuid,
        owner: &str,
        tornadoes_done: i64,
        until: OffsetDateTime,
    ) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "UPDATE risk_runs SET lease_until = ?, tornadoes_done = ? \
             WHERE id = ? AND owner = ? AND state = 'running'",
        )
        .bind(SortableTime(until))
        .bind(tornadoes_done)
        .bind(id.to_string())
        .bind(owner)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    async fn finish_risk_run(
        &self,
        id: Uuid,
        owner: &str,
        end: &RiskRunEnd,
        at: OffsetDateTime,
    ) -> Result<bool, StoreError> {
        let (state, result, csv, error) = end_columns(end);
        let done = sqlx::query(
            "UPDATE risk_runs SET state = ?, result = ?, sections_csv = ?, error = ?, \
             tornadoes_done = CASE WHEN ? = 'done' THEN tornadoes ELSE tornadoes_done END, \
             lease_until = NULL, updated_at = ? \
             WHERE id = ? AND owner = ? AND state = 'running'",
        )
        .bind(state.as_str())
        .bind(result)
        .bind(csv)
        .bind(error)
        .bind(state.as_str())
        .bind(SortableTime(at))
        .bind(id.to_string())
        .bind(owner)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }
}
