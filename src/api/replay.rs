//! `POST /v1/decisions/{id}/replay`: re-evaluate a stored decision from
//! its stored inputs ([`crate::service::replay`]).

use crate::api::auth::Caller;
use crate::api::extract::ApiPath;
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::service::replay::ReplayReport;
use axum::Json;
use axum::extract::State;
use uuid::Uuid;

/// Re-evaluate a recommendation or an escalation from its stored inputs and report whether
/// the result is identical (auditors).
#[utoipa::path(post, path = "/v1/decisions/{id}/replay", tag = "audit",
    security(("bearer" = [])),
    params(("id" = Uuid, Path, description = "The decision to replay")),
    responses(
        (status = 200, description = "The replay", body = ReplayReport),
        problem::NotADecisionId,
        problem::Unauthorized,
        problem::NotAuditor,
        problem::NoSuchDecision,
        problem::ReplayOfRelease,
        problem::DbUnavailable,
    ))]
pub async fn replay(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
) -> Result<Json<ReplayReport>, ApiError> {
    Ok(Json(state.service.replay(&caller.actor(), id).await?))
}
