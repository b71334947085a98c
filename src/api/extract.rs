//! Request extractors whose failures are problem+json with the offending
//! field's JSON pointer, instead of axum's plain-text rejections.

use crate::api::problem::{ApiError, FieldProblem};
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, PathRejection, QueryRejection};
use axum::extract::{FromRequest, FromRequestParts, Request};
use axum::http::{StatusCode, header};
use serde::de::DeserializeOwned;

/// A JSON request body. Missing or wrong content type: 415. Malformed JSON:
/// 400. Well-formed JSON of the wrong shape (unknown field, wrong type,
/// missing field): 422 naming the field. Too large: 413.
#[derive(Debug, Clone)]
pub struct ApiJson<T>(pub T);

impl<S, T> FromRequest<S> for ApiJson<T>
where
    S: Send + Sync,
    T: DeserializeOwned,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        require_json(req.headers())?;
        let bytes = Bytes::from_request(req, state)
            .await
            .map_err(body_rejection)?;
        parse_json(&bytes).map(ApiJson)
    }
}

/// 415 unless the body is declared as JSON (`application/json` or `+json`).
pub fn require_json(headers: &axum::http::HeaderMap) -> Result<(), ApiError> {
    if has_json_content_type(headers) {
        Ok(())
    } else {
        Err(unsupported_media_type())
    }
}

fn has_json_content_type(headers: &axum::http::HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .map(|mime| {
            let mime = mime.trim().to_ascii_lowercase();
            mime == "application/json"
                || (mime.starts_with("application/") && mime.ends_with("+json"))
        })
        .unwrap_or(false)
}

fn unsupported_media_type() -> ApiError {
    let mut e = ApiError::bad_request("send the body as `Content-Type: application/json`");
    e.status = StatusCode::UNSUPPORTED_MEDIA_TYPE;
    e.kind = "unsupported-media-type";
    e.title = "The request body must be application/json";
    e
}

fn body_rejection(rejection: BytesRejection) -> ApiError {
    let status = rejection.status();
    if status == StatusCode::PAYLOAD_TOO_LARGE {
        let mut e = ApiError::bad_request("the request body exceeds the configured limit");
        e.status = status;
        e.kind = "payload-too-large";
        e.title = "The request body is too large";
        e
    } else {
        ApiError::bad_request(format!("the request body could not be read: {rejection}"))
    }
}

/// Parse JSON bytes into `T`, tracking the path of the first failure.
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    match serde_path_to_error::deserialize::<_, T>(de) {
        Ok(v) => Ok(v),
        Err(err) => {
            let pointer = json_pointer(err.path());
            let inner = err.into_inner();
            match inner.classify() {
                serde_json::error::Category::Data => {
                    Err(ApiError::validation(vec![FieldProblem {
                        pointer,
                        detail: strip_position(&inner.to_string()),
                    }]))
                }
                _ => Err(ApiError::bad_request(format!("malformed JSON: {inner}"))),
            }
        }
    }
}

/// The JSON pointer (RFC 6901) of a serde path.
fn json_pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for segment in path.iter() {
        out.push('/');
        match segment {
            Segment::Seq { index } => out.push_str(&index.to_string()),
            Segment::Map { key } => out.push_str(&key.replace('~', "~0").replace('/', "~1")),
            Segment::Enum { variant } => out.push_str(variant),
            Segment::Unknown => out.push('?'),
        }
    }
    out
}

/// serde_json appends " at line L column C"; the pointer says where already.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(i) => message[..i].to_string(),
        None => message.to_string(),
    }
}

/// Path parameters; a bad one is a 400 problem.
#[derive(Debug, Clone, FromRequestParts)]
#[from_request(via(axum::extract::Path), rejection(ApiError))]
pub struct ApiPath<T>(pub T);

/// Query parameters; a bad one is a 400 problem naming it.
#[derive(Debug, Clone, FromRequestParts)]
#[from_request(via(axum::extract::Query), rejection(ApiError))]
pub struct ApiQuery<T>(pub T);

impl From<PathRejection> for ApiError {
    fn from(rejection: PathRejection) -> Self {
        ApiError::bad_request(format!("invalid path parameter: {}", rejection.body_text()))
    }
}

impl From<QueryRejection> for ApiError {
    fn from(rejection: QueryRejection) -> Self {
        ApiError::bad_request(format!("invalid query: {}", rejection.body_text()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Inner {
        speed_kmh: f64,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Outer {
        items: Vec<Inner>,
    }

    #[test]
    fn wrong_type_names_the_field() {
        let e =
            parse_json::<Outer>(br#"{"items":[{"speed_kmh":1},{"speed_kmh":"x"}]}"#).unwrap_err();
        assert_eq!(e.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(e.errors[0].pointer, "/items/1/speed_kmh");
    }

    #[test]
    fn unknown_field_is_named() {
        let e = parse_json::<Outer>(br#"{"items":[{"speed_kmh":1,"sped":2}]}"#).unwrap_err();
        assert_eq!(e.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert!(
            e.errors[0].pointer.starts_with("/items/0"),
            "{:?}",
            e.errors
        );
        assert!(e.errors[0].detail.contains("sped"));
    }

    #[test]
    fn malformed_json_is_400() {
        let e = parse_json::<Outer>(br#"{"items": [ "#).unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
    }
}
