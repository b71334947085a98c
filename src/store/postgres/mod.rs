//! The PostgreSQL store: the production database, shared by several service
//! instances behind a load balancer.
//!
//! Durability (issue 13, `docs/storage.md`): every connection sets
//! `synchronous_commit = on`, so a commit returns only after its WAL record
//! is flushed to disk on the server (and on synchronous standbys, as the
//! server configures them): a recommendation the service returned survives
//! a power cut (`operations.md` §5). That holds only while the server runs
//! with `fsync = on` (and `full_page_writes = on`), which a client cannot
//! set: the store logs an error at connect when the server says otherwise.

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
    DECISION_KINDS, HEARTBEAT_KEPT, check_precondition, decisions_of, master_entry,
    prepare_decisions, prepare_entry, sorted, unseen_vortices_sql, verified_masters,
    verified_receipt,
};
use async_trait::async_trait;
use sqlx::Row;
use sqlx::migrate::Migrator;
use time::OffsetDateTime;
use uuid::Uuid;

mod chain;
mod checks;
mod durability;
mod event_store;
mod events;
mod handle;
mod listener;
mod radar;
mod risk_runs;
mod rows;
mod status;

use rows::{current_master_on, token_from_row};

use chain::{
    DECISION_COLUMNS, decision_from_row, entry_from_row, lock_chain, master_from_row,
    receipt_from_row,
};

pub use handle::PostgresStore;

static MIGRATOR: Migrator = sqlx::migrate!("migrations/postgres");

#[async_trait]
impl Store for PostgresStore {
    fn backend(&self) -> Backend {
        Backend::Postgres
    }

    async fn ping(&self) -> Result<(), StoreError> {
        sqlx::query("SELECT 1").execute(&self.pool).await?;
        Ok(())
    }

    async fn write_probe(&self) -> Result<(), StoreError> {
        let now = OffsetDateTime::now_utc();
        let mut tx = self.pool.begin().await?;
        sqlx::query(
            "INSERT INTO store_heartbeat (instance_id, beat_at) VALUES ($1, $2) \
             ON CONFLICT (instance_id) DO UPDATE SET beat_at = excluded.beat_at",
        )
        .bind(self.instance_id)
        .bind(now)
        .execute(&mut *tx)
        .await?;
        sqlx::query("DELETE FROM store_heartbeat WHERE beat_at < $1")
            .bind(now - HEARTBEAT_KEPT)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }

    async fn migrate(&self) -> Result<(), StoreError> {
        // sqlx takes an advisory lock, so instances starting together migrate once.
        MIGRATOR.run(&self.pool).await?;
        let mut tx = self.pool.begin().await?;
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
        let has_table: bool =
            sqlx::query_scalar("SELECT to_regclass('_sqlx_migrations') IS NOT NULL")
                .fetch_one(&self.pool)
                .await?;
        let applied = if has_table {
            sqlx::query_scalar(
                "SELECT version FROM _sqlx_migrations WHERE success ORDER BY version",
            )
            .fetch_all(&self.pool)
            .await?
        } else {
            Vec::new()
        };
        Ok(MigrationState { known, applied })
    }

    async fn insert_token(&self, token: &TokenRecord) -> Result<(), StoreError> {
        sqlx::query(
            "INSERT INTO api_tokens (id, name, role, token_hash, created_at, revoked_at) \
             VALUES ($1, $2, $3, $4, $5, $6)",
        )
        .bind(token.id)
        .bind(&token.name)
        .bind(token.role.as_str())
        .bind(&token.token_hash)
        .bind(token.created_at)
        .bind(token.revoked_at)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    async fn token_by_hash(&self, token_hash: &str) -> Result<Option<TokenRecord>, StoreError> {
        sqlx::query("SELECT * FROM api_tokens WHERE token_hash = $1")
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
        let done = sqlx::query(
            "UPDATE api_tokens SET revoked_at = $1 WHERE id = $2 AND revoked_at IS NULL",
        )
        .bind(at)
        .bind(id)
        .execute(&self.pool)
        .await?
        .rows_affected();
        Ok(done == 1)
    }

    async fn put_master(&self, write: &MasterWrite<'_>) -> Result<MasterPut, StoreError> {
        let mut tx = self.pool.begin().await?;
        // Serialise writers of one document across instances.
        sqlx::query("SELECT pg_advisory_xact_lock(hashtext($1))")
            .bind(format!("master:{}:{}", write.kind.as_str(), write.id))
            .execute(&mut *tx)
            .await?;
        let current = current_master_on(&mut tx, write.kind, write.id).await?;
        check_precondition(current.as_ref(), write)?;
        if let Some(c) = current
            .as_ref()
            .filter(|c| c.content_hash == write.content_hash)
        {
            return Ok(MasterPut::Unchanged(c.clone()));
        }
        let taken: Option<(String, String)> = sqlx::query_as(
            "SELECT section_id, line_id FROM section_owner WHERE section_id = ANY($1) AND line_id <> $2 LIMIT 1",
        )
        .bind(write.section_ids)
        .bind(write.id)
        .fetch_optional(&mut *tx)
        .await?;
        if let Some((section, owner)) = taken {
            return Err(StoreError::Conflict(format!(
                "section `{section}` belongs to line `{owner}`"
            )));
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
             VALUES ($1, $2, $3, $4, $5, $6, $7)",
        )
        .bind(write.kind.as_str())
        .bind(&record.id)
        .bind(i32::try_from(record.version).map_err(|e| StoreError::Internal(e.to_string()))?)
        .bind(&record.content_hash)
        .bind(&record.body)
        .bind(record.created_at)
        .bind(record.created_by)
        .execute(&mut *tx)
        .await?;
        lock_chain(&mut tx).await?;
        chain::append_entries(
            &mut tx,
            vec![prepare_entry(&master_entry(write, record.version))],
        )
        .await?;
        if write.kind == MasterKind::Line {
            sqlx::query("DELETE FROM section_owner WHERE line_id = $1")
                .bind(write.id)
                .execute(&mut *tx)
                .await?;
            sqlx::query(
                "INSERT INTO section_owner (section_id, line_id) SELECT unnest($1::text[]), $2",
            )
            .bind(write.section_ids)
            .bind(write.id)
            .execute(&mut *tx)
            .await?;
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
        let mut conn = self.pool.acquire().await?;
        current_master_on(&mut conn, kind, id).await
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
             WHERE kind = $1 AND id = $2 AND content_hash = $3 ORDER BY version DESC LIMIT 1",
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
            "SELECT DISTINCT ON (id) id, version, content_hash, body, created_at, created_by \
             FROM master_data WHERE kind = $1 ORDER BY id, version DESC",
        )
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
            "SELECT DISTINCT ON (kind, id) kind, id, version, content_hash \
             FROM master_data ORDER BY kind, id, version DESC",
        )
        .fetch_all(&self.pool)
        .await?;
        let versions = rows
            .iter()
            .map(|row| {
                Ok(MasterVersion {
                    kind: MasterKind::parse(&row.try_get::<String, _>("kind")?)?,
                    id: row.try_get("id")?,
                    version: row.try_get::<i32, _>("version")?.into(),
                    content_hash: row.try_get("content_hash")?,
                })
            })
            .collect::<Result<Vec<_>, StoreError>>()?;
        Ok(sorted(versions))
    }

    async fn section_line(&self, section_id: &SectionId) -> Result<Option<LineId>, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT line_id FROM section_owner WHERE section_id = $1")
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
        let mut tx = self.pool.begin().await?;
        lock_chain(&mut tx).await?;
        if let Some((r, _)) = track {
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
        let stored = chain::append_entries(&mut tx, prepared).await?;
        tx.commit().await?;
        decisions_of(stored, records.len())
    }

    async fn append_lost_decisions(
        &self,
        records: &[crate::audit::DecisionRecord],
    ) -> Result<Vec<StoredDecision>, StoreError> {
        let prepared = prepare_decisions(records);
        let mut tx = self.pool.begin().await?;
        chain::lock_chain(&mut tx).await?;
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
            sqlx::query_as(sqlx::AssertSqlSafe(unseen_vortices_sql("$1", "$2")))
                .bind(seen_before)
                .bind(at)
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
             AND radar_id = $1 AND vortex_id = $2 AND observed_at = $3 ORDER BY seq"
        )))
        .bind(radar_id)
        .bind(vortex_id)
        .bind(observed_at)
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
            "SELECT * FROM vortex_tracks WHERE radar_id = $1 AND vortex_id = $2 AND observed_at = $3",
        )
        .bind(radar_id)
        .bind(vortex_id)
        .bind(observed_at)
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
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE id = $1 AND kind IN {DECISION_KINDS}"
        )))
        .bind(id)
        .fetch_optional(&self.pool)
        .await?
        .map(|row| decision_from_row(&row))
        .transpose()
    }

    async fn entries_after(&self, after: i64, limit: i64) -> Result<Vec<StoredEntry>, StoreError> {
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE seq > $1 ORDER BY seq LIMIT $2"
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
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE section_id = $1 \
             AND kind IN ('recommendation', 'escalation') AND window_start <= $2 \
             AND (window_end IS NULL OR window_end > $2) ORDER BY seq"
        )))
        .bind(section_id)
        .bind(at)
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
            sqlx::query_scalar("SELECT COALESCE(MAX(seq), 0)::BIGINT FROM decisions")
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
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'release' AND amends = $1 ORDER BY seq LIMIT 1"
        )))
        .bind(decision_id)
        .fetch_optional(&self.pool)
        .await?
        .map(|row| decision_from_row(&row))
        .transpose()
    }

    async fn releases_of(&self, decision_ids: &[Uuid]) -> Result<Vec<StoredDecision>, StoreError> {
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "SELECT {DECISION_COLUMNS} FROM decisions WHERE kind = 'release' AND amends = ANY($1) ORDER BY seq"
        )))
        .bind(decision_ids)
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
        let mut q = sqlx::QueryBuilder::<sqlx::Postgres>::new(format!(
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
            q.push(" AND created_at >= ").push_bind(from);
        }
        if let Some(to) = filter.to {
            q.push(" AND created_at < ").push_bind(to);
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
        checks::advance(&self.pool, row, from, event).await
    }

    async fn renew_dynamic_check_lease(
        &self,
        id: Uuid,
        until: OffsetDateTime,
    ) -> Result<bool, StoreError> {
        checks::renew(&self.pool, id, until).await
    }

    async fn dynamic_check(&self, id: Uuid) -> Result<Option<DynamicCheckRow>, StoreError> {
        let row = sqlx::query("SELECT * FROM dynamic_checks WHERE id = $1")
            .bind(id)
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
            "SELECT * FROM dynamic_checks WHERE radar_id = $1 AND vortex_id = $2 AND observed_at = $3 \
             ORDER BY created_at DESC, id LIMIT 1",
        )
        .bind(radar_id)
        .bind(vortex_id)
        .bind(observed_at)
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
        checks::claim(&self.pool, row, seen, event).await
    }

    async fn append_escalation(
        &self,
        record: &crate::audit::DecisionRecord,
        check_id: Uuid,
        at: OffsetDateTime,
    ) -> Result<Option<StoredDecision>, StoreError> {
        checks::append_escalation(&self.pool, record, check_id, at).await
    }

    async fn close(&self) {
        self.listener.stop();
        self.pool.close().await;
    }
}

crate::store::subscription_sql::subscription_store_impl!(handle::PostgresStore);
