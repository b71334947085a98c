//! Bearer-token authentication and role checks (`operations.md` §7).
//!
//! [`Caller`] is an extractor: a handler that takes it requires a valid,
//! unrevoked token (401 otherwise, with `WWW-Authenticate`). The handler then
//! states the roles it admits with [`Caller::require`] (403 otherwise).

use crate::access::{Role, hash_token};
use crate::api::problem::ApiError;
use crate::api::state::AppState;
use crate::service::Actor;
use axum::extract::FromRequestParts;
use axum::http::header;
use axum::http::request::Parts;
use serde::Serialize;
use utoipa::ToSchema;
use uuid::Uuid;

/// The authenticated caller of a request.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Caller {
    /// Id of the token used.
    pub token_id: Uuid,
    /// Label given to the token at creation.
    pub name: String,
    /// The token's role.
    pub role: Role,
    /// The request's id (`x-request-id`).
    #[serde(skip)]
    pub request_id: Option<String>,
}

impl Caller {
    /// The caller as the use cases know it.
    pub fn actor(&self) -> Actor {
        Actor {
            token_id: self.token_id,
            role: self.role,
            request_id: self.request_id.clone(),
        }
    }

    /// Admit the caller only if its role is one of `roles` (the rule of
    /// [`Actor::require`]).
    pub fn require(&self, roles: &[Role]) -> Result<(), ApiError> {
        Ok(self.actor().require(roles)?)
    }
}

impl FromRequestParts<AppState> for Caller {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<Self, Self::Rejection> {
        let token = bearer_token(parts)?;
        let record = state
            .store
            .token_by_hash(&hash_token(token))
            .await?
            .filter(|t| t.revoked_at.is_none())
            .ok_or_else(|| ApiError::unauthorized("the bearer token is unknown or revoked"))?;
        let caller = Caller {
            token_id: record.id,
            name: record.name,
            role: record.role,
            request_id: parts
                .headers
                .get(&crate::api::middleware::REQUEST_ID)
                .and_then(|v| v.to_str().ok())
                .map(str::to_string),
        };
        tracing::Span::current().record("role", caller.role.as_str());
        Ok(caller)
    }
}

fn bearer_token(parts: &Parts) -> Result<&str, ApiError> {
    let value = parts
        .headers
        .get(header::AUTHORIZATION)
        .ok_or_else(|| ApiError::unauthorized("send `Authorization: Bearer <token>`"))?
        .to_str()
        .map_err(|_| ApiError::unauthorized("the Authorization header is not valid text"))?;
    match value.split_once(' ') {
        Some((scheme, token))
            if scheme.eq_ignore_ascii_case("bearer") && !token.trim().is_empty() =>
        {
            Ok(token.trim())
        }
        _ => Err(ApiError::unauthorized(
            "the Authorization scheme must be Bearer",
        )),
    }
}
