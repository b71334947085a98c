//! Stored decisions and the hash chain ([`crate::service::decisions`]).

use crate::api::auth::Caller;
use crate::api::extract::ApiPath;
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::service::decisions::{ChainVerification, DecisionView};
use axum::Json;
use axum::extract::State;
use uuid::Uuid;

/// Walk the hash chain from the first decision and report the first broken link.
#[utoipa::path(get, path = "/v1/audit/verify", tag = "audit",
    security(("bearer" = [])),
    responses(
        (status = 200, description = "The chain was walked (see `status`)", body = ChainVerification),
        problem::Unauthorized,
        problem::NotAuditor,
        problem::DbUnavailable,
    ))]
pub async fn verify(
    caller: Caller,
    State(state): State<AppState>,
) -> Result<Json<ChainVerification>, ApiError> {
    Ok(Json(state.service.verify_chain(&caller.actor()).await?))
}

/// One decision, in full (auditors, operators and dispatchers).
#[utoipa::path(get, path = "/v1/decisions/{id}", tag = "audit",
    security(("bearer" = [])),
    params(("id" = Uuid, Path, description = "Decision id")),
    responses(
        (status = 200, description = "The decision", body = DecisionView),
        problem::NotADecisionId,
        problem::Unauthorized,
        problem::MayNotReadDecisions,
        problem::NoSuchDecision,
        problem::DbUnavailable,
    ))]
pub async fn get_decision(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
) -> Result<Json<DecisionView>, ApiError> {
    Ok(Json(state.service.decision(&caller.actor(), id).await?))
}
