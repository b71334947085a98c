//! Tornado risk runs over HTTP (issue 19, `docs/risk.md`): a use case that
//! records a run's inputs and queues it, one that reads its state, progress
//! and result, and a worker on every instance that claims queued runs
//! through the database (a lease: several instances on one PostgreSQL never
//! run one twice, and a dead instance's run is taken over) and computes
//! them off the async runtime with the pure [`crate::risk`] module.
//!
//! - [`inputs`]: the request and the recorded inputs;
//! - [`settings`]: `serve --risk-…` and the SPC record, read once;
//! - [`run`]: the computation from recorded inputs (the CLI's calls);
//! - [`worker`]: claiming, the lease, progress, the result.

pub mod inputs;
pub mod run;
pub mod settings;
pub mod worker;

pub use inputs::{
    BoxRegion, MAX_TORNADOES, MIN_TORNADOES, RecordVersion, RegionRequest, RiskRunInputs,
    RiskRunRequest, TrafficRequest,
};

use crate::access::Role;
use crate::ops::line::Line;
use crate::risk::tally::RiskResult;
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::network::data_version;
use crate::store::{RiskRunRow, RiskRunState, now_utc_millis};
use serde::Serialize;
use utoipa::ToSchema;
use uuid::Uuid;

/// Who may ask for a run: administrators, who keep the lines it reads; a
/// run holds a core for up to a minute, so no operational role may queue one.
const MAY_RUN: &[Role] = &[Role::Admin];
/// Who may read runs: administrators and auditors (a run's inputs are what
/// reproduces it).
const MAY_READ: &[Role] = &[Role::Admin, Role::Auditor];

/// Where a run is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    Queued,
    Running,
    Done,
    Failed,
}

/// A run's state, progress and, when done, its result.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RiskRunView {
    pub id: Uuid,
    pub state: RunState,
    pub tornadoes: u64,
    /// Tornadoes simulated so far (as of the last lease renewal).
    pub tornadoes_done: u64,
    /// `tornadoes_done / tornadoes`.
    pub progress: f64,
    /// How many times an instance claimed it (more than one: taken over).
    pub attempts: i32,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub created_at: time::OffsetDateTime,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub updated_at: time::OffsetDateTime,
    pub inputs: RiskRunInputs,
    /// Per section and for the line, with 95 % intervals (state done).
    #[schema(value_type = Option<RiskResult>)]
    pub result: Option<serde_json::Value>,
    /// The per-section CSV (state done).
    pub sections_csv: Option<String>,
    /// Why it failed (state failed).
    pub error: Option<String>,
}

impl Service {
    /// Record and queue a risk run (administrators): the line, its rolling
    /// stock and the record are read and the run prepared (so that what
    /// cannot run is refused now, naming the field); the computation is
    /// left to the worker that claims it.
    pub async fn submit_risk_run(
        &self,
        actor: &Actor,
        request: RiskRunRequest,
    ) -> Result<RiskRunView, ServiceError> {
        actor.require(MAY_RUN)?;
        request.check(self.risk.settings.risk_max_tornadoes)?;
        let record = self.risk.record().await?;
        let line = self.line(actor, &request.line_id).await?;
        let mut stock = Vec::new();
        for id in rolling_stock_ids(&line.document) {
            stock.push(self.rolling_stock(actor, &id).await?);
        }
        let inputs = RiskRunInputs {
            config: request.risk_config(),
            decisions: (*self.config).clone(),
            record: RecordVersion {
                file: self.risk.settings.risk_record.display().to_string(),
                sha256: record.sha256.clone(),
            },
            line: data_version(&line.record),
            rolling_stock: stock.iter().map(|v| data_version(&v.record)).collect(),
            product_version: env!("CARGO_PKG_VERSION").into(),
            request,
        };
        let checked = inputs.clone();
        let documents = stock.into_iter().map(|v| v.document).collect();
        crate::service::pool::blocking(move || {
            run::with_run(&checked, &record.records, line.document, documents, |_| ())
        })
        .await?
        .map_err(|e| ServiceError::Invalid(vec![e]))?;
        let now = now_utc_millis();
        let row = RiskRunRow {
            id: Uuid::new_v4(),
            state: RiskRunState::Queued,
            inputs: crate::canonical::canonical_json(&inputs).map_err(ServiceError::internal)?,
            tornadoes: i64::try_from(inputs.request.tornadoes).map_err(ServiceError::internal)?,
            tornadoes_done: 0,
            owner: None,
            lease_until: None,
            attempts: 0,
            result: None,
            sections_csv: None,
            error: None,
            created_by: actor.token_id,
            created_at: now,
            updated_at: now,
        };
        self.store.insert_risk_run(&row).await?;
        self.risk.wake.notify_one();
        tracing::info!(run = %row.id, tornadoes = row.tornadoes, "risk run queued");
        view_of(row)
    }

    /// A run's state, progress and result (administrators, auditors).
    pub async fn risk_run(&self, actor: &Actor, id: Uuid) -> Result<RiskRunView, ServiceError> {
        actor.require(MAY_READ)?;
        view_of(self.stored_run(id).await?)
    }

    /// A done run's per-section CSV (administrators, auditors); a run not
    /// done yet is a conflict.
    pub async fn risk_run_csv(&self, actor: &Actor, id: Uuid) -> Result<String, ServiceError> {
        actor.require(MAY_READ)?;
        let row = self.stored_run(id).await?;
        row.sections_csv.ok_or_else(|| {
            ServiceError::Conflict(format!(
                "risk run {id} is {}: its CSV exists once it is done",
                row.state.as_str()
            ))
        })
    }

    async fn stored_run(&self, id: Uuid) -> Result<RiskRunRow, ServiceError> {
        self.store
            .risk_run(id)
            .await?
            .ok_or_else(|| ServiceError::NotFound(format!("no risk run {id}")))
    }
}

/// The rolling stock types a line names, each once, sorted.
fn rolling_stock_ids(line: &Line) -> Vec<String> {
    let ids: std::collections::BTreeSet<&String> = line
        .features
        .iter()
        .flat_map(|s| s.properties.rolling_stock.iter())
        .collect();
    ids.into_iter().cloned().collect()
}

/// The answer of a stored run.
fn view_of(row: RiskRunRow) -> Result<RiskRunView, ServiceError> {
    let inputs: RiskRunInputs = serde_json::from_str(&row.inputs)
        .map_err(|e| ServiceError::Internal(format!("risk run {}: inputs: {e}", row.id)))?;
    let result = row
        .result
        .as_deref()
        .map(serde_json::from_str)
        .transpose()
        .map_err(|e| ServiceError::Internal(format!("risk run {}: result: {e}", row.id)))?;
    let tornadoes = u64::try_from(row.tornadoes).unwrap_or(0);
    let done = u64::try_from(row.tornadoes_done).unwrap_or(0);
    Ok(RiskRunView {
        id: row.id,
        state: match row.state {
            RiskRunState::Queued => RunState::Queued,
            RiskRunState::Running => RunState::Running,
            RiskRunState::Done => RunState::Done,
            RiskRunState::Failed => RunState::Failed,
        },
        tornadoes,
        tornadoes_done: done,
        progress: done as f64 / tornadoes.max(1) as f64,
        attempts: row.attempts,
        created_at: row.created_at,
        updated_at: row.updated_at,
        inputs,
        result,
        sections_csv: row
            .sections_csv
            .as_ref()
            .map(|_| format!("/v1/risk/runs/{}/sections.csv", row.id)),
        error: row.error,
    })
}
