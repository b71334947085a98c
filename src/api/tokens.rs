//! Who the caller is, and the token list for administrators.

use crate::access::Role;
use crate::api::auth::Caller;
use crate::api::extract::ApiJson;
use crate::api::problem::{self, ApiError, FieldProblem};
use crate::api::state::AppState;
use crate::store::{TokenRecord, new_token};
use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use uuid::Uuid;

/// A token as the API shows it: never the token or its hash.
#[derive(Debug, Serialize, ToSchema)]
pub struct TokenInfo {
    pub id: Uuid,
    pub name: String,
    pub role: Role,
    /// RFC 3339 UTC.
    pub created_at: String,
    /// RFC 3339 UTC, when revoked.
    pub revoked_at: Option<String>,
}

/// The caller's own token id, label and role.
#[utoipa::path(get, path = "/v1/whoami", tag = "access",
    security(("bearer" = [])),
    responses(
        (status = 200, description = "The authenticated caller", body = Caller),
        problem::Unauthorized,
    ))]
pub async fn whoami(caller: Caller) -> Json<Caller> {
    Json(caller)
}

/// All tokens (administrators only).
#[utoipa::path(get, path = "/v1/tokens", tag = "access",
    security(("bearer" = [])),
    responses(
        (status = 200, description = "Every token, oldest first", body = [TokenInfo]),
        problem::Unauthorized,
        problem::NotAdmin,
        problem::DbUnavailable,
    ))]
pub async fn list_tokens(
    caller: Caller,
    State(state): State<AppState>,
) -> Result<Json<Vec<TokenInfo>>, ApiError> {
    caller.require(&[Role::Admin])?;
    let tokens = state
        .store
        .list_tokens()
        .await?
        .into_iter()
        .map(token_info)
        .collect();
    Ok(Json(tokens))
}

fn token_info(t: TokenRecord) -> TokenInfo {
    TokenInfo {
        id: t.id,
        name: t.name,
        role: t.role,
        created_at: rfc3339(t.created_at),
        revoked_at: t.revoked_at.map(rfc3339),
    }
}

/// RFC 3339 text of a UTC time.
pub fn rfc3339(t: time::OffsetDateTime) -> String {
    t.format(&time::format_description::well_known::Rfc3339)
        .unwrap_or_default()
}

/// A token to create.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct NewTokenRequest {
    /// A label saying who or what holds the token (1–200 characters, not blank).
    #[schema(
        max_length = 200,
        pattern = "[^\\u0009-\\u000D\\u0020\\u0085\\u00A0\\u1680\\u2000-\\u200A\\u2028\\u2029\\u202F\\u205F\\u3000]"
    )]
    pub name: String,
    pub role: Role,
}

/// A created token: the only time the token itself is shown.
#[derive(Debug, Serialize, ToSchema)]
pub struct CreatedToken {
    #[serde(flatten)]
    pub info: TokenInfo,
    /// The bearer token. Store it now: only its hash is kept.
    pub token: String,
}

/// Create a token (administrators only).
#[utoipa::path(post, path = "/v1/tokens", tag = "access",
    security(("bearer" = [])),
    request_body = NewTokenRequest,
    responses(
        (status = 201, description = "Created; the token is shown once", body = CreatedToken),
        problem::MalformedJson,
        problem::Unauthorized,
        problem::NotAdmin,
        problem::BodyTooLarge,
        problem::NotJson,
        problem::InvalidFields,
        problem::DbUnavailableNothingStored,
    ))]
pub async fn create_token(
    caller: Caller,
    State(state): State<AppState>,
    ApiJson(request): ApiJson<NewTokenRequest>,
) -> Result<(StatusCode, Json<CreatedToken>), ApiError> {
    caller.require(&[Role::Admin])?;
    // The length is of the name as sent (the contract's `maxLength`).
    let too_long = request.name.chars().count() > 200;
    let name = request.name.trim();
    if name.is_empty() || too_long {
        return Err(ApiError::validation(vec![FieldProblem {
            pointer: "/name".into(),
            detail: "must be 1 to 200 characters".into(),
        }]));
    }
    let (record, token) = new_token(name, request.role);
    state.store.insert_token(&record).await?;
    tracing::info!(token_id = %record.id, role = %record.role, by = %caller.token_id, "token created");
    Ok((
        StatusCode::CREATED,
        Json(CreatedToken {
            info: token_info(record),
            token,
        }),
    ))
}
