//! Prometheus metrics: request count and latency by route, method and
//! status, and the vortex watch's alarm and decision counters.
//!
//! Served in the Prometheus text format at `/metrics`, behind a bearer token
//! (any role): it tells no operational data, but it is not public either.

use crate::service::vortex_watch::VortexWatch;
use axum::extract::{MatchedPath, Request, State};
use axum::middleware::Next;
use axum::response::Response;
use prometheus_client::encoding::EncodeLabelSet;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use prometheus_client::registry::Registry;
use std::sync::Arc;
use std::time::Instant;

/// Labels of one request series.
#[derive(Clone, Debug, Hash, PartialEq, Eq, EncodeLabelSet)]
pub struct RequestLabels {
    pub method: String,
    /// The matched route template (`/v1/sections/{id}`), never the raw path,
    /// so that the number of series stays bounded.
    pub route: String,
    pub status: u16,
}

type LatencyFamily = Family<RequestLabels, Histogram, fn() -> Histogram>;

/// The service's metrics registry.
pub struct HttpMetrics {
    registry: Registry,
    requests: Family<RequestLabels, Counter>,
    latency: LatencyFamily,
}

fn latency_histogram() -> Histogram {
    // 0.5 ms … about 16 s
    Histogram::new(exponential_buckets(0.0005, 2.0, 16))
}

impl Default for HttpMetrics {
    fn default() -> Self {
        let mut registry = Registry::with_prefix("tornado_guard");
        let requests = Family::<RequestLabels, Counter>::default();
        let latency: LatencyFamily = Family::new_with_constructor(latency_histogram);
        registry.register(
            "http_requests",
            "HTTP requests by method, route and status",
            requests.clone(),
        );
        registry.register(
            "http_request_duration_seconds",
            "HTTP request latency by method, route and status",
            latency.clone(),
        );
        Self {
            registry,
            requests,
            latency,
        }
    }
}

impl HttpMetrics {
    /// These metrics and the counters of the service's vortex watch:
    /// `stale_track_alarms_total` (once per vortex per staleness, on this
    /// instance) and `lost_vortex_decisions_total` (stored by this instance).
    pub fn with_watch(mut self, watch: &VortexWatch) -> Self {
        self.registry.register(
            "stale_track_alarms",
            "Stale-track alarms raised by this instance (once per vortex per staleness)",
            watch.stale_alarms.clone(),
        );
        self.registry.register(
            "lost_vortex_decisions",
            "Lost-vortex decisions stored by this instance",
            watch.lost_decisions.clone(),
        );
        self
    }

    /// Count one finished request.
    pub fn observe(&self, labels: RequestLabels, seconds: f64) {
        self.requests.get_or_create(&labels).inc();
        self.latency.get_or_create(&labels).observe(seconds);
    }

    /// The registry in the Prometheus text exposition format.
    pub fn render(&self) -> String {
        let mut out = String::new();
        // Writing into a String cannot fail.
        let _ = prometheus_client::encoding::text::encode(&mut out, &self.registry);
        out
    }
}

/// Middleware: time every request and count it under its matched route.
pub async fn track(
    State(metrics): State<Arc<HttpMetrics>>,
    request: Request,
    next: Next,
) -> Response {
    let started = Instant::now();
    let method = request.method().to_string();
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map(|p| p.as_str().to_string())
        .unwrap_or_else(|| "unmatched".to_string());
    let response = next.run(request).await;
    metrics.observe(
        RequestLabels {
            method,
            route,
            status: response.status().as_u16(),
        },
        started.elapsed().as_secs_f64(),
    );
    response
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The watch's counters are served under the registry's prefix, with
    /// the `_total` suffix of the Prometheus text format for counters.
    #[test]
    fn the_watch_counters_are_served() {
        let watch = VortexWatch::default();
        let metrics = HttpMetrics::default().with_watch(&watch);
        watch.stale_alarms.inc();
        watch.lost_decisions.inc_by(3);
        let text = metrics.render();
        assert!(
            text.contains("tornado_guard_stale_track_alarms_total 1"),
            "{text}"
        );
        assert!(
            text.contains("tornado_guard_lost_vortex_decisions_total 3"),
            "{text}"
        );
    }
}
