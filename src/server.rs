//! Start-up and shutdown: build the application on a listener (port 0 in
//! tests), serve until a shutdown signal, let in-flight requests finish.

use crate::api::{self, metrics::HttpMetrics, state::AppState};
use crate::audit::checkpoint::CheckpointSigner;
use crate::config::ServiceConfig;
use crate::ops::config::DecisionConfig;
use crate::service::Service;
use crate::store::{self, Store, redact_url};
use anyhow::Context;
use std::future::Future;
use std::sync::Arc;
use tokio::net::TcpListener;

/// Open the database, apply migrations, and build the state.
pub async fn prepare(
    config: ServiceConfig,
    decisions: DecisionConfig,
    database_url: &str,
) -> anyhow::Result<AppState> {
    config.validate().map_err(anyhow::Error::msg)?;
    decisions.validate().map_err(anyhow::Error::msg)?;
    let store = store::connect(database_url).await?;
    store.migrate().await?;
    tracing::info!(
        database_url = %redact_url(database_url),
        backend = ?store.backend(),
        config = %serde_json::to_string(&config)?,
        decisions = %serde_json::to_string(&decisions)?,
        "effective configuration"
    );
    state_for(store, config, decisions)
}

/// The application state over an open store; fails when a configured
/// checkpoint key cannot be read.
pub fn state_for(
    store: Arc<dyn Store>,
    config: ServiceConfig,
    decisions: DecisionConfig,
) -> anyhow::Result<AppState> {
    let mut service =
        Service::new(store.clone(), decisions).with_risk_settings(config.risk.clone());
    if let Some(signer) = checkpoint_signer(&config)? {
        tracing::info!(key_id = signer.key_id(), origin = %config.checkpoint_origin, "audit checkpoints are signed");
        service = service.with_checkpoint_signer(signer);
    } else {
        tracing::warn!("no checkpoint key configured: GET /v1/audit/checkpoint answers 503");
    }
    Ok(AppState {
        metrics: Arc::new(HttpMetrics::default().with_watch(&service.watch)),
        service,
        store,
        config: Arc::new(config),
    })
}

/// The checkpoint signer the configuration names (a key file or the key's
/// text), read once at start; None when it names none.
fn checkpoint_signer(config: &ServiceConfig) -> anyhow::Result<Option<CheckpointSigner>> {
    let pem = match (&config.checkpoint_key_file, &config.checkpoint_key) {
        (Some(path), _) => zeroize::Zeroizing::new(
            std::fs::read_to_string(path)
                .with_context(|| format!("reading the checkpoint key {}", path.display()))?,
        ),
        (None, Some(text)) => zeroize::Zeroizing::new(text.clone()),
        (None, None) => return Ok(None),
    };
    let signer = CheckpointSigner::from_pem(&config.checkpoint_origin, &pem)
        .context("the configured checkpoint key")?;
    Ok(Some(signer))
}

/// Start the periodic watch of `service` on this instance, one pass every
/// `lost_watch_period_s` (the first at once): the stale-track alarm and
/// lost-vortex decisions (`operations.md` §4; the store writes each loss
/// once), and failing the dynamic checks a stopped instance interrupted.
/// Abort the handle to stop it.
pub fn spawn_vortex_watch(service: Service) -> tokio::task::JoinHandle<()> {
    let period = std::time::Duration::from_secs_f64(service.config.lost_watch_period_s);
    tokio::spawn(async move {
        tracing::info!(watch = %service.watch.id, period_s = period.as_secs_f64(), "vortex watch started");
        let mut ticks = tokio::time::interval(period);
        ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            ticks.tick().await;
            if let Err(e) = service.watch_vortices(store::now_utc_millis()).await {
                tracing::error!(error = %e, "vortex watch pass failed; retrying next period");
            }
            if let Err(e) = service
                .fail_interrupted_checks(store::now_utc_millis())
                .await
            {
                tracing::error!(error = %e, "interrupted dynamic checks not swept; retrying next period");
            }
        }
    })
}

/// Serve `state` on `listener` until `shutdown` resolves; then stop accepting
/// and wait up to the configured grace period for in-flight requests.
pub async fn serve(
    listener: TcpListener,
    router: axum::Router,
    grace: std::time::Duration,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> anyhow::Result<()> {
    let (begun_tx, begun_rx) = tokio::sync::oneshot::channel::<()>();
    let signal = async move {
        shutdown.await;
        tracing::info!("shutdown requested: finishing in-flight requests");
        let _ = begun_tx.send(());
    };
    let server = axum::serve(listener, router).with_graceful_shutdown(signal);
    let mut server = std::pin::pin!(server.into_future());
    tokio::select! {
        result = &mut server => result?,
        () = async {
            let _ = begun_rx.await;
            tokio::time::sleep(grace).await;
        } => {
            tracing::warn!("grace period over: in-flight requests abandoned");
        }
    }
    tracing::info!("server stopped");
    Ok(())
}

/// The router for `state` (all routes and middleware).
pub fn app(state: AppState) -> axum::Router {
    api::router(state)
}

/// Resolves on SIGINT (Ctrl-C) or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(e) => {
                tracing::error!(error = %e, "cannot listen for SIGTERM");
                std::future::pending::<()>().await
            }
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {},
        () = terminate => {},
    }
}
