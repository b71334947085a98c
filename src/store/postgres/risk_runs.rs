//! `risk_runs` on PostgreSQL ([`RiskRuns`]): each change is one conditional
//! statement; a claim locks the row it takes and skips rows another
//! instance is claiming (`FOR UPDATE SKIP LOCKED`), so two instances never
//! take one run.

use super::PostgresStore;
use crate::store::model::StoreError;
use crate::store::risk_runs::{RiskRunEnd, RiskRunRow, RiskRunState, RiskRuns, end_columns};
use async_trait::async_trait;
use sqlx::Row;
use time::OffsetDateTime;
use uuid::Uuid;

fn run_from_row(row: &sqlx::postgres::PgRow) -> Result<RiskRunRow, StoreError> {
    Ok(RiskRunRow {
        id: row.try_get("id")?,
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
        created_by: row.try_get("created_by")?,
        created_at: row.try_get("created_at")?,
        updated_at: row.try_get("updated_at")?,
    })
}

#[async_trait]
impl RiskRuns for PostgresStore {
    async fn insert_risk_run(&self, r: &RiskRunRow) -> Result<(), StoreError> {
        sqlx::query(
            "INSERT INTO risk_runs (id, state, inputs, tornadoes, tornadoes_done, owner, lease_until, \
             attempts, result, sections_csv, error, created_by, created_at, updated_at) \
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14)",
        )
        .bind(r.id)
        .bind(r.state.as_str())
        .bind(&r.inputs)
        .bind(r.tornadoes)
        .bind(r.tornadoes_done)
        .bind(&r.owner)
        .bind(r.lease_until)
        .bind(r.attempts)
        .bind(&r.result)
        .bind(&r.sections_csv)
        .bind(&r.error)
        .bind(r.created_by)
        .bind(r.created_at)
        .bind(r.updated_at)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    async fn risk_run(&self, id: Uuid) -> Result<Option<RiskRunRow>, StoreError> {
        sqlx::query("SELECT * FROM risk_runs WHERE id = $1")
            .bind(id)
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
        sqlx::query(
            "UPDATE risk_runs SET state = 'running', owner = $1, lease_until = $2, \
             attempts = attempts + 1, updated_at = $3 \
             WHERE id = (SELECT id FROM risk_runs \
                 WHERE state = 'queued' OR (state = 'running' AND lease_until < $3) \
                 ORDER BY created_at, id LIMIT 1 FOR UPDATE SKIP LOCKED) \
             RETURNING *",
        )
        .bind(owner)
        .bind(until)
        .bind(now)
        .fetch_optional(&self.pool)
        .await?
        .as_ref()
        .map(run_from_row)
        .transpose()
    }

    async fn renew_risk_run(
        &self,
        id: Uuid,
        owner: &str,
        tornadoes_done: i64,
        until: OffsetDateTime,
    ) -> Result<bool, StoreError> {
        let done = sqlx::query(
            "UPDATE risk_runs SET lease_until = $1, tornadoes_done = $2 \
             WHERE id = $3 AND owner = $4 AND state = 'running'",
        )
        .bind(until)
        .bind(tornadoes_done)
        .bind(id)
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
            "UPDATE risk_runs SET state = $1, result = $2, sections_csv = $3, error = $4, \
             tornadoes_done = CASE WHEN $1 = 'done' THEN tornadoes ELSE tornadoes_done END, \
             lease_until = NULL, updated_at = $5 \
             WHERE id = $6 AND owner = $7 AND state = 'running'",
        )
        .bind(state.as_str())
        .bind(result)
        .bind(csv)
        .bind(error)
        .bind(at)
        .bind(id)
        .bind(owner)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }
}
