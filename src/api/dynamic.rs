//! The dynamic check in the background (`operations.md` §3).
//!
//! `POST /v1/vortex-tracks` stores and returns the quasi-static answer first;
//! when the track asks for the dynamic check (or the service is configured to
//! run it), a check is registered in `dynamic_checks` before the answer and
//! started after it. Checks are bounded: at most `dynamic_concurrency` run at
//! once, at most `dynamic_queue` more wait, and each has a wall-clock budget
//! of `dynamic_budget_s` from its registration. Every escalation is appended
//! to the decision chain as soon as its section is done, as a decision of
//! kind `escalation` that `amends` the quasi-static one; the status of the
//! section shows it from then on. `GET /v1/dynamic-checks/{id}` reports the
//! progress and every simulated case, escalating or not.

use crate::access::Role;
use crate::api::auth::Caller;
use crate::api::extract::ApiPath;
use crate::api::network_cache::CachedNetwork;
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::api::tracks::model_versions;
use crate::audit::record_time;
use crate::ops::assess::TrackAssessment;
use crate::ops::dynamic::{
    SectionCheck, Simulator, check_section, section_inputs, sections_to_check, vortex_of,
};
use crate::ops::track::VortexTrack;
use crate::store::{DynamicCheckRow, Store, now_utc_millis};
use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;
use time::{Duration, OffsetDateTime};
use tokio::sync::Semaphore;
use utoipa::ToSchema;
use uuid::Uuid;

/// The bounds shared by every check of one service instance.
pub struct DynamicRunner {
    slots: Semaphore,
    /// Checks admitted and not finished (running or waiting).
    admitted: AtomicUsize,
    capacity: usize,
}

impl DynamicRunner {
    pub fn new(concurrency: usize, queue: usize) -> Self {
        Self {
            slots: Semaphore::new(concurrency),
            admitted: AtomicUsize::new(0),
            capacity: concurrency + queue,
        }
    }

    /// Admit one more check unless the runner is full.
    fn admit(self: &Arc<Self>) -> Option<Admission> {
        let before = self.admitted.fetch_add(1, Ordering::SeqCst);
        if before >= self.capacity {
            self.admitted.fetch_sub(1, Ordering::SeqCst);
            return None;
        }
        Some(Admission(self.clone()))
    }
}

/// A place in the runner, given back when the check ends.
struct Admission(Arc<DynamicRunner>);

impl Drop for Admission {
    fn drop(&mut self) {
        self.0.admitted.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Where the answer to a track points for its dynamic check.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct DynamicCheckRef {
    pub id: Uuid,
    /// State when the answer was given (`queued`); poll `href` for progress.
    pub state: String,
    pub href: String,
}

/// An escalation the check stored.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct EscalationRef {
    pub section_id: String,
    pub decision_id: Uuid,
    pub amends: Uuid,
    pub recommendation: String,
    pub speed_kmh: Option<f64>,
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

/// A dynamic check as the API shows it.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct DynamicCheckView {
    pub id: Uuid,
    pub radar_id: String,
    pub vortex_id: String,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub observed_at: OffsetDateTime,
    /// `queued`, `running`, `done`, `refused` or `failed`.
    pub state: String,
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

/// The quasi-static decisions of a track, as stored, that a check may amend.
pub struct StoredSection {
    pub section_id: String,
    pub decision_id: Uuid,
    pub record: Value,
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
pub fn register(track: &VortexTrack, budget_s: f64, now: OffsetDateTime) -> DynamicCheckRow {
    DynamicCheckRow {
        id: Uuid::new_v4(),
        radar_id: track.radar_id.clone(),
        vortex_id: track.vortex_id.clone(),
        observed_at: track.observed_at,
        state: "queued".into(),
        created_at: now,
        updated_at: now,
        deadline: now + Duration::seconds_f64(budget_s),
        report: report_json(&DynamicReport::default()),
    }
}

pub fn reference(row: &DynamicCheckRow) -> DynamicCheckRef {
    DynamicCheckRef {
        id: row.id,
        state: row.state.clone(),
        href: format!("/v1/dynamic-checks/{}", row.id),
    }
}

fn report_json(report: &DynamicReport) -> String {
    serde_json::to_string(report).expect("a report serialises")
}

/// Start `job` in the background.
pub fn spawn(state: AppState, job: CheckJob) {
    tokio::spawn(async move {
        let id = job.row.id;
        if let Err(e) = run(state, job).await {
            tracing::error!(check = %id, error = %e, "dynamic check could not record its state");
        }
    });
}

/// Store the row's new state and report.
async fn save(
    store: &dyn Store,
    row: &mut DynamicCheckRow,
    state: &str,
    report: &DynamicReport,
) -> Result<(), crate::store::StoreError> {
    row.state = state.into();
    row.updated_at = now_utc_millis();
    row.report = report_json(report);
    store.put_dynamic_check(row).await
}

/// Record that a check ended without running, and why.
pub async fn fail(
    store: &dyn Store,
    row: &mut DynamicCheckRow,
    reason: String,
) -> Result<(), crate::store::StoreError> {
    let report = DynamicReport {
        error: Some(reason),
        ..DynamicReport::default()
    };
    save(store, row, "failed", &report).await
}

async fn run(state: AppState, job: CheckJob) -> Result<(), crate::store::StoreError> {
    let CheckJob {
        mut row,
        track,
        network,
        assessment,
        stored,
    } = job;
    let store = state.store.clone();
    let config = state.decisions.clone();
    // The sections' ids only: their inputs (headings along the path) are
    // computed by the blocking worker below.
    let ids: Vec<String> = sections_to_check(&network, &assessment)
        .iter()
        .map(|(s, _)| s.section_id.clone())
        .collect();
    let mut report = DynamicReport {
        sections_total: ids.len(),
        unchecked: ids.clone(),
        ..DynamicReport::default()
    };
    let Some(_admission) = state.dynamic.admit() else {
        report.error = Some(format!(
            "refused: {} dynamic checks are already running or waiting; the quasi-static decisions stand",
            state.dynamic.capacity
        ));
        tracing::warn!(check = %row.id, "dynamic check refused: runner full");
        return save(store.as_ref(), &mut row, "refused", &report).await;
    };
    let _slot = state
        .dynamic
        .slots
        .acquire()
        .await
        .expect("the runner's semaphore is never closed");
    save(store.as_ref(), &mut row, "running", &report).await?;
    let left = (row.deadline - now_utc_millis()).as_seconds_f64().max(0.0);
    let deadline = Instant::now() + std::time::Duration::from_secs_f64(left);
    let Some(vortex) = vortex_of(&track, &assessment) else {
        return save(store.as_ref(), &mut row, "done", &report).await;
    };
    // One blocking task checks the sections in turn and hands each result
    // over as soon as it is done, so that escalations are stored early.
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<(SectionCheck, usize)>();
    let worker = tokio::task::spawn_blocking(move || {
        let mut sim = Simulator::new(vortex, &config);
        for input in section_inputs(&track, &network, &assessment) {
            let check = check_section(&input, &mut sim, &mut || Instant::now() < deadline);
            if tx.send((check, sim.simulations)).is_err() {
                return;
            }
        }
    });
    let mut done = 0;
    while let Some((check, simulations)) = rx.recv().await {
        report.simulations = simulations;
        let section_id = check.section_id.clone();
        if check.escalated {
            let Some(original) = stored.iter().find(|s| s.section_id == section_id) else {
                report.error = Some(format!("no stored decision for section {section_id}"));
                return save(store.as_ref(), &mut row, "failed", &report).await;
            };
            match append_escalation(store.as_ref(), &row, original, &check).await {
                Ok(escalation) => report.escalations.push(escalation),
                Err(e) => {
                    tracing::error!(check = %row.id, section = %section_id, error = %e, "escalation could not be stored");
                    report.error = Some(format!(
                        "the escalation of section {section_id} could not be stored ({e}); its status does not show it"
                    ));
                    report.sections.push(check);
                    return save(store.as_ref(), &mut row, "failed", &report).await;
                }
            }
        }
        report.sections.push(check);
        done += 1;
        report.unchecked = ids[done..].to_vec();
        save(store.as_ref(), &mut row, "running", &report).await?;
    }
    if let Err(e) = worker.await {
        report.error = Some(format!("the dynamic check stopped: {e}"));
        return save(store.as_ref(), &mut row, "failed", &report).await;
    }
    let simulations = report.simulations;
    tracing::info!(check = %row.id, sections = ids.len(), escalations = report.escalations.len(), simulations, "dynamic check done");
    save(store.as_ref(), &mut row, "done", &report).await
}

/// Append the escalation of one section, linked to the decision it amends.
/// Appends are retried three times (the chain serialises writers).
async fn append_escalation(
    store: &dyn Store,
    row: &DynamicCheckRow,
    original: &StoredSection,
    check: &SectionCheck,
) -> Result<EscalationRef, crate::store::StoreError> {
    let id = Uuid::new_v4();
    let record = escalation_record(id, row, original, check, now_utc_millis());
    let mut attempt = 0;
    loop {
        match store
            .append_decisions(std::slice::from_ref(&record), None)
            .await
        {
            Ok(_) => break,
            Err(e) if attempt < 2 => {
                attempt += 1;
                tracing::warn!(error = %e, attempt, "retrying the escalation append");
                tokio::time::sleep(std::time::Duration::from_millis(200 * attempt)).await;
            }
            Err(e) => return Err(e),
        }
    }
    Ok(EscalationRef {
        section_id: check.section_id.clone(),
        decision_id: id,
        amends: original.decision_id,
        recommendation: check.recommendation.as_str().into(),
        speed_kmh: check.recommendation.speed_kmh(),
    })
}

/// The audit record of an escalation: the amended decision's inputs and
/// window, the dynamic result, and a link to what it amends.
pub fn escalation_record(
    id: Uuid,
    row: &DynamicCheckRow,
    original: &StoredSection,
    check: &SectionCheck,
    at: OffsetDateTime,
) -> Value {
    let o = &original.record;
    json!({
        "id": id.to_string(),
        "kind": "escalation",
        "section_id": o["section_id"],
        "line_id": o["line_id"],
        "radar_id": o["radar_id"],
        "vortex_id": o["vortex_id"],
        "observed_at": o["observed_at"],
        "recommendation": check.recommendation.as_str(),
        "speed_kmh": check.recommendation.speed_kmh(),
        "window_start": o["window_start"],
        "window_end": o["window_end"],
        "amends": original.decision_id.to_string(),
        "amended_decision_hash": original.hash,
        "dynamic_check_id": row.id.to_string(),
        "created_at": record_time(at),
        "inputs": o["inputs"],
        "model": model_versions(),
        "assessment": {
            "section": o["assessment"]["section"],
            "dynamic": check,
        },
        "actor": {"dynamic_check": row.id.to_string(), "on_behalf_of": o["actor"]},
        "request_id": o["request_id"],
    })
}

fn view(row: DynamicCheckRow, now: OffsetDateTime) -> Result<DynamicCheckView, ApiError> {
    let report: DynamicReport =
        serde_json::from_str(&row.report).map_err(|e| ApiError::internal(&e))?;
    Ok(DynamicCheckView {
        id: row.id,
        overdue: matches!(row.state.as_str(), "queued" | "running") && now > row.deadline,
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

/// The progress and results of a dynamic check (operators and up).
#[utoipa::path(get, path = "/v1/dynamic-checks/{id}", tag = "decisions",
    security(("bearer" = [])),
    params(("id" = Uuid, Path, description = "The check, as the track's answer names it")),
    responses(
        (status = 200, description = "The check", body = DynamicCheckView),
        problem::NotACheckId,
        problem::Unauthorized,
        problem::MayNotReadChecks,
        problem::NoSuchCheck,
        problem::DbUnavailable,
    ))]
pub async fn get_dynamic_check(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
) -> Result<Json<DynamicCheckView>, ApiError> {
    caller.require(&[Role::Operator, Role::Dispatcher, Role::Auditor])?;
    let row = state
        .store
        .dynamic_check(id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no dynamic check {id}")))?;
    Ok(Json(view(row, now_utc_millis())?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_runner_admits_concurrency_plus_queue_and_frees_places() {
        let runner = Arc::new(DynamicRunner::new(1, 2));
        let held: Vec<Admission> = (0..3).map(|_| runner.admit().expect("room")).collect();
        assert!(runner.admit().is_none(), "a fourth check is refused");
        drop(held);
        assert!(runner.admit().is_some(), "places come back when checks end");
    }

    #[test]
    fn an_escalation_record_keeps_the_window_and_links_to_what_it_amends() {
        use crate::audit::{DecisionIndex, DecisionKind};
        use crate::ops::dynamic::DynamicVortex;
        use crate::ops::evaluate::Recommendation;
        use crate::physics::vortex::VortexModel;
        let track: VortexTrack = serde_json::from_value(json!({
            "radar_id": "R", "vortex_id": "V", "observed_at": "2026-12-13T10:00:00Z",
            "centre": {"lat_deg": 38.7, "lon_deg": 139.8},
            "motion": {"speed_ms": 10.0, "heading_deg": 90.0}, "v_max_ms": 30.0
        }))
        .unwrap();
        let row = register(&track, 600.0, track.observed_at);
        let original = StoredSection {
            section_id: "S".into(),
            decision_id: Uuid::new_v4(),
            record: json!({
                "section_id": "S", "line_id": "L", "radar_id": "R", "vortex_id": "V",
                "observed_at": "2026-12-13T10:00:00.000Z",
                "window_start": "2026-12-13T10:01:00.000Z",
                "window_end": "2026-12-13T10:40:00.000Z",
                "inputs": {"track": {}}, "assessment": {"section": {}},
                "actor": {"role": "dispatcher"}, "request_id": "r-1"
            }),
            hash: "ab".repeat(32),
        };
        let check = SectionCheck {
            section_id: "S".into(),
            quasi_static: Recommendation::Continue,
            recommendation: Recommendation::Restrict { speed_kmh: 60.0 },
            escalated: true,
            complete: true,
            d_max: Some(0.9),
            daf: Some(1.2),
            vortex: DynamicVortex::new(VortexModel::BurgersRott, 30.0, 33.0, 10.0),
            cases: vec![],
            reasons: vec![],
        };
        let id = Uuid::new_v4();
        let record = escalation_record(id, &row, &original, &check, track.observed_at);
        let index = DecisionIndex::from_record(&record).unwrap();
        assert_eq!(index.kind, DecisionKind::Escalation);
        assert_eq!(index.amends, Some(original.decision_id));
        assert_eq!(index.recommendation, "RESTRICT");
        assert_eq!(index.speed_kmh, Some(60.0));
        assert_eq!(record["window_end"], original.record["window_end"]);
        assert_eq!(record["amended_decision_hash"], original.hash);
        assert_eq!(record["actor"]["on_behalf_of"]["role"], "dispatcher");
    }
}
