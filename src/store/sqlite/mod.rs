//! The SQLite store: the embedded default, for one service instance.
//!
//! Journal and durability (issue 13; the trade-off is in
//! `docs/storage.md`):
//!
//! - **Rollback journal in TRUNCATE mode, no memory mapping.** WAL mode
//!   keeps its index in the `-shm` file, which SQLite maps into memory; a
//!   storage fault on that mapping (the file made immutable, truncated, or
//!   its disk gone) is a SIGBUS that kills the process instead of an error.
//!   A rollback journal uses no shared memory, and `mmap_size = 0` keeps
//!   the database file itself unmapped, so every storage fault is an error
//!   the caller sees (a 503), never a signal. Other processes (the CLI's
//!   `audit verify`, an auditor's `sqlite3`) can still open the file while
//!   the server runs, which `locking_mode = EXCLUSIVE` would forbid.
//! - **`synchronous = FULL`**: the journal is synced before the database is
//!   written and the database before the commit (the journal's truncation,
//!   itself synced in TRUNCATE mode) is reported, so a transaction whose
//!   commit returned survives a power cut (`operations.md` §5: a returned
//!   recommendation is stored).
//!
//! A busy timeout, foreign keys on, `recursive_triggers = ON` (a replacing
//! INSERT fires the DELETE triggers that keep tables append-only; the schema
//! refuses it on its own as well), and every write in `BEGIN IMMEDIATE` so
//! that it takes the write lock at its start instead of failing halfway
//! (a deferred write that finds another writer committing gets `SQLITE_BUSY`
//! at once, without waiting). SQLite serves one process well; several
//! instances must share PostgreSQL.

use crate::audit::entry::TrackEntry;
use crate::audit::{ChainEntry, StoredDecision, StoredEntry};
use crate::ids::{LineId, RadarId, SectionId, VortexId};
use crate::store::contract::Store;
use crate::store::model::{
    Backend, CoverageCheck, DecisionFilter, DynamicCheckRow, DynamicCheckState, MasterKind,
    MasterPut, MasterRecord, MasterVersion, MasterWrite, MigrationState, ReceiptKey, StatusRow,
    StoreError, TokenRecord, TrackReceipt, UnseenVortex,
};
use crate::store::shared::{
    DECISION_KINDS, HEARTBEAT_KEPT, decisions_of, prepare_decisions, prepare_entry, sorted,
    unseen_vortices_sql, verified_masters, verified_receipt,
};
use async_trait::async_trait;
use sqlx::Row;
use sqlx::migrate::Migrator;
use time::OffsetDateTime;
use uuid::Uuid;

mod chain;
mod checks;
mod event_store;
mod events;
mod handle;
mod master;
mod radar;
mod risk_runs;
mod rows;
mod status;

use rows::{
    DECISION_COLUMNS, SortableTime, decision_from_row, entry_from_row, master_from_row,
    receipt_from_row, sortable, token_from_row,
};

pub use handle::SqliteStore;

static MIGRATOR: Migrator = sqlx::migrate!("migrations/sqlite");

#[async_trait]
impl Store for SqliteStore {
    fn backend(&self) -> Backend {
        Backend::Sqlite
    }

    async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    async fn write_probe(&self) -> Result<(), StoreError> {
        let now = OffsetDateTime::now_utc();
        let mut tx = self.write_tx().await?;
        sqlx::query(
            "INSERT INTO store_heartbeat (instance_id, beat_at) VALUES (?, ?) \
             ON CONFLICT (instance_id) DO UPDATE SET beat_at = excluded.beat_at",
        )
        .bind(self.instance_id.to_string())
        .bind(SortableTime(now))
        .execute(&mut *tx)
        .await?;
        sqlx::query("DELETE FROM store_heartbeat WHERE beat_at < ?")
            .bind(SortableTime(now - HEARTBEAT_KEPT))
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }

    async fn migrate(&self) -> Result<(), StoreError> {
        MIGRATOR.run(&self.pool).await?;
        let mut tx = self.write_tx().await?;
        let attested = chain::backfill(&mut tx).await? + chain::backfill_products(&mut tx).await?;
        status::backfill_displays(&mut tx).await?;
        tx.commit().await?;
        if attested > 0 {
            tracing::warn!(
                entries = attested,
                "brought receipts, master-data versions and radar products stored before they were chain entries under the audit chain, as found now"
            );
        }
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
        let put = master::put_on(&mut tx, write).await?;
        tx.commit().await?;
        Ok(put)
    }

    async fn current_master(
        &self,
        kind: MasterKind,
        id: &str,
    ) -> Result<Option<MasterRecord>, StoreError> {
        let mut conn = self.pool.acquire().await?;
        chain::current_master_on(&mut conn, kind, id).await
    }

    async fn master_by_hash(
        &self,
        kind: MasterKind,
        id: &str,
        content_hash: &str,
    ) -> Result<Option<MasterRecord>, StoreError> {
        let mut conn = self.pool.acquire().await?;
        let Some(record) = sqlx::query(
            "SELECT id, version, content_hash, body, created_at, created_by FROM master_data \
             WHERE kind = ? AND id = ? AND content_hash = ? ORDER BY version DESC LIMIT 1",
        )
        .bind(kind.as_str())
        .bind(id)
        .bind(content_hash)
        .fetch_optional(&mut *conn)
        .await?
        .map(|row| master_from_row(&row))
        .transpose()?
        else {
            return Ok(None);
        };
        chain::checked_master(&mut conn, kind, record)
            .await
            .map(Some)
    }

    async fn list_current_master(&self, kind: MasterKind) -> Result<Vec<MasterRecord>, StoreError> {
        let mut conn = self.pool.acquire().await?;
        let records = sqlx::query(
            "SELECT m.id, m.version, m.content_hash, m.body, m.created_at, m.created_by \
             FROM master_data m \
             JOIN (SELECT id, MAX(version) AS version FROM master_data WHERE kind = ? GROUP BY id) latest \
               ON latest.id = m.id AND latest.version = m.version \
             WHERE m.kind = ? ORDER BY m.id",
        )
        .bind(kind.as_str())
        .bind(kind.as_str())
        .fetch_all(&mut *conn)
        .await?
        .iter()
        .map(master_from_row)
        .collect::<Result<Vec<_>, _>>()?;
        let entries = chain::master_entries(
            &mut conn,
            kind,
            records.iter().map(|r| (r.id.as_str(), r.version)),
        )
        .await?;
        verified_masters(kind, records, entries)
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
        track: Option<(&TrackReceipt, &TrackEntry)>,
    ) -> Result<Vec<StoredDecision>, StoreError> {
        let mut prepared = prepare_decisions(records);
        if let Some((_, entry)) = track {
            prepared.push(prepare_entry(&ChainEntry::Track(entry.clone())));
        }
        // BEGIN IMMEDIATE: the write lock serialises appends.
        let mut tx = self.write_tx().await?;
        if let Some((r, _)) = track {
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
        let stored = chain::append_entries(&mut tx, prepared).await?;
        tx.commit().await?;
        self.wakeups.bump();
        decisions_of(stored, records.len())
    }

    async fn append_lost_decisions(
        &self,
        records: &[crate::audit::DecisionRecord],
    ) -> Result<Vec<StoredDecision>, StoreError> {
        let prepared = prepare_decisions(records);
        let mut tx = self.write_tx().await?;
        let stored = chain::append_lost(&mut tx, records, prepared).await?;
        tx.commit().await?;
        self.wakeups.bump();
        Ok(stored)
    }

    async fn unseen_vortices(
        &self,
        seen_before: OffsetDateTime,
        at: OffsetDateTime,
    ) -> Result<Vec<UnseenVortex>, StoreError> {
        let rows: Vec<(RadarId, VortexId, OffsetDateTime)> =
            sqlx::query_as(sqlx::AssertSqlSafe(unseen_vortices_sql("?1", "?2")))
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
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind IN {DECISION_KINDS} \
             AND radar_id = ? AND vortex_id = ? AND observed_at = ? ORDER BY seq"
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
        let mut conn = self.pool.acquire().await?;
        let Some(receipt) = sqlx::query(
            "SELECT * FROM vortex_tracks WHERE radar_id = ? AND vortex_id = ? AND observed_at = ?",
        )
        .bind(radar_id)
        .bind(vortex_id)
        .bind(SortableTime(observed_at))
        .fetch_optional(&mut *conn)
        .await?
        .map(|row| receipt_from_row(&row))
        .transpose()?
        else {
            return Ok(None);
        };
        let entry = chain::track_entry(&mut conn, &receipt).await?;
        verified_receipt(receipt, entry).map(Some)
    }

    async fn check_receipts(
        &self,
        after: Option<&ReceiptKey>,
        limit: i64,
    ) -> Result<CoverageCheck, StoreError> {
        let mut conn = self.pool.acquire().await?;
        chain::check_receipts(&mut conn, after, limit).await
    }

    async fn check_master_versions(&self) -> Result<CoverageCheck, StoreError> {
        let mut conn = self.pool.acquire().await?;
        chain::check_master_versions(&mut conn).await
    }

    async fn decision(&self, id: Uuid) -> Result<Option<StoredDecision>, StoreError> {
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE id = ? AND kind IN {DECISION_KINDS}"
        )))
        .bind(id.to_string())
        .fetch_optional(&self.pool)
        .await?
        .map(|row| decision_from_row(&row))
        .transpose()
    }

    async fn entries_after(&self, after: i64, limit: i64) -> Result<Vec<StoredEntry>, StoreError> {
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE seq > ? ORDER BY seq LIMIT ?"
        )))
        .bind(after)
        .bind(limit)
        .fetch_all(&self.pool)
        .await?
        .iter()
        .map(entry_from_row)
        .collect()
    }

    async fn chain_hashes(&self, after: i64, up_to: i64) -> Result<Vec<(i64, String)>, StoreError> {
        chain::hashes(&self.pool, after, up_to).await
    }

    async fn newest_scan(
        &self,
        radar_id: &RadarId,
        vortex_id: &VortexId,
        observed_by: Option<OffsetDateTime>,
        received_by: Option<OffsetDateTime>,
    ) -> Result<Option<OffsetDateTime>, StoreError> {
        let mut conn = self.pool.acquire().await?;
        chain::newest_scan(&mut conn, radar_id, vortex_id, observed_by, received_by).await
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

    async fn status_rows(
        &self,
        sections: &[SectionId],
        from: OffsetDateTime,
    ) -> Result<Vec<StatusRow>, StoreError> {
        status::status_rows(&self.pool, sections, from).await
    }

    async fn chain_head(&self) -> Result<i64, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT COALESCE(MAX(seq), 0) FROM decisions")
                .fetch_one(&self.pool)
                .await?,
        )
    }

    async fn status_displays(
        &self,
        after: i64,
        up_to: i64,
    ) -> Result<Vec<(i64, String, String)>, StoreError> {
        status::status_displays(&self.pool, after, up_to).await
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
            .persistent(false)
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
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind IN {DECISION_KINDS} AND seq > "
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

    async fn insert_dynamic_check(&self, row: &DynamicCheckRow) -> Result<(), StoreError> {
        checks::insert(&self.pool, row).await
    }

    async fn advance_dynamic_check(
        &self,
        row: &DynamicCheckRow,
        from: DynamicCheckState,
        event: Option<&crate::store::event_model::NewEvent>,
    ) -> Result<bool, StoreError> {
        let stored = checks::advance(&self.pool, row, from, event).await?;
        if stored && event.is_some() {
            self.wakeups.bump();
        }
        Ok(stored)
    }

    async fn renew_dynamic_check_lease(
        &self,
        id: Uuid,
        until: OffsetDateTime,
    ) -> Result<bool, StoreError> {
        checks::renew(&self.pool, id, until).await
    }

    async fn dynamic_check(&self, id: Uuid) -> Result<Option<DynamicCheckRow>, StoreError> {
        let row = sqlx::query("SELECT * FROM dynamic_checks WHERE id = ?")
            .bind(id.to_string())
            .fetch_optional(&self.pool)
            .await?;
        row.map(|row| checks::check_from_row(&row)).transpose()
    }

    async fn dynamic_check_of_track(
        &self,
        radar_id: &RadarId,
        vortex_id: &VortexId,
        observed_at: OffsetDateTime,
    ) -> Result<Option<DynamicCheckRow>, StoreError> {
        let row = sqlx::query(
            "SELECT * FROM dynamic_checks WHERE radar_id = ? AND vortex_id = ? AND observed_at = ? \
             ORDER BY created_at DESC, id LIMIT 1",
        )
        .bind(radar_id)
        .bind(vortex_id)
        .bind(rows::SortableTime(observed_at))
        .fetch_optional(&self.pool)
        .await?;
        row.map(|row| checks::check_from_row(&row)).transpose()
    }

    async fn overdue_dynamic_checks(
        &self,
        deadline_before: OffsetDateTime,
        lease_before: OffsetDateTime,
    ) -> Result<Vec<DynamicCheckRow>, StoreError> {
        checks::overdue(&self.pool, deadline_before, lease_before).await
    }

    async fn claim_dynamic_check(
        &self,
        row: &DynamicCheckRow,
        seen: &DynamicCheckRow,
        event: Option<&crate::store::event_model::NewEvent>,
    ) -> Result<bool, StoreError> {
        let claimed = checks::claim(&self.pool, row, seen, event).await?;
        if claimed && event.is_some() {
            self.wakeups.bump();
        }
        Ok(claimed)
    }

    async fn append_escalation(
        &self,
        record: &crate::audit::DecisionRecord,
        check_id: Uuid,
        at: OffsetDateTime,
    ) -> Result<Option<StoredDecision>, StoreError> {
        let stored = checks::append_escalation(&self.pool, record, check_id, at).await;
        self.wakeups.bump();
        stored
    }

    async fn close(&self) {
        self.pool.close().await;
    }
}

crate::store::subscription_sql::subscription_store_impl!(handle::SqliteStore);
