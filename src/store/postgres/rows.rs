//! Decoding token rows and reading the current master-data version on
//! PostgreSQL.

use super::chain::{self, master_from_row};
use crate::store::model::{MasterKind, MasterRecord, StoreError, TokenRecord};
use crate::store::shared::parse_role;
use sqlx::Row;

pub(super) fn token_from_row(row: &sqlx::postgres::PgRow) -> Result<TokenRecord, StoreError> {
    Ok(TokenRecord {
        id: row.try_get("id")?,
        name: row.try_get("name")?,
        role: parse_role(&row.try_get::<String, _>("role")?)?,
        token_hash: row.try_get("token_hash")?,
        created_at: row.try_get("created_at")?,
        revoked_at: row.try_get("revoked_at")?,
    })
}

pub(super) const CURRENT_MASTER: &str = "SELECT id, version, content_hash, body, created_at, created_by FROM master_data \
     WHERE kind = $1 AND id = $2 ORDER BY version DESC LIMIT 1";

/// The current version of a document, checked against its chain entry.
pub(super) async fn current_master_on(
    conn: &mut sqlx::PgConnection,
    kind: MasterKind,
    id: &str,
) -> Result<Option<MasterRecord>, StoreError> {
    let Some(record) = sqlx::query(CURRENT_MASTER)
        .bind(kind.as_str())
        .bind(id)
        .fetch_optional(&mut *conn)
        .await?
        .map(|row| master_from_row(&row))
        .transpose()?
    else {
        return Ok(None);
    };
    chain::checked_master(conn, kind, record).await.map(Some)
}
