//! `radar_products` on PostgreSQL ([`RadarProducts`]).

use super::PostgresStore;
use super::chain::product_from_row;
use super::chain::{DECISION_COLUMNS, append_entries, entry_from_row, lock_chain};
use crate::audit::StoredDecision;
use crate::audit::product_entry::{RadarProductEntry, product_key};
use crate::ids::RadarId;
use crate::store::model::{CoverageCheck, StoreError};
use crate::store::radar::{
    ProductAppend, RadarProductRow, RadarProducts, check_products, prepare_product,
    track_decisions, verified,
};
use async_trait::async_trait;
use sqlx::PgConnection;
use time::OffsetDateTime;

#[async_trait]
impl RadarProducts for PostgresStore {
    async fn append_radar_product(
        &self,
        p: &ProductAppend,
    ) -> Result<Vec<Vec<StoredDecision>>, StoreError> {
        let prepared = prepare_product(p);
        let mut tx = self.pool.begin().await?;
        lock_chain(&mut tx).await?;
        insert_row(&mut tx, &p.row).await?;
        for t in &p.tracks {
            let r = &t.receipt;
            sqlx::query(
                "INSERT INTO vortex_tracks (radar_id, vortex_id, observed_at, body_hash, body, response, received_at) \
                 VALUES ($1, $2, $3, $4, $5, $6, $7)",
            )
            .bind(&r.radar_id)
            .bind(&r.vortex_id)
            .bind(r.observed_at)
            .bind(&r.body_hash)
            .bind(&r.body)
            .bind(&r.response)
            .bind(r.received_at)
            .execute(&mut *tx)
            .await?;
        }
        let stored = append_entries(&mut tx, prepared).await?;
        tx.commit().await?;
        track_decisions(p, stored)
    }

    async fn radar_product(
        &self,
        sha256: &str,
    ) -> Result<Option<(RadarProductRow, RadarProductEntry)>, StoreError> {
        let mut conn = self.pool.acquire().await?;
        let row = sqlx::query("SELECT * FROM radar_products WHERE sha256 = $1")
            .bind(sha256)
            .fetch_optional(&mut *conn)
            .await?
            .map(|r| product_from_row(&r))
            .transpose()?;
        let entry = sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'radar_product' AND document = $1"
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
            "SELECT sha256 FROM radar_products WHERE radar_id = $1 AND volume_scan_time = $2 \
             AND product_code = $3 ORDER BY received_at, sha256 LIMIT 1",
        )
        .bind(radar_id)
        .bind(volume_scan_time)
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
        let rows = sqlx::query("SELECT * FROM radar_products ORDER BY received_at, sha256")
            .fetch_all(&mut *conn)
            .await?
            .iter()
            .map(product_from_row)
            .collect::<Result<Vec<_>, _>>()?;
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

async fn insert_row(conn: &mut PgConnection, r: &RadarProductRow) -> Result<(), StoreError> {
    sqlx::query(
        "INSERT INTO radar_products (sha256, product, product_code, radar_id, volume_scan_time, \
         mapping_config, retimed_by_s, received_at) VALUES ($1, $2, $3, $4, $5, $6, $7, $8)",
    )
    .bind(&r.sha256)
    .bind(&r.product)
    .bind(i32::from(r.product_code))
    .bind(&r.radar_id)
    .bind(r.volume_scan_time)
    .bind(&r.mapping_config)
    .bind(r.retimed_by_s)
    .bind(r.received_at)
    .execute(&mut *conn)
    .await?;
    Ok(())
}
