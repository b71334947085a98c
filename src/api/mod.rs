//! The HTTP API: router, middleware stack, OpenAPI document.
//!
//! Layers, outermost first: request id (set, then propagated to the
//! response) → tracing span → problem details → metrics → body limit →
//! timeout (`request_timeout_s`; for replay, at least `dynamic_budget_s`,
//! since replaying an escalation re-runs its simulations) → routes. Health endpoints and the OpenAPI document need no token;
//! everything else does; nor do the console's page and assets, which hold
//! no data ([`console`]).

pub mod audit;
pub mod auth;
pub mod console;
pub mod dynamic;
pub mod events;
pub mod extract;
pub mod health;
pub mod json_pointer;
pub mod lines;
pub mod master;
pub mod metrics;
pub mod middleware;
pub mod physics;
pub mod problem;
pub mod radar;
pub mod replay;
pub mod risk;
pub mod rolling_stock;
pub mod state;
pub mod status;
pub mod subscriptions;
pub mod tokens;
pub mod tracks;

use crate::api::problem::{ApiError, Problem};
use crate::api::state::AppState;
use axum::Router;
use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use std::sync::LazyLock;
use tower::ServiceBuilder;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use utoipa::OpenApi;
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// The OpenAPI 3.1 document's frame: info, shared components, security and
/// tags. Its paths come from the routes themselves (see [`api_routes`]).
#[derive(OpenApi)]
#[openapi(
    info(
        title = "tornado-guard",
        description = "Tornado overturning guard: vortex tracks in, STOP / RESTRICT / CONTINUE per line section out. Errors are RFC 9457 problem+json.",
        license(name = "Apache-2.0")
    ),
    components(schemas(Problem, problem::FieldProblem)),
    modifiers(&BearerAuth),
    tags(
        (name = "health", description = "Liveness and readiness"),
        (name = "access", description = "Tokens and roles"),
        (name = "master data", description = "Lines, sections and rolling stock, every version kept"),
        (name = "decisions", description = "Vortex tracks in, STOP / RESTRICT / CONTINUE per section out"),
        (name = "audit", description = "Stored decisions and the hash chain"),
        (name = "events", description = "What changed, once per change, in commit order: JSON pages, a Server-Sent Events stream, and signed webhooks to subscribed receivers (docs/events.md)"),
        (name = "physics", description = "The physical models, directly"),
        (name = "risk", description = "Tornado risk of a line: Monte Carlo runs over the SPC record, in the background (docs/risk.md)"),
        (name = "meta", description = "Metrics and the API contract"),
        (name = "console", description = "The operator console: a page and its assets, no data (docs/console.md)"),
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

/// Every route, registered once with its OpenAPI path: first those under the
/// request timeout, then the replay route, which gets a longer one. Neither
/// carries layers yet: [`router`] adds them, [`openapi`] reads the paths.
fn api_routes() -> (OpenApiRouter<AppState>, OpenApiRouter<AppState>) {
    let routes = OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(health::healthz))
        .routes(routes!(health::readyz))
        .routes(routes!(tokens::whoami))
        .routes(routes!(tokens::list_tokens, tokens::create_token))
        .routes(routes!(lines::put_line, lines::get_line))
        .routes(routes!(lines::list_lines))
        .routes(routes!(lines::get_section))
        .routes(routes!(
            rolling_stock::put_rolling_stock,
            rolling_stock::get_rolling_stock
        ))
        .routes(routes!(rolling_stock::list_rolling_stock))
        .routes(routes!(audit::get_decision))
        .routes(routes!(audit::verify))
        .routes(routes!(audit::checkpoint))
        .routes(routes!(audit::inclusion_proof))
        .routes(routes!(audit::consistency_proof))
        .routes(routes!(physics::loads))
        .routes(routes!(physics::rtri))
        .routes(routes!(physics::rtri_curve))
        .routes(routes!(physics::encounters))
        .routes(routes!(tracks::submit_track))
        .routes(routes!(radar::submit_product))
        .routes(routes!(dynamic::get_dynamic_check))
        .routes(routes!(risk::submit_run))
        .routes(routes!(risk::get_run))
        .routes(routes!(risk::get_run_csv))
        .routes(routes!(status::get_section_status))
        .routes(routes!(status::get_line_status))
        .routes(routes!(status::release))
        .routes(routes!(status::list_decisions))
        .routes(routes!(events::get_events))
        .routes(routes!(
            subscriptions::put_subscription,
            subscriptions::get_subscription,
            subscriptions::delete_subscription
        ))
        .routes(routes!(subscriptions::list_subscriptions))
        .routes(routes!(subscriptions::rotate_secret))
        .routes(routes!(subscriptions::deliveries))
        .routes(routes!(metrics_text))
        .routes(routes!(openapi_json))
        .routes(routes!(console::page))
        .routes(routes!(console::style))
        .routes(routes!(console::api_js))
        .routes(routes!(console::live_js))
        .routes(routes!(console::map_js))
        .routes(routes!(console::table_js))
        .routes(routes!(console::panel_js))
        .routes(routes!(console::app_js));
    let long_routes = OpenApiRouter::default().routes(routes!(replay::replay));
    (routes, long_routes)
}

/// The OpenAPI 3.1 document, the service's contract: one path per route.
pub fn openapi() -> utoipa::openapi::OpenApi {
    let (routes, long_routes) = api_routes();
    routes.merge(long_routes).into_openapi()
}

/// The OpenAPI document as pretty JSON with a trailing newline, exactly as
/// committed in `openapi/openapi.json`.
pub fn openapi_document() -> String {
    static DOCUMENT: LazyLock<String> = LazyLock::new(|| {
        let mut doc = openapi()
            .to_pretty_json()
            .expect("the OpenAPI document serialises");
        doc.push('\n');
        doc
    });
    DOCUMENT.clone()
}

/// Build the application router on `state`.
pub fn router(state: AppState) -> Router {
    let config = state.config.clone();
    let (routes, long_routes) = api_routes();
    let routes = routes.layer(TimeoutLayer::with_status_code(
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
    let long_routes = long_routes.layer(TimeoutLayer::with_status_code(
        StatusCode::SERVICE_UNAVAILABLE,
        replay_timeout,
    ));
    let (routes, _openapi) = routes.merge(long_routes).split_for_parts();
    routes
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
        problem::Unauthorized,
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
