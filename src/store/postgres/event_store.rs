//! `crate::store::EventStore` on PostgreSQL: every event insert in a
//! transaction holding the chain's advisory lock (`pg_advisory_xact_lock`,
//! released at commit or rollback), so ids are commit order across every
//! instance; wake-ups through `LISTEN/NOTIFY` (`listener`).

use super::chain::lock_chain;
use super::events::{event_from_row, insert_events, reported};
use super::handle::PostgresStore;
use crate::ids::SectionId;
use crate::store::entry_events::{status_event, to_json};
use crate::store::event_model::{EventFilter, NewEvent, StatusReport, StoredEvent};
use crate::store::event_store::EventStore;
use crate::store::model::StoreError;
use async_trait::async_trait;
use time::OffsetDateTime;

#[async_trait]
impl EventStore for PostgresStore {
    async fn append_event(&self, event: &NewEvent) -> Result<Option<StoredEvent>, StoreError> {
        let mut tx = self.pool.begin().await?;
        lock_chain(&mut tx).await?;
        let stored = insert_events(&mut tx, std::slice::from_ref(event)).await?;
        tx.commit().await?;
        Ok(stored.into_iter().next())
    }

    async fn events_after(
        &self,
        after: i64,
        filter: &EventFilter,
        limit: i64,
    ) -> Result<Vec<StoredEvent>, StoreError> {
        let types: Vec<&str> = filter.types.iter().map(|t| t.as_str()).collect();
        sqlx::query(
            "SELECT * FROM events WHERE id > $1 AND ($2::text IS NULL OR line_id = $2) \
             AND ($3::text IS NULL OR section_id = $3) AND (cardinality($4::text[]) = 0 OR type = ANY($4)) \
             ORDER BY id LIMIT $5",
        )
        .bind(after)
        .bind(filter.line_id.as_ref().map(|l| l.as_str()))
        .bind(filter.section_id.as_ref().map(|s| s.as_str()))
        .bind(&types)
        .bind(limit)
        .fetch_all(&self.pool)
        .await?
        .iter()
        .map(event_from_row)
        .collect()
    }

    async fn last_event_id(&self) -> Result<i64, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT COALESCE(MAX(id), 0)::bigint FROM events")
                .fetch_one(&self.pool)
                .await?,
        )
    }

    async fn report_status(
        &self,
        report: &StatusReport,
    ) -> Result<Option<StoredEvent>, StoreError> {
        let mut tx = self.pool.begin().await?;
        lock_chain(&mut tx).await?;
        let before = reported(&mut tx, &report.section_id).await?;
        let Some(event) = status_event(report, before)? else {
            tx.rollback().await?;
            return Ok(None);
        };
        let stored = insert_events(&mut tx, std::slice::from_ref(&event)).await?;
        let id = stored.first().map(|s| s.id).unwrap_or_default();
        sqlx::query(
            "INSERT INTO section_status_reported (section_id, line_id, status, has_governing, chain_seq, computed_at, event_id) \
             VALUES ($1, $2, $3, $4, $5, $6, $7) ON CONFLICT (section_id) DO UPDATE SET line_id = excluded.line_id, \
             status = excluded.status, has_governing = excluded.has_governing, chain_seq = excluded.chain_seq, \
             computed_at = excluded.computed_at, event_id = excluded.event_id",
        )
        .bind(&report.section_id)
        .bind(&report.line_id)
        .bind(to_json(&report.status)?)
        .bind(report.status.governing_decision_id.is_some())
        .bind(report.chain_seq)
        .bind(report.computed_at)
        .bind(id)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(stored.into_iter().next())
    }

    async fn status_candidates(
        &self,
        now: OffsetDateTime,
    ) -> Result<(i64, Vec<SectionId>), StoreError> {
        let seq: i64 = sqlx::query_scalar("SELECT COALESCE(MAX(seq), 0)::bigint FROM decisions")
            .fetch_one(&self.pool)
            .await?;
        let sections = sqlx::query_scalar(
            "SELECT section_id FROM decisions WHERE kind IN ('recommendation', 'escalation') \
             AND section_id IS NOT NULL AND (window_end IS NULL OR window_end > $1) \
             UNION SELECT section_id FROM section_status_reported WHERE has_governing \
             ORDER BY 1",
        )
        .bind(now)
        .fetch_all(&self.pool)
        .await?;
        Ok((seq, sections))
    }

    fn event_wakeups(&self) -> tokio::sync::watch::Receiver<u64> {
        self.listener.subscribe()
    }
}
