//! Lines and sections: administrators write, every role reads.

use crate::api::auth::Caller;
use crate::api::extract::{ApiJson, ApiPath};
use crate::api::master::{VersionInfo, etag_headers, if_match, written_response};
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::ids::SectionId;
use crate::ops::line::{Line, Section};
use crate::store::MasterKind;
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use serde::Serialize;
use utoipa::ToSchema;

/// A stored version of a line.
#[derive(Debug, Serialize, ToSchema)]
pub struct LineDocument {
    #[serde(flatten)]
    pub version: VersionInfo,
    pub line: Line,
}

/// A section with the line version it belongs to.
#[derive(Debug, Serialize, ToSchema)]
pub struct SectionDocument {
    pub line_id: String,
    pub line_version: i64,
    pub line_content_hash: String,
    pub section: Section,
}

/// Create or replace a line with all its sections (administrators).
///
/// The line is validated as a whole (geometry, km order, curve pieces,
/// structure, and that every referenced rolling stock type exists) and stored
/// atomically as a new version. Replacing an existing line needs `If-Match`
/// with the ETag of the version read.
#[utoipa::path(put, path = "/v1/lines/{id}", tag = "master data",
    security(("bearer" = [])),
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Line id"),
           ("If-Match" = Option<String>, Header, description = "ETag of the current version (required to replace)")),
    request_body = Line,
    responses(
        (status = 200, description = "Replaced (or unchanged)", body = LineDocument, headers(("ETag" = String))),
        (status = 201, description = "Created", body = LineDocument, headers(("ETag" = String))),
        problem::MalformedJsonOrIfMatch,
        problem::Unauthorized,
        problem::NotAdmin,
        problem::SectionOfAnotherLine,
        problem::StaleIfMatch,
        problem::BodyTooLarge,
        problem::NotJson,
        problem::InvalidFields,
        problem::LineIfMatchRequired,
        problem::DbUnavailableNothingStored,
    ))]
pub async fn put_line(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
    headers: HeaderMap,
    ApiJson(line): ApiJson<Line>,
) -> Result<(StatusCode, HeaderMap, Json<LineDocument>), ApiError> {
    let expected = if_match(&headers)?;
    let written = state
        .service
        .put_line(&caller.actor(), &id, line, expected.as_deref())
        .await?;
    Ok(written_response(written, |version, line| LineDocument {
        version,
        line,
    }))
}

/// The current version of a line.
#[utoipa::path(get, path = "/v1/lines/{id}", tag = "master data",
    security(("bearer" = [])),
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Line id")),
    responses(
        (status = 200, description = "The current version", body = LineDocument, headers(("ETag" = String))),
        problem::Unauthorized,
        problem::NoSuchLine,
        problem::DbUnavailable,
    ))]
pub async fn get_line(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> Result<(HeaderMap, Json<LineDocument>), ApiError> {
    let line = state.service.line(&caller.actor(), &id).await?;
    Ok((
        etag_headers(&line.record),
        Json(LineDocument {
            version: VersionInfo::from(&line.record),
            line: line.document,
        }),
    ))
}

/// Every line's current version (metadata only).
#[utoipa::path(get, path = "/v1/lines", tag = "master data",
    security(("bearer" = [])),
    responses(
        (status = 200, description = "Current versions, by id", body = [VersionInfo]),
        problem::Unauthorized,
        problem::DbUnavailable,
    ))]
pub async fn list_lines(
    caller: Caller,
    State(state): State<AppState>,
) -> Result<Json<Vec<VersionInfo>>, ApiError> {
    let records = state
        .service
        .master_versions(&caller.actor(), MasterKind::Line)
        .await?;
    Ok(Json(records.iter().map(VersionInfo::from).collect()))
}

/// A section, as it is in the current version of its line.
#[utoipa::path(get, path = "/v1/sections/{id}", tag = "master data",
    security(("bearer" = [])),
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Section id")),
    responses(
        (status = 200, description = "The section and its line version", body = SectionDocument),
        problem::Unauthorized,
        problem::NoSuchSection,
        problem::DbUnavailable,
    ))]
pub async fn get_section(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> Result<Json<SectionDocument>, ApiError> {
    let found = state
        .service
        .section(&caller.actor(), &SectionId::from(id.as_str()))
        .await?;
    Ok(Json(SectionDocument {
        line_id: found.line.id,
        line_version: found.line.version,
        line_content_hash: found.line.content_hash,
        section: found.section,
    }))
}
