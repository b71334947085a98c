//! The application layer: the use cases of the decision service, callable
//! from the HTTP API, the CLI and tests alike.
//!
//! Each use case takes plain typed inputs and an [`Actor`] (who, with which
//! role, in which request) and returns a typed result or a
//! [`ServiceError`]; none knows HTTP. The rules that say what the service
//! decides live in [`crate::ops`] (pure); persistence is [`crate::store`].
//!
//! - [`submit`]: a vortex track in, one stored decision per affected section out.
//! - [`status`]: a section's and a line's status at a time, as known at a time.
//! - [`release`]: a dispatcher ends a decision early.
//! - [`decisions`]: read and list stored decisions; verify the chain.
//! - [`replay`]: re-evaluate a stored decision from its stored inputs.
//! - [`dynamic`]: the dynamic check in the background (runner, escalation, progress).
//! - [`network`]: the master data as tracks are assessed against it, cached.

pub mod actor;
pub mod decisions;
pub mod dynamic;
pub mod error;
pub mod network;
pub mod release;
pub mod replay;
pub mod status;
pub mod submit;

pub use actor::Actor;
pub use error::ServiceError;

use crate::ops::config::DecisionConfig;
use crate::store::Store;
use dynamic::DynamicRunner;
use network::NetworkCache;
use std::sync::Arc;

/// The decision service over one store; cheap to clone.
#[derive(Clone)]
pub struct Service {
    pub store: Arc<dyn Store>,
    /// The decision layer's configuration, recorded with every decision.
    pub config: Arc<DecisionConfig>,
    /// The parsed, indexed master data, reused while it is current.
    networks: Arc<NetworkCache>,
    /// Bounds the background dynamic checks of this instance.
    dynamic: Arc<DynamicRunner>,
}

impl Service {
    pub fn new(store: Arc<dyn Store>, config: DecisionConfig) -> Self {
        Service {
            store,
            dynamic: Arc::new(DynamicRunner::new(
                config.dynamic_concurrency,
                config.dynamic_queue,
            )),
            config: Arc::new(config),
            networks: Arc::default(),
        }
    }
}

/// Run CPU-bound work on the blocking pool.
pub async fn blocking<T: Send + 'static>(
    work: impl FnOnce() -> T + Send + 'static,
) -> Result<T, ServiceError> {
    tokio::task::spawn_blocking(work)
        .await
        .map_err(|e| ServiceError::Internal(format!("a computation stopped: {e}")))
}
