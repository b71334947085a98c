//! What the PostgreSQL server's settings mean for a commit's durability.

use crate::store::model::StoreError;
use sqlx::PgPool;

/// Log an error when the server's settings void the durability of a commit.
pub(super) async fn warn_unless_durable(pool: &PgPool) -> Result<(), StoreError> {
    let settings: Vec<(String, String)> = sqlx::query_as(
        "SELECT name, setting FROM pg_settings \
         WHERE name IN ('fsync', 'full_page_writes', 'synchronous_commit')",
    )
    .fetch_all(pool)
    .await?;
    for (name, setting) in settings.iter().filter(|(_, v)| v != "on") {
        tracing::error!(
            setting = %name,
            value = %setting,
            "PostgreSQL is not durable: a stored recommendation may be lost on power loss; \
             set it to `on` on the server"
        );
    }
    Ok(())
}
