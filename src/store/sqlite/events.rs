//! The event log on SQLite (`crate::store::EventStore`): every write in a
//! `BEGIN IMMEDIATE` transaction, whose write lock also serialises chain
//! appends, so ids assigned as MAX(id) + 1 are commit order. SQLite is the
//! one-instance backend: wake-ups are in-process, bumped after each commit
//! that may have appended events.

use super::SqliteStore;
use super::rows::SortableTime;
use crate::ids::SectionId;
use crate::store::entry_events::{Reported, status_event, to_json};
use crate::store::event_model::{
    EventFilter, EventType, NewEvent, ReportedStatus, StatusReport, StoredEvent,
};
use crate::store::event_store::EventStore;
use crate::store::model::StoreError;
use async_trait::async_trait;
use sqlx::{Row, SqliteConnection};
use time::OffsetDateTime;

/// Append `events` in order on `conn` (inside a write transaction); the
/// ones appended (an event whose dedupe key is stored is skipped).
pub(super) async fn insert_events(
    conn: &mut SqliteConnection,
    events: &[NewEvent],
) -> Result<Vec<StoredEvent>, StoreError> {
    if events.is_empty() {
        return Ok(Vec::new());
    }
    let mut next: i64 = sqlx::query_scalar("SELECT COALESCE(MAX(id), 0) + 1 FROM events")
        .fetch_one(&mut *conn)
        .await?;
    let mut stored = Vec::with_capacity(events.len());
    for e in events {
        let done = sqlx::query(
            "INSERT INTO events (id, type, effective_at, recorded_at, line_id, section_id, dedupe_key, payload) \
             VALUES (?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT (dedupe_key) DO NOTHING",
        )
        .bind(next)
        .bind(e.event_type.as_str())
        .bind(SortableTime(e.effective_at))
        .bind(SortableTime(e.recorded_at))
        .bind(&e.line_id)
        .bind(&e.section_id)
        .bind(&e.dedupe_key)
        .bind(&e.payload)
        .execute(&mut *conn)
        .await?
        .rows_affected();
        if done == 1 {
            stored.push(StoredEvent {
                id: next,
                event: e.clone(),
            });
            next += 1;
        }
    }
    Ok(stored)
}

fn event_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<StoredEvent, StoreError> {
    let name: String = row.try_get("type")?;
    Ok(StoredEvent {
        id: row.try_get("id")?,
        event: NewEvent {
            event_type: EventType::parse(&name)
                .ok_or_else(|| StoreError::Internal(format!("unknown event type `{name}`")))?,
            effective_at: row.try_get("effective_at")?,
            recorded_at: row.try_get("recorded_at")?,
            line_id: row.try_get("line_id")?,
            section_id: row.try_get("section_id")?,
            dedupe_key: row.try_get("dedupe_key")?,
            payload: row.try_get("payload")?,
        },
    })
}

/// The stored report of a section.
async fn reported(
    conn: &mut SqliteConnection,
    section_id: &SectionId,
) -> Result<Option<Reported>, StoreError> {
    let Some(row) = sqlx::query(
        "SELECT status, chain_seq, computed_at FROM section_status_reported WHERE section_id = ?",
    )
    .bind(section_id)
    .fetch_optional(&mut *conn)
    .await?
    else {
        return Ok(None);
    };
    let status: ReportedStatus = serde_json::from_str(&row.try_get::<String, _>("status")?)
        .map_err(|e| StoreError::Internal(e.to_string()))?;
    let governing_end = match status.governing_decision_id {
        Some(id) => sqlx::query_scalar("SELECT window_end FROM decisions WHERE id = ?")
            .bind(id.to_string())
            .fetch_optional(&mut *conn)
            .await?
            .flatten(),
        None => None,
    };
    Ok(Some(Reported {
        status,
        chain_seq: row.try_get("chain_seq")?,
        computed_at: row.try_get("computed_at")?,
        governing_end,
    }))
}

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
