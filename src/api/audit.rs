//! Stored decisions, the hash chain ([`crate::service::decisions`]), its
//! signed checkpoints and Merkle proofs ([`crate::service::checkpoint`]).

use crate::api::auth::Caller;
use crate::api::extract::{ApiPath, ApiQuery};
use crate::api::problem::{self, ApiError, FieldProblem};
use crate::api::state::AppState;
use crate::audit::checkpoint::Checkpoint;
use crate::service::checkpoint::{ConsistencyProofView, InclusionProofView};
use crate::service::decisions::{ChainVerification, DecisionView};
use axum::Json;
use axum::extract::State;
use serde::Deserialize;
use utoipa::IntoParams;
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

/// A signed checkpoint of the chain's head: its size and Merkle root,
/// signed with the service's Ed25519 key (auditors). Keep it: a later chain
/// that is shorter, or whose first `tree_size` entries have another root,
/// was truncated or rewritten.
#[utoipa::path(get, path = "/v1/audit/checkpoint", tag = "audit",
    security(("bearer" = [])),
    responses(
        (status = 200, description = "The signed checkpoint of the current head", body = Checkpoint),
        problem::Unauthorized,
        problem::NotAuditor,
        problem::ChainHasHole,
        problem::CheckpointUnavailable,
    ))]
pub async fn checkpoint(
    caller: Caller,
    State(state): State<AppState>,
) -> Result<Json<Checkpoint>, ApiError> {
    Ok(Json(state.service.checkpoint(&caller.actor()).await?))
}

/// `?decision=…&tree_size=…`.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct InclusionQuery {
    /// Decision id.
    #[param(value_type = Uuid, required = true)]
    pub decision: Option<String>,
    /// Size of the tree (a checkpoint's `tree_size`), at least the decision's seq.
    #[param(value_type = u64, minimum = 1, required = true)]
    pub tree_size: Option<String>,
}

/// The inclusion proof of a decision in the tree of size `tree_size`
/// (RFC 9162 §2.1.3; auditors).
#[utoipa::path(get, path = "/v1/audit/proof/inclusion", tag = "audit",
    security(("bearer" = [])),
    params(InclusionQuery),
    responses(
        (status = 200, description = "The audit path", body = InclusionProofView),
        problem::BadQuery,
        problem::Unauthorized,
        problem::NotAuditor,
        problem::NoSuchDecision,
        problem::ChainHasHole,
        problem::InvalidProofQuery,
        problem::DbUnavailable,
    ))]
pub async fn inclusion_proof(
    caller: Caller,
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<InclusionQuery>,
) -> Result<Json<InclusionProofView>, ApiError> {
    let (decision, tree_size) = both(
        query_value::<Uuid>("decision", q.decision, "a decision id (UUID)"),
        query_value::<u64>("tree_size", q.tree_size, "an integer ≥ 1"),
    )?;
    let proof = state
        .service
        .inclusion_proof(&caller.actor(), decision, tree_size)
        .await
        .map_err(|e| ApiError::from_service(e, "/query"))?;
    Ok(Json(proof))
}

/// `?from=…&to=…`.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct ConsistencyQuery {
    /// Size of the older tree (a kept checkpoint's `tree_size`).
    #[param(value_type = u64, minimum = 1, required = true)]
    pub from: Option<String>,
    /// Size of the newer tree, at least `from` and at most the chain's size.
    #[param(value_type = u64, minimum = 1, required = true)]
    pub to: Option<String>,
}

/// The consistency proof from the tree of size `from` to the tree of size
/// `to` (RFC 9162 §2.1.4; auditors).
#[utoipa::path(get, path = "/v1/audit/proof/consistency", tag = "audit",
    security(("bearer" = [])),
    params(ConsistencyQuery),
    responses(
        (status = 200, description = "The consistency path", body = ConsistencyProofView),
        problem::BadQuery,
        problem::Unauthorized,
        problem::NotAuditor,
        problem::ChainHasHole,
        problem::InvalidProofQuery,
        problem::DbUnavailable,
    ))]
pub async fn consistency_proof(
    caller: Caller,
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<ConsistencyQuery>,
) -> Result<Json<ConsistencyProofView>, ApiError> {
    let (from, to) = both(
        query_value::<u64>("from", q.from, "an integer ≥ 1"),
        query_value::<u64>("to", q.to, "an integer ≥ 1"),
    )?;
    let proof = state
        .service
        .consistency_proof(&caller.actor(), from, to)
        .await
        .map_err(|e| ApiError::from_service(e, "/query"))?;
    Ok(Json(proof))
}

/// A required query parameter parsed as `T`, or the problem naming it
/// (`/query/NAME`): missing and unparsable values are 422 like out-of-range ones.
fn query_value<T: std::str::FromStr>(
    name: &str,
    value: Option<String>,
    expected: &str,
) -> Result<T, FieldProblem> {
    let problem = |detail: String| FieldProblem {
        pointer: format!("/query/{name}"),
        detail,
    };
    let value = value.ok_or_else(|| problem("is required".into()))?;
    value
        .parse()
        .map_err(|_| problem(format!("must be {expected}, got `{value}`")))
}

/// Both values, or a 422 naming every bad one.
fn both<A, B>(a: Result<A, FieldProblem>, b: Result<B, FieldProblem>) -> Result<(A, B), ApiError> {
    match (a, b) {
        (Ok(a), Ok(b)) => Ok((a, b)),
        (a, b) => Err(ApiError::validation(
            [a.err(), b.err()].into_iter().flatten().collect(),
        )),
    }
}
