//! Stored tornado risk runs (`risk_runs`, both backends; issue 19): a job
//! row written when a run is asked for, claimed by one instance through a
//! lease, its progress renewed with the lease, its result written once.
//! Every change after the insert is a compare-and-set (on the state, and on
//! the owner holding the lease), so of instances racing on one database one
//! wins, and a final state never changes (a trigger refuses it as well).

use crate::store::model::StoreError;
use async_trait::async_trait;
use time::OffsetDateTime;
use uuid::Uuid;

/// Where a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RiskRunState {
    Queued,
    Running,
    Done,
    Failed,
}

impl RiskRunState {
    pub fn as_str(self) -> &'static str {
        match self {
            RiskRunState::Queued => "queued",
            RiskRunState::Running => "running",
            RiskRunState::Done => "done",
            RiskRunState::Failed => "failed",
        }
    }

    pub fn parse(s: &str) -> Result<Self, StoreError> {
        match s {
            "queued" => Ok(RiskRunState::Queued),
            "running" => Ok(RiskRunState::Running),
            "done" => Ok(RiskRunState::Done),
            "failed" => Ok(RiskRunState::Failed),
            other => Err(StoreError::Internal(format!(
                "stored risk run state `{other}`"
            ))),
        }
    }
}

/// One run as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct RiskRunRow {
    pub id: Uuid,
    pub state: RiskRunState,
    /// The run's inputs, canonical JSON (`service::risk_runs::RiskRunInputs`).
    pub inputs: String,
    pub tornadoes: i64,
    pub tornadoes_done: i64,
    /// The instance holding the lease (while running).
    pub owner: Option<String>,
    pub lease_until: Option<OffsetDateTime>,
    /// How many times an instance claimed it.
    pub attempts: i32,
    /// The `RiskResult` as JSON, when done.
    pub result: Option<String>,
    /// The per-section CSV, when done.
    pub sections_csv: Option<String>,
    /// Why it failed.
    pub error: Option<String>,
    /// The token that asked for it.
    pub created_by: Uuid,
    pub created_at: OffsetDateTime,
    pub updated_at: OffsetDateTime,
}

/// How a run ends: `Done` with its result and CSV, or `Failed` with a reason.
#[derive(Debug, Clone, PartialEq)]
pub enum RiskRunEnd {
    Done {
        result: String,
        sections_csv: String,
    },
    Failed {
        error: String,
    },
}

/// The store's part for risk runs; every [`crate::store::Store`] is one.
#[async_trait]
pub trait RiskRuns: Send + Sync {
    /// Store a new (queued) run.
    async fn insert_risk_run(&self, row: &RiskRunRow) -> Result<(), StoreError>;

    /// The run with this id.
    async fn risk_run(&self, id: Uuid) -> Result<Option<RiskRunRow>, StoreError>;

    /// Claim the oldest run that is queued, or running with its lease
    /// ended before `now`, for `owner` until `until` (state running,
    /// attempts + 1); None when there is none. Atomic: of instances
    /// claiming at once, each run goes to one.
    async fn claim_risk_run(
        &self,
        owner: &str,
        now: OffsetDateTime,
        until: OffsetDateTime,
    ) -> Result<Option<RiskRunRow>, StoreError>;

    /// Renew `owner`'s lease of run `id` to `until` and record its
    /// progress; false when the run is no longer `owner`'s running run.
    async fn renew_risk_run(
        &self,
        id: Uuid,
        owner: &str,
        tornadoes_done: i64,
        until: OffsetDateTime,
    ) -> Result<bool, StoreError>;

    /// End `owner`'s running run `id`; false when it is no longer
    /// `owner`'s (another instance took it over), and then nothing changes.
    async fn finish_risk_run(
        &self,
        id: Uuid,
        owner: &str,
        end: &RiskRunEnd,
        at: OffsetDateTime,
    ) -> Result<bool, StoreError>;
}

/// The columns an end sets: (state, result, CSV, error).
pub(super) fn end_columns(
    end: &RiskRunEnd,
) -> (RiskRunState, Option<&str>, Option<&str>, Option<&str>) {
    match end {
        RiskRunEnd::Done {
            result,
            sections_csv,
        } => (
            RiskRunState::Done,
            Some(result.as_str()),
            Some(sections_csv.as_str()),
            None,
        ),
        RiskRunEnd::Failed { error } => (RiskRunState::Failed, None, None, Some(error.as_str())),
    }
}
