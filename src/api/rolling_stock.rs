//! Rolling stock types: administrators write, every role reads.

use crate::access::Role;
use crate::api::auth::Caller;
use crate::api::extract::{ApiJson, ApiPath};
use crate::api::lines::check_path_id;
use crate::api::master::{VersionInfo, current_or_404, etag_headers, parse_stored, put_document};
use crate::api::problem::{self, ApiError, FieldProblem, field_problems};
use crate::api::state::AppState;
use crate::physics::rolling_stock::RollingStock;
use crate::store::MasterKind;
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use serde::Serialize;
use utoipa::ToSchema;

/// A stored version of a rolling stock type.
#[derive(Debug, Serialize, ToSchema)]
pub struct RollingStockDocument {
    #[serde(flatten)]
    pub version: VersionInfo,
    pub rolling_stock: RollingStock,
}

/// Create or replace a rolling stock type (administrators).
///
/// Validated as a whole (physical values, coefficient sets) and stored as a
/// new version. Replacing an existing type needs `If-Match`.
#[utoipa::path(put, path = "/v1/rolling-stock/{id}", tag = "master data",
    security(("bearer" = [])),
    params(("id" = String, Path, description = "Rolling stock id (equal to the body's `id`)"),
           ("If-Match" = Option<String>, Header, description = "ETag of the current version (required to replace)")),
    request_body = RollingStock,
    responses(
        (status = 200, description = "Replaced (or unchanged)", body = RollingStockDocument, headers(("ETag" = String))),
        (status = 201, description = "Created", body = RollingStockDocument, headers(("ETag" = String))),
        problem::MalformedJsonOrIfMatch,
        problem::Unauthorized,
        problem::NotAdmin,
        problem::StaleIfMatch,
        problem::BodyTooLarge,
        problem::NotJson,
        problem::InvalidFields,
        problem::RollingStockIfMatchRequired,
        problem::DbUnavailableNothingStored,
    ))]
pub async fn put_rolling_stock(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
    headers: HeaderMap,
    ApiJson(vehicle): ApiJson<RollingStock>,
) -> Result<(StatusCode, HeaderMap, Json<RollingStockDocument>), ApiError> {
    caller.require(&[Role::Admin])?;
    check_path_id(&id)?;
    let mut problems = field_problems(vehicle.validate());
    if vehicle.id != id {
        problems.push(FieldProblem {
            pointer: "/id".into(),
            detail: format!("must equal the id in the path (`{id}`)"),
        });
    }
    if !problems.is_empty() {
        return Err(ApiError::validation(problems));
    }
    let (status, record) = put_document(
        state.store.as_ref(),
        &caller,
        MasterKind::RollingStock,
        &id,
        &vehicle,
        &headers,
        &[],
    )
    .await?;
    Ok((
        status,
        etag_headers(&record),
        Json(RollingStockDocument {
            version: VersionInfo::from(&record),
            rolling_stock: vehicle,
        }),
    ))
}

/// The current version of a rolling stock type.
#[utoipa::path(get, path = "/v1/rolling-stock/{id}", tag = "master data",
    security(("bearer" = [])),
    params(("id" = String, Path, description = "Rolling stock id")),
    responses(
        (status = 200, description = "The current version", body = RollingStockDocument, headers(("ETag" = String))),
        problem::Unauthorized,
        problem::NoSuchRollingStock,
        problem::DbUnavailable,
    ))]
pub async fn get_rolling_stock(
    _caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> Result<(HeaderMap, Json<RollingStockDocument>), ApiError> {
    let record = current_or_404(state.store.as_ref(), MasterKind::RollingStock, &id).await?;
    let rolling_stock = parse_stored(&record)?;
    Ok((
        etag_headers(&record),
        Json(RollingStockDocument {
            version: VersionInfo::from(&record),
            rolling_stock,
        }),
    ))
}

/// Every rolling stock type's current version (metadata only).
#[utoipa::path(get, path = "/v1/rolling-stock", tag = "master data",
    security(("bearer" = [])),
    responses(
        (status = 200, description = "Current versions, by id", body = [VersionInfo]),
        problem::Unauthorized,
        problem::DbUnavailable,
    ))]
pub async fn list_rolling_stock(
    _caller: Caller,
    State(state): State<AppState>,
) -> Result<Json<Vec<VersionInfo>>, ApiError> {
    let records = state
        .store
        .list_current_master(MasterKind::RollingStock)
        .await?;
    Ok(Json(records.iter().map(VersionInfo::from).collect()))
}
