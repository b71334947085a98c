//! The SQLite store: the embedded default, for one service instance.
//!
//! WAL journal (readers never block the writer), a busy timeout, foreign keys
//! on, and every multi-statement write in `BEGIN IMMEDIATE` so that a write
//! transaction takes the write lock at its start instead of failing halfway.
//! SQLite serves one process well; several instances must share PostgreSQL.
//!
//! Checkpoints (copying the WAL back into the database file, with an fsync)
//! run in a background task every [`CHECKPOINT_INTERVAL`], not in the commit
//! that happens to cross SQLite's automatic threshold: a track's decisions
//! are about a megabyte of WAL, so the automatic checkpoint stalled every
//! few tracks' answers by hundreds of milliseconds.

use crate::audit::StoredDecision;
use crate::ids::{LineId, RadarId, SectionId, VortexId};
use crate::store::contract::Store;
use crate::store::model::{
    Backend, DecisionFilter, DynamicCheckRow, MasterKind, MasterPut, MasterRecord, MasterVersion,
    MasterWrite, MigrationState, StoreError, TokenRecord, TrackReceipt, UnseenVortex,
};
use crate::store::shared::{check_precondition, in_force_sql, prepare_decisions, sorted};
use async_trait::async_trait;
use sqlx::migrate::Migrator;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::{Row, SqlitePool};
use std::str::FromStr;
use std::time::Duration;
use time::OffsetDateTime;
use uuid::Uuid;

mod chain;
mod checks;
mod rows;

use rows::{
    CURRENT_MASTER, DECISION_COLUMNS, SortableTime, decision_from_row, master_from_row, sortable,
    token_from_row,
};

static MIGRATOR: Migrator = sqlx::migrate!("migrations/sqlite");

/// How long a connection waits for a lock before it reports busy.
const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

/// How often the background task checkpoints the WAL.
const CHECKPOINT_INTERVAL: Duration = Duration::from_secs(1);

pub struct SqliteStore {
    pool: SqlitePool,
    /// The checkpoint task, stopped with the store.
    checkpointer: tokio::task::JoinHandle<()>,
}

impl Drop for SqliteStore {
    fn drop(&mut self) {
        self.checkpointer.abort();
    }
}

/// PASSIVE checkpoints (they wait for no reader or writer) every
/// [`CHECKPOINT_INTERVAL`]; a failure is logged and retried at the next tick.
async fn checkpoint_periodically(pool: SqlitePool) {
    let mut ticks = tokio::time::interval(CHECKPOINT_INTERVAL);
    ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        ticks.tick().await;
        if let Err(e) = sqlx::query("PRAGMA wal_checkpoint(PASSIVE)")
            .execute(&pool)
            .await
        {
            tracing::warn!(error = %e, "WAL checkpoint failed; retrying at the next tick");
        }
    }
}

impl SqliteStore {
    /// Open (and create if missing) the database file a `sqlite:` URL names.
    pub async fn connect(database_url: &str) -> Result<Self, StoreError> {
        let options = SqliteConnectOptions::from_str(database_url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .busy_timeout(BUSY_TIMEOUT)
            .foreign_keys(true)
            .pragma("wal_autocheckpoint", "0");
        let pool = SqlitePoolOptions::new()
            .max_connections(8)
            .acquire_timeout(Duration::from_secs(5))
            .connect_with(options)
            .await?;
        let checkpointer = tokio::spawn(checkpoint_periodically(pool.clone()));
        Ok(Self { pool, checkpointer })
    }

    /// Start a write transaction that holds the write lock from its start.
    async fn write_tx(&self) -> Result<sqlx::Transaction<'static, sqlx::Sqlite>, StoreError> {
        Ok(self.pool.begin_with("BEGIN IMMEDIATE").await?)
    }
}

#[async_trait]
impl Store for SqliteStore {
    fn backend(&self) -> Backend {
        Backend::Sqlite
    }

    async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    async fn migrate(&self) -> Result<(), StoreError> {
        MIGRATOR.run(&self.pool).await?;
        Ok(())
    }

    async fn migration_state(&self) -> Result<MigrationState, StoreError> {
        let known = MIGRATOR.iter().map(|m| m.version).collect();
        let has_table: i64 = sqlx::query_scalar(
            "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = '_sqlx_migrations'",
        )
        .fetch_one(&self.pool)
        .await?;
        let applied = if has_table == 0 {
            Vec::new()
        } else {
            sqlx::query_scalar(
                "SELECT version FROM _sqlx_migrations WHERE success = 1 ORDER BY version",
            )
            .fetch_all(&self.pool)
            .await?
        };
        Ok(MigrationState { known, applied })
    }

    async fn insert_token(&self, token: &TokenRecord) -> Result<(), StoreError> {
        let mut tx = self.write_tx().await?;
        sqlx::query(
            "INSERT INTO api_tokens (id, name, role, token_hash, created_at, revoked_at) \
             VALUES (?, ?, ?, ?, ?, ?)",
        )
        .bind(token.id.to_string())
        .bind(&token.name)
        .bind(token.role.as_str())
        .bind(&token.token_hash)
        .bind(SortableTime(token.created_at))
        .bind(sortable(token.revoked_at))
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(())
    }

    async fn token_by_hash(&self, token_hash: &str) -> Result<Option<TokenRecord>, StoreError> {
        sqlx::query("SELECT * FROM api_tokens WHERE token_hash = ?")
            .bind(token_hash)
            .fetch_optional(&self.pool)
            .await?
            .map(|row| token_from_row(&row))
            .transpose()
    }

    async fn list_tokens(&self) -> Result<Vec<TokenRecord>, StoreError> {
        sqlx::query("SELECT * FROM api_tokens ORDER BY created_at, id")
            .fetch_all(&self.pool)
            .await?
            .iter()
            .map(token_from_row)
            .collect()
    }

    async fn revoke_token(&self, id: Uuid, at: OffsetDateTime) -> Result<bool, StoreError> {
        let mut tx = self.write_tx().await?;
        let done =
            sqlx::query("UPDATE api_tokens SET revoked_at = ? WHERE id = ? AND revoked_at IS NULL")
                .bind(SortableTime(at))
                .bind(id.to_string())
                .execute(&mut *tx)
                .await?
                .rows_affected();
        tx.commit().await?;
        Ok(done == 1)
    }

    async fn put_master(&self, write: &MasterWrite<'_>) -> Result<MasterPut, StoreError> {
        let mut tx = self.write_tx().await?;
        let current = sqlx::query(CURRENT_MASTER)
            .bind(write.kind.as_str())
            .bind(write.id)
            .fetch_optional(&mut *tx)
            .await?
            .map(|row| master_from_row(&row))
            .transpose()?;
        check_precondition(current.as_ref(), write)?;
        if let Some(c) = current
            .as_ref()
            .filter(|c| c.content_hash == write.content_hash)
        {
            return Ok(MasterPut::Unchanged(c.clone()));
        }
        for section in write.section_ids {
            let owner: Option<String> = sqlx::query_scalar(
                "SELECT line_id FROM section_owner WHERE section_id = ? AND line_id <> ?",
            )
            .bind(section)
            .bind(write.id)
            .fetch_optional(&mut *tx)
            .await?;
            if let Some(owner) = owner {
                return Err(StoreError::Conflict(format!(
                    "section `{section}` belongs to line `{owner}`"
                )));
            }
        }
        let record = MasterRecord {
            id: write.id.to_string(),
            version: current.as_ref().map_or(1, |c| c.version + 1),
            content_hash: write.content_hash.to_string(),
            body: write.body.to_string(),
            created_at: write.created_at,
            created_by: write.created_by,
        };
        sqlx::query(
            "INSERT INTO master_data (kind, id, version, content_hash, body, created_at, created_by) \
             VALUES (?, ?, ?, ?, ?, ?, ?)",
        )
        .bind(write.kind.as_str())
        .bind(&record.id)
        .bind(record.version)
        .bind(&record.content_hash)
        .bind(&record.body)
        .bind(SortableTime(record.created_at))
        .bind(record.created_by.to_string())
        .execute(&mut *tx)
        .await?;
        if write.kind == MasterKind::Line {
            sqlx::query("DELETE FROM section_owner WHERE line_id = ?")
                .bind(write.id)
                .execute(&mut *tx)
                .await?;
            for section in write.section_ids {
                sqlx::query("INSERT INTO section_owner (section_id, line_id) VALUES (?, ?)")
                    .bind(section)
                    .bind(write.id)
                    .execute(&mut *tx)
                    .await?;
            }
        }
        tx.commit().await?;
        Ok(match current {
            None => MasterPut::Created(record),
            Some(_) => MasterPut::Updated(record),
        })
    }

    async fn current_master(
        &self,
        kind: MasterKind,
        id: &str,
    ) -> Result<Option<MasterRecord>, StoreError> {
        sqlx::query(CURRENT_MASTER)
            .bind(kind.as_str())
            .bind(id)
            .fetch_optional(&self.pool)
            .await?
            .map(|row| master_from_row(&row))
            .transpose()
    }

    async fn master_by_hash(
        &self,
        kind: MasterKind,
        id: &str,
        content_hash: &str,
    ) -> Result<Option<MasterRecord>, StoreError> {
        sqlx::query(
            "SELECT id, version, content_hash, body, created_at, created_by FROM master_data \
             WHERE kind = ? AND id = ? AND content_hash = ? ORDER BY version DESC LIMIT 1",
        )
        .bind(kind.as_str())
        .bind(id)
        .bind(content_hash)
        .fetch_optional(&self.pool)
        .await?
        .map(|row| master_from_row(&row))
        .transpose()
    }

    async fn list_current_master(&self, kind: MasterKind) -> Result<Vec<MasterRecord>, StoreError> {
        sqlx::query(
            "SELECT m.id, m.version, m.content_hash, m.body, m.created_at, m.created_by \
             FROM master_data m \
             JOIN (SELECT id, MAX(version) AS version FROM master_data WHERE kind = ? GROUP BY id) latest \
               ON latest.id = m.id AND latest.version = m.version \
             WHERE m.kind = ? ORDER BY m.id",
        )
        .bind(kind.as_str())
        .bind(kind.as_str())
        .fetch_all(&self.pool)
        .await?
        .iter()
        .map(master_from_row)
        .collect()
    }

    async fn current_master_versions(&self) -> Result<Vec<MasterVersion>, StoreError> {
        let rows = sqlx::query(
            "SELECT m.kind, m.id, m.version, m.content_hash FROM master_data m \
             JOIN (SELECT kind, id, MAX(version) AS version FROM master_data GROUP BY kind, id) latest \
               ON latest.kind = m.kind AND latest.id = m.id AND latest.version = m.version",
        )
        .fetch_all(&self.pool)
        .await?;
        let versions = rows
            .iter()
            .map(|row| {
                Ok(MasterVersion {
                    kind: MasterKind::parse(&row.try_get::<String, _>("kind")?)?,
                    id: row.try_get("id")?,
                    version: row.try_get("version")?,
                    content_hash: row.try_get("content_hash")?,
                })
            })
            .collect::<Result<Vec<_>, StoreError>>()?;
        Ok(sorted(versions))
    }

    async fn section_line(&self, section_id: &SectionId) -> Result<Option<LineId>, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT line_id FROM section_owner WHERE section_id = ?")
                .bind(section_id)
                .fetch_optional(&self.pool)
                .await?,
        )
    }

    async fn append_decisions(
        &self,
        records: &[crate::audit::DecisionRecord],
        receipt: Option<&TrackReceipt>,
    ) -> Result<Vec<StoredDecision>, StoreError> {
        let prepared = prepare_decisions(records);
        // BEGIN IMMEDIATE: the write lock serialises appends.
        let mut tx = self.write_tx().await?;
        if let Some(r) = receipt {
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
        let stored = chain::insert_chained(&mut tx, prepared).await?;
        tx.commit().await?;
        Ok(stored)
    }

    async fn append_lost_decisions(
        &self,
        records: &[crate::audit::DecisionRecord],
    ) -> Result<Vec<StoredDecision>, StoreError> {
        let prepared = prepare_decisions(records);
        let mut tx = self.write_tx().await?;
        let stored = chain::append_lost(&mut tx, records, prepared).await?;
        tx.commit().await?;
        Ok(stored)
    }

    async fn unseen_vortices(
        &self,
        seen_before: OffsetDateTime,
        at: OffsetDateTime,
    ) -> Result<Vec<UnseenVortex>, StoreError> {
        let rows: Vec<(RadarId, VortexId, OffsetDateTime)> =
            sqlx::query_as(sqlx::AssertSqlSafe(format!(
                "SELECT t.radar_id, t.vortex_id, t.observed_at FROM \
                 (SELECT radar_id, vortex_id, MAX(observed_at) AS observed_at FROM vortex_tracks \
                  GROUP BY radar_id, vortex_id) t \
                 WHERE t.observed_at < ?1 AND EXISTS (SELECT 1 FROM decisions d \
                   WHERE d.radar_id = t.radar_id AND d.vortex_id = t.vortex_id \
                   AND d.observed_at = t.observed_at AND {}) \
                 ORDER BY t.radar_id, t.vortex_id",
                in_force_sql("?2")
            )))
            .bind(SortableTime(seen_before))
            .bind(SortableTime(at))
            .fetch_all(&self.pool)
            .await?;
        Ok(rows
            .into_iter()
            .map(|(radar_id, vortex_id, newest_scan)| UnseenVortex {
                radar_id,
                vortex_id,
                newest_scan,
            })
            .collect())
    }

    async fn scan_decisions(
        &self,
        radar_id: &RadarId,
        vortex_id: &VortexId,
        observed_at: OffsetDateTime,
    ) -> Result<Vec<StoredDecision>, StoreError> {
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE radar_id = ? AND vortex_id = ? \
             AND observed_at = ? ORDER BY seq"
        )))
        .bind(radar_id)
        .bind(vortex_id)
        .bind(SortableTime(observed_at))
        .fetch_all(&self.pool)
        .await?
        .iter()
        .map(decision_from_row)
        .collect()
    }

    async fn track_receipt(
        &self,
        radar_id: &RadarId,
        vortex_id: &VortexId,
        observed_at: OffsetDateTime,
    ) -> Result<Option<TrackReceipt>, StoreError> {
        let row = sqlx::query(
            "SELECT * FROM vortex_tracks WHERE radar_id = ? AND vortex_id = ? AND observed_at = ?",
        )
        .bind(radar_id)
        .bind(vortex_id)
        .bind(SortableTime(observed_at))
        .fetch_optional(&self.pool)
        .await?;
        row.map(|row| {
            Ok(TrackReceipt {
                radar_id: row.try_get("radar_id")?,
                vortex_id: row.try_get("vortex_id")?,
                observed_at: row.try_get("observed_at")?,
                body_hash: row.try_get("body_hash")?,
                body: row.try_get("body")?,
                response: row.try_get("response")?,
                received_at: row.try_get("received_at")?,
            })
        })
        .transpose()
    }

    async fn decision(&self, id: Uuid) -> Result<Option<StoredDecision>, StoreError> {
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE id = ?"
        )))
        .bind(id.to_string())
        .fetch_optional(&self.pool)
        .await?
        .map(|row| decision_from_row(&row))
        .transpose()
    }

    async fn decisions_after(
        &self,
        after: i64,
        limit: i64,
    ) -> Result<Vec<StoredDecision>, StoreError> {
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE seq > ? ORDER BY seq LIMIT ?"
        )))
        .bind(after)
        .bind(limit)
        .fetch_all(&self.pool)
        .await?
        .iter()
        .map(decision_from_row)
        .collect()
    }

    async fn newest_scan(
        &self,
        radar_id: &RadarId,
        vortex_id: &VortexId,
        observed_by: Option<OffsetDateTime>,
        received_by: Option<OffsetDateTime>,
    ) -> Result<Option<OffsetDateTime>, StoreError> {
        Ok(sqlx::query_scalar(
            "SELECT MAX(observed_at) FROM vortex_tracks WHERE radar_id = ? AND vortex_id = ? \
             AND observed_at <= COALESCE(?, observed_at) AND received_at <= COALESCE(?, received_at)",
        )
        .bind(radar_id)
        .bind(vortex_id)
        .bind(sortable(observed_by))
        .bind(sortable(received_by))
        .fetch_one(&self.pool)
        .await?)
    }

    async fn section_decisions_covering(
        &self,
        section_id: &SectionId,
        at: OffsetDateTime,
    ) -> Result<Vec<StoredDecision>, StoreError> {
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE section_id = ? \
             AND kind IN ('recommendation', 'escalation') AND window_start <= ? \
             AND (window_end IS NULL OR window_end > ?) ORDER BY seq"
        )))
        .bind(section_id)
        .bind(SortableTime(at))
        .bind(SortableTime(at))
        .fetch_all(&self.pool)
        .await?
        .iter()
        .map(decision_from_row)
        .collect()
    }

    async fn release_of(&self, decision_id: Uuid) -> Result<Option<StoredDecision>, StoreError> {
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'release' AND amends = ? ORDER BY seq LIMIT 1"
        )))
        .bind(decision_id.to_string())
        .fetch_optional(&self.pool)
        .await?
        .map(|row| decision_from_row(&row))
        .transpose()
    }

    async fn releases_of(&self, decision_ids: &[Uuid]) -> Result<Vec<StoredDecision>, StoreError> {
        if decision_ids.is_empty() {
            return Ok(Vec::new());
        }
        let mut q = sqlx::QueryBuilder::<sqlx::Sqlite>::new(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'release' AND amends IN ("
        ));
        let mut ids = q.separated(", ");
        for id in decision_ids {
            ids.push_bind(id.to_string());
        }
        q.push(") ORDER BY seq");
        q.build()
            .fetch_all(&self.pool)
            .await?
            .iter()
            .map(decision_from_row)
            .collect()
    }

    async fn list_decisions(
        &self,
        filter: &DecisionFilter,
        after: i64,
        limit: i64,
    ) -> Result<Vec<StoredDecision>, StoreError> {
        let mut q = sqlx::QueryBuilder::<sqlx::Sqlite>::new(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE seq > "
        ));
        q.push_bind(after);
        for (column, value) in [
            ("section_id", filter.section_id.as_ref().map(|v| v.as_str())),
            ("line_id", filter.line_id.as_ref().map(|v| v.as_str())),
            ("radar_id", filter.radar_id.as_ref().map(|v| v.as_str())),
            ("vortex_id", filter.vortex_id.as_ref().map(|v| v.as_str())),
            ("recommendation", filter.recommendation.map(|v| v.as_str())),
        ] {
            if let Some(v) = value {
                q.push(format!(" AND {column} = ")).push_bind(v.to_string());
            }
        }
        if let Some(from) = filter.from {
            q.push(" AND created_at >= ").push_bind(SortableTime(from));
        }
        if let Some(to) = filter.to {
            q.push(" AND created_at < ").push_bind(SortableTime(to));
        }
        q.push(" ORDER BY seq LIMIT ").push_bind(limit);
        q.build()
            .fetch_all(&self.pool)
            .await?
            .iter()
            .map(decision_from_row)
            .collect()
    }

    async fn put_dynamic_check(&self, row: &DynamicCheckRow) -> Result<(), StoreError> {
        sqlx::query(
            "INSERT INTO dynamic_checks (id, radar_id, vortex_id, observed_at, state, created_at, updated_at, deadline, report) \
             VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?) \
             ON CONFLICT (id) DO UPDATE SET state = excluded.state, updated_at = excluded.updated_at, report = excluded.report",
        )
        .bind(row.id.to_string())
        .bind(&row.radar_id)
        .bind(&row.vortex_id)
        .bind(SortableTime(row.observed_at))
        .bind(row.state.as_str())
        .bind(SortableTime(row.created_at))
        .bind(SortableTime(row.updated_at))
        .bind(SortableTime(row.deadline))
        .bind(&row.report)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    async fn dynamic_check(&self, id: Uuid) -> Result<Option<DynamicCheckRow>, StoreError> {
        let row = sqlx::query("SELECT * FROM dynamic_checks WHERE id = ?")
            .bind(id.to_string())
            .fetch_optional(&self.pool)
            .await?;
        row.map(|row| checks::check_from_row(&row)).transpose()
    }

    async fn overdue_dynamic_checks(
        &self,
        deadline_before: OffsetDateTime,
    ) -> Result<Vec<DynamicCheckRow>, StoreError> {
        checks::overdue(&self.pool, deadline_before).await
    }

    async fn claim_dynamic_check(
        &self,
        row: &DynamicCheckRow,
        seen_updated_at: OffsetDateTime,
    ) -> Result<bool, StoreError> {
        checks::claim(&self.pool, row, seen_updated_at).await
    }

    async fn close(&self) {
        self.pool.close().await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With automatic checkpoints off, only the background task moves the
    /// WAL into the database file: the file grows within a few intervals of
    /// a write, and the WAL is left with nothing to copy.
    #[tokio::test]
    async fn the_wal_is_checkpointed_in_the_background() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.db");
        let store = SqliteStore::connect(&format!("sqlite://{}", path.display()))
            .await
            .unwrap();
        sqlx::query("CREATE TABLE blob (b TEXT)")
            .execute(&store.pool)
            .await
            .unwrap();
        let before = std::fs::metadata(&path).unwrap().len();
        sqlx::query("INSERT INTO blob VALUES (?)")
            .bind("x".repeat(1 << 20))
            .execute(&store.pool)
            .await
            .unwrap();
        let mut grown = false;
        for _ in 0..50 {
            tokio::time::sleep(CHECKPOINT_INTERVAL / 10).await;
            if std::fs::metadata(&path).unwrap().len() > before + (1 << 19) {
                grown = true;
                break;
            }
        }
        assert!(grown, "the database file did not receive the WAL's pages");
        let (_, log, checkpointed): (i64, i64, i64) =
            sqlx::query_as("PRAGMA wal_checkpoint(PASSIVE)")
                .fetch_one(&store.pool)
                .await
                .unwrap();
        assert_eq!(log, checkpointed);
    }
}
