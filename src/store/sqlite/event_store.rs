//! `crate::store::EventStore` on SQLite: every write in a `BEGIN
//! IMMEDIATE` transaction, whose write lock also serialises chain appends,
//! so ids assigned as MAX(id) + 1 are commit order; wake-ups in-process,
//! bumped after each commit (SQLite is the one-instance backend).

use super::events::{event_from_row, insert_events, reported};
use super::handle::SqliteStore;
use super::rows::SortableTime;
use crate::ids::SectionId;
use crate::store::entry_events::{status_event, to_json};
use crate::store::event_model::{EventFilter, NewEvent, StatusReport, StoredEvent};
use crate::store::event_store::EventStore;
use crate::store::model::StoreError;
use async_trait::async_trait;
use time::OffsetDateTime;

#[async_trait]
impl EventStore for SqliteStore {
    async fn append_event(&self, event: &NewEvent) -> Result<Option<StoredEvent>, StoreError> {
        let mut tx = self.write_tx().await?;
        let stored = insert_events(&mut tx, std::slice::from_ref(event)).await?;
        tx.commit().await?;
        self.wakeups.bump();
        Ok(stored.into_iter().next())
    }

    async fn events_after(
        &self,
        after: i64,
        filter: &EventFilter,
        limit: i64,
    ) -> Result<Vec<StoredEvent>, StoreError> {
        let mut q = sqlx::QueryBuilder::<sqlx::Sqlite>::new("SELECT * FROM events WHERE id > ");
        q.push_bind(after);
        if let Some(line) = &filter.line_id {
            q.push(" AND line_id = ").push_bind(line.as_str());
        }
        if let Some(section) = &filter.section_id {
            q.push(" AND section_id = ").push_bind(section.as_str());
        }
        if !filter.types.is_empty() {
            q.push(" AND type IN (");
            let mut names = q.separated(", ");
            for t in &filter.types {
                names.push_bind(t.as_str());
            }
            q.push(")");
        }
        q.push(" ORDER BY id LIMIT ").push_bind(limit);
        q.build()
            .persistent(false)
            .fetch_all(&self.pool)
            .await?
            .iter()
            .map(event_from_row)
            .collect()
    }

    async fn last_event_id(&self) -> Result<i64, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT COALESCE(MAX(id), 0) FROM events")
                .fetch_one(&self.pool)
                .await?,
        )
    }

    async fn report_status(
        &self,
        report: &StatusReport,
    ) -> Result<Option<StoredEvent>, StoreError> {
        let mut tx = self.write_tx().await?;
        let before = reported(&mut tx, &report.section_id).await?;
        let Some(event) = status_event(report, before)? else {
            tx.rollback().await?;
            return Ok(None);
        };
        let stored = insert_events(&mut tx, std::slice::from_ref(&event)).await?;
        let id = stored.first().map(|s| s.id).unwrap_or_default();
        sqlx::query(
            "INSERT INTO section_status_reported (section_id, line_id, status, has_governing, chain_seq, computed_at, event_id) \
             VALUES (?, ?, ?, ?, ?, ?, ?) ON CONFLICT (section_id) DO UPDATE SET line_id = excluded.line_id, \
             status = excluded.status, has_governing = excluded.has_governing, chain_seq = excluded.chain_seq, \
             computed_at = excluded.computed_at, event_id = excluded.event_id",
        )
        .bind(&report.section_id)
        .bind(&report.line_id)
        .bind(to_json(&report.status)?)
        .bind(report.status.governing_decision_id.is_some())
        .bind(report.chain_seq)
        .bind(SortableTime(report.computed_at))
        .bind(id)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        self.wakeups.bump();
        Ok(stored.into_iter().next())
    }

    async fn status_candidates(
        &self,
        now: OffsetDateTime,
    ) -> Result<(i64, Vec<SectionId>), StoreError> {
        let seq: i64 = sqlx::query_scalar("SELECT COALESCE(MAX(seq), 0) FROM decisions")
            .fetch_one(&self.pool)
            .await?;
        let sections = sqlx::query_scalar(
            "SELECT section_id FROM decisions WHERE kind IN ('recommendation', 'escalation') \
             AND section_id IS NOT NULL AND (window_end IS NULL OR window_end > ?) \
             UNION SELECT section_id FROM section_status_reported WHERE has_governing = 1 \
             ORDER BY 1",
        )
        .bind(SortableTime(now))
        .fetch_all(&self.pool)
        .await?;
        Ok((seq, sections))
    }

    fn event_wakeups(&self) -> tokio::sync::watch::Receiver<u64> {
        self.wakeups.subscribe()
    }
}
