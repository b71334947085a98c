//! The audit chain and stored decisions.

use crate::access::Role;
use crate::api::auth::Caller;
use crate::api::extract::ApiPath;
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::audit::{GENESIS_HASH, StoredDecision, verify_links};
use axum::Json;
use axum::extract::State;
use serde::Serialize;
use utoipa::ToSchema;
use uuid::Uuid;

/// Links read per database round trip while verifying.
const VERIFY_PAGE: i64 = 1000;

/// Result of walking the whole chain.
#[derive(Debug, Serialize, ToSchema)]
pub struct ChainVerification {
    /// `intact` or `broken`.
    pub status: String,
    /// Links checked and found intact.
    pub verified: i64,
    /// Hash of the last intact link (the genesis hash for an empty chain).
    pub last_hash: String,
    /// The first broken link, if any.
    pub first_broken: Option<BrokenLinkView>,
}

#[derive(Debug, Serialize, ToSchema)]
pub struct BrokenLinkView {
    pub seq: i64,
    pub reason: String,
}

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
    caller.require(&[Role::Auditor])?;
    let mut last = (0i64, GENESIS_HASH.to_string());
    loop {
        let page = state.store.decisions_after(last.0, VERIFY_PAGE).await?;
        if page.is_empty() {
            break;
        }
        if let Err(broken) = verify_links(&mut last, &page) {
            tracing::error!(seq = broken.seq, reason = %broken.reason, "audit chain broken");
            return Ok(Json(ChainVerification {
                status: "broken".into(),
                verified: last.0,
                last_hash: last.1,
                first_broken: Some(BrokenLinkView {
                    seq: broken.seq,
                    reason: broken.reason,
                }),
            }));
        }
    }
    Ok(Json(ChainVerification {
        status: "intact".into(),
        verified: last.0,
        last_hash: last.1,
        first_broken: None,
    }))
}

/// A stored decision with its place in the chain.
#[derive(Debug, Serialize, ToSchema)]
pub struct DecisionView {
    pub seq: i64,
    pub hash: String,
    pub prev_hash: String,
    /// The full record: inputs, data versions, configuration, model and
    /// software version, intermediate values, results, actor, request id.
    #[schema(value_type = Object)]
    pub record: serde_json::Value,
}

impl DecisionView {
    pub fn from_stored(d: &StoredDecision) -> Result<Self, ApiError> {
        Ok(DecisionView {
            seq: d.seq,
            hash: d.hash.clone(),
            prev_hash: d.prev_hash.clone(),
            record: serde_json::from_str(&d.record).map_err(|e| ApiError::internal(&e))?,
        })
    }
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
    caller.require(&[Role::Auditor, Role::Operator, Role::Dispatcher])?;
    let d = state
        .store
        .decision(id)
        .await?
        .ok_or_else(|| ApiError::not_found(format!("no decision {id}")))?;
    Ok(Json(DecisionView::from_stored(&d)?))
}

/// Fill in the chain hashes of decisions named by id.
pub async fn fill_audit_hashes<'a>(
    store: &dyn crate::store::Store,
    slots: impl Iterator<Item = (Uuid, &'a mut String)>,
) -> Result<(), ApiError> {
    for (id, hash) in slots {
        let d = store.decision(id).await?.ok_or_else(|| {
            ApiError::internal(&format!("decision {id} of a stored answer is missing"))
        })?;
        *hash = d.hash;
    }
    Ok(())
}
