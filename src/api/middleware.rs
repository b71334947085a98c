//! Response middleware that makes every error a problem+json with the
//! request id.

use crate::api::problem::{PROBLEM_JSON, Problem, problem_for_status, problem_response};
use axum::body::to_bytes;
use axum::extract::Request;
use axum::http::{HeaderMap, HeaderName, header};
use axum::middleware::Next;
use axum::response::Response;

/// The request id header, set by `SetRequestIdLayer` before this runs.
pub const REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

/// Largest error body this middleware reads back (handlers' problems are small).
const MAX_ERROR_BODY: usize = 64 * 1024;

/// Turn every error response into problem+json and stamp it with the request
/// id. Problems a handler wrote keep their content; any other error body
/// (axum's rejections, the body limit, the timeout) is replaced. A 5xx body
/// that no handler wrote is dropped, so nothing internal leaks.
pub async fn problem_details(request: Request, next: Next) -> Response {
    let request_id = request
        .headers()
        .get(&REQUEST_ID)
        .and_then(|v| v.to_str().ok())
        .map(str::to_string);
    let response = next.run(request).await;
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let (parts, body) = response.into_parts();
    let bytes = to_bytes(body, MAX_ERROR_BODY).await.unwrap_or_default();
    let mut problem = if is_problem(&parts.headers) {
        serde_json::from_slice::<Problem>(&bytes)
            .unwrap_or_else(|_| problem_for_status(status, None))
    } else {
        let detail = String::from_utf8_lossy(&bytes).trim().to_string();
        let detail = (status.is_client_error() && !detail.is_empty()).then_some(detail);
        problem_for_status(status, detail)
    };
    problem.request_id = request_id;
    let mut out = problem_response(&problem);
    copy_kept_headers(&parts.headers, out.headers_mut());
    out
}

fn is_problem(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()))
}

/// Headers of the original error response that matter to the client.
fn copy_kept_headers(from: &HeaderMap, to: &mut HeaderMap) {
    for name in [
        header::WWW_AUTHENTICATE,
        header::ALLOW,
        header::RETRY_AFTER,
        REQUEST_ID,
    ] {
        if let Some(v) = from.get(&name) {
            to.insert(name, v.clone());
        }
    }
}
