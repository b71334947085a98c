//! Event rows on SQLite: appending them on a connection inside a write
//! transaction (ids MAX(id) + 1 under the write lock), decoding them, and
//! a section's last reported status.

use super::rows::SortableTime;
use crate::ids::SectionId;
use crate::store::entry_events::Reported;
use crate::store::event_model::{EventType, NewEvent, ReportedStatus, StoredEvent};
use crate::store::model::StoreError;
use sqlx::{Row, SqliteConnection};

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

pub(super) fn event_from_row(row: &sqlx::sqlite::SqliteRow) -> Result<StoredEvent, StoreError> {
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
pub(super) async fn reported(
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
