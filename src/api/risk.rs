//! `POST /v1/risk/runs`, `GET /v1/risk/runs/{id}`,
//! `GET /v1/risk/runs/{id}/sections.csv`: tornado risk runs of a line, a
//! job run in the background by one instance ([`crate::service::risk_runs`],
//! `docs/risk.md`).

use crate::api::auth::Caller;
use crate::api::extract::{ApiJson, ApiPath};
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::service::risk_runs::{RiskRunRequest, RiskRunView};
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use uuid::Uuid;

/// Ask for a risk run (administrators): the annual probability that a
/// train is overturned per section of a stored line, under a region's
/// tornado climatology, with and without the radar rule.
///
/// The line, its rolling stock, the SPC record and the configuration are
/// checked and recorded (the inputs of the answer reproduce the run with
/// `tornado-guard risk run`); the run is queued and computed by one
/// instance in the background. 202 with the run; follow `Location`.
/// `tornadoes` above this instance's bound (`--risk-max-tornadoes`) is 422.
#[utoipa::path(post, path = "/v1/risk/runs", tag = "risk",
    security(("bearer" = [])),
    request_body = RiskRunRequest,
    responses(
        (status = 202, description = "Queued", body = RiskRunView, headers(("Location" = String))),
        problem::MalformedJson,
        problem::Unauthorized,
        problem::NotAdmin,
        problem::NoSuchLine,
        problem::BodyTooLarge,
        problem::NotJson,
        problem::InvalidRiskRun,
        problem::RiskNotConfigured,
    ))]
pub async fn submit_run(
    caller: Caller,
    State(state): State<AppState>,
    ApiJson(request): ApiJson<RiskRunRequest>,
) -> Result<Response, ApiError> {
    let run = state
        .service
        .submit_risk_run(&caller.actor(), request)
        .await?;
    let location = HeaderValue::from_str(&format!("/v1/risk/runs/{}", run.id))
        .map_err(|e| ApiError::from(crate::service::ServiceError::internal(e)))?;
    Ok((
        StatusCode::ACCEPTED,
        [(header::LOCATION, location)],
        Json(run),
    )
        .into_response())
}

/// A risk run's state, progress and, when done, its result per section and
/// for the line with 95 % intervals (administrators, auditors).
#[utoipa::path(get, path = "/v1/risk/runs/{id}", tag = "risk",
    security(("bearer" = [])),
    params(("id" = Uuid, Path, description = "The run, as its POST answered")),
    responses(
        (status = 200, description = "The run", body = RiskRunView),
        problem::NotARunId,
        problem::Unauthorized,
        problem::MayNotReadRiskRuns,
        problem::NoSuchRiskRun,
        problem::DbUnavailable,
    ))]
pub async fn get_run(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
) -> Result<Json<RiskRunView>, ApiError> {
    Ok(Json(state.service.risk_run(&caller.actor(), id).await?))
}

/// A done run's CSV, one row per section: the same bytes as
/// `tornado-guard risk run` writes to `sections.csv` (administrators,
/// auditors); 409 while the run is not done.
#[utoipa::path(get, path = "/v1/risk/runs/{id}/sections.csv", tag = "risk",
    security(("bearer" = [])),
    params(("id" = Uuid, Path, description = "The run, as its POST answered")),
    responses(
        (status = 200, description = "The CSV", body = String, content_type = "text/csv"),
        problem::NotARunId,
        problem::Unauthorized,
        problem::MayNotReadRiskRuns,
        problem::NoSuchRiskRun,
        problem::RiskRunNotDone,
        problem::DbUnavailable,
    ))]
pub async fn get_run_csv(
    caller: Caller,
    State(state): State<AppState>,
    ApiPath(id): ApiPath<Uuid>,
) -> Result<Response, ApiError> {
    let csv = state.service.risk_run_csv(&caller.actor(), id).await?;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/csv; charset=utf-8"),
        )],
        csv,
    )
        .into_response())
}
