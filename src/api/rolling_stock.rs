//! Rolling stock types: administrators write, every role reads.

use crate::api::auth::Caller;
use crate::api::extract::{ApiJson, ApiPath};
use crate::api::master::{VersionInfo, etag_headers, if_match, written_response};
use crate::api::problem::{self, ApiError};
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
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Rolling stock id (equal to the body's `id`)"),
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
    let expected = if_match(&headers)?;
    let written = state
        .service
        .put_rolling_stock(&caller.actor(), &id, vehicle, expected.as_deref())
        .await?;
    Ok(written_response(written, |version, rolling_stock| {
        RollingStockDocument {
            version,
            rolling_stock,
        }
    }))
}

/// The current version of a rolling stock type.
#[utoipa::path(get, path = "/v1/rolling-stock/{id}", tag = "master data",
    security(("bearer" = [])),
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Rolling stock id")),
    responses(
        (status = 200, description = "The current version", body = RollingStockDocument, headers(("ETag" = String))),
        problem::Unauthorized,
        problem::NoSuchRollingStock,
        problem::DbUnavailable,
    ))]
pub async fn get_rolling_stock(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> Result<(HeaderMap, Json<RollingStockDocument>), ApiError> {
    let vehicle = state.service.rolling_stock(&caller.actor(), &id).await?;
    Ok((
        etag_headers(&vehicle.record),
        Json(RollingStockDocument {
            version: VersionInfo::from(&vehicle.record),
            rolling_stock: vehicle.document,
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
    caller: Caller,
    State(state): State<AppState>,
) -> Result<Json<Vec<VersionInfo>>, ApiError> {
    let records = state
        .service
        .master_versions(&caller.actor(), MasterKind::RollingStock)
        .await?;
    Ok(Json(records.iter().map(VersionInfo::from).collect()))
}
