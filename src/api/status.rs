//! Section and line status, manual release, the decision list and replay.

use crate::access::Role;
use crate::api::audit::DecisionView;
use crate::api::auth::Caller;
use crate::api::extract::{ApiJson, ApiPath, ApiQuery};
use crate::api::lines::check_path_id;
use crate::api::master::{current_or_404, parse_stored};
use crate::api::problem::{self, ApiError, FieldProblem};
use crate::api::state::AppState;
use crate::api::tracks::model_versions;
use crate::audit::{DecisionKind, StoredDecision, record_time};
use crate::ops::evaluate::Recommendation;
use crate::ops::line::Line;
use crate::ops::status::{CoveringDecision, SectionStatus, StaleTrack, governing};
use crate::store::{DecisionFilter, MasterKind, Store, now_utc_millis};
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use time::OffsetDateTime;
use utoipa::{IntoParams, ToSchema};
use uuid::Uuid;

/// Roles that read operational status.
const STATUS_READERS: [Role; 3] = [Role::Operator, Role::Dispatcher, Role::Auditor];

/// `?at=…&as_of=…` (RFC 3339).
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct AtQuery {
    /// The time the status is for, RFC 3339; default now.
    #[serde(default, with = "time::serde::rfc3339::option")]
    #[param(value_type = Option<String>, format = DateTime)]
    pub at: Option<OffsetDateTime>,
    /// What the service knew: only decisions, releases and scans it had
    /// stored by this time count, RFC 3339; default everything stored. An
    /// auditor sets it to see the status as the service answered it then.
    #[serde(default, with = "time::serde::rfc3339::option")]
    #[param(value_type = Option<String>, format = DateTime)]
    pub as_of: Option<OffsetDateTime>,
}

/// `?line=…&at=…&as_of=…`.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct LineStatusQuery {
    /// Line id.
    pub line: String,
    /// The time the status is for, RFC 3339; default now.
    #[serde(default, with = "time::serde::rfc3339::option")]
    #[param(value_type = Option<String>, format = DateTime)]
    pub at: Option<OffsetDateTime>,
    /// What the service knew (see the section status); default everything stored.
    #[serde(default, with = "time::serde::rfc3339::option")]
    #[param(value_type = Option<String>, format = DateTime)]
    pub as_of: Option<OffsetDateTime>,
}

/// The two times of a status: the time it is for, and the knowledge it
/// uses (`None`: everything stored).
#[derive(Debug, Clone, Copy)]
struct When {
    at: OffsetDateTime,
    as_of: Option<OffsetDateTime>,
}

impl When {
    /// Whether a row stored at `t` was known.
    fn knows(&self, t: OffsetDateTime) -> bool {
        self.as_of.is_none_or(|k| t <= k)
    }
}

/// The status of every section of a line.
#[derive(Debug, Serialize, ToSchema)]
pub struct LineStatus {
    pub line_id: String,
    #[serde(with = "time::serde::rfc3339")]
    #[schema(value_type = String, format = DateTime)]
    pub at: OffsetDateTime,
    /// The knowledge time asked for; null: everything stored.
    #[serde(with = "time::serde::rfc3339::option")]
    #[schema(value_type = Option<String>, format = DateTime)]
    pub as_of: Option<OffsetDateTime>,
    pub sections: Vec<SectionStatus>,
}

fn parse_record(d: &StoredDecision) -> Result<Value, ApiError> {
    serde_json::from_str(&d.record).map_err(|e| ApiError::internal(&e))
}

/// The recommendation a stored decision states.
fn stored_recommendation(d: &StoredDecision) -> Recommendation {
    match (d.index.recommendation.as_str(), d.index.speed_kmh) {
        ("CONTINUE", _) => Recommendation::Continue,
        ("RESTRICT", Some(speed_kmh)) => Recommendation::Restrict { speed_kmh },
        // STOP, and anything unexpected, is STOP.
        _ => Recommendation::Stop,
    }
}

/// The release in force at `at` for a decision: its own, or for an
/// escalation the release of the decision it amends, made after the
/// escalation was stored (a dispatcher releasing the quasi-static decision
/// could see the escalation then; one stored later is not released by it).
fn released_by(
    releases: &BTreeMap<Uuid, StoredDecision>,
    d: &StoredDecision,
    when: When,
) -> Option<Uuid> {
    let in_force =
        |r: &&StoredDecision| r.index.created_at <= when.at && when.knows(r.index.created_at);
    if let Some(r) = releases.get(&d.index.id).filter(in_force) {
        return Some(r.index.id);
    }
    let (DecisionKind::Escalation, Some(amended)) = (d.index.kind, d.index.amends) else {
        return None;
    };
    releases
        .get(&amended)
        .filter(|r| in_force(r) && r.index.created_at >= d.index.created_at)
        .map(|r| r.index.id)
}

/// The covering decisions of a section at `when.at` known by `when.as_of`,
/// with supersession and release.
async fn covering(
    store: &dyn Store,
    section_id: &str,
    when: When,
) -> Result<Vec<CoveringDecision>, ApiError> {
    let mut decisions = store
        .section_decisions_covering(section_id, when.at)
        .await?;
    decisions.retain(|d| when.knows(d.index.created_at));
    // Each decision's own id, and for escalations the decision they amend.
    let ids: Vec<Uuid> = decisions
        .iter()
        .flat_map(|d| std::iter::once(d.index.id).chain(d.index.amends))
        .collect();
    // The first release of each, as `release_of` gives it.
    let mut releases = BTreeMap::new();
    for r in store.releases_of(&ids).await? {
        if let Some(amends) = r.index.amends {
            releases.entry(amends).or_insert(r);
        }
    }
    let mut out = Vec::new();
    // Successive scans of one vortex cover the same sections: ask once per vortex.
    let mut newest_scans = BTreeMap::new();
    for d in decisions {
        let i = &d.index;
        let (Some(radar), Some(vortex), Some(observed), Some(start), Some(end)) = (
            &i.radar_id,
            &i.vortex_id,
            i.observed_at,
            i.window_start,
            i.window_end,
        ) else {
            return Err(ApiError::internal(&format!(
                "decision {} lacks its track identity or window",
                i.id
            )));
        };
        let key = (radar.clone(), vortex.clone());
        let newest = match newest_scans.get(&key) {
            Some(newest) => *newest,
            None => {
                let newest = store
                    .newest_scan(radar, vortex, Some(when.at), when.as_of)
                    .await?;
                newest_scans.insert(key, newest);
                newest
            }
        };
        let record = parse_record(&d)?;
        let evaluation = &record["assessment"]["section"]["evaluation"];
        let escalation = i.kind == DecisionKind::Escalation;
        let reasons = if escalation {
            &record["assessment"]["dynamic"]["reasons"]
        } else {
            &evaluation["reasons"]
        };
        out.push(CoveringDecision {
            decision_id: i.id,
            kind: i.kind.as_str().into(),
            amends: i.amends,
            recommendation: stored_recommendation(&d),
            radar_id: radar.clone(),
            vortex_id: vortex.clone(),
            observed_at: observed,
            window_start: start,
            window_end: end,
            governing_rolling_stock: evaluation["governing_rolling_stock"]
                .as_str()
                .map(str::to_string),
            reasons: serde_json::from_value(reasons.clone()).unwrap_or_default(),
            superseded: newest.is_some_and(|n| n > observed),
            released_by: released_by(&releases, &d, when),
        });
    }
    Ok(out)
}

/// Vortices of active decisions whose newest scan known by `as_of` is
/// older than `stale_after_s` at `as_of` (default: all scans, now).
async fn stale_tracks(
    store: &dyn Store,
    active: &[&CoveringDecision],
    as_of: Option<OffsetDateTime>,
    stale_after_s: f64,
) -> Result<Vec<StaleTrack>, ApiError> {
    let now = as_of.unwrap_or_else(now_utc_millis);
    let mut vortices = BTreeMap::new();
    for d in active {
        vortices.insert((d.radar_id.clone(), d.vortex_id.clone()), ());
    }
    let mut out = Vec::new();
    for (radar_id, vortex_id) in vortices.into_keys() {
        if let Some(newest) = store
            .newest_scan(&radar_id, &vortex_id, None, as_of)
            .await?
        {
            let age_s = (now - newest).as_seconds_f64();
            if age_s > stale_after_s {
                out.push(StaleTrack {
                    radar_id,
                    vortex_id,
                    newest_scan_at: newest,
                    age_s,
                });
            }
        }
    }
    Ok(out)
}

async fn section_status(
    state: &AppState,
    section_id: &str,
    line_id: &str,
    when: When,
) -> Result<SectionStatus, ApiError> {
    let covering = covering(state.store.as_ref(), section_id, when).await?;
    let active: Vec<&CoveringDecision> = covering.iter().filter(|d| d.is_active()).collect();
    let stale = stale_tracks(
        state.store.as_ref(),
        &active,
        when.as_of,
        state.decisions.stale_after_s,
    )
    .await?;
    let gov = governing(&covering).cloned();
    Ok(SectionStatus {
        section_id: section_id.to_string(),
        line_id: line_id.to_string(),
        at: when.at,
        as_of: when.as_of,
        recommendation: gov.as_ref().map(|g| g.recommendation.as_str().to_string()),
        speed_kmh: gov.as_ref().and_then(|g| g.recommendation.speed_kmh()),
        governing: gov,
        covering,
        stale_tracks: stale,
    })
}

/// The status of a section at a time: the most restrictive active decision.
#[utoipa::path(get, path = "/v1/sections/{id}/status", tag = "decisions",
    security(("bearer" = [])),
    params(("id" = String, Path, description = "Section id"), AtQuery),
    responses(
        (status = 200, description = "The status", body = SectionStatus),
        problem::BadQuery,
        problem::Unauthorized,
        problem::MayNotReadStatus,
        problem::NoSuchSection,
        problem::DbUnavailable,
    ))]
pub async fn get_section_status(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
    ApiQuery(query): ApiQuery<AtQuery>,
) -> Result<Json<SectionStatus>, ApiError> {
    caller.require(&STATUS_READERS)?;
    let line_id = state
        .store
        .section_line(&id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no section `{id}`")))?;
    let when = When {
        at: query.at.unwrap_or_else(now_utc_millis),
        as_of: query.as_of,
    };
    Ok(Json(section_status(&state, &id, &line_id, when).await?))
}

/// The status of every section of a line at a time.
#[utoipa::path(get, path = "/v1/status", tag = "decisions",
    security(("bearer" = [])),
    params(LineStatusQuery),
    responses(
        (status = 200, description = "The status of each section, in km order", body = LineStatus),
        problem::BadQuery,
        problem::Unauthorized,
        problem::MayNotReadStatus,
        problem::NoSuchLine,
        problem::DbUnavailable,
    ))]
pub async fn get_line_status(
    caller: Caller,
    State(state): State<AppState>,
    ApiQuery(query): ApiQuery<LineStatusQuery>,
) -> Result<Json<LineStatus>, ApiError> {
    caller.require(&STATUS_READERS)?;
    let record = current_or_404(state.store.as_ref(), MasterKind::Line, &query.line).await?;
    let line: Line = parse_stored(&record)?;
    let when = When {
        at: query.at.unwrap_or_else(now_utc_millis),
        as_of: query.as_of,
    };
    let mut sections = Vec::with_capacity(line.features.len());
    for s in &line.features {
        sections.push(section_status(&state, &s.id, &query.line, when).await?);
    }
    Ok(Json(LineStatus {
        line_id: query.line,
        at: when.at,
        as_of: when.as_of,
        sections,
    }))
}

/// A manual release.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ReleaseRequest {
    /// Why the decision is ended early (1–1000 characters).
    pub reason: String,
}

/// End a decision early (dispatchers), with a reason. The release is itself
/// a decision in the audit chain.
#[utoipa::path(post, path = "/v1/decisions/{id}/release", tag = "decisions",
    security(("bearer" = [])),
    params(("id" = Uuid, Path, description = "The decision to release")),
    request_body = ReleaseRequest,
    responses(
        (status = 201, description = "The release, as stored", body = DecisionView),
        problem::MalformedJsonOrId,
        problem::Unauthorized,
        problem::NotDispatcher,
        problem::NoSuchDecision,
        problem::AlreadyReleased,
        problem::NotJson,
        problem::InvalidFields,
        problem::DbUnavailableNothingStored,
    ))]
pub async fn release(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
    headers: HeaderMap,
    ApiJson(request): ApiJson<ReleaseRequest>,
) -> Result<(StatusCode, Json<DecisionView>), ApiError> {
    caller.require(&[Role::Dispatcher])?;
    let reason = request.reason.trim();
    if reason.is_empty() || reason.chars().count() > 1000 {
        return Err(ApiError::validation(vec![FieldProblem {
            pointer: "/reason".into(),
            detail: "must be 1 to 1000 characters".into(),
        }]));
    }
    let target = state
        .store
        .decision(id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no decision {id}")))?;
    if target.index.kind == DecisionKind::Release {
        return Err(ApiError::conflict("a release cannot be released"));
    }
    if let Some(r) = state.store.release_of(id).await? {
        return Err(ApiError::conflict(format!(
            "decision {id} was already released by {}",
            r.index.id
        )));
    }
    let now = now_utc_millis();
    let t = &target.index;
    let record = json!({
        "id": Uuid::new_v4().to_string(),
        "kind": "release",
        "section_id": t.section_id,
        "line_id": t.line_id,
        "radar_id": t.radar_id,
        "vortex_id": t.vortex_id,
        "observed_at": t.observed_at.map(record_time),
        "recommendation": "RELEASE",
        "speed_kmh": null,
        "window_start": null,
        "window_end": null,
        "amends": t.id.to_string(),
        "created_at": record_time(now),
        "reason": reason,
        "released_decision_hash": target.hash,
        "model": model_versions(),
        "actor": {"token_id": caller.token_id.to_string(), "role": caller.role.as_str()},
        "request_id": headers.get(&crate::api::middleware::REQUEST_ID).and_then(|v| v.to_str().ok()),
    });
    let stored = state.store.append_decisions(&[record], None).await?;
    tracing::info!(released = %id, by = %caller.token_id, "decision released");
    Ok((
        StatusCode::CREATED,
        Json(DecisionView::from_stored(&stored[0])?),
    ))
}

/// Filters and cursor of the decision list.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct DecisionQuery {
    pub section: Option<String>,
    pub line: Option<String>,
    pub radar: Option<String>,
    pub vortex: Option<String>,
    /// STOP, RESTRICT, CONTINUE or RELEASE.
    pub recommendation: Option<String>,
    /// Created at or after (RFC 3339).
    #[serde(default, with = "time::serde::rfc3339::option")]
    #[param(value_type = Option<String>, format = DateTime)]
    pub from: Option<OffsetDateTime>,
    /// Created before (RFC 3339).
    #[serde(default, with = "time::serde::rfc3339::option")]
    #[param(value_type = Option<String>, format = DateTime)]
    pub to: Option<OffsetDateTime>,
    /// The `next_cursor` of the previous page.
    pub cursor: Option<i64>,
    /// Page size, 1–500 (default 100).
    pub limit: Option<i64>,
}

/// A page of decisions.
#[derive(Debug, Serialize, ToSchema)]
pub struct DecisionPage {
    pub decisions: Vec<DecisionView>,
    /// Pass as `cursor` for the next page; null on the last page.
    pub next_cursor: Option<i64>,
}

/// Stored decisions in chain order, filtered (auditors, operators, dispatchers).
#[utoipa::path(get, path = "/v1/decisions", tag = "audit",
    security(("bearer" = [])),
    params(DecisionQuery),
    responses(
        (status = 200, description = "A page of decisions", body = DecisionPage),
        problem::BadQuery,
        problem::Unauthorized,
        problem::MayNotReadDecisions,
        problem::InvalidFilter,
        problem::DbUnavailable,
    ))]
pub async fn list_decisions(
    caller: Caller,
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<DecisionQuery>,
) -> Result<Json<DecisionPage>, ApiError> {
    caller.require(&[Role::Auditor, Role::Operator, Role::Dispatcher])?;
    let limit = q.limit.unwrap_or(100);
    let mut problems = Vec::new();
    if !(1..=500).contains(&limit) {
        problems.push(FieldProblem {
            pointer: "/query/limit".into(),
            detail: "must be 1 to 500".into(),
        });
    }
    if let Some(r) = &q.recommendation
        && !["STOP", "RESTRICT", "CONTINUE", "RELEASE"].contains(&r.as_str())
    {
        problems.push(FieldProblem {
            pointer: "/query/recommendation".into(),
            detail: "must be STOP, RESTRICT, CONTINUE or RELEASE".into(),
        });
    }
    if !problems.is_empty() {
        return Err(ApiError::validation(problems));
    }
    if let Some(id) = q.section.as_deref().or(q.line.as_deref()) {
        check_path_id(id)?;
    }
    let filter = DecisionFilter {
        section_id: q.section,
        line_id: q.line,
        radar_id: q.radar,
        vortex_id: q.vortex,
        recommendation: q.recommendation,
        from: q.from,
        to: q.to,
    };
    let rows = state
        .store
        .list_decisions(&filter, q.cursor.unwrap_or(0), limit + 1)
        .await?;
    let more = rows.len() as i64 > limit;
    let page: Vec<&StoredDecision> = rows.iter().take(limit as usize).collect();
    let next_cursor = if more {
        page.last().map(|d| d.seq)
    } else {
        None
    };
    Ok(Json(DecisionPage {
        decisions: page
            .into_iter()
            .map(DecisionView::from_stored)
            .collect::<Result<_, _>>()?,
        next_cursor,
    }))
}
