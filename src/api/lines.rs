//! Lines and sections: administrators write, every role reads.

use crate::access::Role;
use crate::api::auth::Caller;
use crate::api::extract::{ApiJson, ApiPath};
use crate::api::master::{VersionInfo, current_or_404, etag_headers, parse_stored, put_document};
use crate::api::problem::{self, ApiError, FieldProblem};
use crate::api::state::AppState;
use crate::ids::SectionId;
use crate::ops::line::{Line, Section, valid_id};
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
    params(("id" = String, Path, description = "Line id"),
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
    caller.require(&[Role::Admin])?;
    check_path_id(&id)?;
    line.validate()
        .map_err(|e| ApiError::validation(crate::api::problem::field_problems(e)))?;
    check_rolling_stock_exists(&state, &line).await?;
    let section_ids: Vec<String> = line.features.iter().map(|s| s.id.clone()).collect();
    let (status, record) = put_document(
        state.store.as_ref(),
        &caller,
        MasterKind::Line,
        &id,
        &line,
        &headers,
        &section_ids,
    )
    .await?;
    Ok((
        status,
        etag_headers(&record),
        Json(LineDocument {
            version: VersionInfo::from(&record),
            line,
        }),
    ))
}

/// A path id must be a plain identifier.
pub fn check_path_id(id: &str) -> Result<(), ApiError> {
    if valid_id(id) {
        Ok(())
    } else {
        Err(ApiError::validation(vec![FieldProblem {
            pointer: "/path/id".into(),
            detail: "must be 1–64 characters of letters, digits, '-', '_' or '.'".into(),
        }]))
    }
}

/// Every rolling stock id a section names must be stored.
async fn check_rolling_stock_exists(state: &AppState, line: &Line) -> Result<(), ApiError> {
    let mut problems = Vec::new();
    for (i, section) in line.features.iter().enumerate() {
        for (j, stock) in section.properties.rolling_stock.iter().enumerate() {
            if state
                .store
                .current_master(MasterKind::RollingStock, stock)
                .await?
                .is_none()
            {
                problems.push(FieldProblem {
                    pointer: format!("/features/{i}/properties/rolling_stock/{j}"),
                    detail: format!("no rolling stock `{stock}` is stored; create it first"),
                });
            }
        }
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(ApiError::validation(problems))
    }
}

/// The current version of a line.
#[utoipa::path(get, path = "/v1/lines/{id}", tag = "master data",
    security(("bearer" = [])),
    params(("id" = String, Path, description = "Line id")),
    responses(
        (status = 200, description = "The current version", body = LineDocument, headers(("ETag" = String))),
        problem::Unauthorized,
        problem::NoSuchLine,
        problem::DbUnavailable,
    ))]
pub async fn get_line(
    _caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> Result<(HeaderMap, Json<LineDocument>), ApiError> {
    let record = current_or_404(state.store.as_ref(), MasterKind::Line, &id).await?;
    let line = parse_stored(&record)?;
    Ok((
        etag_headers(&record),
        Json(LineDocument {
            version: VersionInfo::from(&record),
            line,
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
    _caller: Caller,
    State(state): State<AppState>,
) -> Result<Json<Vec<VersionInfo>>, ApiError> {
    let records = state.store.list_current_master(MasterKind::Line).await?;
    Ok(Json(records.iter().map(VersionInfo::from).collect()))
}

/// A section, as it is in the current version of its line.
#[utoipa::path(get, path = "/v1/sections/{id}", tag = "master data",
    security(("bearer" = [])),
    params(("id" = String, Path, description = "Section id")),
    responses(
        (status = 200, description = "The section and its line version", body = SectionDocument),
        problem::Unauthorized,
        problem::NoSuchSection,
        problem::DbUnavailable,
    ))]
pub async fn get_section(
    _caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> Result<Json<SectionDocument>, ApiError> {
    let missing = || ApiError::not_found(format!("no section `{id}`"));
    let line_id = state
        .store
        .section_line(&SectionId::from(id.as_str()))
        .await?
        .ok_or_else(missing)?;
    let record = current_or_404(state.store.as_ref(), MasterKind::Line, line_id.as_str()).await?;
    let line: Line = parse_stored(&record)?;
    let section = line
        .features
        .into_iter()
        .find(|s| s.id == id)
        .ok_or_else(missing)?;
    Ok(Json(SectionDocument {
        line_id: line_id.0,
        line_version: record.version,
        line_content_hash: record.content_hash,
        section,
    }))
}
