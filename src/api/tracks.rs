//! `POST /v1/vortex-tracks`: a vortex track in, the stored recommendations
//! out ([`crate::service::submit`]).

use crate::api::auth::Caller;
use crate::api::extract::ApiJson;
use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::ops::track::VortexTrack;
use crate::service::submit::{Submitted, TrackResponse};
use axum::Json;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode};

/// Submit one radar detection of one vortex (dispatchers).
///
/// Answers with the recommendation for every affected section, each stored
/// as a decision before the answer is sent. A retry with the same (radar,
/// vortex, observation time) and body returns the stored answer (200); the
/// same identity with another body is 409.
#[utoipa::path(post, path = "/v1/vortex-tracks", tag = "decisions",
    security(("bearer" = [])),
    request_body = VortexTrack,
    responses(
        (status = 201, description = "Assessed and stored", body = TrackResponse),
        (status = 200, description = "A retry: the stored answer", body = TrackResponse),
        problem::MalformedJson,
        problem::Unauthorized,
        problem::NotDispatcher,
        problem::TrackConflict,
        problem::BodyTooLarge,
        problem::NotJson,
        problem::InvalidTrack,
        problem::TrackNotStored,
    ))]
pub async fn submit_track(
    caller: Caller,
    State(state): State<AppState>,
    ApiJson(track): ApiJson<VortexTrack>,
) -> Result<(StatusCode, HeaderMap, Json<TrackResponse>), ApiError> {
    Ok(
        match state.service.submit_track(&caller.actor(), track).await? {
            Submitted::Created(answer) => (StatusCode::CREATED, HeaderMap::new(), Json(answer)),
            Submitted::Retry(answer) => {
                let mut headers = HeaderMap::new();
                headers.insert("idempotent-replay", HeaderValue::from_static("true"));
                (StatusCode::OK, headers, Json(answer))
            }
        },
    )
}
