//! The dynamic check in the background (`operations.md` §3).
//!
//! Submitting a track stores and returns the quasi-static answer first;
//! when the track asks for the dynamic check (or the service is configured
//! to run it), a check is registered in `dynamic_checks` before the answer
//! and started after it. Checks are bounded: at most `dynamic_concurrency`
//! run at once, at most `dynamic_queue` more wait, and each has a
//! wall-clock budget of `dynamic_budget_s` from its registration. Every
//! escalation is appended to the decision chain as soon as its section is
//! done, as a decision of kind `escalation` that `amends` the quasi-static
//! one; the status of the section shows it from then on. [`Service::dynamic_check`]
//! reports the progress and every simulated case, escalating or not.
//!
//! - [`admission`]: how many checks run and wait on one instance.
//! - [`runner`]: the background task and its per-section loop.
//! - [`escalation`]: appending an escalation to the chain.
//! - [`lease`]: the lease the running instance renews while a check is live.
//! - [`interrupted`]: checks abandoned by a stopped instance, marked failed.
//!
//! Every change of a check is a compare-and-set on its stored state
//! ([`Store::advance_dynamic_check`]; queued → running → done | failed,
//! final states never change): once any instance has marked a check failed,
//! a late runner of it can store neither its progress, its end nor an
//! escalation ([`Store::append_escalation`]); it logs that and stops.

pub mod admission;
pub mod escalation;
pub mod interrupted;
pub mod lease;
pub mod runner;

use crate::access::Role;
use crate::audit::record::{DecisionRecord, Verdict, VerdictName};
use crate::ids::{RadarId, VortexId};
use crate::ops::assess::TrackAssessment;
use crate::ops::config::DecisionConfig;
use crate::ops::dynamic::SectionCheck;
use crate::ops::evaluate::Recommendation;
use crate::ops::track::VortexTrack;
use crate::service::actor::Actor;
use crate::service::app::Service;
use crate::service::error::ServiceError;
use crate::service::network::CachedNetwork;
use crate::store::{DynamicCheckRow, DynamicCheckState, Store, StoreError, now_utc_millis};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use time::{Duration, OffsetDateTime};
use utoipa::ToSchema;
use uuid::Uuid;

/// Where the answer to a track points for its dynamic check.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct DynamicCheckRef {
    pub id: Uuid,
    /// State when the answer was given (`queued`); poll `href` for progress.
    pub state: DynamicCheckState,
    pub href: String,
}

/// An escalation the check stored.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct EscalationRef {
    pub section_id: String,
    pub decision_id: Uuid,
    pub amends: Uuid,
    pub recommendation: VerdictName,
    pub speed_kmh: Option<f64>,
}

impl EscalationRef {
    /// The reference to escalation `decision_id` of `section_id`.
    pub fn new(section_id: &str, decision_id: Uuid, amends: Uuid, r: Recommendation) -> Self {
        let verdict = Verdict::Recommends(r);
        EscalationRef {
            section_id: section_id.to_string(),
            decision_id,
            amends,
            recommendation: verdict.name(),
            speed_kmh: verdict.speed_kmh(),
        }
    }
}

/// The stored report of one check.
#[derive(Debug, Clone, Default, Serialize, Deserialize, ToSchema)]
pub struct DynamicReport {
    /// Sections that need the check (CONTINUE or RESTRICT outside tunnels).
    pub sections_total: usize,
    /// Simulations run (equal cases are simulated once per track).
    pub simulations: usize,
    pub sections: Vec<SectionCheck>,
    pub escalations: Vec<EscalationRef>,
    /// Sections not reached (the budget ran out, or the check stopped).
    pub unchecked: Vec<String>,
    /// Why the check was refused or failed.
    pub error: Option<String>,
}

/// A dynamic check as the service shows it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct DynamicCheckView {
    pub id: Uuid,
    #[schema(value_type = String)]
    pub radar_id: RadarId,
    #[schema(value_type = String)]
    pub vortex_id: VortexId,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub observed_at: OffsetDateTime,
    pub state: DynamicCheckState,
    /// Still queued or running after its deadline: abandoned (for example
    /// by an instance that stopped); the quasi-static decisions stand.
    pub overdue: bool,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub created_at: OffsetDateTime,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub updated_at: OffsetDateTime,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub deadline: OffsetDateTime,
    #[serde(flatten)]
    pub report: DynamicReport,
}

/// A quasi-static decision of a track, as stored, that a check may amend.
pub struct StoredSection {
    pub record: DecisionRecord,
    /// Its chain hash.
    pub hash: String,
}

/// Everything one check needs, owned (it outlives the request).
pub struct CheckJob {
    pub row: DynamicCheckRow,
    pub track: VortexTrack,
    /// The network the quasi-static answer was assessed against.
    pub network: Arc<CachedNetwork>,
    pub assessment: TrackAssessment,
    pub stored: Vec<StoredSection>,
}

/// The row of a newly registered check.
pub fn register(
    track: &VortexTrack,
    config: &DecisionConfig,
    now: OffsetDateTime,
) -> DynamicCheckRow {
    DynamicCheckRow {
        id: Uuid::new_v4(),
        radar_id: track.radar_id.clone(),
        vortex_id: track.vortex_id.clone(),
        observed_at: track.observed_at,
        state: DynamicCheckState::Queued,
        created_at: now,
        updated_at: now,
        deadline: now + Duration::seconds_f64(config.dynamic_budget_s),
        lease_until: Some(now + Duration::seconds_f64(config.dynamic_lease_s)),
        report: report_json(&DynamicReport::default()),
    }
}

/// What the answer to a track says of its check.
pub fn reference(row: &DynamicCheckRow) -> DynamicCheckRef {
    DynamicCheckRef {
        id: row.id,
        state: row.state,
        href: format!("/v1/dynamic-checks/{}", row.id),
    }
}

/// What a check's `dynamic_check.*` event says of its `report`.
pub(crate) fn counts(report: &DynamicReport) -> crate::service::dynamic_events::CheckCounts {
    crate::service::dynamic_events::CheckCounts {
        checked: report.sections.len(),
        total: report.sections_total,
        escalations: report.escalations.len(),
        error: report.error.clone(),
    }
}

pub(crate) fn report_json(report: &DynamicReport) -> String {
    serde_json::to_string(report).expect("a report serialises")
}

/// Move the row to `state` with `report`, if the stored check is still in
/// the row's state (compare-and-set): false, with nothing stored, when
/// another instance ended the check meanwhile (marked it failed as
/// interrupted); the late result is refused and logged.
async fn save(
    store: &dyn Store,
    row: &mut DynamicCheckRow,
    state: DynamicCheckState,
    report: &DynamicReport,
) -> Result<bool, StoreError> {
    let next = DynamicCheckRow {
        state,
        updated_at: now_utc_millis(),
        report: report_json(report),
        ..row.clone()
    };
    let event = crate::service::dynamic_events::step_event(&next, counts(report));
    if !store
        .advance_dynamic_check(&next, row.state, Some(&event))
        .await?
    {
        tracing::warn!(check = %row.id, from = row.state.as_str(), to = state.as_str(),
            "late dynamic check result refused: the check was ended meanwhile (marked failed); not stored");
        return Ok(false);
    }
    *row = next;
    Ok(true)
}

/// Record that a check ended without running, and why (false: it had been
/// ended already).
pub async fn fail(
    store: &dyn Store,
    row: &mut DynamicCheckRow,
    reason: String,
) -> Result<bool, StoreError> {
    let report = DynamicReport {
        error: Some(reason),
        ..DynamicReport::default()
    };
    save(store, row, DynamicCheckState::Failed, &report).await
}

fn view(row: DynamicCheckRow, now: OffsetDateTime) -> Result<DynamicCheckView, ServiceError> {
    let report: DynamicReport =
        serde_json::from_str(&row.report).map_err(ServiceError::internal)?;
    Ok(DynamicCheckView {
        id: row.id,
        overdue: !row.state.is_final() && now > row.deadline,
        radar_id: row.radar_id,
        vortex_id: row.vortex_id,
        observed_at: row.observed_at,
        state: row.state,
        created_at: row.created_at,
        updated_at: row.updated_at,
        deadline: row.deadline,
        report,
    })
}

impl Service {
    /// The progress and results of a dynamic check (operators and up).
    pub async fn dynamic_check(
        &self,
        actor: &Actor,
        id: Uuid,
    ) -> Result<DynamicCheckView, ServiceError> {
        actor.require(&[Role::Operator, Role::Dispatcher, Role::Auditor])?;
        let row = self
            .store
            .dynamic_check(id)
            .await?
            .ok_or_else(|| ServiceError::NotFound(format!("no dynamic check {id}")))?;
        view(row, now_utc_millis())
    }
}
