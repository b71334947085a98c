//! The HTTP API: router, middleware stack, OpenAPI document.
//!
//! Layers, outermost first: request id (set, then propagated to the
//! response) → tracing span → problem details → metrics → body limit →
//! timeout (`request_timeout_s`; for replay, at least `dynamic_budget_s`,
//! since replaying an escalation re-runs its simulations) → routes. Health endpoints and the OpenAPI document need no token;
//! everything else does.

pub mod audit;
pub mod auth;
pub mod dynamic;
pub mod extract;
pub mod health;
pub mod lines;
pub mod master;
pub mod metrics;
pub mod middleware;
pub mod physics;
pub mod problem;
pub mod replay;
pub mod rolling_stock;
pub mod state;
pub mod status;
pub mod tokens;
pub mod tracks;

use crate::api::problem::{ApiError, Problem};
use crate::api::state::AppState;
use axum::Router;
use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use tower::ServiceBuilder;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use utoipa::OpenApi;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};

/// The OpenAPI 3.1 document: the service's contract.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "tornado-guard",
        description = "Tornado overturning guard: vortex tracks in, STOP / RESTRICT / CONTINUE per line section out. Errors are RFC 9457 problem+json.",
        license(name = "Apache-2.0")
    ),
    paths(
        health::healthz,
        health::readyz,
        tokens::whoami,
        tokens::list_tokens,
        tokens::create_token,
        lines::put_line,
        lines::get_line,
        lines::list_lines,
        lines::get_section,
        rolling_stock::put_rolling_stock,
        rolling_stock::get_rolling_stock,
        rolling_stock::list_rolling_stock,
        audit::get_decision,
        audit::verify,
        physics::loads,
        physics::rtri,
        physics::rtri_curve,
        physics::encounters,
        tracks::submit_track,
        dynamic::get_dynamic_check,
        status::get_section_status,
        status::get_line_status,
        status::release,
        status::list_decisions,
        replay::replay,
        metrics_text,
        openapi_json,
    ),
    components(schemas(Problem, problem::FieldProblem)),
    modifiers(&BearerAuth),
    tags(
        (name = "health", description = "Liveness and readiness"),
        (name = "access", description = "Tokens and roles"),
        (name = "master data", description = "Lines, sections and rolling stock, every version kept"),
        (name = "decisions", description = "Vortex tracks in, STOP / RESTRICT / CONTINUE per section out"),
        (name = "audit", description = "Stored decisions and the hash chain"),
        (name = "physics", description = "The physical models, directly"),
        (name = "meta", description = "Metrics and the API contract"),
    )
)]
pub struct ApiDoc;

struct BearerAuth;

impl utoipa::Modify for BearerAuth {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
        );
    }
}

/// The OpenAPI document as pretty JSON with a trailing newline, exactly as
/// committed in `openapi/openapi.json`.
pub fn openapi_document() -> String {
    let mut doc = ApiDoc::openapi()
        .to_pretty_json()
        .expect("the OpenAPI document serialises");
    doc.push('\n');
    doc
}

/// Build the application router on `state`.
pub fn router(state: AppState) -> Router {
    let config = state.config.clone();
    let routes = Router::new()
        .route("/healthz", get(health::healthz))
        .route("/readyz", get(health::readyz))
        .route("/metrics", get(metrics_text))
        .route("/v1/openapi.json", get(openapi_json))
        .route("/v1/whoami", get(tokens::whoami))
        .route(
            "/v1/tokens",
            get(tokens::list_tokens).post(tokens::create_token),
        )
        .route("/v1/lines", get(lines::list_lines))
        .route("/v1/lines/{id}", get(lines::get_line).put(lines::put_line))
        .route("/v1/sections/{id}", get(lines::get_section))
        .route("/v1/rolling-stock", get(rolling_stock::list_rolling_stock))
        .route(
            "/v1/rolling-stock/{id}",
            get(rolling_stock::get_rolling_stock).put(rolling_stock::put_rolling_stock),
        )
        .route("/v1/decisions", get(status::list_decisions))
        .route("/v1/decisions/{id}", get(audit::get_decision))
        .route("/v1/decisions/{id}/release", post(status::release))
        .route("/v1/sections/{id}/status", get(status::get_section_status))
        .route("/v1/status", get(status::get_line_status))
        .route("/v1/dynamic-checks/{id}", get(dynamic::get_dynamic_check))
        .route("/v1/audit/verify", get(audit::verify))
        .route("/v1/physics/loads", post(physics::loads))
        .route("/v1/physics/rtri", post(physics::rtri))
        .route("/v1/physics/rtri/curve", post(physics::rtri_curve))
        .route("/v1/physics/encounters", post(physics::encounters))
        .route("/v1/vortex-tracks", post(tracks::submit_track))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::SERVICE_UNAVAILABLE,
            config.request_timeout(),
        ));
    // Replaying an escalation re-runs its simulations: it may take as long as
    // the dynamic check was allowed to.
    let replay_timeout = config
        .request_timeout()
        .max(std::time::Duration::from_secs_f64(
            state.service.config.dynamic_budget_s,
        ));
    let long_routes = Router::new()
        .route("/v1/decisions/{id}/replay", post(replay::replay))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::SERVICE_UNAVAILABLE,
            replay_timeout,
        ));
    routes
        .merge(long_routes)
        .fallback(not_found)
        .layer(DefaultBodyLimit::max(config.body_limit_bytes))
        .layer(axum::middleware::from_fn_with_state(
            state.metrics.clone(),
            metrics::track,
        ))
        .layer(axum::middleware::from_fn(middleware::problem_details))
        .layer(
            ServiceBuilder::new()
                .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
                .layer(
                    TraceLayer::new_for_http()
                        .make_span_with(request_span)
                        .on_response(DefaultOnResponse::new().level(tracing::Level::INFO)),
                )
                .layer(PropagateRequestIdLayer::x_request_id()),
        )
        .with_state(state)
}

/// The tracing span of one request, carrying its id, method and route.
fn request_span(request: &Request) -> tracing::Span {
    let request_id = request
        .headers()
        .get(&middleware::REQUEST_ID)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("-");
    let route = request
        .extensions()
        .get::<axum::extract::MatchedPath>()
        .map(|p| p.as_str())
        .unwrap_or("unmatched");
    tracing::info_span!("request", request_id, method = %request.method(), route, role = tracing::field::Empty)
}

async fn not_found(request: Request) -> ApiError {
    ApiError::not_found(format!(
        "no route for {} {}",
        request.method(),
        request.uri().path()
    ))
}

/// Prometheus metrics in the text exposition format (any role).
#[utoipa::path(get, path = "/metrics", tag = "meta",
    security(("bearer" = [])),
    responses(
        (status = 200, description = "Prometheus text format", body = String, content_type = "text/plain; version=0.0.4"),
        (status = 401, description = "No or unknown token", body = Problem, content_type = "application/problem+json"),
    ))]
async fn metrics_text(_caller: auth::Caller, State(state): State<AppState>) -> Response {
    let mut response = state.metrics.render().into_response();
    response.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
    );
    response
}

/// This document (no token needed: it holds no operational data).
#[utoipa::path(get, path = "/v1/openapi.json", tag = "meta",
    responses((status = 200, description = "The OpenAPI 3.1 document", body = Object)))]
async fn openapi_json() -> Response {
    let mut response = openapi_document().into_response();
    response.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    response
}
