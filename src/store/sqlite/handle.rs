//! The SQLite store's handle: its pool, its id and its event wake-ups,
//! and how it opens the database file.

use crate::store::event_model::{NewEvent, StoredEvent};
use crate::store::model::StoreError;
use sqlx::SqlitePool;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use std::str::FromStr;
use std::time::Duration;
use uuid::Uuid;

/// How long a connection waits for a lock before it reports busy.
const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

pub struct SqliteStore {
    pub(super) pool: SqlitePool,
    /// This store's row in `store_heartbeat`.
    pub(super) instance_id: Uuid,
    pub(super) wakeups: crate::store::entry_events::Wakeups,
}

impl SqliteStore {
    /// Open (and create if missing) the database file a `sqlite:` URL names.
    pub async fn connect(database_url: &str) -> Result<Self, StoreError> {
        let options = SqliteConnectOptions::from_str(database_url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Truncate)
            .synchronous(SqliteSynchronous::Full)
            .busy_timeout(BUSY_TIMEOUT)
            .foreign_keys(true)
            .pragma("mmap_size", "0")
            .pragma("recursive_triggers", "ON");
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            .acquire_timeout(Duration::from_secs(5))
            .connect_with(options)
            .await?;
        Ok(Self {
            pool,
            instance_id: Uuid::new_v4(),
            wakeups: Default::default(),
        })
    }

    /// Start a write transaction that holds the write lock from its start.
    pub(super) async fn write_tx(
        &self,
    ) -> Result<sqlx::Transaction<'static, sqlx::Sqlite>, StoreError> {
        Ok(self.pool.begin_with("BEGIN IMMEDIATE").await?)
    }

    /// A write transaction that may append events: the write lock of
    /// [`Self::write_tx`] is the lock event ids are assigned under.
    pub(super) async fn event_tx(
        &self,
    ) -> Result<sqlx::Transaction<'static, sqlx::Sqlite>, StoreError> {
        self.write_tx().await
    }

    /// Append `events` on `conn`, inside an [`Self::event_tx`].
    pub(super) async fn append_events_on(
        &self,
        conn: &mut sqlx::SqliteConnection,
        events: &[NewEvent],
    ) -> Result<Vec<StoredEvent>, StoreError> {
        super::events::insert_events(conn, events).await
    }

    /// After the commit of appended events: wake this process's readers.
    pub(super) fn events_appended(&self) {
        self.wakeups.bump();
    }
}
