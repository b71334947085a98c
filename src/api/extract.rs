//! Request extractors whose failures are problem+json with the offending
//! field's JSON pointer, instead of axum's plain-text rejections.

use crate::api::json_pointer::{self, Track};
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

pub(crate) fn body_rejection(rejection: BytesRejection) -> ApiError {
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

/// Parse JSON bytes into `T` through [`json_pointer::deserialize`]: every
/// struct from an object only, the failure named by its JSON pointer. A
/// missing or duplicate field is pointed at as the field itself (serde
/// reports both from the struct that lacks or repeats it, in the words of
/// its default `de::Error::missing_field` / `duplicate_field`).
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let track = Track::default();
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let result = json_pointer::deserialize::<_, T>(&mut *de, &track).and_then(|v| {
        de.end()?;
        Ok(v)
    });
    let inner = match result {
        Ok(v) => return Ok(v),
        Err(inner) => inner,
    };
    match inner.classify() {
        serde_json::error::Category::Data => {
            let detail = strip_position(&inner.to_string());
            let mut pointer = track.pointer();
            if let Some(field) = named_field(&detail) {
                pointer.push('/');
                pointer.push_str(&field.replace('~', "~0").replace('/', "~1"));
            }
            Err(ApiError::validation(vec![FieldProblem { pointer, detail }]))
        }
        _ => Err(ApiError::bad_request(format!("malformed JSON: {inner}"))),
    }
}

/// The field a "missing field `x`" or "duplicate field `x`" message names.
fn named_field(detail: &str) -> Option<&str> {
    ["missing field `", "duplicate field `"]
        .iter()
        .find_map(|prefix| detail.strip_prefix(prefix))
        .and_then(|rest| rest.strip_suffix('`'))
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
        assert_eq!(e.errors[0].pointer, "/items/0/sped");
        assert!(e.errors[0].detail.contains("sped"));
    }

    /// `serde(deny_unknown_fields)` structs of the shapes the request
    /// bodies have: a nested object, an enum-keyed map, a tagged enum.
    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Point {
        lat_deg: f64,
        lon_deg: f64,
    }

    #[derive(Debug, Deserialize, PartialEq, Eq, PartialOrd, Ord)]
    #[serde(rename_all = "snake_case")]
    enum Kind {
        Flat,
        Bridge,
    }

    #[derive(Debug, Deserialize)]
    #[serde(rename_all = "snake_case")]
    #[allow(dead_code)]
    enum Shape {
        Circle { radius_m: f64 },
        Dot,
    }

    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Doc {
        centre: Point,
        #[serde(default)]
        sets: std::collections::BTreeMap<Kind, Vec<f64>>,
        #[serde(default)]
        shape: Option<Shape>,
        #[serde(default)]
        points: Vec<Point>,
    }

    fn problem(body: &str) -> (StatusCode, String, String) {
        let e = parse_json::<Doc>(body.as_bytes()).unwrap_err();
        let p = e.errors.first().cloned().unwrap_or(FieldProblem {
            pointer: "(none)".into(),
            detail: e.detail.clone().unwrap_or_default(),
        });
        (e.status, p.pointer, p.detail)
    }

    /// A struct given as an array (serde's derive would read it by field
    /// order) is refused at the value, however deep it sits.
    #[test]
    fn a_struct_must_be_an_object() {
        let ok = r#"{"centre":{"lat_deg":1,"lon_deg":2}}"#;
        parse_json::<Doc>(ok.as_bytes()).unwrap();
        for (body, pointer) in [
            (r#"{"centre":[38.95,139.7]}"#, "/centre"),
            (r#"[{"lat_deg":1,"lon_deg":2}]"#, ""),
            (
                r#"{"centre":{"lat_deg":1,"lon_deg":2},"points":[{"lat_deg":1,"lon_deg":2},[1,2]]}"#,
                "/points/1",
            ),
            (
                r#"{"centre":{"lat_deg":1,"lon_deg":2},"shape":{"circle":[5]}}"#,
                "/shape/circle",
            ),
        ] {
            let (status, p, detail) = problem(body);
            assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
            assert_eq!(p, pointer, "{body}: {detail}");
        }
    }

    /// Missing and duplicate fields are named as the field; an unknown
    /// field as its key.
    #[test]
    fn missing_duplicate_and_unknown_fields_point_at_the_field() {
        for (body, pointer) in [
            (r#"{"centre":{"lat_deg":1}}"#, "/centre/lon_deg"),
            (r#"{}"#, "/centre"),
            (
                r#"{"centre":{"lat_deg":1,"lon_deg":2,"lat_deg":3}}"#,
                "/centre/lat_deg",
            ),
            (
                r#"{"centre":{"lat_deg":1,"lon_deg":2},"points":[{"lat_deg":1,"lon_deg":2,"alt":3}]}"#,
                "/points/0/alt",
            ),
            (
                r#"{"centre":{"lat_deg":1,"lon_deg":2},"shape":{"circle":{}}}"#,
                "/shape/circle/radius_m",
            ),
        ] {
            let (status, p, detail) = problem(body);
            assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
            assert_eq!(p, pointer, "{body}: {detail}");
        }
    }

    /// A map keyed by an enum names its key, never `?`.
    #[test]
    fn enum_keys_are_named() {
        for (body, pointer) in [
            (
                r#"{"centre":{"lat_deg":1,"lon_deg":2},"sets":{"flat":[1],"bridge":[1,"x"]}}"#,
                "/sets/bridge/1",
            ),
            (
                r#"{"centre":{"lat_deg":1,"lon_deg":2},"sets":{"tunnel":[1]}}"#,
                "/sets/tunnel",
            ),
            (
                r#"{"centre":{"lat_deg":1,"lon_deg":2},"shape":"square"}"#,
                "/shape",
            ),
        ] {
            let (status, p, detail) = problem(body);
            assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
            assert_eq!(p, pointer, "{body}: {detail}");
            assert!(!p.contains('?'));
        }
    }

    #[test]
    fn trailing_content_is_malformed() {
        let e = parse_json::<Doc>(br#"{"centre":{"lat_deg":1,"lon_deg":2}} x"#).unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
    }

    #[test]
    fn malformed_json_is_400() {
        let e = parse_json::<Outer>(br#"{"items": [ "#).unwrap_err();
        assert_eq!(e.status, StatusCode::BAD_REQUEST);
    }
}
