//! Section and line status, manual release and the decision list
//! ([`crate::service::status`], [`crate::service::release`],
//! [`crate::service::decisions`]).

use crate::api::auth::Caller;
use crate::api::extract::{ApiJson, ApiPath, ApiQuery};
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::ids::{LineId, RadarId, SectionId, VortexId};
use crate::ops::status::SectionStatus;
use crate::service::decisions::{DecisionPage, DecisionQuery as ListQuery, DecisionView};
use crate::service::status::{LineStatus, When};
use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde::Deserialize;
use time::OffsetDateTime;
use utoipa::{IntoParams, ToSchema};
use uuid::Uuid;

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
    #[param(value_type = String, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")]
    pub line: LineId,
    /// The time the status is for, RFC 3339; default now.
    #[serde(default, with = "time::serde::rfc3339::option")]
    #[param(value_type = Option<String>, format = DateTime)]
    pub at: Option<OffsetDateTime>,
    /// What the service knew (see the section status); default everything stored.
    #[serde(default, with = "time::serde::rfc3339::option")]
    #[param(value_type = Option<String>, format = DateTime)]
    pub as_of: Option<OffsetDateTime>,
}

/// The status of a section at a time: the most restrictive active decision.
#[utoipa::path(get, path = "/v1/sections/{id}/status", tag = "decisions",
    security(("bearer" = [])),
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Section id"), AtQuery),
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
    ApiPath(id): ApiPath<SectionId>,
    ApiQuery(query): ApiQuery<AtQuery>,
) -> Result<Json<SectionStatus>, ApiError> {
    let when = When::new(query.at, query.as_of);
    let status = state
        .service
        .section_status(&caller.actor(), &id, when)
        .await
        .map_err(|e| ApiError::from_service(e, "/query"))?;
    Ok(Json(status))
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
    let when = When::new(query.at, query.as_of);
    let status = state
        .service
        .line_status(&caller.actor(), &query.line, when)
        .await
        .map_err(|e| ApiError::from_service(e, "/query"))?;
    Ok(Json(status))
}

/// A manual release.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ReleaseRequest {
    /// Why the decision is ended early (1–1000 characters, not blank).
    #[schema(
        max_length = 1000,
        pattern = "[^\\u0009-\\u000D\\u0020\\u0085\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000]"
    )]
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
    ApiJson(request): ApiJson<ReleaseRequest>,
) -> Result<(StatusCode, Json<DecisionView>), ApiError> {
    let release = state
        .service
        .release(&caller.actor(), id, &request.reason)
        .await?;
    Ok((StatusCode::CREATED, Json(release)))
}

/// Filters and cursor of the decision list.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct DecisionQuery {
    /// Section id.
    #[param(pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")]
    pub section: Option<String>,
    /// Line id.
    #[param(pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")]
    pub line: Option<String>,
    /// Radar label (1–128 characters, not blank, no control character).
    #[param(
        min_length = 1,
        max_length = 128,
        pattern = "^[^\\u0000-\\u001F\\u007F-\\u009F]*[^\\u0000-\\u0020\\u007F-\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000][^\\u0000-\\u001F\\u007F-\\u009F]*$"
    )]
    pub radar: Option<String>,
    /// Vortex label (the grammar of `radar`).
    #[param(
        min_length = 1,
        max_length = 128,
        pattern = "^[^\\u0000-\\u001F\\u007F-\\u009F]*[^\\u0000-\\u0020\\u007F-\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000][^\\u0000-\\u001F\\u007F-\\u009F]*$"
    )]
    pub vortex: Option<String>,
    /// STOP, RESTRICT, CONTINUE or RELEASE.
    #[param(schema_with = verdict_names)]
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
    #[param(minimum = 1, maximum = 500)]
    pub limit: Option<i64>,
}

/// The schema of the `recommendation` filter: a verdict's name.
fn verdict_names() -> utoipa::openapi::Object {
    utoipa::openapi::ObjectBuilder::new()
        .schema_type(utoipa::openapi::schema::Type::String)
        .enum_values(Some(["STOP", "RESTRICT", "CONTINUE", "RELEASE"]))
        .build()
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
    let query = ListQuery {
        section: q.section.map(SectionId::from),
        line: q.line.map(LineId::from),
        radar: q.radar.map(RadarId::from),
        vortex: q.vortex.map(VortexId::from),
        recommendation: q.recommendation,
        from: q.from,
        to: q.to,
        cursor: q.cursor,
        limit: q.limit,
    };
    let page = state
        .service
        .list_decisions(&caller.actor(), &query)
        .await
        .map_err(|e| ApiError::from_service(e, "/query"))?;
    Ok(Json(page))
}
