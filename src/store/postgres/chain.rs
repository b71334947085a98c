//! Appends to the decision chain on PostgreSQL: linking prepared decisions
//! after the last stored one, and the idempotent append of lost-vortex
//! decisions (checked and keyed in the same transaction, under the chain's
//! advisory lock, so instances sharing the database write a loss once).

use crate::audit::{DecisionRecord, StoredDecision};
use crate::store::model::StoreError;
use crate::store::shared::{APPEND_BATCH, PreparedDecision, link_decisions, lost_key};
use sqlx::{Postgres, Transaction};

/// Advisory lock key that serialises appends to the decision chain.
const CHAIN_LOCK: i64 = 0x0074_6763_6861_696e; // "tgchain"

/// Take the chain's lock for the rest of `tx`.
pub(super) async fn lock_chain(tx: &mut Transaction<'static, Postgres>) -> Result<(), StoreError> {
    sqlx::query("SELECT pg_advisory_xact_lock($1)")
        .bind(CHAIN_LOCK)
        .execute(&mut **tx)
        .await?;
    Ok(())
}

/// Link `prepared` after the chain's last decision and insert it (the
/// caller holds the chain's lock).
pub(super) async fn insert_chained(
    tx: &mut Transaction<'static, Postgres>,
    prepared: Vec<PreparedDecision>,
) -> Result<Vec<StoredDecision>, StoreError> {
    let last: Option<(i64, String)> =
        sqlx::query_as("SELECT seq, hash FROM decisions ORDER BY seq DESC LIMIT 1")
            .fetch_optional(&mut **tx)
            .await?;
    let stored = link_decisions(prepared, last);
    for batch in stored.chunks(APPEND_BATCH) {
        let mut q = sqlx::QueryBuilder::<Postgres>::new(
            "INSERT INTO decisions (seq, id, kind, section_id, line_id, radar_id, vortex_id, observed_at, \
             recommendation, speed_kmh, window_start, window_end, amends, created_at, record, prev_hash, hash) ",
        );
        q.push_values(batch, |mut row, d| {
            let i = &d.index;
            row.push_bind(d.seq)
                .push_bind(i.id)
                .push_bind(i.kind.as_str())
                .push_bind(&i.section_id)
                .push_bind(&i.line_id)
                .push_bind(&i.radar_id)
                .push_bind(&i.vortex_id)
                .push_bind(i.observed_at)
                .push_bind(i.recommendation.as_str())
                .push_bind(i.speed_kmh)
                .push_bind(i.window_start)
                .push_bind(i.window_end)
                .push_bind(i.amends)
                .push_bind(i.created_at)
                .push_bind(&d.record)
                .push_bind(&d.prev_hash)
                .push_bind(&d.hash);
        });
        q.build().execute(&mut **tx).await?;
    }
    Ok(stored)
}

/// Append the lost-vortex decisions whose key is not stored yet, with
/// their keys, in `tx` (which holds the chain's lock).
pub(super) async fn append_lost(
    tx: &mut Transaction<'static, Postgres>,
    records: &[DecisionRecord],
    prepared: Vec<PreparedDecision>,
) -> Result<Vec<StoredDecision>, StoreError> {
    let mut fresh = Vec::new();
    let mut keys = Vec::new();
    for (record, p) in records.iter().zip(prepared) {
        let key = lost_key(record)?;
        let taken: Option<i32> = sqlx::query_scalar(
            "SELECT 1 FROM lost_vortex_sections WHERE radar_id = $1 AND vortex_id = $2 \
             AND observed_at = $3 AND section_id = $4",
        )
        .bind(&key.0)
        .bind(&key.1)
        .bind(key.2)
        .bind(&key.3)
        .fetch_optional(&mut **tx)
        .await?;
        if taken.is_none() && !keys.contains(&key) {
            keys.push(key);
            fresh.push((record.id, p));
        }
    }
    let ids: Vec<_> = fresh.iter().map(|(id, _)| *id).collect();
    let stored = insert_chained(tx, fresh.into_iter().map(|(_, p)| p).collect()).await?;
    for ((radar, vortex, observed_at, section), id) in keys.iter().zip(ids) {
        sqlx::query(
            "INSERT INTO lost_vortex_sections (radar_id, vortex_id, observed_at, section_id, decision_id) \
             VALUES ($1, $2, $3, $4, $5)",
        )
        .bind(radar)
        .bind(vortex)
        .bind(observed_at)
        .bind(section)
        .bind(id)
        .execute(&mut **tx)
        .await?;
    }
    Ok(stored)
}
