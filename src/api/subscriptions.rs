//! Webhook subscriptions (administrators; [`crate::service::subscriptions`],
//! delivery in [`crate::webhook`], `docs/events.md`).

use crate::api::auth::Caller;
use crate::api::extract::{ApiJson, ApiPath, ApiQuery};
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::service::subscriptions::{
    CreatedSubscription, DeliveryPage, PutSubscription, SubscriptionRequest, SubscriptionSecret,
    SubscriptionView,
};
use axum::Json;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use utoipa::IntoParams;

/// `?limit=N`.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct DeliveriesQuery {
    /// How many attempts, newest first: 1–1000 (default 100).
    #[param(minimum = 1, maximum = 1000)]
    pub limit: Option<i64>,
}

/// Create a subscription (201, with its secret, shown once; its cursor
/// starts at the newest event, so it receives the events recorded after
/// it) or change its URL and filters (200; secret and cursor kept, a
/// pending retry is tried at once). Each event passing the filters is
/// POSTed to `url`, signed (`Tornado-Guard-Signature`), at least once and
/// in event-id order.
#[utoipa::path(put, path = "/v1/subscriptions/{id}", tag = "events",
    security(("bearer" = [])),
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Subscription id")),
    request_body = SubscriptionRequest,
    responses(
        (status = 201, description = "Created; the secret is shown once", body = CreatedSubscription),
        (status = 200, description = "Changed", body = SubscriptionView),
        problem::MalformedJsonOrId,
        problem::Unauthorized,
        problem::NotAdmin,
        problem::BodyTooLarge,
        problem::NotJson,
        problem::InvalidSubscription,
        problem::DbUnavailableNothingStored,
    ))]
pub async fn put_subscription(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
    ApiJson(request): ApiJson<SubscriptionRequest>,
) -> Result<Response, ApiError> {
    let put = state
        .service
        .put_subscription(&caller.actor(), &id, request)
        .await?;
    Ok(match put {
        PutSubscription::Created(created) => (StatusCode::CREATED, Json(created)).into_response(),
        PutSubscription::Changed(view) => Json(view).into_response(),
    })
}

/// One subscription (never its secret).
#[utoipa::path(get, path = "/v1/subscriptions/{id}", tag = "events",
    security(("bearer" = [])),
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Subscription id")),
    responses(
        (status = 200, description = "The subscription, its cursor and retry state", body = SubscriptionView),
        problem::Unauthorized,
        problem::NotAdmin,
        problem::NoSuchSubscription,
        problem::InvalidSubscription,
        problem::DbUnavailable,
    ))]
pub async fn get_subscription(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> Result<Json<SubscriptionView>, ApiError> {
    Ok(Json(
        state.service.subscription(&caller.actor(), &id).await?,
    ))
}

/// Delete a subscription and its delivery attempts; no more deliveries.
#[utoipa::path(delete, path = "/v1/subscriptions/{id}", tag = "events",
    security(("bearer" = [])),
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Subscription id")),
    responses(
        (status = 204, description = "Deleted"),
        problem::Unauthorized,
        problem::NotAdmin,
        problem::NoSuchSubscription,
        problem::InvalidSubscription,
        problem::DbUnavailable,
    ))]
pub async fn delete_subscription(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> Result<StatusCode, ApiError> {
    state
        .service
        .delete_subscription(&caller.actor(), &id)
        .await?;
    Ok(StatusCode::NO_CONTENT)
}

/// Every subscription, by id.
#[utoipa::path(get, path = "/v1/subscriptions", tag = "events",
    security(("bearer" = [])),
    responses(
        (status = 200, description = "Every subscription", body = [SubscriptionView]),
        problem::Unauthorized,
        problem::NotAdmin,
        problem::DbUnavailable,
    ))]
pub async fn list_subscriptions(
    caller: Caller,
    State(state): State<AppState>,
) -> Result<Json<Vec<SubscriptionView>>, ApiError> {
    Ok(Json(state.service.subscriptions(&caller.actor()).await?))
}

/// Replace the subscription's signing secret; the new one is shown once
/// and signs every delivery from now on.
#[utoipa::path(post, path = "/v1/subscriptions/{id}/secret", tag = "events",
    security(("bearer" = [])),
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Subscription id")),
    responses(
        (status = 200, description = "The new secret, shown once", body = SubscriptionSecret),
        problem::Unauthorized,
        problem::NotAdmin,
        problem::NoSuchSubscription,
        problem::InvalidSubscription,
        problem::DbUnavailableNothingStored,
    ))]
pub async fn rotate_secret(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
) -> Result<Json<SubscriptionSecret>, ApiError> {
    let secret = state
        .service
        .rotate_subscription_secret(&caller.actor(), &id)
        .await?;
    Ok(Json(secret))
}

/// The subscription's delivery attempts, newest first: event id, attempt
/// number, time, duration, the receiver's status or the error, and when
/// the next attempt is due.
#[utoipa::path(get, path = "/v1/subscriptions/{id}/deliveries", tag = "events",
    security(("bearer" = [])),
    params(("id" = String, Path, pattern = "^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$", description = "Subscription id"), DeliveriesQuery),
    responses(
        (status = 200, description = "Attempts, newest first", body = DeliveryPage),
        problem::BadQuery,
        problem::Unauthorized,
        problem::NotAdmin,
        problem::NoSuchSubscription,
        problem::InvalidSubscription,
        problem::DbUnavailable,
    ))]
pub async fn deliveries(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<String>,
    ApiQuery(q): ApiQuery<DeliveriesQuery>,
) -> Result<Json<DeliveryPage>, ApiError> {
    let page = state
        .service
        .subscription_deliveries(&caller.actor(), &id, q.limit.unwrap_or(100))
        .await
        .map_err(|e| ApiError::from_service(e, "/query"))?;
    Ok(Json(page))
}
