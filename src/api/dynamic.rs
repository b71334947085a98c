//! `GET /v1/dynamic-checks/{id}`: a dynamic check's progress and results
//! ([`crate::service::dynamic`]).

use crate::api::auth::Caller;
use crate::api::extract::ApiPath;
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::service::dynamic::DynamicCheckView;
use axum::Json;
use axum::extract::State;
use uuid::Uuid;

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
    Ok(Json(
        state.service.dynamic_check(&caller.actor(), id).await?,
    ))
}
