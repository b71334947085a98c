//! What the master-data endpoints share over HTTP: ETags, `If-Match`,
//! versioned envelopes (the writes themselves are
//! [`crate::service::master`]).

use crate::api::problem::ApiError;
use crate::service::master::{Versioned, Written};
use crate::store::MasterRecord;
use axum::Json;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use serde::Serialize;
use utoipa::ToSchema;

/// Version metadata of a stored document.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct VersionInfo {
    pub id: String,
    /// 1 for the first version, +1 per change.
    pub version: i64,
    /// SHA-256 of the document's RFC 8785 canonical JSON; also its ETag.
    pub content_hash: String,
    /// RFC 3339 UTC.
    pub created_at: String,
    /// Token id of the administrator who wrote this version.
    pub created_by: uuid::Uuid,
}

impl From<&MasterRecord> for VersionInfo {
    fn from(r: &MasterRecord) -> Self {
        VersionInfo {
            id: r.id.clone(),
            version: r.version,
            content_hash: r.content_hash.clone(),
            created_at: crate::api::tokens::rfc3339(r.created_at),
            created_by: r.created_by,
        }
    }
}

/// The strong ETag of a version.
pub fn etag(content_hash: &str) -> HeaderValue {
    HeaderValue::from_str(&format!("\"{content_hash}\"")).expect("hex is a valid header value")
}

/// Headers carrying a version's ETag.
pub fn etag_headers(record: &MasterRecord) -> HeaderMap {
    let mut h = HeaderMap::new();
    h.insert(header::ETAG, etag(&record.content_hash));
    h
}

/// The hash an `If-Match` header names (quotes and a weak prefix removed);
/// None when absent. `*` is refused: name the version you read.
pub fn if_match(headers: &HeaderMap) -> Result<Option<String>, ApiError> {
    let Some(v) = headers.get(header::IF_MATCH) else {
        return Ok(None);
    };
    let v = v
        .to_str()
        .map_err(|_| ApiError::bad_request("If-Match is not valid text"))?
        .trim();
    if v == "*" {
        return Err(ApiError::bad_request(
            "If-Match: * is not accepted; send the ETag of the version you read",
        ));
    }
    Ok(Some(
        v.trim_start_matches("W/").trim_matches('"').to_string(),
    ))
}

/// The answer to a write: 201 for a new document, 200 for a new version
/// (or an unchanged one), the version's ETag, and the document as `wrap`
/// presents it with its version.
pub fn written_response<T, D>(
    written: Written<T>,
    wrap: impl FnOnce(VersionInfo, T) -> D,
) -> (StatusCode, HeaderMap, Json<D>) {
    let status = if written.created {
        StatusCode::CREATED
    } else {
        StatusCode::OK
    };
    let Versioned { record, document } = written.version;
    let headers = etag_headers(&record);
    (
        status,
        headers,
        Json(wrap(VersionInfo::from(&record), document)),
    )
}
