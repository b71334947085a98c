//! What every handler can reach.

use crate::api::dynamic::DynamicRunner;
use crate::api::metrics::HttpMetrics;
use crate::api::network_cache::NetworkCache;
use crate::config::ServiceConfig;
use crate::ops::config::DecisionConfig;
use crate::store::Store;
use std::sync::Arc;

/// Shared application state; cheap to clone.
#[derive(Clone)]
pub struct AppState {
    pub store: Arc<dyn Store>,
    pub metrics: Arc<HttpMetrics>,
    pub config: Arc<ServiceConfig>,
    /// The decision layer's configuration, recorded with every decision.
    pub decisions: Arc<DecisionConfig>,
    /// Bounds the background dynamic checks of this instance.
    pub dynamic: Arc<DynamicRunner>,
    /// The parsed, indexed master data, reused while it is current.
    pub networks: Arc<NetworkCache>,
}
