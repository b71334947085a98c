//! `radar_products` on PostgreSQL ([`RadarProducts`]).

use super::PostgresStore;
use crate::store::model::StoreError;
use crate::store::radar::{RadarProductRow, RadarProducts, verified};
use async_trait::async_trait;
use sqlx::Row;

#[async_trait]
impl RadarProducts for PostgresStore {
    async fn insert_radar_product(&self, r: &RadarProductRow) -> Result<(), StoreError> {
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
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    async fn radar_product(&self, sha256: &str) -> Result<Option<RadarProductRow>, StoreError> {
        let row = sqlx::query("SELECT * FROM radar_products WHERE sha256 = $1")
            .bind(sha256)
            .fetch_optional(&self.pool)
            .await?;
        let row = match row {
            Some(row) => Some(RadarProductRow {
                sha256: row.try_get("sha256")?,
                product: row.try_get("product")?,
                product_code: code(row.try_get("product_code")?)?,
                radar_id: row.try_get("radar_id")?,
                volume_scan_time: row.try_get("volume_scan_time")?,
                mapping_config: row.try_get("mapping_config")?,
                retimed_by_s: row.try_get("retimed_by_s")?,
                received_at: row.try_get("received_at")?,
            }),
            None => None,
        };
        verified(sha256, row)
    }
}

fn code(stored: i32) -> Result<i16, StoreError> {
    i16::try_from(stored).map_err(|e| StoreError::Internal(format!("product_code {stored}: {e}")))
}
