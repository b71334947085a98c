//! `POST /v1/radar/nexrad-level3`: a NEXRAD Level-III product in (the file
//! as the radar distributes it), every track's stored recommendations out
//! ([`crate::service::radar`]).

use crate::api::auth::Caller;
use crate::api::extract::{ApiQuery, body_rejection};
use crate::api::problem::{self, ApiError, FieldProblem};
use crate::api::state::AppState;
use crate::service::radar::{Ingested, ProductResponse};
use axum::Json;
use axum::body::Bytes;
use axum::extract::{FromRequest, Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use serde::Deserialize;
use utoipa::IntoParams;

/// `?retime=true|false`.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
#[serde(deny_unknown_fields)]
pub struct IngestQuery {
    /// Move every time of the product's tracks by the whole seconds from
    /// its volume scan time to now (a historic product, a drill). Default
    /// false: a live product's tracks keep the radar's times, and the
    /// service refuses a track far from its clock.
    #[param(value_type = bool, required = false)]
    pub retime: Option<String>,
}

/// The request body: the product's bytes, declared `application/octet-stream`.
pub struct OctetStream(pub Bytes);

impl<S: Send + Sync> FromRequest<S> for OctetStream {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        let declared = req
            .headers()
            .get(header::CONTENT_TYPE)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.split(';').next())
            .is_some_and(|m| m.trim().eq_ignore_ascii_case("application/octet-stream"));
        if !declared {
            let mut e = ApiError::bad_request(
                "send the product as `Content-Type: application/octet-stream`",
            );
            e.status = StatusCode::UNSUPPORTED_MEDIA_TYPE;
            e.kind = "unsupported-media-type";
            e.title = "The request body must be application/octet-stream";
            return Err(e);
        }
        let bytes = Bytes::from_request(req, state)
            .await
            .map_err(body_rejection)?;
        Ok(OctetStream(bytes))
    }
}

/// Submit a NEXRAD Level-III product, 141 (mesocyclone detection) or 61
/// (tornado vortex signature) (dispatchers).
///
/// The body is the product file as distributed (WMO/AWIPS header first),
/// at most the service's body limit (`TG_BODY_LIMIT_BYTES`, default
/// 1 048 576 bytes; the shared products are 1–9 kB). The product is
/// decoded, mapped to vortex tracks and stored; every track is then
/// submitted as by `POST /v1/vortex-tracks`, each decision recording the
/// product's SHA-256. 201 with each track's answer (none: the scan found
/// nothing); the same product again (same SHA-256) is 200 with the stored
/// answers. A product that does not decode or map is 422 naming the block
/// and the byte offset, and nothing is stored.
#[utoipa::path(post, path = "/v1/radar/nexrad-level3", tag = "decisions",
    security(("bearer" = [])),
    params(IngestQuery),
    request_body(content = Vec<u8>, content_type = "application/octet-stream",
        description = "The Level-III product file, at most the body limit (default 1 048 576 bytes)"),
    responses(
        (status = 201, description = "Stored, every track assessed", body = ProductResponse),
        (status = 200, description = "Received before: the stored answers", body = ProductResponse),
        problem::BadQuery,
        problem::Unauthorized,
        problem::NotDispatcher,
        problem::TrackConflict,
        problem::BodyTooLarge,
        problem::NotOctetStream,
        problem::InvalidProduct,
        problem::TrackNotStored,
    ))]
pub async fn submit_product(
    caller: Caller,
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<IngestQuery>,
    OctetStream(body): OctetStream,
) -> Result<(StatusCode, HeaderMap, Json<ProductResponse>), ApiError> {
    let retime = match q.retime.as_deref() {
        None | Some("false") => false,
        Some("true") => true,
        Some(other) => {
            return Err(ApiError::validation(vec![FieldProblem {
                pointer: "/query/retime".into(),
                detail: format!("must be true or false, got `{other}`"),
            }]));
        }
    };
    let ingested = state
        .service
        .ingest_radar_product(&caller.actor(), body.to_vec(), retime)
        .await?;
    Ok(match ingested {
        Ingested::Created(answer) => (StatusCode::CREATED, HeaderMap::new(), Json(answer)),
        Ingested::Repeat(answer) => {
            let mut headers = HeaderMap::new();
            headers.insert("idempotent-replay", HeaderValue::from_static("true"));
            (StatusCode::OK, headers, Json(answer))
        }
    })
}
