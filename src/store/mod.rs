//! Storage: one [`Store`] trait, one implementation per backend.
//!
//! SQLite (embedded default, one service instance) and PostgreSQL (production,
//! several instances behind a load balancer) are chosen by the URL scheme.
//! Each backend keeps its own SQL and its own migration folder
//! (`migrations/sqlite/`, `migrations/postgres/`), which hold the same versions.

mod postgres;
mod sqlite;

pub use postgres::PostgresStore;
pub use sqlite::SqliteStore;

use crate::access::Role;
use async_trait::async_trait;
use serde::Serialize;
use std::sync::Arc;
use time::OffsetDateTime;
use uuid::Uuid;

/// Why a storage operation failed.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database cannot be reached or refused the operation for a
    /// transient reason; the caller may retry.
    #[error("database unavailable: {0}")]
    Unavailable(String),
    /// The write conflicts with stored data (unique key, stale version).
    #[error("conflict: {0}")]
    Conflict(String),
    /// The client's `If-Match` does not name the current version.
    #[error("precondition failed: {0}")]
    PreconditionFailed(String),
    /// The resource exists and the client sent no `If-Match`.
    #[error("precondition required: {0}")]
    PreconditionRequired(String),
    /// Anything else: a bug or corrupt data.
    #[error("storage error: {0}")]
    Internal(String),
}

impl From<sqlx::Error> for StoreError {
    fn from(e: sqlx::Error) -> Self {
        match &e {
            sqlx::Error::Database(db) if db.is_unique_violation() => {
                StoreError::Conflict(db.message().to_string())
            }
            sqlx::Error::Io(_)
            | sqlx::Error::PoolTimedOut
            | sqlx::Error::PoolClosed
            | sqlx::Error::WorkerCrashed
            | sqlx::Error::Tls(_)
            | sqlx::Error::Protocol(_) => StoreError::Unavailable(e.to_string()),
            sqlx::Error::Database(db) => StoreError::Unavailable(db.message().to_string()),
            _ => StoreError::Internal(e.to_string()),
        }
    }
}

impl From<sqlx::migrate::MigrateError> for StoreError {
    fn from(e: sqlx::migrate::MigrateError) -> Self {
        StoreError::Internal(format!("migration failed: {e}"))
    }
}

/// The database backend behind a store.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    Sqlite,
    Postgres,
}

/// A stored API token (its hash, never the token itself).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TokenRecord {
    pub id: Uuid,
    pub name: String,
    pub role: Role,
    #[serde(skip)]
    pub token_hash: String,
    #[serde(with = "time::serde::rfc3339")]
    pub created_at: OffsetDateTime,
    #[serde(with = "time::serde::rfc3339::option")]
    pub revoked_at: Option<OffsetDateTime>,
}

/// The kinds of master data (`operations.md` §1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MasterKind {
    Line,
    RollingStock,
}

impl MasterKind {
    pub fn as_str(self) -> &'static str {
        match self {
            MasterKind::Line => "line",
            MasterKind::RollingStock => "rolling_stock",
        }
    }

    /// The kind a stored `kind` column names.
    pub fn parse(stored: &str) -> Result<MasterKind, StoreError> {
        match stored {
            "line" => Ok(MasterKind::Line),
            "rolling_stock" => Ok(MasterKind::RollingStock),
            other => Err(StoreError::Internal(format!(
                "unknown stored master-data kind `{other}`"
            ))),
        }
    }
}

/// Which version of a master-data document is current, without its body.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct MasterVersion {
    pub kind: MasterKind,
    pub id: String,
    pub version: i64,
    /// SHA-256 of the version's canonical JSON.
    pub content_hash: String,
}

/// Sort versions by kind, then id (bytewise), then version: the order
/// [`Store::current_master_versions`] promises, whatever the database's
/// collation.
fn sorted(mut versions: Vec<MasterVersion>) -> Vec<MasterVersion> {
    versions.sort();
    versions
}

/// One stored version of a master-data document.
#[derive(Debug, Clone, PartialEq)]
pub struct MasterRecord {
    pub id: String,
    /// 1 for the first version, then +1 per change.
    pub version: i64,
    /// SHA-256 of `body`.
    pub content_hash: String,
    /// The document as RFC 8785 canonical JSON.
    pub body: String,
    pub created_at: OffsetDateTime,
    /// Token id of the administrator who wrote it.
    pub created_by: Uuid,
}

/// A new version to store.
#[derive(Debug, Clone)]
pub struct MasterWrite<'a> {
    pub kind: MasterKind,
    pub id: &'a str,
    /// RFC 8785 canonical JSON of the validated document.
    pub body: &'a str,
    pub content_hash: &'a str,
    /// The current version's hash the client read (`If-Match`), or None
    /// when it believes the document does not exist yet.
    pub expected_hash: Option<&'a str>,
    /// For a line: the ids of its sections (each may belong to one line only).
    pub section_ids: &'a [String],
    pub created_at: OffsetDateTime,
    pub created_by: Uuid,
}

/// What a master-data write did.
#[derive(Debug, Clone, PartialEq)]
pub enum MasterPut {
    Created(MasterRecord),
    Updated(MasterRecord),
    /// The document equals the current version: nothing was written.
    Unchanged(MasterRecord),
}

impl MasterPut {
    pub fn record(&self) -> &MasterRecord {
        match self {
            MasterPut::Created(r) | MasterPut::Updated(r) | MasterPut::Unchanged(r) => r,
        }
    }
}

/// Check a write's precondition against the current version (`If-Match`
/// semantics: updating an existing document needs its current hash).
fn check_precondition(
    current: Option<&MasterRecord>,
    write: &MasterWrite<'_>,
) -> Result<(), StoreError> {
    match (current, write.expected_hash) {
        (None, None) => Ok(()),
        (None, Some(_)) => Err(StoreError::PreconditionFailed(format!(
            "{} `{}` does not exist",
            write.kind.as_str(),
            write.id
        ))),
        (Some(c), None) => Err(StoreError::PreconditionRequired(format!(
            "{} `{}` exists (version {}): send If-Match with its ETag",
            write.kind.as_str(),
            write.id,
            c.version
        ))),
        (Some(c), Some(e)) if c.content_hash == e => Ok(()),
        (Some(c), Some(_)) => Err(StoreError::PreconditionFailed(format!(
            "{} `{}` has changed: the current version is {}",
            write.kind.as_str(),
            write.id,
            c.version
        ))),
    }
}

/// Filters of the decision list; every given field must match.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DecisionFilter {
    pub section_id: Option<String>,
    pub line_id: Option<String>,
    pub radar_id: Option<String>,
    pub vortex_id: Option<String>,
    /// STOP, RESTRICT, CONTINUE or RELEASE.
    pub recommendation: Option<String>,
    /// Decisions created at or after this time.
    pub from: Option<OffsetDateTime>,
    /// Decisions created before this time.
    pub to: Option<OffsetDateTime>,
}

/// A received vortex track and the response returned for it (idempotent
/// retries return `response`).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackReceipt {
    pub radar_id: String,
    pub vortex_id: String,
    pub observed_at: OffsetDateTime,
    /// SHA-256 of `body`.
    pub body_hash: String,
    /// Canonical JSON of the track as received.
    pub body: String,
    /// JSON of the response returned.
    pub response: String,
    pub received_at: OffsetDateTime,
}

/// The state of one track's dynamic check (`dynamic_checks` table).
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicCheckRow {
    pub id: Uuid,
    pub radar_id: String,
    pub vortex_id: String,
    pub observed_at: OffsetDateTime,
    /// `queued`, `running`, `done`, `refused` or `failed`.
    pub state: String,
    pub created_at: OffsetDateTime,
    pub updated_at: OffsetDateTime,
    /// A check not done by then was abandoned.
    pub deadline: OffsetDateTime,
    /// JSON of the report so far.
    pub report: String,
}

/// A decision ready to append: its index and the canonical form of its record.
struct PreparedDecision {
    index: crate::audit::DecisionIndex,
    canonical: String,
}

/// Index and canonical JSON of each record, in parallel (rayon): the
/// records of one track are hundreds of kilobytes of JSON.
fn prepare_decisions(records: &[serde_json::Value]) -> Result<Vec<PreparedDecision>, StoreError> {
    use rayon::prelude::*;
    records
        .par_iter()
        .map(|record| {
            Ok(PreparedDecision {
                index: crate::audit::DecisionIndex::from_record(record)
                    .map_err(|e| StoreError::Internal(e.to_string()))?,
                canonical: crate::canonical::canonical_value(record),
            })
        })
        .collect()
}

/// Rows per INSERT statement when appending decisions (17 parameters a
/// row, well inside both databases' limits on bound parameters).
const APPEND_BATCH: usize = 100;

/// Link `prepared` onto the chain after its last link `last` (seq, hash;
/// None for an empty chain): each decision gets the next seq and the hash
/// of its link over the previous one.
fn link_decisions(
    prepared: Vec<PreparedDecision>,
    last: Option<(i64, String)>,
) -> Vec<crate::audit::StoredDecision> {
    let (mut seq, mut prev) = last.unwrap_or((0, crate::audit::GENESIS_HASH.to_string()));
    prepared
        .into_iter()
        .map(|d| {
            seq += 1;
            let hash = crate::audit::link_hash_canonical(seq, &prev, &d.canonical);
            crate::audit::StoredDecision {
                seq,
                index: d.index,
                record: d.canonical,
                prev_hash: std::mem::replace(&mut prev, hash.clone()),
                hash,
            }
        })
        .collect()
}

/// The state of the schema, for readiness and `migrate`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MigrationState {
    /// Versions shipped in this binary.
    pub known: Vec<i64>,
    /// Versions applied successfully in the database.
    pub applied: Vec<i64>,
}

impl MigrationState {
    /// Shipped versions not yet applied.
    pub fn pending(&self) -> Vec<i64> {
        self.known
            .iter()
            .copied()
            .filter(|v| !self.applied.contains(v))
            .collect()
    }

    /// Applied versions this binary does not know (a newer binary migrated).
    pub fn unknown(&self) -> Vec<i64> {
        self.applied
            .iter()
            .copied()
            .filter(|v| !self.known.contains(v))
            .collect()
    }

    /// True when the schema is exactly the one this binary expects.
    pub fn is_current(&self) -> bool {
        self.pending().is_empty() && self.unknown().is_empty()
    }
}

/// Everything the service keeps.
#[async_trait]
pub trait Store: Send + Sync + 'static {
    /// Which backend this is.
    fn backend(&self) -> Backend;

    /// A round trip to the database.
    async fn ping(&self) -> Result<(), StoreError>;

    /// Apply the shipped migrations that are not yet applied.
    async fn migrate(&self) -> Result<(), StoreError>;

    /// Which migrations are shipped and which applied.
    async fn migration_state(&self) -> Result<MigrationState, StoreError>;

    /// Store a new token record.
    async fn insert_token(&self, token: &TokenRecord) -> Result<(), StoreError>;

    /// The token with this hash, revoked or not.
    async fn token_by_hash(&self, token_hash: &str) -> Result<Option<TokenRecord>, StoreError>;

    /// All tokens, oldest first.
    async fn list_tokens(&self) -> Result<Vec<TokenRecord>, StoreError>;

    /// Revoke a token; false when there is no such unrevoked token.
    async fn revoke_token(&self, id: Uuid, at: OffsetDateTime) -> Result<bool, StoreError>;

    /// Store a new version of a master-data document, atomically with its
    /// precondition check and (for a line) its section ownership.
    async fn put_master(&self, write: &MasterWrite<'_>) -> Result<MasterPut, StoreError>;

    /// The current version of a document.
    async fn current_master(
        &self,
        kind: MasterKind,
        id: &str,
    ) -> Result<Option<MasterRecord>, StoreError>;

    /// A version of a document by its content hash.
    async fn master_by_hash(
        &self,
        kind: MasterKind,
        id: &str,
        content_hash: &str,
    ) -> Result<Option<MasterRecord>, StoreError>;

    /// The current version of every document of a kind, by id.
    async fn list_current_master(&self, kind: MasterKind) -> Result<Vec<MasterRecord>, StoreError>;

    /// The current version of every document of every kind, without the
    /// bodies, sorted by kind, then id: one small query, to tell whether a
    /// network parsed earlier is still the current master data.
    async fn current_master_versions(&self) -> Result<Vec<MasterVersion>, StoreError>;

    /// The line that owns a section now.
    async fn section_line(&self, section_id: &str) -> Result<Option<String>, StoreError>;

    /// Append decision records to the audit chain, in order, and (for a
    /// track) its receipt, in one transaction serialised against every
    /// other append. All or nothing.
    async fn append_decisions(
        &self,
        records: &[serde_json::Value],
        receipt: Option<&TrackReceipt>,
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// The stored receipt of a track identity.
    async fn track_receipt(
        &self,
        radar_id: &str,
        vortex_id: &str,
        observed_at: OffsetDateTime,
    ) -> Result<Option<TrackReceipt>, StoreError>;

    /// A decision by id.
    async fn decision(&self, id: Uuid) -> Result<Option<crate::audit::StoredDecision>, StoreError>;

    /// Up to `limit` decisions with seq > `after`, in chain order.
    async fn decisions_after(
        &self,
        after: i64,
        limit: i64,
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// The newest observation time stored for a vortex, observed at or
    /// before `observed_by` and received at or before `received_by` (None:
    /// no bound).
    async fn newest_scan(
        &self,
        radar_id: &str,
        vortex_id: &str,
        observed_by: Option<OffsetDateTime>,
        received_by: Option<OffsetDateTime>,
    ) -> Result<Option<OffsetDateTime>, StoreError>;

    /// Recommendations and escalations for a section whose window covers `at`
    /// (window_start ≤ at < window_end), in chain order.
    async fn section_decisions_covering(
        &self,
        section_id: &str,
        at: OffsetDateTime,
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// The release of a decision, if any.
    async fn release_of(
        &self,
        decision_id: Uuid,
    ) -> Result<Option<crate::audit::StoredDecision>, StoreError>;

    /// The releases of any of `decision_ids`, in chain order (so the first
    /// for a decision is what [`Store::release_of`] returns).
    async fn releases_of(
        &self,
        decision_ids: &[Uuid],
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// Up to `limit` decisions matching `filter` with seq > `after`, in chain order.
    async fn list_decisions(
        &self,
        filter: &DecisionFilter,
        after: i64,
        limit: i64,
    ) -> Result<Vec<crate::audit::StoredDecision>, StoreError>;

    /// Insert a dynamic check, or replace the stored state of one with the same id.
    async fn put_dynamic_check(&self, row: &DynamicCheckRow) -> Result<(), StoreError>;

    /// A dynamic check by id.
    async fn dynamic_check(&self, id: Uuid) -> Result<Option<DynamicCheckRow>, StoreError>;

    /// Close the pool; later calls fail as unavailable.
    async fn close(&self);
}

/// Open the store a database URL names (`sqlite:…` or `postgres:…`).
pub async fn connect(database_url: &str) -> Result<Arc<dyn Store>, StoreError> {
    match scheme(database_url) {
        Some("sqlite") => Ok(Arc::new(SqliteStore::connect(database_url).await?)),
        Some("postgres" | "postgresql") => {
            Ok(Arc::new(PostgresStore::connect(database_url).await?))
        }
        _ => Err(StoreError::Internal(format!(
            "unsupported database URL scheme in `{}`: use sqlite:PATH or postgres://…",
            redact_url(database_url)
        ))),
    }
}

fn scheme(url: &str) -> Option<&str> {
    url.split_once(':').map(|(s, _)| s)
}

/// A database URL with its password replaced by `***`, for logs.
pub fn redact_url(database_url: &str) -> String {
    match url::Url::parse(database_url) {
        Ok(mut u) if u.password().is_some() => {
            let _ = u.set_password(Some("***"));
            u.to_string()
        }
        _ => database_url.to_string(),
    }
}

/// A new token record for `name` with `role`, and the token to show once.
pub fn new_token(name: &str, role: Role) -> (TokenRecord, String) {
    let token = crate::access::generate_token();
    let record = TokenRecord {
        id: Uuid::new_v4(),
        name: name.to_string(),
        role,
        token_hash: crate::access::hash_token(&token),
        created_at: now_utc_millis(),
        revoked_at: None,
    };
    (record, token)
}

/// The current UTC time truncated to milliseconds (both backends keep that
/// precision losslessly).
pub fn now_utc_millis() -> OffsetDateTime {
    let now = OffsetDateTime::now_utc();
    now.replace_nanosecond(now.nanosecond() / 1_000_000 * 1_000_000)
        .unwrap_or(now)
}

fn parse_role(stored: &str) -> Result<Role, StoreError> {
    Role::parse(stored)
        .ok_or_else(|| StoreError::Internal(format!("unknown stored role `{stored}`")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn redacts_passwords_only() {
        assert_eq!(
            redact_url("postgres://u:secret@h:5432/db"),
            "postgres://u:***@h:5432/db"
        );
        assert_eq!(redact_url("sqlite:./x.db"), "sqlite:./x.db");
        assert_eq!(redact_url("postgres://u@h/db"), "postgres://u@h/db");
    }

    #[test]
    fn migration_state_pending_and_unknown() {
        let s = MigrationState {
            known: vec![1, 2, 3],
            applied: vec![1, 4],
        };
        assert_eq!(s.pending(), vec![2, 3]);
        assert_eq!(s.unknown(), vec![4]);
        assert!(!s.is_current());
    }
}
