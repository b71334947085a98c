//! The event log on PostgreSQL (`crate::store::EventStore`).
//!
//! Ids: every insert runs in a transaction holding the chain's advisory
//! lock (`pg_advisory_xact_lock`, released at commit or rollback), so ids
//! assigned as MAX(id) + 1 are commit order across every instance: a
//! reader of "id > N" cannot miss a row committed later with a smaller id.
//!
//! Wake-ups: the inserting transaction also runs `pg_notify('tg_events')`,
//! which PostgreSQL delivers at commit to every listening session. Each
//! store listens (on its own connection, not one of the pool's, started
//! with the first subscriber) and bumps its in-process counter; a lost
//! connection is re-established by sqlx's listener, and since a wake-up
//! only says "read the table", a missed one delays a reader until its next
//! heartbeat but loses nothing.

use super::PostgresStore;
use super::chain::lock_chain;
use crate::ids::SectionId;
use crate::store::entry_events::{Reported, Wakeups, status_event, to_json};
use crate::store::event_model::{
    EventFilter, EventType, NewEvent, ReportedStatus, StatusReport, StoredEvent,
};
use crate::store::event_store::EventStore;
use crate::store::model::StoreError;
use async_trait::async_trait;
use sqlx::{PgConnection, Row};
use std::sync::{Arc, OnceLock};
use time::OffsetDateTime;

/// The notification channel.
const CHANNEL: &str = "tg_events";

/// Append `events` in order on `conn`, inside a transaction holding the
/// chain's lock; the ones appended (an event whose dedupe key is stored is
/// skipped). Notifies listeners at commit.
pub(super) async fn insert_events(
    conn: &mut PgConnection,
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
             VALUES ($1, $2, $3, $4, $5, $6, $7, $8) ON CONFLICT (dedupe_key) DO NOTHING",
        )
        .bind(next)
        .bind(e.event_type.as_str())
        .bind(e.effective_at)
        .bind(e.recorded_at)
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
    if let Some(last) = stored.last() {
        sqlx::query("SELECT pg_notify($1, $2)")
            .bind(CHANNEL)
            .bind(last.id.to_string())
            .execute(&mut *conn)
            .await?;
    }
    Ok(stored)
}

fn event_from_row(row: &sqlx::postgres::PgRow) -> Result<StoredEvent, StoreError> {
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
    conn: &mut PgConnection,
    section_id: &SectionId,
) -> Result<Option<Reported>, StoreError> {
    let Some(row) = sqlx::query(
        "SELECT status, chain_seq, computed_at FROM section_status_reported WHERE section_id = $1",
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
        Some(id) => sqlx::query_scalar("SELECT window_end FROM decisions WHERE id = $1")
            .bind(id)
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

/// This store's `LISTEN` session, started by the first subscriber.
pub(super) struct Listener {
    url: String,
    wakeups: Arc<Wakeups>,
    task: OnceLock<tokio::task::JoinHandle<()>>,
}

impl Listener {
    pub(super) fn new(url: &str) -> Self {
        Listener {
            url: url.to_string(),
            wakeups: Arc::default(),
            task: OnceLock::new(),
        }
    }

    fn subscribe(&self) -> tokio::sync::watch::Receiver<u64> {
        let rx = self.wakeups.subscribe();
        self.task
            .get_or_init(|| tokio::spawn(listen(self.url.clone(), self.wakeups.clone())));
        rx
    }

    pub(super) fn stop(&self) {
        if let Some(task) = self.task.get() {
            task.abort();
        }
    }
}

/// Listen on [`CHANNEL`] and bump `wakeups` on every notification, and
/// after every reconnection (notifications sent meanwhile are lost).
async fn listen(url: String, wakeups: Arc<Wakeups>) {
    loop {
        let mut listener = match sqlx::postgres::PgListener::connect(&url).await {
            Ok(l) => l,
            Err(e) => {
                tracing::warn!(error = %e, "event listener cannot connect; retrying in 1 s");
                tokio::time::sleep(std::time::Duration::from_secs(1)).await;
                continue;
            }
        };
        if let Err(e) = listener.listen(CHANNEL).await {
            tracing::warn!(error = %e, "LISTEN failed; retrying in 1 s");
            tokio::time::sleep(std::time::Duration::from_secs(1)).await;
            continue;
        }
        wakeups.bump();
        while let Ok(Some(_)) = listener.try_recv().await {
            wakeups.bump();
        }
        tracing::warn!("event listener lost its connection; reconnecting");
        wakeups.bump();
    }
}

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
