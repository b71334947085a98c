//! CPU-bound work (assessment, simulation) off the async runtime.

use crate::service::error::ServiceError;

/// Run CPU-bound work on the blocking pool.
pub async fn blocking<T: Send + 'static>(
    work: impl FnOnce() -> T + Send + 'static,
) -> Result<T, ServiceError> {
    tokio::task::spawn_blocking(work)
        .await
        .map_err(|e| ServiceError::Internal(format!("a computation stopped: {e}")))
}
