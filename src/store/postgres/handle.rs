//! The PostgreSQL store's handle: its pool, its id and its `LISTEN`
//! session, and how it connects.

use super::durability;
use super::listener::Listener;
use crate::store::event_model::{NewEvent, StoredEvent};
use crate::store::model::StoreError;
use sqlx::PgPool;
use sqlx::postgres::{PgConnectOptions, PgPoolOptions};
use std::str::FromStr;
use std::time::Duration;
use uuid::Uuid;

pub struct PostgresStore {
    pub(super) pool: PgPool,
    /// This store's row in `store_heartbeat`.
    pub(super) instance_id: Uuid,
    /// Wake-ups of event readers, from `LISTEN tg_events` (`listener`).
    pub(super) listener: Listener,
}

impl PostgresStore {
    /// Connect to the database a `postgres://` URL names.
    pub async fn connect(database_url: &str) -> Result<Self, StoreError> {
        let options = PgConnectOptions::from_str(database_url)?
            .application_name("tornado-guard")
            .options([("synchronous_commit", "on")]);
        let pool = PgPoolOptions::new()
            .max_connections(16)
            .acquire_timeout(Duration::from_secs(5))
            .connect_with(options)
            .await?;
        durability::warn_unless_durable(&pool).await?;
        Ok(Self {
            pool,
            instance_id: Uuid::new_v4(),
            listener: Listener::new(database_url),
        })
    }

    /// Start a write transaction (the chain's lock is taken by the writes
    /// that need it).
    pub(super) async fn write_tx(
        &self,
    ) -> Result<sqlx::Transaction<'static, sqlx::Postgres>, StoreError> {
        Ok(self.pool.begin().await?)
    }

    /// A write transaction that may append events: it takes the chain's
    /// lock first, the lock event ids are assigned under (commit order),
    /// held to its end.
    pub(super) async fn event_tx(
        &self,
    ) -> Result<sqlx::Transaction<'static, sqlx::Postgres>, StoreError> {
        let mut tx = self.pool.begin().await?;
        super::chain::lock_chain(&mut tx).await?;
        Ok(tx)
    }

    /// Append `events` on `conn`, inside an [`Self::event_tx`] (listeners
    /// are notified at its commit).
    pub(super) async fn append_events_on(
        &self,
        conn: &mut sqlx::PgConnection,
        events: &[NewEvent],
    ) -> Result<Vec<StoredEvent>, StoreError> {
        super::events::insert_events(conn, events).await
    }

    /// After the commit of appended events: nothing to do, the `pg_notify`
    /// of [`Self::append_events_on`] wakes every instance's readers.
    pub(super) fn events_appended(&self) {}
}
