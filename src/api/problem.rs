//! RFC 9457 problem details (`application/problem+json`) for every error the
//! service returns.
//!
//! Handlers return [`ApiError`]; the [`crate::api::middleware::problem_details`]
//! middleware turns any other error response (axum's own rejections, the body
//! limit, the timeout) into a problem too, and stamps each problem with the
//! request id.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The media type of problem details.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// One offending field of a request body, query or path.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FieldProblem {
    /// JSON pointer (RFC 6901) to the field in the request body, or
    /// `/query/NAME`, `/path/NAME` for query and path parameters.
    pub pointer: String,
    /// What is wrong with it.
    pub detail: String,
}

/// An RFC 9457 problem details object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Problem {
    /// A URI reference naming the problem type.
    #[serde(rename = "type")]
    pub problem_type: String,
    /// Short, human-readable summary of the problem type.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// Explanation specific to this occurrence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// The request id (`x-request-id`) of the request that failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub request_id: Option<String>,
    /// Each offending field, for validation problems.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<FieldProblem>,
}

/// An error a handler returns; rendered as problem+json.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    pub status: StatusCode,
    pub kind: &'static str,
    pub title: &'static str,
    pub detail: Option<String>,
    pub errors: Vec<FieldProblem>,
}

impl ApiError {
    fn new(status: StatusCode, kind: &'static str, title: &'static str) -> Self {
        Self {
            status,
            kind,
            title,
            detail: None,
            errors: Vec::new(),
        }
    }

    /// Attach a detail sentence.
    pub fn with_detail(mut self, detail: impl Into<String>) -> Self {
        self.detail = Some(detail.into());
        self
    }

    /// 400: the body is not well-formed JSON (or a parameter cannot be parsed).
    pub fn bad_request(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::BAD_REQUEST, "bad-request", "Bad request").with_detail(detail)
    }

    /// 422: the request is well-formed but names invalid values.
    pub fn validation(errors: Vec<FieldProblem>) -> Self {
        let mut e = Self::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "validation",
            "The request has invalid fields",
        );
        e.detail = Some(format!("{} invalid field(s)", errors.len()));
        e.errors = errors;
        e
    }

    /// 401: no or unknown bearer token.
    pub fn unauthorized(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::UNAUTHORIZED,
            "unauthorized",
            "Authentication required",
        )
        .with_detail(detail)
    }

    /// 403: the token's role may not do this.
    pub fn forbidden(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::FORBIDDEN, "forbidden", "Forbidden").with_detail(detail)
    }

    /// 404: no such resource.
    pub fn not_found(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::NOT_FOUND, "not-found", "Not found").with_detail(detail)
    }

    /// 409: the request conflicts with the stored state.
    pub fn conflict(detail: impl Into<String>) -> Self {
        Self::new(StatusCode::CONFLICT, "conflict", "Conflict").with_detail(detail)
    }

    /// 503: a dependency (the database) is unavailable; nothing was stored.
    pub fn unavailable(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "unavailable",
            "Service unavailable",
        )
        .with_detail(detail)
    }

    /// 503: this instance is not configured for the feature (a checkpoint
    /// without a signing key); the rest of the service works.
    pub fn not_configured(detail: impl Into<String>) -> Self {
        Self::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "not-configured",
            "Not configured on this instance",
        )
        .with_detail(detail)
    }

    /// 500: an internal error. The cause is logged, never sent to the client.
    pub fn internal(cause: &dyn std::fmt::Display) -> Self {
        tracing::error!(error = %cause, "internal error");
        Self::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            "Internal server error",
        )
        .with_detail("the error was logged; quote the request id when reporting it")
    }

    /// The problem body for this error.
    pub fn to_problem(&self) -> Problem {
        Problem {
            problem_type: problem_type_uri(self.kind),
            title: self.title.to_string(),
            status: self.status.as_u16(),
            detail: self.detail.clone(),
            request_id: None,
            errors: self.errors.clone(),
        }
    }
}

/// The `type` URI of a problem kind.
pub fn problem_type_uri(kind: &str) -> String {
    format!("https://tornado-guard.invalid/problems/{kind}")
}

/// The problem for an error status that no handler described (axum's own
/// rejections, the body limit, the timeout, 404 and 405).
pub fn problem_for_status(status: StatusCode, detail: Option<String>) -> Problem {
    let (kind, title) = match status {
        StatusCode::BAD_REQUEST => ("bad-request", "Bad request"),
        StatusCode::UNAUTHORIZED => ("unauthorized", "Authentication required"),
        StatusCode::FORBIDDEN => ("forbidden", "Forbidden"),
        StatusCode::NOT_FOUND => ("not-found", "Not found"),
        StatusCode::METHOD_NOT_ALLOWED => ("method-not-allowed", "Method not allowed"),
        StatusCode::REQUEST_TIMEOUT => ("timeout", "The request took too long"),
        StatusCode::PAYLOAD_TOO_LARGE => ("payload-too-large", "The request body is too large"),
        StatusCode::UNSUPPORTED_MEDIA_TYPE => (
            "unsupported-media-type",
            "The request body must be application/json",
        ),
        StatusCode::UNPROCESSABLE_ENTITY => ("validation", "The request has invalid fields"),
        s if s.is_server_error() => ("internal", "Internal server error"),
        _ => ("error", "Request failed"),
    };
    Problem {
        problem_type: problem_type_uri(kind),
        title: title.to_string(),
        status: status.as_u16(),
        detail,
        request_id: None,
        errors: Vec::new(),
    }
}

/// Render a problem as a response with the problem+json media type.
pub fn problem_response(problem: &Problem) -> Response {
    let status = StatusCode::from_u16(problem.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
    let body = serde_json::to_vec(problem).unwrap_or_default();
    let mut response = (status, body).into_response();
    response
        .headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    response
}

/// The `Retry-After` of every 503, seconds: long enough for a pool to
/// replace a lost connection, short against a decision's deadline.
const RETRY_AFTER_SECONDS: &str = "1";

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut response = problem_response(&self.to_problem());
        if self.status == StatusCode::UNAUTHORIZED {
            response.headers_mut().insert(
                header::WWW_AUTHENTICATE,
                HeaderValue::from_static("Bearer realm=\"tornado-guard\""),
            );
        }
        if self.status == StatusCode::SERVICE_UNAVAILABLE {
            // Nothing was stored: the same request may be sent again
            // (RFC 9110 §10.2.3).
            response.headers_mut().insert(
                header::RETRY_AFTER,
                HeaderValue::from_static(RETRY_AFTER_SECONDS),
            );
        }
        response
    }
}

impl From<crate::store::StoreError> for ApiError {
    fn from(e: crate::store::StoreError) -> Self {
        match e {
            crate::store::StoreError::Unavailable(cause) => {
                tracing::error!(error = %cause, "database unavailable");
                ApiError::unavailable("the database is unavailable; nothing was stored, retry")
            }
            crate::store::StoreError::Conflict(detail) => ApiError::conflict(detail),
            crate::store::StoreError::PreconditionFailed(detail) => {
                let mut e = ApiError::conflict(detail);
                e.status = StatusCode::PRECONDITION_FAILED;
                e.kind = "precondition-failed";
                e.title = "The resource has changed";
                e
            }
            crate::store::StoreError::PreconditionRequired(detail) => {
                let mut e = ApiError::conflict(detail);
                e.status = StatusCode::PRECONDITION_REQUIRED;
                e.kind = "precondition-required";
                e.title = "If-Match is required to change this resource";
                e
            }
            crate::store::StoreError::Internal(cause) => ApiError::internal(&cause),
            crate::store::StoreError::Integrity(cause) => {
                tracing::error!(error = %cause, "stored data does not match the audit chain; not served");
                ApiError::unavailable(
                    "stored data does not match the audit chain; it is not served (an auditor should run the chain verification)",
                )
            }
        }
    }
}

/// Convert physics validation errors (pointers relative to the body) into
/// field problems.
pub fn field_problems(errors: Vec<crate::physics::coefficients::FieldError>) -> Vec<FieldProblem> {
    errors
        .into_iter()
        .map(|e| FieldProblem {
            pointer: e.pointer,
            detail: e.message,
        })
        .collect()
}

impl ApiError {
    /// The problem for a use case's error whose input came from the part
    /// of the request at `prefix` (`""` for the body, `/query` for the
    /// query string): field pointers are made relative to the request.
    pub fn from_service(e: crate::service::ServiceError, prefix: &str) -> Self {
        use crate::service::ServiceError as E;
        match e {
            E::Invalid(errors) => ApiError::validation(field_problems(
                errors.into_iter().map(|e| e.under(prefix)).collect(),
            )),
            // The use cases that take an id take it from the request path.
            E::InvalidId(detail) => ApiError::validation(vec![FieldProblem {
                pointer: "/path/id".into(),
                detail,
            }]),
            forbidden @ E::Forbidden { .. } => ApiError::forbidden(forbidden.to_string()),
            E::NotFound(detail) => ApiError::not_found(detail),
            E::Conflict(detail) => ApiError::conflict(detail),
            E::Store(e) => e.into(),
            E::NotConfigured(detail) => ApiError::not_configured(detail),
            E::Internal(cause) => ApiError::internal(&cause),
        }
    }
}

impl From<crate::service::ServiceError> for ApiError {
    fn from(e: crate::service::ServiceError) -> Self {
        ApiError::from_service(e, "")
    }
}

/// Declares problem+json error responses for `#[utoipa::path]`: each type is
/// one documented status with its description, so that a path lists the
/// errors it can return by name (`responses((status = 200, …), problem::Unauthorized,
/// problem::NoSuchLine)`) instead of repeating their bodies. Each renders
/// inline as `{"description": …, "content": {"application/problem+json":
/// {"schema": {"$ref": "#/components/schemas/Problem"}}}}`.
macro_rules! problem_responses {
    ($($(#[$attr:meta])* $name:ident = $status:literal, $description:literal;)*) => {$(
        $(#[$attr])*
        #[derive(utoipa::IntoResponses)]
        #[response(status = $status, description = $description, content_type = "application/problem+json")]
        pub struct $name(pub Problem);
    )*};
}

problem_responses! {
    // 400: the request cannot be parsed.
    /// The JSON body is malformed.
    MalformedJson = 400, "Malformed JSON";
    /// The JSON body or the `If-Match` header is malformed.
    MalformedJsonOrIfMatch = 400, "Malformed JSON or If-Match";
    /// The JSON body or the path id is malformed.
    MalformedJsonOrId = 400, "Malformed JSON or id";
    /// A query parameter cannot be parsed.
    BadQuery = 400, "Bad query";
    /// The path id is not a decision id.
    NotADecisionId = 400, "Not a decision id";
    /// The path id is not a check id.
    NotACheckId = 400, "Not a check id";
    /// The path id is not a risk run id.
    NotARunId = 400, "Not a run id";

    // 401: every authenticated endpoint.
    /// No or unknown bearer token.
    Unauthorized = 401, "No or unknown token";

    // 403: the token's role may not do this.
    /// Only an administrator may do this.
    NotAdmin = 403, "Not an administrator";
    /// Only a dispatcher may do this.
    NotDispatcher = 403, "Not a dispatcher";
    /// Only an auditor may do this.
    NotAuditor = 403, "Not an auditor";
    /// The role may not read decisions.
    MayNotReadDecisions = 403, "Role may not read decisions";
    /// The role may not read status.
    MayNotReadStatus = 403, "Role may not read status";
    /// The role may not read dynamic checks.
    MayNotReadChecks = 403, "Role may not read checks";
    /// Only administrators and auditors read risk runs.
    MayNotReadRiskRuns = 403, "Role may not read risk runs";

    // 404: no such resource.
    /// No such decision.
    NoSuchDecision = 404, "No such decision";
    /// No such line.
    NoSuchLine = 404, "No such line";
    /// No such section.
    NoSuchSection = 404, "No such section";
    /// No such rolling stock.
    NoSuchRollingStock = 404, "No such rolling stock";
    /// No such dynamic check.
    NoSuchCheck = 404, "No such check";
    /// No such webhook subscription.
    NoSuchSubscription = 404, "No such subscription";
    /// No such risk run.
    NoSuchRiskRun = 404, "No such risk run";

    // 409: the request conflicts with the stored state.
    /// A vortex track with the same identity but another body is stored.
    TrackConflict = 409, "Same identity, different body";
    /// A section of the line is stored under another line.
    SectionOfAnotherLine = 409, "A section belongs to another line";
    /// The decision is released already, or is not a recommendation.
    AlreadyReleased = 409, "Already released, or not a recommendation";
    /// The stored chain has a gap or a malformed hash: no tree is built over it.
    ChainHasHole = 409, "The stored chain has a gap or a malformed hash, or lost or changed entries this instance had read";
    /// A release cannot be replayed.
    ReplayOfRelease = 409, "A release (it has nothing to re-evaluate)";
    /// The risk run is not done: it has no CSV yet.
    RiskRunNotDone = 409, "The run is not done";

    // 412 and 428: optimistic concurrency of master data.
    /// `If-Match` does not name the current version.
    StaleIfMatch = 412, "If-Match does not name the current version";
    /// The line exists: replacing it needs `If-Match`.
    LineIfMatchRequired = 428, "The line exists: If-Match required";
    /// The rolling stock type exists: replacing it needs `If-Match`.
    RollingStockIfMatchRequired = 428, "The type exists: If-Match required";

    // 413 and 415: every endpoint with a JSON body.
    /// The body exceeds the body limit.
    BodyTooLarge = 413, "Body too large";
    /// The body is not `application/json`.
    NotJson = 415, "Not application/json";
    /// The body is not `application/octet-stream`.
    NotOctetStream = 415, "Not application/octet-stream";

    // 422: well-formed, but invalid values.
    /// Invalid fields.
    InvalidFields = 422, "Invalid fields";
    /// Invalid fields of a vortex track, or a time too far from the server clock.
    InvalidTrack = 422, "Invalid fields, or a time too far from the server clock";
    /// Invalid fields of an encounter, or a numerical failure of the model.
    InvalidEncounter = 422, "Invalid fields, or a numerical failure of the model";
    /// An invalid query parameter of a Merkle proof.
    InvalidProofQuery = 422, "Invalid query parameter (named by `/query/NAME`)";
    /// A radar product that does not decode (the block and byte offset
    /// named) or map to tracks, or a track of it that is invalid.
    InvalidProduct = 422, "Not a readable Level-III vortex product (block and byte offset named), or an invalid track of it";
    /// Invalid fields of a risk run, N above this instance's bound, or a
    /// region, line or configuration the run cannot be prepared for.
    InvalidRiskRun = 422, "Invalid fields, N above this instance's bound, or a region or line the run cannot use";
    /// An invalid filter of the decision list.
    InvalidFilter = 422, "Invalid filter";
    /// An invalid subscription (a URL that is not http or https, a bad
    /// filter) or path id: nothing is stored.
    InvalidSubscription = 422, "Invalid subscription field or id; nothing stored";

    // 503: a dependency is unavailable.
    /// The database is unavailable.
    DbUnavailable = 503, "Database unavailable";
    /// The database is unavailable, or the SPC record (`--risk-record`) cannot be read.
    RiskNotConfigured = 503, "Database unavailable, or the tornado record not readable";
    /// The database is unavailable; nothing was stored.
    DbUnavailableNothingStored = 503, "Database unavailable; nothing stored";
    /// The database is unavailable (it holds the rolling stock named by `vehicle_id`).
    DbUnavailableForVehicle = 503, "Database unavailable (for `vehicle_id`)";
    /// The database is unavailable (for `vehicle_id`), or the time budget is exceeded.
    EncountersUnavailable = 503, "Database unavailable (for `vehicle_id`), or the time budget exceeded";
    /// The track could not be stored, so there is no recommendation.
    TrackNotStored = 503, "Could not be stored: no recommendation; retry";
    /// No checkpoint key is configured, or the database is unavailable.
    CheckpointUnavailable = 503, "No checkpoint signing key configured (`not-configured`), or the database is unavailable";
    /// Not ready: the database is unreachable or its schema not current.
    NotReady = 503, "Database unreachable, schema not current, or writes refused";
}

/// The errors of every authenticated endpoint with a JSON body, as one entry
/// of `responses(…)`: [`MalformedJson`], [`Unauthorized`], [`BodyTooLarge`]
/// and [`NotJson`] (400, 401, 413, 415), each as it documents itself.
pub struct JsonBodyErrors;

impl utoipa::IntoResponses for JsonBodyErrors {
    fn responses() -> std::collections::BTreeMap<
        String,
        utoipa::openapi::RefOr<utoipa::openapi::response::Response>,
    > {
        let mut responses = MalformedJson::responses();
        responses.extend(Unauthorized::responses());
        responses.extend(BodyTooLarge::responses());
        responses.extend(NotJson::responses());
        responses
    }
}
