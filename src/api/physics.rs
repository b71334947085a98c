//! Direct access to the physics: the same computations as the CLI, over
//! HTTP, for any role. CPU-bound work runs on the blocking pool; each
//! computation is bounded in size by the physics module's own limits.

use crate::api::auth::Caller;
use crate::api::extract::ApiJson;
use crate::api::problem::{ApiError, FieldProblem, Problem};
use crate::physics::coefficients::{CoefficientSet, FieldError};
use crate::physics::encounter::Encounter;
use crate::physics::load_series::{DEFAULT_DT, LoadSeries, load_series};
use axum::Json;
use serde::Deserialize;
use std::sync::LazyLock;
use utoipa::ToSchema;

/// The shipped default coefficient set: commuter lead car on flat ground.
static DEFAULT_COEFFICIENTS: LazyLock<CoefficientSet> = LazyLock::new(|| {
    serde_json::from_str(include_str!(
        "../../data/coefficients/commuter-lead-car-flat.json"
    ))
    .expect("the shipped coefficient set parses")
});

/// A load time series request: the encounter file of `tornado-guard loads`,
/// with the optional coefficient set and step of its flags.
#[derive(Debug, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LoadsRequest {
    pub encounter: Encounter,
    /// Default: the shipped `commuter-lead-car-flat` set.
    #[serde(default)]
    pub coefficients: Option<CoefficientSet>,
    /// Sampling step, s (default 0.01).
    #[serde(default)]
    pub dt_s: Option<f64>,
}

/// Field errors of the physics, re-rooted in the request body.
fn physics_problems(errors: Vec<FieldError>, encounter_root: &str) -> ApiError {
    ApiError::validation(
        errors
            .into_iter()
            .map(|e| {
                let pointer =
                    if e.pointer.starts_with("/coefficients") || e.pointer.starts_with("/dt_s") {
                        e.pointer
                    } else {
                        format!("{encounter_root}{}", e.pointer)
                    };
                FieldProblem {
                    pointer,
                    detail: e.message,
                }
            })
            .collect(),
    )
}

/// Run CPU-bound work on the blocking pool.
pub async fn blocking<T: Send + 'static>(
    work: impl FnOnce() -> T + Send + 'static,
) -> Result<T, ApiError> {
    tokio::task::spawn_blocking(work)
        .await
        .map_err(|e| ApiError::internal(&e))
}

/// The aerodynamic load time series of a car running through a moving
/// vortex (`physics.md` §3–4); the same result as `tornado-guard loads`.
#[utoipa::path(post, path = "/v1/physics/loads", tag = "physics",
    security(("bearer" = [])),
    request_body = LoadsRequest,
    responses(
        (status = 200, description = "The load series", body = LoadSeries),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "No or unknown token", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not application/json", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid fields", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn loads(
    _caller: Caller,
    ApiJson(request): ApiJson<LoadsRequest>,
) -> Result<Json<LoadSeries>, ApiError> {
    let dt = request.dt_s.unwrap_or(DEFAULT_DT);
    let series = blocking(move || {
        let coefficients = request
            .coefficients
            .as_ref()
            .unwrap_or(&DEFAULT_COEFFICIENTS);
        load_series(&request.encounter, coefficients, dt)
    })
    .await?
    .map_err(|e| physics_problems(e, "/encounter"))?;
    Ok(Json(series))
}
