//! `radar_products` on SQLite ([`RadarProducts`]).

use super::SqliteStore;
use super::chain::append_entries;
use super::chain::product_from_row;
use super::rows::{DECISION_COLUMNS, SortableTime, entry_from_row};
use crate::audit::StoredDecision;
use crate::audit::product_entry::product_key;
use crate::ids::RadarId;
use crate::store::model::{CoverageCheck, StoreError};
use crate::store::radar::{
    ProductAppend, RadarProductRow, RadarProducts, check_products, prepare_product,
    track_decisions, verified,
};
use async_trait::async_trait;
use sqlx::SqliteConnection;
use time::OffsetDateTime;

#[async_trait]
impl RadarProducts for SqliteStore {
    async fn append_radar_product(
        &self,
        p: &ProductAppend,
    ) -> Result<Vec<Vec<StoredDecision>>, StoreError> {
        let prepared = prepare_product(p);
        // BEGIN IMMEDIATE: the write lock serialises appends.
        let mut tx = self.write_tx().await?;
        insert_row(&mut tx, &p.row).await?;
        for t in &p.tracks {
            let r = &t.receipt;
            sqlx::query(
                "INSERT INTO vortex_tracks (radar_id, vortex_id, observed_at, body_hash, body, response, received_at) \
                 VALUES (?, ?, ?, ?, ?, ?, ?)",
            )
            .bind(&r.radar_id)
            .bind(&r.vortex_id)
            .bind(SortableTime(r.observed_at))
            .bind(&r.body_hash)
            .bind(&r.body)
            .bind(&r.response)
            .bind(SortableTime(r.received_at))
            .execute(&mut *tx)
            .await?;
        }
        let stored = append_entries(&mut tx, prepared).await?;
        tx.commit().await?;
        self.wakeups.bump();
        track_decisions(p, stored)
    }

    async fn radar_product(
        &self,
        sha256: &str,
    ) -> Result<
        Option<(
            RadarProductRow,
            crate::audit::product_entry::RadarProductEntry,
        )>,
        StoreError,
    > {
        let mut conn = self.pool.acquire().await?;
        let row = sqlx::query("SELECT * FROM radar_products WHERE sha256 = ?")
            .bind(sha256)
            .fetch_optional(&mut *conn)
            .await?
            .map(|r| product_from_row(&r))
            .transpose()?;
        let entry = sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'radar_product' AND document = ?"
        )))
        .bind(product_key(sha256))
        .fetch_optional(&mut *conn)
        .await?
        .map(|r| entry_from_row(&r))
        .transpose()?;
        verified(sha256, row, entry.as_ref())
    }

    async fn radar_product_of_scan(
        &self,
        radar_id: &RadarId,
        volume_scan_time: OffsetDateTime,
        product_code: i16,
    ) -> Result<Option<RadarProductRow>, StoreError> {
        let sha256: Option<String> = sqlx::query_scalar(
            "SELECT sha256 FROM radar_products WHERE radar_id = ? AND volume_scan_time = ? \
             AND product_code = ? ORDER BY received_at, sha256 LIMIT 1",
        )
        .bind(radar_id)
        .bind(SortableTime(volume_scan_time))
        .bind(i32::from(product_code))
        .fetch_optional(&self.pool)
        .await?;
        match sha256 {
            Some(sha256) => Ok(self.radar_product(&sha256).await?.map(|(row, _)| row)),
            None => Ok(None),
        }
    }

    async fn check_radar_products(&self) -> Result<CoverageCheck, StoreError> {
        let mut conn = self.pool.acquire().await?;
        let rows = all_rows(&mut conn).await?;
        let entries = sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'radar_product'"
        )))
        .fetch_all(&mut *conn)
        .await?
        .iter()
        .map(entry_from_row)
        .collect::<Result<Vec<_>, _>>()?;
        Ok(check_products(rows, entries))
    }
}

async fn insert_row(conn: &mut SqliteConnection, r: &RadarProductRow) -> Result<(), StoreError> {
    sqlx::query(
        "INSERT INTO radar_products (sha256, product, product_code, radar_id, volume_scan_time, \
         mapping_config, retimed_by_s, received_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(&r.sha256)
    .bind(&r.product)
    .bind(i32::from(r.product_code))
    .bind(&r.radar_id)
    .bind(SortableTime(r.volume_scan_time))
    .bind(&r.mapping_config)
    .bind(r.retimed_by_s)
    .bind(SortableTime(r.received_at))
    .execute(&mut *conn)
    .await?;
    Ok(())
}

async fn all_rows(conn: &mut SqliteConnection) -> Result<Vec<RadarProductRow>, StoreError> {
    sqlx::query("SELECT * FROM radar_products ORDER BY received_at, sha256")
        .fetch_all(&mut *conn)
        .await?
        .iter()
        .map(product_from_row)
        .collect()
}
