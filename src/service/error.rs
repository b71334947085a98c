//! Why a use case did not do what it was asked.

use crate::access::Role;
use crate::physics::coefficients::FieldError;
use crate::store::StoreError;

/// The error of a use case. An invalid input names each offending field by
/// a JSON pointer relative to the use case's own input; the caller that
/// knows where the input came from (a body, a query) adds the prefix.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    #[error("invalid input: {}", crate::physics::coefficients::join_errors(.0))]
    Invalid(Vec<FieldError>),
    /// The id naming the document to write is not a valid id.
    #[error("invalid id: {0}")]
    InvalidId(String),
    #[error("role `{role}` may not do this; allowed: {}", roles(.allowed))]
    Forbidden { role: Role, allowed: Vec<Role> },
    #[error("{0}")]
    NotFound(String),
    /// The request conflicts with what is stored.
    #[error("{0}")]
    Conflict(String),
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A feature this instance is not configured for (checkpoint signing
    /// without a key); everything else works.
    #[error("{0}")]
    NotConfigured(String),
    /// A bug or corrupt stored data; the cause is for the log.
    #[error("{0}")]
    Internal(String),
}

fn roles(allowed: &[Role]) -> String {
    let names: Vec<&str> = allowed.iter().map(|r| r.as_str()).collect();
    names.join(", ")
}

impl ServiceError {
    /// One invalid field.
    pub fn invalid(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        ServiceError::Invalid(vec![FieldError::new(pointer, message)])
    }

    /// An internal error from any displayable cause.
    pub fn internal(cause: impl std::fmt::Display) -> Self {
        ServiceError::Internal(cause.to_string())
    }
}

impl From<crate::audit::RecordError> for ServiceError {
    fn from(e: crate::audit::RecordError) -> Self {
        ServiceError::Internal(e.to_string())
    }
}
