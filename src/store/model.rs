//! What the store keeps and returns: tokens, master-data versions, track
//! receipts, dynamic checks, decision filters, and why an operation failed.

use crate::access::Role;
use crate::ids::{LineId, RadarId, SectionId, VortexId};
use serde::Serialize;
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
    /// Stored data differs from what the audit chain covers (a receipt or a
    /// master-data version changed, or an entry that does not hash to its
    /// link): it is not served.
    #[error("stored data does not match the audit chain: {0}")]
    Integrity(String),
}

/// What the schema's BEFORE INSERT triggers of append-only tables say when
/// the key of a new row is already stored (`migrations/sqlite/
/// 20261218000001_append_only_closed.sql`): a conflict, as a unique
/// violation is.
const KEY_ALREADY_STORED: &str = "the key is already stored";

impl From<sqlx::Error> for StoreError {
    fn from(e: sqlx::Error) -> Self {
        match &e {
            sqlx::Error::Database(db)
                if db.is_unique_violation() || db.message().ends_with(KEY_ALREADY_STORED) =>
            {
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

/// Filters of the decision list; every given field must match.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DecisionFilter {
    pub section_id: Option<SectionId>,
    pub line_id: Option<LineId>,
    pub radar_id: Option<RadarId>,
    pub vortex_id: Option<VortexId>,
    pub recommendation: Option<crate::audit::VerdictName>,
    /// Decisions created at or after this time.
    pub from: Option<OffsetDateTime>,
    /// Decisions created before this time.
    pub to: Option<OffsetDateTime>,
}

/// A received vortex track and the response returned for it (idempotent
/// retries return `response`).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackReceipt {
    pub radar_id: RadarId,
    pub vortex_id: VortexId,
    pub observed_at: OffsetDateTime,
    /// SHA-256 of `body`.
    pub body_hash: String,
    /// Canonical JSON of the track as received.
    pub body: String,
    /// JSON of the response returned.
    pub response: String,
    pub received_at: OffsetDateTime,
}

/// A release as a status needs it: its id and when it was made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReleaseFact {
    pub id: Uuid,
    pub created_at: OffsetDateTime,
}

/// A recommendation or escalation whose window covers a time, with the
/// facts its status depends on, as [`crate::store::Store::status_rows`]
/// reads them from the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct StatusRow {
    pub seq: i64,
    /// The chain entry's indexed columns.
    pub index: crate::audit::DecisionIndex,
    /// The earliest observation time among the track entries of its vortex
    /// newer than its own (it is superseded from then on).
    pub superseded_from: Option<OffsetDateTime>,
    /// The newest observation time among the track entries of its vortex.
    pub newest_scan: Option<OffsetDateTime>,
    /// Its first release, in chain order.
    pub release: Option<ReleaseFact>,
    /// For an escalation, the first release of the decision it amends.
    pub amended_release: Option<ReleaseFact>,
    /// Its `status_display` row ([`crate::audit::record::StatusDisplay`]
    /// as JSON) when one with its chain hash is stored.
    pub display: Option<String>,
}

/// A vortex unseen since its newest scan whose decisions are still in
/// force ([`crate::store::Store::unseen_vortices`]).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct UnseenVortex {
    pub radar_id: RadarId,
    pub vortex_id: VortexId,
    /// The observation time of its newest scan.
    pub newest_scan: OffsetDateTime,
}

/// The identity of a stored receipt: where a page of receipts ends.
#[derive(Debug, Clone, PartialEq)]
pub struct ReceiptKey {
    pub radar_id: RadarId,
    pub vortex_id: VortexId,
    pub observed_at: OffsetDateTime,
}

/// What checking stored receipts or master-data versions against their
/// chain entries found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CoverageCheck {
    /// How many stored rows were checked.
    pub checked: u64,
    /// The last receipt checked (None: no more, or master data).
    pub last: Option<ReceiptKey>,
    /// Each row that differs from its entry, or entry without its row, named.
    pub faults: Vec<String>,
}

/// Where a dynamic check is (`dynamic_checks.state`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum DynamicCheckState {
    /// Registered, waiting for a slot.
    Queued,
    Running,
    /// Every section was checked (or the budget ran out: see the report).
    Done,
    /// Not run: the instance's runner was full.
    Refused,
    /// Ended without a result for every section: see the report's error.
    Failed,
}

impl DynamicCheckState {
    pub const ALL: [DynamicCheckState; 5] = [
        DynamicCheckState::Queued,
        DynamicCheckState::Running,
        DynamicCheckState::Done,
        DynamicCheckState::Refused,
        DynamicCheckState::Failed,
    ];

    /// The stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            DynamicCheckState::Queued => "queued",
            DynamicCheckState::Running => "running",
            DynamicCheckState::Done => "done",
            DynamicCheckState::Refused => "refused",
            DynamicCheckState::Failed => "failed",
        }
    }

    /// The state a stored name denotes.
    pub fn parse(stored: &str) -> Result<Self, StoreError> {
        DynamicCheckState::ALL
            .into_iter()
            .find(|s| s.as_str() == stored)
            .ok_or_else(|| StoreError::Internal(format!("unknown dynamic check state `{stored}`")))
    }

    /// Neither queued nor running: the check will not change any more.
    pub fn is_final(self) -> bool {
        !matches!(self, DynamicCheckState::Queued | DynamicCheckState::Running)
    }

    /// Whether a check may go from `self` to `next`: queued → running,
    /// refused or failed; running → running (progress), done or failed; a
    /// final state never changes.
    pub fn may_become(self, next: DynamicCheckState) -> bool {
        use DynamicCheckState::*;
        matches!(
            (self, next),
            (Queued, Running | Refused | Failed) | (Running, Running | Done | Failed)
        )
    }
}

/// The state of one track's dynamic check (`dynamic_checks` table).
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicCheckRow {
    pub id: Uuid,
    pub radar_id: RadarId,
    pub vortex_id: VortexId,
    pub observed_at: OffsetDateTime,
    pub state: DynamicCheckState,
    pub created_at: OffsetDateTime,
    pub updated_at: OffsetDateTime,
    /// A check not done by then was abandoned.
    pub deadline: OffsetDateTime,
    /// Renewed by the instance running the check while it is queued or
    /// running; a check not final when its lease ran out was abandoned.
    /// None for a check stored before leases (the deadline alone counts).
    pub lease_until: Option<OffsetDateTime>,
    /// JSON of the report so far.
    pub report: String,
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
