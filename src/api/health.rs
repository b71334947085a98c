//! Liveness and readiness; no token needed.

use crate::api::problem::{self, ApiError};
use crate::api::state::AppState;
use crate::store::Backend;
use axum::Json;
use axum::extract::State;
use serde::Serialize;
use utoipa::ToSchema;

/// The process is up.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// Always `ok`.
    pub status: &'static str,
    /// Software version.
    pub version: &'static str,
}

/// The database is reachable and its schema is the one this binary expects.
#[derive(Debug, Serialize, ToSchema)]
pub struct Readiness {
    /// `ready`.
    pub status: &'static str,
    #[schema(value_type = String, example = "sqlite")]
    pub backend: Backend,
    /// Applied migration versions.
    pub migrations: Vec<i64>,
}

/// Liveness: answers 200 while the process runs.
#[utoipa::path(get, path = "/healthz", tag = "health",
    responses((status = 200, description = "The process is up", body = Health)))]
pub async fn healthz() -> Json<Health> {
    Json(Health {
        status: "ok",
        version: env!("CARGO_PKG_VERSION"),
    })
}

/// Readiness: 200 only when the database answers, every shipped migration
/// is applied (and no unknown one), and a write commits: the store's write
/// probe updates this instance's heartbeat row in its own transaction, so a
/// database that still answers reads but refuses writes (a read-only file
/// or server, a full disk) makes the instance not ready.
#[utoipa::path(get, path = "/readyz", tag = "health",
    responses(
        (status = 200, description = "Ready to serve", body = Readiness),
        problem::NotReady,
    ))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Readiness>, ApiError> {
    state.store.ping().await?;
    let migrations = state.store.migration_state().await?;
    if !migrations.is_current() {
        return Err(ApiError::unavailable(format!(
            "schema not current: pending {:?}, unknown {:?}; run `tornado-guard migrate`",
            migrations.pending(),
            migrations.unknown()
        )));
    }
    if let Err(e) = state.store.write_probe().await {
        tracing::error!(error = %e, "readiness: the database does not accept writes");
        return Err(ApiError::unavailable(
            "the database does not accept writes; retry later",
        ));
    }
    Ok(Json(Readiness {
        status: "ready",
        backend: state.store.backend(),
        migrations: migrations.applied,
    }))
}
