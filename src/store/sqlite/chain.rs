//! Appends to the decision chain on SQLite: linking prepared decisions
//! after the last stored one, and the idempotent append of lost-vortex
//! decisions (checked and keyed in the same `BEGIN IMMEDIATE` transaction).

use super::rows::{SortableTime, sortable};
use crate::audit::{DecisionRecord, StoredDecision};
use crate::store::model::StoreError;
use crate::store::shared::{APPEND_BATCH, PreparedDecision, link_decisions, lost_key};
use sqlx::{Sqlite, Transaction};

/// Link `prepared` after the chain's last decision and insert it.
pub(super) async fn insert_chained(
    tx: &mut Transaction<'static, Sqlite>,
    prepared: Vec<PreparedDecision>,
) -> Result<Vec<StoredDecision>, StoreError> {
    let last: Option<(i64, String)> =
        sqlx::query_as("SELECT seq, hash FROM decisions ORDER BY seq DESC LIMIT 1")
            .fetch_optional(&mut **tx)
            .await?;
    let stored = link_decisions(prepared, last);
    for batch in stored.chunks(APPEND_BATCH) {
        let mut q = sqlx::QueryBuilder::<Sqlite>::new(
            "INSERT INTO decisions (seq, id, kind, section_id, line_id, radar_id, vortex_id, observed_at, \
             recommendation, speed_kmh, window_start, window_end, amends, created_at, record, prev_hash, hash) ",
        );
        q.push_values(batch, |mut row, d| {
            let i = &d.index;
            row.push_bind(d.seq)
                .push_bind(i.id.to_string())
                .push_bind(i.kind.as_str())
                .push_bind(&i.section_id)
                .push_bind(&i.line_id)
                .push_bind(&i.radar_id)
                .push_bind(&i.vortex_id)
                .push_bind(sortable(i.observed_at))
                .push_bind(i.recommendation.as_str())
                .push_bind(i.speed_kmh)
                .push_bind(sortable(i.window_start))
                .push_bind(sortable(i.window_end))
                .push_bind(i.amends.map(|u| u.to_string()))
                .push_bind(SortableTime(i.created_at))
                .push_bind(&d.record)
                .push_bind(&d.prev_hash)
                .push_bind(&d.hash);
        });
        q.build().execute(&mut **tx).await?;
    }
    Ok(stored)
}

/// Append the lost-vortex decisions whose key is not stored yet, with
/// their keys, in `tx` (which holds the write lock).
pub(super) async fn append_lost(
    tx: &mut Transaction<'static, Sqlite>,
    records: &[DecisionRecord],
    prepared: Vec<PreparedDecision>,
) -> Result<Vec<StoredDecision>, StoreError> {
    let mut fresh = Vec::new();
    let mut keys = Vec::new();
    for (record, p) in records.iter().zip(prepared) {
        let (radar, vortex, observed_at, section) = lost_key(record)?;
        let taken: Option<i64> = sqlx::query_scalar(
            "SELECT 1 FROM lost_vortex_sections WHERE radar_id = ? AND vortex_id = ? \
             AND observed_at = ? AND section_id = ?",
        )
        .bind(&radar)
        .bind(&vortex)
        .bind(SortableTime(observed_at))
        .bind(&section)
        .fetch_optional(&mut **tx)
        .await?;
        let repeated =
            keys.contains(&(radar.clone(), vortex.clone(), observed_at, section.clone()));
        if taken.is_none() && !repeated {
            keys.push((radar, vortex, observed_at, section));
            fresh.push((record.id, p));
        }
    }
    let ids: Vec<_> = fresh.iter().map(|(id, _)| *id).collect();
    let stored = insert_chained(tx, fresh.into_iter().map(|(_, p)| p).collect()).await?;
    for ((radar, vortex, observed_at, section), id) in keys.iter().zip(ids) {
        sqlx::query(
            "INSERT INTO lost_vortex_sections (radar_id, vortex_id, observed_at, section_id, decision_id) \
             VALUES (?, ?, ?, ?, ?)",
        )
        .bind(radar)
        .bind(vortex)
        .bind(SortableTime(*observed_at))
        .bind(section)
        .bind(id.to_string())
        .execute(&mut **tx)
        .await?;
    }
    Ok(stored)
}
