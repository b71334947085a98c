//! Shared mechanics of the master-data endpoints: content hashes, ETags,
//! `If-Match`, versioned envelopes.

use crate::api::auth::Caller;
use crate::api::problem::ApiError;
use crate::canonical::{canonical_json, sha256_hex};
use crate::store::{MasterKind, MasterPut, MasterRecord, MasterWrite, Store, now_utc_millis};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use serde::Serialize;
use serde::de::DeserializeOwned;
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

/// Store a validated document as a new version: canonical JSON, hash,
/// precondition. Returns the status to answer with and the stored record.
pub async fn put_document<T: Serialize>(
    store: &dyn Store,
    caller: &Caller,
    kind: MasterKind,
    id: &str,
    document: &T,
    headers: &HeaderMap,
    section_ids: &[String],
) -> Result<(StatusCode, MasterRecord), ApiError> {
    let body = canonical_json(document).map_err(|e| ApiError::internal(&e))?;
    let content_hash = sha256_hex(&body);
    let expected = if_match(headers)?;
    let outcome = store
        .put_master(&MasterWrite {
            kind,
            id,
            body: &body,
            content_hash: &content_hash,
            expected_hash: expected.as_deref(),
            section_ids,
            created_at: now_utc_millis(),
            created_by: caller.token_id,
        })
        .await?;
    let status = match &outcome {
        MasterPut::Created(_) => StatusCode::CREATED,
        MasterPut::Updated(_) | MasterPut::Unchanged(_) => StatusCode::OK,
    };
    if !matches!(outcome, MasterPut::Unchanged(_)) {
        tracing::info!(kind = kind.as_str(), id, version = outcome.record().version, hash = %content_hash, by = %caller.token_id, "master data stored");
    }
    Ok((status, outcome.record().clone()))
}

/// Parse a stored body back into its type (it was validated when stored).
pub fn parse_stored<T: DeserializeOwned>(record: &MasterRecord) -> Result<T, ApiError> {
    serde_json::from_str(&record.body).map_err(|e| ApiError::internal(&e))
}

/// The current version of a document, or 404.
pub async fn current_or_404(
    store: &dyn Store,
    kind: MasterKind,
    id: &str,
) -> Result<MasterRecord, ApiError> {
    store.current_master(kind, id).await?.ok_or_else(|| {
        ApiError::not_found(format!("no {} `{id}`", kind.as_str().replace('_', " ")))
    })
}
