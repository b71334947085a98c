//! What every handler can reach.

use crate::api::metrics::HttpMetrics;
use crate::config::ServiceConfig;
use crate::service::Service;
use crate::store::Store;
use std::sync::Arc;

/// Shared application state; cheap to clone.
#[derive(Clone)]
pub struct AppState {
    /// The store, for the endpoints that only read or write master data,
    /// tokens and health.
    pub store: Arc<dyn Store>,
    pub metrics: Arc<HttpMetrics>,
    pub config: Arc<ServiceConfig>,
    /// The decision service's use cases.
    pub service: Service,
}
